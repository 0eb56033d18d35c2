//! `design-report.html`: a design run on one self-contained page, like the map, atlas and
//! dynamics reports ([`super::report`]): the study, its objectives and constraints, the
//! best design beside the start, the Pareto front, the pictures and the files.

use super::design::{DesignRun, read_csv_cells, units_of_column};
use super::report::{escape, page_start, picture_html, summary_rows};
use super::{Picture, PlotError};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The summary keys shown in their own sections, not in the summary table.
const SHOWN_APART: [&str; 5] = ["best", "pareto", "start", "objectives", "constraints"];

/// What a file of a design run holds, by its name; `None` for a name the run does not
/// write.
pub fn file_description(name: &str, pictures: &[Picture]) -> Option<String> {
    let text = match name {
        "designs.csv" => {
            "every evaluated candidate: its number, generation, variables and figures, its violation, whether it is feasible and on the Pareto front, and why it was not evaluated"
        }
        "designs.h5" => "the table of designs.csv in HDF5",
        "pareto.csv" => "the rows of designs.csv on the Pareto front",
        "best.toml" => {
            "the best design as a robot file, which `hexamap map` and `hexamap robot show` load"
        }
        "best-task.toml" => {
            "a map study of the task with best.toml: `hexamap map` on it gives the best design's task figures"
        }
        "best-workspace.toml" => "a map study of the best design's regular workspace",
        "design-summary.json" => {
            "the objectives, the constraints, the counts, the best design, the start and the front"
        }
        "design-study.toml" => "the design study's text, as run",
        "design-report.html" => "this page",
        _ => {
            if let Some(p) = pictures
                .iter()
                .find(|p| p.path.file_name().is_some_and(|n| n == name))
            {
                return Some(format!("picture: {}", p.caption));
            }
            let number = name
                .strip_prefix("pareto-")
                .and_then(|rest| rest.strip_suffix(".toml"))?;
            return Some(format!(
                "the robot file of the front's design in row {} of pareto.csv",
                number.trim_start_matches('0')
            ));
        }
    };
    Some(text.to_string())
}

/// The cells of a table row as HTML.
fn row_html(html: &mut String, tag: &str, cells: &[String]) {
    html.push_str("<tr>");
    for cell in cells {
        let _ = write!(html, "<{tag}>{}</{tag}>", escape(cell));
    }
    html.push_str("</tr>\n");
}

/// A list of the summary's strings under `key`, or "none".
fn list_html(html: &mut String, heading: &str, items: &serde_json::Value) {
    let _ = writeln!(html, "<h2>{heading}</h2>\n<ul>");
    let items: Vec<&str> = items
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|v| v.as_str())
        .collect();
    if items.is_empty() {
        html.push_str("<li>none</li>\n");
    }
    for item in items {
        let _ = writeln!(html, "<li><code>{}</code></li>", escape(item));
    }
    html.push_str("</ul>\n");
}

/// The table of the best design beside the start: every variable and figure as written
/// in designs.csv.
fn best_table(html: &mut String, run: &DesignRun) {
    let best = run.best.and_then(|d| run.row(d));
    let start = run.start.and_then(|d| run.row(d));
    let mut header = vec!["column".to_string(), "units".to_string()];
    if start.is_some() {
        header.push("start (design 1)".into());
    }
    match best {
        Some(b) => header.push(format!("best (design {})", b.design)),
        None => {
            html.push_str("<p>No feasible design: there is no best design.</p>\n");
            if start.is_none() {
                return;
            }
        }
    }
    html.push_str("<table>\n");
    row_html(html, "th", &header);
    let names = run
        .variables
        .iter()
        .chain(&run.figures)
        .map(String::as_str)
        .chain(["violation", "feasible", "why"]);
    for name in names {
        let Some(c) = run.columns.iter().position(|h| h == name) else {
            continue;
        };
        let units = if ["violation", "feasible", "why"].contains(&name) {
            ""
        } else {
            units_of_column(name)
        };
        let mut cells = vec![name.to_string(), units.to_string()];
        for row in [start, best].into_iter().flatten() {
            cells.push(row.cells.get(c).cloned().unwrap_or_default());
        }
        row_html(html, "td", &cells);
    }
    html.push_str("</table>\n");
}

/// Writes the report of the design run `run` at `path` with its `pictures` and `notes`.
/// Returns `path`.
pub fn write_design_report(
    path: &Path,
    run: &DesignRun,
    title: &str,
    description: Option<&str>,
    pictures: &[Picture],
    notes: &[String],
) -> Result<PathBuf, PlotError> {
    let mut html = page_start(title);
    let _ = writeln!(html, "<h1>{}</h1>", escape(title));
    if let Some(d) = description {
        let _ = writeln!(html, "<p>{}</p>", escape(d));
    }
    let s = &run.summary;
    let number = |key: &str| super::report::value_text(&s[key]);
    let _ = writeln!(
        html,
        "<p>hexamap {} · {} (seed {}): {} designs evaluated in {} generations, {} feasible, in {} s</p>",
        env!("CARGO_PKG_VERSION"),
        escape(&number("method")),
        escape(&number("seed")),
        escape(&number("evaluations")),
        escape(&number("generations")),
        escape(&number("feasible")),
        escape(&number("seconds")),
    );
    list_html(&mut html, "Objectives", &s["objectives"]);
    list_html(&mut html, "Constraints", &s["constraints"]);
    html.push_str("<h2>The best design and the start</h2>\n");
    best_table(&mut html, run);
    let pareto = run.folder.join("pareto.csv");
    if pareto.is_file() {
        let (header, rows) = read_csv_cells(&pareto)?;
        let _ = writeln!(
            html,
            "<h2>The Pareto front (pareto.csv, {} designs)</h2>\n<div style=\"overflow-x: auto\"><table>",
            rows.len()
        );
        row_html(&mut html, "th", &header);
        for row in &rows {
            row_html(&mut html, "td", row);
        }
        html.push_str("</table></div>\n");
    }
    html.push_str("<h2>Pictures</h2>\n");
    for picture in pictures {
        html.push_str(&picture_html(picture)?);
    }
    if !notes.is_empty() {
        html.push_str("<ul>\n");
        for note in notes {
            let _ = writeln!(html, "<li>{}</li>", escape(note));
        }
        html.push_str("</ul>\n");
    }
    files_html(&mut html, &run.folder, pictures)?;
    html.push_str("<h2>Summary</h2>\n<table>\n");
    for (key, text) in summary_rows(s) {
        if !SHOWN_APART.contains(&key.as_str()) {
            row_html(&mut html, "td", &[key, text]);
        }
    }
    html.push_str("</table>\n</body>\n</html>\n");
    std::fs::write(path, html).map_err(|source| PlotError::Io {
        path: path.into(),
        source,
    })?;
    Ok(path.into())
}

/// The files of the run (and the report itself), one line each on what it holds.
fn files_html(html: &mut String, folder: &Path, pictures: &[Picture]) -> Result<(), PlotError> {
    let entries = std::fs::read_dir(folder).map_err(|source| PlotError::Io {
        path: folder.into(),
        source,
    })?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.push(super::design::REPORT.into());
    names.sort();
    names.dedup();
    html.push_str("<h2>Files</h2>\n<table>\n");
    let fronts: Vec<&String> = names
        .iter()
        .filter(|n| n.starts_with("pareto-") && n.ends_with(".toml"))
        .collect();
    for name in &names {
        let is_front = fronts.contains(&name);
        if is_front && fronts.len() > 2 && Some(&name) != fronts.first() {
            continue;
        }
        let Some(text) = file_description(name, pictures) else {
            continue;
        };
        let (shown, text) = match (is_front, fronts.len() > 2) {
            (true, true) => (
                format!("{} … {}", fronts[0], fronts[fronts.len() - 1]),
                "the robot files of the front's designs, in the order of pareto.csv's rows"
                    .to_string(),
            ),
            _ => (name.clone(), text),
        };
        row_html(html, "td", &[shown, text]);
    }
    html.push_str("</table>\n");
    Ok(())
}
