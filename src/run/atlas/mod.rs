//! Singularity atlas (docs/model.md#atlas): every grid (or path) edge across which `det_jx`
//! changes sign (type II, parallel), a chain's `ti_j` changes sign (type I, serial, chain
//! j) or reachability changes (the workspace boundary), refined along the edge to a
//! tolerance in mm and degrees; type III where det_jx_n and some ti vanish together.
//!
//! Memory does not grow with the grid: node values are evaluated one slab at a time
//! (all nodes with the same index on the first, slowest axis), keeping two slabs; the
//! edges whose lower node lies in the older slab are then refined in parallel. Crossings
//! come out sorted by edge (lower node index, then axis, then II before I by chain), so
//! the files are the same for any thread count.
//!
//! Refinement works on the edge parameter t in [0, 1] (t = 0 at the lower node), with
//! the pose interpolated linearly in the six coordinates. Sign changes of det_jx and
//! ti_j are refined by the Illinois variant of regula falsi, which keeps the sign
//! bracket, with a bisection step whenever the bracket fails to halve in three steps;
//! the boundary by bisection on reachability. Both stop when the bracket is within the
//! tolerance in every coordinate that varies along the edge, or, marked `converged = 0`,
//! when it no longer shrinks in floating point (a tolerance finer than the floats can
//! resolve along that edge: 1e-15 mm, an edge of 1e10 mm, coordinates near 1e308).

mod estimate;
mod job;
mod refine;
mod tables;

pub use estimate::AtlasEstimate;
pub use job::{Atlas, AtlasError, AtlasJob, BandCounts, BandNode, Crossing, CrossingType};
use job::{DET_POSITIVE, REACHABLE, Task, node_bits, ti_min_abs};
use refine::{along, bisect, excess, illinois, parameter_tolerance, probe, reachability, vanishes};
pub use tables::{
    BAND_HEADER, band_header, band_rows, band_table, csv_text, summary_json, table, write_hdf5,
};

use crate::kinematics::Pose;
use crate::metrics::{MetricSettings, evaluate, evaluate_batch};
use crate::output::folder::{Job, OutputFolder};
use crate::output::hdf5::AttributeValue;
use crate::robot::CHAINS;
use crate::sampling::Sampler;
use rayon::prelude::*;
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

impl AtlasJob<'_> {
    /// The axes, their strides and the shape of the node array.
    fn layout(&self) -> (Vec<String>, Vec<usize>) {
        match self.sampler {
            Sampler::Grid(g) => (
                g.axes().iter().map(|a| a.name().to_string()).collect(),
                g.shape(),
            ),
            _ => (vec!["path".to_string()], vec![self.sampler.len() as usize]),
        }
    }

    /// The nodes of a slab (a path is one slab), and the bytes the run holds for them at
    /// its peak: a byte a node for the previous slab and twice that for the one being
    /// evaluated (its pieces, then the joined slab), and each piece's header.
    fn slab_memory(&self) -> (u64, u64) {
        let (_, shape) = self.layout();
        let slab = shape
            .iter()
            .skip(1)
            .fold(1u64, |p, &n| p.saturating_mul(n as u64));
        let slab = if shape.len() >= 2 {
            slab
        } else {
            self.sampler.len()
        };
        let pieces = slab.div_ceil(SLAB_PIECE);
        let piece_header = std::mem::size_of::<(Vec<u8>, u64, Vec<BandNode>)>() as u64;
        (
            slab,
            slab.saturating_mul(3).saturating_add(pieces * piece_header),
        )
    }

    /// Refuses, before anything is allocated, a run whose slabs would not fit in half the
    /// memory available (`limit` bytes): it would abort mid-run otherwise.
    fn check_memory(&self, limit: u64) -> Result<(), AtlasError> {
        let (slab, needed) = self.slab_memory();
        if needed <= limit {
            return Ok(());
        }
        let (axes, _) = self.layout();
        let (what, fix) = if axes.len() >= 2 {
            (
                format!(
                    "a slab: every node with one value of `{}`, {} slabs",
                    axes[0],
                    self.sampler.len() / slab.max(1)
                ),
                format!(
                    "use fewer steps on the axes after the first ({}), or put the longest axis first",
                    axes[1..]
                        .iter()
                        .map(|a| format!("`{a}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        } else {
            (
                format!("the whole path of {} points", self.sampler.len()),
                "use fewer `points`, or split the path into several studies".to_string(),
            )
        };
        Err(AtlasError::Memory {
            slab,
            what,
            needed,
            limit,
            fix,
        })
    }

    fn refine(&self, node: u64, axis: usize, neighbour: u64, task: Task) -> Crossing {
        let a = self.sampler.pose(node).coordinates();
        let b = self.sampler.pose(neighbour).coordinates();
        let dt = parameter_tolerance(&a, &b, self.tolerances);
        let length = self.settings.length;
        let q = |t: f64| probe(self.robot, &along(&a, &b, t), self.mode, length);
        let metrics_at = |pose: &Pose| evaluate(self.robot, pose, self.mode, &self.settings).ok();
        match task {
            Task::Det | Task::Ti(_) => {
                let pick = |v: (f64, [f64; 6])| match task {
                    Task::Ti(j) => v.1[j],
                    _ => v.0,
                };
                // The end values: the same computation as the node's (same sign).
                let (fa, fb) = (q(0.0).map(pick), q(1.0).map(pick));
                let (t, converged) = match (fa, fb) {
                    (Some(fa), Some(fb)) => illinois(|t| q(t).map(pick), fa, fb, dt),
                    _ => (0.5, false),
                };
                let pose = along(&a, &b, t);
                let at = q(t);
                let (kind, chain, quantity, value) = match task {
                    Task::Ti(j) => {
                        let both = vanishes(|s| q(s).map(|v| v.0), t, dt);
                        (
                            if both {
                                CrossingType::Both
                            } else {
                                CrossingType::Serial
                            },
                            Some(j + 1),
                            format!("ti{}", j + 1),
                            at.map_or(f64::NAN, |v| v.1[j]),
                        )
                    }
                    _ => {
                        let both = (0..CHAINS).any(|j| vanishes(|s| q(s).map(|v| v.1[j]), t, dt));
                        (
                            if both {
                                CrossingType::Both
                            } else {
                                CrossingType::Parallel
                            },
                            None,
                            "det_jx_n".to_string(),
                            at.map_or(f64::NAN, |v| v.0),
                        )
                    }
                };
                Crossing {
                    node,
                    axis,
                    neighbour,
                    kind,
                    chain,
                    limit: None,
                    quantity,
                    value,
                    metrics: metrics_at(&pose),
                    pose,
                    converged,
                }
            }
            Task::Boundary { reachable_at_node } => {
                // Bisection on reachability: `inside` reachable, `outside` not.
                let (inside, outside) = if reachable_at_node {
                    (0.0f64, 1.0f64)
                } else {
                    (1.0, 0.0)
                };
                let reachable = |t: f64| reachability(self.robot, &along(&a, &b, t), self.mode);
                let why = reachable(outside).expect_err("the unreachable end of a boundary edge");
                let (inside, why, converged) = bisect(reachable, inside, outside, why, dt);
                let pose = along(&a, &b, inside);
                let (quantity, value) = excess(&why);
                Crossing {
                    node,
                    axis,
                    neighbour,
                    kind: CrossingType::Boundary,
                    chain: Some(why.chain()),
                    limit: Some(why.status()),
                    quantity: quantity.to_string(),
                    value,
                    metrics: metrics_at(&pose),
                    pose,
                    converged,
                }
            }
        }
    }

    /// Evaluates nodes `range` in parallel: their bits, and the near-singular ones.
    fn slab(&self, range: std::ops::Range<u64>) -> (Vec<u8>, u64, Vec<BandNode>) {
        const PIECE: u64 = SLAB_PIECE;
        let pieces = (range.end - range.start).div_ceil(PIECE);
        let th = self.settings.thresholds;
        let parts: Vec<(Vec<u8>, u64, Vec<BandNode>)> = (0..pieces)
            .into_par_iter()
            .map(|p| {
                let start = range.start + p * PIECE;
                let end = (start + PIECE).min(range.end);
                let poses: Vec<Pose> = (start..end).map(|i| self.sampler.pose(i)).collect();
                let mut results = Vec::new();
                evaluate_batch(self.robot, &poses, self.mode, &self.settings, &mut results);
                let bits: Vec<u8> = results.iter().map(node_bits).collect();
                let reachable = results.iter().filter(|r| r.is_ok()).count() as u64;
                let band = results
                    .iter()
                    .zip(&poses)
                    .enumerate()
                    .filter_map(|(k, (r, pose))| band_node(start + k as u64, pose, r, &th))
                    .collect();
                (bits, reachable, band)
            })
            .collect();
        let mut bits = Vec::with_capacity((range.end - range.start) as usize);
        let mut reachable = 0;
        let mut band = Vec::new();
        for (b, r, n) in parts {
            bits.extend(b);
            reachable += r;
            band.extend(n);
        }
        (bits, reachable, band)
    }

    /// Runs the atlas; `band_sink` receives the near-singular nodes in index order, one
    /// slab at a time; `progress` the number of nodes whose edges are refined.
    pub fn run(
        &self,
        mut band_sink: impl FnMut(&[BandNode]) -> Result<(), AtlasError>,
        progress: &mut (dyn FnMut(u64) + Send),
        stop: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Atlas, AtlasError> {
        let (axes, shape) = self.layout();
        let d = shape.len();
        let total = self.sampler.len();
        let strides = estimate::strides(&shape);
        // Slabs along the first axis when there are two or more; a line is one slab.
        let slab_len = if d >= 2 { strides[0] } else { total };
        let slabs = total / slab_len;
        let inner_axes = if d >= 2 { 1..d } else { 0..d };
        let mut atlas = Atlas {
            axes,
            shape: shape.clone(),
            crossings: Vec::new(),
            nodes: total,
            reachable: 0,
            edges: 0,
            band: BandCounts::default(),
            seconds_nodes: 0.0,
            seconds_refining: 0.0,
        };
        let mut previous: Option<Vec<u8>> = None;
        for s in 0..=slabs {
            let clock = std::time::Instant::now();
            let current = if s < slabs {
                let range = s * slab_len..(s + 1) * slab_len;
                let (bits, reachable, band) = self.slab_in_steps(range, progress, stop)?;
                atlas.reachable += reachable;
                for n in &band {
                    atlas.band.det += u64::from(n.flags[0]);
                    atlas.band.ti += u64::from(n.flags[1]);
                    atlas.band.cond += u64::from(n.flags[2]);
                    atlas.band.any += 1;
                }
                Some((bits, band))
            } else {
                None
            };
            atlas.seconds_nodes += clock.elapsed().as_secs_f64();
            if let Some((_, band)) = &current {
                band_sink(band)?;
            }
            let clock = std::time::Instant::now();
            let Some(prev) = &previous else {
                previous = current.map(|c| c.0);
                continue;
            };
            // Edges whose lower node lies in the previous slab, sorted by node then axis.
            let base = (s - 1) * slab_len;
            let mut tasks = Vec::new();
            for (k, &bits) in prev.iter().enumerate() {
                let node = base + k as u64;
                let mut consider = |axis: usize, neighbour: u64, other: u8| {
                    atlas.edges += 1;
                    edge_tasks(bits, other, |task| {
                        tasks.push((node, axis, neighbour, task))
                    });
                };
                if d >= 2
                    && let Some((cur, _)) = &current
                {
                    consider(0, node + slab_len, cur[k]);
                }
                for axis in inner_axes.clone() {
                    let position = (node / strides[axis]) % shape[axis] as u64;
                    if position + 1 < shape[axis] as u64 {
                        let neighbour = node + strides[axis];
                        consider(axis, neighbour, prev[(neighbour - base) as usize]);
                    }
                }
            }
            // In steps, with the stop request looked at between two: a slab crossed by a
            // surface along its length can hold millions of edges to refine.
            let step = REFINE_STEP * rayon::current_num_threads();
            for part in tasks.chunks(step) {
                if stop.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                    return Err(AtlasError::Stopped {
                        nodes: (s * slab_len).min(total),
                        total,
                    });
                }
                let refined: Vec<Crossing> = part
                    .par_iter()
                    .map(|&(node, axis, neighbour, task)| self.refine(node, axis, neighbour, task))
                    .collect();
                atlas.crossings.extend(refined);
            }
            atlas.seconds_refining += clock.elapsed().as_secs_f64();
            previous = current.map(|c| c.0);
        }
        progress(total);
        Ok(atlas)
    }

    /// [`Self::slab`] of `range` in steps of a few pieces a thread, telling `progress`
    /// the nodes evaluated after each and stopping between two when `stop` is set: a
    /// slab of millions of nodes would keep both waiting for minutes.
    fn slab_in_steps(
        &self,
        range: std::ops::Range<u64>,
        progress: &mut (dyn FnMut(u64) + Send),
        stop: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<(Vec<u8>, u64, Vec<BandNode>), AtlasError> {
        let step = SLAB_PIECE * 4 * rayon::current_num_threads() as u64;
        let mut bits = Vec::with_capacity((range.end - range.start) as usize);
        let (mut reachable, mut band) = (0, Vec::new());
        let mut start = range.start;
        while start < range.end {
            if stop.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                return Err(AtlasError::Stopped {
                    nodes: start,
                    total: self.sampler.len(),
                });
            }
            let end = (start + step).min(range.end);
            let (b, r, n) = self.slab(start..end);
            bits.extend(b);
            reachable += r;
            band.extend(n);
            progress(end);
            start = end;
        }
        Ok((bits, reachable, band))
    }
}

/// Nodes evaluated as one task of a slab.
const SLAB_PIECE: u64 = 2048;

/// Edges refined a thread between two looks at the stop request (tens of microseconds
/// each).
const REFINE_STEP: usize = 4096;

/// The refinements an edge between nodes of `bits` and `other` needs, in the files'
/// order: det_jx, then ti_j by chain, when both ends are reachable; the boundary when
/// one is.
fn edge_tasks(bits: u8, other: u8, mut task: impl FnMut(Task)) {
    let (ra, rb) = (bits & REACHABLE != 0, other & REACHABLE != 0);
    if ra && rb {
        if (bits ^ other) & DET_POSITIVE != 0 {
            task(Task::Det);
        }
        for j in 0..CHAINS {
            if (bits ^ other) & (1 << j) != 0 {
                task(Task::Ti(j));
            }
        }
    } else if ra != rb {
        task(Task::Boundary {
            reachable_at_node: ra,
        });
    }
}

/// Node `node` at `pose` as a row of the band, when it is near a singularity by one of
/// the study's thresholds.
fn band_node(
    node: u64,
    pose: &Pose,
    result: &crate::metrics::PoseResult,
    th: &crate::metrics::Thresholds,
) -> Option<BandNode> {
    let m = result.as_ref().ok()?;
    let ti = ti_min_abs(&m.ti);
    let flags = [
        m.det_jx_n.abs() < th.det_jx_n,
        ti < th.ti,
        m.cond > th.cond || m.cond.is_nan(),
    ];
    flags.iter().any(|f| *f).then_some(BandNode {
        node,
        pose: *pose,
        det_jx_n: m.det_jx_n,
        ti_min_abs: ti,
        cond: m.cond,
        flags,
    })
}

/// The memory an atlas may hold: half of what `/proc/meminfo` says is available (the
/// rest for its crossings, the band and other programs), or 4 GB where it cannot be read.
pub fn memory_limit() -> u64 {
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib.saturating_mul(1024))
        })
        .unwrap_or(8_000_000_000);
    available / 2
}

/// Options of [`run_study`].
#[derive(Debug, Clone, Default)]
pub struct AtlasOptions {
    pub folder: Option<PathBuf>,
    pub threads: Option<usize>,
    pub formats: Option<Vec<crate::output::format::Format>>,
    pub force: bool,
    /// Checked between slabs: when set, the run stops and writes nothing.
    pub stop: Option<&'static std::sync::atomic::AtomicBool>,
}

/// The files an atlas of `study` writes into `folder`.
pub fn outputs(folder: &Path, hdf5: bool) -> Vec<PathBuf> {
    let mut files = vec![
        folder.join("atlas.csv"),
        folder.join("atlas-band.csv"),
        folder.join("atlas-summary.json"),
    ];
    if hdf5 {
        files.push(folder.join("atlas.h5"));
    }
    files
}

/// The job of `study`, once it is known to be an atlas that fits in memory.
fn checked_job(study: &crate::input::study::Study) -> Result<AtlasJob<'_>, AtlasError> {
    if !matches!(study.sampler, Sampler::Grid(_) | Sampler::Path(_)) {
        return Err(AtlasError::Sampler {
            kind: study.sampler.kind(),
        });
    }
    if study.orientations.is_some() {
        return Err(AtlasError::Reduced);
    }
    let job = atlas_job(study);
    job.check_memory(memory_limit())?;
    Ok(job)
}

impl AtlasOptions {
    /// The folder the atlas of `study` writes.
    pub fn folder_of(&self, study: &crate::input::study::Study) -> PathBuf {
        self.folder.clone().unwrap_or_else(|| study.folder.clone())
    }

    /// Whether it writes atlas.h5.
    fn hdf5(&self, study: &crate::input::study::Study) -> bool {
        let formats = self.formats.as_ref().unwrap_or(&study.formats);
        formats.contains(&crate::output::format::Format::Hdf5)
    }

    /// The worker threads: as asked, or one per core.
    fn thread_count(&self) -> usize {
        self.threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

/// What the atlas of `study` is expected to take (well under a second of sampling),
/// once `study` is known to be an atlas that fits in memory. Writes nothing.
pub fn estimate_study(
    study: &crate::input::study::Study,
    options: &AtlasOptions,
) -> Result<AtlasEstimate, AtlasError> {
    let job = checked_job(study)?;
    Ok(job.estimate(options.thread_count(), options.hdf5(study)))
}

/// Runs the atlas of `study` and writes its files (under temporary names, renamed when
/// complete), telling `progress` the nodes done. Refuses, before it writes anything, a
/// run whose `estimate`d files would not fit on the disk. Returns the atlas, its summary
/// and the files written.
pub fn run_study(
    study: &crate::input::study::Study,
    options: &AtlasOptions,
    estimate: &AtlasEstimate,
    progress: &mut (dyn FnMut(u64) + Send),
) -> Result<(Atlas, Value, Vec<PathBuf>), AtlasError> {
    let job = checked_job(study)?;
    let folder = options.folder_of(study);
    let hdf5 = options.hdf5(study);
    let files = outputs(&folder, hdf5);
    OutputFolder::refuse_existing(&files, options.force)?;
    let limit = memory_limit();
    if estimate.memory > limit {
        return Err(AtlasError::CrossingMemory {
            crossings: estimate.crossings,
            needed: estimate.memory,
            limit,
        });
    }
    check_space(&folder, estimate, &files)?;
    // The folder's lock, as a map run takes it: a second run into it is refused.
    let mut out = OutputFolder::new(&folder);
    out.lock()?;
    out.create()?;
    out.lock()?;
    let written = write_atlas(study, &job, &files, hdf5, &out, options, progress);
    out.remove_lock_file();
    written
}

/// Evaluates the atlas of `job` and writes `files` into `out`, locked: what an earlier
/// atlas left there removed first (only its temporary files unless forced).
fn write_atlas(
    study: &crate::input::study::Study,
    job: &AtlasJob,
    files: &[PathBuf],
    hdf5: bool,
    out: &OutputFolder,
    options: &AtlasOptions,
    progress: &mut (dyn FnMut(u64) + Send),
) -> Result<(Atlas, Value, Vec<PathBuf>), AtlasError> {
    OutputFolder::remove_files(&out.replaced_by(Job::Atlas, options.force))?;
    let folder = out.path();
    let atlas = evaluate_and_write_band(job, folder, options, progress)?;
    let summary = summary_json(&atlas, job, &study.name);
    let write = |path: &Path, text: &str| -> Result<(), AtlasError> {
        std::fs::write(OutputFolder::temporary(path), text).map_err(write_error(path))
    };
    let csv_path = folder.join("atlas.csv");
    write(&csv_path, &csv_text(&atlas))?;
    let summary_path = folder.join("atlas-summary.json");
    let mut summary_text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    summary_text.push('\n');
    write(&summary_path, &summary_text)?;
    if hdf5 {
        let path = folder.join("atlas.h5");
        let attributes = hdf5_attributes(study, &atlas, &summary);
        write_hdf5(&atlas, &OutputFolder::temporary(&path), &attributes).map_err(|e| {
            AtlasError::Write {
                path: path.clone(),
                cause: e.to_string(),
            }
        })?;
    }
    for file in files {
        OutputFolder::put_in_place(file)?;
    }
    Ok((atlas, summary, files.to_vec()))
}

/// Refuses an atlas into `folder` whose files, as `estimate`d, would not fit in the free
/// space there and what its earlier `files` (replaced when forced) hold.
fn check_space(
    folder: &Path,
    estimate: &AtlasEstimate,
    files: &[PathBuf],
) -> Result<(), AtlasError> {
    let (probe, available) =
        crate::run::map::free_space(folder).map_err(|e| AtlasError::Write {
            path: folder.to_path_buf(),
            cause: e.to_string(),
        })?;
    let replaced: u64 = files
        .iter()
        .filter_map(|f| std::fs::metadata(f).ok())
        .map(|m| m.len())
        .sum();
    let needed = estimate.space_needed();
    if crate::run::map::fits(needed, available.saturating_add(replaced)) {
        return Ok(());
    }
    Err(AtlasError::DiskFull {
        folder: probe,
        needed,
        available,
    })
}

/// The error of writing `path`.
fn write_error(path: &Path) -> impl FnOnce(std::io::Error) -> AtlasError {
    let path = path.to_path_buf();
    move |e: std::io::Error| AtlasError::Write {
        path,
        cause: e.to_string(),
    }
}

/// The job of `study`.
fn atlas_job(study: &crate::input::study::Study) -> AtlasJob<'_> {
    AtlasJob {
        robot: &study.robot,
        mode: study.mode,
        // The atlas reads kinematic metrics only: a map study's [dynamics] would cost
        // Newton-Euler runs at every node for nothing.
        settings: MetricSettings {
            dynamics: None,
            ..study.settings
        },
        sampler: &study.sampler,
        tolerances: study.atlas,
    }
}

/// Runs `job` on its own pool of `options.threads`, writing `atlas-band.csv` (under its
/// temporary name) as the slabs come.
fn evaluate_and_write_band(
    job: &AtlasJob,
    folder: &Path,
    options: &AtlasOptions,
    progress: &mut (dyn FnMut(u64) + Send),
) -> Result<Atlas, AtlasError> {
    let threads = options.thread_count();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| AtlasError::Write {
            path: folder.to_path_buf(),
            cause: format!("starting {threads} threads: {e}"),
        })?;
    let band_path = folder.join("atlas-band.csv");
    let band_partial = OutputFolder::temporary(&band_path);
    let mut band_file = std::io::BufWriter::new(
        std::fs::File::create(&band_partial).map_err(write_error(&band_path))?,
    );
    band_file
        .write_all(BAND_HEADER.as_bytes())
        .map_err(write_error(&band_path))?;
    let atlas = pool.install(|| {
        job.run(
            |nodes| {
                band_file
                    .write_all(band_rows(nodes).as_bytes())
                    .map_err(write_error(&band_path))
            },
            progress,
            options.stop,
        )
    });
    let atlas = match atlas {
        Ok(atlas) => atlas,
        Err(e) => {
            drop(band_file);
            let _ = std::fs::remove_file(&band_partial);
            return Err(e);
        }
    };
    band_file
        .into_inner()
        .map_err(|e| write_error(&band_path)(e.into_error()))?
        .sync_all()
        .map_err(write_error(&band_path))?;
    Ok(atlas)
}

/// The attributes of `atlas.h5`.
fn hdf5_attributes(
    study: &crate::input::study::Study,
    atlas: &Atlas,
    summary: &Value,
) -> Vec<(&'static str, AttributeValue)> {
    use AttributeValue::{Integer, Number, Numbers, Text};
    let count = |kind: &str| Integer(summary["per_type"][kind].as_u64().unwrap_or(0));
    vec![
        ("study_toml", Text(study.text.clone())),
        ("robot", Text(study.robot.name.clone())),
        (
            "robot_toml",
            Text(crate::output::robot_show::to_toml(&study.robot)),
        ),
        ("working_mode", Text(study.mode.name().to_string())),
        ("axes", Text(atlas.axes.join(","))),
        ("characteristic_length_m", Number(study.settings.length)),
        (
            "band",
            Numbers(vec![study.settings.band.low, study.settings.band.high]),
        ),
        ("tolerance_mm", Number(study.atlas.mm)),
        ("tolerance_deg", Number(study.atlas.deg)),
        ("crossing_count", Integer(atlas.crossings.len() as u64)),
        ("type_II_count", count("II")),
        ("type_I_count", count("I")),
        ("type_III_count", count("III")),
        ("boundary_count", count("boundary")),
        (
            "hexamap_version",
            Text(env!("CARGO_PKG_VERSION").to_string()),
        ),
        (
            "git_revision",
            Text(env!("HEXAMAP_GIT_REVISION").to_string()),
        ),
    ]
}
