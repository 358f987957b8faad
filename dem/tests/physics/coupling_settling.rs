//! One glass sphere settling in quiescent water reaches the terminal velocity of every drag
//! law, with every scheme: the run's final speed against the root of the force balance
//! (ρ_s − ρ_f) V g = β(u) u found by bisection, within 1 %, at Re_t < 1 (d = 100 μm) and
//! Re_t ≈ 100 (d = 0.9 mm), in a lone-grain fluid (ε = 1) and in a prescribed porous one
//! (ε = 0.6, where the voidage corrections act). Then the transient against an accurate
//! integration of the same ODE, whose error must fall at first order in the step.
use crate::coupling_common::*;
use grainlab::closures::{self, DragSpec, SchemeSpec};
use grainlab_dem::coupling::UniformFluid;

/// (diameter, the Re_t band it must fall in at ε = 1, label).
const SIZES: [(f64, (f64, f64), &str); 2] = [
    (100e-6, (0.1, 1.0), "Re < 1"),
    (0.9e-3, (70.0, 150.0), "Re ≈ 100"),
];
const RHO_S: f64 = 2500.0;

#[test]
fn every_law_and_scheme_reaches_its_terminal_velocity() {
    let mut worst: f64 = 0.0;
    for spec in DragSpec::registry() {
        let law = closures::build(&spec);
        for scheme in SchemeSpec::registry() {
            for (d, band, label) in SIZES {
                for eps in [1.0, 0.6] {
                    let u_t = terminal_slip(law.as_ref(), d, RHO_S, WATER, eps);
                    let re = WATER.0 * d * u_t / WATER.1;
                    if eps == 1.0 {
                        assert!(
                            re > band.0 && re < band.1,
                            "{}: Re_t = {re} not {label}",
                            law.name()
                        );
                    }
                    // Relaxation time at the terminal state; a DEM step of a tenth of it, the
                    // fluid force refreshed every 2 steps (Δt_c β/m = 0.2: the explicit scheme
                    // is stable), 60 relaxation times.
                    let m = RHO_S * std::f64::consts::PI * d.powi(3) / 6.0;
                    let tau = m / beta(law.as_ref(), d, WATER, eps, u_t);
                    let dt = 0.1 * tau;
                    let mut dem = lone_grain(d, RHO_S, dt);
                    let mut c = coupler(&spec, scheme, WATER, false);
                    let fluid = UniformFluid::at_rest(WATER.0, gravity(), eps);
                    let w = run(&mut dem, &mut c, &fluid, 2, 300).unwrap();
                    let err = (-w.last().unwrap() - u_t).abs() / u_t;
                    println!(
                        "{:>16} {:>8} {label:>8} ε = {eps}: u_t = {u_t:.6e} m/s, Re_t = {re:.3}, run {:.6e}, error {err:.2e}",
                        law.name(),
                        scheme.name(),
                        -w.last().unwrap()
                    );
                    assert!(
                        err < 0.01,
                        "{} / {}: error {err}",
                        law.name(),
                        scheme.name()
                    );
                    worst = worst.max(err);
                }
            }
        }
    }
    println!("largest relative error: {worst:.2e}");
}

#[test]
fn dallavalle_terminal_velocity_has_a_closed_form() {
    // With C_d = (0.63 + 4.8/√Re)², the balance C_d Re² = (4/3) Ar is a quadratic in √Re:
    // 0.63 Re + 4.8 √Re = √(4 Ar / 3). Its root, against the coupled run with the Di Felice
    // law at ε = 1 (where it is Dallavalle's).
    let (rho_f, eta) = WATER;
    for (d, _, label) in SIZES {
        let ar = rho_f * (RHO_S - rho_f) * G * d.powi(3) / (eta * eta);
        let b = (4.0 * ar / 3.0).sqrt();
        let sqrt_re = (-4.8 + (4.8f64.powi(2) + 4.0 * 0.63 * b).sqrt()) / (2.0 * 0.63);
        let u_t = sqrt_re.powi(2) * eta / (rho_f * d);
        let spec = DragSpec::DiFelice {};
        let law = closures::build(&spec);
        let m = RHO_S * std::f64::consts::PI * d.powi(3) / 6.0;
        let dt = 0.1 * m / beta(law.as_ref(), d, WATER, 1.0, u_t);
        for scheme in SchemeSpec::registry() {
            let mut dem = lone_grain(d, RHO_S, dt);
            let mut c = coupler(&spec, scheme, WATER, false);
            let fluid = UniformFluid::at_rest(rho_f, gravity(), 1.0);
            let w = run(&mut dem, &mut c, &fluid, 1, 600).unwrap();
            let err = (-w.last().unwrap() - u_t).abs() / u_t;
            println!(
                "{label}, {}: closed form {u_t:.6e} m/s, error {err:.2e}",
                scheme.name()
            );
            assert!(err < 0.01, "{label}, {}: {err}", scheme.name());
        }
    }
}

#[test]
fn the_transient_converges_at_first_order() {
    // Reference: m dv/dt = (ρ_s − ρ_f) V g − β(v) v from rest, by RK4 at τ/4000. The coupled
    // runs at Δt = τ/5, τ/10, τ/20 (one DEM step per coupling) are compared with it over
    // 0 ≤ t ≤ 3τ; both schemes are first order (explicit or implicit Euler in the drag, and
    // the splitting of the fluid kick from the DEM step), so the error should halve with Δt.
    let d: f64 = 100e-6;
    let spec = DragSpec::SchillerNaumann {};
    let law = closures::build(&spec);
    let m = RHO_S * std::f64::consts::PI * d.powi(3) / 6.0;
    let weight = (RHO_S - WATER.0) * std::f64::consts::PI * d.powi(3) / 6.0 * G;
    let u_t = terminal_slip(law.as_ref(), d, RHO_S, WATER, 1.0);
    let tau = m / beta(law.as_ref(), d, WATER, 1.0, u_t);
    let accel = |v: f64| (weight - beta(law.as_ref(), d, WATER, 1.0, v) * v) / m;
    let exact = |t: f64| {
        let n = (t / (tau / 4000.0)).round() as usize;
        let h = t / n as f64;
        let mut v = 0.0;
        for _ in 0..n {
            let k1 = accel(v);
            let k2 = accel(v + 0.5 * h * k1);
            let k3 = accel(v + 0.5 * h * k2);
            let k4 = accel(v + h * k3);
            v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        v
    };
    for scheme in SchemeSpec::registry() {
        let mut errors = Vec::new();
        for per_tau in [5usize, 10, 20] {
            let dt = tau / per_tau as f64;
            let mut dem = lone_grain(d, RHO_S, dt);
            let mut c = coupler(&spec, scheme, WATER, false);
            let fluid = UniformFluid::at_rest(WATER.0, gravity(), 1.0);
            let w = run(&mut dem, &mut c, &fluid, 1, 3 * per_tau).unwrap();
            let err = w
                .iter()
                .enumerate()
                .map(|(k, w)| (-w - exact((k + 1) as f64 * dt)).abs())
                .fold(0.0, f64::max)
                / u_t;
            errors.push(err);
        }
        let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        println!(
            "{}: max errors {errors:?}, orders {orders:.3?}",
            scheme.name()
        );
        for p in orders {
            assert!((0.8..1.3).contains(&p), "{}: order {p}", scheme.name());
        }
    }
}
