//! Scenario files (docs/scenarios.md): schema, validation, building a scene.
//!
//! [`load`] reads a TOML file (`version = 1`), applies `--set` overrides and
//! checks every key: unknown keys, types, ranges and consistency are all
//! reported before any work starts, as one message naming the file, line,
//! column (or the `--set` argument), the key path and the allowed range.
//! The README documents every key.

pub mod document;
pub mod initial;
pub mod logging;
pub mod rule_section;
pub mod simulate;
pub mod simulate_dsmc;
pub mod slurm;
pub mod study;

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::rule::cache::TableCache;
use crate::rule::material_spec::ResolvedModel;
use crate::rule::resolved::{self, ResolvedRule, RuleContext, RuleSpec};
use crate::theory::gas;
use crate::{Error, Result};
use document::Document;

pub use simulate::{RunOutcome, simulate};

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
    /// `[rule]`, validated; [`resolve_rule`] makes it run-ready.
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
    pub dem: crate::dem::DemSettings,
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

/// Make the scenario's rule run-ready: load or build its table (the cache
/// of [`TableCache::from_env`]), tabulate ε(v_n). Bad input (a table that
/// does not match the material) is [`Error::Input`].
pub fn resolve_rule(scenario: &Scenario, progress: bool) -> Result<ResolvedRule> {
    let cache = match scenario.rule {
        RuleSpec::Geometric { .. } | RuleSpec::NormalOnly { .. } => TableCache::from_env()?,
        _ => TableCache::at(Path::new(".")),
    };
    resolve_rule_with_cache(scenario, &cache, progress)
}

/// [`resolve_rule`] with an explicit table cache.
pub fn resolve_rule_with_cache(
    scenario: &Scenario,
    cache: &TableCache,
    progress: bool,
) -> Result<ResolvedRule> {
    let ctx = RuleContext {
        model: scenario.material.as_ref(),
        temperature: scenario.initial_temperature(),
        mass: scenario.mass(),
        cache,
        progress,
    };
    resolved::resolve(&scenario.rule, &ctx)
        .map_err(|e| prefix_input(e, &format!("{}: rule", scenario.file)))
}

/// Prefix an input error's message (internal errors unchanged).
fn prefix_input(error: Error, prefix: &str) -> Error {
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
    ("dem", crate::dem::DEM_KEYS),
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

fn required<T>(doc: &Document, path: &[&str], value: Option<T>, what: &str) -> Result<T> {
    value.ok_or_else(|| doc.error(path, format!("missing key ({what})")))
}

fn validate(doc: &Document, base: &Path) -> Result<Scenario> {
    let version = doc.integer(&["version"], 1, 1)?;
    required(doc, &["version"], version, "version = 1")?;
    check_keys(doc)?;

    let kind = required(
        doc,
        &["scene", "kind"],
        doc.string(&["scene", "kind"])?,
        "\"event-driven\"",
    )?;
    let method = match kind.as_str() {
        "event-driven" => Method::EventDriven,
        "dsmc" => Method::Dsmc,
        "dem" => Method::Dem,
        _ => {
            return Err(doc.error(
                &["scene", "kind"],
                format!(
                    "unknown scene kind \"{kind}\"; allowed: \"event-driven\", \"dsmc\", \"dem\""
                ),
            ));
        }
    };
    let seed = doc.integer(&["scene", "seed"], 0, i64::MAX)?.unwrap_or(1) as u64;

    let radius = doc.number(&["species", "radius"], |x| x > 0.0, "(0, ∞) m")?;
    let radius = required(doc, &["species", "radius"], radius, "sphere radius, m, > 0")?;
    let density = doc.number(&["species", "density"], |x| x > 0.0, "(0, ∞) kg/m³")?;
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
    if matches!(rule, RuleSpec::NormalOnly { .. }) && kind == "event-driven" {
        return Err(doc.error(&["rule", "kind"], rule_section::NORMAL_ONLY_IN_ENGINE));
    }

    // Initial state and particle number.
    let temperature = doc.number(&["initial", "temperature"], |x| x > 0.0, "(0, ∞) J")?;
    let state_file = doc.string(&["initial", "state"])?;
    let particles_key = doc.integer(&["scene", "particles"], 1, MAX_PARTICLES)?;
    let (initial, particles) = match (temperature, state_file) {
        (Some(_), Some(_)) => {
            return Err(doc.error(
                &["initial", "state"],
                "give either initial.temperature or initial.state, not both",
            ));
        }
        (None, None) => {
            return Err(doc.error(
                &["initial"],
                "missing key: initial.temperature (J, > 0) or initial.state (a CSV file)",
            ));
        }
        (Some(temperature), None) => {
            let n = required(
                doc,
                &["scene", "particles"],
                particles_key,
                "number of particles, an integer ≥ 1",
            )?;
            (InitialState::Generated { temperature }, n as usize)
        }
        (None, Some(name)) => {
            let path = base.join(&name);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                doc.error(
                    &["initial", "state"],
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
            let (positions, velocities) = crate::observe::read_state_csv(&text).map_err(|e| {
                doc.error(&["initial", "state"], format!("{}: {e}", path.display()))
            })?;
            if positions.is_empty() {
                return Err(doc.error(
                    &["initial", "state"],
                    format!("{}: no particles (allowed: ≥ 1 row)", path.display()),
                ));
            }
            if let Some(n) = particles_key
                && n as usize != positions.len()
            {
                return Err(doc.error(
                    &["scene", "particles"],
                    format!("{n} disagrees with the {} rows of {}; leave it out (N comes from the file)", positions.len(), path.display()),
                ));
            }
            let n = positions.len();
            (
                InitialState::File {
                    path,
                    positions,
                    velocities,
                },
                n,
            )
        }
    };

    let phi_key = doc.number(
        &["scene", "packing_fraction"],
        |x| x > 0.0 && x < 0.7405,
        "(0, 0.74)",
    )?;
    let box_key = doc.number(&["scene", "box"], |x| x > 0.0, "(0, ∞) m")?;
    let (box_edge, packing_fraction) = match (phi_key, box_key) {
        (Some(_), Some(_)) => {
            return Err(doc.error(
                &["scene", "box"],
                "give either scene.box or scene.packing_fraction, not both",
            ));
        }
        (None, None) => {
            return Err(doc.error(
                &["scene"],
                "missing key: scene.packing_fraction (0, 0.74) or scene.box (m, > 0)",
            ));
        }
        (Some(phi), None) => {
            let volume = particles as f64 * std::f64::consts::PI * diameter.powi(3) / 6.0 / phi;
            (volume.cbrt(), phi)
        }
        (None, Some(edge)) => (edge, gas::packing_fraction(particles, diameter, edge)),
    };
    let where_geometry = if box_key.is_some() {
        ["scene", "box"]
    } else {
        ["scene", "packing_fraction"]
    };
    if packing_fraction >= 0.7405 {
        return Err(doc.error(
            &where_geometry,
            format!(
                "packing fraction {packing_fraction} exceeds close packing (allowed below 0.7405)"
            ),
        ));
    }
    let placement = match doc.string(&["initial", "placement"])?.as_deref() {
        None | Some("lattice") => Placement::Lattice,
        Some("random") => Placement::Random,
        Some(other) => {
            return Err(doc.error(
                &["initial", "placement"],
                format!("unknown placement \"{other}\"; allowed: \"lattice\", \"random\""),
            ));
        }
    };
    if doc.get(&["initial", "placement"]).is_some() && matches!(initial, InitialState::File { .. })
    {
        return Err(doc.error(
            &["initial", "placement"],
            "places generated positions; a state file has its own: leave it out",
        ));
    }
    // DEM starts from the engine's positions: the same placement checks.
    let positions_used = matches!(method, Method::EventDriven | Method::Dem);
    if positions_used
        && placement == Placement::Random
        && packing_fraction > initial::RANDOM_PLACEMENT_MAX
    {
        return Err(doc.error(
            &["initial", "placement"],
            format!(
                "\"random\" at packing fraction {packing_fraction}: allowed up to {} (random sequential addition jams at φ ≈ 0.38 and needs ever more attempts well before it); use \"lattice\"",
                initial::RANDOM_PLACEMENT_MAX
            ),
        ));
    }
    if positions_used {
        let geometry = (particles, diameter, box_edge, packing_fraction);
        check_event_driven_geometry(&initial, placement, geometry).map_err(|(key, why)| {
            doc.error(
                if key == "state" {
                    &["initial", "state"]
                } else {
                    &where_geometry
                },
                why,
            )
        })?;
    }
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

    let cpp = doc.number(
        &["run", "collisions_per_particle"],
        |x| (0.0..=1e9).contains(&x),
        "[0, 1e9]",
    )?;
    let time = doc.number(&["run", "time"], |x| x > 0.0, "(0, ∞) s")?;
    let length = match (cpp, time) {
        (Some(_), Some(_)) => {
            return Err(doc.error(
                &["run", "time"],
                "give either run.time or run.collisions_per_particle, not both",
            ));
        }
        (None, None) => {
            return Err(doc.error(
                &["run"],
                "missing key: run.collisions_per_particle [0, 1e9] or run.time (s, > 0)",
            ));
        }
        (Some(c), None) => RunLength::CollisionsPerParticle(c),
        (None, Some(t)) => RunLength::Time(t),
    };
    if let RunLength::CollisionsPerParticle(c) = length
        && c > 0.0
    {
        let no_collisions = particles < 2
            || match &initial {
                InitialState::File { velocities, .. } => {
                    crate::observe::measure(velocities, 1.0).temperature == 0.0
                }
                InitialState::Generated { .. } => false,
            };
        if no_collisions {
            return Err(doc.error(
                &["run", "collisions_per_particle"],
                "no collision can happen (fewer than 2 particles, or all moving together): allowed 0 here, or use run.time",
            ));
        }
    }
    let samples = doc
        .integer(&["run", "samples"], 2, 1_000_000)?
        .unwrap_or(100) as usize;

    let dir = required(
        doc,
        &["output", "dir"],
        doc.string(&["output", "dir"])?,
        "output folder",
    )?;
    if dir.trim().is_empty() {
        return Err(doc.error(&["output", "dir"], "must not be empty"));
    }
    let output_dir = PathBuf::from(dir);
    let final_state = doc.string(&["output", "final_state"])?.map(|name| {
        if name.trim().is_empty() {
            Err(doc.error(&["output", "final_state"], "must not be empty"))
        } else {
            Ok(output_dir.join(name))
        }
    });
    let final_state = final_state.transpose()?;
    let mcap = mcap_output(doc, &output_dir)?;

    if method == Method::Dsmc && final_state.is_some() {
        return Err(doc.error(
            &["output", "final_state"],
            "a DSMC scene has no positions, so no state file can be written; leave it out",
        ));
    }
    if method == Method::Dsmc && mcap.is_some() {
        return Err(doc.error(
            &["output", "mcap"],
            "a DSMC scene has no positions, so no trajectory log can be written; leave it out",
        ));
    }

    let dem = dem_settings(doc)?;
    if method == Method::Dem {
        for (key, given) in [
            ("final_state", final_state.is_some()),
            ("mcap", mcap.is_some()),
        ] {
            if given {
                return Err(doc.error(
                    &["output", key],
                    "a DEM scene writes timeseries.csv and summary.json only (its LAMMPS input is kept in the output folder); leave it out, or use `edgas export lammps` and LAMMPS's own dumps",
                ));
            }
        }
    }

    let scenario = Scenario {
        method,
        file: doc.file.clone(),
        text: String::new(),
        overrides: Vec::new(),
        particles,
        box_edge,
        packing_fraction,
        seed,
        radius,
        density,
        initial,
        placement,
        material,
        rule,
        length,
        samples,
        output_dir,
        final_state,
        mcap,
        text_as_run: String::new(),
        dem,
    };
    if method == Method::Dem
        && let Some((path, why)) = crate::dem::unsupported(&scenario)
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

/// `[dem]`: `command` (a non-empty string, split on whitespace; default
/// `lmp`) and `steps_per_contact` (an integer in
/// [`crate::dem::STEPS_PER_CONTACT_RANGE`], default 200).
fn dem_settings(doc: &Document) -> Result<crate::dem::DemSettings> {
    let mut settings = crate::dem::DemSettings::default();
    if let Some(command) = doc.string(&["dem", "command"])? {
        let words: Vec<String> = command.split_whitespace().map(str::to_string).collect();
        if words.is_empty() {
            return Err(doc.error(
                &["dem", "command"],
                "must not be empty (the command that runs LAMMPS, e.g. \"lmp\" or \"mpirun -np 2 --allow-run-as-root lmp\")",
            ));
        }
        settings.command = words;
    }
    let (lo, hi) = crate::dem::STEPS_PER_CONTACT_RANGE;
    if let Some(n) = doc.integer(&["dem", "steps_per_contact"], lo, hi)? {
        settings.steps_per_contact = n as u32;
    }
    Ok(settings)
}

/// The MCAP log keys of `[output]`; `frames`, `topics` and
/// `collisions_sampled` are refused without `mcap`.
fn mcap_output(doc: &Document, output_dir: &Path) -> Result<Option<McapOutput>> {
    let frames = doc.integer(&["output", "frames"], 2, MAX_FRAMES)?;
    let sampled = doc.integer(&["output", "collisions_sampled"], 0, MAX_COLLISIONS_SAMPLED)?;
    let topics = match doc.get(&["output", "topics"]) {
        None => None,
        Some(toml::Value::Array(items)) => {
            let mut names = Vec::with_capacity(items.len());
            for item in items {
                let Some(name) = item.as_str() else {
                    return Err(doc.error(
                        &["output", "topics"],
                        "expected an array of topic names; allowed: \"/spheres\", \"/box\", \"/stats\", \"/collisions\"",
                    ));
                };
                names.push(name.to_string());
            }
            let set = crate::observe::mcap_log::TopicSet::parse(&names)
                .map_err(|e| doc.error(&["output", "topics"], e))?;
            Some(set)
        }
        Some(_) => {
            return Err(doc.error(
                &["output", "topics"],
                "expected an array of topic names, e.g. [\"/spheres\", \"/stats\"]",
            ));
        }
    };
    let Some(name) = doc.string(&["output", "mcap"])? else {
        for (key, given) in [
            ("frames", frames.is_some()),
            ("topics", topics.is_some()),
            ("collisions_sampled", sampled.is_some()),
        ] {
            if given {
                return Err(doc.error(
                    &["output", key],
                    "only with output.mcap (the log file name); add output.mcap or remove this key",
                ));
            }
        }
        return Ok(None);
    };
    if name.trim().is_empty() {
        return Err(doc.error(&["output", "mcap"], "must not be empty"));
    }
    Ok(Some(McapOutput {
        path: output_dir.join(name),
        frames: frames.unwrap_or(DEFAULT_FRAMES) as usize,
        topics: topics.unwrap_or_default(),
        collisions_sampled: sampled.unwrap_or(0) as usize,
    }))
}

/// The event engine's placement checks: the box holds the cell grid and the
/// initial positions fit without overlap. Errors name the key they concern
/// ("state" for the state file, "geometry" otherwise).
fn check_event_driven_geometry(
    initial: &InitialState,
    placement: Placement,
    (particles, diameter, box_edge, packing_fraction): (usize, f64, f64, f64),
) -> std::result::Result<(), (&'static str, String)> {
    crate::engine::check_geometry(
        &crate::engine::SystemGeometry {
            box_edge,
            diameter,
            mass: 1.0,
        },
        particles,
    )
    .map_err(|why| ("geometry", why))?;
    match initial {
        // Random placement: its limit is checked with its key.
        InitialState::Generated { .. } if placement == Placement::Random => {}
        InitialState::Generated { .. } => {
            initial::check_lattice(particles, diameter, box_edge, packing_fraction)
                .map_err(|why| ("geometry", why))?;
        }
        InitialState::File {
            path, positions, ..
        } => {
            initial::check_state(positions, diameter, box_edge)
                .map_err(|why| ("state", format!("{}: {why}", path.display())))?;
        }
    }
    Ok(())
}

/// Check that the output folder can be created and written (and the final
/// state's folder too), leaving nothing behind but the (empty) folder.
pub fn check_output(scenario: &Scenario) -> Result<()> {
    let mut folders = vec![scenario.output_dir.clone()];
    if let Some(parent) = scenario.final_state.as_ref().and_then(|p| p.parent()) {
        folders.push(parent.to_path_buf());
    }
    if let Some(parent) = scenario.mcap.as_ref().and_then(|m| m.path.parent()) {
        folders.push(parent.to_path_buf());
    }
    for folder in folders {
        let fail = |e: std::io::Error| {
            Error::input(format!(
                "output dir {}: cannot be written: {e}",
                folder.display()
            ))
        };
        std::fs::create_dir_all(&folder).map_err(fail)?;
        let probe = folder.join(format!(".edgas-write-probe-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(fail)?;
        std::fs::remove_file(&probe).map_err(fail)?;
    }
    Ok(())
}
