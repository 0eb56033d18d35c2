//! The parametric Hexa of docs/model.md#parametric-form: three pairs of chains at 90°, 210° and 330°.

use super::{CHAINS, Chain, Vec3};

/// How the two chains of a base pair meet the platform.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pairing {
    /// Both chains of base pair k go to platform pair k (the paper's Hexa).
    Direct,
    /// The classic rotary Stewart layout: platform pairs sit 60° from the base pairs,
    /// and each chain goes to the nearest joint of the neighbouring platform pair
    /// (chain 2k+2, on the +t_k side, to the −t side of the platform pair at α_k + 60°;
    /// chain 2k+1 to the +t side of the one at α_k − 60°).
    Crossed,
}

impl Pairing {
    pub fn name(self) -> &'static str {
        match self {
            Pairing::Direct => "direct",
            Pairing::Crossed => "crossed",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "direct" => Some(Pairing::Direct),
            "crossed" => Some(Pairing::Crossed),
            _ => None,
        }
    }
}

/// The parametric form, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParametricHexa {
    /// R_b: distance from the base centre to the middle of a base pair (m).
    pub rb: f64,
    /// d_b: distance between the two actuated joints of a pair (m).
    pub db: f64,
    /// R_p: distance from the platform centre to the middle of a platform pair (m).
    pub rp: f64,
    /// d_p: distance between the two platform joints of a pair (m).
    pub dp: f64,
    /// Arm length l (m).
    pub l: f64,
    /// Rod length h (m).
    pub h: f64,
    /// Height of the platform plane above the tool point Pc (m).
    pub tool: f64,
    pub pairing: Pairing,
}

/// Radial and tangential unit vectors of the horizontal direction at angle `alpha`.
fn radial_tangential(alpha: f64) -> (Vec3, Vec3) {
    let (s, c) = alpha.sin_cos();
    (Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0))
}

impl ParametricHexa {
    /// The six chains, numbered as in docs/model.md#parametric-form (chain 2k+1 has s = −1, 2k+2 has s = +1).
    pub fn chains(&self) -> [Chain; CHAINS] {
        std::array::from_fn(|j| {
            let k = j / 2;
            let s = if j % 2 == 0 { -1.0 } else { 1.0 };
            let alpha = (90.0 + 120.0 * k as f64).to_radians();
            let (r_k, t_k) = radial_tangential(alpha);
            let ps = r_k * self.rb + t_k * (s * self.db / 2.0);
            let lift = Vec3::new(0.0, 0.0, self.tool);
            let bp = match self.pairing {
                Pairing::Direct => r_k * self.rp + t_k * (s * self.dp / 2.0) + lift,
                Pairing::Crossed => {
                    let beta = alpha + s * 60f64.to_radians();
                    let (r_b, t_b) = radial_tangential(beta);
                    r_b * self.rp + t_b * (-s * self.dp / 2.0) + lift
                }
            };
            Chain::new(ps, t_k, r_k, bp, self.l, self.h)
        })
    }
}
