//! A map job: what a study's run needs, already validated (`MapJob`), the command line's
//! options, what a run reports, and the job's ranges, files and warnings.

use crate::kinematics::Unreachable;
use crate::metrics::MetricSettings;
use crate::output::Layout;
use crate::output::csv::{SPREADSHEET_ROWS, csv_files};
use crate::output::format::Format;
use crate::output::hdf5::Hdf5Options;
use crate::robot::{Robot, WorkingMode};
use crate::run::map::checkpoint::{Digests, RunIdentity, digest, poses_digest};
use crate::run::map::error::MapError;
use crate::run::map::estimate::{self, Estimate, Sampled};
use crate::run::map::shard::{SHARD_RECORD, Shard};
use crate::run::sweep::{PoseSource, Sweep, SweepEnd};
use crate::sampling::GridShape;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// How a study is run: what the command line may change.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder instead of the study's.
    pub folder: Option<PathBuf>,
    /// Worker threads (default: one per core).
    pub threads: Option<usize>,
    /// Output formats instead of the study's.
    pub formats: Option<Vec<Format>>,
    pub force: bool,
    pub checkpoint_seconds: Option<f64>,
    pub shard: Option<Shard>,
}

impl<'a> MapJob<'a> {
    /// The job that runs `study` with `options`.
    pub fn for_study(study: &'a crate::input::study::Study, options: &RunOptions) -> MapJob<'a> {
        let formats = options.formats.as_ref().unwrap_or(&study.formats);
        let reduced = study.orientations.is_some();
        MapJob {
            robot: &study.robot,
            mode: study.mode,
            settings: study.settings,
            source: &study.sampler,
            orientations: study.orientations.as_ref(),
            grid: study.grid_shape(),
            folder: options
                .folder
                .clone()
                .unwrap_or_else(|| study.folder.clone()),
            layout: Layout::with_dynamics(
                reduced,
                study.columns.as_deref(),
                &study.dynamic_columns,
                study.precision,
            )
            .with_csv_style(study.csv_style),
            csv: formats.contains(&Format::Csv),
            csv_part_rows: study.csv_part_rows,
            hdf5: formats.contains(&Format::Hdf5).then_some(Hdf5Options {
                deflate_level: study.deflate_level,
            }),
            hdf5_of_study: Hdf5Options {
                deflate_level: study.deflate_level,
            },
            study_text: study.text.clone(),
            study_name: study.name.clone(),
            inputs_digest: match &study.sampler {
                crate::sampling::Sampler::List(_) => poses_digest(&study.sampler),
                _ => String::new(),
            },
            threads: options
                .threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
            chunk_size: match &study.orientations {
                None => crate::run::sweep::DEFAULT_CHUNK,
                Some(set) => Sweep::reduced_chunk(set.len()),
            },
            force: options.force,
            checkpoint_seconds: options.checkpoint_seconds.unwrap_or(
                if formats.contains(&Format::Hdf5) {
                    HDF5_CHECKPOINT_SECONDS
                } else {
                    CHECKPOINT_SECONDS
                },
            ),
            shard: options.shard,
        }
    }
}

/// Everything a map run needs, already validated.
pub struct MapJob<'a> {
    pub robot: &'a Robot,
    pub mode: WorkingMode,
    pub settings: MetricSettings,
    pub source: &'a dyn PoseSource,
    /// Orientations nested in every position (a reduced map), or none.
    pub orientations: Option<&'a crate::metrics::reduced::OrientationSet>,
    pub grid: Option<GridShape>,
    /// The study's output folder (shards write into a folder inside it).
    pub folder: PathBuf,
    /// The columns written and their precision.
    pub layout: Layout,
    pub csv: bool,
    /// Split the CSV into parts of at most this many rows.
    pub csv_part_rows: Option<u64>,
    /// HDF5 output (`map.h5`) with these options, or none.
    pub hdf5: Option<Hdf5Options>,
    /// How the study stores HDF5, whether or not this run writes it (to recognise the
    /// shards of a run with other `--formats`).
    pub(super) hdf5_of_study: Hdf5Options,
    /// The study file's text, kept beside the outputs for reproducibility.
    pub study_text: String,
    /// The study's name (`name`, or the file's stem), for the summary's provenance.
    pub study_name: String,
    /// A digest of what the run reads besides the study text: a list sampler's poses, so
    /// that an edited list file is noticed on resume and merge as an edited study is.
    pub inputs_digest: String,
    pub threads: usize,
    pub chunk_size: usize,
    pub force: bool,
    /// Seconds between checkpoints (0: after every chunk).
    pub checkpoint_seconds: f64,
    /// Run only this part of the sweep.
    pub shard: Option<Shard>,
}

/// What a finished (or stopped) run reports.
#[derive(Debug)]
pub struct MapOutcome {
    pub end: SweepEnd,
    pub summary: serde_json::Value,
    pub files: Vec<PathBuf>,
    /// Things the user should know about a complete map (too many rows for a
    /// spreadsheet, nothing reachable).
    pub warnings: Vec<String>,
    /// The rows this run evaluated: fewer than the map's after a resume, none when there
    /// was nothing left to do or for a merge.
    pub rows_evaluated: u64,
    /// The outputs were complete already (`--resume` with nothing left) and are untouched.
    pub unchanged: bool,
}

/// Poses at most whose failure a map with nothing reachable samples for its warning.
const FAILURE_SAMPLE: u64 = 2048;

/// Seconds between checkpoints of a running sweep, by default.
pub const CHECKPOINT_SECONDS: f64 = 2.0;

/// The same when HDF5 is written: every checkpoint closes an HDF5 segment, and a run of
/// several segments copies them into one file at the end, so fewer are cheaper.
pub const HDF5_CHECKPOINT_SECONDS: f64 = 30.0;

impl MapJob<'_> {
    /// The sweep of this job, `chunk_size` rows a chunk.
    pub(super) fn sweep(&self, chunk_size: usize) -> Sweep<'_> {
        Sweep {
            robot: self.robot,
            mode: self.mode,
            settings: &self.settings,
            source: self.source,
            chunk_size,
            orientations: self.orientations,
        }
    }

    /// The chunks this job runs: all of them, or its shard's.
    pub fn chunk_range(&self) -> Range<u64> {
        let count = self.source.len().div_ceil(self.chunk_size as u64);
        match self.shard {
            None => 0..count,
            Some(shard) => shard.chunks(count),
        }
    }

    /// The rows (poses, or positions when reduced) this job writes.
    pub fn row_range(&self) -> Range<u64> {
        let chunks = self.chunk_range();
        let row = |c: u64| (c * self.chunk_size as u64).min(self.source.len());
        row(chunks.start)..row(chunks.end)
    }

    /// The first row of chunk `chunk` (the end of the source past its last).
    pub(super) fn first_row(&self, chunk: u64) -> u64 {
        (chunk * self.chunk_size as u64).min(self.source.len())
    }

    /// Where this job writes: the study's folder, or its shard's folder inside it.
    pub fn output_folder(&self) -> PathBuf {
        match self.shard {
            None => self.folder.clone(),
            Some(shard) => self.folder.join(shard.folder_name()),
        }
    }

    /// Rows a CSV part holds, if the CSV is split.
    pub(super) fn part_rows(&self) -> Option<u64> {
        // A shard keeps its rows in one file; the merge splits them.
        if self.shard.is_some() {
            None
        } else {
            self.csv_part_rows
        }
    }

    /// Evaluates a sample of this job's rows spread over all of them, on this thread, and
    /// scales it up: the output size and the run time, before anything is written. A
    /// reduced row's sample runs over every n-th orientation, its time scaled by n.
    pub fn estimate(&self) -> Estimate {
        estimate::estimate(&Sampled {
            sweep: self.sweep(self.chunk_size),
            rows: self.row_range(),
            layout: &self.layout,
            csv: self.csv,
            hdf5: self.hdf5,
            threads: self.threads,
        })
    }

    /// Refuses, with the figures, a run whose estimated output (`fraction_left` of it
    /// still to write) does not fit on the disk, counting the `replaced` bytes of files
    /// it removes or truncates first as free.
    pub(super) fn check_space(
        &self,
        folder: &Path,
        estimate: &Estimate,
        fraction_left: f64,
        replaced: u64,
    ) -> Result<(), MapError> {
        estimate::check_space(folder, estimate.space_needed(fraction_left), replaced)
            .map_err(MapError::no_space(folder))
    }

    /// The files this job writes.
    pub fn outputs(&self) -> Vec<PathBuf> {
        let folder = self.output_folder();
        let mut files = vec![folder.join("summary.json"), folder.join("study.toml")];
        if self.csv {
            let rows = self.row_range().end - self.row_range().start;
            files.extend(csv_files(&folder, rows, self.part_rows()));
        }
        if self.hdf5.is_some() {
            files.push(folder.join("map.h5"));
        }
        if self.shard.is_some() {
            files.push(folder.join(SHARD_RECORD));
        }
        files
    }

    /// What the run reads, digested part by part (to say which part changed).
    fn digests(&self) -> Digests {
        self.digests_with(self.csv, self.hdf5)
    }

    /// [`MapJob::digests`] of this job had it written other formats (`csv`, `hdf5`).
    pub(super) fn digests_with(&self, csv: bool, hdf5: Option<Hdf5Options>) -> Digests {
        Digests {
            study: digest(&[&self.study_text]),
            pose_list: self.inputs_digest.clone(),
            robot: digest(&[
                &crate::output::robot_show::to_toml(self.robot),
                self.mode.name(),
            ]),
            settings: digest(&[
                &format!("{:?}", self.settings),
                &self.layout.digest_text(),
                &format!("{:?} {:?} {:?}", csv, self.csv_part_rows, hdf5),
                &self.chunk_size.to_string(),
            ]),
        }
    }

    /// What a checkpoint or a shard record of this job must match.
    pub(super) fn identity(&self) -> RunIdentity {
        RunIdentity {
            digests: self.digests(),
            pose_count: self.source.len(),
            chunk_size: self.chunk_size,
            chunks: self.chunk_range(),
        }
    }

    /// A warning, before the run, when the study is split into more shards than it has
    /// chunks: some shards are then empty.
    pub fn shard_warning(&self) -> Option<String> {
        let shard = self.shard?;
        let chunks = self.source.len().div_ceil(self.chunk_size as u64);
        (shard.count > chunks).then(|| {
            let empty = shard.count - chunks.max(1).min(shard.count);
            format!(
                "{} shards for {chunks} chunks of {} rows: {empty} of the shards hold no rows{}; --shard i/{} is the most shards that helps",
                shard.count,
                self.chunk_size,
                if self.chunk_range().is_empty() { " (this one among them)" } else { "" },
                chunks.max(1)
            )
        })
    }

    /// A warning, before the run, for a CSV longer than a spreadsheet shows.
    pub fn spreadsheet_warning(&self) -> Option<String> {
        let rows = self.row_range().end - self.row_range().start;
        (self.csv && self.part_rows().is_none() && self.shard.is_none() && rows + 1 > SPREADSHEET_ROWS).then(|| {
            format!(
                "map.csv will have {rows} rows: spreadsheets show only the first {} (Excel, LibreOffice); set `split = true` under `[output.csv]` in the study to write numbered parts that each open in a spreadsheet, or read it with Python or MATLAB",
                SPREADSHEET_ROWS - 1
            )
        })
    }

    /// Warnings about a finished map (nothing reachable); the spreadsheet limit is
    /// [`MapJob::spreadsheet_warning`], known before the run.
    pub(super) fn warnings(&self, summary: &serde_json::Value) -> Vec<String> {
        let mut warnings = Vec::new();
        let rows = self.row_range().end - self.row_range().start;
        if rows > 0 && summary["reachable"].as_u64() == Some(0) {
            warnings.push(format!(
                "no {} of this study is reachable{}: check the robot's ranges and the sampled region (`hexamap robot show`, and `hexamap pose` at one of the poses)",
                if self.orientations.is_some() { "position" } else { "pose" },
                self.most_frequent_failure()
                    .map_or_else(String::new, |f| format!(" ({f})"))
            ));
        }
        warnings
    }

    /// Why the poses of a map with nothing reachable fail, most often: the status of a
    /// sample of them spread over the rows (at most [`FAILURE_SAMPLE`] poses), as "chain 3
    /// fails most often: `no_ik_chain3` at 12 of 20 poses sampled, e.g. chain 3 cannot
    /// reach: ...". None when no sampled pose fails (cannot happen when none is reachable).
    fn most_frequent_failure(&self) -> Option<String> {
        let range = self.row_range();
        let rows = range.end - range.start;
        let per_row = self.orientations.map_or(1, |set| set.len().max(1) as u64);
        let wanted = FAILURE_SAMPLE.div_ceil(per_row).clamp(1, rows.max(1));
        let mut counts: std::collections::BTreeMap<String, (u64, Unreachable)> = Default::default();
        let mut sampled = 0u64;
        for k in 0..wanted {
            let row = range.start + k * rows / wanted;
            let at = self.source.pose(row);
            let poses: Vec<crate::kinematics::Pose> = match self.orientations {
                None => vec![at],
                Some(set) => set.poses_at(at.position).collect(),
            };
            for pose in &poses {
                sampled += 1;
                if let Err(why) =
                    crate::metrics::evaluate(self.robot, pose, self.mode, &self.settings)
                {
                    counts.entry(why.status()).or_insert((0, why)).0 += 1;
                }
            }
        }
        // The most frequent; on a tie the first status in order (stable across runs).
        let (status, (count, example)) = counts.into_iter().rev().max_by_key(|(_, (c, _))| *c)?;
        let what = match example {
            Unreachable::RodInterference { chains: (a, b), .. } => {
                format!("the rods of chains {a} and {b}")
            }
            other => format!("chain {}", other.chain()),
        };
        let unit = if self.orientations.is_some() {
            "poses of the sampled positions"
        } else {
            "poses sampled"
        };
        Some(format!(
            "{what} fails most often: `{status}` at {count} of {sampled} {unit}, e.g. {example}"
        ))
    }

    /// The same job over the whole sweep, as one unsharded run (the borrowed parts shared).
    pub(super) fn unsharded(&self) -> MapJob<'_> {
        MapJob {
            robot: self.robot,
            mode: self.mode,
            settings: self.settings,
            source: self.source,
            orientations: self.orientations,
            grid: self.grid.clone(),
            folder: self.folder.clone(),
            layout: self.layout.clone(),
            csv: self.csv,
            csv_part_rows: self.csv_part_rows,
            hdf5: self.hdf5,
            hdf5_of_study: self.hdf5_of_study,
            study_text: self.study_text.clone(),
            study_name: self.study_name.clone(),
            inputs_digest: self.inputs_digest.clone(),
            threads: self.threads,
            chunk_size: self.chunk_size,
            force: self.force,
            checkpoint_seconds: self.checkpoint_seconds,
            shard: None,
        }
    }
}

impl PoseSource for crate::sampling::Sampler {
    fn len(&self) -> u64 {
        crate::sampling::Sampler::len(self)
    }
    fn pose(&self, index: u64) -> crate::kinematics::Pose {
        crate::sampling::Sampler::pose(self, index)
    }
}
