//! The small dry collapse (cases/collapse_dry_small.toml) end to end through the `continuum`
//! binary: the run file has the layout every engine writes (README, "NetCDF layout"), the
//! grain mass is conserved to 1e-6 relative over the whole collapse, and the front has moved
//! out and stopped. On the tiny test case, the result does not depend on the thread count.
mod common;

use grainlab::grid::{Grid2, Location};
use grainlab::io::writer::{read_all_variables, read_global_attributes, VOLATILE_ATTRS};
use std::f64::consts::PI;
use std::process::Command;

fn continuum(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_continuum"))
        .args(args)
        .output()
        .expect("continuum runs")
}

fn var<'a>(vars: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &vars
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no `{name}`"))
        .1
}

#[test]
fn small_collapse_writes_the_layout_and_conserves_grain_mass() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("small_continuum.nc");
    let case = common::case_path("collapse_dry_small.toml");
    let r = continuum(&[
        "run",
        case.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));

    let vars = read_all_variables(&out).unwrap();
    for name in [
        "time",
        "x",
        "z",
        "kinetic_energy",
        "potential_energy",
        "front",
        "height",
        "phi",
        "u",
        "w",
    ] {
        var(&vars, name);
    }
    let attrs = read_global_attributes(&out).unwrap();
    for a in [
        "Conventions",
        "model",
        "grainlab_version",
        "case",
        "case_sha256",
        "wall_time",
        "cpu_time",
        "threads",
        "seed",
    ] {
        assert!(attrs.iter().any(|(n, _)| n == a), "no global attribute {a}");
    }
    let time = var(&vars, "time");
    assert_eq!(time.len(), 101);
    assert!((time[100] - 1.0).abs() < 1e-12);
    let (x, z) = (var(&vars, "x"), var(&vars, "z"));
    let (nx, nz) = (x.len(), z.len());
    assert_eq!((nx, nz), (75, 25));
    let phi = var(&vars, "phi");
    let area = (x[1] - x[0]) * (z[1] - z[0]);
    let volume = |f: usize| phi[f * nx * nz..(f + 1) * nx * nz].iter().sum::<f64>() * area;
    let v0 = volume(0);
    let expected = 0.6 * 0.04 * 0.08;
    assert!(
        (v0 - expected).abs() < 1e-9 * expected,
        "{v0} vs {expected}"
    );
    let worst = (0..time.len())
        .map(|f| ((volume(f) - v0) / v0).abs())
        .fold(0.0, f64::max);
    eprintln!("largest relative change of the grain volume: {worst:e}");
    assert!(worst < 1e-6, "{worst}");
    assert!(phi.iter().all(|&p| p > -1e-9 && p < 0.6 + 1e-6));

    let front = var(&vars, "front");
    let l0 = 0.04;
    let runout = (front[100] - l0) / l0;
    eprintln!(
        "runout (L - L0)/L0 = {runout:.3}, final height {:.4} m",
        var(&vars, "height")[100]
    );
    // Against the DEM of the same case (an independent model of the same grains):
    // docs/dem-vs-liggghts.md, 16 packings, cfddem runout 3.631 ± 0.069 (LIGGGHTS 3.638 ±
    // 0.075). The tolerance adds the DEM's own spread (2 s.d.) to the continuum's documented
    // numerical uncertainty at this resolution (docs/continuum.md): 3 % between 16 and 32
    // cells per L0, 5 % between its regularisations. docs/continuum.md records 3.48 (−4 %).
    // The whole band lies above Lube et al.'s (2005) channel fit 1.9 a^(2/3) = 3.02 (a = 2),
    // as a slab without side walls must.
    let (dem_mean, dem_sd) = (3.631, 0.069);
    let tolerance = 2.0 * dem_sd + (0.03 + 0.05) * dem_mean;
    assert!(
        (runout - dem_mean).abs() < tolerance,
        "runout {runout:.3}, DEM {dem_mean} ± {dem_sd}: allowed ± {tolerance:.3}"
    );
    assert!(dem_mean - tolerance > 1.9 * 2f64.powf(2.0 / 3.0));
    // Stopped inside the box (the box is 7.5 L0 long).
    assert!(front[100] < 0.29, "{runout}");
    assert!(
        (front[100] - front[90]).abs() < 0.01 * l0,
        "still moving: {:?}",
        &front[90..]
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let case = common::case_path("test_collapse_tiny.toml");
    let mut runs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("tiny_{threads}.nc"));
        let r = continuum(&[
            "--threads",
            threads,
            "run",
            case.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        runs.push((
            read_all_variables(&out).unwrap(),
            read_global_attributes(&out).unwrap(),
        ));
    }
    assert_eq!(runs[0].0, runs[1].0);
    let stable = |a: &[(String, String)]| -> Vec<(String, String)> {
        a.iter()
            .filter(|(n, _)| !VOLATILE_ATTRS.contains(&n.as_str()))
            .cloned()
            .collect()
    };
    assert_eq!(stable(&runs[0].1), stable(&runs[1].1));
}

#[test]
fn check_reports_grid_time_step_regularisation_and_ill_posed_range() {
    let case = common::case_path("collapse_dry_small.toml");
    let r = continuum(&["check", case.to_str().unwrap()]);
    assert!(r.status.success());
    let text = String::from_utf8_lossy(&r.stdout);
    for needle in [
        "grid: 120 x 40 cells",
        "time step",
        "regularisation: cap",
        "ill posed",
        "[0, 0.0194]",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn a_bad_key_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::case_path("test_collapse_tiny.toml")).unwrap();
    for (table, key) in [
        (
            "[continuum]\nregularisation = { model = \"cap\", max_viscosity = -1.0 }\n",
            "continuum.regularisation.max_viscosity",
        ),
        ("[continuum]\nresolutoin = 8\n", "resolutoin"),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, format!("{text}\n{table}")).unwrap();
        let r = continuum(&["check", path.to_str().unwrap()]);
        assert!(!r.status.success());
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(key), "{err}");
    }
}

/// Pins a leak: at 8 cells per L0 the air currents over the deposit carried traces of grain
/// fraction (diffused into the air by upwind fluxes) up through the open top, and the small
/// collapse lost 2.4e-6 of its grain mass by t = 1 s. The open top now passes no grains.
#[test]
fn coarse_collapse_loses_no_grains_through_the_open_top() {
    let (mut case, _) =
        grainlab::case::Case::from_file(common::case_path("collapse_dry_small.toml")).unwrap();
    case.continuum.resolution = Some(8);
    let grid = grainlab_continuum::run::grid(&case).unwrap();
    let setup = grainlab_continuum::run::collapse_setup(&case, &grid).unwrap();
    let config = grainlab_continuum::run::config(&case, &grid).unwrap();
    let mut m = grainlab_continuum::model::Model::new(setup, config).unwrap();
    m.open_gate();
    let m0 = m.grain_mass();
    while m.time < case.run.end_time {
        m.step(case.run.end_time - m.time).unwrap();
    }
    let change = (m.grain_mass() - m0) / m0;
    eprintln!("relative change of the grain mass at 8 cells per L0: {change:e}");
    assert!(change.abs() < 1e-9, "{change}");
}

/// The small collapse at 8 cells per L0 with `table` appended to its case file (a
/// `[continuum]` table), ending at `end` (s): the case and its model, the gate open.
fn coarse_model(table: &str, end: f64) -> (grainlab::case::Case, grainlab_continuum::model::Model) {
    let text = std::fs::read_to_string(common::case_path("collapse_dry_small.toml")).unwrap();
    // The case's own `[continuum]` table (its last) gives way to `table`.
    let text = text.split("\n[continuum]").next().unwrap();
    let text = text.replace("end_time = 1.0", &format!("end_time = {end}"));
    let case =
        grainlab::case::Case::from_toml(&format!("{text}\n[continuum]\nresolution = 8\n{table}\n"))
            .unwrap();
    let grid = grainlab_continuum::run::grid(&case).unwrap();
    let setup = grainlab_continuum::run::collapse_setup(&case, &grid).unwrap();
    let config = grainlab_continuum::run::config(&case, &grid).unwrap();
    let mut m = grainlab_continuum::model::Model::new(setup, config).unwrap();
    m.open_gate();
    (case, m)
}

/// [`coarse_model`] run to `end`: the front (m, on the computational grid) and φ per cell.
fn coarse_collapse(table: &str, end: f64) -> (f64, Vec<f64>) {
    let (case, mut m) = coarse_model(table, end);
    while m.time < end {
        m.step(end - m.time).unwrap();
    }
    let phi = m.solid_fraction();
    let grid = m.setup.grid;
    let front =
        grainlab::metrics::front_position(&grid, &phi, case.column.packing, case.mean_diameter());
    (front, phi)
}

/// The Δt ladder of the time schemes (docs/benchmarks.md, "Fewer steps: the continuum's time
/// scheme"): the small collapse at 8 cells per L0 to t = 0.3 s (mid-collapse) at Courant
/// numbers 0.5, 0.25 and 0.125 (no max_dt cap, Δt ramped from 2e-5 s), and the observed
/// order p = log2(e₁/e₂) of the differences e₁ = ‖φ(0.5) − φ(0.25)‖₁/‖φ‖₁,
/// e₂ = ‖φ(0.25) − φ(0.125)‖₁/‖φ‖₁ (e ∝ Δt^p for a scheme of order p). Both schemes are
/// first order (measured 0.96 and 0.95); the Picard re-solve (the viscosity of the new time
/// level) has 2.5 times the lagged viscosity's error at the same step (measured e₁ 4.7e-3
/// against 1.17e-2).
#[test]
fn euler_and_picard_converge_at_first_order_and_picard_errs_less() {
    let end = 0.3;
    let ramp = "max_dt = 1.0\ndt_ramp = { start = 2e-5, growth = 1.1 }";
    let ladder = |scheme: &str| {
        let runs: Vec<Vec<f64>> = [0.5, 0.25, 0.125]
            .iter()
            .map(|cfl| {
                let table =
                    format!("{ramp}\ncfl = {cfl}\ntime_scheme = {{ model = \"{scheme}\" }}");
                coarse_collapse(&table, end).1
            })
            .collect();
        let l1 = |a: &[f64], b: &[f64]| {
            a.iter().zip(b).map(|(a, b)| (a - b).abs()).sum::<f64>() / b.iter().sum::<f64>()
        };
        let (e1, e2) = (l1(&runs[0], &runs[1]), l1(&runs[1], &runs[2]));
        let order = (e1 / e2).log2();
        eprintln!("{scheme}: φ differences {e1:.3e}, {e2:.3e}: observed order {order:.2}");
        assert!((0.7..1.4).contains(&order), "{scheme}: order {order}");
        e1
    };
    let (euler, picard) = (ladder("euler"), ladder("picard"));
    assert!(picard < 0.5 * euler, "picard {picard:e}, euler {euler:e}");
}

/// With `step_cfl` (the model's `grain_cfl`) above `cfl` the momentum advection is
/// sub-cycled at `cfl`. The scene: a periodic channel with no grains (so the step is
/// `max_dt`) whose walls move with a uniform stream U that carries a cellular flow
/// ψ = a sin(2πx/L) sin(πz/H), a ≪ U L (its w is a shear wave). Over one period (the pattern
/// carried L), steps at the Courant number 2 give the w of steps at their sub-steps' Courant
/// number (6 sub-steps of 1/3 each; the same steps without sub-cycling) to 2 % of its norm
/// (measured 0.8 %: what is left is the splitting, the projection after 6 sub-steps or
/// after each),
/// while the same steps with the fluid's sub-cycling switched off run away within the
/// period. (The pattern is not kept exactly by either: the explicit advection slowly
/// amplifies a smooth mode at every Courant number, docs/continuum.md, "Momentum
/// advection".)
#[test]
fn advection_is_sub_cycled_when_step_cfl_exceeds_cfl() {
    use grainlab::fluid::{Boundaries, Boundary};
    use grainlab_continuum::model::{Model, Setup};
    let (nx, nz, h) = (32, 8, 1e-3);
    let g = Grid2 {
        nx,
        nz,
        dx: h,
        dz: h,
    };
    let (l, height, stream, a) = (nx as f64 * h, nz as f64 * h, 1.0, 1e-5);
    let psi = |x: f64, z: f64| a * (2.0 * PI * x / l).sin() * (PI * z / height).sin();
    // the steps of one period at the Courant number `courant`, sub-cycled or not
    let period = |courant: f64, sub_cycle: bool| {
        let dt = courant * h / stream;
        let mut config = common::glass_config(2e-3, 1e3, dt);
        if sub_cycle {
            config.grain_cfl = Some(courant);
        } else {
            // the Courant step of every face just above max_dt: max_dt sets the step
            config.cfl = 1.05 * courant;
        }
        let setup = Setup {
            grid: g,
            bc: Boundaries {
                left: Boundary::Periodic,
                right: Boundary::Periodic,
                bottom: Boundary::Wall { velocity: stream },
                top: Boundary::Wall { velocity: stream },
            },
            gravity: (0.0, 0.0),
            fraction: vec![0.0; g.len()],
            gate: None,
        };
        let mut m = Model::new(setup, config).unwrap();
        // the discretely divergence-free velocity of ψ at the corners
        for k in 0..nz {
            for i in 0..=nx {
                let (x, z) = (i as f64 * h, k as f64 * h);
                m.fluid.vel.u[g.idx_at(Location::FaceX, i, k)] =
                    stream + (psi(x, z + h) - psi(x, z)) / h;
            }
        }
        for k in 0..=nz {
            for i in 0..nx {
                let (x, z) = (i as f64 * h, k as f64 * h);
                m.fluid.vel.w[g.idx_at(Location::FaceZ, i, k)] = -(psi(x + h, z) - psi(x, z)) / h;
            }
        }
        let w0 = m.fluid.vel.w.clone();
        let steps = (nx as f64 / courant).round() as usize;
        let mut at_max_dt = 0;
        for _ in 0..steps {
            let r = m.step(f64::INFINITY)?;
            at_max_dt += usize::from((r.dt - dt).abs() < 1e-12 * dt);
        }
        assert!(
            !sub_cycle || at_max_dt == steps,
            "{at_max_dt} of {steps} at max_dt"
        );
        Ok::<_, grainlab_continuum::Error>((w0, m.fluid.vel.w, at_max_dt == steps))
    };
    let norm = |w: &[f64]| w.iter().map(|w| w * w).sum::<f64>().sqrt();
    let (w0, fine, all) = period(1.0 / 3.0, false).unwrap();
    assert!(all, "the steps at 1/3 are max_dt");
    let (_, sub, _) = period(2.0, true).unwrap();
    let diff: Vec<f64> = sub.iter().zip(&fine).map(|(a, b)| a - b).collect();
    let (gap, kept) = (norm(&diff) / norm(&fine), norm(&fine) / norm(&w0));
    eprintln!(
        "sub-cycled against steps at 1/3: {gap:.2e} of its norm (the pattern kept × {kept:.3})"
    );
    assert!(gap < 0.02, "{gap}");
    // the control: the same steps without the sub-cycling run away (the run stops, or the
    // flow's own Courant step falls below max_dt)
    match period(2.0, false) {
        Err(e) => eprintln!("without sub-cycling: {e}"),
        Ok((_, w, all)) => {
            let grown = norm(&w) / norm(&w0);
            eprintln!("without sub-cycling: w × {grown:.3e}, every step at max_dt: {all}");
            assert!(!all || grown > 10.0, "not run away: w × {grown}");
        }
    }
}

/// `solver.viscous_tolerance` is the viscous solve's stopping point and not the pressure's:
/// over the first 30 steps of the small collapse at 8 cells per L0 (Euler steps) every
/// viscous residual is at most 1e-4 and some are above the pressure's 1e-9, which every
/// pressure residual meets.
#[test]
fn the_viscous_solve_stops_at_its_own_tolerance() {
    let table = "solver = { tolerance = 1e-9, viscous_tolerance = 1e-4 }";
    let (_, mut m) = coarse_model(table, 1.0);
    let mut loose = 0;
    for _ in 0..30 {
        let r = m.step(f64::INFINITY).unwrap().fluid;
        let (viscous, pressure) = (r.viscous.solve.residual, r.projection.solve.residual);
        assert!(
            viscous <= 1e-4 && pressure <= 1e-9,
            "{viscous:e}, {pressure:e}"
        );
        loose += usize::from(viscous > 1e-9);
    }
    assert!(
        loose > 0,
        "every viscous solve went down to the pressure's tolerance"
    );
}
