//! The binary, driven as a user drives it.

use crate::common::{bad_files, data, fresh_dir, hexamap, json_of};
use hexamap::kinematics::Pose;
use hexamap::metrics::{MetricSettings, evaluate};
use hexamap::robot::presets::preset;
use serde_json::Value;

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn pose_json_carries_every_metric_under_its_name_and_equals_the_library() {
    let v = json_of(&[
        "pose",
        "--robot",
        "paper",
        "--pose",
        "120,-40,-400,3,-4,10",
        "--json",
    ]);
    let robot = preset("paper").unwrap();
    let m = evaluate(
        &robot,
        &Pose::from_mm_deg([120.0, -40.0, -400.0, 3.0, -4.0, 10.0]),
        robot.mode,
        &MetricSettings::for_robot(&robot),
    )
    .unwrap();
    for (key, len) in [
        ("theta_deg", 6),
        ("ti", 6),
        ("eig", 6),
        ("eigt", 3),
        ("eigr", 3),
        ("fcap", 6),
        ("vcap", 6),
        ("fmax", 6),
        ("vmax", 6),
        ("stiff", 6),
        ("fe", 3),
        ("fe6", 6),
        ("ve6", 6),
        ("jx", 36),
        ("jq", 6),
        ("j", 36),
    ] {
        assert_eq!(v[key].as_array().map(Vec::len), Some(len), "{key}");
    }
    for key in [
        "det_jx", "det_jq", "det_jx_n", "cond", "fe_min", "fe_mid", "fe_max",
    ] {
        assert!(v[key].is_f64(), "{key}");
    }
    assert_eq!(v["reachable"], 1);
    assert_eq!(v["status"], "ok");
    // Shortest round-trip floats: the JSON holds exactly the library's numbers.
    assert_eq!(numbers(&v["eig"]), m.eig.to_vec());
    assert_eq!(numbers(&v["fmax"]), m.fmax.to_vec());
    assert_eq!(
        numbers(&v["theta_deg"]),
        m.theta.map(f64::to_degrees).to_vec()
    );
    assert_eq!(v["cond"].as_f64().unwrap(), m.cond);
    assert_eq!(v["in_band_t"].as_u64().unwrap(), u64::from(m.in_band_t));
    // J = Jq⁻¹·Jx, row-major.
    let (jx, jq, j) = (numbers(&v["jx"]), numbers(&v["jq"]), numbers(&v["j"]));
    for k in 0..36 {
        assert!((j[k] - jx[k] / jq[k / 6]).abs() <= 1e-12 * j[k].abs().max(1.0));
    }
}

#[test]
fn an_unreachable_pose_is_reported_not_failed() {
    let v = json_of(&["pose", "--pose", "900,0,-450,0,0,0", "--json"]);
    assert_eq!(v["reachable"], 0);
    assert!(v["status"].as_str().unwrap().starts_with("no_ik_chain"));
    assert!(v["reason"].as_str().unwrap().contains("cannot reach"));
    assert!(v.get("eig").is_none());
    let text = hexamap()
        .args(["pose", "--pose", "900,0,-450,0,0,0"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    assert!(String::from_utf8(text).unwrap().contains("unreachable"));
}

#[test]
fn text_report_has_every_section() {
    let out = hexamap()
        .args(["pose", "--pose", "0,0,-450,0,0,0"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    for part in [
        "theta (deg)",
        "det_jx",
        "eigt",
        "in band: no",
        "fcap",
        "stiff",
        "fe_min",
        "6-D force ellipsoid",
        "35.49",
    ] {
        assert!(text.contains(part), "missing {part}:\n{text}");
    }
}

#[test]
fn fk_inverts_pose_through_the_command_line() {
    let pose = "40,25,-420,2,-3,5";
    let v = json_of(&["pose", "--pose", pose, "--json"]);
    let theta: Vec<String> = numbers(&v["theta_deg"])
        .iter()
        .map(|t| t.to_string())
        .collect();
    let fk = json_of(&[
        "fk",
        "--theta",
        &theta.join(","),
        "--guess",
        "30,20,-430,0,0,0",
        "--json",
    ]);
    assert_eq!(fk["converged"], true);
    let got = numbers(&fk["pose_mm_deg"]);
    let want = [40.0, 25.0, -420.0, 2.0, -3.0, 5.0];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-6, "{got:?}");
    }
    hexamap()
        .args(["fk", "--theta", "0,0,0,0,0,0"])
        .assert()
        .code(1);
}

#[test]
fn robot_show_toml_loads_back_through_the_command_line() {
    for name in ["paper", "stewartjs"] {
        let toml = hexamap()
            .args(["robot", "show", name, "--toml"])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        let dir = fresh_dir("cli", name);
        let file = dir.join("robot.toml");
        std::fs::write(&file, &toml).unwrap();
        let again = hexamap()
            .args(["robot", "show", file.to_str().unwrap(), "--toml"])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        let strip_name = |t: &[u8]| {
            String::from_utf8(t.to_vec())
                .unwrap()
                .lines()
                .filter(|l| !l.starts_with("name"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(strip_name(&toml), strip_name(&again), "{name}");
        let shown = hexamap()
            .args(["robot", "show", name])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        assert!(!shown.is_empty());
    }
    let list = hexamap()
        .args(["robot", "list"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    assert_eq!(String::from_utf8(list).unwrap(), "paper\nstewartjs\n");
}

#[test]
fn every_bad_command_line_gives_its_expected_error() {
    let mut seen = 0;
    for (path, expected) in bad_files(&data("bad"), |name| name.ends_with(".args")) {
        let args = std::fs::read_to_string(&path).unwrap();
        let out = hexamap()
            .args(args.split_whitespace())
            .assert()
            .failure()
            .get_output()
            .clone();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(
            stderr.contains(&expected),
            "{}: expected '{expected}' in:\n{stderr}",
            path.display()
        );
        assert!(!stderr.contains("panicked"), "{}", path.display());
        seen += 1;
    }
    assert!(seen >= 6);
}

#[test]
fn bad_robot_files_fail_on_the_command_line_with_their_message() {
    let mut seen = 0;
    let robot_files = |name: &str| name.ends_with(".toml") && !name.starts_with("study-");
    for (path, expected) in bad_files(&data("bad"), robot_files) {
        let out = hexamap()
            .args(["robot", "show", path.to_str().unwrap()])
            .assert()
            .code(2)
            .get_output()
            .clone();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(
            stderr.contains(&expected),
            "{}: expected '{expected}' in:\n{stderr}",
            path.display()
        );
        assert!(
            stderr.contains(path.file_name().unwrap().to_str().unwrap()),
            "the message names the file"
        );
        seen += 1;
    }
    assert!(seen >= 10, "only {seen} bad robot files");
    let out = hexamap()
        .args(["pose", "--robot", "papr", "--pose", "0,0,-450,0,0,0"])
        .assert()
        .code(2)
        .get_output()
        .clone();
    assert!(
        String::from_utf8(out.stderr).unwrap().contains("paper"),
        "suggests the preset"
    );
}

/// `robot new` prints a file that loads as the `paper` preset: the parametric one to the
/// same explicit file, the explicit one to the same derived geometry; every key is
/// commented.
#[test]
fn robot_new_prints_a_commented_file_that_loads_as_the_paper_robot() {
    let stdout = |args: &[&str]| -> String {
        let out = hexamap()
            .args(args)
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        String::from_utf8(out).unwrap()
    };
    let dir = fresh_dir("cli", "robot-new");
    for (form, shown) in [("--parametric", "--toml"), ("--explicit", "")] {
        let text = stdout(&["robot", "new", form]);
        // Every key is explained on its line or in a comment that names it.
        let comments: Vec<&str> = text
            .lines()
            .filter_map(|l| l.split_once('#'))
            .map(|c| c.1)
            .collect();
        let keys = text
            .lines()
            .filter(|l| !l.trim_start().starts_with('#') && l.contains(" = "));
        for line in keys {
            let key = line.split(" = ").next().unwrap().trim();
            let named = comments
                .iter()
                .any(|c| c.split_whitespace().any(|w| w == key));
            assert!(
                line.contains('#') || named,
                "{form}: a key without a comment: {line}"
            );
        }
        let file = dir.join(format!("robot{form}.toml"));
        std::fs::write(&file, &text).unwrap();
        let path = file.to_str().unwrap();
        let args = |robot: &str| -> Vec<String> {
            let mut a = vec!["robot".to_string(), "show".into(), robot.into()];
            a.extend((!shown.is_empty()).then(|| shown.to_string()));
            a
        };
        let mine = stdout(&args(path).iter().map(String::as_str).collect::<Vec<_>>());
        let paper = stdout(&args("paper").iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(mine, paper, "{form}");
    }
    assert_eq!(
        stdout(&["robot", "new"]),
        stdout(&["robot", "new", "--parametric"])
    );
    let help = stdout(&["robot", "--help"]);
    assert!(help.contains("docs/model.md"), "{help}");
}

/// The actuator angles of `pose` (mm, degrees) as `fk --theta` takes them.
fn theta_of(pose: &str) -> String {
    let v = json_of(&["pose", "--pose", pose, "--json"]);
    let theta: Vec<String> = numbers(&v["theta_deg"])
        .iter()
        .map(|t| t.to_string())
        .collect();
    theta.join(",")
}

#[test]
fn fk_from_home_warns_exactly_when_the_answer_is_across_det_jx_zero() {
    // (100, 0, −350 mm) lies on the home pose's side of det_jx = 0, (250, 0, −350 mm) and a
    // 20° roll at −300 mm on the other (docs/model.md#forward-kinematics).
    for (pose, across) in [
        ("100,0,-350,0,0,0", false),
        ("250,0,-350,0,0,0", true),
        ("0,0,-300,20,0,0", true),
    ] {
        let theta = theta_of(pose);
        let out = hexamap().args(["fk", "--theta", &theta]).assert().success();
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert_eq!(
            stderr.contains("warning: the answer lies across a type II singularity"),
            across,
            "{pose}: {stderr}"
        );
        let fk = json_of(&["fk", "--theta", &theta, "--json"]);
        assert_eq!(fk["across_type_ii"], across, "{fk}");
        let (det, guess) = (
            fk["det_jx"].as_f64().unwrap(),
            fk["guess_det_jx"].as_f64().unwrap(),
        );
        assert_eq!(det.signum() != guess.signum(), across);
        if !across {
            let want = numbers(&serde_json::json!(
                pose.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            ));
            for (g, w) in numbers(&fk["pose_mm_deg"]).iter().zip(want) {
                assert!((g - w).abs() < 1e-6, "{fk}");
            }
        }
    }
    let help = hexamap().args(["fk", "--help"]).assert().success();
    let help = String::from_utf8_lossy(&help.get_output().stdout).to_string();
    assert!(help.contains("best-conditioned height"), "{help}");
    assert!(!help.contains("mid-way"), "{help}");
}

#[test]
fn the_exit_codes_are_listed_in_the_help_and_given_as_listed() {
    let help = hexamap().arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout).into_owned();
    for code in [
        "Exit codes:",
        "  0  done",
        "  1  done, but",
        "  2  an error",
        "  3  stopped",
    ] {
        assert!(help.contains(code), "`{code}` in {help}");
    }
    let code = |args: &[&str]| hexamap().args(args).output().unwrap().status.code();
    // 0: an unreachable pose is a report, not a failure.
    assert_eq!(
        code(&["pose", "--robot", "paper", "--pose", "0,0,0,0,0,0"]),
        Some(0)
    );
    // 1: a state without dynamics.
    assert_eq!(code(&["dynamics", "--pose", "0,0,-2000,0,0,0"]), Some(1));
    // 2: bad input, of the command line or of a file.
    assert_eq!(code(&["map", "no-such-study.toml"]), Some(2));
    assert_eq!(code(&["map", "--no-such-option"]), Some(2));
}

#[test]
fn the_band_takes_fractions_and_its_default_reads_as_one() {
    let help = hexamap().args(["pose", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout).into_owned();
    assert!(help.contains("[default: 1/9,9]"), "{help}");
    let json = |extra: &[&str]| {
        let out = hexamap()
            .args([
                "pose",
                "--robot",
                "paper",
                "--pose",
                "0,0,-450,5,0,0",
                "--json",
            ])
            .args(extra)
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let default = json(&[]);
    assert_eq!(json(&["--band", "1/9,9"]), default);
    assert_eq!(json(&["--band", "0.1111111111111111,9"]), default);
    assert_ne!(json(&["--band", "1/8,8"]), default);
    let bad = hexamap()
        .args([
            "pose",
            "--robot",
            "paper",
            "--pose",
            "0,0,-450,0,0,0",
            "--band",
            "1/x,9",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("'1/x' is not a finite number or fraction")
    );
}
