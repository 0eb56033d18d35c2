//! Study files (TOML, `version = 1`): a complete, reproducible map job, read and
//! validated into a [`Study`]. Errors name the file, the field and the fix.
//!
//! `sections` is the file as serde reads it; `sampler`, `metrics` and `output` check
//! their sections' values; a robot's `set` overrides are in [`crate::input::robot_overrides`].

mod metrics;
mod output;
mod sampler;
mod sections;

pub(crate) use sections::RobotSection;

use crate::input::error::KeyError;
use crate::metrics::MetricSettings;
use crate::metrics::reduced::OrientationSet;
use crate::output::format::Format;
use crate::robot::{Robot, WorkingMode};
use crate::sampling::{COORDINATES, GridShape, Sampler};
use crate::suggest::with_suggestion;
use sections::StudyFile;
use std::path::{Path, PathBuf};

/// Refinement tolerances along an edge, in the edge units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Largest error of a refined x, y or z (mm).
    pub mm: f64,
    /// Largest error of a refined roll, pitch or yaw (degrees).
    pub deg: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            mm: 1e-6,
            deg: 1e-6,
        }
    }
}

pub use crate::input::error::StudyError;

/// The most data rows of one part of a split CSV map: a spreadsheet's 1,048,576 rows
/// less the header.
pub const MAX_CSV_PART_ROWS: u64 = 1_048_575;

/// A validated study.
pub struct Study {
    pub name: String,
    pub description: Option<String>,
    pub robot: Robot,
    pub mode: WorkingMode,
    pub sampler: Sampler,
    /// Orientations nested in every position (a reduced map), or none.
    pub orientations: Option<OrientationSet>,
    pub settings: MetricSettings,
    pub folder: PathBuf,
    pub formats: Vec<Format>,
    /// HDF5 deflate level (0 to 9).
    pub deflate_level: u8,
    /// The metric columns to write, in the canonical order (of [`crate::output::metric_columns`],
    /// or of [`crate::output::reduced_columns`] for a reduced map) whatever the order of
    /// the study's list; `None` writes them all. The pose columns (the position of a
    /// reduced map) and, per pose, `reachable` and `status` are always written and
    /// never listed here.
    pub columns: Option<Vec<String>>,
    /// How map floats are stored (`output.precision`).
    pub precision: crate::output::Precision,
    /// Data rows of each part of a split `map.csv` (`map-001.csv`, ...), at most
    /// [`MAX_CSV_PART_ROWS`]; `None` writes one `map.csv`.
    pub csv_part_rows: Option<u64>,
    /// The field separator and decimal mark of `map.csv` (`[output.csv]`).
    pub csv_style: crate::output::csv::CsvStyle,
    /// The file's text, stored with the outputs.
    pub text: String,
    /// Refinement tolerances of `hexamap atlas` (`[atlas]`).
    pub atlas: Tolerances,
    /// The dynamic columns to write (`[dynamics] metrics`), in canonical order (of
    /// [`crate::metrics::dynamic::dynamic_columns`], or of
    /// [`crate::metrics::dynamic::reduced_dynamic_columns`] for a reduced map); empty without
    /// `[dynamics]`. Their settings are `settings.dynamics`.
    pub dynamic_columns: Vec<String>,
}

impl Study {
    /// The grid shape for the summary, when the sampler is a grid.
    pub fn grid_shape(&self) -> Option<GridShape> {
        grid_shape_of(&self.sampler)
    }
}

/// The sampler of a study's `[sampler]` table, for a study file in `base`: what a study
/// with that section has (a design's workspace cubes are read this way, without the rest
/// of their study).
pub fn sampler_of(section: toml::Table, base: &Path) -> Result<Sampler, KeyError> {
    let section: sections::SamplerSection = toml::Value::Table(section)
        .try_into()
        .map_err(|e: toml::de::Error| KeyError::at("sampler", format!("`sampler`: {e}")))?;
    sampler::sampler(&section, base)
}

/// The grid shape for a map's summary, when `sampler` is a grid.
pub fn grid_shape_of(sampler: &Sampler) -> Option<GridShape> {
    let axes = sampler.grid_axes()?;
    let lengths = axes.iter().map(|a| a.values.len()).collect();
    let positions_only = axes.iter().all(|a| a.coordinate < 3);
    // The spacing of every axis with more than one point: an axis of one point is a
    // fixed coordinate, and gives the map no extent (a 1-point z and a 21-point x make
    // a line, not an area of zero).
    let position_spacing = positions_only
        .then(|| {
            axes.iter()
                .filter(|a| a.values.len() > 1)
                .map(|a| a.values[1] - a.values[0])
                .collect::<Vec<f64>>()
        })
        .filter(|spacing| !spacing.is_empty());
    Some(GridShape {
        axes: axes
            .iter()
            .map(|a| COORDINATES[a.coordinate].to_string())
            .collect(),
        lengths,
        position_spacing,
        values: axes
            .iter()
            .map(|a| {
                let unit = if a.coordinate < 3 {
                    crate::units::written_mm
                } else {
                    crate::units::written_deg
                };
                a.values.iter().map(|&v| unit(v)).collect()
            })
            .collect(),
    })
}

/// A study's name (its file's stem unless given), output folder (`output/<name>` unless
/// given) and formats (CSV unless given, each one of [`Format::ALL`]): the same for map and
/// dynamics studies.
pub fn name_and_output(
    path: &Path,
    name: Option<String>,
    folder: Option<String>,
    formats: Option<Vec<String>>,
) -> Result<(String, PathBuf, Vec<Format>), KeyError> {
    if let Some(given) = &name
        && (given.trim().is_empty() || given.contains(['/', '\\']))
    {
        return Err(KeyError::at(
            "name",
            format!(
                "`name` = {given:?} cannot name the default output folder output/<name> (it is empty or holds a path separator): give a plain name such as \"my-study\", or remove the key to use the file's name"
            ),
        ));
    }
    let name = name.unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    if let Some(folder) = &folder
        && folder.trim().is_empty()
    {
        return Err(KeyError::at(
            "output.folder",
            format!(
                "`output.folder` = {folder:?} is empty, which would write into the current folder: give the folder to write, e.g. \"output/{name}\" (the default when the key is left out)"
            ),
        ));
    }
    let folder = PathBuf::from(folder.unwrap_or_else(|| format!("output/{name}")));
    let formats = match formats {
        None => vec![Format::Csv],
        Some(names) if names.is_empty() => {
            return Err(KeyError::at(
                "output.formats",
                format!(
                    "`output.formats` = [] lists no format, so nothing but study.toml and summary.json would be written: give at least one of {:?}, or remove the key for the default [\"csv\"]",
                    Format::ALL.map(Format::name)
                ),
            ));
        }
        Some(names) => names
            .iter()
            .map(|f| {
                Format::from_name(f).ok_or_else(|| {
                    KeyError::at(
                        "output.formats",
                        format!(
                            "`output.formats`: unknown format \"{f}\": use one of {:?}",
                            Format::ALL.map(Format::name)
                        ),
                    )
                })
            })
            .collect::<Result<_, _>>()?,
    };
    Ok((name, folder, formats))
}

impl Study {
    /// Reads and validates `path`.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            StudyError::new(
                &file,
                KeyError::whole_file(format!("cannot read the study file ({e}): check the path")),
            )
        })?;
        let fail = |e: KeyError| StudyError::new(&file, e.located_in(&text));
        let parsed = parse(&text).map_err(fail)?;
        Study::from_parsed(path, parsed, text.clone()).map_err(fail)
    }

    /// The study of `text`, as if read from the file `path` (files it names are looked up
    /// beside it): a design study builds its task and workspace studies this way, so
    /// they are exactly the studies `hexamap map` reads from the files it writes.
    pub fn from_text(path: &Path, text: String) -> Result<Study, KeyError> {
        let parsed = parse(&text)?;
        Study::from_parsed(path, parsed, text)
    }

    /// The study of the file at `path`, read as `parsed` from `text`.
    fn from_parsed(path: &Path, parsed: StudyFile, text: String) -> Result<Study, KeyError> {
        let base = path.parent().unwrap_or(Path::new("."));
        let (robot, mode) = parsed.robot.load(base)?;
        let sampler = sampler::sampler(&parsed.sampler, base)?;
        let orientations =
            sampler::orientations(parsed.orientations.as_ref(), &parsed.sampler, &sampler)?;
        let mut settings = metrics::settings(&parsed.metrics, &robot)?;
        let mut dynamic_columns = Vec::new();
        if let Some(section) = &parsed.dynamics {
            let (dynamics, columns) = metrics::dynamics(section, &robot, orientations.is_some())?;
            settings.dynamics = Some(dynamics);
            dynamic_columns = columns;
        }
        let (name, folder, formats) = name_and_output(
            path,
            parsed.name,
            parsed.output.folder.clone(),
            parsed.output.formats.clone(),
        )?;
        let output = output::options(&parsed.output, &formats, orientations.is_some())?;
        let atlas = metrics::atlas_tolerances(parsed.atlas.unwrap_or_default())?;
        Ok(Study {
            atlas,
            dynamic_columns,
            deflate_level: output.deflate_level,
            columns: output.columns,
            precision: output.precision,
            csv_part_rows: output.csv_part_rows,
            csv_style: output.csv_style,
            orientations,
            name,
            description: parsed.description,
            robot,
            mode,
            sampler,
            settings,
            folder,
            formats,
            text,
        })
    }
}

/// The text of a map study read by serde, its version checked; a sampler error located
/// at its key and line.
fn parse(text: &str) -> Result<StudyFile, KeyError> {
    // A dynamics study (input/dynamics_study.rs) is another kind of file: say which
    // command runs it rather than which of its keys a map study does not know.
    if let Ok(table) = text.parse::<toml::Table>()
        && let Some(kind) = table.get("kind").and_then(|k| k.as_str())
    {
        return Err(KeyError::at(
            "kind",
            if kind == "dynamics" {
                "`kind` = \"dynamics\": this is a dynamics study, run it with `hexamap dynamics <study.toml>`".to_string()
            } else if kind == "design" {
                "`kind` = \"design\": this is a design study, run it with `hexamap design <study.toml>`".to_string()
            } else {
                format!(
                    "`kind` = \"{kind}\": a map study has no `kind` (a dynamics study has `kind = \"dynamics\"`)"
                )
            },
        ));
    }
    let parsed: StudyFile = toml::from_str(text).map_err(|e| {
        sampler::sampler_error(text).unwrap_or_else(|| {
            // TOML holds 64-bit integers: a longer one fails as the text is read.
            let message = e.to_string().replace(
                " as i128, expected any value",
                " is too large: whole numbers in a study are at most 9223372036854775807",
            );
            KeyError::whole_file(with_suggestion(&message))
        })
    })?;
    if parsed.version != 1 {
        return Err(KeyError::at(
            "version",
            format!(
                "`version` = {} is not supported: this hexamap reads version 1",
                parsed.version
            ),
        ));
    }
    Ok(parsed)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROBOT: &str = "version = 1\n[robot]\nuse = \"paper\"\n";
    const PATH: &str = "[sampler]\nkind = \"path\"\nfrom = [0,0,-350,0,0,0]\nto = [200,0,-350,0,0,0]\npoints = 11\n";

    /// The error of the study `text`, read as if from `t.toml`.
    fn error_of(text: &str) -> KeyError {
        match parse(text) {
            Err(e) => e,
            Ok(parsed) => Study::from_parsed(Path::new("t.toml"), parsed, text.to_string())
                .err()
                .expect("a bad study"),
        }
    }

    #[test]
    fn a_value_error_names_its_key() {
        let e = error_of(&format!("{ROBOT}{PATH}[metrics]\nband = [2, 1]\n"));
        assert_eq!(e.key.as_deref(), Some("metrics.band"));
        assert_eq!(e.message, "`metrics.band` = [2, 1]: needs 0 < low < high");
        let e = error_of(&format!("{ROBOT}{PATH}[robot.set]\nhexa.h_m = 480\n"));
        assert_eq!(e.key.as_deref(), Some("robot.set.hexa.h_m"));
        let e = error_of(&format!("{ROBOT}{PATH}[output]\nformats = [\"xlsx\"]\n"));
        assert_eq!(e.key.as_deref(), Some("output.formats"));
    }

    #[test]
    fn a_sampler_error_names_its_key_and_line() {
        let grid = "[sampler]\nkind = \"grid\"\nfixed = [0,0,-350,0,0,0]\n[[sampler.axis]]\ncoordinate = \"x\"\nfrom = 0\nto = 10\nstpes = 3\n";
        let e = error_of(&format!("{ROBOT}{grid}"));
        assert_eq!(e.key.as_deref(), Some("sampler.axis[1].stpes"));
        assert_eq!(e.line, Some(11));
        assert!(
            e.message.contains("(did you mean `steps`?)"),
            "{}",
            e.message
        );
    }
}
