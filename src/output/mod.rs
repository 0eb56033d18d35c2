//! Map outputs: the column set shared by every format (hexa-model §6 names), and one
//! writer per format.

pub mod chunk;
pub mod csv;
pub mod dynamics_report;
pub mod folder;
pub mod format;
pub mod hdf5;
pub mod report;
pub mod robot_show;

use crate::kinematics::Pose;
use crate::metrics::dynamic::{
    DYNAMIC_COLUMN_COUNT, dynamic_columns, for_each_dynamic, reduced_dynamic_columns,
};
use crate::metrics::reduced::{for_each_reduced, for_each_reduced_dynamic};
use crate::metrics::{Metrics, PoseResult};
use crate::output::chunk::Chunk;
use crate::units::to_deg;

pub use crate::metrics::DOF;

/// The pose columns (mm, degrees).
pub const POSE_COLUMNS: [&str; 6] = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"];

/// One cell of a map row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    Number(f64),
    Flag(bool),
    Text(&'a str),
}

/// Every metric column, in output order, after the pose columns, `reachable` and `status`.
pub fn metric_columns() -> Vec<String> {
    let mut names = Vec::new();
    let numbered = |names: &mut Vec<String>, stem: &str, n: usize, suffix: &str| {
        names.extend((1..=n).map(|k| format!("{stem}{k}{suffix}")));
    };
    numbered(&mut names, "theta", 6, "_deg");
    names.extend(["det_jx", "det_jq", "det_jx_n"].map(String::from));
    numbered(&mut names, "ti", 6, "");
    numbered(&mut names, "eig", 6, "");
    names.extend(["cond", "in_band"].map(String::from));
    numbered(&mut names, "eigt", 3, "");
    numbered(&mut names, "eigr", 3, "");
    names.extend(["in_band_t", "in_band_r"].map(String::from));
    for family in ["fcap", "vcap", "fmax", "vmax", "stiff"] {
        names.extend(DOF.map(|d| format!("{family}_{d}")));
    }
    for axis in ["fe_min", "fe_mid", "fe_max"] {
        names.push(axis.to_string());
    }
    for axis in ["fe_min", "fe_mid", "fe_max"] {
        names.extend(["x", "y", "z"].map(|c| format!("{axis}_dir_{c}")));
    }
    numbered(&mut names, "fe6_", 6, "");
    numbered(&mut names, "ve6_", 6, "");
    names.push("singularity".to_string());
    names
}

/// How many metric columns a row has (computed once).
pub fn metric_column_count() -> usize {
    static COUNT: std::sync::LazyLock<usize> = std::sync::LazyLock::new(|| metric_columns().len());
    *COUNT
}

/// Every column of a map row.
pub fn columns() -> Vec<String> {
    let mut names: Vec<String> = POSE_COLUMNS.map(String::from).to_vec();
    names.extend(["reachable", "status"].map(String::from));
    names.extend(metric_columns());
    names
}

/// The columns of a reduced map: the position (mm), then the reductions over the
/// orientation set (see [`crate::metrics::reduced`]).
pub fn reduced_map_columns() -> Vec<String> {
    let mut names: Vec<String> = POSE_COLUMNS[..3].iter().map(|c| c.to_string()).collect();
    names.extend(crate::metrics::reduced::reduced_columns());
    names
}

/// Calls `cell` with each metric value, in [`metric_columns`] order.
pub fn for_each_metric(m: &Metrics, mut cell: impl FnMut(Value)) {
    // Generic, not `dyn`: the writers' per-cell closures inline into these loops.
    fn numbers<F: FnMut(Value)>(values: &[f64], cell: &mut F) {
        for v in values {
            cell(Value::Number(*v));
        }
    }
    numbers(&m.theta.map(to_deg), &mut cell);
    numbers(&[m.det_jx, m.det_jq, m.det_jx_n], &mut cell);
    numbers(&m.ti, &mut cell);
    numbers(&m.eig, &mut cell);
    cell(Value::Number(m.cond));
    cell(Value::Flag(m.in_band));
    numbers(&m.eigt, &mut cell);
    numbers(&m.eigr, &mut cell);
    cell(Value::Flag(m.in_band_t));
    cell(Value::Flag(m.in_band_r));
    for family in [&m.fcap, &m.vcap, &m.fmax, &m.vmax, &m.stiff] {
        numbers(family, &mut cell);
    }
    numbers(&m.fe, &mut cell);
    for d in &m.fe_dir {
        numbers(&[d.x, d.y, d.z], &mut cell);
    }
    numbers(&m.fe6, &mut cell);
    numbers(&m.ve6, &mut cell);
    cell(Value::Text(m.singularity.name()));
}

/// Index of the `status` column in [`columns`].
pub const STATUS_COLUMN: usize = POSE_COLUMNS.len() + 1;

/// Index of the `singularity` column (text) among [`columns`]: the last kinematic one,
/// followed by the dynamic columns in [`Layout::full_columns`].
pub fn singularity_column() -> usize {
    POSE_COLUMNS.len() + 1 + metric_column_count()
}

/// Every cell of a per-pose row as an f64, in [`columns`] order: the flags 0 or 1, the two
/// text columns NaN (the writer takes them from the result), every metric NaN for an
/// unreachable pose. The same cells as [`for_each_cell`] (tested), without a call per
/// cell: the HDF5 writer's fast path. `out` holds `columns().len()` values, or
/// `columns().len()` + [`DYNAMIC_COLUMN_COUNT`] for the dynamic columns too (in
/// [`dynamic_columns`] order, after `singularity`).
pub fn row_numbers(pose: &Pose, result: &PoseResult, out: &mut [f64]) {
    let nan = f64::NAN;
    out[..POSE_COLUMNS.len()].copy_from_slice(&pose.to_mm_deg());
    out[STATUS_COLUMN] = nan;
    let Ok(m) = result else {
        out[POSE_COLUMNS.len()] = 0.0;
        out[STATUS_COLUMN + 1..].fill(nan);
        return;
    };
    out[POSE_COLUMNS.len()] = 1.0;
    let mut at = STATUS_COLUMN + 1;
    let mut put = |values: &[f64]| {
        out[at..at + values.len()].copy_from_slice(values);
        at += values.len();
    };
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    put(&m.theta.map(to_deg));
    put(&[m.det_jx, m.det_jq, m.det_jx_n]);
    put(&m.ti);
    put(&m.eig);
    put(&[m.cond, flag(m.in_band)]);
    put(&m.eigt);
    put(&m.eigr);
    put(&[flag(m.in_band_t), flag(m.in_band_r)]);
    for family in [&m.fcap, &m.vcap, &m.fmax, &m.vmax, &m.stiff] {
        put(family);
    }
    put(&m.fe);
    for d in &m.fe_dir {
        put(&[d.x, d.y, d.z]);
    }
    put(&m.fe6);
    put(&m.ve6);
    put(&[nan]);
    // The dynamic columns, for a caller whose row holds them (see `Layout::full_columns`).
    if out.len() > at {
        for_each_dynamic(&m.dynamics, |v| {
            out[at] = v;
            at += 1;
        });
    }
}

/// Calls `cell` with each value of a full row (pose, reachable, status, metrics); an
/// unreachable pose gives `None` for every metric.
pub fn for_each_cell(pose: &Pose, result: &PoseResult, mut cell: impl FnMut(Option<Value>)) {
    for v in pose.to_mm_deg() {
        cell(Some(Value::Number(v)));
    }
    match result {
        Ok(m) => {
            cell(Some(Value::Flag(true)));
            cell(Some(Value::Text("ok")));
            for_each_metric(m, |v| cell(Some(v)));
        }
        Err(why) => {
            cell(Some(Value::Flag(false)));
            let status = why.status();
            cell(Some(Value::Text(&status)));
            for _ in 0..metric_column_count() {
                cell(None);
            }
        }
    }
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
/// position when reduced), or the pose columns, `reachable` and `status` plus a selection
/// of them; then the dynamic columns requested, if any; and how floats are stored.
/// Shared by the CSV and HDF5 writers so both hold exactly the same columns.
///
/// The canonical order is [`Layout::full_columns`]: the kinematic columns ([`columns`] or
/// [`reduced_map_columns`]), then the dynamic ones ([`dynamic_columns`] or
/// [`reduced_dynamic_columns`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Rows are positions reduced over an orientation set (else poses).
    pub reduced: bool,
    pub precision: Precision,
    /// Names of the written columns, in canonical order.
    pub names: Vec<String>,
    /// For every canonical column: its index among the written ones, if written.
    slots: Vec<Option<usize>>,
    /// How many leading columns (the pose) are always stored as f64.
    exact: usize,
}

impl Layout {
    /// Every kinematic column when `selected` is `None`; else the always-written ones and
    /// the selected metrics (names already validated by the study; unknown names are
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
        let fixed = if reduced { 3 } else { POSE_COLUMNS.len() + 2 };
        let kinematic = Layout::kinematic_count(reduced);
        let mut names = Vec::new();
        let mut slots = Vec::new();
        for (k, name) in Layout::full_columns(reduced).into_iter().enumerate() {
            let keep = if k >= kinematic {
                dynamic.contains(&name)
            } else {
                k < fixed || selected.is_none_or(|s| s.contains(&name))
            };
            slots.push(keep.then_some(names.len()));
            if keep {
                names.push(name);
            }
        }
        Layout {
            reduced,
            precision,
            names,
            slots,
            exact: if reduced { 3 } else { POSE_COLUMNS.len() },
        }
    }

    /// Every column a map of this kind may write, in canonical order.
    pub fn full_columns(reduced: bool) -> Vec<String> {
        let mut names = if reduced {
            reduced_map_columns()
        } else {
            columns()
        };
        names.extend(if reduced {
            reduced_dynamic_columns()
        } else {
            dynamic_columns()
        });
        names
    }

    /// How many of [`Layout::full_columns`] are kinematic (the rest are dynamic).
    fn kinematic_count(reduced: bool) -> usize {
        if reduced {
            3 + crate::metrics::reduced::reduced_column_count()
        } else {
            POSE_COLUMNS.len() + 2 + metric_column_count()
        }
    }

    /// For every written column, its index among the canonical ones.
    pub fn canonical_indices(&self) -> Vec<usize> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(k, slot)| slot.map(|_| k))
            .collect()
    }

    /// Whether written column `c` holds a pose coordinate (always f64).
    pub fn is_exact(&self, c: usize) -> bool {
        c < self.exact
    }

    /// Rows in `chunk`.
    pub fn rows(&self, chunk: &Chunk) -> usize {
        chunk.poses.len()
    }

    /// Calls `cell(c, value)` for every written column `c` of row `i` of `chunk`, in
    /// order; `None` where a metric does not exist (an unreachable pose); NaN numbers
    /// are the writer's to turn into empty cells.
    pub fn for_each_cell(
        &self,
        chunk: &Chunk,
        i: usize,
        mut cell: impl FnMut(usize, Option<Value>),
    ) {
        let mut k = 0;
        let mut visit = |value: Option<Value>| {
            if let Some(c) = self.slots[k] {
                cell(c, value);
            }
            k += 1;
        };
        let pose = &chunk.poses[i];
        if self.reduced {
            for v in &pose.to_mm_deg()[..3] {
                visit(Some(Value::Number(*v)));
            }
            for_each_reduced(&chunk.reduced[i], |v| visit(Some(Value::Number(v))));
            for_each_reduced_dynamic(&chunk.reduced[i], |v| visit(Some(Value::Number(v))));
        } else {
            let result = &chunk.results[i];
            for_each_cell(pose, result, &mut visit);
            match result {
                Ok(m) => for_each_dynamic(&m.dynamics, |v| visit(Some(Value::Number(v)))),
                Err(_) => (0..DYNAMIC_COLUMN_COUNT).for_each(|_| visit(None)),
            }
        }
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
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::metrics::{MetricSettings, evaluate};
    use crate::robot::{Vec3, presets};

    /// A layout with dynamic columns: the kinematic ones, then the dynamic ones; and
    /// `row_numbers` into a row that long gives the cells of `for_each_cell` (the writers'
    /// per-pose fast path).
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
        for i in 0..chunk.poses.len() {
            let mut fast = vec![0.0; layout.names.len()];
            row_numbers(&chunk.poses[i], &chunk.results[i], &mut fast);
            let mut seen = 0;
            layout.for_each_cell(&chunk, i, |c, value| {
                let want = match value {
                    None | Some(Value::Text(_)) => f64::NAN,
                    Some(Value::Number(v)) => v,
                    Some(Value::Flag(b)) => f64::from(u8::from(b)),
                };
                assert!(
                    want.to_bits() == fast[c].to_bits() || (want.is_nan() && fast[c].is_nan()),
                    "pose {i}, column {}: {want} != {}",
                    layout.names[c],
                    fast[c]
                );
                seen += 1;
            });
            assert_eq!(seen, layout.names.len());
            if let Ok(m) = &chunk.results[i] {
                assert_eq!(fast[columns().len()], m.dynamics.tau_hold_max);
                assert!(m.dynamics.tau_accel_max > m.dynamics.tau_hold_max);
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

    /// The fast path gives every cell `for_each_cell` gives, reachable or not.
    #[test]
    fn row_numbers_are_the_cells_of_for_each_cell() {
        let robot = presets::preset("paper").expect("the paper preset");
        let settings = MetricSettings::for_robot(&robot);
        let mut reachable = 0;
        for k in 0..60 {
            let t = k as f64 / 60.0;
            let pose = Pose::new(
                Vec3::new(0.3 * t - 0.1, 0.05 * t, -0.35 - 0.5 * t),
                Vec3::new(0.2 * t, -0.1 * t, 0.3 * t),
            );
            let result = evaluate(&robot, &pose, robot.mode, &settings);
            reachable += usize::from(result.is_ok());
            let mut fast = vec![0.0; columns().len()];
            row_numbers(&pose, &result, &mut fast);
            let mut c = 0;
            for_each_cell(&pose, &result, |value| {
                let want = match value {
                    None | Some(Value::Text(_)) => f64::NAN,
                    Some(Value::Number(v)) => v,
                    Some(Value::Flag(b)) => f64::from(u8::from(b)),
                };
                assert!(
                    want.to_bits() == fast[c].to_bits() || (want.is_nan() && fast[c].is_nan()),
                    "pose {k}, column {}: {want} != {}",
                    columns()[c],
                    fast[c]
                );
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
