//! The pose samplers: index order, exact values, reproducibility, uniformity, the CSV
//! pose lists with every bad file of tests/data/bad/list-*.csv, and every constructor
//! error.

use crate::common::{Rng, bad_files, data, fresh_dir};
use hexamap::kinematics::pose::Pose;
use hexamap::robot::Vec3;
use hexamap::sampling::{
    AxisRange, COORDINATES, Grid, MAX_SOBOL_POINTS, Path, PoseList, PoseListError, RandomBox,
    Sampler, SamplingError, SobolBox, Spacing, coordinate_index,
};
use hexamap::units::{deg, mm};
use std::path::PathBuf;

fn axis(name: &str, from: f64, to: f64, spacing: Spacing) -> AxisRange {
    AxisRange::named(name, from, to, spacing).unwrap()
}

const FIXED: [f64; 6] = [0.001, -0.002, -0.45, 0.01, -0.02, 0.03];

/// Every pose of a sampler, asked in index order.
fn all_poses(s: &Sampler) -> Vec<Pose> {
    (0..s.len()).map(|i| s.pose(i)).collect()
}

// ---------------------------------------------------------------------------------------
// Grid

#[test]
fn grid_length_and_c_order_reshape() {
    let axes = [
        axis("x", -0.01, 0.01, Spacing::Steps(3)),
        axis("roll", 0.0, 0.2, Spacing::Steps(2)),
        axis("z", -0.5, -0.4, Spacing::Steps(4)),
    ];
    let sampler = Sampler::from(Grid::new(&axes, FIXED).unwrap());
    assert_eq!(sampler.len(), 24);
    let grid_axes = sampler.grid_axes().expect("a grid has axes");
    let shape: Vec<usize> = grid_axes.iter().map(|a| a.values.len()).collect();
    assert_eq!(shape, [3, 2, 4]);
    assert_eq!(
        grid_axes.iter().map(|a| a.name()).collect::<Vec<_>>(),
        ["x", "roll", "z"]
    );
    let mut index = 0u64;
    for a in 0..3 {
        for b in 0..2 {
            for c in 0..4 {
                // index -> multi-index, C order: the last axis fastest.
                assert_eq!(index, ((a * 2 + b) * 4 + c) as u64);
                let mut expected = FIXED;
                expected[0] = grid_axes[0].values[a];
                expected[3] = grid_axes[1].values[b];
                expected[2] = grid_axes[2].values[c];
                assert_eq!(sampler.pose(index).coordinates(), expected, "index {index}");
                if let Sampler::Grid(g) = &sampler {
                    assert_eq!(g.multi_index(index), [a, b, c]);
                }
                index += 1;
            }
        }
    }
    // The fixed coordinates are the given values everywhere.
    for pose in all_poses(&sampler) {
        let c = pose.coordinates();
        assert_eq!([c[1], c[4], c[5]], [FIXED[1], FIXED[4], FIXED[5]]);
    }
}

#[test]
fn grid_end_points_are_exact_and_values_are_not_accumulated() {
    for (from, to, n) in [
        (0.1, 0.3, 7_i64),
        (-0.45, -0.35, 11),
        (deg(-30.0), deg(30.0), 61),
        (mm(-123.4), mm(567.8), 1001),
    ] {
        let grid = Grid::new(&[axis("y", from, to, Spacing::Steps(n))], FIXED).unwrap();
        let values = &grid.axes()[0].values;
        assert_eq!(values.len(), n as usize);
        assert_eq!(values[0], from);
        assert_eq!(*values.last().unwrap(), to);
        // Each point from its index (not accumulated), moved at most by rounding noise
        // onto the round value it stands for.
        let delta = (to - from) / (n - 1) as f64;
        let scale = from.abs().max(to.abs());
        for (k, v) in values.iter().enumerate().take(n as usize - 1) {
            let formula = from + k as f64 * delta;
            assert!(
                (v - formula).abs() <= 4.0 * f64::EPSILON * scale,
                "point {k}: {v} {formula}"
            );
        }
        assert!(values.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(grid.pose(0).coordinates()[1], from);
        assert_eq!(grid.pose(n as u64 - 1).coordinates()[1], to);
    }
}

#[test]
fn step_based_grids_stop_at_the_last_point_within_the_range() {
    let values = |from: f64, to: f64, step: f64| {
        Grid::new(&[axis("z", from, to, Spacing::Step(step))], FIXED)
            .unwrap()
            .axes()[0]
            .values
            .clone()
    };
    let v = values(-0.1, 0.1, 0.05);
    assert_eq!(v.len(), 5);
    assert_eq!(v[0], -0.1);
    assert!((v[4] - 0.1).abs() < 1e-15);
    // 3 · 0.1 = 0.30000000000000004 > 0.3 but within 1e-9 · step: kept, as the 300 mm
    // it stands for.
    assert_eq!(values(0.0, 0.3, 0.1), [0.0, 0.1, 0.2, mm(300.0)]);
    // The last point below `to` when the step does not divide the range.
    assert_eq!(values(0.0, 0.1, 0.03), [0.0, 0.03, 0.06, 0.09]);
    // A step larger than the range, or an empty range: just `from`.
    assert_eq!(values(0.2, 0.25, 1.0), [0.2]);
    assert_eq!(values(0.2, 0.2, 0.01), [0.2]);
    // Values are from + k·step, not accumulated, each the image of the whole millimetre
    // it stands for (the formula alone is off it for some k).
    let v = values(-0.5, 0.5, 0.001);
    assert_eq!(v.len(), 1001);
    assert!((0..1001).any(|k| -0.5 + k as f64 * 0.001 != mm(k as f64 - 500.0)));
    for (k, x) in v.iter().enumerate() {
        assert_eq!(*x, mm(k as f64 - 500.0), "point {k}");
    }
}

#[test]
fn single_step_and_no_axes_give_fixed_values() {
    let grid = Grid::new(&[axis("pitch", 0.1, 0.5, Spacing::Steps(1))], FIXED).unwrap();
    assert_eq!(grid.len(), 1);
    assert_eq!(grid.axes()[0].values, [0.1]);
    let mut expected = FIXED;
    expected[4] = 0.1;
    assert_eq!(grid.pose(0).coordinates(), expected);

    let point = Grid::new(&[], FIXED).unwrap();
    assert_eq!(point.len(), 1);
    assert_eq!(point.pose(0).coordinates(), FIXED);
    assert_eq!(Sampler::from(point).grid_axes().unwrap().len(), 0);
}

#[test]
fn a_six_axis_grid_covers_every_combination() {
    let axes: Vec<AxisRange> = (0..6)
        .map(|c| AxisRange::new(c, -0.1, 0.1, Spacing::Steps(c as i64 % 3 + 2)))
        .collect();
    let grid = Grid::new(&axes, [0.0; 6]).unwrap();
    assert_eq!(grid.shape(), [2, 3, 4, 2, 3, 4]);
    assert_eq!(grid.len(), 576);
    let mut seen: Vec<[u64; 6]> = (0..grid.len())
        .map(|i| grid.pose(i).coordinates().map(f64::to_bits))
        .collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 576);
}

// ---------------------------------------------------------------------------------------
// Random box

const LO: [f64; 6] = [-0.05, -0.04, -0.5, -0.2, -0.1, -0.3];
const HI: [f64; 6] = [0.05, 0.06, -0.4, 0.2, 0.1, 0.3];

#[test]
fn random_access_equals_sequential_generation() {
    let seed = 0xDEC0DE;
    let sampler = RandomBox::new(LO, HI, 1000, seed).unwrap();
    // The reference sequential SplitMix64 (Vigna's splitmix64.c).
    let mut rng = Rng::new(seed);
    let sequential: Vec<[f64; 6]> = (0..1000)
        .map(|_| {
            let mut c = [0.0; 6];
            for k in 0..6 {
                let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                c[k] = LO[k] + u * (HI[k] - LO[k]);
            }
            c
        })
        .collect();
    for i in (0..1000).rev() {
        assert_eq!(sampler.pose(i).coordinates(), sequential[i as usize]);
    }
    // Scattered order, twice.
    for i in (0..1000u64).map(|k| (k * 617) % 1000) {
        assert_eq!(sampler.pose(i), sampler.pose(i));
        assert_eq!(sampler.pose(i).coordinates(), sequential[i as usize]);
    }
}

#[test]
fn random_boxes_are_seed_reproducible_and_seeds_differ() {
    let a = Sampler::from(RandomBox::new(LO, HI, 500, 7).unwrap());
    let b = Sampler::from(RandomBox::new(LO, HI, 500, 7).unwrap());
    let c = Sampler::from(RandomBox::new(LO, HI, 500, 8).unwrap());
    assert_eq!(all_poses(&a), all_poses(&b));
    let (pa, pc) = (all_poses(&a), all_poses(&c));
    let same = pa.iter().zip(&pc).filter(|(p, q)| p == q).count();
    assert_eq!(same, 0);
    // A longer box with the same seed starts with the same poses.
    let long = RandomBox::new(LO, HI, 5000, 7).unwrap();
    for i in 0..500 {
        assert_eq!(long.pose(i), a.pose(i));
    }
}

#[test]
fn random_poses_stay_in_the_box_and_centre_on_it() {
    let n = 100_000;
    let sampler = RandomBox::new(LO, HI, n, 2024).unwrap();
    let mut sum = [0.0; 6];
    for i in 0..n {
        let c = sampler.pose(i).coordinates();
        for k in 0..6 {
            assert!(c[k] >= LO[k] && c[k] <= HI[k], "pose {i} coordinate {k}");
            sum[k] += c[k];
        }
    }
    for k in 0..6 {
        let mean = sum[k] / n as f64;
        let centre = 0.5 * (LO[k] + HI[k]);
        let sigma = (HI[k] - LO[k]) / (12.0 * n as f64).sqrt();
        assert!(
            (mean - centre).abs() < 5.0 * sigma,
            "{}: mean {mean}, centre {centre}",
            COORDINATES[k]
        );
    }
}

#[test]
fn random_fixed_coordinates_stay_fixed_and_do_not_shift_the_others() {
    let mut lo = LO;
    let mut hi = HI;
    lo[2] = -0.45;
    hi[2] = -0.45;
    let fixed = RandomBox::new(lo, hi, 100, 3).unwrap();
    let free = RandomBox::new(LO, HI, 100, 3).unwrap();
    for i in 0..100 {
        let (a, b) = (fixed.pose(i).coordinates(), free.pose(i).coordinates());
        assert_eq!(a[2], -0.45);
        for k in [0, 1, 3, 4, 5] {
            assert_eq!(a[k], b[k]);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Sobol

const UNIT_LO: [f64; 6] = [0.0; 6];
const UNIT_HI: [f64; 6] = [1.0; 6];

/// The first points of the unscrambled Joe–Kuo sequence (new-joe-kuo-6.21201), as
/// printed by their sobol.cc and scipy.stats.qmc.Sobol(d=6, scramble=False).
const PUBLISHED: [[f64; 6]; 8] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
    [0.75, 0.25, 0.25, 0.25, 0.75, 0.75],
    [0.25, 0.75, 0.75, 0.75, 0.25, 0.25],
    [0.375, 0.375, 0.625, 0.875, 0.375, 0.125],
    [0.875, 0.875, 0.125, 0.375, 0.875, 0.625],
    [0.625, 0.125, 0.875, 0.625, 0.625, 0.875],
    [0.125, 0.625, 0.375, 0.125, 0.125, 0.375],
];

#[test]
fn sobol_first_points_are_the_published_ones() {
    let sobol = SobolBox::new(UNIT_LO, UNIT_HI, 8, 0, None).unwrap();
    for (i, expected) in PUBLISHED.iter().enumerate() {
        assert_eq!(sobol.pose(i as u64).coordinates(), *expected, "point {i}");
    }
    // Far points, times 2^30 (scipy, bits = 30, fast_forward).
    let far = SobolBox::new(UNIT_LO, UNIT_HI, 1, 123_456_789, None).unwrap();
    let expected = [
        1047862216u64,
        850867304,
        6878296,
        975803336,
        939372104,
        914141784,
    ];
    let got = far.pose(0).coordinates();
    for k in 0..6 {
        assert_eq!(
            got[k],
            expected[k] as f64 / (1u64 << 30) as f64,
            "dimension {k}"
        );
    }
    let far = SobolBox::new(UNIT_LO, UNIT_HI, 1, 1_000_003, None).unwrap();
    let expected = [
        296862720u64,
        603356160,
        83747840,
        449088512,
        943453184,
        585255936,
    ];
    let got = far.pose(0).coordinates();
    for k in 0..6 {
        assert_eq!(
            got[k],
            expected[k] as f64 / (1u64 << 30) as f64,
            "dimension {k}"
        );
    }
}

#[test]
fn sobol_skip_starts_later_in_the_sequence() {
    let sobol = SobolBox::new(UNIT_LO, UNIT_HI, 7, 1, None).unwrap();
    assert_eq!(sobol.len(), 7);
    for i in 0..7 {
        assert_eq!(sobol.pose(i).coordinates(), PUBLISHED[i as usize + 1]);
    }
}

#[test]
fn sobol_uses_dimensions_for_the_varying_coordinates_only() {
    // y and yaw vary: they take dimensions 1 and 2.
    let lo = [0.01, -0.1, -0.45, 0.0, 0.02, -0.5];
    let hi = [0.01, 0.1, -0.45, 0.0, 0.02, 0.5];
    let sobol = SobolBox::new(lo, hi, 8, 0, None).unwrap();
    assert_eq!(sobol.varying(), [1, 5]);
    for i in 0..8u64 {
        let c = sobol.pose(i).coordinates();
        let p = PUBLISHED[i as usize];
        assert_eq!([c[0], c[2], c[3], c[4]], [0.01, -0.45, 0.0, 0.02]);
        assert_eq!(c[1], -0.1 + p[0] * 0.2);
        assert_eq!(c[5], -0.5 + p[1] * 1.0);
    }
}

#[test]
fn sobol_points_stay_in_the_box_and_are_reproducible() {
    for seed in [None, Some(1), Some(99)] {
        let a = Sampler::from(SobolBox::new(LO, HI, 3000, 5, seed).unwrap());
        let b = Sampler::from(SobolBox::new(LO, HI, 3000, 5, seed).unwrap());
        let poses = all_poses(&a);
        assert_eq!(poses, all_poses(&b));
        for i in (0..3000u64).rev() {
            assert_eq!(a.pose(i), poses[i as usize]);
        }
        for (i, p) in poses.iter().enumerate() {
            let c = p.coordinates();
            for k in 0..6 {
                assert!(
                    c[k] >= LO[k] && c[k] <= HI[k],
                    "{seed:?} pose {i} coordinate {k}"
                );
            }
        }
    }
    let s1 = SobolBox::new(LO, HI, 100, 0, Some(1)).unwrap();
    let s2 = SobolBox::new(LO, HI, 100, 0, Some(2)).unwrap();
    let plain = SobolBox::new(LO, HI, 100, 0, None).unwrap();
    let differ = (0..100).filter(|&i| s1.pose(i) != s2.pose(i)).count();
    assert_eq!(differ, 100);
    // Scrambled, the first point is no longer the corner `lo`.
    assert_eq!(plain.pose(0).coordinates(), LO);
    assert_ne!(s1.pose(0).coordinates(), LO);
}

/// The (0, m, 2)-net property of dimensions 1 and 2: 4096 points put exactly one in each
/// cell of a 64 × 64 grid (and 16 in each of 16 × 16), scrambled or not.
#[test]
fn sobol_first_two_dimensions_form_a_net() {
    for seed in [None, Some(5), Some(123_456)] {
        let sobol = SobolBox::new(UNIT_LO, UNIT_HI, 4096, 0, seed).unwrap();
        for (cells, per_cell) in [(64usize, 1), (16, 16), (4096, 1)] {
            let (nx, ny) = if cells == 4096 {
                (4096, 1)
            } else {
                (cells, cells)
            };
            let mut counts = vec![0; nx * ny];
            for i in 0..4096 {
                let u = sobol.unit_point(i);
                let (a, b) = ((u[0] * nx as f64) as usize, (u[1] * ny as f64) as usize);
                counts[a * ny + b] += 1;
            }
            assert!(
                counts.iter().all(|&c| c == per_cell),
                "{seed:?}: {nx}x{ny} cells"
            );
        }
    }
}

/// Star discrepancy of a 1-D set in [0, 1).
fn star_discrepancy(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, v)| ((i + 1) as f64 / n - v).max(v - i as f64 / n))
        .fold(0.0, f64::max)
}

#[test]
fn sobol_is_more_uniform_than_random() {
    let n = 1000;
    let random = RandomBox::new(UNIT_LO, UNIT_HI, 1024, 11).unwrap();
    for seed in [None, Some(3)] {
        let sobol = SobolBox::new(UNIT_LO, UNIT_HI, n, 0, seed).unwrap();
        for k in 0..6 {
            let d_sobol =
                star_discrepancy((0..n).map(|i| sobol.pose(i).coordinates()[k]).collect());
            let d_random =
                star_discrepancy((0..n).map(|i| random.pose(i).coordinates()[k]).collect());
            assert!(
                d_sobol < 0.01 && d_sobol * 3.0 < d_random,
                "{seed:?} dimension {k}: sobol {d_sobol}, random {d_random}"
            );
        }
    }
    // And in 2-D: the 8 × 8 cell counts of 1024 points vary far less.
    let spread = |points: Vec<[f64; 6]>, a: usize, b: usize| {
        let mut counts = [0i32; 64];
        for c in &points {
            counts[(c[a] * 8.0) as usize * 8 + (c[b] * 8.0) as usize] += 1;
        }
        counts.iter().map(|c| (c - 16).pow(2)).sum::<i32>()
    };
    let sobol = SobolBox::new(UNIT_LO, UNIT_HI, 1024, 0, None).unwrap();
    let sobol_points: Vec<_> = (0..1024).map(|i| sobol.pose(i).coordinates()).collect();
    let random_points: Vec<_> = (0..1024).map(|i| random.pose(i).coordinates()).collect();
    for (a, b) in [(0, 1), (2, 3), (4, 5), (0, 5)] {
        assert!(
            spread(sobol_points.clone(), a, b) * 4 < spread(random_points.clone(), a, b),
            "dimensions {a}, {b}"
        );
    }
}

#[test]
fn sobol_scrambled_mean_is_the_centre() {
    let n = 1 << 14;
    let sobol = SobolBox::new(LO, HI, n, 0, Some(42)).unwrap();
    let mut sum = [0.0; 6];
    for i in 0..n {
        let c = sobol.pose(i).coordinates();
        for k in 0..6 {
            sum[k] += c[k];
        }
    }
    for k in 0..6 {
        let centre = 0.5 * (LO[k] + HI[k]);
        assert!((sum[k] / n as f64 - centre).abs() < 1e-3 * (HI[k] - LO[k]));
    }
}

// ---------------------------------------------------------------------------------------
// Path

#[test]
fn path_end_points_are_exact_and_points_evenly_spaced() {
    let start = Pose::new(Vec3::new(-0.03, 0.01, -0.48), Vec3::new(0.1, 0.0, -0.2));
    let end = Pose::new(Vec3::new(0.07, -0.02, -0.41), Vec3::new(-0.1, 0.05, 0.3));
    let n = 37;
    let path = Path::new(start, end, n).unwrap();
    let sampler = Sampler::from(path.clone());
    assert_eq!(sampler.len(), n);
    assert!(sampler.grid_axes().is_none());
    assert_eq!(sampler.pose(0), start);
    assert_eq!(sampler.pose(n - 1), end);
    let (a, b) = (start.coordinates(), end.coordinates());
    for i in 0..n {
        let c = path.pose(i).coordinates();
        let t = i as f64 / (n - 1) as f64;
        for k in 0..6 {
            assert!((c[k] - (a[k] + t * (b[k] - a[k]))).abs() < 1e-15);
        }
    }
    let length = (end.position - start.position).norm();
    assert!((path.length() - length).abs() < 1e-16);
    assert_eq!(path.path_coordinate(0), 0.0);
    assert_eq!(path.path_coordinate(n - 1), path.length());
    let steps: Vec<f64> = (1..n)
        .map(|i| path.path_coordinate(i) - path.path_coordinate(i - 1))
        .collect();
    for s in &steps {
        assert!((s - length / (n - 1) as f64).abs() < 1e-15);
    }
    for i in 1..n {
        let d = (path.pose(i).position - path.pose(i - 1).position).norm();
        assert!((d - length / (n - 1) as f64).abs() < 1e-15);
    }
    assert_eq!(path.parameter(n - 1), 1.0);
}

#[test]
fn two_point_path_is_its_ends() {
    let start = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
    let end = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 45.0]);
    let path = Path::new(start, end, 2).unwrap();
    assert_eq!(path.pose(0), start);
    assert_eq!(path.pose(1), end);
    // A pure rotation has no arc length.
    assert_eq!(path.path_coordinate(1), 0.0);
}

// ---------------------------------------------------------------------------------------
// Pose lists

fn scratch(name: &str) -> PathBuf {
    fresh_dir("sampling", name).join(name)
}

#[test]
fn pose_list_round_trips_through_csv() {
    let random = RandomBox::new(LO, HI, 200, 77).unwrap();
    let mut poses: Vec<Pose> = (0..200).map(|i| random.pose(i)).collect();
    poses.push(Pose::from_mm_deg([
        0.0, -0.0, -450.0, 1e-300, 180.0, -180.0,
    ]));
    let list = PoseList::new(poses.clone()).unwrap();
    let path = scratch("round-trip.csv");
    list.write_csv(&path).unwrap();
    let back = PoseList::from_csv(&path).unwrap();
    assert_eq!(back.len(), poses.len() as u64);
    for (i, (p, q)) in poses.iter().zip(back.poses()).enumerate() {
        let (a, b) = (p.coordinates(), q.coordinates());
        for k in 0..6 {
            assert!(
                (a[k] - b[k]).abs() <= 1e-15 * a[k].abs().max(1e-3),
                "pose {i}"
            );
        }
    }
    // The values of the file (mm, deg) are read exactly: parsed, then converted once.
    let text = std::fs::read_to_string(&path).unwrap();
    let row: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(back.pose(0), Pose::from_mm_deg(row.try_into().unwrap()));
    std::fs::remove_file(path).unwrap();
}

#[test]
fn pose_list_columns_in_any_order_with_extras_comments_and_bom() {
    let text = "\u{feff}# poses of the test\n\
                label, yaw_deg, z_mm, roll_deg, y_mm, pitch_deg, x_mm, note\n\
                a, 30, -450, 1.5, -2, 0, 12.5,\"first, quoted\"\n\
                \n\
                # a comment between rows\n\
                b, -1e1, -4.0e2, 0, 0, -3, 0, x\n";
    let list = PoseList::parse_csv("inline", text.as_bytes()).unwrap();
    assert_eq!(
        list.poses(),
        [
            Pose::from_mm_deg([12.5, -2.0, -450.0, 1.5, 0.0, 30.0]),
            Pose::from_mm_deg([0.0, 0.0, -400.0, 0.0, -3.0, -10.0]),
        ]
    );
    let sampler = Sampler::from(list);
    assert_eq!(sampler.len(), 2);
    assert_eq!(sampler.kind(), "list");
    assert_eq!(sampler.pose(1).coordinates()[2], mm(-400.0));
}

#[test]
fn every_bad_pose_list_gives_its_expected_error() {
    let pose_lists = |name: &str| name.starts_with("list-") && name.ends_with(".csv");
    let files = bad_files(&data("bad"), pose_lists);
    assert!(files.len() >= 10, "only {} bad pose lists", files.len());
    let mut failures = Vec::new();
    for (path, expected) in &files {
        let expected = expected.as_str();
        assert!(
            !expected.is_empty(),
            "{}: its .expected is empty",
            path.display()
        );
        match PoseList::from_csv(path) {
            Ok(_) => failures.push(format!(
                "{}: loaded, expected an error with `{expected}`",
                path.display()
            )),
            Err(e) => {
                let message = e.to_string();
                let file = path.display().to_string();
                let line = e.line().expect("a line number");
                if !message.contains(expected)
                    || !message.starts_with(&format!("{file}: line {line}"))
                {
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
fn bad_pose_lists_cover_the_required_cases() {
    for name in [
        "list-bad-number",
        "list-wrong-field-count",
        "list-missing-column",
        "list-empty",
        "list-non-finite",
    ] {
        assert!(
            data("bad").join(format!("{name}.csv")).is_file(),
            "{name}.csv"
        );
        assert!(
            data("bad").join(format!("{name}.expected")).is_file(),
            "{name}.expected"
        );
    }
}

#[test]
fn a_missing_pose_list_names_the_file() {
    let path = data("bad").join("no-such-list.csv");
    let error = PoseList::from_csv(&path).unwrap_err();
    assert!(matches!(error, PoseListError::Unreadable { .. }));
    assert!(
        error
            .to_string()
            .starts_with(&format!("{}: cannot read the pose list", path.display()))
    );
}

// ---------------------------------------------------------------------------------------
// Constructor errors

fn message<T: std::fmt::Debug>(result: Result<T, SamplingError>) -> String {
    result.expect_err("an error").to_string()
}

/// The errors of grid axes: (the message, what it must say).
fn grid_axis_errors() -> Vec<(String, &'static str)> {
    let grid = |axes: &[AxisRange]| message(Grid::new(axes, FIXED));
    let z = |from, to, spacing| AxisRange::new(2, from, to, spacing);
    vec![
        (
            grid(&[z(-0.5, -0.4, Spacing::Steps(0))]),
            "grid axis `z`: steps must be at least 1, got 0",
        ),
        (
            grid(&[z(-0.5, -0.4, Spacing::Steps(-3))]),
            "grid axis `z`: steps must be at least 1, got -3",
        ),
        (
            grid(&[z(-0.5, -0.4, Spacing::Step(0.0))]),
            "grid axis `z`: step must be positive, got 0 mm",
        ),
        (
            grid(&[z(-0.5, -0.4, Spacing::Step(-0.001))]),
            "grid axis `z`: step must be positive, got -1 mm",
        ),
        (
            grid(&[z(-0.4, -0.5, Spacing::Steps(3))]),
            "grid axis `z`: from (-400 mm) is greater than to (-500 mm): swap them",
        ),
        (
            grid(&[AxisRange::new(
                3,
                deg(10.0),
                deg(-10.0),
                Spacing::Step(deg(1.0)),
            )]),
            "grid axis `roll`: from (10 deg) is greater than to (-10 deg): swap them",
        ),
        (
            grid(&[z(-0.4, -0.5, Spacing::Step(-0.01))]),
            "grid axis `z`: from (-400 mm) is greater than to (-500 mm): swap them",
        ),
        (
            grid(&[z(f64::NAN, -0.4, Spacing::Steps(3))]),
            "grid axis `z`: `from` must be a finite number, got NaN",
        ),
        (
            grid(&[z(-0.5, f64::INFINITY, Spacing::Steps(3))]),
            "grid axis `z`: `to` must be a finite number, got inf",
        ),
        (
            grid(&[z(-0.5, -0.4, Spacing::Step(f64::NAN))]),
            "grid axis `z`: `step` must be a finite number, got NaN",
        ),
        (
            grid(&[z(-0.45, -0.45, Spacing::Steps(5))]),
            "grid axis `z`: from equals to (-450 mm) with steps = 5: use steps = 1",
        ),
        (
            grid(&[
                z(-0.5, -0.4, Spacing::Steps(3)),
                z(-0.5, -0.4, Spacing::Steps(2)),
            ]),
            "grid axis `z` is listed twice",
        ),
        (
            grid(&[z(-0.5, 0.5, Spacing::Step(1e-12))]),
            "grid axis `z`: 1000000000001 points is more than the limit",
        ),
        (
            grid(&[AxisRange::new(6, 0.0, 1.0, Spacing::Steps(2))]),
            "coordinate index 6 is out of range",
        ),
        (
            grid(
                &(0..6)
                    .map(|c| AxisRange::new(c, 0.0, 1.0, Spacing::Steps(100_000_000)))
                    .collect::<Vec<_>>(),
            ),
            "grid: the number of poses overflows",
        ),
    ]
}

/// The errors of the other constructors: (the message, what it must say).
fn other_sampler_errors() -> Vec<(String, &'static str)> {
    vec![
        (
            message(Grid::new(&[], [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0])),
            "grid: fixed value of `z` must be a finite number, got NaN",
        ),
        (
            message(AxisRange::named("height", 0.0, 1.0, Spacing::Steps(2))),
            "unknown coordinate `height`: use one of `x`, `y`, `z`, `roll`, `pitch`, `yaw`",
        ),
        (
            message(coordinate_index("z_mm")),
            "unknown coordinate `z_mm` (did you mean `z`?)",
        ),
        (
            message(coordinate_index("pitsh")),
            "(did you mean `pitch`?)",
        ),
        (
            message(RandomBox::new(LO, HI, 0, 1)),
            "random box: count must be at least 1, got 0",
        ),
        (
            message(RandomBox::new(HI, LO, 10, 1)),
            "random box `x`: lo (50 mm) is greater than hi (-50 mm): swap them",
        ),
        (
            message(RandomBox::new(
                LO,
                [0.05, 0.06, -0.4, 0.2, f64::NAN, 0.3],
                10,
                1,
            )),
            "random box: hi `pitch` must be a finite number, got NaN",
        ),
        (
            message(SobolBox::new(LO, HI, 0, 0, None)),
            "sobol box: count must be at least 1, got 0",
        ),
        (
            message(SobolBox::new(LO, HI, 10, MAX_SOBOL_POINTS - 5, None)),
            "sobol box: skip + count must be at most 2^53",
        ),
        (
            message(SobolBox::new(LO, HI, 10, u64::MAX, Some(1))),
            "sobol box: skip + count must be at most 2^53",
        ),
        (
            message(SobolBox::new(
                LO,
                [0.05, 0.06, -0.4, deg(-20.0), 0.1, 0.3],
                10,
                0,
                None,
            )),
            "sobol box `roll`: lo (-11.459156 deg) is greater than hi (-20 deg): swap them",
        ),
        (
            message(Path::new(
                Pose::from_coordinates(LO),
                Pose::from_coordinates(HI),
                1,
            )),
            "path: points must be at least 2 (the start and the end), got 1",
        ),
        (
            message(Path::new(
                Pose::from_coordinates(LO),
                Pose::from_coordinates(HI),
                0,
            )),
            "path: points must be at least 2",
        ),
        (
            message(Path::new(
                Pose::from_coordinates([0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
                Pose::from_coordinates(HI),
                5,
            )),
            "path: start `y` must be a finite number, got NaN",
        ),
        (
            message(PoseList::new(vec![])),
            "pose list: no poses: give at least one pose",
        ),
        (
            message(PoseList::new(vec![
                Pose::from_coordinates(LO),
                Pose::from_coordinates([0.0, 0.0, 0.0, 0.0, 0.0, f64::NEG_INFINITY]),
            ])),
            "pose list: pose 1 `yaw` must be a finite number, got -inf",
        ),
    ]
}

#[test]
fn every_constructor_error_names_the_field_and_the_fix() {
    let mut cases = grid_axis_errors();
    cases.extend(other_sampler_errors());
    let failures: Vec<String> = cases
        .iter()
        .filter(|(got, expected)| !got.contains(expected))
        .map(|(got, expected)| format!("  got      {got}\n  expected {expected}"))
        .collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------------------
// Random access across threads

fn every_sampler() -> Vec<Sampler> {
    vec![
        Grid::new(
            &[
                axis("x", -0.02, 0.02, Spacing::Steps(9)),
                axis("yaw", -0.3, 0.3, Spacing::Step(0.05)),
            ],
            FIXED,
        )
        .unwrap()
        .into(),
        RandomBox::new(LO, HI, 1000, 5).unwrap().into(),
        SobolBox::new(LO, HI, 1000, 3, None).unwrap().into(),
        SobolBox::new(LO, HI, 1000, 0, Some(9)).unwrap().into(),
        Path::new(Pose::from_coordinates(LO), Pose::from_coordinates(HI), 101)
            .unwrap()
            .into(),
        PoseList::new(
            (0..50)
                .map(|i| RandomBox::new(LO, HI, 50, 1).unwrap().pose(i))
                .collect(),
        )
        .unwrap()
        .into(),
    ]
}

#[test]
fn poses_are_the_same_in_any_order_on_any_thread() {
    fn is_send_sync<T: Send + Sync>() {}
    is_send_sync::<Sampler>();
    for sampler in every_sampler() {
        let sequential = all_poses(&sampler);
        let n = sampler.len();
        let chunks = 7;
        let parallel: Vec<(u64, Pose)> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..chunks)
                .map(|c| {
                    let sampler = &sampler;
                    // Each thread takes every chunks-th index, backwards.
                    scope.spawn(move || {
                        (0..n)
                            .rev()
                            .filter(|i| i % chunks == c)
                            .map(|i| (i, sampler.pose(i)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap())
                .collect()
        });
        assert_eq!(parallel.len() as u64, n);
        for (i, pose) in parallel {
            assert_eq!(pose, sequential[i as usize], "{} index {i}", sampler.kind());
        }
    }
}

#[test]
#[should_panic(expected = "out of range")]
fn an_index_past_the_end_panics() {
    let sampler = Sampler::from(RandomBox::new(LO, HI, 10, 1).unwrap());
    sampler.pose(10);
}
