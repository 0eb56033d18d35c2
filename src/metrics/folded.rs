//! An orientation reduction folded in lanes: the fast path of
//! [`crate::metrics::reduced::reduce_position`].
//!
//! It gives bitwise what folding [`crate::metrics::ReductionMetrics`] pose by pose gives,
//! with less work per pose:
//! - θ (six atan2) is not computed unless the robot limits it, and each orientation's
//!   rotation comes from the set (computed once, not once a position);
//! - the per-DOF minima are not reciprocals taken pose by pose: min over poses of
//!   1/√s (or 1/s) is 1/√(max s), since correctly rounded √ and division are monotone;
//!   so each lane keeps the running maximum of the denominators (a NaN kept as NaN, as
//!   the fold's min does) and the reciprocals are taken once a position. The same holds
//!   for `fe_min`: the zero-torque semi-axes are 1/σ, and the compare-exchanges that put
//!   the smallest first are the ones that put the largest σ² first.
//!
//! Lanes past a batch's count repeat a pose: a maximum does not change by a repeat.

use super::pose::{
    BATCH, Inverse, MAX_WIDTH, Prepared, SORT3, SORT6, all_in, blocks_in_band, by_lane,
    capability_sums, compliances, det_jx_n, force_rt, ik_scratch, inverse, prepared_from_lanes,
    sort_lanes,
};
use crate::kinematics::inverse::solve_chains_in;
use crate::linalg::dispatch::{self, BatchKernel, Simd};
use crate::linalg::jacobi::{orthogonalize, squared_norms};
use crate::linalg::qr::r_transposed;
use crate::linalg::{Lane, build_array};
use crate::metrics::MetricSettings;
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use nalgebra::Matrix3;

/// The part of a reachable pose's reduction metrics folded pose by pose, in set order
/// (each bitwise the [`crate::metrics::ReductionMetrics`] field of the same name).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseScalars {
    pub cond: f64,
    pub in_band: bool,
    pub in_band_t: bool,
    pub in_band_r: bool,
    pub det_jx_n: f64,
    pub ti: [f64; CHAINS],
}

/// The minima over a position's reachable orientations of the per-DOF capabilities and of
/// `fe_min` (+∞ when none is reachable).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Minima {
    pub fcap: [f64; 6],
    pub vcap: [f64; 6],
    pub fmax: [f64; 6],
    pub vmax: [f64; 6],
    pub stiff: [f64; 6],
    pub fe_min: f64,
}

/// Whether the fold in lanes gives the pose-by-pose fold's bits for this robot: `stiff`
/// = 1/Σ t²/k is monotone in its denominator only when every k is positive.
pub(crate) fn applies(robot: &Robot) -> bool {
    robot.actuator_stiffness.iter().all(|k| *k > 0.0)
}

/// Running maxima, lane by lane, of the denominators whose reciprocals are the minima.
struct Denominators<B: Lane> {
    fcap: [B; 6],
    fmax: [B; 6],
    stiff: [B; 6],
    vcap: [B; 6],
    vmax: [B; 6],
    fe: B,
}

/// The larger of two values, lane by lane, NaN if either is.
#[inline(always)]
fn max_nan<B: Lane>(acc: B, v: B) -> B {
    let larger = B::select(acc.less(v), v, acc);
    B::select(v.equal(v), larger, v)
}

/// The largest lane, NaN if any is.
#[inline(always)]
fn lanes_max<B: Lane>(v: B) -> f64 {
    let mut values = [0.0; MAX_WIDTH];
    v.write_lanes(&mut values);
    values[1..BATCH].iter().fold(values[0], |acc, &x| {
        if acc.is_nan() || x.is_nan() {
            f64::NAN
        } else if x > acc {
            x
        } else {
            acc
        }
    })
}

impl<B: Lane> Denominators<B> {
    #[inline(always)]
    fn new() -> Self {
        let zero = B::splat(0.0);
        Denominators {
            fcap: [zero; 6],
            fmax: [zero; 6],
            stiff: [zero; 6],
            vcap: [zero; 6],
            vmax: [zero; 6],
            fe: zero,
        }
    }

    /// The reciprocals, as the per-pose metrics take them (1/0 = +∞ for no pose).
    #[inline(always)]
    fn minima(&self) -> Minima {
        // Functions, not closures: see `build_array`.
        #[inline(always)]
        fn root<B: Lane>(v: &[B; 6]) -> [f64; 6] {
            build_array(
                #[inline(always)]
                |i| 1.0 / lanes_max(v[i]).sqrt(),
            )
        }
        #[inline(always)]
        fn plain<B: Lane>(v: &[B; 6]) -> [f64; 6] {
            build_array(
                #[inline(always)]
                |i| 1.0 / lanes_max(v[i]),
            )
        }
        Minima {
            fcap: root(&self.fcap),
            vcap: root(&self.vcap),
            fmax: plain(&self.fmax),
            vmax: plain(&self.vmax),
            stiff: plain(&self.stiff),
            fe_min: 1.0 / lanes_max(self.fe).sqrt(),
        }
    }
}

/// Sorts descending, lane by lane, by the compare-exchanges of [`sort_lanes`].
#[inline(always)]
fn sort_lanes_descending<B: Lane, const N: usize>(
    mut values: [B; N],
    network: &[(usize, usize)],
) -> [B; N] {
    for &(a, b) in network {
        let swap = values[a].less(values[b]);
        let (x, y) = (values[a], values[b]);
        values[a] = B::select(swap, y, x);
        values[b] = B::select(swap, x, y);
    }
    values
}

/// `N` batches of eight (one or two): the spectra as `finish_reduced` computes them, the
/// scalars to `each` in batch then lane order, the denominators into `den`. Two batches
/// go through the Jacobi kernels together: their rotations are independent chains of
/// square roots and divisions that overlap, and each matrix ends with the bits it has
/// alone.
#[inline(always)]
fn finish_folded<B: Lane, const N: usize>(
    robot: &Robot,
    settings: &MetricSettings,
    batches: [(&[&Prepared; BATCH], usize); N],
    den: &mut Denominators<B>,
    each: &mut impl FnMut(&PoseScalars),
) {
    let inv: [Inverse<B>; N] = build_array(
        #[inline(always)]
        |n| inverse::<B>(settings, batches[n].0),
    );
    let mut six: [[[B; 6]; 6]; N] = build_array(
        #[inline(always)]
        |n| r_transposed::<B, 6, 6, true>(inv[n].jn_all()).0,
    );
    orthogonalize(&mut six, None);
    let mut force: [[[B; 3]; 3]; N] = build_array(
        #[inline(always)]
        |n| force_rt(&inv[n]),
    );
    orthogonalize(&mut force, None);
    let band = &settings.band;
    let compliance_of = compliances::<B>(robot);
    for (n, (lanes, count)) in batches.into_iter().enumerate() {
        let inv = &inv[n];
        let (in_band_t, in_band_r) = blocks_in_band(band, inv);
        let eig = sort_lanes(squared_norms(&six[n]), &SORT6);
        let sigma2 = sort_lanes_descending(squared_norms(&force[n]), &SORT3);
        den.fe = max_nan(den.fe, sigma2[0]);
        for i in 0..6 {
            let [sum2, inf, compliance, v_sum2, v_inf] = capability_sums(inv, &compliance_of, i);
            den.fcap[i] = max_nan(den.fcap[i], sum2);
            den.fmax[i] = max_nan(den.fmax[i], inf);
            den.stiff[i] = max_nan(den.stiff[i], compliance);
            den.vcap[i] = max_nan(den.vcap[i], v_sum2);
            den.vmax[i] = max_nan(den.vmax[i], v_inf);
        }
        let cond = (eig[5] / eig[0]).sqrt();

        let eig = by_lane(&eig);
        let [cond, det_jx] = by_lane(&[cond, inv.det_jx]);
        for (lane, prepared) in lanes.iter().enumerate().take(count) {
            let pick = |v: &[[f64; MAX_WIDTH]; 6]| v.map(|x| x[lane]);
            each(&PoseScalars {
                cond: cond[lane],
                in_band: all_in(band, &pick(&eig)),
                in_band_t: in_band_t[lane],
                in_band_r: in_band_r[lane],
                det_jx_n: det_jx_n(det_jx[lane], prepared, settings.length),
                ti: prepared.ti,
            });
        }
    }
}

/// Evaluates `position` (m) at every rotation of `rotations` (a set's, in set order):
/// calls `each` with the scalars of every reachable pose in order and returns the minima
/// and the number of poses. Only where [`applies`] holds. On the batch kernels' path
/// `simd` (the same bits on every path).
pub(crate) fn fold_position(
    simd: Simd,
    robot: &Robot,
    position: Vec3,
    rotations: &[Matrix3<f64>],
    mode: WorkingMode,
    settings: &MetricSettings,
    each: impl FnMut(&PoseScalars),
) -> (Minima, usize) {
    dispatch::run_on(
        simd,
        PositionFold {
            robot,
            position,
            rotations,
            mode,
            settings,
            each,
        },
    )
}

/// The work of [`fold_position`].
struct PositionFold<'a, F> {
    robot: &'a Robot,
    position: Vec3,
    rotations: &'a [Matrix3<f64>],
    mode: WorkingMode,
    settings: &'a MetricSettings,
    each: F,
}

impl<F: FnMut(&PoseScalars)> BatchKernel for PositionFold<'_, F> {
    type Output = (Minima, usize);

    #[inline(always)]
    fn run<B: Lane>(self) -> (Minima, usize) {
        let PositionFold {
            robot,
            position,
            rotations,
            mode,
            settings,
            mut each,
        } = self;
        let with_theta = robot.limits.theta.iter().any(Option::is_some);
        let mut scratch = ik_scratch();
        // Two batches' slots, finished together when both are full.
        let mut slots = [Prepared::ZERO; 2 * BATCH];
        let mut count = 0;
        let mut den = Denominators::<B>::new();
        for rotation in rotations {
            let solved =
                solve_chains_in::<B>(robot, position, rotation, mode, with_theta, &mut scratch);
            // A match, not `and_then`'s closure: see `build_array`.
            let prepared = match solved {
                Ok(lanes) => prepared_from_lanes(robot, &scratch, &lanes, &mut slots[count]),
                Err(why) => Err(why),
            };
            if prepared.is_ok() {
                count += 1;
                if count == 2 * BATCH {
                    flush(robot, settings, &slots, count, &mut den, &mut each);
                    count = 0;
                }
            }
        }
        flush(robot, settings, &slots, count, &mut den, &mut each);
        (den.minima(), rotations.len())
    }
}

/// Finishes the first `count` of `slots` (a function, not a closure: closures are not
/// inlined into the AVX-512 path's function, see [`BatchKernel`]).
#[inline(always)]
fn flush<B: Lane>(
    robot: &Robot,
    settings: &MetricSettings,
    slots: &[Prepared; 2 * BATCH],
    count: usize,
    den: &mut Denominators<B>,
    each: &mut impl FnMut(&PoseScalars),
) {
    // Lanes past `count` repeat the last pose.
    let lanes = |first: usize| -> [&Prepared; BATCH] {
        std::array::from_fn(|k| &slots[(first + k).min(count - 1)])
    };
    let (a, b) = (lanes(0), lanes(BATCH));
    match count {
        0 => {}
        1..=BATCH => finish_folded(robot, settings, [(&a, count)], den, each),
        _ => finish_folded(
            robot,
            settings,
            [(&a, BATCH), (&b, count - BATCH)],
            den,
            each,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::metrics::reduced::{OrientationSet, reduce, reduce_position};
    use crate::metrics::{PoseResult, evaluate};
    use crate::robot::presets::preset;

    /// Returns how many positions were partly reachable.
    fn same_as_pose_by_pose(robot: &Robot, set: &OrientationSet, positions: &[Vec3]) -> usize {
        let settings = MetricSettings::for_robot(robot);
        let mut partly = 0;
        for &position in positions {
            let results: Vec<PoseResult> = set
                .poses_at(position)
                .map(|pose: Pose| evaluate(robot, &pose, robot.mode, &settings))
                .collect();
            let want = reduce(&results);
            let got = reduce_position(robot, position, set, robot.mode, &settings);
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "{position:?}");
            partly += (got.reachable_fraction > 0.0 && got.reachable_fraction < 1.0) as usize;
        }
        partly
    }

    fn positions() -> Vec<Vec3> {
        let mut positions = Vec::new();
        for z in [-0.5, -0.45, -0.4] {
            for x in [-0.05, 0.0, 0.03, 0.06] {
                positions.push(Vec3::new(x, 0.05, z));
            }
        }
        positions
    }

    /// A robot that limits θ (so θ is computed and checked) and one with a zero actuator
    /// stiffness (the pose-by-pose fold): both still bitwise the per-pose results.
    #[test]
    fn theta_limits_and_a_zero_stiffness_fold_as_pose_by_pose() {
        let d = 12f64.to_radians();
        let set = OrientationSet::grid((-d, d, 3), (-d, d, 3), (-d, d, 3)).unwrap();
        let mut limited = preset("paper").unwrap();
        let home = evaluate(
            &limited,
            &Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]),
            limited.mode,
            &MetricSettings::for_robot(&limited),
        )
        .unwrap();
        // A narrow range about the home angles: some orientations fail on θ.
        for j in 0..CHAINS {
            limited.limits.theta[j] = Some((home.theta[j] - 0.25, home.theta[j] + 0.25));
        }
        assert!(applies(&limited));
        assert!(same_as_pose_by_pose(&limited, &set, &positions()) > 2);
        let mut soft = preset("paper").unwrap();
        soft.actuator_stiffness[2] = 0.0;
        assert!(!applies(&soft));
        same_as_pose_by_pose(&soft, &set, &positions());
    }

    /// Sixteen poses go through the kernels at a time (two batches of eight): every
    /// remainder, one batch, one and a part, two, and more, folds as pose by pose.
    #[test]
    fn every_batch_remainder_folds_as_pose_by_pose() {
        let robot = preset("paper").unwrap();
        for n in [1usize, 7, 8, 9, 15, 16, 17, 24, 31, 32, 33] {
            let rpy = (0..n)
                .map(|k| {
                    let a = (k as f64 * 0.7).sin() * 0.15;
                    [a, (k as f64 * 1.3).cos() * 0.12, a * 0.5]
                })
                .collect();
            let set = OrientationSet::from_list(rpy).unwrap();
            same_as_pose_by_pose(&robot, &set, &positions());
        }
    }
}
