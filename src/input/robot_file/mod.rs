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
//! - `[mass]` (optional): the mass model for inverse dynamics (docs/model.md#mass-model), see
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
//! # Parametric form (docs/model.md#parametric-form)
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

mod geometry;
mod keys;
mod limits;
mod mass;
mod reader;

use crate::kinematics::inverse::{IkSolution, Unreachable, solve_chains};
use crate::kinematics::pose::Pose;
use crate::robot::Robot;
use crate::robot::presets::{PRESET_NAMES, preset};
use keys::{CHAIN_KEYS, HEXA_KEYS, LIMITS_KEYS, MASS_KEYS, STIFFNESS_KEYS, TOP_KEYS};
use reader::Reader;
use std::path::Path;
use toml::Table;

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

/// The two forms of a robot file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// `[hexa]`: three pairs of chains from a few lengths.
    Parametric,
    /// `[[chain]]`: every joint position and axis given.
    Explicit,
}

/// A commented robot file to start a design from (`hexamap robot new`): every key with
/// what it measures, its units and what it allows, set to the `paper` preset's values.
pub fn template(form: Form) -> &'static str {
    match form {
        Form::Parametric => include_str!("templates/parametric.toml"),
        Form::Explicit => include_str!("templates/explicit.toml"),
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
