//! The outputs of a map run over its life: started fresh or reopened at a checkpoint,
//! written chunk by chunk, checkpointed, closed under a finishing checkpoint, and finally
//! given their names.

use crate::output::chunk::{Chunk, ChunkEncoder, ChunkSink};
use crate::output::csv::CsvMap;
use crate::output::folder::{Job, OutputFolder, bytes_in};
use crate::output::hdf5::Hdf5Encoder;
use crate::run::map::checkpoint::{CHECKPOINT, Checkpoint, Finishing, RunIdentity, Segment};
use crate::run::map::error::{MapError, io_error};
use crate::run::map::estimate::Estimate;
use crate::run::map::job::{MapJob, MapOutcome};
use crate::run::map::segments::{OpenSegment, remove_stray_segments};
use crate::run::map::shard::{SHARD_RECORD, ShardRecord};
use crate::run::summary::Summary;
use crate::run::sweep::SweepEnd;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Seconds since the Unix epoch: a run's start time, kept in `map.h5`.
pub(super) fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The file name of `path`, as text.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The bytes a resume from `saved` frees before it writes: the temporary files of the
/// stopped run beyond what the checkpoint keeps (the CSV past its checkpointed length,
/// parts begun after it, segments it does not list, a half-written file of a failure).
fn replaced_on_resume(job: &MapJob, folder: &Path, saved: &Checkpoint) -> u64 {
    let part_rows = job.part_rows();
    let kept = |name: &str| -> u64 {
        if name == CHECKPOINT || saved.hdf5_segments.iter().any(|s| s.file == name) {
            return u64::MAX;
        }
        let Some(at) = saved.csv else {
            return 0;
        };
        let part = |k: u32| {
            file_name(&OutputFolder::temporary(&CsvMap::path_of(
                folder, part_rows, k,
            )))
        };
        if name == part(at.part) {
            at.bytes
        } else if part_rows.is_some() && (1..at.part).any(|k| name == part(k)) {
            u64::MAX
        } else {
            0
        }
    };
    OutputFolder::new(folder)
        .files_of(Job::Map)
        .iter()
        .filter(|file| Job::Map.is_temporary(&file_name(file)))
        .filter_map(|file| {
            let len = std::fs::metadata(file).ok()?.len();
            Some(len.saturating_sub(kept(&file_name(file))))
        })
        .sum()
}

/// The outputs of a run while it writes them, from the chunk it started at.
pub(super) struct OpenOutputs<'j> {
    job: &'j MapJob<'j>,
    run: RunIdentity,
    folder: PathBuf,
    csv: Option<CsvMap>,
    /// The HDF5 segment being written, if a chunk was written since the last checkpoint.
    segment: Option<OpenSegment>,
    /// The HDF5 segments closed so far.
    segments: Vec<Segment>,
    summary: Summary,
    /// The first chunk this run writes (after those a resumed run kept).
    pub first_chunk: u64,
    pub start_time: f64,
}

impl<'j> OpenOutputs<'j> {
    fn new(
        job: &'j MapJob<'j>,
        folder: &Path,
        csv: Option<CsvMap>,
        segments: Vec<Segment>,
        summary: Summary,
        first_chunk: u64,
    ) -> OpenOutputs<'j> {
        OpenOutputs {
            job,
            run: job.identity(),
            folder: folder.to_path_buf(),
            csv,
            segment: None,
            segments,
            summary,
            first_chunk,
            start_time: unix_now(),
        }
    }

    /// The outputs of a run from the start in `out`: refused over a stopped run or
    /// existing outputs (unless forced) and when the disk is too small; the folder created
    /// and locked, and what an earlier run left there removed.
    pub(super) fn start(
        job: &'j MapJob<'j>,
        out: &mut OutputFolder,
        estimate: &Estimate,
    ) -> Result<OpenOutputs<'j>, MapError> {
        let folder = out.path().to_path_buf();
        let checkpoint_path = folder.join(CHECKPOINT);
        if !job.force && checkpoint_path.exists() {
            return Err(MapError::Stopped { folder });
        }
        OutputFolder::refuse_existing(&job.outputs(), job.force)?;
        // A forced run replaces every file an earlier map run wrote here (split parts,
        // map.h5, pictures, the report), so none is left to be mistaken for its own; any
        // run, the temporary files of a stopped or failed one.
        let replaced = out.replaced_by(Job::Map, job.force);
        job.check_space(&folder, estimate, 1.0, bytes_in(&replaced))?;
        out.create()?;
        out.lock()?;
        OutputFolder::remove_files(&replaced)?;
        let _ = std::fs::remove_file(folder.join(SHARD_RECORD));
        // The study's text under study.toml's temporary name (renamed when the map is
        // whole): it tells a run stopped before its first checkpoint as this study's.
        let marker = OutputFolder::temporary(&folder.join("study.toml"));
        std::fs::write(&marker, &job.study_text).map_err(io_error(&marker))?;
        let csv = if job.csv {
            Some(
                CsvMap::create(&folder, job.layout.clone(), job.part_rows())
                    .map_err(io_error(&folder.join("map.csv")))?,
            )
        } else {
            None
        };
        let summary = job.fresh_summary();
        Ok(Self::new(
            job,
            &folder,
            csv,
            Vec::new(),
            summary,
            job.chunk_range().start,
        ))
    }

    /// The outputs of a stopped run in `folder`, reopened at its checkpoint `saved`:
    /// refused when the rest does not fit on the disk; segment files the checkpoint does
    /// not list are removed.
    pub(super) fn resume(
        job: &'j MapJob<'j>,
        folder: &Path,
        saved: Checkpoint,
        estimate: &Estimate,
    ) -> Result<OpenOutputs<'j>, MapError> {
        let chunks = job.chunk_range();
        let left =
            (chunks.end - saved.next_chunk) as f64 / (chunks.end - chunks.start).max(1) as f64;
        job.check_space(
            folder,
            estimate,
            left,
            replaced_on_resume(job, folder, &saved),
        )?;
        let csv = match saved.csv {
            Some(at) => Some(
                CsvMap::reopen(folder, job.layout.clone(), job.part_rows(), at)
                    .map_err(io_error(&folder.join("map.csv")))?,
            ),
            None => None,
        };
        remove_stray_segments(folder, &saved.hdf5_segments);
        Ok(Self::new(
            job,
            folder,
            csv,
            saved.hdf5_segments,
            saved.summary,
            saved.next_chunk,
        ))
    }

    /// The encoders the sweep's workers run for these outputs, in the order
    /// [`OpenOutputs::write`] takes their bytes: CSV, then HDF5.
    pub(super) fn encoders(&self) -> Vec<Option<Box<dyn ChunkEncoder>>> {
        let hdf5 = self.job.hdf5.map(|o| {
            Box::new(Hdf5Encoder::new(
                &self.job.layout,
                self.job.source.len(),
                self.job.chunk_size,
                o.deflate_level,
            )) as Box<dyn ChunkEncoder>
        });
        vec![self.csv.as_ref().and_then(|c| c.encoder()), hdf5]
    }

    /// Writes one chunk, with the bytes its [`OpenOutputs::encoders`] made, to every
    /// output; the first chunk since a checkpoint opens a new HDF5 segment.
    pub(super) fn write(&mut self, chunk: &Chunk, encoded: Vec<Vec<u8>>) -> Result<(), MapError> {
        let mut encoded = encoded.into_iter();
        let (csv_bytes, h5_bytes) = (
            encoded.next().unwrap_or_default(),
            encoded.next().unwrap_or_default(),
        );
        self.summary
            .write(chunk, Vec::new())
            .map_err(io_error(&self.folder))?;
        if let Some(csv) = self.csv.as_mut() {
            csv.write(chunk, csv_bytes)
                .map_err(io_error(&csv.current_path()))?;
        }
        if let Some(options) = self.job.hdf5 {
            if self.segment.is_none() {
                let from = chunk.first / self.job.chunk_size as u64;
                self.segment = Some(OpenSegment::create(
                    self.job,
                    &self.folder,
                    from,
                    options,
                    self.start_time,
                )?);
            }
            let segment = self.segment.as_mut().expect("opened above");
            segment.write(chunk, h5_bytes)?;
        }
        Ok(())
    }

    /// Saves a checkpoint with every chunk before `next_chunk` written: the CSV flushed
    /// and its length noted, the HDF5 segment closed.
    pub(super) fn checkpoint(&mut self, next_chunk: u64) -> Result<(), MapError> {
        let csv_at = match self.csv.as_mut() {
            Some(csv) => Some(csv.checkpoint().map_err(io_error(&csv.current_path()))?),
            None => None,
        };
        if let Some(segment) = self.segment.take() {
            self.segments.push(segment.close(next_chunk)?);
        }
        Checkpoint::new(
            &self.run,
            next_chunk,
            csv_at,
            self.segments.clone(),
            self.summary.clone(),
            None,
        )
        .save(&self.folder)
    }

    /// The summary of the rows written so far.
    pub(super) fn summary_json(&self) -> serde_json::Value {
        self.summary.to_json()
    }

    /// Closes every output of a complete run and saves the finishing checkpoint, before
    /// any file gets its final name: a crash from here on resumes by finishing the names.
    pub(super) fn close(mut self) -> Result<Checkpoint, MapError> {
        let chunks = self.run.chunks.clone();
        let rows = self.job.row_range();
        let mut finished_segment = None;
        if let Some(segment) = self.segment.take() {
            // One segment holding every chunk already is the map.
            if self.segments.is_empty() && segment.starts_at(chunks.start) {
                let finals = self.job.hdf5_finals(&self.summary);
                finished_segment = Some(segment.finish_whole(rows.end - rows.start, &finals)?);
            } else {
                self.segments.push(segment.close(chunks.end)?);
            }
        }
        let csv_at = match self.csv.take() {
            Some(csv) => {
                let path = csv.current_path();
                Some(csv.close().map_err(io_error(&path))?)
            }
            None => None,
        };
        let finishing = Checkpoint::new(
            &self.run,
            chunks.end,
            csv_at,
            self.segments,
            self.summary,
            Some(Finishing { finished_segment }),
        );
        finishing.save(&self.folder)?;
        Ok(finishing)
    }
}

impl MapJob<'_> {
    /// The summary a run starts from: empty, primed with the det Jx signs of the poses
    /// before a shard's first so its edges across the start are counted.
    fn fresh_summary(&self) -> Summary {
        let mut summary = Summary::new(self.grid.clone());
        let first = self.row_range().start;
        let lookback = summary.lookback().min(first);
        if self.orientations.is_none() && lookback > 0 {
            let poses: Vec<_> = (first - lookback..first)
                .map(|i| self.source.pose(i))
                .collect();
            let mut results = Vec::new();
            crate::metrics::evaluate_batch(
                self.robot,
                &poses,
                self.mode,
                &self.settings,
                &mut results,
            );
            summary.prime(results.iter().map(Summary::sign_of));
        }
        summary
    }

    /// Gives every output of a finished run its final name, from its finishing checkpoint,
    /// then writes the summary and the study and removes the checkpoint and the lock file.
    /// Safe to repeat after a crash at any step: a file is renamed only while its
    /// temporary name exists, and segments are removed only once `map.h5` holds them. A
    /// stop request during the join of HDF5 segments (`stop`) ends it as a stopped run,
    /// every row written: `--resume` finishes.
    pub(super) fn finish_outputs(
        &self,
        out: &OutputFolder,
        saved: &Checkpoint,
        start_time: f64,
        rows_evaluated: u64,
        stop: &AtomicBool,
    ) -> Result<MapOutcome, MapError> {
        let folder = out.path();
        let summary_json = saved.summary.to_json();
        let mut files = Vec::new();
        if self.hdf5.is_some() {
            match self.finish_hdf5(folder, saved, start_time, stop)? {
                Some(file) => files.push(file),
                None => {
                    return Ok(MapOutcome {
                        end: SweepEnd::Stopped {
                            next: self.row_range().end,
                        },
                        summary: summary_json,
                        files,
                        warnings: Vec::new(),
                        rows_evaluated,
                        unchanged: false,
                    });
                }
            }
        }
        if let Some(at) = saved.csv {
            files.extend(
                CsvMap::finish_parts(folder, self.part_rows(), at.part)
                    .map_err(io_error(&folder.join("map.csv")))?,
            );
        }
        if let Some(shard) = self.shard {
            let record = ShardRecord {
                digest: saved.digest.clone(),
                shard,
                pose_count: self.source.len(),
                chunk_size: self.chunk_size,
                chunks: saved.chunks.clone(),
                rows: self.row_range(),
                start_time_unix_s: start_time,
                summary: saved.summary.clone(),
            };
            let path = folder.join(SHARD_RECORD);
            OutputFolder::write_atomically(&path, serde_json::to_string(&record).expect("JSON"))?;
            files.push(path);
        }
        files.extend(self.write_summary_and_study(folder, &summary_json)?);
        let _ = std::fs::remove_file(folder.join(CHECKPOINT));
        out.remove_lock_file();
        Ok(MapOutcome {
            end: SweepEnd::Complete,
            warnings: self.warnings(&summary_json),
            summary: summary_json,
            files,
            rows_evaluated,
            unchanged: false,
        })
    }

    /// Writes `summary.json` and the study's text (`study.toml`) beside the map.
    /// The provenance keys of `summary.json`, those of `atlas-summary.json` and
    /// `dynamics-summary.json` too: `study` (its name), `robot` (the robot's name),
    /// `working_mode`, `hexamap_version`. Content only (no time, no path), so that a
    /// merged or resumed map's summary is the unsharded run's, byte for byte.
    fn provenance(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut keys = serde_json::Map::new();
        keys.insert("study".into(), self.study_name.clone().into());
        keys.insert("robot".into(), self.robot.name.clone().into());
        keys.insert("working_mode".into(), self.mode.name().into());
        keys.insert("hexamap_version".into(), env!("CARGO_PKG_VERSION").into());
        keys
    }

    pub(super) fn write_summary_and_study(
        &self,
        folder: &Path,
        summary: &serde_json::Value,
    ) -> Result<Vec<PathBuf>, MapError> {
        let mut files = Vec::new();
        let mut summary = summary.clone();
        if let Some(object) = summary.as_object_mut() {
            object.extend(self.provenance());
        }
        for (name, text) in [
            (
                "summary.json",
                serde_json::to_string_pretty(&summary).expect("JSON") + "\n",
            ),
            ("study.toml", self.study_text.clone()),
        ] {
            let path = folder.join(name);
            OutputFolder::write_atomically(&path, &text)?;
            files.push(path);
        }
        Ok(files)
    }
}
