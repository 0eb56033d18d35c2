//! Inverse and forward kinematics and the Jacobian, against independent computations.

use crate::common::{Rng, random_geometry, random_pose, reachable_poses};
use hexamap::kinematics::jacobian::jacobians;
use hexamap::kinematics::limits::segment_distance;
use hexamap::kinematics::pose::rotation_from_rpy;
use hexamap::kinematics::{
    ForwardError, ForwardOptions, Pose, Unreachable, forward_kinematics, inverse_kinematics,
    solve_chains,
};
use hexamap::metrics::{MetricSettings, evaluate};
use hexamap::robot::presets::preset;
use hexamap::robot::{Robot, Vec3, WorkingMode};
use nalgebra::{Matrix3, Matrix6, Rotation3};
use std::f64::consts::PI;

const MODES: [WorkingMode; 2] = [WorkingMode::ElbowOut, WorkingMode::ElbowIn];

fn paper() -> Robot {
    preset("paper").unwrap()
}

/// The pose moved by the small twist [dp; dω] (dω in world axes: R ← exp(dω)·R).
fn displaced(pose: &Pose, twist: &[f64; 6]) -> Pose {
    let omega = Vec3::new(twist[3], twist[4], twist[5]);
    let rotation = Rotation3::new(omega).matrix() * rotation_from_rpy(pose.rpy);
    Pose::from_rotation(
        pose.position + Vec3::new(twist[0], twist[1], twist[2]),
        &rotation,
    )
}

/// Finite difference of the inverse kinematics, column by column.
fn finite_difference_jacobian(robot: &Robot, pose: &Pose, mode: WorkingMode) -> Matrix6<f64> {
    // Fourth-order central difference: truncation error O(step⁴), rounding O(ε/step).
    let step = 1e-5;
    let theta_at = |c: usize, amount: f64| {
        let mut twist = [0.0; 6];
        twist[c] = amount;
        solve_chains(robot, &displaced(pose, &twist), mode)
            .unwrap()
            .theta
    };
    let mut j = Matrix6::zeros();
    for c in 0..6 {
        let (p1, m1) = (theta_at(c, step), theta_at(c, -step));
        let (p2, m2) = (theta_at(c, 2.0 * step), theta_at(c, -2.0 * step));
        for r in 0..6 {
            // Differences of angles taken modulo 2π: elbow-in angles sit near ±180°.
            let d = |a: f64, b: f64| (a - b + PI).rem_euclid(2.0 * PI) - PI;
            j[(r, c)] = (8.0 * d(p1[r], m1[r]) - d(p2[r], m2[r])) / (12.0 * step);
        }
    }
    j
}

fn max_relative_jacobian_error(robot: &Robot, mode: WorkingMode, count: usize, seed: u64) -> f64 {
    let mut worst = 0.0f64;
    for pose in reachable_poses(robot, mode, count, seed) {
        let ik = solve_chains(robot, &pose, mode).unwrap();
        let analytic = jacobians(robot, &ik).j();
        let numeric = finite_difference_jacobian(robot, &pose, mode);
        let error = (analytic - numeric).amax() / analytic.amax();
        worst = worst.max(error);
    }
    worst
}

#[test]
fn analytic_jacobian_matches_finite_differences_of_the_ik() {
    let random = random_geometry(42);
    for robot in [paper(), random] {
        for mode in MODES {
            let worst = max_relative_jacobian_error(&robot, mode, 1000, 1);
            eprintln!(
                "{} {}: max relative error of J over 1000 poses {worst:.2e}",
                robot.name,
                mode.name()
            );
            assert!(
                worst <= 1e-7,
                "{} {:?}: max relative error {worst:e}",
                robot.name,
                mode
            );
        }
    }
}

#[test]
fn the_papers_factor_two_fails_the_finite_difference_check() {
    // With the paper's Jq = diag(2 e·(l × h)) the Jacobian is half the true one.
    let robot = paper();
    let pose = Pose::from_mm_deg([20.0, -30.0, -420.0, 3.0, -2.0, 5.0]);
    let ik = solve_chains(&robot, &pose, WorkingMode::ElbowOut).unwrap();
    let mut jac = jacobians(&robot, &ik);
    jac.jq = jac.jq.map(|q| 2.0 * q);
    let numeric = finite_difference_jacobian(&robot, &pose, WorkingMode::ElbowOut);
    let error = (jac.j() - numeric).amax() / numeric.amax();
    eprintln!("with the paper's factor 2: relative error {error:.3}");
    assert!(error > 0.4, "factor-2 Jacobian error only {error}");
}

#[test]
fn ik_closes_every_chain_and_the_two_modes_differ() {
    let robot = random_geometry(7);
    for mode in MODES {
        for pose in reachable_poses(&robot, mode, 200, 3) {
            let ik = solve_chains(&robot, &pose, mode).unwrap();
            for (j, chain) in robot.chains.iter().enumerate() {
                let pa = chain.ps + chain.arm_direction(ik.theta[j]) * chain.l;
                let pi = pose.position + rotation_from_rpy(pose.rpy) * chain.bp;
                assert!(((pi - pa).norm() - chain.h).abs() < 1e-12);
                assert!((pa - ik.pa[j]).norm() < 1e-15);
            }
        }
    }
    let pose = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let out = solve_chains(&paper(), &pose, WorkingMode::ElbowOut)
        .unwrap()
        .theta;
    let inward = solve_chains(&paper(), &pose, WorkingMode::ElbowIn)
        .unwrap()
        .theta;
    for (a, b) in out.iter().zip(&inward) {
        assert!((a - b).abs() > 0.1);
    }
    // docs/model.md#working-modes: elbow out, all six θ ≈ 35.5° at Pc = (0, 0, −450 mm).
    for t in out {
        assert!((t.to_degrees() - 35.5).abs() < 0.05, "{}", t.to_degrees());
    }
}

#[test]
fn ik_of_fk_and_fk_of_ik_close() {
    for robot in [paper(), random_geometry(9)] {
        for mode in MODES {
            let mut rng = Rng::new(77);
            let mut other_assembly = 0;
            let poses = reachable_poses(&robot, mode, 300, 5);
            for pose in &poses {
                let theta = solve_chains(&robot, pose, mode).unwrap().theta;
                // Start 1 mm and 1° or less away from the answer.
                let guess = Pose::from_mm_deg(std::array::from_fn(|k| {
                    pose.to_mm_deg()[k] + rng.uniform(-1.0, 1.0)
                }));
                let fk = forward_kinematics(&robot, &theta, &guess, &ForwardOptions::default())
                    .unwrap_or_else(|e| panic!("FK from a guess 1 mm / 1° away failed: {e}"));
                assert!(fk.residual <= 1e-12 && fk.iterations < 20, "{fk:?}");
                // IK∘FK: whatever pose FK found closes the chains at these very angles.
                let back = solve_chains(&robot, &fk.pose, mode).unwrap().theta;
                for (a, b) in back.iter().zip(&theta) {
                    assert!((a - b).abs() < 1e-9, "IK of the FK pose: {a} vs {b}");
                }
                // FK∘IK: the pose we started from, unless FK went to another assembly
                // mode (two solutions close together, next to a parallel singularity).
                let dr = rotation_from_rpy(fk.pose.rpy).transpose() * rotation_from_rpy(pose.rpy);
                let (dp, dw) = (
                    (fk.pose.position - pose.position).norm(),
                    (dr - Matrix3::identity()).norm(),
                );
                if dp > 1e-6 {
                    other_assembly += 1;
                    continue;
                }
                assert!(dp < 1e-9 && dw < 1e-9, "pose off by {dp:e} m, {dw:e} rad");
            }
            assert!(
                other_assembly * 50 < poses.len(),
                "{other_assembly} poses went to another assembly mode"
            );
        }
    }
}

#[test]
fn fk_converges_from_the_home_pose_over_the_workspace() {
    let robot = paper();
    let home = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let mut solved = 0;
    let poses = reachable_poses(&robot, WorkingMode::ElbowOut, 200, 8);
    for pose in &poses {
        let theta = solve_chains(&robot, pose, WorkingMode::ElbowOut)
            .unwrap()
            .theta;
        if let Ok(fk) = forward_kinematics(&robot, &theta, &home, &ForwardOptions::default()) {
            // From far away FK may land on another assembly mode, where a chain sits on
            // its other IK branch: what must hold is that every rod closes at θ.
            let rotation = rotation_from_rpy(fk.pose.rpy);
            for (j, chain) in robot.chains.iter().enumerate() {
                let pa = chain.ps + chain.arm_direction(theta[j]) * chain.l;
                let pi = fk.pose.position + rotation * chain.bp;
                assert!(
                    ((pi - pa).norm() - chain.h).abs() < 1e-12,
                    "chain {} does not close",
                    j + 1
                );
            }
            let back = solve_chains(&robot, &fk.pose, WorkingMode::ElbowOut)
                .unwrap()
                .theta;
            if back.iter().zip(&theta).all(|(a, b)| (a - b).abs() < 1e-9) {
                solved += 1;
            }
        }
    }
    assert!(
        solved > 150,
        "only {solved} of 200 came back to the elbow-out pose from home"
    );
}

#[test]
fn fk_reports_failure_for_angles_no_pose_can_take() {
    // All arms horizontal: the arm tips are 523 mm from the centred platform joints,
    // more than the 500 mm rods; no pose closes the six chains.
    let robot = paper();
    let home = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let options = ForwardOptions {
        max_iterations: 60,
        ..Default::default()
    };
    match forward_kinematics(&robot, &[0.0; 6], &home, &options) {
        Err(ForwardError::NotConverged { residual, .. }) => assert!(residual > 1e-3),
        Err(ForwardError::Singular { .. }) => {}
        Ok(fk) => panic!("converged to an impossible pose {fk:?}"),
    }
}

#[test]
fn paper_preset_is_symmetric_under_a_120_degree_turn() {
    let robot = paper();
    let turn = Rotation3::from_axis_angle(&Vec3::z_axis(), 120f64.to_radians());
    for mode in MODES {
        for pose in reachable_poses(&robot, mode, 200, 11) {
            // The whole robot turns into itself, so the platform's orientation is
            // conjugated, R' = Rz·R·Rzᵀ, while its position turns.
            let rotation = turn.matrix() * rotation_from_rpy(pose.rpy) * turn.matrix().transpose();
            let turned = Pose::from_rotation(turn * pose.position, &rotation);
            let a = solve_chains(&robot, &pose, mode).unwrap().theta;
            let b = solve_chains(&robot, &turned, mode).unwrap().theta;
            for j in 0..6 {
                // Pair k goes to pair k + 1: chain j takes the angle chain j − 2 had.
                let from = (j + 4) % 6;
                assert!(
                    (b[j] - a[from]).abs() < 1e-12,
                    "chain {}: {} vs {}",
                    j + 1,
                    b[j],
                    a[from]
                );
            }
        }
    }
}

#[test]
fn det_jx_changes_sign_on_the_fig3_path_between_150_and_200_mm() {
    let robot = paper();
    let settings = MetricSettings::for_robot(&robot);
    let det = |x: f64| {
        let pose = Pose::from_mm_deg([x, 0.0, -350.0, 0.0, 0.0, 0.0]);
        evaluate(&robot, &pose, robot.mode, &settings)
            .unwrap()
            .det_jx
    };
    let mut signs = Vec::new();
    for k in 0..=200 {
        signs.push(det(k as f64).signum());
    }
    let changes: Vec<usize> = (1..signs.len())
        .filter(|&k| signs[k] != signs[k - 1])
        .collect();
    assert_eq!(changes.len(), 1, "sign changes at {changes:?}");
    assert!((150..=200).contains(&changes[0]));
    assert!(det(0.0) > 0.0 && det(200.0) < 0.0);
}

#[test]
fn transmission_index_vanishes_at_the_workspace_boundary() {
    let robot = paper();
    let mode = robot.mode;
    let at = |x: f64| Pose::from_mm_deg([x, 30.0, -350.0, 0.0, 0.0, 0.0]);
    // Bisect the reachability boundary along x.
    let (mut inside, mut outside) = (0.0, 1000.0);
    assert!(solve_chains(&robot, &at(inside), mode).is_ok());
    assert!(solve_chains(&robot, &at(outside), mode).is_err());
    for _ in 0..80 {
        let mid = 0.5 * (inside + outside);
        if solve_chains(&robot, &at(mid), mode).is_ok() {
            inside = mid
        } else {
            outside = mid
        }
    }
    let Err(Unreachable::NoSolution { chain, .. }) = solve_chains(&robot, &at(outside), mode)
    else {
        panic!("expected a chain with no solution");
    };
    let settings = MetricSettings::for_robot(&robot);
    let mut last = f64::INFINITY;
    for gap_mm in [1.0, 1e-2, 1e-4, 1e-6, 1e-8] {
        let ti = evaluate(&robot, &at(inside - gap_mm), mode, &settings)
            .unwrap()
            .ti[chain - 1]
            .abs();
        assert!(
            ti < last,
            "|ti{chain}| does not decrease towards the boundary"
        );
        last = ti;
    }
    assert!(
        last < 1e-4,
        "|ti{chain}| = {last} at 1e-8 mm from the boundary"
    );
}

#[test]
fn limits_reject_poses_and_name_the_chain() {
    let mut robot = paper();
    let pose = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let theta = solve_chains(&robot, &pose, WorkingMode::ElbowOut)
        .unwrap()
        .theta[0];
    robot.limits.theta[2] = Some((theta + 0.01, 1.0));
    match inverse_kinematics(&robot, &pose, WorkingMode::ElbowOut) {
        Err(e @ Unreachable::ActuatorLimit { chain: 3, .. }) => {
            assert_eq!(e.status(), "theta_limit_chain3")
        }
        other => panic!("{other:?}"),
    }
    robot.limits.theta[2] = None;
    // The two rods of a base pair are the closest ones that do not share a platform joint.
    let ik = solve_chains(&robot, &pose, WorkingMode::ElbowOut).unwrap();
    let gap = segment_distance(ik.pa[0], ik.pi[0], ik.pa[1], ik.pi[1]);
    robot.limits.rod_diameter = Some(gap * 1.01);
    match inverse_kinematics(&robot, &pose, WorkingMode::ElbowOut) {
        Err(Unreachable::RodInterference {
            chains: (1, 2),
            distance,
            ..
        }) => assert!((distance - gap).abs() < 1e-15),
        other => panic!("{other:?}"),
    }
    // Rods 2 and 3 share a platform joint (the paper's triangle): that contact is not a clash.
    robot.limits.rod_diameter = Some(gap * 0.99);
    assert!(inverse_kinematics(&robot, &pose, WorkingMode::ElbowOut).is_ok());
}

#[test]
fn cone_limits_measure_the_angle_to_the_mounting_axis() {
    use hexamap::kinematics::limits::{
        centred_mounting_axes, cone_angle_at_arm, cone_angle_at_platform,
    };
    let mut robot = paper();
    let home = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let ik = solve_chains(&robot, &home, WorkingMode::ElbowOut).unwrap();
    let (pa, pi) = centred_mounting_axes(&robot, &ik);
    robot.limits.pa_axis = pa;
    robot.limits.pi_axis = pi;
    for j in 0..6 {
        assert!(cone_angle_at_arm(&robot, &ik, j) < 1e-7);
        assert!(cone_angle_at_platform(&robot, &ik, j) < 1e-7);
    }
    // Tilt the platform by 10° about x: the platform-joint angle grows by about that much
    // for chains whose rod is not along x.
    let tilted = Pose::from_mm_deg([0.0, 0.0, -450.0, 10.0, 0.0, 0.0]);
    let ik = solve_chains(&robot, &tilted, WorkingMode::ElbowOut).unwrap();
    let largest = (0..6)
        .map(|j| cone_angle_at_platform(&robot, &ik, j))
        .fold(0.0, f64::max);
    assert!(
        largest.to_degrees() > 5.0 && largest.to_degrees() < 20.0,
        "{}",
        largest.to_degrees()
    );
    robot.limits.cone_pi = Some(5f64.to_radians());
    assert!(matches!(
        inverse_kinematics(&robot, &tilted, WorkingMode::ElbowOut),
        Err(Unreachable::ConeAtPlatform { .. })
    ));
    assert!(inverse_kinematics(&robot, &home, WorkingMode::ElbowOut).is_ok());
    let _ = random_pose;
}

/// A wider `paper`: the base joints on a 400 mm circle, the platform's on 150 mm.
fn wider() -> Robot {
    let mut geometry = hexamap::robot::presets::paper_geometry();
    geometry.rb = 0.4;
    geometry.rp = 0.15;
    let mut robot = paper();
    robot.name = "wider".into();
    robot.chains = geometry.chains();
    robot
}

#[test]
fn fk_from_home_returns_the_pose_of_the_home_assembly_mode_and_warns_exactly_when_across() {
    use hexamap::kinematics::{Start, TypeIiSide, forward_kinematics_from};
    // The paper robot in the box of `reachable_poses` (about a quarter of it across
    // det_jx = 0 from home), the wider one in a box about its home pose.
    for (robot, seed, about_home) in [(paper(), 8, false), (wider(), 13, true)] {
        let mode = robot.mode;
        let home = hexamap::metrics::home::home_pose(&robot, mode).unwrap();
        let start = Start {
            pose: home,
            theta: solve_chains(&robot, &home, mode).unwrap().theta,
        };
        let det_at = |pose: &Pose| {
            let ik = solve_chains(&robot, pose, mode).unwrap();
            jacobians(&robot, &ik).jx.determinant()
        };
        let home_side = det_at(&home).signum();
        let mut rng = Rng::new(seed);
        let z = 1e3 * home.position.z;
        let mut poses = if about_home {
            Vec::new()
        } else {
            reachable_poses(&robot, mode, 200, seed)
        };
        while poses.len() < 200 {
            let pose = random_pose(&mut rng, 150.0, (z - 125.0, z + 125.0), 20.0);
            if solve_chains(&robot, &pose, mode).is_ok() {
                poses.push(pose);
            }
        }
        let (mut same_side, mut returned, mut warned, mut failed) = (0, 0, 0, 0);
        let mut plain_across = 0;
        for pose in &poses {
            let theta = solve_chains(&robot, pose, mode).unwrap().theta;
            let options = ForwardOptions::default();
            let plain = forward_kinematics(&robot, &theta, &home, &options);
            plain_across += plain.is_ok_and(|p| p.det_jx.signum() != home_side) as usize;
            let Ok(fk) = forward_kinematics_from(&robot, &theta, &[start], &options) else {
                failed += 1;
                continue;
            };
            // Every answer closes the rods at θ.
            let back = solve_chains(&robot, &fk.pose, mode).map(|ik| ik.theta);
            let side = TypeIiSide::of(&robot, mode, &home, &theta, &fk);
            assert_eq!(side.guess_det_jx.signum(), home_side);
            let message = side.message().unwrap_or_default();
            let warning = message.starts_with("warning:");
            assert_eq!(warning, fk.det_jx.signum() != home_side, "{message}");
            assert_eq!(warning, message.contains("across a type II singularity"));
            warned += warning as usize;
            if det_at(pose).signum() == home_side {
                same_side += 1;
                let off = (fk.pose.position - pose.position).norm();
                if off < 1e-9 {
                    returned += 1;
                    let back = back.unwrap();
                    assert!(back.iter().zip(&theta).all(|(a, b)| (a - b).abs() < 1e-9));
                    assert!(message.is_empty(), "{message}");
                }
            }
        }
        eprintln!(
            "{}: {same_side} of 200 poses on the home side of det_jx = 0, {returned} of them came back; \
             {warned} answers across, each warned; {failed} did not converge; \
             plain Newton from home went across for {plain_across}",
            robot.name
        );
        assert!(same_side >= 100, "{same_side}");
        assert!(
            returned * 100 >= same_side * 97,
            "{returned} of {same_side}"
        );
        assert!(failed * 20 <= poses.len(), "{failed} failed");
        assert!(warned <= plain_across, "{warned} > {plain_across}");
    }
}

#[test]
fn an_unreachable_chain_reports_the_gap_between_the_rods_sphere_and_the_arms_circle() {
    // Independently: the arm tip's circle sampled finely, the gap is the smallest
    // | |Pa(θ) − Pi| − h | over it (zero would mean the rod reaches).
    let robot = paper();
    let mut rng = Rng::new(31);
    let (mut short, mut long) = (0, 0);
    for _ in 0..4000 {
        let pose = random_pose(&mut rng, 900.0, (-1400.0, 600.0), 60.0);
        let Err(Unreachable::NoSolution { chain, excess }) =
            solve_chains(&robot, &pose, WorkingMode::ElbowOut)
        else {
            continue;
        };
        let c = &robot.chains[chain - 1];
        let pi = pose.position + rotation_from_rpy(pose.rpy) * c.bp;
        let samples = 20_000;
        let (mut nearest, mut farthest) = (f64::INFINITY, 0.0f64);
        for k in 0..samples {
            let theta = 2.0 * PI * k as f64 / samples as f64;
            let d = (c.ps + c.arm_direction(theta) * c.l - pi).norm();
            nearest = nearest.min(d);
            farthest = farthest.max(d);
        }
        let gap = if nearest > c.h {
            short += 1;
            nearest - c.h
        } else {
            long += 1;
            c.h - farthest
        };
        // The sampled circle's points lie within l·(π/samples)²/2 of its true extremes.
        assert!(
            (gap - excess).abs() < 1e-6,
            "chain {chain}: reported {excess} m, sampled {gap} m"
        );
        let text = Unreachable::NoSolution { chain, excess }.to_string();
        assert!(
            text.contains(&format!(
                "misses the arm's circle by {:.6} mm",
                excess * 1e3
            )),
            "{text}"
        );
    }
    eprintln!("{short} rods too short, {long} too long");
    assert!(short > 50 && long > 5, "{short} short, {long} long");
}
