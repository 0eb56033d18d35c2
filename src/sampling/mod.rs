//! Pose generators of a workspace study, with random access by index.
//!
//! Every sampler is immutable and `pose(i)` is a pure function of the sampler and `i`:
//! the same pose whatever order the indices are asked in, on whatever thread. The sweep
//! engine relies on this to evaluate chunks of indices in parallel, to shard a study and
//! to resume it by index.
//!
//! Values are SI inside (m, rad): the constructors take SI, and the study-file layer
//! converts the mm and degrees of the files (see [`crate::units`]). The one exception is
//! [`PoseList::from_csv`], which reads the edge units (mm, deg) of a CSV file. Error
//! messages print lengths in mm and angles in degrees, the units users write.
//!
//! | sampler | poses | index order |
//! | --- | --- | --- |
//! | [`Grid`] | a regular grid over any subset of the six coordinates | C order, last listed axis fastest |
//! | [`RandomBox`] | uniform in a box, counter-based SplitMix64 | pose `i` = draws `6i..6i+6` |
//! | [`SobolBox`] | a Sobol sequence (Joe–Kuo numbers) scaled to a box, optionally Owen-scrambled | sequence order |
//! | [`Path`] | evenly spaced points on the straight line between two poses | start to end |
//! | [`PoseList`] | explicit poses, from a CSV file or a vector | row order |

mod grid;
mod list;
mod path;
mod random;
mod sobol;

pub use grid::{AxisRange, Grid, GridAxis, GridShape, MAX_AXIS_POINTS, Spacing};
pub use list::{LIST_COLUMNS, PoseList, PoseListError};
pub use path::Path;
pub use random::{RandomBox, splitmix64_mix, unit_interval};
pub use sobol::{MAX_SOBOL_POINTS, SobolBox, sobol_integer};

use crate::kinematics::pose::Pose;
use crate::units::{to_deg, to_mm};

/// Names of the six pose coordinates, in the order of [`Pose::coordinates`]: x, y, z
/// (m), roll, pitch, yaw (rad).
pub const COORDINATES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The index (0..6) of a coordinate name of [`COORDINATES`].
pub fn coordinate_index(name: &str) -> Result<usize, SamplingError> {
    COORDINATES
        .iter()
        .position(|c| *c == name)
        .ok_or_else(|| SamplingError::UnknownCoordinate {
            name: name.to_string(),
            suggestion: closest_coordinate(name),
        })
}

fn closest_coordinate(name: &str) -> Option<&'static str> {
    let lower = name.trim().to_ascii_lowercase();
    // Common spellings with units or long names: `z_mm`, `Roll`, `roll_deg`, `pitch_rad`.
    let stem = lower
        .trim_end_matches("_mm")
        .trim_end_matches("_m")
        .trim_end_matches("_deg")
        .trim_end_matches("_rad");
    if let Some(c) = COORDINATES.iter().find(|c| **c == stem) {
        return Some(c);
    }
    crate::suggest::closest(stem, COORDINATES)
}

/// A value of coordinate `coordinate` (SI) in the edge units with its unit, for messages:
/// `-12.5 mm`, `30 deg`.
pub(crate) fn edge_value(coordinate: usize, value: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let (shown, unit) = if coordinate < 3 {
        (to_mm(value), "mm")
    } else {
        (to_deg(value), "deg")
    };
    // Six decimals hide the rounding of the SI conversion (100 mm -> 0.1 m -> 100.00000000000001).
    let text = format!("{shown:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    let text = if text == "-0" { "0" } else { text };
    format!("{text} {unit}")
}

/// A sampler that cannot be built. Every message names the field and says the fix;
/// values are printed in mm and degrees.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SamplingError {
    /// A coordinate name that is not one of [`COORDINATES`].
    #[error(
        "unknown coordinate `{name}`{}: use one of `x`, `y`, `z`, `roll`, `pitch`, `yaw`",
        suggestion.map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default()
    )]
    UnknownCoordinate {
        name: String,
        suggestion: Option<&'static str>,
    },
    /// A coordinate index outside 0..6.
    #[error("coordinate index {index} is out of range: use 0..6 (x, y, z, roll, pitch, yaw)")]
    CoordinateIndex { index: usize },
    /// A value that must be a finite number is NaN or infinite. `field` names it, e.g.
    /// "grid axis `z`: `from`".
    #[error("{field} must be a finite number, got {value}")]
    NotFinite { field: String, value: f64 },
    /// A grid axis listed twice.
    #[error("grid axis `{axis}` is listed twice: list each coordinate once")]
    DuplicateAxis { axis: &'static str },
    /// `steps` below 1.
    #[error(
        "grid axis `{axis}`: steps must be at least 1, got {steps} (steps is the number of points, 1 gives just `from`)"
    )]
    Steps { axis: &'static str, steps: i64 },
    /// `step` zero or negative.
    #[error(
        "grid axis `{axis}`: step must be positive, got {step}: give the spacing between points"
    )]
    Step { axis: &'static str, step: String },
    /// `from` > `to` on a grid axis.
    #[error(
        "grid axis `{axis}`: from ({from}) is greater than to ({to}): swap them, ranges go from low to high"
    )]
    ReversedAxis {
        axis: &'static str,
        from: String,
        to: String,
    },
    /// `from` == `to` with more than one step: every point would be the same.
    #[error(
        "grid axis `{axis}`: from equals to ({value}) with steps = {steps}: use steps = 1 for a single value, or widen the range"
    )]
    EmptyAxis {
        axis: &'static str,
        value: String,
        steps: i64,
    },
    /// One axis with more points than [`MAX_AXIS_POINTS`].
    #[error(
        "grid axis `{axis}`: {points} points is more than the limit of {MAX_AXIS_POINTS}: use a larger step or fewer steps"
    )]
    AxisTooLong { axis: &'static str, points: f64 },
    /// The product of the axis lengths does not fit in a u64.
    #[error("grid: the number of poses overflows 2^64: use fewer points on some axes")]
    GridTooLarge,
    /// lo > hi in a box.
    #[error(
        "{sampler} `{axis}`: lo ({lo}) is greater than hi ({hi}): swap them, ranges go from low to high"
    )]
    ReversedBox {
        sampler: &'static str,
        axis: &'static str,
        lo: String,
        hi: String,
    },
    /// `count` of 0.
    #[error("{sampler}: count must be at least 1, got 0")]
    ZeroCount { sampler: &'static str },
    /// skip + count beyond [`MAX_SOBOL_POINTS`].
    #[error(
        "sobol box: skip + count must be at most 2^53 = {MAX_SOBOL_POINTS}, got skip = {skip} and count = {count}: ask for fewer points"
    )]
    SobolTooLong { skip: u64, count: u64 },
    /// A path with fewer than two points.
    #[error("path: points must be at least 2 (the start and the end), got {points}")]
    PathPoints { points: u64 },
    /// A pose list with no pose.
    #[error("pose list: no poses: give at least one pose")]
    EmptyList,
}

/// The poses of a study: one of the five samplers.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampler {
    Grid(Grid),
    Random(RandomBox),
    Sobol(SobolBox),
    Path(Path),
    List(PoseList),
}

impl Sampler {
    /// The number of poses (at least 1 for every sampler).
    pub fn len(&self) -> u64 {
        match self {
            Sampler::Grid(s) => s.len(),
            Sampler::Random(s) => s.len(),
            Sampler::Sobol(s) => s.len(),
            Sampler::Path(s) => s.len(),
            Sampler::List(s) => s.len(),
        }
    }

    /// Always false: every sampler has at least one pose.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Pose number `index` (SI), a pure function of the sampler and `index`.
    ///
    /// # Panics
    /// If `index >= self.len()`.
    pub fn pose(&self, index: u64) -> Pose {
        match self {
            Sampler::Grid(s) => s.pose(index),
            Sampler::Random(s) => s.pose(index),
            Sampler::Sobol(s) => s.pose(index),
            Sampler::Path(s) => s.pose(index),
            Sampler::List(s) => s.pose(index),
        }
    }

    /// For grids, the varying axes in storage order (the first listed axis varies
    /// slowest): a map of `len()` values reshapes into an array of shape
    /// `axes.map(|a| a.values.len())`. `None` for the other samplers.
    pub fn grid_axes(&self) -> Option<&[GridAxis]> {
        match self {
            Sampler::Grid(s) => Some(s.axes()),
            _ => None,
        }
    }

    /// A short name of the kind of sampler: `grid`, `random`, `sobol`, `path`, `list`.
    pub fn kind(&self) -> &'static str {
        match self {
            Sampler::Grid(_) => "grid",
            Sampler::Random(_) => "random",
            Sampler::Sobol(_) => "sobol",
            Sampler::Path(_) => "path",
            Sampler::List(_) => "list",
        }
    }
}

impl From<Grid> for Sampler {
    fn from(s: Grid) -> Self {
        Sampler::Grid(s)
    }
}

impl From<RandomBox> for Sampler {
    fn from(s: RandomBox) -> Self {
        Sampler::Random(s)
    }
}

impl From<SobolBox> for Sampler {
    fn from(s: SobolBox) -> Self {
        Sampler::Sobol(s)
    }
}

impl From<Path> for Sampler {
    fn from(s: Path) -> Self {
        Sampler::Path(s)
    }
}

impl From<PoseList> for Sampler {
    fn from(s: PoseList) -> Self {
        Sampler::List(s)
    }
}

/// Panics with a clear message when `index` is out of range; shared by the samplers.
#[inline]
#[track_caller]
pub(crate) fn check_index(sampler: &str, index: u64, len: u64) {
    assert!(
        index < len,
        "{sampler}: pose index {index} out of range (len {len})"
    );
}

/// Checks that every value is finite, naming `what` and the coordinate.
pub(crate) fn check_finite(what: &str, values: &[f64; 6]) -> Result<(), SamplingError> {
    for (c, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(SamplingError::NotFinite {
                field: format!("{what} `{}`", COORDINATES[c]),
                value: *v,
            });
        }
    }
    Ok(())
}

/// Validated box bounds shared by [`RandomBox`] and [`SobolBox`]: lo <= hi per coordinate.
pub(crate) fn check_box(
    sampler: &'static str,
    lo: &[f64; 6],
    hi: &[f64; 6],
) -> Result<(), SamplingError> {
    check_finite(&format!("{sampler}: lo"), lo)?;
    check_finite(&format!("{sampler}: hi"), hi)?;
    for c in 0..6 {
        if lo[c] > hi[c] {
            return Err(SamplingError::ReversedBox {
                sampler,
                axis: COORDINATES[c],
                lo: edge_value(c, lo[c]),
                hi: edge_value(c, hi[c]),
            });
        }
    }
    Ok(())
}

/// `lo + u·(hi − lo)` for `u` in [0, 1), kept within [lo, hi] against rounding.
#[inline]
pub(crate) fn scale(lo: f64, hi: f64, u: f64) -> f64 {
    (lo + u * (hi - lo)).min(hi)
}
