//! The trajectory CSV: timed poses of the platform, optionally with their twist and twist
//! rate, read into a [`CsvTrajectory`].
//!
//! Columns, by name in any order (edge units, world axes):
//! - `t_s`, `x_mm`, `y_mm`, `z_mm`, `roll_deg`, `pitch_deg`, `yaw_deg` (required);
//! - optionally all twelve of `vx_mm_s`, `vy_mm_s`, `vz_mm_s`, `wx_deg_s`, `wy_deg_s`,
//!   `wz_deg_s` (the twist: velocity of Pc and angular velocity) and `ax_mm_s2`,
//!   `ay_mm_s2`, `az_mm_s2`, `alx_deg_s2`, `aly_deg_s2`, `alz_deg_s2` (its rate).
//!
//! Blank lines and lines starting with `#` are skipped. Time must increase strictly; it is
//! counted from the first row (a file starting at t = 2 s gives samples from t = 0).
//!
//! Between rows: with rates, a quintic through each coordinate's value, rate and second
//! derivative at both rows (C², and exact at every row); without, a C² cubic spline
//! through each coordinate, by default *clamped at rest* (zero velocity at the first and
//! last rows), since a recorded motion starts and ends with the robot stopped: a natural
//! spline would start at a speed, i.e. a step from rest that no sample shows. A natural
//! spline (zero second derivative at both ends) is there for a stretch cut out of a longer
//! motion. Angles go through roll, pitch and yaw (R = Rz·Ry·Rx) and must be written
//! continuously (no ±180° jump between rows).

use crate::dynamics::Twist;
use crate::dynamics::spline::{CubicSpline, EndCondition, QuinticHermite};
use crate::dynamics::trajectory::{Trajectory, from_coordinates, rpy_rates_from_angular};
use crate::kinematics::Pose;
use crate::robot::Vec3;
use crate::units::{deg, mm};
use std::path::Path;

/// The pose columns, in the order of [`Pose::coordinates`], after `t_s`.
pub const POSE_COLUMNS: [&str; 6] = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"];
/// The twist columns.
pub const TWIST_COLUMNS: [&str; 6] = [
    "vx_mm_s", "vy_mm_s", "vz_mm_s", "wx_deg_s", "wy_deg_s", "wz_deg_s",
];
/// The twist rate columns.
pub const RATE_COLUMNS: [&str; 6] = [
    "ax_mm_s2",
    "ay_mm_s2",
    "az_mm_s2",
    "alx_deg_s2",
    "aly_deg_s2",
    "alz_deg_s2",
];

/// How a trajectory CSV without rates is interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SplineEnds {
    /// Clamped: zero velocity at the first and last rows (the default).
    #[default]
    AtRest,
    /// Natural: zero second derivative at the first and last rows.
    Natural,
}

impl SplineEnds {
    pub fn name(&self) -> &'static str {
        match self {
            SplineEnds::AtRest => "at_rest",
            SplineEnds::Natural => "natural",
        }
    }
}

/// A trajectory CSV that cannot be used: the message names the file, the line and the
/// column when there is one, and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", place(*line, column.as_deref()))]
pub struct TrajectoryCsvError {
    pub file: String,
    /// 1-based line of the file.
    pub line: Option<usize>,
    pub column: Option<String>,
    pub message: String,
}

fn place(line: Option<usize>, column: Option<&str>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!("line {l}, column `{c}`: "),
        (Some(l), None) => format!("line {l}: "),
        (None, Some(c)) => format!("column `{c}`: "),
        (None, None) => String::new(),
    }
}

#[derive(Debug, Clone)]
enum Interpolant {
    Spline(Vec<CubicSpline>),
    Hermite(Vec<QuinticHermite>),
}

/// The motion of a trajectory CSV.
#[derive(Debug, Clone)]
pub struct CsvTrajectory {
    /// Row times, from the first row (s).
    times: Vec<f64>,
    /// One interpolant per coordinate (x, y, z in m; roll, pitch, yaw in rad).
    coordinates: Interpolant,
    /// Whether the file gave the twist and its rate.
    pub with_rates: bool,
    /// The file's first time (s): times are counted from it.
    pub start_time: f64,
}

impl Trajectory for CsvTrajectory {
    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        let (mut q, mut dq, mut ddq) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        for i in 0..6 {
            (q[i], dq[i], ddq[i]) = match &self.coordinates {
                Interpolant::Spline(s) => s[i].eval(t),
                Interpolant::Hermite(h) => h[i].eval(t),
            };
        }
        from_coordinates(&q, &dq, &ddq)
    }

    fn knots(&self) -> Option<Vec<f64>> {
        Some(self.times.clone())
    }
}

/// Reads the trajectory CSV at `path`.
pub fn load(path: &Path, ends: SplineEnds) -> Result<CsvTrajectory, TrajectoryCsvError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| TrajectoryCsvError {
        file: file.clone(),
        line: None,
        column: None,
        message: format!("cannot read the trajectory file ({e}): check the path"),
    })?;
    parse_str(&text, &file, ends)
}

/// Reads a trajectory CSV from `text`; `file` names it in errors.
pub fn parse_str(
    text: &str,
    file: &str,
    ends: SplineEnds,
) -> Result<CsvTrajectory, TrajectoryCsvError> {
    let fail = Fail { file };
    // A byte order mark (spreadsheets write one) is not part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines
        .next()
        .ok_or_else(|| fail.at(None, None, "the file is empty: write a header line `t_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg` and at least two rows".into()))?;
    let columns = Columns::read(header, header_line, &fail)?;
    let mut rows = Rows::default();
    for (line, row) in lines {
        rows.push(&columns, line, row, &fail)?;
    }
    if rows.times.len() < 2 {
        return Err(fail.at(
            None,
            None,
            format!(
                "{} data row{}: a trajectory needs at least two rows (times and poses)",
                rows.times.len(),
                if rows.times.len() == 1 { "" } else { "s" }
            ),
        ));
    }
    Ok(rows.interpolate(ends))
}

/// Builds the errors of one file.
struct Fail<'f> {
    file: &'f str,
}

impl Fail<'_> {
    fn at(&self, line: Option<usize>, column: Option<&str>, message: String) -> TrajectoryCsvError {
        TrajectoryCsvError {
            file: self.file.to_string(),
            line,
            column: column.map(str::to_string),
            message,
        }
    }
}

/// The header: every column's name, where time and the pose are, and where the twelve
/// rate columns are when the file gives them.
struct Columns<'t> {
    names: Vec<&'t str>,
    /// `t_s`, then the pose columns in the order of [`POSE_COLUMNS`].
    pose: [usize; 7],
    /// The twist columns, then the twist rate columns; empty without rates.
    rates: Vec<usize>,
}

impl<'t> Columns<'t> {
    /// The header line `header` (line `line` of the file), checked.
    fn read(header: &'t str, line: usize, fail: &Fail) -> Result<Columns<'t>, TrajectoryCsvError> {
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let known: Vec<&str> = std::iter::once("t_s")
            .chain(POSE_COLUMNS)
            .chain(TWIST_COLUMNS)
            .chain(RATE_COLUMNS)
            .collect();
        for (k, name) in names.iter().enumerate() {
            if !known.contains(name) {
                let hint = crate::suggest::closest(name, known.iter().copied()).map_or_else(
                    || format!("the columns are {}", known.join(", ")),
                    |c| format!("did you mean `{c}`?"),
                );
                return Err(fail.at(
                    Some(line),
                    Some(name),
                    format!("unknown column (number {}): {hint}", k + 1),
                ));
            }
            if names[..k].contains(name) {
                return Err(fail.at(
                    Some(line),
                    Some(name),
                    "the column appears twice: keep one".into(),
                ));
            }
        }
        let index = |name: &str| names.iter().position(|n| *n == name);
        let mut pose = [0usize; 7];
        for (k, name) in std::iter::once("t_s").chain(POSE_COLUMNS).enumerate() {
            pose[k] = index(name).ok_or_else(|| {
                fail.at(
                    Some(line),
                    None,
                    format!(
                        "the header has no column `{name}`: a trajectory needs t_s, {}",
                        POSE_COLUMNS.join(", ")
                    ),
                )
            })?;
        }
        let rate_names: Vec<&str> = TWIST_COLUMNS.iter().chain(&RATE_COLUMNS).copied().collect();
        let rates: Vec<usize> = rate_names.iter().filter_map(|n| index(n)).collect();
        if !rates.is_empty() && rates.len() != rate_names.len() {
            let missing: Vec<&str> = rate_names
                .iter()
                .copied()
                .filter(|n| index(n).is_none())
                .collect();
            return Err(fail.at(
                Some(line),
                None,
                format!(
                    "the rates are partly given (missing {}): give all twelve twist and twist-rate columns, or none (a spline through the poses then gives them)",
                    missing.join(", ")
                ),
            ));
        }
        Ok(Columns { names, pose, rates })
    }
}

/// The rows read so far, in SI: times, poses and, with rates, each row's coordinate
/// rates and second derivatives.
#[derive(Default)]
struct Rows {
    times: Vec<f64>,
    q: Vec<[f64; 6]>,
    rates: Vec<([f64; 6], [f64; 6])>,
}

impl Rows {
    /// Reads `row`, line `line` of the file.
    fn push(
        &mut self,
        columns: &Columns,
        line: usize,
        row: &str,
        fail: &Fail,
    ) -> Result<(), TrajectoryCsvError> {
        let names = &columns.names;
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(fail.at(
                Some(line),
                None,
                format!(
                    "{} fields, the header has {}: give one value per column",
                    fields.len(),
                    names.len()
                ),
            ));
        }
        let number = |k: usize| -> Result<f64, TrajectoryCsvError> {
            fields[k]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    fail.at(
                        Some(line),
                        Some(names[k]),
                        format!("`{}` is not a finite number", fields[k]),
                    )
                })
        };
        let t = number(columns.pose[0])?;
        if let Some(&previous) = self.times.last()
            && t <= previous
        {
            return Err(fail.at(
                Some(line),
                Some("t_s"),
                format!(
                    "time {t} s does not come after the previous row's {previous} s: times must increase strictly"
                ),
            ));
        }
        let mut pose = [0.0; 6];
        for i in 0..6 {
            let v = number(columns.pose[i + 1])?;
            pose[i] = if i < 3 { mm(v) } else { deg(v) };
        }
        if let Some(last) = self.q.last() {
            for i in 3..6 {
                if (pose[i] - last[i]).abs() > std::f64::consts::PI {
                    return Err(fail.at(
                        Some(line),
                        Some(POSE_COLUMNS[i]),
                        "the angle jumps by more than 180° from the previous row: write the angles continuously (e.g. 181 instead of -179)".into(),
                    ));
                }
            }
        }
        if !columns.rates.is_empty() {
            let mut v = [0.0; 12];
            for (k, &column) in columns.rates.iter().enumerate() {
                let x = number(column)?;
                v[k] = if k % 6 < 3 { mm(x) } else { deg(x) };
            }
            let (mut dq, mut ddq) = ([0.0; 6], [0.0; 6]);
            dq[..3].copy_from_slice(&v[..3]);
            ddq[..3].copy_from_slice(&v[6..9]);
            let rpy = Vec3::new(pose[3], pose[4], pose[5]);
            let omega = Vec3::new(v[3], v[4], v[5]);
            let alpha = Vec3::new(v[9], v[10], v[11]);
            let (rate, accel) = rpy_rates_from_angular(&rpy, &omega, &alpha).ok_or_else(|| {
                fail.at(
                    Some(line),
                    Some("pitch_deg"),
                    "pitch at ±90°: roll and yaw are undefined there, so the angular velocity cannot be followed; keep |pitch| below 90°".into(),
                )
            })?;
            dq[3..].copy_from_slice(rate.as_slice());
            ddq[3..].copy_from_slice(accel.as_slice());
            self.rates.push((dq, ddq));
        }
        self.times.push(t);
        self.q.push(pose);
        Ok(())
    }

    /// The trajectory through at least two rows: quintics through the rates when the
    /// file gives them, else splines with `ends`.
    fn interpolate(self, ends: SplineEnds) -> CsvTrajectory {
        let with_rates = !self.rates.is_empty();
        let start_time = self.times[0];
        let times: Vec<f64> = self.times.iter().map(|t| t - start_time).collect();
        let coordinates = if with_rates {
            Interpolant::Hermite(
                (0..6)
                    .map(|i| {
                        let knots: Vec<[f64; 3]> = self
                            .q
                            .iter()
                            .zip(&self.rates)
                            .map(|(p, (dq, ddq))| [p[i], dq[i], ddq[i]])
                            .collect();
                        QuinticHermite::new(&times, &knots)
                            .expect("checked: rows ≥ 2, time increasing")
                    })
                    .collect(),
            )
        } else {
            let end = match ends {
                SplineEnds::AtRest => EndCondition::Clamped {
                    start: 0.0,
                    end: 0.0,
                },
                SplineEnds::Natural => EndCondition::Natural,
            };
            Interpolant::Spline(
                (0..6)
                    .map(|i| {
                        let y: Vec<f64> = self.q.iter().map(|p| p[i]).collect();
                        CubicSpline::new(&times, &y, end)
                            .expect("checked: rows ≥ 2, time increasing")
                    })
                    .collect(),
            )
        };
        CsvTrajectory {
            times,
            coordinates,
            with_rates,
            start_time,
        }
    }
}
