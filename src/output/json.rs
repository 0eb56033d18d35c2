//! One row of a column table as a JSON object: every column under its name or in its
//! array, as [`Column::json`] places it (`hexamap pose --json` is a per-pose map row).

use crate::output::columns::{Column, Json, Kind, Table};
use serde_json::{Map, Value, json};

/// Row `i` of `rows`, in the columns `include` keeps, as JSON members: a float as a
/// number (null where it does not exist), a flag or a count as an integer, text as a
/// string; the arrays in the order of their first column.
pub fn row_members<R: ?Sized>(
    table: &Table<R>,
    rows: &R,
    i: usize,
    include: impl Fn(&Column) -> bool,
) -> Map<String, Value> {
    let mut cells = vec![0.0; table.columns().len()];
    table.fill(rows, i, &mut cells);
    let mut members = Map::new();
    // (key, values, inner length: 0 for a flat array), in order of first appearance.
    let mut arrays: Vec<(&str, Vec<Value>, usize)> = Vec::new();
    let mut push = |key: &'static str, value: Value, inner: usize| match arrays
        .iter_mut()
        .find(|a| a.0 == key)
    {
        Some(array) => array.1.push(value),
        None => arrays.push((key, vec![value], inner)),
    };
    for (c, column) in table.columns().iter().enumerate() {
        if !include(column) {
            continue;
        }
        let value = match column.kind {
            Kind::Float => json!(cells[c]),
            Kind::Flag => json!(cells[c] as u8),
            Kind::Count => json!(cells[c] as u64),
            Kind::Text { .. } => json!(table.text(rows, i, c)),
        };
        match column.json {
            Json::Own => {
                members.insert(column.name.clone(), value);
            }
            Json::In(key) => push(key, value, 0),
            Json::OwnAndIn(key) => {
                members.insert(column.name.clone(), value.clone());
                push(key, value, 0);
            }
            Json::Rows(key, n) => push(key, value, n),
        }
    }
    for (key, values, inner) in arrays {
        let array = if inner == 0 {
            Value::Array(values)
        } else {
            let rows = values.chunks(inner).map(|r| Value::Array(r.to_vec()));
            Value::Array(rows.collect())
        };
        members.insert(key.to_string(), array);
    }
    members
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::metrics::{MetricSettings, evaluate};
    use crate::output::columns::{Role, one_row, pose_table};
    use crate::robot::presets::preset;

    /// Every metric column of a per-pose map row is in the pose's JSON object with the
    /// cell the CSV and HDF5 writers get, under its name or at its place in its array.
    #[test]
    fn every_column_of_a_row_is_in_its_object_with_the_same_number() {
        let robot = preset("paper").unwrap();
        let pose = Pose::from_mm_deg([60.0, -30.0, -420.0, 4.0, -3.0, 12.0]);
        let result = evaluate(
            &robot,
            &pose,
            robot.mode,
            &MetricSettings::for_robot(&robot),
        );
        assert!(result.is_ok());
        let row = one_row(pose, result);
        let table = pose_table();
        let members = row_members(table, &row, 0, |c| c.role != Role::Dynamic);
        let mut cells = vec![0.0; table.columns().len()];
        table.fill(&row, 0, &mut cells);
        let mut at: Vec<(&str, usize)> = Vec::new();
        let mut placed = 0;
        for (c, column) in table.columns().iter().enumerate() {
            if column.role == Role::Dynamic {
                continue;
            }
            let mut found = Vec::new();
            if matches!(column.json, Json::Own | Json::OwnAndIn(_)) {
                found.push(members[&column.name].clone());
            }
            if let Json::In(key) | Json::OwnAndIn(key) | Json::Rows(key, _) = column.json {
                let k = match at.iter_mut().find(|a| a.0 == key) {
                    Some(a) => {
                        a.1 += 1;
                        a.1
                    }
                    None => {
                        at.push((key, 0));
                        0
                    }
                };
                let value = match column.json {
                    Json::Rows(_, n) => members[key][k / n][k % n].clone(),
                    _ => members[key][k].clone(),
                };
                found.push(value);
            }
            for value in found {
                placed += 1;
                match column.kind {
                    Kind::Text { .. } => {
                        assert_eq!(
                            value.as_str(),
                            Some(&*table.text(&row, 0, c)),
                            "{}",
                            column.name
                        )
                    }
                    _ => assert_eq!(value.as_f64(), Some(cells[c]), "{}", column.name),
                }
            }
        }
        // Every member is a column's (the arrays count as one each), nothing else.
        let arrays = at.len();
        let own = table
            .columns()
            .iter()
            .filter(|c| c.role != Role::Dynamic && matches!(c.json, Json::Own | Json::OwnAndIn(_)))
            .count();
        assert_eq!(members.len(), own + arrays);
        assert!(placed > table.columns().len() / 2);
        assert_eq!(members["fe_dir"].as_array().map(Vec::len), Some(3));
        assert_eq!(members["pose_mm_deg"][2], -420.0);
    }
}
