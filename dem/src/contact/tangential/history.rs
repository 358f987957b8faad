//! Tangential spring with history and Coulomb cap, as LIGGGHTS' `tangential history`
//! (Mindlin & Deresiewicz no-slip spring, Cundall & Strack 1979 truncation):
//!
//! δ_t ← δ_t + v_tr Δt, then δ_t ← δ_t − (δ_t·n) n (rotation into the tangent plane);
//! F_t = −k_t δ_t; if |k_t δ_t| > μ |F_n| the force is scaled to μ |F_n| and the history set
//! to δ_t = −F_t / k_t (sliding, no damping); otherwise F_t ← F_t − γ_t v_tr (sticking, the
//! damping added outside the Coulomb cap, exactly as LIGGGHTS does).
use crate::contact::{NormalOutput, TangentialModel, V3};

/// LIGGGHTS' `tangential history`.
#[derive(Debug, Clone, Copy, Default)]
pub struct TangentialHistory;

impl TangentialModel for TangentialHistory {
    #[inline]
    fn force(&self, shear: &mut V3, vtr: &V3, n: &V3, nf: &NormalOutput, mu: f64, dt: f64) -> V3 {
        *shear += vtr * dt;
        let rsht = shear.dot(n);
        *shear -= n * rsht;
        let shrmag = shear.norm();
        let mut ft = -*shear * nf.kt;
        let ft_shear = nf.kt * shrmag;
        let ft_friction = mu * nf.fn_.abs();
        if ft_shear > ft_friction {
            if shrmag != 0.0 {
                ft *= ft_friction / ft_shear;
                *shear = -ft / nf.kt;
            } else {
                ft = V3::zeros();
            }
        } else {
            ft -= vtr * nf.gammat;
        }
        ft
    }
    fn name(&self) -> &'static str {
        "history"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_never_exceeds_the_coulomb_cap_while_sliding() {
        let nf = NormalOutput {
            fn_: 1.0,
            kt: 1e4,
            gammat: 0.0,
        };
        let n = V3::new(0.0, 0.0, 1.0);
        let mut shear = V3::zeros();
        let v = V3::new(1.0, 0.0, 0.0);
        for _ in 0..100 {
            let f = TangentialHistory.force(&mut shear, &v, &n, &nf, 0.5, 1e-4);
            assert!(f.norm() <= 0.5 + 1e-12);
            assert!(f.x <= 0.0, "friction opposes the slip");
        }
        assert!(
            (TangentialHistory
                .force(&mut shear, &v, &n, &nf, 0.5, 1e-4)
                .norm()
                - 0.5)
                .abs()
                < 1e-12
        );
    }
}
