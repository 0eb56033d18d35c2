//! A robot's home pose: on the z axis, zero orientation, at the best-conditioned height
//! (smallest `cond`) of the longest reachable stretch of the axis. Used as the default
//! starting guess of forward kinematics and as the pose where default joint mounting
//! axes are centred. Only the actuator ranges count here: the cone and interference
//! limits depend on mounting axes that are centred at this very pose.

use crate::kinematics::{Pose, inverse_kinematics};
use crate::metrics::{MetricSettings, evaluate};
use crate::robot::{Limits, Robot, Vec3, WorkingMode};

/// Samples along z when looking for the reachable interval.
const SAMPLES: usize = 2000;

/// The middle of the longest reachable interval of Pc = (0, 0, z), zero orientation, or
/// `None` when no height on the axis is reachable.
pub fn home_pose(robot: &Robot, mode: WorkingMode) -> Option<Pose> {
    let mut ranges_only = robot.clone();
    ranges_only.limits = Limits {
        theta: robot.limits.theta,
        ..Limits::none()
    };
    let robot = &ranges_only;
    let reach: f64 = robot
        .chains
        .iter()
        .map(|c| c.ps.norm() + c.bp.norm() + c.l + c.h)
        .fold(0.0, f64::max);
    let at = |z: f64| Pose::new(Vec3::new(0.0, 0.0, z), Vec3::zeros());
    let ok = |z: f64| inverse_kinematics(robot, &at(z), mode).is_ok();
    let step = 2.0 * reach / SAMPLES as f64;
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for k in 0..=SAMPLES {
        let inside = ok(-reach + step * k as f64);
        match (inside, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| k - s > b - a) {
                    best = Some((s, k));
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start
        && best.is_none_or(|(a, b)| SAMPLES + 1 - s > b - a)
    {
        best = Some((s, SAMPLES + 1));
    }
    let (first, end) = best?;
    let settings = MetricSettings::for_robot(robot);
    let cond = |k: usize| {
        evaluate(robot, &at(-reach + step * k as f64), mode, &settings)
            .map_or(f64::INFINITY, |m| m.cond)
    };
    let best_k = (first..end).min_by(|&a, &b| cond(a).total_cmp(&cond(b)))?;
    Some(at(-reach + step * best_k as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::robot::presets::preset;

    #[test]
    fn paper_home_is_reachable_below_the_base_and_best_conditioned() {
        let robot = preset("paper").unwrap();
        let home = home_pose(&robot, robot.mode).unwrap();
        assert!(
            home.position.z < -0.2 && home.position.z > -0.8,
            "{}",
            home.position.z
        );
        let settings = MetricSettings::for_robot(&robot);
        let cond = |pose: &Pose| evaluate(&robot, pose, robot.mode, &settings).unwrap().cond;
        for dz in [-0.01, 0.01] {
            let mut p = home;
            p.position.z += dz;
            assert!(cond(&p) > cond(&home));
        }
    }
}
