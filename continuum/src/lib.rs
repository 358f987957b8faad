//! grainlab's continuum engine: grains as a μ(I) viscoplastic fluid and the ambient fluid on
//! one 2D (x, z) MAC grid, after Lagrée, Staron & Popinet (J. Fluid Mech. 686, 378–408, 2011).
//!
//! ```text
//! ρ (∂u/∂t + u·∇u) = −∇p + ∇·(2η D) + ρ g,   ∇·u = 0,
//! ∂c/∂t + ∇·(c u) = 0,
//! ρ = c ρ_g + (1 − c) ρ_f,   η from c, η_g = μ(I) p/|γ̇| and η_f (properties),
//! ```
//!
//! c the grain fraction (1 in the grains, 0 in the ambient fluid), ρ_g = φ0 ρ_s the bulk
//! density of the grains.
//!
//! - [`properties`]: the `properties` stage (mixture rules, shear rate, μ(I) viscosity, wall
//!   friction);
//! - [`interface`]: conservative transport of c (THINC fluxes, Weymouth–Yue splitting);
//! - [`model`]: the stage sequence of one step;
//! - [`output`]: fields on the output grid; [`run`]: a case end to end.
//!
//! The flow solver itself is the core's [`grainlab::fluid`]; the laws are the core's
//! [`grainlab::rheology`].
#![warn(missing_docs)]

pub mod error;
pub mod interface;
pub mod model;
pub mod output;
pub mod properties;
pub mod run;
pub mod two_fluid;

pub use error::{Error, Result};
