//! One run of a study: its resolved scenario, hash and folder; running it;
//! and reading it back when a rerun finds it finished.
//!
//! A run's folder `<output.dir>/runs/<configuration>/replica-<r>/` holds
//! `scenario.toml` (the fully resolved scenario: `edgas run` runs it
//! alone), `timeseries.csv`, `summary.json` and, written last, `run.json`
//! with the hash of the resolved scenario and the program version. A run
//! counts as finished only when `run.json` is there with the same hash.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde_json::{Value, json};

use super::estimator::Sample;
use super::{Prepared, RunSpec};
use crate::engine::StopReason;
use crate::observe::{self, mcap_run::fnv1a_hex};
use crate::run::{dsmc, engine, thread_cpu_seconds};
use crate::scenario::Method;
use crate::scenario::study::StudyPlan;
use crate::{Error, Result};

/// What a finished run gives the study.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub configuration: usize,
    pub replica: usize,
    pub seed: u64,
    /// the statistics samples (time, C, T).
    pub samples: Vec<Sample>,
    /// the run's summary.json.
    pub summary: Value,
    pub wall_seconds: f64,
    /// CPU seconds of the thread that ran it.
    pub cpu_seconds: f64,
    /// whether it was read back from an earlier study run.
    pub reused: bool,
}

/// The run of `prepared` (configuration `c` of `plan`) for `replica`.
pub fn spec(plan: &StudyPlan, c: usize, prepared: &Prepared, replica: usize) -> Result<RunSpec> {
    let configuration = &prepared.configuration;
    let seed = plan
        .seed
        .checked_add(replica as u64)
        .ok_or_else(|| Error::input(format!("{}: scene.seed + replica overflows", plan.file)))?;
    let folder = plan
        .dir
        .join("runs")
        .join(configuration.folder())
        .join(format!("replica-{replica}"));
    let mut scenario = configuration.scenario.clone();
    scenario.seed = seed;
    scenario.samples = prepared.samples;
    scenario.output_dir = folder.clone();
    let mut table: toml::Table = toml::from_str(&scenario.text_as_run)
        .map_err(|e| Error::internal(format!("re-reading the resolved scenario: {e}")))?;
    let set = |table: &mut toml::Table, section: &str, key: &str, value: toml::Value| {
        let entry = table
            .entry(section.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = entry.as_table_mut() {
            t.insert(key.to_string(), value);
        }
    };
    set(
        &mut table,
        "scene",
        "seed",
        toml::Value::Integer(seed as i64),
    );
    set(
        &mut table,
        "run",
        "samples",
        toml::Value::Integer(prepared.samples as i64),
    );
    set(
        &mut table,
        "output",
        "dir",
        toml::Value::String(folder.display().to_string()),
    );
    let text = toml::to_string(&table)
        .map_err(|e| Error::internal(format!("writing the resolved scenario: {e}")))?;
    scenario.text_as_run = text.clone();
    // The hash leaves out where the run is written: a study folder moved
    // elsewhere (or merged from a cluster's scratch space) stays resumable.
    if let Some(output) = table.get_mut("output").and_then(toml::Value::as_table_mut) {
        output.remove("dir");
    }
    let hashed = toml::to_string(&table)
        .map_err(|e| Error::internal(format!("writing the resolved scenario: {e}")))?;
    let hash = fnv1a_hex(format!("{hashed}\nedgas {}\n", env!("CARGO_PKG_VERSION")).as_bytes());
    Ok(RunSpec {
        configuration: c,
        replica,
        seed,
        scenario,
        text,
        hash,
        folder,
    })
}

/// Run `spec` and write its folder. None if `stop` was raised before it
/// finished (then nothing of it is kept).
pub fn execute(
    spec: &RunSpec,
    prepared: &Prepared,
    stop: &AtomicBool,
) -> Result<Option<RunRecord>> {
    if stop.load(Ordering::Relaxed) {
        return Ok(None);
    }
    let context = |e: Error| match e {
        Error::Internal(m) => Error::internal(format!("{}: {m}", spec.folder.display())),
        other => other,
    };
    let wall = Instant::now();
    let cpu = thread_cpu_seconds();
    let scenario = &spec.scenario;
    // A stale marker goes first: a run stopped half-way is never finished.
    let marker = spec.folder.join("run.json");
    if marker.exists() {
        std::fs::remove_file(&marker)
            .map_err(|e| Error::internal(format!("removing {}: {e}", marker.display())))?;
    }
    std::fs::create_dir_all(&spec.folder)
        .map_err(|e| Error::internal(format!("creating {}: {e}", spec.folder.display())))?;
    // LAMMPS's CPU time (a child process), added to this thread's.
    let mut dem_cpu = 0.0;
    let (rows, summary) = match scenario.method {
        Method::EventDriven => {
            let out = engine::simulate_with_rule(scenario, &prepared.rule, Some(stop), &mut |_| {})
                .map_err(context)?;
            if out.stop == StopReason::Interrupted {
                return Ok(None);
            }
            engine::write_outputs(scenario, &out).map_err(context)?;
            let summary = serde_json::to_value(&out.summary)
                .map_err(|e| Error::internal(format!("summary: {e}")))?;
            (out.series.rows, summary)
        }
        Method::Dem => {
            let out = crate::dem::run::simulate_dem(scenario, Some(stop)).map_err(context)?;
            if out.interrupted {
                return Ok(None);
            }
            crate::dem::run::write_dem_outputs(scenario, &out).map_err(context)?;
            let summary: Value = serde_json::from_str(&out.summary_json(scenario))
                .map_err(|e| Error::internal(format!("summary: {e}")))?;
            dem_cpu = out.cpu_seconds;
            (out.series.rows, summary)
        }
        Method::Dsmc => {
            let out = dsmc::simulate_dsmc_with_rule(scenario, &prepared.rule, &mut |_| {})
                .map_err(context)?;
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            dsmc::write_dsmc_outputs(scenario, &out).map_err(context)?;
            let summary: Value = serde_json::from_str(&out.summary_json())
                .map_err(|e| Error::internal(format!("summary: {e}")))?;
            (out.series.rows, summary)
        }
    };
    observe::write_atomically(&spec.folder.join("scenario.toml"), spec.text.as_bytes())?;
    let wall_seconds = wall.elapsed().as_secs_f64();
    let cpu_seconds = thread_cpu_seconds() - cpu + dem_cpu;
    let record = json!({
        "hash": spec.hash,
        "edgas_version": env!("CARGO_PKG_VERSION"),
        "configuration": spec.configuration,
        "replica": spec.replica,
        "seed": spec.seed,
        "wall_seconds": wall_seconds,
        "cpu_seconds": cpu_seconds,
    });
    let text = serde_json::to_string_pretty(&record).expect("JSON") + "\n";
    observe::write_atomically(&marker, text.as_bytes())?;
    Ok(Some(RunRecord {
        configuration: spec.configuration,
        replica: spec.replica,
        seed: spec.seed,
        samples: rows
            .iter()
            .map(|r| Sample {
                time: r.time,
                collisions_per_particle: r.collisions_per_particle,
                temperature: r.temperature,
            })
            .collect(),
        summary,
        wall_seconds,
        cpu_seconds,
        reused: false,
    }))
}

/// The finished run in `spec.folder`, if `run.json` is there with the same
/// hash (None otherwise: the run is to be done). A finished run whose
/// files cannot be read is an internal error naming the file.
pub fn finished(spec: &RunSpec) -> Result<Option<RunRecord>> {
    let marker = spec.folder.join("run.json");
    let Ok(text) = std::fs::read_to_string(&marker) else {
        return Ok(None);
    };
    let bad = |path: &Path, why: String| {
        Error::internal(format!(
            "{}: {why} (delete the folder, or rerun with --force)",
            path.display()
        ))
    };
    let record: Value =
        serde_json::from_str(&text).map_err(|e| bad(&marker, format!("not JSON: {e}")))?;
    if record["hash"].as_str() != Some(spec.hash.as_str()) {
        return Ok(None);
    }
    let series = spec.folder.join("timeseries.csv");
    let csv = std::fs::read_to_string(&series).map_err(|e| bad(&series, e.to_string()))?;
    let samples = read_series(&csv).map_err(|why| bad(&series, why))?;
    let path = spec.folder.join("summary.json");
    let summary: Value = std::fs::read_to_string(&path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
        .map_err(|why| bad(&path, why))?;
    Ok(Some(RunRecord {
        configuration: spec.configuration,
        replica: spec.replica,
        seed: spec.seed,
        samples,
        summary,
        wall_seconds: record["wall_seconds"].as_f64().unwrap_or(f64::NAN),
        cpu_seconds: record["cpu_seconds"].as_f64().unwrap_or(f64::NAN),
        reused: true,
    }))
}

/// The samples of a `timeseries.csv` (header
/// `time,temperature,kinetic_energy,collisions,collisions_per_particle`;
/// every float in its shortest exact form, so the values read back are
/// the bits written).
pub fn read_series(csv: &str) -> std::result::Result<Vec<Sample>, String> {
    let mut lines = csv.lines();
    let header = lines.next().ok_or("empty file")?;
    let columns: Vec<&str> = header.split(',').collect();
    let at = |name: &str| {
        columns
            .iter()
            .position(|c| *c == name)
            .ok_or(format!("no column {name}"))
    };
    let (time, temperature, c) = (
        at("time")?,
        at("temperature")?,
        at("collisions_per_particle")?,
    );
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let number = |i: usize| -> std::result::Result<f64, String> {
            fields.get(i).and_then(|f| f.parse().ok()).ok_or(format!(
                "row {}: not a number in column {}",
                k + 2,
                i + 1
            ))
        };
        out.push(Sample {
            time: number(time)?,
            collisions_per_particle: number(c)?,
            temperature: number(temperature)?,
        });
    }
    Ok(out)
}
