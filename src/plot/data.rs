//! What the pictures read: a grid study's map (map.h5, or the CSV of a run that wrote
//! only CSV) with its grid axes, and an atlas's refined singularity points.
//!
//! Map rows are stored in grid order (the last axis of `grid_axes` fastest), so a cell's
//! row is found from its multi-index; the grid comes from map.h5's `grid_axes` and
//! `grid_axis_*` attributes, or from summary.json's `grid_axes` and `grid_axis_values`
//! beside the CSV.

use super::PlotError;
use std::path::{Path, PathBuf};

/// The band on the eigenvalues when the map does not say (docs/model.md#band).
pub const DEFAULT_BAND: (f64, f64) = (1.0 / 9.0, 9.0);

/// One grid axis: its coordinate (`x` … `yaw`) and its values (mm or degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub name: String,
    pub values: Vec<f64>,
}

impl Axis {
    /// The unit of the axis values: `mm` for positions, `deg` for angles.
    pub fn unit(&self) -> &'static str {
        if ["x", "y", "z"].contains(&self.name.as_str()) {
            "mm"
        } else {
            "deg"
        }
    }

    /// The index of the value nearest to `v`.
    pub fn nearest(&self, v: f64) -> usize {
        let mut best = 0;
        for (k, a) in self.values.iter().enumerate() {
            if (a - v).abs() < (self.values[best] - v).abs() {
                best = k;
            }
        }
        best
    }

    /// The cell edges: midpoints between neighbouring values, the outer ones half a step
    /// beyond the ends (one value: ±0.5 around it).
    pub fn edges(&self) -> Vec<f64> {
        let v = &self.values;
        if v.len() == 1 {
            return vec![v[0] - 0.5, v[0] + 0.5];
        }
        let mut edges = Vec::with_capacity(v.len() + 1);
        edges.push(v[0] - (v[1] - v[0]) / 2.0);
        edges.extend(v.windows(2).map(|w| (w[0] + w[1]) / 2.0));
        let n = v.len();
        edges.push(v[n - 1] + (v[n - 1] - v[n - 2]) / 2.0);
        edges
    }
}

enum Source {
    Hdf5(hdf5::File),
    /// The CSV parts in row order.
    Csv(Vec<PathBuf>),
}

/// A grid study's map, opened for reading columns.
pub struct GridMap {
    /// The file named by the user (map.h5 or map.csv), for messages.
    pub path: PathBuf,
    /// The grid axes in storage order (the last fastest).
    pub axes: Vec<Axis>,
    /// Rows are positions reduced over an orientation set.
    pub reduced: bool,
    /// The eigenvalue band of the run.
    pub band: (f64, f64),
    /// The column names present.
    pub columns: Vec<String>,
    /// summary.json of the run, when it is beside the map.
    pub summary: Option<serde_json::Value>,
    source: Source,
}

fn input(path: &Path, message: impl Into<String>) -> PlotError {
    PlotError::Input {
        path: path.into(),
        message: message.into(),
    }
}

impl GridMap {
    /// Opens `path`: a map.h5, a map.csv (or map-001.csv), or a run's output folder
    /// (map.h5 preferred, else its CSV).
    pub fn open(path: &Path) -> Result<GridMap, PlotError> {
        let path = if path.is_dir() {
            let h5 = path.join("map.h5");
            let csv = path.join("map.csv");
            let first_part = path.join("map-001.csv");
            [h5, csv, first_part]
                .into_iter()
                .find(|p| p.exists())
                .ok_or_else(|| {
                    input(
                        path,
                        "no map.h5 or map.csv in this folder: run `hexamap map` on a grid study first",
                    )
                })?
        } else {
            path.to_path_buf()
        };
        if !path.exists() {
            return Err(input(
                &path,
                "no such file: give a map.h5, map.csv or output folder",
            ));
        }
        let folder = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let summary = read_summary(&folder.join("summary.json"))?;
        let is_csv = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        if is_csv {
            Self::open_csv(path, folder, summary)
        } else {
            Self::open_hdf5(path, summary)
        }
    }

    fn open_hdf5(path: PathBuf, summary: Option<serde_json::Value>) -> Result<GridMap, PlotError> {
        let file = hdf5::File::open(&path).map_err(|e| {
            input(
                &path,
                format!("cannot open as HDF5 ({e}): give a map.h5 written by `hexamap map`"),
            )
        })?;
        let text = |name: &str| -> Option<String> {
            let attr = file.attr(name).ok()?;
            attr.read_scalar::<hdf5::types::VarLenUnicode>()
                .ok()
                .map(|s| s.as_str().to_string())
        };
        let numbers =
            |name: &str| -> Option<Vec<f64>> { file.attr(name).ok()?.read_raw::<f64>().ok() };
        // An array of names; maps of earlier builds hold one text, "z,y,x".
        let axis_names = || -> Option<Vec<String>> {
            let attr = file.attr("grid_axes").ok()?;
            match attr.read_raw::<hdf5::types::VarLenUnicode>() {
                Ok(names) if attr.ndim() == 1 => {
                    Some(names.iter().map(|n| n.as_str().to_string()).collect())
                }
                _ => text("grid_axes").map(|t| t.split(',').map(str::to_string).collect()),
            }
        };
        let axis_names = axis_names().ok_or_else(|| {
            input(
                &path,
                "not a grid study (no `grid_axes` attribute): heatmaps need a map of a grid sampler",
            )
        })?;
        let mut axes = Vec::new();
        for name in axis_names.iter().map(String::as_str) {
            let unit = if ["x", "y", "z"].contains(&name) {
                "mm"
            } else {
                "deg"
            };
            let key = format!("grid_axis_{name}_{unit}");
            let values = numbers(&key).ok_or_else(|| {
                input(
                    &path,
                    format!("attribute `{key}` is missing or not numbers"),
                )
            })?;
            axes.push(Axis {
                name: name.to_string(),
                values,
            });
        }
        let reduced = file
            .attr("reduced")
            .ok()
            .and_then(|a| a.read_scalar::<u64>().ok())
            .is_some_and(|v| v == 1);
        let band = numbers("band")
            .filter(|b| b.len() == 2)
            .map_or(DEFAULT_BAND, |b| (b[0], b[1]));
        let columns = file
            .member_names()
            .map_err(|e| input(&path, format!("listing datasets: {e}")))?;
        let map = GridMap {
            path,
            axes,
            reduced,
            band,
            columns,
            summary,
            source: Source::Hdf5(file),
        };
        map.check_rows()?;
        Ok(map)
    }

    fn open_csv(
        path: PathBuf,
        folder: PathBuf,
        summary: Option<serde_json::Value>,
    ) -> Result<GridMap, PlotError> {
        let summary_path = folder.join("summary.json");
        let s = summary.as_ref().ok_or_else(|| {
            input(
                &summary_path,
                "missing: a CSV map needs the summary.json of its run beside it for the grid axes",
            )
        })?;
        let names: Vec<String> = s["grid_axes"]
            .as_array()
            .ok_or_else(|| {
                input(
                    &summary_path,
                    "no `grid_axes`: not a grid study (heatmaps need a map of a grid sampler)",
                )
            })?
            .iter()
            .filter_map(|v| v.as_str().map(String::from))
            .collect();
        let mut axes = Vec::new();
        for name in names {
            let unit = if ["x", "y", "z"].contains(&name.as_str()) {
                "mm"
            } else {
                "deg"
            };
            let key = format!("{name}_{unit}");
            let values: Vec<f64> = s["grid_axis_values"][&key]
                .as_array()
                .ok_or_else(|| {
                    input(
                        &summary_path,
                        format!("`grid_axis_values.{key}` is missing"),
                    )
                })?
                .iter()
                .filter_map(|v| v.as_f64())
                .collect();
            axes.push(Axis { name, values });
        }
        let reduced = s["reduced"].as_bool().unwrap_or(false);
        let parts = if path.file_name().is_some_and(|n| n == "map-001.csv") {
            let mut parts = Vec::new();
            for k in 1.. {
                let part = folder.join(format!("map-{k:03}.csv"));
                if !part.exists() {
                    break;
                }
                parts.push(part);
            }
            parts
        } else {
            vec![path.clone()]
        };
        let (mut reader, _) = map_csv_reader(&parts[0])?;
        let columns = reader
            .headers()
            .map_err(|e| input(&parts[0], format!("header: {e}")))?
            .iter()
            .map(String::from)
            .collect();
        let map = GridMap {
            path,
            axes,
            reduced,
            band: DEFAULT_BAND,
            columns,
            summary,
            source: Source::Csv(parts),
        };
        map.check_rows()?;
        Ok(map)
    }

    /// The number of grid cells (rows of the map).
    pub fn cells(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    fn check_rows(&self) -> Result<(), PlotError> {
        if let Source::Hdf5(file) = &self.source
            && let Some(first) = self.columns.iter().find(|c| c.as_str() != "status")
            && let Ok(ds) = file.dataset(first)
            && ds.size() != self.cells()
        {
            return Err(input(
                &self.path,
                format!(
                    "{} rows but the grid has {} cells: the map is incomplete (a stopped run? finish it with `hexamap map --resume`)",
                    ds.size(),
                    self.cells()
                ),
            ));
        }
        Ok(())
    }

    /// The values of column `name`, one per row (NaN where empty; flags as 0/1).
    pub fn column(&self, name: &str) -> Result<Vec<f64>, PlotError> {
        if !self.columns.iter().any(|c| c == name) {
            return Err(input(&self.path, format!("no column `{name}`")));
        }
        let values = match &self.source {
            Source::Hdf5(file) => {
                let ds = file
                    .dataset(name)
                    .map_err(|e| input(&self.path, format!("dataset `{name}`: {e}")))?;
                read_numbers(&ds)
                    .map_err(|e| input(&self.path, format!("dataset `{name}`: {e}")))?
            }
            Source::Csv(parts) => {
                let mut values = Vec::with_capacity(self.cells());
                for part in parts {
                    read_csv_column(part, name, &mut values)?;
                }
                values
            }
        };
        if values.len() != self.cells() {
            return Err(input(
                &self.path,
                format!(
                    "{} rows of `{name}` but the grid has {} cells: the map is incomplete",
                    values.len(),
                    self.cells()
                ),
            ));
        }
        Ok(values)
    }

    /// The row of the cell at `index` (one entry per axis).
    pub fn row(&self, index: &[usize]) -> usize {
        index
            .iter()
            .zip(&self.axes)
            .fold(0, |row, (&i, axis)| row * axis.values.len() + i)
    }
}

fn read_summary(path: &Path) -> Result<Option<serde_json::Value>, PlotError> {
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| input(path, format!("not valid JSON ({e}): rerun the study"))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(PlotError::Io {
            path: path.into(),
            source,
        }),
    }
}

fn read_numbers(ds: &hdf5::Dataset) -> hdf5::Result<Vec<f64>> {
    use crate::output::columns::{COUNT_MISSING, FLAG_MISSING};
    use hdf5::types::{IntSize, TypeDescriptor};
    Ok(match ds.dtype()?.to_descriptor()? {
        // The writers' "does not exist" sentinels read as NaN, as an empty CSV cell does.
        TypeDescriptor::Unsigned(IntSize::U1) => ds
            .read_raw::<u8>()?
            .into_iter()
            .map(|v| {
                if v == FLAG_MISSING {
                    f64::NAN
                } else {
                    f64::from(v)
                }
            })
            .collect(),
        TypeDescriptor::Unsigned(_) => ds
            .read_raw::<u64>()?
            .into_iter()
            .map(|v| {
                if v == COUNT_MISSING {
                    f64::NAN
                } else {
                    v as f64
                }
            })
            .collect(),
        TypeDescriptor::Float(_) => ds.read_raw::<f64>()?,
        other => return Err(format!("{other} is not a number type").into()),
    })
}

/// A reader of a map's CSV, whatever its `[output.csv]` field separator (`,`, `;` or a
/// tab, told by the header line), and whether its decimal mark is a comma (the
/// separator is not).
fn map_csv_reader(path: &Path) -> Result<(csv::Reader<std::fs::File>, bool), PlotError> {
    use std::io::BufRead;
    let file =
        std::fs::File::open(path).map_err(|e| input(path, format!("cannot read as CSV: {e}")))?;
    let mut header = String::new();
    std::io::BufReader::new(&file)
        .read_line(&mut header)
        .map_err(|e| input(path, format!("cannot read as CSV: {e}")))?;
    let delimiter = [b',', b';', b'\t']
        .into_iter()
        .find(|d| header.as_bytes().contains(d))
        .unwrap_or(b',');
    let reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .from_path(path)
        .map_err(|e| input(path, format!("cannot read as CSV: {e}")))?;
    Ok((reader, delimiter != b','))
}

fn read_csv_column(path: &Path, name: &str, out: &mut Vec<f64>) -> Result<(), PlotError> {
    let (mut reader, decimal_comma) = map_csv_reader(path)?;
    let k = reader
        .headers()
        .map_err(|e| input(path, format!("header: {e}")))?
        .iter()
        .position(|c| c == name)
        .ok_or_else(|| input(path, format!("no column `{name}`")))?;
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| input(path, format!("line {}: {e}", line + 2)))?;
        let cell = record.get(k).unwrap_or("");
        let cell = if decimal_comma {
            std::borrow::Cow::Owned(cell.replace(',', "."))
        } else {
            std::borrow::Cow::Borrowed(cell)
        };
        let value = if cell.is_empty() {
            f64::NAN
        } else {
            cell.parse::<f64>().map_err(|_| {
                input(
                    path,
                    format!(
                        "line {}, column `{name}`: '{cell}' is not a number",
                        line + 2
                    ),
                )
            })?
        };
        out.push(value);
    }
    Ok(())
}

/// The kind of a refined atlas point (the atlas's `type` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointType {
    /// Type I, serial: some ti_j = 0.
    Serial,
    /// Type II, parallel: det Jx = 0.
    Parallel,
    /// Type III: both.
    Both,
    /// The workspace boundary.
    Boundary,
}

impl PointType {
    fn parse(text: &str) -> Option<PointType> {
        match text {
            "I" => Some(PointType::Serial),
            "II" => Some(PointType::Parallel),
            "III" => Some(PointType::Both),
            "boundary" => Some(PointType::Boundary),
            _ => None,
        }
    }

    /// The legend text.
    pub fn label(self) -> &'static str {
        match self {
            PointType::Serial => "type I (ti = 0)",
            PointType::Parallel => "type II (det Jx = 0)",
            PointType::Both => "type III (both)",
            PointType::Boundary => "boundary",
        }
    }
}

/// A refined singularity point: its pose (mm, degrees) and type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtlasPoint {
    pub pose: [f64; 6],
    pub kind: PointType,
}

/// The coordinate names in pose order.
pub const COORDINATES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Reads the refined points of an atlas: `atlas.csv`, `atlas.h5`, or a folder holding
/// either.
pub fn read_atlas(path: &Path) -> Result<Vec<AtlasPoint>, PlotError> {
    let path = if path.is_dir() {
        let csv = path.join("atlas.csv");
        let h5 = path.join("atlas.h5");
        [csv, h5].into_iter().find(|p| p.exists()).ok_or_else(|| {
            input(
                path,
                "no atlas.csv or atlas.h5 in this folder: run `hexamap atlas` first",
            )
        })?
    } else {
        path.to_path_buf()
    };
    let pose_columns = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"];
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut points = Vec::new();
    if is_csv {
        let mut reader = csv::Reader::from_path(&path)
            .map_err(|e| input(&path, format!("cannot read as CSV: {e}")))?;
        let headers = reader
            .headers()
            .map_err(|e| input(&path, format!("header: {e}")))?
            .clone();
        let find = |name: &str| {
            headers.iter().position(|h| h == name).ok_or_else(|| {
                input(
                    &path,
                    format!("no column `{name}`: not an atlas.csv of `hexamap atlas`"),
                )
            })
        };
        let pose_at: Vec<usize> = pose_columns
            .iter()
            .map(|c| find(c))
            .collect::<Result<_, _>>()?;
        let type_at = find("type")?;
        for (line, record) in reader.records().enumerate() {
            let line = line + 2;
            let record = record.map_err(|e| input(&path, format!("line {line}: {e}")))?;
            let mut pose = [0.0; 6];
            for (slot, &k) in pose.iter_mut().zip(&pose_at) {
                let cell = record.get(k).unwrap_or("");
                *slot = cell.parse().map_err(|_| {
                    input(&path, format!("line {line}: '{cell}' is not a coordinate"))
                })?;
            }
            let cell = record.get(type_at).unwrap_or("");
            let kind = PointType::parse(cell).ok_or_else(|| {
                input(
                    &path,
                    format!("line {line}: unknown type '{cell}' (I, II, III or boundary)"),
                )
            })?;
            points.push(AtlasPoint { pose, kind });
        }
    } else {
        let file = hdf5::File::open(&path).map_err(|e| {
            input(
                &path,
                format!(
                    "cannot open as HDF5 ({e}): give the atlas.csv or atlas.h5 of `hexamap atlas`"
                ),
            )
        })?;
        let dataset = |name: &str| {
            file.dataset(name)
                .map_err(|e| input(&path, format!("dataset `{name}`: {e}: not an atlas.h5")))
        };
        let mut coordinates = Vec::new();
        for name in pose_columns {
            let values = dataset(name)?
                .read_raw::<f64>()
                .map_err(|e| input(&path, format!("dataset `{name}`: {e}")))?;
            coordinates.push(values);
        }
        let types = dataset("type")?
            .read_raw::<hdf5::types::FixedAscii<{ crate::output::hdf5::TEXT_WIDTH }>>()
            .map_err(|e| input(&path, format!("dataset `type`: {e}")))?;
        for (row, t) in types.iter().enumerate() {
            let kind = PointType::parse(t.as_str()).ok_or_else(|| {
                input(
                    &path,
                    format!("row {row} of `type`: unknown type '{}'", t.as_str()),
                )
            })?;
            let mut pose = [0.0; 6];
            for (slot, c) in pose.iter_mut().zip(&coordinates) {
                *slot = c.get(row).copied().unwrap_or(f64::NAN);
            }
            points.push(AtlasPoint { pose, kind });
        }
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_are_midpoints_and_half_steps() {
        let axis = Axis {
            name: "x".into(),
            values: vec![0.0, 10.0, 30.0],
        };
        assert_eq!(axis.edges(), vec![-5.0, 5.0, 20.0, 40.0]);
        assert_eq!(axis.nearest(19.0), 1);
        assert_eq!(axis.nearest(21.0), 2);
        assert_eq!(axis.unit(), "mm");
    }
}
