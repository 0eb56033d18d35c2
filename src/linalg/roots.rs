//! 1/√x by multiplies and adds: the Jacobi rotations' normalisation without a square root
//! and a division, which queue for the one divider unit of a core (3.7 % faster per pose
//! on the AVX-512 path; see the README's Speed). Built from [`Lane`] operations only, so
//! every batch type gives the same bits.

use super::Lane;

/// 1/√x for positive normal x (not 0, subnormals, ∞ or NaN: callers check their range),
/// within about 1 ulp of the correctly rounded value (the test measures it).
///
/// From [`Lane::rsqrt_guess`] (3.5 %), three Newton steps y ← y·(3/2 − x·y²/2) take the
/// error to about 3e-11; a last step in residual form, y + (y/2)·(1 − (x·y)·y) with the
/// residual from one fused multiply-add, leaves only the roundings.
#[inline(always)]
pub fn rsqrt<L: Lane>(x: L) -> L {
    let half_x = x * L::splat(0.5);
    let three_halves = L::splat(1.5);
    let mut y = x.rsqrt_guess();
    for _ in 0..3 {
        y = y * (-half_x).mul_add(y * y, three_halves);
    }
    let residual = (-(x * y)).mul_add(y, L::splat(1.0));
    (y * L::splat(0.5)).mul_add(residual, y)
}

/// The bounds of x within which [`rsqrt`] is accurate, with room to spare: the smallest
/// and largest normal f64 squeezed by 2²⁴, so that y² and x·y stay normal.
pub const RSQRT_RANGE: (f64, f64) = (f64::MIN_POSITIVE * 16_777_216.0, f64::MAX / 16_777_216.0);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::dispatch::{BatchKernel, Simd, paths_to_check, run_on};
    use crate::linalg::pseudo_random;

    /// 1/√x correctly rounded (but for ties closer than 2⁻¹⁰⁰ relative, which the inputs
    /// would have to hit): from y = 1/√x (within 1 ulp), the residual r = 1 − x·y² in
    /// double-double, then y + y·r/2, whose only error is its final rounding.
    fn exact_rsqrt(x: f64) -> f64 {
        let y = 1.0 / x.sqrt();
        let (th, tl) = (x * y, x.mul_add(y, -(x * y)));
        let uh = th * y;
        let ul = th.mul_add(y, -uh) + tl * y;
        let r = (1.0 - uh) - ul;
        y + y * r * 0.5
    }

    /// rsqrt of eight-lane batches on one path, bit for bit.
    struct Roots<'a>(&'a [f64]);

    impl BatchKernel for Roots<'_> {
        type Output = Vec<f64>;

        #[inline(always)]
        fn run<B: Lane>(self) -> Vec<f64> {
            let mut out = vec![0.0; self.0.len().div_ceil(8) * 8];
            for (k, chunk) in self.0.chunks(8).enumerate() {
                let mut xs = [1.0; 8];
                xs[..chunk.len()].copy_from_slice(chunk);
                rsqrt(B::from_lanes(&xs)).write_lanes(&mut out[8 * k..]);
            }
            out.truncate(self.0.len());
            out
        }
    }

    #[test]
    fn rsqrt_is_within_one_ulp_over_its_range_and_the_same_on_every_path() {
        // Every binade of the range at 64 mantissas in [1, 2), the range's ends, and the
        // magic constant's worst guesses (mantissas near 1 and near 2).
        let (lo, hi) = RSQRT_RANGE;
        let mut inputs = vec![
            lo,
            hi,
            1.0,
            2.0,
            4.0,
            0.25,
            0.5,
            f64::from_bits(0x3FFF_FFFF_FFFF_FFFF),
        ];
        let mut seed = 11;
        let mut e = lo.log2().ceil() as i32;
        while 2f64.powi(e) < hi {
            let binade = 2f64.powi(e);
            for _ in 0..64 {
                inputs.push((1.5 + 0.5 * pseudo_random(&mut seed)) * binade);
            }
            inputs.push(binade);
            inputs.push(f64::from_bits((2.0 * binade).to_bits() - 1));
            e += 1;
        }
        let scalar: Vec<f64> = inputs.iter().map(|&x| rsqrt(x)).collect();
        let mut worst = (0, 0.0);
        for (&x, &got) in inputs.iter().zip(&scalar) {
            let d = got.to_bits().abs_diff(exact_rsqrt(x).to_bits());
            if d > worst.0 {
                worst = (d, x);
            }
        }
        assert!(
            worst.0 <= 1,
            "rsqrt({:e}) is {} ulp from the exact value",
            worst.1,
            worst.0
        );
        for simd in paths_to_check(&Simd::ALL) {
            let got = run_on(simd, Roots(&inputs));
            for (k, (&a, &b)) in got.iter().zip(&scalar).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{}: rsqrt({:e})",
                    simd.name(),
                    inputs[k]
                );
            }
        }
    }
}
