//! THE column table: every column a map (per pose or reduced), an atlas or a dynamics
//! run writes, with its name (the CSV header, the HDF5 dataset name, the JSON key: never
//! rename one), its units (the HDF5 `units` attribute), its kind (how each format stores
//! it) and how its cells are computed from a row. The CSV, HDF5 and JSON writers walk
//! these tables; adding a column is one entry here plus its computation.
//!
//! Cells are filled a group at a time (a group is consecutive columns computed together,
//! e.g. `ti1` … `ti6`) into one row of f64, so a writer's per-row cost is one call per
//! group, not one per cell: the per-pose encoders are hot.

use crate::kinematics::Pose;
use crate::metrics::dynamic::DynamicMetrics;
use crate::metrics::reduced::Reduced;
use crate::metrics::{DOF, Metrics};
use crate::output::chunk::Chunk;
use crate::robot::CHAINS;
use crate::units::to_deg;
use std::borrow::Cow;
use std::sync::{Arc, LazyLock};

/// How a column's cells are stored, in every format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A number: the shortest round-trip decimal in CSV, f64 (or f32) in HDF5, a JSON
    /// number; empty (CSV) or NaN (HDF5) where it does not exist.
    Float,
    /// 0 or 1: `0`/`1` in CSV, u8 in HDF5 (0 where it does not exist), a JSON integer.
    Flag,
    /// A whole number: decimal digits in CSV, u64 in HDF5 (0 where it does not exist).
    Count,
    /// Text, as is in CSV; null-padded ASCII of `width` bytes in HDF5.
    Text { width: usize },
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

enum Cells<R: ?Sized> {
    /// Writes the group's cells (NaN where a value does not exist).
    Numbers(FillNumbers<R>),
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
        for g in &self.groups {
            let cells = &mut out[g.start..g.start + g.len];
            match &g.cells {
                Cells::Numbers(fill) => fill(rows, i, cells),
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

/// The six per-DOF columns `{family}_x` … `{family}_rz{suffix}`: translations in
/// `translation` units, rotations in `rotation` units.
fn per_dof(
    family: &str,
    suffix: &str,
    translation: &'static str,
    rotation: &'static str,
) -> Vec<(String, &'static str)> {
    DOF.iter()
        .enumerate()
        .map(|(k, d)| {
            let units = if k < 3 { translation } else { rotation };
            (format!("{family}_{d}{suffix}"), units)
        })
        .collect()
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

/// Bytes of the map's text cells in HDF5 (`status`, `singularity`).
pub const MAP_TEXT_WIDTH: usize = 24;

fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Expands one list of column groups, each `(kind, summary extremes?, place in the JSON
/// object, columns, |m| its values as an array)`, into the list of their [`Spec`]s, one
/// function that fills a row with every group's values in that order, and one that
/// fills only the groups whose extremes `summary.json` gives: the per-pose writers are
/// hot, and one fused fill is as fast as the hand-written row it replaced, where a call
/// per group is not.
macro_rules! groups {
    ($specs:ident, $fill:ident, $extremes_fill:ident, $row:ty,
     [$(($kind:expr, $extremes:expr, $json:expr, $columns:expr, |$m:ident| $values:expr)),* $(,)?]) => {
        fn $specs() -> Vec<Spec> {
            let mut out: Vec<Spec> = Vec::new();
            $(out.extend($columns.into_iter().map(|(n, u)| (n, u, $kind, $extremes, $json)));)*
            out
        }

        #[inline]
        fn $fill(row: &$row, out: &mut [f64]) {
            let mut at = 0;
            $({
                let $m = row;
                let values = $values;
                out[at..at + values.len()].copy_from_slice(&values);
                at += values.len();
            })*
            debug_assert_eq!(at, out.len());
        }

        #[inline]
        fn $extremes_fill(row: &$row, out: &mut [f64]) {
            let mut at = 0;
            $(if $extremes {
                let $m = row;
                let values = $values;
                out[at..at + values.len()].copy_from_slice(&values);
                at += values.len();
            })*
            debug_assert_eq!(at, out.len());
        }
    };
}

const F: Kind = Kind::Float;
const OWN: Json = Json::Own;

groups!(
    metric_specs,
    fill_metrics,
    fill_metric_extremes,
    Metrics,
    [
        (
            F,
            false,
            Json::In("theta_deg"),
            numbered("theta", 6, "_deg", "deg"),
            |m| m.theta.map(to_deg)
        ),
        (
            F,
            false,
            OWN,
            [
                ("det_jx".to_string(), "m^9"),
                ("det_jq".to_string(), "m^12")
            ],
            |m| [m.det_jx, m.det_jq]
        ),
        (F, false, OWN, named(&["det_jx_n"], "1"), |m| [m.det_jx_n]),
        (F, false, Json::In("ti"), numbered("ti", 6, "", "1"), |m| m
            .ti),
        (
            F,
            false,
            Json::In("eig"),
            numbered("eig", 6, "", "1"),
            |m| m.eig
        ),
        (F, false, OWN, named(&["cond"], "1"), |m| [m.cond]),
        (Kind::Flag, false, OWN, named(&["in_band"], "1"), |m| [
            flag(m.in_band)
        ]),
        (
            F,
            false,
            Json::In("eigt"),
            numbered("eigt", 3, "", "1"),
            |m| m.eigt
        ),
        (
            F,
            false,
            Json::In("eigr"),
            numbered("eigr", 3, "", "1"),
            |m| m.eigr
        ),
        (
            Kind::Flag,
            false,
            OWN,
            named(&["in_band_t", "in_band_r"], "1"),
            |m| [flag(m.in_band_t), flag(m.in_band_r)]
        ),
        (
            F,
            true,
            Json::In("fcap"),
            per_dof("fcap", "", "N per N·m", "N·m per N·m"),
            |m| m.fcap
        ),
        (
            F,
            true,
            Json::In("vcap"),
            per_dof("vcap", "", "m/s per rad/s", "rad/s per rad/s"),
            |m| m.vcap
        ),
        (
            F,
            true,
            Json::In("fmax"),
            per_dof("fmax", "", "N per N·m", "N·m per N·m"),
            |m| m.fmax
        ),
        (
            F,
            true,
            Json::In("vmax"),
            per_dof("vmax", "", "m/s per rad/s", "rad/s per rad/s"),
            |m| m.vmax
        ),
        (
            F,
            true,
            Json::In("stiff"),
            per_dof("stiff", "", "N/m", "N·m/rad"),
            |m| m.stiff
        ),
        (
            F,
            false,
            Json::OwnAndIn("fe"),
            named(&FE_AXES, "N per N·m"),
            |m| m.fe
        ),
        (F, false, Json::Rows("fe_dir", 3), fe_directions(), |m| {
            directions(m)
        }),
        (
            F,
            false,
            Json::In("fe6"),
            numbered("fe6_", 6, "", "N or N·m per N·m"),
            |m| m.fe6
        ),
        (
            F,
            false,
            Json::In("ve6"),
            numbered("ve6_", 6, "", "m/s or rad/s per rad/s"),
            |m| m.ve6
        ),
    ]
);

groups!(
    dynamic_specs,
    fill_dynamic,
    fill_dynamic_extremes,
    DynamicMetrics,
    [
        (
            F,
            true,
            OWN,
            named(&["tau_hold_max_nm", "tau_accel_max_nm"], "N·m"),
            |d| [d.tau_hold_max, d.tau_accel_max]
        ),
        (
            F,
            false,
            Json::In("tau_hold_nm"),
            numbered("tau_hold", CHAINS, "_nm", "N·m"),
            |d| d.tau_hold
        ),
    ]
);

/// The semi-axes of the zero-torque force ellipsoid.
const FE_AXES: [&str; 3] = ["fe_min", "fe_mid", "fe_max"];

/// `fe_min_dir_x` … `fe_max_dir_z`: the unit directions of [`FE_AXES`].
fn fe_directions() -> Vec<(String, &'static str)> {
    FE_AXES
        .iter()
        .flat_map(|a| ["x", "y", "z"].map(|c| (format!("{a}_dir_{c}"), "1")))
        .collect()
}

fn directions(m: &Metrics) -> [f64; 9] {
    let d = &m.fe_dir;
    [
        d[0].x, d[0].y, d[0].z, d[1].x, d[1].y, d[1].z, d[2].x, d[2].y, d[2].z,
    ]
}

/// The table of a per-pose map row: the pose, `reachable`, `status`, every kinematic
/// metric of docs/model.md#map-columns (the last one `singularity`), then the dynamic metrics.
fn build_pose_table() -> Table<Chunk> {
    let mut t: Table<Chunk> = Table::default();
    t.numbers(Kind::Float, Role::Key, pose_columns(6), |c, i, out| {
        out.copy_from_slice(&c.poses[i].to_mm_deg())
    });
    t.json(6, Json::In("pose_mm_deg"));
    t.numbers(
        Kind::Flag,
        Role::Key,
        named(&["reachable"], "1"),
        |c, i, out| out[0] = flag(c.results[i].is_ok()),
    );
    t.text_column(
        "status",
        "text",
        MAP_TEXT_WIDTH,
        Role::Key,
        |c, i| match &c.results[i] {
            Ok(_) => Cow::Borrowed("ok"),
            Err(why) => Cow::Owned(why.status()),
        },
    );
    t.mixed(
        Role::Metric,
        metric_specs(),
        |c, i, out| match &c.results[i] {
            Ok(m) => fill_metrics(m, out),
            Err(_) => out.fill(f64::NAN),
        },
        |c, i, out| match &c.results[i] {
            Ok(m) => fill_metric_extremes(m, out),
            Err(_) => out.fill(f64::NAN),
        },
    );
    t.text_column(
        "singularity",
        "text",
        MAP_TEXT_WIDTH,
        Role::Metric,
        |c, i| match &c.results[i] {
            Ok(m) => Cow::Borrowed(m.singularity.name()),
            Err(_) => Cow::Borrowed(""),
        },
    );
    t.mixed(
        Role::Dynamic,
        dynamic_specs(),
        |c, i, out| match &c.results[i] {
            Ok(m) => fill_dynamic(&m.dynamics, out),
            Err(_) => out.fill(f64::NAN),
        },
        |c, i, out| match &c.results[i] {
            Ok(m) => fill_dynamic_extremes(&m.dynamics, out),
            Err(_) => out.fill(f64::NAN),
        },
    );
    t
}

/// Appends a group of reduced columns.
fn reduced(
    table: &mut Table<Chunk>,
    role: Role,
    columns: Vec<(String, &'static str)>,
    fill: fn(&Reduced, &mut [f64]),
) {
    table.numbers(Kind::Float, role, columns, move |c, i, out| {
        fill(&c.reduced[i], out)
    });
}

/// The table of a reduced map row: the position, then the reductions over the
/// orientation set ([`crate::metrics::reduced`]), then the dynamic ones. Their units are
/// empty but for the position and the torques (as the map files have always had them).
fn build_reduced_table() -> Table<Chunk> {
    let mut t: Table<Chunk> = Table::default();
    t.numbers(Kind::Float, Role::Key, pose_columns(3), |c, i, out| {
        out.copy_from_slice(&c.poses[i].to_mm_deg()[..3])
    });
    let m = Role::Metric;
    reduced(&mut t, m, named(&["orientations"], ""), |r, o| {
        o[0] = r.orientations as f64
    });
    let fractions = [
        "reachable_fraction",
        "in_band_fraction",
        "in_band_t_fraction",
        "in_band_r_fraction",
    ];
    reduced(&mut t, m, named(&fractions, ""), |r, o| {
        o.copy_from_slice(&[
            r.reachable_fraction,
            r.in_band_fraction,
            r.in_band_t_fraction,
            r.in_band_r_fraction,
        ])
    });
    let cond = ["cond_min", "cond_mean", "cond_max"];
    reduced(&mut t, m, named(&cond, ""), |r, o| {
        o.copy_from_slice(&[r.cond_min, r.cond_mean, r.cond_max])
    });
    let families: [fn(&Reduced, &mut [f64]); 5] = [
        |r, o| o.copy_from_slice(&r.fcap_min),
        |r, o| o.copy_from_slice(&r.vcap_min),
        |r, o| o.copy_from_slice(&r.fmax_min),
        |r, o| o.copy_from_slice(&r.vmax_min),
        |r, o| o.copy_from_slice(&r.stiff_min),
    ];
    // The worst case of each per-DOF family of the per-pose table, `fcap_x_min` ….
    let per_pose: Vec<String> = metric_specs()
        .into_iter()
        .filter(|c| c.3)
        .map(|c| c.0)
        .collect();
    for (family, fill) in per_pose.chunks(DOF.len()).zip(families) {
        let columns = family.iter().map(|n| (format!("{n}_min"), "")).collect();
        reduced(&mut t, m, columns, fill);
    }
    // summary.json names the worst case over orientations after the per-pose column.
    t.extremes(5, |name| name.trim_end_matches("_min").to_string());
    let rest = ["fe_min_min", "det_jx_n_min_abs", "ti_min_abs"];
    reduced(&mut t, m, named(&rest, ""), |r, o| {
        o.copy_from_slice(&[r.fe_min_min, r.det_jx_n_min_abs, r.ti_min_abs])
    });
    let maxima = named(&["tau_hold_max_max_nm", "tau_accel_max_max_nm"], "N·m");
    reduced(&mut t, Role::Dynamic, maxima, |r, o| {
        o.copy_from_slice(&[r.tau_hold_max_max, r.tau_accel_max_max])
    });
    t.extremes(1, str::to_string);
    t
}

static POSE_TABLE: LazyLock<Table<Chunk>> = LazyLock::new(build_pose_table);
static REDUCED_TABLE: LazyLock<Table<Chunk>> = LazyLock::new(build_reduced_table);

/// The columns of a per-pose map row ([`Chunk::results`]).
pub fn pose_table() -> &'static Table<Chunk> {
    &POSE_TABLE
}

/// The columns of a reduced map row ([`Chunk::reduced`]).
pub fn reduced_table() -> &'static Table<Chunk> {
    &REDUCED_TABLE
}

/// The table of a map's rows: reduced or per pose.
pub fn map_table(reduced: bool) -> &'static Table<Chunk> {
    if reduced {
        reduced_table()
    } else {
        pose_table()
    }
}

/// The units of a map column (docs/model.md#map-columns): `"1"` for dimensionless numbers and the
/// 0/1 flags, `"text"` for the string columns, `""` for a name that is not a column.
pub fn units_of(column: &str) -> &'static str {
    pose_table()
        .column(column)
        .or_else(|| reduced_table().column(column))
        .map_or("", |c| c.units)
}

/// Pose `i` of `rows` as one map row, with its result: a chunk of one, for callers
/// outside a sweep (the per-pose report).
pub fn one_row(pose: Pose, result: crate::metrics::PoseResult) -> Chunk {
    Chunk {
        first: 0,
        poses: vec![pose],
        results: vec![result],
        reduced: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The units each column had when they were guessed from its name (before the
    /// table): the HDF5 `units` attributes must not change.
    fn guessed_units(column: &str) -> &'static str {
        let dof = |suffix: &str| -> Option<bool> {
            match suffix {
                "x" | "y" | "z" => Some(true),
                "rx" | "ry" | "rz" => Some(false),
                _ => None,
            }
        };
        let numbered = |name: &str, stem: &str, n: u32| -> bool {
            name.strip_prefix(stem)
                .and_then(|k| k.parse::<u32>().ok())
                .is_some_and(|k| (1..=n).contains(&k))
        };
        match column {
            "x_mm" | "y_mm" | "z_mm" => return "mm",
            "roll_deg" | "pitch_deg" | "yaw_deg" => return "deg",
            "reachable" | "in_band" | "in_band_t" | "in_band_r" => return "1",
            "status" | "singularity" => return "text",
            "det_jx" => return "m^9",
            "det_jq" => return "m^12",
            "det_jx_n" | "cond" => return "1",
            "fe_min" | "fe_mid" | "fe_max" => return "N per N·m",
            _ => {}
        }
        if column.starts_with("tau_") && column.ends_with("_nm") {
            return "N·m";
        }
        if let Some(k) = column
            .strip_prefix("theta")
            .and_then(|r| r.strip_suffix("_deg"))
            && numbered(k, "", 6)
        {
            return "deg";
        }
        if numbered(column, "ti", 6)
            || numbered(column, "eig", 6)
            || numbered(column, "eigt", 3)
            || numbered(column, "eigr", 3)
        {
            return "1";
        }
        if numbered(column, "fe6_", 6) {
            return "N or N·m per N·m";
        }
        if numbered(column, "ve6_", 6) {
            return "m/s or rad/s per rad/s";
        }
        if let Some(rest) = ["fe_min_dir_", "fe_mid_dir_", "fe_max_dir_"]
            .iter()
            .find_map(|p| column.strip_prefix(p))
            && matches!(rest, "x" | "y" | "z")
        {
            return "1";
        }
        let Some((family, suffix)) = column.split_once('_') else {
            return "";
        };
        let Some(translation) = dof(suffix) else {
            return "";
        };
        match (family, translation) {
            ("fcap" | "fmax", true) => "N per N·m",
            ("fcap" | "fmax", false) => "N·m per N·m",
            ("vcap" | "vmax", true) => "m/s per rad/s",
            ("vcap" | "vmax", false) => "rad/s per rad/s",
            ("stiff", true) => "N/m",
            ("stiff", false) => "N·m/rad",
            _ => "",
        }
    }

    /// Every map column keeps the units its name gave it; the flags and text columns
    /// are those the writers treated as such by name.
    #[test]
    fn map_columns_keep_their_units_and_kinds() {
        for table in [pose_table(), reduced_table()] {
            for c in table.columns() {
                assert_eq!(c.units, guessed_units(&c.name), "{}", c.name);
                let flag = matches!(
                    c.name.as_str(),
                    "reachable" | "in_band" | "in_band_t" | "in_band_r"
                );
                let text = matches!(c.name.as_str(), "status" | "singularity");
                assert_eq!(c.kind == Kind::Flag, flag, "{}", c.name);
                assert_eq!(c.kind == (Kind::Text { width: 24 }), text, "{}", c.name);
            }
        }
        assert_eq!(pose_table().columns().len(), 6 + 2 + 86 + 8);
        assert_eq!(reduced_table().columns().len(), 3 + 41 + 2);
        assert_eq!(units_of("no_such_column"), "");
    }

    /// Names are unique, and the study's dynamic metric names map onto the table's
    /// dynamic columns, per pose and reduced.
    #[test]
    fn names_are_unique_and_dynamic_columns_match_the_study_names() {
        for table in [pose_table(), reduced_table()] {
            let mut names = table.names();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), table.columns().len());
        }
        let dynamic = |table: &Table<Chunk>| -> Vec<String> {
            let columns = table.columns().iter();
            columns
                .filter(|c| c.role == Role::Dynamic)
                .map(|c| c.name.clone())
                .collect()
        };
        assert_eq!(
            dynamic(pose_table()),
            crate::metrics::dynamic::dynamic_columns()
        );
        assert_eq!(
            dynamic(reduced_table()),
            crate::metrics::dynamic::reduced_dynamic_columns()
        );
    }

    /// The summary's extremes: the per-DOF families and the two torque maxima, under the
    /// same keys in both tables but for the torques (named after the reduced column).
    #[test]
    fn extremes_keys_pair_up_between_the_tables() {
        let keys = |table: &Table<Chunk>| -> Vec<String> {
            table
                .columns()
                .iter()
                .filter_map(|c| c.extremes.clone())
                .collect()
        };
        let (pose, reduced) = (keys(pose_table()), keys(reduced_table()));
        assert_eq!(pose.len(), 32);
        assert_eq!(pose[..30], reduced[..30]);
        assert_eq!(pose[0], "fcap_x");
        assert_eq!(pose[29], "stiff_rz");
        assert_eq!(pose[30..], ["tau_hold_max_nm", "tau_accel_max_nm"]);
        assert_eq!(
            reduced[30..],
            ["tau_hold_max_max_nm", "tau_accel_max_max_nm"]
        );
    }
}
