//! Conservation laws: without damping and friction the total energy (kinetic, gravitational
//! and elastic) is conserved; with them the total momentum of a free packing still is (every
//! pair force and its reaction come from the same number).
use crate::common::*;
use grainlab::rng::SplitMix64;
use grainlab_dem::contact::V3;
use grainlab_dem::system::Wall;

fn random_packing(n: usize, seed: u64, box_: [f64; 3], vmax: f64) -> (Vec<V3>, Vec<V3>) {
    let mut g = SplitMix64::new(seed);
    let mut x = Vec::new();
    // Random sequential addition with a little overlap allowed, so contacts exist at t = 0.
    while x.len() < n {
        let p = V3::new(
            R + (box_[0] - 2.0 * R) * g.uniform(),
            box_[1] * g.uniform(),
            R + (box_[2] - 2.0 * R) * g.uniform(),
        );
        let ok = x.iter().all(|q: &V3| {
            let mut d = p - q;
            d.y -= box_[1] * (d.y / box_[1]).round();
            d.norm() > 1.96 * R
        });
        if ok {
            x.push(p);
        }
    }
    let v = (0..n)
        .map(|_| {
            V3::new(
                2.0 * g.uniform() - 1.0,
                2.0 * g.uniform() - 1.0,
                2.0 * g.uniform() - 1.0,
            ) * vmax
        })
        .collect();
    (x, v)
}

#[test]
fn total_energy_is_conserved_without_damping_or_friction() {
    let (lx, w, lz) = (0.02, 0.01, 0.02);
    let (x, v) = random_packing(150, 11, [lx, w, lz], 0.3);
    let walls = vec![
        Wall::floor(),
        Wall::x_plane("left", 0.0, true),
        Wall::x_plane("right", lx, false),
    ];
    let tr = grainlab::scales::rayleigh_time(R, RHO, E, NU);
    let mut s = system(x, v, R, scene(true, walls), law(1.0, 0.0), 0.02 * tr);
    s.advance(0).unwrap();
    let energy = |s: &common_sys::Sys| {
        s.p.kinetic_energy() + s.p.potential_energy(9.81) + s.elastic_energy()
    };
    let e0 = energy(&s);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        s.advance(100).unwrap();
        worst = worst.max((energy(&s) - e0).abs() / e0);
    }
    assert!(
        s.nl.builds > 1,
        "the Verlet list was rebuilt during the test"
    );
    assert!(
        worst < 1e-4,
        "relative energy drift {worst:.3e} over 1e4 steps"
    );
}

mod common_sys {
    pub type Sys = grainlab_dem::system::System<
        grainlab_dem::contact::normal::Hertz,
        grainlab_dem::contact::tangential::TangentialHistory,
        grainlab_dem::contact::rolling::NoRolling,
    >;
}

#[test]
fn momentum_is_conserved_in_a_periodic_random_packing() {
    let (x, v) = random_packing(300, 5, [0.03, 0.006, 0.03], 0.5);
    let tr = grainlab::scales::rayleigh_time(R, RHO, E, NU);
    let mut s = system(
        x,
        v,
        R,
        scene(false, vec![]),
        law_rolling(0.5, 0.5, 0.1),
        0.1 * tr,
    );
    let p0 = s.p.momentum();
    let ke0 = s.p.kinetic_energy();
    let scale: f64 = (0..s.p.len()).map(|i| s.p.m[i] * s.p.v[i].norm()).sum();
    s.advance(5000).unwrap();
    let dp = (s.p.momentum() - p0).norm();
    assert!(
        dp < 1e-12 * scale,
        "momentum change {dp:e} (scale {scale:e})"
    );
    // The collisions did dissipate energy: the test exercised damping and friction (and pins
    // the bug where a scene without walls gathered no forces at all).
    assert!(
        s.p.kinetic_energy() < 0.9 * ke0,
        "{} vs {ke0}, builds {}",
        s.p.kinetic_energy(),
        s.nl.builds
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (x, v) = random_packing(400, 9, [0.03, 0.01, 0.03], 0.5);
            let walls = vec![Wall::floor(), Wall::x_plane("left", 0.0, true)];
            let mut s = system(
                x,
                v,
                R,
                scene(true, walls),
                law_rolling(0.5, 0.5, 0.1),
                2e-5,
            );
            s.advance(3000).unwrap();
            (s.p.x.clone(), s.p.w.clone())
        })
    };
    let a = run(1);
    let b = run(2);
    let c = run(3);
    assert!(
        a == b && b == c,
        "trajectories differ between 1, 2 and 3 threads"
    );
}
