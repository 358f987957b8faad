//! Contact laws, composed of independent sub-models as in LIGGGHTS / LAMMPS GRANULAR:
//! a normal law (which also sets the tangential stiffness and damping), a tangential law and
//! a rolling-resistance law. A [`ContactLaw`] is generic over the three so that the pair
//! loop is monomorphised; [`crate::with_law`] builds the case's combination, one `match` per
//! family over the case-file specs (`dem.normal`, `dem.tangential`, `dem.rolling`).
//!
//! Conventions (those of LIGGGHTS' `surface_model_default.h`): for a pair (i, j),
//! d = x_i − x_j, n = d/|d| points from j to i, δ_n = r_i + r_j − |d| is the overlap,
//! v_n = (v_i − v_j)·n (negative while approaching), and the relative tangential velocity at
//! the contact is v_tr = v_t + n × (c_i ω_i + c_j ω_j) with the lever arms c = r − δ_n/2.
//! For a wall, j is the wall (at rest, infinite mass and radius).
use nalgebra::Vector3;

pub mod cohesion;
pub mod normal;
pub mod rolling;
pub mod tangential;

/// A 3-vector of f64.
pub type V3 = Vector3<f64>;

/// What the normal law needs to know about one contact.
#[derive(Debug, Clone, Copy)]
pub struct NormalInput {
    /// Overlap δ_n > 0 (m).
    pub deltan: f64,
    /// Normal relative velocity v_n (m/s), negative while approaching.
    pub vn: f64,
    /// Effective radius R* (m); the grain's radius against a wall.
    pub reff: f64,
    /// Effective mass m* (kg); the grain's mass against a wall.
    pub meff: f64,
}

/// Output of the normal law.
#[derive(Debug, Clone, Copy)]
pub struct NormalOutput {
    /// Signed normal force magnitude F_n along n (N); may turn slightly negative (attractive)
    /// at the end of a damped contact, as in LIGGGHTS with `limitForce off`.
    pub fn_: f64,
    /// Tangential stiffness k_t (N/m) for the tangential and rolling laws.
    pub kt: f64,
    /// Tangential damping γ_t (kg/s).
    pub gammat: f64,
}

/// A normal contact law.
pub trait NormalModel: Send + Sync {
    /// Normal force and the tangential coefficients at this overlap.
    fn force(&self, c: &NormalInput) -> NormalOutput;
    /// Elastic energy stored at overlap δ_n with effective radius R* (J).
    fn elastic_energy(&self, deltan: f64, reff: f64) -> f64;
    /// Name, as written in output attributes.
    fn name(&self) -> &'static str;
    /// Whether the law has a cohesion sub-model ([`cohesion::Cohesive`]): only then does the
    /// pair loop evaluate bridges between grains apart.
    const COHESIVE: bool = false;
    /// Attraction (N) of a liquid bridge at separation `s` (m), Derjaguin radius `rd` (m);
    /// none without cohesion ([`cohesion::CohesionModel::force`]).
    #[inline]
    fn bridge_force(&self, _s: f64, _rd: f64) -> f64 {
        0.0
    }
    /// Separation (m) at which a bridge breaks; 0 without cohesion.
    #[inline]
    fn rupture_distance(&self) -> f64 {
        0.0
    }
    /// The cohesion sub-model's name, if there is one.
    fn cohesion_name(&self) -> Option<&'static str> {
        None
    }
}

/// A tangential contact law with a history (the tangential spring elongation).
pub trait TangentialModel: Send + Sync {
    /// Update the history `shear` and return the tangential force on i (N).
    fn force(&self, shear: &mut V3, vtr: &V3, n: &V3, nf: &NormalOutput, mu: f64, dt: f64) -> V3;
    /// Name.
    fn name(&self) -> &'static str;
}

/// A rolling-resistance law.
pub trait RollingModel: Send + Sync {
    /// Update the history `hist` and return the rolling torque r (N m); i receives −r and
    /// j receives +r.
    #[allow(clippy::too_many_arguments)]
    fn torque(
        &self,
        hist: &mut V3,
        wr: &V3,
        n: &V3,
        nf: &NormalOutput,
        reff: f64,
        mu_r: f64,
        dt: f64,
    ) -> V3;
    /// Name.
    fn name(&self) -> &'static str;
}

/// Friction coefficients of one kind of contact (grain–grain or grain–wall).
#[derive(Debug, Clone, Copy)]
pub struct Friction {
    /// Sliding friction μ.
    pub mu: f64,
    /// Rolling friction μ_r.
    pub mu_r: f64,
}

/// History carried by a contact between steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct History {
    /// Tangential spring elongation (m).
    pub shear: V3,
    /// Rolling spring torque (N m).
    pub roll: V3,
}

impl History {
    /// The history of the pair (j, i) whose pair (i, j) has this one: both springs reversed.
    /// d, n, v_n's factors, v_tr and ω_i − ω_j all change sign with the pair's order, so
    /// the elongation of [`TangentialModel::force`] and the torque of
    /// [`RollingModel::torque`] do (i receives −r, j receives +r), and the forces of the
    /// pair taken as (j, i) are those of (i, j) with i and j exchanged, to round-off.
    #[inline]
    pub fn reversed(&self) -> History {
        History {
            shear: -self.shear,
            roll: -self.roll,
        }
    }
}

/// Forces and torques of one pair contact.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairForce {
    /// Force on i (j receives the opposite) (N).
    pub f: V3,
    /// Torque on i (N m).
    pub ti: V3,
    /// Torque on j (N m).
    pub tj: V3,
}

/// Kinematic state of one grain, as the contact needs it.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    /// Velocity (m/s).
    pub v: V3,
    /// Angular velocity (rad/s).
    pub w: V3,
    /// Radius (m).
    pub r: f64,
    /// Mass (kg).
    pub m: f64,
}

/// A complete contact law: normal + tangential + rolling sub-models.
#[derive(Debug, Clone)]
pub struct ContactLaw<N, T, R> {
    /// Normal sub-model.
    pub normal: N,
    /// Tangential sub-model.
    pub tangential: T,
    /// Rolling sub-model.
    pub rolling: R,
    /// Grain–grain friction.
    pub pair: Friction,
    /// Grain–wall friction.
    pub wall: Friction,
}

impl<N: NormalModel, T: TangentialModel, R: RollingModel> ContactLaw<N, T, R> {
    /// The sub-models' names, e.g. `normal hertz, tangential history, rolling epsd2` (the run
    /// file's `contact_law` attribute and `cfddem check`'s line).
    pub fn describe(&self) -> String {
        let mut s = format!(
            "normal {}, tangential {}, rolling {}",
            self.normal.name(),
            self.tangential.name(),
            self.rolling.name()
        );
        if let Some(c) = self.normal.cohesion_name() {
            s += &format!(", cohesion {c}");
        }
        s
    }

    /// Contact between grains i and j with d = x_i − x_j (already the periodic image) and
    /// |d| = `dist` < r_i + r_j. Updates the history.
    ///
    /// `inline(always)`: with the cohesive branch beside it in the pair kernel, LLVM stopped
    /// inlining it (a separate symbol with 31 % of the samples in `perf`; docs/benchmarks.md,
    /// "After the issue-15 merges").
    #[inline(always)]
    pub fn pair(
        &self,
        d: &V3,
        dist: f64,
        bi: &Body,
        bj: &Body,
        h: &mut History,
        dt: f64,
    ) -> PairForce {
        let rinv = 1.0 / dist;
        let n = d * rinv;
        let deltan = bi.r + bj.r - dist;
        let vr = bi.v - bj.v;
        let vn = vr.dot(&n);
        let vt = vr - n * vn;
        let ci = bi.r - 0.5 * deltan;
        let cj = bj.r - 0.5 * deltan;
        let vtr = vt + n.cross(&(bi.w * ci + bj.w * cj));
        let reff = bi.r * bj.r / (bi.r + bj.r);
        let meff = bi.m * bj.m / (bi.m + bj.m);
        let nf = self.normal.force(&NormalInput {
            deltan,
            vn,
            reff,
            meff,
        });
        let ft = self
            .tangential
            .force(&mut h.shear, &vtr, &n, &nf, self.pair.mu, dt);
        let wr = bi.w - bj.w;
        let rt = self
            .rolling
            .torque(&mut h.roll, &wr, &n, &nf, reff, self.pair.mu_r, dt);
        let tor = n.cross(&ft);
        let mut fn_ = nf.fn_;
        if N::COHESIVE {
            // the bridge of a contact (the caller marks it formed)
            fn_ -= self.normal.bridge_force(0.0, 2.0 * reff);
        }
        PairForce {
            f: n * fn_ + ft,
            ti: -tor * ci - rt,
            tj: -tor * cj + rt,
        }
    }

    /// The bridge of grains i and j apart (`dist` ≥ r_i + r_j, d = x_i − x_j) that formed
    /// (`*bridge` true, set when they touched): its attraction, or nothing and `*bridge`
    /// false past the rupture distance. Central: no torque.
    #[inline]
    pub fn pair_bridge(&self, d: &V3, dist: f64, ri: f64, rj: f64, bridge: &mut bool) -> PairForce {
        let s = dist - ri - rj;
        if s > self.normal.rupture_distance() {
            *bridge = false;
            return PairForce::default();
        }
        let fc = self.normal.bridge_force(s, 2.0 * ri * rj / (ri + rj));
        PairForce {
            f: d * (-fc / dist),
            ..PairForce::default()
        }
    }

    /// The bridge of a grain of radius `r` at distance `dist` ≥ r from a wall of normal `n`
    /// that formed: the force on the grain ([`ContactLaw::pair_bridge`] with the Derjaguin
    /// radius 2 r of a sphere and a plane).
    #[inline]
    pub fn wall_bridge(&self, n: &V3, dist: f64, r: f64, bridge: &mut bool) -> V3 {
        let s = dist - r;
        if s > self.normal.rupture_distance() {
            *bridge = false;
            return V3::zeros();
        }
        -n * self.normal.bridge_force(s, 2.0 * r)
    }

    /// Contact between a grain and a plane wall at distance `dist` < r along the unit normal
    /// `n` (pointing from the wall into the domain). Returns (force, torque) on the grain.
    #[inline]
    pub fn wall(&self, n: &V3, dist: f64, b: &Body, h: &mut History, dt: f64) -> (V3, V3) {
        let deltan = b.r - dist;
        let vn = b.v.dot(n);
        let vt = b.v - n * vn;
        let c = b.r - 0.5 * deltan;
        let vtr = vt + n.cross(&(b.w * c));
        let nf = self.normal.force(&NormalInput {
            deltan,
            vn,
            reff: b.r,
            meff: b.m,
        });
        let ft = self
            .tangential
            .force(&mut h.shear, &vtr, n, &nf, self.wall.mu, dt);
        // LIGGGHTS' wall rolling uses the wall-contact relative rotation c ω / |d|.
        let wr = b.w * (c / dist);
        let rt = self
            .rolling
            .torque(&mut h.roll, &wr, n, &nf, b.r, self.wall.mu_r, dt);
        let mut fn_ = nf.fn_;
        if N::COHESIVE {
            fn_ -= self.normal.bridge_force(0.0, 2.0 * b.r);
        }
        (n * fn_ + ft, -n.cross(&ft) * c - rt)
    }
}

#[cfg(test)]
mod tests {
    use super::cohesion::{Cohesive, Willett2000};
    use super::normal::{Hertz, Hooke};
    use super::rolling::{Epsd2, NoRolling};
    use super::tangential::{NoTangential, TangentialHistory};
    use super::*;

    /// Over 200 steps of a sliding, rolling, sticking-then-slipping contact, the pair taken
    /// as (j, i) with [`History::reversed`] gives the forces of (i, j) with i and j
    /// exchanged, and keeps the reversed history: what `NeighborList::renumber` relies on
    /// when reordering swaps a pair's grains.
    fn mirrors<N: NormalModel, T: TangentialModel, R: RollingModel>(law: ContactLaw<N, T, R>) {
        let bi = Body {
            v: V3::new(0.3, -0.1, 0.05),
            w: V3::new(20.0, -5.0, 40.0),
            r: 1e-3,
            m: 1.1e-5,
        };
        let bj = Body {
            v: V3::new(-0.2, 0.15, -0.02),
            w: V3::new(-30.0, 10.0, 2.0),
            r: 0.8e-3,
            m: 5.6e-6,
        };
        let (mut h, mut g) = (History::default(), History::default());
        let dt = 2e-7;
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            // The centres approach and the line of centres turns as the grains slide.
            let a = 0.3 + 0.002 * k as f64;
            let dist = 1.78e-3 - 2e-7 * (k as f64).min(80.0);
            let d = V3::new(a.cos(), 0.2, a.sin()).normalize() * dist;
            let f = law.pair(&d, dist, &bi, &bj, &mut h, dt);
            let m = law.pair(&-d, dist, &bj, &bi, &mut g, dt);
            let scale = f.f.norm() + 1e-30;
            let tscale = f.ti.norm() + f.tj.norm() + 1e-30;
            worst = worst
                .max((f.f + m.f).norm() / scale)
                .max((f.ti - m.tj).norm() / tscale)
                .max((f.tj - m.ti).norm() / tscale);
            let hr = h.reversed();
            let hs = h.shear.norm() + h.roll.norm() + 1e-30;
            worst = worst.max(((hr.shear - g.shear).norm() + (hr.roll - g.roll).norm()) / hs);
        }
        assert!(
            worst < 1e-12,
            "{}: mirror off by {worst:.2e}",
            law.describe()
        );
    }

    #[test]
    fn a_pair_in_the_other_order_with_its_history_reversed_is_its_mirror() {
        let f = Friction { mu: 0.4, mu_r: 0.1 };
        let law = |normal| ContactLaw {
            normal,
            tangential: TangentialHistory,
            rolling: Epsd2,
            pair: f,
            wall: f,
        };
        mirrors(law(Hertz::new(5e6, 0.3, 0.5)));
        mirrors(ContactLaw {
            normal: Hooke::new(2e3, 2.0 / 7.0, 0.6),
            tangential: NoTangential,
            rolling: NoRolling,
            pair: f,
            wall: f,
        });
        mirrors(ContactLaw {
            normal: Cohesive {
                normal: Hertz::new(5e6, 0.3, 0.5),
                cohesion: Willett2000::new(0.072, 0.0, 1e-12),
            },
            tangential: TangentialHistory,
            rolling: NoRolling,
            pair: f,
            wall: f,
        });
    }
}
