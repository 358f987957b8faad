//! The contact law on [`LANES`] contacts at once: structure-of-arrays values ([`F4`],
//! [`V4`]) whose every operation is the same IEEE operation on each lane, and the law's
//! branches as selects (both sides computed, one kept per lane), so that LLVM can put the
//! lanes in SIMD registers (two f64 per SSE2 register on the baseline x86-64 build).
//!
//! Each lane gives the bits of the scalar law ([`super::ContactLaw::pair`]): the same
//! operations in the same order (nalgebra's 3-vector dot product is (a₀b₀ + a₁b₁) + a₂b₂,
//! its norm the square root of that, its cross product the textbook formula; Rust does not
//! contract a·b + c into an FMA). A select keeps the value the scalar branch would have
//! computed, so the lanes agree with the scalar code for every input, NaN included (a
//! comparison with NaN is false in both).
use super::{Body, History, NormalOutput, PairForce, V3};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Contacts per lane batch.
pub const LANES: usize = 4;

/// One f64 per lane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct F4(pub [f64; LANES]);

/// One flag per lane, the result of a lane comparison.
#[derive(Debug, Clone, Copy)]
pub struct M4(pub [bool; LANES]);

impl F4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> F4 {
        F4([v; LANES])
    }
    /// Lane by lane: `f(lane)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> F4 {
        F4(std::array::from_fn(f))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F4 {
        F4::from_fn(|l| f(self.0[l]))
    }
    /// Square root of each lane.
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        self.map(f64::sqrt)
    }
    /// Absolute value of each lane.
    #[inline(always)]
    pub fn abs(self) -> F4 {
        self.map(f64::abs)
    }
    /// self > o, lane by lane.
    #[inline(always)]
    pub fn gt(self, o: F4) -> M4 {
        M4(std::array::from_fn(|l| self.0[l] > o.0[l]))
    }
    /// self ≠ o, lane by lane.
    #[inline(always)]
    pub fn ne(self, o: F4) -> M4 {
        M4(std::array::from_fn(|l| self.0[l] != o.0[l]))
    }
    /// `a` where `m`, else `b`.
    #[inline(always)]
    pub fn select(m: M4, a: F4, b: F4) -> F4 {
        F4::from_fn(|l| if m.0[l] { a.0[l] } else { b.0[l] })
    }
}

impl M4 {
    /// Both flags, lane by lane.
    #[inline(always)]
    pub fn and(self, o: M4) -> M4 {
        M4(std::array::from_fn(|l| self.0[l] && o.0[l]))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4::from_fn(|l| self.0[l] $op o.0[l])
            }
        }
        impl $tr<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: f64) -> F4 {
                F4::from_fn(|l| self.0[l] $op o)
            }
        }
        impl $tr<F4> for f64 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4::from_fn(|l| self $op o.0[l])
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        self.map(|v| -v)
    }
}

/// A 3-vector per lane.
#[derive(Debug, Clone, Copy, Default)]
pub struct V4 {
    /// x components.
    pub x: F4,
    /// y components.
    pub y: F4,
    /// z components.
    pub z: F4,
}

impl V4 {
    /// Lane by lane: `f(lane)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> V3) -> V4 {
        let mut v = V4::default();
        for l in 0..LANES {
            v.set(l, &f(l));
        }
        v
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> V3 {
        V3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }
    /// Sets lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, v: &V3) {
        (self.x.0[l], self.y.0[l], self.z.0[l]) = (v.x, v.y, v.z);
    }
    #[inline(always)]
    fn each(&self, f: impl Fn(F4) -> F4) -> V4 {
        V4 {
            x: f(self.x),
            y: f(self.y),
            z: f(self.z),
        }
    }
    /// (a.x b.x + a.y b.y) + a.z b.z, as nalgebra's dot product of 3-vectors.
    #[inline(always)]
    pub fn dot(&self, b: &V4) -> F4 {
        self.x * b.x + self.y * b.y + self.z * b.z
    }
    /// √(a·a), as nalgebra's norm.
    #[inline(always)]
    pub fn norm(&self) -> F4 {
        self.dot(self).sqrt()
    }
    /// a × b, as nalgebra's cross product.
    #[inline(always)]
    pub fn cross(&self, b: &V4) -> V4 {
        V4 {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }
    /// `a` where `m`, else `b`.
    #[inline(always)]
    pub fn select(m: M4, a: &V4, b: &V4) -> V4 {
        V4 {
            x: F4::select(m, a.x, b.x),
            y: F4::select(m, a.y, b.y),
            z: F4::select(m, a.z, b.z),
        }
    }
}

impl Add for V4 {
    type Output = V4;
    #[inline(always)]
    fn add(self, o: V4) -> V4 {
        V4 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl Sub for V4 {
    type Output = V4;
    #[inline(always)]
    fn sub(self, o: V4) -> V4 {
        V4 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl Mul<F4> for V4 {
    type Output = V4;
    #[inline(always)]
    fn mul(self, s: F4) -> V4 {
        self.each(|c| c * s)
    }
}

impl Mul<f64> for V4 {
    type Output = V4;
    #[inline(always)]
    fn mul(self, s: f64) -> V4 {
        self.each(|c| c * s)
    }
}

impl Div<F4> for V4 {
    type Output = V4;
    #[inline(always)]
    fn div(self, s: F4) -> V4 {
        self.each(|c| c / s)
    }
}

impl Neg for V4 {
    type Output = V4;
    #[inline(always)]
    fn neg(self) -> V4 {
        self.each(|c| -c)
    }
}

/// The normal law's input per lane ([`super::NormalInput`]).
#[derive(Debug, Clone, Copy)]
pub struct NormalInput4 {
    /// Overlap δ_n (m).
    pub deltan: F4,
    /// Normal relative velocity v_n (m/s).
    pub vn: F4,
    /// Effective radius R* (m).
    pub reff: F4,
    /// Effective mass m* (kg).
    pub meff: F4,
}

/// The normal law's output per lane ([`NormalOutput`]).
#[derive(Debug, Clone, Copy)]
pub struct NormalOutput4 {
    /// Signed normal force F_n (N).
    pub fn_: F4,
    /// Tangential stiffness k_t (N/m).
    pub kt: F4,
    /// Tangential damping γ_t (kg/s).
    pub gammat: F4,
}

impl NormalOutput4 {
    /// Lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> NormalOutput {
        NormalOutput {
            fn_: self.fn_.0[l],
            kt: self.kt.0[l],
            gammat: self.gammat.0[l],
        }
    }
}

/// Grains' kinematic state per lane ([`Body`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Body4 {
    /// Velocities (m/s).
    pub v: V4,
    /// Angular velocities (rad/s).
    pub w: V4,
    /// Radii (m).
    pub r: F4,
    /// Masses (kg).
    pub m: F4,
}

impl Body4 {
    /// Lane l holds `b(l)`.
    #[inline(always)]
    pub fn from_fn(mut b: impl FnMut(usize) -> Body) -> Body4 {
        let mut out = Body4::default();
        for l in 0..LANES {
            let b = b(l);
            out.v.set(l, &b.v);
            out.w.set(l, &b.w);
            out.r.0[l] = b.r;
            out.m.0[l] = b.m;
        }
        out
    }
}

/// Contact histories per lane ([`History`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct History4 {
    /// Tangential spring elongations (m).
    pub shear: V4,
    /// Rolling spring torques (N m).
    pub roll: V4,
}

impl History4 {
    /// Lane l holds `h(l)`.
    #[inline(always)]
    pub fn from_fn(mut h: impl FnMut(usize) -> History) -> History4 {
        let mut out = History4::default();
        for l in 0..LANES {
            let h = h(l);
            out.shear.set(l, &h.shear);
            out.roll.set(l, &h.roll);
        }
        out
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> History {
        History {
            shear: self.shear.get(l),
            roll: self.roll.get(l),
        }
    }
}

/// Pair forces per lane ([`PairForce`]).
#[derive(Debug, Clone, Copy)]
pub struct PairForce4 {
    /// Force on i (N).
    pub f: V4,
    /// Torque on i (N m).
    pub ti: V4,
    /// Torque on j (N m).
    pub tj: V4,
}

impl PairForce4 {
    /// Lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> PairForce {
        PairForce {
            f: self.f.get(l),
            ti: self.ti.get(l),
            tj: self.tj.get(l),
        }
    }
}
