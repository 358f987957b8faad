//! The volume-averaged fluid of unresolved CFD-DEM on the 2D (x, z) coupling grid.
//!
//! The fluid itself, its equations and how they map onto the shared MAC solver are in the core,
//! [`grainlab::twophase`] ([`VolumeAveragedFluid`], [`fluid_fraction`], [`EPS_MIN`]): they do
//! not depend on the grains. What is the DEM's is the solid fraction of its grains
//! ([`solid_fraction`]) and the coupled interval ([`coupled`]).
pub mod coupled;

use crate::particles::Particles;
pub use coupled::{coupling_interval, CouplingInterval, Immersed, Timing};
use grainlab::grid::Grid2;
use grainlab::kernel::Kernel;
pub use grainlab::twophase::{fluid_fraction, Sampled, VolumeAveragedFluid, EPS_MIN};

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
    grainlab::twophase::slab_density(grid, kernel, slab_width, &xs, &zs, &vol)
}
