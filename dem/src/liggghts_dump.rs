//! LIGGGHTS dump files → a grainlab run file with the same layout as `cfddem run`'s.
//!
//! Reads the `dump custom` files a deck of [`crate::liggghts`] writes
//! (`DIR/dump/dump.STEP.txt`, columns `id type x y z vx vy vz omegax omegay omegaz radius`),
//! in increasing STEP, and writes one frame per file at t = STEP · dt with the same
//! coarse-graining, metrics and energies as our DEM ([`crate::run::frame_fields`]): every
//! analysis reads both files alike. Atom `id` is grain `id − 1` of the packing; an atom that
//! LIGGGHTS lost (it left the box) is NaN in the particle variables from then on.
//!
//! The wall time of the LIGGGHTS run (`Loop time of T on P procs ...` in its log, if given)
//! becomes the file's `wall_time`, and P its `threads`; the file has no `cpu_time` (the
//! converter's own CPU is not LIGGGHTS'), so its cost reads as T × P core-seconds.
//!
//! A malformed or truncated dump stops the conversion with an [`Error::Format`] naming the
//! file and line; the frames converted before it stay in the output, which is then a
//! readable run file without `wall_time` (as a killed run leaves).
use crate::contact::V3;
use crate::particles::Particles;
use crate::run::{define_standard, frame_fields, grid, write_frame};
use grainlab::case::Case;
use grainlab::io::{RunAttrs, Writer};
use grainlab::kernel;
use grainlab::{Error, Result};
use std::path::{Path, PathBuf};

/// Columns a dump must have, in any order (extra columns are ignored).
pub const COLUMNS: [&str; 12] = [
    "id", "type", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "radius",
];

/// One dump file: its time step and its atoms by id.
#[derive(Debug, Clone, PartialEq)]
pub struct Dump {
    /// LIGGGHTS time step number.
    pub step: u64,
    /// (id, [x y z vx vy vz ωx ωy ωz radius]) in file order.
    pub atoms: Vec<(u64, [f64; 10])>,
}

/// What a conversion did.
#[derive(Debug, Clone)]
pub struct ConvertInfo {
    /// Frames written.
    pub frames: usize,
    /// Atoms in the first dump.
    pub grains: usize,
    /// LIGGGHTS' loop time (s) and ranks, if a log was given and held them.
    pub loop_time: Option<(f64, usize)>,
    /// Front (m) and height (m) of the last frame.
    pub front: f64,
    /// Height (m) of the last frame.
    pub height: f64,
}

/// The dump files of `dir` (`dump.STEP.txt`), sorted by STEP.
pub fn dump_files(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    let io = |source| Error::Io {
        path: dir.display().to_string(),
        source,
    };
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let step = name
            .strip_prefix("dump.")
            .and_then(|s| s.strip_suffix(".txt"))
            .and_then(|s| s.parse::<u64>().ok());
        if let Some(step) = step {
            files.push((step, entry.path()));
        }
    }
    files.sort();
    Ok(files)
}

/// Parse one dump file's text (`path` names it in errors).
pub fn parse_dump(path: &str, text: &str) -> Result<Dump> {
    let bad = |line: usize, message: String| Error::Format {
        path: path.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    let mut expect = |what: &str| -> Result<(usize, &str)> {
        lines
            .next()
            .ok_or_else(|| bad(0, format!("truncated: file ends before {what}")))
    };
    let (n, l) = expect("ITEM: TIMESTEP")?;
    if l != "ITEM: TIMESTEP" {
        return Err(bad(n, format!("expected `ITEM: TIMESTEP`, found `{l}`")));
    }
    let (n, l) = expect("the time step")?;
    let step = l
        .parse::<u64>()
        .map_err(|_| bad(n, format!("time step `{l}` is not a whole number")))?;
    let (n, l) = expect("ITEM: NUMBER OF ATOMS")?;
    if l != "ITEM: NUMBER OF ATOMS" {
        return Err(bad(
            n,
            format!("expected `ITEM: NUMBER OF ATOMS`, found `{l}`"),
        ));
    }
    let (n, l) = expect("the number of atoms")?;
    let count = l
        .parse::<usize>()
        .map_err(|_| bad(n, format!("number of atoms `{l}` is not a whole number")))?;
    let (n, l) = expect("ITEM: BOX BOUNDS")?;
    if !l.starts_with("ITEM: BOX BOUNDS") {
        return Err(bad(n, format!("expected `ITEM: BOX BOUNDS`, found `{l}`")));
    }
    for _ in 0..3 {
        expect("the box bounds")?;
    }
    let (n, l) = expect("ITEM: ATOMS")?;
    let Some(names) = l.strip_prefix("ITEM: ATOMS") else {
        return Err(bad(n, format!("expected `ITEM: ATOMS ...`, found `{l}`")));
    };
    let names: Vec<&str> = names.split_whitespace().collect();
    let mut col = [0usize; 12];
    for (k, want) in COLUMNS.iter().enumerate() {
        col[k] = names.iter().position(|c| c == want).ok_or_else(|| {
            bad(
                n,
                format!(
                    "column `{want}` is missing (the dump needs {})",
                    COLUMNS.join(" ")
                ),
            )
        })?;
    }
    let mut atoms = Vec::with_capacity(count);
    for _ in 0..count {
        let (n, l) = lines.next().ok_or_else(|| {
            bad(
                0,
                format!("truncated: {} of {count} atom lines", atoms.len()),
            )
        })?;
        let fields: Vec<&str> = l.split_whitespace().collect();
        if fields.len() != names.len() {
            return Err(bad(
                n,
                format!(
                    "{} values where the header names {}",
                    fields.len(),
                    names.len()
                ),
            ));
        }
        let id = fields[col[0]].parse::<u64>().map_err(|_| {
            bad(
                n,
                format!("atom id `{}` is not a whole number", fields[col[0]]),
            )
        })?;
        if id == 0 {
            return Err(bad(n, "atom id 0 (ids start at 1)".into()));
        }
        let mut v = [0.0; 10];
        for k in 0..10 {
            let s = fields[col[k + 2]];
            v[k] = s
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(
                        n,
                        format!("`{}` = `{s}` is not a finite number", COLUMNS[k + 2]),
                    )
                })?;
        }
        atoms.push((id, v));
    }
    Ok(Dump { step, atoms })
}

/// Read `Loop time of T on P procs` from a LIGGGHTS log (the last such line).
pub fn loop_time(log: &str) -> Option<(f64, usize)> {
    log.lines().rev().find_map(|l| {
        let rest = l.trim().strip_prefix("Loop time of ")?;
        let mut w = rest.split_whitespace();
        let t = w.next()?.parse::<f64>().ok()?;
        (w.next()? == "on").then_some(())?;
        let p = w.next()?.parse::<usize>().ok()?;
        Some((t, p))
    })
}

/// Grains of `d` as particles of density `rho`: `all` has one slot per packing grain (NaN
/// where an atom is missing), `present` only the atoms in the dump.
fn particles(d: &Dump, n: usize, rho: f64) -> (Particles, Particles) {
    let nan = V3::repeat(f64::NAN);
    let mut all = Particles::new(vec![nan; n], vec![f64::NAN; n], rho);
    all.v = vec![nan; n];
    all.w = vec![nan; n];
    let (mut x, mut r, mut v, mut w) = (vec![], vec![], vec![], vec![]);
    for (id, a) in &d.atoms {
        let i = (*id - 1) as usize;
        let (xi, vi, wi) = (
            V3::new(a[0], a[1], a[2]),
            V3::new(a[3], a[4], a[5]),
            V3::new(a[6], a[7], a[8]),
        );
        if i < n {
            all.x[i] = xi;
            all.v[i] = vi;
            all.w[i] = wi;
            all.r[i] = a[9];
        }
        x.push(xi);
        v.push(vi);
        w.push(wi);
        r.push(a[9]);
    }
    let mut present = Particles::new(x, r, rho);
    present.v = v;
    present.w = w;
    (all, present)
}

/// Convert the dumps in `dump_dir` of a LIGGGHTS run of `case` (text `case_text`) into the
/// run file `out`; `log` is the LIGGGHTS log, if kept.
pub fn convert(
    case: &Case,
    case_text: &str,
    dump_dir: &Path,
    log: Option<&Path>,
    out: &Path,
) -> Result<ConvertInfo> {
    let files = dump_files(dump_dir)?;
    if files.is_empty() {
        return Err(Error::Format {
            path: dump_dir.display().to_string(),
            line: 0,
            message: "no dump.STEP.txt files".into(),
        });
    }
    let loop_time = match log {
        Some(p) => loop_time(&std::fs::read_to_string(p).map_err(|source| Error::Io {
            path: p.display().to_string(),
            source,
        })?),
        None => None,
    };
    let read = |p: &Path| -> Result<Dump> {
        let text = std::fs::read_to_string(p).map_err(|source| Error::Io {
            path: p.display().to_string(),
            source,
        })?;
        parse_dump(&p.display().to_string(), &text)
    };
    let first = read(&files[0].1)?;
    let n = first
        .atoms
        .iter()
        .map(|a| a.0 as usize)
        .max()
        .unwrap_or(0)
        .max(first.atoms.len());
    let dt = case.dem.time_step(&case.grains);
    let g = grid(case);
    let kern = kernel::build(&case.output.kernel, case.mean_diameter());
    let attrs = RunAttrs {
        model: "liggghts".into(),
        case_text: case_text.into(),
        title: case.title.clone(),
        threads: loop_time.map(|l| l.1).unwrap_or(1),
        seed: case.run.seed,
        extra: vec![
            ("source_dumps".into(), dump_dir.display().to_string()),
            ("dem_dt".into(), format!("{dt:e}")),
            ("grains".into(), n.to_string()),
            (
                "kernel".into(),
                format!("{} (width {:e} m)", kern.name(), kern.width()),
            ),
        ],
    };
    let particles_out = case.output.particles.then_some(n);
    let mut w = Writer::create(out, &attrs, &g, particles_out)?;
    define_standard(&mut w, case.output.particles)?;
    let mut last = (0.0, 0.0);
    let mut dump = Some(first);
    for (_, path) in &files {
        let d = match dump.take() {
            Some(d) => d,
            None => read(path)?,
        };
        let (all, present) = particles(&d, n, case.grains.density);
        let ff = frame_fields(case, &g, kern.as_ref(), &present);
        write_frame(&mut w, case, &ff, &all, d.step as f64 * dt)?;
        last = (ff.front, ff.height);
    }
    let frames = w.frames();
    w.finish_converted(loop_time.map(|l| l.0).unwrap_or(f64::NAN))?;
    Ok(ConvertInfo {
        frames,
        grains: n,
        loop_time,
        front: last.0,
        height: last.1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff pp fm\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius\n2 1 0.1 0.2 0.3 1 2 3 4 5 6 0.001\n1 1 0.4 0.5 0.6 0 0 0 0 0 0 0.002\n";

    #[test]
    fn a_dump_is_read_by_column_name() {
        let d = parse_dump("d", GOOD).unwrap();
        assert_eq!(d.step, 100);
        assert_eq!(d.atoms[0].0, 2);
        assert_eq!(d.atoms[0].1, [0.1, 0.2, 0.3, 1., 2., 3., 4., 5., 6., 0.001]);
        assert_eq!(d.atoms[1].1[9], 0.002);
    }

    #[test]
    fn a_truncated_dump_names_the_file() {
        let cut = &GOOD[..GOOD.len() - 40];
        let e = parse_dump("dump.100.txt", cut).unwrap_err().to_string();
        assert!(e.contains("dump.100.txt"), "{e}");
    }

    #[test]
    fn a_bad_number_names_the_line_and_column() {
        let bad = GOOD.replace("0.4 0.5", "0.4 zz");
        let e = parse_dump("f", &bad).unwrap_err();
        match e {
            Error::Format { line, message, .. } => {
                assert_eq!(line, 11);
                assert!(message.contains("`y`"), "{message}");
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn a_missing_column_is_named() {
        let bad = GOOD.replace(" radius", "");
        let e = parse_dump("f", &bad).unwrap_err().to_string();
        assert!(e.contains("radius"), "{e}");
    }

    fn dump_text(step: u64, z: f64) -> String {
        format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff pp fm\n0 0.1\n0 0.006\n0 0.08\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius\n1 1 0.005 0.003 {z} 0 0 -1 0 0 0 0.001\n2 1 0.01 0.003 0.001 0.5 0 0 0 0 0 0.001\n"
        )
    }

    /// The tiny case and a temporary directory holding its two full dumps (steps 0 and 1000).
    fn two_dumps() -> (&'static str, Case, tempfile::TempDir, std::path::PathBuf) {
        let text = include_str!("../../cases/test_collapse_tiny.toml");
        let case = Case::from_toml(text).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let dumps = dir.path().join("dump");
        std::fs::create_dir(&dumps).unwrap();
        std::fs::write(dumps.join("dump.0.txt"), dump_text(0, 0.003)).unwrap();
        std::fs::write(dumps.join("dump.1000.txt"), dump_text(1000, 0.002)).unwrap();
        (text, case, dir, dumps)
    }

    #[test]
    fn a_truncated_last_dump_keeps_the_frames_before_it() {
        let _serial = crate::serial_files_and_children();
        let (text, case, dir, dumps) = two_dumps();
        let cut = dump_text(2000, 0.001);
        std::fs::write(dumps.join("dump.2000.txt"), &cut[..cut.len() - 30]).unwrap();
        let out = dir.path().join("run.nc");
        let e = convert(&case, text, &dumps, None, &out).unwrap_err();
        match &e {
            Error::Format { path, line, .. } => {
                assert!(path.ends_with("dump.2000.txt"), "{e}");
                assert_eq!(*line, 11, "{e}");
            }
            other => panic!("{other}"),
        }
        let vars = grainlab::io::read_all_variables(&out).unwrap();
        let time = &vars.iter().find(|(n, _)| n == "time").unwrap().1;
        let dt = case.dem.time_step(&case.grains);
        assert_eq!(time, &vec![0.0, 1000.0 * dt]);
        let pz = &vars.iter().find(|(n, _)| n == "pz").unwrap().1;
        assert_eq!(pz, &vec![0.003, 0.001, 0.002, 0.001]);
    }

    /// Pins a cost bug: the converted file carried the converter's own CPU time as
    /// `cpu_time` (1.02 s for a 62.9 s LIGGGHTS run), which the report took for LIGGGHTS'
    /// cost (0.02 × cfddem's).
    #[test]
    fn a_converted_run_carries_liggghts_wall_time_and_not_the_converters_cpu_time() {
        let _serial = crate::serial_files_and_children();
        let (text, case, dir, dumps) = two_dumps();
        let log = dir.path().join("log.liggghts");
        std::fs::write(
            &log,
            "Loop time of 62.8937 on 2 procs for 50000 steps with 2 atoms\n",
        )
        .unwrap();
        let out = dir.path().join("run.nc");
        convert(&case, text, &dumps, Some(&log), &out).unwrap();
        let f = netcdf::open(&out).unwrap();
        let names: Vec<String> = f.attributes().map(|a| a.name().to_string()).collect();
        assert!(!names.iter().any(|n| n == "cpu_time"), "{names:?}");
        let wall = f.attribute("wall_time").unwrap().value().unwrap();
        assert!(matches!(wall, netcdf::AttributeValue::Double(t) if t == 62.8937));
        let threads = f.attribute("threads").unwrap().value().unwrap();
        assert!(
            matches!(threads, netcdf::AttributeValue::Longlong(2)),
            "{threads:?}"
        );
    }

    #[test]
    fn loop_time_is_read_from_the_log() {
        let log = "x\nLoop time of 0.779432 on 2 procs for 5000 steps with 630 atoms, finish\n";
        assert_eq!(loop_time(log), Some((0.779432, 2)));
        assert_eq!(loop_time("nothing"), None);
    }
}
