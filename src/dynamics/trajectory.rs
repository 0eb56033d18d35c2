//! Trajectories for inverse dynamics, and the time series of a run along one.
//!
//! A [`Trajectory`] gives the pose, twist [v_Pc; ω] and twist rate [v̇_Pc; ω̇] (world axes,
//! SI) at any time of [0, duration]. The generators here:
//! - [`PointToPoint`]: a straight line of Pc and a rotation about one fixed axis, both with
//!   the quintic time law s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (τ = t/T), so the platform starts and
//!   stops at rest with zero acceleration;
//! - [`Circle`]: Pc on a circle at constant angular speed, the orientation held;
//! - [`Sinusoid`]: each of x, y, z, roll, pitch, yaw a sinusoid about a centre pose;
//! - [`Hold`]: a pose at rest;
//! - [`Sequence`]: segments one after the other.
//!
//! The trajectory CSV (a file of timed poses) is in [`super::trajectory_csv`]. Every rate
//! is exact (no finite differences): orientations given by roll, pitch and yaw go through
//! [`angular_from_rpy`].

use super::Twist;
use crate::kinematics::Pose;
use crate::robot::Vec3;
use nalgebra::{Matrix3, Rotation3};
use std::f64::consts::TAU;

/// A motion of the platform: pose, twist and twist rate at any time of [0, duration].
pub trait Trajectory: std::fmt::Debug + Send + Sync {
    /// Its length in time (s), positive.
    fn duration(&self) -> f64;
    /// Pose, twist and twist rate at time `t` (s), clamped to [0, duration].
    fn at(&self, t: f64) -> (Pose, Twist, Twist);
    /// The times the trajectory is given at, when it is made of samples (a trajectory CSV's
    /// rows): the default sample times of a run along it.
    fn knots(&self) -> Option<Vec<f64>> {
        None
    }
}

/// A twist or twist rate from its linear and angular parts.
fn twist(linear: Vec3, angular: Vec3) -> Twist {
    Twist::new(
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    )
}

/// The columns of E(rpy) in ω = E·(roll̇, pitcḣ, yaẇ) for R = Rz(yaw)·Ry(pitch)·Rx(roll),
/// and their time derivatives given the angle rates.
fn rpy_axes(rpy: &Vec3, rate: &Vec3) -> (Matrix3<f64>, Matrix3<f64>) {
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    let (dp, dy) = (rate.y, rate.z);
    // ω = roll̇·Rz·Ry·x + pitcḣ·Rz·y + yaẇ·z.
    let e = Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0);
    let e_dot = Matrix3::new(
        -sy * cp * dy - cy * sp * dp,
        -cy * dy,
        0.0,
        cy * cp * dy - sy * sp * dp,
        -sy * dy,
        0.0,
        -cp * dp,
        0.0,
        0.0,
    );
    (e, e_dot)
}

/// Angular velocity and acceleration (world axes) of R = Rz(yaw)·Ry(pitch)·Rx(roll) from
/// the angles, their rates and their second derivatives (rad, rad/s, rad/s²).
pub fn angular_from_rpy(rpy: &Vec3, rate: &Vec3, accel: &Vec3) -> (Vec3, Vec3) {
    let (e, e_dot) = rpy_axes(rpy, rate);
    (e * rate, e * accel + e_dot * rate)
}

/// The inverse of [`angular_from_rpy`]: the angle rates and second derivatives from ω and
/// ω̇. `None` at pitch = ±90° (gimbal lock), where the angle rates are undefined.
pub fn rpy_rates_from_angular(rpy: &Vec3, omega: &Vec3, alpha: &Vec3) -> Option<(Vec3, Vec3)> {
    let (e0, _) = rpy_axes(rpy, &Vec3::zeros());
    if rpy.y.cos().abs() < 1e-9 {
        return None;
    }
    let inverse = e0.try_inverse()?;
    let rate = inverse * omega;
    let (_, e_dot) = rpy_axes(rpy, &rate);
    Some((rate, inverse * (alpha - e_dot * rate)))
}

/// The pose and exact rates of a motion given per coordinate: x, y, z (m) and roll, pitch,
/// yaw (rad), each with its first and second time derivatives.
pub fn from_coordinates(q: &[f64; 6], dq: &[f64; 6], ddq: &[f64; 6]) -> (Pose, Twist, Twist) {
    let v = |a: &[f64; 6], i: usize| Vec3::new(a[i], a[i + 1], a[i + 2]);
    let rpy = v(q, 3);
    let (omega, alpha) = angular_from_rpy(&rpy, &v(dq, 3), &v(ddq, 3));
    (
        Pose::new(v(q, 0), rpy),
        twist(v(dq, 0), omega),
        twist(v(ddq, 0), alpha),
    )
}

fn positive_time(duration: f64) -> bool {
    duration > 0.0 && duration.is_finite()
}

/// Point-to-point motion from `start` to `end` in `duration` seconds.
#[derive(Debug, Clone, Copy)]
pub struct PointToPoint {
    start: Pose,
    r0: Matrix3<f64>,
    /// End position minus start position (m).
    displacement: Vec3,
    /// Rotation vector of R_end·R_startᵀ (world axes, rad).
    rotation: Vec3,
    duration: f64,
}

impl PointToPoint {
    /// `None` unless `duration` is positive and finite.
    pub fn new(start: Pose, end: Pose, duration: f64) -> Option<Self> {
        if !positive_time(duration) {
            return None;
        }
        let r0 = start.rotation();
        let relative = Rotation3::from_matrix_unchecked(end.rotation() * r0.transpose());
        Some(PointToPoint {
            start,
            r0,
            displacement: end.position - start.position,
            rotation: relative.scaled_axis(),
            duration,
        })
    }
}

impl Trajectory for PointToPoint {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        let big_t = self.duration;
        let tau = (t / big_t).clamp(0.0, 1.0);
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let sd = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / big_t;
        let sdd = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (big_t * big_t);
        let position = self.start.position + self.displacement * s;
        let rotation = Rotation3::new(self.rotation * s).matrix() * self.r0;
        let (d, r) = (self.displacement, self.rotation);
        (
            Pose::from_rotation(position, &rotation),
            twist(d * sd, r * sd),
            twist(d * sdd, r * sdd),
        )
    }
}

/// Pc on a circle at constant angular speed, the orientation held at `rpy`.
#[derive(Debug, Clone, Copy)]
pub struct Circle {
    centre: Vec3,
    radius: f64,
    /// In-plane unit vectors: Pc = centre + radius·(cos φ·u + sin φ·v), v = n × u.
    u: Vec3,
    v: Vec3,
    /// φ at t = 0 (rad) and dφ/dt (rad/s, negative turns clockwise about n).
    phase: f64,
    speed: f64,
    rpy: Vec3,
    duration: f64,
}

impl Circle {
    /// A circle about `centre` (m) of `radius` (m) in the plane of normal `normal`, one turn
    /// per `period` (s, negative: clockwise about the normal), starting at angle
    /// `start_angle` (rad) from u, the unit projection of world x on the plane (of world y
    /// when the normal is along x), for `duration` (s). `None` for a zero normal, a
    /// non-positive radius or duration, or a zero or non-finite period.
    pub fn new(
        centre: Vec3,
        radius: f64,
        normal: Vec3,
        period: f64,
        start_angle: f64,
        rpy: Vec3,
        duration: f64,
    ) -> Option<Self> {
        let n = normal.try_normalize(1e-12)?;
        let valid = radius > 0.0 && radius.is_finite() && positive_time(duration);
        if !(valid && period != 0.0 && period.is_finite()) {
            return None;
        }
        let x = if n.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let u = (x - n * n.dot(&x)).normalize();
        Some(Circle {
            centre,
            radius,
            u,
            v: n.cross(&u),
            phase: start_angle,
            speed: TAU / period,
            rpy,
            duration,
        })
    }
}

impl Trajectory for Circle {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        let t = t.clamp(0.0, self.duration);
        let (s, c) = (self.phase + self.speed * t).sin_cos();
        let (r, w) = (self.radius, self.speed);
        let radial = self.u * c + self.v * s;
        let tangent = self.v * c - self.u * s;
        (
            Pose::new(self.centre + radial * r, self.rpy),
            twist(tangent * (r * w), Vec3::zeros()),
            twist(-radial * (r * w * w), Vec3::zeros()),
        )
    }
}

/// Each coordinate q_i = c_i + A_i·sin(2π f_i t + φ_i) about a centre pose c: x, y, z (m),
/// roll, pitch, yaw (rad).
#[derive(Debug, Clone, Copy)]
pub struct Sinusoid {
    centre: [f64; 6],
    amplitude: [f64; 6],
    /// 2π f_i (rad/s).
    angular_frequency: [f64; 6],
    phase: [f64; 6],
    duration: f64,
}

impl Sinusoid {
    /// `None` unless `duration` is positive and every value finite.
    pub fn new(
        centre: Pose,
        amplitude: [f64; 6],
        frequency_hz: [f64; 6],
        phase: [f64; 6],
        duration: f64,
    ) -> Option<Self> {
        let finite = |a: &[f64; 6]| a.iter().all(|x| x.is_finite());
        let values = finite(&amplitude) && finite(&frequency_hz) && finite(&phase);
        if !(positive_time(duration) && values) {
            return None;
        }
        Some(Sinusoid {
            centre: centre.coordinates(),
            amplitude,
            angular_frequency: frequency_hz.map(|f| TAU * f),
            phase,
            duration,
        })
    }
}

impl Trajectory for Sinusoid {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        let t = t.clamp(0.0, self.duration);
        let (mut q, mut dq, mut ddq) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        for i in 0..6 {
            let (a, w) = (self.amplitude[i], self.angular_frequency[i]);
            let (s, c) = (w * t + self.phase[i]).sin_cos();
            q[i] = self.centre[i] + a * s;
            dq[i] = a * w * c;
            ddq[i] = -a * w * w * s;
        }
        from_coordinates(&q, &dq, &ddq)
    }
}

/// A pose at rest for a duration.
#[derive(Debug, Clone, Copy)]
pub struct Hold {
    pose: Pose,
    duration: f64,
}

impl Hold {
    /// `None` unless `duration` is positive and finite.
    pub fn new(pose: Pose, duration: f64) -> Option<Self> {
        positive_time(duration).then_some(Hold { pose, duration })
    }
}

impl Trajectory for Hold {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, _t: f64) -> (Pose, Twist, Twist) {
        (self.pose, Twist::zeros(), Twist::zeros())
    }
}

/// Segments one after the other: segment k runs from the sum of the durations before it.
/// At a boundary the later segment gives the sample.
#[derive(Debug)]
pub struct Sequence {
    segments: Vec<Box<dyn Trajectory>>,
    /// Start time of each segment, and the total duration at the end.
    starts: Vec<f64>,
}

impl Sequence {
    /// `None` for no segments.
    pub fn new(segments: Vec<Box<dyn Trajectory>>) -> Option<Self> {
        if segments.is_empty() {
            return None;
        }
        let mut starts = vec![0.0];
        for s in &segments {
            starts.push(starts.last().unwrap_or(&0.0) + s.duration());
        }
        Some(Sequence { segments, starts })
    }

    /// The start time of each segment (s).
    pub fn starts(&self) -> &[f64] {
        &self.starts[..self.segments.len()]
    }
}

impl Trajectory for Sequence {
    fn duration(&self) -> f64 {
        self.starts[self.segments.len()]
    }

    fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        // The last segment that has started by t.
        let k = self.starts[1..self.segments.len()].partition_point(|&s| s <= t);
        self.segments[k].at(t - self.starts[k])
    }

    fn knots(&self) -> Option<Vec<f64>> {
        let mut all = Vec::new();
        for (segment, start) in self.segments.iter().zip(&self.starts) {
            all.extend(segment.knots()?.iter().map(|t| t + start));
        }
        all.dedup();
        Some(all)
    }
}
