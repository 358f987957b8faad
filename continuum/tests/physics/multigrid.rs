//! The multigrid-preconditioned CG solver (src/fluid/multigrid.rs) against the sparse
//! Cholesky factorisation, on the two systems the continuum solves:
//!
//! - the variable-coefficient pressure Poisson ∇·(1/ρ ∇p) = f with the grain–air density
//!   jump (1500 : 1.2 = 1250 : 1) across a tilted interface and an open top (p = 0): the same
//!   solution to the tolerance's accuracy, and a CG iteration count that does not grow along
//!   a ladder of grids (32 × 16 to 256 × 128), the property that makes the solve O(N);
//! - a whole fluid step (viscous + projection) with a μ(I)-like viscosity field (capped
//!   grains at 10⁴ Pa s beside flowing grains and air at 1.8e-5 Pa s: contrasts of 10⁹):
//!   the same velocity to what the tolerance of both solves implies.
use grainlab::fluid::multigrid::Multigrid;
use grainlab::fluid::{
    Boundaries, Fluid, Properties, Slip, SolverMethod, SolverParams, SpdSolver, StepParams,
};
use grainlab::grid::Grid2;

/// The cell-centred 5-point operator Σ_f (1/ρ_f)(p_c − p_nb) on an nx × nz grid of unit
/// spacing, ρ_f the mean of the two cells, walls on the sides and the floor, an open top
/// (ghost −p_c: 2/ρ_f on the diagonal). Returns its lower-triangle entries and values.
fn poisson(nx: usize, nz: usize) -> (Vec<(usize, usize)>, Vec<f64>) {
    // Grains below a tilted interface, air above.
    let rho = |i: usize, k: usize| {
        let (x, z) = ((i as f64 + 0.5) / nx as f64, (k as f64 + 0.5) / nz as f64);
        if z < 0.6 - 0.3 * x {
            1500.0
        } else {
            1.2
        }
    };
    let idx = |i: usize, k: usize| k * nx + i;
    let mut diag = vec![0.0; nx * nz];
    let (mut entries, mut values) = (Vec::new(), Vec::new());
    for k in 0..nz {
        for i in 0..nx {
            let c = idx(i, k);
            let mut couple = |nb: usize, a: f64| {
                diag[c] += a;
                diag[nb] += a;
                entries.push((c.max(nb), c.min(nb)));
                values.push(-a);
            };
            if i + 1 < nx {
                couple(idx(i + 1, k), 2.0 / (rho(i, k) + rho(i + 1, k)));
            }
            if k + 1 < nz {
                couple(idx(i, k + 1), 2.0 / (rho(i, k) + rho(i, k + 1)));
            }
        }
    }
    for i in 0..nx {
        diag[idx(i, nz - 1)] += 2.0 / rho(i, nz - 1);
    }
    for (c, d) in diag.into_iter().enumerate() {
        entries.push((c, c));
        values.push(d);
    }
    (entries, values)
}

/// A right-hand side with every scale of the grid in it.
fn rhs(n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| (0.37 * j as f64).sin() + (j % 7) as f64 * 0.1 - 0.3)
        .collect()
}

/// Solves the Poisson problem of `nx × nz` by MG-PCG: (solution, iterations, residual).
fn multigrid(nx: usize, nz: usize) -> (Vec<f64>, usize, f64) {
    let (entries, values) = poisson(nx, nz);
    let n = nx * nz;
    let pos: Vec<_> = (0..n).map(|c| (0u8, c % nx, c / nx)).collect();
    let mut mg = Multigrid::new("poisson", n, &entries, &pos, 1.8).unwrap();
    mg.factor(&values).unwrap();
    let mut x = rhs(n);
    let info = mg.solve(&mut x, None, &SolverParams::default()).unwrap();
    (x, info.refinements, info.residual)
}

#[test]
fn multigrid_matches_the_direct_solve_across_a_density_jump() {
    let (nx, nz) = (64, 32);
    let (entries, values) = poisson(nx, nz);
    let mut direct = SpdSolver::new("poisson", nx * nz, &entries).unwrap();
    direct.factor(&values).unwrap();
    let mut exact = rhs(nx * nz);
    direct.solve(&mut exact, &SolverParams::default()).unwrap();
    let (x, iterations, residual) = multigrid(nx, nz);
    assert!(residual <= 1e-9, "residual {residual:e}");
    let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let diff: Vec<f64> = x.iter().zip(&exact).map(|(a, b)| a - b).collect();
    let rel = norm(&diff) / norm(&exact);
    eprintln!("64 × 32, jump 1250 : 1: {iterations} CG iterations, |x − x_direct|/|x| = {rel:.2e}");
    // The relative error is at most κ(A) times the relative residual; the residual check
    // guarantees 1e-9, and the smooth error CG leaves is far below κ's bound: 1e-7 is 100×
    // the largest difference measured.
    assert!(rel < 1e-7, "{rel:e}");
}

#[test]
fn multigrid_iterations_do_not_grow_with_the_grid() {
    let ladder: Vec<usize> = [(32, 16), (64, 32), (128, 64), (256, 128)]
        .iter()
        .map(|&(nx, nz)| multigrid(nx, nz).1)
        .collect();
    eprintln!("CG iterations from 32 × 16 to 256 × 128: {ladder:?}");
    // Measured: [12, 12, 12, 14]. Unpreconditioned (or one-level preconditioned) CG needs
    // about twice as many at each doubling (√κ ∝ 1/h): 12 → 96 over the ladder. Allowed: at
    // most 2 more per doubling and 3 (25 %) more over the 64-fold increase of unknowns.
    for w in ladder.windows(2) {
        assert!(w[1] <= w[0] + 2, "{ladder:?}");
    }
    assert!(ladder[3] <= ladder[0] + 3, "{ladder:?}");
}

/// Fluid steps of a column of grains (ρ 1500, η from 10⁴ Pa s at the bottom to ~1 Pa s in a
/// flowing layer, varying cell by cell as a μ(I) viscosity does) in air, behind no gate,
/// open top, under gravity; `method` solves both systems. Returns (u, w) after `steps`.
fn column_steps(method: SolverMethod, steps: usize) -> (Vec<f64>, Vec<f64>) {
    let (u, w, _) = column_steps_with(method, steps, false);
    (u, w)
}

/// [`column_steps`]; `warm`: as the continuum's `picard` solves, every step's solves from
/// the last step's corrections (`Fluid::predict_starts`), then the step put back and redone
/// (`Fluid::restep`, from its own answers). Returns (u, w, CG iterations of the steps and of
/// the re-solves, viscous + pressure).
fn column_steps_with(
    method: SolverMethod,
    steps: usize,
    warm: bool,
) -> (Vec<f64>, Vec<f64>, (usize, usize)) {
    // 64 × 20 = 1,280 cells: above MULTIGRID_MIN_UNKNOWNS for both systems.
    let g = Grid2 {
        nx: 64,
        nz: 20,
        dx: 2.5e-3,
        dz: 2.5e-3,
    };
    assert!(g.len() >= grainlab::fluid::sparse::MULTIGRID_MIN_UNKNOWNS);
    let bc = Boundaries::open_box();
    let mut fluid = Fluid::with_method(&g, &bc, method).unwrap();
    fluid.predict_starts(warm);
    let grains = |i: usize, k: usize| (k as f64) < 15.0 - 0.4 * i as f64;
    let mut rho = vec![1.2; g.len()];
    let mut eta = vec![1.8e-5; g.len()];
    for k in 0..g.nz {
        for i in 0..g.nx {
            if grains(i, k) {
                rho[g.idx(i, k)] = 1500.0;
                let wobble = 1.0 + 0.9 * (1.7 * (i * 31 + k * 17) as f64).sin();
                eta[g.idx(i, k)] = (1e4 * 10f64.powf(-0.4 * k as f64) * wobble).min(1e4);
            }
        }
    }
    let corners = grainlab::fluid::corner_viscosity_harmonic(&g, &bc, &eta);
    let slip = Slip::no_slip(&g);
    let props = Properties::new(&rho, &eta, &corners, &slip, (0.0, -9.81));
    let params = StepParams {
        dt: 2.8e-4,
        viscous: SolverParams::default(),
        projection: SolverParams::default(),
        advect: true,
    };
    let its =
        |i: grainlab::fluid::StepInfo| i.viscous.solve.refinements + i.projection.solve.refinements;
    let mut iterations = (0, 0);
    for _ in 0..steps {
        let (v0, p0) = (fluid.vel.clone(), fluid.p.clone());
        iterations.0 += its(fluid.step(&params, &props).unwrap());
        if warm {
            fluid.vel = v0;
            fluid.p = p0;
            iterations.1 += its(fluid.restep(&params, &props).unwrap());
        }
    }
    (fluid.vel.u.clone(), fluid.vel.w.clone(), iterations)
}

#[test]
fn multigrid_fluid_steps_match_the_direct_solves_at_a_viscosity_contrast_of_1e9() {
    let (u0, w0) = column_steps(SolverMethod::Cholesky, 20);
    let (u1, w1) = column_steps(SolverMethod::Multigrid, 20);
    let max = |a: &[f64], b: &[f64]| {
        let d = a
            .iter()
            .zip(b)
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        let s = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        (d, s)
    };
    let ((du, su), (dw, sw)) = (max(&u0, &u1), max(&w0, &w1));
    let rel = du.max(dw) / su.max(sw);
    eprintln!(
        "20 steps: max |Δu| = {du:.2e}, |Δw| = {dw:.2e} m/s, speed {:.2e} m/s, relative {rel:.2e}",
        su.max(sw)
    );
    assert!(su.max(sw) > 1e-3, "the column should flow");
    // Each solve leaves a relative residual ≤ 1e-9 (measured difference 9e-12 of the largest
    // speed); 1e-9 allows the tolerance itself, not more.
    assert!(rel < 1e-9, "{rel:e}");
}

/// The continuum's warm starts: solves started from the last step's corrections need fewer
/// CG iterations than from u* and δp = 0, a re-solve with unchanged properties starts from
/// its answer and needs none, and the velocity is still the direct solve's to the tolerance.
#[test]
fn warm_started_steps_and_resolves_need_fewer_iterations_and_match_the_direct_solves() {
    let (u0, w0, _) = column_steps_with(SolverMethod::Cholesky, 20, false);
    let (_, _, (cold, _)) = column_steps_with(SolverMethod::Multigrid, 20, false);
    let (u1, w1, (predicted, again)) = column_steps_with(SolverMethod::Multigrid, 20, true);
    eprintln!("CG iterations of 20 steps: cold {cold}, predicted {predicted}, re-solves {again}");
    // measured 609 against 678: the column accelerates from rest, so the corrections change
    // from step to step
    assert!(
        20 * predicted < 19 * cold,
        "predicted {predicted}, cold {cold}"
    );
    assert_eq!(again, 0);
    let diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
    };
    let speed = u0.iter().chain(&w0).fold(0.0_f64, |m, x| m.max(x.abs()));
    let rel = diff(&u0, &u1).max(diff(&w0, &w1)) / speed;
    assert!(
        speed > 1e-3 && rel < 1e-9,
        "speed {speed:e}, relative {rel:e}"
    );
}

/// The viscous operator ρ/Δt + ∇·(2ηD) of the MAC grid (u on x faces, w on z faces, unit
/// cell 1 / `s` of a 64 × 20 box's) built from its quadratic form, Σ_cells 2η (∂u/∂x² +
/// ∂w/∂z²) + Σ_interior corners η (∂u/∂z + ∂w/∂x)² + Σ_faces ρ/Δt (u² or w²), times the cell
/// area: walls all round (no normal velocity). The column of [`column_steps`] (ρ 1500, η
/// from 10⁴ Pa s down to ~1 Pa s, wobbling cell by cell) in air (1.2, 1.8e-5 Pa s): a
/// contrast of 10⁹. Δt ∝ h as in the continuum. Returns (entries, values, positions).
#[allow(clippy::type_complexity)]
fn viscous(s: usize) -> (Vec<(usize, usize)>, Vec<f64>, Vec<(u8, usize, usize)>) {
    let (nx, nz) = (64 * s, 20 * s);
    let h = 2.5e-3 / s as f64;
    let dt = 2.8e-4 / s as f64;
    let cell = |i: usize, k: usize| {
        let (ic, kc) = (i / s, k / s);
        if (kc as f64) < 15.0 - 0.4 * ic as f64 {
            let wobble = 1.0 + 0.9 * (1.7 * (ic * 31 + kc * 17) as f64).sin();
            (
                1500.0,
                (1e4 * 10f64.powf(-0.4 * kc as f64) * wobble).min(1e4),
            )
        } else {
            (1.2, 1.8e-5)
        }
    };
    // Unknowns: u at (i, k), 1 ≤ i < nx; w at (i, k), 1 ≤ k < nz.
    let uid = |i: usize, k: usize| (i >= 1 && i < nx).then(|| k * (nx - 1) + i - 1);
    let nu = (nx - 1) * nz;
    let wid = |i: usize, k: usize| (k >= 1 && k < nz).then(|| nu + (k - 1) * nx + i);
    let n = nu + nx * (nz - 1);
    let mut pos = vec![(0u8, 0, 0); n];
    let mut a = std::collections::BTreeMap::new();
    // weight × gᵀ g for a difference g = Σ c_j x_j.
    let mut add = |w: f64, g: &[(Option<usize>, f64)]| {
        for &(r, cr) in g {
            for &(c, cc) in g {
                if let (Some(r), Some(c)) = (r, c) {
                    if r >= c {
                        *a.entry((r, c)).or_insert(0.0) += w * cr * cc;
                    }
                }
            }
        }
    };
    for k in 0..nz {
        for i in 0..nx {
            let (_, eta) = cell(i, k);
            add(2.0 * eta, &[(uid(i + 1, k), 1.0), (uid(i, k), -1.0)]);
            add(2.0 * eta, &[(wid(i, k + 1), 1.0), (wid(i, k), -1.0)]);
        }
    }
    for k in 1..nz {
        for i in 1..nx {
            let eta = [
                cell(i - 1, k - 1),
                cell(i, k - 1),
                cell(i - 1, k),
                cell(i, k),
            ]
            .iter()
            .map(|c| 0.25 / c.1)
            .sum::<f64>()
            .recip();
            let g = [
                (uid(i, k), 1.0),
                (uid(i, k - 1), -1.0),
                (wid(i, k), 1.0),
                (wid(i - 1, k), -1.0),
            ];
            add(eta, &g);
        }
    }
    for k in 0..nz {
        for i in 0..=nx {
            if let Some(u) = uid(i, k) {
                pos[u] = (0, i, k);
                add(
                    0.5 * (cell(i - 1, k).0 + cell(i, k).0) * h * h / dt,
                    &[(Some(u), 1.0)],
                );
            }
        }
    }
    for k in 0..=nz {
        for i in 0..nx {
            if let Some(w) = wid(i, k) {
                pos[w] = (1, i, k);
                add(
                    0.5 * (cell(i, k - 1).0 + cell(i, k).0) * h * h / dt,
                    &[(Some(w), 1.0)],
                );
            }
        }
    }
    let (entries, values) = a.into_iter().unzip();
    (entries, values, pos)
}

/// CG iterations of the viscous system on the grid `s` times finer than 64 × 20 cells, by
/// the rigid-mode K-cycle or (`rigid` false) the continuum's aggregation (ω = 1.3); checked
/// against the direct solve.
fn viscous_iterations(s: usize, rigid: bool) -> usize {
    let (entries, values, pos) = viscous(s);
    let n = pos.len();
    let mut mg = if rigid {
        Multigrid::with_rigid_modes("viscous", n, &entries, &pos).unwrap()
    } else {
        Multigrid::new("viscous", n, &entries, &pos, 1.3).unwrap()
    };
    mg.factor(&values).unwrap();
    let mut x = rhs(n);
    let info = mg.solve(&mut x, None, &SolverParams::default()).unwrap();
    assert!(info.residual <= 1e-9);
    if s == 1 {
        let mut direct = SpdSolver::new("viscous", n, &entries).unwrap();
        direct.factor(&values).unwrap();
        let mut exact = rhs(n);
        direct.solve(&mut exact, &SolverParams::default()).unwrap();
        let err = x
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let size = exact.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(err < 1e-6 * size, "{err:e} of {size:e}");
    }
    info.refinements
}

#[test]
fn viscous_multigrid_with_rigid_modes_is_nearly_h_independent() {
    let grids = [1, 2, 4, 8];
    let rigid: Vec<usize> = grids.iter().map(|&s| viscous_iterations(s, true)).collect();
    let plain: Vec<usize> = grids
        .iter()
        .map(|&s| viscous_iterations(s, false))
        .collect();
    eprintln!("viscous CG iterations, 64 × 20 to 512 × 160 cells: rigid modes + K-cycle {rigid:?}, aggregation {plain:?}");
    // Allowed for the rigid-mode K-cycle: at most 2 more per doubling, 4 over the 64-fold
    // increase of unknowns. The continuum's aggregation exceeds that (asserted: the problem
    // has the modes that make it grow).
    let flat = |l: &[usize]| l.windows(2).all(|w| w[1] <= w[0] + 2) && l[3] <= l[0] + 4;
    assert!(flat(&rigid), "{rigid:?}");
    assert!(!flat(&plain), "{plain:?}");
}
