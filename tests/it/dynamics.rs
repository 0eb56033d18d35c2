//! Inverse dynamics: Newton-Euler against virtual work, the power balance along a
//! trajectory, every body's equations with the reported forces, the static case, and the
//! kinematics against finite differences.

use crate::common::{Rng, fresh_dir, hexamap, max_abs, random_geometry, reachable_poses};
use hexamap::dynamics::{Dynamics, DynamicsError, Twist, energy, newton_euler, virtual_work};
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::robot::mass::{ArmMass, MassModel, RigidMass, RodMass};
use hexamap::robot::presets::preset;
use hexamap::robot::{CHAINS, Robot, Vec3};
use nalgebra::{Matrix3, Rotation3, Vector6};

/// A physical inertia tensor: random principal moments obeying the triangle inequality,
/// turned by a random rotation.
fn random_tensor(rng: &mut Rng, scale: f64) -> Matrix3<f64> {
    let (a, b) = (rng.uniform(0.2, 1.0), rng.uniform(0.2, 1.0));
    let c = rng.uniform((a - b).abs(), a + b);
    let turn = Rotation3::new(rng.unit_vector() * rng.uniform(0.0, 3.0));
    turn.matrix() * Matrix3::from_diagonal(&Vec3::new(a, b, c)) * turn.matrix().transpose() * scale
}

/// A mass model with every value random and per chain, a payload, a tilted gravity and
/// an external wrench.
fn random_mass(robot: &Robot, seed: u64) -> MassModel {
    let mut rng = Rng::new(seed ^ 0xA5A5);
    let arms = std::array::from_fn(|j| ArmMass {
        mass: rng.uniform(0.2, 1.5),
        c_ml: robot.chains[j].l * rng.uniform(-0.2, 1.1),
        inertia: rng.uniform(1e-4, 1e-2),
        rotor_inertia: rng.uniform(0.0, 1e-4),
        gear_ratio: rng.uniform(1.0, 30.0),
    });
    let rods = std::array::from_fn(|j| RodMass {
        mass: rng.uniform(0.05, 0.5),
        c_mh: robot.chains[j].h * rng.uniform(0.1, 0.9),
        inertia: rng.uniform(1e-4, 1e-2),
    });
    let body = |rng: &mut Rng, m: f64| RigidMass {
        mass: m,
        com: Vec3::new(
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.15),
        ),
        inertia: random_tensor(rng, 1e-3),
    };
    let platform = body(&mut rng, 0.8);
    let payload = body(&mut rng, 1.3);
    let gravity = Vec3::new(0.0, 0.0, -9.81) + rng.unit_vector() * 2.0;
    let external_wrench = Vector6::from_fn(|i, _| rng.uniform(-20.0, 20.0) * [1.0, 0.1][i / 3]);
    MassModel {
        arms,
        rods,
        platform,
        payload: Some(payload),
        gravity,
        external_wrench,
        assumption: None,
    }
}

fn random_twist(rng: &mut Rng, linear: f64, angular: f64) -> Twist {
    let v = rng.unit_vector() * rng.uniform(0.0, linear);
    let w = rng.unit_vector() * rng.uniform(0.0, angular);
    Twist::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

#[test]
fn newton_euler_and_virtual_work_agree_on_random_states() {
    let mut worst: f64 = 0.0;
    let mut states = 0;
    for seed in 0..40u64 {
        let robot = random_geometry(seed);
        let mass = random_mass(&robot, seed);
        let mut rng = Rng::new(seed + 1000);
        for pose in reachable_poses(&robot, robot.mode, 25, seed + 7) {
            let twist = random_twist(&mut rng, 2.0, 5.0);
            let rate = random_twist(&mut rng, 30.0, 80.0);
            let ne = match newton_euler(&robot, &mass, &pose, robot.mode, &twist, &rate) {
                Ok(ne) => ne.tau(),
                Err(e) => panic!("seed {seed}: {e}"),
            };
            let vw = virtual_work(&robot, &mass, &pose, robot.mode, &twist, &rate).unwrap();
            let diff: Vec<f64> = (0..CHAINS).map(|j| ne[j] - vw[j]).collect();
            let relative = max_abs(&diff) / max_abs(&vw);
            assert!(
                relative <= 1e-9,
                "seed {seed}, pose {:?}: NE {ne:?} vs VW {vw:?} ({relative:e})",
                pose.to_mm_deg()
            );
            worst = worst.max(relative);
            states += 1;
        }
    }
    eprintln!("NE vs VW over {states} random states: worst relative difference {worst:e}");
}

/// A smooth 6-DOF trajectory with exact twist and twist rate: a translation along
/// sinusoids and two rotations about fixed axes, R(t) = exp(u1 φ1) exp(u2 φ2) R0.
struct Trajectory {
    p0: Vec3,
    amp: Vec3,
    freq: Vec3,
    phase: Vec3,
    u1: Vec3,
    u2: Vec3,
    c: [f64; 2],
    k: [f64; 2],
    r0: Matrix3<f64>,
}

impl Trajectory {
    fn new(centre: &Pose, seed: u64, speed: f64) -> Self {
        let mut rng = Rng::new(seed);
        let mut v3 = |lo: f64, hi: f64| {
            Vec3::new(
                rng.uniform(lo, hi),
                rng.uniform(lo, hi),
                rng.uniform(lo, hi),
            )
        };
        let amp = v3(0.01, 0.03);
        let freq = v3(1.0, 3.0) * speed;
        let phase = v3(0.0, 6.0);
        let mut rng = Rng::new(seed + 1);
        Trajectory {
            p0: centre.position,
            amp,
            freq,
            phase,
            u1: rng.unit_vector(),
            u2: rng.unit_vector(),
            c: [rng.uniform(0.03, 0.1), rng.uniform(0.03, 0.1)],
            k: [rng.uniform(1.0, 3.0) * speed, rng.uniform(1.0, 3.0) * speed],
            r0: centre.rotation(),
        }
    }

    fn at(&self, t: f64) -> (Pose, Twist, Twist) {
        let mut p = self.p0;
        let (mut v, mut a) = (Vec3::zeros(), Vec3::zeros());
        for i in 0..3 {
            let arg = self.freq[i] * t + self.phase[i];
            p[i] += self.amp[i] * arg.sin();
            v[i] = self.amp[i] * self.freq[i] * arg.cos();
            a[i] = -self.amp[i] * self.freq[i] * self.freq[i] * arg.sin();
        }
        let phi = |i: usize| {
            let (c, k) = (self.c[i], self.k[i]);
            let arg = k * t + i as f64;
            (c * arg.sin(), c * k * arg.cos(), -c * k * k * arg.sin())
        };
        let (f1, f1d, f1dd) = phi(0);
        let (f2, f2d, f2dd) = phi(1);
        let r1 = Rotation3::new(self.u1 * f1);
        let r2 = Rotation3::new(self.u2 * f2);
        let rotation = r1.matrix() * r2.matrix() * self.r0;
        let u2w = r1 * self.u2;
        let w1 = self.u1 * f1d;
        let w = w1 + u2w * f2d;
        let alpha = self.u1 * f1dd + u2w * f2dd + w1.cross(&(u2w * f2d));
        let pose = Pose::from_rotation(p, &rotation);
        (
            pose,
            Twist::new(v.x, v.y, v.z, w.x, w.y, w.z),
            Twist::new(a.x, a.y, a.z, alpha.x, alpha.y, alpha.z),
        )
    }
}

/// Smallest transmission index |e·(l̂ × ĥ)| along `trajectory` over [0, 2.5] s, or
/// `None` when it leaves the workspace.
fn worst_transmission(robot: &Robot, trajectory: &Trajectory) -> Option<f64> {
    let mut worst = f64::INFINITY;
    for step in 0..=250 {
        let ik = solve_chains(robot, &trajectory.at(step as f64 * 0.01).0, robot.mode).ok()?;
        for j in 0..CHAINS {
            let ti = robot.chains[j]
                .e
                .dot(&ik.l[j].normalize().cross(&ik.h[j].normalize()));
            worst = worst.min(ti.abs());
        }
    }
    Some(worst)
}

/// Robots, mass models and trajectories for the trajectory tests: `paper` with its
/// assumed masses, and random geometries with random mass models (payload, tilted
/// gravity, external wrench), each trajectory kept away from serial singularities.
fn cases() -> Vec<(Robot, MassModel, Trajectory)> {
    let paper = preset("paper").unwrap();
    let mut out = vec![(
        paper.clone(),
        paper.mass.clone().unwrap(),
        Trajectory::new(
            &Pose::from_mm_deg([20.0, -10.0, -450.0, 2.0, -3.0, 5.0]),
            3,
            2.0,
        ),
    )];
    for seed in 0..6u64 {
        let robot = random_geometry(seed + 50);
        let mass = random_mass(&robot, seed + 50);
        let trajectory = reachable_poses(&robot, robot.mode, 20, seed)
            .iter()
            .enumerate()
            .map(|(k, centre)| Trajectory::new(centre, seed * 100 + k as u64, 2.0))
            .find(|t| worst_transmission(&robot, t).is_some_and(|ti| ti > 0.3))
            .expect("a well-conditioned trajectory");
        out.push((robot, mass, trajectory));
    }
    out
}

#[test]
fn power_balance_holds_along_trajectories() {
    let mut worst: f64 = 0.0;
    for (case, (robot, mass, trajectory)) in cases().into_iter().enumerate() {
        let total = |t: f64| {
            let (pose, twist, _) = trajectory.at(t);
            let (k, p) = energy(&robot, &mass, &pose, robot.mode, &twist).unwrap();
            k + p
        };
        let dt = 1e-4;
        for step in 0..40 {
            let t = step as f64 * 0.05;
            let (pose, twist, rate) = trajectory.at(t);
            let d = newton_euler(&robot, &mass, &pose, robot.mode, &twist, &rate).unwrap();
            let actuators: Vec<f64> = d.chains.iter().map(|c| c.tau * c.theta_dot).collect();
            let power = actuators.iter().sum::<f64>() + mass.external_wrench.dot(&twist);
            // Five-point central difference.
            let de_dt = (total(t - 2.0 * dt) - 8.0 * total(t - dt) + 8.0 * total(t + dt)
                - total(t + 2.0 * dt))
                / (12.0 * dt);
            let scale = power.abs().max(max_abs(&actuators));
            let relative = (power - de_dt).abs() / scale;
            assert!(
                relative <= 1e-6,
                "case {case}, t = {t}: power {power} W vs dE/dt {de_dt} W ({relative:e})"
            );
            worst = worst.max(relative);
        }
    }
    eprintln!("power balance: worst relative residual {worst:e}");
}

/// Residuals of every body's Newton and Euler equations with the reported forces.
fn body_residuals(
    robot: &Robot,
    mass: &MassModel,
    pose: &Pose,
    (twist, rate): (&Twist, &Twist),
    d: &Dynamics,
) -> f64 {
    let ik = solve_chains(robot, pose, robot.mode).unwrap();
    let g = mass.gravity;
    let w = Vec3::new(twist[3], twist[4], twist[5]);
    let mut worst: f64 = 0.0;
    let mut check = |v: Vec3| worst = worst.max(v.amax());
    let (mut sum_f, mut sum_m) = (Vec3::zeros(), Vec3::zeros());
    for j in 0..CHAINS {
        let (c, chain) = (&d.chains[j], &robot.chains[j]);
        let (arm, rod) = (&mass.arms[j], &mass.rods[j]);
        // Rod: f_c at Pa, −f_b at Pi, gravity at G.
        let hn = ik.h[j].normalize();
        let g_rod = ik.pa[j] + hn * rod.c_mh;
        check(c.f_c - c.f_b + g * rod.mass - c.a_g_rod * rod.mass);
        let i_rod = (Matrix3::identity() - hn * hn.transpose()) * rod.inertia;
        check(
            (ik.pa[j] - g_rod).cross(&c.f_c) + (ik.pi[j] - g_rod).cross(&(-c.f_b))
                - i_rod * c.alpha_rod
                - c.omega_rod.cross(&(i_rod * c.omega_rod)),
        );
        // The rod does not spin and keeps its length.
        assert!(c.omega_rod.dot(&hn).abs() < 1e-9 && c.alpha_rod.dot(&hn).abs() < 1e-9);
        // Arm: f_a and m_a + τ_arm e at Ps, −f_c at Pa, gravity at G.
        let g_arm = chain.ps + ik.l[j].normalize() * arm.c_ml;
        check(c.f_a - c.f_c + g * arm.mass - c.a_g_arm * arm.mass);
        let tau_arm = c.tau - arm.gear_ratio.powi(2) * arm.rotor_inertia * c.theta_ddot;
        check(
            (chain.ps - g_arm).cross(&c.f_a)
                + (ik.pa[j] - g_arm).cross(&(-c.f_c))
                + c.m_a
                + chain.e * tau_arm
                - chain.e * (arm.inertia * c.theta_ddot),
        );
        assert!(c.m_a.dot(&chain.e).abs() < 1e-9, "m_a has a part along e");
        sum_f += c.f_b;
        sum_m += ik.b[j].cross(&c.f_b);
    }
    // Platform and payload, about Pc.
    let rot = ik.rotation;
    let (mut inertial_f, mut inertial_m) = (Vec3::zeros(), Vec3::zeros());
    let a_pc = Vec3::new(rate[0], rate[1], rate[2]);
    let rate_alpha = Vec3::new(rate[3], rate[4], rate[5]);
    for body in std::iter::once(&mass.platform).chain(mass.payload.iter()) {
        let r = rot * body.com;
        let a_g = a_pc + rate_alpha.cross(&r) + w.cross(&w.cross(&r));
        let inertia = rot * body.inertia * rot.transpose();
        inertial_f += (a_g - g) * body.mass;
        inertial_m +=
            inertia * rate_alpha + w.cross(&(inertia * w)) + r.cross(&((a_g - g) * body.mass));
    }
    let f_ext = mass.external_wrench.fixed_rows::<3>(0).into_owned();
    let m_ext = mass.external_wrench.fixed_rows::<3>(3).into_owned();
    check(sum_f + f_ext - inertial_f);
    check(sum_m + m_ext - inertial_m);
    worst
}

#[test]
fn every_body_closes_with_the_reported_forces() {
    let mut worst: f64 = 0.0;
    for seed in 0..20u64 {
        let robot = random_geometry(seed + 200);
        let mass = random_mass(&robot, seed + 200);
        let mut rng = Rng::new(seed);
        for pose in reachable_poses(&robot, robot.mode, 10, seed) {
            let twist = random_twist(&mut rng, 2.0, 5.0);
            let rate = random_twist(&mut rng, 30.0, 80.0);
            let d = newton_euler(&robot, &mass, &pose, robot.mode, &twist, &rate).unwrap();
            let residual = body_residuals(&robot, &mass, &pose, (&twist, &rate), &d);
            assert!(residual <= 1e-9, "seed {seed}: residual {residual:e}");
            worst = worst.max(residual);
        }
    }
    eprintln!("body equations: worst residual {worst:e} (N, N·m)");
}

/// The potential energy's gradient along the six twist directions at `pose` (five-point
/// differences): a translation of Pc along the world axes, a rotation about world axes
/// through Pc.
fn potential_gradient(robot: &Robot, mass: &MassModel, pose: &Pose) -> Vector6<f64> {
    let potential = |p: &Pose| {
        energy(robot, mass, p, robot.mode, &Twist::zeros())
            .unwrap()
            .1
    };
    let displaced = |i: usize, s: f64| {
        let mut axis = Vec3::zeros();
        axis[i % 3] = s;
        if i < 3 {
            Pose::from_rotation(pose.position + axis, &pose.rotation())
        } else {
            Pose::from_rotation(
                pose.position,
                &(Rotation3::new(axis).matrix() * pose.rotation()),
            )
        }
    };
    let h = 1e-4;
    Vector6::from_fn(|i, _| {
        (potential(&displaced(i, -2.0 * h)) - 8.0 * potential(&displaced(i, -h))
            + 8.0 * potential(&displaced(i, h))
            - potential(&displaced(i, 2.0 * h)))
            / (12.0 * h)
    })
}

#[test]
fn paper_at_rest_holds_six_equal_torques_equal_to_virtual_work_and_the_energy_gradient() {
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    let pose = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let zero = Twist::zeros();
    let ne = newton_euler(&robot, &mass, &pose, robot.mode, &zero, &zero)
        .unwrap()
        .tau();
    let vw = virtual_work(&robot, &mass, &pose, robot.mode, &zero, &zero).unwrap();
    // Jᵀτ = ∇V, τ = J⁻ᵀ∇V, with ∇V from the energy alone.
    let ik = solve_chains(&robot, &pose, robot.mode).unwrap();
    let j = hexamap::kinematics::jacobian::jacobians(&robot, &ik).j();
    let grad = potential_gradient(&robot, &mass, &pose);
    let from_energy = j.transpose().lu().solve(&grad).unwrap();
    let scale = max_abs(&vw);
    assert!(scale > 1.0, "gravity needs a torque: {vw:?}");
    for k in 0..CHAINS {
        assert!(
            (ne[k] - ne[0]).abs() <= 1e-12 * scale,
            "unequal torques {ne:?}"
        );
        assert!(
            (ne[k] - vw[k]).abs() <= 1e-12 * scale,
            "NE {ne:?} vs VW {vw:?}"
        );
        assert!(
            (vw[k] - from_energy[k]).abs() <= 1e-8 * scale,
            "VW {vw:?} vs energy gradient {from_energy:?}"
        );
    }
    eprintln!(
        "paper at rest, Pc = (0, 0, -450 mm): tau = {} N·m on every chain",
        ne[0]
    );
}

#[test]
fn rates_and_accelerations_match_finite_differences_of_the_kinematics() {
    for (case, (robot, mass, trajectory)) in cases().into_iter().enumerate() {
        let ik_at = |t: f64| solve_chains(&robot, &trajectory.at(t).0, robot.mode).unwrap();
        let dt = 1e-4;
        for step in 0..10 {
            let t = 0.1 * step as f64;
            let (pose, twist, rate) = trajectory.at(t);
            let d = newton_euler(&robot, &mass, &pose, robot.mode, &twist, &rate).unwrap();
            let (m2, m1, p1, p2) = (
                ik_at(t - 2.0 * dt),
                ik_at(t - dt),
                ik_at(t + dt),
                ik_at(t + 2.0 * dt),
            );
            let now = ik_at(t);
            let first = |f: &dyn Fn(&hexamap::kinematics::IkSolution) -> f64| {
                (f(&m2) - 8.0 * f(&m1) + 8.0 * f(&p1) - f(&p2)) / (12.0 * dt)
            };
            let second = |f: &dyn Fn(&hexamap::kinematics::IkSolution) -> f64| {
                (-f(&m2) + 16.0 * f(&m1) - 30.0 * f(&now) + 16.0 * f(&p1) - f(&p2))
                    / (12.0 * dt * dt)
            };
            for j in 0..CHAINS {
                let c = &d.chains[j];
                let td = first(&|s| s.theta[j]);
                let tdd = second(&|s| s.theta[j]);
                assert!(
                    (c.theta_dot - td).abs() <= 1e-7 * (1.0 + td.abs()),
                    "case {case} chain {}: θ̇ {} vs {td}",
                    j + 1,
                    c.theta_dot
                );
                assert!(
                    (c.theta_ddot - tdd).abs() <= 1e-4 * (1.0 + tdd.abs()),
                    "case {case} chain {}: θ̈ {} vs {tdd}",
                    j + 1,
                    c.theta_ddot
                );
                for k in 0..3 {
                    let v_pa = first(&|s| s.pa[j][k]);
                    let a_pa = second(&|s| s.pa[j][k]);
                    let v_pi = first(&|s| s.pi[j][k]);
                    let h_dot = first(&|s| s.h[j][k]);
                    assert!((c.v_pa[k] - v_pa).abs() < 1e-8, "v_pa");
                    assert!(
                        (c.a_pa[k] - a_pa).abs() < 1e-4,
                        "a_pa {} vs {a_pa}",
                        c.a_pa[k]
                    );
                    assert!((c.v_pi[k] - v_pi).abs() < 1e-8, "v_pi");
                    // ḣ = ω_rod × h.
                    assert!(
                        (c.omega_rod.cross(&now.h[j])[k] - h_dot).abs() < 1e-8,
                        "ω_rod"
                    );
                }
            }
        }
    }
}

#[test]
fn unreachable_and_singular_states_are_errors_not_numbers() {
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    let far = Pose::from_mm_deg([0.0, 0.0, -2000.0, 0.0, 0.0, 0.0]);
    let zero = Twist::zeros();
    let ne = newton_euler(&robot, &mass, &far, robot.mode, &zero, &zero);
    assert!(matches!(ne, Err(DynamicsError::Unreachable(_))), "{ne:?}");
    let vw = virtual_work(&robot, &mass, &far, robot.mode, &zero, &zero);
    assert!(matches!(vw, Err(DynamicsError::Unreachable(_))), "{vw:?}");
}

#[test]
fn dynamics_command_prints_torques_and_its_check_agrees() {
    let out = hexamap()
        .args([
            "dynamics",
            "--robot",
            "paper",
            "--pose",
            "20,-10,-440,3,-2,5",
            "--twist",
            "500,-300,200,30,-20,40",
            "--accel",
            "8000,5000,-3000,500,300,-400",
            "--json",
            "--check",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "ok");
    let tau: Vec<f64> = serde_json::from_value(json["tau_nm"].clone()).unwrap();
    let check: Vec<f64> = serde_json::from_value(json["check"]["tau_nm"].clone()).unwrap();
    assert!(
        json["mass_assumption"]
            .as_str()
            .unwrap()
            .contains("assumed")
    );
    // The same state through the library, from SI inputs.
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    let pose = Pose::from_mm_deg([20.0, -10.0, -440.0, 3.0, -2.0, 5.0]);
    let r = |d: f64| d.to_radians();
    let twist = Twist::new(0.5, -0.3, 0.2, r(30.0), r(-20.0), r(40.0));
    let rate = Twist::new(8.0, 5.0, -3.0, r(500.0), r(300.0), r(-400.0));
    let want = newton_euler(&robot, &mass, &pose, robot.mode, &twist, &rate)
        .unwrap()
        .tau();
    for j in 0..CHAINS {
        assert!(
            (tau[j] - want[j]).abs() <= 1e-12 * max_abs(&want),
            "{tau:?} vs {want:?}"
        );
        assert!((check[j] - tau[j]).abs() <= 1e-9 * max_abs(&want));
    }
    assert!(json["check"]["max_relative_difference"].as_f64().unwrap() < 1e-9);
    assert_eq!(json["chains"].as_array().unwrap().len(), CHAINS);

    let text = hexamap()
        .args(["dynamics", "--pose", "0,0,-450,0,0,0", "--check"])
        .output()
        .unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    for heading in [
        "ASSUMPTION",
        "tau (N·m)",
        "f_b rod->platform",
        "m_a ground->arm",
        "virtual work",
    ] {
        assert!(text.contains(heading), "{heading} missing:\n{text}");
    }
}

#[test]
fn dynamics_command_reports_an_unreachable_state_and_a_robot_without_masses() {
    let out = hexamap()
        .args(["dynamics", "--pose", "0,0,-2000,0,0,0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("status: no_ik_chain"));
    let out = hexamap()
        .args([
            "dynamics",
            "--robot",
            "stewartjs",
            "--pose",
            "0,0,127,0,0,0",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("no mass model") && message.contains("[mass]"),
        "{message}"
    );
}

#[test]
fn point_to_point_motion_has_exact_rates_and_rests_at_both_ends() {
    use hexamap::dynamics::trajectory::{PointToPoint, Trajectory};
    let start = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let end = Pose::from_mm_deg([100.0, 50.0, -400.0, 5.0, -3.0, 10.0]);
    let motion = PointToPoint::new(start, end, 0.4).unwrap();
    assert!(PointToPoint::new(start, end, 0.0).is_none());
    let (p0, v0, a0) = motion.at(0.0);
    let (p1, v1, a1) = motion.at(0.4);
    assert!((p0.position - start.position).norm() < 1e-15);
    assert!((p1.position - end.position).norm() < 1e-15);
    assert!((p1.rotation() - end.rotation()).norm() < 1e-14);
    for x in [v0, a0, v1, a1] {
        assert!(x.norm() < 1e-12, "{x:?}");
    }
    let h = 1e-5;
    for k in 1..10 {
        let t = 0.04 * k as f64;
        let (_, twist, rate) = motion.at(t);
        let (pm, tm, _) = motion.at(t - h);
        let (pp, tp, _) = motion.at(t + h);
        let v = (pp.position - pm.position) / (2.0 * h);
        // ω from the skew part of R(t+h)·R(t−h)ᵀ (sin of a tiny angle, without acos).
        let m = pp.rotation() * pm.rotation().transpose();
        let w = Vec3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        ) / (4.0 * h);
        let fd_rate = (tp - tm) / (2.0 * h);
        for i in 0..3 {
            let (dv, dw) = ((twist[i] - v[i]).abs(), (twist[i + 3] - w[i]).abs());
            assert!(dv < 1e-8 && dw < 1e-8, "t = {t}: {dv:e} {dw:e}");
        }
        assert!(
            (rate - fd_rate).norm() < 1e-6 * (1.0 + rate.norm()),
            "{rate:?} vs {fd_rate:?}"
        );
    }
    // The power balance along it, with the paper preset's masses.
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    let total = |t: f64| {
        let (pose, twist, _) = motion.at(t);
        let (k, p) = energy(&robot, &mass, &pose, robot.mode, &twist).unwrap();
        k + p
    };
    for k in 1..20 {
        let t = 0.02 * k as f64;
        let (pose, twist, rate) = motion.at(t);
        let d = newton_euler(&robot, &mass, &pose, robot.mode, &twist, &rate).unwrap();
        let power: f64 = d.chains.iter().map(|c| c.tau * c.theta_dot).sum();
        let dt = 1e-5;
        let de = (total(t - 2.0 * dt) - 8.0 * total(t - dt) + 8.0 * total(t + dt)
            - total(t + 2.0 * dt))
            / (12.0 * dt);
        assert!(
            (power - de).abs() <= 1e-6 * power.abs().max(1.0),
            "t = {t}: {power} vs {de}"
        );
    }
}

#[test]
fn dynamics_command_writes_the_time_series_of_a_point_to_point_motion() {
    let path = fresh_dir("dynamics", "series").join("series.csv");
    let out = hexamap()
        .args([
            "dynamics",
            "--pose",
            "0,0,-450,0,0,0",
            "--to",
            "100,50,-400,5,-3,10",
        ])
        .args(["--duration", "0.4", "--samples", "21", "--output"])
        .arg(&path)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let _ = std::fs::remove_file(&path);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 22);
    let header: Vec<&str> = lines[0].split(',').collect();
    // The columns of a study's dynamics.csv: the numeric ones and `status`.
    let columns = hexamap::run::dynamics::columns(false);
    assert_eq!(header.len(), columns.len() + 1);
    assert_eq!(&header[..3], ["t_s", "x_mm", "y_mm"]);
    assert!(header.contains(&"tau6_nm") && header.contains(&"m_a1_nm"));
    assert!(header.contains(&"f_c3_y_n") && header.contains(&"power_w"));
    let status = header.iter().position(|c| *c == "status").unwrap();
    assert!(
        lines[1..]
            .iter()
            .all(|l| l.split(',').nth(status) == Some("ok"))
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("motor 6: peak |tau|") && stderr.contains("RMS"),
        "{stderr}"
    );

    // A motion that leaves the workspace: its samples are reported, not skipped.
    let out = hexamap()
        .args([
            "dynamics",
            "--pose",
            "0,0,-450,0,0,0",
            "--to",
            "0,0,-1500,0,0,0",
            "--samples",
            "11",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 12);
    assert!(
        text.lines().last().unwrap().contains("no_ik_chain"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("no dynamics (no_ik_chain"));

    // The series is held in memory: its length is bounded as a study's is.
    for samples in ["1", "200001"] {
        let out = hexamap()
            .args([
                "dynamics",
                "--pose",
                "0,0,-450,0,0,0",
                "--to",
                "0,0,-400,0,0,0",
            ])
            .args(["--samples", samples])
            .output()
            .unwrap();
        assert!(!out.status.success() && out.stdout.is_empty());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("use 2 to 200000"), "{stderr}");
    }
}

/// docs/model.md#mass-model: gravity defaults to (0, 0, −9.81) m/s², in the preset and in a robot
/// file whose [mass] table leaves it out; `gravity_m_s2` still sets any other value.
#[test]
fn gravity_defaults_to_the_contract_value_and_stays_settable() {
    let paper = preset("paper").unwrap().mass.unwrap();
    assert_eq!(paper.gravity, Vec3::new(0.0, 0.0, -9.81));
    let text = std::fs::read_to_string(crate::common::repo("tests/data/good/paper.toml")).unwrap();
    let without: String = text
        .lines()
        .filter(|l| !l.starts_with("gravity_m_s2"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(without, text, "the fixture sets gravity_m_s2");
    let robot = hexamap::input::robot_file::parse_str(&without, "no-gravity.toml").unwrap();
    assert_eq!(robot.mass.unwrap().gravity, Vec3::new(0.0, 0.0, -9.81));
    let standard = text.replace(
        "gravity_m_s2 = [0, 0, -9.81]",
        "gravity_m_s2 = [0, 0, -9.80665]",
    );
    let robot = hexamap::input::robot_file::parse_str(&standard, "standard.toml").unwrap();
    assert_eq!(robot.mass.unwrap().gravity, Vec3::new(0.0, 0.0, -9.80665));
}

/// The SIMD-lane Newton-Euler (this version) gives bit for bit what the chain-by-chain
/// code gave: the values below were printed by `hexamap dynamics --robot paper --pose ...
/// --twist ... --accel ... --json` built from commit b863dce, before the lanes (its JSON
/// holds every float to the last digit).
#[test]
fn newton_euler_gives_the_chain_by_chain_code_s_bits() {
    use hexamap::output::dynamics_report::twist_from_edge;
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    type Case = ([f64; 6], [f64; 6], [f64; 6], [f64; 6], [f64; 3], [f64; 3]);
    let cases: [Case; 2] = [
        (
            [20.0, -10.0, -440.0, 3.0, -2.0, 5.0],
            [500.0, -300.0, 200.0, 30.0, -20.0, 40.0],
            [8000.0, 5000.0, -3000.0, 500.0, 300.0, -400.0],
            [
                -2.183443551958526,
                -1.7598538698819066,
                -0.10267191811495356,
                0.23035341191520067,
                -1.9684572501205564,
                -2.7103619812650614,
            ],
            [0.7760044827376811, 0.4527951135187751, 0.04518694120697725],
            [
                0.0006462947850891243,
                0.00037313846814707174,
                -0.0009889717373106482,
            ],
        ),
        (
            [-120.0, 80.0, -520.0, -8.0, 6.0, -12.0],
            [-900.0, 400.0, -250.0, -60.0, 45.0, 30.0],
            [-4000.0, 9000.0, 6000.0, -700.0, 200.0, 900.0],
            [
                -4.025732435898797,
                -3.9729523846070127,
                -0.19457332796876411,
                -3.211245265771937,
                -0.5328945402086088,
                1.6209115919378552,
            ],
            [-5.53356602999551, -7.7500487049018965, 5.739258367642979],
            [
                -0.6304231887929159,
                -0.36397499775297204,
                0.9331290591719406,
            ],
        ),
    ];
    for (pose, twist, accel, tau, f_c4, m_a4) in cases {
        let d = newton_euler(
            &robot,
            &mass,
            &Pose::from_mm_deg(pose),
            robot.mode,
            &twist_from_edge(twist),
            &twist_from_edge(accel),
        )
        .unwrap();
        assert_eq!(d.tau().map(f64::to_bits), tau.map(f64::to_bits), "{pose:?}");
        let c = &d.chains[3];
        assert_eq!(c.f_c.as_slice(), f_c4.as_slice(), "{pose:?}");
        assert_eq!(c.m_a.as_slice(), m_a4.as_slice(), "{pose:?}");
    }
}
