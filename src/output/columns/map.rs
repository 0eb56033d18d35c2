//! The map's tables: a per-pose row (the pose, `reachable`, `status`, every metric of
//! docs/model.md#map-columns, the dynamic ones) and a reduced row (the position and the
//! reductions over the orientation set).

use super::{Json, Kind, Role, Spec, Table, named, numbered};
use crate::kinematics::Pose;
use crate::metrics::dynamic::DynamicMetrics;
use crate::metrics::reduced::Reduced;
use crate::metrics::{DOF, Metrics};
use crate::output::chunk::Chunk;
use crate::robot::CHAINS;
use crate::units::to_deg;
use std::borrow::Cow;
use std::sync::LazyLock;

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

/// The `singularity` of an unreachable pose (docs/model.md#missing-values).
pub const UNREACHABLE_SINGULARITY: &str = "unreachable";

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
    t.poses(Role::Key, 6, |c, i| c.poses[i]);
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
            // Text in every row, so that no block of rows is all empty (pandas reads
            // such a block as floats and warns of mixed types).
            Err(_) => Cow::Borrowed(UNREACHABLE_SINGULARITY),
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
/// orientation set ([`crate::metrics::reduced`]), then the dynamic ones, each in the
/// units of what it reduces (counts and fractions `"1"`).
fn build_reduced_table() -> Table<Chunk> {
    let mut t: Table<Chunk> = Table::default();
    t.poses(Role::Key, 3, |c, i| c.poses[i]);
    let m = Role::Metric;
    reduced(&mut t, m, named(&["orientations"], "1"), |r, o| {
        o[0] = r.orientations as f64
    });
    let fractions = [
        "reachable_fraction",
        "in_band_fraction",
        "in_band_t_fraction",
        "in_band_r_fraction",
    ];
    reduced(&mut t, m, named(&fractions, "1"), |r, o| {
        o.copy_from_slice(&[
            r.reachable_fraction,
            r.in_band_fraction,
            r.in_band_t_fraction,
            r.in_band_r_fraction,
        ])
    });
    let cond = ["cond_min", "cond_mean", "cond_max"];
    reduced(&mut t, m, named(&cond, "1"), |r, o| {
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
    let per_pose: Vec<(String, &'static str)> = metric_specs()
        .into_iter()
        .filter(|c| c.3)
        .map(|c| (c.0, c.1))
        .collect();
    for (family, fill) in per_pose.chunks(DOF.len()).zip(families) {
        let columns = family
            .iter()
            .map(|(n, u)| (format!("{n}_min"), *u))
            .collect();
        reduced(&mut t, m, columns, fill);
    }
    // summary.json names the worst case over orientations after the per-pose column.
    t.extremes(5, |name| name.trim_end_matches("_min").to_string());
    reduced(&mut t, m, named(&["fe_min_min"], "N per N·m"), |r, o| {
        o[0] = r.fe_min_min
    });
    let rest = ["det_jx_n_min_abs", "ti_min_abs"];
    reduced(&mut t, m, named(&rest, "1"), |r, o| {
        o.copy_from_slice(&[r.det_jx_n_min_abs, r.ti_min_abs])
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

    /// The units of a reduced column: those of the per-pose column it reduces (`fcap_x`
    /// for `fcap_x_min`), `"1"` for counts, fractions and the conditioning.
    fn reduced_units(column: &str) -> &'static str {
        let reduces = ["_min_abs", "_min", "_mean", "_max", "_fraction"]
            .iter()
            .find_map(|suffix| column.strip_suffix(suffix))
            .unwrap_or(column);
        match reduces {
            "orientations" | "reachable" | "in_band" | "in_band_t" | "in_band_r" | "ti" => "1",
            _ if column.ends_with("_nm") => "N·m",
            _ => pose_table().column(reduces).map_or("?", |c| c.units),
        }
    }

    /// Every map column keeps the units its name gave it (a reduced one, those of what
    /// it reduces); the flags and text columns are those the writers treated as such by
    /// name.
    #[test]
    fn map_columns_keep_their_units_and_kinds() {
        for (table, reduced) in [(pose_table(), false), (reduced_table(), true)] {
            for c in table.columns() {
                let units = if reduced && c.role != Role::Key {
                    reduced_units(&c.name)
                } else {
                    guessed_units(&c.name)
                };
                assert_eq!(c.units, units, "{}", c.name);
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
