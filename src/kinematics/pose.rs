//! Platform pose: position of the tool point Pc and roll-pitch-yaw orientation.

use crate::robot::Vec3;
use crate::units::{deg, mm, written_deg, written_mm};
use nalgebra::Matrix3;

/// Pose of the platform frame o-xyz in the world frame: Pc (m) and roll, pitch, yaw (rad),
/// with R = Rz(yaw)·Ry(pitch)·Rx(roll).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: Vec3,
    /// (roll, pitch, yaw) in rad.
    pub rpy: Vec3,
}

impl Pose {
    pub fn new(position: Vec3, rpy: Vec3) -> Self {
        Pose { position, rpy }
    }

    /// From `[x, y, z]` in mm and `[roll, pitch, yaw]` in degrees, the edge units.
    pub fn from_mm_deg(values: [f64; 6]) -> Self {
        Pose {
            position: Vec3::new(mm(values[0]), mm(values[1]), mm(values[2])),
            rpy: Vec3::new(deg(values[3]), deg(values[4]), deg(values[5])),
        }
    }

    /// `[x, y, z]` in mm and `[roll, pitch, yaw]` in degrees, as written (round when a
    /// round value loads back to the same pose, see [`written_mm`]).
    pub fn to_mm_deg(&self) -> [f64; 6] {
        let (p, a) = (self.position, self.rpy);
        [
            written_mm(p.x),
            written_mm(p.y),
            written_mm(p.z),
            written_deg(a.x),
            written_deg(a.y),
            written_deg(a.z),
        ]
    }

    /// The six coordinates in SI: x, y, z (m), roll, pitch, yaw (rad).
    pub fn coordinates(&self) -> [f64; 6] {
        let (p, a) = (self.position, self.rpy);
        [p.x, p.y, p.z, a.x, a.y, a.z]
    }

    pub fn from_coordinates(c: [f64; 6]) -> Self {
        Pose::new(Vec3::new(c[0], c[1], c[2]), Vec3::new(c[3], c[4], c[5]))
    }

    /// R = Rz(yaw)·Ry(pitch)·Rx(roll): platform axes in world coordinates.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_from_rpy(self.rpy)
    }

    /// The pose with position `position` and orientation given by the rotation matrix.
    pub fn from_rotation(position: Vec3, rotation: &Matrix3<f64>) -> Self {
        Pose::new(position, rpy_from_rotation(rotation))
    }
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) for `rpy` = (roll, pitch, yaw).
pub fn rotation_from_rpy(rpy: Vec3) -> Matrix3<f64> {
    let (sr, cr) = rpy.x.sin_cos();
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// [`rotation_from_rpy`] of the orientation seen last, kept for the next pose: on a grid
/// of positions every pose has the same orientation, and R's three sine-cosine pairs
/// (libm calls) were 1.6 % of a per-pose map. The same bits as computing R afresh.
#[derive(Debug, Default)]
pub struct LastRotation {
    /// The roll, pitch and yaw's bits, and their R; `None` before the first pose.
    last: Option<([u64; 3], Matrix3<f64>)>,
}

impl LastRotation {
    /// R = [`rotation_from_rpy`] of `rpy`.
    #[inline(always)]
    pub fn of(&mut self, rpy: Vec3) -> Matrix3<f64> {
        let bits = [rpy.x.to_bits(), rpy.y.to_bits(), rpy.z.to_bits()];
        match self.last {
            Some((seen, rotation)) if seen == bits => rotation,
            _ => {
                let rotation = rotation_from_rpy(rpy);
                self.last = Some((bits, rotation));
                rotation
            }
        }
    }
}

/// Inverse of [`rotation_from_rpy`], with pitch in [−90°, 90°].
pub fn rpy_from_rotation(r: &Matrix3<f64>) -> Vec3 {
    let pitch = (-r[(2, 0)]).atan2(r[(0, 0)].hypot(r[(1, 0)]));
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    Vec3::new(roll, pitch, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn last_rotation_is_bitwise_a_fresh_one() {
        // Repeats, one angle changed at a time, and zeros of either sign (sin(−0) = −0).
        let mut last = LastRotation::default();
        for rpy in [
            [0.1, 0.2, 0.3],
            [0.1, 0.2, 0.3],
            [0.1, 0.2, -0.3],
            [0.1, 0.25, -0.3],
            [0.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [0.0, -0.0, 0.0],
            [0.0, 0.0, -0.0],
            [0.1, 0.2, 0.3],
        ] {
            let rpy = Vec3::from(rpy);
            let (got, want) = (last.of(rpy), rotation_from_rpy(rpy));
            for (a, b) in got.iter().zip(want.iter()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{rpy:?}");
            }
        }
    }

    #[test]
    fn rotation_is_yaw_pitch_roll_about_fixed_axes() {
        let rpy = Vec3::new(0.3, -0.4, 1.1);
        let axis = |v: Vec3| Unit::new_normalize(v);
        let expected = Rotation3::from_axis_angle(&axis(Vec3::z()), rpy.z)
            * Rotation3::from_axis_angle(&axis(Vec3::y()), rpy.y)
            * Rotation3::from_axis_angle(&axis(Vec3::x()), rpy.x);
        assert!((rotation_from_rpy(rpy) - expected.matrix()).norm() < 1e-15);
        assert!((rpy_from_rotation(&rotation_from_rpy(rpy)) - rpy).norm() < 1e-14);
    }

    #[test]
    fn edge_units_round_trip() {
        let values = [12.5, -3.0, -450.0, 1.0, -2.0, 30.0];
        let back = Pose::from_mm_deg(values).to_mm_deg();
        for (a, b) in values.iter().zip(&back) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
