//! Dynamics study files (TOML, `version = 1`, `kind = "dynamics"`): a robot with its mass
//! model, a trajectory, how it is sampled, an optional external wrench and the outputs of
//! `hexamap dynamics <study.toml>`. Errors name the file, the field and the fix, like map
//! studies ([`crate::input::study`]), whose robot section this one shares.
//!
//! ```toml
//! version = 1
//! kind = "dynamics"
//! samples = 201            # or dt_s = 0.002; default: a CSV's rows, else 101
//! check = true             # virtual-work torques beside Newton-Euler's, per sample
//! [robot]
//! use = "paper"
//! [trajectory]
//! type = "point_to_point"  # circle, sinusoid, hold, csv, sequence
//! from = [0, 0, -450, 0, 0, 0]
//! to = [100, 0, -400, 0, 0, 10]
//! duration_s = 0.5
//! [wrench]                 # at Pc, world axes; replaces the robot file's
//! force_n = [0, 0, -5]
//! [output]
//! formats = ["csv", "hdf5"]
//! ```

use crate::dynamics::trajectory::{Circle, Hold, PointToPoint, Sequence, Sinusoid, Trajectory};
use crate::input::error::{KeyError, StudyError};
use crate::input::study::{RobotSection, name_and_output};
use crate::input::trajectory_csv::{self, SplineEnds};
use crate::kinematics::Pose;
use crate::robot::mass::MassModel;
use crate::robot::{Robot, Vec3, WorkingMode};
use crate::suggest::with_suggestion;
use crate::units::{deg, mm};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The most samples of one run: every sample's quantities are held for the HDF5 file
/// (about 2.5 kB each).
pub const MAX_SAMPLES: usize = 200_000;

/// Samples of a trajectory without its own sample times, when the study gives none.
pub const DEFAULT_SAMPLES: usize = 101;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicsFile {
    version: u32,
    kind: Option<String>,
    name: Option<String>,
    description: Option<String>,
    samples: Option<i64>,
    dt_s: Option<f64>,
    #[serde(default)]
    check: bool,
    robot: RobotSection,
    trajectory: SegmentSection,
    wrench: Option<WrenchSection>,
    #[serde(default)]
    output: OutputSection,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct WrenchSection {
    force_n: Option<[f64; 3]>,
    moment_nm: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputSection {
    folder: Option<String>,
    formats: Option<Vec<String>>,
}

/// One trajectory, or one segment of a sequence. Poses are [x, y, z, roll, pitch, yaw] in
/// mm and degrees.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum SegmentSection {
    PointToPoint {
        /// Default: where the previous segment ends.
        from: Option<[f64; 6]>,
        to: [f64; 6],
        duration_s: f64,
    },
    Circle {
        centre_mm: [f64; 3],
        radius_mm: f64,
        /// Default: [0, 0, 1], a horizontal circle.
        normal: Option<[f64; 3]>,
        period_s: f64,
        #[serde(default)]
        start_angle_deg: f64,
        /// The orientation held (default: zero).
        rpy_deg: Option<[f64; 3]>,
        /// Default: one period.
        duration_s: Option<f64>,
    },
    Sinusoid {
        /// Default: where the previous segment ends.
        centre: Option<[f64; 6]>,
        amplitude: [f64; 6],
        frequency_hz: [f64; 6],
        phase_deg: Option<[f64; 6]>,
        duration_s: f64,
    },
    Hold {
        /// Default: where the previous segment ends.
        pose: Option<[f64; 6]>,
        duration_s: f64,
    },
    Csv {
        /// Relative to the study file.
        file: String,
        /// Without rate columns: "at_rest" (the default: zero velocity at both ends) or
        /// "natural".
        spline: Option<String>,
    },
    Sequence {
        /// The segments, in order; each starts where the previous ends.
        segment: Vec<SegmentSection>,
    },
}

impl SegmentSection {
    fn name(&self) -> &'static str {
        match self {
            SegmentSection::PointToPoint { .. } => "point_to_point",
            SegmentSection::Circle { .. } => "circle",
            SegmentSection::Sinusoid { .. } => "sinusoid",
            SegmentSection::Hold { .. } => "hold",
            SegmentSection::Csv { .. } => "csv",
            SegmentSection::Sequence { .. } => "sequence",
        }
    }
}

/// A validated dynamics study.
#[derive(Debug)]
pub struct DynamicsStudy {
    pub name: String,
    pub description: Option<String>,
    pub robot: Robot,
    pub mode: WorkingMode,
    /// The robot's mass model, with the study's `[wrench]` when it has one.
    pub mass: MassModel,
    pub trajectory: Box<dyn Trajectory>,
    /// `trajectory.type`.
    pub trajectory_type: String,
    /// The sample times (s), increasing, from 0 to the trajectory's duration.
    pub times: Vec<f64>,
    /// Whether to compute the virtual-work torques too.
    pub check: bool,
    pub folder: PathBuf,
    pub formats: Vec<crate::output::format::Format>,
    /// The file's text, stored with the outputs.
    pub text: String,
}

fn pose(values: [f64; 6]) -> Pose {
    Pose::from_mm_deg(values)
}

fn positive(value: f64, field: &str, what: &str) -> Result<f64, KeyError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(KeyError::at(
            field,
            format!("`{field}` = {value}: {what} must be a positive number"),
        ))
    }
}

/// Builds the trajectory of `section`, named `field` in errors; `previous` is where the
/// segment before it ends.
fn build(
    section: &SegmentSection,
    field: &str,
    previous: Option<Pose>,
    base: &Path,
) -> Result<Box<dyn Trajectory>, KeyError> {
    let start = |given: Option<[f64; 6]>, key: &str| -> Result<Pose, KeyError> {
        given.map(pose).or(previous).ok_or_else(|| {
            KeyError::at(format!("{field}.{key}"), format!("`{field}.{key}` is missing: give it as [x, y, z, roll, pitch, yaw] (mm, degrees); only a segment after another may leave it out"))
        })
    };
    let built: Box<dyn Trajectory> = match section {
        SegmentSection::PointToPoint {
            from,
            to,
            duration_s,
        } => {
            let duration = positive(
                *duration_s,
                &format!("{field}.duration_s"),
                "the duration (s)",
            )?;
            Box::new(
                PointToPoint::new(start(*from, "from")?, pose(*to), duration)
                    .expect("duration checked"),
            )
        }
        SegmentSection::Circle { .. } => circle(section, field)?,
        SegmentSection::Sinusoid {
            centre,
            amplitude,
            frequency_hz,
            phase_deg,
            duration_s,
        } => {
            let duration = positive(
                *duration_s,
                &format!("{field}.duration_s"),
                "the duration (s)",
            )?;
            let si = |v: [f64; 6]| -> [f64; 6] {
                std::array::from_fn(|i| if i < 3 { mm(v[i]) } else { deg(v[i]) })
            };
            Box::new(
                Sinusoid::new(
                    start(*centre, "centre")?,
                    si(*amplitude),
                    *frequency_hz,
                    phase_deg.unwrap_or([0.0; 6]).map(deg),
                    duration,
                )
                .ok_or_else(|| {
                    KeyError::at(
                        field,
                        format!(
                            "`{field}`: amplitude, frequency_hz and phase_deg must be finite numbers"
                        ),
                    )
                })?,
            )
        }
        SegmentSection::Hold {
            pose: at,
            duration_s,
        } => {
            let duration = positive(
                *duration_s,
                &format!("{field}.duration_s"),
                "the duration (s)",
            )?;
            Box::new(Hold::new(start(*at, "pose")?, duration).expect("duration checked"))
        }
        SegmentSection::Csv { file, spline } => {
            let ends = match spline.as_deref() {
                None | Some("at_rest") => SplineEnds::AtRest,
                Some("natural") => SplineEnds::Natural,
                Some(other) => {
                    return Err(KeyError::at(
                        format!("{field}.spline"),
                        format!(
                            "`{field}.spline` = \"{other}\": use \"at_rest\" (zero velocity at the first and last rows, the default) or \"natural\" (zero acceleration there)"
                        ),
                    ));
                }
            };
            let path = base.join(file);
            Box::new(trajectory_csv::load(&path, ends).map_err(|e| {
                KeyError::at(format!("{field}.file"), format!("`{field}.file`: {e}"))
            })?)
        }
        SegmentSection::Sequence { segment } => sequence(segment, field, previous, base)?,
    };
    Ok(built)
}

/// A `type = "circle"` segment, named `field` in errors.
fn circle(section: &SegmentSection, field: &str) -> Result<Box<dyn Trajectory>, KeyError> {
    let SegmentSection::Circle {
        centre_mm,
        radius_mm,
        normal,
        period_s,
        start_angle_deg,
        rpy_deg,
        duration_s,
    } = section
    else {
        unreachable!("called on circles only")
    };
    let radius = positive(*radius_mm, &format!("{field}.radius_mm"), "the radius (mm)")?;
    if *period_s == 0.0 || !period_s.is_finite() {
        return Err(KeyError::at(
            format!("{field}.period_s"),
            format!(
                "`{field}.period_s` = {period_s}: give the time of one turn in s (negative turns clockwise about the normal)"
            ),
        ));
    }
    let duration = positive(
        duration_s.unwrap_or(period_s.abs()),
        &format!("{field}.duration_s"),
        "the duration (s)",
    )?;
    let n = normal.unwrap_or([0.0, 0.0, 1.0]);
    let normal = Vec3::new(n[0], n[1], n[2]);
    if normal.norm() < 1e-12 || !normal.iter().all(|x| x.is_finite()) {
        return Err(KeyError::at(
            format!("{field}.normal"),
            format!(
                "`{field}.normal` = {n:?}: give a non-zero vector normal to the circle's plane, e.g. [0, 0, 1]"
            ),
        ));
    }
    let c = centre_mm.map(mm);
    let r = rpy_deg.unwrap_or([0.0; 3]).map(deg);
    Ok(Box::new(
        Circle::new(
            Vec3::new(c[0], c[1], c[2]),
            mm(radius),
            normal,
            *period_s,
            deg(*start_angle_deg),
            Vec3::new(r[0], r[1], r[2]),
            duration,
        )
        .ok_or_else(|| {
            KeyError::at(
                field,
                format!("`{field}`: the circle's values must be finite numbers"),
            )
        })?,
    ))
}

/// A `type = "sequence"` of `segment`s, named `field` in errors, after `previous`.
fn sequence(
    segment: &[SegmentSection],
    field: &str,
    previous: Option<Pose>,
    base: &Path,
) -> Result<Box<dyn Trajectory>, KeyError> {
    if segment.is_empty() {
        return Err(KeyError::at(
            field,
            format!("`{field}`: a sequence needs segments: add [[{field}.segment]] tables"),
        ));
    }
    let mut parts: Vec<Box<dyn Trajectory>> = Vec::new();
    let mut end = previous;
    for (k, s) in segment.iter().enumerate() {
        let name = format!("{field}.segment[{}]", k + 1);
        let part = build(s, &name, end, base)?;
        let (first, _, _) = part.at(0.0);
        if let Some(e) = end
            && k > 0
            && !same_pose(&e, &first)
        {
            return Err(KeyError::at(
                name.clone(),
                format!(
                    "`{name}` ({}) starts at {:?} but the segment before ends at {:?} (mm, degrees): the platform cannot jump; start it where the previous one ends (leave `from`, `centre` or `pose` out to do so)",
                    s.name(),
                    rounded(&first),
                    rounded(&e)
                ),
            ));
        }
        end = Some(part.at(part.duration()).0);
        parts.push(part);
    }
    Ok(Box::new(Sequence::new(parts).expect("segments checked")))
}

/// Equal to 1 nm and 1 nrad.
fn same_pose(a: &Pose, b: &Pose) -> bool {
    (a.position - b.position).norm() < 1e-9 && (a.rotation() - b.rotation()).norm() < 1e-9
}

fn rounded(p: &Pose) -> [f64; 6] {
    p.to_mm_deg().map(|x| (x * 1e4).round() / 1e4 + 0.0)
}

/// The sample times: `samples` equally spaced, or every `dt` and the end, or the
/// trajectory's own (a CSV's rows).
fn sample_times(
    samples: Option<i64>,
    dt: Option<f64>,
    trajectory: &dyn Trajectory,
) -> Result<Vec<f64>, KeyError> {
    let duration = trajectory.duration();
    let times = match (samples, dt) {
        (Some(_), Some(_)) => {
            return Err(KeyError::at(
                "samples",
                "both `samples` and `dt_s` are given: keep one (samples counts both ends)",
            ));
        }
        (Some(n), None) => {
            if !(2..=MAX_SAMPLES as i64).contains(&n) {
                return Err(KeyError::at(
                    "samples",
                    format!("`samples` = {n}: use 2 to {MAX_SAMPLES} (both ends included)"),
                ));
            }
            let n = n as usize;
            (0..n)
                .map(|k| duration * k as f64 / (n - 1) as f64)
                .collect()
        }
        (None, Some(dt)) => {
            let dt = positive(dt, "dt_s", "the time step (s)")?;
            let steps = (duration / dt * (1.0 + 1e-12)).floor();
            if steps + 2.0 > MAX_SAMPLES as f64 {
                return Err(KeyError::at(
                    "dt_s",
                    format!(
                        "`dt_s` = {dt} gives {} samples over {duration} s, more than {MAX_SAMPLES}: use a larger step",
                        steps + 1.0
                    ),
                ));
            }
            let mut times: Vec<f64> = (0..=steps as usize).map(|k| k as f64 * dt).collect();
            if duration - times[times.len() - 1] > 1e-9 * duration {
                times.push(duration);
            }
            times
        }
        (None, None) => match trajectory.knots() {
            Some(knots) if knots.len() <= MAX_SAMPLES => knots,
            Some(knots) => {
                return Err(KeyError::at(
                    "trajectory",
                    format!(
                        "the trajectory has {} rows, more than {MAX_SAMPLES} samples: give `samples` or `dt_s`",
                        knots.len()
                    ),
                ));
            }
            None => (0..DEFAULT_SAMPLES)
                .map(|k| duration * k as f64 / (DEFAULT_SAMPLES - 1) as f64)
                .collect(),
        },
    };
    Ok(times)
}

impl DynamicsStudy {
    /// Reads and validates `path`.
    pub fn load(path: &Path) -> Result<DynamicsStudy, StudyError> {
        let file = path.display().to_string();
        DynamicsStudy::read(path).map_err(|e| StudyError::new(&file, e))
    }

    fn read(path: &Path) -> Result<DynamicsStudy, KeyError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            KeyError::whole_file(format!("cannot read the study file ({e}): check the path"))
        })?;
        DynamicsStudy::from_text(path, text.clone()).map_err(|e| e.located_in(&text))
    }

    /// The study of the file at `path`, whose text is `text`.
    fn from_text(path: &Path, text: String) -> Result<DynamicsStudy, KeyError> {
        // A map study is another kind of file: say which command runs it rather than
        // which of its keys a dynamics study does not know.
        if let Ok(table) = text.parse::<toml::Table>()
            && table.contains_key("sampler")
            && !table.contains_key("kind")
        {
            return Err(KeyError::at(
                "sampler",
                "`sampler`: this is a map study (it has a [sampler]): run it with `hexamap map <study.toml>`; a dynamics study has `kind = \"dynamics\"` and a [trajectory]",
            ));
        }
        if let Ok(table) = text.parse::<toml::Table>() {
            untyped_segment(&table, &text)?;
        }
        let parsed: DynamicsFile = toml::from_str(&text)
            .map_err(|e| KeyError::whole_file(with_suggestion(&e.to_string())))?;
        if parsed.version != 1 {
            return Err(KeyError::at(
                "version",
                format!(
                    "`version` = {} is not supported: this hexamap reads version 1",
                    parsed.version
                ),
            ));
        }
        if let Some(kind) = &parsed.kind
            && kind != "dynamics"
        {
            return Err(KeyError::at(
                "kind",
                format!(
                    "`kind` = \"{kind}\": a dynamics study has `kind = \"dynamics\"` (a map study has a [sampler] instead: run it with `hexamap map`)"
                ),
            ));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let (robot, mode) = parsed.robot.load(base)?;
        let mut mass = robot.mass.clone().ok_or_else(|| {
            KeyError::at(
                "robot.use",
                format!(
                    "`robot.use`: robot `{}` has no mass model: add a [mass] table to its robot file (see README, Inverse dynamics), or set one with [robot.set.mass]",
                    parsed.robot.robot
                ),
            )
        })?;
        if let Some(w) = &parsed.wrench {
            let (f, m) = (
                w.force_n.unwrap_or([0.0; 3]),
                w.moment_nm.unwrap_or([0.0; 3]),
            );
            if !f.iter().chain(&m).all(|x| x.is_finite()) {
                return Err(KeyError::at(
                    "wrench",
                    "`wrench`: force_n and moment_nm must be finite numbers",
                ));
            }
            mass.external_wrench = nalgebra::Vector6::new(f[0], f[1], f[2], m[0], m[1], m[2]);
        }
        let trajectory = build(&parsed.trajectory, "trajectory", None, base)?;
        let times = sample_times(parsed.samples, parsed.dt_s, trajectory.as_ref())?;
        let (name, folder, formats) = name_and_output(
            path,
            parsed.name,
            parsed.output.folder,
            parsed.output.formats,
        )?;
        Ok(DynamicsStudy {
            name,
            description: parsed.description,
            robot,
            mode,
            mass,
            trajectory_type: parsed.trajectory.name().to_string(),
            trajectory,
            times,
            check: parsed.check,
            folder,
            formats,
            text,
        })
    }
}

/// The trajectory types a `type` names.
const TRAJECTORY_TYPES: &str =
    "\"point_to_point\", \"circle\", \"sinusoid\", \"hold\", \"csv\" or \"sequence\"";

/// A `[trajectory]` or a `[[trajectory.segment]]` without `type`, named with its line
/// (serde would point at `[trajectory]` for any of them).
fn untyped_segment(table: &toml::Table, text: &str) -> Result<(), KeyError> {
    let Some(trajectory) = table.get("trajectory").and_then(|t| t.as_table()) else {
        return Ok(());
    };
    if !trajectory.contains_key("type") {
        return Err(KeyError::at(
            "trajectory.type",
            format!("`trajectory` has no `type`: give one of {TRAJECTORY_TYPES}"),
        )
        .on_line(line_of_header(text, "[trajectory]", 0)));
    }
    let segments = trajectory.get("segment").and_then(|s| s.as_array());
    for (k, segment) in segments.into_iter().flatten().enumerate() {
        if segment.as_table().is_some_and(|s| !s.contains_key("type")) {
            let name = format!("trajectory.segment[{}]", k + 1);
            return Err(KeyError::at(
                name.clone(),
                format!(
                    "`{name}` has no `type`: every segment of a sequence gives its own, one of {TRAJECTORY_TYPES}"
                ),
            )
            .on_line(line_of_header(text, "[[trajectory.segment]]", k)));
        }
    }
    Ok(())
}

/// The 1-based line of the `nth` (0-based) table header `header` in `text`.
fn line_of_header(text: &str, header: &str, nth: usize) -> Option<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.split('#').next().unwrap_or_default().trim() == header)
        .nth(nth)
        .map(|(i, _)| i + 1)
}
