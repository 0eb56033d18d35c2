//! The sections of a study file as serde reads them, before their values are checked.

use crate::input::error::KeyError;
use crate::input::robot_file;
use crate::input::robot_overrides::overridden_robot;
use crate::robot::presets::preset;
use crate::robot::{Robot, WorkingMode};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StudyFile {
    pub(super) version: u32,
    pub(super) name: Option<String>,
    pub(super) description: Option<String>,
    pub(super) robot: RobotSection,
    pub(super) sampler: SamplerSection,
    pub(super) orientations: Option<OrientationsSection>,
    #[serde(default)]
    pub(super) metrics: MetricsSection,
    #[serde(default)]
    pub(super) output: OutputSection,
    pub(super) atlas: Option<AtlasSection>,
    pub(super) dynamics: Option<DynamicsSection>,
}

/// Dynamic map metrics ([`crate::metrics::dynamic`]): which, and the acceleration magnitudes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DynamicsSection {
    pub(super) metrics: Vec<String>,
    /// a₀ of `tau_accel_max` (m/s², linear acceleration of Pc).
    pub(super) accel_mps2: Option<f64>,
    /// α₀ of `tau_accel_max` (deg/s², angular acceleration), 0 by default.
    pub(super) angular_accel_degps2: Option<f64>,
}

/// `hexamap atlas`: how finely each crossing is refined along its grid edge.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AtlasSection {
    pub(super) tolerance_mm: Option<f64>,
    pub(super) tolerance_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotSection {
    /// A preset name or a robot file, relative to the study file.
    #[serde(rename = "use")]
    pub(crate) robot: String,
    pub(crate) mode: Option<String>,
    /// Robot-file keys that replace those of the robot in `use`.
    pub(crate) set: Option<toml::Table>,
}

impl RobotSection {
    /// The robot and working mode of a study's `[robot]`, for a study file in `base`
    /// (map and dynamics studies alike).
    pub(crate) fn load(&self, base: &Path) -> Result<(Robot, WorkingMode), KeyError> {
        let spec = self.spec(base);
        let robot = match &self.set {
            None => robot_file::load(&spec)
                .map_err(|e| KeyError::at("robot.use", format!("`robot.use`: {e}")))?,
            Some(set) => overridden_robot(&spec, set)?,
        };
        let mode = match &self.mode {
            None => robot.mode,
            Some(name) => WorkingMode::from_name(name).ok_or_else(|| {
                KeyError::at(
                    "robot.mode",
                    format!("`robot.mode` = \"{name}\": use \"elbow-out\" or \"elbow-in\""),
                )
            })?,
        };
        Ok((robot, mode))
    }
}

impl RobotSection {
    /// What `use` names for a study file in `base`: a preset, or a robot file path that
    /// opens from the working directory. A robot file is looked up beside the study
    /// unless the name works as it is (a preset, or a file from the working directory).
    /// Decided without loading, so the robot loads once.
    pub(crate) fn spec(&self, base: &Path) -> String {
        let as_given = preset(&self.robot).is_some() || Path::new(&self.robot).is_file();
        if as_given || !base.join(&self.robot).exists() {
            self.robot.clone()
        } else {
            base.join(&self.robot).display().to_string()
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "lowercase")]
pub(super) enum SamplerSection {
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
pub(super) struct AxisSection {
    pub(super) coordinate: String,
    pub(super) from: f64,
    pub(super) to: f64,
    pub(super) steps: Option<i64>,
    pub(super) step: Option<f64>,
}

/// Orientations nested in every position: a grid of roll, pitch, yaw, each
/// `[from, to, steps]` in degrees, or an explicit `list` of `[roll, pitch, yaw]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OrientationsSection {
    pub(super) roll: Option<[f64; 3]>,
    pub(super) pitch: Option<[f64; 3]>,
    pub(super) yaw: Option<[f64; 3]>,
    pub(super) list: Option<Vec<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(super) enum LengthSetting {
    Named(String),
    Millimetres(f64),
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MetricsSection {
    pub(super) length: Option<LengthSetting>,
    pub(super) band: Option<[f64; 2]>,
    pub(super) ti_threshold: Option<f64>,
    pub(super) det_threshold: Option<f64>,
    pub(super) cond_threshold: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputSection {
    pub(super) folder: Option<String>,
    pub(super) formats: Option<Vec<String>>,
    /// HDF5 shuffle + deflate level, 0 (uncompressed) to 9.
    pub(super) deflate_level: Option<u8>,
    /// The metric columns to write (all when absent).
    pub(super) columns: Option<Vec<String>>,
    /// "f64" (default) or "f32".
    pub(super) precision: Option<String>,
    pub(super) csv: Option<CsvSection>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CsvSection {
    pub(super) split: Option<bool>,
    pub(super) part_rows: Option<i64>,
    pub(super) delimiter: Option<String>,
    pub(super) decimal: Option<String>,
}
