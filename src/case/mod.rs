//! The case file: one TOML description of a scene, read by every engine.
//!
//! Every table rejects unknown keys (the parser names the key and its line) and every value is
//! checked by [`Case::validate`], whose error names the dotted key and the reason. All values
//! are SI. See README.md ("Case-file reference") for the full list of keys.
use crate::error::{Error, Result};
use crate::scales;
use serde::Deserialize;

mod continuum;
mod coupling;
mod heat;
pub mod limits;
mod nscd;
mod shear;
mod size;
pub use continuum::Continuum;
pub use coupling::Coupling;
pub use heat::{Boussinesq, Heat, Thermal, AIR_THERMAL, GLASS, WATER_THERMAL};
pub use nscd::{Method, Nscd};
pub use shear::{Shear, ShearCell};
pub use size::SizeDistribution;

/// Random close packing of monodisperse spheres: no column can be packed denser.
pub const RANDOM_CLOSE_PACKING: f64 = 0.64;

/// A whole case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Free text shown in outputs.
    #[serde(default)]
    pub title: String,
    /// The box the scene lives in.
    pub domain: Domain,
    /// The grains.
    pub grains: Grains,
    /// The ambient fluid (default: none).
    #[serde(default)]
    pub fluid: Fluid,
    /// The initial column behind the gate.
    pub column: Column,
    /// Run control.
    pub run: Run,
    /// What is written and how it is coarse-grained.
    #[serde(default)]
    pub output: Output,
    /// What only the DEM engine needs.
    #[serde(default)]
    pub dem: Dem,
    /// How `cfddem` couples grains and fluid (immersed cases only).
    #[serde(default)]
    pub coupling: Coupling,
    /// Heat transfer between grains and fluid (`cfddem`, immersed cases only; none by
    /// default: docs/heat.md).
    #[serde(default)]
    pub heat: Option<Heat>,
    /// What only the continuum engine needs.
    #[serde(default)]
    pub continuum: Continuum,
    /// What only the LIGGGHTS reference needs.
    #[serde(default)]
    pub liggghts: Liggghts,
    /// The plane-shear cell of `cfddem shear` (docs/rheology.md).
    #[serde(default)]
    pub shear: Shear,
    /// Whether validation refuses a time step or Courant number past its stability bound
    /// (the default) or lets it run, warned: never read from the file, set by
    /// [`Case::from_file_with`] (the engines' `--past-stability-bounds`).
    #[serde(skip)]
    pub bounds: Bounds,
}

/// What [`Case::validate`] does with a case past a stability bound of its time stepping
/// (`dem.dt` or `dem.rayleigh_fraction` above [`MAX_RAYLEIGH_FRACTION`] T_R, `dem.dt` above
/// the Hooke contact time / 20, `continuum.cfl` above [`Continuum::MAX_CFL`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Bounds {
    /// Refuse the case, naming the key and the bound (every run, by default).
    #[default]
    Enforce,
    /// Accept it: a stability experiment that goes past the bound on purpose. The engines
    /// print each [`Case::exceeded_bounds`] as a warning and record them in the run file
    /// ([`Case::overridden_bounds_attr`]).
    Override,
}

/// A stability bound a case exceeds: the dotted key and the sentence naming the bound.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundExceeded {
    /// The dotted key (`dem.dt`, `dem.rayleigh_fraction`, `continuum.cfl`).
    pub key: &'static str,
    /// `= value ... exceeds the bound ...`: the refusal's reason.
    pub message: String,
}

impl std::fmt::Display for BoundExceeded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.key, self.message)
    }
}

/// Name of the run files' global attribute listing the overridden stability bounds.
pub const OVERRIDDEN_BOUNDS_ATTR: &str = "stability_bounds_overridden";

/// The domain: x along the flow from the left wall (x = 0), z up from the floor (z = 0), y
/// across a periodic slab of width `width`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Extent in x (m).
    pub length: f64,
    /// Extent in z (m); the top is open for fluids, a ceiling far above for the DEM.
    pub height: f64,
    /// Width of the periodic slab in y (m).
    pub width: f64,
    /// Whether a wall closes the domain at x = length (otherwise grains leaving are removed).
    #[serde(default = "yes")]
    pub right_wall: bool,
}

fn yes() -> bool {
    true
}

/// Grain material and sizes.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grains {
    /// Size distribution (`model = "mono" | "uniform"`).
    pub size: SizeDistribution,
    /// Solid density ρ_s (kg/m³).
    pub density: f64,
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson ratio ν.
    pub poisson_ratio: f64,
    /// Normal coefficient of restitution e, grain–grain and grain–wall.
    pub restitution: f64,
    /// Sliding friction coefficient μ, grain–grain.
    pub friction: f64,
    /// Sliding friction coefficient grain–wall (default: `friction`).
    #[serde(default)]
    pub wall_friction: Option<f64>,
    /// Rolling friction coefficient μ_r (EPSD2), grain–grain and grain–wall.
    #[serde(default)]
    pub rolling_friction: f64,
}

impl Grains {
    /// Grain–wall sliding friction.
    pub fn wall_mu(&self) -> f64 {
        self.wall_friction.unwrap_or(self.friction)
    }
    /// Rayleigh time of the smallest grain (s): the DEM time-step scale.
    pub fn rayleigh_time(&self) -> f64 {
        scales::rayleigh_time(
            0.5 * self.size.min_diameter(),
            self.density,
            self.youngs_modulus,
            self.poisson_ratio,
        )
    }
}

/// The ambient fluid.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// `none`, `air`, `water` or `custom` (then `density` and `viscosity` are required).
    #[serde(default)]
    pub medium: Medium,
    /// Density ρ_f (kg/m³), only with `medium = "custom"`.
    pub density: Option<f64>,
    /// Dynamic viscosity η_f (Pa s), only with `medium = "custom"`.
    pub viscosity: Option<f64>,
}

/// Named ambient media.
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Medium {
    /// Vacuum: no fluid at all.
    #[default]
    None,
    /// Air at 20 °C: ρ = 1.204 kg/m³, η = 1.81e-5 Pa s.
    Air,
    /// Water at 20 °C: ρ = 1000 kg/m³, η = 1.0e-3 Pa s.
    Water,
    /// Given by `density` and `viscosity`.
    Custom,
}

impl Fluid {
    /// (ρ_f, η_f), or `None` without a fluid.
    pub fn properties(&self) -> Option<(f64, f64)> {
        match self.medium {
            Medium::None => None,
            Medium::Air => Some(crate::twophase::AIR),
            Medium::Water => Some(crate::twophase::WATER),
            Medium::Custom => Some((self.density?, self.viscosity?)),
        }
    }
}

/// The initial column: grains fill 0 < x < `length`, 0 < z < `height` behind a gate at
/// x = `length` that is removed at t = 0.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    /// L0 (m).
    pub length: f64,
    /// H0 (m).
    pub height: f64,
    /// Target solid volume fraction φ0 of the settled column.
    pub packing: f64,
}

impl Column {
    /// Aspect ratio a = H0 / L0.
    pub fn aspect_ratio(&self) -> f64 {
        self.height / self.length
    }
}

/// Run control.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Simulated time after the gate opens (s).
    pub end_time: f64,
    /// Interval between output frames (s).
    pub output_interval: f64,
    /// Seed of every random choice (sizes, initial positions).
    #[serde(default)]
    pub seed: u64,
}

/// Output content: coarse-graining grid and kernel, and whether particles are written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Spacing of the 2D (x, z) grid of the Eulerian fields (m); default: 2 mean diameters.
    pub grid_spacing: Option<f64>,
    /// Averaging kernel.
    #[serde(default)]
    pub kernel: KernelSpec,
    /// Write per-particle variables on (time, particle).
    #[serde(default = "yes")]
    pub particles: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            grid_spacing: None,
            kernel: KernelSpec::default(),
            particles: true,
        }
    }
}

/// Averaging kernel choice (see [`crate::kernel`]).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum KernelSpec {
    /// Gaussian of standard deviation `width` (m), truncated at 3 widths and renormalised;
    /// default width: one mean diameter.
    Gaussian {
        /// Standard deviation (m).
        width: Option<f64>,
    },
    /// Cell average (top hat on the grid cell): the unresolved CFD-DEM choice.
    Cell {},
}

impl Default for KernelSpec {
    fn default() -> Self {
        KernelSpec::Gaussian { width: None }
    }
}

/// DEM-only settings.
#[derive(Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Dem {
    /// Time step (s); default `rayleigh_fraction` × Rayleigh time.
    pub dt: Option<f64>,
    /// Fraction of the Rayleigh time used when `dt` is absent (default 0.15).
    pub rayleigh_fraction: Option<f64>,
    /// Verlet skin (m); default 0.2 mean diameters.
    pub skin: Option<f64>,
    /// Reorder the grains in memory by the neighbour search's cells at the first list build
    /// this many steps after the last reordering (LAMMPS' and LIGGGHTS' `atom_modify sort`,
    /// there every 1000 steps by default); 0 or absent: never. Dry runs stepped by the smooth
    /// DEM only: the fluid coupling and the NSCD solver keep state per grain. A speed setting
    /// for long, mixing runs whose grains outgrow the cache: on collapse_dry (17,237 grains,
    /// prepared in spatial order) no gain beyond the machine's noise was measured
    /// (docs/benchmarks.md, "Reordering the grains in memory"), so it is off by default. The
    /// grains keep their numbers (the output's particle order); the trajectory changes by
    /// round-off only (sums taken in another order).
    pub sort_every: Option<u64>,
    /// Normal contact law.
    #[serde(default)]
    pub normal: NormalSpec,
    /// Tangential contact sub-model as given; [`Dem::tangential_model`] resolves the default.
    #[serde(default)]
    pub tangential: Option<TangentialSpec>,
    /// Rolling-resistance sub-model as given; [`Dem::rolling_model`] resolves the default.
    #[serde(default)]
    pub rolling: Option<RollingSpec>,
    /// Cohesion sub-model as given; [`Dem::cohesion_model`] resolves the default (`none`).
    #[serde(default)]
    pub cohesion: Option<CohesionSpec>,
    /// Column preparation.
    #[serde(default)]
    pub prepare: Prepare,
    /// How the collapse is stepped: `smooth` (the default) or `nscd` (src/case/nscd.rs).
    #[serde(default)]
    pub method: Method,
    /// The NSCD settings (`[dem.nscd]`), read with `method = "nscd"`.
    pub nscd: Option<Nscd>,
}

/// The derived `Debug` text, with the sub-model keys `tangential`, `rolling` and `cohesion` printed only
/// when the case gives them: `cfddem` fingerprints a packing with this text, so the packings
/// (and LIGGGHTS decks) of cases written before these keys existed keep their key.
impl std::fmt::Debug for Dem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Dem");
        s.field("dt", &self.dt)
            .field("rayleigh_fraction", &self.rayleigh_fraction)
            .field("skin", &self.skin)
            .field("normal", &self.normal);
        if let Some(t) = &self.tangential {
            s.field("tangential", t);
        }
        if let Some(r) = &self.rolling {
            s.field("rolling", r);
        }
        if let Some(c) = &self.cohesion {
            s.field("cohesion", c);
        }
        // `sort_every`, `method` and `nscd` are left out: the packing does not depend on
        // `sort_every` (a speed setting of the collapse); the packing is prepared by the smooth DEM
        // whatever the method, so an NSCD case shares its smooth twin's packing.
        s.field("prepare", &self.prepare).finish()
    }
}

/// Largest admissible dt as a fraction of the Rayleigh time (LIGGGHTS' own warning level is
/// 20 %; past it the contact is resolved in fewer than about ten steps).
pub const MAX_RAYLEIGH_FRACTION: f64 = 0.2;

impl Dem {
    /// Default fraction of the Rayleigh time.
    pub const DEFAULT_RAYLEIGH_FRACTION: f64 = 0.15;
    /// The time step for `grains`, already validated.
    pub fn time_step(&self, grains: &Grains) -> f64 {
        self.dt.unwrap_or_else(|| {
            self.rayleigh_fraction
                .unwrap_or(Self::DEFAULT_RAYLEIGH_FRACTION)
                * grains.rayleigh_time()
        })
    }

    /// The tangential sub-model: `dem.tangential`, default `history`.
    pub fn tangential_model(&self) -> TangentialSpec {
        self.tangential.unwrap_or_default()
    }

    /// The cohesion sub-model: `dem.cohesion`, default `none`.
    pub fn cohesion_model(&self) -> CohesionSpec {
        self.cohesion.unwrap_or(CohesionSpec::None {})
    }

    /// The rolling sub-model: `dem.rolling`, default `epsd2` when
    /// `grains.rolling_friction` > 0 and `none` otherwise.
    pub fn rolling_model(&self, grains: &Grains) -> RollingSpec {
        self.rolling.unwrap_or(if grains.rolling_friction > 0.0 {
            RollingSpec::Epsd2 {}
        } else {
            RollingSpec::None {}
        })
    }
}

/// Normal contact law of the DEM.
///
/// Every sub-model variant is a struct variant (`Hertz {}`), so that serde refuses an unknown
/// key in its table (it ignores them for unit variants).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum NormalSpec {
    /// Hertz with the LIGGGHTS damping, from E, ν, e (`gran model hertz`).
    Hertz {},
    /// Linear spring–dashpot: stiffness `stiffness` (N/m), damping from e; tangential
    /// stiffness `tangential_ratio` × stiffness (default 2/7).
    Hooke {
        /// k_n (N/m).
        stiffness: f64,
        /// k_t / k_n.
        tangential_ratio: Option<f64>,
    },
}

impl Default for NormalSpec {
    fn default() -> Self {
        NormalSpec::Hertz {}
    }
}

/// Tangential contact sub-model of the DEM (`dem.tangential`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum TangentialSpec {
    /// Tangential spring with history and Coulomb cap μ |F_n| (`tangential history`).
    History {},
    /// No tangential force: frictionless grains. Requires `grains.friction` = 0 (and
    /// `grains.wall_friction` = 0 if given), since nothing would use them.
    None {},
}

impl Default for TangentialSpec {
    fn default() -> Self {
        TangentialSpec::History {}
    }
}

/// Rolling-resistance sub-model of the DEM (`dem.rolling`). The coefficient is
/// `grains.rolling_friction`; the model has to agree with it: `epsd2` needs μ_r > 0 (its
/// torque is capped at μ_r R* |F_n|) and `none` needs μ_r = 0. Without the key, the model is
/// `epsd2` when μ_r > 0 and `none` otherwise.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum RollingSpec {
    /// Elastic–plastic spring–dashpot rolling resistance, variant 2
    /// (`rolling_friction epsd2`).
    Epsd2 {},
    /// No rolling resistance.
    None {},
}

/// Cohesion sub-model of the DEM (`dem.cohesion`), default `none`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum CohesionSpec {
    /// Dry grains: no attraction.
    None {},
    /// Pendular liquid bridges, Willett et al. 2000's force with Lian et al. 1993's rupture
    /// distance (dem/src/contact/cohesion/willett2000.rs, docs/cohesion.md). The bridge
    /// volume is `liquid_volume` (m³ per bridge) or `volume_fraction` × the mean grain
    /// volume, exactly one of the two.
    Willett2000 {
        /// Surface tension γ (N/m); water at 20 °C: 0.072.
        surface_tension: f64,
        /// Contact angle θ (rad, not degrees), in [0, π/2); default 0 (perfect wetting).
        contact_angle: Option<f64>,
        /// Liquid volume of one bridge (m³).
        liquid_volume: Option<f64>,
        /// Liquid volume of one bridge as a fraction of the mean grain volume.
        volume_fraction: Option<f64>,
    },
}

/// A liquid bridge as the case resolves it ([`Case::bridge`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bridge {
    /// Surface tension γ (N/m).
    pub surface_tension: f64,
    /// Contact angle θ (rad).
    pub contact_angle: f64,
    /// Liquid volume of one bridge V (m³).
    pub volume: f64,
}

impl Bridge {
    /// Rupture distance s_c = (1 + θ/2) V^(1/3) (m), Lian et al. 1993, the distance of
    /// dem's `Willett2000`.
    pub fn rupture_distance(&self) -> f64 {
        (1.0 + 0.5 * self.contact_angle) * self.volume.cbrt()
    }
}

/// Largest bridge volume V/R³ (R the mean grain radius) of the pendular fits (Willett et
/// al. 2000 fit V/R³ up to about 0.1; beyond, bridges merge: the funicular regime).
pub const MAX_BRIDGE_VOLUME: f64 = 0.1;

/// Column preparation: fill behind the gate, settle, cut at H0, settle again.
///
/// The `Debug` text (which `cfddem` fingerprints packings with) prints `compaction` only when
/// the case gives it and never `load` (the fingerprint adds the fluid density itself when the
/// resolved load is buoyant), so that the packings of cases written before these keys existed
/// keep their key, and a dry preparation has the dry key whatever the fluid.
#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prepare {
    /// Simulated time of each settling stage (s).
    pub settle_time: f64,
    /// Settling stops early once the kinetic energy per grain falls below this fraction of
    /// m g' d (g' the preparation's gravity, see [`PrepareLoad`]).
    pub rest_threshold: f64,
    /// What weight the grains settle under; [`Case::prepare_load`] resolves the default.
    #[serde(default)]
    pub load: Option<PrepareLoad>,
    /// How the first settling stage compacts the column (default: `frictionless` when
    /// `column.packing` >= 0.62, `frictional` otherwise; resolved by `cfddem`).
    #[serde(default)]
    pub compaction: Option<Compaction>,
}

impl Default for Prepare {
    fn default() -> Self {
        Prepare {
            settle_time: 1.0,
            rest_threshold: 1e-6,
            load: None,
            compaction: None,
        }
    }
}

impl std::fmt::Debug for Prepare {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Prepare");
        s.field("settle_time", &self.settle_time)
            .field("rest_threshold", &self.rest_threshold);
        if let Some(c) = &self.compaction {
            s.field("compaction", c);
        }
        s.finish()
    }
}

/// The weight the column is settled under (`dem.prepare.load`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PrepareLoad {
    /// The buoyant weight (ρ_s − ρ_f) V g, as the immersed run loads the contacts: gravity
    /// g (1 − ρ_f/ρ_s) during the preparation (the fluid itself is not simulated). Needs a
    /// fluid; the default when there is one.
    Buoyant,
    /// The full weight ρ_s V g; the default without a fluid.
    Dry,
}

/// How the first settling stage (before the cut at H0) compacts the column
/// (`dem.prepare.compaction`). The second stage always has the case's friction.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Compaction {
    /// μ = μ_r = 0 between grains and on the walls: a dense random packing.
    Frictionless,
    /// The case's friction: a loose packing.
    Frictional,
}

/// LIGGGHTS-only settings.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Liggghts {
    /// MPI ranks (default 1).
    pub ranks: Option<usize>,
}

impl Case {
    /// Read, parse and validate a case file.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<(Case, String)> {
        Self::from_file_with(path, Bounds::Enforce)
    }

    /// [`Case::from_file`], with the stability bounds enforced or overridden.
    pub fn from_file_with(
        path: impl AsRef<std::path::Path>,
        bounds: Bounds,
    ) -> Result<(Case, String)> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        let case = Case::from_toml_with(&text, bounds).map_err(|e| match e {
            Error::CaseParse { message, .. } => Error::CaseParse {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })?;
        Ok((case, text))
    }

    /// Parse and validate TOML text.
    pub fn from_toml(text: &str) -> Result<Case> {
        Self::from_toml_with(text, Bounds::Enforce)
    }

    /// [`Case::from_toml`], with the stability bounds enforced or overridden.
    pub fn from_toml_with(text: &str, bounds: Bounds) -> Result<Case> {
        let mut case: Case = toml::from_str(text).map_err(|e| Error::CaseParse {
            path: "<text>".into(),
            message: e.to_string().trim_end().to_string(),
        })?;
        case.bounds = bounds;
        case.validate()?;
        Ok(case)
    }

    /// The stability bounds of the time stepping this (validated) case exceeds, DEM first:
    /// empty for every case [`Bounds::Enforce`] accepts.
    pub fn exceeded_bounds(&self) -> Vec<BoundExceeded> {
        let mut out = self.dem_bounds();
        out.extend(self.continuum.cfl_bound());
        out
    }

    /// The run file's global attribute [`OVERRIDDEN_BOUNDS_ATTR`]: the exceeded bounds, `; `
    /// separated, when there is any (a case run with [`Bounds::Override`] past them).
    pub fn overridden_bounds_attr(&self) -> Option<(String, String)> {
        let b = self.exceeded_bounds();
        (!b.is_empty()).then(|| {
            let text: Vec<String> = b.iter().map(ToString::to_string).collect();
            (OVERRIDDEN_BOUNDS_ATTR.to_string(), text.join("; "))
        })
    }

    /// The DEM time step's bounds it exceeds: 0.2 T_R (as `dt` or as `rayleigh_fraction`)
    /// and, with `hooke`, the contact time / 20.
    fn dem_bounds(&self) -> Vec<BoundExceeded> {
        let dem = &self.dem;
        let tr = self.grains.rayleigh_time();
        let mut out = Vec::new();
        if let Some(f) = dem.rayleigh_fraction.filter(|f| *f > MAX_RAYLEIGH_FRACTION) {
            out.push(BoundExceeded {
                key: "dem.rayleigh_fraction",
                message: format!("= {f} must lie in (0, {MAX_RAYLEIGH_FRACTION}]"),
            });
        }
        let bound = MAX_RAYLEIGH_FRACTION * tr;
        if let Some(dt) = dem.dt.filter(|dt| *dt > bound) {
            out.push(BoundExceeded {
                key: "dem.dt",
                message: format!(
                    "= {dt:.3e} s exceeds the stability bound {bound:.3e} s ({MAX_RAYLEIGH_FRACTION} × Rayleigh time {tr:.3e} s of the smallest grain)"
                ),
            });
        }
        if let NormalSpec::Hooke { stiffness, .. } = dem.normal {
            // Linear contact: half-period π sqrt(m*/k); resolve it with at least ~20 steps.
            let dmin = self.grains.size.min_diameter();
            let m = self.grains.density * std::f64::consts::PI * dmin.powi(3) / 6.0;
            let tc = std::f64::consts::PI * (0.5 * m / stiffness).sqrt();
            let bound = tc / 20.0;
            let dt = dem.time_step(&self.grains);
            if dt > bound {
                out.push(BoundExceeded {
                    key: "dem.dt",
                    message: format!(
                        "= {dt:.3e} s exceeds the Hooke stability bound {bound:.3e} s (contact time {tc:.3e} s / 20)"
                    ),
                });
            }
        }
        out
    }

    /// Mean grain diameter (m).
    pub fn mean_diameter(&self) -> f64 {
        self.grains.size.mean_diameter()
    }

    /// Steps between reorderings of the grains in memory (0: never): `dem.sort_every`.
    pub fn grain_sort_every(&self) -> u64 {
        self.dem.sort_every.unwrap_or(0)
    }

    /// Whether the fluid is dense enough to be coupled to the grains (CFD-DEM): the grains
    /// less than [`crate::twophase::DENSE_FLUID_RATIO`] times denser.
    pub fn grains_coupled(&self) -> bool {
        self.fluid
            .properties()
            .is_some_and(|(rho, _)| self.grains.density / rho < crate::twophase::DENSE_FLUID_RATIO)
    }

    /// Verlet skin of the DEM (m): `dem.skin` or 0.2 mean diameters.
    pub fn verlet_skin(&self) -> f64 {
        self.dem.skin.unwrap_or(0.2 * self.mean_diameter())
    }

    /// The liquid bridge of `dem.cohesion`, none for dry grains.
    pub fn bridge(&self) -> Option<Bridge> {
        match self.dem.cohesion_model() {
            CohesionSpec::None {} => None,
            CohesionSpec::Willett2000 {
                surface_tension,
                contact_angle,
                liquid_volume,
                volume_fraction,
            } => Some(Bridge {
                surface_tension,
                contact_angle: contact_angle.unwrap_or(0.0),
                volume: liquid_volume.unwrap_or_else(|| {
                    volume_fraction.unwrap_or(f64::NAN) * self.grains.size.mean_volume()
                }),
            }),
        }
    }

    /// Granular Bond number Bo = 2π R γ cos θ / (m g) of the mean grain (radius R, mass m):
    /// the largest bridge force over the grain's weight; none for dry grains.
    pub fn bond_number(&self) -> Option<f64> {
        let b = self.bridge()?;
        let r = 0.5 * self.mean_diameter();
        let weight = self.grains.density * self.grains.size.mean_volume() * crate::GRAVITY;
        Some(2.0 * std::f64::consts::PI * r * b.surface_tension * b.contact_angle.cos() / weight)
    }

    /// The weight the column is prepared under: `dem.prepare.load`, default `buoyant` with a
    /// fluid and `dry` without.
    pub fn prepare_load(&self) -> PrepareLoad {
        self.dem
            .prepare
            .load
            .unwrap_or(if self.fluid.properties().is_some() {
                PrepareLoad::Buoyant
            } else {
                PrepareLoad::Dry
            })
    }

    /// Gravity of the preparation as a fraction of g: 1 − ρ_f/ρ_s under the buoyant load, 1
    /// dry.
    pub fn prepare_gravity_factor(&self) -> f64 {
        match (self.prepare_load(), self.fluid.properties()) {
            (PrepareLoad::Buoyant, Some((rho_f, _))) => 1.0 - rho_f / self.grains.density,
            _ => 1.0,
        }
    }

    /// Spacing of the output grid (m).
    pub fn grid_spacing(&self) -> f64 {
        self.output
            .grid_spacing
            .unwrap_or(2.0 * self.mean_diameter())
    }

    /// Expected number of grains in the settled column: φ0 L0 H0 W / ⟨V⟩.
    pub fn expected_grains(&self) -> usize {
        let v = self.grains.size.mean_volume();
        (self.column.packing * self.column.length * self.column.height * self.domain.width / v)
            .round() as usize
    }

    /// Check every value; the error names the key and the reason.
    pub fn validate(&self) -> Result<()> {
        let d = &self.domain;
        positive("domain.length", d.length)?;
        positive("domain.height", d.height)?;
        positive("domain.width", d.width)?;

        let g = &self.grains;
        g.size.validate()?;
        positive("grains.density", g.density)?;
        positive("grains.youngs_modulus", g.youngs_modulus)?;
        if !(g.poisson_ratio > -1.0 && g.poisson_ratio < 0.5) {
            return Err(Error::value(
                "grains.poisson_ratio",
                format!("= {} must lie in (-1, 0.5)", g.poisson_ratio),
            ));
        }
        if !(g.restitution > 0.0 && g.restitution <= 1.0) {
            return Err(Error::value(
                "grains.restitution",
                format!("= {} must satisfy 0 < e <= 1", g.restitution),
            ));
        }
        non_negative("grains.friction", g.friction)?;
        if let Some(mu) = g.wall_friction {
            non_negative("grains.wall_friction", mu)?;
        }
        non_negative("grains.rolling_friction", g.rolling_friction)?;
        let dmax = g.size.max_diameter();
        if d.width < 2.0 * dmax {
            return Err(Error::value(
                "domain.width",
                format!(
                    "= {} m is narrower than two of the largest grains ({} m): the periodic slab needs at least 2 d_max",
                    d.width,
                    2.0 * dmax
                ),
            ));
        }

        match self.fluid.medium {
            Medium::Custom => {
                let rho = self.fluid.density.ok_or_else(|| {
                    Error::value("fluid.density", "is required with medium = \"custom\"")
                })?;
                let eta = self.fluid.viscosity.ok_or_else(|| {
                    Error::value("fluid.viscosity", "is required with medium = \"custom\"")
                })?;
                positive("fluid.density", rho)?;
                positive("fluid.viscosity", eta)?;
            }
            _ => {
                for (k, v) in [
                    ("fluid.density", self.fluid.density),
                    ("fluid.viscosity", self.fluid.viscosity),
                ] {
                    if v.is_some() {
                        return Err(Error::value(k, "is only allowed with medium = \"custom\""));
                    }
                }
            }
        }

        let c = &self.column;
        positive("column.length", c.length)?;
        positive("column.height", c.height)?;
        if c.length >= d.length {
            return Err(Error::value(
                "column.length",
                format!(
                    "= {} m puts the gate outside the domain (domain.length = {} m)",
                    c.length, d.length
                ),
            ));
        }
        if c.height >= d.height {
            return Err(Error::value(
                "column.height",
                format!(
                    "= {} m is not inside the domain (domain.height = {} m)",
                    c.height, d.height
                ),
            ));
        }
        if c.length < 2.0 * dmax || c.height < 2.0 * dmax {
            return Err(Error::value(
                "column",
                "must be at least two of the largest grains long and high",
            ));
        }
        if !(c.packing > 0.3 && c.packing < RANDOM_CLOSE_PACKING) {
            return Err(Error::value(
                "column.packing",
                format!(
                    "= {} must lie between 0.3 and random close packing ({RANDOM_CLOSE_PACKING})",
                    c.packing
                ),
            ));
        }

        let r = &self.run;
        positive("run.end_time", r.end_time)?;
        positive("run.output_interval", r.output_interval)?;
        if r.output_interval > r.end_time {
            return Err(Error::value(
                "run.output_interval",
                format!("= {} s is longer than run.end_time", r.output_interval),
            ));
        }

        let h = self.grid_spacing();
        positive("output.grid_spacing", h)?;
        if h > 0.5 * d.length.min(d.height) {
            return Err(Error::value(
                "output.grid_spacing",
                format!("= {h} m leaves fewer than two cells across the domain"),
            ));
        }
        if let KernelSpec::Gaussian { width: Some(w) } = self.output.kernel {
            positive("output.kernel.width", w)?;
        }

        self.validate_dem()?;
        self.coupling.validate(self)?;
        if let Some(h) = &self.heat {
            h.validate(self)?;
        }
        self.continuum.validate(self)?;
        self.shear.validate(self)?;
        limits::check(self, limits::available_memory())
    }

    fn validate_dem(&self) -> Result<()> {
        let dem = &self.dem;
        if let Some(f) = dem.rayleigh_fraction {
            if !(f > 0.0 && f.is_finite()) {
                return Err(Error::value(
                    "dem.rayleigh_fraction",
                    format!("= {f} must lie in (0, {MAX_RAYLEIGH_FRACTION}]"),
                ));
            }
        }
        if let Some(dt) = dem.dt {
            positive("dem.dt", dt)?;
        }
        if let NormalSpec::Hooke {
            stiffness,
            tangential_ratio,
        } = dem.normal
        {
            positive("dem.normal.stiffness", stiffness)?;
            if let Some(t) = tangential_ratio {
                positive("dem.normal.tangential_ratio", t)?;
            }
        }
        if self.bounds == Bounds::Enforce {
            if let Some(b) = self.dem_bounds().into_iter().next() {
                return Err(Error::value(b.key, b.message));
            }
        }
        self.validate_sub_models()?;
        self.validate_method()?;
        if let Some(s) = dem.skin {
            positive("dem.skin", s)?;
        }
        if dem.sort_every.is_some_and(|n| n > 0) && (self.grains_coupled() || self.nscd().is_some())
        {
            return Err(Error::value(
                "dem.sort_every",
                "reorders the grains of a dry run stepped by the smooth DEM only: the fluid coupling and the NSCD solver keep state per grain in its order; remove the key (or set 0)",
            ));
        }
        self.validate_cohesion()?;
        positive("dem.prepare.settle_time", dem.prepare.settle_time)?;
        positive("dem.prepare.rest_threshold", dem.prepare.rest_threshold)?;
        if self.prepare_load() == PrepareLoad::Buoyant {
            match self.fluid.properties() {
                None => {
                    return Err(Error::value(
                        "dem.prepare.load",
                        "= \"buoyant\" needs a fluid (fluid.medium is \"none\"): remove the key or use \"dry\"",
                    ))
                }
                Some((rho_f, _)) if rho_f >= self.grains.density => {
                    return Err(Error::value(
                        "dem.prepare.load",
                        format!(
                            "= \"buoyant\" (the default with a fluid): the grains ({} kg/m³) do not sink in the fluid ({rho_f} kg/m³); use load = \"dry\"",
                            self.grains.density
                        ),
                    ))
                }
                _ => {}
            }
        }
        if let Some(n) = self.liggghts.ranks {
            if n == 0 {
                return Err(Error::value("liggghts.ranks", "must be at least 1"));
            }
        }
        Ok(())
    }
}

impl Case {
    /// Refuse a bridge of impossible or unmodelled parameters, or one the Verlet list would
    /// lose before it breaks (rupture distance not below the skin).
    fn validate_cohesion(&self) -> Result<()> {
        let Some(CohesionSpec::Willett2000 {
            surface_tension,
            contact_angle,
            liquid_volume,
            volume_fraction,
        }) = self.dem.cohesion
        else {
            return Ok(());
        };
        positive("dem.cohesion.surface_tension", surface_tension)?;
        if let Some(t) = contact_angle {
            if !(0.0..std::f64::consts::FRAC_PI_2).contains(&t) {
                return Err(Error::value(
                    "dem.cohesion.contact_angle",
                    format!("= {t} rad must lie in [0, π/2) (radians, not degrees; at π/2 and beyond the bridge does not attract)"),
                ));
            }
        }
        match (liquid_volume, volume_fraction) {
            (Some(v), None) => positive("dem.cohesion.liquid_volume", v)?,
            (None, Some(f)) => positive("dem.cohesion.volume_fraction", f)?,
            _ => {
                return Err(Error::value(
                    "dem.cohesion",
                    "needs exactly one of liquid_volume (m³ per bridge) and volume_fraction (of the mean grain volume)",
                ))
            }
        }
        let b = self.bridge().expect("cohesive");
        let r = 0.5 * self.mean_diameter();
        let vstar = b.volume / r.powi(3);
        if vstar > MAX_BRIDGE_VOLUME {
            return Err(Error::value(
                "dem.cohesion",
                format!("bridge volume V/R³ = {vstar:.3} (R the mean radius) exceeds {MAX_BRIDGE_VOLUME}, the pendular range of Willett et al. 2000's fit"),
            ));
        }
        let sc = b.rupture_distance();
        let skin = self.verlet_skin();
        if sc >= skin {
            return Err(Error::value(
                "dem.cohesion",
                format!("the rupture distance s_c = {sc:.3e} m is not below the Verlet skin {skin:.3e} m (dem.skin, default 0.2 mean diameters): bridged pairs would leave the neighbour list before they break; set dem.skin above {sc:.3e} m"),
            ));
        }
        Ok(())
    }

    /// Refuse a contact sub-model that contradicts the coefficient it would use.
    fn validate_sub_models(&self) -> Result<()> {
        let g = &self.grains;
        if self.dem.tangential == Some(TangentialSpec::None {}) {
            let given = [
                ("grains.friction", Some(g.friction)),
                ("grains.wall_friction", g.wall_friction),
            ];
            for (key, mu) in given {
                if let Some(mu) = mu.filter(|mu| *mu > 0.0) {
                    return Err(Error::value(
                        "dem.tangential.model",
                        format!(
                            "= \"none\" (no tangential force) contradicts {key} = {mu} > 0: set {key} = 0 or use model = \"history\""
                        ),
                    ));
                }
            }
        }
        let mu_r = g.rolling_friction;
        match self.dem.rolling {
            Some(RollingSpec::None {}) if mu_r > 0.0 => Err(Error::value(
                "dem.rolling.model",
                format!(
                    "= \"none\" contradicts grains.rolling_friction = {mu_r} > 0: set it to 0, or remove dem.rolling (EPSD2 is the default when it is positive)"
                ),
            )),
            Some(RollingSpec::Epsd2 {}) if mu_r <= 0.0 => Err(Error::value(
                "dem.rolling.model",
                "= \"epsd2\" needs grains.rolling_friction > 0 (its torque is capped at mu_r R* |F_n|, zero here): set the coefficient, or use model = \"none\"",
            )),
            _ => Ok(()),
        }
    }
}

pub(crate) fn positive(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::value(key, format!("= {v} must be positive")))
    }
}

pub(crate) fn non_negative(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::value(key, format!("= {v} must be zero or positive")))
    }
}

#[cfg(test)]
mod tests;
