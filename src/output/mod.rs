//! Map outputs: the column set shared by every format (docs/model.md#map-columns names), and one
//! writer per format.

pub mod chunk;
pub mod columns;
pub mod csv;
pub mod dynamics_report;
pub mod folder;
pub mod format;
pub mod hdf5;
pub mod json;
pub mod report;
pub mod robot_show;

use crate::kinematics::Pose;
use crate::metrics::reduced::Reduced;
use crate::output::chunk::Chunk;
use crate::output::columns::{Column, Role, Table, map_table, pose_table, reduced_table};
use crate::robot::Vec3;

pub use crate::metrics::DOF;
pub use crate::output::columns::POSE_COLUMNS;

/// The names of the columns of `table` whose role is one of `roles`, in order.
fn names_of(table: &Table<Chunk>, roles: &[Role]) -> Vec<String> {
    table
        .columns()
        .iter()
        .filter(|c| roles.contains(&c.role))
        .map(|c| c.name.clone())
        .collect()
}

/// Every metric column, in output order, after the pose columns, `reachable` and `status`.
pub fn metric_columns() -> Vec<String> {
    names_of(pose_table(), &[Role::Metric])
}

/// How many metric columns a row has (computed once).
pub fn metric_column_count() -> usize {
    static COUNT: std::sync::LazyLock<usize> = std::sync::LazyLock::new(|| metric_columns().len());
    *COUNT
}

/// Every kinematic column of a map row.
pub fn columns() -> Vec<String> {
    names_of(pose_table(), &[Role::Key, Role::Metric])
}

/// The kinematic columns of a reduced map: the position (mm), then the reductions over
/// the orientation set (see [`crate::metrics::reduced`]).
pub fn reduced_map_columns() -> Vec<String> {
    names_of(reduced_table(), &[Role::Key, Role::Metric])
}

/// The reductions over the orientation set, in output order (after the position).
pub fn reduced_columns() -> Vec<String> {
    names_of(reduced_table(), &[Role::Metric])
}

/// How many columns [`reduced_columns`] has (computed once).
pub fn reduced_column_count() -> usize {
    static COUNT: std::sync::LazyLock<usize> = std::sync::LazyLock::new(|| reduced_columns().len());
    *COUNT
}

/// Calls `cell` with each value of `r`, in [`reduced_columns`] order; NaN where a value
/// does not exist (no reachable orientation), which the writers turn into empty cells.
pub fn for_each_reduced(r: &Reduced, mut cell: impl FnMut(f64)) {
    let table = reduced_table();
    let row = Chunk {
        first: 0,
        poses: vec![Pose::new(Vec3::zeros(), Vec3::zeros())],
        results: Vec::new(),
        reduced: vec![*r],
    };
    let mut cells = vec![0.0; table.columns().len()];
    table.fill(&row, 0, &mut cells);
    for (c, v) in table.columns().iter().zip(cells) {
        if c.role == Role::Metric {
            cell(v);
        }
    }
}

/// Index of the `singularity` column (text) among [`columns`]: the last kinematic one,
/// followed by the dynamic columns in [`Layout::full_columns`].
pub fn singularity_column() -> usize {
    POSE_COLUMNS.len() + 1 + metric_column_count()
}

/// How map floats are stored: f64 (exact, the default) or f32 (half the size; a relative
/// error up to 2⁻²⁴ ≈ 6e-8, and magnitudes below about 1e-38 flush towards zero).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    #[default]
    F64,
    F32,
}

/// The columns a map writes: every kinematic column of its rows (per pose, or per
/// position when reduced), or the key columns (pose, `reachable`, `status`) plus a
/// selection of the metrics; then the dynamic columns requested, if any; and how floats
/// are stored. Shared by the CSV and HDF5 writers so both hold exactly the same columns.
///
/// The canonical order is [`Layout::full_columns`], the order of the map's column table
/// ([`columns::map_table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Rows are positions reduced over an orientation set (else poses).
    pub reduced: bool,
    pub precision: Precision,
    /// Names of the written columns, in canonical order.
    pub names: Vec<String>,
    /// For every written column, its index in the table.
    canonical: Vec<usize>,
    /// The field separator and decimal mark of the CSV map.
    pub csv_style: csv::CsvStyle,
}

impl Layout {
    /// Every kinematic column when `selected` is `None`; else the key columns and the
    /// selected metrics (names already validated by the study; unknown names are
    /// ignored). No dynamic column.
    pub fn new(reduced: bool, selected: Option<&[String]>, precision: Precision) -> Layout {
        Layout::with_dynamics(reduced, selected, &[], precision)
    }

    /// [`Layout::new`] plus the dynamic columns named in `dynamic` (validated by the
    /// study; unknown names are ignored).
    pub fn with_dynamics(
        reduced: bool,
        selected: Option<&[String]>,
        dynamic: &[String],
        precision: Precision,
    ) -> Layout {
        let mut names = Vec::new();
        let mut canonical = Vec::new();
        for (k, column) in map_table(reduced).columns().iter().enumerate() {
            let keep = match column.role {
                Role::Key => true,
                Role::Metric => selected.is_none_or(|s| s.contains(&column.name)),
                Role::Dynamic => dynamic.contains(&column.name),
            };
            if keep {
                names.push(column.name.clone());
                canonical.push(k);
            }
        }
        Layout {
            reduced,
            precision,
            names,
            canonical,
            csv_style: csv::CsvStyle::default(),
        }
    }

    /// The same layout, its CSV written with `style`.
    pub fn with_csv_style(mut self, style: csv::CsvStyle) -> Layout {
        self.csv_style = style;
        self
    }

    /// Every column a map of this kind may write, in canonical order.
    pub fn full_columns(reduced: bool) -> Vec<String> {
        map_table(reduced).names()
    }

    /// The text a map run's settings digest reads (checkpoints, shard records): the
    /// `Debug` form this layout had before the column table, spelled out so that a
    /// refactor of the struct cannot change it and a run stopped or sharded by an earlier
    /// build still resumes and merges. `slots` gives, for every column of the table, its
    /// index among the written ones; `exact` counts the pose columns.
    pub fn digest_text(&self) -> String {
        let slots: Vec<Option<usize>> = (0..self.table().columns().len())
            .map(|k| self.canonical.iter().position(|&c| c == k))
            .collect();
        let exact = if self.reduced { 3 } else { POSE_COLUMNS.len() };
        format!(
            "Layout {{ reduced: {:?}, precision: {:?}, names: {:?}, slots: {:?}, exact: {exact} }}",
            self.reduced, self.precision, self.names, slots
        )
    }

    /// The column table of this map's rows.
    pub fn table(&self) -> &'static Table<Chunk> {
        map_table(self.reduced)
    }

    /// For every written column, its index among the canonical ones.
    pub fn canonical_indices(&self) -> Vec<usize> {
        self.canonical.clone()
    }

    /// Written column `c` as the table has it.
    pub fn column(&self, c: usize) -> &'static Column {
        &self.table().columns()[self.canonical[c]]
    }

    /// Whether written column `c` is stored as f32 (a metric, with f32 precision).
    pub fn is_single(&self, c: usize) -> bool {
        let column = self.column(c);
        self.precision == Precision::F32
            && column.kind == columns::Kind::Float
            && column.role != Role::Key
    }

    /// Rows in `chunk`.
    pub fn rows(&self, chunk: &Chunk) -> usize {
        chunk.poses.len()
    }
}

/// The temporary name of an output while it is written: `.name.partial` beside `path`.
/// Outputs are renamed to their final names only once complete.
pub fn partial(path: &std::path::Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.partial"))
}

#[cfg(test)]
mod reference;

#[cfg(test)]
mod tests {
    use super::reference::{for_each_cell, layout_cells, number};
    use super::*;
    use crate::kinematics::Pose;
    use crate::metrics::dynamic::{DYNAMIC_COLUMN_COUNT, dynamic_columns};
    use crate::metrics::{MetricSettings, evaluate};
    use crate::robot::{Vec3, presets};

    /// Bitwise equal, NaN equal to NaN.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// A layout with dynamic columns: the kinematic ones, then the dynamic ones; and the
    /// table's row fill gives the cells of the hand-written reference walk, for the
    /// written columns of the layout.
    #[test]
    fn dynamic_layouts_add_their_columns_after_the_kinematic_ones() {
        let robot = presets::preset("paper").expect("the paper preset");
        let mut settings = MetricSettings::for_robot(&robot);
        assert_eq!(
            Layout::with_dynamics(false, None, &[], Precision::F64),
            Layout::new(false, None, Precision::F64)
        );
        assert_eq!(Layout::new(false, None, Precision::F64).names, columns());
        assert!(!Layout::new(false, None, Precision::F64).reduced);
        settings.dynamics = Some(crate::metrics::dynamic::DynamicSettings {
            accel: 5.0,
            angular_accel: 0.0,
        });
        let poses: Vec<Pose> = (0..40)
            .map(|k| {
                let t = k as f64 / 40.0;
                Pose::new(
                    Vec3::new(0.9 * t - 0.45, 0.05 * t, -0.45),
                    Vec3::new(0.1 * t, 0.0, -0.2 * t),
                )
            })
            .collect();
        let results: Vec<_> = poses
            .iter()
            .map(|p| evaluate(&robot, p, robot.mode, &settings))
            .collect();
        let reachable = results.iter().filter(|r| r.is_ok()).count();
        assert!(reachable > 10 && reachable < 40, "{reachable} of 40");
        let chunk = Chunk {
            first: 0,
            poses,
            results,
            reduced: Vec::new(),
        };
        let dynamic = dynamic_columns();
        let layout = Layout::with_dynamics(false, None, &dynamic, Precision::F64);
        assert!(!layout.reduced);
        assert_eq!(columns()[singularity_column()], "singularity");
        assert_eq!(layout.names, Layout::full_columns(false));
        assert_eq!(layout.names.len(), columns().len() + DYNAMIC_COLUMN_COUNT);
        let some = ["det_jx", "in_band_t", "singularity"].map(String::from);
        let selected = Layout::with_dynamics(false, Some(&some), &dynamic[1..2], Precision::F64);
        for layout in [&layout, &selected] {
            let canonical = layout.canonical_indices();
            for i in 0..chunk.poses.len() {
                let mut fast = vec![0.0; Layout::full_columns(false).len()];
                pose_table().fill(&chunk, i, &mut fast);
                let mut seen = 0;
                layout_cells(layout, &chunk, i, |c, value| {
                    let (want, got) = (number(value), fast[canonical[c]]);
                    assert!(
                        same(want, got),
                        "pose {i}, column {}: {want} != {got}",
                        layout.names[c]
                    );
                    seen += 1;
                });
                assert_eq!(seen, layout.names.len());
                if let Ok(m) = &chunk.results[i] {
                    assert_eq!(fast[columns().len()], m.dynamics.tau_hold_max);
                    assert!(m.dynamics.tau_accel_max > m.dynamics.tau_hold_max);
                }
            }
        }
        // A selection of dynamic columns, with a selection of kinematic ones.
        let some = Layout::with_dynamics(
            false,
            Some(&["cond".to_string()]),
            &["tau_accel_max_nm".to_string()],
            Precision::F64,
        );
        assert_eq!(some.names[8..], ["cond", "tau_accel_max_nm"]);
        let reduced = Layout::with_dynamics(
            true,
            None,
            &["tau_hold_max_max_nm".to_string()],
            Precision::F64,
        );
        assert!(reduced.reduced);
        assert_eq!(reduced.names.last().unwrap(), "tau_hold_max_max_nm");
        assert_eq!(reduced.names.len(), reduced_map_columns().len() + 1);
    }

    /// The table's row fill gives every cell of the reference walk, reachable or not,
    /// and its text columns the reference's text.
    #[test]
    fn the_row_fill_gives_the_cells_of_the_reference_rows() {
        let robot = presets::preset("paper").expect("the paper preset");
        let settings = MetricSettings::for_robot(&robot);
        let mut reachable = 0;
        let table = pose_table();
        for k in 0..60 {
            let t = k as f64 / 60.0;
            let pose = Pose::new(
                Vec3::new(0.3 * t - 0.1, 0.05 * t, -0.35 - 0.5 * t),
                Vec3::new(0.2 * t, -0.1 * t, 0.3 * t),
            );
            let result = evaluate(&robot, &pose, robot.mode, &settings);
            reachable += usize::from(result.is_ok());
            let chunk = columns::one_row(pose, result);
            let mut fast = vec![0.0; table.columns().len()];
            table.fill(&chunk, 0, &mut fast);
            let mut c = 0;
            for_each_cell(&pose, &chunk.results[0], |value| {
                let want = number(value);
                assert!(
                    same(want, fast[c]),
                    "pose {k}, column {}: {want} != {}",
                    table.columns()[c].name,
                    fast[c]
                );
                let text = table.text(&chunk, 0, c);
                match value {
                    Some(reference::Value::Text(t)) => assert_eq!(text, t),
                    None if table.columns()[c].kind != columns::Kind::Float => {
                        assert_eq!(text, "", "{}", table.columns()[c].name)
                    }
                    _ => {}
                }
                c += 1;
            });
            assert_eq!(c, fast.len());
        }
        assert!(
            reachable > 10 && reachable < 60,
            "{reachable} of 60 reachable"
        );
    }
}
