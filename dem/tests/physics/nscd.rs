//! Non-smooth contact dynamics (dem/src/nscd, docs/nscd.md) against the rigid-body answers:
//! a sphere resting on a plane (no overlap, no velocity, contact force m g), a sphere on an
//! incline (rolling at 5/7 g sin θ below tan θ = 7μ/2, sliding at g (sin θ − μ cos θ) above),
//! a sphere whose rolling resistance stops its spin (a block: static below the friction
//! angle, sliding above), Newton's impact law, a pile settled at a time step forty times the
//! smooth DEM's bound (which the smooth DEM does not survive), and the case refusals.

use crate::common::*;
use grainlab::case::Case;
use grainlab_dem::contact::V3;
use grainlab_dem::nscd::{Nscd, Settings};
use grainlab_dem::system::{System, Wall};

const G: f64 = 9.81;

fn settings(dt: f64) -> Settings {
    Settings {
        dt,
        iterations: 1000,
        tolerance: 1e-13,
        restitution: 0.0,
        relaxation: 1.0,
    }
}

/// One sphere of radius R touching the floor, at rest, gravity tilted by `theta` about y.
fn on_floor<L: IntoLaw>(theta: f64, law: L) -> System<L::N, L::T, L::R> {
    let mut s = system(
        vec![V3::new(0.005, 0.005, R)],
        vec![V3::zeros()],
        R,
        scene(true, vec![Wall::floor()]),
        law,
        1e-3,
    );
    s.scene.gravity = V3::new(G * theta.sin(), 0.0, -G * theta.cos());
    s
}

#[test]
fn a_sphere_resting_on_a_plane_stays_put_with_the_contact_force_m_g() {
    let dt = 1e-3;
    let mut sys = on_floor(0.0, law(0.5, 0.5));
    let mut nscd = Nscd::new(settings(dt), 0.5 * R);
    for _ in 0..100 {
        nscd.advance(&mut sys, 100).unwrap();
        let (x, v, w) = (sys.p.x[0], sys.p.v[0], sys.p.w[0]);
        // Round-off of one step's g Δt = 1e-2 m/s is ~1e-18 m/s.
        assert!(v.norm() < 1e-16 && w.norm() < 1e-13, "v = {v:?}, w = {w:?}");
        assert!((x.z - R).abs() < 1e-18, "drift {:e} m", x.z - R);
        let c = &nscd.contacts()[0];
        let force = c.p.z / dt;
        let mg = mass(R) * G;
        assert!((force / mg - 1.0).abs() < 1e-12, "{force} vs {mg}");
        assert!(c.p.x.abs() + c.p.y.abs() < 1e-20);
    }
    assert_eq!(sys.step, 10_000);
    assert_eq!(nscd.stats.max_overlap, 0.0);
}

/// Velocity and spin of the sphere after `steps` steps on an incline of `theta`.
fn incline<L: IntoLaw>(theta: f64, law: L, steps: u64) -> (V3, V3, f64) {
    let dt = 1e-3;
    let mut sys = on_floor(theta, law);
    let mut nscd = Nscd::new(settings(dt), 0.5 * R);
    nscd.advance(&mut sys, steps).unwrap();
    (sys.p.v[0], sys.p.w[0], sys.p.x[0].z)
}

#[test]
fn a_sphere_rolls_at_five_sevenths_g_sin_theta_below_tan_theta_seven_mu_over_two() {
    let (mu, steps) = (0.5, 200);
    let t = steps as f64 * 1e-3;
    // tan θ = 0.577 and 1.5 < 7μ/2 = 1.75: rolling without slip.
    for theta in [30f64.to_radians(), 1.5f64.atan()] {
        let (v, w, z) = incline(theta, law(0.5, mu), steps);
        let a = v.x / t;
        let exact = 5.0 / 7.0 * G * theta.sin();
        assert!(
            (a / exact - 1.0).abs() < 1e-9,
            "θ {theta}: a = {a}, {exact}"
        );
        // Rolling: the contact point is at rest, v = ω R (ω along +y for motion along +x).
        assert!((w.y * R - v.x).abs() < 1e-9 * v.x, "{v:?} {w:?}");
        assert!(v.z.abs() < 1e-15 && (z - R).abs() < 1e-15);
    }
}

#[test]
fn a_sphere_slides_at_g_sin_minus_mu_cos_above_tan_theta_seven_mu_over_two() {
    let (mu, steps) = (0.5, 200);
    let t = steps as f64 * 1e-3;
    for theta in [2.0f64.atan(), 3.0f64.atan()] {
        let (v, w, _) = incline(theta, law(0.5, mu), steps);
        let a = v.x / t;
        let exact = G * (theta.sin() - mu * theta.cos());
        assert!(
            (a / exact - 1.0).abs() < 1e-9,
            "θ {theta}: a = {a}, {exact}"
        );
        // The friction torque μ m g cos θ R spins it up at 5 μ g cos θ / (2R) < a / R.
        let alpha = w.y / t;
        let exact_alpha = 5.0 * mu * G * theta.cos() / (2.0 * R);
        assert!(
            (alpha / exact_alpha - 1.0).abs() < 1e-9,
            "{alpha} {exact_alpha}"
        );
    }
}

#[test]
fn a_sphere_held_by_rolling_resistance_is_a_block_static_below_the_friction_angle() {
    // μ_r = 0.6 > μ = 0.5: the rolling cap μ_r R N exceeds the friction torque μ R N, so
    // the sphere does not spin; it behaves as a block on an incline.
    let (mu, mu_r, steps) = (0.5, 0.6, 200);
    let t = steps as f64 * 1e-3;
    for tan in [0.3, 0.49] {
        let (v, w, z) = incline(f64::atan(tan), law_rolling(0.5, mu, mu_r), steps);
        assert!(
            v.norm() < 1e-12 && w.norm() < 1e-9,
            "tan θ {tan}: {v:?} {w:?}"
        );
        assert!((z - R).abs() < 1e-15);
    }
    for tan in [0.55, 1.0] {
        let theta = f64::atan(tan);
        let (v, w, _) = incline(theta, law_rolling(0.5, mu, mu_r), steps);
        let exact = G * (theta.sin() - mu * theta.cos());
        assert!(
            (v.x / t / exact - 1.0).abs() < 1e-9,
            "tan θ {tan}: {}",
            v.x / t
        );
        assert!(w.norm() < 1e-9 * v.x / R, "{w:?}");
    }
}

#[test]
fn newton_impact_law_sends_the_sphere_back_at_e_times_its_speed() {
    for e in [0.0, 0.5, 1.0] {
        let mut sys = system(
            vec![V3::new(0.005, 0.005, R)],
            vec![V3::new(0.0, 0.0, -1.0)],
            R,
            scene(false, vec![Wall::floor()]),
            law(0.5, 0.5),
            1e-4,
        );
        let mut nscd = Nscd::new(
            Settings {
                restitution: e,
                ..settings(1e-4)
            },
            0.5 * R,
        );
        nscd.advance(&mut sys, 1).unwrap();
        assert!((sys.p.v[0].z - e).abs() < 1e-15, "e {e}: {:?}", sys.p.v[0]);
    }
}

/// 48 grains on a loose lattice (gaps of 0.1 R) between two walls 8 R apart.
fn pile<L: IntoLaw>(law: L, dt: f64) -> System<L::N, L::T, L::R> {
    let mut rng = grainlab::rng::SplitMix64::new(3);
    let x = (0..48)
        .map(|k| {
            let (i, j, l) = (k % 4, (k / 4) % 2, k / 8);
            V3::new(
                1.1 * R + 2.1 * R * i as f64 + 0.05 * R * rng.uniform(),
                2.5 * R + 5.0 * R * j as f64,
                1.1 * R + 2.1 * R * l as f64,
            )
        })
        .collect();
    let walls = vec![
        Wall::floor(),
        Wall::x_plane("left", 0.0, true),
        Wall::x_plane("right", 8.6 * R, false),
    ];
    system(x, vec![V3::zeros(); 48], R, scene(true, walls), law, dt)
}

#[test]
fn a_pile_settles_at_forty_times_the_smooth_time_step_bound() {
    // Smooth bound 0.2 T_R (T_R ≈ 1.2e-4 s for these grains): 2.4e-5 s.
    let dt = 1e-3;
    let mut sys = pile(law(0.5, 0.5), dt);
    let mut nscd = Nscd::new(
        Settings {
            tolerance: 1e-6,
            iterations: 500,
            ..settings(dt)
        },
        0.5 * R,
    );
    nscd.advance(&mut sys, 400).unwrap();
    let vmax = sys.max_speed();
    let st = nscd.stats;
    assert!(vmax < 1e-4, "still moving at {vmax} m/s; {st:?}");
    assert!(st.max_overlap < 1e-3 * R, "{st:?}");
    let zmin = sys.p.x.iter().map(|x| x.z).fold(f64::MAX, f64::min);
    assert!(zmin > R * (1.0 - 1e-3), "{zmin}");
    // The smooth DEM at this step: grains meet at ~0.1 m/s, overlap a tenth of a radius in
    // one step and are thrown apart (or through a wall).
    let mut smooth = pile(law(0.5, 0.5), dt);
    let blew = match smooth.advance(400) {
        Err(_) => true,
        Ok(_) => smooth.max_speed() > 0.1,
    };
    assert!(
        blew,
        "smooth DEM at dt = {dt} s ended at {} m/s",
        smooth.max_speed()
    );
}

const SMALL: &str = include_str!("../../../cases/collapse_dry_small.toml");
const NSCD: &str = include_str!("../../../cases/collapse_dry_small_nscd.toml");

fn refusal(text: &str) -> String {
    Case::from_toml(text).unwrap_err().to_string()
}

#[test]
fn the_shipped_nscd_case_is_valid_and_shares_the_smooth_packing_fingerprint() {
    let c = Case::from_toml(NSCD).unwrap();
    let s = Settings::of_case(&c).unwrap();
    assert_eq!((s.dt, s.iterations, s.tolerance), (2e-4, 200, 1e-4));
    let smooth = Case::from_toml(SMALL).unwrap();
    assert!(Settings::of_case(&smooth).is_none());
    assert_eq!(format!("{:?}", c.dem), format!("{:?}", smooth.dem));
}

#[test]
fn bad_nscd_settings_are_refused_naming_the_key() {
    let cases = [
        (
            NSCD.replace("iterations = 200", "iterations = 0"),
            "dem.nscd.iterations",
        ),
        (
            NSCD.replace("tolerance = 1e-4", "tolerance = 1.5"),
            "dem.nscd.tolerance",
        ),
        (
            NSCD.replace("restitution = 0.0", "restitution = 1.2"),
            "dem.nscd.restitution",
        ),
        (NSCD.replace("dt = 2e-4", "dt = -1e-4"), "dem.nscd.dt"),
        (
            NSCD.replace("restitution = 0.0", "relaxation = 2.0"),
            "dem.nscd.relaxation",
        ),
        (NSCD.replace("restitution = 0.0", "sweeps = 3"), "sweeps"),
        (
            NSCD.replace("method = \"nscd\"", "method = \"nsdc\""),
            "nsdc",
        ),
        (NSCD.replace("method = \"nscd\"", ""), "dem.nscd"),
        (
            NSCD.replace("medium = \"none\"", "medium = \"water\""),
            "dem.method",
        ),
    ];
    for (text, key) in cases {
        let e = refusal(&text);
        assert!(e.contains(key), "{key}: {e}");
    }
    let e = refusal(&NSCD.replace("medium = \"none\"", "medium = \"water\""));
    assert!(e.contains("dry grains only"), "{e}");
    let wet = NSCD.replace(
        "method = \"nscd\"",
        "method = \"nscd\"\ncohesion = { model = \"willett2000\", surface_tension = 0.072, volume_fraction = 2e-3 }",
    );
    let e = refusal(&wet);
    assert!(e.contains("dem.method") && e.contains("no cohesion"), "{e}");
}
