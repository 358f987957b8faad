//! A sphere launched sliding on a rough floor without spin: friction slows it and spins it
//! up until it rolls, at t* = 2 v0 / (7 μ g) with speed 5/7 v0 (solid sphere, I = 2/5 m r²).
use crate::common::*;
use grainlab_dem::contact::V3;
use grainlab_dem::system::Wall;

#[test]
fn sliding_sphere_starts_rolling_at_the_analytic_time_and_speed() {
    let (mu, v0, g) = (0.5, 1.0, 9.81);
    // Rest on the floor at the static Hertz overlap m g = 4/3 Y* sqrt(r) δ^(3/2).
    let delta = (mass(R) * g / (4.0 / 3.0 * y_eff() * R.sqrt())).powf(2.0 / 3.0);
    let x = vec![V3::new(0.01, 0.005, R - delta)];
    let dt = 2e-6;
    let mut s = system(
        x,
        vec![V3::zeros()],
        R,
        scene(true, vec![Wall::floor()]),
        law(0.5, mu),
        dt,
    );
    s.advance(2000).unwrap(); // let the normal contact settle
    s.p.v[0] = V3::new(v0, 0.0, 0.0);
    s.p.w[0] = V3::zeros();
    let t_star = 2.0 * v0 / (7.0 * mu * g);
    let mut t_roll = None;
    let mut t = 0.0;
    while t < 2.0 * t_star {
        s.advance(1).unwrap();
        t += dt;
        // slip speed at the contact point: v_x − ω_y r  (ω_y > 0 rolls towards +x)
        let slip = s.p.v[0].x - s.p.w[0].y * R;
        if t_roll.is_none() && slip < 1e-3 * v0 {
            t_roll = Some(t);
        }
    }
    let t_roll = t_roll.expect("never rolled");
    assert!(
        (t_roll - t_star).abs() < 0.02 * t_star,
        "rolls at {t_roll:.5} s, analytic {t_star:.5} s"
    );
    let v = s.p.v[0].x;
    assert!(
        (v - 5.0 / 7.0 * v0).abs() < 0.02 * 5.0 / 7.0 * v0,
        "rolls at {v} m/s, analytic {}",
        5.0 / 7.0 * v0
    );
}

#[test]
fn rolling_friction_stops_a_rolling_sphere() {
    // With EPSD2 the resisting torque is μ_r r F_n: deceleration a = μ_r g / (1 + 2/5) while
    // the sphere rolls without slipping (5/7 μ_r g).
    let (mu, mu_r, g) = (0.5, 0.1, 9.81);
    let delta = (mass(R) * g / (4.0 / 3.0 * y_eff() * R.sqrt())).powf(2.0 / 3.0);
    let x = vec![V3::new(0.01, 0.005, R - delta)];
    let dt = 2e-6;
    let mut s = system(
        x,
        vec![V3::zeros()],
        R,
        scene(true, vec![Wall::floor()]),
        law_rolling(0.5, mu, mu_r),
        dt,
    );
    s.advance(2000).unwrap();
    let v0 = 0.2;
    s.p.v[0] = V3::new(v0, 0.0, 0.0);
    s.p.w[0] = V3::new(0.0, v0 / R, 0.0);
    let steps = 20_000;
    s.advance(steps).unwrap();
    let a = (v0 - s.p.v[0].x) / (steps as f64 * dt);
    let expect = 5.0 / 7.0 * mu_r * g;
    assert!(
        (a - expect).abs() < 0.05 * expect,
        "deceleration {a}, expected {expect}"
    );
}
