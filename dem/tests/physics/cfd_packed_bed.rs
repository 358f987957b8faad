//! A fixed packed bed with an imposed superficial flow: the pressure drop of the coupled
//! fluid against Ergun (150, 1.75).
//!
//! 2 mm grains on a simple cubic lattice (φ = π/6, ε = 0.476), 27 per 6 mm coupling cell,
//! held fixed (explicit drag β u_f on grains at rest, no DEM step); water enters through the
//! floor cells (divergence target U/dz) and leaves through the open top; x periodic. The
//! excess pressure gradient inside the bed, measured in steady state, is compared with Ergun
//! Δp/L = 150 φ² η U/(ε³ d²) + 1.75 ρ φ U²/(ε³ d) computed here from its formula.
use grainlab::closures::SchemeSpec;
use grainlab::closures::{self, DragSpec};
use grainlab::fluid::{Boundaries, Boundary};
use grainlab::grid::Grid2;
use grainlab::kernel::CellAverage;
use grainlab_dem::cfd::{fluid_fraction, solid_fraction, VolumeAveragedFluid};
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::{build_scheme, Coupler, CouplerParams, GridFluid, PressureForm};
use grainlab_dem::particles::Particles;

fn bed(drag: DragSpec, u_sup: f64) -> (f64, f64, f64) {
    let (d, rho, eta, g) = (2e-3, 1000.0, 1e-3, 9.81);
    let h = 3.0 * d;
    let grid = Grid2::new(2.0 * h, 12.0 * h, h);
    let w = h; // slab width: 3 grains
    let (bed_lo, bed_hi) = (2usize, 8usize); // bed in cells k = 2..8
    let mut x = Vec::new();
    for k in 3 * bed_lo..3 * bed_hi {
        for i in 0..6 {
            for j in 0..3 {
                x.push(V3::new(
                    (i as f64 + 0.5) * d,
                    (j as f64 + 0.5) * d,
                    (k as f64 + 0.5) * d,
                ));
            }
        }
    }
    let n = x.len();
    let p = Particles::new(x, vec![0.5 * d; n], 2500.0);
    let eps = fluid_fraction(&solid_fraction(&grid, &CellAverage, w, &p));
    let bc = Boundaries {
        left: Boundary::Periodic,
        right: Boundary::Periodic,
        bottom: Boundary::WALL,
        top: Boundary::Open,
    };
    let mut f =
        VolumeAveragedFluid::with_boundaries(&grid, &bc, rho, eta, -g, eps.clone()).unwrap();
    let mut coupler = Coupler::new(
        closures::build(&drag),
        build_scheme(SchemeSpec::Explicit),
        CouplerParams {
            fluid_density: rho,
            viscosity: eta,
            gravity: V3::new(0.0, 0.0, -g),
            virtual_mass: false,
        },
    );
    let inflow: Vec<f64> = (0..grid.len())
        .map(|c| if c < grid.nx { u_sup / grid.dz } else { 0.0 })
        .collect();
    let dt = 1e-3;
    for step in 0..400 {
        let s = f.sampled();
        let gf = GridFluid {
            grid: &grid,
            kernel: &CellAverage,
            velocity: [&s.uf, &s.wf],
            pressure_gradient: [&s.dpdx, &s.dpdz],
            fluid_fraction: &f.eps,
            acceleration: None,
        };
        coupler.update(&p, &gf, dt, step as f64 * dt).unwrap();
        let src = coupler.momentum_source(&p, &grid, &CellAverage, w, PressureForm::FluidFraction);
        f.step_with_inflow(eps.clone(), &src, dt, Some(&inflow))
            .unwrap();
    }
    // Excess pressure gradient between the centres of cells bed_lo + 1 and bed_hi − 2.
    let pe = |k: usize| f.fluid.p[grid.idx(0, k)] - f.p_hydrostatic[grid.idx(0, k)];
    let (k1, k2) = (bed_lo + 1, bed_hi - 2);
    let measured = (pe(k1) - pe(k2)) / ((k2 - k1) as f64 * grid.dz);
    let e = eps[grid.idx(0, 4)];
    let phi = 1.0 - e;
    let ergun = 150.0 * phi * phi * eta * u_sup / (e.powi(3) * d * d)
        + 1.75 * rho * phi * u_sup * u_sup / (e.powi(3) * d);
    // The drag law's own bed balance: ε ∇p' = n β U/ε (n grains per m³, slip U/ε).
    let beta = closures::build(&drag).beta(&closures::DragInput {
        diameter: d,
        fluid_density: rho,
        viscosity: eta,
        fluid_fraction: e,
        slip: u_sup / e,
    });
    let n_vol = 27.0 / (h * h * h);
    let balance = n_vol * beta * u_sup / (e * e);
    (measured, ergun, balance)
}

#[test]
fn fixed_bed_pressure_drop_against_ergun() {
    for drag in DragSpec::registry() {
        for u in [1e-3, 1e-2] {
            let (m, e, b) = bed(drag.clone(), u);
            println!(
                "{drag:?} U = {u:e} m/s (Re = {:.1}): dp/L = {m:.4} Pa/m, law's balance {b:.4} Pa/m, Ergun {e:.4} Pa/m, ratio to Ergun {:.3}",
                1000.0 * u * 2e-3 / 1e-3,
                m / e
            );
            // The coupled fluid carries exactly the drag law's bed balance.
            assert!((m - b).abs() < 1e-2 * b, "{drag:?} U = {u}: {m} vs {b}");
            // Gidaspow's dense branch is Ergun's law: its bed balance is Ergun's formula
            // (computed here, independently of the law's code) to rounding, so with the check
            // above the bed gives Ergun's drop to 1 %. (The other laws miss Ergun by their own
            // fits: docs/cfddem.md has the ratios.)
            if drag == (DragSpec::Gidaspow {}) {
                assert!((b / e - 1.0).abs() < 1e-12, "U = {u}: {b} vs Ergun {e}");
            }
        }
    }
}
