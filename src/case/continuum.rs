//! The `[continuum]` table: settings only the continuum (μ(I)) engine reads.
//!
//! Every key has a default, so a case file without the table is a valid continuum case:
//!
//! ```toml
//! [continuum]
//! resolution = 16                 # cells per column length L0 (or grid_spacing = 2.5e-3, m)
//! cfl = 0.4                       # advective Courant number (Σ |u| Δt / h)
//! # whose velocity sets the Courant step: "mixture" (every face) | "grains" (the faces next
//! # to a cell holding grains; the ambient fluid's momentum advection is then sub-cycled)
//! cfl_velocity = "grains"
//! # with cfl_velocity = "grains": the Courant number of the step on the grains' faces
//! # (default cfl); above cfl the momentum advection of every face is sub-cycled at cfl and
//! # the interface sub-stepped, so only accuracy limits it (docs/benchmarks.md, "cstep")
//! step_cfl = 1.0
//! max_dt = 2e-4                   # s; default 0.1 dx / sqrt(g H0)
//! # time scheme: "euler" (properties from uⁿ: the results before issue 14, bit for bit) |
//! # "picard" (after the step, the properties (μ(I) viscosity, wall slip, density) are
//! # re-evaluated at u = (1 − level) uⁿ + level uⁿ⁺¹ and the fluid step is re-solved,
//! # `iterations` times; level 1 is the viscosity at the new time level, 0.5 the midpoint)
//! # | "extrapolated" (the properties once, at u = uⁿ + level (Δtₙ/Δtₙ₋₁)(uⁿ − uⁿ⁻¹))
//! # picard's passes before the last solved to predictor_tolerance (default: the solver's)
//! time_scheme = { model = "picard", iterations = 1, level = 1.0, predictor_tolerance = 1e-3 }
//! # Δt ramp: the n-th step at most start · growthⁿ (s), so the first steps from rest are
//! # short whatever the Courant and max_dt limits; start default 0.01 dx / sqrt(g H0)
//! dt_ramp = { start = 2e-5, growth = 1.1 }
//! mixing = "arithmetic"           # viscosity of mixed cells: "arithmetic" | "harmonic"
//! min_viscosity = 0.42            # Pa s, floor of the grains' viscosity; default ρ_g sqrt(g d³)
//! sharpness = 3.5                 # THINC steepness of the grain–fluid interface
//! # friction law: "jop2006" (mu(I)) | "barker_gray2017" | "boyer2011" (mu(J), needs a fluid)
//! # | "trulsson2012" (mu(I_m), I_m = sqrt(I^2 + 2J), needs a fluid)
//! friction = { model = "jop2006", mu_s = 0.382, mu_2 = 0.644, i0 = 0.279 }
//! # for any friction law: "cap" | "bercovier_engelman" (shear_rate, 1/s)
//! regularisation = { model = "cap", max_viscosity = 1e4 }
//! # "none" | "pailha_pouliquen2009" (k, phi_c): for the two-fluid model (issue 10), which
//! # the one-phase continuum is not; it refuses anything but "none"
//! dilatancy = { model = "none" }
//! # "one_phase" (grains + ambient fluid, one velocity: the dry model) | "two_fluid"
//! # (grains and interstitial fluid, drag and pore pressure: docs/two-fluid.md); default:
//! # two_fluid when the fluid is dense (immersed), one_phase otherwise
//! phases = { model = "two_fluid", contact_fraction = 0.5 }
//! # the interstitial fluid's viscosity where the grains are apart (two_fluid only):
//! # "einstein1906" | "batchelor_green1972" | "krieger_dougherty1959" (phi_m)
//! suspension_viscosity = { model = "krieger_dougherty1959", phi_m = 0.63 }
//! walls = { model = "coulomb", creep_speed = 1e-3 }
//! # linear solves: method "multigrid" (MG-PCG, O(N)) | "cholesky" (sparse direct: the results
//! # of grainlab before issue 14, bit for bit); max_refinements is the direct solve's only
//! # viscous_tolerance: the viscous solve's own (default: tolerance); the pressure solve's
//! # residual is the divergence left, so the grain mass; the viscous one's only the step's
//! # momentum (collapse_dry_small: tolerance = 1e-7, viscous_tolerance = 1e-5)
//! solver = { method = "multigrid", tolerance = 1e-9, viscous_tolerance = 1e-9, max_refinements = 3 }
//! ```
use super::{positive, BoundExceeded, Bounds, Case};
use crate::closures::suspension::SuspensionSpec;
use crate::error::{Error, Result};
use crate::rheology::spec::{DilatancySpec, FrictionSpec, Mixing, RegularisationSpec, WallSpec};
use serde::Deserialize;

/// Continuum-only settings.
#[derive(Debug, Clone, Deserialize, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Continuum {
    /// Cells per column length L0 (default 16); the cells are as close to square as the
    /// domain allows.
    pub resolution: Option<usize>,
    /// Cell size (m), instead of `resolution` (for matching another code's grid); the
    /// cells are as close to it as the domain allows.
    pub grid_spacing: Option<f64>,
    /// Advective Courant number Δt (max|u|/dx + max|w|/dz) (default 0.4, at most 0.5).
    pub cfl: Option<f64>,
    /// Whose velocity the Courant step is taken from (default `mixture`).
    #[serde(default)]
    pub cfl_velocity: CflVelocity,
    /// Courant number of the step on the grains' faces (`cfl_velocity = "grains"` only;
    /// default `cfl`): above `cfl`, every face's momentum advection is sub-cycled at `cfl`.
    pub step_cfl: Option<f64>,
    /// Largest time step (s); default 0.1 dx / sqrt(g H0).
    pub max_dt: Option<f64>,
    /// How the properties of a step are evaluated (`euler`, `picard`).
    #[serde(default)]
    pub time_scheme: TimeScheme,
    /// A geometric ramp of the time step from the start of the run (none by default).
    pub dt_ramp: Option<RampSpec>,
    /// Viscosity rule of cells holding both grains and fluid.
    #[serde(default)]
    pub mixing: Mixing,
    /// Smallest viscosity of the grains (Pa s); default ρ_g sqrt(g d³), ρ_g = φ0 ρ_s.
    pub min_viscosity: Option<f64>,
    /// Steepness β of the THINC interface profile (default 3.5).
    pub sharpness: Option<f64>,
    /// The grains' friction law (`jop2006`, `barker_gray2017`, `boyer2011`,
    /// `trulsson2012`).
    #[serde(default)]
    pub friction: FrictionSpec,
    /// The dilatancy closure (`none`, `pailha_pouliquen2009`): parsed and validated for
    /// the two-fluid model (issue 10); the one-phase continuum refuses anything but `none`.
    #[serde(default)]
    pub dilatancy: DilatancySpec,
    /// One velocity for grains and ambient fluid, or two phases (`one_phase`, `two_fluid`);
    /// default: `two_fluid` when the fluid is dense ([`Continuum::two_fluid`]).
    pub phases: Option<PhasesSpec>,
    /// The suspension viscosity of the two-fluid model where the grains are apart.
    #[serde(default)]
    pub suspension_viscosity: SuspensionSpec,
    /// How the viscosity is kept finite where the shear rate vanishes (`cap`,
    /// `bercovier_engelman`, `none`), whatever the friction law.
    #[serde(default)]
    pub regularisation: RegularisationSpec,
    /// Friction of the floor and the side walls.
    #[serde(default)]
    pub walls: WallSpec,
    /// Linear-solver tolerances.
    #[serde(default)]
    pub solver: SolverSpec,
}

/// Whose velocity sets the continuum's Courant step (`[continuum] cfl_velocity`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum CflVelocity {
    /// Every face's (the results before issue 14, bit for bit).
    #[default]
    Mixture,
    /// The faces next to a cell holding grains only: the ambient fluid's own momentum
    /// advection is sub-cycled at the Courant number instead of setting the step.
    Grains,
}

/// The phases of the continuum (`[continuum] phases = { model = "..." }`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum PhasesSpec {
    /// Grains and ambient fluid as one mixture with one velocity, the grains at the fixed
    /// packing `column.packing` (Lagrée, Staron & Popinet 2011): the dry model.
    OnePhase {},
    /// Grains and interstitial fluid as two phases: solid fraction, grain and fluid
    /// velocities, pore pressure and dilatancy (docs/two-fluid.md).
    TwoFluid {
        /// Solid fraction of the granular material at and above which its grains form a
        /// contact network (carry a contact pressure and dilate per the dilatancy law);
        /// below it the grains are a suspension without contact pressure. Default 0.5.
        contact_fraction: Option<f64>,
    },
}

impl PhasesSpec {
    /// Default contact fraction of the two-fluid model.
    pub const DEFAULT_CONTACT_FRACTION: f64 = 0.5;

    /// The model name in the case file.
    pub fn model(&self) -> &'static str {
        match self {
            PhasesSpec::OnePhase {} => "one_phase",
            PhasesSpec::TwoFluid { .. } => "two_fluid",
        }
    }
}

/// The continuum's time scheme (`[continuum] time_scheme = { model = "..." }`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeScheme {
    /// Properties (ρ, η, wall slip) from cⁿ, uⁿ, pⁿ, one fluid step: the viscosity lags the
    /// velocity by a step.
    Euler {},
    /// The Euler step, then `iterations` times: the properties re-evaluated at
    /// u = (1 − level) uⁿ + level u⁽ᵏ⁾ (and p likewise; c stays cⁿ) and the fluid step redone
    /// from uⁿ, pⁿ with them (a Picard iteration of the viscosity towards the time level
    /// `level`: 1 the new one, 0.5 the midpoint).
    Picard {
        /// Re-solves per step (default 1, at most 10).
        iterations: Option<usize>,
        /// Time level of the re-evaluated properties, in (0, 1] (default 1).
        level: Option<f64>,
        /// Relative residual of the linear solves of every pass but the last, in (0, 1)
        /// (default: the solver's tolerance). Those passes only give the velocity the
        /// properties are re-evaluated at, and the last pass starts from their answers.
        predictor_tolerance: Option<f64>,
    },
    /// One fluid step with the properties evaluated at the velocity and pressure
    /// extrapolated from the last two steps to the time level tⁿ + level Δt:
    /// u = uⁿ + level r (uⁿ − uⁿ⁻¹), r = min(Δtₙ/Δtₙ₋₁, 2) (the Euler step's properties at the
    /// first step).
    Extrapolated {
        /// Time level, in (0, 1] (default 1).
        level: Option<f64>,
    },
}

impl Default for TimeScheme {
    fn default() -> Self {
        TimeScheme::Euler {}
    }
}

impl TimeScheme {
    /// Default re-solves of `picard`.
    pub const DEFAULT_ITERATIONS: usize = 1;
    /// Default time level of `picard`.
    pub const DEFAULT_LEVEL: f64 = 1.0;

    /// The time level of `extrapolated`; `None` for the others.
    pub fn extrapolation(&self) -> Option<f64> {
        match *self {
            TimeScheme::Extrapolated { level } => Some(level.unwrap_or(Self::DEFAULT_LEVEL)),
            _ => None,
        }
    }

    /// (re-solves per step, time level); (0, 0) for `euler` and `extrapolated`.
    pub fn picard(&self) -> (usize, f64) {
        match *self {
            TimeScheme::Euler {} | TimeScheme::Extrapolated { .. } => (0, 0.0),
            TimeScheme::Picard {
                iterations, level, ..
            } => (
                iterations.unwrap_or(Self::DEFAULT_ITERATIONS),
                level.unwrap_or(Self::DEFAULT_LEVEL),
            ),
        }
    }

    /// The tolerance of `picard`'s passes before the last; `None`: the solver's, or not
    /// `picard`.
    pub fn predictor_tolerance(&self) -> Option<f64> {
        match *self {
            TimeScheme::Picard {
                predictor_tolerance,
                ..
            } => predictor_tolerance,
            _ => None,
        }
    }

    fn validate(&self) -> Result<()> {
        let level = |l: Option<f64>| match l {
            Some(l) if !(l > 0.0 && l <= 1.0) => Err(Error::value(
                "continuum.time_scheme.level",
                format!("= {l} must lie in (0, 1]"),
            )),
            _ => Ok(()),
        };
        if let TimeScheme::Extrapolated { level: l } = *self {
            level(l)?;
        }
        if let TimeScheme::Picard {
            iterations,
            level: l,
            predictor_tolerance,
        } = *self
        {
            if let Some(t) = predictor_tolerance {
                if !(t > 0.0 && t < 1.0) {
                    return Err(Error::value(
                        "continuum.time_scheme.predictor_tolerance",
                        format!("= {t} must lie in (0, 1)"),
                    ));
                }
            }
            if let Some(n) = iterations {
                if !(1..=10).contains(&n) {
                    return Err(Error::value(
                        "continuum.time_scheme.iterations",
                        format!("= {n} must lie in 1..=10"),
                    ));
                }
            }
            level(l)?;
        }
        Ok(())
    }
}

/// A geometric ramp of the time step (`[continuum] dt_ramp = { start, growth }`): step n
/// (from 0) is at most start · growthⁿ.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RampSpec {
    /// The first step's largest Δt (s); default 0.01 dx / sqrt(g H0).
    pub start: Option<f64>,
    /// Growth factor per step, > 1 (at most 2).
    pub growth: f64,
}

impl RampSpec {
    fn validate(&self) -> Result<()> {
        if let Some(s) = self.start {
            positive("continuum.dt_ramp.start", s)?;
        }
        if !(self.growth > 1.0 && self.growth <= 2.0) {
            return Err(Error::value(
                "continuum.dt_ramp.growth",
                format!("= {} must lie in (1, 2]", self.growth),
            ));
        }
        Ok(())
    }
}

/// Tolerances of the sparse solves.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// How the viscous and pressure systems are solved (default multigrid).
    #[serde(default)]
    pub method: crate::fluid::SolverMethod,
    /// Largest relative residual ‖b − A x‖/‖b‖ accepted (default 1e-9).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// The viscous solve's own largest relative residual (default: `tolerance`). The
    /// pressure solve sets the mass balance (its residual is the divergence left in the
    /// velocity), the viscous solve only the momentum of a step. A residual r bounds the
    /// velocity's error only up to the system's condition number, which the viscosity
    /// contrast makes large; what backs a looser viscous tolerance is the measured Δt → 0
    /// ladder of docs/benchmarks.md ("Cheaper solves"): φ unchanged, grain mass to round-off.
    #[serde(default)]
    pub viscous_tolerance: Option<f64>,
    /// Iterative-refinement steps allowed (default 3).
    #[serde(default = "default_refinements")]
    pub max_refinements: usize,
}

fn default_tolerance() -> f64 {
    1e-9
}

fn default_refinements() -> usize {
    3
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            method: Default::default(),
            tolerance: default_tolerance(),
            viscous_tolerance: None,
            max_refinements: default_refinements(),
        }
    }
}

impl Continuum {
    /// Default cells per L0.
    pub const DEFAULT_RESOLUTION: usize = 16;
    /// Default Courant number.
    pub const DEFAULT_CFL: f64 = 0.4;
    /// Largest Courant number a case may ask for (unless its bounds are overridden).
    pub const MAX_CFL: f64 = 0.5;
    /// Default THINC steepness.
    pub const DEFAULT_SHARPNESS: f64 = 3.5;

    /// Cells per L0 (when `grid_spacing` is not given).
    pub fn resolution(&self) -> usize {
        self.resolution.unwrap_or(Self::DEFAULT_RESOLUTION)
    }

    /// The computational cell size (m): `grid_spacing`, else L0 / `resolution`.
    pub fn spacing(&self, case: &Case) -> f64 {
        self.grid_spacing
            .unwrap_or(case.column.length / self.resolution() as f64)
    }

    /// Courant number.
    pub fn cfl(&self) -> f64 {
        self.cfl.unwrap_or(Self::DEFAULT_CFL)
    }

    /// Whether the Courant step is taken from the grains' faces only (`cfl_velocity =
    /// "grains"`).
    pub fn cfl_from_grains(&self) -> bool {
        self.cfl_velocity == CflVelocity::Grains
    }

    /// The Courant number of the step on the grains' faces (`step_cfl`, default `cfl`) with
    /// `cfl_velocity = "grains"`; `None`: the step is taken from every face at `cfl`.
    pub fn grain_step_cfl(&self) -> Option<f64> {
        self.cfl_from_grains()
            .then(|| self.step_cfl.unwrap_or_else(|| self.cfl()))
    }

    /// `cfl` past [`Continuum::MAX_CFL`], if it is: refused unless the case's bounds are
    /// overridden ([`super::Bounds::Override`]).
    pub(super) fn cfl_bound(&self) -> Option<BoundExceeded> {
        self.cfl.filter(|c| *c > Self::MAX_CFL).map(|c| BoundExceeded {
            key: "continuum.cfl",
            message: format!(
                "= {c} exceeds the stability bound {} of the advective Courant number (it must lie in (0, {}])",
                Self::MAX_CFL,
                Self::MAX_CFL
            ),
        })
    }

    /// THINC steepness β.
    pub fn sharpness(&self) -> f64 {
        self.sharpness.unwrap_or(Self::DEFAULT_SHARPNESS)
    }

    /// The phases a run of `case` uses: the case's `phases`, else `two_fluid` when its
    /// fluid is dense (ρ_s/ρ_f below [`crate::twophase::DENSE_FLUID_RATIO`]), else
    /// `one_phase`.
    pub fn phases(&self, case: &Case) -> PhasesSpec {
        self.phases.unwrap_or_else(|| {
            if case.grains_coupled() {
                PhasesSpec::TwoFluid {
                    contact_fraction: None,
                }
            } else {
                PhasesSpec::OnePhase {}
            }
        })
    }

    /// Whether a run of `case` uses the two-fluid model.
    pub fn two_fluid(&self, case: &Case) -> bool {
        matches!(self.phases(case), PhasesSpec::TwoFluid { .. })
    }

    /// The contact fraction of the two-fluid model (its default when not given).
    pub fn contact_fraction(&self, case: &Case) -> f64 {
        match self.phases(case) {
            PhasesSpec::TwoFluid {
                contact_fraction: Some(f),
            } => f,
            _ => PhasesSpec::DEFAULT_CONTACT_FRACTION,
        }
    }

    /// Check the table's values against the rest of the case.
    pub fn validate(&self, case: &Case) -> Result<()> {
        if let Some(n) = self.resolution {
            if n < 2 {
                return Err(Error::value(
                    "continuum.resolution",
                    format!("= {n} must be at least 2 cells per column length"),
                ));
            }
            let cells = case.domain.length / case.column.length * n as f64;
            if cells > 1e5 {
                return Err(Error::value(
                    "continuum.resolution",
                    format!("= {n} gives {cells:.0} cells along x: more than 100000"),
                ));
            }
        }
        if let Some(h) = self.grid_spacing {
            positive("continuum.grid_spacing", h)?;
            if self.resolution.is_some() {
                return Err(Error::value(
                    "continuum.grid_spacing",
                    "and continuum.resolution cannot both be given",
                ));
            }
            if h > 0.5 * case.column.length.min(case.column.height) {
                return Err(Error::value(
                    "continuum.grid_spacing",
                    format!("= {h} m leaves fewer than two cells across the column"),
                ));
            }
        }
        if let Some(c) = self.cfl {
            if !(c > 0.0 && c.is_finite()) {
                return Err(Error::value(
                    "continuum.cfl",
                    format!("= {c} must lie in (0, {}]", Self::MAX_CFL),
                ));
            }
        }
        if case.bounds == Bounds::Enforce {
            if let Some(b) = self.cfl_bound() {
                return Err(Error::value(b.key, b.message));
            }
        }
        if let Some(c) = self.step_cfl {
            positive("continuum.step_cfl", c)?;
            if !self.cfl_from_grains() {
                return Err(Error::value(
                    "continuum.step_cfl",
                    "is the Courant number of the step on the grains' faces: it needs cfl_velocity = \"grains\" (with the step from every face, the step's Courant number is cfl)",
                ));
            }
        }
        if let Some(dt) = self.max_dt {
            positive("continuum.max_dt", dt)?;
        }
        self.time_scheme.validate()?;
        if let Some(r) = &self.dt_ramp {
            r.validate()?;
        }
        if let Some(v) = self.min_viscosity {
            positive("continuum.min_viscosity", v)?;
        }
        if let Some(b) = self.sharpness {
            positive("continuum.sharpness", b)?;
        }
        self.friction.validate()?;
        let law = crate::rheology::build_friction(&self.friction)?;
        if law.needs_fluid_viscosity() && case.fluid.properties().is_none() {
            return Err(Error::value(
                "continuum.friction.model",
                format!(
                    "= \"{}\" (mu({}), reading J = eta_f |gamma|/p_s) needs the viscosity of an ambient fluid, and fluid.medium = \"none\" has none; use a mu(I) law for dry grains",
                    self.friction.model(),
                    law.number().symbol()
                ),
            ));
        }
        self.dilatancy.validate()?;
        let two_fluid = self.two_fluid(case);
        if self.dilatancy != DilatancySpec::None && !two_fluid {
            return Err(Error::value(
                "continuum.dilatancy.model",
                format!(
                    "= \"{}\" needs the solid fraction to evolve, which the one-phase continuum (one velocity, phi fixed at column.packing) does not do: use phases = {{ model = \"two_fluid\" }} or \"none\"",
                    self.dilatancy.model()
                ),
            ));
        }
        self.suspension_viscosity
            .validate_at("continuum.suspension_viscosity")?;
        if let Some(PhasesSpec::TwoFluid {
            contact_fraction: Some(f),
        }) = self.phases
        {
            if !(f > 0.0 && f <= case.column.packing) {
                return Err(Error::value(
                    "continuum.phases.contact_fraction",
                    format!(
                        "= {f} must lie in (0, column.packing = {}]: the column must start as a contact network",
                        case.column.packing
                    ),
                ));
            }
        }
        if two_fluid {
            let law = crate::closures::suspension::build(&self.suspension_viscosity)?;
            let contact = self.contact_fraction(case);
            if let Some(phi_m) = law.jamming_fraction().filter(|&m| m <= contact) {
                return Err(Error::value(
                    "continuum.suspension_viscosity.phi_m",
                    format!(
                        "= {phi_m} is at or below the contact fraction {contact} (continuum.phases.contact_fraction): the suspension viscosity, read up to the contact fraction, would be infinite"
                    ),
                ));
            }
        }
        if let (false, Some((rho, _))) = (two_fluid, case.fluid.properties()) {
            if case.grains.density / rho < crate::twophase::DENSE_FLUID_RATIO {
                return Err(Error::value(
                    "continuum.phases.model",
                    format!(
                        "= \"one_phase\" in a fluid of {rho} kg/m3: an immersed collapse needs the two-fluid model (drag, pore pressure); a one-phase mu(I) run would be wrong: use \"two_fluid\""
                    ),
                ));
            }
        }
        if two_fluid && case.fluid.properties().is_none() {
            return Err(Error::value(
                "continuum.phases.model",
                "= \"two_fluid\" needs an interstitial fluid, and fluid.medium = \"none\" has none; use \"one_phase\" or fluid.medium = \"air\"",
            ));
        }
        self.regularisation.validate()?;
        if self.regularisation == RegularisationSpec::None {
            return Err(Error::value(
                "continuum.regularisation.model",
                "= \"none\" leaves the viscosity infinite where the grains are at rest, which the continuum's implicit viscous solve cannot take; choose \"cap\" or \"bercovier_engelman\"",
            ));
        }
        if let WallSpec::Coulomb {
            creep_speed: Some(v),
        } = self.walls
        {
            positive("continuum.walls.creep_speed", v)?;
        }
        let tolerances = [
            ("continuum.solver.tolerance", Some(self.solver.tolerance)),
            (
                "continuum.solver.viscous_tolerance",
                self.solver.viscous_tolerance,
            ),
        ];
        for (key, t) in tolerances {
            if let Some(t) = t.filter(|t| !(*t > 0.0 && *t <= 1e-3)) {
                return Err(Error::value(key, format!("= {t} must lie in (0, 1e-3]")));
            }
        }
        if self.solver.max_refinements > 20 {
            return Err(Error::value(
                "continuum.solver.max_refinements",
                format!("= {} must be at most 20", self.solver.max_refinements),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::case::Case;
    use crate::rheology::spec::FrictionSpec;

    const BASE: &str = r#"
[domain]
length = 0.3
height = 0.1
width = 0.008
[grains]
size = { model = "mono", diameter = 2e-3 }
density = 2500.0
youngs_modulus = 5e6
poisson_ratio = 0.3
restitution = 0.5
friction = 0.5
[column]
length = 0.04
height = 0.08
packing = 0.6
[run]
end_time = 1.0
output_interval = 0.01
"#;

    fn with(table: &str) -> crate::Result<Case> {
        Case::from_toml(&format!("{BASE}\n[continuum]\n{table}\n"))
    }

    #[test]
    fn defaults_without_a_table() {
        let c = Case::from_toml(BASE).unwrap();
        assert_eq!(c.continuum.resolution(), 16);
        assert_eq!(c.continuum.friction, FrictionSpec::default());
        let law = crate::rheology::build(&c).unwrap();
        assert!(law.friction.describe().contains("I0 = 0.279"));
        assert!(law.regularisation.describe().starts_with("cap"));
    }

    #[test]
    fn full_table_parses() {
        let c = with(
            "resolution = 8\ncfl = 0.3\nmax_dt = 1e-4\nmixing = \"harmonic\"\nmin_viscosity = 0.1\nsharpness = 2.0\n\
             friction = { model = \"barker_gray2017\", mu_s = 0.32, mu_2 = 0.6, i0 = 0.4, mu_inf = 0.05, alpha = 1.9 }\n\
             regularisation = { model = \"cap\", max_viscosity = 100.0 }\n\
             walls = { model = \"no_slip\" }\nsolver = { tolerance = 1e-8 }",
        )
        .unwrap();
        assert_eq!(c.continuum.resolution(), 8);
        assert_eq!(c.continuum.solver.max_refinements, 3);
        assert_eq!(
            c.continuum.solver.method,
            crate::fluid::SolverMethod::Multigrid
        );
        let c = with("solver = { method = \"cholesky\" }").unwrap();
        assert_eq!(
            c.continuum.solver.method,
            crate::fluid::SolverMethod::Cholesky
        );
    }

    /// Every friction law goes with every bounded regularisation; μ(J) only with a fluid.
    #[test]
    fn friction_and_regularisation_are_orthogonal() {
        for f in [
            "{ model = \"jop2006\" }",
            "{ model = \"barker_gray2017\" }",
            "{ model = \"boyer2011\", mu_1 = 0.3, mu_2 = 0.6, j0 = 0.01, phi_m = 0.6 }",
            "{ model = \"trulsson2012\", mu_s = 0.3, mu_2 = 0.6, i0 = 0.3 }",
        ] {
            for r in [
                "{ model = \"cap\" }",
                "{ model = \"bercovier_engelman\", shear_rate = 0.1 }",
            ] {
                let c = Case::from_toml(&format!(
                    "{BASE}\n[fluid]\nmedium = \"water\"\n[continuum]\nfriction = {f}\nregularisation = {r}\n"
                ))
                .unwrap();
                crate::rheology::build(&c).unwrap();
            }
        }
    }

    #[test]
    fn mu_j_without_a_fluid_is_refused() {
        let e = with("friction = { model = \"boyer2011\" }")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("continuum.friction.model") && e.contains("fluid"),
            "{e}"
        );
    }

    #[test]
    fn mu_im_without_a_fluid_is_refused() {
        let e = with("friction = { model = \"trulsson2012\" }")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("continuum.friction.model") && e.contains("fluid") && e.contains("I_m"),
            "{e}"
        );
    }

    /// The dilatancy spec parses ("none" by default) and is validated, and the one-phase
    /// continuum refuses a closure it would otherwise ignore, naming the key.
    #[test]
    fn dilatancy_is_parsed_validated_and_refused_by_the_one_phase_continuum() {
        use crate::rheology::spec::DilatancySpec;
        let c = Case::from_toml(BASE).unwrap();
        assert_eq!(c.continuum.dilatancy, DilatancySpec::None);
        with("dilatancy = { model = \"none\" }").unwrap();
        for (table, key) in [
            (
                "dilatancy = { model = \"pailha_pouliquen2009\", k = 4.0 }",
                "continuum.dilatancy.model",
            ),
            (
                "dilatancy = { model = \"pailha_pouliquen2009\", k = 40.0, phi_c = 0.57 }",
                "continuum.dilatancy.model",
            ),
            (
                "dilatancy = { model = \"pailha_pouliquen2009\", k = -1.0 }",
                "continuum.dilatancy.k",
            ),
            (
                "dilatancy = { model = \"pailha_pouliquen2009\", k = 4.0, phi_c = 0.8 }",
                "continuum.dilatancy.phi_c",
            ),
            (
                "dilatancy = { model = \"pailha_pouliquen2009\", k = 4.0, phi_c = 0.3 }",
                "continuum.dilatancy.phi_c",
            ),
        ] {
            let e = with(table).unwrap_err().to_string();
            assert!(e.contains(key), "{table}: {e}");
        }
        for (table, word) in [
            ("dilatancy = { model = \"pailha_pouliquen2009\" }", "`k`"),
            (
                "dilatancy = { model = \"pailha_pouliquen2009\", k = 4.0, phi_m = 0.6 }",
                "phi_m",
            ),
            ("dilatancy = { model = \"reynolds\" }", "reynolds"),
        ] {
            let e = with(table).unwrap_err().to_string();
            assert!(e.contains(word), "{table}: {e}");
        }
    }

    /// The phases: one_phase for a dry case and two_fluid for an immersed one by default; the
    /// two-fluid model takes the dilatancy closure; impossible settings name their key.
    #[test]
    fn phases_default_by_medium_and_bad_settings_name_their_key() {
        let c = Case::from_toml(BASE).unwrap();
        assert!(!c.continuum.two_fluid(&c));
        let water = format!("{BASE}\n[fluid]\nmedium = \"water\"\n");
        let c = Case::from_toml(&water).unwrap();
        assert!(c.continuum.two_fluid(&c));
        let wet = |table: &str| Case::from_toml(&format!("{water}\n[continuum]\n{table}\n"));
        let c = wet("dilatancy = { model = \"pailha_pouliquen2009\", k = 4.0 }").unwrap();
        assert_eq!(c.continuum.contact_fraction(&c), 0.5);
        let c = wet("phases = { model = \"two_fluid\", contact_fraction = 0.55 }").unwrap();
        assert_eq!(c.continuum.contact_fraction(&c), 0.55);
        for (case, key) in [
            (
                wet("phases = { model = \"two_fluid\", contact_fraction = 0.7 }"),
                "continuum.phases.contact_fraction",
            ),
            (
                wet("phases = { model = \"two_fluid\", contact_fraction = 0.3 }\nsuspension_viscosity = { model = \"krieger_dougherty1959\", phi_m = 0.3 }"),
                "continuum.suspension_viscosity.phi_m",
            ),
            (
                with("phases = { model = \"two_fluid\" }"),
                "continuum.phases.model",
            ),
            (
                wet("phases = { model = \"one_phase\" }"),
                "continuum.phases.model",
            ),
            (
                wet("phases = { model = \"three_fluid\" }"),
                "three_fluid",
            ),
            (
                wet("phases = { model = \"two_fluid\", contact = 0.5 }"),
                "contact",
            ),
        ] {
            let e = case.unwrap_err().to_string();
            assert!(e.contains(key), "{key}: {e}");
        }
    }

    /// The time scheme and the Δt ramp: `euler` and no ramp by default, `picard`'s defaults,
    /// and every bad value refused naming its key.
    #[test]
    fn time_scheme_and_ramp_parse_and_bad_values_name_their_key() {
        let c = Case::from_toml(BASE).unwrap();
        use super::TimeScheme;
        assert_eq!(c.continuum.time_scheme, TimeScheme::Euler {});
        assert_eq!(c.continuum.time_scheme.picard(), (0, 0.0));
        assert_eq!(c.continuum.dt_ramp, None);
        let c = with("time_scheme = { model = \"picard\" }").unwrap();
        assert_eq!(c.continuum.time_scheme.picard(), (1, 1.0));
        let c = with("time_scheme = { model = \"picard\", iterations = 2, level = 0.5 }\ndt_ramp = { growth = 1.1 }").unwrap();
        assert_eq!(c.continuum.time_scheme.picard(), (2, 0.5));
        assert_eq!(c.continuum.dt_ramp.unwrap().start, None);
        let c = with("time_scheme = { model = \"extrapolated\" }").unwrap();
        assert_eq!(c.continuum.time_scheme.extrapolation(), Some(1.0));
        assert_eq!(c.continuum.time_scheme.predictor_tolerance(), None);
        assert!(!c.continuum.cfl_from_grains());
        let c = with("time_scheme = { model = \"picard\", predictor_tolerance = 1e-3 }\ncfl_velocity = \"grains\"").unwrap();
        assert_eq!(c.continuum.time_scheme.predictor_tolerance(), Some(1e-3));
        assert!(c.continuum.cfl_from_grains());
        assert_eq!(
            c.continuum.grain_step_cfl(),
            Some(super::Continuum::DEFAULT_CFL)
        );
        let c = with("cfl_velocity = \"grains\"\nstep_cfl = 1.0").unwrap();
        assert_eq!(c.continuum.grain_step_cfl(), Some(1.0));
        assert_eq!(
            Case::from_toml(BASE).unwrap().continuum.grain_step_cfl(),
            None
        );
        for (table, key) in [
            ("step_cfl = 1.0", "continuum.step_cfl"),
            (
                "cfl_velocity = \"grains\"\nstep_cfl = 0.0",
                "continuum.step_cfl",
            ),
            (
                "time_scheme = { model = \"picard\", predictor_tolerance = 1.0 }",
                "continuum.time_scheme.predictor_tolerance",
            ),
            (
                "time_scheme = { model = \"picard\", predictor_tolerance = nan }",
                "continuum.time_scheme.predictor_tolerance",
            ),
            ("cfl_velocity = \"air\"", "air"),
            (
                "time_scheme = { model = \"picard\", iterations = 0 }",
                "continuum.time_scheme.iterations",
            ),
            (
                "time_scheme = { model = \"picard\", iterations = 11 }",
                "continuum.time_scheme.iterations",
            ),
            (
                "time_scheme = { model = \"picard\", level = 0.0 }",
                "continuum.time_scheme.level",
            ),
            (
                "time_scheme = { model = \"picard\", level = 1.5 }",
                "continuum.time_scheme.level",
            ),
            (
                "time_scheme = { model = \"picard\", level = nan }",
                "continuum.time_scheme.level",
            ),
            (
                "time_scheme = { model = \"extrapolated\", level = 2.0 }",
                "continuum.time_scheme.level",
            ),
            ("time_scheme = { model = \"heun\" }", "heun"),
            ("time_scheme = { model = \"euler\", level = 1.0 }", "level"),
            ("dt_ramp = { growth = 1.0 }", "continuum.dt_ramp.growth"),
            ("dt_ramp = { growth = 3.0 }", "continuum.dt_ramp.growth"),
            ("dt_ramp = { growth = nan }", "continuum.dt_ramp.growth"),
            (
                "dt_ramp = { start = -1e-4, growth = 1.1 }",
                "continuum.dt_ramp.start",
            ),
            ("dt_ramp = { start = 1e-4 }", "growth"),
            ("dt_ramp = { growth = 1.1, rate = 2.0 }", "rate"),
        ] {
            let e = with(table).unwrap_err().to_string();
            assert!(e.contains(key), "{table}: {e}");
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        for (table, key) in [
            ("resolution = 1", "continuum.resolution"),
            ("cfl = 0.9", "continuum.cfl"),
            ("max_dt = -1.0", "continuum.max_dt"),
            ("sharpness = 0.0", "continuum.sharpness"),
            ("min_viscosity = 0.0", "continuum.min_viscosity"),
            ("grid_spacing = 0.05", "continuum.grid_spacing"),
            (
                "grid_spacing = 1e-3\nresolution = 8",
                "continuum.grid_spacing",
            ),
            (
                "friction = { model = \"jop2006\", mu_2 = 0.1 }",
                "continuum.friction.mu_2",
            ),
            (
                "friction = { model = \"jop2006\", i0 = 0.0 }",
                "continuum.friction.i0",
            ),
            (
                "friction = { model = \"jop2006\", mu_s = -0.1 }",
                "continuum.friction.mu_s",
            ),
            (
                "friction = { model = \"barker_gray2017\", alpha = 0.0 }",
                "continuum.friction.alpha",
            ),
            (
                "friction = { model = \"barker_gray2017\", mu_inf = -1.0 }",
                "continuum.friction.mu_inf",
            ),
            (
                "friction = { model = \"barker_gray2017\", mu_s = 0.6, mu_2 = 0.61, i0 = 1e-6 }",
                "continuum.friction",
            ),
            (
                "friction = { model = \"boyer2011\", phi_m = 0.7 }",
                "continuum.friction.phi_m",
            ),
            (
                "friction = { model = \"boyer2011\", j0 = 0.0 }",
                "continuum.friction.j0",
            ),
            (
                "friction = { model = \"boyer2011\", mu_1 = 0.8 }",
                "continuum.friction.mu_2",
            ),
            (
                "regularisation = { model = \"none\" }",
                "continuum.regularisation.model",
            ),
            (
                "regularisation = { model = \"cap\", max_viscosity = 0.0 }",
                "continuum.regularisation.max_viscosity",
            ),
            (
                "regularisation = { model = \"bercovier_engelman\", shear_rate = -2.0 }",
                "continuum.regularisation.shear_rate",
            ),
            (
                "walls = { model = \"coulomb\", creep_speed = 0.0 }",
                "continuum.walls.creep_speed",
            ),
            ("solver = { tolerance = 0.5 }", "continuum.solver.tolerance"),
            (
                "solver = { viscous_tolerance = 0.0 }",
                "continuum.solver.viscous_tolerance",
            ),
            (
                "solver = { viscous_tolerance = 1e-2 }",
                "continuum.solver.viscous_tolerance",
            ),
        ] {
            let e = with(table).unwrap_err().to_string();
            assert!(e.contains(key), "{table}: {e}");
        }
        for (table, word) in [
            ("resolutoin = 3", "resolutoin"),
            ("regularisation = { model = \"cap\", eta = 1.0 }", "eta"),
            ("solver = { method = \"amg\" }", "amg"),
            (
                "regularisation = { model = \"papanastasiou\" }",
                "papanastasiou",
            ),
            ("walls = { model = \"coulomb\", mu = 0.3 }", "mu"),
            ("friction = { model = \"jop2006\", j0 = 0.1 }", "j0"),
            ("friction = { model = \"mu_i\" }", "mu_i"),
            ("rheology = { model = \"mu_i\" }", "rheology"),
            (
                "regularisation = { model = \"barker_gray\" }",
                "barker_gray",
            ),
        ] {
            let e = with(table).unwrap_err().to_string();
            assert!(e.contains(word), "{table}: {e}");
        }
    }

    #[test]
    fn cfl_past_the_bound_runs_only_with_the_bounds_overridden() {
        use crate::case::{Bounds, OVERRIDDEN_BOUNDS_ATTR};
        let text = format!("{BASE}\n[continuum]\ncfl = 1.5\n");
        let e = Case::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("continuum.cfl") && e.contains("0.5"), "{e}");
        let c = Case::from_toml_with(&text, Bounds::Override).unwrap();
        assert_eq!(c.continuum.cfl(), 1.5);
        let b = c.exceeded_bounds();
        assert_eq!(b.len(), 1, "{b:?}");
        assert_eq!(b[0].key, "continuum.cfl");
        assert_eq!(
            c.overridden_bounds_attr().unwrap().0,
            OVERRIDDEN_BOUNDS_ATTR
        );
        // At the bound itself nothing is exceeded; a non-positive Courant number is refused
        // whatever the bounds.
        let at = Case::from_toml(&format!("{BASE}\n[continuum]\ncfl = 0.5\n")).unwrap();
        assert!(at.exceeded_bounds().is_empty());
        for bad in ["cfl = 0.0", "cfl = -1.0", "cfl = nan"] {
            let text = format!("{BASE}\n[continuum]\n{bad}\n");
            let e = Case::from_toml_with(&text, Bounds::Override).unwrap_err();
            assert!(e.to_string().contains("continuum.cfl"), "{bad}: {e}");
        }
    }
}
