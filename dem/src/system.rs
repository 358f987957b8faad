//! The DEM time step, as LIGGGHTS' `run` with `fix nve/sphere` does it (velocity Verlet):
//!
//! 1. `initial_integrate`: v ← v + Δt/2 F/m, ω ← ω + Δt/2 T/I, x ← x + Δt v;
//! 2. `neighbors`: rebuild the Verlet list if a grain moved more than skin/2;
//! 3. `pair_forces`: every pair of the list, with its history (in parallel, one slot each);
//!    a pair that separates keeps its history, which a rebuild of the list drops if the
//!    pair is not touching then, as LIGGGHTS 3.8 does (see [`NeighborList::build`]);
//! 4. `gather`: per grain, the sum of its pairs in a fixed order, walls and gravity;
//! 5. `final_integrate`: v ← v + Δt/2 F/m, ω ← ω + Δt/2 T/I, and the NaN guard.
//!
//! Every parallel stage writes only to its own slots, so the result does not depend on the
//! number of threads. While [`System::advance`] steps, the pool's other threads poll for
//! work instead of sleeping between the stages (`ThreadsAwake` below).
use crate::contact::{
    Body, ContactLaw, History, NormalModel, PairForce, RollingModel, TangentialModel, V3,
};
use crate::neighbors::{
    bridged, flatten_histories, min_image, unflatten_histories, with_bridges, NeighborList,
};
use crate::particles::{Particles, INERTIA};
use grainlab::io::Checkpoint;
use grainlab::{Error, Result};
use rayon::prelude::*;

/// A plane wall {x : n·x = offset}, n pointing into the domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Name for messages and outputs.
    pub name: &'static str,
    /// Unit normal into the domain.
    pub normal: V3,
    /// Offset along the normal (m).
    pub offset: f64,
    /// Whether the wall acts (the gate is switched off at t = 0).
    pub active: bool,
}

impl Wall {
    /// The floor z = 0.
    pub fn floor() -> Wall {
        Wall::new("floor", V3::new(0.0, 0.0, 1.0), 0.0)
    }
    /// A wall x = `at` facing +x (the left wall) or −x (right wall, gate).
    pub fn x_plane(name: &'static str, at: f64, facing_plus_x: bool) -> Wall {
        if facing_plus_x {
            Wall::new(name, V3::new(1.0, 0.0, 0.0), at)
        } else {
            Wall::new(name, V3::new(-1.0, 0.0, 0.0), -at)
        }
    }
    fn new(name: &'static str, normal: V3, offset: f64) -> Wall {
        Wall {
            name,
            normal,
            offset,
            active: true,
        }
    }
    /// Signed distance of point x from the wall (m).
    #[inline]
    pub fn distance(&self, x: &V3) -> f64 {
        self.normal.dot(x) - self.offset
    }
}

/// The scene the grains move in.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Period in y (m).
    pub width: f64,
    /// Gravity (m/s²).
    pub gravity: V3,
    /// Plane walls.
    pub walls: Vec<Wall>,
}

/// Counters returned by [`System::advance`].
#[derive(Debug, Clone, Copy, Default)]
pub struct StepInfo {
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list builds during them.
    pub builds: usize,
}

/// A DEM system: grains, scene, contact law, neighbour list, histories.
pub struct System<N, T, R> {
    /// The grains.
    pub p: Particles,
    /// Where they move.
    pub scene: Scene,
    /// How they touch.
    pub law: ContactLaw<N, T, R>,
    /// Time step (s).
    pub dt: f64,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The Verlet list.
    pub nl: NeighborList,
    /// Grain–wall histories, max(1, `walls.len()`) per grain (one slot even without walls,
    /// so that the per-grain chunks line up with the grains).
    wall_hist: Vec<History>,
    /// Grain–wall liquid-bridge flags, laid out as `wall_hist` (cohesive laws only).
    wall_bridge: Vec<bool>,
    /// Scratch: the grains' state packed for the pair kernel, filled at each force stage.
    packed: Vec<Packed>,
    forces_valid: bool,
    /// Blocks of the force sweep: one per thread (None), or this many (tests of the sweep's
    /// independence of its blocks).
    blocks: Option<usize>,
    /// The blocks of the force sweep for the current list.
    plan: SweepPlan,
    /// Reorder the grains in memory ([`NeighborList::cell_order`]) at the first build of
    /// the list this many steps after the last reordering (0: never; `dem.sort_every`).
    /// Neighbours near in memory make the force sweep's reads of them cheap; the grains keep
    /// their numbers ([`Particles::id`]).
    pub sort_every: u64,
    /// The step of the last reordering (0 if none).
    sorted_at: u64,
}

impl<N: NormalModel, T: TangentialModel, R: RollingModel> System<N, T, R> {
    /// A system at time 0.
    pub fn new(p: Particles, scene: Scene, law: ContactLaw<N, T, R>, dt: f64, skin: f64) -> Self {
        // A bridge must stay in the Verlet list until it breaks (the case refuses this).
        assert!(
            !N::COHESIVE || law.normal.rupture_distance() < skin,
            "the bridges' rupture distance must be below the Verlet skin"
        );
        let nw = scene.walls.len();
        let n = p.len();
        System {
            p,
            scene,
            law,
            dt,
            time: 0.0,
            step: 0,
            nl: NeighborList::new(skin),
            wall_hist: vec![History::default(); n * nw.max(1)],
            wall_bridge: vec![false; n * nw.max(1)],
            packed: Vec::new(),
            forces_valid: false,
            blocks: None,
            plan: SweepPlan::default(),
            sort_every: 0,
            sorted_at: 0,
        }
    }

    /// Remove grains (e.g. those above the cut height); histories are rebuilt.
    pub fn retain(&mut self, keep: &[bool]) {
        self.p.retain(keep);
        self.nl = NeighborList::new(self.nl.skin);
        self.plan = SweepPlan::default();
        self.wall_hist = vec![History::default(); self.p.len() * self.scene.walls.len().max(1)];
        self.wall_bridge = vec![false; self.wall_hist.len()];
        self.forces_valid = false;
    }

    /// Switch a wall on or off by name.
    pub fn set_wall(&mut self, name: &str, active: bool) {
        let nw = self.scene.walls.len().max(1);
        for (k, w) in self.scene.walls.iter_mut().enumerate() {
            if w.name == name {
                w.active = active;
                if !active {
                    for h in self.wall_hist.iter_mut().skip(k).step_by(nw) {
                        *h = History::default();
                    }
                    for b in self.wall_bridge.iter_mut().skip(k).step_by(nw) {
                        *b = false;
                    }
                }
            }
        }
    }

    /// Advance `n` steps. Stops with [`Error::NonFinite`] naming the grain if a position or
    /// velocity becomes NaN or infinite.
    pub fn advance(&mut self, n: u64) -> Result<StepInfo> {
        let builds0 = self.nl.builds;
        if !self.forces_valid {
            self.pack();
            self.neighbors(true);
            self.compute_forces(false)?;
            self.forces_valid = true;
        }
        let _awake = ThreadsAwake::new();
        for _ in 0..n {
            let moved = self.initial_integrate();
            self.neighbors(moved);
            self.compute_forces(true)?;
            self.step += 1;
            // t = step · dt exactly (no accumulated round-off), as LIGGGHTS' frames.
            self.time = self.step as f64 * self.dt;
        }
        Ok(StepInfo {
            steps: n,
            builds: self.nl.builds - builds0,
        })
    }

    /// Stage 1: half kick and drift, y wrapped into [0, W); packs each grain for the pair
    /// kernel and returns whether one moved more than skin/2 since the last build of the
    /// list (or is NaN), the test of stage 2.
    fn initial_integrate(&mut self) -> bool {
        let dt = self.dt;
        let w = self.scene.width;
        let nl = &self.nl;
        let p = &mut self.p;
        self.packed.resize(p.len(), Packed::default());
        let moved = (&mut p.x, &mut p.v, &mut p.w, &mut self.packed)
            .into_par_iter()
            .zip((&p.f, &p.t, &p.m, &p.r).into_par_iter())
            .enumerate()
            .with_min_len(512)
            .map(|(i, ((x, v, om, g), (f, t, m, r)))| {
                *v += f * (0.5 * dt / m);
                *om += t * (0.5 * dt / (INERTIA * m * r * r));
                *x += *v * dt;
                x.y = wrap_y(x.y, w);
                *g = Packed::of(x, v, om, *r, *m);
                nl.moved_beyond_half_skin(i, x, w)
            })
            .reduce(|| false, |a, b| a || b);
        moved || !nl.built_for(p.len())
    }

    /// The packed records of [`initial_integrate`](Self::initial_integrate), for a force
    /// computation without a step.
    fn pack(&mut self) {
        let p = &self.p;
        self.packed.resize(p.len(), Packed::default());
        self.packed
            .par_iter_mut()
            .zip((&p.x, &p.v, &p.w, &p.r, &p.m).into_par_iter())
            .with_min_len(1024)
            .for_each(|(g, (x, v, w, r, m))| *g = Packed::of(x, v, w, *r, *m));
    }

    /// Stage 2: rebuild the Verlet list if needed (`rebuild`), the grains reordered first if
    /// that is due ([`System::sort_every`]).
    fn neighbors(&mut self, rebuild: bool) {
        if !rebuild {
            return;
        }
        if self.sort_every > 0 && self.step >= self.sorted_at + self.sort_every {
            self.sort();
        }
        self.nl.build(&self.p.x, &self.p.r, self.scene.width);
    }

    /// Reorder the grains in memory by the cells of the list ([`NeighborList::cell_order`]),
    /// with everything stored per grain and the list renumbered.
    fn sort(&mut self) {
        let order: Vec<usize> = (self.nl.cell_order(&self.p.x, &self.p.r, self.scene.width))
            .into_iter()
            .map(|o| o as usize)
            .collect();
        let mut new_of_old = vec![0u32; order.len()];
        for (k, &o) in order.iter().enumerate() {
            new_of_old[o] = k as u32;
        }
        let nw = self.scene.walls.len().max(1);
        self.wall_hist = chunks_in_order(&self.wall_hist, nw, &order);
        self.wall_bridge = chunks_in_order(&self.wall_bridge, nw, &order);
        self.packed = order.iter().map(|&o| self.packed[o]).collect();
        self.p.permute(&order);
        self.nl.renumber(&new_of_old);
        self.sorted_at = self.step;
    }

    /// Stages 3 to 5: pair forces and the per-grain gather with walls and gravity, then (if
    /// `kick`) the second half kick and its guards, in one sweep over the grains in index
    /// order ([`Block`]), in two parallel phases over the [`SweepPlan`] of the list (made
    /// at its first step after each build): phase 1 computes the pairs that join two blocks
    /// (the plan's list of them, in equal chunks), phase 2 sweeps the blocks, which the plan
    /// balances by cost (pairs in contact weigh most). The guards: a NaN or infinite
    /// position or velocity ([`Error::NonFinite`]), a grain through an active wall
    /// ([`Error::Escaped`]); the lowest such grain is named.
    fn compute_forces(&mut self, kick: bool) -> Result<()> {
        let nw = self.scene.walls.len().max(1);
        let nl = &mut self.nl;
        let p = &mut self.p;
        let blocks = self.blocks.unwrap_or_else(rayon::current_num_threads);
        let min_pairs = if self.blocks.is_some() { 1 } else { 4096 };
        if !self.plan.is_for(nl, blocks) {
            self.plan = SweepPlan::new(nl, p.len(), blocks, min_pairs);
        }
        let plan = &self.plan;
        let bounds = &plan.bounds[..];
        let ctx = SweepContext {
            law: &self.law,
            g: &self.packed,
            width: self.scene.width,
            dt: self.dt,
            walls: &self.scene.walls,
            gravity: self.scene.gravity,
        };
        // Phase 1: the pairs that join two blocks, in chunks of equal length (each chunk
        // takes the slots of the list from the previous chunk's end to its last pair).
        if !plan.cross.is_empty() {
            let mut chunks = Vec::with_capacity(plan.cross_chunks.len() - 1);
            let (mut hist, mut bridge) = (&mut nl.hist[..], &mut nl.bridge[..]);
            let mut forces = &mut nl.forces[..];
            let mut k0 = 0;
            for c in plan.cross_chunks.windows(2) {
                let cross = &plan.cross[c[0]..c[1]];
                // Slots k0..k1 of the list, k1 past the chunk's last pair.
                let k1 = cross.last().map_or(k0, |&k| k as usize + 1);
                let (h, rest) = std::mem::take(&mut hist).split_at_mut(k1 - k0);
                let (b, rest_b) = std::mem::take(&mut bridge).split_at_mut(k1 - k0);
                let (f, rest_f) = std::mem::take(&mut forces).split_at_mut(k1 - k0);
                (hist, bridge, forces) = (rest, rest_b, rest_f);
                chunks.push((k0, cross, h, b, f));
                k0 = k1;
            }
            let pairs = &nl.pairs;
            chunks.into_par_iter().for_each(|(k0, cross, h, b, f)| {
                for &k in cross {
                    let (k, s) = (k as usize, k as usize - k0);
                    f[s] = ctx
                        .pair(&pairs[k], &mut h[s], &mut b[s])
                        .unwrap_or_default();
                }
            });
        }
        // Phase 2: each block's sweep.
        let mut blocks = Vec::with_capacity(bounds.len() - 1);
        let (mut f, mut t) = (&mut p.f[..], &mut p.t[..]);
        let (mut v, mut om) = (&mut p.v[..], &mut p.w[..]);
        let (mut wh, mut wb) = (&mut self.wall_hist[..], &mut self.wall_bridge[..]);
        let (mut hist, mut bridge) = (&mut nl.hist[..], &mut nl.bridge[..]);
        for w in bounds.windows(2) {
            let (n, len) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
            let (bf, rf) = f.split_at_mut(n);
            let (bt, rt) = t.split_at_mut(n);
            let (bv, rv) = v.split_at_mut(n);
            let (bom, rom) = om.split_at_mut(n);
            let (bwh, rwh) = wh.split_at_mut(n * nw);
            let (bwb, rwb) = wb.split_at_mut(n * nw);
            let (bh, rh) = hist.split_at_mut(len);
            let (bb, rb) = bridge.split_at_mut(len);
            (f, t, v, om, wh, wb, hist, bridge) = (rf, rt, rv, rom, rwh, rwb, rh, rb);
            blocks.push(Block {
                g0: w[0].0,
                k0: w[0].1,
                f: bf,
                t: bt,
                v: bv,
                w: bom,
                wall_hist: bwh,
                wall_bridge: bwb,
                hist: bh,
                bridge: bb,
            });
        }
        let list = ListView {
            pairs: &nl.pairs,
            forces: &nl.forces,
            offsets: &nl.offsets,
            incident: &nl.incident,
        };
        let bad = blocks
            .into_par_iter()
            .map(|mut b| b.sweep(&ctx, &list, kick))
            .min()
            .unwrap_or(usize::MAX);
        if bad == usize::MAX {
            return Ok(());
        }
        let location = format!("particle {}", p.id[bad]);
        let time = self.time + self.dt;
        if let Some(wall) = escaped_through(&self.scene.walls, &p.x[bad], p.r[bad]) {
            return Err(Error::Escaped {
                location,
                wall: format!("{} wall", wall.name),
                time,
            });
        }
        Err(Error::NonFinite {
            what: "position or velocity".into(),
            location,
            time,
        })
    }

    /// Elastic energy stored in the normal springs of all contacts (J).
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.p;
        let mut e = 0.0;
        for &[i, j] in &self.nl.pairs {
            let (i, j) = (i as usize, j as usize);
            let mut d = p.x[i] - p.x[j];
            d.y = min_image(d.y, self.scene.width);
            let delta = p.r[i] + p.r[j] - d.norm();
            if delta > 0.0 {
                let reff = p.r[i] * p.r[j] / (p.r[i] + p.r[j]);
                e += self.law.normal.elastic_energy(delta, reff);
            }
        }
        for i in 0..p.len() {
            for w in self.scene.walls.iter().filter(|w| w.active) {
                let delta = p.r[i] - w.distance(&p.x[i]);
                if delta > 0.0 {
                    e += self.law.normal.elastic_energy(delta, p.r[i]);
                }
            }
        }
        e
    }

    /// Largest grain speed (m/s).
    pub fn max_speed(&self) -> f64 {
        self.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }
}

impl<N: NormalModel, T: TangentialModel, R: RollingModel> System<N, T, R> {
    /// Stores everything the next steps depend on in `ck`: the grains with their last forces,
    /// the neighbour list with its histories, the wall histories and which walls act, time,
    /// step and dt.
    pub fn save(&self, ck: &mut Checkpoint) {
        self.p.save(ck, "p_");
        self.nl.save(ck);
        ck.put_f64s("wall_hist", flatten_histories(&self.wall_hist));
        ck.put_u64s("wall_bridges", bridged(&self.wall_bridge));
        let active = self
            .scene
            .walls
            .iter()
            .map(|w| u64::from(w.active))
            .collect();
        ck.put_u64s("walls_active", active);
        ck.put_u64("forces_valid", u64::from(self.forces_valid));
        ck.put_f64("sys_time", self.time);
        ck.put_u64("sys_step", self.step);
        ck.put_f64("sys_dt", self.dt);
        ck.put_u64("sys_sorted_at", self.sorted_at);
    }

    /// The system of `scene` and `law` in the state [`System::save`] stored; refused if the
    /// stored step, wall count or grain count do not fit.
    pub fn restore(ck: &Checkpoint, scene: Scene, law: ContactLaw<N, T, R>) -> Result<Self> {
        let bad = |m: String| Error::Io {
            path: ck.origin().display().to_string(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, m),
        };
        let p = Particles::restore(ck, "p_")?;
        let nw = scene.walls.len();
        let active = ck.u64s("walls_active")?;
        if active.len() != nw {
            return Err(bad(format!(
                "the checkpoint has {} walls, the case {nw}",
                active.len()
            )));
        }
        let mut scene = scene;
        for (w, &a) in scene.walls.iter_mut().zip(active) {
            w.active = a != 0;
        }
        let wall_hist = ck.f64s_of_len("wall_hist", 6 * p.len() * nw.max(1))?;
        let nl = NeighborList::restore(ck)?;
        // A list never built (a run from a loaded packing killed after its first frame) is
        // empty; a built one has an incidence range per grain.
        if nl.builds > 0 && nl.offsets.len() != p.len() + 1 {
            return Err(bad("the neighbour list is not that of the grains".into()));
        }
        Ok(System {
            scene,
            law,
            dt: ck.f64("sys_dt")?,
            time: ck.f64("sys_time")?,
            step: ck.u64("sys_step")?,
            nl,
            wall_bridge: with_bridges(wall_hist.len() / 6, ck, "wall_bridges")?,
            wall_hist: unflatten_histories(wall_hist),
            packed: Vec::new(),
            forces_valid: ck.u64("forces_valid")? != 0,
            blocks: None,
            plan: SweepPlan::default(),
            // Set by the caller, as at the start (the case's `dem.sort_every`).
            sort_every: 0,
            sorted_at: if ck.has("sys_sorted_at") {
                ck.u64("sys_sorted_at")?
            } else {
                0
            },
            p,
        })
    }
}

/// What the pair kernel reads of one grain, in one record.
#[derive(Debug, Clone, Copy, Default)]
struct Packed {
    x: V3,
    r: f64,
    v: V3,
    m: f64,
    w: V3,
}

impl Packed {
    #[inline(always)]
    fn of(x: &V3, v: &V3, w: &V3, r: f64, m: f64) -> Packed {
        Packed {
            x: *x,
            r,
            v: *v,
            m,
            w: *w,
        }
    }

    #[inline(always)]
    fn body(&self) -> Body {
        Body {
            v: self.v,
            w: self.w,
            r: self.r,
            m: self.m,
        }
    }
}

/// The force of one listed pair (i, j): the contact if the grains overlap, else the attraction
/// of its liquid bridge if it has one (`bridge`: the pair's flag, cohesive laws only; see
/// contact::cohesion), else none. `inline(always)`: shared by the sweep and the pairs
/// between blocks.
#[inline(always)]
fn pair_kernel<N: NormalModel, T: TangentialModel, R: RollingModel>(
    law: &ContactLaw<N, T, R>,
    g: &[Packed],
    width: f64,
    dt: f64,
    &[i, j]: &[u32; 2],
    h: &mut History,
    bridge: Option<&mut bool>,
) -> Option<PairForce> {
    let (gi, gj) = (&g[i as usize], &g[j as usize]);
    let mut d = gi.x - gj.x;
    d.y = min_image(d.y, width);
    let rs = gi.r + gj.r;
    let d2 = d.norm_squared();
    if d2 < rs * rs && d2 > 0.0 {
        if let Some(b) = bridge {
            *b = true;
        }
        Some(law.pair(&d, d2.sqrt(), &gi.body(), &gj.body(), h, dt))
    } else {
        // A bridged pair apart: the bridge's attraction. A pair that separated keeps its
        // history (LIGGGHTS 3.8): touching again before the next rebuild of the list, it
        // starts from it. Otherwise it adds nothing (adding its zero force would leave the
        // sums' bits as they are: they are never −0).
        bridge
            .filter(|b| **b)
            .map(|b| law.pair_bridge(&d, d2.sqrt(), gi.r, gj.r, b))
    }
}

/// What every block's sweep reads: the law, the packed grains, the scene.
struct SweepContext<'a, N, T, R> {
    law: &'a ContactLaw<N, T, R>,
    g: &'a [Packed],
    width: f64,
    dt: f64,
    walls: &'a [Wall],
    gravity: V3,
}

impl<N: NormalModel, T: TangentialModel, R: RollingModel> SweepContext<'_, N, T, R> {
    /// The force of listed pair `ij` ([`pair_kernel`]; the bridge flag for cohesive laws).
    #[inline(always)]
    fn pair(&self, ij: &[u32; 2], h: &mut History, bridge: &mut bool) -> Option<PairForce> {
        let b = if N::COHESIVE { Some(bridge) } else { None };
        pair_kernel(self.law, self.g, self.width, self.dt, ij, h, b)
    }
}

/// The parts of the neighbour list every block reads (see [`NeighborList`]).
struct ListView<'a> {
    pairs: &'a [[u32; 2]],
    forces: &'a [PairForce],
    offsets: &'a [u32],
    incident: &'a [u32],
}

/// A contiguous range of grains, `g0..g0 + f.len()`, with the pairs whose i is among them
/// (`k0..k0 + hist.len()` of the list, contiguous because the list is sorted), swept in
/// index order by one thread.
///
/// Grain i's force is the sum, in the list's order, of gravity, its pairs (the pairs (a, i)
/// with a < i first, then its own (i, j)) and the walls: the order of a per-grain gather
/// over the list, so the bits do not depend on the blocks. The sweep starts every grain at
/// gravity and adds the pairs (a, i) of earlier blocks (computed in phase 1), then takes its
/// grains in order: each own pair (i, j) adds to i and, j in the block, to j (a later grain,
/// not completed yet); i is then complete but for the walls.
struct Block<'a> {
    g0: usize,
    k0: usize,
    f: &'a mut [V3],
    t: &'a mut [V3],
    v: &'a mut [V3],
    w: &'a mut [V3],
    wall_hist: &'a mut [History],
    wall_bridge: &'a mut [bool],
    hist: &'a mut [History],
    bridge: &'a mut [bool],
}

impl Block<'_> {
    fn sweep<N: NormalModel, T: TangentialModel, R: RollingModel>(
        &mut self,
        c: &SweepContext<'_, N, T, R>,
        nl: &ListView<'_>,
        kick: bool,
    ) -> usize {
        let mut bad = usize::MAX;
        let (g0, g1) = (self.g0, self.g0 + self.f.len());
        for (li, (f, t)) in self.f.iter_mut().zip(self.t.iter_mut()).enumerate() {
            *f = c.gravity * c.g[g0 + li].m;
            *t = V3::zeros();
        }
        // The pairs (a, i) of earlier blocks: the first of i's incident pairs.
        if g0 > 0 {
            for i in g0..g1 {
                let (f, t) = (&mut self.f[i - g0], &mut self.t[i - g0]);
                for &e in &nl.incident[nl.offsets[i] as usize..nl.offsets[i + 1] as usize] {
                    let k = (e >> 1) as usize;
                    if e & 1 == 0 || nl.pairs[k][0] as usize >= g0 {
                        break;
                    }
                    let pf = &nl.forces[k];
                    *f -= pf.f;
                    *t += pf.tj;
                }
            }
        }
        let pairs = &nl.pairs[self.k0..self.k0 + self.hist.len()];
        let nw = c.walls.len().max(1);
        let mut k = 0;
        for i in g0..g1 {
            let li = i - g0;
            while k < pairs.len() && pairs[k][0] as usize == i {
                let j = pairs[k][1] as usize;
                if j < g1 {
                    if let Some(pf) = c.pair(&pairs[k], &mut self.hist[k], &mut self.bridge[k]) {
                        self.f[li] += pf.f;
                        self.t[li] += pf.ti;
                        self.f[j - g0] -= pf.f;
                        self.t[j - g0] += pf.tj;
                    }
                } else {
                    let pf = &nl.forces[self.k0 + k];
                    self.f[li] += pf.f;
                    self.t[li] += pf.ti;
                }
                k += 1;
            }
            let gi = &c.g[i];
            let body = gi.body();
            let (wh, wb) = (
                &mut self.wall_hist[li * nw..(li + 1) * nw],
                &mut self.wall_bridge[li * nw..(li + 1) * nw],
            );
            let (mut fi, mut ti) = (self.f[li], self.t[li]);
            // Wholly behind an active wall (escaped_through).
            let mut escaped = false;
            for ((wall, h), b) in c.walls.iter().zip(wh.iter_mut()).zip(wb.iter_mut()) {
                let dist = wall.distance(&gi.x);
                escaped |= wall.active && dist < -gi.r;
                if wall.active && dist < gi.r && dist > 0.0 {
                    *b = N::COHESIVE;
                    let (fw, tw) = c.law.wall(&wall.normal, dist, &body, h, c.dt);
                    fi += fw;
                    ti += tw;
                } else {
                    *h = History::default();
                    // Apart but bridged: the springs relax, the bridge pulls.
                    if N::COHESIVE && *b && wall.active && dist > 0.0 {
                        fi += c.law.wall_bridge(&wall.normal, dist, gi.r, b);
                    }
                }
            }
            self.f[li] = fi;
            self.t[li] = ti;
            if kick {
                let (v, om) = (&mut self.v[li], &mut self.w[li]);
                *v += fi * (0.5 * c.dt / gi.m);
                *om += ti * (0.5 * c.dt / (INERTIA * gi.m * gi.r * gi.r));
                // c − c is 0 for a finite c, NaN for an infinite or NaN one (deliberate).
                #[allow(clippy::eq_op)]
                let zero = (*v - *v) + (*om - *om) + (gi.x - gi.x);
                let ok = zero.x == 0.0 && zero.y == 0.0 && zero.z == 0.0 && !escaped;
                if !ok && bad == usize::MAX {
                    bad = i;
                }
            }
        }
        bad
    }
}

/// While alive, the pool's other threads poll for work ([`rayon::yield_now`]) instead of
/// going to sleep when idle: the steps of [`System::advance`].
///
/// A step has three parallel regions (first pass, pairs between blocks, sweep), 0.02–0.3 ms
/// each on a small system. rayon parks an idle thread after a few tens of µs, and waking it
/// took longer than a region on this project's virtual machine: at two threads one step in
/// five swept both blocks on one thread (docs/benchmarks.md, "Two threads after the sweep").
/// The cost: the other threads spin on their cores for the duration of `advance`.
///
/// Not for a caller outside the pool (a test's thread): it would wait for the pool anyway,
/// and the polling threads would take the cores of other tests' threads.
///
/// A thread idle for longer than [`SPIN`] (far more than a step's gaps: the caller is busy
/// elsewhere, e.g. a test thread's own work) naps [`NAP`] between polls, so as not to take a
/// core from other work for long.
struct ThreadsAwake {
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

/// See [`ThreadsAwake`].
const SPIN: std::time::Duration = std::time::Duration::from_millis(1);
/// See [`ThreadsAwake`].
const NAP: std::time::Duration = std::time::Duration::from_micros(50);

impl ThreadsAwake {
    fn new() -> ThreadsAwake {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::time::Instant;
        let done = std::sync::Arc::new(AtomicBool::new(false));
        // Only for a caller inside the pool (cfddem runs its commands in `pool.install`).
        let caller = rayon::current_thread_index();
        if caller.is_some() && rayon::current_num_threads() > 1 {
            let flag = done.clone();
            // Every thread of the pool runs this once; the caller's own copy returns at once
            // (it would otherwise poll until itself set the flag).
            rayon::spawn_broadcast(move |ctx| {
                if Some(ctx.index()) == caller {
                    return;
                }
                let mut idle_since = None;
                while !flag.load(Ordering::Acquire) {
                    if rayon::yield_now() == Some(rayon::Yield::Executed) {
                        idle_since = None;
                    } else if idle_since.get_or_insert_with(Instant::now).elapsed() < SPIN {
                        std::hint::spin_loop();
                    } else {
                        std::thread::sleep(NAP);
                    }
                }
            });
        }
        ThreadsAwake { done }
    }
}

impl Drop for ThreadsAwake {
    fn drop(&mut self) {
        self.done.store(true, std::sync::atomic::Ordering::Release);
    }
}

/// The force sweep's division of the grains into blocks ([`Block`]) and the pairs that join
/// two blocks, made once per build of the list (and number of blocks): they change with
/// the list only.
#[derive(Debug, Default)]
struct SweepPlan {
    /// The version of the list ([`NeighborList::version`]), its length and the number of
    /// blocks asked for.
    made_for: Option<(usize, usize, usize)>,
    /// Block boundaries (first grain, first pair), ending with (n, pairs.len()).
    bounds: Vec<(usize, usize)>,
    /// The pairs (list indices) whose j lies beyond the block of their i, in list order:
    /// phase 1 of [`System::compute_forces`] computes them before the blocks' sweeps.
    cross: Vec<u32>,
    /// Phase 1's chunks of `cross`, as many as blocks and of (nearly) equal length: chunk c
    /// is `cross[cross_chunks[c]..cross_chunks[c + 1]]`.
    cross_chunks: Vec<usize>,
}

/// The cost of a grain's sweep (gravity, walls, kick and guards) and of a pair in contact,
/// in units of a listed pair apart (its distance test), to balance the blocks: the pairs in
/// contact are the sweep's main cost (the contact law).
const GRAIN_COST: u64 = 2;
const CONTACT_COST: u64 = 5;
/// See [`balanced_bounds`].
const FIRST_BLOCK_EXTRA: u64 = 3;

impl SweepPlan {
    /// The plan of `nl` (of `n` grains) in `blocks` blocks (one for fewer than `min_pairs`
    /// pairs), balanced by cost ([`balanced_bounds`]): [`GRAIN_COST`] per grain, 1 per pair
    /// apart and [`CONTACT_COST`] per pair in contact when the list was built
    /// ([`NeighborList::touching`]), each pair counted in the block of its i but for the
    /// pairs between blocks (phase 1's).
    fn new(nl: &NeighborList, n: usize, blocks: usize, min_pairs: usize) -> SweepPlan {
        let pairs = &nl.pairs;
        let blocks_made = if pairs.len() < min_pairs {
            1
        } else {
            blocks.max(1)
        };
        let weight = |k: usize| {
            if nl.touching.get(k) == Some(&true) {
                CONTACT_COST
            } else {
                1
            }
        };
        // Balanced once with every pair in the block of its i, then again without the pairs
        // between those blocks, which phase 1 computes apart, shared among the threads.
        let first = balanced_bounds(pairs, n, blocks_made, weight);
        let apart = cross_pairs(pairs, &first);
        let mut apart_iter = apart.iter().peekable();
        let bounds = balanced_bounds(pairs, n, blocks_made, |k| {
            if apart_iter.next_if(|&&a| a as usize == k).is_some() {
                0
            } else {
                weight(k)
            }
        });
        let cross = cross_pairs(pairs, &bounds);
        let cross_chunks = (0..=blocks_made)
            .map(|c| c * cross.len() / blocks_made)
            .collect();
        SweepPlan {
            made_for: Some((nl.version, pairs.len(), blocks)),
            bounds,
            cross,
            cross_chunks,
        }
    }

    /// Whether this is the plan of the current build of `nl` in `blocks` blocks.
    fn is_for(&self, nl: &NeighborList, blocks: usize) -> bool {
        self.made_for == Some((nl.version, nl.pairs.len(), blocks))
    }
}

/// Block boundaries (first grain, first pair) of `n` grains in `blocks` blocks of equal
/// cost, ending with (n, pairs.len()): [`GRAIN_COST`] per grain and `weight(k)` per pair k
/// (called once per pair, in the list's order), counted in the block of its i. The first
/// block is made longer by [`FIRST_BLOCK_EXTRA`] percent of a block: the calling thread
/// sweeps it, and of the two ways to finish apart, the caller waiting (rayon lets a waiting
/// thread sleep, and waking it took tens of µs here) costs more than the others' threads
/// polling for a few µs ([`ThreadsAwake`]).
fn balanced_bounds(
    pairs: &[[u32; 2]],
    n: usize,
    blocks: usize,
    mut weight: impl FnMut(usize) -> u64,
) -> Vec<(usize, usize)> {
    // Cumulative cost before each grain.
    let mut cost = vec![0u64; n + 1];
    for (k, p) in pairs.iter().enumerate() {
        cost[p[0] as usize + 1] += weight(k);
    }
    for i in 0..n {
        cost[i + 1] += cost[i] + GRAIN_COST;
    }
    let mut bounds = vec![(0, 0)];
    for s in 1..blocks as u64 {
        let target = cost[n] * (100 * s + FIRST_BLOCK_EXTRA) / (100 * blocks as u64);
        let g = cost.partition_point(|&c| c < target).min(n);
        if g > bounds.last().unwrap().0 && g < n {
            let k = pairs.partition_point(|p| (p[0] as usize) < g);
            bounds.push((g, k));
        }
    }
    bounds.push((n, pairs.len()));
    bounds
}

/// The pairs (list indices, in order) whose j lies beyond the block of their i.
fn cross_pairs(pairs: &[[u32; 2]], bounds: &[(usize, usize)]) -> Vec<u32> {
    let mut cross = Vec::new();
    for w in bounds.windows(2) {
        let g1 = w[1].0;
        let block = w[0].1..w[1].1;
        cross.extend(
            block
                .filter(|&k| pairs[k][1] as usize >= g1)
                .map(|k| k as u32),
        );
    }
    cross
}

/// y − W floor(y/W), bit for bit, without the `floor` call for y well inside [0, W) (there
/// floor(y/W) = ±0, and y − W·(±0) = y + 0).
#[inline(always)]
fn wrap_y(y: f64, width: f64) -> f64 {
    if y >= 0.0 && y < 0.99 * width {
        y + 0.0
    } else {
        y - width * (y / width).floor()
    }
}

/// The first active wall whose plane the grain at `x` (radius `r`) lies wholly behind (its
/// centre more than `r` on the far side): a grain the wall's contact did not stop. A grain
/// pressed into a wall overlaps it by a few per cent of its radius, never by its diameter.
fn escaped_through<'a>(walls: &'a [Wall], x: &V3, r: f64) -> Option<&'a Wall> {
    walls.iter().find(|w| w.active && w.distance(x) < -r)
}

/// The chunks of `per` items of `v` (one per grain) taken in `order`.
fn chunks_in_order<T: Copy>(v: &[T], per: usize, order: &[usize]) -> Vec<T> {
    order
        .iter()
        .flat_map(|&o| v[o * per..(o + 1) * per].iter().copied())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::normal::Hertz;
    use crate::contact::rolling::Epsd2;
    use crate::contact::tangential::TangentialHistory;
    use crate::contact::Friction;

    type Law = ContactLaw<Hertz, TangentialHistory, Epsd2>;

    fn law() -> Law {
        let f = Friction { mu: 0.5, mu_r: 0.1 };
        ContactLaw {
            normal: Hertz::new(5e6, 0.3, 0.5),
            tangential: TangentialHistory,
            rolling: Epsd2,
            pair: f,
            wall: f,
        }
    }

    fn scene() -> Scene {
        Scene {
            width: 0.006,
            gravity: V3::new(0.0, 0.0, -9.81),
            walls: vec![Wall::floor(), Wall::x_plane("left", 0.0, true)],
        }
    }

    /// A pile of grains dropped onto the floor, tumbling sideways.
    fn pile() -> System<Hertz, TangentialHistory, Epsd2> {
        let mut rng = grainlab::rng::SplitMix64::new(11);
        let x: Vec<V3> = (0..40)
            .map(|k| {
                let (i, j) = (k % 8, k / 8);
                V3::new(
                    1.1e-3 + 2.05e-3 * i as f64 + 1e-4 * rng.uniform(),
                    0.006 * rng.uniform(),
                    1.05e-3 + 2.05e-3 * j as f64,
                )
            })
            .collect();
        let mut p = Particles::new(x, vec![1e-3; 40], 2500.0);
        p.v.iter_mut().for_each(|v| v.x = -0.2);
        System::new(p, scene(), law(), 2e-5, 2e-4)
    }

    fn bits(s: &System<Hertz, TangentialHistory, Epsd2>) -> Vec<u64> {
        let p = &s.p;
        p.x.iter()
            .chain(&p.v)
            .chain(&p.w)
            .flat_map(|v| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
            .collect()
    }

    /// The sweep over blocks of grains gives the bits of one sweep over all of them, however
    /// many blocks (the pairs between blocks computed apart, then added in the list's order).
    #[test]
    fn the_force_sweep_does_not_depend_on_its_blocks() {
        // Also with the grains reordered every 300 steps (the plan remade for each order).
        for sort_every in [0, 300] {
            let run = |blocks| {
                let mut s = shuffled_pile();
                s.blocks = Some(blocks);
                s.sort_every = sort_every;
                s.advance(2500).unwrap();
                assert!(s.nl.pairs.len() > 40, "a pile in contact");
                (bits(&s), s.p.f.clone())
            };
            let one = run(1);
            for blocks in [2, 3, 7, 40] {
                assert_eq!(run(blocks), one, "{blocks} blocks, sort every {sort_every}");
            }
        }
    }

    /// `pile()` stored in a shuffled order (the grains numbered in it), so that reordering
    /// them by cells moves them all.
    fn shuffled_pile() -> System<Hertz, TangentialHistory, Epsd2> {
        let mut s = pile();
        let mut rng = grainlab::rng::SplitMix64::new(7);
        let mut order: Vec<usize> = (0..s.p.len()).collect();
        for k in (1..order.len()).rev() {
            let j = ((k + 1) as f64 * rng.uniform()) as usize;
            order.swap(k, j.min(k));
        }
        s.p.permute(&order);
        s.p.number_in_order();
        s
    }

    /// Reordering the grains in memory changes only the order of sums (pair forces gathered
    /// per grain, pairs whose grains swap computed the other way round): the pile reordered
    /// every 100 steps follows the unordered one to round-off amplified by the contacts.
    #[test]
    fn a_reordered_pile_takes_the_steps_of_the_unordered_one_to_round_off() {
        let mut a = shuffled_pile();
        let mut b = shuffled_pile();
        b.sort_every = 100;
        a.advance(1000).unwrap();
        b.advance(1000).unwrap();
        let bn = b.p.numbered().expect("the grains were reordered");
        assert!(b.sorted_at > 0);
        let worst = (0..a.p.len())
            .map(|i| (a.p.x[i] - bn.x[i]).norm() / a.p.r[i])
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "the orders differ by {worst:.2e} radii");
    }

    /// The plan's blocks cover the grains in order, balanced by cost (contacts weigh
    /// [`CONTACT_COST`], other pairs 1, grains [`GRAIN_COST`], the first block
    /// [`FIRST_BLOCK_EXTRA`] % more), and its cross pairs are
    /// exactly the pairs whose j lies beyond the block of their i, split in equal chunks.
    #[test]
    fn the_sweep_plan_balances_blocks_by_contacts_and_lists_the_pairs_between_them() {
        // A chain of 100 grains, the pairs (i, i + 1) touching in its first half.
        let mut nl = NeighborList::new(1e-4);
        nl.pairs = (0..99).map(|i| [i, i + 1]).collect();
        nl.touching = (0..99).map(|i| i < 50).collect();
        let plan = SweepPlan::new(&nl, 100, 2, 1);
        // Cost before grain g ≤ 50: (GRAIN_COST + CONTACT_COST) g = 7 g, of 499 in all; the
        // first block's target is 51.5 % of it (FIRST_BLOCK_EXTRA): 256, reached at grain 37.
        // Without the pair (36, 37) between the blocks: 494, target 254, cost[37] = 254.
        assert_eq!(plan.bounds, vec![(0, 0), (37, 37), (100, 99)]);
        assert_eq!(plan.cross, vec![36]);
        let mut s = pile();
        s.advance(1500).unwrap();
        let n = s.p.len();
        for blocks in [1, 2, 3, 7, 40] {
            let plan = SweepPlan::new(&s.nl, n, blocks, 1);
            let pairs = &s.nl.pairs;
            let b = &plan.bounds;
            assert_eq!((b[0], b[b.len() - 1]), ((0, 0), (n, pairs.len())));
            assert!(b.len() - 1 <= blocks && b.windows(2).all(|w| w[0].0 < w[1].0));
            for &(g, k) in b {
                assert_eq!(k, pairs.partition_point(|p| (p[0] as usize) < g));
            }
            let beyond = |k: usize| {
                let i = pairs[k][0] as usize;
                let end = b.iter().find(|(g, _)| *g > i).unwrap().0;
                pairs[k][1] as usize >= end
            };
            let cross: Vec<u32> = (0..pairs.len())
                .filter(|&k| beyond(k))
                .map(|k| k as u32)
                .collect();
            assert_eq!(plan.cross, cross, "{blocks} blocks");
            let c = &plan.cross_chunks;
            assert_eq!((c[0], c[c.len() - 1]), (0, cross.len()));
            assert!(c
                .windows(2)
                .all(|w| w[1] - w[0] <= cross.len().div_ceil(blocks)));
        }
    }

    #[test]
    fn a_restored_system_takes_the_same_steps_bit_for_bit() {
        // Saved before any step (list never built) and after 1500 steps (contacts made, some
        // separated pairs holding their history until the next rebuild); the grains reordered
        // every 400 steps or never (the restored system reorders when the other does).
        for (before, sort_every) in [(0, 0), (1500, 0), (0, 400), (1500, 400)] {
            let mut a = shuffled_pile();
            a.sort_every = sort_every;
            a.advance(before).unwrap();
            let mut ck = Checkpoint::new();
            a.save(&mut ck);
            let mut b = System::restore(&ck, scene(), law()).unwrap();
            b.sort_every = sort_every;
            a.advance(2000).unwrap();
            b.advance(2000).unwrap();
            assert!(a.nl.builds > 1 && !a.nl.pairs.is_empty());
            let what = format!("saved after {before} steps, sort every {sort_every}");
            assert_eq!(bits(&a), bits(&b), "{what}");
            assert_eq!((&a.p.id, a.step), (&b.p.id, b.step), "{what}");
            assert_eq!(a.nl.builds, b.nl.builds);
        }
    }

    /// One grain thrown at the floor at 1 m/s from 1.5 radii above it.
    fn thrown_grain(dt: f64) -> System<Hertz, TangentialHistory, Epsd2> {
        let mut p = Particles::new(vec![V3::new(0.01, 0.003, 1.5e-3)], vec![1e-3], 2500.0);
        p.v[0].z = -1.0;
        System::new(p, scene(), law(), dt, 2e-4)
    }

    /// Regression (issue 12, the stability map of dt): past about 0.7 Rayleigh times grains
    /// stepped through the floor during preparation and the run ended "successfully" with
    /// them below it. Now the step stops, naming the grain and the wall.
    #[test]
    fn a_grain_stepped_through_the_floor_stops_the_run_naming_it() {
        // Contact time of this impact ~1e-4 s: at dt = 2e-5 s it bounces, at 2.5e-3 s the
        // first step takes it 2.5 mm down, wholly below the floor.
        let mut ok = thrown_grain(2e-5);
        ok.advance(500).unwrap();
        assert!(ok.p.x[0].z > 1e-3 && ok.p.v[0].z > 0.0, "it bounced");
        match thrown_grain(2.5e-3).advance(1) {
            Err(Error::Escaped { location, wall, .. }) => {
                assert_eq!(
                    (location.as_str(), wall.as_str()),
                    ("particle 0", "floor wall")
                );
            }
            other => panic!("{other:?}"),
        }
    }

    /// The fast paths of the periodic wraps give the full formulas' bits, signed zeros,
    /// the edges of their ranges and non-finite values included.
    #[test]
    fn fast_wraps_are_the_full_formulas_bit_for_bit() {
        let w = 0.008;
        let mut rng = grainlab::rng::SplitMix64::new(5);
        let mut values = vec![0.0, -0.0, w, -w, 0.49 * w, -0.49 * w, 0.5 * w, -0.5 * w];
        values.extend([0.99 * w, 2.5 * w, -3.7 * w, f64::NAN, f64::INFINITY, 1e-300]);
        for e in [0.49 * w, 0.5 * w, 0.99 * w, w, 1.5 * w] {
            let mut x = e;
            for _ in 0..8 {
                x = x.next_down();
                values.extend([x, -x]);
            }
        }
        values.extend((0..10_000).map(|_| 3.0 * w * (rng.uniform() - 0.5)));
        for v in values {
            let full_dy = v - w * (v / w).round();
            let full_y = v - w * (v / w).floor();
            assert_eq!(min_image(v, w).to_bits(), full_dy.to_bits(), "dy = {v:e}");
            assert_eq!(wrap_y(v, w).to_bits(), full_y.to_bits(), "y = {v:e}");
        }
    }

    #[test]
    fn a_checkpoint_of_other_walls_is_refused() {
        let mut ck = Checkpoint::new();
        pile().save(&mut ck);
        let mut other = scene();
        other.walls.pop();
        assert!(System::restore(&ck, other, law()).is_err());
    }
}
