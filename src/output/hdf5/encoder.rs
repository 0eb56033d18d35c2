//! The worker side of an HDF5 map: a sweep chunk turned into finished HDF5 chunks, one
//! a column, shuffled and deflated exactly as libhdf5's filters would store them.

use super::TEXT_WIDTH;
use crate::output::Layout;
use crate::output::chunk::{BufferPool, Chunk, ChunkEncoder};
use crate::output::columns::{COUNT_MISSING, FLAG_MISSING, Kind, Table, count_cell, flag_cell};
use flate2::{Compress, Compression, FlushCompress, Status};
use std::cell::RefCell;

/// HDF5's shuffle filter: byte `j` of element `i` goes to `j·n + i`, for `n` elements of
/// `size` bytes (HDF5 copies any trailing bytes that do not make an element; there are none).
fn shuffle_into(input: &[u8], size: usize, out: &mut Vec<u8>) {
    out.clear();
    out.resize(input.len(), 0);
    if size <= 1 {
        out.copy_from_slice(input);
        return;
    }
    let n = input.len() / size;
    for (i, element) in input.chunks_exact(size).enumerate() {
        for (j, byte) in element.iter().enumerate() {
            out[j * n + i] = *byte;
        }
    }
}

thread_local! {
    /// Each worker's buffer of raw column chunks, kept between chunks (a fresh one would
    /// cost page faults on every chunk).
    static RAW: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    /// Each worker's compressor and shuffle buffer, kept between chunks.
    static SCRATCH: RefCell<Option<(u8, Compress, Vec<u8>)>> = const { RefCell::new(None) };
}

/// Appends `input` deflated (zlib format, as the HDF5 deflate filter stores it) to `out`.
fn deflate_into(compress: &mut Compress, input: &[u8], out: &mut Vec<u8>) {
    compress.reset();
    out.reserve(input.len() / 2 + 64);
    loop {
        let consumed = compress.total_in() as usize;
        let status = compress
            .compress_vec(&input[consumed..], out, FlushCompress::Finish)
            .expect("deflate of an in-memory buffer");
        if status == Status::StreamEnd {
            return;
        }
        out.reserve(out.capacity().max(4096));
    }
}

/// How a map column is stored: its table [`Kind`], metrics in f32 when the layout says so.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Store {
    Number,
    Single,
    Flag,
    Count,
    Text,
}

impl Store {
    pub(super) fn of(layout: &Layout, c: usize) -> Store {
        match layout.column(c).kind {
            Kind::Flag => Store::Flag,
            Kind::Count => Store::Count,
            Kind::Text { .. } => Store::Text,
            Kind::Float if layout.is_single(c) => Store::Single,
            Kind::Float => Store::Number,
        }
    }

    /// Bytes of one element.
    fn size(self) -> usize {
        match self {
            Store::Number | Store::Count => 8,
            Store::Single => 4,
            Store::Flag => 1,
            Store::Text => TEXT_WIDTH,
        }
    }
}

/// Rows per HDF5 chunk of a map of `rows` rows swept in chunks of `chunk_size`: a
/// fixed-size dataset cannot have chunks longer than itself, so a smaller map is one
/// chunk of all its rows (at least 1).
pub fn chunk_rows(rows: u64, chunk_size: usize) -> usize {
    (chunk_size as u64).min(rows.max(1)).max(1) as usize
}

/// The first byte of an encoded chunk.
pub(super) const ENCODED_OK: u8 = 0;
pub(super) const ENCODED_ERROR: u8 = 1;

/// Everything a worker needs to turn a sweep chunk into the finished HDF5 chunks.
#[derive(Debug, Clone)]
pub struct Hdf5Encoder {
    pub(super) layout: Layout,
    kinds: Vec<Store>,
    /// Rows per HDF5 chunk.
    pub(super) chunk: usize,
    level: u8,
}

/// Encoded chunks given back by the maps once written, for the encoders' next chunks. One
/// for the process: a map joined from segments writes through several [`Hdf5Map`]s while
/// the workers keep the one encoder.
pub(super) static BUFFERS: std::sync::LazyLock<BufferPool> =
    std::sync::LazyLock::new(BufferPool::default);

impl Hdf5Encoder {
    /// The encoder of a map of `rows` rows in chunks of `chunk_size` rows (shortened to
    /// `rows` when the map is smaller, as [`Hdf5Map::create`] does).
    pub fn new(layout: &Layout, rows: u64, chunk_size: usize, level: u8) -> Hdf5Encoder {
        Hdf5Encoder {
            kinds: (0..layout.names.len())
                .map(|c| Store::of(layout, c))
                .collect(),
            layout: layout.clone(),
            chunk: chunk_rows(rows, chunk_size),
            level,
        }
    }

    /// The raw (unfiltered) chunk of every column into `raw`, one after the other, padded
    /// to `self.chunk` elements, starting at byte `start` and leaving `gap` bytes before
    /// each column (room for a length prefix); returns where each column starts. Fails on
    /// the first text too long for [`TEXT_WIDTH`].
    fn raw_columns(
        &self,
        chunk: &Chunk,
        raw: &mut Vec<u8>,
        start: usize,
        gap: usize,
    ) -> Result<Vec<usize>, String> {
        let n = self.chunk;
        let mut offsets = Vec::with_capacity(self.kinds.len());
        let mut total = start;
        for kind in &self.kinds {
            total += gap;
            offsets.push(total);
            total += kind.size() * n;
        }
        raw.clear();
        raw.resize(total, 0);
        // The fill value of the number, flag and count columns in the padding rows: the
        // rows' own cells are all written.
        let written = self.layout.rows(chunk);
        for (c, kind) in self.kinds.iter().enumerate() {
            let cells = &mut raw[offsets[c] + written * kind.size()..offsets[c] + kind.size() * n];
            match kind {
                Store::Number => cells
                    .chunks_exact_mut(8)
                    .for_each(|cell| cell.copy_from_slice(&f64::NAN.to_ne_bytes())),
                Store::Single => cells
                    .chunks_exact_mut(4)
                    .for_each(|cell| cell.copy_from_slice(&f32::NAN.to_ne_bytes())),
                Store::Flag => cells.fill(FLAG_MISSING),
                Store::Count => cells
                    .chunks_exact_mut(8)
                    .for_each(|cell| cell.copy_from_slice(&COUNT_MISSING.to_ne_bytes())),
                Store::Text => {}
            }
        }
        self.fill_rows(chunk, raw, &offsets).map(|()| offsets)
    }
}

/// Rows gathered before they are scattered to the columns: eight f64 cells are one cache
/// line of a column.
const ROW_BLOCK: usize = 8;

impl Hdf5Encoder {
    /// The rows of `chunk` into the raw column chunks: every row's cells as f64 at once
    /// ([`Table::fill`]), [`ROW_BLOCK`] rows at a time, then scattered column by column.
    /// Row by row, the columns' cells lie a chunk apart and map to the same few cache
    /// sets, so every store missed; a block writes each column's cache line in one go.
    fn fill_rows(&self, chunk: &Chunk, raw: &mut [u8], offsets: &[usize]) -> Result<(), String> {
        let table: &Table<Chunk> = self.layout.table();
        let canonical = self.layout.canonical_indices();
        let width = table.columns().len();
        let mut numbers = vec![0.0; width * ROW_BLOCK];
        let rows = self.layout.rows(chunk);
        for first in (0..rows).step_by(ROW_BLOCK) {
            let block = ROW_BLOCK.min(rows - first);
            for (k, cells) in numbers.chunks_exact_mut(width).take(block).enumerate() {
                table.fill(chunk, first + k, cells);
            }
            let cells = |j: usize| numbers.chunks_exact(width).take(block).map(move |r| r[j]);
            for (c, (&j, kind)) in canonical.iter().zip(&self.kinds).enumerate() {
                let at = offsets[c] + first * kind.size();
                match kind {
                    Store::Number => {
                        for (cell, v) in raw[at..].chunks_exact_mut(8).zip(cells(j)) {
                            cell.copy_from_slice(&v.to_ne_bytes());
                        }
                    }
                    Store::Single => {
                        for (cell, v) in raw[at..].chunks_exact_mut(4).zip(cells(j)) {
                            cell.copy_from_slice(&(v as f32).to_ne_bytes());
                        }
                    }
                    Store::Flag => {
                        for (cell, v) in raw[at..].iter_mut().zip(cells(j)) {
                            *cell = flag_cell(v);
                        }
                    }
                    Store::Count => {
                        for (cell, v) in raw[at..].chunks_exact_mut(8).zip(cells(j)) {
                            cell.copy_from_slice(&count_cell(v).to_ne_bytes());
                        }
                    }
                    Store::Text => {
                        let text_of = table.text_of(j).expect("a text column");
                        for i in 0..block {
                            let text = text_of(chunk, first + i);
                            if text.len() > TEXT_WIDTH || !text.is_ascii() {
                                return Err(format!(
                                    "column {} cannot store {text:?} (at most {TEXT_WIDTH} ASCII bytes)",
                                    self.layout.names[c]
                                ));
                            }
                            let cell = at + i * TEXT_WIDTH;
                            raw[cell..cell + text.len()].copy_from_slice(text.as_bytes());
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

impl ChunkEncoder for Hdf5Encoder {
    /// Every column's chunk, shuffled and deflated unless uncompressed, as
    /// `[ENCODED_OK]` then (u64 LE length, bytes) per column; or `[ENCODED_ERROR]` and a
    /// message.
    fn encode(&self, chunk: &Chunk) -> Vec<u8> {
        let error = |message: String| {
            let mut out = vec![ENCODED_ERROR];
            out.extend_from_slice(message.as_bytes());
            out
        };
        let mut out = BUFFERS.take();
        if self.level == 0 {
            // The raw columns go straight into the output, between their length prefixes.
            let offsets = match self.raw_columns(chunk, &mut out, 1, 8) {
                Ok(offsets) => offsets,
                Err(message) => return error(message),
            };
            out[0] = ENCODED_OK;
            for (&at, kind) in offsets.iter().zip(&self.kinds) {
                let length = (kind.size() * self.chunk) as u64;
                out[at - 8..at].copy_from_slice(&length.to_le_bytes());
            }
            return out;
        }
        let mut raw = RAW.with_borrow_mut(std::mem::take);
        let offsets = match self.raw_columns(chunk, &mut raw, 0, 0) {
            Ok(offsets) => offsets,
            Err(message) => return error(message),
        };
        out.push(ENCODED_OK);
        SCRATCH.with_borrow_mut(|scratch| {
            if scratch
                .as_ref()
                .is_none_or(|(level, _, _)| *level != self.level)
            {
                let compress = Compress::new(Compression::new(self.level as u32), true);
                *scratch = Some((self.level, compress, Vec::new()));
            }
            let (_, compress, shuffled) = scratch.as_mut().expect("set above");
            for (&at, kind) in offsets.iter().zip(&self.kinds) {
                shuffle_into(
                    &raw[at..at + kind.size() * self.chunk],
                    kind.size(),
                    shuffled,
                );
                let at = out.len();
                out.extend_from_slice(&[0; 8]);
                deflate_into(compress, shuffled, &mut out);
                let length = (out.len() - at - 8) as u64;
                out[at..at + 8].copy_from_slice(&length.to_le_bytes());
            }
        });
        RAW.with_borrow_mut(|kept| *kept = raw);
        out
    }
}
