//! The `[sampler]` and `[orientations]` sections: the poses of a study, and where in the
//! file a sampler error is.

use super::sections::{AxisSection, OrientationsSection, SamplerSection};
use crate::input::error::{KeyError, line_of_key};
use crate::metrics::reduced::OrientationSet;
use crate::sampling::{
    AxisRange, COORDINATES, Grid, PoseList, RandomBox, Sampler, SobolBox, Spacing,
};
use crate::suggest::with_suggestion;
use crate::units::{deg, mm};
use serde::Deserialize;
use std::path::Path;

/// The error inside `[sampler]` located at its key. serde reads the sampler (a tagged
/// enum) from a buffer, so its errors point at the `[sampler]` header and a type error
/// does not name its key; each grid axis, then the section, is read again on its own,
/// and a key whose removal changes the error is the one at fault. `None` when the
/// sampler is not where the study fails.
pub(super) fn sampler_error(text: &str) -> Option<KeyError> {
    let table: toml::Table = text.parse().ok()?;
    let sampler = table.get("sampler")?.as_table()?;
    let culprit = |t: &toml::Table, read: &dyn Fn(toml::Value) -> Result<(), String>| {
        let message = read(toml::Value::Table(t.clone())).err()?;
        if let Some(unknown) = unknown_field(&message) {
            return Some((message.clone(), Some(unknown.to_string())));
        }
        // `kind` last: without the tag every message changes, whichever key is wrong.
        let mut keys: Vec<&String> = t.keys().filter(|k| *k != "kind").collect();
        keys.extend(t.keys().filter(|k| *k == "kind"));
        let key = keys.into_iter().find(|k| {
            let mut without = t.clone();
            without.remove(*k);
            read(toml::Value::Table(without)).err().as_ref() != Some(&message)
        });
        Some((message, key.cloned()))
    };
    let read_axis = |v: toml::Value| {
        AxisSection::deserialize(v)
            .map(|_| ())
            .map_err(|e| e.message().to_string())
    };
    let axes = sampler.get("axis").and_then(|a| a.as_array());
    for (k, axis) in axes.into_iter().flatten().enumerate() {
        let Some(axis) = axis.as_table() else {
            continue;
        };
        if let Some((message, key)) = culprit(axis, &read_axis) {
            let at = key
                .as_deref()
                .and_then(|key| line_of_key(text, "[[sampler.axis]]", k, key));
            return Some(located(
                "sampler.axis",
                Some(k),
                key.as_deref(),
                at,
                &message,
            ));
        }
    }
    let read_sampler = |v: toml::Value| {
        SamplerSection::deserialize(v)
            .map(|_| ())
            .map_err(|e| e.message().to_string())
    };
    let (message, key) = culprit(sampler, &read_sampler)?;
    let at = key
        .as_deref()
        .and_then(|key| line_of_key(text, "[sampler]", 0, key));
    // A key of another kind of sampler is not a typo: say whose it is.
    let owners: Vec<&str> = SAMPLER_KEYS
        .iter()
        .filter(|(_, keys)| key.as_deref().is_some_and(|k| keys.contains(&k)))
        .map(|(kind, _)| *kind)
        .collect();
    let kind = sampler.get("kind").and_then(|k| k.as_str()).unwrap_or("?");
    // A key of this very kind has a wrong value: that is the message.
    if let (Some(key), false) = (&key, owners.is_empty() || owners.contains(&kind)) {
        let message = format!(
            "`sampler` (line {}): `{key}` is a key of {} samplers, not of `kind = \"{kind}\"`: remove it, or change `kind`",
            at.map_or("?".to_string(), |l| l.to_string()),
            owners
                .iter()
                .map(|o| format!("`{o}`"))
                .collect::<Vec<_>>()
                .join(" and ")
        );
        return Some(KeyError::at(format!("sampler.{key}"), message).on_line(at));
    }
    // A grid without axes: say what a grid needs, not which key serde was reading.
    if kind == "grid" && message.starts_with("missing field `axis`") {
        let message = "`sampler`: a grid needs at least one `[[sampler.axis]]` table (`coordinate`, `from`, `to` and `steps` or `step`), one per coordinate that varies: add one, or use `kind = \"list\"` for single poses";
        return Some(KeyError::at("sampler.axis", message));
    }
    Some(located("sampler", None, key.as_deref(), at, &message))
}

/// The keys of each kind of sampler (besides `kind`), as [`SamplerSection`] reads them.
const SAMPLER_KEYS: [(&str, &[&str]); 5] = [
    ("grid", &["fixed", "axis"]),
    ("path", &["from", "to", "points"]),
    ("random", &["low", "high", "count", "seed"]),
    ("sobol", &["low", "high", "count", "skip", "seed"]),
    ("list", &["file"]),
];

/// The name in serde's "unknown field `name`, expected …".
fn unknown_field(message: &str) -> Option<&str> {
    message.strip_prefix("unknown field `")?.split('`').next()
}

/// "`sampler.axis` 2, `steps` (line 14): invalid type: …", of the key
/// `sampler.axis[2].steps`.
fn located(
    section: &str,
    axis: Option<usize>,
    key: Option<&str>,
    line: Option<usize>,
    message: &str,
) -> KeyError {
    let mut path = section.to_string();
    if let Some(k) = axis {
        path += &format!("[{}]", k + 1);
    }
    if let Some(key) = key {
        path += &format!(".{key}");
    }
    let mut place = format!("`{section}`");
    if let Some(k) = axis {
        place += &format!(" {} (the {} `[[{section}]]`)", k + 1, ordinal(k + 1));
    }
    // An unknown key names itself in the message.
    if let Some(key) = key.filter(|key| !message.contains(&format!("`{key}`"))) {
        place += &format!(", `{key}`");
    }
    if let Some(line) = line {
        place += &format!(" (line {line})");
    }
    KeyError::at(
        path,
        format!("{place}: {}", in_words(&with_suggestion(message), key)),
    )
    .on_line(line)
}

/// serde's names of integer types in words: what `key` takes (a count of points or
/// steps is at least 1).
fn in_words(message: &str, key: Option<&str>) -> String {
    let unsigned = match key {
        Some("count" | "points" | "steps") => ", expected a whole number, 1 or more",
        _ => ", expected a whole number, 0 or more",
    };
    message
        .replace(
            " as i128, expected i64",
            " (too large), expected a whole number",
        )
        .replace(", expected u64", unsigned)
        .replace(", expected i64", ", expected a whole number")
}

fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

fn to_si(values: [f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| if k < 3 { mm(values[k]) } else { deg(values[k]) })
}

fn coordinate_to_si(coordinate: usize, value: f64) -> f64 {
    if coordinate < 3 {
        mm(value)
    } else {
        deg(value)
    }
}

/// The sampler of `[sampler]`, a list's file relative to `base`.
pub(super) fn sampler(section: &SamplerSection, base: &Path) -> Result<Sampler, KeyError> {
    let fail = |e: &dyn std::fmt::Display| KeyError::at("sampler", format!("`sampler`: {e}"));
    match section {
        SamplerSection::Grid { fixed, axis } => {
            let mut ranges = Vec::new();
            for a in axis {
                let coordinate = COORDINATES
                    .iter()
                    .position(|c| *c == a.coordinate)
                    .ok_or_else(|| {
                        fail(&format!(
                            "axis coordinate \"{}\": use one of {COORDINATES:?}",
                            a.coordinate
                        ))
                    })?;
                let spacing = match (a.steps, a.step) {
                    (Some(n), None) => Spacing::Steps(n),
                    (None, Some(s)) => Spacing::Step(coordinate_to_si(coordinate, s)),
                    _ => {
                        return Err(fail(&format!(
                            "axis `{}`: give exactly one of `steps` or `step`",
                            a.coordinate
                        )));
                    }
                };
                ranges.push(AxisRange::new(
                    coordinate,
                    coordinate_to_si(coordinate, a.from),
                    coordinate_to_si(coordinate, a.to),
                    spacing,
                ));
            }
            Grid::new(&ranges, to_si(*fixed))
                .map(Sampler::Grid)
                .map_err(|e| fail(&e))
        }
        SamplerSection::Path { from, to, points } => crate::sampling::Path::new(
            crate::kinematics::Pose::from_mm_deg(*from),
            crate::kinematics::Pose::from_mm_deg(*to),
            *points,
        )
        .map(Sampler::Path)
        .map_err(|e| fail(&e)),
        SamplerSection::Random {
            low,
            high,
            count,
            seed,
        } => RandomBox::new(to_si(*low), to_si(*high), *count, *seed)
            .map(Sampler::Random)
            .map_err(|e| fail(&e)),
        SamplerSection::Sobol {
            low,
            high,
            count,
            skip,
            seed,
        } => SobolBox::new(to_si(*low), to_si(*high), *count, *skip, *seed)
            .map(Sampler::Sobol)
            .map_err(|e| fail(&e)),
        SamplerSection::List { file } => PoseList::from_csv(&base.join(file))
            .map(Sampler::List)
            .map_err(|e| fail(&e)),
    }
}

/// The orientation set of `[orientations]`, when there is one: only over a sampler
/// (`section`, read as `sampler`) of positions.
pub(super) fn orientations(
    orientations: Option<&OrientationsSection>,
    section: &SamplerSection,
    sampler: &Sampler,
) -> Result<Option<OrientationSet>, KeyError> {
    let Some(orientations) = orientations else {
        return Ok(None);
    };
    let listed_angles = matches!(sampler, Sampler::List(_))
        && (0..sampler.len()).any(|i| sampler.pose(i).rpy != crate::robot::Vec3::zeros());
    if !positions_only(section) || listed_angles {
        return Err(KeyError::at(
            "orientations",
            "`orientations`: the sampler must give positions only (no roll, pitch or yaw: grid axes over x, y, z and zero fixed angles; zero angles in path, random, sobol and list samplers), since every position is evaluated over the orientation set",
        ));
    }
    orientation_set(orientations).map(Some)
}

fn orientation_set(section: &OrientationsSection) -> Result<OrientationSet, KeyError> {
    let fail =
        |e: &dyn std::fmt::Display| KeyError::at("orientations", format!("`orientations`: {e}"));
    let axis = |a: Option<[f64; 3]>| {
        a.map_or((0.0, 0.0, 1), |[from, to, steps]| {
            (deg(from), deg(to), steps as i64)
        })
    };
    match (
        &section.list,
        section.roll.or(section.pitch).or(section.yaw),
    ) {
        (None, None) => Err(fail(
            &"the table is empty, which would evaluate every position at the one orientation [0, 0, 0]: give `roll`, `pitch` and/or `yaw` = [from, to, steps] in degrees, or `list` = [[roll, pitch, yaw], ...]; or remove [orientations] for a map of single poses",
        )),
        (Some(_), Some(_)) => Err(fail(
            &"give either `list` or `roll`/`pitch`/`yaw` grids, not both",
        )),
        (Some(list), None) => OrientationSet::from_list(list.iter().map(|o| o.map(deg)).collect())
            .map_err(|e| fail(&e)),
        (None, _) => {
            for (name, a) in [
                ("roll", section.roll),
                ("pitch", section.pitch),
                ("yaw", section.yaw),
            ] {
                if let Some([_, _, steps]) = a
                    && (steps.fract() != 0.0 || steps < 1.0)
                {
                    return Err(fail(&format!(
                        "`{name}` = [from, to, steps]: steps must be a whole number, at least 1, got {steps}"
                    )));
                }
            }
            OrientationSet::grid(axis(section.roll), axis(section.pitch), axis(section.yaw))
                .map_err(|e| fail(&e))
        }
    }
}

/// True when no pose of the sampler has a non-zero orientation.
fn positions_only(section: &SamplerSection) -> bool {
    let zero_angles = |p: &[f64; 6]| p[3..].iter().all(|a| *a == 0.0);
    match section {
        SamplerSection::Grid { fixed, axis } => {
            zero_angles(fixed)
                && axis
                    .iter()
                    .all(|a| ["x", "y", "z"].contains(&a.coordinate.as_str()))
        }
        SamplerSection::Path { from, to, .. } => zero_angles(from) && zero_angles(to),
        SamplerSection::Random { low, high, .. } | SamplerSection::Sobol { low, high, .. } => {
            zero_angles(low) && zero_angles(high)
        }
        // Checked pose by pose once the list is read.
        SamplerSection::List { .. } => true,
    }
}
