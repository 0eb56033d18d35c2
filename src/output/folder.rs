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
    pub fn write_atomically(file: &Path, bytes: impl AsRef<[u8]>) -> Result<(), FolderError> {
        std::fs::write(Self::temporary(file), bytes).map_err(io_error(file))?;
        Self::put_in_place(file)
    }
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
}
