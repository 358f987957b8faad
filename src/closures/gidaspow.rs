//! The Gidaspow (1994) drag: Ergun's packed-bed law in dense regions and Wen & Yu's
//! fluidisation law in dilute ones.
//!
//! D. Gidaspow, *Multiphase Flow and Fluidization*, Academic Press, 1994 (§5.3, eqs. 5.61 and
//! 5.64); S. Ergun, "Fluid flow through packed columns", Chem. Eng. Prog. 48 (1952) 89–94;
//! C. Y. Wen & Y. H. Yu, "Mechanics of fluidization", Chem. Eng. Prog. Symp. Ser. 62 (1966)
//! 100–111.
//!
//! The momentum exchange coefficient per unit volume, β_v (kg m⁻³ s⁻¹, drag density
//! β_v (u_f − v)), with the interstitial slip |u_f − v|:
//!
//! ε < 0.8 (Ergun):   β_v = 150 (1 − ε)² η / (ε d²) + 1.75 (1 − ε) ρ_f |u_f − v| / d,
//!
//! ε ≥ 0.8 (Wen–Yu):  β_v = ¾ C_d ε (1 − ε) ρ_f |u_f − v| / d · ε^(−2.65),
//!
//! C_d = 24/Re_s (1 + 0.15 Re_s^0.687) for Re_s < 1000, 0.44 above, Re_s = ε ρ_f d |u_f − v|/η.
//!
//! Per grain β = β_v V/(1 − ε). In a fixed bed the fluid's balance −ε∇p = β_v U/ε (superficial
//! U, slip U/ε) is Ergun's pressure drop exactly, which makes this the law to check the
//! coupled fluid against Ergun; and a lone grain (ε = 1) feels Schiller–Naumann's drag. The
//! switch at ε = 0.8 is a jump in β (the law's known flaw, kept as published).
use super::{DragInput, DragLaw};

/// Ergun below ε = 0.8, Wen–Yu above (`model = "gidaspow"`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Gidaspow;

/// The fluid fraction at which the law switches from Ergun to Wen–Yu.
pub const SWITCH: f64 = 0.8;

impl DragLaw for Gidaspow {
    fn beta(&self, s: &DragInput) -> f64 {
        let (d, eta, rho, eps) = (s.diameter, s.viscosity, s.fluid_density, s.fluid_fraction);
        let volume = std::f64::consts::PI / 6.0 * d.powi(3);
        if eps < SWITCH {
            // β_v V/(1 − ε)
            volume * (150.0 * (1.0 - eps) * eta / (eps * d * d) + 1.75 * rho * s.slip / d)
        } else {
            let re = s.superficial_reynolds();
            // ¾ C_d ε^(−1.65) ρ |slip| / d · V, written with C_d Re_s (regular at zero slip).
            let cd_re = if re < 1000.0 {
                24.0 * (1.0 + 0.15 * re.powf(0.687))
            } else {
                0.44 * re
            };
            volume * 0.75 * cd_re * eta / (eps * d * d) * eps.powf(-1.65)
        }
    }

    fn name(&self) -> &'static str {
        "gidaspow"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closures::reference::ergun_pressure_gradient;
    use std::f64::consts::PI;

    fn input(eps: f64, slip: f64) -> DragInput {
        DragInput {
            diameter: 2e-3,
            fluid_density: 1000.0,
            viscosity: 1e-3,
            fluid_fraction: eps,
            slip,
        }
    }

    #[test]
    fn a_fixed_bed_balance_is_ergun() {
        // n β (U/ε) / ε = Ergun's Δp/L, n = (1 − ε)/V grains per m³.
        for eps in [0.36, 0.4, 0.476, 0.6, 0.79] {
            for u in [1e-4, 1e-2, 0.3] {
                let i = input(eps, u / eps);
                let n = (1.0 - eps) / (PI / 6.0 * 8e-9);
                let dp = n * Gidaspow.beta(&i) * u / (eps * eps);
                let ergun = ergun_pressure_gradient(eps, 2e-3, 1000.0, 1e-3, u);
                assert!(
                    (dp / ergun - 1.0).abs() < 1e-12,
                    "ε {eps}, U {u}: {dp} vs {ergun}"
                );
            }
        }
    }

    #[test]
    fn dilute_side_is_wen_yu() {
        // ε = 0.9, Re_s = 0.9 · 1000 · 2e-3 · 0.05 / 1e-3 = 90.
        let i = input(0.9, 0.05);
        let re: f64 = 90.0;
        let cd = 24.0 / re * (1.0 + 0.15 * re.powf(0.687));
        let beta_v = 0.75 * cd * 0.9 * 0.1 * 1000.0 * 0.05 / 2e-3 * 0.9f64.powf(-2.65);
        let want = beta_v * (PI / 6.0 * 8e-9) / 0.1;
        assert!((Gidaspow.beta(&i) / want - 1.0).abs() < 1e-12);
    }
}
