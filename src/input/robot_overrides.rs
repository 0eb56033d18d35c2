//! A study's `[robot.set]`: robot-file keys written over the robot in `robot.use`, then
//! validated as a robot file, with errors that name the `robot.set` key at fault.

use crate::input::error::KeyError;
use crate::input::robot_file;
use crate::robot::Robot;
use crate::suggest::closest;
use toml::{Table, Value};

/// Each key of `robot.set` with the robot-file field it reached (`chain.l_mm` reaches
/// `chain[1].l_mm` to `chain[6].l_mm`).
type Reached = Vec<(String, String)>;

/// The robot of `spec` with the robot-file keys of `robot.set` written over its own (see
/// [`robot_file::source_table`]), validated as a robot file.
pub fn overridden_robot(spec: &str, set: &Table) -> Result<Robot, KeyError> {
    let (table, origin, reached) = overridden(spec, set)?;
    validated(&table, &origin, &reached)
}

/// The robot file of `spec` with the keys of `set` written over it, as a TOML table (a
/// complete robot file: a design writes its best robots this way), and the origin to
/// load it with; the robot itself is not checked (see [`overridden_robot`]).
pub fn overridden_table(spec: &str, set: &Table) -> Result<(Table, String), KeyError> {
    let (table, origin, _) = overridden(spec, set)?;
    Ok((table, origin))
}

fn overridden(spec: &str, set: &Table) -> Result<(Table, String, Reached), KeyError> {
    let (mut table, origin) = robot_file::source_table(spec)
        .map_err(|e| KeyError::at("robot.use", format!("`robot.use`: {e}")))?;
    if set.contains_key("chain") && table.contains_key("hexa") && !set.contains_key("hexa") {
        table = explicit_form(&table, &origin)?;
    }
    let reached = apply_overrides(&mut table, set)?;
    Ok((table, origin, reached))
}

/// The robot of the overridden robot file `table`, an error naming the `robot.set` key
/// (of `reached`) that made it invalid.
fn validated(table: &Table, origin: &str, reached: &Reached) -> Result<Robot, KeyError> {
    robot_file::from_table(table, origin).map_err(|e| {
        let message = match &e {
            robot_file::RobotError::Invalid { message, .. } => message.clone(),
            other => other.to_string(),
        };
        match e
            .field()
            .and_then(|f| reached.iter().find(|(_, field)| field == f))
        {
            Some((key, _)) => KeyError::at(
                format!("robot.set.{key}"),
                format!("`robot.set.{key}` (robot `{origin}`): {message}"),
            ),
            None => KeyError::at(
                "robot.set",
                format!(
                    "`robot.set`: robot `{origin}` with these overrides is not a valid robot: {message}"
                ),
            ),
        }
    })
}

/// The parametric robot file `table` in the explicit form, so that `chain` keys can edit
/// it; refused when that form would not give back exactly the same robot.
fn explicit_form(table: &Table, origin: &str) -> Result<Table, KeyError> {
    let robot = robot_file::from_table(table, origin)
        .map_err(|e| KeyError::at("robot.use", format!("`robot.use`: {e}")))?;
    let explicit: Table = crate::output::robot_show::to_toml(&robot)
        .parse()
        .map_err(|e| {
            KeyError::at(
                "robot.set.chain",
                format!(
                    "`robot.set.chain`: cannot write robot `{origin}` in the explicit form: {e}"
                ),
            )
        })?;
    match robot_file::from_table(&explicit, origin) {
        // Debug shows every f64 in its shortest round-trip form: equal text, equal bits.
        Ok(back) if format!("{back:?}") == format!("{robot:?}") => Ok(explicit),
        _ => Err(KeyError::at(
            "robot.set.chain",
            format!(
                "`robot.set.chain`: robot `{origin}` is in the parametric form, and its explicit form (where `chain` keys apply) does not give back exactly the same robot: write it with `hexamap robot show {origin} --toml > robot.toml`, use that file, or set `hexa.KEY` instead"
            ),
        )),
    }
}

/// Writes the keys of `set` over the robot file `base`: top-level keys replace, tables
/// (`hexa`, `limits`, `stiffness`) are merged key by key, `chain.KEY` sets KEY in every
/// `[[chain]]` and `chain.N.KEY` in chain N (1 to 6) only, after the `chain.KEY`s.
/// `limits.theta_deg` and `stiffness.actuator_nm_per_rad` also remove the chains' own
/// actuator ranges or stiffness from `base`, so that they hold for every chain.
fn apply_overrides(base: &mut Table, set: &Table) -> Result<Reached, KeyError> {
    // Tables and top-level keys first, the chains last, so that chain keys win over
    // what `limits.theta_deg` and `stiffness.actuator_nm_per_rad` remove.
    let mut reached = apply_tables(base, set)?;
    if let Some(value) = set.get("chain") {
        reached.extend(apply_chains(base, value)?);
    }
    Ok(reached)
}

/// The keys of `set` other than `chain`, written over `base`.
fn apply_tables(base: &mut Table, set: &Table) -> Result<Reached, KeyError> {
    let mut reached = Vec::new();
    let parametric = base.contains_key("hexa");
    let form = if parametric {
        "the parametric form (a [hexa] table)"
    } else {
        "the explicit form (six [[chain]] tables)"
    };
    for (key, value) in set.iter().filter(|(k, _)| k.as_str() != "chain") {
        if !table_keys("").contains(&key.as_str()) {
            return Err(unknown_set_key(key, None));
        }
        let Some(known) = robot_file::table_keys(key) else {
            base.insert(key.clone(), value.clone());
            reached.push((key.clone(), key.clone()));
            continue;
        };
        let fail = |message: String| KeyError::at(format!("robot.set.{key}"), message);
        if key == "hexa" && !parametric {
            return Err(fail(format!(
                "`robot.set.hexa`: the robot in `robot.use` is in {form}, which has no [hexa] table: set `chain.KEY` (every chain) or `chain.N.KEY` (chain N) instead"
            )));
        }
        let Value::Table(entries) = value else {
            return Err(fail(format!(
                "`robot.set.{key}` must be a table of [{key}] keys, e.g. `{key}.{} = ...`",
                known[0]
            )));
        };
        if entries.is_empty() {
            // Nothing to set: no empty table that the robot file would not have.
            continue;
        }
        let target = base
            .entry(key.clone())
            .or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(target) = target else {
            return Err(fail(format!(
                "`robot.set.{key}`: the robot file in `robot.use` has a `{key}` that is not a table: fix the robot file"
            )));
        };
        for (k, v) in entries {
            if !known.contains(&k.as_str()) {
                return Err(unknown_set_key(k, Some(key)));
            }
            target.insert(k.clone(), v.clone());
            reached.push((format!("{key}.{k}"), format!("{key}.{k}")));
        }
        let chain_key = match key.as_str() {
            "limits" if entries.contains_key("theta_deg") => ["theta_min_deg", "theta_max_deg"],
            "stiffness" if entries.contains_key("actuator_nm_per_rad") => {
                ["stiffness_nm_per_rad", "stiffness_nm_per_rad"]
            }
            _ => continue,
        };
        if let Some(Value::Array(chains)) = base.get_mut("chain") {
            for chain in chains.iter_mut().filter_map(Value::as_table_mut) {
                for k in chain_key {
                    chain.remove(k);
                }
            }
        }
    }
    Ok(reached)
}

/// `robot.set.chain` (`value`) written over the chains of `base`: `chain.KEY` in every
/// chain, then `chain.N.KEY` in chain N.
fn apply_chains(base: &mut Table, value: &Value) -> Result<Reached, KeyError> {
    let mut reached = Vec::new();
    let chain_keys = table_keys("chain");
    let fail = |key: String, message: String| KeyError::at(format!("robot.set.{key}"), message);
    let Value::Table(entries) = value else {
        return Err(fail(
            "chain".into(),
            "`robot.set.chain` must be a table: `chain.KEY = ...` sets KEY in every chain, `chain.N.KEY = ...` in chain N (1 to 6)".to_string(),
        ));
    };
    if base.contains_key("hexa") {
        return Err(KeyError::at(
            "robot.set",
            "`robot.set` gives both `hexa` and `chain` keys: `hexa` keys edit the robot in the parametric form, `chain` keys in the explicit form (as `hexamap robot show --toml` writes it): set one or the other",
        ));
    }
    let Some(Value::Array(chains)) = base.get_mut("chain") else {
        return Err(fail(
            "chain".into(),
            "`robot.set.chain`: the robot file in `robot.use` has no [[chain]] tables to set: fix the robot file".to_string(),
        ));
    };
    let numbered = |k: &str| {
        k.parse::<usize>()
            .ok()
            .filter(|n| (1..=crate::robot::CHAINS).contains(n) && k == n.to_string())
    };
    for (k, v) in entries.iter().filter(|(k, _)| numbered(k).is_none()) {
        if !chain_keys.contains(&k.as_str()) {
            return Err(unknown_set_key(k, Some("chain")));
        }
        for (j, chain) in chains.iter_mut().enumerate() {
            if let Some(chain) = chain.as_table_mut() {
                chain.insert(k.clone(), v.clone());
                reached.push((format!("chain.{k}"), format!("chain[{}].{k}", j + 1)));
            }
        }
    }
    for (k, v) in entries.iter() {
        let Some(n) = numbered(k) else { continue };
        let Value::Table(own) = v else {
            return Err(fail(
                format!("chain.{k}"),
                format!(
                    "`robot.set.chain.{k}` must be a table of chain keys, e.g. `chain.{k}.l_mm = 300`"
                ),
            ));
        };
        let Some(chain) = chains.get_mut(n - 1).and_then(Value::as_table_mut) else {
            return Err(fail(
                format!("chain.{k}"),
                format!(
                    "`robot.set.chain.{k}`: the robot file in `robot.use` has no chain {n}: fix the robot file"
                ),
            ));
        };
        for (kk, vv) in own {
            if !chain_keys.contains(&kk.as_str()) {
                return Err(unknown_set_key(kk, Some(&format!("chain.{k}"))));
            }
            chain.insert(kk.clone(), vv.clone());
            reached.push((format!("chain.{k}.{kk}"), format!("chain[{n}].{kk}")));
        }
    }
    Ok(reached)
}

/// The keys a robot-file table accepts (`""`: the top level).
fn table_keys(table: &str) -> Vec<&'static str> {
    robot_file::table_keys(table).unwrap_or_default()
}

/// "`robot.set.limits.thta_deg` is not a key of a robot file's [limits] table: did you
/// mean `theta_deg`? ..." `table` is where the key sat (`None`: directly in `robot.set`).
fn unknown_set_key(key: &str, table: Option<&str>) -> KeyError {
    let tables = ["hexa", "chain", "limits", "stiffness"];
    let (path, place, known) = match table {
        None => (
            format!("robot.set.{key}"),
            "top level".to_string(),
            robot_file::table_keys("").unwrap_or_default(),
        ),
        Some(t) => {
            // `chain.3` takes the keys of `chain`.
            let kind = t.split('.').next().unwrap_or(t);
            let mut known = robot_file::table_keys(kind).unwrap_or_default();
            if t == "chain" {
                known.extend(["1", "2", "3", "4", "5", "6"]);
            }
            let place = if kind == "chain" {
                "[[chain]] tables".to_string()
            } else {
                format!("[{kind}] table")
            };
            (format!("robot.set.{t}.{key}"), place, known)
        }
    };
    let mut message = format!("unknown key `{path}`: not a key of a robot file's {place}");
    // A key of another table written in the wrong place.
    let homes: Vec<String> = tables
        .iter()
        .filter(|t| Some(**t) != table.map(|t| t.split('.').next().unwrap_or(t)))
        .filter(|t| robot_file::table_keys(t).unwrap_or_default().contains(&key))
        .map(|t| format!("`{t}.{key}`"))
        .collect();
    if !homes.is_empty() {
        message.push_str(&format!(
            ": it belongs in another table, write {}",
            homes.join(" or ")
        ));
    } else if table == Some("chain") && key.parse::<i64>().is_ok() {
        message.push_str(": the chains are numbered 1 to 6");
    } else if let Some(best) = closest(key, known.iter().copied()) {
        message.push_str(&format!(": did you mean `{best}`?"));
    } else {
        message.push_str(": remove it or fix its name");
    }
    message.push_str(&format!(" (allowed there: {})", known.join(", ")));
    KeyError::at(path, message)
}
