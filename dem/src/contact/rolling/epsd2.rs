//! Elastic–plastic spring–dashpot rolling resistance, variant 2 (EPSD2), as LIGGGHTS'
//! `rolling_friction epsd2` (Iwashita & Oda, J. Eng. Mech. 124, 1998; Ai, Chen, Rotter &
//! Ooi, Powder Technol. 206, 2011, model C without the dashpot):
//!
//! ω_t = ω_r − (ω_r·n) n, k_r = k_t R*², M_r ← M_r + k_r ω_t Δt, |M_r| ≤ μ_r R* |F_n|,
//!
//! with ω_r = ω_i − ω_j for a pair (R* = r_i r_j/(r_i + r_j)) and R* = r against a wall.
//! Grain i receives −M_r and j receives +M_r.
use crate::contact::{NormalOutput, RollingModel, V3};

/// LIGGGHTS' EPSD2 rolling resistance.
#[derive(Debug, Clone, Copy, Default)]
pub struct Epsd2;

impl RollingModel for Epsd2 {
    #[inline]
    fn torque(
        &self,
        hist: &mut V3,
        wr: &V3,
        n: &V3,
        nf: &NormalOutput,
        reff: f64,
        mu_r: f64,
        dt: f64,
    ) -> V3 {
        let wt = wr - n * wr.dot(n);
        let kr = nf.kt * reff * reff;
        let mut t = *hist + wt * (dt * kr);
        let mag = t.norm();
        let max = nf.fn_.abs() * reff * mu_r;
        if mag > max {
            t *= max / mag;
        }
        *hist = t;
        t
    }
    fn name(&self) -> &'static str {
        "epsd2"
    }
}
