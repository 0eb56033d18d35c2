//! What `hexamap pose` and `hexamap fk` print: a readable report or one JSON object
//! whose keys are the metric names of docs/model.md#metrics.

use crate::kinematics::jacobian::jacobians;
use crate::kinematics::{ForwardError, ForwardSolution, Pose, solve_chains};
use crate::metrics::{MetricSettings, Metrics, PoseResult};
use crate::output::columns::{Role, one_row, pose_table};
use crate::output::json::row_members;
use crate::robot::{Robot, WorkingMode};
use crate::units::{to_deg, to_mm};
use serde_json::{Value, json};
use std::fmt::Write;

pub use crate::metrics::home::home_pose;

use crate::output::DOF as DOF_NAMES;

/// One evaluated pose, ready to print.
pub struct PoseReport<'a> {
    pub robot: &'a Robot,
    pub pose: &'a Pose,
    pub mode: WorkingMode,
    pub settings: &'a MetricSettings,
    pub result: &'a PoseResult,
}

/// A number with at most nine decimals, trailing zeros dropped (rounding noise such as
/// 1e-16 mm shows as 0).
fn short(value: f64) -> String {
    let text = format!("{value:.9}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.into()
    }
}

fn pose_line(pose: &Pose) -> String {
    let v = pose.to_mm_deg().map(short);
    format!(
        "x {} mm, y {} mm, z {} mm, roll {}°, pitch {}°, yaw {}°",
        v[0], v[1], v[2], v[3], v[4], v[5]
    )
}

fn yes_no(value: bool) -> &'static str {
    if value { "yes" } else { "no" }
}

fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:.6e}"))
        .collect::<Vec<_>>()
        .join("  ")
}

impl PoseReport<'_> {
    /// The readable report.
    pub fn text(&self) -> String {
        let mut out = String::new();
        let s = self.settings;
        let _ = writeln!(
            out,
            "robot {} ({}), L = {} mm",
            self.robot.name,
            self.mode.name(),
            to_mm(s.length)
        );
        let _ = writeln!(out, "pose  {}", pose_line(self.pose));
        let m = match self.result {
            Ok(m) => m,
            Err(why) => {
                let _ = writeln!(out, "status {}: unreachable, {why}", why.status());
                return out;
            }
        };
        let _ = writeln!(
            out,
            "status ok, singularity: {}{}",
            m.singularity.name(),
            self.singular_chains_text(m)
        );
        let _ = writeln!(out, "\nchain   theta (deg)          ti");
        for j in 0..6 {
            let _ = writeln!(
                out,
                "{:>5}   {:>11.6}   {:>9.6}",
                j + 1,
                to_deg(m.theta[j]),
                m.ti[j]
            );
        }
        let _ = writeln!(out, "\ndet_jx   {:.6e} m^9", m.det_jx);
        let _ = writeln!(out, "det_jq   {:.6e} m^12", m.det_jq);
        let _ = writeln!(out, "det_jx_n {:.6e}", m.det_jx_n);
        let b = s.band;
        let _ = writeln!(
            out,
            "\neigenvalues of J_nᵀJ_n (band [{:.6}, {}]):",
            b.low, b.high
        );
        let _ = writeln!(
            out,
            "  eig   {}   in band: {}",
            list(&m.eig),
            yes_no(m.in_band)
        );
        let _ = writeln!(
            out,
            "  eigt  {}   in band: {}",
            list(&m.eigt),
            yes_no(m.in_band_t)
        );
        let _ = writeln!(
            out,
            "  eigr  {}   in band: {}",
            list(&m.eigr),
            yes_no(m.in_band_r)
        );
        let _ = writeln!(out, "  cond  {:.6e}", m.cond);
        let _ = writeln!(
            out,
            "\nper DOF       fcap        fmax        vcap        vmax       stiff"
        );
        for i in 0..6 {
            let _ = writeln!(
                out,
                "{:>5}   {:>10.4e}  {:>10.4e}  {:>10.4e}  {:>10.4e}  {:>10.4e}",
                DOF_NAMES[i], m.fcap[i], m.fmax[i], m.vcap[i], m.vmax[i], m.stiff[i]
            );
        }
        let _ = writeln!(
            out,
            "units: fcap, fmax in N (x, y, z) or N·m (rx, ry, rz) per N·m of motor torque;\n       \
             vcap, vmax in m/s or rad/s per rad/s of motor speed; stiff in N/m or N·m/rad"
        );
        let _ = writeln!(
            out,
            "\nforce ellipsoid with zero platform torque (N per N·m), semi-axes and directions:"
        );
        for (k, name) in ["fe_min", "fe_mid", "fe_max"].iter().enumerate() {
            let d = m.fe_dir[k];
            let _ = writeln!(
                out,
                "  {name} {:>12.6e}  along ({:+.6}, {:+.6}, {:+.6})",
                m.fe[k], d.x, d.y, d.z
            );
        }
        let _ = writeln!(
            out,
            "6-D force ellipsoid semi-axes (singular values of J, SI): {}",
            list(&m.fe6)
        );
        let _ = writeln!(
            out,
            "6-D velocity ellipsoid semi-axes (their inverses):       {}",
            list(&m.ve6)
        );
        out
    }

    fn singular_chains(&self, m: &Metrics) -> Vec<usize> {
        (0..6)
            .filter(|&j| m.ti[j].abs() < self.settings.thresholds.ti)
            .map(|j| j + 1)
            .collect()
    }

    fn singular_chains_text(&self, m: &Metrics) -> String {
        let chains = self.singular_chains(m);
        if chains.is_empty() {
            String::new()
        } else {
            format!(" (serial: chains {chains:?})")
        }
    }

    /// The JSON object: the per-pose map row (its columns placed as the column table
    /// says: numbered families as arrays), then the chains near a serial singularity and
    /// Jx, Jq (diagonal), J in SI, row-major.
    pub fn json(&self) -> Value {
        let s = self.settings;
        let reachable = self.result.is_ok();
        let row = one_row(*self.pose, *self.result);
        let mut map = row_members(pose_table(), &row, 0, |c| match c.role {
            Role::Key => true,
            Role::Metric => reachable,
            Role::Dynamic => reachable && s.dynamics.is_some(),
        });
        let about = [
            ("robot", json!(self.robot.name)),
            ("mode", json!(self.mode.name())),
            ("length_mm", json!(to_mm(s.length))),
            ("band", json!([s.band.low, s.band.high])),
        ];
        for (key, value) in about {
            map.insert(key.into(), value);
        }
        match self.result {
            Err(why) => {
                map.insert("reason".into(), json!(why.to_string()));
            }
            Ok(m) => {
                map.insert("singular_chains".into(), json!(self.singular_chains(m)));
                if let Ok(ik) = solve_chains(self.robot, self.pose, self.mode) {
                    let jac = jacobians(self.robot, &ik);
                    let row_major = |m: nalgebra::Matrix6<f64>| -> Vec<f64> {
                        (0..36).map(|k| m[(k / 6, k % 6)]).collect()
                    };
                    map.insert("jx".into(), json!(row_major(jac.jx)));
                    map.insert("jq".into(), json!(jac.jq));
                    map.insert("j".into(), json!(row_major(jac.j())));
                }
            }
        }
        Value::Object(map)
    }
}

/// The readable result of forward kinematics.
pub fn fk_text(result: &Result<ForwardSolution, ForwardError>) -> String {
    match result {
        Ok(s) => format!(
            "pose  {}\nresidual {:.3e} mm (largest rod-length error), {} iterations, det_jx {:+.3e} m^9\n",
            pose_line(&s.pose),
            to_mm(s.residual),
            s.iterations,
            s.det_jx
        ),
        Err(e) => {
            let last = match e {
                ForwardError::Singular { pose, .. } | ForwardError::NotConverged { pose, .. } => {
                    pose
                }
            };
            format!("failed: {e}\nlast iterate: {}\n", pose_line(last))
        }
    }
}

/// Forward kinematics as JSON: `pose_mm_deg`, `residual_mm`, `iterations`, `det_jx`,
/// and, seen from the guess, `guess_det_jx`, `across_type_ii` (the signs differ) and
/// `path_crosses_type_ii_at` (fraction of the straight path, or null); or `error`.
pub fn fk_json(
    result: &Result<ForwardSolution, ForwardError>,
    side: Option<&crate::kinematics::TypeIiSide>,
) -> Value {
    match result {
        Ok(s) => json!({
            "converged": true,
            "pose_mm_deg": s.pose.to_mm_deg(),
            "residual_mm": to_mm(s.residual),
            "iterations": s.iterations,
            "det_jx": s.det_jx,
            "guess_det_jx": side.map(|d| d.guess_det_jx),
            "across_type_ii": side.map(|d| d.across()),
            "path_crosses_type_ii_at": side.and_then(|d| d.crossing),
        }),
        Err(e) => json!({ "converged": false, "error": e.to_string() }),
    }
}
