//! A scalar or SIMD number: the operations the kernels need, for `f64` and `wide::f64x4`.
//!
//! Every operation gives, lane by lane, exactly what the `f64` one gives: a kernel run on
//! four poses side by side is bitwise the same as four runs on one pose.

use std::ops::{Add, Div, Mul, Neg, Sub};
use wide::f64x4;

/// The constant of [`Lane::rsqrt_guess`] (Lomont's for f64: the guess's relative error is
/// at most 3.42 %).
pub(crate) const RSQRT_MAGIC: u64 = 0x5FE6_EB50_C7B5_37A9;

/// Arithmetic on one value (`f64`) or on several poses side by side (`f64x4`).
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Per-lane truth value.
    type Mask: Copy;
    /// How many poses one value carries.
    const WIDTH: usize;

    fn splat(value: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// The magnitude of `self` with the sign bit of `sign` (also of ±0 and NaN).
    fn copysign(self, sign: Self) -> Self;
    /// A first guess at 1/√x for positive normal x, within 3.5 % (the bit trick:
    /// `0x5FE6EB50C7B537A9 − bits(x)/2`, integer arithmetic on the f64's bits), the same
    /// bits on every path; [`super::roots::rsqrt`] refines it. Meaningless for other x.
    fn rsqrt_guess(self) -> Self;
    /// `self * a + b` with one rounding (an FMA instruction on x86-64-v3; elsewhere the
    /// same correctly rounded result, slowly).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `self > other ? self : other` (so `other` when either is NaN).
    fn max(self, other: Self) -> Self;
    /// `self < other`, lane by lane.
    fn less(self, other: Self) -> Self::Mask;
    /// `self == other`, lane by lane.
    fn equal(self, other: Self) -> Self::Mask;
    /// `a || b`, lane by lane.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `a && b`, lane by lane.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `!a`, lane by lane.
    fn not(a: Self::Mask) -> Self::Mask;
    /// `mask ? if_true : if_false`, lane by lane.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// True if the mask holds in any lane.
    fn any(mask: Self::Mask) -> bool;
    /// True if the mask holds in every lane.
    fn all(mask: Self::Mask) -> bool;
    /// Builds a value from one `f64` per lane (`values[..WIDTH]`).
    fn from_lanes(values: &[f64]) -> Self;
    /// The value of one lane.
    fn lane(self, index: usize) -> f64;
    /// All lanes into `out[..WIDTH]`.
    fn write_lanes(self, out: &mut [f64]);
}

impl Lane for f64 {
    type Mask = bool;
    const WIDTH: usize = 1;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn rsqrt_guess(self) -> Self {
        f64::from_bits(RSQRT_MAGIC.wrapping_sub(self.to_bits() >> 1))
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if self > other { self } else { other }
    }
    #[inline(always)]
    fn less(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn equal(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a || b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn not(a: bool) -> bool {
        !a
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn all(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn from_lanes(values: &[f64]) -> Self {
        values[0]
    }
    #[inline(always)]
    fn lane(self, _index: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn write_lanes(self, out: &mut [f64]) {
        out[0] = self;
    }
}

impl Lane for f64x4 {
    type Mask = f64x4;
    const WIDTH: usize = 4;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        f64x4::splat(value)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64x4::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        let sign_bit = f64x4::splat(-0.0);
        (self & !sign_bit) | (sign & sign_bit)
    }
    #[inline(always)]
    fn rsqrt_guess(self) -> Self {
        f64x4::new(self.to_array().map(f64::rsqrt_guess))
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        #[cfg(target_feature = "fma")]
        {
            f64x4::mul_add(self, a, b)
        }
        #[cfg(not(target_feature = "fma"))]
        {
            // wide would round twice here; keep the scalar path's single rounding.
            let (x, y, z) = (self.to_array(), a.to_array(), b.to_array());
            f64x4::new(std::array::from_fn(|k| x[k].mul_add(y[k], z[k])))
        }
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.simd_gt(other).select(self, other)
    }
    #[inline(always)]
    fn less(self, other: Self) -> f64x4 {
        self.simd_lt(other)
    }
    #[inline(always)]
    fn equal(self, other: Self) -> f64x4 {
        self.simd_eq(other)
    }
    #[inline(always)]
    fn or(a: f64x4, b: f64x4) -> f64x4 {
        a | b
    }
    #[inline(always)]
    fn and(a: f64x4, b: f64x4) -> f64x4 {
        a & b
    }
    #[inline(always)]
    fn not(a: f64x4) -> f64x4 {
        !a
    }
    #[inline(always)]
    fn select(mask: f64x4, if_true: Self, if_false: Self) -> Self {
        mask.select(if_true, if_false)
    }
    #[inline(always)]
    fn any(mask: f64x4) -> bool {
        mask.any()
    }
    #[inline(always)]
    fn all(mask: f64x4) -> bool {
        mask.all()
    }
    #[inline(always)]
    fn from_lanes(values: &[f64]) -> Self {
        f64x4::new([values[0], values[1], values[2], values[3]])
    }
    #[inline(always)]
    fn lane(self, index: usize) -> f64 {
        self.to_array()[index]
    }
    #[inline(always)]
    fn write_lanes(self, out: &mut [f64]) {
        out[..4].copy_from_slice(&self.to_array());
    }
}

/// Each lane's index (0, 1, … in lane order), for masks by lane.
#[inline(always)]
pub fn lane_indices<L: Lane>() -> L {
    L::from_lanes(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0][..L::WIDTH])
}

/// The index every lane of `index` holds (a small whole number held as a float, as the
/// pivoting kernels keep their choices), or `None` where the lanes differ.
#[inline(always)]
pub fn uniform_index<L: Lane>(index: L) -> Option<usize> {
    let first = index.lane(0);
    L::all(index.equal(L::splat(first))).then_some(first as usize)
}

/// [`std::array::from_fn`], always inlined; give it an `#[inline(always)]` closure. The
/// AVX-512 path gets AVX-512 code only for what is inlined into its function (see
/// [`super::dispatch`]), and LLVM does not inline the std one or plain closures there.
#[inline(always)]
pub fn build_array<T, const N: usize>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut out = [const { std::mem::MaybeUninit::<T>::uninit() }; N];
    for (k, slot) in out.iter_mut().enumerate() {
        slot.write(f(k));
    }
    // SAFETY: every element is written above, and MaybeUninit<T> has T's layout.
    unsafe { std::mem::transmute_copy(&out) }
}

/// `a.map(f)`, always inlined, as [`build_array`].
#[inline(always)]
pub fn map_array<T: Copy, U, const N: usize>(a: [T; N], mut f: impl FnMut(T) -> U) -> [U; N] {
    build_array(
        #[inline(always)]
        |k| f(a[k]),
    )
}

/// Two values side by side, operated on together: twice the independent work per
/// instruction stream, which hides the latency of the square roots and divisions that
/// the Jacobi rotations chain (eight poses for `Twice<f64x4>`).
#[derive(Debug, Clone, Copy)]
pub struct Twice<T>(pub T, pub T);

macro_rules! twice_op {
    ($trait:ident, $method:ident) => {
        impl<T: Lane> $trait for Twice<T> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                Twice(self.0.$method(other.0), self.1.$method(other.1))
            }
        }
    };
}
twice_op!(Add, add);
twice_op!(Sub, sub);
twice_op!(Mul, mul);
twice_op!(Div, div);

impl<T: Lane> Neg for Twice<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Twice(-self.0, -self.1)
    }
}

impl<T: Lane> Lane for Twice<T> {
    type Mask = (T::Mask, T::Mask);
    const WIDTH: usize = 2 * T::WIDTH;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        Twice(T::splat(value), T::splat(value))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Twice(self.0.sqrt(), self.1.sqrt())
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Twice(self.0.abs(), self.1.abs())
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Twice(self.0.copysign(sign.0), self.1.copysign(sign.1))
    }
    #[inline(always)]
    fn rsqrt_guess(self) -> Self {
        Twice(self.0.rsqrt_guess(), self.1.rsqrt_guess())
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Twice(self.0.mul_add(a.0, b.0), self.1.mul_add(a.1, b.1))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Twice(self.0.max(other.0), self.1.max(other.1))
    }
    #[inline(always)]
    fn less(self, other: Self) -> Self::Mask {
        (self.0.less(other.0), self.1.less(other.1))
    }
    #[inline(always)]
    fn equal(self, other: Self) -> Self::Mask {
        (self.0.equal(other.0), self.1.equal(other.1))
    }
    #[inline(always)]
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        (T::or(a.0, b.0), T::or(a.1, b.1))
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        (T::and(a.0, b.0), T::and(a.1, b.1))
    }
    #[inline(always)]
    fn not(a: Self::Mask) -> Self::Mask {
        (T::not(a.0), T::not(a.1))
    }
    #[inline(always)]
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self {
        Twice(
            T::select(mask.0, if_true.0, if_false.0),
            T::select(mask.1, if_true.1, if_false.1),
        )
    }
    #[inline(always)]
    fn any(mask: Self::Mask) -> bool {
        T::any(mask.0) | T::any(mask.1)
    }
    #[inline(always)]
    fn all(mask: Self::Mask) -> bool {
        T::all(mask.0) & T::all(mask.1)
    }
    #[inline(always)]
    fn from_lanes(values: &[f64]) -> Self {
        Twice(T::from_lanes(values), T::from_lanes(&values[T::WIDTH..]))
    }
    #[inline(always)]
    fn lane(self, index: usize) -> f64 {
        if index < T::WIDTH {
            self.0.lane(index)
        } else {
            self.1.lane(index - T::WIDTH)
        }
    }
    #[inline(always)]
    fn write_lanes(self, out: &mut [f64]) {
        self.0.write_lanes(out);
        self.1.write_lanes(&mut out[T::WIDTH..]);
    }
}
