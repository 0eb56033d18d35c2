//! One pose's evaluation (IK, Jacobians, every metric), as poses per second, and one
//! position of an orientation-reduced sweep, as poses per second.
//! `cargo bench --bench pose`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hexamap::kinematics::jacobian::jacobians;
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::metrics::reduced::{OrientationSet, evaluate_position, reduce};
use hexamap::metrics::{MetricSettings, evaluate, evaluate_batch};
use hexamap::robot::Vec3;
use hexamap::robot::presets::preset;
use std::hint::black_box;

/// Reachable poses spread over the paper preset's workspace (a fixed lattice, no RNG).
fn workspace_poses(count: usize) -> Vec<Pose> {
    let robot = preset("paper").unwrap();
    let mut poses = Vec::with_capacity(count);
    let mut k = 0u64;
    while poses.len() < count {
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
        if solve_chains(&robot, &pose, robot.mode).is_ok() {
            poses.push(pose);
        }
    }
    poses
}

fn bench(c: &mut Criterion) {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let poses = workspace_poses(1024);
    let mut group = c.benchmark_group("pose");
    group.throughput(Throughput::Elements(poses.len() as u64));
    group.bench_function("ik_only", |b| {
        b.iter(|| {
            for pose in &poses {
                black_box(solve_chains(&robot, black_box(pose), robot.mode).ok());
            }
        })
    });
    group.bench_function("ik_jacobians", |b| {
        b.iter(|| {
            for pose in &poses {
                let ik = solve_chains(&robot, black_box(pose), robot.mode).unwrap();
                black_box(jacobians(&robot, &ik));
            }
        })
    });
    group.bench_function("all_metrics_scalar", |b| {
        b.iter(|| {
            for pose in &poses {
                black_box(evaluate(&robot, black_box(pose), robot.mode, &settings).ok());
            }
        })
    });
    let mut results = Vec::new();
    group.bench_function("all_metrics_batched_simd", |b| {
        b.iter(|| {
            evaluate_batch(
                &robot,
                black_box(&poses),
                robot.mode,
                &settings,
                &mut results,
            );
            black_box(&results);
        })
    });
    group.finish();
    reduced(c);
}

/// `reduce::evaluate_position` with a 5 × 5 × 5 orientation grid (±15°, 125 poses) at 16
/// positions through the paper preset's workspace: 12 fully reachable, 4 partly (near the
/// boundary: 38 %, 74 %, 82 % and 93 % of the set), as in a reduced sweep. Throughput
/// counts every pose of the set.
fn reduced(c: &mut Criterion) {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let d = 15f64.to_radians();
    let set = OrientationSet::grid((-d, d, 5), (-d, d, 5), (-d, d, 5)).unwrap();
    let mut positions = Vec::new();
    for z in [-600.0, -500.0, -420.0] {
        for (x, y) in [(0.0, 0.0), (120.0, -40.0), (-80.0, 150.0), (200.0, 90.0)] {
            positions.push(Vec3::new(x, y, z) * 1e-3);
        }
    }
    for [x, y, z] in [
        [200.0, 90.0, -250.0],
        [250.0, 0.0, -300.0],
        [-150.0, -250.0, -300.0],
        [300.0, 100.0, -650.0],
    ] {
        positions.push(Vec3::new(x, y, z) * 1e-3);
    }
    let mut group = c.benchmark_group("pose");
    group.throughput(Throughput::Elements((positions.len() * set.len()) as u64));
    let mut scratch = Vec::new();
    group.bench_function("reduced_position_125", |b| {
        b.iter(|| {
            for p in &positions {
                black_box(evaluate_position(
                    &robot,
                    black_box(*p),
                    &set,
                    robot.mode,
                    &settings,
                    &mut scratch,
                ));
            }
        })
    });
    // The same rows the way evaluate_position made them before the reduced evaluator:
    // every metric of every pose into a vector, then `reduce`.
    let mut results = Vec::new();
    group.bench_function("reduced_position_125_via_full", |b| {
        b.iter(|| {
            for p in &positions {
                let poses: Vec<Pose> = set.poses_at(black_box(*p)).collect();
                evaluate_batch(&robot, &poses, robot.mode, &settings, &mut results);
                black_box(reduce(&results));
            }
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots().sample_size(30).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
