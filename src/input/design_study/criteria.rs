//! What a design is judged by: the quantities of a candidate (figures of its task map, of
//! its regular workspace and of the robot itself), `[constraints]` and `[[objective]]`.

use crate::input::error::KeyError;
use crate::input::study::Study;
use crate::output::columns::{Kind, Role, map_table};
use crate::suggest::closest;

/// How a column of the task map is reduced to one figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregate {
    Min,
    Max,
    Mean,
}

impl Aggregate {
    pub fn name(self) -> &'static str {
        match self {
            Aggregate::Min => "min",
            Aggregate::Max => "max",
            Aggregate::Mean => "mean",
        }
    }
}

/// One figure of a candidate design.
#[derive(Debug, Clone, PartialEq)]
pub enum Quantity {
    /// The task map's `global_conditioning_index` (summary.json).
    Gci,
    /// Reachable task rows over all rows (poses, or positions of a reduced task
    /// reachable at every orientation).
    ReachableShare,
    /// Task rows inside a band over all rows (positions of a reduced task inside it at
    /// every orientation).
    InBandShare(BandKind),
    /// The size of the regular workspace: the side of the cube, or the diameter (and
    /// height) of the cylinder (mm).
    WorkspaceMm,
    /// The radius of the circle about the z axis that holds every actuated joint with
    /// its arm at any angle: max over chains of |Ps_xy| + l (mm).
    FootprintMm,
    /// Platform, payload, rods and arms (kg).
    MovingMassKg,
    /// `min(cond)`, `max(fe_min)`, `mean(cond)`: over the rows of the task map where the
    /// column has a value.
    Column { of: Aggregate, column: String },
}

impl Quantity {
    /// Its name in files (`gci`, `max(cond)`): the designs.csv column.
    pub fn name(&self) -> String {
        match self {
            Quantity::Gci => "gci".into(),
            Quantity::ReachableShare => "reachable_share".into(),
            Quantity::InBandShare(band) => match band {
                BandKind::Full => "in_band_share".into(),
                BandKind::Translational => "in_band_t_share".into(),
                BandKind::Rotational => "in_band_r_share".into(),
            },
            Quantity::WorkspaceMm => "workspace_mm".into(),
            Quantity::FootprintMm => "footprint_mm".into(),
            Quantity::MovingMassKg => "moving_mass_kg".into(),
            Quantity::Column { of, column } => format!("{}({column})", of.name()),
        }
    }

    /// Whether it is a figure of the poses of a map, which a bound holds for every pose:
    /// the regular workspace meets it too.
    pub fn of_poses(&self) -> bool {
        matches!(
            self,
            Quantity::Column { .. } | Quantity::ReachableShare | Quantity::InBandShare(_)
        )
    }
}

const NAMED: [&str; 8] = [
    "gci",
    "reachable_share",
    "in_band_share",
    "in_band_t_share",
    "in_band_r_share",
    "workspace_mm",
    "footprint_mm",
    "moving_mass_kg",
];

/// What a quantity's text means, for the task map of `task` (`key`: where the text is,
/// for the error); `workspace`: whether the study has a `[workspace]`.
pub(super) fn quantity(
    text: &str,
    key: &str,
    task: &Study,
    workspace: bool,
) -> Result<Quantity, KeyError> {
    let fail = |why: String| KeyError::at(key, format!("`{key}` = \"{text}\": {why}"));
    let text = text.trim();
    let named = match text {
        "gci" => Some(Quantity::Gci),
        "reachable_share" => Some(Quantity::ReachableShare),
        "in_band_share" => Some(Quantity::InBandShare(BandKind::Full)),
        "in_band_t_share" => Some(Quantity::InBandShare(BandKind::Translational)),
        "in_band_r_share" => Some(Quantity::InBandShare(BandKind::Rotational)),
        "workspace_mm" => Some(Quantity::WorkspaceMm),
        "footprint_mm" => Some(Quantity::FootprintMm),
        "moving_mass_kg" => Some(Quantity::MovingMassKg),
        _ => None,
    };
    if let Some(q) = named {
        if q == Quantity::WorkspaceMm && !workspace {
            return Err(fail(
                "the regular workspace needs a `[workspace]` section (its `shape`, `z_mm` and `max_mm`)".into(),
            ));
        }
        if q == Quantity::MovingMassKg && task.robot.mass.is_none() {
            return Err(fail(format!(
                "robot `{}` has no mass model, which the moving mass needs: add a [mass] table to its robot file (or `[robot.set.mass]`), or use a robot with one (the `paper` preset has assumed masses)",
                task.robot.name
            )));
        }
        return Ok(q);
    }
    let aggregate = [Aggregate::Min, Aggregate::Max, Aggregate::Mean]
        .into_iter()
        .find_map(|a| {
            let inner = text.strip_prefix(a.name())?.trim().strip_prefix('(')?;
            Some((a, inner.strip_suffix(')')?.trim()))
        });
    let Some((of, column)) = aggregate else {
        let hint = closest(text, NAMED.iter().copied())
            .map(|n| format!("did you mean `{n}`? "))
            .unwrap_or_default();
        return Err(fail(format!(
            "{hint}a quantity is one of {} or `min(COLUMN)`, `max(COLUMN)`, `mean(COLUMN)` of a column of the task's map",
            NAMED.map(|n| format!("`{n}`")).join(", ")
        )));
    };
    let reduced = task.orientations.is_some();
    let table = map_table(reduced);
    let what = if reduced {
        "the task's reduced map (it has [task.orientations])"
    } else {
        "the task's map"
    };
    let Some(found) = table.column(column) else {
        let other = map_table(!reduced).column(column).is_some();
        let hint = if other && reduced {
            " (a per-pose column: with [task.orientations] the map has one row a position, e.g. `cond_max`, `fe_min_min`, `reachable_fraction`)".to_string()
        } else if other {
            " (a reduced-map column: the task has no [task.orientations])".to_string()
        } else {
            closest(column, table.columns().iter().map(|c| c.name.as_str()))
                .map(|n| format!(": did you mean `{n}`?"))
                .unwrap_or_default()
        };
        return Err(fail(format!("`{column}` is not a column of {what}{hint}")));
    };
    if matches!(found.kind, Kind::Text { .. }) {
        return Err(fail(format!(
            "`{column}` is a text column: use a numeric column of {what}"
        )));
    }
    if found.role == Role::Dynamic && !task.dynamic_columns.iter().any(|c| c == column) {
        return Err(fail(format!(
            "`{column}` is a dynamic metric, which needs the robot's [mass] and a `[task.dynamics]` section listing it (e.g. `metrics = [\"{}\"]`)",
            column
                .trim_end_matches("_nm")
                .trim_end_matches(char::is_numeric)
        )));
    }
    Ok(Quantity::Column {
        of,
        column: column.to_string(),
    })
}

/// A bound on a quantity: `{ of = "max(cond)", at_most = 50 }`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    pub quantity: Quantity,
    pub at_most: Option<f64>,
    pub at_least: Option<f64>,
}

/// The bands every task pose must be inside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandKind {
    Full,
    Translational,
    Rotational,
}

impl BandKind {
    /// Its place among the bands of a map summary: 6-D, translational, rotational.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            BandKind::Full => "6d",
            BandKind::Translational => "t",
            BandKind::Rotational => "r",
        }
    }
}

/// One objective: a quantity to make as large or as small as can be.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    pub quantity: Quantity,
    pub maximise: bool,
}

impl Objective {
    /// "maximise gci".
    pub fn describe(&self) -> String {
        let verb = if self.maximise {
            "maximise"
        } else {
            "minimise"
        };
        format!("{verb} {}", self.quantity.name())
    }
}

pub(super) fn band_kinds(names: &[String]) -> Result<Vec<BandKind>, KeyError> {
    names
        .iter()
        .map(|n| match n.as_str() {
            "6d" => Ok(BandKind::Full),
            "t" => Ok(BandKind::Translational),
            "r" => Ok(BandKind::Rotational),
            other => Err(KeyError::at(
                "constraints.in_band",
                format!(
                    "`constraints.in_band`: \"{other}\" is not a band: use \"6d\" (the full 6-D band), \"t\" (translational) or \"r\" (rotational)"
                ),
            )),
        })
        .collect()
}
