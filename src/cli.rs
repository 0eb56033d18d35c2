//! Command-line interface: clap derive, and the options of each command checked and
//! turned into the library's (run options, metric settings). The work is done by the
//! library.

use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};
use hexamap::input::values;
use hexamap::kinematics::{ForwardOptions, Pose, Start};
use hexamap::metrics::{Band, MetricSettings, Thresholds};
use hexamap::output::format::Format;
use hexamap::robot::mass::MassModel;
use hexamap::robot::{Robot, WorkingMode};

#[derive(Debug, Parser)]
#[command(
    name = "hexamap",
    version,
    about = "Workspace maps of Hexa-type parallel robots (6-R(U)S, rotary Stewart)",
    after_help = EXIT_CODES
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The exit codes of every command (README "Exit codes"; tested).
pub const EXIT_CODES: &str = "Exit codes:
  0  done (also `pose` of an unreachable pose: the report says why)
  1  done, but without the answer asked for: `fk` did not converge, `design` found no
     design that meets its constraints, `dynamics` has states or samples without
     dynamics (they are in its files with their times)
  2  an error: bad input (the message names the file, the key and the fix), a refused
     run (an existing output, a folder in use, no room on the disk or in memory), a
     failed write; nothing is passed off as complete
  3  stopped by Ctrl-C or SIGTERM: `map` and `design` continue with --resume; `atlas`
     keeps nothing and is run again";

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Every metric at one pose: actuator angles, determinants, eigenvalues and band,
    /// per-DOF capabilities, force ellipsoid.
    Pose(PoseArgs),
    /// Forward kinematics: the pose from six actuator angles (Newton iteration).
    Fk(FkArgs),
    /// Run a study: evaluate every pose of its sampler in parallel and write the map
    /// (map.csv and/or map.h5, as the study's `formats` or --formats say), summary.json,
    /// study.toml and the pictures into its output folder.
    Map(MapArgs),
    /// Join the shards of a study run with `map --shard i/N` into the outputs one
    /// unsharded run writes (identical CSV, HDF5 datasets and summary).
    Merge(MergeArgs),
    /// Singularity atlas of a grid or path study: every det_jx (type II), ti_j (type I)
    /// and reachability sign change along an edge, refined (atlas.csv, atlas-summary.json).
    Atlas(AtlasArgs),
    /// Design optimisation of a design study: search the robot-file variables for the
    /// geometry whose task map best meets the objectives under the constraints
    /// (designs.csv, best.toml, best-task.toml, design-summary.json; pareto.csv with
    /// several objectives).
    #[command(
        after_help = "Design studies, each of their keys and every quantity are described in docs/model.md#design-studies of the hexamap source; studies/paper-design.toml is an example."
    )]
    Design(DesignArgs),
    /// Inverse dynamics (Newton-Euler): a dynamics study's trajectory (dynamics.csv,
    /// dynamics.h5, dynamics-summary.json), or one state: actuator torques and every
    /// joint force.
    Dynamics(Box<DynamicsArgs>),
    /// Heatmap of one metric on a 2-D slice of a grid study's map (PNG or SVG), with an
    /// atlas's singularity points overlaid if given.
    Plot(PlotArgs),
    /// Pictures of a dynamics time series (a CSV of `dynamics --to ... --output` or a
    /// dynamics run's dynamics.csv): the six torques against time and the joint-force
    /// magnitudes per joint type.
    PlotDynamics(PlotDynamicsArgs),
    /// The paper's Fig. 3 pictures of a path study (the robot with its force ellipsoids
    /// at chosen points, the semi-axes along the path), without running the map.
    PlotFig3(PlotFig3Args),
    /// Robot geometry: show a preset or robot file, list the presets, start a robot file.
    #[command(
        after_help = "Robot files, each of their keys, the model and every metric are \
described in docs/model.md of the hexamap source. `hexamap robot new > my-robot.toml` starts \
a robot file."
    )]
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
}

#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Print the derived geometry (every Ps, e, r, bp, the limits) of a preset or file.
    Show {
        /// A preset name (see `hexamap robot list`) or a robot file (.toml).
        robot: String,
        /// Print it as an explicit robot file instead, its numbers rounded for reading (to
        /// within 1e-12 of each quantity's scale; the file says so at its top).
        #[arg(long)]
        toml: bool,
        /// With --toml: write every number exactly, so the file loads back to the same
        /// robot bit for bit (the text hexamap keeps in output files and digests).
        #[arg(long, requires = "toml")]
        exact: bool,
    },
    /// List the built-in presets.
    List,
    /// Print a commented robot file to start from (the `paper` preset's values; every
    /// key explained): `hexamap robot new > my-robot.toml`.
    New {
        /// The parametric form, `[hexa]`: three pairs of chains from a few lengths (the
        /// default).
        #[arg(long, conflicts_with = "explicit")]
        parametric: bool,
        /// The explicit form, `[[chain]]`: every joint position and axis given.
        #[arg(long)]
        explicit: bool,
    },
}

#[derive(Debug, Args)]
pub struct MapArgs {
    /// The study file (TOML, see studies/).
    pub study: std::path::PathBuf,
    /// Output folder instead of the study's.
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Worker threads, 1 to 1024 (default: one per core).
    #[arg(long, value_parser = parse_threads, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Overwrite an existing output (or a stopped run).
    #[arg(long)]
    pub force: bool,
    /// Continue a run stopped by Ctrl-C, SIGTERM or a crash, from its last checkpoint.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Seconds between checkpoints: a crash loses at most this much work (default 2, or
    /// 30 when HDF5 is written: each checkpoint closes an HDF5 segment, joined at the end).
    #[arg(long, value_parser = parse_seconds, allow_hyphen_values = true)]
    pub checkpoint_seconds: Option<f64>,
    /// No progress and no printed summary (for scripts).
    #[arg(long)]
    pub quiet: bool,
    /// Run only part i of N of the study (1 <= i <= N), into `shard-i-of-N/` in the
    /// output folder; join the parts with `hexamap merge`.
    #[arg(long, value_name = "i/N")]
    pub shard: Option<hexamap::run::map::Shard>,
    /// Output formats instead of the study's, e.g. `--formats csv,hdf5`.
    #[arg(long, value_delimiter = ',', value_enum)]
    pub formats: Option<Vec<Format>>,
    /// Write no pictures and no report.html.
    #[arg(long)]
    pub no_plots: bool,
    /// Print what the run would take (rows, output sizes, time on these threads, the
    /// disk space it needs and has; of one shard with --shard) and stop: writes nothing.
    #[arg(long, conflicts_with_all = ["resume", "force"])]
    pub estimate: bool,
}

#[derive(Debug, Args)]
pub struct DesignArgs {
    /// The design study (TOML, `kind = "design"`, see studies/paper-design.toml).
    pub study: std::path::PathBuf,
    /// Output folder instead of the study's.
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Worker threads, 1 to 1024 (default: one per core); the designs do not depend on it.
    #[arg(long, value_parser = parse_threads, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Overwrite an existing design run (or a stopped one).
    #[arg(long)]
    pub force: bool,
    /// Continue a run stopped by Ctrl-C, SIGTERM or a crash, from its last generation.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Print what the run would take (candidates, task poses, time on these threads) and
    /// stop: writes nothing.
    #[arg(long, conflicts_with_all = ["resume", "force"])]
    pub estimate: bool,
    /// No progress and no printed summary (for scripts).
    #[arg(long)]
    pub quiet: bool,
    /// Output formats instead of the study's (`hdf5` adds designs.h5).
    #[arg(long, value_delimiter = ',', value_enum)]
    pub formats: Option<Vec<Format>>,
    /// Write no pictures and no design-report.html.
    #[arg(long)]
    pub no_plots: bool,
}

#[derive(Debug, Args)]
pub struct AtlasArgs {
    /// The study file (TOML, see studies/): a grid or a path.
    pub study: std::path::PathBuf,
    /// Output folder instead of the study's.
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Worker threads, 1 to 1024 (default: one per core).
    #[arg(long, value_parser = parse_threads, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Overwrite an existing atlas.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// Output formats instead of the study's (`hdf5` adds atlas.h5).
    #[arg(long, value_delimiter = ',', value_enum)]
    pub formats: Option<Vec<Format>>,
    /// Write no picture and no atlas-report.html.
    #[arg(long)]
    pub no_plots: bool,
    /// Print the nodes, edges, expected crossings, file sizes, time and free disk space,
    /// and write nothing.
    #[arg(long, conflicts_with = "force")]
    pub estimate: bool,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The map: a map.h5, a map.csv (with its summary.json beside it) or a run's folder.
    pub map: std::path::PathBuf,
    /// The metric to draw (a map column).
    #[arg(long, default_value = "cond")]
    pub metric: String,
    /// The horizontal and vertical axes, e.g. `x,z` (default: x,z when both vary).
    #[arg(long, value_parser = parse_axes)]
    pub axes: Option<(String, String)>,
    /// Values of the other grid axes, e.g. `y=0,roll=0` (mm, degrees; snapped to the
    /// nearest grid value; default: the slice with the most reachable cells).
    #[arg(long, value_delimiter = ',', value_parser = parse_assignment, allow_hyphen_values = true)]
    pub at: Vec<(String, f64)>,
    /// Log colour scale (the default for cond).
    #[arg(long, conflicts_with = "linear")]
    pub log: bool,
    /// Linear colour scale (the default except for cond).
    #[arg(long)]
    pub linear: bool,
    /// The colour range LO,HI in the metric's units, e.g. `0,50` (LO > 0 on a log scale);
    /// cells beyond it take the end colours. Default: the slice's whole range, or its 1st
    /// to 99th percentile when a few cells far beyond them would squash the rest.
    #[arg(long, value_name = "LO,HI", value_parser = hexamap::plot::heatmap::parse_range, allow_hyphen_values = true)]
    pub range: Option<(f64, f64)>,
    /// Overlay the refined singularity points of an atlas (atlas.csv, atlas.h5 or its
    /// folder) that lie on the slice.
    #[arg(long)]
    pub atlas: Option<std::path::PathBuf>,
    /// The picture (.png or .svg; default: plot-<metric>-<x>-<y>-at-<fixed axes>.png beside
    /// the map, e.g. plot-cond-x-z-at-y0mm.png).
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "900x700")]
    pub size: hexamap::plot::Size,
}

#[derive(Debug, Args)]
pub struct PlotDynamicsArgs {
    /// The dynamics CSV (columns t_s, status, tau1_nm .., f_b1_n .., f_c1_n .., f_a1_n ..,
    /// m_a1_nm ..).
    pub csv: std::path::PathBuf,
    /// Folder for dynamics-torques.<ext> and dynamics-forces.<ext> (default: the CSV's).
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Picture formats, e.g. `--formats png,svg`.
    #[arg(long, value_delimiter = ',', value_enum, default_value = "png")]
    pub formats: Vec<PictureFormat>,
    /// Size of the torque picture in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1000x600")]
    pub torques_size: hexamap::plot::Size,
    /// Size of the force picture in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1400x1000")]
    pub forces_size: hexamap::plot::Size,
}

#[derive(Debug, Args)]
pub struct PlotFig3Args {
    /// The path study (TOML), e.g. studies/paper-fig3.toml.
    pub study: std::path::PathBuf,
    /// Path coordinates (mm from the path's start) where the robot is drawn, e.g.
    /// `--at 0,150,190`; each snaps to the nearest reachable pose (default: start,
    /// middle, end).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub at: Option<Vec<f64>>,
    /// The view of the robot as azimuth,elevation (degrees).
    #[arg(long, value_parser = parse_view, allow_hyphen_values = true, default_value = "-75,22")]
    pub view: (f64, f64),
    /// Folder for fig3-robot.<ext> and fig3-semi-axes.<ext> (default: the study's output).
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Picture formats, e.g. `--formats png,svg`.
    #[arg(long, value_delimiter = ',', value_enum, default_value = "png")]
    pub formats: Vec<PictureFormat>,
    /// Size of the robot picture in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1500x620")]
    pub robot_size: hexamap::plot::Size,
    /// Size of the semi-axes picture in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1000x700")]
    pub axes_size: hexamap::plot::Size,
}

fn parse_view(text: &str) -> Result<(f64, f64), String> {
    match parse_numbers(text)?.as_slice() {
        [az, el] if el.abs() <= 90.0 => Ok((*az, *el)),
        [_, _] => Err("the elevation must be within -90..90 degrees, e.g. -75,22".into()),
        other => Err(format!(
            "expected azimuth,elevation (2 numbers, degrees), got {}",
            other.len()
        )),
    }
}

fn parse_axes(text: &str) -> Result<(String, String), String> {
    match text
        .split(',')
        .map(str::trim)
        .collect::<Vec<_>>()
        .as_slice()
    {
        [a, b] => Ok((a.to_string(), b.to_string())),
        _ => Err(format!(
            "'{text}': give two axes, horizontal then vertical, e.g. x,z"
        )),
    }
}

fn parse_assignment(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("'{text}' is not name=value, e.g. y=0"))?;
    let value: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| format!("'{value}' in '{text}' is not a finite number"))?;
    Ok((name.trim().to_string(), value))
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The study file the shards ran.
    pub study: std::path::PathBuf,
    /// The output folder the shards were written into, instead of the study's.
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
    /// Formats of the shards, if they were run with --formats.
    #[arg(long, value_delimiter = ',', value_enum)]
    pub formats: Option<Vec<Format>>,
    /// Overwrite an existing merged output.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// Write no pictures and no report.html for the merged map.
    #[arg(long)]
    pub no_plots: bool,
}

/// A picture format, `--formats png,svg`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PictureFormat {
    Png,
    Svg,
}

/// The file extensions of `formats`, as the picture writers take them.
pub fn extensions(formats: &[PictureFormat]) -> Vec<&'static str> {
    formats
        .iter()
        .map(|f| match f {
            PictureFormat::Png => hexamap::plot::Format::Png,
            PictureFormat::Svg => hexamap::plot::Format::Svg,
        })
        .map(hexamap::plot::Format::extension)
        .collect()
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Mode {
    ElbowOut,
    ElbowIn,
}

impl From<Mode> for WorkingMode {
    fn from(mode: Mode) -> Self {
        match mode {
            Mode::ElbowOut => WorkingMode::ElbowOut,
            Mode::ElbowIn => WorkingMode::ElbowIn,
        }
    }
}

#[derive(Debug, Args)]
pub struct RobotArgs {
    /// A preset name (see `hexamap robot list`) or a robot file (.toml).
    #[arg(long, default_value = "paper")]
    pub robot: String,
    /// Working mode; default: the robot's own.
    #[arg(long, value_enum)]
    pub mode: Option<Mode>,
}

#[derive(Debug, Args)]
pub struct PoseArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// The pose x,y,z,roll,pitch,yaw of the tool point Pc (mm, degrees).
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    pub pose: [f64; 6],
    /// Characteristic length L of the normalisation (mm); default: the arm length.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub length: Option<f64>,
    /// The band on the eigenvalues of J_nᵀJ_n, as low,high (numbers or fractions).
    #[arg(long, value_parser = parse_band, default_value = "1/9,9")]
    pub band: Band,
    /// Serial singularity when some |ti_j| is below this.
    #[arg(long, default_value_t = hexamap::metrics::Thresholds::default().ti)]
    pub ti_threshold: f64,
    /// Parallel singularity when |det_jx_n| is below this.
    #[arg(long, default_value_t = hexamap::metrics::Thresholds::default().det_jx_n)]
    pub det_threshold: f64,
    /// Parallel singularity when cond is above this.
    #[arg(long, default_value_t = hexamap::metrics::Thresholds::default().cond)]
    pub cond_threshold: f64,
    /// One JSON object with the metric names as keys, instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

impl PoseArgs {
    /// The metric settings of the robot with the options given; `--length` is checked
    /// by the rule of a study's `metrics.length`.
    pub fn settings(&self, robot: &Robot) -> anyhow::Result<MetricSettings> {
        let mut settings = MetricSettings::for_robot(robot);
        if let Some(length_mm) = self.length {
            settings.length = values::length(length_mm)
                .map_err(|e| anyhow::anyhow!("--length {e}, got {length_mm}"))?;
        }
        settings.band = self.band;
        settings.thresholds = Thresholds {
            ti: self.ti_threshold,
            det_jx_n: self.det_threshold,
            cond: self.cond_threshold,
        };
        Ok(settings)
    }
}

#[derive(Debug, Args)]
pub struct FkArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// The six actuator angles θ1..θ6 (degrees).
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    pub theta: [f64; 6],
    /// Starting pose x,y,z,roll,pitch,yaw (mm, degrees), for plain Newton from it.
    /// Default: the robot's home pose (on the z axis, zero orientation, at the
    /// best-conditioned height of the longest reachable stretch of the axis), from which
    /// the solution is followed along the actuator angles so that it stays in the home
    /// pose's assembly mode. Either way a warning says when the answer lies across a type
    /// II singularity (det_jx = 0) from the starting pose.
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    pub guess: Option<[f64; 6]>,
    /// Largest rod-length error accepted (mm).
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Newton iterations allowed.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct DynamicsArgs {
    /// A dynamics study (TOML, see studies/paper-dynamics.toml): runs its trajectory and
    /// writes dynamics.csv, dynamics.h5 and dynamics-summary.json into its output folder.
    /// Without it, one state (--pose, --twist, --accel) or a --to motion.
    #[arg(conflicts_with_all = ["pose", "to", "twist", "accel", "json", "wrench", "robot", "mode"])]
    pub study: Option<std::path::PathBuf>,
    /// With a study: overwrite an existing output.
    #[arg(long, requires = "study")]
    pub force: bool,
    /// With a study: no printed summary (for scripts).
    #[arg(long, requires = "study")]
    pub quiet: bool,
    /// With a study: no pictures (dynamics-torques.png, dynamics-forces.png) and no
    /// dynamics-report.html.
    #[arg(long, requires = "study")]
    pub no_plots: bool,
    #[command(flatten)]
    pub robot: RobotArgs,
    /// The pose x,y,z,roll,pitch,yaw of the tool point Pc (mm, degrees).
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true, required_unless_present = "study")]
    pub pose: Option<[f64; 6]>,
    /// The platform twist vx,vy,vz,wx,wy,wz: velocity of Pc (mm/s) and angular velocity
    /// (deg/s), world axes.
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true, default_value = "0,0,0,0,0,0")]
    pub twist: [f64; 6],
    /// The twist rate ax,ay,az,alx,aly,alz: acceleration of Pc (mm/s²) and angular
    /// acceleration (deg/s²), world axes.
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true, default_value = "0,0,0,0,0,0")]
    pub accel: [f64; 6],
    /// External wrench fx,fy,fz,mx,my,mz on the platform at Pc (N, N·m, world axes),
    /// instead of the robot file's.
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    pub wrench: Option<[f64; 6]>,
    /// Also compute the torques by virtual work and print the difference (with a study:
    /// per sample, as the study's `check = true`).
    #[arg(long)]
    pub check: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Run a point-to-point motion from --pose to this pose x,y,z,roll,pitch,yaw (mm,
    /// degrees), quintic time law, at rest at both ends, and write its time series as CSV,
    /// with the columns of a dynamics study's dynamics.csv (--twist and --accel are then not
    /// used; --check adds the virtual-work torques).
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true, conflicts_with_all = ["twist", "accel", "json"])]
    pub to: Option<[f64; 6]>,
    /// Duration of the --to motion (s).
    #[arg(long, default_value_t = 0.5, requires = "to")]
    pub duration: f64,
    /// Samples of the --to motion, both ends included.
    #[arg(long, default_value_t = 101, requires = "to")]
    pub samples: usize,
    /// CSV file for the --to motion (default: standard output); with a study, the output
    /// folder instead of the study's.
    #[arg(long)]
    pub output: Option<std::path::PathBuf>,
}

fn parse_numbers(text: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|item| {
            let item = item.trim();
            item.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("'{item}' is not a finite number"))
        })
        .collect()
}

/// Six comma-separated numbers.
fn parse_six(text: &str) -> Result<[f64; 6], String> {
    let values = parse_numbers(text)?;
    <[f64; 6]>::try_from(values.as_slice()).map_err(|_| {
        format!(
            "expected 6 comma-separated numbers, got {}: give all six, e.g. 0,0,-450,0,0,0",
            values.len()
        )
    })
}

/// Most worker threads accepted: more than any machine's cores, and each thread keeps
/// chunks in flight, so a mistyped count would take the memory with it.
pub const MAX_THREADS: usize = 1024;

fn parse_threads(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a whole number of threads from 1 to {MAX_THREADS} (leave it out for one per core)"
        )),
    }
}

/// Seconds between checkpoints: a finite number, 0 or more.
fn parse_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s >= 0.0 && s.is_finite() => Ok(s),
        _ => Err(
            "expected a finite number of seconds, 0 or more (0: a checkpoint after every chunk)"
                .into(),
        ),
    }
}

/// low,high: checked by the rule of a study's `metrics.band`.
/// "low,high", each a number or a fraction such as `1/9`.
fn parse_band(text: &str) -> Result<Band, String> {
    let number = |item: &str| -> Result<f64, String> {
        let item = item.trim();
        let value = match item.split_once('/') {
            Some((p, q)) => match (p.trim().parse::<f64>(), q.trim().parse::<f64>()) {
                (Ok(p), Ok(q)) => Some(p / q),
                _ => None,
            },
            None => item.parse::<f64>().ok(),
        };
        value
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("'{item}' is not a finite number or fraction"))
    };
    let values = text
        .split(',')
        .map(number)
        .collect::<Result<Vec<f64>, String>>()?;
    match values.as_slice() {
        [low, high] => values::band(*low, *high).map_err(|e| format!("the band {e}, e.g. 1/9,9")),
        other => Err(format!(
            "expected low,high (2 numbers), got {}",
            other.len()
        )),
    }
}

impl MapArgs {
    /// The map job's options (`--checkpoint-seconds` is checked when parsed).
    pub fn run_options(&self) -> anyhow::Result<hexamap::run::map::RunOptions> {
        Ok(hexamap::run::map::RunOptions {
            folder: self.output.clone(),
            threads: self.threads,
            formats: self.formats.clone(),
            force: self.force,
            checkpoint_seconds: self.checkpoint_seconds,
            shard: self.shard,
        })
    }
}

impl MergeArgs {
    /// The options of the map job whose shards are merged.
    pub fn run_options(&self) -> hexamap::run::map::RunOptions {
        hexamap::run::map::RunOptions {
            folder: self.output.clone(),
            formats: self.formats.clone(),
            force: self.force,
            ..Default::default()
        }
    }
}

impl DesignArgs {
    pub fn options(&self) -> hexamap::run::design::DesignOptions {
        hexamap::run::design::DesignOptions {
            folder: self.output.clone(),
            threads: self.threads,
            force: self.force,
            resume: self.resume,
            formats: self.formats.clone(),
        }
    }
}

impl AtlasArgs {
    pub fn options(&self) -> hexamap::run::atlas::AtlasOptions {
        hexamap::run::atlas::AtlasOptions {
            folder: self.output.clone(),
            threads: self.threads,
            formats: self.formats.clone(),
            force: self.force,
            stop: None,
        }
    }
}

impl PlotArgs {
    pub fn options(self) -> hexamap::plot::heatmap::PlotOptions {
        hexamap::plot::heatmap::PlotOptions {
            map: self.map,
            request: hexamap::plot::heatmap::SliceRequest {
                metric: self.metric,
                axes: self.axes,
                at: self.at,
            },
            // Neither: the metric's own default.
            log: match (self.log, self.linear) {
                (true, _) => Some(true),
                (_, true) => Some(false),
                _ => None,
            },
            range: self.range,
            atlas: self.atlas,
            output: self.output,
            size: self.size,
        }
    }
}

impl PlotDynamicsArgs {
    /// The folder for the pictures: `--output`, else the CSV's own.
    pub fn folder(&self) -> std::path::PathBuf {
        match &self.output {
            Some(folder) => folder.clone(),
            None => match self.csv.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => std::path::PathBuf::from("."),
            },
        }
    }
}

impl FkArgs {
    /// The starting pose and its actuator angles in `mode`: `--guess` (angles only when
    /// it is reachable, else zeros; plain Newton does not use them), else the robot's home pose.
    pub fn start(&self, robot: &Robot, mode: WorkingMode) -> anyhow::Result<Start> {
        let pose = match self.guess {
            Some(values) => Pose::from_mm_deg(values),
            None => hexamap::output::report::home_pose(robot, mode)
                .context("finding a starting pose; give one with --guess")?,
        };
        let theta = hexamap::kinematics::solve_chains(robot, &pose, mode)
            .map(|ik| ik.theta)
            .unwrap_or_default();
        Ok(Start { pose, theta })
    }

    pub fn options(&self) -> ForwardOptions {
        ForwardOptions {
            tolerance: hexamap::units::mm(self.tolerance),
            max_iterations: self.max_iterations,
        }
    }
}

impl DynamicsArgs {
    /// The robot's mass model, with `--wrench` instead of its external wrench.
    pub fn mass(&self, robot: &Robot) -> anyhow::Result<MassModel> {
        let mut mass = robot.mass.clone().with_context(|| {
            format!(
                "robot `{}` has no mass model: add a [mass] table to its robot file (see README, Inverse dynamics)",
                self.robot.robot
            )
        })?;
        if let Some(w) = self.wrench {
            mass.external_wrench = nalgebra::Vector6::from_row_slice(&w);
        }
        Ok(mass)
    }
}

impl PlotFig3Args {
    pub fn view(&self) -> hexamap::plot::robot::View {
        hexamap::plot::robot::View {
            azimuth: self.view.0.to_radians(),
            elevation: self.view.1.to_radians(),
        }
    }
}
