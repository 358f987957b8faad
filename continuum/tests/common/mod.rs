//! Shared helpers of the continuum tests.
#![allow(dead_code)]
use grainlab::fluid::{SolverMethod, SolverParams};
use grainlab::rheology::jop2006::MuI;
use grainlab::rheology::lagree2011_cap::Cap;
use grainlab::rheology::spec::{Mixing, GLASS_I0, GLASS_MU_2, GLASS_MU_S};
use grainlab::rheology::{Grain, Rheology};
use grainlab_continuum::model::Config;
use grainlab_continuum::properties::{Mixture, WallLaw};

/// Glass beads of diameter `d` (m), ρ_s = 2500 kg/m³, packed at φ = 0.6, in air, capped at
/// `max_viscosity`, no-slip walls.
pub fn glass_config(d: f64, max_viscosity: f64, max_dt: f64) -> Config {
    Config {
        rheology: Rheology {
            friction: Box::new(MuI {
                mu_s: GLASS_MU_S,
                mu_2: GLASS_MU_2,
                i0: GLASS_I0,
            }),
            regularisation: Box::new(Cap { max_viscosity }),
            grain: Grain {
                diameter: d,
                density: 2500.0,
            },
        },
        mixture: Mixture {
            rho_grains: 0.6 * 2500.0,
            rho_fluid: 1.204,
            eta_fluid: 1.81e-5,
            eta_min_grains: 1500.0 * (9.81 * d * d * d).sqrt(),
            mixing: Mixing::Arithmetic,
        },
        walls: WallLaw::NoSlip,
        sharpness: 3.5,
        cfl: 0.4,
        grain_cfl: None,
        max_dt,
        picard: Default::default(),
        extrapolate: None,
        ramp: None,
        solver: SolverParams::default(),
        viscous_tolerance: None,
        method: SolverMethod::default(),
    }
}

/// The path of a shipped case file.
pub fn case_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("cases")
        .join(name)
}
