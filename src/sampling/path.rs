//! Evenly spaced poses on the straight line between two poses.

use super::{SamplingError, check_finite, check_index};
use crate::kinematics::pose::Pose;
use crate::units::{edge, snapped};

/// `points` poses (>= 2) from `start` to `end`: point `k` at `t = k/(points − 1)` has
/// every coordinate (x, y, z, roll, pitch, yaw) `start + t·(end − start)`, and the last
/// point is `end` exactly; a point off a round value only by floating-point noise is
/// moved onto it ([`crate::units::snapped`]). Roll, pitch and yaw are interpolated as numbers, not along a
/// geodesic of rotations.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    start: [f64; 6],
    end: [f64; 6],
    points: u64,
    length: f64,
}

impl Path {
    pub fn new(start: Pose, end: Pose, points: u64) -> Result<Self, SamplingError> {
        let (start, end) = (start.coordinates(), end.coordinates());
        check_finite("path: start", &start)?;
        check_finite("path: end", &end)?;
        if points < 2 {
            return Err(SamplingError::PathPoints { points });
        }
        let length = (0..3)
            .map(|k| (end[k] - start[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        Ok(Path {
            start,
            end,
            points,
            length,
        })
    }

    pub fn len(&self) -> u64 {
        self.points
    }

    /// Always false: a path has at least two poses.
    pub fn is_empty(&self) -> bool {
        self.points == 0
    }

    pub fn start(&self) -> Pose {
        Pose::from_coordinates(self.start)
    }

    pub fn end(&self) -> Pose {
        Pose::from_coordinates(self.end)
    }

    /// The distance between the start and end positions (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The path parameter `t = index/(points − 1)` of pose `index`, in [0, 1].
    pub fn parameter(&self, index: u64) -> f64 {
        check_index("path", index, self.points);
        index as f64 / (self.points - 1) as f64
    }

    /// The arc length from the start to pose `index` (m): `t·length()`. Zero all along
    /// a path that only turns the platform; use [`Path::parameter`] to plot such a path.
    pub fn path_coordinate(&self, index: u64) -> f64 {
        let t = self.parameter(index);
        if index + 1 == self.points {
            return self.length;
        }
        t * self.length
    }

    /// Pose number `index` (SI).
    ///
    /// # Panics
    /// If `index >= self.len()`.
    pub fn pose(&self, index: u64) -> Pose {
        let t = self.parameter(index);
        if index + 1 == self.points {
            return Pose::from_coordinates(self.end);
        }
        let mut c = [0.0; 6];
        for k in 0..6 {
            let value = self.start[k] + t * (self.end[k] - self.start[k]);
            // The round study value a point stands for, as on a grid axis.
            let millimetres = k < 3;
            let scale = edge(self.start[k], millimetres)
                .abs()
                .max(edge(self.end[k], millimetres).abs());
            c[k] = snapped(value, millimetres, scale);
        }
        Pose::from_coordinates(c)
    }
}
