//! The mobility of the interstitial fluid relative to the grains on the faces of the grid,
//! from the drag law of the case (`[coupling] drag`, the same [`grainlab::closures`] law as
//! `cfddem`) with the relative inertia taken implicitly (Patankar's partial elimination).
//!
//! The fluid's momentum balance relative to the grains, with the drag per unit volume
//! β (u_f − u_s), β = n β_i, n = φ / (π d³/6) grains per unit volume and β_i the law's
//! coefficient at the fluid fraction 1 − φ and the slip of the previous step:
//!
//! ```text
//! (1 − φ) ρ_f (wⁿ⁺¹ − wⁿ)/Δt = −(1 − φ) G − β wⁿ⁺¹,     w = u_f − u_s,
//! ```
//!
//! G the driving gradient (the pore-pressure gradient plus what the mixture's acceleration
//! leaves to the fluid, [`super`]). For the Darcy flux q = (1 − φ) w this is
//!
//! ```text
//! qⁿ⁺¹ = m (ρ_f qⁿ / ((1 − φ) Δt) − G),     m = (1 − φ)² / ((1 − φ) ρ_f/Δt + β),
//! ```
//!
//! finite at any β: where the drag relaxation time τ = (1 − φ) ρ_f/β is short against Δt
//! this is Darcy's law q = −(1 − φ)²/β G (k/η_f = (1 − φ)²/β), where it is long the fluid's
//! own inertia; in clear fluid (φ = 0) m = Δt/ρ_f, the fluid's projection.
use grainlab::closures::{DragInput, DragLaw};
use grainlab::fluid::{Boundaries, Velocity};
use grainlab::grid::{Grid2, Location};
use grainlab::twophase::EPS_MIN;

/// The fluid and grain constants the mobility needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    /// Grain diameter d (m).
    pub diameter: f64,
    /// Fluid density ρ_f (kg/m³).
    pub fluid_density: f64,
    /// Fluid viscosity η_f (Pa s).
    pub fluid_viscosity: f64,
}

impl Medium {
    /// β = n β_i (kg m⁻³ s⁻¹) at solid fraction φ and interstitial slip speed |w|.
    pub fn drag_per_volume(&self, law: &dyn DragLaw, phi: f64, slip: f64) -> f64 {
        if phi <= 0.0 {
            return 0.0;
        }
        let d = self.diameter;
        let n = phi / (std::f64::consts::PI / 6.0 * d * d * d);
        n * law.beta(&DragInput {
            diameter: d,
            fluid_density: self.fluid_density,
            viscosity: self.fluid_viscosity,
            fluid_fraction: (1.0 - phi).max(EPS_MIN),
            slip,
        })
    }

    /// m = (1 − φ)² / ((1 − φ) ρ_f/Δt + β) (m² Pa⁻¹ s⁻¹).
    pub fn mobility(&self, law: &dyn DragLaw, phi: f64, slip: f64, dt: f64) -> f64 {
        let eps = (1.0 - phi).max(EPS_MIN);
        eps * eps / (eps * self.fluid_density / dt + self.drag_per_volume(law, phi, slip))
    }

    /// The drag relaxation time τ = (1 − φ) ρ_f / β (s) at zero slip (∞ without grains).
    pub fn relaxation_time(&self, law: &dyn DragLaw, phi: f64) -> f64 {
        let beta = self.drag_per_volume(law, phi, 0.0);
        (1.0 - phi).max(EPS_MIN) * self.fluid_density / beta
    }
}

/// The solid fraction of each face: the mean of the cells it separates (a boundary face, its
/// one cell's; across a periodic boundary the two cells it joins).
pub fn face_fractions(grid: &Grid2, bc: &Boundaries, phi: &[f64]) -> (Vec<f64>, Vec<f64>) {
    grainlab::fluid::face_densities(grid, bc, phi)
}

/// The mobility m on every x and z face at the face solid fractions `phi_f` and the slip of
/// the Darcy flux `q` of the previous step, |w| = |q|/(1 − φ).
pub fn face_mobility(
    grid: &Grid2,
    phi_f: &(Vec<f64>, Vec<f64>),
    q: &Velocity,
    medium: &Medium,
    law: &dyn DragLaw,
    dt: f64,
) -> (Vec<f64>, Vec<f64>) {
    let on = |phi: &[f64], q: &[f64]| -> Vec<f64> {
        phi.iter()
            .zip(q)
            .map(|(&p, &q)| medium.mobility(law, p, q.abs() / (1.0 - p).max(EPS_MIN), dt))
            .collect()
    };
    debug_assert_eq!(phi_f.0.len(), grid.len_at(Location::FaceX));
    (on(&phi_f.0, &q.u), on(&phi_f.1, &q.w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use grainlab::closures::{reference, Gidaspow};

    /// In a dense bed the drag dominates the fluid's inertia and m is the Darcy mobility
    /// that Ergun's equation gives: Δp/L = U/m for the superficial velocity U (Gidaspow is
    /// Ergun below ε = 0.8; the Ergun formula is the closures' reference, which no solver
    /// calls).
    #[test]
    fn dense_bed_mobility_is_erguns() {
        let medium = Medium {
            diameter: 1e-3,
            fluid_density: 1000.0,
            fluid_viscosity: 1e-3,
        };
        let (phi, u) = (0.6, 1e-3);
        let slip = u / (1.0 - phi);
        let m = medium.mobility(&Gidaspow, phi, slip, 1e9);
        let ergun = reference::ergun_pressure_gradient(1.0 - phi, 1e-3, 1000.0, 1e-3, u);
        assert!(((u / m) / ergun - 1.0).abs() < 1e-9, "{} vs {ergun}", u / m);
        // Clear fluid: the fluid's own inertia.
        assert_eq!(medium.mobility(&Gidaspow, 0.0, 0.0, 1e-3), 1e-3 / 1000.0);
    }
}
