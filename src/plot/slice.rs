//! A 2-D slice of one metric cut from a grid map (`hexamap plot --axes --at`): two grid
//! axes shown, every other grid axis fixed at one of its values (the one asked for,
//! snapped to the nearest grid value, or by default the value whose slice has the most
//! reachable cells, nearest 0 among those within 2 % of the most).

use super::PlotError;
use super::colour::{coordinate_text, short_number};
use super::data::{Axis, COORDINATES, GridMap};

/// What to cut from a map.
#[derive(Debug, Clone, Default)]
pub struct SliceRequest {
    /// The metric (a map column, e.g. `cond`).
    pub metric: String,
    /// Horizontal and vertical axes (coordinate names); default: x and z when both are
    /// grid axes, else the first two grid axes in x, y, z, roll, pitch, yaw order.
    pub axes: Option<(String, String)>,
    /// Values of fixed grid axes (coordinate name, mm or degrees).
    pub at: Vec<(String, f64)>,
}

/// A 2-D slice of one metric.
#[derive(Debug, Clone)]
pub struct Slice {
    pub metric: String,
    /// Units of the metric (`1` for dimensionless; empty when unknown).
    pub units: String,
    /// The horizontal and vertical axes.
    pub x: Axis,
    pub y: Axis,
    /// Values, row-major from the bottom: `values[j * x.len + i]`; NaN where unreachable.
    pub values: Vec<f64>,
    /// The fixed grid axes and their values.
    pub fixed: Vec<(String, f64)>,
    /// What was assumed or snapped, for the user.
    pub notes: Vec<String>,
    /// The eigenvalue band of the run.
    pub band: (f64, f64),
}

pub(super) fn option(option: &'static str, message: impl Into<String>) -> PlotError {
    PlotError::Option {
        option,
        message: message.into(),
    }
}

/// Pose coordinate index of a coordinate name.
pub(super) fn coordinate_index(name: &str) -> Option<usize> {
    COORDINATES.iter().position(|c| *c == name)
}

/// Refuses a metric the map does not have (naming the closest column) or a text column.
fn check_metric(map: &GridMap, metric: &str) -> Result<(), PlotError> {
    let file = map.path.display().to_string();
    if !map.columns.iter().any(|c| c == metric) {
        let hint = crate::suggest::closest(metric, map.columns.iter().map(String::as_str))
            .map(|c| format!("; did you mean `{c}`?"))
            .unwrap_or_default();
        return Err(option(
            "--metric",
            format!("'{file}' has no metric `{metric}`{hint} (its columns are the CSV header's)"),
        ));
    }
    if crate::output::hdf5::units_of(metric) == "text" {
        return Err(option(
            "--metric",
            format!(
                "`{metric}` is a text column: pick a number, e.g. cond, det_jx_n, fe_min or in_band"
            ),
        ));
    }
    Ok(())
}

/// The grid axes shown horizontally and vertically: the ones asked for, or x and z when
/// both are grid axes, else the first two in x, y, z, roll, pitch, yaw order.
fn shown_axes(
    map: &GridMap,
    asked: Option<&(String, String)>,
) -> Result<(usize, usize), PlotError> {
    let file = map.path.display().to_string();
    if map.axes.len() < 2 {
        return Err(option(
            "--axes",
            format!(
                "'{file}' is a grid with {} axis: a heatmap needs two (for a path, see its path pictures)",
                map.axes.len()
            ),
        ));
    }
    let names: Vec<&str> = map.axes.iter().map(|a| a.name.as_str()).collect();
    let find = |name: &str| -> Result<usize, PlotError> {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            option(
                "--axes",
                format!(
                    "`{name}` is not an axis of the grid in '{file}' (its axes: {})",
                    names.join(", ")
                ),
            )
        })
    };
    let (ix, iy) = match asked {
        Some((a, b)) => {
            let (ix, iy) = (find(a)?, find(b)?);
            if ix == iy {
                return Err(option("--axes", "give two different axes, e.g. x,z"));
            }
            (ix, iy)
        }
        None => {
            if let (Some(ix), Some(iy)) = (
                names.iter().position(|n| *n == "x"),
                names.iter().position(|n| *n == "z"),
            ) {
                (ix, iy)
            } else {
                let mut order: Vec<usize> = (0..names.len()).collect();
                order.sort_by_key(|&k| coordinate_index(names[k]));
                (order[0], order[1])
            }
        }
    };
    Ok((ix, iy))
}

/// The index along each grid axis fixed by `--at` (snapped to the nearest grid value, with
/// a note when it is not one); `None` for the shown axes and those not asked for.
fn asked_indices(
    map: &GridMap,
    at: &[(String, f64)],
    (ix, iy): (usize, usize),
    notes: &mut Vec<String>,
) -> Result<Vec<Option<usize>>, PlotError> {
    let file = map.path.display().to_string();
    let names: Vec<&str> = map.axes.iter().map(|a| a.name.as_str()).collect();
    // The index along each axis; None for the two shown.
    let mut fixed_index: Vec<Option<usize>> = vec![None; map.axes.len()];
    for (name, value) in at {
        let k = names.iter().position(|n| n == name).ok_or_else(|| {
            let what = if coordinate_index(name).is_some() {
                "is not a grid axis (it is fixed by the study)"
            } else {
                "is not a coordinate (x, y, z, roll, pitch, yaw)"
            };
            option(
                "--at",
                format!(
                    "`{name}` {what}; the grid axes of '{file}' are {}",
                    names.join(", ")
                ),
            )
        })?;
        if k == ix || k == iy {
            return Err(option(
                "--at",
                format!("`{name}` is a shown axis: fix only the others"),
            ));
        }
        let axis = &map.axes[k];
        let edges = axis.edges();
        let (lo, hi) = (
            edges[0].min(edges[edges.len() - 1]),
            edges[0].max(edges[edges.len() - 1]),
        );
        if !(lo..=hi).contains(value) {
            return Err(option(
                "--at",
                format!(
                    "{name}={value} is outside the grid: {name} runs from {} to {} {} in '{file}'",
                    coordinate_text(axis.values[0]),
                    coordinate_text(axis.values[axis.values.len() - 1]),
                    axis.unit()
                ),
            ));
        }
        let i = axis.nearest(*value);
        if (axis.values[i] - value).abs() > 1e-9 * (1.0 + value.abs()) {
            notes.push(format!(
                "{name}={value} {unit} is not a grid value: using the nearest, {} {unit}",
                coordinate_text(axis.values[i]),
                unit = axis.unit()
            ));
        }
        fixed_index[k] = Some(i);
    }
    Ok(fixed_index)
}

impl Slice {
    /// Cuts `request` from `map`.
    pub fn cut(map: &GridMap, request: &SliceRequest) -> Result<Slice, PlotError> {
        check_metric(map, &request.metric)?;
        let (ix, iy) = shown_axes(map, request.axes.as_ref())?;
        let mut notes = Vec::new();
        let mut fixed_index = asked_indices(map, &request.at, (ix, iy), &mut notes)?;
        let reachable_column = if map.reduced {
            "reachable_fraction"
        } else {
            "reachable"
        };
        let reachable = map.column(reachable_column)?;
        let free: Vec<usize> = (0..map.axes.len())
            .filter(|&k| k != ix && k != iy && fixed_index[k].is_none())
            .collect();
        if !free.is_empty() {
            let best = best_slice(map, &reachable, ix, iy, &fixed_index);
            for &k in &free {
                fixed_index[k] = Some(best[k]);
                let axis = &map.axes[k];
                notes.push(format!(
                    "{}={} {} (the slice with the most reachable cells, nearest 0 among those within 2 %; choose with --at)",
                    axis.name,
                    coordinate_text(axis.values[best[k]]),
                    axis.unit()
                ));
            }
        }
        let metric = map.column(&request.metric)?;
        let (nx, ny) = (map.axes[ix].values.len(), map.axes[iy].values.len());
        let mut values = vec![f64::NAN; nx * ny];
        let mut index: Vec<usize> = fixed_index.iter().map(|i| i.unwrap_or(0)).collect();
        for j in 0..ny {
            for i in 0..nx {
                index[ix] = i;
                index[iy] = j;
                let row = map.row(&index);
                if reachable[row] > 0.0 {
                    values[j * nx + i] = metric[row];
                }
            }
        }
        let fixed = (0..map.axes.len())
            .filter(|&k| k != ix && k != iy)
            .map(|k| {
                let i = fixed_index[k].unwrap_or(0);
                (map.axes[k].name.clone(), map.axes[k].values[i])
            })
            .collect();
        Ok(Slice {
            units: crate::output::hdf5::units_of(&request.metric).to_string(),
            metric: request.metric.clone(),
            x: map.axes[ix].clone(),
            y: map.axes[iy].clone(),
            values,
            fixed,
            notes,
            band: map.band,
        })
    }

    /// Whether the metric is an eigenvalue (the band applies to it).
    pub fn is_eigenvalue(&self) -> bool {
        let m = self.metric.as_str();
        ["eigt", "eigr", "eig"].iter().any(|stem| {
            m.strip_prefix(stem)
                .is_some_and(|k| !k.is_empty() && k.chars().all(|c| c.is_ascii_digit()))
        })
    }

    /// The levels whose crossings are drawn as cell edges: the band limits for the
    /// eigenvalues, ½ for the in-band flags and fractions.
    pub fn contour_levels(&self) -> Vec<(f64, String)> {
        if self.is_eigenvalue() {
            vec![
                (
                    self.band.0,
                    format!("band limit {}", short_number(self.band.0)),
                ),
                (
                    self.band.1,
                    format!("band limit {}", short_number(self.band.1)),
                ),
            ]
        } else if self.metric.starts_with("in_band") {
            vec![(0.5, "in-band boundary".into())]
        } else {
            Vec::new()
        }
    }
}

/// Slices with at least this share of the most reachable cells count as "as good": the
/// one nearest zero among them is chosen, so a nearly symmetric workspace is cut at 0.
pub const BEST_SLICE_SHARE: f64 = 0.98;

/// The fixed-axis indices (entries for the shown axes are meaningless) of the default
/// slice among those agreeing with the indices already fixed: of the slices with at
/// least [`BEST_SLICE_SHARE`] of the most reachable cells, the one nearest zero (the
/// least sum of |value| / axis span over the free axes; ties to the earliest).
fn best_slice(
    map: &GridMap,
    reachable: &[f64],
    ix: usize,
    iy: usize,
    fixed: &[Option<usize>],
) -> Vec<usize> {
    let lengths: Vec<usize> = map.axes.iter().map(|a| a.values.len()).collect();
    let mut counts: std::collections::BTreeMap<Vec<usize>, usize> = Default::default();
    let mut index = vec![0; lengths.len()];
    for (row, &r) in reachable.iter().enumerate() {
        // Multi-index of the row (last axis fastest).
        let mut rest = row;
        for k in (0..lengths.len()).rev() {
            index[k] = rest % lengths[k];
            rest /= lengths[k];
        }
        if fixed
            .iter()
            .zip(&index)
            .any(|(f, i)| f.is_some_and(|f| f != *i))
        {
            continue;
        }
        let mut key = index.clone();
        key[ix] = 0;
        key[iy] = 0;
        *counts.entry(key).or_default() += usize::from(r > 0.0);
    }
    let most = counts.values().copied().max().unwrap_or(0);
    let distance = |key: &[usize]| -> f64 {
        key.iter()
            .enumerate()
            .filter(|&(k, _)| k != ix && k != iy && fixed[k].is_none())
            .map(|(k, &i)| {
                let v = &map.axes[k].values;
                let span = (v[v.len() - 1] - v[0]).abs().max(f64::MIN_POSITIVE);
                v[i].abs() / span
            })
            .sum()
    };
    let mut best: Option<(&Vec<usize>, f64)> = None;
    for (key, &count) in &counts {
        if (count as f64) < BEST_SLICE_SHARE * most as f64 {
            continue;
        }
        let d = distance(key);
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((key, d));
        }
    }
    best.map(|(k, _)| k.clone())
        .unwrap_or_else(|| vec![0; lengths.len()])
}
