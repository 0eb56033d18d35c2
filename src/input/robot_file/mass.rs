//! `[mass]`: the mass model for inverse dynamics.

use super::RobotError;
use super::keys::MASS_KEYS;
use super::reader::{Reader, Section, show_vec};
use crate::robot::mass::{ArmMass, MassModel, RigidMass, RodMass};
use crate::robot::{CHAINS, Vec3};
use crate::units::mm;
use nalgebra::{Matrix3, Vector6};
use toml::Value;

/// Which values a mass property accepts.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Sign {
    Any,
    NonNegative,
    Positive,
}

impl Reader<'_> {
    /// The `[mass]` table, when there is one.
    pub(super) fn mass(&self, top: &Section) -> Result<Option<MassModel>, RobotError> {
        let Some(s) = self.table(top, "mass", MASS_KEYS)? else {
            return Ok(None);
        };
        let arm_kg = self.per_chain(&s, "arm_kg", None, Sign::NonNegative)?;
        let c_ml = self.per_chain(&s, "c_ml_mm", None, Sign::Any)?;
        let arm_inertia = self.per_chain(&s, "arm_inertia_kg_m2", None, Sign::NonNegative)?;
        let rotor = self.per_chain(&s, "rotor_inertia_kg_m2", Some(0.0), Sign::NonNegative)?;
        let gear = self.per_chain(&s, "gear_ratio", Some(1.0), Sign::Positive)?;
        let rod_kg = self.per_chain(&s, "rod_kg", None, Sign::NonNegative)?;
        let c_mh = self.per_chain(&s, "c_mh_mm", None, Sign::Any)?;
        let rod_inertia = self.per_chain(&s, "rod_inertia_kg_m2", None, Sign::NonNegative)?;
        let arms = std::array::from_fn(|j| ArmMass {
            mass: arm_kg[j],
            c_ml: mm(c_ml[j]),
            inertia: arm_inertia[j],
            rotor_inertia: rotor[j],
            gear_ratio: gear[j],
        });
        let rods = std::array::from_fn(|j| RodMass {
            mass: rod_kg[j],
            c_mh: mm(c_mh[j]),
            inertia: rod_inertia[j],
        });
        let platform = self.rigid(&s, "platform_kg", "gp_mm", "platform_inertia_kg_m2")?;
        let payload_keys = ["payload_kg", "payload_com_mm", "payload_inertia_kg_m2"];
        let payload = if payload_keys.iter().any(|k| s.has(k)) {
            if let Some(absent) = payload_keys.iter().find(|k| !s.has(k)) {
                let field = s.field(absent);
                return Err(self.invalid(
                    &field,
                    format!(
                        "missing field `{field}` ({}): a payload needs all of `payload_kg`, `payload_com_mm` and `payload_inertia_kg_m2`; add it or remove the other payload fields",
                        s.what(absent)
                    ),
                ));
            }
            Some(self.rigid(&s, payload_keys[0], payload_keys[1], payload_keys[2])?)
        } else {
            None
        };
        let gravity = match self.numbers::<3>(&s, "gravity_m_s2")? {
            Some(g) => Vec3::new(g[0], g[1], g[2]),
            None => MassModel::default_gravity(),
        };
        let external_wrench = match self.numbers::<6>(&s, "wrench_n_nm")? {
            Some(w) => Vector6::from_row_slice(&w),
            None => Vector6::zeros(),
        };
        let assumption = self.string(&s, "assumption")?.map(str::to_string);
        Ok(Some(MassModel {
            arms,
            rods,
            platform,
            payload,
            gravity,
            external_wrench,
            assumption,
        }))
    }

    /// A mass property of every chain: one number, or an array of six.
    pub(super) fn per_chain(
        &self,
        s: &Section,
        key: &str,
        default: Option<f64>,
        sign: Sign,
    ) -> Result<[f64; CHAINS], RobotError> {
        let (field, what) = (s.field(key), s.what(key));
        let values = match (s.get(key), default) {
            (None, Some(d)) => return Ok([d; CHAINS]),
            (None, None) => return Err(self.missing(s, key)),
            (Some(Value::Array(items)), _) => {
                if items.len() != CHAINS {
                    return Err(self.invalid(
                        &field,
                        format!(
                            "`{field}` must be one number or an array of {CHAINS} numbers (one per chain), found an array of {} value(s)",
                            items.len()
                        ),
                    ));
                }
                let mut out = [0.0; CHAINS];
                for (j, item) in items.iter().enumerate() {
                    let label = format!("value for chain {}", j + 1);
                    out[j] = self.element_number(&field, what, &label, item)?;
                    self.check_sign(&field, what, Some(&label), out[j], sign)?;
                }
                return Ok(out);
            }
            (Some(other), _) => self.value_number(&field, what, other)?,
        };
        self.check_sign(&field, what, None, values, sign)?;
        Ok([values; CHAINS])
    }

    pub(super) fn check_sign(
        &self,
        field: &str,
        what: &str,
        label: Option<&str>,
        x: f64,
        sign: Sign,
    ) -> Result<(), RobotError> {
        let subject = match label {
            Some(label) => format!("the {label} of `{field}`"),
            None => format!("`{field}`"),
        };
        let fix = match sign {
            Sign::Any => return Ok(()),
            Sign::NonNegative if x >= 0.0 => return Ok(()),
            Sign::Positive if x > 0.0 => return Ok(()),
            Sign::NonNegative => "must not be negative",
            Sign::Positive => "must be positive",
        };
        let give = if sign == Sign::Positive {
            "greater than 0"
        } else {
            "0 or more"
        };
        Err(self.invalid(
            field,
            format!("{subject} {fix} ({what}), found {x}: give a value {give}"),
        ))
    }

    /// A rigid body of the platform: mass, centre of mass (mm) and inertia tensor.
    pub(super) fn rigid(
        &self,
        s: &Section,
        mass_key: &str,
        com_key: &str,
        inertia_key: &str,
    ) -> Result<RigidMass, RobotError> {
        let mass = self.number(s, mass_key)?;
        let mass = self.required(s, mass_key, mass)?;
        let field = s.field(mass_key);
        self.check_sign(&field, s.what(mass_key), None, mass, Sign::NonNegative)?;
        let com = self.numbers::<3>(s, com_key)?;
        let com = self.required(s, com_key, com)?;
        let inertia = self.inertia_tensor(s, inertia_key)?;
        Ok(RigidMass {
            mass,
            com: Vec3::new(mm(com[0]), mm(com[1]), mm(com[2])),
            inertia,
        })
    }

    /// `[Ixx, Iyy, Izz]` or `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`, checked to be physical.
    pub(super) fn inertia_tensor(
        &self,
        s: &Section,
        key: &str,
    ) -> Result<Matrix3<f64>, RobotError> {
        let (field, what) = (s.field(key), s.what(key));
        let value = self.required(s, key, s.get(key))?;
        let Value::Array(items) = value else {
            return Err(self.wrong_type(&field, "an array of 3 or 6 numbers", what, value));
        };
        if items.len() != 3 && items.len() != 6 {
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` must be an array of 3 numbers [Ixx, Iyy, Izz] or 6 [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] ({what}), found an array of {} value(s)",
                    items.len()
                ),
            ));
        }
        let names = ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"];
        let mut v = [0.0; 6];
        for (i, item) in items.iter().enumerate() {
            v[i] = self.element_number(&field, what, names[i], item)?;
        }
        let tensor = Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2]);
        let mut moments: Vec<f64> = tensor.symmetric_eigenvalues().iter().copied().collect();
        moments.sort_by(f64::total_cmp);
        let scale = moments[2].abs().max(f64::MIN_POSITIVE);
        let tolerance = 1e-9 * scale;
        if moments[0] < -tolerance || moments[2] > moments[0] + moments[1] + tolerance {
            return Err(self.invalid(
                &field,
                format!(
                    "`{field}` is not the inertia tensor of a body: its principal moments {} must be at least 0 and each at most the sum of the other two; check the values (products of inertia are the tensor's entries, Ixy = -∫xy dm)",
                    show_vec(&moments)
                ),
            ));
        }
        Ok(tensor)
    }
}
