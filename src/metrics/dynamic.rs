//! Dynamic map metrics (issue 5, "dynamic maps"): the actuator torques a pose asks for,
//! from the robot's mass model, as optional columns of a `map` study.
//!
//! - `tau_hold_max` (N·m): max_j |τ_hold_j|, τ_hold the torques that hold the platform at
//!   rest at the pose against gravity **and the robot's external wrench** (both are part
//!   of the mass model: the static load the motors carry there). `tau_hold` gives the six
//!   signed τ_hold_j.
//! - `tau_accel_max` (N·m): the worst case, over every direction, of max_j |τ_j| when the
//!   platform starts from rest with a linear acceleration of Pc of magnitude a₀ (a study
//!   setting) and, when the study sets one, an angular acceleration of magnitude α₀ in any
//!   direction of its own (zero by default).
//!
//! At rest (zero twist) every acceleration in Newton-Euler is linear in the twist rate, so
//! τ = τ_hold + A·[a; α], A = ∂τ/∂[v̇; ω̇] (6×6). For actuator j, τ_j = τ_hold_j + A_j,lin·a +
//! A_j,ang·α. Over |a| = a₀ (and independently |α| = α₀) the largest |τ_j| is
//! |τ_hold_j| + a₀‖A_j,lin‖ + α₀‖A_j,ang‖, attained at a = s·a₀·A_j,lin/‖A_j,lin‖,
//! α = s·α₀·A_j,ang/‖A_j,ang‖ with s = sign(τ_hold_j) (Cauchy-Schwarz: A_j·a ≤ a₀‖A_j‖, with
//! equality along A_j). So tau_accel_max = max_j of that. A comes from Newton-Euler itself:
//! column k is τ(unit rate along k) − τ_hold, three solves (six with α₀ > 0) at the pose
//! already solved.
//!
//! Torques are those of [`crate::dynamics`]: about e_j, on the joint side of the gear,
//! the rotor's inertia included. The values of a pose are NaN where its dynamics do not
//! exist (a serial or parallel singularity); unreachable poses have no metrics at all.

use crate::dynamics::newton_euler::torques_at_rest;
use crate::dynamics::{DynamicsData, DynamicsError, Twist};
use crate::kinematics::inverse::solve_chains_rotated;
use crate::kinematics::limits::check_limits;
use crate::kinematics::pose::LastRotation;
use crate::kinematics::{IkSolution, Pose};
use crate::robot::mass::MassModel;
use crate::robot::{CHAINS, Robot, WorkingMode};

/// What the dynamic metrics depend on besides the robot and the pose (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicSettings {
    /// a₀: magnitude of the linear acceleration of Pc for `tau_accel_max` (m/s²).
    pub accel: f64,
    /// α₀: magnitude of the angular acceleration for `tau_accel_max` (rad/s²); 0 for none.
    pub angular_accel: f64,
}

/// The dynamic metrics of one pose (N·m); NaN when not computed or undefined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicMetrics {
    /// `tau_hold1_nm` … `tau_hold6_nm`: the signed holding torques.
    pub tau_hold: [f64; CHAINS],
    /// `tau_hold_max_nm`: max_j |τ_hold_j|.
    pub tau_hold_max: f64,
    /// `tau_accel_max_nm`: max_j (|τ_hold_j| + a₀‖A_j,lin‖ + α₀‖A_j,ang‖).
    pub tau_accel_max: f64,
}

impl DynamicMetrics {
    /// Not computed (or undefined): every value NaN.
    pub const NONE: DynamicMetrics = DynamicMetrics {
        tau_hold: [f64::NAN; CHAINS],
        tau_hold_max: f64::NAN,
        tau_accel_max: f64::NAN,
    };
}

/// The dynamic metrics a study may request (`[dynamics] metrics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DynamicMetric {
    /// `tau_hold_max` → column `tau_hold_max_nm`.
    TauHoldMax,
    /// `tau_accel_max` → column `tau_accel_max_nm`.
    TauAccelMax,
    /// `tau_hold` → columns `tau_hold1_nm` … `tau_hold6_nm` (per pose only).
    TauHold,
}

impl DynamicMetric {
    pub const ALL: [DynamicMetric; 3] = [
        DynamicMetric::TauHoldMax,
        DynamicMetric::TauAccelMax,
        DynamicMetric::TauHold,
    ];

    /// The name in a study's `[dynamics] metrics`.
    pub fn name(self) -> &'static str {
        match self {
            DynamicMetric::TauHoldMax => "tau_hold_max",
            DynamicMetric::TauAccelMax => "tau_accel_max",
            DynamicMetric::TauHold => "tau_hold",
        }
    }

    pub fn from_name(name: &str) -> Option<DynamicMetric> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Its columns in a per-pose map.
    pub fn columns(self) -> Vec<String> {
        match self {
            DynamicMetric::TauHold => (1..=CHAINS).map(|j| format!("tau_hold{j}_nm")).collect(),
            other => vec![format!("{}_nm", other.name())],
        }
    }

    /// Its column in a reduced map (the max over the orientations), if it has one.
    pub fn reduced_column(self) -> Option<String> {
        match self {
            DynamicMetric::TauHold => None,
            other => Some(format!("{}_max_nm", other.name())),
        }
    }
}

/// Every dynamic column of a per-pose map, in output order (after every kinematic one).
pub fn dynamic_columns() -> Vec<String> {
    DynamicMetric::ALL
        .into_iter()
        .flat_map(DynamicMetric::columns)
        .collect()
}

/// Every dynamic column of a reduced map, in output order.
pub fn reduced_dynamic_columns() -> Vec<String> {
    DynamicMetric::ALL
        .into_iter()
        .filter_map(DynamicMetric::reduced_column)
        .collect()
}

/// How many dynamic columns a per-pose row has.
pub const DYNAMIC_COLUMN_COUNT: usize = 2 + CHAINS;

/// Calls `cell` with each value of `d`, in [`dynamic_columns`] order.
pub fn for_each_dynamic(d: &DynamicMetrics, mut cell: impl FnMut(f64)) {
    cell(d.tau_hold_max);
    cell(d.tau_accel_max);
    for t in d.tau_hold {
        cell(t);
    }
}

/// The response of the torques to the platform's acceleration from rest at one pose:
/// τ = `tau_hold` + `a`·[v̇_Pc; ω̇] (world axes, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelResponse {
    /// τ at rest, zero acceleration (N·m).
    pub tau_hold: [f64; CHAINS],
    /// a[j][k] = ∂τ_j/∂rate_k (N·m per m/s² for k < 3, N·m per rad/s² for k ≥ 3); the
    /// angular columns are zero unless asked for.
    pub a: [[f64; 6]; CHAINS],
}

/// The [`AccelResponse`] at the pose solved in `ik`: Newton-Euler at rest and at each unit
/// acceleration (three linear, three more when `angular`), the rate-independent part of
/// Newton-Euler shared ([`torques_at_rest`]: the bits of one solve each).
pub fn accel_response(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    angular: bool,
) -> Result<AccelResponse, DynamicsError> {
    let unit = |k: usize| {
        let mut rate = Twist::zeros();
        rate[k] = 1.0;
        rate
    };
    let rest = Twist::zeros();
    let mut a = [[0.0; 6]; CHAINS];
    let mut fill = |tau_hold: &[f64; CHAINS], k: usize, tau: &[f64; CHAINS]| {
        for (j, row) in a.iter_mut().enumerate() {
            row[k] = tau[j] - tau_hold[j];
        }
    };
    let tau_hold = if angular {
        let [hold, taus @ ..] = torques_at_rest(
            robot,
            mass,
            ik,
            &[rest, unit(0), unit(1), unit(2), unit(3), unit(4), unit(5)],
        )?;
        taus.iter().enumerate().for_each(|(k, t)| fill(&hold, k, t));
        hold
    } else {
        let [hold, taus @ ..] =
            torques_at_rest(robot, mass, ik, &[rest, unit(0), unit(1), unit(2)])?;
        taus.iter().enumerate().for_each(|(k, t)| fill(&hold, k, t));
        hold
    };
    Ok(AccelResponse { tau_hold, a })
}

impl AccelResponse {
    /// ‖A_j,lin‖ and ‖A_j,ang‖ of actuator j.
    fn norms(&self, j: usize) -> (f64, f64) {
        let row = &self.a[j];
        let norm = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>().sqrt();
        (norm(&row[..3]), norm(&row[3..]))
    }

    /// The largest |τ_j| over accelerations with |a| = `settings.accel` and
    /// |α| = `settings.angular_accel`, for actuator j.
    pub fn worst(&self, j: usize, settings: &DynamicSettings) -> f64 {
        let (lin, ang) = self.norms(j);
        self.tau_hold[j].abs() + settings.accel * lin + settings.angular_accel * ang
    }

    /// The twist rate [a; α] that attains [`AccelResponse::worst`] for actuator j.
    pub fn worst_rate(&self, j: usize, settings: &DynamicSettings) -> Twist {
        let (lin, ang) = self.norms(j);
        let s = if self.tau_hold[j] < 0.0 { -1.0 } else { 1.0 };
        let mut rate = Twist::zeros();
        for k in 0..6 {
            let (magnitude, norm) = if k < 3 {
                (settings.accel, lin)
            } else {
                (settings.angular_accel, ang)
            };
            if norm > 0.0 && magnitude > 0.0 {
                rate[k] = s * magnitude * self.a[j][k] / norm;
            }
        }
        rate
    }

    /// The dynamic metrics of this response.
    pub fn metrics(&self, settings: &DynamicSettings) -> DynamicMetrics {
        let mut hold_max = 0.0f64;
        let mut accel_max = 0.0f64;
        for j in 0..CHAINS {
            hold_max = hold_max.max(self.tau_hold[j].abs());
            accel_max = accel_max.max(self.worst(j, settings));
        }
        DynamicMetrics {
            tau_hold: self.tau_hold,
            tau_hold_max: hold_max,
            tau_accel_max: accel_max,
        }
    }
}

/// The dynamic metrics at the pose solved in `ik` (NaN where its dynamics do not exist).
pub fn dynamic_metrics(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    settings: &DynamicSettings,
) -> DynamicMetrics {
    match accel_response(robot, mass, ik, settings.angular_accel > 0.0) {
        Ok(response) => response.metrics(settings),
        Err(_) => DynamicMetrics::NONE,
    }
}

/// The dynamic metrics pose after pose, with its scratch (the inverse kinematics) reused.
pub struct DynamicsEvaluator<'a> {
    robot: &'a Robot,
    mass: Option<&'a MassModel>,
    mode: WorkingMode,
    settings: DynamicSettings,
    /// Whether the robot limits θ: the only reader of θ here (the torques do not need it).
    with_theta: bool,
    ik: IkSolution,
    /// The last pose's rotation: a per-pose grid at one orientation computes it once.
    rotation: LastRotation,
}

impl<'a> DynamicsEvaluator<'a> {
    pub fn new(robot: &'a Robot, mode: WorkingMode, settings: DynamicSettings) -> Self {
        DynamicsEvaluator {
            robot,
            mass: robot.mass.as_ref(),
            mode,
            settings,
            with_theta: robot.limits.theta.iter().any(Option::is_some),
            ik: DynamicsData::default().ik,
            rotation: LastRotation::default(),
        }
    }

    /// The dynamic metrics of `pose`, or `None` when it is unreachable (inverse
    /// kinematics or joint limits: what [`crate::metrics::evaluate`] calls unreachable).
    /// NaN values when the robot has no mass model or the pose's dynamics do not exist.
    pub fn at(&mut self, pose: &Pose) -> Option<DynamicMetrics> {
        let rotation = self.rotation.of(pose.rpy);
        let ik = &mut self.ik;
        solve_chains_rotated(
            self.robot,
            pose.position,
            &rotation,
            self.mode,
            self.with_theta,
            ik,
        )
        .ok()?;
        check_limits(self.robot, ik).ok()?;
        let Some(mass) = self.mass else {
            return Some(DynamicMetrics::NONE);
        };
        Some(dynamic_metrics(self.robot, mass, ik, &self.settings))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::solve_chains;
    use crate::robot::presets::preset;

    /// Where Newton-Euler has no answer (here chain 2's rod made parallel to its arm: a
    /// serial singularity), every dynamic value is NaN, not a number from a bad solve.
    #[test]
    fn singular_poses_have_no_dynamic_values() {
        let robot = preset("paper").unwrap();
        let mass = robot.mass.clone().unwrap();
        let pose = Pose::from_mm_deg([30.0, -20.0, -450.0, 0.0, 0.0, 0.0]);
        let mut ik = solve_chains(&robot, &pose, robot.mode).unwrap();
        let settings = DynamicSettings {
            accel: 10.0,
            angular_accel: 0.0,
        };
        let fine = dynamic_metrics(&robot, &mass, &ik, &settings);
        assert!(fine.tau_accel_max > fine.tau_hold_max && fine.tau_hold_max > 0.0);
        ik.h[1] = ik.l[1] * (robot.chains[1].h / robot.chains[1].l);
        assert_eq!(
            accel_response(&robot, &mass, &ik, false),
            Err(DynamicsError::SerialSingularity { chain: 2 })
        );
        let none = dynamic_metrics(&robot, &mass, &ik, &settings);
        assert!(none.tau_hold.iter().all(|t| t.is_nan()));
        assert!(none.tau_hold_max.is_nan() && none.tau_accel_max.is_nan());
    }

    /// Inverse kinematics over the paper preset's workspace with rotations up to ±30°, and
    /// as many again bisected onto the edge of reach below them (a chain's arm and rod
    /// nearly aligned: close to a serial singularity, where θ̈ divides by a small e·(l × h)).
    fn states_and_edges(robot: &Robot, count: usize) -> Vec<IkSolution> {
        let mode = robot.mode;
        let solve = |pose: &Pose| solve_chains(robot, pose, mode).ok();
        let mut out = Vec::new();
        let mut k = 0u64;
        while out.len() < count {
            k += 1;
            let f = |m: u64, span: f64| ((k * m) % 1009) as f64 / 1009.0 * 2.0 * span - span;
            let mut at = [
                f(7919, 200.0),
                f(104729, 200.0),
                -450.0 + f(1299709, 150.0),
                f(15485863, 30.0),
                f(32452843, 30.0),
                f(49979687, 30.0),
            ];
            let Some(ik) = solve(&Pose::from_mm_deg(at)) else {
                continue;
            };
            out.push(ik);
            // Down to the last reachable z (mm) within 1e-9 mm.
            let (mut inside, mut outside) = (at[2], -1500.0);
            at[2] = outside;
            if solve(&Pose::from_mm_deg(at)).is_some() {
                continue;
            }
            while inside - outside > 1e-9 {
                at[2] = 0.5 * (inside + outside);
                if solve(&Pose::from_mm_deg(at)).is_some() {
                    inside = at[2];
                } else {
                    outside = at[2];
                }
            }
            at[2] = inside;
            out.extend(solve(&Pose::from_mm_deg(at)));
        }
        out
    }

    /// The shared-factor response is bitwise the definition it stands for, one full
    /// Newton-Euler solve per rate (τ at rest, τ at each unit rate, their differences), and
    /// [`torques_at_rest`] bitwise [`newton_euler_at`] at other rates, errors included, over
    /// 10⁴ states of which hundreds are within 1e-6 (relative) of a serial singularity.
    #[test]
    fn accel_response_is_bitwise_one_newton_euler_solve_per_rate() {
        use crate::dynamics::newton_euler::newton_euler_at;
        let robot = preset("paper").unwrap();
        let mass = robot.mass.clone().unwrap();
        let states = states_and_edges(&robot, 10_000);
        let mut scratch = DynamicsData::default().dynamics;
        let rest = Twist::zeros();
        let mut solve = |ik: &IkSolution, rate: &Twist| {
            newton_euler_at(&robot, &mass, ik, &rest, rate, &mut scratch).map(|()| scratch.tau())
        };
        let bits = |t: [f64; CHAINS]| t.map(f64::to_bits);
        let (mut near, mut singular) = (0, 0);
        for (i, ik) in states.iter().enumerate() {
            let relative = (0..CHAINS)
                .map(|j| {
                    let chain = &robot.chains[j];
                    chain.e.cross(&ik.l[j]).dot(&ik.h[j]).abs() / (chain.l * chain.h)
                })
                .fold(f64::INFINITY, f64::min);
            near += usize::from(relative < 1e-6);
            let hold = solve(ik, &rest);
            for angular in [false, true] {
                let got = accel_response(&robot, &mass, ik, angular);
                let Ok(hold) = hold else {
                    singular += usize::from(!angular);
                    assert_eq!(got.map(|_| ()), hold.map(|_| ()));
                    continue;
                };
                let got = got.unwrap();
                assert_eq!(bits(got.tau_hold), bits(hold), "state {i}");
                for k in 0..6 {
                    let want: [f64; CHAINS] = if k < 3 || angular {
                        let mut rate = Twist::zeros();
                        rate[k] = 1.0;
                        let tau = solve(ik, &rate).unwrap();
                        std::array::from_fn(|j| tau[j] - hold[j])
                    } else {
                        [0.0; CHAINS]
                    };
                    let column = std::array::from_fn(|j| got.a[j][k]);
                    assert_eq!(bits(column), bits(want), "state {i}, rate {k}");
                }
            }
            let f = |m: usize, span: f64| ((i * m) % 101) as f64 / 101.0 * 2.0 * span - span;
            let rates = [
                Twist::new(f(3, 30.0), f(5, 30.0), f(7, 20.0), 0.0, 0.0, 0.0),
                Twist::new(0.0, 0.0, 0.0, f(11, 400.0), f(13, 400.0), f(17, 400.0)),
                Twist::new(
                    f(19, 1e3),
                    f(23, 1e-3),
                    -0.0,
                    f(29, 4.0),
                    f(31, 1e4),
                    f(37, 1.0),
                ),
            ];
            let got = torques_at_rest(&robot, &mass, ik, &rates);
            let want: Result<Vec<_>, _> = rates.iter().map(|r| solve(ik, r)).collect();
            match (got, want) {
                (Ok(got), Ok(want)) => {
                    assert_eq!(
                        got.map(bits).to_vec(),
                        want.into_iter().map(bits).collect::<Vec<_>>()
                    )
                }
                (got, want) => assert_eq!(got.err(), want.err(), "state {i}"),
            }
        }
        assert!(
            states.len() >= 10_000 && near >= 500,
            "{near} near-singular states"
        );
        assert!(singular < states.len() / 10, "{singular} singular states");
    }

    /// The evaluator (its rotation kept from pose to pose, θ skipped) gives the bits of a
    /// fresh solve of each pose, whether the orientation repeats, changes, or changes only
    /// the sign of a zero angle.
    #[test]
    fn evaluator_gives_the_bits_of_each_pose_solved_afresh() {
        let robot = preset("paper").unwrap();
        let mass = robot.mass.clone().unwrap();
        let settings = DynamicSettings {
            accel: 10.0,
            angular_accel: 40.0,
        };
        let mut evaluator = DynamicsEvaluator::new(&robot, robot.mode, settings);
        let angles = [
            [0.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [5.0, -3.0, 8.0],
            [5.0, -3.0, 8.0],
        ];
        let mut checked = 0;
        for k in 0..200 {
            let f = |m: usize, span: f64| ((k * m) % 97) as f64 / 97.0 * 2.0 * span - span;
            let rpy = angles[(k / 3) % angles.len()];
            let pose =
                Pose::from_mm_deg([f(7, 150.0), f(11, 150.0), -450.0, rpy[0], rpy[1], rpy[2]]);
            let got = evaluator.at(&pose);
            let want = solve_chains(&robot, &pose, robot.mode)
                .ok()
                .filter(|ik| check_limits(&robot, ik).is_ok())
                .map(|ik| dynamic_metrics(&robot, &mass, &ik, &settings));
            let bits = |m: Option<DynamicMetrics>| {
                m.map(|m| {
                    (
                        m.tau_hold.map(f64::to_bits),
                        m.tau_hold_max.to_bits(),
                        m.tau_accel_max.to_bits(),
                    )
                })
            };
            assert_eq!(bits(got), bits(want), "pose {k}");
            checked += usize::from(got.is_some());
        }
        assert!(checked > 150, "{checked}");
    }

    /// Without a mass model the evaluator gives NaN values for reachable poses and `None`
    /// for unreachable ones.
    #[test]
    fn no_mass_model_gives_nan_and_unreachable_gives_none() {
        let mut robot = preset("paper").unwrap();
        robot.mass = None;
        let settings = DynamicSettings {
            accel: 1.0,
            angular_accel: 0.0,
        };
        let mut evaluator = DynamicsEvaluator::new(&robot, robot.mode, settings);
        let at = evaluator.at(&Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]));
        assert!(at.unwrap().tau_hold_max.is_nan());
        let far = Pose::from_mm_deg([0.0, 0.0, -2000.0, 0.0, 0.0, 0.0]);
        assert_eq!(evaluator.at(&far), None);
    }
}
