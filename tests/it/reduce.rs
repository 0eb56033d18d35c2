//! Orientation-reduced rows against a direct, unreduced computation in the test: every
//! pose evaluated one by one with `metrics::evaluate`, min/mean/max and fractions folded
//! by hand.

use crate::common::Rng;
use hexamap::kinematics::Pose;
use hexamap::metrics::reduced::{
    MAX_ORIENTATIONS, OrientationSet, OrientationSetError, Reduced, evaluate_position, reduce,
    reduce_position,
};
use hexamap::metrics::{MetricSettings, Metrics, PoseResult, evaluate, evaluate_batch};
use hexamap::output::{for_each_reduced, reduced_column_count, reduced_columns};
use hexamap::robot::presets::preset;
use hexamap::robot::{Robot, Vec3};

fn rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// An asymmetric 4 × 3 × 5 grid, so that a wrong order or axis shows.
fn test_grid() -> OrientationSet {
    OrientationSet::grid(
        (rad(-20.0), rad(20.0), 4),
        (rad(-10.0), rad(15.0), 3),
        (rad(-25.0), rad(25.0), 5),
    )
    .unwrap()
}

/// A lattice of positions (m) through the paper preset's workspace and past its boundary:
/// the set is fully reachable inside, partly near the boundary, not at all outside.
fn positions() -> Vec<Vec3> {
    let mut out = Vec::new();
    for z in (-700..=-200).step_by(50) {
        for y in [-110, 0, 90] {
            for x in (-350..=350).step_by(70) {
                out.push(Vec3::new(x as f64, y as f64, z as f64) * 1e-3);
            }
        }
    }
    out
}

fn poses(position: Vec3, set: &OrientationSet) -> Vec<Pose> {
    (0..set.len())
        .map(|i| {
            let [r, p, y] = set.get(i).unwrap();
            Pose::new(position, Vec3::new(r, p, y))
        })
        .collect()
}

/// Min (or max) of `values`, NaN if any is NaN: the documented rule.
fn extreme(values: &[f64], max: bool) -> f64 {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    if max {
        values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    } else {
        values.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// The reduction written out directly from its definition.
fn direct(results: &[PoseResult]) -> Reduced {
    let n = results.len();
    let ok: Vec<&Metrics> = results.iter().filter_map(|r| r.as_ref().ok()).collect();
    let fraction = |count: usize| count as f64 / n as f64;
    let count = |flag: fn(&Metrics) -> bool| ok.iter().filter(|m| flag(m)).count();
    let over = |f: &dyn Fn(&Metrics) -> f64, max: bool| {
        let values: Vec<f64> = ok.iter().map(|m| f(m)).collect();
        extreme(&values, max)
    };
    let per_dof = |f: fn(&Metrics) -> [f64; 6]| -> [f64; 6] {
        std::array::from_fn(|i| over(&|m| f(m)[i], false))
    };
    let cond_mean = if ok.is_empty() {
        f64::NAN
    } else {
        ok.iter().map(|m| m.cond).sum::<f64>() / ok.len() as f64
    };
    let ti: Vec<f64> = ok
        .iter()
        .flat_map(|m| m.ti.iter().map(|t| t.abs()))
        .collect();
    Reduced {
        orientations: n,
        reachable_fraction: fraction(ok.len()),
        in_band_fraction: fraction(count(|m| m.in_band)),
        in_band_t_fraction: fraction(count(|m| m.in_band_t)),
        in_band_r_fraction: fraction(count(|m| m.in_band_r)),
        cond_min: over(&|m| m.cond, false),
        cond_mean,
        cond_max: over(&|m| m.cond, true),
        fcap_min: per_dof(|m| m.fcap),
        vcap_min: per_dof(|m| m.vcap),
        fmax_min: per_dof(|m| m.fmax),
        vmax_min: per_dof(|m| m.vmax),
        stiff_min: per_dof(|m| m.stiff),
        fe_min_min: over(&|m| m.fe[0], false),
        det_jx_n_min_abs: over(&|m| m.det_jx_n.abs(), false),
        ti_min_abs: extreme(&ti, false),
        tau_hold_max_max: over(&|m| m.dynamics.tau_hold_max, true),
        tau_accel_max_max: over(&|m| m.dynamics.tau_accel_max, true),
    }
}

fn cells(r: &Reduced) -> Vec<f64> {
    let mut out = Vec::new();
    for_each_reduced(r, |v| out.push(v));
    out
}

/// Bitwise equal, every NaN equal to every NaN; `what` names the row in the message.
fn assert_same(got: &Reduced, want: &Reduced, what: &str) {
    assert_eq!(got.orientations, want.orientations, "{what}: orientations");
    let names = reduced_columns();
    for ((name, g), w) in names.iter().zip(cells(got)).zip(cells(want)) {
        assert!(
            g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()),
            "{what}: {name} = {g:e}, want {w:e}"
        );
    }
}

fn scalar_results(robot: &Robot, settings: &MetricSettings, poses: &[Pose]) -> Vec<PoseResult> {
    poses
        .iter()
        .map(|p| evaluate(robot, p, robot.mode, settings))
        .collect()
}

#[test]
fn reduction_equals_a_direct_computation_inside_near_and_past_the_boundary() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let set = test_grid();
    let (mut full, mut partial, mut none, mut partial_band) = (0, 0, 0, 0);
    for position in positions() {
        let results = scalar_results(&robot, &settings, &poses(position, &set));
        let got = reduce(&results);
        let want = direct(&results);
        assert_same(&got, &want, &format!("position {position:?}"));
        if got.reachable_fraction == 1.0 {
            full += 1;
        } else if got.reachable_fraction == 0.0 {
            none += 1;
            // Nothing reachable: fractions 0, everything else NaN.
            let values = cells(&got);
            assert_eq!(values[0], set.len() as f64);
            assert!(values[1..5].iter().all(|v| *v == 0.0));
            assert!(values[5..].iter().all(|v| v.is_nan()));
        } else {
            partial += 1;
        }
        assert!(got.in_band_t_fraction <= got.reachable_fraction);
        if got.in_band_t_fraction > 0.0 && got.in_band_t_fraction < got.reachable_fraction {
            partial_band += 1;
        }
    }
    // The lattice covers every case.
    println!("full {full}, partial {partial}, none {none}, partly in band {partial_band}");
    assert!(
        full > 20 && partial > 20 && none > 20 && partial_band > 5,
        "full {full}, partial {partial}, none {none}, partly in band {partial_band}"
    );
}

#[test]
fn reduction_of_a_random_list_equals_a_direct_computation() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let mut rng = Rng::new(17);
    let list: Vec<[f64; 3]> = (0..37)
        .map(|_| std::array::from_fn(|_| rad(rng.uniform(-30.0, 30.0))))
        .collect();
    let set = OrientationSet::from_list(list.clone()).unwrap();
    assert_eq!(set.len(), 37);
    assert_eq!(set.as_slice(), &list[..]);
    let mut partial = 0;
    for _ in 0..60 {
        let position = Vec3::new(
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.68, -0.25),
        );
        let results = scalar_results(&robot, &settings, &poses(position, &set));
        let got = reduce(&results);
        assert_same(&got, &direct(&results), &format!("position {position:?}"));
        if got.reachable_fraction > 0.0 && got.reachable_fraction < 1.0 {
            partial += 1;
        }
    }
    assert!(partial > 3, "only {partial} partly reachable positions");
}

#[test]
fn evaluate_position_is_bitwise_reduce_of_one_by_one_evaluation() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let set = test_grid();
    let mut scratch = Vec::new();
    for position in positions().into_iter().step_by(3) {
        let got = evaluate_position(&robot, position, &set, robot.mode, &settings, &mut scratch);
        let results = scalar_results(&robot, &settings, &poses(position, &set));
        assert_same(&got, &reduce(&results), &format!("position {position:?}"));
        // No per-pose results are kept: the scratch is left empty.
        assert!(scratch.is_empty());
    }
    // A set whose length is not a multiple of the batch width.
    let odd = OrientationSet::grid((0.0, 0.1, 1), (-0.2, 0.2, 3), (-0.3, 0.3, 5)).unwrap();
    for position in [Vec3::new(0.05, -0.02, -0.45), Vec3::new(0.3, 0.0, -0.6)] {
        let got = evaluate_position(&robot, position, &odd, robot.mode, &settings, &mut scratch);
        let results = scalar_results(&robot, &settings, &poses(position, &odd));
        assert_same(&got, &reduce(&results), "odd set");
    }
}

/// The reduced evaluator (only the metrics a row needs, no per-pose results) against
/// `reduce` of every metric of every pose, on the scalar and on the batched path, bitwise:
/// the paper preset and random geometries, sets of several sizes (batch tails), positions
/// fully, partly and not reachable, and orientations next to the Fig. 3 parallel
/// singularity and next to the workspace boundary.
#[test]
fn reduced_evaluator_is_bitwise_reduce_of_the_full_per_pose_results() {
    let mut rng = Rng::new(41);
    let list: Vec<[f64; 3]> = (0..37)
        .map(|_| std::array::from_fn(|_| rad(rng.uniform(-25.0, 25.0))))
        .collect();
    let sets = [
        test_grid(),
        OrientationSet::grid((0.0, 0.1, 1), (-0.2, 0.2, 3), (-0.3, 0.3, 5)).unwrap(),
        OrientationSet::from_list(list).unwrap(),
        OrientationSet::from_list(vec![[0.0; 3]]).unwrap(),
        // Small turns about zero: every orientation close to the singular one below.
        OrientationSet::grid(
            (rad(-1.0), rad(1.0), 3),
            (rad(-1.0), rad(1.0), 3),
            (rad(-2.0), rad(2.0), 3),
        )
        .unwrap(),
    ];
    let robots = [
        preset("paper").unwrap(),
        crate::common::random_geometry(3),
        crate::common::random_geometry(8),
    ];
    let (mut full, mut partial, mut none, mut near_parallel, mut near_serial) = (0, 0, 0, 0, 0);
    let mut batch = Vec::new();
    let mut scratch = Vec::new();
    for (r, robot) in robots.iter().enumerate() {
        let settings = MetricSettings::for_robot(robot);
        let mut positions: Vec<Vec3> = positions().into_iter().step_by(2).collect();
        for _ in 0..40 {
            positions.push(Vec3::new(
                rng.uniform(-0.35, 0.35),
                rng.uniform(-0.35, 0.35),
                rng.uniform(-0.7, -0.2),
            ));
        }
        // The Fig. 3 path crosses det(Jx) = 0 near x = 195 mm (paper preset).
        positions.extend((0..=40).map(|k| Vec3::new(0.185 + 0.0005 * k as f64, 0.0, -0.35)));
        for (s, set) in sets.iter().enumerate() {
            for &position in &positions {
                let what = format!("robot {r}, set {s}, position {position:?}");
                let poses = poses(position, set);
                let results = scalar_results(robot, &settings, &poses);
                let want = reduce(&results);
                evaluate_batch(robot, &poses, robot.mode, &settings, &mut batch);
                assert_same(&reduce(&batch), &want, &what);
                let got = reduce_position(robot, position, set, robot.mode, &settings);
                assert_same(&got, &want, &what);
                let got =
                    evaluate_position(robot, position, set, robot.mode, &settings, &mut scratch);
                assert_same(&got, &want, &what);
                match got.reachable_fraction {
                    1.0 => full += 1,
                    0.0 => none += 1,
                    _ => partial += 1,
                }
                if got.det_jx_n_min_abs < 1e-5 || got.cond_max > 1e5 {
                    near_parallel += 1;
                }
                if got.ti_min_abs < 0.05 {
                    near_serial += 1;
                }
            }
        }
    }
    println!(
        "full {full}, partial {partial}, none {none}, near parallel {near_parallel}, \
         near serial {near_serial}"
    );
    assert!(
        full > 100 && partial > 100 && none > 100 && near_parallel > 20 && near_serial > 20,
        "full {full}, partial {partial}, none {none}, near parallel {near_parallel}, \
         near serial {near_serial}"
    );
}

#[test]
fn a_single_zero_orientation_gives_the_poses_own_values() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let set = OrientationSet::from_list(vec![[0.0; 3]]).unwrap();
    let mut scratch = Vec::new();
    let mut seen = [0; 2];
    for position in positions() {
        let r = evaluate_position(&robot, position, &set, robot.mode, &settings, &mut scratch);
        let pose = Pose::new(position, Vec3::zeros());
        match evaluate(&robot, &pose, robot.mode, &settings) {
            Ok(m) => {
                let flag = |b: bool| if b { 1.0 } else { 0.0 };
                assert_eq!(r.reachable_fraction, 1.0);
                assert_eq!(r.in_band_fraction, flag(m.in_band));
                assert_eq!(r.in_band_t_fraction, flag(m.in_band_t));
                assert_eq!(r.in_band_r_fraction, flag(m.in_band_r));
                assert_eq!([r.cond_min, r.cond_mean, r.cond_max], [m.cond; 3]);
                assert_eq!(r.fcap_min, m.fcap);
                assert_eq!(r.vcap_min, m.vcap);
                assert_eq!(r.fmax_min, m.fmax);
                assert_eq!(r.vmax_min, m.vmax);
                assert_eq!(r.stiff_min, m.stiff);
                assert_eq!(r.fe_min_min, m.fe[0]);
                assert_eq!(r.det_jx_n_min_abs, m.det_jx_n.abs());
                let ti = m.ti.iter().map(|t| t.abs()).fold(f64::INFINITY, f64::min);
                assert_eq!(r.ti_min_abs, ti);
                seen[m.in_band_t as usize] += 1;
            }
            Err(_) => assert_eq!(r.reachable_fraction, 0.0),
        }
    }
    assert!(
        seen[0] > 0 && seen[1] > 0,
        "in band and out of band: {seen:?}"
    );
}

#[test]
fn a_nan_metric_makes_its_reduced_values_nan_and_empty_input_is_handled() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let set = test_grid();
    let position = Vec3::new(0.0, 0.0, -0.45);
    let mut results = scalar_results(&robot, &settings, &poses(position, &set));
    assert!(results.iter().all(|r| r.is_ok()));
    if let Ok(m) = &mut results[7] {
        m.cond = f64::NAN;
        m.fcap[2] = f64::NAN;
        m.ti[4] = f64::NAN;
    }
    let r = reduce(&results);
    assert_same(&r, &direct(&results), "with NaN");
    assert!(r.cond_min.is_nan() && r.cond_mean.is_nan() && r.cond_max.is_nan());
    assert!(r.fcap_min[2].is_nan() && r.ti_min_abs.is_nan());
    assert!(r.fcap_min[1].is_finite() && r.det_jx_n_min_abs.is_finite());
    assert_eq!(r.reachable_fraction, 1.0);

    let empty = reduce(&[]);
    assert_eq!(empty.orientations, 0);
    let values = cells(&empty);
    assert!(values[1..5].iter().all(|v| *v == 0.0));
    assert!(values[5..].iter().all(|v| v.is_nan()));
}

#[test]
fn grid_values_and_order() {
    let set = test_grid();
    assert_eq!(set.len(), 4 * 3 * 5);
    assert!(!set.is_empty());
    let roll = [-20.0, -20.0 + 40.0 / 3.0, -20.0 + 80.0 / 3.0, 20.0].map(rad);
    let pitch = [-10.0, 2.5, 15.0].map(rad);
    let yaw = [-25.0, -12.5, 0.0, 12.5, 25.0].map(rad);
    let mut i = 0;
    for r in roll {
        for p in pitch {
            for y in yaw {
                let got = set.get(i).unwrap();
                // from + k·(to − from)/(steps − 1), to within rounding; the ends exact.
                for (g, w) in got.iter().zip([r, p, y]) {
                    assert!((g - w).abs() < 1e-15, "orientation {i}: {got:?}");
                }
                i += 1;
            }
        }
    }
    assert_eq!(set.get(i), None);
    assert_eq!(set.get(0), Some([rad(-20.0), rad(-10.0), rad(-25.0)]));
    assert_eq!(set.get(i - 1), Some([rad(20.0), rad(15.0), rad(25.0)]));
    // Exactly the formula, point by point.
    let (from, to) = (rad(-20.0), rad(20.0));
    for k in 0..3 {
        assert_eq!(
            set.get(k * 15).unwrap()[0],
            from + k as f64 * ((to - from) / 3.0)
        );
    }
    // One step is `from`; a zero-width axis needs one step.
    let one = OrientationSet::grid((0.1, 0.5, 1), (-0.2, -0.2, 1), (0.3, 0.3, 1)).unwrap();
    assert_eq!(one.len(), 1);
    assert_eq!(one.get(0), Some([0.1, -0.2, 0.3]));
    // The poses of a position, in set order.
    let position = Vec3::new(0.01, 0.02, -0.4);
    let poses: Vec<Pose> = set.poses_at(position).collect();
    assert_eq!(poses.len(), set.len());
    for (i, pose) in poses.iter().enumerate() {
        let [r, p, y] = set.get(i).unwrap();
        assert_eq!(*pose, Pose::new(position, Vec3::new(r, p, y)));
    }
}

#[test]
fn invalid_sets_are_refused_with_clear_messages() {
    let ok = (0.0, 0.1, 2);
    let message = |e: OrientationSetError| e.to_string();
    let e = OrientationSet::grid(ok, (0.0, 0.1, 0), ok).unwrap_err();
    assert!(message(e.clone()).contains("`pitch`") && message(e).contains("at least 1, got 0"),);
    let e = OrientationSet::grid(ok, ok, (0.0, 0.1, -3)).unwrap_err();
    assert!(message(e).contains("`yaw`: steps must be at least 1, got -3"));
    let e = OrientationSet::grid((rad(10.0), rad(-10.0), 3), ok, ok).unwrap_err();
    let text = message(e);
    assert!(
        text.contains("`roll`") && text.contains("10 deg") && text.contains("swap"),
        "{text}"
    );
    let e = OrientationSet::grid(ok, (f64::NAN, 0.1, 2), ok).unwrap_err();
    assert!(message(e).contains("`pitch`"));
    let e = OrientationSet::grid(ok, (0.2, 0.2, 3), ok).unwrap_err();
    assert!(message(e).contains("steps = 1"));
    // Too many: refused before anything is built, a bad axis still reported first.
    let e = OrientationSet::grid((0.0, 1.0, 1000), (0.0, 1.0, 1000), (0.0, 1.0, 2)).unwrap_err();
    assert_eq!(e, OrientationSetError::TooMany { count: 2_000_000 });
    assert!(message(e).contains(&MAX_ORIENTATIONS.to_string()));
    let e = OrientationSet::grid((0.0, 1.0, i64::MAX), (1.0, 0.0, 2), ok).unwrap_err();
    assert!(message(e).contains("`pitch`"), "reversed pitch first");
    let e = OrientationSet::grid((0.0, 1.0, i64::MAX), ok, ok).unwrap_err();
    assert!(matches!(e, OrientationSetError::TooMany { .. }));

    assert_eq!(
        OrientationSet::from_list(vec![]).unwrap_err(),
        OrientationSetError::EmptyList
    );
    let e = OrientationSet::from_list(vec![[0.0; 3], [0.0, 0.0, f64::INFINITY]]).unwrap_err();
    let text = message(e);
    assert!(text.contains("entry 1") && text.contains("`yaw`"), "{text}");
}

#[test]
fn columns_match_the_values_in_order() {
    let names = reduced_columns();
    assert_eq!(names.len(), reduced_column_count());
    let mut want: Vec<String> = [
        "orientations",
        "reachable_fraction",
        "in_band_fraction",
        "in_band_t_fraction",
        "in_band_r_fraction",
        "cond_min",
        "cond_mean",
        "cond_max",
    ]
    .map(String::from)
    .to_vec();
    for family in ["fcap", "vcap", "fmax", "vmax", "stiff"] {
        for dof in ["x", "y", "z", "rx", "ry", "rz"] {
            want.push(format!("{family}_{dof}_min"));
        }
    }
    want.extend(["fe_min_min", "det_jx_n_min_abs", "ti_min_abs"].map(String::from));
    assert_eq!(names, want);

    // Each value lands under its own name: give every field a distinct value.
    let mut next = 0.0;
    let mut v = || {
        next += 1.0;
        next
    };
    let mut array = || std::array::from_fn(|_| v());
    let r = Reduced {
        orientations: 0,
        reachable_fraction: 0.0,
        in_band_fraction: 0.0,
        in_band_t_fraction: 0.0,
        in_band_r_fraction: 0.0,
        cond_min: 0.0,
        cond_mean: 0.0,
        cond_max: 0.0,
        fcap_min: array(),
        vcap_min: array(),
        fmax_min: array(),
        vmax_min: array(),
        stiff_min: array(),
        fe_min_min: 0.0,
        det_jx_n_min_abs: 0.0,
        ti_min_abs: 0.0,
        tau_hold_max_max: 0.0,
        tau_accel_max_max: 0.0,
    };
    let r = Reduced {
        orientations: 101,
        reachable_fraction: 102.0,
        in_band_fraction: 103.0,
        in_band_t_fraction: 104.0,
        in_band_r_fraction: 105.0,
        cond_min: 106.0,
        cond_mean: 107.0,
        cond_max: 108.0,
        fe_min_min: 201.0,
        det_jx_n_min_abs: 202.0,
        ti_min_abs: 203.0,
        ..r
    };
    let values = cells(&r);
    assert_eq!(values.len(), names.len());
    let at = |name: &str| values[names.iter().position(|n| n == name).unwrap()];
    assert_eq!(at("orientations"), 101.0);
    assert_eq!(at("in_band_r_fraction"), 105.0);
    assert_eq!(at("cond_max"), 108.0);
    assert_eq!(at("fcap_x_min"), 1.0);
    assert_eq!(at("vcap_x_min"), 7.0);
    assert_eq!(at("fmax_ry_min"), 17.0);
    assert_eq!(at("stiff_rz_min"), 30.0);
    assert_eq!(at("ti_min_abs"), 203.0);
    assert_eq!(
        &values[8..38],
        &(1..=30).map(|k| k as f64).collect::<Vec<_>>()[..]
    );
}

/// Throughput of the reduced path: a 5 × 5 × 5 orientation grid (±15°) at positions
/// through the workspace, on one core. Printed, not asserted (run with `--release
/// --nocapture` for a meaningful number).
#[test]
fn reduced_throughput_is_printed() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let d = rad(15.0);
    let set = OrientationSet::grid((-d, d, 5), (-d, d, 5), (-d, d, 5)).unwrap();
    let mut positions = Vec::new();
    for z in (-600..=-350).step_by(50) {
        for y in (-150..=150).step_by(75) {
            for x in (-150..=150).step_by(75) {
                positions.push(Vec3::new(x as f64, y as f64, z as f64) * 1e-3);
            }
        }
    }
    let mut scratch = Vec::new();
    let mut rows = 0usize;
    let mut reachable = 0.0;
    let start = std::time::Instant::now();
    while rows < positions.len() || start.elapsed().as_secs_f64() < 0.5 {
        let p = positions[rows % positions.len()];
        let r = evaluate_position(&robot, p, &set, robot.mode, &settings, &mut scratch);
        reachable += r.reachable_fraction;
        rows += 1;
    }
    let seconds = start.elapsed().as_secs_f64();
    let poses = rows * set.len();
    println!(
        "reduced: {rows} positions × {} orientations in {seconds:.3} s: {:.0} poses/s, \
         {:.0} positions/s (mean reachable fraction {:.3})",
        set.len(),
        poses as f64 / seconds,
        rows as f64 / seconds,
        reachable / rows as f64
    );
}
