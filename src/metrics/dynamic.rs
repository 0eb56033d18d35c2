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

use crate::dynamics::newton_euler::newton_euler_at;
use crate::dynamics::{Dynamics, DynamicsData, DynamicsError, Twist};
use crate::kinematics::inverse::solve_chains_into;
use crate::kinematics::limits::check_limits;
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

/// The [`AccelResponse`] at the pose solved in `ik`: one Newton-Euler solve at rest and
/// one per unit acceleration (three linear, three more when `angular`).
pub fn accel_response(
    robot: &Robot,
    mass: &MassModel,
    ik: &IkSolution,
    angular: bool,
    scratch: &mut Dynamics,
) -> Result<AccelResponse, DynamicsError> {
    let rest = Twist::zeros();
    newton_euler_at(robot, mass, ik, &rest, &rest, scratch)?;
    let tau_hold = scratch.tau();
    let mut a = [[0.0; 6]; CHAINS];
    for k in 0..if angular { 6 } else { 3 } {
        let mut rate = Twist::zeros();
        rate[k] = 1.0;
        newton_euler_at(robot, mass, ik, &rest, &rate, scratch)?;
        for (j, row) in a.iter_mut().enumerate() {
            row[k] = scratch.chains[j].tau - tau_hold[j];
        }
    }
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
    scratch: &mut Dynamics,
) -> DynamicMetrics {
    match accel_response(robot, mass, ik, settings.angular_accel > 0.0, scratch) {
        Ok(response) => response.metrics(settings),
        Err(_) => DynamicMetrics::NONE,
    }
}

/// The dynamic metrics pose after pose, with its scratch (the inverse kinematics and one
/// Newton-Euler state) reused.
pub struct DynamicsEvaluator<'a> {
    robot: &'a Robot,
    mass: Option<&'a MassModel>,
    mode: WorkingMode,
    settings: DynamicSettings,
    data: Box<DynamicsData>,
}

impl<'a> DynamicsEvaluator<'a> {
    pub fn new(robot: &'a Robot, mode: WorkingMode, settings: DynamicSettings) -> Self {
        DynamicsEvaluator {
            robot,
            mass: robot.mass.as_ref(),
            mode,
            settings,
            data: Box::default(),
        }
    }

    /// The dynamic metrics of `pose`, or `None` when it is unreachable (inverse
    /// kinematics or joint limits: what [`crate::metrics::evaluate`] calls unreachable).
    /// NaN values when the robot has no mass model or the pose's dynamics do not exist.
    pub fn at(&mut self, pose: &Pose) -> Option<DynamicMetrics> {
        let data = &mut *self.data;
        solve_chains_into(self.robot, pose, self.mode, &mut data.ik).ok()?;
        check_limits(self.robot, &data.ik).ok()?;
        let Some(mass) = self.mass else {
            return Some(DynamicMetrics::NONE);
        };
        Some(dynamic_metrics(
            self.robot,
            mass,
            &data.ik,
            &self.settings,
            &mut data.dynamics,
        ))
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
        let mut scratch = DynamicsData::default().dynamics;
        let fine = dynamic_metrics(&robot, &mass, &ik, &settings, &mut scratch);
        assert!(fine.tau_accel_max > fine.tau_hold_max && fine.tau_hold_max > 0.0);
        ik.h[1] = ik.l[1] * (robot.chains[1].h / robot.chains[1].l);
        assert_eq!(
            accel_response(&robot, &mass, &ik, false, &mut scratch),
            Err(DynamicsError::SerialSingularity { chain: 2 })
        );
        let none = dynamic_metrics(&robot, &mass, &ik, &settings, &mut scratch);
        assert!(none.tau_hold.iter().all(|t| t.is_nan()));
        assert!(none.tau_hold_max.is_nan() && none.tau_accel_max.is_nan());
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
