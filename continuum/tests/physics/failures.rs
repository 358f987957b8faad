//! Failures stop a run with an error that says what and where, never with garbage: a NaN in
//! the grain fraction names its cell, a linear solve that misses its tolerance names the
//! system and its residual.

use crate::common;
use grainlab::case::Case;
use grainlab::fluid::SolverParams;
use grainlab_continuum::model::Model;
use grainlab_continuum::run;

fn small() -> (Case, Model) {
    let (mut case, _) = Case::from_file(common::case_path("test_collapse_tiny.toml")).unwrap();
    case.continuum.resolution = Some(6);
    let grid = run::grid(&case).unwrap();
    let setup = run::collapse_setup(&case, &grid).unwrap();
    let config = run::config(&case, &grid).unwrap();
    let mut m = Model::new(setup, config).unwrap();
    m.open_gate();
    (case, m)
}

#[test]
fn nan_in_the_grain_fraction_names_the_cell() {
    let (_, mut m) = small();
    let g = m.setup.grid;
    m.c[g.idx(2, 3)] = f64::NAN;
    let e = m.step(1.0).unwrap_err().to_string();
    assert!(e.contains("non-finite") && e.contains("cell (2, 3)"), "{e}");
}

#[test]
fn an_unmet_solver_tolerance_stops_the_run() {
    let (_, mut m) = small();
    m.config.solver = SolverParams {
        tolerance: 1e-300,
        max_refinements: 0,
    };
    let e = m.step(1.0).unwrap_err().to_string();
    assert!(e.contains("not converged") && e.contains("residual"), "{e}");
}

/// Regression (issue 12, the continuum's CFL map): at cfl = 4 the velocity grew until the
/// Courant step was 1e-14 s and the run crawled on for ever; now it stops and says why.
#[test]
fn a_collapsed_time_step_stops_the_run_naming_the_speed() {
    let (_, mut m) = small();
    let blown =
        1e3 * m.config.max_dt.recip() * m.setup.grid.dx / grainlab_continuum::model::COLLAPSED_STEP;
    m.fluid.vel.u[1] = blown;
    let e = m.step(1.0).unwrap_err().to_string();
    assert!(
        e.contains("time step") && e.contains("collapsed") && e.contains("m/s"),
        "{e}"
    );
}
