//! Building a table: solver runs on the grid in parallel, refined until the
//! off-grid check meets the target error.
//!
//! Each level doubles the node spacing along the axes whose edge-midpoint
//! error exceeds the target (nested grids: every earlier solver run is
//! reused). The check points of a level are every cell centre and every edge
//! midpoint (where Lagrange interpolation errs most) plus random points from
//! a fixed seed; the table records the max and rms error over them.

use super::grid::{Axis, GrazingMap};
use super::limit::LawScales;
use super::rebuild::{normal_restitution_at_release, rebuild, rotation_quantities};
use super::table::{GridSpec, LawRecord, Lookup, ORDER, Provenance, RuleTable, SpeciesRecord};
use crate::contact::{NormalLaw, Pair, SolverOptions, solve};
use crate::{Error, Result};
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::collections::HashMap;

/// What to build.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// Speed range [VMIN, VMAX] (m/s), 0 < VMIN < VMAX.
    pub speed_min: f64,
    pub speed_max: f64,
    /// Target max error of g*/v (and of τ*/τ_s), in [1e-12, 1e-2].
    pub max_error: f64,
    /// Solver accuracy for every node and check point.
    pub solver: SolverOptions,
    /// Fixed (eccentricity nodes, speed nodes) instead of refinement.
    pub resolution: Option<(usize, usize)>,
    /// Refinement stops with an error beyond this many entries.
    pub max_entries: usize,
    /// Random check points per level (fixed seed).
    pub random_checks: usize,
    /// Material preset recorded in the provenance.
    pub preset: Option<String>,
}

impl BuildOptions {
    /// Defaults: max error 1e-8, solver defaults, refinement up to 4·10^6 entries.
    pub fn new(speed_min: f64, speed_max: f64) -> BuildOptions {
        BuildOptions {
            speed_min,
            speed_max,
            max_error: 1e-8,
            solver: SolverOptions::default(),
            resolution: None,
            max_entries: 4_000_000,
            random_checks: 1000,
            preset: None,
        }
    }

    /// Check every field; errors name the option and its range.
    pub fn validate(&self) -> Result<()> {
        let (a, b) = (self.speed_min, self.speed_max);
        if !(a.is_finite() && b.is_finite() && a > 0.0 && a < b) {
            return Err(Error::input(format!(
                "speeds {a}:{b} are out of range (allowed: 0 < VMIN < VMAX, finite, m/s)"
            )));
        }
        if !(self.max_error.is_finite() && (1e-12..=1e-2).contains(&self.max_error)) {
            return Err(Error::input(format!(
                "max-error = {} is out of range (allowed: 1e-12 <= max-error <= 1e-2)",
                self.max_error
            )));
        }
        if let Some((nx, nv)) = self.resolution {
            if !(ORDER..=100_000).contains(&nx) || !(ORDER..=100_000).contains(&nv) || nx * nv > 10_000_000 {
                return Err(Error::input(format!(
                    "resolution {nx}:{nv} is out of range (allowed: {ORDER} to 100000 nodes per axis, at most 1e7 entries)"
                )));
            }
        }
        self.solver.validate()
    }
}

/// One solver run at a grid or check point, reduced to what the table needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample {
    /// Tabulated quantities p, q, ε*, τ̂ and ε_n.
    pub values: [f64; 4],
    pub eps_n: f64,
    /// Solver g*/v and τ* (s); None at the grazing end c = 0 (no collision).
    pub velocity: Option<[f64; 2]>,
    pub release_time: f64,
}

/// The model a table is built for.
pub(crate) struct Model<'a> {
    pub pair: &'a Pair,
    pub law: &'a NormalLaw,
    pub scales: LawScales,
    pub options: &'a SolverOptions,
}

/// Eccentricity for a grid value of c (accurate near both ends).
pub(crate) fn eccentricity_of_c(c: f64) -> f64 {
    ((1.0 - c) * (1.0 + c)).sqrt()
}

/// The smallest e used for the e = 0 column, where p, q are limits:
/// p(e) − p(0) = O(e²) = 1e-12.
const SMALL_ECCENTRICITY: f64 = 1e-6;

impl Model<'_> {
    /// Solve at grid value c ∈ [0, 1] and speed v and reduce.
    pub fn sample(&self, c: f64, speed: f64) -> Result<Sample> {
        if c == 0.0 {
            // Grazing end: no contact; the straight pass is the limit of
            // every quantity (φ* ≈ 2c → 0, ε*, ε_n → 1, τ* → 0).
            return Ok(Sample { values: [0.0, 0.0, 1.0, 0.0], eps_n: 1.0, velocity: None, release_time: 0.0 });
        }
        let e = eccentricity_of_c(c).max(SMALL_ECCENTRICITY);
        let out = solve(self.pair, self.law, None, speed, e, self.options).map_err(|err| {
            Error::internal(format!("table build: solver failed at e = {e}, v = {speed} m/s: {err}"))
        })?;
        let c_solver = (1.0 - e * e).sqrt();
        let (p, q) = rotation_quantities(e, out.release_rotation);
        let eps_star = normal_restitution_at_release(c_solver, out.release_rotation, out.out_normal, out.out_tangential);
        let tau_hat = out.release_time / self.scales.time_scale(speed.ln());
        Ok(Sample {
            values: [p, q, eps_star, tau_hat],
            eps_n: out.eps_n,
            velocity: Some([out.out_normal, out.out_tangential]),
            release_time: out.release_time,
        })
    }
}

/// Point of the unit square as exact fractions (key of the solver cache).
type Key = (u64, u64);

fn key(fx: f64, fy: f64) -> Key {
    (fx.to_bits(), fy.to_bits())
}

/// Errors measured at a set of check points.
#[derive(Clone, Copy, Debug, Default)]
struct Errors {
    max: f64,
    sum_sq: f64,
    max_time: f64,
    count: usize,
}

impl Errors {
    fn add(&mut self, velocity: f64, time: f64) {
        self.max = self.max.max(velocity);
        self.sum_sq += velocity * velocity;
        self.max_time = self.max_time.max(time);
        self.count += 1;
    }
    fn merge(&mut self, o: Errors) {
        self.max = self.max.max(o.max);
        self.sum_sq += o.sum_sq;
        self.max_time = self.max_time.max(o.max_time);
        self.count += o.count;
    }
    fn worst(&self) -> f64 {
        self.max.max(self.max_time)
    }
}

struct Builder<'a> {
    model: Model<'a>,
    map: GrazingMap,
    ln_lo: f64,
    ln_hi: f64,
    cache: HashMap<Key, Sample>,
    progress: Option<&'a indicatif::ProgressBar>,
}

impl Builder<'_> {
    fn point(&self, fx: f64, fy: f64) -> (f64, f64) {
        let c = self.map.c_of_x(fx);
        let speed = if fy >= 1.0 { self.ln_hi.exp() } else { (self.ln_lo + (self.ln_hi - self.ln_lo) * fy).exp() };
        (c, speed)
    }

    /// Solve every point not yet in the cache, in parallel, in a fixed order.
    fn ensure(&mut self, points: &[(f64, f64)]) -> Result<()> {
        let mut missing: Vec<(f64, f64)> = points.iter().copied().filter(|&(fx, fy)| !self.cache.contains_key(&key(fx, fy))).collect();
        missing.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        missing.dedup();
        if let Some(bar) = self.progress {
            bar.inc_length(missing.len() as u64);
        }
        let results: Vec<Result<Sample>> = missing
            .par_iter()
            .map(|&(fx, fy)| {
                let (c, speed) = self.point(fx, fy);
                let sample = self.model.sample(c, speed);
                if let Some(bar) = self.progress {
                    bar.inc(1);
                }
                sample
            })
            .collect();
        for (&(fx, fy), r) in missing.iter().zip(results) {
            self.cache.insert(key(fx, fy), r?);
        }
        Ok(())
    }

    fn table(&self, nx: usize, nv: usize, provenance: Provenance) -> Result<RuleTable> {
        let grid = GridSpec {
            grazing: self.map,
            eccentricity: Axis { lo: 0.0, hi: 1.0, count: nx },
            ln_speed: Axis { lo: self.ln_lo, hi: self.ln_hi, count: nv },
            order: ORDER,
        };
        let mut values = Vec::with_capacity(nx * nv);
        let mut eps_n = Vec::with_capacity(nx * nv);
        for j in 0..nv {
            for i in 0..nx {
                let s = self.cache[&key(fraction(i, nx), fraction(j, nv))];
                values.push(s.values);
                eps_n.push(s.eps_n);
            }
        }
        RuleTable::from_parts(provenance, grid, values, eps_n)
    }

    fn errors(&self, table: &RuleTable, points: &[(f64, f64)]) -> Errors {
        let mut errors = Errors::default();
        for &(fx, fy) in points {
            let s = self.cache[&key(fx, fy)];
            let Some(g) = s.velocity else { continue };
            let (c, speed) = self.point(fx, fy);
            let e = eccentricity_of_c(c).max(SMALL_ECCENTRICITY);
            let Lookup::Table(col) = table.lookup(e, speed) else { continue };
            let dv = ((col.velocity[0] - g[0]).powi(2) + (col.velocity[1] - g[1]).powi(2)).sqrt();
            let dt = (col.release_time - s.release_time).abs() / table.scales.time_scale(speed.ln());
            errors.add(dv, dt);
        }
        errors
    }
}

/// k/(n−1) as the exact key fraction.
fn fraction(k: usize, n: usize) -> f64 {
    k as f64 / (n - 1) as f64
}

fn nodes(nx: usize, nv: usize) -> Vec<(f64, f64)> {
    (0..nv).flat_map(|j| (0..nx).map(move |i| (fraction(i, nx), fraction(j, nv)))).collect()
}

/// Edge midpoints along x, along y, and cell centres.
fn midpoints(nx: usize, nv: usize) -> [Vec<(f64, f64)>; 3] {
    let half = |k: usize, n: usize| (2 * k + 1) as f64 / (2 * (n - 1)) as f64;
    let along_x = (0..nv).flat_map(|j| (0..nx - 1).map(move |i| (half(i, nx), fraction(j, nv)))).collect();
    let along_y = (0..nv - 1).flat_map(|j| (0..nx).map(move |i| (fraction(i, nx), half(j, nv)))).collect();
    let centres = (0..nv - 1).flat_map(|j| (0..nx - 1).map(move |i| (half(i, nx), half(j, nv)))).collect();
    [along_x, along_y, centres]
}

/// Build the table of `pair` under `law` (smooth spheres). Deterministic:
/// the same inputs give the same table bit for bit, whatever the number of
/// threads. `progress` counts solver runs.
pub fn build(
    pair: &Pair,
    law: &NormalLaw,
    options: &BuildOptions,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<RuleTable> {
    options.validate()?;
    law.validate()?;
    let scales = LawScales::new(pair, law);
    let model = Model { pair, law, scales, options: &options.solver };
    let map = GrazingMap { b: scales.grazing_scale(options.speed_min) };
    let mut builder = Builder {
        model,
        map,
        ln_lo: options.speed_min.ln(),
        ln_hi: options.speed_max.ln(),
        cache: HashMap::new(),
        progress,
    };
    let (mut nx, mut nv) = options.resolution.unwrap_or((17, 9));
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0x7ab1e);
    loop {
        builder.ensure(&nodes(nx, nv))?;
        let [along_x, along_y, centres] = midpoints(nx, nv);
        let random: Vec<(f64, f64)> =
            (0..options.random_checks).map(|_| (rng.random::<f64>(), rng.random::<f64>())).collect();
        for set in [&along_x, &along_y, &centres, &random] {
            builder.ensure(set)?;
        }
        let draft = builder.table(nx, nv, provenance(pair, law, options, Errors::default(), 0.0))?;
        let ex = builder.errors(&draft, &along_x);
        let ey = builder.errors(&draft, &along_y);
        let mut all = builder.errors(&draft, &centres);
        let exy = all.worst();
        all.merge(ex);
        all.merge(ey);
        all.merge(builder.errors(&draft, &random));
        let target = options.max_error;
        if options.resolution.is_some() || all.worst() <= target {
            let limit_error = low_speed_limit_error(&builder, &draft, nx);
            return builder.table(nx, nv, provenance(pair, law, options, all, limit_error));
        }
        let mut refine_x = ex.worst() > 0.5 * target;
        let mut refine_y = ey.worst() > 0.5 * target;
        if !refine_x && !refine_y {
            refine_x = exy > target && ex.worst() >= ey.worst();
            refine_y = !refine_x;
        }
        let (nx2, nv2) = (if refine_x { 2 * nx - 1 } else { nx }, if refine_y { 2 * nv - 1 } else { nv });
        if nx2 * nv2 > options.max_entries {
            return Err(Error::input(format!(
                "the table cannot reach max-error {target:e} within {} entries (at {nx} x {nv} nodes the error is {:.3e}); \
                 allow a larger error or a narrower speed range",
                options.max_entries,
                all.worst()
            )));
        }
        nx = nx2;
        nv = nv2;
    }
}

/// Max |g*_limit − g*_solver|/v at v = VMIN over the eccentricity nodes.
fn low_speed_limit_error(builder: &Builder, table: &RuleTable, nx: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..nx {
        let s = builder.cache[&key(fraction(i, nx), 0.0)];
        let Some(g) = s.velocity else { continue };
        let (c, speed) = builder.point(fraction(i, nx), 0.0);
        let e = eccentricity_of_c(c).max(SMALL_ECCENTRICITY);
        let c = (1.0 - e * e).sqrt();
        let (eps_star, _, _) = table.scales.low_speed_limit(c, speed);
        let out = rebuild(e, c, 0.0, 0.0, eps_star);
        worst = worst.max(((out.velocity[0] - g[0]).powi(2) + (out.velocity[1] - g[1]).powi(2)).sqrt());
    }
    worst
}

fn provenance(pair: &Pair, law: &NormalLaw, options: &BuildOptions, errors: Errors, limit_error: f64) -> Provenance {
    let record = LawRecord::of(law);
    Provenance {
        program: "edgas".into(),
        program_version: env!("CARGO_PKG_VERSION").into(),
        law: record,
        preset: options.preset.clone(),
        species: SpeciesRecord::of(pair),
        solver_tolerance: options.solver.tolerance,
        solver_max_steps: options.solver.max_steps,
        target_max_error: options.max_error,
        max_error: errors.max,
        rms_error: if errors.count > 0 { (errors.sum_sq / errors.count as f64).sqrt() } else { 0.0 },
        max_time_error: errors.max_time,
        check_points: errors.count,
        low_speed_limit: match record {
            LawRecord::LinearDashpot { .. } => {
                "linear dashpot, v -> 0: phi* = 0, eps* = eps_n = central restitution, tau* = central contact time + damping/stiffness".into()
            }
            LawRecord::Viscoelastic { .. } => {
                "viscoelastic, v -> 0: elastic specular rule, phi* = 0, eps* = eps_n = 1, tau* = elastic Hertz time at the normal speed".into()
            }
        },
        low_speed_limit_error_at_vmin: limit_error,
    }
}
