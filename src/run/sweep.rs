//! Parallel evaluation of a study's poses in chunks, in sampler order.
//!
//! Poses are numbered 0..len by their source; chunk c holds the indices
//! [c·chunk_size, (c+1)·chunk_size). Chunks are evaluated on the rayon pool, each worker
//! also encoding its chunk for the outputs (CSV bytes, compressed HDF5 chunks), and handed
//! in index order to the calling thread, which writes them while the workers go on.
//! Memory is bounded by the chunks in flight, not by the number of poses, and since a
//! chunk's content depends only on its indices, the output is bitwise the same for any
//! thread count.

use crate::kinematics::Pose;
use crate::metrics::reduced::{OrientationSet, reduce_position};
use crate::metrics::{MetricSettings, evaluate_batch};
use crate::output::chunk::{Chunk, ChunkEncoder, ChunkSink};
use crate::robot::{Robot, WorkingMode};
use std::sync::atomic::{AtomicBool, Ordering};

/// Poses by index: a pure function of the index, so chunks can be evaluated anywhere.
pub trait PoseSource: Sync {
    fn len(&self) -> u64;
    fn pose(&self, index: u64) -> Pose;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Poses per chunk by default: a multiple of the evaluator's batch of eight.
pub const DEFAULT_CHUNK: usize = 4096;

/// Positions per chunk of a reduced sweep, at least.
pub const MIN_REDUCED_CHUNK: usize = 64;

/// What the consumer of a stream of chunks wants next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// Deliver nothing more: chunks in flight are evaluated and dropped.
    Stop,
}

/// What to evaluate.
pub struct Sweep<'a> {
    pub robot: &'a Robot,
    pub mode: WorkingMode,
    pub settings: &'a MetricSettings,
    pub source: &'a dyn PoseSource,
    pub chunk_size: usize,
    /// When set, every source pose gives a position, evaluated over these orientations
    /// and written as one reduced row.
    pub orientations: Option<&'a OrientationSet>,
}

/// How a sweep ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepEnd {
    /// Every pose was evaluated and written.
    Complete,
    /// Stopped on request after writing every pose before `next` (a chunk boundary).
    Stopped { next: u64 },
}

impl Sweep<'_> {
    /// Positions per chunk of a reduced sweep: about `DEFAULT_CHUNK` poses a chunk, and
    /// at least [`MIN_REDUCED_CHUNK`] positions so that HDF5 chunks are not tiny.
    pub fn reduced_chunk(orientations: usize) -> usize {
        (DEFAULT_CHUNK / orientations.max(1)).max(MIN_REDUCED_CHUNK)
    }

    pub fn chunk_count(&self) -> u64 {
        self.source.len().div_ceil(self.chunk_size as u64)
    }

    /// Evaluates chunk `c`.
    pub fn chunk(&self, c: u64) -> Chunk {
        self.chunk_unless(c, &AtomicBool::new(false))
            .expect("never cancelled")
    }

    /// Evaluates chunk `c`, giving up (None) when `cancelled` is set between two of its
    /// positions: a dense reduced chunk takes tens of seconds, longer than a cluster's
    /// grace between SIGTERM and SIGKILL.
    pub fn chunk_unless(&self, c: u64, cancelled: &AtomicBool) -> Option<Chunk> {
        let first = c * self.chunk_size as u64;
        let end = (first + self.chunk_size as u64).min(self.source.len());
        let poses: Vec<Pose> = (first..end).map(|i| self.source.pose(i)).collect();
        let mut results = Vec::new();
        let mut reduced = Vec::with_capacity(poses.len());
        match self.orientations {
            None => evaluate_batch(self.robot, &poses, self.mode, self.settings, &mut results),
            Some(set) => {
                for p in &poses {
                    if cancelled.load(Ordering::Relaxed) {
                        return None;
                    }
                    let r = reduce_position(self.robot, p.position, set, self.mode, self.settings);
                    reduced.push(r);
                }
            }
        }
        Some(Chunk {
            first,
            poses,
            results,
            reduced,
        })
    }

    /// Chunks in flight at once on `pool`: enough to keep every worker busy while the
    /// writer catches up, few enough to keep memory small.
    pub fn in_flight(pool: &rayon::ThreadPool) -> u64 {
        (pool.current_num_threads() * 4).max(1) as u64
    }

    /// Evaluates chunks `range` on `pool` (each worker also running `encoders` on its
    /// chunk) and hands them to `deliver` in index order on the calling thread, while
    /// the workers go on with the next chunks: writing overlaps evaluation. Returns the
    /// index of the first chunk not delivered (`range.end` unless `deliver` stopped or
    /// `stop` was set). `stop` is also looked at while waiting for a chunk: the chunks
    /// in flight then give up between two positions, and the stream ends within one
    /// position's evaluation.
    pub fn stream<E>(
        &self,
        pool: &rayon::ThreadPool,
        range: std::ops::Range<u64>,
        encoders: &[Option<Box<dyn ChunkEncoder>>],
        stop: &AtomicBool,
        mut deliver: impl FnMut(Chunk, Vec<Vec<u8>>) -> Result<Flow, E>,
    ) -> Result<u64, E> {
        // None: skipped, the stream having stopped before the chunk was started.
        type Done = Option<std::thread::Result<(Chunk, Vec<Vec<u8>>)>>;
        let limit = Self::in_flight(pool);
        let cancelled = AtomicBool::new(false);
        let cancelled = &cancelled;
        let (sender, receiver) = std::sync::mpsc::sync_channel::<(u64, Done)>(limit as usize);
        pool.in_place_scope(|scope| {
            let mut issued = range.start;
            let mut next = range.start;
            let mut stopped = false;
            let mut delivered = range.start;
            let mut outcome = Ok(());
            // Chunks finished out of order, waiting for their turn.
            let mut ready = std::collections::BTreeMap::new();
            loop {
                while !stopped && issued < range.end && issued - next < limit {
                    let sender = sender.clone();
                    let k = issued;
                    scope.spawn(move |_| {
                        if cancelled.load(Ordering::Relaxed) {
                            let _ = sender.send((k, None));
                            return;
                        }
                        let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            let chunk = self.chunk_unless(k, cancelled)?;
                            let encoded = encoders
                                .iter()
                                .map(|e| e.as_ref().map_or_else(Vec::new, |e| e.encode(&chunk)))
                                .collect();
                            Some((chunk, encoded))
                        }));
                        // Given up (None) only once cancelled, so once stopped.
                        let done = match done {
                            Ok(None) => None,
                            Ok(Some(done)) => Some(Ok(done)),
                            Err(panic) => Some(Err(panic)),
                        };
                        // The receiver outlives the scope, so this cannot fail.
                        let _ = sender.send((k, done));
                    });
                    issued += 1;
                }
                if next == issued && (stopped || issued == range.end) {
                    break;
                }
                let wait = std::time::Duration::from_millis(50);
                let (k, done) = match receiver.recv_timeout(wait) {
                    Ok(received) => received,
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if !stopped && stop.load(Ordering::Relaxed) {
                            stopped = true;
                            cancelled.store(true, Ordering::Relaxed);
                            delivered = next;
                            next += ready.len() as u64;
                            ready.clear();
                        }
                        continue;
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        unreachable!("a worker holds a sender")
                    }
                };
                if stopped {
                    // Drain what is in flight without delivering it.
                    next += 1;
                    continue;
                }
                let (chunk, encoded) = done
                    .expect("chunks are skipped only once stopped")
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                ready.insert(k, (chunk, encoded));
                while let Some((chunk, encoded)) = ready.remove(&next) {
                    next += 1;
                    match deliver(chunk, encoded) {
                        Ok(Flow::Continue) => {}
                        Ok(Flow::Stop) => stopped = true,
                        Err(e) => {
                            stopped = true;
                            outcome = Err(e);
                        }
                    }
                    if stopped {
                        cancelled.store(true, Ordering::Relaxed);
                        delivered = next;
                        next += ready.len() as u64;
                        ready.clear();
                        break;
                    }
                }
            }
            outcome.map(|()| if stopped { delivered } else { range.end })
        })
    }

    /// Runs chunks `from_chunk..` on `pool`, feeding `sinks` in order; `progress` gets the
    /// number of poses written so far; `stop` is checked after every chunk written.
    pub fn run(
        &self,
        pool: &rayon::ThreadPool,
        from_chunk: u64,
        sinks: &mut [&mut dyn ChunkSink],
        stop: &AtomicBool,
        mut progress: impl FnMut(u64),
    ) -> std::io::Result<SweepEnd> {
        let count = self.chunk_count();
        let encoders: Vec<_> = sinks.iter().map(|s| s.encoder()).collect();
        let len = self.source.len();
        let next = self.stream(
            pool,
            from_chunk..count,
            &encoders,
            stop,
            |chunk, encoded| {
                for (sink, bytes) in sinks.iter_mut().zip(encoded) {
                    sink.write(&chunk, bytes)?;
                }
                progress((chunk.first + chunk.poses.len() as u64).min(len));
                Ok::<_, std::io::Error>(if stop.load(Ordering::Relaxed) {
                    Flow::Stop
                } else {
                    Flow::Continue
                })
            },
        )?;
        Ok(if next < count {
            SweepEnd::Stopped {
                next: next * self.chunk_size as u64,
            }
        } else {
            SweepEnd::Complete
        })
    }
}
