//! Robot files (TOML): parametric and explicit forms, validated with errors that name
//! the file, the field and the fix.
//!
//! Lengths are in mm and angles in degrees in the file; the [`Robot`] it gives is SI
//! (see [`crate::units`]). Every table is walked key by key, so a misspelt key is an
//! error that suggests the closest known one.
//!
//! # Top level (both forms)
//! - `version = 1` (optional): the file format version.
//! - `name = "..."` (optional, default: the file stem): the name used in reports.
//! - `mode = "elbow-out" | "elbow-in"` (optional, default `elbow-out`): the working mode.
//! - exactly one of the two geometry forms below.
//! - `[limits]` (optional):
//!   - `theta_deg = [min, max]`: actuator range of every chain, degrees, within
//!     [−180, 180] (the inverse kinematics gives θ in (−180°, 180°]), min < max;
//!   - `cone_pa_deg`, `cone_pi_deg`: largest angle between the rod and the mounting axis
//!     of its joint at Pa / at Pi, degrees, in (0, 180);
//!   - `rod_diameter_mm`: rods interfere when their axes come closer than this (> 0);
//!   - `home_mm_deg = [x, y, z, roll, pitch, yaw]`: the home pose, where every mounting
//!     axis the file does not give is centred on its rod (kinematics::limits::
//!     centred_mounting_axes). Default: x = y = 0, zero orientation and the
//!     best-conditioned z of the longest stretch of the central axis that the robot
//!     reaches in its mode within its actuator ranges, see [`crate::metrics::home::home_pose`]. The home pose is used, and must be reachable, only when the
//!     file gives `home_mm_deg` or sets a cone; otherwise the mounting axes the file does
//!     not give keep the defaults of [`Limits::none`] (they matter only for the cones).
//! - `[stiffness]` (optional): `actuator_nm_per_rad` = one number for every chain or an
//!   array of six (N·m/rad, > 0). Default [`DEFAULT_ACTUATOR_STIFFNESS`].
//! - `[mass]` (optional): the mass model for inverse dynamics (hexa-model §7), see
//!   [`crate::robot::mass`]. Masses in kg, lengths in mm, inertias in kg·m²:
//!   - `arm_kg`, `c_ml_mm` (centre of mass from Ps along the arm), `arm_inertia_kg_m2`
//!     (about the centre of mass, axis parallel to e), required; `rotor_inertia_kg_m2`
//!     (motor rotor, default 0) and `gear_ratio` (motor turns per arm turn, default 1);
//!   - `rod_kg`, `c_mh_mm` (centre of mass from Pa along the rod), `rod_inertia_kg_m2`
//!     (transverse, about the centre of mass), required;
//!   - each of the above one number for every chain or an array of six;
//!   - `platform_kg`, `gp_mm` (Gp, platform frame, from Pc) and `platform_inertia_kg_m2`
//!     (about Gp, platform axes: `[Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`,
//!     tensor entries, Ixy = −∫xy dm), required;
//!   - `payload_kg`, `payload_com_mm`, `payload_inertia_kg_m2` (optional, all three or none);
//!   - `gravity_m_s2` (world frame, z up; default [0, 0, −9.81]);
//!   - `wrench_n_nm = [fx, fy, fz, mx, my, mz]`: external wrench on the platform at Pc,
//!     world axes (default zero);
//!   - `assumption = "..."` (optional): says the values are assumed, shown in reports.
//!
//! # Parametric form (hexa-model §2)
//! ```toml
//! [hexa]
//! rb_mm = 250        # R_b: base centre to the middle of a base pair
//! db_mm = 200        # d_b: distance between the two actuated joints of a pair
//! rp_mm = 28.86751345948129  # R_p: platform centre to the middle of a platform pair
//! dp_mm = 100        # d_p: distance between the two platform joints of a pair
//! l_mm = 300         # arm length
//! h_mm = 500         # rod length
//! tool_mm = 100      # height of the platform plane above the tool point Pc (any sign)
//! pairing = "direct" # or "crossed"
//! ```
//! Every key is required; the six lengths must be positive.
//!
//! # Explicit form
//! Exactly six `[[chain]]` tables, numbered 1..6 in file order (`chain[1]` .. `chain[6]`
//! in messages), each with
//! - `ps_mm = [x, y, z]`: centre of the actuated joint Ps, world frame;
//! - `e = [x, y, z]`: unit actuator axis, world frame (a norm within 1e-6 of 1 is
//!   accepted and normalised);
//! - `r = [x, y, z]`: unit arm direction at θ = 0, perpendicular to `e` (|e·r| ≤ 1e-6);
//!   `e × r` is the direction the arm turns to for positive θ;
//! - `bp_mm = [x, y, z]`: platform joint in the platform frame, relative to Pc;
//! - `l_mm`, `h_mm`: arm and rod lengths (> 0);
//! - optional `theta_min_deg`, `theta_max_deg` (override `limits.theta_deg`; after the
//!   override a chain has both or neither);
//! - optional `pa_axis` (arm frame: components along a(θ), e, e × a(θ)) and `pi_axis`
//!   (platform frame), unit vectors: the mounting axes of the joints at Pa and Pi;
//! - optional `stiffness_nm_per_rad` (overrides `[stiffness]`).

use crate::input::suggest::closest;
use crate::kinematics::inverse::{IkSolution, Unreachable, solve_chains};
use crate::kinematics::limits::centred_mounting_axes;
use crate::kinematics::pose::Pose;
use crate::robot::mass::{ArmMass, MassModel, RigidMass, RodMass};
use crate::robot::parametric::{Pairing, ParametricHexa};
use crate::robot::presets::{DEFAULT_ACTUATOR_STIFFNESS, PRESET_NAMES, preset};
use crate::robot::{CHAINS, Chain, Limits, Robot, Vec3, WorkingMode};
use crate::units::{deg, mm};
use nalgebra::{Matrix3, Vector6};
use std::path::Path;
use toml::{Table, Value};

/// A robot file or preset that cannot be used. Every message names the file (or the
/// spec), the field and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// `spec` is neither a preset name nor the path of a file.
    #[error(
        "no preset named `{spec}` and no robot file at `{spec}`: use one of the presets {} or the path of a robot file",
        quoted_list(.presets)
    )]
    NotFound { spec: String, presets: Vec<String> },
    /// The file exists but cannot be read.
    #[error("{origin}: cannot read the robot file: {reason}")]
    Unreadable { origin: String, reason: String },
    /// The file is not valid TOML; `position` is (line, column), both from 1.
    #[error("{origin}: not valid TOML{}: {message}", at_position(.position))]
    Syntax {
        origin: String,
        position: Option<(usize, usize)>,
        message: String,
    },
    /// A field is missing, unknown, of the wrong type or out of range. `field` is its
    /// dotted path (`hexa.l_mm`, `chain[3].e`); `message` names it and says the fix.
    #[error("{origin}: {message}")]
    Invalid {
        origin: String,
        field: String,
        message: String,
    },
}

impl RobotError {
    /// The dotted path of the offending field, when there is one.
    pub fn field(&self) -> Option<&str> {
        match self {
            RobotError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
}

fn quoted_list(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn at_position(position: &Option<(usize, usize)>) -> String {
    match position {
        Some((line, column)) => format!(" at line {line}, column {column}"),
        None => String::new(),
    }
}

/// A preset name or the path of a robot file: the preset if there is one by that
/// name, else the file.
pub fn load(spec: &str) -> Result<Robot, RobotError> {
    if let Some(robot) = preset(spec) {
        return Ok(robot);
    }
    let path = Path::new(spec);
    if path.is_file() {
        return load_file(path);
    }
    Err(RobotError::NotFound {
        spec: spec.to_string(),
        presets: PRESET_NAMES.iter().map(|n| n.to_string()).collect(),
    })
}

/// Reads and validates the robot file at `path`.
pub fn load_file(path: &Path) -> Result<Robot, RobotError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| RobotError::Unreadable {
        origin: origin.clone(),
        reason: e.to_string(),
    })?;
    parse_str(&text, &origin)
}

/// Validates the text of a robot file. `origin` names it in messages (a path), and its
/// file stem is the default `name`.
pub fn parse_str(text: &str, origin: &str) -> Result<Robot, RobotError> {
    from_table(&parse_table(text, origin)?, origin)
}

/// Validates a robot file already parsed as TOML (see [`parse_str`]).
pub fn from_table(table: &Table, origin: &str) -> Result<Robot, RobotError> {
    Reader { origin }.robot(table)
}

/// The robot file behind a preset name or a file path, as a TOML table in its own form,
/// and the origin to load it with: a file as written; the `paper` preset in the
/// parametric form ([`crate::output::robot_show::parametric_toml`], with its `[mass]` table), every other preset as
/// [`crate::output::robot_show::to_toml`] writes it. [`from_table`] gives back exactly the robot of
/// [`load`] (tested bit for bit), so a caller can edit the table first.
pub fn source_table(spec: &str) -> Result<(Table, String), RobotError> {
    let (text, origin) = if let Some(robot) = preset(spec) {
        let text = match spec {
            "paper" => {
                let mut text = crate::output::robot_show::parametric_toml(
                    &robot.name,
                    robot.mode,
                    &crate::robot::presets::paper_geometry(),
                );
                if let Some(mass) = &robot.mass {
                    text.push_str(&crate::output::robot_show::mass_toml(mass));
                }
                text
            }
            _ => crate::output::robot_show::to_toml(&robot),
        };
        (text, spec.to_string())
    } else if Path::new(spec).is_file() {
        let text = std::fs::read_to_string(spec).map_err(|e| RobotError::Unreadable {
            origin: spec.to_string(),
            reason: e.to_string(),
        })?;
        (text, spec.to_string())
    } else {
        return Err(RobotError::NotFound {
            spec: spec.to_string(),
            presets: PRESET_NAMES.iter().map(|n| n.to_string()).collect(),
        });
    };
    Ok((parse_table(&text, &origin)?, origin))
}

/// The keys a table of a robot file accepts: `""` for the top level, then `hexa`,
/// `chain` (each `[[chain]]`), `limits`, `stiffness` and `mass`; `None` for any other name.
pub fn table_keys(table: &str) -> Option<Vec<&'static str>> {
    let keys = match table {
        "" => TOP_KEYS,
        "hexa" => HEXA_KEYS,
        "chain" => CHAIN_KEYS,
        "limits" => LIMITS_KEYS,
        "stiffness" => STIFFNESS_KEYS,
        "mass" => MASS_KEYS,
        _ => return None,
    };
    Some(keys.iter().map(|k| k.name).collect())
}

/// The text of a robot file parsed as TOML; a syntax error names the line and column.
fn parse_table(text: &str, origin: &str) -> Result<Table, RobotError> {
    text.parse().map_err(|e: toml::de::Error| {
        let position = e.span().map(|span| line_column(text, span.start));
        let mut message = e.message().trim().to_string();
        if let Some(line) = position.and_then(|(line, _)| text.lines().nth(line - 1)) {
            let line: String = line.trim().chars().take(60).collect();
            message.push_str(&format!(" (in `{line}`)"));
        }
        RobotError::Syntax {
            origin: origin.to_string(),
            position,
            message,
        }
    })
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// A key a table accepts, with what it means (for messages).
struct Key {
    name: &'static str,
    what: &'static str,
}

const fn key(name: &'static str, what: &'static str) -> Key {
    Key { name, what }
}

const TOP_KEYS: &[Key] = &[
    key("version", "the file format version, 1"),
    key("name", "the robot's name in reports"),
    key("mode", "the working mode, \"elbow-out\" or \"elbow-in\""),
    key("hexa", "the parametric form, a [hexa] table"),
    key("chain", "the explicit form, six [[chain]] tables"),
    key("limits", "the designer's limits, a [limits] table"),
    key("stiffness", "the actuators' stiffness, a [stiffness] table"),
    key(
        "mass",
        "the mass model for inverse dynamics, a [mass] table",
    ),
];

const HEXA_KEYS: &[Key] = &[
    key(
        "rb_mm",
        "R_b, from the base centre to the middle of a base pair, mm",
    ),
    key(
        "db_mm",
        "d_b, the distance between the two actuated joints of a pair, mm",
    ),
    key(
        "rp_mm",
        "R_p, from the platform centre to the middle of a platform pair, mm",
    ),
    key(
        "dp_mm",
        "d_p, the distance between the two platform joints of a pair, mm",
    ),
    key("l_mm", "the arm length l, mm"),
    key("h_mm", "the rod length h, mm"),
    key(
        "tool_mm",
        "the height of the platform plane above the tool point Pc, mm",
    ),
    key("pairing", "\"direct\" or \"crossed\""),
];

const CHAIN_KEYS: &[Key] = &[
    key(
        "ps_mm",
        "the centre Ps of the actuated joint, world frame, [x, y, z] in mm",
    ),
    key(
        "e",
        "the unit axis of the actuated joint, world frame, [x, y, z]",
    ),
    key(
        "r",
        "the unit arm direction at theta = 0, perpendicular to e, [x, y, z]",
    ),
    key(
        "bp_mm",
        "the platform joint in the platform frame, from the tool point Pc, [x, y, z] in mm",
    ),
    key("l_mm", "the arm length l, mm"),
    key("h_mm", "the rod length h, mm"),
    key("theta_min_deg", "the lowest actuator angle, degrees"),
    key("theta_max_deg", "the highest actuator angle, degrees"),
    key(
        "pa_axis",
        "the unit mounting axis of the joint at Pa, arm frame (along a, e, e x a)",
    ),
    key(
        "pi_axis",
        "the unit mounting axis of the joint at Pi, platform frame",
    ),
    key(
        "stiffness_nm_per_rad",
        "the actuator stiffness about e, N·m/rad",
    ),
];

const LIMITS_KEYS: &[Key] = &[
    key(
        "theta_deg",
        "the actuator range [min, max] of every chain, degrees",
    ),
    key(
        "cone_pa_deg",
        "the largest rod angle from the mounting axis of the joint at Pa, degrees",
    ),
    key(
        "cone_pi_deg",
        "the largest rod angle from the mounting axis of the joint at Pi, degrees",
    ),
    key(
        "rod_diameter_mm",
        "the rod diameter for the interference check, mm",
    ),
    key(
        "home_mm_deg",
        "the home pose [x, y, z, roll, pitch, yaw] in mm and degrees",
    ),
];

const STIFFNESS_KEYS: &[Key] = &[key(
    "actuator_nm_per_rad",
    "the actuator stiffness, N·m/rad: one number or an array of 6",
)];

const MASS_KEYS: &[Key] = &[
    key("arm_kg", "the arm's mass, kg: one number or an array of 6"),
    key(
        "c_ml_mm",
        "c_ml, the arm's centre of mass from Ps along the arm, mm: one number or an array of 6",
    ),
    key(
        "arm_inertia_kg_m2",
        "the arm's inertia about its centre of mass, axis parallel to e, kg·m²: one number or an array of 6",
    ),
    key(
        "rotor_inertia_kg_m2",
        "the motor rotor's inertia about its shaft, kg·m²: one number or an array of 6",
    ),
    key(
        "gear_ratio",
        "motor turns per arm turn: one number or an array of 6",
    ),
    key("rod_kg", "the rod's mass, kg: one number or an array of 6"),
    key(
        "c_mh_mm",
        "c_mh, the rod's centre of mass from Pa along the rod, mm: one number or an array of 6",
    ),
    key(
        "rod_inertia_kg_m2",
        "the rod's transverse inertia about its centre of mass, kg·m²: one number or an array of 6",
    ),
    key("platform_kg", "the platform's mass, kg"),
    key(
        "gp_mm",
        "Gp, the platform's centre of mass in the platform frame, from Pc, [x, y, z] in mm",
    ),
    key(
        "platform_inertia_kg_m2",
        "the platform's inertia about Gp, platform axes, [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg·m²",
    ),
    key("payload_kg", "the payload's mass, kg"),
    key(
        "payload_com_mm",
        "the payload's centre of mass in the platform frame, from Pc, [x, y, z] in mm",
    ),
    key(
        "payload_inertia_kg_m2",
        "the payload's inertia about its centre of mass, platform axes, [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg·m²",
    ),
    key(
        "gravity_m_s2",
        "the gravity acceleration, world frame (z up), [x, y, z] in m/s²",
    ),
    key(
        "wrench_n_nm",
        "the external wrench on the platform at Pc, world axes, [fx, fy, fz, mx, my, mz] in N and N·m",
    ),
    key(
        "assumption",
        "what the values assume, when they are not a design's data",
    ),
];

/// Half-width of the band around 1 (norm) and 0 (dot product) accepted as "unit" and
/// "perpendicular"; inside it the vectors are normalised / orthogonalised.
const UNIT_TOLERANCE: f64 = 1e-6;

/// Deviations below this are rounding: the vector is kept exactly as written, so that
/// a file written by `to_toml` loads back to the same bits.
const ROUNDING: f64 = 1e-14;

fn type_name(value: &Value) -> &'static str {
    match value {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// "a string \"300\"": the type and, shortened, the value.
fn found(value: &Value) -> String {
    let shown = match value {
        Value::Table(_) => return "a table".to_string(),
        other => other.to_string(),
    };
    let shown = if shown.chars().count() > 40 {
        format!("{}…", shown.chars().take(40).collect::<String>())
    } else {
        shown
    };
    format!("{} {shown}", type_name(value))
}

/// A vector in messages: [1, 0.5, 0].
fn show_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

/// One table of the file and where it sits.
struct Section<'t> {
    table: &'t Table,
    /// Dotted prefix of its keys: `hexa.`, `chain[3].`, or empty at the top level.
    prefix: String,
    /// How a designer finds it in the file: `[hexa]`, `[[chain]] number 3`.
    place: String,
    keys: &'static [Key],
}

impl<'t> Section<'t> {
    fn field(&self, key: &str) -> String {
        format!("{}{key}", self.prefix)
    }

    fn what(&self, key: &str) -> &'static str {
        self.keys
            .iter()
            .find(|k| k.name == key)
            .map_or("", |k| k.what)
    }

    fn get(&self, key: &str) -> Option<&'t Value> {
        self.table.get(key)
    }

    fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }
}

/// Walks a parsed file, turning every problem into a [`RobotError::Invalid`].
struct Reader<'a> {
    origin: &'a str,
}

/// An actuator range and the fields it came from (for messages).
#[derive(Clone, Copy)]
struct Bound {
    value: f64,
    field: &'static str,
    chain_level: bool,
}

/// Which values a mass property accepts.
#[derive(Clone, Copy, PartialEq)]
enum Sign {
    Any,
    NonNegative,
    Positive,
}

/// What a chain of the explicit form adds to the geometry.
#[derive(Default, Clone, Copy)]
struct ChainExtras {
    theta_min: Option<f64>,
    theta_max: Option<f64>,
    pa_axis: Option<Vec3>,
    pi_axis: Option<Vec3>,
    stiffness: Option<f64>,
}

impl Reader<'_> {
    fn invalid(&self, field: &str, message: String) -> RobotError {
        RobotError::Invalid {
            origin: self.origin.to_string(),
            field: field.to_string(),
            message,
        }
    }

    /// Rejects keys the section does not know, suggesting the closest known one.
    fn check_keys(&self, section: &Section) -> Result<(), RobotError> {
        for name in section.table.keys() {
            if section.keys.iter().any(|k| k.name == name) {
                continue;
            }
            let field = section.field(name);
            let known: Vec<&str> = section.keys.iter().map(|k| k.name).collect();
            let hint = match closest(name, known.iter().copied()) {
                Some(best) => format!("did you mean `{best}`?"),
                None => "remove it or fix its name.".to_string(),
            };
            return Err(self.invalid(
                &field,
                format!(
                    "unknown field `{field}`: {hint} ({} takes: {})",
                    section.place,
                    known.join(", ")
                ),
            ));
        }
        Ok(())
    }

    fn missing(&self, section: &Section, key: &str) -> RobotError {
        let field = section.field(key);
        self.invalid(
            &field,
            format!(
                "missing field `{field}` ({}): add `{key} = ...` to {}",
                section.what(key),
                section.place
            ),
        )
    }

    fn wrong_type(&self, field: &str, expected: &str, what: &str, value: &Value) -> RobotError {
        let mut message = format!(
            "`{field}` must be {expected} ({what}), found {}",
            found(value)
        );
        if let Value::String(s) = value
            && s.trim().parse::<f64>().is_ok()
            && expected.contains("number")
        {
            message.push_str(": write the number without quotes");
        }
        self.invalid(field, message)
    }

    fn value_number(&self, field: &str, what: &str, value: &Value) -> Result<f64, RobotError> {
        let x = match value {
            Value::Integer(i) => *i as f64,
            Value::Float(f) => *f,
            other => return Err(self.wrong_type(field, "a number", what, other)),
        };
        if !x.is_finite() {
            return Err(self.invalid(
                field,
                format!("`{field}` must be a finite number ({what}), found {x}"),
            ));
        }
        Ok(x)
    }

    /// One element of an array: `label` says which ("y component", "value for chain 2").
    fn element_number(
        &self,
        field: &str,
        what: &str,
        label: &str,
        value: &Value,
    ) -> Result<f64, RobotError> {
        match value {
            Value::Integer(i) => Ok(*i as f64),
            Value::Float(x) if x.is_finite() => Ok(*x),
            Value::Float(x) => Err(self.invalid(
                field,
                format!("`{field}`: the {label} must be a finite number ({what}), found {x}"),
            )),
            other => {
                let mut message = format!(
                    "`{field}` must hold numbers ({what}), but the {label} is {}",
                    found(other)
                );
                if let Value::String(text) = other
                    && text.trim().parse::<f64>().is_ok()
                {
                    message.push_str(": write the number without quotes");
                }
                Err(self.invalid(field, message))
            }
        }
    }

    fn number(&self, section: &Section, key: &str) -> Result<Option<f64>, RobotError> {
        section
            .get(key)
            .map(|v| self.value_number(&section.field(key), section.what(key), v))
            .transpose()
    }

    fn required<T>(&self, section: &Section, key: &str, value: Option<T>) -> Result<T, RobotError> {
        value.ok_or_else(|| self.missing(section, key))
    }

    /// A length or other quantity that must be > 0.
    fn positive(&self, section: &Section, key: &str) -> Result<Option<f64>, RobotError> {
        let Some(x) = self.number(section, key)? else {
            return Ok(None);
        };
        if x <= 0.0 {
            let field = section.field(key);
            let kind = if x == 0.0 { "zero" } else { "negative" };
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must be positive ({}), found {x} ({kind}): give a value greater than 0",
                    section.what(key)
                ),
            ));
        }
        Ok(Some(x))
    }

    fn numbers<const N: usize>(
        &self,
        section: &Section,
        key: &str,
    ) -> Result<Option<[f64; N]>, RobotError> {
        let Some(value) = section.get(key) else {
            return Ok(None);
        };
        let field = section.field(key);
        let what = section.what(key);
        let expected = format!("an array of {N} numbers");
        let Value::Array(items) = value else {
            return Err(self.wrong_type(&field, &expected, what, value));
        };
        if items.len() != N {
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must be {expected} ({what}), found an array of {} value(s)",
                    items.len()
                ),
            ));
        }
        let mut out = [0.0; N];
        for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
            *slot = self.element_number(&field, what, &component_label(N, i), item)?;
        }
        Ok(Some(out))
    }

    fn string<'t>(&self, section: &Section<'t>, key: &str) -> Result<Option<&'t str>, RobotError> {
        match section.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => {
                Err(self.wrong_type(&section.field(key), "a string", section.what(key), other))
            }
        }
    }

    /// A sub-table of `section`, checked for unknown keys.
    fn table<'t>(
        &self,
        section: &Section<'t>,
        key: &str,
        keys: &'static [Key],
    ) -> Result<Option<Section<'t>>, RobotError> {
        match section.get(key) {
            None => Ok(None),
            Some(Value::Table(table)) => {
                let sub = Section {
                    table,
                    prefix: format!("{}.", section.field(key)),
                    place: format!("[{}]", section.field(key)),
                    keys,
                };
                self.check_keys(&sub)?;
                Ok(Some(sub))
            }
            Some(other) => Err(self.wrong_type(
                &section.field(key),
                &format!("a table, written as a [{key}] section"),
                section.what(key),
                other,
            )),
        }
    }

    /// A unit vector: zero is an error, a norm within 1e-6 of 1 is normalised.
    fn unit(&self, field: &str, v: [f64; 3]) -> Result<Vec3, RobotError> {
        let v = Vec3::new(v[0], v[1], v[2]);
        let norm = v.norm();
        if norm == 0.0 {
            return Err(self.invalid(
                field,
                format!(
                    "`{field}` is the zero vector [0, 0, 0]: give a unit direction, e.g. [0, 0, 1]"
                ),
            ));
        }
        if (norm - 1.0).abs() > UNIT_TOLERANCE {
            let unit = v / norm;
            return Err(self.invalid(
                field,
                format!(
                    "`{field}` must be a unit vector (norm within {UNIT_TOLERANCE:e} of 1), but its norm is {norm}: divide it by its norm, {}",
                    show_vec(unit.as_slice())
                ),
            ));
        }
        Ok(if (norm - 1.0).abs() > ROUNDING {
            v / norm
        } else {
            v
        })
    }

    fn robot(&self, table: &Table) -> Result<Robot, RobotError> {
        let top = Section {
            table,
            prefix: String::new(),
            place: "the top level".into(),
            keys: TOP_KEYS,
        };
        self.check_keys(&top)?;

        if let Some(value) = top.get("version")
            && value.as_integer() != Some(1)
        {
            return Err(self.invalid(
                "version",
                format!(
                    "`version` must be 1, the only robot file version this hexamap reads, found {}",
                    found(value)
                ),
            ));
        }
        let name = match self.string(&top, "name")? {
            Some(name) if name.trim().is_empty() => {
                return Err(self.invalid("name", "`name` must not be empty: give the robot a name, or remove the key to use the file name".into()));
            }
            Some(name) => name.to_string(),
            None => Path::new(self.origin)
                .file_stem()
                .map_or_else(|| "robot".to_string(), |s| s.to_string_lossy().into_owned()),
        };
        let mode = match self.string(&top, "mode")? {
            None => WorkingMode::ElbowOut,
            Some(text) => WorkingMode::from_name(text).ok_or_else(|| {
                let names = ["elbow-out", "elbow-in"];
                self.invalid("mode", unknown_value("mode", "mode", text, &names))
            })?,
        };

        let (chains, extras) = match (top.get("hexa"), top.get("chain")) {
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    "hexa",
                    "the file has both a [hexa] table (parametric form) and [[chain]] tables (explicit form): keep exactly one of them".into(),
                ));
            }
            (None, None) => {
                return Err(self.invalid(
                    "hexa",
                    "the file has no geometry: add a [hexa] table (parametric form) or six [[chain]] tables (explicit form)".into(),
                ));
            }
            (Some(value), None) => (self.parametric(value)?, [ChainExtras::default(); CHAINS]),
            (None, Some(value)) => self.explicit(value)?,
        };

        let (limits, home) = self.limits(&top, &extras)?;
        let actuator_stiffness = self.stiffness(&top, &extras)?;
        let mass = self.mass(&top)?;
        let mut robot = Robot {
            name,
            chains,
            mode,
            limits,
            actuator_stiffness,
            mass,
        };
        self.mounting_axes(&mut robot, home, &extras)?;
        Ok(robot)
    }

    /// The `[limits]` table and the chains' own ranges; the mounting axes stay at their
    /// defaults here. Also returns `home_mm_deg` when given.
    fn limits(
        &self,
        top: &Section,
        extras: &[ChainExtras; CHAINS],
    ) -> Result<(Limits, Option<[f64; 6]>), RobotError> {
        let mut limits = Limits::none();
        let mut home = None;
        let mut common_theta = None;
        if let Some(s) = self.table(top, "limits", LIMITS_KEYS)? {
            if let Some([min, max]) = self.numbers::<2>(&s, "theta_deg")? {
                let field = s.field("theta_deg");
                for (x, which) in [(min, "minimum"), (max, "maximum")] {
                    self.check_theta(&field, which, x)?;
                }
                if min >= max {
                    return Err(self.invalid(
                        &field,
                        format!(
                            "`{field}` = [{min}, {max}]: the minimum must be less than the maximum: write [min, max] with min < max"
                        ),
                    ));
                }
                common_theta = Some((min, max));
            }
            limits.cone_pa = self.cone(&s, "cone_pa_deg")?;
            limits.cone_pi = self.cone(&s, "cone_pi_deg")?;
            limits.rod_diameter = self.positive(&s, "rod_diameter_mm")?.map(mm);
            home = self.numbers::<6>(&s, "home_mm_deg")?;
        }
        for (j, extra) in extras.iter().enumerate() {
            limits.theta[j] = self.chain_theta(j, extra, common_theta)?;
        }
        Ok((limits, home))
    }

    /// The `[stiffness]` table, then the chains' own values.
    fn stiffness(
        &self,
        top: &Section,
        extras: &[ChainExtras; CHAINS],
    ) -> Result<[f64; CHAINS], RobotError> {
        let mut stiffness = [DEFAULT_ACTUATOR_STIFFNESS; CHAINS];
        if let Some(s) = self.table(top, "stiffness", STIFFNESS_KEYS)? {
            let key = "actuator_nm_per_rad";
            let (field, what) = (s.field(key), s.what(key));
            match self.required(&s, key, s.get(key))? {
                Value::Array(items) => {
                    if items.len() != CHAINS {
                        return Err(self.invalid(
                            &field,
                            format!(
                                "`{field}` must be one number or an array of {CHAINS} numbers (one per chain), found an array of {} value(s)",
                                items.len()
                            ),
                        ));
                    }
                    for (j, item) in items.iter().enumerate() {
                        let label = format!("value for chain {}", j + 1);
                        let k = self.element_number(&field, what, &label, item)?;
                        stiffness[j] = self.positive_stiffness(&field, what, Some(&label), k)?;
                    }
                }
                other => {
                    let k = self.value_number(&field, what, other)?;
                    stiffness = [self.positive_stiffness(&field, what, None, k)?; CHAINS];
                }
            }
        }
        for (j, extra) in extras.iter().enumerate() {
            if let Some(k) = extra.stiffness {
                stiffness[j] = k;
            }
        }
        Ok(stiffness)
    }

    /// The `[mass]` table, when there is one.
    fn mass(&self, top: &Section) -> Result<Option<MassModel>, RobotError> {
        let Some(s) = self.table(top, "mass", MASS_KEYS)? else {
            return Ok(None);
        };
        let arm_kg = self.per_chain(&s, "arm_kg", None, Sign::NonNegative)?;
        let c_ml = self.per_chain(&s, "c_ml_mm", None, Sign::Any)?;
        let arm_inertia = self.per_chain(&s, "arm_inertia_kg_m2", None, Sign::NonNegative)?;
        let rotor = self.per_chain(&s, "rotor_inertia_kg_m2", Some(0.0), Sign::NonNegative)?;
        let gear = self.per_chain(&s, "gear_ratio", Some(1.0), Sign::Positive)?;
        let rod_kg = self.per_chain(&s, "rod_kg", None, Sign::NonNegative)?;
        let c_mh = self.per_chain(&s, "c_mh_mm", None, Sign::Any)?;
        let rod_inertia = self.per_chain(&s, "rod_inertia_kg_m2", None, Sign::NonNegative)?;
        let arms = std::array::from_fn(|j| ArmMass {
            mass: arm_kg[j],
            c_ml: mm(c_ml[j]),
            inertia: arm_inertia[j],
            rotor_inertia: rotor[j],
            gear_ratio: gear[j],
        });
        let rods = std::array::from_fn(|j| RodMass {
            mass: rod_kg[j],
            c_mh: mm(c_mh[j]),
            inertia: rod_inertia[j],
        });
        let platform = self.rigid(&s, "platform_kg", "gp_mm", "platform_inertia_kg_m2")?;
        let payload_keys = ["payload_kg", "payload_com_mm", "payload_inertia_kg_m2"];
        let payload = if payload_keys.iter().any(|k| s.has(k)) {
            if let Some(absent) = payload_keys.iter().find(|k| !s.has(k)) {
                let field = s.field(absent);
                return Err(self.invalid(
                    &field,
                    format!(
                        "missing field `{field}` ({}): a payload needs all of `payload_kg`, `payload_com_mm` and `payload_inertia_kg_m2`; add it or remove the other payload fields",
                        s.what(absent)
                    ),
                ));
            }
            Some(self.rigid(&s, payload_keys[0], payload_keys[1], payload_keys[2])?)
        } else {
            None
        };
        let gravity = match self.numbers::<3>(&s, "gravity_m_s2")? {
            Some(g) => Vec3::new(g[0], g[1], g[2]),
            None => MassModel::default_gravity(),
        };
        let external_wrench = match self.numbers::<6>(&s, "wrench_n_nm")? {
            Some(w) => Vector6::from_row_slice(&w),
            None => Vector6::zeros(),
        };
        let assumption = self.string(&s, "assumption")?.map(str::to_string);
        Ok(Some(MassModel {
            arms,
            rods,
            platform,
            payload,
            gravity,
            external_wrench,
            assumption,
        }))
    }

    /// A mass property of every chain: one number, or an array of six.
    fn per_chain(
        &self,
        s: &Section,
        key: &str,
        default: Option<f64>,
        sign: Sign,
    ) -> Result<[f64; CHAINS], RobotError> {
        let (field, what) = (s.field(key), s.what(key));
        let values = match (s.get(key), default) {
            (None, Some(d)) => return Ok([d; CHAINS]),
            (None, None) => return Err(self.missing(s, key)),
            (Some(Value::Array(items)), _) => {
                if items.len() != CHAINS {
                    return Err(self.invalid(
                        &field,
                        format!(
                            "`{field}` must be one number or an array of {CHAINS} numbers (one per chain), found an array of {} value(s)",
                            items.len()
                        ),
                    ));
                }
                let mut out = [0.0; CHAINS];
                for (j, item) in items.iter().enumerate() {
                    let label = format!("value for chain {}", j + 1);
                    out[j] = self.element_number(&field, what, &label, item)?;
                    self.check_sign(&field, what, Some(&label), out[j], sign)?;
                }
                return Ok(out);
            }
            (Some(other), _) => self.value_number(&field, what, other)?,
        };
        self.check_sign(&field, what, None, values, sign)?;
        Ok([values; CHAINS])
    }

    fn check_sign(
        &self,
        field: &str,
        what: &str,
        label: Option<&str>,
        x: f64,
        sign: Sign,
    ) -> Result<(), RobotError> {
        let subject = match label {
            Some(label) => format!("the {label} of `{field}`"),
            None => format!("`{field}`"),
        };
        let fix = match sign {
            Sign::Any => return Ok(()),
            Sign::NonNegative if x >= 0.0 => return Ok(()),
            Sign::Positive if x > 0.0 => return Ok(()),
            Sign::NonNegative => "must not be negative",
            Sign::Positive => "must be positive",
        };
        let give = if sign == Sign::Positive {
            "greater than 0"
        } else {
            "0 or more"
        };
        Err(self.invalid(
            field,
            format!("{subject} {fix} ({what}), found {x}: give a value {give}"),
        ))
    }

    /// A rigid body of the platform: mass, centre of mass (mm) and inertia tensor.
    fn rigid(
        &self,
        s: &Section,
        mass_key: &str,
        com_key: &str,
        inertia_key: &str,
    ) -> Result<RigidMass, RobotError> {
        let mass = self.number(s, mass_key)?;
        let mass = self.required(s, mass_key, mass)?;
        let field = s.field(mass_key);
        self.check_sign(&field, s.what(mass_key), None, mass, Sign::NonNegative)?;
        let com = self.numbers::<3>(s, com_key)?;
        let com = self.required(s, com_key, com)?;
        let inertia = self.inertia_tensor(s, inertia_key)?;
        Ok(RigidMass {
            mass,
            com: Vec3::new(mm(com[0]), mm(com[1]), mm(com[2])),
            inertia,
        })
    }

    /// `[Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`, checked to be physical.
    fn inertia_tensor(&self, s: &Section, key: &str) -> Result<Matrix3<f64>, RobotError> {
        let (field, what) = (s.field(key), s.what(key));
        let value = self.required(s, key, s.get(key))?;
        let Value::Array(items) = value else {
            return Err(self.wrong_type(&field, "an array of 3 or 6 numbers", what, value));
        };
        if items.len() != 3 && items.len() != 6 {
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must be an array of 3 numbers [Ixx, Iyy, Izz] or 6 [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] ({what}), found an array of {} value(s)",
                    items.len()
                ),
            ));
        }
        let names = ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"];
        let mut v = [0.0; 6];
        for (i, item) in items.iter().enumerate() {
            v[i] = self.element_number(&field, what, names[i], item)?;
        }
        let tensor = Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2]);
        let mut moments: Vec<f64> = tensor.symmetric_eigenvalues().iter().copied().collect();
        moments.sort_by(f64::total_cmp);
        let scale = moments[2].abs().max(f64::MIN_POSITIVE);
        let tolerance = 1e-9 * scale;
        if moments[0] < -tolerance || moments[2] > moments[0] + moments[1] + tolerance {
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` is not the inertia tensor of a body: its principal moments {} must be at least 0 and each at most the sum of the other two; check the values (products of inertia are the tensor's entries, Ixy = -∫xy dm)",
                    show_vec(&moments)
                ),
            ));
        }
        Ok(tensor)
    }

    /// The mounting axes: the file's own, else centred at the home pose when the file
    /// gives one or sets a cone, else the defaults of [`Limits::none`].
    fn mounting_axes(
        &self,
        robot: &mut Robot,
        home: Option<[f64; 6]>,
        extras: &[ChainExtras; CHAINS],
    ) -> Result<(), RobotError> {
        let needs_home =
            home.is_some() || robot.limits.cone_pa.is_some() || robot.limits.cone_pi.is_some();
        let all_axes_given = extras
            .iter()
            .all(|x| x.pa_axis.is_some() && x.pi_axis.is_some());
        if needs_home && !all_axes_given {
            let solution = self.home_solution(robot, home)?;
            let (pa, pi) = centred_mounting_axes(robot, &solution);
            robot.limits.pa_axis = pa.map(|v| v.normalize());
            robot.limits.pi_axis = pi.map(|v| v.normalize());
        } else if home.is_some() {
            // Every axis is given, so the home pose is not used; it must still be valid.
            self.home_solution(robot, home)?;
        }
        for (j, extra) in extras.iter().enumerate() {
            if let Some(axis) = extra.pa_axis {
                robot.limits.pa_axis[j] = axis;
            }
            if let Some(axis) = extra.pi_axis {
                robot.limits.pi_axis[j] = axis;
            }
        }
        Ok(())
    }

    fn check_theta(&self, field: &str, which: &str, x: f64) -> Result<(), RobotError> {
        if !(-180.0..=180.0).contains(&x) {
            return Err(self.invalid(
                field,
                format!("`{field}`: the {which} {x}° is outside [-180, 180]: actuator angles are measured in (-180°, 180°]"),
            ));
        }
        Ok(())
    }

    fn cone(&self, section: &Section, key: &str) -> Result<Option<f64>, RobotError> {
        let Some(x) = self.number(section, key)? else {
            return Ok(None);
        };
        if x <= 0.0 || x >= 180.0 {
            let field = section.field(key);
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must lie strictly between 0 and 180 degrees ({}), found {x}",
                    section.what(key)
                ),
            ));
        }
        Ok(Some(deg(x)))
    }

    fn stiffness_value(&self, field: &str, what: &str, value: &Value) -> Result<f64, RobotError> {
        let k = self.value_number(field, what, value)?;
        self.positive_stiffness(field, what, None, k)
    }

    /// `k` must be > 0; `label` names the element of an array.
    fn positive_stiffness(
        &self,
        field: &str,
        what: &str,
        label: Option<&str>,
        k: f64,
    ) -> Result<f64, RobotError> {
        if k <= 0.0 {
            let subject = match label {
                Some(label) => format!("the {label} of `{field}`"),
                None => format!("`{field}`"),
            };
            return Err(self.invalid(
                field,
                format!(
                    "{subject} must be positive ({what}), found {k}: give a value greater than 0"
                ),
            ));
        }
        Ok(k)
    }

    /// The actuator range of chain `j` (0-based): its own bounds over the common ones.
    fn chain_theta(
        &self,
        j: usize,
        extra: &ChainExtras,
        common: Option<(f64, f64)>,
    ) -> Result<Option<(f64, f64)>, RobotError> {
        let pick = |own: Option<f64>, field: &'static str, common: Option<f64>| match own {
            Some(value) => Some(Bound {
                value,
                field,
                chain_level: true,
            }),
            None => common.map(|value| Bound {
                value,
                field: "theta_deg",
                chain_level: false,
            }),
        };
        let min = pick(extra.theta_min, "theta_min_deg", common.map(|c| c.0));
        let max = pick(extra.theta_max, "theta_max_deg", common.map(|c| c.1));
        let name = |b: &Bound| {
            if b.chain_level {
                format!("chain[{}].{}", j + 1, b.field)
            } else {
                format!("limits.{}", b.field)
            }
        };
        match (min, max) {
            (None, None) => Ok(None),
            (Some(b), None) | (None, Some(b)) => {
                let field = name(&b);
                let other = if b.field == "theta_min_deg" {
                    "theta_max_deg"
                } else {
                    "theta_min_deg"
                };
                Err(self.invalid(
                    &field,
                    format!(
                        "`{field}` is given without `chain[{}].{other}`: give both bounds of the actuator range, or set `limits.theta_deg`",
                        j + 1
                    ),
                ))
            }
            (Some(lo), Some(hi)) => {
                if lo.value >= hi.value {
                    let field = if lo.chain_level { name(&lo) } else { name(&hi) };
                    return Err(self.invalid(
                        &field,
                        format!(
                            "actuator range of chain {}: the minimum `{}` = {} must be less than the maximum `{}` = {}: make min < max",
                            j + 1,
                            name(&lo),
                            lo.value,
                            name(&hi),
                            hi.value
                        ),
                    ));
                }
                Ok(Some((deg(lo.value), deg(hi.value))))
            }
        }
    }

    fn parametric(&self, value: &Value) -> Result<[Chain; CHAINS], RobotError> {
        let Value::Table(table) = value else {
            return Err(self.wrong_type(
                "hexa",
                "a table, written as a [hexa] section",
                "the parametric form",
                value,
            ));
        };
        let s = Section {
            table,
            prefix: "hexa.".into(),
            place: "[hexa]".into(),
            keys: HEXA_KEYS,
        };
        self.check_keys(&s)?;
        let length = |key: &str| -> Result<f64, RobotError> {
            let value = self.positive(&s, key)?;
            self.required(&s, key, value).map(mm)
        };
        let rb = length("rb_mm")?;
        let db = length("db_mm")?;
        let rp = length("rp_mm")?;
        let dp = length("dp_mm")?;
        let l = length("l_mm")?;
        let h = length("h_mm")?;
        let tool_mm = self.number(&s, "tool_mm")?;
        let tool = mm(self.required(&s, "tool_mm", tool_mm)?);
        let pairing_text = self.string(&s, "pairing")?;
        let pairing_text = self.required(&s, "pairing", pairing_text)?;
        let pairing = Pairing::from_name(pairing_text).ok_or_else(|| {
            self.invalid(
                "hexa.pairing",
                unknown_value(
                    "pairing",
                    "hexa.pairing",
                    pairing_text,
                    &["direct", "crossed"],
                ),
            )
        })?;
        Ok(ParametricHexa {
            rb,
            db,
            rp,
            dp,
            l,
            h,
            tool,
            pairing,
        }
        .chains())
    }

    fn explicit(
        &self,
        value: &Value,
    ) -> Result<([Chain; CHAINS], [ChainExtras; CHAINS]), RobotError> {
        let Value::Array(items) = value else {
            let hint = if value.is_table() {
                "found a single [chain] table: write each chain as a [[chain]] section, with double brackets"
                    .to_string()
            } else {
                format!("found {}", found(value))
            };
            return Err(self.invalid("chain", format!("`chain` must be an array of {CHAINS} tables written as [[chain]] sections: {hint}")));
        };
        if items.len() != CHAINS {
            return Err(self.invalid(
                "chain",
                format!(
                    "`chain`: the explicit form needs exactly {CHAINS} [[chain]] tables, found {}: {} chain(s)",
                    items.len(),
                    if items.len() < CHAINS { "add the missing" } else { "remove the extra" }
                ),
            ));
        }
        let zero = Vec3::zeros();
        let mut chains: [Chain; CHAINS] =
            std::array::from_fn(|_| Chain::new(zero, zero, zero, zero, 0.0, 0.0));
        let mut extras = [ChainExtras::default(); CHAINS];
        for (j, item) in items.iter().enumerate() {
            let number = j + 1;
            let Value::Table(table) = item else {
                return Err(self.invalid(
                    &format!("chain[{number}]"),
                    format!("`chain[{number}]` must be a table written as a [[chain]] section, found {}", found(item)),
                ));
            };
            let s = Section {
                table,
                prefix: format!("chain[{number}]."),
                place: format!("[[chain]] number {number}"),
                keys: CHAIN_KEYS,
            };
            self.check_keys(&s)?;
            let vector = |key: &str| -> Result<[f64; 3], RobotError> {
                let value = self.numbers::<3>(&s, key)?;
                self.required(&s, key, value)
            };
            let ps = vector("ps_mm")?;
            let e = self.unit(&s.field("e"), vector("e")?)?;
            let r_raw = vector("r")?;
            let mut r = self.unit(&s.field("r"), r_raw)?;
            let bp = vector("bp_mm")?;
            let dot = e.dot(&r);
            if dot.abs() > UNIT_TOLERANCE {
                let fixed = (r - e * dot).normalize();
                let (fe, fr) = (s.field("e"), s.field("r"));
                return Err(self.invalid(
                    &fr,
                    format!(
                        "`{fr}` is not perpendicular to `{fe}`: e·r = {dot} (|e·r| must be at most {UNIT_TOLERANCE:e}); the arm direction at theta = 0 must be perpendicular to the actuator axis, e.g. r = {}",
                        show_vec(fixed.as_slice())
                    ),
                ));
            }
            if dot.abs() > ROUNDING {
                r = (r - e * dot).normalize();
            }
            let length = |key: &str| -> Result<f64, RobotError> {
                let value = self.positive(&s, key)?;
                self.required(&s, key, value).map(mm)
            };
            let l = length("l_mm")?;
            let h = length("h_mm")?;
            let extra = &mut extras[j];
            for (key, slot) in [
                ("theta_min_deg", &mut extra.theta_min),
                ("theta_max_deg", &mut extra.theta_max),
            ] {
                if let Some(x) = self.number(&s, key)? {
                    self.check_theta(
                        &s.field(key),
                        if key == "theta_min_deg" {
                            "minimum"
                        } else {
                            "maximum"
                        },
                        x,
                    )?;
                    *slot = Some(x);
                }
            }
            if let Some(axis) = self.numbers::<3>(&s, "pa_axis")? {
                extra.pa_axis = Some(self.unit(&s.field("pa_axis"), axis)?);
            }
            if let Some(axis) = self.numbers::<3>(&s, "pi_axis")? {
                extra.pi_axis = Some(self.unit(&s.field("pi_axis"), axis)?);
            }
            if let Some(value) = s.get("stiffness_nm_per_rad") {
                let field = s.field("stiffness_nm_per_rad");
                extra.stiffness =
                    Some(self.stiffness_value(&field, s.what("stiffness_nm_per_rad"), value)?);
            }
            chains[j] = Chain::new(
                Vec3::new(mm(ps[0]), mm(ps[1]), mm(ps[2])),
                e,
                r,
                Vec3::new(mm(bp[0]), mm(bp[1]), mm(bp[2])),
                l,
                h,
            );
        }
        Ok((chains, extras))
    }

    /// The inverse kinematics at the home pose (given, or the default one).
    fn home_solution(
        &self,
        robot: &Robot,
        home: Option<[f64; 6]>,
    ) -> Result<IkSolution, RobotError> {
        let field = "limits.home_mm_deg";
        match home {
            Some(values) => reach_within_ranges(robot, &Pose::from_mm_deg(values)).map_err(|why| {
                self.invalid(
                    field,
                    format!(
                        "`{field}` = {} is not reachable in mode {}: {why}: give a home pose the robot reaches (the unset mounting axes are centred there)",
                        show_vec(&values),
                        robot.mode.name()
                    ),
                )
            }),
            None => crate::metrics::home::home_pose(robot, robot.mode)
                .and_then(|pose| reach_within_ranges(robot, &pose).ok())
                .ok_or_else(|| {
                    self.invalid(
                        field,
                        format!(
                            "no pose on the central axis (x = y = 0, zero orientation) is reachable in mode {} within the actuator ranges, so the mounting axes cannot be centred there: set `{field}` to a reachable pose",
                            robot.mode.name()
                        ),
                    )
                }),
        }
    }
}

/// "unknown pairing `crosed` in `hexa.pairing`: use one of `direct`, `crossed` (did you mean `crossed`?)"
fn unknown_value(what: &str, field: &str, value: &str, allowed: &[&str]) -> String {
    let list = allowed
        .iter()
        .map(|a| format!("\"{a}\""))
        .collect::<Vec<_>>()
        .join(", ");
    let mut message = format!("unknown {what} \"{value}\" in `{field}`: use one of {list}");
    if let Some(best) = closest(value, allowed.iter().copied()) {
        message.push_str(&format!(" (did you mean \"{best}\"?)"));
    }
    message
}

/// Which element of an array of `n` numbers `i` (0-based) is, in words.
fn component_label(n: usize, i: usize) -> String {
    let names: &[&str] = match n {
        2 => &["minimum", "maximum"],
        3 => &["x component", "y component", "z component"],
        6 => &["x", "y", "z", "roll", "pitch", "yaw"],
        _ => &[],
    };
    names.get(i).map_or_else(
        || format!("value number {}", i + 1),
        |name| name.to_string(),
    )
}

/// Inverse kinematics in the robot's mode with its actuator ranges checked: the limits
/// that do not depend on the mounting axes.
pub fn reach_within_ranges(robot: &Robot, pose: &Pose) -> Result<IkSolution, Unreachable> {
    let solution = solve_chains(robot, pose, robot.mode)?;
    for (j, &theta) in solution.theta.iter().enumerate() {
        if let Some((min, max)) = robot.limits.theta[j]
            && (theta < min || theta > max)
        {
            return Err(Unreachable::ActuatorLimit {
                chain: j + 1,
                theta,
                min,
                max,
            });
        }
    }
    Ok(solution)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_from_one() {
        let text = "a = 1\nbé = x\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, text.find('x').unwrap()), (2, 6));
    }

    #[test]
    fn default_home_of_paper_is_on_the_central_axis_and_reachable() {
        let robot = preset("paper").unwrap();
        let home = crate::metrics::home::home_pose(&robot, robot.mode).unwrap();
        assert_eq!((home.position.x, home.position.y), (0.0, 0.0));
        assert!(reach_within_ranges(&robot, &home).is_ok());
    }
}
