//! The number type the laws are written in: one contact (`f64`) or a
//! block of contacts side by side (the CPU's SIMD lanes, `dem::lane_math`).
//!
//! rapier's habit: the maths is written once over a lane type, and the
//! scalar reference is its one-lane instance. Every operation rounds as the
//! `f64` one does on each lane (IEEE add, subtract, multiply, divide and
//! square root are exact to the last bit in packed and scalar form alike;
//! `max`/`min` are `f64::max`/`f64::min`; comparisons are Rust's ordered
//! operators, `!=` unordered), so a law computed on eight lanes gives each
//! lane the bits of the scalar law (`tests/simd.rs` pins it).
//!
//! Branches of a law become [`Lane::select`]s: both sides computed, one
//! kept per lane. A lane type's [`Mask::any`] lets a law skip work no lane
//! needs (for `f64`, that is the scalar branch).

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

/// A per-lane truth value.
pub trait Mask: Copy + BitOr<Output = Self> + BitAnd<Output = Self> + Not<Output = Self> {
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Bit `l` set where lane `l` is.
    fn bits(self) -> u32;
}

/// One or several f64 lanes with the arithmetic the laws use.
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Its mask type.
    type M: Mask;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// `-x` per lane (the sign flipped, zeros and NaN included).
    fn neg(self) -> Self;
    /// `f64::sqrt` per lane.
    fn sqrt(self) -> Self;
    /// `f64::max` per lane (NaN loses).
    fn max(self, o: Self) -> Self;
    /// `f64::min` per lane (NaN loses).
    fn min(self, o: Self) -> Self;
    /// `self == o`.
    fn eq(self, o: Self) -> Self::M;
    /// `self != o` (true where either is NaN).
    fn ne(self, o: Self) -> Self::M;
    /// `self < o`.
    fn lt(self, o: Self) -> Self::M;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::M;
    /// `self >= o`.
    fn ge(self, o: Self) -> Self::M;
    /// `m ? a : b` per lane.
    fn select(m: Self::M, a: Self, b: Self) -> Self;
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        self as u32
    }
}

/// The one-lane instance: the scalar reference.
impl Lane for f64 {
    type M = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

/// `a × b` on three-vectors of lanes.
#[inline(always)]
pub fn cross<L: Lane>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|v|²` as `x² + y² + z²`, in that order.
#[inline(always)]
pub fn norm2<L: Lane>(v: &[L; 3]) -> L {
    v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
}

/// `a · b` as `a₀b₀ + a₁b₁ + a₂b₂`, in that order.
#[inline(always)]
pub fn dot<L: Lane>(a: &[L; 3], b: &[L; 3]) -> L {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
