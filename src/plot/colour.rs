//! Colour maps, value-to-colour scales and the colour bar drawn beside a heatmap.

use super::{DrawError, FONT};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A colour map on t ∈ [0, 1], piecewise linear in RGB between a few anchor colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourMap {
    /// Perceptually ordered dark violet → blue → green → yellow, after matplotlib's
    /// viridis (five of its colours as anchors, at t = 0, ¼, ½, ¾, 1).
    Viridis,
    /// Blue → white → red, for signed quantities centred on zero (det_jx_n).
    Diverging,
}

impl ColourMap {
    fn anchors(self) -> &'static [(u8, u8, u8)] {
        match self {
            ColourMap::Viridis => &[
                (68, 1, 84),
                (59, 82, 139),
                (33, 145, 140),
                (94, 201, 98),
                (253, 231, 37),
            ],
            ColourMap::Diverging => &[(33, 102, 172), (247, 247, 247), (178, 24, 43)],
        }
    }

    /// The colour at `t`, clamped into [0, 1] (NaN gives the t = 0 colour).
    pub fn at(self, t: f64) -> RGBColor {
        let anchors = self.anchors();
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let position = t * (anchors.len() - 1) as f64;
        let i = (position.floor() as usize).min(anchors.len() - 2);
        let f = position - i as f64;
        let (a, b) = (anchors[i], anchors[i + 1]);
        let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// The share of cells at each end that the robust default range may leave out
/// ([`ColourScale::robust`]): the 1st and the 99th percentile.
pub const ROBUST_SHARE: f64 = 0.01;

/// How far the cells beyond a percentile must reach (times the span between the two
/// percentiles) before the robust range leaves them out at that end.
pub const OUTLIER_STRETCH: f64 = 0.25;

/// Values to colours: a colour map over [low, high], linear or in log10.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    pub map: ColourMap,
    pub low: f64,
    pub high: f64,
    pub log: bool,
}

impl ColourScale {
    /// A scale over the finite values of `values` (positive ones only when `log`); None
    /// when there is none. A constant field gets a unit-wide (or one-decade) range.
    pub fn fitting(map: ColourMap, values: &[f64], log: bool) -> Option<ColourScale> {
        let usable = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!log || *v > 0.0));
        let (low, high) = usable.fold(None, |range: Option<(f64, f64)>, v| match range {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })?;
        Some(ColourScale::widened(map, low, high, log))
    }

    /// A scale over the bulk of `values` (finite ones; positive ones only when `log`,
    /// compared in log10): their whole range, except at an end where the cells beyond
    /// the [`ROBUST_SHARE`] (or 1 − [`ROBUST_SHARE`]) quantile reach more than
    /// [`OUTLIER_STRETCH`] times the span between the two quantiles past it (two
    /// near-singular cells at 4000 N·m among torques of 50): there the range stops at
    /// the quantile, and the cells beyond it take the end colour
    /// ([`ColourScale::clipped`] counts them).
    pub fn robust(map: ColourMap, values: &[f64], log: bool) -> Option<ColourScale> {
        let mut usable: Vec<f64> = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!log || *v > 0.0))
            .collect();
        if usable.is_empty() {
            return None;
        }
        // log10 keeps the order: the quantiles are the values' own.
        usable.sort_by(f64::total_cmp);
        let n = usable.len();
        let last = (n - 1) as f64;
        let low_q = usable[(ROBUST_SHARE * last).round() as usize];
        let high_q = usable[((1.0 - ROBUST_SHARE) * last).round() as usize];
        let (min, max) = (usable[0], usable[n - 1]);
        let span = |a: f64, b: f64| if log { b.log10() - a.log10() } else { b - a };
        let core = span(low_q, high_q);
        // Each end on its own: only the end the outliers are at is cut.
        let low = if span(min, low_q) > OUTLIER_STRETCH * core {
            low_q
        } else {
            min
        };
        let high = if span(high_q, max) > OUTLIER_STRETCH * core {
            high_q
        } else {
            max
        };
        Some(ColourScale::widened(map, low, high, log))
    }

    /// A scale over [low, high] as [`ColourScale::fitting`] widens it: symmetric about 0
    /// for the diverging map on a linear scale, a unit (or a decade) wide when low = high.
    fn widened(map: ColourMap, low: f64, high: f64, log: bool) -> ColourScale {
        let (mut low, mut high) = (low, high);
        if map == ColourMap::Diverging && !log {
            let m = low.abs().max(high.abs());
            (low, high) = (-m, m);
        }
        if low == high {
            if log {
                (low, high) = (low / 10f64.sqrt(), high * 10f64.sqrt());
            } else {
                (low, high) = (low - 0.5, high + 0.5);
            }
        }
        ColourScale {
            map,
            low,
            high,
            log,
        }
    }

    /// How many of the finite `values` lie below and above the scale's range (drawn in
    /// its end colours).
    pub fn clipped(&self, values: &[f64]) -> (usize, usize) {
        let finite = values.iter().filter(|v| v.is_finite());
        let below = finite.clone().filter(|v| **v < self.low).count();
        let above = finite.filter(|v| **v > self.high).count();
        (below, above)
    }

    /// Where `value` falls on the bar, 0 at `low` and 1 at `high` (not clamped).
    pub fn position(&self, value: f64) -> f64 {
        if self.log {
            (value.log10() - self.low.log10()) / (self.high.log10() - self.low.log10())
        } else {
            (value - self.low) / (self.high - self.low)
        }
    }

    /// The colour of `value`; None for NaN, or a value ≤ 0 on a log scale.
    pub fn colour(&self, value: f64) -> Option<RGBColor> {
        if value.is_nan() || (self.log && value <= 0.0) {
            return None;
        }
        Some(self.map.at(self.position(value)))
    }
}

/// Draws a vertical colour bar for `scale` filling `area`, labelled `label` (name and
/// units); on a log scale the bar is linear in log10 and labelled with the values.
pub fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: &ColourScale,
    label: &str,
) -> Result<(), DrawError> {
    let (low, high) = if scale.log {
        (scale.low.log10(), scale.high.log10())
    } else {
        (scale.low, scale.high)
    };
    // The bar's axis is on its right (the heatmap is on its left): a secondary
    // coordinate system of the same range carries the labels.
    let mut chart = ChartBuilder::on(area)
        .margin_top(10)
        .margin_bottom(10)
        .margin_right(6)
        .right_y_label_area_size(92)
        .build_cartesian_2d(0.0..1.0, low..high)?
        .set_secondary_coord(0.0..1.0, low..high);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .draw()?;
    let log = scale.log;
    // Ticks at zero come out as rounding noise (3e-18): print them as 0.
    let noise = (high - low).abs() * 1e-9;
    let formatter = move |v: &f64| {
        let v = &if v.abs() < noise { 0.0 } else { *v };
        if log {
            short_number(10f64.powf(*v))
        } else {
            short_number(*v)
        }
    };
    chart
        .configure_secondary_axes()
        .y_labels(6)
        .label_style((FONT, 13))
        .y_label_formatter(&formatter)
        .y_desc(label)
        .axis_desc_style((FONT, 14))
        .draw()?;
    let steps = 128;
    chart.draw_series((0..steps).map(|k| {
        let a = low + (high - low) * k as f64 / steps as f64;
        let b = low + (high - low) * (k + 1) as f64 / steps as f64;
        let t = (k as f64 + 0.5) / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], scale.map.at(t).filled())
    }))?;
    Ok(())
}

/// A coordinate (mm or degrees) as [`short_number`] does, with rounding noise below
/// 1e-9 (a grid value computed as -690 + 23·30) printed as 0.
pub fn coordinate_text(v: f64) -> String {
    short_number(if v.abs() < 1e-9 { 0.0 } else { v })
}

/// A number in at most four significant digits, without trailing zeros.
pub fn short_number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs();
    if !(1e-3..1e5).contains(&magnitude) {
        return format!("{v:.2e}");
    }
    let digits = (3 - magnitude.log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_hits_its_anchors_and_interpolates_between() {
        assert_eq!(ColourMap::Viridis.at(0.0), RGBColor(68, 1, 84));
        assert_eq!(ColourMap::Viridis.at(1.0), RGBColor(253, 231, 37));
        assert_eq!(ColourMap::Viridis.at(0.5), RGBColor(33, 145, 140));
        // Half-way between the first two anchors.
        assert_eq!(ColourMap::Viridis.at(0.125), RGBColor(64, 42, 112));
        assert_eq!(ColourMap::Viridis.at(7.0), ColourMap::Viridis.at(1.0));
    }

    #[test]
    fn viridis_lightness_increases() {
        // A perceptual map is monotone in lightness: check the luma along it.
        let luma = |c: RGBColor| 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
        let mut last = -1.0;
        for k in 0..=100 {
            let l = luma(ColourMap::Viridis.at(k as f64 / 100.0));
            assert!(l > last, "luma not increasing at t = {}", k as f64 / 100.0);
            last = l;
        }
    }

    #[test]
    fn log_scales_place_decades_evenly() {
        let s =
            ColourScale::fitting(ColourMap::Viridis, &[1.0, 10.0, 100.0, f64::NAN], true).unwrap();
        assert_eq!((s.low, s.high), (1.0, 100.0));
        assert!((s.position(10.0) - 0.5).abs() < 1e-12);
        assert_eq!(s.colour(-1.0), None);
        assert_eq!(s.colour(f64::NAN), None);
        let d = ColourScale::fitting(ColourMap::Diverging, &[-0.2, 0.5], false).unwrap();
        assert_eq!((d.low, d.high), (-0.5, 0.5));
        assert_eq!(d.colour(0.0), Some(RGBColor(247, 247, 247)));
    }

    #[test]
    fn the_robust_range_leaves_out_two_outliers_and_keeps_a_smooth_field_whole() {
        // 200 torques from 10 to 50 N·m and two near-singular cells at 4000.
        let mut values: Vec<f64> = (0..200).map(|k| 10.0 + 40.0 * k as f64 / 199.0).collect();
        values.extend([4000.0, 4100.0, f64::NAN]);
        let s = ColourScale::robust(ColourMap::Viridis, &values, false).unwrap();
        // 202 values: the 99th percentile is the 200th, 50; the low end has no outlier
        // and is kept whole.
        assert_eq!((s.low, s.high), (10.0, 50.0));
        assert_eq!(s.clipped(&values), (0, 2));
        // On a log scale too.
        let s = ColourScale::robust(ColourMap::Viridis, &values, true).unwrap();
        assert!(s.high < 60.0, "{s:?}");
        // Without outliers the whole range is kept: nothing clipped.
        let smooth = &values[..200];
        let s = ColourScale::robust(ColourMap::Viridis, smooth, false).unwrap();
        assert_eq!((s.low, s.high), (10.0, 50.0));
        assert_eq!(s.clipped(smooth), (0, 0));
        // Diverging stays symmetric.
        let signed: Vec<f64> = values.iter().map(|v| v - 30.0).collect();
        let s = ColourScale::robust(ColourMap::Diverging, &signed, false).unwrap();
        assert_eq!(s.low, -s.high);
        assert!(s.high < 30.0, "{s:?}");
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short_number(0.5), "0.5");
        assert_eq!(short_number(123.456), "123.5");
        assert_eq!(short_number(-2.0), "-2");
        assert_eq!(short_number(1.5e7), "1.50e7");
        assert_eq!(coordinate_text(-1.1e-13), "0");
        assert_eq!(coordinate_text(-690.0), "-690");
    }
}
