//! The 2D (x, z) incompressible flow solver on a staggered MAC grid, shared by `continuum` and
//! `cfddem`.
//!
//! # Equations
//!
//! Variable density ρ(x, t) and viscosity η(x, t), both given by the caller at every step:
//!
//! ```text
//! ρ (∂u/∂t + u·∇u) = −∇p + ∇·(2η D) + ρ g + f,     D = ½(∇u + ∇uᵀ),
//! ∇·u = s,
//! ```
//!
//! with a body force per unit volume `f` (the grains' drag in CFD-DEM) and a divergence target
//! `s` (0 for an incompressible fluid; −∂φ/∂t / φ-type targets for the volume-averaged
//! equations of CFD-DEM).
//!
//! # Discretisation
//!
//! MAC grid on a [`Grid2`]: p, ρ and η at the cell centres ([`Location::Center`]), u on the x
//! faces ([`Location::FaceX`]), w on the z faces ([`Location::FaceZ`]), η also at the cell
//! corners (where the shear strain D_xz lives). One time step is a fixed sequence of stages,
//! named as in the equations (Basilisk's order):
//!
//! 1. `properties` (the caller): ρ at the centres, η at the centres and corners;
//! 2. [`advection`](fn@advection): u* = uⁿ − Δt (uⁿ·∇)uⁿ, explicit, limited second-order upwind;
//! 3. [`acceleration`]: u* += Δt (g + f/ρ_f − ∇pⁿ/ρ_f), explicit, on every open face
//!    (ρ_f the face density);
//! 4. [`viscous`]: ρ_f (u** − u*)/Δt = [∇·(2η D(u**))]_f, implicit, one coupled symmetric
//!    positive definite system for (u, w) solved by sparse Cholesky ([`sparse`]) or by
//!    multigrid-preconditioned CG ([`multigrid`]), as [`SolverMethod`] says;
//! 5. [`projection`]: ∇·(Δt/ρ_f ∇δp) = ∇·u** − s, then uⁿ⁺¹ = u** − Δt/ρ_f ∇δp and
//!    pⁿ⁺¹ = pⁿ + δp (incremental pressure correction: a fluid at hydrostatic rest stays
//!    exactly at rest, and a steady state is the exact steady discrete solution).
//!
//! Boundaries ([`boundary`]): walls with a Navier slip law (no-slip, free-slip and linearised
//! Coulomb friction are special cases), an open side (p = 0, stress-free) and periodicity in x.
//! Faces can also be blocked (internal walls, such as the gate in front of a granular column).
//!
//! Everything is deterministic: loops run in a fixed order and the sparse factorisations run
//! sequentially, so the result does not depend on the number of threads.
use crate::grid::{Grid2, Location};

pub mod advection;
pub mod boundary;
pub mod multigrid;
pub mod projection;
pub mod solver;
pub mod sparse;
pub mod temperature;
pub mod viscous;

pub use advection::{acceleration, advection, cfl_time_step, courant_step, Forces};
pub use boundary::{Blocked, Boundaries, Boundary, Slip, SlipMode};
pub use projection::{Partner, Projection, ProjectionInfo, ProjectionInput, ProjectionParams};
pub use solver::{Fluid, Properties, StepInfo, StepParams};
pub use sparse::{LinearSolver, SolveError, SolveInfo, SolverMethod, SolverParams, SpdSolver};
pub use viscous::{Viscous, ViscousInfo, ViscousInput, ViscousParams};

/// The staggered velocity: u on the x faces, w on the z faces (storage as
/// [`Grid2::idx_at`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Velocity {
    /// u (m/s) on the (nx + 1) × nz x faces.
    pub u: Vec<f64>,
    /// w (m/s) on the nx × (nz + 1) z faces.
    pub w: Vec<f64>,
}

impl Velocity {
    /// A fluid at rest on `grid`.
    pub fn zeros(grid: &Grid2) -> Velocity {
        Velocity {
            u: vec![0.0; grid.len_at(Location::FaceX)],
            w: vec![0.0; grid.len_at(Location::FaceZ)],
        }
    }

    /// Discrete divergence in cell (i, k): (u_{i+1,k} − u_{i,k})/dx + (w_{i,k+1} − w_{i,k})/dz
    /// (1/s).
    pub fn divergence(&self, grid: &Grid2, i: usize, k: usize) -> f64 {
        let u = |i, k| self.u[grid.idx_at(Location::FaceX, i, k)];
        let w = |i, k| self.w[grid.idx_at(Location::FaceZ, i, k)];
        (u(i + 1, k) - u(i, k)) / grid.dx + (w(i, k + 1) - w(i, k)) / grid.dz
    }

    /// Largest |u| and largest |w| (m/s); NaN if any component is NaN.
    pub fn max_speeds(&self) -> (f64, f64) {
        let max = |v: &[f64]| {
            v.iter().fold(0.0_f64, |m, &x| {
                if x.is_nan() || m.is_nan() {
                    f64::NAN
                } else {
                    m.max(x.abs())
                }
            })
        };
        (max(&self.u), max(&self.w))
    }

    /// The velocity at the centre of cell (i, k): the mean of its two u faces and of its two
    /// w faces.
    pub fn at_centre(&self, grid: &Grid2, i: usize, k: usize) -> (f64, f64) {
        let u = |i, k| self.u[grid.idx_at(Location::FaceX, i, k)];
        let w = |i, k| self.w[grid.idx_at(Location::FaceZ, i, k)];
        (0.5 * (u(i, k) + u(i + 1, k)), 0.5 * (w(i, k) + w(i, k + 1)))
    }

    /// [`Velocity::at_centre`] of every cell, as (u, w) in [`Grid2::idx`] order.
    pub fn centres(&self, grid: &Grid2) -> (Vec<f64>, Vec<f64>) {
        let mut u = vec![0.0; grid.len()];
        let mut w = vec![0.0; grid.len()];
        for k in 0..grid.nz {
            for i in 0..grid.nx {
                (u[grid.idx(i, k)], w[grid.idx(i, k)]) = self.at_centre(grid, i, k);
            }
        }
        (u, w)
    }
}

/// The face densities ρ_f from the cell densities ρ_c: the mean of the two cells a face
/// separates; a boundary face takes its one cell's value (across a periodic boundary, the
/// mean of the two cells it joins).
pub fn face_densities(grid: &Grid2, bc: &Boundaries, rho: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (nx, nz) = (grid.nx, grid.nz);
    let mut rx = vec![0.0; grid.len_at(Location::FaceX)];
    for k in 0..nz {
        for i in 0..=nx {
            let left = if i > 0 {
                Some(rho[grid.idx(i - 1, k)])
            } else if bc.periodic_x() {
                Some(rho[grid.idx(nx - 1, k)])
            } else {
                None
            };
            let right = if i < nx {
                Some(rho[grid.idx(i, k)])
            } else if bc.periodic_x() {
                Some(rho[grid.idx(0, k)])
            } else {
                None
            };
            rx[grid.idx_at(Location::FaceX, i, k)] = mean_of(left, right);
        }
    }
    let mut rz = vec![0.0; grid.len_at(Location::FaceZ)];
    for k in 0..=nz {
        for i in 0..nx {
            let below = (k > 0).then(|| rho[grid.idx(i, k - 1)]);
            let above = (k < nz).then(|| rho[grid.idx(i, k)]);
            rz[grid.idx_at(Location::FaceZ, i, k)] = mean_of(below, above);
        }
    }
    (rx, rz)
}

fn mean_of(a: Option<f64>, b: Option<f64>) -> f64 {
    match (a, b) {
        (Some(a), Some(b)) => 0.5 * (a + b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 0.0,
    }
}

/// Folds `f` over the values of the cells that touch each corner (i, k) (x = i dx,
/// z = k dz): four inside, two on a side, one at a domain corner; with periodic x the cells
/// across the boundary count. Returns one value per corner, storage (nx + 1) × (nz + 1),
/// index `k * (nx + 1) + i`.
pub fn fold_corners(
    grid: &Grid2,
    bc: &Boundaries,
    cell: &[f64],
    init: f64,
    f: impl Fn(f64, f64) -> f64,
) -> Vec<f64> {
    let (nx, nz) = (grid.nx, grid.nz);
    let mut out = vec![init; (nx + 1) * (nz + 1)];
    for k in 0..=nz {
        for i in 0..=nx {
            let mut acc = init;
            for kk in [k.wrapping_sub(1), k] {
                if kk >= nz {
                    continue;
                }
                for ii in [i as isize - 1, i as isize] {
                    let ii = if bc.periodic_x() {
                        ii.rem_euclid(nx as isize) as usize
                    } else if ii < 0 || ii >= nx as isize {
                        continue;
                    } else {
                        ii as usize
                    };
                    acc = f(acc, cell[grid.idx(ii, kk)]);
                }
            }
            out[k * (nx + 1) + i] = acc;
        }
    }
    out
}

/// The corner viscosities from the cell viscosities: the harmonic mean of the cells that
/// touch each corner ([`fold_corners`]). The harmonic mean is the viscosity of layers in
/// series: a shear stress carried across a jump of viscosity sees the weaker layer, as it
/// should.
pub fn corner_viscosity_harmonic(grid: &Grid2, bc: &Boundaries, eta: &[f64]) -> Vec<f64> {
    let count = fold_corners(grid, bc, eta, 0.0, |n, _| n + 1.0);
    let inverse = fold_corners(grid, bc, eta, 0.0, |s, e| s + 1.0 / e);
    count.iter().zip(&inverse).map(|(n, s)| n / s).collect()
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn harmonic_corners_and_face_densities() {
        let g = Grid2::new(2.0, 1.0, 1.0);
        let bc = Boundaries::closed_box();
        let eta = [1.0, 3.0];
        let n = corner_viscosity_harmonic(&g, &bc, &eta);
        // Corner (1, 0) on the floor between the two cells: 2 / (1 + 1/3) = 1.5.
        assert!((n[1] - 1.5).abs() < 1e-15);
        assert!((n[0] - 1.0).abs() < 1e-15 && (n[2] - 3.0).abs() < 1e-15);
        let (rx, rz) = face_densities(&g, &bc, &[2.0, 4.0]);
        assert_eq!(rx, vec![2.0, 3.0, 4.0]);
        assert_eq!(rz, vec![2.0, 4.0, 2.0, 4.0]);
        let p = Boundaries::periodic_channel();
        let (rx, _) = face_densities(&g, &p, &[2.0, 4.0]);
        assert_eq!(rx, vec![3.0, 3.0, 3.0]);
    }
}
