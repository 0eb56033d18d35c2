//! Forward kinematics: the pose from six actuator angles, by Newton iteration on the
//! 6-D pose. The step solves Jx·δx = −f with f_j = (|h_j|² − h_j²)/2, whose derivative
//! along a twist δx = [δp; δω] is exactly row j of Jx (docs/model.md#jacobians).

use super::pose::{Pose, rotation_from_rpy};
use crate::robot::{CHAINS, Robot, Vec3};
use crate::units::to_mm;
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector6};
use std::fmt;

/// When to stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardOptions {
    /// Largest allowed rod-length error ||Pi − Pa| − h| (m).
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl Default for ForwardOptions {
    fn default() -> Self {
        ForwardOptions {
            tolerance: 1e-12,
            max_iterations: 50,
        }
    }
}

/// A converged solution and how it was reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardSolution {
    pub pose: Pose,
    pub iterations: usize,
    /// Largest rod-length error at the solution (m).
    pub residual: f64,
}

/// Why the iteration did not converge; the last iterate is kept for diagnosis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForwardError {
    /// Jx became singular at an iterate (a parallel singularity on the way).
    Singular { iteration: usize, pose: Pose },
    /// No convergence within the iteration budget.
    NotConverged {
        iterations: usize,
        residual: f64,
        pose: Pose,
    },
}

impl fmt::Display for ForwardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ForwardError::Singular { iteration, .. } => write!(
                f,
                "forward kinematics hit a singular Jx at iteration {iteration}; try another --guess"
            ),
            ForwardError::NotConverged {
                iterations,
                residual,
                ..
            } => write!(
                f,
                "forward kinematics did not converge in {iterations} iterations (rod-length error {:.3e} mm); \
                 the angles may be unreachable, or try another --guess",
                to_mm(*residual)
            ),
        }
    }
}

impl std::error::Error for ForwardError {}

/// Solves for the pose whose rods close with the arms at `theta`, starting from `guess`.
pub fn forward_kinematics(
    robot: &Robot,
    theta: &[f64; CHAINS],
    guess: &Pose,
    options: &ForwardOptions,
) -> Result<ForwardSolution, ForwardError> {
    let pa: [Vec3; CHAINS] = std::array::from_fn(|j| {
        robot.chains[j].ps + robot.chains[j].arm_direction(theta[j]) * robot.chains[j].l
    });
    let mut position = guess.position;
    let mut rotation: Matrix3<f64> = rotation_from_rpy(guess.rpy);
    let mut residual = f64::INFINITY;
    // Once within tolerance, one more Newton step is taken: convergence is quadratic, so
    // it costs one iteration and brings the pose to rounding level, which matters near
    // singularities where a small rod-length error is a large pose error.
    let mut converged: Option<ForwardSolution> = None;
    for iteration in 0..=options.max_iterations {
        let mut jx = Matrix6::zeros();
        let mut f = Vector6::zeros();
        residual = 0.0;
        for (j, chain) in robot.chains.iter().enumerate() {
            let b = rotation * chain.bp;
            let h = position + b - pa[j];
            f[j] = 0.5 * (h.norm_squared() - chain.h * chain.h);
            residual = f64::max(residual, (h.norm() - chain.h).abs());
            let m = b.cross(&h);
            jx.fixed_view_mut::<1, 3>(j, 0).copy_from(&h.transpose());
            jx.fixed_view_mut::<1, 3>(j, 3).copy_from(&m.transpose());
        }
        let pose = Pose::from_rotation(position, &rotation);
        if !residual.is_finite() {
            break;
        }
        if let Some(previous) = converged {
            let polished = ForwardSolution {
                pose,
                iterations: iteration,
                residual,
            };
            return Ok(if residual <= previous.residual {
                polished
            } else {
                previous
            });
        }
        if residual <= options.tolerance {
            converged = Some(ForwardSolution {
                pose,
                iterations: iteration,
                residual,
            });
        }
        if iteration == options.max_iterations {
            break;
        }
        let Some(step) = jx.lu().solve(&(-f)) else {
            return converged.ok_or(ForwardError::Singular { iteration, pose });
        };
        position += Vec3::new(step[0], step[1], step[2]);
        let omega = Vec3::new(step[3], step[4], step[5]);
        rotation = Rotation3::new(omega).matrix() * rotation;
    }
    if let Some(solution) = converged {
        return Ok(solution);
    }
    Err(ForwardError::NotConverged {
        iterations: options.max_iterations,
        residual,
        pose: Pose::from_rotation(position, &rotation),
    })
}
