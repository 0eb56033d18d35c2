//! Singularity atlas (hexa-model §4): every grid (or path) edge across which `det_jx`
//! changes sign (type II, parallel), a chain's `ti_j` changes sign (type I, serial, chain
//! j) or reachability changes (the workspace boundary), refined along the edge to a
//! tolerance in mm and degrees; type III where det_jx_n and some ti vanish together.
//!
//! Memory does not grow with the grid: node values are evaluated one slab at a time
//! (all nodes with the same index on the first, slowest axis), keeping two slabs; the
//! edges whose lower node lies in the older slab are then refined in parallel. Crossings
//! come out sorted by edge (lower node index, then axis, then II before I by chain), so
//! the files are the same for any thread count.
//!
//! Refinement works on the edge parameter t in [0, 1] (t = 0 at the lower node), with
//! the pose interpolated linearly in the six coordinates. Sign changes of det_jx and
//! ti_j are refined by the Illinois variant of regula falsi, which keeps the sign
//! bracket, with a bisection step whenever the bracket fails to halve in three steps;
//! the boundary by bisection on reachability. Both stop when the bracket is within the
//! tolerance in every coordinate that varies along the edge.

use crate::input::study::Tolerances;
use crate::kinematics::jacobian::jacobian_rows;
use crate::kinematics::limits::check_limits;
use crate::kinematics::{Pose, Unreachable, solve_chains};
use crate::linalg::lu::Lu6;
use crate::metrics::{MetricSettings, Metrics, PoseResult, evaluate, evaluate_batch};
use crate::output::columns::{Kind, Role, Table};
use crate::output::folder::{FolderError, OutputFolder};
use crate::output::hdf5::AttributeValue;
use crate::robot::{CHAINS, Robot, WorkingMode};
use crate::sampling::Sampler;
use crate::units::{to_deg, to_mm};
use rayon::prelude::*;
use serde_json::{Map, Value, json};
use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};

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
    /// (a hole in the edge): the pose is the last bracket's estimate.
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
    /// An existing output.
    #[error(transparent)]
    Folder(FolderError),
    #[error("writing '{path}': {cause}")]
    Write { path: PathBuf, cause: String },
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

/// Node bits: reachable, det_jx ≥ +0, ti_j ≥ +0 (bits 0..6).
const REACHABLE: u8 = 0x80;
const DET_POSITIVE: u8 = 0x40;

fn node_bits(result: &PoseResult) -> u8 {
    match result {
        Err(_) => 0,
        Ok(m) => {
            // The sign rule of the map summary: det_jx.signum() (+0 positive, -0 negative).
            let mut bits = REACHABLE;
            if m.det_jx.is_sign_positive() {
                bits |= DET_POSITIVE;
            }
            for j in 0..CHAINS {
                if m.ti[j].is_sign_positive() {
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

fn ti_min_abs(ti: &[f64; CHAINS]) -> f64 {
    ti.iter().fold(f64::INFINITY, |m, t| m.min(t.abs()))
}

/// What is refined on an edge.
#[derive(Debug, Clone, Copy)]
enum Task {
    Det,
    Ti(usize),
    Boundary { reachable_at_node: bool },
}

/// The quantities of the det/ti brackets, from the IK without limits (the determinant
/// and the transmission indices exist wherever the IK does).
fn probe(robot: &Robot, pose: &Pose, mode: WorkingMode, length: f64) -> Option<(f64, [f64; 6])> {
    let ik = solve_chains(robot, pose, mode).ok()?;
    let (rows, jq) = jacobian_rows(robot, &ik);
    let det = Lu6::<f64>::new(rows).determinant();
    let mut rods = 1.0;
    let mut ti = [0.0; CHAINS];
    for k in 0..CHAINS {
        let h = ik.h[k].norm();
        rods *= h;
        ti[k] = jq[k] / (ik.l[k].norm() * h);
    }
    Some((det / (rods * length * length * length), ti))
}

fn reachability(robot: &Robot, pose: &Pose, mode: WorkingMode) -> Result<(), Unreachable> {
    let ik = solve_chains(robot, pose, mode)?;
    check_limits(robot, &ik)
}

/// The edge from `a` to `b` (SI coordinates) at parameter t.
fn along(a: &[f64; 6], b: &[f64; 6], t: f64) -> Pose {
    if t <= 0.0 {
        return Pose::from_coordinates(*a);
    }
    if t >= 1.0 {
        return Pose::from_coordinates(*b);
    }
    Pose::from_coordinates(std::array::from_fn(|k| a[k] + t * (b[k] - a[k])))
}

/// The largest bracket width in t that keeps every coordinate within its tolerance.
fn parameter_tolerance(a: &[f64; 6], b: &[f64; 6], tol: Tolerances) -> f64 {
    let mut dt = 1.0f64;
    for k in 0..6 {
        let span = if k < 3 {
            to_mm((b[k] - a[k]).abs())
        } else {
            to_deg((b[k] - a[k]).abs())
        };
        let tolerance = if k < 3 { tol.mm } else { tol.deg };
        if span > 0.0 {
            dt = dt.min(tolerance / span);
        }
    }
    dt
}

/// Illinois regula falsi on f over [0, 1] with f(0) = fa and f(1) = fb of opposite
/// signs (by sign bit). Returns the root estimate and whether every probe existed.
fn illinois(f: impl Fn(f64) -> Option<f64>, fa: f64, fb: f64, dt: f64) -> (f64, bool) {
    let (mut a, mut b, mut fa, mut fb) = (0.0f64, 1.0f64, fa, fb);
    let positive_a = fa.is_sign_positive();
    let mut side = 0i8;
    let mut widths = [1.0f64; 3];
    let mut step = 0usize;
    let estimate = |a: f64, b: f64, fa: f64, fb: f64| {
        let t = (a * fb - b * fa) / (fb - fa);
        if t.is_finite() && t > a && t < b {
            t
        } else {
            0.5 * (a + b)
        }
    };
    while b - a > dt && step < 400 {
        let bisect = step >= 3 && (b - a) > 0.5 * widths[step % 3];
        widths[step % 3] = b - a;
        step += 1;
        let mut t = if bisect {
            0.5 * (a + b)
        } else {
            estimate(a, b, fa, fb)
        };
        // Keep the probe at least dt/2 inside: a root next to an end then closes the
        // bracket to dt in one step instead of creeping towards it.
        let margin = 0.5 * dt;
        t = t.clamp(a + margin, b - margin);
        let Some(ft) = f(t) else {
            return (t, false);
        };
        if ft == 0.0 {
            return (t, true);
        }
        if ft.is_sign_positive() == positive_a {
            a = t;
            fa = ft;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = t;
            fb = ft;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    (estimate(a, b, fa, fb), true)
}

/// |q| ≤ |dq/dt|·dt at t, by a central difference: q vanishes within the tolerance.
fn vanishes(q: impl Fn(f64) -> Option<f64>, t: f64, dt: f64) -> bool {
    let (Some(q0), Some(lo), Some(hi)) = (q(t), q((t - dt).max(0.0)), q((t + dt).min(1.0))) else {
        return false;
    };
    let span = (t + dt).min(1.0) - (t - dt).max(0.0);
    q0.abs() <= ((hi - lo) / span).abs() * dt
}

/// The excess of a limit on its unreachable side, named, in edge units.
fn excess(why: &Unreachable) -> (&'static str, f64) {
    match *why {
        Unreachable::NoSolution { excess, .. } => ("ik_excess_mm", to_mm(excess)),
        Unreachable::ActuatorLimit {
            theta, min, max, ..
        } => (
            "theta_excess_deg",
            to_deg(if theta < min {
                min - theta
            } else {
                theta - max
            }),
        ),
        Unreachable::ConeAtArm { angle, max, .. }
        | Unreachable::ConeAtPlatform { angle, max, .. } => {
            ("cone_excess_deg", to_deg(angle - max))
        }
        Unreachable::RodInterference {
            distance, diameter, ..
        } => ("rod_clearance_deficit_mm", to_mm(diameter - distance)),
    }
}

impl AtlasJob<'_> {
    /// The axes, their strides and the shape of the node array.
    fn layout(&self) -> (Vec<String>, Vec<usize>) {
        match self.sampler {
            Sampler::Grid(g) => (
                g.axes().iter().map(|a| a.name().to_string()).collect(),
                g.shape(),
            ),
            _ => (vec!["path".to_string()], vec![self.sampler.len() as usize]),
        }
    }

    fn refine(&self, node: u64, axis: usize, neighbour: u64, task: Task) -> Crossing {
        let a = self.sampler.pose(node).coordinates();
        let b = self.sampler.pose(neighbour).coordinates();
        let dt = parameter_tolerance(&a, &b, self.tolerances);
        let length = self.settings.length;
        let q = |t: f64| probe(self.robot, &along(&a, &b, t), self.mode, length);
        let metrics_at = |pose: &Pose| evaluate(self.robot, pose, self.mode, &self.settings).ok();
        match task {
            Task::Det | Task::Ti(_) => {
                let pick = |v: (f64, [f64; 6])| match task {
                    Task::Ti(j) => v.1[j],
                    _ => v.0,
                };
                // The end values: the same computation as the node's (same sign).
                let (fa, fb) = (q(0.0).map(pick), q(1.0).map(pick));
                let (t, converged) = match (fa, fb) {
                    (Some(fa), Some(fb)) => illinois(|t| q(t).map(pick), fa, fb, dt),
                    _ => (0.5, false),
                };
                let pose = along(&a, &b, t);
                let at = q(t);
                let (kind, chain, quantity, value) = match task {
                    Task::Ti(j) => {
                        let both = vanishes(|s| q(s).map(|v| v.0), t, dt);
                        (
                            if both {
                                CrossingType::Both
                            } else {
                                CrossingType::Serial
                            },
                            Some(j + 1),
                            format!("ti{}", j + 1),
                            at.map_or(f64::NAN, |v| v.1[j]),
                        )
                    }
                    _ => {
                        let both = (0..CHAINS).any(|j| vanishes(|s| q(s).map(|v| v.1[j]), t, dt));
                        (
                            if both {
                                CrossingType::Both
                            } else {
                                CrossingType::Parallel
                            },
                            None,
                            "det_jx_n".to_string(),
                            at.map_or(f64::NAN, |v| v.0),
                        )
                    }
                };
                Crossing {
                    node,
                    axis,
                    neighbour,
                    kind,
                    chain,
                    limit: None,
                    quantity,
                    value,
                    metrics: metrics_at(&pose),
                    pose,
                    converged,
                }
            }
            Task::Boundary { reachable_at_node } => {
                // Bisection on reachability: `inside` reachable, `outside` not.
                let (mut inside, mut outside) = if reachable_at_node {
                    (0.0f64, 1.0f64)
                } else {
                    (1.0, 0.0)
                };
                let mut why = reachability(self.robot, &along(&a, &b, outside), self.mode)
                    .expect_err("the unreachable end of a boundary edge");
                while (outside - inside).abs() > dt {
                    let t = 0.5 * (inside + outside);
                    match reachability(self.robot, &along(&a, &b, t), self.mode) {
                        Ok(()) => inside = t,
                        Err(w) => {
                            outside = t;
                            why = w;
                        }
                    }
                }
                let pose = along(&a, &b, inside);
                let (quantity, value) = excess(&why);
                Crossing {
                    node,
                    axis,
                    neighbour,
                    kind: CrossingType::Boundary,
                    chain: Some(why.chain()),
                    limit: Some(why.status()),
                    quantity: quantity.to_string(),
                    value,
                    metrics: metrics_at(&pose),
                    pose,
                    converged: true,
                }
            }
        }
    }

    /// Evaluates nodes `range` in parallel: their bits, and the near-singular ones.
    fn slab(&self, range: std::ops::Range<u64>) -> (Vec<u8>, u64, Vec<BandNode>) {
        const PIECE: u64 = 2048;
        let pieces = (range.end - range.start).div_ceil(PIECE);
        let th = self.settings.thresholds;
        let parts: Vec<(Vec<u8>, u64, Vec<BandNode>)> = (0..pieces)
            .into_par_iter()
            .map(|p| {
                let start = range.start + p * PIECE;
                let end = (start + PIECE).min(range.end);
                let poses: Vec<Pose> = (start..end).map(|i| self.sampler.pose(i)).collect();
                let mut results = Vec::new();
                evaluate_batch(self.robot, &poses, self.mode, &self.settings, &mut results);
                let bits: Vec<u8> = results.iter().map(node_bits).collect();
                let reachable = results.iter().filter(|r| r.is_ok()).count() as u64;
                let band = results
                    .iter()
                    .zip(&poses)
                    .enumerate()
                    .filter_map(|(k, (r, pose))| {
                        let m = r.as_ref().ok()?;
                        let ti = ti_min_abs(&m.ti);
                        let flags = [
                            m.det_jx_n.abs() < th.det_jx_n,
                            ti < th.ti,
                            m.cond > th.cond || m.cond.is_nan(),
                        ];
                        flags.iter().any(|f| *f).then_some(BandNode {
                            node: start + k as u64,
                            pose: *pose,
                            det_jx_n: m.det_jx_n,
                            ti_min_abs: ti,
                            cond: m.cond,
                            flags,
                        })
                    })
                    .collect();
                (bits, reachable, band)
            })
            .collect();
        let mut bits = Vec::with_capacity((range.end - range.start) as usize);
        let mut reachable = 0;
        let mut band = Vec::new();
        for (b, r, n) in parts {
            bits.extend(b);
            reachable += r;
            band.extend(n);
        }
        (bits, reachable, band)
    }

    /// Runs the atlas; `band_sink` receives the near-singular nodes in index order, one
    /// slab at a time; `progress` the number of nodes whose edges are refined.
    pub fn run(
        &self,
        mut band_sink: impl FnMut(&[BandNode]) -> std::io::Result<()>,
        progress: &mut (dyn FnMut(u64) + Send),
    ) -> Result<Atlas, std::io::Error> {
        let (axes, shape) = self.layout();
        let d = shape.len();
        let total = self.sampler.len();
        let mut strides = vec![1u64; d];
        for k in (0..d.saturating_sub(1)).rev() {
            strides[k] = strides[k + 1] * shape[k + 1] as u64;
        }
        // Slabs along the first axis when there are two or more; a line is one slab.
        let slab_len = if d >= 2 { strides[0] } else { total };
        let slabs = total / slab_len;
        let inner_axes = if d >= 2 { 1..d } else { 0..d };
        let mut atlas = Atlas {
            axes,
            shape: shape.clone(),
            crossings: Vec::new(),
            nodes: total,
            reachable: 0,
            edges: 0,
            band: BandCounts::default(),
            seconds_nodes: 0.0,
            seconds_refining: 0.0,
        };
        let mut previous: Option<Vec<u8>> = None;
        for s in 0..=slabs {
            let clock = std::time::Instant::now();
            let current = (s < slabs).then(|| {
                let (bits, reachable, band) = self.slab(s * slab_len..(s + 1) * slab_len);
                atlas.reachable += reachable;
                for n in &band {
                    atlas.band.det += u64::from(n.flags[0]);
                    atlas.band.ti += u64::from(n.flags[1]);
                    atlas.band.cond += u64::from(n.flags[2]);
                    atlas.band.any += 1;
                }
                (bits, band)
            });
            atlas.seconds_nodes += clock.elapsed().as_secs_f64();
            if let Some((_, band)) = &current {
                band_sink(band)?;
            }
            let clock = std::time::Instant::now();
            let Some(prev) = &previous else {
                previous = current.map(|c| c.0);
                continue;
            };
            // Edges whose lower node lies in the previous slab, sorted by node then axis.
            let base = (s - 1) * slab_len;
            let mut tasks = Vec::new();
            for (k, &bits) in prev.iter().enumerate() {
                let node = base + k as u64;
                let mut consider = |axis: usize, neighbour: u64, other: u8| {
                    atlas.edges += 1;
                    let (ra, rb) = (bits & REACHABLE != 0, other & REACHABLE != 0);
                    if ra && rb {
                        if (bits ^ other) & DET_POSITIVE != 0 {
                            tasks.push((node, axis, neighbour, Task::Det));
                        }
                        for j in 0..CHAINS {
                            if (bits ^ other) & (1 << j) != 0 {
                                tasks.push((node, axis, neighbour, Task::Ti(j)));
                            }
                        }
                    } else if ra != rb {
                        tasks.push((
                            node,
                            axis,
                            neighbour,
                            Task::Boundary {
                                reachable_at_node: ra,
                            },
                        ));
                    }
                };
                if d >= 2
                    && let Some((cur, _)) = &current
                {
                    consider(0, node + slab_len, cur[k]);
                }
                for axis in inner_axes.clone() {
                    let position = (node / strides[axis]) % shape[axis] as u64;
                    if position + 1 < shape[axis] as u64 {
                        let neighbour = node + strides[axis];
                        consider(axis, neighbour, prev[(neighbour - base) as usize]);
                    }
                }
            }
            let refined: Vec<Crossing> = tasks
                .par_iter()
                .map(|&(node, axis, neighbour, task)| self.refine(node, axis, neighbour, task))
                .collect();
            atlas.crossings.extend(refined);
            atlas.seconds_refining += clock.elapsed().as_secs_f64();
            progress(s * slab_len);
            previous = current.map(|c| c.0);
        }
        Ok(atlas)
    }
}

/// The columns of `atlas.csv` and `atlas.h5`: one row a crossing.
pub fn table() -> Table<Atlas> {
    use crate::output::columns::{named, numbered, pose_columns};
    let mut t: Table<Atlas> = Table::default();
    let (float, count, key) = (Kind::Float, Kind::Count, Role::Key);
    let text = |t: &mut Table<Atlas>, name: &str, value: fn(&Atlas, usize) -> &str| {
        t.text_column(name, "text", TEXT_WIDTH, key, move |a, i| {
            Cow::Borrowed(value(a, i))
        });
    };
    t.numbers(float, key, pose_columns(6), |a, i, o| {
        o.copy_from_slice(&a.crossings[i].pose.to_mm_deg())
    });
    text(&mut t, "type", |a, i| a.crossings[i].kind.name());
    t.numbers(count, key, named(&["chain"], "1"), |a, i, o| {
        let c = &a.crossings[i];
        o[0] = match c.kind {
            CrossingType::Boundary => f64::NAN,
            _ => c.chain.map_or(f64::NAN, |j| j as f64),
        }
    });
    text(&mut t, "limit", |a, i| {
        a.crossings[i].limit.as_deref().unwrap_or("")
    });
    text(&mut t, "quantity", |a, i| &a.crossings[i].quantity);
    let value = vec![("value".to_string(), "mm, deg or 1, as `quantity` says")];
    t.numbers(float, key, value, |a, i, o| o[0] = a.crossings[i].value);
    t.numbers(count, key, named(&["node"], "1"), |a, i, o| {
        o[0] = a.crossings[i].node as f64
    });
    text(&mut t, "axis", |a, i| &a.axes[a.crossings[i].axis]);
    t.numbers(
        count,
        key,
        named(&["neighbour", "converged"], "1"),
        |a, i, o| {
            let c = &a.crossings[i];
            o.copy_from_slice(&[c.neighbour as f64, f64::from(u8::from(c.converged))])
        },
    );
    // The metrics at the refined point, where it has them.
    let metrics = |t: &mut Table<Atlas>, kind, columns, value: fn(&Metrics, &mut [f64])| {
        t.numbers(
            kind,
            key,
            columns,
            move |a: &Atlas, i, o: &mut [f64]| match &a.crossings[i].metrics {
                Some(m) => value(m, o),
                None => o.fill(f64::NAN),
            },
        );
    };
    let singular = vec![
        ("det_jx".to_string(), "m^9"),
        ("det_jx_n".to_string(), "1"),
        ("ti_min_abs".to_string(), "1"),
        ("cond".to_string(), "1"),
        ("fe_min".to_string(), "N per N·m"),
    ];
    metrics(&mut t, float, singular, |m, o| {
        o.copy_from_slice(&[m.det_jx, m.det_jx_n, ti_min_abs(&m.ti), m.cond, m.fe[0]])
    });
    metrics(&mut t, count, named(&["in_band"], "1"), |m, o| {
        o[0] = f64::from(u8::from(m.in_band))
    });
    metrics(
        &mut t,
        float,
        numbered("theta", CHAINS, "_deg", "deg"),
        |m, o| o.copy_from_slice(&m.theta.map(to_deg)),
    );
    metrics(&mut t, float, numbered("ti", CHAINS, "", "1"), |m, o| {
        o.copy_from_slice(&m.ti)
    });
    t
}

/// Bytes of the atlas's text cells in HDF5.
const TEXT_WIDTH: usize = 24;

/// `atlas.csv`: a header of the [`table`]'s columns, one row a crossing, empty cells
/// where a value does not exist, floats in their shortest round-trip form.
pub fn csv_text(atlas: &Atlas) -> String {
    let mut bytes = Vec::new();
    crate::output::csv::write_table(&mut bytes, &table(), atlas, atlas.crossings.len())
        .expect("writing to memory");
    String::from_utf8(bytes).expect("the CSV writer writes UTF-8")
}

/// The columns of `atlas-band.csv`: one row a near-singular node.
pub fn band_table() -> Table<[BandNode]> {
    use crate::output::columns::{named, pose_columns};
    let mut t: Table<[BandNode]> = Table::default();
    let key = Role::Key;
    t.numbers(Kind::Count, key, named(&["node"], "1"), |n, i, o| {
        o[0] = n[i].node as f64
    });
    t.numbers(Kind::Float, key, pose_columns(6), |n, i, o| {
        o.copy_from_slice(&n[i].pose.to_mm_deg())
    });
    let values = named(&["det_jx_n", "ti_min_abs", "cond"], "1");
    t.numbers(Kind::Float, key, values, |n, i, o| {
        o.copy_from_slice(&[n[i].det_jx_n, n[i].ti_min_abs, n[i].cond])
    });
    let flags = named(&["near_det", "near_ti", "near_cond"], "1");
    t.numbers(Kind::Flag, key, flags, |n, i, o| {
        o.copy_from_slice(&n[i].flags.map(|f| f64::from(u8::from(f))))
    });
    t
}

/// The header of `atlas-band.csv` (the [`band_table`]'s names: tested).
pub const BAND_HEADER: &str = "node,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,det_jx_n,ti_min_abs,cond,near_det,near_ti,near_cond\n";

/// The header of `atlas-band.csv`, from the [`band_table`].
pub fn band_header() -> String {
    let table = band_table();
    crate::output::csv::header(&table, &crate::output::csv::all_columns(&table))
}

/// Rows of `atlas-band.csv` for `nodes`.
pub fn band_rows(nodes: &[BandNode]) -> String {
    let table = band_table();
    let mut bytes = Vec::new();
    let columns = crate::output::csv::all_columns(&table);
    crate::output::csv::push_rows(&mut bytes, &table, nodes, nodes.len(), &columns);
    String::from_utf8(bytes).expect("the CSV writer writes UTF-8")
}

/// Writes `atlas.h5`: one dataset per column of the [`table`] (f64 with NaN for an empty
/// cell; u64 for `chain`, `node`, `neighbour`, `converged`, `in_band`, with 0 for an
/// empty cell; 24-byte ASCII text), each with `units`.
pub fn write_hdf5(
    atlas: &Atlas,
    path: &Path,
    attributes: &[(&str, AttributeValue)],
) -> hdf5::Result<()> {
    let rows = atlas.crossings.len();
    crate::output::hdf5::write_table(path, &table(), atlas, rows, attributes)
}

/// `atlas-summary.json`.
pub fn summary_json(atlas: &Atlas, job: &AtlasJob, study_name: &str) -> Value {
    let mut per_type = Map::new();
    for t in ["II", "I", "III", "boundary"] {
        per_type.insert(t.into(), json!(0u64));
    }
    let mut per_chain = Map::new();
    let mut per_limit: std::collections::BTreeMap<String, u64> = Default::default();
    let mut per_status: std::collections::BTreeMap<String, u64> = Default::default();
    let mut det_edges = 0u64;
    let mut not_converged = 0u64;
    for c in &atlas.crossings {
        let entry = per_type.get_mut(c.kind.name()).expect("a type");
        *entry = json!(entry.as_u64().unwrap_or(0) + 1);
        if c.quantity == "det_jx_n" {
            det_edges += 1;
        }
        not_converged += u64::from(!c.converged);
        if c.kind == CrossingType::Serial
            && let Some(j) = c.chain
        {
            let e = per_chain.entry(j.to_string()).or_insert(json!(0u64));
            *e = json!(e.as_u64().unwrap_or(0) + 1);
        }
        if let Some(limit) = &c.limit {
            let family = limit.rsplit_once("_chain").map_or_else(
                || limit.split("_").take(2).collect::<Vec<_>>().join("_"),
                |(f, _)| f.to_string(),
            );
            *per_limit.entry(family).or_default() += 1;
            *per_status.entry(limit.clone()).or_default() += 1;
        }
    }
    let th = job.settings.thresholds;
    json!({
        "study": study_name,
        "robot": job.robot.name,
        "working_mode": job.mode.name(),
        "sampler": job.sampler.kind(),
        "axes": atlas.axes,
        "shape": atlas.shape,
        "nodes": atlas.nodes,
        "reachable_nodes": atlas.reachable,
        "edges_examined": atlas.edges,
        "crossings": atlas.crossings.len(),
        "per_type": per_type,
        "det_jx_sign_change_edges": det_edges,
        "type_I_per_chain": per_chain,
        "boundary_per_limit": per_limit,
        "boundary_per_status": per_status,
        "not_converged": not_converged,
        "tolerance_mm": job.tolerances.mm,
        "tolerance_deg": job.tolerances.deg,
        "near_singular": {
            "det_jx_n_below": th.det_jx_n,
            "ti_min_abs_below": th.ti,
            "cond_above": th.cond,
            "nodes_det": atlas.band.det,
            "nodes_ti": atlas.band.ti,
            "nodes_cond": atlas.band.cond,
            "nodes_any": atlas.band.any,
        },
        "hexamap_version": env!("CARGO_PKG_VERSION"),
    })
}

/// Options of [`run_study`].
#[derive(Debug, Clone, Default)]
pub struct AtlasOptions {
    pub folder: Option<PathBuf>,
    pub threads: Option<usize>,
    pub formats: Option<Vec<crate::output::format::Format>>,
    pub force: bool,
}

/// The files an atlas of `study` writes into `folder`.
pub fn outputs(folder: &Path, hdf5: bool) -> Vec<PathBuf> {
    let mut files = vec![
        folder.join("atlas.csv"),
        folder.join("atlas-band.csv"),
        folder.join("atlas-summary.json"),
    ];
    if hdf5 {
        files.push(folder.join("atlas.h5"));
    }
    files
}

/// Runs the atlas of `study` and writes its files (under temporary names, renamed when
/// complete), telling `progress` the nodes done. Returns the atlas, its summary and the
/// files written.
pub fn run_study(
    study: &crate::input::study::Study,
    options: &AtlasOptions,
    progress: &mut (dyn FnMut(u64) + Send),
) -> Result<(Atlas, Value, Vec<PathBuf>), AtlasError> {
    if !matches!(study.sampler, Sampler::Grid(_) | Sampler::Path(_)) {
        return Err(AtlasError::Sampler {
            kind: study.sampler.kind(),
        });
    }
    if study.orientations.is_some() {
        return Err(AtlasError::Reduced);
    }
    let folder = options
        .folder
        .clone()
        .unwrap_or_else(|| study.folder.clone());
    let formats = options.formats.as_ref().unwrap_or(&study.formats);
    let hdf5 = formats.contains(&crate::output::format::Format::Hdf5);
    let files = outputs(&folder, hdf5);
    OutputFolder::refuse_existing(&files, options.force)?;
    let write_error = |path: &Path| {
        let path = path.to_path_buf();
        move |e: std::io::Error| AtlasError::Write {
            path,
            cause: e.to_string(),
        }
    };
    OutputFolder::new(&folder).create()?;
    let job = AtlasJob {
        robot: &study.robot,
        mode: study.mode,
        // The atlas reads kinematic metrics only: a map study's [dynamics] would cost
        // Newton-Euler runs at every node for nothing.
        settings: MetricSettings {
            dynamics: None,
            ..study.settings
        },
        sampler: &study.sampler,
        tolerances: study.atlas,
    };
    let threads = options
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| AtlasError::Write {
            path: folder.clone(),
            cause: format!("starting {threads} threads: {e}"),
        })?;
    let band_path = folder.join("atlas-band.csv");
    let band_partial = OutputFolder::temporary(&band_path);
    let mut band_file = std::io::BufWriter::new(
        std::fs::File::create(&band_partial).map_err(write_error(&band_path))?,
    );
    band_file
        .write_all(BAND_HEADER.as_bytes())
        .map_err(write_error(&band_path))?;
    let atlas = pool
        .install(|| {
            job.run(
                |nodes| band_file.write_all(band_rows(nodes).as_bytes()),
                progress,
            )
        })
        .map_err(write_error(&band_path))?;
    band_file
        .into_inner()
        .map_err(|e| write_error(&band_path)(e.into_error()))?
        .sync_all()
        .map_err(write_error(&band_path))?;
    let summary = summary_json(&atlas, &job, &study.name);
    let write = |path: &Path, text: &str| -> Result<(), AtlasError> {
        std::fs::write(OutputFolder::temporary(path), text).map_err(write_error(path))
    };
    let csv_path = folder.join("atlas.csv");
    write(&csv_path, &csv_text(&atlas))?;
    let summary_path = folder.join("atlas-summary.json");
    let mut summary_text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    summary_text.push('\n');
    write(&summary_path, &summary_text)?;
    if hdf5 {
        let path = folder.join("atlas.h5");
        use AttributeValue::{Integer, Number, Numbers, Text};
        let count = |kind: &str| Integer(summary["per_type"][kind].as_u64().unwrap_or(0));
        let attributes = [
            ("study_toml", Text(study.text.clone())),
            ("robot", Text(study.robot.name.clone())),
            (
                "robot_toml",
                Text(crate::output::robot_show::to_toml(&study.robot)),
            ),
            ("working_mode", Text(study.mode.name().to_string())),
            ("axes", Text(atlas.axes.join(","))),
            ("characteristic_length_m", Number(study.settings.length)),
            (
                "band",
                Numbers(vec![study.settings.band.low, study.settings.band.high]),
            ),
            ("tolerance_mm", Number(study.atlas.mm)),
            ("tolerance_deg", Number(study.atlas.deg)),
            ("crossing_count", Integer(atlas.crossings.len() as u64)),
            ("type_II_count", count("II")),
            ("type_I_count", count("I")),
            ("type_III_count", count("III")),
            ("boundary_count", count("boundary")),
            (
                "hexamap_version",
                Text(env!("CARGO_PKG_VERSION").to_string()),
            ),
            (
                "git_revision",
                Text(env!("HEXAMAP_GIT_REVISION").to_string()),
            ),
        ];
        write_hdf5(&atlas, &OutputFolder::temporary(&path), &attributes).map_err(|e| {
            AtlasError::Write {
                path: path.clone(),
                cause: e.to_string(),
            }
        })?;
    }
    for file in &files {
        OutputFolder::put_in_place(file)?;
    }
    Ok((atlas, summary, files))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The root estimate lies within `dt` of the true root, whatever the shape: smooth,
    /// flat on one side (regula falsi's slow case), a root next to an end, a jump.
    /// The band file's header constant is the band table's names.
    #[test]
    fn the_band_header_is_the_band_table() {
        assert_eq!(band_header(), BAND_HEADER);
    }

    #[test]
    fn illinois_keeps_the_bracket_and_reaches_the_tolerance() {
        let dt = 1e-9;
        type Case = (f64, fn(f64) -> f64);
        let cases: [Case; 5] = [
            (0.3, |t| t - 0.3),
            (0.7, |t| (t - 0.7).powi(3) * 1e6),
            (1e-12, |t| (t - 1e-12).exp_m1()),
            (0.999_999_999_9, |t| {
                (t - 0.999_999_999_9) * (1.0 + 1e8 * t * t)
            }),
            (0.25, |t| if t < 0.25 { -1.0 } else { 2.0 }),
        ];
        for (root, f) in cases {
            let calls = std::cell::Cell::new(0);
            let (t, ok) = illinois(
                |t| {
                    calls.set(calls.get() + 1);
                    Some(f(t))
                },
                f(0.0),
                f(1.0),
                dt,
            );
            assert!(ok);
            assert!((t - root).abs() <= dt, "root {root}: got {t}");
            assert!(calls.get() <= 100, "root {root}: {} probes", calls.get());
        }
        // A probe without a value stops it, reported as not converged.
        let (_, ok) = illinois(|t| (t < 0.4).then_some(t - 0.5), -0.5, 0.5, dt);
        assert!(!ok);
    }

    #[test]
    fn the_parameter_tolerance_holds_in_every_coordinate() {
        let tol = Tolerances {
            mm: 1e-6,
            deg: 1e-3,
        };
        let a = [0.0; 6];
        // 30 mm along x: 1e-6 / 30 of the edge.
        let b = [0.03, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert!((parameter_tolerance(&a, &b, tol) - 1e-6 / 30.0).abs() < 1e-18);
        // 2 deg of roll and 1 mm of z: the tighter one wins.
        let b = [0.0, 0.0, 0.001, 2f64.to_radians(), 0.0, 0.0];
        assert!((parameter_tolerance(&a, &b, tol) - 1e-6).abs() < 1e-15);
    }

    #[test]
    fn a_quantity_vanishes_within_its_slope_times_the_step() {
        assert!(vanishes(|t| Some(t - 0.5), 0.5 + 1e-10, 1e-9));
        assert!(!vanishes(|t| Some(t - 0.5), 0.5 + 1e-8, 1e-9));
        assert!(!vanishes(|t| Some(1.0 + t), 0.5, 1e-9));
    }
}
