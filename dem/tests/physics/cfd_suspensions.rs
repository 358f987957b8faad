//! Free grains in the coupled volume-averaged fluid (Patankar on both sides): hindered settling
//! against Richardson & Zaki (1954) and the onset of fluidisation against Ergun (1952), with
//! each coupling of [`COUPLINGS`]: the per-interval Patankar scheme with the fluid projection
//! (the earlier default) and the default `patankar_step` scheme with the mixture projection.
//!
//! Scene: 1 mm glass beads (2500 kg/m³) in a viscous liquid (1000 kg/m³, 0.05 Pa s), so that
//! the lone grain's terminal Reynolds number is ≈ 0.3 (the viscous regime of both laws); a box
//! with side walls, a floor and an open top, a y-periodic slab of 3 lattice spacings; coupling
//! cells of 3 d, the Gaussian exchange kernel of σ = d, free-slip fluid walls (the laws are for
//! unbounded suspensions: Richardson & Zaki's wall term d/D is left out on both sides).
//!
//! The grains start on a jittered simple cubic lattice of spacing a = d (π/6φ)^(1/3): the
//! suspension is uniform at solid fraction φ from the first step.

use crate::coupling_common::{coupler, grains_in_slab, Dem};
use grainlab::closures::reference::{
    ergun_minimum_fluidisation, richardson_zaki_exponent, terminal_velocity, wen_yu_velocity,
};
use grainlab::closures::{self, DragSpec, ProjectionSpec, SchemeSpec};
use grainlab::fluid::{Boundaries, Slip};
use grainlab::grid::Grid2;
use grainlab::kernel::Gaussian;
use grainlab::rng::SplitMix64;
use grainlab_dem::cfd::{fluid_fraction, solid_fraction, Immersed, VolumeAveragedFluid};
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::Coupler;
use grainlab_dem::system::Wall;
use rayon::prelude::*;

const D: f64 = 1e-3;
const RHO_S: f64 = 2500.0;
/// The viscous liquid of the settling test (1000 kg/m³, 0.05 Pa s).
const FLUID: (f64, f64) = (1000.0, 0.05);
/// Water, for the fluidised bed (its poro-elastic consolidation time H² η/(k M) is then a few
/// ms; in the viscous liquid it is ~0.1 s, longer than a hold).
const WATER: (f64, f64) = (1000.0, 1e-3);
const G: f64 = 9.81;
const DT: f64 = 1e-5;
/// DEM steps per coupling interval.
const STEPS: u64 = 10;
/// Coupling cells across the box.
const CELLS_X: usize = 4;
/// The couplings every validation runs with: (scheme, projection).
const COUPLINGS: [(SchemeSpec, ProjectionSpec); 2] = [
    (SchemeSpec::Patankar, ProjectionSpec::Fluid),
    (SchemeSpec::PatankarStep, ProjectionSpec::Mixture),
];
/// A coupling of [`COUPLINGS`], as the report names it.
fn named((s, p): (SchemeSpec, ProjectionSpec)) -> String {
    format!("{}/{}", s.name(), p.name())
}

/// A suspension: `nx × ny × nz` lattice sites of spacing a(φ) from height `z0`, in a box of
/// `CELLS_X` coupling cells (width nx a) reaching `margin` cells above the top site.
struct Suspension {
    dem: Dem,
    immersed: Immersed,
    /// Lattice spacing (m).
    a: f64,
}

fn suspension(
    phi: f64,
    (nx, ny, nz): (usize, usize, usize),
    z0: f64,
    margin: usize,
    drag: &DragSpec,
    coupling: (SchemeSpec, ProjectionSpec),
) -> Suspension {
    suspension_after(
        phi,
        (nx, ny, nz),
        z0,
        margin,
        (drag, FLUID),
        (0.0, false),
        coupling,
    )
}

/// [`suspension`] whose grains first settle for `dry` seconds without the fluid (a bed),
/// under their buoyant weight g (1 − ρ_f/ρ_s) if `buoyant` (so that immersing them leaves
/// their contacts loaded as before).
fn suspension_after(
    phi: f64,
    (nx, ny, nz): (usize, usize, usize),
    z0: f64,
    margin: usize,
    (drag, medium): (&DragSpec, (f64, f64)),
    (dry, buoyant): (f64, bool),
    (scheme, projection): (SchemeSpec, ProjectionSpec),
) -> Suspension {
    let a = D * (std::f64::consts::PI / (6.0 * phi)).cbrt();
    let (lx, w) = (nx as f64 * a, ny as f64 * a);
    let h = lx / CELLS_X as f64;
    let jitter = 0.45 * (a - D);
    let mut rng = SplitMix64::new(7);
    let mut j = || jitter * (2.0 * rng.uniform() - 1.0);
    let mut x = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for jy in 0..ny {
            for i in 0..nx {
                x.push(V3::new(
                    (i as f64 + 0.5) * a + j(),
                    (jy as f64 + 0.5) * a + j(),
                    z0 + (k as f64 + 0.5) * a + j(),
                ));
            }
        }
    }
    let walls = vec![
        Wall::floor(),
        Wall::x_plane("left", 0.0, true),
        Wall::x_plane("right", lx, false),
    ];
    let mut dem = grains_in_slab(x, D, RHO_S, walls, DT, w);
    let g = dem.scene.gravity;
    if buoyant {
        dem.scene.gravity = g * (1.0 - medium.0 / RHO_S);
    }
    dem.advance((dry / DT).round() as u64).unwrap();
    dem.scene.gravity = g;
    let height_cells = ((z0 + nz as f64 * a) / h).ceil() as usize + margin;
    let grid = Grid2::new(lx, height_cells as f64 * h, h);
    let kernel = Box::new(Gaussian::new(D));
    let eps = fluid_fraction(&solid_fraction(&grid, kernel.as_ref(), w, &dem.p));
    let mut fluid = VolumeAveragedFluid::with_boundaries(
        &grid,
        &Boundaries::open_box(),
        medium.0,
        medium.1,
        -G,
        eps,
    )
    .unwrap();
    fluid.slip = Slip::uniform(&grid, 0.0);
    let c: Coupler = coupler(drag, scheme, medium, false);
    let mut immersed = Immersed::new(fluid, c, kernel, STEPS, w, false);
    immersed.projection = projection;
    Suspension { dem, immersed, a }
}

impl Suspension {
    /// Runs for `t` seconds (whole coupling intervals).
    fn run(&mut self, t: f64) {
        self.try_run(t).unwrap();
    }

    /// [`Suspension::run`], returning the coupled run's error.
    fn try_run(&mut self, t: f64) -> grainlab::Result<()> {
        let k = self.immersed.steps;
        let n = (t / (DT * k as f64)).round() as u64;
        for _ in 0..n {
            self.immersed.interval(&mut self.dem, k)?;
        }
        Ok(())
    }

    /// Mean vertical velocity of the grains of indices `range` (m/s).
    fn mean_w(&self, range: std::ops::Range<usize>) -> f64 {
        let n = range.len() as f64;
        range.map(|i| self.dem.p.v[i].z).sum::<f64>() / n
    }
}

/// The lone grain's terminal velocity under `drag` (force balance, no time stepping).
fn lone_terminal(drag: &DragSpec) -> f64 {
    let law = closures::build(drag);
    terminal_velocity(law.as_ref(), D, RHO_S, FLUID.0, FLUID.1, 1.0, G)
}

/// Mean settling speed of the middle third of a suspension at solid fraction φ, averaged over
/// 0.05–0.2 s (after the drag relaxation time m/β ≈ 3 ms, before the sediment rising from the
/// floor or the top interface reach the middle), against the lone grain's u_t.
fn hindered_ratio(drag: &DragSpec, phi: f64, coupling: (SchemeSpec, ProjectionSpec)) -> (f64, f64) {
    let (nx, ny, nz) = (12, 3, 24);
    let mut s = suspension(phi, (nx, ny, nz), 2.0 * D, 2, drag, coupling);
    let per_row = nx * ny;
    let middle = (nz / 3) * per_row..(2 * nz / 3) * per_row;
    s.run(0.05);
    let samples = 15;
    let mut sum = 0.0;
    for _ in 0..samples {
        s.run(0.01);
        sum += s.mean_w(middle.clone());
    }
    let u = -sum / samples as f64;
    // The suspension's actual solid fraction: its grains' volume over the lattice's box.
    let volume = s.dem.p.len() as f64 * std::f64::consts::PI / 6.0 * D.powi(3);
    let phi_actual = volume / ((nx * ny * nz) as f64 * s.a.powi(3));
    (u / lone_terminal(drag), phi_actual)
}

#[test]
fn hindered_settling_follows_richardson_zaki() {
    let drag = DragSpec::DiFelice {};
    let u_t = lone_terminal(&drag);
    let re_t = FLUID.0 * D * u_t / FLUID.1;
    let n = richardson_zaki_exponent(re_t);
    println!("lone grain: u_t = {u_t:.4e} m/s, Re_t = {re_t:.3}, Richardson–Zaki n = {n:.3}");
    // The new default coupling at two of the fractions (the test budget), the earlier one at all.
    let ladders: [(_, &[f64]); 2] = [
        (COUPLINGS[0], &[0.1, 0.2, 0.3, 0.4]),
        (COUPLINGS[1], &[0.2, 0.4]),
    ];
    let cases: Vec<_> = ladders
        .iter()
        .flat_map(|&(coupling, fractions)| fractions.iter().map(move |&phi| (coupling, phi)))
        .collect();
    // Independent suspensions: run side by side, checked in order.
    let ratios: Vec<_> = cases
        .par_iter()
        .map(|&(coupling, phi)| hindered_ratio(&drag, phi, coupling))
        .collect();
    for (&(coupling, _), (ratio, phi_a)) in cases.iter().zip(ratios) {
        let rz = (1.0 - phi_a).powf(n);
        println!(
            "{}: φ = {phi_a:.3}: u/u_t = {ratio:.4}, Richardson–Zaki {rz:.4}, ratio {:.3}",
            named(coupling),
            ratio / rz
        );
        assert!(
            (ratio / rz - 1.0).abs() < 0.1,
            "{}: φ = {phi_a}: {ratio} vs {rz}",
            named(coupling)
        );
    }
}

/// Settles a bed (dry, then 0.05 s immersed), then imposes superficial upflows U through the floor (a divergence target
/// U/dz in the floor cells), holding each 0.1 s. Returns the fluid fraction inside the bed at
/// rest and, per U, the excess pressure at the floor over the grains' buoyant weight per unit
/// floor area (the fluidisation experiment's Δp/(W/A)): a fixed bed carries less than its
/// weight, a fluidised bed all of it.
fn fluidisation(
    drag: &DragSpec,
    fractions: &[f64],
    coupling: (SchemeSpec, ProjectionSpec),
) -> (f64, Vec<(f64, f64)>) {
    let (nx, ny, nz) = (12, 3, 24);
    let mut s = suspension_after(
        0.45,
        (nx, ny, nz),
        0.5 * D,
        3,
        (drag, WATER),
        (0.2, false),
        coupling,
    );
    s.run(0.05);
    let grid = s.immersed.grid();
    let w = s.immersed.slab_width;
    let volume: f64 = (0..s.dem.p.len()).map(|i| s.dem.p.volume(i)).sum();
    // Interior cells: from the second row to the last one wholly inside the bed.
    let top = s.dem.p.x.iter().map(|x| x.z).fold(0.0, f64::max);
    let (k1, k2) = (1, ((top / grid.dz).floor() as usize).saturating_sub(1));
    assert!(k2 > k1 + 1, "bed too shallow: top {top} m");
    let mean_eps = |f: &VolumeAveragedFluid| {
        let cells: Vec<f64> = (k1..=k2)
            .flat_map(|k| (0..grid.nx).map(move |i| (i, k)))
            .map(|(i, k)| f.eps[grid.idx(i, k)])
            .collect();
        cells.iter().sum::<f64>() / cells.len() as f64
    };
    let eps0 = mean_eps(&s.immersed.fluid);
    let u_e = ergun_minimum_fluidisation(eps0, D, RHO_S, WATER.0, WATER.1, G);
    let mut out = Vec::new();
    for &f in fractions {
        let u = f * u_e;
        s.immersed.inflow = Some(
            (0..grid.len())
                .map(|c| if c < grid.nx { u / grid.dz } else { 0.0 })
                .collect(),
        );
        s.run(0.1);
        let fl = &s.immersed.fluid;
        let pe = |k: usize| {
            (0..grid.nx)
                .map(|i| fl.fluid.p[grid.idx(i, k)] - fl.p_hydrostatic[grid.idx(i, k)])
                .sum::<f64>()
                / grid.nx as f64
        };
        // The excess pressure at the floor (extrapolated from the two lowest centres; 0 at
        // the open top) against the grains' buoyant weight per unit floor area.
        let floor = 1.5 * pe(0) - 0.5 * pe(1);
        let weight = (RHO_S - WATER.0) * G * volume / (grid.nx as f64 * grid.dx * w);
        out.push((u, floor / weight));
    }
    (eps0, out)
}

/// The onset velocity of a fluidisation sweep: the fixed-bed points (carrying less than 90 %
/// of the weight) fitted by Ergun's form r = c₁ U + c₂ U² (least squares), solved for r = 1.
fn onset(points: &[(f64, f64)]) -> f64 {
    let fixed: Vec<&(f64, f64)> = points.iter().filter(|p| p.1 < 0.9).collect();
    assert!(fixed.len() >= 3, "too few fixed-bed points: {points:?}");
    let s = |f: &dyn Fn(f64, f64) -> f64| fixed.iter().map(|&&(u, r)| f(u, r)).sum::<f64>();
    let (a11, a12, a22) = (s(&|u, _| u * u), s(&|u, _| u.powi(3)), s(&|u, _| u.powi(4)));
    let (b1, b2) = (s(&|u, r| u * r), s(&|u, r| u * u * r));
    let det = a11 * a22 - a12 * a12;
    let (c1, c2) = ((b1 * a22 - b2 * a12) / det, (a11 * b2 - a12 * b1) / det);
    if c2.abs() < 1e-12 * c1 * c1 {
        return 1.0 / c1;
    }
    (-c1 + (c1 * c1 + 4.0 * c2).sqrt()) / (2.0 * c2)
}

#[test]
fn fluidisation_starts_at_the_ergun_velocity() {
    let fractions = [0.3, 0.5, 0.7, 1.4, 1.7];
    let runs = [
        (DragSpec::Gidaspow {}, COUPLINGS[0]),
        (DragSpec::DiFelice {}, COUPLINGS[0]),
        (DragSpec::Gidaspow {}, COUPLINGS[1]),
    ];
    // The three sweeps are independent: run side by side (each is deterministic whatever the
    // threads), checked in order.
    let sweeps: Vec<_> = runs
        .par_iter()
        .map(|(drag, coupling)| fluidisation(drag, &fractions, *coupling))
        .collect();
    for ((drag, coupling), (eps, points)) in runs.into_iter().zip(sweeps) {
        let u_e = ergun_minimum_fluidisation(eps, D, RHO_S, WATER.0, WATER.1, G);
        let u_mf = onset(&points);
        println!(
            "{drag:?} {}: bed ε = {eps:.3}, Ergun U_mf = {u_e:.4e} m/s (Wen–Yu {:.4e}), onset {u_mf:.4e} m/s, ratio {:.3}; (U, ∇p'/weight): {points:.4?}",
            named(coupling),
            wen_yu_velocity(D, RHO_S, WATER.0, WATER.1, G),
            u_mf / u_e
        );
        // Above the onset the bed carries its weight, whatever the law.
        for &(u, r) in points.iter().filter(|p| p.0 > 1.2 * u_mf) {
            assert!((r - 1.0).abs() < 0.05, "{drag:?} U = {u}: {r}");
        }
        // Below it the bed is fixed and carries Ergun's share for Gidaspow (below).
        // Gidaspow's dense branch is Ergun: its bed must start at Ergun's U_mf.
        if drag == (DragSpec::Gidaspow {}) {
            assert!(
                (u_mf / u_e - 1.0).abs() < 0.1,
                "onset {u_mf} vs Ergun {u_e}"
            );
        }
    }
}

/// The liquid of the viscous collapse cases (1010 kg/m³, 0.74 Pa s, St ≈ 0.15): where the
/// porosity–pressure loop of the fluid projection is unstable at any useful interval.
const VISCOUS: (f64, f64) = (1010.0, 0.74);

/// A bed settled under its buoyant weight, immersed in the viscous liquid at hydrostatic rest
/// and coupled at 50 DEM steps per interval (Δt_c = 5e-4 s, Δt_c β/m ≈ 20 for these grains):
/// the exact solution is rest, with the hydrostatic pressure. The fluid projection
/// (porosity–pressure loop explicit) must blow up there, stopped by the guard with the
/// grain named; the mixture projection with the drag at every DEM step must stay at rest:
/// excess pressure below 1 % of ρ_f g d, no grain faster than the same bed's creep without
/// the fluid.
#[test]
fn a_bed_in_a_viscous_liquid_stays_at_rest_at_fifty_steps_per_interval() {
    let drag = DragSpec::DiFelice {};
    let bed = |coupling| {
        let mut s = suspension_after(
            0.45,
            (12, 3, 24),
            0.5 * D,
            3,
            (&drag, VISCOUS),
            (0.4, true),
            coupling,
        );
        s.immersed.steps = 50;
        s
    };
    // The creep of the settled bed without the fluid, over the same 0.05 s.
    let mut dry = bed(COUPLINGS[1]);
    let g = dry.dem.scene.gravity;
    dry.dem.scene.gravity = g * (1.0 - VISCOUS.0 / RHO_S);
    dry.dem.advance((0.05 / DT).round() as u64).unwrap();
    let creep = dry.dem.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    for coupling in COUPLINGS {
        let mut s = bed(coupling);
        let out = s.try_run(0.05);
        let name = named(coupling);
        match coupling.1 {
            ProjectionSpec::Fluid => {
                let e = out
                    .expect_err("the fluid projection must blow up here")
                    .to_string();
                println!("{name} at 50 DEM steps per interval: {e}");
                assert!(e.contains("particle"), "{e}");
            }
            ProjectionSpec::Mixture => {
                out.unwrap();
                let f = &s.immersed.fluid;
                let excess = f
                    .fluid
                    .p
                    .iter()
                    .zip(&f.p_hydrostatic)
                    .map(|(p, h)| (p - h).abs())
                    .fold(0.0, f64::max);
                let v = s.dem.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let scale = VISCOUS.0 * G * D;
                println!(
                    "{name} at 50 DEM steps per interval: max |p - p_h| = {excess:.3e} Pa ({:.2e} ρ_f g d), max grain speed {v:.3e} m/s (the bed's own creep {creep:.3e} m/s)",
                    excess / scale
                );
                assert!(excess < 0.01 * scale, "{name}: excess {excess} Pa");
                assert!(v <= creep.max(1e-6), "{name}: {v} vs creep {creep}");
            }
        }
    }
}
