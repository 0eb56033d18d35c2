//! Heatmaps of one metric on a 2-D slice of a grid study (`hexamap plot`).
//!
//! A [`Slice`] is cut from a [`GridMap`]: two grid axes shown, every other grid axis
//! fixed at one of its values (the one asked for, snapped to the nearest grid value, or
//! by default the value whose slice has the most reachable cells, nearest 0 among those
//! within 2 % of the most). Unreachable cells are masked in [`MASK`]; eigenvalue metrics
//! get the band limits drawn as cell edges, the in-band flags their boundary; an atlas's
//! refined points on the slice are overlaid by type. Flags and fractions are coloured on
//! [0, 1] whatever the slice holds.

use super::colour::{ColourMap, ColourScale, coordinate_text, draw_colour_bar, short_number};
use super::data::{AtlasPoint, Axis, COORDINATES, GridMap, PointType};
use super::{DrawError, FONT, Figure, MASK, PlotError, Size};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::PathBuf;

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

fn option(option: &'static str, message: impl Into<String>) -> PlotError {
    PlotError::Option {
        option,
        message: message.into(),
    }
}

/// Pose coordinate index of a coordinate name.
fn coordinate_index(name: &str) -> Option<usize> {
    COORDINATES.iter().position(|c| *c == name)
}

impl Slice {
    /// Cuts `request` from `map`.
    pub fn cut(map: &GridMap, request: &SliceRequest) -> Result<Slice, PlotError> {
        let file = map.path.display().to_string();
        if !map.columns.iter().any(|c| c == &request.metric) {
            let hint = crate::input::suggest::closest(
                &request.metric,
                map.columns.iter().map(String::as_str),
            )
            .map(|c| format!("; did you mean `{c}`?"))
            .unwrap_or_default();
            return Err(option(
                "--metric",
                format!(
                    "'{file}' has no metric `{}`{hint} (its columns are the CSV header's)",
                    request.metric
                ),
            ));
        }
        if crate::output::hdf5::units_of(&request.metric) == "text" {
            return Err(option(
                "--metric",
                format!(
                    "`{}` is a text column: pick a number, e.g. cond, det_jx_n, fe_min or in_band",
                    request.metric
                ),
            ));
        }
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
        let (ix, iy) = match &request.axes {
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
        let mut notes = Vec::new();
        // The index along each axis; None for the two shown.
        let mut fixed_index: Vec<Option<usize>> = vec![None; map.axes.len()];
        let mut asked = vec![false; map.axes.len()];
        for (name, value) in &request.at {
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
            asked[k] = true;
        }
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

/// Whether a metric is a 0/1 flag or a fraction: its colour scale is [0, 1] whatever the
/// values on the slice.
pub fn is_unit_interval(metric: &str) -> bool {
    metric == "reachable" || metric.starts_with("in_band") || metric.ends_with("_fraction")
}

/// Whether the colour scale of a metric defaults to log10 (`cond` spans decades).
pub fn log_by_default(metric: &str) -> bool {
    metric == "cond"
}

/// The colour map of a metric: diverging for the signed ones, viridis otherwise.
pub fn colour_map_for(metric: &str) -> ColourMap {
    let signed = metric.starts_with("det_") || metric.starts_with("ti");
    if signed {
        ColourMap::Diverging
    } else {
        ColourMap::Viridis
    }
}

/// The heatmap figure of a slice.
#[derive(Debug, Clone)]
pub struct Heatmap {
    pub slice: Slice,
    pub scale: ColourScale,
    /// Atlas points on the slice, as (horizontal, vertical) data coordinates.
    pub points: Vec<(f64, f64, PointType)>,
    pub title: String,
}

/// Width of the right-hand column (colour bar and legend), pixels.
const SIDE_WIDTH: u32 = 200;

/// The plot area and the side column.
type Areas<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// A level drawn as cell edges.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour {
    pub level: f64,
    pub label: String,
    pub colour: RGBColor,
    /// Line segments in data coordinates.
    pub segments: Vec<[(f64, f64); 2]>,
}

/// What a legend row shows beside its caption.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    Mask,
    Line(RGBColor),
    Marker(PointType),
}

fn legend_row<DB: DrawingBackend>(
    legend: &DrawingArea<DB, Shift>,
    y: i32,
    swatch: Swatch,
    caption: &str,
) -> Result<(), DrawError> {
    let (x, cy) = (14, y + 7);
    match swatch {
        Swatch::Mask => {
            legend.draw(&Rectangle::new(
                [(x - 7, cy - 7), (x + 7, cy + 7)],
                MASK.filled(),
            ))?;
        }
        Swatch::Line(colour) => {
            let grey = RGBColor(120, 120, 120);
            legend.draw(&Rectangle::new(
                [(x - 9, cy - 4), (x + 9, cy + 4)],
                grey.filled(),
            ))?;
            legend.draw(&PathElement::new(
                vec![(x - 9, cy), (x + 9, cy)],
                colour.stroke_width(3),
            ))?;
        }
        Swatch::Marker(kind) => draw_marker(legend, (x, cy), kind, 4)?,
    }
    legend.draw(&Text::new(
        caption.to_string(),
        (30, y),
        (FONT, 13).into_font(),
    ))?;
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

impl Heatmap {
    /// The heatmap of `slice`, with a log colour scale if `log` (then every value must be
    /// positive), and `atlas` points overlaid where they lie on the slice.
    pub fn new(slice: Slice, log: bool, atlas: &[AtlasPoint]) -> Result<Heatmap, PlotError> {
        if log && let Some(bad) = slice.values.iter().find(|v| v.is_finite() && **v <= 0.0) {
            return Err(option(
                "--log",
                format!(
                    "`{}` has the value {} on this slice: a log scale needs positive values; drop --log",
                    slice.metric,
                    short_number(*bad)
                ),
            ));
        }
        let unit = ColourScale {
            map: colour_map_for(&slice.metric),
            low: 0.0,
            high: 1.0,
            log: false,
        };
        let scale = if is_unit_interval(&slice.metric) && !log {
            unit
        } else {
            ColourScale::fitting(unit.map, &slice.values, log).unwrap_or(unit)
        };
        let shown = [
            coordinate_index(&slice.x.name).unwrap_or(0),
            coordinate_index(&slice.y.name).unwrap_or(1),
        ];
        let on_slice = |p: &AtlasPoint| {
            slice.fixed.iter().all(|(name, value)| {
                let k = coordinate_index(name).unwrap_or(0);
                (p.pose[k] - value).abs() <= 1e-6 * (1.0 + value.abs())
            })
        };
        let points = atlas
            .iter()
            .filter(|p| on_slice(p))
            .map(|p| (p.pose[shown[0]], p.pose[shown[1]], p.kind))
            .collect();
        let fixed: Vec<String> = slice
            .fixed
            .iter()
            .map(|(name, v)| {
                let unit = if ["x", "y", "z"].contains(&name.as_str()) {
                    "mm"
                } else {
                    "deg"
                };
                format!("{name} = {} {unit}", coordinate_text(*v))
            })
            .collect();
        let title = if fixed.is_empty() {
            format!(
                "{} on the {}-{} grid",
                slice.metric, slice.x.name, slice.y.name
            )
        } else {
            format!("{} at {}", slice.metric, fixed.join(", "))
        };
        Ok(Heatmap {
            slice,
            scale,
            points,
            title,
        })
    }

    /// The plot area and the side column (colour bar, legend) of `area`.
    fn layout<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Areas<DB>, DrawError> {
        let body = area.titled(&self.title, (FONT, 20))?;
        let width = body.dim_in_pixel().0;
        Ok(body.split_horizontally(width.saturating_sub(SIDE_WIDTH)))
    }

    /// The chart of the cells on the plot area, data coordinates in mm or degrees.
    fn chart<'a, DB: DrawingBackend>(
        &self,
        plot: &'a DrawingArea<DB, Shift>,
    ) -> Result<Chart<'a, DB>, DrawError> {
        let (xe, ye) = (self.slice.x.edges(), self.slice.y.edges());
        let chart = ChartBuilder::on(plot)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])?;
        Ok(chart)
    }

    /// The pixel of data point (`x`, `y`) in a picture of `size`, from the same layout
    /// and chart the picture is drawn with.
    pub fn pixel(&self, size: Size, x: f64, y: f64) -> Result<(i32, i32), DrawError> {
        super::register_font();
        let mut buffer = vec![0u8; size.width as usize * size.height as usize * 3];
        let area =
            BitMapBackend::with_buffer(&mut buffer, (size.width, size.height)).into_drawing_area();
        let (plot, _) = self.layout(&area)?;
        let chart = self.chart(&plot)?;
        Ok(chart.backend_coord(&(x, y)))
    }

    fn draw_cells<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), DrawError> {
        let s = &self.slice;
        let (xe, ye) = (s.x.edges(), s.y.edges());
        let nx = s.x.values.len();
        chart.draw_series(s.values.iter().enumerate().map(|(k, &v)| {
            let (i, j) = (k % nx, k / nx);
            let colour = self.scale.colour(v).unwrap_or(MASK);
            Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], colour.filled())
        }))?;
        Ok(())
    }

    /// Cell edges across which the metric crosses `level` (both cells with a value).
    fn level_edges(&self, level: f64) -> Vec<[(f64, f64); 2]> {
        let s = &self.slice;
        let (xe, ye) = (s.x.edges(), s.y.edges());
        let (nx, ny) = (s.x.values.len(), s.y.values.len());
        let v = |i: usize, j: usize| s.values[j * nx + i];
        let crosses =
            |a: f64, b: f64| a.is_finite() && b.is_finite() && ((a < level) != (b < level));
        let mut segments = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if i + 1 < nx && crosses(v(i, j), v(i + 1, j)) {
                    segments.push([(xe[i + 1], ye[j]), (xe[i + 1], ye[j + 1])]);
                }
                if j + 1 < ny && crosses(v(i, j), v(i, j + 1)) {
                    segments.push([(xe[i], ye[j + 1]), (xe[i + 1], ye[j + 1])]);
                }
            }
        }
        segments
    }

    /// The levels drawn as cell edges.
    pub fn contours(&self) -> Vec<Contour> {
        let colours = [RGBColor(255, 255, 255), RGBColor(0, 0, 0)];
        self.slice
            .contour_levels()
            .into_iter()
            .enumerate()
            .map(|(k, (level, label))| Contour {
                level,
                label,
                colour: if self.slice.is_eigenvalue() {
                    colours[k % 2]
                } else {
                    RGBColor(230, 30, 30)
                },
                segments: self.level_edges(level),
            })
            .collect()
    }
}

fn marker_colour(kind: PointType) -> RGBColor {
    match kind {
        PointType::Parallel => RGBColor(220, 20, 60),
        PointType::Serial => RGBColor(30, 100, 230),
        PointType::Both => RGBColor(255, 0, 255),
        PointType::Boundary => RGBColor(0, 0, 0),
    }
}

fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    kind: PointType,
    radius: i32,
) -> Result<(), DrawError> {
    let c = marker_colour(kind);
    let (x, y) = at;
    match kind {
        PointType::Parallel => area.draw(&Circle::new(at, radius, c.filled()))?,
        PointType::Serial => area.draw(&TriangleMarker::new(at, radius + 1, c.filled()))?,
        PointType::Both => area.draw(&Cross::new(at, radius + 1, c.stroke_width(2)))?,
        PointType::Boundary => area.draw(&Rectangle::new(
            [
                (x - radius / 2, y - radius / 2),
                (x + radius / 2, y + radius / 2),
            ],
            c.filled(),
        ))?,
    }
    Ok(())
}

impl Figure for Heatmap {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (plot, side) = self.layout(area)?;
        let mut chart = self.chart(&plot)?;
        let s = &self.slice;
        let label = |axis: &Axis| format!("{} ({})", axis.name, axis.unit());
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(label(&s.x))
            .y_desc(label(&s.y))
            .x_label_formatter(&|v| coordinate_text(*v))
            .y_label_formatter(&|v| coordinate_text(*v))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()?;
        self.draw_cells(&mut chart)?;
        let contours = self.contours();
        for c in &contours {
            chart.draw_series(
                c.segments
                    .iter()
                    .map(|segment| PathElement::new(segment.to_vec(), c.colour.stroke_width(2))),
            )?;
        }
        // Markers in pixels of `area` (backend pixels less its origin).
        let (ox, oy) = area.get_base_pixel();
        for &(x, y, kind) in &self.points {
            let at = chart.backend_coord(&(x, y));
            draw_marker(area, (at.0 - ox, at.1 - oy), kind, 3)?;
        }

        // Side column: colour bar on top, legend below.
        let (_, side_height) = side.dim_in_pixel();
        let (bar, legend) = side.split_vertically((side_height as f64 * 0.62) as u32);
        let units = if s.units.is_empty() || s.units == "1" {
            String::new()
        } else {
            format!(" ({})", s.units)
        };
        let scale_note = if self.scale.log { ", log10" } else { "" };
        let bar_area = bar.margin(0, 0, 50, 0);
        draw_colour_bar(
            &bar_area,
            &self.scale,
            &format!("{}{units}{scale_note}", s.metric),
        )?;
        let mut rows = vec![(Swatch::Mask, "unreachable".to_string())];
        for c in contours.iter().filter(|c| !c.segments.is_empty()) {
            rows.push((Swatch::Line(c.colour), c.label.clone()));
        }
        for kind in [
            PointType::Parallel,
            PointType::Serial,
            PointType::Both,
            PointType::Boundary,
        ] {
            if self.points.iter().any(|p| p.2 == kind) {
                rows.push((Swatch::Marker(kind), kind.label().to_string()));
            }
        }
        for (k, (swatch, caption)) in rows.iter().enumerate() {
            legend_row(&legend, 6 + 20 * k as i32, *swatch, caption)?;
        }
        Ok(())
    }
}

/// Options of `hexamap plot`.
#[derive(Debug, Clone, Default)]
pub struct PlotOptions {
    /// The map (map.h5, map.csv or the run's folder).
    pub map: PathBuf,
    pub request: SliceRequest,
    /// Log colour scale; None: the metric's default ([`log_by_default`]).
    pub log: Option<bool>,
    /// An atlas (atlas.csv, atlas.h5 or its folder) whose points are overlaid.
    pub atlas: Option<PathBuf>,
    /// The picture; default `<metric>-<x>-<y>.png` beside the map.
    pub output: Option<PathBuf>,
    pub size: Size,
}

/// What `hexamap plot` did.
#[derive(Debug, Clone)]
pub struct PlotOutcome {
    pub output: PathBuf,
    pub notes: Vec<String>,
    /// Atlas points drawn (those on the slice).
    pub points: usize,
}

/// `hexamap plot`: cuts the slice, draws it and writes the picture.
pub fn plot_map(options: &PlotOptions) -> Result<PlotOutcome, PlotError> {
    let map = GridMap::open(&options.map)?;
    let slice = Slice::cut(&map, &options.request)?;
    let atlas = match &options.atlas {
        Some(path) => super::data::read_atlas(path)?,
        None => Vec::new(),
    };
    let log = options.log.unwrap_or_else(|| log_by_default(&slice.metric));
    let output = options.output.clone().unwrap_or_else(|| {
        map.path
            .parent()
            .unwrap_or(std::path::Path::new("."))
            .join(format!(
                "{}-{}-{}.png",
                slice.metric, slice.x.name, slice.y.name
            ))
    });
    let mut notes = slice.notes.clone();
    let heatmap = Heatmap::new(slice, log, &atlas)?;
    if options.atlas.is_some() && heatmap.points.is_empty() {
        notes.push("no atlas point lies on this slice".into());
    }
    super::render(&heatmap, &output, options.size)?;
    Ok(PlotOutcome {
        output,
        notes,
        points: heatmap.points.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slice(metric: &str, values: Vec<f64>) -> Slice {
        Slice {
            metric: metric.into(),
            units: "1".into(),
            x: Axis {
                name: "x".into(),
                values: vec![0.0, 10.0, 20.0],
            },
            y: Axis {
                name: "z".into(),
                values: vec![-5.0, 5.0],
            },
            values,
            fixed: vec![("y".into(), 0.0)],
            notes: Vec::new(),
            band: (1.0 / 9.0, 9.0),
        }
    }

    #[test]
    fn band_limits_are_drawn_between_the_cells_they_separate() {
        // Row z = -5: 1, 10, 10; row z = 5: 1, 1, NaN (unreachable: no edge to it).
        let s = slice("eig6", vec![1.0, 10.0, 10.0, 1.0, 1.0, f64::NAN]);
        let h = Heatmap::new(s, false, &[]).unwrap();
        let contours = h.contours();
        assert_eq!(contours.len(), 2);
        assert!(contours[0].segments.is_empty(), "nothing below 1/9");
        let mut nine = contours[1].segments.clone();
        nine.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(
            nine,
            vec![
                // between (0,-5) and (10,-5): x = 5, z from -10 to 0
                [(5.0, -10.0), (5.0, 0.0)],
                // between (10,-5) and (10,5): z = 0, x from 5 to 15
                [(5.0, 0.0), (15.0, 0.0)],
            ]
        );
        // Not an eigenvalue: no band.
        let h = Heatmap::new(slice("cond", vec![1.0; 6]), true, &[]).unwrap();
        assert!(h.contours().is_empty());
        // Flags: on [0, 1], their boundary at 1/2.
        let h = Heatmap::new(slice("in_band", vec![0.0; 6]), false, &[]).unwrap();
        assert_eq!((h.scale.low, h.scale.high), (0.0, 1.0));
        assert_eq!(h.contours()[0].level, 0.5);
    }

    #[test]
    fn atlas_points_off_the_slice_are_left_out() {
        let on = AtlasPoint {
            pose: [3.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            kind: PointType::Parallel,
        };
        let off = AtlasPoint {
            pose: [3.0, 2.0, 1.0, 0.0, 0.0, 0.0],
            kind: PointType::Serial,
        };
        let h = Heatmap::new(slice("cond", vec![1.0; 6]), false, &[on, off]).unwrap();
        assert_eq!(h.points, vec![(3.0, 1.0, PointType::Parallel)]);
        assert_eq!(h.title, "cond at y = 0 mm");
    }
}
