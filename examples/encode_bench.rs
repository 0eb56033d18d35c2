//! Times the per-chunk map encoders (CSV rows, HDF5 column chunks) on one chunk of 4096
//! evaluated poses of the `paper` preset, and the CSV rows of a reduced chunk: what the
//! writers cost apart from evaluation. Prints the median over repeats, in ns per row.
//! Usage: cargo run --release --example encode_bench [repeats]
use hexamap::kinematics::Pose;
use hexamap::metrics::reduced::{OrientationSet, reduce_position};
use hexamap::metrics::{MetricSettings, evaluate};
use hexamap::output::chunk::{Chunk, ChunkEncoder};
use hexamap::output::hdf5::Hdf5Encoder;
use hexamap::output::{Layout, Precision};
use hexamap::robot::{Vec3, presets};
use std::hint::black_box;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time(repeats: usize, rows: usize, mut f: impl FnMut()) -> f64 {
    f();
    let samples = (0..repeats)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..4 {
                f();
            }
            start.elapsed().as_secs_f64() * 1e9 / (4 * rows) as f64
        })
        .collect();
    median(samples)
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(15);
    let robot = presets::preset("paper").expect("paper");
    let settings = MetricSettings::for_robot(&robot);
    let n = 4096;
    let poses: Vec<Pose> = (0..n)
        .map(|k| {
            let (i, j, l) = (k % 16, (k / 16) % 16, k / 256);
            Pose::new(
                Vec3::new(
                    -0.25 + 0.5 * i as f64 / 15.0,
                    -0.25 + 0.5 * j as f64 / 15.0,
                    -0.7 + 0.4 * l as f64 / 15.0,
                ),
                Vec3::new(0.0, 0.0, 0.0),
            )
        })
        .collect();
    let results = poses
        .iter()
        .map(|p| evaluate(&robot, p, robot.mode, &settings))
        .collect();
    let chunk = Chunk {
        first: 0,
        poses,
        results,
        reduced: Vec::new(),
    };
    let all = Layout::new(false, None, Precision::F64);
    let eight: Vec<String> = [
        "det_jx_n",
        "cond",
        "in_band",
        "in_band_t",
        "in_band_r",
        "fe_min",
        "fcap_z",
        "stiff_z",
    ]
    .map(String::from)
    .to_vec();
    let some = Layout::new(false, Some(&eight), Precision::F64);
    let single = Layout::new(false, None, Precision::F32);
    let set = OrientationSet::grid((-0.2, 0.2, 5), (-0.2, 0.2, 5), (-0.2, 0.2, 5)).expect("set");
    let reduced_rows: Vec<_> = chunk.poses[..64]
        .iter()
        .map(|p| reduce_position(&robot, p.position, &set, robot.mode, &settings))
        .collect();
    let reduced = Chunk {
        first: 0,
        poses: chunk.poses[..64].to_vec(),
        results: Vec::new(),
        reduced: reduced_rows,
    };
    let reduced_layout = Layout::new(true, None, Precision::F64);
    let h0 = Hdf5Encoder::new(&all, n as u64, n, 0);
    let h1 = Hdf5Encoder::new(&all, n as u64, n, 1);
    let h0r = Hdf5Encoder::new(&reduced_layout, 64, 64, 0);
    let csv = |l: &Layout, c: &Chunk| black_box(hexamap::output::csv::encode_rows(l, c)).len();
    println!(
        "csv_all_ns_per_row {:.1}",
        time(repeats, n, || {
            csv(&all, &chunk);
        })
    );
    println!(
        "csv_8_ns_per_row {:.1}",
        time(repeats, n, || {
            csv(&some, &chunk);
        })
    );
    println!(
        "csv_f32_ns_per_row {:.1}",
        time(repeats, n, || {
            csv(&single, &chunk);
        })
    );
    println!(
        "csv_reduced_ns_per_row {:.1}",
        time(repeats * 8, 64, || {
            csv(&reduced_layout, &reduced);
        })
    );
    println!(
        "hdf5_raw_ns_per_row {:.1}",
        time(repeats, n, || {
            black_box(h0.encode(&chunk));
        })
    );
    println!(
        "hdf5_deflate1_ns_per_row {:.1}",
        time(repeats, n, || {
            black_box(h1.encode(&chunk));
        })
    );
    println!(
        "hdf5_raw_reduced_ns_per_row {:.1}",
        time(repeats * 8, 64, || {
            black_box(h0r.encode(&reduced));
        })
    );
}
