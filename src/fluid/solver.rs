//! One time step of the fluid: the stages of [`super`] in the order of the equations,
//!
//! ```text
//! u*  = uⁿ − Δt (uⁿ·∇)uⁿ                                   advection
//! u*  += Δt (g + f/ρ_f − ∇pⁿ/ρ_f)                          acceleration
//! ρ_f (u** − u*)/Δt = ∇·(2η D(u**)) − K u**               viscous_term
//! ∇·(Δt/ρ' ∇δp) = ∇·u** − s,  uⁿ⁺¹ = u** − Δt/ρ' ∇δp     projection
//! pⁿ⁺¹ = pⁿ + δp
//! ```
//!
//! with the `properties` (ρ, η, wall slip, sources) given by the caller for this step.
//!
//! K ≥ 0 (kg m⁻³ s⁻¹) is an optional linear drag per face ([`Properties::drag`]), taken
//! implicitly (backward Euler, the Patankar treatment of a sink linear in the unknown): the
//! viscous stage and the projection both see the face density ρ' = ρ_f + K Δt, so a drag that
//! relaxes the flow faster than a step (K Δt/ρ_f ≫ 1, a packed bed) stays bounded and the
//! pressure answers a divergence target through the drag resistance (Darcy) rather than
//! through the fluid's inertia. The drag's other part (K times the velocity it pulls toward)
//! is the caller's to put in the explicit `source`.
use super::advection::{acceleration, advection, cfl_time_step, Forces};
use super::boundary::{Blocked, Boundaries, Slip};
use super::projection::{Partner, Projection, ProjectionInfo, ProjectionInput, ProjectionParams};
use super::sparse::{SolveError, SolverMethod, SolverParams};
use super::viscous::{Viscous, ViscousInfo, ViscousInput, ViscousParams};
use super::{face_densities, Velocity};
use crate::grid::{Grid2, Location};

/// Most advection sub-steps of one step ([`Fluid::sub_cycle_advection`]): a velocity that
/// would need more has run away, and the caller's finiteness checks will say so.
pub const MAX_ADVECTION_SUBSTEPS: usize = 1000;

/// The material properties and sources of one step (the `properties` stage's output).
#[derive(Debug, Clone, Copy)]
pub struct Properties<'a> {
    /// ρ (kg/m³) per cell.
    pub rho: &'a [f64],
    /// η (Pa s) per cell.
    pub eta_centre: &'a [f64],
    /// η (Pa s) per corner, (nx + 1) × (nz + 1).
    pub eta_corner: &'a [f64],
    /// Wall slip coefficients.
    pub slip: &'a Slip,
    /// Gravity (g_x, g_z) (m/s²).
    pub gravity: (f64, f64),
    /// Extra force per unit volume on the x and z faces (N/m³).
    pub source: Option<(&'a [f64], &'a [f64])>,
    /// Divergence target per cell (1/s).
    pub target: Option<&'a [f64]>,
    /// Faces closed by internal walls.
    pub blocked: Option<&'a Blocked>,
    /// Implicit linear drag coefficient K on the x and z faces (kg m⁻³ s⁻¹): the momentum
    /// equation gets −K u at the new time level.
    pub drag: Option<(&'a [f64], &'a [f64])>,
    /// Another phase that answers the pressure increment in the projection (mixture
    /// continuity, [`super::projection`]); `None`: the fluid alone.
    pub partner: Option<Partner<'a>>,
}

impl<'a> Properties<'a> {
    /// Properties without source, divergence target or blocked faces.
    pub fn new(
        rho: &'a [f64],
        eta_centre: &'a [f64],
        eta_corner: &'a [f64],
        slip: &'a Slip,
        gravity: (f64, f64),
    ) -> Properties<'a> {
        Properties {
            rho,
            eta_centre,
            eta_corner,
            slip,
            gravity,
            source: None,
            target: None,
            blocked: None,
            drag: None,
            partner: None,
        }
    }

    /// The explicit forces of the acceleration stage with pressure `p`.
    fn forces(&self, p: &'a [f64], rho_u: &'a [f64], rho_w: &'a [f64]) -> Forces<'a> {
        Forces {
            gravity: self.gravity,
            pressure: p,
            rho_u,
            rho_w,
            source: self.source,
            blocked: self.blocked,
        }
    }
}

/// What a step leaves for the next solves' starting guesses ([`Fluid::restep`],
/// [`Fluid::predict_starts`]).
#[derive(Debug, Clone)]
struct Memory {
    /// Its Δt (s).
    dt: f64,
    /// uⁿ it started from, and its advection of it.
    from: Velocity,
    advected: Velocity,
    /// u* (the viscous stage's input) and u** (its answer).
    star: Velocity,
    solved: Velocity,
    /// The pressure increment δp (Pa).
    dp: Vec<f64>,
}

/// Whether `a` and `b` hold the same bits.
fn bitwise_equal(a: &Velocity, b: &Velocity) -> bool {
    let same = |x: &[f64], y: &[f64]| {
        x.len() == y.len() && x.iter().zip(y).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    same(&a.u, &b.u) && same(&a.w, &b.w)
}

/// Parameters of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepParams {
    /// Time step (s).
    pub dt: f64,
    /// Tolerances of the viscous solve.
    pub viscous: SolverParams,
    /// Tolerances of the projection.
    pub projection: SolverParams,
    /// Whether to advect momentum (off for Stokes flows and steady parallel tests).
    pub advect: bool,
}

/// What a step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// The viscous solve.
    pub viscous: ViscousInfo,
    /// The projection.
    pub projection: ProjectionInfo,
}

/// The fluid state on one grid with its solvers.
pub struct Fluid {
    /// The grid.
    pub grid: Grid2,
    /// Its boundaries.
    pub bc: Boundaries,
    /// Velocity at the current time.
    pub vel: Velocity,
    /// Pressure per cell (Pa) at the current time.
    pub p: Vec<f64>,
    viscous: Viscous,
    projection: Projection,
    /// What the last step leaves for the starting guesses of the next solves.
    last: Option<Box<Memory>>,
    /// Whether a step's solves start from the last step's corrections
    /// ([`Fluid::predict_starts`]).
    predict: bool,
    /// Largest Courant number of one advection sub-step ([`Fluid::sub_cycle_advection`]);
    /// `None`: one advection of the whole step.
    advection_courant: Option<f64>,
}

impl Fluid {
    /// A fluid at rest with p = 0, its systems solved by sparse Cholesky.
    pub fn new(grid: &Grid2, bc: &Boundaries) -> Result<Fluid, SolveError> {
        Fluid::with_method(grid, bc, SolverMethod::Cholesky)
    }

    /// A fluid at rest with p = 0, its viscous and pressure systems solved by `method`.
    pub fn with_method(
        grid: &Grid2,
        bc: &Boundaries,
        method: SolverMethod,
    ) -> Result<Fluid, SolveError> {
        Ok(Fluid {
            grid: *grid,
            bc: *bc,
            vel: Velocity::zeros(grid),
            p: vec![0.0; grid.len()],
            viscous: Viscous::with_method(grid, bc, method)?,
            projection: Projection::with_method(grid, bc, method)?,
            last: None,
            predict: false,
            advection_courant: None,
        })
    }

    /// Sub-cycles the `advection` stage: u* = uⁿ − Δt (uⁿ·∇)uⁿ becomes m explicit sub-steps
    /// of Δt/m, m = ⌈Δt / Δt_C⌉ with Δt_C = `courant` / (max|u|/dx + max|w|/dz) of uⁿ, so
    /// that each stays stable when the caller's step is not limited by every face's
    /// velocity (the continuum's step taken from the grains, the ambient air faster). The
    /// other stages are implicit or incremental and take the whole step. `None` (the
    /// default): one advection of Δt, whatever its Courant number.
    pub fn sub_cycle_advection(&mut self, courant: Option<f64>) {
        self.advection_courant = courant;
    }

    /// Starts the solves of every [`Fluid::step`] (not only [`Fluid::restep`]) from the last
    /// step's corrections instead of from u* and δp = 0 (multigrid only; the direct solve
    /// ignores starting points): the viscous CG from u* + r (u**ₗ − u*ₗ), the projection's
    /// from r δpₗ, r = Δt/Δtₗ. In a flow that changes little from step to step the viscous
    /// correction and the pressure increment are nearly proportional to the step, so these
    /// are closer to the answers than u* and 0; the residual checks are unchanged. Off by
    /// default.
    pub fn predict_starts(&mut self, on: bool) {
        self.predict = on;
    }

    /// The last step's Δt (s), u*, u** and δp, the starting points of the next step's
    /// solves with [`Fluid::predict_starts`] (for a checkpoint); `None` before the first step.
    pub fn corrections(&self) -> Option<(f64, &Velocity, &Velocity, &[f64])> {
        self.last
            .as_deref()
            .map(|m| (m.dt, &m.star, &m.solved, m.dp.as_slice()))
    }

    /// Sets what [`Fluid::corrections`] returned (a resumed run), so that its next step
    /// starts its solves where the uninterrupted run's would.
    pub fn set_corrections(&mut self, dt: f64, star: Velocity, solved: Velocity, dp: Vec<f64>) {
        let none = Velocity {
            u: Vec::new(),
            w: Vec::new(),
        };
        self.last = Some(Box::new(Memory {
            dt,
            from: none.clone(),
            advected: none,
            star,
            solved,
            dp,
        }));
    }

    /// The number of advection sub-steps of a step `dt` ([`Fluid::sub_cycle_advection`]).
    fn advection_substeps(&self, dt: f64) -> usize {
        let Some(courant) = self.advection_courant else {
            return 1;
        };
        let limit = cfl_time_step(&self.grid, &self.vel, courant);
        if limit.is_finite() && limit > 0.0 {
            ((dt / limit).ceil() as usize).clamp(1, MAX_ADVECTION_SUBSTEPS)
        } else {
            1
        }
    }

    /// Where row `row` of the system `system` ("projection" or "viscous", as a [`SolveError`]
    /// names them) lives on the grid: (location, i, k), a cell for the projection, a face for
    /// the viscous stage; `None` for another system or a row past the last unknown.
    pub fn row_location(&self, system: &str, row: usize) -> Option<(Location, usize, usize)> {
        let (loc, idx) = match system {
            "projection" if row < self.grid.len() => (Location::Center, row),
            "viscous" => self.viscous.unknown_face(row)?,
            _ => return None,
        };
        let ni = self.grid.shape(loc).0;
        Some((loc, idx % ni, idx / ni))
    }

    /// Sets p to the pressure that holds the fluid at rest under `props` (the discrete
    /// hydrostatic pressure, with the blocked faces as walls): the projection of Δt g from
    /// rest. The velocity is left unchanged.
    pub fn hydrostatic_pressure(
        &mut self,
        props: &Properties,
        solver: &SolverParams,
    ) -> Result<ProjectionInfo, SolveError> {
        let (rho_u, rho_w) = face_densities(&self.grid, &self.bc, props.rho);
        let zero = vec![0.0; self.grid.len()];
        let mut v = Velocity::zeros(&self.grid);
        let dt = 1.0;
        acceleration(
            &self.grid,
            &self.bc,
            &mut v,
            dt,
            &props.forces(&zero, &rho_u, &rho_w),
        );
        let mut dp = vec![0.0; self.grid.len()];
        let info = self.projection.solve(
            &ProjectionParams {
                dt,
                solver: *solver,
            },
            &ProjectionInput {
                rho_u: &rho_u,
                rho_w: &rho_w,
                target: None,
                blocked: props.blocked,
                partner: None,
            },
            &mut v,
            &mut dp,
        )?;
        self.p = dp;
        Ok(info)
    }

    /// Advances by one step `params.dt` with the properties `props`.
    pub fn step(
        &mut self,
        params: &StepParams,
        props: &Properties,
    ) -> Result<StepInfo, SolveError> {
        self.advance(params, props, false)
    }

    /// [`Fluid::step`] again, for a caller that has put the velocity and pressure back to
    /// those the last step started from and changed the properties a little (the Picard
    /// re-solve of the continuum): multigrid's CG starts from the last step's u** (viscous
    /// stage) and δp (projection) instead of u* and 0. The residual checks are those of
    /// [`Fluid::step`]; the direct solver ignores the starting points, so with it the result
    /// is that of [`Fluid::step`] bit for bit. Without a last step it is [`Fluid::step`].
    pub fn restep(
        &mut self,
        params: &StepParams,
        props: &Properties,
    ) -> Result<StepInfo, SolveError> {
        self.advance(params, props, true)
    }

    /// The stages of one step; `warm`: from the last step's u** and δp ([`Fluid::restep`]).
    fn advance(
        &mut self,
        params: &StepParams,
        props: &Properties,
        warm: bool,
    ) -> Result<StepInfo, SolveError> {
        let dt = params.dt;
        let (rho_u, rho_w) = face_densities(&self.grid, &self.bc, props.rho);
        let last = self.last.take();
        // advection (a re-solve from the same uⁿ and Δt reuses the last step's)
        let same_start = |m: &Memory| m.dt == dt && bitwise_equal(&m.from, &self.vel);
        let mut v = match last.as_deref() {
            Some(m) if warm && params.advect && same_start(m) => m.advected.clone(),
            _ if params.advect => {
                let m = self.advection_substeps(dt);
                let sub = dt / m as f64;
                let mut v = advection(&self.grid, &self.bc, &self.vel, sub);
                for _ in 1..m {
                    v = advection(&self.grid, &self.bc, &v, sub);
                }
                v
            }
            _ => self.vel.clone(),
        };
        let advected = v.clone();
        // acceleration
        acceleration(
            &self.grid,
            &self.bc,
            &mut v,
            dt,
            &props.forces(&self.p, &rho_u, &rho_w),
        );
        // viscous_term, with the implicit drag folded into the face density
        let (rho_u, rho_w) = match props.drag {
            None => (rho_u, rho_w),
            Some((ku, kw)) => {
                let stiffen = |rho: &[f64], k: &[f64], v: &mut [f64]| -> Vec<f64> {
                    rho.iter()
                        .zip(k)
                        .zip(v.iter_mut())
                        .map(|((&r, &k), v)| {
                            let r2 = r + k.max(0.0) * dt;
                            *v *= r / r2;
                            r2
                        })
                        .collect()
                };
                let ru = stiffen(&rho_u, ku, &mut v.u);
                let rw = stiffen(&rho_w, kw, &mut v.w);
                (ru, rw)
            }
        };
        // the starting guesses: the last pass's answers (re-solve), u* + r (u**ₗ − u*ₗ) and
        // r δpₗ (predicted), or u* and 0
        let (vel_start, dp_start) = match last.as_deref() {
            Some(m) if warm => (Some(m.solved.clone()), Some(m.dp.clone())),
            Some(m) if self.predict => {
                let r = dt / m.dt;
                let mut start = v.clone();
                let add = |s: &mut [f64], a: &[f64], b: &[f64]| {
                    s.iter_mut()
                        .zip(a.iter().zip(b))
                        .for_each(|(s, (a, b))| *s += r * (a - b));
                };
                add(&mut start.u, &m.solved.u, &m.star.u);
                add(&mut start.w, &m.solved.w, &m.star.w);
                (Some(start), Some(m.dp.iter().map(|d| r * d).collect()))
            }
            _ => (None, None),
        };
        let star = v.clone();
        let viscous = self.viscous.solve_from(
            &ViscousParams {
                dt,
                solver: params.viscous,
            },
            &ViscousInput {
                eta_centre: props.eta_centre,
                eta_corner: props.eta_corner,
                rho_u: &rho_u,
                rho_w: &rho_w,
                slip: props.slip,
                blocked: props.blocked,
            },
            &mut v,
            vel_start.as_ref(),
        )?;
        let solved = v.clone();
        // projection
        let mut dp = vec![0.0; self.grid.len()];
        let projection = self.projection.solve_from(
            &ProjectionParams {
                dt,
                solver: params.projection,
            },
            &ProjectionInput {
                rho_u: &rho_u,
                rho_w: &rho_w,
                target: props.target,
                blocked: props.blocked,
                partner: props.partner,
            },
            &mut v,
            &mut dp,
            dp_start.as_deref(),
        )?;
        self.p.iter_mut().zip(&dp).for_each(|(p, d)| *p += d);
        let from = std::mem::replace(&mut self.vel, v);
        self.last = Some(Box::new(Memory {
            dt,
            from,
            advected,
            star,
            solved,
            dp,
        }));
        Ok(StepInfo {
            viscous,
            projection,
        })
    }
}
