//! Every metric against a computation of its own in the test (nalgebra's SVD, eigen
//! solver and inverses, explicit constructions, brute-force searches).

use crate::common::{random_geometry, reachable_poses};
use hexamap::kinematics::jacobian::jacobians;
use hexamap::kinematics::{IkSolution, Pose, solve_chains};
use hexamap::metrics::{
    MetricSettings, Metrics, ReductionMetrics, Singularity, evaluate, evaluate_batch,
    evaluate_batch_reduced,
};
use hexamap::robot::presets::preset;
use hexamap::robot::{Robot, WorkingMode};
use nalgebra::{Matrix3, Matrix6, Vector6};

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

struct Reference {
    j: Matrix6<f64>,
    jx: Matrix6<f64>,
    jq: [f64; 6],
}

fn reference(robot: &Robot, pose: &Pose, mode: WorkingMode) -> Reference {
    let ik = solve_chains(robot, pose, mode).unwrap();
    let jac = jacobians(robot, &ik);
    // J built from its definition, row by row: θ̇_j = (h·v + (b × h)·ω) / (e·(l × h)).
    let j = Matrix6::from_fn(|r, c| jac.jx[(r, c)] / jac.jq[r]);
    Reference {
        j,
        jx: jac.jx,
        jq: jac.jq,
    }
}

fn check_pose(robot: &Robot, pose: &Pose, mode: WorkingMode, settings: &MetricSettings) -> Metrics {
    let m = evaluate(robot, pose, mode, settings).unwrap();
    let Reference { j, jx, jq } = reference(robot, pose, mode);
    let ik = solve_chains(robot, pose, mode).unwrap();
    check_determinants(&m, robot, &ik, &jx, &jq, settings.length);
    check_spectra(&m, &j, settings);
    check_capabilities(&m, robot, &j);
    check_force_ellipsoid(&m, &j);
    m
}

/// Determinants and transmission indices.
fn check_determinants(
    m: &Metrics,
    robot: &Robot,
    ik: &IkSolution,
    jx: &Matrix6<f64>,
    jq: &[f64; 6],
    length: f64,
) {
    assert!(close(m.det_jx, jx.determinant(), 1e-10));
    assert!(close(m.det_jq, jq.iter().product(), 1e-12));
    let jx_n = Matrix6::from_fn(|r, c| {
        let h = ik.h[r].normalize();
        if c < 3 {
            h[c]
        } else {
            ik.b[r].cross(&h)[c - 3] / length
        }
    });
    assert!(close(m.det_jx_n, jx_n.determinant(), 1e-10));
    for k in 0..6 {
        let ti = robot.chains[k]
            .e
            .dot(&ik.l[k].normalize().cross(&ik.h[k].normalize()));
        assert!(close(m.ti[k], ti, 1e-12));
    }
}

/// Spectra against nalgebra's SVD (and loosely against the eigenvalues of J_nᵀJ_n).
fn check_spectra(m: &Metrics, j: &Matrix6<f64>, settings: &MetricSettings) {
    let length = settings.length;
    let scale = Matrix6::from_diagonal(&Vector6::new(length, length, length, 1.0, 1.0, 1.0));
    let jn = j * scale;
    let sv = sorted(jn.singular_values().iter().copied().collect());
    for k in 0..6 {
        assert!(
            close(m.eig[k], sv[k] * sv[k], 1e-9),
            "eig{}: {} vs {}",
            k + 1,
            m.eig[k],
            sv[k] * sv[k]
        );
    }
    let gram_eig = sorted(
        (jn.transpose() * jn)
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .collect(),
    );
    assert!(close(m.eig[5], gram_eig[5], 1e-9));
    assert!(close(m.cond, sv[5] / sv[0], 1e-9));
    let band = settings.band;
    assert_eq!(m.in_band, sv.iter().all(|s| band.contains(s * s)));
    let jt = jn.fixed_columns::<3>(0).into_owned();
    let jr = jn.fixed_columns::<3>(3).into_owned();
    let svt = sorted(jt.singular_values().iter().copied().collect());
    let svr = sorted(jr.singular_values().iter().copied().collect());
    for k in 0..3 {
        assert!(close(m.eigt[k], svt[k] * svt[k], 1e-9));
        assert!(close(m.eigr[k], svr[k] * svr[k], 1e-9));
    }
    assert_eq!(m.in_band_t, svt.iter().all(|s| band.contains(s * s)));
    assert_eq!(m.in_band_r, svr.iter().all(|s| band.contains(s * s)));
    let svj = sorted(j.singular_values().iter().copied().collect());
    for k in 0..6 {
        assert!(close(m.fe6[k], svj[k], 1e-9));
        assert!(close(m.ve6[k], 1.0 / svj[5 - k], 1e-9));
    }
}

/// Per-DOF capabilities. The explicit inverses of Gram matrices are only a loose
/// second opinion: they lose ε·cond² and are not checked where cond is large.
fn check_capabilities(m: &Metrics, robot: &Robot, j: &Matrix6<f64>) {
    let skip_gram_checks = m.cond > 1e3;
    let jtj_inv = (j.transpose() * j).try_inverse().unwrap();
    let jtj = j.transpose() * j;
    let jt_lu = j.transpose().lu();
    let chi = Matrix6::from_diagonal(&Vector6::from_row_slice(&robot.actuator_stiffness));
    let stiffness_inv = (j.transpose() * chi * j).try_inverse().unwrap();
    for i in 0..6 {
        // fcap by a solve: the torques τ = J⁻ᵀe_i that make a unit wrench along i.
        let mut unit = Vector6::zeros();
        unit[i] = 1.0;
        let tau = jt_lu.solve(&unit).unwrap();
        assert!(close(m.fcap[i], 1.0 / tau.norm(), 1e-9), "fcap{i}");
        assert!(
            skip_gram_checks || close(m.fcap[i], 1.0 / jtj_inv[(i, i)].sqrt(), 1e-6),
            "fcap{i} against (JᵀJ)⁻¹"
        );
        assert!(close(m.vcap[i], 1.0 / jtj[(i, i)].sqrt(), 1e-12), "vcap{i}");
        let compliance: f64 = (0..6)
            .map(|k| tau[k] * tau[k] / robot.actuator_stiffness[k])
            .sum();
        assert!(close(m.stiff[i], 1.0 / compliance, 1e-9), "stiff{i}");
        assert!(
            skip_gram_checks || close(m.stiff[i], 1.0 / stiffness_inv[(i, i)], 1e-6),
            "stiff{i} against (JᵀχJ)⁻¹"
        );
        // fmax: the largest f with F = f·e_i and every |τ_k| ≤ 1, found by bisection on
        // feasibility of τ = J⁻ᵀ F solved afresh each time.
        let feasible = |f: f64| {
            let mut wrench = Vector6::zeros();
            wrench[i] = f;
            jt_lu.solve(&wrench).unwrap().amax() <= 1.0
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        while feasible(hi) {
            hi *= 2.0;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if feasible(mid) { lo = mid } else { hi = mid }
        }
        assert!(close(m.fmax[i], lo, 1e-9), "fmax{i}: {} vs {lo}", m.fmax[i]);
        // vmax: the largest speed along axis i with every |q̇_k| ≤ 1.
        let mut twist = Vector6::zeros();
        twist[i] = 1.0;
        let rates = j * twist;
        assert!(close(m.vmax[i], 1.0 / rates.amax(), 1e-12));
        assert!(
            m.fmax[i] >= m.fcap[i] * (1.0 - 1e-12),
            "the box holds the ball"
        );
    }
}

/// Zero-torque force ellipsoid: fᵀMf = 1 with M the top-left block of (JᵀJ)⁻¹ = A·Aᵀ,
/// A the force rows of J⁻¹. Reference: nalgebra's SVD of A (semi-axes 1/σ, directions
/// its left vectors), and loosely the eigen-decomposition of M itself.
fn check_force_ellipsoid(m: &Metrics, j: &Matrix6<f64>) {
    let skip_gram_checks = m.cond > 1e3;
    let jtj_inv = (j.transpose() * j).try_inverse().unwrap();
    let jt_lu = j.transpose().lu();
    let j_inv = j.try_inverse().unwrap();
    let a: nalgebra::Matrix3x6<f64> = j_inv.fixed_rows::<3>(0).into_owned();
    let svd = a.svd(true, false);
    let u = svd.u.unwrap();
    let mut axes: Vec<(f64, nalgebra::Vector3<f64>)> = (0..3)
        .map(|k| (1.0 / svd.singular_values[k], u.column(k).into_owned()))
        .collect();
    axes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let block: Matrix3<f64> = jtj_inv.fixed_view::<3, 3>(0, 0).into_owned();
    let gram_axes = sorted(
        block
            .symmetric_eigenvalues()
            .iter()
            .map(|l| 1.0 / l.sqrt())
            .collect(),
    );
    for k in 0..3 {
        assert!(
            close(m.fe[k], axes[k].0, 1e-9),
            "fe{k}: {} vs {}",
            m.fe[k],
            axes[k].0
        );
        assert!(skip_gram_checks || close(m.fe[k], gram_axes[k], 1e-6));
        let distinct = (0..3).all(|o| o == k || !close(axes[k].0, axes[o].0, 1e-6));
        if distinct {
            assert!(
                (m.fe_dir[k].dot(&axes[k].1).abs() - 1.0).abs() < 1e-6,
                "direction {k}"
            );
        }
        // A force of that size along that direction, no torque, takes ‖τ‖ = 1.
        let f = m.fe_dir[k] * m.fe[k];
        let tau = jt_lu
            .solve(&Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0))
            .unwrap();
        assert!(close(tau.norm(), 1.0, 1e-9));
    }
}

#[test]
fn every_metric_matches_an_independent_computation() {
    for robot in [preset("paper").unwrap(), random_geometry(21)] {
        let settings = MetricSettings::for_robot(&robot);
        for mode in [WorkingMode::ElbowOut, WorkingMode::ElbowIn] {
            for pose in reachable_poses(&robot, mode, 150, 13) {
                check_pose(&robot, &pose, mode, &settings);
            }
        }
    }
}

#[test]
fn paper_home_pose_has_three_fold_symmetric_metrics() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let home = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let m = check_pose(&robot, &home, robot.mode, &settings);
    // x and y are alike on the axis of a three-fold symmetric robot.
    assert!(close(m.fcap[0], m.fcap[1], 1e-12) && close(m.vcap[3], m.vcap[4], 1e-12));
    assert!(close(m.fe[0], m.fe[1], 1e-9), "{:?}", m.fe);
    assert!(m.ti.iter().all(|t| close(*t, m.ti[0], 1e-12)));
    // docs/model.md#band: the full band fails here through one coupled direction while each
    // subspace passes.
    assert!(!m.in_band && m.in_band_t && m.in_band_r);
    assert_eq!(m.singularity, Singularity::None);
}

#[test]
fn fig3_path_shrinks_the_smallest_force_axis_towards_the_singularity() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let fe_min = |x: f64| {
        evaluate(
            &robot,
            &Pose::from_mm_deg([x, 0.0, -350.0, 0.0, 0.0, 0.0]),
            robot.mode,
            &settings,
        )
        .unwrap()
        .fe[0]
    };
    let values: Vec<f64> = (0..=19).map(|k| fe_min(10.0 * k as f64)).collect();
    assert!(values.windows(2).all(|w| w[1] < w[0]), "{values:?}");
    assert!(values[19] < 0.02 * values[0]);
}

#[test]
fn singularity_labels_follow_the_thresholds() {
    let robot = preset("paper").unwrap();
    let mut settings = MetricSettings::for_robot(&robot);
    let near_parallel = Pose::from_mm_deg([195.0, 0.0, -350.0, 0.0, 0.0, 0.0]);
    let m = evaluate(&robot, &near_parallel, robot.mode, &settings).unwrap();
    settings.thresholds.cond = m.cond * 0.5;
    assert_eq!(
        evaluate(&robot, &near_parallel, robot.mode, &settings)
            .unwrap()
            .singularity,
        Singularity::Parallel
    );
    settings.thresholds.cond = m.cond * 2.0;
    settings.thresholds.det_jx_n = m.det_jx_n.abs() * 0.5;
    assert_eq!(
        evaluate(&robot, &near_parallel, robot.mode, &settings)
            .unwrap()
            .singularity,
        Singularity::None
    );
    let min_ti = m.ti.iter().map(|t| t.abs()).fold(f64::INFINITY, f64::min);
    settings.thresholds.ti = min_ti * 1.01;
    assert_eq!(
        evaluate(&robot, &near_parallel, robot.mode, &settings)
            .unwrap()
            .singularity,
        Singularity::Serial
    );
    settings.thresholds.cond = m.cond * 0.5;
    assert_eq!(
        evaluate(&robot, &near_parallel, robot.mode, &settings)
            .unwrap()
            .singularity,
        Singularity::Both
    );
}

#[test]
fn batched_simd_path_is_bitwise_equal_to_the_scalar_path() {
    let robot = random_geometry(5);
    let settings = MetricSettings::for_robot(&robot);
    let mut poses = reachable_poses(&robot, robot.mode, 101, 17);
    // Unreachable poses in the middle shift the SIMD batches.
    poses.insert(10, Pose::from_mm_deg([5000.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    poses.insert(50, Pose::from_mm_deg([0.0, 0.0, 5000.0, 0.0, 0.0, 0.0]));
    let mut batch = Vec::new();
    evaluate_batch(&robot, &poses, robot.mode, &settings, &mut batch);
    assert_eq!(batch.len(), poses.len());
    for (pose, got) in poses.iter().zip(&batch) {
        let want = evaluate(&robot, pose, robot.mode, &settings);
        match (got, &want) {
            (Ok(a), Ok(b)) => assert!(format!("{a:?}") == format!("{b:?}"), "{a:?}\n{b:?}"),
            (Err(a), Err(b)) => assert_eq!(a, b),
            _ => panic!("{got:?} vs {want:?}"),
        }
    }
}

#[test]
fn batches_reuse_a_rotation_only_for_the_same_orientation() {
    // Runs of one orientation (a batch keeps R from pose to pose), neighbours that differ
    // in one angle only or in the sign of a zero: each pose bitwise what it gives alone.
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let angles = [
        [0.0, 0.0, 0.0],
        [5.0, 0.0, 0.0],
        [5.0, -3.0, 0.0],
        [5.0, -3.0, 7.0],
        [-0.0, 0.0, 0.0],
        [0.0, -0.0, 0.0],
    ];
    let positions = reachable_poses(&robot, robot.mode, 48, 3);
    let poses: Vec<Pose> = positions
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let [x, y, z, ..] = p.to_mm_deg();
            let [roll, pitch, yaw] = angles[(k / 3) % angles.len()];
            Pose::from_mm_deg([x, y, z, roll, pitch, yaw])
        })
        .collect();
    let mut batch = Vec::new();
    evaluate_batch(&robot, &poses, robot.mode, &settings, &mut batch);
    let mut reachable = 0;
    for (pose, got) in poses.iter().zip(&batch) {
        let want = evaluate(&robot, pose, robot.mode, &settings);
        assert_eq!(format!("{got:?}"), format!("{want:?}"), "{pose:?}");
        reachable += usize::from(want.is_ok());
    }
    assert!(reachable > 30, "{reachable} of 48 reachable");
}

#[test]
fn reduced_batched_path_is_bitwise_the_scalar_path_s_subset() {
    for (seed, robot) in [
        (5, preset("paper").unwrap()),
        (5, random_geometry(5)),
        (9, random_geometry(9)),
    ] {
        let settings = MetricSettings::for_robot(&robot);
        let mut poses = reachable_poses(&robot, robot.mode, 61, seed + 1);
        // Unreachable poses between them shift the SIMD batches; the Fig. 3 path (on the
        // paper preset, across its parallel singularity) adds poses with large cond.
        poses.insert(3, Pose::from_mm_deg([5000.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        poses.insert(20, Pose::from_mm_deg([0.0, 0.0, 5000.0, 0.0, 0.0, 0.0]));
        poses.insert(21, Pose::from_mm_deg([0.0, 0.0, 5000.0, 0.0, 0.0, 0.0]));
        poses.extend(
            (0..=20).map(|k| Pose::from_mm_deg([185.0 + k as f64, 0.0, -350.0, 0.0, 0.0, 0.0])),
        );
        let want: Vec<ReductionMetrics> = poses
            .iter()
            .filter_map(|p| evaluate(&robot, p, robot.mode, &settings).ok())
            .map(|m| ReductionMetrics::from(&m))
            .collect();
        let mut got = Vec::new();
        let n = evaluate_batch_reduced(&robot, poses.iter().copied(), robot.mode, &settings, |m| {
            got.push(*m)
        });
        assert_eq!(n, poses.len());
        assert!(want.len() < poses.len());
        assert_eq!(got.len(), want.len());
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!(
                format!("{g:?}") == format!("{w:?}"),
                "reachable pose {k}: {g:?}\n{w:?}"
            );
        }
    }
}

#[test]
fn metrics_stay_accurate_next_to_the_fig3_parallel_singularity() {
    // x ≈ 195 mm is where det(Jx) changes sign: cond reaches thousands here.
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    for k in 0..=30 {
        let x = 185.0 + 0.5 * k as f64;
        let pose = Pose::from_mm_deg([x, 0.0, -350.0, 0.0, 0.0, 0.0]);
        check_pose(&robot, &pose, robot.mode, &settings);
    }
}

/// Poses next to both kinds of singularity: across the Fig. 3 parallel singularity of
/// the paper preset in 0.01 mm steps, and approaching the workspace boundary (where a
/// chain's `ti` goes to zero, a serial singularity) along rays from the home position.
fn near_singular_poses(robot: &Robot) -> Vec<Pose> {
    let mut poses: Vec<Pose> = (0..1000)
        .map(|k| Pose::from_mm_deg([190.0 + 0.01 * k as f64, 0.0, -350.0, 0.0, 0.0, 0.0]))
        .collect();
    for ray in 0..40 {
        let angle = ray as f64 * 0.157;
        let (dx, dy) = (angle.cos(), angle.sin());
        let at = |r: f64| Pose::from_mm_deg([r * dx, r * dy, -450.0, 3.0, -2.0, 5.0]);
        let reachable = |r: f64| solve_chains(robot, &at(r), robot.mode).is_ok();
        // Bisection for the boundary radius, then poses closer and closer to it.
        let (mut inside, mut outside) = (0.0, 2000.0);
        assert!(reachable(inside) && !reachable(outside));
        for _ in 0..60 {
            let mid = 0.5 * (inside + outside);
            if reachable(mid) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        poses.extend((0..25).map(|k| at(inside * (1.0 - 10f64.powf(-0.5 * k as f64)))));
    }
    poses
}

/// The batch kernels run on AVX-512, AVX2 or portable code, as the CPU allows (or as
/// HEXAMAP_SIMD says): every path gives the same bits, over 10⁴ poses of two geometries
/// with near-singular ones among them, per pose and reduced over orientations.
#[test]
fn every_simd_path_gives_the_same_bits() {
    use hexamap::metrics::evaluate_batch_on;
    use hexamap::metrics::reduced::{OrientationSet, reduce_position_on};
    let paths = crate::common::simd_paths();
    let paper = preset("paper").unwrap();
    let mut total = 0;
    for (robot, random) in [(paper.clone(), 4000), (random_geometry(3), 2500)] {
        let settings = MetricSettings::for_robot(&robot);
        let mut poses = reachable_poses(&robot, robot.mode, random, 31);
        poses.extend(near_singular_poses(&robot));
        total += poses.len();
        let results = paths.iter().map(|&simd| {
            let mut out = Vec::new();
            evaluate_batch_on(simd, &robot, &poses, robot.mode, &settings, &mut out);
            out
        });
        let results: Vec<Vec<_>> = results.collect();
        let mut singular = 0;
        for (k, want) in results[0].iter().enumerate() {
            for (simd, got) in paths.iter().zip(&results).skip(1) {
                let got = &got[k];
                let name = simd.name();
                assert!(
                    format!("{got:?}") == format!("{want:?}"),
                    "{name}, pose {k}: {got:?}\n{want:?}"
                );
            }
            singular += want
                .as_ref()
                .is_ok_and(|m| m.singularity != Singularity::None) as usize;
        }
        assert!(singular > 50, "only {singular} near-singular poses");
    }
    assert!(total >= 10_000, "{total} poses");
    let d = 10f64.to_radians();
    let set = OrientationSet::grid((-d, d, 4), (-d, d, 3), (-d, d, 5)).unwrap();
    let robot = paper;
    let settings = MetricSettings::for_robot(&robot);
    for x in [-0.1, 0.0, 0.19, 0.195, 0.2] {
        for z in [-0.55, -0.45, -0.35] {
            let position = nalgebra::Vector3::new(x, 0.02, z);
            let rows: Vec<String> = paths
                .iter()
                .map(|&simd| {
                    let row =
                        reduce_position_on(simd, &robot, position, &set, robot.mode, &settings);
                    format!("{row:?}")
                })
                .collect();
            assert!(
                rows.iter().all(|r| *r == rows[0]),
                "{position:?}: {rows:#?}"
            );
        }
    }
}
