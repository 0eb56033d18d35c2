//! A run's one-page HTML report: its summary figures and its pictures, self-contained
//! (PNG embedded as base64 `data:` URIs, SVG inline, no script, no external reference),
//! so it opens in a browser with no network and can be mailed as one file.

use super::Picture;
use super::PlotError;
use base64::Engine;
use serde_json::Value;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Escapes text for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A JSON value as a short text: numbers in at most 6 significant digits, arrays joined,
/// objects as "(key value, ...)" (one a motor, say) so no JSON syntax reaches the page.
pub(super) fn value_text(value: &Value) -> String {
    match value {
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.to_string(),
            (_, Some(i), _) => i.to_string(),
            (_, _, Some(f)) => format_float(f),
            _ => n.to_string(),
        },
        Value::Array(items) => {
            let separator = if items.iter().any(Value::is_object) {
                "; "
            } else {
                ", "
            };
            items
                .iter()
                .map(value_text)
                .collect::<Vec<_>>()
                .join(separator)
        }
        Value::Object(fields) => format!(
            "({})",
            fields
                .iter()
                .map(|(k, v)| format!("{k} {}", value_text(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Value::String(s) => s.clone(),
        Value::Null => "—".into(),
        other => other.to_string(),
    }
}

fn format_float(f: f64) -> String {
    if f == 0.0 || (1e-3..1e6).contains(&f.abs()) {
        let text = format!("{f:.6}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        text.to_string()
    } else {
        format!("{f:.5e}")
    }
}

/// The keys a reader looks for first, in the order they read: how much was evaluated and
/// reached, how much is in band, the size of the workspace, then the run's other counts.
const LEADING_KEYS: [&str; 27] = [
    "reduced",
    "poses",
    "positions",
    "nodes",
    "reachable",
    "reachable_nodes",
    "positions_fully_reachable",
    "in_band",
    "in_band_t",
    "in_band_r",
    "workspace_length_m",
    "workspace_area_m2",
    "workspace_volume_m3",
    "dexterous_workspace_length_m",
    "dexterous_workspace_area_m2",
    "dexterous_workspace_volume_m3",
    "global_conditioning_index",
    "det_jx_sign_change_edges",
    "edges_examined",
    "crossings",
    "per_type",
    "not_converged",
    "near_singular",
    "study",
    "robot",
    "working_mode",
    "sampler",
];

/// Whether a summary value is a metric's extremes (`{min: {...}, max: {...}}`).
fn is_extremes(value: &Value) -> bool {
    value
        .as_object()
        .is_some_and(|o| o.contains_key("min") && o.contains_key("max"))
}

/// The summary's keys in reading order: [`LEADING_KEYS`] first, then the other single
/// values, then lists and groups, then the metrics' extremes in the order of the map's
/// columns (docs/model.md#map-columns), any others after them.
fn reading_order(object: &serde_json::Map<String, Value>) -> Vec<&str> {
    use crate::output::columns::{pose_table, reduced_table};
    let column_rank = |key: &str| {
        pose_table()
            .columns()
            .iter()
            .chain(reduced_table().columns())
            .position(|c| c.name == key || c.extremes.as_deref() == Some(key))
            .unwrap_or(usize::MAX)
    };
    let rank = |key: &str, value: &Value| -> (usize, usize) {
        if let Some(k) = LEADING_KEYS.iter().position(|l| *l == key) {
            (0, k)
        } else if is_extremes(value) {
            (3, column_rank(key))
        } else if value.is_object() || value.is_array() {
            (2, 0)
        } else {
            (1, 0)
        }
    };
    let mut keys: Vec<(&str, (usize, usize))> = object
        .iter()
        .map(|(k, v)| (k.as_str(), rank(k, v)))
        .collect();
    // Stable: keys of one rank keep the summary's (alphabetical) order.
    keys.sort_by_key(|&(_, r)| r);
    keys.into_iter().map(|(k, _)| k).collect()
}

/// The units of a summary value: a metric's from the column table, a count's (of poses;
/// of positions in a `reduced` map's summary), or what the key's suffix says (`_m2` m²,
/// `_nm` N·m, …); empty when it has none.
pub(super) fn summary_units(key: &str, value: &Value, reduced: bool) -> String {
    use crate::output::columns::{pose_table, reduced_table};
    let column = pose_table()
        .columns()
        .iter()
        .chain(reduced_table().columns())
        .find(|c| c.extremes.as_deref() == Some(key) || c.name == key);
    let counts = [
        "poses",
        "reachable",
        "in_band",
        "in_band_t",
        "in_band_r",
        "det_jx_sign_change_edges",
        "edges_examined",
        "crossings",
        "not_converged",
    ];
    if ["positions", "positions_fully_reachable"].contains(&key) {
        return "positions".into();
    }
    if ["nodes", "reachable_nodes"].contains(&key) {
        return "nodes".into();
    }
    if counts.contains(&key) && value.is_u64() {
        return if key == "poses" || key.starts_with("in_band") || key == "reachable" {
            if reduced { "positions" } else { "poses" }.into()
        } else if key.contains("edges") {
            "grid edges".into()
        } else {
            "count".into()
        };
    }
    if let Some(c) = column.filter(|_| is_extremes(value))
        && c.units != "text"
    {
        return c.units.to_string();
    }
    let suffixes = [
        ("_m3", "m³"),
        ("_m2", "m²"),
        ("_m", "m"),
        ("_mm", "mm"),
        ("_deg", "deg"),
        ("_nm", "N·m"),
        ("_n", "N"),
        ("_s", "s"),
    ];
    if let Some((_, unit)) = suffixes.iter().find(|(s, _)| key.ends_with(s)) {
        return unit.to_string();
    }
    if key == "global_conditioning_index" {
        return "1".into();
    }
    String::new()
}

/// The rows of the summary table, in reading order ([`reading_order`]): scalars as they
/// are; `{min, max}` extremes as "min … at pose, max … at pose"; long lists (grid axis
/// values) by their ends.
pub(super) fn summary_rows(summary: &Value) -> Vec<(String, String)> {
    let mut rows = Vec::new();
    let Some(object) = summary.as_object() else {
        return rows;
    };
    for key in reading_order(object) {
        let value = &object[key];
        let text = match value {
            Value::Object(inner) if inner.contains_key("min") && inner.contains_key("max") => {
                let end = |e: &Value| {
                    format!(
                        "{} at ({})",
                        value_text(&e["value"]),
                        value_text(&e["pose_mm_deg"])
                    )
                };
                format!("min {}; max {}", end(&inner["min"]), end(&inner["max"]))
            }
            Value::Object(inner) => inner
                .iter()
                .map(|(k, v)| match v {
                    Value::Array(a) if a.len() > 6 => format!(
                        "{k}: {} values, {} … {}",
                        a.len(),
                        value_text(&a[0]),
                        value_text(&a[a.len() - 1])
                    ),
                    _ => format!("{k}: {}", value_text(v)),
                })
                .collect::<Vec<_>>()
                .join("; "),
            Value::Array(a) if a.len() > 12 => format!(
                "{} values, {} … {}",
                a.len(),
                value_text(&a[0]),
                value_text(&a[a.len() - 1])
            ),
            _ => value_text(value),
        };
        rows.push((key.to_string(), text));
    }
    rows
}

/// The HTML of one picture: a PNG as a data URI, an SVG inline.
pub(super) fn picture_html(picture: &Picture) -> Result<String, PlotError> {
    let path = &picture.path;
    let bytes = std::fs::read(path).map_err(|source| PlotError::Io {
        path: path.clone(),
        source,
    })?;
    let caption = escape(&picture.caption);
    let body = match super::Format::from_path(path)? {
        super::Format::Png => format!(
            "<img alt=\"{caption}\" src=\"data:image/png;base64,{}\">",
            base64::engine::general_purpose::STANDARD.encode(&bytes)
        ),
        super::Format::Svg => {
            let text = String::from_utf8_lossy(&bytes);
            // Drop an XML declaration: inline SVG is part of the HTML document.
            let start = text.find("<svg").unwrap_or(0);
            text[start..].to_string()
        }
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    Ok(format!(
        "<figure>{body}<figcaption>{caption} <span class=\"file\">({})</span></figcaption></figure>\n",
        escape(&name)
    ))
}

/// Writes the report at `path`: `title`, the study's description, `findings` (one
/// sentence each: where det_jx changes sign along a path, why a picture was not drawn),
/// every picture and the summary table with units. Returns `path`.
pub fn write_report(
    path: &Path,
    title: &str,
    description: Option<&str>,
    summary: &Value,
    pictures: &[Picture],
    findings: &[String],
) -> Result<PathBuf, PlotError> {
    let mut html = page_start(title);
    let title = escape(title);
    let _ = writeln!(html, "<h1>{title}</h1>");
    if let Some(d) = description {
        let _ = writeln!(html, "<p>{}</p>", escape(d));
    }
    let _ = writeln!(
        html,
        "<p>hexamap {} · {} picture(s)</p>",
        env!("CARGO_PKG_VERSION"),
        pictures.len()
    );
    if !findings.is_empty() {
        html.push_str("<ul class=\"findings\">\n");
        for line in findings {
            let _ = writeln!(html, "<li>{}</li>", escape(line));
        }
        html.push_str("</ul>\n");
    }
    for picture in pictures {
        html.push_str(&picture_html(picture)?);
    }
    html.push_str(
        "<h2>Summary</h2>\n<table>\n<tr><th>quantity</th><th>value</th><th>units</th></tr>\n",
    );
    let object = summary.as_object();
    let reduced = summary["reduced"] == Value::Bool(true);
    for (key, text) in summary_rows(summary) {
        let units = object
            .and_then(|o| o.get(&key))
            .map(|v| summary_units(&key, v, reduced))
            .unwrap_or_default();
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&key),
            escape(&text),
            escape(&units)
        );
    }
    html.push_str("</table>\n</body>\n</html>\n");
    std::fs::write(path, html).map_err(|source| PlotError::Io {
        path: path.into(),
        source,
    })?;
    Ok(path.into())
}

/// The page up to and including `<body>`: its title and the report's style.
pub(super) fn page_start(title: &str) -> String {
    let mut html = String::new();
    let title = escape(title);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
         <style>\nbody {{ font-family: sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }}\n\
         table {{ border-collapse: collapse; font-size: 90%; }}\n\
         td, th {{ border-top: 1px solid #ddd; padding: 2px 10px 2px 0; vertical-align: top; text-align: left; }}\n\
         td:first-child {{ font-family: monospace; white-space: nowrap; }}\n\
         figure {{ margin: 1.5em 0; }} img, svg {{ max-width: 100%; height: auto; }}\n\
         figcaption {{ color: #555; }} .file {{ font-family: monospace; }}\n</style>\n</head>\n<body>\n"
    );
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_and_summarises() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        let summary = serde_json::json!({
            "poses": 580,
            "cond": {"min": {"value": 1.5, "pose_mm_deg": [0.0, 1.0]},
                     "max": {"value": 2.0e7, "pose_mm_deg": [2.0, 3.0]}},
            "global_conditioning_index": 0.0322429938,
        });
        let rows = summary_rows(&summary);
        let get = |k: &str| rows.iter().find(|r| r.0 == k).unwrap().1.clone();
        assert_eq!(get("poses"), "580");
        assert_eq!(get("cond"), "min 1.5 at (0, 1); max 2.00000e7 at (2, 3)");
        assert_eq!(get("global_conditioning_index"), "0.032243");
        // A dynamics summary's lists of objects and objects of objects read as text.
        let summary = serde_json::json!({
            "motors": [{"chain": 1, "rms_tau_nm": 2.25}, {"chain": 2, "rms_tau_nm": 0.9540000000000001}],
            "peak_forces": {"f_a": {"chain": 3, "max_n": 22.5}},
        });
        let rows = summary_rows(&summary);
        let get = |k: &str| rows.iter().find(|r| r.0 == k).unwrap().1.clone();
        assert_eq!(
            get("motors"),
            "(chain 1, rms_tau_nm 2.25); (chain 2, rms_tau_nm 0.954)"
        );
        assert_eq!(get("peak_forces"), "f_a: (chain 3, max_n 22.5)");
    }
}
