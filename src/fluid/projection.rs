//! The `projection` stage: variable-density pressure correction with a divergence target,
//!
//! ```text
//! ∇·(Δt/ρ_f ∇δp) = ∇·u** − s,    uⁿ⁺¹ = u** − Δt/ρ_f ∇δp,    pⁿ⁺¹ = pⁿ + δp,
//! ```
//!
//! so that ∇·uⁿ⁺¹ = s in every cell (s = 0: incompressible; CFD-DEM passes its −∂φ/∂t-type
//! target). Discretely, for cell c with faces f to neighbours nb (a_f = Δt A/(ρ_f h_f²),
//! A = dx dz):
//!
//! ```text
//! Σ_f a_f (δp_c − δp_nb) = A (s_c − [∇·u**]_c),
//! ```
//!
//! a symmetric positive definite system: walls and blocked faces carry no flux (a_f = 0), an
//! open side holds δp = 0 on the boundary (ghost δp = −δp_c, hence 2 a_f on the diagonal);
//! without an open side the pressure is defined up to a constant, fixed by adding one
//! diagonal term in cell 0 (exact when Σ_c A (s_c − ∇·u**) = 0, which walls guarantee for
//! s = 0).
//!
//! **Mixture continuity.** With a [`Partner`] (the grains of CFD-DEM) the divergence target
//! is the mixture's, and the partner's flux answers the pressure increment too: per face it
//! moves by −(E Δt/ρ_f + M) ∇δp, M its own mobility (flux per unit gradient), E the fraction
//! of the fluid's change of flux it follows through the drag. The projection then solves
//!
//! ```text
//! ∇·(((1 + E) Δt/ρ_f + M) ∇δp) = ∇·u** − s,    uⁿ⁺¹ = u** − Δt/ρ_f ∇δp,
//! ```
//!
//! so that ∇·(uⁿ⁺¹ − (E Δt/ρ_f + M)∇δp) = s: the fluid alone answers only its share of the
//! target, and the partner is expected to answer the rest over the next step.
use super::boundary::{Blocked, Boundaries, Boundary};
use super::sparse::{LinearSolver, SolveError, SolveInfo, SolverMethod, SolverParams, SpdSolver};
use super::Velocity;
use crate::grid::{Grid2, Location};

/// Multigrid's coarse-correction factor for the pressure Poisson ([`super::multigrid`]):
/// 11.9 CG iterations per solve on collapse_dry_small against 13.9 at 1.6 and 29 at 1.0.
const OVER_CORRECTION: f64 = 1.8;

/// Parameters of one projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionParams {
    /// Time step (s).
    pub dt: f64,
    /// Linear-solver tolerances.
    pub solver: SolverParams,
}

/// What the projection needs besides the velocity.
#[derive(Debug, Clone, Copy)]
pub struct ProjectionInput<'a> {
    /// ρ (kg/m³) on the x faces.
    pub rho_u: &'a [f64],
    /// ρ (kg/m³) on the z faces.
    pub rho_w: &'a [f64],
    /// Divergence target s (1/s) per cell; `None` is 0.
    pub target: Option<&'a [f64]>,
    /// Faces closed by internal walls.
    pub blocked: Option<&'a Blocked>,
    /// The other phase that answers the pressure increment (mixture continuity); `None`:
    /// the fluid alone.
    pub partner: Option<Partner<'a>>,
}

/// How another phase's flux answers a pressure increment on the faces (module doc).
#[derive(Debug, Clone, Copy)]
pub struct Partner<'a> {
    /// Its mobility M on the x and z faces: flux per unit pressure gradient (m² Pa⁻¹ s⁻¹).
    pub mobility: (&'a [f64], &'a [f64]),
    /// The fraction E of the fluid's change of flux it follows, on the x and z faces.
    pub entrained: (&'a [f64], &'a [f64]),
}

impl Partner<'_> {
    /// The conductance factor of face `face` (x faces if `x`) for a fluid face density `rho`
    /// and step `dt`: ((1 + E) Δt/ρ + M)/(Δt/ρ), the fluid's own conductance times it.
    fn factor(&self, x: bool, face: usize, rho: f64, dt: f64) -> f64 {
        let (m, e) = if x {
            (self.mobility.0[face], self.entrained.0[face])
        } else {
            (self.mobility.1[face], self.entrained.1[face])
        };
        1.0 + e + m * rho / dt
    }

    /// The partner's own face densities ρ/(E + M ρ/Δt) (so that [`gradient_step`] with them
    /// and −Δt moves the partner's flux), infinite where it does not answer.
    fn densities(&self, rho_u: &[f64], rho_w: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
        let side = |rho: &[f64], m: &[f64], e: &[f64]| -> Vec<f64> {
            rho.iter()
                .zip(m.iter().zip(e))
                .map(|(&r, (&m, &e))| {
                    let f = e + m * r / dt;
                    if f > 0.0 {
                        r / f
                    } else {
                        f64::INFINITY
                    }
                })
                .collect()
        };
        (
            side(rho_u, self.mobility.0, self.entrained.0),
            side(rho_w, self.mobility.1, self.entrained.1),
        )
    }
}

/// What a projection did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProjectionInfo {
    /// The linear solve.
    pub solve: SolveInfo,
    /// Largest |∇·uⁿ⁺¹ − s| over the cells afterwards (1/s).
    pub max_divergence_error: f64,
}

/// The projection of one grid: its factorisation, reused from step to step.
pub struct Projection {
    grid: Grid2,
    bc: Boundaries,
    solver: LinearSolver,
}

impl Projection {
    /// The projection of `grid` with boundaries `bc`, solved by sparse Cholesky.
    pub fn new(grid: &Grid2, bc: &Boundaries) -> Result<Projection, SolveError> {
        Projection::with_method(grid, bc, SolverMethod::Cholesky)
    }

    /// The projection of `grid` with boundaries `bc`, solved by `method`.
    pub fn with_method(
        grid: &Grid2,
        bc: &Boundaries,
        method: SolverMethod,
    ) -> Result<Projection, SolveError> {
        bc.validate()?;
        let mut pattern = Vec::new();
        let ones_u = vec![1.0; grid.len_at(Location::FaceX)];
        let ones_w = vec![1.0; grid.len_at(Location::FaceZ)];
        let mut me = Projection {
            grid: *grid,
            bc: *bc,
            solver: LinearSolver::Cholesky(Box::new(SpdSolver::new("projection", 1, &[(0, 0)])?)),
        };
        let input = ProjectionInput {
            rho_u: &ones_u,
            rho_w: &ones_w,
            target: None,
            blocked: None,
            partner: None,
        };
        me.assemble(1.0, &input, &mut |r, c, _| pattern.push((r, c)));
        let nx = grid.nx;
        let position = |c: usize| (0, c % nx, c / nx);
        me.solver = LinearSolver::new(
            method,
            "projection",
            grid.len(),
            &pattern,
            position,
            OVER_CORRECTION,
        )?;
        Ok(me)
    }

    /// Visits every face coupling two cells once, as (face conductance a_f, cell a, cell b),
    /// and every open-boundary face as (2 a_f, cell, cell); in a fixed order.
    fn faces(&self, dt: f64, inp: &ProjectionInput, f: &mut dyn FnMut(f64, usize, usize)) {
        let g = &self.grid;
        let (nx, nz) = (g.nx, g.nz);
        let ax = dt * g.dz / g.dx;
        let az = dt * g.dx / g.dz;
        let open = |face: usize, blocked: Option<&Vec<bool>>| !blocked.is_some_and(|b| b[face]);
        for k in 0..nz {
            for i in 0..nx {
                let c = g.idx(i, k);
                // x face on the right of the cell.
                if i + 1 < nx || self.bc.periodic_x() {
                    let face = g.idx_at(Location::FaceX, i + 1, k);
                    let nb = g.idx((i + 1) % nx, k);
                    let a = if open(face, inp.blocked.map(|b| &b.u)) {
                        let r = inp.rho_u[face];
                        ax / r * inp.partner.map_or(1.0, |q| q.factor(true, face, r, dt))
                    } else {
                        0.0
                    };
                    f(a, c, nb);
                }
                // z face above the cell.
                let face = g.idx_at(Location::FaceZ, i, k + 1);
                let a = if open(face, inp.blocked.map(|b| &b.w)) {
                    let r = inp.rho_w[face];
                    az / r * inp.partner.map_or(1.0, |q| q.factor(false, face, r, dt))
                } else {
                    0.0
                };
                if k + 1 < nz {
                    f(a, c, g.idx(i, k + 1));
                } else if self.bc.top == Boundary::Open {
                    f(2.0 * a, c, c);
                }
            }
        }
    }

    /// The matrix entries (row, col, value), lower triangle, in a fixed order.
    fn assemble(&self, dt: f64, inp: &ProjectionInput, emit: &mut dyn FnMut(usize, usize, f64)) {
        let n = self.grid.len();
        let mut diag = vec![0.0; n];
        self.faces(dt, inp, &mut |a, c, nb| {
            if c == nb {
                diag[c] += a;
            } else {
                diag[c] += a;
                diag[nb] += a;
                let (r, col) = if c > nb { (c, nb) } else { (nb, c) };
                emit(r, col, -a);
            }
        });
        if !self.bc.has_open_side() {
            // Pin the constant: one more diagonal term of the size of the others.
            diag[0] += diag.iter().sum::<f64>() / n as f64;
        }
        for (c, d) in diag.into_iter().enumerate() {
            emit(c, c, d);
        }
    }

    /// Projects `vel` (u** on entry, uⁿ⁺¹ on return) and returns δp per cell (Pa) in `dp`.
    pub fn solve(
        &mut self,
        params: &ProjectionParams,
        input: &ProjectionInput,
        vel: &mut Velocity,
        dp: &mut [f64],
    ) -> Result<ProjectionInfo, SolveError> {
        self.solve_from(params, input, vel, dp, None)
    }

    /// [`Projection::solve`] with multigrid's CG started from `start` instead of δp = 0 (the
    /// direct solve ignores it): the re-solve of a step ([`super::Fluid::restep`]) starts
    /// from the last solve's δp.
    pub fn solve_from(
        &mut self,
        params: &ProjectionParams,
        input: &ProjectionInput,
        vel: &mut Velocity,
        dp: &mut [f64],
        start: Option<&[f64]>,
    ) -> Result<ProjectionInfo, SolveError> {
        let g = self.grid;
        let dt = params.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SolveError::Setup(format!("projection: time step {dt} s")));
        }
        if dp.len() != g.len() {
            return Err(SolveError::Setup(format!(
                "projection: {} pressure values for {} cells",
                dp.len(),
                g.len()
            )));
        }
        let mut values = Vec::new();
        self.assemble(dt, input, &mut |_, _, v| values.push(v));
        self.solver.factor(&values)?;
        let area = g.cell_area();
        let target = |c: usize| input.target.map_or(0.0, |s| s[c]);
        for k in 0..g.nz {
            for i in 0..g.nx {
                let c = g.idx(i, k);
                dp[c] = area * (target(c) - vel.divergence(&g, i, k));
            }
        }
        let solve = self.solver.solve(dp, start, &params.solver)?;
        self.correct(dt, input, vel, dp);
        // The residual of the mixture: the fluid's flux plus the partner's answer.
        let mixture = input.partner.map(|q| {
            let (ru, rw) = q.densities(input.rho_u, input.rho_w, dt);
            let mut m = vel.clone();
            gradient_step(&g, &self.bc, -dt, &ru, &rw, input.blocked, dp, &mut m);
            m
        });
        let flux = mixture.as_ref().unwrap_or(vel);
        let mut worst = 0.0_f64;
        for k in 0..g.nz {
            for i in 0..g.nx {
                let e = (flux.divergence(&g, i, k) - target(g.idx(i, k))).abs();
                worst = worst.max(e);
            }
        }
        Ok(ProjectionInfo {
            solve,
            max_divergence_error: worst,
        })
    }

    /// u −= Δt/ρ_f ∇q on every open face, q a cell field that is 0 on an open boundary.
    fn correct(&self, dt: f64, input: &ProjectionInput, vel: &mut Velocity, q: &[f64]) {
        gradient_step(
            &self.grid,
            &self.bc,
            -dt,
            input.rho_u,
            input.rho_w,
            input.blocked,
            q,
            vel,
        );
    }
}

/// u += c/ρ_f ∇q on every open face (walls and blocked faces untouched), with q = 0 on an open
/// boundary (ghost −q). The acceleration stage calls it with c = −Δt and q = pⁿ, the
/// projection with c = −Δt and q = δp.
#[allow(clippy::too_many_arguments)]
pub fn gradient_step(
    g: &Grid2,
    bc: &Boundaries,
    c: f64,
    rho_u: &[f64],
    rho_w: &[f64],
    blocked: Option<&Blocked>,
    q: &[f64],
    vel: &mut Velocity,
) {
    let (nx, nz) = (g.nx, g.nz);
    let periodic = bc.periodic_x();
    for k in 0..nz {
        for i in 0..=nx {
            let f = g.idx_at(Location::FaceX, i, k);
            if blocked.is_some_and(|b| b.u[f]) {
                continue;
            }
            let grad = if i > 0 && i < nx {
                (q[g.idx(i, k)] - q[g.idx(i - 1, k)]) / g.dx
            } else if periodic {
                (q[g.idx(0, k)] - q[g.idx(nx - 1, k)]) / g.dx
            } else {
                continue;
            };
            vel.u[f] += c * grad / rho_u[f];
        }
    }
    for k in 1..=nz {
        for i in 0..nx {
            let f = g.idx_at(Location::FaceZ, i, k);
            if blocked.is_some_and(|b| b.w[f]) {
                continue;
            }
            let grad = if k < nz {
                (q[g.idx(i, k)] - q[g.idx(i, k - 1)]) / g.dz
            } else if bc.top == Boundary::Open {
                -2.0 * q[g.idx(i, nz - 1)] / g.dz
            } else {
                continue;
            };
            vel.w[f] += c * grad / rho_w[f];
        }
    }
}
