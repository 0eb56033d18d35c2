//! The walk of a parsed robot file: one table at a time, each value checked for its
//! type and range, every problem a [`RobotError::Invalid`] naming the field and the fix.

use super::RobotError;
use super::keys::Key;
use crate::robot::Vec3;
use crate::suggest::closest;
use toml::{Table, Value};

/// Half-width of the band around 1 (norm) and 0 (dot product) accepted as "unit" and
/// "perpendicular"; inside it the vectors are normalised / orthogonalised.
pub(super) const UNIT_TOLERANCE: f64 = 1e-6;

/// Deviations below this are rounding: the vector is kept exactly as written, so that
/// a file written by `to_toml` loads back to the same bits.
pub(super) const ROUNDING: f64 = 1e-14;

pub(super) fn type_name(value: &Value) -> &'static str {
    match value {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// "a string \"300\"": the type and, shortened, the value.
pub(super) fn found(value: &Value) -> String {
    let shown = match value {
        Value::Table(_) => return "a table".to_string(),
        other => other.to_string(),
    };
    let shown = if shown.chars().count() > 40 {
        format!("{}…", shown.chars().take(40).collect::<String>())
    } else {
        shown
    };
    format!("{} {shown}", type_name(value))
}

/// A vector in messages: [1, 0.5, 0].
pub(super) fn show_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

/// One table of the file and where it sits.
pub(super) struct Section<'t> {
    pub(super) table: &'t Table,
    /// Dotted prefix of its keys: `hexa.`, `chain[3].`, or empty at the top level.
    pub(super) prefix: String,
    /// How a designer finds it in the file: `[hexa]`, `[[chain]] number 3`.
    pub(super) place: String,
    pub(super) keys: &'static [Key],
}

impl<'t> Section<'t> {
    pub(super) fn field(&self, key: &str) -> String {
        format!("{}{key}", self.prefix)
    }

    pub(super) fn what(&self, key: &str) -> &'static str {
        self.keys
            .iter()
            .find(|k| k.name == key)
            .map_or("", |k| k.what)
    }

    pub(super) fn get(&self, key: &str) -> Option<&'t Value> {
        self.table.get(key)
    }

    pub(super) fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }
}

/// Walks a parsed file, turning every problem into a [`RobotError::Invalid`].
pub(super) struct Reader<'a> {
    pub(super) origin: &'a str,
}

/// "unknown pairing `crosed` in `hexa.pairing`: use one of `direct`, `crossed` (did you mean `crossed`?)"
pub(super) fn unknown_value(what: &str, field: &str, value: &str, allowed: &[&str]) -> String {
    let list = allowed
        .iter()
        .map(|a| format!("\"{a}\""))
        .collect::<Vec<_>>()
        .join(", ");
    let mut message = format!("unknown {what} \"{value}\" in `{field}`: use one of {list}");
    if let Some(best) = closest(value, allowed.iter().copied()) {
        message.push_str(&format!(" (did you mean \"{best}\"?)"));
    }
    message
}

/// Which element of an array of `n` numbers `i` (0-based) is, in words.
pub(super) fn component_label(n: usize, i: usize) -> String {
    let names: &[&str] = match n {
        2 => &["minimum", "maximum"],
        3 => &["x component", "y component", "z component"],
        6 => &["x", "y", "z", "roll", "pitch", "yaw"],
        _ => &[],
    };
    names.get(i).map_or_else(
        || format!("value number {}", i + 1),
        |name| name.to_string(),
    )
}

impl Reader<'_> {
    pub(super) fn invalid(&self, field: &str, message: String) -> RobotError {
        RobotError::Invalid {
            origin: self.origin.to_string(),
            field: field.to_string(),
            message,
        }
    }

    /// Rejects keys the section does not know, suggesting the closest known one.
    pub(super) fn check_keys(&self, section: &Section) -> Result<(), RobotError> {
        for name in section.table.keys() {
            if section.keys.iter().any(|k| k.name == name) {
                continue;
            }
            let field = section.field(name);
            let known: Vec<&str> = section.keys.iter().map(|k| k.name).collect();
            let hint = match closest(name, known.iter().copied()) {
                Some(best) => format!("did you mean `{best}`?"),
                None => "remove it or fix its name.".to_string(),
            };
            return Err(self.invalid(
                &field,
                format!(
                    "unknown field `{field}`: {hint} ({} takes: {})",
                    section.place,
                    known.join(", ")
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn missing(&self, section: &Section, key: &str) -> RobotError {
        let field = section.field(key);
        self.invalid(
            &field,
            format!(
                "missing field `{field}` ({}): add `{key} = ...` to {}",
                section.what(key),
                section.place
            ),
        )
    }

    pub(super) fn wrong_type(
        &self,
        field: &str,
        expected: &str,
        what: &str,
        value: &Value,
    ) -> RobotError {
        let mut message = format!(
            "`{field}` must be {expected} ({what}), found {}",
            found(value)
        );
        if let Value::String(s) = value
            && s.trim().parse::<f64>().is_ok()
            && expected.contains("number")
        {
            message.push_str(": write the number without quotes");
        }
        self.invalid(field, message)
    }

    pub(super) fn value_number(
        &self,
        field: &str,
        what: &str,
        value: &Value,
    ) -> Result<f64, RobotError> {
        let x = match value {
            Value::Integer(i) => *i as f64,
            Value::Float(f) => *f,
            other => return Err(self.wrong_type(field, "a number", what, other)),
        };
        if !x.is_finite() {
            return Err(self.invalid(
                field,
                format!("`{field}` must be a finite number ({what}), found {x}"),
            ));
        }
        Ok(x)
    }

    /// One element of an array: `label` says which ("y component", "value for chain 2").
    pub(super) fn element_number(
        &self,
        field: &str,
        what: &str,
        label: &str,
        value: &Value,
    ) -> Result<f64, RobotError> {
        match value {
            Value::Integer(i) => Ok(*i as f64),
            Value::Float(x) if x.is_finite() => Ok(*x),
            Value::Float(x) => Err(self.invalid(
                field,
                format!("`{field}`: the {label} must be a finite number ({what}), found {x}"),
            )),
            other => {
                let mut message = format!(
                    "`{field}` must hold numbers ({what}), but the {label} is {}",
                    found(other)
                );
                if let Value::String(text) = other
                    && text.trim().parse::<f64>().is_ok()
                {
                    message.push_str(": write the number without quotes");
                }
                Err(self.invalid(field, message))
            }
        }
    }

    pub(super) fn number(&self, section: &Section, key: &str) -> Result<Option<f64>, RobotError> {
        section
            .get(key)
            .map(|v| self.value_number(&section.field(key), section.what(key), v))
            .transpose()
    }

    pub(super) fn required<T>(
        &self,
        section: &Section,
        key: &str,
        value: Option<T>,
    ) -> Result<T, RobotError> {
        value.ok_or_else(|| self.missing(section, key))
    }

    /// A length or other quantity that must be > 0.
    pub(super) fn positive(&self, section: &Section, key: &str) -> Result<Option<f64>, RobotError> {
        let Some(x) = self.number(section, key)? else {
            return Ok(None);
        };
        if x <= 0.0 {
            let field = section.field(key);
            let kind = if x == 0.0 { "zero" } else { "negative" };
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must be positive ({}), found {x} ({kind}): give a value greater than 0",
                    section.what(key)
                ),
            ));
        }
        Ok(Some(x))
    }

    pub(super) fn numbers<const N: usize>(
        &self,
        section: &Section,
        key: &str,
    ) -> Result<Option<[f64; N]>, RobotError> {
        let Some(value) = section.get(key) else {
            return Ok(None);
        };
        let field = section.field(key);
        let what = section.what(key);
        let expected = format!("an array of {N} numbers");
        let Value::Array(items) = value else {
            return Err(self.wrong_type(&field, &expected, what, value));
        };
        if items.len() != N {
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must be {expected} ({what}), found an array of {} value(s)",
                    items.len()
                ),
            ));
        }
        let mut out = [0.0; N];
        for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
            *slot = self.element_number(&field, what, &component_label(N, i), item)?;
        }
        Ok(Some(out))
    }

    pub(super) fn string<'t>(
        &self,
        section: &Section<'t>,
        key: &str,
    ) -> Result<Option<&'t str>, RobotError> {
        match section.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => {
                Err(self.wrong_type(&section.field(key), "a string", section.what(key), other))
            }
        }
    }

    /// A sub-table of `section`, checked for unknown keys.
    pub(super) fn table<'t>(
        &self,
        section: &Section<'t>,
        key: &str,
        keys: &'static [Key],
    ) -> Result<Option<Section<'t>>, RobotError> {
        match section.get(key) {
            None => Ok(None),
            Some(Value::Table(table)) => {
                let sub = Section {
                    table,
                    prefix: format!("{}.", section.field(key)),
                    place: format!("[{}]", section.field(key)),
                    keys,
                };
                self.check_keys(&sub)?;
                Ok(Some(sub))
            }
            Some(other) => Err(self.wrong_type(
                &section.field(key),
                &format!("a table, written as a [{key}] section"),
                section.what(key),
                other,
            )),
        }
    }

    /// A unit vector: zero is an error, a norm within 1e-6 of 1 is normalised.
    pub(super) fn unit(&self, field: &str, v: [f64; 3]) -> Result<Vec3, RobotError> {
        let v = Vec3::new(v[0], v[1], v[2]);
        let norm = v.norm();
        if norm == 0.0 {
            return Err(self.invalid(
                field,
                format!(
                    "`{field}` is the zero vector [0, 0, 0]: give a unit direction, e.g. [0, 0, 1]"
                ),
            ));
        }
        if (norm - 1.0).abs() > UNIT_TOLERANCE {
            let unit = v / norm;
            return Err(self.invalid(
                field,
                format!(
                    "`{field}` must be a unit vector (norm within {UNIT_TOLERANCE:e} of 1), but its norm is {norm}: divide it by its norm, {}",
                    show_vec(unit.as_slice())
                ),
            ));
        }
        Ok(if (norm - 1.0).abs() > ROUNDING {
            v / norm
        } else {
            v
        })
    }
}
