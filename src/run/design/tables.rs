//! The design run's column table (`designs.csv`, `designs.h5`, `pareto.csv`) and
//! `design-summary.json`.

use super::evaluate::Evaluation;
use crate::input::design_study::{DesignStudy, Quantity};
use crate::output::columns::{Kind, Role, Table, named, units_of};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::borrow::Cow;

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The generation that asked it (1 for the first).
    pub generation: usize,
    /// The variables, in the study's order.
    pub values: Vec<f64>,
    pub evaluation: Evaluation,
}

impl Record {
    pub fn feasible(&self) -> bool {
        self.evaluation.violation == 0.0 && self.evaluation.why.is_empty()
    }
}

/// Rows of a design table: `rows` (indices into `records`) of the run's records, with
/// which of the records are on the Pareto front.
pub struct Designs {
    pub records: Vec<Record>,
    pub rows: Vec<usize>,
    pub pareto: Vec<bool>,
}

/// Bytes of `why` in HDF5 (a longer reason is written empty there; the CSV has it all).
const WHY_WIDTH: usize = 256;

/// The units of a design variable, by its name's suffix.
fn units_of_key(name: &str) -> &'static str {
    if name.ends_with("_mm") {
        "mm"
    } else if name.ends_with("_deg") {
        "deg"
    } else if name.ends_with("_kg") {
        "kg"
    } else {
        "as the robot file key"
    }
}

fn units_of_quantity(q: &Quantity) -> &'static str {
    match q {
        Quantity::WorkspaceMm | Quantity::FootprintMm => "mm",
        Quantity::MovingMassKg => "kg",
        Quantity::Column { column, .. } => units_of(column),
        _ => "1",
    }
}

/// The columns of `designs.csv`: `design` (its number, from 1, in evaluation order),
/// `generation`, the variables (named by their keys), the figures ([`super::evaluate::figures`]),
/// `violation`, `feasible`, `pareto` (on the front of every evaluated design) and `why`
/// (why a candidate was not evaluated).
pub fn table(study: &DesignStudy, figures: &[Quantity]) -> Table<Designs> {
    let mut t: Table<Designs> = Table::default();
    let key = Role::Key;
    t.numbers(
        Kind::Count,
        key,
        named(&["design", "generation"], "1"),
        |d, i, o| {
            let r = d.rows[i];
            o.copy_from_slice(&[(r + 1) as f64, d.records[r].generation as f64]);
        },
    );
    let variables = study
        .variables
        .iter()
        .map(|v| (v.name.clone(), units_of_key(&v.name)))
        .collect();
    t.numbers(Kind::Float, key, variables, |d, i, o| {
        o.copy_from_slice(&d.records[d.rows[i]].values)
    });
    let figure_columns = figures
        .iter()
        .map(|q| (q.name(), units_of_quantity(q)))
        .collect();
    t.numbers(Kind::Float, key, figure_columns, |d, i, o| {
        o.copy_from_slice(&d.records[d.rows[i]].evaluation.figures)
    });
    t.numbers(Kind::Float, key, named(&["violation"], "1"), |d, i, o| {
        o[0] = d.records[d.rows[i]].evaluation.violation
    });
    t.numbers(
        Kind::Flag,
        key,
        named(&["feasible", "pareto"], "1"),
        |d, i, o| {
            let r = d.rows[i];
            o[0] = f64::from(u8::from(d.records[r].feasible()));
            o[1] = f64::from(u8::from(d.pareto[r]));
        },
    );
    t.text_column("why", "text", WHY_WIDTH, key, |d, i| {
        Cow::Borrowed(d.records[d.rows[i]].evaluation.why.as_str())
    });
    t
}

/// A CSV of `rows` of the records.
pub fn csv_text(table: &Table<Designs>, designs: &Designs) -> String {
    let mut bytes = Vec::new();
    crate::output::csv::write_table(&mut bytes, table, designs, designs.rows.len())
        .expect("writing to memory");
    String::from_utf8(bytes).expect("the CSV writer writes UTF-8")
}

/// One design as a JSON object: its number, generation, variables and figures by name.
pub fn design_json(
    study: &DesignStudy,
    figures: &[Quantity],
    records: &[Record],
    k: usize,
) -> Value {
    let r = &records[k];
    let number = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let variables: Map<String, Value> = study
        .variables
        .iter()
        .zip(&r.values)
        .map(|(v, &x)| (v.name.clone(), number(x)))
        .collect();
    let values: Map<String, Value> = figures
        .iter()
        .zip(&r.evaluation.figures)
        .map(|(q, &x)| (q.name(), number(x)))
        .collect();
    json!({
        "design": k + 1,
        "generation": r.generation,
        "variables": variables,
        "figures": values,
        "violation": number(r.evaluation.violation),
        "feasible": r.feasible(),
    })
}
