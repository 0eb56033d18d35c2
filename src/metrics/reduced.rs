//! Orientation-reduced maps: one row per position instead of one per pose.
//!
//! A study may nest an [`OrientationSet`] (a roll-pitch-yaw grid or an explicit list)
//! inside every position. Each position is evaluated at every orientation of the set
//! ([`evaluate_position`]) and the per-pose results (docs/model.md#metrics) are folded into one
//! [`Reduced`] row ([`reduce`]): the dexterous workspace as a 3-D map.
//!
//! # What each value means
//!
//! With N the number of orientations in the set and R ⊆ set the reachable ones:
//!
//! | column | value |
//! | --- | --- |
//! | `orientations` | N |
//! | `reachable_fraction` | \|R\| / N |
//! | `in_band_fraction` | (number of orientations in R with `in_band`) / N |
//! | `in_band_t_fraction`, `in_band_r_fraction` | the same with `in_band_t`, `in_band_r` |
//! | `cond_min`, `cond_mean`, `cond_max` | min, arithmetic mean, max of `cond` over R |
//! | `fcap_*_min` … `stiff_*_min` | per DOF, the worst case (min) over R of `fcap_*`, `vcap_*`, `fmax_*`, `vmax_*`, `stiff_*` |
//! | `fe_min_min` | the min over R of `fe_min`: the shortest zero-torque force semi-axis |
//! | `det_jx_n_min_abs` | min over R of \|`det_jx_n`\|: the closest approach to a parallel (type II) singularity |
//! | `ti_min_abs` | min over R and the six chains of \|`ti_j`\|: the closest approach to a serial (type I) singularity |
//! | `tau_hold_max_max_nm`, `tau_accel_max_max_nm` | with `[dynamics]` in the study: the max over R of `tau_hold_max` and `tau_accel_max` ([`crate::metrics::dynamic`]), the worst orientation for the motors |
//!
//! Fractions count over the **whole set**: an unreachable orientation counts as not in
//! band, so `in_band_fraction` ≤ `reachable_fraction` ≤ 1, and a fraction of 1 means
//! every orientation of the set is reachable (and in band). When no orientation is
//! reachable the fractions are 0 and every other value is NaN (an empty cell in CSV).
//!
//! A NaN metric at a reachable orientation (Jx exactly singular, where J⁻¹ does not
//! exist) makes the position's min, mean or max of that metric NaN too: the worst case
//! over the set is then undefined, not the worst of the remaining orientations. The same
//! holds for the dynamic maxima at an orientation whose dynamics do not exist (a serial or
//! parallel singularity: no finite torque holds it).
//!
//! Units are those of the per-pose metrics (SI, see [`crate::metrics::Metrics`]);
//! orientations are stored in rad. Every value is a pure function of the per-pose results
//! in set order, and [`metrics::evaluate_batch`] and [`metrics::evaluate_batch_reduced`]
//! are bitwise equal to [`metrics::evaluate`], so reduced maps do not depend on batching
//! or thread count.

use crate::kinematics::Pose;
use crate::kinematics::pose::rotation_from_rpy;
use crate::linalg::dispatch::{self, Simd};
use crate::metrics::dynamic::{DynamicMetrics, DynamicsEvaluator};
use crate::metrics::folded::{self, Minima, PoseScalars};
use crate::metrics::{self, MetricSettings, PoseResult, ReductionMetrics};
use crate::robot::{Robot, Vec3, WorkingMode};
use crate::sampling::{AxisRange, Grid, SamplingError, Spacing};
use nalgebra::Matrix3;

/// The largest number of orientations in a set (each position is evaluated at every one).
pub const MAX_ORIENTATIONS: usize = 1_000_000;

/// An orientation set that cannot be built. Angles in messages are in degrees.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrientationSetError {
    /// An invalid grid axis (steps below 1, from > to, a non-finite bound, ...); the
    /// message names the axis (`roll`, `pitch` or `yaw`).
    #[error("orientation grid: {0}")]
    Grid(#[from] SamplingError),
    /// More orientations than [`MAX_ORIENTATIONS`].
    #[error(
        "orientation set: {count} orientations is more than the limit of {MAX_ORIENTATIONS}: use fewer steps or a shorter list"
    )]
    TooMany { count: u128 },
    /// A list with no orientation.
    #[error("orientation list: no orientations: give at least one [roll, pitch, yaw]")]
    EmptyList,
    /// A list entry with a NaN or infinite angle.
    #[error("orientation list: entry {index}: `{angle}` must be a finite number, got {value}")]
    NotFinite {
        index: usize,
        angle: &'static str,
        value: f64,
    },
}

/// The orientations nested inside every position, (roll, pitch, yaw) in rad, in a fixed
/// order (the order of the per-pose results given to [`reduce`]). Never empty.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSet {
    rpy: Vec<[f64; 3]>,
    /// R = Rz(yaw)·Ry(pitch)·Rx(roll) of each, computed once for every position.
    rotations: Vec<Matrix3<f64>>,
}

impl OrientationSet {
    /// A regular grid of roll × pitch × yaw, each given as `(from, to, steps)` in rad.
    ///
    /// Each axis has `steps` ≥ 1 values `from + k·(to − from)/(steps − 1)`, k = 0 … steps−1
    /// (computed per point, the last one exactly `to`; one step gives just `from`); it
    /// needs `from` ≤ `to`, and `from` < `to` when steps > 1. The values are exactly those
    /// of a position grid ([`crate::sampling::Grid`]) with the same axes.
    ///
    /// Order: C order over (roll, pitch, yaw), yaw fastest: orientation
    /// `(i·n_pitch + j)·n_yaw + k` is (roll_i, pitch_j, yaw_k).
    pub fn grid(
        roll: (f64, f64, i64),
        pitch: (f64, f64, i64),
        yaw: (f64, f64, i64),
    ) -> Result<Self, OrientationSetError> {
        // One axis at a time, in roll, pitch, yaw order, so that the first bad axis is
        // the one reported; an axis longer than the whole set may hold is validated at
        // one step (bounds and order) and never built.
        let mut count: u128 = 1;
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(3);
        for (coordinate, (from, to, steps)) in [(3, roll), (4, pitch), (5, yaw)] {
            let too_long = steps > MAX_ORIENTATIONS as i64;
            let spacing = Spacing::Steps(if too_long { 1 } else { steps });
            let axis = Grid::new(&[AxisRange::new(coordinate, from, to, spacing)], [0.0; 6])?;
            count = count.saturating_mul(steps as u128); // steps >= 1 here
            values.push(axis.axes()[0].values.clone());
        }
        if count > MAX_ORIENTATIONS as u128 {
            return Err(OrientationSetError::TooMany { count });
        }
        let mut rpy = Vec::with_capacity(count as usize);
        for &roll in &values[0] {
            for &pitch in &values[1] {
                for &yaw in &values[2] {
                    rpy.push([roll, pitch, yaw]);
                }
            }
        }
        Ok(OrientationSet::new(rpy))
    }

    fn new(rpy: Vec<[f64; 3]>) -> Self {
        let rotations = rpy
            .iter()
            .map(|a| rotation_from_rpy(Vec3::new(a[0], a[1], a[2])))
            .collect();
        OrientationSet { rpy, rotations }
    }

    /// An explicit list of (roll, pitch, yaw) in rad, kept in the order given (duplicates
    /// are kept and weigh in the fractions and the mean).
    pub fn from_list(rpy: Vec<[f64; 3]>) -> Result<Self, OrientationSetError> {
        if rpy.is_empty() {
            return Err(OrientationSetError::EmptyList);
        }
        if rpy.len() > MAX_ORIENTATIONS {
            return Err(OrientationSetError::TooMany {
                count: rpy.len() as u128,
            });
        }
        for (index, angles) in rpy.iter().enumerate() {
            for (angle, value) in ["roll", "pitch", "yaw"].into_iter().zip(angles) {
                if !value.is_finite() {
                    return Err(OrientationSetError::NotFinite {
                        index,
                        angle,
                        value: *value,
                    });
                }
            }
        }
        Ok(OrientationSet::new(rpy))
    }

    /// The number of orientations (at least 1).
    pub fn len(&self) -> usize {
        self.rpy.len()
    }

    /// Always false: a set has at least one orientation.
    pub fn is_empty(&self) -> bool {
        self.rpy.is_empty()
    }

    /// Orientation `i` as (roll, pitch, yaw) in rad, `None` past the end.
    pub fn get(&self, i: usize) -> Option<[f64; 3]> {
        self.rpy.get(i).copied()
    }

    /// Every orientation, in set order (rad).
    pub fn as_slice(&self) -> &[[f64; 3]] {
        &self.rpy
    }

    /// The poses of the set at `position`, in set order.
    pub fn poses_at(&self, position: Vec3) -> impl ExactSizeIterator<Item = Pose> + '_ {
        self.rpy
            .iter()
            .map(move |a| Pose::new(position, Vec3::new(a[0], a[1], a[2])))
    }
}

/// One position reduced over an orientation set (see the module documentation for each
/// value). Fractions are over the whole set; every other value is over the reachable
/// orientations only, NaN when there is none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reduced {
    /// `orientations`: the number of orientations in the set.
    pub orientations: usize,
    /// `reachable_fraction`.
    pub reachable_fraction: f64,
    /// `in_band_fraction`, `in_band_t_fraction`, `in_band_r_fraction`.
    pub in_band_fraction: f64,
    pub in_band_t_fraction: f64,
    pub in_band_r_fraction: f64,
    /// `cond_min`, `cond_mean`, `cond_max`.
    pub cond_min: f64,
    pub cond_mean: f64,
    pub cond_max: f64,
    /// `fcap_*_min`, `vcap_*_min`, `fmax_*_min`, `vmax_*_min`, `stiff_*_min`: per DOF
    /// (x, y, z, rx, ry, rz), the min over reachable orientations.
    pub fcap_min: [f64; 6],
    pub vcap_min: [f64; 6],
    pub fmax_min: [f64; 6],
    pub vmax_min: [f64; 6],
    pub stiff_min: [f64; 6],
    /// `fe_min_min`: min of `fe_min`.
    pub fe_min_min: f64,
    /// `det_jx_n_min_abs`: min of |`det_jx_n`|.
    pub det_jx_n_min_abs: f64,
    /// `ti_min_abs`: min over orientations and chains of |`ti_j`|.
    pub ti_min_abs: f64,
    /// `tau_hold_max_max_nm`, `tau_accel_max_max_nm`: max of `tau_hold_max` and
    /// `tau_accel_max` (N·m); NaN unless the dynamic metrics are computed.
    pub tau_hold_max_max: f64,
    pub tau_accel_max_max: f64,
}

/// The smaller of two values, NaN if either is (f64::min would skip the NaN).
#[inline]
fn min_nan(acc: f64, v: f64) -> f64 {
    if acc.is_nan() || v.is_nan() {
        f64::NAN
    } else if v < acc {
        v
    } else {
        acc
    }
}

/// The larger of two values, NaN if either is.
#[inline]
fn max_nan(acc: f64, v: f64) -> f64 {
    if acc.is_nan() || v.is_nan() {
        f64::NAN
    } else if v > acc {
        v
    } else {
        acc
    }
}

/// The running fold of one position's reachable orientations, in set order: both
/// [`reduce`] and [`reduce_position`] go through it, so they give the same bits.
struct Fold {
    reachable: usize,
    band: usize,
    band_t: usize,
    band_r: usize,
    cond_min: f64,
    cond_sum: f64,
    cond_max: f64,
    fcap: [f64; 6],
    vcap: [f64; 6],
    fmax: [f64; 6],
    vmax: [f64; 6],
    stiff: [f64; 6],
    fe_min: f64,
    det_min: f64,
    ti_min: f64,
    /// Reachable orientations whose dynamic metrics were folded, and their maxima.
    dynamic: usize,
    tau_hold_max: f64,
    tau_accel_max: f64,
}

impl Fold {
    fn new() -> Self {
        let inf = f64::INFINITY;
        Fold {
            reachable: 0,
            band: 0,
            band_t: 0,
            band_r: 0,
            cond_min: inf,
            cond_sum: 0.0,
            cond_max: -inf,
            fcap: [inf; 6],
            vcap: [inf; 6],
            fmax: [inf; 6],
            vmax: [inf; 6],
            stiff: [inf; 6],
            fe_min: inf,
            det_min: inf,
            ti_min: inf,
            dynamic: 0,
            tau_hold_max: -inf,
            tau_accel_max: -inf,
        }
    }

    /// Adds the next reachable orientation: its scalars and its per-DOF values, as the
    /// folded path adds them (each field folds on its own, so the order is free).
    #[inline(always)]
    fn add(&mut self, m: &ReductionMetrics) {
        self.add_scalars(&PoseScalars {
            cond: m.cond,
            in_band: m.in_band,
            in_band_t: m.in_band_t,
            in_band_r: m.in_band_r,
            det_jx_n: m.det_jx_n,
            ti: m.ti,
        });
        self.take_minima(&Minima {
            fcap: m.fcap,
            vcap: m.vcap,
            fmax: m.fmax,
            vmax: m.vmax,
            stiff: m.stiff,
            fe_min: m.fe_min,
        });
    }

    /// Adds the next reachable orientation's scalars ([`folded`]); its per-DOF values
    /// come at the end, by [`Fold::take_minima`].
    #[inline(always)]
    fn add_scalars(&mut self, m: &PoseScalars) {
        self.reachable += 1;
        self.band += m.in_band as usize;
        self.band_t += m.in_band_t as usize;
        self.band_r += m.in_band_r as usize;
        self.cond_min = min_nan(self.cond_min, m.cond);
        self.cond_max = max_nan(self.cond_max, m.cond);
        self.cond_sum += m.cond;
        self.det_min = min_nan(self.det_min, m.det_jx_n.abs());
        for t in &m.ti {
            self.ti_min = min_nan(self.ti_min, t.abs());
        }
    }

    /// The per-DOF minima and `fe_min` of every orientation at once ([`folded`]).
    fn take_minima(&mut self, m: &Minima) {
        for i in 0..6 {
            self.fcap[i] = min_nan(self.fcap[i], m.fcap[i]);
            self.vcap[i] = min_nan(self.vcap[i], m.vcap[i]);
            self.fmax[i] = min_nan(self.fmax[i], m.fmax[i]);
            self.vmax[i] = min_nan(self.vmax[i], m.vmax[i]);
            self.stiff[i] = min_nan(self.stiff[i], m.stiff[i]);
        }
        self.fe_min = min_nan(self.fe_min, m.fe_min);
    }

    /// Adds the dynamic metrics of the next reachable orientation.
    #[inline]
    fn add_dynamics(&mut self, d: &DynamicMetrics) {
        self.dynamic += 1;
        self.tau_hold_max = max_nan(self.tau_hold_max, d.tau_hold_max);
        self.tau_accel_max = max_nan(self.tau_accel_max, d.tau_accel_max);
    }

    /// The row of a set of `n` orientations.
    fn finish(self, n: usize) -> Reduced {
        let fraction = |count: usize| {
            if n == 0 { 0.0 } else { count as f64 / n as f64 }
        };
        let nan = f64::NAN;
        let none = self.reachable == 0;
        let value = |v: f64| if none { nan } else { v };
        let values = |v: [f64; 6]| v.map(value);
        Reduced {
            orientations: n,
            reachable_fraction: fraction(self.reachable),
            in_band_fraction: fraction(self.band),
            in_band_t_fraction: fraction(self.band_t),
            in_band_r_fraction: fraction(self.band_r),
            cond_min: value(self.cond_min),
            cond_mean: value(self.cond_sum / self.reachable as f64),
            cond_max: value(self.cond_max),
            fcap_min: values(self.fcap),
            vcap_min: values(self.vcap),
            fmax_min: values(self.fmax),
            vmax_min: values(self.vmax),
            stiff_min: values(self.stiff),
            fe_min_min: value(self.fe_min),
            det_jx_n_min_abs: value(self.det_min),
            ti_min_abs: value(self.ti_min),
            tau_hold_max_max: if self.dynamic == 0 {
                nan
            } else {
                self.tau_hold_max
            },
            tau_accel_max_max: if self.dynamic == 0 {
                nan
            } else {
                self.tau_accel_max
            },
        }
    }
}

/// Folds the results of one position over an orientation set (in set order) into one
/// row. A pure function of `results`; `orientations` is `results.len()`. An empty slice
/// gives zero orientations, fractions 0 and NaN elsewhere.
pub fn reduce(results: &[PoseResult]) -> Reduced {
    let mut fold = Fold::new();
    for m in results.iter().filter_map(|r| r.as_ref().ok()) {
        fold.add(&ReductionMetrics::from(m));
        fold.add_dynamics(&m.dynamics);
    }
    fold.finish(results.len())
}

/// Evaluates `position` (m) at every orientation of `set` (the poses
/// `Pose::new(position, Vec3::new(roll, pitch, yaw))`, in set order) and reduces them:
/// bitwise `reduce` of their [`metrics::evaluate`] (or [`metrics::evaluate_batch`])
/// results, computing only the metrics the row needs
/// ([`metrics::evaluate_batch_reduced`]) and allocating nothing.
pub fn reduce_position(
    robot: &Robot,
    position: Vec3,
    set: &OrientationSet,
    mode: WorkingMode,
    settings: &MetricSettings,
) -> Reduced {
    reduce_position_on(dispatch::chosen(), robot, position, set, mode, settings)
}

/// [`reduce_position`] on the batch kernels' path `simd` (the same bits on every path).
pub fn reduce_position_on(
    simd: Simd,
    robot: &Robot,
    position: Vec3,
    set: &OrientationSet,
    mode: WorkingMode,
    settings: &MetricSettings,
) -> Reduced {
    let mut fold = Fold::new();
    let n = if folded::applies(robot) {
        let rotations = &set.rotations;
        let (minima, n) =
            folded::fold_position(simd, robot, position, rotations, mode, settings, |m| {
                fold.add_scalars(m)
            });
        fold.take_minima(&minima);
        n
    } else {
        let poses = set.poses_at(position);
        metrics::evaluate_batch_reduced_on(simd, robot, poses, mode, settings, |m| fold.add(m))
    };
    // The dynamics after the tuned batch, and only when asked for: the reachable
    // orientations again, in set order.
    if let Some(dynamics) = settings.dynamics {
        let mut evaluator = DynamicsEvaluator::new(robot, mode, dynamics);
        for pose in set.poses_at(position) {
            if let Some(d) = evaluator.at(&pose) {
                fold.add_dynamics(&d);
            }
        }
    }
    fold.finish(n)
}

/// [`reduce_position`], for callers that pass a scratch vector: `scratch` is no longer
/// needed (no per-pose results are kept) and is left empty.
pub fn evaluate_position(
    robot: &Robot,
    position: Vec3,
    set: &OrientationSet,
    mode: WorkingMode,
    settings: &MetricSettings,
    scratch: &mut Vec<PoseResult>,
) -> Reduced {
    scratch.clear();
    reduce_position(robot, position, set, mode, settings)
}
