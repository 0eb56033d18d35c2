//! Pictures: the embedded font, image sizes and formats, heatmap masks, the HTML report.

use crate::common::study_template;
use hexamap::plot::{DrawError, Figure, Size, render};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Decodes a PNG file into (width, height, RGB bytes).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().expect("a valid PNG header");
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).expect("valid PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buffer.truncate(info.buffer_size());
    (info.width, info.height, buffer)
}

/// Black text at a known place on white.
struct Text;

impl Figure for Text {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        area.draw(&plotters::element::Text::new(
            "Hexamap 0123",
            (20, 20),
            (hexamap::plot::FONT, 40).into_font().color(&BLACK),
        ))?;
        Ok(())
    }
}

#[test]
fn text_renders_with_the_embedded_font() {
    let dir = crate::common::fresh_dir("plot", "font");
    let path = dir.join("text.png");
    let size = Size {
        width: 400,
        height: 200,
    };
    render(&Text, &path, size).unwrap();
    let (w, h, rgb) = decode_png(&path);
    assert_eq!((w, h), (400, 200));
    let dark = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        rgb[i..i + 3].iter().all(|&c| c < 100)
    };
    // The text's box (40 px glyphs from (20, 20)): some of it is ink, not all.
    let inside = (20..300)
        .flat_map(|x| (20..62).map(move |y| (x, y)))
        .filter(|&(x, y)| dark(x, y))
        .count();
    assert!(inside > 500, "only {inside} dark pixels where the text is");
    assert!(
        inside < 280 * 42 / 2,
        "{inside} dark pixels: a filled box, not text"
    );
    // Nothing outside it.
    let outside = (0..w)
        .flat_map(|x| (100..h).map(move |y| (x, y)))
        .filter(|&(x, y)| dark(x, y))
        .count();
    assert_eq!(outside, 0);
}

/// Writes the small slice study (with `formats`) into `dir` and runs `command` on it
/// (`map` or `atlas`) into `dir/out`, with `extra` arguments.
fn run(dir: &Path, command: &str, formats: &str, extra: &[&str]) -> std::path::PathBuf {
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        study_template("small-slice", &[("formats", formats)]),
    )
    .unwrap();
    let out = dir.join("out");
    crate::common::study_command(command, &study, &out)
        .arg("--force")
        .args(extra)
        .assert()
        .success();
    out
}

fn stderr_of(args: &[&str], success: bool) -> String {
    let mut command = crate::common::hexamap();
    command.args(args);
    let output = if success {
        command.assert().success()
    } else {
        command.assert().code(2)
    };
    String::from_utf8(output.get_output().stderr.clone()).unwrap()
}

fn pixel(rgb: &[u8], width: u32, (x, y): (i32, i32)) -> RGBColor {
    let i = 3 * (y as usize * width as usize + x as usize);
    RGBColor(rgb[i], rgb[i + 1], rgb[i + 2])
}

#[test]
fn map_runs_write_default_pictures_and_a_self_contained_report() {
    let dir = crate::common::fresh_dir("plot", "defaults");
    let out = run(&dir, "map", r#"["csv", "hdf5"]"#, &[]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Every default metric is drawn, or the report says why not (one value everywhere:
    // `in_band` of the paper preset is 0 on the whole slice).
    let mut drawn = 0;
    for metric in hexamap::plot::defaults::MAP_METRICS {
        let path = out.join(format!("{metric}-x-z.png"));
        if path.exists() {
            let (w, h, _) = decode_png(&path);
            assert_eq!((w, h), (900, 700), "{}", path.display());
            drawn += 1;
        } else {
            assert!(
                html.contains(&format!("no picture of {metric}: it is ")),
                "{metric}: neither a picture nor a note"
            );
        }
    }
    assert!(drawn >= 4, "{drawn} pictures");
    assert!(
        !html.to_ascii_lowercase().contains("http"),
        "an external URL"
    );
    // Every src= is an embedded PNG that decodes; there is one per picture.
    let mut images = 0;
    for (k, _) in html.match_indices("src=\"") {
        let rest = &html[k + 5..];
        let data = rest
            .strip_prefix("data:image/png;base64,")
            .unwrap_or_else(|| panic!("src= to a file: {}", &rest[..40.min(rest.len())]));
        let end = data.find('"').unwrap();
        use base64::Engine;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(&data[..end])
            .expect("valid base64");
        let png_path = dir.join(format!("embedded-{images}.png"));
        std::fs::write(&png_path, bytes).unwrap();
        assert_eq!(decode_png(&png_path).0, 900);
        images += 1;
    }
    assert_eq!(images, drawn);
    // The summary figures are in it, with their units, in reading order: poses,
    // reachable and in band first, the metrics' extremes last.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let reachable = summary["reachable"].as_u64().unwrap();
    assert!(html.contains(&format!(
        "<td>reachable</td><td>{reachable}</td><td>poses</td>"
    )));
    let place = |key: &str| {
        html.find(&format!("<tr><td>{key}</td>"))
            .unwrap_or_else(|| panic!("no row {key}"))
    };
    let order = [
        "poses",
        "reachable",
        "in_band",
        "in_band_t",
        "in_band_r",
        "workspace_area_m2",
        "global_conditioning_index",
        "grid_axes",
        "fcap_x",
        "vcap_x",
        "fmax_x",
    ];
    for pair in order.windows(2) {
        assert!(
            place(pair[0]) < place(pair[1]),
            "{} after {}",
            pair[0],
            pair[1]
        );
    }
    assert!(html.contains("<td>m²</td>"));
    let row = &html[place("fcap_x")..];
    let row = &row[..row.find("</tr>").unwrap()];
    assert!(row.ends_with("<td>N per N·m</td>"), "{row}");

    // --no-plots: no picture, no report.
    let bare = dir.join("bare");
    std::fs::create_dir_all(&bare).unwrap();
    let out = run(&bare, "map", r#"["csv"]"#, &["--no-plots"]);
    let pictures = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.ends_with(".png") || n.ends_with(".html")
        })
        .count();
    assert_eq!(pictures, 0);
}

#[test]
fn unreachable_cells_have_the_mask_colour_and_reachable_ones_their_value() {
    use hexamap::plot::data::GridMap;
    use hexamap::plot::heatmap::{Heatmap, Slice, SliceRequest};
    let dir = crate::common::fresh_dir("plot", "mask");
    let out = run(&dir, "map", r#"["hdf5"]"#, &["--no-plots"]);
    let size = Size {
        width: 800,
        height: 640,
    };
    let picture = dir.join("cond.png");
    crate::common::hexamap()
        .args(["plot", out.to_str().unwrap(), "--metric", "cond"])
        .args(["--output", picture.to_str().unwrap(), "--size", "800x640"])
        .assert()
        .success();
    let (w, h, rgb) = decode_png(&picture);
    assert_eq!((w, h), (800, 640));

    let map = GridMap::open(&out.join("map.h5")).unwrap();
    let slice = Slice::cut(
        &map,
        &SliceRequest {
            metric: "cond".into(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!((slice.x.name.as_str(), slice.y.name.as_str()), ("x", "z"));
    let value_at = |x: f64, z: f64| {
        let i = slice.x.nearest(x);
        let j = slice.y.nearest(z);
        slice.values[j * slice.x.values.len() + i]
    };
    // The paper robot reaches (0, 0, -450) and not (650, 0, 850): the map says so too.
    let inside = value_at(0.0, -450.0);
    assert!(
        inside.is_finite() && inside >= 1.0,
        "cond {inside} at the centre"
    );
    assert!(value_at(650.0, 850.0).is_nan());
    let heatmap = Heatmap::new(slice.clone(), true, &[]).unwrap();
    let masked = pixel(&rgb, w, heatmap.pixel(size, 650.0, 850.0).unwrap());
    assert_eq!(masked, hexamap::plot::MASK);
    let reached = pixel(&rgb, w, heatmap.pixel(size, 0.0, -450.0).unwrap());
    assert_ne!(reached, hexamap::plot::MASK);
    assert_eq!(Some(reached), heatmap.scale.colour(inside));
    // Every cell centre has its own colour: the mask exactly where the map has no value.
    for (j, &z) in slice.y.values.iter().enumerate() {
        for (i, &x) in slice.x.values.iter().enumerate() {
            let v = slice.values[j * slice.x.values.len() + i];
            let got = pixel(&rgb, w, heatmap.pixel(size, x, z).unwrap());
            let want = heatmap.scale.colour(v).unwrap_or(hexamap::plot::MASK);
            assert_eq!(got, want, "cell x = {x}, z = {z}, cond = {v}");
        }
    }
}

#[test]
fn csv_and_hdf5_maps_give_the_same_slice() {
    use hexamap::plot::data::GridMap;
    use hexamap::plot::heatmap::{Slice, SliceRequest};
    let dir = crate::common::fresh_dir("plot", "csv");
    let out = run(&dir, "map", r#"["csv", "hdf5"]"#, &["--no-plots"]);
    for metric in ["cond", "in_band", "det_jx_n", "eig1"] {
        let request = SliceRequest {
            metric: metric.into(),
            ..Default::default()
        };
        let from_h5 = Slice::cut(&GridMap::open(&out.join("map.h5")).unwrap(), &request).unwrap();
        let from_csv = Slice::cut(&GridMap::open(&out.join("map.csv")).unwrap(), &request).unwrap();
        let bits = |s: &Slice| s.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&from_h5), bits(&from_csv), "{metric}");
        assert_eq!(from_h5.x, from_csv.x);
    }
}

#[test]
fn svg_output_parses_as_xml_of_the_requested_size() {
    let dir = crate::common::fresh_dir("plot", "svg");
    let out = run(&dir, "map", r#"["hdf5"]"#, &["--no-plots"]);
    let svg = dir.join("eig1.svg");
    crate::common::hexamap()
        .args(["plot", out.to_str().unwrap(), "--metric", "eig1"])
        .args(["--output", svg.to_str().unwrap(), "--size", "640x480"])
        .assert()
        .success();
    // An independent reader: Python's XML parser.
    let root = crate::common::svg_root(&svg);
    assert_eq!(
        (root.tag.as_str(), root.width, root.height),
        ("{http://www.w3.org/2000/svg}svg", 640, 480)
    );
    assert!(
        root.elements > 29 * 39,
        "{} elements: fewer than the cells",
        root.elements
    );
}

#[test]
fn atlas_points_are_overlaid_by_type() {
    use hexamap::plot::data::{GridMap, PointType, read_atlas};
    use hexamap::plot::heatmap::{Heatmap, Slice, SliceRequest};
    let dir = crate::common::fresh_dir("plot", "atlas");
    let out = run(&dir, "map", r#"["hdf5"]"#, &["--no-plots"]);
    run(&dir, "atlas", r#"["csv", "hdf5"]"#, &[]);
    // The atlas run drew its own picture and report.
    assert_eq!(decode_png(&out.join("atlas-x-z.png")).0, 900);
    assert!(out.join("atlas-report.html").exists());

    let points = read_atlas(&out.join("atlas.csv")).unwrap();
    assert_eq!(points, read_atlas(&out.join("atlas.h5")).unwrap());
    let parallel = points
        .iter()
        .filter(|p| p.kind == PointType::Parallel)
        .count();
    assert!(parallel > 0, "the paper slice crosses det Jx = 0");
    let picture = dir.join("det.png");
    let stderr = stderr_of(
        &[
            "plot",
            out.to_str().unwrap(),
            "--metric",
            "det_jx_n",
            "--atlas",
            out.join("atlas.csv").to_str().unwrap(),
            "--output",
            picture.to_str().unwrap(),
        ],
        true,
    );
    // A two-axis grid: every point lies on the slice.
    assert!(
        stderr.contains(&format!("{} atlas points on the slice", points.len())),
        "{stderr}"
    );
    let map = GridMap::open(&out).unwrap();
    let request = SliceRequest {
        metric: "det_jx_n".into(),
        ..Default::default()
    };
    let heatmap = Heatmap::new(Slice::cut(&map, &request).unwrap(), false, &points).unwrap();
    let (w, _, rgb) = decode_png(&picture);
    let red = RGBColor(220, 20, 60);
    let (x, z, _) = *heatmap
        .points
        .iter()
        .rev()
        .find(|p| p.2 == PointType::Parallel)
        .unwrap();
    let at = heatmap.pixel(Size::default(), x, z).unwrap();
    assert_eq!(
        pixel(&rgb, w, at),
        red,
        "type II marker at x = {x}, z = {z}"
    );
}

#[test]
fn bad_plot_requests_name_the_option_and_the_fix() {
    let dir = crate::common::fresh_dir("plot", "errors");
    let out = run(&dir, "map", r#"["hdf5"]"#, &["--no-plots"]);
    let map = out.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (
            &["--metric", "status"],
            "`status` is a text column: pick a number",
        ),
        (&["--metric", "cnod"], "did you mean `cond`?"),
        (&["--axes", "x,roll"], "`roll` is not an axis of the grid"),
        (&["--at", "y=0"], "`y` is not a grid axis"),
        (&["--axes", "x,x"], "two different axes"),
        (&["--output", "a.jpg"], ".png or .svg"),
        (
            &["--metric", "det_jx_n", "--log"],
            "a log scale needs positive values",
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["plot", map];
        all.extend_from_slice(args);
        let stderr = stderr_of(&all, false);
        assert!(
            stderr.contains(expected),
            "{args:?}: expected '{expected}' in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // Outside the grid (needs a fixed grid axis: a 3-axis map).
    let stderr = stderr_of(&["plot", "/nonexistent/map.h5"], false);
    assert!(stderr.contains("no such file"), "{stderr}");
    let stderr = stderr_of(&["plot", map, "--size", "10x10"], false);
    assert!(stderr.contains("200 to 8000"), "{stderr}");
}

#[test]
fn three_axis_maps_slice_at_the_best_or_the_asked_value() {
    let dir = crate::common::fresh_dir("plot", "box");
    let study = dir.join("box.toml");
    std::fs::write(&study, study_template("small-box", &[("orientations", "")])).unwrap();
    let out = dir.join("out");
    crate::common::study_command("map", &study, &out)
        .arg("--no-plots")
        .assert()
        .success();
    // Reachable cells per y value, read from the CSV independently of the plot reader.
    let mut reader = csv::Reader::from_path(out.join("map.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |n: &str| headers.iter().position(|h| h == n).unwrap();
    let (y_at, r_at) = (col("y_mm"), col("reachable"));
    let mut counts: Vec<(f64, usize)> = Vec::new();
    for record in reader.records() {
        let record = record.unwrap();
        let y: f64 = record[y_at].parse().unwrap();
        let reached = &record[r_at] == "1";
        match counts.iter_mut().find(|c| (c.0 - y).abs() < 1e-6) {
            Some(c) => c.1 += usize::from(reached),
            None => counts.push((y, usize::from(reached))),
        }
    }
    // The most reachable slice, or the one nearest 0 of those within 2 % of it.
    let most = counts.iter().map(|c| c.1).max().unwrap();
    let best = counts
        .iter()
        .filter(|c| c.1 as f64 >= 0.98 * most as f64)
        .fold((f64::INFINITY, 0), |b, c| {
            if c.0.abs() < b.0.abs() { *c } else { b }
        });
    let picture = dir.join("cond.png");
    let map = out.to_str().unwrap();
    let args = ["plot", map, "--output", picture.to_str().unwrap()];
    let stderr = stderr_of(&args, true);
    assert!(
        stderr.contains(&format!(
            "y={} mm (the slice with the most reachable cells",
            best.0
        )),
        "best y = {} ({} cells): {stderr}",
        best.0,
        best.1
    );
    let stderr = stderr_of(&[&args[..], &["--at", "y=390"]].concat(), true);
    assert!(
        stderr.contains("y=390 mm is not a grid value: using the nearest, 400 mm"),
        "{stderr}"
    );
    let stderr = stderr_of(&[&args[..], &["--at", "y=900"]].concat(), false);
    assert!(
        stderr.contains("--at: y=900 is outside the grid: y runs from -400 to 400 mm"),
        "{stderr}"
    );
    let stderr = stderr_of(
        &[&args[..], &["--axes", "y,z", "--at", "x=-50"]].concat(),
        true,
    );
    assert!(stderr.contains("using the nearest"), "{stderr}");

    // A reduced map: the in-band fraction on the middle y slice, by default.
    let reduced = dir.join("reduced.toml");
    let orientations =
        "[orientations]\nroll = [-10, 10, 3]\npitch = [-10, 10, 3]\nyaw = [-10, 10, 3]";
    std::fs::write(
        &reduced,
        study_template("small-box", &[("orientations", orientations)]),
    )
    .unwrap();
    let out = dir.join("reduced");
    crate::common::study_command("map", &reduced, &out)
        .assert()
        .success();
    // The dexterous workspace first: where the orientation set is reached.
    let (w, h, _) = decode_png(&out.join("reachable_fraction-x-z.png"));
    assert_eq!((w, h), (900, 700));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("reachable_fraction at y = 0 mm"),
        "the middle slice"
    );
    assert!(
        out.join("in_band_fraction-x-z.png").exists()
            || html.contains("no picture of in_band_fraction: it is 0 at every reachable cell"),
        "in_band_fraction: neither a picture nor a note"
    );
}

#[test]
fn merged_shards_get_the_pictures_and_path_maps_are_refused_by_plot() {
    let dir = crate::common::fresh_dir("plot", "merge");
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        study_template("small-slice", &[("formats", r#"["hdf5"]"#)]),
    )
    .unwrap();
    let out = dir.join("out");
    for shard in ["1/2", "2/2"] {
        crate::common::hexamap()
            .args([
                "map",
                study.to_str().unwrap(),
                "--output",
                out.to_str().unwrap(),
            ])
            .args(["--quiet", "--shard", shard])
            .assert()
            .success();
    }
    // Shards hold part of the grid: no pictures until the merge.
    assert!(!out.join("shard-1-of-2").join("cond-x-z.png").exists());
    crate::common::hexamap()
        .args([
            "merge",
            study.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
        ])
        .arg("--quiet")
        .assert()
        .success();
    assert_eq!(decode_png(&out.join("cond-x-z.png")).0, 900);
    assert!(out.join("report.html").exists());

    // A path study's map has no grid to slice.
    let path_out = dir.join("path");
    crate::common::hexamap()
        .args([
            "map",
            crate::common::repo("studies/paper-fig3.toml")
                .to_str()
                .unwrap(),
        ])
        .args([
            "--output",
            path_out.to_str().unwrap(),
            "--formats",
            "hdf5",
            "--quiet",
        ])
        .assert()
        .success();
    assert!(path_out.join("report.html").exists());
    let stderr = stderr_of(&["plot", path_out.to_str().unwrap()], false);
    assert!(stderr.contains("not a grid study"), "{stderr}");
}

/// `study` (a file of studies/) with every grid axis at most 12 steps and every
/// orientation range at 3 values, written into `dir`.
fn coarse_copy(dir: &Path, study: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(crate::common::repo(&format!("studies/{study}"))).unwrap();
    let mut table: toml::Table = text.parse().unwrap();
    let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap();
    if let Some(axes) = table["sampler"]
        .get_mut("axis")
        .and_then(|a| a.as_array_mut())
    {
        for axis in axes {
            let axis = axis.as_table_mut().unwrap();
            let (from, to, step) = (
                number(&axis["from"]),
                number(&axis["to"]),
                number(&axis["step"]),
            );
            let n = ((to - from) / step).round() as i64;
            let k = (1..=n).find(|k| n % k == 0 && n / k <= 12).unwrap();
            axis.insert("step".into(), toml::Value::Float(step * k as f64));
        }
    }
    if let Some(orientations) = table.get_mut("orientations").and_then(|o| o.as_table_mut()) {
        for (_, range) in orientations.iter_mut() {
            let range = range.as_array_mut().unwrap();
            range[2] = toml::Value::Integer(3);
        }
    }
    let path = dir.join(study);
    std::fs::write(&path, toml::to_string(&table).unwrap()).unwrap();
    path
}

/// Runs `hexamap map` on a coarse copy of shipped `study`: the output folder, its report
/// and the file names in it.
fn run_shipped(dir: &Path, study: &str) -> (std::path::PathBuf, String, Vec<String>) {
    let file = coarse_copy(dir, study);
    let out = dir.join(study.trim_end_matches(".toml"));
    crate::common::study_command("map", &file, &out)
        .args(["--force", "--threads", "2"])
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let names = crate::common::file_names(&out);
    (out, html, names)
}

/// Each shipped map study draws what it is for: a slice its conditioning and bands, a
/// dynamic map its torques, a dexterous (reduced) map where the orientation set is
/// reached, a path the paper's Fig. 3; a metric the study did not write, or that has one
/// value on the whole slice, is named in a note instead of drawn in one colour.
#[test]
fn shipped_studies_draw_the_pictures_that_show_their_point() {
    use hexamap::plot::defaults::{
        DYNAMIC_METRICS, MAP_METRICS, REDUCED_DYNAMIC_METRICS, REDUCED_METRICS,
    };
    let dir = crate::common::fresh_dir("plot", "shipped");
    let explained = |html: &str, names: &[String], metric: &str, axes: &str| {
        names.contains(&format!("{metric}-{axes}.png"))
            || html.contains(&format!("no picture of {metric}: it is "))
            || (html.contains("no picture of ")
                && html.contains(metric)
                && html.contains("the study did not write"))
    };
    // A grid slice: conditioning, sign of det_jx, force capability, the bands.
    let (_, html, names) = run_shipped(&dir, "paper-slice.toml");
    for metric in ["cond", "det_jx_n", "fe_min"] {
        assert!(
            names.contains(&format!("{metric}-x-z.png")),
            "paper-slice: {metric} in {names:?}"
        );
    }
    for metric in MAP_METRICS {
        assert!(
            explained(&html, &names, metric, "x-z"),
            "paper-slice: {metric}"
        );
    }
    assert!(!names.iter().any(|n| n.starts_with("tau_")), "{names:?}");

    // A dynamic map: its torques first.
    let (_, html, names) = run_shipped(&dir, "paper-dynamic-map.toml");
    for metric in DYNAMIC_METRICS {
        assert!(
            names.contains(&format!("{metric}-x-y.png")),
            "paper-dynamic-map: {metric} in {names:?}"
        );
    }
    let first = html.find("<figure>").unwrap();
    assert!(
        html[first..].starts_with("<figure><img alt=\"tau_hold_max_nm"),
        "torques first"
    );
    for metric in MAP_METRICS {
        assert!(
            explained(&html, &names, metric, "x-y"),
            "paper-dynamic-map: {metric}"
        );
    }

    // Reduced maps: the dexterous workspace, then the bands; `in_band_fraction` is 0
    // everywhere for the preset, and said so.
    for study in ["paper-dexterous.toml", "overnight-6d.toml"] {
        let (_, html, names) = run_shipped(&dir, study);
        assert!(
            names.contains(&"reachable_fraction-x-z.png".to_string()),
            "{study}: {names:?}"
        );
        for metric in REDUCED_METRICS {
            assert!(explained(&html, &names, metric, "x-z"), "{study}: {metric}");
        }
        for metric in REDUCED_DYNAMIC_METRICS {
            assert!(
                !names.contains(&format!("{metric}-x-z.png")),
                "{study}: {metric}"
            );
        }
        assert!(
            !names.iter().any(|n| n.starts_with("in_band_fraction-"))
                || !html.contains("no picture of in_band_fraction")
        );
    }

    // A path: Fig. 3, and where det_jx changes sign.
    let (_, html, names) = run_shipped(&dir, "paper-fig3.toml");
    for name in ["fig3-robot.png", "fig3-semi-axes.png"] {
        assert!(names.contains(&name.to_string()), "paper-fig3: {names:?}");
    }
    assert!(!names.iter().any(|n| n.starts_with("cond-")), "{names:?}");
    assert!(html.contains("det_jx changes sign (type II singularity) at s = 193.5"));
}

/// An atlas of a path study says where along the path it crossed det_jx = 0, in mm
/// from the start, from its refined crossings.
#[test]
fn a_path_atlas_report_says_where_det_jx_changes_sign() {
    let dir = crate::common::fresh_dir("plot", "path-atlas");
    let out = dir.join("out");
    crate::common::study_command(
        "atlas",
        &crate::common::repo("studies/paper-fig3.toml"),
        &out,
    )
    .arg("--force")
    .assert()
    .success();
    let points = hexamap::plot::data::read_atlas(&out.join("atlas.csv")).unwrap();
    assert_eq!(points.len(), 1, "the Fig. 3 path crosses det_jx = 0 once");
    // The path runs along x from x = 0: s is the crossing's x, in mm.
    let s = points[0].pose[0];
    assert!((193.0..194.0).contains(&s), "{s}");
    let html = std::fs::read_to_string(out.join("atlas-report.html")).unwrap();
    let wanted = format!(
        "det_jx changes sign (type II singularity) at s = {} mm along the path",
        format!("{s:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
    );
    assert!(html.contains(&wanted), "no '{wanted}' in the report");
}

/// `plot` without `--output` names its picture by column and slice, beside the map, and
/// leaves the run's own picture alone; replacing a file is said.
#[test]
fn plot_names_its_picture_by_slice_and_says_when_it_replaces_one() {
    let dir = crate::common::fresh_dir("plot", "names");
    let out = run(&dir, "map", r#"["hdf5"]"#, &[]);
    let own = out.join("cond-x-z.png");
    let before = std::fs::read(&own).unwrap();
    let map = out.to_str().unwrap();
    let stderr = stderr_of(&["plot", map, "--metric", "cond"], true);
    let named = out.join("plot-cond-x-z.png");
    assert!(
        stderr.contains(&format!("wrote {}", named.display())),
        "{stderr}"
    );
    assert!(stderr.contains("colour range "), "{stderr}");
    assert!(!stderr.contains("replacing"), "{stderr}");
    assert_eq!(
        std::fs::read(&own).unwrap(),
        before,
        "the run's picture changed"
    );
    let stderr = stderr_of(&["plot", map, "--metric", "cond"], true);
    assert!(
        stderr.contains(&format!("replacing the existing {}", named.display())),
        "{stderr}"
    );
    // Asked for by name, the run's own picture is replaced, and said so.
    let stderr = stderr_of(
        &[
            "plot",
            map,
            "--metric",
            "cond",
            "--output",
            own.to_str().unwrap(),
        ],
        true,
    );
    assert!(
        stderr.contains(&format!("replacing the existing {}", own.display())),
        "{stderr}"
    );
    // A 3-axis map's picture names the fixed axis and its value.
    let box_study = dir.join("box.toml");
    std::fs::write(
        &box_study,
        study_template("small-box", &[("orientations", "")]),
    )
    .unwrap();
    let boxed = dir.join("box");
    crate::common::study_command("map", &box_study, &boxed)
        .arg("--no-plots")
        .assert()
        .success();
    let stderr = stderr_of(
        &[
            "plot",
            boxed.to_str().unwrap(),
            "--metric",
            "fe_min",
            "--at",
            "y=0",
        ],
        true,
    );
    assert!(stderr.contains("plot-fe_min-x-z-at-y0mm.png"), "{stderr}");
}

/// `--range` is honoured, and a range that cannot be drawn is refused naming the option.
#[test]
fn the_colour_range_is_honoured_or_refused_by_name() {
    let dir = crate::common::fresh_dir("plot", "range");
    let out = run(&dir, "map", r#"["hdf5"]"#, &["--no-plots"]);
    let map = out.to_str().unwrap();
    let picture = dir.join("fe.png");
    let base = [
        "plot",
        map,
        "--metric",
        "fe_min",
        "--output",
        picture.to_str().unwrap(),
    ];
    let stderr = stderr_of(&[&base[..], &["--range", "0.1,0.5"]].concat(), true);
    assert!(
        stderr.contains("colour range 0.1 … 0.5: as given by --range"),
        "{stderr}"
    );
    assert!(
        stderr.contains("above it drawn in the end colour"),
        "{stderr}"
    );
    for (range, extra, wanted) in [
        ("0.5,0.1", None, "LO must be below HI"),
        ("a,1", None, "not a finite number"),
        ("1", None, "not LO,HI"),
        ("0,10", Some("--log"), "LO > 0"),
    ] {
        let mut args = base.to_vec();
        args.extend(["--range", range]);
        args.extend(extra);
        let stderr = stderr_of(&args, false);
        assert!(
            stderr.contains("--range") && stderr.contains(wanted),
            "{range}: {stderr}"
        );
    }
    // cond is on a log scale by default; a flag is drawn in two colours.
    let stderr = stderr_of(
        &["plot", map, "--metric", "cond", "--range", "0,100"],
        false,
    );
    assert!(
        stderr.contains("--range") && stderr.contains("LO > 0") && stderr.contains("--linear"),
        "{stderr}"
    );
    let stderr = stderr_of(
        &["plot", map, "--metric", "in_band_t", "--range", "0,1"],
        false,
    );
    assert!(
        stderr.contains("--range") && stderr.contains("flag"),
        "{stderr}"
    );
}
