//! Every per-pose metric of docs/model.md#metrics, from one LU of Jx and one-sided Jacobi SVDs.
//!
//! A pose is evaluated in two steps: [`prepare`] (scalar: inverse kinematics, Jx and Jq)
//! and [`finish`], on a [`Lane`]: one pose at a time, or eight side by side in
//! [`evaluate_batch`]. `finish` does the LU of Jx (det Jx and J⁻¹), the per-DOF
//! capabilities and the spectra (the singular values of J_n, J, L·J_t, J_r and of the
//! zero-torque force map, by Householder QR and one-sided Jacobi on Rᵀ). Every lane
//! computes exactly what the scalar path computes, so batches change no bit.
//!
//! [`evaluate_batch_reduced`] computes only what an orientation reduction reads
//! ([`ReductionMetrics`]), with the same kernels and so the same bits: it skips the
//! singular values of J (`fe6`, `ve6`), the force directions and the full record.
//!
//! The dynamic metrics ([`crate::metrics::dynamic`]) are filled in after the batch, pose by
//! pose, only when [`MetricSettings::dynamics`] is set; otherwise they stay NaN.

mod band_check;
mod batch;
pub mod dynamic;
mod folded;
pub mod home;
mod pose;
pub mod reduced;

pub use batch::{
    evaluate_batch, evaluate_batch_on, evaluate_batch_reduced, evaluate_batch_reduced_on,
};
pub use pose::{evaluate, fill_dynamics};

use crate::kinematics::Unreachable;
use crate::metrics::dynamic::{DynamicMetrics, DynamicSettings};
use crate::robot::{CHAINS, Robot, Vec3};

/// Suffixes of the per-DOF families, in the order of their arrays.
pub const DOF: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The Chablat-Wenger band on the eigenvalues of J_nᵀJ_n (default 1/9 to 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    pub low: f64,
    pub high: f64,
}

impl Default for Band {
    fn default() -> Self {
        Band {
            low: 1.0 / 9.0,
            high: 9.0,
        }
    }
}

impl Band {
    pub fn contains(&self, value: f64) -> bool {
        value >= self.low && value <= self.high
    }
}

/// Where a pose counts as near a singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Serial (type I) when some |ti_j| is below this.
    pub ti: f64,
    /// Parallel (type II) when |det_jx_n| is below this...
    pub det_jx_n: f64,
    /// ... or when `cond` is above this.
    pub cond: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            ti: 1e-3,
            det_jx_n: 1e-6,
            cond: 1e5,
        }
    }
}

/// What the metrics depend on besides the robot and the pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSettings {
    /// Characteristic length L of the normalisation J_n = J·diag(L, L, L, 1, 1, 1) (m).
    pub length: f64,
    pub band: Band,
    pub thresholds: Thresholds,
    /// The dynamic metrics ([`crate::metrics::dynamic`]), computed after the kinematic ones
    /// when set; `None` (the default) leaves them NaN and costs nothing.
    pub dynamics: Option<DynamicSettings>,
}

impl MetricSettings {
    /// Defaults for a robot: L = its arm length, the 1/9–9 band, default thresholds.
    pub fn for_robot(robot: &Robot) -> Self {
        MetricSettings {
            length: robot.arm_length(),
            band: Band::default(),
            thresholds: Thresholds::default(),
            dynamics: None,
        }
    }
}

/// Singularity proximity of a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Singularity {
    None,
    /// Type I: a chain is near folded or stretched.
    Serial,
    /// Type II: Jx near singular.
    Parallel,
    /// Type III: both at once.
    Both,
}

impl Singularity {
    pub fn name(self) -> &'static str {
        match self {
            Singularity::None => "none",
            Singularity::Serial => "serial",
            Singularity::Parallel => "parallel",
            Singularity::Both => "both",
        }
    }
}

/// All metrics of one reachable pose, SI (docs/model.md#metrics names in the comments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// `theta1..6` (rad; reports show degrees).
    pub theta: [f64; CHAINS],
    /// `det_jx` (m⁹), `det_jq` (m¹²), `det_jx_n` (dimensionless).
    pub det_jx: f64,
    pub det_jq: f64,
    pub det_jx_n: f64,
    /// `ti1..6`: e_j·(l̂_j × ĥ_j).
    pub ti: [f64; CHAINS],
    /// `eig1..6`: eigenvalues of J_nᵀJ_n, ascending.
    pub eig: [f64; CHAINS],
    /// `cond`: sqrt(eig6/eig1).
    pub cond: f64,
    pub in_band: bool,
    /// `eigt1..3`, `eigr1..3`, ascending.
    pub eigt: [f64; 3],
    pub eigr: [f64; 3],
    pub in_band_t: bool,
    pub in_band_r: bool,
    /// `fcap_*`: 1/sqrt([(JᵀJ)⁻¹]_ii) (N per N·m, N·m per N·m).
    pub fcap: [f64; 6],
    /// `vcap_*`: 1/sqrt([JᵀJ]_ii) (m/s per rad/s, rad/s per rad/s).
    pub vcap: [f64; 6],
    /// `fmax_*`: 1/‖J⁻ᵀ e_i‖∞.
    pub fmax: [f64; 6],
    /// `vmax_*`: 1/‖J e_i‖∞.
    pub vmax: [f64; 6],
    /// `stiff_*`: 1/[K⁻¹]_ii with K = Jᵀ χ J (N/m, N·m/rad).
    pub stiff: [f64; 6],
    /// `fe_min`, `fe_mid`, `fe_max`: zero-torque force ellipsoid semi-axes (N per N·m).
    pub fe: [f64; 3],
    /// Unit direction (world axes) of each of `fe`.
    pub fe_dir: [Vec3; 3],
    /// `fe6_1..6`: semi-axes of the 6-D force ellipsoid Fᵀ(JᵀJ)⁻¹F = 1, the singular
    /// values of J (SI), ascending.
    pub fe6: [f64; 6],
    /// `ve6_1..6`: semi-axes of the velocity ellipsoid ẋᵀJᵀJẋ ≤ 1, their inverses, ascending.
    pub ve6: [f64; 6],
    pub singularity: Singularity,
    /// `tau_hold_max_nm`, `tau_accel_max_nm`, `tau_hold1_nm` …: NaN unless
    /// [`MetricSettings::dynamics`] is set.
    pub dynamics: DynamicMetrics,
}

/// The result of one pose: its metrics, or why it cannot be reached.
pub type PoseResult = Result<Metrics, Unreachable>;

/// The metrics of a reachable pose that an orientation reduction reads
/// ([`crate::metrics::reduced`]): each field bitwise the [`Metrics`] field of the same name
/// (`fe_min` is `fe[0]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReductionMetrics {
    pub cond: f64,
    pub in_band: bool,
    pub in_band_t: bool,
    pub in_band_r: bool,
    pub fcap: [f64; 6],
    pub vcap: [f64; 6],
    pub fmax: [f64; 6],
    pub vmax: [f64; 6],
    pub stiff: [f64; 6],
    pub fe_min: f64,
    pub det_jx_n: f64,
    pub ti: [f64; CHAINS],
}

impl From<&Metrics> for ReductionMetrics {
    fn from(m: &Metrics) -> Self {
        ReductionMetrics {
            cond: m.cond,
            in_band: m.in_band,
            in_band_t: m.in_band_t,
            in_band_r: m.in_band_r,
            fcap: m.fcap,
            vcap: m.vcap,
            fmax: m.fmax,
            vmax: m.vmax,
            stiff: m.stiff,
            fe_min: m.fe[0],
            det_jx_n: m.det_jx_n,
            ti: m.ti,
        }
    }
}
