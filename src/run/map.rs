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

use crate::metrics::MetricSettings;
use crate::metrics::reduced::OrientationSet;
use crate::output::chunk::{Chunk, ChunkEncoder, ChunkSink};
use crate::output::csv::{CsvMap, CsvPosition, SPREADSHEET_ROWS, csv_files};
use crate::output::format::Format;
use crate::output::hdf5::{AttributeValue, Hdf5Encoder, Hdf5Map, Hdf5Options};
use crate::output::{Layout, partial};
use crate::robot::{Robot, WorkingMode};
use crate::run::summary::Summary;
use crate::run::sweep::{Flow, PoseSource, Sweep, SweepEnd};
use crate::sampling::GridShape;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Part `index` (1-based) of `count` of a sweep: a contiguous range of its chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: write i/N with 1 <= i <= N, e.g. --shard 2/8");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u64 = i.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The folder of this shard's outputs inside the study's output folder.
    pub fn folder_name(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    /// Its chunks among `chunks`: shard k of N gets [k-1, k)·chunks/N.
    pub fn chunks(&self, chunks: u64) -> Range<u64> {
        let at = |k: u64| ((k as u128 * chunks as u128) / self.count as u128) as u64;
        at(self.index - 1)..at(self.index)
    }
}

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
            ),
            csv: formats.contains(&Format::Csv),
            csv_part_rows: study.csv_part_rows,
            hdf5: formats.contains(&Format::Hdf5).then_some(Hdf5Options {
                deflate_level: study.deflate_level,
            }),
            study_text: study.text.clone(),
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
    /// The study file's text, kept beside the outputs for reproducibility.
    pub study_text: String,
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

/// Why a map could not be written.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    #[error(
        "output '{path}' already exists: pass --force to overwrite it, or choose another folder with --output"
    )]
    Exists { path: PathBuf },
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
    #[error(
        "another hexamap run is writing '{folder}' (it holds {LOCK}): wait for it to end or stop it, or choose another folder with --output"
    )]
    Busy { folder: PathBuf },
    #[error("nothing to resume in '{folder}' (no checkpoint): run without --resume")]
    NoCheckpoint { folder: PathBuf },
    #[error("checkpoint '{path}' cannot be read ({message}): start over with --force")]
    BadCheckpoint { path: PathBuf, message: String },
    #[error(
        "the {what} changed since the run in '{folder}' was stopped: resuming would mix two studies; undo the change, or start over with --force"
    )]
    Changed { folder: PathBuf, what: String },
    #[error("the map needs about {} but '{}' has {} free: free some space, write elsewhere with --output, or shrink the study", size(*needed), folder.display(), size(*available))]
    DiskFull {
        folder: PathBuf,
        needed: u64,
        available: u64,
    },
    #[error(transparent)]
    Hdf5(#[from] crate::output::hdf5::Hdf5MapError),
    #[error("could not start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    #[error("cannot merge '{folder}': {message}")]
    Merge { folder: PathBuf, message: String },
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

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> MapError + '_ {
    move |cause| MapError::Io {
        path: path.to_path_buf(),
        cause,
    }
}

/// A size for people: `2.5 MB`, `512 kB`, `1.2 GB`.
/// A byte count as people read it: "498.3 MB", "110 kB" (rounded up below 1 MB).
pub fn size(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", (b / 1e3).ceil())
    }
}

/// A duration as people read it: "0.4 s", "2 min 5 s", "8.5 h".
pub fn duration(seconds: f64) -> String {
    if seconds < 60.0 {
        format!("{seconds:.1} s")
    } else if seconds < 3600.0 {
        let whole = seconds.round() as u64;
        format!("{} min {} s", whole / 60, whole % 60)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

/// A closed HDF5 file holding chunks `from..to` of the map.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
struct Segment {
    file: String,
    from: u64,
    to: u64,
}

/// What a stopped run leaves in its folder to be resumed: where it got to, the state of
/// the summary and the outputs, and a digest of what it was running so an edited study
/// is noticed.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Checkpoint {
    digest: String,
    pose_count: u64,
    chunk_size: usize,
    chunks: Range<u64>,
    next_chunk: u64,
    csv: Option<CsvPosition>,
    hdf5_segments: Vec<Segment>,
    summary: Summary,
    /// Set once every chunk is written, before the outputs get their final names: a run
    /// killed from then on resumes by finishing the names, not by writing again.
    #[serde(default)]
    finishing: Option<Finishing>,
    /// The digest's parts, to name what changed.
    #[serde(default)]
    digests: Option<Digests>,
}

/// The last step of a run, from its checkpoint.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Finishing {
    /// The HDF5 segment that already is the whole, finished map, to be renamed `map.h5`
    /// (a run that never closed a segment); without it the segments are joined.
    finished_segment: Option<String>,
}

/// The digests of a run's inputs, part by part.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Digests {
    study: String,
    pose_list: String,
    robot: String,
    settings: String,
}

impl Digests {
    /// What differs from `now`, in words: the first part that changed.
    fn changed(saved: Option<&Digests>, now: &Digests) -> String {
        let Some(saved) = saved else {
            return "study (or its pose list), robot or settings".into();
        };
        if saved.study != now.study {
            "study file (its text, comments included)".into()
        } else if saved.pose_list != now.pose_list {
            "pose list file".into()
        } else if saved.robot != now.robot {
            "robot (its file, or the working mode)".into()
        } else {
            "settings (metrics, columns, formats or chunk size)".into()
        }
    }
}

/// What a finished shard leaves for `hexamap merge`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct ShardRecord {
    digest: String,
    shard: Shard,
    pose_count: u64,
    chunk_size: usize,
    chunks: Range<u64>,
    rows: Range<u64>,
    start_time_unix_s: f64,
    summary: Summary,
}

/// Name of the checkpoint file in the output folder.
pub const CHECKPOINT: &str = ".hexamap-checkpoint.json";

/// The file a run holds locked while it writes its folder; removed when the run ends well.
pub const LOCK: &str = ".hexamap.lock";

/// Locks `folder` for this run if it exists (`None` if not yet): a second run into the
/// same folder is refused instead of writing over the first one's files. The lock is the
/// kernel's (flock), so a killed run leaves none behind.
fn lock_folder(folder: &Path) -> Result<Option<std::fs::File>, MapError> {
    if !folder.is_dir() {
        return Ok(None);
    }
    let path = folder.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io_error(&path))?;
    match file.try_lock() {
        Ok(()) => Ok(Some(file)),
        Err(std::fs::TryLockError::WouldBlock) => Err(MapError::Busy {
            folder: folder.to_path_buf(),
        }),
        Err(std::fs::TryLockError::Error(cause)) => Err(MapError::Io { path, cause }),
    }
}

/// Name of the record a finished shard leaves in its folder.
pub const SHARD_RECORD: &str = "shard.json";

/// Seconds between checkpoints of a running sweep, by default.
pub const CHECKPOINT_SECONDS: f64 = 2.0;

/// The same when HDF5 is written: every checkpoint closes an HDF5 segment, and a run of
/// several segments copies them into one file at the end, so fewer are cheaper.
pub const HDF5_CHECKPOINT_SECONDS: f64 = 30.0;

/// Prefix of the HDF5 segment files of a running map.
const SEGMENT_PREFIX: &str = ".map.h5.segment-";

/// FNV-1a, 64 bits: enough to notice that a study or robot changed between run and resume.
fn digest(parts: &[&str]) -> String {
    let bytes = parts.iter().flat_map(|part| part.bytes().chain([0xff]));
    format!("{:016x}", fnv1a(bytes))
}

fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// [`digest`] of every pose of `source`, bit for bit.
fn poses_digest(source: &dyn PoseSource) -> String {
    let bytes = (0..source.len()).flat_map(|i| {
        source
            .pose(i)
            .coordinates()
            .into_iter()
            .flat_map(|v| v.to_bits().to_le_bytes())
    });
    format!("{:016x}", fnv1a(bytes))
}

fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Writes `text` to `path` through a temporary file and a rename.
fn write_atomically(path: &Path, text: &str) -> Result<(), MapError> {
    std::fs::write(partial(path), text).map_err(io_error(path))?;
    std::fs::rename(partial(path), path).map_err(io_error(path))
}

/// What a run is expected to take, from a sample of its poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub rows: u64,
    /// Bytes of the CSV map, if written.
    pub bytes: u64,
    /// Bytes of the HDF5 map, if written.
    pub hdf5_bytes: u64,
    /// Wall-clock seconds on the job's threads.
    pub seconds: f64,
}

/// Rows sampled to estimate a per-pose run, in blocks of eight (the evaluator's batch),
/// and positions sampled to estimate a reduced one, each over its orientations thinned to
/// keep the sample near [`ESTIMATE_POSES`] poses: well under a second either way.
const ESTIMATE_ROWS: u64 = 2048;
const ESTIMATE_BLOCK: u64 = 8;
const ESTIMATE_POSITIONS: u64 = 64;
const ESTIMATE_POSES: u64 = 200_000;

/// Where sample `k` of `count` falls in `0..blocks`: every block when there are no more
/// than `count`, else the golden-ratio sequence, which spreads the samples evenly without
/// locking onto a grid's rows or planes the way a fixed stride can.
fn sample_block(k: u64, count: u64, blocks: u64) -> u64 {
    if blocks <= count {
        return k;
    }
    let golden = 0.618_033_988_749_894_9;
    let at = (0.5 + k as f64 * golden).fract();
    ((at * blocks as f64) as u64).min(blocks - 1)
}

impl MapJob<'_> {
    fn sweep(&self, chunk_size: usize) -> Sweep<'_> {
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

    /// Where this job writes: the study's folder, or its shard's folder inside it.
    pub fn output_folder(&self) -> PathBuf {
        match self.shard {
            None => self.folder.clone(),
            Some(shard) => self.folder.join(shard.folder_name()),
        }
    }

    fn part_rows(&self) -> Option<u64> {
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
        let range = self.row_range();
        let rows = range.end - range.start;
        let header = if self.csv { 4096 } else { 0 };
        let metadata = if self.hdf5.is_some() { 1 << 20 } else { 0 };
        let (thinned, time_scale) = match self.orientations {
            None => (None, 1.0),
            Some(set) => {
                let every = (set.len() as u64 * ESTIMATE_POSITIONS)
                    .div_ceil(ESTIMATE_POSES)
                    .max(1) as usize;
                let kept: Vec<[f64; 3]> = set.as_slice().iter().step_by(every).copied().collect();
                let scale = set.len() as f64 / kept.len() as f64;
                let subset = OrientationSet::from_list(kept).expect("a subset of a valid set");
                (Some(subset), scale)
            }
        };
        let (block, wanted) = match thinned {
            None => (ESTIMATE_BLOCK, ESTIMATE_ROWS / ESTIMATE_BLOCK),
            Some(_) => (1, ESTIMATE_POSITIONS),
        };
        let blocks = rows.div_ceil(block);
        let count = wanted.min(blocks);
        if count == 0 {
            return Estimate {
                rows,
                bytes: header,
                hdf5_bytes: metadata,
                seconds: 0.0,
            };
        }
        let sweep = Sweep {
            orientations: thinned.as_ref(),
            ..self.sweep(block as usize)
        };
        // The sampled rows, evaluated block by block, then encoded as one chunk: closer to
        // a real chunk's compression than many small ones.
        let started = std::time::Instant::now();
        let mut sample = Chunk {
            first: 0,
            poses: Vec::new(),
            results: Vec::new(),
            reduced: Vec::new(),
        };
        for k in 0..count {
            let row = range.start + sample_block(k, count, blocks) * block;
            let chunk = sweep.chunk(row / block);
            sample.poses.extend(chunk.poses);
            sample.results.extend(chunk.results);
            sample.reduced.extend(chunk.reduced);
        }
        let evaluating = started.elapsed().as_secs_f64() * time_scale;
        let started = std::time::Instant::now();
        let sampled = sample.poses.len() as u64;
        let bytes = if self.csv {
            crate::output::csv::encode_rows(&self.layout, &sample).len() as u64
        } else {
            0
        };
        let hdf5_bytes = self.hdf5.map_or(0, |o| {
            let encoder =
                Hdf5Encoder::new(&self.layout, sampled, sampled as usize, o.deflate_level);
            encoder.encode(&sample).len() as u64
        });
        let per_row = (evaluating + started.elapsed().as_secs_f64()) / sampled as f64;
        Estimate {
            rows,
            bytes: bytes * rows / sampled + header,
            hdf5_bytes: hdf5_bytes * rows / sampled + metadata,
            seconds: per_row * rows as f64 / self.threads.max(1) as f64,
        }
    }

    /// Refuses, with the figures, a run whose estimated output does not fit on the disk.
    fn check_space(&self, folder: &Path, needed: u64) -> Result<(), MapError> {
        let mut probe = folder;
        while !probe.exists() {
            match probe.parent() {
                Some(parent) if !parent.as_os_str().is_empty() => probe = parent,
                _ => {
                    probe = Path::new(".");
                    break;
                }
            }
        }
        // A folder that cannot be written is the real cause, whatever the free space.
        let test = probe.join(format!(".hexamap-write-test-{}", std::process::id()));
        std::fs::File::create(&test).map_err(|cause| MapError::Io {
            path: folder.to_path_buf(),
            cause,
        })?;
        let _ = std::fs::remove_file(&test);
        let available = fs4::available_space(probe).map_err(io_error(probe))?;
        // A margin of 5 % for the estimate's error.
        if needed + needed / 20 > available {
            return Err(MapError::DiskFull {
                folder: folder.to_path_buf(),
                needed,
                available,
            });
        }
        Ok(())
    }

    /// Disk space a run needs at its peak: the CSV, and twice the HDF5 map when its
    /// segments are joined at the end.
    fn space_needed(&self, estimate: &Estimate, fraction_left: f64) -> u64 {
        ((estimate.bytes + 2 * estimate.hdf5_bytes) as f64 * fraction_left) as u64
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

    /// The root attributes of `map.h5`: the robot, the study, the settings, provenance.
    fn hdf5_attributes(&self, start_time: f64) -> Vec<(&'static str, AttributeValue)> {
        use AttributeValue::{Integer, Number, Numbers, Text};
        let chains: Vec<f64> = self
            .robot
            .chains
            .iter()
            .flat_map(|c| {
                [c.ps, c.e, c.r, c.bp]
                    .into_iter()
                    .flat_map(|v| [v.x, v.y, v.z])
                    .chain([c.l, c.h])
            })
            .collect();
        let mut attributes = vec![
            ("study_toml", Text(self.study_text.clone())),
            ("robot_name", Text(self.robot.name.clone())),
            ("robot_toml", Text(crate::output::robot_show::to_toml(self.robot))),
            ("robot_chains_si", Numbers(chains)),
            ("robot_chains_layout", Text("per chain: ps(3), e(3), r(3), bp(3), l, h; m and unit vectors, world frame except bp (platform frame)".into())),
            ("working_mode", Text(self.mode.name().into())),
            ("characteristic_length_m", Number(self.settings.length)),
            ("band", Numbers(vec![self.settings.band.low, self.settings.band.high])),
            ("git_revision", Text(env!("HEXAMAP_GIT_REVISION").into())),
            ("start_time_unix_s", Number(start_time)),
            ("reduced", Integer(u64::from(self.orientations.is_some()))),
        ];
        if let Some(set) = self.orientations {
            attributes.push(("orientation_count", Integer(set.len() as u64)));
        }
        if let Some(dynamics) = &self.settings.dynamics {
            attributes.push(("dynamics_accel_mps2", Number(dynamics.accel)));
            attributes.push((
                "dynamics_angular_accel_degps2",
                Number(crate::units::to_deg(dynamics.angular_accel)),
            ));
        }
        if let Some(grid) = &self.grid {
            attributes.push((
                "grid_shape",
                Numbers(grid.lengths.iter().map(|&n| n as f64).collect()),
            ));
            attributes.push(("grid_axes", Text(grid.axes.join(","))));
            for (axis, values) in grid.axes.iter().zip(&grid.values) {
                let name = match axis.as_str() {
                    "x" => "grid_axis_x_mm",
                    "y" => "grid_axis_y_mm",
                    "z" => "grid_axis_z_mm",
                    "roll" => "grid_axis_roll_deg",
                    "pitch" => "grid_axis_pitch_deg",
                    _ => "grid_axis_yaw_deg",
                };
                attributes.push((name, Numbers(values.clone())));
            }
        }
        if let Some(shard) = self.shard {
            let rows = self.row_range();
            attributes.push(("shard", Text(format!("{}/{}", shard.index, shard.count))));
            attributes.push((
                "shard_rows",
                Numbers(vec![rows.start as f64, rows.end as f64]),
            ));
        }
        attributes
    }

    /// A new HDF5 file of this map's layout and attributes (a segment, or the joined map).
    fn create_hdf5(
        &self,
        path: &Path,
        options: Hdf5Options,
        start_time: f64,
    ) -> Result<Hdf5Map, MapError> {
        Ok(Hdf5Map::create(
            path,
            &self.layout,
            self.source.len(),
            self.chunk_size,
            options,
            &self.hdf5_attributes(start_time),
        )?)
    }

    /// What the run reads, digested part by part (to say which part changed).
    fn digests(&self) -> Digests {
        Digests {
            study: digest(&[&self.study_text]),
            pose_list: self.inputs_digest.clone(),
            robot: digest(&[
                &crate::output::robot_show::to_toml(self.robot),
                self.mode.name(),
            ]),
            settings: digest(&[
                &format!("{:?}", self.settings),
                &format!("{:?}", self.layout),
                &format!("{:?} {:?} {:?}", self.csv, self.csv_part_rows, self.hdf5),
                &self.chunk_size.to_string(),
            ]),
        }
    }

    fn digest(&self) -> String {
        let d = self.digests();
        digest(&[&d.study, &d.pose_list, &d.robot, &d.settings])
    }

    fn write_checkpoint(&self, checkpoint: &Checkpoint) -> Result<(), MapError> {
        let path = self.output_folder().join(CHECKPOINT);
        let text = serde_json::to_string(checkpoint).expect("a checkpoint serialises");
        write_atomically(&path, &text)
    }

    /// Removes the HDF5 segment files in `folder` that `keep` does not name (left by a
    /// crash, or by an earlier run).
    fn remove_stray_segments(folder: &Path, keep: &[Segment]) {
        let Ok(entries) = std::fs::read_dir(folder) else {
            return;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with(SEGMENT_PREFIX) && !keep.iter().any(|s| s.file == name) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }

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

    /// Runs the sweep (or resumes a stopped one when `resume`); `progress` gets the rows
    /// written so far. A stop request ends it at a chunk boundary with a checkpoint.
    pub fn run(
        &self,
        resume: bool,
        estimate: &Estimate,
        stop: &AtomicBool,
        progress: impl FnMut(u64),
    ) -> Result<MapOutcome, MapError> {
        let folder = self.output_folder();
        let mut lock = lock_folder(&folder)?;
        let outcome = self.run_locked(resume, estimate, stop, progress, &mut lock);
        // A run refused before it started leaves the folder as it found it.
        if lock.is_some() && matches!(&outcome, Err(e) if !matches!(e, MapError::Resumable { .. }))
        {
            let _ = std::fs::remove_file(folder.join(LOCK));
        }
        outcome
    }

    fn run_locked(
        &self,
        resume: bool,
        estimate: &Estimate,
        stop: &AtomicBool,
        progress: impl FnMut(u64),
        lock: &mut Option<std::fs::File>,
    ) -> Result<MapOutcome, MapError> {
        let folder = self.output_folder();
        if !resume || folder.join(CHECKPOINT).exists() {
            return self.sweep_and_finish(resume, estimate, stop, progress, lock);
        }
        if self.outputs().iter().all(|f| f.exists()) || !Self::has_run_leftovers(&folder) {
            let outcome = self.already_complete(&folder);
            if outcome.is_ok() {
                let _ = std::fs::remove_file(folder.join(LOCK));
            }
            return outcome;
        }
        // Killed before its first checkpoint: nothing was finished, so it starts again.
        let mut outcome = self.sweep_and_finish(false, estimate, stop, progress, lock)?;
        outcome.warnings.insert(
            0,
            format!(
                "'{}' holds a run stopped before its first checkpoint: it started again from the beginning",
                folder.display()
            ),
        );
        Ok(outcome)
    }

    /// Whether `folder` is what a run leaves before its first checkpoint: empty (just
    /// created), or holding the temporary files a run writes before its outputs are
    /// complete (a `.….partial` file or an HDF5 segment).
    fn has_run_leftovers(folder: &Path) -> bool {
        let Ok(entries) = std::fs::read_dir(folder) else {
            return false;
        };
        let names: Vec<String> = entries
            .flatten()
            .map(|entry| entry.file_name().to_string_lossy().into_owned())
            .filter(|name| name != LOCK)
            .collect();
        names.is_empty()
            || names.iter().any(|name| {
                name.starts_with(SEGMENT_PREFIX)
                    || (name.starts_with('.') && name.ends_with(".partial"))
            })
    }

    fn sweep_and_finish(
        &self,
        resume: bool,
        estimate: &Estimate,
        stop: &AtomicBool,
        mut progress: impl FnMut(u64),
        lock: &mut Option<std::fs::File>,
    ) -> Result<MapOutcome, MapError> {
        let folder = self.output_folder();
        let checkpoint_path = folder.join(CHECKPOINT);
        let digest = self.digest();
        let chunks = self.chunk_range();
        let rows = self.row_range();
        let layout = &self.layout;
        let (mut csv, mut segments, mut summary, first_chunk, start_time) = if resume {
            let text =
                std::fs::read_to_string(&checkpoint_path).map_err(|_| MapError::NoCheckpoint {
                    folder: folder.clone(),
                })?;
            let saved: Checkpoint =
                serde_json::from_str(&text).map_err(|e| MapError::BadCheckpoint {
                    path: checkpoint_path.clone(),
                    message: e.to_string(),
                })?;
            if saved.digest != digest
                || saved.pose_count != self.source.len()
                || saved.chunk_size != self.chunk_size
                || saved.chunks != chunks
            {
                let what = if saved.digest != digest {
                    Digests::changed(saved.digests.as_ref(), &self.digests())
                } else {
                    "number of poses".into()
                };
                return Err(MapError::Changed { folder, what });
            }
            if !(chunks.start..=chunks.end).contains(&saved.next_chunk) {
                return Err(MapError::BadCheckpoint {
                    path: checkpoint_path.clone(),
                    message: format!(
                        "next_chunk {} lies outside this run's chunks {}..{}",
                        saved.next_chunk, chunks.start, chunks.end
                    ),
                });
            }
            if saved.finishing.is_some() && saved.next_chunk == chunks.end {
                return self
                    .finish_outputs(&folder, &saved, unix_now(), 0)
                    .map_err(|error| MapError::Resumable {
                        folder: folder.clone(),
                        error: Box::new(error),
                    });
            }
            let left =
                (chunks.end - saved.next_chunk) as f64 / (chunks.end - chunks.start).max(1) as f64;
            self.check_space(&folder, self.space_needed(estimate, left))?;
            let csv = match saved.csv {
                Some(at) => Some(
                    CsvMap::reopen(&folder, layout.clone(), self.part_rows(), at)
                        .map_err(io_error(&folder.join("map.csv")))?,
                ),
                None => None,
            };
            Self::remove_stray_segments(&folder, &saved.hdf5_segments);
            (
                csv,
                saved.hdf5_segments,
                saved.summary,
                saved.next_chunk,
                unix_now(),
            )
        } else {
            if !self.force {
                if checkpoint_path.exists() {
                    return Err(MapError::Stopped { folder });
                }
                if let Some(existing) = self.outputs().iter().find(|p| p.exists()) {
                    return Err(MapError::Exists {
                        path: existing.clone(),
                    });
                }
            }
            self.check_space(&folder, self.space_needed(estimate, 1.0))?;
            std::fs::create_dir_all(&folder).map_err(io_error(&folder))?;
            if lock.is_none() {
                *lock = lock_folder(&folder)?;
            }
            let _ = std::fs::remove_file(&checkpoint_path);
            let _ = std::fs::remove_file(folder.join(SHARD_RECORD));
            Self::remove_stray_segments(&folder, &[]);
            let csv = if self.csv {
                Some(
                    CsvMap::create(&folder, layout.clone(), self.part_rows())
                        .map_err(io_error(&folder.join("map.csv")))?,
                )
            } else {
                None
            };
            (
                csv,
                Vec::new(),
                self.fresh_summary(),
                chunks.start,
                unix_now(),
            )
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|e| MapError::Threads {
                threads: self.threads,
                message: e.to_string(),
            })?;
        let sweep = self.sweep(self.chunk_size);
        let hdf5_error_path = |path: &Path| {
            let path = path.to_path_buf();
            move |cause: std::io::Error| MapError::Io { path, cause }
        };
        let mut encoders: Vec<Option<Box<dyn ChunkEncoder>>> = Vec::new();
        encoders.push(csv.as_ref().and_then(|c| c.encoder()));
        encoders.push(self.hdf5.map(|o| {
            Box::new(Hdf5Encoder::new(
                layout,
                self.source.len(),
                self.chunk_size,
                o.deflate_level,
            )) as Box<dyn ChunkEncoder>
        }));
        // The HDF5 segment being written, and the chunk it starts at.
        let mut current: Option<(Hdf5Map, u64)> = None;
        let mut last_checkpoint = std::time::Instant::now();
        let checkpoint = |next_chunk: u64,
                          csv: &mut Option<CsvMap>,
                          current: &mut Option<(Hdf5Map, u64)>,
                          segments: &mut Vec<Segment>,
                          summary: &Summary|
         -> Result<(), MapError> {
            let csv_at = match csv.as_mut() {
                Some(csv) => Some(csv.checkpoint().map_err(io_error(&csv.current_path()))?),
                None => None,
            };
            if let Some((map, from)) = current.take() {
                let file = format!("{SEGMENT_PREFIX}{from:012}");
                map.close()?;
                segments.push(Segment {
                    file,
                    from,
                    to: next_chunk,
                });
            }
            self.write_checkpoint(&Checkpoint {
                digest: digest.clone(),
                pose_count: self.source.len(),
                chunk_size: self.chunk_size,
                chunks: chunks.clone(),
                next_chunk,
                csv: csv_at,
                hdf5_segments: segments.clone(),
                summary: summary.clone(),
                finishing: None,
                digests: Some(self.digests()),
            })
        };
        // A checkpoint before the first chunk, so a failure at any point can be resumed.
        checkpoint(first_chunk, &mut csv, &mut current, &mut segments, &summary)?;
        progress((first_chunk * self.chunk_size as u64).min(self.source.len()) - rows.start);
        let resumable_folder = folder.clone();
        let mut after_start = || -> Result<MapOutcome, MapError> {
            let next = sweep.stream(
                &pool,
                first_chunk..chunks.end,
                &encoders,
                |chunk, encoded| {
                    let k = chunk.first / self.chunk_size as u64;
                    let mut encoded = encoded.into_iter();
                    let (csv_bytes, h5_bytes) = (
                        encoded.next().unwrap_or_default(),
                        encoded.next().unwrap_or_default(),
                    );
                    summary
                        .write(&chunk, Vec::new())
                        .map_err(io_error(&folder))?;
                    if let Some(csv) = csv.as_mut() {
                        csv.write(&chunk, csv_bytes)
                            .map_err(io_error(&csv.current_path()))?;
                    }
                    if let Some(options) = self.hdf5 {
                        if current.is_none() {
                            let path = folder.join(format!("{SEGMENT_PREFIX}{k:012}"));
                            let map = self.create_hdf5(&path, options, start_time)?;
                            current = Some((map, k));
                        }
                        let (map, from) = current.as_mut().expect("opened above");
                        let path = folder.join(format!("{SEGMENT_PREFIX}{from:012}"));
                        map.write(&chunk, h5_bytes)
                            .map_err(hdf5_error_path(&path))?;
                    }
                    progress(chunk.first + chunk.poses.len() as u64 - rows.start);
                    let stopping = stop.load(Ordering::Relaxed);
                    let due = last_checkpoint.elapsed().as_secs_f64() >= self.checkpoint_seconds;
                    if (stopping || due) && k + 1 < chunks.end {
                        checkpoint(k + 1, &mut csv, &mut current, &mut segments, &summary)?;
                        last_checkpoint = std::time::Instant::now();
                    }
                    Ok::<_, MapError>(if stopping { Flow::Stop } else { Flow::Continue })
                },
            )?;
            if next < chunks.end {
                return Ok(MapOutcome {
                    end: SweepEnd::Stopped {
                        next: next * self.chunk_size as u64,
                    },
                    summary: summary.to_json(),
                    files: Vec::new(),
                    warnings: Vec::new(),
                    rows_evaluated: (next - first_chunk) * self.chunk_size as u64,
                    unchanged: false,
                });
            }
            // Complete. Every output is closed and a checkpoint says so before any gets
            // its final name, so a crash from here on resumes by finishing the names.
            let mut finished_segment = None;
            if self.hdf5.is_some() {
                let whole = segments.is_empty()
                    && current
                        .as_ref()
                        .is_some_and(|(_, from)| *from == chunks.start);
                if let Some((map, from)) = current.take() {
                    let file = format!("{SEGMENT_PREFIX}{from:012}");
                    if whole {
                        map.finish(rows.end - rows.start, &self.hdf5_finals(&summary))?;
                        finished_segment = Some(file);
                    } else {
                        map.close()?;
                        segments.push(Segment {
                            file,
                            from,
                            to: chunks.end,
                        });
                    }
                }
            }
            let csv_at = match csv.take() {
                Some(csv) => {
                    let path = csv.current_path();
                    Some(csv.close().map_err(io_error(&path))?)
                }
                None => None,
            };
            let finishing = Checkpoint {
                digest: digest.clone(),
                pose_count: self.source.len(),
                chunk_size: self.chunk_size,
                chunks: chunks.clone(),
                next_chunk: chunks.end,
                csv: csv_at,
                hdf5_segments: segments.clone(),
                summary: summary.clone(),
                finishing: Some(Finishing { finished_segment }),
                digests: Some(self.digests()),
            };
            self.write_checkpoint(&finishing)?;
            let evaluated =
                rows.end - (first_chunk * self.chunk_size as u64).min(self.source.len());
            self.finish_outputs(&folder, &finishing, start_time, evaluated)
        };
        after_start().map_err(|error| MapError::Resumable {
            folder: resumable_folder,
            error: Box::new(error),
        })
    }

    /// The attributes only a complete map has.
    fn hdf5_finals(&self, summary: &Summary) -> [(&'static str, AttributeValue); 1] {
        let reachable = summary.to_json()["reachable"].as_u64().unwrap_or(0);
        [("reachable_count", AttributeValue::Integer(reachable))]
    }

    /// Gives every output of a finished run its final name, from its finishing checkpoint,
    /// then writes the summary and the study and removes the checkpoint. Safe to repeat
    /// after a crash at any step: a file is renamed only while its temporary name exists,
    /// and segments are removed only once `map.h5` holds them.
    fn finish_outputs(
        &self,
        folder: &Path,
        saved: &Checkpoint,
        start_time: f64,
        rows_evaluated: u64,
    ) -> Result<MapOutcome, MapError> {
        let rows = self.row_range();
        let summary_json = saved.summary.to_json();
        let mut files = Vec::new();
        if let Some(options) = self.hdf5 {
            let h5_path = folder.join("map.h5");
            let finished = saved
                .finishing
                .as_ref()
                .and_then(|f| f.finished_segment.as_ref());
            match finished {
                Some(file) => {
                    let segment = folder.join(file);
                    if segment.exists() {
                        std::fs::rename(&segment, &h5_path).map_err(io_error(&h5_path))?;
                    }
                }
                // A missing segment was removed after the join was renamed: done.
                None if saved
                    .hdf5_segments
                    .iter()
                    .all(|s| folder.join(&s.file).exists()) =>
                {
                    let mut joined = self.create_hdf5(&partial(&h5_path), options, start_time)?;
                    for segment in &saved.hdf5_segments {
                        joined
                            .copy_chunks(&folder.join(&segment.file), segment.from..segment.to)?;
                    }
                    joined.finish(rows.end - rows.start, &self.hdf5_finals(&saved.summary))?;
                    std::fs::rename(partial(&h5_path), &h5_path).map_err(io_error(&h5_path))?;
                }
                None => {}
            }
            for segment in &saved.hdf5_segments {
                let _ = std::fs::remove_file(folder.join(&segment.file));
            }
            if !h5_path.exists() {
                return Err(MapError::Io {
                    path: h5_path,
                    cause: std::io::Error::new(
                        std::io::ErrorKind::NotFound,
                        "neither the map nor the segments it is joined from are there",
                    ),
                });
            }
            files.push(h5_path);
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
                rows: rows.clone(),
                start_time_unix_s: start_time,
                summary: saved.summary.clone(),
            };
            let path = folder.join(SHARD_RECORD);
            write_atomically(&path, &serde_json::to_string(&record).expect("JSON"))?;
            files.push(path);
        }
        files.extend(self.write_summary_and_study(folder, &summary_json)?);
        let _ = std::fs::remove_file(folder.join(CHECKPOINT));
        let _ = std::fs::remove_file(folder.join(LOCK));
        Ok(MapOutcome {
            end: SweepEnd::Complete,
            warnings: self.warnings(&summary_json),
            summary: summary_json,
            files,
            rows_evaluated,
            unchanged: false,
        })
    }

    fn write_summary_and_study(
        &self,
        folder: &Path,
        summary: &serde_json::Value,
    ) -> Result<Vec<PathBuf>, MapError> {
        let mut files = Vec::new();
        for (name, text) in [
            (
                "summary.json",
                serde_json::to_string_pretty(summary).expect("JSON") + "\n",
            ),
            ("study.toml", self.study_text.clone()),
        ] {
            let path = folder.join(name);
            write_atomically(&path, &text)?;
            files.push(path);
        }
        Ok(files)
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
    fn warnings(&self, summary: &serde_json::Value) -> Vec<String> {
        let mut warnings = Vec::new();
        let rows = self.row_range().end - self.row_range().start;
        if rows > 0 && summary["reachable"].as_u64() == Some(0) {
            warnings.push(format!(
                "no {} of this study is reachable: check the robot's ranges and the sampled region (`hexamap robot show`, and `hexamap pose` at one of the poses)",
                if self.orientations.is_some() { "position" } else { "pose" }
            ));
        }
        warnings
    }

    /// Joins the finished shards in `shard-i-of-N/` folders of the study's output folder
    /// into the outputs one unsharded run writes (identical CSV bytes, identical HDF5
    /// datasets, the same summary). The shard folders are left as they are.
    pub fn merge(&self) -> Result<MapOutcome, MapError> {
        let folder = self.folder.clone();
        let fail = |message: String| MapError::Merge {
            folder: folder.clone(),
            message,
        };
        let mut counts: Vec<u64> = std::fs::read_dir(&folder)
            .map_err(io_error(&folder))?
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let rest = name.strip_prefix("shard-")?;
                rest.split_once("-of-")?.1.parse().ok()
            })
            .collect();
        counts.sort_unstable();
        counts.dedup();
        let count = match counts.as_slice() {
            [n] => *n,
            [] => {
                return Err(fail(
                    "no shard folders (shard-i-of-N): run `hexamap map <study> --shard i/N` for every i first".into(),
                ));
            }
            many => {
                return Err(fail(format!(
                    "shard folders of different splits ({many:?} shards): keep the folders of one split only"
                )));
            }
        };
        let digest = self.digest();
        let mut records = Vec::new();
        for index in 1..=count {
            let shard = Shard { index, count };
            let path = folder.join(shard.folder_name()).join(SHARD_RECORD);
            let text = std::fs::read_to_string(&path).map_err(|_| {
                fail(format!(
                    "shard {index} of {count} is missing or unfinished (no {}): run or resume `hexamap map <study> --shard {index}/{count}`",
                    path.display()
                ))
            })?;
            let record: ShardRecord = serde_json::from_str(&text)
                .map_err(|e| fail(format!("{} cannot be read ({e})", path.display())))?;
            if record.digest != digest
                || record.pose_count != self.source.len()
                || record.chunk_size != self.chunk_size
            {
                return Err(fail(format!(
                    "shard {index} of {count} was run with another study, robot or settings: rerun it with --force"
                )));
            }
            let expected = shard.chunks(self.source.len().div_ceil(self.chunk_size as u64));
            if record.chunks != expected {
                return Err(fail(format!(
                    "shard {index} of {count} holds chunks {:?}, not {expected:?}",
                    record.chunks
                )));
            }
            records.push((shard, record));
        }
        let unsharded = MapJob {
            shard: None,
            ..self.clone_settings()
        };
        if !self.force
            && let Some(existing) = unsharded.outputs().iter().find(|p| p.exists())
        {
            return Err(MapError::Exists {
                path: existing.clone(),
            });
        }
        let mut summary = records[0].1.summary.clone();
        for (_, record) in &records[1..] {
            summary.merge(&record.summary);
        }
        let summary_json = summary.to_json();
        let reachable = summary_json["reachable"].as_u64().unwrap_or(0);
        let mut files = Vec::new();
        if let Some(options) = self.hdf5 {
            let h5_path = folder.join("map.h5");
            let start = records
                .iter()
                .map(|(_, r)| r.start_time_unix_s)
                .fold(f64::INFINITY, f64::min);
            let mut joined = unsharded.create_hdf5(&partial(&h5_path), options, start)?;
            for (shard, record) in &records {
                let part = folder.join(shard.folder_name()).join("map.h5");
                joined.copy_chunks(&part, record.chunks.clone())?;
            }
            joined.finish(
                self.source.len(),
                &[
                    ("reachable_count", AttributeValue::Integer(reachable)),
                    ("merged_from_shards", AttributeValue::Integer(count)),
                ],
            )?;
            std::fs::rename(partial(&h5_path), &h5_path).map_err(io_error(&h5_path))?;
            files.push(h5_path);
        }
        if self.csv {
            let mut csv = CsvMap::create(&folder, self.layout.clone(), self.csv_part_rows)
                .map_err(io_error(&folder.join("map.csv")))?;
            for (shard, _) in &records {
                let part = folder.join(shard.folder_name()).join("map.csv");
                append_csv_body(&part, &mut csv).map_err(io_error(&part))?;
            }
            files.extend(csv.finish().map_err(io_error(&folder.join("map.csv")))?);
        }
        files.extend(unsharded.write_summary_and_study(&folder, &summary_json)?);
        Ok(MapOutcome {
            end: SweepEnd::Complete,
            warnings: unsharded.warnings(&summary_json),
            summary: summary_json,
            files,
            rows_evaluated: 0,
            unchanged: false,
        })
    }

    /// A copy of this job's settings (the borrowed parts shared).
    fn clone_settings(&self) -> MapJob<'_> {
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
            study_text: self.study_text.clone(),
            inputs_digest: self.inputs_digest.clone(),
            threads: self.threads,
            chunk_size: self.chunk_size,
            force: self.force,
            checkpoint_seconds: self.checkpoint_seconds,
            shard: self.shard,
        }
    }
}

/// Appends the data rows of the CSV map at `path` (everything after its header line).
fn append_csv_body(path: &Path, csv: &mut CsvMap) -> std::io::Result<()> {
    use std::io::Read;
    let mut file = std::io::BufReader::with_capacity(1 << 20, std::fs::File::open(path)?);
    let mut header = Vec::new();
    std::io::BufRead::read_until(&mut file, b'\n', &mut header)?;
    let mut block = vec![0u8; 8 << 20];
    let mut carry: Vec<u8> = Vec::new();
    loop {
        let n = file.read(&mut block)?;
        if n == 0 {
            break;
        }
        carry.extend_from_slice(&block[..n]);
        // Whole rows only; the rest waits for the next block.
        if let Some(last) = carry.iter().rposition(|&b| b == b'\n') {
            let rows = carry[..=last].iter().filter(|&&b| b == b'\n').count() as u64;
            csv.write_rows(&carry[..=last], rows)?;
            carry.drain(..=last);
        }
    }
    if !carry.is_empty() {
        return Err(std::io::Error::other(format!(
            "'{}' ends in the middle of a row: rerun that shard",
            path.display()
        )));
    }
    Ok(())
}

impl PoseSource for crate::sampling::Sampler {
    fn len(&self) -> u64 {
        crate::sampling::Sampler::len(self)
    }
    fn pose(&self, index: u64) -> crate::kinematics::Pose {
        crate::sampling::Sampler::pose(self, index)
    }
}
