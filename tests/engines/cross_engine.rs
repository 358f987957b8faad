//! One case file (tests/cross_engine.toml, a tiny dry collapse run until it stops) through
//! both engines, `cfddem` and `continuum`, to NetCDF, read back and compared:
//!
//! - the same dimensions and coordinates (x, z, time) and the same frame times;
//! - every variable present in both with the same dimensions and units, and the same
//!   long_name where the layout defines one variable for both engines (the coordinates,
//!   front, height); the energies and fields keep the DEM's names but say in their long
//!   names how each engine measures them (src/io), so only their units are compared;
//! - grain mass: each engine's grid-integrated grain volume is its own column (the
//!   continuum's φ0 L0 H0 W exactly, the DEM's the grains of its settled packing) in every
//!   frame, and the two differ only by the DEM's settling deficit (random loose packing);
//! - the runouts (L∞ − L0)/L0 agree within the documented model difference (see
//!   [`DEM_RUNOUTS`] and the test's last lines).
use grainlab::case::Case;
use netcdf::AttributeValue;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// DEM runouts (L∞ − L0)/L0 of tests/cross_engine.toml with `run.seed` = 1, 2, 4, 5, 6, 7,
/// 8, 9 and 3 (the file's own seed, last), measured with `cfddem run` when this test was
/// written: mean 2.818, s.d. 0.132. Ten grains across the column: the packing matters.
const DEM_RUNOUTS: [f64; 9] = [
    2.839, 2.849, 2.861, 2.908, 2.939, 2.750, 2.746, 2.946, 2.523,
];

/// One variable read back.
struct Var {
    dims: Vec<String>,
    units: String,
    long_name: String,
    values: Vec<f64>,
}

/// A run file: dimension lengths, variables, global attributes.
struct RunFile {
    dims: BTreeMap<String, usize>,
    vars: BTreeMap<String, Var>,
}

impl RunFile {
    fn read(path: &Path) -> RunFile {
        let file = netcdf::open(path).unwrap();
        let dims = file.dimensions().map(|d| (d.name(), d.len())).collect();
        let text = |v: &netcdf::Variable, name: &str| match v.attribute_value(name) {
            Some(Ok(AttributeValue::Str(s))) => s,
            other => panic!("{}: `{name}` is {other:?}", v.name()),
        };
        let vars = file
            .variables()
            .map(|v| {
                let var = Var {
                    dims: v.dimensions().iter().map(|d| d.name()).collect(),
                    units: text(&v, "units"),
                    long_name: text(&v, "long_name"),
                    values: v.get_values::<f64, _>(..).unwrap(),
                };
                (v.name(), var)
            })
            .collect();
        RunFile { dims, vars }
    }

    fn get(&self, name: &str) -> &Var {
        self.vars
            .get(name)
            .unwrap_or_else(|| panic!("no variable `{name}`"))
    }

    /// ∫ φ dx dz W (m³) in frame `f`.
    fn grain_volume(&self, f: usize, width: f64) -> f64 {
        let (x, z) = (&self.get("x").values, &self.get("z").values);
        let n = x.len() * z.len();
        let area = (x[1] - x[0]) * (z[1] - z[0]);
        self.get("phi").values[f * n..(f + 1) * n]
            .iter()
            .sum::<f64>()
            * area
            * width
    }
}

fn run_both(dir: &Path) -> (Case, RunFile, RunFile, PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cross_engine.toml");
    let (case, text) = Case::from_file(&path).unwrap();
    let (dem_out, continuum_out) = (dir.join("dem.nc"), dir.join("continuum.nc"));
    let packing = dir.join("dem.packing.nc");
    let threads = rayon::current_num_threads();
    let opts = grainlab_dem::run::RunOptions {
        threads,
        quiet: true,
        save_packing: Some(packing.clone()),
        ..Default::default()
    };
    let job = grainlab_dem::run::RunJob {
        case: &case,
        case_text: &text,
        out: &dem_out,
        opts: &opts,
    };
    grainlab_dem::with_law(&case, job).unwrap();
    let opts = grainlab_continuum::run::RunOptions {
        threads,
        quiet: true,
        ..Default::default()
    };
    grainlab_continuum::run::run(&case, &text, &continuum_out, &opts).unwrap();
    (
        case,
        RunFile::read(&dem_out),
        RunFile::read(&continuum_out),
        packing,
    )
}

#[test]
fn one_case_through_both_engines_reads_back_alike() {
    let dir = tempfile::tempdir().unwrap();
    let (case, dem, cont, packing) = run_both(dir.path());

    // Layout: dimensions, coordinates, frame times.
    for d in ["time", "x", "z"] {
        assert_eq!(dem.dims.get(d), cont.dims.get(d), "dimension {d}");
    }
    assert_eq!(dem.dims["time"], 21, "0 to 0.4 s every 0.02 s");
    for c in ["x", "z", "time"] {
        let (a, b) = (&dem.get(c).values, &cont.get(c).values);
        assert_eq!(a.len(), b.len(), "{c}");
        for (p, q) in a.iter().zip(b) {
            assert!((p - q).abs() < 1e-12, "{c}: {a:?} vs {b:?}");
        }
    }

    // Shared variables: present in both, same dimensions and units; one long name where the
    // layout defines one variable for both engines.
    let same_definition = ["time", "x", "z", "front", "height"];
    let shared: Vec<&String> = dem
        .vars
        .keys()
        .filter(|n| cont.vars.contains_key(*n))
        .collect();
    for name in [
        "time",
        "x",
        "z",
        "kinetic_energy",
        "potential_energy",
        "front",
        "height",
        "phi",
        "u",
        "w",
    ] {
        assert!(shared.iter().any(|n| *n == name), "`{name}` not in both");
    }
    for name in shared {
        let (a, b) = (dem.get(name), cont.get(name));
        assert_eq!(a.dims, b.dims, "{name}");
        assert_eq!(a.units, b.units, "{name}");
        assert!(!a.long_name.is_empty() && !b.long_name.is_empty(), "{name}");
        if same_definition.contains(&name.as_str()) {
            assert_eq!(a.long_name, b.long_name, "{name}");
        }
    }

    // Grain mass. The continuum starts from φ0 L0 H0 W exactly; the DEM from the grains of
    // its settled packing. Each keeps its own in every frame (the coarse-graining kernel is
    // renormalised at the walls, the continuum's transport is conservative).
    let (l0, h0, w) = (case.column.length, case.column.height, case.domain.width);
    let continuum_volume = case.column.packing * l0 * h0 * w;
    let pk = grainlab::io::read_packing(&packing).unwrap();
    let dem_volume: f64 = pk
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    for f in 0..dem.dims["time"] {
        let (vd, vc) = (dem.grain_volume(f, w), cont.grain_volume(f, w));
        assert!(
            (vd / dem_volume - 1.0).abs() < 1e-6,
            "DEM frame {f}: {vd} vs {dem_volume}"
        );
        assert!(
            (vc / continuum_volume - 1.0).abs() < 1e-6,
            "continuum frame {f}: {vc} vs {continuum_volume}"
        );
    }
    let settled = dem_volume / (l0 * h0 * w);
    println!(
        "DEM settled packing {settled:.4}, continuum φ0 {}",
        case.column.packing
    );
    // The two columns differ by the DEM's settling deficit: its frictional grains settle near
    // random loose packing (0.540–0.553 over the nine packings of DEM_RUNOUTS; Onoda &
    // Liniger 1990: 0.555), below the φ0 = 0.6 the continuum is given.
    assert!(
        settled <= case.column.packing && settled > 0.53,
        "{settled}"
    );

    // Runouts.
    let runout = |f: &RunFile| (f.get("front").values.last().unwrap() - l0) / l0;
    let (rd, rc) = (runout(&dem), runout(&cont));
    println!("runout: cfddem {rd:.3}, continuum {rc:.3}");
    // Regression pin: this run is the ensemble's seed-3 member, so the ensemble is still
    // that of this DEM (remeasure it if the DEM's results change).
    assert!((rd - DEM_RUNOUTS[8]).abs() < 1e-3, "{rd}");
    // The continuum against the DEM ensemble's mean. Tolerance, summed: the documented model
    // difference, continuum 3.48 vs DEM 3.63 on the small case (4 %, docs/continuum.md,
    // docs/dem-vs-liggghts.md); the continuum's resolution error at this case's 8 cells per
    // L0 (its runout is 2.92 at 16 cells: 8 %); twice the standard error of the DEM mean.
    let n = DEM_RUNOUTS.len() as f64;
    let mean = DEM_RUNOUTS.iter().sum::<f64>() / n;
    let sd = (DEM_RUNOUTS.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let tolerance = 0.04 + 0.08 + 2.0 * sd / n.sqrt() / mean;
    assert!(
        (rc / mean - 1.0).abs() < tolerance,
        "continuum runout {rc:.3} vs DEM {mean:.3} ± {sd:.3}: more than {:.0} % apart",
        100.0 * tolerance
    );
}
