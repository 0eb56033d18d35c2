//! Pose parameterisation, closed-form inverse kinematics and Newton forward kinematics.

pub mod forward;
pub mod inverse;
pub mod jacobian;
pub mod limits;
pub mod pose;

pub use forward::{ForwardError, ForwardOptions, ForwardSolution, forward_kinematics};
pub use inverse::{IkSolution, Unreachable, inverse_kinematics, solve_chains};
pub use pose::Pose;
