//! The geometry: the top level of a robot file, then its parametric form ([hexa]) or
//! its explicit form (six [[chain]] tables).

use super::RobotError;
use super::keys::{CHAIN_KEYS, HEXA_KEYS, TOP_KEYS};
use super::reader::{ROUNDING, Reader, Section, UNIT_TOLERANCE, found, show_vec, unknown_value};
use crate::robot::parametric::{Pairing, ParametricHexa};
use crate::robot::{CHAINS, Chain, Robot, Vec3, WorkingMode};
use crate::units::mm;
use std::path::Path;
use toml::{Table, Value};

/// What a chain of the explicit form adds to the geometry.
#[derive(Default, Clone, Copy)]
pub(super) struct ChainExtras {
    pub(super) theta_min: Option<f64>,
    pub(super) theta_max: Option<f64>,
    pub(super) pa_axis: Option<Vec3>,
    pub(super) pi_axis: Option<Vec3>,
    pub(super) stiffness: Option<f64>,
}

impl Reader<'_> {
    pub(super) fn robot(&self, table: &Table) -> Result<Robot, RobotError> {
        let top = Section {
            table,
            prefix: String::new(),
            place: "the top level".into(),
            keys: TOP_KEYS,
        };
        self.check_keys(&top)?;

        if let Some(value) = top.get("version")
            && value.as_integer() != Some(1)
        {
            return Err(self.invalid(
                "version",
                format!(
                    "`version` must be 1, the only robot file version this hexamap reads, found {}",
                    found(value)
                ),
            ));
        }
        let name = match self.string(&top, "name")? {
            Some(name) if name.trim().is_empty() => {
                return Err(self.invalid("name", "`name` must not be empty: give the robot a name, or remove the key to use the file name".into()));
            }
            Some(name) => name.to_string(),
            None => Path::new(self.origin)
                .file_stem()
                .map_or_else(|| "robot".to_string(), |s| s.to_string_lossy().into_owned()),
        };
        let mode = match self.string(&top, "mode")? {
            None => WorkingMode::ElbowOut,
            Some(text) => WorkingMode::from_name(text).ok_or_else(|| {
                let names = ["elbow-out", "elbow-in"];
                self.invalid("mode", unknown_value("mode", "mode", text, &names))
            })?,
        };

        let (chains, extras) = match (top.get("hexa"), top.get("chain")) {
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    "hexa",
                    "the file has both a [hexa] table (parametric form) and [[chain]] tables (explicit form): keep exactly one of them".into(),
                ));
            }
            (None, None) => {
                return Err(self.invalid(
                    "hexa",
                    "the file has no geometry: add a [hexa] table (parametric form) or six [[chain]] tables (explicit form)".into(),
                ));
            }
            (Some(value), None) => (self.parametric(value)?, [ChainExtras::default(); CHAINS]),
            (None, Some(value)) => self.explicit(value)?,
        };

        self.distinct_chains(&chains, top.has("hexa"))?;
        let (limits, home) = self.limits(&top, &extras)?;
        let actuator_stiffness = self.stiffness(&top, &extras)?;
        let mass = self.mass(&top)?;
        let mut robot = Robot {
            name,
            chains,
            mode,
            limits,
            actuator_stiffness,
            mass,
        };
        self.mounting_axes(&mut robot, home, &extras)?;
        Ok(robot)
    }

    pub(super) fn parametric(&self, value: &Value) -> Result<[Chain; CHAINS], RobotError> {
        let Value::Table(table) = value else {
            return Err(self.wrong_type(
                "hexa",
                "a table, written as a [hexa] section",
                "the parametric form",
                value,
            ));
        };
        let s = Section {
            table,
            prefix: "hexa.".into(),
            place: "[hexa]".into(),
            keys: HEXA_KEYS,
        };
        self.check_keys(&s)?;
        let length = |key: &str| -> Result<f64, RobotError> {
            let value = self.positive(&s, key)?;
            let value = self.required(&s, key, value)?;
            self.physical_length(&s.field(key), value).map(mm)
        };
        let rb = length("rb_mm")?;
        let db = length("db_mm")?;
        let rp = length("rp_mm")?;
        let dp = length("dp_mm")?;
        let l = length("l_mm")?;
        let h = length("h_mm")?;
        let tool_mm = self.number(&s, "tool_mm")?;
        let tool_mm = self.required(&s, "tool_mm", tool_mm)?;
        let tool = mm(self.physical_coordinates(&s.field("tool_mm"), &[tool_mm])?[0]);
        let pairing_text = self.string(&s, "pairing")?;
        let pairing_text = self.required(&s, "pairing", pairing_text)?;
        let pairing = Pairing::from_name(pairing_text).ok_or_else(|| {
            self.invalid(
                "hexa.pairing",
                unknown_value(
                    "pairing",
                    "hexa.pairing",
                    pairing_text,
                    &["direct", "crossed"],
                ),
            )
        })?;
        Ok(ParametricHexa {
            rb,
            db,
            rp,
            dp,
            l,
            h,
            tool,
            pairing,
        }
        .chains())
    }

    pub(super) fn explicit(
        &self,
        value: &Value,
    ) -> Result<([Chain; CHAINS], [ChainExtras; CHAINS]), RobotError> {
        let Value::Array(items) = value else {
            let hint = if value.is_table() {
                "found a single [chain] table: write each chain as a [[chain]] section, with double brackets"
                    .to_string()
            } else {
                format!("found {}", found(value))
            };
            return Err(self.invalid("chain", format!("`chain` must be an array of {CHAINS} tables written as [[chain]] sections: {hint}")));
        };
        if items.len() != CHAINS {
            return Err(self.invalid(
                "chain",
                format!(
                    "`chain`: the explicit form needs exactly {CHAINS} [[chain]] tables, found {}: {} chain(s)",
                    items.len(),
                    if items.len() < CHAINS { "add the missing" } else { "remove the extra" }
                ),
            ));
        }
        let zero = Vec3::zeros();
        let mut chains: [Chain; CHAINS] =
            std::array::from_fn(|_| Chain::new(zero, zero, zero, zero, 0.0, 0.0));
        let mut extras = [ChainExtras::default(); CHAINS];
        for (j, item) in items.iter().enumerate() {
            let number = j + 1;
            let Value::Table(table) = item else {
                return Err(self.invalid(
                    &format!("chain[{number}]"),
                    format!("`chain[{number}]` must be a table written as a [[chain]] section, found {}", found(item)),
                ));
            };
            let s = Section {
                table,
                prefix: format!("chain[{number}]."),
                place: format!("[[chain]] number {number}"),
                keys: CHAIN_KEYS,
            };
            self.check_keys(&s)?;
            let vector = |key: &str| -> Result<[f64; 3], RobotError> {
                let value = self.numbers::<3>(&s, key)?;
                self.required(&s, key, value)
            };
            let ps = self.physical_coordinates(&s.field("ps_mm"), &vector("ps_mm")?)?;
            let e = self.unit(&s.field("e"), vector("e")?)?;
            let r_raw = vector("r")?;
            let mut r = self.unit(&s.field("r"), r_raw)?;
            let bp = self.physical_coordinates(&s.field("bp_mm"), &vector("bp_mm")?)?;
            let dot = e.dot(&r);
            if dot.abs() > UNIT_TOLERANCE {
                let fixed = (r - e * dot).normalize();
                let (fe, fr) = (s.field("e"), s.field("r"));
                return Err(self.invalid(
                    &fr,
                    format!(
                        "`{fr}` is not perpendicular to `{fe}`: e·r = {dot} (|e·r| must be at most {UNIT_TOLERANCE:e}); the arm direction at theta = 0 must be perpendicular to the actuator axis, e.g. r = {}",
                        show_vec(fixed.as_slice())
                    ),
                ));
            }
            if dot.abs() > ROUNDING {
                r = (r - e * dot).normalize();
            }
            let length = |key: &str| -> Result<f64, RobotError> {
                let value = self.positive(&s, key)?;
                let value = self.required(&s, key, value)?;
                self.physical_length(&s.field(key), value).map(mm)
            };
            let l = length("l_mm")?;
            let h = length("h_mm")?;
            let extra = &mut extras[j];
            for (key, slot) in [
                ("theta_min_deg", &mut extra.theta_min),
                ("theta_max_deg", &mut extra.theta_max),
            ] {
                if let Some(x) = self.number(&s, key)? {
                    self.check_theta(
                        &s.field(key),
                        if key == "theta_min_deg" {
                            "minimum"
                        } else {
                            "maximum"
                        },
                        x,
                    )?;
                    *slot = Some(x);
                }
            }
            if let Some(axis) = self.numbers::<3>(&s, "pa_axis")? {
                extra.pa_axis = Some(self.unit(&s.field("pa_axis"), axis)?);
            }
            if let Some(axis) = self.numbers::<3>(&s, "pi_axis")? {
                extra.pi_axis = Some(self.unit(&s.field("pi_axis"), axis)?);
            }
            if let Some(value) = s.get("stiffness_nm_per_rad") {
                let field = s.field("stiffness_nm_per_rad");
                extra.stiffness =
                    Some(self.stiffness_value(&field, s.what("stiffness_nm_per_rad"), value)?);
            }
            chains[j] = Chain::new(
                Vec3::new(mm(ps[0]), mm(ps[1]), mm(ps[2])),
                e,
                r,
                Vec3::new(mm(bp[0]), mm(bp[1]), mm(bp[2])),
                l,
                h,
            );
        }
        Ok((chains, extras))
    }

    /// A length of the geometry (mm, already positive) within [`LENGTH_MM`].
    pub(super) fn physical_length(&self, field: &str, x: f64) -> Result<f64, RobotError> {
        let (low, high) = LENGTH_MM;
        if (low..=high).contains(&x) {
            return Ok(x);
        }
        let (side, bound) = if x < low {
            ("below", low)
        } else {
            ("above", high)
        };
        Err(self.invalid(
            field,
            format!(
                "`{field}` = {} mm is {side} {bound:e} mm: a length of the geometry must lie within [{low:e}, {high:e}] mm (a nanometre to a kilometre), {PHYSICAL_WHY}: give the length in mm",
                compact(x)
            ),
        ))
    }

    /// Coordinates of the geometry (mm) within ±[`LENGTH_MM`]'s upper bound.
    fn physical_coordinates<const N: usize>(
        &self,
        field: &str,
        v: &[f64; N],
    ) -> Result<[f64; N], RobotError> {
        let high = LENGTH_MM.1;
        if let Some(x) = v.iter().find(|x| x.abs() > high) {
            return Err(self.invalid(
                field,
                format!(
                    "`{field}` holds {} mm, beyond ±{high:e} mm: a joint of the geometry must lie within a kilometre of the origin, {PHYSICAL_WHY}: give the coordinates in mm",
                    compact(*x)
                ),
            ));
        }
        Ok(*v)
    }

    /// Refuses two chains that coincide within [`COINCIDENT`] of the robot's size: the
    /// same actuated joint `ps` and axis `e`, the same platform joint `bp` and the same
    /// lengths (`r`, the zero of θ, may differ). The inverse kinematics then puts both
    /// rods on one line, Jx has two equal rows and every pose is singular: every
    /// `det_jx` is ±0 and every `cond` 1e16 or more, with no sign of why.
    fn distinct_chains(
        &self,
        chains: &[Chain; CHAINS],
        parametric: bool,
    ) -> Result<(), RobotError> {
        let size = chains
            .iter()
            .map(|c| c.ps.norm().max(c.bp.norm()).max(c.l).max(c.h))
            .fold(0.0f64, f64::max);
        let within = COINCIDENT * size;
        for j in 1..CHAINS {
            for i in 0..j {
                let (a, b) = (&chains[i], &chains[j]);
                let same = (a.ps - b.ps).norm() <= within
                    && (a.bp - b.bp).norm() <= within
                    && (a.l - b.l).abs() <= within
                    && (a.h - b.h).abs() <= within
                    && (a.e - b.e).norm() <= COINCIDENT;
                if !same {
                    continue;
                }
                let (first, second) = (i + 1, j + 1);
                let why = format!(
                    "the same actuated joint and axis, platform joint and lengths (within {COINCIDENT:e} of the robot's size, {:.3e} mm), so Jx has two equal rows and every pose is singular (det_jx = 0)",
                    within * 1e3
                );
                return Err(if parametric {
                    self.invalid(
                        "hexa",
                        format!(
                            "[hexa]: chains {first} and {second} coincide: {why}: make `hexa.db_mm` and `hexa.dp_mm` larger"
                        ),
                    )
                } else {
                    self.invalid(
                        &format!("chain[{second}]"),
                        format!(
                            "`chain[{first}]` and `chain[{second}]` coincide: {why}: move or turn one of them (six distinct chains hold the platform)"
                        ),
                    )
                });
            }
        }
        Ok(())
    }
}

/// A number as written, with an exponent when it is very large or very small (1e300,
/// not its 301 digits).
fn compact(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The lengths of a geometry (mm): a nanometre to a kilometre.
pub(super) const LENGTH_MM: (f64, f64) = (1e-6, 1e6);

/// Why: beyond them, squares and products of lengths overflow or underflow (a rod of 1e300
/// mm gave "misses the arm's circle by inf mm").
const PHYSICAL_WHY: &str = "since no parallel robot is smaller or larger, and beyond them the squares and products of lengths in the kinematics overflow or lose their precision";

/// Chains closer than this fraction of the robot's size (and axes closer than this)
/// coincide.
const COINCIDENT: f64 = 1e-9;
