//! `hexamap atlas` end to end: the Fig. 3 crossing against `hexamap pose`, a coarse and a
//! fine grid on the same surfaces, every sign change of a map refined (none lost, none
//! invented), boundary points on |K| = ρ or on the named actuator limit, and
//! thread-count determinism.

use crate::common::{
    hexamap, read_csv, repo, study_command, study_template, study_text, write_file,
};

use hexamap::kinematics::{Pose, solve_chains};
use hexamap::metrics::{MetricSettings, evaluate};
use hexamap::robot::presets::preset;
use hexamap::robot::{Robot, WorkingMode};
use serde_json::Value;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

fn temp_dir(tag: &str) -> PathBuf {
    crate::common::fresh_dir("atlas", tag)
}

type Row = HashMap<String, String>;

fn num(row: &Row, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = '{}'", row[key]))
}

/// Runs `hexamap atlas` on `study` into `out` and returns its rows and summary.
fn atlas(study: &Path, out: &Path, extra: &[&str]) -> (Vec<Row>, Value) {
    study_command("atlas", study, out)
        .arg("--force")
        .args(extra)
        .assert()
        .success();
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("atlas-summary.json")).unwrap())
            .unwrap();
    (read_csv(&out.join("atlas.csv")), summary)
}

fn write_study(dir: &Path, name: &str, text: &str) -> PathBuf {
    write_file(dir, &format!("{name}.toml"), text)
}

fn pose_of(row: &Row) -> [f64; 6] {
    ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"].map(|k| num(row, k))
}

fn coordinate(axis: &str) -> usize {
    ["x", "y", "z", "roll", "pitch", "yaw"]
        .iter()
        .position(|c| *c == axis)
        .unwrap()
}

/// `pose` moved by `ds` (mm or deg) along coordinate `k`.
fn moved(pose: [f64; 6], k: usize, ds: f64) -> Pose {
    let mut p = pose;
    p[k] += ds;
    Pose::from_mm_deg(p)
}

#[test]
fn the_fig3_crossing_is_refined_and_matches_hexamap_pose() {
    let out = temp_dir("fig3");
    let (rows, summary) = atlas(&repo("studies/paper-fig3.toml"), &out, &[]);
    assert!(out.join("atlas.h5").exists(), "the study asks for hdf5");
    let parallel: Vec<&Row> = rows.iter().filter(|r| r["type"] == "II").collect();
    assert_eq!(parallel.len(), 1, "{rows:?}");
    assert_eq!(summary["per_type"]["II"], 1);
    let row = parallel[0];
    let x = num(row, "x_mm");
    assert!(x > 150.0 && x < 200.0, "x = {x}");
    assert_eq!(row["axis"], "path");
    assert_eq!(row["converged"], "1");
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let det_at = |x: f64| {
        evaluate(
            &robot,
            &Pose::from_mm_deg([x, 0.0, -350.0, 0.0, 0.0, 0.0]),
            WorkingMode::ElbowOut,
            &settings,
        )
        .unwrap()
        .det_jx_n
    };
    // Within 1e-6 mm: det_jx changes sign across [x - 1e-6, x + 1e-6].
    assert!(
        det_at(x - 1e-6).signum() != det_at(x + 1e-6).signum(),
        "no sign change within 1e-6 mm of x = {x}"
    );
    // |det_jx_n| is no more than its slope times the tolerance.
    let slope = (det_at(x + 1e-3) - det_at(x - 1e-3)) / 2e-3;
    let value = num(row, "det_jx_n");
    assert!(
        value.abs() <= slope.abs() * 1e-6,
        "|det_jx_n| = {value:e}, slope {slope:e} per mm"
    );
    assert_eq!(num(row, "value"), value);
    // The metrics there are those `hexamap pose` gives at that pose.
    let pose_arg = format!("{x},0,-350,0,0,0");
    let output = hexamap()
        .args(["pose", "--robot", "paper", "--pose", &pose_arg, "--json"])
        .output()
        .unwrap();
    assert!(output.status.success());
    let json: Value = serde_json::from_slice(&output.stdout).unwrap();
    let close = |a: f64, b: f64, abs: f64| (a - b).abs() <= abs;
    assert!(close(json["det_jx_n"].as_f64().unwrap(), value, 1e-12));
    assert!(close(
        json["fe"][0].as_f64().unwrap(),
        num(row, "fe_min"),
        1e-9
    ));
    assert!(close(
        1.0 / json["cond"].as_f64().unwrap(),
        1.0 / num(row, "cond"),
        1e-12
    ));
    for j in 0..6 {
        assert!(close(
            json["theta_deg"][j].as_f64().unwrap(),
            num(row, &format!("theta{}_deg", j + 1)),
            1e-9
        ));
        assert!(close(
            json["ti"][j].as_f64().unwrap(),
            num(row, &format!("ti{}", j + 1)),
            1e-12
        ));
    }
}

#[test]
fn a_coarse_and_a_fine_grid_find_the_same_surfaces() {
    let dir = temp_dir("surfaces");
    let study = |name: &str, step: &str, tol: &str| {
        write_study(
            &dir,
            name,
            &study_template("xz-slice", &[("step", step), ("tolerance_mm", tol)]),
        )
    };
    let (coarse, _) = atlas(&study("coarse", "40", "1e-3"), &dir.join("coarse"), &[]);
    let (fine, _) = atlas(&study("fine", "10", "1e-6"), &dir.join("fine"), &[]);
    let mut checked = [0usize; 2];
    for (k, kind) in ["II", "boundary"].iter().enumerate() {
        for c in coarse.iter().filter(|r| r["type"] == *kind) {
            // The fine grid has the coarse grid's lines: the same crossing lies on the
            // same line, within both tolerances.
            let axis = coordinate(&c["axis"]);
            let p = pose_of(c);
            let nearest = fine
                .iter()
                .filter(|f| f["type"] == *kind && f["axis"] == c["axis"])
                .map(pose_of)
                .filter(|q| (0..6).all(|i| i == axis || (q[i] - p[i]).abs() < 1e-9))
                .map(|q| (q[axis] - p[axis]).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= 1e-3 + 1e-6,
                "{kind} at {p:?} (axis {}): nearest fine point {nearest} mm away",
                c["axis"]
            );
            checked[k] += 1;
        }
    }
    assert!(
        checked[0] >= 10 && checked[1] >= 50,
        "too few crossings: {checked:?}"
    );
}

/// The set of (node, axis) edges from the map's own CSV: det_jx sign changes between
/// reachable neighbours, and reachable/unreachable pairs.
fn map_edges(map: &[Row], shape: &[usize], axes: &[String]) -> [BTreeSet<(u64, String)>; 2] {
    let reachable: Vec<bool> = map.iter().map(|r| r["reachable"] == "1").collect();
    let positive: Vec<bool> = map
        .iter()
        .map(|r| {
            r["det_jx"]
                .parse::<f64>()
                .is_ok_and(|d| d.is_sign_positive())
        })
        .collect();
    let mut strides = vec![1usize; shape.len()];
    for k in (0..shape.len() - 1).rev() {
        strides[k] = strides[k + 1] * shape[k + 1];
    }
    let mut sets = [BTreeSet::new(), BTreeSet::new()];
    for i in 0..map.len() {
        for (a, &stride) in strides.iter().enumerate() {
            if (i / stride) % shape[a] + 1 == shape[a] {
                continue;
            }
            let n = i + stride;
            if reachable[i] && reachable[n] && positive[i] != positive[n] {
                sets[0].insert((i as u64, axes[a].clone()));
            }
            if reachable[i] != reachable[n] {
                sets[1].insert((i as u64, axes[a].clone()));
            }
        }
    }
    sets
}

#[test]
fn every_sign_change_of_the_map_is_refined_once() {
    let dir = temp_dir("counts");
    let study = repo("studies/paper-atlas.toml");
    let (rows, summary) = atlas(&study, &dir.join("atlas"), &["--formats", "csv"]);
    study_command("map", &study, &dir.join("map"))
        .args(["--force", "--formats", "csv"])
        .assert()
        .success();
    let map_summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("map/summary.json")).unwrap())
            .unwrap();
    let det_rows: Vec<&Row> = rows
        .iter()
        .filter(|r| r["quantity"] == "det_jx_n")
        .collect();
    assert_eq!(
        det_rows.len() as u64,
        map_summary["det_jx_sign_change_edges"].as_u64().unwrap()
    );
    assert_eq!(summary["det_jx_sign_change_edges"], det_rows.len());
    let shape: Vec<usize> = serde_json::from_value(map_summary["grid_shape"].clone()).unwrap();
    let axes: Vec<String> = serde_json::from_value(map_summary["grid_axes"].clone()).unwrap();
    let map = read_csv(&dir.join("map/map.csv"));
    let [det, boundary] = map_edges(&map, &shape, &axes);
    let edges_of = |rows: &[&Row]| -> BTreeSet<(u64, String)> {
        rows.iter()
            .map(|r| (r["node"].parse().unwrap(), r["axis"].clone()))
            .collect()
    };
    assert_eq!(edges_of(&det_rows), det, "det_jx sign changes");
    let boundary_rows: Vec<&Row> = rows.iter().filter(|r| r["type"] == "boundary").collect();
    assert_eq!(
        boundary_rows.len(),
        boundary.len(),
        "one row per boundary edge"
    );
    assert_eq!(edges_of(&boundary_rows), boundary, "boundary edges");
    assert!(det.len() > 1000 && boundary.len() > 1000);
    // Rows come sorted by edge, and the neighbour is the next node along the axis.
    let keys: Vec<(u64, usize)> = rows
        .iter()
        .map(|r| {
            let a = axes.iter().position(|x| *x == r["axis"]).unwrap();
            (r["node"].parse().unwrap(), a)
        })
        .collect();
    assert!(keys.windows(2).all(|w| w[0] <= w[1]));
    assert!(rows.iter().all(|r| r["converged"] == "1"));
}

/// ρ − |K| of chain j at `pose` (docs/model.md#inverse-kinematics), from the robot geometry directly.
fn ik_gap(robot: &Robot, pose: &Pose, j: usize) -> f64 {
    let chain = &robot.chains[j];
    let pi = pose.position + pose.rotation() * chain.bp;
    let d = pi - chain.ps;
    let (a, b) = (d.dot(&chain.r), d.dot(&chain.e.cross(&chain.r)));
    let k = (d.norm_squared() + chain.l * chain.l - chain.h * chain.h) / (2.0 * chain.l);
    a.hypot(b) - k.abs()
}

fn chain_of(status: &str) -> usize {
    status
        .rsplit("chain")
        .next()
        .unwrap()
        .parse::<usize>()
        .unwrap()
        - 1
}

#[test]
fn boundary_points_sit_on_the_named_limit() {
    // No IK solution: |K| = ρ for the named chain, within its slope times the tolerance.
    let dir = temp_dir("boundary");
    let (rows, _) = atlas(
        &repo("studies/paper-atlas-tilted.toml"),
        &dir.join("tilted"),
        &["--formats", "csv"],
    );
    let robot = preset("paper").unwrap();
    let mut no_ik = 0;
    for r in rows.iter().filter(|r| r["type"] == "boundary") {
        assert!(r["limit"].starts_with("no_ik_chain"), "{}", r["limit"]);
        let j = chain_of(&r["limit"]);
        let (p, k) = (pose_of(r), coordinate(&r["axis"]));
        let gap = ik_gap(&robot, &Pose::from_mm_deg(p), j);
        let slope =
            (ik_gap(&robot, &moved(p, k, 1e-4), j) - ik_gap(&robot, &moved(p, k, -1e-4), j)).abs()
                / 2e-4;
        assert!(
            gap >= 0.0 && gap <= slope * 1e-6 * 1.01 + 1e-15,
            "chain {}: ρ − |K| = {gap:e} m at {p:?}, slope {slope:e} m/mm",
            j + 1
        );
        no_ik += 1;
    }
    assert!(no_ik > 1000, "{no_ik}");

    // Actuator limits: θ_j at the named limit.
    let study = write_study(
        &dir,
        "limited",
        &study_template("xz-slice", &[("step", "20"), ("tolerance_mm", "1e-6")]).replace(
            "[sampler]",
            "[robot.set]\nlimits.theta_deg = [0, 90]\n[sampler]",
        ),
    );
    let (rows, summary) = atlas(&study, &dir.join("limited"), &[]);
    let mut limited = robot.clone();
    limited.limits.theta = [None; 6];
    let mut at_limit = 0;
    for r in rows
        .iter()
        .filter(|r| r["limit"].starts_with("theta_limit"))
    {
        let j = chain_of(&r["limit"]);
        let (p, k) = (pose_of(r), coordinate(&r["axis"]));
        let theta = num(r, &format!("theta{}_deg", j + 1));
        let theta_at = |pose: &Pose| {
            solve_chains(&limited, pose, WorkingMode::ElbowOut)
                .unwrap()
                .theta[j]
                .to_degrees()
        };
        let slope = (theta_at(&moved(p, k, 1e-4)) - theta_at(&moved(p, k, -1e-4))).abs() / 2e-4;
        let distance = (theta - 0.0).abs().min((theta - 90.0).abs());
        assert!(
            (0.0..=90.0).contains(&theta) && distance <= slope * 1e-6 * 1.01 + 1e-12,
            "θ{} = {theta} deg at {p:?}, slope {slope} deg/mm",
            j + 1
        );
        at_limit += 1;
    }
    assert!(at_limit > 20, "{at_limit}: {summary}");
}

#[test]
fn the_atlas_is_the_same_for_any_thread_count() {
    let dir = temp_dir("threads");
    let study = repo("studies/paper-atlas-tilted.toml");
    let mut outputs = Vec::new();
    for threads in ["1", "2", "8"] {
        let out = dir.join(threads);
        atlas(&study, &out, &["--threads", threads, "--formats", "csv"]);
        outputs.push(
            ["atlas.csv", "atlas-band.csv", "atlas-summary.json"]
                .map(|f| std::fs::read(out.join(f)).unwrap()),
        );
    }
    assert!(outputs[0][0].len() > 100_000);
    assert_eq!(outputs[0], outputs[1]);
    assert_eq!(outputs[0], outputs[2]);
}

#[test]
fn an_existing_atlas_is_kept_without_force() {
    let out = temp_dir("exists");
    let study = repo("studies/paper-fig3.toml");
    atlas(&study, &out, &[]);
    let stderr = hexamap()
        .args(["atlas", study.to_str().unwrap(), "--output"])
        .arg(&out)
        .assert()
        .code(2)
        .get_output()
        .stderr
        .clone();
    let stderr = String::from_utf8(stderr).unwrap();
    assert!(
        stderr.contains("atlas.csv' already exists: pass --force"),
        "{stderr}"
    );
    // A random sampler has no edges.
    let dir = temp_dir("random");
    let random = write_study(&dir, "random", &study_text("atlas-random"));
    let stderr = hexamap()
        .args(["atlas", random.to_str().unwrap(), "--output"])
        .arg(dir.join("o"))
        .assert()
        .code(2)
        .get_output()
        .stderr
        .clone();
    assert!(
        String::from_utf8(stderr)
            .unwrap()
            .contains("`sampler.kind` = \"random\": an atlas needs neighbours"),
    );
}

#[test]
fn a_six_dimensional_grid_refines_every_sign_change_on_every_axis() {
    let dir = temp_dir("6d");
    let mut text = study_text("grid-origin");
    for (axis, from, to, steps) in [
        ("x", 150, 210, 4),
        ("y", -20, 20, 3),
        ("z", -370, -330, 3),
        ("roll", -6, 6, 3),
        ("pitch", -6, 6, 3),
        ("yaw", -6, 6, 3),
    ] {
        text.push_str(&format!(
            "[[sampler.axis]]\ncoordinate = \"{axis}\"\nfrom = {from}\nto = {to}\nsteps = {steps}\n"
        ));
    }
    let study = write_study(&dir, "six", &text);
    let (rows, summary) = atlas(&study, &dir.join("atlas"), &[]);
    study_command("map", &study, &dir.join("map"))
        .arg("--force")
        .assert()
        .success();
    let map_summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("map/summary.json")).unwrap())
            .unwrap();
    let axes: Vec<String> = serde_json::from_value(map_summary["grid_axes"].clone()).unwrap();
    let shape: Vec<usize> = serde_json::from_value(map_summary["grid_shape"].clone()).unwrap();
    let [det, boundary] = map_edges(&read_csv(&dir.join("map/map.csv")), &shape, &axes);
    let of = |pick: &dyn Fn(&Row) -> bool| -> BTreeSet<(u64, String)> {
        rows.iter()
            .filter(|r| pick(r))
            .map(|r| (r["node"].parse().unwrap(), r["axis"].clone()))
            .collect()
    };
    assert_eq!(of(&|r| r["quantity"] == "det_jx_n"), det);
    assert_eq!(of(&|r| r["type"] == "boundary"), boundary);
    // 972 nodes: 972/4·3 edges along x, 972/3·2 along each other axis.
    assert_eq!(summary["edges_examined"], 729 + 5 * 648);
    // Crossings along the angle axes too, each refined to 1e-6 deg.
    let on_angles: Vec<&Row> = rows
        .iter()
        .filter(|r| {
            r["quantity"] == "det_jx_n" && ["roll", "pitch", "yaw"].contains(&r["axis"].as_str())
        })
        .collect();
    assert!(
        !on_angles.is_empty() && det.len() > 50,
        "{} det edges",
        det.len()
    );
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    for r in on_angles {
        let (p, k) = (pose_of(r), coordinate(&r["axis"]));
        let det = |ds: f64| {
            evaluate(&robot, &moved(p, k, ds), WorkingMode::ElbowOut, &settings)
                .unwrap()
                .det_jx
        };
        assert!(det(-1e-6).signum() != det(1e-6).signum(), "{p:?} along {k}");
    }
}

/// The angle between the rod and the mounting axis of chain j's joint at Pa (`at_arm`) or
/// at Pi, from the pose and θ_j, written out from the robot geometry.
fn cone_angle(robot: &Robot, pose: &Pose, theta_deg: f64, j: usize, at_arm: bool) -> f64 {
    let c = &robot.chains[j];
    let theta = theta_deg.to_radians();
    let arm = c.r * theta.cos() + c.e.cross(&c.r) * theta.sin();
    let pi = pose.position + pose.rotation() * c.bp;
    let rod = pi - (c.ps + arm * c.l);
    if at_arm {
        let m = robot.limits.pa_axis[j];
        let axis = arm * m.x + c.e * m.y + c.e.cross(&arm) * m.z;
        rod.angle(&axis)
    } else {
        (-rod).angle(&(pose.rotation() * robot.limits.pi_axis[j]))
    }
}

#[test]
fn cone_boundaries_sit_on_the_cone() {
    let dir = temp_dir("cones");
    let robot_file = repo("tests/data/good/paper_limits.toml");
    let text = std::fs::read_to_string(repo("studies/paper-atlas.toml"))
        .unwrap()
        .replace(
            "use = \"paper\"",
            &format!("use = \"{}\"", robot_file.display()),
        );
    let (rows, summary) = atlas(
        &write_study(&dir, "cones", &text),
        &dir.join("o"),
        &["--formats", "csv"],
    );
    let robot = hexamap::input::robot_file::load(robot_file.to_str().unwrap()).unwrap();
    let mut count = [0usize; 2];
    for r in rows.iter().filter(|r| r["limit"].starts_with("cone_")) {
        let at_arm = r["limit"].starts_with("cone_pa");
        let max = if at_arm {
            robot.limits.cone_pa
        } else {
            robot.limits.cone_pi
        }
        .unwrap();
        let j = chain_of(&r["limit"]);
        let (p, k) = (pose_of(r), coordinate(&r["axis"]));
        let theta = num(r, &format!("theta{}_deg", j + 1));
        let angle = cone_angle(&robot, &Pose::from_mm_deg(p), theta, j, at_arm);
        // The slope of the angle along the edge, by the IK without limits.
        let mut free = robot.clone();
        free.limits = hexamap::robot::Limits {
            cone_pa: None,
            cone_pi: None,
            theta: [None; 6],
            rod_diameter: None,
            ..free.limits
        };
        let angle_at = |ds: f64| {
            let pose = moved(p, k, ds);
            let ik = solve_chains(&free, &pose, WorkingMode::ElbowOut).unwrap();
            cone_angle(&robot, &pose, ik.theta[j].to_degrees(), j, at_arm)
        };
        let slope = (angle_at(1e-4) - angle_at(-1e-4)).abs() / 2e-4;
        assert!(
            angle <= max + 1e-12 && max - angle <= slope * 1e-6 * 1.01 + 1e-12,
            "{} at {p:?}: angle {angle} rad, cone {max} rad, slope {slope} rad/mm",
            r["limit"]
        );
        count[usize::from(!at_arm)] += 1;
    }
    assert!(count[0] > 100 && count[1] > 100, "{count:?}: {summary}");
}

/// Compares every column of atlas.csv with the dataset of the same name in atlas.h5,
/// read by h5py: numbers bit for bit (an empty cell is NaN), integers (empty is 0: no
/// chain), text; and checks the units of every dataset and the file's attributes.
const COMPARE_ATLAS: &str = r#"
import csv, json, math, sys
import h5py
with open(sys.argv[1], newline="") as f:
    reader = csv.reader(f)
    header = next(reader)
    rows = list(reader)
problems = []
with h5py.File(sys.argv[2], "r") as h5:
    names = sorted(h5.keys())
    attrs = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in h5.attrs.items()}
    for c, name in enumerate(header):
        if name not in h5:
            problems.append("no dataset " + name)
            continue
        d = h5[name]
        if "units" not in d.attrs:
            problems.append("no units on " + name)
        if d.shape != (len(rows),):
            problems.append(f"{name}: shape {d.shape}, {len(rows)} rows")
            continue
        values = d[()]
        for i, row in enumerate(rows):
            cell, v = row[c], values[i]
            if d.dtype.kind == "f":
                same = math.isnan(v) if cell == "" else float(cell) == float(v)
            elif d.dtype.kind in "iu":
                # A count that does not exist is the dataset's _FillValue.
                fill = d.attrs.get("_FillValue")
                same = (v == fill) if cell == "" else (int(v) == int(cell) and v != fill)
            else:
                same = v.decode().rstrip("\x00") == cell
            if not same:
                problems.append(f"{name} row {i}: csv {cell!r} h5 {v!r}")
                break
print(json.dumps({"problems": problems, "datasets": names, "attrs": attrs, "rows": len(rows)}))
"#;

#[test]
fn the_atlas_hdf5_read_by_h5py_equals_its_csv() {
    let out = temp_dir("h5py");
    let study = repo("studies/paper-atlas-tilted.toml");
    let (rows, summary) = atlas(&study, &out, &["--formats", "csv,hdf5"]);
    let report = crate::common::python_json(
        COMPARE_ATLAS,
        &[out.join("atlas.csv"), out.join("atlas.h5")],
    );
    assert_eq!(report["problems"], serde_json::json!([]), "{report}");
    assert_eq!(report["rows"].as_u64(), Some(rows.len() as u64));
    assert_eq!(
        Some(rows.len() as u64),
        summary["crossings"].as_u64(),
        "{summary}"
    );
    // Every kind of crossing of the tilted slice is in the file.
    for kind in ["II", "boundary"] {
        assert!(rows.iter().any(|r| r["type"] == kind), "no {kind} crossing");
    }
    let attrs = &report["attrs"];
    let study_text = std::fs::read_to_string(&study).unwrap();
    assert_eq!(attrs["study_toml"].as_str(), Some(study_text.as_str()));
    assert_eq!(attrs["robot"].as_str(), Some("paper"));
    assert_eq!(attrs["axes"].as_str(), Some("z,y,x"));
    assert!(
        attrs["robot_toml"].as_str().unwrap().contains("[chain"),
        "{attrs}"
    );
    let count = |kind: &str| {
        rows.iter()
            .filter(|r| r["type"] == kind)
            .count()
            .to_string()
    };
    assert_eq!(attrs["type_II_count"].as_str(), Some(count("II").as_str()));
    assert_eq!(
        attrs["boundary_count"].as_str(),
        Some(count("boundary").as_str())
    );
    assert_eq!(
        attrs["crossing_count"].as_str(),
        Some(rows.len().to_string().as_str())
    );
    let tolerance: f64 = attrs["tolerance_mm"].as_str().unwrap().parse().unwrap();
    assert_eq!(tolerance, 1e-6);
}

/// Tolerances finer than the floats can resolve along an edge (1e-15 mm; an edge of
/// 1e10 mm; a path from 1e308 mm) looped for ever in the refinement: the run now ends,
/// the points it could not bring within the tolerance marked `converged = 0`. A hang
/// fails after a generous deadline instead of stalling the suite.
#[test]
fn a_tolerance_finer_than_floats_resolve_ends_with_points_not_converged() {
    let dir = temp_dir("unresolvable");
    for (tag, from, to, tolerance) in [
        ("fine", "[0,0,-350,0,0,0]", "[2000,0,-350,0,0,0]", "1e-15"),
        ("long", "[0,0,-350,0,0,0]", "[1e10,0,-350,0,0,0]", "1e-15"),
        ("far", "[1e308,0,-350,0,0,0]", "[200,0,-350,0,0,0]", "1e-3"),
    ] {
        let text = study_template(
            "atlas-path",
            &[
                ("from", from),
                ("to", to),
                ("points", "11"),
                ("tolerance", tolerance),
            ],
        );
        let study = write_study(&dir, tag, &text);
        let out = dir.join(tag);
        let args = [
            "atlas".as_ref(),
            study.as_os_str(),
            "--output".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
            "--no-plots".as_ref(),
        ];
        let ended = crate::common::run_with_deadline(&dir, &args, 120);
        assert!(ended.status.success(), "{tag}: {}", ended.stderr);
        let rows = read_csv(&out.join("atlas.csv"));
        assert!(!rows.is_empty(), "{tag}: a crossing");
        assert!(
            rows.iter().any(|r| r["converged"] == "0"),
            "{tag}: a point the floats cannot bring within {tolerance} mm is marked converged = 0"
        );
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("atlas-summary.json")).unwrap())
                .unwrap();
        assert!(summary["not_converged"].as_u64().unwrap() >= 1, "{tag}");
        assert!(
            ended
                .stderr
                .contains("atlas points did not reach the tolerance (`converged` = 0"),
            "{tag}: a warning, even with --quiet: {}",
            ended.stderr
        );
    }
}

/// A path of 1e12 points aborted out of memory (exit 134, "memory allocation … failed");
/// a grid whose slab (the nodes of one value of its first axis) is as large likewise:
/// both are refused before anything is allocated or written, naming the count and the
/// limit.
#[test]
fn an_atlas_too_large_for_memory_is_refused_up_front() {
    let dir = temp_dir("too-large");
    let path = study_template(
        "atlas-path",
        &[
            ("from", "[0,0,-350,0,0,0]"),
            ("to", "[200,0,-350,0,0,0]"),
            ("points", "1000000000000"),
            ("tolerance", "1e-3"),
        ],
    );
    let mut grid = study_text("grid-origin");
    for (axis, steps) in [("x", 2), ("y", 100_000), ("z", 10_000_000)] {
        grid.push_str(&format!(
            "[[sampler.axis]]\ncoordinate = \"{axis}\"\nfrom = -1\nto = 1\nsteps = {steps}\n"
        ));
    }
    for (tag, text, count, fix) in [
        ("path", path, "1000000000000 nodes", "use fewer `points`"),
        (
            "grid",
            grid,
            "1000000000000 nodes",
            "the axes after the first (`y`, `z`)",
        ),
    ] {
        let study = write_study(&dir, tag, &text);
        let out = dir.join(tag);
        let args = [
            "atlas".as_ref(),
            study.as_os_str(),
            "--output".as_ref(),
            out.as_os_str(),
            "--no-plots".as_ref(),
        ];
        let ended = crate::common::run_with_deadline(&dir, &args, 120);
        assert_eq!(ended.status.code(), Some(2), "{tag}: {}", ended.stderr);
        for part in [count, "more than the", "half the memory available", fix] {
            assert!(
                ended.stderr.contains(part),
                "{tag}: `{part}` in {}",
                ended.stderr
            );
        }
        assert!(!out.exists(), "{tag}: nothing written");
    }
}

#[test]
fn ctrl_c_stops_an_atlas_between_slabs_and_leaves_nothing_behind() {
    let dir = crate::common::fresh_dir("atlas", "stopped");
    // 8 M nodes: far longer than the test waits, in slabs of a tenth of a second.
    let study = crate::common::write_file(
        &dir,
        "big.toml",
        "version = 1\n[robot]\nuse = \"paper\"\n[sampler]\nkind = \"grid\"\nfixed = [0, 0, -450, 0, 0, 0]\n[[sampler.axis]]\ncoordinate = \"z\"\nfrom = -600\nto = -300\nsteps = 200\n[[sampler.axis]]\ncoordinate = \"y\"\nfrom = -200\nto = 200\nsteps = 200\n[[sampler.axis]]\ncoordinate = \"x\"\nfrom = -200\nto = 200\nsteps = 200\n",
    );
    let out = dir.join("out");
    let log = dir.join("stderr.txt");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hexamap"))
        .args(["atlas", study.to_str().unwrap(), "--output"])
        .arg(&out)
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    // Once the run has said what it will take and started writing (observed states,
    // not a time): the banner and estimate come before the first node.
    let partial = out.join(".atlas-band.csv.partial");
    let said = |part: &str| std::fs::read_to_string(&log).unwrap().contains(part);
    while !partial.exists() || !said("estimated: ") {
        assert!(child.try_wait().unwrap().is_none(), "the atlas ended early");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "Ctrl-C did not stop the atlas"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let stderr = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("8000000 nodes (grid 200 x 200 x 200)"),
        "{stderr}"
    );
    assert!(
        stderr.contains("stopped after") && stderr.contains("nothing was written"),
        "{stderr}"
    );
    let left = crate::common::file_names(&out);
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// The `(crossings, near-singular nodes, edges, exact)` an `atlas --estimate` printed.
fn estimated(stdout: &str) -> (u64, u64, u64, bool) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("estimated: "))
        .unwrap_or_else(|| panic!("no estimate in {stdout}"));
    let words: Vec<&str> = line.split([' ', ',']).filter(|w| !w.is_empty()).collect();
    let after = |word: &str| -> u64 {
        let at = words.iter().position(|w| *w == word).unwrap();
        words[at - 1].parse().unwrap()
    };
    let exact = line.contains("exactly");
    (
        after("crossings"),
        after("near-singular"),
        after("edges"),
        exact,
    )
}

fn summary_u64(summary: &Value, key: &str) -> u64 {
    summary[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} in {summary}"))
}

#[test]
fn an_atlas_estimate_is_exact_on_a_grid_it_samples_whole_and_writes_nothing() {
    let dir = temp_dir("estimate-small");
    let study = repo("tests/data/studies/atlas-estimate-small.toml");
    let out = dir.join("out");
    let printed = hexamap()
        .args(["atlas", study.to_str().unwrap(), "--estimate", "--output"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&printed.get_output().stdout).into_owned();
    assert!(!out.exists(), "--estimate wrote {out:?}");
    for part in [
        "2304 nodes (grid 16 x 12 x 12)",
        "memory: needs about",
        "disk: needs about",
    ] {
        assert!(stdout.contains(part), "`{part}` in {stdout}");
    }
    let (crossings, band, edges, exact) = estimated(&stdout);
    assert!(exact, "{stdout}");
    let (rows, summary) = atlas(&study, &out, &[]);
    assert_eq!(crossings, rows.len() as u64, "{stdout}");
    assert_eq!(crossings, summary_u64(&summary, "crossings"));
    assert_eq!(edges, summary_u64(&summary, "edges_examined"));
    assert_eq!(
        band,
        summary["near_singular"]["nodes_any"].as_u64().unwrap()
    );
    assert!(
        crossings > 100,
        "the study crosses singularities and the boundary"
    );
}

#[test]
fn an_atlas_estimate_of_the_shipped_study_is_within_a_third_of_its_run() {
    let dir = temp_dir("estimate-shipped");
    let study = repo("studies/paper-atlas.toml");
    let out = dir.join("out");
    let printed = hexamap()
        .args(["atlas", study.to_str().unwrap(), "--estimate", "--output"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&printed.get_output().stdout).into_owned();
    let (crossings, _, edges, exact) = estimated(&stdout);
    assert!(!exact, "a sample of the grid: {stdout}");
    let (rows, summary) = atlas(&study, &out, &["--no-plots"]);
    assert_eq!(edges, summary_u64(&summary, "edges_examined"));
    let found = rows.len() as f64;
    assert!(
        (crossings as f64 - found).abs() <= found / 3.0,
        "estimated {crossings} crossings, found {found}"
    );
    // The files' size, within a third of what was written.
    let written: u64 = [
        "atlas.csv",
        "atlas-band.csv",
        "atlas-summary.json",
        "atlas.h5",
    ]
    .iter()
    .map(|f| std::fs::metadata(out.join(f)).unwrap().len())
    .sum();
    let said = stdout
        .split(", ")
        .find(|part| part.ends_with("of files"))
        .and_then(|part| part.split(' ').next())
        .and_then(|mb| mb.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("a size in MB in {stdout}"))
        * 1e6;
    assert!(
        (said - written as f64).abs() <= written as f64 / 3.0,
        "estimated {said} bytes, wrote {written}"
    );
}

#[test]
fn an_atlas_that_cannot_fit_is_estimated_in_a_moment_and_refused_before_it_starts() {
    let dir = temp_dir("estimate-huge");
    let study = repo("tests/data/studies/atlas-estimate-huge.toml");
    let out = dir.join("out");
    let estimate = [
        "atlas".as_ref(),
        study.as_os_str(),
        "--estimate".as_ref(),
        "--output".as_ref(),
        out.as_os_str(),
    ];
    let ended = crate::common::run_with_deadline(&dir, &estimate, 120);
    assert_eq!(ended.status.code(), Some(0), "{}", ended.stderr);
    assert!(
        ended.stdout.contains("28797376413001 nodes"),
        "{}",
        ended.stdout
    );
    assert!(ended.stdout.contains("it does not fit"), "{}", ended.stdout);
    let run = [
        "atlas".as_ref(),
        study.as_os_str(),
        "--no-plots".as_ref(),
        "--output".as_ref(),
        out.as_os_str(),
    ];
    let ended = crate::common::run_with_deadline(&dir, &run, 120);
    assert_eq!(ended.status.code(), Some(2), "{}", ended.stderr);
    for part in ["`sampler`", "more than the", "half the memory available"] {
        assert!(ended.stderr.contains(part), "`{part}` in {}", ended.stderr);
    }
    assert!(!out.exists(), "nothing written");
}
