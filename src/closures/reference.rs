//! Reference formulas the validations compare against — **not used by the solver**.
//!
//! The tests and validation scripts of the coupling (settling, hindered settling, packed and
//! fluidised beds) need classical results to compare a run with. They live here, each with
//! its source, so that every validation uses the same one; the coupling itself never calls
//! them (its drag comes from a [`super::DragLaw`]). All SI; g = [`crate::GRAVITY`] unless
//! passed.
use super::{DragInput, DragLaw};

/// Stokes' terminal velocity of a sphere (Stokes 1851), valid for Re ≪ 1:
///
/// u_t = (ρ_s − ρ_f) g d² / (18 η)   (m/s).
pub fn stokes_velocity(d: f64, rho_s: f64, rho_f: f64, eta: f64, g: f64) -> f64 {
    (rho_s - rho_f) * g * d * d / (18.0 * eta)
}

/// Terminal speed (m/s) of a lone grain of diameter `d` and density `rho_s` under the drag
/// law `law`, in a uniform fluid of density `rho_f`, viscosity `eta` and fluid fraction `eps`
/// at rest: the root of the force balance
///
/// |ρ_s − ρ_f| V g = β(u) u,   V = π d³/6,
///
/// by bisection (to machine precision; β(u) u grows with u for every law). The reference a
/// coupled run's settling (or rising, ρ_s < ρ_f) speed is compared with, independent of any
/// time stepping.
pub fn terminal_velocity(
    law: &dyn DragLaw,
    d: f64,
    rho_s: f64,
    rho_f: f64,
    eta: f64,
    eps: f64,
    g: f64,
) -> f64 {
    let weight = (rho_s - rho_f).abs() * std::f64::consts::PI * d.powi(3) / 6.0 * g;
    let excess = |u: f64| {
        let s = DragInput {
            diameter: d,
            fluid_density: rho_f,
            viscosity: eta,
            fluid_fraction: eps,
            slip: u,
        };
        law.force(&s) - weight
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while excess(hi) < 0.0 && hi < 1e300 {
        hi *= 2.0;
    }
    for _ in 0..1100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if excess(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Archimedes number Ar = ρ_f (ρ_s − ρ_f) g d³ / η².
pub fn archimedes(d: f64, rho_s: f64, rho_f: f64, eta: f64, g: f64) -> f64 {
    rho_f * (rho_s - rho_f) * g * d.powi(3) / (eta * eta)
}

/// Richardson & Zaki (1954, Trans. Instn Chem. Engrs 32:35, table 1 without the wall terms
/// d/D) exponent n of the hindered settling law u/u_t = (1 − φ)^n, at the terminal Reynolds
/// number Re_t = ρ_f d u_t / η of a lone grain:
///
/// n = 4.65 (Re_t ≤ 0.2), 4.35 Re_t^(−0.03) (0.2 < Re_t ≤ 1), 4.45 Re_t^(−0.1) (1 < Re_t ≤ 500),
/// 2.39 (Re_t > 500).
///
/// The table is piecewise: n jumps by up to 2 % at the bounds, as in the paper.
pub fn richardson_zaki_exponent(re_t: f64) -> f64 {
    if re_t <= 0.2 {
        4.65
    } else if re_t <= 1.0 {
        4.35 * re_t.powf(-0.03)
    } else if re_t <= 500.0 {
        4.45 * re_t.powf(-0.1)
    } else {
        2.39
    }
}

/// Hindered settling velocity of a suspension of solid fraction `phi` (Richardson & Zaki
/// 1954): u = u_t (1 − φ)^n(Re_t), with Re_t from `u_t`.
pub fn richardson_zaki_velocity(u_t: f64, phi: f64, d: f64, rho_f: f64, eta: f64) -> f64 {
    let n = richardson_zaki_exponent(rho_f * d * u_t / eta);
    u_t * (1.0 - phi).powf(n)
}

/// Ergun (1952, Chem. Eng. Prog. 48:89) pressure gradient across a packed bed of porosity
/// `eps` (fluid fraction) and grain diameter `d`, for a superficial velocity `u`:
///
/// −dp/dz = 150 η (1 − ε)² U / (ε³ d²) + 1.75 ρ_f (1 − ε) U² / (ε³ d)   (Pa/m).
pub fn ergun_pressure_gradient(eps: f64, d: f64, rho_f: f64, eta: f64, u: f64) -> f64 {
    let phi = 1.0 - eps;
    let e3 = eps.powi(3);
    150.0 * eta * phi * phi * u / (e3 * d * d) + 1.75 * rho_f * phi * u * u.abs() / (e3 * d)
}

/// Ergun's minimum fluidisation velocity (m/s, superficial) of a bed of fluid fraction `eps`:
/// the U at which Ergun's pressure gradient ([`ergun_pressure_gradient`]) carries the bed's
/// buoyant weight (1 − ε)(ρ_s − ρ_f) g, the positive root of
/// 1.75 ρ_f U²/(ε³ d) + 150 η (1 − ε) U/(ε³ d²) = (ρ_s − ρ_f) g.
pub fn ergun_minimum_fluidisation(
    eps: f64,
    d: f64,
    rho_s: f64,
    rho_f: f64,
    eta: f64,
    g: f64,
) -> f64 {
    let e3 = eps.powi(3);
    let a = 1.75 * rho_f / (e3 * d);
    let b = 150.0 * eta * (1.0 - eps) / (e3 * d * d);
    let c = (rho_s - rho_f) * g;
    // 2c / (b + √(b² + 4ac)): the stable form of the positive root.
    2.0 * c / (b + (b * b + 4.0 * a * c).sqrt())
}

/// Wen & Yu (1966, AIChE J. 12:610) Reynolds number at minimum fluidisation,
///
/// Re_mf = sqrt(33.7² + 0.0408 Ar) − 33.7,
///
/// Ergun's balance with their empirical 1/(ψ ε_mf³) ≈ 14 and (1 − ε_mf)/(ψ² ε_mf³) ≈ 11.
pub fn wen_yu_reynolds(ar: f64) -> f64 {
    (33.7f64.powi(2) + 0.0408 * ar).sqrt() - 33.7
}

/// Wen & Yu minimum fluidisation velocity U_mf = Re_mf η / (ρ_f d) (m/s, superficial).
pub fn wen_yu_velocity(d: f64, rho_s: f64, rho_f: f64, eta: f64, g: f64) -> f64 {
    wen_yu_reynolds(archimedes(d, rho_s, rho_f, eta, g)) * eta / (rho_f * d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GRAVITY;

    #[test]
    fn stokes_velocity_of_a_glass_bead_in_water() {
        // 100 μm glass in water: 1500 × 9.81 × 1e-8 / 0.018 = 8.175 mm/s.
        let u = stokes_velocity(1e-4, 2500.0, 1000.0, 1e-3, GRAVITY);
        assert!((u - 8.175e-3).abs() < 1e-6, "{u}");
    }

    #[test]
    fn richardson_zaki_table() {
        assert_eq!(richardson_zaki_exponent(0.01), 4.65);
        assert!((richardson_zaki_exponent(1.0) - 4.35).abs() < 1e-12);
        assert!((richardson_zaki_exponent(100.0) - 4.45 * 100f64.powf(-0.1)).abs() < 1e-12);
        assert_eq!(richardson_zaki_exponent(1e4), 2.39);
        // The exponent decreases with Re_t overall (viscous 4.65 → inertial 2.39).
        assert!(richardson_zaki_exponent(0.1) > richardson_zaki_exponent(10.0));
        assert!(richardson_zaki_exponent(10.0) > richardson_zaki_exponent(1e3));
    }

    #[test]
    fn wen_yu_is_ergun_with_their_constants() {
        // At minimum fluidisation the bed's buoyant weight per volume (1 − ε)(ρ_s − ρ_f) g
        // equals Ergun's gradient. Dividing by (1 − ε) η² / (ρ_f d³):
        // 150 (1 − ε)/ε³ Re + 1.75/ε³ Re² = Ar; Wen & Yu take (1 − ε)/ε³ = 11, 1/ε³ = 14.
        // Solve that quadratic independently and compare.
        for ar in [1.0f64, 1e2, 1e4, 1e6, 1e8] {
            let (a, b) = (1.75 * 14.0, 150.0 * 11.0);
            let re = (-b + (b * b + 4.0 * a * ar).sqrt()) / (2.0 * a);
            let r = wen_yu_reynolds(ar) / re;
            // 33.7 and 0.0408 are Wen & Yu's roundings of 1650/49 = 33.67 and 1/24.5 = 0.04082.
            assert!((r - 1.0).abs() < 2e-3, "Ar = {ar}: {r}");
        }
    }

    #[test]
    fn terminal_velocity_of_stokes_drag_is_stokes_velocity() {
        // A law with β = 3π η d exactly, whose balance has Stokes' closed form.
        #[derive(Debug)]
        struct Stokes;
        impl DragLaw for Stokes {
            fn beta(&self, s: &DragInput) -> f64 {
                s.stokes_beta()
            }
            fn name(&self) -> &'static str {
                "stokes"
            }
        }
        for (d, rs) in [(1e-4, 2500.0), (2e-3, 7800.0), (5e-4, 200.0)] {
            let u = terminal_velocity(&Stokes, d, rs, 1000.0, 1e-3, 1.0, GRAVITY);
            let exact = stokes_velocity(d, rs, 1000.0, 1e-3, GRAVITY).abs();
            assert!(((u - exact) / exact).abs() < 1e-14, "{u} vs {exact}");
        }
    }

    #[test]
    fn ergun_onset_carries_the_bed_weight() {
        for (eps, d, eta) in [(0.4, 1e-3, 1e-3), (0.45, 2e-3, 1e-3), (0.42, 1e-4, 5e-2)] {
            let u = ergun_minimum_fluidisation(eps, d, 2500.0, 1000.0, eta, 9.81);
            let weight = (1.0 - eps) * 1500.0 * 9.81;
            let dp = ergun_pressure_gradient(eps, d, 1000.0, eta, u);
            assert!(
                u > 0.0 && (dp / weight - 1.0).abs() < 1e-12,
                "{u} {dp} {weight}"
            );
        }
    }

    #[test]
    fn ergun_is_odd_in_the_velocity() {
        let p = ergun_pressure_gradient(0.4, 1e-3, 1000.0, 1e-3, 0.01);
        let m = ergun_pressure_gradient(0.4, 1e-3, 1000.0, 1e-3, -0.01);
        assert_eq!(p, -m);
    }
}
