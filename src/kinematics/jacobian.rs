//! The velocity equation Jx·ẋ = Jq·q̇ and the Jacobian J = Jq⁻¹·Jx (docs/model.md#jacobians),
//! without the paper's factor 2 in Jq. ẋ = [v_Pc; ω] in world axes.

use crate::kinematics::IkSolution;
use crate::robot::{CHAINS, Robot};
use nalgebra::Matrix6;

/// Jx (rows [h_jᵀ, (b_j × h_j)ᵀ], SI: m and m²) and the diagonal of Jq
/// (e_j·(l_j × h_j), m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobians {
    pub jx: Matrix6<f64>,
    pub jq: [f64; CHAINS],
}

impl Jacobians {
    /// J = Jq⁻¹·Jx: q̇ = J·ẋ (rad/s per m/s in the first three columns, rad/s per rad/s
    /// in the last three).
    pub fn j(&self) -> Matrix6<f64> {
        let mut j = self.jx;
        for (r, jq) in self.jq.iter().enumerate() {
            j.row_mut(r).scale_mut(1.0 / jq);
        }
        j
    }
}

/// Jx and Jq at a solved pose.
pub fn jacobians(robot: &Robot, ik: &IkSolution) -> Jacobians {
    let (rows, jq) = jacobian_rows(robot, ik);
    Jacobians {
        jx: Matrix6::from_fn(|r, c| rows[r][c]),
        jq,
    }
}

/// Jx by rows and the diagonal of Jq, as plain arrays (for the metrics' hot path).
#[inline]
pub fn jacobian_rows(robot: &Robot, ik: &IkSolution) -> ([[f64; 6]; CHAINS], [f64; CHAINS]) {
    let mut rows = [[0.0; 6]; CHAINS];
    let mut jq = [0.0; CHAINS];
    for j in 0..CHAINS {
        let h = ik.h[j];
        let m = ik.b[j].cross(&h);
        rows[j] = [h.x, h.y, h.z, m.x, m.y, m.z];
        jq[j] = robot.chains[j].e.dot(&ik.l[j].cross(&h));
    }
    (rows, jq)
}
