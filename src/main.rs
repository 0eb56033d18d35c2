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

use anyhow::{Context, Result};
use clap::Parser;
use cli::{
    AtlasArgs, Cli, Command, DesignArgs, DynamicsArgs, FkArgs, MapArgs, MergeArgs, PlotArgs,
    PoseArgs, RobotArgs, RobotCommand,
};
use hexamap::input::robot_file as file;
use hexamap::input::study::Study;
use hexamap::kinematics::{Pose, forward_kinematics};
use hexamap::output::{report, robot_show as show};
use hexamap::plot::defaults::{self, RunPictures};
use hexamap::robot::{Robot, WorkingMode, presets};
use hexamap::run::map::{MapJob, MapOutcome};
use hexamap::run::motion::Motion;
use hexamap::run::report as text;
use hexamap::run::state::{State, state_report};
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
    // A bad HEXAMAP_SIMD stops here, before any work (the kernels would ignore it).
    hexamap::linalg::dispatch::requested()?;
    match cli.command {
        Command::Pose(args) => pose(args),
        Command::Fk(args) => fk(args),
        Command::Map(args) => map(args),
        Command::Merge(args) => merge(args),
        Command::Atlas(args) => atlas(args),
        Command::Design(args) => design(args),
        Command::Dynamics(args) => match &args.study {
            Some(path) => dynamics_study(path, &args),
            None => dynamics(*args),
        },
        Command::Plot(args) => plot(args),
        Command::PlotDynamics(args) => plot_dynamics(args),
        Command::PlotFig3(args) => plot_fig3(args),
        Command::Robot { command } => robot(command),
    }
}

/// Exit code 0 when `ok`, else 1 (the run is complete, some of its results are failures).
fn success_if(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Prints `value` as pretty JSON, or `text`.
fn print_report(
    json: bool,
    value: impl FnOnce() -> serde_json::Value,
    text: impl FnOnce() -> String,
) -> Result<()> {
    if json {
        say!(
            "{}",
            serde_json::to_string_pretty(&value()).context("writing JSON")?
        );
    } else {
        put!("{}", text());
    }
    Ok(())
}

fn robot(command: RobotCommand) -> Result<ExitCode> {
    match command {
        RobotCommand::Show { robot, toml, exact } => {
            let robot = file::load(&robot)?;
            let shown = match (toml, exact) {
                (true, true) => show::to_toml,
                (true, false) => show::to_display_toml,
                (false, _) => show::describe,
            };
            put!("{}", shown(&robot));
        }
        RobotCommand::List => {
            for name in presets::PRESET_NAMES {
                say!("{name}");
            }
        }
        RobotCommand::New { explicit, .. } => {
            let form = if explicit {
                file::Form::Explicit
            } else {
                file::Form::Parametric
            };
            put!("{}", file::template(form));
        }
    }
    Ok(ExitCode::SUCCESS)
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
    let result = hexamap::metrics::evaluate(&robot, &pose, mode, &settings);
    let report = report::PoseReport {
        robot: &robot,
        pose: &pose,
        mode,
        settings: &settings,
        result: &result,
    };
    print_report(args.json, || report.json(), || report.text())?;
    Ok(ExitCode::SUCCESS)
}

/// Exit code 1 when Newton's iteration does not converge. Without --guess it starts from
/// the home pose and follows its assembly mode; a warning says when the answer lies
/// across a type II singularity from the guess.
fn fk(args: FkArgs) -> Result<ExitCode> {
    use hexamap::kinematics::{TypeIiSide, forward_kinematics_from};
    let (robot, mode) = load_robot(&args.robot)?;
    let start = args.start(&robot, mode)?;
    let theta = args.theta.map(hexamap::units::deg);
    let result = if args.guess.is_some() {
        forward_kinematics(&robot, &theta, &start.pose, &args.options())
    } else {
        forward_kinematics_from(&robot, &theta, &[start], &args.options())
    };
    let side = result
        .as_ref()
        .ok()
        .map(|s| TypeIiSide::of(&robot, mode, &start.pose, &theta, s));
    print_report(
        args.json,
        || report::fk_json(&result, side.as_ref()),
        || report::fk_text(&result),
    )?;
    if let Some(message) = side.as_ref().and_then(TypeIiSide::message) {
        note!("{message}");
    }
    Ok(success_if(result.is_ok()))
}

/// Exit code 3 when stopped (Ctrl-C, SIGTERM): the run can be resumed.
fn map(args: MapArgs) -> Result<ExitCode> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let study = Study::load(&args.study)?;
    let job = MapJob::for_study(&study, &args.run_options()?);
    let rows = job.row_range();
    let total = rows.end - rows.start;
    let estimate = job.estimate();
    if args.estimate {
        put!("{}\n", text::banner(&study, &job, args.shard));
        put!("{}\n", text::estimate(&job, &estimate));
        put!("{}\n", text::disk(&job, &estimate));
        return Ok(ExitCode::SUCCESS);
    }
    if !args.quiet {
        note!("{}", text::banner(&study, &job, args.shard));
        note!("{}", text::estimate(&job, &estimate));
    }
    for warning in [job.shard_warning(), job.spreadsheet_warning()]
        .into_iter()
        .flatten()
    {
        note!("warning: {warning}");
    }
    let per_row = study
        .orientations
        .as_ref()
        .map_or(1, |set| set.len() as u64);
    let mut progress = Progress::new(total, "rows", args.quiet)
        .with_poses_per_unit(per_row)
        .with_work(&estimate.work);
    static STOP: AtomicBool = AtomicBool::new(false);
    ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C / SIGTERM handler")?;
    let started = std::time::Instant::now();
    let outcome = job.run(args.resume, &estimate, &STOP, |done| progress.set(done))?;
    progress.finish();
    let output = args.output.as_deref();
    if let hexamap::run::sweep::SweepEnd::Stopped { next } = outcome.end {
        for warning in &outcome.warnings {
            note!("warning: {warning}");
        }
        note!(
            "{}",
            text::stopped(&args.study, output, args.shard, next - rows.start, total)
        );
        return Ok(ExitCode::from(3));
    }
    if !args.quiet && outcome.rows_evaluated > 0 {
        let seconds = started.elapsed().as_secs_f64();
        note!("{}", text::done(outcome.rows_evaluated, total, seconds));
    }
    report_outcome(&outcome, args.quiet);
    if !args.no_plots && args.shard.is_none() {
        let pictures = defaults::map_pictures(&job.output_folder(), &study);
        report_pictures(pictures, args.quiet);
    }
    if let Some(shard) = args.shard
        && !args.quiet
    {
        note!("{}", text::shard_done(shard, &args.study, output));
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints a finished map's warnings (always), files and headline figures.
fn report_outcome(outcome: &MapOutcome, quiet: bool) {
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
    put!("{}", text::map_headline(&outcome.summary));
}

fn merge(args: MergeArgs) -> Result<ExitCode> {
    let study = Study::load(&args.study)?;
    let job = MapJob::for_study(&study, &args.run_options());
    let outcome = job.merge()?;
    report_outcome(&outcome, args.quiet);
    if !args.no_plots {
        let pictures = defaults::map_pictures(&job.output_folder(), &study);
        report_pictures(pictures, args.quiet);
    }
    Ok(ExitCode::SUCCESS)
}

/// Exit code 3 when stopped (Ctrl-C, SIGTERM): nothing is written.
fn atlas(args: AtlasArgs) -> Result<ExitCode> {
    use hexamap::run::atlas as run;
    use std::sync::atomic::{AtomicBool, Ordering};
    let study = Study::load(&args.study)?;
    let context = || format!("atlas of '{}'", args.study.display());
    let options = args.options();
    let estimate = run::estimate_study(&study, &options).with_context(context)?;
    if args.estimate {
        put!("{}\n", text::atlas_banner(&study, &options));
        put!("{}\n", text::atlas_estimate(&estimate));
        put!("{}\n", text::atlas_memory(&estimate));
        put!("{}\n", text::atlas_disk(&study, &options, &estimate));
        return Ok(ExitCode::SUCCESS);
    }
    if !args.quiet {
        note!("{}", text::atlas_banner(&study, &options));
        note!("{}", text::atlas_estimate(&estimate));
    }
    let started = std::time::Instant::now();
    let mut progress = Progress::new(study.sampler.len(), "nodes", args.quiet);
    static STOP: AtomicBool = AtomicBool::new(false);
    ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C / SIGTERM handler")?;
    let options = run::AtlasOptions {
        stop: Some(&STOP),
        ..options
    };
    let outcome = run::run_study(&study, &options, &estimate, &mut |done| progress.set(done));
    progress.finish();
    if let Err(stopped @ run::AtlasError::Stopped { .. }) = &outcome {
        note!("{stopped}");
        return Ok(ExitCode::from(3));
    }
    let (atlas, summary, files) = outcome.with_context(context)?;
    for warning in text::atlas_warnings(&summary) {
        note!("warning: {warning}");
    }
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
        put!("{}", text::atlas_headline(&summary));
    }
    if !args.no_plots {
        let folder = options.folder_of(&study);
        report_pictures(defaults::atlas_pictures(&folder, &study), args.quiet);
    }
    Ok(ExitCode::SUCCESS)
}

/// `hexamap design <study.toml>`. Exit code 3 when stopped (Ctrl-C, SIGTERM): the run
/// can be resumed; 1 when no design meets the constraints.
fn design(args: DesignArgs) -> Result<ExitCode> {
    use hexamap::run::design as run;
    use std::sync::atomic::{AtomicBool, Ordering};
    let study = hexamap::input::design_study::DesignStudy::load(&args.study)?;
    let options = args.options();
    if args.estimate {
        let estimate = run::estimate(&study, options.threads)?;
        put!("{}\n", text::design_banner(&study));
        put!("{}\n", text::design_estimate(&study, &estimate));
        return Ok(ExitCode::SUCCESS);
    }
    if !args.quiet {
        note!("{}", text::design_banner(&study));
    }
    let budget = (run::generations(&study) * study.search.population) as u64;
    let mut progress = Progress::new(budget, "designs", args.quiet);
    static STOP: AtomicBool = AtomicBool::new(false);
    ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C / SIGTERM handler")?;
    let outcome = run::run(&study, &options, &STOP, &mut |at| {
        progress.set_message(text::design_progress(&study, at));
        progress.set(at.evaluations as u64);
    })
    .with_context(|| format!("design of '{}'", args.study.display()))?;
    progress.finish();
    if outcome.end == run::DesignEnd::Stopped {
        note!(
            "{}",
            text::design_stopped(&args.study, outcome.records.len())
        );
        return Ok(ExitCode::from(3));
    }
    if !args.quiet {
        for file in &outcome.files {
            note!("wrote {}", file.display());
        }
        put!("{}", text::design_headline(&study, &outcome));
    }
    if !args.no_plots {
        let folder = args.output.clone().unwrap_or_else(|| study.folder.clone());
        report_pictures(defaults::design_pictures(&folder, &study), args.quiet);
    }
    let feasible = outcome.best.is_some_and(|b| outcome.records[b].feasible());
    if !feasible {
        note!(
            "warning: no design met every constraint: best.toml is the one closest to meeting them (see `violation` in designs.csv)"
        );
    }
    Ok(success_if(feasible))
}

/// `hexamap dynamics <study.toml>`: the study's trajectory through Newton-Euler, written
/// to its output folder. Exit code 1 when some samples have no dynamics (they are in the
/// files and the summary, with their times).
fn dynamics_study(path: &std::path::Path, args: &DynamicsArgs) -> Result<ExitCode> {
    use hexamap::run::dynamics as run;
    let mut study = hexamap::input::dynamics_study::DynamicsStudy::load(path)?;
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
        report_pictures(defaults::dynamics_pictures(&folder, &study), args.quiet);
    }
    Ok(success_if(summary.failed.is_empty()))
}

/// `hexamap dynamics`: one state through Newton-Euler (and virtual work with --check), or
/// a `--to` motion. Exit code 1 when the state (or a sample) has no dynamics.
fn dynamics(args: DynamicsArgs) -> Result<ExitCode> {
    let (robot, mode) = load_robot(&args.robot)?;
    let mass = args.mass(&robot)?;
    let pose = Pose::from_mm_deg(args.pose.context("--pose is needed without a study")?);
    if let Some(end) = args.to {
        let motion = Motion::new(pose, Pose::from_mm_deg(end), args.duration, args.samples)?;
        let mut out: Box<dyn std::io::Write> = match &args.output {
            Some(path) => Box::new(std::io::BufWriter::new(
                std::fs::File::create(path)
                    .with_context(|| format!("creating '{}'", path.display()))?,
            )),
            None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
        };
        let summary = motion
            .run(&robot, &mass, mode, args.check, &mut out)
            .context("writing the time series")?;
        for line in hexamap::run::motion::summary_lines(&summary) {
            note!("{line}");
        }
        return Ok(success_if(summary.failed.is_empty()));
    }
    if args.output.is_some() {
        anyhow::bail!(
            "--output needs --to (a CSV file for the motion) or a study (its output folder)"
        );
    }
    let (twist, accel) = (args.twist, args.accel);
    let state = State { pose, twist, accel };
    let report =
        state_report(&robot, &mass, mode, &state, args.check, args.json).context("writing JSON")?;
    put!("{}", report.text);
    Ok(success_if(report.ok))
}

/// Prints the pictures and report a run wrote, and why some were not drawn. A picture
/// that fails is a warning: the run's data are written and complete.
fn report_pictures(pictures: Result<RunPictures, hexamap::plot::PlotError>, quiet: bool) {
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
    for line in text::pictures(&pictures) {
        note!("{line}");
    }
}

fn plot(args: PlotArgs) -> Result<ExitCode> {
    let options = args.options();
    let outcome = hexamap::plot::heatmap::plot_map(&options)?;
    for note in &outcome.notes {
        note!("note: {note}");
    }
    if options.atlas.is_some() {
        note!("{} atlas points on the slice", outcome.points);
    }
    note!("{}", outcome.range);
    note!("wrote {}", outcome.output.display());
    Ok(ExitCode::SUCCESS)
}

fn create_folder(folder: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(folder)
        .with_context(|| format!("creating the output folder '{}'", folder.display()))
}

/// `hexamap plot-dynamics`: the torque and joint-force pictures of a dynamics CSV.
fn plot_dynamics(args: cli::PlotDynamicsArgs) -> Result<ExitCode> {
    let folder = args.folder();
    create_folder(&folder)?;
    let extensions = cli::extensions(&args.formats);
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
    let study = Study::load(&args.study)?;
    let data = Figure3Data::from_study(&study, &args.study, args.at.as_deref())?;
    let folder = args.output.clone().unwrap_or_else(|| study.folder.clone());
    create_folder(&folder)?;
    let view = args.view();
    let extensions = cli::extensions(&args.formats);
    let (robot_size, axes_size) = (args.robot_size, args.axes_size);
    let files = write_figures(&data, view, &folder, &extensions, robot_size, axes_size)?;
    put!("{}", text::fig3(&data));
    for file in files {
        note!("wrote {}", file.display());
    }
    Ok(ExitCode::SUCCESS)
}
