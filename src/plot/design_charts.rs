//! The design run's charts: [`ConvergenceFigure`] (the best first objective so far among
//! the feasible designs per generation, and the feasible share of each generation) and
//! [`ParetoFigure`] (the first two objectives of every design, the front joined, the
//! start and the best marked), from a [`DesignRun`].

use super::colour::short_number;
use super::design::{BEST, DesignRow, DesignRun, FEASIBLE, FRONT, INFEASIBLE, START};
use super::{DrawError, FONT, Figure, Size};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// `lo..hi` widened by `pad` of its length on each side (a unit around a single value).
fn padded(values: impl Iterator<Item = f64>, pad: f64) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let margin = if span > 0.0 {
        pad * span
    } else {
        0.5 * lo.abs().max(1e-9)
    };
    lo - margin..hi + margin
}

/// A generation tick's label: whole numbers only (a short run's ticks fall between).
fn whole(g: &f64) -> String {
    if (g - g.round()).abs() < 1e-9 {
        format!("{g:.0}")
    } else {
        String::new()
    }
}

/// Convergence: the best first objective so far (feasible designs) against the
/// generation, and below it the feasible share of each generation.
#[derive(Debug, Clone)]
pub struct ConvergenceFigure<'a> {
    pub run: &'a DesignRun,
    pub title: String,
}

impl Figure for ConvergenceFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = area.titled(&self.title, (FONT, 20))?;
        let height = area.dim_in_pixel().1;
        let (top, bottom) = area.split_vertically(height * 62 / 100);
        let steps = self.run.convergence();
        let generations = steps.len().max(1) as f64;
        let x_range = 0.5..generations + 0.5;
        let objective = &self.run.objectives[0];
        let best: Vec<(f64, f64)> = steps
            .iter()
            .filter_map(|&(g, b, _)| b.map(|b| (g as f64, b)))
            .collect();
        let mut chart = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range.clone(), padded(best.iter().map(|p| p.1), 0.06))?;
        chart
            .configure_mesh()
            .x_desc("generation")
            .y_desc(format!("best {} so far", objective.quantity()))
            .x_label_formatter(&whole)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()?;
        if best.is_empty() {
            top.draw(&Text::new(
                "no feasible design in any generation",
                (110, 50),
                (FONT, 16),
            ))?;
        } else {
            chart
                .draw_series(LineSeries::new(best.clone(), BEST.stroke_width(2)))?
                .label("best among the feasible designs so far")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BEST.stroke_width(2)));
            chart.draw_series(best.iter().map(|&p| Circle::new(p, 3, BEST.filled())))?;
            chart
                .configure_series_labels()
                .position(if objective.maximise {
                    SeriesLabelPosition::LowerRight
                } else {
                    SeriesLabelPosition::UpperRight
                })
                .label_font((FONT, 12))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        let mut shares = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range, 0.0..1.05)?;
        shares
            .configure_mesh()
            .x_desc("generation")
            .x_label_formatter(&whole)
            .y_desc("feasible share of the generation")
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()?;
        shares.draw_series(steps.iter().map(|&(g, _, share)| {
            let g = g as f64;
            Rectangle::new([(g - 0.4, 0.0), (g + 0.4, share)], START.mix(0.7).filled())
        }))?;
        Ok(())
    }
}

/// The first two objectives of every design: feasible ones grey, infeasible ones light,
/// the front (`pareto` = 1) joined in red, the start (a blue square) and the best (a
/// green ring) marked.
#[derive(Debug, Clone)]
pub struct ParetoFigure<'a> {
    pub run: &'a DesignRun,
    pub title: String,
}

/// Radius (pixels) of a front point, of the ring around the best, half-side of the
/// square around the start.
const FRONT_RADIUS: i32 = 4;
const BEST_RING: i32 = 9;
const START_SQUARE: i32 = 7;

impl ParetoFigure<'_> {
    /// Every drawn (first, second) objective point with its row.
    fn points(&self) -> Vec<(&DesignRow, (f64, f64))> {
        self.run
            .rows
            .iter()
            .map(|r| (r, (self.run.objective(r, 0), self.run.objective(r, 1))))
            .filter(|(_, (x, y))| x.is_finite() && y.is_finite())
            .collect()
    }

    fn chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> Result<Chart<'a, DB>, DrawError> {
        let points = self.points();
        let x = padded(points.iter().map(|p| p.1.0), 0.05);
        let y = padded(points.iter().map(|p| p.1.1), 0.05);
        Ok(ChartBuilder::on(area)
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(x, y)?)
    }

    /// The pixel of objective point (`x`, `y`) in a picture of `size`, from the same
    /// layout and chart the picture is drawn with.
    pub fn pixel(&self, size: Size, x: f64, y: f64) -> Result<(i32, i32), DrawError> {
        super::register_font();
        let mut buffer = vec![0u8; size.width as usize * size.height as usize * 3];
        let area = super::glyphs::Glyphs::new(BitMapBackend::with_buffer(
            &mut buffer,
            (size.width, size.height),
        ))
        .into_drawing_area();
        let body = area.titled(&self.title, (FONT, 20))?;
        let chart = self.chart(&body)?;
        Ok(chart.backend_coord(&(x, y)))
    }
}

impl Figure for ParetoFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let body = area.titled(&self.title, (FONT, 20))?;
        let mut chart = self.chart(&body)?;
        let (first, second) = (&self.run.objectives[0], &self.run.objectives[1]);
        chart
            .configure_mesh()
            .x_desc(first.label())
            .y_desc(second.label())
            .x_label_formatter(&|v| short_number(*v))
            .y_label_formatter(&|v| short_number(*v))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()?;
        let points = self.points();
        let dots = |feasible: bool| {
            points
                .iter()
                .filter(move |(r, _)| r.feasible == feasible)
                .map(|(_, p)| *p)
        };
        chart
            .draw_series(dots(false).map(|p| Circle::new(p, 2, INFEASIBLE.filled())))?
            .label("infeasible design")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, INFEASIBLE.filled()));
        chart
            .draw_series(dots(true).map(|p| Circle::new(p, 2, FEASIBLE.filled())))?
            .label("feasible design")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, FEASIBLE.filled()));
        let front = self.run.front();
        chart.draw_series(LineSeries::new(front.clone(), FRONT.stroke_width(2)))?;
        chart
            .draw_series(
                front
                    .iter()
                    .map(|&p| Circle::new(p, FRONT_RADIUS, FRONT.filled())),
            )?
            .label(format!("Pareto front ({} designs)", front.len()))
            .legend(|(x, y)| Circle::new((x + 10, y), FRONT_RADIUS, FRONT.filled()));
        let at = |design: Option<usize>| {
            design
                .and_then(|d| self.run.row(d))
                .map(|r| (self.run.objective(r, 0), self.run.objective(r, 1)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
        };
        if let Some(p) = at(self.run.start) {
            let s = START_SQUARE;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(p) + Rectangle::new([(-s, -s), (s, s)], START.stroke_width(2)),
                ))?
                .label("start (design 1)")
                .legend(move |(x, y)| {
                    Rectangle::new([(x + 4, y - 6), (x + 16, y + 6)], START.stroke_width(2))
                });
        }
        if let Some(p) = at(self.run.best) {
            chart
                .draw_series(std::iter::once(Circle::new(
                    p,
                    BEST_RING,
                    BEST.stroke_width(2),
                )))?
                .label(format!("best (design {})", self.run.best.unwrap_or(0)))
                .legend(|(x, y)| Circle::new((x + 10, y), 6, BEST.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}
