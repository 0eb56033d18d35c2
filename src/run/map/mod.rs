//! `hexamap map`: a study's sweep written to its output folder, and `hexamap merge`:
//! the parts of a sharded sweep joined into the folder one run would have written.
//!
//! Files are written under temporary names and renamed when complete, so a file with its
//! final name is always whole; an existing output is kept unless the caller forces
//! overwriting. A run checkpoints every few seconds: the CSV is flushed and its length
//! noted, and the HDF5 file written since the last checkpoint is closed as a *segment*
//! (a closed HDF5 file survives a crash; an open one may not). A complete run with one
//! segment renames it; with several, their chunks are copied as stored into one file.
//! Shards (`--shard i/N`) are runs over a contiguous range of chunks, written into
//! `shard-i-of-N/` with the state their merge needs.
//!
//! This file is the run itself, from the folder's lock to the finished outputs; the job
//! and its errors are in `job.rs` and `error.rs`, the rest in one file a step.

mod checkpoint;
mod error;
mod estimate;
mod job;
mod merge;
mod outputs;
mod segments;
mod shard;

pub use crate::output::folder::LOCK;
pub use crate::run::map::checkpoint::CHECKPOINT;
pub use crate::run::map::error::MapError;
pub(crate) use crate::run::map::estimate::sample_block;
pub use crate::run::map::estimate::{Estimate, WORK_PARTS, duration, fits, free_space, size};
pub use crate::run::map::job::{
    CHECKPOINT_SECONDS, HDF5_CHECKPOINT_SECONDS, MapJob, MapOutcome, RunOptions,
};
pub use crate::run::map::shard::{SHARD_RECORD, Shard};

use crate::output::folder::{Job, OutputFolder};
use crate::run::map::checkpoint::Checkpoint;
use crate::run::map::outputs::{OpenOutputs, unix_now};
use crate::run::sweep::{Flow, SweepEnd};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

impl MapJob<'_> {
    /// Runs the sweep (or resumes a stopped one when `resume`); `progress` gets the rows
    /// written so far. A stop request ends it at a chunk boundary with a checkpoint.
    pub fn run(
        &self,
        resume: bool,
        estimate: &Estimate,
        stop: &AtomicBool,
        mut progress: impl FnMut(u64),
    ) -> Result<MapOutcome, MapError> {
        let mut out = OutputFolder::new(self.output_folder());
        out.lock()?;
        let outcome = self.run_locked(resume, estimate, stop, &mut progress, &mut out);
        // A run refused before it started leaves the folder as it found it.
        if out.is_locked() && matches!(&outcome, Err(e) if !matches!(e, MapError::Resumable { .. }))
        {
            out.remove_lock_file();
        }
        outcome
    }

    fn run_locked(
        &self,
        resume: bool,
        estimate: &Estimate,
        stop: &AtomicBool,
        progress: &mut impl FnMut(u64),
        out: &mut OutputFolder,
    ) -> Result<MapOutcome, MapError> {
        let folder = out.path().to_path_buf();
        if !resume || folder.join(CHECKPOINT).exists() {
            return self.sweep_and_finish(resume, estimate, stop, progress, out);
        }
        if self.outputs().iter().all(|f| f.exists()) {
            let outcome = self.already_complete(&folder);
            if outcome.is_ok() {
                out.remove_lock_file();
            }
            return outcome;
        }
        // No checkpoint: a run killed before its first one (or before it made its folder),
        // which a requeued job resumes, starts again; a folder holding another map is not
        // thrown away.
        let why = self.nothing_finished(&folder)?;
        let mut outcome = self.sweep_and_finish(false, estimate, stop, progress, out)?;
        outcome.warnings.insert(
            0,
            format!(
                "nothing to resume in '{}' ({why}): the run started from the beginning",
                folder.display()
            ),
        );
        Ok(outcome)
    }

    /// Why `--resume` of `folder`, which has no checkpoint, may start this study afresh:
    /// the folder does not exist, or holds no map (only this study's temporary files, a
    /// user's own, another job's); an error when it holds map files, or a stopped run of
    /// another study.
    fn nothing_finished(&self, folder: &Path) -> Result<&'static str, MapError> {
        if !folder.exists() {
            return Ok("the folder does not exist yet");
        }
        let files = OutputFolder::new(folder).files_of(Job::Map);
        let name = |f: &PathBuf| f.file_name().map(|n| n.to_string_lossy().into_owned());
        if files
            .iter()
            .any(|f| name(f).is_some_and(|n| !Job::Map.is_temporary(&n)))
        {
            return Err(MapError::NoCheckpoint {
                folder: folder.to_path_buf(),
            });
        }
        let marker = OutputFolder::temporary(&folder.join("study.toml"));
        match std::fs::read_to_string(&marker) {
            Ok(text) if text != self.study_text => Err(MapError::Changed {
                folder: folder.to_path_buf(),
                what: "study file (its text, comments included)".into(),
            }),
            _ if files.is_empty() => Ok("no checkpoint, no map file"),
            _ => Ok("it was stopped before its first checkpoint"),
        }
    }

    /// `--resume` of a folder without a checkpoint: fine when it holds this study's
    /// complete map (a run killed after its map was written, e.g. while drawing its
    /// pictures), which is then the outcome; an error otherwise.
    fn already_complete(&self, folder: &Path) -> Result<MapOutcome, MapError> {
        let no_checkpoint = || MapError::NoCheckpoint {
            folder: folder.to_path_buf(),
        };
        let files = self.outputs();
        if !files.iter().all(|f| f.exists()) {
            return Err(no_checkpoint());
        }
        let saved =
            std::fs::read_to_string(folder.join("study.toml")).map_err(|_| no_checkpoint())?;
        if saved != self.study_text {
            return Err(MapError::Changed {
                folder: folder.to_path_buf(),
                what: "study file (its text, comments included)".into(),
            });
        }
        let summary = std::fs::read_to_string(folder.join("summary.json"))
            .ok()
            .and_then(|text| serde_json::from_str(&text).ok())
            .ok_or_else(no_checkpoint)?;
        Ok(MapOutcome {
            end: SweepEnd::Complete,
            summary,
            files,
            warnings: vec![format!(
                "'{}' already holds the complete map of this study: nothing was left to resume",
                folder.display()
            )],
            rows_evaluated: 0,
            unchanged: true,
        })
    }

    /// Opens the outputs (fresh, or at the checkpoint when `resume`), checkpoints before
    /// the first chunk so a failure at any later point can be resumed, then sweeps.
    fn sweep_and_finish(
        &self,
        resume: bool,
        estimate: &Estimate,
        stop: &AtomicBool,
        progress: &mut impl FnMut(u64),
        out: &mut OutputFolder,
    ) -> Result<MapOutcome, MapError> {
        let folder = out.path().to_path_buf();
        let mut outputs = if resume {
            let saved = Checkpoint::load(&folder, &self.identity())?;
            if saved.is_finishing() {
                return self
                    .finish_outputs(out, &saved, unix_now(), 0, stop)
                    .map_err(MapError::resumable(&folder));
            }
            OpenOutputs::resume(self, &folder, saved, estimate)?
        } else {
            OpenOutputs::start(self, out, estimate)?
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|e| MapError::Threads {
                threads: self.threads,
                message: e.to_string(),
            })?;
        outputs.checkpoint(outputs.first_chunk)?;
        progress(self.first_row(outputs.first_chunk) - self.row_range().start);
        self.sweep_into(outputs, &pool, stop, progress, out)
            .map_err(MapError::resumable(&folder))
    }

    /// Sweeps the chunks left into `outputs`, checkpointing every
    /// [`MapJob::checkpoint_seconds`] and on a stop request; a complete sweep's outputs
    /// are closed and given their final names.
    fn sweep_into(
        &self,
        mut outputs: OpenOutputs,
        pool: &rayon::ThreadPool,
        stop: &AtomicBool,
        progress: &mut impl FnMut(u64),
        out: &OutputFolder,
    ) -> Result<MapOutcome, MapError> {
        let chunks = self.chunk_range();
        let rows = self.row_range();
        let first_chunk = outputs.first_chunk;
        let encoders = outputs.encoders();
        let mut last_checkpoint = std::time::Instant::now();
        let mut checkpointed = first_chunk;
        let next = self.sweep(self.chunk_size).stream(
            pool,
            first_chunk..chunks.end,
            &encoders,
            stop,
            |chunk, encoded| {
                let k = chunk.first / self.chunk_size as u64;
                outputs.write(&chunk, encoded)?;
                progress(chunk.first + chunk.poses.len() as u64 - rows.start);
                let stopping = stop.load(Ordering::Relaxed);
                let due = last_checkpoint.elapsed().as_secs_f64() >= self.checkpoint_seconds;
                if (stopping || due) && k + 1 < chunks.end {
                    outputs.checkpoint(k + 1)?;
                    checkpointed = k + 1;
                    last_checkpoint = std::time::Instant::now();
                }
                Ok::<_, MapError>(if stopping { Flow::Stop } else { Flow::Continue })
            },
        )?;
        // Stopped while waiting for a chunk: what was written before it is kept.
        if next < chunks.end && next > checkpointed {
            outputs.checkpoint(next)?;
        }
        if next < chunks.end {
            return Ok(MapOutcome {
                end: SweepEnd::Stopped {
                    next: next * self.chunk_size as u64,
                },
                summary: outputs.summary_json(),
                files: Vec::new(),
                warnings: Vec::new(),
                rows_evaluated: (next - first_chunk) * self.chunk_size as u64,
                unchanged: false,
            });
        }
        let start_time = outputs.start_time;
        let finishing = outputs.close()?;
        let evaluated = rows.end - self.first_row(first_chunk);
        self.finish_outputs(out, &finishing, start_time, evaluated, stop)
    }
}
