//! Built-in robots, by name.

use super::parametric::{Pairing, ParametricHexa};
use super::{CHAINS, Chain, Limits, Robot, Vec3, WorkingMode};
use crate::kinematics::inverse::solve_chains;
use crate::kinematics::limits::centred_mounting_axes;
use crate::kinematics::pose::Pose;
use crate::units::{deg, mm};
use std::f64::consts::PI;

/// Actuator stiffness assumed when a robot file gives none (N·m/rad). An assumption:
/// the paper gives no stiffness; this is the order of a geared servo motor.
pub const DEFAULT_ACTUATOR_STIFFNESS: f64 = 1.0e4;

/// Names accepted by [`preset`].
pub const PRESET_NAMES: &[&str] = &["paper", "stewartjs"];

/// The `paper` geometry of docs/model.md#presets.
pub fn paper_geometry() -> ParametricHexa {
    ParametricHexa {
        rb: mm(250.0),
        db: mm(200.0),
        rp: mm(100.0 / (2.0 * 3f64.sqrt())),
        dp: mm(100.0),
        l: mm(300.0),
        h: mm(500.0),
        tool: mm(100.0),
        pairing: Pairing::Direct,
    }
}

/// A built-in robot by name, or `None` when there is no such preset.
pub fn preset(name: &str) -> Option<Robot> {
    let geometry = match name {
        "paper" => paper_geometry(),
        "stewartjs" => return Some(stewartjs()),
        _ => return None,
    };
    Some(Robot {
        name: name.to_string(),
        chains: geometry.chains(),
        mode: WorkingMode::ElbowOut,
        limits: Limits::none(),
        actuator_stiffness: [DEFAULT_ACTUATOR_STIFFNESS; CHAINS],
        // Assumed, not the paper's: see `mass::PAPER_MASS_ASSUMPTION`.
        mass: Some(super::mass::paper_mass()),
    })
}

/// Base joint circle radius of `stewartjs` (mm).
const SJS_BASE_RADIUS_MM: f64 = 80.0;
/// Platform joint circle radius of `stewartjs` (mm).
const SJS_PLATFORM_RADIUS_MM: f64 = 50.0;
/// Horn (arm) length of `stewartjs` (mm).
const SJS_HORN_MM: f64 = 50.0;
/// Rod length of `stewartjs` (mm).
const SJS_ROD_MM: f64 = 130.0;
/// Half the angular spacing of the two joints of a pair, base and platform alike (rad):
/// `shaftDistance / 2 = anchorDistance / 2 = (20 mm / 80 mm) / 2`.
const SJS_HALF_SPACING: f64 = 0.125;

/// The six chains of `stewartjs`, in the world frame (m).
pub fn stewartjs_chains() -> [Chain; CHAINS] {
    std::array::from_fn(|i| {
        // Stewart.js `initCircular()`, leg i: pm = (-1)^i.
        let pm = if i % 2 == 0 { 1.0 } else { -1.0 };
        let phi_b = (i + i % 2) as f64 * PI / 3.0 + pm * SJS_HALF_SPACING;
        let phi_p = (1 + i - i % 2) as f64 * PI / 3.0 - pm * SJS_HALF_SPACING;
        let (sb, cb) = phi_b.sin_cos();
        let (sp, cp) = phi_p.sin_cos();
        // Positions in mm first, then SI, as a robot file gives them: `to_toml` then
        // writes these mm values back exactly.
        let ps = Vec3::new(
            mm(SJS_BASE_RADIUS_MM * cb),
            mm(SJS_BASE_RADIUS_MM * sb),
            0.0,
        );
        let bp = Vec3::new(
            mm(SJS_PLATFORM_RADIUS_MM * cp),
            mm(SJS_PLATFORM_RADIUS_MM * sp),
            0.0,
        );
        // The horn at θ = 0 is horizontal and tangent to the base circle, pointing
        // counterclockwise for even legs and clockwise for odd ones (his motorRotation
        // β = φ_B + π/2 + (i mod 2)·π): towards the side of the leg's platform joint.
        let r = Vec3::new(-sb, cb, 0.0) * pm;
        // e radial, signed so that e × r = −z: positive θ turns the horn downwards.
        let e = Vec3::new(cb, sb, 0.0) * -pm;
        Chain::new(ps, e, r, bp, mm(SJS_HORN_MM), mm(SJS_ROD_MM))
    })
}

/// The home height of Stewart.js (m): the platform's tool point above the base plane,
/// `T0 = sqrt(rod² + horn² − (P0x − B0x)² − (P0y − B0y)²)`, ≈ 126.845 mm.
pub fn stewartjs_home_height() -> f64 {
    let chain = &stewartjs_chains()[0];
    let d = chain.bp - chain.ps;
    let (rod, horn) = (mm(SJS_ROD_MM), mm(SJS_HORN_MM));
    (rod * rod + horn * horn - d.x * d.x - d.y * d.y).sqrt()
}

/// `stewartjs`: the rotary Stewart platform of Robert Eisele, "Inverse Kinematics of a
/// Stewart Platform" (raw.org, 2019), with the defaults of `initCircular()` in his
/// Stewart.js library (v1.0.1).
///
/// Published (his code's defaults): base joint circle of radius 80 mm with pairs centred
/// at 0°, 120°, 240° and the two joints of a pair at ±0.125 rad (`shaftDistance` 20 mm
/// of arc / 80 mm, halved) from the pair centre; platform joint circle of radius 50 mm
/// with pairs centred at 60°, 180°, 300° and joints at ±0.125 rad (his code divides
/// `anchorDistance` by the base radius, not the platform radius, so the platform pairs
/// are 6.25 mm of arc apart, not 10 mm; we do as his code does); horn 50 mm; rod 130 mm;
/// servo range ±90° (`servoRange`); each horn in the vertical plane tangent to the base
/// circle at its shaft, alternating direction from leg to leg; leg i from base joint i to
/// the platform joint it is crossed with (base 7.16° to platform 52.84°, base 112.84° to
/// platform 67.16°, and so on); the platform above the base, in his home pose at
/// T0 ≈ 126.845 mm with the tool point in the platform plane (bp has zero z).
///
/// Our conventions on top: chains 1..6 are his legs 0..5, going round counterclockwise
/// from the base joint at +7.16° (7.16°, 112.84°, 127.16°, 232.84°, 247.16°, 352.84°),
/// so the base pairs are chains (6, 1), (2, 3), (4, 5), unlike the parametric form;
/// e is radial (inwards for odd chain numbers, outwards for even ones) and r tangential,
/// with e × r = −z so that positive θ turns the horn downwards: our θ is minus his servo
/// angle α. At his home pose, the IK gives θ = −6.547° on all six chains in `elbow-in`
/// (his α = +6.547°: horns a little above horizontal) and θ = −141.956° in `elbow-out`,
/// so the preset's mode is `elbow-in`.
///
/// Assumed (not published): the mounting axes, centred on the rods at his home pose (he
/// models no joint cones); no cone or rod-diameter limit; the actuator stiffness
/// [`DEFAULT_ACTUATOR_STIFFNESS`] (hobby servos are far softer; set your own).
pub fn stewartjs() -> Robot {
    let range = Some((deg(-90.0), deg(90.0)));
    let mut robot = Robot {
        name: "stewartjs".to_string(),
        chains: stewartjs_chains(),
        mode: WorkingMode::ElbowIn,
        limits: Limits {
            theta: [range; CHAINS],
            ..Limits::none()
        },
        actuator_stiffness: [DEFAULT_ACTUATOR_STIFFNESS; CHAINS],
        mass: None,
    };
    let home = Pose::new(Vec3::new(0.0, 0.0, stewartjs_home_height()), Vec3::zeros());
    // The home pose is reachable (tests check it); should it ever not be, the mounting
    // axes keep their defaults rather than the preset failing.
    if let Ok(solution) = solve_chains(&robot, &home, robot.mode) {
        let (pa, pi) = centred_mounting_axes(&robot, &solution);
        robot.limits.pa_axis = pa.map(|v| v.normalize());
        robot.limits.pi_axis = pi.map(|v| v.normalize());
    }
    robot
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::to_deg;

    #[test]
    fn every_listed_preset_exists() {
        for name in PRESET_NAMES {
            assert_eq!(preset(name).map(|r| r.name), Some(name.to_string()));
        }
        assert!(preset("nope").is_none());
    }

    #[test]
    fn stewartjs_home_is_reachable_with_horns_near_horizontal() {
        let robot = stewartjs();
        assert!((stewartjs_home_height() - 0.126845).abs() < 1e-6);
        let home = Pose::new(Vec3::new(0.0, 0.0, stewartjs_home_height()), Vec3::zeros());
        let solution = solve_chains(&robot, &home, WorkingMode::ElbowIn).unwrap();
        for theta in solution.theta {
            assert!((to_deg(theta) + 6.5473).abs() < 1e-3, "{}", to_deg(theta));
        }
        let other = solve_chains(&robot, &home, WorkingMode::ElbowOut).unwrap();
        assert!(other.theta.iter().all(|t| to_deg(*t) < -90.0));
    }

    #[test]
    fn stewartjs_chains_follow_our_conventions() {
        for (j, chain) in stewartjs_chains().iter().enumerate() {
            assert!(
                (chain.er - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-15,
                "chain {}",
                j + 1
            );
            assert!(chain.e.dot(&chain.r).abs() < 1e-15);
            // The horn points towards the side of its platform joint.
            assert!(chain.r.dot(&(chain.bp - chain.ps)) > 0.0, "chain {}", j + 1);
        }
    }
}
