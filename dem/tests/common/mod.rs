//! Shared set-up of the DEM tests: a few grains of the default glass beads in an empty scene.
#![allow(dead_code)]
use grainlab_dem::contact::normal::Hertz;
use grainlab_dem::contact::rolling::{Epsd2, NoRolling};
use grainlab_dem::contact::tangential::TangentialHistory;
use grainlab_dem::contact::{ContactLaw, Friction, V3};
use grainlab_dem::particles::Particles;
use grainlab_dem::system::{Scene, System, Wall};

pub const E: f64 = 5e6;
pub const NU: f64 = 0.3;
pub const RHO: f64 = 2500.0;
pub const R: f64 = 1e-3;

pub type HertzLaw = ContactLaw<Hertz, TangentialHistory, NoRolling>;

pub fn law(e: f64, mu: f64) -> HertzLaw {
    ContactLaw {
        normal: Hertz::new(E, NU, e),
        tangential: TangentialHistory,
        rolling: NoRolling,
        pair: Friction { mu, mu_r: 0.0 },
        wall: Friction { mu, mu_r: 0.0 },
    }
}

pub fn law_rolling(e: f64, mu: f64, mu_r: f64) -> ContactLaw<Hertz, TangentialHistory, Epsd2> {
    ContactLaw {
        normal: Hertz::new(E, NU, e),
        tangential: TangentialHistory,
        rolling: Epsd2,
        pair: Friction { mu, mu_r },
        wall: Friction { mu, mu_r },
    }
}

pub fn scene(gravity: bool, walls: Vec<Wall>) -> Scene {
    Scene {
        width: 0.01,
        gravity: V3::new(0.0, 0.0, if gravity { -9.81 } else { 0.0 }),
        walls,
    }
}

pub fn system<L>(
    x: Vec<V3>,
    v: Vec<V3>,
    r: f64,
    scene: Scene,
    law: L,
    dt: f64,
) -> System<L::N, L::T, L::R>
where
    L: IntoLaw,
{
    let n = x.len();
    let mut p = Particles::new(x, vec![r; n], RHO);
    p.v = v;
    System::new(p, scene, law.into_law(), dt, 0.2 * r)
}

/// Lets `system` take any ContactLaw without spelling its parameters.
pub trait IntoLaw {
    type N: grainlab_dem::contact::NormalModel;
    type T: grainlab_dem::contact::TangentialModel;
    type R: grainlab_dem::contact::RollingModel;
    fn into_law(self) -> ContactLaw<Self::N, Self::T, Self::R>;
}

impl<N, T, R> IntoLaw for ContactLaw<N, T, R>
where
    N: grainlab_dem::contact::NormalModel,
    T: grainlab_dem::contact::TangentialModel,
    R: grainlab_dem::contact::RollingModel,
{
    type N = N;
    type T = T;
    type R = R;
    fn into_law(self) -> ContactLaw<N, T, R> {
        self
    }
}

pub fn mass(r: f64) -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// Effective modulus of one material, Y* = E / (2(1 − ν²)).
pub fn y_eff() -> f64 {
    E / (2.0 * (1.0 - NU * NU))
}
