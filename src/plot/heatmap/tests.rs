//! Tests of the heatmap layout, colour range and drawing.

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

/// A slice over `x` and `z` (mm) with `values`.
fn slice_over(x: Vec<f64>, z: Vec<f64>, values: Vec<f64>, metric: &str) -> Slice {
    Slice {
        metric: metric.into(),
        units: "N·m".into(),
        x: Axis {
            name: "x".into(),
            values: x,
        },
        y: Axis {
            name: "z".into(),
            values: z,
        },
        values,
        fixed: vec![("y".into(), 0.0)],
        notes: Vec::new(),
        band: (1.0 / 9.0, 9.0),
    }
}

fn steps(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|k| from + step * k as f64).collect()
}

#[test]
fn the_cell_box_has_as_many_pixels_per_unit_across_as_up() {
    for (room, spans) in [
        ((606, 598), (1420.0, 1920.0)),
        ((606, 598), (820.0, 820.0)),
        ((1200, 300), (100.0, 2000.0)),
        ((300, 1200), (5000.0, 40.0)),
        ((777, 333), (1.5, 1.0)),
    ] {
        let (w, h) = cell_box(room, spans, true);
        assert!(w <= room.0 && h <= room.1, "{room:?} {spans:?}: {w}x{h}");
        // One side fills the room.
        assert!(w == room.0 || h == room.1, "{room:?} {spans:?}: {w}x{h}");
        // Equal scales within a pixel over the whole span.
        let per_unit = w as f64 / spans.0;
        assert!(
            (h as f64 - per_unit * spans.1).abs() <= 1.0,
            "{room:?} {spans:?}: {w}x{h}"
        );
    }
    // Axes of different units keep the whole room.
    assert_eq!(cell_box((606, 598), (1420.0, 60.0), false), (606, 598));
}

/// The drawn picture: 100 mm across is as many pixels as 100 mm up, within a pixel,
/// for the paper's x-z slice (1.4 times higher than wide) and a wide one, at several
/// picture sizes.
#[test]
fn heatmaps_draw_millimetres_alike_on_both_axes() {
    for (x, z) in [
        (steps(-700.0, 700.0, 20.0), steps(-1000.0, 900.0, 20.0)),
        (steps(-400.0, 400.0, 10.0), steps(-500.0, -400.0, 10.0)),
    ] {
        let values = vec![1.0; x.len() * z.len()];
        let (x0, z0) = (x[0], z[0]);
        let (x1, z1) = (x[x.len() - 1], z[z.len() - 1]);
        let h = Heatmap::new(slice_over(x, z, values, "cond"), false, &[]).unwrap();
        for size in [
            Size::default(),
            Size {
                width: 1600,
                height: 500,
            },
            Size {
                width: 500,
                height: 1400,
            },
        ] {
            let a = h.pixel(size, x0, z0).unwrap();
            let b = h.pixel(size, x1, z0).unwrap();
            let c = h.pixel(size, x0, z1).unwrap();
            // The height the width's scale gives, within a pixel of the drawn one.
            let across = (b.0 - a.0) as f64 / (x1 - x0);
            let up = (a.1 - c.1) as f64;
            assert!(
                (across * (z1 - z0) - up).abs() <= 1.5,
                "{size:?}: {across} px/mm across, {up} px for {} mm up",
                z1 - z0
            );
        }
    }
}

#[test]
fn the_default_range_leaves_two_outliers_out_and_says_so() {
    // Torques of 5 to 50 N·m on 20 × 10 cells and two near-singular cells at 4000.
    let (x, z) = (steps(0.0, 190.0, 10.0), steps(0.0, 90.0, 10.0));
    let mut values: Vec<f64> = (0..200).map(|k| 5.0 + 45.0 * k as f64 / 199.0).collect();
    values[17] = 4000.0;
    values[123] = 4100.0;
    let h = Heatmap::new(
        slice_over(x.clone(), z.clone(), values.clone(), "tau_hold_max_nm"),
        false,
        &[],
    )
    .unwrap();
    assert_eq!(h.range, RangeChoice::Percentiles);
    assert!(h.scale.high <= 50.0 && h.scale.low == 5.0, "{:?}", h.scale);
    assert_eq!(h.clipped, (0, 2));
    let text = h.range_text();
    assert!(
        text.contains("1st–99th percentile") && text.contains("2 cells above"),
        "{text}"
    );
    // Distinct colours inside the range: the field is not one colour.
    let colours: std::collections::BTreeSet<_> = values
        .iter()
        .filter(|v| **v < 100.0)
        .map(|v| {
            let c = h.scale.colour(*v).unwrap();
            (c.0, c.1, c.2)
        })
        .collect();
    assert!(colours.len() > 100, "{} colours", colours.len());
    // --log too.
    let h = Heatmap::new(
        slice_over(x.clone(), z.clone(), values.clone(), "tau_hold_max_nm"),
        true,
        &[],
    )
    .unwrap();
    assert!(h.scale.high <= 50.0, "{:?}", h.scale);
    // --range is honoured as given, the cells beyond it counted.
    let h = Heatmap::with_range(
        slice_over(x, z, values, "tau_hold_max_nm"),
        false,
        Some((10.0, 40.0)),
        &[],
    )
    .unwrap();
    assert_eq!(
        (h.scale.low, h.scale.high, h.range),
        (10.0, 40.0, RangeChoice::Given)
    );
    let below = (0..200)
        .filter(|&k| k != 17 && k != 123 && 5.0 + 45.0 * k as f64 / 199.0 < 10.0)
        .count();
    let above = (0..200)
        .filter(|&k| k != 17 && k != 123 && 5.0 + 45.0 * k as f64 / 199.0 > 40.0)
        .count()
        + 2;
    assert_eq!(h.clipped, (below, above));
}

#[test]
fn bad_ranges_are_refused_naming_the_option() {
    for (text, wanted) in [
        ("5,1", "LO must be below HI"),
        ("1,1", "LO must be below HI"),
        ("a,2", "not a finite number"),
        ("1,inf", "not a finite number"),
        ("NaN,2", "not a finite number"),
        ("12", "not LO,HI"),
    ] {
        let error = parse_range(text).unwrap_err();
        assert!(error.contains(wanted), "{text}: {error}");
    }
    assert_eq!(parse_range("-1.5,2e3"), Ok((-1.5, 2000.0)));
    let error = check_range((0.0, 10.0), true, "cond")
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("--range:") && error.contains("LO > 0"),
        "{error}"
    );
    let error = check_range((0.0, 1.0), false, "in_band")
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("--range:") && error.contains("flag"),
        "{error}"
    );
    let error = check_range((3.0, 1.0), false, "cond")
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("--range:") && error.contains("below"),
        "{error}"
    );
    assert!(check_range((1.0, 10.0), true, "cond").is_ok());
    assert!(check_range((0.0, 0.5), false, "in_band_fraction").is_ok());
}

#[test]
fn flags_are_named_by_the_column_table() {
    for flag in ["reachable", "in_band", "in_band_t", "in_band_r"] {
        assert!(is_flag(flag), "{flag}");
    }
    for number in [
        "in_band_fraction",
        "reachable_fraction",
        "cond",
        "tau_hold_max_nm",
    ] {
        assert!(!is_flag(number), "{number}");
    }
}

/// A flag's side column shows two swatches, not a continuous bar: two saturated
/// colours there, where a metric's bar has a hundred.
#[test]
fn flags_get_two_swatches_and_numbers_a_bar() {
    let size = Size::default();
    let side_colours = |metric: &str, values: Vec<f64>| {
        let h = Heatmap::new(slice("x", values), false, &[]).unwrap();
        let h = Heatmap {
            slice: Slice {
                metric: metric.into(),
                ..h.slice
            },
            ..h
        };
        let rgb = crate::plot::render_rgb(&h, size).unwrap();
        let mut colours = std::collections::BTreeSet::new();
        for y in 40..(size.height as usize * 6 / 10) {
            for x in (size.width as usize - SIDE_WIDTH as usize)..size.width as usize {
                let i = 3 * (y * size.width as usize + x);
                let (r, g, b) = (rgb[i], rgb[i + 1], rgb[i + 2]);
                if r.max(g).max(b) - r.min(g).min(b) > 40 {
                    colours.insert((r, g, b));
                }
            }
        }
        colours.len()
    };
    assert_eq!(
        side_colours("in_band", vec![0.0, 1.0, 1.0, 0.0, 1.0, f64::NAN]),
        2
    );
    assert!(side_colours("cond", vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) > 100);
}

#[test]
fn plot_pictures_are_named_by_column_and_slice() {
    let mut s = slice("cond", vec![1.0; 6]);
    assert_eq!(slice_file_name(&s), "plot-cond-x-z-at-y0mm.png");
    s.fixed = vec![("y".into(), -40.0), ("roll".into(), 10.0)];
    assert_eq!(slice_file_name(&s), "plot-cond-x-z-at-y-40mm-roll10deg.png");
    s.fixed.clear();
    assert_eq!(slice_file_name(&s), "plot-cond-x-z.png");
}
