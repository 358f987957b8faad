//! The two-fluid continuum (grainlab_continuum::two_fluid) against what no one here wrote:
//!
//! - hindered settling of a uniform suspension against Richardson & Zaki (1954), with the
//!   lone grain's terminal velocity solved independently from the drag law (10 %);
//! - a fixed bed with up-flow against Ergun's (1952) pressure drop (1 %);
//! - a packed immersed bed at rest stays at rest (velocities < 1e-10 m/s) with zero excess
//!   pore pressure;
//! - mass of each phase conserved to 1e-10 in an immersed collapse;
//! - the dry limit: the two-fluid model in air gives the one-phase model's runout within 3 %
//!   on `collapse_dry_small`.

use crate::common;
use grainlab::case::Case;
use grainlab::closures::reference::{
    ergun_pressure_gradient, richardson_zaki_exponent, terminal_velocity,
};
use grainlab::closures::{self, suspension, DragSpec};
use grainlab::fluid::{Boundaries, Boundary, SolverParams, Velocity};
use grainlab::grid::{Grid2, Location};
use grainlab_continuum::model::{Model, Setup};
use grainlab_continuum::two_fluid::{self, mobility, Medium, PoreInput, PorePressure};

const D: f64 = 1e-3;
const RHO_S: f64 = 2500.0;
/// The viscous liquid of cfddem's settling test (dem/tests/physics/cfd_suspensions.rs).
const FLUID: (f64, f64) = (1000.0, 0.05);
const G: f64 = 9.81;

fn params(drag: &DragSpec, fluid: (f64, f64)) -> two_fluid::Params {
    two_fluid::Params {
        drag: closures::build(drag),
        medium: Medium {
            diameter: D,
            fluid_density: fluid.0,
            fluid_viscosity: fluid.1,
        },
        grain_density: RHO_S,
        contact_fraction: 0.5,
        dilatancy: None,
        suspension: suspension::build(&suspension::SuspensionSpec::Einstein1906 {}).unwrap(),
    }
}

/// Glass beads of `D` in `fluid` (the tests' common config with that fluid).
fn config(fluid: (f64, f64), max_dt: f64) -> grainlab_continuum::model::Config {
    let mut c = common::glass_config(D, 1e3, max_dt);
    c.mixture.rho_fluid = fluid.0;
    c.mixture.eta_fluid = fluid.1;
    c
}

/// A column two cells wide (periodic in x), `nz` cells of `dz`, open top, the material filling
/// the `filled` lowest cells at packing `phi`.
fn column(nz: usize, dz: f64, filled: usize, phi: f64, fluid: (f64, f64), max_dt: f64) -> Model {
    let grid = Grid2 {
        nx: 2,
        nz,
        dx: dz,
        dz,
    };
    let fraction = (0..grid.len())
        .map(|j| if j / grid.nx < filled { 1.0 } else { 0.0 })
        .collect();
    let setup = periodic(grid, fraction, (0.0, -G));
    let drag = DragSpec::DiFelice {};
    Model::two_fluid(setup, config(fluid, max_dt), params(&drag, fluid), phi).unwrap()
}

/// The scene periodic in x, a floor below and an open top, without gate.
fn periodic(grid: Grid2, fraction: Vec<f64>, gravity: (f64, f64)) -> Setup {
    Setup {
        grid,
        bc: Boundaries {
            left: Boundary::Periodic,
            right: Boundary::Periodic,
            bottom: Boundary::WALL,
            top: Boundary::Open,
        },
        gravity,
        fraction,
        gate: None,
    }
}

/// Mean grain velocity w_s of the cells `k0..k1` (m/s).
fn mean_grain_w(m: &Model, k0: usize, k1: usize) -> f64 {
    let g = &m.setup.grid;
    let (_, w) = m.centre_velocity();
    let cells: Vec<usize> = (k0..k1)
        .flat_map(|k| (0..g.nx).map(move |i| (i, k)))
        .map(|(i, k)| g.idx(i, k))
        .collect();
    cells.iter().map(|&j| w[j]).sum::<f64>() / cells.len() as f64
}

/// The suspension at φ settles at Richardson & Zaki's u_t (1 − φ)^n: the middle third of a
/// column 40 cells of 1 mm high, sampled over 0.1–0.3 s (after the drag relaxation time,
/// before the sediment from the floor or the clear fluid from the top reach it); u_t is the lone
/// grain's terminal velocity of the drag law solved on its own (closures::reference), n of
/// Richardson–Zaki at its Reynolds number. cfddem's test of the same suspension:
/// dem/tests/physics/cfd_suspensions.rs.
#[test]
fn hindered_settling_follows_richardson_zaki() {
    let law = closures::build(&DragSpec::DiFelice {});
    let u_t = terminal_velocity(law.as_ref(), D, RHO_S, FLUID.0, FLUID.1, 1.0, G);
    let n = richardson_zaki_exponent(FLUID.0 * D * u_t / FLUID.1);
    for phi in [0.1, 0.2, 0.3, 0.4] {
        let mut m = column(48, 1e-3, 40, phi, FLUID, 2e-3);
        while m.time < 0.1 {
            m.step(0.1 - m.time).unwrap();
        }
        let (mut sum, mut samples) = (0.0, 0);
        while m.time < 0.3 - 1e-12 {
            m.step(0.01).unwrap();
            sum += mean_grain_w(&m, 13, 27);
            samples += 1;
        }
        let ratio = -sum / samples as f64 / u_t;
        let rz = (1.0 - phi).powf(n);
        println!("phi = {phi}: u/u_t = {ratio:.4}, Richardson-Zaki {rz:.4} (n = {n:.3})");
        assert!(
            (ratio / rz - 1.0).abs() < 0.1,
            "phi = {phi}: {ratio} vs {rz}"
        );
    }
}

/// A bed of solid fraction 0.6, 20 cells high, with a superficial up-flow U through the floor:
/// the pore-pressure stage (Darcy flux with the drag law's mobility) gives the pressure drop
/// Δp = (p_e at the floor − 0 at the top) of Ergun's equation, with the Gidaspow law (Ergun
/// below ε = 0.8), to 1 %, and the flux U through every face.
#[test]
fn fixed_bed_pressure_drop_is_erguns() {
    let (nz, dz, phi) = (20, 1e-3, 0.6);
    let grid = Grid2 {
        nx: 3,
        nz,
        dx: dz,
        dz,
    };
    let bc = Boundaries::open_box();
    let medium = Medium {
        diameter: D,
        fluid_density: 1000.0,
        fluid_viscosity: 1e-3,
    };
    let law = closures::build(&DragSpec::Gidaspow {});
    for u in [1e-4, 1e-3, 5e-3] {
        // Slip of the steady flow, so that β is evaluated where Ergun is.
        let mut q = Velocity::zeros(&grid);
        for k in 1..nz {
            for i in 0..grid.nx {
                q.w[grid.idx_at(Location::FaceZ, i, k)] = u;
            }
        }
        let phis = vec![phi; grid.len()];
        let phi_f = mobility::face_fractions(&grid, &bc, &phis);
        let mob = mobility::face_mobility(&grid, &phi_f, &q, &medium, law.as_ref(), 1e9);
        let zero_x = vec![0.0; grid.len_at(Location::FaceX)];
        let zero_z = vec![0.0; grid.len_at(Location::FaceZ)];
        let inflow = vec![u; grid.nx];
        let fixed = vec![None; grid.len()];
        let dilation = vec![0.0; grid.len()];
        let mut pore = PorePressure::new(&grid, &bc).unwrap();
        let mut p = vec![0.0; grid.len()];
        let mut flux = Velocity::zeros(&grid);
        let inp = PoreInput {
            mobility: (&mob.0, &mob.1),
            explicit: (&zero_x, &zero_z),
            dilation: &dilation,
            stiffness: None,
            fixed: &fixed,
            blocked: None,
            inflow: Some(&inflow),
        };
        pore.solve(&inp, &SolverParams::default(), &mut p, &mut flux)
            .unwrap();
        // The floor cell's centre is dz/2 above the floor: extrapolate the linear profile.
        let gradient = (p[grid.idx(1, 0)] - p[grid.idx(1, 1)]) / dz;
        let floor = p[grid.idx(1, 0)] + 0.5 * dz * gradient;
        let drop = floor / (nz as f64 * dz);
        let ergun = ergun_pressure_gradient(1.0 - phi, D, 1000.0, 1e-3, u);
        println!("U = {u:e} m/s: dp/L = {drop:.6e} Pa/m, Ergun {ergun:.6e}");
        assert!((drop / ergun - 1.0).abs() < 0.01, "{drop} vs {ergun}");
        for k in 0..=nz {
            let w = flux.w[grid.idx_at(Location::FaceZ, 1, k)];
            assert!((w - u).abs() < 1e-9 * u, "face {k}: {w}");
        }
    }
}

/// A packed bed (φ = 0.6) under water, filling 12 of 16 cells, with no gate: from its
/// hydrostatic start every velocity stays below 1e-10 m/s and the excess pore pressure below
/// 1e-6 Pa over 200 steps; the grains' contact pressure at the floor is their buoyant weight.
#[test]
fn immersed_bed_stays_at_rest() {
    let water = (1000.0, 1e-3);
    let mut m = column(16, 1e-3, 12, 0.6, water, 1e-3);
    for _ in 0..200 {
        m.step(1.0).unwrap();
    }
    let t = m.two.as_ref().unwrap();
    let worst = |v: &Velocity| v.u.iter().chain(&v.w).fold(0.0_f64, |a, b| a.max(b.abs()));
    let (mixture, grains) = (worst(&m.fluid.vel), worst(&t.state.grains));
    let excess = t.state.p_excess.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    println!("|u| {mixture:e}, |u_s| {grains:e}, |p_e| {excess:e}");
    assert!(mixture < 1e-10 && grains < 1e-10, "{mixture} {grains}");
    assert!(excess < 1e-6, "{excess}");
    let p_s = t.contact_pressure(&m.fluid.p);
    let g = &m.setup.grid;
    let buoyant = 0.6 * (RHO_S - water.0) * G * (12e-3 - g.zc(0));
    let floor = p_s[g.idx(0, 0)];
    assert!((floor / buoyant - 1.0).abs() < 1e-6, "{floor} vs {buoyant}");
}

/// An immersed collapse (the shipped collapse_water_loose case, coarse): the grain volume
/// Σ φ A is conserved to 1e-10 over 300 steps, and the fluid's, Σ (1 − φ) A minus what left
/// through the open top, with it (the mixture is incompressible and the grid fixed).
#[test]
fn immersed_collapse_conserves_each_phase() {
    let text = std::fs::read_to_string(common::case_path("collapse_water_loose.toml")).unwrap();
    let text = text.replace("[coupling]", "[continuum]\nresolution = 8\n\n[coupling]");
    let case = Case::from_toml(&text).unwrap();
    let mut m = grainlab_continuum::run::model(&case).unwrap();
    m.open_gate();
    let g = m.setup.grid;
    let solid = |m: &Model| m.two.as_ref().unwrap().state.phi.iter().sum::<f64>() * g.cell_area();
    let (s0, mut outflow) = (solid(&m), 0.0);
    let fluid0 = g.len() as f64 * g.cell_area() - s0;
    for _ in 0..300 {
        let r = m.step(1.0).unwrap();
        // Fluid through the open top (the mixture's flux there is the fluid's: no grains).
        outflow += (0..g.nx)
            .map(|i| m.fluid.vel.w[g.idx_at(Location::FaceZ, i, g.nz)] * g.dx)
            .sum::<f64>()
            * r.dt;
    }
    let s1 = solid(&m);
    let fluid1 = g.len() as f64 * g.cell_area() - s1;
    println!("solid {s0:e} -> {s1:e}, fluid {fluid0:e} -> {fluid1:e}, out {outflow:e}");
    assert!(((s1 - s0) / s0).abs() < 1e-10, "{s0} -> {s1}");
    assert!(((fluid1 + outflow - fluid0) / fluid0).abs() < 1e-10);
    assert!(m.time > 0.05);
}

/// The dry limit: `collapse_dry_small` through the two-fluid model gives the one-phase
/// model's runout within 3 % (both at 8 cells per L0 and to 0.6 s, to keep the test short),
/// in an ambient
/// of air's viscosity and 1e-3 of its density. Not in air itself: the one-phase model counts
/// the ambient's hydrostatic pressure ρ_f g (H − z) as grain pressure (its μ p reads the
/// mixture's p), which at the front's thin layer is a few per cent of the grains' own weight
/// and shortens its runout (2.99 in air against 3.32 in the lighter ambient, measured); the
/// two-fluid model's contact pressure excludes it (3.23 in air, 3.38 in the lighter ambient):
/// docs/two-fluid.md.
#[test]
fn dry_limit_matches_the_one_phase_runout() {
    let text = std::fs::read_to_string(common::case_path("collapse_dry_small.toml")).unwrap();
    // The case's own `[continuum]` table (its last: its time step) gives way to the one here.
    let text = text.split("\n[continuum]").next().unwrap();
    let runout = |phases: &str| {
        let t =
            format!("{text}\n[continuum]\nresolution = 8\nphases = {{ model = \"{phases}\" }}\n");
        // The front stops by 0.5 s (runout 2.995 at 0.5 s, 2.994 at 1 s in air).
        let t = t.replace("end_time = 1.0 ", "end_time = 0.6 ").replace(
            "medium = \"none\"",
            "medium = \"custom\"\ndensity = 1.2e-3\nviscosity = 1.8e-5\n",
        );
        let case = Case::from_toml(&t).unwrap();
        assert_eq!(case.continuum.two_fluid(&case), phases == "two_fluid");
        let opts = grainlab_continuum::run::RunOptions {
            quiet: true,
            no_output: true,
            ..Default::default()
        };
        let info =
            grainlab_continuum::run::run(&case, &t, std::path::Path::new("unused.nc"), &opts)
                .unwrap();
        (info.front - case.column.length) / case.column.length
    };
    let (one, two) = (runout("one_phase"), runout("two_fluid"));
    println!("runout: one-phase {one:.4}, two-fluid {two:.4}");
    assert!((two / one - 1.0).abs() < 0.03, "{two} vs {one}");
}

/// Steady μ(I) flow of a saturated grain layer of depth h down a plane inclined at θ, the
/// liquid filling it up to the open top (Cassar, Nicolas & Pouliquen 2005's submarine flows):
/// the grains' contact pressure is their buoyant weight p_s = φ Δρ g cos θ (h − z) and the
/// shear stress the mixture's τ = ρ_m g sin θ (h − z), carried by the grains' μ(I) p_s and the
/// interstitial liquid's η_e |γ̇| (η_e = η_f (1 + 2.5 φ_c), the model's Einstein viscosity at
/// its contact fraction φ_c = 0.5):
///
/// ```text
/// μ(I) p_s + η_e γ̇ = τ,   I = γ̇ d / sqrt(p_s/ρ_s),   u(z) = ∫₀^z γ̇,
/// ```
///
/// solved here depth by depth (bisection) and integrated (10⁴ trapezoids); without η_e it is
/// the Bagnold profile with μ = ρ_m tan θ/(φ Δρ), (2/3)(I/d) sqrt(φ Δρ g cos θ/ρ_s)
/// (h^{3/2} − (h − z)^{3/2}). That is the mixture velocity; the liquid seeps down-slope
/// through the grains at the Darcy flux q that Ergun's equation gives for the pressure
/// gradient ρ_f g sin θ (Gidaspow drag), so the grains move at u − q. Errors against both, at
/// 16 and 32 cells, after 32 s from rest (the spin-up time of a perturbation is
/// h² ρ_m/(∂τ/∂γ̇) ≈ 5 s here: the buoyant weight makes the layer softer than the dry one of
/// continuum/tests/physics/bagnold.rs, whose bounds these are).
#[test]
fn bagnold_profile_of_a_saturated_layer() {
    let (h, theta, water) = (0.02_f64, 13.5_f64.to_radians(), (1000.0, 1e-3));
    let phi = 0.6;
    let (rho_m, buoyant) = (phi * RHO_S + (1.0 - phi) * water.0, phi * (RHO_S - water.0));
    let eta_e = water.1 * (1.0 + 2.5 * 0.5);
    let law = grainlab::rheology::jop2006::MuI {
        mu_s: grainlab::rheology::spec::GLASS_MU_S,
        mu_2: grainlab::rheology::spec::GLASS_MU_2,
        i0: grainlab::rheology::spec::GLASS_I0,
    };
    use grainlab::rheology::FrictionLaw;
    let shear_rate = |z: f64| {
        let (p, tau) = (
            buoyant * G * theta.cos() * (h - z),
            rho_m * G * theta.sin() * (h - z),
        );
        let stress = |g: f64| law.mu_at(g * D / (p / RHO_S).sqrt()) * p + eta_e * g;
        let (mut lo, mut hi) = (0.0, 1e4);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if stress(mid) > tau {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let exact = |z: f64| {
        let n = 10_000;
        let dz = z / n as f64;
        (0..n)
            .map(|j| 0.5 * (shear_rate(j as f64 * dz) + shear_rate((j + 1) as f64 * dz)) * dz)
            .sum::<f64>()
    };
    let i = shear_rate(0.0) * D / (buoyant * G * theta.cos() * h / RHO_S).sqrt();
    // Ergun's superficial velocity under the gradient ρ_f g sin θ (bisection).
    let drive = water.0 * G * theta.sin();
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ergun_pressure_gradient(1.0 - phi, D, water.0, water.1, mid) > drive {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let seepage = 0.5 * (lo + hi);
    let error = |n: usize| {
        let grid = Grid2 {
            nx: 2,
            nz: n,
            dx: h,
            dz: h / n as f64,
        };
        let setup = periodic(
            grid,
            vec![1.0; grid.len()],
            (G * theta.sin(), -G * theta.cos()),
        );
        let p = params(&DragSpec::Gidaspow {}, water);
        let mut m = Model::two_fluid(setup, config(water, 1e-2), p, phi).unwrap();
        let t_end = 32.0;
        while m.time < t_end {
            m.step(t_end - m.time).unwrap();
        }
        let us = exact(h);
        let (mut mixture, mut grains) = (0.0_f64, 0.0_f64);
        let t = m.two.as_ref().unwrap();
        for k in 0..n {
            let f = grid.idx_at(Location::FaceX, 0, k);
            let z = grid.zc(k);
            mixture = mixture.max((m.fluid.vel.u[f] - exact(z)).abs() / us);
            let q = m.fluid.vel.u[f] - t.state.grains.u[f];
            grains = grains.max((q - seepage).abs() / seepage);
        }
        (mixture, grains)
    };
    let (coarse, fine) = (error(16), error(32));
    let order = (coarse.0 / fine.0).log2();
    println!("I = {i:.4}, seepage {seepage:.4e} m/s; errors 16: {coarse:?}, 32: {fine:?}, order {order:.2}");
    assert!(fine.0 < 0.02 && order > 1.3, "{coarse:?} {fine:?}");
    assert!(
        coarse.1 < 0.01 && fine.1 < 0.01,
        "seepage {coarse:?} {fine:?}"
    );
}

/// Rondon, Pouliquen & Aussillous (2011)'s contrast, on their scene
/// (cases/collapse_rondon_{loose,dense}.toml) coarsened to 8 cells per L0 and cut at 0.3 s:
/// the loose column (φ0 = 0.55 < φ_c) compacts, expels liquid and runs (positive basal excess
/// pore pressure), the dense one (φ0 = 0.60 > φ_c) dilates, sucks liquid in and creeps
/// (negative); the loose front is ahead. docs/two-fluid.md has the full runs.
#[test]
fn rondon_loose_expels_and_runs_dense_sucks_and_creeps() {
    let run = |kind: &str| {
        let text =
            std::fs::read_to_string(common::case_path(&format!("collapse_rondon_{kind}.toml")))
                .unwrap();
        let text = text
            .replace("resolution = 24", "resolution = 8")
            .replace("grid_spacing = 2.5e-3", "grid_spacing = 7.5e-3");
        let case = Case::from_toml(&text).unwrap();
        let mut m = grainlab_continuum::run::model(&case).unwrap();
        m.open_gate();
        while m.time < 0.3 {
            m.step(0.3 - m.time).unwrap();
        }
        let t = m.two.as_ref().unwrap();
        let p_b = t.basal_excess(&m.setup.grid, case.column.length);
        let g = &m.setup.grid;
        let phi = &t.state.phi;
        // The farthest cell holding grains at half the initial packing or more.
        let front = (0..g.len())
            .filter(|&j| phi[j] >= 0.5 * case.column.packing)
            .map(|j| g.xc(j % g.nx) + 0.5 * g.dx)
            .fold(0.0_f64, f64::max);
        (p_b, (front - case.column.length) / case.column.length)
    };
    let (loose, dense) = (run("loose"), run("dense"));
    println!(
        "at 0.3 s: loose p_b {:.1} Pa, runout {:.3}; dense p_b {:.1} Pa, runout {:.3}",
        loose.0, loose.1, dense.0, dense.1
    );
    assert!(loose.0 > 0.0 && dense.0 < 0.0, "{loose:?} {dense:?}");
    assert!(
        loose.1 > 2.0 * dense.1.max(0.0) && loose.1 > 0.5,
        "{loose:?} {dense:?}"
    );
}
