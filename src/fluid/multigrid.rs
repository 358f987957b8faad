//! Symmetric positive definite systems A x = b on a structured grid, solved by conjugate
//! gradients preconditioned with one multigrid V-cycle (MG-PCG): an O(N) alternative to the
//! sparse Cholesky factorisation of [`super::sparse`] for the pressure and viscous systems.
//!
//! # Hierarchy
//!
//! Every unknown carries a grid position (group g, i, k): a cell (g = 0) for the pressure, an
//! x face (g = 0) or a z face (g = 1) for the viscous system, so u and w are coarsened
//! separately. The unknowns of one group whose positions agree after halving, (g, ⌊i/2⌋,
//! ⌊k/2⌋), form one coarse unknown (an aggregate of up to 2 × 2). With P the piecewise-constant
//! prolongation (P_fa = 1 if fine unknown f lies in aggregate a), the coarse operator is
//! Galerkin's,
//!
//! ```text
//! A_c = Pᵀ A P,        (A_c)_ab = Σ_{f ∈ a} Σ_{g ∈ b} A_fg,
//! ```
//!
//! which keeps every coefficient jump of A (a density ratio of 1250 : 1 across the interface
//! in the pressure, a viscosity contrast of 10⁹ between capped grains and air in the viscous
//! system) in the coarse levels, is symmetric positive definite whenever A is, and costs one
//! pass over A's values per level: the coarse patterns are computed once, each fine value
//! knows the coarse slot it is added to. Coarsening stops at [`COARSEST`] unknowns (or when a
//! level no longer shrinks), where the system is factored densely (Cholesky).
//!
//! # Cycle
//!
//! A V-cycle with one Gauss–Seidel sweep before (forward) and one after (backward) the
//! coarse correction, x += ω P x_c. The piecewise-constant Galerkin operator of a Laplacian is
//! about half the rediscretised one, so the coarse correction is too small by about that
//! factor; an over-correction ω > 1 (Braess' remedy for aggregation multigrid) restores most
//! of the convergence rate. The caller chooses ω: it is a property of the operator (the
//! pressure Poisson converges fastest near 1.8, the viscous system, whose mass term ρ/Δt is
//! restricted exactly by Pᵀ · P, near 1.3: docs/benchmarks.md). Pre- and post-sweeps are each other's
//! transposes, so the cycle is a symmetric positive definite preconditioner M⁻¹ and CG
//! applies.
//!
//! # Rigid modes and the K-cycle ([`Multigrid::with_rigid_modes`], vector systems)
//!
//! Piecewise-constant coarse spaces do not hold the rotations of the near-rigid blocks of
//! ∇·(2ηD) (capped grains: η/ρ ≈ 7 m²/s), so the V-cycle's CG iterations on the viscous system
//! grow with the grid (about ∝ h^-0.8). The alternative keeps u and w of 2 × 2 grid nodes in
//! one aggregate with three coarse unknowns, P restricted to the aggregate being the
//! orthonormalised (Gram–Schmidt) translations and rotation u = −z, w = x, the coarse near-null
//! space their coefficients R (the tentative prolongation of smoothed aggregation, Vaněk,
//! Mandel & Brezina 1996, unsmoothed), and replaces the V-cycle's coarse correction by a
//! K-cycle (Notay & Vassilevski 2008): on each coarse level one flexible-CG iteration
//! preconditioned by the cycle below, a second if the first leaves more than a quarter of the
//! residual; the outer CG is then flexible (Polak–Ribière β). Coarse matrices are Pᵀ A P by
//! two sparse products on patterns computed once. Measured (docs/benchmarks.md): iterations
//! nearly flat, but each costs more than the V-cycle saves, so the continuum keeps
//! [`Multigrid::new`].
//!
//! # Solve and check
//!
//! CG on A x = b from a starting guess given by the caller (u* for the viscous stage), preconditioned by one V-cycle per
//! iteration, until the relative residual ‖b − A x‖/‖b‖ is at most the tolerance; the
//! residual is then recomputed from A x itself (not the CG recurrence) and the iteration goes
//! on if the recomputed one is above it. A solve that does not reach the tolerance in
//! [`MAX_ITERATIONS`] iterations, breaks down (r·M⁻¹r or p·A p not positive: round-off
//! reached before the tolerance), or meets a non-finite value, is a [`SolveError`]. Everything
//! runs sequentially in a fixed order: the result does not depend on the thread count.
use super::sparse::{check_entries, check_values, SolveError, SolveInfo, SolverParams};

/// Coarsening stops at or below this many unknowns (dense Cholesky there).
pub const COARSEST: usize = 48;

/// Most CG iterations of one solve.
pub const MAX_ITERATIONS: usize = 500;

/// Grid position of an unknown: (group, i, k).
pub type Position = (u8, usize, usize);

/// One level: its matrix (compressed rows, both triangles) and the way to the next coarser.
///
/// Invariant (set by [`Level::from_pairs`], which the unchecked kernels rely on): `row_ptr`
/// holds n + 1 non-decreasing offsets ending at `col.len()` = `val.len()`, every column is
/// below n, `diag[r]` lies in row r, and `b`, `x`, `lower`, `inv_diag` hold n values.
struct Level {
    n: usize,
    row_ptr: Vec<usize>,
    /// Column of each stored value (u32: half the index traffic of usize).
    col: Vec<u32>,
    val: Vec<f64>,
    /// Index in `val` of each row's diagonal.
    diag: Vec<usize>,
    /// 1 / diagonal (set by `factor`).
    inv_diag: Vec<f64>,
    /// Aggregate (row of the next level) of each row; empty on the coarsest level.
    agg: Vec<usize>,
    /// Slot of each stored value in the next level's `val`.
    galerkin: Vec<usize>,
    /// Work: right-hand side and solution.
    b: Vec<f64>,
    x: Vec<f64>,
    /// Work: the numerators b_r − Σ_{c<r} a_rc x_c of the last [`Level::sweep_from_zero`].
    lower: Vec<f64>,
    /// The rigid-mode prolongation to the next level ([`Multigrid::with_rigid_modes`]);
    /// `None`: the piecewise-constant one of `agg` and `galerkin`.
    rigid: Option<Box<Rigid>>,
    /// Work of the K-cycle on this level (4 n values).
    kwork: Vec<f64>,
}

impl Level {
    /// A level with the pattern `pairs` (row, col), sorted and unique.
    fn from_pairs(n: usize, pairs: &[(usize, usize)]) -> Result<Level, String> {
        if let Some(&(r, c)) = pairs.iter().find(|&&(r, c)| r >= n || c >= n) {
            return Err(format!("entry ({r}, {c}) outside {n} unknowns"));
        }
        let mut row_ptr = vec![0; n + 1];
        for &(r, _) in pairs {
            row_ptr[r + 1] += 1;
        }
        for r in 0..n {
            row_ptr[r + 1] += row_ptr[r];
        }
        let col: Vec<u32> = pairs.iter().map(|&(_, c)| c as u32).collect();
        let mut diag = Vec::with_capacity(n);
        for r in 0..n {
            let cols = &col[row_ptr[r]..row_ptr[r + 1]];
            let j = cols
                .binary_search(&(r as u32))
                .map_err(|_| format!("row {r} has no diagonal entry"))?;
            diag.push(row_ptr[r] + j);
        }
        Ok(Level {
            n,
            val: vec![0.0; col.len()],
            row_ptr,
            col,
            diag,
            inv_diag: vec![0.0; n],
            agg: Vec::new(),
            galerkin: Vec::new(),
            b: vec![0.0; n],
            x: vec![0.0; n],
            lower: vec![0.0; n],
            rigid: None,
            kwork: Vec::new(),
        })
    }

    /// The matrix, for products.
    fn mat(&self) -> CsrRef<'_> {
        CsrRef {
            ptr: &self.row_ptr,
            col: &self.col,
            val: &self.val,
        }
    }

    /// The slot of (r, c) in `val`.
    fn slot(&self, r: usize, c: usize) -> Option<usize> {
        let range = self.row_ptr[r]..self.row_ptr[r + 1];
        self.col[range.clone()]
            .binary_search(&(c as u32))
            .ok()
            .map(|j| range.start + j)
    }

    /// y = A x: each y_r the sum of its row's products in column order, from −0 like
    /// `Iterator::sum` (whose bits it reproduces), [`ROWS`] rows at a time.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.product::<false>(x, y);
    }

    /// y = A x as [`Level::apply`], returning xᵀ y summed in row order from −0 (the bits of
    /// `dot(x, y)` afterwards, without the second pass).
    fn apply_dot(&self, x: &[f64], y: &mut [f64]) -> f64 {
        self.product::<true>(x, y)
    }

    /// y = A x, and xᵀ y if `DOT` (else −0).
    #[inline(always)]
    fn product<const DOT: bool>(&self, x: &[f64], y: &mut [f64]) -> f64 {
        let n = self.n;
        assert!(x.len() == n && y.len() == n, "vectors of {n} values");
        let (m, p) = (self.mat(), &self.row_ptr[..=n]);
        let mut xy = -0.0;
        let mut r = 0;
        let mut store = |r: usize, acc: &[f64]| {
            for (i, &a) in acc.iter().enumerate() {
                y[r + i] = a;
                if DOT {
                    xy += x[r + i] * a;
                }
            }
        };
        while r + ROWS <= n {
            let s = std::array::from_fn(|i| p[r + i]);
            let e = std::array::from_fn(|i| p[r + i + 1]);
            // SAFETY: row ranges of `self.mat()`, x.len() = n (asserted).
            let acc = unsafe { m.chains::<ROWS, false>(s, e, x, [-0.0; ROWS]) };
            store(r, &acc);
            r += ROWS;
        }
        for r in r..n {
            // SAFETY: as above.
            let acc = unsafe { m.chains::<1, false>([p[r]], [p[r + 1]], x, [-0.0]) };
            store(r, &acc);
        }
        xy
    }

    /// What the sweeps read and write, borrowed apart: the matrix, b, the diagonal's slots,
    /// 1/diagonal, x and the lower-triangle numerators, each of the level's n rows.
    #[allow(clippy::type_complexity)]
    fn sweep_parts(&mut self) -> (CsrRef<'_>, &[f64], &[usize], &[f64], &mut [f64], &mut [f64]) {
        let n = self.n;
        (
            CsrRef {
                ptr: &self.row_ptr[..=n],
                col: &self.col,
                val: &self.val,
            },
            &self.b[..n],
            &self.diag[..n],
            &self.inv_diag[..n],
            &mut self.x[..n],
            &mut self.lower[..n],
        )
    }

    /// The forward Gauss–Seidel sweep from x = 0, which every cycle starts with: the
    /// columns right of the diagonal (and the diagonal) still multiply zeros, so only the
    /// strict lower triangle is visited, x_r = (b_r − Σ_{c<r} a_rc x_c)/a_rr, the sum in
    /// column order (that of a full Gauss–Seidel relaxation without its exact zero terms: the
    /// same bits at about half the work). The numerators b_r − Σ_{c<r} a_rc x_c are kept in
    /// `lower` for [`Level::restrict_residual`]. The newest value x_{r−1}, the last lower
    /// term of row r on a grid, is taken from a register instead of reloaded from its store,
    /// which is on the sweep's critical path.
    fn sweep_from_zero(&mut self) {
        let (n, (m, b, diag, inv, x, lower)) = (self.n, self.sweep_parts());
        let mut newest = 0.0;
        for r in 0..n {
            let (s, d) = (m.ptr[r], diag[r]);
            let last = if d > s && m.col[d - 1] as usize + 1 == r {
                d - 1
            } else {
                d
            };
            // SAFETY: s ≤ last ≤ d lie in row r of `self.mat()`, x.len() = n.
            let mut acc = unsafe { m.chains::<1, true>([s], [last], x, [b[r]])[0] };
            if last < d {
                acc -= m.val[last] * newest;
            }
            lower[r] = acc;
            newest = acc * inv[r];
            x[r] = newest;
        }
    }

    /// One backward Gauss–Seidel sweep (rows in reverse), x_r += (b_r − Σ_c a_rc x_c)/a_rr
    /// with the sum in column order. The terms up to the diagonal multiply values the sweep
    /// has not reached, so only the part from column r + 1 on waits for the newest value
    /// x_{r+1}, which (as in [`Level::sweep_from_zero`]) comes from a register.
    fn sweep_backward(&mut self) {
        let (n, (m, b, diag, inv, x, _)) = (self.n, self.sweep_parts());
        let mut newest = 0.0;
        for r in (0..n).rev() {
            let (s, d, e) = (m.ptr[r], diag[r], m.ptr[r + 1]);
            // SAFETY: s ≤ d < e lie in row r of `self.mat()`, x.len() = n.
            let mut acc = unsafe { m.chains::<1, true>([s], [d + 1], x, [b[r]])[0] };
            let mut j = d + 1;
            if j < e && m.col[j] as usize == r + 1 {
                acc -= m.val[j] * newest;
                j += 1;
            }
            // SAFETY: j ≤ e, as above.
            acc = unsafe { m.chains::<1, true>([j], [e], x, [acc])[0] };
            newest = x[r] + acc * inv[r];
            x[r] = newest;
        }
    }

    /// The restriction of the residual, Pᵀ (b − A x), into `coarse_b`, right after
    /// [`Level::sweep_from_zero`]: row r's residual b_r − Σ_c a_rc x_c in column order
    /// begins with the sweep's numerator (`lower`: the terms c < r on the same x), so only the
    /// diagonal and upper terms are added, [`ROWS`] rows at a time. The sums into each
    /// aggregate are made in row order from 0 (a run of rows of one aggregate in a register).
    fn restrict_residual(&self, coarse_b: &mut [f64]) {
        let n = self.n;
        coarse_b.iter_mut().for_each(|b| *b = 0.0);
        let (m, x) = (self.mat(), &self.x[..n]);
        let (diag, lower, agg) = (&self.diag[..n], &self.lower[..n], &self.agg[..n]);
        // The aggregate being summed and its partial sum.
        let (mut open, mut sum) = (agg[0], coarse_b[agg[0]]);
        let mut add = |r: usize, acc: &[f64]| {
            for (i, &a) in acc.iter().enumerate() {
                let g = agg[r + i];
                if g != open {
                    coarse_b[open] = sum;
                    (open, sum) = (g, coarse_b[g]);
                }
                sum += a;
            }
        };
        let mut r = 0;
        while r + ROWS <= n {
            let s = std::array::from_fn(|i| diag[r + i]);
            let e = std::array::from_fn(|i| m.ptr[r + i + 1]);
            let a0 = std::array::from_fn(|i| lower[r + i]);
            // SAFETY: from each diagonal to its row's end in `self.mat()`, x.len() = n.
            let acc = unsafe { m.chains::<ROWS, true>(s, e, x, a0) };
            add(r, &acc);
            r += ROWS;
        }
        for r in r..n {
            // SAFETY: as above.
            let acc = unsafe { m.chains::<1, true>([diag[r]], [m.ptr[r + 1]], x, [lower[r]]) };
            add(r, &acc);
        }
        coarse_b[open] = sum;
    }
}

/// Rows the row-independent kernels ([`Level::apply`], [`Level::restrict_residual`]) sum at
/// once: each row's sum is one chain of dependent additions (4 cycles each), interleaved
/// with the other rows' so that the chains overlap (docs/benchmarks.md, "The V-cycle's
/// latency").
const ROWS: usize = 4;

/// A borrowed matrix in compressed rows.
#[derive(Clone, Copy)]
struct CsrRef<'a> {
    ptr: &'a [usize],
    col: &'a [u32],
    val: &'a [f64],
}

impl CsrRef<'_> {
    /// The R sums acc_i ∓ Σ_{j ∈ s_i..e_i} val_j x_{col_j} (`SUB`: subtracted), each in its
    /// own order j = s_i, s_i + 1, … (the bits of the plain loop), interleaved term by term
    /// so that the rows' chains of dependent additions overlap.
    ///
    /// # Safety
    /// s_i ≤ e_i ≤ `val.len()` = `col.len()`, and every column in those ranges is below
    /// `x.len()`.
    #[inline(always)]
    unsafe fn chains<const R: usize, const SUB: bool>(
        &self,
        s: [usize; R],
        e: [usize; R],
        x: &[f64],
        mut acc: [f64; R],
    ) -> [f64; R] {
        let term = |j: usize| {
            debug_assert!(j < self.val.len() && j < self.col.len());
            // SAFETY: j < val.len() = col.len() (the caller's ranges).
            let (c, v) = unsafe {
                (
                    *self.col.get_unchecked(j) as usize,
                    *self.val.get_unchecked(j),
                )
            };
            debug_assert!(c < x.len());
            // SAFETY: the caller's columns are below x.len().
            v * unsafe { *x.get_unchecked(c) }
        };
        let add = |a: f64, t: f64| if SUB { a - t } else { a + t };
        let mut len = usize::MAX;
        for i in 0..R {
            debug_assert!(s[i] <= e[i]);
            len = len.min(e[i] - s[i]);
        }
        for j in 0..len {
            for i in 0..R {
                acc[i] = add(acc[i], term(s[i] + j));
            }
        }
        for i in 0..R {
            for j in s[i] + len..e[i] {
                acc[i] = add(acc[i], term(j));
            }
        }
        acc
    }
}

/// A matrix in compressed rows.
#[derive(Clone, Default)]
struct Csr {
    ptr: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl Csr {
    /// The matrix whose rows hold the columns `rows` (each sorted, unique), values 0.
    fn from_rows(rows: &[Vec<u32>]) -> Csr {
        let mut ptr = Vec::with_capacity(rows.len() + 1);
        ptr.push(0);
        let mut col = Vec::new();
        for r in rows {
            col.extend_from_slice(r);
            ptr.push(col.len());
        }
        Csr {
            val: vec![0.0; col.len()],
            ptr,
            col,
        }
    }

    fn rows(&self) -> usize {
        self.ptr.len() - 1
    }

    fn as_ref(&self) -> CsrRef<'_> {
        CsrRef {
            ptr: &self.ptr,
            col: &self.col,
            val: &self.val,
        }
    }

    /// The pattern of the product a b (b with `ncols` columns).
    fn product_pattern(a: CsrRef, b: CsrRef, ncols: usize) -> Csr {
        let mut seen = vec![usize::MAX; ncols];
        let mut rows = Vec::with_capacity(a.ptr.len() - 1);
        for r in 0..a.ptr.len() - 1 {
            let mut row = Vec::new();
            for &k in &a.col[a.ptr[r]..a.ptr[r + 1]] {
                for &c in &b.col[b.ptr[k as usize]..b.ptr[k as usize + 1]] {
                    if seen[c as usize] != r {
                        seen[c as usize] = r;
                        row.push(c);
                    }
                }
            }
            row.sort_unstable();
            rows.push(row);
        }
        Csr::from_rows(&rows)
    }

    /// The transpose's pattern (`ncols` rows) and the slot in it of each value.
    fn transpose_pattern(&self, ncols: usize) -> (Csr, Vec<usize>) {
        let mut rows = vec![Vec::new(); ncols];
        for r in 0..self.rows() {
            for &c in &self.col[self.ptr[r]..self.ptr[r + 1]] {
                rows[c as usize].push(r as u32);
            }
        }
        let t = Csr::from_rows(&rows);
        let mut next = t.ptr[..ncols].to_vec();
        // Rows in order: the values in the order of `col`.
        let map = self
            .col
            .iter()
            .map(|&c| {
                next[c as usize] += 1;
                next[c as usize] - 1
            })
            .collect();
        (t, map)
    }
}

/// c = a b on c's pattern (`c_ptr`, `c_col`: every column of the product present); `slot`:
/// work as long as b is wide.
fn product_values(
    a: CsrRef,
    b: CsrRef,
    c_ptr: &[usize],
    c_col: &[u32],
    c_val: &mut [f64],
    slot: &mut [usize],
) {
    for r in 0..c_ptr.len() - 1 {
        for j in c_ptr[r]..c_ptr[r + 1] {
            slot[c_col[j] as usize] = j;
            c_val[j] = 0.0;
        }
        for j in a.ptr[r]..a.ptr[r + 1] {
            let (k, va) = (a.col[j] as usize, a.val[j]);
            for q in b.ptr[k]..b.ptr[k + 1] {
                c_val[slot[b.col[q] as usize]] += va * b.val[q];
            }
        }
    }
}

/// Side of the square of grid nodes that forms one aggregate of a vector system.
const RIGID_AGGREGATE: usize = 2;

/// The prolongation P of a vector system's level to the next (see
/// [`Multigrid::with_rigid_modes`]): on each aggregate the orthonormal basis of the rigid
/// motions restricted to it (fixed), so A_c = Pᵀ A P is recomputed with A.
struct Rigid {
    p: Csr,
    /// Pᵀ (fixed, like P).
    pt: Csr,
    /// A P.
    ap: Csr,
    /// Slot of the transposed entry of each value of the coarse matrix.
    coarse_t: Vec<usize>,
    /// Work: the fine residual; column slots.
    r: Vec<f64>,
    slot: Vec<usize>,
}

impl Rigid {
    /// The coarse matrix Pᵀ A P of `fine`'s matrix into `coarse`, symmetrised (the two
    /// triangles are summed in different orders).
    fn galerkin(&mut self, fine: &Level, coarse: &mut Level) {
        let ap = &mut self.ap;
        product_values(
            fine.mat(),
            self.p.as_ref(),
            &ap.ptr,
            &ap.col,
            &mut ap.val,
            &mut self.slot,
        );
        product_values(
            self.pt.as_ref(),
            ap.as_ref(),
            &coarse.row_ptr,
            &coarse.col,
            &mut coarse.val,
            &mut self.slot,
        );
        for (j, &t) in self.coarse_t.iter().enumerate() {
            if t > j {
                let mean = 0.5 * (coarse.val[j] + coarse.val[t]);
                coarse.val[j] = mean;
                coarse.val[t] = mean;
            }
        }
    }
}

/// The tentative prolongation of a level whose rows are grouped into `na` aggregates
/// (`agg[row]`), for the near-null space `b` (one row of `m` values per row): on each
/// aggregate B_a = Q_a R_a (modified Gram–Schmidt, twice; a column dependent on the previous
/// ones to 1e-10 is dropped), P₀ = Q_a there, the coarse near-null space R_a. Returns P₀, the
/// coarse near-null space and the aggregate of each coarse row.
fn tentative(agg: &[usize], na: usize, b: &[f64], m: usize) -> (Csr, Vec<f64>, Vec<usize>) {
    let mut members = vec![Vec::new(); na];
    for (r, &a) in agg.iter().enumerate() {
        members[a].push(r);
    }
    let mut rows = vec![Vec::new(); agg.len()];
    let mut vals = vec![Vec::new(); agg.len()];
    let (mut coarse_b, mut coarse_agg) = (Vec::new(), Vec::new());
    for (a, rs) in members.iter().enumerate() {
        let mut q: Vec<Vec<f64>> = Vec::new();
        for j in 0..m {
            let bj: Vec<f64> = rs.iter().map(|&r| b[r * m + j]).collect();
            let size = bj.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mut v = bj;
            for _ in 0..2 {
                for ql in &q {
                    let d: f64 = ql.iter().zip(&v).map(|(x, y)| x * y).sum();
                    v.iter_mut().zip(ql).for_each(|(x, y)| *x -= d * y);
                }
            }
            let norm = v.iter().map(|v| v * v).sum::<f64>().sqrt();
            if size > 0.0 && norm > 1e-10 * size {
                v.iter_mut().for_each(|x| *x /= norm);
                q.push(v);
            }
        }
        for ql in &q {
            let c = coarse_agg.len() as u32;
            coarse_agg.push(a);
            for (li, &r) in rs.iter().enumerate() {
                rows[r].push(c);
                vals[r].push(ql[li]);
            }
            for j in 0..m {
                coarse_b.push(
                    rs.iter()
                        .enumerate()
                        .map(|(li, &r)| ql[li] * b[r * m + j])
                        .sum(),
                );
            }
        }
    }
    let mut p0 = Csr::from_rows(&rows);
    p0.val = vals.concat();
    (p0, coarse_b, coarse_agg)
}

/// The levels of a vector system (u faces in group 0, w faces in group 1, on a grid of square
/// cells): aggregates of [`RIGID_AGGREGATE`]² grid nodes (a node: the cell a face is the left
/// or bottom face of; on coarse levels, an aggregate), each carrying the two translations and
/// the rotation u = −z, w = x (the motions of a rigid block, which cost ∇·(2ηD) nothing and
/// which piecewise-constant coarse spaces miss in the capped, near-rigid grains).
fn rigid_hierarchy(levels: &mut Vec<Level>, positions: &[Position]) -> Result<(), String> {
    const M: usize = 3;
    let mut b: Vec<f64> = positions
        .iter()
        .flat_map(|&(g, i, k)| {
            if g == 0 {
                [1.0, 0.0, -(k as f64 + 0.5)]
            } else {
                [0.0, 1.0, i as f64 + 0.5]
            }
        })
        .collect();
    let mut node: Vec<(usize, usize)> = positions.iter().map(|&(_, i, k)| (i, k)).collect();
    while levels.last().unwrap().n > COARSEST {
        let lv = levels.last_mut().unwrap();
        let mut agg = Vec::with_capacity(lv.n);
        let mut coarse_node: Vec<(usize, usize)> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for &(i, k) in &node {
            let key = (i / RIGID_AGGREGATE, k / RIGID_AGGREGATE);
            let a = *index.entry(key).or_insert_with(|| {
                coarse_node.push(key);
                coarse_node.len() - 1
            });
            agg.push(a);
        }
        let (p, coarse_b, coarse_agg) = tentative(&agg, coarse_node.len(), &b, M);
        let nc = coarse_agg.len();
        if 4 * nc > 3 * lv.n {
            break;
        }
        let (mut pt, pt_map) = p.transpose_pattern(nc);
        for (&t, &v) in pt_map.iter().zip(&p.val) {
            pt.val[t] = v;
        }
        let ap = Csr::product_pattern(lv.mat(), p.as_ref(), nc);
        let ac = Csr::product_pattern(pt.as_ref(), ap.as_ref(), nc);
        let pairs: Vec<(usize, usize)> = (0..nc)
            .flat_map(|r| {
                ac.col[ac.ptr[r]..ac.ptr[r + 1]]
                    .iter()
                    .map(move |&c| (r, c as usize))
            })
            .collect();
        let coarse = Level::from_pairs(nc, &pairs)?;
        let coarse_t = pairs
            .iter()
            .map(|&(r, c)| coarse.slot(c, r).expect("Pᵀ A P is symmetric"))
            .collect();
        lv.rigid = Some(Box::new(Rigid {
            p,
            pt,
            ap,
            coarse_t,
            r: vec![0.0; lv.n],
            slot: vec![0; nc],
        }));
        b = coarse_b;
        node = coarse_agg.iter().map(|&a| coarse_node[a]).collect();
        levels.push(coarse);
    }
    Ok(())
}

/// A dense Cholesky factor (lower triangle, row-major).
struct Dense {
    n: usize,
    l: Vec<f64>,
}

impl Dense {
    fn factor(level: &Level) -> Option<Dense> {
        let n = level.n;
        let mut l = vec![0.0; n * n];
        for r in 0..n {
            for j in level.row_ptr[r]..level.row_ptr[r + 1] {
                l[r * n + level.col[j] as usize] = level.val[j];
            }
        }
        for j in 0..n {
            let d = l[j * n + j] - (0..j).map(|k| l[j * n + k].powi(2)).sum::<f64>();
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let d = d.sqrt();
            l[j * n + j] = d;
            for i in j + 1..n {
                let s = l[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
                l[i * n + j] = s / d;
            }
        }
        Some(Dense { n, l })
    }

    /// x = A⁻¹ b.
    fn solve(&self, b: &[f64], x: &mut [f64]) {
        let (n, l) = (self.n, &self.l);
        for i in 0..n {
            let s = b[i] - (0..i).map(|k| l[i * n + k] * x[k]).sum::<f64>();
            x[i] = s / l[i * n + i];
        }
        for i in (0..n).rev() {
            let s = x[i] - (i + 1..n).map(|k| l[k * n + i] * x[k]).sum::<f64>();
            x[i] = s / l[i * n + i];
        }
    }
}

/// An SPD system with a fixed pattern on a grid, solved by MG-PCG (module doc).
pub struct Multigrid {
    name: String,
    levels: Vec<Level>,
    coarse: Option<Dense>,
    /// Slots in the finest `val` of each entry given to `new`: (row, col) and (col, row)
    /// (the same slot on the diagonal).
    slots: Vec<(usize, usize)>,
    entry_rows: Vec<usize>,
    /// The iterate.
    x: Vec<f64>,
    /// Coarse-correction factor ω.
    omega: f64,
    /// K-cycle on the coarse levels (with flexible CG outside).
    kcycle: bool,
    /// CG work: residual, preconditioned residual, direction, A times it.
    work: [Vec<f64>; 5],
    /// The values of the last successful [`Multigrid::factor`], to recognise a matrix that
    /// has not changed.
    given: Vec<f64>,
}

impl Multigrid {
    /// A solver for the n × n system whose lower-triangle entries are `entries` (row ≥ col;
    /// duplicates summed), unknown j at grid position `positions[j]`, coarse corrections
    /// scaled by `omega` (in [1, 2): 1 the plain cycle). `name` names the system in errors.
    pub fn new(
        name: &str,
        n: usize,
        entries: &[(usize, usize)],
        positions: &[Position],
        omega: f64,
    ) -> Result<Multigrid, SolveError> {
        Self::build(name, n, entries, positions, omega, false)
    }

    /// A solver for the vector system ∇·(2ηD) + ρ/Δt (u faces at positions of group 0, w
    /// faces of group 1, square cells) whose coarse spaces carry the rigid motions: aggregates
    /// of 2 × 2 grid nodes holding u and w together, each with three coarse unknowns (the two
    /// translations and the rotation, orthonormalised on the aggregate), and a K-cycle
    /// (Notay & Vassilevski 2008: on each coarse level one or two flexible-CG iterations
    /// preconditioned by the cycle below) inside flexible CG. Its iterations grow much less
    /// with the grid than [`Multigrid::new`]'s, but each costs more: docs/benchmarks.md
    /// ("Viscous multigrid, h-independent"), which is why the continuum does not use it.
    pub fn with_rigid_modes(
        name: &str,
        n: usize,
        entries: &[(usize, usize)],
        positions: &[Position],
    ) -> Result<Multigrid, SolveError> {
        Self::build(name, n, entries, positions, 1.0, true)
    }

    fn build(
        name: &str,
        n: usize,
        entries: &[(usize, usize)],
        positions: &[Position],
        omega: f64,
        rigid: bool,
    ) -> Result<Multigrid, SolveError> {
        let setup = |m: String| SolveError::Setup(format!("{name}: {m}"));
        if !(1.0..2.0).contains(&omega) {
            return Err(setup(format!("over-correction {omega} outside [1, 2)")));
        }
        if n == 0 || positions.len() != n {
            return Err(setup(format!(
                "{n} unknowns with {} positions",
                positions.len()
            )));
        }
        check_entries(name, n, entries)?;
        let mut pairs: Vec<(usize, usize)> = entries
            .iter()
            .flat_map(|&(r, c)| [(r, c), (c, r)])
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        let fine = Level::from_pairs(n, &pairs).map_err(setup)?;
        let slots = entries
            .iter()
            .map(|&(r, c)| (fine.slot(r, c).unwrap(), fine.slot(c, r).unwrap()))
            .collect();
        let mut levels = vec![fine];
        if rigid {
            if positions.iter().any(|p| p.0 > 1) {
                return Err(setup(
                    "a vector system has groups 0 (u) and 1 (w) only".into(),
                ));
            }
            rigid_hierarchy(&mut levels, positions).map_err(setup)?;
        }
        let mut pos = positions.to_vec();
        while !rigid && levels.last().unwrap().n > COARSEST {
            let lv = levels.last_mut().unwrap();
            // Aggregates numbered in order of first appearance.
            let mut agg = Vec::with_capacity(lv.n);
            let mut coarse_pos: Vec<Position> = Vec::new();
            let mut index = std::collections::HashMap::new();
            for &(g, i, k) in &pos {
                let key = (g, i / 2, k / 2);
                let a = *index.entry(key).or_insert_with(|| {
                    coarse_pos.push(key);
                    coarse_pos.len() - 1
                });
                agg.push(a);
            }
            let nc = coarse_pos.len();
            if 4 * nc > 3 * lv.n {
                break;
            }
            let mut cpairs: Vec<(usize, usize)> = (0..lv.n)
                .flat_map(|r| {
                    let agg = &agg;
                    lv.col[lv.row_ptr[r]..lv.row_ptr[r + 1]]
                        .iter()
                        .map(move |&c| (agg[r], agg[c as usize]))
                })
                .collect();
            cpairs.sort_unstable();
            cpairs.dedup();
            let coarse = Level::from_pairs(nc, &cpairs).map_err(setup)?;
            lv.galerkin = (0..lv.n)
                .flat_map(|r| {
                    let (agg, coarse) = (&agg, &coarse);
                    lv.col[lv.row_ptr[r]..lv.row_ptr[r + 1]]
                        .iter()
                        .map(move |&c| coarse.slot(agg[r], agg[c as usize]).unwrap())
                })
                .collect();
            lv.agg = agg;
            pos = coarse_pos;
            levels.push(coarse);
        }
        Ok(Multigrid {
            name: name.to_string(),
            levels,
            coarse: None,
            slots,
            entry_rows: entries.iter().map(|&(r, _)| r).collect(),
            x: vec![0.0; n],
            omega,
            kcycle: rigid,
            work: std::array::from_fn(|_| vec![0.0; n]),
            given: Vec::new(),
        })
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.levels[0].n
    }

    /// Whether the system has no unknown (never: [`Multigrid::new`] refuses it).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of levels, the finest included.
    pub fn depth(&self) -> usize {
        self.levels.len()
    }

    /// Takes the matrix whose values are `values` (in the order of the entries given to
    /// [`Multigrid::new`]) and builds its coarse levels. The same values as the last
    /// successful call (bit for bit: the pressure matrix of a step that is re-solved with new
    /// viscosities, which depends on ρ and Δt only) keep the hierarchy already built, which
    /// is what building it again would give.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), SolveError> {
        check_values(&self.name, values, &self.entry_rows)?;
        if self.coarse.is_some() && bitwise_equal(&self.given, values) {
            return Ok(());
        }
        self.coarse = None;
        self.given.clear();
        // The values as slices (so that the stores are not taken to move them).
        let fine = &mut self.levels[0].val[..];
        fine.iter_mut().for_each(|v| *v = 0.0);
        for (&(a, b), &v) in self.slots.iter().zip(values) {
            fine[a] += v;
            if b != a {
                fine[b] += v;
            }
        }
        self.coarsen()?;
        self.given.extend_from_slice(values);
        Ok(())
    }

    /// (row, column) of each stored value of the finest level: both triangles, row by row,
    /// columns ascending; the order in which [`Multigrid::factor_values`] takes them.
    pub fn pattern(&self) -> Vec<(usize, usize)> {
        let lv = &self.levels[0];
        (0..lv.n)
            .flat_map(|r| {
                lv.col[lv.row_ptr[r]..lv.row_ptr[r + 1]]
                    .iter()
                    .map(move |&c| (r, c as usize))
            })
            .collect()
    }

    /// [`Multigrid::factor`] with the finest level's values written in place by `fill`, in
    /// the order of [`Multigrid::pattern`] (both triangles: the caller keeps them
    /// symmetric), instead of scattered from the lower-triangle entries. No copy is kept, so
    /// a later [`Multigrid::factor`] builds the hierarchy again.
    pub fn factor_values(&mut self, fill: impl FnOnce(&mut [f64])) -> Result<(), SolveError> {
        self.coarse = None;
        self.given.clear();
        let lv = &mut self.levels[0];
        fill(&mut lv.val);
        if let Some(j) = lv.val.iter().position(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite {
                system: self.name.clone(),
                row: lv.row_ptr.partition_point(|&p| p <= j) - 1,
            });
        }
        self.coarsen()
    }

    /// The coarse levels of the finest level's values, their 1/diagonals and the coarsest
    /// level's dense factor.
    fn coarsen(&mut self) -> Result<(), SolveError> {
        let not_pd = |detail: String| SolveError::NotPositiveDefinite {
            system: self.name.clone(),
            detail,
        };
        for l in 1..self.levels.len() {
            let (done, rest) = self.levels.split_at_mut(l);
            let (fine, coarse) = (&mut done[l - 1], &mut rest[0]);
            if let Some(mut rigid) = fine.rigid.take() {
                rigid.galerkin(fine, coarse);
                fine.rigid = Some(rigid);
                continue;
            }
            // (A_c)_s = Σ of the fine values with slot s, in their order from 0; a run of
            // values with one slot (the columns of one aggregate in a row) is summed in a
            // register, the same additions in the same order.
            let to = &mut coarse.val[..];
            to.iter_mut().for_each(|v| *v = 0.0);
            let (mut open, mut sum) = (fine.galerkin[0], 0.0);
            for (&s, &v) in fine.galerkin.iter().zip(&fine.val) {
                if s != open {
                    to[open] = sum;
                    (open, sum) = (s, to[s]);
                }
                sum += v;
            }
            to[open] = sum;
        }
        if let Some(r) = (0..self.levels[0].n).find(|&r| {
            let lv = &self.levels[0];
            let d = lv.val[lv.diag[r]];
            d.is_nan() || d <= 0.0
        }) {
            return Err(not_pd(format!("diagonal of row {r} is not positive")));
        }
        for lv in &mut self.levels {
            for r in 0..lv.n {
                lv.inv_diag[r] = 1.0 / lv.val[lv.diag[r]];
            }
        }
        let last = self.levels.last().unwrap();
        self.coarse = Some(
            Dense::factor(last)
                .ok_or_else(|| not_pd(format!("coarsest level ({} unknowns)", last.n)))?,
        );
        Ok(())
    }

    /// levels[0].x ≈ A⁻¹ levels[0].b on a coarse level: one cycle (V), or (K-cycle, Notay &
    /// Vassilevski 2008) one or two flexible-CG iterations preconditioned by it, the second
    /// when the first leaves more than a quarter of the residual.
    fn coarse_solve(levels: &mut [Level], coarse: &Dense, omega: f64, kcycle: bool) {
        if !kcycle || levels.len() == 1 {
            levels[0].x.iter_mut().for_each(|x| *x = 0.0);
            Self::vcycle(levels, coarse, omega, kcycle);
            return;
        }
        let mut k = std::mem::take(&mut levels[0].kwork);
        if k.len() != 4 * levels[0].n {
            k = vec![0.0; 4 * levels[0].n];
        }
        let n = levels[0].n;
        let (r, rest) = k.split_at_mut(n);
        let (c, rest) = rest.split_at_mut(n);
        let (v, d) = rest.split_at_mut(n);
        r.copy_from_slice(&levels[0].b);
        let norm_r = norm(r);
        levels[0].x.iter_mut().for_each(|x| *x = 0.0);
        Self::vcycle(levels, coarse, omega, kcycle);
        c.copy_from_slice(&levels[0].x);
        levels[0].apply(c, v);
        let rho1 = dot(c, v);
        let alpha1 = dot(c, r) / rho1;
        r.iter_mut()
            .zip(v.iter())
            .for_each(|(r, v)| *r -= alpha1 * v);
        let lv = &mut levels[0];
        if rho1.is_nan() || rho1 <= 0.0 || norm(r) <= 0.25 * norm_r {
            let a = if rho1 > 0.0 { alpha1 } else { 0.0 };
            lv.x.iter_mut().zip(c.iter()).for_each(|(x, c)| *x = a * c);
            lv.kwork = k;
            return;
        }
        lv.b.copy_from_slice(r);
        lv.x.iter_mut().for_each(|x| *x = 0.0);
        Self::vcycle(levels, coarse, omega, kcycle);
        d.copy_from_slice(&levels[0].x);
        let gamma = dot(d, v);
        let alpha2 = dot(d, r);
        levels[0].apply(d, v);
        let rho2 = dot(d, v) - gamma * gamma / rho1;
        let lv = &mut levels[0];
        let (a, b) = if rho2 > 0.0 {
            (alpha1 - gamma * alpha2 / (rho1 * rho2), alpha2 / rho2)
        } else {
            (alpha1, 0.0)
        };
        lv.x.iter_mut()
            .zip(c.iter().zip(d.iter()))
            .for_each(|(x, (c, d))| *x = a * c + b * d);
        lv.kwork = k;
    }

    /// One V-cycle from level 0 down: levels[0].x ← M⁻¹ levels[0].b.
    fn vcycle(levels: &mut [Level], coarse: &Dense, omega: f64, kcycle: bool) {
        let (lv, rest) = levels.split_first_mut().unwrap();
        if rest.is_empty() {
            coarse.solve(&lv.b, &mut lv.x);
            return;
        }
        lv.sweep_from_zero();
        match lv.rigid.take() {
            Some(mut sa) => {
                lv.apply(&lv.x, &mut sa.r);
                sa.r.iter_mut().zip(&lv.b).for_each(|(r, b)| *r = b - *r);
                let (pt, cb) = (&sa.pt, &mut rest[0].b);
                for (a, cb) in cb.iter_mut().enumerate() {
                    *cb = (pt.ptr[a]..pt.ptr[a + 1])
                        .map(|j| pt.val[j] * sa.r[pt.col[j] as usize])
                        .sum();
                }
                rest[0].x.iter_mut().for_each(|x| *x = 0.0);
                Self::coarse_solve(rest, coarse, omega, kcycle);
                let (p, xc) = (&sa.p, &rest[0].x);
                for (f, x) in lv.x.iter_mut().enumerate() {
                    let v: f64 = (p.ptr[f]..p.ptr[f + 1])
                        .map(|j| p.val[j] * xc[p.col[j] as usize])
                        .sum();
                    *x += omega * v;
                }
                lv.rigid = Some(sa);
            }
            None => {
                lv.restrict_residual(&mut rest[0].b);
                rest[0].x.iter_mut().for_each(|x| *x = 0.0);
                Self::coarse_solve(rest, coarse, omega, kcycle);
                let xc = &rest[0].x;
                for (x, &a) in lv.x.iter_mut().zip(&lv.agg) {
                    *x += omega * xc[a];
                }
            }
        }
        lv.sweep_backward();
    }

    /// Solves A x = b for the last matrix given to [`Multigrid::factor`]: `rhs` holds b on
    /// entry and x on return; CG starts from `guess` (0 if `None`).
    /// [`SolveInfo::refinements`] counts the CG iterations.
    pub fn solve(
        &mut self,
        rhs: &mut [f64],
        guess: Option<&[f64]>,
        params: &SolverParams,
    ) -> Result<SolveInfo, SolveError> {
        let n = self.len();
        let Some(coarse) = self.coarse.take() else {
            return Err(SolveError::Setup(format!(
                "{}: solve before factor",
                self.name
            )));
        };
        if rhs.len() != n || guess.is_some_and(|g| g.len() != n) {
            self.coarse = Some(coarse);
            return Err(SolveError::Setup(format!(
                "{}: right-hand side of {} values for {n} unknowns",
                self.name,
                rhs.len()
            )));
        }
        let mut work = std::mem::take(&mut self.work);
        let result = self.pcg(rhs, guess, params, &coarse, &mut work);
        self.work = work;
        self.coarse = Some(coarse);
        result
    }

    fn pcg(
        &mut self,
        rhs: &mut [f64],
        guess: Option<&[f64]>,
        params: &SolverParams,
        coarse: &Dense,
        work: &mut [Vec<f64>; 5],
    ) -> Result<SolveInfo, SolveError> {
        if let Some(row) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite {
                system: self.name.clone(),
                row,
            });
        }
        let n = rhs.len();
        let norm_b = norm(rhs);
        if norm_b == 0.0 {
            rhs.iter_mut().for_each(|x| *x = 0.0);
            return Ok(SolveInfo {
                unknowns: n,
                residual: 0.0,
                refinements: 0,
            });
        }
        let [r, z, p, q, r_old] = work;
        let x = &mut self.x;
        match guess {
            Some(g) if g.iter().all(|v| v.is_finite()) => x.copy_from_slice(g),
            _ => x.iter_mut().for_each(|x| *x = 0.0),
        }
        // r = b − A x0.
        self.levels[0].apply(x, q);
        r.iter_mut()
            .zip(rhs.iter().zip(q.iter()))
            .for_each(|(r, (b, ax))| *r = b - ax);
        let mut residual = norm(r) / norm_b;
        let mut iterations = 0;
        let mut rz = 0.0;
        while residual > params.tolerance {
            if !residual.is_finite() {
                return Err(SolveError::NonFinite {
                    system: self.name.clone(),
                    row: r.iter().position(|v| !v.is_finite()).unwrap_or(0),
                });
            }
            if iterations == MAX_ITERATIONS {
                return Err(SolveError::NotConverged {
                    system: self.name.clone(),
                    residual,
                    tolerance: params.tolerance,
                    refinements: iterations,
                });
            }
            // z = M⁻¹ r: the cycle reads r as the finest b (which it leaves unchanged) and
            // overwrites the finest x (the sweep from zero, or the dense solve, sets every
            // value before it is read), so the vectors are swapped in, not copied.
            std::mem::swap(r, &mut self.levels[0].b);
            std::mem::swap(z, &mut self.levels[0].x);
            Self::vcycle(&mut self.levels, coarse, self.omega, self.kcycle);
            std::mem::swap(r, &mut self.levels[0].b);
            std::mem::swap(z, &mut self.levels[0].x);
            let rz_new = dot(r, z);
            if iterations == 0 || rz == 0.0 {
                p.copy_from_slice(z);
            } else {
                // Flexible CG (Polak–Ribière) for the K-cycle, whose preconditioner is not
                // linear: β = zᵀ(r − r_old)/rz_old.
                let beta = if self.kcycle {
                    (rz_new - dot(z, r_old)) / rz
                } else {
                    rz_new / rz
                };
                p.iter_mut()
                    .zip(z.iter())
                    .for_each(|(p, z)| *p = z + beta * *p);
            }
            rz = rz_new;
            if self.kcycle {
                r_old.copy_from_slice(r);
            }
            let pq = self.levels[0].apply_dot(p, q);
            if !(rz > 0.0 && pq > 0.0 && rz.is_finite() && pq.is_finite()) {
                // Breakdown: the residual is at round-off (or the preconditioner is not
                // positive definite for this matrix); x is the best CG can do.
                return Err(SolveError::NotConverged {
                    system: self.name.clone(),
                    residual,
                    tolerance: params.tolerance,
                    refinements: iterations,
                });
            }
            let alpha = rz / pq;
            // x += α p, r −= α q and rᵀr (summed in order from −0, the bits of `norm`) in
            // one pass.
            let mut rr = -0.0;
            for (((x, p), r), q) in x.iter_mut().zip(p.iter()).zip(r.iter_mut()).zip(q.iter()) {
                *x += alpha * p;
                *r -= alpha * q;
                rr += *r * *r;
            }
            iterations += 1;
            residual = rr.sqrt() / norm_b;
            if residual <= params.tolerance {
                // The check: the residual of x itself, not the recurrence's.
                self.levels[0].apply(x, q);
                r.iter_mut()
                    .zip(rhs.iter().zip(q.iter()))
                    .for_each(|(r, (b, ax))| *r = b - ax);
                residual = norm(r) / norm_b;
                rz = 0.0;
            }
        }
        rhs.copy_from_slice(x);
        Ok(SolveInfo {
            unknowns: n,
            residual,
            refinements: iterations,
        })
    }

    /// y = A x with the matrix held.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.levels[0].apply(x, y);
    }
}

/// Whether `a` and `b` hold the same bits (so −0 ≠ 0 and NaN = NaN: "nothing changed").
fn bitwise_equal(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A random SPD system on a 23 × 17 grid: the 5-point pattern, a random subset of the
    /// diagonal neighbours and a few far couplings, random off-diagonal values, each diagonal
    /// the sum of its row's |a_rc| plus a random positive amount.
    fn random_system() -> Multigrid {
        let (ni, nk) = (23, 17);
        let n = ni * nk;
        let mut rng = SplitMix64::new(14);
        let mut entries = Vec::new();
        for k in 0..nk {
            for i in 0..ni {
                let r = k * ni + i;
                if i > 0 {
                    entries.push((r, r - 1));
                }
                if k > 0 {
                    entries.push((r, r - ni));
                    if i + 1 < ni && rng.uniform() < 0.5 {
                        entries.push((r, r - ni + 1));
                    }
                }
                if r > 100 && rng.uniform() < 0.05 {
                    entries.push((r, (rng.next_u64() % 100) as usize));
                }
                entries.push((r, r));
            }
        }
        let pos: Vec<Position> = (0..n).map(|r| (0, r % ni, r / ni)).collect();
        let mut off = vec![0.0; entries.len()];
        let mut sum = vec![0.0; n];
        for (j, &(r, c)) in entries.iter().enumerate() {
            if r != c {
                off[j] = rng.uniform() * 2.0 - 1.3;
                sum[r] += off[j].abs();
                sum[c] += off[j].abs();
            }
        }
        let values: Vec<f64> = entries
            .iter()
            .zip(&off)
            .map(|(&(r, c), &v)| if r == c { sum[r] + rng.uniform() } else { v })
            .collect();
        let mut mg = Multigrid::new("random", n, &entries, &pos, 1.5).unwrap();
        mg.factor(&values).unwrap();
        mg
    }

    /// b − Σ_{j ∈ s..e} val_j x_{col_j}, term by term in order.
    fn plain(lv: &Level, acc: f64, s: usize, e: usize) -> f64 {
        (s..e).fold(acc, |a, j| a - lv.val[j] * lv.x[lv.col[j] as usize])
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The interleaved and scheduled kernels give the plain loops' results bit for bit on
    /// every level of a random sparse system.
    #[test]
    fn kernels_equal_the_plain_loops_bit_for_bit() {
        let mut mg = random_system();
        assert!(mg.depth() > 2);
        let mut rng = SplitMix64::new(3);
        for l in 0..mg.depth() - 1 {
            let (fine, coarse) = mg.levels.split_at_mut(l + 1);
            let (lv, cb) = (&mut fine[l], &mut coarse[0].b);
            let n = lv.n;
            lv.b.iter_mut().for_each(|b| *b = rng.uniform() - 0.5);
            // The product and its dot, against `Iterator::sum` and `dot`.
            let x: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
            let (mut y, mut z) = (vec![0.0; n], vec![0.0; n]);
            lv.apply(&x, &mut y);
            let xy = lv.apply_dot(&x, &mut z);
            let want: Vec<f64> = (0..n)
                .map(|r| {
                    (lv.row_ptr[r]..lv.row_ptr[r + 1])
                        .map(|j| lv.val[j] * x[lv.col[j] as usize])
                        .sum()
                })
                .collect();
            assert_eq!(bits(&y), bits(&want));
            assert_eq!(bits(&z), bits(&want));
            assert_eq!(xy.to_bits(), dot(&x, &want).to_bits());
            // The sweep from zero, in row order.
            let mut want_x = vec![0.0; n];
            let mut want_lower = vec![0.0; n];
            lv.x.iter_mut().for_each(|x| *x = 0.0);
            for r in 0..n {
                want_lower[r] = plain(lv, lv.b[r], lv.row_ptr[r], lv.diag[r]);
                want_x[r] = want_lower[r] * lv.inv_diag[r];
                lv.x[r] = want_x[r];
            }
            lv.x.iter_mut().for_each(|x| *x = f64::NAN);
            lv.sweep_from_zero();
            assert_eq!(bits(&lv.x), bits(&want_x));
            assert_eq!(bits(&lv.lower), bits(&want_lower));
            // The restriction of the residual.
            let mut want_cb = vec![0.0; cb.len()];
            for r in 0..n {
                want_cb[lv.agg[r]] += plain(lv, lv.b[r], lv.row_ptr[r], lv.row_ptr[r + 1]);
            }
            cb.iter_mut().for_each(|b| *b = f64::NAN);
            lv.restrict_residual(cb);
            assert_eq!(bits(cb), bits(&want_cb));
            // The backward sweep, from a random x, in reverse row order.
            lv.x.iter_mut().for_each(|x| *x = rng.uniform() - 0.5);
            let start = lv.x.clone();
            for r in (0..n).rev() {
                let acc = plain(lv, lv.b[r], lv.row_ptr[r], lv.row_ptr[r + 1]);
                lv.x[r] += acc * lv.inv_diag[r];
            }
            let want_x = std::mem::replace(&mut lv.x, start);
            lv.sweep_backward();
            assert_eq!(bits(&lv.x), bits(&want_x));
        }
    }
}
