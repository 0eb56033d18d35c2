//! The `[metrics]`, `[dynamics]` and `[atlas]` sections: what the metrics depend on.

use super::Tolerances;
use super::sections::{AtlasSection, DynamicsSection, LengthSetting, MetricsSection};
use crate::input::error::KeyError;
use crate::input::values;
use crate::metrics::{MetricSettings, Thresholds};
use crate::robot::Robot;
use crate::suggest::closest;
use crate::units::deg;

/// The `[metrics]` settings, the robot's defaults where absent.
pub(super) fn settings(
    section: &MetricsSection,
    robot: &Robot,
) -> Result<MetricSettings, KeyError> {
    let fail = |key: &str, message: String| KeyError::at(format!("metrics.{key}"), message);
    let mut settings = MetricSettings::for_robot(robot);
    match &section.length {
        None => {}
        Some(LengthSetting::Named(name)) if name == "arm" => {}
        Some(LengthSetting::Named(name)) => {
            return Err(fail(
                "length",
                format!("`metrics.length` = \"{name}\": use \"arm\" or a length in mm"),
            ));
        }
        Some(LengthSetting::Millimetres(value)) => {
            settings.length = values::length(*value)
                .map_err(|e| fail("length", format!("`metrics.length` = {value}: {e}")))?;
        }
    }
    if let Some([low, high]) = section.band {
        settings.band = values::band(low, high)
            .map_err(|e| fail("band", format!("`metrics.band` = [{low}, {high}]: {e}")))?;
    }
    let defaults = Thresholds::default();
    let positive = |name: &str, value: Option<f64>, default: f64| match value {
        None => Ok(default),
        Some(v) if v > 0.0 && v.is_finite() => Ok(v),
        Some(v) => Err(fail(
            name,
            format!("`metrics.{name}` = {v}: must be a positive number"),
        )),
    };
    settings.thresholds = Thresholds {
        ti: positive("ti_threshold", section.ti_threshold, defaults.ti)?,
        det_jx_n: positive("det_threshold", section.det_threshold, defaults.det_jx_n)?,
        cond: positive("cond_threshold", section.cond_threshold, defaults.cond)?,
    };
    Ok(settings)
}

/// The `[dynamics]` settings and the columns they write (canonical order, reduced ones
/// when `reduced`).
pub(super) fn dynamics(
    section: &DynamicsSection,
    robot: &Robot,
    reduced: bool,
) -> Result<(crate::metrics::dynamic::DynamicSettings, Vec<String>), KeyError> {
    use crate::metrics::dynamic::DynamicMetric;
    let fail = |key: &str, message: String| KeyError::at(format!("dynamics.{key}"), message);
    let names: Vec<&str> = DynamicMetric::ALL.iter().map(|m| m.name()).collect();
    let known = names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ");
    if section.metrics.is_empty() {
        return Err(fail(
            "metrics",
            format!(
                "`dynamics.metrics` is empty: list at least one of {known}, or remove [dynamics]"
            ),
        ));
    }
    let mut chosen = Vec::new();
    for name in &section.metrics {
        let Some(metric) = DynamicMetric::from_name(name) else {
            let hint = match closest(name, names.iter().copied()) {
                Some(best) => format!("did you mean \"{best}\"?"),
                None => format!("use one of {known}"),
            };
            return Err(fail(
                "metrics",
                format!("`dynamics.metrics`: unknown dynamic metric \"{name}\" ({hint})"),
            ));
        };
        if chosen.contains(&metric) {
            return Err(fail(
                "metrics",
                format!("`dynamics.metrics`: \"{name}\" is listed twice: list each metric once"),
            ));
        }
        if reduced && metric.reduced_column().is_none() {
            return Err(fail(
                "metrics",
                format!(
                    "`dynamics.metrics`: \"{name}\" (one column per actuator) has no reduced form: with [orientations] use \"tau_hold_max\" (its max over the orientations) or remove [orientations]"
                ),
            ));
        }
        chosen.push(metric);
    }
    if robot.mass.is_none() {
        return Err(fail(
            "metrics",
            format!(
                "`dynamics.metrics`: robot `{}` has no mass model, which the dynamic metrics need: add a [mass] table to its robot file (see README, Inverse dynamics), use a robot with one (the `paper` preset has assumed masses), or remove [dynamics]",
                robot.name
            ),
        ));
    }
    let accel = chosen.contains(&DynamicMetric::TauAccelMax);
    let magnitude = |key: &str, unit: &str, value: Option<f64>| match value {
        Some(v) if !(v >= 0.0 && v.is_finite()) => Err(fail(
            key,
            format!("`dynamics.{key}` = {v}: must be a finite number of {unit}, at least 0"),
        )),
        Some(v) if !accel => Err(fail(
            key,
            format!(
                "`dynamics.{key}` = {v} is used only by \"tau_accel_max\": add it to `metrics` or remove `{key}`"
            ),
        )),
        other => Ok(other),
    };
    let linear = magnitude("accel_mps2", "m/s²", section.accel_mps2)?;
    let angular = magnitude(
        "angular_accel_degps2",
        "deg/s²",
        section.angular_accel_degps2,
    )?;
    let settings = crate::metrics::dynamic::DynamicSettings {
        accel: match (accel, linear) {
            (true, None) => {
                return Err(fail(
                    "accel_mps2",
                    "`dynamics.accel_mps2` is missing: \"tau_accel_max\" needs the magnitude of the platform's acceleration, e.g. `accel_mps2 = 10.0` (m/s²)".to_string(),
                ));
            }
            (_, value) => value.unwrap_or(0.0),
        },
        angular_accel: deg(angular.unwrap_or(0.0)),
    };
    let columns = DynamicMetric::ALL
        .into_iter()
        .filter(|m| chosen.contains(m))
        .flat_map(|m| {
            if reduced {
                m.reduced_column().into_iter().collect()
            } else {
                m.columns()
            }
        })
        .collect();
    Ok((settings, columns))
}

/// The `[atlas]` tolerances, defaults where absent.
pub(super) fn atlas_tolerances(section: AtlasSection) -> Result<Tolerances, KeyError> {
    let defaults = Tolerances::default();
    let positive = |name: &str, unit: &str, value: Option<f64>, default: f64| match value {
        None => Ok(default),
        Some(v) if v > 0.0 && v.is_finite() => Ok(v),
        Some(v) => Err(KeyError::at(
            format!("atlas.{name}"),
            format!(
                "`atlas.{name}` = {v}: must be a positive number of {unit} (default {default})"
            ),
        )),
    };
    Ok(Tolerances {
        mm: positive("tolerance_mm", "mm", section.tolerance_mm, defaults.mm)?,
        deg: positive(
            "tolerance_deg",
            "degrees",
            section.tolerance_deg,
            defaults.deg,
        )?,
    })
}
