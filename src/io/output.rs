//! A run's output: the run file ([`Writer`], laid out by a [`Layout`]) and its
//! [`Checkpoint`], written together at every frame, so that a killed run can be resumed.
//!
//! At each frame, [`Output::write`] writes the frame and syncs the run file, then writes the
//! engine's checkpoint atomically to `OUT.checkpoint` with the frame count, the frame's time,
//! the model and the case's SHA-256. A kill between the two leaves the previous checkpoint:
//! the resumed run then writes the last frame again, with the same values. [`Output::resume`]
//! reopens the file after the checkpoint's frames; [`Output::finish`] closes the file and
//! removes the checkpoint.
use super::checkpoint::Checkpoint;
use super::layout::{Frame, Layout};
use super::nc_error;
use super::writer::{sha256_hex, RunAttrs, Writer};
use crate::error::Result;
use crate::grid::Grid2;
use std::path::{Path, PathBuf};

/// The run file and its checkpoint.
pub struct Output {
    writer: Writer,
    checkpoint: PathBuf,
    model: String,
    case_sha256: String,
}

impl Output {
    /// A new run file at `path` (see [`Writer::create`]) with the variables of `layout`;
    /// `n_particles` is the grain count if the layout has particle variables.
    pub fn create(
        path: &Path,
        attrs: &RunAttrs,
        grid: &Grid2,
        layout: &Layout,
        n_particles: usize,
    ) -> Result<Output> {
        let mut writer = Writer::create(
            path,
            attrs,
            grid,
            layout.has_particles().then_some(n_particles),
        )?;
        writer.define_layout(layout)?;
        let checkpoint = Checkpoint::path_for(path);
        // A checkpoint of an earlier run of the same name is not this run's.
        let _ = std::fs::remove_file(&checkpoint);
        Ok(Output {
            writer,
            checkpoint,
            model: attrs.model.clone(),
            case_sha256: sha256_hex(&attrs.case_text),
        })
    }

    /// Reopens the run file at `path`, killed while writing `case_text` with `model`, `grid`
    /// and `layout`, after the frames of its checkpoint; returns it with the checkpoint.
    /// Refused with the reason if the run finished, has no checkpoint, or was written by
    /// another model or from another case text.
    pub fn resume(
        path: &Path,
        case_text: &str,
        model: &str,
        grid: &Grid2,
        layout: &Layout,
    ) -> Result<(Output, Checkpoint)> {
        let fail = |m: String| nc_error(path, format!("cannot resume: {m}"));
        let checkpoint = Checkpoint::path_for(path);
        {
            let file = netcdf::open(path).map_err(|e| fail(e.to_string()))?;
            if file.attribute("wall_time").is_some() {
                return Err(fail("the run finished (the file has `wall_time`)".into()));
            }
        }
        if !checkpoint.exists() {
            return Err(fail(format!(
                "it has no checkpoint {} (killed before its first frame, or not a run file)",
                checkpoint.display()
            )));
        }
        let ck = Checkpoint::read(&checkpoint)?;
        let sha = sha256_hex(case_text);
        if ck.text("case_sha256")? != sha {
            return Err(fail(
                "its checkpoint was written from another case file (case_sha256 differs)".into(),
            ));
        }
        if ck.text("model")? != model {
            return Err(fail(format!(
                "it was written by `{}`, this run is `{model}`",
                ck.text("model")?
            )));
        }
        let frames = usize::try_from(ck.u64("frames")?).unwrap_or(usize::MAX);
        let writer = Writer::reopen(path, grid, layout, frames)?;
        if writer.text_attribute("case").as_deref() != Some(case_text) {
            return Err(fail(
                "its `case` attribute is not the text of the case file given".into(),
            ));
        }
        if writer.last_time().to_bits() != ck.f64("time")?.to_bits() {
            return Err(fail(format!(
                "frame {} is at t = {} s in the file, {} s in the checkpoint",
                frames - 1,
                writer.last_time(),
                ck.f64("time")?
            )));
        }
        Ok((
            Output {
                writer,
                checkpoint,
                model: model.to_string(),
                case_sha256: sha,
            },
            ck,
        ))
    }

    /// Writes `frame` (synced), then the checkpoint `state` (the engine's state at the frame)
    /// with the frame count (`frames`), the frame's time (`time`), `model` and `case_sha256`
    /// — names the engine must not use.
    pub fn write(&mut self, frame: &Frame, state: Checkpoint) -> Result<()> {
        self.writer.write(frame)?;
        let mut ck = state;
        ck.put_text("model", &self.model);
        ck.put_text("case_sha256", &self.case_sha256);
        ck.put_u64("frames", self.writer.frames() as u64);
        ck.put_f64("time", frame.time);
        ck.write(&self.checkpoint)
    }

    /// Frames in the file.
    pub fn frames(&self) -> usize {
        self.writer.frames()
    }

    /// Closes the file with its `wall_time` (s) and removes the checkpoint.
    pub fn finish(self, wall_time_s: f64) -> Result<()> {
        self.writer.finish(wall_time_s)?;
        match std::fs::remove_file(&self.checkpoint) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(crate::Error::Io {
                path: self.checkpoint.display().to_string(),
                source: e,
            }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::layout::{Engine, Frame};
    use crate::io::tests::serial;
    use crate::io::writer::read_all_variables;

    const CASE: &str = "title = \"output test\"\n";

    fn attrs() -> RunAttrs {
        RunAttrs {
            model: "continuum".into(),
            case_text: CASE.into(),
            ..RunAttrs::default()
        }
    }

    fn grid() -> Grid2 {
        Grid2::new(0.04, 0.02, 0.01)
    }

    /// Frame n of a made-up run with values `scale` n, and the state after it (n).
    fn write_scaled(out: &mut Output, n: usize, scale: f64, checkpoint: bool) {
        let phi: Vec<f64> = (0..grid().len()).map(|c| (c * n) as f64 * scale).collect();
        let mut frame = Frame::at(0.5 * n as f64);
        for name in ["kinetic_energy", "potential_energy", "front", "height"] {
            frame.series(name, n as f64 * scale);
        }
        for name in ["phi", "u", "w"] {
            frame.field(name, &phi);
        }
        if checkpoint {
            let mut ck = Checkpoint::new();
            ck.put_u64("state", n as u64);
            out.write(&frame, ck).unwrap();
        } else {
            out.writer.write(&frame).unwrap();
        }
    }

    fn write(out: &mut Output, n: usize) {
        write_scaled(out, n, 0.1, true);
    }

    #[test]
    fn a_resumed_output_is_the_uninterrupted_one() {
        let _serial = serial();
        let dir = tempfile::tempdir().unwrap();
        let layout = Layout::of(Engine::Continuum { immersed: false });
        let whole = dir.path().join("whole.nc");
        let mut out = Output::create(&whole, &attrs(), &grid(), &layout, 0).unwrap();
        (0..5).for_each(|n| write(&mut out, n));
        out.finish(1.0).unwrap();

        // Killed after frame 3 was synced but before its checkpoint (frames 0-2 checkpointed);
        // its values differ here, to see them overwritten.
        let cut = dir.path().join("cut.nc");
        let mut out = Output::create(&cut, &attrs(), &grid(), &layout, 0).unwrap();
        (0..3).for_each(|n| write(&mut out, n));
        write_scaled(&mut out, 3, 7.0, false);
        drop(out);
        let err = |r: Result<(Output, Checkpoint)>| r.err().unwrap().to_string();
        let other = err(Output::resume(&cut, "other", "continuum", &grid(), &layout));
        assert!(other.contains("another case"), "{other}");
        let model = err(Output::resume(
            &cut,
            CASE,
            "cfddem (DEM, dry)",
            &grid(),
            &layout,
        ));
        assert!(model.contains("written by `continuum`"), "{model}");
        let (mut out, ck) = Output::resume(&cut, CASE, "continuum", &grid(), &layout).unwrap();
        assert_eq!(ck.u64("state").unwrap(), 2);
        assert_eq!(ck.u64("frames").unwrap(), 3);
        assert_eq!(out.frames(), 3);
        (3..5).for_each(|n| write(&mut out, n));
        out.finish(2.0).unwrap();
        assert!(!Checkpoint::path_for(&cut).exists());
        assert_eq!(
            read_all_variables(&cut).unwrap(),
            read_all_variables(&whole).unwrap()
        );
        let done = err(Output::resume(&cut, CASE, "continuum", &grid(), &layout));
        assert!(done.contains("finished"), "{done}");
    }
}
