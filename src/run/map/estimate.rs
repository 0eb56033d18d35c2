//! What a map run is expected to take, before anything is written: its output size and
//! run time scaled up from a sample of its rows; whether that fits on the disk; and the
//! sizes and durations as people read them.

use crate::metrics::reduced::OrientationSet;
use crate::output::Layout;
use crate::output::chunk::{Chunk, ChunkEncoder};
use crate::output::hdf5::{Hdf5Encoder, Hdf5Options};
use crate::run::sweep::Sweep;
use std::ops::Range;
use std::path::{Path, PathBuf};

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
    /// The share of the run's work done at the end of each of [`WORK_PARTS`] equal parts
    /// of its rows (the last is 1): rows differ in cost (an unreachable pose costs a
    /// fraction of a reachable one), so a progress ETA that assumed them equal said 43 min
    /// of a 4.5 h run whose first rows were out of reach.
    pub work: [f64; WORK_PARTS],
}

/// Parts of the rows the estimate's work profile has.
pub const WORK_PARTS: usize = 64;

/// Every part of the rows as costly as another.
fn even_work() -> [f64; WORK_PARTS] {
    std::array::from_fn(|i| (i + 1) as f64 / WORK_PARTS as f64)
}

/// The work profile of rows whose sampled blocks took `seconds[p]` in all over
/// `sampled[p]` rows in part `p`, in `blocks[p]` blocks. Neighbouring parts are pooled
/// until each pool holds [`BLOCKS_A_POOL`] sampled blocks (one or two blocks are at the
/// mercy of which rows they fell on), and a pool costs its mean row throughout.
fn work_profile(
    seconds: &[f64; WORK_PARTS],
    sampled: &[u64; WORK_PARTS],
    blocks: &[u64; WORK_PARTS],
) -> [f64; WORK_PARTS] {
    let total_rows: u64 = sampled.iter().sum();
    let total_seconds: f64 = seconds.iter().sum();
    if total_rows == 0 || total_seconds <= 0.0 {
        return even_work();
    }
    let mut cost = [total_seconds / total_rows as f64; WORK_PARTS];
    let mut from = 0;
    while from < WORK_PARTS {
        let mut to = from;
        let mut pooled = 0;
        while to < WORK_PARTS && pooled < BLOCKS_A_POOL {
            pooled += blocks[to];
            to += 1;
        }
        // Too few samples left for a pool of their own: they join the one before.
        let rest: u64 = blocks[to..].iter().sum();
        if rest < BLOCKS_A_POOL {
            to = WORK_PARTS;
        }
        let (s, r) = (from..to).fold((0.0, 0), |(s, r), p| (s + seconds[p], r + sampled[p]));
        if r > 0 {
            cost[from..to].fill(s / r as f64);
        }
        from = to;
    }
    let whole: f64 = cost.iter().sum();
    let mut done = 0.0;
    std::array::from_fn(|p| {
        done += cost[p];
        if p + 1 == WORK_PARTS {
            1.0
        } else {
            done / whole
        }
    })
}

/// Sampled blocks a pool of the work profile holds at least.
const BLOCKS_A_POOL: u64 = 4;

impl Estimate {
    /// Disk space a run needs at its peak, with `fraction_left` of its rows still to
    /// write: the CSV, and twice the HDF5 map when its segments are joined at the end.
    pub fn space_needed(&self, fraction_left: f64) -> u64 {
        ((self.bytes + 2 * self.hdf5_bytes) as f64 * fraction_left) as u64
    }
}

/// What an estimate samples: a job's sweep over its rows, and the files it writes.
pub(super) struct Sampled<'a> {
    /// The job's sweep (the estimate picks its own chunk size and orientations).
    pub sweep: Sweep<'a>,
    pub rows: Range<u64>,
    pub layout: &'a Layout,
    pub csv: bool,
    pub hdf5: Option<Hdf5Options>,
    pub threads: usize,
}

/// Rows sampled to estimate a per-pose run, in blocks of eight (the evaluator's batch),
/// and positions sampled to estimate a reduced one, each over its orientations thinned to
/// keep the sample near [`ESTIMATE_POSES`] poses: well under a second either way.
const ESTIMATE_ROWS: u64 = 2048;
const ESTIMATE_BLOCK: u64 = 8;
const ESTIMATE_POSITIONS: u64 = 64;
const ESTIMATE_POSES: u64 = 200_000;
/// How long sampling goes on past its first blocks, at most, and at most how many times
/// as many blocks it takes then.
const ESTIMATE_SECONDS: f64 = 0.25;
const ESTIMATE_MORE: u64 = 16;

/// Where sample `k` of `count` falls in `0..blocks`: every block when there are no more
/// than `count`, else the golden-ratio sequence, which spreads the samples evenly without
/// locking onto a grid's rows or planes the way a fixed stride can.
pub(crate) fn sample_block(k: u64, count: u64, blocks: u64) -> u64 {
    if blocks <= count {
        return k;
    }
    let golden = 0.618_033_988_749_894_9;
    let at = (0.5 + k as f64 * golden).fract();
    ((at * blocks as f64) as u64).min(blocks - 1)
}

/// Every `n`-th orientation of `set`, so that [`ESTIMATE_POSITIONS`] positions stay near
/// [`ESTIMATE_POSES`] poses, and the factor that scales the thinned time back up.
fn thinned(set: &OrientationSet) -> (OrientationSet, f64) {
    let every = (set.len() as u64 * ESTIMATE_POSITIONS)
        .div_ceil(ESTIMATE_POSES)
        .max(1) as usize;
    let kept: Vec<[f64; 3]> = set.as_slice().iter().step_by(every).copied().collect();
    let scale = set.len() as f64 / kept.len() as f64;
    let subset = OrientationSet::from_list(kept).expect("a subset of a valid set");
    (subset, scale)
}

/// Evaluates a sample of the rows spread over all of them, on this thread, and scales it
/// up: the output size and the run time. A reduced row's sample runs over every n-th
/// orientation, its time scaled by n.
pub(super) fn estimate(job: &Sampled) -> Estimate {
    let range = job.rows.clone();
    let rows = range.end - range.start;
    let header = if job.csv { 4096 } else { 0 };
    let metadata = if job.hdf5.is_some() { 1 << 20 } else { 0 };
    let (thinned, time_scale) = match job.sweep.orientations {
        None => (None, 1.0),
        Some(set) => {
            let (subset, scale) = thinned(set);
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
            work: even_work(),
        };
    }
    let sweep = Sweep {
        orientations: thinned.as_ref(),
        chunk_size: block as usize,
        ..job.sweep
    };
    let block_at = |k: u64| range.start / block + sample_block(k, count, blocks);
    // One untimed block first: the first evaluation in a process pays for loading the
    // code and building tables, which scaled up misled by several times.
    let _ = sweep.chunk(block_at(0));
    // The sampled rows, evaluated block by block, then encoded as one chunk: closer to
    // a real chunk's compression than many small ones. Past the `count` blocks wanted,
    // sampling goes on along the same sequence until it has taken
    // [`ESTIMATE_SECONDS`] (or every block, or [`ESTIMATE_MORE`] times as many): a
    // sample of a few milliseconds is at the mercy of one context switch.
    let started = std::time::Instant::now();
    let mut sample = Chunk {
        first: 0,
        poses: Vec::new(),
        results: Vec::new(),
        reduced: Vec::new(),
    };
    let most = (count * ESTIMATE_MORE).min(blocks);
    let (mut part_seconds, mut part_rows) = ([0.0; WORK_PARTS], [0u64; WORK_PARTS]);
    let mut part_blocks = [0u64; WORK_PARTS];
    let mut k = 0;
    while k < count || (k < most && started.elapsed().as_secs_f64() < ESTIMATE_SECONDS) {
        let clock = std::time::Instant::now();
        let chunk = sweep.chunk(block_at(k));
        let row = chunk.first.saturating_sub(range.start);
        let part = ((row as u128 * WORK_PARTS as u128 / rows as u128) as usize).min(WORK_PARTS - 1);
        part_seconds[part] += clock.elapsed().as_secs_f64();
        part_rows[part] += chunk.poses.len() as u64;
        part_blocks[part] += 1;
        sample.poses.extend(chunk.poses);
        sample.results.extend(chunk.results);
        sample.reduced.extend(chunk.reduced);
        k += 1;
    }
    let evaluating = started.elapsed().as_secs_f64() * time_scale;
    let started = std::time::Instant::now();
    let sampled = sample.poses.len() as u64;
    let bytes = if job.csv {
        crate::output::csv::encode_rows(job.layout, &sample).len() as u64
    } else {
        0
    };
    let hdf5_bytes = job.hdf5.map_or(0, |o| {
        let encoder = Hdf5Encoder::new(job.layout, sampled, sampled as usize, o.deflate_level);
        encoder.encode(&sample).len() as u64
    });
    let per_row = (evaluating + started.elapsed().as_secs_f64()) / sampled as f64;
    Estimate {
        rows,
        bytes: bytes * rows / sampled + header,
        hdf5_bytes: hdf5_bytes * rows / sampled + metadata,
        seconds: per_row * rows as f64 / job.threads.max(1) as f64,
        work: work_profile(&part_seconds, &part_rows, &part_blocks),
    }
}

/// Why a run would not fit where it writes.
#[derive(Debug)]
pub(super) enum SpaceError {
    /// The folder (or the nearest existing one above it) cannot be written or measured.
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// The estimate, with a margin, exceeds the free space and what the run replaces.
    Full {
        needed: u64,
        available: u64,
        replaced: u64,
    },
}

/// The folder a run into `folder` (which may not exist yet) measures: `folder` or the
/// nearest existing one above it.
fn existing_ancestor(folder: &Path) -> &Path {
    let mut probe = folder;
    while !probe.exists() {
        match probe.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => probe = parent,
            _ => return Path::new("."),
        }
    }
    probe
}

/// The free space where a run into `folder` writes, and where it was measured. Writes
/// nothing.
pub fn free_space(folder: &Path) -> std::io::Result<(PathBuf, u64)> {
    let probe = existing_ancestor(folder);
    Ok((probe.to_path_buf(), fs4::available_space(probe)?))
}

/// Whether `needed` bytes fit in `available`, with a margin of 5 % for the estimate's
/// error.
pub fn fits(needed: u64, available: u64) -> bool {
    needed + needed / 20 <= available
}

/// Refuses a run into `folder` (which may not exist yet) that needs `needed` bytes more
/// than the disk has, with a margin of 5 % for the estimate's error; `replaced` bytes of
/// files the run removes or truncates before it writes (an earlier or a stopped run's)
/// count as free.
pub(super) fn check_space(folder: &Path, needed: u64, replaced: u64) -> Result<(), SpaceError> {
    let probe = existing_ancestor(folder);
    // A folder that cannot be written is the real cause, whatever the free space.
    let test = probe.join(format!(".hexamap-write-test-{}", std::process::id()));
    std::fs::File::create(&test).map_err(|cause| SpaceError::Io {
        path: folder.to_path_buf(),
        cause,
    })?;
    let _ = std::fs::remove_file(&test);
    let (_, available) = free_space(probe).map_err(|cause| SpaceError::Io {
        path: probe.to_path_buf(),
        cause,
    })?;
    if !fits(needed, available.saturating_add(replaced)) {
        return Err(SpaceError::Full {
            needed,
            available,
            replaced,
        });
    }
    Ok(())
}

/// A byte count as people read it: "498.3 MB", "110 kB" (rounded up below 1 MB).
pub fn size(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e12 {
        format!("{:.1} TB", b / 1e12)
    } else if b >= 1e9 {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_cover_every_block_once_when_few_and_stay_in_range_when_many() {
        let few: Vec<u64> = (0..5).map(|k| sample_block(k, 8, 5)).collect();
        assert_eq!(few, [0, 1, 2, 3, 4]);
        let many: Vec<u64> = (0..256).map(|k| sample_block(k, 256, 10_000)).collect();
        assert!(many.iter().all(|&b| b < 10_000));
        let mut distinct = many.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(
            distinct.len(),
            many.len(),
            "golden-ratio samples do not repeat"
        );
    }

    #[test]
    fn the_work_profile_weighs_each_part_of_the_rows_by_its_cost() {
        // The first half of the rows ten times cheaper than the second, four blocks a
        // part; part 5 unsampled, pooled with part 6.
        let mut seconds = [0.0; WORK_PARTS];
        let mut rows = [0u64; WORK_PARTS];
        let mut blocks = [0u64; WORK_PARTS];
        for p in 0..WORK_PARTS {
            if p != 5 {
                (rows[p], blocks[p]) = (32, 4);
                seconds[p] = if p < WORK_PARTS / 2 { 0.1 } else { 1.0 };
            }
        }
        let work = work_profile(&seconds, &rows, &blocks);
        assert_eq!(work[WORK_PARTS - 1], 1.0);
        assert!(work.windows(2).all(|w| w[0] < w[1]), "{work:?}");
        // Half the rows, a share 1/11 of the work.
        let half = 32.0 * 0.1 / (32.0 * 0.1 + 32.0 * 1.0);
        assert!(
            (work[WORK_PARTS / 2 - 1] - half).abs() < 1e-12,
            "{}",
            work[31]
        );
        // One block a part: pooled by four, so the profile is flat within each pool.
        let mut uneven = seconds;
        uneven[..4].copy_from_slice(&[0.1, 0.2, 0.3, 0.4]);
        let work = work_profile(&uneven, &rows, &[1; WORK_PARTS]);
        let step = |p: usize| work[p] - if p == 0 { 0.0 } else { work[p - 1] };
        assert!((step(0) - step(3)).abs() < 1e-15 && (step(3) - step(4)).abs() > 0.0);
        // Nothing sampled: every part the same.
        let even = work_profile(&[0.0; WORK_PARTS], &[0; WORK_PARTS], &[0; WORK_PARTS]);
        assert!((even[WORK_PARTS / 2 - 1] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn the_peak_counts_the_hdf5_map_twice_for_the_join() {
        let estimate = Estimate {
            rows: 10,
            bytes: 100,
            hdf5_bytes: 50,
            seconds: 1.0,
            work: even_work(),
        };
        assert_eq!(estimate.space_needed(1.0), 200);
        assert_eq!(estimate.space_needed(0.5), 100);
    }

    #[test]
    fn a_folder_not_yet_created_is_measured_at_its_nearest_parent() {
        let folder =
            std::env::temp_dir().join(format!("hexamap-estimate-{}/not/yet", std::process::id()));
        check_space(&folder, 0, 0).unwrap();
        assert!(matches!(
            check_space(&folder, u64::MAX / 2, 0),
            Err(SpaceError::Full { needed, .. }) if needed == u64::MAX / 2
        ));
        // What the run replaces counts as free.
        let available = match check_space(&folder, u64::MAX / 2, 0) {
            Err(SpaceError::Full { available, .. }) => available,
            _ => unreachable!(),
        };
        let needed = available + available / 2;
        assert!(check_space(&folder, needed, 0).is_err());
        check_space(&folder, needed, available).unwrap();
        assert!(!folder.exists(), "checking creates nothing");
    }

    #[test]
    fn sizes_and_durations_read_as_people_write_them() {
        assert_eq!(size(110_000), "110 kB");
        assert_eq!(size(1), "1 kB");
        assert_eq!(size(498_300_000), "498.3 MB");
        assert_eq!(size(1_200_000_000), "1.2 GB");
        assert_eq!(size(11_242_500_000_000), "11.2 TB");
        assert_eq!(duration(0.4), "0.4 s");
        assert_eq!(duration(125.0), "2 min 5 s");
        assert_eq!(duration(8.5 * 3600.0), "8.5 h");
    }
}
