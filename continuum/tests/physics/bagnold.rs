//! Steady μ(I) flow of a grain layer of depth h down a plane inclined at θ, μs < tan θ < μ2:
//! the Bagnold profile (GDR MiDi 2004; Jop, Forterre & Pouliquen 2006)
//!
//! ```text
//! I_θ = I0 (tan θ − μs)/(μ2 − tan θ),
//! u(z) = (2/3) (I_θ/d) sqrt(φ g cos θ) (h^{3/2} − (h − z)^{3/2}),   φ = ρ_g/ρ_s,
//! ```
//!
//! computed by the full continuum model (periodic in x, no-slip floor, gravity tilted), from
//! rest to steady state (8 s, several times the spin-up time h²ρ_g/η ≈ 0.3 s). Two
//! versions: the grain layer alone under an open top at z = h (p = 0 on the free surface),
//! and the grain layer under a layer of air h/4 thick (the two-phase interface). The error is
//! largest near the surface, where u' ∝ (h − z)^{1/2} is not smooth: the measured order is
//! about 1.5, not 2 (errors 1.2 %, 0.40 %, 0.13 % at 16, 32, 64 cells across the layer).

use crate::common;
use grainlab::fluid::{Boundaries, Boundary};
use grainlab::grid::{Grid2, Location};
use grainlab::rheology::spec::{GLASS_I0, GLASS_MU_2, GLASS_MU_S};
use grainlab_continuum::model::{Model, Setup};

const D: f64 = 1e-3;
const H: f64 = 0.02;
const THETA_DEG: f64 = 25.0;
const G: f64 = 9.81;

fn exact(z: f64) -> f64 {
    let t = THETA_DEG.to_radians();
    let i_theta = GLASS_I0 * (t.tan() - GLASS_MU_S) / (GLASS_MU_2 - t.tan());
    (2.0 / 3.0)
        * (i_theta / D)
        * (0.6 * G * t.cos()).sqrt()
        * (H.powf(1.5) - (H - z).max(0.0).powf(1.5))
}

/// Largest |u − u_exact| in the grains over u_exact(h), after `t_end` seconds from rest, with
/// `n` cells across the layer and `air` cells of air above.
fn bagnold_error(n: usize, air: usize, t_end: f64) -> f64 {
    let dz = H / n as f64;
    let grid = Grid2 {
        nx: 2,
        nz: n + air,
        dx: H,
        dz,
    };
    let t = THETA_DEG.to_radians();
    let mut fraction = vec![0.0; grid.len()];
    for k in 0..n {
        for i in 0..grid.nx {
            fraction[grid.idx(i, k)] = 1.0;
        }
    }
    let setup = Setup {
        grid,
        bc: Boundaries {
            left: Boundary::Periodic,
            right: Boundary::Periodic,
            bottom: Boundary::WALL,
            top: Boundary::Open,
        },
        gravity: (G * t.sin(), -G * t.cos()),
        fraction,
        gate: None,
    };
    let mut m = Model::new(setup, common::glass_config(D, 1e3, 1e-2)).unwrap();
    while m.time < t_end {
        m.step(t_end - m.time).unwrap();
    }
    let us = exact(H);
    let mut err = 0.0_f64;
    for k in 0..n {
        let z = grid.zc(k);
        let u = m.fluid.vel.u[grid.idx_at(Location::FaceX, 0, k)];
        err = err.max((u - exact(z)).abs() / us);
    }
    err
}

#[test]
fn bagnold_profile_under_a_free_surface() {
    let errors: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| bagnold_error(n, 0, 8.0))
        .collect();
    eprintln!("Bagnold (free surface) errors {errors:?}");
    assert!(errors[1] < 0.02, "{errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.3, "order {order}, errors {errors:?}");
    }
}

#[test]
fn bagnold_profile_under_air() {
    let errors: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| bagnold_error(n, n / 4, 8.0))
        .collect();
    eprintln!("Bagnold (under air) errors {errors:?}");
    assert!(errors[1] < 0.02, "{errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.3, "order {order}, errors {errors:?}");
    }
}
