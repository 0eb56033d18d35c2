//! The paper's Fig. 3 for a path study: the robot drawn in an orthographic 3-D view at a
//! few points of the path with the zero-torque force ellipsoid at Pc ([`RobotFigure`]),
//! and the ellipsoid's three semi-axes against the path coordinate ([`SemiAxesFigure`],
//! with det_jx_n below them, whose sign change marks the parallel singularity).
//!
//! [`Figure3Data::from_study`] evaluates the study's path with the library's metrics (a
//! path has a few hundred poses: recomputing is cheaper than reading the map back), and
//! [`write_pictures`] renders both pictures into a run's output folder.

use super::Picture;
use super::robot::{ForceEllipsoid, Part, RobotPoints, Segment, View};
use super::{DrawError, FONT, Figure, PlotError, Size, render};
use crate::input::study::Study;
use crate::kinematics::Pose;
use crate::metrics::{MetricSettings, evaluate};
use crate::robot::{Robot, Vec3, WorkingMode};
use crate::sampling::Sampler;
use crate::units::to_mm;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The robot and its ellipsoid at one point of the path.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Index of the pose in the path.
    pub index: usize,
    /// Path coordinate (mm).
    pub s_mm: f64,
    pub pose: Pose,
    pub points: RobotPoints,
    pub ellipsoid: ForceEllipsoid,
}

/// Everything the two Fig. 3 pictures draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure3Data {
    /// A title naming the study and the robot.
    pub title: String,
    /// The path's start and end in edge units (x, y, z mm; roll, pitch, yaw deg).
    pub from: [f64; 6],
    pub to: [f64; 6],
    /// Path coordinate of every pose (mm): the distance of Pc from the path's start, or,
    /// on a path that only turns the platform, the path parameter × 100 (%).
    pub s_mm: Vec<f64>,
    /// True when `s_mm` is the path parameter in % (the path does not move Pc).
    pub s_is_percent: bool,
    /// `fe_min`, `fe_mid`, `fe_max` per pose (N per N·m); `None` where unreachable.
    pub fe: [Vec<Option<f64>>; 3],
    /// `det_jx_n` per pose; `None` where unreachable.
    pub det_jx_n: Vec<Option<f64>>,
    /// The poses drawn in the robot picture.
    pub snapshots: Vec<Snapshot>,
    /// Drawing scale of the ellipsoids: metres drawn per N/(N·m).
    pub scale: f64,
}

/// 1, 2, 3 or 5 times a power of ten, the largest not above `value` (> 0).
pub fn nice_below(value: f64) -> f64 {
    let power = 10f64.powf(value.log10().floor());
    [5.0, 3.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&v| v <= value * (1.0 + 1e-12))
        .unwrap_or(power)
}

impl Figure3Data {
    /// Evaluates the path of `study` (read from `file`, named in errors). `at` chooses the
    /// drawn points by path coordinate (mm, or % on a turning-only path); each snaps to
    /// the nearest reachable pose. Default: the start, the middle and the end.
    pub fn from_study(study: &Study, file: &Path, at: Option<&[f64]>) -> Result<Self, PlotError> {
        let Sampler::Path(path) = &study.sampler else {
            return Err(PlotError::Input {
                path: file.into(),
                message: format!(
                    "the Fig. 3 pictures need a path study ([sampler] kind = \"path\"), this one is a {}",
                    study.sampler.kind()
                ),
            });
        };
        let poses: Vec<Pose> = (0..path.len()).map(|i| path.pose(i)).collect();
        let s_is_percent = path.length() == 0.0;
        let s_mm: Vec<f64> = (0..path.len())
            .map(|i| {
                if s_is_percent {
                    100.0 * path.parameter(i)
                } else {
                    to_mm(path.path_coordinate(i))
                }
            })
            .collect();
        let title = format!(
            "{}: robot `{}` ({}), zero-torque force ellipsoids",
            study.name,
            study.robot.name,
            study.mode.name()
        );
        Self::from_poses(
            &study.robot,
            study.mode,
            &study.settings,
            &poses,
            s_mm,
            s_is_percent,
            title,
            at,
        )
        .map_err(|message| PlotError::Input {
            path: file.into(),
            message,
        })
    }

    /// The pictures' data for any sequence of poses with their path coordinates.
    #[allow(clippy::too_many_arguments)]
    pub fn from_poses(
        robot: &Robot,
        mode: WorkingMode,
        settings: &MetricSettings,
        poses: &[Pose],
        s_mm: Vec<f64>,
        s_is_percent: bool,
        title: String,
        at: Option<&[f64]>,
    ) -> Result<Self, String> {
        let results: Vec<_> = poses
            .iter()
            .map(|p| evaluate(robot, p, mode, settings))
            .collect();
        let fe = [0, 1, 2].map(|k| {
            results
                .iter()
                .map(|r| r.as_ref().ok().map(|m| m.fe[k]))
                .collect::<Vec<_>>()
        });
        let det_jx_n = results
            .iter()
            .map(|r| r.as_ref().ok().map(|m| m.det_jx_n))
            .collect();
        let (first, last) = (s_mm[0], s_mm[s_mm.len() - 1]);
        let default = [first, 0.5 * (first + last), last];
        let wanted = at.unwrap_or(&default);
        if let Some(bad) = wanted.iter().find(|s| !s.is_finite()) {
            return Err(format!(
                "the drawn points must be finite path coordinates in mm, got {bad}"
            ));
        }
        if wanted.is_empty() {
            return Err("no drawn point: give at least one path coordinate".into());
        }
        let reachable: Vec<usize> = (0..poses.len()).filter(|&i| results[i].is_ok()).collect();
        if reachable.is_empty() {
            return Err("no pose of the path is reachable: there is nothing to draw".into());
        }
        let mut snapshots: Vec<Snapshot> = Vec::new();
        for &s in wanted {
            let index = *reachable
                .iter()
                .min_by(|&&a, &&b| (s_mm[a] - s).abs().total_cmp(&(s_mm[b] - s).abs()))
                .expect("not empty");
            if snapshots.iter().any(|o| o.index == index) {
                continue;
            }
            let pose = poses[index];
            let points = RobotPoints::at(robot, &pose, mode).map_err(|e| e.to_string())?;
            let ellipsoid =
                ForceEllipsoid::at(robot, &pose, mode, settings).map_err(|e| e.to_string())?;
            snapshots.push(Snapshot {
                index,
                s_mm: s_mm[index],
                pose,
                points,
                ellipsoid,
            });
        }
        // The largest drawn semi-axis about half the mean rod length, rounded down to a
        // scale that reads well.
        let largest = snapshots
            .iter()
            .map(|s| s.ellipsoid.semi_axes[2])
            .fold(0.0, f64::max);
        let rod = robot.chains.iter().map(|c| c.h).sum::<f64>() / 6.0;
        let scale = if largest > 0.0 && largest.is_finite() {
            nice_below(0.5 * rod / largest)
        } else {
            1e-3
        };
        let (from, to) = (poses[0].to_mm_deg(), poses[poses.len() - 1].to_mm_deg());
        Ok(Figure3Data {
            title,
            from,
            to,
            s_mm,
            s_is_percent,
            fe,
            det_jx_n,
            snapshots,
            scale,
        })
    }

    /// The label of the path coordinate axis.
    pub fn s_label(&self) -> String {
        let (a, b) = (self.from, self.to);
        if self.s_is_percent {
            "path parameter (%)".into()
        } else {
            format!(
                "path coordinate s (mm): Pc from ({:.0}, {:.0}, {:.0}) to ({:.0}, {:.0}, {:.0}) mm",
                a[0], a[1], a[2], b[0], b[1], b[2]
            )
        }
    }

    /// Where det_jx_n changes sign between two consecutive reachable poses: the path
    /// coordinates (mm) of the parallel (type II) singularities, interpolated linearly.
    pub fn parallel_singularities(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for i in 1..self.s_mm.len() {
            if let (Some(a), Some(b)) = (self.det_jx_n[i - 1], self.det_jx_n[i])
                && (a < 0.0) != (b < 0.0)
            {
                let t = a / (a - b);
                out.push(self.s_mm[i - 1] + t * (self.s_mm[i] - self.s_mm[i - 1]));
            }
        }
        out
    }

    /// The scale as the pictures state it.
    pub fn scale_text(&self) -> String {
        format!(
            "ellipsoid scale: 1 N per N·m drawn as {} mm",
            fmt_number(to_mm(self.scale))
        )
    }
}

/// A number with no trailing zeros (`20`, `0.5`).
fn fmt_number(v: f64) -> String {
    let text = format!("{v:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A plotted line with gaps: its runs of (x, y) points.
pub type Runs = Vec<Vec<(f64, f64)>>;

/// The runs of consecutive defined values of `ys` against `xs`: where a value is missing
/// (an unreachable pose, a failed sample) the line breaks instead of dropping to zero.
pub fn runs(xs: &[f64], ys: &[Option<f64>]) -> Runs {
    let mut out: Runs = Vec::new();
    let mut current = Vec::new();
    for (x, y) in xs.iter().zip(ys) {
        match y {
            Some(y) if y.is_finite() => current.push((*x, *y)),
            _ => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// Colours of the three semi-axes, shared by both pictures.
pub const AXIS_COLOURS: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];
/// Names of the three semi-axes, as the map's columns.
pub const AXIS_NAMES: [&str; 3] = ["fe_min", "fe_mid", "fe_max"];

pub(super) fn part_style(part: Part) -> ShapeStyle {
    match part {
        Part::Base => RGBColor(90, 90, 90).stroke_width(2),
        Part::MotorAxis => BLACK.stroke_width(3),
        Part::Arm => RGBColor(31, 90, 180).stroke_width(4),
        Part::Rod => RGBColor(230, 140, 20).stroke_width(2),
        Part::Platform => RGBColor(40, 140, 60).stroke_width(3),
        Part::Tool => BLACK.stroke_width(2),
    }
}

/// Picture-plane coordinates (m) to pixels of one panel, with equal scales on both axes
/// (y upwards on the page).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Pixels per metre.
    pub pixels_per_m: f64,
    /// The picture-plane point drawn at the panel's centre.
    pub centre: (f64, f64),
    /// The panel's centre in pixels.
    pub centre_px: (f64, f64),
}

impl Frame {
    /// The frame that fits `bounds` (x min, x max, y min, y max, m) into a panel of
    /// `size` pixels with `margin` pixels around.
    pub fn fit(bounds: [f64; 4], size: (u32, u32), margin: f64) -> Frame {
        let (w, h) = (size.0 as f64 - 2.0 * margin, size.1 as f64 - 2.0 * margin);
        let (dx, dy) = (bounds[1] - bounds[0], bounds[3] - bounds[2]);
        let pixels_per_m = (w / dx.max(1e-9)).min(h / dy.max(1e-9)).max(1e-9);
        Frame {
            pixels_per_m,
            centre: (0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3])),
            centre_px: (size.0 as f64 / 2.0, size.1 as f64 / 2.0),
        }
    }

    pub fn px(&self, p: (f64, f64)) -> (i32, i32) {
        (
            (self.centre_px.0 + (p.0 - self.centre.0) * self.pixels_per_m).round() as i32,
            (self.centre_px.1 - (p.1 - self.centre.1) * self.pixels_per_m).round() as i32,
        )
    }
}

/// Fig. 3 (a): the robot at each snapshot, side by side, same view and scale.
#[derive(Debug, Clone)]
pub struct RobotFigure<'a> {
    pub data: &'a Figure3Data,
    pub view: View,
}

/// Length of the motor-axis strokes (m).
const AXIS_STROKE: f64 = 0.06;
/// Points on each drawn ellipse.
const ELLIPSE_POINTS: usize = 96;

impl RobotFigure<'_> {
    /// Every picture-plane point the panels draw, for a common frame.
    fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut add = |(x, y): (f64, f64)| {
            b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
        };
        for s in &self.data.snapshots {
            for seg in s.points.segments(AXIS_STROKE) {
                add(self.view.project(seg.from));
                add(self.view.project(seg.to));
            }
            for p in s
                .ellipsoid
                .outline(&self.view, self.data.scale, ELLIPSE_POINTS)
            {
                add(p);
            }
        }
        b
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        snapshot: &Snapshot,
        bounds: [f64; 4],
        text_size: u32,
    ) -> Result<(), DrawError> {
        let e = &snapshot.ellipsoid;
        // Two lines: the place on the path, then the semi-axes.
        let place = format!(
            "s = {} {}",
            fmt_number((snapshot.s_mm * 10.0).round() / 10.0),
            if self.data.s_is_percent { "%" } else { "mm" },
        );
        let axes = format!(
            "fe_min {:.3}, fe_mid {:.3}, fe_max {:.3}",
            e.semi_axes[0], e.semi_axes[1], e.semi_axes[2]
        );
        let area = area.titled(&place, (FONT, text_size))?;
        let area = area.titled(&axes, (FONT, text_size))?;
        let frame = Frame::fit(bounds, area.dim_in_pixel(), 12.0);
        let view = &self.view;
        let px = |p: Vec3| frame.px(view.project(p));
        // Painter's order: the farthest strokes first.
        let mut segments: Vec<Segment> = snapshot.points.segments(AXIS_STROKE);
        segments.sort_by(|a, b| {
            let depth = |s: &Segment| view.depth(s.from + s.to);
            depth(a).total_cmp(&depth(b))
        });
        for s in &segments {
            area.draw(&PathElement::new(
                vec![px(s.from), px(s.to)],
                part_style(s.part),
            ))?;
        }
        for p in snapshot.points.ps.iter().chain(&snapshot.points.pa) {
            area.draw(&Circle::new(px(*p), 3, BLACK.filled()))?;
        }
        for p in &snapshot.points.pi {
            area.draw(&Circle::new(px(*p), 3, RGBColor(40, 140, 60).filled()))?;
        }
        // The ellipsoid at Pc: its silhouette, its principal ellipses and its semi-axes.
        let outline: Vec<(i32, i32)> = e
            .outline(view, self.data.scale, ELLIPSE_POINTS)
            .into_iter()
            .map(|p| frame.px(p))
            .collect();
        area.draw(&Polygon::new(
            outline.clone(),
            RGBColor(214, 39, 40).mix(0.12),
        ))?;
        let mut closed = outline;
        closed.push(closed[0]);
        area.draw(&PathElement::new(
            closed,
            RGBColor(150, 30, 30).stroke_width(1),
        ))?;
        for ellipse in e.principal_ellipses(ELLIPSE_POINTS) {
            let mut line: Vec<(i32, i32)> = ellipse
                .iter()
                .map(|f| px(e.drawn(*f, self.data.scale)))
                .collect();
            line.push(line[0]);
            area.draw(&PathElement::new(line, RGBColor(150, 30, 30).mix(0.5)))?;
        }
        for k in 0..3 {
            let f = e.directions[k] * e.semi_axes[k];
            let (a, b) = (e.drawn(-f, self.data.scale), e.drawn(f, self.data.scale));
            area.draw(&PathElement::new(
                vec![px(a), px(b)],
                AXIS_COLOURS[k].stroke_width(3),
            ))?;
        }
        area.draw(&Circle::new(px(e.centre), 4, BLACK.filled()))?;
        self.draw_triad(&area, &frame)
    }

    /// World axes x, y, z (100 mm) at the base centre, for orientation.
    fn draw_triad<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        frame: &Frame,
    ) -> Result<(), DrawError> {
        let origin = frame.px(self.view.project(Vec3::zeros()));
        for (axis, name) in [(Vec3::x(), "x"), (Vec3::y(), "y"), (Vec3::z(), "z")] {
            let tip = frame.px(self.view.project(axis * 0.1));
            area.draw(&PathElement::new(vec![origin, tip], BLACK.stroke_width(1)))?;
            area.draw(&Text::new(name, (tip.0 + 3, tip.1 - 6), (FONT, 13)))?;
        }
        Ok(())
    }
}

impl Figure for RobotFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        // The report shows pictures at most 1000 px wide: text grows with a wider
        // picture so that it still reads at 14 px or more there.
        let (width, _) = area.dim_in_pixel();
        let k = (width as f64 / 1000.0).max(1.0);
        let size = |px: f64| (px * k).round() as u32;
        let area = area.titled(&self.data.title, (FONT, size(20.0)))?;
        let (_, height) = area.dim_in_pixel();
        let line = size(18.0);
        let (body, legend) = area.split_vertically(height.saturating_sub(2 * line + 12));
        let legend_lines = [
            format!(
                "{}. Semi-axes: fe_min red, fe_mid green, fe_max blue (N per N·m).",
                self.data.scale_text()
            ),
            "Arms blue, rods orange, platform green, base grey; world axes 100 mm.".to_string(),
        ];
        for (i, text) in legend_lines.iter().enumerate() {
            legend.draw(&Text::new(
                text.as_str(),
                (10, 4 + (line as i32) * i as i32),
                (FONT, size(14.0)),
            ))?;
        }
        let n = self.data.snapshots.len().max(1);
        let panels = body.split_evenly((1, n));
        let bounds = self.bounds();
        for (panel, snapshot) in panels.iter().zip(&self.data.snapshots) {
            self.draw_panel(panel, snapshot, bounds, size(14.0))?;
        }
        Ok(())
    }
}

/// Fig. 3 (b): the three semi-axes against the path coordinate, and det_jx_n below.
#[derive(Debug, Clone)]
pub struct SemiAxesFigure<'a> {
    pub data: &'a Figure3Data,
}

impl SemiAxesFigure<'_> {
    /// The lines the top panel draws: per semi-axis, its name and its runs of (s, value).
    pub fn series(&self) -> [(&'static str, Runs); 3] {
        [0, 1, 2].map(|k| (AXIS_NAMES[k], runs(&self.data.s_mm, &self.data.fe[k])))
    }

    /// The lines of the bottom panel: det_jx_n's runs.
    pub fn det_series(&self) -> Runs {
        runs(&self.data.s_mm, &self.data.det_jx_n)
    }
}

/// The smallest and largest value of some runs, padded, for an axis range.
fn value_range<'a>(runs: impl Iterator<Item = &'a Vec<(f64, f64)>>, zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, y) in runs.flatten() {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12);
    (lo - pad, hi + pad)
}

impl Figure for SemiAxesFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let data = self.data;
        let (_, height) = area.dim_in_pixel();
        let (top, bottom) = area.split_vertically(height * 62 / 100);
        let s0 = data.s_mm[0];
        let s1 = data.s_mm[data.s_mm.len() - 1];
        let (s0, s1) = if s1 > s0 { (s0, s1) } else { (s0, s0 + 1.0) };
        let series = self.series();
        let (_, hi) = value_range(series.iter().flat_map(|(_, r)| r), true);
        let mut chart = ChartBuilder::on(&top)
            .caption(
                "Zero-torque force ellipsoid: semi-axes along the path",
                (FONT, 20),
            )
            .margin(12)
            // Room for the last x tick's label, centred on the right edge.
            .margin_right(32)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(s0..s1, 0.0..hi)?;
        chart
            .configure_mesh()
            .y_desc("semi-axis (N per N·m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()?;
        for snapshot in &data.snapshots {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(snapshot.s_mm, 0.0), (snapshot.s_mm, hi)],
                RGBColor(160, 160, 160).stroke_width(1),
            )))?;
        }
        let singular = data.parallel_singularities();
        for &s in &singular {
            chart
                .draw_series(DashedLineSeries::new(
                    [(s, 0.0), (s, hi)],
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))?
                .label(format!("det_jx_n = 0 (type II) at s = {s:.1}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        for (k, (name, runs)) in series.into_iter().enumerate() {
            let colour = AXIS_COLOURS[k];
            for (i, run) in runs.into_iter().enumerate() {
                let drawn = chart.draw_series(LineSeries::new(run, colour.stroke_width(2)))?;
                if i == 0 {
                    drawn.label(name).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;

        let det = self.det_series();
        let (lo, hi) = value_range(det.iter(), true);
        let mut chart = ChartBuilder::on(&bottom)
            .margin(12)
            .margin_right(32)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(s0..s1, lo..hi)?;
        chart
            .configure_mesh()
            .x_desc(data.s_label())
            .y_desc("det_jx_n")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(s0, 0.0), (s1, 0.0)],
            BLACK.stroke_width(1),
        )))?;
        for &s in &singular {
            chart.draw_series(DashedLineSeries::new(
                [(s, lo), (s, hi)],
                6,
                4,
                BLACK.stroke_width(1),
            ))?;
        }
        for run in det {
            chart.draw_series(LineSeries::new(run, RGBColor(120, 60, 160).stroke_width(2)))?;
        }
        Ok(())
    }
}

/// File names of the two pictures in a run's output folder.
pub const ROBOT_PICTURE: &str = "fig3-robot";
pub const SEMI_AXES_PICTURE: &str = "fig3-semi-axes";

/// Renders both Fig. 3 pictures of `data` into `folder` as `fig3-robot.<ext>` (the robot
/// seen in `view`) and `fig3-semi-axes.<ext>`, one pair per extension (`png`, `svg`);
/// returns the files.
pub fn write_figures(
    data: &Figure3Data,
    view: View,
    folder: &Path,
    extensions: &[&str],
    robot_size: Size,
    axes_size: Size,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    for ext in extensions {
        let robot = folder.join(format!("{ROBOT_PICTURE}.{ext}"));
        render(&RobotFigure { data, view }, &robot, robot_size)?;
        let axes = folder.join(format!("{SEMI_AXES_PICTURE}.{ext}"));
        render(&SemiAxesFigure { data }, &axes, axes_size)?;
        files.extend([robot, axes]);
    }
    Ok(files)
}

/// Default sizes of the two pictures.
pub const ROBOT_SIZE: Size = Size {
    width: 1500,
    height: 620,
};
pub const SEMI_AXES_SIZE: Size = Size {
    width: 1000,
    height: 700,
};

/// The default Fig. 3 pictures of a path study's finished run, into its output `folder`
/// (PNG, captioned for the run's report), and the report's lines saying where det_jx
/// changes sign along the path: the hook `plot::defaults::path_pictures` calls.
pub fn path_pictures(
    folder: &Path,
    study: &Study,
) -> Result<(Vec<Picture>, Vec<String>), PlotError> {
    // Errors name the study as the run stored it.
    let data = Figure3Data::from_study(study, &folder.join("study.toml"), None)?;
    let files = write_figures(
        &data,
        View::default(),
        folder,
        &["png"],
        ROBOT_SIZE,
        SEMI_AXES_SIZE,
    )?;
    let captions = [
        format!(
            "The robot at s = {} mm with the zero-torque force ellipsoid at Pc ({})",
            data.snapshots
                .iter()
                .map(|s| fmt_number((s.s_mm * 10.0).round() / 10.0))
                .collect::<Vec<_>>()
                .join(", "),
            data.scale_text()
        ),
        "fe_min, fe_mid and fe_max along the path, det_jx_n below (the paper's Fig. 3)".into(),
    ];
    let unit = if data.s_is_percent {
        "% of the path"
    } else {
        "mm"
    };
    let mut lines: Vec<String> = data
        .parallel_singularities()
        .iter()
        .map(|s| {
            format!(
                "det_jx changes sign (type II singularity) at s = {} {unit} along the path (between two of its poses, by linear interpolation of det_jx_n)",
                fmt_number((s * 1000.0).round() / 1000.0)
            )
        })
        .collect();
    if lines.is_empty() {
        lines.push("det_jx keeps its sign along the whole path (no type II singularity crossed between reachable poses)".into());
    }
    let pictures = files
        .into_iter()
        .zip(captions)
        .map(|(path, caption)| Picture { path, caption })
        .collect();
    Ok((pictures, lines))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_scales() {
        assert_eq!(nice_below(0.0283), 0.02);
        assert_eq!(nice_below(0.035), 0.03);
        assert_eq!(nice_below(0.05), 0.05);
        assert_eq!(nice_below(0.0999), 0.05);
        assert_eq!(nice_below(1.7), 1.0);
    }

    #[test]
    fn runs_break_at_gaps() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let ys = [
            Some(1.0),
            None,
            Some(2.0),
            Some(3.0),
            Some(f64::NAN),
            Some(4.0),
        ];
        assert_eq!(
            runs(&xs, &ys),
            vec![
                vec![(0.0, 1.0)],
                vec![(2.0, 2.0), (3.0, 3.0)],
                vec![(5.0, 4.0)]
            ]
        );
    }

    #[test]
    fn frame_keeps_equal_scales() {
        let f = Frame::fit([0.0, 2.0, 0.0, 1.0], (420, 420), 10.0);
        assert_eq!(f.pixels_per_m, 200.0);
        assert_eq!(f.px((1.0, 0.5)), (210, 210));
        assert_eq!(f.px((2.0, 1.0)), (410, 110));
    }
}
