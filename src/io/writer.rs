//! The CF-1.10 NetCDF run file, written frame by frame and synced after each frame.
//!
//! Layout (NetCDF-4, every data variable `double` with `units`, `long_name` and
//! `_FillValue = NaN`):
//!
//! ```text
//! dimensions: time = UNLIMITED; z = nz; x = nx; particle = N (only with particles)
//! variables:  time(time) [s], x(x) [m], z(z) [m], particle(particle) [int64 index]
//!             <series>(time), <field>(time, z, x), <particle variable>(time, particle)
//! ```
//!
//! Which variables, with which attributes, is the [`super::layout`] ([`Writer::define_layout`]).
//!
//! Fields are stored row-major with z outer, exactly as [`Grid2::idx`]. Global attributes:
//! `Conventions = "CF-1.10"`, `title`, `model`, `source`, `grainlab_version`, `case` (the
//! full case-file text), `case_sha256`, `threads`, `seed`, `history`, `date_created`, the
//! caller's `extra` attributes, and, written by [`Writer::finish`] only, `wall_time` (s),
//! `cpu_time` (s: the user + system CPU time the writing process used, all threads, from
//! `getrusage`, since it created the file — the packing's preparation before it is not
//! counted; for a resumed run, since it reopened the file) and `frames`.
//!
//! Crash safety: the time dimension is unlimited and [`Writer::write_frame`] ends with
//! `nc_sync`, so a run that is killed leaves a file holding every frame completed so far
//! (tested by killing a child process with SIGKILL). Within a frame `time` is written last: a
//! record whose `time` is missing (NetCDF's default fill, 9.97e36, or unreadable) was cut by
//! the kill and must be dropped. A file without the `wall_time` attribute did not finish;
//! [`Writer::reopen`] continues it after a given frame (see [`super::output`] for resume).
use super::layout::{self, Coordinate, Frame, Kind, Layout, COORDINATES};
use super::{nc_error, utc_now};
use crate::error::Result;
use crate::grid::Grid2;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Global attributes that differ between two runs of the same case on the same machine
/// (timing, thread count, creation date): ignore them when comparing two files.
pub const VOLATILE_ATTRS: &[&str] = &[
    "wall_time",
    "cpu_time",
    "threads",
    "history",
    "date_created",
];

/// Global attributes set by the writer itself; [`RunAttrs::extra`] may not use them.
const RESERVED_ATTRS: &[&str] = &[
    "Conventions",
    "title",
    "model",
    "source",
    "grainlab_version",
    "case",
    "case_sha256",
    "threads",
    "seed",
    "history",
    "date_created",
    "wall_time",
    "cpu_time",
    "frames",
];

/// Chunk length along time of the series (values per HDF5 chunk).
const SERIES_CHUNK: usize = 512;

/// Deflate level of fields and particle variables (1: fast, most of the gain).
const DEFLATE: i32 = 1;

/// What a run file says about the run that wrote it.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RunAttrs {
    /// Model that wrote the file, e.g. "dem", "liggghts", "continuum".
    pub model: String,
    /// Full text of the case file (stored as `case`, hashed into `case_sha256`).
    pub case_text: String,
    /// Title (the case's `title`); empty gives `"grainlab <model> run"`.
    pub title: String,
    /// Worker threads used.
    pub threads: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Further global attributes (name, text); names must not be the writer's own.
    pub extra: Vec<(String, String)>,
}

/// Writes a coordinate's units, long name and further attributes on `var`.
fn describe(var: &mut netcdf::VariableMut<'_>, c: &Coordinate) -> netcdf::Result<()> {
    var.put_attribute("units", c.units)?;
    var.put_attribute("long_name", c.long_name)?;
    for (name, value) in c.attributes {
        var.put_attribute(name, *value)?;
    }
    Ok(())
}

/// A run file being written: define the variables, then write frames, then finish.
pub struct Writer {
    file: netcdf::FileMut,
    path: PathBuf,
    grid: Grid2,
    n_particles: Option<usize>,
    vars: Vec<(String, Kind)>,
    frames: usize,
    last_time: f64,
    /// The process's CPU time when the file was created or reopened (s).
    cpu_start: Option<f64>,
}

/// Lower-case hex SHA-256 of `text`.
pub(crate) fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl Writer {
    /// Creates (or overwrites) the run file at `path` with its global attributes, the
    /// dimensions time (unlimited), z, x and, if `n_particles` is `Some(n)` with n > 0,
    /// particle, and the coordinate variables.
    pub fn create(
        path: &Path,
        attrs: &RunAttrs,
        grid: &Grid2,
        n_particles: Option<usize>,
    ) -> Result<Writer> {
        let fail = |m: String| nc_error(path, m);
        if n_particles == Some(0) {
            return Err(fail(
                "a particle dimension needs at least one particle (pass None for a file \
                 without particle variables)"
                    .into(),
            ));
        }
        if grid.is_empty() {
            return Err(fail("the grid has no cell".into()));
        }
        for (name, _) in &attrs.extra {
            if name.is_empty() || RESERVED_ATTRS.contains(&name.as_str()) {
                return Err(fail(format!(
                    "extra global attribute `{name}` is reserved or empty"
                )));
            }
        }
        let nc = |e: netcdf::Error| nc_error(path, e);
        let mut file = netcdf::create(path).map_err(nc)?;

        let title = if attrs.title.is_empty() {
            format!("grainlab {} run", attrs.model)
        } else {
            attrs.title.clone()
        };
        let now = utc_now();
        let version = crate::VERSION;
        let text_attrs: [(&str, String); 9] = [
            ("Conventions", "CF-1.10".into()),
            ("title", title),
            ("model", attrs.model.clone()),
            ("source", format!("grainlab {version} ({})", attrs.model)),
            ("grainlab_version", version.into()),
            ("case", attrs.case_text.clone()),
            ("case_sha256", sha256_hex(&attrs.case_text)),
            (
                "history",
                format!("{now} created by grainlab {version} ({})", attrs.model),
            ),
            ("date_created", now.clone()),
        ];
        for (name, value) in text_attrs {
            file.add_attribute(name, value).map_err(nc)?;
        }
        let threads = i64::try_from(attrs.threads).unwrap_or(i64::MAX);
        file.add_attribute("threads", threads).map_err(nc)?;
        file.add_attribute("seed", attrs.seed).map_err(nc)?;
        for (name, value) in &attrs.extra {
            file.add_attribute(name, value.as_str()).map_err(nc)?;
        }

        file.add_unlimited_dimension("time").map_err(nc)?;
        file.add_dimension("z", grid.nz).map_err(nc)?;
        file.add_dimension("x", grid.nx).map_err(nc)?;
        if let Some(n) = n_particles {
            file.add_dimension("particle", n).map_err(nc)?;
        }

        {
            let mut t = file
                .add_variable::<f64>(layout::TIME.name, &["time"])
                .map_err(nc)?;
            t.set_chunking(&[SERIES_CHUNK]).map_err(nc)?;
            describe(&mut t, &layout::TIME).map_err(nc)?;
        }
        for (c, values) in [(layout::X, grid.x_centres()), (layout::Z, grid.z_centres())] {
            let mut v = file.add_variable::<f64>(c.name, &[c.name]).map_err(nc)?;
            describe(&mut v, &c).map_err(nc)?;
            v.put_values(&values, ..).map_err(nc)?;
        }
        if let Some(n) = n_particles {
            let mut p = file
                .add_variable::<i64>(layout::PARTICLE.name, &["particle"])
                .map_err(nc)?;
            describe(&mut p, &layout::PARTICLE).map_err(nc)?;
            let index: Vec<i64> = (0..n).map(|i| i as i64).collect();
            p.put_values(&index, ..).map_err(nc)?;
        }
        file.sync().map_err(nc)?;

        Ok(Writer {
            file,
            path: path.to_path_buf(),
            grid: *grid,
            n_particles,
            vars: Vec::new(),
            frames: 0,
            last_time: f64::NEG_INFINITY,
            cpu_start: super::process_cpu_time(),
        })
    }

    /// Defines every variable of `layout`, in its order.
    pub fn define_layout(&mut self, layout: &Layout) -> Result<()> {
        for v in layout.variables() {
            self.define(v.name, v.units, v.long_name, v.kind)?;
        }
        Ok(())
    }

    /// Reopens the run file at `path`, written with `grid` and `layout`, to continue it after
    /// its first `frames` frames (a killed run resumed from its checkpoint): the next
    /// [`Writer::write`] writes frame `frames`, over whatever record the killed run had
    /// started there. Refused if the file's grid, particle count or variables are not those
    /// of `grid` and `layout`, or if it has fewer complete frames. Adds a line to `history`.
    pub fn reopen(path: &Path, grid: &Grid2, layout: &Layout, frames: usize) -> Result<Writer> {
        let fail = |m: String| nc_error(path, m);
        let nc = |e: netcdf::Error| nc_error(path, e);
        let mut file = netcdf::append(path).map_err(nc)?;
        let dim = |name: &str| file.dimension(name).map(|d| d.len());
        if dim("z") != Some(grid.nz) || dim("x") != Some(grid.nx) {
            return Err(fail(format!(
                "its grid is {:?} x {:?} cells, the case's {} x {}",
                dim("x"),
                dim("z"),
                grid.nx,
                grid.nz
            )));
        }
        let n_particles = if layout.has_particles() {
            Some(dim("particle").ok_or_else(|| fail("it has no particle dimension".into()))?)
        } else {
            None
        };
        for v in layout.variables() {
            let dims: Option<Vec<String>> = file
                .variable(v.name)
                .map(|var| var.dimensions().iter().map(|d| d.name()).collect());
            if dims
                .as_deref()
                .map(|d| d.iter().map(String::as_str).collect::<Vec<_>>())
                != Some(v.kind.dimensions().to_vec())
            {
                return Err(fail(format!(
                    "it has no {} `{}` on {:?}: not a run file of this engine and case",
                    v.kind.describe(),
                    v.name,
                    v.kind.dimensions()
                )));
            }
        }
        let times: Vec<f64> = match dim("time") {
            Some(n) if n >= frames && frames > 0 => file
                .variable("time")
                .ok_or_else(|| fail("it has no time variable".into()))?
                .get_values((&[0][..], &[frames][..]))
                .map_err(nc)?,
            n => {
                return Err(fail(format!(
                    "it holds {} records, the checkpoint {frames} frames",
                    n.unwrap_or(0)
                )))
            }
        };
        let last_time = times[frames - 1];
        if !last_time.is_finite() || last_time.abs() >= 1e30 {
            return Err(fail(format!(
                "frame {} has no time: the file was cut before its checkpoint",
                frames - 1
            )));
        }
        let history = match file.attribute("history").and_then(|a| a.value().ok()) {
            Some(netcdf::AttributeValue::Str(h)) => h + "\n",
            _ => String::new(),
        };
        let line = format!(
            "{} resumed after frame {} by grainlab {}",
            utc_now(),
            frames - 1,
            crate::VERSION
        );
        file.add_attribute("history", history + &line).map_err(nc)?;
        file.sync().map_err(nc)?;
        Ok(Writer {
            file,
            path: path.to_path_buf(),
            grid: *grid,
            n_particles,
            vars: layout
                .variables()
                .iter()
                .map(|v| (v.name.to_string(), v.kind))
                .collect(),
            frames,
            last_time,
            cpu_start: super::process_cpu_time(),
        })
    }

    /// The global attribute `name` if it is text.
    pub fn text_attribute(&self, name: &str) -> Option<String> {
        match self.file.attribute(name)?.value().ok()? {
            netcdf::AttributeValue::Str(s) => Some(s),
            _ => None,
        }
    }

    /// Defines a scalar time series `name` on (time).
    pub fn define_series(&mut self, name: &str, units: &str, long_name: &str) -> Result<()> {
        self.define(name, units, long_name, Kind::Series)
    }

    /// Defines a grid field `name` on (time, z, x), stored as [`Grid2::idx`].
    pub fn define_field(&mut self, name: &str, units: &str, long_name: &str) -> Result<()> {
        self.define(name, units, long_name, Kind::Field)
    }

    /// Defines a per-particle variable `name` on (time, particle); the file must have been
    /// created with `n_particles = Some(_)`.
    pub fn define_particle(&mut self, name: &str, units: &str, long_name: &str) -> Result<()> {
        self.define(name, units, long_name, Kind::Particle)
    }

    fn define(&mut self, name: &str, units: &str, long_name: &str, kind: Kind) -> Result<()> {
        if self.frames > 0 {
            return Err(self.fail(format!(
                "`{name}` defined after the first frame: define every variable first"
            )));
        }
        if name.is_empty()
            || COORDINATES.contains(&name)
            || self.vars.iter().any(|(n, _)| n == name)
        {
            return Err(self.fail(format!(
                "variable name `{name}` is empty, a coordinate or already defined"
            )));
        }
        let dims = kind.dimensions();
        let chunks = match (kind, self.n_particles) {
            (Kind::Series, _) => vec![SERIES_CHUNK],
            (Kind::Field, _) => vec![1, self.grid.nz, self.grid.nx],
            (Kind::Particle, Some(n)) => vec![1, n],
            (Kind::Particle, None) => {
                return Err(self.fail(format!(
                    "particle variable `{name}`: the file was created without particles"
                )))
            }
        };
        let path = self.path.clone();
        let nc = |e: netcdf::Error| nc_error(&path, format!("variable `{name}`: {e}"));
        let mut var = self.file.add_variable::<f64>(name, dims).map_err(nc)?;
        var.set_chunking(&chunks).map_err(nc)?;
        if kind != Kind::Series {
            var.set_compression(DEFLATE, true).map_err(nc)?;
        }
        var.set_fill_value(f64::NAN).map_err(nc)?;
        var.put_attribute("units", units).map_err(nc)?;
        var.put_attribute("long_name", long_name).map_err(nc)?;
        self.vars.push((name.to_string(), kind));
        Ok(())
    }

    /// Appends one record at `time` (s): every defined variable must be given exactly once,
    /// series as values, fields with [`Grid2::len`] values, particle variables with one value
    /// per particle (NaN for a particle that has left). Times must increase. The frame is
    /// checked before anything is written, `time` is written last, then the file is synced.
    pub fn write_frame(
        &mut self,
        time: f64,
        series: &[(&str, f64)],
        fields: &[(&str, &[f64])],
        particles: &[(&str, &[f64])],
    ) -> Result<()> {
        self.check_frame(time, series, fields, particles)?;
        let frame = self.frames;
        let (nz, nx) = (self.grid.nz, self.grid.nx);
        let path = self.path.clone();
        let nc = |name: &str, e: netcdf::Error| {
            nc_error(&path, format!("frame {frame}, variable `{name}`: {e}"))
        };
        let mut put = |name: &str, values: &[f64], start: &[usize], count: &[usize]| {
            let mut var = self
                .file
                .variable_mut(name)
                .ok_or_else(|| nc_error(&path, format!("variable `{name}` vanished")))?;
            var.put_values(values, (start, count))
                .map_err(|e| nc(name, e))
        };
        for &(name, v) in series {
            put(name, &[v], &[frame], &[1])?;
        }
        for &(name, values) in fields {
            put(name, values, &[frame, 0, 0], &[1, nz, nx])?;
        }
        let n = self.n_particles.unwrap_or(0);
        for &(name, values) in particles {
            put(name, values, &[frame, 0], &[1, n])?;
        }
        put("time", &[time], &[frame], &[1])?;
        self.file.sync().map_err(|e| nc("(sync)", e))?;
        self.frames += 1;
        self.last_time = time;
        Ok(())
    }

    /// [`Writer::write_frame`] of a [`Frame`].
    pub fn write(&mut self, frame: &Frame) -> Result<()> {
        self.write_frame(frame.time, &frame.series, &frame.fields, &frame.particles)
    }

    /// Refuses a frame that would not be complete and consistent.
    fn check_frame(
        &self,
        time: f64,
        series: &[(&str, f64)],
        fields: &[(&str, &[f64])],
        particles: &[(&str, &[f64])],
    ) -> Result<()> {
        if !time.is_finite() || time <= self.last_time {
            return Err(self.fail(format!(
                "frame {}: time {time} s is not finite or not after the previous frame ({} s)",
                self.frames, self.last_time
            )));
        }
        let mut given = vec![false; self.vars.len()];
        let entries = series
            .iter()
            .map(|&(n, _)| (n, Kind::Series, 1))
            .chain(fields.iter().map(|&(n, v)| (n, Kind::Field, v.len())))
            .chain(particles.iter().map(|&(n, v)| (n, Kind::Particle, v.len())));
        for (name, kind, len) in entries {
            let Some(j) = self.vars.iter().position(|(n, _)| n == name) else {
                return Err(self.fail(format!("frame {}: `{name}` is not defined", self.frames)));
            };
            let defined = self.vars[j].1;
            if defined != kind {
                return Err(self.fail(format!(
                    "frame {}: `{name}` is a {}, given as a {}",
                    self.frames,
                    defined.describe(),
                    kind.describe()
                )));
            }
            if given[j] {
                return Err(self.fail(format!("frame {}: `{name}` given twice", self.frames)));
            }
            given[j] = true;
            let wanted = match kind {
                Kind::Series => 1,
                Kind::Field => self.grid.len(),
                Kind::Particle => self.n_particles.unwrap_or(0),
            };
            if len != wanted {
                return Err(self.fail(format!(
                    "frame {}: `{name}` has {len} values, {wanted} expected",
                    self.frames
                )));
            }
        }
        let missing: Vec<&str> = self
            .vars
            .iter()
            .zip(&given)
            .filter(|(_, &g)| !g)
            .map(|((n, _), _)| n.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(self.fail(format!(
                "frame {}: missing {}",
                self.frames,
                missing.join(", ")
            )));
        }
        Ok(())
    }

    /// Number of frames written.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Time of the last frame written (s; −∞ before the first).
    pub fn last_time(&self) -> f64 {
        self.last_time
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the global attributes `wall_time` (s), `cpu_time` (s) and `frames`, and closes
    /// the file.
    pub fn finish(self, wall_time_s: f64) -> Result<()> {
        self.close(wall_time_s, true)
    }

    /// [`Writer::finish`] for a file converted from another code's run (LIGGGHTS' dumps):
    /// `wall_time` is that run's, and no `cpu_time` is written, since the CPU this process
    /// used converting is not the run's (readers then fall back on wall time × threads).
    pub fn finish_converted(self, wall_time_s: f64) -> Result<()> {
        self.close(wall_time_s, false)
    }

    fn close(self, wall_time_s: f64, own_cpu: bool) -> Result<()> {
        let Writer {
            mut file,
            path,
            frames,
            cpu_start,
            ..
        } = self;
        let nc = |e: netcdf::Error| nc_error(&path, e);
        file.add_attribute("wall_time", wall_time_s).map_err(nc)?;
        if let (true, Some(start), Some(now)) = (own_cpu, cpu_start, super::process_cpu_time()) {
            file.add_attribute("cpu_time", now - start).map_err(nc)?;
        }
        let frames = i64::try_from(frames).unwrap_or(i64::MAX);
        file.add_attribute("frames", frames).map_err(nc)?;
        file.close().map_err(nc)
    }

    fn fail(&self, message: String) -> crate::Error {
        nc_error(&self.path, message)
    }
}

/// Every variable of the NetCDF file at `path` as (name, values converted to f64), sorted by
/// name; multi-dimensional variables are flattened in C order. For comparing two files.
pub fn read_all_variables(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    let file = netcdf::open(path).map_err(|e| nc_error(path, e))?;
    let mut out = Vec::new();
    for var in file.variables() {
        let name = var.name();
        let values = if var.len() == 0 {
            Vec::new()
        } else {
            var.get_values::<f64, _>(..)
                .map_err(|e| nc_error(path, format!("variable `{name}`: {e}")))?
        };
        out.push((name, values));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Every global attribute of the NetCDF file at `path` as (name, value rendered as text),
/// sorted by name. With [`VOLATILE_ATTRS`] left out, two runs of the same case must agree.
pub fn read_global_attributes(path: &Path) -> Result<Vec<(String, String)>> {
    let file = netcdf::open(path).map_err(|e| nc_error(path, e))?;
    let mut out = Vec::new();
    for attr in file.attributes() {
        let name = attr.name().to_string();
        let value = attr
            .value()
            .map_err(|e| nc_error(path, format!("attribute `{name}`: {e}")))?;
        let text = match value {
            netcdf::AttributeValue::Str(s) => s,
            other => format!("{other:?}"),
        };
        out.push((name, text));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::tests::serial;
    use netcdf::AttributeValue;

    const CASE: &str = "title = \"test\"\n[domain]\nlength = 0.4\n";

    fn attrs() -> RunAttrs {
        RunAttrs {
            model: "dem".into(),
            case_text: CASE.into(),
            title: "writer test".into(),
            threads: 3,
            seed: u64::MAX - 7,
            extra: vec![("kernel".into(), "gaussian".into())],
        }
    }

    fn grid() -> Grid2 {
        Grid2::new(0.04, 0.02, 0.01)
    }

    /// A writer with one variable of each kind, and the frame-n data.
    fn sample(path: &Path) -> Writer {
        let mut w = Writer::create(path, &attrs(), &grid(), Some(3)).unwrap();
        w.define_series("kinetic_energy", "J", "kinetic energy of the grains")
            .unwrap();
        w.define_field("phi", "1", "solid volume fraction").unwrap();
        w.define_particle("vx", "m s-1", "x velocity of the particle")
            .unwrap();
        w
    }

    fn frame_data(n: usize) -> (f64, Vec<f64>, Vec<f64>) {
        let phi = (0..grid().len()).map(|c| (c + n) as f64 * 0.01).collect();
        let vx = vec![n as f64, -1.0, f64::NAN];
        (0.1 * n as f64, phi, vx)
    }

    fn write(w: &mut Writer, n: usize) {
        let (t, phi, vx) = frame_data(n);
        w.write_frame(
            t,
            &[("kinetic_energy", 2.0 * t)],
            &[("phi", &phi)],
            &[("vx", &vx)],
        )
        .unwrap();
    }

    fn text(file: &netcdf::File, name: &str) -> String {
        match file.attribute(name).unwrap().value().unwrap() {
            AttributeValue::Str(s) => s,
            other => panic!("{name}: {other:?}"),
        }
    }

    #[test]
    fn roundtrip_with_attributes() {
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.nc");
        let mut w = sample(&path);
        for n in 0..3 {
            write(&mut w, n);
        }
        assert_eq!(w.frames(), 3);
        w.finish(12.5).unwrap();

        let file = netcdf::open(&path).unwrap();
        assert_eq!(text(&file, "Conventions"), "CF-1.10");
        assert_eq!(text(&file, "title"), "writer test");
        assert_eq!(text(&file, "model"), "dem");
        assert_eq!(text(&file, "grainlab_version"), crate::VERSION);
        assert_eq!(text(&file, "case"), CASE);
        assert_eq!(text(&file, "case_sha256"), sha256_hex(CASE));
        assert_eq!(text(&file, "kernel"), "gaussian");
        assert!(text(&file, "history").contains("created by grainlab"));
        let num = |name: &str| file.attribute(name).unwrap().value().unwrap();
        assert_eq!(num("seed"), AttributeValue::Ulonglong(u64::MAX - 7));
        assert_eq!(num("threads"), AttributeValue::Longlong(3));
        assert_eq!(num("frames"), AttributeValue::Longlong(3));
        assert_eq!(num("wall_time"), AttributeValue::Double(12.5));

        let time = file.dimension("time").unwrap();
        assert!(time.is_unlimited());
        assert_eq!(time.len(), 3);
        for var in file.variables() {
            let name = var.name();
            assert!(var.attribute("units").is_some(), "{name} has no units");
            assert!(
                var.attribute("long_name").is_some(),
                "{name} has no long_name"
            );
        }
        let phi = file.variable("phi").unwrap();
        let dims: Vec<String> = phi.dimensions().iter().map(|d| d.name()).collect();
        assert_eq!(dims, ["time", "z", "x"]);
        let x: Vec<f64> = file.variable("x").unwrap().get_values(..).unwrap();
        assert_eq!(x, grid().x_centres());

        let all = read_all_variables(&path).unwrap();
        let names: Vec<&str> = all.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            ["kinetic_energy", "particle", "phi", "time", "vx", "x", "z"]
        );
        let get = |name: &str| &all.iter().find(|(n, _)| n == name).unwrap().1;
        assert_eq!(get("time"), &vec![0.0, 0.1, 0.2]);
        assert_eq!(get("particle"), &vec![0.0, 1.0, 2.0]);
        let (_, phi2, vx2) = frame_data(2);
        assert_eq!(&get("phi")[2 * grid().len()..], &phi2[..]);
        assert_eq!(get("vx")[6], vx2[0]);
        assert!(get("vx")[8].is_nan());

        let globals = read_global_attributes(&path).unwrap();
        assert!(globals.iter().any(|(n, v)| n == "model" && v == "dem"));
        assert!(globals.windows(2).all(|p| p[0].0 < p[1].0));
    }

    #[test]
    fn a_file_dropped_without_finish_keeps_its_frames() {
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("dropped.nc");
        let mut w = sample(&path);
        write(&mut w, 0);
        write(&mut w, 1);
        drop(w);
        let file = netcdf::open(&path).unwrap();
        assert_eq!(file.dimension_len("time"), Some(2));
        assert!(file.attribute("wall_time").is_none());
    }

    /// Set in the child process of the killed-run test: the file it writes.
    const KILLED_CHILD: &str = "GRAINLAB_TEST_KILLED_RUN_FILE";

    #[test]
    fn a_killed_run_leaves_a_readable_file() {
        if let Some(path) = std::env::var_os(KILLED_CHILD) {
            // The child: three frames and half of a fourth (a field, no time, no sync), then
            // it says so and waits to be killed (SIGKILL: no destructor runs, the file is
            // never closed).
            let path = PathBuf::from(path);
            let mut w = sample(&path);
            for n in 0..3 {
                write(&mut w, n);
            }
            let (_, phi, _) = frame_data(3);
            let mut var = w.file.variable_mut("phi").unwrap();
            var.put_values(&phi, (&[3, 0, 0][..], &[1, 2, 4][..]))
                .unwrap();
            std::fs::write(path.with_extension("ready"), "").unwrap();
            std::thread::sleep(std::time::Duration::from_secs(60));
            std::process::abort();
        }
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("killed.nc");
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "io::writer::tests::a_killed_run_leaves_a_readable_file",
                "--test-threads=1",
            ])
            .env(KILLED_CHILD, &path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let ready = path.with_extension("ready");
        let start = std::time::Instant::now();
        while !ready.exists() {
            if let Some(status) = child.try_wait().unwrap() {
                panic!("the child ended before being killed: {status}");
            }
            assert!(start.elapsed().as_secs() < 30, "the child never got ready");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        child.kill().unwrap(); // SIGKILL
        assert!(!child.wait().unwrap().success());

        let file = netcdf::open(&path).expect("a killed run's file opens");
        assert!(file.attribute("wall_time").is_none());
        let time: Vec<f64> = file.variable("time").unwrap().get_values(..).unwrap();
        let complete: Vec<f64> = time.into_iter().filter(|t| t.abs() < 1e30).collect();
        assert_eq!(complete, [0.0, 0.1, 0.2]);
        let phi: Vec<f64> = file
            .variable("phi")
            .unwrap()
            .get_values((&[2, 0, 0][..], &[1, 2, 4][..]))
            .unwrap();
        assert_eq!(phi, frame_data(2).1);
        assert!(read_all_variables(&path).is_ok());
    }

    #[test]
    fn misuse_is_an_error_not_a_panic() {
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.nc");
        let mut w = sample(&path);
        let (_, phi, vx) = frame_data(0);
        let ok_series = [("kinetic_energy", 1.0)];
        let bad = [
            w.write_frame(0.0, &ok_series, &[("phi", &phi[1..])], &[("vx", &vx)]),
            w.write_frame(0.0, &ok_series, &[("phi", &phi)], &[]),
            w.write_frame(
                0.0,
                &ok_series,
                &[("phi", &phi), ("phi", &phi)],
                &[("vx", &vx)],
            ),
            w.write_frame(0.0, &[("nope", 1.0)], &[("phi", &phi)], &[("vx", &vx)]),
            w.write_frame(0.0, &ok_series, &[("vx", &vx)], &[("phi", &phi)]),
            w.write_frame(f64::NAN, &ok_series, &[("phi", &phi)], &[("vx", &vx)]),
        ];
        for r in bad {
            assert!(matches!(r, Err(crate::Error::NetCdf { .. })), "{r:?}");
        }
        assert_eq!(w.frames(), 0);
        assert!(w.define_series("time", "s", "again").is_err());
        assert!(w.define_series("phi", "1", "again").is_err());
        write(&mut w, 1);
        assert!(w.define_series("late", "1", "too late").is_err());
        let (_, phi, vx) = frame_data(0);
        assert!(w
            .write_frame(0.0, &ok_series, &[("phi", &phi)], &[("vx", &vx)])
            .is_err());

        let other = dir.path().join("other.nc");
        let mut no_particles = Writer::create(&other, &attrs(), &grid(), None).unwrap();
        assert!(no_particles
            .define_particle("vx", "m s-1", "x velocity")
            .is_err());
        let other = dir.path().join("other2.nc");
        assert!(Writer::create(&other, &attrs(), &grid(), Some(0)).is_err());
        let mut reserved = attrs();
        reserved.extra.push(("seed".into(), "1".into()));
        assert!(Writer::create(&other, &reserved, &grid(), None).is_err());
        let nowhere = dir.path().join("no/such/dir/run.nc");
        let err = Writer::create(&nowhere, &attrs(), &grid(), None)
            .err()
            .unwrap();
        assert!(err.to_string().contains("no/such/dir"), "{err}");
    }
}
