//! Stability of the time coupling. For a drag linear in the slip the explicit scheme
//! multiplies the velocity error by (1 − Δt β/m) every interval, so it must diverge once
//! Δt β/m > 2; it then stops with an error naming the grain (not a silent NaN). The Patankar
//! scheme, implicit in the drag, must stay bounded and settle at the terminal velocity for
//! any Δt β/m. Light grains make Δt β/m large at ordinary steps, and their added mass makes
//! the explicit treatment of the virtual-mass force unstable too (m_a/m > 1).
use crate::coupling_common::*;
use grainlab::closures::{self, DragSpec, SchemeSpec};
use grainlab::Error;
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::UniformFluid;

/// A nearly neutrally buoyant 100 μm grain in water (Re_t ≈ 0.03).
const D: f64 = 100e-6;
const LIGHT: f64 = 1050.0;

/// Δt such that Δt β/m = `ratio` at the terminal state of a grain of density `rho_s`.
fn step_for(spec: &DragSpec, rho_s: f64, d: f64, ratio: f64) -> (f64, f64) {
    let law = closures::build(spec);
    let u_t = terminal_slip(law.as_ref(), d, rho_s, WATER, 1.0);
    let m = rho_s * std::f64::consts::PI * d.powi(3) / 6.0;
    (
        ratio * m / beta(law.as_ref(), d, WATER, 1.0, u_t),
        u_t.abs(),
    )
}

#[test]
fn explicit_diverges_past_two_and_patankar_never_does() {
    for spec in DragSpec::registry() {
        let name = closures::build(&spec).name();
        for ratio in [0.5, 1.5, 1.9, 2.1, 2.5, 5.0, 20.0, 100.0] {
            let (dt, u_t) = step_for(&spec, LIGHT, D, ratio);
            let fluid = UniformFluid::at_rest(WATER.0, gravity(), 1.0);
            for scheme in SchemeSpec::registry() {
                let mut dem = lone_grain(D, LIGHT, dt);
                let mut c = coupler(&spec, scheme, WATER, false);
                let out = run(&mut dem, &mut c, &fluid, 1, 4000);
                match (scheme, out) {
                    (SchemeSpec::Explicit, Err(e)) if ratio > 2.0 => {
                        let msg = e.to_string();
                        assert!(matches!(e, Error::NonFinite { .. }), "{msg}");
                        assert!(
                            msg.contains("particle 0") && msg.contains("explicit"),
                            "{msg}"
                        );
                        println!("{name} explicit Δt β/m = {ratio}: {msg}");
                    }
                    (SchemeSpec::Explicit, Ok(_)) if ratio > 2.0 => {
                        panic!("{name}: explicit at Δt β/m = {ratio} did not blow up")
                    }
                    (_, Ok(w)) => {
                        let peak = w.iter().fold(0.0f64, |a, w| a.max(w.abs()));
                        let err = (-w.last().unwrap() - u_t).abs() / u_t;
                        println!(
                            "{name} {} Δt β/m = {ratio}: peak |v|/u_t = {:.4}, final error {err:.1e}",
                            scheme.name(),
                            peak / u_t
                        );
                        // Explicit below 2: the first interval from rest reaches
                        // Δt β/m · u_t, then the error decays by |1 − Δt β/m|. Implicit: no
                        // reversal of the slip; with β frozen at the start of an interval, a
                        // grain starting from rest can overshoot at most to β(u_t)/β(0) · u_t.
                        let law = closures::build(&spec);
                        let lag = beta(law.as_ref(), D, WATER, 1.0, u_t)
                            / beta(law.as_ref(), D, WATER, 1.0, 0.0);
                        let bound = match scheme {
                            SchemeSpec::Patankar | SchemeSpec::PatankarStep => 1.001 * lag,
                            SchemeSpec::Explicit => 1.01 * ratio.max(1.0),
                        };
                        assert!(peak < bound * u_t, "{name} {}: peak {peak}", scheme.name());
                        assert!(err < 0.01, "{name} {}: error {err}", scheme.name());
                    }
                    (_, Err(e)) => panic!("{name} {} at {ratio}: {e}", scheme.name()),
                }
            }
        }
    }
}

#[test]
fn patankar_is_bounded_at_large_steps_in_the_inertial_regime() {
    // 0.9 mm glass, Re_t ≈ 100: β grows with the slip, so the first prediction from rest
    // overshoots, but the iterates contract and settle on the balance.
    for spec in DragSpec::registry() {
        let name = closures::build(&spec).name();
        for ratio in [5.0, 50.0] {
            let (dt, u_t) = step_for(&spec, 2500.0, 0.9e-3, ratio);
            let mut dem = lone_grain(0.9e-3, 2500.0, dt);
            let mut c = coupler(&spec, SchemeSpec::Patankar, WATER, false);
            let fluid = UniformFluid::at_rest(WATER.0, gravity(), 1.0);
            let w = run(&mut dem, &mut c, &fluid, 1, 400).unwrap();
            let peak = w.iter().fold(0.0f64, |a, w| a.max(w.abs()));
            let err = (-w.last().unwrap() - u_t).abs() / u_t;
            println!("{name} patankar Re ≈ 100, Δt β/m = {ratio}: peak |v|/u_t = {:.3}, final error {err:.1e}", peak / u_t);
            assert!(
                peak < 10.0 * u_t && err < 0.01,
                "{name}: peak {peak}, error {err}"
            );
        }
    }
}

#[test]
fn the_error_names_the_grain_that_blew_up() {
    // Three grains three diameters apart in a slab three diameters wide; grain 2 is made
    // light (its mass that of a 1050 kg/m³ grain), the others are glass. At a step where only
    // grain 2 has Δt β/m > 2, the explicit run stops on it. (Narrow on purpose: the DEM's
    // neighbour grid spans the grains' extent, and a grain thrown ~1e300 m away must not make
    // it allocate more than a few million cells before the guard trips.)
    let spec = DragSpec::SchillerNaumann {};
    let (dt, _) = step_for(&spec, LIGHT, D, 4.0);
    let x = (0..3)
        .map(|i| V3::new(3.0 * D * i as f64, 0.0, 0.0))
        .collect();
    let mut dem = grains(x, D, 2500.0, vec![], dt);
    dem.scene.width = 3.0 * D;
    dem.p.m[2] *= LIGHT / 2500.0;
    let mut c = coupler(&spec, SchemeSpec::Explicit, WATER, false);
    let fluid = UniformFluid::at_rest(WATER.0, gravity(), 1.0);
    let e = run(&mut dem, &mut c, &fluid, 1, 4000)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("particle 2") && e.contains("stable only below 2"),
        "{e}"
    );
    assert!(c.max_stiffness() > 2.0);
    println!("{e}");
}

#[test]
fn added_mass_of_light_grains_needs_the_implicit_scheme() {
    // A 250 kg/m³ grain rises in water; with the virtual-mass force its added mass is twice
    // its own (m_a/m = ½ ρ_f/ρ_s = 2). Taken explicitly, with the previous acceleration, the
    // acceleration is multiplied by −m_a/m every interval: divergence at any step. The
    // Patankar scheme puts m_a in its implicit mass and rises at the terminal velocity (which
    // the added mass does not change).
    let rho_s = 250.0;
    let spec = DragSpec::DiFelice {};
    let (dt, u_t) = step_for(&spec, rho_s, D, 0.2);
    let fluid = UniformFluid::at_rest(WATER.0, gravity(), 1.0);
    let mut dem = lone_grain(D, rho_s, dt);
    let mut c = coupler(&spec, SchemeSpec::Patankar, WATER, true);
    let w = run(&mut dem, &mut c, &fluid, 1, 600).unwrap();
    let err = (w.last().unwrap() - u_t).abs() / u_t;
    println!(
        "patankar, virtual mass, ρ_s = 250: rise {:.6e} m/s vs {u_t:.6e}, error {err:.1e}",
        w.last().unwrap()
    );
    assert!(*w.last().unwrap() > 0.0 && err < 0.01, "{err}");

    let mut dem = lone_grain(D, rho_s, dt);
    let mut c = coupler(&spec, SchemeSpec::Explicit, WATER, true);
    let e = run(&mut dem, &mut c, &fluid, 1, 4000)
        .unwrap_err()
        .to_string();
    assert!(e.contains("particle 0"), "{e}");
    println!("explicit, virtual mass: {e}");
}
