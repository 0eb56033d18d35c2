//! The text and JSON reports of `hexamap dynamics` for one state. Edge units: pose in mm
//! and degrees, twist in mm/s and deg/s, twist rate in mm/s² and deg/s²; forces in N,
//! moments and torques in N·m, every vector in world axes.

use crate::dynamics::{Dynamics, DynamicsError, Twist};
use crate::kinematics::Pose;
use crate::robot::mass::MassModel;
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use crate::units::{deg, mm, to_deg, to_mm};
use serde_json::{Value, json};
use std::fmt::Write;

/// A twist or twist rate from edge units (mm and degrees per s or s²) to SI.
pub fn twist_from_edge(values: [f64; 6]) -> Twist {
    Twist::new(
        mm(values[0]),
        mm(values[1]),
        mm(values[2]),
        deg(values[3]),
        deg(values[4]),
        deg(values[5]),
    )
}

fn twist_to_edge(t: &Twist) -> [f64; 6] {
    [
        to_mm(t[0]),
        to_mm(t[1]),
        to_mm(t[2]),
        to_deg(t[3]),
        to_deg(t[4]),
        to_deg(t[5]),
    ]
}

/// One state's inputs and results.
pub struct DynamicsReport<'a> {
    pub robot: &'a Robot,
    pub mass: &'a MassModel,
    pub pose: &'a Pose,
    pub mode: WorkingMode,
    pub twist: &'a Twist,
    pub rate: &'a Twist,
    pub result: &'a Result<Dynamics, DynamicsError>,
    /// The virtual-work torques, when asked for (`--check`).
    pub check: Option<&'a Result<[f64; CHAINS], DynamicsError>>,
}

fn v3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// `x` without a "-0.0000" for tiny negatives (display only).
fn clean(x: f64) -> f64 {
    if x.abs() < 5e-7 { 0.0 } else { x }
}

fn vec_text(v: &Vec3) -> String {
    format!(
        "[{:10.4}, {:10.4}, {:10.4}]",
        clean(v.x),
        clean(v.y),
        clean(v.z)
    )
}

impl DynamicsReport<'_> {
    /// Largest |τ_NE − τ_VW| over the largest |τ_VW|, when both are there.
    pub fn check_difference(&self) -> Option<f64> {
        let (Ok(d), Some(Ok(vw))) = (self.result, self.check) else {
            return None;
        };
        let scale = vw.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let diff = (0..CHAINS).fold(0.0f64, |a, j| a.max((d.chains[j].tau - vw[j]).abs()));
        Some(if scale > 0.0 { diff / scale } else { diff })
    }

    pub fn text(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "Robot `{}`, working mode {}; inverse dynamics by Newton-Euler",
            self.robot.name,
            self.mode.name()
        );
        if let Some(note) = &self.mass.assumption {
            let _ = writeln!(out, "Mass model: ASSUMPTION: {note}");
        }
        let p = self.pose.to_mm_deg();
        let _ = writeln!(
            out,
            "Pose x, y, z (mm), roll, pitch, yaw (deg): {p:?}\nTwist v (mm/s), ω (deg/s), world axes: {:?}\nTwist rate (mm/s², deg/s²): {:?}",
            twist_to_edge(self.twist),
            twist_to_edge(self.rate)
        );
        let g = self.mass.gravity;
        let w = &self.mass.external_wrench;
        let _ = writeln!(
            out,
            "Gravity [{}, {}, {}] m/s²; external wrench at Pc f = [{}, {}, {}] N, m = [{}, {}, {}] N·m",
            g.x, g.y, g.z, w[0], w[1], w[2], w[3], w[4], w[5]
        );
        let d = match self.result {
            Ok(d) => d,
            Err(e) => {
                let _ = writeln!(out, "status: {} ({e})", e.status());
                return out;
            }
        };
        let _ = writeln!(
            out,
            "\nActuators (tau on the arm about e, joint side of the gear, rotor included)"
        );
        let _ = writeln!(
            out,
            "chain | {:>10} | {:>12} | {:>13} | {:>11} | {:>13}",
            "θ (deg)", "θ̇ (deg/s)", "θ̈ (deg/s²)", "tau (N·m)", "motor (N·m)"
        );
        for (j, c) in d.chains.iter().enumerate() {
            let _ = writeln!(
                out,
                "{:^5} | {:>10.4} | {:>12.4} | {:>13.4} | {:>11.5} | {:>13.6}",
                j + 1,
                clean(to_deg(c.theta)),
                clean(to_deg(c.theta_dot)),
                clean(to_deg(c.theta_ddot)),
                clean(c.tau),
                clean(c.tau_motor)
            );
        }
        let _ = writeln!(
            out,
            "\nJoint forces (N) and bearing moments (N·m), world axes, on the body named second"
        );
        for (j, c) in d.chains.iter().enumerate() {
            let _ = writeln!(
                out,
                "chain {}: f_b rod->platform at Pi {} |{:.4}|\n         f_c arm->rod at Pa     {} |{:.4}|\n         f_a ground->arm at Ps  {} |{:.4}|\n         m_a ground->arm (⊥ e)  {} |{:.4}|",
                j + 1,
                vec_text(&c.f_b),
                c.f_b.norm(),
                vec_text(&c.f_c),
                c.f_c.norm(),
                vec_text(&c.f_a),
                c.f_a.norm(),
                vec_text(&c.m_a),
                c.m_a.norm()
            );
        }
        if let Some(check) = self.check {
            match check {
                Ok(vw) => {
                    let _ = writeln!(
                        out,
                        "\nCheck by virtual work, tau (N·m): {:?}\nlargest difference from Newton-Euler: {:e} (relative)",
                        vw,
                        self.check_difference().unwrap_or(f64::NAN)
                    );
                }
                Err(e) => {
                    let _ = writeln!(out, "\nCheck by virtual work failed: {e}");
                }
            }
        }
        out
    }

    pub fn json(&self) -> Value {
        let mut root = json!({
            "robot": self.robot.name,
            "mode": self.mode.name(),
            "mass_assumption": self.mass.assumption,
            "pose_mm_deg": self.pose.to_mm_deg(),
            "twist_mm_s_deg_s": twist_to_edge(self.twist),
            "twist_rate_mm_s2_deg_s2": twist_to_edge(self.rate),
            "gravity_m_s2": v3(&self.mass.gravity),
            "wrench_n_nm": self.mass.external_wrench.as_slice(),
        });
        match self.result {
            Err(e) => {
                root["status"] = json!(e.status());
                root["message"] = json!(e.to_string());
            }
            Ok(d) => {
                root["status"] = json!("ok");
                root["tau_nm"] = json!(d.tau());
                let chains: Vec<Value> = d
                    .chains
                    .iter()
                    .enumerate()
                    .map(|(j, c)| {
                        json!({
                            "chain": j + 1,
                            "theta_deg": to_deg(c.theta),
                            "theta_dot_deg_s": to_deg(c.theta_dot),
                            "theta_ddot_deg_s2": to_deg(c.theta_ddot),
                            "tau_nm": c.tau,
                            "tau_motor_nm": c.tau_motor,
                            "f_b_n": v3(&c.f_b),
                            "f_c_n": v3(&c.f_c),
                            "f_a_n": v3(&c.f_a),
                            "m_a_nm": v3(&c.m_a),
                            "v_pi_m_s": v3(&c.v_pi),
                            "a_pi_m_s2": v3(&c.a_pi),
                            "v_pa_m_s": v3(&c.v_pa),
                            "a_pa_m_s2": v3(&c.a_pa),
                            "omega_rod_rad_s": v3(&c.omega_rod),
                            "alpha_rod_rad_s2": v3(&c.alpha_rod),
                            "v_g_arm_m_s": v3(&c.v_g_arm),
                            "a_g_arm_m_s2": v3(&c.a_g_arm),
                            "v_g_rod_m_s": v3(&c.v_g_rod),
                            "a_g_rod_m_s2": v3(&c.a_g_rod),
                        })
                    })
                    .collect();
                root["chains"] = json!(chains);
                root["v_gp_m_s"] = json!(v3(&d.v_gp));
                root["a_gp_m_s2"] = json!(v3(&d.a_gp));
            }
        }
        if let Some(check) = self.check {
            root["check"] = match check {
                Ok(vw) => json!({
                    "method": "virtual work",
                    "tau_nm": vw,
                    "max_relative_difference": self.check_difference(),
                }),
                Err(e) => json!({"method": "virtual work", "status": e.status()}),
            };
        }
        root
    }
}
