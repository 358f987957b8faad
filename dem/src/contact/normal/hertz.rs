//! Hertz–Mindlin normal contact with the damping of LIGGGHTS' `gran model hertz`
//! (Di Renzo & Di Maio, Chem. Eng. Sci. 59, 2004; Tsuji, Tanaka & Ishida, Powder Technol.
//! 71, 1992):
//!
//! k_n = 4/3 Y* sqrt(R* δ_n), S_n = 2 Y* sqrt(R* δ_n), k_t = S_t = 8 G* sqrt(R* δ_n),
//! γ_n = −2 sqrt(5/6) β sqrt(S_n m*), γ_t = −2 sqrt(5/6) β sqrt(S_t m*),
//! F_n = k_n δ_n − γ_n v_n,
//!
//! with β = ln e / sqrt(ln² e + π²), and for one material Y* = E / (2(1 − ν²)),
//! G* = E / (4(2 − ν)(1 + ν)). `limitForce off`: F_n is not clipped at zero.
use super::beta;
use crate::contact::{NormalInput, NormalModel, NormalOutput};

/// Hertz normal law with LIGGGHTS' viscoelastic damping.
#[derive(Debug, Clone, Copy)]
pub struct Hertz {
    /// Effective Young's modulus Y* (Pa).
    pub y_eff: f64,
    /// Effective shear modulus G* (Pa).
    pub g_eff: f64,
    /// β (≤ 0).
    pub beta: f64,
}

impl Hertz {
    /// From one material's E, ν and e.
    pub fn new(youngs: f64, poisson: f64, restitution: f64) -> Hertz {
        Hertz {
            y_eff: youngs / (2.0 * (1.0 - poisson * poisson)),
            g_eff: youngs / (4.0 * (2.0 - poisson) * (1.0 + poisson)),
            beta: beta(restitution),
        }
    }
}

const SQRT_FIVE_SIXTHS: f64 = 0.912_870_929_175_276_9;

impl NormalModel for Hertz {
    #[inline]
    fn force(&self, c: &NormalInput) -> NormalOutput {
        let s = (c.reff * c.deltan).sqrt();
        let sn = 2.0 * self.y_eff * s;
        let st = 8.0 * self.g_eff * s;
        let kn = 4.0 / 3.0 * self.y_eff * s;
        let gamman = -2.0 * SQRT_FIVE_SIXTHS * self.beta * (sn * c.meff).sqrt();
        let gammat = -2.0 * SQRT_FIVE_SIXTHS * self.beta * (st * c.meff).sqrt();
        NormalOutput {
            fn_: kn * c.deltan - gamman * c.vn,
            kt: st,
            gammat,
        }
    }
    /// ∫ F dδ = 8/15 Y* sqrt(R*) δ^(5/2).
    fn elastic_energy(&self, deltan: f64, reff: f64) -> f64 {
        8.0 / 15.0 * self.y_eff * reff.sqrt() * deltan.powf(2.5)
    }
    fn name(&self) -> &'static str {
        "hertz"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elastic_force_is_hertz_law() {
        // F = 4/3 Y* sqrt(R*) δ^(3/2) (Johnson 1985, eq. 4.23) when e = 1 (β = 0).
        let h = Hertz::new(5e6, 0.3, 1.0);
        let c = NormalInput {
            deltan: 1e-5,
            vn: -0.3,
            reff: 5e-4,
            meff: 1e-5,
        };
        let f = h.force(&c).fn_;
        let expect =
            4.0 / 3.0 * 5e6 / (2.0 * (1.0 - 0.09)) * (5e-4f64).sqrt() * (1e-5f64).powf(1.5);
        assert!((f - expect).abs() < 1e-12 * expect);
    }

    #[test]
    fn damping_opposes_approach() {
        let h = Hertz::new(5e6, 0.3, 0.5);
        let c = |vn| NormalInput {
            deltan: 1e-5,
            vn,
            reff: 5e-4,
            meff: 1e-5,
        };
        assert!(h.force(&c(-0.1)).fn_ > h.force(&c(0.0)).fn_);
        assert!(h.force(&c(0.1)).fn_ < h.force(&c(0.0)).fn_);
    }
}
