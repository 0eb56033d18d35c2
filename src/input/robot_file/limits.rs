//! `[limits]`, `[stiffness]` and the chains' own ranges, stiffness and mounting axes.

use super::RobotError;
use super::geometry::ChainExtras;
use super::keys::{LIMITS_KEYS, STIFFNESS_KEYS};
use super::reach_within_ranges;
use super::reader::{Reader, Section, show_vec};
use crate::kinematics::inverse::IkSolution;
use crate::kinematics::limits::centred_mounting_axes;
use crate::kinematics::pose::Pose;
use crate::robot::presets::DEFAULT_ACTUATOR_STIFFNESS;
use crate::robot::{CHAINS, Limits, Robot};
use crate::units::{deg, mm};
use toml::Value;

/// An actuator range and the fields it came from (for messages).
#[derive(Clone, Copy)]
pub(super) struct Bound {
    pub(super) value: f64,
    pub(super) field: &'static str,
    pub(super) chain_level: bool,
}

impl Reader<'_> {
    /// The `[limits]` table and the chains' own ranges; the mounting axes stay at their
    /// defaults here. Also returns `home_mm_deg` when given.
    pub(super) fn limits(
        &self,
        top: &Section,
        extras: &[ChainExtras; CHAINS],
    ) -> Result<(Limits, Option<[f64; 6]>), RobotError> {
        let mut limits = Limits::none();
        let mut home = None;
        let mut common_theta = None;
        if let Some(s) = self.table(top, "limits", LIMITS_KEYS)? {
            if let Some([min, max]) = self.numbers::<2>(&s, "theta_deg")? {
                let field = s.field("theta_deg");
                for (x, which) in [(min, "minimum"), (max, "maximum")] {
                    self.check_theta(&field, which, x)?;
                }
                if min >= max {
                    return Err(self.invalid(
                        &field,
                        format!(
                            "`{field}` = [{min}, {max}]: the minimum must be less than the maximum: write [min, max] with min < max"
                        ),
                    ));
                }
                common_theta = Some((min, max));
            }
            limits.cone_pa = self.cone(&s, "cone_pa_deg")?;
            limits.cone_pi = self.cone(&s, "cone_pi_deg")?;
            limits.rod_diameter = match self.positive(&s, "rod_diameter_mm")? {
                Some(d) => Some(mm(self.physical_length(&s.field("rod_diameter_mm"), d)?)),
                None => None,
            };
            home = self.numbers::<6>(&s, "home_mm_deg")?;
        }
        for (j, extra) in extras.iter().enumerate() {
            limits.theta[j] = self.chain_theta(j, extra, common_theta)?;
        }
        Ok((limits, home))
    }

    /// The `[stiffness]` table, then the chains' own values.
    pub(super) fn stiffness(
        &self,
        top: &Section,
        extras: &[ChainExtras; CHAINS],
    ) -> Result<[f64; CHAINS], RobotError> {
        let mut stiffness = [DEFAULT_ACTUATOR_STIFFNESS; CHAINS];
        if let Some(s) = self.table(top, "stiffness", STIFFNESS_KEYS)? {
            let key = "actuator_nm_per_rad";
            let (field, what) = (s.field(key), s.what(key));
            match self.required(&s, key, s.get(key))? {
                Value::Array(items) => {
                    if items.len() != CHAINS {
                        return Err(self.invalid(
                            &field,
                            format!(
                                "`{field}` must be one number or an array of {CHAINS} numbers (one per chain), found an array of {} value(s)",
                                items.len()
                            ),
                        ));
                    }
                    for (j, item) in items.iter().enumerate() {
                        let label = format!("value for chain {}", j + 1);
                        let k = self.element_number(&field, what, &label, item)?;
                        stiffness[j] = self.positive_stiffness(&field, what, Some(&label), k)?;
                    }
                }
                other => {
                    let k = self.value_number(&field, what, other)?;
                    stiffness = [self.positive_stiffness(&field, what, None, k)?; CHAINS];
                }
            }
        }
        for (j, extra) in extras.iter().enumerate() {
            if let Some(k) = extra.stiffness {
                stiffness[j] = k;
            }
        }
        Ok(stiffness)
    }

    /// The mounting axes: the file's own, else centred at the home pose when the file
    /// gives one or sets a cone, else the defaults of [`Limits::none`].
    pub(super) fn mounting_axes(
        &self,
        robot: &mut Robot,
        home: Option<[f64; 6]>,
        extras: &[ChainExtras; CHAINS],
    ) -> Result<(), RobotError> {
        let needs_home =
            home.is_some() || robot.limits.cone_pa.is_some() || robot.limits.cone_pi.is_some();
        let all_axes_given = extras
            .iter()
            .all(|x| x.pa_axis.is_some() && x.pi_axis.is_some());
        if needs_home && !all_axes_given {
            let solution = self.home_solution(robot, home)?;
            let (pa, pi) = centred_mounting_axes(robot, &solution);
            robot.limits.pa_axis = pa.map(|v| v.normalize());
            robot.limits.pi_axis = pi.map(|v| v.normalize());
        } else if home.is_some() {
            // Every axis is given, so the home pose is not used; it must still be valid.
            self.home_solution(robot, home)?;
        }
        for (j, extra) in extras.iter().enumerate() {
            if let Some(axis) = extra.pa_axis {
                robot.limits.pa_axis[j] = axis;
            }
            if let Some(axis) = extra.pi_axis {
                robot.limits.pi_axis[j] = axis;
            }
        }
        Ok(())
    }

    pub(super) fn check_theta(&self, field: &str, which: &str, x: f64) -> Result<(), RobotError> {
        if !(-180.0..=180.0).contains(&x) {
            return Err(self.invalid(
                field,
                format!("`{field}`: the {which} {x}° is outside [-180, 180]: actuator angles are measured in (-180°, 180°]"),
            ));
        }
        Ok(())
    }

    pub(super) fn cone(&self, section: &Section, key: &str) -> Result<Option<f64>, RobotError> {
        let Some(x) = self.number(section, key)? else {
            return Ok(None);
        };
        if x <= 0.0 || x >= 180.0 {
            let field = section.field(key);
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must lie strictly between 0 and 180 degrees ({}), found {x}",
                    section.what(key)
                ),
            ));
        }
        Ok(Some(deg(x)))
    }

    pub(super) fn stiffness_value(
        &self,
        field: &str,
        what: &str,
        value: &Value,
    ) -> Result<f64, RobotError> {
        let k = self.value_number(field, what, value)?;
        self.positive_stiffness(field, what, None, k)
    }

    /// `k` must be > 0; `label` names the element of an array.
    pub(super) fn positive_stiffness(
        &self,
        field: &str,
        what: &str,
        label: Option<&str>,
        k: f64,
    ) -> Result<f64, RobotError> {
        if k <= 0.0 {
            let subject = match label {
                Some(label) => format!("the {label} of `{field}`"),
                None => format!("`{field}`"),
            };
            return Err(self.invalid(
                field,
                format!(
                    "{subject} must be positive ({what}), found {k}: give a value greater than 0"
                ),
            ));
        }
        Ok(k)
    }

    /// The actuator range of chain `j` (0-based): its own bounds over the common ones.
    pub(super) fn chain_theta(
        &self,
        j: usize,
        extra: &ChainExtras,
        common: Option<(f64, f64)>,
    ) -> Result<Option<(f64, f64)>, RobotError> {
        let pick = |own: Option<f64>, field: &'static str, common: Option<f64>| match own {
            Some(value) => Some(Bound {
                value,
                field,
                chain_level: true,
            }),
            None => common.map(|value| Bound {
                value,
                field: "theta_deg",
                chain_level: false,
            }),
        };
        let min = pick(extra.theta_min, "theta_min_deg", common.map(|c| c.0));
        let max = pick(extra.theta_max, "theta_max_deg", common.map(|c| c.1));
        let name = |b: &Bound| {
            if b.chain_level {
                format!("chain[{}].{}", j + 1, b.field)
            } else {
                format!("limits.{}", b.field)
            }
        };
        match (min, max) {
            (None, None) => Ok(None),
            (Some(b), None) | (None, Some(b)) => {
                let field = name(&b);
                let other = if b.field == "theta_min_deg" {
                    "theta_max_deg"
                } else {
                    "theta_min_deg"
                };
                Err(self.invalid(
                    &field,
                    format!(
                        "`{field}` is given without `chain[{}].{other}`: give both bounds of the actuator range, or set `limits.theta_deg`",
                        j + 1
                    ),
                ))
            }
            (Some(lo), Some(hi)) => {
                if lo.value >= hi.value {
                    let field = if lo.chain_level { name(&lo) } else { name(&hi) };
                    return Err(self.invalid(
                        &field,
                        format!(
                            "actuator range of chain {}: the minimum `{}` = {} must be less than the maximum `{}` = {}: make min < max",
                            j + 1,
                            name(&lo),
                            lo.value,
                            name(&hi),
                            hi.value
                        ),
                    ));
                }
                Ok(Some((deg(lo.value), deg(hi.value))))
            }
        }
    }

    /// The inverse kinematics at the home pose (given, or the default one).
    pub(super) fn home_solution(
        &self,
        robot: &Robot,
        home: Option<[f64; 6]>,
    ) -> Result<IkSolution, RobotError> {
        let field = "limits.home_mm_deg";
        match home {
            Some(values) => reach_within_ranges(robot, &Pose::from_mm_deg(values)).map_err(|why| {
                self.invalid(
                    field,
                    format!(
                        "`{field}` = {} is not reachable in mode {}: {why}: give a home pose the robot reaches (the unset mounting axes are centred there)",
                        show_vec(&values),
                        robot.mode.name()
                    ),
                )
            }),
            None => crate::metrics::home::home_pose(robot, robot.mode)
                .and_then(|pose| reach_within_ranges(robot, &pose).ok())
                .ok_or_else(|| {
                    self.invalid(
                        field,
                        format!(
                            "no pose on the central axis (x = y = 0, zero orientation) is reachable in mode {} within the actuator ranges, so the mounting axes cannot be centred there: set `{field}` to a reachable pose",
                            robot.mode.name()
                        ),
                    )
                }),
        }
    }
}
