//! Forward kinematics: the pose from six actuator angles, by Newton iteration on the
//! 6-D pose. The step solves Jx·δx = −f with f_j = (|h_j|² − h_j²)/2, whose derivative
//! along a twist δx = [δp; δω] is exactly row j of Jx (docs/model.md#jacobians).
//!
//! Newton goes to whichever solution's basin the guess lies in, and from far away that
//! may be another assembly mode, across a type II singularity (det Jx = 0) from the
//! guess. [`forward_kinematics_from`] follows the solution instead from a closed
//! configuration (the home pose and its angles) along the straight line in actuator
//! angles, keeping the sign of det Jx, and [`TypeIiSide`] says where the answer lies
//! seen from the guess.

use super::inverse::solve_chains;
use super::pose::{Pose, rotation_from_rpy};
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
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
    /// det Jx at the solution (m^9): its sign tells the assembly mode's side of the
    /// type II singularity.
    pub det_jx: f64,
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
    newton(robot, &arm_tips(robot, theta), guess, options)
}

/// The arm tips Pa_j at the actuator angles `theta`.
fn arm_tips(robot: &Robot, theta: &[f64; CHAINS]) -> [Vec3; CHAINS] {
    std::array::from_fn(|j| {
        robot.chains[j].ps + robot.chains[j].arm_direction(theta[j]) * robot.chains[j].l
    })
}

/// A closed configuration to start from: a pose and the actuator angles at which its
/// rods close (the home pose and its inverse kinematics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    pub pose: Pose,
    pub theta: [f64; CHAINS],
}

/// Smallest fraction of the way in actuator angles a continuation step may shrink to
/// before the continuation gives up.
const SMALLEST_STEP: f64 = 1.0 / 4096.0;

/// Newton iterations allowed to one continuation step.
const STEP_ITERATIONS: usize = 10;

/// Forward kinematics by continuation from the closed configurations `starts`, nearest
/// (in actuator angles) first: the actuator angles move along the straight line from
/// the start's to `theta` (each difference taken within ±180°), each step a Newton solve
/// from the last pose; a step that does not converge or changes the sign of det Jx is
/// halved. The answer is then a solution on the starts' side of det Jx = 0, reached
/// without crossing it. When no start's line keeps the sign (the angles have no pose on
/// that side near those lines), plain Newton from the first start's pose is the answer,
/// which [`TypeIiSide`] then reports. `starts` must not be empty.
pub fn forward_kinematics_from(
    robot: &Robot,
    theta: &[f64; CHAINS],
    starts: &[Start],
    options: &ForwardOptions,
) -> Result<ForwardSolution, ForwardError> {
    let mut order: Vec<(f64, &Start)> = starts
        .iter()
        .map(|s| {
            let d = angle_steps(&s.theta, theta);
            (d.iter().map(|x| x * x).sum::<f64>(), s)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, start) in &order {
        if let Some(solution) = follow(robot, theta, start, options) {
            return Ok(solution);
        }
    }
    newton(robot, &arm_tips(robot, theta), &starts[0].pose, options)
}

/// `to − from` angle by angle, each within ±180°.
fn angle_steps(from: &[f64; CHAINS], to: &[f64; CHAINS]) -> [f64; CHAINS] {
    use std::f64::consts::{PI, TAU};
    std::array::from_fn(|j| (to[j] - from[j] + PI).rem_euclid(TAU) - PI)
}

/// The continuation from one start, or `None` when it cannot keep the sign of det Jx.
fn follow(
    robot: &Robot,
    theta: &[f64; CHAINS],
    start: &Start,
    options: &ForwardOptions,
) -> Option<ForwardSolution> {
    let start_det = det_jx(robot, &start.pose, &arm_tips(robot, &start.theta));
    if start_det == 0.0 || !start_det.is_finite() {
        return None;
    }
    let delta = angle_steps(&start.theta, theta);
    let at = |t: f64| -> [f64; CHAINS] { std::array::from_fn(|j| start.theta[j] + t * delta[j]) };
    let mut pose = start.pose;
    let (mut t, mut step) = (0.0f64, 0.125f64);
    let mut iterations = 0;
    // From the last solution a short step converges in a few iterations; more means
    // Newton wandered off, possibly to another solution of the same sign.
    let step_options = ForwardOptions {
        max_iterations: options.max_iterations.min(STEP_ITERATIONS),
        ..*options
    };
    while step >= SMALLEST_STEP {
        let next = (t + step).min(1.0);
        let target = if next >= 1.0 { *theta } else { at(next) };
        match newton(robot, &arm_tips(robot, &target), &pose, &step_options) {
            Ok(s) if s.det_jx.signum() == start_det.signum() => {
                iterations += s.iterations;
                pose = s.pose;
                t = next;
                if t >= 1.0 {
                    return Some(ForwardSolution { iterations, ..s });
                }
                step = (2.0 * step).min(0.25);
            }
            _ => step /= 2.0,
        }
    }
    None
}

/// det Jx of the pose with the arm tips at `pa` (rows [h_jᵀ, (b_j × h_j)ᵀ], h_j = Pi_j − Pa_j).
fn det_jx(robot: &Robot, pose: &Pose, pa: &[Vec3; CHAINS]) -> f64 {
    let rotation = rotation_from_rpy(pose.rpy);
    let mut jx = Matrix6::zeros();
    for (j, chain) in robot.chains.iter().enumerate() {
        let b = rotation * chain.bp;
        let h = pose.position + b - pa[j];
        jx.fixed_view_mut::<1, 3>(j, 0).copy_from(&h.transpose());
        jx.fixed_view_mut::<1, 3>(j, 3)
            .copy_from(&b.cross(&h).transpose());
    }
    jx.determinant()
}

/// Where a forward-kinematics answer lies seen from its guess: the sign of det Jx at
/// both, and the first sign change of det Jx on the straight path between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TypeIiSide {
    /// det Jx at the guess (m^9), with the rods at the guess's own inverse kinematics in
    /// the working mode, or, when the guess has none, with the arm tips of the angles solved for.
    pub guess_det_jx: f64,
    /// det Jx at the answer (m^9).
    pub answer_det_jx: f64,
    /// The fraction of the way from the guess to the answer (position straight, rotation
    /// about one axis, inverse kinematics in the working mode) where det Jx first changes
    /// sign, if it does.
    pub crossing: Option<f64>,
}

/// Samples of the straight path looked at for a sign change of det Jx.
const PATH_SAMPLES: usize = 200;

impl TypeIiSide {
    /// The side of `answer`, solved at `theta`, seen from `guess`, in `mode`.
    pub fn of(
        robot: &Robot,
        mode: WorkingMode,
        guess: &Pose,
        theta: &[f64; CHAINS],
        answer: &ForwardSolution,
    ) -> TypeIiSide {
        let closed_det = |pose: &Pose| {
            solve_chains(robot, pose, mode)
                .ok()
                .map(|ik| det_jx(robot, pose, &ik.pa))
        };
        let guess_det_jx =
            closed_det(guess).unwrap_or_else(|| det_jx(robot, guess, &arm_tips(robot, theta)));
        let (from, to) = (
            rotation_from_rpy(guess.rpy),
            rotation_from_rpy(answer.pose.rpy),
        );
        let turn = Rotation3::from_matrix_unchecked(to * from.transpose()).scaled_axis();
        let crossing = (1..=PATH_SAMPLES).find_map(|k| {
            let s = k as f64 / PATH_SAMPLES as f64;
            let position = guess.position + (answer.pose.position - guess.position) * s;
            let rotation = Rotation3::new(turn * s).matrix() * from;
            let det = if k == PATH_SAMPLES {
                Some(answer.det_jx)
            } else {
                closed_det(&Pose::from_rotation(position, &rotation))
            };
            det.filter(|d| d.signum() != guess_det_jx.signum())
                .map(|_| s)
        });
        TypeIiSide {
            guess_det_jx,
            answer_det_jx: answer.det_jx,
            crossing,
        }
    }

    /// The answer's det Jx has the other sign than the guess's: another assembly mode.
    pub fn across(&self) -> bool {
        self.guess_det_jx.signum() != self.answer_det_jx.signum()
    }

    /// What to tell the user, if anything: a warning when the answer is across det Jx = 0
    /// from the guess, a note when the signs agree but the straight path crosses it.
    pub fn message(&self) -> Option<String> {
        let signs = format!(
            "det_jx {:+.3e} at the guess, {:+.3e} at the answer",
            self.guess_det_jx, self.answer_det_jx
        );
        if self.across() {
            Some(format!(
                "warning: the answer lies across a type II singularity (det_jx = 0) from the guess \
                 ({signs}): another assembly mode; give a --guess on the side you want"
            ))
        } else {
            self.crossing.map(|s| {
                format!(
                    "note: the straight path from the guess to the answer crosses det_jx = 0 \
                     (first at {:.0} % of the way) although both have the same sign ({signs}): \
                     the answer may be another assembly mode",
                    100.0 * s
                )
            })
        }
    }
}

/// Newton's iteration for the pose whose rods close on the arm tips `pa`.
fn newton(
    robot: &Robot,
    pa: &[Vec3; CHAINS],
    guess: &Pose,
    options: &ForwardOptions,
) -> Result<ForwardSolution, ForwardError> {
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
        let det_jx = jx.determinant();
        if !residual.is_finite() {
            break;
        }
        if let Some(previous) = converged {
            let polished = ForwardSolution {
                pose,
                iterations: iteration,
                residual,
                det_jx,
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
                det_jx,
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
