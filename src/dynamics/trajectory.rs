//! Trajectories for inverse dynamics, and the time series of a run along one.
//!
//! [`PointToPoint`]: a straight line of Pc and a rotation about one fixed axis, both with
//! the quintic time law s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (τ = t/T), so the platform starts and stops
//! at rest with zero acceleration. Its twist and twist rate are exact.

use super::{DynamicsData, Twist, newton_euler_in};
use crate::kinematics::Pose;
use crate::robot::mass::MassModel;
use crate::robot::{CHAINS, Robot, WorkingMode};
use crate::units::to_deg;
use nalgebra::{Matrix3, Rotation3};
use std::io::Write;

/// Point-to-point motion from `start` to `end` in `duration` seconds.
#[derive(Debug, Clone, Copy)]
pub struct PointToPoint {
    start: Pose,
    r0: Matrix3<f64>,
    /// End position minus start position (m).
    displacement: nalgebra::Vector3<f64>,
    /// Rotation vector of R_end·R_startᵀ (world axes, rad).
    rotation: nalgebra::Vector3<f64>,
    duration: f64,
}

impl PointToPoint {
    /// `None` unless `duration` is positive and finite.
    pub fn new(start: Pose, end: Pose, duration: f64) -> Option<Self> {
        if !(duration > 0.0 && duration.is_finite()) {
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

    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Pose, twist and twist rate at time `t` (s), clamped to [0, duration].
    pub fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        let big_t = self.duration;
        let tau = (t / big_t).clamp(0.0, 1.0);
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let sd = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / big_t;
        let sdd = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (big_t * big_t);
        let position = self.start.position + self.displacement * s;
        let rotation = Rotation3::new(self.rotation * s).matrix() * self.r0;
        let (d, r) = (self.displacement, self.rotation);
        let twist = Twist::new(d.x * sd, d.y * sd, d.z * sd, r.x * sd, r.y * sd, r.z * sd);
        let rate = Twist::new(
            d.x * sdd,
            d.y * sdd,
            d.z * sdd,
            r.x * sdd,
            r.y * sdd,
            r.z * sdd,
        );
        (Pose::from_rotation(position, &rotation), twist, rate)
    }
}

/// Peaks and RMS of a time series, per motor (N·m, s).
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesSummary {
    pub samples: usize,
    /// Samples without dynamics (unreachable, singular), with their time and status.
    pub failed: Vec<(f64, String)>,
    /// Largest |τ_j| and its time.
    pub peak_tau: [(f64, f64); CHAINS],
    /// RMS of τ_j over the samples that have one.
    pub rms_tau: [f64; CHAINS],
}

/// The CSV header of [`write_series`].
pub fn series_header() -> Vec<String> {
    let mut columns: Vec<String> = [
        "t_s",
        "x_mm",
        "y_mm",
        "z_mm",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "status",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (name, unit) in [
        ("theta", "deg"),
        ("theta_dot", "deg_s"),
        ("theta_ddot", "deg_s2"),
        ("tau", "nm"),
        ("f_b", "n"),
        ("f_c", "n"),
        ("f_a", "n"),
        ("m_a", "nm"),
    ] {
        for j in 1..=CHAINS {
            columns.push(format!("{name}{j}_{unit}"));
        }
    }
    columns
}

/// Runs Newton-Euler at `samples` equally spaced times of `trajectory` (both ends
/// included) and writes one CSV row each: the pose, `status` (`ok` or why not: an
/// unreachable or singular sample is a row with its status and empty values), θ, θ̇, θ̈
/// per chain, τ, and the magnitudes of f_b, f_c, f_a and m_a.
pub fn write_series<W: Write>(
    robot: &Robot,
    mass: &MassModel,
    mode: WorkingMode,
    trajectory: &PointToPoint,
    samples: usize,
    out: &mut W,
) -> std::io::Result<SeriesSummary> {
    let samples = samples.max(2);
    writeln!(out, "{}", series_header().join(","))?;
    let mut data = DynamicsData::default();
    let mut summary = SeriesSummary {
        samples,
        failed: Vec::new(),
        peak_tau: [(0.0, 0.0); CHAINS],
        rms_tau: [0.0; CHAINS],
    };
    let mut ok = 0usize;
    for k in 0..samples {
        let t = trajectory.duration() * k as f64 / (samples - 1) as f64;
        let (pose, twist, rate) = trajectory.at(t);
        let p = pose.to_mm_deg();
        // `+ 0.0` writes −0 as 0.
        let mut row = vec![t.to_string()];
        row.extend(p.iter().map(|x| (x + 0.0).to_string()));
        match newton_euler_in(robot, mass, &pose, mode, &twist, &rate, &mut data) {
            Err(e) => {
                row.push(e.status());
                row.extend(std::iter::repeat_n(String::new(), 8 * CHAINS));
                summary.failed.push((t, e.status()));
            }
            Ok(()) => {
                ok += 1;
                row.push("ok".into());
                let c = &data.dynamics.chains;
                let families: [&dyn Fn(usize) -> f64; 8] = [
                    &|j| to_deg(c[j].theta),
                    &|j| to_deg(c[j].theta_dot),
                    &|j| to_deg(c[j].theta_ddot),
                    &|j| c[j].tau,
                    &|j| c[j].f_b.norm(),
                    &|j| c[j].f_c.norm(),
                    &|j| c[j].f_a.norm(),
                    &|j| c[j].m_a.norm(),
                ];
                for family in families {
                    row.extend((0..CHAINS).map(|j| (family(j) + 0.0).to_string()));
                }
                for j in 0..CHAINS {
                    let tau = c[j].tau;
                    if tau.abs() > summary.peak_tau[j].0 {
                        summary.peak_tau[j] = (tau.abs(), t);
                    }
                    summary.rms_tau[j] += tau * tau;
                }
            }
        }
        writeln!(out, "{}", row.join(","))?;
    }
    if ok > 0 {
        for r in &mut summary.rms_tau {
            *r = (*r / ok as f64).sqrt();
        }
    }
    Ok(summary)
}
