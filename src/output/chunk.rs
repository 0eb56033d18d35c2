//! Evaluated chunks on their way to the outputs: what a chunk holds, the work an output
//! does on the worker that evaluated it (its encoder) and the writer that takes chunks in
//! index order (its sink). [`crate::run::sweep`] streams chunks through these.

use crate::kinematics::Pose;
use crate::metrics::PoseResult;
use crate::metrics::reduced::Reduced;

/// One evaluated chunk.
pub struct Chunk {
    /// Index of its first pose (or position, in a reduced sweep).
    pub first: u64,
    pub poses: Vec<Pose>,
    /// One result a pose; empty in a reduced sweep.
    pub results: Vec<PoseResult>,
    /// One row a position over the orientation set; empty unless the sweep is reduced.
    pub reduced: Vec<Reduced>,
}

/// Work on a chunk done on the worker that evaluated it (formatting, compression), so
/// that the one thread writing in order only copies bytes.
pub trait ChunkEncoder: Send + Sync {
    fn encode(&self, chunk: &Chunk) -> Vec<u8>;
}

/// Encoded-chunk buffers that a sink hands back after writing them, for its encoder's
/// next chunks: a fresh buffer of megabytes would cost its page faults on every chunk.
/// Clones share the pool; it keeps at most [`BufferPool::KEPT`] buffers.
#[derive(Debug, Clone, Default)]
pub struct BufferPool(std::sync::Arc<std::sync::Mutex<Vec<Vec<u8>>>>);

impl BufferPool {
    /// Buffers kept at most: the chunks in flight on a 16-core machine. Buffers in use
    /// are those in flight, so a pool holds more only if given buffers it did not lend.
    pub const KEPT: usize = 64;

    /// An empty buffer, with the capacity of one given back if there is one.
    pub fn take(&self) -> Vec<u8> {
        let kept = self.0.lock().map(|mut pool| pool.pop()).unwrap_or(None);
        kept.unwrap_or_default()
    }

    /// Gives `buffer` back for reuse.
    pub fn give(&self, mut buffer: Vec<u8>) {
        buffer.clear();
        if let Ok(mut pool) = self.0.lock()
            && pool.len() < Self::KEPT
        {
            pool.push(buffer);
        }
    }
}

/// Something that takes the evaluated chunks in order: an output file, a summary.
pub trait ChunkSink {
    /// What this sink wants done on the workers, if anything; its bytes reach
    /// [`ChunkSink::write`] with the chunk.
    fn encoder(&self) -> Option<Box<dyn ChunkEncoder>> {
        None
    }
    /// Called for every chunk, in index order, on one thread.
    fn write(&mut self, chunk: &Chunk, encoded: Vec<u8>) -> std::io::Result<()>;
}
