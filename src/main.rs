//! The `hexamap` binary: parse, run, report, exit code.

/// `eprintln!` that cannot panic: a closed stderr (a log pipe gone, `2>&1 | head`) must
/// not stop a run or replace its exit code.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// `println!` that cannot panic, for the same reason.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `print!` that cannot panic, for the same reason.
macro_rules! put {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

mod cli;
mod progress;

use anyhow::{Context, Result, bail};
use clap::Parser;
use cli::{
    AtlasArgs, Cli, Command, FkArgs, MapArgs, MergeArgs, PlotArgs, PoseArgs, RobotArgs,
    RobotCommand,
};
use hexamap::input::robot_file as file;
use hexamap::kinematics::{ForwardOptions, Pose, forward_kinematics};
use hexamap::metrics::evaluate;
use hexamap::output::{report, robot_show as show};
use hexamap::robot::{Robot, WorkingMode, presets};
use hexamap::units;
use progress::Progress;
use std::process::ExitCode;

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(error) => {
            note!("error: {error:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Pose(args) => pose(args),
        Command::Fk(args) => fk(args),
        Command::Map(args) => map(args),
        Command::Merge(args) => merge(args),
        Command::Atlas(args) => atlas(args),
        Command::Dynamics(args) => dynamics(*args),
        Command::Plot(args) => plot(args),
        Command::PlotDynamics(args) => plot_dynamics(args),
        Command::PlotFig3(args) => plot_fig3(args),
        Command::Robot {
            command: RobotCommand::Show { robot, toml },
        } => {
            let robot = file::load(&robot)?;
            put!(
                "{}",
                if toml {
                    show::to_toml(&robot)
                } else {
                    show::describe(&robot)
                }
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Robot {
            command: RobotCommand::List,
        } => {
            for name in presets::PRESET_NAMES {
                say!("{name}");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// `hexamap dynamics <study.toml>`: the study's trajectory through Newton-Euler, written
/// to its output folder. Exit code 1 when some samples have no dynamics (they are in the
/// files and the summary, with their times).
fn dynamics_study(path: &std::path::Path, args: &cli::DynamicsArgs) -> Result<ExitCode> {
    use hexamap::input::dynamics_study::DynamicsStudy;
    use hexamap::run::dynamics as run;
    let mut study = DynamicsStudy::load(path)?;
    study.check |= args.check;
    let options = run::RunOptions {
        folder: args.output.clone(),
        force: args.force,
    };
    let (_, summary, files) = run::run_study(&study, &options)?;
    if !args.quiet {
        put!("{}", run::summary_text(&study, &summary));
        for file in &files {
            say!("wrote {}", file.display());
        }
    }
    if !args.no_plots {
        let folder = args.output.clone().unwrap_or_else(|| study.folder.clone());
        report_pictures(
            hexamap::plot::defaults::dynamics_pictures(&folder, &study),
            args.quiet,
        );
    }
    Ok(if summary.failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `hexamap dynamics`: one state through Newton-Euler (and virtual work with --check).
/// Exit code 1 when the state has no dynamics (unreachable, singular).
fn dynamics(args: cli::DynamicsArgs) -> Result<ExitCode> {
    use hexamap::dynamics;
    use hexamap::output::dynamics_report::{DynamicsReport, twist_from_edge};
    if let Some(path) = &args.study {
        return dynamics_study(path, &args);
    }
    let (robot, mode) = load_robot(&args.robot)?;
    let mut mass = robot.mass.clone().with_context(|| {
        format!(
            "robot `{}` has no mass model: add a [mass] table to its robot file (see README, Inverse dynamics)",
            args.robot.robot
        )
    })?;
    if let Some(w) = args.wrench {
        mass.external_wrench = nalgebra::Vector6::from_row_slice(&w);
    }
    let pose = Pose::from_mm_deg(args.pose.context("--pose is needed without a study")?);
    if let Some(end) = args.to {
        let motion =
            dynamics::trajectory::PointToPoint::new(pose, Pose::from_mm_deg(end), args.duration)
                .with_context(|| {
                    format!(
                        "--duration must be a positive time in s, got {}",
                        args.duration
                    )
                })?;
        let mut sink: Box<dyn std::io::Write> = match &args.output {
            Some(path) => Box::new(std::io::BufWriter::new(
                std::fs::File::create(path)
                    .with_context(|| format!("creating '{}'", path.display()))?,
            )),
            None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
        };
        let max = hexamap::input::dynamics_study::MAX_SAMPLES;
        if !(2..=max).contains(&args.samples) {
            bail!(
                "--samples {}: use 2 to {max} (both ends included; a longer motion belongs in a dynamics study)",
                args.samples
            );
        }
        let samples = args.samples;
        let times: Vec<f64> = (0..samples)
            .map(|k| args.duration * k as f64 / (samples - 1) as f64)
            .collect();
        let series = hexamap::run::dynamics::evaluate_trajectory(
            &robot, &mass, mode, &motion, &times, args.check,
        );
        hexamap::run::dynamics::write_csv(&series, args.check, &mut sink)
            .and_then(|()| sink.flush())
            .context("writing the time series")?;
        let summary = hexamap::run::dynamics::summarise(&series);
        for (j, ((peak, at), rms)) in summary.peak_tau.iter().zip(&summary.rms_tau).enumerate() {
            note!(
                "motor {}: peak |tau| {peak:.4} N·m at t = {at:.4} s, RMS {rms:.4} N·m",
                j + 1
            );
        }
        for (t, status) in &summary.failed {
            note!("t = {t} s: no dynamics ({status})");
        }
        return Ok(if summary.failed.is_empty() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    if args.output.is_some() {
        bail!("--output needs --to (a CSV file for the motion) or a study (its output folder)");
    }
    let (twist, rate) = (twist_from_edge(args.twist), twist_from_edge(args.accel));
    let result = dynamics::newton_euler(&robot, &mass, &pose, mode, &twist, &rate);
    let check = args
        .check
        .then(|| dynamics::virtual_work(&robot, &mass, &pose, mode, &twist, &rate));
    let report = DynamicsReport {
        robot: &robot,
        mass: &mass,
        pose: &pose,
        mode,
        twist: &twist,
        rate: &rate,
        result: &result,
        check: check.as_ref(),
    };
    if args.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&report.json()).context("writing JSON")?
        );
    } else {
        put!("{}", report.text());
    }
    Ok(if result.is_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn load_robot(args: &RobotArgs) -> Result<(Robot, WorkingMode)> {
    let robot = file::load(&args.robot)?;
    let mode = args.mode.map(WorkingMode::from).unwrap_or(robot.mode);
    Ok((robot, mode))
}

fn pose(args: PoseArgs) -> Result<ExitCode> {
    let (robot, mode) = load_robot(&args.robot)?;
    let settings = args.settings(&robot)?;
    let pose = Pose::from_mm_deg(args.pose);
    let result = evaluate(&robot, &pose, mode, &settings);
    let report = report::PoseReport {
        robot: &robot,
        pose: &pose,
        mode,
        settings: &settings,
        result: &result,
    };
    if args.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&report.json()).context("writing JSON")?
        );
    } else {
        put!("{}", report.text());
    }
    Ok(ExitCode::SUCCESS)
}

fn fk(args: FkArgs) -> Result<ExitCode> {
    let (robot, mode) = load_robot(&args.robot)?;
    let theta = args.theta.map(units::deg);
    let guess = match args.guess {
        Some(values) => Pose::from_mm_deg(values),
        None => report::home_pose(&robot, mode)
            .context("finding a starting pose; give one with --guess")?,
    };
    let options = ForwardOptions {
        tolerance: units::mm(args.tolerance),
        max_iterations: args.max_iterations,
    };
    let result = forward_kinematics(&robot, &theta, &guess, &options);
    let ok = result.is_ok();
    if args.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&report::fk_json(&result)).context("writing JSON")?
        );
    } else {
        put!("{}", report::fk_text(&result));
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn map(args: MapArgs) -> Result<ExitCode> {
    use hexamap::input::study::Study;
    use hexamap::run::map::{MapJob, RunOptions};
    use std::sync::atomic::AtomicBool;

    let study = Study::load(&args.study)?;
    if args
        .checkpoint_seconds
        .is_some_and(|s| !(s >= 0.0 && s.is_finite()))
    {
        bail!("--checkpoint-seconds must be a number of seconds, 0 or more");
    }
    let options = RunOptions {
        folder: args.output.clone(),
        threads: args.threads,
        formats: args.formats.clone(),
        force: args.force,
        checkpoint_seconds: args.checkpoint_seconds,
        shard: args.shard,
    };
    let job = MapJob::for_study(&study, &options);
    let rows = job.row_range();
    let total = rows.end - rows.start;
    if !args.quiet {
        note!(
            "study {}: {} {} ({} sampler){}, robot {} ({}), {} threads -> {}",
            study.name,
            total,
            match &study.orientations {
                None => "poses".to_string(),
                Some(set) => format!("positions x {} orientations", set.len()),
            },
            study.sampler.kind(),
            match args.shard {
                Some(s) => format!(
                    ", shard {}/{} (rows {}..{})",
                    s.index, s.count, rows.start, rows.end
                ),
                None => String::new(),
            },
            study.robot.name,
            study.mode.name(),
            job.threads,
            job.output_folder().display()
        );
    }
    let estimate = job.estimate();
    if !args.quiet {
        let mut sizes = Vec::new();
        if job.csv {
            sizes.push(format!(
                "{} of CSV",
                hexamap::run::map::size(estimate.bytes)
            ));
        }
        if job.hdf5.is_some() {
            sizes.push(format!(
                "{} of HDF5",
                hexamap::run::map::size(estimate.hdf5_bytes)
            ));
        }
        if sizes.is_empty() {
            sizes.push("no map file (formats = [], the summary only)".into());
        }
        note!(
            "estimated: {} rows, {}, {}",
            estimate.rows,
            sizes.join(", "),
            hexamap::run::map::duration(estimate.seconds)
        );
    }
    if let Some(warning) = job.spreadsheet_warning() {
        note!("warning: {warning}");
    }
    let mut progress = Progress::new(total, "rows", args.quiet).with_poses_per_unit(
        study
            .orientations
            .as_ref()
            .map_or(1, |set| set.len() as u64),
    );
    static STOP: AtomicBool = AtomicBool::new(false);
    ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::Relaxed))
        .context("installing the Ctrl-C / SIGTERM handler")?;
    let started = std::time::Instant::now();
    let outcome = job.run(args.resume, &estimate, &STOP, |done| progress.set(done))?;
    progress.finish();
    if let hexamap::run::sweep::SweepEnd::Stopped { next } = outcome.end {
        note!(
            "stopped after {} of {total} rows; continue with: hexamap map {} --resume{}{}",
            next - rows.start,
            args.study.display(),
            args.output
                .as_ref()
                .map(|o| format!(" --output {}", o.display()))
                .unwrap_or_default(),
            args.shard
                .map(|s| format!(" --shard {}/{}", s.index, s.count))
                .unwrap_or_default()
        );
        return Ok(ExitCode::from(3));
    }
    if !args.quiet && outcome.rows_evaluated > 0 {
        let seconds = started.elapsed().as_secs_f64();
        note!(
            "done in {seconds:.2} s ({:.0} rows/s{})",
            outcome.rows_evaluated as f64 / seconds,
            if outcome.rows_evaluated < total {
                format!(", the {} rows left", outcome.rows_evaluated)
            } else {
                String::new()
            }
        );
    }
    report_outcome(&outcome, args.quiet);
    if !args.no_plots && args.shard.is_none() {
        let folder = job.output_folder();
        report_pictures(
            hexamap::plot::defaults::map_pictures(&folder, &study),
            args.quiet,
        );
    }
    if let Some(shard) = args.shard
        && !args.quiet
    {
        note!(
            "shard {}/{} done; when every shard is, join them with: hexamap merge {}{}",
            shard.index,
            shard.count,
            args.study.display(),
            args.output
                .as_ref()
                .map(|o| format!(" --output {}", o.display()))
                .unwrap_or_default()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints a finished map's warnings (always), files and headline figures.
fn report_outcome(outcome: &hexamap::run::map::MapOutcome, quiet: bool) {
    for warning in &outcome.warnings {
        note!("warning: {warning}");
    }
    if quiet {
        return;
    }
    let verb = if outcome.unchanged { "kept" } else { "wrote" };
    for file in &outcome.files {
        note!("{verb} {}", file.display());
    }
    let s = &outcome.summary;
    for key in [
        "poses",
        "positions",
        "reachable",
        "positions_fully_reachable",
        "in_band",
        "in_band_t",
        "in_band_r",
        "global_conditioning_index",
        "workspace_volume_m3",
        "workspace_area_m2",
        "workspace_length_m",
        "dexterous_workspace_volume_m3",
        "det_jx_sign_change_edges",
    ] {
        if let Some(value) = s.get(key) {
            say!("{key:<28} {value}");
        }
    }
    say!("(every per-DOF extreme and where it occurs: summary.json)");
}

fn merge(args: MergeArgs) -> Result<ExitCode> {
    use hexamap::run::map::{MapJob, RunOptions};
    let study = hexamap::input::study::Study::load(&args.study)?;
    let options = RunOptions {
        folder: args.output.clone(),
        formats: args.formats.clone(),
        force: args.force,
        ..RunOptions::default()
    };
    let job = MapJob::for_study(&study, &options);
    let outcome = job.merge()?;
    report_outcome(&outcome, args.quiet);
    if !args.no_plots {
        report_pictures(
            hexamap::plot::defaults::map_pictures(&job.output_folder(), &study),
            args.quiet,
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn atlas(args: AtlasArgs) -> Result<ExitCode> {
    let study = hexamap::input::study::Study::load(&args.study)?;
    let options = hexamap::run::atlas::AtlasOptions {
        folder: args.output.clone(),
        threads: args.threads,
        formats: args.formats.clone(),
        force: args.force,
    };
    let started = std::time::Instant::now();
    let mut progress = Progress::new(study.sampler.len(), "nodes", args.quiet);
    let (atlas, summary, files) =
        hexamap::run::atlas::run_study(&study, &options, &mut |done| progress.set(done))
            .with_context(|| format!("atlas of '{}'", args.study.display()))?;
    progress.finish();
    if !args.quiet {
        note!(
            "done in {:.2} s (nodes {:.2} s, refinement {:.2} s)",
            started.elapsed().as_secs_f64(),
            atlas.seconds_nodes,
            atlas.seconds_refining
        );
        for file in &files {
            note!("wrote {}", file.display());
        }
        for key in [
            "nodes",
            "reachable_nodes",
            "edges_examined",
            "crossings",
            "per_type",
            "near_singular",
        ] {
            if let Some(value) = summary.get(key) {
                say!("{key:<16} {value}");
            }
        }
    }
    if !args.no_plots {
        let folder = args.output.clone().unwrap_or_else(|| study.folder.clone());
        report_pictures(
            hexamap::plot::defaults::atlas_pictures(&folder, &study),
            args.quiet,
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints the pictures and report a run wrote, and why some were not drawn. A picture
/// that fails is a warning: the run's data are written and complete.
fn report_pictures(
    pictures: Result<hexamap::plot::defaults::RunPictures, hexamap::plot::PlotError>,
    quiet: bool,
) {
    let pictures = match pictures {
        Ok(pictures) => pictures,
        Err(error) => {
            note!("warning: no pictures (the data are written): {error}");
            return;
        }
    };
    if quiet {
        return;
    }
    for note in &pictures.notes {
        note!("note: {note}");
    }
    for picture in &pictures.pictures {
        note!("wrote {}", picture.path.display());
    }
    if let Some(report) = &pictures.report {
        note!("wrote {}", report.display());
    }
}

fn plot(args: PlotArgs) -> Result<ExitCode> {
    let options = hexamap::plot::heatmap::PlotOptions {
        map: args.map.clone(),
        request: hexamap::plot::heatmap::SliceRequest {
            metric: args.metric,
            axes: args.axes,
            at: args.at,
        },
        log: match (args.log, args.linear) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        },
        atlas: args.atlas,
        output: args.output,
        size: args.size,
    };
    let outcome = hexamap::plot::heatmap::plot_map(&options)?;
    for note in &outcome.notes {
        note!("note: {note}");
    }
    if options.atlas.is_some() {
        note!("{} atlas points on the slice", outcome.points);
    }
    note!("wrote {}", outcome.output.display());
    Ok(ExitCode::SUCCESS)
}

/// `hexamap plot-dynamics`: the torque and joint-force pictures of a dynamics CSV.
fn plot_dynamics(args: cli::PlotDynamicsArgs) -> Result<ExitCode> {
    let folder = match &args.output {
        Some(folder) => folder.clone(),
        None => match args.csv.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => std::path::PathBuf::from("."),
        },
    };
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("creating the output folder '{}'", folder.display()))?;
    let extensions: Vec<&str> = args.formats.iter().map(String::as_str).collect();
    let files = hexamap::plot::dynamics::write_figures(
        &args.csv,
        &folder,
        &extensions,
        args.torques_size,
        args.forces_size,
    )?;
    for file in files {
        note!("wrote {}", file.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `hexamap plot-fig3`: the Fig. 3 pictures of a path study at chosen points.
fn plot_fig3(args: cli::PlotFig3Args) -> Result<ExitCode> {
    use hexamap::plot::figure3::{Figure3Data, write_figures};
    let study = hexamap::input::study::Study::load(&args.study)?;
    let data = Figure3Data::from_study(&study, &args.study, args.at.as_deref())?;
    let folder = args.output.clone().unwrap_or_else(|| study.folder.clone());
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("creating the output folder '{}'", folder.display()))?;
    let view = hexamap::plot::robot::View {
        azimuth: args.view.0.to_radians(),
        elevation: args.view.1.to_radians(),
    };
    let extensions: Vec<&str> = args.formats.iter().map(String::as_str).collect();
    let files = write_figures(
        &data,
        view,
        &folder,
        &extensions,
        args.robot_size,
        args.axes_size,
    )?;
    for snapshot in &data.snapshots {
        let e = &snapshot.ellipsoid;
        say!(
            "s = {:.3} mm: fe_min {:.6}, fe_mid {:.6}, fe_max {:.6} (N per N·m)",
            snapshot.s_mm,
            e.semi_axes[0],
            e.semi_axes[1],
            e.semi_axes[2]
        );
    }
    for s in data.parallel_singularities() {
        say!("det_jx_n changes sign at s = {s:.3} mm (type II)");
    }
    say!("{}", data.scale_text());
    for file in files {
        note!("wrote {}", file.display());
    }
    Ok(ExitCode::SUCCESS)
}
