//! Explicit poses, given as a vector or read from a CSV file.
//!
//! # CSV format
//! A header row naming the columns `x_mm, y_mm, z_mm, roll_deg, pitch_deg, yaw_deg`
//! ([`LIST_COLUMNS`]) in any order (other columns are ignored), then one pose per row:
//! x, y, z of the tool point in mm and roll, pitch, yaw in degrees, every value finite.
//! Fields are trimmed, may be quoted, and every row has as many fields as the header.
//! Blank lines and lines starting with `#` are skipped; a UTF-8 byte order mark is
//! accepted. Errors name the file, the line (from 1) and the column, and say the fix.

use super::{SamplingError, check_finite, check_index};
use crate::kinematics::pose::Pose;
use std::fmt::Write as _;

/// One cell of [`PoseList::to_csv_string`]: an SI coordinate in mm or degrees, as the
/// shortest decimal that reads back to it (`250`, `12.5`; see [`crate::units::edge_text`]).
fn list_cell(si: f64, millimetres: bool) -> String {
    let short = if millimetres {
        crate::units::written_mm(si)
    } else {
        crate::units::written_deg(si)
    };
    let text = format!("{short}");
    if crate::units::read_edge(&text, millimetres) == Some(si) {
        text
    } else {
        crate::units::edge_text(si, millimetres)
    }
}

/// The six required columns, in the order of [`Pose::to_mm_deg`].
pub const LIST_COLUMNS: [&str; 6] = ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"];

const HEADER: &str = "x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg";

fn unit_of(column: usize) -> &'static str {
    if column < 3 { "mm" } else { "degrees" }
}

/// A pose-list CSV file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseListError {
    #[error("{file}: cannot read the pose list: {reason}")]
    Unreadable { file: String, reason: String },
    #[error(
        "{file}: line 1: the file is empty: start it with the header `{HEADER}`, then one pose per row"
    )]
    Empty { file: String },
    #[error("{file}: line {line}: not valid CSV: {message}")]
    Syntax {
        file: String,
        line: u64,
        message: String,
    },
    #[error(
        "{file}: line {line}: missing column `{column}` in the header{}: the header must name the columns {HEADER} (any order)",
        suggestion.as_ref().map(|s| format!(" (found `{s}`: rename it to `{column}`, values in {})", unit_of_name(column))).unwrap_or_default()
    )]
    MissingColumn {
        file: String,
        line: u64,
        column: &'static str,
        suggestion: Option<String>,
    },
    #[error(
        "{file}: line {line}: column `{column}` appears twice in the header (fields {first} and {second}): keep one"
    )]
    DuplicateColumn {
        file: String,
        line: u64,
        column: &'static str,
        first: usize,
        second: usize,
    },
    #[error("{file}: line {line}: no pose after the header: add one pose per row")]
    NoPoses { file: String, line: u64 },
    #[error(
        "{file}: line {line}: wrong field count, {found} fields but the header has {expected}{}: give one value per header column",
        field_count_detail(.found, .expected, .missing_column)
    )]
    FieldCount {
        file: String,
        line: u64,
        found: usize,
        expected: usize,
        /// The first required column left without a value, when fields are missing.
        missing_column: Option<&'static str>,
    },
    #[error(
        "{file}: line {line}, column `{column}`: {}: write a decimal number in {}",
        if value.is_empty() { "the value is empty".to_string() } else { format!("`{value}` is not a number") },
        unit_of_name(column)
    )]
    BadNumber {
        file: String,
        line: u64,
        column: &'static str,
        value: String,
    },
    #[error(
        "{file}: line {line}, column `{column}`: `{value}` is not finite: write a finite number in {}",
        unit_of_name(column)
    )]
    NonFinite {
        file: String,
        line: u64,
        column: &'static str,
        value: String,
    },
}

impl PoseListError {
    /// The line of the file the error is about (from 1), when there is one.
    pub fn line(&self) -> Option<u64> {
        match self {
            PoseListError::Unreadable { .. } => None,
            PoseListError::Empty { .. } => Some(1),
            PoseListError::Syntax { line, .. }
            | PoseListError::MissingColumn { line, .. }
            | PoseListError::DuplicateColumn { line, .. }
            | PoseListError::NoPoses { line, .. }
            | PoseListError::FieldCount { line, .. }
            | PoseListError::BadNumber { line, .. }
            | PoseListError::NonFinite { line, .. } => Some(*line),
        }
    }
}

fn unit_of_name(column: &str) -> &'static str {
    unit_of(LIST_COLUMNS.iter().position(|c| *c == column).unwrap_or(0))
}

fn field_count_detail(found: &usize, expected: &usize, missing: &Option<&'static str>) -> String {
    match missing {
        Some(column) => format!(" (no value for column `{column}`)"),
        None if found > expected => format!(" (field {} has no header column)", expected + 1),
        None => String::new(),
    }
}

/// An explicit list of poses (SI), in order.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseList {
    poses: Vec<Pose>,
}

impl PoseList {
    /// At least one pose, every coordinate finite.
    pub fn new(poses: Vec<Pose>) -> Result<Self, SamplingError> {
        if poses.is_empty() {
            return Err(SamplingError::EmptyList);
        }
        for (i, pose) in poses.iter().enumerate() {
            check_finite(&format!("pose list: pose {i}"), &pose.coordinates())?;
        }
        Ok(PoseList { poses })
    }

    /// Reads a CSV file of poses in mm and degrees (see the module docs).
    pub fn from_csv(path: &std::path::Path) -> Result<Self, PoseListError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| PoseListError::Unreadable {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        Self::parse_csv(&file, &bytes)
    }

    /// Parses CSV text of poses in mm and degrees; `file` names it in messages.
    pub fn parse_csv(file: &str, bytes: &[u8]) -> Result<Self, PoseListError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(bytes);
        let syntax = |e: csv::Error| PoseListError::Syntax {
            file: file.to_string(),
            line: e.position().map_or(1, |p| p.line()),
            message: match e.kind() {
                csv::ErrorKind::Utf8 { .. } => {
                    "a field is not valid UTF-8: save the file as UTF-8".to_string()
                }
                _ => e.to_string(),
            },
        };
        let mut record = csv::StringRecord::new();
        if !reader.read_record(&mut record).map_err(syntax)? {
            return Err(PoseListError::Empty {
                file: file.to_string(),
            });
        }
        let header_line = record.position().map_or(1, |p| p.line());
        let header: Vec<String> = record.iter().map(str::to_string).collect();
        let mut columns = [0usize; 6];
        for (k, name) in LIST_COLUMNS.iter().enumerate() {
            let mut hits = header.iter().enumerate().filter(|(_, h)| h == name);
            match (hits.next(), hits.next()) {
                (Some((i, _)), None) => columns[k] = i,
                (Some((i, _)), Some((j, _))) => {
                    return Err(PoseListError::DuplicateColumn {
                        file: file.to_string(),
                        line: header_line,
                        column: name,
                        first: i + 1,
                        second: j + 1,
                    });
                }
                (None, _) => {
                    return Err(PoseListError::MissingColumn {
                        file: file.to_string(),
                        line: header_line,
                        column: name,
                        suggestion: suggest_column(name, &header),
                    });
                }
            }
        }
        let mut poses = Vec::new();
        while reader.read_record(&mut record).map_err(syntax)? {
            let line = record.position().map_or(0, |p| p.line());
            if record.len() != header.len() {
                let missing_column = columns
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| **i >= record.len())
                    .min_by_key(|(_, i)| **i)
                    .map(|(k, _)| LIST_COLUMNS[k]);
                return Err(PoseListError::FieldCount {
                    file: file.to_string(),
                    line,
                    found: record.len(),
                    expected: header.len(),
                    missing_column,
                });
            }
            let mut values = [0.0; 6];
            for (k, &i) in columns.iter().enumerate() {
                let text = &record[i];
                let value: f64 = text.parse().map_err(|_| PoseListError::BadNumber {
                    file: file.to_string(),
                    line,
                    column: LIST_COLUMNS[k],
                    value: text.to_string(),
                })?;
                if !value.is_finite() {
                    return Err(PoseListError::NonFinite {
                        file: file.to_string(),
                        line,
                        column: LIST_COLUMNS[k],
                        value: text.to_string(),
                    });
                }
                // The exact reader of the map's pose cells (a long decimal reaches a
                // value no f64 in mm or degrees converts to).
                values[k] = crate::units::read_edge(text, k < 3).unwrap_or(f64::NAN);
            }
            poses.push(Pose::from_coordinates(values));
        }
        if poses.is_empty() {
            return Err(PoseListError::NoPoses {
                file: file.to_string(),
                line: header_line,
            });
        }
        Ok(PoseList { poses })
    }

    /// The poses as CSV text in mm and degrees, with the header of [`LIST_COLUMNS`];
    /// values are printed in the shortest form that [`PoseList::parse_csv`] reads back
    /// to the same pose.
    pub fn to_csv_string(&self) -> String {
        let mut out = String::with_capacity(HEADER.len() + 1 + 64 * self.poses.len());
        out.push_str(HEADER);
        out.push('\n');
        for pose in &self.poses {
            let v = pose.coordinates();
            let cells: Vec<String> = (0..6).map(|k| list_cell(v[k], k < 3)).collect();
            let _ = writeln!(out, "{}", cells.join(","));
        }
        out
    }

    /// Writes [`PoseList::to_csv_string`] to `path`.
    pub fn write_csv(&self, path: &std::path::Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_csv_string())
    }

    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    pub fn len(&self) -> u64 {
        self.poses.len() as u64
    }

    /// Always false: a pose list has at least one pose.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// Pose number `index` (SI).
    ///
    /// # Panics
    /// If `index >= self.len()`.
    pub fn pose(&self, index: u64) -> Pose {
        check_index("pose list", index, self.len());
        self.poses[index as usize]
    }
}

/// A header field that looks like the missing column `column`: the same name in
/// another case or unit (`Z_mm`, `z`, `z_m`), or a near misspelling.
fn suggest_column(column: &str, header: &[String]) -> Option<String> {
    let stem = |s: &str| -> String {
        let s = s.trim().to_ascii_lowercase();
        s.split(['_', ' ', '(', '['])
            .next()
            .unwrap_or("")
            .to_string()
    };
    let wanted = stem(column);
    let free = || {
        header
            .iter()
            .filter(|h| !LIST_COLUMNS.contains(&h.as_str()) && !h.is_empty())
    };
    if let Some(h) = free().find(|h| stem(h) == wanted) {
        return Some(h.clone());
    }
    crate::suggest::closest(column, free().map(String::as_str)).map(str::to_string)
}
