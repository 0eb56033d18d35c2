//! Why a map could not be written: every failure of a map run or a merge, each naming the
//! path or folder and what to do about it.

use crate::output::folder::FolderError;
use crate::run::map::estimate::{SpaceError, size};
use std::path::{Path, PathBuf};

/// Why a map could not be written.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// An existing output, or a folder another run holds.
    #[error(transparent)]
    Folder(FolderError),
    #[error("cannot write '{path}': {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// A failure after the run had started: what was finished is kept.
    #[error(
        "{error}\nwhat was finished is kept in '{folder}': fix that (free some space, or make the folder writable), then continue with --resume"
    )]
    Resumable {
        folder: PathBuf,
        error: Box<MapError>,
    },
    #[error(
        "'{folder}' holds a stopped run: continue it with --resume, or start over with --force"
    )]
    Stopped { folder: PathBuf },
    #[error("nothing to resume in '{folder}' (no checkpoint): run without --resume")]
    NoCheckpoint { folder: PathBuf },
    #[error("checkpoint '{path}' cannot be read ({message}): start over with --force")]
    BadCheckpoint { path: PathBuf, message: String },
    #[error(
        "the {what} changed since the run in '{folder}' was stopped: resuming would mix two studies; undo the change, or start over with --force"
    )]
    Changed { folder: PathBuf, what: String },
    #[error("the map needs about {} but '{}' has {} free{}: free some space, write elsewhere with --output, or shrink the study", size(*needed), folder.display(), size(*available), replaced_text(*replaced))]
    DiskFull {
        folder: PathBuf,
        needed: u64,
        available: u64,
        /// Bytes of earlier files the run would replace, counted as free.
        replaced: u64,
    },
    #[error(transparent)]
    Hdf5(#[from] crate::output::hdf5::Hdf5MapError),
    #[error("could not start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    #[error("cannot merge '{folder}': {message}")]
    Merge { folder: PathBuf, message: String },
}

impl From<FolderError> for MapError {
    fn from(error: FolderError) -> MapError {
        match error {
            FolderError::Io { path, cause } => MapError::Io { path, cause },
            refusal => MapError::Folder(refusal),
        }
    }
}

impl MapError {
    /// A failure after the run in `folder` had started, which `--resume` continues.
    pub(super) fn resumable(folder: &Path) -> impl FnOnce(MapError) -> MapError + '_ {
        move |error| MapError::Resumable {
            folder: folder.to_path_buf(),
            error: Box::new(error),
        }
    }

    /// A run into `folder` that would not fit, or whose folder cannot be written.
    pub(super) fn no_space(folder: &Path) -> impl FnOnce(SpaceError) -> MapError + '_ {
        move |error| match error {
            SpaceError::Io { path, cause } => MapError::Io { path, cause },
            SpaceError::Full {
                needed,
                available,
                replaced,
            } => MapError::DiskFull {
                folder: folder.to_path_buf(),
                needed,
                available,
                replaced,
            },
        }
    }
}

/// ", and 2.1 MB in files the run replaces" when it replaces some.
fn replaced_text(replaced: u64) -> String {
    if replaced == 0 {
        String::new()
    } else {
        format!(" and {} in files the run replaces", size(replaced))
    }
}

/// An I/O failure at `path`.
pub(super) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> MapError + '_ {
    move |cause| MapError::Io {
        path: path.to_path_buf(),
        cause,
    }
}
