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
use super::data::{AtlasPoint, Axis, GridMap, PointType};
use super::{DrawError, FONT, Figure, MASK, PlotError, Size};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::PathBuf;

pub use super::slice::{Slice, SliceRequest};
use super::slice::{coordinate_index, option};

/// Whether a metric is a 0/1 flag or a fraction: its colour scale is [0, 1] whatever the
/// values on the slice.
pub fn is_unit_interval(metric: &str) -> bool {
    metric == "reachable" || metric.starts_with("in_band") || metric.ends_with("_fraction")
}

/// Whether a metric is a 0/1 flag (a map column of kind flag: `reachable`, `in_band`,
/// `in_band_t`, `in_band_r`): drawn in two colours with a two-row legend, not a bar.
pub fn is_flag(metric: &str) -> bool {
    use crate::output::columns::{Kind, pose_table, reduced_table};
    pose_table()
        .column(metric)
        .or_else(|| reduced_table().column(metric))
        .is_some_and(|c| c.kind == Kind::Flag)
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
    /// How the colour range was chosen, for the legend and the caption.
    pub range: RangeChoice,
    /// Cells of the slice below and above the colour range (drawn in its end colours).
    pub clipped: (usize, usize),
}

/// How a heatmap's colour range was chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RangeChoice {
    /// [0, 1]: a flag or a fraction.
    UnitInterval,
    /// The finite values' whole range.
    Data,
    /// The 1st to 99th percentile: cells beyond them would squash the rest
    /// ([`ColourScale::robust`]).
    Percentiles,
    /// `--range LO,HI`.
    Given,
}

impl Heatmap {
    /// What the colour range is, in a few words, with the clipped cells if any
    /// ("1st–99th percentile; 2 cells above it in the end colour").
    pub fn range_text(&self) -> String {
        let source = match self.range {
            RangeChoice::UnitInterval => "flags and fractions are drawn on 0 to 1",
            RangeChoice::Data => "the whole range of the slice",
            RangeChoice::Percentiles => "the 1st–99th percentile of the slice",
            RangeChoice::Given => "as given by --range",
        };
        let mut text = format!(
            "colour range {} … {}: {source}",
            short_number(self.scale.low),
            short_number(self.scale.high)
        );
        let (below, above) = self.clipped;
        let cells = |n: usize| {
            if n == 1 {
                "1 cell".to_string()
            } else {
                format!("{n} cells")
            }
        };
        match (below, above) {
            (0, 0) => {}
            (b, 0) => text.push_str(&format!("; {} below it drawn in the end colour", cells(b))),
            (0, a) => text.push_str(&format!("; {} above it drawn in the end colour", cells(a))),
            (b, a) => text.push_str(&format!(
                "; {} below and {a} above it drawn in the end colours",
                cells(b)
            )),
        }
        text
    }
}

/// Refuses a colour range that cannot be drawn: not finite, `low` not below `high`, not
/// positive on a log scale, or given for a 0/1 flag (drawn in two colours).
pub fn check_range((low, high): (f64, f64), log: bool, metric: &str) -> Result<(), PlotError> {
    if !low.is_finite() || !high.is_finite() {
        return Err(option(
            "--range",
            format!("{low},{high}: give two finite numbers LO,HI, e.g. 0,50"),
        ));
    }
    if low >= high {
        return Err(option(
            "--range",
            format!(
                "{},{}: LO must be below HI, e.g. {},{}",
                short_number(low),
                short_number(high),
                short_number(low.min(high)),
                short_number(low.max(high).max(low.min(high) + 1.0))
            ),
        ));
    }
    if log && low <= 0.0 {
        return Err(option(
            "--range",
            format!(
                "{},{}: a log colour scale needs LO > 0 (the scale of `{metric}` is log{}); give a positive LO or add --linear",
                short_number(low),
                short_number(high),
                if log_by_default(metric) {
                    " by default"
                } else {
                    " with --log"
                }
            ),
        ));
    }
    if is_flag(metric) {
        return Err(option(
            "--range",
            format!("`{metric}` is a 0/1 flag, drawn in two colours: drop --range"),
        ));
    }
    Ok(())
}

/// Parses `--range LO,HI` (two finite numbers, LO below HI); the log-scale check needs the
/// metric and is [`check_range`]'s.
pub fn parse_range(text: &str) -> Result<(f64, f64), String> {
    let (a, b) = text
        .split_once(',')
        .ok_or_else(|| format!("'{text}' is not LO,HI, e.g. 0,50"))?;
    let number = |s: &str| -> Result<f64, String> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("'{s}' in '{text}' is not a finite number"))
    };
    let (low, high) = (number(a)?, number(b)?);
    if low >= high {
        return Err(format!("'{text}': LO must be below HI"));
    }
    Ok((low, high))
}

/// Width of the right-hand column (colour bar and legend), pixels.
const SIDE_WIDTH: u32 = 200;

/// Margin around the chart, pixels.
const MARGIN: u32 = 12;
/// Height of the x tick labels and axis name below the cells, pixels.
const X_LABEL_AREA: u32 = 48;
/// Width of the y tick labels and axis name left of the cells, pixels.
const Y_LABEL_AREA: u32 = 70;

/// The size in pixels of the box the cells fill, inside `room` (the plot area less its
/// margins and labels) for data spans `spans` (horizontal, vertical): the whole room, or
/// when both axes have the same unit (two lengths in mm, two angles in degrees) the
/// largest box with as many pixels per unit across as up, so the workspace keeps its
/// shape.
pub fn cell_box(room: (u32, u32), spans: (f64, f64), equal: bool) -> (u32, u32) {
    let (sx, sy) = (spans.0.abs(), spans.1.abs());
    if !(equal && sx > 0.0 && sy > 0.0) {
        return room;
    }
    let per_unit = (room.0 as f64 / sx).min(room.1 as f64 / sy);
    let side = |span: f64, max: u32| ((span * per_unit).round() as u32).clamp(1, max.max(1));
    (side(sx, room.0), side(sy, room.1))
}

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
    /// Text only (a note under the previous row).
    Blank,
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
        Swatch::Blank => {}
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
    /// positive), the robust default colour range ([`ColourScale::robust`]; [0, 1] for
    /// flags and fractions), and `atlas` points overlaid where they lie on the slice.
    pub fn new(slice: Slice, log: bool, atlas: &[AtlasPoint]) -> Result<Heatmap, PlotError> {
        Heatmap::with_range(slice, log, None, atlas)
    }

    /// [`Heatmap::new`] with the colour range `range` (low, high) when given; it is
    /// checked by [`check_range`].
    pub fn with_range(
        slice: Slice,
        log: bool,
        range: Option<(f64, f64)>,
        atlas: &[AtlasPoint],
    ) -> Result<Heatmap, PlotError> {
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
        if let Some(range) = range {
            check_range(range, log, &slice.metric)?;
        }
        let unit = ColourScale {
            map: colour_map_for(&slice.metric),
            low: 0.0,
            high: 1.0,
            log: false,
        };
        let (scale, choice) = match range {
            Some((low, high)) => (
                ColourScale {
                    low,
                    high,
                    log,
                    ..unit
                },
                RangeChoice::Given,
            ),
            None if is_unit_interval(&slice.metric) && !log => (unit, RangeChoice::UnitInterval),
            None => {
                let whole = ColourScale::fitting(unit.map, &slice.values, log);
                let robust = ColourScale::robust(unit.map, &slice.values, log);
                match (robust, whole) {
                    (Some(r), Some(w)) if r != w => (r, RangeChoice::Percentiles),
                    (Some(r), _) => (r, RangeChoice::Data),
                    _ => (unit, RangeChoice::UnitInterval),
                }
            }
        };
        let clipped = scale.clipped(&slice.values);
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
            range: choice,
            clipped,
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

    /// The chart of the cells on the plot area, data coordinates in mm or degrees, with
    /// equal pixels per unit on both axes when they share a unit ([`cell_box`]; the box
    /// centred in the room).
    fn chart<'a, DB: DrawingBackend>(
        &self,
        plot: &'a DrawingArea<DB, Shift>,
    ) -> Result<Chart<'a, DB>, DrawError> {
        let (xe, ye) = (self.slice.x.edges(), self.slice.y.edges());
        let (x0, x1) = (xe[0], xe[xe.len() - 1]);
        let (y0, y1) = (ye[0], ye[ye.len() - 1]);
        let (width, height) = plot.dim_in_pixel();
        let room = (
            width.saturating_sub(2 * MARGIN + Y_LABEL_AREA),
            height.saturating_sub(2 * MARGIN + X_LABEL_AREA),
        );
        let equal = self.slice.x.unit() == self.slice.y.unit();
        let (w, h) = cell_box(room, (x1 - x0, y1 - y0), equal);
        let (spare_x, spare_y) = (room.0 - w, room.1 - h);
        let chart = ChartBuilder::on(plot)
            .margin_left(MARGIN + spare_x / 2)
            .margin_right(MARGIN + spare_x - spare_x / 2)
            .margin_top(MARGIN + spare_y / 2)
            .margin_bottom(MARGIN + spare_y - spare_y / 2)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        Ok(chart)
    }

    /// The pixel of data point (`x`, `y`) in a picture of `size`, from the same layout
    /// and chart the picture is drawn with.
    pub fn pixel(&self, size: Size, x: f64, y: f64) -> Result<(i32, i32), DrawError> {
        super::register_font();
        let mut buffer = vec![0u8; size.width as usize * size.height as usize * 3];
        let area = super::glyphs::Glyphs::new(BitMapBackend::with_buffer(
            &mut buffer,
            (size.width, size.height),
        ))
        .into_drawing_area();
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
        if is_flag(&s.metric) {
            // Two values, two colours: a swatch each, no continuous bar.
            bar_area.draw(&Text::new(
                format!("{} (0/1 flag)", s.metric),
                (0, 14),
                (FONT, 14).into_font(),
            ))?;
            for (k, value) in [1.0, 0.0].into_iter().enumerate() {
                let colour = self.scale.colour(value).unwrap_or(MASK);
                let y = 44 + 28 * k as i32;
                bar_area.draw(&Rectangle::new([(0, y), (22, y + 20)], colour.filled()))?;
                bar_area.draw(&Rectangle::new(
                    [(0, y), (22, y + 20)],
                    BLACK.stroke_width(1),
                ))?;
                bar_area.draw(&Text::new(
                    format!(
                        "{} ({})",
                        value as u8,
                        if value > 0.5 { "yes" } else { "no" }
                    ),
                    (32, y + 3),
                    (FONT, 14).into_font(),
                ))?;
            }
        } else {
            draw_colour_bar(
                &bar_area,
                &self.scale,
                &format!("{}{units}{scale_note}", s.metric),
            )?;
        }
        let mut rows = vec![(Swatch::Mask, "unreachable".to_string())];
        let (below, above) = self.clipped;
        if below + above > 0 {
            let source = match self.range {
                RangeChoice::Percentiles => "1st-99th percentile",
                _ => "given range",
            };
            rows.push((Swatch::Blank, format!("colours: {source}")));
            let cells = |n: usize| {
                if n == 1 {
                    "1 cell".to_string()
                } else {
                    format!("{n} cells")
                }
            };
            let beyond = match (below, above) {
                (b, 0) => format!("{} below it", cells(b)),
                (0, a) => format!("{} above it", cells(a)),
                (b, a) => format!("{} below, {a} above it", cells(b)),
            };
            rows.push((Swatch::Blank, beyond));
            rows.push((Swatch::Blank, "drawn in the end colours".to_string()));
        }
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
    /// The colour range (low, high); None: the robust default ([`ColourScale::robust`]).
    pub range: Option<(f64, f64)>,
    /// An atlas (atlas.csv, atlas.h5 or its folder) whose points are overlaid.
    pub atlas: Option<PathBuf>,
    /// The picture; default [`slice_file_name`] beside the map.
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
    /// The colour range and the cells beyond it ([`Heatmap::range_text`]).
    pub range: String,
}

/// The default name of a `hexamap plot` picture: `plot-` (so it never takes the name of
/// a run's own picture), the metric, the shown axes, and the fixed grid axes with their
/// values and units: `plot-cond-x-z-at-y0mm.png`, `plot-fe_min-x-y-at-z-450mm-roll10deg.png`.
pub fn slice_file_name(slice: &Slice) -> String {
    let mut name = format!("plot-{}-{}-{}", slice.metric, slice.x.name, slice.y.name);
    for (k, (axis, value)) in slice.fixed.iter().enumerate() {
        let unit = if ["x", "y", "z"].contains(&axis.as_str()) {
            "mm"
        } else {
            "deg"
        };
        name.push_str(if k == 0 { "-at-" } else { "-" });
        name.push_str(&format!("{axis}{}{unit}", coordinate_text(*value)));
    }
    name.push_str(".png");
    name
}

/// `hexamap plot`: cuts the slice, draws it and writes the picture (saying so in a note
/// when it replaces a file).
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
            .join(slice_file_name(&slice))
    });
    let mut notes = slice.notes.clone();
    let heatmap = Heatmap::with_range(slice, log, options.range, &atlas)?;
    if options.atlas.is_some() && heatmap.points.is_empty() {
        notes.push("no atlas point lies on this slice".into());
    }
    if output.exists() {
        notes.push(format!("replacing the existing {}", output.display()));
    }
    super::render(&heatmap, &output, options.size)?;
    Ok(PlotOutcome {
        output,
        notes,
        points: heatmap.points.len(),
        range: heatmap.range_text(),
    })
}

#[cfg(test)]
mod tests;
