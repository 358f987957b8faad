//! The grain side of the unresolved CFD-DEM coupling (seed lecture, "The fluid–grain
//! interaction force" and "Time discretisation of the global problem").
//!
//! Every coupling interval Δt_c (a whole number k of DEM steps, see
//! [`grainlab::case::Coupling::steps_per_coupling`]) the [`Coupler`]:
//!
//! 1. reads the fluid at each grain through a [`FluidField`] (interstitial velocity u_f,
//!    pressure gradient ∇p, fluid fraction ε, acceleration Du_f/Dt);
//! 2. evaluates the drag coefficient βⁿ of the case's drag law ([`grainlab::closures`]) at the
//!    current slip |u_f − vⁿ|;
//! 3. estimates the net contact force on the grain over the last interval from its change of
//!    velocity, rⁿ = m (vⁿ − vⁿ⁻¹)/Δt_c − m g − Fⁿ⁻¹ (Fⁿ⁻¹ the fluid force it was given; 0 at
//!    the first update) — the seed's "net contact force from the change in velocity after the
//!    resolution of the contacts", which needs nothing from the contact model;
//! 4. asks the scheme ([`Patankar`] or [`Explicit`], the case's `coupling.scheme`) for the
//!    fluid force F = drag + pressure + added mass to hold on the grain over the next interval.
//!
//! The DEM then takes its k steps; before and after each, [`Coupler::kick`] adds ½ Δt F/m to
//! every grain's velocity. Around a velocity-Verlet step (half kick, drift, forces, half
//! kick) these two half kicks are exactly velocity Verlet with F added to the contact and
//! gravity forces, without any change to [`crate::system::System`]; a single kick Δt F/m
//! after the step would instead leave every grain at rest with a spurious velocity ½ Δt F/m,
//! and the drag would see it (`dem/tests/physics/coupling_contact.rs`). The kick stops with [`grainlab::Error::NonFinite`] naming
//! the grain if a velocity is no longer finite or exceeds [`OVERFLOW_SPEED`] — what the
//! explicit scheme does once Δt_c β/m > 2.
//! [`advance`] runs one interval of this sequence. The reverse coupling, the momentum source
//! deposited on the fluid grid, is [`source::momentum_source`].
//!
//! Optional forces (`coupling.forces`, [`grainlab::closures::ForceSpec`]; docs/forces.md):
//! the Basset history force ([`FluidForce::history`], each grain's slip history kept in the
//! coupler, sized only when the force is on), the Saffman and Magnus lifts
//! ([`FluidForce::lift`], from the fluid's vorticity [`FluidField::vorticity`] and the grain's
//! spin) are evaluated at the update and held over the interval like −V∇p; the rotational
//! drag torque relaxes the grain's spin towards half the fluid's vorticity implicitly in each
//! kick. With none of them on, every number is what it was without them, bit for bit.
//!
//! Determinism: every per-grain computation writes only its own slot, errors are reported for
//! the lowest grain index, and the deposit is serial: results do not depend on the number of
//! threads.
use crate::contact::{NormalModel, RollingModel, TangentialModel, V3};
use crate::particles::Particles;
use crate::system::System;
use grainlab::case::Case;
use grainlab::closures::van_hinsberg::{self, BassetSpec, History};
use grainlab::closures::{
    self, magnus, pressure_gradient, rotational_drag, saffman_mei, virtual_mass, DragInput,
    DragLaw, Forces, SchemeSpec,
};
use grainlab::grid::Grid2;
use grainlab::kernel::Kernel;
use grainlab::twophase::GrainResponse;
use grainlab::{Error, Result};
use rayon::prelude::*;

pub mod explicit;
pub mod fluid;
pub mod heat;
pub mod patankar;
pub mod patankar_step;
pub mod source;

pub use explicit::Explicit;
pub use fluid::{FluidField, FluidSample, GridFluid, LinearShear, UniformFluid};
pub use patankar::Patankar;
pub use patankar_step::PatankarStep;
pub use source::{momentum_source, MomentumSource, PressureForm};

/// A grain faster than this (m/s) has blown up: no scene of grainlab comes near it (free-fall
/// and impact speeds are ~1 m/s, and the soft DEM contacts fail long before), only a
/// numerical divergence does. [`Coupler::kick`] stops the run there, before the positions
/// run off to ~1e300 m (where the neighbour grid would fail first).
pub const OVERFLOW_SPEED: f64 = 1e3;

/// The fluid force on one grain, by origin (N).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FluidForce {
    /// Drag β (u_f − v) as the scheme estimates it.
    pub drag: V3,
    /// Pressure gradient −V ∇p.
    pub pressure: V3,
    /// Added mass m_a (Du_f/Dt − dv/dt) (zero unless `virtual_mass`).
    pub added_mass: V3,
    /// Basset history force (zero unless on in `coupling.forces`).
    pub history: V3,
    /// Saffman and Magnus lifts (zero unless on in `coupling.forces`).
    pub lift: V3,
}

impl FluidForce {
    /// drag + pressure + added mass (+ history + lift) (N).
    pub fn total(&self) -> V3 {
        self.with_optional(self.drag + self.pressure + self.added_mass)
    }

    /// `base` + history + lift, or `base` itself when both are zero (so that a run without
    /// the optional forces keeps every bit, the sign of a zero included).
    pub fn with_optional(&self, base: V3) -> V3 {
        if self.history == V3::zeros() && self.lift == V3::zeros() {
            base
        } else {
            base + self.history + self.lift
        }
    }
}

/// What a scheme knows about one grain at the start of a coupling interval (SI).
#[derive(Debug, Clone, Copy)]
pub struct GrainInput {
    /// Mass m (kg).
    pub mass: f64,
    /// Volume V (m³).
    pub volume: f64,
    /// Velocity vⁿ (m/s).
    pub velocity: V3,
    /// Net contact force rⁿ over the last interval (N), estimated from the velocity change.
    pub contact: V3,
    /// Mean acceleration over the last interval (m/s²).
    pub acceleration: V3,
    /// Gravity g (m/s²).
    pub gravity: V3,
    /// The fluid at the grain.
    pub fluid: FluidSample,
    /// Drag coefficient βⁿ (kg/s) at the current slip.
    pub beta: f64,
    /// Added mass m_a = C_m ρ_f V (kg), 0 without the added-mass force.
    pub added_mass: f64,
    /// Coupling interval Δt_c (s) over which the force will act.
    pub dt: f64,
    /// The Basset force's parts, if it is on.
    pub basset: Option<BassetInput>,
}

/// The Basset force of one grain at an update, in the two forms the schemes use
/// ([`grainlab::closures::van_hinsberg`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BassetInput {
    /// c_B ∫ (dw/dτ)/√(tⁿ − τ) dτ with the slip history up to wⁿ (N): the explicit force.
    pub now: V3,
    /// The same integral at tⁿ⁺¹ for wⁿ⁺¹ = wⁿ (N): what the past contributes to the force
    /// at the end of the interval.
    pub rest: V3,
    /// History mass m_B = 2 c_B √Δt_c (kg): the newest interval's share,
    /// m_B (Δu_f − Δv)/Δt_c, implicit in the Patankar scheme.
    pub mass: f64,
}

impl GrainInput {
    /// The Basset force held explicitly (`now`), zero without it.
    pub fn explicit_history(&self) -> V3 {
        self.basset.map_or(V3::zeros(), |b| b.now)
    }
}

impl GrainInput {
    /// −V ∇p (N).
    pub fn pressure_force(&self) -> V3 {
        V3::from(pressure_gradient::force(
            self.volume,
            self.fluid.pressure_gradient.into(),
        ))
    }
}

/// A time-coupling scheme: the fluid force to hold on a grain over the next interval.
pub trait CouplingScheme: Send + Sync {
    /// The force on the grain described by `grain`.
    fn force(&self, grain: &GrainInput) -> FluidForce;
    /// Name, as in the case file's `coupling.scheme`.
    fn name(&self) -> &'static str;
    /// The Δt β/m beyond which the scheme diverges for a drag linear in the slip, if any
    /// (quoted in the overflow error).
    fn stability_limit(&self) -> Option<f64>;
    /// Whether the fluid takes the drag's reaction implicitly in its own velocity
    /// ([`MomentumSource::drag`]), so that both sides of the exchange are implicit.
    fn implicit_fluid_drag(&self) -> bool;
    /// Whether the drag is taken implicitly in every kick of every DEM step
    /// ([`PatankarStep`]) rather than held over the interval.
    fn drag_per_step(&self) -> bool {
        false
    }
}

/// The scheme of a case: the one `match` over the registry of schemes.
pub fn build_scheme(scheme: SchemeSpec) -> Box<dyn CouplingScheme> {
    match scheme {
        SchemeSpec::Patankar => Box::new(Patankar),
        SchemeSpec::Explicit => Box::new(Explicit),
        SchemeSpec::PatankarStep => Box::new(PatankarStep),
    }
}

/// What the coupler keeps per grain between intervals.
#[derive(Debug, Clone, Copy, Default)]
struct GrainState {
    /// Velocity at the last update.
    velocity: V3,
    /// Force handed out at the last update.
    force: FluidForce,
    /// Δt_c β / m at the last update (the explicit scheme's stability number).
    stiffness: f64,
    /// β (kg/s) at the last update.
    beta: f64,
    /// The interstitial fluid velocity the grain read at the last update (m/s).
    fluid_velocity: V3,
    /// Rotational drag coefficient k (N m s) of T = −k (ω − ½ ∇ × u_f) at the last update.
    spin_drag: f64,
    /// Half the fluid's vorticity at the grain (rad/s).
    fluid_spin: V3,
}

/// Fluid properties and coupling options of a [`Coupler`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplerParams {
    /// Fluid density ρ_f (kg/m³).
    pub fluid_density: f64,
    /// Fluid viscosity η (Pa s).
    pub viscosity: f64,
    /// Gravity (m/s²).
    pub gravity: V3,
    /// Whether the added-mass force (C_m = 1/2) acts.
    pub virtual_mass: bool,
}

/// The grain side of the coupling: drag law, scheme and per-grain history.
pub struct Coupler {
    law: Box<dyn DragLaw>,
    scheme: Box<dyn CouplingScheme>,
    params: CouplerParams,
    state: Vec<GrainState>,
    /// Whether `state` holds a previous update (for the contact-force estimate).
    history: bool,
    /// Interval of the last update (s).
    last_interval: f64,
    /// Optional forces.
    forces: Forces,
    /// The Basset integrator (built at the first update, for its interval) and one history
    /// per grain; empty unless the Basset force is on.
    basset: Option<BassetSpec>,
    histories: Vec<History>,
}

impl Coupler {
    /// A coupler with this drag law and scheme.
    pub fn new(
        law: Box<dyn DragLaw>,
        scheme: Box<dyn CouplingScheme>,
        params: CouplerParams,
    ) -> Coupler {
        Coupler {
            law,
            scheme,
            params,
            state: Vec::new(),
            history: false,
            last_interval: 0.0,
            forces: Forces::default(),
            basset: None,
            histories: Vec::new(),
        }
    }

    /// The same coupler with the optional forces `forces` (`coupling.forces`).
    pub fn with_forces(mut self, forces: Forces) -> Coupler {
        self.forces = forces;
        self
    }

    /// The optional forces in force.
    pub fn optional_forces(&self) -> Forces {
        self.forces
    }

    /// The coupler of a case: its fluid, `coupling.drag`, `coupling.scheme` and
    /// `coupling.virtual_mass`, gravity along −z. Refused without a fluid.
    pub fn from_case(case: &Case) -> Result<Coupler> {
        let (fluid_density, viscosity) = case.fluid.properties().ok_or_else(|| {
            Error::value(
                "fluid.medium",
                "is \"none\": the CFD-DEM coupling needs a fluid",
            )
        })?;
        let c = &case.coupling;
        Ok(Coupler::new(
            closures::build(&c.drag()),
            build_scheme(c.scheme()),
            CouplerParams {
                fluid_density,
                viscosity,
                gravity: V3::new(0.0, 0.0, -grainlab::GRAVITY),
                virtual_mass: c.virtual_mass(),
            },
        )
        .with_forces(c.forces()))
    }

    /// Name of the drag law.
    pub fn law_name(&self) -> &'static str {
        self.law.name()
    }

    /// Name of the scheme.
    pub fn scheme_name(&self) -> &'static str {
        self.scheme.name()
    }

    /// Whether the scheme takes the drag implicitly ([`CouplingScheme::implicit_fluid_drag`]).
    pub fn implicit_drag(&self) -> bool {
        self.scheme.implicit_fluid_drag()
    }

    /// The fluid force on each grain from the last [`Coupler::update`] (empty before).
    pub fn forces(&self) -> Vec<FluidForce> {
        self.state.iter().map(|s| s.force).collect()
    }

    /// Largest Δt_c β/m over the grains at the last update (the explicit scheme is stable
    /// only below 2).
    pub fn max_stiffness(&self) -> f64 {
        self.state.iter().map(|s| s.stiffness).fold(0.0, f64::max)
    }

    /// Keep the history of the grains for which `keep` is true, as
    /// [`crate::system::System::retain`] does with the grains.
    pub fn retain(&mut self, keep: &[bool]) {
        let mut k = keep.iter();
        self.state.retain(|_| *k.next().unwrap_or(&false));
        if !self.histories.is_empty() {
            let mut k = keep.iter();
            self.histories.retain(|_| *k.next().unwrap_or(&false));
        }
    }

    /// Compute the fluid force on every grain of `p` for the next interval `interval` (s)
    /// from the fluid `fluid`; `time` (s) is for messages. A grain count that differs from the
    /// last update drops the history (the contact estimate restarts from 0).
    ///
    /// Errors, naming the grain of lowest index: a non-finite fluid sample or force
    /// ([`Error::NonFinite`]), a fluid fraction outside (0, 1] ([`Error::Unsupported`]).
    pub fn update(
        &mut self,
        p: &Particles,
        fluid: &dyn FluidField,
        interval: f64,
        time: f64,
    ) -> Result<()> {
        if !(interval.is_finite() && interval > 0.0) {
            return Err(Error::Unsupported(format!(
                "coupling interval {interval} s: it must be positive and finite"
            )));
        }
        if self.state.len() != p.len() {
            self.state = vec![GrainState::default(); p.len()];
            self.history = false;
            self.histories.clear();
        }
        let basset = match self.forces.basset {
            Some((window, modes)) => Some(self.basset_spec(interval, window, modes)?),
            None => None,
        };
        let mut histories = std::mem::take(&mut self.histories);
        if let Some(spec) = &basset {
            if histories.len() != p.len() {
                histories = vec![spec.history(); p.len()];
            }
        }
        let new: Vec<Result<GrainState>> = if let Some(spec) = &basset {
            histories
                .par_iter_mut()
                .enumerate()
                .with_min_len(256)
                .map(|(i, h)| self.grain(p, i, fluid, interval, time, Some((spec, h))))
                .collect()
        } else {
            (0..p.len())
                .into_par_iter()
                .with_min_len(256)
                .map(|i| self.grain(p, i, fluid, interval, time, None))
                .collect()
        };
        self.histories = histories;
        let mut state = Vec::with_capacity(new.len());
        for s in new {
            state.push(s?);
        }
        if basset.is_some() {
            self.basset_stability(p, interval, time)?;
        }
        self.state = state;
        self.history = true;
        self.last_interval = interval;
        Ok(())
    }

    /// The new state of grain i (`history`: the Basset integrator and the grain's history,
    /// if the force is on; the slip wⁿ is pushed onto it).
    fn grain(
        &self,
        p: &Particles,
        i: usize,
        fluid: &dyn FluidField,
        interval: f64,
        time: f64,
        history: Option<(&BassetSpec, &mut History)>,
    ) -> Result<GrainState> {
        let prm = &self.params;
        let f = fluid.sample(&p.x[i]);
        let finite = f
            .velocity
            .iter()
            .chain(f.pressure_gradient.iter())
            .chain(f.acceleration.iter())
            .all(|c| c.is_finite());
        if !finite || !f.fluid_fraction.is_finite() {
            return Err(Error::NonFinite {
                what: "fluid sample (velocity, pressure gradient, fluid fraction or acceleration)"
                    .into(),
                location: format!("particle {i}"),
                time,
            });
        }
        if !(f.fluid_fraction > 0.0 && f.fluid_fraction <= 1.0) {
            return Err(Error::Unsupported(format!(
                "coupling: fluid fraction ε = {} at particle {i} (t = {time:.6e} s) is outside (0, 1]",
                f.fluid_fraction
            )));
        }
        let (m, v) = (p.m[i], p.v[i]);
        let volume = p.volume(i);
        let beta = self.law.beta(&DragInput {
            diameter: 2.0 * p.r[i],
            fluid_density: prm.fluid_density,
            viscosity: prm.viscosity,
            fluid_fraction: f.fluid_fraction,
            slip: (f.velocity - v).norm(),
        });
        let (acceleration, contact) = if self.history {
            let last = &self.state[i];
            let a = (v - last.velocity) / self.last_interval;
            (a, a * m - prm.gravity * m - last.force.total())
        } else {
            (V3::zeros(), V3::zeros())
        };
        let added_mass = if prm.virtual_mass {
            virtual_mass::added_mass(volume, prm.fluid_density)
        } else {
            0.0
        };
        let basset = history.map(|(spec, h)| {
            let c_b = van_hinsberg::coefficient(2.0 * p.r[i], prm.fluid_density, prm.viscosity);
            let w = f.velocity - v;
            let now = V3::from(h.push(spec, w.into())) * c_b;
            let rest = V3::from(h.clone().push(spec, w.into())) * c_b;
            BassetInput {
                now,
                rest,
                mass: van_hinsberg::history_mass(c_b, interval),
            }
        });
        let input = GrainInput {
            mass: m,
            volume,
            velocity: v,
            contact,
            acceleration,
            gravity: prm.gravity,
            fluid: f,
            beta,
            added_mass,
            dt: interval,
            basset,
        };
        let mut force = self.scheme.force(&input);
        let (mut spin_drag, mut fluid_spin) = (0.0, V3::zeros());
        if self.forces.needs_vorticity() {
            let d = 2.0 * p.r[i];
            let (rho, eta) = (prm.fluid_density, prm.viscosity);
            let vorticity = fluid.vorticity(&p.x[i]);
            let slip = f.velocity - v;
            fluid_spin = vorticity * 0.5;
            let spin = p.w[i] - fluid_spin;
            if self.forces.saffman {
                force.lift += V3::from(saffman_mei::force(
                    d,
                    rho,
                    eta,
                    slip.into(),
                    vorticity.into(),
                ));
            }
            if self.forces.magnus {
                force.lift += V3::from(magnus::force(d, rho, eta, slip.into(), spin.into()));
            }
            if self.forces.rotation {
                let t = rotational_drag::torque(d, rho, eta, spin.into());
                let om = spin.norm();
                spin_drag = if om > 0.0 {
                    V3::from(t).norm() / om
                } else {
                    std::f64::consts::PI * eta * d.powi(3)
                };
            }
        }
        let stiffness = interval * beta / m;
        if !force.total().iter().all(|c| c.is_finite()) {
            return Err(Error::NonFinite {
                what: format!(
                    "fluid force ({} coupling, Δt β/m = {stiffness:.3})",
                    self.scheme.name()
                ),
                location: format!("particle {i}"),
                time,
            });
        }
        Ok(GrainState {
            velocity: v,
            force,
            stiffness,
            beta,
            fluid_velocity: f.velocity,
            spin_drag,
            fluid_spin,
        })
    }

    /// The Basset integrator for `interval` (built at the first update); an interval that
    /// differs from it is refused (the window weights are for one h).
    fn basset_spec(&mut self, interval: f64, window: usize, modes: usize) -> Result<BassetSpec> {
        let spec = self
            .basset
            .get_or_insert_with(|| BassetSpec::new(interval, window, modes));
        if ((spec.interval - interval) / interval).abs() > 1e-9 {
            return Err(Error::Unsupported(format!(
                "coupling: the Basset force's window is built for Δt_c = {:.6e} s, this interval is {interval:.6e} s",
                spec.interval
            )));
        }
        Ok(spec.clone())
    }

    /// Refuses a scheme that holds the Basset force explicitly ([`Explicit`],
    /// [`PatankarStep`]) when a grain's history mass 2 c_B √Δt_c is not below its mass: the
    /// explicit force multiplies a velocity error by −m_B/m every interval.
    fn basset_stability(&self, p: &Particles, interval: f64, time: f64) -> Result<()> {
        if self.scheme.name() == Patankar.name() {
            return Ok(());
        }
        let (rho, eta) = (self.params.fluid_density, self.params.viscosity);
        for i in 0..p.len() {
            let c_b = van_hinsberg::coefficient(2.0 * p.r[i], rho, eta);
            let m_b = van_hinsberg::history_mass(c_b, interval);
            if m_b >= p.m[i] {
                let limit = (p.m[i] / (2.0 * c_b)).powi(2);
                return Err(Error::Unsupported(format!(
                    "coupling: the explicit Basset force diverges at particle {i} (t = {time:.6e} s) with scheme = \"{}\": its history mass 2 c_B √Δt_c = {m_b:.3e} kg is not below its mass {:.3e} kg; set coupling.coupling_interval below {limit:.3e} s or scheme = \"patankar\"",
                    self.scheme.name(),
                    p.m[i]
                )));
            }
        }
        Ok(())
    }

    /// Adds `dt` F/m to the velocity of every grain (F from the last update); `time` (s) is
    /// for messages. Call it with half the DEM step before and after each DEM step, as
    /// [`Coupler::dem_steps`] does, so that the pair adds F to the velocity-Verlet force
    /// exactly. Stops with [`Error::NonFinite`] naming the grain of lowest index whose
    /// velocity is no longer finite or exceeds [`OVERFLOW_SPEED`].
    ///
    /// With a scheme whose drag is taken at every step ([`PatankarStep`]) the kick instead
    /// solves the half step m (v' − v)/h = F_c − V∇p + β (u_f − v') with the DEM's own force
    /// F_c (contacts, walls, gravity: `p.f`, which the DEM's half kick adds explicitly) inside
    /// the implicit solve: `half` says on which side of the DEM step the kick is, so that the
    /// DEM's explicit h F_c/m is taken out before (`After`) or after (`Before`) the solve and
    /// the pair is exactly the implicit half step (a splitting that left F_c explicit would
    /// settle a grain at the wrong drift velocity once β h/m is not small). The drag felt,
    /// β (u_f − v'), is accumulated into the grain's force as the interval's mean.
    pub fn kick(&mut self, p: &mut Particles, dt: f64, half: Half, time: f64) -> Result<()> {
        if self.state.len() != p.len() {
            return Err(Error::Unsupported(format!(
                "coupling: {} grains but fluid forces for {} (call update after adding or removing grains)",
                p.len(),
                self.state.len()
            )));
        }
        let per_step = self.scheme.drag_per_step();
        if self.forces.rotation {
            self.spin_kick(p, dt);
        }
        let share = if self.last_interval > 0.0 {
            dt / self.last_interval
        } else {
            0.0
        };
        let bad = (&mut p.v, (&p.m, &p.f))
            .into_par_iter()
            .zip(self.state.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .map(|(i, ((v, (m, f)), s))| {
                if per_step {
                    // Backward Euler in the drag over the half kick (patankar_step.rs).
                    let explicit = f * (dt / m);
                    let base = match half {
                        Half::Before => *v,
                        Half::After => *v - explicit,
                    };
                    let a = s.beta * dt / m;
                    let held = s.force.with_optional(s.force.pressure);
                    let w = (base + explicit + held * (dt / m) + s.fluid_velocity * a) / (1.0 + a);
                    s.force.drag += (s.fluid_velocity - w) * (s.beta * share);
                    *v = match half {
                        Half::Before => w - explicit,
                        Half::After => w,
                    };
                } else {
                    *v += s.force.total() * (dt / m);
                }
                // NaN fails the comparison too.
                if v.norm() <= OVERFLOW_SPEED {
                    usize::MAX
                } else {
                    i
                }
            })
            .min()
            .unwrap_or(usize::MAX);
        if bad != usize::MAX {
            return Err(Error::NonFinite {
                what: format!(
                    "or overflowing velocity (|v| = {:.3e} m/s, guard {OVERFLOW_SPEED:.0e} m/s) after the fluid force ({} coupling, Δt β/m = {:.3} at the last update{})",
                    p.v[bad].norm(),
                    self.scheme.name(),
                    self.state[bad].stiffness,
                    self.scheme
                        .stability_limit()
                        .map_or(String::new(), |l| format!("; this scheme is stable only below {l}"))
                ),
                location: format!("particle {bad}"),
                time,
            });
        }
        Ok(())
    }

    /// The rotational drag over `dt`, implicit in the spin:
    /// I (ω' − ω)/dt = −k (ω' − ½ ∇ × u_f), I = m d²/10, k from the last update.
    fn spin_kick(&self, p: &mut Particles, dt: f64) {
        (&mut p.w, (&p.m, &p.r))
            .into_par_iter()
            .zip(self.state.par_iter())
            .with_min_len(256)
            .for_each(|((w, (m, r)), s)| {
                let a = s.spin_drag * dt / (0.4 * m * r * r);
                *w = (*w + s.fluid_spin * a) / (1.0 + a);
            });
    }

    /// The fluid torque on each grain from the last update (N m), −k (ω − ½ ∇ × u_f) at the
    /// spins `spins` (zero without the rotational drag).
    pub fn torques(&self, spins: &[V3]) -> Vec<V3> {
        self.state
            .iter()
            .zip(spins)
            .map(|(s, w)| (*w - s.fluid_spin) * -s.spin_drag)
            .collect()
    }

    /// The grains' momentum source on the fluid grid (N/m³) from the last update; see
    /// [`source::exchange`]. With a scheme whose [`CouplingScheme::implicit_fluid_drag`] is
    /// true the reaction −β_i (u_f − u*_i) of each grain is split into an explicit part
    /// β_i u*_i (plus the added-mass reaction), u*_i its drag velocity, and the implicit part
    /// −β_i u_f with u_f the fluid's new velocity; otherwise it is all explicit, with u_f the
    /// velocity the grain read.
    pub fn momentum_source(
        &self,
        p: &Particles,
        grid: &Grid2,
        kernel: &dyn Kernel,
        slab_width: f64,
        form: PressureForm,
    ) -> MomentumSource {
        let n = self.state.len().min(p.len());
        let state = &self.state[..n];
        if !self.scheme.implicit_fluid_drag() {
            let forces = self.forces();
            return momentum_source(grid, kernel, slab_width, &p.x[..n], &forces[..n], form);
        }
        let explicit: Vec<V3> = state
            .iter()
            .map(|s| s.force.reaction(form) + s.fluid_velocity * s.beta)
            .collect();
        let beta: Vec<f64> = state.iter().map(|s| s.beta).collect();
        source::exchange(grid, kernel, slab_width, &p.x[..n], &explicit, &beta)
    }
}

impl Coupler {
    /// How the grains' flux will answer a pressure increment over the next interval
    /// ([`grainlab::twophase::GrainResponse`]: per grain V² Δt/(m + m_a + β Δt) and
    /// V β Δt/(m + m_a + β Δt), spread with the coupling kernel), from the last update's β
    /// and interval. The Patankar form whatever the scheme: it is the mixture projection's
    /// estimate, not the scheme's force.
    pub fn grain_response(
        &self,
        p: &Particles,
        grid: &Grid2,
        kernel: &dyn Kernel,
        slab_width: f64,
    ) -> GrainResponse {
        let n = self.state.len().min(p.len());
        let dt = self.last_interval;
        let mut mobility = Vec::with_capacity(n);
        let mut entrained = Vec::with_capacity(n);
        for (i, s) in self.state[..n].iter().enumerate() {
            let volume = p.volume(i);
            let added = if self.params.virtual_mass {
                virtual_mass::added_mass(volume, self.params.fluid_density)
            } else {
                0.0
            };
            let den = p.m[i] + added + s.beta * dt;
            mobility.push(volume * volume * dt / den);
            entrained.push(volume * s.beta * dt / den);
        }
        let x = &p.x[..n];
        GrainResponse {
            mobility: source::per_volume(grid, kernel, slab_width, x, &mobility),
            entrained: source::per_volume(grid, kernel, slab_width, x, &entrained),
        }
    }
}

/// Checkpoint access (`cfddem run --resume`): the state carried between intervals.
impl Coupler {
    /// Per grain, 17 numbers: the velocity, the drag, pressure and added-mass forces,
    /// Δt_c β/m, β and the fluid velocity at the last update; whether an update was made;
    /// the last interval (s).
    pub fn state(&self) -> (Vec<f64>, bool, f64) {
        let flat = self
            .state
            .iter()
            .flat_map(|s| {
                let f = &s.force;
                let v = [
                    s.velocity,
                    f.drag,
                    f.pressure,
                    f.added_mass,
                    s.fluid_velocity,
                ];
                let mut out = v.iter().flat_map(|a| [a.x, a.y, a.z]).collect::<Vec<_>>();
                out.extend([s.stiffness, s.beta]);
                out
            })
            .collect();
        (flat, self.history, self.last_interval)
    }

    /// Sets the state [`Coupler::state`] returned.
    pub fn set_state(&mut self, flat: &[f64], history: bool, last_interval: f64) {
        let v = |c: &[f64], k: usize| V3::new(c[3 * k], c[3 * k + 1], c[3 * k + 2]);
        self.state = flat
            .chunks_exact(17)
            .map(|c| GrainState {
                velocity: v(c, 0),
                force: FluidForce {
                    drag: v(c, 1),
                    pressure: v(c, 2),
                    added_mass: v(c, 3),
                    ..Default::default()
                },
                fluid_velocity: v(c, 4),
                stiffness: c[15],
                beta: c[16],
                ..Default::default()
            })
            .collect();
        self.history = history;
        self.last_interval = last_interval;
    }
}

/// One coupling interval: [`Coupler::update`] over `steps` DEM steps, then `steps` times a
/// half kick, a DEM step and a half kick. The fluid is not advanced (that is the fluid
/// solver's step, between two calls).
pub fn advance<N: NormalModel, T: TangentialModel, R: RollingModel>(
    system: &mut System<N, T, R>,
    coupler: &mut Coupler,
    fluid: &dyn FluidField,
    steps: u64,
) -> Result<()> {
    let dt = system.dt;
    coupler.update(&system.p, fluid, dt * steps as f64, system.time)?;
    coupler.dem_steps(system, steps)
}

/// Which side of a DEM step a [`Coupler::kick`] is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Half {
    /// Before the DEM step (its first half kick follows).
    Before,
    /// After the DEM step (its second half kick precedes).
    After,
}

impl Coupler {
    /// `steps` DEM steps of `system`, each between two half kicks of the fluid force
    /// ([`Coupler::kick`]), with the force of the last [`Coupler::update`].
    pub fn dem_steps<N: NormalModel, T: TangentialModel, R: RollingModel>(
        &mut self,
        system: &mut System<N, T, R>,
        steps: u64,
    ) -> Result<()> {
        let dt = system.dt;
        if self.scheme.drag_per_step() {
            // The kick before the first step reads the DEM's force: have it computed.
            system.advance(0)?;
        }
        for _ in 0..steps {
            self.kick(&mut system.p, 0.5 * dt, Half::Before, system.time)?;
            system.advance(1)?;
            self.kick(&mut system.p, 0.5 * dt, Half::After, system.time)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grain(beta: f64) -> GrainInput {
        GrainInput {
            mass: 1e-6,
            volume: 4e-10,
            velocity: V3::new(0.01, 0.0, -0.05),
            contact: V3::new(0.0, 0.0, 3e-6),
            acceleration: V3::new(0.0, 0.0, -1.0),
            gravity: V3::new(0.0, 0.0, -9.81),
            fluid: FluidSample {
                velocity: V3::new(0.02, 0.0, 0.01),
                pressure_gradient: V3::new(0.0, 0.0, -9810.0),
                fluid_fraction: 0.7,
                acceleration: V3::new(0.1, 0.0, 0.0),
            },
            beta,
            added_mass: 2e-7,
            dt: 1e-4,
            basset: None,
        }
    }

    #[test]
    fn the_case_file_chooses_law_scheme_and_fluid() {
        let dry = include_str!("../../../cases/collapse_dry_small.toml");
        let e = Coupler::from_case(&Case::from_toml(dry).unwrap())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("fluid.medium"), "{e}");
        let wet = dry.replace("medium = \"none\"", "medium = \"water\"")
            + "\n[coupling]\ndrag = { model = \"beetstra\" }\nscheme = \"explicit\"\n";
        let c = Coupler::from_case(&Case::from_toml(&wet).unwrap()).unwrap();
        assert_eq!((c.law_name(), c.scheme_name()), ("beetstra", "explicit"));
        assert_eq!((c.params.fluid_density, c.params.viscosity), (1000.0, 1e-3));
    }

    #[test]
    fn every_scheme_is_built_by_name() {
        for s in SchemeSpec::registry() {
            assert_eq!(build_scheme(s).name(), s.name());
        }
    }

    #[test]
    fn patankar_velocity_solves_the_implicit_equation() {
        // (m + m_a)(u* − v)/Δt = m g + r − V∇p + β (u_f − u*) + m_a a_f, with u* recovered
        // from the drag the scheme returns.
        let g = grain(3e-3);
        let f = Patankar.force(&g);
        let u_star = g.fluid.velocity - f.drag / g.beta;
        let lhs = (u_star - g.velocity) * ((g.mass + g.added_mass) / g.dt);
        let rhs = g.gravity * g.mass
            + g.contact
            + f.pressure
            + f.drag
            + g.fluid.acceleration * g.added_mass;
        assert!((lhs - rhs).norm() < 1e-12 * rhs.norm(), "{lhs} vs {rhs}");
        // And the force it hands out moves the grain to u* over Δt.
        let next = g.velocity + (g.gravity * g.mass + g.contact + f.total()) * (g.dt / g.mass);
        assert!((next - u_star).norm() < 1e-12 * u_star.norm());
    }

    #[test]
    fn schemes_agree_when_the_step_is_small() {
        // Δt β/m → 0: the implicit correction vanishes.
        let mut g = grain(1e-9);
        g.dt = 1e-9;
        let (a, b) = (Patankar.force(&g), Explicit.force(&g));
        assert!((a.drag - b.drag).norm() < 1e-6 * b.drag.norm());
        assert_eq!(a.pressure, b.pressure);
    }

    #[test]
    fn pressure_force_of_a_fluid_at_rest_is_buoyancy() {
        let g = grain(1.0);
        let fp = g.pressure_force();
        assert!((fp - V3::new(0.0, 0.0, 9810.0 * 4e-10)).norm() < 1e-18);
    }
}
