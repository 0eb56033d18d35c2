//! `hexamap design`: the search against brute force, the best design re-evaluated by
//! `hexamap map`, determinism over threads, stop and resume, and bad design studies.

use crate::common::{
    data, file_names, fresh_dir, read_csv, study_command, study_template, write_file,
};
use hexamap::input::design_study::DesignStudy;
use hexamap::run::design::{evaluate, figures};

fn temp_dir(tag: &str) -> std::path::PathBuf {
    fresh_dir("design", tag)
}

fn number(row: &std::collections::HashMap<String, String>, column: &str) -> f64 {
    row[column]
        .parse()
        .unwrap_or_else(|_| panic!("{column} = {:?}", row[column]))
}

/// The best design's row of designs.csv (`design` as design-summary.json names it).
fn best_row(out: &std::path::Path) -> std::collections::HashMap<String, String> {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("design-summary.json")).unwrap())
            .unwrap();
    let best = summary["best"]["design"].as_u64().unwrap().to_string();
    read_csv(&out.join("designs.csv"))
        .into_iter()
        .find(|r| r["design"] == best)
        .expect("the best design is a row")
}

/// The brute-force best of the study's first objective (maximised GCI) over `grid`
/// values of its variables, through the same evaluator as the search.
fn brute_force(study: &DesignStudy, grid: &[Vec<f64>]) -> (Vec<f64>, f64) {
    let quantities = figures(study);
    let mut best = (Vec::new(), f64::NEG_INFINITY);
    for values in grid {
        let e = evaluate(study, &quantities, values);
        if e.violation == 0.0 && e.figures[0] > best.1 {
            best = (values.clone(), e.figures[0]);
        }
    }
    best
}

#[test]
fn the_search_finds_the_optimum_a_brute_force_grid_finds() {
    let dir = temp_dir("brute-force");
    // One variable, h from 500 to 700 mm, in a grid of 1 mm.
    let one = write_file(
        &dir,
        "one.toml",
        study_template(
            "design-one",
            &[
                ("more_variables", ""),
                ("population", "10"),
                ("evaluations", "300"),
            ],
        ),
    );
    let study = DesignStudy::load(&one).unwrap();
    let grid: Vec<Vec<f64>> = (0..=200).map(|k| vec![500.0 + k as f64]).collect();
    let (at, gci) = brute_force(&study, &grid);
    assert!(
        at[0] > 510.0 && at[0] < 690.0,
        "an interior optimum: {at:?}"
    );
    let out = dir.join("one");
    study_command("design", &one, &out).assert().success();
    let best = best_row(&out);
    let h = number(&best, "hexa.h_mm");
    assert!((h - at[0]).abs() <= 1.0, "search {h}, grid {}", at[0]);
    assert!(
        number(&best, "gci") >= gci - 1e-12,
        "the grid beats the search"
    );

    // Two variables, h and rp, in a grid of 5 mm.
    let two = write_file(
        &dir,
        "two.toml",
        study_template(
            "design-one",
            &[
                ("more_variables", "\"hexa.rp_mm\" = [60, 160]"),
                ("population", "20"),
                ("evaluations", "800"),
            ],
        ),
    );
    let study = DesignStudy::load(&two).unwrap();
    let grid: Vec<Vec<f64>> = (0..=30)
        .flat_map(|i| (0..=20).map(move |j| vec![550.0 + 5.0 * i as f64, 60.0 + 5.0 * j as f64]))
        .collect();
    let (at, gci) = brute_force(&study, &grid);
    let out = dir.join("two");
    study_command("design", &two, &out).assert().success();
    let best = best_row(&out);
    let (h, rp) = (number(&best, "hexa.h_mm"), number(&best, "hexa.rp_mm"));
    assert!(
        (h - at[0]).abs() <= 5.0 && (rp - at[1]).abs() <= 5.0,
        "search ({h}, {rp}), grid {at:?}"
    );
    assert!(number(&best, "gci") >= gci - 1e-12);
}

/// Runs the front study (`population`, `evaluations`, `seed`) into `dir/name`.
fn front_study(
    dir: &std::path::Path,
    population: u32,
    evaluations: u32,
    seed: u32,
) -> std::path::PathBuf {
    write_file(
        dir,
        "front.toml",
        study_template(
            "design-front",
            &[
                ("population", &population.to_string()),
                ("evaluations", &evaluations.to_string()),
                ("seed", &seed.to_string()),
            ],
        ),
    )
}

#[test]
fn the_best_design_mapped_by_hexamap_map_gives_its_figures_exactly() {
    let dir = temp_dir("re-evaluated");
    let study = front_study(&dir, 12, 48, 3);
    let out = dir.join("out");
    study_command("design", &study, &out).assert().success();
    let names = file_names(&out);
    for name in [
        "designs.csv",
        "designs.h5",
        "pareto.csv",
        "best.toml",
        "best-task.toml",
        "best-workspace.toml",
        "design-summary.json",
        "design-study.toml",
        "pareto-001.toml",
    ] {
        assert!(names.contains(&name.to_string()), "{name} in {names:?}");
    }
    let best = best_row(&out);
    assert_eq!(best["feasible"], "1", "{best:?}");
    // The robot file loads as it is: `robot show` and the task map.
    crate::common::hexamap()
        .args(["robot", "show"])
        .arg(out.join("best.toml"))
        .assert()
        .success();
    let task = out.join("task");
    study_command("map", &out.join("best-task.toml"), &task)
        .arg("--no-plots")
        .assert()
        .success();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(task.join("summary.json")).unwrap()).unwrap();
    let rows = read_csv(&task.join("map.csv"));
    let column = |c: &str| -> Vec<f64> { rows.iter().filter_map(|r| r[c].parse().ok()).collect() };
    let positions = summary["positions"].as_f64().unwrap();
    assert_eq!(
        number(&best, "gci"),
        summary["global_conditioning_index"].as_f64().unwrap()
    );
    assert_eq!(
        number(&best, "reachable_share"),
        summary["positions_fully_reachable"].as_f64().unwrap() / positions
    );
    assert_eq!(
        number(&best, "in_band_t_share"),
        summary["in_band_t"].as_f64().unwrap() / positions
    );
    let cond_max = column("cond_max");
    assert_eq!(
        number(&best, "max(cond_max)"),
        cond_max.iter().cloned().fold(f64::MIN, f64::max)
    );
    let fe = column("fe_min_min");
    assert_eq!(
        number(&best, "min(fe_min_min)"),
        fe.iter().cloned().fold(f64::MAX, f64::min)
    );
    // The mean in row order, as the design sums it.
    let means = column("cond_mean");
    let mean = means.iter().fold(0.0, |s, v| s + v) / means.len() as f64;
    assert_eq!(number(&best, "mean(cond_mean)"), mean);

    // The regular workspace: a cube of the reported side whose every pose meets the
    // constraints.
    let cube_text = std::fs::read_to_string(out.join("best-workspace.toml")).unwrap();
    let side = number(&best, "workspace_mm");
    assert!(side > 0.0);
    let cube = out.join("cube");
    study_command("map", &out.join("best-workspace.toml"), &cube)
        .arg("--no-plots")
        .assert()
        .success();
    let cube_rows = read_csv(&cube.join("map.csv"));
    assert_eq!(cube_rows.len(), 27, "3 x 3 x 3 positions:\n{cube_text}");
    let xs: Vec<f64> = cube_rows.iter().map(|r| number(r, "x_mm")).collect();
    let extent =
        xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        (extent - side).abs() < 1e-9 * side,
        "extent {extent}, side {side}"
    );
    for r in &cube_rows {
        assert_eq!(number(r, "reachable_fraction"), 1.0);
        assert_eq!(number(r, "in_band_t_fraction"), 1.0);
        assert!(number(r, "cond_max") <= 60.0);
        assert!(number(r, "fe_min_min") >= 0.05);
    }
    // The Pareto front: every row is on it, feasible, and no row dominates another.
    let front = read_csv(&out.join("pareto.csv"));
    assert!(!front.is_empty());
    for a in &front {
        assert_eq!(a["pareto"], "1");
        assert_eq!(a["feasible"], "1");
        for b in &front {
            let (ga, gb) = (number(a, "gci"), number(b, "gci"));
            let (wa, wb) = (number(a, "workspace_mm"), number(b, "workspace_mm"));
            assert!(
                !(gb >= ga && wb >= wa && (gb > ga || wb > wa)),
                "{b:?} dominates {a:?}"
            );
        }
    }
    // designs.h5 holds designs.csv's columns (h5py, an independent reader).
    let h5 = crate::common::python_json(
        "import h5py, json, sys\nf = h5py.File(sys.argv[1])\nprint(json.dumps({k: [None if x != x else x for x in f[k][()].tolist()] for k in ['design', 'gci', 'feasible']}))",
        &[out.join("designs.h5")],
    );
    let rows = read_csv(&out.join("designs.csv"));
    assert_eq!(h5["design"].as_array().unwrap().len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        let gci = h5["gci"][k].as_f64();
        match r["gci"].as_str() {
            "" => assert!(gci.is_none(), "NaN reads as null"),
            text => assert_eq!(gci, Some(text.parse::<f64>().unwrap())),
        }
    }
}

#[test]
fn a_design_run_is_the_same_on_one_and_two_threads_and_its_seed_decides_it() {
    let dir = temp_dir("threads");
    let study = front_study(&dir, 8, 24, 5);
    let run = |name: &str, threads: &str| {
        let out = dir.join(name);
        study_command("design", &study, &out)
            .args(["--threads", threads, "--formats", "csv"])
            .assert()
            .success();
        out
    };
    let (one, two) = (run("one", "1"), run("two", "2"));
    for file in [
        "designs.csv",
        "pareto.csv",
        "best.toml",
        "best-workspace.toml",
    ] {
        assert!(
            std::fs::read(one.join(file)).unwrap() == std::fs::read(two.join(file)).unwrap(),
            "{file} differs between 1 and 2 threads"
        );
    }
    let other = front_study(&dir, 8, 24, 6);
    let out = dir.join("seed6");
    study_command("design", &other, &out).assert().success();
    assert!(
        std::fs::read(out.join("designs.csv")).unwrap()
            != std::fs::read(one.join("designs.csv")).unwrap()
    );
}

/// The generations of the checkpoint in `out`, if one is there and reads.
fn checkpointed_designs(out: &std::path::Path) -> usize {
    let path = out.join(".hexamap-design-checkpoint.json");
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["records"].as_array().map(Vec::len))
        .unwrap_or(0)
}

#[test]
fn a_stopped_or_killed_design_run_resumes_to_the_uninterrupted_result() {
    let dir = temp_dir("resume");
    let study = front_study(&dir, 8, 1600, 7);
    let whole = dir.join("whole");
    study_command("design", &study, &whole)
        .args(["--formats", "csv"])
        .assert()
        .success();
    let want = std::fs::read(whole.join("designs.csv")).unwrap();
    for (name, signal) in [("term", "TERM"), ("kill", "KILL")] {
        let out = dir.join(name);
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hexamap"))
            .args([
                "design",
                study.to_str().unwrap(),
                "--quiet",
                "--formats",
                "csv",
                "--output",
            ])
            .arg(&out)
            .spawn()
            .unwrap();
        // Stop it once two generations are checkpointed (an observed state, not a time).
        let ended_early = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break Some(status);
            }
            if checkpointed_designs(&out) >= 16 {
                break None;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        assert!(
            ended_early.is_none(),
            "the run ended before two generations were seen"
        );
        {
            let pid = child.id().to_string();
            std::process::Command::new("kill")
                .args([&format!("-{signal}"), &pid])
                .status()
                .unwrap();
            let status = child.wait().unwrap();
            if signal == "TERM" {
                assert!(status.code() == Some(3) || status.success(), "{status:?}");
            }
        }
        if !out.join("designs.csv").exists() {
            assert!(checkpointed_designs(&out) >= 16);
            study_command("design", &study, &out)
                .args(["--resume", "--formats", "csv"])
                .assert()
                .success();
        }
        assert!(
            std::fs::read(out.join("designs.csv")).unwrap() == want,
            "designs.csv after {signal} and --resume differs"
        );
        assert!(!out.join(".hexamap-design-checkpoint.json").exists());
    }
    // A stopped run is not overwritten by a new one without --resume or --force.
    let out = dir.join("refused");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::copy(
        dir.join("whole").join("design-study.toml"),
        out.join(".hexamap-design-checkpoint.json"),
    )
    .unwrap();
    let refused = study_command("design", &study, &out).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
}

#[test]
fn every_bad_design_study_gives_its_expected_error() {
    crate::common::bad_studies_fail("design", &data("bad/designs"), 15);
}

#[test]
fn a_candidate_that_cannot_be_built_is_an_infeasible_row_not_an_error() {
    let dir = temp_dir("unbuildable");
    // Rods shorter than the platform can reach: some candidates are no valid robot.
    let text = study_template(
        "design-one",
        &[
            ("more_variables", "\"hexa.rp_mm\" = [-50, 160]"),
            ("population", "10"),
            ("evaluations", "40"),
        ],
    );
    let study = write_file(&dir, "bad-rp.toml", text);
    let out = dir.join("out");
    study_command("design", &study, &out).assert().success();
    let rows = read_csv(&out.join("designs.csv"));
    let refused: Vec<_> = rows
        .iter()
        .filter(|r| r["why"].starts_with("not a valid robot"))
        .collect();
    assert!(!refused.is_empty(), "no candidate with rp_mm < 0");
    for r in refused {
        assert_eq!(r["feasible"], "0");
        assert!(number(r, "hexa.rp_mm") <= 0.0, "{r:?}");
        assert_eq!(r["gci"], "");
    }
}

#[test]
fn an_explicit_robot_varies_per_chain_keys_under_a_torque_bound() {
    let dir = temp_dir("explicit");
    // The paper preset in its explicit form, where chain keys apply, with its masses.
    let explicit = crate::common::hexamap()
        .args(["robot", "show", "paper", "--toml"])
        .output()
        .unwrap();
    let robot_text = String::from_utf8(explicit.stdout).unwrap();
    assert!(robot_text.contains("[mass]"));
    let robot = write_file(&dir, "explicit-paper.toml", robot_text);
    let text = format!(
        r#"version = 1
kind = "design"
[robot]
use = "{}"
[variables]
"chain.l_mm" = [250, 350]
"chain.2.h_mm" = {{ low = 450, high = 550, step = 10 }}
[task.sampler]
kind = "path"
from = [0, 0, -450, 0, 0, 0]
to = [60, 0, -450, 0, 0, 0]
points = 4
[task.dynamics]
metrics = ["tau_accel_max"]
accel_mps2 = 5
[constraints]
bounds = [{{ of = "max(tau_accel_max_nm)", at_most = 4 }}]
[[objective]]
minimise = "max(tau_accel_max_nm)"
[search]
population = 8
evaluations = 24
"#,
        robot.display()
    );
    let study = write_file(&dir, "explicit.toml", text);
    let out = dir.join("out");
    // --estimate writes nothing.
    let estimate = study_command("design", &study, &out)
        .arg("--estimate")
        .output()
        .unwrap();
    assert!(
        estimate.status.success(),
        "{}",
        String::from_utf8_lossy(&estimate.stderr)
    );
    assert!(String::from_utf8_lossy(&estimate.stdout).contains("estimate: 24 designs"));
    assert!(!out.exists(), "--estimate wrote {out:?}");
    study_command("design", &study, &out).assert().success();
    let best = best_row(&out);
    let l = number(&best, "chain.l_mm");
    let h2 = number(&best, "chain.2.h_mm");
    assert_eq!(h2 % 10.0, 0.0, "on its step: {h2}");
    // best.toml holds the values: every chain's l, chain 2's own h.
    let file: toml::Table = std::fs::read_to_string(out.join("best.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let chains = file["chain"].as_array().unwrap();
    for (j, c) in chains.iter().enumerate() {
        assert_eq!(c["l_mm"].as_float(), Some(l), "chain {}", j + 1);
    }
    assert_eq!(chains[1]["h_mm"].as_float(), Some(h2));
    assert_ne!(chains[0]["h_mm"].as_float(), Some(h2));
    // The torque it reports is the task map's.
    let task = out.join("task");
    study_command("map", &out.join("best-task.toml"), &task)
        .arg("--no-plots")
        .assert()
        .success();
    let worst = read_csv(&task.join("map.csv"))
        .iter()
        .map(|r| number(r, "tau_accel_max_nm"))
        .fold(f64::MIN, f64::max);
    assert_eq!(number(&best, "max(tau_accel_max_nm)"), worst);
}

#[test]
fn a_cylindrical_workspace_is_mapped_at_positions_that_all_meet_the_constraints() {
    let dir = temp_dir("cylinder");
    let text = std::fs::read_to_string(front_study(&dir, 8, 24, 9))
        .unwrap()
        .replace("[workspace]", "[workspace]\nshape = \"cylinder\"");
    let study = write_file(&dir, "cylinder.toml", text);
    let out = dir.join("out");
    study_command("design", &study, &out)
        .args(["--no-plots", "--formats", "csv"])
        .assert()
        .success();
    let best = best_row(&out);
    let side = number(&best, "workspace_mm");
    assert!(side > 0.0, "{best:?}");
    let cylinder = out.join("cylinder");
    study_command("map", &out.join("best-workspace.toml"), &cylinder)
        .arg("--no-plots")
        .assert()
        .success();
    let rows = read_csv(&cylinder.join("map.csv"));
    // 3 levels of a centre and rings of 6 and 12.
    assert_eq!(rows.len(), 3 * 19);
    let radius = rows
        .iter()
        .map(|r| number(r, "x_mm").hypot(number(r, "y_mm")))
        .fold(0.0, f64::max);
    assert!(
        (2.0 * radius - side).abs() < 1e-9 * side,
        "radius {radius}, side {side}"
    );
    let zs: Vec<f64> = rows.iter().map(|r| number(r, "z_mm")).collect();
    let height =
        zs.iter().cloned().fold(f64::MIN, f64::max) - zs.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        (height - side).abs() < 1e-9 * side,
        "height {height}, side {side}"
    );
    for r in &rows {
        assert_eq!(number(r, "reachable_fraction"), 1.0);
        assert_eq!(number(r, "in_band_t_fraction"), 1.0);
        assert!(number(r, "cond_max") <= 60.0);
    }
}
