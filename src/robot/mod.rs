//! The robot model: six R-S-S chains, their limits, the actuators' stiffness and the
//! mass properties.
//!
//! A [`Robot`] is immutable once built and validated; every algorithm borrows it.
//! All quantities are SI and every vector is in the world frame, except `bp`
//! and `pi_axis`, which are fixed in the platform frame.

pub mod mass;
pub mod parametric;
pub mod presets;

use nalgebra::Vector3;

pub type Vec3 = Vector3<f64>;

/// Number of chains of a Hexa.
pub const CHAINS: usize = 6;

/// One R-S-S chain: actuated revolute at `ps`, arm of length `l`, rod of length `h`,
/// platform joint at `Pc + R·bp`.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Centre of the actuated revolute joint, world frame (m).
    pub ps: Vec3,
    /// Unit axis of the actuated joint, world frame.
    pub e: Vec3,
    /// Unit arm direction at θ = 0, perpendicular to `e`, world frame.
    pub r: Vec3,
    /// `e × r`: with `r`, the plane the arm turns in.
    pub er: Vec3,
    /// Platform joint centre in the platform frame (m), relative to the tool point Pc.
    pub bp: Vec3,
    /// Arm length |Pa − Ps| (m).
    pub l: f64,
    /// Rod length |Pi − Pa| (m).
    pub h: f64,
}

impl Chain {
    /// Builds a chain, deriving `er`. The caller guarantees `e`, `r` unit and orthogonal
    /// (the robot file loader checks it).
    pub fn new(ps: Vec3, e: Vec3, r: Vec3, bp: Vec3, l: f64, h: f64) -> Self {
        Chain {
            ps,
            e,
            r,
            er: e.cross(&r),
            bp,
            l,
            h,
        }
    }

    /// Arm direction a(θ) = cos θ · r + sin θ · (e × r).
    pub fn arm_direction(&self, theta: f64) -> Vec3 {
        let (s, c) = theta.sin_cos();
        self.r * c + self.er * s
    }
}

/// Which of the two inverse-kinematic branches each chain takes (docs/model.md#working-modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkingMode {
    /// σ = +1: θ = atan2(B, A) − acos(K/ρ).
    ElbowOut,
    /// σ = −1: θ = atan2(B, A) + acos(K/ρ).
    ElbowIn,
}

impl WorkingMode {
    /// The branch sign σ of docs/model.md#inverse-kinematics.
    pub fn sigma(self) -> f64 {
        match self {
            WorkingMode::ElbowOut => 1.0,
            WorkingMode::ElbowIn => -1.0,
        }
    }

    /// The name used in robot files, studies and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            WorkingMode::ElbowOut => "elbow-out",
            WorkingMode::ElbowIn => "elbow-in",
        }
    }

    /// Parses `elbow-out` / `elbow-in`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "elbow-out" => Some(WorkingMode::ElbowOut),
            "elbow-in" => Some(WorkingMode::ElbowIn),
            _ => None,
        }
    }
}

/// Limits a designer sets. `None` means "not limited".
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Allowed actuator angle range (min, max) per chain (rad).
    pub theta: [Option<(f64, f64)>; CHAINS],
    /// Largest angle between the rod and the mounting axis of the joint at Pa (rad).
    pub cone_pa: Option<f64>,
    /// Largest angle between the rod and the mounting axis of the joint at Pi (rad).
    pub cone_pi: Option<f64>,
    /// Mounting axis of the joint at Pa per chain, unit, in the arm frame
    /// (components along a(θ), e, e × a(θ)), so it turns with the arm.
    pub pa_axis: [Vec3; CHAINS],
    /// Mounting axis of the joint at Pi per chain, unit, in the platform frame.
    pub pi_axis: [Vec3; CHAINS],
    /// Rod diameter (m): rods interfere when two rod axes come closer than this.
    pub rod_diameter: Option<f64>,
}

impl Limits {
    /// No limit at all; mounting axes point along the rod of a straight-down chain.
    pub fn none() -> Self {
        let down = Vec3::new(0.0, 0.0, -1.0);
        Limits {
            theta: [None; CHAINS],
            cone_pa: None,
            cone_pi: None,
            pa_axis: [Vec3::new(0.0, 0.0, 1.0); CHAINS],
            pi_axis: [down; CHAINS],
            rod_diameter: None,
        }
    }

    /// True when any check beyond reachability is enabled.
    pub fn any(&self) -> bool {
        self.theta.iter().any(Option::is_some)
            || self.cone_pa.is_some()
            || self.cone_pi.is_some()
            || self.rod_diameter.is_some()
    }
}

/// A validated Hexa-type robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// A name for reports (preset name or the robot file's `name`).
    pub name: String,
    pub chains: [Chain; CHAINS],
    /// The working mode used when a study or command does not choose one.
    pub mode: WorkingMode,
    pub limits: Limits,
    /// Actuator stiffness k_j about e_j (N·m/rad), for the `stiff_*` metrics.
    pub actuator_stiffness: [f64; CHAINS],
    /// Mass properties for inverse dynamics; `None` when the robot file has no `[mass]`.
    pub mass: Option<mass::MassModel>,
}

impl Robot {
    /// The default characteristic length of docs/model.md#normalisation: the (mean) arm length.
    pub fn arm_length(&self) -> f64 {
        self.chains.iter().map(|c| c.l).sum::<f64>() / CHAINS as f64
    }
}
