//! Eight poses in one AVX-512 register: the batch type of [`super::dispatch`]'s AVX-512
//! path.
//!
//! Each operation is the IEEE one lane by lane (the same instruction as the scalar and
//! AVX2 code, on wider registers), so every lane gives bitwise what `f64` gives. One
//! 512-bit register does the work of the two AVX2 registers of `Twice<Ymm>` in one
//! instruction, which counts most in the Jacobi rotations' square roots and divisions.
//!
//! Safety: the methods use AVX-512F instructions without checking for them. A `Zmm` is
//! only made inside [`super::dispatch::run`]'s AVX-512 path, which is entered only when
//! the CPU has AVX-512 (and where every method is inlined into a function compiled for
//! it).

use super::Lane;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Eight `f64` lanes in one `zmm` register.
#[derive(Debug, Clone, Copy)]
pub struct Zmm(__m512d);

macro_rules! zmm_op {
    ($trait:ident, $method:ident, $instruction:ident) => {
        impl $trait for Zmm {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                // SAFETY: see the module comment (only run where AVX-512F is).
                Zmm(unsafe { $instruction(self.0, other.0) })
            }
        }
    };
}
zmm_op!(Add, add, _mm512_add_pd);
zmm_op!(Sub, sub, _mm512_sub_pd);
zmm_op!(Mul, mul, _mm512_mul_pd);
zmm_op!(Div, div, _mm512_div_pd);

impl Neg for Zmm {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // Flips the sign bit, as scalar negation does (also of 0 and NaN).
        // SAFETY: see the module comment.
        Zmm(unsafe {
            let sign = _mm512_set1_epi64(i64::MIN);
            _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), sign))
        })
    }
}

// SAFETY (every `unsafe` block below): see the module comment.
impl Lane for Zmm {
    type Mask = __mmask8;
    const WIDTH: usize = 8;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        Zmm(unsafe { _mm512_set1_pd(value) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Zmm(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Zmm(unsafe { _mm512_abs_pd(self.0) })
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        // Bits from `sign` where the sign mask is set, from `self` elsewhere.
        Zmm(unsafe {
            let sign_bit = _mm512_set1_epi64(i64::MIN);
            _mm512_castsi512_pd(_mm512_ternarylogic_epi64::<0xCA>(
                sign_bit,
                _mm512_castpd_si512(sign.0),
                _mm512_castpd_si512(self.0),
            ))
        })
    }
    #[inline(always)]
    fn rsqrt_guess(self) -> Self {
        Zmm(unsafe {
            let magic = _mm512_set1_epi64(super::lane::RSQRT_MAGIC as i64);
            let half = _mm512_srli_epi64::<1>(_mm512_castpd_si512(self.0));
            _mm512_castsi512_pd(_mm512_sub_epi64(magic, half))
        })
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Zmm(unsafe { _mm512_fmadd_pd(self.0, a.0, b.0) })
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // Ordered compare: false where either is NaN, so `other` there, as for f64.
        let greater = unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, other.0) };
        Self::select(greater, self, other)
    }
    #[inline(always)]
    fn less(self, other: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, other.0) }
    }
    #[inline(always)]
    fn equal(self, other: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, other.0) }
    }
    #[inline(always)]
    fn or(a: __mmask8, b: __mmask8) -> __mmask8 {
        a | b
    }
    #[inline(always)]
    fn and(a: __mmask8, b: __mmask8) -> __mmask8 {
        a & b
    }
    #[inline(always)]
    fn not(a: __mmask8) -> __mmask8 {
        !a
    }
    #[inline(always)]
    fn select(mask: __mmask8, if_true: Self, if_false: Self) -> Self {
        Zmm(unsafe { _mm512_mask_blend_pd(mask, if_false.0, if_true.0) })
    }
    #[inline(always)]
    fn any(mask: __mmask8) -> bool {
        mask != 0
    }
    #[inline(always)]
    fn all(mask: __mmask8) -> bool {
        mask == 0xFF
    }
    #[inline(always)]
    fn from_lanes(values: &[f64]) -> Self {
        let values: &[f64; 8] = values[..8].try_into().expect("eight lanes");
        Zmm(unsafe { _mm512_loadu_pd(values.as_ptr()) })
    }
    #[inline(always)]
    fn lane(self, index: usize) -> f64 {
        let mut values = [0.0; 8];
        self.write_lanes(&mut values);
        values[index]
    }
    #[inline(always)]
    fn write_lanes(self, out: &mut [f64]) {
        let out: &mut [f64; 8] = (&mut out[..8]).try_into().expect("eight lanes");
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }
}
