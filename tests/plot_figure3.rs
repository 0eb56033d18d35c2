//! The paper's Fig. 3 pictures: the drawn robot and force ellipsoids against independent
//! formulations, and the pictures of the path study.

mod common;

use hexamap::jacobian::jacobians;
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::metrics::MetricSettings;
use hexamap::plot::robot::{ForceEllipsoid, Part, RobotPoints, View};
use hexamap::robot::presets::preset;
use hexamap::robot::{CHAINS, Vec3};
use nalgebra::{Matrix2, Matrix3, SymmetricEigen};

/// Poses along the Fig. 3 path and a few random reachable ones.
fn poses() -> Vec<Pose> {
    let robot = preset("paper").unwrap();
    let mut poses: Vec<Pose> = [0.0, 60.0, 120.0, 180.0, 199.0]
        .iter()
        .map(|&x| Pose::from_mm_deg([x, 0.0, -350.0, 0.0, 0.0, 0.0]))
        .collect();
    poses.extend(common::reachable_poses(&robot, robot.mode, 20, 7));
    poses
}

/// M = the top-left 3×3 block of (JᵀJ)⁻¹, from the library's Jacobian and a plain
/// nalgebra inverse (not the metrics' QR and Jacobi path).
fn m_matrix(pose: &Pose) -> Matrix3<f64> {
    let robot = preset("paper").unwrap();
    let ik = solve_chains(&robot, pose, robot.mode).unwrap();
    let j = jacobians(&robot, &ik).j();
    let inv = (j.transpose() * j).try_inverse().unwrap();
    inv.fixed_view::<3, 3>(0, 0).into_owned()
}

#[test]
fn drawn_points_close_every_chain() {
    let robot = preset("paper").unwrap();
    for pose in poses() {
        let p = RobotPoints::at(&robot, &pose, robot.mode).unwrap();
        for j in 0..CHAINS {
            let c = &robot.chains[j];
            assert!(((p.pa[j] - p.ps[j]).norm() - c.l).abs() < 1e-12, "arm {j}");
            assert!(((p.pi[j] - p.pa[j]).norm() - c.h).abs() < 1e-12, "rod {j}");
            // Pi is where the platform carries it.
            let pi = pose.position + pose.rotation() * c.bp;
            assert!((p.pi[j] - pi).norm() < 1e-12);
        }
        // The drawn arm and rod strokes are these very points.
        for s in p.segments(0.05) {
            match s.part {
                Part::Rod => {
                    let h = robot.chains[s.chain - 1].h;
                    assert!(((s.to - s.from).norm() - h).abs() < 1e-12);
                }
                Part::Arm => {
                    let l = robot.chains[s.chain - 1].l;
                    assert!(((s.to - s.from).norm() - l).abs() < 1e-12);
                }
                _ => {}
            }
        }
    }
}

#[test]
fn semi_axes_and_directions_are_the_eigen_decomposition_of_m() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    for pose in poses() {
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        let m = m_matrix(&pose);
        let eig = SymmetricEigen::new(m);
        let mut want: Vec<f64> = eig.eigenvalues.iter().map(|l| 1.0 / l.sqrt()).collect();
        want.sort_by(f64::total_cmp);
        for k in 0..3 {
            let rel = (e.semi_axes[k] - want[k]).abs() / want[k];
            assert!(rel < 1e-8, "fe{k}: {} vs {}", e.semi_axes[k], want[k]);
            // M d = d / fe²: each direction is an eigenvector with the matching value.
            let d = e.directions[k];
            let residual = m * d - d / e.semi_axes[k].powi(2);
            assert!(residual.norm() * e.semi_axes[k].powi(2) < 1e-7, "dir{k}");
        }
        // And the axes rebuild M.
        assert!((e.shape_matrix() - m).norm() / m.norm() < 1e-8);
    }
}

#[test]
fn ellipsoid_points_satisfy_ft_m_f_equal_one() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let mut rng = common::Rng::new(3);
    for pose in poses() {
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        let m = m_matrix(&pose);
        let mut forces: Vec<Vec3> = e.principal_ellipses(48).into_iter().flatten().collect();
        forces.extend((0..50).map(|_| e.force(rng.unit_vector())));
        for f in forces {
            let q = (f.transpose() * m * f)[0];
            assert!((q - 1.0).abs() < 1e-7, "fᵀMf = {q}");
        }
        // Drawing scales about Pc.
        let f = e.force(Vec3::x());
        assert!((e.drawn(f, 0.02) - pose.position - f * 0.02).norm() < 1e-15);
    }
}

#[test]
fn outline_bounds_and_touches_the_projected_ellipsoid() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let view = View::default();
    let mut rng = common::Rng::new(11);
    for pose in poses() {
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        let scale = 0.02;
        let outline = e.outline(&view, scale, 360);
        // The outline's own shape matrix, from its points: S = 2·mean(w wᵀ).
        let c = view.project(e.centre);
        let s: Matrix2<f64> = outline
            .iter()
            .map(|&(x, y)| {
                let w = nalgebra::Vector2::new(x - c.0, y - c.1);
                w * w.transpose()
            })
            .sum::<Matrix2<f64>>()
            * (2.0 / outline.len() as f64);
        let s_inv = s.try_inverse().unwrap();
        let mut largest: f64 = 0.0;
        for _ in 0..4000 {
            let p = view.project(e.drawn(e.force(rng.unit_vector()), scale));
            let w = nalgebra::Vector2::new(p.0 - c.0, p.1 - c.1);
            let q = (w.transpose() * s_inv * w)[0];
            assert!(q <= 1.0 + 1e-9, "a surface point outside the outline: {q}");
            largest = largest.max(q);
        }
        assert!(largest > 0.98, "the outline is too large: {largest}");
    }
}
