//! A column at rest behind a closed gate stays at rest: the hydrostatic pressure of the
//! mixture balances gravity face by face (balanced-force projection), so the spurious speeds
//! stay below 1e-6 sqrt(g H0) over 0.2 s.

use crate::common;
use grainlab::case::Case;
use grainlab_continuum::model::Model;
use grainlab_continuum::run;

#[test]
fn column_behind_the_closed_gate_stays_at_rest() {
    // The first-order step at max_dt (the case's own `[continuum]` table, its last, takes
    // the Courant step, which at rest is the whole 0.2 s in a few steps of its ramp).
    let text = std::fs::read_to_string(common::case_path("collapse_dry_small.toml")).unwrap();
    let case = Case::from_toml(text.split("\n[continuum]").next().unwrap()).unwrap();
    let grid = run::grid(&case).unwrap();
    let setup = run::collapse_setup(&case, &grid).unwrap();
    let mut m = Model::new(setup, run::config(&case, &grid).unwrap()).unwrap();
    let scale = (grainlab::GRAVITY * case.column.height).sqrt();
    let mut worst = 0.0_f64;
    while m.time < 0.2 {
        m.step(0.2 - m.time).unwrap();
        let (u, w) = m.fluid.vel.max_speeds();
        worst = worst.max(u.max(w));
    }
    eprintln!(
        "largest spurious speed {worst:e} m/s = {:e} sqrt(g H0)",
        worst / scale
    );
    assert!(worst < 1e-6 * scale, "{worst}");
    assert!(m.steps > 100);
}
