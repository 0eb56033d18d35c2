//! One-sided (Hestenes) Jacobi SVD of small matrices stored by columns.
//!
//! Plane rotations applied from the right make the columns mutually orthogonal; their
//! norms are then the singular values. Unlike an eigen-solve of AᵀA it keeps high
//! relative accuracy on the smallest singular value, which is what users read next to
//! singularities. Matrices are `[[L; R]; C]`: C columns of R rows.
//!
//! The kernel runs M independent matrices in one loop: a rotation is a chain of a square
//! root and a reciprocal square root (by multiplies, see `rotation`), and interleaving
//! independent chains hides their latency. A lane that needs no rotation is left bitwise
//! untouched (by select, not by an identity rotation, which could turn -0 into +0 or 0·∞
//! into NaN), so each matrix and lane ends exactly as it would if run alone: the batched
//! metrics equal the scalar ones.

use super::roots::{RSQRT_RANGE, rsqrt};
use super::{Lane, build_array, map_array};

/// Sweeps after which the iteration stops even if not converged (it converges in 4–6,
/// the last one rotating nothing).
const MAX_SWEEPS: usize = 40;

/// (|x|², |y|², x·y), each summed in two halves to shorten the dependency chain.
#[inline(always)]
fn dots<L: Lane, const R: usize>(x: &[L; R], y: &[L; R]) -> (L, L, L) {
    let h = R / 2;
    let (mut a0, mut b0, mut g0) = (x[0] * x[0], y[0] * y[0], x[0] * y[0]);
    let (mut a1, mut b1, mut g1) = (x[h] * x[h], y[h] * y[h], x[h] * y[h]);
    for i in 1..h {
        a0 = x[i].mul_add(x[i], a0);
        b0 = y[i].mul_add(y[i], b0);
        g0 = x[i].mul_add(y[i], g0);
    }
    for i in h + 1..R {
        a1 = x[i].mul_add(x[i], a1);
        b1 = y[i].mul_add(y[i], b1);
        g1 = x[i].mul_add(y[i], g1);
    }
    (a0 + a1, b0 + b1, g0 + g1)
}

/// The Jacobi rotation (c, s) that makes columns with squared norms α, β and inner
/// product γ orthogonal: t = tan θ = sgn(ζ)/(|ζ| + √(1 + ζ²)), ζ = (β − α)/2γ, rewritten
/// with d = β − α and g = 2γ: w = |d| + √(d² + g²), c = w/√(w² + g²),
/// s = sgn(d)·g/√(w² + g²). The normalisation 1/√(w² + g²) is [`rsqrt`]'s, by multiplies
/// and adds, so that a rotation takes the divider (which square roots and divisions
/// share) once instead of three times; the lanes of `needs` where w² + g² is outside
/// rsqrt's range (norms near under- or overflow) take the square root and the division.
#[inline(always)]
fn rotation<L: Lane>(alpha: L, beta: L, gamma: L, needs: L::Mask) -> (L, L) {
    let zero = L::splat(0.0);
    let d = beta - alpha;
    let g = gamma + gamma;
    let r = d.mul_add(d, g * g).sqrt();
    let w = d.abs() + r;
    let norm2 = w.mul_add(w, g * g);
    let (lo, hi) = RSQRT_RANGE;
    let inside = L::and(L::splat(lo).less(norm2), norm2.less(L::splat(hi)));
    let outside = L::and(needs, L::not(inside));
    let mut inv = rsqrt(norm2);
    if L::any(outside) {
        inv = L::select(outside, L::splat(1.0) / norm2.sqrt(), inv);
    }
    let signed_g = L::select(d.less(zero), -g, g);
    (w * inv, signed_g * inv)
}

/// Rotates the columns of each `a[m]` until orthogonal (cyclic by rows, which suits the
/// graded Rᵀ of a pivoted QR best); accumulates the rotations into `v[m]` when given.
#[inline(always)]
pub fn orthogonalize<L: Lane, const R: usize, const C: usize, const M: usize>(
    a: &mut [[[L; R]; C]; M],
    mut v: Option<&mut [[[L; C]; C]; M]>,
) {
    // Rotate when |γ| > tol·√(αβ), compared squared to spare a square root.
    let tol = f64::EPSILON * R as f64;
    let tol2 = L::splat(tol * tol);
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..C {
            for q in p + 1..C {
                // Straight-line over the M matrices, one branch for all of them.
                // Filled in place, not by build_array: for M = 3 its copy out is a
                // call to memcpy at every pair. (build_array itself filling first was
                // slower on the reduced path: the README's Speed, session 16.)
                let zero = L::splat(0.0);
                let mut d = [(zero, zero, zero); M];
                for m in 0..M {
                    d[m] = dots(&a[m][p], &a[m][q]);
                }
                let needs: [L::Mask; M] = map_array(
                    d,
                    #[inline(always)]
                    |(alpha, beta, gamma)| (tol2 * alpha * beta).less(gamma * gamma),
                );
                if !needs.iter().any(|n| L::any(*n)) {
                    continue;
                }
                rotated = true;
                // All M rotations first: their square roots and reciprocal roots overlap.
                let mut cs = [(zero, zero); M];
                for m in 0..M {
                    cs[m] = rotation(d[m].0, d[m].1, d[m].2, needs[m]);
                }
                for m in 0..M {
                    let (c, s) = cs[m];
                    rotate(&mut a[m], p, q, c, s, needs[m]);
                    if let Some(v) = v.as_deref_mut() {
                        rotate(&mut v[m], p, q, c, s, needs[m]);
                    }
                }
            }
        }
        if !rotated {
            break;
        }
    }
}

/// Columns p, q ← (c·x − s·y, s·x + c·y) in the lanes of `needs`, unchanged elsewhere.
/// c·x − s·y is c·x + (−s)·y: negating s once gives the bits of negating each s·y
/// (rounding is symmetric). Where every lane rotates (most pairs of the early sweeps) the
/// selects are skipped: on AVX2 they take the ports the multiplies need.
#[inline(always)]
fn rotate<L: Lane, const R: usize, const C: usize>(
    a: &mut [[L; R]; C],
    p: usize,
    q: usize,
    c: L,
    s: L,
    needs: L::Mask,
) {
    let minus_s = -s;
    if L::all(needs) {
        for i in 0..R {
            let (x, y) = (a[p][i], a[q][i]);
            a[p][i] = c.mul_add(x, minus_s * y);
            a[q][i] = s.mul_add(x, c * y);
        }
        return;
    }
    for i in 0..R {
        let (x, y) = (a[p][i], a[q][i]);
        a[p][i] = L::select(needs, c.mul_add(x, minus_s * y), x);
        a[q][i] = L::select(needs, s.mul_add(x, c * y), y);
    }
}

/// Squared column norms.
#[inline(always)]
pub fn squared_norms<L: Lane, const R: usize, const C: usize>(a: &[[L; R]; C]) -> [L; C] {
    build_array(
        #[inline(always)]
        |c| dots(&a[c], &a[c]).0,
    )
}

/// The singular values of `a`, in column order (not sorted).
#[inline]
pub fn singular_values<L: Lane, const R: usize, const C: usize>(a: [[L; R]; C]) -> [L; C] {
    let mut a = [a];
    orthogonalize::<L, R, C, 1>(&mut a, None);
    map_array(squared_norms(&a[0]), L::sqrt)
}

/// The singular values of `a` (column order, not sorted) and the right singular vectors:
/// `v[k]` is the unit vector that goes with value `k`.
#[inline]
pub fn singular_values_and_right_vectors<L: Lane, const R: usize, const C: usize>(
    a: [[L; R]; C],
) -> ([L; C], [[L; C]; C]) {
    let mut a = [a];
    let mut v = [identity::<L, C>()];
    orthogonalize::<L, R, C, 1>(&mut a, Some(&mut v));
    (map_array(squared_norms(&a[0]), L::sqrt), v[0])
}

/// The identity, by columns.
#[inline(always)]
pub fn identity<L: Lane, const C: usize>() -> [[L; C]; C] {
    build_array(
        #[inline(always)]
        |k| {
            build_array(
                #[inline(always)]
                |i| L::splat(if i == k { 1.0 } else { 0.0 }),
            )
        },
    )
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::pseudo_random;
    use nalgebra::SMatrix;

    #[test]
    fn matches_nalgebra_svd_on_random_matrices() {
        let mut seed = 7;
        for _ in 0..200 {
            let cols: [[f64; 6]; 6] =
                std::array::from_fn(|_| std::array::from_fn(|_| pseudo_random(&mut seed)));
            let m = SMatrix::<f64, 6, 6>::from_fn(|i, j| cols[j][i]);
            let mut ours = singular_values(cols);
            ours.sort_by(f64::total_cmp);
            let mut reference: Vec<f64> = m.singular_values().iter().copied().collect();
            reference.sort_by(f64::total_cmp);
            for (a, b) in ours.iter().zip(&reference) {
                assert!((a - b).abs() <= 1e-12 * reference[5], "{a} vs {b}");
            }
        }
    }

    #[test]
    fn smallest_singular_value_is_accurate_where_the_gram_matrix_is_not() {
        // A = Q1 · diag(σ) · Q2 with cond(A) = 1e6. The SVD error is about ε·σ_max, so
        // σ_min comes out to ~1e-10 relative; the eigenvalues of AᵀA lose ε·cond² ≈ 2e-4.
        let sigma = [1.0, 0.3, 1e-2, 1e-3, 1e-4, 1e-6];
        let a = crate::linalg::matrix_with_singular_values(&sigma);
        let cols: [[f64; 6]; 6] = std::array::from_fn(|j| std::array::from_fn(|i| a[(i, j)]));
        let mut ours = singular_values(cols);
        ours.sort_by(|a, b| b.total_cmp(a));
        for (got, want) in ours.iter().zip(&sigma) {
            assert!(((got - want) / want).abs() < 1e-8, "{got} vs {want}");
        }
        let gram_min = (a.transpose() * &a).symmetric_eigenvalues().min().sqrt();
        assert!(
            ((gram_min - 1e-6) / 1e-6).abs() > 1e-8,
            "the Gram route was expected to lose accuracy"
        );
    }

    #[test]
    fn right_vectors_diagonalise_the_gram_matrix() {
        let mut seed = 3;
        let cols: [[f64; 6]; 3] =
            std::array::from_fn(|_| std::array::from_fn(|_| pseudo_random(&mut seed)));
        let m = SMatrix::<f64, 6, 3>::from_fn(|i, j| cols[j][i]);
        let (sv, v) = singular_values_and_right_vectors(cols);
        let gram = m.transpose() * m;
        for k in 0..3 {
            let vk = nalgebra::Vector3::new(v[k][0], v[k][1], v[k][2]);
            let residual = gram * vk - vk * sv[k] * sv[k];
            assert!(residual.norm() < 1e-12, "{residual}");
            assert!((vk.norm() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn tiny_and_huge_matrices_have_the_scaled_singular_values() {
        // Scaled by powers of two, the squared norms fall outside rsqrt's range, where the
        // rotations take a square root and a division instead: the same values, scaled.
        let mut seed = 3;
        for _ in 0..50 {
            let cols: [[f64; 6]; 6] =
                std::array::from_fn(|_| std::array::from_fn(|_| pseudo_random(&mut seed)));
            let mut plain = singular_values(cols);
            plain.sort_by(f64::total_cmp);
            for e in [-252, -250, 248, 250] {
                let scale = 2f64.powi(e);
                let mut scaled = singular_values(cols.map(|c| c.map(|x| x * scale)));
                scaled.sort_by(f64::total_cmp);
                for (s, p) in scaled.iter().zip(&plain) {
                    let want = p * scale;
                    assert!(
                        (s - want).abs() <= 1e-13 * plain[5] * scale,
                        "2^{e}: {s:e} vs {want:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn lanes_and_interleaved_matrices_give_the_scalar_results_bitwise() {
        use crate::linalg::Twice;
        use wide::f64x4;
        let mut seed = 11;
        let mut poses: Vec<[[f64; 6]; 6]> = (0..16)
            .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| pseudo_random(&mut seed))))
            .collect();
        // Lanes that converge at once or never rotate sit next to ones that take long.
        poses[1] = [[0.0; 6]; 6];
        poses[5] = std::array::from_fn(|c| {
            std::array::from_fn(|i| if i == c { 1.0 + c as f64 } else { 0.0 })
        });
        poses[6][2] = [-0.0; 6];
        // Norms whose squares leave rsqrt's range take the division in their lanes only.
        for (k, scale) in [(3, 2f64.powi(-252)), (9, 2f64.powi(250))] {
            poses[k] = poses[k].map(|c| c.map(|x| x * scale));
        }
        let pack = |first: usize| -> [[Twice<f64x4>; 6]; 6] {
            std::array::from_fn(|c| {
                std::array::from_fn(|i| {
                    let v: [f64; 8] = std::array::from_fn(|l| poses[first + l][c][i]);
                    Twice::from_lanes(&v)
                })
            })
        };
        let mut packed = [pack(0), pack(8)];
        orthogonalize(&mut packed, None);
        for (k, pose) in poses.iter().enumerate() {
            let mut scalar = [*pose];
            orthogonalize(&mut scalar, None);
            for c in 0..6 {
                for i in 0..6 {
                    let got = packed[k / 8][c][i].lane(k % 8);
                    assert_eq!(
                        got.to_bits(),
                        scalar[0][c][i].to_bits(),
                        "pose {k} ({c}, {i})"
                    );
                }
            }
        }
    }
}
