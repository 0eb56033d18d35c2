//! Robot files: the good ones load to the robots they describe, `to_toml` round-trips,
//! and every bad one gives the error its `.expected` file names.

use crate::common::{bad_files, data, fresh_dir};
use hexamap::input::robot_file::{
    RobotError, from_table, load, parse_str, source_table, table_keys,
};
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::metrics::home::home_pose;
use hexamap::output::robot_show::{describe, parametric_toml, to_toml};
use hexamap::robot::parametric::{Pairing, ParametricHexa};
use hexamap::robot::presets::{PRESET_NAMES, paper_geometry, preset, stewartjs_home_height};
use hexamap::robot::{CHAINS, Limits, Robot, Vec3, WorkingMode};
use hexamap::units::{deg, mm, to_deg};
use std::path::Path;

fn load_path(path: &Path) -> Result<Robot, RobotError> {
    load(path.to_str().expect("test paths are UTF-8"))
}

fn good(name: &str) -> Robot {
    let path = data("good").join(name);
    load_path(&path).unwrap_or_else(|e| panic!("{name} should load: {e}"))
}

/// Largest difference between two robots' numbers (m, rad, N·m/rad); `None` when their
/// names, modes or which limits are set differ.
fn difference(a: &Robot, b: &Robot) -> Option<f64> {
    if a.name != b.name || a.mode != b.mode {
        return None;
    }
    let (la, lb) = (&a.limits, &b.limits);
    let some_same = |x: Option<f64>, y: Option<f64>| x.is_some() == y.is_some();
    if !some_same(la.cone_pa, lb.cone_pa)
        || !some_same(la.cone_pi, lb.cone_pi)
        || !some_same(la.rod_diameter, lb.rod_diameter)
    {
        return None;
    }
    let mut worst: f64 = 0.0;
    let mut vec = |x: &Vec3, y: &Vec3| worst = worst.max((x - y).amax());
    for j in 0..CHAINS {
        let (ca, cb) = (&a.chains[j], &b.chains[j]);
        for (x, y) in [
            (&ca.ps, &cb.ps),
            (&ca.e, &cb.e),
            (&ca.r, &cb.r),
            (&ca.er, &cb.er),
            (&ca.bp, &cb.bp),
        ] {
            vec(x, y);
        }
        vec(&la.pa_axis[j], &lb.pa_axis[j]);
        vec(&la.pi_axis[j], &lb.pi_axis[j]);
    }
    for j in 0..CHAINS {
        let (ca, cb) = (&a.chains[j], &b.chains[j]);
        worst = worst.max((ca.l - cb.l).abs()).max((ca.h - cb.h).abs());
        match (la.theta[j], lb.theta[j]) {
            (None, None) => {}
            (Some(x), Some(y)) => worst = worst.max((x.0 - y.0).abs()).max((x.1 - y.1).abs()),
            _ => return None,
        }
        let (ka, kb) = (a.actuator_stiffness[j], b.actuator_stiffness[j]);
        worst = worst.max((ka - kb).abs() / ka.abs().max(kb.abs()));
    }
    for (x, y) in [
        (la.cone_pa, lb.cone_pa),
        (la.cone_pi, lb.cone_pi),
        (la.rod_diameter, lb.rod_diameter),
    ] {
        if let (Some(x), Some(y)) = (x, y) {
            worst = worst.max((x - y).abs());
        }
    }
    Some(worst)
}

fn assert_round_trip(robot: &Robot) {
    let text = to_toml(robot);
    let back = parse_str(&text, "round-trip.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    let diff = difference(robot, &back);
    assert!(
        diff.is_some_and(|d| d <= 1e-12),
        "{} differs by {diff:?}:\n{text}",
        robot.name
    );
    // A few SI values have no decimal mm or degree value x with mm(x) or deg(x) equal
    // to them (1e-3 and π/180 are not powers of two), so the first trip can move them
    // by an ulp; from then on the file is a fixed point, bit for bit.
    let again = parse_str(&to_toml(&back), "round-trip.toml").unwrap();
    assert_eq!(again, back, "{} is not a fixed point", robot.name);
    assert_eq!(to_toml(&again), to_toml(&back));
}

#[test]
fn presets_round_trip_through_to_toml() {
    for name in PRESET_NAMES {
        let robot = preset(name).expect("listed presets exist");
        assert_round_trip(&robot);
        // The presets are built from mm values, so they come back bit for bit.
        assert_eq!(
            parse_str(&to_toml(&robot), "preset.toml").unwrap(),
            robot,
            "{name}"
        );
    }
}

#[test]
fn robots_with_every_limit_round_trip_through_to_toml() {
    let robot = good("paper_limits.toml");
    assert!(robot.limits.cone_pa.is_some() && robot.limits.cone_pi.is_some());
    assert!(robot.limits.rod_diameter.is_some() && robot.limits.theta.iter().all(Option::is_some));
    assert_round_trip(&robot);
    for name in ["crossed.toml", "explicit_paper.toml"] {
        assert_round_trip(&good(name));
    }
    // A robot with odd values everywhere.
    let mut odd = preset("stewartjs").unwrap();
    odd.name = "odd \"name\" \\ with escapes".into();
    odd.limits.cone_pa = Some(deg(33.3));
    odd.limits.cone_pi = Some(0.7);
    odd.limits.rod_diameter = Some(mm(4.2));
    odd.limits.theta[2] = None;
    odd.limits.theta[4] = Some((-1.0, 0.123456789));
    odd.actuator_stiffness[1] = 1.0e-3 / 3.0;
    odd.chains[3].ps.z = 1e-7;
    assert_round_trip(&odd);
}

#[test]
fn source_tables_load_back_to_the_same_robot_bit_for_bit() {
    let files = [
        "paper.toml",
        "paper_limits.toml",
        "crossed.toml",
        "explicit_paper.toml",
    ];
    let specs = PRESET_NAMES.iter().map(|n| n.to_string()).chain(
        files
            .iter()
            .map(|f| data("good").join(f).display().to_string()),
    );
    for spec in specs {
        let (table, origin) = source_table(&spec).unwrap();
        let back = from_table(&table, &origin).unwrap();
        // Debug writes every f64 in its shortest round-trip form: equal text, equal bits.
        assert_eq!(
            format!("{back:?}"),
            format!("{:?}", load(&spec).unwrap()),
            "{spec}"
        );
    }
    // The paper preset comes in its own, parametric form.
    let (table, _) = source_table("paper").unwrap();
    assert!(table.contains_key("hexa") && !table.contains_key("chain"));
    let text = parametric_toml("paper", WorkingMode::ElbowOut, &paper_geometry());
    assert!(text.contains("rp_mm = 28.86751345948129\n"), "{text}");
    assert!(matches!(
        source_table("no-such-robot"),
        Err(RobotError::NotFound { .. })
    ));
}

#[test]
fn table_keys_name_every_table_of_a_robot_file() {
    for table in ["", "hexa", "chain", "limits", "stiffness", "mass"] {
        assert!(!table_keys(table).unwrap().is_empty(), "{table}");
    }
    assert!(table_keys("hexa").unwrap().contains(&"h_mm"));
    assert!(table_keys("mass").unwrap().contains(&"c_ml_mm"));
    assert_eq!(table_keys("masses"), None);
}

#[test]
fn parametric_paper_file_is_exactly_the_paper_preset() {
    assert_eq!(good("paper.toml"), preset("paper").unwrap());
}

#[test]
fn explicit_paper_file_matches_the_paper_geometry() {
    let robot = good("explicit_paper.toml");
    let paper = preset("paper").unwrap();
    for (j, (a, b)) in robot.chains.iter().zip(&paper.chains).enumerate() {
        for (x, y) in [(a.ps, b.ps), (a.bp, b.bp)] {
            assert!((x - y).amax() < 1e-14, "chain {}", j + 1);
        }
        for (x, y) in [(a.e, b.e), (a.r, b.r), (a.er, b.er)] {
            assert!((x - y).amax() < 1e-11, "chain {}", j + 1);
        }
        assert!((a.e.norm() - 1.0).abs() < 1e-15 && a.e.dot(&a.r).abs() < 1e-15);
    }
    // Chain 1 overrides the range and the stiffness; chain 4 gives its axes.
    assert_eq!(robot.limits.theta[0], Some((deg(-45.0), deg(90.0))));
    assert_eq!(robot.limits.theta[1], Some((deg(-80.0), deg(120.0))));
    assert_eq!(
        robot.actuator_stiffness,
        [12000.0, 8000.0, 8000.0, 8000.0, 8000.0, 8000.0]
    );
    assert_eq!(robot.name, "paper, explicit");
}

#[test]
fn limits_and_stiffness_of_a_parametric_file() {
    let robot = good("paper_limits.toml");
    assert_eq!(robot.chains, paper_geometry().chains());
    assert_eq!(robot.limits.theta, [Some((deg(-60.0), deg(100.0))); CHAINS]);
    assert_eq!(robot.limits.cone_pa, Some(deg(40.0)));
    assert_eq!(robot.limits.rod_diameter, Some(mm(12.0)));
    assert_eq!(
        robot.actuator_stiffness,
        [1.0e4, 1.1e4, 1.2e4, 1.3e4, 1.4e4, 1.5e4]
    );
    // The mounting axes are centred at the default home: every rod is on its axes there.
    let home = home_pose(&robot, robot.mode).expect("paper has a home pose");
    let solution = solve_chains(&robot, &home, robot.mode).unwrap();
    for j in 0..CHAINS {
        let rod = solution.h[j].normalize();
        let chain = &robot.chains[j];
        let a = solution.l[j] / chain.l;
        let c = robot.limits.pa_axis[j];
        let pa_world = a * c.x + chain.e * c.y + chain.e.cross(&a) * c.z;
        assert!((pa_world - rod).norm() < 1e-12);
        assert!((solution.rotation * robot.limits.pi_axis[j] + rod).norm() < 1e-12);
    }
    assert_ne!(robot.limits.pa_axis, Limits::none().pa_axis);
}

#[test]
fn default_home_is_the_best_conditioned_height_on_the_axis() {
    use hexamap::metrics::{MetricSettings, evaluate};
    for robot in [preset("paper").unwrap(), preset("stewartjs").unwrap()] {
        let home = home_pose(&robot, robot.mode).unwrap();
        assert_eq!((home.position.x, home.position.y), (0.0, 0.0));
        let settings = MetricSettings::for_robot(&robot);
        let cond = |z: f64| {
            let pose = Pose::new(Vec3::new(0.0, 0.0, z), Vec3::zeros());
            evaluate(&robot, &pose, robot.mode, &settings).map_or(f64::INFINITY, |m| m.cond)
        };
        let z = home.position.z;
        let step = mm(2.0);
        assert!(cond(z).is_finite());
        assert!(
            cond(z) <= cond(z - step) && cond(z) <= cond(z + step),
            "{}: home z = {z}",
            robot.name
        );
    }
    // stewartjs: the platform stands above the base, at its published home height.
    let stewart = preset("stewartjs").unwrap();
    assert!(home_pose(&stewart, stewart.mode).unwrap().position.z > 0.0);
    assert!((stewartjs_home_height() - mm(126.845)).abs() < mm(0.001));
}

#[test]
fn crossed_pairing_gives_consistent_rods() {
    // The `paper` dimensions in crossed pairing, and the crossed file.
    let crossed = ParametricHexa {
        pairing: Pairing::Crossed,
        ..paper_geometry()
    };
    let robot = Robot {
        name: "crossed paper".into(),
        chains: crossed.chains(),
        mode: WorkingMode::ElbowOut,
        limits: Limits::none(),
        actuator_stiffness: [1.0; CHAINS],
        mass: None,
    };
    for robot in [robot, good("crossed.toml")] {
        let home = home_pose(&robot, robot.mode).expect("a reachable home on the central axis");
        let solution = solve_chains(&robot, &home, robot.mode).expect("all six chains reach");
        // Three-fold symmetry with mirrored pairs: one rod geometry for all six chains.
        let d0 = solution.pi[0] - robot.chains[0].ps;
        for j in 0..CHAINS {
            let d = solution.pi[j] - robot.chains[j].ps;
            assert!(
                (d.norm() - d0.norm()).abs() < 1e-12,
                "{}: chain {}",
                robot.name,
                j + 1
            );
            assert!((d.z - d0.z).abs() < 1e-12);
            assert!(
                (solution.theta[j] - solution.theta[0]).abs() < 1e-9,
                "{}: chain {}",
                robot.name,
                j + 1
            );
            // Each rod goes to the neighbouring platform pair, 60° round from its own
            // base pair, on the side facing its base joint: no rod crosses the platform.
            let base_angle = robot.chains[j].ps.y.atan2(robot.chains[j].ps.x);
            let platform_angle = robot.chains[j].bp.y.atan2(robot.chains[j].bp.x);
            let gap = to_deg((platform_angle - base_angle).sin().asin()).abs();
            assert!(gap < 60.0, "{}: chain {} spans {gap}°", robot.name, j + 1);
        }
    }
    let file = good("crossed.toml");
    assert!(
        solve_chains(
            &file,
            &Pose::from_mm_deg([0.0, 0.0, -350.0, 0.0, 0.0, 0.0]),
            file.mode
        )
        .is_ok()
    );
}

#[test]
fn stewartjs_home_pose_is_reachable_in_its_mode() {
    let robot = preset("stewartjs").unwrap();
    assert_eq!(robot.mode, WorkingMode::ElbowIn);
    let home = Pose::new(Vec3::new(0.0, 0.0, stewartjs_home_height()), Vec3::zeros());
    let solution =
        hexamap::kinematics::inverse_kinematics(&robot, &home, robot.mode).expect("home reachable");
    for theta in solution.theta {
        assert!(
            to_deg(theta).abs() < 10.0,
            "horns near horizontal: {}",
            to_deg(theta)
        );
    }
}

#[test]
fn every_bad_file_gives_its_expected_error() {
    let files = bad_files(&data("bad"), |name| name.ends_with(".toml"));
    assert!(files.len() >= 15, "only {} bad files", files.len());
    let mut failures = Vec::new();
    for (path, expected) in &files {
        let expected = expected.as_str();
        assert!(
            !expected.is_empty(),
            "{}: its .expected is empty",
            path.display()
        );
        match load_path(path) {
            Ok(_) => failures.push(format!(
                "{}: loaded, expected an error with `{expected}`",
                path.display()
            )),
            Err(e) => {
                let message = e.to_string();
                let spec = path.to_str().unwrap();
                if !message.contains(expected) || !message.contains(spec) {
                    failures.push(format!(
                        "{}:\n  got      {message}\n  expected {expected}",
                        path.display()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn bad_files_cover_the_required_cases() {
    for name in [
        "typo_key",
        "missing_field",
        "wrong_type",
        "zero_length",
        "negative_length",
        "non_unit_axis",
        "zero_axis",
        "not_perpendicular",
        "unknown_pairing",
        "unknown_mode",
        "both_forms",
        "five_chains",
        "theta_min_ge_max",
        "invalid_toml",
        "unreachable_home",
        "mass_table",
        "mass_negative",
        "mass_inertia_unphysical",
        "mass_inertia_length",
        "mass_payload_incomplete",
        "mass_typo",
        "mass_per_chain_length",
        "mass_zero_gear",
        "coincident_chains",
        "coincident_within_rounding",
        "rod_too_long",
        "arm_too_short",
        "rod_diameter_absurd",
        "joint_far_away",
    ] {
        assert!(
            data("bad").join(format!("{name}.toml")).is_file(),
            "{name}.toml"
        );
        assert!(
            data("bad").join(format!("{name}.expected")).is_file(),
            "{name}.expected"
        );
    }
}

#[test]
fn unknown_fields_are_reported_with_a_suggestion_and_the_field_path() {
    let error = load_path(&data("bad").join("typo_key.toml")).unwrap_err();
    assert_eq!(error.field(), Some("hexa.l_m"));
    assert!(error.to_string().contains("did you mean `l_mm`?"));
}

#[test]
fn unknown_preset_lists_the_presets() {
    let message = load("no-such-preset").unwrap_err().to_string();
    assert!(message.contains("no-such-preset"), "{message}");
    assert!(message.contains("no robot file"), "{message}");
    for name in PRESET_NAMES {
        assert!(message.contains(&format!("`{name}`")), "{message}");
    }
}

#[test]
fn a_missing_file_is_not_found() {
    let message = load("tests/data/good/does-not-exist.toml")
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("tests/data/good/does-not-exist.toml") && message.contains("paper"),
        "{message}"
    );
}

#[test]
fn a_non_utf8_file_is_unreadable_not_a_panic() {
    let path = fresh_dir("robot-files", "non-utf8").join("robot.toml");
    std::fs::write(&path, [0xff, 0xfe, b'a']).unwrap();
    let result = load_path(&path);
    let _ = std::fs::remove_file(&path);
    assert!(
        matches!(result, Err(RobotError::Unreadable { .. })),
        "{result:?}"
    );
}

#[test]
fn default_name_is_the_file_stem() {
    let text = std::fs::read_to_string(data("good").join("crossed.toml")).unwrap();
    assert_eq!(
        parse_str(&text, "some/dir/my-robot.toml").unwrap().name,
        "my-robot"
    );
}

#[test]
fn describe_shows_every_chain_and_the_limits() {
    for name in PRESET_NAMES {
        let text = describe(&preset(name).unwrap());
        assert!(text.contains(&format!("Robot `{name}`")), "{text}");
        for heading in [
            "Ps (world)",
            "bp (platform)",
            "e×r",
            "pa_axis",
            "pi_axis",
            "k (N·m/rad)",
            "cone at Pa",
            "Arm length",
        ] {
            assert!(text.contains(heading), "{heading} missing:\n{text}");
        }
        assert!(
            text.lines()
                .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
                .count()
                >= 3 * CHAINS
        );
    }
    let text = describe(&preset("stewartjs").unwrap());
    assert!(
        text.contains("elbow-in") && text.contains("-90.0000") && text.contains("50.000"),
        "{text}"
    );
}
