//! The design run's views of its designs, and its pictures: the variables in parallel
//! coordinates ([`VariablesFigure`]), the best robot at its task beside the start
//! ([`DesignRobotFigure`]), and [`run_pictures`], which draws every design picture of a
//! finished run from its files.

use super::design::{
    BEST, CONVERGENCE_PICTURE, CONVERGENCE_SIZE, DesignRun, FEASIBLE, FRONT, PARETO_PICTURE,
    PARETO_SIZE, ROBOT_PICTURE, ROBOT_SIZE, START, VARIABLES_PICTURE, VARIABLES_SIZE,
};
use super::design_charts::{ConvergenceFigure, ParetoFigure};
use super::figure3::{Frame, part_style};
use super::robot::{RobotPoints, Segment, View};
use super::{DrawError, FONT, Figure, Picture, PlotError, render};
use crate::input::design_study::DesignStudy;
use crate::input::study::Study;
use crate::kinematics::Pose;
use crate::robot::Vec3;
use crate::sampling::{Sampler, coordinate_index};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The variables of every feasible design, each on its own vertical axis normalised to
/// its bounds (0 at the low bound, 1 at the high one): feasible designs faint, the front
/// strong, the start dashed, the best thick.
#[derive(Debug, Clone)]
pub struct VariablesFigure<'a> {
    pub run: &'a DesignRun,
    /// Each variable's (low, high) bounds, in [`DesignRun::variables`] order.
    pub bounds: Vec<(f64, f64)>,
    pub title: String,
}

impl VariablesFigure<'_> {
    /// A design's polyline: (axis, normalised value) for each variable with a value.
    pub fn line(&self, values: &[f64]) -> Vec<(f64, f64)> {
        values
            .iter()
            .zip(&self.bounds)
            .enumerate()
            .filter(|(_, (v, _))| v.is_finite())
            .map(|(i, (&v, &(lo, hi)))| {
                let span = hi - lo;
                let t = if span > 0.0 { (v - lo) / span } else { 0.5 };
                (i as f64, t)
            })
            .collect()
    }
}

impl Figure for VariablesFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let body = area.titled(&self.title, (FONT, 20))?;
        let n = self.run.variables.len().max(1) as f64;
        let mut chart = ChartBuilder::on(&body)
            .margin(20)
            .margin_bottom(60)
            // Room on the right for the legend.
            .build_cartesian_2d(-0.4..n + 0.9, -0.04..1.04)?;
        let run = self.run;
        let feasible = run.rows.iter().filter(|r| r.feasible && !r.pareto);
        chart
            .draw_series(
                feasible.map(|r| PathElement::new(self.line(&r.variables), FEASIBLE.mix(0.18))),
            )?
            .label("feasible design")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], FEASIBLE));
        chart
            .draw_series(run.rows.iter().filter(|r| r.pareto).map(|r| {
                PathElement::new(self.line(&r.variables), FRONT.mix(0.85).stroke_width(2))
            }))?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], FRONT.stroke_width(2)));
        if let Some(row) = run.best.and_then(|d| run.row(d)) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    self.line(&row.variables),
                    BEST.stroke_width(4),
                )))?
                .label(format!("best (design {})", row.design))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BEST.stroke_width(4)));
        }
        if let Some(row) = run.start.and_then(|d| run.row(d)) {
            chart
                .draw_series(DashedLineSeries::new(
                    self.line(&row.variables),
                    8,
                    5,
                    START.stroke_width(3),
                ))?
                .label("start (design 1)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], START.stroke_width(3))
                });
        }
        // The axes, their bounds and their names.
        for (i, (name, &(lo, hi))) in run.variables.iter().zip(&self.bounds).enumerate() {
            let x = i as f64;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, 0.0), (x, 1.0)],
                BLACK.stroke_width(1),
            )))?;
            let label = |v: f64| super::colour::short_number(v);
            let (top, bottom) = (
                chart.backend_coord(&(x, 1.0)),
                chart.backend_coord(&(x, 0.0)),
            );
            let centred = |text: String, at: (i32, i32), size: u32| {
                let style = TextStyle::from((FONT, size).into_font()).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Top,
                    ),
                );
                Text::new(text, at, style)
            };
            area.draw(&centred(label(hi), (top.0, top.1 - 18), 12))?;
            area.draw(&centred(label(lo), (bottom.0, bottom.1 + 4), 12))?;
            area.draw(&centred(name.clone(), (bottom.0, bottom.1 + 22), 14))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}

/// One robot of [`DesignRobotFigure`]: its points at the pose, or why it has none.
#[derive(Debug, Clone)]
pub struct RobotPanel {
    pub caption: String,
    pub points: Result<RobotPoints, String>,
}

/// The best robot at the centre pose of its task, beside the start robot at the same pose,
/// same view and scale.
#[derive(Debug, Clone)]
pub struct DesignRobotFigure {
    pub panels: Vec<RobotPanel>,
    pub title: String,
    pub view: View,
}

/// Length of the motor-axis strokes (m).
const AXIS_STROKE: f64 = 0.06;

impl DesignRobotFigure {
    fn bounds(&self) -> [f64; 4] {
        let mut b: [f64; 4] = [-0.1, 0.1, -0.1, 0.1];
        for points in self.panels.iter().filter_map(|p| p.points.as_ref().ok()) {
            for seg in points.segments(AXIS_STROKE) {
                for p in [seg.from, seg.to] {
                    let (x, y) = self.view.project(p);
                    b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
                }
            }
        }
        b
    }
}

impl Figure for DesignRobotFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = area.titled(&self.title, (FONT, 20))?;
        let height = area.dim_in_pixel().1;
        let (body, legend) = area.split_vertically(height.saturating_sub(28));
        legend.draw(&Text::new(
            "Arms blue, rods orange, platform green, base grey, tool black; world axes 100 mm; same scale in both panels.",
            (10, 4),
            (FONT, 14),
        ))?;
        let bounds = self.bounds();
        let view = &self.view;
        let panels = body.split_evenly((1, self.panels.len().max(1)));
        for (panel, robot) in panels.iter().zip(&self.panels) {
            let panel = panel.titled(&robot.caption, (FONT, 15))?;
            let frame = Frame::fit(bounds, panel.dim_in_pixel(), 14.0);
            let px = |p: Vec3| frame.px(view.project(p));
            let points = match &robot.points {
                Ok(points) => points,
                Err(why) => {
                    panel.draw(&Text::new(why.clone(), (20, 30), (FONT, 14)))?;
                    continue;
                }
            };
            let mut segments: Vec<Segment> = points.segments(AXIS_STROKE);
            segments.sort_by(|a, b| {
                let depth = |s: &Segment| view.depth(s.from + s.to);
                depth(a).total_cmp(&depth(b))
            });
            for s in &segments {
                panel.draw(&PathElement::new(
                    vec![px(s.from), px(s.to)],
                    part_style(s.part),
                ))?;
            }
            for p in points.ps.iter().chain(&points.pa) {
                panel.draw(&Circle::new(px(*p), 3, BLACK.filled()))?;
            }
            panel.draw(&Circle::new(px(points.pc), 4, BLACK.filled()))?;
            let origin = px(Vec3::zeros());
            for (axis, name) in [(Vec3::x(), "x"), (Vec3::y(), "y"), (Vec3::z(), "z")] {
                let tip = px(axis * 0.1);
                panel.draw(&PathElement::new(vec![origin, tip], BLACK.stroke_width(1)))?;
                panel.draw(&Text::new(name, (tip.0 + 3, tip.1 - 6), (FONT, 13)))?;
            }
        }
        Ok(())
    }
}

/// The centre pose of a task: a grid's fixed pose with each axis at the middle of its
/// range; any other sampler's middle pose.
pub fn task_centre(study: &Study) -> Pose {
    match &study.sampler {
        Sampler::Grid(grid) => {
            let mut c = grid.fixed();
            for axis in grid.axes() {
                let (lo, hi) = axis
                    .values
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    });
                if let Ok(k) = coordinate_index(axis.name()) {
                    c[k] = 0.5 * (lo + hi);
                }
            }
            Pose::from_coordinates(c)
        }
        sampler => sampler.pose(sampler.len() / 2),
    }
}

/// The variables' bounds: from the run's `design-study.toml` (`study`, when it loaded),
/// else the smallest and largest value in designs.csv.
fn variable_bounds(run: &DesignRun, study: Option<&DesignStudy>) -> Vec<(f64, f64)> {
    run.variables
        .iter()
        .enumerate()
        .map(|(i, name)| {
            if let Some(v) = study.and_then(|s| s.variables.iter().find(|v| &v.name == name)) {
                return (v.low, v.high);
            }
            run.rows
                .iter()
                .map(|r| r.variables[i])
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                })
        })
        .collect()
}

/// The robot panels: the best robot (best.toml) and the start robot (the task robot of
/// design-study.toml), at the centre pose of best-task.toml's task.
fn robot_figure(
    run: &DesignRun,
    study: Option<&DesignStudy>,
    name: &str,
) -> Result<DesignRobotFigure, PlotError> {
    let folder = &run.folder;
    let task_path = folder.join("best-task.toml");
    let task = Study::load(&task_path).map_err(|e| PlotError::Input {
        path: task_path.clone(),
        message: e.to_string(),
    })?;
    let best_path = folder.join("best.toml");
    let best = crate::input::robot_file::load(&best_path.to_string_lossy()).map_err(|e| {
        PlotError::Input {
            path: best_path.clone(),
            message: e.to_string(),
        }
    })?;
    let pose = task_centre(&task);
    let at = |robot, mode| RobotPoints::at(robot, &pose, mode).map_err(|e| e.to_string());
    let mm = pose.to_mm_deg();
    let mut panels = vec![RobotPanel {
        caption: match run.best.and_then(|d| run.row(d)) {
            Some(row) if !row.feasible => format!(
                "best: design {} (infeasible: the closest to the constraints)",
                row.design
            ),
            _ => format!("best: design {}", run.best.unwrap_or(0)),
        },
        points: at(&best, task.mode),
    }];
    if let Some(study) = study {
        panels.push(RobotPanel {
            caption: if run.start.is_some() {
                "start: design 1 (the study's robot)".into()
            } else {
                "the study's robot".into()
            },
            points: at(&study.task.robot, study.task.mode),
        });
    }
    Ok(DesignRobotFigure {
        panels,
        title: format!(
            "{name}: the best robot at the task's centre pose ({})",
            mm.map(super::colour::coordinate_text).join(", ")
        ),
        view: View::default(),
    })
}

/// Draws the design pictures of the finished run `run` (PNG) into its folder: the
/// convergence, the Pareto front (several objectives), the variables and the best robot.
/// Returns the pictures, captioned, and notes on what was not drawn or assumed.
pub fn run_pictures(run: &DesignRun) -> Result<(Vec<Picture>, Vec<String>), PlotError> {
    let folder = &run.folder;
    let mut notes = Vec::new();
    let mut pictures = Vec::new();
    let study_path = folder.join("design-study.toml");
    let study = match DesignStudy::load(&study_path) {
        Ok(study) => Some(study),
        Err(e) => {
            notes.push(format!(
                "{}: not loaded ({e}): the variables' bounds are their extremes in designs.csv and the start robot is not drawn",
                study_path.display()
            ));
            None
        }
    };
    let name = run.summary["study"]
        .as_str()
        .unwrap_or("design")
        .to_string();
    let mut add = |stem: &str, caption: String| {
        let path = folder.join(format!("{stem}.png"));
        pictures.push(Picture { path, caption });
    };
    let objective = run.objectives[0].column.clone();
    let figure = ConvergenceFigure {
        run,
        title: format!("{name}: convergence ({})", run.objectives[0].describe()),
    };
    render(
        &figure,
        &folder.join(format!("{CONVERGENCE_PICTURE}.png")),
        CONVERGENCE_SIZE,
    )?;
    add(
        CONVERGENCE_PICTURE,
        format!(
            "The best {objective} so far among the feasible designs, and the feasible share, per generation"
        ),
    );
    if run.objectives.len() >= 2 {
        let figure = ParetoFigure {
            run,
            title: format!(
                "{name}: Pareto front of {} and {}",
                objective, run.objectives[1].column
            ),
        };
        render(
            &figure,
            &folder.join(format!("{PARETO_PICTURE}.png")),
            PARETO_SIZE,
        )?;
        add(
            PARETO_PICTURE,
            format!(
                "Every design's {objective} and {}: the front joined, the start and the best marked",
                run.objectives[1].column
            ),
        );
    } else {
        notes.push("no Pareto front picture: the study has one objective".into());
    }
    let figure = VariablesFigure {
        run,
        bounds: variable_bounds(run, study.as_ref()),
        title: format!("{name}: the variables of the feasible designs, within their bounds"),
    };
    render(
        &figure,
        &folder.join(format!("{VARIABLES_PICTURE}.png")),
        VARIABLES_SIZE,
    )?;
    add(
        VARIABLES_PICTURE,
        "The variables in parallel coordinates, each axis from its low to its high bound".into(),
    );
    match robot_figure(run, study.as_ref(), &name) {
        Ok(figure) => {
            for panel in &figure.panels {
                if let Err(why) = &panel.points {
                    notes.push(format!("{}: not drawn: {why}", panel.caption));
                }
            }
            render(
                &figure,
                &folder.join(format!("{ROBOT_PICTURE}.png")),
                ROBOT_SIZE,
            )?;
            add(
                ROBOT_PICTURE,
                "The best robot (best.toml) at the centre pose of its task, beside the study's robot"
                    .into(),
            );
        }
        Err(e) => notes.push(format!("no picture of the best robot: {e}")),
    }
    Ok((pictures, notes))
}
