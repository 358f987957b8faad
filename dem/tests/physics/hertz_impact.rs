//! Normal impacts against the analytic Hertz solution: the elastic contact duration
//! t_c = 2.868 (m*² / (R* Y*² v))^(1/5) (Johnson 1985) and, with damping, the rebound
//! restitution equal to the prescribed e (the property LIGGGHTS' damping is built for).
use crate::common::*;
use grainlab::scales::hertz_contact_time;
use grainlab_dem::contact::V3;
use grainlab_dem::system::Wall;

/// (contact duration, rebound speed / impact speed) of two grains hitting head-on at
/// relative speed `v`, each moving at v/2.
fn pair_impact(e: f64, v: f64, dt: f64) -> (f64, f64) {
    let gap = 1e-5;
    let x = vec![
        V3::new(0.01, 0.005, 0.01),
        V3::new(0.01 + 2.0 * R + gap, 0.005, 0.01),
    ];
    let vel = vec![V3::new(0.5 * v, 0.0, 0.0), V3::new(-0.5 * v, 0.0, 0.0)];
    let mut s = system(x, vel, R, scene(false, vec![]), law(e, 0.5), dt);
    let mut steps_in_contact = 0u64;
    let mut touched = false;
    for _ in 0..200_000 {
        s.advance(1).unwrap();
        let overlap = 2.0 * R - (s.p.x[1] - s.p.x[0]).norm();
        if overlap > 0.0 {
            touched = true;
            steps_in_contact += 1;
        } else if touched {
            break;
        }
    }
    assert!(touched);
    let vrel = (s.p.v[0] - s.p.v[1]).x;
    (steps_in_contact as f64 * dt, -vrel / v)
}

/// The same for one grain falling on the floor at speed `v` (no gravity).
fn wall_impact(e: f64, v: f64, dt: f64) -> (f64, f64) {
    let x = vec![V3::new(0.01, 0.005, R + 1e-5)];
    let vel = vec![V3::new(0.0, 0.0, -v)];
    let mut s = system(
        x,
        vel,
        R,
        scene(false, vec![Wall::floor()]),
        law(e, 0.5),
        dt,
    );
    let mut steps_in_contact = 0u64;
    let mut touched = false;
    for _ in 0..200_000 {
        s.advance(1).unwrap();
        if s.p.x[0].z < R {
            touched = true;
            steps_in_contact += 1;
        } else if touched {
            break;
        }
    }
    assert!(touched);
    (steps_in_contact as f64 * dt, s.p.v[0].z / v)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn sphere_sphere_contact_duration_is_hertz() {
    let v = 1.0;
    let m = mass(R);
    let tc = hertz_contact_time(0.5 * m, 0.5 * R, y_eff(), v);
    let (t, ratio) = pair_impact(1.0, v, tc / 400.0);
    assert!(rel(t, tc) < 0.02, "duration {t:.4e} vs Hertz {tc:.4e}");
    assert!(rel(ratio, 1.0) < 1e-3, "elastic rebound {ratio}");
}

#[test]
fn sphere_floor_contact_duration_is_hertz() {
    let v = 0.5;
    let tc = hertz_contact_time(mass(R), R, y_eff(), v);
    let (t, _) = wall_impact(1.0, v, tc / 400.0);
    assert!(rel(t, tc) < 0.02, "duration {t:.4e} vs Hertz {tc:.4e}");
}

#[test]
fn rebound_restitution_is_the_prescribed_one() {
    for e in [0.3, 0.5, 0.9] {
        let tc = hertz_contact_time(0.5 * mass(R), 0.5 * R, y_eff(), 1.0);
        let (_, pair) = pair_impact(e, 1.0, tc / 400.0);
        assert!(rel(pair, e) < 0.02, "pair: e = {e}, rebound {pair}");
        let (_, wall) = wall_impact(e, 1.0, tc / 400.0);
        assert!(rel(wall, e) < 0.02, "wall: e = {e}, rebound {wall}");
    }
}

#[test]
fn restitution_holds_at_the_default_collapse_time_step() {
    // dt = 2e-5 s, as in cases/collapse_dry.toml, at a typical impact speed of 0.5 m/s.
    let (_, pair) = pair_impact(0.5, 0.5, 2e-5);
    assert!(rel(pair, 0.5) < 0.02, "rebound {pair}");
}
