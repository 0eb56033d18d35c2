//! Many poses at once: the batch entry points, eight poses a batch on the SIMD path of
//! [`crate::linalg::dispatch`], each bitwise the one-pose [`super::pose::evaluate`].

use super::pose::{
    BATCH, Prepared, fill_dynamics, finish, finish_reduced, ik_scratch, prepare_into,
};
use crate::kinematics::pose::LastRotation;
use crate::kinematics::{Pose, Unreachable};
use crate::linalg::Lane;
use crate::linalg::dispatch::{self, BatchKernel, Simd};
use crate::metrics::{MetricSettings, PoseResult, ReductionMetrics};
use crate::robot::{Robot, WorkingMode};

/// Evaluates many poses, eight at a time on SIMD lanes; results in input order, each
/// bitwise equal to [`super::evaluate`] of its pose (every lane computes exactly what the
/// scalar path computes; see the tests).
pub fn evaluate_batch(
    robot: &Robot,
    poses: &[Pose],
    mode: WorkingMode,
    settings: &MetricSettings,
    results: &mut Vec<PoseResult>,
) {
    evaluate_batch_on(dispatch::chosen(), robot, poses, mode, settings, results);
}

/// [`evaluate_batch`] on the batch kernels' path `simd` (the same bits on every path).
pub fn evaluate_batch_on(
    simd: Simd,
    robot: &Robot,
    poses: &[Pose],
    mode: WorkingMode,
    settings: &MetricSettings,
    results: &mut Vec<PoseResult>,
) {
    results.clear();
    results.reserve(poses.len());
    dispatch::run_on(
        simd,
        KinematicBatches {
            robot,
            poses,
            mode,
            settings,
            results,
        },
    );
    // After the tuned kinematic batch, and only when asked for.
    if let Some(dynamics) = &settings.dynamics {
        fill_dynamics(robot, poses, mode, dynamics, results);
    }
}

/// The kinematic metrics of [`evaluate_batch`], pushed onto `results`.
struct KinematicBatches<'a> {
    robot: &'a Robot,
    poses: &'a [Pose],
    mode: WorkingMode,
    settings: &'a MetricSettings,
    results: &'a mut Vec<PoseResult>,
}

impl BatchKernel for KinematicBatches<'_> {
    type Output = ();

    #[inline(always)]
    fn run<B: Lane>(self) {
        let KinematicBatches {
            robot,
            poses,
            mode,
            settings,
            results,
        } = self;
        // Reachable poses wait in `slots` (their places in `results` in `index`) until a
        // batch of eight is ready; their places hold a cheap stand-in meanwhile.
        let stand_in = Err(Unreachable::NoSolution {
            chain: 0,
            excess: f64::NAN,
        });
        let mut slots = [Prepared::ZERO; BATCH];
        let mut index = [0usize; BATCH];
        let mut count = 0;
        // A function, not a closure: closures are not inlined into the AVX-512 path's
        // function (see `BatchKernel`).
        #[inline(always)]
        fn flush<B: Lane>(
            robot: &Robot,
            settings: &MetricSettings,
            slots: &[Prepared; BATCH],
            index: &[usize; BATCH],
            count: usize,
            results: &mut [PoseResult],
        ) {
            if count > 0 {
                let lanes: [&Prepared; BATCH] = std::array::from_fn(|k| &slots[k.min(count - 1)]);
                finish::<B>(robot, settings, &lanes, count, results, index);
            }
        }
        let (mut rotations, mut scratch) = (LastRotation::default(), ik_scratch());
        for (i, pose) in poses.iter().enumerate() {
            let slot = &mut slots[count];
            match prepare_into::<B>(robot, pose, mode, &mut rotations, &mut scratch, slot) {
                Ok(()) => {
                    results.push(stand_in);
                    index[count] = i;
                    count += 1;
                    if count == BATCH {
                        flush::<B>(robot, settings, &slots, &index, count, results);
                        count = 0;
                    }
                }
                Err(why) => results.push(Err(why)),
            }
        }
        flush::<B>(robot, settings, &slots, &index, count, results);
    }
}

/// [`evaluate_batch`] for an orientation reduction: calls `each` with the
/// [`ReductionMetrics`] of every reachable pose of `poses`, in input order (each bitwise
/// the same as `ReductionMetrics::from` the pose's [`super::evaluate`]), skips the unreachable
/// ones, and returns the number of poses. Nothing is allocated.
pub fn evaluate_batch_reduced(
    robot: &Robot,
    poses: impl IntoIterator<Item = Pose>,
    mode: WorkingMode,
    settings: &MetricSettings,
    each: impl FnMut(&ReductionMetrics),
) -> usize {
    evaluate_batch_reduced_on(dispatch::chosen(), robot, poses, mode, settings, each)
}

/// [`evaluate_batch_reduced`] on the batch kernels' path `simd` (the same bits on every
/// path).
pub fn evaluate_batch_reduced_on(
    simd: Simd,
    robot: &Robot,
    poses: impl IntoIterator<Item = Pose>,
    mode: WorkingMode,
    settings: &MetricSettings,
    each: impl FnMut(&ReductionMetrics),
) -> usize {
    dispatch::run_on(
        simd,
        ReducedBatches {
            robot,
            poses,
            mode,
            settings,
            each,
        },
    )
}

/// The work of [`evaluate_batch_reduced`].
struct ReducedBatches<'a, P, F> {
    robot: &'a Robot,
    poses: P,
    mode: WorkingMode,
    settings: &'a MetricSettings,
    each: F,
}

impl<P: IntoIterator<Item = Pose>, F: FnMut(&ReductionMetrics)> BatchKernel
    for ReducedBatches<'_, P, F>
{
    type Output = usize;

    #[inline(always)]
    fn run<B: Lane>(self) -> usize {
        let ReducedBatches {
            robot,
            poses,
            mode,
            settings,
            mut each,
        } = self;
        let (mut rotations, mut scratch) = (LastRotation::default(), ik_scratch());
        let mut slots = [Prepared::ZERO; BATCH];
        let mut count = 0;
        let mut poses_seen = 0;
        // A function, not a closure (see `KinematicBatches`).
        #[inline(always)]
        fn flush<B: Lane>(
            robot: &Robot,
            settings: &MetricSettings,
            slots: &[Prepared; BATCH],
            count: usize,
            each: &mut impl FnMut(&ReductionMetrics),
        ) {
            if count > 0 {
                let lanes: [&Prepared; BATCH] = std::array::from_fn(|k| &slots[k.min(count - 1)]);
                finish_reduced::<B>(robot, settings, &lanes, count, each);
            }
        }
        for pose in poses {
            poses_seen += 1;
            let slot = &mut slots[count];
            if prepare_into::<B>(robot, &pose, mode, &mut rotations, &mut scratch, slot).is_ok() {
                count += 1;
                if count == BATCH {
                    flush::<B>(robot, settings, &slots, count, &mut each);
                    count = 0;
                }
            }
        }
        flush::<B>(robot, settings, &slots, count, &mut each);
        poses_seen
    }
}
