//! HDF5 maps: the same sweep written as CSV and as HDF5 (shuffle + deflate, and
//! uncompressed), read back by independent readers (h5py and h5dump, see
//! scripts/setup.sh), compared cell by cell with the CSV.

use hexamap::metrics::MetricSettings;
use hexamap::output::chunk::ChunkSink;
use hexamap::output::csv::CsvMap;
use hexamap::output::hdf5::{AttributeValue, Hdf5Map, Hdf5MapError, Hdf5Options, units_of};
use hexamap::robot::presets::preset;
use hexamap::run::sweep::{Sweep, SweepEnd};
use hexamap::sampling::{AxisRange, Grid, Sampler, Spacing};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Every per-pose column, stored as f64.
fn layout() -> hexamap::output::Layout {
    hexamap::output::Layout::new(false, None, hexamap::output::Precision::F64)
}

fn temp_dir(tag: &str) -> PathBuf {
    crate::common::fresh_dir("hdf5", tag)
}

const CHUNK: usize = 64;
const STUDY_TEXT: &str = "version = 1\n# a test grid\n";

/// 23 × 19 = 437 poses (6 full chunks of 64 and one of 53), reachable and not.
fn grid() -> Sampler {
    let mm = |v: f64| v / 1000.0;
    let axes = [
        AxisRange::new(0, mm(-450.0), mm(450.0), Spacing::Steps(23)),
        AxisRange::new(2, mm(-700.0), mm(-100.0), Spacing::Steps(19)),
    ];
    Sampler::Grid(Grid::new(&axes, [0.0; 6]).unwrap())
}

fn root_attributes(settings: &MetricSettings) -> Vec<(&'static str, AttributeValue)> {
    vec![
        ("study_toml", AttributeValue::Text(STUDY_TEXT.to_string())),
        ("robot_name", AttributeValue::Text("paper".to_string())),
        (
            "characteristic_length_m",
            AttributeValue::Number(settings.length),
        ),
        (
            "band",
            AttributeValue::Numbers(vec![settings.band.low, settings.band.high]),
        ),
    ]
}

/// Writes `map.csv`, `map.h5` (deflate 4) and `raw.h5` (uncompressed) from one sweep.
fn write_maps(dir: &Path, threads: usize) -> u64 {
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let source = grid();
    let sweep = Sweep {
        robot: &robot,
        mode: robot.mode,
        settings: &settings,
        source: &source,
        chunk_size: CHUNK,
        orientations: None,
    };
    let poses = source.len();
    let attributes = root_attributes(&settings);
    let mut csv = CsvMap::create(dir, layout(), None).unwrap();
    let create = |name: &str, deflate_level: u8| {
        Hdf5Map::create(
            &dir.join(name),
            &layout(),
            poses,
            CHUNK,
            Hdf5Options { deflate_level },
            &attributes,
        )
        .unwrap()
    };
    let mut packed = create("map.h5", 4);
    let mut raw = create("raw.h5", 0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let end = {
        let mut sinks: Vec<&mut dyn ChunkSink> = vec![&mut csv, &mut packed, &mut raw];
        sweep
            .run(&pool, 0, &mut sinks, &AtomicBool::new(false), |_| {})
            .unwrap()
    };
    assert_eq!(end, SweepEnd::Complete);
    csv.finish().unwrap();
    let end_attributes = [("end_time", AttributeValue::Text("test".to_string()))];
    packed.finish(poses, &end_attributes).unwrap();
    raw.finish(poses, &end_attributes).unwrap();
    poses
}

/// Compares every column of the CSV with the dataset of the same name.
const COMPARE: &str = r#"
import csv, json, math, sys
import h5py, numpy as np
with open(sys.argv[1], newline="") as f:
    reader = csv.reader(f)
    header = next(reader)
    rows = list(reader)
problems = []
info = {}
with h5py.File(sys.argv[2], "r") as h5:
    info["datasets"] = sorted(h5.keys())
    info["root_attributes"] = {
        k: (v.decode() if isinstance(v, bytes) else v.tolist() if hasattr(v, "tolist") else v)
        for k, v in h5.attrs.items()
    }
    info["units"] = {}
    info["filters"] = {}
    for k, name in enumerate(header):
        ds = h5[name]
        info["units"][name] = ds.attrs.get("units")
        if isinstance(info["units"][name], bytes):
            info["units"][name] = info["units"][name].decode()
        info["filters"][name] = [ds.compression, ds.compression_opts, bool(ds.shuffle), list(ds.chunks or []), ds.dtype.str]
        data = ds[()]
        if ds.shape != (len(rows),):
            problems.append(f"{name}: shape {ds.shape}")
            continue
        for i, row in enumerate(rows):
            cell, value = row[k], data[i]
            if ds.dtype.kind == "f":
                ok = (not math.isfinite(value)) if cell == "" else float(cell) == float(value)
            elif ds.dtype.kind == "u":
                # A cell that does not exist is empty in CSV and the sentinel in HDF5,
                # which the dataset names as its _FillValue.
                missing = ds.attrs["_FillValue"]
                if ds.attrs["_FillValue"].dtype != ds.dtype or int(missing) != 255:
                    problems.append(f"{name}: _FillValue {missing!r}")
                    break
                ok = int(value) == (int(cell) if cell != "" else int(missing))
            else:
                ok = value.decode("ascii") == cell
            if not ok:
                problems.append(f"{name}[{i}]: csv {cell!r} h5 {value!r}")
                break
    reach = h5["reachable"][()]
    info["reachable"] = int(reach.sum())
    info["unreachable_metrics_nan"] = bool(np.all(np.isnan(h5["cond"][()][reach == 0])))
    info["unreachable_flags_missing"] = all(
        bool(np.all(h5[n][()][reach == 0] == 255)) and bool(np.all(h5[n][()][reach == 1] <= 1))
        for n in ["in_band", "in_band_t", "in_band_r"])
    info["statuses"] = sorted({s.decode() for s in h5["status"][()]})
    info["singularity_str"] = h5["singularity"].asstr()[0]
print(json.dumps({"rows": len(rows), "header": header, "problems": problems[:20], **info}))
"#;

#[test]
fn hdf5_maps_equal_the_csv_in_h5py_with_the_standard_filters_and_attributes() {
    let dir = temp_dir("compare");
    let poses = write_maps(&dir, 2);
    assert_ne!(poses % CHUNK as u64, 0, "the last chunk is partial");
    let columns = hexamap::output::columns();
    for (file, compressed) in [("map.h5", true), ("raw.h5", false)] {
        let v = crate::common::python_json(COMPARE, &[&dir.join("map.csv"), &dir.join(file)]);
        assert_eq!(v["rows"], poses, "{file}");
        assert_eq!(v["problems"], serde_json::json!([]), "{file}");
        let mut sorted = columns.clone();
        sorted.sort();
        assert_eq!(v["datasets"], serde_json::json!(sorted), "{file}");
        let reachable = v["reachable"].as_u64().unwrap();
        assert!(reachable > 0 && reachable < poses, "{file}: {reachable}");
        assert_eq!(v["unreachable_metrics_nan"], true);
        assert_eq!(v["unreachable_flags_missing"], true);
        assert!(
            v["statuses"].as_array().unwrap().len() > 1,
            "{}",
            v["statuses"]
        );
        assert!(v["singularity_str"].is_string());
        for name in &columns {
            let units = v["units"][name].as_str().unwrap_or_default();
            assert!(!units.is_empty(), "{file}: {name} has no units");
            assert_eq!(units, units_of(name));
            let f = &v["filters"][name];
            assert_eq!(f[3], serde_json::json!([CHUNK]), "{file}: {name} chunks");
            if compressed {
                assert_eq!(f[0], "gzip", "{file}: {name}");
                assert_eq!(f[1], 4, "{file}: {name}");
                assert_eq!(f[2], true, "{file}: {name} shuffle");
            } else {
                assert!(f[0].is_null() && f[2] == false, "{file}: {name} {f}");
            }
            let dtype = f[4].as_str().unwrap();
            let expected = match name.as_str() {
                "status" | "singularity" => "|S24",
                "reachable" | "in_band" | "in_band_t" | "in_band_r" => "|u1",
                _ => "<f8",
            };
            assert_eq!(dtype, expected, "{file}: {name}");
        }
        let a = &v["root_attributes"];
        assert_eq!(a["hexamap_version"], env!("CARGO_PKG_VERSION"));
        assert_eq!(a["study_toml"], STUDY_TEXT);
        assert_eq!(a["robot_name"], "paper");
        assert_eq!(a["pose_count"], poses);
        assert_eq!(a["chunk_size"], CHUNK);
        assert_eq!(a["deflate_level"], if compressed { 4 } else { 0 });
        assert_eq!(a["reachable_count"], reachable);
        assert_eq!(a["end_time"], "test");
        assert!(a["end_time_unix_s"].as_f64().unwrap() > 1.6e9);
        assert!(a["characteristic_length_m"].as_f64().unwrap() > 0.0);
        assert_eq!(a["band"], serde_json::json!([1.0 / 9.0, 9.0]));
    }
    // The compressed file is smaller (here mostly metadata: 90 datasets of 437 poses).
    let size = |name: &str| std::fs::metadata(dir.join(name)).unwrap().len();
    assert!(
        size("map.h5") < size("raw.h5"),
        "{} {}",
        size("map.h5"),
        size("raw.h5")
    );
}

#[test]
fn h5dump_lists_every_dataset_its_filters_and_the_attributes() {
    let dir = temp_dir("h5dump");
    write_maps(&dir, 1);
    let dump = |args: &[&str]| {
        let out = std::process::Command::new("h5dump")
            .env("HDF5_USE_FILE_LOCKING", "FALSE")
            .args(args)
            .output()
            .expect("h5dump runs (scripts/setup.sh installs hdf5-tools)");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let path = dir.join("map.h5");
    let header = dump(&["-H", "-p", path.to_str().unwrap()]);
    for name in hexamap::output::columns() {
        assert!(header.contains(&format!("DATASET \"{name}\"")), "{name}");
    }
    for attribute in [
        "hexamap_version",
        "study_toml",
        "robot_name",
        "characteristic_length_m",
        "band",
        "pose_count",
        "reachable_count",
        "end_time_unix_s",
        "units",
    ] {
        assert!(
            header.contains(&format!("ATTRIBUTE \"{attribute}\"")),
            "{attribute}"
        );
    }
    assert!(header.contains("SHUFFLE"), "{header}");
    assert!(
        header.contains("COMPRESSION DEFLATE { LEVEL 4 }"),
        "{header}"
    );
    // libhdf5's own filters decode the chunks compressed by hexamap.
    let data = dump(&["-d", "/x_mm", "-w", "0", path.to_str().unwrap()]);
    assert!(data.contains("-450, -450,"), "{data}");
    let status = dump(&["-d", "/status", path.to_str().unwrap()]);
    // Null-padded fixed-length strings, as h5dump shows them.
    assert!(status.contains("\"ok\\000"), "{status}");
}

#[test]
fn a_map_smaller_than_one_chunk_has_a_single_chunk_of_its_length() {
    let dir = temp_dir("small");
    let robot = preset("paper").unwrap();
    let settings = MetricSettings::for_robot(&robot);
    let source = Sampler::Grid(
        Grid::new(
            &[AxisRange::new(0, -0.1, 0.1, Spacing::Steps(5))],
            [0.0, 0.0, -0.35, 0.0, 0.0, 0.0],
        )
        .unwrap(),
    );
    let sweep = Sweep {
        robot: &robot,
        mode: robot.mode,
        settings: &settings,
        source: &source,
        chunk_size: 4096,
        orientations: None,
    };
    let path = dir.join("small.h5");
    let mut map = Hdf5Map::create(&path, &layout(), 5, 4096, Hdf5Options::default(), &[]).unwrap();
    assert_eq!(map.chunk_size(), 5);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut sinks: Vec<&mut dyn ChunkSink> = vec![&mut map];
    sweep
        .run(&pool, 0, &mut sinks, &AtomicBool::new(false), |_| {})
        .unwrap();
    map.finish(5, &[]).unwrap();
    let v = crate::common::python_json(
        r#"
import h5py, json, sys
with h5py.File(sys.argv[1]) as f:
    print(json.dumps({"x": f["x_mm"][()].tolist(), "chunks": f["x_mm"].chunks, "n": int(f.attrs["reachable_count"])}))
"#,
        &[&path],
    );
    let x: Vec<f64> = (0..5).map(|i| source.pose(i).to_mm_deg()[0]).collect();
    assert_eq!(v["x"], serde_json::json!(x));
    assert_eq!(v["chunks"], serde_json::json!([5]));
    assert_eq!(v["n"], 5);
}

#[test]
fn bad_options_and_an_unfinished_map_are_errors() {
    let dir = temp_dir("errors");
    let bad = Hdf5Map::create(
        &dir.join("a.h5"),
        &layout(),
        10,
        4,
        Hdf5Options { deflate_level: 10 },
        &[],
    );
    assert!(matches!(bad, Err(Hdf5MapError::Level { level: 10 })));
    let zero = Hdf5Map::create(
        &dir.join("b.h5"),
        &layout(),
        10,
        0,
        Hdf5Options::default(),
        &[],
    );
    assert!(matches!(zero, Err(Hdf5MapError::ChunkSize)));
    let map = Hdf5Map::create(
        &dir.join("c.h5"),
        &layout(),
        10,
        4,
        Hdf5Options::default(),
        &[],
    )
    .unwrap();
    let err = map.finish(10, &[]).unwrap_err();
    assert!(
        matches!(
            err,
            Hdf5MapError::Incomplete {
                written: 0,
                expected: 10,
                ..
            }
        ),
        "{err}"
    );
    let missing = Hdf5Map::create(
        &dir.join("no/such/folder/d.h5"),
        &layout(),
        10,
        4,
        Hdf5Options::default(),
        &[],
    );
    let message = missing.err().expect("cannot create").to_string();
    assert!(message.contains("d.h5"), "{message}");
}

#[test]
fn every_column_has_units() {
    for name in hexamap::output::columns() {
        assert!(!units_of(&name).is_empty(), "{name}");
    }
    assert_eq!(units_of("x_mm"), "mm");
    assert_eq!(units_of("theta4_deg"), "deg");
    assert_eq!(units_of("det_jx"), "m^9");
    assert_eq!(units_of("fcap_rz"), "N·m per N·m");
    assert_eq!(units_of("stiff_y"), "N/m");
    assert_eq!(units_of("fe_mid_dir_z"), "1");
    assert_eq!(units_of("no_such_column"), "");
}

/// scripts/hexamap_xarray.py's `open_map` on a grid map, against its CSV: every numeric
/// column reshaped to the grid in order, the axes as coordinates, absent flags as NaN.
const XARRAY_CHECK: &str = r#"
import csv, json, math, sys
sys.path.insert(0, sys.argv[1])
from hexamap_xarray import open_map
ds = open_map(sys.argv[2])
rows = list(csv.DictReader(open(sys.argv[3], newline="")))
out = {"dims": list(ds["cond"].dims), "sizes": [int(n) for n in ds["cond"].shape]}
bad = []
for name in ds.data_vars:
    flat = ds[name].values.ravel()
    for value, row in zip(flat, rows):
        cell = row[name]
        if isinstance(value, str):
            same = value == cell
        elif cell == "":
            same = math.isnan(value)
        else:
            same = float(value) == float(cell)
        if not same:
            bad.append([name, cell, str(value)])
            break
out["bad"] = bad
out["coords"] = {a: [float(v) for v in ds[a].values] for a in ds["cond"].dims}
# Each pose column equals its axis's coordinate at every node: reshaped in grid order.
out["aligned"] = [a for a in ds["cond"].dims if bool((ds[a + "_mm"] == ds[a]).all())]
out["units"] = ds["x_mm"].attrs["units"]
out["masked"] = int(sum(1 for v in ds["in_band"].values.ravel() if math.isnan(v)))
out["unreachable"] = sum(1 for r in rows if r["reachable"] == "0")
print(json.dumps(out))
"#;

#[test]
fn the_xarray_reader_opens_a_grid_map_on_its_axes() {
    let dir = temp_dir("xarray");
    let study = crate::common::write_file(
        &dir,
        "grid.toml",
        format!(
            "{}\n[output]\nformats = [\"csv\", \"hdf5\"]\n",
            crate::common::study_text("small-grid")
        ),
    );
    let out = dir.join("out");
    crate::common::study_command("map", &study, &out)
        .arg("--no-plots")
        .assert()
        .success();
    let scripts = crate::common::repo("scripts");
    let seen = crate::common::python_json(
        XARRAY_CHECK,
        &[scripts, out.join("map.h5"), out.join("map.csv")],
    );
    assert_eq!(seen["dims"], serde_json::json!(["z", "y", "x"]), "{seen}");
    assert_eq!(seen["sizes"], serde_json::json!([21, 25, 25]), "{seen}");
    assert_eq!(seen["bad"], serde_json::json!([]), "{seen}");
    let z: Vec<f64> = serde_json::from_value(seen["coords"]["z"].clone()).unwrap();
    assert_eq!((z[0], z[20], z.len()), (-900.0, 100.0, 21));
    assert_eq!(
        seen["aligned"],
        serde_json::json!(["z", "y", "x"]),
        "{seen}"
    );
    assert_eq!(seen["units"], "mm");
    assert!(seen["unreachable"].as_u64().unwrap() > 100, "{seen}");
    assert_eq!(seen["masked"], seen["unreachable"], "{seen}");
}
