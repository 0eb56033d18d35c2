//! Regular grids over any subset of the six pose coordinates.

use super::{COORDINATES, SamplingError, check_finite, check_index, coordinate_index, edge_value};
use crate::kinematics::pose::Pose;
use crate::units::{edge, snapped};

/// The largest number of points on one grid axis.
pub const MAX_AXIS_POINTS: u64 = 100_000_000;

/// How the points of a grid axis are spaced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spacing {
    /// A number of points, at least 1, evenly spread over `[from, to]` with both ends
    /// included (1 gives just `from`). Signed so that a negative count from a study
    /// file gets its own message here.
    Steps(i64),
    /// A spacing (SI, > 0): points `from + k·step` for k = 0, 1, ... while
    /// `from + k·step <= to + 1e-9·step`.
    Step(f64),
}

/// The shape of a grid study: axis lengths in storage order (last fastest), and the
/// cell size along each when every varying axis is a position coordinate (m).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridShape {
    /// Coordinate names of the axes (`x`, `roll`, ...), in storage order.
    pub axes: Vec<String>,
    pub lengths: Vec<usize>,
    /// `Some(spacing per axis)` when the grid varies positions only.
    pub position_spacing: Option<Vec<f64>>,
    /// The values along each axis, in mm or degrees (as the pose columns).
    #[serde(default)]
    pub values: Vec<Vec<f64>>,
}

/// One varying axis of a grid as given: a coordinate (0..6, see [`COORDINATES`]), its
/// range `[from, to]` (SI, from <= to) and its spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisRange {
    pub coordinate: usize,
    pub from: f64,
    pub to: f64,
    pub spacing: Spacing,
}

impl AxisRange {
    pub fn new(coordinate: usize, from: f64, to: f64, spacing: Spacing) -> Self {
        AxisRange {
            coordinate,
            from,
            to,
            spacing,
        }
    }

    /// The axis of the coordinate named `name` (`x`, `y`, `z`, `roll`, `pitch`, `yaw`).
    pub fn named(name: &str, from: f64, to: f64, spacing: Spacing) -> Result<Self, SamplingError> {
        Ok(AxisRange::new(coordinate_index(name)?, from, to, spacing))
    }

    /// The values of the axis, validated, each the SI image of the round study value it
    /// stands for when it is one (see [`crate::units::snapped`]).
    fn values(&self) -> Result<Vec<f64>, SamplingError> {
        let mut values = self.raw_values()?;
        let millimetres = self.coordinate < 3;
        let scale = edge(self.from, millimetres)
            .abs()
            .max(edge(self.to, millimetres).abs());
        // The ends are the study's own values; the points between are computed.
        let last = values.len() - 1;
        for v in &mut values[1..last.max(1)] {
            *v = snapped(*v, millimetres, scale);
        }
        if last > 0 && matches!(self.spacing, Spacing::Step(_)) {
            values[last] = snapped(values[last], millimetres, scale);
        }
        Ok(values)
    }

    /// The values of the axis as computed, validated.
    fn raw_values(&self) -> Result<Vec<f64>, SamplingError> {
        let c = self.coordinate;
        if c >= 6 {
            return Err(SamplingError::CoordinateIndex { index: c });
        }
        let axis = COORDINATES[c];
        let (from, to) = (self.from, self.to);
        for (name, value) in [("from", from), ("to", to)] {
            if !value.is_finite() {
                return Err(SamplingError::NotFinite {
                    field: format!("grid axis `{axis}`: `{name}`"),
                    value,
                });
            }
        }
        if let Spacing::Step(step) = self.spacing
            && !step.is_finite()
        {
            return Err(SamplingError::NotFinite {
                field: format!("grid axis `{axis}`: `step`"),
                value: step,
            });
        }
        // Checked before the range so that a reversed range with a negative step gets
        // the message about the step sign last: the range is the first thing to fix.
        if from > to {
            return Err(SamplingError::ReversedAxis {
                axis,
                from: edge_value(c, from),
                to: edge_value(c, to),
            });
        }
        match self.spacing {
            Spacing::Steps(steps) => {
                if steps < 1 {
                    return Err(SamplingError::Steps { axis, steps });
                }
                if steps > 1 && from == to {
                    return Err(SamplingError::EmptyAxis {
                        axis,
                        value: edge_value(c, from),
                        steps,
                    });
                }
                let n = steps as u64;
                if n > MAX_AXIS_POINTS {
                    return Err(SamplingError::AxisTooLong {
                        axis,
                        points: n as f64,
                    });
                }
                if n == 1 {
                    return Ok(vec![from]);
                }
                let delta = (to - from) / (n - 1) as f64;
                let mut values: Vec<f64> = (0..n).map(|k| from + k as f64 * delta).collect();
                // The last point is `to` itself, whatever the rounding of the formula.
                values[(n - 1) as usize] = to;
                Ok(values)
            }
            Spacing::Step(step) => {
                if step <= 0.0 {
                    return Err(SamplingError::Step {
                        axis,
                        step: edge_value(c, step),
                    });
                }
                let span = ((to - from) + 1e-9 * step) / step;
                let last = span.floor();
                if last + 1.0 > MAX_AXIS_POINTS as f64 {
                    return Err(SamplingError::AxisTooLong {
                        axis,
                        points: last + 1.0,
                    });
                }
                let mut last = last as u64;
                // Guard the floor against rounding: the last point obeys the rule exactly.
                while last > 0 && from + last as f64 * step > to + 1e-9 * step {
                    last -= 1;
                }
                while from + (last + 1) as f64 * step <= to + 1e-9 * step {
                    last += 1;
                }
                Ok((0..=last).map(|k| from + k as f64 * step).collect())
            }
        }
    }
}

/// One varying axis of a built grid: its coordinate (0..6) and its values (SI), increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    pub coordinate: usize,
    pub values: Vec<f64>,
}

impl GridAxis {
    /// The coordinate's name, see [`COORDINATES`].
    pub fn name(&self) -> &'static str {
        COORDINATES[self.coordinate]
    }
}

/// A regular grid: the varying axes in the listed order, the other coordinates fixed.
///
/// Index order is C order, the last listed axis varying fastest: pose `i` has the
/// multi-index `(k_0, ..., k_{d-1})` with `i = ((k_0·n_1 + k_1)·n_2 + k_2)...`, so a map
/// of `len()` values reshapes into an array of shape `(n_0, ..., n_{d-1})`.
///
/// Values with `steps = n` are `from + k·((to − from)/(n − 1))`, computed per point (not
/// by accumulation) with the last one exactly `to`; with `step = s` they are
/// `from + k·s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    axes: Vec<GridAxis>,
    fixed: [f64; 6],
    len: u64,
}

impl Grid {
    /// A grid over `axes` (in index order, the last fastest), every other coordinate at
    /// its value in `fixed` (SI; the entries of varying coordinates are ignored, but must
    /// be finite). No axes gives the single pose `fixed`.
    pub fn new(axes: &[AxisRange], fixed: [f64; 6]) -> Result<Self, SamplingError> {
        check_finite("grid: fixed value of", &fixed)?;
        let mut seen = [false; 6];
        let mut built = Vec::with_capacity(axes.len());
        let mut len: u64 = 1;
        for axis in axes {
            let values = axis.values()?;
            if seen[axis.coordinate] {
                return Err(SamplingError::DuplicateAxis {
                    axis: COORDINATES[axis.coordinate],
                });
            }
            seen[axis.coordinate] = true;
            len = len
                .checked_mul(values.len() as u64)
                .ok_or(SamplingError::GridTooLarge)?;
            built.push(GridAxis {
                coordinate: axis.coordinate,
                values,
            });
        }
        Ok(Grid {
            axes: built,
            fixed,
            len,
        })
    }

    /// The number of poses: the product of the axis lengths.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Always false: a grid has at least one pose.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The varying axes, in index order.
    pub fn axes(&self) -> &[GridAxis] {
        &self.axes
    }

    /// The axis lengths in index order: the shape of a map of this grid.
    pub fn shape(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.values.len()).collect()
    }

    /// The values of the coordinates that do not vary (SI); the entries of varying
    /// coordinates are as given to [`Grid::new`] and unused.
    pub fn fixed(&self) -> [f64; 6] {
        self.fixed
    }

    /// The multi-index of pose `index`, one entry per axis in index order.
    pub fn multi_index(&self, index: u64) -> Vec<usize> {
        check_index("grid", index, self.len);
        let mut rest = index;
        let mut out = vec![0; self.axes.len()];
        for (slot, axis) in out.iter_mut().zip(&self.axes).rev() {
            let n = axis.values.len() as u64;
            *slot = (rest % n) as usize;
            rest /= n;
        }
        out
    }

    /// Pose number `index` (SI).
    ///
    /// # Panics
    /// If `index >= self.len()`.
    pub fn pose(&self, index: u64) -> Pose {
        check_index("grid", index, self.len);
        let mut c = self.fixed;
        let mut rest = index;
        for axis in self.axes.iter().rev() {
            let n = axis.values.len() as u64;
            c[axis.coordinate] = axis.values[(rest % n) as usize];
            rest /= n;
        }
        Pose::from_coordinates(c)
    }
}
