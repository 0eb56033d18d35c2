//! atan2 in lanes: the actuator angles θ of the inverse kinematics without a libm call per
//! chain, bitwise the same on every batch type (it is built from [`Lane`] operations only,
//! each of which is the IEEE one lane by lane).
//!
//! Accuracy: within 1 ulp of glibc's `atan2` (which is within about 0.51 ulp of the exact
//! value) over the whole input range, and about 1.4 ulp of the exact value at most; the
//! test below checks the 1 ulp against `f64::atan2` and every IEEE special case.

use super::Lane;

/// P, highest degree first: atan(u) ≈ u + u·z·P(z) with z = u², for |u| ≤ 1/2. A
/// Chebyshev fit of (atan(√z)/√z − 1)/z of degree 12 on [0, 1.02/4], computed in 200-bit
/// arithmetic; its own error is about 1e-18 relative in atan(u), a hundredth of an ulp.
const ATAN_P: [f64; 13] = [
    -0.008982649135646077,
    0.024667250771182734,
    -0.037850917206498934,
    0.04620166560871772,
    -0.052382868750455766,
    0.05879302868796463,
    -0.06666407799162007,
    0.07692292860891807,
    -0.09090908542589174,
    0.11111111098998347,
    -0.14285714285574802,
    0.19999999999999368,
    -0.3333333333333333,
];

/// P(z) by Estrin's scheme (pairs, then pairs of pairs by z², z⁴, z⁸): a quarter of
/// Horner's chain of dependent multiply-adds, which was most of atan2's latency.
#[inline(always)]
fn polynomial<P: Lane>(z: P) -> P {
    // The coefficient of zⁱ.
    #[inline(always)]
    fn c<P: Lane>(i: usize) -> P {
        P::splat(ATAN_P[ATAN_P.len() - 1 - i])
    }
    // c(i) + c(i + 1)·z. (Functions, not closures: see `dispatch::BatchKernel`.)
    #[inline(always)]
    fn q<P: Lane>(i: usize, z: P) -> P {
        c::<P>(i + 1).mul_add(z, c::<P>(i))
    }
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let (r0, r4, r8) = (
        q(2, z).mul_add(z2, q(0, z)),
        q(6, z).mul_add(z2, q(4, z)),
        q(10, z).mul_add(z2, q(8, z)),
    );
    let (s0, s8) = (r4.mul_add(z4, r0), c::<P>(12).mul_add(z4, r8));
    s8.mul_add(z8, s0)
}

/// π/4 as the nearest double and the remainder (the sum is good to about 2⁻¹⁰⁷).
const FRAC_PI_4: (f64, f64) = (std::f64::consts::FRAC_PI_4, 3.061616997868383e-17);

/// The angle of (x, y) in (−π, π], lane by lane, with IEEE `atan2`'s special cases
/// (signed zeros, infinities, NaN).
#[inline(always)]
pub fn atan2<P: Lane>(y: P, x: P) -> P {
    let (zero, one) = (P::splat(0.0), P::splat(1.0));
    let (ax, ay) = (x.abs(), y.abs());
    // t = small/large in [0, 1]; past the diagonal, atan2 = π/2 − atan(t).
    let swap = ax.less(ay);
    let mut small = P::select(swap, ax, ay);
    let mut large = P::select(swap, ay, ax);
    // ∞/∞ is the diagonal: make it 1/1; finite/∞ and 0/0 are t = 0: make them 0/1.
    let infinity = P::splat(f64::INFINITY);
    let both_infinite = P::and(small.equal(infinity), large.equal(infinity));
    small = P::select(both_infinite, one, small);
    large = P::select(both_infinite, one, large);
    let flat = P::or(large.equal(infinity), large.equal(zero));
    small = P::select(flat, zero, small);
    large = P::select(flat, one, large);
    // Scale down where small + large below could overflow (exact: both are scaled by
    // a power of two, and a `small` too tiny to scale exactly gives t = 0 either way).
    let huge = P::splat(2f64.powi(1020)).less(large);
    let scale = P::select(huge, P::splat(2f64.powi(-4)), one);
    (small, large) = (small * scale, large * scale);
    // Past t = 1/2, atan(t) = π/4 + atan(u) with u = (t − 1)/(t + 1) in [−1/3, 0): one
    // division either way, and small − large is exact there (Sterbenz).
    let high = (large * P::splat(0.5)).less(small);
    let numerator = P::select(high, small - large, small);
    let denominator = P::select(high, small + large, large);
    // The rounding error of small + large (Fast2Sum: small ≤ large), and of the division,
    // go into a correction term.
    let sum_error = P::select(high, small - (denominator - large), zero);
    let u = numerator / denominator;
    let u_low = ((-u).mul_add(denominator, numerator) - u * sum_error) / denominator;
    let z = u * u;
    let p = polynomial(z);
    let turn = u + (u * z).mul_add(p, u_low);
    // The angle is k·π/4 ± turn: k from the half plane (x < 0, or x = −0), the swap and
    // the reduction past t = 1/2, with the sign − where exactly one of swap and left
    // mirrors it. The multiple of π/4 is added last, in two parts, so that it is rounded
    // once (atan2(1, −0) is π/2 exactly, not π − π/2).
    let left = one.copysign(x).less(zero);
    let mirrored = P::not(P::equal(
        P::select(swap, one, zero),
        P::select(left, one, zero),
    ));
    let sign = P::select(mirrored, -one, one);
    let quadrant = P::select(swap, P::splat(2.0), P::select(left, P::splat(4.0), zero));
    let k = quadrant + sign * P::select(high, one, zero);
    let (hi, lo) = (P::splat(FRAC_PI_4.0), P::splat(FRAC_PI_4.1));
    let base = k * hi;
    let base_low = k.mul_add(hi, -base) + k * lo;
    let angle = base + (sign * turn + base_low);
    let angle = angle.copysign(y);
    let nan = P::not(P::and(x.equal(x), y.equal(y)));
    P::select(nan, x + y, angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::dispatch::{BatchKernel, Simd, paths_to_check, run_on};
    use crate::linalg::pseudo_random;

    /// Distance in ulps between two doubles of the same sign (0 for two NaNs).
    fn ulps(a: f64, b: f64) -> u64 {
        if a.is_nan() && b.is_nan() {
            return 0;
        }
        let key = |v: f64| {
            let bits = v.to_bits() as i64;
            if bits < 0 { i64::MIN - bits } else { bits }
        };
        (key(a) - key(b)).unsigned_abs()
    }

    /// atan2 of eight-lane batches of (y, x) on one path: the results, bit for bit.
    struct Angles<'a>(&'a [(f64, f64)]);

    impl BatchKernel for Angles<'_> {
        type Output = Vec<f64>;

        #[inline(always)]
        fn run<B: Lane>(self) -> Vec<f64> {
            let mut out = vec![0.0; self.0.len().div_ceil(8) * 8];
            for (k, chunk) in self.0.chunks(8).enumerate() {
                let mut ys = [0.0; 8];
                let mut xs = [0.0; 8];
                for (i, &(y, x)) in chunk.iter().enumerate() {
                    (ys[i], xs[i]) = (y, x);
                }
                let got = atan2(B::from_lanes(&ys), B::from_lanes(&xs));
                got.write_lanes(&mut out[8 * k..]);
            }
            out.truncate(self.0.len());
            out
        }
    }

    const SPECIALS: usize = 12;

    fn inputs() -> Vec<(f64, f64)> {
        let mut seed = 7;
        let mut out = Vec::new();
        let specials: [f64; SPECIALS] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            5e-324,
            -5e-324,
            2.2250738585072014e-308,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &y in &specials {
            for &x in &specials {
                out.push((y, x));
            }
        }
        for k in 0..200_000 {
            let r = pseudo_random(&mut seed);
            out.push(match k % 4 {
                // On the unit circle, as the inverse kinematics calls it.
                0 => (r * 3.5).sin_cos(),
                // Any ratio of finite values, every exponent.
                1 => {
                    let e = (pseudo_random(&mut seed) * 1000.0) as i32;
                    (r * 2f64.powi(e), pseudo_random(&mut seed))
                }
                // Near the branch points t = 1/2 and t = 1, and the axes.
                2 => (0.5 + r * 1e-9, 1.0 + pseudo_random(&mut seed) * 1e-9),
                _ => (
                    r * f64::MAX,
                    pseudo_random(&mut seed) * f64::MAX / (1.0 + (k % 7) as f64),
                ),
            });
        }
        out
    }

    #[test]
    fn atan2_is_within_one_ulp_of_libm_everywhere_and_the_same_on_every_path() {
        let inputs = inputs();
        let scalar: Vec<f64> = inputs.iter().map(|&(y, x)| atan2(y, x)).collect();
        let mut worst = (0, 0.0, 0.0);
        for (k, (&(y, x), &got)) in inputs.iter().zip(&scalar).enumerate() {
            let want = y.atan2(x);
            let d = ulps(got, want);
            if d > worst.0 {
                worst = (d, y, x);
            }
            // The special cases (the first SPECIALS² inputs) exactly: signed zeros, ±π,
            // ±π/2, ±π/4, ±3π/4 and NaN.
            if k < SPECIALS * SPECIALS {
                let same = got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan());
                assert!(same, "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}");
            }
        }
        assert!(
            worst.0 <= 1,
            "{} ulps at atan2({:e}, {:e})",
            worst.0,
            worst.1,
            worst.2
        );
        for simd in paths_to_check(&Simd::ALL) {
            let got = run_on(simd, Angles(&inputs));
            for (k, (&a, &b)) in got.iter().zip(&scalar).enumerate() {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{}: atan2{:?} = {a:e}, f64 {b:e}",
                    simd.name(),
                    inputs[k]
                );
            }
        }
    }
}
