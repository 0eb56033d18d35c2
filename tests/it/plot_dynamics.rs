//! The dynamics pictures: the plotted series against the CSV read by Python's csv module,
//! gaps where a sample has no dynamics, bad CSVs, valid images of the requested size.

use hexamap::plot::Size;
use hexamap::plot::dynamics::{DynamicsSeries, ForcesFigure, TorquesFigure, write_figures};
use std::path::{Path, PathBuf};

/// A time series from the binary: `hexamap dynamics --to`, into `dir/name`.
fn series_csv(dir: &Path, name: &str, to: &str, samples: usize) -> PathBuf {
    let path = dir.join(name);
    let out = crate::common::hexamap()
        .args([
            "dynamics",
            "--robot",
            "paper",
            "--pose",
            "0,0,-450,0,0,0",
            "--to",
            to,
        ])
        .args([
            "--duration",
            "0.5",
            "--samples",
            &samples.to_string(),
            "--output",
        ])
        .arg(&path)
        .output()
        .unwrap();
    // Exit code 1 when some samples have no dynamics: the CSV is written all the same.
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    path
}

/// Every column `name` of the CSV as Python's csv module reads it: None for empty cells.
fn python_columns(path: &Path, names: &[String]) -> Vec<Vec<Option<f64>>> {
    let mut args = vec![path.as_os_str()];
    args.extend(names.iter().map(std::ffi::OsStr::new));
    let columns = crate::common::python_json(
        "import csv, json, sys\n\
         rows = list(csv.DictReader(open(sys.argv[1])))\n\
         names = sys.argv[2:]\n\
         print(json.dumps([[float(r[n]) if r[n] != '' else None for r in rows] for n in names]))",
        &args,
    );
    serde_json::from_value(columns).unwrap()
}

/// The points of some runs, flattened, and the x values where a run ends early.
fn points(runs: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    runs.iter().flatten().copied().collect()
}

#[test]
fn plotted_series_are_the_csv_columns() {
    let dir = crate::common::fresh_dir("plot-dynamics", "columns");
    let csv = series_csv(&dir, "t.csv", "50,0,-400,0,0,0", 41);
    let data = DynamicsSeries::read(&csv).unwrap();
    let mut names = vec!["t_s".to_string()];
    for j in 1..=6 {
        names.push(format!("tau{j}_nm"));
    }
    for (prefix, unit) in [("f_b", "n"), ("f_c", "n"), ("f_a", "n"), ("m_a", "nm")] {
        for j in 1..=6 {
            names.push(format!("{prefix}{j}_{unit}"));
        }
    }
    let columns = python_columns(&csv, &names);
    let t: Vec<f64> = columns[0].iter().map(|v| v.unwrap()).collect();
    assert_eq!(t.len(), 41);
    assert_eq!(data.t, t);
    let torques = TorquesFigure {
        data: &data,
        title: String::new(),
    }
    .series();
    for j in 0..6 {
        let want: Vec<(f64, f64)> = t
            .iter()
            .zip(&columns[1 + j])
            .map(|(t, v)| (*t, v.unwrap()))
            .collect();
        assert_eq!(torques[j], vec![want], "tau{}", j + 1);
    }
    let forces = ForcesFigure {
        data: &data,
        title: String::new(),
    }
    .series();
    for f in 0..4 {
        for j in 0..6 {
            let column = &columns[7 + 6 * f + j];
            let want: Vec<(f64, f64)> = t
                .iter()
                .zip(column)
                .map(|(t, v)| (*t, v.unwrap()))
                .collect();
            assert_eq!(forces[f][j], vec![want.clone()], "{}", names[7 + 6 * f + j]);
            // Magnitudes: never negative.
            assert!(want.iter().all(|p| p.1 >= 0.0));
        }
    }
}

#[test]
fn samples_without_dynamics_are_gaps_not_zeros() {
    let dir = crate::common::fresh_dir("plot-dynamics", "gaps");
    // Leaves the workspace part-way: the last samples have no inverse kinematics.
    let csv = series_csv(&dir, "out.csv", "700,0,-450,0,0,0", 21);
    let text = std::fs::read_to_string(&csv).unwrap();
    // A gap in the middle too: sample 3's row turned into a failed one, as the
    // writer writes them (its status, then empty cells).
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let status = header.iter().position(|h| *h == "status").unwrap();
    let mut cells: Vec<String> = lines[4].split(',').map(String::from).collect();
    for cell in cells.iter_mut().skip(status + 1) {
        cell.clear();
    }
    cells[status] = "singular".into();
    lines[4] = cells.join(",");
    let edited = dir.join("gaps.csv");
    std::fs::write(&edited, lines.join("\n") + "\n").unwrap();

    let data = DynamicsSeries::read(&edited).unwrap();
    let failed: Vec<f64> = data.failed().iter().map(|f| f.0).collect();
    assert!(failed.len() >= 3, "{failed:?}");
    assert!(failed.contains(&data.t[3]) && failed.contains(&data.t[20]));
    let torques = TorquesFigure {
        data: &data,
        title: String::new(),
    }
    .series();
    let forces = ForcesFigure {
        data: &data,
        title: String::new(),
    }
    .series();
    let every = torques.iter().chain(forces.iter().flatten());
    for runs in every {
        // Broken at the failed middle sample: a run before it, one (or more) after.
        assert!(runs.len() >= 2, "{runs:?}");
        assert_eq!(runs[0].last().unwrap().0, data.t[2]);
        assert_eq!(runs[1][0].0, data.t[4]);
        let drawn = points(runs);
        // No point at a failed time, and one at every ok time.
        for (t, s) in data.t.iter().zip(&data.status) {
            assert_eq!(drawn.iter().any(|p| p.0 == *t), s == "ok", "t = {t}, {s}");
        }
        assert_eq!(drawn.len(), data.t.len() - failed.len());
    }
}

#[test]
fn pictures_are_valid_png_and_svg_of_the_requested_size() {
    let dir = crate::common::fresh_dir("plot-dynamics", "sizes");
    let csv = series_csv(&dir, "t.csv", "700,0,-450,0,0,0", 21);
    let torques = Size {
        width: 800,
        height: 500,
    };
    let forces = Size {
        width: 1000,
        height: 760,
    };
    let files = write_figures(&csv, &dir, &["png", "svg"], torques, forces).unwrap();
    let sizes: Vec<(u32, u32)> = files
        .iter()
        .map(|f| {
            if f.extension().unwrap() == "png" {
                crate::common::png_size(f)
            } else {
                let root = crate::common::svg_root(f);
                assert!(root.tag.ends_with("svg"), "{}", root.tag);
                (root.width, root.height)
            }
        })
        .collect();
    assert_eq!(sizes, [(800, 500), (1000, 760), (800, 500), (1000, 760)]);
}

#[test]
fn bad_csvs_are_refused_naming_the_file_line_and_column() {
    let dir = crate::common::fresh_dir("plot-dynamics", "bad");
    let good = series_csv(&dir, "t.csv", "50,0,-400,0,0,0", 5);
    let text = std::fs::read_to_string(&good).unwrap();
    let write = |name: &str, content: String| {
        let path = dir.join(name);
        std::fs::write(&path, content).unwrap();
        path
    };
    let missing = write("missing.csv", text.replacen("f_a3_n", "fa3", 1));
    let error = DynamicsSeries::read(&missing).unwrap_err().to_string();
    assert!(
        error.contains("missing.csv") && error.contains("`f_a3_n`"),
        "{error}"
    );
    // Line 3 (the second sample): an ok row with a word for a torque.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let tau2 = header.iter().position(|h| *h == "tau2_nm").unwrap();
    let mut cells: Vec<String> = lines[2].split(',').map(String::from).collect();
    cells[tau2] = "fast".into();
    lines[2] = cells.join(",");
    let word = write("word.csv", lines.join("\n"));
    let error = DynamicsSeries::read(&word).unwrap_err().to_string();
    assert!(
        error.contains("word.csv") && error.contains("line 3") && error.contains("`tau2_nm`"),
        "{error}"
    );
    // Time going backwards.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines.swap(2, 3);
    let back = write("back.csv", lines.join("\n"));
    let error = DynamicsSeries::read(&back).unwrap_err().to_string();
    assert!(
        error.contains("line 4") && error.contains("increasing time"),
        "{error}"
    );
    // Through the binary: exit code 2 and the message, no panic.
    let out = crate::common::hexamap()
        .args(["plot-dynamics"])
        .arg(&missing)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("missing.csv") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn plot_dynamics_writes_both_pictures_beside_the_csv() {
    let dir = crate::common::fresh_dir("plot-dynamics", "cli");
    let csv = series_csv(&dir, "t.csv", "50,0,-400,0,0,0", 21);
    let out = crate::common::hexamap()
        .arg("plot-dynamics")
        .arg(&csv)
        .args(["--formats", "png,svg"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in [
        "dynamics-torques.png",
        "dynamics-forces.png",
        "dynamics-torques.svg",
        "dynamics-forces.svg",
    ] {
        assert!(dir.join(name).is_file(), "{name}");
    }
}

/// A dynamics study run draws its torques and forces and a report that embeds both
/// (decodable PNGs, no outside reference); `--no-plots` draws nothing.
#[test]
fn a_dynamics_run_writes_its_pictures_and_report() {
    let dir = crate::common::fresh_dir("plot-dynamics", "run");
    let study = crate::common::repo("studies/paper-dynamics.toml");
    for (tag, extra) in [("plots", None), ("none", Some("--no-plots"))] {
        let out = dir.join(tag);
        crate::common::hexamap()
            .arg("dynamics")
            .arg(&study)
            .arg("--output")
            .arg(&out)
            .args(["--force", "--quiet"])
            .args(extra)
            .assert()
            .success();
        let pictures = [
            "dynamics-torques.png",
            "dynamics-forces.png",
            "dynamics-report.html",
        ];
        if extra.is_some() {
            assert!(pictures.iter().all(|p| !out.join(p).exists()));
            continue;
        }
        for picture in &pictures[..2] {
            let file = std::fs::File::open(out.join(picture)).unwrap();
            let mut reader = png::Decoder::new(std::io::BufReader::new(file))
                .read_info()
                .expect("a PNG header");
            let mut buffer = vec![0; reader.output_buffer_size()];
            let info = reader.next_frame(&mut buffer).expect("PNG data");
            assert!(info.width >= 400 && info.height >= 300, "{picture}");
        }
        let html = std::fs::read_to_string(out.join(pictures[2])).unwrap();
        assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 2);
        assert!(
            !html.contains("http"),
            "the report refers to nothing outside"
        );
        assert!(html.contains("paper-dynamics"));
    }
}
