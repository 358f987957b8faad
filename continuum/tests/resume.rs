//! `continuum run --resume`: a run killed with SIGKILL after a few frames and resumed writes
//! the file of the uninterrupted run, every variable bit for bit.
#[path = "../../dem/tests/support/kill_resume.rs"]
mod kill_resume;

use kill_resume::{kill_resume_compare, serial};
use std::path::Path;

const BIN: &str = env!("CARGO_BIN_EXE_continuum");

/// Kills and resumes a run of the tiny collapse, shortened and with `extra` appended to its
/// case file.
fn kill_and_resume_tiny(extra: &str) {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("cases/test_collapse_tiny.toml"))
        .unwrap()
        .replace("end_time = 0.1", "end_time = 0.06")
        .replace("output_interval = 0.02", "output_interval = 0.003")
        + extra;
    let case = dir.path().join("case.toml");
    std::fs::write(&case, text).unwrap();
    kill_resume_compare(BIN, &case, &[], dir.path(), 4, |_| {});
}

#[test]
fn a_killed_continuum_run_resumes_bit_for_bit() {
    kill_and_resume_tiny("\n[continuum]\nresolution = 8\n");
}

/// The two-fluid model: the same case immersed in water, with μ(I_m) and dilatancy (the
/// checkpoint also holds φ, the Darcy flux, the grain velocity and the pore pressure).
#[test]
fn a_killed_two_fluid_run_resumes_bit_for_bit() {
    kill_and_resume_tiny(
        "\n[fluid]\nmedium = \"water\"\n\n[continuum]\nresolution = 8\nfriction = { model = \"trulsson2012\" }\ndilatancy = { model = \"pailha_pouliquen2009\", k = 4.0 }\n",
    );
}

/// The `extrapolated` time scheme (the checkpoint also holds uⁿ⁻¹, pⁿ⁻¹ and Δtₙ₋₁) with a Δt
/// ramp (a function of the step count) and no max_dt cap.
#[test]
fn a_killed_run_with_the_extrapolated_scheme_and_a_ramp_resumes_bit_for_bit() {
    kill_and_resume_tiny(
        "\n[continuum]\nresolution = 8\nmax_dt = 1.0\ntime_scheme = { model = \"extrapolated\" }\ndt_ramp = { start = 1e-5, growth = 1.2 }\n",
    );
}

/// The small case's step (picard, its first pass to 1e-3, every solve started from the last
/// one's answer, the grains' Courant step): the starting guesses are part of the checkpoint.
#[test]
fn a_killed_run_with_the_picard_scheme_and_warm_starts_resumes_bit_for_bit() {
    kill_and_resume_tiny(
        "\n[continuum]\nresolution = 8\nmax_dt = 1.0\ntime_scheme = { model = \"picard\", predictor_tolerance = 1e-3 }\ndt_ramp = { start = 1e-5, growth = 1.2 }\ncfl_velocity = \"grains\"\nsolver = { tolerance = 1e-7 }\n",
    );
}
