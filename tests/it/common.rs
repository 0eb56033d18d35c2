//! Helpers shared by the integration tests.
#![allow(dead_code)]

use hexamap::kinematics::{Pose, solve_chains};
use hexamap::robot::{Chain, Robot, Vec3, WorkingMode};

/// A small seeded generator (SplitMix64, Vigna's splitmix64.c), so every test run sees the
/// same numbers.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    pub fn unit_vector(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.uniform(-1., 1.),
                self.uniform(-1., 1.),
                self.uniform(-1., 1.),
            );
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

/// A random pose in a box around (0, 0, z_mid) (mm, degrees in the ranges given).
pub fn random_pose(rng: &mut Rng, xy_mm: f64, z_mm: (f64, f64), angle_deg: f64) -> Pose {
    Pose::from_mm_deg([
        rng.uniform(-xy_mm, xy_mm),
        rng.uniform(-xy_mm, xy_mm),
        rng.uniform(z_mm.0, z_mm.1),
        rng.uniform(-angle_deg, angle_deg),
        rng.uniform(-angle_deg, angle_deg),
        rng.uniform(-angle_deg, angle_deg),
    ])
}

/// `count` random poses that `robot` reaches in `mode`.
pub fn reachable_poses(robot: &Robot, mode: WorkingMode, count: usize, seed: u64) -> Vec<Pose> {
    let mut rng = Rng::new(seed);
    let mut poses = Vec::with_capacity(count);
    let mut tries = 0;
    while poses.len() < count {
        tries += 1;
        assert!(tries < 1000 * count, "too few reachable poses");
        let pose = random_pose(&mut rng, 150.0, (-550.0, -300.0), 20.0);
        if solve_chains(robot, &pose, mode).is_ok() {
            poses.push(pose);
        }
    }
    poses
}

/// The `paper` robot with every chain moved, turned and resized at random: an explicit
/// geometry with no symmetry left.
pub fn random_geometry(seed: u64) -> Robot {
    let mut rng = Rng::new(seed);
    let mut robot = hexamap::robot::presets::preset("paper").unwrap();
    robot.name = format!("random-{seed}");
    robot.chains = robot.chains.clone().map(|c| {
        let tilt = rng.unit_vector() * 0.15;
        let turn = nalgebra::Rotation3::new(tilt);
        let e = turn * c.e;
        let r = (turn * c.r - e * e.dot(&(turn * c.r))).normalize();
        let jitter = |rng: &mut Rng, mm: f64| {
            Vec3::new(
                rng.uniform(-mm, mm),
                rng.uniform(-mm, mm),
                rng.uniform(-mm, mm),
            ) * 1e-3
        };
        Chain::new(
            c.ps + jitter(&mut rng, 40.0),
            e,
            r,
            c.bp + jitter(&mut rng, 15.0),
            c.l * rng.uniform(0.9, 1.1),
            c.h * rng.uniform(0.92, 1.08),
        )
    });
    robot
}

/// A tmpfs mounted on a fresh directory for one test: a real small (or read-only) disk,
/// which stops root too. Unmounted and removed when dropped, also when the test fails.
pub struct Tmpfs {
    pub path: std::path::PathBuf,
}

impl Tmpfs {
    /// Mounts a tmpfs with `options` (`size=1m`, `ro,size=64m`, ...). Without root, or
    /// when `mount` fails, prints why the test is skipped and returns None.
    pub fn mount(tag: &str, options: &str) -> Option<Tmpfs> {
        let path = test_root().join(format!("tmpfs-{tag}"));
        if std::fs::create_dir_all(&path).is_err() {
            eprintln!("skipped: needs root to mount tmpfs (cannot create {path:?})");
            return None;
        }
        let mounted = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(&path)
            .output();
        match mounted {
            Ok(out) if out.status.success() => Some(Tmpfs { path }),
            other => {
                let why = match other {
                    Ok(out) => String::from_utf8_lossy(&out.stderr).trim().to_string(),
                    Err(e) => e.to_string(),
                };
                eprintln!("skipped: needs root to mount tmpfs (mount -o {options}: {why})");
                let _ = std::fs::remove_dir(&path);
                None
            }
        }
    }

    /// Bytes free on the tmpfs.
    pub fn available(&self) -> u64 {
        fs4::available_space(&self.path).unwrap()
    }

    /// Writes zeros to `name` on the tmpfs until the disk is full; returns the file.
    pub fn fill(&self, name: &str) -> std::path::PathBuf {
        use std::io::Write;
        let path = self.path.join(name);
        let mut file = std::fs::File::create(&path).unwrap();
        // Large blocks first, then single bytes for the last partly used page.
        for block in [1 << 16, 4096, 1] {
            let zeros = vec![0u8; block];
            loop {
                match file.write(&zeros) {
                    Ok(0) => break,
                    Ok(_) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::StorageFull => break,
                    Err(e) => panic!("filling {path:?}: {e}"),
                }
            }
        }
        path
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let unmounted = std::process::Command::new("umount")
            .arg(&self.path)
            .status()
            .is_ok_and(|s| s.success());
        if !unmounted {
            // Busy (a process still holds a file): detach it now, freed when released.
            let _ = std::process::Command::new("umount")
                .arg("-l")
                .arg(&self.path)
                .status();
        }
        let _ = std::fs::remove_dir(&self.path);
    }
}

/// The hexamap binary built for these tests.
pub fn hexamap() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("hexamap").unwrap()
}

/// The folder of this test process's files, `hexamap-tests-<pid>` in the system's
/// temporary folder. The first call removes the folders of test processes that are no
/// longer running (a failed run's files stay until the next run, to be looked at), and
/// this process's own folder goes when it exits, unless `HEXAMAP_KEEP_TEST_FILES` is set:
/// the memory test alone writes 1.6 GB, which piled up run after run.
pub fn test_root() -> std::path::PathBuf {
    static ROOT: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    ROOT.get_or_init(|| {
        let temp = std::env::temp_dir();
        let prefix = "hexamap-tests-";
        for entry in std::fs::read_dir(&temp).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let dead = name
                .strip_prefix(prefix)
                .and_then(|pid| pid.parse::<u32>().ok())
                .is_some_and(|pid| !std::path::Path::new(&format!("/proc/{pid}")).exists());
            if dead {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
        let root = temp.join(format!("{prefix}{}", std::process::id()));
        std::fs::create_dir_all(&root).unwrap();
        extern "C" fn remove_root() {
            if std::env::var_os("HEXAMAP_KEEP_TEST_FILES").is_none() {
                let root =
                    std::env::temp_dir().join(format!("hexamap-tests-{}", std::process::id()));
                let _ = std::fs::remove_dir_all(root);
            }
        }
        // SAFETY: registers a function without arguments to run at the process's exit.
        unsafe { libc::atexit(remove_root) };
        root
    })
    .clone()
}

/// A fresh, empty folder `<suite>-<tag>` in [`test_root`].
///
/// The tests of every module run in parallel in one process: a folder is handed out once
/// per process, so two tests that would write the same folder fail here instead of
/// racing each other.
pub fn fresh_dir(suite: &str, tag: &str) -> std::path::PathBuf {
    static GIVEN: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    let dir = test_root().join(format!("{suite}-{tag}"));
    {
        let mut given = GIVEN.lock().unwrap_or_else(|e| e.into_inner());
        assert!(
            !given.contains(&dir),
            "{dir:?} is handed out twice in this process"
        );
        given.push(dir.clone());
    }
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write_file(dir: &std::path::Path, name: &str, text: impl AsRef<[u8]>) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The names in a folder, sorted.
pub fn file_names(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A path in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A path in `tests/data`.
pub fn data(path: &str) -> std::path::PathBuf {
    repo("tests/data").join(path)
}

/// The text of the study file `tests/data/studies/<name>.toml`.
pub fn study_text(name: &str) -> String {
    let path = data(&format!("studies/{name}.toml"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The study `tests/data/studies/<name>.toml` with every `{key}` of `values` replaced by
/// its value; each placeholder must be in the file.
pub fn study_template(name: &str, values: &[(&str, &str)]) -> String {
    let mut text = study_text(name);
    for (key, value) in values {
        let placeholder = format!("{{{key}}}");
        assert!(
            text.contains(&placeholder),
            "{name}.toml has no {placeholder}"
        );
        text = text.replace(&placeholder, value);
    }
    text
}

/// The files of the bad corpus in `dir` whose names `keep` accepts, sorted, each with
/// the message its `.expected` file names (trimmed; a test that needs one checks that it
/// is not empty).
pub fn bad_files(
    dir: &std::path::Path,
    keep: impl Fn(&str) -> bool,
) -> Vec<(std::path::PathBuf, String)> {
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("readable entry").path())
        .filter(|p| keep(&p.file_name().unwrap().to_string_lossy()))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let expected = std::fs::read_to_string(path.with_extension("expected"))
                .unwrap_or_else(|_| panic!("{} has no .expected file", path.display()));
            let expected = expected.trim().to_string();
            // An empty expectation matches any message, even a parse error of the file.
            assert!(!expected.is_empty(), "{}: empty .expected", path.display());
            (path, expected)
        })
        .collect()
}

/// Runs `hexamap <command>` on every `.toml` of the bad corpus `dir` (at least `least` of
/// them): each must exit with 2, name the file, say what its `.expected` says, and write
/// nothing.
pub fn bad_studies_fail(command: &str, dir: &std::path::Path, least: usize) {
    let mut seen = 0;
    for (path, expected) in bad_files(dir, |name| name.ends_with(".toml")) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let out = fresh_dir(command, &format!("bad-{name}"));
        let stderr = study_command(command, &path, &out.join("o"))
            .assert()
            .code(2)
            .get_output()
            .stderr
            .clone();
        let stderr = String::from_utf8(stderr).unwrap();
        assert!(
            stderr.contains(&expected),
            "{name}: expected '{expected}' in:\n{stderr}"
        );
        assert!(stderr.contains(&name), "{name}: the message names the file");
        assert!(!out.join("o").exists(), "{name}: nothing written");
        seen += 1;
    }
    assert!(
        seen >= least,
        "only {seen} bad studies in {}",
        dir.display()
    );
}

/// `hexamap <command> <study> --output <out> --quiet`, to which a test adds arguments.
pub fn study_command(
    command: &str,
    study: &std::path::Path,
    out: &std::path::Path,
) -> assert_cmd::Command {
    let mut cmd = hexamap();
    cmd.arg(command)
        .arg(study)
        .arg("--output")
        .arg(out)
        .arg("--quiet");
    cmd
}

/// What `hexamap args...` prints on stdout when it succeeds.
pub fn stdout_of(args: &[&str]) -> String {
    let out = hexamap()
        .args(args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    String::from_utf8(out).unwrap()
}

/// What `hexamap args...` prints on stdout when it succeeds, parsed as JSON.
pub fn json_of(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout_of(args)).unwrap()
}

/// Every row of a CSV as (column name -> cell), read by the csv crate.
pub fn read_csv(path: &std::path::Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            header
                .iter()
                .cloned()
                .zip(r.iter().map(String::from))
                .collect()
        })
        .collect()
}

/// The largest absolute value (0 for none).
pub fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// A PNG file's (width, height), decoded by the png crate.
pub fn png_size(path: &std::path::Path) -> (u32, u32) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder.read_info().expect("a valid PNG header");
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).expect("valid PNG data");
    (info.width, info.height)
}

/// An SVG file's root element as Python's XML parser reads it.
pub struct SvgRoot {
    /// The root's tag with its namespace, `{http://www.w3.org/2000/svg}svg`.
    pub tag: String,
    pub width: u32,
    pub height: u32,
    /// Elements in the whole tree, the root included.
    pub elements: usize,
}

/// Parses an SVG file with Python's XML parser (an independent reader).
pub fn svg_root(path: &std::path::Path) -> SvgRoot {
    let v = python_json(
        "import json, sys, xml.etree.ElementTree as ET\n\
         r = ET.parse(sys.argv[1]).getroot()\n\
         print(json.dumps([r.tag, r.get('width'), r.get('height'), len(list(r.iter()))]))",
        &[path],
    );
    let size = |k: usize| -> u32 {
        v[k].as_str()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{}: {v}", path.display()))
    };
    SvgRoot {
        tag: v[0].as_str().unwrap().to_string(),
        width: size(1),
        height: size(2),
        elements: v[3].as_u64().unwrap() as usize,
    }
}

/// Runs a Python script with `args` (scripts/setup.sh installs h5py and numpy), asserts it
/// succeeded and returns what it printed, parsed as JSON.
///
/// The readers run without HDF5's file locks: libhdf5 opens files without O_CLOEXEC, so
/// a reader started by a parallel test while a map was open inherits its descriptor and
/// its lock, and would make a reader of that (since closed) map fail to open it.
pub fn python_json<A: AsRef<std::ffi::OsStr>>(script: &str, args: &[A]) -> serde_json::Value {
    let out = std::process::Command::new("python3")
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("python3 runs (scripts/setup.sh installs h5py and numpy)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "python printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// Compares every dataset of two HDF5 maps with h5py (NaN equal to NaN, strings exactly)
/// and prints the names that differ, the datasets of each and their shapes.
const SAME_DATASETS: &str = r#"
import h5py, json, sys
import numpy as np
a = h5py.File(sys.argv[1], "r", locking=False)
b = h5py.File(sys.argv[2], "r", locking=False)
differ = []
for name in sorted(set(a) | set(b)):
    if name not in a or name not in b:
        differ.append(name)
        continue
    x, y = a[name][()], b[name][()]
    if x.dtype.kind == "f":
        same = x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
    else:
        same = x.shape == y.shape and np.array_equal(x, y)
    if not same or a[name].chunks != b[name].chunks or a[name].compression != b[name].compression:
        differ.append(name)
print(json.dumps({"datasets": len(a), "differ": differ, "rows": int(a["x_mm"].shape[0]),
    "reachable_count": [int(a.attrs["reachable_count"]), int(b.attrs["reachable_count"])]}))
"#;

/// Asserts that two HDF5 maps hold every column, the same datasets (values, chunks,
/// compression) and the same reachable count, read by h5py.
pub fn same_datasets(a: &std::path::Path, b: &std::path::Path) {
    let v = python_json(SAME_DATASETS, &[a, b]);
    assert_eq!(
        v["datasets"].as_u64().unwrap() as usize,
        hexamap::output::columns().len(),
        "{v}"
    );
    assert_eq!(v["differ"], serde_json::json!([]), "datasets differ: {v}");
    assert_eq!(v["reachable_count"][0], v["reachable_count"][1], "{v}");
}

/// What a child run of hexamap ended with.
pub struct Ended {
    pub status: std::process::ExitStatus,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `hexamap args...` as a child and waits for it to exit, polling `try_wait`; panics
/// (after killing it) if it has not exited after `deadline_seconds`, a generous bound for
/// a run that should end at once: a hang fails the test instead of stalling the suite.
/// Its output goes to files in `dir`, so that a full pipe cannot stop it.
pub fn run_with_deadline<A: AsRef<std::ffi::OsStr>>(
    dir: &std::path::Path,
    args: &[A],
    deadline_seconds: u64,
) -> Ended {
    struct Killed(std::process::Child);
    impl Drop for Killed {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let (out, err) = (dir.join("child.stdout"), dir.join("child.stderr"));
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hexamap"))
        .args(args)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .unwrap();
    let mut child = Killed(child);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(deadline_seconds);
    let status = loop {
        if let Some(status) = child.0.try_wait().unwrap() {
            break status;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "hexamap {:?} has not exited after {deadline_seconds} s",
            args.iter().map(|a| a.as_ref()).collect::<Vec<_>>()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Ended {
        status,
        stdout: std::fs::read_to_string(&out).unwrap(),
        stderr: std::fs::read_to_string(&err).unwrap(),
    }
}

/// The batch kernels' paths this CPU has (see `hexamap::linalg::dispatch`), fastest first;
/// says on stderr which ones a test cannot compare here.
pub fn simd_paths() -> Vec<hexamap::linalg::dispatch::Simd> {
    use hexamap::linalg::dispatch::Simd;
    for simd in Simd::ALL.iter().filter(|s| !s.is_supported()) {
        eprintln!(
            "this CPU lacks {}: the {} path is not compared",
            simd.needs(),
            simd.name()
        );
    }
    Simd::ALL.into_iter().filter(|s| s.is_supported()).collect()
}
