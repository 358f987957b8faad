//! The `pore_pressure` stage: the excess pore pressure p_e and the Darcy flux q of the
//! interstitial fluid relative to the grains, from the mixture's continuity with the grains'
//! dilatancy,
//!
//! ```text
//! ∇·q = −D,     q = q₀ − m ∇p_e,
//! ```
//!
//! D = ∇·u_s the grains' dilation rate (the dilatancy law), m the mobility and q₀ the explicit
//! part of the flux ([`super::mobility`]). In the cells of the set `fixed` p_e is given
//! instead (grains without contact network: the fluid carries all the load but the
//! hydrostatic, [`super`]). Finite volumes on the MAC grid, for cell c with faces f to the
//! neighbours nb (a_f = m_f h_⊥/h, h the distance between the centres, h_⊥ the face length):
//!
//! ```text
//! Σ_f a_f (p_c − p_nb) + A D'_c p_c = −D_c A − Σ_f q₀_f·n h_⊥ + inflow,
//! ```
//!
//! with the dilatancy linearised in p_e, D + D' p_e (D' = ∂D/∂p_e ≥ 0: suction raises the
//! contact pressure and slows the dilation), which keeps the system positive definite;
//!
//! symmetric positive definite: walls and blocked faces carry no flux; the open top holds
//! p_e = 0 on the boundary (ghost −p_c, 2 a_f on the diagonal); a fixed cell's row is the
//! identity (scaled) and its value moves to its neighbours' right-hand side; without a fixed
//! cell and an open side the constant is pinned as in the projection.
use grainlab::fluid::{Blocked, Boundaries, Boundary, SolveError, SolveInfo, SolverParams};
use grainlab::fluid::{SpdSolver, Velocity};
use grainlab::grid::{Grid2, Location};

/// What the stage reads.
#[derive(Debug, Clone, Copy)]
pub struct PoreInput<'a> {
    /// Mobility m (m² Pa⁻¹ s⁻¹) on the x and z faces.
    pub mobility: (&'a [f64], &'a [f64]),
    /// Explicit flux q₀ (m/s) on the x and z faces.
    pub explicit: (&'a [f64], &'a [f64]),
    /// The grains' dilation rate D (1/s) per cell, at p_e = 0 of its linearisation.
    pub dilation: &'a [f64],
    /// ∂D/∂p_e (1/(Pa s), ≥ 0) per cell, the linearised dilatancy D + (∂D/∂p_e) p_e taken
    /// implicitly (`None`: D fixed).
    pub stiffness: Option<&'a [f64]>,
    /// p_e given in these cells (Pa).
    pub fixed: &'a [Option<f64>],
    /// Faces closed by internal walls.
    pub blocked: Option<&'a Blocked>,
    /// Flux of fluid into the floor cells through the floor (m/s, upward), one per column
    /// (a fixed bed with up-flow); `None` for a closed floor.
    pub inflow: Option<&'a [f64]>,
}

/// One face of the system: its index among the x or z faces, the cell below or left, the
/// cell above or right (`None`: the open top), its length h_⊥ and the distance h between the
/// centres it joins (dz/2 from the top cell to the open top).
#[derive(Debug, Clone, Copy)]
struct Face {
    x: bool,
    index: usize,
    a: usize,
    b: Option<usize>,
    h_perp: f64,
    h: f64,
}

/// The pore-pressure system of one grid, its pattern analysed once.
pub struct PorePressure {
    grid: Grid2,
    faces: Vec<Face>,
    solver: SpdSolver,
    pin: bool,
    periodic: bool,
}

impl PorePressure {
    /// The system of `grid` with boundaries `bc`.
    pub fn new(grid: &Grid2, bc: &Boundaries) -> Result<PorePressure, SolveError> {
        bc.validate()?;
        let (nx, nz) = (grid.nx, grid.nz);
        let mut faces = Vec::new();
        for k in 0..nz {
            for i in 0..nx {
                let c = grid.idx(i, k);
                if i + 1 < nx || bc.periodic_x() {
                    faces.push(Face {
                        x: true,
                        index: grid.idx_at(Location::FaceX, i + 1, k),
                        a: c,
                        b: Some(grid.idx((i + 1) % nx, k)),
                        h_perp: grid.dz,
                        h: grid.dx,
                    });
                }
                if k + 1 < nz || bc.top == Boundary::Open {
                    faces.push(Face {
                        x: false,
                        index: grid.idx_at(Location::FaceZ, i, k + 1),
                        a: c,
                        b: (k + 1 < nz).then(|| grid.idx(i, k + 1)),
                        h_perp: grid.dx,
                        h: if k + 1 < nz { grid.dz } else { 0.5 * grid.dz },
                    });
                }
            }
        }
        let mut me = PorePressure {
            grid: *grid,
            faces,
            solver: SpdSolver::new("pore pressure", 1, &[(0, 0)])?,
            pin: !bc.has_open_side(),
            periodic: bc.periodic_x(),
        };
        let pattern = me.entries();
        me.solver = SpdSolver::new("pore pressure", grid.len(), &pattern)?;
        Ok(me)
    }

    /// The lower-triangle entries, in the order [`PorePressure::values`] fills them: one per
    /// face joining two cells, then the diagonal.
    fn entries(&self) -> Vec<(usize, usize)> {
        let mut e: Vec<(usize, usize)> = self
            .faces
            .iter()
            .filter_map(|f| f.b.filter(|&b| b != f.a).map(|b| (f.a.max(b), f.a.min(b))))
            .collect();
        e.extend((0..self.grid.len()).map(|c| (c, c)));
        e
    }

    /// Whether face `f` is open (not blocked).
    fn open(f: &Face, blocked: Option<&Blocked>) -> bool {
        !blocked.is_some_and(|b| if f.x { b.u[f.index] } else { b.w[f.index] })
    }

    /// m of face `f`.
    fn mobility(f: &Face, inp: &PoreInput) -> f64 {
        if f.x {
            inp.mobility.0[f.index]
        } else {
            inp.mobility.1[f.index]
        }
    }

    /// q₀ of face `f`.
    fn explicit(f: &Face, inp: &PoreInput) -> f64 {
        if f.x {
            inp.explicit.0[f.index]
        } else {
            inp.explicit.1[f.index]
        }
    }

    /// Solves for p_e (`p`, Pa per cell) and the flux q on every face (`q`; 0 on walls and
    /// blocked faces).
    pub fn solve(
        &mut self,
        inp: &PoreInput,
        params: &SolverParams,
        p: &mut [f64],
        q: &mut Velocity,
    ) -> Result<SolveInfo, SolveError> {
        let g = self.grid;
        let n = g.len();
        if p.len() != n || inp.dilation.len() != n || inp.fixed.len() != n {
            return Err(SolveError::Setup(format!(
                "pore pressure: fields of the wrong length for {n} cells"
            )));
        }
        let area = g.cell_area();
        let mut diag = vec![0.0; n];
        let mut off = Vec::with_capacity(self.faces.len());
        let mut rhs: Vec<f64> = inp.dilation.iter().map(|d| -d * area).collect();
        if let Some(inflow) = inp.inflow {
            for (i, u) in inflow.iter().enumerate().take(g.nx) {
                rhs[g.idx(i, 0)] += u * g.dx;
            }
        }
        let fixed = |c: usize| inp.fixed[c];
        if let Some(k) = inp.stiffness {
            for (d, k) in diag.iter_mut().zip(k) {
                *d += area * k;
            }
        }
        for f in &self.faces {
            if f.b == Some(f.a) || !Self::open(f, inp.blocked) {
                continue; // a periodic cell facing itself, a wall or a blocked face
            }
            let a = Self::mobility(f, inp) * f.h_perp / f.h;
            // The explicit flux leaves a and enters b.
            let flux = Self::explicit(f, inp) * f.h_perp;
            rhs[f.a] -= flux;
            diag[f.a] += a;
            let Some(b) = f.b else {
                continue; // the open top: p_e = 0 at distance h
            };
            rhs[b] += flux;
            diag[b] += a;
            if let Some(v) = fixed(b) {
                rhs[f.a] += a * v;
            }
            if let Some(v) = fixed(f.a) {
                rhs[b] += a * v;
            }
        }
        // The off-diagonal values, in the order of `entries`.
        for f in self.faces.iter().filter(|f| f.b.is_some_and(|b| b != f.a)) {
            let b = f.b.unwrap_or(f.a);
            let coupled = fixed(f.a).is_none() && fixed(b).is_none();
            let a = if coupled && Self::open(f, inp.blocked) {
                Self::mobility(f, inp) * f.h_perp / f.h
            } else {
                0.0
            };
            off.push(-a);
        }
        let scale = diag
            .iter()
            .cloned()
            .fold(0.0_f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut any_fixed = false;
        for c in 0..n {
            if let Some(v) = fixed(c) {
                diag[c] = scale;
                rhs[c] = scale * v;
                any_fixed = true;
            }
        }
        if self.pin && !any_fixed {
            diag[0] += diag.iter().sum::<f64>() / n as f64;
        }
        off.extend(diag);
        self.solver.factor(&off)?;
        let info = self.solver.solve(&mut rhs, params)?;
        p.copy_from_slice(&rhs);
        // The fluxes.
        q.u.iter_mut().for_each(|v| *v = 0.0);
        q.w.iter_mut().for_each(|v| *v = 0.0);
        for f in &self.faces {
            if !Self::open(f, inp.blocked) {
                continue;
            }
            let pb = f.b.map_or(0.0, |b| p[b]);
            let flux = Self::explicit(f, inp) - Self::mobility(f, inp) * (pb - p[f.a]) / f.h;
            if f.x {
                q.u[f.index] = flux;
            } else {
                q.w[f.index] = flux;
            }
        }
        if self.periodic {
            // Face 0 is face nx.
            for k in 0..g.nz {
                q.u[g.idx_at(Location::FaceX, 0, k)] = q.u[g.idx_at(Location::FaceX, g.nx, k)];
            }
        }
        if let Some(inflow) = inp.inflow {
            for (i, &u) in inflow.iter().enumerate().take(g.nx) {
                q.w[g.idx_at(Location::FaceZ, i, 0)] = u;
            }
        }
        Ok(info)
    }
}
