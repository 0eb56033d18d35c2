//! CSV maps for spreadsheets: one row a pose (or a position, when reduced), a header of
//! hexa-model §6 names, `.` as the decimal separator, shortest round-trip floats, empty
//! cells where a metric does not exist. Rows are formatted on the workers; one thread
//! writes them in order, optionally into numbered parts (`map-001.csv`, ...) that each
//! fit in a spreadsheet.
//!
//! Files are written under temporary names (`.map.csv.partial`) and renamed by
//! [`CsvMap::finish`], so a file with its final name is always whole.

use super::{Layout, Precision, Value, partial};
use crate::sweep::{Chunk, ChunkEncoder, ChunkSink};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Rows a spreadsheet shows at most (Excel, LibreOffice Calc), header included.
pub const SPREADSHEET_ROWS: u64 = 1_048_576;

/// Appends the shortest decimal that reads back to the same f64 (Ryū), e.g. `0.1`,
/// `1e-7`, `250.0`: what a spreadsheet and every CSV parser take as is.
fn push_float(out: &mut Vec<u8>, value: f64) {
    let mut buffer = ryu::Buffer::new();
    out.extend_from_slice(buffer.format_finite(value).as_bytes());
}

/// The same for a value stored as f32: the shortest decimal that reads back to the f32.
fn push_float32(out: &mut Vec<u8>, value: f32) {
    let mut buffer = ryu::Buffer::new();
    out.extend_from_slice(buffer.format_finite(value).as_bytes());
}

/// Appends row `i` of `chunk` (without its newline) to `out`.
fn format_row(out: &mut Vec<u8>, layout: &Layout, chunk: &Chunk, i: usize) {
    let single = layout.precision == Precision::F32;
    layout.for_each_cell(chunk, i, |c, value| {
        if c > 0 {
            out.push(b',');
        }
        match value {
            None => {}
            Some(Value::Number(v)) if single && !layout.is_exact(c) => {
                let v = v as f32;
                if v.is_finite() {
                    push_float32(out, v);
                }
            }
            Some(Value::Number(v)) if v.is_finite() => push_float(out, v),
            Some(Value::Number(_)) => {}
            Some(Value::Flag(b)) => out.push(if b { b'1' } else { b'0' }),
            Some(Value::Text(t)) => out.extend_from_slice(t.as_bytes()),
        }
    });
}

/// The CSV rows of a chunk, newline-terminated.
pub fn encode_rows(layout: &Layout, chunk: &Chunk) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(layout.rows(chunk) * (12 * layout.names.len() + 8));
    for i in 0..layout.rows(chunk) {
        format_row(&mut bytes, layout, chunk, i);
        bytes.push(b'\n');
    }
    bytes
}

/// Where a CSV map stands: the part being written (1-based; 1 when not split), the data
/// rows in it and its length in bytes. Saved in checkpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CsvPosition {
    pub part: u32,
    pub rows: u64,
    pub bytes: u64,
}

/// The final names of a CSV map of `rows` data rows in `folder`: `map.csv`, or
/// `map-001.csv`, ... with at most `part_rows` data rows each.
pub fn csv_files(folder: &Path, rows: u64, part_rows: Option<u64>) -> Vec<PathBuf> {
    match part_rows {
        None => vec![folder.join("map.csv")],
        Some(n) => (1..=rows.div_ceil(n.max(1)).max(1))
            .map(|k| folder.join(part_name(k as u32)))
            .collect(),
    }
}

fn part_name(part: u32) -> String {
    format!("map-{part:03}.csv")
}

/// A CSV map being written.
pub struct CsvMap {
    layout: Layout,
    folder: PathBuf,
    part_rows: Option<u64>,
    at: CsvPosition,
    out: BufWriter<File>,
}

impl CsvMap {
    /// Creates the (first) file in `folder` under its temporary name and writes the header.
    pub fn create(folder: &Path, layout: Layout, part_rows: Option<u64>) -> std::io::Result<Self> {
        let mut map = CsvMap {
            out: BufWriter::with_capacity(
                1 << 20,
                File::create(partial(&Self::path_of(folder, part_rows, 1)))?,
            ),
            layout,
            folder: folder.to_path_buf(),
            part_rows,
            at: CsvPosition {
                part: 1,
                rows: 0,
                bytes: 0,
            },
        };
        map.header()?;
        Ok(map)
    }

    fn path_of(folder: &Path, part_rows: Option<u64>, part: u32) -> PathBuf {
        match part_rows {
            None => folder.join("map.csv"),
            Some(_) => folder.join(part_name(part)),
        }
    }

    fn header(&mut self) -> std::io::Result<()> {
        writeln!(self.out, "{}", self.layout.names.join(","))
    }

    /// The path (final name) of the part being written.
    pub fn current_path(&self) -> PathBuf {
        Self::path_of(&self.folder, self.part_rows, self.at.part)
    }

    /// Reopens a stopped map at a checkpoint, dropping anything written after it.
    pub fn reopen(
        folder: &Path,
        layout: Layout,
        part_rows: Option<u64>,
        at: CsvPosition,
    ) -> std::io::Result<Self> {
        let path = partial(&Self::path_of(folder, part_rows, at.part));
        let file = std::fs::OpenOptions::new().write(true).open(&path)?;
        file.set_len(at.bytes)?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        std::io::Seek::seek(&mut out, std::io::SeekFrom::Start(at.bytes))?;
        // Parts started after the checkpoint are dropped too.
        let mut later = at.part + 1;
        while part_rows.is_some() {
            let stale = partial(&Self::path_of(folder, part_rows, later));
            if std::fs::remove_file(&stale).is_err() {
                break;
            }
            later += 1;
        }
        Ok(CsvMap {
            layout,
            folder: folder.to_path_buf(),
            part_rows,
            at,
            out,
        })
    }

    /// Flushes everything to disk and returns where the map stands: a point to resume from.
    pub fn checkpoint(&mut self) -> std::io::Result<CsvPosition> {
        self.out.flush()?;
        self.out.get_ref().sync_data()?;
        self.at.bytes = self.out.get_ref().metadata()?.len();
        Ok(self.at)
    }

    /// Appends `count` complete, newline-terminated rows, starting a new part whenever
    /// the current one is full.
    pub fn write_rows(&mut self, mut rows: &[u8], count: u64) -> std::io::Result<()> {
        let Some(limit) = self.part_rows else {
            self.at.rows += count;
            return self.out.write_all(rows);
        };
        while !rows.is_empty() {
            if self.at.rows == limit {
                self.next_part()?;
            }
            let room = (limit - self.at.rows) as usize;
            let mut end = 0;
            let mut taken = 0;
            for (k, _) in rows.iter().enumerate().filter(|(_, b)| **b == b'\n') {
                end = k + 1;
                taken += 1;
                if taken == room {
                    break;
                }
            }
            if taken == 0 {
                return Err(std::io::Error::other("a CSV row without its newline"));
            }
            self.out.write_all(&rows[..end])?;
            self.at.rows += taken as u64;
            rows = &rows[end..];
        }
        Ok(())
    }

    fn next_part(&mut self) -> std::io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_data()?;
        self.at = CsvPosition {
            part: self.at.part + 1,
            rows: 0,
            bytes: 0,
        };
        let path = partial(&self.current_path());
        self.out = BufWriter::with_capacity(1 << 20, File::create(path)?);
        self.header()
    }

    /// Flushes, syncs and renames every part to its final name; returns the final paths.
    pub fn finish(mut self) -> std::io::Result<Vec<PathBuf>> {
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        let mut files = Vec::new();
        for part in 1..=self.at.part {
            let path = Self::path_of(&self.folder, self.part_rows, part);
            std::fs::rename(partial(&path), &path)?;
            files.push(path);
        }
        Ok(files)
    }
}

/// Formats a chunk's CSV rows on the worker.
struct CsvEncoder(Layout);

impl ChunkEncoder for CsvEncoder {
    fn encode(&self, chunk: &Chunk) -> Vec<u8> {
        encode_rows(&self.0, chunk)
    }
}

impl ChunkSink for CsvMap {
    fn encoder(&self) -> Option<Box<dyn ChunkEncoder>> {
        Some(Box::new(CsvEncoder(self.layout.clone())))
    }

    fn write(&mut self, chunk: &Chunk, encoded: Vec<u8>) -> std::io::Result<()> {
        self.write_rows(&encoded, chunk.poses.len() as u64)
    }
}
