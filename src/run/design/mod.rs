//! `hexamap design` (docs/model.md#design-studies): dimensional synthesis of the Hexa. A
//! search ([`crate::optimise`]) asks a generation of candidate designs, each is judged on
//! the workers ([`evaluate`]: its task map, its regular workspace), the scores go back,
//! and the run checkpoints after every generation, so a stopped run resumes to the same
//! designs as one that ran through. The outputs are written once the budget is spent.
//!
//! Every candidate is a pure function of its values, and a generation's candidates are
//! scored in their order, so the run is bitwise the same for any thread count.

mod evaluate;
mod tables;

pub use evaluate::{Evaluation, evaluate, figures, footprint_mm, moving_mass_kg, workspace_side};
pub use tables::{Designs, Record, csv_text, design_json, table};

use crate::input::design_study::{CYLINDER_POSES, DesignStudy, Quantity, SearchMethod, Shape};
use crate::optimise::{Method, OptimiseError, Score, Search, Variable, better, non_dominated};
use crate::output::folder::{FolderError, Job, OutputFolder};
use crate::output::format::Format;
use crate::output::hdf5::AttributeValue;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The checkpoint of a design run, in its output folder (a name [`Job::Design`] writes).
pub const CHECKPOINT: &str = ".hexamap-design-checkpoint.json";

/// How to run a design study (the command line's choices over the study's).
#[derive(Debug, Clone, Default)]
pub struct DesignOptions {
    pub folder: Option<PathBuf>,
    pub threads: Option<usize>,
    pub force: bool,
    pub resume: bool,
    pub formats: Option<Vec<Format>>,
}

#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    #[error(transparent)]
    Folder(#[from] FolderError),
    #[error("the search cannot start: {0}")]
    Search(#[from] OptimiseError),
    #[error("cannot start {threads} worker threads: {cause}")]
    Pool { threads: usize, cause: String },
    #[error(
        "a stopped design run is in '{folder}' ({CHECKPOINT}): continue it with --resume, or start afresh with --force"
    )]
    Stopped { folder: PathBuf },
    #[error("checkpoint '{path}' cannot be read ({why}): start afresh with --force")]
    Checkpoint { path: PathBuf, why: String },
    #[error(
        "the study changed since checkpoint '{path}' was saved: restore it to resume, or start afresh with --force"
    )]
    StudyChanged { path: PathBuf },
    #[error("cannot write '{path}': {cause}")]
    Write { path: PathBuf, cause: String },
}

/// Where a run is, after each generation.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignProgress {
    pub generation: usize,
    pub generations: usize,
    pub evaluations: usize,
    pub budget: usize,
    /// The first objective of the best design so far (as the study states it: a
    /// maximised quantity is positive), and whether that design is feasible.
    pub best: Option<(f64, bool)>,
    /// Feasible designs among those evaluated.
    pub feasible: usize,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignEnd {
    Complete,
    /// Stopped on request after a generation (or within one, which is then redone):
    /// `--resume` goes on from the checkpoint.
    Stopped,
}

pub struct DesignOutcome {
    pub end: DesignEnd,
    pub records: Vec<Record>,
    /// The best record by the feasibility rules on the first objective.
    pub best: Option<usize>,
    /// The records on the Pareto front of every evaluated design, by first objective.
    pub pareto: Vec<usize>,
    pub files: Vec<PathBuf>,
    pub summary: Value,
    /// Generations the run resumed after (0 when it started afresh).
    pub resumed_after: usize,
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    study_text: String,
    search: Search,
    records: Vec<Record>,
    seconds: f64,
}

/// The generations a study's budget buys.
pub fn generations(study: &DesignStudy) -> usize {
    study.search.evaluations.div_ceil(study.search.population)
}

/// A study's search, afresh.
fn new_search(study: &DesignStudy) -> Result<Search, OptimiseError> {
    let variables = study
        .variables
        .iter()
        .map(|v| Variable {
            low: v.low,
            high: v.high,
            step: v.step,
        })
        .collect();
    let method = match study.search.method {
        SearchMethod::Evolution => Method::Evolution,
        SearchMethod::Nsga2 => Method::Nsga2,
    };
    Search::new(
        method,
        variables,
        study.objectives.len(),
        study.search.population,
        study.search.seed,
        study.start.clone(),
    )
}

/// What the search minimises for `evaluation`: each objective, negated when maximised.
pub fn score(study: &DesignStudy, quantities: &[Quantity], evaluation: &Evaluation) -> Score {
    let objectives = study
        .objectives
        .iter()
        .map(|o| {
            let k = quantities
                .iter()
                .position(|q| *q == o.quantity)
                .expect("a figure");
            let v = evaluation.figures[k];
            if o.maximise { -v } else { v }
        })
        .collect();
    Score {
        objectives,
        violation: evaluation.violation,
    }
}

/// What a run would take, from a sample of its first generation.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignEstimate {
    /// Candidates evaluated for the estimate, and the wall time they took on the pool.
    pub sample: usize,
    pub sample_seconds: f64,
    pub threads: usize,
    /// Task rows (poses, or positions × orientations) a candidate's task map evaluates.
    pub task_poses: u64,
    pub evaluations: usize,
    pub seconds: f64,
}

/// Times a sample of the first generation (its first candidates, the start design among
/// them) on `threads` workers and scales it to the budget.
pub fn estimate(
    study: &DesignStudy,
    threads: Option<usize>,
) -> Result<DesignEstimate, DesignError> {
    let pool = pool(threads)?;
    let mut search = new_search(study)?;
    let asked = search.ask();
    let quantities = figures(study);
    let sample = (2 * pool.current_num_threads()).max(4).min(asked.len());
    let started = Instant::now();
    pool.install(|| {
        asked[..sample]
            .par_iter()
            .for_each(|values| drop(evaluate(study, &quantities, values)))
    });
    let sample_seconds = started.elapsed().as_secs_f64();
    let evaluations = generations(study) * study.search.population;
    let per_row = study
        .task
        .orientations
        .as_ref()
        .map_or(1, |o| o.len() as u64);
    Ok(DesignEstimate {
        sample,
        sample_seconds,
        threads: pool.current_num_threads(),
        task_poses: study.task.sampler.len() * per_row,
        evaluations,
        seconds: sample_seconds / sample as f64 * evaluations as f64,
    })
}

/// The files a finished run of `study` writes into `folder`.
pub fn output_files(study: &DesignStudy, folder: &Path, hdf5: bool) -> Vec<PathBuf> {
    let mut names = vec!["designs.csv"];
    if hdf5 {
        names.push("designs.h5");
    }
    if study.objectives.len() > 1 {
        names.push("pareto.csv");
    }
    names.extend(["best.toml", "best-task.toml"]);
    if figures(study).contains(&Quantity::WorkspaceMm) {
        names.push("best-workspace.toml");
        if study.workspace.is_some_and(|w| w.shape == Shape::Cylinder) {
            names.push(CYLINDER_POSES);
        }
    }
    names.extend(["design-summary.json", "design-study.toml"]);
    names.iter().map(|n| folder.join(n)).collect()
}

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, DesignError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    builder.build().map_err(|e| DesignError::Pool {
        threads: threads.unwrap_or(0),
        cause: e.to_string(),
    })
}

/// Runs `study`: the search to its budget (or until `stop`), checkpointing after every
/// generation, then the outputs. `progress` hears after every generation.
pub fn run(
    study: &DesignStudy,
    options: &DesignOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&DesignProgress),
) -> Result<DesignOutcome, DesignError> {
    let folder = options
        .folder
        .clone()
        .unwrap_or_else(|| study.folder.clone());
    let formats = options.formats.as_ref().unwrap_or(&study.formats);
    let files = output_files(study, &folder, formats.contains(&Format::Hdf5));
    let checkpoint_path = folder.join(CHECKPOINT);
    let resuming = options.resume && checkpoint_path.is_file();
    if !resuming {
        if checkpoint_path.is_file() && !options.force {
            return Err(DesignError::Stopped { folder });
        }
        OutputFolder::refuse_existing(&files, options.force)?;
    }
    let mut out = OutputFolder::new(&folder);
    out.lock()?;
    out.create()?;
    out.lock()?;
    let outcome = run_locked(study, &files, &out, resuming, options, stop, progress);
    out.remove_lock_file();
    outcome
}

fn run_locked(
    study: &DesignStudy,
    files: &[PathBuf],
    out: &OutputFolder,
    resuming: bool,
    options: &DesignOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&DesignProgress),
) -> Result<DesignOutcome, DesignError> {
    let checkpoint_path = out.path().join(CHECKPOINT);
    let (mut search, mut records, seconds_before) = if resuming {
        let c = read_checkpoint(&checkpoint_path)?;
        if c.study_text != study.text {
            return Err(DesignError::StudyChanged {
                path: checkpoint_path,
            });
        }
        (c.search, c.records, c.seconds)
    } else {
        OutputFolder::remove_files(&out.replaced_by(Job::Design, options.force))?;
        (new_search(study)?, Vec::new(), 0.0)
    };
    let resumed_after = search.generation();
    let pool = pool(options.threads)?;
    let quantities = figures(study);
    let started = Instant::now();
    let total = generations(study);
    let seconds = |started: &Instant| seconds_before + started.elapsed().as_secs_f64();
    while search.generation() < total {
        let asked = search.ask();
        let evaluated: Option<Vec<Evaluation>> = pool.install(|| {
            asked
                .par_iter()
                .map(|values| {
                    (!stop.load(Ordering::Relaxed)).then(|| evaluate(study, &quantities, values))
                })
                .collect()
        });
        let Some(evaluated) = evaluated else {
            return Ok(stopped(records, resumed_after));
        };
        let scores: Vec<Score> = evaluated
            .iter()
            .map(|e| score(study, &quantities, e))
            .collect();
        search.tell(&scores);
        let generation = search.generation();
        records.extend(
            asked
                .into_iter()
                .zip(evaluated)
                .map(|(values, evaluation)| Record {
                    generation,
                    values,
                    evaluation,
                }),
        );
        save_checkpoint(
            &checkpoint_path,
            study,
            &search,
            &records,
            seconds(&started),
        )?;
        progress(&where_now(study, &quantities, &records, generation, total));
        if stop.load(Ordering::Relaxed) && generation < total {
            return Ok(stopped(records, resumed_after));
        }
    }
    let seconds = seconds(&started);
    let mut outcome = write_outputs(
        study,
        &quantities,
        records,
        files,
        out.path(),
        seconds,
        options,
    )?;
    OutputFolder::remove_files(&[checkpoint_path])?;
    outcome.resumed_after = resumed_after;
    Ok(outcome)
}

fn stopped(records: Vec<Record>, resumed_after: usize) -> DesignOutcome {
    DesignOutcome {
        end: DesignEnd::Stopped,
        records,
        best: None,
        pareto: Vec::new(),
        files: Vec::new(),
        summary: Value::Null,
        resumed_after,
    }
}

fn read_checkpoint(path: &Path) -> Result<Checkpoint, DesignError> {
    let fail = |why: String| DesignError::Checkpoint {
        path: path.to_path_buf(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| fail(e.to_string()))
}

fn save_checkpoint(
    path: &Path,
    study: &DesignStudy,
    search: &Search,
    records: &[Record],
    seconds: f64,
) -> Result<(), DesignError> {
    let checkpoint = json!({
        "study_text": study.text,
        "search": search,
        "records": records,
        "seconds": seconds,
    });
    let text = serde_json::to_string(&checkpoint).expect("a checkpoint serialises");
    OutputFolder::write_atomically(path, text)?;
    Ok(())
}

fn scores_of(study: &DesignStudy, quantities: &[Quantity], records: &[Record]) -> Vec<Score> {
    records
        .iter()
        .map(|r| score(study, quantities, &r.evaluation))
        .collect()
}

/// The best record by the feasibility rules on the first objective (the earliest of
/// equals).
fn best_of(scores: &[Score]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (k, s) in scores.iter().enumerate() {
        if best.is_none_or(|b| better(s, &scores[b])) {
            best = Some(k);
        }
    }
    best
}

/// The records on the front of all of them, without repeated designs, by first
/// objective (then by record).
fn pareto_of(scores: &[Score], records: &[Record]) -> Vec<usize> {
    let mut front: Vec<usize> = Vec::new();
    for k in non_dominated(scores) {
        if !front
            .iter()
            .any(|&j| records[j].values == records[k].values)
        {
            front.push(k);
        }
    }
    front.sort_by(|&a, &b| {
        let (x, y) = (scores[a].objectives[0], scores[b].objectives[0]);
        x.total_cmp(&y).then(a.cmp(&b))
    });
    front
}

fn where_now(
    study: &DesignStudy,
    quantities: &[Quantity],
    records: &[Record],
    generation: usize,
    generations: usize,
) -> DesignProgress {
    let scores = scores_of(study, quantities, records);
    let best = best_of(&scores).map(|k| {
        let v = scores[k].objectives[0];
        (
            if study.objectives[0].maximise { -v } else { v },
            records[k].feasible(),
        )
    });
    DesignProgress {
        generation,
        generations,
        evaluations: records.len(),
        budget: generations * study.search.population,
        best,
        feasible: records.iter().filter(|r| r.feasible()).count(),
    }
}

/// Writes every output of a finished search (temporary names, then renamed).
fn write_outputs(
    study: &DesignStudy,
    quantities: &[Quantity],
    records: Vec<Record>,
    files: &[PathBuf],
    folder: &Path,
    seconds: f64,
    options: &DesignOptions,
) -> Result<DesignOutcome, DesignError> {
    let scores = scores_of(study, quantities, &records);
    let best = best_of(&scores);
    let pareto = if study.objectives.len() > 1 {
        pareto_of(&scores, &records)
    } else {
        best.into_iter().collect()
    };
    let mut on_front = vec![false; records.len()];
    for &k in &pareto {
        on_front[k] = true;
    }
    let write = |name: &str, text: &str| -> Result<(), DesignError> {
        let path = folder.join(name);
        std::fs::write(OutputFolder::temporary(&path), text).map_err(|e| DesignError::Write {
            path,
            cause: e.to_string(),
        })
    };
    let designs_table = table(study, quantities);
    let count = records.len();
    let mut all = Designs {
        records,
        rows: (0..count).collect(),
        pareto: on_front,
    };
    write("designs.csv", &csv_text(&designs_table, &all))?;
    if files.iter().any(|f| f.ends_with("designs.h5")) {
        let path = folder.join("designs.h5");
        let attributes = [
            ("study_toml", AttributeValue::Text(study.text.clone())),
            (
                "hexamap_version",
                AttributeValue::Text(env!("CARGO_PKG_VERSION").into()),
            ),
            (
                "git_revision",
                AttributeValue::Text(env!("HEXAMAP_GIT_REVISION").into()),
            ),
        ];
        crate::output::hdf5::write_table(
            &OutputFolder::temporary(&path),
            &designs_table,
            &all,
            count,
            &attributes,
        )
        .map_err(|e| DesignError::Write {
            path,
            cause: e.to_string(),
        })?;
    }
    if study.objectives.len() > 1 {
        all.rows = pareto.clone();
        write("pareto.csv", &csv_text(&designs_table, &all))?;
    }
    let records = all.records;
    let mut written: Vec<PathBuf> = files.to_vec();
    written.extend(write_robot_files(
        study, quantities, &records, best, &pareto, folder, &write,
    )?);
    let summary = summary_json(study, quantities, &records, best, &pareto, seconds, options);
    let mut text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    text.push('\n');
    write("design-summary.json", &text)?;
    write("design-study.toml", &study.text)?;
    for file in &written {
        OutputFolder::put_in_place(file)?;
    }
    Ok(DesignOutcome {
        end: DesignEnd::Complete,
        records,
        best,
        pareto,
        files: written,
        summary,
        resumed_after: 0,
    })
}

/// best.toml, best-task.toml, best-workspace.toml and each pareto-NNN.toml (through
/// `write`, under temporary names); returns the Pareto files written.
fn write_robot_files(
    study: &DesignStudy,
    quantities: &[Quantity],
    records: &[Record],
    best: Option<usize>,
    pareto: &[usize],
    folder: &Path,
    write: &dyn Fn(&str, &str) -> Result<(), DesignError>,
) -> Result<Vec<PathBuf>, DesignError> {
    let mut written = Vec::new();
    if let Some(b) = best {
        let robot = robot_file_text(study, quantities, records, b, "the best design")?;
        write("best.toml", &robot)?;
        let head = format!(
            "# hexamap design: the task of {} with its best design (best.toml): `hexamap map` on\n# this file gives the task figures of design-summary.json's best design.\n",
            study.name
        );
        write(
            "best-task.toml",
            &format!(
                "{head}{}\n",
                study.task_text(&records[b].values, Some("best.toml"))
            ),
        )?;
        let side_at = quantities.iter().position(|q| *q == Quantity::WorkspaceMm);
        if let (Some(workspace), Some(k)) = (study.workspace, side_at) {
            let side = records[b].evaluation.figures[k];
            let head = format!(
                "# hexamap design: the regular workspace of {}'s best design (best.toml), {} whose\n# every pose meets the study's constraints.\n",
                study.name,
                match workspace.shape {
                    Shape::Cube => format!("a cube of side {side} mm"),
                    Shape::Cylinder => format!("a cylinder {side} mm wide and high"),
                }
            );
            let side = if side > 0.0 {
                side
            } else {
                workspace.tolerance_mm
            };
            if workspace.shape == Shape::Cylinder {
                write(
                    CYLINDER_POSES,
                    &study.cylinder_poses(&records[b].values, side),
                )?;
            }
            write(
                "best-workspace.toml",
                &format!(
                    "{head}{}\n",
                    study.workspace_text(&records[b].values, side, Some("best.toml"))
                ),
            )?;
        }
    }
    if study.objectives.len() > 1 {
        for (n, &k) in pareto.iter().enumerate() {
            let name = format!("pareto-{:03}.toml", n + 1);
            let what = format!(
                "design {} of the Pareto front (pareto.csv row {})",
                k + 1,
                n + 1
            );
            write(
                &name,
                &robot_file_text(study, quantities, records, k, &what)?,
            )?;
            written.push(folder.join(name));
        }
    }
    Ok(written)
}

/// The robot file of record `k` with a header that says which design it is.
fn robot_file_text(
    study: &DesignStudy,
    quantities: &[Quantity],
    records: &[Record],
    k: usize,
    what: &str,
) -> Result<String, DesignError> {
    let r = &records[k];
    let figures: Vec<String> = quantities
        .iter()
        .zip(&r.evaluation.figures)
        .map(|(q, x)| format!("{} = {x}", q.name()))
        .collect();
    let robot = study
        .robot_file(&r.values)
        .map_err(|e| DesignError::Write {
            path: study.folder.join("best.toml"),
            cause: e.message,
        })?;
    let feasible = if r.feasible() {
        "feasible"
    } else {
        "NOT feasible"
    };
    Ok(format!(
        "# hexamap design {}: {what}, design {} (generation {}), {feasible}.\n# {}\n{robot}",
        study.name,
        k + 1,
        r.generation,
        figures.join(", ")
    ))
}

fn summary_json(
    study: &DesignStudy,
    quantities: &[Quantity],
    records: &[Record],
    best: Option<usize>,
    pareto: &[usize],
    seconds: f64,
    options: &DesignOptions,
) -> Value {
    let design = |k: usize| design_json(study, quantities, records, k);
    let mut summary = json!({
        "study": study.name,
        "method": study.search.method.name(),
        "seed": study.search.seed,
        "population": study.search.population,
        "budget": study.search.evaluations,
        "evaluations": records.len(),
        "generations": records.last().map_or(0, |r| r.generation),
        "feasible": records.iter().filter(|r| r.feasible()).count(),
        "objectives": study.objectives.iter().map(|o| o.describe()).collect::<Vec<_>>(),
        "constraints": study.bounds.iter().map(|b| match (b.at_most, b.at_least) {
            (Some(v), _) => format!("{} <= {v}", b.quantity.name()),
            (_, Some(v)) => format!("{} >= {v}", b.quantity.name()),
            _ => b.quantity.name(),
        }).chain(study.relations.iter().map(|r| r.text.clone())).collect::<Vec<_>>(),
        "task_rows": study.task.sampler.len(),
        "poses_evaluated": records.iter().map(|r| r.evaluation.poses).sum::<u64>(),
        "seconds": seconds,
        "threads": options.threads.unwrap_or_else(rayon::current_num_threads),
        "hexamap_version": env!("CARGO_PKG_VERSION"),
        "git_revision": env!("HEXAMAP_GIT_REVISION"),
    });
    if let Some(start) = &study.start {
        let variables: serde_json::Map<String, Value> = study
            .variables
            .iter()
            .zip(start)
            .map(|(v, &x)| (v.name.clone(), json!(x)))
            .collect();
        summary["start"] = Value::Object(variables);
    }
    if let Some(b) = best {
        summary["best"] = design(b);
    }
    if study.objectives.len() > 1 {
        summary["pareto"] = Value::Array(pareto.iter().map(|&k| design(k)).collect());
    }
    summary
}
