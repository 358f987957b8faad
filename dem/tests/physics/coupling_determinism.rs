//! The coupling gives bitwise the same forces, velocities and momentum source whatever the
//! number of threads: 3000 grains in a non-uniform fluid, one and two rayon threads.
use crate::coupling_common::*;
use grainlab::closures::{DragSpec, SchemeSpec};
use grainlab::grid::Grid2;
use grainlab::kernel::Gaussian;
use grainlab::rng::SplitMix64;
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::{self, GridFluid, PressureForm};

fn once(threads: usize, scheme: SchemeSpec) -> (Vec<V3>, Vec<f64>, Vec<f64>) {
    let grid = Grid2::new(0.1, 0.05, 0.004);
    let kernel = Gaussian::new(0.003);
    let n = grid.len();
    let field = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
        (0..n)
            .map(|c| f(grid.xc(c % grid.nx), grid.zc(c / grid.nx)))
            .collect()
    };
    let u = field(&|x, z| 0.05 * (30.0 * x).sin() * z);
    let w = field(&|x, _| -0.02 * (20.0 * x).cos());
    let px = field(&|x, _| 50.0 * x);
    let pz = field(&|_, z| -9810.0 + 100.0 * z);
    let eps = field(&|x, z| 0.45 + 0.5 * (x / 0.1) * (z / 0.05));
    let fluid = GridFluid {
        grid: &grid,
        kernel: &kernel,
        velocity: [&u, &w],
        pressure_gradient: [&px, &pz],
        fluid_fraction: &eps,
        acceleration: None,
    };
    let mut rng = SplitMix64::new(3);
    let x: Vec<V3> = (0..3000)
        .map(|_| {
            V3::new(
                0.1 * rng.uniform(),
                0.01 * rng.uniform(),
                0.05 * rng.uniform(),
            )
        })
        .collect();
    let mut dem = grains(x, 1e-3, 2500.0, vec![], 1e-5);
    for v in dem.p.v.iter_mut() {
        *v = V3::new(
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
        ) * 0.1;
    }
    let mut c = coupler(&DragSpec::Beetstra {}, scheme, WATER, true);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..3 {
            coupling::advance(&mut dem, &mut c, &fluid, 4).unwrap();
        }
    });
    let s = c.momentum_source(&dem.p, &grid, &kernel, 0.01, PressureForm::FluidFraction);
    let mut out: Vec<V3> = c.forces().iter().map(|f| f.total()).collect();
    out.extend(dem.p.v.iter());
    (out, s.x, s.z)
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    for scheme in SchemeSpec::registry() {
        let a = once(1, scheme);
        let b = once(2, scheme);
        assert!(
            a == b,
            "{}: results differ between 1 and 2 threads",
            scheme.name()
        );
    }
}
