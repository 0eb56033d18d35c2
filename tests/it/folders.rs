//! What a run leaves in its output folder: a forced run replaces everything an earlier run
//! of the same job wrote there, and nothing else; atlas and dynamics runs hold the folder's
//! lock as a map does; `--resume` of a folder without a checkpoint starts afresh unless the
//! folder holds another map; a stop request during the final HDF5 join is honoured.

use crate::common::{file_names, fresh_dir, same_datasets, study_command, study_text, write_file};
use std::path::{Path, PathBuf};

fn temp_dir(tag: &str) -> PathBuf {
    fresh_dir("folders", tag)
}

/// Runs `command`, asserts it succeeded and returns its stderr.
fn succeeds(command: &mut assert_cmd::Command) -> String {
    let out = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    stderr
}

/// Runs `command`, asserts it failed with exit code 2 and returns its stderr.
fn fails(command: &mut assert_cmd::Command) -> String {
    let out = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    stderr
}

/// The names of `a`, those of `b` and `extra`, sorted, once each.
fn union(a: &[String], b: &[String], extra: &[&str]) -> Vec<String> {
    let mut names: Vec<String> = a.iter().chain(b).cloned().collect();
    names.extend(extra.iter().map(|s| s.to_string()));
    names.sort();
    names.dedup();
    names
}

/// `three-chunks` (a split CSV and map.h5) without its split.
fn unsplit(study: &str) -> String {
    let split = "[output.csv]\nsplit = true\npart_rows = 5000\n";
    assert!(study.contains(split));
    study.replace(split, "")
}

#[test]
fn a_forced_map_replaces_every_file_of_the_earlier_run_and_keeps_the_users() {
    let dir = temp_dir("forced-map");
    let split = write_file(&dir, "split.toml", study_text("three-chunks"));
    let whole = write_file(&dir, "whole.toml", unsplit(&study_text("three-chunks")));
    let out = dir.join("out");
    succeeds(&mut study_command("map", &split, &out));
    let before = file_names(&out);
    for name in [
        "map-001.csv",
        "map-003.csv",
        "map.h5",
        "cond-x-z.png",
        "report.html",
    ] {
        assert!(before.iter().any(|n| n == name), "{name}: {before:?}");
    }
    write_file(&out, "notes.txt", "my notes");
    // A temporary file of an earlier stopped run, too.
    write_file(&out, ".map-004.csv.partial", "stale");
    // A forced CSV-only run of one file: the folder holds what a fresh run writes, and
    // the user's notes; no part and no map.h5 of the earlier run is left to be drawn.
    succeeds(study_command("map", &whole, &out).args(["--force", "--formats", "csv"]));
    let fresh = dir.join("fresh");
    succeeds(study_command("map", &whole, &fresh).args(["--formats", "csv"]));
    assert_eq!(
        file_names(&out),
        union(&file_names(&fresh), &[], &["notes.txt"])
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "my notes"
    );
    assert!(
        std::fs::read(out.join("map.csv")).unwrap()
            == std::fs::read(fresh.join("map.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_forced_atlas_or_dynamics_run_replaces_only_its_own_earlier_files() {
    let dir = temp_dir("forced-atlas");
    let study = write_file(
        &dir,
        "slice.toml",
        crate::common::study_template("xz-slice", &[("step", "40"), ("tolerance_mm", "1e-3")]),
    );
    // A map and an atlas of one study share its folder.
    let out = dir.join("out");
    succeeds(study_command("map", &study, &out).args(["--formats", "csv"]));
    let map_files = file_names(&out);
    succeeds(study_command("atlas", &study, &out).args(["--formats", "csv,hdf5"]));
    assert!(out.join("atlas.h5").exists());
    write_file(&out, "notes.txt", "my notes");
    succeeds(study_command("atlas", &study, &out).args(["--force", "--formats", "csv"]));
    let fresh = dir.join("fresh-atlas");
    succeeds(study_command("atlas", &study, &fresh).args(["--formats", "csv"]));
    assert_eq!(
        file_names(&out),
        union(&map_files, &file_names(&fresh), &["notes.txt"])
    );

    let dynamics = |name: &str, formats: &str| {
        write_file(
            &dir,
            name,
            format!(
                "version = 1\nkind = \"dynamics\"\nsamples = 2\n[robot]\nuse = \"paper\"\n\
                 [trajectory]\ntype = \"hold\"\npose = [10, -20, -450, 0, 0, 0]\n\
                 duration_s = 0.1\n[output]\nformats = {formats}\n"
            ),
        )
    };
    let both = dynamics("both.toml", r#"["csv", "hdf5"]"#);
    let csv = dynamics("csv.toml", r#"["csv"]"#);
    let out = dir.join("dynamics");
    succeeds(&mut study_command("dynamics", &both, &out));
    assert!(out.join("dynamics.h5").exists());
    write_file(&out, "notes.txt", "my notes");
    succeeds(study_command("dynamics", &csv, &out).arg("--force"));
    let fresh = dir.join("fresh-dynamics");
    succeeds(&mut study_command("dynamics", &csv, &fresh));
    assert_eq!(
        file_names(&out),
        union(&file_names(&fresh), &[], &["notes.txt"])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn atlas_and_dynamics_runs_are_refused_a_folder_another_run_holds() {
    let dir = temp_dir("locked");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let mut held = hexamap::output::folder::OutputFolder::new(&out);
    held.lock().unwrap();
    let atlas = write_file(
        &dir,
        "slice.toml",
        crate::common::study_template("xz-slice", &[("step", "40"), ("tolerance_mm", "1e-3")]),
    );
    let dynamics = write_file(
        &dir,
        "hold.toml",
        crate::common::study_template("dynamics-hold", &[("set", "")]),
    );
    for (command, study) in [("atlas", &atlas), ("dynamics", &dynamics), ("map", &atlas)] {
        let err = fails(&mut study_command(command, study, &out));
        assert!(
            err.contains("another hexamap run is writing"),
            "{command}: {err}"
        );
        // The holder's lock file stays, and nothing was written.
        assert_eq!(file_names(&out), [hexamap::run::map::LOCK], "{command}");
    }
    drop(held);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The files of `folder` equal those of `reference`, byte for byte (map.h5 dataset by
/// dataset).
fn same_files(folder: &Path, reference: &Path) {
    assert_eq!(file_names(folder), file_names(reference));
    for name in file_names(reference) {
        if name == "map.h5" {
            same_datasets(&folder.join(&name), &reference.join(&name));
        } else if name.ends_with(".csv") || name == "summary.json" {
            assert!(
                std::fs::read(folder.join(&name)).unwrap()
                    == std::fs::read(reference.join(&name)).unwrap(),
                "{name} differs"
            );
        }
    }
}

/// A requeued cluster job always passes `--resume`, also when its first try was killed
/// before its first checkpoint or before it made its folder: it starts afresh there, with
/// a note; a folder holding another study's map or stopped run is refused, untouched.
#[test]
fn resume_without_a_checkpoint_starts_afresh_unless_the_folder_holds_another_map() {
    let dir = temp_dir("resume-afresh");
    let study = write_file(&dir, "small.toml", study_text("three-chunks"));
    let map = |out: &Path| {
        let mut command = study_command("map", &study, out);
        command.args(["--no-plots", "--resume"]);
        command
    };
    let reference = dir.join("reference");
    succeeds(study_command("map", &study, &reference).arg("--no-plots"));

    // The folder does not exist yet.
    let absent = dir.join("absent");
    let err = succeeds(&mut map(&absent));
    assert!(
        err.contains("nothing to resume") && err.contains("started from the beginning"),
        "{err}"
    );
    same_files(&absent, &reference);

    // What a run killed before its first checkpoint leaves: this study's temporary files
    // (beside a file of the user's).
    let killed = dir.join("killed");
    std::fs::create_dir_all(&killed).unwrap();
    write_file(&killed, ".study.toml.partial", study_text("three-chunks"));
    write_file(&killed, ".map-001.csv.partial", "x_mm,y");
    write_file(&killed, ".map.h5.segment-000000000000", "");
    let err = succeeds(&mut map(&killed));
    assert!(err.contains("started from the beginning"), "{err}");
    same_files(&killed, &reference);

    // Another study's stopped run, before its first checkpoint: refused, kept.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    write_file(
        &other,
        ".study.toml.partial",
        "version = 1\n# another study\n",
    );
    write_file(&other, ".map.csv.partial", "x_mm,y");
    let err = fails(&mut map(&other));
    assert!(err.contains("changed since"), "{err}");
    assert_eq!(
        std::fs::read_to_string(other.join(".map.csv.partial")).unwrap(),
        "x_mm,y"
    );

    // Another map, finished: refused, kept.
    let finished = dir.join("finished");
    std::fs::create_dir_all(&finished).unwrap();
    write_file(&finished, "map.csv", "x_mm\n1\n");
    write_file(&finished, "notes.txt", "mine");
    let err = fails(&mut map(&finished));
    assert!(
        err.contains("nothing to resume") && err.contains("run without --resume"),
        "{err}"
    );
    assert_eq!(file_names(&finished), ["map.csv", "notes.txt"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// SIGTERM once every chunk is written and the HDF5 segments are being joined into
/// map.h5 (strace sends it when the join creates map.h5's temporary file): the run stops
/// with exit code 3 and no map.h5, and `--resume` finishes the same map.
/// `hexamap map study --output out --quiet --no-plots extra...`, sent SIGTERM by strace
/// when it first opens `file` (an observed state, not a time).
fn map_stopped_on_opening(
    study: &Path,
    out: &Path,
    file: &Path,
    extra: &[&str],
) -> std::process::Output {
    std::process::Command::new("strace")
        .args(["-f", "-qq", "-o", "/dev/null", "-P"])
        .arg(file)
        .args(["-e", "trace=open,openat,creat"])
        .args(["-e", "inject=open,openat,creat:signal=TERM:when=1"])
        .arg(assert_cmd::cargo::cargo_bin("hexamap"))
        .arg("map")
        .arg(study)
        .arg("--output")
        .arg(out)
        .args(["--quiet", "--no-plots"])
        .args(extra)
        .output()
        .expect("strace runs (scripts/setup.sh installs it)")
}

#[test]
fn sigterm_during_the_hdf5_join_stops_the_run_and_resume_finishes_it() {
    let dir = temp_dir("join-stop");
    let study = write_file(
        &dir,
        "long.toml",
        format!(
            "{}\n[output]\nformats = [\"csv\", \"hdf5\"]\n",
            study_text("long-grid")
        ),
    );
    let reference = dir.join("reference");
    succeeds(study_command("map", &study, &reference).arg("--no-plots"));
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let joined = out.join(".map.h5.partial");
    let traced = map_stopped_on_opening(&study, &out, &joined, &["--checkpoint-seconds", "0"]);
    let stderr = String::from_utf8_lossy(&traced.stderr);
    assert_eq!(traced.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("stopped while joining map.h5"), "{stderr}");
    assert!(!out.join("map.h5").exists() && !joined.exists(), "{stderr}");
    assert!(out.join(hexamap::run::map::CHECKPOINT).exists());
    succeeds(study_command("map", &study, &out).args(["--resume", "--no-plots"]));
    same_files(&out, &reference);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_stops_a_dense_reduced_chunk_between_two_positions() {
    // One chunk of 64 positions of 125,000 orientations each: stopped when it opens its
    // CSV, the run used to finish the chunk, so the whole map, before it looked at the
    // request (a cluster's grace is 30 s; dense chunks take longer); it now gives up the
    // chunk within a position and keeps what it had written.
    let dir = temp_dir("dense-stop");
    let study = write_file(&dir, "dense.toml", study_text("dense-reduced"));
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let partial = out.join(".map.csv.partial");
    let traced = map_stopped_on_opening(&study, &out, &partial, &["--threads", "1"]);
    let stderr = String::from_utf8_lossy(&traced.stderr);
    assert_eq!(traced.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("stopped after 0 of 64 rows"), "{stderr}");
    assert!(!out.join("map.csv").exists(), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
