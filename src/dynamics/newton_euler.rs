//! Newton-Euler inverse dynamics, following the paper's roadmap (§4.1):
//! 1. velocities and accelerations of Pi, Pa and every centre of mass (no rod spin);
//! 2. (with 3.) each rod's Euler equation about Pa gives the part of f_b perpendicular to
//!    the rod;
//! 4. the platform's six Newton-Euler equations give the six axial parts; each rod's
//!    Newton equation then gives f_c;
//! 5. each arm's Newton equation gives f_a, its Euler equation about Ps the bearing moment
//!    m_a (⊥ e) and the actuator torque τ (about e).

use super::platform_lu::Lu6;
use super::{DynamicsError, SINGULAR, Twist};
use crate::kinematics::Pose;
use crate::kinematics::inverse::{ChainVectors, IkSolution, solve_chains_in};
use crate::kinematics::lanes::{Scalars, Vectors};
use crate::kinematics::pose::rotation_from_rpy;
use crate::linalg::dispatch::{self, BatchKernel};
use crate::linalg::lane::{Lane, build_array, map_array};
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
    let rotation = rotation_from_rpy(pose.rpy);
    dispatch::run(NewtonEulerIn {
        robot,
        mass,
        position: pose.position,
        rotation: &rotation,
        mode,
        twist,
        rate,
        data,
    })
}

/// The work of [`newton_euler_in`]: the inverse kinematics and the dynamics in one batch
/// kernel.
struct NewtonEulerIn<'a> {
    robot: &'a Robot,
    mass: &'a MassModel,
    position: Vec3,
    rotation: &'a Matrix3<f64>,
    mode: WorkingMode,
    twist: &'a Twist,
    rate: &'a Twist,
    data: &'a mut DynamicsData,
}

impl BatchKernel for NewtonEulerIn<'_> {
    type Output = Result<(), DynamicsError>;

    #[inline(always)]
    fn run<P: Lane>(self) -> Result<(), DynamicsError> {
        let NewtonEulerIn {
            robot,
            mass,
            position,
            rotation,
            mode,
            twist,
            rate,
            data,
        } = self;
        let vectors = solve_chains_in::<P>(robot, position, rotation, mode, true, &mut data.ik)?;
        let DynamicsData { ik, dynamics } = data;
        newton_euler_in_lanes::<P>(robot, mass, ik, &vectors, twist, rate, dynamics)
    }
}

/// [`newton_euler`] at a pose already solved, into `result` (on the batch kernels' path
/// of [`dispatch`]: the same bits on every path).
pub fn newton_euler_at(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    twist: &Twist,
    rate: &Twist,
    result: &mut Dynamics,
) -> Result<(), DynamicsError> {
    dispatch::run(NewtonEulerAt {
        robot,
        mass,
        ik,
        twist,
        rate,
        result,
    })
}

/// The work of [`newton_euler_at`].
struct NewtonEulerAt<'a> {
    robot: &'a Robot,
    mass: &'a MassModel,
    ik: &'a IkSolution,
    twist: &'a Twist,
    rate: &'a Twist,
    result: &'a mut Dynamics,
}

impl BatchKernel for NewtonEulerAt<'_> {
    type Output = Result<(), DynamicsError>;

    #[inline(always)]
    fn run<P: Lane>(self) -> Result<(), DynamicsError> {
        let NewtonEulerAt {
            robot,
            mass,
            ik,
            twist,
            rate,
            result,
        } = self;
        let vectors = ChainVectors {
            b: Vectors::<P>::from_fn(|j| ik.b[j]),
            l: Vectors::<P>::from_fn(|j| ik.l[j]),
            h: Vectors::<P>::from_fn(|j| ik.h[j]),
        };
        newton_euler_in_lanes::<P>(robot, mass, ik, &vectors, twist, rate, result)
    }
}

/// [`newton_euler_at`] with the chains in the lanes of `P` (`vectors`: b, l and h of `ik`
/// in those lanes).
#[inline(always)]
fn newton_euler_in_lanes<P: Lane>(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    vectors: &ChainVectors<P>,
    twist: &Twist,
    rate: &Twist,
    result: &mut Dynamics,
) -> Result<(), DynamicsError> {
    let v = Vec3::new(twist[0], twist[1], twist[2]);
    let w = Vec3::new(twist[3], twist[4], twist[5]);
    let a = Vec3::new(rate[0], rate[1], rate[2]);
    let alpha = Vec3::new(rate[3], rate[4], rate[5]);
    let g = mass.gravity;
    let out = &mut result.chains;
    // The chains run side by side in SIMD lanes ([`Vectors`], [`Scalars`]); each formula is
    // the one of a single chain.
    let e = Vectors::<P>::from_fn(|j| robot.chains[j].e);
    let arm_length = Scalars::<P>::from_fn(|j| robot.chains[j].l);
    let rod_length = Scalars::<P>::from_fn(|j| robot.chains[j].h);
    let rod_mass = Scalars::<P>::from_fn(|j| mass.rods[j].mass);
    let rod_c_mh = Scalars::<P>::from_fn(|j| mass.rods[j].c_mh);
    let rod_inertia = Scalars::<P>::from_fn(|j| mass.rods[j].inertia);
    let arm_c_ml = Scalars::<P>::from_fn(|j| mass.arms[j].c_ml);
    let ChainVectors { b, l, h } = *vectors;
    let (v_all, w_all, a_all, alpha_all, g_all) = (
        Vectors::<P>::splat(v),
        Vectors::<P>::splat(w),
        Vectors::<P>::splat(a),
        Vectors::<P>::splat(alpha),
        Vectors::<P>::splat(g),
    );

    // Steps 1-3.
    let wb = w_all.cross(&b);
    let v_pi = v_all + wb;
    let a_pi = a_all + alpha_all.cross(&b) + w_all.cross(&wb);
    // Pa turns about e: v_Pa = θ̇ e × l. The rod keeps its length: h·(v_Pi − v_Pa) = 0.
    let el = e.cross(&l);
    let jq = h.dot(&el);
    let limit = Scalars::<P>::splat(SINGULAR) * arm_length * rod_length;
    let (jq_chains, limit) = (jq.to_array(), limit.to_array());
    if let Some(j) = (0..CHAINS).find(|&j| jq_chains[j].abs() <= limit[j]) {
        return Err(DynamicsError::SerialSingularity { chain: j + 1 });
    }
    let theta_dot = h.dot(&v_pi) / jq;
    let v_pa = el * theta_dot;
    let dv = v_pi - v_pa;
    // d²|h|²/dt² = 0: h·(a_Pi − a_Pa) + |v_Pi − v_Pa|² = 0, a_Pa = θ̈ e×l − θ̇² l.
    let td2 = theta_dot * theta_dot;
    let theta_ddot = (h.dot(&a_pi) + td2 * h.dot(&l) + dv.norm_squared()) / jq;
    let a_pa = el * theta_ddot - l * td2;
    let da = a_pi - a_pa;
    let h2 = h.norm_squared();
    let inv_h2 = h2.recip();
    let omega_rod = h.cross(&dv) * inv_h2;
    let alpha_rod = h.cross(&da) * inv_h2;
    let h_unit = h / h2.sqrt();
    let rg = h_unit * rod_c_mh;
    let wr = omega_rod.cross(&rg);
    let v_g_rod = v_pa + wr;
    let a_g_rod = a_pa + alpha_rod.cross(&rg) + omega_rod.cross(&wr);
    // Rod, Euler about Pa: h × (−f_b) + r_G × m g = I α_rod + r_G × m a_G
    // (ω × Iω = 0 for a slender rod turning about a transverse axis). The rods'
    // perpendicular forces on the platform follow.
    let moment = rg.cross(&((g_all - a_g_rod) * rod_mass)) - alpha_rod * rod_inertia;
    let fb_perp = moment.cross(&h) * inv_h2;
    // The arm's centre of mass.
    let rl = l / arm_length * arm_c_ml;
    let erl = e.cross(&rl);
    let v_g_arm = erl * theta_dot;
    let a_g_arm = erl * theta_ddot - rl * td2;
    // Out to the chains, each vector's lanes stored once and copied into the records.
    for (c, theta) in out.iter_mut().zip(ik.theta) {
        c.theta = theta;
    }
    scalars_out(theta_dot, out, |c| &mut c.theta_dot);
    scalars_out(theta_ddot, out, |c| &mut c.theta_ddot);
    vectors_out(v_pi, out, |c| &mut c.v_pi);
    vectors_out(a_pi, out, |c| &mut c.a_pi);
    vectors_out(v_pa, out, |c| &mut c.v_pa);
    vectors_out(a_pa, out, |c| &mut c.a_pa);
    vectors_out(omega_rod, out, |c| &mut c.omega_rod);
    vectors_out(alpha_rod, out, |c| &mut c.alpha_rod);
    vectors_out(v_g_rod, out, |c| &mut c.v_g_rod);
    vectors_out(a_g_rod, out, |c| &mut c.a_g_rod);
    vectors_out(v_g_arm, out, |c| &mut c.v_g_arm);
    vectors_out(a_g_arm, out, |c| &mut c.a_g_arm);
    let fb_perp_c = fb_perp.to_array();

    // Step 4: the platform (with its payload) about Pc, world axes.
    let body = mass.carried();
    let rot = ik.rotation;
    let gp = rot * body.com;
    let inertia = rot * body.inertia * rot.transpose();
    let wgp = w.cross(&gp);
    let a_g = a + alpha.cross(&gp) + w.cross(&wgp);
    let force = (a_g - g) * body.mass - mass.external_wrench.fixed_rows::<3>(0);
    let moment = inertia * alpha + w.cross(&(inertia * w)) + gp.cross(&force)
        - mass.external_wrench.fixed_rows::<3>(3)
        + gp.cross(&mass.external_wrench.fixed_rows::<3>(0));
    // Σ f_b = force, Σ b × f_b = moment; f_b = s ĥ + f_b⊥.
    let b_perp = b.cross(&fb_perp).to_array();
    let (mut rf, mut rm) = (force, moment);
    for j in 0..CHAINS {
        rf -= fb_perp_c[j];
        rm -= b_perp[j];
    }
    // Gaussian elimination with partial pivoting, whole rows in lanes (the bits of the
    // scalar elimination, see `Lu6` and its test).
    let rhs = [rf[0], rf[1], rf[2], rm[0], rm[1], rm[2]];
    let s = Lu6::solve_one::<P>(platform_rows(&b, &h_unit), rhs)
        .ok_or(DynamicsError::ParallelSingularity)?;

    // Step 5: f_c from each rod's Newton equation, then the arm.
    let arm_mass = Scalars::<P>::from_fn(|j| mass.arms[j].mass);
    let arm_inertia = Scalars::<P>::from_fn(|j| mass.arms[j].inertia);
    let gear = Scalars::<P>::from_fn(|j| mass.arms[j].gear_ratio);
    let rotor = Scalars::<P>::from_fn(|j| mass.arms[j].rotor_inertia);
    let f_b = h_unit * Scalars::<P>::from_fn(|j| s[j]) + fb_perp;
    let f_c = f_b + (a_g_rod - g_all) * rod_mass;
    let arm_force = (a_g_arm - g_all) * arm_mass;
    let f_a = f_c + arm_force;
    // Arm, Euler about Ps: l × (−f_c) + r_G × m g + m_a + τ_arm e = I θ̈ e + r_G × m a_G.
    let rl = l * (arm_c_ml / arm_length);
    let required = e * (arm_inertia * theta_ddot) + rl.cross(&arm_force) + l.cross(&f_c);
    let tau_arm = e.dot(&required);
    let m_a = required - e * tau_arm;
    let tau = tau_arm + gear * gear * rotor * theta_ddot;
    let tau_motor = tau / gear;
    vectors_out(f_b, out, |c| &mut c.f_b);
    vectors_out(f_c, out, |c| &mut c.f_c);
    vectors_out(f_a, out, |c| &mut c.f_a);
    vectors_out(m_a, out, |c| &mut c.m_a);
    scalars_out(tau, out, |c| &mut c.tau);
    scalars_out(tau_motor, out, |c| &mut c.tau_motor);

    let gp_own = rot * mass.platform.com;
    let w_own = w.cross(&gp_own);
    result.v_gp = v + w_own;
    result.a_gp = a + alpha.cross(&gp_own) + w.cross(&w_own);
    Ok(())
}

/// Chain j's value of `v` into `field` of `out[j]`: the lanes stored once and copied
/// straight into the records (no per-quantity array between).
#[inline(always)]
fn scalars_out<P: Lane>(
    v: Scalars<P>,
    out: &mut [ChainDynamics; CHAINS],
    field: impl Fn(&mut ChainDynamics) -> &mut f64,
) {
    let lanes = v.lanes();
    for (c, value) in out.iter_mut().zip(lanes) {
        *field(c) = value;
    }
}

/// [`scalars_out`] of a vector per chain.
#[inline(always)]
fn vectors_out<P: Lane>(
    v: Vectors<P>,
    out: &mut [ChainDynamics; CHAINS],
    field: impl Fn(&mut ChainDynamics) -> &mut Vec3,
) {
    let (x, y, z) = (v.x.lanes(), v.y.lanes(), v.z.lanes());
    for (j, c) in out.iter_mut().enumerate() {
        *field(c) = Vec3::new(x[j], y[j], z[j]);
    }
}

/// The rows of step 4's 6×6 matrix, column j chain j's (ĥ_j; b_j × ĥ_j): lane vectors
/// already, each row one component over the chains (the padding lanes zero).
#[inline(always)]
fn platform_rows<P: Lane>(b: &Vectors<P>, h_unit: &Vectors<P>) -> [P; 6] {
    let bh = b.cross(h_unit);
    let rows = [h_unit.x, h_unit.y, h_unit.z, bh.x, bh.y, bh.z];
    // map_array and an always-inlined closure: see `build_array`.
    map_array(
        rows,
        #[inline(always)]
        |row| row.chains_then_zeros(),
    )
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
    let rates = rates.map(|r| (Vec3::new(r[0], r[1], r[2]), Vec3::new(r[3], r[4], r[5])));
    dispatch::run(TorquesAtRest {
        robot,
        mass,
        ik,
        rates: &rates,
    })
}

/// The work of [`torques_at_rest`].
struct TorquesAtRest<'a, const N: usize> {
    robot: &'a Robot,
    mass: &'a MassModel,
    ik: &'a IkSolution,
    rates: &'a [(Vec3, Vec3); N],
}

impl<const N: usize> BatchKernel for TorquesAtRest<'_, N> {
    type Output = Result<[[f64; CHAINS]; N], DynamicsError>;

    #[inline(always)]
    fn run<P: Lane>(self) -> Self::Output {
        let zero = Vec3::zeros();
        let TorquesAtRest {
            robot,
            mass,
            ik,
            rates,
        } = self;
        torques_in_lanes::<P, N>(robot, mass, ik, zero, zero, rates)
    }
}

/// The torques τ of Newton-Euler at the pose solved in `ik` and twist [`v`; `w`], at each
/// twist rate `rates[k]` = (v̇_Pc, ω̇). What does not depend on the rate is computed once;
/// each rate's torques are the bits of [`newton_euler_at`]'s one-pass formulas: every term
/// is computed as they write it, in their order, only its evaluation is shared (the
/// platform's system is factored once and solved for every rate in lanes).
#[inline(always)]
fn torques_in_lanes<P: Lane, const N: usize>(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    v: Vec3,
    w: Vec3,
    rates: &[(Vec3, Vec3); N],
) -> Result<[[f64; CHAINS]; N], DynamicsError> {
    let g = mass.gravity;
    // The chains run side by side in SIMD lanes ([`Vectors`], [`Scalars`]); each formula
    // is the one of a single chain.
    let e = Vectors::<P>::from_fn(|j| robot.chains[j].e);
    let arm_length = Scalars::<P>::from_fn(|j| robot.chains[j].l);
    let rod_length = Scalars::<P>::from_fn(|j| robot.chains[j].h);
    let rod_mass = Scalars::<P>::from_fn(|j| mass.rods[j].mass);
    let rod_c_mh = Scalars::<P>::from_fn(|j| mass.rods[j].c_mh);
    let rod_inertia = Scalars::<P>::from_fn(|j| mass.rods[j].inertia);
    let arm_c_ml = Scalars::<P>::from_fn(|j| mass.arms[j].c_ml);
    let (b, l, h) = (
        Vectors::<P>::from_fn(|j| ik.b[j]),
        Vectors::<P>::from_fn(|j| ik.l[j]),
        Vectors::<P>::from_fn(|j| ik.h[j]),
    );
    let (v_all, w_all, g_all) = (
        Vectors::<P>::splat(v),
        Vectors::<P>::splat(w),
        Vectors::<P>::splat(g),
    );

    // Steps 1-3, the velocities and every rate-free term.
    let wb = w_all.cross(&b);
    let v_pi = v_all + wb;
    let w_wb = w_all.cross(&wb);
    // Pa turns about e: v_Pa = θ̇ e × l. The rod keeps its length: h·(v_Pi − v_Pa) = 0.
    let el = e.cross(&l);
    let jq = h.dot(&el);
    let limit = Scalars::<P>::splat(SINGULAR) * arm_length * rod_length;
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
    let w_wr = omega_rod.cross(&wr);
    // The arm's centre of mass.
    let rl = l / arm_length * arm_c_ml;
    let erl = e.cross(&rl);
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
    let lu = Lu6::factor_rows::<P>(platform_rows(&b, &h_unit))
        .ok_or(DynamicsError::ParallelSingularity)?;

    // Step 5's constants.
    let arm_mass = Scalars::<P>::from_fn(|j| mass.arms[j].mass);
    let arm_inertia = Scalars::<P>::from_fn(|j| mass.arms[j].inertia);
    let gear = Scalars::<P>::from_fn(|j| mass.arms[j].gear_ratio);
    let rotor = Scalars::<P>::from_fn(|j| mass.arms[j].rotor_inertia);
    let gear2_rotor = gear * gear * rotor;
    let rl_arm = l * (arm_c_ml / arm_length);

    // Steps 1-4 at each rate, up to the platform's equations: their right-hand sides side
    // by side (rhs[i][k]: equation i at rate k), solved together.
    let mut rhs = [[0.0; 8]; 6];
    // build_array and an always-inlined closure: see `build_array`.
    let at_rate: [AtRate<P>; N] = build_array(
        #[inline(always)]
        |k| {
            let (a, alpha) = rates[k];
            let (a_all, alpha_all) = (Vectors::<P>::splat(a), Vectors::<P>::splat(alpha));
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
            let (fb_perp_c, b_perp) = (fb_perp.to_array(), b.cross(&fb_perp).to_array());
            for j in 0..CHAINS {
                rf -= fb_perp_c[j];
                rm -= b_perp[j];
            }
            for i in 0..3 {
                (rhs[i][k], rhs[i + 3][k]) = (rf[i], rm[i]);
            }
            AtRate {
                theta_ddot,
                a_g_rod,
                a_g_arm,
                fb_perp,
            }
        },
    );
    let s = lu.solve::<P>(rhs);

    let mut tau = [[0.0; CHAINS]; N];
    for (k, r) in at_rate.iter().enumerate() {
        // Step 5: f_c from each rod's Newton equation, then the arm.
        let theta_ddot = r.theta_ddot;
        let f_b = h_unit * Scalars::<P>::from_fn(|j| s[j][k]) + r.fb_perp;
        let f_c = f_b + (r.a_g_rod - g_all) * rod_mass;
        let arm_force = (r.a_g_arm - g_all) * arm_mass;
        // Arm, Euler about Ps: l × (−f_c) + r_G × m g + m_a + τ_arm e = I θ̈ e + r_G × m a_G.
        let required = e * (arm_inertia * theta_ddot) + rl_arm.cross(&arm_force) + l.cross(&f_c);
        let tau_arm = e.dot(&required);
        tau[k] = (tau_arm + gear2_rotor * theta_ddot).to_array();
    }
    Ok(tau)
}

/// Steps 1-4's values at one twist rate that step 5 reads.
struct AtRate<P> {
    theta_ddot: Scalars<P>,
    a_g_rod: Vectors<P>,
    a_g_arm: Vectors<P>,
    fb_perp: Vectors<P>,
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
