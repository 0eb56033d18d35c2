//! The keys each table of a robot file accepts, with what they mean (for messages).

/// A key a table accepts, with what it means (for messages).
pub(super) struct Key {
    pub(super) name: &'static str,
    pub(super) what: &'static str,
}

pub(super) const fn key(name: &'static str, what: &'static str) -> Key {
    Key { name, what }
}

pub(super) const TOP_KEYS: &[Key] = &[
    key("version", "the file format version, 1"),
    key("name", "the robot's name in reports"),
    key("mode", "the working mode, \"elbow-out\" or \"elbow-in\""),
    key("hexa", "the parametric form, a [hexa] table"),
    key("chain", "the explicit form, six [[chain]] tables"),
    key("limits", "the designer's limits, a [limits] table"),
    key("stiffness", "the actuators' stiffness, a [stiffness] table"),
    key(
        "mass",
        "the mass model for inverse dynamics, a [mass] table",
    ),
];

pub(super) const HEXA_KEYS: &[Key] = &[
    key(
        "rb_mm",
        "R_b, from the base centre to the middle of a base pair, mm",
    ),
    key(
        "db_mm",
        "d_b, the distance between the two actuated joints of a pair, mm",
    ),
    key(
        "rp_mm",
        "R_p, from the platform centre to the middle of a platform pair, mm",
    ),
    key(
        "dp_mm",
        "d_p, the distance between the two platform joints of a pair, mm",
    ),
    key("l_mm", "the arm length l, mm"),
    key("h_mm", "the rod length h, mm"),
    key(
        "tool_mm",
        "the height of the platform plane above the tool point Pc, mm",
    ),
    key("pairing", "\"direct\" or \"crossed\""),
];

pub(super) const CHAIN_KEYS: &[Key] = &[
    key(
        "ps_mm",
        "the centre Ps of the actuated joint, world frame, [x, y, z] in mm",
    ),
    key(
        "e",
        "the unit axis of the actuated joint, world frame, [x, y, z]",
    ),
    key(
        "r",
        "the unit arm direction at theta = 0, perpendicular to e, [x, y, z]",
    ),
    key(
        "bp_mm",
        "the platform joint in the platform frame, from the tool point Pc, [x, y, z] in mm",
    ),
    key("l_mm", "the arm length l, mm"),
    key("h_mm", "the rod length h, mm"),
    key("theta_min_deg", "the lowest actuator angle, degrees"),
    key("theta_max_deg", "the highest actuator angle, degrees"),
    key(
        "pa_axis",
        "the unit mounting axis of the joint at Pa, arm frame (along a, e, e x a)",
    ),
    key(
        "pi_axis",
        "the unit mounting axis of the joint at Pi, platform frame",
    ),
    key(
        "stiffness_nm_per_rad",
        "the actuator stiffness about e, N·m/rad",
    ),
];

pub(super) const LIMITS_KEYS: &[Key] = &[
    key(
        "theta_deg",
        "the actuator range [min, max] of every chain, degrees",
    ),
    key(
        "cone_pa_deg",
        "the largest rod angle from the mounting axis of the joint at Pa, degrees",
    ),
    key(
        "cone_pi_deg",
        "the largest rod angle from the mounting axis of the joint at Pi, degrees",
    ),
    key(
        "rod_diameter_mm",
        "the rod diameter for the interference check, mm",
    ),
    key(
        "home_mm_deg",
        "the home pose [x, y, z, roll, pitch, yaw] in mm and degrees",
    ),
];

pub(super) const STIFFNESS_KEYS: &[Key] = &[key(
    "actuator_nm_per_rad",
    "the actuator stiffness, N·m/rad: one number or an array of 6",
)];

pub(super) const MASS_KEYS: &[Key] = &[
    key("arm_kg", "the arm's mass, kg: one number or an array of 6"),
    key(
        "c_ml_mm",
        "c_ml, the arm's centre of mass from Ps along the arm, mm: one number or an array of 6",
    ),
    key(
        "arm_inertia_kg_m2",
        "the arm's inertia about its centre of mass, axis parallel to e, kg·m²: one number or an array of 6",
    ),
    key(
        "rotor_inertia_kg_m2",
        "the motor rotor's inertia about its shaft, kg·m²: one number or an array of 6",
    ),
    key(
        "gear_ratio",
        "motor turns per arm turn: one number or an array of 6",
    ),
    key("rod_kg", "the rod's mass, kg: one number or an array of 6"),
    key(
        "c_mh_mm",
        "c_mh, the rod's centre of mass from Pa along the rod, mm: one number or an array of 6",
    ),
    key(
        "rod_inertia_kg_m2",
        "the rod's transverse inertia about its centre of mass, kg·m²: one number or an array of 6",
    ),
    key("platform_kg", "the platform's mass, kg"),
    key(
        "gp_mm",
        "Gp, the platform's centre of mass in the platform frame, from Pc, [x, y, z] in mm",
    ),
    key(
        "platform_inertia_kg_m2",
        "the platform's inertia about Gp, platform axes, [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg·m²",
    ),
    key("payload_kg", "the payload's mass, kg"),
    key(
        "payload_com_mm",
        "the payload's centre of mass in the platform frame, from Pc, [x, y, z] in mm",
    ),
    key(
        "payload_inertia_kg_m2",
        "the payload's inertia about its centre of mass, platform axes, [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg·m²",
    ),
    key(
        "gravity_m_s2",
        "the gravity acceleration, world frame (z up), [x, y, z] in m/s²",
    ),
    key(
        "wrench_n_nm",
        "the external wrench on the platform at Pc, world axes, [fx, fy, fz, mx, my, mz] in N and N·m",
    ),
    key(
        "assumption",
        "what the values assume, when they are not a design's data",
    ),
];
