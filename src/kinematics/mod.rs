//! Pose parameterisation, closed-form inverse kinematics and Newton forward kinematics.

pub mod forward;
pub mod inverse;
pub mod jacobian;
pub(crate) mod lanes;
pub mod limits;
pub mod pose;

pub use forward::{
    ForwardError, ForwardOptions, ForwardSolution, Start, TypeIiSide, forward_kinematics,
    forward_kinematics_from,
};
pub use inverse::{IkSolution, Unreachable, solve_chains};
pub use pose::Pose;

use crate::robot::{Robot, WorkingMode};

/// Inverse kinematics with every limit of the robot checked (actuator range, joint
/// cones, rod interference). The error names the chain and the limit.
pub fn inverse_kinematics(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
) -> Result<IkSolution, Unreachable> {
    let solution = solve_chains(robot, pose, mode)?;
    limits::check_limits(robot, &solution)?;
    Ok(solution)
}
