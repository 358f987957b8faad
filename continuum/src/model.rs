//! The continuum model: grains and ambient fluid on one MAC grid, advanced by the stages
//!
//! ```text
//! properties   ρ, η, β from cⁿ, uⁿ, pⁿ                    (properties::update)
//! fluid        uⁿ⁺¹, pⁿ⁺¹: advection, acceleration,       (grainlab::fluid::Fluid::step)
//!              viscous_term, projection
//! interface    cⁿ⁺¹ from cⁿ and uⁿ⁺¹                       (interface::advect)
//! ```
//!
//! or, for the two-fluid model ([`crate::two_fluid`]), with the stages `pore_pressure` and
//! `grains` between `fluid` and `interface`, which then carries c and φ with u_s;
//! with Δt = min(cfl / (max|u|/dx + max|w|/dz), max_dt) from uⁿ (and, with a ramp, at most
//! start · growthⁿ at step n); the interface is sub-stepped if uⁿ⁺¹ is faster than the
//! Courant limit 1/2 of its sweeps.
//!
//! # Time schemes
//!
//! `euler` (the default) evaluates the properties once, from uⁿ: the μ(I) viscosity
//! η = μ(I) p/|γ̇| lags the velocity by a step, a first-order error that is largest where the
//! flow starts from rest (η = η_max wherever γ̇ = 0, so the first step from rest barely moves
//! the column). `picard` then re-evaluates the properties at
//! u = (1 − θ) uⁿ + θ u⁽ᵏ⁾, p likewise (c stays cⁿ), and redoes the fluid step from uⁿ, pⁿ
//! with them, `iterations` times (θ = `level`: 1 the viscosity of the new time level,
//! the backward-Euler-consistent one; 0.5 the midpoint). The pore-pressure, grain and
//! interface stages follow once, with the last fluid step. `extrapolated` evaluates them once,
//! at uⁿ + θ r (uⁿ − uⁿ⁻¹), r = min(Δtₙ/Δtₙ₋₁, 2), p likewise (the Euler step's at the first
//! step): the viscosity of the time level tⁿ + θΔtₙ to first order, for one solve a step;
//! uⁿ⁻¹, pⁿ⁻¹ and Δtₙ₋₁ are part of the state ([`Model::previous`]).
//!
//! With `picard` every solve starts from the last one's answer ([`Fluid::predict_starts`]):
//! the re-solve from the first pass's u** and δp ([`Fluid::restep`]), the first pass from
//! u* + r (u**ₗ − u*ₗ) and r δpₗ of the last step (r = Δtₙ/Δtₙ₋₁), and the passes before the
//! last may stop at a looser residual ([`Picard::predictor`]): they only give the velocity
//! the properties are re-evaluated at. Those starting points are checkpointed
//! (`continuum run --resume` stays bit for bit).
//!
//! # Time step
//!
//! Δt = min(cfl / (max|u|/dx + max|w|/dz), max_dt, ramp) with the maxima over every face, or
//! (`grain_cfl`) over the faces beside a cell with c ≥ [`GRAIN_FACE_FRACTION`] only
//! ([`grain_cfl_time_step`]), with the Courant number `grain_cfl` (`step_cfl` of the case,
//! default cfl): the ambient air, which keeps circulating faster than the creeping deposit,
//! then has its momentum advection sub-cycled ([`Fluid::sub_cycle_advection`]) at cfl
//! instead of setting the step, and so has every face when `grain_cfl` > cfl; the interface
//! keeps its own sub-steps from the whole velocity.
use crate::error::{Error, Result};
use crate::interface;
use crate::properties::{self, Mixture, Properties, WallLaw};
use crate::two_fluid::{self, PoreInfo, TwoFluid};
use grainlab::fluid::{
    self, Blocked, Boundaries, Fluid, SolverMethod, SolverParams, StepInfo, StepParams,
};
use grainlab::grid::{Grid2, Location};
use grainlab::rheology::Rheology;

/// A step set by the flow this many times shorter than `max_dt` means the velocity has blown
/// up (at the default max_dt = 0.1 dx/√(gH0) and cfl = 0.4, a speed above 4·10⁶ √(gH0)): the
/// run stops naming it instead of crawling on at steps of 1e-14 s, as it did at cfl = 4 in the
/// stability map of issue 12.
pub const COLLAPSED_STEP: f64 = 1e-6;

/// Interface sub-steps beyond which a step is refused as a runaway (the grain velocity
/// crossing a thousand cells in one step).
pub const MAX_INTERFACE_SUBSTEPS: usize = 1000;

/// Numerical and physical settings of a model.
#[derive(Debug)]
pub struct Config {
    /// The grains' rheology.
    pub rheology: Rheology,
    /// The two phases.
    pub mixture: Mixture,
    /// Wall friction.
    pub walls: WallLaw,
    /// THINC steepness β.
    pub sharpness: f64,
    /// Advective Courant number.
    pub cfl: f64,
    /// The Courant number of the step on the faces next to a cell holding grains
    /// ([`grain_cfl_time_step`]), every face's momentum advection then sub-cycled at `cfl`;
    /// `None`: the step from every face at `cfl`.
    pub grain_cfl: Option<f64>,
    /// Largest time step (s).
    pub max_dt: f64,
    /// Re-solves of the fluid step with re-evaluated properties (none: `euler`).
    pub picard: Picard,
    /// The time level θ of the properties extrapolated from the last two steps (none: not
    /// the `extrapolated` scheme).
    pub extrapolate: Option<f64>,
    /// A ramp of the time step from the first step (none: Δt from the Courant and max_dt
    /// limits alone).
    pub ramp: Option<Ramp>,
    /// Tolerances of both linear solves.
    pub solver: SolverParams,
    /// The viscous solve's own tolerance (`None`: `solver`'s) in the last pass of a step
    /// (the passes before it solve both systems to [`Picard::predictor`]).
    pub viscous_tolerance: Option<f64>,
    /// How both linear systems are solved.
    pub method: SolverMethod,
}

/// The state one step back, for the `extrapolated` scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct Previous {
    /// uⁿ⁻¹.
    pub vel: fluid::Velocity,
    /// pⁿ⁻¹ (Pa).
    pub p: Vec<f64>,
    /// Δtₙ₋₁ (s).
    pub dt: f64,
}

/// The Picard re-solves of a step ([`Model::step`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Picard {
    /// Re-solves per step (0: the Euler step alone).
    pub iterations: usize,
    /// Time level θ ∈ (0, 1] of the re-evaluated properties.
    pub level: f64,
    /// Relative residual of the solves of every pass but the last (`None`: the solver's).
    pub predictor: Option<f64>,
}

/// A geometric ramp of the time step: step n (from 0) is at most start · growthⁿ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// The first step's largest Δt (s).
    pub start: f64,
    /// Growth factor per step (> 1).
    pub growth: f64,
}

impl Ramp {
    /// The largest Δt of step `n` (s).
    pub fn limit(&self, n: u64) -> f64 {
        // growthⁿ overflows to infinity harmlessly past the cap
        self.start * self.growth.powf(n as f64)
    }
}

/// The scene: grid, boundaries, gravity, initial grain fraction and the gate.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The computational grid.
    pub grid: Grid2,
    /// Its boundaries.
    pub bc: Boundaries,
    /// Gravity (g_x, g_z) (m/s²).
    pub gravity: (f64, f64),
    /// Grain fraction per cell at t = 0.
    pub fraction: Vec<f64>,
    /// Faces closed until [`Model::open_gate`].
    pub gate: Option<Blocked>,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// Time step (s).
    pub dt: f64,
    /// The fluid solves.
    pub fluid: StepInfo,
    /// Interface sub-steps.
    pub interface_substeps: usize,
    /// The pore-pressure stage (two-fluid model only).
    pub pore: Option<PoreInfo>,
}

/// A face is a grain face when a cell beside it holds at least this grain fraction
/// ([`grain_cfl_time_step`]): the THINC profile's tail (c ≈ 1e-6 a few cells out) does not
/// count, the interface cells do.
pub const GRAIN_FACE_FRACTION: f64 = 0.5;

/// The Courant step Δt = cfl / (max|u|/dx + max|w|/dz) over the faces beside a cell with
/// c ≥ [`GRAIN_FACE_FRACTION`] (periodic neighbours wrap): the grains' step, not the ambient
/// air's, which late in a collapse still circulates at ten times the creeping deposit's speed
/// (collapse_dry_small at 0.9 s: 0.2 m/s against 0.018 m/s) and would otherwise set the step.
/// Infinite without a grain face.
pub fn grain_cfl_time_step(grid: &Grid2, c: &[f64], vel: &fluid::Velocity, cfl: f64) -> f64 {
    let (nx, nz) = (grid.nx, grid.nz);
    let grains = |i: usize, k: usize| c[grid.idx(i % nx, k)] >= GRAIN_FACE_FRACTION;
    let (mut um, mut wm) = (0.0_f64, 0.0_f64);
    for k in 0..nz {
        for i in 0..=nx {
            let beside = (i > 0 && grains(i - 1, k)) || grains(i, k);
            if beside {
                um = um.max(vel.u[grid.idx_at(Location::FaceX, i, k)].abs());
            }
        }
    }
    for k in 0..=nz {
        for i in 0..nx {
            let beside = (k > 0 && grains(i, k - 1)) || (k < nz && grains(i, k));
            if beside {
                wm = wm.max(vel.w[grid.idx_at(Location::FaceZ, i, k)].abs());
            }
        }
    }
    fluid::courant_step(grid, um, wm, cfl)
}

/// The fluid solver's view of the properties (the gate blocks its faces while closed).
fn fluid_properties<'a>(
    props: &'a Properties,
    setup: &'a Setup,
    gate_open: bool,
) -> fluid::Properties<'a> {
    fluid::Properties {
        rho: &props.rho,
        eta_centre: &props.eta,
        eta_corner: &props.eta_corner,
        slip: &props.slip,
        gravity: setup.gravity,
        source: None,
        target: None,
        blocked: if gate_open { None } else { setup.gate.as_ref() },
        drag: None,
        partner: None,
    }
}

/// The state of a run.
pub struct Model {
    /// Settings.
    pub config: Config,
    /// Grid, boundaries, gravity and gate.
    pub setup: Setup,
    /// Grain fraction per cell.
    pub c: Vec<f64>,
    /// Velocity and pressure with their solvers.
    pub fluid: Fluid,
    /// The properties of the last step.
    pub props: Properties,
    /// Simulated time (s).
    pub time: f64,
    /// Steps done.
    pub steps: u64,
    /// The two-fluid part (`None`: the one-phase model).
    pub two: Option<TwoFluid>,
    /// uⁿ⁻¹, pⁿ⁻¹ and Δtₙ₋₁ of the `extrapolated` scheme (`None` before its first step).
    pub previous: Option<Previous>,
    gate_open: bool,
}

impl Model {
    /// The model at rest at t = 0 with the hydrostatic pressure of its initial state (gate
    /// closed).
    pub fn new(setup: Setup, config: Config) -> Result<Model> {
        Model::build(setup, config, None)
    }

    /// The two-fluid model at rest at t = 0, its grains at the packing `packing` inside the
    /// material (φ = c φ0), with the hydrostatic pressure of its initial state (gate closed).
    pub fn two_fluid(
        setup: Setup,
        config: Config,
        params: two_fluid::Params,
        packing: f64,
    ) -> Result<Model> {
        let phi = setup.fraction.iter().map(|c| c * packing).collect();
        let two = TwoFluid::new(&setup.grid, &setup.bc, params, phi, setup.gravity)
            .map_err(|e| Error::solver(0.0, 0, e))?;
        Model::build(setup, config, Some(two))
    }

    fn build(setup: Setup, config: Config, two: Option<TwoFluid>) -> Result<Model> {
        let mut fluid = Fluid::with_method(&setup.grid, &setup.bc, config.method)
            .map_err(|e| Error::solver(0.0, 0, e))?;
        if config.grain_cfl.is_some() {
            fluid.sub_cycle_advection(Some(config.cfl));
        }
        // picard: every solve starts from the last one's answer (the re-solve from the first
        // pass's, the first pass from the last step's corrections)
        fluid.predict_starts(config.picard.iterations > 0);
        let mut m = Model {
            two,
            props: Properties::new(&setup.grid),
            c: setup.fraction.clone(),
            gate_open: setup.gate.is_none(),
            config,
            setup,
            fluid,
            time: 0.0,
            steps: 0,
            previous: None,
        };
        m.update_properties();
        let props = fluid_properties(&m.props, &m.setup, m.gate_open);
        let info = m.fluid.hydrostatic_pressure(&props, &m.config.solver);
        info.map_err(|e| Error::solver(0.0, 0, e))?;
        Ok(m)
    }

    /// Removes the gate.
    pub fn open_gate(&mut self) {
        self.gate_open = true;
    }

    fn update_properties(&mut self) {
        let (vel, p) = (&self.fluid.vel, &self.fluid.p);
        Model::evaluate_properties(
            &self.setup,
            &self.config,
            &self.c,
            vel,
            p,
            self.two.as_mut(),
            &mut self.props,
        );
    }

    /// The properties stage at velocity `vel` and pressure `p`.
    fn evaluate_properties(
        setup: &Setup,
        config: &Config,
        c: &[f64],
        vel: &fluid::Velocity,
        p: &[f64],
        two: Option<&mut TwoFluid>,
        props: &mut Properties,
    ) {
        let inp = properties::Inputs {
            grid: &setup.grid,
            bc: &setup.bc,
            c,
            vel,
            p,
            rheology: &config.rheology,
            mixture: &config.mixture,
            walls: &config.walls,
            gravity: setup.gravity,
        };
        match two {
            Some(t) => t.properties(&inp, props),
            None => properties::update(&inp, props),
        }
    }

    /// The time step the next step takes, at most `limit` (s).
    ///
    /// A step set by the flow [`COLLAPSED_STEP`] times shorter than `max_dt` stops the run
    /// ([`Model::step`]).
    pub fn time_step(&self, limit: f64) -> f64 {
        let cfl = if let Some(courant) = self.config.grain_cfl {
            grain_cfl_time_step(&self.setup.grid, &self.c, &self.fluid.vel, courant)
        } else {
            fluid::cfl_time_step(&self.setup.grid, &self.fluid.vel, self.config.cfl)
        };
        let grains = self.two.as_ref().map_or(f64::INFINITY, |t| {
            fluid::cfl_time_step(&self.setup.grid, &t.state.grains, self.config.cfl)
        });
        let ramp = self
            .config
            .ramp
            .map_or(f64::INFINITY, |r| r.limit(self.steps));
        cfl.min(grains).min(self.config.max_dt).min(ramp).min(limit)
    }

    /// The velocity the grains move with: u_s (two-fluid) or the mixture's.
    pub fn grain_velocity(&self) -> &fluid::Velocity {
        self.two
            .as_ref()
            .map_or(&self.fluid.vel, |t| &t.state.grains)
    }

    /// One step of at most `limit` seconds.
    pub fn step(&mut self, limit: f64) -> Result<StepReport> {
        self.check_finite()?;
        let dt = self.time_step(limit);
        if !(dt.is_finite() && dt > 0.0) {
            self.check_finite()?;
            return Err(Error::Core(grainlab::Error::NonFinite {
                what: format!("time step ({dt} s)"),
                location: "the whole grid".into(),
                time: self.time,
            }));
        }
        if dt < limit && dt < COLLAPSED_STEP * self.config.max_dt {
            let (um, wm) = self.fluid.vel.max_speeds();
            return Err(Error::Core(grainlab::Error::Solver {
                stage: "time step".into(),
                location: "the whole grid".into(),
                time: self.time,
                message: format!(
                    "the Courant step collapsed to {dt:.3e} s, below {COLLAPSED_STEP:e} of max_dt = {:.3e} s: the velocity has blown up (largest |u|, |w| on the faces {um:.3e}, {wm:.3e} m/s)",
                    self.config.max_dt
                ),
            }));
        }
        // properties
        // uⁿ⁻¹, pⁿ⁻¹ (extrapolated scheme), whose buffers then take uⁿ, pⁿ
        let prev = self.previous.take();
        match (self.config.extrapolate, &prev) {
            (Some(theta), Some(pr)) => {
                let r = theta * (dt / pr.dt).min(2.0);
                self.blended_properties(&pr.vel, &pr.p, 1.0 + r);
            }
            _ => self.update_properties(),
        }
        // fluid: advection, acceleration, viscous_term, projection
        let viscous = SolverParams {
            tolerance: self
                .config
                .viscous_tolerance
                .unwrap_or(self.config.solver.tolerance),
            ..self.config.solver
        };
        let params = StepParams {
            dt,
            viscous,
            projection: self.config.solver,
            advect: true,
        };
        let props = fluid_properties(&self.props, &self.setup, self.gate_open);
        let picard = self.config.picard;
        // the passes before the last only give the velocity of the re-evaluated properties
        let predictor = match picard.predictor {
            Some(tolerance) if picard.iterations > 0 => {
                let solver = SolverParams {
                    tolerance,
                    ..self.config.solver
                };
                StepParams {
                    viscous: solver,
                    projection: solver,
                    ..params
                }
            }
            _ => params,
        };
        let old =
            (self.two.is_some() || picard.iterations > 0 || self.config.extrapolate.is_some())
                .then(|| (self.fluid.vel.clone(), self.fluid.p.clone()));
        let mut info = self
            .fluid
            .step(&predictor, &props)
            .map_err(|e| Error::solver(self.time, self.steps, e))?;
        if let (Some((v0, p0)), true) = (&old, picard.iterations > 0) {
            for pass in 1..=picard.iterations {
                let params = if pass == picard.iterations {
                    params
                } else {
                    predictor
                };
                self.blended_properties(v0, p0, picard.level);
                self.fluid.vel.clone_from(v0);
                self.fluid.p.clone_from(p0);
                let props = fluid_properties(&self.props, &self.setup, self.gate_open);
                // both solves start from the last pass's answers (the same residual checks)
                info = self
                    .fluid
                    .restep(&params, &props)
                    .map_err(|e| Error::solver(self.time, self.steps, e))?;
            }
        }
        let old = old.map(|(v, p)| {
            if self.config.extrapolate.is_some() {
                self.previous = Some(match prev {
                    Some(mut pr) => {
                        pr.vel.clone_from(&v);
                        pr.p = p;
                        pr.dt = dt;
                        pr
                    }
                    None => Previous {
                        vel: v.clone(),
                        p,
                        dt,
                    },
                });
            }
            v
        });
        // pore_pressure, grains
        let mut pore = None;
        if let (Some(t), Some(old)) = (self.two.as_mut(), old) {
            let blocked = if self.gate_open {
                None
            } else {
                self.setup.gate.as_ref()
            };
            let g = &self.setup.grid;
            let r = t.pore_pressure(
                g,
                &self.setup.bc,
                &self.c,
                &old,
                &self.fluid.vel,
                &self.fluid.p,
                &self.props.shear,
                self.setup.gravity,
                blocked,
                dt,
                &self.config.solver,
            );
            pore = Some(r.map_err(|e| TwoFluid::failure(g, &e, self.time))?);
        }
        // interface
        let rate = fluid::cfl_time_step(&self.setup.grid, self.grain_velocity(), 1.0);
        let substeps = ((dt / (0.5 * rate)).ceil() as usize).max(1);
        if substeps > MAX_INTERFACE_SUBSTEPS {
            return Err(self.runaway(dt, substeps));
        }
        let sub = dt / substeps as f64;
        let mut phi = self.two.as_mut().map(|t| std::mem::take(&mut t.state.phi));
        let vel = match &self.two {
            Some(t) => &t.state.grains,
            None => &self.fluid.vel,
        };
        for s in 0..substeps {
            let x_first = (self.steps as usize + s) % 2 == 0;
            interface::advect_with_grains(
                &self.setup.grid,
                &self.setup.bc,
                &mut self.c,
                phi.as_deref_mut(),
                vel,
                sub,
                self.config.sharpness,
                x_first,
            );
        }
        if let (Some(t), Some(phi)) = (self.two.as_mut(), phi) {
            t.state.phi = phi;
        }
        self.time += dt;
        self.steps += 1;
        self.check_finite()?;
        Ok(StepReport {
            dt,
            fluid: info,
            interface_substeps: substeps,
            pore,
        })
    }

    /// The properties at (1 − θ) (v0, p0) + θ (the fluid's velocity and pressure) (θ > 1:
    /// extrapolated from (v0, p0) through the fluid's).
    fn blended_properties(&mut self, v0: &fluid::Velocity, p0: &[f64], theta: f64) {
        let (setup, config, c) = (&self.setup, &self.config, &self.c);
        let (two, props) = (self.two.as_mut(), &mut self.props);
        if theta == 1.0 {
            let (vel, p) = (&self.fluid.vel, &self.fluid.p);
            return Model::evaluate_properties(setup, config, c, vel, p, two, props);
        }
        let blend = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().zip(b).map(|(a, b)| a + theta * (b - a)).collect()
        };
        let vel = fluid::Velocity {
            u: blend(&v0.u, &self.fluid.vel.u),
            w: blend(&v0.w, &self.fluid.vel.w),
        };
        let p = blend(p0, &self.fluid.p);
        Model::evaluate_properties(setup, config, c, &vel, &p, two, props);
    }

    /// The error of a step whose grain velocity would need `substeps` interface sub-steps
    /// (more than [`MAX_INTERFACE_SUBSTEPS`]): names the fastest face.
    fn runaway(&self, dt: f64, substeps: usize) -> Error {
        let g = &self.setup.grid;
        let v = self.grain_velocity();
        let fastest = |x: &[f64]| {
            x.iter().enumerate().fold(
                (0, 0.0_f64),
                |a, (j, v)| if v.abs() > a.1 { (j, v.abs()) } else { a },
            )
        };
        let ((ju, su), (jw, sw)) = (fastest(&v.u), fastest(&v.w));
        let ni = g.nx + 1;
        let (location, speed) = if su >= sw {
            (format!("x face ({}, {})", ju % ni, ju / ni), su)
        } else {
            (format!("z face ({}, {})", jw % g.nx, jw / g.nx), sw)
        };
        let stage = if self.two.is_some() {
            "pore pressure"
        } else {
            "interface"
        };
        Error::Core(grainlab::Error::Solver {
            stage: stage.into(),
            location,
            time: self.time,
            message: format!(
                "grain velocity {speed:.3e} m/s would need {substeps} interface sub-steps of a {dt:.3e} s step (at most {MAX_INTERFACE_SUBSTEPS}): the grains' velocity has run away (for the two-fluid model: its pore-pressure passes did not converge; try a smaller continuum.max_dt or a smaller dilatancy k)"
            ),
        })
    }

    /// NaN or infinity anywhere stops the run, naming the first cell or face.
    pub fn check_finite(&self) -> Result<()> {
        let g = &self.setup.grid;
        let bad = |what: &str, location: String| {
            Err(Error::Core(grainlab::Error::NonFinite {
                what: what.into(),
                location,
                time: self.time,
            }))
        };
        if let Some(j) = self.c.iter().position(|v| !v.is_finite()) {
            return bad(
                "grain fraction",
                format!("cell ({}, {})", j % g.nx, j / g.nx),
            );
        }
        if let Some(j) = self.fluid.p.iter().position(|v| !v.is_finite()) {
            return bad("pressure", format!("cell ({}, {})", j % g.nx, j / g.nx));
        }
        let (ni, _) = g.shape(Location::FaceX);
        if let Some(j) = self.fluid.vel.u.iter().position(|v| !v.is_finite()) {
            return bad("velocity u", format!("x face ({}, {})", j % ni, j / ni));
        }
        if let Some(j) = self.fluid.vel.w.iter().position(|v| !v.is_finite()) {
            return bad("velocity w", format!("z face ({}, {})", j % g.nx, j / g.nx));
        }
        if let Some(t) = &self.two {
            let s = &t.state;
            let cell = |j: usize| format!("cell ({}, {})", j % g.nx, j / g.nx);
            if let Some(j) = s.phi.iter().position(|v| !v.is_finite()) {
                return bad("solid fraction", cell(j));
            }
            if let Some(j) = s.p_excess.iter().position(|v| !v.is_finite()) {
                return bad("excess pore pressure", cell(j));
            }
            if let Some(j) = s.grains.u.iter().position(|v| !v.is_finite()) {
                return bad(
                    "grain velocity u",
                    format!("x face ({}, {})", j % ni, j / ni),
                );
            }
            if let Some(j) = s.grains.w.iter().position(|v| !v.is_finite()) {
                return bad(
                    "grain velocity w",
                    format!("z face ({}, {})", j % g.nx, j / g.nx),
                );
            }
        }
        Ok(())
    }

    /// The solid fraction per cell: φ (two-fluid) or φ0 c.
    pub fn solid_fraction(&self) -> Vec<f64> {
        match &self.two {
            Some(t) => t.state.phi.clone(),
            None => {
                let phi0 = self.config.mixture.rho_grains / self.config.rheology.grain.density;
                self.c.iter().map(|c| phi0 * c).collect()
            }
        }
    }

    /// Grain mass per unit slab width (kg/m): ρ_g Σ c A (one-phase), ρ_s Σ φ A (two-fluid).
    pub fn grain_mass(&self) -> f64 {
        let area = self.setup.grid.cell_area();
        match &self.two {
            Some(t) => t.params.grain_density * t.state.phi.iter().sum::<f64>() * area,
            None => self.config.mixture.rho_grains * self.c.iter().sum::<f64>() * area,
        }
    }

    /// The grain velocity at the centre of each cell (the mixture's for the one-phase model).
    pub fn centre_velocity(&self) -> (Vec<f64>, Vec<f64>) {
        self.grain_velocity().centres(&self.setup.grid)
    }

    /// Kinetic and potential energy of the grains per unit slab width (J/m):
    /// Σ m (½|u|² , g z), m = ρ_g c A (one-phase) or ρ_s φ A (two-fluid), g the magnitude of
    /// gravity and z above the floor.
    pub fn energies(&self) -> (f64, f64) {
        let g = &self.setup.grid;
        let (u, w) = self.centre_velocity();
        let gmag = self.setup.gravity.0.hypot(self.setup.gravity.1);
        let (rho, fraction): (f64, &[f64]) = match &self.two {
            Some(t) => (t.params.grain_density, &t.state.phi),
            None => (self.config.mixture.rho_grains, &self.c),
        };
        let (mut ek, mut ep) = (0.0, 0.0);
        for k in 0..g.nz {
            for i in 0..g.nx {
                let j = g.idx(i, k);
                let m = rho * fraction[j].clamp(0.0, 1.0) * g.cell_area();
                ek += 0.5 * m * (u[j] * u[j] + w[j] * w[j]);
                ep += m * gmag * g.zc(k);
            }
        }
        (ek, ep)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grains' Courant step sees the faces beside a grain cell only: air ten times
    /// faster elsewhere does not shorten it; without grains it is unlimited.
    #[test]
    fn the_grains_courant_step_ignores_the_air() {
        let g = Grid2 {
            nx: 4,
            nz: 3,
            dx: 0.01,
            dz: 0.02,
        };
        let mut c = vec![0.0; g.len()];
        c[g.idx(0, 0)] = 0.6;
        let mut vel = fluid::Velocity::zeros(&g);
        vel.u[g.idx_at(Location::FaceX, 1, 0)] = 0.1; // the grain cell's right face
        vel.w[g.idx_at(Location::FaceZ, 0, 1)] = -0.2; // its top face
        vel.u[g.idx_at(Location::FaceX, 3, 2)] = 1.0; // air, two cells away
        let dt = grain_cfl_time_step(&g, &c, &vel, 0.4);
        assert!((dt - 0.4 / (0.1 / 0.01 + 0.2 / 0.02)).abs() < 1e-15, "{dt}");
        let all = fluid::cfl_time_step(&g, &vel, 0.4);
        assert!(
            (all - 0.4 / (1.0 / 0.01 + 0.2 / 0.02)).abs() < 1e-15,
            "{all}"
        );
        c[g.idx(0, 0)] = 0.4; // below GRAIN_FACE_FRACTION: no grain face left
        assert_eq!(grain_cfl_time_step(&g, &c, &vel, 0.4), f64::INFINITY);
    }
}
