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
    for metric in hexamap::plot::defaults::MAP_METRICS {
        let path = out.join(format!("{metric}-x-z.png"));
        let (w, h, _) = decode_png(&path);
        assert_eq!((w, h), (900, 700), "{}", path.display());
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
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
    assert_eq!(images, hexamap::plot::defaults::MAP_METRICS.len());
    // The summary figures are in it.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let reachable = summary["reachable"].as_u64().unwrap();
    assert!(html.contains(&format!("<td>reachable</td><td>{reachable}</td>")));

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
    let (w, h, _) = decode_png(&out.join("in_band_fraction-x-z.png"));
    assert_eq!((w, h), (900, 700));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("in_band_fraction at y = 0 mm"),
        "the middle slice"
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
