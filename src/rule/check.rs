//! `table check`: the table against fresh solver runs at random off-grid
//! points, and the cost of a lookup and of a solver call.

use super::build::eccentricity_of;
use super::table::{Lookup, RuleTable};
use crate::contact::{SolverOptions, solve};
use crate::{Error, Result};
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

/// Result of a check.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CheckReport {
    /// Max |g*_table − g*_solver|/v over the samples.
    pub max_error: f64,
    /// Root-mean-square of the same.
    pub rms_error: f64,
    /// Max |τ*_table − τ*_solver|/τ_s(v).
    pub max_time_error: f64,
    /// Single-thread median time per lookup (ns), transforms and rebuild included.
    pub lookup_ns: f64,
    /// Single-thread median time per solver call at the table's tolerance (µs).
    pub solve_us: f64,
    /// Grid nodes of the table.
    pub entries: usize,
    pub samples: usize,
    pub seed: u64,
    /// The figure stored in the file, for comparison.
    pub stored_max_error: f64,
}

/// Random (e, v) in the table's range (fixed seed): ln(t + b) and ln v
/// uniform, t = c/(1 + e); half of the points in the eccentricity instead
/// take e uniform in [0, 1), so that both grazing and central impacts are
/// sampled densely.
pub fn random_points(table: &RuleTable, samples: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let (x, y) = (table.grid.eccentricity, table.grid.speed);
    let (lx, ly) = ((x.top() / x.base).ln(), (y.top() / y.base).ln());
    let mut points = Vec::with_capacity(samples);
    while points.len() < samples {
        let t = x.base * ((lx * rng.random::<f64>()).exp() - 1.0);
        let uniform_e: f64 = rng.random();
        let e = if points.len() % 2 == 0 {
            eccentricity_of(t.min(1.0))
        } else {
            uniform_e
        };
        let v = (y.base * (ly * rng.random::<f64>()).exp()).min(y.top());
        if e < 1.0 && t > 0.0 {
            points.push((e, v));
        }
    }
    points
}

/// Compare `table` with the solver at `samples` random points (seed `seed`)
/// and time lookups and solver calls on one thread.
pub fn check(table: &RuleTable, samples: usize, seed: u64) -> Result<CheckReport> {
    if !(1..=10_000_000).contains(&samples) {
        return Err(Error::input(format!(
            "samples = {samples} is out of range (allowed: 1 to 10000000)"
        )));
    }
    let (pair, law) = table.model()?;
    let options = SolverOptions::new(
        table.provenance.solver_tolerance,
        table.provenance.solver_max_steps,
    )?;
    let points = random_points(table, samples, seed);
    let errors: Vec<Result<(f64, f64)>> = points
        .par_iter()
        .map(|&(e, v)| {
            let out = solve(&pair, &law, None, v, e, &options)?;
            let Lookup::Table(col) = table.lookup(e, v) else {
                return Err(Error::internal(format!(
                    "check point e = {e}, v = {v} fell outside the table"
                )));
            };
            let dv = ((col.velocity[0] - out.out_normal).powi(2)
                + (col.velocity[1] - out.out_tangential).powi(2))
            .sqrt();
            let dt = (col.release_time - out.release_time).abs() / table.scales.time_scale(v.ln());
            Ok((dv, dt))
        })
        .collect();
    let (mut max, mut sum_sq, mut max_time) = (0.0f64, 0.0, 0.0f64);
    for r in errors {
        let (dv, dt) = r?;
        max = max.max(dv);
        sum_sq += dv * dv;
        max_time = max_time.max(dt);
    }
    Ok(CheckReport {
        max_error: max,
        rms_error: (sum_sq / samples as f64).sqrt(),
        max_time_error: max_time,
        lookup_ns: lookup_ns(table, &points),
        solve_us: solve_us(&pair, &law, &options, &points),
        entries: table.entries(),
        samples,
        seed,
        stored_max_error: table.provenance.max_error,
    })
}

/// Median over batches of the mean time per lookup (ns), one thread.
pub fn lookup_ns(table: &RuleTable, points: &[(f64, f64)]) -> f64 {
    let batch = &points[..points.len().min(1024)];
    let mut per_batch = Vec::with_capacity(51);
    for _ in 0..51 {
        let start = Instant::now();
        for &(e, v) in batch {
            black_box(table.lookup(black_box(e), black_box(v)));
        }
        per_batch.push(start.elapsed().as_secs_f64() * 1e9 / batch.len() as f64);
    }
    median(&mut per_batch)
}

fn solve_us(
    pair: &crate::contact::Pair,
    law: &crate::contact::NormalLaw,
    options: &SolverOptions,
    points: &[(f64, f64)],
) -> f64 {
    let mut times: Vec<f64> = points
        .iter()
        .take(201)
        .map(|&(e, v)| {
            let start = Instant::now();
            let _ = black_box(solve(pair, law, None, black_box(v), black_box(e), options));
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    median(&mut times)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}
