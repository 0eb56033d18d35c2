//! `hexamap map` end to end: the shipped Fig. 3 study, thread-count determinism, the
//! summary against the CSV read by an independent parser (Python's csv module), refusal
//! to overwrite, and the bad-study corpus.

use crate::common::{
    data, file_names, hexamap, python_json, repo, same_datasets, study_command, study_template,
    study_text, write_file,
};

use serde_json::Value;
use std::path::{Path, PathBuf};

fn temp_dir(tag: &str) -> PathBuf {
    crate::common::fresh_dir("map", tag)
}

const READ_CSV: &str = r#"
import csv, json, sys
with open(sys.argv[1], newline="") as f:
    rows = list(csv.DictReader(f))
def num(r, k):
    return float(r[k]) if r[k] != "" else None
reach = [r for r in rows if r["reachable"] == "1"]
print(json.dumps({
    "rows": len(rows),
    "header": list(rows[0].keys()),
    "reachable": len(reach),
    "in_band_t": sum(r["in_band_t"] == "1" for r in reach),
    "gci": sum(1.0 / float(r["cond"]) for r in reach) / max(len(reach), 1),
    "empty_metrics_when_unreachable": all(r["cond"] == "" and r["eig1"] == "" for r in rows if r["reachable"] == "0"),
    "x": [float(r["x_mm"]) for r in rows],
    "det": [num(r, "det_jx") for r in rows],
    "fe_min": [num(r, "fe_min") for r in rows],
    "fmax_z_max": max((float(r["fmax_z"]) for r in reach), default=None),
}))
"#;

#[test]
fn fig3_study_writes_a_map_that_python_reads_and_that_equals_hexamap_pose() {
    let dir = temp_dir("fig3");
    study_command("map", &repo("studies/paper-fig3.toml"), &dir)
        .assert()
        .success();
    let csv = dir.join("map.csv");
    let v = python_json(READ_CSV, &[&csv]);
    assert_eq!(v["rows"], 201);
    assert_eq!(v["reachable"], 201);
    let header: Vec<String> = v["header"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_str().unwrap().to_string())
        .collect();
    assert_eq!(header, hexamap::output::columns());
    for name in [
        "x_mm",
        "theta3_deg",
        "det_jx_n",
        "ti6",
        "eig1",
        "eigt3",
        "in_band_r",
        "fcap_rz",
        "vmax_x",
        "stiff_ry",
        "fe_mid",
        "singularity",
    ] {
        assert!(header.iter().any(|h| h == name), "{name}");
    }
    let x: Vec<f64> = v["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!((x[0], x[200]), (0.0, 200.0));
    let det: Vec<f64> = v["det"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let changes: Vec<usize> = (1..det.len())
        .filter(|&k| det[k].signum() != det[k - 1].signum())
        .collect();
    assert_eq!(changes.len(), 1);
    assert!(x[changes[0]] > 150.0 && x[changes[0]] <= 200.0);
    // The row at x = 120 mm holds exactly what `hexamap pose --json` reports there.
    let pose = hexamap()
        .args(["pose", "--pose", "120,0,-350,0,0,0", "--json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let pose: Value = serde_json::from_slice(&pose).unwrap();
    let fe_min = v["fe_min"][120].as_f64().unwrap();
    assert_eq!(fe_min, pose["fe_min"].as_f64().unwrap());
    assert_eq!(det[120], pose["det_jx"].as_f64().unwrap());
    // The summary, and the study kept beside the outputs.
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["poses"], 201);
    assert!(
        (summary["global_conditioning_index"].as_f64().unwrap() - v["gci"].as_f64().unwrap()).abs()
            < 1e-12
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("study.toml")).unwrap(),
        std::fs::read_to_string(repo("studies/paper-fig3.toml")).unwrap()
    );
    // No partial files are left behind.
    assert!(file_names(&dir).iter().all(|n| !n.ends_with(".partial")));
}

fn run_small_grid(tag: &str, threads: &str) -> (Vec<u8>, Value, PathBuf) {
    let dir = temp_dir(tag);
    let study = write_file(&dir, "small.toml", study_text("small-grid"));
    let out = dir.join("out");
    study_command("map", &study, &out)
        .args(["--threads", threads])
        .assert()
        .success();
    let csv = std::fs::read(out.join("map.csv")).unwrap();
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (csv, summary, out)
}

#[test]
fn maps_are_bitwise_identical_for_1_2_and_8_threads() {
    let (one, s1, _) = run_small_grid("t1", "1");
    let (two, s2, _) = run_small_grid("t2", "2");
    let (eight, s8, _) = run_small_grid("t8", "8");
    assert!(
        one == two && two == eight,
        "CSV differs between thread counts"
    );
    assert_eq!(s1, s2);
    assert_eq!(s2, s8);
}

#[test]
fn grid_summary_matches_the_csv_read_independently() {
    let (_, summary, out) = run_small_grid("summary", "2");
    let csv = out.join("map.csv");
    let v = python_json(READ_CSV, &[&csv]);
    assert_eq!(summary["poses"], 21 * 25 * 25);
    assert_eq!(summary["reachable"], v["reachable"]);
    assert!(
        v["reachable"].as_u64().unwrap() > 100,
        "the grid must cross the workspace"
    );
    assert!(
        v["reachable"].as_u64().unwrap() < 21 * 25 * 25,
        "and reach its boundary"
    );
    assert_eq!(summary["in_band_t"], v["in_band_t"]);
    assert_eq!(v["empty_metrics_when_unreachable"], true);
    assert!(
        (summary["global_conditioning_index"].as_f64().unwrap() - v["gci"].as_f64().unwrap()).abs()
            < 1e-12
    );
    assert_eq!(
        summary["fmax_z"]["max"]["value"].as_f64(),
        v["fmax_z_max"].as_f64()
    );
    assert_eq!(summary["grid_shape"], serde_json::json!([21, 25, 25]));
    // The axis values: x (the last axis) varies fastest through the rows.
    let axes = &summary["grid_axis_values"];
    assert_eq!(axes["z_mm"].as_array().unwrap().len(), 21);
    assert_eq!(axes["z_mm"][0], -900.0);
    assert_eq!(axes["z_mm"][20], 100.0);
    let x_values = axes["x_mm"].as_array().unwrap();
    assert_eq!(x_values.len(), 25);
    for (k, x) in v["x"].as_array().unwrap().iter().enumerate() {
        assert_eq!(x, &x_values[k % 25], "row {k}");
    }
    // Sign changes of det_jx across grid edges, counted again from the CSV in C order.
    let det: Vec<Option<f64>> = v["det"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_f64())
        .collect();
    let (nz, ny, nx) = (21usize, 25usize, 25usize);
    let at = |z: usize, y: usize, x: usize| det[(z * ny + y) * nx + x];
    let mut edges = 0;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let here = at(z, y, x);
                for there in [
                    (z > 0).then(|| at(z - 1, y, x)),
                    (y > 0).then(|| at(z, y - 1, x)),
                    (x > 0).then(|| at(z, y, x - 1)),
                ] {
                    if let (Some(a), Some(Some(b))) = (here, there)
                        && a != 0.0
                        && b != 0.0
                        && a.signum() != b.signum()
                    {
                        edges += 1;
                    }
                }
            }
        }
    }
    assert_eq!(summary["det_jx_sign_change_edges"], edges);
    // A position grid: the reachable volume is the reachable cells' volume.
    let cell = 0.05 * 0.05 * 0.05;
    let volume = summary["workspace_volume_m3"].as_f64().unwrap();
    assert!((volume - cell * v["reachable"].as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn an_existing_output_is_kept_unless_forced() {
    let dir = temp_dir("force");
    let out = dir.join("out");
    let study = repo("studies/paper-fig3.toml");
    let map = || study_command("map", &study, &out);
    map().assert().success();
    let before = std::fs::read(out.join("map.csv")).unwrap();
    let failed = map().assert().code(2).get_output().stderr.clone();
    assert!(String::from_utf8(failed).unwrap().contains("--force"));
    assert_eq!(std::fs::read(out.join("map.csv")).unwrap(), before);
    map().arg("--force").assert().success();
}

#[test]
fn every_bad_study_gives_its_expected_error() {
    crate::common::bad_studies_fail("map", &data("bad/studies"), 6);
}

#[test]
fn list_random_and_sobol_studies_run_and_keep_their_poses_in_order() {
    let dir = temp_dir("samplers");
    std::fs::write(dir.join("poses.csv"), "yaw_deg,x_mm,y_mm,z_mm,roll_deg,pitch_deg\n0,10,0,-450,0,0\n5,20,0,-450,0,0\n0,9000,0,-450,0,0\n").unwrap();
    for (name, rows) in [("list", 3), ("random", 100), ("sobol", 64)] {
        let study = write_file(
            &dir,
            &format!("{name}.toml"),
            study_text(&format!("sampler-{name}")),
        );
        let out = dir.join(name);
        study_command("map", &study, &out).assert().success();
        let v = python_json(READ_CSV, &[&out.join("map.csv")]);
        assert_eq!(v["rows"], rows, "{name}");
        if name == "list" {
            let x: Vec<f64> = v["x"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(x, [10.0, 20.0, 9000.0]);
            assert_eq!(
                v["reachable"], 2,
                "the third pose is out of reach and stays a row"
            );
        }
    }
}

/// The pose cells of a map's CSV read back by the list sampler give the very poses the
/// map evaluated, to the bit: the map of that list is the same file, byte for byte.
/// Random angles and positions meet the values that no f64 in degrees or mm converts
/// to, written with more digits.
#[test]
fn a_maps_pose_cells_read_by_the_list_sampler_are_its_poses_to_the_bit() {
    let dir = temp_dir("pose-cells");
    let random = study_text("sampler-random").replace("count = 100", "count = 3000");
    let study = write_file(&dir, "random.toml", &random);
    let first = dir.join("random");
    study_command("map", &study, &first).assert().success();
    let csv = std::fs::read_to_string(first.join("map.csv")).unwrap();
    std::fs::write(dir.join("poses.csv"), &csv).unwrap();
    let list = write_file(&dir, "list.toml", study_text("sampler-list"));
    let again = dir.join("list");
    study_command("map", &list, &again).assert().success();
    let reread = std::fs::read_to_string(again.join("map.csv")).unwrap();
    assert!(
        reread == csv,
        "the list's map differs from the map it was read from"
    );
    // Some pose cells needed more than 17 significant digits.
    let long = csv
        .lines()
        .skip(1)
        .flat_map(|line| line.split(',').take(6))
        .filter(|cell| cell.bytes().filter(u8::is_ascii_digit).count() > 17)
        .count();
    assert!(long > 100, "{long} long cells");
}

/// Reads a map's CSV and a dynamics CSV with pandas, warnings as errors, and gives
/// every column's dtype, with the first unreachable block and the flags' empties.
const READ_PANDAS: &str = r#"
import json, sys, warnings
warnings.simplefilter("error")
import pandas as pd
out = {}
for path in sys.argv[1:]:
    df = pd.read_csv(path)
    info = {"dtypes": {c: ("float" if df[c].dtype.kind == "f" else "int" if df[c].dtype.kind in "iu" else "text" if pd.api.types.is_string_dtype(df[c]) else str(df[c].dtype)) for c in df.columns}}
    if "reachable" in df:
        r = df["reachable"]
        info["leading_unreachable"] = int((r.cumsum() == 0).sum())
        info["reachable"] = int(r.sum())
        info["flags_empty_where_unreachable"] = bool((df["in_band"].isna() == (r == 0)).all())
        info["singularity_values"] = sorted(df["singularity"].unique().tolist())
    out[path] = info
print(json.dumps(out))
"#;

/// pandas reads every column of a map and of a dynamics run without a warning, with the
/// type it holds, even when the first block of rows is all unreachable (a block of all
/// empty text cells used to read as floats: "mixed types").
#[test]
fn pandas_reads_every_column_with_its_type_and_no_warning() {
    let dir = temp_dir("pandas");
    let text = study_text("small-grid")
        .replace(
            "from = -900\nto = 100\nsteps = 21",
            "from = -1300\nto = -400\nsteps = 10",
        )
        .replace("steps = 25", "steps = 41");
    assert!(text.contains("steps = 10"));
    let study = write_file(&dir, "grid.toml", &text);
    let out = dir.join("map");
    study_command("map", &study, &out).assert().success();
    let dynamics = dir.join("dynamics");
    study_command("dynamics", &repo("studies/paper-dynamics.toml"), &dynamics)
        .arg("--no-plots")
        .assert()
        .success();
    let (map, dyn_csv) = (out.join("map.csv"), dynamics.join("dynamics.csv"));
    let v = python_json(READ_PANDAS, &[&map, &dyn_csv]);
    let m = &v[map.to_str().unwrap()];
    // pandas reads 2^20 / columns rows at a time (8192 here): the first block is all
    // unreachable.
    assert!(m["leading_unreachable"].as_u64().unwrap() >= 8192, "{m}");
    assert!(m["reachable"].as_u64().unwrap() > 1000, "{m}");
    assert_eq!(m["flags_empty_where_unreachable"], true);
    let labels = m["singularity_values"].as_array().unwrap();
    assert!(
        labels.contains(&"none".into()) && labels.contains(&"unreachable".into()),
        "{m}"
    );
    for column in hexamap::output::columns() {
        let expected = match column.as_str() {
            "status" | "singularity" => "text",
            "reachable" => "int",
            _ => "float",
        };
        assert_eq!(m["dtypes"][&column], expected, "{column}");
    }
    let d = &v[dyn_csv.to_str().unwrap()]["dtypes"];
    for (column, dtype) in d.as_object().unwrap() {
        let expected = if column == "status" { "text" } else { "float" };
        assert_eq!(dtype, expected, "dynamics.csv {column}");
    }
}

/// Reads two CSV maps, the second with field separator argv[3] and decimal mark
/// argv[4], as a spreadsheet in a decimal-comma locale would (the mark replaced by a
/// point), and compares every cell's text, numbers to the bit.
const SAME_CELLS: &str = r#"
import csv, json, sys
a = list(csv.reader(open(sys.argv[1], newline="")))
b = list(csv.reader(open(sys.argv[2], newline=""), delimiter=sys.argv[3]))
bad = []
for i, (ra, rb) in enumerate(zip(a, b)):
    if len(ra) != len(rb):
        bad.append((i, "length"))
        continue
    for x, y in zip(ra, rb):
        y = y.replace(sys.argv[4], ".")
        try:
            same = float(x).hex() == float(y).hex()
        except ValueError:
            same = x == y
        if not same:
            bad.append((i, x, y))
print(json.dumps({"rows": [len(a), len(b)], "bad": bad[:5]}))
"#;

/// `[output.csv] delimiter = ";"` and `decimal = ","` write the numbers a
/// decimal-comma spreadsheet reads, bit for bit those of the default map.csv; the run's
/// pictures read that file; the bad pairs are refused naming the file and the key.
#[test]
fn a_decimal_comma_csv_holds_the_same_numbers() {
    let dir = temp_dir("decimal-comma");
    let base = study_text("small-grid");
    let plain = write_file(&dir, "plain.toml", &base);
    study_command("map", &plain, &dir.join("plain"))
        .assert()
        .success();
    for (tag, delimiter, shown) in [("semicolon", ";", ";"), ("tab", "\\t", "\t")] {
        let text = format!(
            "{base}\n[output]\nformats = [\"csv\"]\n[output.csv]\ndelimiter = \"{delimiter}\"\ndecimal = \",\"\n"
        );
        let study = write_file(&dir, &format!("{tag}.toml"), &text);
        let out = dir.join(tag);
        // With its pictures: the plots read the file back.
        hexamap()
            .args([
                "map",
                study.to_str().unwrap(),
                "--output",
                out.to_str().unwrap(),
            ])
            .assert()
            .success();
        let csv = std::fs::read_to_string(out.join("map.csv")).unwrap();
        assert!(csv.starts_with(&format!("x_mm{shown}y_mm")), "{tag}");
        assert!(csv.contains(&format!("{shown}-600,0{shown}")), "{tag}");
        assert!(
            file_names(&out).iter().any(|n| n.ends_with(".png")),
            "{tag}: no picture"
        );
        let v = python_json(
            SAME_CELLS,
            &[
                dir.join("plain/map.csv").to_str().unwrap(),
                out.join("map.csv").to_str().unwrap(),
                shown,
                ",",
            ],
        );
        assert_eq!(v["bad"], serde_json::json!([]), "{tag}: {v}");
        assert_eq!(v["rows"][0], v["rows"][1]);
        assert_eq!(v["rows"][0], 13126);
    }
    for (csv, key, says) in [
        (
            "decimal = \",\"",
            "output.csv.decimal",
            "needs another field separator",
        ),
        (
            "delimiter = \"|\"",
            "output.csv.delimiter",
            "use \",\" (the default)",
        ),
        (
            "decimal = \"'\"",
            "output.csv.decimal",
            "use \".\" (the default) or \",\"",
        ),
    ] {
        let text = format!("{base}\n[output.csv]\n{csv}\n");
        let study = write_file(&dir, "bad.toml", &text);
        let err = study_command("map", &study, &dir.join("bad"))
            .assert()
            .failure()
            .get_output()
            .stderr
            .clone();
        let err = String::from_utf8(err).unwrap();
        assert!(
            err.contains("bad.toml") && err.contains(key) && err.contains(says),
            "{err}"
        );
    }
}

/// The map's, the atlas's and the dynamics run's summaries carry the same provenance:
/// the study's name, the robot's, the working mode and hexamap's version.
#[test]
fn every_summary_carries_the_same_provenance() {
    let dir = temp_dir("provenance");
    let atlas = study_template(
        "atlas-path",
        &[
            ("from", "[0,0,-350,0,0,0]"),
            ("to", "[300,0,-350,0,0,0]"),
            ("points", "11"),
            ("tolerance", "1e-3"),
        ],
    );
    let runs = [
        (
            "map",
            "small-grid",
            study_text("small-grid"),
            "summary.json",
        ),
        ("atlas", "atlas-path", atlas, "atlas-summary.json"),
    ];
    let mut summaries = Vec::new();
    for (command, name, text, file) in runs {
        let study = write_file(&dir, &format!("{name}.toml"), text);
        let out = dir.join(name);
        study_command(command, &study, &out)
            .arg("--no-plots")
            .assert()
            .success();
        summaries.push((name.to_string(), out.join(file)));
    }
    let out = dir.join("dynamics");
    study_command("dynamics", &repo("studies/paper-dynamics.toml"), &out)
        .arg("--no-plots")
        .assert()
        .success();
    summaries.push((
        "paper-dynamics".to_string(),
        out.join("dynamics-summary.json"),
    ));
    for (study, path) in summaries {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(v["hexamap_version"], env!("CARGO_PKG_VERSION"), "{path:?}");
        assert_eq!(v["robot"], "paper", "{path:?}");
        assert_eq!(v["working_mode"], "elbow-out", "{path:?}");
        assert!(v["study"].is_string(), "{path:?}");
        if study != "paper-dynamics" {
            assert_eq!(v["study"], study, "{path:?}");
        }
    }
}

fn start_long_run(study: &Path, out: &Path, resume: bool) -> std::process::Child {
    let mut command = std::process::Command::new(assert_cmd::cargo::cargo_bin("hexamap"));
    command.args([
        "map",
        study.to_str().unwrap(),
        "--output",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
        "--checkpoint-seconds",
        "0",
    ]);
    if resume {
        command.arg("--resume");
    }
    command.spawn().unwrap()
}

fn wait_for_checkpoint(out: &Path) {
    let checkpoint = out.join(hexamap::run::map::CHECKPOINT);
    // A bound against a hang only, generous for a loaded machine: the test acts on the
    // checkpoint once it is there.
    let started = std::time::Instant::now();
    while !checkpoint.exists() {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// The chunk the checkpoint in `out` resumes from, if there is one (read as text: the
/// summary holds integers wider than serde_json's Value).
fn checkpoint_chunk(out: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(out.join(hexamap::run::map::CHECKPOINT)).ok()?;
    let at = text.find("\"next_chunk\":")? + "\"next_chunk\":".len();
    let digits: String = text[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

/// Waits until the run `child` writing `out` has checkpointed chunk `chunk` or a later one
/// (true), or has exited (false): a kill acts on an observed state, never after a fixed
/// time.
fn wait_for_chunk(child: &mut std::process::Child, out: &Path, chunk: u64) -> bool {
    let started = std::time::Instant::now();
    loop {
        if checkpoint_chunk(out).is_some_and(|c| c >= chunk) {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(
            started.elapsed() < std::time::Duration::from_secs(120),
            "no checkpoint of chunk {chunk} after 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

#[test]
fn sigterm_and_kill_9_then_resume_give_the_uninterrupted_map() {
    let dir = temp_dir("resume");
    let study = write_file(&dir, "long.toml", study_text("long-grid"));
    let reference = dir.join("reference");
    study_command("map", &study, &reference).assert().success();
    let want_csv = std::fs::read(reference.join("map.csv")).unwrap();
    let want_summary = std::fs::read(reference.join("summary.json")).unwrap();

    // SIGTERM: a clean stop with a checkpoint and exit code 3, then --resume.
    let out = dir.join("term");
    let mut child = start_long_run(&study, &out, false);
    wait_for_checkpoint(&out);
    std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    if status.code() == Some(3) {
        assert!(
            !out.join("map.csv").exists(),
            "a stopped run has no complete map"
        );
        study_command("map", &study, &out).assert().code(2);
        // A checkpoint whose next chunk lies outside the run is refused, not trusted.
        let path = out.join(hexamap::run::map::CHECKPOINT);
        let kept = std::fs::read_to_string(&path).unwrap();
        // (Edited as text: the summary holds integers wider than serde_json's Value.)
        let at = kept.find("\"next_chunk\":").unwrap() + "\"next_chunk\":".len();
        let end = at + kept[at..].find(|c: char| !c.is_ascii_digit()).unwrap();
        let edited = format!("{}999999{}", &kept[..at], &kept[end..]);
        std::fs::write(&path, edited).unwrap();
        let refused = study_command("map", &study, &out)
            .arg("--resume")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success(), "{stderr}");
        assert!(
            stderr.contains("next_chunk 999999 lies outside"),
            "{stderr}"
        );
        std::fs::write(&path, kept).unwrap();
        study_command("map", &study, &out)
            .arg("--resume")
            .assert()
            .success();
    } else {
        assert!(
            status.success(),
            "{status:?}: the run finished before the signal, or failed"
        );
    }
    assert!(
        std::fs::read(out.join("map.csv")).unwrap() == want_csv,
        "resumed CSV differs"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        want_summary
    );

    // kill -9 once a few chunks are checkpointed: resume loses nothing it had finished.
    let out = dir.join("kill");
    let mut child = start_long_run(&study, &out, false);
    wait_for_chunk(&mut child, &out, 5);
    let _ = child.kill();
    let killed = child.wait().unwrap();
    if !killed.success() {
        study_command("map", &study, &out)
            .arg("--resume")
            .assert()
            .success();
    }
    assert!(
        std::fs::read(out.join("map.csv")).unwrap() == want_csv,
        "CSV after kill -9 and resume differs"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        want_summary
    );
    assert!(!out.join(hexamap::run::map::CHECKPOINT).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_refuses_an_edited_study_and_a_folder_with_nothing_to_resume() {
    let dir = temp_dir("edited");
    let study = write_file(&dir, "long.toml", study_text("long-grid"));
    let out = dir.join("out");
    let mut child = start_long_run(&study, &out, false);
    wait_for_checkpoint(&out);
    child.kill().unwrap();
    let _ = child.wait();
    std::fs::write(&study, format!("{}\n# edited\n", study_text("long-grid"))).unwrap();
    let err = study_command("map", &study, &out)
        .arg("--resume")
        .assert()
        .code(2)
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8(err).unwrap();
    assert!(
        err.contains("the study file (its text, comments included) changed since the run"),
        "{err}"
    );
    // A folder holding another map, and no checkpoint.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("summary.json"), "{}").unwrap();
    let err = study_command("map", &study, &other)
        .arg("--resume")
        .assert()
        .code(2)
        .get_output()
        .stderr
        .clone();
    assert!(
        String::from_utf8(err)
            .unwrap()
            .contains("nothing to resume")
    );
}

#[test]
fn a_reduced_map_equals_the_unreduced_map_of_the_same_poses_reduced_in_python() {
    let dir = temp_dir("reduced");
    for name in ["reduced", "full"] {
        let study = write_file(
            &dir,
            &format!("{name}.toml"),
            study_text(&format!("orientations-{name}")),
        );
        study_command("map", &study, &dir.join(name))
            .assert()
            .success();
    }
    let script = r#"
import csv, json, math, sys
full = list(csv.DictReader(open(sys.argv[1] + "/full/map.csv", newline="")))
red = list(csv.DictReader(open(sys.argv[1] + "/reduced/map.csv", newline="")))
n = 27
problems = []
def close(a, b):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-12 * max(abs(a), abs(b), 1e-300)
def f(v):
    return float(v) if v != "" else None
for p, row in enumerate(red):
    block = full[p * n:(p + 1) * n]
    if any(float(b["x_mm"]) != float(row["x_mm"]) or float(b["z_mm"]) != float(row["z_mm"]) for b in block):
        problems.append(("position", p))
    reach = [b for b in block if b["reachable"] == "1"]
    want = {
        "orientations": n,
        "reachable_fraction": len(reach) / n,
        "in_band_t_fraction": sum(b["in_band_t"] == "1" for b in reach) / n,
        "cond_min": min((float(b["cond"]) for b in reach), default=None),
        "cond_max": max((float(b["cond"]) for b in reach), default=None),
        "cond_mean": (sum(float(b["cond"]) for b in reach) / len(reach)) if reach else None,
        "fcap_x_min": min((float(b["fcap_x"]) for b in reach), default=None),
        "stiff_rz_min": min((float(b["stiff_rz"]) for b in reach), default=None),
        "fe_min_min": min((float(b["fe_min"]) for b in reach), default=None),
        "det_jx_n_min_abs": min((abs(float(b["det_jx_n"])) for b in reach), default=None),
        "ti_min_abs": min((abs(float(b["ti%d" % j])) for b in reach for j in range(1, 7)), default=None),
    }
    for key, value in want.items():
        if not close(f(row[key]), None if value is None else float(value)):
            problems.append((p, key, row[key], value))
print(json.dumps({"positions": len(red), "rows": len(full), "partial": sum(0 < float(r["reachable_fraction"]) < 1 for r in red), "problems": problems[:10]}))
"#;
    let v = python_json(script, &[&dir]);
    assert_eq!(v["positions"], 35);
    assert_eq!(v["rows"], 35 * 27);
    assert!(
        v["partial"].as_u64().unwrap() > 0,
        "some positions must reach only part of the set"
    );
    assert_eq!(v["problems"], serde_json::json!([]), "{v}");
    let header = std::fs::read_to_string(dir.join("reduced/map.csv"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(header, hexamap::output::reduced_map_columns().join(","));
}

/// Reads `map.csv` with Python's csv module and `map.h5` with h5py in the folder given,
/// and reports every column whose values differ (NaN for an empty cell).
const CSV_EQUALS_HDF5: &str = r#"
import csv, json, math, sys
import h5py
folder = sys.argv[1]
rows = list(csv.DictReader(open(folder + "/map.csv", newline="")))
f = h5py.File(folder + "/map.h5", "r")
bad = []
empty_cells = {}
for name in rows[0].keys():
    data = f[name][()]
    if len(data) != len(rows):
        bad.append((name, "length"))
        continue
    if "units" not in f[name].attrs:
        bad.append((name, "units"))
    for k, r in enumerate(rows):
        cell, value = r[name], data[k]
        if isinstance(value, bytes):
            ok = value.decode() == cell
        elif cell == "":
            # Does not exist: NaN, or the flag's sentinel named by its _FillValue.
            if data.dtype.kind == "f":
                ok = math.isnan(value)
            else:
                missing = f[name].attrs["_FillValue"]
                ok = missing.dtype == data.dtype and value == missing == 255
            empty_cells[name] = empty_cells.get(name, 0) + 1
        else:
            ok = float(value) == float(cell)
        if not ok:
            bad.append((name, k, cell, repr(value)))
            break
print(json.dumps({
    "bad": bad[:5],
    "empty_cells": empty_cells,
    "unreachable": sum(r.get("reachable") == "0" for r in rows),
    "datasets": len(f.keys()),
    "study": f.attrs["study_toml"] if isinstance(f.attrs["study_toml"], str) else f.attrs["study_toml"].decode(),
    "grid_shape": [int(v) for v in f.attrs["grid_shape"]],
    "grid_shape_kind": f.attrs["grid_shape"].dtype.kind,
    "grid_axes": [a if isinstance(a, str) else a.decode() for a in f.attrs["grid_axes"]],
    "reshaped": list(f["x_mm"][()].reshape(f.attrs["grid_shape"]).shape),
    "units": {name: (lambda u: u if isinstance(u, str) else u.decode())(f[name].attrs["units"]) for name in f.keys()},
    "compression": f["x_mm"].compression,
    "shuffle": bool(f["x_mm"].shuffle),
    "length": float(f.attrs["characteristic_length_m"]),
}))
"#;

#[test]
fn hdf5_maps_hold_the_csv_values_and_the_study_read_by_h5py_and_h5dump() {
    let dir = temp_dir("hdf5");
    let text = format!(
        "{}\n[output]\nformats = [\"csv\", \"hdf5\"]\ndeflate_level = 4\n",
        study_text("small-grid")
    );
    let study = write_file(&dir, "h5.toml", &text);
    let out = dir.join("out");
    study_command("map", &study, &out).assert().success();
    let v = python_json(CSV_EQUALS_HDF5, &[&out]);
    assert_eq!(v["bad"], serde_json::json!([]), "{v}");
    // Every cell of every unreachable row was compared: the flags that do not exist
    // are empty in CSV and 255 in HDF5.
    let unreachable = v["unreachable"].as_u64().unwrap();
    assert!(unreachable > 100, "{unreachable}");
    for flag in ["in_band", "in_band_t", "in_band_r", "cond"] {
        assert_eq!(v["empty_cells"][flag], unreachable, "{flag}");
    }
    assert_eq!(
        v["datasets"].as_u64().unwrap() as usize,
        hexamap::output::columns().len()
    );
    assert_eq!(v["study"].as_str().unwrap(), text);
    assert_eq!(v["grid_shape"], serde_json::json!([21, 25, 25]));
    // Integers and a list of names: `reshape(f.attrs["grid_shape"])` works as is.
    assert_eq!(v["grid_shape_kind"], "u");
    assert_eq!(v["grid_axes"], serde_json::json!(["z", "y", "x"]));
    assert_eq!(v["reshaped"], serde_json::json!([21, 25, 25]));
    assert_eq!(v["compression"], "gzip");
    assert_eq!(v["shuffle"], true);
    assert_eq!(v["length"], 0.3);
    let dump = std::process::Command::new("h5dump")
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .args(["-H", out.join("map.h5").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(dump.status.success());
    let header = String::from_utf8_lossy(&dump.stdout);
    for name in [
        "det_jx_n",
        "theta6_deg",
        "fe_max",
        "git_revision",
        "robot_toml",
    ] {
        assert!(header.contains(name), "h5dump shows no {name}");
    }
    // A finished run leaves nothing to resume: --resume says so, succeeds (the run may
    // have been killed while drawing its pictures) and leaves the map as it was.
    let before = std::fs::read(out.join("map.h5")).unwrap();
    let err = hexamap()
        .args([
            "map",
            study.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
            "--resume",
            "--no-plots",
        ])
        .assert()
        .success()
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8(err).unwrap();
    assert!(
        err.contains("already holds the complete map of this study: nothing was left to resume")
    );
    // It claims no run and no writing.
    assert!(
        err.contains("kept ") && !err.contains("wrote ") && !err.contains("done in"),
        "{err}"
    );
    assert!(std::fs::read(out.join("map.h5")).unwrap() == before);
}

fn with_formats(study: &str, formats: &str) -> String {
    format!("{study}\n[output]\nformats = {formats}\n")
}

fn run_map(study: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    study_command("map", study, out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn csv_and_hdf5_survive_repeated_kill_9_and_resume() {
    let dir = temp_dir("kill-hdf5");
    let study = write_file(
        &dir,
        "long.toml",
        with_formats(&study_text("long-grid"), r#"["csv", "hdf5"]"#),
    );
    let reference = dir.join("reference");
    assert!(run_map(&study, &reference, &[]).status.success());
    let out = dir.join("killed");
    // Killed at a different chunk each time (once its checkpoint is seen), every run
    // checkpointing after each chunk (so the HDF5 map is written as many segments), then
    // resumed to the end. (Kills before the first checkpoint, and at every rename and
    // unlink, are in a_run_killed_at_any_rename_or_unlink_resumes_to_the_same_files.)
    let mut resumes = 0;
    for (attempt, chunk) in [2u64, 9, 21, 34].into_iter().enumerate() {
        let mut child = start_long_run(&study, &out, attempt > 0);
        wait_for_chunk(&mut child, &out, chunk);
        let _ = child.kill();
        let status = child.wait().unwrap();
        if status.success() {
            break;
        }
        resumes += 1;
    }
    let finish = run_map(&study, &out, &["--resume"]);
    if !out.join("map.h5").exists() {
        assert!(
            finish.status.success(),
            "{}",
            String::from_utf8_lossy(&finish.stderr)
        );
    }
    assert!(
        resumes > 0,
        "the run was never interrupted: lengthen tests/data/studies/long-grid.toml"
    );
    assert!(
        std::fs::read(out.join("map.csv")).unwrap()
            == std::fs::read(reference.join("map.csv")).unwrap(),
        "CSV after kills and resumes differs"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        std::fs::read(reference.join("summary.json")).unwrap()
    );
    same_datasets(&out.join("map.h5"), &reference.join("map.h5"));
    // Nothing temporary is left.
    let leftovers: Vec<_> = file_names(&out)
        .into_iter()
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shards_merge_into_exactly_the_unsharded_map() {
    let dir = temp_dir("shards");
    let study = write_file(
        &dir,
        "long.toml",
        with_formats(&study_text("long-grid"), r#"["csv", "hdf5"]"#),
    );
    let reference = dir.join("reference");
    assert!(run_map(&study, &reference, &[]).status.success());
    let summary: Value =
        serde_json::from_slice(&std::fs::read(reference.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["det_jx_sign_change_edges"].as_u64().unwrap() > 0,
        "the grid must cross a singularity for the shard edges to matter"
    );
    // 3 shards split the 48 chunks evenly; 7 do not; 50 leave some shards empty.
    for count in [3u64, 7, 50] {
        let out = dir.join(format!("sharded-{count}"));
        // Run in reverse order: the merge must not depend on it.
        for index in (1..=count).rev() {
            let run = run_map(
                &study,
                &out,
                &["--shard", &format!("{index}/{count}"), "--threads", "1"],
            );
            assert!(
                run.status.success(),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
        }
        let merge = study_command("merge", &study, &out).output().unwrap();
        assert!(
            merge.status.success(),
            "{}",
            String::from_utf8_lossy(&merge.stderr)
        );
        assert!(
            std::fs::read(out.join("map.csv")).unwrap()
                == std::fs::read(reference.join("map.csv")).unwrap(),
            "merged CSV of {count} shards differs"
        );
        assert_eq!(
            String::from_utf8(std::fs::read(out.join("summary.json")).unwrap()).unwrap(),
            String::from_utf8(std::fs::read(reference.join("summary.json")).unwrap()).unwrap(),
            "merged summary of {count} shards differs"
        );
        same_datasets(&out.join("map.h5"), &reference.join("map.h5"));
    }
    // A missing shard is named, with the command that makes it.
    let out = dir.join("missing");
    for index in [1, 3] {
        assert!(
            run_map(&study, &out, &["--shard", &format!("{index}/3")])
                .status
                .success()
        );
    }
    let merge = hexamap()
        .args([
            "merge",
            study.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(merge.status.code(), Some(2));
    let message = String::from_utf8_lossy(&merge.stderr);
    assert!(
        message.contains("shard 2 of 3 is missing") && message.contains("--shard 2/3"),
        "{message}"
    );
    // A bad --shard is a clear error.
    let bad = run_map(&study, &out, &["--shard", "4/3"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("i/N"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reduced_maps_write_hdf5_equal_to_their_csv() {
    let dir = temp_dir("reduced-hdf5");
    let study = write_file(
        &dir,
        "reduced.toml",
        format!(
            "{}\n[orientations]\nroll = [-10, 10, 3]\npitch = [-10, 10, 3]\nyaw = [0, 0, 1]\n",
            study_text("small-grid")
                .replace("fixed = [0, 0, 0, 5, 0, 0]", "fixed = [0, 0, 0, 0, 0, 0]")
        ),
    );
    let out = dir.join("out");
    let run = run_map(&study, &out, &["--formats", "csv,hdf5"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v = python_json(CSV_EQUALS_HDF5, &[&out]);
    assert_eq!(v["bad"], serde_json::json!([]), "{v}");
    assert_eq!(
        v["datasets"].as_u64().unwrap() as usize,
        hexamap::output::reduced_map_columns().len()
    );
    // Each reduction in the units of what it reduces.
    for (name, units) in [
        ("x_mm", "mm"),
        ("reachable_fraction", "1"),
        ("cond_mean", "1"),
        ("fcap_x_min", "N per N·m"),
        ("stiff_rz_min", "N·m/rad"),
        ("fe_min_min", "N per N·m"),
        ("ti_min_abs", "1"),
    ] {
        assert_eq!(v["units"][name], units, "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A stand-in for Slurm's `sbatch`: runs the `--wrap` command at once, for every task of
/// an `--array`, with the variables Slurm sets, and prints a job id.
const FAKE_SBATCH: &str = r#"#!/usr/bin/env bash
array="" wrap=""
for a in "$@"; do
    case $a in
        --array=*) array=${a#--array=} ;;
        --wrap=*) wrap=${a#--wrap=} ;;
    esac
done
echo "sbatch $*" >> "$(dirname "$0")/calls.log"
if [[ -n $array ]]; then
    for id in ${array//,/ }; do
        SLURM_ARRAY_TASK_ID=$id SLURM_CPUS_PER_TASK=1 bash -c "$wrap" >/dev/null 2>&1 || exit 1
    done
    echo 1000
else
    bash -c "$wrap" >/dev/null 2>&1 || exit 1
    echo 1001
fi
"#;

#[test]
fn slurm_array_script_runs_the_shards_then_the_merge() {
    let dir = temp_dir("slurm");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = write_file(&bin, "sbatch", FAKE_SBATCH);
    std::process::Command::new("chmod")
        .arg("+x")
        .arg(&sbatch)
        .status()
        .unwrap();
    let study = write_file(
        &dir,
        "small.toml",
        with_formats(&study_text("small-grid"), r#"["csv", "hdf5"]"#),
    );
    let reference = dir.join("reference");
    assert!(run_map(&study, &reference, &[]).status.success());
    let out = dir.join("cluster");
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let submit = || {
        std::process::Command::new("bash")
            .arg(repo("scripts/slurm-array.sh"))
            .args([study.to_str().unwrap(), "4", out.to_str().unwrap()])
            .env("PATH", &path)
            .env("HEXAMAP_BIN", assert_cmd::cargo::cargo_bin("hexamap"))
            .output()
            .unwrap()
    };
    let script = submit();
    assert!(
        script.status.success(),
        "{}",
        String::from_utf8_lossy(&script.stderr)
    );
    let calls = std::fs::read_to_string(bin.join("calls.log")).unwrap();
    assert!(calls.contains("--array=1,2,3,4"), "{calls}");
    assert!(calls.contains("--dependency=afterany:1000"), "{calls}");
    assert!(
        std::fs::read(out.join("map.csv")).unwrap()
            == std::fs::read(reference.join("map.csv")).unwrap()
    );
    same_datasets(&out.join("map.h5"), &reference.join("map.h5"));
    // Run again after losing a shard: only that one is submitted.
    std::fs::remove_dir_all(out.join("shard-3-of-4")).unwrap();
    std::fs::remove_file(bin.join("calls.log")).unwrap();
    let again = submit();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let calls = std::fs::read_to_string(bin.join("calls.log")).unwrap();
    assert!(calls.contains("--array=3 "), "{calls}");
    assert!(
        std::fs::read(out.join("map.csv")).unwrap()
            == std::fs::read(reference.join("map.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Without an output folder on its command line or in the study, the script looks where
/// hexamap writes: `output/<name>` for a study with a top-level `name`.
#[test]
fn slurm_array_script_finds_the_folder_of_a_named_study() {
    let dir = temp_dir("slurm-name");
    let name = format!("slurm-name-{}", std::process::id());
    let study = write_file(
        &dir,
        "file-stem.toml",
        study_template("named-line", &[("name", name.as_str())]),
    );
    let dry = std::process::Command::new("bash")
        .arg(repo("scripts/slurm-array.sh"))
        .args([study.to_str().unwrap(), "2"])
        .env("HEXAMAP_DRY_RUN", "1")
        .env("HEXAMAP_BIN", assert_cmd::cargo::cargo_bin("hexamap"))
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(repo(&format!("output/{name}")));
    assert!(
        dry.status.success(),
        "{}",
        String::from_utf8_lossy(&dry.stderr)
    );
    let commands = String::from_utf8_lossy(&dry.stdout);
    assert!(
        commands.contains(&format!("outputs in output/{name}")),
        "{commands}"
    );
    assert!(!commands.contains("output/file-stem"), "{commands}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_study_with_nothing_reachable_warns_and_still_writes_its_map() {
    let dir = temp_dir("unreachable");
    let study = write_file(
        &dir,
        "far.toml",
        study_text("small-grid")
            .replace("from = -900\nto = 100", "from = 5000\nto = 6000")
            .replace("steps = 25", "steps = 3"),
    );
    let out = dir.join("out");
    let run = run_map(&study, &out, &[]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("warning: no pose of this study is reachable"),
        "{stderr}"
    );
    let v = python_json(READ_CSV, &[&out.join("map.csv")]);
    assert_eq!(v["rows"], 21 * 3 * 3);
    assert_eq!(v["reachable"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A rod of 20 mm on the paper geometry said only "no pose of this study is reachable":
/// the warning names the chain and the status that failed most often, with an example.
#[test]
fn a_study_with_nothing_reachable_names_the_chain_and_limit_that_fail_most() {
    let dir = temp_dir("unreachable-why");
    let study = write_file(
        &dir,
        "short-rod.toml",
        study_text("round-path").replace("[sampler]", "[robot.set]\nhexa.h_mm = 20\n[sampler]"),
    );
    let out = dir.join("out");
    let run = run_map(&study, &out, &["--formats", "csv"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    let warning = stderr
        .lines()
        .find(|l| l.contains("warning: no pose of this study is reachable"))
        .unwrap_or_else(|| panic!("{stderr}"));
    for part in [
        "fails most often: `no_ik_chain",
        "of 201 poses sampled",
        "cannot reach: the rod's sphere about Pi misses the arm's circle by",
    ] {
        assert!(warning.contains(part), "`{part}` in {warning}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_csv_longer_than_a_spreadsheet_is_announced_before_the_run() {
    let dir = temp_dir("spreadsheet");
    let study = dir.join("big.toml");
    let text =
        |count: u64| study_template("random-count", &[("count", count.to_string().as_str())]);
    for (count, warned) in [(1_048_575u64, false), (1_048_576, true)] {
        std::fs::write(&study, text(count)).unwrap();
        let loaded = hexamap::input::study::Study::load(&study).unwrap();
        let job = hexamap::run::map::MapJob::for_study(&loaded, &Default::default());
        let warning = job.spreadsheet_warning();
        assert_eq!(warning.is_some(), warned, "{count} rows: {warning:?}");
        if let Some(w) = warning {
            assert!(
                w.contains("split = true") && w.contains("[output.csv]"),
                "{w}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Compares the selected-column and f32 maps in a folder with the full f64 map in
/// another: same rows, the selected columns only, values equal (or within f32 rounding).
const COMPARE_VARIANT: &str = r#"
import csv, json, sys
import h5py
import numpy as np
full_dir, dir = sys.argv[1], sys.argv[2]
full = list(csv.DictReader(open(full_dir + "/map.csv", newline="")))
rows = list(csv.DictReader(open(dir + "/map.csv", newline="")))
f = h5py.File(dir + "/map.h5", "r", locking=False)
g = h5py.File(full_dir + "/map.h5", "r", locking=False)
worst = 0.0
mismatch = []
for name in rows[0].keys():
    for a, b in zip(full, rows):
        if (a[name] == "") != (b[name] == ""):
            mismatch.append(name); break
        if a[name] == "" or name in ("status", "singularity"):
            if a[name] != b[name]: mismatch.append(name); break
            continue
        x, y = float(a[name]), float(b[name])
        if x != 0:
            worst = max(worst, abs(y - x) / abs(x))
        elif y != 0:
            mismatch.append(name); break
    h, k = f[name][()], g[name][()]
    if h.dtype.kind == "f":
        same = np.allclose(h, k, rtol=2**-24, atol=0, equal_nan=True)
    else:
        same = np.array_equal(h, k)
    if not same:
        mismatch.append("h5:" + name)
print(json.dumps({"header": list(rows[0].keys()), "datasets": sorted(f.keys()), "rows": len(rows),
    "dtypes": {n: str(f[n].dtype) for n in f}, "worst_relative": worst, "mismatch": mismatch,
    "precision": f.attrs["precision"] if isinstance(f.attrs["precision"], str) else f.attrs["precision"].decode()}))
"#;

#[test]
fn column_selection_and_f32_write_the_same_values_in_fewer_bytes() {
    let dir = temp_dir("variants");
    let full_study = write_file(
        &dir,
        "full.toml",
        with_formats(&study_text("small-grid"), r#"["csv", "hdf5"]"#),
    );
    let full = dir.join("full");
    assert!(run_map(&full_study, &full, &[]).status.success());
    for (tag, extra) in [
        (
            "columns",
            "columns = [\"stiff_z\", \"cond\", \"det_jx\", \"fe_min\"]\n",
        ),
        ("f32", "precision = \"f32\"\n"),
    ] {
        let study = dir.join(format!("{tag}.toml"));
        std::fs::write(
            &study,
            format!(
                "{}{extra}",
                with_formats(&study_text("small-grid"), r#"["csv", "hdf5"]"#)
            ),
        )
        .unwrap();
        let out = dir.join(tag);
        let run = run_map(&study, &out, &[]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let v = python_json(COMPARE_VARIANT, &[&full, &out]);
        assert_eq!(v["mismatch"], serde_json::json!([]), "{tag}: {v}");
        assert_eq!(v["rows"], 21 * 25 * 25);
        let size = |folder: &Path, name: &str| std::fs::metadata(folder.join(name)).unwrap().len();
        assert!(size(&out, "map.csv") < size(&full, "map.csv"), "{tag}");
        assert!(size(&out, "map.h5") < size(&full, "map.h5"), "{tag}");
        if tag == "columns" {
            // Canonical order, whatever the order in the study.
            let expected: Vec<&str> = hexamap::output::POSE_COLUMNS
                .into_iter()
                .chain(["reachable", "status", "det_jx", "cond", "stiff_z", "fe_min"])
                .collect();
            assert_eq!(v["header"], serde_json::json!(expected));
            assert_eq!(v["datasets"].as_array().unwrap().len(), expected.len());
            assert_eq!(v["worst_relative"], 0.0, "selected columns are exact");
        } else {
            assert_eq!(v["dtypes"]["cond"], "float32");
            assert_eq!(v["dtypes"]["x_mm"], "float64", "pose coordinates stay f64");
            let worst = v["worst_relative"].as_f64().unwrap();
            // Rounding to f32 (2^-24), then the shortest decimal that reads back as the
            // same f32 (up to another half f32 step): 2^-23 at most in the CSV. The HDF5
            // f32 values were checked above within 2^-24.
            assert!(
                worst > 0.0 && worst <= 2f64.powi(-23),
                "f32 rounding: {worst}"
            );
            eprintln!(
                "f32 maps: worst relative error {worst:e}, CSV {} -> {} bytes, HDF5 {} -> {} bytes",
                size(&full, "map.csv"),
                size(&out, "map.csv"),
                size(&full, "map.h5"),
                size(&out, "map.h5")
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_split_csv_survives_kill_9_and_its_parts_join_into_the_whole_map() {
    let dir = temp_dir("split");
    let whole_study = write_file(&dir, "whole.toml", study_text("long-grid"));
    let whole = dir.join("whole");
    assert!(run_map(&whole_study, &whole, &[]).status.success());
    let study = write_file(
        &dir,
        "long.toml",
        format!(
            "{}\n[output]\nformats = [\"csv\"]\n[output.csv]\nsplit = true\npart_rows = 7000\n",
            study_text("long-grid")
        ),
    );
    let out = dir.join("killed");
    let mut child = start_long_run(&study, &out, false);
    // Killed in its third part (7000 rows a part, 4096 a chunk).
    wait_for_chunk(&mut child, &out, 5);
    let _ = child.kill();
    let killed = child.wait().unwrap();
    let finish = run_map(
        &study,
        &out,
        if killed.success() {
            &["--force"]
        } else {
            &["--resume"]
        },
    );
    assert!(
        finish.status.success(),
        "{}",
        String::from_utf8_lossy(&finish.stderr)
    );
    let want = std::fs::read(whole.join("map.csv")).unwrap();
    let header_end = want.iter().position(|&b| b == b'\n').unwrap() + 1;
    let mut joined = want[..header_end].to_vec();
    let parts = 196_000usize.div_ceil(7000);
    for k in 1..=parts {
        let part = std::fs::read(out.join(format!("map-{k:03}.csv"))).unwrap();
        assert!(
            part.starts_with(&want[..header_end]),
            "part {k} has the header"
        );
        let rows = part.iter().filter(|&&b| b == b'\n').count() - 1;
        assert_eq!(rows, 7000, "part {k}");
        joined.extend_from_slice(&part[header_end..]);
    }
    assert!(!out.join(format!("map-{:03}.csv", parts + 1)).exists());
    assert!(joined == want, "the parts do not join into the whole map");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `hexamap map` of `study` into `out`, checkpointing after every chunk, that strace
/// kills (SIGKILL) at its `n`-th call of one of `calls` (e.g. "unlink,unlinkat").
fn map_killed_at(
    study: &Path,
    out: &Path,
    calls: &str,
    n: usize,
    extra: &[&str],
) -> std::process::Output {
    std::process::Command::new("strace")
        .args(["-f", "-qq", "-o", "/dev/null", "-e"])
        .arg(format!("inject={calls}:signal=KILL:when={n}"))
        .arg(assert_cmd::cargo::cargo_bin("hexamap"))
        .args([
            "map",
            study.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
        ])
        .args(["--quiet", "--no-plots", "--checkpoint-seconds", "0"])
        .args(extra)
        .output()
        .expect("strace runs (scripts/setup.sh installs it)")
}

/// `kill -9` at any moment, the last steps included (renaming the outputs, removing the
/// segments, writing the summary): strace delivers SIGKILL at the n-th rename, then the
/// n-th unlink, of a run, for every n until the run gets through; each killed run is
/// resumed, and must end with exactly the files of an uninterrupted run.
#[test]
fn a_run_killed_at_any_rename_or_unlink_resumes_to_the_same_files() {
    let dir = temp_dir("kill-at-syscall");
    let study = write_file(&dir, "small.toml", study_text("three-chunks"));
    let reference = dir.join("reference");
    let run = run_map(
        &study,
        &reference,
        &["--checkpoint-seconds", "0", "--no-plots"],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let parts = ["map-001.csv", "map-002.csv", "map-003.csv"];
    assert!(
        file_names(&reference).iter().any(|f| f == parts[2]),
        "{:?}",
        file_names(&reference)
    );
    let mut kills = 0;
    for calls in ["rename,renameat,renameat2", "unlink,unlinkat"] {
        for n in 1.. {
            let out = dir.join(format!("killed-{}-{n}", &calls[..6]));
            let traced = map_killed_at(&study, &out, calls, n, &[]);
            if traced.status.success() {
                assert!(n > 3, "{calls}: only {n} calls: the run was never killed");
                break;
            }
            kills += 1;
            // Killed before its folder was made (checking the parent is writable) or
            // before its first checkpoint, it starts afresh.
            let resumed = run_map(&study, &out, &["--resume", "--no-plots"]);
            assert!(
                resumed.status.success(),
                "{calls} #{n}: resume failed: {}",
                String::from_utf8_lossy(&resumed.stderr)
            );
            assert_eq!(file_names(&out), file_names(&reference), "{calls} #{n}");
            for name in parts.iter().chain(&["summary.json"]) {
                assert!(
                    std::fs::read(out.join(name)).unwrap()
                        == std::fs::read(reference.join(name)).unwrap(),
                    "{calls} #{n}: {name} differs"
                );
            }
            same_datasets(&out.join("map.h5"), &reference.join("map.h5"));
            let _ = std::fs::remove_dir_all(&out);
        }
    }
    assert!(kills >= 10, "{kills} kills");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A list sampler's poses are part of the run: a list file edited between a stop and
/// `--resume` (same rows count, one value changed) is refused as an edited study is.
#[test]
fn an_edited_pose_list_is_refused_on_resume() {
    let dir = temp_dir("edited-list");
    let mut list = String::from("x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n");
    for k in 0..12_000 {
        list += &format!("{},{},-450,0,0,0\n", k % 100, k / 100);
    }
    std::fs::write(dir.join("poses.csv"), &list).unwrap();
    let study = write_file(&dir, "list.toml", study_text("list-poses-csv"));
    let out = dir.join("out");
    // Killed at its third checkpoint's rename: two chunks of three are done.
    let killed = map_killed_at(
        &study,
        &out,
        "rename,renameat,renameat2",
        3,
        &["--threads", "1"],
    );
    assert!(!killed.status.success());
    assert!(out.join(hexamap::run::map::CHECKPOINT).exists());
    std::fs::write(
        dir.join("poses.csv"),
        list.replacen("\n5,0,-450", "\n5,0,-451", 1),
    )
    .unwrap();
    let resumed = run_map(&study, &out, &["--resume", "--no-plots"]);
    assert_eq!(resumed.status.code(), Some(2), "{resumed:?}");
    let message = String::from_utf8_lossy(&resumed.stderr);
    assert!(
        message.contains("the pose list file changed since the run"),
        "{message}"
    );
    // The list as it was resumes.
    std::fs::write(dir.join("poses.csv"), &list).unwrap();
    let resumed = run_map(&study, &out, &["--resume", "--no-plots"]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bytes from a size as `map` prints it ("7.4 MB", "312 kB").
fn printed_bytes(text: &str) -> f64 {
    let (number, unit) = text.trim().split_once(' ').expect("a number and a unit");
    let scale = match unit {
        "kB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        other => panic!("unit {other} in {text}"),
    };
    number.parse::<f64>().unwrap() * scale
}

/// The estimate printed before a run is close to the CSV it then writes, for a per-pose
/// slice whose reachable region is a fraction of the grid and for a reduced study whose
/// estimate thins the orientations: the disk-space check relies on it.
#[test]
fn the_printed_estimate_is_close_to_the_map_written() {
    let dir = temp_dir("estimate");
    for name in ["slice", "reduced"] {
        let study = write_file(
            &dir,
            &format!("{name}.toml"),
            study_text(&format!("estimate-{name}")),
        );
        let out = dir.join(name);
        let run = hexamap()
            .args([
                "map",
                study.to_str().unwrap(),
                "--output",
                out.to_str().unwrap(),
            ])
            .arg("--no-plots")
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let stderr = String::from_utf8_lossy(&run.stderr);
        let line = stderr
            .lines()
            .find(|l| l.starts_with("estimated:"))
            .unwrap_or_else(|| panic!("no estimate in {stderr}"));
        let csv = line
            .split(", ")
            .find_map(|part| part.strip_suffix(" of CSV"))
            .unwrap_or_else(|| panic!("no CSV size in {line}"));
        let estimated = printed_bytes(csv);
        let real = std::fs::metadata(out.join("map.csv")).unwrap().len() as f64;
        assert!(
            (estimated / real - 1.0).abs() < 0.15,
            "{name}: estimated {estimated} bytes, wrote {real}: {line}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `map --estimate` prints the banner, the estimate and the disk space, of the whole run or
/// of one shard, and writes nothing: no output folder, no lock, no checkpoint.
#[test]
fn map_estimate_prints_the_figures_and_writes_nothing() {
    let dir = temp_dir("estimate-only");
    let study = write_file(&dir, "slice.toml", study_text("estimate-slice"));
    let out = dir.join("out");
    let estimate = |extra: &[&str]| -> String {
        let run = hexamap()
            .args(["map", study.to_str().unwrap(), "--estimate", "--output"])
            .arg(&out)
            .args(extra)
            .env_remove("HEXAMAP_SIMD")
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(!out.exists(), "--estimate wrote {}", out.display());
        String::from_utf8(run.stdout).unwrap()
    };
    let whole = estimate(&[]);
    let lines: Vec<&str> = whole.lines().collect();
    assert_eq!(lines.len(), 3, "{whole}");
    assert!(lines[0].starts_with("study "), "{whole}");
    assert!(
        lines[1].starts_with("estimated: ") && lines[1].contains(" of CSV"),
        "{whole}"
    );
    // The batch kernels' path it was measured on.
    let best = hexamap::linalg::dispatch::best_supported().name();
    assert!(
        lines[1].ends_with(&format!(" on the {best} kernels")),
        "{whole}"
    );
    assert!(
        lines[2].starts_with("disk: needs about ") && lines[2].contains(" free in "),
        "{whole}"
    );
    let rows = |text: &str| -> u64 {
        let line = text.lines().nth(1).unwrap();
        let n = line
            .strip_prefix("estimated: ")
            .unwrap()
            .split(' ')
            .next()
            .unwrap();
        n.parse().unwrap()
    };
    let shard = estimate(&["--shard", "2/4"]);
    assert!(shard.contains("shard 2/4 (rows "), "{shard}");
    let total = rows(&whole);
    assert!(
        rows(&shard).abs_diff(total / 4) <= total / 100 + 8192,
        "{shard}"
    );
    // Not with --resume or --force: they act on an output.
    let both = hexamap()
        .args(["map", study.to_str().unwrap(), "--estimate", "--force"])
        .output()
        .unwrap();
    assert_eq!(both.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Grid and path points stand for the round values of their study: a 10 mm grid from
/// -860 mm and a 1.2° roll axis (which computed in SI gave `-330.00000000000006` and
/// `-22.799999999999997`), and a path in 0.5 mm steps, are written as round numbers in
/// the CSV and in the HDF5 map.
#[test]
fn grid_and_path_coordinates_are_written_as_the_round_values_they_stand_for() {
    let dir = temp_dir("round");
    for name in ["grid", "path"] {
        let study = write_file(
            &dir,
            &format!("{name}.toml"),
            study_text(&format!("round-{name}")),
        );
        let out = dir.join(name);
        let run = run_map(&study, &out, &["--no-plots"]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let v = python_json(
            r#"
import csv, json, sys, h5py
with open(sys.argv[1], newline="") as f:
    rows = list(csv.DictReader(f))
names = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"]
# A round value has at most 3 decimals here; noise shows 10 or more digits.
ugly = [r[n] for r in rows for n in names if len(r[n].split(".")[-1]) > 3]
h5 = h5py.File(sys.argv[2], "r")
h5_ugly = [(n, i) for n in names for i, x in enumerate(h5[n][()]) if x != float(rows[i][n])]
print(json.dumps({"rows": len(rows), "ugly": ugly[:5], "h5_ugly": h5_ugly[:5],
                  "z": sorted({float(r["z_mm"]) for r in rows})[:3]}))
"#,
            &[&out.join("map.csv"), &out.join("map.h5")],
        );
        assert_eq!(v["ugly"], serde_json::json!([]), "{name}: {v}");
        assert_eq!(v["h5_ugly"], serde_json::json!([]), "{name}: {v}");
        if name == "grid" {
            assert_eq!(v["rows"], 117 * 41, "{v}");
            assert_eq!(v["z"], serde_json::json!([-860.0, -850.0, -840.0]), "{v}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A second run into a folder another run is writing is refused, whatever its flags,
/// and the first run ends as if alone; the lock is gone with it.
#[test]
fn a_second_run_into_a_busy_folder_is_refused_and_the_first_ends_well() {
    let dir = temp_dir("busy");
    let study = write_file(
        &dir,
        "long.toml",
        with_formats(&study_text("long-grid"), r#"["csv"]"#),
    );
    let reference = dir.join("reference");
    assert!(
        run_map(&study, &reference, &["--no-plots"])
            .status
            .success()
    );
    let out = dir.join("out");
    let mut first = start_long_run(&study, &out, false);
    wait_for_checkpoint(&out);
    // The first run is paused while it holds the folder, so it cannot finish (and let a
    // second one in) however slowly the attempts below start.
    let signal = |name: &str| {
        let sent = std::process::Command::new("kill")
            .args([name, &first.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success(), "kill {name}");
    };
    signal("-STOP");
    for flags in [&["--force"][..], &["--resume"], &[]] {
        let second = run_map(&study, &out, flags);
        let message = String::from_utf8_lossy(&second.stderr);
        assert!(!second.status.success(), "{flags:?}: {message}");
        assert!(
            message.contains("another hexamap run is writing") && message.contains("--output"),
            "{flags:?}: {message}"
        );
    }
    signal("-CONT");
    assert!(first.wait().unwrap().success());
    assert!(
        std::fs::read(out.join("map.csv")).unwrap()
            == std::fs::read(reference.join("map.csv")).unwrap()
    );
    assert!(!out.join(hexamap::run::map::LOCK).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// An axis of one point is a fixed coordinate: a 1-point z with a 21-point x is a line
/// of 21 × 10 mm, not an area of zero.
#[test]
fn a_one_point_axis_gives_the_map_no_extent() {
    let dir = temp_dir("one-point-axis");
    let study = write_file(&dir, "line.toml", study_text("one-point-axis"));
    let out = dir.join("out");
    assert!(run_map(&study, &out, &["--no-plots"]).status.success());
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["reachable"], 21, "{summary}");
    let length = summary["workspace_length_m"].as_f64().expect("a length");
    assert!((length - 0.21).abs() < 1e-12, "{summary}");
    assert!(summary.get("workspace_area_m2").is_none(), "{summary}");
    assert_eq!(
        summary["grid_axis_values"]["z_mm"],
        serde_json::json!([-450.0])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Merge's messages: every missing shard named at once, the `--formats` of csv-only
/// shards, a folder that does not exist; and `map` warns when shards outnumber chunks.
#[test]
fn merge_names_every_missing_shard_and_the_formats_the_shards_had() {
    let dir = temp_dir("merge-messages");
    let study = write_file(
        &dir,
        "small.toml",
        with_formats(&study_text("small-grid"), r#"["csv", "hdf5"]"#),
    );
    let out = dir.join("out");
    let stderr = |o: &std::process::Output| String::from_utf8_lossy(&o.stderr).to_string();
    let merge = |extra: &[&str]| {
        let mut cmd = study_command("merge", &study, &out);
        cmd.args(extra).arg("--no-plots").output().unwrap()
    };
    // 13 125 poses are 4 chunks of 4096: 6 shards leave 2 empty.
    for index in [1, 3] {
        let run = run_map(
            &study,
            &out,
            &["--shard", &format!("{index}/6"), "--formats", "csv"],
        );
        assert!(run.status.success(), "{}", stderr(&run));
        assert!(
            stderr(&run).contains(
                "warning: 6 shards for 4 chunks of 4096 rows: 2 of the shards hold no rows"
            ) && stderr(&run).contains("--shard i/4 is the most"),
            "{}",
            stderr(&run)
        );
    }
    let missing = merge(&[]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        stderr(&missing).contains("shards 2, 4-6 of 6 are missing or unfinished"),
        "{}",
        stderr(&missing)
    );
    for index in [2, 4, 5, 6] {
        let run = run_map(
            &study,
            &out,
            &["--shard", &format!("{index}/6"), "--formats", "csv"],
        );
        assert!(run.status.success(), "{}", stderr(&run));
    }
    // The shards wrote CSV only, the study asks for CSV and HDF5.
    let formats = merge(&[]);
    assert_eq!(formats.status.code(), Some(2));
    let message = stderr(&formats);
    assert!(
        message.contains("the shards were written with `--formats csv`")
            && message.contains("hexamap merge <study> --formats csv")
            && !message.contains("--force"),
        "{message}"
    );
    let merged = merge(&["--formats", "csv"]);
    assert!(merged.status.success(), "{}", stderr(&merged));
    assert!(out.join("map.csv").is_file() && !out.join("map.h5").exists());
    // A folder that does not exist is said so, not "cannot write".
    let nowhere = hexamap()
        .args(["merge", study.to_str().unwrap(), "--output"])
        .arg(dir.join("nowhere"))
        .output()
        .unwrap();
    assert_eq!(nowhere.status.code(), Some(2));
    assert!(
        stderr(&nowhere).contains("the folder does not exist")
            && !stderr(&nowhere).contains("cannot write"),
        "{}",
        stderr(&nowhere)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `HEXAMAP_SIMD` picks the batch kernels' path: every path the CPU has writes the same
/// bytes, per pose (CSV and HDF5) and reduced over orientations; a value that is not a
/// path stops before any work.
#[test]
fn hexamap_simd_paths_write_the_same_maps_and_a_bad_value_is_refused() {
    let paths = crate::common::simd_paths();
    let dir = temp_dir("simd");
    // Per pose, reduced, and both with the dynamic columns (Newton-Euler runs through the
    // batch kernels' paths too).
    for name in [
        "small-grid",
        "orientations-reduced",
        "dynamic-path",
        "reduced-dynamics",
    ] {
        let study = write_file(&dir, &format!("{name}.toml"), study_text(name));
        let run = |simd: &str| {
            let out = dir.join(format!("{name}-{simd}"));
            study_command("map", &study, &out)
                .args(["--formats", "csv,hdf5", "--no-plots"])
                .env("HEXAMAP_SIMD", simd)
                .assert()
                .success();
            out
        };
        let first = run("auto");
        let csv = |out: &Path| std::fs::read(out.join("map.csv")).unwrap();
        for simd in &paths {
            let other = run(simd.name());
            let path = simd.name();
            assert!(
                csv(&first) == csv(&other),
                "{name}, {path}: map.csv differs from auto's"
            );
            if name == "small-grid" {
                same_datasets(&first.join("map.h5"), &other.join("map.h5"));
            }
        }
    }
    // A trajectory through `hexamap dynamics`: every sample's forces and torques.
    let study = repo("studies/paper-dynamics.toml");
    let trajectory = |simd: &str| {
        let out = dir.join(format!("dynamics-{simd}"));
        hexamap()
            .arg("dynamics")
            .arg(&study)
            .arg("--output")
            .arg(&out)
            .args(["--quiet", "--no-plots"])
            .env("HEXAMAP_SIMD", simd)
            .assert()
            .success();
        std::fs::read(out.join("dynamics.csv")).unwrap()
    };
    let first = trajectory("auto");
    for simd in &paths {
        let path = simd.name();
        assert!(
            first == trajectory(path),
            "{path}: dynamics.csv differs from auto's"
        );
    }
    let study = write_file(&dir, "bad.toml", study_text("small-grid"));
    let refused = study_command("map", &study, &dir.join("bad-out"))
        .env("HEXAMAP_SIMD", "sse9")
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&refused.get_output().stderr).into_owned();
    assert!(
        stderr.contains("HEXAMAP_SIMD=`sse9`") && stderr.contains("`portable`"),
        "{stderr}"
    );
    assert!(!dir.join("bad-out").exists());
}
