//! Dynamic map metrics (`[dynamics]` in a map study): `tau_hold_max`, `tau_accel_max`,
//! `tau_hold1..6`, checked against direct Newton-Euler evaluations, a brute-force search
//! over acceleration directions, the map files (CSV against HDF5 in h5py), the reduced
//! rows and the thread count.

use crate::common::{
    Rng, fresh_dir, max_abs, python_json, random_pose, reachable_poses, repo, study_command,
    study_text,
};
use hexamap::dynamics::{DynamicsData, Twist, newton_euler, newton_euler_in};
use hexamap::kinematics::Pose;
use hexamap::metrics::dynamic::{DynamicSettings, accel_response};
use hexamap::metrics::reduced::{OrientationSet, reduce, reduce_position};
use hexamap::metrics::{MetricSettings, evaluate, evaluate_batch};
use hexamap::robot::mass::MassModel;
use hexamap::robot::presets::preset;
use hexamap::robot::{CHAINS, Robot, Vec3};
use hexamap::units::deg;
use std::path::Path;

fn paper() -> (Robot, MassModel) {
    let robot = preset("paper").unwrap();
    let mass = robot
        .mass
        .clone()
        .expect("the paper preset has a mass model");
    (robot, mass)
}

/// The paper preset with a payload off centre and an external wrench: no symmetry left
/// in the loads, and the wrench must enter the holding torques.
fn loaded_paper() -> (Robot, MassModel) {
    let (mut robot, mut mass) = paper();
    mass.payload = Some(hexamap::robot::mass::RigidMass {
        mass: 0.8,
        com: Vec3::new(0.03, -0.02, -0.05),
        inertia: hexamap::robot::mass::principal_inertia(2e-3, 1e-3, 1.5e-3),
    });
    mass.external_wrench = nalgebra::Vector6::new(3.0, -2.0, 5.0, 0.2, -0.1, 0.3);
    robot.mass = Some(mass.clone());
    (robot, mass)
}

fn tau_at(robot: &Robot, mass: &MassModel, pose: &Pose, rate: &Twist) -> [f64; CHAINS] {
    newton_euler(robot, mass, pose, robot.mode, &Twist::zeros(), rate)
        .unwrap()
        .tau()
}

fn settings_with(robot: &Robot, accel: f64, angular: f64) -> MetricSettings {
    let mut settings = MetricSettings::for_robot(robot);
    settings.dynamics = Some(DynamicSettings {
        accel,
        angular_accel: angular,
    });
    settings
}

/// The batch evaluator's dynamic values are those of Newton-Euler at rest, bit for bit,
/// and the kinematic metrics do not change when the dynamics are on.
#[test]
fn map_metrics_equal_direct_newton_euler() {
    for (robot, mass) in [paper(), loaded_paper()] {
        let poses = reachable_poses(&robot, robot.mode, 200, 11);
        let settings = settings_with(&robot, 10.0, 0.0);
        let mut results = Vec::new();
        evaluate_batch(&robot, &poses, robot.mode, &settings, &mut results);
        let mut plain = Vec::new();
        let kinematic = MetricSettings::for_robot(&robot);
        evaluate_batch(&robot, &poses, robot.mode, &kinematic, &mut plain);
        let mut checked = 0;
        for ((pose, result), without) in poses.iter().zip(&results).zip(&plain) {
            let Ok(m) = result else { continue };
            let mut without = *without.as_ref().unwrap();
            assert!(without.dynamics.tau_hold_max.is_nan(), "off: NaN");
            without.dynamics = m.dynamics;
            assert_eq!(
                format!("{m:?}"),
                format!("{without:?}"),
                "kinematics unchanged"
            );
            let hold = tau_at(&robot, &mass, pose, &Twist::zeros());
            assert_eq!(m.dynamics.tau_hold, hold, "tau_hold at {pose:?}");
            assert_eq!(m.dynamics.tau_hold_max, max_abs(&hold));
            assert!(m.dynamics.tau_accel_max >= m.dynamics.tau_hold_max);
            // The scalar path gives the same bits.
            let scalar = evaluate(&robot, pose, robot.mode, &settings).unwrap();
            assert_eq!(format!("{scalar:?}"), format!("{m:?}"));
            checked += 1;
        }
        assert!(checked > 150, "{checked} poses within limits");
    }
}

/// The external wrench is part of what the motors hold: with f on the platform, the
/// holding torques change by −J⁻ᵀ f (virtual work, from the metrics' own force map).
#[test]
fn holding_torques_include_the_external_wrench() {
    let (robot, mut mass) = paper();
    let pose = Pose::from_mm_deg([40.0, -30.0, -450.0, 5.0, -3.0, 8.0]);
    let without = tau_at(&robot, &mass, &pose, &Twist::zeros());
    mass.external_wrench = nalgebra::Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0);
    let with = tau_at(&robot, &mass, &pose, &Twist::zeros());
    let ik = hexamap::kinematics::solve_chains(&robot, &pose, robot.mode).unwrap();
    let j = hexamap::kinematics::jacobian::jacobians(&robot, &ik).j();
    // Power: τ·θ̇ + F·ẋ = 0 for the wrench's share, so Δτ = −J⁻ᵀ F.
    let delta = -(j.transpose().try_inverse().unwrap() * mass.external_wrench);
    for k in 0..CHAINS {
        let got = with[k] - without[k];
        assert!(
            (got - delta[k]).abs() < 1e-9 * delta.amax(),
            "chain {}: {got} vs {}",
            k + 1,
            delta[k]
        );
    }
    let mut loaded = robot.clone();
    loaded.mass = Some(mass);
    let m = evaluate(
        &loaded,
        &pose,
        loaded.mode,
        &settings_with(&loaded, 1.0, 0.0),
    )
    .unwrap();
    assert_eq!(m.dynamics.tau_hold, with);
}

/// At rest Newton-Euler is affine in the twist rate: τ(r) = τ_hold + A·r for any r, the
/// fact the closed form rests on.
#[test]
fn torques_from_rest_are_affine_in_the_twist_rate() {
    let (robot, mass) = loaded_paper();
    let mut rng = Rng::new(5);
    for pose in reachable_poses(&robot, robot.mode, 30, 3) {
        let ik = hexamap::kinematics::solve_chains(&robot, &pose, robot.mode).unwrap();
        let response = accel_response(&robot, &mass, &ik, true).unwrap();
        for _ in 0..5 {
            let rate = Twist::from_fn(|k, _| {
                if k < 3 {
                    rng.uniform(-30.0, 30.0)
                } else {
                    rng.uniform(-200.0, 200.0)
                }
            });
            let tau = tau_at(&robot, &mass, &pose, &rate);
            for j in 0..CHAINS {
                let linear: f64 = (0..6).map(|k| response.a[j][k] * rate[k]).sum();
                let want = response.tau_hold[j] + linear;
                assert!(
                    (tau[j] - want).abs() <= 1e-9 * max_abs(&tau),
                    "chain {}: {} vs {want}",
                    j + 1,
                    tau[j]
                );
            }
        }
    }
}

/// Directions spread evenly over the unit sphere (a Fibonacci lattice).
fn sphere(n: usize) -> Vec<Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// `tau_accel_max` against a brute-force maximisation over 20,000 directions of Newton-Euler
/// itself: never exceeded, approached to within the lattice's resolution, and attained
/// exactly at the closed form's maximising direction.
#[test]
fn tau_accel_max_is_the_maximum_over_every_direction() {
    let (robot, mass) = loaded_paper();
    let a0 = 12.0;
    let settings = settings_with(&robot, a0, 0.0);
    let directions = sphere(20_000);
    let mut data = DynamicsData::default();
    let mut checked = 0;
    for pose in reachable_poses(&robot, robot.mode, 12, 21) {
        let Ok(m) = evaluate(&robot, &pose, robot.mode, &settings) else {
            continue;
        };
        checked += 1;
        let want = m.dynamics.tau_accel_max;
        let mut brute = 0.0f64;
        for u in &directions {
            let rate = Twist::new(a0 * u.x, a0 * u.y, a0 * u.z, 0.0, 0.0, 0.0);
            newton_euler_in(
                &robot,
                &mass,
                &pose,
                robot.mode,
                &Twist::zeros(),
                &rate,
                &mut data,
            )
            .unwrap();
            brute = brute.max(max_abs(&data.dynamics.tau()));
        }
        assert!(brute <= want * (1.0 + 1e-12), "{brute} > {want}");
        // Lattice spacing ≈ 0.025 rad: the shortfall is at most a₀‖A_j‖(1 − cos 0.025).
        assert!(want - brute <= 1e-3 * want, "{brute} vs {want} at {pose:?}");
        // The maximising acceleration attains it.
        let ik = hexamap::kinematics::solve_chains(&robot, &pose, robot.mode).unwrap();
        let response = accel_response(&robot, &mass, &ik, false).unwrap();
        let dyn_settings = settings.dynamics.unwrap();
        let worst = (0..CHAINS)
            .max_by(|a, b| {
                response
                    .worst(*a, &dyn_settings)
                    .total_cmp(&response.worst(*b, &dyn_settings))
            })
            .unwrap();
        let rate = response.worst_rate(worst, &dyn_settings);
        let linear = Vec3::new(rate[0], rate[1], rate[2]);
        assert!((linear.norm() - a0).abs() < 1e-12 * a0);
        assert_eq!(Vec3::new(rate[3], rate[4], rate[5]), Vec3::zeros());
        let tau = tau_at(&robot, &mass, &pose, &rate);
        assert!(
            (tau[worst].abs() - want).abs() <= 1e-9 * want,
            "attained {} vs {want}",
            tau[worst].abs()
        );
        assert!((max_abs(&tau) - want).abs() <= 1e-9 * want);
    }
    assert!(checked >= 8, "{checked} poses within limits");
}

/// With an angular acceleration magnitude too, the worst case over both spheres (taken
/// independently) is never exceeded by random pairs of directions and is attained.
#[test]
fn tau_accel_max_with_angular_acceleration() {
    let (robot, mass) = loaded_paper();
    let (a0, alpha0) = (8.0, deg(3000.0));
    let settings = settings_with(&robot, a0, alpha0);
    let mut rng = Rng::new(9);
    let mut checked = 0;
    for pose in reachable_poses(&robot, robot.mode, 6, 33) {
        let Ok(m) = evaluate(&robot, &pose, robot.mode, &settings) else {
            continue;
        };
        checked += 1;
        let want = m.dynamics.tau_accel_max;
        let only_linear = evaluate(&robot, &pose, robot.mode, &settings_with(&robot, a0, 0.0))
            .unwrap()
            .dynamics
            .tau_accel_max;
        assert!(want > only_linear, "the angular part adds torque");
        for _ in 0..3000 {
            let (u, w) = (rng.unit_vector() * a0, rng.unit_vector() * alpha0);
            let rate = Twist::new(u.x, u.y, u.z, w.x, w.y, w.z);
            let got = max_abs(&tau_at(&robot, &mass, &pose, &rate));
            assert!(got <= want * (1.0 + 1e-12), "{got} > {want}");
        }
        let ik = hexamap::kinematics::solve_chains(&robot, &pose, robot.mode).unwrap();
        let response = accel_response(&robot, &mass, &ik, true).unwrap();
        let dyn_settings = settings.dynamics.unwrap();
        let attained = (0..CHAINS)
            .map(|j| {
                let tau = tau_at(&robot, &mass, &pose, &response.worst_rate(j, &dyn_settings));
                tau[j].abs()
            })
            .fold(0.0f64, f64::max);
        assert!(
            (attained - want).abs() <= 1e-9 * want,
            "{attained} vs {want}"
        );
    }
    assert!(checked >= 4, "{checked} poses within limits");
}

/// Reduced rows: the max over the orientation set of each dynamic value, bitwise the
/// reduction of the per-pose results, and equal to the direct Newton-Euler maximum.
#[test]
fn reduced_rows_take_the_worst_orientation() {
    let (robot, mass) = paper();
    let settings = settings_with(&robot, 10.0, 0.0);
    let set = OrientationSet::grid(
        (deg(-15.0), deg(15.0), 3),
        (deg(-15.0), deg(15.0), 3),
        (deg(-20.0), deg(20.0), 5),
    )
    .unwrap();
    let mut rng = Rng::new(17);
    let mut partly = 0;
    for _ in 0..25 {
        let p = random_pose(&mut rng, 250.0, (-650.0, -250.0), 0.0).position;
        let row = reduce_position(&robot, p, &set, robot.mode, &settings);
        let results: Vec<_> = set
            .poses_at(p)
            .map(|pose| evaluate(&robot, &pose, robot.mode, &settings))
            .collect();
        let folded = reduce(&results);
        assert_eq!(
            format!("{row:?}"),
            format!("{folded:?}"),
            "reduce_position against reduce at {p:?}"
        );
        let reachable: Vec<Pose> = set
            .poses_at(p)
            .zip(&results)
            .filter(|(_, r)| r.is_ok())
            .map(|(pose, _)| pose)
            .collect();
        if reachable.is_empty() {
            assert!(row.tau_hold_max_max.is_nan() && row.tau_accel_max_max.is_nan());
            continue;
        }
        partly += usize::from(reachable.len() < set.len());
        let direct = reachable
            .iter()
            .map(|pose| max_abs(&tau_at(&robot, &mass, pose, &Twist::zeros())))
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(row.tau_hold_max_max, direct);
        let worst_accel = results
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .map(|m| m.dynamics.tau_accel_max)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(row.tau_accel_max_max, worst_accel);
    }
    assert!(partly > 0, "some positions reach only part of the set");
    // Without [dynamics] the reduced dynamic values are NaN.
    let off = MetricSettings::for_robot(&robot);
    let row = reduce_position(&robot, Vec3::new(0.0, 0.0, -0.45), &set, robot.mode, &off);
    assert!(row.tau_hold_max_max.is_nan() && row.tau_accel_max_max.is_nan());
    assert!(row.cond_max.is_finite());
}

/// A small dynamic study: a path crossing the workspace boundary, per pose.
fn write_study(dir: &Path, extra: &str) -> std::path::PathBuf {
    let text = format!("{}{extra}", study_text("dynamic-path"));
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run_map(study: &Path, out: &Path, threads: usize) {
    study_command("map", study, out)
        .args(["--threads", &threads.to_string(), "--force"])
        .assert()
        .success();
}

/// Every CSV column against the HDF5 dataset of the same name (Python's csv and h5py).
const COMPARE: &str = r#"
import csv, json, math, sys
import h5py
with open(sys.argv[1], newline="") as f:
    reader = csv.reader(f)
    header = next(reader)
    rows = list(reader)
problems = []
with h5py.File(sys.argv[2], "r") as h5:
    datasets = sorted(h5.keys())
    attrs = {k: float(h5.attrs[k]) for k in h5.attrs if k.startswith("dynamics_")}
    for k, name in enumerate(header):
        ds = h5[name]
        data = ds[()]
        for i, row in enumerate(rows):
            cell, value = row[k], data[i]
            if ds.dtype.kind == "f":
                ok = (not math.isfinite(value)) if cell == "" else float(cell) == float(value)
            elif ds.dtype.kind == "u":
                ok = int(value) == (int(cell) if cell != "" else 0)
            else:
                ok = value.decode("ascii") == cell
            if not ok:
                problems.append(f"{name}[{i}]: csv {cell!r} h5 {value!r}")
                break
print(json.dumps({"rows": len(rows), "header": header, "datasets": datasets, "problems": problems, "attrs": attrs}))
"#;

/// The map's CSV (read back with Rust's float parser) equals Newton-Euler at its poses,
/// is empty where the pose is unreachable, and equals the HDF5 file in h5py.
#[test]
fn map_files_hold_newton_euler_and_agree() {
    let dir = fresh_dir("dynamic-maps", "files");
    let study = write_study(
        &dir,
        "[output]\nformats = [\"csv\", \"hdf5\"]\ncolumns = [\"cond\", \"singularity\"]\n",
    );
    let out = dir.join("out");
    run_map(&study, &out, 2);
    let (robot, mass) = paper();
    let text = std::fs::read_to_string(out.join("map.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut want = vec![
        "x_mm",
        "y_mm",
        "z_mm",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "reachable",
        "status",
        "cond",
        "singularity",
        "tau_hold_max_nm",
        "tau_accel_max_nm",
    ];
    let holds: Vec<String> = (1..=6).map(|j| format!("tau_hold{j}_nm")).collect();
    want.extend(holds.iter().map(String::as_str));
    assert_eq!(header, want);
    let (mut reachable, mut unreachable) = (0, 0);
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "row {i}");
        if cells[6] == "0" {
            // Nothing exists at an unreachable pose but its label (docs/model.md#missing-values).
            let singularity = header.iter().position(|h| *h == "singularity").unwrap();
            assert_eq!(cells[singularity], "unreachable", "row {i}: {line}");
            assert!(
                cells[8..]
                    .iter()
                    .enumerate()
                    .all(|(k, c)| k + 8 == singularity || c.is_empty()),
                "row {i}: {line}"
            );
            unreachable += 1;
            continue;
        }
        reachable += 1;
        if i % 37 != 0 {
            continue;
        }
        let numbers: Vec<f64> = cells[..6].iter().map(|c| c.parse().unwrap()).collect();
        let pose = Pose::from_mm_deg(numbers.try_into().unwrap());
        let hold = tau_at(&robot, &mass, &pose, &Twist::zeros());
        let written: Vec<f64> = cells[12..].iter().map(|c| c.parse().unwrap()).collect();
        // The pose read back from mm/deg text differs from the sampled one in the last
        // bits; the torques follow it smoothly.
        for j in 0..CHAINS {
            assert!(
                (written[j] - hold[j]).abs() <= 1e-9 * max_abs(&hold),
                "row {i} chain {}: {} vs {}",
                j + 1,
                written[j],
                hold[j]
            );
        }
        let max: f64 = cells[10].parse().unwrap();
        assert_eq!(max, max_abs(&written));
    }
    assert!(
        reachable > 1000 && unreachable > 100,
        "{reachable} / {unreachable}"
    );
    let v = python_json(COMPARE, &[&out.join("map.csv"), &out.join("map.h5")]);
    assert_eq!(v["rows"], 9000);
    assert_eq!(v["problems"], serde_json::json!([]));
    let mut sorted: Vec<String> = want.iter().map(|s| s.to_string()).collect();
    sorted.sort();
    assert_eq!(v["datasets"], serde_json::json!(sorted));
    assert_eq!(v["attrs"]["dynamics_accel_mps2"], 9.0);
    assert_eq!(v["attrs"]["dynamics_angular_accel_degps2"], 0.0);
}

/// The dynamic columns do not depend on the thread count (per pose and reduced).
#[test]
fn dynamic_maps_do_not_depend_on_the_thread_count() {
    let dir = fresh_dir("dynamic-maps", "threads");
    let study = write_study(&dir, "[output]\nformats = [\"csv\"]\n");
    let reduced = dir.join("reduced.toml");
    std::fs::write(&reduced, study_text("dynamic-reduced-threads")).unwrap();
    for (name, study) in [("pose", &study), ("reduced", &reduced)] {
        let maps: Vec<String> = [1, 2, 3]
            .iter()
            .map(|&threads| {
                let out = dir.join(format!("{name}-{threads}"));
                run_map(study, &out, threads);
                std::fs::read_to_string(out.join("map.csv")).unwrap()
            })
            .collect();
        assert!(maps[0].lines().next().unwrap().contains("tau_accel_max"));
        assert_eq!(maps[0], maps[1], "{name}: 1 and 2 threads");
        assert_eq!(maps[0], maps[2], "{name}: 1 and 3 threads");
    }
    let header = std::fs::read_to_string(dir.join("reduced-1/map.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.ends_with(",tau_hold_max_max_nm,tau_accel_max_max_nm"),
        "{header}"
    );
}

/// The shipped study runs, and at the symmetric centre the six holding torques are equal.
#[test]
fn the_shipped_dynamic_study_runs() {
    let dir = fresh_dir("dynamic-maps", "shipped");
    let out = dir.join("out");
    run_map(&repo("studies/paper-dynamic-map.toml"), &out, 2);
    let text = std::fs::read_to_string(out.join("map.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let centre = lines
        .find(|l| l.starts_with("0.0,0.0,-450.0,"))
        .expect("the grid holds the centre");
    let cells: Vec<&str> = centre.split(',').collect();
    let holds: Vec<f64> = (1..=6)
        .map(|j| cells[col(&format!("tau_hold{j}_nm"))].parse().unwrap())
        .collect();
    for t in &holds {
        assert!((t - holds[0]).abs() <= 1e-12 * holds[0].abs(), "{holds:?}");
    }
    assert!(out.join("map.h5").exists());
}

/// Two shards merged give the files of one run, dynamic columns included.
#[test]
fn sharded_dynamic_maps_merge_into_the_one_run_files() {
    let dir = fresh_dir("dynamic-maps", "shards");
    let study = repo("studies/paper-dynamic-map.toml");
    let (one, parts) = (dir.join("one"), dir.join("parts"));
    run_map(&study, &one, 2);
    for shard in ["1/2", "2/2"] {
        study_command("map", &study, &parts)
            .args(["--shard", shard])
            .assert()
            .success();
    }
    study_command("merge", &study, &parts).assert().success();
    let read = |d: &Path| std::fs::read_to_string(d.join("map.csv")).unwrap();
    assert_eq!(read(&one), read(&parts));
    let v = python_json(
        r#"
import json, sys
import h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
same = sorted(a.keys()) == sorted(b.keys()) and all(
    np.array_equal(a[k][()], b[k][()], equal_nan=a[k].dtype.kind == "f") for k in a.keys())
print(json.dumps({"same": bool(same), "tau": "tau_accel_max_nm" in a}))
"#,
        &[&one.join("map.h5"), &parts.join("map.h5")],
    );
    assert_eq!(v, serde_json::json!({"same": true, "tau": true}));
}

/// The (min, max) of `column` in `map.csv` with the row of the first occurrence of each,
/// empty cells left out.
fn column_extremes(csv: &Path, column: &str) -> ((f64, u64), (f64, u64)) {
    let mut reader = csv::Reader::from_path(csv).unwrap();
    let k = reader
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("no column {column}"));
    let mut lo = (f64::INFINITY, 0);
    let mut hi = (f64::NEG_INFINITY, 0);
    for (row, record) in reader.records().enumerate() {
        let cell = record.unwrap()[k].to_string();
        if cell.is_empty() {
            continue;
        }
        let v: f64 = cell.parse().unwrap();
        if v < lo.0 {
            lo = (v, row as u64);
        }
        if v > hi.0 {
            hi = (v, row as u64);
        }
    }
    (lo, hi)
}

/// summary.json gives the smallest and largest torque of the map and where they occur,
/// per pose and reduced, as the CSV columns have them.
#[test]
fn the_summary_gives_the_torque_extremes_of_the_map() {
    let dir = fresh_dir("dynamic-maps", "summary");
    let reduced = dir.join("reduced.toml");
    std::fs::write(&reduced, study_text("dynamic-reduced-summary")).unwrap();
    let cases = [
        (
            repo("studies/paper-dynamic-map.toml"),
            ["tau_hold_max_nm", "tau_accel_max_nm"],
        ),
        (reduced, ["tau_hold_max_max_nm", "tau_accel_max_max_nm"]),
    ];
    for (k, (study, columns)) in cases.iter().enumerate() {
        let out = dir.join(format!("out-{k}"));
        run_map(study, &out, 2);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        for column in columns {
            let ((lo, lo_row), (hi, hi_row)) = column_extremes(&out.join("map.csv"), column);
            let entry = &summary[*column];
            assert!(lo.is_finite() && hi > lo, "{column}: {lo} {hi}");
            assert_eq!(
                entry["min"]["value"].as_f64(),
                Some(lo),
                "{column}: {entry}"
            );
            assert_eq!(
                entry["max"]["value"].as_f64(),
                Some(hi),
                "{column}: {entry}"
            );
            assert_eq!(entry["min"]["index"].as_u64(), Some(lo_row), "{column}");
            assert_eq!(entry["max"]["index"].as_u64(), Some(hi_row), "{column}");
        }
    }
    // A map without [dynamics] has no torque entries.
    let out = dir.join("plain");
    run_map(&repo("studies/paper-fig3.toml"), &out, 2);
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!summary.contains("tau_"), "{summary}");
}
