//! `hexamap dynamics <study.toml>`: the written series read back by independent readers
//! (Python's csv module and h5py) and compared with each other and with a direct
//! Newton-Euler call, the power balance from the written series, unreachable stretches
//! reported with their times, and study errors that name the field and the fix.

use crate::common::{
    file_names, fresh_dir, hexamap, python_json, repo, study_template, study_text, write_file,
};
use hexamap::dynamics::{newton_euler, virtual_work};
use hexamap::input::dynamics_study::DynamicsStudy;
use hexamap::kinematics::solve_chains;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Writes `text` as `study.toml` in a fresh folder, its `{output}` replaced by the folder
/// `out/` beside it.
fn study_file(tag: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir = fresh_dir("dynamics-study", tag);
    let out = dir.join("out");
    let path = write_file(
        &dir,
        "study.toml",
        text.replace("{output}", &out.display().to_string()),
    );
    (path, out)
}

const READ_BACK: &str = r#"
import csv, json, math, sys
import h5py
with open(sys.argv[1], newline="") as f:
    reader = csv.reader(f)
    header = next(reader)
    rows = list(reader)
columns = {name: [row[k] for row in rows] for k, name in enumerate(header)}
problems = []
with h5py.File(sys.argv[2], "r") as h5:
    datasets = sorted(h5.keys())
    attributes = sorted(h5.attrs.keys())
    units = {name: h5[name].attrs["units"] for name in h5.keys()}
    units = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in units.items()}
    for name in header:
        if name not in h5:
            problems.append("no dataset " + name)
            continue
        data = h5[name][()]
        if len(data) != len(rows):
            problems.append(name + ": length")
            continue
        for k, cell in enumerate(columns[name]):
            if name == "status":
                if data[k].decode() != cell:
                    problems.append(name + " row " + str(k))
            elif cell == "":
                if not math.isnan(data[k]):
                    problems.append(name + " row " + str(k) + " not NaN")
            elif float(cell) != float(data[k]):
                problems.append(name + " row " + str(k) + ": " + cell + " vs " + repr(data[k]))
    study_toml = h5.attrs["study_toml"]
    robot_toml = h5.attrs["robot_toml"]
k = int(sys.argv[3])
print(json.dumps({
    "header": header,
    "rows": len(rows),
    "datasets": datasets,
    "attributes": attributes,
    "units": units,
    "problems": problems[:20],
    "study_toml": study_toml.decode() if isinstance(study_toml, bytes) else study_toml,
    "robot_toml": robot_toml.decode() if isinstance(robot_toml, bytes) else robot_toml,
    "row": {name: columns[name][k] for name in header},
    "series": {name: [float(v) if v != "" else None for v in columns[name]]
               for name in header if name.startswith(("tau", "theta_dot", "kinetic", "potential", "power", "t_s", "v", "w"))
               and not name.startswith(("tau_vw", "tau_motor"))},
}))
"#;

#[test]
fn written_series_agree_with_each_other_and_with_newton_euler() {
    let (path, out) = study_file("read-back", &study_text("pick-and-place"));
    let run = hexamap().arg("dynamics").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for needle in [
        "motor 1: max |tau|",
        "RMS",
        "largest f_b",
        "largest m_a",
        "every sample has dynamics",
        "check by virtual work",
        "ASSUMPTION",
    ] {
        assert!(stdout.contains(needle), "{needle}: {stdout}");
    }
    let k = 700;
    let index = k.to_string();
    let back = python_json(
        READ_BACK,
        &[
            &out.join("dynamics.csv"),
            &out.join("dynamics.h5"),
            Path::new(&index),
        ],
    );
    assert_eq!(
        back["problems"],
        serde_json::json!([]),
        "{}",
        back["problems"]
    );
    assert_eq!(back["rows"], 1201);
    check_columns_and_provenance(&back, &path);
    let study = DynamicsStudy::load(&path).unwrap();
    check_sample_against_newton_euler(&back["row"], &study, k);
    let series = &back["series"];
    check_summary_against_series(series, &out);
    check_power_balance(series, &study);
    check_replay(series, &path, &out);
    check_refused_then_forced(&path, &out);
}

/// The written series `name` (every sample).
fn series_of(series: &Value, name: &str) -> Vec<f64> {
    series[name]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// Every column is in both files, with its units; the HDF5 file carries the study and
/// the robot it ran.
fn check_columns_and_provenance(back: &Value, path: &Path) {
    let header: Vec<&str> = back["header"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    for name in [
        "t_s",
        "status",
        "theta1_deg",
        "theta_dot6_deg_s",
        "theta_ddot3_deg_s2",
        "tau1_nm",
        "tau6_nm",
        "f_b1_x_n",
        "f_b1_n",
        "f_c6_z_n",
        "f_c6_n",
        "f_a2_y_n",
        "f_a2_n",
        "m_a3_x_nm",
        "m_a3_nm",
        "v_pi1_x_m_s",
        "a_pi6_z_m_s2",
        "v_pa2_y_m_s",
        "a_pa3_x_m_s2",
        "v_g_arm4_z_m_s",
        "a_g_rod5_y_m_s2",
        "v_gp_x_m_s",
        "a_gp_z_m_s2",
        "kinetic_energy_j",
        "power_w",
        "tau_vw1_nm",
        "check_difference_nm",
    ] {
        assert!(header.contains(&name), "no column {name}");
    }
    // Every column a dataset, with its units.
    assert_eq!(back["datasets"].as_array().unwrap().len(), header.len());
    assert_eq!(back["units"]["tau1_nm"], "N·m");
    assert_eq!(back["units"]["f_b1_x_n"], "N");
    assert_eq!(back["units"]["a_pa3_x_m_s2"], "m/s^2");
    let study_text = std::fs::read_to_string(path).unwrap();
    assert_eq!(back["study_toml"], study_text.as_str());
    let robot =
        hexamap::input::robot_file::parse_str(back["robot_toml"].as_str().unwrap(), "robot_toml")
            .unwrap();
    assert_eq!(
        robot.chains,
        hexamap::robot::presets::preset("paper").unwrap().chains
    );
}

/// Sample `k` against a direct call at the trajectory's state.
fn check_sample_against_newton_euler(row: &Value, study: &DynamicsStudy, k: usize) {
    let cell = |name: &str| row[name].as_str().unwrap().parse::<f64>().unwrap();
    let t = cell("t_s");
    assert_eq!(t, study.times[k]);
    let (pose, twist, rate) = study.trajectory.at(t);
    let d = newton_euler(&study.robot, &study.mass, &pose, study.mode, &twist, &rate).unwrap();
    let vw = virtual_work(&study.robot, &study.mass, &pose, study.mode, &twist, &rate).unwrap();
    assert!(
        study.mass.external_wrench.norm() > 1.0,
        "the study's wrench is used"
    );
    assert_eq!(row["status"], "ok");
    for j in 0..6 {
        let c = &d.chains[j];
        let n = j + 1;
        assert_eq!(cell(&format!("tau{n}_nm")), c.tau);
        assert_eq!(
            cell(&format!("theta_dot{n}_deg_s")),
            c.theta_dot.to_degrees()
        );
        assert_eq!(cell(&format!("f_b{n}_n")), c.f_b.norm());
        assert_eq!(cell(&format!("f_c{n}_y_n")), c.f_c.y);
        assert_eq!(cell(&format!("f_a{n}_z_n")), c.f_a.z);
        assert_eq!(cell(&format!("m_a{n}_x_nm")), c.m_a.x);
        assert_eq!(cell(&format!("a_pa{n}_y_m_s2")), c.a_pa.y);
        assert_eq!(cell(&format!("v_g_rod{n}_z_m_s")), c.v_g_rod.z);
        assert_eq!(cell(&format!("tau_vw{n}_nm")), vw[j]);
        // The components make the magnitude.
        let f = (0..3)
            .map(|i| cell(&format!("f_c{n}_{}_n", ["x", "y", "z"][i])))
            .map(|v| v * v)
            .sum::<f64>();
        assert!((f.sqrt() - cell(&format!("f_c{n}_n"))).abs() < 1e-12);
    }
    assert!(cell("check_difference_nm") < 1e-9);
}

/// The summary JSON: peaks and RMS from the series itself.
fn check_summary_against_series(series: &Value, out: &Path) {
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("dynamics-summary.json")).unwrap())
            .unwrap();
    let times: Vec<f64> = series["t_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for j in 0..6 {
        let tau: Vec<f64> = series[format!("tau{}_nm", j + 1)]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let (k_max, max) =
            tau.iter().enumerate().fold(
                (0, 0.0f64),
                |a, (k, v)| if v.abs() > a.1 { (k, v.abs()) } else { a },
            );
        // Over time, by the trapezoid rule.
        let integral: f64 = (1..tau.len())
            .map(|k| 0.5 * (tau[k - 1].powi(2) + tau[k].powi(2)) * (times[k] - times[k - 1]))
            .sum();
        let rms = (integral / (times[times.len() - 1] - times[0])).sqrt();
        let motor = &summary["motors"][j];
        assert_eq!(motor["max_abs_tau_nm"].as_f64().unwrap(), max);
        assert_eq!(motor["at_s"].as_f64().unwrap(), times[k_max]);
        assert!((motor["rms_tau_nm"].as_f64().unwrap() - rms).abs() < 1e-12 * rms);
    }
    assert_eq!(summary["failed"]["count"], 0);
    assert!(
        summary["check"]["max_relative_difference"]
            .as_f64()
            .unwrap()
            < 1e-9
    );
    assert!(
        summary["mass_assumption"]
            .as_str()
            .unwrap()
            .contains("assumed")
    );
}

/// Power balance from the written series: Σ τ_j θ̇_j + W·ẋ = dE/dt, dE/dt by a
/// five-point difference of the written energies, away from the segments' joints (where
/// the jerk jumps).
fn check_power_balance(series: &Value, study: &DynamicsStudy) {
    let column = |name: &str| series_of(series, name);
    let times = column("t_s");
    let energy: Vec<f64> = column("kinetic_energy_j")
        .iter()
        .zip(column("potential_energy_j"))
        .map(|(k, p)| k + p)
        .collect();
    let twist: Vec<Vec<f64>> = ["vx_mm_s", "vy_mm_s", "vz_mm_s"]
        .iter()
        .map(|n| column(n).iter().map(|v| v / 1e3).collect())
        .chain(
            ["wx_deg_s", "wy_deg_s", "wz_deg_s"]
                .iter()
                .map(|n| column(n).iter().map(|v| v.to_radians()).collect()),
        )
        .collect();
    let tau: Vec<Vec<f64>> = (1..=6).map(|j| column(&format!("tau{j}_nm"))).collect();
    let rates: Vec<Vec<f64>> = (1..=6)
        .map(|j| {
            column(&format!("theta_dot{j}_deg_s"))
                .iter()
                .map(|v| v.to_radians())
                .collect()
        })
        .collect();
    let w = study.mass.external_wrench;
    let power: Vec<f64> = (0..times.len())
        .map(|k| {
            (0..6)
                .map(|j| tau[j][k] * rates[j][k] + w[j] * twist[j][k])
                .sum()
        })
        .collect();
    let written = column("power_w");
    let scale = power.iter().fold(0.0f64, |a, p| a.max(p.abs()));
    assert!(scale > 0.5, "a motion that needs power: {scale} W");
    let h = times[1] - times[0];
    let joints = [0.15, 0.2, 0.45];
    let mut checked = 0;
    for k in 2..times.len() - 2 {
        assert!((written[k] - power[k]).abs() <= 1e-9 * scale);
        if joints.iter().any(|j| (times[k] - j).abs() < 3.0 * h) {
            continue;
        }
        let de = (energy[k - 2] - 8.0 * energy[k - 1] + 8.0 * energy[k + 1] - energy[k + 2])
            / (12.0 * h);
        assert!(
            (power[k] - de).abs() <= 1e-6 * scale,
            "t = {}: power {} W, dE/dt {de} W",
            times[k],
            power[k]
        );
        checked += 1;
    }
    assert!(checked > 1100, "{checked}");
}

/// The time, pose, twist and rate columns of dynamics.csv make a trajectory CSV (rates
/// given, so each row is followed exactly): its run gives the same torques.
fn check_replay(series: &Value, path: &Path, out: &Path) {
    let times = series_of(series, "t_s");
    let tau: Vec<Vec<f64>> = (1..=6)
        .map(|j| series_of(series, &format!("tau{j}_nm")))
        .collect();
    let written = std::fs::read_to_string(out.join("dynamics.csv")).unwrap();
    let mut trajectory = String::new();
    for line in written.lines() {
        let cells: Vec<&str> = line.split(',').collect();
        let kept: Vec<&str> = cells[..20]
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != 7)
            .map(|(_, c)| *c)
            .collect();
        trajectory.push_str(&kept.join(","));
        trajectory.push('\n');
    }
    let replay_dir = path.parent().unwrap().join("replay");
    std::fs::create_dir_all(&replay_dir).unwrap();
    std::fs::write(replay_dir.join("motion.csv"), trajectory).unwrap();
    let replay = replay_dir.join("replay.toml");
    std::fs::write(
        &replay,
        study_template(
            "dynamics-replay",
            &[(
                "output",
                replay_dir.join("out").display().to_string().as_str(),
            )],
        ),
    )
    .unwrap();
    let replayed = DynamicsStudy::load(&replay).unwrap();
    assert_eq!(replayed.times.len(), times.len());
    let again = hexamap::run::dynamics::evaluate(&replayed);
    for (k, s) in again.iter().enumerate() {
        assert!((s.t - times[k]).abs() < 1e-12);
        let d = s.outcome.as_ref().unwrap();
        for j in 0..6 {
            assert!(
                (d.chains[j].tau - tau[j][k]).abs() <= 1e-9 * (1.0 + tau[j][k].abs()),
                "t = {}: motor {} {} vs {}",
                s.t,
                j + 1,
                d.chains[j].tau,
                tau[j][k]
            );
        }
    }
}

/// An existing output is refused, and replaced with --force.
fn check_refused_then_forced(path: &Path, out: &Path) {
    let again = hexamap().arg("dynamics").arg(path).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists: pass --force"));
    let forced = hexamap()
        .arg("dynamics")
        .arg(path)
        .args(["--force", "--quiet"])
        .output()
        .unwrap();
    assert!(forced.status.success() && forced.stdout.is_empty());
    let leftovers: Vec<_> = file_names(out)
        .into_iter()
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn an_unreachable_stretch_is_reported_with_its_times() {
    let dir = fresh_dir("dynamics-study", "unreachable");
    let run = hexamap()
        .arg("dynamics")
        .arg(repo("tests/data/good/dynamics-csv.toml"))
        .arg("--output")
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(
        run.status.code(),
        Some(1),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("dynamics-summary.json")).unwrap())
            .unwrap();
    let text = std::fs::read_to_string(dir.join("dynamics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let status = header.iter().position(|c| *c == "status").unwrap();
    let tau = header.iter().position(|c| *c == "tau1_nm").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // dt_s = 0.01 over 0.3 s: 31 samples, none skipped.
    assert_eq!(rows.len(), 31);
    let failed: Vec<(f64, &str)> = rows
        .iter()
        .filter(|r| r[status] != "ok")
        .map(|r| (r[0].parse().unwrap(), r[status]))
        .collect();
    assert!(!failed.is_empty() && failed.len() < 20, "{failed:?}");
    // One stretch around t = 0.15 s, and every value of those rows empty.
    assert!(failed.iter().any(|(t, _)| (t - 0.15).abs() < 1e-9));
    assert!(failed.iter().all(|(t, _)| *t > 0.05 && *t < 0.25));
    for r in rows.iter().filter(|r| r[status] != "ok") {
        assert_eq!(r[tau], "");
    }
    let listed = summary["failed"]["samples"].as_array().unwrap();
    assert_eq!(
        summary["failed"]["count"].as_u64().unwrap() as usize,
        failed.len()
    );
    for ((t, s), entry) in failed.iter().zip(listed) {
        assert_eq!(entry["t_s"].as_f64().unwrap(), *t);
        assert_eq!(entry["status"], *s);
        assert!(stdout.contains(&format!("t = {t} s: {s}")), "{stdout}");
    }
    // The RMS torque covers only the intervals whose two ends have dynamics.
    let t = |r: &Vec<&str>| r[0].parse::<f64>().unwrap();
    let kept: Vec<(f64, f64, f64, f64)> = rows
        .windows(2)
        .filter(|w| w[0][status] == "ok" && w[1][status] == "ok")
        .map(|w| {
            let (a, b): (f64, f64) = (w[0][tau].parse().unwrap(), w[1][tau].parse().unwrap());
            (t(&w[0]), t(&w[1]), a, b)
        })
        .collect();
    let time: f64 = kept.iter().map(|(t0, t1, _, _)| t1 - t0).sum();
    let integral: f64 = kept
        .iter()
        .map(|(t0, t1, a, b)| 0.5 * (a * a + b * b) * (t1 - t0))
        .sum();
    // One stretch of n failed samples leaves out n + 1 intervals of 0.01 s.
    assert!(
        (time - (0.3 - 0.01 * (failed.len() + 1) as f64)).abs() < 1e-9,
        "{time}"
    );
    assert!((summary["rms_time_s"].as_f64().unwrap() - time).abs() < 1e-12);
    let rms = (integral / time).sqrt();
    let written = summary["motors"][0]["rms_tau_nm"].as_f64().unwrap();
    assert!((written - rms).abs() <= 1e-12 * rms, "{written} vs {rms}");
    // And each is unreachable indeed, each reported sample reachable.
    let study = DynamicsStudy::load(&repo("tests/data/good/dynamics-csv.toml")).unwrap();
    for (k, &t) in study.times.iter().enumerate() {
        let (pose, _, _) = study.trajectory.at(t);
        let reachable = solve_chains(&study.robot, &pose, study.mode).is_ok();
        assert_eq!(reachable, rows[k][status] == "ok", "t = {t}");
    }
}

/// Each bad study: the file, the field and the fix.
#[test]
fn bad_studies_name_the_field_and_the_fix() {
    let base = study_text("dynamics-point-to-point");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "typo",
            base.replace("duration_s = 0.3", "duraton_s = 0.3"),
            "did you mean `duration_s`?",
        ),
        (
            "type",
            base.replace("\"point_to_point\"", "\"point_to_pont\""),
            "did you mean `point_to_point`?",
        ),
        (
            "zero-duration",
            base.replace("duration_s = 0.3", "duration_s = 0"),
            "`trajectory.duration_s` = 0: the duration (s) must be a positive number",
        ),
        (
            "both",
            base.replace(
                "kind = \"dynamics\"",
                "kind = \"dynamics\"\nsamples = 10\ndt_s = 0.01",
            ),
            "both `samples` and `dt_s` are given",
        ),
        (
            "one-sample",
            base.replace("kind = \"dynamics\"", "kind = \"dynamics\"\nsamples = 1"),
            "`samples` = 1: use 2 to",
        ),
        (
            "kind",
            base.replace("kind = \"dynamics\"", "kind = \"map\""),
            "a dynamics study has `kind = \"dynamics\"`",
        ),
        (
            "no-mass",
            base.replace("use = \"paper\"", "use = \"stewartjs\""),
            "has no mass model",
        ),
        (
            "spline",
            base.replace(
                "type = \"point_to_point\"",
                "type = \"csv\"\nfile = \"t.csv\"\nspline = \"cubic\"",
            )
            .replace(
                "from = [0, 0, -450, 0, 0, 0]\nto = [50, 0, -420, 0, 0, 0]\nduration_s = 0.3\n",
                "",
            ),
            "`trajectory.spline` = \"cubic\": use \"at_rest\"",
        ),
        (
            "csv-missing",
            base.replace(
                "type = \"point_to_point\"",
                "type = \"csv\"\nfile = \"none.csv\"",
            )
            .replace(
                "from = [0, 0, -450, 0, 0, 0]\nto = [50, 0, -420, 0, 0, 0]\nduration_s = 0.3\n",
                "",
            ),
            "`trajectory.file`:",
        ),
        (
            "jump",
            study_text("dynamics-bad-jump"),
            "`trajectory.segment[2]` (point_to_point) starts at [10.0, 0.0, -450.0, 0.0, 0.0, 0.0] but the segment before ends at [0.0, 0.0, -450.0, 0.0, 0.0, 0.0]",
        ),
        (
            "first-without-from",
            study_text("dynamics-bad-first-without-from"),
            "`trajectory.segment[1].from` is missing",
        ),
        (
            "segment-without-type",
            study_text("dynamics-bad-jump").replace("type = \"point_to_point\"\n", ""),
            "`trajectory.segment[2]` has no `type`: every segment of a sequence gives its own",
        ),
        (
            "trajectory-without-type",
            base.replace("type = \"point_to_point\"\n", ""),
            "`trajectory` has no `type`: give one of",
        ),
        (
            "format",
            format!("{base}[output]\nformats = [\"xlsx\"]\n"),
            "unknown format \"xlsx\"",
        ),
    ];
    for (tag, text, expected) in cases {
        let (path, _) = study_file(tag, &text);
        let error = DynamicsStudy::load(&path)
            .err()
            .unwrap_or_else(|| panic!("{tag} loads"))
            .to_string();
        assert!(
            error.starts_with(&path.display().to_string()) && error.contains(expected),
            "{tag}: {error}\nexpected: {expected}"
        );
        // The command says the same, with exit code 2.
        let run = hexamap().arg("dynamics").arg(&path).output().unwrap();
        assert_eq!(run.status.code(), Some(2), "{tag}");
        assert!(
            String::from_utf8_lossy(&run.stderr).contains(expected),
            "{tag}"
        );
    }
}

#[test]
fn sample_times_come_from_samples_dt_or_the_rows() {
    let base = study_text("dynamics-circle");
    let times = |extra: &str| {
        let tag = format!("times-{}", extra.replace(' ', ""));
        let (path, _) = study_file(&tag, &format!("{extra}\n{base}"));
        DynamicsStudy::load(&path).unwrap().times
    };
    let default = times("");
    assert_eq!(default.len(), 101);
    assert_eq!((default[0], default[100]), (0.0, 0.25));
    let stepped = times("dt_s = 0.01");
    assert_eq!(stepped.len(), 26);
    assert!((stepped[25] - 0.25).abs() < 1e-12);
    // A step that does not divide the duration: the end is sampled too.
    let odd = times("dt_s = 0.04");
    assert_eq!(odd.len(), 8);
    assert_eq!(odd[7], 0.25);
    assert_eq!(times("samples = 5"), vec![0.0, 0.0625, 0.125, 0.1875, 0.25]);
    let rows = DynamicsStudy::load(&repo("tests/data/good/dynamics-csv.toml")).unwrap();
    assert_eq!(rows.trajectory_type, "csv");
    assert!((rows.trajectory.duration() - 0.3).abs() < 1e-12);
}

/// The shipped study: a pick-and-place cycle that stays in the workspace, at rest at both
/// ends, with Newton-Euler and virtual work agreeing at every sample.
#[test]
fn the_shipped_paper_study_runs_every_sample() {
    let study = DynamicsStudy::load(&repo("studies/paper-dynamics.toml")).unwrap();
    assert!(study.check && study.mass.assumption.is_some());
    assert_eq!(study.times.len(), 1351);
    let samples = hexamap::run::dynamics::evaluate(&study);
    let summary = hexamap::run::dynamics::summarise(&samples);
    assert!(summary.failed.is_empty(), "{:?}", summary.failed);
    let (diff, relative, _) = summary.check.unwrap();
    assert!(relative < 1e-9, "{diff} {relative}");
    for end in [&samples[0], &samples[samples.len() - 1]] {
        assert!(end.twist.norm() < 1e-12 && end.rate.norm() < 1e-12);
    }
    assert!(summary.peak_tau.iter().all(|(tau, _)| *tau > 0.5));
}

/// The one-state flags still work without a study; a study takes none of them.
#[test]
fn the_study_argument_is_optional_and_excludes_the_one_state_flags() {
    let one = hexamap()
        .args(["dynamics", "--pose", "0,0,-450,0,0,0", "--json"])
        .output()
        .unwrap();
    assert!(one.status.success());
    let study = repo("studies/paper-dynamics.toml");
    for flags in [
        vec!["--pose", "0,0,-450,0,0,0"],
        vec!["--robot", "stewartjs"],
        vec!["--json"],
        vec!["--to", "0,0,-400,0,0,0"],
    ] {
        let run = hexamap()
            .arg("dynamics")
            .arg(&study)
            .args(&flags)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "{flags:?}");
        assert!(
            String::from_utf8_lossy(&run.stderr).contains("cannot be used with"),
            "{flags:?}"
        );
    }
    let neither = hexamap().arg("dynamics").output().unwrap();
    assert_eq!(neither.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&neither.stderr).contains("--pose"));
    let stray = hexamap()
        .args(["dynamics", "--pose", "0,0,-450,0,0,0", "--output", "x.csv"])
        .output()
        .unwrap();
    assert_eq!(stray.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&stray.stderr).contains("--output needs --to"));
}

/// `[robot.set]` reaches the mass model: a heavier platform at rest needs more torque, by
/// exactly the static torque of the added mass (the torques are linear in the masses).
#[test]
fn robot_set_changes_the_mass_model() {
    let text = |set: &str| study_template("dynamics-hold", &[("set", set)]);
    let torques = |tag: &str, set: &str| {
        let (path, _) = study_file(tag, &text(set));
        let study = DynamicsStudy::load(&path).unwrap();
        let samples = hexamap::run::dynamics::evaluate(&study);
        (
            study.mass.platform.mass,
            samples[0].outcome.as_ref().unwrap().tau(),
        )
    };
    let (m0, light) = torques("light", "");
    let (m1, heavy) = torques("heavy", "[robot.set]\nmass.platform_kg = 1.5");
    let (m2, heavier) = torques("heavier", "[robot.set]\nmass.platform_kg = 2.5");
    assert_eq!((m0, m1, m2), (0.5, 1.5, 2.5));
    for j in 0..6 {
        assert!(heavy[j].abs() > light[j].abs());
        // Equal steps of mass, equal steps of torque.
        assert!(((heavier[j] - heavy[j]) - (heavy[j] - light[j])).abs() < 1e-12);
    }
}

/// The RMS torque is over time: on unevenly spaced trajectory rows, each sample weighs
/// by the time it covers (trapezoid rule), which the plain mean of τ² would not give.
#[test]
fn rms_torque_weighs_uneven_samples_by_time() {
    let (path, out) = study_file("uneven", &study_text("dynamics-uneven"));
    std::fs::write(
        path.parent().unwrap().join("motion.csv"),
        "t_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n0,0,0,-450,0,0,0\n0.01,2,0,-449,0,0,0\n0.02,6,1,-447,0,0,1\n0.1,60,10,-430,2,0,5\n0.3,80,20,-420,3,1,8\n0.31,81,20,-420,3,1,8\n0.5,0,0,-450,0,0,0\n",
    )
    .unwrap();
    let run = hexamap()
        .arg("dynamics")
        .arg(&path)
        .args(["--quiet", "--no-plots"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(out.join("dynamics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 7);
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("dynamics-summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["rms_time_s"].as_f64().unwrap(), 0.5);
    for j in 1..=6 {
        let c = header
            .iter()
            .position(|h| *h == format!("tau{j}_nm"))
            .unwrap();
        let integral: f64 = rows
            .windows(2)
            .map(|w| 0.5 * (w[0][c].powi(2) + w[1][c].powi(2)) * (w[1][0] - w[0][0]))
            .sum();
        let over_time = (integral / 0.5).sqrt();
        let per_sample =
            (rows.iter().map(|r| r[c].powi(2)).sum::<f64>() / rows.len() as f64).sqrt();
        let written = summary["motors"][j - 1]["rms_tau_nm"].as_f64().unwrap();
        assert!(
            (written - over_time).abs() <= 1e-12 * over_time,
            "motor {j}: {written} vs {over_time}"
        );
        assert!(
            (per_sample - over_time).abs() > 0.01 * over_time,
            "motor {j}: the rows are too even to tell the two apart"
        );
    }
}
