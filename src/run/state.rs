//! `hexamap dynamics --pose P [--twist T --accel A]`: one state through Newton-Euler (and
//! virtual work, to check it), reported as text or JSON.

use crate::dynamics::{newton_euler, virtual_work};
use crate::kinematics::Pose;
use crate::output::dynamics_report::{DynamicsReport, twist_from_edge};
use crate::robot::mass::MassModel;
use crate::robot::{Robot, WorkingMode};

/// A state of the platform as the command line gives it: the pose, and the twist and
/// its rate in mm, degrees and s.
pub struct State {
    pub pose: Pose,
    pub twist: [f64; 6],
    pub accel: [f64; 6],
}

/// The report of one state, and whether it has dynamics (reachable, not singular).
pub struct StateReport {
    /// The text report, or the JSON object (pretty, with a final newline).
    pub text: String,
    pub ok: bool,
}

/// Newton-Euler at `state` (and virtual work with `check`), reported as JSON when `json`.
pub fn state_report(
    robot: &Robot,
    mass: &MassModel,
    mode: WorkingMode,
    state: &State,
    check: bool,
    json: bool,
) -> serde_json::Result<StateReport> {
    let (twist, rate) = (twist_from_edge(state.twist), twist_from_edge(state.accel));
    let pose = &state.pose;
    let result = newton_euler(robot, mass, pose, mode, &twist, &rate);
    let check = check.then(|| virtual_work(robot, mass, pose, mode, &twist, &rate));
    let report = DynamicsReport {
        robot,
        mass,
        pose,
        mode,
        twist: &twist,
        rate: &rate,
        result: &result,
        check: check.as_ref(),
    };
    let text = if json {
        serde_json::to_string_pretty(&report.json())? + "\n"
    } else {
        report.text()
    };
    Ok(StateReport {
        text,
        ok: result.is_ok(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reachable_state_has_dynamics_and_an_unreachable_one_not() {
        let robot = crate::robot::presets::preset("paper").unwrap();
        let mass = robot.mass.clone().unwrap();
        let at = |z_mm: f64| State {
            pose: Pose::from_mm_deg([0.0, 0.0, z_mm, 0.0, 0.0, 0.0]),
            twist: [0.0; 6],
            accel: [0.0; 6],
        };
        let report = state_report(&robot, &mass, robot.mode, &at(-450.0), true, true).unwrap();
        assert!(report.ok);
        let value: serde_json::Value = serde_json::from_str(&report.text).unwrap();
        assert!(value.is_object());
        assert!(report.text.ends_with("}\n"));
        let far = state_report(&robot, &mass, robot.mode, &at(-5000.0), false, false).unwrap();
        assert!(!far.ok);
    }
}
