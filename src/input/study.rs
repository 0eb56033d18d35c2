//! Study files (TOML, `version = 1`): a complete, reproducible map job, read and
//! validated into a [`Study`]. Errors name the file, the field and the fix.

use crate::input::robot_file;
use crate::metrics::reduced::OrientationSet;
use crate::metrics::{Band, MetricSettings, Thresholds};
use crate::robot::{Robot, WorkingMode};
use crate::sampling::GridShape;
use crate::sampling::{
    AxisRange, COORDINATES, Grid, PoseList, RandomBox, Sampler, SobolBox, Spacing,
};
use crate::units::{deg, mm};
use serde::Deserialize;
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

/// A study file that cannot be used: the message names the file, the field and the fix.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct StudyError {
    pub file: String,
    pub message: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    version: u32,
    name: Option<String>,
    description: Option<String>,
    robot: RobotSection,
    sampler: SamplerSection,
    orientations: Option<OrientationsSection>,
    #[serde(default)]
    metrics: MetricsSection,
    #[serde(default)]
    output: OutputSection,
    atlas: Option<AtlasSection>,
    dynamics: Option<DynamicsSection>,
}

/// Dynamic map metrics ([`crate::metrics::dynamic`]): which, and the acceleration magnitudes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicsSection {
    metrics: Vec<String>,
    /// a₀ of `tau_accel_max` (m/s², linear acceleration of Pc).
    accel_mps2: Option<f64>,
    /// α₀ of `tau_accel_max` (deg/s², angular acceleration), 0 by default.
    angular_accel_degps2: Option<f64>,
}

/// `hexamap atlas`: how finely each crossing is refined along its grid edge.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct AtlasSection {
    tolerance_mm: Option<f64>,
    tolerance_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotSection {
    /// A preset name or a robot file, relative to the study file.
    #[serde(rename = "use")]
    pub(crate) robot: String,
    mode: Option<String>,
    /// Robot-file keys that replace those of the robot in `use`.
    set: Option<toml::Table>,
}

impl RobotSection {
    /// The robot and working mode of a study's `[robot]`, for a study file in `base`
    /// (map and dynamics studies alike). Errors are whole messages.
    pub(crate) fn load(&self, base: &Path) -> Result<(Robot, WorkingMode), String> {
        // A robot file is looked up beside the study unless the name works as it is (a
        // preset, or a path from the working directory).
        let spec = if robot_file::load(&self.robot).is_ok() || !base.join(&self.robot).exists() {
            self.robot.clone()
        } else {
            base.join(&self.robot).display().to_string()
        };
        let robot = match &self.set {
            None => robot_file::load(&spec).map_err(|e| format!("`robot.use`: {e}"))?,
            Some(set) => overridden_robot(&spec, set)?,
        };
        let mode = match &self.mode {
            None => robot.mode,
            Some(name) => WorkingMode::from_name(name).ok_or_else(|| {
                format!("`robot.mode` = \"{name}\": use \"elbow-out\" or \"elbow-in\"")
            })?,
        };
        Ok((robot, mode))
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "lowercase")]
enum SamplerSection {
    Grid {
        /// x, y, z (mm), roll, pitch, yaw (deg) of the coordinates that do not vary.
        fixed: [f64; 6],
        axis: Vec<AxisSection>,
    },
    Path {
        from: [f64; 6],
        to: [f64; 6],
        points: u64,
    },
    Random {
        low: [f64; 6],
        high: [f64; 6],
        count: u64,
        seed: u64,
    },
    Sobol {
        low: [f64; 6],
        high: [f64; 6],
        count: u64,
        #[serde(default)]
        skip: u64,
        /// Owen scrambling seed; unscrambled without one.
        seed: Option<u64>,
    },
    List {
        /// A CSV of poses (x_mm, y_mm, z_mm, roll_deg, pitch_deg, yaw_deg), relative to
        /// the study file.
        file: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSection {
    coordinate: String,
    from: f64,
    to: f64,
    steps: Option<i64>,
    step: Option<f64>,
}

/// Orientations nested in every position: a grid of roll, pitch, yaw, each
/// `[from, to, steps]` in degrees, or an explicit `list` of `[roll, pitch, yaw]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OrientationsSection {
    roll: Option<[f64; 3]>,
    pitch: Option<[f64; 3]>,
    yaw: Option<[f64; 3]>,
    list: Option<Vec<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum LengthSetting {
    Named(String),
    Millimetres(f64),
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetricsSection {
    length: Option<LengthSetting>,
    band: Option<[f64; 2]>,
    ti_threshold: Option<f64>,
    det_threshold: Option<f64>,
    cond_threshold: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputSection {
    folder: Option<String>,
    formats: Option<Vec<String>>,
    /// HDF5 shuffle + deflate level, 0 (uncompressed) to 9.
    deflate_level: Option<u8>,
    /// The metric columns to write (all when absent).
    columns: Option<Vec<String>>,
    /// "f64" (default) or "f32".
    precision: Option<String>,
    csv: Option<CsvSection>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CsvSection {
    split: Option<bool>,
    part_rows: Option<i64>,
}

/// Output formats hexamap writes.
pub const FORMATS: &[&str] = &["csv", "hdf5"];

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
    pub formats: Vec<String>,
    /// HDF5 deflate level (0 to 9).
    pub deflate_level: u8,
    /// The metric columns to write, in the canonical order (of [`crate::output::metric_columns`],
    /// or of [`crate::metrics::reduced::reduced_columns`] for a reduced map) whatever the order of
    /// the study's list; `None` writes them all. The pose columns (the position of a
    /// reduced map) and, per pose, `reachable` and `status` are always written and
    /// never listed here.
    pub columns: Option<Vec<String>>,
    /// How map floats are stored (`output.precision`).
    pub precision: crate::output::Precision,
    /// Data rows of each part of a split `map.csv` (`map-001.csv`, ...), at most
    /// [`MAX_CSV_PART_ROWS`]; `None` writes one `map.csv`.
    pub csv_part_rows: Option<u64>,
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
        let axes = self.sampler.grid_axes()?;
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
}

/// Adds "did you mean" to serde's "unknown field `x`, expected one of `a`, `b`" (and to
/// its "unknown variant" messages, written the same way).
pub fn with_suggestion(message: &str) -> String {
    let Some(rest) = ["unknown field `", "unknown variant `"]
        .iter()
        .find_map(|start| message.split(start).nth(1))
    else {
        return message.to_string();
    };
    // `x`, expected one of `a`, `b`: the names sit between every other pair of backticks.
    let mut pieces = rest.split('`');
    let unknown = pieces.next().unwrap_or_default();
    let expected: Vec<&str> = pieces.skip(1).step_by(2).collect();
    let best = expected
        .iter()
        .map(|e| (strsim::levenshtein(unknown, e), *e))
        .filter(|(d, _)| *d <= 3)
        .min();
    match best {
        Some((_, e)) => format!("{} (did you mean `{e}`?)", message.trim_end()),
        None => message.to_string(),
    }
}

/// The error inside `[sampler]` located at its key. serde reads the sampler (a tagged
/// enum) from a buffer, so its errors point at the `[sampler]` header and a type error
/// does not name its key; each grid axis, then the section, is read again on its own,
/// and a key whose removal changes the error is the one at fault. `None` when the
/// sampler is not where the study fails.
fn sampler_error(text: &str) -> Option<String> {
    let table: toml::Table = text.parse().ok()?;
    let sampler = table.get("sampler")?.as_table()?;
    let culprit = |t: &toml::Table, read: &dyn Fn(toml::Value) -> Result<(), String>| {
        let message = read(toml::Value::Table(t.clone())).err()?;
        if let Some(unknown) = unknown_field(&message) {
            return Some((message.clone(), Some(unknown.to_string())));
        }
        let key = t.keys().find(|k| {
            let mut without = t.clone();
            without.remove(*k);
            read(toml::Value::Table(without)).err().as_ref() != Some(&message)
        });
        Some((message, key.cloned()))
    };
    let read_axis = |v: toml::Value| {
        AxisSection::deserialize(v)
            .map(|_| ())
            .map_err(|e| e.message().to_string())
    };
    let axes = sampler.get("axis").and_then(|a| a.as_array());
    for (k, axis) in axes.into_iter().flatten().enumerate() {
        let Some(axis) = axis.as_table() else {
            continue;
        };
        if let Some((message, key)) = culprit(axis, &read_axis) {
            let at = key
                .as_deref()
                .and_then(|key| line_of_key(text, "[[sampler.axis]]", k, key));
            return Some(located(
                "sampler.axis",
                Some(k),
                key.as_deref(),
                at,
                &message,
            ));
        }
    }
    let read_sampler = |v: toml::Value| {
        SamplerSection::deserialize(v)
            .map(|_| ())
            .map_err(|e| e.message().to_string())
    };
    let (message, key) = culprit(sampler, &read_sampler)?;
    let at = key
        .as_deref()
        .and_then(|key| line_of_key(text, "[sampler]", 0, key));
    // A key of another kind of sampler is not a typo: say whose it is.
    let owners: Vec<&str> = SAMPLER_KEYS
        .iter()
        .filter(|(_, keys)| key.as_deref().is_some_and(|k| keys.contains(&k)))
        .map(|(kind, _)| *kind)
        .collect();
    if let (Some(key), false) = (&key, owners.is_empty()) {
        let kind = sampler.get("kind").and_then(|k| k.as_str()).unwrap_or("?");
        return Some(format!(
            "`sampler` (line {}): `{key}` is a key of {} samplers, not of `kind = \"{kind}\"`: remove it, or change `kind`",
            at.map_or("?".to_string(), |l| l.to_string()),
            owners
                .iter()
                .map(|o| format!("`{o}`"))
                .collect::<Vec<_>>()
                .join(" and ")
        ));
    }
    Some(located("sampler", None, key.as_deref(), at, &message))
}

/// The keys of each kind of sampler (besides `kind`), as [`SamplerSection`] reads them.
const SAMPLER_KEYS: [(&str, &[&str]); 5] = [
    ("grid", &["fixed", "axis"]),
    ("path", &["from", "to", "points"]),
    ("random", &["low", "high", "count", "seed"]),
    ("sobol", &["low", "high", "count", "skip", "seed"]),
    ("list", &["file"]),
];

/// The name in serde's "unknown field `name`, expected …".
fn unknown_field(message: &str) -> Option<&str> {
    message.strip_prefix("unknown field `")?.split('`').next()
}

/// "`sampler.axis` 2, `steps` (line 14): invalid type: …".
fn located(
    section: &str,
    axis: Option<usize>,
    key: Option<&str>,
    line: Option<usize>,
    message: &str,
) -> String {
    let mut place = format!("`{section}`");
    if let Some(k) = axis {
        place += &format!(" {} (the {} `[[{section}]]`)", k + 1, ordinal(k + 1));
    }
    // An unknown key names itself in the message.
    if let Some(key) = key.filter(|key| !message.contains(&format!("`{key}`"))) {
        place += &format!(", `{key}`");
    }
    if let Some(line) = line {
        place += &format!(" (line {line})");
    }
    format!("{place}: {}", with_suggestion(message))
}

fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// The 1-based line of `key = …` in the `nth` (0-based) table headed `header`.
fn line_of_key(text: &str, header: &str, nth: usize, key: &str) -> Option<usize> {
    let mut count = 0;
    let mut inside = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.starts_with('[') {
            let this = line.split('#').next().unwrap_or_default().trim() == header;
            if this {
                count += 1;
            }
            inside = this && count == nth + 1;
        } else if inside
            && let Some((name, _)) = line.split_once('=')
            && name.trim().trim_matches('"') == key
        {
            return Some(i + 1);
        }
    }
    None
}

/// A study's name (its file's stem unless given), output folder (`output/<name>` unless
/// given) and formats (CSV unless given, each one of [`FORMATS`]): the same for map and
/// dynamics studies.
pub fn name_and_output(
    path: &Path,
    name: Option<String>,
    folder: Option<String>,
    formats: Option<Vec<String>>,
) -> Result<(String, PathBuf, Vec<String>), String> {
    let name = name.unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let folder = PathBuf::from(folder.unwrap_or_else(|| format!("output/{name}")));
    let formats = formats.unwrap_or_else(|| vec!["csv".to_string()]);
    if let Some(f) = formats.iter().find(|f| !FORMATS.contains(&f.as_str())) {
        return Err(format!(
            "`output.formats`: unknown format \"{f}\": use one of {FORMATS:?}"
        ));
    }
    Ok((name, folder, formats))
}

impl Study {
    /// Reads and validates `path`.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let file = path.display().to_string();
        let fail = |message: String| StudyError {
            file: file.clone(),
            message,
        };
        let text = std::fs::read_to_string(path)
            .map_err(|e| fail(format!("cannot read the study file ({e}): check the path")))?;
        // A dynamics study (src/dynamics/study.rs) is another kind of file: say which command
        // runs it rather than which of its keys a map study does not know.
        if let Ok(table) = text.parse::<toml::Table>()
            && let Some(kind) = table.get("kind").and_then(|k| k.as_str())
        {
            return Err(fail(if kind == "dynamics" {
                "`kind` = \"dynamics\": this is a dynamics study, run it with `hexamap dynamics <study.toml>`".to_string()
            } else {
                format!(
                    "`kind` = \"{kind}\": a map study has no `kind` (a dynamics study has `kind = \"dynamics\"`)"
                )
            }));
        }
        let parsed: StudyFile = toml::from_str(&text).map_err(|e| {
            fail(match sampler_error(&text) {
                Some(located) => located,
                None => with_suggestion(&e.to_string()),
            })
        })?;
        if parsed.version != 1 {
            return Err(fail(format!(
                "`version` = {} is not supported: this hexamap reads version 1",
                parsed.version
            )));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let (robot, mode) = parsed.robot.load(base).map_err(fail)?;
        let sampler =
            sampler(&parsed.sampler, base).map_err(|m| fail(format!("`sampler`: {m}")))?;
        let orientations = match &parsed.orientations {
            None => None,
            Some(section) => {
                let listed_angles = matches!(&sampler, Sampler::List(_))
                    && (0..sampler.len())
                        .any(|i| sampler.pose(i).rpy != crate::robot::Vec3::zeros());
                if !positions_only(&parsed.sampler) || listed_angles {
                    return Err(fail(
                        "`orientations`: the sampler must give positions only (no roll, pitch or yaw: grid axes over x, y, z and zero fixed angles; zero angles in path, random, sobol and list samplers), since every position is evaluated over the orientation set".to_string(),
                    ));
                }
                Some(orientation_set(section).map_err(|m| fail(format!("`orientations`: {m}")))?)
            }
        };
        let mut settings =
            settings(&parsed.metrics, &robot).map_err(|m| fail(format!("`metrics.{m}")))?;
        let mut dynamic_columns = Vec::new();
        if let Some(section) = &parsed.dynamics {
            let (dynamics, columns) = dynamics(section, &robot, parsed.orientations.is_some())
                .map_err(|m| fail(format!("`dynamics.{m}")))?;
            settings.dynamics = Some(dynamics);
            dynamic_columns = columns;
        }
        let (name, folder, formats) = name_and_output(
            path,
            parsed.name,
            parsed.output.folder,
            parsed.output.formats,
        )
        .map_err(&fail)?;
        let deflate_level = parsed
            .output
            .deflate_level
            .unwrap_or(crate::output::hdf5::DEFAULT_DEFLATE_LEVEL);
        if deflate_level > 9 {
            return Err(fail(format!(
                "`output.deflate_level` = {deflate_level}: use 0 (uncompressed) to 9"
            )));
        }
        let columns = match &parsed.output.columns {
            None => None,
            Some(list) => Some(
                selected_columns(list, orientations.is_some())
                    .map_err(|m| fail(format!("`output.columns`: {m}")))?,
            ),
        };
        let precision = match parsed.output.precision.as_deref() {
            None | Some("f64") => crate::output::Precision::F64,
            Some("f32") => crate::output::Precision::F32,
            Some(other) => {
                return Err(fail(format!(
                    "`output.precision` = \"{other}\": use \"f64\" (the default, exact) or \"f32\" (half the size, about 7 significant digits)"
                )));
            }
        };
        let csv_part_rows = match &parsed.output.csv {
            None => None,
            Some(section) => {
                if !formats.iter().any(|f| f == "csv") {
                    return Err(fail(format!(
                        "`output.csv`: the CSV options apply to `map.csv`, but `output.formats` = {formats:?} writes none: add \"csv\" to `output.formats` or remove [output.csv]"
                    )));
                }
                csv_part_rows(section).map_err(|m| fail(format!("`output.csv.{m}")))?
            }
        };
        let atlas = atlas_tolerances(parsed.atlas.unwrap_or_default())
            .map_err(|m| fail(format!("`atlas.{m}")))?;
        Ok(Study {
            atlas,
            dynamic_columns,
            deflate_level,
            columns,
            precision,
            csv_part_rows,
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

/// The robot of `spec` with the robot-file keys of `robot.set` written over its own (see
/// [`robot_file::source_table`]), validated as a robot file. Errors are whole messages.
pub fn overridden_robot(spec: &str, set: &toml::Table) -> Result<Robot, String> {
    let (mut table, origin) =
        robot_file::source_table(spec).map_err(|e| format!("`robot.use`: {e}"))?;
    if set.contains_key("chain") && table.contains_key("hexa") && !set.contains_key("hexa") {
        table = explicit_form(&table, &origin)?;
    }
    let reached = apply_overrides(&mut table, set)?;
    robot_file::from_table(&table, &origin).map_err(|e| {
        let message = match &e {
            robot_file::RobotError::Invalid { message, .. } => message.clone(),
            other => other.to_string(),
        };
        match e
            .field()
            .and_then(|f| reached.iter().find(|(_, field)| field == f))
        {
            Some((key, _)) => format!("`robot.set.{key}` (robot `{origin}`): {message}"),
            None => format!(
                "`robot.set`: robot `{origin}` with these overrides is not a valid robot: {message}"
            ),
        }
    })
}

/// The parametric robot file `table` in the explicit form, so that `chain` keys can edit
/// it; refused when that form would not give back exactly the same robot.
fn explicit_form(table: &toml::Table, origin: &str) -> Result<toml::Table, String> {
    let robot = robot_file::from_table(table, origin).map_err(|e| format!("`robot.use`: {e}"))?;
    let explicit: toml::Table =
        crate::output::robot_show::to_toml(&robot)
            .parse()
            .map_err(|e| {
                format!(
                    "`robot.set.chain`: cannot write robot `{origin}` in the explicit form: {e}"
                )
            })?;
    match robot_file::from_table(&explicit, origin) {
        // Debug shows every f64 in its shortest round-trip form: equal text, equal bits.
        Ok(back) if format!("{back:?}") == format!("{robot:?}") => Ok(explicit),
        _ => Err(format!(
            "`robot.set.chain`: robot `{origin}` is in the parametric form, and its explicit form (where `chain` keys apply) does not give back exactly the same robot: write it with `hexamap robot show {origin} --toml > robot.toml`, use that file, or set `hexa.KEY` instead"
        )),
    }
}

/// Writes the keys of `set` over the robot file `base`: top-level keys replace, tables
/// (`hexa`, `limits`, `stiffness`) are merged key by key, `chain.KEY` sets KEY in every
/// `[[chain]]` and `chain.N.KEY` in chain N (1 to 6) only, after the `chain.KEY`s.
/// `limits.theta_deg` and `stiffness.actuator_nm_per_rad` also remove the chains' own
/// actuator ranges or stiffness from `base`, so that they hold for every chain. Returns
/// each key of `set` with the robot-file field it reached (`chain.l_mm` reaches
/// `chain[1].l_mm` to `chain[6].l_mm`).
fn apply_overrides(
    base: &mut toml::Table,
    set: &toml::Table,
) -> Result<Vec<(String, String)>, String> {
    use toml::Value;
    let keys = |table: &str| robot_file::table_keys(table).unwrap_or_default();
    let mut reached = Vec::new();
    let parametric = base.contains_key("hexa");
    let form = if parametric {
        "the parametric form (a [hexa] table)"
    } else {
        "the explicit form (six [[chain]] tables)"
    };
    // Tables and top-level keys first, the chains last, so that chain keys win over
    // what `limits.theta_deg` and `stiffness.actuator_nm_per_rad` remove.
    for (key, value) in set.iter().filter(|(k, _)| k.as_str() != "chain") {
        if !keys("").contains(&key.as_str()) {
            return Err(unknown_set_key(key, None));
        }
        let Some(known) = robot_file::table_keys(key) else {
            base.insert(key.clone(), value.clone());
            reached.push((key.clone(), key.clone()));
            continue;
        };
        if key == "hexa" && !parametric {
            return Err(format!(
                "`robot.set.hexa`: the robot in `robot.use` is in {form}, which has no [hexa] table: set `chain.KEY` (every chain) or `chain.N.KEY` (chain N) instead"
            ));
        }
        let Value::Table(entries) = value else {
            return Err(format!(
                "`robot.set.{key}` must be a table of [{key}] keys, e.g. `{key}.{} = ...`",
                known[0]
            ));
        };
        if entries.is_empty() {
            // Nothing to set: no empty table that the robot file would not have.
            continue;
        }
        let target = base
            .entry(key.clone())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        let Value::Table(target) = target else {
            return Err(format!(
                "`robot.set.{key}`: the robot file in `robot.use` has a `{key}` that is not a table: fix the robot file"
            ));
        };
        for (k, v) in entries {
            if !known.contains(&k.as_str()) {
                return Err(unknown_set_key(k, Some(key)));
            }
            target.insert(k.clone(), v.clone());
            reached.push((format!("{key}.{k}"), format!("{key}.{k}")));
        }
        let chain_key = match key.as_str() {
            "limits" if entries.contains_key("theta_deg") => ["theta_min_deg", "theta_max_deg"],
            "stiffness" if entries.contains_key("actuator_nm_per_rad") => {
                ["stiffness_nm_per_rad", "stiffness_nm_per_rad"]
            }
            _ => continue,
        };
        if let Some(Value::Array(chains)) = base.get_mut("chain") {
            for chain in chains.iter_mut().filter_map(Value::as_table_mut) {
                for k in chain_key {
                    chain.remove(k);
                }
            }
        }
    }
    let Some(value) = set.get("chain") else {
        return Ok(reached);
    };
    let chain_keys = keys("chain");
    let Value::Table(entries) = value else {
        return Err(
            "`robot.set.chain` must be a table: `chain.KEY = ...` sets KEY in every chain, `chain.N.KEY = ...` in chain N (1 to 6)".to_string(),
        );
    };
    if parametric {
        return Err(
            "`robot.set` gives both `hexa` and `chain` keys: `hexa` keys edit the robot in the parametric form, `chain` keys in the explicit form (as `hexamap robot show --toml` writes it): set one or the other".to_string(),
        );
    }
    let Some(Value::Array(chains)) = base.get_mut("chain") else {
        return Err(
            "`robot.set.chain`: the robot file in `robot.use` has no [[chain]] tables to set: fix the robot file".to_string(),
        );
    };
    let numbered = |k: &str| {
        k.parse::<usize>()
            .ok()
            .filter(|n| (1..=crate::robot::CHAINS).contains(n) && k == n.to_string())
    };
    for (k, v) in entries.iter().filter(|(k, _)| numbered(k).is_none()) {
        if !chain_keys.contains(&k.as_str()) {
            return Err(unknown_set_key(k, Some("chain")));
        }
        for (j, chain) in chains.iter_mut().enumerate() {
            if let Some(chain) = chain.as_table_mut() {
                chain.insert(k.clone(), v.clone());
                reached.push((format!("chain.{k}"), format!("chain[{}].{k}", j + 1)));
            }
        }
    }
    for (k, v) in entries.iter() {
        let Some(n) = numbered(k) else { continue };
        let Value::Table(own) = v else {
            return Err(format!(
                "`robot.set.chain.{k}` must be a table of chain keys, e.g. `chain.{k}.l_mm = 300`"
            ));
        };
        let Some(chain) = chains.get_mut(n - 1).and_then(Value::as_table_mut) else {
            return Err(format!(
                "`robot.set.chain.{k}`: the robot file in `robot.use` has no chain {n}: fix the robot file"
            ));
        };
        for (kk, vv) in own {
            if !chain_keys.contains(&kk.as_str()) {
                return Err(unknown_set_key(kk, Some(&format!("chain.{k}"))));
            }
            chain.insert(kk.clone(), vv.clone());
            reached.push((format!("chain.{k}.{kk}"), format!("chain[{n}].{kk}")));
        }
    }
    Ok(reached)
}

/// "`robot.set.limits.thta_deg` is not a key of a robot file's [limits] table: did you
/// mean `theta_deg`? ..." `table` is where the key sat (`None`: directly in `robot.set`).
fn unknown_set_key(key: &str, table: Option<&str>) -> String {
    let tables = ["hexa", "chain", "limits", "stiffness"];
    let (path, place, known) = match table {
        None => (
            format!("robot.set.{key}"),
            "top level".to_string(),
            robot_file::table_keys("").unwrap_or_default(),
        ),
        Some(t) => {
            // `chain.3` takes the keys of `chain`.
            let kind = t.split('.').next().unwrap_or(t);
            let mut known = robot_file::table_keys(kind).unwrap_or_default();
            if t == "chain" {
                known.extend(["1", "2", "3", "4", "5", "6"]);
            }
            let place = if kind == "chain" {
                "[[chain]] tables".to_string()
            } else {
                format!("[{kind}] table")
            };
            (format!("robot.set.{t}.{key}"), place, known)
        }
    };
    let mut message = format!("unknown key `{path}`: not a key of a robot file's {place}");
    // A key of another table written in the wrong place.
    let homes: Vec<String> = tables
        .iter()
        .filter(|t| Some(**t) != table.map(|t| t.split('.').next().unwrap_or(t)))
        .filter(|t| robot_file::table_keys(t).unwrap_or_default().contains(&key))
        .map(|t| format!("`{t}.{key}`"))
        .collect();
    if !homes.is_empty() {
        message.push_str(&format!(
            ": it belongs in another table, write {}",
            homes.join(" or ")
        ));
    } else if table == Some("chain") && key.parse::<i64>().is_ok() {
        message.push_str(": the chains are numbered 1 to 6");
    } else if let Some(best) = closest(key, known.iter().copied()) {
        message.push_str(&format!(": did you mean `{best}`?"));
    } else {
        message.push_str(": remove it or fix its name");
    }
    message.push_str(&format!(" (allowed there: {})", known.join(", ")));
    message
}

/// The closest of `candidates` to `word`, when close enough to suggest.
fn closest<'c>(word: &str, candidates: impl Iterator<Item = &'c str>) -> Option<&'c str> {
    candidates
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// The metric columns of `list` in the canonical order, checked: every name a column of
/// the map (per pose, or reduced when `reduced`), none always written, none twice.
fn selected_columns(list: &[String], reduced: bool) -> Result<Vec<String>, String> {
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
            return Err(format!(
                "\"{name}\" is always written ({} lead every row): list metric columns only, and remove \"{name}\"",
                always.join(", ")
            ));
        }
        if crate::metrics::dynamic::dynamic_columns().contains(name)
            || crate::metrics::dynamic::reduced_dynamic_columns().contains(name)
        {
            return Err(format!(
                "\"{name}\" is a dynamic column: request it in a [dynamics] table (`metrics = [{}]`) and remove it here",
                crate::metrics::dynamic::DynamicMetric::ALL
                    .iter()
                    .map(|m| format!("\"{}\"", m.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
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
            return Err(message);
        }
        if !seen.insert(name.as_str()) {
            return Err(format!("\"{name}\" is listed twice: list each column once"));
        }
    }
    Ok(canonical
        .into_iter()
        .filter(|c| seen.contains(c.as_str()))
        .collect())
}

/// The `[dynamics]` settings and the columns they write (canonical order, reduced ones
/// when `reduced`). Errors start with the key's name.
fn dynamics(
    section: &DynamicsSection,
    robot: &Robot,
    reduced: bool,
) -> Result<(crate::metrics::dynamic::DynamicSettings, Vec<String>), String> {
    use crate::metrics::dynamic::DynamicMetric;
    let names: Vec<&str> = DynamicMetric::ALL.iter().map(|m| m.name()).collect();
    let known = names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ");
    if section.metrics.is_empty() {
        return Err(format!(
            "metrics` is empty: list at least one of {known}, or remove [dynamics]"
        ));
    }
    let mut chosen = Vec::new();
    for name in &section.metrics {
        let Some(metric) = DynamicMetric::from_name(name) else {
            let hint = match closest(name, names.iter().copied()) {
                Some(best) => format!("did you mean \"{best}\"?"),
                None => format!("use one of {known}"),
            };
            return Err(format!(
                "metrics`: unknown dynamic metric \"{name}\" ({hint})"
            ));
        };
        if chosen.contains(&metric) {
            return Err(format!(
                "metrics`: \"{name}\" is listed twice: list each metric once"
            ));
        }
        if reduced && metric.reduced_column().is_none() {
            return Err(format!(
                "metrics`: \"{name}\" (one column per actuator) has no reduced form: with [orientations] use \"tau_hold_max\" (its max over the orientations) or remove [orientations]"
            ));
        }
        chosen.push(metric);
    }
    if robot.mass.is_none() {
        return Err(format!(
            "metrics`: robot `{}` has no mass model, which the dynamic metrics need: add a [mass] table to its robot file (see README, Inverse dynamics), use a robot with one (the `paper` preset has assumed masses), or remove [dynamics]",
            robot.name
        ));
    }
    let accel = chosen.contains(&DynamicMetric::TauAccelMax);
    let magnitude = |key: &str, unit: &str, value: Option<f64>| match value {
        Some(v) if !(v >= 0.0 && v.is_finite()) => Err(format!(
            "{key}` = {v}: must be a finite number of {unit}, at least 0"
        )),
        Some(v) if !accel => Err(format!(
            "{key}` = {v} is used only by \"tau_accel_max\": add it to `metrics` or remove `{key}`"
        )),
        other => Ok(other),
    };
    let linear = magnitude("accel_mps2", "m/s²", section.accel_mps2)?;
    let angular = magnitude(
        "angular_accel_degps2",
        "deg/s²",
        section.angular_accel_degps2,
    )?;
    let settings = crate::metrics::dynamic::DynamicSettings {
        accel: match (accel, linear) {
            (true, None) => {
                return Err(
                    "accel_mps2` is missing: \"tau_accel_max\" needs the magnitude of the platform's acceleration, e.g. `accel_mps2 = 10.0` (m/s²)".to_string(),
                );
            }
            (_, value) => value.unwrap_or(0.0),
        },
        angular_accel: deg(angular.unwrap_or(0.0)),
    };
    let columns = DynamicMetric::ALL
        .into_iter()
        .filter(|m| chosen.contains(m))
        .flat_map(|m| {
            if reduced {
                m.reduced_column().into_iter().collect()
            } else {
                m.columns()
            }
        })
        .collect();
    Ok((settings, columns))
}

/// Rows per part of a split `map.csv`, or `None` for one file. Errors start with the
/// key's name.
fn csv_part_rows(section: &CsvSection) -> Result<Option<u64>, String> {
    match (section.split, section.part_rows) {
        (Some(true), None) => Ok(Some(MAX_CSV_PART_ROWS)),
        (Some(true), Some(n)) if (1..=MAX_CSV_PART_ROWS as i64).contains(&n) => Ok(Some(n as u64)),
        (Some(true), Some(n)) => Err(format!(
            "part_rows` = {n}: give 1 to {MAX_CSV_PART_ROWS} data rows a part (a spreadsheet shows 1,048,576 rows, the header included)"
        )),
        (_, Some(n)) => Err(format!(
            "part_rows` = {n} needs `split = true` in [output.csv]: add it, or remove `part_rows` for one map.csv"
        )),
        (_, None) => Ok(None),
    }
}

/// The `[atlas]` tolerances, defaults where absent. Errors start with the key's name.
fn atlas_tolerances(section: AtlasSection) -> Result<Tolerances, String> {
    let defaults = Tolerances::default();
    let positive = |name: &str, unit: &str, value: Option<f64>, default: f64| match value {
        None => Ok(default),
        Some(v) if v > 0.0 && v.is_finite() => Ok(v),
        Some(v) => Err(format!(
            "{name}` = {v}: must be a positive number of {unit} (default {default})"
        )),
    };
    Ok(Tolerances {
        mm: positive("tolerance_mm", "mm", section.tolerance_mm, defaults.mm)?,
        deg: positive(
            "tolerance_deg",
            "degrees",
            section.tolerance_deg,
            defaults.deg,
        )?,
    })
}

fn to_si(values: [f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| if k < 3 { mm(values[k]) } else { deg(values[k]) })
}

fn coordinate_to_si(coordinate: usize, value: f64) -> f64 {
    if coordinate < 3 {
        mm(value)
    } else {
        deg(value)
    }
}

fn sampler(section: &SamplerSection, base: &Path) -> Result<Sampler, String> {
    match section {
        SamplerSection::Grid { fixed, axis } => {
            let mut ranges = Vec::new();
            for a in axis {
                let coordinate = COORDINATES
                    .iter()
                    .position(|c| *c == a.coordinate)
                    .ok_or_else(|| {
                        format!(
                            "axis coordinate \"{}\": use one of {COORDINATES:?}",
                            a.coordinate
                        )
                    })?;
                let spacing = match (a.steps, a.step) {
                    (Some(n), None) => Spacing::Steps(n),
                    (None, Some(s)) => Spacing::Step(coordinate_to_si(coordinate, s)),
                    _ => {
                        return Err(format!(
                            "axis `{}`: give exactly one of `steps` or `step`",
                            a.coordinate
                        ));
                    }
                };
                ranges.push(AxisRange::new(
                    coordinate,
                    coordinate_to_si(coordinate, a.from),
                    coordinate_to_si(coordinate, a.to),
                    spacing,
                ));
            }
            Grid::new(&ranges, to_si(*fixed))
                .map(Sampler::Grid)
                .map_err(|e| e.to_string())
        }
        SamplerSection::Path { from, to, points } => crate::sampling::Path::new(
            crate::kinematics::Pose::from_mm_deg(*from),
            crate::kinematics::Pose::from_mm_deg(*to),
            *points,
        )
        .map(Sampler::Path)
        .map_err(|e| e.to_string()),
        SamplerSection::Random {
            low,
            high,
            count,
            seed,
        } => RandomBox::new(to_si(*low), to_si(*high), *count, *seed)
            .map(Sampler::Random)
            .map_err(|e| e.to_string()),
        SamplerSection::Sobol {
            low,
            high,
            count,
            skip,
            seed,
        } => SobolBox::new(to_si(*low), to_si(*high), *count, *skip, *seed)
            .map(Sampler::Sobol)
            .map_err(|e| e.to_string()),
        SamplerSection::List { file } => PoseList::from_csv(&base.join(file))
            .map(Sampler::List)
            .map_err(|e| e.to_string()),
    }
}

fn orientation_set(section: &OrientationsSection) -> Result<OrientationSet, String> {
    let axis = |a: Option<[f64; 3]>| {
        a.map_or((0.0, 0.0, 1), |[from, to, steps]| {
            (deg(from), deg(to), steps as i64)
        })
    };
    match (
        &section.list,
        section.roll.or(section.pitch).or(section.yaw),
    ) {
        (Some(_), Some(_)) => {
            Err("give either `list` or `roll`/`pitch`/`yaw` grids, not both".into())
        }
        (Some(list), None) => OrientationSet::from_list(list.iter().map(|o| o.map(deg)).collect())
            .map_err(|e| e.to_string()),
        (None, _) => {
            for (name, a) in [
                ("roll", section.roll),
                ("pitch", section.pitch),
                ("yaw", section.yaw),
            ] {
                if let Some([_, _, steps]) = a
                    && (steps.fract() != 0.0 || steps < 1.0)
                {
                    return Err(format!(
                        "`{name}` = [from, to, steps]: steps must be a whole number, at least 1, got {steps}"
                    ));
                }
            }
            OrientationSet::grid(axis(section.roll), axis(section.pitch), axis(section.yaw))
                .map_err(|e| e.to_string())
        }
    }
}

/// True when no pose of the sampler has a non-zero orientation.
fn positions_only(section: &SamplerSection) -> bool {
    let zero_angles = |p: &[f64; 6]| p[3..].iter().all(|a| *a == 0.0);
    match section {
        SamplerSection::Grid { fixed, axis } => {
            zero_angles(fixed)
                && axis
                    .iter()
                    .all(|a| ["x", "y", "z"].contains(&a.coordinate.as_str()))
        }
        SamplerSection::Path { from, to, .. } => zero_angles(from) && zero_angles(to),
        SamplerSection::Random { low, high, .. } | SamplerSection::Sobol { low, high, .. } => {
            zero_angles(low) && zero_angles(high)
        }
        // Checked pose by pose once the list is read.
        SamplerSection::List { .. } => true,
    }
}

fn settings(section: &MetricsSection, robot: &Robot) -> Result<MetricSettings, String> {
    let mut settings = MetricSettings::for_robot(robot);
    match &section.length {
        None => {}
        Some(LengthSetting::Named(name)) if name == "arm" => {}
        Some(LengthSetting::Named(name)) => {
            return Err(format!(
                "length` = \"{name}\": use \"arm\" or a length in mm"
            ));
        }
        Some(LengthSetting::Millimetres(value)) if *value > 0.0 && value.is_finite() => {
            settings.length = mm(*value)
        }
        Some(LengthSetting::Millimetres(value)) => {
            return Err(format!(
                "length` = {value}: must be a positive length in mm"
            ));
        }
    }
    if let Some([low, high]) = section.band {
        if !(low > 0.0 && low < high && high.is_finite()) {
            return Err(format!("band` = [{low}, {high}]: needs 0 < low < high"));
        }
        settings.band = Band { low, high };
    }
    let defaults = Thresholds::default();
    let positive = |name: &str, value: Option<f64>, default: f64| match value {
        None => Ok(default),
        Some(v) if v > 0.0 && v.is_finite() => Ok(v),
        Some(v) => Err(format!("{name}` = {v}: must be a positive number")),
    };
    settings.thresholds = Thresholds {
        ti: positive("ti_threshold", section.ti_threshold, defaults.ti)?,
        det_jx_n: positive("det_threshold", section.det_threshold, defaults.det_jx_n)?,
        cond: positive("cond_threshold", section.cond_threshold, defaults.cond)?,
    };
    Ok(settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serde_messages_get_the_closest_name() {
        let message = "unknown field `formts`, expected one of `folder`, `formats`, `csv`\n";
        assert!(with_suggestion(message).ends_with("(did you mean `formats`?)"));
        let message = "unknown variant `gird`, expected one of `grid`, `path`";
        assert!(with_suggestion(message).ends_with("(did you mean `grid`?)"));
        let message = "unknown field `zzzzzzzz`, expected `split` or `part_rows`";
        assert_eq!(with_suggestion(message), message);
    }
}
