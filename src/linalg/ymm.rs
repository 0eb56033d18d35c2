//! Four poses in one AVX2 register: `Twice<Ymm>` is the batch type of
//! [`super::dispatch`]'s AVX2 path.
//!
//! The portable build cannot use `wide::f64x4`'s AVX form (it picks its instructions when
//! the crate is compiled, for the whole binary), so this type calls the AVX and FMA
//! instructions itself. Each operation is the IEEE one lane by lane, so every lane gives
//! bitwise what `f64` gives.
//!
//! Safety: the methods use AVX and FMA instructions without checking for them. A `Ymm`
//! is only made inside [`super::dispatch::run`]'s AVX2 path, which is entered only when
//! the CPU has AVX2 and FMA (and where every method is inlined into a function compiled
//! for them).

use super::Lane;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four `f64` lanes in one `ymm` register.
#[derive(Debug, Clone, Copy)]
pub struct Ymm(__m256d);

macro_rules! ymm_op {
    ($trait:ident, $method:ident, $instruction:ident) => {
        impl $trait for Ymm {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                // SAFETY: see the module comment (only run where AVX2 and FMA are).
                Ymm(unsafe { $instruction(self.0, other.0) })
            }
        }
    };
}
ymm_op!(Add, add, _mm256_add_pd);
ymm_op!(Sub, sub, _mm256_sub_pd);
ymm_op!(Mul, mul, _mm256_mul_pd);
ymm_op!(Div, div, _mm256_div_pd);

impl Neg for Ymm {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // Flips the sign bit, as scalar negation does (also of 0 and NaN).
        // SAFETY: see the module comment.
        Ymm(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

/// `vblendvpd` out of the compiler's sight. LLVM 22 (Rust 1.95) turns a select whose
/// other side is loaded from the address it is stored back to (`a[i] = select(m, x,
/// a[i])`, the kernels' every conditional update) into a masked store, `vmaskmovpd`: on
/// AMD Zen 1–3 that is microcoded and stalls the loads of the same place that follow
/// (fixed in LLVM by llvm/llvm-project#214187). A blend in `asm!` is a blend and a plain
/// store: per pose 1.03× and reduced 1.05× faster on a Zen 3 (the README's Speed);
/// `scripts/check-inlining.sh` checks that no masked store is left in the AVX2 path.
///
/// Safety: needs AVX (see the module comment: only called where AVX2 is).
#[target_feature(enable = "avx")]
#[inline]
unsafe fn blend(mask: __m256d, if_true: __m256d, if_false: __m256d) -> __m256d {
    let out: __m256d;
    // SAFETY: a register-only instruction; AVX is there (the function's contract).
    unsafe {
        std::arch::asm!(
            "vblendvpd {out}, {if_false}, {if_true}, {mask}",
            out = lateout(ymm_reg) out,
            if_false = in(ymm_reg) if_false,
            if_true = in(ymm_reg) if_true,
            mask = in(ymm_reg) mask,
            options(pure, nomem, nostack, preserves_flags),
        );
    }
    out
}

// SAFETY (every `unsafe` block below): see the module comment.
impl Lane for Ymm {
    /// All ones or all zeros per lane.
    type Mask = __m256d;
    const WIDTH: usize = 4;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        Ymm(unsafe { _mm256_set1_pd(value) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Ymm(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Ymm(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Ymm(unsafe {
            let sign_bit = _mm256_set1_pd(-0.0);
            _mm256_or_pd(
                _mm256_andnot_pd(sign_bit, self.0),
                _mm256_and_pd(sign_bit, sign.0),
            )
        })
    }
    #[inline(always)]
    fn rsqrt_guess(self) -> Self {
        Ymm(unsafe {
            let magic = _mm256_set1_epi64x(super::lane::RSQRT_MAGIC as i64);
            let half = _mm256_srli_epi64::<1>(_mm256_castpd_si256(self.0));
            _mm256_castsi256_pd(_mm256_sub_epi64(magic, half))
        })
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Ymm(unsafe { _mm256_fmadd_pd(self.0, a.0, b.0) })
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // vmaxpd is `self > other ? self : other` (an ordered compare: `other` where
        // either is NaN, and for ±0), as for f64.
        Ymm(unsafe { _mm256_max_pd(self.0, other.0) })
    }
    #[inline(always)]
    fn less(self, other: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, other.0) }
    }
    #[inline(always)]
    fn equal(self, other: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, other.0) }
    }
    #[inline(always)]
    fn or(a: __m256d, b: __m256d) -> __m256d {
        unsafe { _mm256_or_pd(a, b) }
    }
    #[inline(always)]
    fn and(a: __m256d, b: __m256d) -> __m256d {
        unsafe { _mm256_and_pd(a, b) }
    }
    #[inline(always)]
    fn not(a: __m256d) -> __m256d {
        unsafe { _mm256_xor_pd(a, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) }
    }
    #[inline(always)]
    fn select(mask: __m256d, if_true: Self, if_false: Self) -> Self {
        Ymm(unsafe { blend(mask, if_true.0, if_false.0) })
    }
    #[inline(always)]
    fn any(mask: __m256d) -> bool {
        unsafe { _mm256_movemask_pd(mask) != 0 }
    }
    #[inline(always)]
    fn all(mask: __m256d) -> bool {
        unsafe { _mm256_movemask_pd(mask) == 0b1111 }
    }
    #[inline(always)]
    fn from_lanes(values: &[f64]) -> Self {
        let values: &[f64; 4] = values[..4].try_into().expect("four lanes");
        Ymm(unsafe { _mm256_loadu_pd(values.as_ptr()) })
    }
    #[inline(always)]
    fn lane(self, index: usize) -> f64 {
        let mut values = [0.0; 4];
        self.write_lanes(&mut values);
        values[index]
    }
    #[inline(always)]
    fn write_lanes(self, out: &mut [f64]) {
        let out: &mut [f64; 4] = (&mut out[..4]).try_into().expect("four lanes");
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
    }
}
