//! Closed-form inverse kinematics, chain by chain (docs/model.md#inverse-kinematics).

use super::lanes::{Scalars, Vectors};
use super::pose::{Pose, rotation_from_rpy};
use crate::linalg::dispatch::{self, BatchKernel};
use crate::linalg::lane::Lane;
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use crate::units::{to_deg, to_mm};
use nalgebra::Matrix3;
use std::fmt;

/// The joint configuration of one pose, everything in the world frame (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Actuator angles θ_j (rad), in (−π, π].
    pub theta: [f64; CHAINS],
    /// Platform rotation R.
    pub rotation: Matrix3<f64>,
    /// b_j = R·bp_j: from Pc to Pi_j.
    pub b: [Vec3; CHAINS],
    /// Arm tips Pa_j.
    pub pa: [Vec3; CHAINS],
    /// Platform joints Pi_j.
    pub pi: [Vec3; CHAINS],
    /// l_j = Pa_j − Ps_j.
    pub l: [Vec3; CHAINS],
    /// h_j = Pi_j − Pa_j.
    pub h: [Vec3; CHAINS],
}

/// Why a pose cannot be taken. Chains are numbered 1..6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unreachable {
    /// |K| > ρ: the sphere of radius h about Pi (where the rod's far end can be) does not
    /// meet the circle of the arm tip; `excess` is the distance between the two (m): the
    /// nearest point of the circle is that much outside the sphere, or its farthest point
    /// that much inside it.
    NoSolution { chain: usize, excess: f64 },
    /// θ outside the chain's allowed range (rad).
    ActuatorLimit {
        chain: usize,
        theta: f64,
        min: f64,
        max: f64,
    },
    /// The rod leaves the cone of the joint at Pa (rad).
    ConeAtArm { chain: usize, angle: f64, max: f64 },
    /// The rod leaves the cone of the joint at Pi (rad).
    ConeAtPlatform { chain: usize, angle: f64, max: f64 },
    /// Two rod axes come closer than the rod diameter (m).
    RodInterference {
        chains: (usize, usize),
        distance: f64,
        diameter: f64,
    },
}

impl Unreachable {
    /// The short code written in the `status` column.
    pub fn status(&self) -> String {
        match *self {
            Unreachable::NoSolution { chain, .. } => format!("no_ik_chain{chain}"),
            Unreachable::ActuatorLimit { chain, .. } => format!("theta_limit_chain{chain}"),
            Unreachable::ConeAtArm { chain, .. } => format!("cone_pa_chain{chain}"),
            Unreachable::ConeAtPlatform { chain, .. } => format!("cone_pi_chain{chain}"),
            Unreachable::RodInterference { chains: (a, b), .. } => format!("rod_clash_{a}_{b}"),
        }
    }

    /// The chain that fails first (the lower one for an interference).
    pub fn chain(&self) -> usize {
        match *self {
            Unreachable::NoSolution { chain, .. }
            | Unreachable::ActuatorLimit { chain, .. }
            | Unreachable::ConeAtArm { chain, .. }
            | Unreachable::ConeAtPlatform { chain, .. } => chain,
            Unreachable::RodInterference { chains, .. } => chains.0,
        }
    }
}

impl fmt::Display for Unreachable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Unreachable::NoSolution { chain, excess } => write!(
                f,
                "chain {chain} cannot reach: the rod's sphere about Pi misses the arm's circle by {:.6} mm",
                to_mm(excess)
            ),
            Unreachable::ActuatorLimit {
                chain,
                theta,
                min,
                max,
            } => write!(
                f,
                "chain {chain}: actuator angle {:.4}° outside its range [{:.4}°, {:.4}°]",
                to_deg(theta),
                to_deg(min),
                to_deg(max)
            ),
            Unreachable::ConeAtArm { chain, angle, max } => write!(
                f,
                "chain {chain}: rod at {:.4}° from the joint axis at Pa, more than its cone of {:.4}°",
                to_deg(angle),
                to_deg(max)
            ),
            Unreachable::ConeAtPlatform { chain, angle, max } => write!(
                f,
                "chain {chain}: rod at {:.4}° from the joint axis at Pi, more than its cone of {:.4}°",
                to_deg(angle),
                to_deg(max)
            ),
            Unreachable::RodInterference {
                chains: (a, b),
                distance,
                diameter,
            } => write!(
                f,
                "rods {a} and {b} interfere: axes {:.4} mm apart, less than the rod diameter {:.4} mm",
                to_mm(distance),
                to_mm(diameter)
            ),
        }
    }
}

/// Inverse kinematics without the designer's limits: only whether each rod reaches.
pub fn solve_chains(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
) -> Result<IkSolution, Unreachable> {
    let zero = Vec3::zeros();
    let mut solution = IkSolution {
        theta: [0.0; CHAINS],
        rotation: Matrix3::zeros(),
        b: [zero; CHAINS],
        pa: [zero; CHAINS],
        pi: [zero; CHAINS],
        l: [zero; CHAINS],
        h: [zero; CHAINS],
    };
    solve_chains_into(robot, pose, mode, &mut solution)?;
    Ok(solution)
}

/// [`solve_chains`] writing into `solution`, for hot loops: an `IkSolution` is 800 bytes,
/// and moving it through `Result`s costs about a tenth of a pose's evaluation. On error
/// `solution` is left partly written.
#[inline]
pub fn solve_chains_into(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
    solution: &mut IkSolution,
) -> Result<(), Unreachable> {
    let rotation = rotation_from_rpy(pose.rpy);
    solve_chains_rotated(robot, pose.position, &rotation, mode, true, solution)
}

/// [`solve_chains_into`] at a platform rotation already computed (`rotation_from_rpy` of
/// the pose's angles, for a set of orientations visited at many positions), bitwise the
/// same; the six atan2 of θ only `with_theta` (an orientation reduction never reads θ, and
/// [`crate::kinematics::limits::check_limits`] only when the robot limits θ). Without
/// them `solution.theta` is left as it was.
#[inline]
pub fn solve_chains_rotated(
    robot: &Robot,
    position: Vec3,
    rotation: &Matrix3<f64>,
    mode: WorkingMode,
    with_theta: bool,
    solution: &mut IkSolution,
) -> Result<(), Unreachable> {
    dispatch::run(SolveChains {
        robot,
        position,
        rotation,
        mode,
        with_theta,
        solution,
    })
}

/// The work of [`solve_chains_rotated`].
struct SolveChains<'a> {
    robot: &'a Robot,
    position: Vec3,
    rotation: &'a Matrix3<f64>,
    mode: WorkingMode,
    with_theta: bool,
    solution: &'a mut IkSolution,
}

impl BatchKernel for SolveChains<'_> {
    type Output = Result<(), Unreachable>;

    #[inline(always)]
    fn run<P: Lane>(self) -> Result<(), Unreachable> {
        let SolveChains {
            robot,
            position,
            rotation,
            mode,
            with_theta,
            solution,
        } = self;
        solve_chains_in::<P>(robot, position, rotation, mode, with_theta, solution).map(|_| ())
    }
}

/// b, l and h of an [`IkSolution`] still in the lanes they were computed in, for a kernel
/// that goes on with the chains in lanes (Newton-Euler).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChainVectors<P> {
    pub b: Vectors<P>,
    pub l: Vectors<P>,
    pub h: Vectors<P>,
}

/// [`solve_chains_rotated`] inside a batch kernel of [`dispatch`], the six chains in the
/// lanes of its batch type `P`: the same bits on every path. Also returns b, l and h in
/// those lanes.
#[inline(always)]
pub(crate) fn solve_chains_in<P: Lane>(
    robot: &Robot,
    position: Vec3,
    rotation: &Matrix3<f64>,
    mode: WorkingMode,
    with_theta: bool,
    solution: &mut IkSolution,
) -> Result<ChainVectors<P>, Unreachable> {
    let sigma = mode.sigma();
    solution.rotation = *rotation;
    // The six chains side by side in the lanes of `P` ([`Vectors`], [`Scalars`]); each
    // formula is the one of a single chain, rounded as its scalar form is.
    let chains = &robot.chains;
    let bp = Vectors::<P>::from_fn(|j| chains[j].bp);
    let ps = Vectors::<P>::from_fn(|j| chains[j].ps);
    let (radial, tangent) = (
        Vectors::<P>::from_fn(|j| chains[j].r),
        Vectors::<P>::from_fn(|j| chains[j].er),
    );
    let arm = Scalars::<P>::from_fn(|j| chains[j].l);
    let rod = Scalars::<P>::from_fn(|j| chains[j].h);
    let b = bp.rotated(rotation);
    let pi = Vectors::splat(position) + b;
    let d = pi - ps;
    let (a_coef, b_coef) = (d.dot(&radial), d.dot(&tangent));
    let k = (d.norm_squared() + arm * arm - rod * rod) / (arm * 2.0);
    let (b_array, pi_array) = (b.to_array(), pi.to_array());
    solution.b = b_array;
    solution.pi = pi_array;
    // d·a(θ) = A cos θ + B sin θ = K. With cos φ = A/ρ, sin φ = B/ρ and
    // θ = φ − σ·acos(K/ρ), both cos θ and sin θ are rational in A, B, K and
    // S = sqrt(ρ² − K²): one sqrt and one atan2 per chain, no acos, no sin_cos.
    let rho2 = a_coef * a_coef + b_coef * b_coef;
    let gap = rho2 - k * k;
    // A chain's reachability depends on that chain alone: the first that fails is named.
    let gaps = gap.to_array();
    if let Some(j) = (0..CHAINS).find(|&j| gaps[j].is_nan() || gaps[j] < 0.0) {
        let chain = &chains[j];
        let excess = sphere_circle_distance(
            rho2.to_array()[j].sqrt(),
            (pi_array[j] - chain.ps).dot(&chain.e),
            chain.l,
            chain.h,
        );
        return Err(Unreachable::NoSolution {
            chain: j + 1,
            excess,
        });
    }
    let root = gap.sqrt();
    let cos_theta = (a_coef * k + Scalars::splat(sigma) * b_coef * root) / rho2;
    let sin_theta = (b_coef * k - Scalars::splat(sigma) * a_coef * root) / rho2;
    if with_theta {
        solution.theta = sin_theta.atan2(cos_theta).to_array();
    }
    let l = (radial * cos_theta + tangent * sin_theta) * arm;
    let pa = ps + l;
    let h = pi - pa;
    (solution.l, solution.pa, solution.h) = (l.to_array(), pa.to_array(), h.to_array());
    Ok(ChainVectors { b, l, h })
}

/// The distance between the sphere of radius `h` about Pi and the arm tip's circle of
/// radius `l` about Ps, with Pi at `radial` from the circle's axis and `axial` along it:
/// Pi is sqrt((radial ∓ l)² + axial²) from the circle's nearest and farthest points.
/// Infinite when the pose is not finite.
fn sphere_circle_distance(radial: f64, axial: f64, l: f64, h: f64) -> f64 {
    if !(radial.is_finite() && axial.is_finite()) {
        return f64::INFINITY;
    }
    let nearest = (radial - l).hypot(axial);
    let farthest = (radial + l).hypot(axial);
    f64::max(nearest - h, h - farthest).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::trig::atan2;
    use crate::robot::presets::preset;

    /// The chain-by-chain solve the staged one replaced.
    fn reference(robot: &Robot, pose: &Pose, mode: WorkingMode) -> Result<IkSolution, Unreachable> {
        let rotation = rotation_from_rpy(pose.rpy);
        let sigma = mode.sigma();
        let zero = Vec3::zeros();
        let mut s = IkSolution {
            theta: [0.0; CHAINS],
            rotation,
            b: [zero; CHAINS],
            pa: [zero; CHAINS],
            pi: [zero; CHAINS],
            l: [zero; CHAINS],
            h: [zero; CHAINS],
        };
        for (j, chain) in robot.chains.iter().enumerate() {
            let b = rotation * chain.bp;
            let pi = pose.position + b;
            let d = pi - chain.ps;
            let (a_coef, b_coef) = (d.dot(&chain.r), d.dot(&chain.er));
            let k = (d.norm_squared() + chain.l * chain.l - chain.h * chain.h) / (2.0 * chain.l);
            let rho2 = a_coef * a_coef + b_coef * b_coef;
            let gap = rho2 - k * k;
            if gap.is_nan() || gap < 0.0 {
                let excess = sphere_circle_distance(rho2.sqrt(), d.dot(&chain.e), chain.l, chain.h);
                return Err(Unreachable::NoSolution {
                    chain: j + 1,
                    excess,
                });
            }
            let root = gap.sqrt();
            let cos_theta = (a_coef * k + sigma * b_coef * root) / rho2;
            let sin_theta = (b_coef * k - sigma * a_coef * root) / rho2;
            let l = (chain.r * cos_theta + chain.er * sin_theta) * chain.l;
            s.theta[j] = atan2(sin_theta, cos_theta);
            (s.b[j], s.pi[j], s.l[j], s.pa[j]) = (b, pi, l, chain.ps + l);
            s.h[j] = pi - s.pa[j];
        }
        Ok(s)
    }

    #[test]
    fn staged_solve_is_bitwise_the_chain_by_chain_one() {
        let robot = preset("paper").unwrap();
        let (mut reached, mut missed) = (0, 0);
        for mode in [WorkingMode::ElbowOut, WorkingMode::ElbowIn] {
            for k in 0..3000u64 {
                let f = |m: u64, span: f64| ((k * m) % 991) as f64 / 991.0 * 2.0 * span - span;
                let pose = Pose::from_mm_deg([
                    f(7919, 400.0),
                    f(104729, 400.0),
                    -450.0 + f(1299709, 300.0),
                    f(15485863, 40.0),
                    f(32452843, 40.0),
                    f(49979687, 40.0),
                ]);
                match (
                    solve_chains(&robot, &pose, mode),
                    reference(&robot, &pose, mode),
                ) {
                    (Ok(got), Ok(want)) => {
                        reached += 1;
                        assert_eq!(format!("{got:?}"), format!("{want:?}"));
                    }
                    (Err(got), Err(want)) => {
                        missed += 1;
                        assert_eq!(format!("{got:?}"), format!("{want:?}"));
                    }
                    (got, want) => panic!("{got:?} vs {want:?}"),
                }
            }
        }
        assert!(
            reached > 1000 && missed > 1000,
            "{reached} reached, {missed} missed"
        );
    }
}
