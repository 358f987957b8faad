//! Granular rheologies: friction laws and regularisations, one law per file, chosen
//! independently in the case file.
//!
//! The grains are a viscoplastic fluid whose deviatoric stress is τ = 2η D with
//!
//! ```text
//! η = μ(X) p_s / |γ̇|,   |γ̇| = sqrt(2 D:D),
//! X = I = |γ̇| d / sqrt(p_s / ρ_s)    (inertial number, dry grains),
//! X = J = η_f |γ̇| / p_s              (viscous number, grains in a viscous fluid),
//! X = I_m = sqrt(I² + 2J)            (mixed number, from one regime to the other),
//! ```
//!
//! p_s ≥ 0 the solid (contact) pressure, d the grain diameter, ρ_s the grain material
//! density and η_f the viscosity of the interstitial fluid. The convention
//! |γ̇| = sqrt(2 D:D) makes |γ̇| = |du/dz| in a simple shear u(z) (Gerris' and Basilisk's
//! `D2` is sqrt(D:D) = |γ̇|/√2: their η = μ p/(√2 D2) is the same viscosity).
//!
//! Every law reads one [`State`] (p_s, |γ̇|, φ, η_f, p_f, d, ρ_s) and a [`Rheology`] returns
//! the friction coefficient and the viscosity ([`Response`]). Two orthogonal families:
//!
//! - friction laws ([`FrictionLaw`], μ of a dimensionless number): [`jop2006::MuI`] (Jop,
//!   Forterre & Pouliquen 2006), [`barker_gray2017::PartialRegularisation`] (Barker & Gray
//!   2017), [`boyer2011::MuJ`] (Boyer, Guazzelli & Pouliquen 2011) and
//!   [`trulsson2012::MuIm`] (μ(I_m), I_m = sqrt(I² + 2J): Trulsson, Andreotti & Claudin
//!   2012);
//! - regularisations ([`Regularisation`], how η is kept finite as |γ̇| → 0):
//!   [`lagree2011_cap::Cap`], [`bercovier_engelman1980::BercovierEngelman`] and
//!   [`unregularised::Unregularised`] (none);
//! - the well-posedness criterion of Barker et al. (2015): [`barker2015`];
//! - the dilatancy closure ([`spec::DilatancySpec`], `[continuum] dilatancy`):
//!   [`pailha_pouliquen2009::Dilatancy`], tan ψ = K (φ − φ_eq(I_m)) added to μ, for the
//!   two-fluid model (issue 10; the one-phase continuum refuses it).
//!
//! [`build`] is the one place where the case file's choices ([`spec::FrictionSpec`],
//! [`spec::RegularisationSpec`]) become laws: one `match` per family ([`build_friction`],
//! [`build_regularisation`]). A new law is a file, a variant of its spec listed in its
//! `examples()` (with its `model()` name and `validate()` arm), and one arm of that family's
//! `match`; the registry-wide tests (tests/engines/rheology_registry.rs) then test it with no new
//! test code.
use crate::case::Case;
use crate::error::{Error, Result};
use spec::{DilatancySpec, FrictionSpec, RegularisationSpec};

pub mod barker2015;
pub mod barker_gray2017;
pub mod bercovier_engelman1980;
pub mod boyer2011;
pub mod jop2006;
pub mod lagree2011_cap;
pub mod pailha_pouliquen2009;
pub mod spec;
pub mod trulsson2012;
pub mod unregularised;

/// The local state a rheology reads (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Solid (contact) pressure p_s (Pa); p_s ≤ 0 means no contact strength.
    pub pressure: f64,
    /// Shear rate |γ̇| = sqrt(2 D:D) ≥ 0 (1/s).
    pub shear_rate: f64,
    /// Solid volume fraction φ.
    pub solid_fraction: f64,
    /// Viscosity η_f of the interstitial fluid (Pa s); 0 without a fluid.
    pub fluid_viscosity: f64,
    /// Pore (fluid) pressure p_f (Pa); read by no law yet (room for μ(I_m) and dilatancy).
    pub pore_pressure: f64,
    /// Grain diameter d (m).
    pub diameter: f64,
    /// Grain material density ρ_s (kg/m³).
    pub grain_density: f64,
}

impl State {
    /// I = |γ̇| d / sqrt(p_s/ρ_s); +∞ when p_s ≤ 0 < |γ̇|, 0 when |γ̇| = 0.
    pub fn inertial_number(&self) -> f64 {
        let (p, shear) = (self.pressure, self.shear_rate);
        if shear <= 0.0 {
            0.0
        } else if p <= 0.0 {
            f64::INFINITY
        } else {
            shear * self.diameter / (p / self.grain_density).sqrt()
        }
    }

    /// J = η_f |γ̇| / p_s; +∞ when p_s ≤ 0 < η_f |γ̇|, 0 when |γ̇| = 0 or η_f = 0.
    pub fn viscous_number(&self) -> f64 {
        let (p, stress) = (self.pressure, self.fluid_viscosity * self.shear_rate);
        if stress <= 0.0 {
            0.0
        } else if p <= 0.0 {
            f64::INFINITY
        } else {
            stress / p
        }
    }

    /// I_m = sqrt(I² + 2J) (Trulsson, Andreotti & Claudin 2012: the inertial and viscous
    /// numbers combined); +∞ when p_s ≤ 0 < |γ̇|, 0 when |γ̇| = 0.
    pub fn mixed_number(&self) -> f64 {
        let i = self.inertial_number();
        if i.is_infinite() {
            return i;
        }
        (i * i + 2.0 * self.viscous_number()).sqrt()
    }

    /// The same state at another shear rate.
    pub fn with_shear_rate(&self, shear_rate: f64) -> State {
        State {
            shear_rate,
            ..*self
        }
    }
}

/// The dimensionless number a friction law is a function of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Number {
    /// The inertial number I = |γ̇| d / sqrt(p_s/ρ_s) (∝ p_s^(−1/2)).
    Inertial,
    /// The viscous number J = η_f |γ̇| / p_s (∝ p_s^(−1)).
    Viscous,
    /// The mixed number I_m = sqrt(I² + 2J) (∝ p_s^(−1/2); ∝ |γ̇| where inertia dominates,
    /// ∝ |γ̇|^(1/2) where the fluid's viscosity does).
    Mixed,
}

impl Number {
    /// Its value at `state`.
    pub fn of(self, state: &State) -> f64 {
        match self {
            Number::Inertial => state.inertial_number(),
            Number::Viscous => state.viscous_number(),
            Number::Mixed => state.mixed_number(),
        }
    }

    /// a in X ∝ |γ̇|^s p_s^(−a): ½ for I and I_m, 1 for J.
    pub fn pressure_exponent(self) -> f64 {
        match self {
            Number::Inertial | Number::Mixed => 0.5,
            Number::Viscous => 1.0,
        }
    }

    /// The range [s_lo, s_hi] of s = ∂ln X/∂ln|γ̇| in X ∝ |γ̇|^s p_s^(−a): 1 for I and J;
    /// for I_m, s = (I² + J)/(I² + 2J) runs from ½ (viscous, I² ≪ J) to 1 (inertial).
    pub fn shear_exponents(self) -> (f64, f64) {
        match self {
            Number::Inertial | Number::Viscous => (1.0, 1.0),
            Number::Mixed => (0.5, 1.0),
        }
    }

    /// "I", "J" or "I_m".
    pub fn symbol(self) -> &'static str {
        match self {
            Number::Inertial => "I",
            Number::Viscous => "J",
            Number::Mixed => "I_m",
        }
    }
}

/// A friction law μ(X) of one dimensionless number X ([`Number`]).
pub trait FrictionLaw: Send + Sync + std::fmt::Debug {
    /// The number X the law reads.
    fn number(&self) -> Number;
    /// μ at X ≥ 0 (X = +∞ allowed).
    fn mu_at(&self, x: f64) -> f64;
    /// dμ/dX at X > 0.
    fn dmu_dx(&self, x: f64) -> f64;
    /// μs, the limit of μ as X → 0⁺ (0 for a law without a yield stress).
    fn static_friction(&self) -> f64;
    /// A one-line description with its constants.
    fn describe(&self) -> String;

    /// Whether the law reads the fluid viscosity η_f (a dry case cannot use it).
    fn needs_fluid_viscosity(&self) -> bool {
        self.number() == Number::Viscous
    }

    /// μ at `state`.
    fn mu(&self, state: &State) -> f64 {
        self.mu_at(self.number().of(state))
    }

    /// The shear stress τ = μ p_s (Pa) at `state` (p_s ≥ 0); a law whose μ diverges as
    /// p_s → 0 returns the finite limit there.
    fn shear_stress(&self, state: &State) -> f64 {
        self.mu(state) * state.pressure
    }
}

/// How the viscosity is kept finite where |γ̇| → 0.
pub trait Regularisation: Send + Sync + std::fmt::Debug {
    /// The grains' viscosity (Pa s) for the law `law` at `state` (p_s ≥ 0, |γ̇| ≥ 0).
    /// Finite and ≥ 0, except for [`unregularised::Unregularised`] at rest under pressure.
    fn viscosity(&self, law: &dyn FrictionLaw, state: &State) -> f64;
    /// Whether η stays finite as |γ̇| → 0 under pressure.
    fn bounded(&self) -> bool {
        true
    }
    /// A one-line description with its constants.
    fn describe(&self) -> String;
}

/// The grain scale of the inertial number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grain {
    /// Diameter d (m).
    pub diameter: f64,
    /// Material density ρ_s (kg/m³).
    pub density: f64,
}

impl Grain {
    /// I = |γ̇| d / sqrt(p/ρ_s); +∞ when p ≤ 0 < |γ̇|, 0 when |γ̇| = 0.
    pub fn inertial_number(&self, p: f64, shear: f64) -> f64 {
        self.state(p, shear, 0.0, 0.0).inertial_number()
    }

    /// The state of these grains at pressure `p`, shear rate `shear`, solid fraction `phi`,
    /// in a fluid of viscosity `fluid_viscosity` (no pore pressure).
    pub fn state(&self, p: f64, shear: f64, phi: f64, fluid_viscosity: f64) -> State {
        State {
            pressure: p,
            shear_rate: shear,
            solid_fraction: phi,
            fluid_viscosity,
            pore_pressure: 0.0,
            diameter: self.diameter,
            grain_density: self.density,
        }
    }
}

/// What a rheology returns at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// The friction coefficient μ of the law at the state (not regularised).
    pub mu: f64,
    /// The regularised viscosity η (Pa s).
    pub viscosity: f64,
}

/// A friction law, its regularisation and the grain scale: the grains' viscosity.
#[derive(Debug)]
pub struct Rheology {
    /// μ(X).
    pub friction: Box<dyn FrictionLaw>,
    /// The regularisation.
    pub regularisation: Box<dyn Regularisation>,
    /// d and ρ_s (to make states with [`Grain::state`]).
    pub grain: Grain,
}

impl Rheology {
    /// η (Pa s) at `state`, its pressure clipped at 0 and its shear rate taken as |γ̇|.
    pub fn viscosity(&self, state: &State) -> f64 {
        self.regularisation
            .viscosity(self.friction.as_ref(), &clipped(state))
    }

    /// η (Pa s) of another friction law `law` (e.g. this one with dilatancy,
    /// [`pailha_pouliquen2009::Dilated`]) under this regularisation, clipped as for
    /// [`Rheology::viscosity`].
    pub fn viscosity_with(&self, law: &dyn FrictionLaw, state: &State) -> f64 {
        self.regularisation.viscosity(law, &clipped(state))
    }

    /// μ and η at `state` (clipped as for [`Rheology::viscosity`]).
    pub fn evaluate(&self, state: &State) -> Response {
        let s = clipped(state);
        Response {
            mu: self.friction.mu(&s),
            viscosity: self.regularisation.viscosity(self.friction.as_ref(), &s),
        }
    }
}

fn clipped(state: &State) -> State {
    State {
        pressure: state.pressure.max(0.0),
        shear_rate: state.shear_rate.abs(),
        ..*state
    }
}

/// Default η_max of the cap: 100 ρ_g sqrt(g H0³), ρ_g = φ0 ρ_s (the dimensionless cap of
/// Lagrée et al. in units of the column's own viscous scale).
pub fn default_max_viscosity(case: &Case) -> f64 {
    let rho_g = case.column.packing * case.grains.density;
    100.0 * rho_g * (crate::GRAVITY * case.column.height.powi(3)).sqrt()
}

/// Default λ of Bercovier–Engelman: 1e-3 sqrt(g/d).
pub fn default_shear_rate(case: &Case) -> f64 {
    1e-3 * (crate::GRAVITY / case.mean_diameter()).sqrt()
}

/// The friction law of a spec (`[continuum] friction`).
pub fn build_friction(spec: &FrictionSpec) -> Result<Box<dyn FrictionLaw>> {
    Ok(match *spec {
        FrictionSpec::Jop2006 { mu_s, mu_2, i0 } => Box::new(spec::mu_i(mu_s, mu_2, i0)),
        FrictionSpec::BarkerGray2017 {
            mu_s,
            mu_2,
            i0,
            mu_inf,
            alpha,
        } => Box::new(
            barker_gray2017::PartialRegularisation::new(
                spec::mu_i(mu_s, mu_2, i0),
                mu_inf.unwrap_or(barker_gray2017::DEFAULT_MU_INF),
                alpha.unwrap_or(barker_gray2017::DEFAULT_ALPHA),
            )
            .map_err(|m| Error::value("continuum.friction", m))?,
        ),
        FrictionSpec::Boyer2011 {
            mu_1,
            mu_2,
            j0,
            phi_m,
        } => Box::new(boyer2011::MuJ {
            mu_1: mu_1.unwrap_or(boyer2011::DEFAULT_MU_1),
            mu_2: mu_2.unwrap_or(boyer2011::DEFAULT_MU_2),
            j0: j0.unwrap_or(boyer2011::DEFAULT_J0),
            phi_m: phi_m.unwrap_or(boyer2011::DEFAULT_PHI_M),
        }),
        FrictionSpec::Trulsson2012 { mu_s, mu_2, i0 } => Box::new(trulsson2012::MuIm {
            base: spec::mu_i(mu_s, mu_2, i0),
        }),
    })
}

/// The dilatancy closure of a spec (`[continuum] dilatancy`); `None` for "none".
pub fn build_dilatancy(spec: &DilatancySpec) -> Option<pailha_pouliquen2009::Dilatancy> {
    match *spec {
        DilatancySpec::None => None,
        DilatancySpec::PailhaPouliquen2009 { k, phi_c } => Some(pailha_pouliquen2009::Dilatancy {
            k,
            phi_c: phi_c.unwrap_or(pailha_pouliquen2009::DEFAULT_PHI_C),
        }),
    }
}

/// The regularisation of a spec (`[continuum] regularisation`); `case` gives the defaults.
pub fn build_regularisation(spec: &RegularisationSpec, case: &Case) -> Box<dyn Regularisation> {
    match *spec {
        RegularisationSpec::Cap { max_viscosity } => Box::new(lagree2011_cap::Cap {
            max_viscosity: max_viscosity.unwrap_or_else(|| default_max_viscosity(case)),
        }),
        RegularisationSpec::BercovierEngelman { shear_rate } => {
            Box::new(bercovier_engelman1980::BercovierEngelman {
                shear_rate: shear_rate.unwrap_or_else(|| default_shear_rate(case)),
            })
        }
        RegularisationSpec::None => Box::new(unregularised::Unregularised),
    }
}

/// The laws the case file chooses (`[continuum]` `friction` and `regularisation`).
pub fn build(case: &Case) -> Result<Rheology> {
    let spec = &case.continuum;
    Ok(Rheology {
        friction: build_friction(&spec.friction)?,
        regularisation: build_regularisation(&spec.regularisation, case),
        grain: Grain {
            diameter: case.mean_diameter(),
            density: case.grains.density,
        },
    })
}

/// A μ(I) law (μs = 0.4, μ2 = 0.6, I0 = 0.3) and 1 mm grains of 2500 kg/m³, for the tests
/// of the regularisations.
#[cfg(test)]
pub(crate) fn test_law() -> (jop2006::MuI, Grain) {
    (
        jop2006::MuI {
            mu_s: 0.4,
            mu_2: 0.6,
            i0: 0.3,
        },
        Grain {
            diameter: 1e-3,
            density: 2500.0,
        },
    )
}
