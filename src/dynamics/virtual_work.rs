//! Inverse dynamics by virtual work: Jᵀτ = Σ_b J_bᵀ W_b − W_ext, so
//! τ = J⁻ᵀ(Σ_b J_bᵀ W_b − W_ext).
//!
//! Each body b (platform, payload, six arms, six rods, six rotors) gets its own 6×6
//! Jacobian J_b, mapping the platform twist ẋ to the body's twist [v_G; ω_b] (world axes,
//! v of its centre of mass), and its wrench W_b = [m(a_G − g); I_G ω̇_b + ω_b × I_G ω_b]
//! (force, moment about G). The actuator rates come from q̇ = Jẋ and the accelerations
//! from the derivative of the velocity equation, Jx ẍ + J̇x ẋ = Jq q̈ + J̇q q̇, not from the
//! Newton-Euler module: the two share only the inverse kinematics and J.

use super::{DynamicsError, SINGULAR, Twist};
use crate::kinematics::jacobian::jacobians;
use crate::kinematics::{Pose, solve_chains};
use crate::robot::mass::{MassModel, RigidMass};
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use nalgebra::{Matrix3, Matrix3x6, Matrix6, RowVector6, Vector6};

/// The skew matrix [v]×, with [v]× u = v × u.
fn skew(v: &Vec3) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A body's Jacobian from its two 3×6 halves (v_G and ω rows).
fn stack(top: &Matrix3x6<f64>, bottom: &Matrix3x6<f64>) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    j.fixed_view_mut::<3, 6>(0, 0).copy_from(top);
    j.fixed_view_mut::<3, 6>(3, 0).copy_from(bottom);
    j
}

fn wrench(force: Vec3, moment: Vec3) -> Vector6<f64> {
    Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
}

/// The six actuator torques τ (N·m, joint side of the gear, rotor inertia included) by
/// virtual work, for the same inputs as [`super::newton_euler`].
pub fn virtual_work(
    robot: &Robot,
    mass: &MassModel,
    pose: &Pose,
    mode: WorkingMode,
    twist: &Twist,
    rate: &Twist,
) -> Result<[f64; CHAINS], DynamicsError> {
    let ik = solve_chains(robot, pose, mode)?;
    let jac = jacobians(robot, &ik);
    for (j, chain) in robot.chains.iter().enumerate() {
        if jac.jq[j].abs() <= SINGULAR * chain.l * chain.h {
            return Err(DynamicsError::SerialSingularity { chain: j + 1 });
        }
    }
    let jm = jac.j();
    let g = mass.gravity;
    let v = Vec3::new(twist[0], twist[1], twist[2]);
    let w = Vec3::new(twist[3], twist[4], twist[5]);
    let alpha = Vec3::new(rate[3], rate[4], rate[5]);
    let qd = jm * twist;

    // q̈ from Jx ẍ + J̇x ẋ = Jq q̈ + J̇q q̇, row by row.
    let mut qdd = [0.0; CHAINS];
    for j in 0..CHAINS {
        let (b, l, h) = (ik.b[j], ik.l[j], ik.h[j]);
        let e = robot.chains[j].e;
        let b_dot = w.cross(&b);
        let l_dot = e.cross(&l) * qd[j];
        let h_dot = v + b_dot - l_dot;
        let jx_dot_xd = h_dot.dot(&v) + (b_dot.cross(&h) + b.cross(&h_dot)).dot(&w);
        let jq_dot = e.dot(&(l_dot.cross(&h) + l.cross(&h_dot)));
        let jx_xdd = jac.jx.row(j).dot(&rate.transpose());
        qdd[j] = (jx_xdd + jx_dot_xd - jq_dot * qd[j]) / jac.jq[j];
    }

    let mut sum = Vector6::zeros();
    let rot = ik.rotation;
    // Platform and payload: v_G = v + ω × r = v − [r]× ω.
    let carried: [Option<&RigidMass>; 2] = [Some(&mass.platform), mass.payload.as_ref()];
    for body in carried.into_iter().flatten() {
        let r = rot * body.com;
        let mut top = Matrix3x6::zeros();
        top.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        top.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&r)));
        let mut bottom = Matrix3x6::zeros();
        bottom
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        let a_g = Vec3::new(rate[0], rate[1], rate[2]) + alpha.cross(&r) + w.cross(&w.cross(&r));
        let inertia = rot * body.inertia * rot.transpose();
        let wb = wrench(
            (a_g - g) * body.mass,
            inertia * alpha + w.cross(&(inertia * w)),
        );
        sum += stack(&top, &bottom).transpose() * wb;
    }

    for j in 0..CHAINS {
        let chain = &robot.chains[j];
        let (arm, rod) = (&mass.arms[j], &mass.rods[j]);
        let (b, l, h) = (ik.b[j], ik.l[j], ik.h[j]);
        let e = chain.e;
        let row: RowVector6<f64> = jm.row(j).into_owned();
        // Arm: ω = e q̇, v_G = (e × r_G) q̇, r_G = c_ml l/|l|.
        let rl = l * (arm.c_ml / l.norm());
        let erl = e.cross(&rl);
        let j_arm = stack(&(erl * row), &(e * row));
        let a_g_arm = erl * qdd[j] - rl * (qd[j] * qd[j]);
        let w_arm = wrench((a_g_arm - g) * arm.mass, e * (arm.inertia * qdd[j]));
        sum += j_arm.transpose() * w_arm;
        // Rotor: ω = N e q̇, fixed centre.
        let n = arm.gear_ratio;
        let j_rotor = stack(&Matrix3x6::zeros(), &(e * (n * row)));
        let w_rotor = wrench(Vec3::zeros(), e * (arm.rotor_inertia * n * qdd[j]));
        sum += j_rotor.transpose() * w_rotor;
        // Rod: v_Pi = v − [b]× ω, v_Pa = (e × l) q̇, ω_rod = h × (v_Pi − v_Pa)/|h|²,
        // v_G = v_Pa + (c_mh/|h|)(v_Pi − v_Pa).
        let mut pi_map = Matrix3x6::zeros();
        pi_map
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        pi_map.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&b)));
        let el = e.cross(&l);
        let pa_map = el * row;
        let rel = pi_map - pa_map;
        let h2 = h.norm_squared();
        let k = rod.c_mh / h2.sqrt();
        let j_rod = stack(&(pa_map + rel * k), &(skew(&h) * rel / h2));
        // Accelerations: a_Pi and a_Pa, then linear in between; ω̇_rod = h × (a_Pi − a_Pa)/|h|².
        let a_pi = Vec3::new(rate[0], rate[1], rate[2]) + alpha.cross(&b) + w.cross(&w.cross(&b));
        let a_pa = el * qdd[j] - l * (qd[j] * qd[j]);
        let a_g_rod = a_pa * (1.0 - k) + a_pi * k;
        let alpha_rod = h.cross(&(a_pi - a_pa)) / h2;
        let w_rod = wrench((a_g_rod - g) * rod.mass, alpha_rod * rod.inertia);
        sum += j_rod.transpose() * w_rod;
    }

    let rhs = sum - mass.external_wrench;
    let tau = jm
        .transpose()
        .lu()
        .solve(&rhs)
        .ok_or(DynamicsError::ParallelSingularity)?;
    Ok(std::array::from_fn(|j| tau[j]))
}
