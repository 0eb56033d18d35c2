//! HDF5 maps for Python, MATLAB and h5dump: one 1-D dataset per column of the map's
//! [`Layout`] (the CSV names), indexed by row (pose, or position when reduced), chunked
//! with the standard shuffle + deflate filters so that any reader opens them.
//!
//! libhdf5's own deflate is slower than the evaluator, so the chunks are compressed on
//! the workers ([`ChunkSink::encode`]): each column's chunk is shuffled exactly as the
//! HDF5 shuffle filter does and deflated in the zlib format the deflate filter stores,
//! then [`ChunkSink::write`] hands the finished chunks to libhdf5 with `H5Dwrite_chunk`
//! (filter mask 0: every filter applied), in index order on one thread. One sweep chunk
//! is one HDF5 chunk; the last one is padded to full size with the fill value while the
//! dataset keeps the true length.
//!
//! Chunks can also be copied raw from another map of the same layout
//! ([`Hdf5Map::copy_chunks`]): that is how the parts of a run (checkpoint segments,
//! shards) are joined into exactly the file one uninterrupted run writes.
//!
//! Types: numbers are f64 (f32 for metrics when the layout says so; pose coordinates
//! always f64), NaN where a metric does not exist (unreachable poses); flags
//! (`reachable`, `in_band*`) are u8 0/1, with 255 ([`FLAG_MISSING`]) where the value does
//! not exist (`in_band*` of an unreachable pose: the cell map.csv leaves empty); counts
//! are u64 with [`COUNT_MISSING`] there. Those datasets carry the sentinel as their
//! fill value and as a `_FillValue` attribute of their own type, so that netCDF readers
//! (xarray, `engine="h5netcdf"`) turn it into NaN by themselves; h5py gives it as is
//! (`numpy.ma.masked_equal(f["in_band"][()], 255)`). `status` and
//! `singularity` are fixed-length, null-padded ASCII strings of [`TEXT_WIDTH`] bytes
//! (empty for unreachable poses). Each dataset has a `units` attribute ([`units_of`]).

mod encoder;

pub use encoder::{Hdf5Encoder, chunk_rows};

use super::{Layout, Precision};
use crate::output::chunk::{Chunk, ChunkEncoder, ChunkSink};
use crate::output::columns::{COUNT_MISSING, FLAG_MISSING, Kind, Table, count_cell, flag_cell};
use encoder::{BUFFERS, ENCODED_ERROR, ENCODED_OK, Store};
use hdf5::types::{FixedAscii, VarLenUnicode};
use hdf5::{Dataset, File, Location};
use std::path::{Path, PathBuf};

/// Bytes of the fixed-length string datasets of a map (`status`, `singularity`).
pub const TEXT_WIDTH: usize = crate::output::columns::MAP_TEXT_WIDTH;

/// The deflate level when none is chosen.
pub const DEFAULT_DEFLATE_LEVEL: u8 = 1;

/// How the datasets are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hdf5Options {
    /// 0: chunked without filters (uncompressed); 1-9: shuffle + deflate at that level.
    pub deflate_level: u8,
}

impl Default for Hdf5Options {
    fn default() -> Self {
        Hdf5Options {
            deflate_level: DEFAULT_DEFLATE_LEVEL,
        }
    }
}

/// The value of an HDF5 attribute: a UTF-8 string, an f64, an f64 array, a u64, a u64
/// array or an array of UTF-8 strings.
#[derive(Debug, Clone, PartialEq)]
pub enum AttributeValue {
    Text(String),
    Number(f64),
    Numbers(Vec<f64>),
    Integer(u64),
    Integers(Vec<u64>),
    Texts(Vec<String>),
}

/// Why an HDF5 map could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Hdf5MapError {
    #[error("deflate level {level} is not supported: use 0 (uncompressed) to 9")]
    Level { level: u8 },
    #[error("the chunk size must be at least 1")]
    ChunkSize,
    #[error("HDF5 error on '{path}' ({what}): {cause}")]
    Hdf5 {
        path: PathBuf,
        what: String,
        cause: String,
    },
    #[error("'{path}' is incomplete: {written} of {expected} poses written")]
    Incomplete {
        path: PathBuf,
        written: u64,
        expected: u64,
    },
}

pub use crate::output::columns::units_of;

/// Sets attribute `name` on `location`, replacing one of that name.
pub(crate) fn set_attribute(
    location: &Location,
    name: &str,
    value: &AttributeValue,
) -> hdf5::Result<()> {
    if location.attr(name).is_ok() {
        location.delete_attr(name)?;
    }
    match value {
        AttributeValue::Text(text) => {
            let text: VarLenUnicode = text
                .parse()
                .map_err(|e| hdf5::Error::from(format!("attribute text: {e}")))?;
            location
                .new_attr::<VarLenUnicode>()
                .create(name)?
                .write_scalar(&text)
        }
        AttributeValue::Number(v) => location.new_attr::<f64>().create(name)?.write_scalar(v),
        AttributeValue::Integer(v) => location.new_attr::<u64>().create(name)?.write_scalar(v),
        AttributeValue::Numbers(values) => location
            .new_attr_builder()
            .with_data(values.as_slice())
            .create(name)
            .map(|_| ()),
        AttributeValue::Integers(values) => location
            .new_attr_builder()
            .with_data(values.as_slice())
            .create(name)
            .map(|_| ()),
        AttributeValue::Texts(texts) => {
            let texts = texts
                .iter()
                .map(|t| t.parse::<VarLenUnicode>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| hdf5::Error::from(format!("attribute text: {e}")))?;
            location
                .new_attr_builder()
                .with_data(texts.as_slice())
                .create(name)
                .map(|_| ())
        }
    }
}

/// Writes a whole table of `count` rows to a new file at `path` (an atlas, a dynamics
/// run): one contiguous dataset per column, in table order, with its `units` attribute
/// (floats f64 with NaN where a value does not exist, flags u8 and counts u64 with
/// [`FLAG_MISSING`] and [`COUNT_MISSING`] there, also their `_FillValue`, text null-padded ASCII of the column's width, empty when it does not fit),
/// then `attributes` on the file.
pub fn write_table<R: ?Sized>(
    path: &Path,
    table: &Table<R>,
    rows: &R,
    count: usize,
    attributes: &[(&str, AttributeValue)],
) -> hdf5::Result<()> {
    let file = File::create(path)?;
    let width = table.columns().len();
    let mut cells = vec![0.0; width * count];
    for (i, row) in cells.chunks_exact_mut(width.max(1)).enumerate().take(count) {
        table.fill(rows, i, row);
    }
    for (j, column) in table.columns().iter().enumerate() {
        let values = || (0..count).map(|i| cells[i * width + j]);
        let texts = || (0..count).map(|i| table.text(rows, i, j));
        let name = column.name.as_str();
        let builder = || file.new_dataset_builder();
        let dataset = match column.kind {
            Kind::Float => {
                let v: Vec<f64> = values().collect();
                builder().with_data(v.as_slice()).create(name)?
            }
            Kind::Flag => {
                let v: Vec<u8> = values().map(flag_cell).collect();
                let dataset = builder().with_data(v.as_slice()).create(name)?;
                fill_value_attribute(&dataset, FLAG_MISSING)?;
                dataset
            }
            Kind::Count => {
                let v: Vec<u64> = values().map(count_cell).collect();
                let dataset = builder().with_data(v.as_slice()).create(name)?;
                fill_value_attribute(&dataset, COUNT_MISSING)?;
                dataset
            }
            Kind::Text { width: 24 } => text_dataset::<24>(&file, name, texts())?,
            Kind::Text { width: 32 } => text_dataset::<32>(&file, name, texts())?,
            Kind::Text { width: 256 } => text_dataset::<256>(&file, name, texts())?,
            Kind::Text { width } => {
                return Err(hdf5::Error::from(format!(
                    "column {name}: text of {width} bytes is not supported (24, 32 or 256)"
                )));
            }
        };
        set_attribute(
            &dataset,
            "units",
            &AttributeValue::Text(column.units.to_string()),
        )?;
    }
    for (name, value) in attributes {
        set_attribute(&file, name, value)?;
    }
    file.close()
}

/// The `_FillValue` attribute of a flag or count dataset: its sentinel, in the dataset's
/// own type (netCDF-4 and xarray require that).
fn fill_value_attribute<T: hdf5::H5Type>(dataset: &Dataset, value: T) -> hdf5::Result<()> {
    dataset
        .new_attr::<T>()
        .create("_FillValue")?
        .write_scalar(&value)
}

/// A dataset of `N`-byte ASCII texts (empty where a text does not fit).
fn text_dataset<'a, const N: usize>(
    file: &File,
    name: &str,
    texts: impl Iterator<Item = std::borrow::Cow<'a, str>>,
) -> hdf5::Result<Dataset> {
    let values: Vec<FixedAscii<N>> = texts
        .map(|t| FixedAscii::from_ascii(t.as_bytes()).unwrap_or_default())
        .collect();
    file.new_dataset_builder()
        .with_data(values.as_slice())
        .create(name)
}

/// An HDF5 map being written. Its datasets always have the full length of the map; a
/// file may hold only some of its chunks (a checkpoint segment, a shard), the others
/// reading as the fill value, until they are joined with [`Hdf5Map::copy_chunks`].
pub struct Hdf5Map {
    path: PathBuf,
    file: File,
    datasets: Vec<Dataset>,
    encoder: Hdf5Encoder,
    rows: u64,
    /// The next chunk index this file expects, once it has been given one.
    next_chunk: Option<u64>,
    written: u64,
    /// Reachable rows among those written (not those copied).
    reachable: u64,
}

/// libhdf5's error stacks repeat themselves over several lines; the operating system's
/// message (e.g. "No space left on device") is what a user needs.
fn short_cause(text: &str) -> String {
    if let Some(rest) = text.split("error message = '").nth(1)
        && let Some(message) = rest.split('\'').next()
    {
        return message.to_string();
    }
    text.lines().next().unwrap_or_default().to_string()
}

fn hdf5_error(path: &Path, what: impl Into<String>) -> impl FnOnce(hdf5::Error) -> Hdf5MapError {
    let path = path.to_path_buf();
    let what = what.into();
    move |e| Hdf5MapError::Hdf5 {
        path,
        what,
        cause: short_cause(&e.to_string()),
    }
}

impl Hdf5Map {
    /// Creates (truncates) the file at `path` with one dataset per column of `layout` of
    /// length `rows`, chunked by `chunk_size` rows (the sweep's), and the root
    /// attributes `hexamap_version`, `pose_count` (rows), `chunk_size`, `deflate_level`,
    /// `precision`, then `root_attributes` (which replace any of the same name).
    pub fn create(
        path: &Path,
        layout: &Layout,
        rows: u64,
        chunk_size: usize,
        options: Hdf5Options,
        root_attributes: &[(&str, AttributeValue)],
    ) -> Result<Self, Hdf5MapError> {
        let level = options.deflate_level;
        if level > 9 {
            return Err(Hdf5MapError::Level { level });
        }
        if chunk_size == 0 {
            return Err(Hdf5MapError::ChunkSize);
        }
        let chunk = chunk_rows(rows, chunk_size);
        let file = File::create(path).map_err(hdf5_error(path, "create"))?;
        let kinds: Vec<Store> = (0..layout.names.len())
            .map(|c| Store::of(layout, c))
            .collect();
        let mut datasets = Vec::with_capacity(kinds.len());
        for (c, (name, kind)) in layout.names.iter().zip(&kinds).enumerate() {
            let builder = file.new_dataset_builder();
            let builder = match kind {
                Store::Number => builder.empty::<f64>().fill_value(f64::NAN),
                Store::Single => builder.empty::<f32>().fill_value(f32::NAN),
                Store::Flag => builder.empty::<u8>().fill_value(FLAG_MISSING),
                Store::Count => builder.empty::<u64>().fill_value(COUNT_MISSING),
                Store::Text => builder.empty::<FixedAscii<TEXT_WIDTH>>(),
            };
            let mut builder = if rows == 0 {
                // An empty map: chunk 1 needs a resizable extent.
                builder.shape((0..,)).chunk(1)
            } else {
                builder.shape(rows as usize).chunk(chunk)
            };
            if level > 0 {
                builder = builder.shuffle().deflate(level);
            }
            let dataset = builder
                .create(name.as_str())
                .map_err(hdf5_error(path, format!("dataset {name}")))?;
            set_attribute(
                &dataset,
                "units",
                &AttributeValue::Text(layout.column(c).units.to_string()),
            )
            .map_err(hdf5_error(path, format!("units of {name}")))?;
            match kind {
                Store::Flag => fill_value_attribute(&dataset, FLAG_MISSING),
                Store::Count => fill_value_attribute(&dataset, COUNT_MISSING),
                _ => Ok(()),
            }
            .map_err(hdf5_error(path, format!("_FillValue of {name}")))?;
            datasets.push(dataset);
        }
        let precision = match layout.precision {
            Precision::F64 => "f64",
            Precision::F32 => "f32 (metrics; pose coordinates f64)",
        };
        let own = [
            (
                "hexamap_version",
                AttributeValue::Text(env!("CARGO_PKG_VERSION").to_string()),
            ),
            ("pose_count", AttributeValue::Integer(rows)),
            ("chunk_size", AttributeValue::Integer(chunk as u64)),
            ("deflate_level", AttributeValue::Integer(level as u64)),
            ("precision", AttributeValue::Text(precision.to_string())),
        ];
        let given = root_attributes.iter().map(|(n, v)| (*n, v));
        for (name, value) in own.iter().map(|(n, v)| (*n, v)).chain(given) {
            set_attribute(&file, name, value)
                .map_err(hdf5_error(path, format!("attribute {name}")))?;
        }
        Ok(Hdf5Map {
            path: path.to_path_buf(),
            file,
            datasets,
            encoder: Hdf5Encoder::new(layout, rows, chunk, level),
            rows,
            next_chunk: None,
            written: 0,
            reachable: 0,
        })
    }

    /// Rows per HDF5 chunk.
    pub fn chunk_size(&self) -> usize {
        self.encoder.chunk
    }

    /// The encoder a worker runs on a chunk before [`ChunkSink::write`] (also given by
    /// [`ChunkSink::encoder`]).
    pub fn chunk_encoder(&self) -> Hdf5Encoder {
        self.encoder.clone()
    }

    /// Rows written to (or copied into) this file.
    pub fn rows_written(&self) -> u64 {
        self.written
    }

    /// Rows of chunk `k`.
    fn rows_of(&self, k: u64) -> u64 {
        let chunk = self.encoder.chunk as u64;
        chunk.min(self.rows.saturating_sub(k * chunk))
    }

    /// Checks that chunk `k` of `len` rows is the next this file takes.
    fn accept(&mut self, k: u64, len: u64) -> std::io::Result<()> {
        let chunk = self.encoder.chunk as u64;
        if self.next_chunk.is_some_and(|next| next != k) || len != self.rows_of(k) || len == 0 {
            return Err(std::io::Error::other(format!(
                "HDF5 map '{}': chunk {k} of {len} rows out of order or not of {chunk} rows (next expected {:?})",
                self.path.display(),
                self.next_chunk
            )));
        }
        self.next_chunk = Some(k + 1);
        self.written += len;
        Ok(())
    }

    /// Copies chunks `chunks` of every dataset from the map at `source` (same layout and
    /// chunking) as stored, without decompressing them.
    pub fn copy_chunks(
        &mut self,
        source: &Path,
        chunks: std::ops::Range<u64>,
    ) -> Result<(), Hdf5MapError> {
        let from = File::open(source).map_err(hdf5_error(source, "open"))?;
        let mut buffer = Vec::new();
        for k in chunks {
            let len = self.rows_of(k);
            self.accept(k, len).map_err(|e| Hdf5MapError::Hdf5 {
                path: self.path.clone(),
                what: "copy".into(),
                cause: e.to_string(),
            })?;
            let offset: [hdf5_sys::h5::hsize_t; 1] = [k * self.encoder.chunk as u64];
            for (dataset, name) in self.datasets.iter().zip(&self.encoder.layout.names) {
                let fail = |message: String| Hdf5MapError::Hdf5 {
                    path: source.to_path_buf(),
                    what: format!("chunk {k} of {name}"),
                    cause: short_cause(&message),
                };
                let input = from
                    .dataset(name)
                    .map_err(hdf5_error(source, format!("dataset {name}")))?;
                let mut filters: u32 = 0;
                let mut size: hdf5_sys::h5::hsize_t = 0;
                let mut address: hdf5_sys::h5::haddr_t = 0;
                hdf5::sync::sync(|| {
                    // SAFETY: the dataset id is open, `offset` has one entry for the 1-D
                    // dataset, and the out-pointers are live locals.
                    let status = unsafe {
                        hdf5_sys::h5d::H5Dget_chunk_info_by_coord(
                            input.id(),
                            offset.as_ptr(),
                            &mut filters,
                            &mut address,
                            &mut size,
                        )
                    };
                    hdf5::h5check(status).map(|_| ())
                })
                .map_err(|e| fail(format!("chunk info: {e}")))?;
                if size == 0 {
                    return Err(fail("the chunk is missing".into()));
                }
                buffer.resize(size as usize, 0);
                hdf5::sync::sync(|| {
                    // SAFETY: as above; `buffer` holds `size` bytes, the chunk's stored size.
                    let status = unsafe {
                        hdf5_sys::h5d::H5Dread_chunk(
                            input.id(),
                            hdf5_sys::h5p::H5P_DEFAULT,
                            offset.as_ptr(),
                            &mut filters,
                            buffer.as_mut_ptr().cast(),
                        )
                    };
                    hdf5::h5check(status).map(|_| ())
                })
                .map_err(|e| fail(format!("read: {e}")))?;
                hdf5::sync::sync(|| {
                    // SAFETY: as for H5Dwrite_chunk in `write`.
                    let status = unsafe {
                        hdf5_sys::h5d::H5Dwrite_chunk(
                            dataset.id(),
                            hdf5_sys::h5p::H5P_DEFAULT,
                            filters,
                            offset.as_ptr(),
                            buffer.len(),
                            buffer.as_ptr().cast(),
                        )
                    };
                    hdf5::h5check(status).map(|_| ())
                })
                .map_err(|e| fail(format!("write: {e}")))?;
            }
        }
        Ok(())
    }

    /// Sets the root attributes `reachable_count` (of the rows written, not copied) and
    /// `end_time_unix_s`, then `attributes` (replacing any of the same name), and closes
    /// the file. Fails unless `expected_rows` rows were written.
    pub fn finish(
        self,
        expected_rows: u64,
        attributes: &[(&str, AttributeValue)],
    ) -> Result<(), Hdf5MapError> {
        let path = self.path.clone();
        if self.written != expected_rows {
            return Err(Hdf5MapError::Incomplete {
                path,
                written: self.written,
                expected: expected_rows,
            });
        }
        let end = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(f64::NAN);
        let own = [
            ("reachable_count", AttributeValue::Integer(self.reachable)),
            ("end_time_unix_s", AttributeValue::Number(end)),
        ];
        let given = attributes.iter().map(|(n, v)| (*n, v));
        for (name, value) in own.iter().map(|(n, v)| (*n, v)).chain(given) {
            set_attribute(&self.file, name, value)
                .map_err(hdf5_error(&path, format!("attribute {name}")))?;
        }
        self.close()
    }

    /// Flushes and closes the file as it is (a segment of a longer run).
    pub fn close(self) -> Result<(), Hdf5MapError> {
        let path = self.path.clone();
        let Hdf5Map { file, datasets, .. } = self;
        drop(datasets);
        file.flush().map_err(hdf5_error(&path, "flush"))?;
        file.close().map_err(hdf5_error(&path, "close"))?;
        // libhdf5 does not fsync: make the closed file durable before a checkpoint
        // names it.
        std::fs::File::open(&path)
            .and_then(|f| f.sync_all())
            .map_err(|e| Hdf5MapError::Hdf5 {
                path,
                what: "sync".into(),
                cause: e.to_string(),
            })
    }
}

impl ChunkSink for Hdf5Map {
    fn encoder(&self) -> Option<Box<dyn ChunkEncoder>> {
        Some(Box::new(self.encoder.clone()))
    }

    fn write(&mut self, chunk: &Chunk, encoded: Vec<u8>) -> std::io::Result<()> {
        let shown = self.path.display().to_string();
        let fail =
            |message: String| std::io::Error::other(format!("HDF5 map '{shown}': {message}"));
        let len = chunk.poses.len() as u64;
        let size = self.encoder.chunk as u64;
        if !chunk.first.is_multiple_of(size) {
            return Err(fail(format!(
                "chunk at row {} does not start an HDF5 chunk of {size} rows",
                chunk.first
            )));
        }
        match encoded.first() {
            Some(&ENCODED_OK) => {}
            Some(&ENCODED_ERROR) => {
                return Err(fail(String::from_utf8_lossy(&encoded[1..]).into()));
            }
            _ => return Err(fail("chunk was not encoded by this writer".into())),
        }
        let mut parts = Vec::with_capacity(self.datasets.len());
        let mut rest = &encoded[1..];
        for _ in &self.datasets {
            let (length, tail) = rest
                .split_first_chunk::<8>()
                .ok_or_else(|| fail("truncated chunk".into()))?;
            let length = u64::from_le_bytes(*length) as usize;
            if tail.len() < length {
                return Err(fail("truncated chunk".into()));
            }
            let (part, tail) = tail.split_at(length);
            parts.push(part);
            rest = tail;
        }
        self.accept(chunk.first / size, len)?;
        self.reachable += chunk.results.iter().filter(|r| r.is_ok()).count() as u64;
        self.reachable += chunk
            .reduced
            .iter()
            .filter(|r| r.reachable_fraction > 0.0)
            .count() as u64;
        let offset: [hdf5_sys::h5::hsize_t; 1] = [chunk.first];
        let names = &self.encoder.layout.names;
        hdf5::sync::sync(|| -> std::io::Result<()> {
            for ((dataset, part), name) in self.datasets.iter().zip(&parts).zip(names) {
                // SAFETY: the dataset id is open, `offset` has one entry for the 1-D
                // dataset, and `part` is a live buffer of `part.len()` bytes.
                let status = unsafe {
                    hdf5_sys::h5d::H5Dwrite_chunk(
                        dataset.id(),
                        hdf5_sys::h5p::H5P_DEFAULT,
                        0,
                        offset.as_ptr(),
                        part.len(),
                        part.as_ptr().cast(),
                    )
                };
                hdf5::h5check(status).map_err(|e| {
                    fail(format!(
                        "writing chunk at row {} of {name}: {}",
                        chunk.first,
                        short_cause(&e.to_string())
                    ))
                })?;
            }
            Ok(())
        })?;
        drop(parts);
        BUFFERS.give(encoded);
        Ok(())
    }
}
