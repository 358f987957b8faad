//! The volume-averaged fluid of the two-phase equations on a 2D (x, z) grid, built on the
//! shared MAC solver [`crate::fluid`] (the equations and how they map onto
//! [`crate::fluid::Fluid::step`] are in the [module doc](super)).
//!
//! A failure of the solver is an [`Error::Solver`] naming the stage, the cell or face and the
//! simulated time ([`VolumeAveragedFluid::time`]); a failed step leaves the fluid in its last
//! good state.
use super::{solver_failure, MomentumSource};
use crate::fluid::{
    Boundaries, Boundary, Fluid, Partner, Properties, Slip, SolveError, SolverParams, StepInfo,
    StepParams,
};
use crate::grid::{Grid2, Location};
use crate::{Error, Result};

/// The grid the volume-averaged fluid lives on, as its errors name it.
const GRID_NAME: &str = "coupling grid";

/// Cell-centred fields the grains read (the DEM's `coupling::GridFluid`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    /// Interstitial velocity u/ε along x (m/s).
    pub uf: Vec<f64>,
    /// Interstitial velocity w/ε along z (m/s).
    pub wf: Vec<f64>,
    /// ∂p/∂x (Pa/m), hydrostatic part included.
    pub dpdx: Vec<f64>,
    /// ∂p/∂z (Pa/m), hydrostatic part included.
    pub dpdz: Vec<f64>,
}

/// How the grains' superficial flux answers a pressure increment δp over the next coupling
/// interval, per cell (the mixture-continuity projection, [`crate::fluid::projection`]):
/// δU_s = −M ∇δp + D δu_f, δu_f the interstitial fluid velocity's change. For grains held
/// over the interval by a Patankar force (drag implicit), grain i moves by
/// −V_i Δt/(m_i + β_i Δt) ∇δp + β_i Δt/(m_i + β_i Δt) δu_f, so
///
/// M = Σ_i V_i² Δt/(m_i + β_i Δt) w/W,    D = Σ_i V_i β_i Δt/(m_i + β_i Δt) w/W
///
/// (w/W the coupling kernel over the slab). Contacts, which hold grains back, are left out:
/// the projection over-estimates the grains' answer, so the remaining mismatch decays over
/// the next intervals instead of growing (docs/cfddem.md, "Where Patankar fails").
#[derive(Debug, Clone, PartialEq)]
pub struct GrainResponse {
    /// M per cell (m² Pa⁻¹ s⁻¹).
    pub mobility: Vec<f64>,
    /// D per cell (dimensionless, at most the solid fraction).
    pub entrained: Vec<f64>,
}

/// The fluid with its fluid fraction, properties and solver parameters.
pub struct VolumeAveragedFluid {
    /// The MAC solver's state (superficial velocity, pressure).
    pub fluid: Fluid,
    /// Fluid density ρ_f (kg/m³).
    pub rho: f64,
    /// Fluid viscosity η (Pa s).
    pub eta: f64,
    /// Gravity along z (m/s², negative downwards).
    pub gz: f64,
    /// Fluid fraction ε per cell at the current time.
    pub eps: Vec<f64>,
    /// The discrete hydrostatic pressure of the box (Pa), for the excess pore pressure.
    pub p_hydrostatic: Vec<f64>,
    /// Wall slip of the fluid (no-slip by default).
    pub slip: Slip,
    eta_centre: Vec<f64>,
    eta_corner: Vec<f64>,
    /// Whether momentum is advected.
    pub advect: bool,
    /// Solver tolerances.
    pub solver: SolverParams,
    /// Simulated time of the current state (s): 0 at construction, advanced by each step; the
    /// caller may set it (a coupled run keeps it on the grains' clock).
    pub time: f64,
}

impl VolumeAveragedFluid {
    /// A fluid at hydrostatic rest on `grid` (walls left, right and below, no-slip; open top)
    /// with fluid fraction `eps`.
    pub fn new(grid: &Grid2, rho: f64, eta: f64, gz: f64, eps: Vec<f64>) -> Result<Self> {
        Self::with_boundaries(grid, &Boundaries::open_box(), rho, eta, gz, eps)
    }

    /// As [`VolumeAveragedFluid::new`] with other boundaries.
    pub fn with_boundaries(
        grid: &Grid2,
        bc: &Boundaries,
        rho: f64,
        eta: f64,
        gz: f64,
        eps: Vec<f64>,
    ) -> Result<Self> {
        if eps.len() != grid.len() {
            return Err(Error::Unsupported(format!(
                "CFD-DEM fluid: {} fluid fractions for {} cells",
                eps.len(),
                grid.len()
            )));
        }
        let fluid = Fluid::new(grid, bc).map_err(|e| Error::Solver {
            stage: "fluid solver set-up".into(),
            location: format!("the {GRID_NAME} ({} x {} cells)", grid.nx, grid.nz),
            time: 0.0,
            message: e.to_string(),
        })?;
        let mut f = VolumeAveragedFluid {
            fluid,
            rho,
            eta,
            gz,
            eps,
            p_hydrostatic: Vec::new(),
            slip: Slip::no_slip(grid),
            eta_centre: vec![eta; grid.len()],
            eta_corner: vec![eta; (grid.nx + 1) * (grid.nz + 1)],
            advect: true,
            solver: SolverParams::default(),
            time: 0.0,
        };
        let rho_c = f.density();
        let zero = MomentumSource::zeros(grid.len());
        let (sx, sz) = f.face_source(&zero);
        let props = Properties {
            rho: &rho_c,
            eta_centre: &f.eta_centre,
            eta_corner: &f.eta_corner,
            slip: &f.slip,
            gravity: (0.0, 0.0),
            source: Some((&sx, &sz)),
            target: None,
            blocked: None,
            drag: None,
            partner: None,
        };
        let solver = f.solver;
        if let Err(e) = f.fluid.hydrostatic_pressure(&props, &solver) {
            return Err(f.failure(&e));
        }
        f.p_hydrostatic = f.fluid.p.clone();
        Ok(f)
    }

    /// `e` from the solver, in a step that started at [`VolumeAveragedFluid::time`].
    fn failure(&self, e: &SolveError) -> Error {
        solver_failure(&self.fluid, e, self.time, GRID_NAME)
    }

    /// The grid.
    pub fn grid(&self) -> &Grid2 {
        &self.fluid.grid
    }

    /// ρ* = ρ_f/ε per cell.
    fn density(&self) -> Vec<f64> {
        self.eps.iter().map(|e| self.rho / e).collect()
    }

    /// 1/ε_f on the faces: the mean of 1/ε over the cells a face separates (the solver's face
    /// density divided by ρ_f).
    fn inv_eps_faces(&self) -> (Vec<f64>, Vec<f64>) {
        let inv: Vec<f64> = self.eps.iter().map(|e| 1.0 / e).collect();
        crate::fluid::face_densities(&self.fluid.grid, &self.fluid.bc, &inv)
    }

    /// The face source s_f = f_f/ε_f + ρ_f g (N/m³), f_f the mean of the cells' f.
    fn face_source(&self, f: &MomentumSource) -> (Vec<f64>, Vec<f64>) {
        let g = &self.fluid.grid;
        let (ix, iz) = self.inv_eps_faces();
        // face_densities is the face mean of any cell field.
        let (fx, _) = crate::fluid::face_densities(g, &self.fluid.bc, &f.x);
        let (_, fz) = crate::fluid::face_densities(g, &self.fluid.bc, &f.z);
        let sx = fx.iter().zip(&ix).map(|(f, i)| f * i).collect();
        let sz = fz
            .iter()
            .zip(&iz)
            .map(|(f, i)| f * i + self.rho * self.gz)
            .collect();
        (sx, sz)
    }

    /// The implicit drag on the faces, K = B_f/ε_f² (kg m⁻³ s⁻¹) on the superficial velocity:
    /// the reaction −B u_f = −B u/ε_f divided by ε_f as the rest of the equation.
    fn face_drag(&self, f: &MomentumSource) -> (Vec<f64>, Vec<f64>) {
        let (ix, iz) = self.inv_eps_faces();
        let (bx, bz) = crate::fluid::face_densities(&self.fluid.grid, &self.fluid.bc, &f.drag);
        let k = |b: Vec<f64>, i: Vec<f64>| b.iter().zip(&i).map(|(b, i)| b * i * i).collect();
        (k(bx, ix), k(bz, iz))
    }

    /// The grains' answer on the faces, in the solver's superficial variables: M_f the face
    /// mean of M, and E = D_f/ε_f (the grains follow the interstitial velocity u/ε_f).
    fn partner_faces(&self, r: &GrainResponse) -> [Vec<f64>; 4] {
        let (g, bc) = (&self.fluid.grid, &self.fluid.bc);
        let (mu, mw) = crate::fluid::face_densities(g, bc, &r.mobility);
        let (du, dw) = crate::fluid::face_densities(g, bc, &r.entrained);
        let (iu, iw) = self.inv_eps_faces();
        let times = |a: Vec<f64>, b: Vec<f64>| a.iter().zip(&b).map(|(a, b)| a * b).collect();
        [mu, mw, times(du, iu), times(dw, iw)]
    }

    /// One fluid step of `dt` (s): the fluid fraction becomes `eps_new`, the divergence target
    /// is −(eps_new − ε)/dt, and `f` is the grains' reaction force density per cell.
    pub fn step(&mut self, eps_new: Vec<f64>, f: &MomentumSource, dt: f64) -> Result<StepInfo> {
        self.step_with_inflow(eps_new, f, dt, None)
    }

    /// [`VolumeAveragedFluid::step`] with an extra divergence target per cell (1/s), a
    /// volume source of fluid (an imposed flow through a bed: U/dz in the floor cells).
    ///
    /// On success [`VolumeAveragedFluid::time`] advances by `dt`. A failure of the solver is
    /// an [`Error::Solver`] (stage, cell or face, the time the step started), a non-finite
    /// velocity after the step an [`Error::NonFinite`] naming the first face concerned; either
    /// way the fluid keeps its state from before the step.
    pub fn step_with_inflow(
        &mut self,
        eps_new: Vec<f64>,
        f: &MomentumSource,
        dt: f64,
        inflow: Option<&[f64]>,
    ) -> Result<StepInfo> {
        self.step_mixture(eps_new, f, dt, inflow, None)
    }

    /// [`VolumeAveragedFluid::step_with_inflow`] with, if `grains` is given, the
    /// mixture-continuity projection: the pressure increment is shared by the fluid and the
    /// grains' expected answer ([`GrainResponse`]), so that the porosity–pressure loop of the
    /// coupled run does not amplify (docs/cfddem.md).
    pub fn step_mixture(
        &mut self,
        eps_new: Vec<f64>,
        f: &MomentumSource,
        dt: f64,
        inflow: Option<&[f64]>,
        grains: Option<&GrainResponse>,
    ) -> Result<StepInfo> {
        let g = self.fluid.grid;
        if eps_new.len() != g.len() || f.x.len() != g.len() || f.z.len() != g.len() {
            return Err(Error::Unsupported(format!(
                "CFD-DEM fluid: fields of the wrong length for {} cells",
                g.len()
            )));
        }
        let target: Vec<f64> = eps_new
            .iter()
            .zip(&self.eps)
            .enumerate()
            .map(|(c, (n, o))| -(n - o) / dt + inflow.and_then(|q| q.get(c)).unwrap_or(&0.0))
            .collect();
        let eps_old = std::mem::replace(&mut self.eps, eps_new);
        let (vel_old, p_old) = (self.fluid.vel.clone(), self.fluid.p.clone());
        let info = self.solve(f, &target, dt, grains);
        if info.is_err() {
            self.eps = eps_old;
            self.fluid.vel = vel_old;
            self.fluid.p = p_old;
        } else {
            self.time += dt;
        }
        info
    }

    /// The solver step of [`VolumeAveragedFluid::step_with_inflow`] with the new fluid fraction
    /// already in place and the divergence target `target`.
    fn solve(
        &mut self,
        f: &MomentumSource,
        target: &[f64],
        dt: f64,
        grains: Option<&GrainResponse>,
    ) -> Result<StepInfo> {
        let rho_c = self.density();
        let (sx, sz) = self.face_source(f);
        // The face coefficients only when the reaction has an implicit part.
        let k = f.drag.iter().any(|&b| b != 0.0).then(|| self.face_drag(f));
        let partner = grains.map(|r| self.partner_faces(r));
        let props = Properties {
            rho: &rho_c,
            eta_centre: &self.eta_centre,
            eta_corner: &self.eta_corner,
            slip: &self.slip,
            gravity: (0.0, 0.0),
            source: Some((&sx, &sz)),
            target: Some(target),
            blocked: None,
            drag: k.as_ref().map(|(x, z)| (x.as_slice(), z.as_slice())),
            partner: partner.as_ref().map(|[mu, mw, eu, ew]| Partner {
                mobility: (mu, mw),
                entrained: (eu, ew),
            }),
        };
        let params = StepParams {
            dt,
            viscous: self.solver,
            projection: self.solver,
            advect: self.advect,
        };
        let info = match self.fluid.step(&params, &props) {
            Ok(info) => info,
            Err(e) => return Err(self.failure(&e)),
        };
        let (a, b) = self.fluid.vel.max_speeds();
        if !(a.is_finite() && b.is_finite()) {
            let g = &self.fluid.grid;
            let first = |v: &[f64], loc: Location, what: &str| {
                let j = v.iter().position(|x| !x.is_finite())?;
                let ni = g.shape(loc).0;
                Some(format!(
                    "{what} ({}, {}) of the {GRID_NAME}",
                    j % ni,
                    j / ni
                ))
            };
            let location = first(&self.fluid.vel.u, Location::FaceX, "x face")
                .or_else(|| first(&self.fluid.vel.w, Location::FaceZ, "z face"))
                .unwrap_or_else(|| format!("the {GRID_NAME}"));
            return Err(Error::NonFinite {
                what: "fluid velocity".into(),
                location,
                time: self.time + dt,
            });
        }
        Ok(info)
    }

    /// The fields the grains read: interstitial velocity (cell-centred mean of the faces
    /// divided by ε) and the pressure gradient at the centres (mean of the face gradients on
    /// the cell's open faces; the open top's face gradient is (0 − p)/(dz/2), as the
    /// solver's p = 0 there).
    pub fn sampled(&self) -> Sampled {
        let g = &self.fluid.grid;
        let (nx, nz) = (g.nx, g.nz);
        let p = &self.fluid.p;
        let periodic = self.fluid.bc.periodic_x();
        let open_top = self.fluid.bc.top == Boundary::Open;
        let n = g.len();
        let mut s = Sampled {
            uf: vec![0.0; n],
            wf: vec![0.0; n],
            dpdx: vec![0.0; n],
            dpdz: vec![0.0; n],
        };
        for k in 0..nz {
            for i in 0..nx {
                let c = g.idx(i, k);
                let (u, w) = self.fluid.vel.at_centre(g, i, k);
                s.uf[c] = u / self.eps[c];
                s.wf[c] = w / self.eps[c];
                // x faces
                let mut gx = Vec::with_capacity(2);
                if i > 0 {
                    gx.push((p[c] - p[g.idx(i - 1, k)]) / g.dx);
                } else if periodic {
                    gx.push((p[c] - p[g.idx(nx - 1, k)]) / g.dx);
                }
                if i + 1 < nx {
                    gx.push((p[g.idx(i + 1, k)] - p[c]) / g.dx);
                } else if periodic {
                    gx.push((p[g.idx(0, k)] - p[c]) / g.dx);
                }
                s.dpdx[c] = mean(&gx);
                let mut gz = Vec::with_capacity(2);
                if k > 0 {
                    gz.push((p[c] - p[g.idx(i, k - 1)]) / g.dz);
                }
                if k + 1 < nz {
                    gz.push((p[g.idx(i, k + 1)] - p[c]) / g.dz);
                } else if open_top {
                    gz.push((0.0 - p[c]) / (0.5 * g.dz));
                }
                s.dpdz[c] = mean(&gz);
            }
        }
        s
    }

    /// Mean excess pressure p − p_hydrostatic (Pa) over the floor cells whose centre is at
    /// x ≤ `x_max` (at least the first cell).
    pub fn basal_excess(&self, x_max: f64) -> f64 {
        let g = &self.fluid.grid;
        let mut sum = 0.0;
        let mut n = 0.0;
        for i in 0..g.nx {
            if i == 0 || g.xc(i) <= x_max {
                let c = g.idx(i, 0);
                sum += self.fluid.p[c] - self.p_hydrostatic[c];
                n += 1.0;
            }
        }
        sum / n
    }

    /// The superficial velocity at the cell centres (u, w) (m/s).
    pub fn superficial_centres(&self) -> (Vec<f64>, Vec<f64>) {
        self.fluid.vel.centres(&self.fluid.grid)
    }

    /// The vertical superficial velocity on the z face (i, k) (m/s).
    pub fn w_face(&self, i: usize, k: usize) -> f64 {
        self.fluid.vel.w[self.fluid.grid.idx_at(Location::FaceZ, i, k)]
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fluid_at_rest_in_a_bed_stays_hydrostatic() {
        let g = Grid2::new(0.03, 0.06, 0.006);
        let eps: Vec<f64> = (0..g.len())
            .map(|c| if c / g.nx < 5 { 0.4 } else { 1.0 })
            .collect();
        let mut f = VolumeAveragedFluid::new(&g, 1000.0, 1e-3, -9.81, eps.clone()).unwrap();
        let zero = MomentumSource::zeros(g.len());
        for _ in 0..20 {
            f.step(eps.clone(), &zero, 1e-3).unwrap();
        }
        let (a, b) = f.fluid.vel.max_speeds();
        assert!(a < 1e-12 && b < 1e-12, "{a} {b}");
        let s = f.sampled();
        for c in 0..g.len() {
            assert!((s.dpdz[c] + 9810.0).abs() < 1e-6, "cell {c}: {}", s.dpdz[c]);
            assert!(s.dpdx[c].abs() < 1e-6);
        }
        // p = ρ g (H − z) at the centres.
        for k in 0..g.nz {
            let want = 9810.0 * (0.06 - g.zc(k));
            assert!((f.fluid.p[g.idx(1, k)] - want).abs() < 1e-6 * want.max(1.0));
        }
        assert!(f.basal_excess(0.01).abs() < 1e-6);
    }
}
