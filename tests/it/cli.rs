//! The binary, driven as a user drives it.

use crate::common::{bad_files, data, fresh_dir, hexamap, json_of, stdout_of};
use hexamap::kinematics::Pose;
use hexamap::metrics::{MetricSettings, evaluate};
use hexamap::robot::Robot;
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

/// `--toml --exact` is the exact text (the one output files and digests keep): it loads
/// back to the same robot, so showing the loaded file gives the same text.
#[test]
fn robot_show_toml_loads_back_through_the_command_line() {
    for name in ["paper", "stewartjs"] {
        let toml = hexamap()
            .args(["robot", "show", name, "--toml", "--exact"])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        let dir = fresh_dir("cli", name);
        let file = dir.join("robot.toml");
        std::fs::write(&file, &toml).unwrap();
        let again = hexamap()
            .args(["robot", "show", file.to_str().unwrap(), "--toml", "--exact"])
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

/// The numbers of a robot file's text: every token of a line that is not a comment, a
/// string or a table header, outside its `# comment`.
fn number_tokens(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('[') && !l.contains('"'))
        .filter_map(|l| l.split('#').next()?.split_once(" = "))
        .flat_map(|(_, value)| {
            value
                .split(|c: char| c == '[' || c == ']' || c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Every number two robots hold, side by side, with the tolerance `robot show --toml`
/// promises for it: 1e-9 mm for lengths, 1e-12 for unit vectors (2e-12: the loader
/// normalises them) and 1e-12 relative to the largest value of the same kind otherwise.
fn paired_quantities(a: &Robot, b: &Robot) -> Vec<(String, f64, f64, f64)> {
    let mut out = Vec::new();
    let mut push = |what: String, x: &[f64], y: &[f64], tolerance: f64| {
        assert_eq!(x.len(), y.len(), "{what}");
        for (i, (x, y)) in x.iter().zip(y).enumerate() {
            out.push((format!("{what}[{i}]"), *x, *y, tolerance));
        }
    };
    let length = 1e-12; // m: 1e-9 mm
    let relative = |values: &[f64]| 1e-12 * values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (j, (c, d)) in a.chains.iter().zip(&b.chains).enumerate() {
        push(
            format!("chain {j} ps"),
            c.ps.as_slice(),
            d.ps.as_slice(),
            length,
        );
        push(
            format!("chain {j} bp"),
            c.bp.as_slice(),
            d.bp.as_slice(),
            length,
        );
        push(format!("chain {j} l, h"), &[c.l, c.h], &[d.l, d.h], length);
        for (what, u, v) in [("e", c.e, d.e), ("r", c.r, d.r), ("er", c.er, d.er)] {
            push(
                format!("chain {j} {what}"),
                u.as_slice(),
                v.as_slice(),
                2e-12,
            );
        }
    }
    let (la, lb) = (&a.limits, &b.limits);
    let angles = |l: &hexamap::robot::Limits| -> Vec<f64> {
        let mut v: Vec<f64> = l
            .theta
            .iter()
            .flatten()
            .flat_map(|&(lo, hi)| [lo, hi])
            .collect();
        v.extend(l.cone_pa);
        v.extend(l.cone_pi);
        v
    };
    assert_eq!(la.theta.map(|t| t.is_some()), lb.theta.map(|t| t.is_some()));
    assert_eq!(la.cone_pa.is_some(), lb.cone_pa.is_some());
    assert_eq!(la.cone_pi.is_some(), lb.cone_pi.is_some());
    let angles_a = angles(la);
    push("angles".into(), &angles_a, &angles(lb), relative(&angles_a));
    for j in 0..6 {
        let (pa, pb) = (la.pa_axis[j], lb.pa_axis[j]);
        push(format!("pa_axis {j}"), pa.as_slice(), pb.as_slice(), 2e-12);
        let (pa, pb) = (la.pi_axis[j], lb.pi_axis[j]);
        push(format!("pi_axis {j}"), pa.as_slice(), pb.as_slice(), 2e-12);
    }
    let diameters = (
        la.rod_diameter.into_iter().collect::<Vec<_>>(),
        lb.rod_diameter.into_iter().collect::<Vec<_>>(),
    );
    push("rod_diameter".into(), &diameters.0, &diameters.1, length);
    let stiffness = a.actuator_stiffness;
    push(
        "stiffness".into(),
        &stiffness,
        &b.actuator_stiffness,
        relative(&stiffness),
    );
    assert_eq!(a.mass.is_some(), b.mass.is_some());
    if let (Some(m), Some(n)) = (&a.mass, &b.mass) {
        type Of = fn(&hexamap::robot::mass::MassModel, usize) -> f64;
        let per_chain: [(&str, Of); 8] = [
            ("arm kg", |m, j| m.arms[j].mass),
            ("c_ml", |m, j| m.arms[j].c_ml),
            ("arm inertia", |m, j| m.arms[j].inertia),
            ("rotor inertia", |m, j| m.arms[j].rotor_inertia),
            ("gear ratio", |m, j| m.arms[j].gear_ratio),
            ("rod kg", |m, j| m.rods[j].mass),
            ("c_mh", |m, j| m.rods[j].c_mh),
            ("rod inertia", |m, j| m.rods[j].inertia),
        ];
        for (what, of) in per_chain {
            let x: Vec<f64> = (0..6).map(|j| of(m, j)).collect();
            let y: Vec<f64> = (0..6).map(|j| of(n, j)).collect();
            let tolerance = if what.starts_with("c_") {
                length
            } else {
                relative(&x)
            };
            push(what.into(), &x, &y, tolerance);
        }
        let bodies = [
            ("platform", Some(&m.platform), Some(&n.platform)),
            ("payload", m.payload.as_ref(), n.payload.as_ref()),
        ];
        for (what, p, q) in bodies {
            assert_eq!(p.is_some(), q.is_some(), "{what}");
            let (Some(p), Some(q)) = (p, q) else { continue };
            push(
                format!("{what} kg"),
                &[p.mass],
                &[q.mass],
                relative(&[p.mass]),
            );
            push(
                format!("{what} com"),
                p.com.as_slice(),
                q.com.as_slice(),
                length,
            );
            let inertia = p.inertia.as_slice();
            push(
                format!("{what} inertia"),
                inertia,
                q.inertia.as_slice(),
                relative(inertia),
            );
        }
        let g = m.gravity.as_slice();
        push("gravity".into(), g, n.gravity.as_slice(), relative(g));
        let (w, v) = (m.external_wrench.as_slice(), n.external_wrench.as_slice());
        push("force".into(), &w[..3], &v[..3], relative(&w[..3]));
        push("moment".into(), &w[3..], &v[3..], relative(&w[3..]));
    }
    out
}

/// `robot show --toml` rounds for reading: no floating-point noise (cos 90° = 6.1e-17)
/// and no `-0` in the text of any preset or robot file, a comment saying so, and the text
/// loads back through the command line to a robot within the stated tolerance.
#[test]
fn robot_show_toml_is_rounded_for_reading_and_loads_back_within_its_tolerance() {
    let presets = stdout_of(&["robot", "list"]);
    let good = |f: &str| data("good").join(f).to_str().unwrap().to_string();
    let robots: Vec<String> = presets
        .lines()
        .map(str::to_string)
        .chain([good("paper_limits.toml"), good("crossed.toml")])
        .collect();
    assert!(robots.len() >= 4, "{robots:?}");
    let dir = fresh_dir("cli", "robot-show-rounded");
    let mut noisy_before = 0;
    for (i, spec) in robots.iter().enumerate() {
        let text = stdout_of(&["robot", "show", spec, "--toml"]);
        assert!(
            text.lines()
                .take(3)
                .any(|l| l.starts_with("# Rounded for reading")),
            "{text}"
        );
        let tokens = number_tokens(&text);
        assert!(tokens.len() > 100, "{spec}: {tokens:?}");
        for token in &tokens {
            let exponent = token
                .split_once('e')
                .map(|(_, e)| e.parse::<i32>().unwrap());
            assert!(
                exponent.is_none_or(|e| e >= -10),
                "{spec}: noise {token} in\n{text}"
            );
            assert!(token != "-0" && token != "-0.0", "{spec}: a -0 in\n{text}");
            assert!(token.parse::<f64>().is_ok(), "{spec}: {token}");
        }
        let exact = stdout_of(&["robot", "show", spec, "--toml", "--exact"]);
        noisy_before += number_tokens(&exact)
            .iter()
            .filter(|t| t.contains("e-1"))
            .count();
        // Through the command line: the file loads, and its exact text gives the robot it
        // loads to.
        let file = dir.join(format!("robot-{i}.toml"));
        std::fs::write(&file, &text).unwrap();
        let loaded = stdout_of(&["robot", "show", file.to_str().unwrap(), "--toml", "--exact"]);
        let loaded = hexamap::input::robot_file::parse_str(&loaded, "loaded.toml").unwrap();
        let original = hexamap::input::robot_file::parse_str(&exact, "original.toml").unwrap();
        assert_eq!(loaded.mode, original.mode);
        let pairs = paired_quantities(&original, &loaded);
        assert!(pairs.len() > 100, "{spec}");
        for (what, x, y, tolerance) in pairs {
            assert!(
                (x - y).abs() <= tolerance,
                "{spec}: {what}: {x} against {y} (tolerance {tolerance:e})"
            );
        }
    }
    // The exact texts do carry the noise this test looks for.
    assert!(noisy_before > 0);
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
    let dir = fresh_dir("cli", "robot-new");
    // `--exact`: the same bits, not only the same rounded text.
    for (form, shown) in [("--parametric", "--toml --exact"), ("--explicit", "")] {
        let text = stdout_of(&["robot", "new", form]);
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
            a.extend(shown.split_whitespace().map(str::to_string));
            a
        };
        let mine = stdout_of(&args(path).iter().map(String::as_str).collect::<Vec<_>>());
        let paper = stdout_of(&args("paper").iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(mine, paper, "{form}");
    }
    assert_eq!(
        stdout_of(&["robot", "new"]),
        stdout_of(&["robot", "new", "--parametric"])
    );
    let help = stdout_of(&["robot", "--help"]);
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
