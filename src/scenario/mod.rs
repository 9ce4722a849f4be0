//! Scenario files (docs/scenarios.md): schema, validation, building a scene.
//!
//! [`load`] reads a TOML file (`version = 1`), applies `--set` overrides and
//! checks every key: unknown keys, types, ranges and consistency are all
//! reported before any work starts, as one message naming the file, line,
//! column (or the `--set` argument), the key path and the allowed range.
//! The README documents every key.

pub mod dem_section;
pub mod document;
pub mod initial;
pub mod initial_section;
pub mod material_section;
pub mod output_section;
pub mod rule_section;
pub mod run_section;
pub mod scene_section;
pub mod slurm;
pub mod species_section;
pub mod study;

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::material::ResolvedModel;
use crate::rule::resolved::RuleSpec;
use crate::{Error, Result};
use document::Document;

/// How the initial state is made.
#[derive(Clone, Debug)]
pub enum InitialState {
    /// FCC lattice sites chosen at random, Maxwellian velocities with zero
    /// momentum and exactly this temperature (J).
    Generated { temperature: f64 },
    /// Read from a state CSV (already validated).
    File {
        path: PathBuf,
        positions: Vec<DVec3>,
        velocities: Vec<DVec3>,
    },
}

/// When the run stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunLength {
    /// C = 2 × collisions / N reaches this value.
    CollisionsPerParticle(f64),
    /// Simulated time, s.
    Time(f64),
}

impl RunLength {
    /// The collisions that give C collisions per particle among N:
    /// round(C·N/2), each collision counting for both partners.
    pub fn collisions(c: f64, particles: usize) -> u64 {
        (c * particles as f64 / 2.0).round() as u64
    }
}

/// How a scene is simulated (`scene.kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// hard spheres in a periodic box, event by event.
    EventDriven,
    /// homogeneous Monte Carlo (velocities only, molecular chaos).
    Dsmc,
    /// soft-sphere DEM of the same gas through LAMMPS (src/dem/).
    Dem,
}

impl Method {
    /// The name used in scenario files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Method::EventDriven => "event-driven",
            Method::Dsmc => "dsmc",
            Method::Dem => "dem",
        }
    }
}

/// A validated scenario: every number checked, SI units.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// `scene.kind`.
    pub method: Method,
    /// the scenario file as named by the user.
    pub file: String,
    /// the scenario text (with overrides listed in `overrides`).
    pub text: String,
    pub overrides: Vec<String>,
    pub particles: usize,
    /// cube edge L, m.
    pub box_edge: f64,
    pub packing_fraction: f64,
    pub seed: u64,
    /// m.
    pub radius: f64,
    /// kg/m³.
    pub density: f64,
    pub initial: InitialState,
    /// how generated positions are placed (`initial.placement`).
    pub placement: Placement,
    /// `[material]` resolved with `[species]` (None without the section).
    pub material: Option<ResolvedModel>,
    /// `[rule]`, validated; [`crate::run::resolve_rule`] makes it run-ready.
    pub rule: RuleSpec,
    pub length: RunLength,
    /// statistics samples including t = 0 and the end.
    pub samples: usize,
    pub output_dir: PathBuf,
    pub final_state: Option<PathBuf>,
    /// the MCAP trajectory log, if `output.mcap` is given.
    pub mcap: Option<McapOutput>,
    /// the scenario as run: the file's text, or (after `--set`) the TOML of
    /// the file with every override applied.
    pub text_as_run: String,
    /// `[dem]`: how LAMMPS runs a DEM scene (read, and ignored, by the
    /// other methods, so that a study file can carry it).
    pub dem: dem_section::DemSettings,
}

/// The `[output]` keys of the MCAP log (README, "MCAP trajectory logs").
#[derive(Clone, Debug, PartialEq)]
pub struct McapOutput {
    /// `output.dir` / `output.mcap`.
    pub path: PathBuf,
    /// `/spheres` frames over the run, start and end included (default 100).
    pub frames: usize,
    /// topics recorded (default: all).
    pub topics: crate::observe::mcap_log::TopicSet,
    /// collisions kept on `/collisions` (default 0).
    pub collisions_sampled: usize,
}

/// Default `output.frames`.
pub const DEFAULT_FRAMES: i64 = 100;
/// Largest `output.frames`.
pub const MAX_FRAMES: i64 = 1_000_000;
/// Largest `output.collisions_sampled` (the records are held in memory).
pub const MAX_COLLISIONS_SAMPLED: i64 = 10_000_000;

impl Scenario {
    /// σ = 2R, m.
    pub fn diameter(&self) -> f64 {
        2.0 * self.radius
    }

    /// m = ρ (4/3) π R³, kg.
    pub fn mass(&self) -> f64 {
        self.density * 4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3)
    }

    /// n = N / L³, 1/m³.
    pub fn number_density(&self) -> f64 {
        self.particles as f64 / self.box_edge.powi(3)
    }

    /// TC-model time (s) of the constant and central rules; 0 otherwise.
    pub fn tc(&self) -> f64 {
        match self.rule {
            RuleSpec::Constant { tc, .. } | RuleSpec::Central { tc } => tc,
            _ => 0.0,
        }
    }

    /// ε of a constant rule given as a number; 1 otherwise (for estimates
    /// only, e.g. the planned duration of a log).
    pub fn nominal_restitution(&self) -> f64 {
        match self.rule {
            RuleSpec::Constant {
                restitution,
                from_central: false,
                ..
            } => restitution,
            _ => 1.0,
        }
    }

    /// The number of collisions a run of `run.collisions_per_particle = C`
    /// stops at: round(C·N/2) (C counts both partners). None for a run
    /// given in time.
    pub fn target_collisions(&self) -> Option<u64> {
        match self.length {
            RunLength::CollisionsPerParticle(c) => Some(RunLength::collisions(c, self.particles)),
            RunLength::Time(_) => None,
        }
    }

    /// The simulated time a run of `run.time` stops at, s; None for a run
    /// given in collisions.
    pub fn run_time(&self) -> Option<f64> {
        match self.length {
            RunLength::Time(t) => Some(t),
            RunLength::CollisionsPerParticle(_) => None,
        }
    }

    /// Initial temperature T0 (J): as given, or measured from the state file.
    pub fn initial_temperature(&self) -> f64 {
        match &self.initial {
            InitialState::Generated { temperature } => *temperature,
            InitialState::File { velocities, .. } => {
                crate::observe::measure(velocities, self.mass()).temperature
            }
        }
    }
}

/// Prefix an input error's message (internal errors unchanged).
pub(crate) fn prefix_input(error: Error, prefix: &str) -> Error {
    match error {
        Error::Input(message) => Error::input(format!("{prefix}: {message}")),
        other => other,
    }
}

/// Largest number of particles a scene may have.
pub const MAX_PARTICLES: i64 = 100_000_000;

const TOP_KEYS: &[&str] = &[
    "version", "scene", "material", "species", "initial", "rule", "run", "output", "dem",
];
/// Sections that belong to another subcommand: `[study]` and `[slurm]`
/// are read by `edgas study`, which removes them before each run.
const STUDY_ONLY_SECTIONS: &[&str] = &["study", "slurm"];
const SECTION_KEYS: &[(&str, &[&str])] = &[
    (
        "scene",
        &["kind", "particles", "packing_fraction", "box", "seed"],
    ),
    ("species", &["radius", "density"]),
    ("initial", &["temperature", "state", "placement"]),
    ("rule", rule_section::RULE_KEYS),
    ("run", &["collisions_per_particle", "time", "samples"]),
    ("dem", dem_section::DEM_KEYS),
    (
        "output",
        &[
            "dir",
            "final_state",
            "mcap",
            "frames",
            "topics",
            "collisions_sampled",
        ],
    ),
];

/// Read, override and validate a scenario file.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("{file}: cannot read the scenario file: {e}")))?;
    let mut doc = Document::parse(&file, text.clone())?;
    for argument in overrides {
        doc.apply_override(argument)?;
    }
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut scenario = validate(&doc, &base)?;
    scenario.text_as_run = if overrides.is_empty() {
        text.clone()
    } else {
        toml::to_string(doc.root())
            .map_err(|e| Error::internal(format!("{file}: writing the scenario as run: {e}")))?
    };
    scenario.text = text;
    scenario.overrides = overrides.to_vec();
    Ok(scenario)
}

/// How generated initial positions are placed (`[initial] placement`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// random sites of an FCC lattice (the default of `edgas run`): any
    /// packing fraction below the lattice's, but the first collisions are
    /// biased to fast pairs while the lattice melts (neighbours at equal
    /// distance are reached first by the fastest).
    Lattice,
    /// random sequential addition without overlap: the pair distances of
    /// an (Enskog-)equilibrium gas, so the first collisions are already
    /// |g|-weighted; up to [`initial::RANDOM_PLACEMENT_MAX`]. The default
    /// of `edgas study`.
    Random,
}

/// Reject unknown keys and sections of another subcommand.
fn check_keys(doc: &Document) -> Result<()> {
    for (key, value) in doc.root() {
        if STUDY_ONLY_SECTIONS.contains(&key.as_str()) {
            let message = if key == "slurm" {
                "this section is read by `edgas study FILE --slurm`, not by `edgas run` \
                 (one scene is one process: submit it with your own sbatch script); \
                 remove the section to run the scene once"
            } else {
                "this section is read by `edgas study FILE`, not by `edgas run`; \
                 use `edgas study`, or remove the section to run the scene once"
            };
            return Err(doc.error(&[key], message));
        }
        if !TOP_KEYS.contains(&key.as_str()) {
            return Err(doc.error(
                &[key],
                format!("unknown key; allowed: {}", TOP_KEYS.join(", ")),
            ));
        }
        if key == "version" {
            continue;
        }
        if key == "material" {
            continue; // checked with its friction message by rule_section::material
        }
        let Some(table) = value.as_table() else {
            return Err(doc.error(&[key], "expected a section (table)"));
        };
        let allowed = SECTION_KEYS
            .iter()
            .find(|(s, _)| s == key)
            .map(|(_, k)| *k)
            .unwrap_or(&[]);
        for inner in table.keys() {
            if !allowed.contains(&inner.as_str()) {
                return Err(doc.error(
                    &[key, inner],
                    format!("unknown key; allowed: {}", allowed.join(", ")),
                ));
            }
        }
    }
    for section in ["scene", "species", "initial", "rule", "run", "output"] {
        if doc.get(&[section]).is_none() {
            return Err(Error::input(format!(
                "{}: missing section [{section}]",
                doc.file
            )));
        }
    }
    Ok(())
}

pub(crate) fn required<T>(
    doc: &Document,
    path: &[&str],
    value: Option<T>,
    what: &str,
) -> Result<T> {
    value.ok_or_else(|| doc.error(path, format!("missing key ({what})")))
}

/// Every section read by its own reader, then the checks across sections.
fn validate(doc: &Document, base: &Path) -> Result<Scenario> {
    let version = doc.integer(&["version"], 1, 1)?;
    required(doc, &["version"], version, "version = 1")?;
    check_keys(doc)?;

    let method = scene_section::method(doc)?;
    let seed = scene_section::seed(doc)?;
    let (radius, density) = species_section::species(doc)?;
    let material = rule_section::material(doc, radius, density)?;
    // With [material] the density may come from its preset.
    let density = match &material {
        Some(model) => model.pair.density1,
        None => required(
            doc,
            &["species", "density"],
            density,
            "material density, kg/m³, > 0",
        )?,
    };
    let diameter = 2.0 * radius;
    let rule = rule_section::rule(doc, base, material.is_some())?;
    if matches!(rule, RuleSpec::NormalOnly { .. }) && method == Method::EventDriven {
        return Err(doc.error(&["rule", "kind"], rule_section::NORMAL_ONLY_IN_ENGINE));
    }
    let (initial, particles) = initial_section::initial_state(doc, base)?;
    let scene_box = scene_section::scene_box(doc, particles, diameter)?;
    let placement =
        initial_section::placement(doc, method, &initial, particles, diameter, &scene_box)?;
    let tc = match rule {
        RuleSpec::Constant { tc, .. } | RuleSpec::Central { tc } => tc,
        _ => 0.0,
    };
    if method == Method::Dsmc && tc > 0.0 {
        return Err(doc.error(
            &["rule", "tc"],
            "the TC model is for the event-driven engine (inelastic collapse); DSMC has no collapse: allowed 0 here",
        ));
    }
    let length = run_section::length(doc, particles, &initial)?;
    let samples = run_section::samples(doc)?;
    let outputs = output_section::output(doc, method)?;
    let dem = dem_section::dem(doc)?;

    let scenario = Scenario {
        method,
        file: doc.file.clone(),
        text: String::new(),
        overrides: Vec::new(),
        particles,
        box_edge: scene_box.edge,
        packing_fraction: scene_box.packing_fraction,
        seed,
        radius,
        density,
        initial,
        placement,
        material,
        rule,
        length,
        samples,
        output_dir: outputs.dir,
        final_state: outputs.final_state,
        mcap: outputs.mcap,
        text_as_run: String::new(),
        dem,
    };
    if method == Method::Dem
        && let Some((path, why)) = dem_section::unsupported(&scenario)
    {
        let place = if path == ["material"] && doc.get(&["material"]).is_none() {
            &["scene", "kind"][..]
        } else {
            path
        };
        return Err(doc.error(place, format!("scene.kind = \"dem\": {why}")));
    }
    Ok(scenario)
}
