//! Issue 13, "the continuum's Coulomb-base front jumps". The Coulomb friction of the floor,
//! β = μ_w p/max(|u|, u_ε), was applied under the ambient air too, with the air's own
//! pressure (its hydrostatic head, ~3 Pa in the collapse box, plus the weight of any grains
//! above it): β ~ 10⁴ Pa s m⁻¹ against the air's no-slip conductance 2 η_f/h ~ 10⁻² Pa s m⁻¹.
//! The first row of air ahead of the front was held still, so the front could not push it
//! away: the grains climbed over it and slid on the trapped air without friction, a detached
//! layer one cell above the floor that in `collapse_dry` ran to the right wall and made the
//! measured front jump between 5.8 and 7.4 L0 from frame to frame.
//!
//! Here a slab of grains one cell thick is launched along the case's Coulomb floor (μ_w =
//! 0.5) at U0 = 1 m/s through air at rest. The air ahead of it must be pushed along, as it is
//! over a no-slip floor (the no-slip air is the reference: its floor resistance is the air's
//! viscosity). With the bug the air of the floor row ahead stayed at rest (0.000 m/s, against
//! 0.275 m/s over the no-slip floor and 0.290 m/s with the fix) and 10.8 % of the grains rode
//! above floor cells of air (2.2 % with the fix, 1.0 % over the no-slip floor; printed, not
//! asserted: part of it is the splash of the launch).

use crate::common;
use grainlab::case::Case;
use grainlab::fluid::Boundaries;
use grainlab::grid::{Grid2, Location};
use grainlab_continuum::model::{Model, Setup};
use grainlab_continuum::properties::WallLaw;
use grainlab_continuum::run;

/// 40 × 8 cells of 5 mm; the slab fills columns 4..20 of the second row.
const NX: usize = 40;
const NZ: usize = 8;
const H: f64 = 5e-3;
const COLUMNS: std::ops::Range<usize> = 4..20;
const ROW: usize = 1;
const U0: f64 = 1.0;
/// Below this grain fraction a cell counts as air.
const AIR: f64 = 0.01;

/// After `end` seconds: the largest |u| on the floor row's faces between two air cells ahead
/// of the grains (m/s), and the grain volume above floor cells of air over the whole grain
/// volume.
fn slide(walls: Option<WallLaw>, end: f64) -> (f64, f64) {
    let (case, _) = Case::from_file(common::case_path("collapse_dry_small.toml")).unwrap();
    let grid = Grid2::new(NX as f64 * H, NZ as f64 * H, H);
    let mut config = run::config(&case, &grid).unwrap();
    assert!(matches!(config.walls, WallLaw::Coulomb { friction, .. } if friction == 0.5));
    if let Some(w) = walls {
        config.walls = w;
    }
    let mut fraction = vec![0.0; grid.len()];
    for i in COLUMNS {
        fraction[grid.idx(i, ROW)] = 1.0;
    }
    let setup = Setup {
        grid,
        bc: Boundaries::open_box(),
        gravity: (0.0, -grainlab::GRAVITY),
        fraction,
        gate: None,
    };
    let mut m = Model::new(setup, config).unwrap();
    for i in COLUMNS.start..=COLUMNS.end {
        m.fluid.vel.u[grid.idx_at(Location::FaceX, i, ROW)] = U0;
    }
    while m.time < end {
        m.step(end - m.time).unwrap();
    }
    let c = |i: usize, k: usize| m.c[grid.idx(i, k)];
    let tip = (0..NX)
        .filter(|&i| (0..NZ).any(|k| c(i, k) >= AIR))
        .max()
        .unwrap();
    let air_speed = (tip + 2..NX)
        .filter(|&i| c(i - 1, 0) < AIR && c(i, 0) < AIR)
        .map(|i| m.fluid.vel.u[grid.idx_at(Location::FaceX, i, 0)].abs())
        .fold(0.0, f64::max);
    let total: f64 = m.c.iter().sum();
    let riding: f64 = (0..NX)
        .filter(|&i| c(i, 0) < AIR)
        .map(|i| (1..NZ).map(|k| c(i, k)).sum::<f64>())
        .sum();
    (air_speed, riding / total)
}

#[test]
fn the_coulomb_floor_does_not_hold_the_air_ahead_of_the_front() {
    let end = 0.1;
    let (air, riding) = slide(None, end);
    let (air_ref, riding_ref) = slide(Some(WallLaw::NoSlip), end);
    eprintln!(
        "after {end} s: floor-row air ahead of the grains moves at {air:.3} m/s (no-slip floor: {air_ref:.3}); grains above air: {:.2} % ({:.2} % no slip)",
        100.0 * riding,
        100.0 * riding_ref
    );
    assert!(air_ref > 0.2 * U0, "the no-slip reference: {air_ref}");
    assert!(
        air > 0.5 * air_ref,
        "the Coulomb floor held the air: {air} m/s"
    );
}
