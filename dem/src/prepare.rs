//! Column preparation: fill the column behind the gate with the case's size distribution on
//! a jittered loose lattice, let it settle under gravity, cut it at H0, let it settle again,
//! and sort the grains spatially (for memory locality). Deterministic from the seed.
//!
//! Compaction (`dem.prepare.compaction`, [`compaction`]): the first stage settles
//! frictionless (μ = μ_r = 0 between grains and on the walls; dense, interior φ ≈ 0.64) or
//! with the case's friction (loose, interior φ ≈ 0.57 for μ = 0.5, μ_r = 0.1). Without the
//! key, a case with `column.packing` ≥ [`DENSE_PACKING`] settles frictionless and the others
//! with their friction. The second stage
//! (after the cut) has the case's friction, so the column is at rest with its friction on
//! when the gate opens.
//!
//! Load (`dem.prepare.load`, [`Case::prepare_load`]): an immersed case settles by default
//! under its buoyant weight, gravity g (1 − ρ_f/ρ_s) (the fluid is not simulated), so that at
//! t = 0 the contacts carry the load the immersed run gives them; settled dry, the bed would
//! swell elastically when immersed and draw a suction.
use crate::contact::{NormalModel, RollingModel, TangentialModel, V3};
use crate::particles::Particles;
use crate::system::System;
use grainlab::case::{Case, Compaction, PrepareLoad};
use grainlab::io::Packing;
use grainlab::rng::SplitMix64;
use grainlab::Result;

/// `column.packing` from which the first settling stage is frictionless (dense packings).
pub const DENSE_PACKING: f64 = 0.62;

/// The compaction of `case`: `dem.prepare.compaction`, default `frictionless` when
/// `column.packing` ≥ [`DENSE_PACKING`] and `frictional` otherwise.
pub fn compaction(case: &Case) -> Compaction {
    case.dem
        .prepare
        .compaction
        .unwrap_or(if case.column.packing >= DENSE_PACKING {
            Compaction::Frictionless
        } else {
            Compaction::Frictional
        })
}

/// What the preparation did.
#[derive(Debug, Clone)]
pub struct PrepareInfo {
    /// Grains inserted.
    pub inserted: usize,
    /// Grains kept after the cut.
    pub kept: usize,
    /// Solid fraction of the settled column, Σ V / (L0 W H0).
    pub packing: f64,
    /// Solid fraction of the column's interior ([`interior_packing`]).
    pub interior: f64,
    /// Simulated time spent settling (s).
    pub settle_time: f64,
    /// Steps taken.
    pub steps: u64,
}

/// A fingerprint of everything that determines the packing (domain, grains, column, DEM
/// settings, seed, and the fluid density when settled under the buoyant load), to refuse a
/// packing file made for another case. FNV-1a 64 of their debug representation. A dry
/// preparation (no fluid, or `load = "dry"`) has the key the dry case always had.
pub fn case_key(case: &Case) -> String {
    let mut text = format!(
        "{:?}|{:?}|{:?}|{:?}|{}",
        case.domain, case.grains, case.column, case.dem, case.run.seed
    );
    if let (PrepareLoad::Buoyant, Some((rho_f, _))) = (case.prepare_load(), case.fluid.properties())
    {
        text += &format!("|buoyant rho_f = {rho_f:?}");
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The loose initial lattice: enough grains that the settled column overshoots H0.
pub fn fill(case: &Case) -> Particles {
    let mut rng = SplitMix64::new(case.run.seed);
    let size = &case.grains.size;
    let dmax = size.max_diameter();
    let s = 1.05 * dmax;
    let (l0, w) = (case.column.length, case.domain.width);
    let nx = ((l0 / s).floor() as usize).max(1);
    let ny = ((w / s).floor() as usize).max(1);
    let sx = l0 / nx as f64;
    let sy = w / ny as f64;
    let target = (1.15 * case.expected_grains() as f64).ceil() as usize;
    let jitter = 0.02 * dmax;
    let mut x = Vec::with_capacity(target);
    let mut r = Vec::with_capacity(target);
    let mut layer = 0usize;
    'fill: loop {
        for j in 0..ny {
            for i in 0..nx {
                if x.len() == target {
                    break 'fill;
                }
                let mut jit = || jitter * (2.0 * rng.uniform() - 1.0);
                let p = V3::new(
                    (i as f64 + 0.5) * sx + jit(),
                    (j as f64 + 0.5) * sy + jit(),
                    (layer as f64 + 0.5) * s + jit(),
                );
                x.push(p);
                r.push(0.5 * size.sample(rng.uniform()));
            }
        }
        layer += 1;
    }
    Particles::new(x, r, case.grains.density)
}

/// Advance until the kinetic energy per grain is below `rest_threshold` · m̄ g' d̄ (checked
/// every 0.01 s after at least `min_time`) or `settle_time` has elapsed, g' = |gravity| of the
/// scene (the preparation's). Returns the time spent.
fn settle<N: NormalModel, T: TangentialModel, R: RollingModel>(
    sys: &mut System<N, T, R>,
    case: &Case,
    min_time: f64,
) -> Result<f64> {
    let p = &case.dem.prepare;
    let d = case.mean_diameter();
    let m = case.grains.density * case.grains.size.mean_volume();
    let g = -sys.scene.gravity.z;
    // Buoyant preparations also require every grain to be slower than the speed of that
    // kinetic energy, ½ v² = rest_threshold g' d: the mean alone misses one grain still rolling
    // off a perch the cut at H0 left it on (two contacts), which then rolls on in the immersed
    // run. Dry ones keep the mean alone, as before, so that their packings do not change.
    let every_grain = case.prepare_gravity_factor() < 1.0;
    let v_rest = (2.0 * p.rest_threshold * g * d).sqrt();
    let chunk = ((0.01 / sys.dt).round() as u64).max(1);
    let t0 = sys.time;
    loop {
        sys.advance(chunk)?;
        let elapsed = sys.time - t0;
        let ke = sys.p.kinetic_energy() / sys.p.len().max(1) as f64;
        let at_rest =
            ke < p.rest_threshold * m * g * d && (!every_grain || sys.max_speed() < v_rest);
        if (elapsed >= min_time && at_rest) || elapsed >= p.settle_time {
            return Ok(elapsed);
        }
    }
}

/// The two settling stages around the cut at H0, under the scene's gravity. Returns the time
/// spent.
fn settle_and_cut<N: NormalModel, T: TangentialModel, R: RollingModel>(
    sys: &mut System<N, T, R>,
    case: &Case,
) -> Result<f64> {
    let top = sys.p.x.iter().map(|x| x.z).fold(0.0, f64::max);
    let fall = (2.0 * top / -sys.scene.gravity.z).sqrt();
    let frictional = (sys.law.pair, sys.law.wall);
    match compaction(case) {
        Compaction::Frictional => {}
        Compaction::Frictionless => {
            for f in [&mut sys.law.pair, &mut sys.law.wall] {
                f.mu = 0.0;
                f.mu_r = 0.0;
            }
        }
    }
    let settled = settle(sys, case, fall);
    (sys.law.pair, sys.law.wall) = frictional;
    let mut t = settled?;
    let h0 = case.column.height;
    let keep: Vec<bool> = sys.p.x.iter().map(|x| x.z <= h0).collect();
    sys.retain(&keep);
    t += settle(sys, case, 0.05)?;
    Ok(t)
}

/// Fill, settle, cut at H0, settle, sort. The system `sys` must hold the grains of [`fill`]
/// with the gate closed; on return it holds the settled column at rest, time reset to 0.
pub fn prepare<N: NormalModel, T: TangentialModel, R: RollingModel>(
    sys: &mut System<N, T, R>,
    case: &Case,
) -> Result<PrepareInfo> {
    let inserted = sys.p.len();
    let gravity = sys.scene.gravity;
    sys.scene.gravity.z *= case.prepare_gravity_factor();
    let settled = settle_and_cut(sys, case);
    sys.scene.gravity = gravity;
    let t = settled?;
    let h0 = case.column.height;
    // Spatial sort: rows of one diameter in z, then x, then y.
    let d = case.grains.size.max_diameter();
    let mut order: Vec<usize> = (0..sys.p.len()).collect();
    let key = |i: usize| {
        let x = sys.p.x[i];
        (
            (x.z / d).floor() as i64,
            (x.x / d).floor() as i64,
            x.y.to_bits(),
        )
    };
    order.sort_by_key(|&i| key(i));
    sys.p.permute(&order);
    sys.p.number_in_order();
    for (v, w) in sys.p.v.iter_mut().zip(sys.p.w.iter_mut()) {
        *v = V3::zeros();
        *w = V3::zeros();
    }
    let kept = sys.p.len();
    let vol: f64 = (0..kept).map(|i| sys.p.volume(i)).sum();
    let steps = sys.step;
    sys.retain(&vec![true; kept]);
    sys.time = 0.0;
    sys.step = 0;
    Ok(PrepareInfo {
        inserted,
        kept,
        packing: vol / (case.column.length * case.domain.width * h0),
        interior: interior_packing(case, &sys.p),
        settle_time: t,
        steps,
    })
}

/// Solid fraction of the column's interior, away from the walls and the top: Σ V of the
/// grains whose centres lie in 2 d_max < x < L0 − 2 d_max, 2 d_max < z < z_top − 3 d_max (the
/// whole slab width, z_top the highest centre), over that box's volume.
pub fn interior_packing(case: &Case, p: &Particles) -> f64 {
    let d = case.grains.size.max_diameter();
    let top = p.x.iter().map(|x| x.z).fold(0.0, f64::max);
    let (x0, x1) = (2.0 * d, case.column.length - 2.0 * d);
    let (z0, z1) = (2.0 * d, top - 3.0 * d);
    let vol: f64 = (0..p.len())
        .filter(|&i| (x0..x1).contains(&p.x[i].x) && (z0..z1).contains(&p.x[i].z))
        .map(|i| p.volume(i))
        .sum();
    vol / ((x1 - x0) * (z1 - z0) * case.domain.width)
}

/// The packing file content of a prepared system.
pub fn to_packing(case: &Case, p: &Particles) -> Packing {
    Packing {
        x: p.x.iter().map(|x| x.x).collect(),
        y: p.x.iter().map(|x| x.y).collect(),
        z: p.x.iter().map(|x| x.z).collect(),
        radius: p.r.clone(),
        density: case.grains.density,
        width: case.domain.width,
        case_key: case_key(case),
        seed: case.run.seed,
    }
}

/// Grains at rest from a packing file, refused if it was made for another case.
pub fn from_packing(case: &Case, pk: &Packing, path: &str) -> Result<Particles> {
    if pk.case_key != case_key(case) {
        return Err(grainlab::Error::Unsupported(format!(
            "packing {path} was prepared for another case (its domain, grains, column, [dem], seed or preparation load (dry, or buoyant in a fluid of another density) differ); prepare it again with `cfddem prepare`"
        )));
    }
    let x = (0..pk.x.len())
        .map(|i| V3::new(pk.x[i], pk.y[i], pk.z[i]))
        .collect();
    Ok(Particles::new(x, pk.radius.clone(), case.grains.density))
}
