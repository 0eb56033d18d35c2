//! One inverse-dynamics sample (pose, twist, twist rate -> every joint force and torque),
//! as samples per second. `cargo bench --bench dynamics`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hexamap::dynamics::{DynamicsData, Twist, newton_euler, newton_euler_in, virtual_work};
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::metrics::dynamic::{DynamicSettings, DynamicsEvaluator};
use hexamap::robot::presets::preset;
use std::hint::black_box;

/// Reachable states spread over the paper preset's workspace (a fixed lattice, no RNG),
/// each with a twist and a twist rate of a fast pick-and-place motion.
fn states(count: usize) -> Vec<(Pose, Twist, Twist)> {
    let robot = preset("paper").unwrap();
    let mut out = Vec::with_capacity(count);
    let mut k = 0u64;
    while out.len() < count {
        k += 1;
        let f = |m: u64, span: f64| ((k * m) % 1000) as f64 / 1000.0 * 2.0 * span - span;
        let pose = Pose::from_mm_deg([
            f(7919, 150.0),
            f(104729, 150.0),
            -425.0 + f(1299709, 100.0),
            f(15485863, 15.0),
            f(32452843, 15.0),
            f(49979687, 15.0),
        ]);
        let twist = Twist::new(
            f(3, 2.0),
            f(5, 2.0),
            f(7, 1.0),
            f(11, 2.0),
            f(13, 2.0),
            f(17, 2.0),
        );
        let rate = Twist::new(
            f(19, 30.0),
            f(23, 30.0),
            f(29, 20.0),
            f(31, 40.0),
            f(37, 40.0),
            f(41, 40.0),
        );
        if solve_chains(&robot, &pose, robot.mode).is_ok() {
            out.push((pose, twist, rate));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    let states = states(1024);
    let mut group = c.benchmark_group("dynamics");
    group.throughput(Throughput::Elements(states.len() as u64));
    // The inverse kinematics alone, a reference for the load of the machine: one sample of
    // the dynamics starts with it.
    group.bench_function("ik_only", |b| {
        b.iter(|| {
            for (pose, _, _) in &states {
                black_box(solve_chains(&robot, black_box(pose), robot.mode).ok());
            }
        })
    });
    group.bench_function("newton_euler_in", |b| {
        let mut data = DynamicsData::default();
        b.iter(|| {
            for (pose, twist, rate) in &states {
                let ok = newton_euler_in(
                    &robot,
                    &mass,
                    black_box(pose),
                    robot.mode,
                    twist,
                    rate,
                    &mut data,
                );
                black_box((ok.is_ok(), &data));
            }
        })
    });
    group.bench_function("newton_euler", |b| {
        b.iter(|| {
            for (pose, twist, rate) in &states {
                black_box(
                    newton_euler(&robot, &mass, black_box(pose), robot.mode, twist, rate).ok(),
                );
            }
        })
    });
    // The dynamic map columns of one pose (tau_hold, tau_hold_max, tau_accel_max at
    // a₀ = 10 m/s²): its inverse kinematics and the response to the acceleration from rest.
    group.bench_function("dynamic_metrics", |b| {
        let settings = DynamicSettings {
            accel: 10.0,
            angular_accel: 0.0,
        };
        let mut evaluator = DynamicsEvaluator::new(&robot, robot.mode, settings);
        b.iter(|| {
            for (pose, _, _) in &states {
                black_box(evaluator.at(black_box(pose)));
            }
        })
    });
    group.bench_function("virtual_work", |b| {
        b.iter(|| {
            for (pose, twist, rate) in &states {
                black_box(
                    virtual_work(&robot, &mass, black_box(pose), robot.mode, twist, rate).ok(),
                );
            }
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // Text reports only: criterion's plots would need a font registered with plotters,
    // which hexamap's pictures enable with fonts of their own.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
