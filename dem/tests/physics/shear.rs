//! `cfddem shear`: the plane-shear cell of docs/rheology.md on a small cell (8 d × 4 d × 8 d,
//! about 300 grains) of the small collapse's grains.
//!
//! - the bulk stress tensor from the contacts (+ kinetic part) against the top wall's own
//!   force, an independent measure of the same stress (momentum balance: at steady state
//!   σ_zz and σ_xz are uniform across the gap), 2 %;
//! - the quasi-static μ (I = 0.01) of the same grains without rolling resistance against the
//!   published range for frictional spheres of grain friction 0.5 (below), and rolling
//!   resistance raising it;
//! - the same ladder on 1 and 2 threads, bit for bit;
//! - the command line: a misspelt `[shear]` key and an immersed case refused.
use grainlab::case::Case;
use grainlab_dem::contact::{ContactLaw, NormalModel, RollingModel, TangentialModel};
use grainlab_dem::shear::{run_ladder, Point};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cfddem");
const SMALL: &str = include_str!("../../../cases/collapse_dry_small.toml");

/// The small case's grains in an 8 d × 4 d × 8 d cell with this `[shear]` table body.
fn case(shear: &str, rolling: bool) -> Case {
    let mut text = SMALL.to_string();
    if !rolling {
        text = text.replace("rolling_friction = 0.1", "rolling_friction = 0.0");
    }
    text.push_str(&format!(
        "\n[shear]\nlength = 0.016\nheight = 0.016\n{shear}\n"
    ));
    Case::from_toml(&text).unwrap()
}

struct Ladder<'a>(&'a Case);

impl grainlab_dem::WithLaw for Ladder<'_> {
    type Output = Vec<Point>;
    fn apply<N: NormalModel, T: TangentialModel, R: RollingModel>(
        self,
        law: ContactLaw<N, T, R>,
    ) -> Vec<Point> {
        run_ladder(self.0, law, |_, _| {}).unwrap()
    }
}

fn ladder(c: &Case) -> Vec<Point> {
    grainlab_dem::with_law(c, Ladder(c))
}

#[test]
fn the_wall_stress_is_the_contact_stress_tensor_at_steady_state() {
    // Window of 8 blocks × 1 strain at I = 0.1.
    let c = case(
        "inertial_numbers = [0.1]\nblock_strain = 1.0\nmin_strain = 8.0\nmax_strain = 12.0",
        true,
    );
    let p = ladder(&c)[0];
    assert!(p.steady, "{p:?}");
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let imposed = c.shear.resolve(&c).pressure;
    eprintln!(
        "p {:.2} / wall {:.2} (imposed {imposed:.2}); tau {:.2} / wall {:.2}; mu {:.4} ± {:.4}, wall {:.4}",
        p.p.0, p.p_wall, p.tau.0, p.tau_wall, p.mu.0, p.mu.1, p.mu_wall.0
    );
    assert!(rel(p.p.0, p.p_wall) < 0.02, "{p:?}");
    assert!(rel(p.tau.0, p.tau_wall) < 0.02, "{p:?}");
    // The pressure control: the grains push the wall with the imposed stress on average.
    assert!(rel(p.p_wall, imposed) < 0.02, "{p:?}");
}

/// Quasi-static friction of frictional spheres (grain friction 0.5, no rolling resistance)
/// in the literature: μ_s = tan 19.5°–21° ≈ 0.35–0.38 (Silbert et al., PRE 64, 051302,
/// 2001: steady chute flows from 19.5°; GDR MiDi, EPJE 14, 341, 2004: glass beads μ_s =
/// tan 20.9°); μ(I) adds (μ_2 − μ_s) I/(I_0 + I) ≈ 0.01 at I = 0.01. Band: [0.32, 0.41].
#[test]
fn the_quasi_static_friction_is_that_of_frictional_spheres_and_rolling_resistance_raises_it() {
    let table = "inertial_numbers = [0.01]\nblocks = 6\nblock_strain = 0.3\nmin_strain = 2.0\nmax_strain = 4.0";
    let plain = ladder(&case(table, false))[0];
    let rolling = ladder(&case(table, true))[0];
    eprintln!(
        "mu_r = 0: mu {:.4} ± {:.4} at I {:.2e} (steady {}); mu_r = 0.1: {:.4} ± {:.4} (steady {})",
        plain.mu.0, plain.mu.1, plain.i.0, plain.steady, rolling.mu.0, rolling.mu.1, rolling.steady
    );
    assert!(plain.steady && rolling.steady);
    assert!((0.32..=0.41).contains(&plain.mu.0), "{plain:?}");
    let err = (plain.mu.1.powi(2) + rolling.mu.1.powi(2)).sqrt();
    assert!(
        rolling.mu.0 - plain.mu.0 > 2.0 * err,
        "{plain:?} {rolling:?}"
    );
}

#[test]
fn the_ladder_does_not_depend_on_the_thread_count() {
    let c = case(
        "inertial_numbers = [0.05, 0.3]\nblocks = 4\nmin_strain = 1.0\nmax_strain = 1.0",
        true,
    );
    let on = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| ladder(&c))
    };
    let bits = |v: Vec<Point>| format!("{v:?}");
    assert_eq!(bits(on(1)), bits(on(2)));
}

#[test]
fn the_command_line_refuses_a_misspelt_key_and_an_immersed_case() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, format!("{SMALL}\n[shear]\npresure = 100.0\n")).unwrap();
    let out = dir.path().join("x.nc");
    let run = |case: &std::path::Path| {
        Command::new(BIN)
            .args(["--quiet", "shear"])
            .arg(case)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap()
    };
    let r = run(&bad);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && err.contains("presure"), "{err}");
    let water =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/collapse_water_loose.toml");
    let r = run(&water);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        !r.status.success() && err.contains("dry cell only"),
        "{err}"
    );
    assert!(!out.exists());
}
