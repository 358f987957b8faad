//! The optional forces through the coupler (`coupling.forces`, docs/forces.md): a grain
//! settling from rest with the Basset force against the analytic Stokes + added mass + Basset
//! solution; the Saffman lift of a grain lagging a linear shear; the spin-down of a spinning
//! grain under the Stokes torque.
use crate::coupling_common::*;
use grainlab::closures::{saffman_mei, van_hinsberg, DragSpec, Forces, SchemeSpec};
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::{self, LinearShear, UniformFluid};
use std::f64::consts::PI;

/// 100 μm glass in a 0.05 Pa s liquid of 1000 kg/m³: Re_t = 3e-4, so the Schiller–Naumann
/// drag is Stokes's to 6e-4 and the analytic solution applies.
const LIQUID: (f64, f64) = (1000.0, 0.05);
const D: f64 = 100e-6;
const RHO_S: f64 = 2500.0;

/// The grain's settling speed after each interval (one DEM step each, `per_tau` per
/// relaxation time τ = (m + m_a)/(3πηd)), over 10 τ, with or without the Basset force;
/// returns (τ, v_∞, speeds).
fn settle(basset: bool, per_tau: usize) -> (f64, f64, Vec<f64>) {
    let vol = PI / 6.0 * D.powi(3);
    let beta = 3.0 * PI * LIQUID.1 * D;
    let tau = (RHO_S + 0.5 * LIQUID.0) * vol / beta;
    let v_inf = (RHO_S - LIQUID.0) * vol * G / beta;
    let mut dem = lone_grain(D, RHO_S, tau / per_tau as f64);
    let forces = Forces {
        basset: basset.then_some((van_hinsberg::DEFAULT_WINDOW, van_hinsberg::DEFAULT_MODES)),
        ..Forces::default()
    };
    let mut c = coupler(
        &DragSpec::SchillerNaumann {},
        SchemeSpec::Patankar,
        LIQUID,
        true,
    )
    .with_forces(forces);
    let fluid = UniformFluid::at_rest(LIQUID.0, gravity(), 1.0);
    let w = run(&mut dem, &mut c, &fluid, 1, 10 * per_tau).unwrap();
    (tau, v_inf, w.iter().map(|w| -w).collect())
}

#[test]
fn a_grain_settling_from_rest_follows_the_basset_solution() {
    let alpha = 3.0 * (LIQUID.0 / (2.0 * RHO_S + LIQUID.0)).sqrt();
    let mut errors = Vec::new();
    for per_tau in [50, 100] {
        let (_, v_inf, v) = settle(true, per_tau);
        let worst = v
            .iter()
            .enumerate()
            .filter(|(n, _)| (n + 1) % (per_tau / 10) == 0)
            .map(|(n, v)| {
                let t = (n + 1) as f64 / per_tau as f64;
                (v / v_inf - van_hinsberg::settling_from_rest(alpha, t)).abs()
            })
            .fold(0.0, f64::max);
        println!("Basset on, {per_tau} intervals per τ: max |v − v_exact| = {worst:.2e} v_∞");
        assert!(worst < 0.02, "{worst}");
        errors.push(worst);
    }
    assert!(errors[1] < 0.7 * errors[0], "{errors:?}");
    // Without it the same run is far from the Basset solution: the test sees the force.
    let (_, v_inf, v) = settle(false, 50);
    let off = (v[49] / v_inf - van_hinsberg::settling_from_rest(alpha, 1.0)).abs();
    println!("Basset off: |v − v_exact| at t = τ: {off:.3} v_∞");
    assert!(off > 0.1, "{off}");
}

#[test]
fn a_grain_lagging_a_shear_flow_feels_the_saffman_lift() {
    // Grain at rest at z = 5 mm in u_f = γ̇ (z − z0) x̂ with γ̇ = 2 s⁻¹, z0 = 4.9 mm:
    // slip 2e-4 m/s along +x, lift upward, equal to the closure's.
    let (rate, z0) = (2.0, 4.9e-3);
    let dem = grains(vec![V3::new(0.0, 0.005, 0.005)], D, RHO_S, vec![], 1e-6);
    let mut c = coupler(
        &DragSpec::SchillerNaumann {},
        SchemeSpec::Explicit,
        LIQUID,
        false,
    )
    .with_forces(Forces {
        saffman: true,
        ..Forces::default()
    });
    let fluid = LinearShear {
        rate,
        z0,
        pressure_gradient: gravity() * LIQUID.0,
    };
    c.update(&dem.p, &fluid, 1e-6, 0.0).unwrap();
    let lift = c.forces()[0].lift;
    let slip = [rate * (0.005 - z0), 0.0, 0.0];
    let want = saffman_mei::force(D, LIQUID.0, LIQUID.1, slip, [0.0, rate, 0.0]);
    // Saffman's 6.46 η a² U √(γ̇/ν) at Re_p = 4e-4, β = d γ̇/(2U) = 0.5: Mei's
    // f = (1 − 0.3314 √β) e^{−Re_p/10} + 0.3314 √β = 1 − 3.1e-5.
    let a = 0.5 * D;
    let saffman = 6.46 * LIQUID.1 * a * a * slip[0] * (rate * LIQUID.0 / LIQUID.1).sqrt();
    let (re, b) = (LIQUID.0 * D * slip[0] / LIQUID.1, 0.5 * D * rate / slip[0]);
    let mei = (1.0 - 0.3314 * b.sqrt()) * (-0.1 * re).exp() + 0.3314 * b.sqrt();
    println!("lift {lift:?}, Saffman {saffman:.4e} N, Mei ratio {mei:.6}");
    assert_eq!(lift, V3::from(want));
    assert!(lift.z > 0.0 && (lift.z / (saffman * mei) - 1.0).abs() < 1e-12);
    assert!((mei - 1.0).abs() < 1e-4);
}

#[test]
fn a_spinning_grain_spins_down_under_the_stokes_torque() {
    // ω(t) = ω0 exp(−t/τ_r), τ_r = I/(π η d³) = ρ_s d²/(60 η) (Stokes: Re_Ω = 2e-5 here),
    // the torque implicit in every half kick: within 1 % of ω0 over 3 τ_r at 20 steps per τ_r.
    let tau_r = RHO_S * D * D / (60.0 * LIQUID.1);
    let dt = tau_r / 20.0;
    let mut dem = lone_grain(D, RHO_S, dt);
    let w0 = 10.0;
    dem.p.w[0] = V3::new(0.0, w0, 0.0);
    let mut c = coupler(
        &DragSpec::SchillerNaumann {},
        SchemeSpec::PatankarStep,
        LIQUID,
        false,
    )
    .with_forces(Forces {
        rotation: true,
        ..Forces::default()
    });
    let fluid = UniformFluid::at_rest(LIQUID.0, gravity(), 1.0);
    let mut worst: f64 = 0.0;
    for n in 1..=60 {
        coupling::advance(&mut dem, &mut c, &fluid, 1).unwrap();
        let exact = w0 * (-(n as f64) * dt / tau_r).exp();
        worst = worst.max((dem.p.w[0].y - exact).abs() / w0);
    }
    let t = c.torques(&dem.p.w)[0].y;
    let stokes = -8.0 * PI * LIQUID.1 * (0.5 * D).powi(3) * dem.p.w[0].y;
    println!("spin-down: max error {worst:.2e} ω0; torque {t:.4e} vs Stokes {stokes:.4e} N m");
    assert!(worst < 0.01, "{worst}");
    assert!((t / stokes - 1.0).abs() < 1e-9);
}
