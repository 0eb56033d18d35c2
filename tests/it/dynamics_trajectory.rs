//! Trajectories for inverse dynamics: every generator's twist and twist rate against
//! finite differences of its own pose, the cubic spline (through the points, C², exact on
//! cubics), the quintic through given rates, and every bad trajectory CSV's error.

use hexamap::dynamics::Twist;
use hexamap::dynamics::spline::{CubicSpline, EndCondition, QuinticHermite};
use hexamap::dynamics::trajectory::{
    Circle, Hold, PointToPoint, Sequence, Sinusoid, Trajectory, angular_from_rpy,
    rpy_rates_from_angular,
};
use hexamap::input::trajectory_csv::{self, SplineEnds};
use hexamap::kinematics::Pose;
use hexamap::robot::Vec3;

/// The twist from two poses 2h apart: v by central difference, ω from the skew part of
/// R(t+h)·R(t−h)ᵀ.
fn fd_twist(a: &Pose, b: &Pose, h: f64) -> Twist {
    let v = (b.position - a.position) / (2.0 * h);
    let m = b.rotation() * a.rotation().transpose();
    let w = Vec3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) / (4.0 * h);
    Twist::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// At interior times (away from segment joints, where rates may jump): twist against the
/// pose's finite differences, twist rate against the twist's, relative to their size.
fn assert_rates_match_the_pose(name: &str, trajectory: &dyn Trajectory, avoid: &[f64]) {
    let h = 1e-6;
    let duration = trajectory.duration();
    let mut checked = 0;
    for k in 1..40 {
        let t = duration * k as f64 / 40.0 + 1.234e-4;
        if t >= duration - 2.0 * h || avoid.iter().any(|a| (t - a).abs() < 1e-5) {
            continue;
        }
        let (_, twist, rate) = trajectory.at(t);
        let (pm, tm, _) = trajectory.at(t - h);
        let (pp, tp, _) = trajectory.at(t + h);
        let fd = fd_twist(&pm, &pp, h);
        let fd_rate = (tp - tm) / (2.0 * h);
        assert!(
            (twist - fd).norm() <= 1e-6 * (1.0 + twist.norm()),
            "{name}, t = {t}: twist {twist:?} vs finite differences {fd:?}"
        );
        assert!(
            (rate - fd_rate).norm() <= 1e-5 * (1.0 + rate.norm()),
            "{name}, t = {t}: rate {rate:?} vs finite differences {fd_rate:?}"
        );
        checked += 1;
    }
    assert!(checked > 20, "{name}: only {checked} times checked");
}

fn pose(values: [f64; 6]) -> Pose {
    Pose::from_mm_deg(values)
}

#[test]
fn every_generator_gives_the_rates_of_its_own_pose() {
    let start = pose([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let end = pose([100.0, -50.0, -380.0, 8.0, -5.0, 20.0]);
    let p2p = PointToPoint::new(start, end, 0.4).unwrap();
    assert_rates_match_the_pose("point to point", &p2p, &[]);

    let circle = Circle::new(
        Vec3::new(0.02, -0.01, -0.42),
        0.08,
        Vec3::new(0.3, -0.2, 1.0),
        0.7,
        0.4,
        Vec3::new(0.05, -0.1, 0.2),
        1.0,
    )
    .unwrap();
    assert_rates_match_the_pose("circle", &circle, &[]);
    // On its circle: constant distance from the centre, in the plane.
    let normal = Vec3::new(0.3, -0.2, 1.0).normalize();
    for k in 0..10 {
        let (p, twist, _) = circle.at(0.1 * k as f64);
        let d = p.position - Vec3::new(0.02, -0.01, -0.42);
        assert!((d.norm() - 0.08).abs() < 1e-15 && d.dot(&normal).abs() < 1e-15);
        assert!(
            (twist.fixed_rows::<3>(0).norm() - 0.08 * std::f64::consts::TAU / 0.7).abs() < 1e-12
        );
        assert_eq!(p.rpy, Vec3::new(0.05, -0.1, 0.2));
    }
    assert!(
        Circle::new(
            Vec3::zeros(),
            0.1,
            Vec3::zeros(),
            1.0,
            0.0,
            Vec3::zeros(),
            1.0
        )
        .is_none()
    );
    assert!(Circle::new(Vec3::zeros(), 0.0, Vec3::z(), 1.0, 0.0, Vec3::zeros(), 1.0).is_none());

    let sinusoid = Sinusoid::new(
        pose([10.0, 0.0, -430.0, 2.0, -3.0, 5.0]),
        [0.03, 0.02, 0.01, 0.15, 0.1, 0.3],
        [1.0, 1.5, 2.0, 0.8, 1.2, 0.5],
        [0.0, 0.5, 1.0, 1.5, 2.0, 2.5],
        1.5,
    )
    .unwrap();
    assert_rates_match_the_pose("sinusoid", &sinusoid, &[]);

    let hold = Hold::new(end, 0.2).unwrap();
    let (p, twist, rate) = hold.at(0.1);
    assert_eq!((p, twist, rate), (end, Twist::zeros(), Twist::zeros()));
    assert!(Hold::new(end, 0.0).is_none());

    let back = PointToPoint::new(end, start, 0.3).unwrap();
    let sequence = Sequence::new(vec![Box::new(p2p), Box::new(hold), Box::new(back)]).unwrap();
    assert!((sequence.duration() - 0.9).abs() < 1e-15);
    assert_eq!(sequence.starts(), &[0.0, 0.4, 0.6000000000000001]);
    assert_rates_match_the_pose("sequence", &sequence, &[0.4, 0.6]);
    // Each segment keeps its own clock.
    let (a, _, _) = sequence.at(0.75);
    let (b, _, _) = back.at(0.75 - 0.6000000000000001);
    assert_eq!(a, b);
}

#[test]
fn angle_rates_and_angular_velocity_are_inverse() {
    let rpy = Vec3::new(0.3, -0.6, 1.2);
    let (rate, accel) = (Vec3::new(0.4, -1.1, 0.7), Vec3::new(-2.0, 0.5, 3.0));
    let (omega, alpha) = angular_from_rpy(&rpy, &rate, &accel);
    let (r2, a2) = rpy_rates_from_angular(&rpy, &omega, &alpha).unwrap();
    assert!((r2 - rate).norm() < 1e-14 && (a2 - accel).norm() < 1e-13);
    let locked = Vec3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0);
    assert!(rpy_rates_from_angular(&locked, &omega, &alpha).is_none());
}

fn knots() -> (Vec<f64>, Vec<f64>) {
    let t = vec![0.0, 0.13, 0.3, 0.38, 0.61, 0.8, 1.0];
    let y = t.iter().map(|x: &f64| (3.0 * x).sin() + 0.2 * x).collect();
    (t, y)
}

#[test]
fn cubic_spline_passes_through_the_points_and_is_c2() {
    let (t, y) = knots();
    for end in [
        EndCondition::Natural,
        EndCondition::Clamped {
            start: 0.0,
            end: 0.0,
        },
        EndCondition::Clamped {
            start: 1.5,
            end: -2.0,
        },
    ] {
        let spline = CubicSpline::new(&t, &y, end).unwrap();
        for (ti, yi) in t.iter().zip(&y) {
            assert!((spline.eval(*ti).0 - yi).abs() < 1e-14, "{end:?} at {ti}");
        }
        // Both sides of every interior knot: the jumps of value, slope and curvature across
        // 2ε shrink with ε (continuous), where a jump of the curvature itself would stay.
        let jumps = |k: f64, eps: f64| {
            let (l, r) = (spline.eval(k - eps), spline.eval(k + eps));
            [(l.0 - r.0).abs(), (l.1 - r.1).abs(), (l.2 - r.2).abs()]
        };
        for &k in &t[1..t.len() - 1] {
            let (wide, narrow) = (jumps(k, 1e-4), jumps(k, 1e-5));
            for d in 0..3 {
                assert!(
                    narrow[d] < 1e-9 || narrow[d] < wide[d] / 5.0,
                    "{end:?}: derivative {d} jumps at {k}: {} then {}",
                    wide[d],
                    narrow[d]
                );
            }
        }
        // The derivatives are those of the curve itself.
        for k in 1..50 {
            let x = k as f64 / 50.0 + 0.003;
            let h = 1e-6;
            let (p, d, dd) = spline.eval(x);
            let (pm, dm, _) = spline.eval(x - h);
            let (pp, dp, _) = spline.eval(x + h);
            assert!(
                (d - (pp - pm) / (2.0 * h)).abs() < 1e-6,
                "{end:?} slope at {x}"
            );
            assert!(
                (dd - (dp - dm) / (2.0 * h)).abs() < 1e-5,
                "{end:?} curvature at {x}"
            );
            assert!(p.is_finite());
        }
        match end {
            EndCondition::Natural => {
                assert!(spline.eval(0.0).2.abs() < 1e-12 && spline.eval(1.0).2.abs() < 1e-12)
            }
            EndCondition::Clamped { start, end } => {
                assert!((spline.eval(0.0).1 - start).abs() < 1e-12);
                assert!((spline.eval(1.0).1 - end).abs() < 1e-12);
            }
        }
    }
    assert!(CubicSpline::new(&[0.0], &[1.0], EndCondition::Natural).is_none());
    assert!(CubicSpline::new(&[0.0, 0.0], &[1.0, 2.0], EndCondition::Natural).is_none());
}

#[test]
fn clamped_spline_reproduces_a_cubic_exactly() {
    let (t, _) = knots();
    let p = |x: f64| 0.5 - 1.2 * x + 3.0 * x * x - 2.5 * x * x * x;
    let dp = |x: f64| -1.2 + 6.0 * x - 7.5 * x * x;
    let ddp = |x: f64| 6.0 - 15.0 * x;
    let y: Vec<f64> = t.iter().map(|&x| p(x)).collect();
    let spline = CubicSpline::new(
        &t,
        &y,
        EndCondition::Clamped {
            start: dp(0.0),
            end: dp(1.0),
        },
    )
    .unwrap();
    for k in 0..=100 {
        let x = k as f64 / 100.0;
        let (v, d, dd) = spline.eval(x);
        assert!((v - p(x)).abs() < 1e-13, "value at {x}");
        assert!((d - dp(x)).abs() < 1e-12, "slope at {x}");
        assert!((dd - ddp(x)).abs() < 1e-11, "curvature at {x}");
    }
}

#[test]
fn quintic_through_rates_is_exact_at_the_knots_and_reproduces_a_quintic() {
    let (t, _) = knots();
    let p =
        |x: f64| 0.1 + x - 2.0 * x.powi(2) + 0.7 * x.powi(3) + 1.1 * x.powi(4) - 0.9 * x.powi(5);
    let dp = |x: f64| 1.0 - 4.0 * x + 2.1 * x.powi(2) + 4.4 * x.powi(3) - 4.5 * x.powi(4);
    let ddp = |x: f64| -4.0 + 4.2 * x + 13.2 * x.powi(2) - 18.0 * x.powi(3);
    let knots: Vec<[f64; 3]> = t.iter().map(|&x| [p(x), dp(x), ddp(x)]).collect();
    let q = QuinticHermite::new(&t, &knots).unwrap();
    for k in 0..=100 {
        let x = k as f64 / 100.0;
        let (v, d, dd) = q.eval(x);
        assert!(
            (v - p(x)).abs() < 1e-13 && (d - dp(x)).abs() < 1e-12 && (dd - ddp(x)).abs() < 1e-10,
            "at {x}"
        );
    }
}

fn csv(rows: &[[f64; 7]], extra_header: &str, extra: &[Vec<f64>]) -> String {
    let mut text = format!("t_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg{extra_header}\n");
    for (k, r) in rows.iter().enumerate() {
        let mut cells: Vec<String> = r.iter().map(|v| v.to_string()).collect();
        if let Some(e) = extra.get(k) {
            cells.extend(e.iter().map(|v| v.to_string()));
        }
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}

#[test]
fn trajectory_csv_spline_goes_through_every_row_at_rest_at_the_ends() {
    // The rows of a motion of every coordinate; the first row at t = 1 s.
    let rows: Vec<[f64; 7]> = (0..9)
        .map(|k| {
            let t = k as f64 * 0.05;
            let s = (7.0 * t).sin();
            [
                1.0 + t,
                40.0 * s,
                -20.0 * t,
                -430.0 + 15.0 * s,
                3.0 * s,
                -4.0 * t,
                10.0 * s * s,
            ]
        })
        .collect();
    let text = csv(&rows, "", &[]);
    for ends in [SplineEnds::AtRest, SplineEnds::Natural] {
        let trajectory = trajectory_csv::parse_str(&text, "rows.csv", ends).unwrap();
        // The same file as a spreadsheet saves it, with a UTF-8 byte order mark.
        let with_bom = trajectory_csv::parse_str(&format!("\u{feff}{text}"), "bom.csv", ends)
            .unwrap_or_else(|e| panic!("a byte order mark is refused: {e}"));
        assert_eq!(with_bom.knots(), trajectory.knots());
        assert!(!trajectory.with_rates);
        assert_eq!(trajectory.start_time, 1.0);
        assert!((trajectory.duration() - 0.4).abs() < 1e-12);
        let knots = trajectory.knots().unwrap();
        assert_eq!(knots.len(), rows.len());
        for (row, &t) in rows.iter().zip(&knots) {
            let (p, _, _) = trajectory.at(t);
            let back = p.to_mm_deg();
            for i in 0..6 {
                assert!(
                    (back[i] - row[i + 1]).abs() < 1e-9,
                    "{ends:?} row t = {t}: {back:?} vs {row:?}"
                );
            }
        }
        assert_rates_match_the_pose(ends.name(), &trajectory, &knots);
        let (_, start_twist, _) = trajectory.at(0.0);
        let (_, end_twist, _) = trajectory.at(0.4);
        let at_rest = start_twist.norm() < 1e-12 && end_twist.norm() < 1e-12;
        assert_eq!(
            at_rest,
            ends == SplineEnds::AtRest,
            "{ends:?}: {start_twist:?} {end_twist:?}"
        );
    }
}

#[test]
fn trajectory_csv_with_rates_reproduces_them_at_every_row() {
    // Rows sampled from a sinusoid, with its exact twist and rate.
    let sinusoid = Sinusoid::new(
        pose([0.0, 10.0, -440.0, 1.0, -2.0, 3.0]),
        [0.02, 0.03, 0.01, 0.1, 0.12, 0.2],
        [1.0, 0.7, 1.3, 0.9, 1.1, 0.6],
        [0.3, 0.0, 1.0, 0.5, 2.0, 1.0],
        1.0,
    )
    .unwrap();
    let mut rows = Vec::new();
    let mut extra = Vec::new();
    for k in 0..=20 {
        let t = k as f64 * 0.05;
        let (p, v, a) = sinusoid.at(t);
        let m = p.to_mm_deg();
        rows.push([t, m[0], m[1], m[2], m[3], m[4], m[5]]);
        let edge = |x: &Twist| {
            vec![
                x[0] * 1e3,
                x[1] * 1e3,
                x[2] * 1e3,
                x[3].to_degrees(),
                x[4].to_degrees(),
                x[5].to_degrees(),
            ]
        };
        extra.push([edge(&v), edge(&a)].concat());
    }
    let header = ",vx_mm_s,vy_mm_s,vz_mm_s,wx_deg_s,wy_deg_s,wz_deg_s,ax_mm_s2,ay_mm_s2,az_mm_s2,alx_deg_s2,aly_deg_s2,alz_deg_s2";
    let trajectory =
        trajectory_csv::parse_str(&csv(&rows, header, &extra), "rates.csv", SplineEnds::AtRest)
            .unwrap();
    assert!(trajectory.with_rates);
    for k in 0..=20 {
        let t = k as f64 * 0.05;
        let (p, v, a) = trajectory.at(t);
        let (pe, ve, ae) = sinusoid.at(t);
        assert!(
            (p.position - pe.position).norm() < 1e-12
                && (p.rotation() - pe.rotation()).norm() < 1e-12
        );
        assert!((v - ve).norm() < 1e-9 * (1.0 + ve.norm()), "twist at {t}");
        assert!((a - ae).norm() < 1e-9 * (1.0 + ae.norm()), "rate at {t}");
    }
    let knots = trajectory.knots().unwrap();
    assert_rates_match_the_pose("csv with rates", &trajectory, &knots);
    // Between rows, close to the sinusoid it samples.
    let (p, _, _) = trajectory.at(0.525);
    assert!((p.position - sinusoid.at(0.525).0.position).norm() < 1e-6);
}

#[test]
fn every_bad_trajectory_csv_names_its_line_and_column() {
    let dir = crate::common::data("bad/trajectories");
    let mut checked = 0;
    for (path, expected) in crate::common::bad_files(&dir, |name| name.ends_with(".csv")) {
        let error = trajectory_csv::load(&path, SplineEnds::AtRest)
            .err()
            .unwrap_or_else(|| panic!("{} loads", path.display()))
            .to_string();
        assert!(
            error.starts_with(&path.display().to_string()) && error.contains(&expected),
            "{}: {error}\nexpected: {expected}",
            path.display()
        );
        checked += 1;
    }
    assert!(checked >= 10, "{checked} bad files");
    let missing = trajectory_csv::load(&dir.join("no-such.csv"), SplineEnds::AtRest).unwrap_err();
    assert!(
        missing
            .to_string()
            .contains("cannot read the trajectory file")
    );
}
