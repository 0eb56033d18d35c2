//! Mass properties for inverse dynamics (docs/model.md#mass-model): arms, rods, platform, an
//! optional payload, gravity and an external wrench at Pc. All SI (kg, m, kg·m², m/s²,
//! N, N·m).

use super::{CHAINS, Vec3};
use crate::units::mm;
use nalgebra::{Matrix3, Vector6};

/// The default gravity's magnitude (m/s²), docs/model.md#mass-model: the default gravity is
/// (0, 0, −9.81) in the world frame, whose z axis points up. Standard gravity (9.80665)
/// or a local value is set with the robot file's `gravity_m_s2`.
pub const DEFAULT_GRAVITY: f64 = 9.81;

/// One arm (the actuated link from Ps to Pa) and the motor that drives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmMass {
    /// Mass of the arm (kg).
    pub mass: f64,
    /// c_ml: distance of the arm's centre of mass from Ps along the arm, towards Pa (m).
    pub c_ml: f64,
    /// Moment of inertia of the arm about the axis through its centre of mass parallel to
    /// the actuator axis e (kg·m²). The arm's products of inertia with e are taken as zero
    /// (an arm symmetric about its plane of motion), so no other component enters.
    pub inertia: f64,
    /// Rotor inertia of the motor about its own shaft (kg·m²), on the motor side of the gear.
    pub rotor_inertia: f64,
    /// Gear ratio N (motor turns per arm turn): the rotor adds N²·J_m about e.
    pub gear_ratio: f64,
}

/// One rod (the passive link from Pa to Pi), a slender body with no spin about its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodMass {
    /// Mass of the rod (kg).
    pub mass: f64,
    /// c_mh: distance of the rod's centre of mass from Pa along the rod, towards Pi (m).
    pub c_mh: f64,
    /// Transverse moment of inertia about the centre of mass (kg·m²); the axial one is zero.
    pub inertia: f64,
}

/// A rigid body carried by the platform (the platform itself, or a payload).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidMass {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the platform frame, from Pc (m). For the platform this is Gp.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, platform axes (kg·m²), symmetric.
    pub inertia: Matrix3<f64>,
}

impl RigidMass {
    /// Nothing: zero mass and inertia.
    pub fn none() -> Self {
        RigidMass {
            mass: 0.0,
            com: Vec3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// `self` and `other` as one rigid body (parallel-axis theorem).
    pub fn combined(&self, other: &RigidMass) -> RigidMass {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return RigidMass::none();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |body: &RigidMass| {
            let d = body.com - com;
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * body.mass
        };
        RigidMass {
            mass,
            com,
            inertia: self.inertia + other.inertia + shift(self) + shift(other),
        }
    }
}

/// The mass model of a robot.
#[derive(Debug, Clone, PartialEq)]
pub struct MassModel {
    pub arms: [ArmMass; CHAINS],
    pub rods: [RodMass; CHAINS],
    pub platform: RigidMass,
    /// An optional payload fixed to the platform.
    pub payload: Option<RigidMass>,
    /// Gravity acceleration, world frame (m/s²); z is up, so it is normally (0, 0, −g).
    pub gravity: Vec3,
    /// External wrench applied to the platform by its surroundings, [f; m_Pc], world axes
    /// (N, N·m), the moment about Pc.
    pub external_wrench: Vector6<f64>,
    /// When the values are assumptions rather than a design's data, what they are.
    pub assumption: Option<String>,
}

impl MassModel {
    /// The platform with its payload, as one rigid body.
    pub fn carried(&self) -> RigidMass {
        match &self.payload {
            Some(payload) => self.platform.combined(payload),
            None => self.platform,
        }
    }

    /// The default gravity, (0, 0, −9.81) m/s² (docs/model.md#mass-model).
    pub fn default_gravity() -> Vec3 {
        Vec3::new(0.0, 0.0, -DEFAULT_GRAVITY)
    }
}

/// A diagonal inertia tensor.
pub fn principal_inertia(ixx: f64, iyy: f64, izz: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vec3::new(ixx, iyy, izz))
}

/// What the `paper` preset assumes (the paper gives no masses or inertias).
pub const PAPER_MASS_ASSUMPTION: &str = "assumed values, not the paper's (its masses and inertias are not in its text): \
aluminium arms 0.6 kg with c_ml = 120 mm and 4.5e-3 kg·m² about e; servo rotors 2e-5 kg·m² behind a 10:1 gear; \
carbon rods 0.15 kg with c_mh = 250 mm and 3.125e-3 kg·m² transverse; platform 0.5 kg at Gp = (0, 0, 80) mm \
with inertia diag(6e-4, 6e-4, 8e-4) kg·m²; no payload; gravity 9.81 m/s²; no external wrench";

/// The `paper` preset's mass model: documented assumptions, see [`PAPER_MASS_ASSUMPTION`].
/// Lengths are given in mm, as a robot file gives them.
pub fn paper_mass() -> MassModel {
    let arm = ArmMass {
        mass: 0.6,
        c_ml: mm(120.0),
        // A uniform 300 mm bar of 0.6 kg has m·l²/12 = 4.5e-3 kg·m² about its centre.
        inertia: 4.5e-3,
        rotor_inertia: 2.0e-5,
        gear_ratio: 10.0,
    };
    let rod = RodMass {
        mass: 0.15,
        c_mh: mm(250.0),
        // A uniform 500 mm tube of 0.15 kg: m·h²/12.
        inertia: 3.125e-3,
    };
    MassModel {
        arms: [arm; CHAINS],
        rods: [rod; CHAINS],
        platform: RigidMass {
            mass: 0.5,
            com: Vec3::new(0.0, 0.0, mm(80.0)),
            inertia: principal_inertia(6.0e-4, 6.0e-4, 8.0e-4),
        },
        payload: None,
        gravity: MassModel::default_gravity(),
        external_wrench: Vector6::zeros(),
        assumption: Some(PAPER_MASS_ASSUMPTION.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_body_keeps_mass_centre_and_inertia_about_any_point() {
        let a = RigidMass {
            mass: 2.0,
            com: Vec3::new(0.1, 0.0, 0.0),
            inertia: principal_inertia(1.0, 2.0, 3.0),
        };
        let b = RigidMass {
            mass: 1.0,
            com: Vec3::new(0.0, 0.3, -0.1),
            inertia: principal_inertia(0.5, 0.5, 0.2),
        };
        let c = a.combined(&b);
        assert_eq!(c.mass, 3.0);
        assert!((c.com * 3.0 - (a.com * 2.0 + b.com)).norm() < 1e-15);
        // Inertia about the origin, body by body and combined.
        let about_origin = |m: &RigidMass| {
            m.inertia
                + (Matrix3::identity() * m.com.norm_squared() - m.com * m.com.transpose()) * m.mass
        };
        assert!((about_origin(&c) - about_origin(&a) - about_origin(&b)).norm() < 1e-14);
    }
}
