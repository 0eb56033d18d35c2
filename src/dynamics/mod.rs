//! Inverse dynamics (docs/model.md#dynamics, the paper's section 4): from the platform's pose,
//! twist and twist rate, the actuator torques and every joint force.
//!
//! Two independent formulations:
//! - [`newton_euler`]: the paper's roadmap (§4.1), body by body, giving every joint force;
//! - [`virtual_work`]: τ = J⁻ᵀ(Σ_b J_bᵀ W_b − W_ext), with each body's Jacobian J_b derived
//!   from the kinematics, giving only the torques. It shares the inverse kinematics and
//!   nothing else, and serves as a cross-check (`hexamap dynamics --check`).
//!
//! Conventions: SI, world axes. The twist is ẋ = [v_Pc; ω], its rate [v̇_Pc; ω̇]. Joint
//! forces are exerted on the body named second: `f_b` rod → platform at Pi, `f_c` arm →
//! rod at Pa, `f_a` ground → arm at Ps, `m_a` ground → arm (the bearing moment, ⊥ e), `tau`
//! the actuator torque about e acting on the arm, referred to the joint side of the gear
//! and including the torque that accelerates the motor's rotor (N²·J_m·θ̈).

pub mod newton_euler;
mod platform_lu;
pub mod spline;
pub mod trajectory;
pub mod virtual_work;

pub use newton_euler::{
    ChainDynamics, Dynamics, DynamicsData, energy, newton_euler, newton_euler_in,
};
pub use virtual_work::virtual_work;

use crate::kinematics::Unreachable;
use nalgebra::Vector6;
use std::fmt;

/// Twist [v_Pc; ω] (m/s, rad/s) or twist rate [v̇_Pc; ω̇] (m/s², rad/s²), world axes.
pub type Twist = Vector6<f64>;

/// Why the dynamics of a state cannot be computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DynamicsError {
    /// The pose is not reachable.
    Unreachable(Unreachable),
    /// Chain `chain` is at a serial singularity (e·(l × h) = 0): θ̇ is undefined.
    SerialSingularity { chain: usize },
    /// The platform is at a parallel singularity (det Jx = 0): the rods' axial forces are
    /// undefined.
    ParallelSingularity,
    /// The robot has no mass model.
    NoMassModel,
}

impl DynamicsError {
    /// The short code for a `status` column.
    pub fn status(&self) -> String {
        match self {
            DynamicsError::Unreachable(u) => u.status(),
            DynamicsError::SerialSingularity { chain } => format!("serial_singular_chain{chain}"),
            DynamicsError::ParallelSingularity => "parallel_singular".to_string(),
            DynamicsError::NoMassModel => "no_mass_model".to_string(),
        }
    }
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::Unreachable(u) => write!(f, "{u}"),
            DynamicsError::SerialSingularity { chain } => write!(
                f,
                "chain {chain} is at a serial singularity (arm and rod aligned): its actuator speed is undefined"
            ),
            DynamicsError::ParallelSingularity => write!(
                f,
                "the platform is at a parallel singularity (det Jx = 0): the rod forces are undefined"
            ),
            DynamicsError::NoMassModel => write!(
                f,
                "the robot has no mass model: add a [mass] table to its robot file (see README, Inverse dynamics)"
            ),
        }
    }
}

impl std::error::Error for DynamicsError {}

impl From<Unreachable> for DynamicsError {
    fn from(u: Unreachable) -> Self {
        DynamicsError::Unreachable(u)
    }
}

/// Relative size of e·(l × h) against l·h, and of a pivot, below which a state is singular.
pub(crate) const SINGULAR: f64 = 1e-12;
