//! Resident memory of `hexamap map` stays under 200 MB (issue 3) on a sweep many times
//! longer than the chunks in flight, with every writer on. Its own test binary, so the
//! peak resident memory of this process's children (getrusage) is that of these runs.

#[path = "it/common.rs"]
mod common;
use common::hexamap;

/// The largest resident set of any child process waited for so far, in MB.
fn children_peak_mb() -> f64 {
    // SAFETY: getrusage writes into the struct it is given and reads nothing else.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage), 0);
        usage
    };
    usage.ru_maxrss as f64 / 1024.0 // kB on Linux
}

fn study(steps: u32) -> String {
    common::study_template("memory-grid", &[("steps", steps.to_string().as_str())])
}

#[test]
fn resident_memory_stays_bounded_on_a_long_sweep() {
    let dir = common::fresh_dir("memory", "peak");
    // 345,600 poses: 85 chunks, ten times the chunks in flight with two threads; every
    // writer on. Once with one HDF5 file written through (no checkpoint falls in the run),
    // once with a checkpoint after every chunk (85 HDF5 segments joined at the end).
    let path = dir.join("grid.toml");
    std::fs::write(&path, study(96)).unwrap();
    for (checkpoint, tag) in [("30", "one-file"), ("0", "segments")] {
        hexamap()
            .arg("map")
            .arg(&path)
            .arg("--output")
            .arg(dir.join(tag))
            .args(["--threads", "2", "--quiet", "--no-plots"])
            .args(["--checkpoint-seconds", checkpoint])
            .assert()
            .success();
        let peak = children_peak_mb();
        assert!(peak < 200.0, "{tag}: peak resident memory {peak:.1} MB");
    }
}
