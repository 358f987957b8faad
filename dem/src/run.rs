//! A case run end to end: packing (prepared or loaded), gate removal at t = 0, frames of
//! particles, energies, front and height and coarse-grained fields to NetCDF.
//!
//! A case whose fluid is dense (grain/fluid density ratio below [`DENSE_FLUID_RATIO`], e.g.
//! water) runs immersed: the DEM advances in coupling intervals of [`Immersed`] (unresolved
//! CFD-DEM, docs/cfddem.md), and the output also holds the fluid fields
//! ([`layout::IMMERSED_FIELDS`]) and the basal excess pore pressure
//! ([`layout::IMMERSED_SERIES`]); what a file holds is the core's [`layout`], when frames are
//! written its [`Schedule`].
//! The packing is prepared dry (settled under gravity without fluid: the fluid at rest only
//! adds buoyancy and drag, which change neither the resting packing's geometry much nor its
//! solid fraction), then immersed in a fluid at hydrostatic rest at t = 0.
//!
//! A run is the stages of [`Collapse`]: [`Collapse::start`] (packing, fluid, output file, gate
//! removed) or [`Collapse::resume`] (the state of a killed run from its checkpoint), then
//! [`Collapse::run`]: per frame of the schedule, [`Collapse::advance_to`] and
//! [`Collapse::write_frame`] (the frame, then the checkpoint), and `finish` (the file closed, the run summary).
//!
//! Resume: the checkpoint holds everything the next steps depend on — the grains with their
//! last forces (velocity Verlet starts from them), the neighbour list with its contact
//! histories and the positions of its last build (a separated pair keeps its history until a
//! rebuild finds it apart, so the rebuild times must not move), the wall histories, and for an
//! immersed run the fluid (velocity, pressure, ε), the coupler's per-grain history and the
//! coupling interval — so a resumed run writes the same frames, bit for bit, as one never
//! stopped (dem/tests/resume.rs).
use crate::cfd::{Immersed, Timing};
use crate::contact::{ContactLaw, NormalModel, RollingModel, TangentialModel};
use crate::particles::Particles;
use crate::prepare::{self, PrepareInfo};
use crate::system::System;
use crate::WithLaw;
use grainlab::case::Case;
use grainlab::grid::Grid2;
use grainlab::io::layout::{self, Engine, Frame, Layout};
use grainlab::io::{self, Checkpoint, Output, RunAttrs, Schedule, Stop, Writer};
use grainlab::kernel::{self, Kernel};
use grainlab::{metrics, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Threads in use (recorded in the output).
    pub threads: usize,
    /// No progress bar.
    pub quiet: bool,
    /// Start from this packing instead of preparing one.
    pub packing: Option<PathBuf>,
    /// Save the prepared packing here.
    pub save_packing: Option<PathBuf>,
    /// Stop after this many steps after the gate opens (benchmarks); default: the case's end
    /// time.
    pub max_steps: Option<u64>,
    /// Write no output file (benchmarks).
    pub no_output: bool,
    /// Continue the killed run of the output file from its checkpoint.
    pub resume: bool,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// Grains.
    pub grains: usize,
    /// Steps after the gate opened.
    pub steps: u64,
    /// Frames written.
    pub frames: usize,
    /// Wall time of the collapse (s), without preparation.
    pub wall_time: f64,
    /// Wall time of the preparation (s), 0 if loaded.
    pub prepare_wall_time: f64,
    /// Preparation details, if prepared.
    pub prepared: Option<PrepareInfo>,
    /// Final front position (m).
    pub front: f64,
    /// Final maximum height (m).
    pub height: f64,
    /// Immersed runs: wall time per stage.
    pub timing: Option<Timing>,
    /// NSCD runs (`dem.method = "nscd"`): what the solver did.
    pub nscd: Option<crate::nscd::Stats>,
}

impl RunInfo {
    /// Particle-steps per second of the collapse.
    pub fn particle_steps_per_second(&self) -> f64 {
        self.grains as f64 * self.steps as f64 / self.wall_time
    }
}

/// A system at rest, what preparing it did (None when loaded) and its wall time (s).
pub type Prepared<N, T, R> = (System<N, T, R>, Option<PrepareInfo>, f64);

/// Prepare (or load) the packing of `case` and return the grains at rest.
pub fn packing_for<N: NormalModel, T: TangentialModel, R: RollingModel>(
    case: &Case,
    law: ContactLaw<N, T, R>,
    opts: &RunOptions,
) -> Result<Prepared<N, T, R>> {
    let t0 = Instant::now();
    if let Some(path) = &opts.packing {
        let pk = io::read_packing(path)?;
        let p = prepare::from_packing(case, &pk, &path.display().to_string())?;
        return Ok((crate::system(case, p, law), None, 0.0));
    }
    let mut sys = crate::system(case, prepare::fill(case), law);
    let info = prepare::prepare(&mut sys, case)?;
    if let Some(path) = &opts.save_packing {
        io::write_packing(path, &prepare::to_packing(case, &sys.p))?;
    }
    Ok((sys, Some(info), t0.elapsed().as_secs_f64()))
}

/// The output grid of a case: the domain at `output.grid_spacing`.
pub fn grid(case: &Case) -> Grid2 {
    Grid2::new(case.domain.length, case.domain.height, case.grid_spacing())
}

/// Eulerian fields and metrics of one frame.
pub struct FrameFields {
    /// φ, u, w on the grid.
    pub fields: kernel::CoarseFields,
    /// Front position (m).
    pub front: f64,
    /// Maximum height (m).
    pub height: f64,
    /// Translational plus rotational kinetic energy (J).
    pub kinetic: f64,
    /// Gravitational potential energy Σ m g z (J).
    pub potential: f64,
}

/// Coarse-grain grains into fields and measure front and height (docs/metrics.md).
pub fn frame_fields(case: &Case, grid: &Grid2, k: &dyn Kernel, p: &Particles) -> FrameFields {
    let xs: Vec<f64> = p.x.iter().map(|x| x.x).collect();
    let zs: Vec<f64> = p.x.iter().map(|x| x.z).collect();
    let vol: Vec<f64> = (0..p.len()).map(|i| p.volume(i)).collect();
    let vx: Vec<f64> = p.v.iter().map(|v| v.x).collect();
    let vz: Vec<f64> = p.v.iter().map(|v| v.z).collect();
    let fields = kernel::coarse_grain(grid, k, case.domain.width, &xs, &zs, &vol, &vx, &vz);
    let phi0 = case.column.packing;
    FrameFields {
        front: metrics::front_position(grid, &fields.phi, phi0, case.mean_diameter()),
        height: metrics::max_height(grid, &fields.phi, phi0),
        kinetic: p.kinetic_energy(),
        potential: p.potential_energy(grainlab::GRAVITY),
        fields,
    }
}

/// Define the variables of a dry run (the layout of [`Engine::Dem`]) on a writer.
pub fn define_standard(w: &mut Writer, particles: bool) -> Result<()> {
    w.define_layout(&Layout::of(Engine::Dem {
        particles,
        immersed: false,
    }))
}

/// Grains denser than this many times the fluid run dry (the fluid plays no role: air);
/// below it the run couples the grains to the volume-averaged fluid.
pub use grainlab::twophase::DENSE_FLUID_RATIO;

/// Whether `case` runs immersed: a fluid dense enough to matter (see [`DENSE_FLUID_RATIO`]).
pub fn is_immersed(case: &Case) -> bool {
    case.grains_coupled()
}

/// The `model` attribute of a cfddem run file.
fn model_name(immersed: bool) -> &'static str {
    if immersed {
        "cfddem (unresolved CFD-DEM, volume-averaged fluid)"
    } else {
        "cfddem (DEM, dry)"
    }
}

fn immersed_attrs(c: &Immersed) -> Vec<(String, String)> {
    let g = c.grid();
    let heat = c.heat.as_ref().map(|h| {
        (
            "heat".to_string(),
            format!(
                "Nusselt law {}, lumped grains, fluid temperature advected and conducted on the coupling grid{} (docs/heat.md)",
                h.law_name(),
                if h.params.boussinesq.is_some() { ", Boussinesq buoyancy" } else { "" }
            ),
        )
    });
    let mut attrs = vec![
        (
            "coupling".into(),
            format!(
                "drag {}, scheme {}, projection {}, kernel {} (width {:e} m), {} DEM steps per coupling interval (set by {}; porosity-pressure stability bound {})",
                c.coupler.law_name(),
                c.coupler.scheme_name(),
                c.projection.name(),
                c.kernel.name(),
                c.kernel.width(),
                c.steps,
                c.interval_reason,
                c.stability_bound
                    .map_or("none".to_string(), |b| format!("{b:.3e} s"))
            ),
        ),
        (
            "coupling_grid".into(),
            format!("{} x {} cells of {:e} m x {:e} m", g.nx, g.nz, g.dx, g.dz),
        ),
    ];
    attrs.extend(heat);
    attrs
}

/// Adds the series and fields of `ff` and the particle columns `cols` (empty if the case
/// writes no particles) to `frame`.
fn add_standard<'a>(frame: &mut Frame<'a>, ff: &'a FrameFields, cols: &'a [Vec<f64>]) {
    let series = [ff.kinetic, ff.potential, ff.front, ff.height];
    for (v, x) in layout::DEM_SERIES.iter().zip(series) {
        frame.series(v.name, x);
    }
    let fields = [&ff.fields.phi, &ff.fields.u, &ff.fields.w];
    for (v, f) in layout::DEM_FIELDS.iter().zip(fields) {
        frame.field(v.name, f);
    }
    for (v, c) in layout::PARTICLES.iter().zip(cols) {
        frame.particle(v.name, c);
    }
}

/// Write one frame at time `t`: the series and fields of `ff` and, if the case writes
/// particles, those of `p` (NaN entries for grains that have left).
pub fn write_frame(
    w: &mut Writer,
    case: &Case,
    ff: &FrameFields,
    p: &Particles,
    t: f64,
) -> Result<()> {
    let cols = particle_columns(case, p);
    let mut frame = Frame::at(t);
    add_standard(&mut frame, ff, &cols);
    w.write(&frame)
}

fn particle_columns(case: &Case, p: &Particles) -> Vec<Vec<f64>> {
    if case.output.particles {
        vec![
            p.x.iter().map(|x| x.x).collect(),
            p.x.iter().map(|x| x.y).collect(),
            p.x.iter().map(|x| x.z).collect(),
            p.v.iter().map(|v| v.x).collect(),
            p.v.iter().map(|v| v.y).collect(),
            p.v.iter().map(|v| v.z).collect(),
            p.w.iter().map(|v| v.x).collect(),
            p.w.iter().map(|v| v.y).collect(),
            p.w.iter().map(|v| v.z).collect(),
            p.r.clone(),
        ]
    } else {
        Vec::new()
    }
}

/// Stores the evolving state of the immersed run in `ck`: the fluid (superficial velocity,
/// pressure, ε, hydrostatic pressure), the coupler's per-grain history, the previous
/// interstitial velocity (added mass), the coupling interval and the stage timings.
fn save_immersed(c: &Immersed, ck: &mut Checkpoint) {
    let f = &c.fluid;
    ck.put_f64s("fluid_u", f.fluid.vel.u.clone());
    ck.put_f64s("fluid_w", f.fluid.vel.w.clone());
    ck.put_f64s("fluid_p", f.fluid.p.clone());
    ck.put_f64s("fluid_eps", f.eps.clone());
    ck.put_f64s("fluid_p_hydrostatic", f.p_hydrostatic.clone());
    let (state, history, last) = c.coupler.state();
    ck.put_f64s("coupler_state", state);
    ck.put_u64("coupler_history", u64::from(history));
    ck.put_f64("coupler_last_interval", last);
    let previous = c.previous_velocity();
    ck.put_u64("previous", u64::from(previous.is_some()));
    if let Some((u, w)) = previous {
        ck.put_f64s("previous_u", u.clone());
        ck.put_f64s("previous_w", w.clone());
    }
    ck.put_u64("coupling_steps", c.steps);
    ck.put_f64s("stability_bound", c.stability_bound.into_iter().collect());
    let t = c.timing;
    ck.put_f64s("timing", vec![t.coupling, t.dem, t.fluid]);
}

/// Sets the immersed state [`save_immersed`] stored, for `n` grains.
fn restore_immersed(c: &mut Immersed, ck: &Checkpoint, n: usize) -> Result<()> {
    let f = &mut c.fluid;
    let cells = f.eps.len();
    f.fluid.vel.u = ck.f64s_of_len("fluid_u", f.fluid.vel.u.len())?.to_vec();
    f.fluid.vel.w = ck.f64s_of_len("fluid_w", f.fluid.vel.w.len())?.to_vec();
    f.fluid.p = ck.f64s_of_len("fluid_p", cells)?.to_vec();
    f.eps = ck.f64s_of_len("fluid_eps", cells)?.to_vec();
    f.p_hydrostatic = ck.f64s_of_len("fluid_p_hydrostatic", cells)?.to_vec();
    let state = ck.f64s("coupler_state")?;
    if !state.is_empty() {
        ck.f64s_of_len("coupler_state", 17 * n)?;
    }
    let history = ck.u64("coupler_history")? != 0;
    c.coupler
        .set_state(state, history, ck.f64("coupler_last_interval")?);
    let previous = if ck.u64("previous")? != 0 {
        let (u, w) = (ck.f64s("previous_u")?, ck.f64s("previous_w")?);
        Some((u.to_vec(), w.to_vec()))
    } else {
        None
    };
    c.set_previous_velocity(previous);
    c.steps = ck.u64("coupling_steps")?;
    c.stability_bound = ck.f64s("stability_bound")?.first().copied();
    if let [coupling, dem, fluid] = *ck.f64s("timing")? {
        c.timing = Timing {
            coupling,
            dem,
            fluid,
        };
    }
    Ok(())
}

/// Run `case` (text `case_text`) and write `out`.
pub struct RunJob<'a> {
    /// The case.
    pub case: &'a Case,
    /// Its text, stored in the output.
    pub case_text: &'a str,
    /// Output file.
    pub out: &'a Path,
    /// Options.
    pub opts: &'a RunOptions,
}

impl WithLaw for RunJob<'_> {
    type Output = Result<RunInfo>;
    fn apply<N: NormalModel, T: TangentialModel, R: RollingModel>(
        self,
        law: ContactLaw<N, T, R>,
    ) -> Result<RunInfo> {
        let run = if self.opts.resume {
            Collapse::resume(&self, law)?
        } else {
            Collapse::start(&self, law)?
        };
        run.run()
    }
}

/// A collapse under way: the grains (and the fluid of an immersed run), the output, and the
/// frames still to write.
pub struct Collapse<'a, N, T, R> {
    case: &'a Case,
    opts: &'a RunOptions,
    sys: System<N, T, R>,
    cfd: Option<Immersed>,
    /// The NSCD stepper of a `dem.method = "nscd"` case (None: the smooth step).
    nscd: Option<crate::nscd::Nscd>,
    grid: Grid2,
    kernel: Box<dyn Kernel>,
    schedule: Schedule,
    output: Option<Output>,
    /// Frames already written (0 for a new run).
    first: u64,
    /// Wall time of the collapse before this process (s; a resumed run's killed part).
    wall_before: f64,
    prepared: Option<PrepareInfo>,
    prepare_wall: f64,
}

impl<'a, N: NormalModel, T: TangentialModel, R: RollingModel> Collapse<'a, N, T, R> {
    /// Prepare (or load) the packing, build the fluid of an immersed case, create the output
    /// file and remove the gate.
    pub fn start(job: &RunJob<'a>, law: ContactLaw<N, T, R>) -> Result<Self> {
        let (case, opts) = (job.case, job.opts);
        let immersed = is_immersed(case);
        let law_names = law.describe();
        let (mut sys, prepared, prepare_wall) = packing_for(case, law, opts)?;
        // NSCD: the packing is prepared by the smooth DEM, the collapse stepped at its own dt.
        let nscd = crate::nscd::Nscd::of_case(case);
        if let Some(s) = &nscd {
            sys.dt = s.settings.dt;
        }
        let schedule = schedule(case, sys.dt, opts.max_steps);
        let every = schedule.steps_between().unwrap_or(1);
        let cfd = if immersed {
            Some(Immersed::from_case(case, &sys.p, sys.dt, every)?)
        } else {
            None
        };
        let mut run = Collapse {
            grid: grid(case),
            kernel: kernel::build(&case.output.kernel, case.mean_diameter()),
            case,
            opts,
            sys,
            cfd,
            nscd,
            schedule,
            output: None,
            first: 0,
            wall_before: 0.0,
            prepared,
            prepare_wall,
        };
        if !opts.no_output {
            let attrs = run.attrs(job.case_text, law_names);
            let n = run.sys.p.len();
            run.output = Some(Output::create(
                job.out,
                &attrs,
                &run.grid,
                &layout_of(case),
                n,
            )?);
        }
        run.sys.set_wall("gate", false);
        run.sys.sort_every = case.grain_sort_every();
        Ok(run)
    }

    /// Reopen the output file of a killed run and take the grains (and fluid) from its
    /// checkpoint; refused if the file or checkpoint do not belong to this case and options.
    pub fn resume(job: &RunJob<'a>, law: ContactLaw<N, T, R>) -> Result<Self> {
        let (case, opts) = (job.case, job.opts);
        if opts.no_output {
            return Err(grainlab::Error::Unsupported(
                "a run without output cannot be resumed".into(),
            ));
        }
        // The checkpoint holds positions, velocities and spins (and the fluid): what a feature
        // keeps from one step to the next beyond these is not in it, so a resumed run would not
        // write the frames of one never stopped.
        let unresumable = [
            (
                case.coupling.forces.as_ref().is_some_and(|f| !f.is_empty()),
                "coupling.forces cannot be resumed: the Basset history and the held lift forces",
            ),
            (
                case.heat.is_some(),
                "[heat] cannot be resumed: the grain and fluid temperatures",
            ),
            (
                case.nscd().is_some(),
                "dem.method = \"nscd\" cannot be resumed: the contact impulses its next step starts from",
            ),
        ];
        if let Some((_, what)) = unresumable.iter().find(|(on, _)| *on) {
            return Err(grainlab::Error::Unsupported(format!(
                "a run with {what} are not checkpointed; rerun it from the start"
            )));
        }
        let immersed = is_immersed(case);
        let grid = grid(case);
        let (output, ck) = Output::resume(
            job.out,
            job.case_text,
            model_name(immersed),
            &grid,
            &layout_of(case),
        )?;
        let mut sys = System::restore(&ck, crate::scene(case), law)?;
        sys.sort_every = case.grain_sort_every();
        let total = ck.u64("total_steps")?;
        if opts.max_steps.is_some_and(|s| s != total) {
            return Err(io_invalid(
                &ck,
                format!("the run was started for {total} steps (--steps): resume it with the same"),
            ));
        }
        let schedule = schedule(case, sys.dt, Some(total));
        let first = ck.u64("frames")?;
        if schedule.stop(first - 1) != Stop::Step(sys.step) {
            return Err(io_invalid(
                &ck,
                format!(
                    "its step {} is not that of frame {} of the case's schedule",
                    sys.step,
                    first - 1
                ),
            ));
        }
        let cfd = if immersed {
            let every = schedule.steps_between().unwrap_or(1);
            let mut c = Immersed::from_case(case, &sys.p, sys.dt, every)?;
            restore_immersed(&mut c, &ck, sys.p.len())?;
            Some(c)
        } else {
            None
        };
        Ok(Collapse {
            kernel: kernel::build(&case.output.kernel, case.mean_diameter()),
            grid,
            case,
            opts,
            sys,
            cfd,
            nscd: None,
            schedule,
            output: Some(output),
            first,
            wall_before: ck.f64("wall_time")?,
            prepared: None,
            prepare_wall: 0.0,
        })
    }

    /// The global attributes of the output file.
    fn attrs(&self, case_text: &str, law_names: String) -> RunAttrs {
        let (case, opts) = (self.case, self.opts);
        let preparation = match &self.prepared {
            Some(i) => format!(
                "prepared: {} inserted, {} kept, packing {:.4}",
                i.inserted, i.kept, i.packing
            ),
            None => format!(
                "loaded from {}",
                opts.packing
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default()
            ),
        };
        let kern = &self.kernel;
        RunAttrs {
            model: model_name(self.cfd.is_some()).into(),
            case_text: case_text.into(),
            title: case.title.clone(),
            threads: opts.threads,
            seed: case.run.seed,
            extra: vec![
                ("contact_law".into(), law_names),
                ("dem_dt".into(), format!("{:e}", self.sys.dt)),
                ("grains".into(), self.sys.p.len().to_string()),
                (
                    "kernel".into(),
                    format!("{} (width {:e} m)", kern.name(), kern.width()),
                ),
                ("preparation".into(), preparation),
            ]
            .into_iter()
            .chain(self.cfd.as_ref().map(immersed_attrs).into_iter().flatten())
            .chain(self.nscd.as_ref().into_iter().flat_map(|s| {
                [
                    ("method".to_string(), "nscd".to_string()),
                    ("nscd".to_string(), s.settings.describe()),
                ]
            }))
            .chain(case.overridden_bounds_attr())
            .collect(),
        }
    }

    /// Every frame of the schedule not yet written, then `finish` (the file closed, the checkpoint removed).
    pub fn run(mut self) -> Result<RunInfo> {
        let total = match self.schedule.stop(self.schedule.frames() - 1) {
            Stop::Step(s) => s,
            Stop::Time(_) => 0,
        };
        let bar = progress(self.opts.quiet, total);
        let t0 = Instant::now();
        let start_step = self.sys.step;
        let mut last = None;
        for n in self.first..self.schedule.frames() {
            if let Stop::Step(target) = self.schedule.stop(n) {
                self.advance_to(target)?;
            }
            last = Some(self.write_frame(self.wall_before + t0.elapsed().as_secs_f64())?);
            if let Some(b) = &bar {
                b.set_position(self.sys.step);
                let steps = (self.sys.step - start_step) as f64;
                let rate = self.sys.p.len() as f64 * steps / t0.elapsed().as_secs_f64().max(1e-9);
                b.set_message(format!(
                    "t = {:.3} s, {:.2e} particle-steps/s",
                    self.sys.time, rate
                ));
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let last = last.unwrap_or_else(|| {
            let ff = frame_fields(self.case, &self.grid, self.kernel.as_ref(), &self.sys.p);
            (ff.front, ff.height)
        });
        let wall = self.wall_before + t0.elapsed().as_secs_f64();
        self.finish(wall, last)
    }

    /// Advance the grains (in coupling intervals for an immersed run) to step `target`.
    pub fn advance_to(&mut self, target: u64) -> Result<()> {
        let k = target.saturating_sub(self.sys.step);
        match self.cfd.as_mut() {
            None => match self.nscd.as_mut() {
                Some(s) => s.advance(&mut self.sys, k)?,
                None => {
                    self.sys.advance(k)?;
                }
            },
            Some(c) => {
                let mut left = k;
                while left > 0 {
                    let s = c.steps.min(left);
                    c.interval(&mut self.sys, s)?;
                    left -= s;
                }
            }
        }
        Ok(())
    }

    /// Coarse-grain and measure the grains, write the frame and the checkpoint (`wall`: the
    /// collapse's wall time so far, s); returns front and height.
    pub fn write_frame(&mut self, wall: f64) -> Result<(f64, f64)> {
        // The grains in the order of their numbers (the packing's), however they are stored.
        let numbered = self.sys.p.numbered();
        let (case, p) = (self.case, numbered.as_ref().unwrap_or(&self.sys.p));
        let ff = frame_fields(case, &self.grid, self.kernel.as_ref(), p);
        let measured = (ff.front, ff.height);
        if self.output.is_none() {
            return Ok(measured);
        }
        let cols = particle_columns(case, p);
        let fluid = self.cfd.as_ref().map(|c| {
            (
                c.fields_on(&self.grid),
                c.fluid.basal_excess(case.column.length),
            )
        });
        let heat = self.cfd.as_ref().and_then(|c| c.temperature_on(&self.grid));
        let mut frame = Frame::at(self.sys.time);
        add_standard(&mut frame, &ff, &cols);
        if let Some((fields, basal)) = &fluid {
            frame.series(layout::IMMERSED_SERIES[0].name, *basal);
            for (v, f) in layout::IMMERSED_FIELDS.iter().zip(fields) {
                frame.field(v.name, f);
            }
        }
        if let Some((fluid_t, grain_t)) = &heat {
            frame.field(layout::HEAT_FIELDS[0].name, fluid_t);
            if case.output.particles {
                frame.particle(layout::HEAT_PARTICLES[0].name, grain_t);
            }
        }
        let ck = self.checkpoint(wall);
        if let Some(out) = self.output.as_mut() {
            out.write(&frame, ck)?;
        }
        Ok(measured)
    }

    /// The state after the current frame.
    fn checkpoint(&self, wall: f64) -> Checkpoint {
        let mut ck = Checkpoint::new();
        self.sys.save(&mut ck);
        if let Some(c) = &self.cfd {
            save_immersed(c, &mut ck);
        }
        if let Stop::Step(total) = self.schedule.stop(self.schedule.frames() - 1) {
            ck.put_u64("total_steps", total);
        }
        ck.put_f64("wall_time", wall);
        ck
    }

    /// Close the output file and say what the run did.
    fn finish(self, wall: f64, (front, height): (f64, f64)) -> Result<RunInfo> {
        let frames = self.output.as_ref().map_or(0, |o| o.frames());
        if let Some(o) = self.output {
            o.finish(wall)?;
        }
        Ok(RunInfo {
            timing: self.cfd.as_ref().map(|c| c.timing),
            nscd: self.nscd.as_ref().map(|s| s.stats),
            grains: self.sys.p.len(),
            steps: self.sys.step,
            frames,
            wall_time: wall,
            prepare_wall_time: self.prepare_wall,
            prepared: self.prepared,
            front,
            height,
        })
    }
}

/// The frame schedule of `case` at DEM step `dt` (s), for `max_steps` steps if given.
pub fn schedule(case: &Case, dt: f64, max_steps: Option<u64>) -> Schedule {
    Schedule::every_steps(case.run.output_interval, case.run.end_time, dt, max_steps)
}

/// What a cfddem run of `case` writes.
pub fn layout_of(case: &Case) -> Layout {
    let layout = Layout::of(Engine::Dem {
        particles: case.output.particles,
        immersed: is_immersed(case),
    });
    match (&case.heat, case.output.particles) {
        (None, _) => layout,
        (Some(_), false) => layout.with(&layout::HEAT_FIELDS),
        (Some(_), true) => layout
            .with(&layout::HEAT_FIELDS)
            .with(&layout::HEAT_PARTICLES),
    }
}

fn io_invalid(ck: &Checkpoint, message: String) -> grainlab::Error {
    grainlab::Error::Io {
        path: ck.origin().display().to_string(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("cannot resume: {message}"),
        ),
    }
}

/// A progress bar with simulated time, particle-steps per second and ETA, unless quiet.
pub fn progress(quiet: bool, total: u64) -> Option<indicatif::ProgressBar> {
    grainlab::cli::progress(quiet, total, "steps")
}
