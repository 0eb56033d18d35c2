//! LU decomposition with partial pivoting of a 6×6 matrix, for det(Jx) and Jx⁻¹, on a
//! [`Lane`]: one matrix, or four side by side.
//!
//! The algorithm is nalgebra's `LU` (pivot = the first row of largest |a_ik|, multipliers
//! scaled by 1/pivot, a column without pivot skipped). Rows are swapped lane by lane with
//! selects, so four matrices pivot independently and each lane gets exactly what the
//! `f64` code gives for its matrix.

use super::{Lane, uniform_index};

const N: usize = 6;

/// P·A = L·U by rows: L unit lower triangular below the diagonal, U on and above it.
#[derive(Debug, Clone, Copy)]
pub struct Lu6<L: Lane> {
    lu: [[L; N]; N],
    /// Row `k` of P·A is row `perm[k]` of A (an index held as a float, per lane).
    perm: [L; N],
    /// det(P) = ±1.
    sign: L,
}

impl<L: Lane> Lu6<L> {
    /// Decomposes `a`, given by rows.
    #[inline(always)]
    pub fn new(mut a: [[L; N]; N]) -> Self {
        let zero = L::splat(0.0);
        // Loops, not closures, here and below: see `build_array`.
        let mut perm = [zero; N];
        for (k, p) in perm.iter_mut().enumerate() {
            *p = L::splat(k as f64);
        }
        let mut sign = L::splat(1.0);
        for k in 0..N {
            let mut piv = L::splat(k as f64);
            let mut best = a[k][k].abs();
            for i in k + 1..N {
                let v = a[i][k].abs();
                let take = best.less(v);
                best = L::select(take, v, best);
                piv = L::select(take, L::splat(i as f64), piv);
            }
            match uniform_index(piv) {
                // Every lane keeps its row, or every lane takes the same one (neighbouring
                // poses mostly pivot alike): the rows move whole, the same bits as the
                // selects below, for a fraction of their work.
                Some(i) if i == k => {}
                Some(i) => {
                    a.swap(k, i);
                    perm.swap(k, i);
                    sign = -sign;
                }
                None => {
                    for i in k + 1..N {
                        let swap = piv.equal(L::splat(i as f64));
                        for j in 0..N {
                            let (x, y) = (a[k][j], a[i][j]);
                            a[k][j] = L::select(swap, y, x);
                            a[i][j] = L::select(swap, x, y);
                        }
                        let (x, y) = (perm[k], perm[i]);
                        perm[k] = L::select(swap, y, x);
                        perm[i] = L::select(swap, x, y);
                        sign = L::select(swap, -sign, sign);
                    }
                }
            }
            let diag = a[k][k];
            // No pivot in this column (all zero): leave it, as nalgebra does.
            let skip = diag.equal(zero);
            let inv_diag = L::splat(1.0) / diag;
            for i in k + 1..N {
                let factor = L::select(skip, a[i][k], a[i][k] * inv_diag);
                let factor_or_zero = L::select(skip, zero, factor);
                a[i][k] = factor;
                for j in k + 1..N {
                    a[i][j] = (-factor_or_zero).mul_add(a[k][j], a[i][j]);
                }
            }
        }
        Lu6 { lu: a, perm, sign }
    }

    #[inline(always)]
    pub fn determinant(&self) -> L {
        let mut det = self.sign;
        for k in 0..N {
            det = det * self.lu[k][k];
        }
        det
    }

    /// A⁻¹ by rows; NaN in the lanes where U has a zero on its diagonal.
    #[inline(always)]
    pub fn inverse(&self) -> [[L; N]; N] {
        let lu = &self.lu;
        let zero = L::splat(0.0);
        let one = L::splat(1.0);
        // Solve L·U·X = P, whole rows of X at a time: forward with L, back with U.
        let mut x = [[zero; N]; N];
        for k in 0..N {
            // Row k of P: e_perm[k], written directly where every lane has the same.
            match uniform_index(self.perm[k]) {
                Some(c) => x[k][c] = one,
                None => {
                    for c in 0..N {
                        x[k][c] = L::select(self.perm[k].equal(L::splat(c as f64)), one, zero);
                    }
                }
            }
        }
        for i in 1..N {
            for k in 0..i {
                for c in 0..N {
                    x[i][c] = (-lu[i][k]).mul_add(x[k][c], x[i][c]);
                }
            }
        }
        let mut singular = lu[0][0].equal(zero);
        for i in (0..N).rev() {
            for k in i + 1..N {
                for c in 0..N {
                    x[i][c] = (-lu[i][k]).mul_add(x[k][c], x[i][c]);
                }
            }
            singular = L::or(singular, lu[i][i].equal(zero));
            let inv_diag = one / lu[i][i];
            for c in 0..N {
                x[i][c] = x[i][c] * inv_diag;
            }
        }
        if L::any(singular) {
            let nan = L::splat(f64::NAN);
            for row in &mut x {
                for v in row {
                    *v = L::select(singular, nan, *v);
                }
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::pseudo_random;
    use nalgebra::Matrix6;
    use wide::f64x4;

    fn random_rows(seed: &mut u64) -> [[f64; N]; N] {
        std::array::from_fn(|_| std::array::from_fn(|_| pseudo_random(seed)))
    }

    #[test]
    fn matches_nalgebra_lu() {
        let mut seed = 5;
        for _ in 0..500 {
            let rows = random_rows(&mut seed);
            let m = Matrix6::from_fn(|i, j| rows[i][j]);
            let ours = Lu6::new(rows);
            let reference = m.lu();
            let det = reference.determinant();
            assert!(
                (ours.determinant() - det).abs() <= 1e-13 * det.abs().max(1e-300),
                "{} vs {det}",
                ours.determinant()
            );
            let inv = ours.inverse();
            let want = reference.try_inverse().unwrap();
            let scale = want.amax();
            for i in 0..N {
                for j in 0..N {
                    assert!(
                        (inv[i][j] - want[(i, j)]).abs() <= 1e-12 * scale,
                        "({i}, {j})"
                    );
                }
            }
            let product = m * Matrix6::from_fn(|i, j| inv[i][j]);
            assert!((product - Matrix6::identity()).amax() < 1e-10 * scale);
        }
    }

    #[test]
    fn singular_matrices_give_a_zero_determinant_and_a_nan_inverse() {
        let mut rows = [[0.0; N]; N];
        for (i, row) in rows.iter_mut().enumerate() {
            row[i] = 1.0 + i as f64;
        }
        rows[4] = rows[2];
        for rows in [rows, [[0.0; N]; N]] {
            let lu = Lu6::new(rows);
            assert_eq!(lu.determinant(), 0.0);
            assert!(lu.inverse().iter().flatten().all(|v| v.is_nan()));
        }
    }

    #[test]
    fn pivoting_follows_the_largest_entry() {
        // A signed permutation matrix: exact only if every column pivots to its entry.
        let mut rows = [[0.0; N]; N];
        let perm = [3, 0, 5, 1, 4, 2];
        for (i, &p) in perm.iter().enumerate() {
            rows[i][p] = if i % 2 == 0 { 2.0 } else { -0.5 };
        }
        let lu = Lu6::new(rows);
        let inv = lu.inverse();
        for (i, &p) in perm.iter().enumerate() {
            assert_eq!(inv[p][i], 1.0 / rows[i][p]);
        }
        assert_eq!(
            lu.determinant(),
            Matrix6::from_fn(|i, j| rows[i][j]).determinant()
        );
    }

    #[test]
    fn four_lanes_give_the_scalar_results_bitwise() {
        // Independent matrices pivot differently in each lane (rows swapped by selects);
        // near copies of one matrix pivot alike (rows moved whole).
        let mut seed = 9;
        let mut independent: Vec<[[f64; N]; N]> = (0..4).map(|_| random_rows(&mut seed)).collect();
        independent[2][3] = independent[2][1]; // one singular lane among regular ones
        let base = random_rows(&mut seed);
        let near_copies: Vec<[[f64; N]; N]> = (0..4)
            .map(|l| base.map(|row| row.map(|x| x * (1.0 + 1e-9 * l as f64))))
            .collect();
        for mats in [independent, near_copies] {
            let packed: [[f64x4; N]; N] = std::array::from_fn(|i| {
                std::array::from_fn(|j| f64x4::new(std::array::from_fn(|l| mats[l][i][j])))
            });
            let lanes = Lu6::new(packed);
            let (det, inv) = (lanes.determinant().to_array(), lanes.inverse());
            for (l, m) in mats.iter().enumerate() {
                let scalar = Lu6::new(*m);
                assert_eq!(det[l].to_bits(), scalar.determinant().to_bits());
                let want = scalar.inverse();
                for i in 0..N {
                    for j in 0..N {
                        assert_eq!(inv[i][j].to_array()[l].to_bits(), want[i][j].to_bits());
                    }
                }
            }
        }
    }
}
