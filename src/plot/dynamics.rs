//! Pictures of a dynamics time series: the six actuator torques against time
//! ([`TorquesFigure`]) and the magnitudes of the joint forces per joint type, one panel
//! each for f_b, f_c, f_a and m_a with the six chains ([`ForcesFigure`]).
//!
//! The data come from a dynamics CSV (`hexamap dynamics --to ... --output`, or a dynamics
//! study's `dynamics.csv`), read by column name: `t_s`, `status`, `tau{j}_nm`, `f_b{j}_n`,
//! `f_c{j}_n`, `f_a{j}_n`, `m_a{j}_nm` (j = 1..6); other columns are ignored. A sample
//! whose status is not `ok` has no dynamics: its values are gaps in the lines, never zeros.

use super::Picture;
use super::figure3::{Runs, runs};
use super::{DrawError, FONT, Figure, PlotError, Size, render};
use crate::robot::CHAINS;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The four joint-force families of the CSV, as (column prefix, unit suffix, title,
/// axis label).
pub const FORCE_FAMILIES: [(&str, &str, &str, &str); 4] = [
    ("f_b", "n", "f_b: rod on platform at Pi", "|f_b| (N)"),
    ("f_c", "n", "f_c: arm on rod at Pa", "|f_c| (N)"),
    ("f_a", "n", "f_a: ground on arm at Ps", "|f_a| (N)"),
    (
        "m_a",
        "nm",
        "m_a: bearing moment on arm at Ps",
        "|m_a| (N·m)",
    ),
];

/// A dynamics time series as the pictures draw it.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsSeries {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// `ok`, or why the sample has no dynamics.
    pub status: Vec<String>,
    /// τ_j per chain (N·m); `None` where the sample has none.
    pub tau: [Vec<Option<f64>>; CHAINS],
    /// |f_b|, |f_c|, |f_a| (N) and |m_a| (N·m) per chain, in [`FORCE_FAMILIES`] order.
    pub forces: [[Vec<Option<f64>>; CHAINS]; 4],
}

impl DynamicsSeries {
    /// Reads a dynamics CSV; errors name the file, the line or column, and the fix.
    pub fn read(path: &Path) -> Result<Self, PlotError> {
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
        let header = reader
            .headers()
            .map_err(|e| input(format!("reading the header: {e}")))?
            .clone();
        let column = |name: &str| {
            header.iter().position(|h| h == name).ok_or_else(|| {
                input(format!(
                    "no column `{name}`: a dynamics CSV (from `hexamap dynamics ... --to ... --output`) has t_s, status, tau1_nm .. tau6_nm, f_b1_n .., f_c1_n .., f_a1_n .., m_a1_nm .."
                ))
            })
        };
        let t_col = column("t_s")?;
        let status_col = column("status")?;
        let tau_cols: Vec<usize> = (1..=CHAINS)
            .map(|j| column(&format!("tau{j}_nm")))
            .collect::<Result<_, _>>()?;
        let mut force_cols = Vec::new();
        for (prefix, unit, _, _) in FORCE_FAMILIES {
            for j in 1..=CHAINS {
                force_cols.push(column(&format!("{prefix}{j}_{unit}"))?);
            }
        }
        let mut series = DynamicsSeries {
            t: Vec::new(),
            status: Vec::new(),
            tau: Default::default(),
            forces: Default::default(),
        };
        for (k, record) in reader.records().enumerate() {
            let line = k + 2;
            let record = record.map_err(|e| input(format!("line {line}: {e}")))?;
            let cell = |c: usize| record.get(c).unwrap_or("").trim();
            let number = |c: usize| -> Result<f64, PlotError> {
                cell(c).parse::<f64>().map_err(|_| {
                    input(format!(
                        "line {line}, column `{}`: '{}' is not a number",
                        &header[c],
                        cell(c)
                    ))
                })
            };
            let t = number(t_col)?;
            if !t.is_finite() {
                return Err(input(format!(
                    "line {line}, column `t_s`: the time must be a finite number of seconds, got {t}"
                )));
            }
            if let Some(&last) = series.t.last()
                && t <= last
            {
                return Err(input(format!(
                    "line {line}: time {t} s does not come after {last} s: the samples must be in increasing time"
                )));
            }
            let status = cell(status_col).to_string();
            let ok = status == "ok";
            // A sample without dynamics is a gap; an ok sample must have every value.
            let value = |c: usize| -> Result<Option<f64>, PlotError> {
                if ok { number(c).map(Some) } else { Ok(None) }
            };
            for j in 0..CHAINS {
                series.tau[j].push(value(tau_cols[j])?);
                for f in 0..4 {
                    series.forces[f][j].push(value(force_cols[f * CHAINS + j])?);
                }
            }
            series.t.push(t);
            series.status.push(status);
        }
        if series.t.len() < 2 {
            return Err(input(format!(
                "{} sample(s): a time series needs at least two rows",
                series.t.len()
            )));
        }
        Ok(series)
    }

    /// The times of the samples without dynamics, with their status.
    pub fn failed(&self) -> Vec<(f64, &str)> {
        self.t
            .iter()
            .zip(&self.status)
            .filter(|(_, s)| *s != "ok")
            .map(|(t, s)| (*t, s.as_str()))
            .collect()
    }
}

/// One colour per chain (a categorical palette).
pub const CHAIN_COLOURS: [RGBColor; CHAINS] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The colour that marks samples without dynamics.
pub const NO_DYNAMICS: RGBColor = RGBColor(255, 200, 200);

/// Draws one panel: a line per chain with its gaps, failed samples marked, a legend.
fn draw_chains<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &DynamicsSeries,
    lines: &[Runs; CHAINS],
    title: &str,
    y_label: &str,
    legend: &str,
) -> Result<(), DrawError> {
    let (t0, t1) = (data.t[0], data.t[data.t.len() - 1]);
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for &(_, y) in lines.iter().flatten().flatten() {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    let pad = 0.06 * (hi - lo).max(1e-9);
    let (lo, hi) = (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 17))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    let failed = data.failed();
    if !failed.is_empty() {
        // A band half a sample wide on each side of every failed sample.
        let step = (t1 - t0) / (data.t.len() - 1) as f64;
        let bands = failed.iter().map(|&(t, _)| {
            Rectangle::new(
                [(t - 0.5 * step, lo), (t + 0.5 * step, hi)],
                NO_DYNAMICS.filled(),
            )
        });
        chart
            .draw_series(bands)?
            .label("no dynamics (status not ok)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], NO_DYNAMICS.filled()));
    }
    for (j, runs) in lines.iter().enumerate() {
        let colour = CHAIN_COLOURS[j];
        for (i, run) in runs.iter().enumerate() {
            let drawn = chart.draw_series(LineSeries::new(run.clone(), colour.stroke_width(2)))?;
            if i == 0 {
                drawn
                    .label(format!("{legend} {}", j + 1))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The six actuator torques against time.
#[derive(Debug, Clone)]
pub struct TorquesFigure<'a> {
    pub data: &'a DynamicsSeries,
    pub title: String,
}

impl TorquesFigure<'_> {
    /// The lines drawn: per chain, its runs of (t, τ).
    pub fn series(&self) -> [Runs; CHAINS] {
        std::array::from_fn(|j| runs(&self.data.t, &self.data.tau[j]))
    }
}

impl Figure for TorquesFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        draw_chains(
            area,
            self.data,
            &self.series(),
            &self.title,
            "τ (N·m)",
            "motor",
        )
    }
}

/// The joint-force magnitudes per joint type: four panels, six chains each.
#[derive(Debug, Clone)]
pub struct ForcesFigure<'a> {
    pub data: &'a DynamicsSeries,
    pub title: String,
}

impl ForcesFigure<'_> {
    /// The lines drawn: per family (f_b, f_c, f_a, m_a), per chain, its runs of (t, |f|).
    pub fn series(&self) -> [[Runs; CHAINS]; 4] {
        std::array::from_fn(|f| {
            std::array::from_fn(|j| runs(&self.data.t, &self.data.forces[f][j]))
        })
    }
}

impl Figure for ForcesFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let area = area.titled(&self.title, (FONT, 20))?;
        let series = self.series();
        for (f, panel) in area.split_evenly((2, 2)).iter().enumerate() {
            let (_, _, title, label) = FORCE_FAMILIES[f];
            draw_chains(panel, self.data, &series[f], title, label, "chain")?;
        }
        Ok(())
    }
}

/// File names of the two pictures.
pub const TORQUES_PICTURE: &str = "dynamics-torques";
pub const FORCES_PICTURE: &str = "dynamics-forces";
/// Default sizes.
pub const TORQUES_SIZE: Size = Size {
    width: 1000,
    height: 600,
};
pub const FORCES_SIZE: Size = Size {
    width: 1400,
    height: 1000,
};

/// Renders both pictures of the series in `csv` into `folder`, one pair per extension
/// (`png`, `svg`); returns the files.
pub fn write_figures(
    csv: &Path,
    folder: &Path,
    extensions: &[&str],
    torques_size: Size,
    forces_size: Size,
) -> Result<Vec<PathBuf>, PlotError> {
    let data = DynamicsSeries::read(csv)?;
    let name = csv
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut files = Vec::new();
    for ext in extensions {
        let torques = folder.join(format!("{TORQUES_PICTURE}.{ext}"));
        let figure = TorquesFigure {
            data: &data,
            title: format!("Actuator torques ({name})"),
        };
        render(&figure, &torques, torques_size)?;
        let forces = folder.join(format!("{FORCES_PICTURE}.{ext}"));
        let figure = ForcesFigure {
            data: &data,
            title: format!("Joint forces per joint type, six chains ({name})"),
        };
        render(&figure, &forces, forces_size)?;
        files.extend([torques, forces]);
    }
    Ok(files)
}

/// The default pictures of a dynamics run whose folder holds `dynamics.csv` (PNG,
/// captioned for a report): what a dynamics study run calls after writing its outputs.
pub fn run_pictures(folder: &Path) -> Result<Vec<Picture>, PlotError> {
    let files = write_figures(
        &folder.join("dynamics.csv"),
        folder,
        &["png"],
        TORQUES_SIZE,
        FORCES_SIZE,
    )?;
    let captions = [
        "The six actuator torques against time",
        "Magnitudes of the joint forces f_b, f_c, f_a and moments m_a per chain",
    ];
    Ok(files
        .into_iter()
        .zip(captions)
        .map(|(path, caption)| Picture {
            path,
            caption: caption.into(),
        })
        .collect())
}
