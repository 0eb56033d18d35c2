//! Study files that load: the options of `[robot.set]` and `[output]` give the values
//! `Study` exposes. (Bad studies and their messages: `tests/data/bad/studies`, walked by
//! `tests/it/map.rs`.)

use crate::common::{study_template, study_text};
use hexamap::input::study::{MAX_CSV_PART_ROWS, Study};
use hexamap::output::{Precision, metric_columns};
use hexamap::robot::presets::preset;
use hexamap::robot::{CHAINS, Robot};
use hexamap::units::{deg, mm};
use std::path::{Path, PathBuf};

fn temp_dir(tag: &str) -> PathBuf {
    crate::common::fresh_dir("study", tag)
}

fn good_robot(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/good")
        .join(name)
        .display()
        .to_string()
}

/// Loads a study made of `robot` (the `[robot]` section and what follows it) and `rest`.
fn study(tag: &str, robot: &str, rest: &str) -> Study {
    let path = temp_dir(tag).join("study.toml");
    let text = study_template("robot-and-rest", &[("robot", robot), ("rest", rest)]);
    std::fs::write(&path, &text).unwrap();
    Study::load(&path).unwrap_or_else(|e| panic!("{tag}: {e}\n{text}"))
}

fn robot_of(tag: &str, robot: &str) -> Robot {
    study(tag, robot, "").robot
}

/// Equal robots, bit for bit: `Debug` writes every f64 in its shortest round-trip form
/// (and tells -0.0 from 0.0, which `==` does not).
fn assert_same_bits(a: &Robot, b: &Robot, what: &str) {
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

#[test]
fn an_empty_set_gives_the_robot_in_use_bit_for_bit() {
    let files = [
        "paper.toml",
        "paper_limits.toml",
        "crossed.toml",
        "explicit_paper.toml",
    ];
    let specs: Vec<String> = ["paper", "stewartjs"]
        .iter()
        .map(|s| s.to_string())
        .chain(files.iter().map(|f| good_robot(f)))
        .collect();
    for (i, spec) in specs.iter().enumerate() {
        let plain = robot_of(&format!("plain-{i}"), &format!("[robot]\nuse = {spec:?}"));
        let empty = robot_of(
            &format!("empty-{i}"),
            &format!("[robot]\nuse = {spec:?}\n[robot.set]"),
        );
        assert_same_bits(&plain, &empty, spec);
        // Empty tables too; on `paper` an empty `chain` table goes through the explicit form.
        let tables = robot_of(
            &format!("tables-{i}"),
            &format!("[robot]\nuse = {spec:?}\n[robot.set]\nlimits = {{}}\nstiffness = {{}}"),
        );
        assert_same_bits(&plain, &tables, spec);
    }
    let paper = preset("paper").unwrap();
    let chains = robot_of("chain-table", "[robot]\nuse = \"paper\"\n[robot.set.chain]");
    assert_same_bits(&paper, &chains, "paper through its explicit form");
}

#[test]
fn a_robot_file_next_to_the_study_can_be_overridden() {
    let dir = temp_dir("beside");
    std::fs::copy(good_robot("crossed.toml"), dir.join("robot.toml")).unwrap();
    let path = dir.join("study.toml");
    let robot = "[robot]\nuse = \"robot.toml\"\n[robot.set]\nhexa.l_mm = 310";
    let text = study_template("robot-and-rest", &[("robot", robot), ("rest", "")]);
    std::fs::write(&path, text).unwrap();
    let robot = Study::load(&path).unwrap().robot;
    // The same as editing the file: its mounting axes are centred at its home pose,
    // so they follow the new arm length too.
    let text = std::fs::read_to_string(good_robot("crossed.toml")).unwrap();
    assert!(text.contains("\nl_mm = 150\n"));
    let edited = text.replace("\nl_mm = 150\n", "\nl_mm = 310\n");
    let origin = dir.join("robot.toml").display().to_string();
    let expected = hexamap::input::robot_file::parse_str(&edited, &origin).unwrap();
    assert_eq!(expected.name, "robot", "the file's stem");
    assert!(expected.chains.iter().all(|c| c.l == mm(310.0)));
    assert_same_bits(&robot, &expected, "crossed with l = 310 mm");
}

#[test]
fn a_parametric_override_changes_exactly_that_parameter() {
    let robot = robot_of(
        "rod",
        "[robot]\nuse = \"paper\"\n[robot.set]\nhexa.h_mm = 480",
    );
    let mut expected = preset("paper").unwrap();
    for chain in &mut expected.chains {
        chain.h = mm(480.0);
    }
    assert_same_bits(&robot, &expected, "paper with h = 480 mm");
    assert_ne!(robot, preset("paper").unwrap());
}

#[test]
fn an_actuator_range_holds_for_every_chain_even_when_the_preset_gives_them_chain_by_chain() {
    let robot = robot_of(
        "range",
        "[robot]\nuse = \"stewartjs\"\n[robot.set]\nlimits.theta_deg = [-80, 80]",
    );
    let mut expected = preset("stewartjs").unwrap();
    expected.limits.theta = [Some((deg(-80.0), deg(80.0))); CHAINS];
    assert_same_bits(&robot, &expected, "stewartjs within ±80°");
}

#[test]
fn chain_overrides_change_one_chain_or_all_of_them() {
    let robot = robot_of(
        "one-chain",
        "[robot]\nuse = \"paper\"\n[robot.set]\nchain.3.l_mm = 310",
    );
    let mut expected = preset("paper").unwrap();
    expected.chains[2].l = mm(310.0);
    assert_same_bits(&robot, &expected, "paper with chain 3's arm at 310 mm");

    // `chain.KEY` sets every chain, then `chain.N.KEY` chain N; the common stiffness
    // replaces the preset's per-chain values.
    let robot = robot_of(
        "stiffness",
        "[robot]\nuse = \"stewartjs\"\n[robot.set]\nname = \"stiff servos\"\nstiffness.actuator_nm_per_rad = 2e4\nchain.5.stiffness_nm_per_rad = 5e3\nchain.h_mm = 140\nchain.2.h_mm = 141",
    );
    let mut expected = preset("stewartjs").unwrap();
    expected.name = "stiff servos".into();
    expected.actuator_stiffness = [2e4; CHAINS];
    expected.actuator_stiffness[4] = 5e3;
    for chain in &mut expected.chains {
        chain.h = mm(140.0);
    }
    expected.chains[1].h = mm(141.0);
    assert_same_bits(&robot, &expected, "stewartjs, stiffer, longer rods");
}

#[test]
fn a_cone_set_on_a_parametric_robot_centres_its_mounting_axes() {
    // As if the key were written in the robot file: the axes are centred at home.
    let robot = robot_of(
        "cone",
        "[robot]\nuse = \"paper\"\n[robot.set]\nlimits.cone_pa_deg = 40",
    );
    let text = std::fs::read_to_string(good_robot("paper.toml")).unwrap()
        + "\n[limits]\ncone_pa_deg = 40\n";
    let expected = hexamap::input::robot_file::parse_str(&text, "paper.toml").unwrap();
    assert_same_bits(&robot, &expected, "paper with a cone at Pa");
    assert_ne!(
        robot.limits.pa_axis,
        preset("paper").unwrap().limits.pa_axis
    );
}

#[test]
fn columns_are_checked_and_kept_in_the_canonical_order() {
    let robot = "[robot]\nuse = \"paper\"";
    assert_eq!(study("all", robot, "").columns, None);
    let picked = study(
        "picked",
        robot,
        "[output]\ncolumns = [\"fcap_x\", \"cond\", \"det_jx\", \"singularity\"]",
    );
    assert_eq!(
        picked.columns.unwrap(),
        ["det_jx", "cond", "fcap_x", "singularity"]
    );
    let none = study("none", robot, "[output]\ncolumns = []");
    assert_eq!(none.columns, Some(vec![]));
    let every: Vec<String> = metric_columns().into_iter().rev().collect();
    let list = format!("[output]\ncolumns = {every:?}");
    assert_eq!(study("every", robot, &list).columns, Some(metric_columns()));
}

#[test]
fn reduced_maps_take_reduced_columns_and_hdf5() {
    let path = temp_dir("reduced").join("study.toml");
    let text = study_text("reduced-columns");
    std::fs::write(&path, text).unwrap();
    let study = Study::load(&path).unwrap();
    assert!(study.orientations.is_some());
    assert_eq!(study.formats, ["csv", "hdf5"]);
    assert_eq!(
        study.columns.unwrap(),
        ["reachable_fraction", "cond_mean", "ti_min_abs"]
    );
    assert_eq!(study.precision, Precision::F32);
}

#[test]
fn precision_defaults_to_f64() {
    let robot = "[robot]\nuse = \"paper\"";
    assert_eq!(study("p-default", robot, "").precision, Precision::F64);
    let f64_study = study("p-64", robot, "[output]\nprecision = \"f64\"");
    assert_eq!(f64_study.precision, Precision::F64);
    let f32_study = study("p-32", robot, "[output]\nprecision = \"f32\"");
    assert_eq!(f32_study.precision, Precision::F32);
}

#[test]
fn csv_parts_hold_a_spreadsheet_of_rows_unless_told_otherwise() {
    let robot = "[robot]\nuse = \"paper\"";
    assert_eq!(study("csv-default", robot, "").csv_part_rows, None);
    let unsplit = study("csv-off", robot, "[output.csv]\nsplit = false");
    assert_eq!(unsplit.csv_part_rows, None);
    let split = study("csv-on", robot, "[output.csv]\nsplit = true");
    assert_eq!(split.csv_part_rows, Some(MAX_CSV_PART_ROWS));
    assert_eq!(MAX_CSV_PART_ROWS, 1_048_575);
    let small = study(
        "csv-small",
        robot,
        "[output.csv]\nsplit = true\npart_rows = 1000",
    );
    assert_eq!(small.csv_part_rows, Some(1000));
    let largest = study(
        "csv-largest",
        robot,
        "[output.csv]\nsplit = true\npart_rows = 1048575",
    );
    assert_eq!(largest.csv_part_rows, Some(MAX_CSV_PART_ROWS));
}

#[test]
fn dynamics_tables_give_settings_and_columns_in_canonical_order() {
    let robot = "[robot]\nuse = \"paper\"";
    let off = study("dyn-off", robot, "");
    assert!(off.settings.dynamics.is_none() && off.dynamic_columns.is_empty());
    let hold = study(
        "dyn-hold",
        robot,
        "[dynamics]\nmetrics = [\"tau_hold\", \"tau_hold_max\"]",
    );
    let mut want = vec!["tau_hold_max_nm".to_string()];
    want.extend((1..=CHAINS).map(|j| format!("tau_hold{j}_nm")));
    assert_eq!(hold.dynamic_columns, want);
    let settings = hold.settings.dynamics.unwrap();
    assert_eq!((settings.accel, settings.angular_accel), (0.0, 0.0));
    let accel = study(
        "dyn-accel",
        robot,
        "[dynamics]\nmetrics = [\"tau_accel_max\"]\naccel_mps2 = 7.5\nangular_accel_degps2 = 180",
    );
    assert_eq!(accel.dynamic_columns, ["tau_accel_max_nm"]);
    let settings = accel.settings.dynamics.unwrap();
    assert_eq!(settings.accel, 7.5);
    assert_eq!(settings.angular_accel, deg(180.0));
    // The kinematic selection is independent of the dynamic one.
    let both = study(
        "dyn-both",
        robot,
        "[dynamics]\nmetrics = [\"tau_hold_max\"]\n[output]\ncolumns = [\"cond\"]",
    );
    assert_eq!(both.columns.unwrap(), ["cond"]);
    assert_eq!(both.dynamic_columns, ["tau_hold_max_nm"]);
}

#[test]
fn reduced_dynamics_take_the_max_columns() {
    let path = temp_dir("dyn-reduced").join("study.toml");
    let text = study_text("reduced-dynamics");
    std::fs::write(&path, text).unwrap();
    let study = Study::load(&path).unwrap();
    assert_eq!(
        study.dynamic_columns,
        ["tau_hold_max_max_nm", "tau_accel_max_max_nm"]
    );
    assert_eq!(study.settings.dynamics.unwrap().accel, 3.0);
}
