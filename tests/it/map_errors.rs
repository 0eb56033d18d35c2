//! `hexamap map` against a full disk and an unwritable folder, on real small filesystems
//! (tmpfs mounts: permissions do not stop root, which runs CI). Each must give a clear
//! error and a non-zero exit, leave no file with a final name that is not whole, and lose
//! nothing finished: a run stopped by a full disk resumes to the uninterrupted map.
//! Without root the tmpfs tests print "skipped: needs root to mount tmpfs" and pass.

use crate::common::{Tmpfs, file_names, same_datasets, study_command, study_text, write_file};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn temp_dir(tag: &str) -> PathBuf {
    crate::common::fresh_dir("errors", tag)
}

/// A study with an HDF5 map beside (or instead of) the CSV.
fn with_formats(study: &str, formats: &str, deflate_level: u32) -> String {
    format!("{study}\n[output]\nformats = {formats}\ndeflate_level = {deflate_level}\n")
}

/// `hexamap map` of `study` into `out`, quiet and without pictures: these tests list the
/// output folder; pictures are tested in tests/it/plot.rs.
fn map(study: &Path, out: &Path) -> assert_cmd::Command {
    let mut command = study_command("map", study, out);
    command.arg("--no-plots");
    command
}

/// Runs `hexamap map` expecting failure (exit code 2); returns its stderr.
fn map_fails(study: &Path, out: &Path) -> String {
    let out = map(study, out).assert().code(2).get_output().stderr.clone();
    String::from_utf8(out).unwrap()
}

/// The whole number right after `before` in `text`.
fn number_after(text: &str, before: &str) -> u64 {
    let start = text
        .find(before)
        .unwrap_or_else(|| panic!("no '{before}' in: {text}"))
        + before.len();
    let digits: String = text[start..]
        .chars()
        .take_while(|c| c.is_ascii_digit())
        .collect();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("no number after '{before}' in: {text}"))
}

/// The uninterrupted map of `study`, on an ordinary disk: (map.csv, summary.json).
fn reference(dir: &Path, study: &Path) -> (Vec<u8>, Vec<u8>) {
    let out = dir.join("reference");
    map(study, &out).assert().success();
    (
        std::fs::read(out.join("map.csv")).unwrap(),
        std::fs::read(out.join("summary.json")).unwrap(),
    )
}

#[test]
fn a_study_too_big_for_the_disk_is_refused_with_the_figures_and_writes_nothing() {
    let Some(disk) = Tmpfs::mount("small", "size=1m") else {
        return;
    };
    let dir = temp_dir("small");
    let study = write_file(&dir, "grid.toml", study_text("errors-grid"));
    let (csv, _) = reference(&dir, &study);
    let available_mb = disk.available() / 1_000_000;
    // Into a new folder on the small disk, and into the disk's (existing) root.
    for out in [disk.path.join("out"), disk.path.clone()] {
        let err = map_fails(&study, &out);
        let needed_mb = number_after(&err, "needs about ");
        let free_mb = number_after(&err, &format!("'{}' has ", out.display()));
        assert!(err.contains(" MB free"), "{err}");
        // The figures: the estimate is close to the real CSV, the free space is the disk's.
        let real = csv.len() as f64;
        assert!(
            (needed_mb as f64 * 1e6) <= real * 1.2 && ((needed_mb + 1) as f64 * 1e6) >= real * 0.8,
            "needs {needed_mb} MB for a CSV of {real} bytes: {err}"
        );
        assert_eq!(free_mb, available_mb, "{err}");
        assert!(needed_mb > free_mb, "{err}");
        // The fix.
        for fix in ["free some space", "--output", "shrink the study"] {
            assert!(err.contains(fix), "no '{fix}' in: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        // Nothing written: no folder, no map, no partial file, no summary, no checkpoint.
        assert_eq!(file_names(&disk.path), Vec::<String>::new(), "{err}");
    }
}

/// The figures of a refusal on a disk with less than 1 MB free must not read "0 MB".
#[test]
fn the_figures_of_a_refusal_are_not_rounded_down_to_0_mb() {
    let Some(disk) = Tmpfs::mount("tiny", "size=512k") else {
        return;
    };
    let dir = temp_dir("tiny");
    let study = write_file(&dir, "line.toml", study_text("errors-line"));
    let err = map_fails(&study, &disk.path.join("out"));
    assert!(err.contains("needs about"), "{err}");
    assert!(!err.contains(" 0 MB"), "{err}");
}

/// The up-front check must count every output, not only the CSV: on an 11 MiB disk the
/// grid's CSV fits (9 MB, estimated 9.6), its uncompressed map.h5 (12.6 MB) does not.
#[test]
fn the_up_front_check_counts_the_hdf5_map_too() {
    let Some(disk) = Tmpfs::mount("h5small", "size=11m") else {
        return;
    };
    let dir = temp_dir("h5small");
    let csv_only = write_file(
        &dir,
        "csv.toml",
        with_formats(&study_text("errors-grid"), "[\"csv\"]", 0),
    );
    // The CSV alone fits: the check lets it through.
    let out = disk.path.join("csv");
    map(&csv_only, &out).assert().success();
    std::fs::remove_dir_all(&out).unwrap();
    for (name, formats) in [("both", "[\"csv\", \"hdf5\"]"), ("h5", "[\"hdf5\"]")] {
        let study = write_file(
            &dir,
            &format!("{name}.toml"),
            with_formats(&study_text("errors-grid"), formats, 0),
        );
        let out = disk.path.join(name);
        let err = map_fails(&study, &out);
        assert!(
            err.contains("needs about"),
            "{name}: refused up front: {err}"
        );
        let needed_mb = number_after(&err, "needs about ");
        assert!(
            needed_mb >= 8,
            "{name}: {needed_mb} MB counts map.h5: {err}"
        );
        assert_eq!(
            file_names(&disk.path),
            Vec::<String>::new(),
            "{name}: nothing written: {err}"
        );
    }
}

/// A running `hexamap map`, killed (and waited for) if the test ends first, so that its
/// tmpfs can be unmounted.
struct Running {
    child: std::process::Child,
    stderr: PathBuf,
}

impl Running {
    fn start(study: &Path, out: &Path, stderr: PathBuf, extra: &[&str]) -> Running {
        let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hexamap"))
            .arg("map")
            .arg(study)
            .arg("--output")
            .arg(out)
            .args(["--quiet", "--no-plots"])
            .args(["--threads", "1"])
            .args(extra)
            .stderr(std::fs::File::create(&stderr).unwrap())
            .spawn()
            .unwrap();
        Running { child, stderr }
    }

    /// Waits for the end (a minute at most): exit status and stderr.
    fn finish(&mut self) -> (std::process::ExitStatus, String) {
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return (status, std::fs::read_to_string(&self.stderr).unwrap());
            }
            assert!(
                started.elapsed() < Duration::from_secs(60),
                "hexamap map did not end"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn has_ended(&mut self) -> bool {
        self.child.try_wait().unwrap().is_some()
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Polls (30 s at most) until `ready` holds; panics if the run ends first.
fn wait_until(run: &mut Running, what: &str, mut ready: impl FnMut() -> bool) {
    let started = Instant::now();
    while !ready() {
        assert!(
            !run.has_ended(),
            "the run ended before {what}: {}",
            std::fs::read_to_string(&run.stderr).unwrap_or_default()
        );
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no {what} after 30 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The chunk a checkpoint in `out` resumes from, if there is one.
fn checkpoint_chunk(out: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(out.join(hexamap::run::map::CHECKPOINT)).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    value["next_chunk"].as_u64()
}

/// Starts `study` on `disk` (one thread, a checkpoint after every window), fills the disk
/// once a few windows are checkpointed, and returns how the run ended.
fn fill_the_disk_during_a_run(
    disk: &Tmpfs,
    dir: &Path,
    study: &Path,
    out: &Path,
) -> (std::process::ExitStatus, String) {
    let mut run = Running::start(
        study,
        out,
        dir.join("stderr.txt"),
        &["--checkpoint-seconds", "0"],
    );
    wait_until(&mut run, "a checkpoint past chunk 4", || {
        checkpoint_chunk(out).is_some_and(|c| c >= 4)
    });
    disk.fill("filler");
    run.finish()
}

#[test]
fn a_disk_that_fills_during_the_run_gives_a_clear_error_and_resume_completes_the_map() {
    let Some(disk) = Tmpfs::mount("fills", "size=16m") else {
        return;
    };
    let dir = temp_dir("fills");
    let study = write_file(&dir, "reduced.toml", study_text("errors-slow-reduced"));
    let (want_csv, want_summary) = reference(&dir, &study);
    assert!(want_csv.len() < 8_000_000, "the map fits the disk twice");
    let out = disk.path.join("out");
    let (status, err) = fill_the_disk_during_a_run(&disk, &dir, &study, &out);
    assert!(
        !status.success(),
        "the run finished before the disk was full: make errors-slow-reduced.toml longer"
    );
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("No space left"), "{err}");
    assert!(
        err.contains(&format!("'{}/", out.display())),
        "the file: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // Nothing complete-looking: no file with a final name; the checkpoint is kept.
    for name in ["map.csv", "summary.json", "study.toml"] {
        assert!(!out.join(name).exists(), "{name} after: {err}");
    }
    let chunk = checkpoint_chunk(&out).expect("a checkpoint survives the full disk");
    assert!(chunk >= 4, "the checkpoint went back to chunk {chunk}");

    // Space freed: a plain run does not throw the stopped run away, --resume finishes it.
    std::fs::remove_file(disk.path.join("filler")).unwrap();
    let rerun = map_fails(&study, &out);
    assert!(rerun.contains("--resume"), "{rerun}");
    let mut resumed = Running::start(
        &study,
        &out,
        dir.join("resume.txt"),
        &["--resume", "--checkpoint-seconds", "0"],
    );
    let (status, err) = resumed.finish();
    assert!(status.success(), "{err}");
    assert!(
        std::fs::read(out.join("map.csv")).unwrap() == want_csv,
        "the resumed CSV differs from the uninterrupted one"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        want_summary
    );
    assert_eq!(file_names(&out), ["map.csv", "study.toml", "summary.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// With the default checkpoint interval (2 s) the disk may fill before the first
/// checkpoint: then at most that interval is lost, and the way on is said either way.
#[test]
fn a_disk_full_before_the_first_checkpoint_leaves_a_way_to_the_complete_map() {
    let Some(disk) = Tmpfs::mount("early", "size=16m") else {
        return;
    };
    let dir = temp_dir("early");
    let study = write_file(&dir, "reduced.toml", study_text("errors-slow-reduced"));
    let (want_csv, want_summary) = reference(&dir, &study);
    let out = disk.path.join("out");
    let partial = out.join(".map.csv.partial");
    let mut run = Running::start(&study, &out, dir.join("stderr.txt"), &[]);
    // The first rows on disk (the CSV buffer is flushed at 1 MiB), long before 2 s.
    wait_until(&mut run, "rows on disk", || {
        std::fs::metadata(&partial).is_ok_and(|m| m.len() > 0)
    });
    disk.fill("filler");
    let (status, err) = run.finish();
    assert!(
        !status.success(),
        "the run finished before the disk was full"
    );
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("No space left"), "{err}");
    assert!(!out.join("map.csv").exists(), "map.csv after: {err}");
    std::fs::remove_file(disk.path.join("filler")).unwrap();
    // From its first checkpoint (saved before any row), or afresh without one.
    map(&study, &out).arg("--resume").assert().success();
    assert!(
        std::fs::read(out.join("map.csv")).unwrap() == want_csv,
        "the CSV differs from the uninterrupted one"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        want_summary
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The figure in MB (or kB) right after `before` in `text`, in bytes (rounded as printed).
fn size_after(text: &str, before: &str) -> f64 {
    let start = text
        .find(before)
        .unwrap_or_else(|| panic!("no '{before}' in: {text}"))
        + before.len();
    let figure: String = text[start..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    let value: f64 = figure.parse().unwrap();
    let unit = &text[start + figure.len()..];
    if unit.starts_with(" MB") {
        value * 1e6
    } else {
        assert!(unit.starts_with(" kB"), "{text}");
        value * 1e3
    }
}

/// A run stopped by a full disk resumes on that very disk once the rest fits: the check
/// counts the files the resume replaces (all the CSV written after the checkpoint: here
/// only the first, before any row, exists), and the failure leaves no half-written
/// temporary file beside what the resume needs.
#[test]
fn resume_on_the_disk_that_filled_counts_the_files_it_replaces() {
    let Some(disk) = Tmpfs::mount("replaced", "size=16m") else {
        return;
    };
    let dir = temp_dir("replaced");
    let study = write_file(&dir, "reduced.toml", study_text("errors-slow-reduced"));
    let (want_csv, want_summary) = reference(&dir, &study);
    let out = disk.path.join("out");
    let partial = out.join(".map.csv.partial");
    let mut run = Running::start(
        &study,
        &out,
        dir.join("stderr.txt"),
        &["--checkpoint-seconds", "100000"],
    );
    // The header is on disk at the first checkpoint; rows come a 1 MiB buffer at a time.
    wait_until(&mut run, "a MiB of rows on disk", || {
        std::fs::metadata(&partial).is_ok_and(|m| m.len() >= 1 << 20)
    });
    let filler = disk.fill("filler");
    let (status, err) = run.finish();
    assert_eq!(status.code(), Some(2), "{err}");
    assert_eq!(checkpoint_chunk(&out), Some(0), "{err}");
    let names = file_names(&out);
    for name in &names {
        assert!(
            [
                ".hexamap-checkpoint.json",
                ".hexamap.lock",
                ".map.csv.partial",
                ".study.toml.partial"
            ]
            .contains(&name.as_str()),
            "{name} left after the failure: {names:?}"
        );
    }
    let replaced = std::fs::metadata(&partial).unwrap().len();
    assert!(replaced >= 1 << 20, "{replaced} bytes of CSV");
    // Free a little less than the estimate (with its 5 % margin) needs, but more than
    // that once the CSV past the checkpoint is counted.
    let refused = String::from_utf8(
        map(&study, &out)
            .arg("--resume")
            .assert()
            .code(2)
            .get_output()
            .stderr
            .clone(),
    )
    .unwrap();
    let needed = size_after(&refused, "needs about ");
    let free = (needed - 0.05e6) * 1.05 - 64e3;
    assert!(
        (needed + 0.05e6) * 1.05 < free + replaced as f64,
        "{refused}"
    );
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(&filler)
        .unwrap();
    let len = file.metadata().unwrap().len();
    file.set_len(len - (free as u64).saturating_sub(disk.available()))
        .unwrap();
    drop(file);
    assert!((disk.available() as f64) < (needed - 0.05e6) * 1.05);
    let mut resumed = Running::start(&study, &out, dir.join("resume.txt"), &["--resume"]);
    let (status, err) = resumed.finish();
    assert!(status.success(), "{err}");
    assert!(
        std::fs::read(out.join("map.csv")).unwrap() == want_csv,
        "the resumed CSV differs from the uninterrupted one"
    );
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        want_summary
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// What a disk-full message should also do: give its cause once, and say how to go on.
#[test]
fn a_disk_full_error_gives_its_cause_once_and_says_how_to_continue() {
    let Some(disk) = Tmpfs::mount("message", "size=16m") else {
        return;
    };
    let dir = temp_dir("message");
    let study = write_file(&dir, "reduced.toml", study_text("errors-slow-reduced"));
    let out = disk.path.join("out");
    let (status, err) = fill_the_disk_during_a_run(&disk, &dir, &study, &out);
    assert_eq!(status.code(), Some(2), "{err}");
    assert_eq!(err.matches("No space left").count(), 1, "{err}");
    assert!(err.contains("--resume"), "{err}");
}

#[test]
fn a_disk_that_fills_while_writing_hdf5_names_map_h5() {
    let Some(disk) = Tmpfs::mount("fills-h5", "size=16m") else {
        return;
    };
    let dir = temp_dir("fills-h5");
    let study = write_file(&dir, "h5.toml", study_text("errors-slow-hdf5"));
    let out = disk.path.join("out");
    // The HDF5 map is written as segments (`.map.h5.segment-*`) joined at the end.
    let written = |out: &Path| -> u64 {
        std::fs::read_dir(out).map_or(0, |entries| {
            entries
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with(".map.h5"))
                .filter_map(|e| e.metadata().ok())
                .map(|m| m.len())
                .sum()
        })
    };
    let mut run = Running::start(&study, &out, dir.join("stderr.txt"), &[]);
    wait_until(&mut run, "256 kB of map.h5", || written(&out) >= 256 * 1024);
    disk.fill("filler");
    let (status, err) = run.finish();
    assert!(
        !status.success(),
        "the run finished before the disk was full: make errors-slow-hdf5.toml longer"
    );
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("No space left"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.join("map.h5").exists(), "map.h5 after: {err}");
    assert!(
        !out.join("summary.json").exists(),
        "summary.json after: {err}"
    );
    assert!(err.contains("map.h5"), "names map.h5: {err}");
    assert!(!err.contains("map.csv"), "there is no CSV output: {err}");
    assert_eq!(err.matches("No space left").count(), 1, "{err}");
    // Space freed: --resume finishes the map, with the datasets of an uninterrupted run.
    std::fs::remove_file(disk.path.join("filler")).unwrap();
    map(&study, &out).arg("--resume").assert().success();
    let reference = dir.join("reference");
    map(&study, &reference).assert().success();
    same_datasets(&out.join("map.h5"), &reference.join("map.h5"));
}

#[test]
fn an_unwritable_output_folder_gives_a_clear_error_naming_it() {
    // Large enough that no study here is refused for space first.
    let Some(disk) = Tmpfs::mount("readonly", "ro,size=64m") else {
        return;
    };
    let dir = temp_dir("readonly");
    for (name, formats) in [
        ("csv", "[\"csv\"]"),
        ("both", "[\"csv\", \"hdf5\"]"),
        ("h5", "[\"hdf5\"]"),
    ] {
        let study = write_file(
            &dir,
            &format!("{name}.toml"),
            with_formats(&study_text("errors-grid"), formats, 1),
        );
        // The read-only root itself, and a folder to be created in it.
        for out in [disk.path.clone(), disk.path.join("out")] {
            let err = map_fails(&study, &out);
            assert!(
                err.contains(&format!("'{}", out.display())),
                "{name}: names {out:?}: {err}"
            );
            assert!(err.contains("Read-only file system"), "{name}: {err}");
            assert!(!err.contains("panicked"), "{name}: {err}");
            assert_eq!(
                file_names(&disk.path),
                Vec::<String>::new(),
                "{name}: {err}"
            );
        }
    }
}

/// tests/it/map.rs keeps an existing map.csv; this keeps map.h5 too (no root needed).
#[test]
fn an_existing_hdf5_map_is_kept_unless_forced() {
    let dir = temp_dir("force-h5");
    let study = write_file(
        &dir,
        "both.toml",
        with_formats(&study_text("errors-grid"), "[\"csv\", \"hdf5\"]", 1),
    );
    let out = dir.join("out");
    map(&study, &out).assert().success();
    let files = ["map.csv", "map.h5", "summary.json", "study.toml"];
    let before: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    let err = map_fails(&study, &out);
    assert!(err.contains("--force"), "{err}");
    for (file, bytes) in files.iter().zip(&before) {
        assert!(
            &std::fs::read(out.join(file)).unwrap() == bytes,
            "{file} changed"
        );
    }
    assert_eq!(
        file_names(&out),
        ["map.csv", "map.h5", "study.toml", "summary.json"]
    );
    map(&study, &out).arg("--force").assert().success();
    let _ = std::fs::remove_dir_all(&dir);
}
