//! All runs of a study over `jobs` worker threads. Each run is
//! single-threaded and its outputs depend only on its scenario and seed,
//! so the results are the same bits under any number of threads; they are
//! returned in run order whatever order the threads finished them in.

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;

use super::runs::{self, RunRecord};
use super::{RunSpec, Study};
use crate::{Error, Result};

/// How to run a study's runs.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// worker threads (≥ 1).
    pub jobs: usize,
    /// redo finished runs too.
    pub force: bool,
}

/// Run every run of `specs` not finished yet (all of them with
/// `options.force`). `progress` is called after each run with
/// (finished, total). Returns one entry per spec: None for a run that
/// `stop` interrupted or never started.
pub fn execute_all(
    study: &Study,
    specs: &[RunSpec],
    options: Options,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Option<RunRecord>>> {
    let total = specs.len();
    let mut records: Vec<Option<RunRecord>> = Vec::with_capacity(total);
    let mut todo = Vec::new();
    for (k, spec) in specs.iter().enumerate() {
        let done = if options.force {
            None
        } else {
            runs::finished(spec)?
        };
        if done.is_none() {
            todo.push(k);
        }
        records.push(done);
    }
    // Longest first (engine runs before DSMC runs, larger N·C first), so
    // that no thread is left with one long run at the end; results go back
    // to their place by index, so the order changes no output.
    todo.sort_by(|&a, &b| estimated_cost(&specs[b]).total_cmp(&estimated_cost(&specs[a])));
    let already = total - todo.len();
    progress(already, total);
    let finished = std::sync::atomic::AtomicUsize::new(already);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|e| Error::internal(format!("starting {} worker threads: {e}", options.jobs)))?;
    let results: Vec<(usize, Option<RunRecord>)> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .map(|&k| {
                let spec = &specs[k];
                let record = runs::execute(spec, &study.prepared[spec.configuration], stop)?;
                if record.is_some() {
                    let n = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    progress(n, total);
                }
                Ok((k, record))
            })
            .collect::<Result<Vec<_>>>()
    })?;
    for (k, record) in results {
        records[k] = record;
    }
    Ok(records)
}

/// A run's relative cost for ordering: N × C (or N × ν-free time) with a
/// factor for the method (DSMC collides about 20 times faster than the
/// engine, DEM about 500 times slower; BENCHMARKS.md).
fn estimated_cost(spec: &RunSpec) -> f64 {
    let s = &spec.scenario;
    let length = match s.length {
        crate::scenario::RunLength::CollisionsPerParticle(c) => c,
        crate::scenario::RunLength::Time(t) => t,
    };
    let method = match s.method {
        crate::scenario::Method::EventDriven => 1.0,
        crate::scenario::Method::Dsmc => 0.05,
        crate::scenario::Method::Dem => 500.0,
    };
    method * s.particles as f64 * length
}
