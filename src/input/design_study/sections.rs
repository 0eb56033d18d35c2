//! The sections of a design study as serde reads them, before their values are checked.

use crate::input::study::RobotSection;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DesignFile {
    pub(super) version: u32,
    pub(super) kind: Option<String>,
    pub(super) name: Option<String>,
    pub(super) description: Option<String>,
    pub(super) robot: RobotSection,
    /// Robot-file keys and their bounds: `"hexa.l_mm" = [200, 400]`.
    pub(super) variables: toml::Table,
    /// A map study's `sampler`, `orientations`, `metrics` and `dynamics` sections.
    pub(super) task: toml::Table,
    #[serde(default)]
    pub(super) constraints: ConstraintsSection,
    #[serde(default, rename = "objective")]
    pub(super) objectives: Vec<ObjectiveSection>,
    pub(super) workspace: Option<WorkspaceSection>,
    #[serde(default)]
    pub(super) search: SearchSection,
    #[serde(default)]
    pub(super) output: OutputSection,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ConstraintsSection {
    /// Every task pose reachable (default true).
    pub(super) reachable: Option<bool>,
    /// Every task pose inside these bands: "6d", "t", "r".
    pub(super) in_band: Option<Vec<String>>,
    #[serde(default)]
    pub(super) bounds: Vec<BoundSection>,
    /// Linear relations between variables: "hexa.rb_mm >= hexa.rp_mm + 50".
    #[serde(default)]
    pub(super) relations: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct BoundSection {
    pub(super) of: String,
    pub(super) at_most: Option<f64>,
    pub(super) at_least: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ObjectiveSection {
    pub(super) maximise: Option<String>,
    pub(super) minimise: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WorkspaceSection {
    /// "cube" (default) or "cylinder".
    pub(super) shape: Option<String>,
    /// The centre's height: a number, or `[low, high]` for the search to choose.
    pub(super) z_mm: toml::Value,
    /// The largest size tried (mm).
    pub(super) max_mm: Option<f64>,
    /// Samples along each edge (a cube) or along the radius and the height (a cylinder).
    pub(super) points: Option<i64>,
    /// The bisection stops when the size is known within this (mm).
    pub(super) tolerance_mm: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SearchSection {
    pub(super) method: Option<String>,
    pub(super) population: Option<i64>,
    pub(super) evaluations: Option<i64>,
    pub(super) seed: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputSection {
    pub(super) folder: Option<String>,
    pub(super) formats: Option<Vec<String>>,
}
