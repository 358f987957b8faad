//! The `viscous_term` stage: implicit variable-viscosity momentum diffusion,
//!
//! ```text
//! ρ_f (u** − u*) / Δt = [∇·(2η D(u**))]_f,    2D = ∇u + ∇uᵀ,
//! ```
//!
//! for every open face f, u and w together (the cross terms ∂_z(η ∂_x w) and ∂_x(η ∂_z u)
//! couple them as soon as η varies). Stresses live where the MAC grid puts the strains:
//!
//! ```text
//! σ_xx = 2η_c (u_{i+1,k} − u_{i,k})/dx,  σ_zz = 2η_c (w_{i,k+1} − w_{i,k})/dz   (centres)
//! σ_xz = η_n [(u_{i,k} − u_{i,k−1})/dz + (w_{i,k} − w_{i−1,k})/dx]           (corners)
//! ```
//!
//! The x-momentum of face (i, k) is (σ_xx,R − σ_xx,L)/dx + (σ_xz,T − σ_xz,B)/dz and the
//! z-momentum of face (i, k) is (σ_xz,R − σ_xz,L)/dx + (σ_zz,U − σ_zz,D)/dz. Multiplied by the
//! cell area this is minus the gradient of the dissipation Σ_c 2η_c (ε_xx² + ε_zz²) A +
//! Σ_n η_n γ_xz² A: the matrix is symmetric, and positive definite with the mass term, so it
//! is solved by sparse Cholesky whatever the viscosity contrast (10⁶ and more in a μ(I)
//! flow), or by MG-PCG ([`super::multigrid`], u and w faces coarsened separately, CG started
//! from u*). Walls enter through the Navier slip conductance κ of [`super::boundary`] (a
//! diagonal term); at an open top σ_xz = 0 and σ_zz = 0 in the top cell (its top w follows
//! the one below, and is left to the projection).
//!
//! The pattern is fixed when the stage is built (`Viscous::stencil`): every stored
//! off-diagonal is one viscosity times a constant, so an assembly only evaluates those terms
//! and the rows' diagonals (`Viscous::diagonal`: mass, viscous and wall-slip terms), and
//! writes multigrid's finest level in place
//! ([`super::multigrid::Multigrid::factor_values`]).
use super::boundary::{Blocked, Boundaries, Boundary, Slip};
use super::multigrid::Position;
use super::sparse::{LinearSolver, SolveError, SolveInfo, SolverMethod, SolverParams, SpdSolver};
use super::Velocity;
use crate::grid::{Grid2, Location};

const NONE: usize = usize::MAX;

/// Multigrid's coarse-correction factor for the viscous system ([`super::multigrid`]): the
/// mass term is restricted exactly, so less over-correction than the pressure's pays
/// (collapse_dry_small: 13.9 CG iterations at 1.0–1.3, 15.8 at 1.6; at 64 cells per L0 1.4
/// needs 44 against 51 at 1.0).
const OVER_CORRECTION: f64 = 1.3;

/// Parameters of one viscous solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViscousParams {
    /// Time step (s).
    pub dt: f64,
    /// Linear-solver tolerances.
    pub solver: SolverParams,
}

/// The material state the viscous stage needs.
#[derive(Debug, Clone, Copy)]
pub struct ViscousInput<'a> {
    /// η (Pa s) at the nx × nz cell centres.
    pub eta_centre: &'a [f64],
    /// η (Pa s) at the (nx + 1) × (nz + 1) corners, index `k * (nx + 1) + i`.
    pub eta_corner: &'a [f64],
    /// ρ (kg/m³) on the x faces.
    pub rho_u: &'a [f64],
    /// ρ (kg/m³) on the z faces.
    pub rho_w: &'a [f64],
    /// Slip coefficients of the walls.
    pub slip: &'a Slip,
    /// Faces closed by internal walls.
    pub blocked: Option<&'a Blocked>,
}

/// What a viscous solve did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViscousInfo {
    /// The linear solve.
    pub solve: SolveInfo,
}

/// The implicit viscous stage of one grid: its unknown numbering and its factorisation
/// (scratch, reused from step to step).
pub struct Viscous {
    grid: Grid2,
    bc: Boundaries,
    /// Unknown of each x face, NONE for a wall face (or the periodic copy at i = nx).
    u_id: Vec<usize>,
    /// Unknown of each z face, NONE for a wall or open-top face.
    w_id: Vec<usize>,
    n: usize,
    solver: LinearSolver,
    /// The stored values (lower triangle, in the stencil's order) and where each comes from
    /// (all three empty when multigrid takes the values in place).
    values: Vec<f64>,
    terms: Vec<Term>,
    /// (row, column) of each stored value: the blocked faces' rows and columns are zeroed.
    pattern: Vec<(usize, usize)>,
    /// Work: the sources of the terms.
    sources: Vec<f64>,
    /// The terms and (row, column) of multigrid's finest level, both triangles in its order
    /// ([`super::multigrid::Multigrid::pattern`]), filled in place; `None` for the direct
    /// solve (or a pattern with duplicate entries).
    in_place: Option<InPlace>,
}

/// Where a stored value of the matrix comes from: `coef` times entry `src` of the sources
/// [η at the centres | η at the corners | the diagonals of [`Viscous::diagonal`]] (the
/// diagonals with `coef` = 1). Every off-diagonal of the stencil is a power of two times
/// dz/dx, dx/dz or 1 times one viscosity, so `coef · η` gives the bits of the stencil's own
/// products ((−2 η) dz/dx and the like: scaling by two is exact).
#[derive(Debug, Clone, Copy)]
struct Term {
    coef: f64,
    src: u32,
}

/// Multigrid's finest level: each stored value's term and (row, column).
type InPlace = (Vec<Term>, Vec<(usize, usize)>);

/// The values of one assembly: the terms' sources, where the diagonals begin among them,
/// and which unknowns are blocked faces (if any is).
struct Fill<'a> {
    sources: &'a [f64],
    diagonals: u32,
    blocked: Option<&'a [bool]>,
}

impl Fill<'_> {
    /// values_j = base + coef_j · source_j, and 0 for an off-diagonal in a blocked face's row
    /// or column. base −0 keeps each product's bits; +0 turns a −0 into +0, as the sums
    /// from 0 of [`super::multigrid::Multigrid::factor`] do.
    fn values(&self, values: &mut [f64], terms: &[Term], pattern: &[(usize, usize)], base: f64) {
        for (v, t) in values.iter_mut().zip(terms) {
            *v = base + t.coef * self.sources[t.src as usize];
        }
        if let Some(b) = self.blocked {
            for ((v, t), &(r, c)) in values.iter_mut().zip(terms).zip(pattern) {
                if t.src < self.diagonals && (b[r] || b[c]) {
                    *v = 0.0;
                }
            }
        }
    }
}

impl Viscous {
    /// The viscous stage of `grid` with boundaries `bc`, solved by sparse Cholesky.
    pub fn new(grid: &Grid2, bc: &Boundaries) -> Result<Viscous, SolveError> {
        Viscous::with_method(grid, bc, SolverMethod::Cholesky)
    }

    /// The viscous stage of `grid` with boundaries `bc`, solved by `method` (multigrid
    /// coarsens the u and the w faces separately).
    pub fn with_method(
        grid: &Grid2,
        bc: &Boundaries,
        method: SolverMethod,
    ) -> Result<Viscous, SolveError> {
        bc.validate()?;
        let (nx, nz) = (grid.nx, grid.nz);
        let mut n = 0;
        let mut u_id = vec![NONE; grid.len_at(Location::FaceX)];
        for k in 0..nz {
            let range = if bc.periodic_x() { 0..nx } else { 1..nx };
            for i in range {
                u_id[grid.idx_at(Location::FaceX, i, k)] = n;
                n += 1;
            }
            if bc.periodic_x() {
                u_id[grid.idx_at(Location::FaceX, nx, k)] =
                    u_id[grid.idx_at(Location::FaceX, 0, k)];
            }
        }
        let mut w_id = vec![NONE; grid.len_at(Location::FaceZ)];
        for k in 1..nz {
            for i in 0..nx {
                w_id[grid.idx_at(Location::FaceZ, i, k)] = n;
                n += 1;
            }
        }
        if n == 0 {
            return Err(SolveError::Setup(
                "viscous: the grid has no interior face (at least 2 cells per axis)".into(),
            ));
        }
        let mut me = Viscous {
            grid: *grid,
            bc: *bc,
            u_id,
            w_id,
            n,
            // Replaced below once the pattern is known.
            solver: LinearSolver::Cholesky(Box::new(SpdSolver::new("viscous", 1, &[(0, 0)])?)),
            values: Vec::new(),
            terms: Vec::new(),
            pattern: Vec::new(),
            sources: Vec::new(),
            in_place: None,
        };
        let (mut pattern, mut terms) = (Vec::new(), Vec::new());
        me.stencil(|r, c, term| {
            if c <= r {
                pattern.push((r, c));
                terms.push(term);
            }
        });
        let positions = |id: usize| me.position(id);
        let solver = LinearSolver::new(method, "viscous", n, &pattern, positions, OVER_CORRECTION)?;
        me.solver = solver;
        me.values = vec![0.0; terms.len()];
        me.terms = terms;
        me.pattern = pattern;
        me.sources = vec![0.0; grid.len() + (nx + 1) * (nz + 1) + n];
        if let LinearSolver::Multigrid(mg) = &me.solver {
            let mut of = std::collections::HashMap::with_capacity(me.pattern.len());
            let unique = me
                .pattern
                .iter()
                .enumerate()
                .all(|(j, &rc)| of.insert(rc, j).is_none());
            if unique {
                let fine = mg.pattern();
                let terms = fine
                    .iter()
                    .map(|&(r, c)| me.terms[of[&(r.max(c), r.min(c))]])
                    .collect();
                me.in_place = Some((terms, fine));
                // The lower triangle in the stencil's order is then never assembled.
                me.values = Vec::new();
                me.terms = Vec::new();
                me.pattern = Vec::new();
            }
        }
        Ok(me)
    }

    /// Number of unknowns (open faces).
    pub fn unknowns(&self) -> usize {
        self.n
    }

    /// The grid position of unknown `id` < n for multigrid's coarsening: (0, i, k) for the x
    /// face (i, k), (1, i, k) for the z face (i, k).
    pub(crate) fn position(&self, id: usize) -> Position {
        let (loc, f) = self.unknown_face(id).expect("id < n");
        let ni = self.grid.shape(loc).0;
        (u8::from(loc == Location::FaceZ), f % ni, f / ni)
    }

    fn uid(&self, i: isize, k: usize) -> usize {
        let nx = self.grid.nx as isize;
        let i = if self.bc.periodic_x() {
            i.rem_euclid(nx)
        } else if i < 0 || i > nx {
            return NONE;
        } else {
            i
        };
        self.u_id[self.grid.idx_at(Location::FaceX, i as usize, k)]
    }

    fn wid(&self, i: isize, k: usize) -> usize {
        let nx = self.grid.nx as isize;
        let i = if self.bc.periodic_x() {
            i.rem_euclid(nx)
        } else if i < 0 || i >= nx {
            return NONE;
        } else {
            i
        };
        self.w_id[self.grid.idx_at(Location::FaceZ, i as usize, k)]
    }

    /// Whether unknown `id` is a blocked face (never for NONE).
    fn is_blocked(&self, blocked: Option<&Blocked>, id: usize) -> bool {
        match blocked {
            Some(b) if id != NONE => {
                if id < self.n_u() {
                    b.u[self.face_of_u(id)]
                } else {
                    b.w[self.face_of_w(id)]
                }
            }
            _ => false,
        }
    }

    /// Every entry of the matrix, both triangles, row by row in a fixed order (each row's
    /// off-diagonals, then its diagonal): `visit(row, column, term)` for each column that is
    /// an unknown. The pattern only; the values are [`Term`]s of the sources.
    fn stencil(&self, mut visit: impl FnMut(usize, usize, Term)) {
        let g = &self.grid;
        let (nx, nz) = (g.nx, g.nz);
        let (cx, cz) = (g.dz / g.dx, g.dx / g.dz);
        let periodic = self.bc.periodic_x();
        let centres = g.len();
        let diagonals = (centres + (nx + 1) * (nz + 1)) as u32;
        let centre = |i: isize, k: usize, coef: f64| Term {
            coef,
            src: g.idx(i.rem_euclid(nx as isize) as usize, k) as u32,
        };
        let corner = |i: usize, k: usize, coef: f64| Term {
            coef,
            src: (centres + k * (nx + 1) + i) as u32,
        };
        let mut emit = |r: usize, c: usize, t: Term| {
            if c != NONE {
                visit(r, c, t);
            }
        };
        // x momentum.
        for k in 0..nz {
            let range = if periodic { 0..nx } else { 1..nx };
            for i in range {
                let r = self.u_id[g.idx_at(Location::FaceX, i, k)];
                let ii = i as isize;
                emit(r, self.uid(ii + 1, k), centre(ii, k, -2.0 * cx));
                emit(r, self.uid(ii - 1, k), centre(ii - 1, k, -2.0 * cx));
                // Top corner (i, k + 1).
                if k + 1 < nz {
                    let up = self.u_id[g.idx_at(Location::FaceX, i, k + 1)];
                    emit(r, up, corner(i, k + 1, -cz));
                    emit(r, self.wid(ii, k + 1), corner(i, k + 1, -1.0));
                    emit(r, self.wid(ii - 1, k + 1), corner(i, k + 1, 1.0));
                }
                // Bottom corner (i, k).
                if k > 0 {
                    let down = self.u_id[g.idx_at(Location::FaceX, i, k - 1)];
                    emit(r, down, corner(i, k, -cz));
                    emit(r, self.wid(ii, k), corner(i, k, 1.0));
                    emit(r, self.wid(ii - 1, k), corner(i, k, -1.0));
                }
                emit(
                    r,
                    r,
                    Term {
                        coef: 1.0,
                        src: diagonals + r as u32,
                    },
                );
            }
        }
        // z momentum.
        for k in 1..nz {
            for i in 0..nx {
                let r = self.w_id[g.idx_at(Location::FaceZ, i, k)];
                let ii = i as isize;
                let up = self.w_id[g.idx_at(Location::FaceZ, i, k + 1)];
                emit(r, up, centre(ii, k, -2.0 * cz));
                let down = self.w_id[g.idx_at(Location::FaceZ, i, k - 1)];
                emit(r, down, centre(ii, k - 1, -2.0 * cz));
                // Right corner (i + 1, k).
                if i + 1 < nx || periodic {
                    emit(r, self.wid(ii + 1, k), corner(i + 1, k, -cx));
                    emit(r, self.uid(ii + 1, k), corner(i + 1, k, -1.0));
                    emit(r, self.uid_below(ii + 1, k), corner(i + 1, k, 1.0));
                }
                // Left corner (i, k).
                if i > 0 || periodic {
                    emit(r, self.wid(ii - 1, k), corner(i, k, -cx));
                    emit(r, self.uid(ii, k), corner(i, k, 1.0));
                    emit(r, self.uid_below(ii, k), corner(i, k, -1.0));
                }
                emit(
                    r,
                    r,
                    Term {
                        coef: 1.0,
                        src: diagonals + r as u32,
                    },
                );
            }
        }
    }

    /// Each row's diagonal (the mass term ρ_f A/Δt, the viscous terms and the walls' slip
    /// conductances; max(ρ_f A/Δt, 1) on a blocked face) and its right-hand side ρ_f A u*/Δt
    /// plus the moving-wall terms (0 on a blocked face).
    fn diagonal(
        &self,
        dt: f64,
        inp: &ViscousInput,
        star: &Velocity,
        diag: &mut [f64],
        rhs: &mut [f64],
    ) {
        let g = &self.grid;
        let (nx, nz) = (g.nx, g.nz);
        let (dx, dz) = (g.dx, g.dz);
        let area = dx * dz;
        let (cx, cz) = (dz / dx, dx / dz);
        let periodic = self.bc.periodic_x();
        let wrap = |i: isize| i.rem_euclid(nx as isize) as usize;
        let eta_c = |i: isize, k: usize| inp.eta_centre[g.idx(wrap(i), k)];
        let eta_n = |i: usize, k: usize| inp.eta_corner[k * (nx + 1) + i];
        // x momentum.
        for k in 0..nz {
            let range = if periodic { 0..nx } else { 1..nx };
            for i in range {
                let f = g.idx_at(Location::FaceX, i, k);
                let r = self.u_id[f];
                let ii = i as isize;
                let m = inp.rho_u[f] * area / dt;
                let mut d = m;
                let blocked = self.is_blocked(inp.blocked, r);
                rhs[r] = if blocked { 0.0 } else { m * star.u[f] };
                let (el, er) = (eta_c(ii - 1, k), eta_c(ii, k));
                d += 2.0 * (el + er) * cx;
                if k + 1 < nz {
                    d += eta_n(i, k + 1) * cz;
                } else if let Boundary::Wall { velocity } = self.bc.top {
                    let kappa = inp.slip.conductance(eta_n(i, nz), inp.slip.top[i], dz);
                    d += kappa * dx;
                    if !blocked {
                        rhs[r] += kappa * velocity * dx;
                    }
                }
                if k > 0 {
                    d += eta_n(i, k) * cz;
                } else {
                    let kappa = inp.slip.conductance(eta_n(i, 0), inp.slip.bottom[i], dz);
                    d += kappa * dx;
                    if !blocked {
                        rhs[r] += kappa * self.bc.bottom.wall_velocity() * dx;
                    }
                }
                diag[r] = if blocked { m.max(1.0) } else { d };
            }
        }
        // z momentum.
        for k in 1..nz {
            for i in 0..nx {
                let f = g.idx_at(Location::FaceZ, i, k);
                let r = self.w_id[f];
                let m = inp.rho_w[f] * area / dt;
                let mut d = m;
                let blocked = self.is_blocked(inp.blocked, r);
                rhs[r] = if blocked { 0.0 } else { m * star.w[f] };
                let (ed, eu) = (inp.eta_centre[g.idx(i, k - 1)], inp.eta_centre[g.idx(i, k)]);
                d += 2.0 * ed * cz;
                if k + 1 < nz || self.bc.top != Boundary::Open {
                    d += 2.0 * eu * cz;
                }
                if i + 1 < nx || periodic {
                    d += eta_n(i + 1, k) * cx;
                } else {
                    let kappa = inp.slip.conductance(eta_n(nx, k), inp.slip.right[k], dx);
                    d += kappa * dz;
                    if !blocked {
                        rhs[r] += kappa * self.bc.right.wall_velocity() * dz;
                    }
                }
                if i > 0 || periodic {
                    d += eta_n(i, k) * cx;
                } else {
                    let kappa = inp.slip.conductance(eta_n(0, k), inp.slip.left[k], dx);
                    d += kappa * dz;
                    if !blocked {
                        rhs[r] += kappa * self.bc.left.wall_velocity() * dz;
                    }
                }
                diag[r] = if blocked { m.max(1.0) } else { d };
            }
        }
    }

    /// The matrix (into the solver: multigrid's finest level takes its values in place, in
    /// its own order; otherwise `self.values`, the lower triangle in the stencil's order) and
    /// the right-hand side (into `rhs`).
    fn assemble(
        &mut self,
        dt: f64,
        inp: &ViscousInput,
        star: &Velocity,
        rhs: &mut [f64],
    ) -> Result<(), SolveError> {
        let mut sources = std::mem::take(&mut self.sources);
        let (centres, rest) = sources.split_at_mut(inp.eta_centre.len());
        let (corners, diag) = rest.split_at_mut(inp.eta_corner.len());
        centres.copy_from_slice(inp.eta_centre);
        corners.copy_from_slice(inp.eta_corner);
        self.diagonal(dt, inp, star, diag, rhs);
        let blocked: Option<Vec<bool>> = inp.blocked.map(|_| {
            (0..self.n)
                .map(|id| self.is_blocked(inp.blocked, id))
                .collect()
        });
        let fill = Fill {
            sources: &sources,
            diagonals: (inp.eta_centre.len() + inp.eta_corner.len()) as u32,
            blocked: blocked.as_deref(),
        };
        let result = match (&mut self.solver, &self.in_place) {
            (LinearSolver::Multigrid(mg), Some((terms, pattern))) => {
                mg.factor_values(|v| fill.values(v, terms, pattern, 0.0))
            }
            (solver, _) => {
                fill.values(&mut self.values, &self.terms, &self.pattern, -0.0);
                solver.factor(&self.values)
            }
        };
        self.sources = sources;
        result
    }

    /// The unknown of x face (i, k − 1).
    fn uid_below(&self, i: isize, k: usize) -> usize {
        self.uid(i, k - 1)
    }

    /// Number of u unknowns (they come first).
    fn n_u(&self) -> usize {
        let per_row = if self.bc.periodic_x() {
            self.grid.nx
        } else {
            self.grid.nx - 1
        };
        per_row * self.grid.nz
    }

    /// Where unknown `id` (a row of the system, as a [`SolveError`] names it) lives: the x or
    /// z face and its storage index ([`Grid2::idx_at`]); `None` past the last unknown.
    pub fn unknown_face(&self, id: usize) -> Option<(Location, usize)> {
        if id < self.n_u() {
            Some((Location::FaceX, self.face_of_u(id)))
        } else if id < self.n {
            Some((Location::FaceZ, self.face_of_w(id)))
        } else {
            None
        }
    }

    /// The x face of u unknown `id`.
    fn face_of_u(&self, id: usize) -> usize {
        let per_row = self.n_u() / self.grid.nz;
        let (k, j) = (id / per_row, id % per_row);
        let i = if self.bc.periodic_x() { j } else { j + 1 };
        self.grid.idx_at(Location::FaceX, i, k)
    }

    /// The z face of w unknown `id`.
    fn face_of_w(&self, id: usize) -> usize {
        let j = id - self.n_u();
        let (k, i) = (j / self.grid.nx + 1, j % self.grid.nx);
        self.grid.idx_at(Location::FaceZ, i, k)
    }

    /// Solves the viscous stage: `vel` holds u* on entry and u** on return (wall and blocked
    /// faces 0, the open-top w faces unchanged, the periodic copy at i = nx updated).
    pub fn solve(
        &mut self,
        params: &ViscousParams,
        input: &ViscousInput,
        vel: &mut Velocity,
    ) -> Result<ViscousInfo, SolveError> {
        self.solve_from(params, input, vel, None)
    }

    /// [`Viscous::solve`] with multigrid's CG started from `start` instead of u* (the
    /// direct solve ignores it): a re-solve of the same step with slightly different
    /// viscosities ([`super::Fluid::restep`]) starts from the last solve's u**, which is
    /// already close to the answer, and needs fewer iterations to the same residual check.
    pub fn solve_from(
        &mut self,
        params: &ViscousParams,
        input: &ViscousInput,
        vel: &mut Velocity,
        start: Option<&Velocity>,
    ) -> Result<ViscousInfo, SolveError> {
        let g = self.grid;
        if !(params.dt.is_finite() && params.dt > 0.0) {
            return Err(SolveError::Setup(format!(
                "viscous: time step {} s",
                params.dt
            )));
        }
        let mut rhs = vec![0.0; self.n];
        self.assemble(params.dt, input, vel, &mut rhs)?;
        let mut guess = vec![0.0; self.n];
        if matches!(self.solver, LinearSolver::Multigrid(_)) {
            let from = start.unwrap_or(vel);
            for (f, &id) in self.u_id.iter().enumerate() {
                if id != NONE {
                    guess[id] = from.u[f];
                }
            }
            for (f, &id) in self.w_id.iter().enumerate() {
                if id != NONE {
                    guess[id] = from.w[f];
                }
            }
        }
        let solve = self.solver.solve(&mut rhs, Some(&guess), &params.solver)?;
        for (f, &id) in self.u_id.iter().enumerate() {
            vel.u[f] = if id == NONE { 0.0 } else { rhs[id] };
        }
        for (f, &id) in self.w_id.iter().enumerate() {
            if id != NONE {
                vel.w[f] = rhs[id];
            } else if f < g.nx || self.bc.top != Boundary::Open {
                vel.w[f] = 0.0;
            }
        }
        if let Some(b) = input.blocked {
            vel.u.iter_mut().zip(&b.u).for_each(|(v, &x)| {
                if x {
                    *v = 0.0
                }
            });
            vel.w.iter_mut().zip(&b.w).for_each(|(v, &x)| {
                if x {
                    *v = 0.0
                }
            });
        }
        Ok(ViscousInfo { solve })
    }
}

#[cfg(test)]
impl Viscous {
    /// Every matrix entry (row, col, value), both triangles, duplicates not summed, from the
    /// stencil and the sources themselves (not from [`Viscous::assemble`]'s values).
    pub(crate) fn full_matrix(&self, dt: f64, input: &ViscousInput) -> Vec<(usize, usize, f64)> {
        let mut sources = [input.eta_centre, input.eta_corner].concat();
        let start = sources.len();
        sources.resize(start + self.n, 0.0);
        let mut rhs = vec![0.0; self.n];
        let zero = Velocity::zeros(&self.grid);
        self.diagonal(dt, input, &zero, &mut sources[start..], &mut rhs);
        let mut all = Vec::new();
        self.stencil(|r, c, t| {
            let blocked = (t.src as usize) < start
                && (self.is_blocked(input.blocked, r) || self.is_blocked(input.blocked, c));
            let v = if blocked {
                0.0
            } else {
                t.coef * sources[t.src as usize]
            };
            all.push((r, c, v));
        });
        all
    }

    /// A x for the matrix [`Viscous::assemble`] gives multigrid (in place, on its finest
    /// level); `None` for the direct solve.
    pub(crate) fn applied(&mut self, dt: f64, input: &ViscousInput, x: &[f64]) -> Option<Vec<f64>> {
        let mut rhs = vec![0.0; self.n];
        let zero = Velocity::zeros(&self.grid);
        self.assemble(dt, input, &zero, &mut rhs).unwrap();
        let mut y = vec![0.0; self.n];
        match &self.solver {
            LinearSolver::Multigrid(mg) if self.in_place.is_some() => mg.apply(x, &mut y),
            _ => return None,
        }
        Some(y)
    }

    /// The stored values [`Viscous::assemble`] gives the direct solve, with their (row,
    /// column).
    pub(crate) fn assembled(&mut self, dt: f64, input: &ViscousInput) -> Vec<(usize, usize, f64)> {
        assert!(
            self.in_place.is_none(),
            "multigrid takes the values in place"
        );
        let mut rhs = vec![0.0; self.n];
        let zero = Velocity::zeros(&self.grid);
        self.assemble(dt, input, &zero, &mut rhs).unwrap();
        self.pattern
            .iter()
            .zip(&self.values)
            .map(|(&(r, c), &v)| (r, c, v))
            .collect()
    }
}
