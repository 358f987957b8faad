//! Symmetric positive definite sparse systems A x = b, solved by faer's sparse Cholesky
//! factorisation A = L Lᵀ (AMD ordering, supernodal or simplicial as faer chooses).
//!
//! The sparsity pattern is given once ([`SpdSolver::new`]: the symbolic factorisation is
//! computed once and reused); each step brings new values in the same order
//! ([`SpdSolver::factor`]) and right-hand sides ([`SpdSolver::solve`]). Every solve checks its
//! relative residual ‖b − A x‖ / ‖b‖ and improves it by iterative refinement
//! (x += A⁻¹ (b − A x)) up to [`SolverParams::max_refinements`] times; a residual still above
//! [`SolverParams::tolerance`] or a non-finite one is a [`SolveError`], never a silent
//! result. Factorisation and solves run sequentially ([`Par::Seq`]), so results do not depend
//! on the thread count. A step allocates nothing: the values are scattered into the pattern's
//! storage, and the scratch of the factorisation and of the solves is kept.
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::reborrow::Reborrow;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky};
use faer::sparse::{Pair, SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};
use thiserror::Error as ThisError;

use super::multigrid::{Multigrid, Position};

/// Why a linear solve, or the set-up of a solver, failed.
#[derive(Debug, ThisError, Clone, PartialEq)]
pub enum SolveError {
    /// The solver cannot be set up for this problem.
    #[error("solver set-up: {0}")]
    Setup(String),
    /// The matrix is not numerically positive definite.
    #[error("{system}: the matrix is not positive definite ({detail})")]
    NotPositiveDefinite {
        /// Which system.
        system: String,
        /// faer's message.
        detail: String,
    },
    /// The residual stayed above the tolerance.
    #[error("{system}: not converged, relative residual {residual:.3e} > tolerance {tolerance:.1e} after {refinements} refinements")]
    NotConverged {
        /// Which system.
        system: String,
        /// Final relative residual.
        residual: f64,
        /// Requested tolerance.
        tolerance: f64,
        /// Refinement steps done.
        refinements: usize,
    },
    /// The right-hand side or the solution is not finite.
    #[error("{system}: non-finite value in row {row}")]
    NonFinite {
        /// Which system.
        system: String,
        /// First row concerned.
        row: usize,
    },
}

/// Tolerances of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    /// Largest accepted relative residual ‖b − A x‖ / ‖b‖.
    pub tolerance: f64,
    /// Iterative-refinement steps allowed to reach it.
    pub max_refinements: usize,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            tolerance: 1e-9,
            max_refinements: 3,
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveInfo {
    /// Unknowns.
    pub unknowns: usize,
    /// Final relative residual.
    pub residual: f64,
    /// Refinement steps done (the direct solve), conjugate-gradient iterations (multigrid).
    pub refinements: usize,
}

/// A sparse SPD system with a fixed pattern, its symbolic and (after [`SpdSolver::factor`])
/// numeric Cholesky factors.
pub struct SpdSolver {
    name: String,
    n: usize,
    /// The pattern of the lower triangle (column-compressed, rows sorted).
    pattern: SymbolicSparseColMat<usize>,
    /// Row of every value given to `factor`, lower triangle (row ≥ col).
    entry_rows: Vec<usize>,
    /// Where each value given to `factor` goes among the pattern's stored values
    /// (duplicates share a slot and are summed).
    slots: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// The current matrix's values on `pattern` (lower triangle), once `factor` succeeded.
    values: Option<Vec<f64>>,
    /// Its numeric factor.
    factor: Vec<f64>,
    /// Scratch of the numeric factorisation and of the triangular solves.
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    /// Work vectors of `solve`: b, A x and the residual.
    work: [Vec<f64>; 3],
}

impl SpdSolver {
    /// A solver for the n × n system whose lower-triangle entries are `entries` (row ≥ col;
    /// duplicates are summed). `name` names the system in errors.
    pub fn new(name: &str, n: usize, entries: &[(usize, usize)]) -> Result<SpdSolver, SolveError> {
        let setup = |m: String| SolveError::Setup(format!("{name}: {m}"));
        if n == 0 {
            return Err(setup("no unknown".into()));
        }
        check_entries(name, n, entries)?;
        let pairs: Vec<Pair<usize, usize>> = entries
            .iter()
            .map(|&(row, col)| Pair { row, col })
            .collect();
        let (pattern, _) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .map_err(|e| setup(format!("{e:?}")))?;
        let slots = entries
            .iter()
            .map(|&(row, col)| {
                let start = pattern.col_ptr()[col];
                let rows = pattern.row_idx_of_col_raw(col);
                rows.binary_search(&row)
                    .map(|j| start + j)
                    .map_err(|_| setup(format!("entry ({row}, {col}) missing from the pattern")))
            })
            .collect::<Result<Vec<usize>, SolveError>>()?;
        let symbolic = factorize_symbolic_cholesky(
            pattern.rb(),
            Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| setup(format!("{e:?}")))?;
        let par = Par::Seq;
        let factor_mem =
            MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        let solve_mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        Ok(SpdSolver {
            name: name.to_string(),
            n,
            pattern,
            entry_rows: entries.iter().map(|&(r, _)| r).collect(),
            slots,
            symbolic,
            values: None,
            factor: Vec::new(),
            factor_mem,
            solve_mem,
            work: std::array::from_fn(|_| vec![0.0; n]),
        })
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the system has no unknown (never: [`SpdSolver::new`] refuses it).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Factors the matrix whose values are `values`, in the order of the entries given to
    /// [`SpdSolver::new`].
    pub fn factor(&mut self, values: &[f64]) -> Result<(), SolveError> {
        check_values(&self.name, values, &self.entry_rows)?;
        let mut vals = self.values.take().unwrap_or_default();
        vals.clear();
        vals.resize(self.pattern.row_idx().len(), 0.0);
        for (&slot, &v) in self.slots.iter().zip(values) {
            vals[slot] += v;
        }
        let a = SparseColMatRef::new(self.pattern.rb(), &vals);
        self.factor.resize(self.symbolic.len_val(), 0.0);
        self.symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.factor,
                a,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut self.factor_mem),
                Default::default(),
            )
            .map_err(|e| SolveError::NotPositiveDefinite {
                system: self.name.clone(),
                detail: format!("{e:?}"),
            })?;
        self.values = Some(vals);
        Ok(())
    }

    /// y = A x with the symmetric matrix stored as its lower triangle.
    fn apply(pattern: &SymbolicSparseColMat<usize>, vals: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        let col_ptr = pattern.col_ptr();
        let row_idx = pattern.row_idx();
        for col in 0..x.len() {
            let range = col_ptr[col]..col_ptr[col + 1];
            for (&row, &v) in row_idx[range.clone()].iter().zip(&vals[range]) {
                y[row] += v * x[col];
                if row != col {
                    y[col] += v * x[row];
                }
            }
        }
    }

    /// x ← (L Lᵀ)⁻¹ x with the factor held.
    fn solve_raw(&mut self, x: &mut [f64]) {
        LltRef::<'_, usize, f64>::new(&self.symbolic, &self.factor).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, self.n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_mem),
        );
    }

    /// Solves A x = b for the last matrix given to [`SpdSolver::factor`]: `rhs` holds b on
    /// entry and x on return.
    pub fn solve(
        &mut self,
        rhs: &mut [f64],
        params: &SolverParams,
    ) -> Result<SolveInfo, SolveError> {
        if self.values.is_none() {
            return Err(SolveError::Setup(format!(
                "{}: solve before factor",
                self.name
            )));
        }
        if rhs.len() != self.n {
            return Err(SolveError::Setup(format!(
                "{}: right-hand side of {} values for {} unknowns",
                self.name,
                rhs.len(),
                self.n
            )));
        }
        if let Some(row) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite {
                system: self.name.clone(),
                row,
            });
        }
        let mut work = std::mem::take(&mut self.work);
        let result = self.solve_with(rhs, params, &mut work);
        self.work = work;
        result
    }

    fn solve_with(
        &mut self,
        rhs: &mut [f64],
        params: &SolverParams,
        work: &mut [Vec<f64>; 3],
    ) -> Result<SolveInfo, SolveError> {
        let [b, ax, r] = work;
        b.copy_from_slice(rhs);
        let norm_b = norm(b);
        let scale = if norm_b > 0.0 { norm_b } else { 1.0 };
        self.solve_raw(rhs);
        let mut refinements = 0;
        loop {
            let vals = self.values.as_ref().expect("checked in solve");
            Self::apply(&self.pattern, vals, rhs, ax);
            r.iter_mut()
                .zip(b.iter().zip(ax.iter()))
                .for_each(|(r, (b, ax))| *r = b - ax);
            let residual = norm(r) / scale;
            if !residual.is_finite() {
                return Err(self.non_finite(rhs));
            }
            if residual <= params.tolerance {
                return Ok(SolveInfo {
                    unknowns: self.n,
                    residual,
                    refinements,
                });
            }
            if refinements == params.max_refinements {
                return Err(SolveError::NotConverged {
                    system: self.name.clone(),
                    residual,
                    tolerance: params.tolerance,
                    refinements,
                });
            }
            self.solve_raw(r);
            rhs.iter_mut().zip(r.iter()).for_each(|(x, dx)| *x += dx);
            refinements += 1;
        }
    }

    fn non_finite(&self, x: &[f64]) -> SolveError {
        let row = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
        SolveError::NonFinite {
            system: self.name.clone(),
            row,
        }
    }
}

/// Which algorithm solves a system: the direct factorisation ([`SpdSolver`], exact to
/// round-off, O(N^1.5) per step on a 2D grid) or multigrid-preconditioned conjugate
/// gradients ([`Multigrid`], O(N) per step, converged to the tolerance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverMethod {
    /// Sparse Cholesky with iterative refinement (what [`super::Fluid::new`] uses, so cfddem's
    /// results are those of this solver).
    Cholesky,
    /// MG-PCG (the continuum's default).
    #[default]
    Multigrid,
}

/// Below this many unknowns [`SolverMethod::Multigrid`] solves directly: the factorisation
/// of a small system costs less than the CG iterations (the Bagnold ladder of
/// continuum/tests/physics/bagnold.rs, columns of 2 × 16 to 2 × 80 cells at Δt = 1e-2 s, ran 3.0 s
/// with multigrid against 0.65 s direct).
pub const MULTIGRID_MIN_UNKNOWNS: usize = 1000;

/// A system solved by the chosen [`SolverMethod`].
pub enum LinearSolver {
    /// Sparse Cholesky.
    Cholesky(Box<SpdSolver>),
    /// MG-PCG.
    Multigrid(Box<Multigrid>),
}

impl LinearSolver {
    /// The solver of the n × n system with lower-triangle entries `entries`, unknown j at
    /// grid position `positions(j)`, multigrid over-correction `omega` (those two used by
    /// multigrid only: [`Multigrid::new`]; below [`MULTIGRID_MIN_UNKNOWNS`] unknowns it is
    /// the direct solve whatever `method`).
    pub fn new(
        method: SolverMethod,
        name: &str,
        n: usize,
        entries: &[(usize, usize)],
        positions: impl Fn(usize) -> Position,
        omega: f64,
    ) -> Result<LinearSolver, SolveError> {
        Ok(match method {
            SolverMethod::Multigrid if n >= MULTIGRID_MIN_UNKNOWNS => {
                let pos: Vec<Position> = (0..n).map(positions).collect();
                LinearSolver::Multigrid(Box::new(Multigrid::new(name, n, entries, &pos, omega)?))
            }
            _ => LinearSolver::Cholesky(Box::new(SpdSolver::new(name, n, entries)?)),
        })
    }

    /// Takes the matrix values ([`SpdSolver::factor`], [`Multigrid::factor`]).
    pub fn factor(&mut self, values: &[f64]) -> Result<(), SolveError> {
        match self {
            LinearSolver::Cholesky(s) => s.factor(values),
            LinearSolver::Multigrid(s) => s.factor(values),
        }
    }

    /// Solves for the last matrix: `rhs` holds b on entry and x on return; `guess` is the
    /// starting point of multigrid (the direct solve ignores it).
    pub fn solve(
        &mut self,
        rhs: &mut [f64],
        guess: Option<&[f64]>,
        params: &SolverParams,
    ) -> Result<SolveInfo, SolveError> {
        match self {
            LinearSolver::Cholesky(s) => s.solve(rhs, params),
            LinearSolver::Multigrid(s) => s.solve(rhs, guess, params),
        }
    }
}

/// Refuses an entry outside the lower triangle of an n × n matrix.
pub(super) fn check_entries(
    name: &str,
    n: usize,
    entries: &[(usize, usize)],
) -> Result<(), SolveError> {
    match entries.iter().find(|&&(r, c)| r < c || r >= n) {
        Some(&(r, c)) => Err(SolveError::Setup(format!(
            "{name}: entry ({r}, {c}) is not in the lower triangle of {n} × {n}"
        ))),
        None => Ok(()),
    }
}

/// Refuses values that are not one per entry (`entry_rows`: the row of each) or not finite.
pub(super) fn check_values(
    name: &str,
    values: &[f64],
    entry_rows: &[usize],
) -> Result<(), SolveError> {
    if values.len() != entry_rows.len() {
        return Err(SolveError::Setup(format!(
            "{name}: {} values for {} entries",
            values.len(),
            entry_rows.len()
        )));
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(j) => Err(SolveError::NonFinite {
            system: name.to_string(),
            row: entry_rows[j],
        }),
        None => Ok(()),
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1D Laplacian with Dirichlet ends: tridiag(−1, 2, −1).
    fn laplacian(n: usize) -> (Vec<(usize, usize)>, Vec<f64>) {
        let mut e = Vec::new();
        let mut v = Vec::new();
        for i in 0..n {
            e.push((i, i));
            v.push(2.0);
            if i > 0 {
                e.push((i, i - 1));
                v.push(-1.0);
            }
        }
        (e, v)
    }

    #[test]
    fn solves_a_laplacian_to_the_tolerance() {
        let n = 50;
        let (e, v) = laplacian(n);
        let mut s = SpdSolver::new("test", n, &e).unwrap();
        s.factor(&v).unwrap();
        // x_i = i (i + 1 − n − 1)… any x: build b = A x and recover it.
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let mut b = vec![0.0; n];
        SpdSolver::apply(&s.pattern, s.values.as_ref().unwrap(), &x, &mut b);
        let info = s.solve(&mut b, &SolverParams::default()).unwrap();
        assert!(info.residual < 1e-12);
        for (a, b) in x.iter().zip(&b) {
            assert!((a - b).abs() < 1e-10);
        }
    }

    #[test]
    fn duplicates_are_summed() {
        let mut s = SpdSolver::new("dup", 1, &[(0, 0), (0, 0)]).unwrap();
        s.factor(&[1.0, 3.0]).unwrap();
        let mut b = [8.0];
        s.solve(&mut b, &SolverParams::default()).unwrap();
        assert!((b[0] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn failures_are_errors() {
        let (e, mut v) = laplacian(4);
        let mut s = SpdSolver::new("indefinite", 4, &e).unwrap();
        v[0] = -5.0;
        assert!(matches!(
            s.factor(&v),
            Err(SolveError::NotPositiveDefinite { .. })
        ));
        v[0] = f64::NAN;
        assert!(matches!(s.factor(&v), Err(SolveError::NonFinite { .. })));
        assert!(SpdSolver::new("upper", 2, &[(0, 1)]).is_err());
        let (e, v) = laplacian(3);
        let mut s = SpdSolver::new("rhs", 3, &e).unwrap();
        s.factor(&v).unwrap();
        let mut b = [1.0, f64::INFINITY, 0.0];
        assert!(matches!(
            s.solve(&mut b, &SolverParams::default()),
            Err(SolveError::NonFinite { row: 1, .. })
        ));
    }
}
