//! The atlas's types: the job, its result, its crossings and band nodes, and the
//! per-node bits and edge tasks the run and the tables share.

use crate::input::study::Tolerances;
use crate::kinematics::Pose;
use crate::metrics::{MetricSettings, Metrics, PoseResult};
use crate::output::folder::FolderError;
use crate::robot::{CHAINS, Robot, WorkingMode};
use crate::sampling::Sampler;
use std::path::PathBuf;

/// What a refined point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrossingType {
    /// det Jx = 0.
    Parallel,
    /// ti_j = 0 for one chain.
    Serial,
    /// Both within tolerance.
    Both,
    /// Reachable on one side, not on the other.
    Boundary,
}

impl CrossingType {
    /// The name in the `type` column: `II`, `I`, `III`, `boundary`.
    pub fn name(self) -> &'static str {
        match self {
            CrossingType::Parallel => "II",
            CrossingType::Serial => "I",
            CrossingType::Both => "III",
            CrossingType::Boundary => "boundary",
        }
    }
}

/// One refined crossing.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// The lower node of the edge, its axis (an index into [`Atlas::axes`]) and the
    /// other node.
    pub node: u64,
    pub axis: usize,
    pub neighbour: u64,
    pub kind: CrossingType,
    /// Type I (and III found on a ti edge): the chain, 1..6.
    pub chain: Option<usize>,
    /// Boundary: the status code of the unreachable side at the refined point.
    pub limit: Option<String>,
    /// The quantity that vanishes (`det_jx_n`, `ti3`) or, at the boundary, the limit's
    /// excess on the unreachable side (`ik_excess_mm`, `theta_excess_deg`,
    /// `cone_excess_deg`, `rod_clearance_deficit_mm`).
    pub quantity: String,
    /// Its value at the refined point (edge units).
    pub value: f64,
    /// The refined pose (SI): the root estimate inside the final bracket, or the
    /// reachable side of the final boundary bracket.
    pub pose: Pose,
    /// False when refinement met a pose without IK solution inside a det/ti bracket
    /// (a hole in the edge), or when the bracket stopped shrinking in floating point
    /// before it reached the tolerance: the pose is the last bracket's estimate.
    pub converged: bool,
    /// Every metric at the refined pose (`None` when a limit excludes it).
    pub metrics: Option<Metrics>,
}

/// Near-singular node counts (the study's `[metrics]` thresholds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BandCounts {
    pub det: u64,
    pub ti: u64,
    pub cond: u64,
    pub any: u64,
}

/// The result of an atlas run.
#[derive(Debug, Clone)]
pub struct Atlas {
    /// Axis names of the edges: grid coordinates in storage order, or `path`.
    pub axes: Vec<String>,
    pub shape: Vec<usize>,
    pub crossings: Vec<Crossing>,
    pub nodes: u64,
    pub reachable: u64,
    pub edges: u64,
    pub band: BandCounts,
    /// Wall-clock seconds spent evaluating nodes and refining edges (not written to the
    /// files, which stay identical from run to run).
    pub seconds_nodes: f64,
    pub seconds_refining: f64,
}

/// Why an atlas cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum AtlasError {
    #[error(
        "`sampler.kind` = \"{kind}\": an atlas needs neighbours, so a grid or a path study: use `kind = \"grid\"` or `kind = \"path\"`"
    )]
    Sampler { kind: &'static str },
    #[error(
        "`orientations`: an atlas refines edges between single poses; remove [orientations] (or put the angles on grid axes)"
    )]
    Reduced,
    /// More node values in memory at once than the machine can hold.
    #[error(
        "`sampler`: an atlas keeps {slab} nodes in memory at once ({what}), about {}, more than the {} it may use (half the memory available): {fix}",
        crate::run::map::size(*needed),
        crate::run::map::size(*limit)
    )]
    Memory {
        slab: u64,
        what: String,
        needed: u64,
        limit: u64,
        fix: String,
    },
    /// More crossings expected than the memory can hold until they are written.
    #[error(
        "`sampler`: the atlas is expected to find about {crossings} crossings, which with its node values take about {}, more than the {} it may use (half the memory available): use a coarser grid, or split the study into several along its first axis",
        crate::run::map::size(*needed),
        crate::run::map::size(*limit)
    )]
    CrossingMemory {
        crossings: u64,
        needed: u64,
        limit: u64,
    },
    /// Files that would not fit on the disk.
    #[error(
        "the atlas needs about {} of files but '{}' has {} free: free some space, write elsewhere with --output, or use fewer nodes",
        crate::run::map::size(*needed),
        folder.display(),
        crate::run::map::size(*available)
    )]
    DiskFull {
        folder: PathBuf,
        needed: u64,
        available: u64,
    },
    /// An existing output.
    #[error(transparent)]
    Folder(FolderError),
    #[error("writing '{path}': {cause}")]
    Write { path: PathBuf, cause: String },
    /// Stopped on request (Ctrl-C, SIGTERM) between two slabs: nothing is written.
    #[error(
        "stopped after {nodes} of {total} nodes: an atlas keeps no checkpoint, so nothing was written; run it again to make it"
    )]
    Stopped { nodes: u64, total: u64 },
}

impl From<FolderError> for AtlasError {
    fn from(error: FolderError) -> AtlasError {
        match error {
            FolderError::Io { path, cause } => AtlasError::Write {
                path,
                cause: cause.to_string(),
            },
            refusal => AtlasError::Folder(refusal),
        }
    }
}

/// What an atlas run needs.
pub struct AtlasJob<'a> {
    pub robot: &'a Robot,
    pub mode: WorkingMode,
    pub settings: MetricSettings,
    pub sampler: &'a Sampler,
    pub tolerances: Tolerances,
}

/// Node bits: reachable, det_jx ≥ 0, ti_j ≥ 0 (bits 0..6).
pub(super) const REACHABLE: u8 = 0x80;
pub(super) const DET_POSITIVE: u8 = 0x40;

/// The sign side of a quantity for crossings: not negative. Both zeros are on the same
/// side (−0 and +0 are one value, never a sign change), and NaN keeps the side its sign
/// bit gave before.
pub(super) fn not_negative(x: f64) -> bool {
    x >= 0.0 || (x.is_nan() && x.is_sign_positive())
}

pub(super) fn node_bits(result: &PoseResult) -> u8 {
    match result {
        Err(_) => 0,
        Ok(m) => {
            let mut bits = REACHABLE;
            if not_negative(m.det_jx) {
                bits |= DET_POSITIVE;
            }
            for j in 0..CHAINS {
                if not_negative(m.ti[j]) {
                    bits |= 1 << j;
                }
            }
            bits
        }
    }
}

/// One near-singular node, for `atlas-band.csv`.
#[derive(Debug, Clone)]
pub struct BandNode {
    pub node: u64,
    pub pose: Pose,
    pub det_jx_n: f64,
    pub ti_min_abs: f64,
    pub cond: f64,
    pub flags: [bool; 3],
}

pub(super) fn ti_min_abs(ti: &[f64; CHAINS]) -> f64 {
    ti.iter().fold(f64::INFINITY, |m, t| m.min(t.abs()))
}

/// What is refined on an edge.
#[derive(Debug, Clone, Copy)]
pub(super) enum Task {
    Det,
    Ti(usize),
    Boundary { reachable_at_node: bool },
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot with two coincident chains gave det_jx = ±0 at every node, and the atlas
    /// reported type II crossings between −0 and +0.
    #[test]
    fn minus_and_plus_zero_are_on_the_same_side() {
        let robot = crate::robot::presets::preset("paper").unwrap();
        let pose = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
        let settings = MetricSettings::for_robot(&robot);
        let mut m = crate::metrics::evaluate(&robot, &pose, robot.mode, &settings).unwrap();
        let mut bits = |det: f64, ti: f64| {
            m.det_jx = det;
            m.ti[2] = ti;
            node_bits(&Ok(m))
        };
        assert_eq!(bits(-0.0, -0.0), bits(0.0, 0.0));
        assert_eq!(bits(-0.0, 0.0), bits(1e-300, 1e-300));
        assert_ne!(
            bits(-1e-300, 0.5),
            bits(0.0, 0.5),
            "a true sign change stays one"
        );
        assert_ne!(
            bits(0.5, -1e-300),
            bits(0.5, -0.0),
            "a true sign change stays one"
        );
    }
}
