//! `hexamap dynamics <study.toml>`: Newton-Euler at every sample time of a dynamics study,
//! written as `dynamics.csv`, `dynamics.h5` and `dynamics-summary.json`.
//!
//! Every sample is a row, also one without dynamics (unreachable, singular): its `status`
//! says why and its values are empty (CSV) or NaN (HDF5). Column names carry their units
//! (`tau3_nm`, `f_b2_x_n`, `v_pa1_z_m_s`); vectors are in world axes, forces are exerted on
//! the body named second (module [`super`]).

use crate::dynamics::trajectory::Trajectory;
use crate::dynamics::{
    Dynamics, DynamicsData, DynamicsError, Twist, energy, newton_euler_in, virtual_work,
};
use crate::input::dynamics_study::DynamicsStudy;
use crate::kinematics::Pose;
use crate::output::columns::{Column, Kind, Role, Table};
use crate::output::folder::{FolderError, Job, OutputFolder};
use crate::output::hdf5::AttributeValue;
use crate::robot::mass::MassModel;
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use crate::units::{to_deg, to_mm};
use serde_json::{Value, json};
use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One sample of a run.
#[derive(Debug, Clone)]
pub struct SampleResult {
    /// Time (s).
    pub t: f64,
    pub pose: Pose,
    pub twist: Twist,
    pub rate: Twist,
    pub outcome: Result<Dynamics, DynamicsError>,
    /// Kinetic and potential energy (J), when the sample has dynamics.
    pub energy: Option<(f64, f64)>,
    /// The virtual-work torques (with `check`).
    pub check: Option<Result<[f64; CHAINS], DynamicsError>>,
    /// Σ τ_j θ̇_j + W_ext·ẋ (W): the power into the mechanism.
    pub power: Option<f64>,
}

/// Runs Newton-Euler (and, with `study.check`, virtual work) at every sample time.
pub fn evaluate(study: &DynamicsStudy) -> Vec<SampleResult> {
    evaluate_trajectory(
        &study.robot,
        &study.mass,
        study.mode,
        study.trajectory.as_ref(),
        &study.times,
        study.check,
    )
}

/// Runs Newton-Euler (and, with `check`, virtual work) along `trajectory` at `times`.
pub fn evaluate_trajectory(
    robot: &Robot,
    mass: &MassModel,
    mode: WorkingMode,
    trajectory: &dyn Trajectory,
    times: &[f64],
    check: bool,
) -> Vec<SampleResult> {
    let mut data = DynamicsData::default();
    times
        .iter()
        .map(|&t| {
            let (pose, twist, rate) = trajectory.at(t);
            let outcome = newton_euler_in(robot, mass, &pose, mode, &twist, &rate, &mut data)
                .map(|()| data.dynamics);
            let ok = outcome.is_ok();
            let energy = ok
                .then(|| energy(robot, mass, &pose, mode, &twist).ok())
                .flatten();
            let power = outcome.as_ref().ok().map(|d| {
                d.chains.iter().map(|c| c.tau * c.theta_dot).sum::<f64>()
                    + mass.external_wrench.dot(&twist)
            });
            let check = check.then(|| virtual_work(robot, mass, &pose, mode, &twist, &rate));
            SampleResult {
                t,
                pose,
                twist,
                rate,
                outcome,
                energy,
                check,
                power,
            }
        })
        .collect()
}

type Value64 = Box<dyn Fn(&SampleResult) -> Option<f64> + Send + Sync>;
/// A family of columns: name, unit suffix, units and the quantity of one chain.
type Family<T> = (
    &'static str,
    &'static str,
    &'static str,
    fn(&crate::dynamics::ChainDynamics) -> T,
);
/// A family of platform columns.
type PlatformFamily = (
    &'static str,
    &'static str,
    &'static str,
    fn(&Dynamics) -> Vec3,
);

/// A numeric column: name (units included), units (for HDF5) and its value in a sample.
struct Numeric {
    name: String,
    units: &'static str,
    value: Value64,
}

fn column(name: String, units: &'static str, value: Value64) -> Numeric {
    Numeric { name, units, value }
}

/// The x, y, z columns of a per-chain vector family for every chain (`f_b1_x_n`, ...),
/// each chain's magnitude after them (`f_b1_n`) when `magnitude`.
fn push_vector_columns(out: &mut Vec<Numeric>, family: Family<Vec3>, magnitude: bool) {
    let (family, suffix, units, f) = family;
    for j in 0..CHAINS {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let g = move |c: &crate::dynamics::ChainDynamics| f(c)[axis];
            out.push(column(
                format!("{family}{}_{name}_{suffix}", j + 1),
                units,
                Box::new(move |s| s.outcome.as_ref().ok().map(|d| g(&d.chains[j]))),
            ));
        }
        if magnitude {
            out.push(column(
                format!("{family}{}_{suffix}", j + 1),
                units,
                Box::new(move |s| s.outcome.as_ref().ok().map(|d| f(&d.chains[j]).norm())),
            ));
        }
    }
}

/// The time, pose, twist and twist rate columns: the motion of a sample.
fn motion_columns() -> Vec<Numeric> {
    let mut out = vec![column("t_s".into(), "s", Box::new(|s| Some(s.t)))];
    for (i, (name, units)) in [
        ("x_mm", "mm"),
        ("y_mm", "mm"),
        ("z_mm", "mm"),
        ("roll_deg", "deg"),
        ("pitch_deg", "deg"),
        ("yaw_deg", "deg"),
    ]
    .into_iter()
    .enumerate()
    {
        out.push(column(
            name.into(),
            units,
            Box::new(move |s| Some(s.pose.to_mm_deg()[i])),
        ));
    }
    // The twist and its rate, named as a trajectory CSV names them (the file reads back).
    let twist_names = crate::input::trajectory_csv::TWIST_COLUMNS;
    let rate_names = crate::input::trajectory_csv::RATE_COLUMNS;
    for i in 0..6 {
        let (units, edge): (&'static str, fn(f64) -> f64) = if i < 3 {
            ("mm/s", to_mm)
        } else {
            ("deg/s", to_deg)
        };
        out.push(column(
            twist_names[i].into(),
            units,
            Box::new(move |s| Some(edge(s.twist[i]))),
        ));
    }
    for i in 0..6 {
        let (units, edge): (&'static str, fn(f64) -> f64) = if i < 3 {
            ("mm/s^2", to_mm)
        } else {
            ("deg/s^2", to_deg)
        };
        out.push(column(
            rate_names[i].into(),
            units,
            Box::new(move |s| Some(edge(s.rate[i]))),
        ));
    }
    out
}

/// The numeric columns, in file order; `status` (text) follows the pose columns. With
/// `check`, the virtual-work torques and the largest difference from Newton-Euler's.
fn numeric_columns(check: bool) -> Vec<Numeric> {
    let mut out = motion_columns();
    let chain = |j: usize, f: fn(&crate::dynamics::ChainDynamics) -> f64| -> Value64 {
        Box::new(move |s: &SampleResult| s.outcome.as_ref().ok().map(|d| f(&d.chains[j])))
    };
    let scalars: [Family<f64>; 5] = [
        ("theta", "deg", "deg", |c| to_deg(c.theta)),
        ("theta_dot", "deg_s", "deg/s", |c| to_deg(c.theta_dot)),
        ("theta_ddot", "deg_s2", "deg/s^2", |c| to_deg(c.theta_ddot)),
        ("tau", "nm", "N·m", |c| c.tau),
        ("tau_motor", "nm", "N·m", |c| c.tau_motor),
    ];
    for (family, suffix, units, f) in scalars {
        for j in 0..CHAINS {
            out.push(column(
                format!("{family}{}_{suffix}", j + 1),
                units,
                chain(j, f),
            ));
        }
    }
    // Joint forces: components, then the magnitude under the name of the one-state report.
    let forces: [Family<Vec3>; 4] = [
        ("f_b", "n", "N", |c| c.f_b),
        ("f_c", "n", "N", |c| c.f_c),
        ("f_a", "n", "N", |c| c.f_a),
        ("m_a", "nm", "N·m", |c| c.m_a),
    ];
    for family in forces {
        push_vector_columns(&mut out, family, true);
    }
    let kinematics: [Family<Vec3>; 10] = [
        ("v_pi", "m_s", "m/s", |c| c.v_pi),
        ("a_pi", "m_s2", "m/s^2", |c| c.a_pi),
        ("v_pa", "m_s", "m/s", |c| c.v_pa),
        ("a_pa", "m_s2", "m/s^2", |c| c.a_pa),
        ("v_g_arm", "m_s", "m/s", |c| c.v_g_arm),
        ("a_g_arm", "m_s2", "m/s^2", |c| c.a_g_arm),
        ("v_g_rod", "m_s", "m/s", |c| c.v_g_rod),
        ("a_g_rod", "m_s2", "m/s^2", |c| c.a_g_rod),
        ("omega_rod", "rad_s", "rad/s", |c| c.omega_rod),
        ("alpha_rod", "rad_s2", "rad/s^2", |c| c.alpha_rod),
    ];
    for family in kinematics {
        push_vector_columns(&mut out, family, false);
    }
    let platform: [PlatformFamily; 2] = [
        ("v_gp", "m_s", "m/s", |d| d.v_gp),
        ("a_gp", "m_s2", "m/s^2", |d| d.a_gp),
    ];
    for (family, suffix, units, f) in platform {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            out.push(column(
                format!("{family}_{name}_{suffix}"),
                units,
                Box::new(move |s| s.outcome.as_ref().ok().map(|d| f(d)[axis])),
            ));
        }
    }
    out.push(column(
        "kinetic_energy_j".into(),
        "J",
        Box::new(|s| s.energy.map(|e| e.0)),
    ));
    out.push(column(
        "potential_energy_j".into(),
        "J",
        Box::new(|s| s.energy.map(|e| e.1)),
    ));
    out.push(column("power_w".into(), "W", Box::new(|s| s.power)));
    if check {
        for j in 0..CHAINS {
            out.push(column(
                format!("tau_vw{}_nm", j + 1),
                "N·m",
                Box::new(move |s| match &s.check {
                    Some(Ok(vw)) => Some(vw[j]),
                    _ => None,
                }),
            ));
        }
        out.push(column(
            "check_difference_nm".into(),
            "N·m",
            Box::new(check_difference),
        ));
    }
    out
}

/// max_j |τ_NE − τ_VW| (N·m), when both are there.
fn check_difference(s: &SampleResult) -> Option<f64> {
    match (&s.outcome, &s.check) {
        (Ok(d), Some(Ok(vw))) => {
            Some((0..CHAINS).fold(0.0f64, |a, j| a.max((d.chains[j].tau - vw[j]).abs())))
        }
        _ => None,
    }
}

/// The status of a sample: `ok` or why it has no dynamics.
pub fn status(s: &SampleResult) -> String {
    match &s.outcome {
        Ok(_) => "ok".to_string(),
        Err(e) => e.status(),
    }
}

/// Where the pose columns end: `status` is written after them.
const STATUS_AFTER: usize = 7;

/// Bytes of `status` in HDF5.
const STATUS_WIDTH: usize = 32;

/// The columns of `dynamics.csv` and `dynamics.h5`: one row a sample.
pub fn table(check: bool) -> Table<[SampleResult]> {
    let mut t: Table<[SampleResult]> = Table::default();
    t.unsigned_zero = true;
    for (k, c) in numeric_columns(check).into_iter().enumerate() {
        if k == STATUS_AFTER {
            t.text_column("status", "", STATUS_WIDTH, Role::Key, |s, i| {
                Cow::Owned(status(&s[i]))
            });
        }
        let value = c.value;
        let columns = vec![(c.name, c.units)];
        t.numbers(Kind::Float, Role::Key, columns, move |s, i, o| {
            o[0] = value(&s[i]).unwrap_or(f64::NAN)
        });
    }
    t
}

/// The numeric columns of the [`table`] (every one but `status`).
pub fn columns(check: bool) -> Vec<Column> {
    let table = table(check);
    let numeric = table.columns().iter().filter(|c| c.kind == Kind::Float);
    numeric.cloned().collect()
}

/// Writes `dynamics.csv`.
pub fn write_csv<W: Write>(
    samples: &[SampleResult],
    check: bool,
    out: &mut W,
) -> std::io::Result<()> {
    crate::output::csv::write_table(out, &table(check), samples, samples.len())
}

/// Writes `dynamics.h5`: one f64 dataset per numeric column (NaN where the CSV is empty)
/// with a `units` attribute, `status` as 32-byte ASCII, and the text `attributes` on the
/// file.
pub fn write_hdf5(
    samples: &[SampleResult],
    check: bool,
    path: &Path,
    attributes: &[(&str, String)],
) -> hdf5::Result<()> {
    let attributes: Vec<(&str, AttributeValue)> = attributes
        .iter()
        .map(|(name, value)| (*name, AttributeValue::Text(value.clone())))
        .collect();
    let rows = samples.len();
    crate::output::hdf5::write_table(path, &table(check), samples, rows, &attributes)
}

/// Peaks, RMS and failures of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub samples: usize,
    pub ok: usize,
    /// Samples without dynamics, with their time and status.
    pub failed: Vec<(f64, String)>,
    /// Per motor: the largest |τ_j| (N·m) and its time.
    pub peak_tau: [(f64, f64); CHAINS],
    /// Per motor: the RMS of τ_j over time (N·m), see [`rms_over_time`].
    pub rms_tau: [f64; CHAINS],
    /// The time the RMS covers (s): the intervals whose two ends have dynamics.
    pub rms_time: f64,
    /// Per joint type (f_b, f_c, f_a in N; m_a in N·m): the largest magnitude, its chain
    /// (1 to 6) and time.
    pub peak_force: [(f64, usize, f64); 4],
    /// With `check`: the largest |τ_NE − τ_VW| (N·m), the same over the largest |τ_VW| of
    /// its sample, and its time.
    pub check: Option<(f64, f64, f64)>,
}

/// The joint types of [`RunSummary::peak_force`].
pub const FORCE_TYPES: [(&str, &str); 4] =
    [("f_b", "N"), ("f_c", "N"), ("f_a", "N"), ("m_a", "N·m")];

pub fn summarise(samples: &[SampleResult]) -> RunSummary {
    let mut summary = RunSummary {
        samples: samples.len(),
        ok: 0,
        failed: Vec::new(),
        peak_tau: [(0.0, 0.0); CHAINS],
        rms_tau: [0.0; CHAINS],
        rms_time: 0.0,
        peak_force: [(0.0, 0, 0.0); 4],
        check: None,
    };
    for s in samples {
        let d = match &s.outcome {
            Ok(d) => d,
            Err(e) => {
                summary.failed.push((s.t, e.status()));
                continue;
            }
        };
        summary.ok += 1;
        for (j, c) in d.chains.iter().enumerate() {
            if c.tau.abs() > summary.peak_tau[j].0 {
                summary.peak_tau[j] = (c.tau.abs(), s.t);
            }
            for (k, v) in [c.f_b, c.f_c, c.f_a, c.m_a].iter().enumerate() {
                if v.norm() > summary.peak_force[k].0 {
                    summary.peak_force[k] = (v.norm(), j + 1, s.t);
                }
            }
        }
        if let (Some(diff), Some(Ok(vw))) = (check_difference(s), &s.check) {
            let scale = vw.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let relative = if scale > 0.0 { diff / scale } else { diff };
            if summary.check.is_none_or(|(worst, _, _)| diff > worst) {
                summary.check = Some((diff, relative, s.t));
            }
        }
    }
    let taus: Vec<(f64, Option<[f64; CHAINS]>)> = samples
        .iter()
        .map(|s| {
            let tau = s.outcome.as_ref().ok();
            (s.t, tau.map(|d| std::array::from_fn(|j| d.chains[j].tau)))
        })
        .collect();
    (summary.rms_tau, summary.rms_time) = rms_over_time(&taus);
    summary
}

/// The root mean square of each τ_j over time, √(∫τ_j² dt / T), by the trapezoid rule
/// over the intervals between consecutive samples that both have dynamics (T is their
/// total length, also returned): samples need not be equally spaced, and an interval
/// touching a sample without dynamics counts for nothing. With no such interval (a single
/// sample with dynamics, or none), the RMS over the samples that have one, and T = 0.
/// The times must not decrease (a study's and `--to`'s never do).
pub fn rms_over_time(samples: &[(f64, Option<[f64; CHAINS]>)]) -> ([f64; CHAINS], f64) {
    let mut integral = [0.0; CHAINS];
    let mut time = 0.0;
    debug_assert!(samples.windows(2).all(|w| w[0].0 <= w[1].0));
    for pair in samples.windows(2) {
        if let [(t0, Some(a)), (t1, Some(b))] = pair {
            let dt = t1 - t0;
            time += dt;
            for j in 0..CHAINS {
                integral[j] += 0.5 * (a[j] * a[j] + b[j] * b[j]) * dt;
            }
        }
    }
    if time > 0.0 {
        return (integral.map(|i| (i / time).sqrt()), time);
    }
    let with: Vec<&[f64; CHAINS]> = samples.iter().filter_map(|(_, t)| t.as_ref()).collect();
    if with.is_empty() {
        return ([0.0; CHAINS], 0.0);
    }
    let mean_square = |j: usize| with.iter().map(|t| t[j] * t[j]).sum::<f64>() / with.len() as f64;
    (std::array::from_fn(|j| mean_square(j).sqrt()), 0.0)
}

/// The samples listed in `dynamics-summary.json` (the count is always whole).
pub const LISTED_FAILURES: usize = 1000;

/// `dynamics-summary.json`.
pub fn summary_json(study: &DynamicsStudy, summary: &RunSummary, files: &[PathBuf]) -> Value {
    let motors: Vec<Value> = (0..CHAINS)
        .map(|j| {
            json!({
                "chain": j + 1,
                "max_abs_tau_nm": summary.peak_tau[j].0,
                "at_s": summary.peak_tau[j].1,
                "rms_tau_nm": summary.rms_tau[j],
            })
        })
        .collect();
    let mut forces = serde_json::Map::new();
    for ((name, units), (value, chain, t)) in FORCE_TYPES.iter().zip(&summary.peak_force) {
        let key = if *units == "N" { "max_n" } else { "max_nm" };
        forces.insert(
            name.to_string(),
            json!({key: value, "chain": chain, "at_s": t}),
        );
    }
    let count = |prefix: &str| {
        summary
            .failed
            .iter()
            .filter(|(_, s)| s.starts_with(prefix))
            .count()
    };
    let singular = count("serial_singular") + count("parallel_singular");
    let listed: Vec<Value> = summary
        .failed
        .iter()
        .take(LISTED_FAILURES)
        .map(|(t, s)| json!({"t_s": t, "status": s}))
        .collect();
    json!({
        "study": study.name,
        "robot": study.robot.name,
        "working_mode": study.mode.name(),
        "mass_assumption": study.mass.assumption,
        "gravity_m_s2": study.mass.gravity.as_slice(),
        "wrench_n_nm": study.mass.external_wrench.as_slice(),
        "trajectory": study.trajectory_type,
        "duration_s": study.trajectory.duration(),
        "samples": summary.samples,
        "samples_ok": summary.ok,
        "motors": motors,
        "rms_time_s": summary.rms_time,
        "peak_forces": forces,
        "failed": {
            "count": summary.failed.len(),
            "singular": singular,
            "unreachable": summary.failed.len() - singular,
            "samples": listed,
        },
        "check": summary.check.map(|(diff, relative, t)| json!({
            "method": "virtual work",
            "max_abs_difference_nm": diff,
            "max_relative_difference": relative,
            "at_s": t,
        })),
        "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
        "hexamap_version": env!("CARGO_PKG_VERSION"),
    })
}

/// The printed summary.
pub fn summary_text(study: &DynamicsStudy, summary: &RunSummary) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Study `{}`: robot `{}` ({}), {} trajectory of {:.4} s, {} samples, {} with dynamics",
        study.name,
        study.robot.name,
        study.mode.name(),
        study.trajectory_type,
        study.trajectory.duration(),
        summary.samples,
        summary.ok
    );
    if let Some(note) = &study.mass.assumption {
        let _ = writeln!(out, "Mass model: ASSUMPTION: {note}");
    }
    for j in 0..CHAINS {
        let (peak, at) = summary.peak_tau[j];
        let _ = writeln!(
            out,
            "motor {}: max |tau| {peak:.4} N·m at t = {at:.4} s, RMS {:.4} N·m",
            j + 1,
            summary.rms_tau[j]
        );
    }
    for ((name, units), (value, chain, t)) in FORCE_TYPES.iter().zip(&summary.peak_force) {
        let _ = writeln!(
            out,
            "largest {name}: {value:.4} {units} in chain {chain} at t = {t:.4} s"
        );
    }
    if summary.failed.is_empty() {
        let _ = writeln!(
            out,
            "every sample has dynamics (none unreachable or singular)"
        );
    } else {
        let _ = writeln!(
            out,
            "{} samples without dynamics (unreachable or singular):",
            summary.failed.len()
        );
        for (t, status) in summary.failed.iter().take(20) {
            let _ = writeln!(out, "  t = {t} s: {status}");
        }
        if summary.failed.len() > 20 {
            let _ = writeln!(
                out,
                "  ... (all listed in dynamics-summary.json and the status column)"
            );
        }
    }
    if let Some((diff, relative, t)) = summary.check {
        let _ = writeln!(
            out,
            "check by virtual work: largest |tau_NE - tau_VW| {diff:.3e} N·m ({relative:.3e} relative) at t = {t:.4} s"
        );
    }
    out
}

/// Why a run could not write its files.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An existing output.
    #[error(transparent)]
    Folder(FolderError),
    #[error("writing '{path}': {cause}")]
    Write { path: PathBuf, cause: String },
}

impl From<FolderError> for RunError {
    fn from(error: FolderError) -> RunError {
        match error {
            FolderError::Io { path, cause } => RunError::Write {
                path,
                cause: cause.to_string(),
            },
            refusal => RunError::Folder(refusal),
        }
    }
}

/// Options of [`run_study`].
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder instead of the study's.
    pub folder: Option<PathBuf>,
    pub force: bool,
}

/// The files a run writes into `folder`.
pub fn outputs(folder: &Path, formats: &[crate::output::format::Format]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    if formats.contains(&crate::output::format::Format::Csv) {
        files.push(folder.join("dynamics.csv"));
    }
    if formats.contains(&crate::output::format::Format::Hdf5) {
        files.push(folder.join("dynamics.h5"));
    }
    files.push(folder.join("dynamics-summary.json"));
    files
}

/// Runs `study` and writes its files (under temporary names, renamed when complete).
pub fn run_study(
    study: &DynamicsStudy,
    options: &RunOptions,
) -> Result<(Vec<SampleResult>, RunSummary, Vec<PathBuf>), RunError> {
    let folder = options
        .folder
        .clone()
        .unwrap_or_else(|| study.folder.clone());
    let files = outputs(&folder, &study.formats);
    OutputFolder::refuse_existing(&files, options.force)?;
    // The folder's lock, as a map run takes it: a second run into it is refused.
    let mut out = OutputFolder::new(&folder);
    out.lock()?;
    out.create()?;
    out.lock()?;
    let written = write_run(study, &files, &out, options.force);
    out.remove_lock_file();
    written
}

/// Evaluates `study` and writes `files` into `out`, locked: what an earlier dynamics run
/// left there removed first (only its temporary files unless `force`).
fn write_run(
    study: &DynamicsStudy,
    files: &[PathBuf],
    out: &OutputFolder,
    force: bool,
) -> Result<(Vec<SampleResult>, RunSummary, Vec<PathBuf>), RunError> {
    OutputFolder::remove_files(&out.replaced_by(Job::Dynamics, force))?;
    let write_error = |path: &Path| {
        let path = path.to_path_buf();
        move |e: std::io::Error| RunError::Write {
            path,
            cause: e.to_string(),
        }
    };
    let samples = evaluate(study);
    let summary = summarise(&samples);
    for file in files {
        let partial = OutputFolder::temporary(file);
        match file.extension().and_then(|e| e.to_str()) {
            Some("csv") => {
                let mut out = std::io::BufWriter::new(
                    std::fs::File::create(&partial).map_err(write_error(file))?,
                );
                write_csv(&samples, study.check, &mut out).map_err(write_error(file))?;
                out.into_inner()
                    .map_err(|e| write_error(file)(e.into_error()))?
                    .sync_all()
                    .map_err(write_error(file))?;
            }
            Some("h5") => {
                let attributes = [
                    ("study_toml", study.text.clone()),
                    ("robot", study.robot.name.clone()),
                    (
                        "robot_toml",
                        crate::output::robot_show::to_toml(&study.robot),
                    ),
                    ("working_mode", study.mode.name().to_string()),
                    ("trajectory", study.trajectory_type.clone()),
                    (
                        "mass_assumption",
                        study.mass.assumption.clone().unwrap_or_default(),
                    ),
                    ("hexamap_version", env!("CARGO_PKG_VERSION").to_string()),
                ];
                write_hdf5(&samples, study.check, &partial, &attributes).map_err(|e| {
                    RunError::Write {
                        path: file.clone(),
                        cause: e.to_string(),
                    }
                })?;
            }
            _ => {
                let mut text = serde_json::to_string_pretty(&summary_json(study, &summary, files))
                    .unwrap_or_default();
                text.push('\n');
                std::fs::write(&partial, text).map_err(write_error(file))?;
            }
        }
    }
    for file in files {
        OutputFolder::put_in_place(file)?;
    }
    Ok((samples, summary, files.to_vec()))
}
