//! The `[study]` section (docs/studies.md): which rules, methods, grid
//! points and replicas a study runs, read and validated before anything
//! runs. This module makes one validated [`Scenario`] per configuration
//! (grid point × rule × method); running them is `crate::study`'s job.
//!
//! - `rules = [{kind = ...}, ...]`: each entry has the keys of `[rule]`
//!   and replaces it.
//! - `methods = ["event-driven", "dsmc"]` (default both) replaces
//!   `scene.kind`.
//! - `replicas` (default 8): replica r runs with seed `scene.seed + r`.
//! - `grid = {"key.path" = [v, ...], ...}`: the Cartesian product of the
//!   values (the first key varies slowest); a key may name a whole
//!   section (`material = [{...}, {...}]`), whose tables replace it.
//! - `fit = {skip_contact_times = 2.0}`: the estimator's window.
//!
//! Every configuration is validated as a scenario file would be, and its
//! messages name the user's file, the line and column of the entry the bad
//! value came from and its key path (`study.grid."initial.temperature"[1]`).

use std::path::{Path, PathBuf};

use toml::Value;

use super::document::Document;
use super::{Method, Scenario, validate};
use crate::{Error, Result};

/// Keys of `[study]`.
pub const STUDY_KEYS: &[&str] = &["rules", "methods", "replicas", "grid", "fit"];
/// Keys of `study.fit`.
pub const FIT_KEYS: &[&str] = &["skip_contact_times"];
/// Default `study.replicas`.
pub const DEFAULT_REPLICAS: i64 = 8;
/// Largest `study.replicas`.
pub const MAX_REPLICAS: i64 = 100_000;
/// Default `study.fit.skip_contact_times`.
pub const DEFAULT_SKIP_CONTACT_TIMES: f64 = 2.0;
/// The methods a study runs when `methods` is not given, in this order.
const METHODS: &[&str] = &["event-driven", "dsmc"];
/// Every method a study may list: the defaults and `"dem"` (LAMMPS; run
/// once per grid point, under the first rule's entry, since the material
/// and not the rule is its collision).
const ALLOWED_METHODS: &[&str] = &["event-driven", "dsmc", "dem"];
/// Sections a grid key may name or lie in (`scene.kind`, `scene.seed`,
/// `rule.*` and `output.*` are set by the study itself).
const GRID_SECTIONS: &[&str] = &["scene", "species", "material", "initial", "run"];

/// One axis of the grid: a scenario key path and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct GridAxis {
    /// dotted key path, e.g. `initial.temperature`, or a section, `material`.
    pub key: String,
    pub values: Vec<Value>,
}

/// One grid point: the value of each axis (in `grid` order), by index.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPoint {
    /// index of the value on each axis.
    pub indices: Vec<usize>,
    /// (key path, value) per axis.
    pub values: Vec<(String, Value)>,
}

/// One configuration: a grid point, a rule and a method, validated.
#[derive(Clone, Debug)]
pub struct Configuration {
    /// position in [`StudyPlan::configurations`].
    pub index: usize,
    /// index into [`StudyPlan::points`].
    pub point: usize,
    /// index of the rule in `study.rules`.
    pub rule_index: usize,
    /// `kind` of that rule entry.
    pub rule_kind: String,
    pub method: Method,
    /// the configuration's scenario, seed `scene.seed` (replica 0).
    pub scenario: Scenario,
    /// whether `run.samples` was given (else the study chooses it).
    pub samples_given: bool,
    /// where the keys that fix the fit window come from, as messages
    /// write them (`file:line:column: run.samples`): [`PLACE_SAMPLES`],
    /// [`PLACE_LENGTH`], [`PLACE_FIT`].
    pub places: [String; 3],
}

/// Index into [`Configuration::places`]: `run.samples`.
pub const PLACE_SAMPLES: usize = 0;
/// Index into [`Configuration::places`]: the run length key.
pub const PLACE_LENGTH: usize = 1;
/// Index into [`Configuration::places`]: `study.fit.skip_contact_times`.
pub const PLACE_FIT: usize = 2;

impl Configuration {
    /// The folder name of this configuration's runs, e.g.
    /// `p0-r1-geometric-event-driven`.
    pub fn folder(&self) -> String {
        format!(
            "p{}-r{}-{}-{}",
            self.point,
            self.rule_index,
            self.rule_kind,
            self.method.name()
        )
    }
}

/// A study file, read and validated.
#[derive(Clone, Debug)]
pub struct StudyPlan {
    /// the study file as named by the user.
    pub file: String,
    /// `output.dir`: the study's folder.
    pub dir: PathBuf,
    pub replicas: usize,
    /// the fit window starts this many central contact times after t = 0.
    pub skip_contact_times: f64,
    pub grid: Vec<GridAxis>,
    /// the Cartesian product of the grid (one point without a grid).
    pub points: Vec<GridPoint>,
    /// point-major, then rule, then method.
    pub configurations: Vec<Configuration>,
    /// the base seed `scene.seed`.
    pub seed: u64,
    /// the study file's text and the `--set` arguments given.
    pub text: String,
    pub overrides: Vec<String>,
    /// the `[slurm]` section (defaults without one), `--set slurm.*` applied.
    pub slurm: super::slurm::SlurmSection,
    /// the study file with every `--set` applied, as TOML (the frozen copy
    /// `--slurm` writes; read back, it gives the same runs and hashes).
    pub resolved_text: String,
}

/// Whether a `--set key.path=value` argument sets a key of `[study]`.
fn sets_study(argument: &str) -> bool {
    sets_section(argument, "study")
}

/// Whether a `--set key.path=value` argument sets a key of `section`.
fn sets_section(argument: &str, section: &str) -> bool {
    argument
        .split_once('=')
        .is_some_and(|(key, _)| key.split('.').next().map(str::trim) == Some(section))
}

/// The dotted key of a `--set` argument, trimmed.
fn override_key(argument: &str) -> Option<String> {
    argument
        .split_once('=')
        .map(|(key, _)| key.split('.').map(str::trim).collect::<Vec<_>>().join("."))
}

/// How a grid entry is written in messages: `study.grid."initial.temperature"`.
fn grid_shown(key: &str) -> String {
    format!("study.grid.\"{key}\"")
}

/// Read `path`, apply `overrides`, and build every configuration's
/// scenario. Bad `[study]` input, or a configuration that is not a valid
/// scenario, is [`Error::Input`] naming the configuration.
pub fn plan(path: &Path, overrides: &[String]) -> Result<StudyPlan> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("{file}: cannot read the study file: {e}")))?;
    let mut doc = Document::parse(&file, text.clone())?;
    let (study_sets, run_sets): (Vec<String>, Vec<String>) = overrides
        .iter()
        .filter(|o| !sets_section(o, "slurm"))
        .cloned()
        .partition(|o| sets_study(o));
    for argument in overrides {
        doc.apply_override(argument)?;
    }
    let slurm = super::slurm::section(&doc)?;
    let resolved_text = toml::to_string(doc.root())
        .map_err(|e| Error::internal(format!("{file}: writing the resolved study: {e}")))?;
    // A frozen copy resolves relative paths from its original's folder.
    let base = match &slurm.source {
        Some(source) => source.parent().map(Path::to_path_buf).unwrap_or_default(),
        None => path.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    if doc.get(&["compare"]).is_some() {
        return Err(doc.error(
            &["compare"],
            "the [compare] section is now [study] (same rules and methods keys, plus replicas, grid and fit): rename it",
        ));
    }
    let Some(study) = doc.get(&["study"]) else {
        return Err(Error::input(format!(
            "{file}: missing section [study] (rules = [{{kind = ...}}, ...], methods = [\"event-driven\", \"dsmc\"], replicas, grid, fit)"
        )));
    };
    let Some(study) = study.as_table().cloned() else {
        return Err(doc.error(&["study"], "expected a section (table)"));
    };
    for key in study.keys() {
        if !STUDY_KEYS.contains(&key.as_str()) {
            return Err(doc.error(
                &["study", key],
                format!("unknown key; allowed: {}", STUDY_KEYS.join(", ")),
            ));
        }
    }
    let rules = rules(&doc, &study)?;
    let methods = methods(&doc, &study)?;
    let replicas = doc
        .integer(&["study", "replicas"], 1, MAX_REPLICAS)?
        .unwrap_or(DEFAULT_REPLICAS) as usize;
    let skip_contact_times = fit(&doc, &study)?;
    let grid = grid(&doc, &study)?;
    for argument in &run_sets {
        if let Some(key) = override_key(argument)
            && let Some(axis) = grid
                .iter()
                .find(|a| key == a.key || key.starts_with(&format!("{}.", a.key)))
        {
            return Err(Error::input(format!(
                "--set {argument}: {} is varied by {}; set the grid instead (--set 'study.grid={{...}}')",
                key,
                grid_shown(&axis.key)
            )));
        }
    }
    let dir = match doc.get(&["output", "dir"]) {
        Some(Value::String(d)) if !d.trim().is_empty() => PathBuf::from(d),
        Some(_) => {
            return Err(doc.error(&["output", "dir"], "expected a non-empty folder name"));
        }
        None => return Err(doc.error(&["output"], "missing key dir (the study's folder)")),
    };
    let seed = doc.integer(&["scene", "seed"], 0, i64::MAX)?.unwrap_or(1) as u64;
    let points = product(&grid);
    let mut configurations = Vec::new();
    for (p, point) in points.iter().enumerate() {
        for (r, (kind, rule)) in rules.iter().enumerate() {
            for (m, method) in methods.iter().enumerate() {
                // DEM ignores the rule: one DEM configuration per point.
                if method == "dem" && r > 0 {
                    continue;
                }
                let listed = study.contains_key("methods").then_some(m);
                let placed = Placed {
                    rule: (r, rule),
                    method: (method, listed),
                    point,
                    output_dir: &dir.join("runs").display().to_string(),
                };
                let (scenario, samples_given, places) =
                    load_configuration(path, &base, &text, &placed, (&study_sets, &run_sets))
                        .map_err(|e| {
                            Error::input(format!(
                                "{}: {e}",
                                configuration_label(&grid, p, point, r, kind, method)
                            ))
                        })?;
                let method = scenario.method;
                configurations.push(Configuration {
                    index: configurations.len(),
                    point: p,
                    rule_index: r,
                    // DEM's collision is the material's force law.
                    rule_kind: if method == Method::Dem {
                        "material".to_string()
                    } else {
                        kind.clone()
                    },
                    method,
                    scenario,
                    samples_given,
                    places,
                });
            }
        }
    }
    Ok(StudyPlan {
        file,
        dir,
        replicas,
        skip_contact_times,
        grid,
        points,
        configurations,
        seed,
        text,
        overrides: overrides.to_vec(),
        slurm,
        resolved_text,
    })
}

/// A configuration as messages name it: `study rules[1] (kind
/// "geometric"), method "dsmc"`, with `point 2 (initial.temperature =
/// 60)` after `study` when there is a grid.
pub fn configuration_label(
    grid: &[GridAxis],
    p: usize,
    point: &GridPoint,
    rule_index: usize,
    kind: &str,
    method: &str,
) -> String {
    let at = if grid.is_empty() {
        String::new()
    } else {
        format!(" point {p} ({}),", describe_point(point))
    };
    format!("study{at} rules[{rule_index}] (kind \"{kind}\"), method \"{method}\"")
}

/// A grid point in one line for messages and tables: `initial.temperature
/// = 60, scene.packing_fraction = 0.01` (a section's table by its model or
/// preset when it has one); "no grid" for the single point of a study
/// without one.
pub fn describe_point(point: &GridPoint) -> String {
    if point.values.is_empty() {
        return "no grid".into();
    }
    point
        .values
        .iter()
        .map(|(key, value)| format!("{key} = {}", short_value(value)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A value in a few characters: numbers and strings as written, a table
/// by its `name`, `preset` or `model` key (else its TOML).
pub fn short_value(value: &Value) -> String {
    match value {
        Value::Table(t) => ["name", "preset", "model"]
            .iter()
            .find_map(|k| t.get(*k).and_then(Value::as_str).map(str::to_string))
            .unwrap_or_else(|| value.to_string()),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn rules(doc: &Document, study: &toml::Table) -> Result<Vec<(String, Value)>> {
    let entries = match study.get("rules") {
        Some(Value::Array(a)) if !a.is_empty() => a.clone(),
        Some(_) => {
            return Err(doc.error(
                &["study", "rules"],
                "expected a non-empty array of tables with the keys of [rule]",
            ));
        }
        None => {
            return Err(doc.error(
                &["study", "rules"],
                "missing key (an array of [rule] tables)",
            ));
        }
    };
    let mut out = Vec::new();
    for (r, rule) in entries.into_iter().enumerate() {
        let at = r.to_string();
        let Some(table) = rule.as_table() else {
            return Err(doc.error(
                &["study", "rules", &at],
                "expected a table like {kind = \"constant\", restitution = 0.9}",
            ));
        };
        let kind = match table.get("kind") {
            Some(Value::String(k)) => k.clone(),
            Some(_) => {
                return Err(doc.error(
                    &["study", "rules", &at, "kind"],
                    format!("expected a string: {}", super::rule_section::RULE_KINDS),
                ));
            }
            None => {
                return Err(doc.error(
                    &["study", "rules", &at],
                    format!("missing key kind ({})", super::rule_section::RULE_KINDS),
                ));
            }
        };
        out.push((kind, rule));
    }
    Ok(out)
}

fn methods(doc: &Document, study: &toml::Table) -> Result<Vec<String>> {
    match study.get("methods") {
        None => Ok(METHODS.iter().map(|m| m.to_string()).collect()),
        Some(Value::Array(a)) if !a.is_empty() => {
            let mut out: Vec<String> = Vec::new();
            for (i, m) in a.iter().enumerate() {
                match m.as_str() {
                    Some(name) if ALLOWED_METHODS.contains(&name) => {
                        if out.iter().any(|o| o == name) {
                            return Err(doc.error(
                                &["study", "methods", &i.to_string()],
                                format!("\"{name}\" is listed twice"),
                            ));
                        }
                        out.push(name.to_string())
                    }
                    _ => {
                        return Err(doc.error(
                            &["study", "methods", &i.to_string()],
                            format!(
                                "{m} is not a method; allowed \"event-driven\", \"dsmc\", \"dem\""
                            ),
                        ));
                    }
                }
            }
            Ok(out)
        }
        Some(_) => Err(doc.error(
            &["study", "methods"],
            "expected a non-empty array of \"event-driven\" / \"dsmc\"",
        )),
    }
}

fn fit(doc: &Document, study: &toml::Table) -> Result<f64> {
    match study.get("fit") {
        None => Ok(DEFAULT_SKIP_CONTACT_TIMES),
        Some(Value::Table(t)) => {
            for key in t.keys() {
                if !FIT_KEYS.contains(&key.as_str()) {
                    return Err(doc.error(
                        &["study", "fit", key],
                        format!("unknown key; allowed: {}", FIT_KEYS.join(", ")),
                    ));
                }
            }
            Ok(doc
                .number(
                    &["study", "fit", "skip_contact_times"],
                    |x| (0.0..=1e6).contains(&x),
                    "[0, 1e6] central contact times",
                )?
                .unwrap_or(DEFAULT_SKIP_CONTACT_TIMES))
        }
        Some(_) => Err(doc.error(
            &["study", "fit"],
            "expected a table like {skip_contact_times = 2.0}",
        )),
    }
}

/// Whether `key` (dotted) is a scenario key or section a grid may vary.
fn grid_key_allowed(key: &str) -> std::result::Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let allowed_keys = || {
        let mut all: Vec<String> = vec!["material".to_string()];
        for section in GRID_SECTIONS {
            for k in section_keys(section) {
                all.push(format!("{section}.{k}"));
            }
        }
        all.retain(|k| k != "scene.kind" && k != "scene.seed");
        all.join(", ")
    };
    match parts.as_slice() {
        ["scene", "kind"] => Err("the methods are set by study.methods".into()),
        ["scene", "seed"] => {
            Err("seeds are set by study.replicas (replica r runs with scene.seed + r)".into())
        }
        ["rule", ..] => Err("the rules are set by study.rules".into()),
        ["output", ..] => Err("a study writes every run into output.dir".into()),
        [section] if GRID_SECTIONS.contains(section) && *section == "material" => Ok(()),
        [section, inner]
            if GRID_SECTIONS.contains(section) && section_keys(section).contains(inner) =>
        {
            Ok(())
        }
        _ => Err(format!("unknown scenario key; allowed: {}", allowed_keys())),
    }
}

fn section_keys(section: &str) -> &'static [&'static str] {
    if section == "material" {
        return super::rule_section::MATERIAL_KEYS;
    }
    super::SECTION_KEYS
        .iter()
        .find(|(s, _)| *s == section)
        .map(|(_, k)| *k)
        .unwrap_or(&[])
}

fn grid(doc: &Document, study: &toml::Table) -> Result<Vec<GridAxis>> {
    let Some(grid) = study.get("grid") else {
        return Ok(Vec::new());
    };
    let Some(grid) = grid.as_table() else {
        return Err(doc.error(
            &["study", "grid"],
            "expected a table of key paths to arrays, e.g. {\"initial.temperature\" = [15.0, 60.0]}",
        ));
    };
    let mut axes = Vec::new();
    for (key, values) in grid {
        grid_key_allowed(key).map_err(|why| doc.error(&["study", "grid", key], why))?;
        let values = match values {
            Value::Array(a) if !a.is_empty() => a.clone(),
            Value::Array(_) => {
                return Err(doc.error(
                    &["study", "grid", key],
                    "empty array: expected at least one value",
                ));
            }
            _ => {
                return Err(doc.error(
                    &["study", "grid", key],
                    "expected an array of values, e.g. [15.0, 60.0]",
                ));
            }
        };
        if key == "material" {
            for (i, v) in values.iter().enumerate() {
                if !v.is_table() {
                    return Err(doc.error(
                        &["study", "grid", key, &i.to_string()],
                        "expected a [material] table like {model = \"linear-dashpot\", stiffness = 1.5e5, damping = 1000.0}",
                    ));
                }
            }
        }
        axes.push(GridAxis {
            key: key.clone(),
            values,
        });
    }
    // Keys on two axes would fight: `material` and `material.damping`.
    for a in &axes {
        for b in &axes {
            if a.key != b.key && b.key.starts_with(&format!("{}.", a.key)) {
                return Err(doc.error(
                    &["study", "grid", &b.key],
                    format!(
                        "lies inside {}, which the grid varies too",
                        grid_shown(&a.key)
                    ),
                ));
            }
        }
    }
    Ok(axes)
}

/// The Cartesian product of the axes, the first axis varying slowest; one
/// empty point for no axes.
fn product(axes: &[GridAxis]) -> Vec<GridPoint> {
    let mut points = vec![GridPoint {
        indices: Vec::new(),
        values: Vec::new(),
    }];
    for axis in axes {
        let mut next = Vec::with_capacity(points.len() * axis.values.len());
        for point in &points {
            for (i, value) in axis.values.iter().enumerate() {
                let mut p = point.clone();
                p.indices.push(i);
                p.values.push((axis.key.clone(), value.clone()));
                next.push(p);
            }
        }
        points = next;
    }
    points
}

/// What a configuration places into the study file's scenario.
struct Placed<'a> {
    /// index in `study.rules` and the entry.
    rule: (usize, &'a Value),
    /// the method and its index in `study.methods` (None: the default list).
    method: (&'a str, Option<usize>),
    point: &'a GridPoint,
    output_dir: &'a str,
}

/// The study file `path` (contents `text`) as one configuration's
/// scenario: `[study]` removed, `[rule]` = the rule entry, `scene.kind` =
/// the method, the grid point's values, `output.dir` = `output_dir`, then
/// the `--set` arguments that are not about `[study]` (`run_sets`; the
/// `study_sets` were applied to the entries already and are recorded for
/// messages). Returns the scenario, whether `run.samples` was given, and
/// the places of the window's keys ([`Configuration::places`]).
fn load_configuration(
    path: &Path,
    base: &Path,
    text: &str,
    placed: &Placed<'_>,
    (study_sets, run_sets): (&[String], &[String]),
) -> Result<(Scenario, bool, [String; 3])> {
    let file = path.display().to_string();
    let mut doc = Document::parse(&file, text.to_string())?;
    doc.remove("study");
    doc.remove("slurm");
    for argument in study_sets {
        doc.note_override(argument);
    }
    let (r, rule) = placed.rule;
    let at = r.to_string();
    doc.place(
        &["rule"],
        rule.clone(),
        &["study", "rules", &at],
        &format!("study.rules[{r}]"),
    );
    let (method, listed) = placed.method;
    let (origin, shown) = match listed {
        Some(i) => (
            vec!["study".to_string(), "methods".into(), i.to_string()],
            format!("study.methods[{i}]"),
        ),
        None => (
            vec!["study".to_string()],
            "study.methods (default)".to_string(),
        ),
    };
    let origin: Vec<&str> = origin.iter().map(String::as_str).collect();
    doc.place(&["scene", "kind"], method.into(), &origin, &shown);
    for ((key, value), index) in placed.point.values.iter().zip(&placed.point.indices) {
        let path: Vec<&str> = key.split('.').collect();
        let i = index.to_string();
        doc.place(
            &path,
            value.clone(),
            &["study", "grid", key, &i],
            &format!("{}[{i}]", grid_shown(key)),
        );
    }
    doc.place(
        &["output", "dir"],
        placed.output_dir.into(),
        &["output", "dir"],
        "output.dir",
    );
    // Equilibrium pair distances at the start by default (a lattice start
    // makes fast pairs collide first).
    let generated = doc.get(&["initial", "state"]).is_none();
    if generated && doc.get(&["initial", "placement"]).is_none() {
        doc.place(
            &["initial", "placement"],
            "random".into(),
            &["initial"],
            "initial.placement (a study's default \"random\")",
        );
    }
    for argument in run_sets {
        if override_key(argument).as_deref() == Some("output.dir") {
            continue; // the study's folder, read by `plan`
        }
        doc.apply_override(argument)?;
    }
    let samples_given = doc.get(&["run", "samples"]).is_some();
    let place = |path: &[&str]| format!("{}: {}", doc.locate(path), doc.shown(path));
    let length = if doc.get(&["run", "time"]).is_some() {
        ["run", "time"]
    } else {
        ["run", "collisions_per_particle"]
    };
    let places = [
        if samples_given {
            place(&["run", "samples"])
        } else {
            format!("{}: run.samples (the study's default)", doc.file)
        },
        place(&length),
        place(&["study", "fit", "skip_contact_times"]),
    ];
    let mut scenario = validate(&doc, base)?;
    if scenario.final_state.is_some() || scenario.mcap.is_some() {
        let key = if scenario.final_state.is_some() {
            "final_state"
        } else {
            "mcap"
        };
        return Err(doc.error(
            &["output", key],
            "a study writes each run's time series and summary only; run one scene with `edgas run` for a state file or a trajectory log",
        ));
    }
    scenario.text_as_run = toml::to_string(doc.root())
        .map_err(|e| Error::internal(format!("{file}: writing the scenario as run: {e}")))?;
    scenario.text = text.to_string();
    scenario.overrides = run_sets.to_vec();
    Ok((scenario, samples_given, places))
}
