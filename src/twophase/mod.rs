//! The fluid side of the two-phase (fluid–grain) equations, independent of how the grains are
//! represented: discrete grains in `cfddem` (unresolved CFD-DEM), and later a second
//! continuum phase. Each concept is one file:
//!
//! - [`fraction`]: the fluid fraction ε and the slab density of per-grain quantities;
//! - [`source`]: the grains' momentum source on the fluid ([`MomentumSource`]) and the form
//!   of the pressure term ([`PressureForm`]);
//! - [`volume_averaged`]: the volume-averaged fluid on the coupling grid
//!   ([`VolumeAveragedFluid`]), its hydrostatic reference pressure and basal excess pressure;
//! - [`porosity_pressure`]: the stability bound of the implicit coupling interval;
//! - [`failure`]: a fluid-solver failure as a typed error (stage, cell, time);
//! - [`media`]: the ambient media and the density ratio above which the fluid plays no role.
//!
//! The volume-averaged fluid lives on the 2D (x, z) coupling grid and is built on the shared
//! MAC solver [`crate::fluid`].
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
//! ([`PressureForm::FluidFraction`]: with −ε∇p in the fluid equation, the
//! grains' share (1 − ε)∇p of the pressure force is their −V∇p, so it is not in f).
//!
//! # What is implemented (how the equations map onto [`crate::fluid::Fluid::step`])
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
//!   implicit drag K = B/ε_f² ([`crate::fluid::Properties::drag`]); with the explicit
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
pub mod failure;
pub mod fraction;
pub mod media;
pub mod porosity_pressure;
pub mod source;
pub mod volume_averaged;

pub use failure::solver_failure;
pub use fraction::{fluid_fraction, slab_density, EPS_MIN};
pub use media::{AIR, DENSE_FLUID_RATIO, WATER};
pub use porosity_pressure::{porosity_pressure_bound, Grains};
pub use source::{MomentumSource, PressureForm};
pub use volume_averaged::{GrainResponse, Sampled, VolumeAveragedFluid};
