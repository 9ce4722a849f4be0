//! Building a table: solver runs on the grid in parallel, refined until the
//! off-grid check meets the target error.
//!
//! Each level halves the node spacing along the axes whose edge error
//! exceeds the target (nested grids: every earlier solver run is reused).
//! The check points of a level are, in every cell and on every cell edge,
//! the point where the Lagrange error bound |∏(u − i)| of that cell's stencil
//! peaks (the centre for centred stencils), plus random points from a fixed
//! seed; the table records the max and rms error over them.

use super::grid::{LogLinearAxis, eccentricity_of_half_angle};
use super::limit::LawScales;
use super::rebuild::{normal_restitution_at_release, rebuild, rotation_quantities};
use super::table::{GridSpec, LawRecord, Lookup, ORDERS, Provenance, RuleTable, SpeciesRecord};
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
    /// Target max error of g*/v, in [1e-12, 1e-2].
    pub max_error: f64,
    /// Solver accuracy for every node and check point.
    pub solver: SolverOptions,
    /// Fixed (eccentricity, speed) nodes per binade instead of refinement.
    pub resolution: Option<(usize, usize)>,
    /// Refinement stops with an error beyond this many entries.
    pub max_entries: usize,
    /// Random check points per level (fixed seed).
    pub random_checks: usize,
    /// Material preset recorded in the provenance.
    pub preset: Option<String>,
    /// Stencil width: 4 (cubic) or 6 (quintic).
    pub order: usize,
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
            order: 6,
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
        if !ORDERS.contains(&self.order) {
            return Err(Error::input(format!(
                "order = {} is out of range (allowed: 4, 6)",
                self.order
            )));
        }
        if let Some((nx, nv)) = self.resolution {
            let lo = self.order;
            if !(lo..=4096).contains(&nx) || !(lo..=4096).contains(&nv) {
                return Err(Error::input(format!(
                    "resolution {nx}:{nv} is out of range (allowed: {lo} to 4096 intervals per binade on each axis)"
                )));
            }
        }
        self.solver.validate()
    }
}

/// One solver run at a grid or check point, reduced to what the table needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample {
    /// Tabulated quantities p, q, ε*, τ*/time_unit.
    pub values: [f64; 4],
    pub eps_n: f64,
    /// Solver g*/v and τ* (s); None at the grazing end t = 0 (no collision).
    pub velocity: Option<[f64; 2]>,
    pub release_time: f64,
}

/// The model a table is built for.
pub(crate) struct Model<'a> {
    pub pair: &'a Pair,
    pub law: &'a NormalLaw,
    pub options: &'a SolverOptions,
    pub time_unit: f64,
}

/// The e at which the e = 0 column takes p = sin φ*/e and q = (1 − cos φ*)/e²,
/// which are limits there: p(e) − p(0) = O(e²) = 1e-12 relative.
pub(crate) const SMALL_ECCENTRICITY: f64 = 1e-6;

/// The smallest crossover b of the eccentricity axis (2^-20 ≈ 9.5e-7).
///
/// The solver and the lookup take e as an f64 and form c = √(1 − e²) from
/// it; near grazing e = 1 − c²/2 is spaced by 2^-53, so c is known to
/// ≈ 5.5e-17/c only, and for c ≲ 1.5e-8 the nearest f64 e is 1 (no
/// collision). A node at t = c/(1 + e) is therefore sampled at a slightly
/// different c than its own; its error in g*/v is about |dg*/dc| · 5.5e-17/c.
/// Stiff laws at low speeds have grazing scales s(VMIN) ≪ 1e-6 (k = 1.5e7
/// N/m, R = 0.1 m at 1e-4 m/s: s = 2e-7), for which b = s/2 put the first
/// nodes below that limit. With b ≥ 2^-20 (at most 20 binades) and at least
/// [`MIN_GRAZING_NODE`] between t = 0 and the next node, every node is an
/// f64 e < 1 whose c is exact to 5.5e-17/(2·1.5e-8) ≈ 2e-9 relative or
/// better; the part of the grazing region below b is then interpolated on
/// the linear segment of the axis (its g*/v deviates from the straight pass
/// by O(c), the τ* error there is larger: see `max_time_error`).
pub const MIN_CROSSOVER: f64 = 1.0 / 1_048_576.0;

/// The smallest spacing t of the first eccentricity node next to the
/// grazing end t = 0 (2^-26 ≈ 1.5e-8: e = 1 − 2t² is 4 f64 spacings below 1).
/// Refinement along e stops there.
pub const MIN_GRAZING_NODE: f64 = 1.0 / 67_108_864.0;

/// The eccentricity of grid value t ∈ [0, 1] (e = 1 at t = 0, e = 0 at t = 1).
pub fn eccentricity_of(t: f64) -> f64 {
    eccentricity_of_half_angle(t)
}

impl Model<'_> {
    /// Solve at grid value t ∈ [0, 1] and speed v and reduce.
    pub fn sample(&self, t: f64, speed: f64) -> Result<Sample> {
        let e = eccentricity_of(t);
        if t == 0.0 || e >= 1.0 {
            // Grazing end: no contact; the straight pass is the limit of
            // φ* ≈ 2c → 0, ε* → 1, τ* → 0 (ε_n is extrapolated in `table`).
            // A t > 0 whose e rounds to 1 is no collision either (the
            // lookup refuses e = 1); it can only be a check point in the
            // first cell, never a node (see [`MIN_GRAZING_NODE`]).
            return Ok(Sample {
                values: [0.0, 0.0, 1.0, 0.0],
                eps_n: 1.0,
                velocity: None,
                release_time: 0.0,
            });
        }
        let run = |e: f64| {
            solve(self.pair, self.law, None, speed, e, self.options).map_err(|err| match err {
                // The law cannot collide there (e.g. overlap reaching l): the
                // speed range asked for is the problem.
                Error::Input(m) => Error::input(format!(
                    "table build: no collision at e = {e}, v = {speed} m/s: {m}; lower VMAX"
                )),
                Error::Internal(m) => Error::internal(format!(
                    "table build: solver failed at e = {e}, v = {speed} m/s: {m}"
                )),
            })
        };
        let out = run(e)?;
        let c = (1.0 - e * e).sqrt();
        let (p, q) = if e > 0.0 {
            rotation_quantities(e, out.release_rotation)
        } else {
            rotation_quantities(
                SMALL_ECCENTRICITY,
                run(SMALL_ECCENTRICITY)?.release_rotation,
            )
        };
        let eps_star = normal_restitution_at_release(
            c,
            out.release_rotation,
            out.out_normal,
            out.out_tangential,
        );
        Ok(Sample {
            values: [p, q, eps_star, out.release_time / self.time_unit],
            eps_n: out.eps_n,
            velocity: Some([out.out_normal, out.out_tangential]),
            release_time: out.release_time,
        })
    }
}

/// A point of the grid: node index plus offset (0 or 1/2) on each axis.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point {
    ix: usize,
    ox: f64,
    iy: usize,
    oy: f64,
}

/// Cache key: the point's exact fractions of each axis (nested grids share them).
type Key = (u64, u64);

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
    /// The refinement criterion: the error of g*/v (the stored `max_error`).
    /// The τ* error is measured and recorded but does not drive refinement.
    fn worst(&self) -> f64 {
        self.max
    }
}

/// What a table build reports as it goes, for a progress display; called
/// from the solver threads.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildProgress {
    /// [`super::cache::TableCache::table_for`] found no table and starts
    /// building one for these speeds (m/s), to be saved in this folder.
    Started {
        speeds: (f64, f64),
        cache: std::path::PathBuf,
    },
    /// This many more solver runs are planned.
    Planned(u64),
    /// One more solver run is done.
    Solved,
    /// The table is built.
    Finished,
}

/// A progress callback (any thread may call it).
pub type OnProgress<'a> = &'a (dyn Fn(BuildProgress) + Sync);

struct Builder<'a> {
    model: Model<'a>,
    scales: LawScales,
    x: LogLinearAxis,
    y: LogLinearAxis,
    order: usize,
    cache: HashMap<Key, Sample>,
    progress: Option<OnProgress<'a>>,
}

impl Builder<'_> {
    fn key(&self, p: Point) -> Key {
        let fx = (2.0 * p.ix as f64 + 2.0 * p.ox) / (2 * (self.x.count() - 1)) as f64;
        let fy = (2.0 * p.iy as f64 + 2.0 * p.oy) / (2 * (self.y.count() - 1)) as f64;
        (fx.to_bits(), fy.to_bits())
    }

    /// (t, v) of a point.
    fn at(&self, p: Point) -> (f64, f64) {
        let t = if p.ix == 0 && p.ox == 0.0 {
            0.0
        } else {
            self.x.value(p.ix, p.ox) - self.x.base
        };
        let t = if p.ix + 1 == self.x.count() { 1.0 } else { t };
        let v = if p.iy + 1 == self.y.count() {
            self.y.top()
        } else {
            self.y.value(p.iy, p.oy)
        };
        (t, v)
    }

    /// Solve every point not yet in the cache, in parallel, in a fixed order.
    fn ensure(&mut self, points: &[Point]) -> Result<()> {
        let mut missing: Vec<(Key, (f64, f64))> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for &p in points {
            let k = self.key(p);
            if !self.cache.contains_key(&k) && seen.insert(k) {
                missing.push((k, self.at(p)));
            }
        }
        if let Some(progress) = self.progress {
            progress(BuildProgress::Planned(missing.len() as u64));
        }
        let results: Vec<Result<Sample>> = missing
            .par_iter()
            .map(|&(_, (t, v))| {
                let sample = self.model.sample(t, v);
                if let Some(progress) = self.progress {
                    progress(BuildProgress::Solved);
                }
                sample
            })
            .collect();
        for ((k, _), r) in missing.into_iter().zip(results) {
            self.cache.insert(k, r?);
        }
        Ok(())
    }

    fn grid(&self) -> GridSpec {
        GridSpec {
            eccentricity: self.x,
            speed: self.y,
            order: self.order,
            time_unit: self.model.time_unit,
        }
    }

    fn table(&self, provenance: Provenance) -> Result<RuleTable> {
        let (nx, nv) = (self.x.count(), self.y.count());
        let mut values = Vec::with_capacity(nx * nv);
        let mut eps_n = Vec::with_capacity(nx * nv);
        for iy in 0..nv {
            let row_start = eps_n.len();
            for ix in 0..nx {
                let s = self.cache[&self.key(Point {
                    ix,
                    ox: 0.0,
                    iy,
                    oy: 0.0,
                })];
                if ix > 0 && s.velocity.is_none() {
                    return Err(Error::internal(format!(
                        "table build: eccentricity node {ix} rounds to e = 1 (grid finer than {MIN_GRAZING_NODE:e} at grazing)"
                    )));
                }
                values.push(s.values);
                eps_n.push(s.eps_n);
            }
            // ε_n at grazing (t = 0) has no closed-form limit (the contact ends
            // compressed): quadratic extrapolation from the next three nodes,
            // which are equally spaced in t.
            let f = &eps_n[row_start..];
            let limit = 3.0 * f[1] - 3.0 * f[2] + f[3];
            eps_n[row_start] = limit;
        }
        RuleTable::from_parts(provenance, self.grid(), values, eps_n)
    }

    fn errors(&self, table: &RuleTable, points: &[Point]) -> Errors {
        let mut errors = Errors::default();
        for &p in points {
            let s = self.cache[&self.key(p)];
            let Some(g) = s.velocity else { continue };
            let (t, v) = self.at(p);
            let Lookup::Table(col) = table.lookup(eccentricity_of(t), v) else {
                continue;
            };
            let dv = ((col.velocity[0] - g[0]).powi(2) + (col.velocity[1] - g[1]).powi(2)).sqrt();
            let dt = (col.release_time - s.release_time).abs() / self.scales.time_scale(v.ln());
            errors.add(dv, dt);
        }
        errors
    }

    fn nodes(&self) -> Vec<Point> {
        let (nx, nv) = (self.x.count(), self.y.count());
        (0..nv)
            .flat_map(|iy| {
                (0..nx).map(move |ix| Point {
                    ix,
                    ox: 0.0,
                    iy,
                    oy: 0.0,
                })
            })
            .collect()
    }

    /// Per cell, the offset in the cell where the interpolation error bound
    /// |∏_i (u − i)| of the cell's stencil peaks (0.5 for centred stencils,
    /// towards the outer node for the one-sided ones at binade ends).
    fn worst_offsets(&self, axis: &LogLinearAxis) -> Vec<f64> {
        let p = self.order;
        let m = axis.per_binade;
        let peak: Vec<f64> = (0..p - 1)
            .map(|pos| {
                let bound = |u: f64| (0..p).map(|i| (u - i as f64).abs()).product::<f64>();
                (1..1000)
                    .map(|k| k as f64 / 1000.0)
                    .max_by(|a, b| bound(pos as f64 + a).total_cmp(&bound(pos as f64 + b)))
                    .unwrap_or(0.5)
            })
            .collect();
        (0..axis.count() - 1)
            .map(|cell| {
                let j = cell % m;
                let start = j.saturating_sub(p / 2 - 1).min(m + 1 - p);
                peak[j - start]
            })
            .collect()
    }

    /// Check points at the error peaks: along x (on speed nodes), along y
    /// (on eccentricity nodes), and inside every cell.
    fn midpoints(&self) -> [Vec<Point>; 3] {
        let (nx, nv) = (self.x.count(), self.y.count());
        let (wx, wy) = (self.worst_offsets(&self.x), self.worst_offsets(&self.y));
        let along_x = (0..nv).flat_map(|iy| (0..nx - 1).map(move |ix| (ix, iy)));
        let along_x = along_x
            .map(|(ix, iy)| Point {
                ix,
                ox: wx[ix],
                iy,
                oy: 0.0,
            })
            .collect();
        let along_y = (0..nv - 1).flat_map(|iy| (0..nx).map(move |ix| (ix, iy)));
        let along_y = along_y
            .map(|(ix, iy)| Point {
                ix,
                ox: 0.0,
                iy,
                oy: wy[iy],
            })
            .collect();
        let centres = (0..nv - 1).flat_map(|iy| (0..nx - 1).map(move |ix| (ix, iy)));
        let centres = centres
            .map(|(ix, iy)| Point {
                ix,
                ox: wx[ix],
                iy,
                oy: wy[iy],
            })
            .collect();
        [along_x, along_y, centres]
    }

    /// Max |g*_limit − g*_solver|/v at the lowest speed node over the e nodes.
    fn low_speed_limit_error(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for ix in 0..self.x.count() {
            let p = Point {
                ix,
                ox: 0.0,
                iy: 0,
                oy: 0.0,
            };
            let Some(g) = self.cache[&self.key(p)].velocity else {
                continue;
            };
            let (t, v) = self.at(p);
            let e = eccentricity_of(t);
            let c = (1.0 - e * e).sqrt();
            let (eps_star, _, _) = self.scales.low_speed_limit(c, v);
            let out = rebuild(e, c, 0.0, 0.0, eps_star);
            worst = worst
                .max(((out.velocity[0] - g[0]).powi(2) + (out.velocity[1] - g[1]).powi(2)).sqrt());
        }
        worst
    }
}

/// Number of binades K with 2^K ≥ ratio (at least 1).
fn binades_for(ratio: f64) -> u32 {
    (ratio.log2().ceil().max(1.0)) as u32
}

/// Build the table of `pair` under `law` (smooth spheres). Deterministic:
/// the same inputs give the same table bit for bit, whatever the number of
/// threads. `progress` hears of the solver runs planned and done.
pub fn build(
    pair: &Pair,
    law: &NormalLaw,
    options: &BuildOptions,
    progress: Option<OnProgress>,
) -> Result<RuleTable> {
    options.validate()?;
    law.validate()?;
    let scales = LawScales::new(pair, law);
    // Speed axis: K binades ending at VMAX, starting at or below VMIN.
    let ky = binades_for(options.speed_max / options.speed_min);
    let speed_base = options.speed_max / 2f64.powi(ky as i32);
    // Eccentricity axis: crossover b ≤ s(base)/2 with (1 + b) = b·2^K, but
    // not below [`MIN_CROSSOVER`] (the grazing variable must stay
    // representable by the f64 e the solver and the lookup take).
    let wanted = (0.5 * scales.grazing_scale(speed_base)).max(MIN_CROSSOVER);
    // At most 20 binades: b = 1/(2^K − 1) ≥ 2^-20 = MIN_CROSSOVER.
    let kx = binades_for(1.0 + 1.0 / wanted).min(20);
    let b = 1.0 / (2f64.powi(kx as i32) - 1.0);
    let time_unit = scales.time_scale(options.speed_max.ln());
    let model = Model {
        pair,
        law,
        options: &options.solver,
        time_unit,
    };
    let start = if options.order == 4 { 4 } else { 8 };
    let (mx, my) = options.resolution.unwrap_or((start, start));
    if b / (mx as f64) < MIN_GRAZING_NODE {
        return Err(Error::input(format!(
            "resolution {mx} intervals per binade along e is too fine for this law and VMIN: \
             the first node next to grazing would be t = {:e} < {MIN_GRAZING_NODE:e}, where e rounds to 1 \
             (allowed here: at most {} intervals)",
            b / mx as f64,
            (b / MIN_GRAZING_NODE).floor()
        )));
    }
    let mut builder = Builder {
        model,
        scales,
        x: LogLinearAxis {
            base: b,
            binades: kx,
            per_binade: mx,
        },
        y: LogLinearAxis {
            base: speed_base,
            binades: ky,
            per_binade: my,
        },
        order: options.order,
        cache: HashMap::new(),
        progress,
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0x7ab1e);
    loop {
        let nodes = builder.nodes();
        builder.ensure(&nodes)?;
        let [along_x, along_y, centres] = builder.midpoints();
        let (nx, nv) = (builder.x.count(), builder.y.count());
        let random: Vec<Point> = (0..options.random_checks)
            .map(|_| Point {
                ix: rng.random_range(0..nx - 1),
                ox: rng.random::<f64>(),
                iy: rng.random_range(0..nv - 1),
                oy: rng.random::<f64>(),
            })
            .collect();
        let target = options.max_error;
        // A level that fails is recognised on every 4th row / column of its
        // check points (cheaper); a level is accepted, and its error figure
        // recorded, only on all of them.
        let strided = |set: &[Point], by_x: bool, by_y: bool| -> Vec<Point> {
            let keep =
                |p: &Point| (!by_x || p.ix.is_multiple_of(4)) && (!by_y || p.iy.is_multiple_of(4));
            set.iter().copied().filter(keep).collect()
        };
        let mut full = options.resolution.is_some();
        let (ex, ey, exy, all, draft) = loop {
            let (sx, sy, sc) = if full {
                (along_x.clone(), along_y.clone(), centres.clone())
            } else {
                (
                    strided(&along_x, false, true),
                    strided(&along_y, true, false),
                    strided(&centres, true, true),
                )
            };
            for set in [&sx, &sy, &sc, &random] {
                builder.ensure(set)?;
            }
            let draft = builder.table(provenance(pair, law, options, Errors::default(), 0.0))?;
            let ex = builder.errors(&draft, &sx);
            let ey = builder.errors(&draft, &sy);
            let mut all = builder.errors(&draft, &sc);
            let exy = all.worst();
            all.merge(ex);
            all.merge(ey);
            all.merge(builder.errors(&draft, &random));
            if full || all.worst() > target {
                break (ex, ey, exy, all, draft);
            }
            full = true;
        };
        drop(draft);
        if options.resolution.is_some() || all.worst() <= target {
            let limit_error = builder.low_speed_limit_error();
            return builder.table(provenance(pair, law, options, all, limit_error));
        }
        // Along e, no finer than MIN_GRAZING_NODE next to the grazing end.
        let x_refinable = builder.x.base / (2 * builder.x.per_binade) as f64 >= MIN_GRAZING_NODE;
        let mut refine_x = ex.worst() > 0.5 * target && x_refinable;
        let mut refine_y = ey.worst() > 0.5 * target;
        if !refine_x && !refine_y {
            refine_x = exy > target && ex.worst() >= ey.worst() && x_refinable;
            refine_y = !refine_x;
        }
        let mx = if refine_x {
            2 * builder.x.per_binade
        } else {
            builder.x.per_binade
        };
        let my = if refine_y {
            2 * builder.y.per_binade
        } else {
            builder.y.per_binade
        };
        let entries = (kx as usize * mx + 1) * (ky as usize * my + 1);
        if entries > options.max_entries {
            return Err(Error::input(format!(
                "the table cannot reach max-error {target:e} within {} entries (at {} x {} nodes the error is {:.3e}); \
                 allow a larger error or a narrower speed range",
                options.max_entries,
                nx,
                nv,
                all.worst()
            )));
        }
        builder.x.per_binade = mx;
        builder.y.per_binade = my;
    }
}

fn provenance(
    pair: &Pair,
    law: &NormalLaw,
    options: &BuildOptions,
    errors: Errors,
    limit_error: f64,
) -> Provenance {
    let record = LawRecord::of(law);
    Provenance {
        program: "edgas".into(),
        program_version: env!("CARGO_PKG_VERSION").into(),
        law: record,
        preset: options.preset.clone(),
        species: SpeciesRecord::of(pair),
        requested_speeds: [options.speed_min, options.speed_max],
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
