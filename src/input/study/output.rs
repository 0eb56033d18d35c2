//! The `[output]` section's checks: the columns a map writes and how a CSV map is split.

use super::MAX_CSV_PART_ROWS;
use super::sections::{CsvSection, OutputSection};
use crate::input::error::KeyError;
use crate::output::Precision;
use crate::output::format::{Format, names};
use crate::suggest::closest;

/// The `[output]` values besides the folder and the formats (see [`super::name_and_output`]).
pub(super) struct OutputOptions {
    pub(super) deflate_level: u8,
    pub(super) columns: Option<Vec<String>>,
    pub(super) precision: Precision,
    pub(super) csv_part_rows: Option<u64>,
    pub(super) csv_style: crate::output::csv::CsvStyle,
}

/// The `[output]` section checked, for a map that writes `formats` (one row a position
/// when `reduced`).
pub(super) fn options(
    section: &OutputSection,
    formats: &[Format],
    reduced: bool,
) -> Result<OutputOptions, KeyError> {
    let deflate_level = section
        .deflate_level
        .unwrap_or(crate::output::hdf5::DEFAULT_DEFLATE_LEVEL);
    if deflate_level > 9 {
        return Err(KeyError::at(
            "output.deflate_level",
            format!("`output.deflate_level` = {deflate_level}: use 0 (uncompressed) to 9"),
        ));
    }
    let columns = match &section.columns {
        None => None,
        Some(list) => Some(selected_columns(list, reduced)?),
    };
    let precision = match section.precision.as_deref() {
        None | Some("f64") => Precision::F64,
        Some("f32") => Precision::F32,
        Some(other) => {
            return Err(KeyError::at(
                "output.precision",
                format!(
                    "`output.precision` = \"{other}\": use \"f64\" (the default, exact) or \"f32\" (half the size, about 7 significant digits)"
                ),
            ));
        }
    };
    let csv_style = match &section.csv {
        None => crate::output::csv::CsvStyle::default(),
        Some(csv) => csv_style(csv)?,
    };
    let csv_part_rows = match &section.csv {
        None => None,
        Some(csv) => {
            if !formats.contains(&Format::Csv) {
                return Err(KeyError::at(
                    "output.csv",
                    format!(
                        "`output.csv`: the CSV options apply to `map.csv`, but `output.formats` = {:?} writes none: add \"csv\" to `output.formats` or remove [output.csv]",
                        names(formats)
                    ),
                ));
            }
            csv_part_rows(csv)?
        }
    };
    Ok(OutputOptions {
        deflate_level,
        columns,
        precision,
        csv_part_rows,
        csv_style,
    })
}

/// The field separator and decimal mark of `map.csv` (`output.csv.delimiter`,
/// `output.csv.decimal`).
fn csv_style(section: &CsvSection) -> Result<crate::output::csv::CsvStyle, KeyError> {
    let delimiter = match section.delimiter.as_deref() {
        None | Some(",") => b',',
        Some(";") => b';',
        Some("\t") => b'\t',
        Some(other) => {
            return Err(KeyError::at(
                "output.csv.delimiter",
                format!(
                    "`output.csv.delimiter` = {other:?}: use \",\" (the default), \";\" or \"\\t\" (a tab)"
                ),
            ));
        }
    };
    let decimal = match section.decimal.as_deref() {
        None | Some(".") => b'.',
        Some(",") => b',',
        Some(other) => {
            return Err(KeyError::at(
                "output.csv.decimal",
                format!("`output.csv.decimal` = {other:?}: use \".\" (the default) or \",\""),
            ));
        }
    };
    if decimal == b',' && delimiter == b',' {
        return Err(KeyError::at(
            "output.csv.decimal",
            "`output.csv.decimal` = \",\" needs another field separator: add `delimiter = \";\"` (or \"\\t\") to [output.csv]".to_string(),
        ));
    }
    Ok(crate::output::csv::CsvStyle { delimiter, decimal })
}

/// The metric columns of `list` in the canonical order, checked: every name a column of
/// the map (per pose, or reduced when `reduced`), none always written, none twice.
fn selected_columns(list: &[String], reduced: bool) -> Result<Vec<String>, KeyError> {
    let fail =
        |message: String| KeyError::at("output.columns", format!("`output.columns`: {message}"));
    let per_pose = crate::output::metric_columns();
    let per_position = crate::output::reduced_columns();
    let (canonical, other) = if reduced {
        (per_position, per_pose)
    } else {
        (per_pose, per_position)
    };
    let mut always = crate::output::POSE_COLUMNS[..if reduced { 3 } else { 6 }].to_vec();
    if !reduced {
        always.extend(["reachable", "status"]);
    }
    let mut seen = std::collections::HashSet::new();
    for name in list {
        if always.contains(&name.as_str()) {
            return Err(fail(format!(
                "\"{name}\" is always written ({} lead every row): list metric columns only, and remove \"{name}\"",
                always.join(", ")
            )));
        }
        if crate::metrics::dynamic::dynamic_columns().contains(name)
            || crate::metrics::dynamic::reduced_dynamic_columns().contains(name)
        {
            return Err(fail(format!(
                "\"{name}\" is a dynamic column: request it in a [dynamics] table (`metrics = [{}]`) and remove it here",
                crate::metrics::dynamic::DynamicMetric::ALL
                    .iter()
                    .map(|m| format!("\"{}\"", m.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        if !canonical.contains(name) {
            let mut message = format!("unknown column \"{name}\"");
            if other.contains(name) || crate::output::POSE_COLUMNS.contains(&name.as_str()) {
                message.push_str(if reduced {
                    ": with [orientations] the map has one row a position, with the reduced columns"
                } else {
                    ": it is a column of reduced maps, which need an [orientations] section"
                });
            }
            match closest(name, canonical.iter().map(String::as_str)) {
                Some(best) => message.push_str(&format!(" (did you mean \"{best}\"?)")),
                None => message.push_str(&format!(
                    " (the {} columns are: {})",
                    if reduced { "reduced" } else { "metric" },
                    canonical.join(", ")
                )),
            }
            return Err(fail(message));
        }
        if !seen.insert(name.as_str()) {
            return Err(fail(format!(
                "\"{name}\" is listed twice: list each column once"
            )));
        }
    }
    Ok(canonical
        .into_iter()
        .filter(|c| seen.contains(c.as_str()))
        .collect())
}

/// Rows per part of a split `map.csv`, or `None` for one file.
fn csv_part_rows(section: &CsvSection) -> Result<Option<u64>, KeyError> {
    let fail = |message: String| KeyError::at("output.csv.part_rows", message);
    match (section.split, section.part_rows) {
        (Some(true), None) => Ok(Some(MAX_CSV_PART_ROWS)),
        (Some(true), Some(n)) if (1..=MAX_CSV_PART_ROWS as i64).contains(&n) => Ok(Some(n as u64)),
        (Some(true), Some(n)) => Err(fail(format!(
            "`output.csv.part_rows` = {n}: give 1 to {MAX_CSV_PART_ROWS} data rows a part (a spreadsheet shows 1,048,576 rows, the header included)"
        ))),
        (_, Some(n)) => Err(fail(format!(
            "`output.csv.part_rows` = {n} needs `split = true` in [output.csv]: add it, or remove `part_rows` for one map.csv"
        ))),
        (_, None) => Ok(None),
    }
}
