//! Design studies (TOML, `version = 1`, `kind = "design"`): which robot-file keys may
//! change and within which bounds, the task the robot must serve, the constraints and
//! the objectives of `hexamap design` (docs/model.md#design-studies). Errors name the
//! file, the key and the fix, like map studies.
//!
//! The task is a map study's `sampler`, `orientations`, `metrics` and `dynamics` under
//! `[task]`: a candidate is judged by the map `hexamap map` would write of that study
//! with the candidate's robot, so each candidate's task is built here as the text of a
//! map study ([`DesignStudy::task_text`]) and read by the map study reader. The files a
//! design writes (`best-task.toml`) are those texts, so `hexamap map` reproduces every
//! figure of the best design exactly.

mod criteria;
mod sections;
mod variables;

pub use criteria::{Aggregate, BandKind, Bound, Objective, Quantity};
pub use variables::{DesignVariable, Relation, WORKSPACE_Z, value_in, with_values};

use crate::input::error::{KeyError, StudyError};
use crate::input::robot_overrides::overridden_table;
use crate::input::study::{Study, name_and_output, sampler_of};
use crate::output::format::Format;
use crate::sampling::{PoseList, Sampler};
use crate::suggest::closest;
use sections::{DesignFile, WorkspaceSection};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The search's settings (`[search]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SearchSettings {
    pub method: SearchMethod,
    /// Candidates a generation.
    pub population: usize,
    /// The evaluation budget: the search stops after the generation that reaches it.
    pub evaluations: usize,
    pub seed: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchMethod {
    /// Differential evolution (one objective).
    Evolution,
    /// NSGA-II (one or several objectives: a Pareto front).
    Nsga2,
}

impl SearchMethod {
    pub fn name(self) -> &'static str {
        match self {
            SearchMethod::Evolution => "evolution",
            SearchMethod::Nsga2 => "nsga2",
        }
    }
}

/// The shape of a regular workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A cube of the given side, a grid of `points` along each edge.
    Cube,
    /// An upright cylinder as high as its diameter: `points` levels, each a centre and
    /// rings at `points - 1` radii, ring k of 6k points.
    Cylinder,
}

/// The file of a cylindrical workspace's positions, beside its map study.
pub const CYLINDER_POSES: &str = "best-workspace-poses.csv";

/// The regular workspace (`[workspace]`): the largest cube or cylinder centred on the z
/// axis inside which every pose (over the task's orientations) meets the constraints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    pub shape: Shape,
    /// The centre's height (mm); `None` when the search chooses it (the variable
    /// [`WORKSPACE_Z`]).
    pub z_mm: Option<f64>,
    /// The largest side tried (mm).
    pub max_mm: f64,
    /// Grid points along each edge (a cube), levels and rings (a cylinder).
    pub points: usize,
    /// The side is known within this when the bisection stops (mm).
    pub tolerance_mm: f64,
}

/// A validated design study.
pub struct DesignStudy {
    pub name: String,
    pub description: Option<String>,
    /// The study file, and its text (stored with the outputs, checked on resume).
    pub path: PathBuf,
    pub text: String,
    pub folder: PathBuf,
    pub formats: Vec<Format>,
    /// The task with the starting robot.
    pub task: Study,
    pub variables: Vec<DesignVariable>,
    /// Each variable's value in the starting robot (the middle of a `workspace.z_mm`
    /// range), when every one has one within its bounds: the search starts from it.
    pub start: Option<Vec<f64>>,
    pub relations: Vec<Relation>,
    /// Every constraint but the relations, in the file's order after `reachable` (an
    /// `at_least = 1` on `reachable_share`) and `in_band` (on `in_band_share`, …).
    pub bounds: Vec<Bound>,
    pub objectives: Vec<Objective>,
    pub workspace: Option<Workspace>,
    pub search: SearchSettings,
    /// `robot.use` as resolved beside the study, `robot.mode`, `robot.set`.
    robot_spec: String,
    mode: Option<String>,
    base_set: Table,
    /// `[task]`'s sections, written into every task study.
    task_sections: Table,
}

/// The sections a `[task]` holds: those of a map study that say which poses and how they
/// are judged.
const TASK_SECTIONS: [&str; 4] = ["sampler", "orientations", "metrics", "dynamics"];

impl DesignStudy {
    /// Reads and validates `path`.
    pub fn load(path: &Path) -> Result<DesignStudy, StudyError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            StudyError::new(
                &file,
                KeyError::whole_file(format!(
                    "cannot read the design study ({e}): check the path"
                )),
            )
        })?;
        let fail = |e: KeyError| StudyError::new(&file, e.located_in(&text));
        let parsed: DesignFile = toml::from_str(&text).map_err(|e| {
            fail(KeyError::whole_file(crate::suggest::with_suggestion(
                &e.to_string(),
            )))
        })?;
        Self::from_parsed(path, parsed, text.clone()).map_err(fail)
    }

    fn from_parsed(path: &Path, file: DesignFile, text: String) -> Result<DesignStudy, KeyError> {
        if file.version != 1 {
            return Err(KeyError::at(
                "version",
                format!(
                    "`version` = {} is not supported: this hexamap reads version 1",
                    file.version
                ),
            ));
        }
        if file.kind.as_deref() != Some("design") {
            return Err(KeyError::at(
                "kind",
                "a design study has `kind = \"design\"`: add it (a map study has no `kind`; run it with `hexamap map`)",
            ));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let (name, folder, formats) =
            name_and_output(path, file.name, file.output.folder, file.output.formats)?;
        for key in file.task.keys() {
            if !TASK_SECTIONS.contains(&key.as_str()) {
                let hint = closest(key, TASK_SECTIONS.iter().copied())
                    .map(|n| format!("did you mean `task.{n}`? "))
                    .unwrap_or_default();
                return Err(KeyError::at(
                    format!("task.{key}"),
                    format!(
                        "unknown key `task.{key}`: {hint}[task] holds a map study's {}",
                        TASK_SECTIONS.map(|s| format!("`{s}`")).join(", ")
                    ),
                ));
            }
        }
        if !file.task.contains_key("sampler") {
            return Err(KeyError::at(
                "task.sampler",
                "`[task]` needs a `[task.sampler]`: the poses (or positions, with `[task.orientations]`) the robot must serve, written as a map study's `[sampler]`",
            ));
        }
        let robot_spec = file.robot.spec(base);
        let base_set = file.robot.set.clone().unwrap_or_default();
        // The task with the starting robot: every section checked as a map study's.
        let head = study_head(
            &name,
            "task",
            &robot_spec,
            file.robot.mode.as_deref(),
            base_set.clone(),
            None,
        );
        let task =
            Study::from_text(path, with_sections(head, &file.task, true)).map_err(in_task)?;
        let mut study = DesignStudy {
            name,
            description: file.description,
            path: path.to_path_buf(),
            text,
            folder,
            formats,
            task,
            variables: variables::variables(&file.variables)?,
            start: None,
            relations: Vec::new(),
            bounds: Vec::new(),
            objectives: Vec::new(),
            workspace: None,
            search: SearchSettings {
                method: SearchMethod::Evolution,
                population: 0,
                evaluations: 0,
                seed: 0,
            },
            robot_spec,
            mode: file.robot.mode.clone(),
            base_set,
            task_sections: file.task,
        };
        study.workspace = file.workspace.as_ref().map(workspace).transpose()?;
        if let Some(Workspace { z_mm: None, .. }) = study.workspace {
            let WorkspaceSection { z_mm, .. } = file.workspace.as_ref().expect("a workspace");
            let (low, high) = z_range(z_mm).expect("checked by `workspace`");
            study.variables.push(DesignVariable {
                name: WORKSPACE_Z.to_string(),
                low,
                high,
                step: None,
            });
        }
        study.start = study.check_variables()?;
        study.relations = variables::relations(&file.constraints.relations, &study.variables)?;
        let has_workspace = study.workspace.is_some();
        study.bounds = bounds(&file.constraints, &study.task, has_workspace)?;
        study.objectives = objectives(&file.objectives, &study.task, has_workspace)?;
        study.search = search(&file.search, study.objectives.len(), study.variables.len())?;
        Ok(study)
    }

    /// The robot-file keys of `robot.set` with the robot variables of `values` written over
    /// them.
    pub fn robot_set(&self, values: &[f64]) -> Table {
        with_values(&self.base_set, &self.variables, values)
    }

    /// The text of the map study of the task for the design `values`, its robot the
    /// `robot.use` of the study with the design's keys set, or, with `robot_file`, that
    /// file and no keys set.
    pub fn task_text(&self, values: &[f64], robot_file: Option<&str>) -> String {
        with_sections(
            self.head("task", values, robot_file),
            &self.task_sections,
            true,
        )
    }

    /// The text of the map study of the regular workspace of side `side_mm` for `values`:
    /// a grid of the cube centred on the z axis at the design's height, over the task's
    /// orientations and with its metrics.
    pub fn workspace_text(&self, values: &[f64], side_mm: f64, robot_file: Option<&str>) -> String {
        let mut study = self.head("workspace", values, robot_file);
        let sampler = self.workspace_sampler(values, side_mm);
        study.insert("sampler".into(), Value::Table(sampler));
        with_sections(study, &self.task_sections, false)
    }

    /// The `[sampler]` of [`DesignStudy::workspace_text`]: a grid of the cube, or the list
    /// of [`CYLINDER_POSES`].
    fn workspace_sampler(&self, values: &[f64], side_mm: f64) -> Table {
        let workspace = self.workspace.expect("a study with a [workspace]");
        let z = self.workspace_z(values);
        if workspace.shape == Shape::Cylinder {
            let mut sampler = Table::new();
            sampler.insert("kind".into(), Value::String("list".into()));
            sampler.insert("file".into(), Value::String(CYLINDER_POSES.into()));
            return sampler;
        }
        let half = side_mm / 2.0;
        let axis = |coordinate: &str, from: f64, to: f64| {
            let mut t = Table::new();
            t.insert("coordinate".into(), Value::String(coordinate.into()));
            t.insert("from".into(), Value::Float(from));
            t.insert("to".into(), Value::Float(to));
            t.insert("steps".into(), Value::Integer(workspace.points as i64));
            Value::Table(t)
        };
        let mut sampler = Table::new();
        sampler.insert("kind".into(), Value::String("grid".into()));
        let fixed = [0.0, 0.0, z, 0.0, 0.0, 0.0].map(Value::Float);
        sampler.insert("fixed".into(), Value::Array(fixed.to_vec()));
        sampler.insert(
            "axis".into(),
            Value::Array(vec![
                axis("z", z - half, z + half),
                axis("y", -half, half),
                axis("x", -half, half),
            ]),
        );
        sampler
    }

    /// The sampler of the regular workspace of side `side_mm` for `values`: that of
    /// [`DesignStudy::workspace_text`]'s study, read by the same code; the rest of that
    /// study is the design's task study.
    pub fn workspace_grid(&self, values: &[f64], side_mm: f64) -> Result<Sampler, KeyError> {
        let workspace = self.workspace.expect("a study with a [workspace]");
        if workspace.shape == Shape::Cylinder {
            // The same reader as the list sampler's, on the text of CYLINDER_POSES.
            let text = self.cylinder_poses(values, side_mm);
            return PoseList::parse_csv(CYLINDER_POSES, text.as_bytes())
                .map(Sampler::List)
                .map_err(|e| KeyError::at("workspace", format!("`workspace`: {e}")));
        }
        let base = self.path.parent().unwrap_or(Path::new("."));
        sampler_of(self.workspace_sampler(values, side_mm), base)
    }

    /// The positions of the cylinder of diameter and height `side_mm` for `values`, as the
    /// text of [`CYLINDER_POSES`] (x_mm, y_mm, z_mm and zero angles).
    pub fn cylinder_poses(&self, values: &[f64], side_mm: f64) -> String {
        let workspace = self.workspace.expect("a study with a [workspace]");
        let (z, n) = (self.workspace_z(values), workspace.points);
        let mut text = String::from("x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n");
        for level in 0..n {
            let zk = z - side_mm / 2.0 + side_mm * level as f64 / (n - 1) as f64;
            text.push_str(&format!("0,0,{zk},0,0,0\n"));
            for ring in 1..n {
                let r = side_mm / 2.0 * ring as f64 / (n - 1) as f64;
                for k in 0..6 * ring {
                    let phi = std::f64::consts::TAU * k as f64 / (6 * ring) as f64;
                    text.push_str(&format!("{},{},{zk},0,0,0\n", r * phi.cos(), r * phi.sin()));
                }
            }
        }
        text
    }

    /// The height of the regular workspace's centre for `values` (mm).
    pub fn workspace_z(&self, values: &[f64]) -> f64 {
        let workspace = self.workspace.expect("a study with a [workspace]");
        workspace.z_mm.unwrap_or_else(|| {
            let k = self.variables.iter().position(|v| v.name == WORKSPACE_Z);
            values[k.expect("a workspace.z_mm variable")]
        })
    }

    /// The task study of the design `values`; an error when its robot file is not valid.
    pub fn task_study(&self, values: &[f64]) -> Result<Study, KeyError> {
        Study::from_text(&self.path, self.task_text(values, None))
    }

    /// The robot file of the design `values`: the starting robot's file with the
    /// design's keys set (a preset in its robot-file form), loadable as it is.
    pub fn robot_file(&self, values: &[f64]) -> Result<String, KeyError> {
        let (table, _) = overridden_table(&self.robot_spec, &self.robot_set(values))?;
        Ok(toml::to_string(&table).expect("a TOML table writes"))
    }

    /// `version`, `name` and `[robot]` of a map study for `values`.
    fn head(&self, what: &str, values: &[f64], robot_file: Option<&str>) -> Table {
        let set = self.robot_set(values);
        study_head(
            &self.name,
            what,
            &self.robot_spec,
            self.mode.as_deref(),
            set,
            robot_file,
        )
    }

    /// Checks that every robot variable is a numeric key of the robot file, and returns
    /// the starting values when each has one within its bounds.
    fn check_variables(&self) -> Result<Option<Vec<f64>>, KeyError> {
        let robot_variables: Vec<&DesignVariable> = self
            .variables
            .iter()
            .filter(|v| v.name != WORKSPACE_Z)
            .collect();
        let lows: Vec<f64> = self.variables.iter().map(|v| v.low).collect();
        // Unknown keys are found by writing them over the robot file, as `robot.set` does.
        overridden_table(&self.robot_spec, &self.robot_set(&lows)).map_err(|e| {
            let key = e.key.as_deref().unwrap_or_default();
            let Some(name) = key.strip_prefix("robot.set.") else {
                return e;
            };
            let variable = robot_variables
                .iter()
                .find(|v| name.starts_with(v.name.as_str()) || v.name.starts_with(name))
                .map_or(name.to_string(), |v| v.name.clone());
            KeyError::at(
                format!("variables.{variable}"),
                e.message
                    .replace(
                        &format!("`robot.set.{name}`"),
                        &format!("`variables.\"{variable}\"`"),
                    )
                    .replace("robot.set", "variables"),
            )
        })?;
        let (start_table, _) = overridden_table(&self.robot_spec, &self.base_set)?;
        let mut start = Vec::new();
        for v in &self.variables {
            if v.name == WORKSPACE_Z {
                start.push(0.5 * (v.low + v.high));
                continue;
            }
            if let Some(found) = variables::value_at(&start_table, &v.name)
                && !matches!(found, Value::Integer(_) | Value::Float(_))
            {
                return Err(KeyError::at(
                    format!("variables.{}", v.name),
                    format!(
                        "`variables.\"{}\"`: the robot file's `{}` is {found}, not a number: a variable is a numeric key",
                        v.name, v.name
                    ),
                ));
            }
            start.push(value_in(&start_table, &v.name).unwrap_or(f64::NAN));
        }
        let inside = start
            .iter()
            .zip(&self.variables)
            .all(|(&x, v)| x >= v.low && x <= v.high);
        Ok(inside.then_some(start))
    }
}

/// `version`, `name` (`<design>-<what>`) and `[robot]` of a map study: `spec` with the
/// keys of `set`, or `robot_file` as it is.
fn study_head(
    name: &str,
    what: &str,
    spec: &str,
    mode: Option<&str>,
    set: Table,
    robot_file: Option<&str>,
) -> Table {
    let mut study = Table::new();
    study.insert("version".into(), Value::Integer(1));
    study.insert("name".into(), Value::String(format!("{name}-{what}")));
    let mut robot = Table::new();
    match robot_file {
        Some(file) => {
            robot.insert("use".into(), Value::String(file.into()));
        }
        None => {
            robot.insert("use".into(), Value::String(spec.into()));
            if !set.is_empty() {
                robot.insert("set".into(), Value::Table(set));
            }
        }
    }
    if let Some(mode) = mode {
        robot.insert("mode".into(), Value::String(mode.into()));
    }
    study.insert("robot".into(), Value::Table(robot));
    study
}

/// The map study `head` with the task's sections (but its sampler unless `sampler`), as
/// text.
fn with_sections(mut head: Table, sections: &Table, sampler: bool) -> String {
    for (k, v) in sections
        .iter()
        .filter(|(k, _)| sampler || k.as_str() != "sampler")
    {
        head.insert(k.clone(), v.clone());
    }
    toml::to_string(&head).expect("a TOML table writes")
}

/// A task section's error as the design study names it: `task.sampler.axis[1].steps`.
fn in_task(e: KeyError) -> KeyError {
    let Some(key) = e.key.as_deref() else {
        return e;
    };
    if !TASK_SECTIONS
        .iter()
        .any(|s| key == *s || key.starts_with(&format!("{s}.")))
    {
        return e;
    }
    let mut message = e.message.clone();
    for s in TASK_SECTIONS {
        message = message.replace(&format!("`{s}"), &format!("`task.{s}"));
        message = message.replace(&format!("[{s}"), &format!("[task.{s}"));
    }
    KeyError::at(format!("task.{key}"), message)
}

fn z_range(z: &Value) -> Option<(f64, f64)> {
    let number = |v: &Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    match z {
        Value::Array(a) if a.len() == 2 => Some((number(&a[0])?, number(&a[1])?)),
        other => number(other).map(|z| (z, z)),
    }
}

fn workspace(section: &WorkspaceSection) -> Result<Workspace, KeyError> {
    let fail = |key: &str, message: String| KeyError::at(format!("workspace.{key}"), message);
    let shape = match section.shape.as_deref() {
        None | Some("cube") => Shape::Cube,
        Some("cylinder") => Shape::Cylinder,
        Some(other) => {
            return Err(fail(
                "shape",
                format!(
                    "`workspace.shape` = \"{other}\": use \"cube\" or \"cylinder\" (centred on the z axis, as high as it is wide)"
                ),
            ));
        }
    };
    let Some((low, high)) =
        z_range(&section.z_mm).filter(|(l, h)| l.is_finite() && h.is_finite() && l <= h)
    else {
        return Err(fail(
            "z_mm",
            format!(
                "`workspace.z_mm` = {}: give the centre's height in mm, or `[low, high]` for the search to choose it",
                section.z_mm
            ),
        ));
    };
    let max_mm = section.max_mm.unwrap_or(1000.0);
    if !(max_mm > 0.0 && max_mm.is_finite()) {
        return Err(fail(
            "max_mm",
            format!("`workspace.max_mm` = {max_mm}: must be a positive length in mm"),
        ));
    }
    let points = section.points.unwrap_or(5);
    if !(2..=50).contains(&points) {
        return Err(fail(
            "points",
            format!(
                "`workspace.points` = {points}: give 2 to 50 grid points along each edge of the cube"
            ),
        ));
    }
    let tolerance_mm = section.tolerance_mm.unwrap_or(1.0);
    if !(tolerance_mm > 0.0 && tolerance_mm < max_mm) {
        return Err(fail(
            "tolerance_mm",
            format!(
                "`workspace.tolerance_mm` = {tolerance_mm}: must be positive and below `max_mm`"
            ),
        ));
    }
    Ok(Workspace {
        shape,
        z_mm: (low == high).then_some(low),
        max_mm,
        points: points as usize,
        tolerance_mm,
    })
}

/// `[constraints]` as bounds: `reachable` (an `at_least = 1` on `reachable_share`),
/// `in_band` (on `in_band_share`, ...), then `bounds` in the file's order.
fn bounds(
    constraints: &sections::ConstraintsSection,
    task: &Study,
    has_workspace: bool,
) -> Result<Vec<Bound>, KeyError> {
    let mut out = Vec::new();
    let all = |quantity| Bound {
        quantity,
        at_most: None,
        at_least: Some(1.0),
    };
    if constraints.reachable.unwrap_or(true) {
        out.push(all(Quantity::ReachableShare));
    }
    for band in criteria::band_kinds(&constraints.in_band.clone().unwrap_or_default())? {
        out.push(all(Quantity::InBandShare(band)));
    }
    for (k, b) in constraints.bounds.iter().enumerate() {
        let key = format!("constraints.bounds[{}]", k + 1);
        let quantity = criteria::quantity(&b.of, &format!("{key}.of"), task, has_workspace)?;
        if b.at_most.is_none() == b.at_least.is_none() {
            return Err(KeyError::at(
                key.clone(),
                format!(
                    "`{key}` (of \"{}\") needs one of `at_most` and `at_least`",
                    b.of
                ),
            ));
        }
        if let Some(v) = b.at_most.or(b.at_least)
            && !v.is_finite()
        {
            return Err(KeyError::at(
                key.clone(),
                format!("`{key}`: the bound {v} is not a finite number"),
            ));
        }
        out.push(Bound {
            quantity,
            at_most: b.at_most,
            at_least: b.at_least,
        });
    }
    Ok(out)
}

fn objectives(
    sections: &[sections::ObjectiveSection],
    task: &Study,
    workspace: bool,
) -> Result<Vec<Objective>, KeyError> {
    if sections.is_empty() {
        return Err(KeyError::at(
            "objective",
            "a design study needs at least one `[[objective]]` with `maximise = \"...\"` or `minimise = \"...\"` (e.g. `maximise = \"gci\"`)",
        ));
    }
    sections
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let key = format!("objective[{}]", k + 1);
            let (text, maximise, verb) = match (&o.maximise, &o.minimise) {
                (Some(t), None) => (t, true, "maximise"),
                (None, Some(t)) => (t, false, "minimise"),
                _ => {
                    return Err(KeyError::at(
                        key.clone(),
                        format!("`{key}` needs exactly one of `maximise` and `minimise`"),
                    ));
                }
            };
            let quantity = criteria::quantity(text, &format!("{key}.{verb}"), task, workspace)?;
            Ok(Objective { quantity, maximise })
        })
        .collect()
}

fn search(
    section: &sections::SearchSection,
    objectives: usize,
    variables: usize,
) -> Result<SearchSettings, KeyError> {
    let method = match section.method.as_deref() {
        None if objectives == 1 => SearchMethod::Evolution,
        None => SearchMethod::Nsga2,
        Some("evolution") if objectives > 1 => {
            return Err(KeyError::at(
                "search.method",
                format!(
                    "`search.method` = \"evolution\" optimises one objective, and the study has {objectives}: use \"nsga2\" (a Pareto front), or keep one `[[objective]]`"
                ),
            ));
        }
        Some("evolution") => SearchMethod::Evolution,
        Some("nsga2") => SearchMethod::Nsga2,
        Some(other) => {
            return Err(KeyError::at(
                "search.method",
                format!(
                    "`search.method` = \"{other}\": use \"evolution\" (differential evolution, one objective) or \"nsga2\" (one or several objectives)"
                ),
            ));
        }
    };
    let default_population = match method {
        SearchMethod::Evolution => (10 * variables).clamp(20, 100),
        SearchMethod::Nsga2 => 40,
    };
    let population = section.population.unwrap_or(default_population as i64);
    if !(4..=100_000).contains(&population) {
        return Err(KeyError::at(
            "search.population",
            format!("`search.population` = {population}: give 4 to 100000 candidates a generation"),
        ));
    }
    let evaluations = section.evaluations.unwrap_or(2000);
    if evaluations < population || evaluations > 100_000_000 {
        return Err(KeyError::at(
            "search.evaluations",
            format!(
                "`search.evaluations` = {evaluations}: give at least one generation ({population} candidates) and at most 100000000"
            ),
        ));
    }
    let seed = section.seed.unwrap_or(1);
    if seed < 0 {
        return Err(KeyError::at(
            "search.seed",
            format!("`search.seed` = {seed}: give a whole number from 0"),
        ));
    }
    Ok(SearchSettings {
        method,
        population: population as usize,
        evaluations: evaluations as usize,
        seed: seed as u64,
    })
}
