//! A study as a Slurm job array (docs/slurm.md): which runs each array
//! task does, the per-task time and memory a task asks for, the files of
//! `<output.dir>/slurm/`, the submission and the status.
//!
//! Task k does runs k·R … k·R + R − 1 of [`Study::runs`] (R =
//! `slurm.runs_per_task`): a pure function of the study, so that
//! `--only k` and `--merge` need no manifest, and a resubmission asks
//! again for the tasks whose runs are not finished under the same indices.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{Value, json};

use super::{RunSpec, Study, runs};
use crate::scenario::slurm::format_time;
use crate::scenario::{Method, RunLength};
use crate::{Error, Result, observe};

/// Seconds per collision by method, from BENCHMARKS.md: the engine at
/// N = 10⁶, φ = 0.1 (2.82 × 10⁵ collisions/s, its slowest measured
/// case), DSMC on one core (1.24 × 10⁷/s), DEM about 500 × the engine.
pub const ENGINE_SECONDS_PER_COLLISION: f64 = 1.0 / 2.82e5;
pub const DSMC_SECONDS_PER_COLLISION: f64 = 1.0 / 1.24e7;
pub const DEM_SECONDS_PER_COLLISION: f64 = 500.0 / 2.82e5;
/// The geometric rule's time per collision over the constant rule's at
/// φ = 0.1 (BENCHMARKS.md, its worst measured case).
pub const GEOMETRIC_FACTOR: f64 = 2.4;
/// Set-up per particle (placement, cells), s: generous.
pub const SETUP_SECONDS_PER_PARTICLE: f64 = 2e-6;
/// The estimated time is multiplied by this.
pub const TIME_MARGIN: f64 = 3.0;
/// Fewest seconds a task asks for.
pub const MIN_TASK_SECONDS: f64 = 600.0;
/// Bytes per particle: the engine's measured ≤ 171 (BENCHMARKS.md) with
/// room for the samples; DEM's LAMMPS process, generously.
pub const BYTES_PER_PARTICLE: f64 = 256.0;
pub const DEM_BYTES_PER_PARTICLE: f64 = 2048.0;
/// The process without particles, MB.
pub const BASE_MEMORY_MB: f64 = 200.0;
/// Fewest MB a task asks for.
pub const MIN_TASK_MEMORY_MB: u64 = 500;

/// Run indices (into [`Study::runs`]) of each array task.
pub fn tasks(study: &Study, specs: &[RunSpec]) -> Vec<Vec<usize>> {
    let per = study.plan.slurm.runs_per_task.max(1);
    (0..specs.len())
        .collect::<Vec<_>>()
        .chunks(per)
        .map(<[usize]>::to_vec)
        .collect()
}

/// The array task of run `k`.
pub fn task_of(study: &Study, k: usize) -> usize {
    k / study.plan.slurm.runs_per_task.max(1)
}

/// One run's estimated seconds (before the margin).
pub fn run_seconds(study: &Study, spec: &RunSpec) -> f64 {
    let p = &study.prepared[spec.configuration];
    let s = &spec.scenario;
    let n = s.particles as f64;
    let per_particle = match s.length {
        RunLength::CollisionsPerParticle(c) => c,
        RunLength::Time(t) => p.enskog_frequency * t,
    };
    let collisions = n * per_particle / 2.0;
    let cost = match s.method {
        Method::EventDriven if p.rule.table().is_some() => {
            ENGINE_SECONDS_PER_COLLISION * GEOMETRIC_FACTOR
        }
        Method::EventDriven => ENGINE_SECONDS_PER_COLLISION,
        Method::Dsmc => DSMC_SECONDS_PER_COLLISION,
        Method::Dem => DEM_SECONDS_PER_COLLISION,
    };
    collisions * cost + n * SETUP_SECONDS_PER_PARTICLE
}

/// The time a task asks for (s) and how it was found, for printing.
pub fn task_time(study: &Study, specs: &[RunSpec]) -> (u64, String) {
    if let Some(t) = study.plan.slurm.time {
        return (t, format!("{} (slurm.time)", format_time(t)));
    }
    let longest = tasks(study, specs)
        .iter()
        .map(|t| {
            t.iter()
                .map(|&k| run_seconds(study, &specs[k]))
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    let seconds = ((longest * TIME_MARGIN).max(MIN_TASK_SECONDS) / 60.0).ceil() as u64 * 60;
    (
        seconds,
        format!(
            "{} (estimated: the longest task {} s from N, C and each method's cost per collision in BENCHMARKS.md, × {TIME_MARGIN}, at least {} min; set slurm.time to change it)",
            format_time(seconds),
            super::round3(longest),
            MIN_TASK_SECONDS / 60.0
        ),
    )
}

/// The memory a task asks for (MB) and how it was found, for printing.
pub fn task_memory(study: &Study, specs: &[RunSpec]) -> (u64, String) {
    if let Some(m) = study.plan.slurm.memory {
        return (m, format!("{m} MB (slurm.memory)"));
    }
    let largest = specs
        .iter()
        .map(|spec| {
            let p = &study.prepared[spec.configuration];
            let per = match spec.scenario.method {
                Method::Dem => DEM_BYTES_PER_PARTICLE,
                _ => BYTES_PER_PARTICLE,
            };
            // p, q, ε*, τ* and ε_n per node.
            let table = p.rule.table().map_or(0, |t| t.eps_n.len() * 5 * 8) as f64;
            spec.scenario.particles as f64 * per + table
        })
        .fold(0.0, f64::max);
    let mb = ((BASE_MEMORY_MB + largest / 1e6) / 100.0).ceil() as u64 * 100;
    let mb = mb.max(MIN_TASK_MEMORY_MB);
    (
        mb,
        format!(
            "{mb} MB (estimated: {BASE_MEMORY_MB} MB + N × {BYTES_PER_PARTICLE} bytes + the rule table; set slurm.memory to change it)"
        ),
    )
}

/// `0-3,5,7-9`: task indices as Slurm's `--array` list.
pub fn array_list(tasks: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < tasks.len() {
        let mut j = i;
        while j + 1 < tasks.len() && tasks[j + 1] == tasks[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            tasks[i].to_string()
        } else {
            format!("{}-{}", tasks[i], tasks[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// The tasks with a run not finished (by `runs::finished`).
pub fn unfinished_tasks(study: &Study, specs: &[RunSpec]) -> Vec<usize> {
    tasks(study, specs)
        .iter()
        .enumerate()
        .filter(|(_, runs)| {
            runs.iter()
                .any(|&k| !matches!(runs::finished(&specs[k]), Ok(Some(_))))
        })
        .map(|(t, _)| t)
        .collect()
}

/// The files `--slurm` writes.
pub struct Written {
    pub folder: PathBuf,
    pub frozen: PathBuf,
    pub array: PathBuf,
    pub merge: PathBuf,
    pub tasks: usize,
    pub time: String,
    pub memory: String,
}

/// A string in single quotes for bash.
fn quoted(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// Write `<output.dir>/slurm/`: the frozen study, manifest.json,
/// array.sbatch, merge.sbatch and logs/. `cwd`: the folder the jobs run
/// in (the study's relative paths are from it); `exe`: the edgas binary.
pub fn write(study: &Study, specs: &[RunSpec], cwd: &Path, exe: &Path) -> Result<Written> {
    let folder = cwd.join(&study.plan.dir).join("slurm");
    let logs = folder.join("logs");
    std::fs::create_dir_all(&logs)
        .map_err(|e| Error::internal(format!("creating {}: {e}", logs.display())))?;
    // The frozen copy: every --set applied, and where it came from.
    let mut table: toml::Table = toml::from_str(&study.plan.resolved_text)
        .map_err(|e| Error::internal(format!("re-reading the resolved study: {e}")))?;
    if study.plan.slurm.source.is_none() {
        let entry = table
            .entry("slurm".to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = entry.as_table_mut() {
            t.insert(
                "source".into(),
                toml::Value::String(study.plan.file.clone()),
            );
        }
    }
    let source = study
        .plan
        .slurm
        .source
        .as_ref()
        .map_or(study.plan.file.clone(), |s| s.display().to_string());
    let frozen_text = format!(
        "# The study as submitted to Slurm by `edgas study {source} --slurm`, every --set\n# applied: array tasks and the merge read this file, not {source}.\n{}",
        toml::to_string(&table)
            .map_err(|e| Error::internal(format!("writing the frozen study: {e}")))?
    );
    let frozen = folder.join("study.toml");
    observe::write_atomically(&frozen, frozen_text.as_bytes())?;
    let all = tasks(study, specs);
    let manifest = json!({
        "study": frozen.display().to_string(),
        "source": source,
        "runs_per_task": study.plan.slurm.runs_per_task,
        "tasks": all.iter().enumerate().map(|(t, runs)| json!({
            "task": t,
            "runs": runs.iter().map(|&k| {
                let spec = &specs[k];
                json!({
                    "configuration": study.prepared[spec.configuration].configuration.folder(),
                    "replica": spec.replica,
                    "seed": spec.seed,
                    "hash": spec.hash,
                    "folder": spec.folder.display().to_string(),
                })
            }).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&manifest).expect("JSON") + "\n";
    observe::write_atomically(&folder.join("manifest.json"), text.as_bytes())?;
    let s = &study.plan.slurm;
    let (time, time_note) = task_time(study, specs);
    let (memory, memory_note) = task_memory(study, specs);
    let name = study
        .plan
        .dir
        .file_name()
        .map_or("study".into(), |n| n.to_string_lossy().to_string());
    let header = |job: &str, log: &str, time: u64| {
        let mut h = format!(
            "#!/bin/bash\n#SBATCH --job-name={}\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n#SBATCH --time={}\n#SBATCH --mem={memory}M\n#SBATCH --chdir={}\n#SBATCH --output={}\n",
            quoted(&format!("edgas-{job}-{name}")),
            format_time(time),
            quoted(&cwd.display().to_string()),
            quoted(&logs.join(log).display().to_string()),
        );
        for (key, value) in [
            ("partition", &s.partition),
            ("account", &s.account),
            ("qos", &s.qos),
        ] {
            if let Some(v) = value {
                h.push_str(&format!("#SBATCH --{key}={v}\n"));
            }
        }
        h
    };
    let extra: String = s.extra.iter().map(|l| format!("{l}\n")).collect();
    let last = all.len().saturating_sub(1);
    let throttle = s.max_parallel.map_or(String::new(), |t| format!("%{t}"));
    let array = format!(
        "{}#SBATCH --array=0-{last}{throttle}\n# Written by edgas: task k runs its runs of slurm/manifest.json.\n{extra}set -euo pipefail\nexec {} study {} --only \"$SLURM_ARRAY_TASK_ID\" --jobs 1 --quiet\n",
        header("array", "task-%a-%A.out", time),
        quoted(&exe.display().to_string()),
        quoted(&frozen.display().to_string()),
    );
    let merge = format!(
        "{}# Written by edgas: submitted with --dependency=afterok:<the array's job id>.\n{extra}set -euo pipefail\nexec {} study {} --merge --quiet\n",
        header("merge", "merge-%j.out", 3600),
        quoted(&exe.display().to_string()),
        quoted(&frozen.display().to_string()),
    );
    let array_path = folder.join("array.sbatch");
    let merge_path = folder.join("merge.sbatch");
    observe::write_atomically(&array_path, array.as_bytes())?;
    observe::write_atomically(&merge_path, merge.as_bytes())?;
    Ok(Written {
        folder,
        frozen,
        array: array_path,
        merge: merge_path,
        tasks: all.len(),
        time: time_note,
        memory: memory_note,
    })
}

/// `sbatch --parsable ARGS`: the job id.
pub fn sbatch(args: &[String]) -> Result<String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| Error::internal(format!("running sbatch: {e} (is Slurm installed, and SLURM_CONF set if its config is not in /etc?)")))?;
    if !out.status.success() {
        return Err(Error::internal(format!(
            "sbatch {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    // `jobid` or `jobid;cluster`
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Error::internal(format!(
            "sbatch printed {:?}, not a job id",
            text.trim()
        )));
    }
    Ok(id)
}

/// Record a submission in `slurm/jobs.json` (a list, newest last).
pub fn record_jobs(folder: &Path, array: &str, merge: &str, tasks: &[usize]) -> Result<()> {
    let path = folder.join("jobs.json");
    let mut list: Vec<Value> = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    list.push(json!({"array": array, "merge": merge, "tasks": array_list(tasks)}));
    let text = serde_json::to_string_pretty(&list).expect("JSON") + "\n";
    observe::write_atomically(&path, text.as_bytes())
}

/// The jobs recorded in `slurm/jobs.json`: (array, merge) ids.
pub fn recorded_jobs(folder: &Path) -> Vec<(String, String)> {
    let list: Vec<Value> = std::fs::read_to_string(folder.join("jobs.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    list.iter()
        .filter_map(|j| Some((j["array"].as_str()?.into(), j["merge"].as_str()?.into())))
        .collect()
}

/// `scontrol -o show job ID`: per array task index (None for a job that
/// is not an array), its JobState. Empty if Slurm no longer knows it.
pub fn job_states(id: &str) -> Vec<(Option<usize>, String)> {
    let Ok(out) = Command::new("scontrol")
        .args(["-o", "show", "job", id])
        .output()
    else {
        return Vec::new();
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |line: &str, key: &str| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .map(str::to_string)
    };
    let mut states = Vec::new();
    for line in text.lines() {
        let Some(state) = field(line, "JobState=") else {
            continue;
        };
        match field(line, "ArrayTaskId=") {
            // a pending remainder: `ArrayTaskId=3-7%2` or `1,4`
            Some(tasks) => {
                let tasks = tasks.split('%').next().unwrap_or("").to_string();
                for part in tasks.split(',') {
                    let (a, b) = part.split_once('-').unwrap_or((part, part));
                    if let (Ok(a), Ok(b)) = (a.parse::<usize>(), b.parse::<usize>()) {
                        for t in a..=b {
                            states.push((Some(t), state.clone()));
                        }
                    }
                }
            }
            None => states.push((None, state)),
        }
    }
    states
}

/// Whether Slurm is not yet done with a job in this state (`JobState=`
/// of `scontrol`): it may still start, run or be requeued.
pub fn is_active(state: &str) -> bool {
    matches!(
        state,
        "PENDING"
            | "CONFIGURING"
            | "RUNNING"
            | "COMPLETING"
            | "SUSPENDED"
            | "STOPPED"
            | "REQUEUED"
            | "REQUEUE_FED"
            | "REQUEUE_HOLD"
            | "RESIZING"
            | "SIGNALING"
            | "STAGE_OUT"
    )
}

/// A recorded submission Slurm is not done with.
pub struct ActiveJob {
    /// The job id.
    pub id: String,
    /// The array tasks still active (empty for the merge job).
    pub tasks: Vec<usize>,
    /// Whether this is a merge job.
    pub merge: bool,
}

/// The jobs of `slurm/jobs.json` that Slurm is not done with. Empty when
/// Slurm does not answer (then there is nothing it could still run).
pub fn active_jobs(folder: &Path) -> Vec<ActiveJob> {
    let mut active = Vec::new();
    for (array, merge) in recorded_jobs(folder) {
        let mut tasks: Vec<usize> = job_states(&array)
            .into_iter()
            .filter(|(_, s)| is_active(s))
            .filter_map(|(t, _)| t)
            .collect();
        tasks.sort_unstable();
        tasks.dedup();
        if !tasks.is_empty() {
            active.push(ActiveJob {
                id: array,
                tasks,
                merge: false,
            });
        }
        if job_states(&merge).iter().any(|(_, s)| is_active(s)) {
            active.push(ActiveJob {
                id: merge,
                tasks: Vec::new(),
                merge: true,
            });
        }
    }
    active
}
