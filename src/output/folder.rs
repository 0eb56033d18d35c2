//! The folder a job writes its outputs into, and the three rules every job follows there:
//! an existing output is kept unless the caller forces overwriting; a file is written under
//! a temporary name and renamed when whole, so a file with its final name is always
//! complete; and a long job may hold the folder's lock, so a second job into the same
//! folder is refused instead of writing over the first one's files.

use std::path::{Path, PathBuf};

/// The file a run holds locked while it writes its folder; removed when the run ends well.
pub const LOCK: &str = ".hexamap.lock";

/// Why a folder cannot be written, naming the path.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error(
        "output '{path}' already exists: pass --force to overwrite it, or choose another folder with --output"
    )]
    Exists { path: PathBuf },
    #[error(
        "another hexamap run is writing '{folder}' (it holds {LOCK}): wait for it to end or stop it, or choose another folder with --output"
    )]
    Busy { folder: PathBuf },
    #[error("cannot write '{path}': {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
}

/// A job that writes an output folder. Each knows the names of the files it writes there
/// (its outputs, pictures and report, their temporary names, its checkpoint and
/// segments), so that a forced run removes what an earlier run of the same job wrote,
/// and nothing else: a user's notes stay, and so do another job's files (a map and an
/// atlas of one study share its folder).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Job {
    Map,
    Atlas,
    Dynamics,
    Design,
}

/// The coordinates a picture's axes are named by (`cond-x-z.png`).
const PICTURE_AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The metrics of a map's default pictures, `<metric>-<axis>-<axis>.png`
/// (`plot::defaults` draws them; a test there checks it draws no other).
pub const MAP_PICTURE_METRICS: [&str; 14] = [
    "cond",
    "det_jx_n",
    "fe_min",
    "in_band",
    "in_band_t",
    "in_band_r",
    "tau_hold_max_nm",
    "tau_accel_max_nm",
    "reachable_fraction",
    "in_band_fraction",
    "in_band_t_fraction",
    "in_band_r_fraction",
    "tau_hold_max_max_nm",
    "tau_accel_max_max_nm",
];

/// The map's checkpoint, its HDF5 segments (`<prefix><first chunk>`) and a shard's record.
const MAP_CHECKPOINT: &str = ".hexamap-checkpoint.json";
const MAP_SEGMENT_PREFIX: &str = ".map.h5.segment-";
const MAP_SHARD_RECORD: &str = "shard.json";

/// The design run's checkpoint (`run::design::CHECKPOINT`).
const DESIGN_CHECKPOINT: &str = ".hexamap-design-checkpoint.json";

/// The probe file a run writes to see that its folder can be written.
const WRITE_TEST_PREFIX: &str = ".hexamap-write-test-";

/// Whether `name` is `<prefix><axis>-<axis><suffix>`.
fn is_picture(name: &str, prefix: &str, suffix: &str) -> bool {
    let Some(axes) = name
        .strip_prefix(prefix)
        .and_then(|rest| rest.strip_suffix(suffix))
    else {
        return false;
    };
    axes.split_once('-')
        .is_some_and(|(a, b)| PICTURE_AXES.contains(&a) && PICTURE_AXES.contains(&b) && a != b)
}

/// `name` without its temporary wrapping (`.map.csv.partial` is `map.csv`'s), if it has one.
fn final_name_of(name: &str) -> Option<&str> {
    name.strip_prefix('.')?.strip_suffix(".partial")
}

impl Job {
    /// Whether `name`, a file name in an output folder, is one this job writes: an output,
    /// a picture, the report, or the temporary files of a run (the lock aside: a run
    /// holds it while it writes).
    pub fn writes(self, name: &str) -> bool {
        if name.starts_with(WRITE_TEST_PREFIX) {
            return true;
        }
        let name = final_name_of(name).unwrap_or(name);
        match self {
            Job::Map => {
                matches!(
                    name,
                    "map.csv"
                        | "map.h5"
                        | "summary.json"
                        | "study.toml"
                        | "report.html"
                        | MAP_SHARD_RECORD
                        | MAP_CHECKPOINT
                ) || name.starts_with(MAP_SEGMENT_PREFIX)
                    || name
                        .strip_prefix("map-")
                        .and_then(|rest| rest.strip_suffix(".csv"))
                        .is_some_and(|n| n.len() >= 3 && n.bytes().all(|b| b.is_ascii_digit()))
                    || MAP_PICTURE_METRICS
                        .iter()
                        .any(|m| is_picture(name, &format!("{m}-"), ".png"))
                    || [
                        "fig3-robot.png",
                        "fig3-robot.svg",
                        "fig3-semi-axes.png",
                        "fig3-semi-axes.svg",
                    ]
                    .contains(&name)
            }
            Job::Atlas => {
                matches!(
                    name,
                    "atlas.csv"
                        | "atlas-band.csv"
                        | "atlas-summary.json"
                        | "atlas.h5"
                        | "atlas-report.html"
                ) || is_picture(name, "atlas-", ".png")
            }
            Job::Design => {
                matches!(
                    name,
                    "designs.csv"
                        | "designs.h5"
                        | "pareto.csv"
                        | "best.toml"
                        | "best-task.toml"
                        | "best-workspace.toml"
                        | "best-workspace-poses.csv"
                        | "design-summary.json"
                        | "design-study.toml"
                        | "design-report.html"
                        | DESIGN_CHECKPOINT
                ) || name
                    .strip_prefix("pareto-")
                    .and_then(|rest| rest.strip_suffix(".toml"))
                    .is_some_and(|n| n.len() >= 3 && n.bytes().all(|b| b.is_ascii_digit()))
                    || (name.starts_with("design-")
                        && (name.ends_with(".png") || name.ends_with(".svg")))
            }
            Job::Dynamics => matches!(
                name,
                "dynamics.csv"
                    | "dynamics.h5"
                    | "dynamics-summary.json"
                    | "dynamics-report.html"
                    | "dynamics-torques.png"
                    | "dynamics-torques.svg"
                    | "dynamics-forces.png"
                    | "dynamics-forces.svg"
            ),
        }
    }

    /// Whether `name` is one of the temporary files of this job's runs (a `.….partial`,
    /// a checkpoint, a segment): nothing a finished run leaves.
    pub fn is_temporary(self, name: &str) -> bool {
        name.starts_with('.') && self.writes(name)
    }
}

/// An output folder, and its lock once taken.
#[derive(Debug)]
pub struct OutputFolder {
    path: PathBuf,
    /// Held open for as long as the job writes: the kernel's lock (flock) ends with the
    /// file, so a killed job leaves none behind.
    lock: Option<std::fs::File>,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> FolderError + '_ {
    move |cause| FolderError::Io {
        path: path.to_path_buf(),
        cause,
    }
}

impl OutputFolder {
    /// The folder at `path`, neither created nor locked yet.
    pub fn new(path: impl Into<PathBuf>) -> OutputFolder {
        OutputFolder {
            path: path.into(),
            lock: None,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Refuses to write over the first of `outputs` that exists, unless `force`.
    pub fn refuse_existing(outputs: &[PathBuf], force: bool) -> Result<(), FolderError> {
        match outputs.iter().find(|p| p.exists()) {
            Some(existing) if !force => Err(FolderError::Exists {
                path: existing.clone(),
            }),
            _ => Ok(()),
        }
    }

    /// Creates the folder (and its parents) if needed.
    pub fn create(&self) -> Result<(), FolderError> {
        std::fs::create_dir_all(&self.path).map_err(io_error(&self.path))
    }

    /// Takes the folder's lock if the folder exists and the lock is not held yet; a
    /// folder that does not exist yet is left unlocked (lock it once created).
    pub fn lock(&mut self) -> Result<(), FolderError> {
        if self.lock.is_some() || !self.path.is_dir() {
            return Ok(());
        }
        let path = self.path.join(LOCK);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io_error(&path))?;
        match file.try_lock() {
            Ok(()) => {
                self.lock = Some(file);
                Ok(())
            }
            Err(std::fs::TryLockError::WouldBlock) => Err(FolderError::Busy {
                folder: self.path.clone(),
            }),
            Err(std::fs::TryLockError::Error(cause)) => Err(FolderError::Io { path, cause }),
        }
    }

    pub fn is_locked(&self) -> bool {
        self.lock.is_some()
    }

    /// Removes the lock file, for a job that ended well or never started; the lock itself
    /// is held until this value is dropped.
    pub fn remove_lock_file(&self) {
        let _ = std::fs::remove_file(self.path.join(LOCK));
    }

    /// The temporary name `file` is written under until it is whole.
    pub fn temporary(file: &Path) -> PathBuf {
        crate::output::partial(file)
    }

    /// Gives `file`, written under its [`OutputFolder::temporary`] name, its final name.
    pub fn put_in_place(file: &Path) -> Result<(), FolderError> {
        std::fs::rename(Self::temporary(file), file).map_err(io_error(file))
    }

    /// Writes `bytes` to `file` under its temporary name, then gives it its final name.
    /// A failure (a full disk) removes the temporary file: none is left half written.
    pub fn write_atomically(file: &Path, bytes: impl AsRef<[u8]>) -> Result<(), FolderError> {
        let temporary = Self::temporary(file);
        let written = std::fs::write(&temporary, bytes)
            .map_err(io_error(file))
            .and_then(|()| Self::put_in_place(file));
        if written.is_err() {
            let _ = std::fs::remove_file(&temporary);
        }
        written
    }

    /// The files in this folder that `job` writes (its outputs, pictures, report and
    /// temporary files, the lock aside), sorted; none when the folder does not exist.
    pub fn files_of(&self, job: Job) -> Vec<PathBuf> {
        let Ok(entries) = std::fs::read_dir(&self.path) else {
            return Vec::new();
        };
        let mut files: Vec<PathBuf> = entries
            .flatten()
            .filter(|entry| entry.file_type().is_ok_and(|t| t.is_file()))
            .filter(|entry| {
                let name = entry.file_name().to_string_lossy().into_owned();
                name != LOCK && job.writes(&name)
            })
            .map(|entry| entry.path())
            .collect();
        files.sort();
        files
    }

    /// What a new run of `job` removes before it writes: every file an earlier run of it
    /// left ([`OutputFolder::files_of`]) when `force`, else only the temporary ones of a
    /// run that was stopped or failed. Nothing it did not write is among them.
    pub fn replaced_by(&self, job: Job, force: bool) -> Vec<PathBuf> {
        self.files_of(job)
            .into_iter()
            .filter(|file| {
                force
                    || file
                        .file_name()
                        .is_some_and(|n| job.is_temporary(&n.to_string_lossy()))
            })
            .collect()
    }

    /// Removes `files` (those already gone are fine).
    pub fn remove_files(files: &[PathBuf]) -> Result<(), FolderError> {
        for file in files {
            match std::fs::remove_file(file) {
                Err(cause) if cause.kind() != std::io::ErrorKind::NotFound => {
                    return Err(FolderError::Io {
                        path: file.clone(),
                        cause,
                    });
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// The bytes `files` hold (0 for a file that is gone).
pub fn bytes_in(files: &[PathBuf]) -> u64 {
    files
        .iter()
        .filter_map(|f| std::fs::metadata(f).ok())
        .map(|m| m.len())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder of this test's own.
    fn scratch(name: &str) -> PathBuf {
        let path =
            std::env::temp_dir().join(format!("hexamap-folder-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        path
    }

    #[test]
    fn a_second_lock_on_the_same_folder_is_refused() {
        let path = scratch("lock");
        let mut first = OutputFolder::new(&path);
        first.lock().unwrap();
        assert!(first.is_locked());
        // Locking again is a no-op for the holder.
        first.lock().unwrap();
        let mut second = OutputFolder::new(&path);
        let refused = second.lock().unwrap_err();
        assert!(matches!(&refused, FolderError::Busy { folder } if *folder == path));
        assert!(
            refused
                .to_string()
                .contains("another hexamap run is writing")
        );
        assert!(!second.is_locked());
        // Once the first is gone, the folder can be locked again.
        first.remove_lock_file();
        drop(first);
        second.lock().unwrap();
        assert!(second.is_locked());
        std::fs::remove_dir_all(&path).unwrap();
    }

    #[test]
    fn a_folder_that_does_not_exist_is_locked_once_created() {
        let path = scratch("later").join("inner");
        let mut folder = OutputFolder::new(&path);
        folder.lock().unwrap();
        assert!(!folder.is_locked() && !path.exists());
        folder.create().unwrap();
        folder.lock().unwrap();
        assert!(folder.is_locked() && path.join(LOCK).exists());
        std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    }

    #[test]
    fn an_existing_output_is_refused_without_force_and_replaced_with_it() {
        let path = scratch("exists");
        let outputs = [path.join("a.csv"), path.join("b.json")];
        OutputFolder::refuse_existing(&outputs, false).unwrap();
        std::fs::write(&outputs[1], "old").unwrap();
        let refused = OutputFolder::refuse_existing(&outputs, false).unwrap_err();
        assert!(matches!(&refused, FolderError::Exists { path } if *path == outputs[1]));
        assert!(refused.to_string().starts_with(&format!(
            "output '{}' already exists: pass --force",
            outputs[1].display()
        )));
        OutputFolder::refuse_existing(&outputs, true).unwrap();
        OutputFolder::write_atomically(&outputs[1], "new").unwrap();
        assert_eq!(std::fs::read_to_string(&outputs[1]).unwrap(), "new");
        std::fs::remove_dir_all(&path).unwrap();
    }

    #[test]
    fn a_temporary_file_gets_its_final_name_only_when_put_in_place() {
        let path = scratch("temp");
        let file = path.join("map.h5");
        let temporary = OutputFolder::temporary(&file);
        assert_eq!(temporary, path.join(".map.h5.partial"));
        std::fs::write(&temporary, "whole").unwrap();
        assert!(!file.exists());
        OutputFolder::put_in_place(&file).unwrap();
        assert!(!temporary.exists());
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "whole");
        // Nothing to put in place: the error names the final file.
        let missing = path.join("atlas.csv");
        let error = OutputFolder::put_in_place(&missing).unwrap_err();
        assert!(matches!(&error, FolderError::Io { path, .. } if *path == missing));
        std::fs::remove_dir_all(&path).unwrap();
    }
    #[test]
    fn each_job_knows_the_names_it_writes_and_no_other() {
        for name in [
            "map.csv",
            "map-001.csv",
            "map-1234.csv",
            ".map-002.csv.partial",
            "map.h5",
            ".map.h5.partial",
            ".map.h5.segment-000000000042",
            "summary.json",
            "study.toml",
            ".study.toml.partial",
            "report.html",
            "shard.json",
            ".hexamap-checkpoint.json",
            "..hexamap-checkpoint.json.partial",
            "cond-x-z.png",
            "in_band_fraction-x-y.png",
            "det_jx_n-roll-pitch.png",
            "fig3-robot.png",
            "fig3-semi-axes.svg",
            ".hexamap-write-test-123",
        ] {
            assert!(Job::Map.writes(name), "{name}");
            assert!(
                !Job::Atlas.writes(name) || name.starts_with(".hexamap-write"),
                "{name}"
            );
        }
        for name in [
            "atlas.csv",
            "atlas-band.csv",
            ".atlas-band.csv.partial",
            "atlas-summary.json",
            "atlas.h5",
            "atlas-report.html",
            "atlas-x-z.png",
        ] {
            assert!(Job::Atlas.writes(name) && !Job::Map.writes(name), "{name}");
        }
        for name in [
            "dynamics.csv",
            "dynamics.h5",
            "dynamics-summary.json",
            "dynamics-report.html",
            "dynamics-torques.png",
            "dynamics-forces.svg",
        ] {
            assert!(
                Job::Dynamics.writes(name) && !Job::Map.writes(name),
                "{name}"
            );
        }
        // What no job writes.
        for name in [
            "notes.txt",
            "map.csv.bak",
            "map-1.csv",
            "map-00a.csv",
            "my-map.csv",
            "cond-x-x.png",
            "cond-x-w.png",
            "cond.png",
            "atlas-x-z.svg",
            ".notes.partial",
            LOCK,
        ] {
            for job in [Job::Map, Job::Atlas, Job::Dynamics] {
                assert!(!job.writes(name), "{job:?} {name}");
            }
        }
        assert!(Job::Map.is_temporary(".map.csv.partial") && !Job::Map.is_temporary("map.csv"));
    }

    #[test]
    fn an_earlier_run_is_removed_file_by_file_and_nothing_else() {
        let path = scratch("earlier");
        let names = [
            "map-001.csv",
            "map-002.csv",
            "map.h5",
            "summary.json",
            "cond-x-z.png",
            ".hexamap-checkpoint.json",
            "atlas.csv",
            "notes.txt",
            LOCK,
        ];
        for name in names {
            std::fs::write(path.join(name), "old").unwrap();
        }
        std::fs::create_dir(path.join("shard-1-of-2")).unwrap();
        let folder = OutputFolder::new(&path);
        assert_eq!(folder.files_of(Job::Map).len(), 6);
        assert_eq!(bytes_in(&folder.files_of(Job::Map)), 18);
        // Not forced: only the temporary files of a stopped run.
        assert_eq!(
            folder.replaced_by(Job::Map, false),
            [path.join(".hexamap-checkpoint.json")]
        );
        OutputFolder::remove_files(&folder.replaced_by(Job::Map, true)).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&path)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, [LOCK, "atlas.csv", "notes.txt", "shard-1-of-2"]);
        // A folder that does not exist holds nothing to remove.
        let absent = OutputFolder::new(path.join("absent"));
        assert!(absent.replaced_by(Job::Map, true).is_empty());
        std::fs::remove_dir_all(&path).unwrap();
    }

    #[test]
    fn a_failed_atomic_write_leaves_no_temporary_file() {
        let path = scratch("failed-write");
        // The final name is a folder that is not empty: the rename fails.
        let file = path.join("summary.json");
        std::fs::create_dir_all(file.join("inside")).unwrap();
        let error = OutputFolder::write_atomically(&file, "new").unwrap_err();
        assert!(matches!(&error, FolderError::Io { path, .. } if *path == file));
        assert!(!OutputFolder::temporary(&file).exists());
        std::fs::remove_dir_all(&path).unwrap();
    }
}
