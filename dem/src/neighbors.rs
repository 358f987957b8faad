//! Verlet neighbour list built with linked cells, periodic in y (and, optionally, in x: the
//! shear cell of `cfddem shear`), with contact histories.
//!
//! The list holds every pair (i < j) closer than r_i + r_j + skin, sorted by (i, j). It is
//! rebuilt when some grain has moved more than half the skin since the last build; the
//! histories of pairs present in both lists carry over. For each grain the list also keeps
//! the pairs it belongs to, in a fixed order, so that forces are gathered per grain without
//! atomics: the result does not depend on the number of threads.
use crate::contact::{History, PairForce, V3};
use crate::particles::{flatten, unflatten};
use grainlab::io::Checkpoint;
use grainlab::Result;
use rayon::prelude::*;

/// Periodic wrap of a y-difference into [−W/2, W/2): dy − W round(dy/W).
#[inline]
pub fn min_image(dy: f64, width: f64) -> f64 {
    // For |q| < 1.5 round(q) is ±0 (q·0, so that dy − W·(±0) turns a −0 into +0 as the
    // full formula does) or ±1: the same bits without libm's round, which has no baseline
    // x86-64 instruction (5 % of a collapse's CPU once), and picked by a select, not a
    // branch: in a slab four grains wide roughly a third of the pairs, and many of the cell
    // search's candidates, lie across the period, unpredictably (docs/benchmarks.md,
    // "One core: the pair kernel": no measurable gain, no loss).
    let q = dy / width;
    if q.abs() < 1.5 {
        let rounded = if q.abs() < 0.5 {
            q * 0.0
        } else {
            1.0f64.copysign(q)
        };
        dy - width * rounded
    } else {
        dy - width * q.round()
    }
}

/// The minimum image of a centre difference `d`: y with period `width`, x with `period_x`.
#[inline]
pub fn wrap(d: &mut V3, width: f64, period_x: Option<f64>) {
    d.y = min_image(d.y, width);
    if let Some(l) = period_x {
        d.x = min_image(d.x, l);
    }
}

/// The neighbour list and its per-pair state.
#[derive(Debug, Default)]
pub struct NeighborList {
    /// Pairs (i, j), i < j, sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Contact history of each pair.
    pub hist: Vec<History>,
    /// Whether a liquid bridge joins each pair (cohesive laws: set on contact, cleared past
    /// the rupture distance; all false otherwise).
    pub bridge: Vec<bool>,
    /// Scratch: the force of each pair at the current step.
    pub forces: Vec<PairForce>,
    /// Whether each pair touched when the list was built (all false in a restored list):
    /// the weights of the force sweep's blocks, never of a force.
    pub touching: Vec<bool>,
    /// For grain i, `incident[offsets[i]..offsets[i + 1]]` are 2·k + s for the pairs k it
    /// belongs to, s = 0 if it is the pair's i and 1 if its j.
    pub offsets: Vec<u32>,
    /// See `offsets`.
    pub incident: Vec<u32>,
    /// Positions at the last build.
    x_build: Vec<V3>,
    /// Skin (m).
    pub skin: f64,
    /// Number of builds so far.
    pub builds: usize,
    /// Builds and renumberings so far: a force sweep's plan is made for one.
    pub version: usize,
    /// Period in x (m), if the list is periodic in x too (positions then in [0, L)).
    pub period_x: Option<f64>,
}

impl NeighborList {
    /// Adds this step's pair forces and torques on grain `i` (`forces`) to `f` and `t`, in
    /// the order of its incident pairs: the gather of `cfddem run` and of the shear cell.
    #[inline]
    pub fn add_pair_forces(&self, i: usize, f: &mut V3, t: &mut V3) {
        for &e in &self.incident[self.offsets[i] as usize..self.offsets[i + 1] as usize] {
            let pf = &self.forces[(e >> 1) as usize];
            if e & 1 == 0 {
                *f += pf.f;
                *t += pf.ti;
            } else {
                *f -= pf.f;
                *t += pf.tj;
            }
        }
    }

    /// An empty list with this skin.
    pub fn new(skin: f64) -> NeighborList {
        NeighborList {
            skin,
            ..Default::default()
        }
    }

    /// An empty list with this skin, periodic in x with period `length` as well as in y.
    pub fn periodic_x(skin: f64, length: f64) -> NeighborList {
        NeighborList {
            skin,
            period_x: Some(length),
            ..Default::default()
        }
    }

    /// The minimum image of a centre difference: y always, x if periodic in x.
    #[inline]
    pub fn wrap(&self, d: &mut V3, width: f64) {
        wrap(d, width, self.period_x);
    }

    /// Whether grain `i`, now at `x`, moved more than skin/2 since the last build (or its
    /// position is NaN); the per-grain test of [`NeighborList::needs_rebuild`], for a list
    /// [`built_for`](Self::built_for) the grains.
    #[inline]
    pub fn moved_beyond_half_skin(&self, i: usize, x: &V3, width: f64) -> bool {
        let Some(b) = self.x_build.get(i) else {
            return true;
        };
        let mut d = x - b;
        self.wrap(&mut d, width);
        d.norm_squared().is_nan() || d.norm_squared() > 0.25 * self.skin * self.skin
    }

    /// Whether the list was built for `n` grains.
    pub fn built_for(&self, n: usize) -> bool {
        self.x_build.len() == n
    }

    /// Whether some grain moved more than skin/2 since the last build (or never built).
    pub fn needs_rebuild(&self, x: &[V3], width: f64) -> bool {
        if self.x_build.len() != x.len() {
            return true;
        }
        let lim = 0.25 * self.skin * self.skin;
        x.par_iter().zip(self.x_build.par_iter()).any(|(a, b)| {
            let mut d = a - b;
            self.wrap(&mut d, width);
            // A NaN position also triggers a rebuild; the integrator reports it.
            d.norm_squared().is_nan() || d.norm_squared() > lim
        })
    }

    /// Rebuild from positions `x` and radii `r` in a slab periodic in y of width `width`,
    /// searching the cells of its binning (`bins`).
    pub fn build(&mut self, x: &[V3], r: &[f64], width: f64) {
        let n = x.len();
        let period_x = self.period_x;
        let bins = self.bins(x, r, width);
        let (nx, ny, nz) = (bins.nx, bins.ny, bins.nz);
        let (cells, head, members) = (&bins.cells, &bins.head, &bins.members);
        let ncell = nx * ny * nz;
        let lin = |i: usize, j: usize, k: usize| (k * ny + j) * nx + i;
        // Each cell's grains in increasing index, with their positions and radii beside them
        // (the search reads them contiguously).
        let binned = head[ncell] as usize;
        let member_x: Vec<V3> = members[..binned].iter().map(|&p| x[p as usize]).collect();
        let member_r: Vec<f64> = members[..binned].iter().map(|&p| r[p as usize]).collect();
        // Distinct periodic neighbours of each y-cell (and x-cell, if periodic in x).
        let periodic = |m: usize| -> Vec<Vec<usize>> {
            (0..m)
                .map(|j| {
                    let mut v: Vec<usize> = [m - 1, 0, 1].iter().map(|o| (j + o) % m).collect();
                    v.sort_unstable();
                    v.dedup();
                    v
                })
                .collect()
        };
        let yoff = periodic(ny);
        let xoff: Vec<Vec<usize>> = match period_x {
            Some(_) => periodic(nx),
            None => (0..nx)
                .map(|i| (i.saturating_sub(1)..=(i + 1).min(nx - 1)).collect())
                .collect(),
        };
        let skin = self.skin;
        // The search, by chunks of slots in cell order (one output vector each): each grain
        // against the grains after it in its own cell and those of its cell's forward
        // neighbours (`forward_runs`), so that every pair of candidates is tested once and no
        // cell is searched for the grains beyond an index.
        const CHUNK: usize = 128;
        let parts: Vec<Vec<[u32; 2]>> = (0..binned.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut out = Vec::new();
                let (mut cell, mut runs) = (usize::MAX, Vec::new());
                for sa in c * CHUNK..((c + 1) * CHUNK).min(binned) {
                    let a = members[sa];
                    if cells[a as usize] != Some(cell) {
                        cell = cells[a as usize].unwrap_or_default();
                        let (i, j, k) = (cell % nx, cell / nx % ny, cell / (nx * ny));
                        let kk = k.saturating_sub(1)..=(k + 1).min(nz - 1);
                        let neighbours = kk.flat_map(|kk| {
                            let xs = &xoff[i];
                            yoff[j]
                                .iter()
                                .flat_map(move |&jj| xs.iter().map(move |&ii| lin(ii, jj, kk)))
                        });
                        forward_runs(cell, neighbours, &mut runs);
                    }
                    let (xa, ra) = (member_x[sa], member_r[sa]);
                    // The rest of its own cell, merged with the forward run that follows it.
                    let own_end = match runs.first() {
                        Some(&(lo, hi)) if lo == cell + 1 => hi,
                        _ => cell + 1,
                    };
                    let rest = usize::from(own_end > cell + 1);
                    let slots = std::iter::once(sa + 1..head[own_end] as usize).chain(
                        runs[rest..]
                            .iter()
                            .map(|&(lo, hi)| head[lo] as usize..head[hi] as usize),
                    );
                    for slots in slots {
                        let m = &members[slots.clone()];
                        let (xs, rs) = (&member_x[slots.clone()], &member_r[slots]);
                        for ((&b, xb), rb) in m.iter().zip(xs).zip(rs) {
                            // The bits of the old search's x_i − x_j and r_i + r_j + skin, i < j.
                            let mut d = xa - xb;
                            wrap(&mut d, width, period_x);
                            let rc = ra + rb + skin;
                            // Pushed, then dropped if too far: no branch on it.
                            let within = d.norm_squared() < rc * rc;
                            out.push([a.min(b), a.max(b)]);
                            out.truncate(out.len() - usize::from(!within));
                        }
                    }
                }
                out
            })
            .collect();
        let pairs = sorted_pairs(&parts, n);
        // The two remaining passes over the pairs are independent: on two threads, one
        // carries the histories over while the other builds the incidence lists.
        let ((hist, bridge, touching), (offsets, incident)) = rayon::join(
            || self.carry_over(&pairs, x, r, width),
            || incidence(&pairs, n),
        );
        // Scratch: its old values are never read, so only a longer list writes new slots.
        self.forces.resize(pairs.len(), PairForce::default());
        self.pairs = pairs;
        self.hist = hist;
        self.bridge = bridge;
        self.touching = touching;
        self.offsets = offsets;
        self.incident = incident;
        self.x_build.clear();
        self.x_build.extend_from_slice(x);
        self.builds += 1;
        self.version += 1;
    }
}

/// The grains binned into the cells of the search ([`NeighborList::bins`]).
struct Bins {
    nx: usize,
    ny: usize,
    nz: usize,
    /// Each grain's cell, `(k ny + j) nx + i` for the cell (i, j, k) along (x, y, z); None
    /// for a grain whose position is not finite.
    cells: Vec<Option<usize>>,
    /// Cell c's grains are `members[head[c]..head[c + 1]]`.
    head: Vec<u32>,
    /// The binned grains, by cell and in increasing index within a cell (the unbinned
    /// slots at the end are 0).
    members: Vec<u32>,
}

impl NeighborList {
    /// The grains at `x` with radii `r` binned into cells at least `2 r_max + skin` wide
    /// (whole cells across a period); grains spread far apart (a run blowing up) enlarge
    /// them so that there are never more than max(8 n, 64) cells.
    fn bins(&self, x: &[V3], r: &[f64], width: f64) -> Bins {
        let n = x.len();
        let rmax = r.iter().cloned().fold(0.0, f64::max);
        let cut = 2.0 * rmax + self.skin;
        let finite = |p: &V3| p.x.is_finite() && p.z.is_finite();
        let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in x.iter().filter(|p| finite(p)) {
            x0 = x0.min(p.x);
            x1 = x1.max(p.x);
            z0 = z0.min(p.z);
            z1 = z1.max(p.z);
        }
        if x0 > x1 {
            (x0, x1, z0, z1) = (0.0, 0.0, 0.0, 0.0);
        }
        let period_x = self.period_x;
        if period_x.is_some() {
            x0 = 0.0;
        }
        let (mut nx, ny, nz, cut) = cell_counts(x1 - x0, z1 - z0, width, cut, n);
        let ny = one_cell_if_all_neighbours(ny);
        // Periodic in x: whole cells of at least `cut` across the period.
        let cx = match period_x {
            Some(l) => {
                nx = ((l / cut).floor().max(1.0) as usize).min(nx.max(1));
                nx = one_cell_if_all_neighbours(nx);
                l / nx as f64
            }
            None => cut,
        };
        let cy = width / ny as f64;
        let cell_of = |p: &V3| -> Option<usize> {
            if !finite(p) || !p.y.is_finite() {
                return None;
            }
            let i = match period_x {
                Some(l) => (((p.x - l * (p.x / l).floor()) / cx) as usize).min(nx - 1),
                None => (((p.x - x0) / cut) as usize).min(nx - 1),
            };
            let k = (((p.z - z0) / cut) as usize).min(nz - 1);
            let yy = p.y - width * (p.y / width).floor();
            let j = ((yy / cy) as usize).min(ny - 1);
            Some((k * ny + j) * nx + i)
        };
        // Counting sort of the grains into cells (grain order kept within a cell).
        let ncell = nx * ny * nz;
        let mut head = vec![0u32; ncell + 1];
        let cells: Vec<Option<usize>> = x.par_iter().with_min_len(1024).map(cell_of).collect();
        for c in cells.iter().flatten() {
            head[c + 1] += 1;
        }
        for c in 0..ncell {
            head[c + 1] += head[c];
        }
        let mut fill = head.clone();
        let mut members = vec![0u32; n];
        for (p, c) in cells.iter().enumerate() {
            if let Some(c) = c {
                members[fill[*c] as usize] = p as u32;
                fill[*c] += 1;
            }
        }
        Bins {
            nx,
            ny,
            nz,
            cells,
            head,
            members,
        }
    }

    /// An order of the grains at `x` (radii `r`) that keeps neighbours near in memory: by
    /// the cells of the search (rows along x, then y, then z layers) and, within a cell, as
    /// they are; grains whose position is not finite last. The order of LAMMPS'
    /// `atom_modify sort` (by bins, there half the neighbour cut-off wide).
    pub fn cell_order(&self, x: &[V3], r: &[f64], width: f64) -> Vec<u32> {
        let bins = self.bins(x, r, width);
        let binned = bins.head[bins.head.len() - 1] as usize;
        let mut order = bins.members;
        order.truncate(binned);
        order.extend(
            bins.cells
                .iter()
                .enumerate()
                .filter(|(_, c)| c.is_none())
                .map(|(p, _)| p as u32),
        );
        order
    }

    /// The list of the same grains renumbered, grain `o` becoming `new_of_old[o]` (a
    /// permutation): each pair with its history (reversed if its grains change order,
    /// [`History::reversed`]), bridge and contact flag, re-sorted, the incidence lists
    /// rebuilt and the positions at the last build moved with the grains.
    pub fn renumber(&mut self, new_of_old: &[u32]) {
        let n = new_of_old.len();
        let mut moved: Vec<([u32; 2], u32)> = self
            .pairs
            .iter()
            .enumerate()
            .map(|(k, &[i, j])| {
                let (a, b) = (new_of_old[i as usize], new_of_old[j as usize]);
                ([a.min(b), a.max(b)], k as u32)
            })
            .collect();
        moved.sort_unstable_by_key(|m| m.0);
        let old = |m: &([u32; 2], u32)| m.1 as usize;
        self.hist = moved
            .iter()
            .map(|m| {
                let h = &self.hist[old(m)];
                let swapped = new_of_old[self.pairs[old(m)][0] as usize] != m.0[0];
                if swapped {
                    h.reversed()
                } else {
                    *h
                }
            })
            .collect();
        self.bridge = moved.iter().map(|m| self.bridge[old(m)]).collect();
        self.touching = moved
            .iter()
            .map(|m| self.touching.get(old(m)) == Some(&true))
            .collect();
        self.pairs = moved.into_iter().map(|m| m.0).collect();
        (self.offsets, self.incident) = incidence(&self.pairs, n);
        if self.x_build.len() == n {
            let mut x = vec![V3::zeros(); n];
            for (o, &p) in new_of_old.iter().enumerate() {
                x[p as usize] = self.x_build[o];
            }
            self.x_build = x;
        }
        self.version += 1;
    }
}

impl NeighborList {
    /// The histories and bridge flags of the new list `pairs` (sorted) carried over from the
    /// current one, and which pairs touch, in parallel chunks of pairs (each merging its part
    /// of both sorted lists).
    ///
    /// As LIGGGHTS 3.8 (the Debian `liggghts` 3.8.0 binary, measured in
    /// dem/tests/liggghts_peer.rs and scripts/dem-liggghts-divergence): a pair that separates
    /// keeps its tangential and rolling histories in its slot, and starts from them if it
    /// touches again, until a rebuild finds it apart. A liquid bridge outlives the contact
    /// (cohesive laws). A pair new to the list is taken as apart (it was beyond the skin at
    /// the last build): `touching` only weighs the force sweep's blocks.
    fn carry_over(
        &self,
        pairs: &[[u32; 2]],
        x: &[V3],
        r: &[f64],
        width: f64,
    ) -> (Vec<History>, Vec<bool>, Vec<bool>) {
        const CHUNK: usize = 1024;
        let mut hist = vec![History::default(); pairs.len()];
        let mut bridge = vec![false; pairs.len()];
        let mut touching = vec![false; pairs.len()];
        let old = &self.pairs;
        pairs
            .par_chunks(CHUNK)
            .zip(hist.par_chunks_mut(CHUNK))
            .zip(bridge.par_chunks_mut(CHUNK))
            .zip(touching.par_chunks_mut(CHUNK))
            .for_each(|(((pairs, hist), bridge), touching)| {
                let mut o = old.partition_point(|q| *q < pairs[0]);
                for (k, p) in pairs.iter().enumerate() {
                    while o < old.len() && old[o] < *p {
                        o += 1;
                    }
                    if o < old.len() && old[o] == *p {
                        let (a, c) = (p[0] as usize, p[1] as usize);
                        let mut d = x[a] - x[c];
                        self.wrap(&mut d, width);
                        let rs = r[a] + r[c];
                        if d.norm_squared() < rs * rs {
                            hist[k] = self.hist[o];
                            touching[k] = true;
                        }
                        bridge[k] = self.bridge[o];
                    }
                }
            });
        (hist, bridge, touching)
    }
}

/// The runs of consecutive cells, as half-open ranges (first cell, one past the last), of the
/// `neighbours` of `cell` beyond it in the cells' linear order, sorted (into `runs`). The
/// neighbour relation is symmetric, so each pair of neighbouring cells is searched from one
/// of them only; a run's grains are contiguous in the binning's slots. The neighbours are
/// distinct (each axis' periodic neighbours are).
fn forward_runs(
    cell: usize,
    neighbours: impl Iterator<Item = usize>,
    runs: &mut Vec<(usize, usize)>,
) {
    // At most the 26 other cells of the stencil (on the stack: this runs once per cell).
    let (mut after, mut m) = ([0usize; 27], 0);
    for c in neighbours.filter(|&c| c > cell) {
        after[m] = c;
        m += 1;
    }
    let after = &mut after[..m];
    after.sort_unstable();
    runs.clear();
    for &c in after.iter() {
        match runs.last_mut() {
            Some(run) if run.1 == c => run.1 = c + 1,
            _ => runs.push((c, c + 1)),
        }
    }
}

/// The pairs of the search (each once, as (i, j) with i < j, in any order) sorted by (i, j),
/// by a counting sort on i and a sort of each grain's few j.
fn sorted_pairs(parts: &[Vec<[u32; 2]>], n: usize) -> Vec<[u32; 2]> {
    let mut start = vec![0u32; n + 1];
    for p in parts.iter().flatten() {
        start[p[0] as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut pairs = vec![[0u32; 2]; start[n] as usize];
    for p in parts.iter().flatten() {
        let s = &mut fill[p[0] as usize];
        pairs[*s as usize] = *p;
        *s += 1;
    }
    for w in start.windows(2) {
        pairs[w[0] as usize..w[1] as usize].sort_unstable_by_key(|p| p[1]);
    }
    pairs
}

/// Per-grain incidence lists (CSR, [`NeighborList::offsets`]) of the sorted `pairs` of `n`
/// grains, each grain's pairs in increasing order.
fn incidence(pairs: &[[u32; 2]], n: usize) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; n + 1];
    for p in pairs {
        offsets[p[0] as usize + 1] += 1;
        offsets[p[1] as usize + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut incident = vec![0u32; 2 * pairs.len()];
    for (k, p) in pairs.iter().enumerate() {
        for (s, &g) in p.iter().enumerate() {
            let g = g as usize;
            incident[fill[g] as usize] = 2 * k as u32 + s as u32;
            fill[g] += 1;
        }
    }
    (offsets, incident)
}

/// Contact histories as a flat array (shear x, y, z, roll x, y, z per contact).
pub fn flatten_histories(h: &[History]) -> Vec<f64> {
    h.iter()
        .flat_map(|h| {
            [
                h.shear.x, h.shear.y, h.shear.z, h.roll.x, h.roll.y, h.roll.z,
            ]
        })
        .collect()
}

/// The inverse of [`flatten_histories`].
pub fn unflatten_histories(v: &[f64]) -> Vec<History> {
    v.chunks_exact(6)
        .map(|c| History {
            shear: V3::new(c[0], c[1], c[2]),
            roll: V3::new(c[3], c[4], c[5]),
        })
        .collect()
}

/// The indices of the contacts holding a liquid bridge (a checkpoint entry).
pub fn bridged(b: &[bool]) -> Vec<u64> {
    (0..b.len() as u64).filter(|&k| b[k as usize]).collect()
}

/// The bridge flags of `n` contacts from the checkpoint entry `name` ([`bridged`]); a
/// checkpoint written before bridges existed has none.
pub fn with_bridges(n: usize, ck: &Checkpoint, name: &str) -> Result<Vec<bool>> {
    let mut h = vec![false; n];
    let Ok(list) = ck.u64s(name) else {
        return Ok(h);
    };
    for &k in list {
        let slot = h.get_mut(k as usize).ok_or_else(|| grainlab::Error::Io {
            path: ck.origin().display().to_string(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("checkpoint entry `{name}` names contact {k} of {n}"),
            ),
        })?;
        *slot = true;
    }
    Ok(h)
}

impl NeighborList {
    /// Stores the list in `ck`: its pairs and their histories, the per-grain incidence, the
    /// positions at the last build (which decide the next rebuild, and so when a separated
    /// pair loses its history), skin and build count. The per-pair forces are scratch.
    pub fn save(&self, ck: &mut Checkpoint) {
        let pairs = self.pairs.iter().flat_map(|p| p.map(u64::from)).collect();
        ck.put_u64s("nl_pairs", pairs);
        ck.put_f64s("nl_hist", flatten_histories(&self.hist));
        ck.put_u64s("nl_bridges", bridged(&self.bridge));
        ck.put_u64s(
            "nl_offsets",
            self.offsets.iter().map(|&o| u64::from(o)).collect(),
        );
        ck.put_u64s(
            "nl_incident",
            self.incident.iter().map(|&o| u64::from(o)).collect(),
        );
        ck.put_f64s("nl_x_build", flatten(&self.x_build));
        ck.put_f64("nl_skin", self.skin);
        ck.put_u64("nl_builds", self.builds as u64);
    }

    /// The list [`NeighborList::save`] stored.
    pub fn restore(ck: &Checkpoint) -> Result<NeighborList> {
        let narrow = |name: &str| -> Result<Vec<u32>> {
            ck.u64s(name)?
                .iter()
                .map(|&v| {
                    u32::try_from(v).map_err(|_| grainlab::Error::Io {
                        path: ck.origin().display().to_string(),
                        source: std::io::Error::new(
                            std::io::ErrorKind::InvalidData,
                            format!("checkpoint entry `{name}` holds {v}, beyond u32"),
                        ),
                    })
                })
                .collect()
        };
        let flat = narrow("nl_pairs")?;
        let pairs: Vec<[u32; 2]> = flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let np = pairs.len();
        Ok(NeighborList {
            hist: unflatten_histories(ck.f64s_of_len("nl_hist", 6 * np)?),
            bridge: with_bridges(np, ck, "nl_bridges")?,
            forces: vec![PairForce::default(); np],
            touching: vec![false; np],
            offsets: narrow("nl_offsets")?,
            incident: narrow("nl_incident")?,
            x_build: unflatten(ck.f64s("nl_x_build")?),
            skin: ck.f64("nl_skin")?,
            builds: ck.u64("nl_builds")? as usize,
            version: 0,
            period_x: None,
            pairs,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force list for comparison (periodic in y, and in x with `period_x`).
    fn brute(x: &[V3], r: &[f64], width: f64, skin: f64, period_x: Option<f64>) -> Vec<[u32; 2]> {
        let mut v = Vec::new();
        for a in 0..x.len() {
            for b in a + 1..x.len() {
                let mut d = x[a] - x[b];
                wrap(&mut d, width, period_x);
                let rc = r[a] + r[b] + skin;
                if d.norm_squared() < rc * rc {
                    v.push([a as u32, b as u32]);
                }
            }
        }
        v
    }

    /// `n` grains placed at random in `length` × `width` × 0.02 m, radii 0.9–1.1 mm.
    fn random_grains(
        rng: &mut grainlab::rng::SplitMix64,
        n: usize,
        length: f64,
        width: f64,
    ) -> (Vec<V3>, Vec<f64>) {
        let x = (0..n)
            .map(|_| {
                V3::new(
                    length * rng.uniform(),
                    width * rng.uniform(),
                    0.02 * rng.uniform(),
                )
            })
            .collect();
        let r = (0..n).map(|_| 0.9e-3 + 0.2e-3 * rng.uniform()).collect();
        (x, r)
    }

    #[test]
    fn cell_list_finds_exactly_the_brute_force_pairs_across_the_periodic_boundary() {
        let mut rng = grainlab::rng::SplitMix64::new(3);
        for width in [0.004, 0.0075, 0.02] {
            let n = 400;
            let (x, r) = random_grains(&mut rng, n, 0.03, width);
            let mut nl = NeighborList::new(0.4e-3);
            nl.build(&x, &r, width);
            assert_eq!(
                nl.pairs,
                brute(&x, &r, width, 0.4e-3, None),
                "width {width}"
            );
            assert_eq!(nl.incident.len(), 2 * nl.pairs.len());
        }
    }

    /// Renumbering the grains by their cell order gives the list a fresh build finds for the
    /// grains in that order (pairs, incidence), each pair with its history (reversed where
    /// its grains changed order), bridge and contact flag, and no rebuild due; the order is
    /// a permutation, a grain at NaN last.
    #[test]
    fn a_list_renumbered_in_cell_order_is_the_list_of_the_reordered_grains() {
        let mut rng = grainlab::rng::SplitMix64::new(5);
        let (n, width, skin) = (400, 0.0075, 0.4e-3);
        let (mut x, r) = random_grains(&mut rng, n, 0.03, width);
        x[17] = V3::new(f64::NAN, 0.0, 0.0);
        let mut nl = NeighborList::new(skin);
        nl.build(&x, &r, width);
        for (k, h) in nl.hist.iter_mut().enumerate() {
            h.shear = V3::new(k as f64, 1.0, 0.0);
            h.roll = V3::new(0.0, k as f64, -1.0);
        }
        nl.bridge = (0..nl.pairs.len()).map(|k| k % 3 == 0).collect();
        nl.touching = (0..nl.pairs.len()).map(|k| k % 2 == 0).collect();
        let old = (nl.pairs.clone(), nl.hist.clone());
        let order = nl.cell_order(&x, &r, width);
        assert_eq!(order[n - 1], 17);
        let mut new_of_old = vec![u32::MAX; n];
        for (k, &o) in order.iter().enumerate() {
            assert_eq!(new_of_old[o as usize], u32::MAX, "grain {o} twice");
            new_of_old[o as usize] = k as u32;
        }
        assert!(order.iter().enumerate().any(|(k, &o)| o as usize != k));
        nl.renumber(&new_of_old);
        let xs: Vec<V3> = order.iter().map(|&o| x[o as usize]).collect();
        let rs: Vec<f64> = order.iter().map(|&o| r[o as usize]).collect();
        let mut fresh = NeighborList::new(skin);
        fresh.build(&xs, &rs, width);
        assert_eq!(nl.pairs, fresh.pairs);
        assert_eq!(
            (&nl.offsets, &nl.incident),
            (&fresh.offsets, &fresh.incident)
        );
        for (k, &[a, b]) in nl.pairs.iter().enumerate() {
            let (i, j) = (order[a as usize], order[b as usize]);
            let was = old.0.binary_search(&[i.min(j), i.max(j)]).unwrap();
            let h = old.1[was];
            let expect = if i < j { h } else { h.reversed() };
            assert_eq!(
                (nl.hist[k].shear, nl.hist[k].roll),
                (expect.shear, expect.roll)
            );
            assert_eq!(nl.bridge[k], was % 3 == 0);
            assert_eq!(nl.touching[k], was % 2 == 0);
        }
        assert!((0..n - 1).all(|i| !nl.moved_beyond_half_skin(i, &xs[i], width)));
    }

    /// The same, periodic in x too (the shear cell): periods of 1, 2, 3 (one cell each: the
    /// stencil covers the period), 4 and 11 cells of the cut, 2.6 mm.
    #[test]
    fn cell_list_finds_exactly_the_brute_force_pairs_periodic_in_x() {
        let mut rng = grainlab::rng::SplitMix64::new(4);
        for (length, width) in [
            (0.003, 0.0075),
            (0.006, 0.011),
            (0.009, 0.004),
            (0.011, 0.02),
            (0.029, 0.011),
        ] {
            let n = 300;
            let (x, r) = random_grains(&mut rng, n, length, width);
            let mut nl = NeighborList::periodic_x(0.4e-3, length);
            nl.build(&x, &r, width);
            let expected = brute(&x, &r, width, 0.4e-3, Some(length));
            assert_eq!(nl.pairs, expected, "length {length}, width {width}");
        }
    }
}

/// The cell count along a period of `m` cells: 1 if m ≤ 3, where the stencil (a cell and
/// its two periodic neighbours) covers the whole period anyway. The same candidates then lie
/// in one cell instead of three, so in fewer, longer runs of slots (the slabs 4 and 5 grains
/// wide have 3 cells across; the list is the same, docs/benchmarks.md, "One core: the
/// neighbour build (dsort)").
fn one_cell_if_all_neighbours(m: usize) -> usize {
    if m <= 3 {
        1
    } else {
        m
    }
}

/// Linked-cell counts (nx, ny, nz) and cell size for spans `sx`, `sz` (m), slab `width` and
/// `n` grains: cells at least `cut` wide, enlarged until there are at most max(8 n, 64),
/// each count in [1, 2^20]. Grains beyond the last cell are clamped into it, which keeps
/// every pair closer than the cell size in the same or adjacent cells.
fn cell_counts(sx: f64, sz: f64, width: f64, cut: f64, n: usize) -> (usize, usize, usize, f64) {
    let cap = (8 * n).max(64) as f64;
    let count = |span: f64, c: f64| {
        let k = (span / c).floor() + 1.0;
        if k.is_nan() {
            1.0
        } else {
            k.clamp(1.0, (1u64 << 20) as f64)
        }
    };
    let mut cut = cut;
    let total = |c: f64| count(sx, c) * count(sz, c) * (width / c).floor().max(1.0);
    while total(cut) > cap && cut < f64::MAX / 4.0 {
        cut *= 2.0;
    }
    let ny = ((width / cut).floor().max(1.0) as usize).min(cap as usize);
    let nx = (count(sx, cut) as usize).min((cap as usize / ny).max(1));
    let nz = (count(sz, cut) as usize).min((cap as usize / (nx * ny)).max(1));
    (nx, ny, nz, cut)
}

#[cfg(test)]
mod cell_count_tests {
    use super::*;

    #[test]
    fn grains_kilometres_apart_do_not_allocate_a_huge_grid() {
        let (nx, ny, nz, _) = cell_counts(3e3, 2e3, 0.01, 2.4e-3, 3);
        assert!(nx * ny * nz <= 64, "{nx} {ny} {nz}");
        let (nx, ny, nz, _) = cell_counts(1e308, f64::INFINITY, 0.01, 2.4e-3, 3);
        assert!(nx * ny * nz <= 64 && nx >= 1 && nz >= 1, "{nx} {ny} {nz}");
    }

    #[test]
    fn a_normal_packing_keeps_the_contact_cut() {
        let (nx, ny, nz, cut) = cell_counts(0.1, 0.05, 0.006, 2.4e-3, 700);
        assert_eq!(cut, 2.4e-3);
        assert_eq!((nx, ny, nz), (42, 2, 21));
    }
}
