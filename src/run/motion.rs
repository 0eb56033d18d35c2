//! `hexamap dynamics --pose A --to B`: one point-to-point motion (quintic time law, at
//! rest at both ends) through Newton-Euler, written with the columns of a dynamics
//! study's `dynamics.csv`.

use crate::dynamics::trajectory::PointToPoint;
use crate::input::dynamics_study::MAX_SAMPLES;
use crate::kinematics::Pose;
use crate::robot::mass::MassModel;
use crate::robot::{Robot, WorkingMode};
use crate::run::dynamics::{RunSummary, evaluate_trajectory, summarise, write_csv};

/// A motion that cannot be run, named by the command-line option at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    #[error("--duration must be a positive time in s, got {0}")]
    Duration(f64),
    #[error(
        "--samples {0}: use 2 to {MAX_SAMPLES} (both ends included; a longer motion belongs in a dynamics study)"
    )]
    Samples(usize),
}

/// A point-to-point motion and its sample times.
pub struct Motion {
    trajectory: PointToPoint,
    times: Vec<f64>,
}

impl Motion {
    /// From `from` to `to` in `duration` s, sampled at `samples` equally spaced times,
    /// both ends included.
    pub fn new(from: Pose, to: Pose, duration: f64, samples: usize) -> Result<Motion, MotionError> {
        let trajectory =
            PointToPoint::new(from, to, duration).ok_or(MotionError::Duration(duration))?;
        if !(2..=MAX_SAMPLES).contains(&samples) {
            return Err(MotionError::Samples(samples));
        }
        let times = (0..samples)
            .map(|k| duration * k as f64 / (samples - 1) as f64)
            .collect();
        Ok(Motion { trajectory, times })
    }

    /// Newton-Euler (and virtual work with `check`) at every sample, written as CSV to
    /// `out`, which is flushed; returns the peaks and the samples without dynamics.
    pub fn run<W: std::io::Write>(
        &self,
        robot: &Robot,
        mass: &MassModel,
        mode: WorkingMode,
        check: bool,
        out: &mut W,
    ) -> std::io::Result<RunSummary> {
        let series = evaluate_trajectory(robot, mass, mode, &self.trajectory, &self.times, check);
        write_csv(&series, check, out)?;
        out.flush()?;
        Ok(summarise(&series))
    }
}

/// What a motion prints after its CSV: each motor's peak and RMS torque, then every
/// sample time without dynamics.
pub fn summary_lines(summary: &RunSummary) -> Vec<String> {
    let motors = summary
        .peak_tau
        .iter()
        .zip(&summary.rms_tau)
        .enumerate()
        .map(|(j, ((peak, at), rms))| {
            format!(
                "motor {}: peak |tau| {peak:.4} N·m at t = {at:.4} s, RMS {rms:.4} N·m",
                j + 1
            )
        });
    let failed = summary
        .failed
        .iter()
        .map(|(t, status)| format!("t = {t} s: no dynamics ({status})"));
    motors.chain(failed).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(z_mm: f64) -> Pose {
        Pose::from_mm_deg([0.0, 0.0, z_mm, 0.0, 0.0, 0.0])
    }

    #[test]
    fn a_motion_needs_a_positive_duration_and_two_to_max_samples() {
        let (a, b) = (pose(-450.0), pose(-420.0));
        for bad in [0.0, -1.0, f64::NAN] {
            assert!(matches!(
                Motion::new(a, b, bad, 11),
                Err(MotionError::Duration(_))
            ));
        }
        for bad in [0, 1, MAX_SAMPLES + 1] {
            assert!(matches!(
                Motion::new(a, b, 0.5, bad),
                Err(MotionError::Samples(n)) if n == bad
            ));
        }
        let motion = Motion::new(a, b, 0.5, 3).unwrap();
        assert_eq!(motion.times, [0.0, 0.25, 0.5]);
    }

    #[test]
    fn a_motion_writes_a_header_and_a_row_per_sample_and_sums_up_each_motor() {
        let robot = crate::robot::presets::preset("paper").unwrap();
        let mass = robot.mass.clone().unwrap();
        let motion = Motion::new(pose(-450.0), pose(-420.0), 0.2, 5).unwrap();
        let mut csv = Vec::new();
        let summary = motion
            .run(&robot, &mass, robot.mode, false, &mut csv)
            .unwrap();
        let text = String::from_utf8(csv).unwrap();
        assert_eq!(text.lines().count(), 1 + 5, "{text}");
        assert!(text.starts_with("t_s,"), "{text}");
        let lines = summary_lines(&summary);
        assert_eq!(lines.len(), 6 + summary.failed.len());
        assert!(lines[0].starts_with("motor 1: peak |tau| "), "{}", lines[0]);
    }
}
