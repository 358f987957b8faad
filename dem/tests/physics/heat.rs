//! Heat transfer between grains and fluid (`[heat]`, docs/heat.md), against solutions no one
//! here wrote:
//!
//! 1. a lone grain held in a uniform stream cools as exp(−t/τ), τ = m c_s/(h π d²), with h
//!    from Ranz & Marshall's (1952) or Gunn's (1978) Nusselt number evaluated here by hand
//!    (within 1 %, through the whole coupled loop: the fluid carries the grain's heat away);
//! 2. a fixed packed bed heated by a through-flow against Schumann's (1929) analytic
//!    solution (within 5 % of the temperature step, grains and fluid, two times);
//! 3. the exchange conserves energy (what the grains gain the fluid loses) with a Gaussian
//!    kernel and Boussinesq convection on, and the Boussinesq force lifts hot fluid;
//! 4. bad `[heat]` tables are refused naming the key.
use grainlab::case::Case;
use grainlab::closures::{build_nusselt, schumann, NusseltSpec};
use grainlab::fluid::{Boundaries, Boundary};
use grainlab::grid::Grid2;
use grainlab::kernel::{CellAverage, Gaussian, Kernel};
use grainlab::twophase::MomentumSource;
use grainlab_dem::cfd::{fluid_fraction, solid_fraction, VolumeAveragedFluid};
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::heat::{Heat, HeatParams};
use grainlab_dem::particles::Particles;
use std::f64::consts::PI;

const G: f64 = 9.81;
/// Soda-lime glass (Incropera & DeWitt table A.3, as the case file's defaults).
const RHO_S: f64 = 2500.0;
const C_S: f64 = 750.0;

fn water(k_f: f64) -> HeatParams {
    HeatParams {
        fluid_density: 1000.0,
        viscosity: 1e-3,
        fluid_conductivity: k_f,
        fluid_heat_capacity: 4182.0,
        grain_heat_capacity: C_S,
        boussinesq: None,
    }
}

/// A fluid fed through the floor at `u` (m/s), x periodic, open top, around the grains `p`.
fn stream(grid: &Grid2, w: f64, p: &Particles, u: f64) -> (VolumeAveragedFluid, Vec<f64>) {
    let eps = fluid_fraction(&solid_fraction(grid, &CellAverage, w, p));
    let bc = Boundaries {
        left: Boundary::Periodic,
        right: Boundary::Periodic,
        bottom: Boundary::WALL,
        top: Boundary::Open,
    };
    let f = VolumeAveragedFluid::with_boundaries(grid, &bc, 1000.0, 1e-3, -G, eps).unwrap();
    let inflow = (0..grid.len())
        .map(|c| if c < grid.nx { u / grid.dz } else { 0.0 })
        .collect();
    (f, inflow)
}

/// Steps the fluid (no momentum exchange: the grains are held) and the heat `steps` times.
#[allow(clippy::too_many_arguments)]
fn run(
    f: &mut VolumeAveragedFluid,
    heat: &mut Heat,
    p: &Particles,
    kernel: &dyn Kernel,
    w: f64,
    inflow: Option<&[f64]>,
    dt: f64,
    steps: usize,
    mut each: impl FnMut(usize, &Heat, &VolumeAveragedFluid),
) {
    let n = f.grid().len();
    for s in 0..steps {
        let eps = f.eps.clone();
        let mut src = MomentumSource::zeros(n);
        if let Some(b) = heat.buoyancy(&f.eps, f.gz) {
            src.z = b;
        }
        f.step_with_inflow(eps.clone(), &src, dt, inflow).unwrap();
        heat.step(p, f, kernel, w, &eps, dt).unwrap();
        each(s + 1, heat, f);
    }
}

#[test]
fn a_lone_grain_in_a_stream_cools_with_the_time_constant_of_its_nusselt_number() {
    // 2 mm glass grain held at the centre of a 1 cm cell, water at 0.05 m/s from below,
    // 10 K hotter than the stream.
    let (d, u, k_f) = (2e-3, 0.05, 0.598);
    let (h, w) = (0.01, 0.01);
    let grid = Grid2::new(3.0 * h, 10.0 * h, h);
    let p = Particles::new(
        vec![V3::new(1.5 * h, 0.5 * w, 5.5 * h)],
        vec![0.5 * d],
        RHO_S,
    );
    for spec in NusseltSpec::registry() {
        let (mut f, inflow) = stream(&grid, w, &p, u);
        let (t_in, t0) = (293.15, 303.15);
        let mut heat = Heat::new(build_nusselt(spec), water(k_f), 1, grid.len(), t0, t_in);
        heat.inlet = Some((inflow.clone(), t_in));
        // By hand: the interstitial stream at the grain, U/ε, ε = 1 − V/(A W) in its cell.
        let v = PI / 6.0 * d * d * d;
        let eps = 1.0 - v / (h * h * w);
        let re = 1000.0 * d * (u / eps) / 1e-3;
        let pr: f64 = 4182.0 * 1e-3 / k_f;
        let nu = match spec {
            // Ranz & Marshall (1952): 2 + 0.6 Re^½ Pr^⅓.
            NusseltSpec::RanzMarshall => 2.0 + 0.6 * re.sqrt() * pr.cbrt(),
            // Gunn (1978) with the superficial Re_s = ε Re.
            NusseltSpec::Gunn => {
                let rs = eps * re;
                (7.0 - 10.0 * eps + 5.0 * eps * eps) * (1.0 + 0.7 * rs.powf(0.2) * pr.cbrt())
                    + (1.33 - 2.4 * eps + 1.2 * eps * eps) * rs.powf(0.7) * pr.cbrt()
            }
        };
        let tau = RHO_S * v * C_S / (nu * k_f / d * PI * d * d);
        let dt = 2e-3;
        let steps = (3.0 * tau / dt) as usize;
        let mut worst = 0.0_f64;
        run(
            &mut f,
            &mut heat,
            &p,
            &CellAverage,
            w,
            Some(&inflow),
            dt,
            steps,
            |s, h, _| {
                let t = s as f64 * dt;
                let theta = (h.grains[0] - t_in) / (t0 - t_in);
                let measured = -t / theta.ln();
                worst = worst.max((measured / tau - 1.0).abs());
            },
        );
        let rise = heat.fluid.iter().fold(0.0_f64, |m, t| m.max(t - t_in));
        println!(
            "{spec:?}: Re = {re:.1}, Pr = {pr:.2}, Nu = {nu:.3}, tau = {tau:.4} s; worst |tau_measured/tau - 1| over 3 tau = {worst:.2e}; largest fluid warming {rise:.3e} K"
        );
        assert!(worst < 0.01, "{spec:?}: {worst}");
        assert!(rise > 0.0, "the fluid took no heat");
    }
}

#[test]
fn a_packed_bed_heated_by_a_through_flow_follows_schumann() {
    // 1 mm glass grains on a simple cubic lattice (ε = 1 − π/6), 27 per 3 mm cell, 40 cells
    // deep from the floor; water-like fluid (k_f = 0.1 W/m/K, so that the bed is ~8 transfer
    // units long: ξ_L = h a L/(ρ_f c_f U)) at 0.05 m/s, 10 K hotter than the bed.
    let (d, u, k_f) = (1e-3, 0.05, 0.1);
    let (per, layers, nx) = (1usize, 120usize, 2usize);
    let h = per as f64 * d;
    let grid = Grid2::new(nx as f64 * h, (layers + 5) as f64 * h, h);
    let w = h;
    let mut x = Vec::new();
    for k in 0..per * layers {
        for i in 0..per * nx {
            for j in 0..per {
                x.push(V3::new(
                    (i as f64 + 0.5) * d,
                    (j as f64 + 0.5) * d,
                    (k as f64 + 0.5) * d,
                ));
            }
        }
    }
    let n = x.len();
    let p = Particles::new(x, vec![0.5 * d; n], RHO_S);
    let (mut f, inflow) = stream(&grid, w, &p, u);
    let (t0, t_in) = (293.15, 303.15);
    let mut heat = Heat::new(
        build_nusselt(NusseltSpec::Gunn),
        water(k_f),
        n,
        grid.len(),
        t0,
        t0,
    );
    heat.inlet = Some((inflow.clone(), t_in));
    // The bed's exchange coefficient h a by hand (Gunn 1978, Re_s = ρ U d/η).
    let eps = 1.0 - PI / 6.0;
    let pr: f64 = 4182.0 * 1e-3 / k_f;
    let rs = 1000.0 * u * d / 1e-3;
    let nu = (7.0 - 10.0 * eps + 5.0 * eps * eps) * (1.0 + 0.7 * rs.powf(0.2) * pr.cbrt())
        + (1.33 - 2.4 * eps + 1.2 * eps * eps) * rs.powf(0.7) * pr.cbrt();
    let ha = nu * k_f / d * 6.0 * (1.0 - eps) / d;
    let xi_l = ha * layers as f64 * h / (1000.0 * 4182.0 * u);
    let dt = 2e-3;
    // Schumann's θ_f jumps by e^{−ξ} at the front (τ = 0), which no grid resolves: the
    // profiles are compared once the front is past ξ = 4.6 (a jump below 1 %), at 0.8 s and
    // 1 s; the 0.5 s profile (jump 3 % at ξ = 3.6) is printed, not asserted.
    let checks = [250usize, 400, 500];
    let mut worst = [0.0_f64; 3];
    run(
        &mut f,
        &mut heat,
        &p,
        &CellAverage,
        w,
        Some(&inflow),
        dt,
        500,
        |s, ht, fl| {
            let Some(which) = checks.iter().position(|&c| c == s) else {
                return;
            };
            let t = s as f64 * dt;
            let mut sums = vec![(0.0, 0usize); layers];
            for (i, xi) in p.x.iter().enumerate() {
                let k = (xi.z / h) as usize;
                sums[k].0 += ht.grains[i];
                sums[k].1 += 1;
            }
            for (k, (sum, count)) in sums.iter().enumerate() {
                let z = fl.grid().zc(k);
                let (xi, tau) = schumann::variables(z, t, ha, 1000.0 * 4182.0, RHO_S * C_S, u, eps);
                let solid = (sum / *count as f64 - t0) / (t_in - t0);
                let fluid = (0..nx)
                    .map(|i| (ht.fluid[grid.idx(i, k)] - t0) / (t_in - t0))
                    .sum::<f64>()
                    / nx as f64;
                let (es, ef) = (
                    (solid - schumann::solid(xi, tau)).abs(),
                    (fluid - schumann::fluid(xi, tau)).abs(),
                );
                if k % 24 == 0 {
                    println!(
                    "t = {t:.2} s, z = {z:.4} m (xi = {xi:.2}, tau = {tau:.2}): solid {solid:.4} vs {:.4}, fluid {fluid:.4} vs {:.4}",
                    schumann::solid(xi, tau),
                    schumann::fluid(xi, tau)
                );
                }
                worst[which] = worst[which].max(es).max(ef);
            }
        },
    );
    println!(
        "Schumann bed: Nu = {nu:.2}, h a = {ha:.3e} W/m3/K, xi_L = {xi_l:.2}; largest |theta - theta_Schumann| over the bed at t = 0.5, 0.8, 1.0 s: {worst:.4?}"
    );
    assert!(xi_l > 4.0 && xi_l < 15.0, "{xi_l}");
    assert!(worst[1] < 0.05 && worst[2] < 0.05, "{worst:?}");
}

#[test]
fn the_exchange_conserves_energy_and_hot_fluid_rises() {
    // Closed sides, open top, a fluid at rest over a layer of hot grains; Gaussian kernel,
    // Boussinesq on: every joule the grains give is in the fluid or left through the top.
    let d = 2e-3;
    let h = 3.0 * d;
    let grid = Grid2::new(8.0 * h, 8.0 * h, h);
    let w = h;
    let mut x = Vec::new();
    for k in 0..6 {
        for i in 0..9 {
            for j in 0..3 {
                x.push(V3::new(
                    (i as f64 + 0.5) * d + 0.015,
                    (j as f64 + 0.5) * d,
                    (k as f64 + 0.5) * d + 0.005,
                ));
            }
        }
    }
    let n = x.len();
    let p = Particles::new(x, vec![0.5 * d; n], RHO_S);
    let kernel = Gaussian::new(d);
    for beta in [0.0, 2e-4] {
        let eps = fluid_fraction(&solid_fraction(&grid, &kernel, w, &p));
        let mut f = VolumeAveragedFluid::new(&grid, 1000.0, 1e-3, -G, eps).unwrap();
        let mut params = water(0.598);
        params.boussinesq = Some((beta, 293.15));
        let mut heat = Heat::new(
            build_nusselt(NusseltSpec::Gunn),
            params,
            n,
            grid.len(),
            343.15,
            293.15,
        );
        let e0 = heat.energy(&p, &grid, &f.eps, w);
        let (mut gained, mut inflow, mut defect, mut worst) = (0.0, 0.0, 0.0, 0.0_f64);
        let grains0: f64 = (0..n).map(|i| p.m[i] * C_S * heat.grains[i]).sum();
        run(
            &mut f,
            &mut heat,
            &p,
            &kernel,
            w,
            None,
            5e-3,
            200,
            |_, ht, fl| {
                gained += ht.last.to_grains;
                inflow += ht.last.inflow;
                defect += ht.last.defect;
                let e = ht.energy(&p, &grid, &fl.eps, w);
                worst = worst.max((e - e0 - inflow - defect).abs());
            },
        );
        let grains: f64 = (0..n).map(|i| p.m[i] * C_S * heat.grains[i]).sum();
        let (a, b) = f.fluid.vel.max_speeds();
        println!(
            "beta = {beta:e}: grains gave {:.4e} J, left through the top {:.3e} J, largest energy error {worst:.3e} J (continuity defect {defect:.3e} J); grain energy change vs reported heat {:.3e}; max |u|, |w| = {a:.3e}, {b:.3e} m/s",
            -gained,
            -inflow,
            (grains - grains0 - gained).abs()
        );
        assert!(gained < -1.0, "the hot grains gave no heat: {gained}");
        assert!(worst < 1e-9 * gained.abs(), "{worst} vs {gained}");
        assert!(defect.abs() < 1e-9 * gained.abs(), "{defect} vs {gained}");
        assert!(defect < 1e-9 * gained.abs(), "{defect} vs {gained}");
        assert!((grains - grains0 - gained).abs() < 1e-9 * gained.abs());
        assert!(heat
            .fluid
            .iter()
            .all(|t| *t >= 293.15 - 1e-9 && *t <= 343.15 + 1e-9));
        if beta == 0.0 {
            assert!(
                a < 1e-12 && b < 1e-12,
                "a fluid without buoyancy stays at rest"
            );
        } else {
            // The warm plume above the grains rises.
            let k = 3;
            let (i0, i1) = ((0.015 / h) as usize, ((0.015 + 9.0 * d) / h) as usize);
            let mid = (i0 + i1) / 2;
            assert!(f.w_face(mid, k) > 1e-6, "{}", f.w_face(mid, k));
        }
    }
}

#[test]
fn bad_heat_tables_are_refused_by_key() {
    let dry = include_str!("../../../cases/collapse_dry_small.toml");
    let wet = dry.replace("medium = \"none\"", "medium = \"water\"");
    let ok = Case::from_toml(&format!("{wet}\n[heat]\nmodel = \"gunn1978\"\n")).unwrap();
    let t = ok.heat.as_ref().unwrap().thermal(ok.fluid.medium).unwrap();
    assert_eq!(
        (t.fluid_conductivity, t.grain_heat_capacity),
        (0.598, 750.0)
    );
    assert!(Case::from_toml(&wet).unwrap().heat.is_none());
    for (text, key) in [
        (format!("{dry}\n[heat]\nmodel = \"gunn1978\"\n"), "heat"),
        (format!("{wet}\n[heat]\nmodel = \"gunn\"\n"), "gunn"),
        (format!("{wet}\n[heat]\nmodel = \"gunn1978\"\nconductivity = 1.0\n"), "conductivity"),
        (
            format!("{wet}\n[heat]\nmodel = \"gunn1978\"\ngrain_conductivity = -1.0\n"),
            "heat.grain_conductivity",
        ),
        (
            format!("{wet}\n[heat]\nmodel = \"gunn1978\"\nfluid_temperature = 0.0\n"),
            "heat.fluid_temperature",
        ),
        (
            format!("{wet}\n[heat]\nmodel = \"gunn1978\"\nboussinesq = {{ beta = 2e-4, t_ref = -3.0 }}\n"),
            "heat.boussinesq.t_ref",
        ),
        (
            format!("{wet}\n[heat]\nmodel = \"gunn1978\"\nboussinesq = {{ beta = 2e-4 }}\n"),
            "t_ref",
        ),
        (
            format!(
                "{}\n[heat]\nmodel = \"ranz_marshall1952\"\n",
                dry.replace(
                    "medium = \"none\"",
                    "medium = \"custom\"\ndensity = 1000.0\nviscosity = 1e-3"
                )
            ),
            "heat.fluid_conductivity",
        ),
        (
            format!("{}\n[heat]\nmodel = \"gunn1978\"\n", dry.replace("medium = \"none\"", "medium = \"air\"")),
            "dry",
        ),
    ] {
        let e = Case::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains(key), "{key}: {e}");
    }
}
