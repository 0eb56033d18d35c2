//! Band membership of a 6×3 block's spectrum without its SVD, when the answer is clear.
//!
//! `in_band_t` and `in_band_r` only ask whether every eigenvalue of AᵀA (A = L·J_t or J_r)
//! lies in the band [lo, hi]; the reduced path writes no eigenvalue of these blocks. With
//! G = AᵀA (3×3), every eigenvalue is above s exactly when G − s·I is positive definite,
//! and below s when s·I − G is; an LDLᵀ factorization without pivoting says which, from
//! the signs of its three pivots. [`BandCheck::check`] factors four shifted matrices, at
//! lo·(1 ± m) and hi·(1 ± m) with m = [`MARGIN`]:
//! - inside when G − lo(1+m)·I and hi(1−m)·I − G are both definite,
//! - outside when G − lo(1−m)·I or hi(1+m)·I − G is not,
//! - undecided otherwise (an eigenvalue within m of an edge), or when G is not finite or
//!   too large for its rounding to stay well inside m·lo: the caller then takes the SVD.
//!
//! Why a decision is the one the SVD would give: LDLᵀ of a definite matrix is backward
//! stable (the computed pivots are those of H + E, ‖E‖ ≲ 10·ε·trace H), and G carries a
//! rounding of the same order; the guard keeps both below m·lo/4. So "inside" means every
//! true eigenvalue is at least m/2 (relative) inside the band, and "outside" that one is
//! at least m/2 beyond it, while the one-sided Jacobi's eigenvalues are within about
//! 1e-13 (relative) of the true ones. Decided lanes are therefore the SVD path's answer.

use crate::linalg::{Lane, map_array};
use crate::metrics::Band;

/// The relative distance from a band edge below which the SVD decides.
pub(super) const MARGIN: f64 = 1e-9;

/// The shifts of one band; `None` from [`BandCheck::new`] when the band is not a finite
/// positive interval (an edge at 0 or ∞ is left to the SVD).
#[derive(Debug, Clone, Copy)]
pub(super) struct BandCheck {
    low_inside: f64,
    low_outside: f64,
    high_inside: f64,
    high_outside: f64,
    /// The largest trace whose rounding stays below m·lo/4.
    trace_limit: f64,
}

/// Per lane: whether the check decided, and if so whether the spectrum is in the band.
pub(super) struct Verdict<L: Lane> {
    pub(super) decided: L::Mask,
    pub(super) inside: L::Mask,
}

impl BandCheck {
    pub(super) fn new(band: &Band) -> Option<BandCheck> {
        let (lo, hi) = (band.low, band.high);
        if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
            return None;
        }
        Some(BandCheck {
            low_inside: lo * (1.0 + MARGIN),
            low_outside: lo * (1.0 - MARGIN),
            high_inside: hi * (1.0 - MARGIN),
            high_outside: hi * (1.0 + MARGIN),
            trace_limit: lo * MARGIN / (4.0 * 64.0 * f64::EPSILON),
        })
    }

    /// The verdict on the eigenvalues of AᵀA, A given by its three columns.
    #[inline(always)]
    pub(super) fn check<L: Lane>(&self, a: &[[L; 6]; 3]) -> Verdict<L> {
        let g = gram(a);
        let trace = g[0] + g[3] + g[5];
        let zero = L::splat(0.0);
        // Every entry finite (0·x is 0 only then) and the trace small enough.
        let mut usable = trace.less(L::splat(self.trace_limit));
        for x in g {
            usable = L::and(usable, (x * zero).equal(zero));
        }
        let (up, down) = (L::splat(1.0), L::splat(-1.0));
        let inside = L::and(
            definite(g, up, L::splat(self.low_inside)),
            definite(g, down, L::splat(self.high_inside)),
        );
        let outside = L::or(
            L::not(definite(g, up, L::splat(self.low_outside))),
            L::not(definite(g, down, L::splat(self.high_outside))),
        );
        Verdict {
            decided: L::and(usable, L::or(inside, outside)),
            inside,
        }
    }
}

/// G = AᵀA as (g11, g21, g31, g22, g32, g33).
#[inline(always)]
fn gram<L: Lane>(a: &[[L; 6]; 3]) -> [L; 6] {
    // A function, not a closure: see `crate::linalg::build_array`.
    #[inline(always)]
    fn dot<L: Lane>(x: &[L; 6], y: &[L; 6]) -> L {
        let mut sum = x[0] * y[0];
        for i in 1..6 {
            sum = x[i].mul_add(y[i], sum);
        }
        sum
    }
    [
        dot(&a[0], &a[0]),
        dot(&a[1], &a[0]),
        dot(&a[2], &a[0]),
        dot(&a[1], &a[1]),
        dot(&a[2], &a[1]),
        dot(&a[2], &a[2]),
    ]
}

/// Whether sign·G − sign·s·I is positive definite: the three pivots of its LDLᵀ are
/// positive (a NaN pivot is not).
#[inline(always)]
fn definite<L: Lane>(g: [L; 6], sign: L, s: L) -> L::Mask {
    let zero = L::splat(0.0);
    let [h11, h21, h31, h22, h32, h33] = map_array(
        g,
        #[inline(always)]
        |x| sign * x,
    );
    let shift = sign * s;
    let d1 = h11 - shift;
    let inv1 = L::splat(1.0) / d1;
    let (l21, l31) = (h21 * inv1, h31 * inv1);
    let d2 = (-l21).mul_add(h21, h22 - shift);
    let e32 = (-l31).mul_add(h21, h32);
    let d3 = (-e32).mul_add(e32 / d2, (-l31).mul_add(h31, h33 - shift));
    L::and(L::and(zero.less(d1), zero.less(d2)), zero.less(d3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::jacobi::singular_values;

    /// A 6×3 matrix with singular values `sigma` (columns: orthonormal U scaled, then
    /// mixed by a rotation), from a seed.
    fn block(sigma: [f64; 3], seed: u64) -> [[f64; 6]; 3] {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // Gram-Schmidt on three random 6-vectors: orthonormal u_k.
        let mut u = [[0.0; 6]; 3];
        for k in 0..3 {
            let mut v: [f64; 6] = std::array::from_fn(|_| next());
            for j in 0..k {
                let d: f64 = (0..6).map(|i| v[i] * u[j][i]).sum();
                for i in 0..6 {
                    v[i] -= d * u[j][i];
                }
            }
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            u[k] = v.map(|x| x / n);
        }
        // A rotation about a random axis mixes the columns: A = U·Σ·Vᵀ.
        let (a, b) = (next() * 6.0, next() * 6.0);
        let v = [
            [a.cos(), a.sin() * b.cos(), a.sin() * b.sin()],
            [-a.sin(), a.cos() * b.cos(), a.cos() * b.sin()],
            [0.0, -b.sin(), b.cos()],
        ];
        std::array::from_fn(|c| {
            std::array::from_fn(|i| (0..3).map(|k| u[k][i] * sigma[k] * v[c][k]).sum())
        })
    }

    fn svd_in_band(band: &Band, a: [[f64; 6]; 3]) -> bool {
        singular_values(a).iter().all(|s| band.contains(s * s))
    }

    #[test]
    fn decided_verdicts_are_the_svds_and_only_edges_are_left_undecided() {
        let band = Band::default();
        let check = BandCheck::new(&band).unwrap();
        let (mut decided, mut near_edges) = (0, 0);
        for seed in 0..20_000u64 {
            // Squared singular values spread over [1/30, 30]; in one case of four, one
            // within 1e-12 (relative) of an edge and the others well inside [1/3, 3],
            // so that the answer hangs on that one.
            let spread = |k: u64| 30f64.powf(((seed * 7 + k * 13) % 97) as f64 / 48.0 - 1.0);
            let mut s2 = [spread(0), spread(1), spread(2)];
            if seed % 4 == 0 {
                let edge = if seed % 8 == 0 { band.low } else { band.high };
                s2 = s2.map(|s| s.clamp(1.0 / 3.0, 3.0));
                s2[(seed % 3) as usize] = edge * (1.0 + 1e-12 * ((seed % 5) as f64 - 2.0));
                near_edges += 1;
            }
            let a = block(s2.map(f64::sqrt), seed);
            let v = check.check::<f64>(&a);
            if seed % 4 == 0 {
                assert!(!v.decided, "seed {seed}: {s2:?} is within 1e-12 of an edge");
            }
            if v.decided {
                decided += 1;
                assert_eq!(v.inside, svd_in_band(&band, a), "seed {seed}: {s2:?}");
            }
        }
        assert!(near_edges == 5000 && decided > 14_000, "decided {decided}");
    }

    #[test]
    fn non_finite_blocks_and_open_bands_are_left_to_the_svd() {
        let check = BandCheck::new(&Band::default()).unwrap();
        let mut a = block([1.0, 1.0, 1.0], 3);
        assert!(check.check::<f64>(&a).decided);
        for bad in [f64::NAN, f64::INFINITY] {
            a[1][2] = bad;
            assert!(!check.check::<f64>(&a).decided, "{bad}");
        }
        let open = [(0.0, 9.0), (1.0 / 9.0, f64::INFINITY), (2.0, 1.0)];
        for (low, high) in open {
            assert!(
                BandCheck::new(&Band { low, high }).is_none(),
                "{low}, {high}"
            );
        }
    }
}
