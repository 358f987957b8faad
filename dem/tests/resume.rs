//! `cfddem run --resume`: a run killed with SIGKILL after a few frames and resumed writes the
//! file of the uninterrupted run, every variable bit for bit — dry, and immersed in water with
//! the added mass (fluid, coupler history and previous fluid velocity in the checkpoint) —
//! and a resume that cannot continue the run is refused with the reason.
#[path = "support/kill_resume.rs"]
mod kill_resume;

use kill_resume::{kill_resume_compare, run_ok, run_refused, serial};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

const BIN: &str = env!("CARGO_BIN_EXE_cfddem");

/// The tiny test case with particles written and a frame every 100 steps.
fn tiny_text() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::read_to_string(root.join("cases/test_collapse_tiny.toml"))
        .unwrap()
        .replace("output_interval = 0.02", "output_interval = 0.002")
        .replace("[output]", "[output]\nparticles = true")
}

/// Writes `text` as `dir/name` and prepares its packing `dir/packing.nc`.
fn case_with_packing(dir: &Path, name: &str, text: &str) -> (PathBuf, PathBuf) {
    let case = dir.join(name);
    std::fs::write(&case, text).unwrap();
    let packing = dir.join("packing.nc");
    run_ok(
        BIN,
        2,
        &[
            OsStr::new("prepare"),
            case.as_os_str(),
            OsStr::new("-o"),
            packing.as_os_str(),
        ],
    );
    (case, packing)
}

#[test]
fn a_killed_dry_run_resumes_bit_for_bit() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    // The grains reordered in memory every 250 steps (the numbering and the step of the last
    // reordering in the checkpoint).
    let sorted =
        |every: u64| tiny_text().replace("[dem]\n", &format!("[dem]\nsort_every = {every}\n"));
    let (case, packing) = case_with_packing(dir.path(), "dry.toml", &sorted(250));
    let pk = packing.to_str().unwrap();
    // 3050 steps: 31 frames, the last one between two.
    let args = ["--packing", pk, "--steps", "3050"];
    let (reference, _) = kill_resume_compare(BIN, &case, &args, dir.path(), 4, |killed| {
        let other = dir.path().join("other.toml");
        std::fs::write(&other, tiny_text() + "\n# changed\n").unwrap();
        let err = run_refused(
            BIN,
            &[other.as_os_str(), "--resume".as_ref(), killed.as_os_str()],
        );
        assert!(err.contains("another case"), "{err}");
        let err = run_refused(
            BIN,
            &[
                case.as_os_str(),
                "--resume".as_ref(),
                killed.as_os_str(),
                "--steps".as_ref(),
                "99".as_ref(),
            ],
        );
        assert!(err.contains("--steps"), "{err}");
        let lone = dir.path().join("lone.nc");
        std::fs::copy(killed, &lone).unwrap();
        let err = run_refused(
            BIN,
            &[case.as_os_str(), "--resume".as_ref(), lone.as_os_str()],
        );
        assert!(err.contains("no checkpoint"), "{err}");
    });
    // Written in the grains' numbers: the run never reordered writes the same grains, the
    // radii bit for bit and the positions to round-off (sums taken in another order). The
    // collapse is chaotic: the difference grows about tenfold every 2 ms (1e-14 m after
    // 1000 steps, 2e-11 m after 1600, 1e-4 m at the end), so the positions are compared
    // over the first 1000 steps (11 frames), where round-off is still 1e-14 m.
    let unsorted = dir.path().join("unsorted.toml");
    std::fs::write(&unsorted, sorted(0)).unwrap();
    let plain = dir.path().join("unsorted.nc");
    let mut run: Vec<&OsStr> = vec!["run".as_ref(), unsorted.as_os_str()];
    run.extend(args.iter().map(OsStr::new));
    run.extend(["-o".as_ref(), plain.as_os_str()]);
    run_ok(BIN, 1, &run);
    let (a, b) = (
        grainlab::io::read_all_variables(&reference).unwrap(),
        grainlab::io::read_all_variables(&plain).unwrap(),
    );
    let var =
        |v: &[(String, Vec<f64>)], name: &str| v.iter().find(|(n, _)| n == name).unwrap().1.clone();
    let radius = var(&a, "radius");
    assert_eq!(radius, var(&b, "radius"));
    let grains = radius.len() / 31;
    for name in ["px", "pz"] {
        let (p, q) = (var(&a, name), var(&b, name));
        let worst = p[..11 * grains]
            .iter()
            .zip(&q)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-11,
            "{name} differs by {worst:.2e} m over 1000 steps"
        );
        assert!(p != q, "{name}: the same bits: nothing was reordered");
    }
    let resumed = dir.path().join("resumed.nc");
    let err = run_refused(
        BIN,
        &[case.as_os_str(), "--resume".as_ref(), resumed.as_os_str()],
    );
    assert!(err.contains("finished"), "{err}");
}

#[test]
fn a_killed_immersed_run_resumes_bit_for_bit() {
    let _serial = serial();
    // The default coupling (patankar_step, mixture projection: the kicks accumulate the drag
    // the fluid gets back) and the per-interval Patankar scheme with the added mass (the
    // checkpoint holds the previous fluid velocity).
    for coupling in ["", "scheme = \"patankar\"\nvirtual_mass = true\n"] {
        let dir = tempfile::tempdir().unwrap();
        let text = tiny_text().replace("[column]", "[fluid]\nmedium = \"water\"\n\n[column]")
            + "\n[coupling]\nkernel = { model = \"gaussian\", width = 4e-3 }\n"
            + coupling;
        let (case, packing) = case_with_packing(dir.path(), "water.toml", &text);
        let args = ["--packing", packing.to_str().unwrap(), "--steps", "2000"];
        let (reference, _) = kill_resume_compare(BIN, &case, &args, dir.path(), 4, |_| {});
        let vars = grainlab::io::read_all_variables(&reference).unwrap();
        let p = &vars.iter().find(|(n, _)| n == "p_excess").unwrap().1;
        assert!(
            p.iter().any(|&x| x != 0.0),
            "{coupling}: the fluid never moved: nothing was tested"
        );
    }
}

/// A run with the optional forces (the Basset history, the held lifts) is refused by
/// `--resume`: its checkpoint does not hold their state, so the frames would differ.
#[test]
fn a_run_with_the_optional_forces_is_refused_by_resume_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let text = tiny_text().replace(
        "[column]",
        "[fluid]\nmedium = \"water\"\n\n[coupling]\nforces = [{ model = \"basset_van_hinsberg2011\" }]\n\n[column]",
    );
    let case = dir.path().join("basset.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.path().join("out.nc");
    let err = run_refused(
        BIN,
        &[case.as_os_str(), "--resume".as_ref(), out.as_os_str()],
    );
    assert!(err.contains("coupling.forces cannot be resumed"), "{err}");
}
