//! Human-readable and TOML renderings of a robot's derived geometry.

use crate::robot::mass::MassModel;
use crate::robot::parametric::ParametricHexa;
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use crate::units::{deg, mm, to_deg, to_mm};
use std::fmt::Write;

/// `x` rounded to `decimals` for display, without a "-0.000" for tiny negatives.
fn clean(x: f64, decimals: i32) -> f64 {
    if x.abs() < 0.5 * 10f64.powi(-decimals) {
        0.0
    } else {
        x
    }
}

/// A length vector in mm: `[  100.000,   250.000,     0.000]`.
fn vec_mm(v: &Vec3) -> String {
    let c = |x: f64| clean(to_mm(x), 3);
    format!("[{:9.3}, {:9.3}, {:9.3}]", c(v.x), c(v.y), c(v.z))
}

/// A unit vector: `[-1.00000,  0.00000,  0.00000]`.
fn vec_unit(v: &Vec3) -> String {
    let c = |x: f64| clean(x, 5);
    format!("[{:8.5}, {:8.5}, {:8.5}]", c(v.x), c(v.y), c(v.z))
}

fn angle_or_none(angle: Option<f64>) -> String {
    angle.map_or_else(|| "none".to_string(), |a| format!("{:.4}°", to_deg(a)))
}

/// The derived geometry as a readable table (mm, degrees).
pub fn describe(robot: &Robot) -> String {
    let mut out = String::new();
    let limits = &robot.limits;
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "Robot `{}`: six R-S-S chains, working mode {}",
        robot.name,
        robot.mode.name()
    );
    let _ = writeln!(
        out,
        "Arm length (mean l, the default characteristic length L): {:.3} mm",
        to_mm(robot.arm_length())
    );
    let _ = writeln!(
        out,
        "Frames: Ps, e, r and e×r in the world frame (z up, origin at the base centre); bp and pi_axis in\n\
         the platform frame (origin at the tool point Pc); pa_axis in the arm frame (along a(θ), e, e×a(θ)).\n\
         Positive θ turns the arm from r towards e×r."
    );

    let _ = writeln!(out, "\nJoints (mm)");
    let _ = writeln!(
        out,
        "chain | {:^33} | {:^33} | {:>9} | {:>9}",
        "Ps (world)", "bp (platform)", "l", "h"
    );
    for (j, c) in robot.chains.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:^5} | {} | {} | {:9.3} | {:9.3}",
            j + 1,
            vec_mm(&c.ps),
            vec_mm(&c.bp),
            to_mm(c.l),
            to_mm(c.h)
        );
    }

    let _ = writeln!(out, "\nActuator axes (unit vectors, world frame)");
    let _ = writeln!(
        out,
        "chain | {:^30} | {:^30} | {:^30}",
        "e", "r (arm at θ = 0)", "e×r"
    );
    for (j, c) in robot.chains.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:^5} | {} | {} | {}",
            j + 1,
            vec_unit(&c.e),
            vec_unit(&c.r),
            vec_unit(&c.er)
        );
    }

    let _ = writeln!(out, "\nActuator ranges, mounting axes and stiffness");
    let _ = writeln!(
        out,
        "chain | {:^22} | {:^30} | {:^30} | {:>12}",
        "θ range (deg)", "pa_axis (arm frame)", "pi_axis (platform frame)", "k (N·m/rad)"
    );
    for j in 0..CHAINS {
        let range = limits.theta[j].map_or_else(
            || "none".to_string(),
            |(lo, hi)| format!("[{:9.4}, {:9.4}]", to_deg(lo), to_deg(hi)),
        );
        let _ = writeln!(
            out,
            "{:^5} | {:^22} | {} | {} | {:>12}",
            j + 1,
            range,
            vec_unit(&limits.pa_axis[j]),
            vec_unit(&limits.pi_axis[j]),
            robot.actuator_stiffness[j]
        );
    }

    let _ = writeln!(out, "\nLimits");
    let _ = writeln!(
        out,
        "cone at Pa (rod to mounting axis): {}",
        angle_or_none(limits.cone_pa)
    );
    let _ = writeln!(
        out,
        "cone at Pi (rod to mounting axis): {}",
        angle_or_none(limits.cone_pi)
    );
    let _ = writeln!(
        out,
        "rod diameter (interference):       {}",
        limits
            .rod_diameter
            .map_or_else(|| "none".to_string(), |d| format!("{:.3} mm", to_mm(d)))
    );
    match &robot.mass {
        None => {
            let _ = writeln!(
                out,
                "\nMass model: none (add a [mass] table for inverse dynamics)"
            );
        }
        Some(mass) => describe_mass(&mut out, mass),
    }
    // Centred headings leave trailing blanks.
    out.lines()
        .map(|line| format!("{}\n", line.trim_end()))
        .collect()
}

/// The mass model as a table (kg, mm, kg·m²), its assumption first.
fn describe_mass(out: &mut String, mass: &MassModel) {
    let _ = writeln!(out, "\nMass model (kg, mm, kg·m²; world frame, z up)");
    if let Some(note) = &mass.assumption {
        let _ = writeln!(out, "ASSUMPTION: {note}");
    }
    let _ = writeln!(
        out,
        "chain | {:>9} | {:>9} | {:>11} | {:>11} | {:>6} | {:>9} | {:>9} | {:>11}",
        "arm kg", "c_ml", "arm I", "rotor I", "gear", "rod kg", "c_mh", "rod I"
    );
    for j in 0..CHAINS {
        let (a, r) = (&mass.arms[j], &mass.rods[j]);
        let _ = writeln!(
            out,
            "{:^5} | {:>9.4} | {:>9.3} | {:>11.4e} | {:>11.4e} | {:>6} | {:>9.4} | {:>9.3} | {:>11.4e}",
            j + 1,
            a.mass,
            to_mm(a.c_ml),
            a.inertia,
            a.rotor_inertia,
            a.gear_ratio,
            r.mass,
            to_mm(r.c_mh),
            r.inertia
        );
    }
    let bodies = std::iter::once(("platform", &mass.platform))
        .chain(mass.payload.as_ref().map(|p| ("payload", p)));
    for (name, body) in bodies {
        let i = &body.inertia;
        let _ = writeln!(
            out,
            "{name}: {:.4} kg, centre of mass (platform frame) {} mm, inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] = [{:.4e}, {:.4e}, {:.4e}, {:.4e}, {:.4e}, {:.4e}]",
            body.mass,
            vec_mm(&body.com),
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)]
        );
    }
    if mass.payload.is_none() {
        let _ = writeln!(out, "payload: none");
    }
    let g = mass.gravity;
    let _ = writeln!(out, "gravity: [{}, {}, {}] m/s²", g.x, g.y, g.z);
    let w = &mass.external_wrench;
    let _ = writeln!(
        out,
        "external wrench at Pc (world): f = [{}, {}, {}] N, m = [{}, {}, {}] N·m",
        w[0], w[1], w[2], w[3], w[4], w[5]
    );
}

/// How a robot file's numbers are written.
#[derive(Clone, Copy)]
enum Numbers {
    /// Each value as the shortest decimal that loads back to the same bits.
    Exact,
    /// Each value as the shortest decimal within [`DISPLAY_TOLERANCE`] times the scale of
    /// its quantity, small values snapped to 0.
    Rounded(Scales),
}

/// The scales of a robot's quantities for [`Numbers::Rounded`]; the other quantities are
/// scaled by the largest magnitude of their own key (or array).
#[derive(Clone, Copy)]
struct Scales {
    /// The largest magnitude of any length, mm (coordinates, l, h, rod diameter, centres
    /// of mass).
    length_mm: f64,
    /// The largest magnitude of any angle, degrees (actuator ranges, cones).
    angle_deg: f64,
}

/// The relative tolerance of [`to_display_toml`]: each number it writes is within this
/// times the scale of its quantity of the exact value.
pub const DISPLAY_TOLERANCE: f64 = 1e-12;

impl Scales {
    fn of(robot: &Robot) -> Self {
        let mut lengths: Vec<f64> = Vec::new();
        for c in &robot.chains {
            lengths.extend(c.ps.iter().chain(c.bp.iter()));
            lengths.extend([c.l, c.h]);
        }
        lengths.extend(robot.limits.rod_diameter);
        if let Some(mass) = &robot.mass {
            lengths.extend(mass.arms.iter().map(|a| a.c_ml));
            lengths.extend(mass.rods.iter().map(|r| r.c_mh));
            for body in std::iter::once(&mass.platform).chain(&mass.payload) {
                lengths.extend(body.com.iter());
            }
        }
        let limits = &robot.limits;
        let angles = limits
            .theta
            .iter()
            .flatten()
            .flat_map(|&(lo, hi)| [lo, hi])
            .chain(limits.cone_pa)
            .chain(limits.cone_pi);
        Scales {
            length_mm: largest(lengths.into_iter().map(to_mm)),
            angle_deg: largest(angles.map(to_deg)),
        }
    }
}

/// The largest magnitude of `values` (0 for none).
fn largest(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// `x` as the shortest decimal within [`DISPLAY_TOLERANCE`]·`scale` of it: `0.0` (never
/// `-0.0`) when `x` itself is that close to zero.
fn rounded(x: f64, scale: f64) -> String {
    let tolerance = DISPLAY_TOLERANCE * scale;
    if x.abs() <= tolerance {
        return "0.0".to_string();
    }
    for digits in 1..17 {
        // A float written by `format!` always parses back.
        let y: f64 = format!("{:.*e}", digits - 1, x).parse().unwrap_or(x);
        if (y - x).abs() <= tolerance {
            return float(y);
        }
    }
    float(x)
}

impl Numbers {
    /// A length (SI) in mm.
    fn length(self, x: f64) -> String {
        match self {
            Numbers::Exact => mm_value(x),
            Numbers::Rounded(s) => rounded(to_mm(x), s.length_mm),
        }
    }

    /// An angle (SI) in degrees.
    fn angle(self, x: f64) -> String {
        match self {
            Numbers::Exact => deg_value(x),
            Numbers::Rounded(s) => rounded(to_deg(x), s.angle_deg),
        }
    }

    /// A length vector (SI) in mm: `[100.0, 250.0, 0.0]`.
    fn lengths(self, v: &Vec3) -> String {
        array(v.iter().map(|x| self.length(*x)).collect())
    }

    /// A unit vector, scale 1.
    fn unit(self, v: &Vec3) -> String {
        array(v.iter().map(|x| self.scaled(*x, 1.0)).collect())
    }

    /// Values of one quantity without an edge unit, scaled by their largest magnitude.
    fn group(self, values: &[f64]) -> Vec<String> {
        let scale = largest(values.iter().copied());
        values.iter().map(|x| self.scaled(*x, scale)).collect()
    }

    fn scaled(self, x: f64, scale: f64) -> String {
        match self {
            Numbers::Exact => float(x),
            Numbers::Rounded(_) => rounded(x, scale),
        }
    }
}

/// `[a, b, c]`.
fn array(parts: Vec<String>) -> String {
    format!("[{}]", parts.join(", "))
}

/// The `[mass]` table of a robot file that loads back to `mass` bit for bit.
pub fn mass_toml(mass: &MassModel) -> String {
    mass_table(mass, Numbers::Exact)
}

fn mass_table(mass: &MassModel, numbers: Numbers) -> String {
    let mut out = String::from("\n[mass]\n");
    if let Some(note) = &mass.assumption {
        let _ = writeln!(out, "assumption = {}", toml_string(note));
    }
    // One value when the six chains write the same text (the same bits when exact).
    let per_chain = |parts: Vec<String>| {
        if parts.iter().all(|p| *p == parts[0]) {
            parts[0].clone()
        } else {
            array(parts)
        }
    };
    let lengths = |values: [f64; CHAINS]| values.iter().map(|x| numbers.length(*x)).collect();
    let rows: [(&str, Vec<String>); 8] = [
        ("arm_kg", numbers.group(&mass.arms.map(|a| a.mass))),
        ("c_ml_mm", lengths(mass.arms.map(|a| a.c_ml))),
        (
            "arm_inertia_kg_m2",
            numbers.group(&mass.arms.map(|a| a.inertia)),
        ),
        (
            "rotor_inertia_kg_m2",
            numbers.group(&mass.arms.map(|a| a.rotor_inertia)),
        ),
        (
            "gear_ratio",
            numbers.group(&mass.arms.map(|a| a.gear_ratio)),
        ),
        ("rod_kg", numbers.group(&mass.rods.map(|r| r.mass))),
        ("c_mh_mm", lengths(mass.rods.map(|r| r.c_mh))),
        (
            "rod_inertia_kg_m2",
            numbers.group(&mass.rods.map(|r| r.inertia)),
        ),
    ];
    for (key, parts) in rows {
        let _ = writeln!(out, "{key} = {}", per_chain(parts));
    }
    let tensor = |i: &nalgebra::Matrix3<f64>| {
        array(numbers.group(&[
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)],
        ]))
    };
    let single = |x: f64| numbers.group(&[x]).remove(0);
    let p = &mass.platform;
    let _ = writeln!(out, "platform_kg = {}", single(p.mass));
    let _ = writeln!(out, "gp_mm = {}", numbers.lengths(&p.com));
    let _ = writeln!(out, "platform_inertia_kg_m2 = {}", tensor(&p.inertia));
    if let Some(p) = &mass.payload {
        let _ = writeln!(out, "payload_kg = {}", single(p.mass));
        let _ = writeln!(out, "payload_com_mm = {}", numbers.lengths(&p.com));
        let _ = writeln!(out, "payload_inertia_kg_m2 = {}", tensor(&p.inertia));
    }
    let g = &mass.gravity;
    let _ = writeln!(
        out,
        "gravity_m_s2 = {}",
        array(numbers.group(&[g.x, g.y, g.z]))
    );
    // Forces (N) and moments (N·m) are scaled apart.
    let w = &mass.external_wrench;
    let mut parts = numbers.group(&[w[0], w[1], w[2]]);
    parts.extend(numbers.group(&[w[3], w[4], w[5]]));
    let _ = writeln!(out, "wrench_n_nm = {}", array(parts));
    out
}

/// The value to write at the edge (mm, degrees) for the SI value `si`, chosen so that
/// `from_edge(written) == si` exactly when some nearby decimal does (the shortest such),
/// so a written file loads back to the same bits.
fn edge_value(si: f64, to_edge: fn(f64) -> f64, from_edge: fn(f64) -> f64) -> f64 {
    let guess = to_edge(si);
    let mut best: Option<(usize, f64)> = None;
    let mut consider = |x: f64| {
        if x.is_finite() && from_edge(x) == si {
            let len = format!("{x:?}").len();
            if best.is_none_or(|(l, _)| len < l) {
                best = Some((len, x));
            }
        }
    };
    consider(guess);
    let (mut up, mut down) = (guess, guess);
    for _ in 0..16 {
        up = up.next_up();
        down = down.next_down();
        consider(up);
        consider(down);
    }
    best.map_or(guess, |b| b.1)
}

/// A float in TOML, shortest round-trip form (`250.0`, `1e-7`, `-0.125`).
fn float(x: f64) -> String {
    format!("{x:?}")
}

fn mm_value(x: f64) -> String {
    float(edge_value(x, to_mm, mm))
}

fn deg_value(x: f64) -> String {
    float(edge_value(x, to_deg, deg))
}

/// A TOML basic string with every character that needs it escaped.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The robot as an explicit robot file that loads back to the same robot, bit for bit:
/// the text behind robot digests, the `robot_toml` attribute of output files and
/// `robot.set` overrides (`hexamap robot show --toml --exact`).
pub fn to_toml(robot: &Robot) -> String {
    explicit_toml(robot, Numbers::Exact)
}

/// The robot as an explicit robot file rounded for reading (`hexamap robot show --toml`):
/// each number is the shortest decimal within [`DISPLAY_TOLERANCE`] times the scale of its
/// quantity (the largest length in mm, the largest angle in degrees, 1 for unit vectors,
/// the largest value of the same key otherwise), so cos 90° noise reads 0. It loads back
/// to a robot within that tolerance of `robot`; [`to_toml`] is the exact text.
pub fn to_display_toml(robot: &Robot) -> String {
    explicit_toml(robot, Numbers::Rounded(Scales::of(robot)))
}

fn explicit_toml(robot: &Robot, numbers: Numbers) -> String {
    let mut out = String::new();
    let limits = &robot.limits;
    let comment_name: String = robot
        .name
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let _ = writeln!(
        out,
        "# Robot `{comment_name}`, written by hexamap in the explicit form."
    );
    if let Numbers::Rounded(_) = numbers {
        let _ = writeln!(
            out,
            "# Rounded for reading: each number is the shortest decimal within {DISPLAY_TOLERANCE:e} times its quantity's\n\
             # scale (the largest length in mm, the largest angle, 1 for unit vectors, else the largest value\n\
             # of its key) of the exact value, and loads back within that tolerance; for the exact values:\n\
             # `hexamap robot show NAME --toml --exact`."
        );
    }
    let _ = writeln!(
        out,
        "# Lengths in mm, angles in degrees; world frame z up; bp_mm and pi_axis in the platform frame,\n\
         # pa_axis in the arm frame (along a(theta), e, e x a(theta))."
    );
    let _ = writeln!(out, "version = 1");
    let _ = writeln!(out, "name = {}", toml_string(&robot.name));
    let _ = writeln!(out, "mode = \"{}\"", robot.mode.name());

    if limits.cone_pa.is_some() || limits.cone_pi.is_some() || limits.rod_diameter.is_some() {
        let _ = writeln!(out, "\n[limits]");
        if let Some(cone) = limits.cone_pa {
            let _ = writeln!(out, "cone_pa_deg = {}", numbers.angle(cone));
        }
        if let Some(cone) = limits.cone_pi {
            let _ = writeln!(out, "cone_pi_deg = {}", numbers.angle(cone));
        }
        if let Some(d) = limits.rod_diameter {
            let _ = writeln!(out, "rod_diameter_mm = {}", numbers.length(d));
        }
    }

    let stiffness = numbers.group(&robot.actuator_stiffness);
    for (j, c) in robot.chains.iter().enumerate() {
        let _ = writeln!(out, "\n[[chain]] # chain {}", j + 1);
        let _ = writeln!(out, "ps_mm = {}", numbers.lengths(&c.ps));
        let _ = writeln!(out, "e = {}", numbers.unit(&c.e));
        let _ = writeln!(out, "r = {}", numbers.unit(&c.r));
        let _ = writeln!(out, "bp_mm = {}", numbers.lengths(&c.bp));
        let _ = writeln!(out, "l_mm = {}", numbers.length(c.l));
        let _ = writeln!(out, "h_mm = {}", numbers.length(c.h));
        if let Some((lo, hi)) = limits.theta[j] {
            let _ = writeln!(out, "theta_min_deg = {}", numbers.angle(lo));
            let _ = writeln!(out, "theta_max_deg = {}", numbers.angle(hi));
        }
        let _ = writeln!(out, "pa_axis = {}", numbers.unit(&limits.pa_axis[j]));
        let _ = writeln!(out, "pi_axis = {}", numbers.unit(&limits.pi_axis[j]));
        let _ = writeln!(out, "stiffness_nm_per_rad = {}", stiffness[j]);
    }
    if let Some(mass) = &robot.mass {
        out.push_str(&mass_table(mass, numbers));
    }
    out
}

/// A robot file in the parametric form (docs/model.md#parametric-form) with no limits and the default
/// stiffness: it loads back to `hexa.chains()` bit for bit (each length is written as
/// the decimal mm value that gives back its SI value, see [`edge_value`]).
pub fn parametric_toml(name: &str, mode: WorkingMode, hexa: &ParametricHexa) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "version = 1");
    let _ = writeln!(out, "name = {}", toml_string(name));
    let _ = writeln!(out, "mode = \"{}\"", mode.name());
    let _ = writeln!(out, "\n[hexa]");
    for (key, value) in [
        ("rb_mm", hexa.rb),
        ("db_mm", hexa.db),
        ("rp_mm", hexa.rp),
        ("dp_mm", hexa.dp),
        ("l_mm", hexa.l),
        ("h_mm", hexa.h),
        ("tool_mm", hexa.tool),
    ] {
        let _ = writeln!(out, "{key} = {}", mm_value(value));
    }
    let _ = writeln!(out, "pairing = \"{}\"", hexa.pairing.name());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_values_load_back_to_the_same_bits() {
        for x in [0.25, 0.028867513459481287, 1e-7, -0.0123456789, 0.3] {
            let written: f64 = mm_value(x).parse().unwrap();
            assert_eq!(mm(written), x);
        }
        assert_eq!(mm_value(0.25), "250.0");
        assert_eq!(deg_value(deg(-90.0)), "-90.0");
    }

    #[test]
    fn rounded_values_snap_noise_to_zero_and_keep_the_shortest_close_decimal() {
        assert_eq!(rounded(6.123233995736766e-17, 1.0), "0.0");
        assert_eq!(rounded(-6.938893903907228e-15, 500.0), "0.0");
        assert_eq!(rounded(-0.0, 1.0), "0.0");
        assert_eq!(rounded(0.0, 0.0), "0.0");
        assert_eq!(rounded(100.00000000000001, 500.0), "100.0");
        assert_eq!(rounded(-99.99999999999999, 500.0), "-100.0");
        assert_eq!(rounded(0.8660254037844386, 1.0), "0.866025403784");
        // A small value of its own scale keeps its digits.
        assert_eq!(rounded(2e-5, 2e-5), "2e-5");
        assert_eq!(
            rounded(1.2345678901234567e-7, 1.2345678901234567e-7),
            "1.234567890123e-7"
        );
        for (x, scale) in [(28.867513459481287, 500.0), (-0.3466483367051578, 1.0)] {
            let back: f64 = rounded(x, scale).parse().unwrap();
            assert!((back - x).abs() <= DISPLAY_TOLERANCE * scale, "{x}");
        }
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(toml_string("a\"b\\c"), "\"a\\\"b\\\\c\"");
    }
}
