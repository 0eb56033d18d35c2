//! Householder QR of a small matrix stored by columns, on a [`Lane`], keeping only R.
//!
//! It preconditions the one-sided Jacobi SVD (Drmač-Veselić): A·P = Q·R has the singular
//! values of R, and Jacobi on Rᵀ converges in fewer sweeps than on A, most with column
//! pivoting (R comes out graded). A 6×3 matrix becomes a 3×3 one, half the work per
//! rotation. Householder QR is backward stable column by column, so small singular
//! values keep the relative accuracy of Jacobi on A.

use super::{Lane, uniform_index};

/// Rᵀ by columns (column j = row j of R, zero above position j) and the column order:
/// column k of A·P is column `perm[k]` of A (an index held as a float, per lane). With
/// `PIVOT` the next column is always the one of largest remaining norm (the first such).
#[inline(always)]
pub fn r_transposed<L: Lane, const R: usize, const C: usize, const PIVOT: bool>(
    mut a: [[L; R]; C],
) -> ([[L; C]; C], [L; C]) {
    let zero = L::splat(0.0);
    // Loops, not closures, here and below: see `super::build_array`.
    let mut perm = [zero; C];
    for (k, p) in perm.iter_mut().enumerate() {
        *p = L::splat(k as f64);
    }
    for k in 0..C {
        // Squared norms of the columns' trailing parts (rows k..), recomputed exactly.
        let mut norms = [zero; C];
        for c in k..C {
            let mut sum = a[c][k] * a[c][k];
            for i in k + 1..R {
                sum = a[c][i].mul_add(a[c][i], sum);
            }
            norms[c] = sum;
        }
        if PIVOT {
            let mut best = norms[k];
            let mut piv = L::splat(k as f64);
            for c in k + 1..C {
                let take = best.less(norms[c]);
                best = L::select(take, norms[c], best);
                piv = L::select(take, L::splat(c as f64), piv);
            }
            match uniform_index(piv) {
                // The same column in every lane (the usual case): moved whole, the bits
                // of the selects below.
                Some(c) if c == k => {}
                Some(c) => {
                    a.swap(k, c);
                    norms.swap(k, c);
                    perm.swap(k, c);
                }
                None => {
                    for c in k + 1..C {
                        let swap = piv.equal(L::splat(c as f64));
                        for i in 0..R {
                            let (x, y) = (a[k][i], a[c][i]);
                            a[k][i] = L::select(swap, y, x);
                            a[c][i] = L::select(swap, x, y);
                        }
                        let (x, y) = (norms[k], norms[c]);
                        norms[k] = L::select(swap, y, x);
                        norms[c] = L::select(swap, x, y);
                        let (x, y) = (perm[k], perm[c]);
                        perm[k] = L::select(swap, y, x);
                        perm[c] = L::select(swap, x, y);
                    }
                }
            }
        }
        // Reflector H = I − β·v·vᵀ taking column k's trailing part x to (α, 0, …, 0):
        // α = −sgn(x₀)·|x|, v = x − α·e₀, vᵀv = 2|x|(|x| + |x₀|) = −2α·v₀.
        let sigma = norms[k].sqrt();
        let x0 = a[k][k];
        let alpha = L::select(x0.less(zero), sigma, -sigma);
        let v0 = x0 - alpha;
        let product = alpha * v0;
        // A zero column needs no reflection (β = 0 leaves the others as they are).
        let beta = L::select(product.equal(zero), zero, -(L::splat(1.0) / product));
        for c in k + 1..C {
            let mut w = v0 * a[c][k];
            for i in k + 1..R {
                w = a[k][i].mul_add(a[c][i], w);
            }
            let f = beta * w;
            a[c][k] = (-f).mul_add(v0, a[c][k]);
            for i in k + 1..R {
                a[c][i] = (-f).mul_add(a[k][i], a[c][i]);
            }
        }
        a[k][k] = alpha;
    }
    // Row j of R is (0, …, 0, a[j][j], a[j+1][j], …).
    let mut rt = [[zero; C]; C];
    for j in 0..C {
        for i in j..C {
            rt[j][i] = a[i][j];
        }
    }
    (rt, perm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::pseudo_random;
    use nalgebra::{DMatrix, SMatrix};
    use wide::f64x4;

    fn random_cols<const R: usize, const C: usize>(seed: &mut u64) -> [[f64; R]; C] {
        std::array::from_fn(|_| std::array::from_fn(|_| pseudo_random(seed)))
    }

    /// Rᵀ·R = (A·P)ᵀ·(A·P), R upper triangular, and the order a permutation.
    fn check<const R: usize, const C: usize, const PIVOT: bool>(cols: [[f64; R]; C]) {
        let (rt, perm) = r_transposed::<f64, R, C, PIVOT>(cols);
        let mut order: Vec<usize> = perm.iter().map(|p| *p as usize).collect();
        let a = DMatrix::from_fn(R, C, |i, j| cols[order[j]][i]);
        let r = DMatrix::from_fn(C, C, |i, j| rt[i][j]);
        for j in 0..C {
            for i in j + 1..C {
                assert_eq!(r[(i, j)], 0.0);
            }
        }
        let residual = (r.transpose() * &r - a.transpose() * &a).amax();
        assert!(residual < 1e-13 * (a.transpose() * &a).amax(), "{residual}");
        order.sort();
        assert_eq!(order, (0..C).collect::<Vec<_>>());
        if PIVOT {
            // Graded: |r_00| ≥ |r_11| ≥ … (each pivot takes the largest remaining norm).
            for k in 1..C {
                assert!(r[(k, k)].abs() <= r[(k - 1, k - 1)].abs() * (1.0 + 1e-12));
            }
        }
    }

    #[test]
    fn r_factor_matches_the_gram_matrix() {
        let mut seed = 17;
        for _ in 0..200 {
            check::<6, 6, true>(random_cols(&mut seed));
            check::<6, 6, false>(random_cols(&mut seed));
            check::<6, 3, false>(random_cols(&mut seed));
            check::<6, 3, true>(random_cols(&mut seed));
        }
    }

    #[test]
    fn singular_values_are_those_of_a() {
        let mut seed = 23;
        for _ in 0..100 {
            let cols: [[f64; 6]; 3] = random_cols(&mut seed);
            let (rt, _) = r_transposed::<f64, 6, 3, false>(cols);
            let want = SMatrix::<f64, 6, 3>::from_fn(|i, j| cols[j][i]).singular_values();
            let got = SMatrix::<f64, 3, 3>::from_fn(|i, j| rt[j][i]).singular_values();
            let (mut want, mut got) = (want.as_slice().to_vec(), got.as_slice().to_vec());
            want.sort_by(f64::total_cmp);
            got.sort_by(f64::total_cmp);
            for (a, b) in want.iter().zip(&got) {
                assert!((a - b).abs() < 1e-14 * want[2]);
            }
        }
    }

    #[test]
    fn zero_and_rank_deficient_columns() {
        let mut seed = 29;
        let mut cols: [[f64; 6]; 6] = random_cols(&mut seed);
        cols[2] = [0.0; 6];
        cols[4] = cols[1];
        check::<6, 6, true>(cols);
        check::<6, 6, false>(cols);
        let (rt, _) = r_transposed::<f64, 6, 6, true>([[0.0; 6]; 6]);
        assert!(rt.iter().flatten().all(|v| *v == 0.0));
    }

    #[test]
    fn jacobi_on_r_transposed_matches_plain_jacobi_and_keeps_small_values_accurate() {
        use crate::linalg::jacobi::{orthogonalize, singular_values, squared_norms};
        // A = Q1·diag(σ)·Q2 with cond(A) = 1e6, as in the Jacobi kernel's own test; then
        // random matrices against the plain one-sided Jacobi.
        let sigma = [1.0, 0.3, 1e-2, 1e-3, 1e-4, 1e-6];
        let a = crate::linalg::matrix_with_singular_values(&sigma);
        let graded: [[f64; 6]; 6] = std::array::from_fn(|j| std::array::from_fn(|i| a[(i, j)]));
        let mut seed = 37;
        let mut cases = vec![graded];
        cases.extend((0..100).map(|_| random_cols::<6, 6>(&mut seed)));
        for (n, cols) in cases.iter().enumerate() {
            let (rt, _) = r_transposed::<f64, 6, 6, true>(*cols);
            let mut rt = [rt];
            orthogonalize(&mut rt, None);
            let mut fast = squared_norms(&rt[0]).map(f64::sqrt);
            let mut plain = singular_values(*cols);
            fast.sort_by(|a, b| b.total_cmp(a));
            plain.sort_by(|a, b| b.total_cmp(a));
            for k in 0..6 {
                assert!(
                    ((fast[k] - plain[k]) / plain[k]).abs() < 1e-12,
                    "case {n}: {fast:?} vs {plain:?}"
                );
                if n == 0 {
                    assert!(((fast[k] - sigma[k]) / sigma[k]).abs() < 1e-8, "{fast:?}");
                }
            }
        }
    }

    #[test]
    fn four_lanes_give_the_scalar_results_bitwise() {
        // Independent matrices pivot differently in each lane (columns swapped by
        // selects); near copies of one matrix pivot alike (columns moved whole).
        let mut seed = 31;
        let independent: Vec<[[f64; 6]; 6]> = (0..4).map(|_| random_cols(&mut seed)).collect();
        let base = random_cols::<6, 6>(&mut seed);
        let near_copies: Vec<[[f64; 6]; 6]> = (0..4)
            .map(|l| base.map(|col| col.map(|x| x * (1.0 + 1e-9 * l as f64))))
            .collect();
        for mats in [independent, near_copies] {
            let packed: [[f64x4; 6]; 6] = std::array::from_fn(|c| {
                std::array::from_fn(|i| f64x4::new(std::array::from_fn(|l| mats[l][c][i])))
            });
            let (rt, perm) = r_transposed::<f64x4, 6, 6, true>(packed);
            for (l, m) in mats.iter().enumerate() {
                let (want, want_perm) = r_transposed::<f64, 6, 6, true>(*m);
                for j in 0..6 {
                    assert_eq!(perm[j].to_array()[l], want_perm[j]);
                    for i in 0..6 {
                        assert_eq!(rt[j][i].to_array()[l].to_bits(), want[j][i].to_bits());
                    }
                }
            }
        }
    }
}
