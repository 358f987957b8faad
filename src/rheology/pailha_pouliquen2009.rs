//! Reynolds dilatancy of a dense granular assembly after Pailha & Pouliquen ("A two-phase
//! flow description of the initiation of underwater granular avalanches", J. Fluid Mech.
//! 633, 115–135, 2009), the closure that lets a dense immersed column suck fluid in and a
//! loose one expel it (Rondon, Pouliquen & Aussillous 2011). Sheared at |γ̇|, the grains
//! dilate or compact toward an equilibrium solid fraction φ_eq, and the friction is raised
//! or lowered by the dilatancy angle ψ:
//!
//! ```text
//! tan ψ = K (φ − φ_eq(I_m)),
//! μ_eff = μ(I_m) + tan ψ                      (τ = μ_eff p_s),
//! ∇·u_s = |γ̇| tan ψ,  i.e.  Dφ/Dt = −φ |γ̇| tan ψ,
//! φ_eq(I_m) = φ_c / (1 + sqrt(I_m²/2)),   I_m² = I² + 2J   (so I_m²/2 = J + I²/2).
//! ```
//!
//! Denser than φ_eq (tan ψ > 0) the grains dilate and are stronger than the steady law;
//! looser (tan ψ < 0) they compact and are weaker; at φ = φ_eq, ψ = 0. The rate law relaxes
//! φ to φ_eq over a shear strain of order 1/(K φ_eq) (tested below against its closed-form
//! solution).
//!
//! φ_eq: without inertia (I² ≪ J) it is φ_c/(1 + J^½), the φ(J) of Boyer, Guazzelli &
//! Pouliquen (2011, [`super::boyer2011::MuJ::solid_fraction`], checked below), which is also
//! what sedFoam's dilatancy model evaluates (SedFoam/sedfoam,
//! `solver/granularRheologyModels/DilatancyModel/MuIvdila/MuIvdila.C`, read with the `search`
//! tool: the equilibrium fraction α_c/(1 + sqrt(I_v)) with I_v the viscous number, and the
//! dilatancy K_dila (α − α_eq)). The inertial regime enters through Trulsson, Andreotti &
//! Claudin's (2012) K = J + α I² with α = ½ (= I_m²/2, [`super::trulsson2012`]): that
//! extension is ours; dry (J = 0) it gives φ_c/(1 + I/√2) ≈ φ_c (1 − 0.71 I), steeper than
//! the linear φ(I) of dry glass beads (GDR MiDi 2004: a drop of order 0.1–0.2 per unit I),
//! so dry use takes a φ_c and K fitted to the grains at hand.
//!
//! Dry grains: dilatancy is a property of the packing, not of the fluid, so the closure is
//! not refused for a dry case (J = 0). Without a liquid there is no pore-pressure feedback
//! (air drains at once) and the dilatancy only changes the friction and the solid fraction.
//!
//! Constants: φ_c defaults to 0.585, Boyer et al.'s φ_m (then φ_eq(J) is their φ(J)); K has
//! no default: the values in use span an order of magnitude (sedFoam's collapse tutorial
//! uses K of order 4–40 and φ_c ≈ 0.57–0.585 per /work/shared/reference.md — the tutorial's
//! own files could not be read here, so these are unverified), and Pailha & Pouliquen's
//! fitted K and their exact form of φ_eq(J) could not be read in a stored copy of the paper
//! either. A positive K ≥ 0 and φ_c in (0.3, 0.74) are enforced by the case file
//! ([`super::spec::DilatancySpec::validate`]).
use super::{FrictionLaw, State};

/// Default φ_c: Boyer, Guazzelli & Pouliquen's (2011) φ_m.
pub const DEFAULT_PHI_C: f64 = super::boyer2011::DEFAULT_PHI_M;

/// The dilatancy closure tan ψ = K (φ − φ_eq(I_m)) of Pailha & Pouliquen (2009).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dilatancy {
    /// K, the dilatancy coefficient (≥ 0).
    pub k: f64,
    /// φ_c, the equilibrium solid fraction of quasi-static shear (I_m → 0).
    pub phi_c: f64,
}

impl Dilatancy {
    /// φ_eq = φ_c / (1 + sqrt(I_m²/2)) at the mixed number I_m ≥ 0 (0 at I_m = ∞).
    pub fn equilibrium_fraction_at(&self, i_m: f64) -> f64 {
        if i_m.is_infinite() {
            return 0.0;
        }
        self.phi_c / (1.0 + i_m * std::f64::consts::FRAC_1_SQRT_2)
    }

    /// φ_eq at `state` (its I_m = sqrt(I² + 2J)).
    pub fn equilibrium_fraction(&self, state: &State) -> f64 {
        self.equilibrium_fraction_at(state.mixed_number())
    }

    /// tan ψ = K (φ − φ_eq) at `state` (φ its solid fraction): > 0 denser than φ_eq.
    pub fn tan_psi(&self, state: &State) -> f64 {
        self.k * (state.solid_fraction - self.equilibrium_fraction(state))
    }

    /// μ + tan ψ: the friction of the law `law` with the dilatancy at `state`.
    pub fn friction(&self, law: &dyn FrictionLaw, state: &State) -> f64 {
        law.mu(state) + self.tan_psi(state)
    }

    /// The grains' dilation rate ∇·u_s = |γ̇| tan ψ (1/s): Dφ/Dt = −φ ∇·u_s.
    pub fn dilation_rate(&self, state: &State) -> f64 {
        state.shear_rate.abs() * self.tan_psi(state)
    }

    /// ∂(∇·u_s)/∂p_s at `state` (1/(Pa s), ≤ 0): how fast the dilation rate falls as the
    /// contact pressure rises. With dI_m/dp_s = −I_m/(2 p_s) (I ∝ p_s^(−½), J ∝ p_s^(−1)),
    /// ∂φ_eq/∂p_s = φ_c I_m / (2√2 p_s (1 + I_m/√2)²) and the derivative is −|γ̇| K ∂φ_eq/∂p_s;
    /// 0 where p_s ≤ 0 (φ_eq = 0 there, whatever p_s) or at rest. The two-fluid model's
    /// pore-pressure stage takes the dilatancy implicitly with it (Newton).
    pub fn dilation_rate_slope(&self, state: &State) -> f64 {
        let p = state.pressure;
        let i_m = state.mixed_number();
        if p <= 0.0 || !i_m.is_finite() || state.shear_rate == 0.0 {
            return 0.0;
        }
        let a = 1.0 + i_m * std::f64::consts::FRAC_1_SQRT_2;
        let dphi_eq = self.phi_c * i_m / (2.0 * std::f64::consts::SQRT_2 * p * a * a);
        -state.shear_rate.abs() * self.k * dphi_eq
    }

    /// A one-line description with its constants.
    pub fn describe(&self) -> String {
        format!(
            "dilatancy tan psi = K (phi - phi_eq), phi_eq = phi_c/(1 + sqrt(I_m^2/2)), K = {}, phi_c = {} (Pailha & Pouliquen 2009)",
            self.k, self.phi_c
        )
    }
}

/// A friction law with the dilatancy closure added, μ_eff = max(μ(X) + tan ψ, 0), as a
/// [`FrictionLaw`] the regularisations can read (they call [`FrictionLaw::shear_stress`]):
/// what the two-fluid continuum evaluates in its granular cells. μ_eff is clipped at 0 where a
/// very loose packing (tan ψ < −μ) would make the friction negative.
#[derive(Debug, Clone, Copy)]
pub struct Dilated<'a> {
    /// The steady friction law μ(X).
    pub law: &'a dyn FrictionLaw,
    /// The dilatancy closure.
    pub dilatancy: &'a Dilatancy,
}

impl FrictionLaw for Dilated<'_> {
    fn number(&self) -> super::Number {
        self.law.number()
    }

    fn mu_at(&self, x: f64) -> f64 {
        self.law.mu_at(x)
    }

    fn dmu_dx(&self, x: f64) -> f64 {
        self.law.dmu_dx(x)
    }

    fn static_friction(&self) -> f64 {
        self.law.static_friction()
    }

    fn describe(&self) -> String {
        format!("{} + {}", self.law.describe(), self.dilatancy.describe())
    }

    fn needs_fluid_viscosity(&self) -> bool {
        self.law.needs_fluid_viscosity()
    }

    fn mu(&self, state: &State) -> f64 {
        self.dilatancy.friction(self.law, state).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rheology::boyer2011::MuJ;
    use crate::rheology::jop2006::MuI;
    use crate::rheology::spec::{GLASS_I0, GLASS_MU_2, GLASS_MU_S};

    const DIL: Dilatancy = Dilatancy {
        k: 4.0,
        phi_c: 0.585,
    };

    /// 225 μm glass beads at p_s = 40 Pa sheared at 2 1/s in a 12 mPa s liquid (Rondon et
    /// al. 2011's scene), at solid fraction `phi`.
    fn state(phi: f64) -> State {
        State {
            pressure: 40.0,
            shear_rate: 2.0,
            solid_fraction: phi,
            fluid_viscosity: 12e-3,
            pore_pressure: 0.0,
            diameter: 225e-6,
            grain_density: 2500.0,
        }
    }

    fn glass() -> MuI {
        MuI {
            mu_s: GLASS_MU_S,
            mu_2: GLASS_MU_2,
            i0: GLASS_I0,
        }
    }

    /// The slope of the dilation rate in p_s is its centred finite difference, in the
    /// viscous, mixed and inertial regimes.
    #[test]
    fn dilation_rate_slope_is_its_derivative() {
        for (p, d, eta) in [(40.0, 225e-6, 12e-3), (400.0, 2e-3, 1e-3), (5.0, 1e-3, 0.0)] {
            let s = State {
                pressure: p,
                diameter: d,
                fluid_viscosity: eta,
                ..state(0.6)
            };
            let h = 1e-5 * p;
            let rate = |p: f64| DIL.dilation_rate(&State { pressure: p, ..s });
            let fd = (rate(p + h) - rate(p - h)) / (2.0 * h);
            let slope = DIL.dilation_rate_slope(&s);
            assert!(
                slope < 0.0 && (slope / fd - 1.0).abs() < 1e-6,
                "{slope} vs {fd}"
            );
        }
        assert_eq!(
            DIL.dilation_rate_slope(&state(0.6).with_shear_rate(0.0)),
            0.0
        );
        let free = State {
            pressure: 0.0,
            ..state(0.6)
        };
        assert_eq!(DIL.dilation_rate_slope(&free), 0.0);
    }

    /// The wrapped law's shear stress is (μ + tan ψ) p_s, clipped at 0.
    #[test]
    fn dilated_law_adds_tan_psi_to_the_stress() {
        let law = glass();
        let d = Dilated {
            law: &law,
            dilatancy: &DIL,
        };
        let s = state(0.62);
        let want = (law.mu(&s) + DIL.tan_psi(&s)) * s.pressure;
        assert!((d.shear_stress(&s) - want).abs() < 1e-12 * want);
        let very_loose = state(0.3);
        assert!(law.mu(&very_loose) + DIL.tan_psi(&very_loose) < 0.0);
        assert_eq!(d.mu(&very_loose), 0.0);
    }

    #[test]
    fn no_dilatancy_at_the_equilibrium_fraction() {
        let phi_eq = DIL.equilibrium_fraction(&state(0.0));
        assert!(phi_eq > 0.5 && phi_eq < DIL.phi_c, "{phi_eq}");
        let s = state(phi_eq);
        assert_eq!(DIL.tan_psi(&s), 0.0);
        assert_eq!(DIL.dilation_rate(&s), 0.0);
        assert_eq!(DIL.friction(&glass(), &s), glass().mu(&s));
        // Quasi-static shear: φ_eq → φ_c.
        assert_eq!(DIL.equilibrium_fraction_at(0.0), DIL.phi_c);
        // No contact pressure: no equilibrium packing.
        assert_eq!(DIL.equilibrium_fraction_at(f64::INFINITY), 0.0);
    }

    /// Denser than φ_eq: dilates (∇·u_s > 0) and is stronger; looser: compacts, weaker; and
    /// tan ψ is linear in φ − φ_eq with slope K.
    #[test]
    fn dense_dilates_and_strengthens_loose_compacts_and_weakens() {
        let law = glass();
        let phi_eq = DIL.equilibrium_fraction(&state(0.0));
        for dphi in [0.03, 1e-4] {
            let (dense, loose) = (state(phi_eq + dphi), state(phi_eq - dphi));
            assert!(DIL.tan_psi(&dense) > 0.0 && DIL.dilation_rate(&dense) > 0.0);
            assert!(DIL.friction(&law, &dense) > law.mu(&dense));
            assert!(DIL.tan_psi(&loose) < 0.0 && DIL.dilation_rate(&loose) < 0.0);
            assert!(DIL.friction(&law, &loose) < law.mu(&loose));
            assert!((DIL.tan_psi(&dense) - DIL.k * dphi).abs() < 1e-12);
        }
        let none = Dilatancy { k: 0.0, ..DIL };
        assert_eq!(none.tan_psi(&state(0.62)), 0.0);
    }

    /// Without inertia (d → 0, I = 0) φ_eq is Boyer et al.'s φ(J) = φ_m/(1 + J^½).
    #[test]
    fn viscous_limit_is_boyers_phi_of_j() {
        let boyer = MuJ::default();
        let dil = Dilatancy {
            phi_c: boyer.phi_m,
            ..DIL
        };
        for shear in [1e-3, 0.5, 40.0] {
            let s = State {
                diameter: 0.0,
                shear_rate: shear,
                ..state(0.58)
            };
            let (ours, theirs) = (
                dil.equilibrium_fraction(&s),
                boyer.solid_fraction(s.viscous_number()),
            );
            assert!((ours - theirs).abs() < 1e-15, "{ours} vs {theirs}");
        }
    }

    /// At fixed p_s and |γ̇|, Dφ/Dt = −φ |γ̇| K (φ − φ_eq) relaxes φ to φ_eq from either
    /// side; its solution is φ(t) = φ_eq / (1 − (1 − φ_eq/φ0) exp(−K |γ̇| φ_eq t)). A
    /// fourth-order Runge–Kutta integration of the closure's rate matches it.
    #[test]
    fn solid_fraction_relaxes_to_equilibrium() {
        let phi_eq = DIL.equilibrium_fraction(&state(0.0));
        let rate = |phi: f64| -phi * DIL.dilation_rate(&state(phi));
        let lambda = DIL.k * 2.0 * phi_eq;
        for phi0 in [0.62, 0.50] {
            let (mut phi, dt, steps) = (phi0, 0.01 / lambda, 1000);
            for _ in 0..steps {
                let k1 = rate(phi);
                let k2 = rate(phi + 0.5 * dt * k1);
                let k3 = rate(phi + 0.5 * dt * k2);
                let k4 = rate(phi + dt * k3);
                phi += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            let t = steps as f64 * dt;
            let exact = phi_eq / (1.0 - (1.0 - phi_eq / phi0) * (-lambda * t).exp());
            assert!((phi - exact).abs() < 1e-12, "{phi} vs {exact}");
            // Ten relaxation strains: within e^-10 of the equilibrium.
            assert!((phi - phi_eq).abs() < 1e-4 * (phi0 - phi_eq).abs());
        }
    }
}
