//! The volume-averaged fluid of unresolved CFD-DEM on the 2D (x, z) coupling grid, built on
//! the shared MAC solver [`grainlab::fluid`].
//!
//! # Equations (the seed lecture's, ε the fluid fraction, u the superficial velocity)
//!
//! ```text
//! ∂ε/∂t + ∇·u = 0
//! ∂(ρ_f u)/∂t + ∇·(ρ_f u u/ε) = −ε ∇p + ∇·(2η ε D(u/ε)) + f + ε ρ_f g
//! ```
//!
//! with f the grains' reaction force density (N/m³): minus the drag (and added mass) of the
//! grains, deposited with the coupling kernel and divided by the slab width
//! ([`crate::coupling::PressureForm::FluidFraction`]: with −ε∇p in the fluid equation, the
//! grains' share (1 − ε)∇p of the pressure force is their −V∇p, so it is not in f).
//!
//! # What is implemented (how the equations map onto [`Fluid::step`])
//!
//! The solver integrates ρ* (∂u/∂t + u·∇u) = −∇p + ∇·(2η D(u)) + s_f with ∇·u = s. Dividing
//! the momentum equation above by ε gives that form with
//!
//! - density ρ* = ρ_f/ε per cell (so the face density is ρ_f · mean(1/ε); write ε_f for
//!   1/mean(1/ε) on a face);
//! - gravity 0 in the solver, and the body source on each face s_f = f_f/ε_f + ρ_f g: the
//!   acceleration stage then adds Δt (s_f − ∇p)/ρ* = Δt (f + ε_f ρ_f g − ε_f ∇p)/ρ_f, which is
//!   the seed's −ε∇pⁿ⁺¹ weighting (the projection's Δt/ρ* ∇δp is ε_f Δt/ρ_f ∇δp too), and
//!   ε ρ_f g survives;
//! - advection (ρ_f/ε) u·∇u: the seed's ∇·(ρ_f u u/ε) where ε is uniform (∇ε terms dropped);
//! - viscous term ∇·(2η D(u)) with the fluid's η, i.e. ε ∇·(2η D(u)) in the ε-weighted
//!   equation: the seed's ∇·(2ηε D(u/ε)) where ε is uniform, times ε (Brinkman-type
//!   weighting). In a packed bed the viscous stress is negligible against the drag (Darcy
//!   number (d/L)² ≪ 1), so this choice does not enter the validations;
//! - the reaction's implicit part (Patankar coupling, [`MomentumSource::drag`]): f = E − B u_f
//!   with u_f = u/ε_f the new interstitial velocity, so s_f gets E/ε_f and the solver's
//!   implicit drag K = B/ε_f² ([`grainlab::fluid::Properties::drag`]); with the explicit
//!   coupling B = 0 and f is the reaction at the old velocity;
//! - the divergence target s = −(εⁿ⁺¹ − εⁿ)/Δt_c per cell (the fluid continuity equation):
//!   grains that leave a cell let fluid in.
//!
//! A fluid at rest with grains at rest: s_f = ρ_f g on every face and the discrete pressure is
//! exactly hydrostatic; the grains read ∇p = ρ_f g (Archimedes) from [`VolumeAveragedFluid::sampled`].
//!
//! The fluid fraction is ε = max(1 − φ_s, [`EPS_MIN`]), φ_s = Σ_i V_i w_c(x_i)/W the solid
//! fraction deposited with the coupling kernel (W the slab width): the clamp only acts where a
//! cell holds more grain volume than a packing can (a cell kernel with cells near one grain
//! diameter).
pub mod coupled;

use crate::coupling::MomentumSource;
use crate::particles::Particles;
pub use coupled::{Immersed, Timing};
use grainlab::fluid::{
    Boundaries, Fluid, Properties, Slip, SolveError, SolverParams, StepInfo, StepParams,
};
use grainlab::grid::{Grid2, Location};
use grainlab::kernel::{deposit, Kernel};
use grainlab::{Error, Result};

/// Smallest fluid fraction the fluid accepts (see the module doc).
pub const EPS_MIN: f64 = 0.2;

/// The solid fraction φ_s = Σ_i V_i w_c(x_i) / W per cell of `grid` (W = `slab_width`).
pub fn solid_fraction(
    grid: &Grid2,
    kernel: &dyn Kernel,
    slab_width: f64,
    p: &Particles,
) -> Vec<f64> {
    let xs: Vec<f64> = p.x.iter().map(|x| x.x).collect();
    let zs: Vec<f64> = p.x.iter().map(|x| x.z).collect();
    let vol: Vec<f64> = (0..p.len()).map(|i| p.volume(i)).collect();
    let mut out = vec![0.0; grid.len()];
    deposit(grid, kernel, &xs, &zs, &vol, &mut out);
    out.iter_mut().for_each(|o| *o /= slab_width);
    out
}

/// ε = max(1 − φ_s, [`EPS_MIN`]) (and ≤ 1) per cell.
pub fn fluid_fraction(phi_s: &[f64]) -> Vec<f64> {
    phi_s
        .iter()
        .map(|&f| (1.0 - f).clamp(EPS_MIN, 1.0))
        .collect()
}

/// Cell-centred fields for [`crate::coupling::GridFluid`].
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
}

fn solve_err(e: SolveError) -> Error {
    Error::Unsupported(format!("CFD-DEM fluid solver: {e}"))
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
        let fluid = Fluid::new(grid, bc).map_err(solve_err)?;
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
        };
        let solver = f.solver;
        f.fluid
            .hydrostatic_pressure(&props, &solver)
            .map_err(solve_err)?;
        f.p_hydrostatic = f.fluid.p.clone();
        Ok(f)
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
        grainlab::fluid::face_densities(&self.fluid.grid, &self.fluid.bc, &inv)
    }

    /// The face source s_f = f_f/ε_f + ρ_f g (N/m³), f_f the mean of the cells' f.
    fn face_source(&self, f: &MomentumSource) -> (Vec<f64>, Vec<f64>) {
        let g = &self.fluid.grid;
        let (ix, iz) = self.inv_eps_faces();
        // face_densities is the face mean of any cell field.
        let (fx, _) = grainlab::fluid::face_densities(g, &self.fluid.bc, &f.x);
        let (_, fz) = grainlab::fluid::face_densities(g, &self.fluid.bc, &f.z);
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
        let (bx, bz) = grainlab::fluid::face_densities(&self.fluid.grid, &self.fluid.bc, &f.drag);
        let k = |b: Vec<f64>, i: Vec<f64>| b.iter().zip(&i).map(|(b, i)| b * i * i).collect();
        (k(bx, ix), k(bz, iz))
    }

    /// One fluid step of `dt` (s): the fluid fraction becomes `eps_new`, the divergence target
    /// is −(eps_new − ε)/dt, and `f` is the grains' reaction force density per cell.
    pub fn step(&mut self, eps_new: Vec<f64>, f: &MomentumSource, dt: f64) -> Result<StepInfo> {
        self.step_with_inflow(eps_new, f, dt, None)
    }

    /// [`VolumeAveragedFluid::step`] with an extra divergence target per cell (1/s), a
    /// volume source of fluid (an imposed flow through a bed: U/dz in the floor cells).
    pub fn step_with_inflow(
        &mut self,
        eps_new: Vec<f64>,
        f: &MomentumSource,
        dt: f64,
        inflow: Option<&[f64]>,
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
        self.eps = eps_new;
        let rho_c = self.density();
        let (sx, sz) = self.face_source(f);
        // The face coefficients only when the reaction has an implicit part.
        let k = f.drag.iter().any(|&b| b != 0.0).then(|| self.face_drag(f));
        let props = Properties {
            rho: &rho_c,
            eta_centre: &self.eta_centre,
            eta_corner: &self.eta_corner,
            slip: &self.slip,
            gravity: (0.0, 0.0),
            source: Some((&sx, &sz)),
            target: Some(&target),
            blocked: None,
            drag: k.as_ref().map(|(x, z)| (x.as_slice(), z.as_slice())),
        };
        let params = StepParams {
            dt,
            viscous: self.solver,
            projection: self.solver,
            advect: self.advect,
        };
        let info = self.fluid.step(&params, &props).map_err(solve_err)?;
        let (a, b) = self.fluid.vel.max_speeds();
        if !(a.is_finite() && b.is_finite()) {
            return Err(Error::NonFinite {
                what: "fluid velocity".into(),
                location: "the coupling grid".into(),
                time: f64::NAN,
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
        let open_top = self.fluid.bc.top == grainlab::fluid::Boundary::Open;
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
