//! Eight f64 lanes as one value: the arithmetic the lane pass
//! ([`super::lanes`]) is written in.
//!
//! Two implementations with the same bits: [`Array`], eight f64 operated on
//! one by one (the baseline build; LLVM vectorises what it can), and, on
//! x86-64, [`x86::Avx2`], two `__m256d` registers. The lane pass was first
//! written on `[f64; 8]` arrays alone and left to the auto-vectoriser:
//! every intermediate then lived in stack memory, a third of the contact
//! pass's instructions were loads and stores of it, and parts came out as
//! 128-bit or scalar code (`benches/instructions.sh`, callgrind by source
//! line). Explicit vectors keep intermediates in registers.
//!
//! Every operation rounds as the scalar one per lane: IEEE add, subtract,
//! multiply, divide and square root are exact to the last bit in packed
//! and scalar form alike; `max`/`min` follow `f64::max`/`f64::min`, and
//! the comparisons are the ordered (`==`, `<`, `<=`, `>`, `>=`) and
//! unordered (`!=`) predicates of Rust's operators. `tests/simd.rs` pins it.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

pub(super) use crate::law::{Lane, Mask};

/// Lanes per value.
pub(super) const LANES: usize = 8;

/// Eight f64 in memory.
pub(super) type V = [f64; LANES];

/// Eight f64 lanes: the law's arithmetic ([`Lane`]) and the block's
/// loads and stores.
pub(super) trait Lanes: Lane {
    /// eight consecutive f64 from `p` (any alignment of f64).
    ///
    /// # Safety
    /// `p` points at eight readable f64.
    unsafe fn read(p: *const f64) -> Self;
    /// Written to eight consecutive f64 at `p`.
    ///
    /// # Safety
    /// `p` points at eight writable f64.
    unsafe fn write(self, p: *mut f64);
    /// The lanes as an array.
    #[cfg(test)]
    #[inline(always)]
    fn to_array(self) -> V {
        let mut v = [0.0; LANES];
        // SAFETY: `v` is eight f64.
        unsafe { self.write(v.as_mut_ptr()) };
        v
    }
}

/// The baseline lanes: eight f64, each operation a loop over them.
#[derive(Clone, Copy)]
pub(super) struct Array(pub V);

/// [`Array`]'s mask.
#[derive(Clone, Copy)]
pub(super) struct Bools(pub [bool; LANES]);

macro_rules! each {
    (|$l:ident| $e:expr) => {{
        let mut r = [Default::default(); LANES];
        for $l in 0..LANES {
            r[$l] = $e;
        }
        r
    }};
}

impl BitOr for Bools {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        Bools(each!(|l| self.0[l] | o.0[l]))
    }
}

impl BitAnd for Bools {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        Bools(each!(|l| self.0[l] & o.0[l]))
    }
}

impl Not for Bools {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Bools(each!(|l| !self.0[l]))
    }
}

impl Mask for Bools {
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        (0..LANES).fold(0, |b, l| b | (self.0[l] as u32) << l)
    }
}

macro_rules! array_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Array {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Array(each!(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
array_op!(Add, add, +);
array_op!(Sub, sub, -);
array_op!(Mul, mul, *);
array_op!(Div, div, /);

impl Lanes for Array {
    #[inline(always)]
    unsafe fn read(p: *const f64) -> Self {
        Array(p.cast::<V>().read_unaligned())
    }
    #[inline(always)]
    unsafe fn write(self, p: *mut f64) {
        p.cast::<V>().write_unaligned(self.0)
    }
}

impl Lane for Array {
    type M = Bools;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Array([x; LANES])
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Array(each!(|l| -self.0[l]))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Array(each!(|l| self.0[l].sqrt()))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Array(each!(|l| self.0[l].max(o.0[l])))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Array(each!(|l| self.0[l].min(o.0[l])))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> Bools {
        Bools(each!(|l| self.0[l] == o.0[l]))
    }
    #[inline(always)]
    fn ne(self, o: Self) -> Bools {
        Bools(each!(|l| self.0[l] != o.0[l]))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Bools {
        Bools(each!(|l| self.0[l] < o.0[l]))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Bools {
        Bools(each!(|l| self.0[l] > o.0[l]))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Bools {
        Bools(each!(|l| self.0[l] >= o.0[l]))
    }
    #[inline(always)]
    fn select(m: Bools, a: Self, b: Self) -> Self {
        Array(each!(|l| if m.0[l] { a.0[l] } else { b.0[l] }))
    }
}

/// AVX2 lanes. A value of [`x86::Avx2`] is made only inside functions
/// compiled with AVX2 enabled (`lanes::chunk_avx2`, `chunk_avx512`), which
/// run only where `SimdLevel::detect` found AVX2; its operations are
/// `#[inline(always)]` so that they inline into those functions.
#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use super::{Lane, Lanes, Mask};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

    /// Eight f64 lanes in two AVX registers.
    #[derive(Clone, Copy)]
    pub(in crate::dem) struct Avx2(pub [__m256d; 2]);

    /// [`Avx2`]'s mask: all-ones lanes where set.
    #[derive(Clone, Copy)]
    pub(in crate::dem) struct Avx2Mask(pub [__m256d; 2]);

    macro_rules! two {
        ($f:ident($($a:expr),*)) => {
            // SAFETY: see the module: AVX2 is enabled wherever this inlines.
            unsafe { [$f($($a[0]),*), $f($($a[1]),*)] }
        };
    }

    impl BitOr for Avx2Mask {
        type Output = Self;
        #[inline(always)]
        fn bitor(self, o: Self) -> Self {
            Avx2Mask(two!(_mm256_or_pd(self.0, o.0)))
        }
    }

    impl BitAnd for Avx2Mask {
        type Output = Self;
        #[inline(always)]
        fn bitand(self, o: Self) -> Self {
            Avx2Mask(two!(_mm256_and_pd(self.0, o.0)))
        }
    }

    impl Not for Avx2Mask {
        type Output = Self;
        #[inline(always)]
        fn not(self) -> Self {
            // SAFETY: as in `two!`.
            let ones = unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) };
            Avx2Mask(two!(_mm256_xor_pd(self.0, [ones, ones])))
        }
    }

    impl Mask for Avx2Mask {
        #[inline(always)]
        fn any(self) -> bool {
            // SAFETY: as in `two!`.
            unsafe { _mm256_movemask_pd(_mm256_or_pd(self.0[0], self.0[1])) != 0 }
        }
        #[inline(always)]
        fn bits(self) -> u32 {
            // SAFETY: as in `two!`.
            unsafe { (_mm256_movemask_pd(self.0[0]) | _mm256_movemask_pd(self.0[1]) << 4) as u32 }
        }
    }

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx2 {
                type Output = Self;
                #[inline(always)]
                fn $f(self, o: Self) -> Self {
                    Avx2(two!($intr(self.0, o.0)))
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd);
    avx_op!(Sub, sub, _mm256_sub_pd);
    avx_op!(Mul, mul, _mm256_mul_pd);
    avx_op!(Div, div, _mm256_div_pd);

    #[inline(always)]
    fn cmp<const P: i32>(a: Avx2, b: Avx2) -> Avx2Mask {
        // SAFETY: as in `two!`.
        unsafe {
            Avx2Mask([
                _mm256_cmp_pd::<P>(a.0[0], b.0[0]),
                _mm256_cmp_pd::<P>(a.0[1], b.0[1]),
            ])
        }
    }

    impl Lanes for Avx2 {
        #[inline(always)]
        unsafe fn read(p: *const f64) -> Self {
            Avx2([_mm256_loadu_pd(p), _mm256_loadu_pd(p.add(4))])
        }
        #[inline(always)]
        unsafe fn write(self, p: *mut f64) {
            _mm256_storeu_pd(p, self.0[0]);
            _mm256_storeu_pd(p.add(4), self.0[1]);
        }
    }

    impl Lane for Avx2 {
        type M = Avx2Mask;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: as in `two!`.
            let v = unsafe { _mm256_set1_pd(x) };
            Avx2([v, v])
        }
        #[inline(always)]
        fn neg(self) -> Self {
            // SAFETY: as in `two!`.
            let sign = unsafe { _mm256_set1_pd(-0.0) };
            Avx2(two!(_mm256_xor_pd(self.0, [sign, sign])))
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Avx2(two!(_mm256_sqrt_pd(self.0)))
        }
        /// `f64::max`: the other operand where one is NaN; `vmaxpd(o, a)`
        /// gives `a` where either is NaN or both are zero, so only a NaN
        /// `self` needs the fix (LLVM lowers `f64::max` the same way).
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            let m = Avx2(two!(_mm256_max_pd(o.0, self.0)));
            Self::select(cmp::<_CMP_UNORD_Q>(self, self), o, m)
        }
        /// `f64::min`, as [`Avx2::max`].
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            let m = Avx2(two!(_mm256_min_pd(o.0, self.0)));
            Self::select(cmp::<_CMP_UNORD_Q>(self, self), o, m)
        }
        #[inline(always)]
        fn eq(self, o: Self) -> Avx2Mask {
            cmp::<_CMP_EQ_OQ>(self, o)
        }
        #[inline(always)]
        fn ne(self, o: Self) -> Avx2Mask {
            cmp::<_CMP_NEQ_UQ>(self, o)
        }
        #[inline(always)]
        fn lt(self, o: Self) -> Avx2Mask {
            cmp::<_CMP_LT_OQ>(self, o)
        }
        #[inline(always)]
        fn gt(self, o: Self) -> Avx2Mask {
            cmp::<_CMP_GT_OQ>(self, o)
        }
        #[inline(always)]
        fn ge(self, o: Self) -> Avx2Mask {
            cmp::<_CMP_GE_OQ>(self, o)
        }
        #[inline(always)]
        fn select(m: Avx2Mask, a: Self, b: Self) -> Self {
            // blendv takes the second operand where the mask is set.
            Avx2(two!(_mm256_blendv_pd(b.0, a.0, m.0)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Awkward pairs: signed zeros both ways, NaN on either side,
    /// infinities, subnormals. (`black_box`: the scalar results are the
    /// run-time instructions', as the reference stepper's are, not
    /// constant folding's.)
    const A: [f64; 8] = [
        0.0,
        -0.0,
        f64::NAN,
        1.0,
        -1.5,
        5e-324,
        f64::INFINITY,
        f64::NAN,
    ];
    const B: [f64; 8] = [-0.0, 0.0, 1.0, f64::NAN, -1.5, -5e-324, 3.0, f64::NAN];

    #[inline(always)]
    fn check<L: Lanes>() {
        let (sa, sb) = (std::hint::black_box(A), std::hint::black_box(B));
        check_at::<L>(&sa, &sb);
    }

    /// The eight pairs of `sa` and `sb`.
    #[inline(always)]
    fn check_at<L: Lanes>(sa: &[f64], sb: &[f64]) {
        let w = LANES;
        assert!(sa.len() >= w && sb.len() >= w);
        // SAFETY: eight f64 each.
        let (a, b) = unsafe { (L::read(sa.as_ptr()), L::read(sb.as_ptr())) };
        let same = |what: &str, got: V, want: Vec<f64>| {
            let g: Vec<u64> = got[..w].iter().map(|x| x.to_bits()).collect();
            let w: Vec<u64> = want.iter().map(|x| x.to_bits()).collect();
            assert_eq!(g, w, "{what}");
        };
        let per =
            |f: fn(f64, f64) -> f64| -> Vec<f64> { (0..w).map(|l| f(sa[l], sb[l])).collect() };
        same("max", a.max(b).to_array(), per(f64::max));
        same("min", a.min(b).to_array(), per(f64::min));
        same("add", (a + b).to_array(), per(|x, y| x + y));
        same("div", (a / b).to_array(), per(|x, y| x / y));
        same("sqrt", a.sqrt().to_array(), per(|x, _| x.sqrt()));
        same("neg", a.neg().to_array(), per(|x, _| -x));
        let bits = |f: fn(f64, f64) -> bool| -> u32 {
            (0..w).fold(0, |b, l| b | (f(sa[l], sb[l]) as u32) << l)
        };
        assert_eq!(a.eq(b).bits(), bits(|x, y| x == y));
        assert_eq!(a.ne(b).bits(), bits(|x, y| x != y));
        assert_eq!(a.lt(b).bits(), bits(|x, y| x < y));
        assert_eq!(a.gt(b).bits(), bits(|x, y| x > y));
        assert_eq!(a.ge(b).bits(), bits(|x, y| x >= y));
        let m = a.lt(b);
        same(
            "select",
            L::select(m, a, b).to_array(),
            (0..w)
                .map(|l| if sa[l] < sb[l] { sa[l] } else { sb[l] })
                .collect(),
        );
        let all = (1u32 << w) - 1;
        let none = a.lt(a) & a.gt(a);
        assert!(!none.any());
        assert_eq!((!none).bits(), all);
        assert_eq!((m | !m).bits(), all);
    }

    #[test]
    fn array_lanes_are_the_scalar_operations() {
        check::<Array>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lanes_are_the_scalar_operations() {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            return;
        }
        #[target_feature(enable = "avx2,fma")]
        unsafe fn run() {
            check::<x86::Avx2>();
        }
        // SAFETY: detected above.
        unsafe { run() }
    }
}
