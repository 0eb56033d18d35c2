//! The design run's pictures and report, drawn from the files of a tiny `hexamap design`
//! run: every picture at its size, the Pareto front drawn at its designs' pixels, the
//! report naming every picture and holding the best design's cells as designs.csv has them.

use hexamap::input::design_study::DesignStudy;
use hexamap::plot::defaults::{RunPictures, design_pictures};
use hexamap::plot::design::{self, DesignRun, FRONT, PARETO_SIZE};
use hexamap::plot::design_charts::ParetoFigure;
use std::path::{Path, PathBuf};

/// Three lengths of the paper's robot on a task of four poses: 16 designs in a few
/// milliseconds. A larger footprint is the (toy) second objective, so GCI and footprint
/// pull apart and the front holds several designs; the footprint bound makes some
/// designs infeasible.
const TINY: &str = r#"
version = 1
kind = "design"
name = "tiny"
description = "Three lengths of the paper's Hexa <for> a test"

[robot]
use = "paper"

[variables]
"hexa.rb_mm" = [200, 300]
"hexa.l_mm" = { low = 250, high = 350, step = 5 }
"hexa.h_mm" = [450, 550]

[task.sampler]
kind = "grid"
fixed = [0, 0, -450, 0, 0, 0]
[[task.sampler.axis]]
coordinate = "x"
from = 0
to = 50
steps = 2
[[task.sampler.axis]]
coordinate = "y"
from = 0
to = 50
steps = 2

[constraints]
reachable = true
bounds = [{ of = "footprint_mm", at_most = 610 }]

[[objective]]
maximise = "gci"
[[objective]]
maximise = "footprint_mm"

[search]
method = "nsga2"
population = 8
evaluations = 16
seed = 3
"#;

/// Runs the design study `text` with the binary into `<fresh dir>/out`, then draws its
/// pictures with the library.
fn drawn_run(tag: &str, text: &str) -> (PathBuf, RunPictures) {
    let dir = crate::common::fresh_dir("plot-design", tag);
    let study_path = crate::common::write_file(&dir, "study.toml", text);
    let folder = dir.join("out");
    let out = crate::common::hexamap()
        .arg("design")
        .arg(&study_path)
        .arg("--output")
        .arg(&folder)
        .arg("--quiet")
        .output()
        .unwrap();
    // Exit code 1 when no design is feasible: the files are written all the same.
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let study = DesignStudy::load(&study_path).unwrap();
    let pictures = design_pictures(&folder, &study).unwrap();
    (folder, pictures)
}

fn names(pictures: &RunPictures) -> Vec<String> {
    pictures
        .pictures
        .iter()
        .map(|p| p.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

/// A PNG's RGB pixels (3 bytes each, rows top to bottom) and its width.
fn png_rgb(path: &Path) -> (Vec<u8>, u32) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buffer.truncate(info.buffer_size());
    (buffer, info.width)
}

#[test]
fn design_pictures_have_their_sizes_and_the_front_is_drawn_at_its_designs() {
    let (folder, drawn) = drawn_run("front", TINY);
    assert_eq!(
        names(&drawn),
        [
            "design-convergence.png",
            "design-pareto.png",
            "design-variables.png",
            "design-robot.png"
        ]
    );
    let sizes = [
        design::CONVERGENCE_SIZE,
        design::PARETO_SIZE,
        design::VARIABLES_SIZE,
        design::ROBOT_SIZE,
    ];
    for (picture, size) in drawn.pictures.iter().zip(sizes) {
        assert_eq!(
            crate::common::png_size(&picture.path),
            (size.width, size.height),
            "{}",
            picture.path.display()
        );
    }
    assert!(drawn.notes.is_empty(), "{:?}", drawn.notes);

    // The front as the csv crate reads designs.csv: the rows with pareto = 1.
    let rows = crate::common::read_csv(&folder.join("designs.csv"));
    let number =
        |r: &std::collections::HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    let mut front: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r["pareto"] == "1")
        .map(|r| (number(r, "gci"), number(r, "footprint_mm")))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(front.len() >= 3, "a front of {} designs", front.len());
    assert!(
        rows.iter().any(|r| r["feasible"] == "0"),
        "some designs break the footprint bound"
    );
    let run = DesignRun::read(&folder).unwrap();
    assert_eq!(run.front(), front);
    assert_eq!(run.variables, ["hexa.h_mm", "hexa.l_mm", "hexa.rb_mm"]);
    assert_eq!(run.start, Some(1));

    // Each front design's pixel in the written picture has the front's colour, and so
    // has the middle of the line joining the first two (the best's ring and the start's
    // square are hollow: their centres show what lies below).
    let (pixels, width) = png_rgb(&folder.join("design-pareto.png"));
    let figure = ParetoFigure {
        run: &run,
        title: String::new(),
    };
    let colour = |(x, y): (i32, i32)| {
        let k = 3 * (y as usize * width as usize + x as usize);
        (pixels[k], pixels[k + 1], pixels[k + 2])
    };
    let red = (FRONT.0, FRONT.1, FRONT.2);
    let at: Vec<(i32, i32)> = front
        .iter()
        .map(|&(x, y)| figure.pixel(PARETO_SIZE, x, y).unwrap())
        .collect();
    // The best's ring and the start's square may cross a neighbour's centre: leave out
    // the pixels near a marker but not at its centre.
    let marker = |design: usize| {
        let r = run.row(design).unwrap();
        let (x, y) = (run.objective(r, 0), run.objective(r, 1));
        figure.pixel(PARETO_SIZE, x, y).unwrap()
    };
    let markers = [marker(run.best.unwrap()), marker(1)];
    let clear = |(x, y): (i32, i32)| {
        markers.iter().all(|m| {
            let d = (x - m.0).abs().max((y - m.1).abs());
            d == 0 || d > 12
        })
    };
    let mut checked = 0;
    for (p, px) in front.iter().zip(&at) {
        if clear(*px) {
            assert_eq!(colour(*px), red, "front design {p:?} at pixel {px:?}");
            checked += 1;
        }
    }
    assert!(checked >= 3, "{checked} front designs checked");
    let joins: Vec<(i32, i32)> = at
        .windows(2)
        .map(|w| ((w[0].0 + w[1].0) / 2, (w[0].1 + w[1].1) / 2))
        .filter(|&m| clear(m))
        .collect();
    assert!(!joins.is_empty());
    for middle in joins {
        assert_eq!(colour(middle), red, "the join at {middle:?}");
    }
    // The front spans the plot: its ends are far apart in pixels, inside the picture.
    let (first, last) = (at[0], at[at.len() - 1]);
    assert!((last.0 - first.0).abs() > 200, "{first:?} {last:?}");
    for (x, y) in [first, last] {
        assert!(x > 80 && x < PARETO_SIZE.width as i32 - 10, "{x}");
        assert!(y > 30 && y < PARETO_SIZE.height as i32 - 48, "{y}");
    }
}

#[test]
fn the_report_names_every_picture_and_holds_the_best_design_as_written() {
    let (folder, drawn) = drawn_run("report", TINY);
    let report = drawn.report.clone().expect("a report");
    assert_eq!(report, folder.join("design-report.html"));
    let html = std::fs::read_to_string(&report).unwrap();
    for name in names(&drawn) {
        assert!(html.contains(&name), "{name}");
    }
    assert!(html.contains("<title>hexamap design: tiny</title>"));
    assert!(html.contains("Three lengths of the paper&#39;s Hexa &lt;for&gt; a test"));
    assert!(html.contains("<code>maximise gci</code>"));
    assert!(html.contains("<code>footprint_mm &lt;= 610</code>"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("design-summary.json")).unwrap())
            .unwrap();
    let best = summary["best"]["design"].as_u64().unwrap().to_string();
    assert!(html.contains(&format!("<th>best (design {best})</th>")));
    let rows = crate::common::read_csv(&folder.join("designs.csv"));
    let best_row = rows.iter().find(|r| r["design"] == best).unwrap();
    let start_row = rows.iter().find(|r| r["design"] == "1").unwrap();
    for column in [
        "hexa.h_mm",
        "hexa.l_mm",
        "hexa.rb_mm",
        "gci",
        "footprint_mm",
    ] {
        let (b, s) = (&best_row[column], &start_row[column]);
        let row = format!("<tr><td>{column}</td><td>mm</td><td>{s}</td><td>{b}</td></tr>");
        let row = if column == "gci" {
            row.replace("<td>mm</td>", "<td>1</td>")
        } else {
            row
        };
        assert!(html.contains(&row), "{row}");
    }
    // The front's table holds every pareto.csv row; the files are listed.
    let front = crate::common::read_csv(&folder.join("pareto.csv"));
    assert!(html.contains(&format!("pareto.csv, {} designs", front.len())));
    for row in &front {
        assert!(html.contains(&format!("<td>{}</td>", row["gci"])));
    }
    for file in [
        "designs.csv",
        "best.toml",
        "best-task.toml",
        "design-study.toml",
    ] {
        assert!(html.contains(&format!("<td>{file}</td>")), "{file}");
    }
}

#[test]
fn one_objective_draws_no_front() {
    let text = TINY
        .replace("[[objective]]\nmaximise = \"footprint_mm\"\n", "")
        .replace("\"nsga2\"", "\"evolution\"");
    let (folder, drawn) = drawn_run("single", &text);
    assert_eq!(
        names(&drawn),
        [
            "design-convergence.png",
            "design-variables.png",
            "design-robot.png"
        ]
    );
    assert!(!folder.join("design-pareto.png").exists());
    assert!(drawn.notes.iter().any(|n| n.contains("one objective")));
    let html = std::fs::read_to_string(drawn.report.unwrap()).unwrap();
    assert!(!html.contains("The Pareto front"));
    // The convergence never gets worse: the best gci so far only grows.
    let run = DesignRun::read(&folder).unwrap();
    let best: Vec<f64> = run.convergence().iter().filter_map(|c| c.1).collect();
    assert!(!best.is_empty());
    assert!(best.windows(2).all(|w| w[1] >= w[0]), "{best:?}");
}

#[test]
fn a_run_without_a_feasible_design_is_drawn_all_the_same() {
    let text = TINY.replace("at_most = 610", "at_most = 1");
    let (folder, drawn) = drawn_run("infeasible", &text);
    assert_eq!(names(&drawn).len(), 4, "{:?}", drawn.notes);
    let run = DesignRun::read(&folder).unwrap();
    assert!(run.rows.iter().all(|r| !r.feasible));
    assert!(run.convergence().iter().all(|c| c.1.is_none()));
    let html = std::fs::read_to_string(drawn.report.unwrap()).unwrap();
    let best = run.best.expect("the design closest to the constraints");
    assert!(html.contains(&format!("<th>best (design {best})</th>")));
}
