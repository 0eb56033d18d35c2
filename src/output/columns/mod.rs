//! THE column table: every column a map (per pose or reduced), an atlas or a dynamics
//! run writes, with its name (the CSV header, the HDF5 dataset name, the JSON key: never
//! rename one), its units (the HDF5 `units` attribute), its kind (how each format stores
//! it) and how its cells are computed from a row. The CSV, HDF5 and JSON writers walk
//! these tables; adding a column is one entry in its table plus its computation. The
//! map's tables are in `map.rs`; the atlas's in `run/atlas/tables.rs`, the dynamics
//! run's in `run/dynamics.rs`.
//!
//! Cells are filled a group at a time (a group is consecutive columns computed together,
//! e.g. `ti1` … `ti6`) into one row of f64, so a writer's per-row cost is one call per
//! group, not one per cell: the per-pose encoders are hot.

mod map;

pub use map::{
    MAP_TEXT_WIDTH, UNREACHABLE_SINGULARITY, map_table, one_row, pose_table, reduced_table,
    units_of,
};

use std::borrow::Cow;
use std::sync::Arc;

/// How a column's cells are stored, in every format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A number: the shortest round-trip decimal in CSV, f64 (or f32) in HDF5, a JSON
    /// number; empty (CSV) or NaN (HDF5) where it does not exist.
    Float,
    /// 0 or 1: `0`/`1` in CSV (empty where it does not exist), u8 in HDF5 (255,
    /// [`FLAG_MISSING`], where it does not exist, named by the dataset's `_FillValue`),
    /// a JSON integer.
    Flag,
    /// A whole number: decimal digits in CSV (empty where it does not exist), u64 in HDF5
    /// ([`COUNT_MISSING`] where it does not exist, named by `_FillValue`).
    Count,
    /// Text, as is in CSV; null-padded ASCII of `width` bytes in HDF5.
    Text { width: usize },
}

/// The HDF5 cell of a flag that does not exist (an unreachable pose's `in_band`): not 0
/// or 1, and the dataset's `_FillValue`, so that netCDF readers (xarray) mask it.
pub const FLAG_MISSING: u8 = u8::MAX;

/// The HDF5 cell of a count that does not exist (the atlas's `chain` of a boundary
/// crossing), likewise the dataset's `_FillValue`.
pub const COUNT_MISSING: u64 = u64::MAX;

/// A flag cell (0, 1, or NaN where it does not exist) as HDF5 stores it.
pub fn flag_cell(v: f64) -> u8 {
    if v.is_nan() {
        FLAG_MISSING
    } else {
        u8::from(v == 1.0)
    }
}

/// A count cell (NaN where it does not exist) as HDF5 stores it.
pub fn count_cell(v: f64) -> u64 {
    if v.is_nan() { COUNT_MISSING } else { v as u64 }
}

/// What a map does with a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Always written, and a float stays f64 whatever the precision (pose coordinates,
    /// `reachable`, `status`).
    Key,
    /// Written unless the study selects other metrics.
    Metric,
    /// Written when the study asks for its dynamic metric.
    Dynamic,
}

/// Where a column goes in the JSON object of one row (`hexamap pose --json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Json {
    /// Under its own name.
    Own,
    /// An element of the array `key`, which holds the consecutive columns that name it,
    /// in column order (`ti1` … `ti6` are `"ti": [6 numbers]`).
    In(&'static str),
    /// Both: under its own name and an element of the array `key`.
    OwnAndIn(&'static str),
    /// An element of the array of arrays `key`, `n` to an inner array (the directions
    /// `fe_min_dir_x` … `fe_max_dir_z` are `"fe_dir": [[x, y, z], …]`).
    Rows(&'static str, usize),
}

/// One column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    pub name: String,
    pub units: &'static str,
    pub kind: Kind,
    pub role: Role,
    /// The key under which `summary.json` gives this column's extremes, if it does.
    pub extremes: Option<String>,
    /// Its place in a row's JSON object.
    pub json: Json,
}

/// How the cells of a text column are computed from row `i` of a set of rows `R`.
pub type TextOf<R> = dyn Fn(&R, usize) -> Cow<'_, str> + Send + Sync;

/// One column of a group of mixed kinds: name, units, kind, whether `summary.json`
/// gives its extremes (under its name), its place in a row's JSON object.
type Spec = (String, &'static str, Kind, bool, Json);

/// How a group of consecutive columns is computed from row `i` of a set of rows `R`.
type FillNumbers<R> = Arc<dyn Fn(&R, usize, &mut [f64]) + Send + Sync>;
type FillText<R> = Box<TextOf<R>>;

/// The pose of row `i` of a set of rows `R`.
pub type PoseOf<R> = dyn Fn(&R, usize) -> crate::kinematics::Pose + Send + Sync;

enum Cells<R: ?Sized> {
    /// Writes the group's cells (NaN where a value does not exist).
    Numbers(FillNumbers<R>),
    /// The first coordinates of a pose, in mm and degrees: their cells are the f64 of
    /// [`crate::kinematics::Pose::to_mm_deg`], and the CSV writer writes the text that
    /// reads back to the pose exactly ([`crate::units::edge_text`]).
    Poses(Arc<PoseOf<R>>),
    /// The text of a one-column group.
    Text(FillText<R>),
}

struct Group<R: ?Sized> {
    start: usize,
    len: usize,
    cells: Cells<R>,
    /// Writes the cells of the group's columns that have [`Column::extremes`], in order
    /// (as many as `extremes_len`).
    extremes: Option<FillNumbers<R>>,
    extremes_len: usize,
}

/// The columns of one kind of row, in output order, and how to compute them from a set
/// of rows `R` (a map chunk, an atlas, a dynamics run's samples).
pub struct Table<R: ?Sized> {
    columns: Vec<Column>,
    groups: Vec<Group<R>>,
    /// For each column, its text group, if it is a text column.
    text: Vec<Option<usize>>,
    /// CSV writes −0 as `0.0` (the dynamics file always has; maps keep the sign).
    pub unsigned_zero: bool,
}

impl<R: ?Sized> Default for Table<R> {
    fn default() -> Self {
        Table {
            columns: Vec::new(),
            groups: Vec::new(),
            text: Vec::new(),
            unsigned_zero: false,
        }
    }
}

impl<R: ?Sized> Table<R> {
    /// Every column, in output order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The column names, in output order.
    pub fn names(&self) -> Vec<String> {
        self.columns.iter().map(|c| c.name.clone()).collect()
    }

    /// How many columns have [`Column::extremes`] (the cells [`Table::fill_extremes`]
    /// writes).
    pub fn extremes_len(&self) -> usize {
        self.groups.iter().map(|g| g.extremes_len).sum()
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// Appends a group of number, flag or count columns: `columns` gives each one's name
    /// and units, `fill` their cells of row `i` (as many as there are columns).
    pub fn numbers(
        &mut self,
        kind: Kind,
        role: Role,
        columns: Vec<(String, &'static str)>,
        fill: impl Fn(&R, usize, &mut [f64]) + Send + Sync + 'static,
    ) -> &mut Self {
        self.group(kind, role, columns, Cells::Numbers(Arc::new(fill)))
    }

    /// Appends the first `n` pose columns (`x_mm` …, see [`pose_columns`]) of the pose
    /// `pose` gives for row `i`.
    pub fn poses(
        &mut self,
        role: Role,
        n: usize,
        pose: impl Fn(&R, usize) -> crate::kinematics::Pose + Send + Sync + 'static,
    ) -> &mut Self {
        self.group(
            Kind::Float,
            role,
            pose_columns(n),
            Cells::Poses(Arc::new(pose)),
        )
    }

    /// For a pose column `c`, how the pose of a row is found and which coordinate
    /// (0..6: x, y, z, roll, pitch, yaw) the column holds.
    pub fn pose_of(&self, c: usize) -> Option<(&PoseOf<R>, usize)> {
        self.groups.iter().find_map(|g| match &g.cells {
            Cells::Poses(pose) if (g.start..g.start + g.len).contains(&c) => {
                Some((pose.as_ref(), c - g.start))
            }
            _ => None,
        })
    }

    /// Appends one text column.
    pub fn text_column(
        &mut self,
        name: &str,
        units: &'static str,
        width: usize,
        role: Role,
        text: impl Fn(&R, usize) -> Cow<'_, str> + Send + Sync + 'static,
    ) -> &mut Self {
        let columns = vec![(name.to_string(), units)];
        self.group(
            Kind::Text { width },
            role,
            columns,
            Cells::Text(Box::new(text)),
        )
    }

    /// Appends a group of number columns of mixed kinds ([`Spec`]s): `fill` their cells,
    /// `extremes` the cells of those whose extremes `summary.json` gives.
    fn mixed(
        &mut self,
        role: Role,
        columns: Vec<Spec>,
        fill: impl Fn(&R, usize, &mut [f64]) + Send + Sync + 'static,
        extremes: impl Fn(&R, usize, &mut [f64]) + Send + Sync + 'static,
    ) -> &mut Self {
        let start = self.columns.len();
        let specs: Vec<(Kind, bool, Json)> = columns.iter().map(|c| (c.2, c.3, c.4)).collect();
        let columns = columns.into_iter().map(|(n, u, ..)| (n, u)).collect();
        self.group(Kind::Float, role, columns, Cells::Numbers(Arc::new(fill)));
        for (c, (kind, extremes, json)) in self.columns[start..].iter_mut().zip(specs) {
            c.kind = kind;
            c.extremes = extremes.then(|| c.name.clone());
            c.json = json;
        }
        let group = self.groups.last_mut().expect("the group just added");
        group.extremes = Some(Arc::new(extremes));
        group.extremes_len = self.columns[start..]
            .iter()
            .filter(|c| c.extremes.is_some())
            .count();
        self
    }

    fn group(
        &mut self,
        kind: Kind,
        role: Role,
        columns: Vec<(String, &'static str)>,
        cells: Cells<R>,
    ) -> &mut Self {
        let text = matches!(cells, Cells::Text(_)).then_some(self.groups.len());
        self.groups.push(Group {
            start: self.columns.len(),
            len: columns.len(),
            cells,
            extremes: None,
            extremes_len: 0,
        });
        for (name, units) in columns {
            self.text.push(text);
            self.columns.push(Column {
                name,
                units,
                kind,
                role,
                extremes: None,
                json: Json::Own,
            });
        }
        self
    }

    /// Gives the columns of the last `n` groups their `summary.json` keys (see
    /// [`Column::extremes`]).
    fn extremes(&mut self, n: usize, key: impl Fn(&str) -> String) -> &mut Self {
        let groups = self.groups.len();
        for g in &mut self.groups[groups - n..] {
            if let Cells::Numbers(fill) = &g.cells {
                g.extremes = Some(fill.clone());
                g.extremes_len = g.len;
            }
            for c in &mut self.columns[g.start..g.start + g.len] {
                c.extremes = Some(key(&c.name));
            }
        }
        self
    }

    /// Places the last `n` columns in a row's JSON object (see [`Column::json`]).
    fn json(&mut self, n: usize, json: Json) -> &mut Self {
        let len = self.columns.len();
        for c in &mut self.columns[len - n..] {
            c.json = json;
        }
        self
    }

    /// Every cell of row `i` as an f64, in column order: flags 0 or 1, NaN where a value
    /// does not exist and in the text columns ([`Table::text`] gives those). `out` holds
    /// at least [`Table::columns`]`.len()` values.
    pub fn fill(&self, rows: &R, i: usize, out: &mut [f64]) {
        self.fill_cells(rows, i, out, true)
    }

    /// [`Table::fill`] without the pose columns' cells (left as they are): for a writer
    /// that writes those from the pose itself (the CSV's exact pose text).
    pub fn fill_numbers(&self, rows: &R, i: usize, out: &mut [f64]) {
        self.fill_cells(rows, i, out, false)
    }

    fn fill_cells(&self, rows: &R, i: usize, out: &mut [f64], with_poses: bool) {
        for g in &self.groups {
            let cells = &mut out[g.start..g.start + g.len];
            match &g.cells {
                Cells::Numbers(fill) => fill(rows, i, cells),
                Cells::Poses(pose) if with_poses => {
                    let values = pose(rows, i).to_mm_deg();
                    cells.copy_from_slice(&values[..cells.len()]);
                }
                Cells::Poses(_) => {}
                Cells::Text(_) => cells.fill(f64::NAN),
            }
        }
    }

    /// The cells of row `i` in the columns that have [`Column::extremes`], in column
    /// order: `out` holds as many values as there are such columns. Cheaper than
    /// [`Table::fill`] for the running summary, which reads no other cell.
    pub fn fill_extremes(&self, rows: &R, i: usize, out: &mut [f64]) {
        let mut at = 0;
        for g in &self.groups {
            if let Some(fill) = &g.extremes {
                let n = g.extremes_len;
                fill(rows, i, &mut out[at..at + n]);
                at += n;
            }
        }
    }

    /// The text of text column `c` in row `i` (empty for a column that is not text).
    pub fn text<'a>(&self, rows: &'a R, i: usize, c: usize) -> Cow<'a, str> {
        self.text_of(c)
            .map_or(Cow::Borrowed(""), |text| text(rows, i))
    }

    /// How the cells of text column `c` are computed (`None` for a column that is not
    /// text): looked up once for a whole chunk of rows by the hot writers.
    pub fn text_of(&self, c: usize) -> Option<&TextOf<R>> {
        match self.text[c].map(|g| &self.groups[g].cells) {
            Some(Cells::Text(text)) => Some(text.as_ref()),
            _ => None,
        }
    }
}

/// `{stem}1{suffix}` … `{stem}{n}{suffix}`, all in `units`.
pub fn numbered(
    stem: &str,
    n: usize,
    suffix: &str,
    units: &'static str,
) -> Vec<(String, &'static str)> {
    (1..=n)
        .map(|k| (format!("{stem}{k}{suffix}"), units))
        .collect()
}

/// Columns of the given names, all in `units`.
pub fn named(names: &[&str], units: &'static str) -> Vec<(String, &'static str)> {
    names.iter().map(|n| (n.to_string(), units)).collect()
}

/// The pose columns (mm, degrees).
pub const POSE_COLUMNS: [&str; 6] = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"];

/// The first `n` pose columns, with their units.
pub fn pose_columns(n: usize) -> Vec<(String, &'static str)> {
    POSE_COLUMNS[..n]
        .iter()
        .enumerate()
        .map(|(k, name)| (name.to_string(), if k < 3 { "mm" } else { "deg" }))
        .collect()
}
