//! Pictures of a finished design run (`hexamap design`), read from its files only:
//! `designs.csv` (one row per evaluated candidate) and `design-summary.json` (the
//! objectives, the best design, the start), read by [`DesignRun::read`].
//!
//! - the convergence and the Pareto front (several objectives): [`super::design_charts`];
//! - the variables in parallel coordinates, the best robot at its task, and
//!   `run_pictures`, which draws them all: [`super::design_views`];
//! - `design-report.html`: [`super::design_report`].
//!
//! Objectives are shown as the study states them: a maximised quantity as its column's
//! value, not negated.

use super::{PlotError, Size};
use plotters::style::RGBColor;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// File names (without extension) of the design pictures: `Job::Design` writes
/// `design-*.png` and `design-*.svg`.
pub const CONVERGENCE_PICTURE: &str = "design-convergence";
pub const PARETO_PICTURE: &str = "design-pareto";
pub const VARIABLES_PICTURE: &str = "design-variables";
pub const ROBOT_PICTURE: &str = "design-robot";
/// The report's file name.
pub const REPORT: &str = "design-report.html";

/// Default sizes.
pub const CONVERGENCE_SIZE: Size = Size {
    width: 1000,
    height: 700,
};
pub const PARETO_SIZE: Size = Size {
    width: 900,
    height: 700,
};
pub const VARIABLES_SIZE: Size = Size {
    width: 1100,
    height: 600,
};
pub const ROBOT_SIZE: Size = Size {
    width: 1200,
    height: 650,
};

/// Colours shared by the pictures: the front, the start, the best, the other designs.
pub const FRONT: RGBColor = RGBColor(214, 39, 40);
pub const START: RGBColor = RGBColor(31, 119, 180);
pub const BEST: RGBColor = RGBColor(20, 110, 40);
pub const FEASIBLE: RGBColor = RGBColor(140, 140, 140);
pub const INFEASIBLE: RGBColor = RGBColor(215, 215, 215);

/// One row of `designs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRow {
    /// The design's number (from 1, in evaluation order).
    pub design: usize,
    pub generation: usize,
    /// The variables, in [`DesignRun::variables`] order (NaN for an empty cell).
    pub variables: Vec<f64>,
    /// The figures, in [`DesignRun::figures`] order (NaN where not evaluated).
    pub figures: Vec<f64>,
    pub violation: f64,
    pub feasible: bool,
    pub pareto: bool,
    /// Why the candidate was not evaluated (empty if it was).
    pub why: String,
    /// Every cell as written, in the file's column order.
    pub cells: Vec<String>,
}

/// One objective: its `designs.csv` column and whether it is maximised.
#[derive(Debug, Clone, PartialEq)]
pub struct RunObjective {
    pub column: String,
    pub maximise: bool,
}

impl RunObjective {
    /// Whether `a` is better than `b`.
    pub fn better(&self, a: f64, b: f64) -> bool {
        if self.maximise { a > b } else { a < b }
    }

    /// "gci (1)": the column and its units.
    pub fn quantity(&self) -> String {
        format!("{} ({})", self.column, units_of_column(&self.column))
    }

    /// "maximise gci", as the summary states it.
    pub fn describe(&self) -> String {
        let verb = if self.maximise {
            "maximise"
        } else {
            "minimise"
        };
        format!("{verb} {}", self.column)
    }

    /// "gci (1), maximised": an axis label.
    pub fn label(&self) -> String {
        format!(
            "{} ({}), {}",
            self.column,
            units_of_column(&self.column),
            if self.maximise {
                "maximised"
            } else {
                "minimised"
            }
        )
    }
}

/// The files of a finished design run, as the pictures read them.
#[derive(Debug, Clone)]
pub struct DesignRun {
    pub folder: PathBuf,
    /// The header of `designs.csv`.
    pub columns: Vec<String>,
    /// The variables' columns (robot-file keys, `workspace.z_mm`).
    pub variables: Vec<String>,
    /// The figures' columns (`gci`, `workspace_mm`, `max(cond_max)`, ...).
    pub figures: Vec<String>,
    pub rows: Vec<DesignRow>,
    /// `design-summary.json`.
    pub summary: Value,
    pub objectives: Vec<RunObjective>,
    /// The best design's number (`best.design` of the summary).
    pub best: Option<usize>,
    /// The start design's number: 1 when the summary has `start`.
    pub start: Option<usize>,
}

/// The units of a `designs.csv` column, by its name: `_mm`, `_deg`, `_kg` suffixes, a map
/// column's inside `max(…)`, else "1".
pub fn units_of_column(name: &str) -> &'static str {
    let inner = name
        .split_once('(')
        .and_then(|(_, rest)| rest.strip_suffix(')'))
        .unwrap_or(name);
    if inner.ends_with("_mm") {
        "mm"
    } else if inner.ends_with("_deg") {
        "deg"
    } else if inner.ends_with("_kg") {
        "kg"
    } else {
        match crate::output::columns::units_of(inner) {
            "" => "1",
            units => units,
        }
    }
}

/// Reads a JSON file; errors name it.
pub fn read_json(path: &Path) -> Result<Value, PlotError> {
    let text = std::fs::read_to_string(path).map_err(|source| PlotError::Io {
        path: path.into(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| PlotError::Input {
        path: path.into(),
        message: format!("not valid JSON: {e}"),
    })
}

/// A CSV file as its header and its rows of cells; errors name the file and the line.
pub fn read_csv_cells(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>), PlotError> {
    let input = |message: String| PlotError::Input {
        path: path.into(),
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| match e.into_kind() {
            csv::ErrorKind::Io(source) => PlotError::Io {
                path: path.into(),
                source,
            },
            other => input(format!("{other:?}")),
        })?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| input(format!("reading the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(|e| input(format!("line {}: {e}", k + 2)))?;
        rows.push(record.iter().map(str::to_string).collect());
    }
    Ok((header, rows))
}

/// The variables' names: the keys of the summary's designs (the start, the best, the
/// front); none when it has no design.
fn variable_names(summary: &Value) -> Vec<String> {
    let mut known: Vec<String> = Vec::new();
    let mut add_keys = |v: &Value| {
        if let Some(object) = v.as_object() {
            known.extend(object.keys().cloned());
        }
    };
    add_keys(&summary["start"]);
    add_keys(&summary["best"]["variables"]);
    for design in summary["pareto"].as_array().into_iter().flatten() {
        add_keys(&design["variables"]);
    }
    known
}

/// The summary's `objectives` ("maximise gci"), each a column of `figures`.
fn objectives_of(
    summary: &Value,
    figures: &[String],
    summary_path: &Path,
) -> Result<Vec<RunObjective>, PlotError> {
    let mut objectives = Vec::new();
    for text in summary["objectives"].as_array().into_iter().flatten() {
        let text = text.as_str().unwrap_or_default();
        let parsed = match text.split_once(' ') {
            Some(("maximise", column)) => Some((column, true)),
            Some(("minimise", column)) => Some((column, false)),
            _ => None,
        };
        match parsed {
            Some((column, maximise)) if figures.iter().any(|f| f == column) => {
                objectives.push(RunObjective {
                    column: column.to_string(),
                    maximise,
                })
            }
            _ => {
                return Err(PlotError::Input {
                    path: summary_path.into(),
                    message: format!(
                        "objective \"{text}\" is not \"maximise <column>\" or \"minimise <column>\" of a designs.csv figure ({})",
                        figures.join(", ")
                    ),
                });
            }
        }
    }
    if objectives.is_empty() {
        return Err(PlotError::Input {
                path: summary_path.into(),
                message: "no `objectives`: a design-summary.json (from `hexamap design`) lists them, e.g. [\"maximise gci\"]".into(),
            });
    }
    Ok(objectives)
}

impl DesignRun {
    /// Reads `designs.csv` and `design-summary.json` of the design run in `folder`.
    pub fn read(folder: &Path) -> Result<DesignRun, PlotError> {
        let summary_path = folder.join("design-summary.json");
        let summary = read_json(&summary_path)?;
        let path = folder.join("designs.csv");
        let (columns, cells) = read_csv_cells(&path)?;
        let input = |message: String| PlotError::Input {
            path: path.clone(),
            message,
        };
        let find = |name: &str| {
            columns.iter().position(|c| c == name).ok_or_else(|| {
                input(format!(
                    "no column `{name}`: a designs.csv (from `hexamap design`) has design, generation, the variables, the figures, violation, feasible, pareto and why"
                ))
            })
        };
        let (design_col, generation_col) = (find("design")?, find("generation")?);
        let (violation_col, feasible_col) = (find("violation")?, find("feasible")?);
        let (pareto_col, why_col) = (find("pareto")?, find("why")?);
        let known = variable_names(&summary);
        let middle = generation_col + 1..violation_col;
        let (mut variable_cols, mut figure_cols) = (Vec::new(), Vec::new());
        for k in middle {
            let name = &columns[k];
            let is_variable = if known.is_empty() {
                name.contains('.')
            } else {
                known.contains(name)
            };
            if is_variable {
                variable_cols.push(k)
            } else {
                figure_cols.push(k)
            }
        }
        let mut rows = Vec::with_capacity(cells.len());
        for (k, row) in cells.into_iter().enumerate() {
            let line = k + 2;
            let cell = |c: usize| row.get(c).map_or("", |s| s.trim());
            let number = |c: usize| -> Result<f64, PlotError> {
                match cell(c) {
                    "" => Ok(f64::NAN),
                    text => text.parse::<f64>().map_err(|_| {
                        input(format!(
                            "line {line}, column `{}`: '{text}' is not a number",
                            columns[c]
                        ))
                    }),
                }
            };
            let count = |c: usize| -> Result<usize, PlotError> {
                cell(c).parse::<usize>().map_err(|_| {
                    input(format!(
                        "line {line}, column `{}`: '{}' is not a whole number",
                        columns[c],
                        cell(c)
                    ))
                })
            };
            rows.push(DesignRow {
                design: count(design_col)?,
                generation: count(generation_col)?,
                variables: variable_cols
                    .iter()
                    .map(|&c| number(c))
                    .collect::<Result<_, _>>()?,
                figures: figure_cols
                    .iter()
                    .map(|&c| number(c))
                    .collect::<Result<_, _>>()?,
                violation: number(violation_col)?,
                feasible: cell(feasible_col) == "1",
                pareto: cell(pareto_col) == "1",
                why: cell(why_col).to_string(),
                cells: row.clone(),
            });
        }
        let figures: Vec<String> = figure_cols.iter().map(|&c| columns[c].clone()).collect();
        let objectives = objectives_of(&summary, &figures, &summary_path)?;
        Ok(DesignRun {
            folder: folder.into(),
            variables: variable_cols.iter().map(|&c| columns[c].clone()).collect(),
            figures,
            columns,
            rows,
            best: summary["best"]["design"].as_u64().map(|d| d as usize),
            start: summary.get("start").map(|_| 1),
            objectives,
            summary,
        })
    }

    /// The row of design number `design`.
    pub fn row(&self, design: usize) -> Option<&DesignRow> {
        self.rows
            .get(design.wrapping_sub(1))
            .filter(|r| r.design == design)
            .or_else(|| self.rows.iter().find(|r| r.design == design))
    }

    /// The index of a figure column.
    pub fn figure(&self, name: &str) -> Option<usize> {
        self.figures.iter().position(|f| f == name)
    }

    /// The value of objective `k` of a row.
    pub fn objective(&self, row: &DesignRow, k: usize) -> f64 {
        self.figure(&self.objectives[k].column)
            .map_or(f64::NAN, |i| row.figures[i])
    }

    /// The last generation.
    pub fn generations(&self) -> usize {
        self.rows.iter().map(|r| r.generation).max().unwrap_or(0)
    }

    /// Per generation (1 ..): the best first objective so far among the feasible designs
    /// (`None` before the first), and the feasible share of that generation's designs.
    pub fn convergence(&self) -> Vec<(usize, Option<f64>, f64)> {
        let objective = &self.objectives[0];
        let generations = self.generations();
        let mut counts = vec![(0usize, 0usize); generations + 1];
        let mut best_in = vec![None::<f64>; generations + 1];
        for row in &self.rows {
            let g = row.generation;
            counts[g].0 += 1;
            let value = self.objective(row, 0);
            if row.feasible && value.is_finite() {
                counts[g].1 += 1;
                if best_in[g].is_none_or(|b| objective.better(value, b)) {
                    best_in[g] = Some(value);
                }
            }
        }
        let mut best: Option<f64> = None;
        (1..=generations)
            .map(|g| {
                if let Some(v) = best_in[g]
                    && best.is_none_or(|b| objective.better(v, b))
                {
                    best = Some(v);
                }
                let (all, feasible) = counts[g];
                let share = if all == 0 {
                    0.0
                } else {
                    feasible as f64 / all as f64
                };
                (g, best, share)
            })
            .collect()
    }

    /// The front's designs (`pareto` = 1) with both objectives, as (first, second)
    /// objective points sorted by the first.
    pub fn front(&self) -> Vec<(f64, f64)> {
        let mut points: Vec<(f64, f64)> = self
            .rows
            .iter()
            .filter(|r| r.pareto)
            .map(|r| (self.objective(r, 0), self.objective(r, 1)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "design,generation,a.x_mm,b.y,gci,f_mm,violation,feasible,pareto,why
1,1,1.0,2.0,0.1,50.0,3.5,0,0,
2,1,1.5,2.5,0.2,60.0,0.0,1,1,
3,2,,,,,10.0,0,0,breaks a.x_mm >= 2
4,2,2.0,3.0,0.3,70.0,0.0,1,1,
5,3,2.5,3.5,0.25,40.0,0.0,1,0,
6,3,3.0,4.0,0.5,90.0,1.0,0,0,
";

    fn folder(tag: &str, summary: &Value) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "hexamap-plot-design-unit-{}-{tag}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("designs.csv"), CSV).unwrap();
        std::fs::write(dir.join("design-summary.json"), summary.to_string()).unwrap();
        dir
    }

    #[test]
    fn units_come_from_the_column_names() {
        assert_eq!(units_of_column("gci"), "1");
        assert_eq!(units_of_column("workspace_mm"), "mm");
        assert_eq!(units_of_column("moving_mass_kg"), "kg");
        assert_eq!(units_of_column("hexa.l_mm"), "mm");
        assert_eq!(units_of_column("max(cond_max)"), "1");
    }

    #[test]
    fn a_run_reads_as_variables_figures_convergence_and_front() {
        let summary = serde_json::json!({
            "study": "unit",
            "objectives": ["maximise gci", "minimise f_mm"],
            "start": {"a.x_mm": 1.0, "b.y": 2.0},
            "best": {"design": 4, "variables": {"a.x_mm": 2.0, "b.y": 3.0}},
        });
        let run = DesignRun::read(&folder("read", &summary)).unwrap();
        assert_eq!(run.variables, ["a.x_mm", "b.y"]);
        assert_eq!(run.figures, ["gci", "f_mm"]);
        assert_eq!((run.best, run.start), (Some(4), Some(1)));
        let third = run.row(3).unwrap();
        assert!(third.variables[0].is_nan() && !third.feasible);
        assert_eq!(third.why, "breaks a.x_mm >= 2");
        assert_eq!(run.row(4).unwrap().cells[4], "0.3");
        // Generation 1: best feasible 0.2 of 2 designs (1 feasible); 2: 0.3; 3: 0.25 is
        // no better and the 0.5 is infeasible.
        assert_eq!(
            run.convergence(),
            [
                (1, Some(0.2), 0.5),
                (2, Some(0.3), 0.5),
                (3, Some(0.3), 0.5)
            ]
        );
        assert_eq!(run.front(), [(0.2, 60.0), (0.3, 70.0)]);
        assert_eq!(run.objectives[1].label(), "f_mm (mm), minimised");
        assert!(run.objectives[1].better(40.0, 50.0));
    }

    #[test]
    fn without_designs_in_the_summary_variables_are_the_dotted_columns() {
        let summary = serde_json::json!({"objectives": ["minimise f_mm"]});
        let run = DesignRun::read(&folder("dotted", &summary)).unwrap();
        assert_eq!(run.variables, ["a.x_mm", "b.y"]);
        assert_eq!(run.figures, ["gci", "f_mm"]);
        assert_eq!((run.best, run.start), (None, None));
        assert_eq!(run.convergence()[2], (3, Some(40.0), 0.5));
    }

    #[test]
    fn an_objective_that_is_no_figure_is_named() {
        let summary = serde_json::json!({"objectives": ["maximise nothing"]});
        let error = DesignRun::read(&folder("bad", &summary))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("\"maximise nothing\"") && error.contains("gci, f_mm"),
            "{error}"
        );
        let summary = serde_json::json!({});
        let error = DesignRun::read(&folder("none", &summary))
            .unwrap_err()
            .to_string();
        assert!(error.contains("no `objectives`"), "{error}");
    }
}
