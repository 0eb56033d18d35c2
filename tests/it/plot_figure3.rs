//! The paper's Fig. 3 pictures: the drawn robot and force ellipsoids against independent
//! formulations, and the pictures of the path study.

use crate::common::png_size;
use hexamap::kinematics::jacobian::jacobians;
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::metrics::MetricSettings;
use hexamap::plot::robot::{ForceEllipsoid, Part, RobotPoints, View};
use hexamap::robot::presets::preset;
use hexamap::robot::{CHAINS, Vec3};
use nalgebra::{Matrix2, Matrix3, SymmetricEigen};

/// Poses along the Fig. 3 path and a few random reachable ones.
fn poses() -> Vec<Pose> {
    let robot = preset("paper").unwrap();
    let mut poses: Vec<Pose> = [0.0, 60.0, 120.0, 180.0, 199.0]
        .iter()
        .map(|&x| Pose::from_mm_deg([x, 0.0, -350.0, 0.0, 0.0, 0.0]))
        .collect();
    poses.extend(crate::common::reachable_poses(&robot, robot.mode, 20, 7));
    poses
}

/// M = the top-left 3×3 block of (JᵀJ)⁻¹, from the library's Jacobian and a plain
/// nalgebra inverse (not the metrics' QR and Jacobi path).
fn m_matrix(pose: &Pose) -> Matrix3<f64> {
    let robot = preset("paper").unwrap();
    let ik = solve_chains(&robot, pose, robot.mode).unwrap();
    let j = jacobians(&robot, &ik).j();
    let inv = (j.transpose() * j).try_inverse().unwrap();
    inv.fixed_view::<3, 3>(0, 0).into_owned()
}

#[test]
fn drawn_points_close_every_chain() {
    let robot = preset("paper").unwrap();
    for pose in poses() {
        let p = RobotPoints::at(&robot, &pose, robot.mode).unwrap();
        for j in 0..CHAINS {
            let c = &robot.chains[j];
            assert!(((p.pa[j] - p.ps[j]).norm() - c.l).abs() < 1e-12, "arm {j}");
            assert!(((p.pi[j] - p.pa[j]).norm() - c.h).abs() < 1e-12, "rod {j}");
            // Pi is where the platform carries it.
            let pi = pose.position + pose.rotation() * c.bp;
            assert!((p.pi[j] - pi).norm() < 1e-12);
        }
        // The drawn arm and rod strokes are these very points.
        for s in p.segments(0.05) {
            match s.part {
                Part::Rod => {
                    let h = robot.chains[s.chain - 1].h;
                    assert!(((s.to - s.from).norm() - h).abs() < 1e-12);
                }
                Part::Arm => {
                    let l = robot.chains[s.chain - 1].l;
                    assert!(((s.to - s.from).norm() - l).abs() < 1e-12);
                }
                _ => {}
            }
        }
    }
}

#[test]
fn semi_axes_and_directions_are_the_eigen_decomposition_of_m() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    for pose in poses() {
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        let m = m_matrix(&pose);
        let eig = SymmetricEigen::new(m);
        let mut want: Vec<f64> = eig.eigenvalues.iter().map(|l| 1.0 / l.sqrt()).collect();
        want.sort_by(f64::total_cmp);
        for k in 0..3 {
            let rel = (e.semi_axes[k] - want[k]).abs() / want[k];
            assert!(rel < 1e-8, "fe{k}: {} vs {}", e.semi_axes[k], want[k]);
            // M d = d / fe²: each direction is an eigenvector with the matching value.
            let d = e.directions[k];
            let residual = m * d - d / e.semi_axes[k].powi(2);
            assert!(residual.norm() * e.semi_axes[k].powi(2) < 1e-7, "dir{k}");
        }
        // And the axes rebuild M.
        assert!((e.shape_matrix() - m).norm() / m.norm() < 1e-8);
    }
}

#[test]
fn ellipsoid_points_satisfy_ft_m_f_equal_one() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let mut rng = crate::common::Rng::new(3);
    for pose in poses() {
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        let m = m_matrix(&pose);
        let mut forces: Vec<Vec3> = e.principal_ellipses(48).into_iter().flatten().collect();
        forces.extend((0..50).map(|_| e.force(rng.unit_vector())));
        for f in forces {
            let q = (f.transpose() * m * f)[0];
            assert!((q - 1.0).abs() < 1e-7, "fᵀMf = {q}");
        }
        // Drawing scales about Pc.
        let f = e.force(Vec3::x());
        assert!((e.drawn(f, 0.02) - pose.position - f * 0.02).norm() < 1e-15);
    }
}

#[test]
fn outline_bounds_and_touches_the_projected_ellipsoid() {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let view = View::default();
    let mut rng = crate::common::Rng::new(11);
    for pose in poses() {
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        let scale = 0.02;
        let outline = e.outline(&view, scale, 360);
        // The outline's own shape matrix, from its points: S = 2·mean(w wᵀ).
        let c = view.project(e.centre);
        let s: Matrix2<f64> = outline
            .iter()
            .map(|&(x, y)| {
                let w = nalgebra::Vector2::new(x - c.0, y - c.1);
                w * w.transpose()
            })
            .sum::<Matrix2<f64>>()
            * (2.0 / outline.len() as f64);
        let s_inv = s.try_inverse().unwrap();
        let mut largest: f64 = 0.0;
        for _ in 0..4000 {
            let p = view.project(e.drawn(e.force(rng.unit_vector()), scale));
            let w = nalgebra::Vector2::new(p.0 - c.0, p.1 - c.1);
            let q = (w.transpose() * s_inv * w)[0];
            assert!(q <= 1.0 + 1e-9, "a surface point outside the outline: {q}");
            largest = largest.max(q);
        }
        assert!(largest > 0.98, "the outline is too large: {largest}");
    }
}

/// The SVG's root width and height, parsed by Python's XML parser.
fn svg_size(path: &std::path::Path) -> (u32, u32) {
    let root = crate::common::svg_root(path);
    assert!(root.tag.ends_with("svg"), "{}", root.tag);
    assert!(
        root.elements > 50,
        "an SVG with almost nothing in it: {} elements",
        root.elements
    );
    (root.width, root.height)
}

fn fig3_data() -> hexamap::plot::figure3::Figure3Data {
    let file = crate::common::repo("studies/paper-fig3.toml");
    let study = hexamap::input::study::Study::load(&file).unwrap();
    hexamap::plot::figure3::Figure3Data::from_study(&study, &file, None).unwrap()
}

#[test]
fn semi_axes_plot_shows_fe_min_falling_to_the_type_ii_singularity() {
    use hexamap::plot::figure3::SemiAxesFigure;
    let data = fig3_data();
    let figure = SemiAxesFigure { data: &data };
    let series = figure.series();
    assert_eq!(
        series.each_ref().map(|(name, _)| *name),
        ["fe_min", "fe_mid", "fe_max"]
    );
    // Every pose of the path is reachable: one unbroken line of 201 points each.
    for (name, runs) in &series {
        assert_eq!(runs.len(), 1, "{name}");
        assert_eq!(runs[0].len(), 201, "{name}");
    }
    let fe_min = &series[0].1[0];
    assert_eq!(fe_min[0].0, 0.0);
    assert_eq!(fe_min[200].0, 200.0);
    // The smallest semi-axis falls all the way from the start to the singularity...
    let (lowest, _) = fe_min
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .unwrap();
    let s_low = fe_min[lowest].0;
    assert!(
        (190.0..197.0).contains(&s_low),
        "lowest fe_min at s = {s_low} mm"
    );
    for w in fe_min[..=lowest].windows(2) {
        assert!(w[1].1 < w[0].1, "fe_min rises at s = {} mm", w[1].0);
    }
    assert!(fe_min[lowest].1 < 0.01 * fe_min[0].1);
    // ... where det_jx_n changes sign (the type II singularity).
    let det = &figure.det_series()[0];
    let crossing = det.windows(2).position(|w| w[0].1 * w[1].1 < 0.0).unwrap();
    assert!((det[crossing].0 - s_low).abs() <= 1.0);
    let singular = data.parallel_singularities();
    assert_eq!(singular.len(), 1);
    assert!((singular[0] - det[crossing].0).abs() <= 1.0, "{singular:?}");
    // The plotted values are the map's: the same numbers the library's metrics give.
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    for &(s, v) in fe_min.iter().step_by(25) {
        let pose = Pose::from_mm_deg([s, 0.0, -350.0, 0.0, 0.0, 0.0]);
        let e = ForceEllipsoid::at(&robot, &pose, robot.mode, &settings).unwrap();
        assert!((e.semi_axes[0] - v).abs() <= 1e-12 * v.max(1.0), "s = {s}");
    }
}

#[test]
fn default_snapshots_are_start_middle_and_end_with_a_stated_scale() {
    let data = fig3_data();
    let s: Vec<f64> = data.snapshots.iter().map(|s| s.s_mm).collect();
    assert_eq!(s, [0.0, 100.0, 200.0]);
    for snap in &data.snapshots {
        assert!((snap.ellipsoid.centre - snap.points.pc).norm() < 1e-15);
    }
    // The largest drawn semi-axis fits next to the 500 mm rods: 7.1 N per N·m at 30 mm.
    assert_eq!(data.scale, 0.03);
    assert_eq!(
        data.scale_text(),
        "ellipsoid scale: 1 N per N·m drawn as 30 mm"
    );
}

#[test]
fn pictures_are_valid_png_and_svg_of_the_requested_size() {
    use hexamap::plot::Size;
    use hexamap::plot::figure3::write_figures;
    let data = fig3_data();
    let dir = crate::common::fresh_dir("plot-figure3", "sizes");
    let robot_size = Size {
        width: 1200,
        height: 500,
    };
    let axes_size = Size {
        width: 640,
        height: 480,
    };
    let files = write_figures(
        &data,
        View::default(),
        &dir,
        &["png", "svg"],
        robot_size,
        axes_size,
    )
    .unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "fig3-robot.png",
            "fig3-semi-axes.png",
            "fig3-robot.svg",
            "fig3-semi-axes.svg"
        ]
    );
    assert_eq!(png_size(&files[0]), (1200, 500));
    assert_eq!(png_size(&files[1]), (640, 480));
    assert_eq!(svg_size(&files[2]), (1200, 500));
    assert_eq!(svg_size(&files[3]), (640, 480));
}

#[test]
fn a_study_that_is_not_a_path_is_refused_naming_the_file() {
    let file = crate::common::repo("studies/paper-slice.toml");
    let study = hexamap::input::study::Study::load(&file).unwrap();
    let error = hexamap::plot::figure3::Figure3Data::from_study(&study, &file, None)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("paper-slice.toml") && error.contains("kind = \"path\""),
        "{error}"
    );
}

#[test]
fn the_fig3_study_run_leaves_both_pictures_and_reports_them() {
    let dir = crate::common::fresh_dir("plot-figure3", "run");
    let out = crate::common::hexamap()
        .arg("map")
        .arg(crate::common::repo("studies/paper-fig3.toml"))
        .arg("--output")
        .arg(&dir)
        .args(["--formats", "csv", "--quiet"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    use hexamap::plot::figure3::{ROBOT_SIZE, SEMI_AXES_SIZE};
    let robot = dir.join("fig3-robot.png");
    let axes = dir.join("fig3-semi-axes.png");
    assert_eq!(png_size(&robot), (ROBOT_SIZE.width, ROBOT_SIZE.height));
    assert_eq!(
        png_size(&axes),
        (SEMI_AXES_SIZE.width, SEMI_AXES_SIZE.height)
    );
    // The run's report embeds them (as images, not links to the files).
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        report.contains("zero-torque force ellipsoid"),
        "no Fig. 3 caption"
    );
    assert!(report.matches("data:image/png;base64,").count() >= 2);
    // It says where det_jx changes sign along the path (fe_min falls to 0 there).
    assert!(
        report.contains("det_jx changes sign (type II singularity) at s = 193.5"),
        "no sign change in the report"
    );
    // The map's own fe_min column is what the semi-axes picture draws.
    let csv = std::fs::read_to_string(dir.join("map.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, fe_min) = (col("x_mm"), col("fe_min"));
    let data = fig3_data();
    let drawn = &hexamap::plot::figure3::SemiAxesFigure { data: &data }.series()[0].1[0];
    for (line, &(s, v)) in lines.zip(drawn) {
        let cells: Vec<&str> = line.split(',').collect();
        let (xs, fs): (f64, f64) = (cells[x].parse().unwrap(), cells[fe_min].parse().unwrap());
        assert!(
            (xs - s).abs() < 1e-9 && (fs - v).abs() <= 1e-12 * v.max(1.0),
            "{line}"
        );
    }
}

#[test]
fn plot_fig3_draws_the_chosen_points() {
    let dir = crate::common::fresh_dir("plot-figure3", "cli");
    let out = crate::common::hexamap()
        .arg("plot-fig3")
        .arg(crate::common::repo("studies/paper-fig3.toml"))
        .args(["--at", "0,150,193.4", "--output"])
        .arg(&dir)
        .args([
            "--formats",
            "svg",
            "--robot-size",
            "900x400",
            "--view",
            "-30,15",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    // Snapped to the path's 1 mm points; the crossing between 193 and 194 mm.
    assert!(
        stdout.contains("s = 150.000 mm: fe_min 0.127438"),
        "{stdout}"
    );
    assert!(
        stdout.contains("s = 193.000 mm: fe_min 0.001324"),
        "{stdout}"
    );
    assert!(
        stdout.contains("det_jx_n changes sign at s = 193.5"),
        "{stdout}"
    );
    assert_eq!(svg_size(&dir.join("fig3-robot.svg")), (900, 400));
    assert_eq!(svg_size(&dir.join("fig3-semi-axes.svg")), (1000, 700));
    // Not a path study: exit code 2 and the reason.
    let out = crate::common::hexamap()
        .arg("plot-fig3")
        .arg(crate::common::repo("studies/paper-slice.toml"))
        .arg("--output")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("paper-slice.toml") && stderr.contains("path study"),
        "{stderr}"
    );
}

/// The rows of `rgb` (`width` wide) from `rows` holding ink (a dark pixel), grouped into
/// runs of consecutive rows: the text lines there, as (first row, height).
fn ink_lines(rgb: &[u8], width: u32, rows: std::ops::Range<u32>) -> Vec<(u32, u32)> {
    let dark = |x: u32, y: u32| {
        let i = 3 * (y * width + x) as usize;
        rgb[i..i + 3].iter().all(|&c| c < 110)
    };
    let mut lines: Vec<(u32, u32)> = Vec::new();
    for y in rows {
        if (0..width).any(|x| dark(x, y)) {
            match lines.last_mut() {
                Some((first, height)) if *first + *height == y => *height += 1,
                _ => lines.push((y, 1)),
            }
        }
    }
    lines
}

/// The last x tick label of the semi-axes picture is drawn whole: no ink in the picture's
/// last columns (it was cut at the right edge), and the robot picture's legend is two
/// lines of text tall enough to read at the report's 1000 px width (14 px type, whose
/// ink is about 11 px from the top of a capital to the foot of a `p`; the legend was
/// 14 px type in the 1500 px picture, shown as 9 px type, 7 px of ink).
#[test]
fn the_last_tick_is_whole_and_the_robot_legend_reads_in_the_report() {
    use hexamap::plot::figure3::{ROBOT_SIZE, RobotFigure, SEMI_AXES_SIZE, SemiAxesFigure};
    let data = fig3_data();
    let size = SEMI_AXES_SIZE;
    let rgb = hexamap::plot::render_rgb(&SemiAxesFigure { data: &data }, size).unwrap();
    let inked = |x: u32| {
        (0..size.height).any(|y| {
            let i = 3 * (y * size.width + x) as usize;
            rgb[i..i + 3].iter().all(|&c| c < 110)
        })
    };
    for x in size.width - 8..size.width {
        assert!(
            !inked(x),
            "ink in column {x}: a label cut at the right edge"
        );
    }
    let size = ROBOT_SIZE;
    let figure = RobotFigure {
        data: &data,
        view: hexamap::plot::robot::View::default(),
    };
    let rgb = hexamap::plot::render_rgb(&figure, size).unwrap();
    let lines = ink_lines(&rgb, size.width, size.height - 70..size.height);
    assert_eq!(lines.len(), 2, "legend lines {lines:?}");
    // Shown at 1000 px of 1500, a line's ink must stay 10 px tall or more.
    let shown = |height: u32| height as f64 * 1000.0 / size.width as f64;
    for (_, height) in lines {
        assert!(shown(height) >= 10.0, "a legend line {height} px tall");
    }
}
