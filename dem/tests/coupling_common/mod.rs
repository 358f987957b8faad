//! Shared set-up of the coupling tests: grains in a prescribed fluid, the coupled loop, and
//! the force balance of a settling grain solved independently of the time stepping.
#![allow(dead_code)]
use grainlab::closures::{self, DragInput, DragLaw, DragSpec, SchemeSpec};
use grainlab_dem::contact::normal::Hertz;
use grainlab_dem::contact::rolling::NoRolling;
use grainlab_dem::contact::tangential::TangentialHistory;
use grainlab_dem::contact::{ContactLaw, Friction, V3};
use grainlab_dem::coupling::{self, build_scheme, Coupler, CouplerParams, FluidField};
use grainlab_dem::particles::Particles;
use grainlab_dem::system::{Scene, System, Wall};

pub const G: f64 = 9.81;
pub const WATER: (f64, f64) = (1000.0, 1e-3);

pub type Dem = System<Hertz, TangentialHistory, NoRolling>;

pub fn gravity() -> V3 {
    V3::new(0.0, 0.0, -G)
}

/// Grains of diameter `d` and density `rho_s` at `x`, at rest, in a periodic slab 0.01 m wide,
/// with the given walls (glass-like Hertz contacts, e = 0.5, μ = 0.3).
pub fn grains(x: Vec<V3>, d: f64, rho_s: f64, walls: Vec<Wall>, dt: f64) -> Dem {
    grains_in_slab(x, d, rho_s, walls, dt, 0.01)
}

/// [`grains`] in a periodic slab of width `width` (m).
pub fn grains_in_slab(
    x: Vec<V3>,
    d: f64,
    rho_s: f64,
    walls: Vec<Wall>,
    dt: f64,
    width: f64,
) -> Dem {
    let n = x.len();
    let p = Particles::new(x, vec![0.5 * d; n], rho_s);
    let law = ContactLaw {
        normal: Hertz::new(5e6, 0.3, 0.5),
        tangential: TangentialHistory,
        rolling: NoRolling,
        pair: Friction { mu: 0.3, mu_r: 0.0 },
        wall: Friction { mu: 0.3, mu_r: 0.0 },
    };
    let scene = Scene {
        width,
        gravity: gravity(),
        walls,
    };
    System::new(p, scene, law, dt, 0.2 * d)
}

/// One grain far from everything.
pub fn lone_grain(d: f64, rho_s: f64, dt: f64) -> Dem {
    grains(vec![V3::new(0.0, 0.005, 0.0)], d, rho_s, vec![], dt)
}

pub fn coupler(
    spec: &DragSpec,
    scheme: SchemeSpec,
    fluid: (f64, f64),
    virtual_mass: bool,
) -> Coupler {
    Coupler::new(
        closures::build(spec),
        build_scheme(scheme),
        CouplerParams {
            fluid_density: fluid.0,
            viscosity: fluid.1,
            gravity: gravity(),
            virtual_mass,
        },
    )
}

/// Settling (or rising) speed u_t of a lone grain under the law, from the force balance
/// ([`closures::reference::terminal_velocity`], independent of any time stepping).
pub fn terminal_slip(law: &dyn DragLaw, d: f64, rho_s: f64, fluid: (f64, f64), eps: f64) -> f64 {
    closures::reference::terminal_velocity(law, d, rho_s, fluid.0, fluid.1, eps, G)
}

/// β at the slip `u` for a grain of diameter `d`.
pub fn beta(law: &dyn DragLaw, d: f64, fluid: (f64, f64), eps: f64, u: f64) -> f64 {
    law.beta(&DragInput {
        diameter: d,
        fluid_density: fluid.0,
        viscosity: fluid.1,
        fluid_fraction: eps,
        slip: u,
    })
}

/// `intervals` coupling intervals of `steps` DEM steps; the z velocity of grain 0 after each.
pub fn run(
    dem: &mut Dem,
    c: &mut Coupler,
    fluid: &dyn FluidField,
    steps: u64,
    intervals: usize,
) -> grainlab::Result<Vec<f64>> {
    let mut w = Vec::with_capacity(intervals);
    for _ in 0..intervals {
        coupling::advance(dem, c, fluid, steps)?;
        w.push(dem.p.v[0].z);
    }
    Ok(w)
}
