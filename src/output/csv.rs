//! CSV maps for spreadsheets: one row a pose (or a position, when reduced), a header of
//! docs/model.md#map-columns names, `.` as the decimal separator, shortest round-trip floats, empty
//! cells where a metric does not exist. Rows are formatted on the workers; one thread
//! writes them in order, optionally into numbered parts (`map-001.csv`, ...) that each
//! fit in a spreadsheet.
//!
//! Files are written under temporary names (`.map.csv.partial`) and renamed by
//! [`CsvMap::finish`], so a file with its final name is always whole.

use super::{Layout, partial};
use crate::output::chunk::{BufferPool, Chunk, ChunkEncoder, ChunkSink};
use crate::output::columns::{Kind, Table};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Rows a spreadsheet shows at most (Excel, LibreOffice Calc), header included.
pub const SPREADSHEET_ROWS: u64 = 1_048_576;

/// Appends the shortest decimal that reads back to the same f64, e.g. `0.1`, `1e-7`,
/// `250.0`, `1e+16`: what a spreadsheet and every CSV parser take as is. zmij (Schubfach)
/// gives the same digits as Ryū at about twice its speed, which matters at ~90 floats a row.
fn push_float(out: &mut Vec<u8>, value: f64) {
    let mut buffer = zmij::Buffer::new();
    out.extend_from_slice(buffer.format_finite(value).as_bytes());
}

/// The same for a value stored as f32: the shortest decimal that reads back to the f32.
fn push_float32(out: &mut Vec<u8>, value: f32) {
    let mut buffer = zmij::Buffer::new();
    out.extend_from_slice(buffer.format_finite(value).as_bytes());
}

/// How one written column's cells become text, decided once per file from its
/// [`Kind`]. Every cell that does not exist (NaN, or not finite) is empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellFormat {
    /// The shortest round-trip f64.
    Float,
    /// The same, −0 written as 0.
    UnsignedFloat,
    /// The shortest decimal of the value rounded to f32.
    Single,
    Flag,
    Count,
    Text,
    /// Coordinate `k` (0..6) of a pose column: the decimal that reads back to the pose.
    Pose(usize),
}

/// The field separator and decimal mark of a CSV file: `,` and `.` by default (what
/// every CSV parser reads); `;` or a tab with `,` for a spreadsheet in a decimal-comma
/// locale (`[output.csv] delimiter`, `decimal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvStyle {
    pub delimiter: u8,
    pub decimal: u8,
}

impl Default for CsvStyle {
    fn default() -> Self {
        CsvStyle {
            delimiter: b',',
            decimal: b'.',
        }
    }
}

/// The written columns of a CSV file: for each, its index in the table and its format.
pub type CsvColumns = Vec<(usize, CellFormat)>;

/// Every column of `table`, each in its own format (floats as f64).
pub fn all_columns<R: ?Sized>(table: &Table<R>) -> CsvColumns {
    let format = |kind: Kind| match kind {
        Kind::Float if table.unsigned_zero => CellFormat::UnsignedFloat,
        Kind::Float => CellFormat::Float,
        Kind::Flag => CellFormat::Flag,
        Kind::Count => CellFormat::Count,
        Kind::Text { .. } => CellFormat::Text,
    };
    (0..table.columns().len())
        .map(|j| match table.pose_of(j) {
            Some((_, k)) => (j, CellFormat::Pose(k)),
            None => (j, format(table.columns()[j].kind)),
        })
        .collect()
}

/// The written columns of a map: those of its layout, metrics in f32 when it says so.
fn layout_columns(layout: &Layout) -> CsvColumns {
    let all = all_columns(layout.table());
    let canonical = layout.canonical_indices();
    canonical
        .iter()
        .enumerate()
        .map(|(c, &j)| match all[j] {
            (j, CellFormat::Float) if layout.is_single(c) => (j, CellFormat::Single),
            other => other,
        })
        .collect()
}

/// The header line of `columns` of `table`, newline-terminated.
pub fn header<R: ?Sized>(table: &Table<R>, columns: &CsvColumns) -> String {
    let names: Vec<&str> = columns
        .iter()
        .map(|&(j, _)| table.columns()[j].name.as_str())
        .collect();
    format!("{}\n", names.join(","))
}

/// Appends rows `0..count` of `rows`, each newline-terminated. Each row's cells are
/// filled at once ([`Table::fill`]), so a row costs one call per group of columns.
pub fn push_rows<R: ?Sized>(
    out: &mut Vec<u8>,
    table: &Table<R>,
    rows: &R,
    count: usize,
    columns: &CsvColumns,
) {
    push_styled_rows(out, table, rows, count, columns, CsvStyle::default())
}

/// [`push_rows`] with a field separator and decimal mark.
pub fn push_styled_rows<R: ?Sized>(
    out: &mut Vec<u8>,
    table: &Table<R>,
    rows: &R,
    count: usize,
    columns: &CsvColumns,
    style: CsvStyle,
) {
    let mut numbers = vec![0.0; table.columns().len()];
    let poses: Vec<Option<&crate::output::columns::PoseOf<R>>> = columns
        .iter()
        .map(|&(j, _)| table.pose_of(j).map(|(pose, _)| pose))
        .collect();
    let mut pose_texts = crate::units::EdgeTexts::default();
    for i in 0..count {
        // Pose cells are written from the pose (`pose_texts`), not from these numbers.
        table.fill_numbers(rows, i, &mut numbers);
        for (c, &(j, format)) in columns.iter().enumerate() {
            if c > 0 {
                out.push(style.delimiter);
            }
            let start = out.len();
            let v = numbers[j];
            match format {
                CellFormat::Float if v.is_finite() => push_float(out, v),
                // `+ 0.0` turns −0 into 0.
                CellFormat::UnsignedFloat if v.is_finite() => push_float(out, v + 0.0),
                CellFormat::Single => {
                    let v = v as f32;
                    if v.is_finite() {
                        push_float32(out, v);
                    }
                }
                CellFormat::Flag if !v.is_nan() => out.push(if v == 1.0 { b'1' } else { b'0' }),
                CellFormat::Count if !v.is_nan() => {
                    out.extend_from_slice((v as u64).to_string().as_bytes())
                }
                CellFormat::Text => {
                    push_text(out, &table.text(rows, i, j), style.delimiter);
                    continue;
                }
                CellFormat::Pose(k) => {
                    let pose = poses[c].expect("a pose column");
                    let si = pose(rows, i).coordinates()[k];
                    pose_texts.push(out, si, k < 3);
                }
                _ => {}
            }
            if style.decimal != b'.' {
                for b in &mut out[start..] {
                    if *b == b'.' {
                        *b = style.decimal;
                    }
                }
            }
        }
        out.push(b'\n');
    }
}

/// A text cell as RFC 4180 has it: as is, or quoted (with its quotes doubled) when it
/// holds a comma, the field separator, a quote or a line break, so that a spreadsheet
/// reads one cell.
fn push_text(out: &mut Vec<u8>, text: &str, delimiter: u8) {
    if text.contains([',', '"', '\n', '\r', char::from(delimiter)]) {
        out.push(b'"');
        out.extend_from_slice(text.replace('"', "\"\"").as_bytes());
        out.push(b'"');
    } else {
        out.extend_from_slice(text.as_bytes());
    }
}

/// A whole CSV file of `count` rows: the header, then every row, every column.
pub fn write_table<R: ?Sized, W: Write>(
    out: &mut W,
    table: &Table<R>,
    rows: &R,
    count: usize,
) -> std::io::Result<()> {
    let columns = all_columns(table);
    out.write_all(header(table, &columns).as_bytes())?;
    let mut bytes = Vec::new();
    push_rows(&mut bytes, table, rows, count, &columns);
    out.write_all(&bytes)
}

/// The CSV rows of a chunk, newline-terminated.
pub fn encode_rows(layout: &Layout, chunk: &Chunk) -> Vec<u8> {
    let mut bytes = Vec::new();
    encode_rows_into(layout, chunk, &mut bytes);
    bytes
}

/// The same, appended to `bytes`.
pub fn encode_rows_into(layout: &Layout, chunk: &Chunk, bytes: &mut Vec<u8>) {
    bytes.reserve(layout.rows(chunk) * (12 * layout.names.len() + 8));
    let columns = layout_columns(layout);
    let rows = layout.rows(chunk);
    push_styled_rows(
        bytes,
        layout.table(),
        chunk,
        rows,
        &columns,
        layout.csv_style,
    );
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
    /// Row buffers given back to the encoder once written.
    buffers: BufferPool,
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
            buffers: BufferPool::default(),
        };
        map.header()?;
        Ok(map)
    }

    /// The final name of part `part` (`map.csv` when the map is not split).
    pub fn path_of(folder: &Path, part_rows: Option<u64>, part: u32) -> PathBuf {
        match part_rows {
            None => folder.join("map.csv"),
            Some(_) => folder.join(part_name(part)),
        }
    }

    fn header(&mut self) -> std::io::Result<()> {
        let delimiter = char::from(self.layout.csv_style.delimiter).to_string();
        writeln!(self.out, "{}", self.layout.names.join(&delimiter))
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
            buffers: BufferPool::default(),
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
    pub fn finish(self) -> std::io::Result<Vec<PathBuf>> {
        let (folder, part_rows) = (self.folder.clone(), self.part_rows);
        let at = self.close()?;
        Self::finish_parts(&folder, part_rows, at.part)
    }

    /// Flushes and syncs the map, still under its temporary names, and returns where it
    /// ends; [`CsvMap::finish_parts`] then gives it its final names.
    pub fn close(mut self) -> std::io::Result<CsvPosition> {
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        self.at.bytes = self.out.get_ref().metadata()?.len();
        Ok(self.at)
    }

    /// Renames parts 1 ..= `parts` of a closed map in `folder` to their final names. A
    /// part already renamed (a crash in between) is taken as it is, so this can be
    /// repeated.
    pub fn finish_parts(
        folder: &Path,
        part_rows: Option<u64>,
        parts: u32,
    ) -> std::io::Result<Vec<PathBuf>> {
        let mut files = Vec::new();
        for part in 1..=parts {
            let path = Self::path_of(folder, part_rows, part);
            match std::fs::rename(partial(&path), &path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound && path.exists() => {}
                Err(e) => return Err(e),
            }
            files.push(path);
        }
        Ok(files)
    }
}

/// Formats a chunk's CSV rows on the worker.
struct CsvEncoder(Layout, BufferPool);

impl ChunkEncoder for CsvEncoder {
    fn encode(&self, chunk: &Chunk) -> Vec<u8> {
        let mut bytes = self.1.take();
        encode_rows_into(&self.0, chunk, &mut bytes);
        bytes
    }
}

impl ChunkSink for CsvMap {
    fn encoder(&self) -> Option<Box<dyn ChunkEncoder>> {
        Some(Box::new(CsvEncoder(
            self.layout.clone(),
            self.buffers.clone(),
        )))
    }

    fn write(&mut self, chunk: &Chunk, encoded: Vec<u8>) -> std::io::Result<()> {
        self.write_rows(&encoded, chunk.poses.len() as u64)?;
        self.buffers.give(encoded);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::metrics::{MetricSettings, evaluate};
    use crate::output::Precision;
    use crate::output::reference::{Value, layout_cells};
    use crate::robot::{Vec3, presets};

    /// Row `i` as the writer formatted it before the column table: a cell at a time from
    /// the reference walk.
    fn reference_row(out: &mut Vec<u8>, layout: &Layout, chunk: &Chunk, i: usize) {
        let single = layout.precision == Precision::F32;
        let pose = chunk.poses[i].coordinates();
        layout_cells(layout, chunk, i, |c, value| {
            if c > 0 {
                out.push(b',');
            }
            let exact = if layout.reduced { 3 } else { 6 };
            match value {
                // The pose cells read back to the pose (see crate::units::edge_text).
                Some(Value::Number(_)) if c < exact => {
                    crate::units::push_edge_text(out, pose[c], c < 3)
                }
                None => {}
                Some(Value::Number(v)) if single && c >= if layout.reduced { 3 } else { 6 } => {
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

    /// The table-driven rows are the bytes of the reference rows, for every column set
    /// and precision, reachable poses or not.
    #[test]
    fn table_rows_are_the_reference_rows() {
        let robot = presets::preset("paper").expect("the paper preset");
        let mut settings = MetricSettings::for_robot(&robot);
        settings.dynamics = Some(crate::metrics::dynamic::DynamicSettings {
            accel: 5.0,
            angular_accel: 0.0,
        });
        let poses: Vec<Pose> = (0..40)
            .map(|k| {
                let t = k as f64 / 40.0;
                Pose::new(
                    Vec3::new(0.3 * t - 0.1, 0.05 * t, -0.35 - 0.5 * t),
                    Vec3::new(0.2 * t, -0.1 * t, 0.3 * t),
                )
            })
            .collect();
        let results = poses
            .iter()
            .map(|p| evaluate(&robot, p, robot.mode, &settings))
            .collect();
        let chunk = Chunk {
            first: 0,
            poses,
            results,
            reduced: Vec::new(),
        };
        let some = ["det_jx", "in_band_t", "cond", "singularity"].map(String::from);
        let all_dynamic = crate::metrics::dynamic::dynamic_columns();
        let one_dynamic = ["tau_accel_max_nm".to_string()];
        let dynamic: [&[String]; 3] = [&[], &one_dynamic, &all_dynamic];
        for (selected, dynamic) in [None, Some(&some[..])]
            .into_iter()
            .zip(dynamic.iter().cycle())
            .chain([(None, &dynamic[2])])
        {
            for precision in [Precision::F64, Precision::F32] {
                let layout = Layout::with_dynamics(false, selected, dynamic, precision);
                assert_eq!(layout.names.len(), layout.canonical_indices().len());
                let mut slow = Vec::new();
                for i in 0..chunk.poses.len() {
                    reference_row(&mut slow, &layout, &chunk, i);
                    slow.push(b'\n');
                }
                let fast = encode_rows(&layout, &chunk);
                assert!(
                    fast == slow,
                    "{selected:?} {precision:?}:\n{}\n{}",
                    String::from_utf8_lossy(&fast[..300]),
                    String::from_utf8_lossy(&slow[..300])
                );
            }
        }
    }

    /// Reduced rows too: the reference's cells, f64 or f32, with and without dynamics.
    #[test]
    fn reduced_table_rows_are_the_reference_rows() {
        let robot = presets::preset("paper").expect("the paper preset");
        let mut settings = MetricSettings::for_robot(&robot);
        settings.dynamics = Some(crate::metrics::dynamic::DynamicSettings {
            accel: 5.0,
            angular_accel: 0.0,
        });
        let set = crate::metrics::reduced::OrientationSet::grid(
            (-0.2, 0.2, 3),
            (0.0, 0.0, 1),
            (-0.3, 0.3, 3),
        )
        .expect("a set");
        let poses: Vec<Pose> = (0..12)
            .map(|k| {
                let t = k as f64 / 12.0;
                Pose::new(Vec3::new(1.6 * t - 0.8, 0.1, -0.3 - 0.6 * t), Vec3::zeros())
            })
            .collect();
        let reduced: Vec<_> = poses
            .iter()
            .map(|p| {
                crate::metrics::reduced::reduce_position(
                    &robot, p.position, &set, robot.mode, &settings,
                )
            })
            .collect();
        assert!(reduced.iter().any(|r| r.reachable_fraction == 0.0));
        assert!(reduced.iter().any(|r| r.reachable_fraction > 0.0));
        let chunk = Chunk {
            first: 0,
            poses,
            results: Vec::new(),
            reduced,
        };
        let dynamic = ["tau_hold_max_max_nm".to_string()];
        for precision in [Precision::F64, Precision::F32] {
            for layout in [
                Layout::new(true, None, precision),
                Layout::with_dynamics(true, Some(&["cond_max".to_string()]), &dynamic, precision),
            ] {
                let mut slow = Vec::new();
                for i in 0..chunk.poses.len() {
                    reference_row(&mut slow, &layout, &chunk, i);
                    slow.push(b'\n');
                }
                assert_eq!(
                    String::from_utf8_lossy(&encode_rows(&layout, &chunk)),
                    String::from_utf8_lossy(&slow)
                );
            }
        }
    }
}
