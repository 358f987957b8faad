//! Regression (issue 9): a failure of the CFD-DEM fluid solver was flattened to an untyped
//! string, and a non-finite fluid velocity carried `t = NaN`. It is now
//! [`grainlab::Error::Solver`], naming the solver stage, the cell or face of the coupling grid
//! and the simulated time at the start of the failed interval; the fluid keeps its last good
//! state, so the run stops with the last good frame.
//!
//! Scene: eight 1 mm glass beads on the floor of a water-filled box of 4 × 3 coupling cells,
//! coupled for a few intervals, then a NaN is injected into the fluid: into the fluid let in
//! at one cell (a divergence target, read only by the pressure projection), or into the
//! pressure of one cell away from the grains (read first by the acceleration, so the viscous
//! stage meets it).

use crate::coupling_common::{coupler, grains, Dem, WATER};
use grainlab::closures::{DragSpec, SchemeSpec};
use grainlab::grid::Grid2;
use grainlab::kernel::Gaussian;
use grainlab::Error;
use grainlab_dem::cfd::{fluid_fraction, solid_fraction, Immersed, VolumeAveragedFluid};
use grainlab_dem::contact::V3;
use grainlab_dem::system::Wall;

const D: f64 = 1e-3;
const STEPS: u64 = 10;
const SLAB: f64 = 0.01;

/// The grains and the fluid after three good coupling intervals.
fn scene() -> (Dem, Immersed) {
    let x: Vec<V3> = (0..8)
        .map(|i| V3::new(0.002 + 0.0016 * i as f64, 0.005, 0.0006))
        .collect();
    let walls = vec![
        Wall::floor(),
        Wall::x_plane("left", 0.0, true),
        Wall::x_plane("right", 0.016, false),
    ];
    let mut dem = grains(x, D, 2500.0, walls, 1e-5);
    let grid = Grid2::new(0.016, 0.012, 0.004);
    let kernel = Box::new(Gaussian::new(D));
    let eps = fluid_fraction(&solid_fraction(&grid, kernel.as_ref(), SLAB, &dem.p));
    let fluid = VolumeAveragedFluid::new(&grid, WATER.0, WATER.1, -9.81, eps).unwrap();
    let c = coupler(&DragSpec::DiFelice {}, SchemeSpec::Patankar, WATER, false);
    let mut im = Immersed::new(fluid, c, kernel, STEPS, SLAB, false);
    for _ in 0..3 {
        im.interval(&mut dem, STEPS).unwrap();
    }
    (dem, im)
}

/// The fluid's state, bit for bit: ε, p, u, w and its time.
fn state(im: &Immersed) -> Vec<Vec<u64>> {
    let f = &im.fluid;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    vec![
        bits(&f.eps),
        bits(&f.fluid.p),
        bits(&f.fluid.vel.u),
        bits(&f.fluid.vel.w),
        vec![f.time.to_bits()],
    ]
}

/// Runs one more interval, which must fail with [`Error::Solver`] in `stage` at a location
/// starting with `at`, at the interval's start time, leaving the fluid as it was.
fn fails_in(dem: &mut Dem, im: &mut Immersed, stage: &str, at: &str) {
    let t = dem.time;
    let before = state(im);
    let e = im.interval(dem, STEPS).unwrap_err();
    let message = e.to_string();
    println!("{message}");
    match &e {
        Error::Solver {
            stage: s,
            location,
            time,
            ..
        } => {
            assert_eq!(s, stage, "{message}");
            assert!(location.starts_with(at), "{message}");
            assert!(time.is_finite() && *time > 0.0 && *time == t, "{message}");
        }
        other => panic!("not a solver error: {other:?}"),
    }
    assert!(message.contains(stage) && message.contains(at), "{message}");
    assert!(message.contains(&format!("t = {t:.6e} s")), "{message}");
    let after = state(im);
    // Bit for bit (the injected NaN included).
    assert!(before == after, "the failed step changed the fluid");
}

#[test]
fn a_nan_inflow_fails_the_pressure_projection_at_its_cell() {
    let (mut dem, mut im) = scene();
    let g = im.grid();
    let mut q = vec![0.0; g.len()];
    q[g.idx(2, 1)] = f64::NAN;
    im.inflow = Some(q);
    fails_in(
        &mut dem,
        &mut im,
        "pressure projection",
        "cell (2, 1) of the coupling grid",
    );
}

#[test]
fn a_nan_pressure_fails_the_viscous_stage_at_the_first_face_it_reaches() {
    let (mut dem, mut im) = scene();
    let g = im.grid();
    // A cell of the top row: the grains on the floor do not read it (the kernel reaches
    // 3 σ = 3 mm, inside the bottom row), so the fluid solver is the first to meet the NaN.
    im.fluid.fluid.p[g.idx(1, 2)] = f64::NAN;
    // The pressure gradient on the cell's faces is NaN: x faces (1, 2) and (2, 2), z faces
    // (1, 2) and the open top; the u unknowns come first, the lowest is x face (1, 2).
    fails_in(
        &mut dem,
        &mut im,
        "viscous stage",
        "x face (1, 2) of the coupling grid",
    );
}
