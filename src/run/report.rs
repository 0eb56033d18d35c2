//! What the commands print about a run: the banner and estimate of a map, how to
//! continue, the headline figures of a summary, the pictures written, the figures of the
//! paper's Fig. 3.

use crate::input::design_study::DesignStudy;
use crate::input::study::Study;
use crate::plot::defaults::RunPictures;
use crate::plot::figure3::Figure3Data;
use crate::run::atlas::{AtlasEstimate, AtlasOptions};
use crate::run::design::{DesignEstimate, DesignOutcome, DesignProgress};
use crate::run::map::{Estimate, MapJob, Shard, duration, fits, free_space, size};
use serde_json::Value;
use std::path::Path;

/// "study NAME: 201 poses (path sampler), robot paper (elbow-out), 2 threads -> FOLDER",
/// with the shard's rows when `shard` is given.
pub fn banner(study: &Study, job: &MapJob, shard: Option<Shard>) -> String {
    let rows = job.row_range();
    format!(
        "study {}: {} {} ({} sampler){}, robot {} ({}), {} thread{} -> {}",
        study.name,
        rows.end - rows.start,
        match &study.orientations {
            None => "poses".to_string(),
            Some(set) => format!("positions x {} orientations", set.len()),
        },
        study.sampler.kind(),
        match shard {
            Some(s) => format!(
                ", shard {}/{} (rows {}..{})",
                s.index, s.count, rows.start, rows.end
            ),
            None => String::new(),
        },
        study.robot.name,
        study.mode.name(),
        job.threads,
        if job.threads == 1 { "" } else { "s" },
        job.output_folder().display()
    )
}

/// "estimated: 201 rows, 330 kB of CSV, 1.2 MB of HDF5, 0.0 s on the avx512 kernels" (the
/// batch kernels' path of this process, see [`crate::linalg::dispatch`]).
pub fn estimate(job: &MapJob, estimate: &Estimate) -> String {
    let mut sizes = Vec::new();
    if job.csv {
        sizes.push(format!("{} of CSV", size(estimate.bytes)));
    }
    if job.hdf5.is_some() {
        sizes.push(format!("{} of HDF5", size(estimate.hdf5_bytes)));
    }
    if sizes.is_empty() {
        sizes.push("no map file (formats = [], the summary only)".into());
    }
    format!(
        "estimated: {} rows, {}, {} on the {} kernels",
        estimate.rows,
        sizes.join(", "),
        duration(estimate.seconds),
        crate::linalg::dispatch::chosen().name()
    )
}

/// "disk: needs about 170 MB at its peak; 40.2 GB free in output": the space a run needs
/// (the CSV, and twice the HDF5 map while its segments are joined) against what the disk
/// has where it writes.
pub fn disk(job: &MapJob, estimate: &Estimate) -> String {
    let needed = size(estimate.space_needed(1.0));
    match free_space(&job.output_folder()) {
        Ok((probe, free)) => {
            let verdict = if !fits(estimate.space_needed(1.0), free) {
                ": it does not fit"
            } else {
                ""
            };
            format!(
                "disk: needs about {needed} at its peak; {} free in {}{verdict}",
                size(free),
                probe.display()
            )
        }
        Err(e) => format!("disk: needs about {needed} at its peak; free space unknown ({e})"),
    }
}

/// The options that name a run's folder again: ` --output DIR` and ` --shard i/N`.
fn same_run(output: Option<&Path>, shard: Option<Shard>) -> String {
    let output = output
        .map(|o| format!(" --output {}", o.display()))
        .unwrap_or_default();
    let shard = shard
        .map(|s| format!(" --shard {}/{}", s.index, s.count))
        .unwrap_or_default();
    output + &shard
}

/// How a stopped run (`done` of `total` rows) continues; a run stopped with every row
/// written was joining its HDF5 segments into map.h5.
pub fn stopped(
    study: &Path,
    output: Option<&Path>,
    shard: Option<Shard>,
    done: u64,
    total: u64,
) -> String {
    let at = if done == total && total > 0 {
        format!("stopped while joining map.h5, all {total} rows written")
    } else {
        format!("stopped after {done} of {total} rows")
    };
    format!(
        "{at}; continue with: hexamap map {} --resume{}",
        study.display(),
        same_run(output, shard)
    )
}

/// "done in 1.20 s (167 rows/s)", and how many rows were left when a resumed run
/// evaluated fewer than `total`.
pub fn done(rows_evaluated: u64, total: u64, seconds: f64) -> String {
    format!(
        "done in {seconds:.2} s ({:.0} rows/s{})",
        rows_evaluated as f64 / seconds,
        if rows_evaluated < total {
            format!(", the {rows_evaluated} rows left")
        } else {
            String::new()
        }
    )
}

/// What to do once a shard is done: merge when every shard is.
pub fn shard_done(shard: Shard, study: &Path, output: Option<&Path>) -> String {
    format!(
        "shard {}/{} done; when every shard is, join them with: hexamap merge {}{}",
        shard.index,
        shard.count,
        study.display(),
        same_run(output, None)
    )
}

/// The headline figures of a map's summary.json, one `key value` line each, then where
/// the others are.
pub fn map_headline(summary: &Value) -> String {
    const KEYS: [&str; 13] = [
        "poses",
        "positions",
        "reachable",
        "positions_fully_reachable",
        "in_band",
        "in_band_t",
        "in_band_r",
        "global_conditioning_index",
        "workspace_volume_m3",
        "workspace_area_m2",
        "workspace_length_m",
        "dexterous_workspace_volume_m3",
        "det_jx_sign_change_edges",
    ];
    let mut text = key_lines(summary, &KEYS, 28);
    text.push_str("(every per-DOF extreme and where it occurs: summary.json)\n");
    text
}

/// "atlas NAME: 1000000 nodes (grid 100 x 100 x 100), robot paper (elbow-out), 2 threads
/// -> FOLDER".
pub fn atlas_banner(study: &Study, options: &AtlasOptions) -> String {
    let shape = match &study.sampler {
        crate::sampling::Sampler::Grid(g) => format!(
            "grid {}",
            g.shape()
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" x ")
        ),
        other => format!("{} sampler", other.kind()),
    };
    let threads = options
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    format!(
        "atlas {}: {} nodes ({shape}), robot {} ({}), {threads} thread{} -> {}",
        study.name,
        study.sampler.len(),
        study.robot.name,
        study.mode.name(),
        if threads == 1 { "" } else { "s" },
        options.folder_of(study).display()
    )
}

/// "estimated: 2970000 edges, about 1200 crossings and 310 near-singular nodes, 1.1 MB
/// of files, 3.2 s"; "exactly" where every node was sampled.
pub fn atlas_estimate(estimate: &AtlasEstimate) -> String {
    let about = if estimate.exact { "exactly" } else { "about" };
    format!(
        "estimated: {} edges, {about} {} crossings and {} near-singular nodes, {} of files, {}",
        estimate.edges,
        estimate.crossings,
        estimate.band_nodes,
        size(estimate.space_needed()),
        duration(estimate.seconds),
    )
}

/// "memory: needs about 30 MB at its peak; may use 11.2 GB (half the available)".
pub fn atlas_memory(estimate: &AtlasEstimate) -> String {
    let limit = crate::run::atlas::memory_limit();
    let verdict = if estimate.memory > limit {
        ": it does not fit"
    } else {
        ""
    };
    format!(
        "memory: needs about {} at its peak (node values and crossings); may use {} (half the available){verdict}",
        size(estimate.memory),
        size(limit)
    )
}

/// "disk: needs about 1.1 MB; 40.2 GB free in output".
pub fn atlas_disk(study: &Study, options: &AtlasOptions, estimate: &AtlasEstimate) -> String {
    let needed = size(estimate.space_needed());
    match free_space(&options.folder_of(study)) {
        Ok((probe, free)) => {
            let verdict = if fits(estimate.space_needed(), free) {
                ""
            } else {
                ": it does not fit"
            };
            format!(
                "disk: needs about {needed}; {} free in {}{verdict}",
                size(free),
                probe.display()
            )
        }
        Err(e) => format!("disk: needs about {needed}; free space unknown ({e})"),
    }
}

/// The headline figures of an atlas's summary, one `key value` line each.
pub fn atlas_headline(summary: &Value) -> String {
    const KEYS: [&str; 6] = [
        "nodes",
        "reachable_nodes",
        "edges_examined",
        "crossings",
        "per_type",
        "near_singular",
    ];
    key_lines(summary, &KEYS, 16)
}

/// Warnings about a finished atlas (printed even when quiet): points that did not reach
/// the tolerance.
pub fn atlas_warnings(summary: &Value) -> Vec<String> {
    let crossings = summary["crossings"].as_u64().unwrap_or(0);
    match summary["not_converged"].as_u64() {
        Some(n) if n > 0 => vec![format!(
            "{n} of {crossings} atlas points did not reach the tolerance (`converged` = 0 in atlas.csv), each its last bracket's estimate: a pose out of reach inside the edge's bracket, or a tolerance finer than floating point resolves along the edge (then a coarser `[atlas] tolerance_mm` or `tolerance_deg`, or shorter edges, help)"
        )],
        _ => Vec::new(),
    }
}

/// `key value` lines of the `keys` in `summary` that it has, keys padded to `width`.
fn key_lines(summary: &Value, keys: &[&str], width: usize) -> String {
    keys.iter()
        .filter_map(|key| {
            summary
                .get(key)
                .map(|value| format!("{key:<width$} {value}\n"))
        })
        .collect()
}

/// The lines about the pictures and report of a run: notes on what was not drawn or was
/// assumed, then each file written.
pub fn pictures(pictures: &RunPictures) -> Vec<String> {
    let notes = pictures.notes.iter().map(|note| format!("note: {note}"));
    let files = pictures
        .pictures
        .iter()
        .map(|picture| picture.path.as_path())
        .chain(pictures.report.as_deref())
        .map(|path| format!("wrote {}", path.display()));
    notes.chain(files).collect()
}

/// The figures of the paper's Fig. 3: the force ellipsoid's semi-axes at each drawn point,
/// where det_jx_n changes sign, and the scale of the ellipsoids.
pub fn fig3(data: &Figure3Data) -> String {
    let mut text = String::new();
    for snapshot in &data.snapshots {
        let e = &snapshot.ellipsoid.semi_axes;
        text += &format!(
            "s = {:.3} mm: fe_min {:.6}, fe_mid {:.6}, fe_max {:.6} (N per N·m)\n",
            snapshot.s_mm, e[0], e[1], e[2]
        );
    }
    for s in data.parallel_singularities() {
        text += &format!("det_jx_n changes sign at s = {s:.3} mm (type II)\n");
    }
    text + &data.scale_text() + "\n"
}

/// "design NAME: 6 variables, maximise gci and workspace_mm under 4 constraints, nsga2,
/// 40 a generation x 50 generations, task of 1,125 poses -> FOLDER".
pub fn design_banner(study: &DesignStudy) -> String {
    let per_row = study
        .task
        .orientations
        .as_ref()
        .map_or(1, |o| o.len() as u64);
    let objectives: Vec<String> = study.objectives.iter().map(|o| o.describe()).collect();
    let generations = crate::run::design::generations(study);
    format!(
        "design {}: {} variables, {} under {} constraints; {} ({} a generation x {} generations, seed {}); task of {} poses ({} sampler{}) -> {}",
        study.name,
        study.variables.len(),
        objectives.join(" and "),
        study.bounds.len() + study.relations.len(),
        study.search.method.name(),
        study.search.population,
        generations,
        study.search.seed,
        study.task.sampler.len() * per_row,
        study.task.sampler.kind(),
        if per_row > 1 {
            format!(", {per_row} orientations a position")
        } else {
            String::new()
        },
        study.folder.display()
    )
}

/// "estimate: 2,000 designs at 25 ms each on 2 threads (from 4): about 50 s".
pub fn design_estimate(study: &DesignStudy, estimate: &DesignEstimate) -> String {
    let workspace = if study.workspace.is_some() {
        " (with the regular workspace's bisection)"
    } else {
        ""
    };
    format!(
        "estimate: {} designs at {:.1} ms each{workspace} on {} thread{} (timed on {} candidates of the first generation): about {}",
        estimate.evaluations,
        1e3 * estimate.sample_seconds / estimate.sample.max(1) as f64 * estimate.threads as f64,
        estimate.threads,
        if estimate.threads == 1 { "" } else { "s" },
        estimate.sample,
        duration(estimate.seconds)
    )
}

/// "generation 3/50, best gci 0.41 (feasible), 37 % feasible" for the progress line.
pub fn design_progress(study: &DesignStudy, at: &DesignProgress) -> String {
    let best = match at.best {
        Some((value, feasible)) => format!(
            "best {} {value:.6} ({})",
            study.objectives[0].quantity.name(),
            if feasible {
                "feasible"
            } else {
                "none feasible yet"
            }
        ),
        None => "no design yet".into(),
    };
    format!(
        "generation {}/{}, {best}, {:.0} % feasible",
        at.generation,
        at.generations,
        100.0 * at.feasible as f64 / at.evaluations.max(1) as f64
    )
}

/// How to go on after a stop.
pub fn design_stopped(study: &Path, evaluated: usize) -> String {
    format!(
        "stopped after {evaluated} designs (the last whole generation is checkpointed): continue with `hexamap design {} --resume`",
        study.display()
    )
}

/// The best design's figures (and the front's size), one line each.
pub fn design_headline(study: &DesignStudy, outcome: &DesignOutcome) -> String {
    let mut text = String::new();
    let quantities = crate::run::design::figures(study);
    let feasible = outcome.records.iter().filter(|r| r.feasible()).count();
    text.push_str(&format!(
        "{} designs evaluated, {feasible} feasible\n",
        outcome.records.len()
    ));
    if let Some(b) = outcome.best {
        let r = &outcome.records[b];
        let variables: Vec<String> = study
            .variables
            .iter()
            .zip(&r.values)
            .map(|(v, x)| format!("{} = {x}", v.name))
            .collect();
        let figures: Vec<String> = quantities
            .iter()
            .zip(&r.evaluation.figures)
            .map(|(q, x)| format!("{} = {x}", q.name()))
            .collect();
        text.push_str(&format!(
            "best: design {} (generation {}): {}\n      {}\n",
            b + 1,
            r.generation,
            variables.join(", "),
            figures.join(", ")
        ));
    }
    if study.objectives.len() > 1 {
        text.push_str(&format!(
            "Pareto front: {} designs (pareto.csv, pareto-001.toml ...)\n",
            outcome.pareto.len()
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stopped_run_continues_with_its_own_folder_and_shard() {
        let shard = Shard { index: 2, count: 8 };
        assert_eq!(
            stopped(
                Path::new("s.toml"),
                Some(Path::new("out")),
                Some(shard),
                10,
                40
            ),
            "stopped after 10 of 40 rows; continue with: hexamap map s.toml --resume --output out --shard 2/8"
        );
        assert_eq!(
            stopped(Path::new("s.toml"), None, None, 40, 40),
            "stopped while joining map.h5, all 40 rows written; continue with: hexamap map s.toml --resume"
        );
        assert_eq!(
            shard_done(shard, Path::new("s.toml"), None),
            "shard 2/8 done; when every shard is, join them with: hexamap merge s.toml"
        );
    }

    #[test]
    fn a_resumed_run_says_how_many_rows_it_evaluated() {
        assert_eq!(
            done(50, 100, 2.0),
            "done in 2.00 s (25 rows/s, the 50 rows left)"
        );
        assert_eq!(done(100, 100, 2.0), "done in 2.00 s (50 rows/s)");
    }

    #[test]
    fn headlines_show_the_keys_the_summary_has_in_order() {
        let summary = serde_json::json!({"reachable": 3, "poses": 4, "other": 1});
        assert_eq!(
            map_headline(&summary),
            format!(
                "{:<28} 4\n{:<28} 3\n(every per-DOF extreme and where it occurs: summary.json)\n",
                "poses", "reachable"
            )
        );
        assert_eq!(
            atlas_headline(&serde_json::json!({"crossings": 2})),
            format!("{:<16} 2\n", "crossings")
        );
    }

    #[test]
    fn the_notes_come_before_the_files_and_the_report_last() {
        let pictures = RunPictures {
            pictures: vec![crate::plot::Picture {
                path: "out/cond.png".into(),
                caption: String::new(),
            }],
            report: Some("out/report.html".into()),
            notes: vec!["no slice".into()],
        };
        assert_eq!(
            super::pictures(&pictures),
            [
                "note: no slice",
                "wrote out/cond.png",
                "wrote out/report.html"
            ]
        );
    }
}
