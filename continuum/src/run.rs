//! A case run end to end: the collapse scene from the case file, the gate removed at t = 0,
//! frames every `run.output_interval` to NetCDF (the core's [`Layout`] of
//! [`Engine::Continuum`] and a time [`Schedule`]), residuals to an optional debug log.
//!
//! A run is the stages of [`Simulation`]: [`Simulation::start`] or [`Simulation::resume`]
//! (the state of a killed run from its checkpoint: grain fraction, velocity, pressure, the
//! properties of the last step — the wall rule of the next reads them — time and step count),
//! then [`Simulation::run`]: per frame, [`Simulation::advance_to`] its time and
//! [`Simulation::write_frame`] (the frame, then the checkpoint), and the summary. A resumed
//! run writes the frames of the uninterrupted one, bit for bit (continuum/tests/resume.rs).
use crate::error::Result;
use crate::model::{Config, Model, Picard, Ramp, Setup, StepReport};
use crate::output::Remap;
use crate::properties::{Mixture, WallLaw};
use crate::two_fluid;
use grainlab::case::Case;
use grainlab::fluid::{Blocked, Boundaries, Boundary, SolverParams};
use grainlab::grid::Grid2;
use grainlab::io::layout::{self, Engine, Frame, Layout};
use grainlab::io::{Checkpoint, Output, RunAttrs, Schedule, Stop};
use grainlab::rheology::spec::WallSpec;
use grainlab::{metrics, rheology};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Air at 20 °C (density kg/m³, viscosity Pa s): the ambient fluid when the case has none (a
/// fluid solver cannot simulate a vacuum; air does not matter to mm-sized grains).
pub use grainlab::twophase::AIR;

/// Density ratio ρ_s/ρ_f below which the ambient fluid matters and a dry μ(I) model is wrong.
pub use grainlab::twophase::DENSE_FLUID_RATIO as DRY_DENSITY_RATIO;

/// The computational grid: `continuum.resolution` cells per L0 (or cells of
/// `continuum.grid_spacing`), as square as the domain allows.
pub fn grid(case: &Case) -> Result<Grid2> {
    let h = case.continuum.spacing(case);
    Ok(Grid2::try_new(case.domain.length, case.domain.height, h)?)
}

/// The ambient fluid (ρ_f, η_f) of a run: the case's, air when it has none (the case file
/// refuses the one-phase model in a dense fluid: `continuum.phases.model`).
pub fn ambient(case: &Case) -> Result<(f64, f64)> {
    Ok(case.fluid.properties().unwrap_or(AIR))
}

/// The two-fluid physics of the case (`None` for the one-phase model).
pub fn two_fluid_params(case: &Case) -> Result<Option<two_fluid::Params>> {
    if !case.continuum.two_fluid(case) {
        return Ok(None);
    }
    let (rho_f, eta_f) = ambient(case)?;
    let spec = &case.continuum;
    Ok(Some(two_fluid::Params {
        drag: grainlab::closures::build(&case.coupling.drag()),
        medium: two_fluid::Medium {
            diameter: case.mean_diameter(),
            fluid_density: rho_f,
            fluid_viscosity: eta_f,
        },
        grain_density: case.grains.density,
        contact_fraction: spec.contact_fraction(case),
        dilatancy: rheology::build_dilatancy(&spec.dilatancy),
        suspension: grainlab::closures::suspension::build(&spec.suspension_viscosity)?,
    }))
}

/// The model of `case` at rest, the gate closed.
pub fn model(case: &Case) -> Result<Model> {
    let grid = grid(case)?;
    let config = config(case, &grid)?;
    let setup = collapse_setup(case, &grid)?;
    match two_fluid_params(case)? {
        Some(params) => Model::two_fluid(setup, config, params, case.column.packing),
        None => Model::new(setup, config),
    }
}

/// The settings of the case's model.
pub fn config(case: &Case, grid: &Grid2) -> Result<Config> {
    let spec = &case.continuum;
    let (rho_fluid, eta_fluid) = ambient(case)?;
    let walls = match spec.walls {
        WallSpec::NoSlip => WallLaw::NoSlip,
        WallSpec::FreeSlip => WallLaw::FreeSlip,
        WallSpec::Coulomb { creep_speed } => WallLaw::Coulomb {
            friction: case.grains.wall_mu(),
            creep_speed: creep_speed
                .unwrap_or(1e-3 * (grainlab::GRAVITY * case.mean_diameter()).sqrt()),
        },
    };
    // 0.1 dx / sqrt(g H0): the default max_dt, and a tenth of it the ramp's default start
    let reference_dt = 0.1 * grid.dx.min(grid.dz) / (grainlab::GRAVITY * case.column.height).sqrt();
    Ok(Config {
        rheology: rheology::build(case)?,
        mixture: Mixture {
            rho_grains: case.column.packing * case.grains.density,
            rho_fluid,
            eta_fluid,
            eta_min_grains: spec.min_viscosity.unwrap_or_else(|| {
                case.column.packing
                    * case.grains.density
                    * (grainlab::GRAVITY * case.mean_diameter().powi(3)).sqrt()
            }),
            mixing: spec.mixing,
        },
        walls,
        sharpness: spec.sharpness(),
        cfl: spec.cfl(),
        grain_cfl: spec.grain_step_cfl(),
        max_dt: spec.max_dt.unwrap_or(reference_dt),
        picard: {
            let (iterations, level) = spec.time_scheme.picard();
            let predictor = spec.time_scheme.predictor_tolerance();
            Picard {
                iterations,
                level,
                predictor,
            }
        },
        extrapolate: spec.time_scheme.extrapolation(),
        ramp: spec.dt_ramp.as_ref().map(|r| Ramp {
            start: r.start.unwrap_or(0.1 * reference_dt),
            growth: r.growth,
        }),
        solver: SolverParams {
            tolerance: spec.solver.tolerance,
            max_refinements: spec.solver.max_refinements,
        },
        viscous_tolerance: spec.solver.viscous_tolerance,
        method: spec.solver.method,
    })
}

/// The collapse scene: walls left, right and below, open above, the column 0 < x < L0,
/// 0 < z < H0 filled (c = 1; the cut cells of the top by their covered fraction) behind a
/// gate on the x face nearest to L0.
pub fn collapse_setup(case: &Case, grid: &Grid2) -> Result<Setup> {
    if !case.domain.right_wall {
        return Err(grainlab::Error::Unsupported(
            "domain.right_wall = false: continuum has no outflow boundary yet".into(),
        )
        .into());
    }
    let gate = ((case.column.length / grid.dx).round() as usize).clamp(1, grid.nx - 1);
    let mut fraction = vec![0.0; grid.len()];
    for k in 0..grid.nz {
        let z0 = k as f64 * grid.dz;
        let fz = ((case.column.height - z0) / grid.dz).clamp(0.0, 1.0);
        for i in 0..gate {
            fraction[grid.idx(i, k)] = fz;
        }
    }
    Ok(Setup {
        grid: *grid,
        bc: Boundaries {
            top: Boundary::Open,
            ..Boundaries::closed_box()
        },
        gravity: (0.0, -grainlab::GRAVITY),
        fraction,
        gate: Some(Blocked::gate(grid, gate)),
    })
}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Threads in use (recorded in the output).
    pub threads: usize,
    /// No progress bar.
    pub quiet: bool,
    /// Write one line per step (time step, residuals, refinements; for the two-fluid model
    /// also the pore-pressure residual, refinements, passes, cells without contact pressure
    /// and the last pass's change of p_e relative to the largest load) here.
    pub log: Option<PathBuf>,
    /// Stop after this many steps (benchmarks); default: the case's end time.
    pub max_steps: Option<u64>,
    /// Write no output file (benchmarks).
    pub no_output: bool,
    /// Continue the killed run of the output file from its checkpoint.
    pub resume: bool,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// The computational grid.
    pub grid: Option<Grid2>,
    /// Steps.
    pub steps: u64,
    /// Frames written.
    pub frames: usize,
    /// Wall time of the run (s).
    pub wall_time: f64,
    /// Simulated time reached (s).
    pub time: f64,
    /// Final front position (m).
    pub front: f64,
    /// Final maximum height (m).
    pub height: f64,
    /// Grain mass per unit width at t = 0 and at the end (kg/m).
    pub mass: (f64, f64),
    /// Largest relative residuals met (viscous, projection).
    pub max_residual: (f64, f64),
}

/// Front and height of the model now, on the output grid.
pub fn measures(case: &Case, remap: &Remap, out_grid: &Grid2, m: &Model) -> (f64, f64) {
    let f = grain_fields(remap, m);
    let phi0 = case.column.packing;
    (
        metrics::front_position(out_grid, &f.phi, phi0, case.mean_diameter()),
        metrics::max_height(out_grid, &f.phi, phi0),
    )
}

/// The grains' φ, u, w on the output grid.
fn grain_fields(remap: &Remap, m: &Model) -> crate::output::OutputFields {
    let (u, w) = m.centre_velocity();
    match &m.two {
        Some(t) => remap.fields(&t.state.phi, &u, &w, 1.0),
        None => remap.fields(
            &m.c,
            &u,
            &w,
            m.config.mixture.rho_grains / m.config.rheology.grain.density,
        ),
    }
}

/// The layout a run of `case` writes.
pub fn layout(case: &Case) -> Layout {
    Layout::of(Engine::Continuum {
        immersed: case.continuum.two_fluid(case),
    })
}

/// The debug log of the steps (one line each).
struct StepLog {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl StepLog {
    /// Creates the log at `path`, or appends to it (a resumed run).
    fn open(path: &Path, append: bool) -> Result<StepLog> {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(path)
            .map_err(|source| grainlab::Error::Io {
                path: path.display().to_string(),
                source,
            })?;
        Ok(StepLog {
            file: std::io::BufWriter::new(file),
            path: path.to_path_buf(),
        })
    }

    fn error(&self, source: std::io::Error) -> crate::Error {
        grainlab::Error::Io {
            path: self.path.display().to_string(),
            source,
        }
        .into()
    }

    fn step(&mut self, m: &Model, r: &StepReport) -> Result<()> {
        let v = r.fluid.viscous.solve;
        let p = r.fluid.projection.solve;
        let pore = r.pore.map_or(String::new(), |p| {
            format!(
                " {:.3e} {} {} {} {:.3e}",
                p.solve.residual, p.solve.refinements, p.passes, p.fixed_cells, p.last_change
            )
        });
        let written = writeln!(
            self.file,
            "{} {:.9e} {:.6e} {:.3e} {} {:.3e} {} {:.3e} {}{pore}",
            m.steps,
            m.time,
            r.dt,
            v.residual,
            v.refinements,
            p.residual,
            p.refinements,
            r.fluid.projection.max_divergence_error,
            r.interface_substeps
        );
        written.map_err(|e| self.error(e))
    }

    fn flush(&mut self) -> Result<()> {
        self.file.flush().map_err(|e| self.error(e))
    }
}

/// The global attributes of a run file.
fn attrs(case: &Case, case_text: &str, grid: &Grid2, config: &Config, threads: usize) -> RunAttrs {
    RunAttrs {
        model: "continuum".into(),
        case_text: case_text.into(),
        title: case.title.clone(),
        threads,
        seed: case.run.seed,
        extra: vec![
            (
                "continuum_grid".into(),
                format!(
                    "{} x {} cells of {:e} m x {:e} m",
                    grid.nx, grid.nz, grid.dx, grid.dz
                ),
            ),
            ("friction_law".into(), config.rheology.friction.describe()),
            (
                "regularisation".into(),
                config.rheology.regularisation.describe(),
            ),
            ("walls".into(), format!("{:?}", config.walls)),
            (
                "mixing".into(),
                format!("{:?}", config.mixture.mixing).to_lowercase(),
            ),
            (
                "interface".into(),
                format!(
                    "THINC, Weymouth-Yue split, beta = {}",
                    case.continuum.sharpness()
                ),
            ),
        ]
        .into_iter()
        .chain(case.overridden_bounds_attr())
        .collect(),
    }
}

/// Stores the state of `m` the next steps depend on.
fn save_model(m: &Model, ck: &mut Checkpoint) {
    let pr = &m.props;
    let arrays: [(&str, &Vec<f64>); 12] = [
        ("c", &m.c),
        ("fluid_u", &m.fluid.vel.u),
        ("fluid_w", &m.fluid.vel.w),
        ("fluid_p", &m.fluid.p),
        ("props_rho", &pr.rho),
        ("props_eta", &pr.eta),
        ("props_eta_corner", &pr.eta_corner),
        ("props_shear", &pr.shear),
        ("slip_bottom", &pr.slip.bottom),
        ("slip_top", &pr.slip.top),
        ("slip_left", &pr.slip.left),
        ("slip_right", &pr.slip.right),
    ];
    for (name, v) in arrays {
        ck.put_f64s(name, v.clone());
    }
    if let Some(t) = &m.two {
        let s = &t.state;
        let arrays: [(&str, &Vec<f64>); 7] = [
            ("two_phi", &s.phi),
            ("two_q_u", &s.relative.u),
            ("two_q_w", &s.relative.w),
            ("two_us_u", &s.grains.u),
            ("two_us_w", &s.grains.w),
            ("two_p_excess", &s.p_excess),
            ("two_dilation", &s.dilation),
        ];
        for (name, v) in arrays {
            ck.put_f64s(name, v.clone());
        }
    }
    if let Some(prev) = &m.previous {
        ck.put_f64s("previous_u", prev.vel.u.clone());
        ck.put_f64s("previous_w", prev.vel.w.clone());
        ck.put_f64s("previous_p", prev.p.clone());
        ck.put_f64("previous_dt", prev.dt);
    }
    // picard's starting guesses (Fluid::predict_starts), so a resumed run solves as the
    // uninterrupted one
    if let (Some((dt, star, solved, dp)), true) =
        (m.fluid.corrections(), m.config.picard.iterations > 0)
    {
        ck.put_f64("start_dt", dt);
        ck.put_f64s("start_star_u", star.u.clone());
        ck.put_f64s("start_star_w", star.w.clone());
        ck.put_f64s("start_solved_u", solved.u.clone());
        ck.put_f64s("start_solved_w", solved.w.clone());
        ck.put_f64s("start_dp", dp.to_vec());
    }
    ck.put_f64("model_time", m.time);
    ck.put_u64("model_steps", m.steps);
}

/// Sets the state [`save_model`] stored on `m` (built from the same case).
fn restore_model(m: &mut Model, ck: &Checkpoint) -> Result<()> {
    let pr = &mut m.props;
    let arrays: [(&str, &mut Vec<f64>); 12] = [
        ("c", &mut m.c),
        ("fluid_u", &mut m.fluid.vel.u),
        ("fluid_w", &mut m.fluid.vel.w),
        ("fluid_p", &mut m.fluid.p),
        ("props_rho", &mut pr.rho),
        ("props_eta", &mut pr.eta),
        ("props_eta_corner", &mut pr.eta_corner),
        ("props_shear", &mut pr.shear),
        ("slip_bottom", &mut pr.slip.bottom),
        ("slip_top", &mut pr.slip.top),
        ("slip_left", &mut pr.slip.left),
        ("slip_right", &mut pr.slip.right),
    ];
    for (name, v) in arrays {
        *v = ck.f64s_of_len(name, v.len())?.to_vec();
    }
    if let Some(t) = m.two.as_mut() {
        let s = &mut t.state;
        let arrays: [(&str, &mut Vec<f64>); 7] = [
            ("two_phi", &mut s.phi),
            ("two_q_u", &mut s.relative.u),
            ("two_q_w", &mut s.relative.w),
            ("two_us_u", &mut s.grains.u),
            ("two_us_w", &mut s.grains.w),
            ("two_p_excess", &mut s.p_excess),
            ("two_dilation", &mut s.dilation),
        ];
        for (name, v) in arrays {
            *v = ck.f64s_of_len(name, v.len())?.to_vec();
        }
    }
    m.time = ck.f64("model_time")?;
    m.steps = ck.u64("model_steps")?;
    if m.config.extrapolate.is_some() && m.steps > 0 {
        let (nu, nw, np) = (m.fluid.vel.u.len(), m.fluid.vel.w.len(), m.fluid.p.len());
        m.previous = Some(crate::model::Previous {
            vel: grainlab::fluid::Velocity {
                u: ck.f64s_of_len("previous_u", nu)?.to_vec(),
                w: ck.f64s_of_len("previous_w", nw)?.to_vec(),
            },
            p: ck.f64s_of_len("previous_p", np)?.to_vec(),
            dt: ck.f64("previous_dt")?,
        });
    }
    if m.config.picard.iterations > 0 && m.steps > 0 {
        let (nu, nw, np) = (m.fluid.vel.u.len(), m.fluid.vel.w.len(), m.fluid.p.len());
        let vel = |u: &str, w: &str| -> Result<grainlab::fluid::Velocity> {
            Ok(grainlab::fluid::Velocity {
                u: ck.f64s_of_len(u, nu)?.to_vec(),
                w: ck.f64s_of_len(w, nw)?.to_vec(),
            })
        };
        let star = vel("start_star_u", "start_star_w")?;
        let solved = vel("start_solved_u", "start_solved_w")?;
        let dp = ck.f64s_of_len("start_dp", np)?.to_vec();
        m.fluid
            .set_corrections(ck.f64("start_dt")?, star, solved, dp);
    }
    Ok(())
}

/// A continuum run under way: the model, the output and the frames still to write.
pub struct Simulation<'a> {
    case: &'a Case,
    opts: &'a RunOptions,
    model: Model,
    out_grid: Grid2,
    remap: Remap,
    schedule: Schedule,
    output: Option<Output>,
    log: Option<StepLog>,
    /// Frames already written (0 for a new run).
    first: u64,
    /// Wall time before this process (s; a resumed run's killed part).
    wall_before: f64,
    /// Stop after this many steps (the option, or that of the resumed run).
    max_steps: Option<u64>,
    info: RunInfo,
}

impl<'a> Simulation<'a> {
    /// The model of `case` at rest, gate removed, without output.
    fn build(case: &'a Case, opts: &'a RunOptions) -> Result<Simulation<'a>> {
        let grid = grid(case)?;
        let mut model = model(case)?;
        model.open_gate();
        let out_grid = Grid2::new(case.domain.length, case.domain.height, case.grid_spacing());
        let mass0 = model.grain_mass();
        let sim = Simulation {
            case,
            opts,
            remap: Remap::new(&grid, &out_grid),
            out_grid,
            model,
            schedule: Schedule::every_time(case.run.output_interval, case.run.end_time),
            output: None,
            log: None,
            first: 0,
            wall_before: 0.0,
            max_steps: opts.max_steps,
            info: RunInfo {
                grid: Some(grid),
                mass: (mass0, mass0),
                ..Default::default()
            },
        };
        Ok(sim)
    }

    /// The model of `case` at rest, the gate removed, and its output file `out` (none with
    /// `opts.no_output`).
    pub fn start(
        case: &'a Case,
        case_text: &str,
        out: &Path,
        opts: &'a RunOptions,
    ) -> Result<Self> {
        let mut sim = Simulation::build(case, opts)?;
        if !opts.no_output {
            let grid = sim.info.grid.unwrap_or(sim.out_grid);
            let attrs = attrs(case, case_text, &grid, &sim.model.config, opts.threads);
            let layout = layout(case);
            sim.output = Some(Output::create(out, &attrs, &sim.out_grid, &layout, 0)?);
        }
        if let Some(p) = &opts.log {
            sim.log = Some(StepLog::open(p, false)?);
        }
        Ok(sim)
    }

    /// The killed run of the file `out` from its checkpoint; refused if the file or the
    /// checkpoint do not belong to this case and options.
    pub fn resume(
        case: &'a Case,
        case_text: &str,
        out: &Path,
        opts: &'a RunOptions,
    ) -> Result<Self> {
        if opts.no_output {
            return Err(grainlab::Error::Unsupported(
                "a run without output cannot be resumed".into(),
            )
            .into());
        }
        let mut sim = Simulation::build(case, opts)?;
        let layout = layout(case);
        let (output, ck) = Output::resume(out, case_text, "continuum", &sim.out_grid, &layout)?;
        let stored = ck.u64s("max_steps")?.first().copied();
        if opts.max_steps.is_some() && opts.max_steps != stored {
            return Err(grainlab::Error::Io {
                path: ck.origin().display().to_string(),
                source: std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("cannot resume: the run was started with --steps {stored:?}: resume it with the same"),
                ),
            }
            .into());
        }
        sim.max_steps = stored;
        restore_model(&mut sim.model, &ck)?;
        sim.first = ck.u64("frames")?;
        sim.wall_before = ck.f64("wall_time")?;
        sim.info.mass.0 = ck.f64("mass0")?;
        if let [a, b] = *ck.f64s("max_residual")? {
            sim.info.max_residual = (a, b);
        }
        sim.output = Some(output);
        if let Some(p) = &opts.log {
            sim.log = Some(StepLog::open(p, true)?);
        }
        Ok(sim)
    }

    /// Every frame of the schedule not yet written (up to the steps limit), then the summary.
    pub fn run(mut self) -> Result<RunInfo> {
        let bar = progress(self.opts.quiet, self.schedule.frames() - 1);
        let t0 = Instant::now();
        let mut last = None;
        for n in self.first..self.schedule.frames() {
            let Stop::Time(t) = self.schedule.stop(n) else {
                break;
            };
            if !self.advance_to(t)? {
                break;
            }
            last = Some(self.write_frame(self.wall_before + t0.elapsed().as_secs_f64())?);
            if let (Some(b), Some((front, _))) = (&bar, last) {
                b.set_position(n);
                b.set_message(format!(
                    "t = {:.3} s, {} steps, front {:.4} m",
                    self.model.time, self.model.steps, front
                ));
            }
        }
        self.info.wall_time = self.wall_before + t0.elapsed().as_secs_f64();
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        if let Some(log) = self.log.as_mut() {
            log.flush()?;
        }
        let last = match last {
            Some(l) => l,
            None => measures(self.case, &self.remap, &self.out_grid, &self.model),
        };
        if let Some(o) = self.output {
            self.info.frames = o.frames();
            o.finish(self.info.wall_time)?;
        }
        let m = &self.model;
        self.info.steps = m.steps;
        self.info.time = m.time;
        (self.info.front, self.info.height) = last;
        self.info.mass.1 = m.grain_mass();
        Ok(self.info)
    }

    /// Step up to the frame time `t` (the last step cut to land on it); `false` if the steps
    /// limit stopped the run first.
    pub fn advance_to(&mut self, t: f64) -> Result<bool> {
        let m = &mut self.model;
        while !self.schedule.reached(m.time, t) {
            if self.max_steps.is_some_and(|s| m.steps >= s) {
                return Ok(false);
            }
            let r = m.step(t - m.time)?;
            let res = &mut self.info.max_residual;
            res.0 = res.0.max(r.fluid.viscous.solve.residual);
            res.1 = res.1.max(r.fluid.projection.solve.residual);
            if let Some(log) = self.log.as_mut() {
                log.step(m, &r)?;
            }
        }
        // Land exactly on the frame time.
        m.time = t;
        Ok(true)
    }

    /// The output fields, front, height and energies of the model now, written with the
    /// checkpoint (`wall`: wall time so far, s); returns front and height.
    pub fn write_frame(&mut self, wall: f64) -> Result<(f64, f64)> {
        let (case, m) = (self.case, &self.model);
        let Some(out) = self.output.as_mut() else {
            return Ok(measures(case, &self.remap, &self.out_grid, m));
        };
        let f = grain_fields(&self.remap, m);
        let phi0 = case.column.packing;
        let front = metrics::front_position(&self.out_grid, &f.phi, phi0, case.mean_diameter());
        let height = metrics::max_height(&self.out_grid, &f.phi, phi0);
        let (ek, ep) = m.energies();
        let width = case.domain.width;
        let immersed = m.two.as_ref().map(|t| {
            let g = &m.setup.grid;
            let (uf, wf) = t.superficial_fluid(g, &m.setup.bc).centres(g);
            let eps: Vec<f64> = t.state.phi.iter().map(|p| 1.0 - p).collect();
            let p: Vec<f64> = t
                .p_hydro
                .iter()
                .zip(&t.state.p_excess)
                .map(|(h, e)| h + e)
                .collect();
            let fields = [&eps, &uf, &wf, &p, &t.state.p_excess].map(|x| self.remap.mean(x));
            (t.basal_excess(g, case.column.length), fields)
        });
        let mut frame = Frame::at(m.time);
        let series = [ek * width, ep * width, front, height];
        for (v, x) in layout::CONTINUUM_SERIES.iter().zip(series) {
            frame.series(v.name, x);
        }
        for (v, x) in layout::CONTINUUM_FIELDS.iter().zip([&f.phi, &f.u, &f.w]) {
            frame.field(v.name, x);
        }
        if let Some((basal, fields)) = &immersed {
            frame.series(layout::IMMERSED_SERIES[0].name, *basal);
            for (v, x) in layout::IMMERSED_FIELDS.iter().zip(fields) {
                frame.field(v.name, x);
            }
        }
        let mut ck = Checkpoint::new();
        save_model(m, &mut ck);
        ck.put_f64("mass0", self.info.mass.0);
        let res = self.info.max_residual;
        ck.put_f64s("max_residual", vec![res.0, res.1]);
        ck.put_u64s("max_steps", self.max_steps.into_iter().collect());
        ck.put_f64("wall_time", wall);
        out.write(&frame, ck)?;
        Ok((front, height))
    }
}

/// Runs `case` (its text `case_text`) and writes `out` (or, with `opts.resume`, continues
/// the killed run of `out`).
pub fn run(case: &Case, case_text: &str, out: &Path, opts: &RunOptions) -> Result<RunInfo> {
    let sim = if opts.resume {
        Simulation::resume(case, case_text, out, opts)?
    } else {
        Simulation::start(case, case_text, out, opts)?
    };
    sim.run()
}

/// A progress bar over the frames, unless quiet.
pub fn progress(quiet: bool, total: u64) -> Option<indicatif::ProgressBar> {
    grainlab::cli::progress(quiet, total, "frames")
}
