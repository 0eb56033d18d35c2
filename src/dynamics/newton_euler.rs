//! Newton-Euler inverse dynamics, following the paper's roadmap (§4.1):
//! 1. velocities and accelerations of Pi, Pa and every centre of mass (no rod spin);
//! 2. (with 3.) each rod's Euler equation about Pa gives the part of f_b perpendicular to
//!    the rod;
//! 4. the platform's six Newton-Euler equations give the six axial parts; each rod's
//!    Newton equation then gives f_c;
//! 5. each arm's Newton equation gives f_a, its Euler equation about Ps the bearing moment
//!    m_a (⊥ e) and the actuator torque τ (about e).

use super::lanes::{Scalars, Vectors};
use super::{DynamicsError, SINGULAR, Twist};
use crate::kinematics::Pose;
use crate::kinematics::inverse::{IkSolution, solve_chains_into};
use crate::robot::mass::MassModel;
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use nalgebra::Matrix3;

/// One chain's kinematics and forces (SI, world frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChainDynamics {
    /// Actuator angle θ (rad), its rate θ̇ (rad/s) and acceleration θ̈ (rad/s²).
    pub theta: f64,
    pub theta_dot: f64,
    pub theta_ddot: f64,
    /// Velocity and acceleration of the platform joint Pi.
    pub v_pi: Vec3,
    pub a_pi: Vec3,
    /// Velocity and acceleration of the arm tip Pa.
    pub v_pa: Vec3,
    pub a_pa: Vec3,
    /// The rod's angular velocity and acceleration (both ⊥ the rod: no spin).
    pub omega_rod: Vec3,
    pub alpha_rod: Vec3,
    /// Velocity and acceleration of the arm's centre of mass (Ps + c_ml·l/|l|).
    pub v_g_arm: Vec3,
    pub a_g_arm: Vec3,
    /// Velocity and acceleration of the rod's centre of mass (Pa + c_mh·h/|h|).
    pub v_g_rod: Vec3,
    pub a_g_rod: Vec3,
    /// Force of the rod on the platform at Pi (N).
    pub f_b: Vec3,
    /// Force of the arm on the rod at Pa (N).
    pub f_c: Vec3,
    /// Force of the ground on the arm at Ps (N).
    pub f_a: Vec3,
    /// Bearing moment of the ground on the arm at Ps, perpendicular to e (N·m).
    pub m_a: Vec3,
    /// Actuator torque about e on the joint side of the gear, rotor inertia included (N·m).
    pub tau: f64,
    /// The same torque at the motor shaft, τ / N (N·m).
    pub tau_motor: f64,
}

/// Every quantity of one state (SI, world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    pub chains: [ChainDynamics; CHAINS],
    /// Velocity and acceleration of the platform's centre of mass Gp (without payload).
    pub v_gp: Vec3,
    pub a_gp: Vec3,
}

impl Dynamics {
    /// The six torques τ_j (N·m).
    pub fn tau(&self) -> [f64; CHAINS] {
        self.chains.map(|c| c.tau)
    }
}

/// Scratch and result of [`newton_euler_in`], reused from sample to sample (Pinocchio's
/// `Data`): the inverse kinematics and every quantity of the last state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsData {
    pub ik: IkSolution,
    pub dynamics: Dynamics,
}

impl Default for DynamicsData {
    fn default() -> Self {
        let zero = Vec3::zeros();
        DynamicsData {
            ik: IkSolution {
                theta: [0.0; CHAINS],
                rotation: Matrix3::zeros(),
                b: [zero; CHAINS],
                pa: [zero; CHAINS],
                pi: [zero; CHAINS],
                l: [zero; CHAINS],
                h: [zero; CHAINS],
            },
            dynamics: Dynamics {
                chains: [ChainDynamics::default(); CHAINS],
                v_gp: zero,
                a_gp: zero,
            },
        }
    }
}

/// Newton-Euler inverse dynamics of `robot` with mass model `mass` at `pose` (in `mode`),
/// twist `twist` = [v_Pc; ω] and twist rate `rate` = [v̇_Pc; ω̇], world axes, SI.
pub fn newton_euler(
    robot: &Robot,
    mass: &MassModel,
    pose: &Pose,
    mode: WorkingMode,
    twist: &Twist,
    rate: &Twist,
) -> Result<Dynamics, DynamicsError> {
    let mut data = DynamicsData::default();
    newton_euler_in(robot, mass, pose, mode, twist, rate, &mut data)?;
    Ok(data.dynamics)
}

/// [`newton_euler`] writing into `data`, for hot loops: a [`Dynamics`] is 2.3 kB, and
/// moving it through `Result`s costs a good part of a sample. On error `data` is left
/// partly written.
#[inline]
pub fn newton_euler_in(
    robot: &Robot,
    mass: &MassModel,
    pose: &Pose,
    mode: WorkingMode,
    twist: &Twist,
    rate: &Twist,
    data: &mut DynamicsData,
) -> Result<(), DynamicsError> {
    solve_chains_into(robot, pose, mode, &mut data.ik)?;
    newton_euler_at(robot, mass, &data.ik, twist, rate, &mut data.dynamics)
}

/// [`newton_euler`] at a pose already solved, into `result`.
pub fn newton_euler_at(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    twist: &Twist,
    rate: &Twist,
    result: &mut Dynamics,
) -> Result<(), DynamicsError> {
    let v = Vec3::new(twist[0], twist[1], twist[2]);
    let w = Vec3::new(twist[3], twist[4], twist[5]);
    let a = Vec3::new(rate[0], rate[1], rate[2]);
    let alpha = Vec3::new(rate[3], rate[4], rate[5]);
    let out = &mut result.chains;
    newton_euler_lanes(robot, mass, ik, v, w, &[(a, alpha)], |_, s| {
        let (theta_dot, theta_ddot) = (s.theta_dot.to_array(), s.theta_ddot.to_array());
        let (v_pi, a_pi, v_pa, a_pa) = (
            s.v_pi.to_array(),
            s.a_pi.to_array(),
            s.v_pa.to_array(),
            s.a_pa.to_array(),
        );
        let (omega_rod, alpha_rod) = (s.omega_rod.to_array(), s.alpha_rod.to_array());
        let (v_g_rod, a_g_rod) = (s.v_g_rod.to_array(), s.a_g_rod.to_array());
        let (v_g_arm, a_g_arm) = (s.v_g_arm.to_array(), s.a_g_arm.to_array());
        let [f_b, f_c, f_a, m_a] = [s.f_b, s.f_c, s.f_a, s.m_a].map(Vectors::to_array);
        let (tau, tau_motor) = (s.tau.to_array(), s.tau_motor.to_array());
        for j in 0..CHAINS {
            let c = &mut out[j];
            c.theta = ik.theta[j];
            (c.theta_dot, c.theta_ddot) = (theta_dot[j], theta_ddot[j]);
            (c.v_pi, c.a_pi, c.v_pa, c.a_pa) = (v_pi[j], a_pi[j], v_pa[j], a_pa[j]);
            (c.omega_rod, c.alpha_rod) = (omega_rod[j], alpha_rod[j]);
            (c.v_g_rod, c.a_g_rod) = (v_g_rod[j], a_g_rod[j]);
            (c.v_g_arm, c.a_g_arm) = (v_g_arm[j], a_g_arm[j]);
            (c.f_b, c.f_c, c.f_a, c.m_a) = (f_b[j], f_c[j], f_a[j], m_a[j]);
            (c.tau, c.tau_motor) = (tau[j], tau_motor[j]);
        }
    })?;
    let rot = ik.rotation;
    let gp_own = rot * mass.platform.com;
    let w_own = w.cross(&gp_own);
    result.v_gp = v + w_own;
    result.a_gp = a + alpha.cross(&gp_own) + w.cross(&w_own);
    Ok(())
}

/// The torques τ (N·m) of [`newton_euler_at`] with the platform at rest (zero twist) at
/// each twist rate `rates[k]` = [v̇_Pc; ω̇], each bitwise what [`newton_euler_at`] gives:
/// what does not depend on the rate (the chains' geometry, the singularity tests, the
/// factors of the platform's 6×6 system) is computed once, and nothing but τ is kept.
pub fn torques_at_rest<const N: usize>(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    rates: &[Twist; N],
) -> Result<[[f64; CHAINS]; N], DynamicsError> {
    let zero = Vec3::zeros();
    let rates = rates.map(|r| (Vec3::new(r[0], r[1], r[2]), Vec3::new(r[3], r[4], r[5])));
    let mut tau = [[0.0; CHAINS]; N];
    newton_euler_lanes(robot, mass, ik, zero, zero, &rates, |k, s| {
        tau[k] = s.tau.to_array()
    })?;
    Ok(tau)
}

/// Every per-chain quantity of one state, chains in lanes (the fields of [`ChainDynamics`]
/// but θ).
struct StateLanes {
    theta_dot: Scalars,
    theta_ddot: Scalars,
    v_pi: Vectors,
    a_pi: Vectors,
    v_pa: Vectors,
    a_pa: Vectors,
    omega_rod: Vectors,
    alpha_rod: Vectors,
    v_g_rod: Vectors,
    a_g_rod: Vectors,
    v_g_arm: Vectors,
    a_g_arm: Vectors,
    f_b: Vectors,
    f_c: Vectors,
    f_a: Vectors,
    m_a: Vectors,
    tau: Scalars,
    tau_motor: Scalars,
}

/// Newton-Euler at the pose solved in `ik` and twist [`v`; `w`], at each twist rate
/// `rates[k]` = (v̇_Pc, ω̇): `each(k, state)`. What does not depend on the rate is computed
/// once; each rate's values are the bits of the one-pass formulas (every term computed as
/// they write it, in their order; only its evaluation is shared). Inlined, so that a
/// caller reading only some fields (τ) leaves the rest uncomputed.
#[inline(always)]
fn newton_euler_lanes<const N: usize>(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    v: Vec3,
    w: Vec3,
    rates: &[(Vec3, Vec3); N],
    mut each: impl FnMut(usize, &StateLanes),
) -> Result<(), DynamicsError> {
    let g = mass.gravity;
    // The chains run side by side in SIMD lanes ([`Vectors`], [`Scalars`]); each formula
    // is the one of a single chain.
    let e = Vectors::from_fn(|j| robot.chains[j].e);
    let arm_length = Scalars::from_fn(|j| robot.chains[j].l);
    let rod_length = Scalars::from_fn(|j| robot.chains[j].h);
    let rod_mass = Scalars::from_fn(|j| mass.rods[j].mass);
    let rod_c_mh = Scalars::from_fn(|j| mass.rods[j].c_mh);
    let rod_inertia = Scalars::from_fn(|j| mass.rods[j].inertia);
    let arm_c_ml = Scalars::from_fn(|j| mass.arms[j].c_ml);
    let (b, l, h) = (
        Vectors::from_fn(|j| ik.b[j]),
        Vectors::from_fn(|j| ik.l[j]),
        Vectors::from_fn(|j| ik.h[j]),
    );
    let (v_all, w_all, g_all) = (Vectors::splat(v), Vectors::splat(w), Vectors::splat(g));

    // Steps 1-3, the velocities and every rate-free term.
    let wb = w_all.cross(&b);
    let v_pi = v_all + wb;
    let w_wb = w_all.cross(&wb);
    // Pa turns about e: v_Pa = θ̇ e × l. The rod keeps its length: h·(v_Pi − v_Pa) = 0.
    let el = e.cross(&l);
    let jq = h.dot(&el);
    let limit = Scalars::splat(SINGULAR) * arm_length * rod_length;
    let (jq_chains, limit) = (jq.to_array(), limit.to_array());
    if let Some(j) = (0..CHAINS).find(|&j| jq_chains[j].abs() <= limit[j]) {
        return Err(DynamicsError::SerialSingularity { chain: j + 1 });
    }
    let theta_dot = h.dot(&v_pi) / jq;
    let v_pa = el * theta_dot;
    let dv = v_pi - v_pa;
    // d²|h|²/dt² = 0: h·(a_Pi − a_Pa) + |v_Pi − v_Pa|² = 0, a_Pa = θ̈ e×l − θ̇² l.
    let td2 = theta_dot * theta_dot;
    let (td2_hl, dv2, l_td2) = (td2 * h.dot(&l), dv.norm_squared(), l * td2);
    let h2 = h.norm_squared();
    let inv_h2 = h2.recip();
    let omega_rod = h.cross(&dv) * inv_h2;
    let h_unit = h / h2.sqrt();
    let rg = h_unit * rod_c_mh;
    let wr = omega_rod.cross(&rg);
    let v_g_rod = v_pa + wr;
    let w_wr = omega_rod.cross(&wr);
    // The arm's centre of mass.
    let rl = l / arm_length * arm_c_ml;
    let erl = e.cross(&rl);
    let v_g_arm = erl * theta_dot;
    let rl_td2 = rl * td2;

    // Step 4's matrix: Σ f_b = force, Σ b × f_b = moment; f_b = s ĥ + f_b⊥. The platform
    // (with its payload) about Pc, world axes.
    let body = mass.carried();
    let rot = ik.rotation;
    let gp = rot * body.com;
    let inertia = rot * body.inertia * rot.transpose();
    let wgp = w.cross(&gp);
    let w_wgp = w.cross(&wgp);
    let w_iw = w.cross(&(inertia * w));
    let external_force = mass.external_wrench.fixed_rows::<3>(0);
    let external_moment = mass.external_wrench.fixed_rows::<3>(3);
    let gp_external = gp.cross(&external_force);
    let h_unit_c = h_unit.to_array();
    let mut m = [[0.0; 6]; 6];
    for j in 0..CHAINS {
        let unit = h_unit_c[j];
        let bh = ik.b[j].cross(&unit);
        for k in 0..3 {
            m[k][j] = unit[k];
            m[k + 3][j] = bh[k];
        }
    }
    let lu = Lu6::factor(m).ok_or(DynamicsError::ParallelSingularity)?;

    // Step 5's constants.
    let arm_mass = Scalars::from_fn(|j| mass.arms[j].mass);
    let arm_inertia = Scalars::from_fn(|j| mass.arms[j].inertia);
    let gear = Scalars::from_fn(|j| mass.arms[j].gear_ratio);
    let rotor = Scalars::from_fn(|j| mass.arms[j].rotor_inertia);
    let gear2_rotor = gear * gear * rotor;
    let rl_arm = l * (arm_c_ml / arm_length);

    for (k, &(a, alpha)) in rates.iter().enumerate() {
        let (a_all, alpha_all) = (Vectors::splat(a), Vectors::splat(alpha));
        // Steps 1-3, the accelerations.
        let a_pi = a_all + alpha_all.cross(&b) + w_wb;
        let theta_ddot = (h.dot(&a_pi) + td2_hl + dv2) / jq;
        let a_pa = el * theta_ddot - l_td2;
        let da = a_pi - a_pa;
        let alpha_rod = h.cross(&da) * inv_h2;
        let a_g_rod = a_pa + alpha_rod.cross(&rg) + w_wr;
        // Rod, Euler about Pa: h × (−f_b) + r_G × m g = I α_rod + r_G × m a_G
        // (ω × Iω = 0 for a slender rod turning about a transverse axis). The rods'
        // perpendicular forces on the platform follow.
        let moment = rg.cross(&((g_all - a_g_rod) * rod_mass)) - alpha_rod * rod_inertia;
        let fb_perp = moment.cross(&h) * inv_h2;
        let a_g_arm = erl * theta_ddot - rl_td2;

        // Step 4: the platform's Newton-Euler equations give the rods' axial forces s.
        let a_g = a + alpha.cross(&gp) + w_wgp;
        let force = (a_g - g) * body.mass - external_force;
        let moment = inertia * alpha + w_iw + gp.cross(&force) - external_moment + gp_external;
        let (mut rf, mut rm) = (force, moment);
        let fb_perp_c = fb_perp.to_array();
        for j in 0..CHAINS {
            let perp = fb_perp_c[j];
            rf -= perp;
            rm -= ik.b[j].cross(&perp);
        }
        let s = lu.solve([rf.x, rf.y, rf.z, rm.x, rm.y, rm.z]);

        // Step 5: f_c from each rod's Newton equation, then the arm.
        let f_b = h_unit * Scalars::from_fn(|j| s[j]) + fb_perp;
        let f_c = f_b + (a_g_rod - g_all) * rod_mass;
        let arm_force = (a_g_arm - g_all) * arm_mass;
        let f_a = f_c + arm_force;
        // Arm, Euler about Ps: l × (−f_c) + r_G × m g + m_a + τ_arm e = I θ̈ e + r_G × m a_G.
        let required = e * (arm_inertia * theta_ddot) + rl_arm.cross(&arm_force) + l.cross(&f_c);
        let tau_arm = e.dot(&required);
        let m_a = required - e * tau_arm;
        let tau = tau_arm + gear2_rotor * theta_ddot;
        let tau_motor = tau / gear;
        each(
            k,
            &StateLanes {
                theta_dot,
                theta_ddot,
                v_pi,
                a_pi,
                v_pa,
                a_pa,
                omega_rod,
                alpha_rod,
                v_g_rod,
                a_g_rod,
                v_g_arm,
                a_g_arm,
                f_b,
                f_c,
                f_a,
                m_a,
                tau,
                tau_motor,
            },
        );
    }
    Ok(())
}

/// The 6×6 system of step 4 by Gaussian elimination with partial pivoting, its factors
/// kept so that several right-hand sides are solved with the operations (so the bits) of
/// eliminating each one alongside the matrix.
#[derive(Debug, Clone, Copy)]
struct Lu6 {
    /// The rows after elimination (their upper triangle is read).
    upper: [[f64; 6]; 6],
    /// The row swapped with row k at step k.
    pivot: [usize; 6],
    /// factor[k][i]: the multiple of row k taken from row i > k at step k.
    factor: [[f64; 6]; 6],
}

impl Lu6 {
    /// `None` when a pivot is (relatively) zero.
    #[inline]
    fn factor(mut m: [[f64; 6]; 6]) -> Option<Lu6> {
        let scale = m
            .iter()
            .flat_map(|row| row.iter())
            .fold(0.0f64, |acc, x| acc.max(x.abs()));
        let mut pivot = [0; 6];
        let mut factor = [[0.0; 6]; 6];
        for k in 0..6 {
            let mut p = k;
            for i in k + 1..6 {
                if m[i][k].abs() > m[p][k].abs() {
                    p = i;
                }
            }
            // A NaN pivot fails too.
            if m[p][k].abs().partial_cmp(&(SINGULAR * scale)) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            pivot[k] = p;
            if p != k {
                m.swap(k, p);
            }
            let inv = 1.0 / m[k][k];
            for i in k + 1..6 {
                let f = m[i][k] * inv;
                factor[k][i] = f;
                if f != 0.0 {
                    for c in k..6 {
                        m[i][c] -= f * m[k][c];
                    }
                }
            }
        }
        Some(Lu6 {
            upper: m,
            pivot,
            factor,
        })
    }

    #[inline]
    fn solve(&self, mut r: [f64; 6]) -> [f64; 6] {
        for k in 0..6 {
            let p = self.pivot[k];
            if p != k {
                r.swap(k, p);
            }
            for i in k + 1..6 {
                let f = self.factor[k][i];
                if f != 0.0 {
                    r[i] -= f * r[k];
                }
            }
        }
        let m = &self.upper;
        let mut x = [0.0; 6];
        for k in (0..6).rev() {
            let mut acc = r[k];
            for c in k + 1..6 {
                acc -= m[k][c] * x[c];
            }
            x[k] = acc / m[k][k];
        }
        x
    }
}

/// Kinetic and potential energy (J) of every moving body at `pose` with twist `twist`,
/// the rotors included; the potential is −Σ m g·r_G, zero at the world origin.
pub fn energy(
    robot: &Robot,
    mass: &MassModel,
    pose: &Pose,
    mode: WorkingMode,
    twist: &Twist,
) -> Result<(f64, f64), DynamicsError> {
    let mut data = DynamicsData::default();
    newton_euler_in(robot, mass, pose, mode, twist, &Twist::zeros(), &mut data)?;
    let (ik, state) = (&data.ik, &data.dynamics);
    let g = mass.gravity;
    let w = Vec3::new(twist[3], twist[4], twist[5]);
    let v = Vec3::new(twist[0], twist[1], twist[2]);
    let (mut kinetic, mut potential) = (0.0, 0.0);
    for j in 0..CHAINS {
        let (c, chain) = (&state.chains[j], &robot.chains[j]);
        let (arm, rod) = (&mass.arms[j], &mass.rods[j]);
        let n = arm.gear_ratio;
        kinetic += 0.5 * arm.mass * c.v_g_arm.norm_squared()
            + 0.5 * (arm.inertia + n * n * arm.rotor_inertia) * c.theta_dot * c.theta_dot
            + 0.5 * rod.mass * c.v_g_rod.norm_squared()
            + 0.5 * rod.inertia * c.omega_rod.norm_squared();
        let g_arm = chain.ps + ik.l[j] * (arm.c_ml / chain.l);
        let g_rod = ik.pa[j] + ik.h[j] * (rod.c_mh / ik.h[j].norm());
        potential -= arm.mass * g.dot(&g_arm) + rod.mass * g.dot(&g_rod);
    }
    let rot = ik.rotation;
    for body in std::iter::once(&mass.platform).chain(mass.payload.iter()) {
        let r = rot * body.com;
        let v_g = v + w.cross(&r);
        let inertia = rot * body.inertia * rot.transpose();
        kinetic += 0.5 * body.mass * v_g.norm_squared() + 0.5 * w.dot(&(inertia * w));
        potential -= body.mass * g.dot(&(pose.position + r));
    }
    Ok((kinetic, potential))
}
