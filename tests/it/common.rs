//! Helpers shared by the integration tests.
#![allow(dead_code)]

use hexamap::kinematics::{Pose, solve_chains};
use hexamap::robot::{Chain, Robot, Vec3, WorkingMode};

/// A small seeded generator (SplitMix64), so every test run sees the same numbers.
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
        let path = std::env::temp_dir().join(format!("hexamap-tmpfs-{}-{tag}", std::process::id()));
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

/// A fresh, empty folder `hexamap-<suite>-<pid>-<tag>` in the system's temporary folder.
pub fn fresh_dir(suite: &str, tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hexamap-{suite}-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A path in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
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
