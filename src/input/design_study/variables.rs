//! `[variables]` (robot-file keys with bounds) and `constraints.relations` (linear
//! relations between them).

use crate::input::error::KeyError;
use toml::{Table, Value};

/// One design variable: a robot-file key as `robot.set` writes it (`hexa.l_mm`,
/// `limits.cone_pa_deg`, `chain.3.h_mm`), or `workspace.z_mm`.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignVariable {
    pub name: String,
    pub low: f64,
    pub high: f64,
    /// Only values `low + k·step` are tried (1 for whole numbers).
    pub step: Option<f64>,
}

/// The name of the variable that places the regular workspace (not a robot-file key).
pub const WORKSPACE_Z: &str = "workspace.z_mm";

/// The variables of `[variables]`, in the file's order: `"hexa.l_mm" = [200, 400]`,
/// `hexa.l_mm = [200, 400]` (a dotted key) or `{ low = 200, high = 400, step = 5 }`.
pub(super) fn variables(table: &Table) -> Result<Vec<DesignVariable>, KeyError> {
    let mut out = Vec::new();
    collect("", table, &mut out)?;
    if out.is_empty() {
        return Err(KeyError::at(
            "variables",
            "`[variables]` lists no variable: give at least one robot-file key with its bounds, e.g. `\"hexa.l_mm\" = [200, 400]`",
        ));
    }
    Ok(out)
}

fn collect(prefix: &str, table: &Table, out: &mut Vec<DesignVariable>) -> Result<(), KeyError> {
    for (key, value) in table {
        let name = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        let is_spec = |t: &Table| ["low", "high", "step"].iter().any(|k| t.contains_key(*k));
        match value {
            Value::Table(t) if !is_spec(t) => collect(&name, t, out)?,
            _ => {
                if out.iter().any(|v: &DesignVariable| v.name == name) {
                    return Err(fail(&name, "is given twice: keep one".to_string()));
                }
                out.push(variable(&name, value)?);
            }
        }
    }
    Ok(())
}

fn fail(name: &str, message: String) -> KeyError {
    KeyError::at(
        format!("variables.{name}"),
        format!("`variables.\"{name}\"` {message}"),
    )
}

fn number(value: &Value) -> Option<f64> {
    match value {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

fn variable(name: &str, value: &Value) -> Result<DesignVariable, KeyError> {
    let usage = "must be its bounds `[low, high]` or `{ low = ..., high = ..., step = ... }` (numbers, in the key's units)";
    let (low, high, step) = match value {
        Value::Array(bounds) if bounds.len() == 2 => (number(&bounds[0]), number(&bounds[1]), None),
        Value::Table(t) => {
            if let Some(k) = t
                .keys()
                .find(|k| !["low", "high", "step"].contains(&k.as_str()))
            {
                return Err(fail(
                    name,
                    format!("has an unknown key `{k}`: use `low`, `high` and `step`"),
                ));
            }
            let step = match t.get("step") {
                None => None,
                Some(s) => Some(number(s).ok_or_else(|| {
                    fail(
                        name,
                        format!("`step` = {s} is not a number: give the step in the key's units"),
                    )
                })?),
            };
            (
                t.get("low").and_then(number),
                t.get("high").and_then(number),
                step,
            )
        }
        other => return Err(fail(name, format!("= {other}: {usage}"))),
    };
    let (Some(low), Some(high)) = (low, high) else {
        return Err(fail(name, format!("= {value}: {usage}")));
    };
    if !low.is_finite() || !high.is_finite() || low > high {
        return Err(fail(
            name,
            format!(
                "= [{low}, {high}]: needs finite bounds with low <= high (swap them if they are reversed)"
            ),
        ));
    }
    if let Some(s) = step
        && !(s > 0.0 && s.is_finite() && s <= (high - low).max(s))
    {
        return Err(fail(
            name,
            format!("has `step` = {s}: it must be a positive number"),
        ));
    }
    Ok(DesignVariable {
        name: name.to_string(),
        low,
        high,
        step,
    })
}

/// `base` (a study's `robot.set`) with every robot-file variable set to its value.
pub fn with_values(base: &Table, variables: &[DesignVariable], values: &[f64]) -> Table {
    let mut set = base.clone();
    for (v, &x) in variables.iter().zip(values) {
        if v.name == WORKSPACE_Z {
            continue;
        }
        let parts: Vec<&str> = v.name.split('.').collect();
        let mut table = &mut set;
        for part in &parts[..parts.len() - 1] {
            let entry = table
                .entry(part.to_string())
                .or_insert_with(|| Value::Table(Table::new()));
            if !entry.is_table() {
                *entry = Value::Table(Table::new());
            }
            table = entry.as_table_mut().expect("made a table");
        }
        table.insert(parts[parts.len() - 1].to_string(), Value::Float(x));
    }
    set
}

/// The number at dotted `name` in a robot-file table (`chain.3.l_mm` is chain 3's), if a
/// number is there.
pub fn value_in(table: &Table, name: &str) -> Option<f64> {
    value_at(table, name).and_then(number)
}

/// The value at dotted `name` in a robot-file table, whatever its type.
pub(super) fn value_at<'a>(table: &'a Table, name: &str) -> Option<&'a Value> {
    let (head, last) = name.rsplit_once('.').unwrap_or(("", name));
    if head.is_empty() {
        return table.get(last);
    }
    let mut inner = table;
    let parts: Vec<&str> = head.split('.').collect();
    let mut k = 0;
    while k < parts.len() {
        match inner.get(parts[k])? {
            Value::Table(t) => {
                inner = t;
                k += 1;
            }
            Value::Array(chains) => {
                let n: usize = parts.get(k + 1)?.parse().ok()?;
                inner = chains.get(n.checked_sub(1)?)?.as_table()?;
                k += 2;
            }
            _ => return None,
        }
    }
    inner.get(last)
}

/// A linear relation between variables, Σ coefficient·variable + constant ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Relation {
    pub text: String,
    /// (variable index, coefficient).
    pub terms: Vec<(usize, f64)>,
    pub constant: f64,
}

impl Relation {
    /// How far the values are from meeting it (0 when they do), in the relation's units.
    pub fn excess(&self, values: &[f64]) -> f64 {
        let sum: f64 = self.terms.iter().map(|&(i, a)| a * values[i]).sum::<f64>() + self.constant;
        (-sum).max(0.0)
    }
}

/// `constraints.relations`: each "a·x + b·y + c >= d·z + e" (or `<=`) with variables of
/// `variables` and numbers.
pub(super) fn relations(
    texts: &[String],
    variables: &[DesignVariable],
) -> Result<Vec<Relation>, KeyError> {
    texts
        .iter()
        .enumerate()
        .map(|(k, text)| {
            relation(text, variables).map_err(|why| {
                KeyError::at(
                    "constraints.relations",
                    format!("`constraints.relations` {}: \"{text}\" {why}", k + 1),
                )
            })
        })
        .collect()
}

fn relation(text: &str, variables: &[DesignVariable]) -> Result<Relation, String> {
    let (left, right, sign) = if let Some((l, r)) = text.split_once(">=") {
        (l, r, 1.0)
    } else if let Some((l, r)) = text.split_once("<=") {
        (l, r, -1.0)
    } else {
        return Err("has no `>=` or `<=`: write e.g. \"hexa.rb_mm >= hexa.rp_mm + 50\"".into());
    };
    let mut terms: Vec<(usize, f64)> = Vec::new();
    let mut constant = 0.0;
    for (side, factor) in [(left, sign), (right, -sign)] {
        for (coefficient, name) in linear_terms(side)? {
            match name {
                None => constant += factor * coefficient,
                Some(name) => {
                    let Some(i) = variables.iter().position(|v| v.name == name) else {
                        let known: Vec<&str> = variables.iter().map(|v| v.name.as_str()).collect();
                        return Err(format!(
                            "names `{name}`, which is not a variable: relations are between the variables ({})",
                            known.join(", ")
                        ));
                    };
                    match terms.iter_mut().find(|(j, _)| *j == i) {
                        Some((_, a)) => *a += factor * coefficient,
                        None => terms.push((i, factor * coefficient)),
                    }
                }
            }
        }
    }
    if terms.iter().all(|&(_, a)| a == 0.0) {
        return Err("names no variable: a relation bounds a combination of variables".into());
    }
    Ok(Relation {
        text: text.to_string(),
        terms,
        constant,
    })
}

/// The terms of "2*a - b + 3": (coefficient, variable or None for a constant).
fn linear_terms(side: &str) -> Result<Vec<(f64, Option<String>)>, String> {
    let mut out = Vec::new();
    let spaced = side.replace('+', " + ").replace('-', " - ");
    let mut sign = 1.0;
    let mut expect_term = true;
    for token in spaced.split_whitespace() {
        match token {
            "+" | "-" => {
                if token == "-" {
                    sign = -sign;
                }
                expect_term = true;
            }
            _ if !expect_term => {
                return Err(format!("has `{token}` where `+` or `-` was expected"));
            }
            _ => {
                let (coefficient, name) = match token.split_once('*') {
                    Some((a, name)) => (
                        a.parse::<f64>().map_err(|_| {
                            format!("has `{token}`: write a coefficient as `2*name`")
                        })?,
                        Some(name),
                    ),
                    None => match token.parse::<f64>() {
                        Ok(c) => (c, None),
                        Err(_) => (1.0, Some(token)),
                    },
                };
                out.push((sign * coefficient, name.map(str::to_string)));
                sign = 1.0;
                expect_term = false;
            }
        }
    }
    if expect_term {
        return Err("ends without a term on one side".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars(names: &[&str]) -> Vec<DesignVariable> {
        names
            .iter()
            .map(|n| DesignVariable {
                name: n.to_string(),
                low: 0.0,
                high: 100.0,
                step: None,
            })
            .collect()
    }

    #[test]
    fn a_relation_reads_as_its_inequality() {
        let v = vars(&["hexa.rb_mm", "hexa.rp_mm"]);
        let r = relation("hexa.rb_mm >= hexa.rp_mm + 50", &v).unwrap();
        assert_eq!(r.excess(&[100.0, 50.0]), 0.0);
        assert_eq!(r.excess(&[90.0, 50.0]), 10.0);
        let r = relation("2*hexa.rp_mm - 10 <= hexa.rb_mm", &v).unwrap();
        assert_eq!(r.excess(&[100.0, 50.0]), 0.0);
        assert_eq!(r.excess(&[80.0, 50.0]), 10.0);
        assert!(relation("hexa.rb_mm > 3", &v).is_err());
        assert!(
            relation("hexa.h_mm >= 3", &v)
                .unwrap_err()
                .contains("not a variable")
        );
        assert!(relation("3 >= 2", &v).is_err());
    }

    #[test]
    fn values_go_into_the_set_table_and_read_back() {
        let v = vars(&["hexa.l_mm", "chain.3.h_mm"]);
        let set = with_values(&Table::new(), &v, &[250.0, 420.0]);
        assert_eq!(value_in(&set, "hexa.l_mm"), Some(250.0));
        let robot: Table = "[[chain]]\nh_mm = 1\n[[chain]]\nh_mm = 2\n[[chain]]\nh_mm = 3\n"
            .parse()
            .unwrap();
        assert_eq!(value_in(&robot, "chain.3.h_mm"), Some(3.0));
        assert_eq!(value_in(&robot, "chain.4.h_mm"), None);
    }

    #[test]
    fn bad_bounds_are_named() {
        let table: Table = "\"hexa.l_mm\" = [400, 200]".parse().unwrap();
        let e = variables(&table).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("variables.hexa.l_mm"));
        assert!(e.message.contains("low <= high"), "{}", e.message);
        let table: Table = "hexa.l_mm = \"long\"".parse().unwrap();
        let e = variables(&table).unwrap_err();
        assert!(e.message.contains("must be its bounds"), "{}", e.message);
        let table: Table = "hexa.l_mm = { low = 1, high = 2, stp = 1 }"
            .parse()
            .unwrap();
        assert!(variables(&table).unwrap_err().message.contains("`stp`"));
    }
}
