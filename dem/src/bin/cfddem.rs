//! `cfddem`: grainlab's DEM engine on the command line.
use clap::{Args, Parser, Subcommand};
use grainlab::case::Case;
use grainlab::closures::{ProjectionSpec, SchemeSpec};
use grainlab::scales;
use grainlab_dem::run::{RunInfo, RunJob, RunOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// grainlab's DEM engine with unresolved CFD-DEM coupling for dense fluids: runs a case file's granular
/// column collapse with LIGGGHTS' Hertz–Mindlin contact law and writes CF-1.10 NetCDF.
#[derive(Parser)]
#[command(name = "cfddem", version, about, long_about = None)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// No progress bar and no summary (for scripts).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a case: prepare (or load) the packing, open the gate, write frames to OUT.nc.
    Run(RunArgs),
    /// Validate a case and print what a run will do (grains, time step, regime).
    Check {
        /// Case file (TOML).
        case: PathBuf,
        #[arg(long, help = grainlab::cli::PAST_STABILITY_BOUNDS_HELP)]
        past_stability_bounds: bool,
    },
    /// Write a LIGGGHTS input deck for a case from a settled packing (the DEM reference).
    ///
    /// DIR receives in.grainlab and data.grainlab; run it with
    /// `cd DIR && liggghts -in in.grainlab` (or `mpirun -np P liggghts -in in.grainlab`).
    Liggghts(LiggghtsArgs),
    /// Convert a LIGGGHTS run's dumps into a run file with cfddem's layout.
    ConvertLiggghts(ConvertArgs),
    /// Measure the case grains' μ(I) and φ(I) in a plane-shear cell at imposed normal
    /// stress (the case's `[shear]` table; docs/rheology.md); dry cases only.
    Shear(ShearArgs),
    /// Prepare the settled column of a case and save it (for runs and for LIGGGHTS).
    Prepare {
        /// Case file (TOML).
        case: PathBuf,
        /// Output packing file (NetCDF).
        #[arg(short, long)]
        out: PathBuf,
    },
}

#[derive(Args)]
struct RunArgs {
    /// Case file (TOML).
    case: PathBuf,
    /// Output NetCDF file.
    #[arg(short, long, required_unless_present = "resume")]
    out: Option<PathBuf>,
    /// Continue the killed run of this output file from its last frame (its checkpoint
    /// OUT.nc.checkpoint), with the same case file: the result is the uninterrupted run's.
    #[arg(long, value_name = "OUT.nc", conflicts_with_all = ["out", "packing", "save_packing", "no_output"])]
    resume: Option<PathBuf>,
    /// Start from this settled packing (from `cfddem prepare`) instead of preparing one.
    #[arg(long)]
    packing: Option<PathBuf>,
    /// Save the prepared packing to this file (default: OUT with .packing.nc).
    #[arg(long)]
    save_packing: Option<PathBuf>,
    /// Stop after this many steps after the gate opens (benchmarks).
    #[arg(long)]
    steps: Option<u64>,
    /// Write no output file (benchmarks).
    #[arg(long)]
    no_output: bool,
    #[arg(long, help = grainlab::cli::PAST_STABILITY_BOUNDS_HELP)]
    past_stability_bounds: bool,
}

#[derive(Args)]
struct ShearArgs {
    /// Case file (TOML): its grains, contact law, dt and `[shear]` table.
    case: PathBuf,
    /// Output NetCDF file (dimension `point`), rewritten after every point.
    #[arg(short, long)]
    out: PathBuf,
}

#[derive(Args)]
struct LiggghtsArgs {
    /// Case file (TOML).
    case: PathBuf,
    /// The settled packing (from `cfddem prepare` or `cfddem run`).
    #[arg(long)]
    packing: PathBuf,
    /// Directory for the deck, created if missing.
    #[arg(short, long)]
    out: PathBuf,
    /// Run this many steps instead of the case's end_time (benchmarks).
    #[arg(long)]
    steps: Option<u64>,
    /// Write no dump files (benchmarks).
    #[arg(long)]
    no_dump: bool,
}

#[derive(Args)]
struct ConvertArgs {
    /// Case file (TOML) the deck was written from.
    case: PathBuf,
    /// The deck directory (holding dump/ and, if kept, the log).
    dir: PathBuf,
    /// Output NetCDF file.
    #[arg(short, long)]
    out: PathBuf,
    /// LIGGGHTS' log (default: DIR/log.liggghts if present); its loop time becomes the
    /// file's wall_time.
    #[arg(long)]
    log: Option<PathBuf>,
}

type CliResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cfddem: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn real_main(cli: Cli) -> CliResult {
    let (threads, pool) = grainlab::cli::thread_pool(cli.threads)?;
    let quiet = cli.quiet;
    pool.install(|| match cli.cmd {
        Cmd::Check {
            case,
            past_stability_bounds,
        } => {
            let (case, _) = grainlab::cli::read_case(&case, past_stability_bounds, "cfddem")?;
            check(&case);
            Ok(())
        }
        Cmd::Run(args) => run(args, threads, quiet),
        Cmd::Liggghts(args) => liggghts(args, quiet),
        Cmd::ConvertLiggghts(args) => convert_liggghts(args, quiet),
        Cmd::Prepare { case, out } => prepare(&case, out, threads, quiet),
        Cmd::Shear(args) => shear(args, threads, quiet),
    })
}

/// `cfddem run`: the options, the run, the summary.
fn run(args: RunArgs, threads: usize, quiet: bool) -> CliResult {
    let (case, text) = grainlab::cli::read_case(&args.case, args.past_stability_bounds, "cfddem")?;
    let resume = args.resume.is_some();
    let Some(out) = args.resume.or(args.out) else {
        return Err("run needs -o OUT.nc or --resume OUT.nc".into());
    };
    let save = match (&args.packing, args.save_packing) {
        _ if resume => None,
        (Some(_), _) => None,
        (None, Some(p)) => Some(p),
        (None, None) => Some(out.with_extension("packing.nc")),
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let opts = RunOptions {
        threads,
        quiet,
        packing: args.packing,
        save_packing: save,
        max_steps: args.steps,
        no_output: args.no_output,
        resume,
    };
    let job = RunJob {
        case: &case,
        case_text: &text,
        out: &out,
        opts: &opts,
    };
    let info = grainlab_dem::with_law(&case, job)?;
    if !quiet {
        print_run_summary(&case, &info, threads, &out);
    } else if args.no_output {
        println!(
            "particle_steps_per_second {:.6e}",
            info.particle_steps_per_second()
        );
        if let Some(t) = &info.timing {
            println!("wall_dem {:.6e}", t.dem);
            println!("wall_coupling {:.6e}", t.coupling);
            println!("wall_fluid {:.6e}", t.fluid);
        }
    }
    Ok(())
}

/// What a run did, for a person.
fn print_run_summary(case: &Case, info: &RunInfo, threads: usize, out: &Path) {
    if let Some(p) = &info.prepared {
        println!(
            "prepared: {} grains inserted, {} kept, packing {:.4} (interior {:.4}), {:.3} s settled ({:.1} s wall)",
            p.inserted, p.kept, p.packing, p.interior, p.settle_time, info.prepare_wall_time
        );
    }
    println!(
        "{} grains, {} steps in {:.2} s on {} threads: {:.3e} particle-steps/s",
        info.grains,
        info.steps,
        info.wall_time,
        threads,
        info.particle_steps_per_second()
    );
    let l0 = case.column.length;
    println!(
        "final front {:.4} m ((L - L0)/L0 = {:.3}), height {:.4} m (H/H0 = {:.3}); {} frames in {}",
        info.front,
        (info.front - l0) / l0,
        info.height,
        info.height / case.column.height,
        info.frames,
        out.display()
    );
    if let Some(t) = &info.timing {
        println!(
            "immersed: wall time in DEM {:.2} s, coupling {:.2} s, fluid {:.2} s",
            t.dem, t.coupling, t.fluid
        );
    }
    if let Some(n) = &info.nscd {
        println!(
            "nscd: {:.2} Gauss-Seidel sweeps per step (at most {}), {} of {} steps at the sweep cap (largest residual {:.2e}), at most {} contacts, largest overlap {:.3e} m, {} list builds",
            n.mean_sweeps(), n.max_sweeps, n.unconverged, n.steps, n.max_residual, n.max_contacts, n.max_overlap, n.builds
        );
    }
}

/// `cfddem liggghts`: the deck of a case.
fn liggghts(args: LiggghtsArgs, quiet: bool) -> CliResult {
    use grainlab_dem::liggghts::{write_deck, DeckOptions};
    let (case, _) = Case::from_file(&args.case)?;
    let pk = grainlab::io::read_packing(&args.packing)?;
    let mut opts = DeckOptions::for_case(&case);
    if let Some(n) = args.steps {
        opts = DeckOptions {
            steps: n,
            ..DeckOptions::benchmark(n)
        };
        if !args.no_dump {
            opts.dump_every = DeckOptions::for_case(&case).dump_every;
        }
    } else if args.no_dump {
        opts.dump_every = None;
    }
    let deck = write_deck(&args.out, &case, &pk, &opts)?;
    if !quiet {
        println!(
            "wrote {} ({} grains, {} steps{}); run: cd {} && liggghts -in {}",
            deck.display(),
            pk.x.len(),
            opts.steps,
            if opts.dump_every.is_some() {
                ", dumps in dump/"
            } else {
                ", no dumps"
            },
            args.out.display(),
            grainlab_dem::liggghts::DECK_FILE
        );
    }
    Ok(())
}

/// `cfddem convert-liggghts`: a LIGGGHTS run's dumps to a run file.
fn convert_liggghts(args: ConvertArgs, quiet: bool) -> CliResult {
    let (case, text) = Case::from_file(&args.case)?;
    let dir = args.dir;
    let log = args
        .log
        .or_else(|| Some(dir.join("log.liggghts")).filter(|p| p.exists()));
    let info = grainlab_dem::liggghts_dump::convert(
        &case,
        &text,
        &dir.join(grainlab_dem::liggghts::DUMP_DIR),
        log.as_deref(),
        &args.out,
    )?;
    if !quiet {
        let l0 = case.column.length;
        println!(
            "{} frames of {} grains in {}; final front {:.4} m ((L - L0)/L0 = {:.3}), height {:.4} m (H/H0 = {:.3}){}",
            info.frames,
            info.grains,
            args.out.display(),
            info.front,
            (info.front - l0) / l0,
            info.height,
            info.height / case.column.height,
            match info.loop_time {
                Some((t, p)) => format!("; LIGGGHTS loop time {t:.2} s on {p} ranks"),
                None => String::new(),
            }
        );
    }
    Ok(())
}

/// `cfddem shear`: the plane-shear ladder of a case's grains.
fn shear(args: ShearArgs, threads: usize, quiet: bool) -> CliResult {
    let (case, text) = Case::from_file(&args.case)?;
    grainlab_dem::shear::check_dry(&case)?;
    if case.nscd().is_some() {
        return Err(grainlab::Error::Unsupported(
            "cfddem shear steps the smooth DEM only: remove dem.method = \"nscd\" for the shear cell".into(),
        )
        .into());
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let job = grainlab_dem::shear::ShearJob {
        case: &case,
        case_text: &text,
        out: &args.out,
        opts: grainlab_dem::shear::ShearOptions { threads, quiet },
    };
    let points = grainlab_dem::with_law(&case, job)?;
    if !quiet {
        println!("{} points in {}", points.len(), args.out.display());
    }
    Ok(())
}

/// `cfddem prepare`: the settled column, saved.
fn prepare(path: &Path, out: PathBuf, threads: usize, quiet: bool) -> CliResult {
    let (case, _) = Case::from_file(path)?;
    let opts = RunOptions {
        threads,
        quiet,
        save_packing: Some(out.clone()),
        ..Default::default()
    };
    let info = grainlab_dem::with_law(
        &case,
        PrepareJob {
            case: &case,
            opts: &opts,
        },
    )?;
    if !quiet {
        println!(
            "{} grains inserted, {} kept, packing {:.4} (interior {:.4}), {:.3} s settled in {} steps; saved {}",
            info.inserted,
            info.kept,
            info.packing,
            info.interior,
            info.settle_time,
            info.steps,
            out.display()
        );
    }
    Ok(())
}

struct PrepareJob<'a> {
    case: &'a Case,
    opts: &'a RunOptions,
}

impl grainlab_dem::WithLaw for PrepareJob<'_> {
    type Output = grainlab::Result<grainlab_dem::prepare::PrepareInfo>;
    fn apply<N, T, R>(self, law: grainlab_dem::contact::ContactLaw<N, T, R>) -> Self::Output
    where
        N: grainlab_dem::contact::NormalModel,
        T: grainlab_dem::contact::TangentialModel,
        R: grainlab_dem::contact::RollingModel,
    {
        let (_, info, _) = grainlab_dem::run::packing_for(self.case, law, self.opts)?;
        info.ok_or_else(|| grainlab::Error::Unsupported("nothing was prepared".into()))
    }
}

/// The contact law's sub-model names, through the one registry `match` ([`grainlab_dem::with_law`]).
struct Describe;

impl grainlab_dem::WithLaw for Describe {
    type Output = String;
    fn apply<N, T, R>(self, law: grainlab_dem::contact::ContactLaw<N, T, R>) -> String
    where
        N: grainlab_dem::contact::NormalModel,
        T: grainlab_dem::contact::TangentialModel,
        R: grainlab_dem::contact::RollingModel,
    {
        law.describe()
    }
}

fn check(case: &Case) {
    let g = &case.grains;
    let d = case.mean_diameter();
    let tr = g.rayleigh_time();
    let dt = case.dem.time_step(g);
    let steps = (case.run.end_time / dt).round() as u64;
    let h0 = case.column.height;
    println!(
        "case: {}",
        if case.title.is_empty() {
            "(untitled)"
        } else {
            &case.title
        }
    );
    println!(
        "column: L0 = {:.4} m, H0 = {:.4} m, a = {:.3}, target packing {}",
        case.column.length,
        h0,
        case.column.aspect_ratio(),
        case.column.packing
    );
    println!(
        "grains: about {} (mean d = {:.3e} m)",
        case.expected_grains(),
        d
    );
    println!("contact law: {}", grainlab_dem::with_law(case, Describe));
    if let (Some(b), Some(bo)) = (case.bridge(), case.bond_number()) {
        println!(
            "cohesion: liquid bridges of V = {:.3e} m³ (V/R³ = {:.2e}), rupture at s_c = {:.3e} m = {:.3} d; granular Bond number Bo = 2π R γ cos θ/(m g) = {bo:.3} (docs/cohesion.md)",
            b.volume,
            b.volume / (0.5 * d).powi(3),
            b.rupture_distance(),
            b.rupture_distance() / d
        );
    }
    println!(
        "preparation: load {:?}, gravity {:.4} g during settling, compaction {:?} (first stage; the second has the grains' friction)",
        case.prepare_load(),
        case.prepare_gravity_factor(),
        grainlab_dem::prepare::compaction(case)
    );
    println!(
        "time step: dt = {:.3e} s = {:.3} Rayleigh time (T_R = {:.3e} s of the smallest grain; bound {} T_R)",
        dt,
        dt / tr,
        tr,
        grainlab::case::MAX_RAYLEIGH_FRACTION
    );
    println!(
        "steps: {} for {} s, {} frames",
        steps,
        case.run.end_time,
        grainlab_dem::run::schedule(case, dt, None).frames()
    );
    match case.grain_sort_every() {
        0 => println!("grains reordered in memory: never (dem.sort_every)"),
        n => println!("grains reordered in memory: by cells every {n} steps (dem.sort_every)"),
    }
    let shear = (grainlab::GRAVITY / h0).sqrt();
    match case.fluid.properties() {
        None => println!(
            "fluid: none; St = inf, regime: {}",
            scales::regime(f64::INFINITY, f64::INFINITY)
        ),
        Some((rho, eta)) => {
            let st = scales::stokes_number(g.density, shear, d, eta);
            let r = scales::density_ratio(g.density, rho);
            println!(
                "fluid: rho = {rho} kg/m3, eta = {eta:e} Pa s; St = rho_g gamma d^2/eta = {st:.3e} (gamma = sqrt(g/H0) = {shear:.2} 1/s), r = sqrt(rho_g/rho_f) = {r:.3}"
            );
            println!("regime: {}", scales::regime(st, r));
            if g.density / rho < grainlab_dem::run::DENSE_FLUID_RATIO {
                let h = case.coupling.grid_spacing(d);
                println!(
                    "coupling: unresolved CFD-DEM (volume-averaged fluid on cells of {h:.3e} m = {:.2} mean diameters, coupling.grid_spacing; docs/cfddem.md)",
                    h / d
                );
                let c = &case.coupling;
                println!(
                    "coupling scheme: drag {}, scheme {}, projection {}",
                    grainlab::closures::build(&c.drag()).name(),
                    c.scheme().name(),
                    c.projection().name()
                );
                let every = grainlab_dem::run::schedule(case, dt, None)
                    .steps_between()
                    .unwrap_or(1);
                match grainlab_dem::cfd::coupling_interval(case, dt, every, None) {
                    Ok(k) => {
                        let bound = if c.projection() == ProjectionSpec::Fluid
                            && c.scheme() == SchemeSpec::Patankar
                        {
                            " (before the porosity–pressure bound of the packing, applied at run time)"
                        } else {
                            ""
                        };
                        println!(
                            "coupling interval: {} DEM steps (Δt_c = {:.3e} s), set by {}{bound}",
                            k.steps,
                            k.steps as f64 * dt,
                            k.reason
                        );
                    }
                    Err(e) => println!("coupling interval: refused: {e}"),
                }
                optional_forces(case, rho, eta, shear, dt);
            } else {
                println!(
                    "coupling: none (grain/fluid density ratio >= {}: the grains run dry)",
                    grainlab_dem::run::DENSE_FLUID_RATIO
                );
            }
        }
    }
}

/// `check`'s line for heat transfer (`[heat]`, docs/heat.md): Nu, Biot, Péclet and the
/// grain's thermal relaxation time against the flow time at the lone grain's terminal slip
/// ([`grainlab::closures::magnitudes::heat`]), the case's law and properties if `[heat]` is
/// given, else Ranz–Marshall with glass and the medium's defaults, for a 10 K difference.
fn heat_line(
    case: &Case,
    law: &dyn grainlab::closures::DragLaw,
    s: &grainlab::closures::magnitudes::Scales,
) {
    use grainlab::case::{Heat, Medium};
    use grainlab::closures::{build_nusselt, magnitudes, NusseltSpec};
    let given = case.heat.is_some();
    let table = case.heat.clone().unwrap_or(Heat {
        model: NusseltSpec::RanzMarshall,
        grain_conductivity: None,
        grain_heat_capacity: None,
        fluid_conductivity: None,
        fluid_heat_capacity: None,
        grain_temperature: None,
        fluid_temperature: None,
        boussinesq: None,
    });
    // A custom liquid without its thermal data: water's k_f and c_f, said so.
    let (t, assumed) = match table.thermal(case.fluid.medium) {
        Some(t) => (t, ""),
        None => {
            let (k, c) = grainlab::case::WATER_THERMAL;
            let mut t = table.clone();
            t.fluid_conductivity = t.fluid_conductivity.or(Some(k));
            t.fluid_heat_capacity = t.fluid_heat_capacity.or(Some(c));
            match t.thermal(Medium::Water) {
                Some(t) => (t, " [custom fluid: water's k_f, c_f assumed]"),
                None => return,
            }
        }
    };
    let difference = 10.0;
    let m = magnitudes::heat(
        law,
        build_nusselt(t.model).as_ref(),
        s,
        &magnitudes::HeatScene {
            grain_conductivity: t.grain_conductivity,
            grain_heat_capacity: t.grain_heat_capacity,
            fluid_conductivity: t.fluid_conductivity,
            fluid_heat_capacity: t.fluid_heat_capacity,
            difference,
        },
    );
    // Water's expansion at 20 °C (Incropera & DeWitt table A.6), unless the case gives β.
    let beta = t
        .boussinesq
        .map(|b| b.beta)
        .or((case.fluid.medium == Medium::Water).then_some(2.07e-4));
    let name = build_nusselt(t.model).name();
    println!(
        "  heat ({name}){assumed} Nu = {:.3}, Bi = h d/(6 k_s) = {:.3e}{}, Pe = w d/alpha_f = {:.3e}, grain thermal time m c_s/(h pi d^2) = {:.3e} s = {:.3e} flow times; a {difference} K difference: {:.3e} W per grain{}  {}",
        m.nusselt,
        m.biot,
        if m.biot > 0.1 { " (above 0.1: a lumped grain temperature is rough)" } else { " (lumped grains: fine)" },
        m.peclet,
        m.relaxation,
        1.0 / m.time_ratio,
        m.heat_flow,
        beta.map_or(String::new(), |b| format!(", Boussinesq beta dT = {:.2e} of the fluid's weight", b * difference)),
        if given { "on" } else { "off" }
    );
}

/// `check`'s table of the optional forces (`coupling.forces`, docs/forces.md): each force's
/// size relative to the drag at the scene's scales ([`grainlab::closures::magnitudes`]) and
/// whether it is on, off, or negligible (≤ 2 % of the drag); with the Basset force on, its
/// history mass against the grain's (the explicit schemes need m_B < m).
fn optional_forces(case: &Case, rho: f64, eta: f64, shear: f64, dt: f64) {
    use grainlab::closures::{self, magnitudes, van_hinsberg};
    let c = &case.coupling;
    let law = closures::build(&c.drag());
    let s = magnitudes::Scales {
        diameter: case.mean_diameter(),
        grain_density: case.grains.density,
        fluid_density: rho,
        viscosity: eta,
        shear,
        flow_time: 1.0 / shear,
    };
    let (w, tau) = magnitudes::slip_and_relaxation(law.as_ref(), &s);
    println!(
        "optional forces (coupling.forces), relative to the drag at the slip w = u_t = {w:.3e} m/s (Re_p = {:.3e}), shear and vorticity gamma = {shear:.2} 1/s, relative spin gamma/2, slip changing over T = max(tau, sqrt(H0/g)) = {:.3e} s (tau = {tau:.3e} s):",
        rho * s.diameter * w / eta,
        tau.max(s.flow_time)
    );
    let on: Vec<&str> = c.forces.iter().flatten().map(|f| f.name()).collect();
    for m in magnitudes::estimate(law.as_ref(), &s) {
        let small = m.ratio <= magnitudes::NEGLIGIBLE;
        let status = match (on.contains(&m.model), small) {
            (true, false) => "on",
            (true, true) => "on (negligible: <= 2 % of drag)",
            (false, false) => "off",
            (false, true) => "negligible (<= 2 % of drag): off",
        };
        let what = if m.model == "rotation_dennis1980" {
            "torque / (drag d/2)"
        } else {
            "force / drag"
        };
        println!("  {:<24} {what} = {:.3e}  {status}", m.model, m.ratio);
    }
    heat_line(case, law.as_ref(), &s);
    if c.forces().basset.is_some() {
        let d = s.diameter;
        let mass = case.grains.density * std::f64::consts::PI / 6.0 * d.powi(3);
        let every = grainlab_dem::run::schedule(case, dt, None)
            .steps_between()
            .unwrap_or(1);
        if let Ok(k) = grainlab_dem::cfd::coupling_interval(case, dt, every, None) {
            let m_b = van_hinsberg::history_mass(
                van_hinsberg::coefficient(d, rho, eta),
                k.steps as f64 * dt,
            );
            println!(
                "  Basset history mass 2 c_B sqrt(dt_c) = {:.3} grain masses (mean grain; scheme {} {})",
                m_b / mass,
                c.scheme().name(),
                if c.scheme() == SchemeSpec::Patankar {
                    "takes it implicitly"
                } else if m_b < mass {
                    "holds it explicitly: stable below 1"
                } else {
                    "holds it explicitly and would diverge: the run is refused"
                }
            );
        }
    }
}
