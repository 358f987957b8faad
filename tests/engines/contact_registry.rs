//! Registry-wide contact tests: every normal × tangential × rolling combination the case file
//! can name (`dem.normal`, `dem.tangential`, `dem.rolling`) is built the way `cfddem` builds
//! it, through [`grainlab_dem::with_law`], and put through the same physics checks. A new
//! sub-model is tested by adding its spec to [`combinations`] (the exhaustive `match`es there
//! do not compile until it is listed), with no new test code.
//!
//! - Restitution: a head-on binary impact and a floor impact rebound with the input e. Both
//!   normal laws give e exactly for the continuous contact (Hooke: the linear spring–dashpot's
//!   analytic solution; Hertz with LIGGGHTS' damping γ_n ∝ (δ_n)^(1/4): an RK4 integration
//!   of the continuous contact with 2·10⁵ steps per contact gives the input e to 1e-7 for e
//!   from 0.1 to 0.99). What
//!   remains is the time integration's error (see [`restitution_bound`]): first order in Δt,
//!   so the test checks it at three time steps.
//! - Newton's third law: relabelling a pair (i ↔ j) gives the opposite force and swaps the
//!   torques, and the pair's torques balance the moment of its force (d × F + τ_i + τ_j = 0),
//!   so linear and angular momentum are conserved, to round-off.
//! - Energy balance: through an oblique, spinning impact the kinetic plus normal elastic
//!   energy never exceeds its initial value and the collision dissipates (the tangential and
//!   rolling springs only store what the contact took, the dashpots and slip only remove
//!   it); with e = 1 and no friction the energy is conserved, to the integrator's accuracy.
use grainlab::case::{Case, NormalSpec, RollingSpec, TangentialSpec};
use grainlab::rng::SplitMix64;
use grainlab_dem::contact::{
    Body, ContactLaw, History, NormalInput, NormalModel, RollingModel, TangentialModel, V3,
};
use grainlab_dem::particles::Particles;
use grainlab_dem::system::{Scene, System, Wall};
use grainlab_dem::{with_law, WithLaw};

/// The shipped test case: its grains (glass beads, E = 5 MPa) are the tests' grains.
const BASE: &str = include_str!("../../cases/test_collapse_tiny.toml");
/// Radius of the test grains (m).
const R: f64 = 1e-3;
/// Hooke stiffness of the tests (N/m): a contact of about the Hertz one's duration.
const HOOKE_STIFFNESS: f64 = 100.0;
/// Rolling friction given to EPSD2 (the model needs μ_r > 0).
const MU_R: f64 = 0.1;

/// One combination of sub-models.
#[derive(Debug, Clone)]
struct Combination {
    normal: NormalSpec,
    tangential: TangentialSpec,
    rolling: RollingSpec,
}

/// Every sub-model of the registry, each family's list guarded by an exhaustive `match`.
fn combinations() -> Vec<Combination> {
    let normals = [
        NormalSpec::Hertz {},
        NormalSpec::Hooke {
            stiffness: HOOKE_STIFFNESS,
            tangential_ratio: None,
        },
    ];
    let tangentials = [TangentialSpec::History {}, TangentialSpec::None {}];
    let rollings = [RollingSpec::Epsd2 {}, RollingSpec::None {}];
    // A new variant fails to compile here: list it above.
    for n in &normals {
        match n {
            NormalSpec::Hertz {} | NormalSpec::Hooke { .. } => {}
        }
    }
    for t in &tangentials {
        match t {
            TangentialSpec::History {} | TangentialSpec::None {} => {}
        }
    }
    for r in &rollings {
        match r {
            RollingSpec::Epsd2 {} | RollingSpec::None {} => {}
        }
    }
    let mut all = Vec::new();
    for normal in &normals {
        for &tangential in &tangentials {
            for &rolling in &rollings {
                all.push(Combination {
                    normal: normal.clone(),
                    tangential,
                    rolling,
                });
            }
        }
    }
    all
}

/// The base case with this combination, restitution `e`, sliding friction `mu` (grain–grain
/// and grain–wall) and [`MU_R`]; a sub-model that is `none` gets a zero coefficient, as the
/// case file requires.
fn case(c: &Combination, e: f64, mu: f64) -> Case {
    with_combination(Case::from_toml(BASE).unwrap(), c, e, mu)
}

/// `case` with this combination (see [`case`]).
fn with_combination(mut case: Case, c: &Combination, e: f64, mu: f64) -> Case {
    case.dem.normal = c.normal.clone();
    case.dem.tangential = Some(c.tangential);
    case.dem.rolling = Some(c.rolling);
    let g = &mut case.grains;
    g.restitution = e;
    g.friction = match c.tangential {
        TangentialSpec::History {} => mu,
        TangentialSpec::None {} => 0.0,
    };
    g.wall_friction = None;
    g.rolling_friction = match c.rolling {
        RollingSpec::Epsd2 {} => MU_R,
        RollingSpec::None {} => 0.0,
    };
    case.validate()
        .unwrap_or_else(|err| panic!("{c:?} refused: {err}"));
    case
}

fn name(c: &Combination) -> String {
    format!("{:?}/{:?}/{:?}", c.normal, c.tangential, c.rolling)
}

fn scene(walls: Vec<Wall>) -> Scene {
    Scene {
        width: 0.01,
        gravity: V3::zeros(),
        walls,
    }
}

/// Two grains (or one above the floor) with these states, density of the case.
fn system<N: NormalModel, T: TangentialModel, R: RollingModel>(
    case: &Case,
    law: ContactLaw<N, T, R>,
    grains: &[(f64, V3, V3, V3)],
    walls: Vec<Wall>,
    dt: f64,
) -> System<N, T, R> {
    let x = grains.iter().map(|g| g.1).collect();
    let r = grains.iter().map(|g| g.0).collect();
    let mut p = Particles::new(x, r, case.grains.density);
    p.v = grains.iter().map(|g| g.2).collect();
    p.w = grains.iter().map(|g| g.3).collect();
    System::new(p, scene(walls), law, dt, 0.2 * R)
}

/// Damping rate Γ = γ_n/m* (1/s), squared normal frequency ω_n² = (∂F_n/∂δ_n)/m* and squared
/// frequency of the stiffest mode ω² = ω_n² + 3.5 k_t/m* (1/s²) of the contact of `law` at
/// overlap `delta` (3.5/m* is the tangential inverse mass of two spheres of equal size,
/// (1 + m* c²/I)/m* with I = 2/5 m r², and of a sphere on a wall).
fn rates<N: NormalModel>(law: &N, delta: f64, reff: f64, meff: f64) -> (f64, f64, f64) {
    let f = |deltan: f64, vn: f64| {
        law.force(&NormalInput {
            deltan,
            vn,
            reff,
            meff,
        })
    };
    let gamma = f(delta, 0.0).fn_ - f(delta, 1.0).fn_;
    let h = 1e-4 * delta;
    let kn = (f(delta + h, 0.0).fn_ - f(delta - h, 0.0).fn_) / (2.0 * h);
    let kt = f(delta, 0.0).kt;
    (gamma / meff, kn / meff, (kn + 3.5 * kt) / meff)
}

/// What an impact measured.
#[derive(Debug, Clone, Copy, Default)]
struct Impact {
    /// Rebound over impact normal speed.
    e: f64,
    /// Contact duration (s).
    duration: f64,
    /// Largest damping rate during the contact (1/s).
    gamma: f64,
    /// Largest squared normal frequency during the contact (1/s²).
    omega2_normal: f64,
    /// Largest squared frequency of the stiffest mode during the contact (1/s²).
    omega2: f64,
    /// Largest relative excess of kinetic + normal elastic energy over its initial value.
    excess: f64,
    /// Relative energy change from before to after the contact, (E_end − E_0)/E_0.
    change: f64,
}

/// An impact at normal speed `v`: head-on pair (each grain at ±v/2, unequal radii, lever
/// arms and masses) or grain on the floor, with `tangential` speed and `spin` (rad/s) if
/// oblique. The gap is (2 + `phase`) steps of travel, so the contact starts at that
/// fraction of a step.
#[derive(Debug, Clone, Copy)]
struct ImpactJob<'a> {
    case: &'a Case,
    wall: bool,
    v: f64,
    tangential: f64,
    spin: f64,
    dt: f64,
    phase: f64,
}

impl WithLaw for ImpactJob<'_> {
    type Output = Impact;
    fn apply<N: NormalModel, T: TangentialModel, Ro: RollingModel>(
        self,
        law: ContactLaw<N, T, Ro>,
    ) -> Impact {
        let (v, dt) = (self.v, self.dt);
        let gap = (2.0 + self.phase) * v * dt;
        let (y, z) = (0.005, 0.01);
        let spin = V3::new(0.0, self.spin, 0.0);
        let (grains, walls) = if self.wall {
            let g = (
                R,
                V3::new(0.01, y, R + gap),
                V3::new(self.tangential, 0.0, -v),
                spin,
            );
            (vec![g], vec![Wall::floor()])
        } else {
            let (r0, r1) = (R, 0.8 * R);
            let x0 = V3::new(0.01, y, z);
            let x1 = V3::new(0.01 + r0 + r1 + gap, y, z);
            let half = V3::new(0.5 * v, 0.0, 0.5 * self.tangential);
            (vec![(r0, x0, half, spin), (r1, x1, -half, -spin)], vec![])
        };
        let mut s = system(self.case, law, &grains, walls, dt);
        let (reff, meff) = if self.wall {
            (R, s.p.m[0])
        } else {
            let (r, m) = (&s.p.r, &s.p.m);
            (r[0] * r[1] / (r[0] + r[1]), m[0] * m[1] / (m[0] + m[1]))
        };
        let overlap = |s: &System<N, T, Ro>| {
            if self.wall {
                s.p.r[0] - s.p.x[0].z
            } else {
                s.p.r[0] + s.p.r[1] - (s.p.x[1] - s.p.x[0]).norm()
            }
        };
        let normal_speed = |s: &System<N, T, Ro>| {
            if self.wall {
                s.p.v[0].z
            } else {
                let n = (s.p.x[1] - s.p.x[0]).normalize();
                (s.p.v[1] - s.p.v[0]).dot(&n)
            }
        };
        let energy = |s: &System<N, T, Ro>| s.p.kinetic_energy() + s.elastic_energy();
        s.advance(0).unwrap();
        let e0 = energy(&s);
        let mut out = Impact::default();
        let mut steps = 0u64;
        for _ in 0..1_000_000 {
            s.advance(1).unwrap();
            let delta = overlap(&s);
            out.excess = out.excess.max((energy(&s) - e0) / e0);
            if delta > 0.0 {
                steps += 1;
                let (g, wn2, w2) = rates(&s.law.normal, delta, reff, meff);
                out.gamma = out.gamma.max(g);
                out.omega2_normal = out.omega2_normal.max(wn2);
                out.omega2 = out.omega2.max(w2);
            } else if steps > 0 {
                break;
            }
        }
        assert!(steps > 0, "no contact");
        out.e = normal_speed(&s) / v;
        out.duration = steps as f64 * dt;
        out.change = (energy(&s) - e0) / e0;
        out
    }
}

/// The integrator's error bound on e at time step Δt: velocity Verlet evaluates the normal
/// dashpot with the half-step velocity (a lag of Δt/2, an impulse error of at most
/// Γ Δt/2 × the velocity change (1 + e) v) and switches it on and off on the step grid
/// (at most Γ Δt/2 × v on entry and × e v on exit), so |e_Δt − e| ≤ (1 + e) Γ Δt, plus the
/// second-order error of the normal spring, (ω_n Δt)².
fn restitution_bound(e: f64, i: &Impact, dt: f64) -> f64 {
    (1.0 + e) * i.gamma * dt + i.omega2_normal * dt * dt
}

/// The contact duration of `job`'s impact, from a run at a short step.
fn duration(case: &Case, job: ImpactJob) -> f64 {
    with_law(case, ImpactJob { dt: 1e-6, ..job }).duration
}

#[test]
fn every_combination_rebounds_with_the_input_restitution_to_first_order_in_dt() {
    for c in combinations() {
        for e in [0.3, 0.5, 0.9, 1.0] {
            let case = case(&c, e, 0.5);
            for wall in [false, true] {
                let job = ImpactJob {
                    case: &case,
                    wall,
                    v: 0.5,
                    tangential: 0.0,
                    spin: 0.0,
                    dt: 0.0,
                    phase: 0.0,
                };
                let tc = duration(&case, job);
                for steps in [250.0, 500.0, 1000.0] {
                    for phase in [0.3, 0.8] {
                        let dt = tc / steps;
                        let i = with_law(&case, ImpactJob { dt, phase, ..job });
                        let bound = restitution_bound(e, &i, dt);
                        assert!(
                            (i.e - e).abs() <= bound,
                            "{}: e = {e}, wall {wall}, dt = tc/{steps}, phase {phase}: rebound {} (bound {bound:.3e})",
                            name(&c),
                            i.e
                        );
                    }
                }
            }
        }
    }
}

/// Relabelling check of [`ContactLaw::pair`] over a sequence of steps of random overlapping
/// pairs (unequal radii, sliding and spinning), each pair computed as (i, j) and as (j, i)
/// with its own history.
struct ThirdLawJob {
    seed: u64,
    density: f64,
}

impl WithLaw for ThirdLawJob {
    type Output = usize;
    fn apply<N: NormalModel, T: TangentialModel, Ro: RollingModel>(
        self,
        law: ContactLaw<N, T, Ro>,
    ) -> usize {
        let mut g = SplitMix64::new(self.seed);
        let mut u = || 2.0 * g.uniform() - 1.0;
        let dt = 1e-6;
        let mut checked = 0;
        for _ in 0..20 {
            let mut body = |r: f64| Body {
                v: V3::new(u(), u(), u()) * 0.3,
                w: V3::new(u(), u(), u()) * 100.0,
                r,
                m: self.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
            };
            let bi = body(R);
            let bj = body(0.7 * R);
            let dir = V3::new(u(), u(), u()).normalize();
            // Overlap 0.1 % to 0.3 % of r_i + r_j, kept positive over the steps below.
            let mut d = dir * (bi.r + bj.r) * (0.998 - 0.001 * u());
            let (mut hij, mut hji) = (History::default(), History::default());
            for _ in 0..50 {
                let dist = d.norm();
                let a = law.pair(&d, dist, &bi, &bj, &mut hij, dt);
                let b = law.pair(&(-d), dist, &bj, &bi, &mut hji, dt);
                let (fs, ts) = (a.f.norm(), a.ti.norm().max(a.tj.norm()));
                let round_off = 8.0 * f64::EPSILON;
                assert!(
                    (a.f + b.f).norm() <= round_off * fs,
                    "force on j {:?} is not minus the force on i {:?}",
                    b.f,
                    a.f
                );
                assert!(
                    (a.ti - b.tj).norm() <= round_off * ts
                        && (a.tj - b.ti).norm() <= round_off * ts,
                    "torques {:?}, {:?} relabelled to {:?}, {:?}",
                    a.ti,
                    a.tj,
                    b.tj,
                    b.ti
                );
                // The moment of the pair's force about the origin, d × F (F on i at x_i,
                // −F on j at x_j = x_i − d), plus the torques on the grains: zero.
                let moment = d.cross(&a.f) + a.ti + a.tj;
                assert!(
                    moment.norm() <= round_off * (dist * fs + ts),
                    "angular momentum not conserved: {moment:?}"
                );
                // The pair slides and rolls round each other at a constant overlap.
                d = (d + (bi.v - bj.v) * dt).normalize() * dist;
                checked += 1;
            }
        }
        checked
    }
}

#[test]
fn every_combination_obeys_newtons_third_law_for_forces_and_torques() {
    for c in combinations() {
        let case = case(&c, 0.5, 0.5);
        let job = ThirdLawJob {
            seed: 7,
            density: case.grains.density,
        };
        assert_eq!(with_law(&case, job), 1000, "{}", name(&c));
    }
}

/// Energy bound of velocity Verlet through a contact: its energy error is second order,
/// at most (ω Δt)² of the energy, with ω the frequency of the stiffest mode.
fn energy_bound(i: &Impact, dt: f64) -> f64 {
    i.omega2 * dt * dt
}

#[test]
fn every_combination_dissipates_and_conserves_energy_when_elastic_and_frictionless() {
    for c in combinations() {
        for wall in [false, true] {
            // Oblique and spinning, damped, sliding and rolling: never more energy than at the
            // start, and less after the contact.
            let case_ = case(&c, 0.5, 0.5);
            let job = ImpactJob {
                case: &case_,
                wall,
                v: 0.5,
                tangential: 0.3,
                spin: 200.0,
                dt: 0.0,
                phase: 0.5,
            };
            let dt = duration(&case_, job) / 500.0;
            let i = with_law(&case_, ImpactJob { dt, ..job });
            let tol = energy_bound(&i, dt);
            assert!(
                i.excess <= tol,
                "{} wall {wall}: kinetic + elastic energy exceeded its initial value by {:.3e} (bound {tol:.3e})",
                name(&c),
                i.excess
            );
            assert!(
                i.change < -tol,
                "{} wall {wall}: the damped collision dissipated {:.3e} of the energy",
                name(&c),
                -i.change
            );
            // e = 1, no friction (nor spin, so no rolling torque): conserved.
            let case_ = case(&c, 1.0, 0.0);
            let job = ImpactJob {
                case: &case_,
                spin: 0.0,
                ..job
            };
            let dt = duration(&case_, job) / 500.0;
            let i = with_law(&case_, ImpactJob { dt, ..job });
            let tol = energy_bound(&i, dt);
            assert!(
                i.excess <= tol && i.change.abs() <= tol,
                "{} wall {wall}: elastic frictionless collision changed the energy by {:.3e} (largest excess {:.3e}, bound {tol:.3e})",
                name(&c),
                i.change,
                i.excess
            );
        }
    }
}

/// The frozen-packing regression pin: the forces and torques on about a hundred grains of a
/// stored packing after one time step, with every combination of the registry, must stay what
/// they were when pinned (to 1e-13 of the largest one; the DEM is deterministic and
/// independent of the thread count, so an unchanged law reproduces them bit for bit). It pins
/// the contact laws and the time step's stages (neighbour list, walls, gather, integration);
/// a deliberate change of the physics re-pins it:
///
/// `cargo test -p grainlab --test engines -- --ignored --exact contact_registry::frozen_packing::repin_forces`
///
/// The packing itself (tests/data/frozen_packing.nc, from the case
/// tests/data/frozen_packing.toml through `cfddem`'s preparation) is an input and need not be
/// regenerated; `frozen_packing::regenerate_packing` (ignored) does it, and then the forces
/// must be re-pinned.
mod frozen_packing {
    use super::*;
    use grainlab::io::{read_packing, write_packing};
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;

    /// NetCDF (HDF5) is not thread-safe: one file operation at a time in this binary.
    static NETCDF: Mutex<()> = Mutex::new(());
    /// Seed of the initial velocities and angular velocities.
    const SEED: u64 = 2024;
    /// Largest initial velocity component (m/s): the grains move by at most 4e-7 m in the
    /// step, far less than the overlaps of the settled packing.
    const V_MAX: f64 = 0.02;
    /// Largest initial angular velocity component (rad/s).
    const W_MAX: f64 = 20.0;
    /// Relative tolerance, of the largest force (torque) of the packing.
    const TOLERANCE: f64 = 1e-13;

    fn data(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(name)
    }

    fn base() -> Case {
        Case::from_file(data("frozen_packing.toml")).unwrap().0
    }

    /// The stored packing's grains with the seeded velocities and angular velocities.
    fn grains(case: &Case) -> Particles {
        let pk = {
            let _nc = NETCDF.lock().unwrap();
            read_packing(&data("frozen_packing.nc")).unwrap()
        };
        let x = (0..pk.len())
            .map(|i| V3::new(pk.x[i], pk.y[i], pk.z[i]))
            .collect();
        let mut p = Particles::new(x, pk.radius.clone(), case.grains.density);
        let mut g = SplitMix64::new(SEED);
        let mut u = || 2.0 * g.uniform() - 1.0;
        for i in 0..p.len() {
            p.v[i] = V3::new(u(), u(), u()) * V_MAX;
            p.w[i] = V3::new(u(), u(), u()) * W_MAX;
        }
        p
    }

    /// One step of the case's system from these grains.
    struct OneStep<'a> {
        case: &'a Case,
        p: Particles,
    }

    /// What one step gave: the law's name, the forces (N) and torques (N m) on the grains.
    type Pinned = (String, Vec<V3>, Vec<V3>);

    impl WithLaw for OneStep<'_> {
        type Output = Pinned;
        fn apply<N: NormalModel, T: TangentialModel, Ro: RollingModel>(
            self,
            law: ContactLaw<N, T, Ro>,
        ) -> Pinned {
            let name = format!(
                "{}/{}/{}",
                law.normal.name(),
                law.tangential.name(),
                law.rolling.name()
            );
            let mut s = grainlab_dem::system(self.case, self.p, law);
            s.advance(1).unwrap();
            (name, s.p.f.clone(), s.p.t.clone())
        }
    }

    /// One step with every combination, the case's e, μ and μ_r.
    fn one_step_each() -> Vec<Pinned> {
        let base = base();
        let p = grains(&base);
        let g = &base.grains;
        combinations()
            .iter()
            .map(|c| {
                let case = with_combination(base.clone(), c, g.restitution, g.friction);
                with_law(
                    &case,
                    OneStep {
                        case: &case,
                        p: p.clone(),
                    },
                )
            })
            .collect()
    }

    fn flat(v: &[V3]) -> Vec<f64> {
        v.iter().flat_map(|a| [a.x, a.y, a.z]).collect()
    }

    #[test]
    fn forces_after_one_step_of_the_frozen_packing_match_the_pin() {
        let now = one_step_each();
        let _nc = NETCDF.lock().unwrap();
        let path = data("frozen_forces.nc");
        let file = netcdf::open(&path).unwrap();
        let laws: Vec<String> = now.iter().map(|p| p.0.clone()).collect();
        match file.attribute("laws").map(|a| a.value()) {
            Some(Ok(netcdf::AttributeValue::Str(s))) => assert_eq!(
                s,
                laws.join(", "),
                "the registry's combinations changed: re-pin (see the module doc)"
            ),
            other => panic!("{}: no attribute laws ({other:?})", path.display()),
        }
        let n = now[0].1.len();
        for (name, unit) in [("force", 1), ("torque", 2)] {
            let var = file.variable(name).unwrap();
            let stored = var.get_values::<f64, _>(..).unwrap();
            assert_eq!(stored.len(), laws.len() * n * 3, "{name}: grains changed");
            for (k, pinned) in now.iter().enumerate() {
                let got = flat(if unit == 1 { &pinned.1 } else { &pinned.2 });
                let want = &stored[k * n * 3..(k + 1) * n * 3];
                // Zero only for the torques of a law without tangential and rolling models,
                // which must then stay exactly zero.
                let scale = want.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
                assert!(scale > 0.0 || name == "torque", "{}: no {name}", pinned.0);
                let worst = got
                    .iter()
                    .zip(want)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0_f64, f64::max);
                assert!(
                    worst <= TOLERANCE * scale,
                    "{}: {name} differs from the pin by {:.3e} of the largest",
                    pinned.0,
                    worst / scale
                );
            }
        }
    }

    /// Re-pin: write tests/data/frozen_forces.nc from the current laws (see the module doc).
    #[test]
    #[ignore]
    fn repin_forces() {
        let now = one_step_each();
        let n = now[0].1.len();
        let _nc = NETCDF.lock().unwrap();
        let path = data("frozen_forces.nc");
        let mut file = netcdf::create(&path).unwrap();
        let laws: Vec<String> = now.iter().map(|p| p.0.clone()).collect();
        let attrs = [
            ("Conventions", "CF-1.10".to_string()),
            (
                "title",
                "grainlab contact regression pin: forces and torques after one step of tests/data/frozen_packing.nc".to_string(),
            ),
            ("laws", laws.join(", ")),
            (
                "history",
                format!(
                    "written by grainlab {} (cargo test -p grainlab --test engines -- --ignored --exact contact_registry::frozen_packing::repin_forces)",
                    grainlab::VERSION
                ),
            ),
        ];
        for (k, v) in attrs {
            file.add_attribute(k, v).unwrap();
        }
        file.add_attribute("velocity_seed", SEED).unwrap();
        file.add_dimension("law", laws.len()).unwrap();
        file.add_dimension("particle", n).unwrap();
        file.add_dimension("component", 3).unwrap();
        for (name, units, long_name, unit) in [
            (
                "force",
                "N",
                "force on the grain after one step (x, y, z)",
                1,
            ),
            (
                "torque",
                "N m",
                "torque on the grain after one step (x, y, z)",
                2,
            ),
        ] {
            let mut var = file
                .add_variable::<f64>(name, &["law", "particle", "component"])
                .unwrap();
            var.put_attribute("units", units).unwrap();
            var.put_attribute("long_name", long_name).unwrap();
            let values: Vec<f64> = now
                .iter()
                .flat_map(|p| flat(if unit == 1 { &p.1 } else { &p.2 }))
                .collect();
            var.put_values(&values, ..).unwrap();
        }
        file.close().unwrap();
    }

    /// Regenerate the packing (then re-pin): `cfddem`'s preparation of
    /// tests/data/frozen_packing.toml, written with the packing writer.
    #[test]
    #[ignore]
    fn regenerate_packing() {
        struct Prepare<'a>(&'a Case);
        impl WithLaw for Prepare<'_> {
            type Output = grainlab::io::Packing;
            fn apply<N: NormalModel, T: TangentialModel, Ro: RollingModel>(
                self,
                law: ContactLaw<N, T, Ro>,
            ) -> Self::Output {
                let p = grainlab_dem::prepare::fill(self.0);
                let mut s = grainlab_dem::system(self.0, p, law);
                grainlab_dem::prepare::prepare(&mut s, self.0).unwrap();
                grainlab_dem::prepare::to_packing(self.0, &s.p)
            }
        }
        let case = base();
        let pk = with_law(&case, Prepare(&case));
        let _nc = NETCDF.lock().unwrap();
        write_packing(&data("frozen_packing.nc"), &pk).unwrap();
    }
}
