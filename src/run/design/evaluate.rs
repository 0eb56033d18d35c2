//! One candidate design judged: its robot built from the design study, its task map
//! evaluated in memory exactly as `hexamap map` would evaluate the task study, its
//! regular workspace found by bisection, and every quantity and constraint margin of the
//! study computed from them.

use crate::input::design_study::{Aggregate, DesignStudy, Quantity};
use crate::input::study::{Study, grid_shape_of};
use crate::output::chunk::{Chunk, ChunkSink};
use crate::output::columns::map_table;
use crate::robot::Robot;
use crate::run::summary::Summary;
use crate::run::sweep::Sweep;
use crate::sampling::Sampler;
use crate::units::to_mm;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Violation of a candidate whose robot file is refused: worse than any built one.
pub const UNBUILDABLE: f64 = 1e6;
/// Violation of a candidate that breaks a relation between variables (not built), plus
/// how far it is from meeting them.
pub const RELATION_BROKEN: f64 = 1e4;
/// The most a bound adds to the violation (a NaN figure adds it too).
const MOST_PER_BOUND: f64 = 1e3;

/// What one candidate came to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The study's figures ([`figures`]), NaN where a candidate has none.
    #[serde(with = "crate::optimise::serial::list")]
    pub figures: Vec<f64>,
    /// The sum of the constraints' relative margins by which it fails them; 0 feasible.
    #[serde(with = "crate::optimise::serial")]
    pub violation: f64,
    /// Why it was not evaluated (a relation, the robot file's refusal); empty when it was.
    pub why: String,
    /// Poses evaluated for it: its task map's and its regular workspace's.
    #[serde(default)]
    pub poses: u64,
}

/// The quantities a design study reports of every candidate, in designs.csv's order:
/// the objectives', then the constraints' (each once).
pub fn figures(study: &DesignStudy) -> Vec<Quantity> {
    let mut out: Vec<Quantity> = Vec::new();
    let quantities = study
        .objectives
        .iter()
        .map(|o| &o.quantity)
        .chain(study.bounds.iter().map(|b| &b.quantity));
    for q in quantities {
        if !out.contains(q) {
            out.push(q.clone());
        }
    }
    out
}

/// Judges the design `values` of `study`; `quantities` = [`figures`]`(study)`.
pub fn evaluate(study: &DesignStudy, quantities: &[Quantity], values: &[f64]) -> Evaluation {
    let not_built = |violation: f64, why: String| Evaluation {
        figures: vec![f64::NAN; quantities.len()],
        violation,
        why,
        poses: 0,
    };
    let broken: Vec<_> = study
        .relations
        .iter()
        .filter(|r| r.excess(values) > 0.0)
        .collect();
    if !broken.is_empty() {
        let excess: f64 = broken.iter().map(|r| r.excess(values)).sum();
        let texts: Vec<&str> = broken.iter().map(|r| r.text.as_str()).collect();
        return not_built(
            RELATION_BROKEN + excess.min(RELATION_BROKEN / 10.0),
            format!("breaks {}", texts.join(" and ")),
        );
    }
    let task = match study.task_study(values) {
        Ok(task) => task,
        Err(e) => return not_built(UNBUILDABLE, format!("not a valid robot: {}", e.message)),
    };
    let columns = columns_of(quantities.iter());
    let on_task = MapFigures::of(&task, &columns);
    let mut poses = on_task.poses;
    let workspace_side = quantities.contains(&Quantity::WorkspaceMm).then(|| {
        let (side, cube_poses) = workspace_side(study, &task, values);
        poses += cube_poses;
        side
    });
    let figures: Vec<f64> = quantities
        .iter()
        .map(|q| match q {
            Quantity::WorkspaceMm => workspace_side.unwrap_or(f64::NAN),
            Quantity::FootprintMm => footprint_mm(&task.robot),
            Quantity::MovingMassKg => moving_mass_kg(&task.robot),
            other => on_task.value(other, &columns),
        })
        .collect();
    let violation = study
        .bounds
        .iter()
        .map(|b| {
            let k = quantities
                .iter()
                .position(|q| *q == b.quantity)
                .expect("a figure");
            shortfall(figures[k], b.at_most, b.at_least)
        })
        .sum();
    Evaluation {
        figures,
        violation,
        why: String::new(),
        poses,
    }
}

/// How far `value` is outside its bound, relative to the bound (to 1 where it is 0);
/// [`MOST_PER_BOUND`] at most, and for NaN.
fn shortfall(value: f64, at_most: Option<f64>, at_least: Option<f64>) -> f64 {
    let excess = match (at_most, at_least) {
        (Some(b), _) => (value - b) / scale(b),
        (_, Some(b)) => (b - value) / scale(b),
        _ => 0.0,
    };
    if excess.is_nan() {
        MOST_PER_BOUND
    } else {
        excess.clamp(0.0, MOST_PER_BOUND)
    }
}

fn scale(bound: f64) -> f64 {
    if bound == 0.0 { 1.0 } else { bound.abs() }
}

/// The map columns the quantities aggregate, each once.
fn columns_of<'a>(quantities: impl Iterator<Item = &'a Quantity>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for q in quantities {
        if let Quantity::Column { column, .. } = q
            && !out.contains(column)
        {
            out.push(column.clone());
        }
    }
    out
}

/// The figures of one map of a design: its summary and the min, max and mean of the
/// columns the study reads.
struct MapFigures {
    summary: Summary,
    /// Poses evaluated (rows × orientations of a reduced map).
    poses: u64,
    /// Per column of `columns`: (min, max, sum, count) over the rows that have a value.
    columns: Vec<(f64, f64, f64, u64)>,
}

/// Rows a chunk of a design's map: small, so that one candidate's map spreads over the
/// workers too.
const POSES_A_CHUNK: usize = 256;

impl MapFigures {
    /// Evaluates `study`'s map in memory, reading `columns` of it.
    fn of(study: &Study, columns: &[String]) -> MapFigures {
        Self::of_sampler(study, &study.sampler, columns)
    }

    /// [`MapFigures::of`] the study with `sampler` in place of its own.
    fn of_sampler(study: &Study, sampler: &Sampler, columns: &[String]) -> MapFigures {
        let reduced = study.orientations.is_some();
        let chunk_size = match &study.orientations {
            Some(set) => POSES_A_CHUNK.div_ceil(set.len()).max(1),
            None => POSES_A_CHUNK,
        };
        let sweep = Sweep {
            robot: &study.robot,
            mode: study.mode,
            settings: &study.settings,
            source: sampler,
            chunk_size,
            orientations: study.orientations.as_ref(),
        };
        let chunks: Vec<Chunk> = (0..sweep.chunk_count())
            .into_par_iter()
            .map(|c| sweep.chunk(c))
            .collect();
        let table = map_table(reduced);
        let index: Vec<usize> = columns
            .iter()
            .map(|c| {
                let at = table.columns().iter().position(|col| col.name == *c);
                at.expect("a checked column")
            })
            .collect();
        let mut summary = Summary::new(grid_shape_of(sampler));
        let mut folds = vec![(f64::INFINITY, f64::NEG_INFINITY, 0.0, 0u64); columns.len()];
        let mut row = vec![0.0; table.columns().len()];
        // In row order on one thread: the figures do not depend on the thread count.
        for chunk in &chunks {
            summary
                .write(chunk, Vec::new())
                .expect("a summary in memory");
            if index.is_empty() {
                continue;
            }
            let rows = chunk.poses.len();
            for k in 0..rows {
                table.fill(chunk, k, &mut row);
                for (fold, &j) in folds.iter_mut().zip(&index) {
                    let v = row[j];
                    if !v.is_nan() {
                        fold.0 = fold.0.min(v);
                        fold.1 = fold.1.max(v);
                        fold.2 += v;
                        fold.3 += 1;
                    }
                }
            }
        }
        let per_row = study.orientations.as_ref().map_or(1, |o| o.len() as u64);
        MapFigures {
            poses: summary.rows() * per_row,
            summary,
            columns: folds,
        }
    }

    /// The value of a map quantity (`columns`: the columns [`MapFigures::of`] read).
    fn value(&self, q: &Quantity, columns: &[String]) -> f64 {
        let rows = self.summary.rows() as f64;
        match q {
            Quantity::Gci => self.summary.global_conditioning_index(),
            Quantity::ReachableShare => self.summary.fully_reachable_rows() as f64 / rows,
            Quantity::InBandShare(band) => self.summary.in_band_rows(band.index()) as f64 / rows,
            Quantity::Column { of, column } => {
                let k = columns
                    .iter()
                    .position(|c| c == column)
                    .expect("a read column");
                let (min, max, sum, count) = self.columns[k];
                match (count, of) {
                    (0, _) => f64::NAN,
                    (_, Aggregate::Min) => min,
                    (_, Aggregate::Max) => max,
                    (_, Aggregate::Mean) => sum / count as f64,
                }
            }
            _ => f64::NAN,
        }
    }

    /// Whether every pose bound of `study` holds on this map.
    fn meets(&self, study: &DesignStudy, columns: &[String]) -> bool {
        study
            .bounds
            .iter()
            .filter(|b| b.quantity.of_poses())
            .all(|b| shortfall(self.value(&b.quantity, columns), b.at_most, b.at_least) == 0.0)
    }
}

/// The side of the largest cube, centred on the z axis at the design's height, whose
/// grid (with the robot, orientations and metrics of the design's `task` study) meets
/// every pose constraint of the study (mm): the largest side the bisection
/// found to meet them, 0 when none did; and the poses evaluated for it. The bisection
/// assumes that a cube that fails has larger ones failing too.
pub fn workspace_side(study: &DesignStudy, task: &Study, values: &[f64]) -> (f64, u64) {
    let workspace = study.workspace.expect("a study with a [workspace]");
    let columns = columns_of(study.bounds.iter().map(|b| &b.quantity));
    let mut poses = 0;
    let mut meets = |side: f64| match study.workspace_grid(values, side) {
        Ok(cube) => {
            let figures = MapFigures::of_sampler(task, &cube, &columns);
            poses += figures.poses;
            figures.meets(study, &columns)
        }
        Err(_) => false,
    };
    if meets(workspace.max_mm) {
        return (workspace.max_mm, poses);
    }
    let (mut inside, mut outside) = (0.0, workspace.max_mm);
    while outside - inside > workspace.tolerance_mm {
        let side = 0.5 * (inside + outside);
        if meets(side) {
            inside = side;
        } else {
            outside = side;
        }
    }
    (inside, poses)
}

/// max over chains of |Ps_xy| + l (mm): the circle about the z axis that the arms sweep.
pub fn footprint_mm(robot: &Robot) -> f64 {
    let reach = robot
        .chains
        .iter()
        .map(|c| (c.ps.x * c.ps.x + c.ps.y * c.ps.y).sqrt() + c.l)
        .fold(0.0, f64::max);
    to_mm(reach)
}

/// Platform, payload, rods and arms (kg); NaN without a mass model.
pub fn moving_mass_kg(robot: &Robot) -> f64 {
    robot.mass.as_ref().map_or(f64::NAN, |m| {
        let chains: f64 =
            m.arms.iter().map(|a| a.mass).sum::<f64>() + m.rods.iter().map(|r| r.mass).sum::<f64>();
        m.carried().mass + chains
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bound_is_met_or_failed_by_its_relative_margin() {
        assert_eq!(shortfall(40.0, Some(50.0), None), 0.0);
        assert_eq!(shortfall(60.0, Some(50.0), None), 0.2);
        assert_eq!(shortfall(0.5, None, Some(1.0)), 0.5);
        assert_eq!(shortfall(2.0, None, Some(0.0)), 0.0);
        assert_eq!(shortfall(-2.0, None, Some(0.0)), 2.0);
        assert_eq!(shortfall(f64::NAN, None, Some(1.0)), MOST_PER_BOUND);
        assert_eq!(shortfall(1e300, Some(1.0), None), MOST_PER_BOUND);
    }

    #[test]
    fn the_paper_footprint_is_its_base_radius_plus_its_arm() {
        let robot = crate::robot::presets::preset("paper").unwrap();
        let c = &robot.chains[0];
        let expected = to_mm((c.ps.x.powi(2) + c.ps.y.powi(2)).sqrt() + c.l);
        assert_eq!(footprint_mm(&robot), expected);
        assert!(moving_mass_kg(&robot) > robot.mass.as_ref().unwrap().platform.mass);
    }
}
