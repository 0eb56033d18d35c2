//! The pictures every run leaves in its output folder (unless `--no-plots`), and its
//! `report.html`.
//!
//! - a map of a grid study with two or more axes: heatmaps of a dynamic map's torques,
//!   then `cond` (log), `det_jx_n`, `fe_min` and the in-band flags on the slice with the
//!   most reachable cells (nearest 0 among those within 2 % of the most; the metrics the
//!   study wrote; a reduced map: `reachable_fraction` and the in-band fractions on the
//!   middle slice); a slice with one value everywhere gets a note instead of a picture;
//! - an atlas of a grid study: `det_jx_n` on the slice with the most refined crossings,
//!   evaluated there from the study, with the crossings on it marked by type;
//! - a path study: [`path_pictures`], where the paper's Fig. 3 pictures go; its report,
//!   and an atlas report of a path study, say where along the path det_jx changes sign.

use super::Picture;
use super::data::{AtlasPoint, Axis, COORDINATES, GridMap, read_atlas};
use super::heatmap::{Heatmap, Slice, SliceRequest, log_by_default};
use super::{PlotError, Size, render};
use crate::input::study::Study;
use crate::kinematics::Pose;
use crate::metrics::{MetricSettings, evaluate};
use crate::sampling::Sampler;
use std::path::{Path, PathBuf};

/// What the default pictures of a run are: the pictures and the report.
#[derive(Debug, Clone, Default)]
pub struct RunPictures {
    pub pictures: Vec<Picture>,
    pub report: Option<PathBuf>,
    /// Why a picture was not drawn, or what was assumed.
    pub notes: Vec<String>,
}

/// The metrics drawn for a (not reduced) grid map, in order. The subspace bands too: on
/// the `paper` preset the full band fails almost everywhere (docs/model.md#band) while the
/// translational and rotational ones show where the robot is well conditioned.
pub const MAP_METRICS: [&str; 6] = [
    "cond",
    "det_jx_n",
    "fe_min",
    "in_band",
    "in_band_t",
    "in_band_r",
];

/// The torque metrics of a dynamic map, drawn first when the map has them: a study that
/// asks for them is about them.
pub const DYNAMIC_METRICS: [&str; 2] = ["tau_hold_max_nm", "tau_accel_max_nm"];

/// The metrics drawn for a reduced map, in order: where the orientation set is reached at
/// all (the dexterous workspace), then in band (whole and per subspace), and the worst
/// torques when the study asked for them.
pub const REDUCED_METRICS: [&str; 4] = [
    "reachable_fraction",
    "in_band_fraction",
    "in_band_t_fraction",
    "in_band_r_fraction",
];

/// The worst torques of a reduced dynamic map, drawn first when it has them.
pub const REDUCED_DYNAMIC_METRICS: [&str; 2] = ["tau_hold_max_max_nm", "tau_accel_max_max_nm"];

/// Maps with more cells than this get no default pictures (each picture reads whole
/// columns: 400 MB of f64 at this size); `hexamap plot` still draws them.
pub const MAX_DEFAULT_CELLS: usize = 50_000_000;

/// The metrics whose pictures a grid map gets, in order, with a note naming the usual
/// ones the study did not write: a dynamic map's torques first, then [`MAP_METRICS`]
/// (a reduced map: [`REDUCED_DYNAMIC_METRICS`], then [`REDUCED_METRICS`]), those the map
/// has.
pub fn picture_metrics(map: &GridMap) -> (Vec<&'static str>, Option<String>) {
    let (dynamic, usual): (&[&'static str], &[&'static str]) = if map.reduced {
        (&REDUCED_DYNAMIC_METRICS, &REDUCED_METRICS)
    } else {
        (&DYNAMIC_METRICS, &MAP_METRICS)
    };
    let has = |m: &&str| map.columns.iter().any(|c| c == m);
    let mut metrics: Vec<&'static str> = dynamic.iter().copied().filter(has).collect();
    metrics.extend(usual.iter().copied().filter(has));
    let missing: Vec<&str> = usual.iter().copied().filter(|m| !has(m)).collect();
    let note = (!missing.is_empty()).then(|| {
        format!(
            "no picture of {}: the study did not write {}",
            missing.join(", "),
            if missing.len() == 1 { "it" } else { "them" }
        )
    });
    (metrics, note)
}

/// Why a slice is not worth a picture: it has no value, or one value everywhere (a flag
/// that is 0 on every reachable cell says so in a sentence better than in one colour).
pub fn constant_slice(slice: &Slice) -> Option<String> {
    let mut finite = slice.values.iter().copied().filter(|v| v.is_finite());
    let where_ = if slice.fixed.is_empty() {
        String::new()
    } else {
        let at: Vec<String> = slice
            .fixed
            .iter()
            .map(|(n, v)| {
                let unit = if ["x", "y", "z"].contains(&n.as_str()) {
                    "mm"
                } else {
                    "deg"
                };
                format!("{n} = {} {unit}", super::colour::coordinate_text(*v))
            })
            .collect();
        format!(" at {}", at.join(", "))
    };
    let Some(first) = finite.next() else {
        return Some(format!(
            "no picture of {}: no reachable cell on the slice{where_}",
            slice.metric
        ));
    };
    finite.all(|v| v == first).then(|| {
        format!(
            "no picture of {}: it is {} at every reachable cell of the slice{where_}",
            slice.metric,
            super::colour::short_number(first)
        )
    })
}

/// Default pictures and report of a finished `hexamap map` run written into `folder`.
pub fn map_pictures(folder: &Path, study: &Study) -> Result<RunPictures, PlotError> {
    let mut out = RunPictures::default();
    let mut findings = Vec::new();
    match &study.sampler {
        Sampler::Grid(grid) if grid.axes().len() >= 2 => {
            let map = GridMap::open(folder)?;
            let metrics: Vec<&str> = if map.cells() > MAX_DEFAULT_CELLS {
                out.notes.push(format!(
                    "no default pictures of {} cells (more than {MAX_DEFAULT_CELLS}): draw slices with `hexamap plot`",
                    map.cells()
                ));
                Vec::new()
            } else {
                let (metrics, note) = picture_metrics(&map);
                out.notes.extend(note);
                metrics
            };
            let at = if map.reduced {
                middle_values(&map.axes)
            } else {
                Vec::new()
            };
            for metric in metrics {
                let request = SliceRequest {
                    metric: metric.to_string(),
                    axes: None,
                    at: at.clone(),
                };
                let slice = Slice::cut(&map, &request)?;
                if let Some(note) = constant_slice(&slice) {
                    out.notes.push(note);
                    continue;
                }
                let path = folder.join(format!("{metric}-{}-{}.png", slice.x.name, slice.y.name));
                let heatmap = Heatmap::new(slice, log_by_default(metric), &[])?;
                render(&heatmap, &path, Size::default())?;
                let mut caption = heatmap.title.clone();
                if heatmap.clipped != (0, 0) {
                    caption = format!("{caption}; {}", heatmap.range_text());
                }
                out.pictures.push(Picture { path, caption });
            }
        }
        Sampler::Path(_) => {
            let (pictures, lines) = path_pictures(folder, study)?;
            out.pictures.extend(pictures);
            findings.extend(lines);
        }
        _ => out.notes.push(format!(
            "no default pictures for a {} sampler (a grid or a path study has them)",
            study.sampler.kind()
        )),
    }
    let summary = read_json(&folder.join("summary.json"))?;
    findings.extend(out.notes.iter().cloned());
    out.report = Some(super::report::write_report(
        &folder.join("report.html"),
        &format!("hexamap map: {}", study.name),
        study.description.as_deref(),
        &summary,
        &out.pictures,
        &findings,
    )?);
    Ok(out)
}

/// The pictures of a path study (the paper's Fig. 3: the robot with its force ellipsoids
/// and the semi-axes along the path), drawn by `plot::figure3`, and the report's lines
/// saying where along the path det_jx changes sign.
pub fn path_pictures(
    folder: &Path,
    study: &Study,
) -> Result<(Vec<Picture>, Vec<String>), PlotError> {
    super::figure3::path_pictures(folder, study)
}

/// Default pictures and report of a finished `hexamap atlas` run written into `folder`.
pub fn atlas_pictures(folder: &Path, study: &Study) -> Result<RunPictures, PlotError> {
    let mut out = RunPictures::default();
    let mut findings = Vec::new();
    let points = read_atlas(&folder.join("atlas.csv"))?;
    match &study.sampler {
        Sampler::Grid(grid) if grid.axes().len() >= 2 => {
            let axes: Vec<Axis> = grid
                .axes()
                .iter()
                .map(|a| Axis {
                    name: a.name().to_string(),
                    values: a
                        .values
                        .iter()
                        .map(|&v| to_edge_unit(a.name(), v))
                        .collect(),
                })
                .collect();
            let fixed_pose = Pose::from_coordinates(grid.fixed()).to_mm_deg();
            let slice = crossing_slice(&axes, fixed_pose, &points, study)?;
            let path = folder.join(format!("atlas-{}-{}.png", slice.x.name, slice.y.name));
            let heatmap = Heatmap::new(slice, false, &points)?;
            render(&heatmap, &path, Size::default())?;
            out.pictures.push(Picture {
                path,
                caption: format!(
                    "{} with the {} refined crossings on it",
                    heatmap.title,
                    heatmap.points.len()
                ),
            });
        }
        Sampler::Path(path) => {
            findings.extend(path_crossings(path, &points));
            out.notes
                .push("no atlas picture for a path study (its report lists the crossings)".into());
        }
        _ => out.notes.push(format!(
            "no atlas picture for a {} sampler",
            study.sampler.kind()
        )),
    }
    let summary = read_json(&folder.join("atlas-summary.json"))?;
    findings.extend(out.notes.iter().cloned());
    out.report = Some(super::report::write_report(
        &folder.join("atlas-report.html"),
        &format!("hexamap atlas: {}", study.name),
        study.description.as_deref(),
        &summary,
        &out.pictures,
        &findings,
    )?);
    Ok(out)
}

/// The default pictures of a dynamics run in `folder` (the torques, the joint forces) and
/// `dynamics-report.html` with them and the summary.
pub fn dynamics_pictures(
    folder: &Path,
    study: &crate::input::dynamics_study::DynamicsStudy,
) -> Result<RunPictures, PlotError> {
    let mut out = RunPictures {
        pictures: super::dynamics::run_pictures(folder)?,
        ..RunPictures::default()
    };
    let summary = read_json(&folder.join("dynamics-summary.json"))?;
    out.report = Some(super::report::write_report(
        &folder.join("dynamics-report.html"),
        &format!("hexamap dynamics: {}", study.name),
        study.description.as_deref(),
        &summary,
        &out.pictures,
        &[],
    )?);
    Ok(out)
}

/// The default pictures of a design run in `folder` (`plot::design`: the convergence, the
/// Pareto front with several objectives, the variables, the best robot at its task) and
/// `design-report.html` with them, the best design beside the start and the front. Reads
/// the run's files only (designs.csv, design-summary.json, pareto.csv, best.toml,
/// best-task.toml, design-study.toml); `study` gives the report its title and description.
pub fn design_pictures(
    folder: &Path,
    study: &crate::input::design_study::DesignStudy,
) -> Result<RunPictures, PlotError> {
    let run = super::design::DesignRun::read(folder)?;
    let (pictures, notes) = super::design_views::run_pictures(&run)?;
    let report = super::design_report::write_design_report(
        &folder.join(super::design::REPORT),
        &run,
        &format!("hexamap design: {}", study.name),
        study.description.as_deref(),
        &pictures,
        &notes,
    )?;
    Ok(RunPictures {
        pictures,
        report: Some(report),
        notes,
    })
}

/// Where along `path` the atlas's refined crossings lie, one sentence each: the type,
/// the path coordinate s (mm from the start position; a path that only turns is measured
/// in % of its length) and the pose.
pub fn path_crossings(path: &crate::sampling::Path, points: &[AtlasPoint]) -> Vec<String> {
    let start = path.start().to_mm_deg();
    let end = path.end().to_mm_deg();
    let length_mm = crate::units::to_mm(path.length());
    points
        .iter()
        .map(|p| {
            let s = if length_mm > 0.0 {
                let along: f64 = (0..3)
                    .map(|k| (p.pose[k] - start[k]) * (end[k] - start[k]))
                    .sum();
                format!("s = {} mm", short(along / length_mm))
            } else {
                let span: f64 = (0..6).map(|k| (end[k] - start[k]).powi(2)).sum();
                let along: f64 = (0..6)
                    .map(|k| (p.pose[k] - start[k]) * (end[k] - start[k]))
                    .sum();
                format!(
                    "{} % of the path",
                    short(100.0 * along / span.max(f64::MIN_POSITIVE))
                )
            };
            let pose: Vec<String> = p.pose.iter().map(|v| short(*v)).collect();
            format!(
                "{} at {s} along the path (pose {} mm, deg)",
                crossing_words(p.kind),
                pose.join(", ")
            )
        })
        .collect()
}

/// A number with at most 3 decimals, rounding noise printed as 0.
fn short(v: f64) -> String {
    let text = format!("{:.3}", if v.abs() < 5e-4 { 0.0 } else { v });
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn crossing_words(kind: super::data::PointType) -> &'static str {
    use super::data::PointType;
    match kind {
        PointType::Parallel => "det_jx changes sign (type II singularity)",
        PointType::Serial => "det_jq changes sign (type I singularity)",
        PointType::Both => "det_jx and det_jq change sign (type III singularity)",
        PointType::Boundary => "the workspace boundary",
    }
}

fn to_edge_unit(name: &str, si: f64) -> f64 {
    if ["x", "y", "z"].contains(&name) {
        crate::units::to_mm(si)
    } else {
        crate::units::to_deg(si)
    }
}

/// The middle value of every axis but the two a heatmap shows by default.
fn middle_values(axes: &[Axis]) -> Vec<(String, f64)> {
    let shown = default_axes(axes);
    axes.iter()
        .enumerate()
        .filter(|(k, _)| *k != shown.0 && *k != shown.1)
        .map(|(_, a)| (a.name.clone(), a.values[a.values.len() / 2]))
        .collect()
}

/// The default horizontal and vertical axes (indices): x and z if both, else the first
/// two in coordinate order.
fn default_axes(axes: &[Axis]) -> (usize, usize) {
    let find = |n: &str| axes.iter().position(|a| a.name == n);
    if let (Some(x), Some(z)) = (find("x"), find("z")) {
        return (x, z);
    }
    let mut order: Vec<usize> = (0..axes.len()).collect();
    order.sort_by_key(|&k| COORDINATES.iter().position(|c| *c == axes[k].name));
    (order[0], order[1])
}

/// The slice (default axes) holding the most crossings, with det_jx_n evaluated at its
/// nodes (NaN where unreachable).
fn crossing_slice(
    axes: &[Axis],
    fixed_pose: [f64; 6],
    points: &[AtlasPoint],
    study: &Study,
) -> Result<Slice, PlotError> {
    let (ix, iy) = default_axes(axes);
    let coordinate = |a: &Axis| COORDINATES.iter().position(|c| *c == a.name).unwrap_or(0);
    let others: Vec<usize> = (0..axes.len()).filter(|&k| k != ix && k != iy).collect();
    // Count the points lying exactly on each combination of the other axes' values.
    let mut counts: std::collections::BTreeMap<Vec<usize>, usize> = Default::default();
    for p in points {
        let mut key = Vec::with_capacity(others.len());
        for &k in &others {
            let axis = &axes[k];
            let v = p.pose[coordinate(axis)];
            let i = axis.nearest(v);
            if (axis.values[i] - v).abs() > 1e-6 * (1.0 + v.abs()) {
                break;
            }
            key.push(i);
        }
        if key.len() == others.len() {
            *counts.entry(key).or_default() += 1;
        }
    }
    let mut best = vec![0; others.len()];
    let mut most = 0;
    for (key, &count) in &counts {
        if count > most {
            (best, most) = (key.clone(), count);
        }
    }
    let mut pose = fixed_pose;
    let fixed: Vec<(String, f64)> = others
        .iter()
        .zip(&best)
        .map(|(&k, &i)| {
            pose[coordinate(&axes[k])] = axes[k].values[i];
            (axes[k].name.clone(), axes[k].values[i])
        })
        .collect();
    let (x, y) = (axes[ix].clone(), axes[iy].clone());
    let settings: MetricSettings = study.settings;
    let mut values = Vec::with_capacity(x.values.len() * y.values.len());
    for &vy in &y.values {
        for &vx in &x.values {
            let mut p = pose;
            p[coordinate(&x)] = vx;
            p[coordinate(&y)] = vy;
            let result = evaluate(&study.robot, &Pose::from_mm_deg(p), study.mode, &settings);
            values.push(result.map_or(f64::NAN, |m| m.det_jx_n));
        }
    }
    Ok(Slice {
        metric: "det_jx_n".into(),
        units: "1".into(),
        x,
        y,
        values,
        fixed,
        notes: Vec::new(),
        band: (settings.band.low, settings.band.high),
    })
}

fn read_json(path: &Path) -> Result<serde_json::Value, PlotError> {
    let text = std::fs::read_to_string(path).map_err(|source| PlotError::Io {
        path: path.into(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| PlotError::Input {
        path: path.into(),
        message: format!("not valid JSON: {e}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::columns::{Kind, Role, pose_table, reduced_table};

    /// A forced run removes the pictures an earlier one drew: every name drawn here is
    /// one `output::folder::Job` knows as its job's.
    #[test]
    fn every_default_picture_is_known_as_its_jobs_file() {
        use crate::output::folder::{Job, MAP_PICTURE_METRICS};
        let every = MAP_METRICS
            .iter()
            .chain(&DYNAMIC_METRICS)
            .chain(&REDUCED_METRICS)
            .chain(&REDUCED_DYNAMIC_METRICS);
        for metric in every {
            assert!(MAP_PICTURE_METRICS.contains(metric), "{metric}");
            assert!(Job::Map.writes(&format!("{metric}-x-z.png")), "{metric}");
        }
        for ext in ["png", "svg"] {
            for name in [
                super::super::figure3::ROBOT_PICTURE,
                super::super::figure3::SEMI_AXES_PICTURE,
            ] {
                assert!(Job::Map.writes(&format!("{name}.{ext}")), "{name}");
            }
            for name in [
                super::super::dynamics::TORQUES_PICTURE,
                super::super::dynamics::FORCES_PICTURE,
            ] {
                assert!(Job::Dynamics.writes(&format!("{name}.{ext}")), "{name}");
            }
        }
        assert!(Job::Atlas.writes("atlas-x-z.png"));
        assert!(Job::Map.writes("report.html"));
        assert!(Job::Atlas.writes("atlas-report.html"));
        assert!(Job::Dynamics.writes("dynamics-report.html"));
        use super::super::design;
        for name in [
            design::CONVERGENCE_PICTURE,
            design::PARETO_PICTURE,
            design::VARIABLES_PICTURE,
            design::ROBOT_PICTURE,
        ] {
            assert!(Job::Design.writes(&format!("{name}.png")), "{name}");
            assert!(!Job::Map.writes(&format!("{name}.png")), "{name}");
        }
        assert!(Job::Design.writes(design::REPORT));
    }

    /// Every default picture draws a number column of its map's table (the reduced
    /// one's is named where the pictures are chosen).
    #[test]
    fn default_metrics_are_number_columns_of_the_map_table() {
        for name in MAP_METRICS {
            let column = pose_table().column(name).expect("a per-pose map column");
            assert_eq!(column.role, Role::Metric, "{name}");
            assert!(matches!(column.kind, Kind::Float | Kind::Flag), "{name}");
        }
        for name in DYNAMIC_METRICS {
            let column = pose_table().column(name).expect("a per-pose map column");
            assert_eq!(column.role, Role::Dynamic, "{name}");
        }
        for name in REDUCED_METRICS.iter().chain(&REDUCED_DYNAMIC_METRICS) {
            let column = reduced_table().column(name).expect("a reduced map column");
            assert_eq!(column.kind, Kind::Float, "{name}");
        }
    }
}
