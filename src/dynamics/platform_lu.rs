//! The platform's 6×6 system (step 4 of [`super::newton_euler`]): Gaussian elimination
//! with partial pivoting, factored once and solved for several right-hand sides with whole
//! rows in SIMD lanes, each bitwise the scalar elimination (tested against it).

use super::SINGULAR;
use crate::linalg::Lane;
use crate::linalg::lane::lane_indices;

/// The 6×6 system of step 4 by Gaussian elimination with partial pivoting, factored once
/// for any number of right-hand sides: each solve makes the operations (so gives the bits)
/// of eliminating its right-hand side alongside the matrix. Rows are padded to eight
/// columns and updated whole in SIMD lanes; the columns left of a step's pivot are never
/// read again, so what the whole-row update leaves there does not matter.
#[derive(Debug, Clone, Copy)]
pub(super) struct Lu6 {
    /// The rows after elimination (their upper triangle is read).
    upper: [[f64; 8]; 6],
    /// The row swapped with row k at step k.
    pivot: [usize; 6],
    /// factor[k][i]: the multiple of row k taken from row i > k at step k.
    factor: [[f64; 6]; 6],
}

impl Lu6 {
    /// `None` when a pivot is (relatively) zero. Rows in the lanes of `Row`. (The kernels
    /// hand their rows over in lanes already: [`Lu6::factor_rows`].)
    #[cfg(test)]
    pub(super) fn factor<Row: Lane>(a: &[[f64; 6]; 6]) -> Option<Lu6> {
        Self::factor_rows(rows_of::<Row>(a))
    }

    /// [`Lu6::factor`] of the rows `rows[i]`, whose lanes past the sixth must be zero;
    /// `None` when a pivot is (relatively) zero.
    #[inline(always)]
    pub(super) fn factor_rows<Row: Lane>(rows: [Row; 6]) -> Option<Lu6> {
        let mut m = [[0.0; 8]; 6];
        for (m, row) in m.iter_mut().zip(rows) {
            row.write_lanes(m);
        }
        debug_assert!(m.iter().all(|row| row[6] == 0.0 && row[7] == 0.0));
        let (mut pivot, mut factor) = ([0; 6], [[0.0; 6]; 6]);
        eliminate::<Row>(&mut m, &mut pivot, &mut factor).then_some(Lu6 {
            upper: m,
            pivot,
            factor,
        })
    }

    /// The solution of the one system with rows `rows[i]` (the lanes past the sixth zero)
    /// and right-hand side `rhs`, bitwise what [`Lu6::solve`] gives for it; `None` when a
    /// pivot is (relatively) zero. The right-hand side rides in lane 6 of the rows, so the
    /// row updates of the elimination are its forward substitution (the same operations
    /// in the same order); only the back substitution is left, on scalars: one system
    /// gains nothing from lanes there, and a scalar division is quicker than a vector one.
    #[inline(always)]
    pub(super) fn solve_one<Row: Lane>(rows: [Row; 6], rhs: [f64; 6]) -> Option<[f64; 6]> {
        // Each row stored whole, from a register (see `Scalars::chains_then_zeros`).
        let in_lane_6 = lane_indices::<Row>().equal(Row::splat(6.0));
        let mut m = [[0.0; 8]; 6];
        for ((m, row), b) in m.iter_mut().zip(rows).zip(rhs) {
            Row::select(in_lane_6, Row::splat(b), row).write_lanes(m);
        }
        debug_assert!(m.iter().all(|row| row[7] == 0.0));
        // The multiples are not kept: the compiler drops their stores.
        let (mut pivot, mut factor) = ([0; 6], [[0.0; 6]; 6]);
        if !eliminate::<Row>(&mut m, &mut pivot, &mut factor) {
            return None;
        }
        let mut x = [0.0; 6];
        for k in (0..6).rev() {
            let mut acc = m[k][6];
            for c in k + 1..6 {
                acc -= m[k][c] * x[c];
            }
            x[k] = acc / m[k][k];
        }
        Some(x)
    }

    /// The solutions of the systems with right-hand sides `rhs[..][k]`, side by side
    /// (`x[j][k]`), each bitwise the elimination of its own.
    #[inline(always)]
    pub(super) fn solve<Row: Lane>(&self, rhs: [[f64; 8]; 6]) -> [[f64; 8]; 6] {
        // Loops, not closures: see `build_array`.
        let mut r = [Row::splat(0.0); 6];
        for (r, row) in r.iter_mut().zip(&rhs) {
            *r = Row::from_lanes(row);
        }
        for k in 0..6 {
            r.swap(k, self.pivot[k]);
            let rk = r[k];
            for i in k + 1..6 {
                let f = self.factor[k][i];
                if f != 0.0 {
                    r[i] = r[i] - Row::splat(f) * rk;
                }
            }
        }
        let mut x = [Row::splat(0.0); 6];
        for k in (0..6).rev() {
            let mut acc = r[k];
            for c in k + 1..6 {
                acc = acc - Row::splat(self.upper[k][c]) * x[c];
            }
            x[k] = acc / Row::splat(self.upper[k][k]);
        }
        let mut out = [[0.0; 8]; 6];
        for (out, x) in out.iter_mut().zip(&x) {
            x.write_lanes(out);
        }
        out
    }
}

/// Gaussian elimination with partial pivoting of the rows `m[i][..6]` in place, carrying
/// lanes 6 and 7 along (the scale of the singularity test reads the first six only):
/// `pivot[k]` the row swapped with row k at step k, `factor[k][i]` the multiple of row k
/// taken from row i. False when a pivot is (relatively) zero.
#[inline(always)]
fn eliminate<Row: Lane>(
    m: &mut [[f64; 8]; 6],
    pivot: &mut [usize; 6],
    factor: &mut [[f64; 6]; 6],
) -> bool {
    // max |a_ik|; a NaN entry is skipped, as f64::max skips it.
    let mut most = Row::splat(0.0);
    for row in m.iter() {
        let x = Row::from_lanes(row).abs();
        most = x.max(most);
    }
    let mut lanes = [0.0; 8];
    most.write_lanes(&mut lanes);
    let scale = lanes[..6].iter().fold(0.0f64, |acc, &x| acc.max(x));
    for k in 0..6 {
        let Some(p) = pivot_of(m, k, scale) else {
            return false;
        };
        pivot[k] = p;
        let inv = 1.0 / m[p][k];
        // The swap through registers: whole-row stores, which the loads below forward.
        let pivot_row = Row::from_lanes(&m[p]);
        Row::from_lanes(&m[k]).write_lanes(&mut m[p]);
        pivot_row.write_lanes(&mut m[k]);
        for i in k + 1..6 {
            let f = m[i][k] * inv;
            factor[k][i] = f;
            let row = Row::from_lanes(&m[i]);
            let f = Row::splat(f);
            // A zero multiple leaves the row as it is (x − 0·y may not be x: −0, ∞).
            Row::select(f.equal(Row::splat(0.0)), row, row - f * pivot_row).write_lanes(&mut m[i]);
        }
    }
    true
}

/// Step `k`'s pivot row: the first i ≥ k of largest |m[i][k]|; `None` when that is not
/// above SINGULAR·`scale` (a NaN pivot fails too). Branches, not selects: measured, a
/// branch-free search was slower.
#[inline(always)]
fn pivot_of(m: &[[f64; 8]; 6], k: usize, scale: f64) -> Option<usize> {
    let (mut p, mut best) = (k, m[k][k].abs());
    for (i, row) in m.iter().enumerate().skip(k + 1) {
        let x = row[k].abs();
        if x > best {
            (p, best) = (i, x);
        }
    }
    (best.partial_cmp(&(SINGULAR * scale)) == Some(std::cmp::Ordering::Greater)).then_some(p)
}

/// The rows of `a` in lanes, padded with zeros.
#[cfg(test)]
fn rows_of<Row: Lane>(a: &[[f64; 6]; 6]) -> [Row; 6] {
    a.map(|row| {
        let mut lanes = [0.0; 8];
        lanes[..6].copy_from_slice(&row);
        Row::from_lanes(&lanes)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::SINGULAR;
    use crate::linalg::Twice;
    use wide::f64x4;

    /// Solves the 6×6 system held as rows [A | rhs] by Gaussian elimination with partial
    /// pivoting; `None` when a pivot is (relatively) zero.
    fn solve6(mut m: [[f64; 7]; 6]) -> Option<[f64; 6]> {
        let scale = m
            .iter()
            .flat_map(|row| row[..6].iter())
            .fold(0.0f64, |acc, x| acc.max(x.abs()));
        for k in 0..6 {
            let mut p = k;
            for i in k + 1..6 {
                if m[i][k].abs() > m[p][k].abs() {
                    p = i;
                }
            }
            // A NaN pivot fails too.
            if m[p][k].abs().partial_cmp(&(SINGULAR * scale)) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            if p != k {
                m.swap(k, p);
            }
            let inv = 1.0 / m[k][k];
            for i in k + 1..6 {
                let f = m[i][k] * inv;
                if f != 0.0 {
                    for c in k..7 {
                        m[i][c] -= f * m[k][c];
                    }
                }
            }
        }
        let mut x = [0.0; 6];
        for k in (0..6).rev() {
            let mut acc = m[k][6];
            for c in k + 1..6 {
                acc -= m[k][c] * x[c];
            }
            x[k] = acc / m[k][k];
        }
        Some(x)
    }

    /// `Lu6` (factored once, rows in lanes) and `Lu6::solve_one` (the right-hand side in
    /// a lane) give bitwise the scalar elimination's solutions and fail where it fails:
    /// random systems, systems with zero multiples (sparse rows), near-singular and
    /// singular ones, NaN entries. (`solve6` is written apart on purpose: a reference
    /// sharing the back substitution could not catch an error in it.)
    #[test]
    fn lu6_in_lanes_is_bitwise_the_scalar_elimination() {
        let mut seed = 17u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut solved, mut failed) = (0, 0);
        for case in 0..4000 {
            let mut a = [[0.0; 6]; 6];
            for row in &mut a {
                for x in row.iter_mut() {
                    *x = next();
                }
            }
            let b: [f64; 6] = std::array::from_fn(|_| next() * 10.0);
            match case % 8 {
                // Zero entries: zero multiples, rows skipped.
                1 => (0..6).for_each(|i| a[i][(i + case) % 6] = 0.0),
                // Nearly dependent rows, down to exactly dependent.
                2 => a[4] = std::array::from_fn(|c| a[1][c] * 3.0 + a[2][c] * 1e-9 * next()),
                3 => a[5] = a[0],
                4 => a[3][2] = f64::NAN,
                5 => a[2] = std::array::from_fn(|c| a[0][c] + a[1][c] * 1e-13),
                _ => {}
            }
            let mut augmented = [[0.0; 7]; 6];
            for i in 0..6 {
                augmented[i][..6].copy_from_slice(&a[i]);
                augmented[i][6] = b[i];
            }
            let want = solve6(augmented);
            let got = Lu6::factor::<Twice<f64x4>>(&a).map(|lu| {
                let mut rhs = [[0.0; 8]; 6];
                (0..6).for_each(|i| rhs[i][0] = b[i]);
                let x = lu.solve::<Twice<f64x4>>(rhs);
                std::array::from_fn::<f64, 6, _>(|j| x[j][0])
            });
            let one = Lu6::solve_one(rows_of::<Twice<f64x4>>(&a), b);
            match (want, got, one) {
                (Some(w), Some(g), Some(o)) => {
                    solved += 1;
                    for j in 0..6 {
                        assert_eq!(w[j].to_bits(), g[j].to_bits(), "case {case}, x{j}");
                        assert_eq!(w[j].to_bits(), o[j].to_bits(), "case {case}, x{j}, one");
                    }
                }
                (None, None, None) => failed += 1,
                _ => panic!("case {case}: {want:?} vs {got:?} vs {one:?}"),
            }
        }
        assert!(
            solved > 2000 && failed > 1000,
            "{solved} solved, {failed} failed"
        );
    }
}
