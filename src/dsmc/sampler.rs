//! The DSMC sampler: N equal smooth spheres, velocities only (one aligned
//! slot per particle), homogeneous, molecular chaos (docs/dsmc.md).
//!
//! Pair selection: candidate pairs are drawn uniformly and accepted with
//! probability |g|/g_max (Bird's no-time-counter scheme with a strict
//! majorant). g_max = 2 max_k |v_k − V| (V the conserved centre-of-mass
//! velocity) bounds every |v_i − v_j| by the triangle inequality, and is
//! raised at once when a collision makes a particle faster than the
//! bound, so the acceptance is exact and the selection unbiased. The
//! bound is recomputed from all particles every N collisions (a cooling
//! gas slows down; a stale, too large bound costs only rejections).
//!
//! Speed: a particle is one 32-byte slot (one cache line, not three), and
//! candidate pairs are drawn LOOKAHEAD candidates ahead with their slots
//! prefetched, which hides the random access into N × 32 bytes. (An exact
//! speed-class majorant with acceptance ≈ 0.62 instead of 0.21 is slower:
//! keeping the classes and their prefix sums costs more than the rejected
//! candidates; BENCHMARKS.md, "Tried and not kept".)
//! Per candidate: one 64-bit draw gives both partners (two 32-bit halves,
//! exact Lemire reduction) and a second the acceptance uniform, compared
//! as (U g_max)² with g² (no square root). Per collision: one impact
//! point uniform in the unit disc gives e and the azimuth together
//! (`impact_point`); the bookkeeping is the energy sum, the
//! eccentricity histogram and the bound check. Random numbers come from
//! [`Lehmer64`] (see src/dsmc/generator.rs for why not rand_pcg here).
//!
//! Time: each candidate advances time by 1/Λ with
//! Λ = (N(N−1)/2) π σ² g2 g_max / V, so that the collision rate per pair is
//! π σ² g2 |g| / V: the Enskog collision frequency per particle
//! ν = 4√π g2 n σ² √(T/m) at a Maxwellian (theory::gas), with n = (N−1)/V
//! partners per particle as in a periodic box of N spheres.

use glam::DVec3;

use super::generator::Lehmer64;
use super::kernel::velocity_change_at_impact;

/// A collision rule as DSMC sees it: the outgoing relative velocity
/// (g'·n0/v, g'·t0/v) for eccentricity `e` and impact speed `v` (m/s).
pub trait DsmcRule {
    fn outgoing(&mut self, e: f64, v: f64) -> [f64; 2];
}

impl<F: FnMut(f64, f64) -> [f64; 2]> DsmcRule for F {
    #[inline(always)]
    fn outgoing(&mut self, e: f64, v: f64) -> [f64; 2] {
        self(e, v)
    }
}

/// What fixes the collision rate: sphere diameter σ (m), mass m (kg),
/// volume V (m³) and pair correlation at contact g2 (1 = Boltzmann).
#[derive(Clone, Copy, Debug)]
pub struct DsmcGeometry {
    pub sigma: f64,
    pub mass: f64,
    pub volume: f64,
    pub g2: f64,
}

/// Counters of a DSMC run.
#[derive(Clone, Copy, Debug, Default)]
pub struct DsmcCounters {
    /// accepted collisions.
    pub collisions: u64,
    /// candidate pairs drawn.
    pub candidates: u64,
    /// kinetic energy dissipated, summed over collisions, J.
    pub energy_dissipated: f64,
    /// collisions by eccentricity, 20 equal bins on [0, 1).
    pub eccentricity_histogram: [u64; 20],
}

/// One particle's velocity (m/s) in a 32-byte aligned slot, so that a
/// candidate pair costs two cache lines, not six (struct of arrays puts
/// vx, vy, vz of one particle in three lines). The fourth component is
/// padding.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct Slot([f64; 4]);

/// Candidate pairs are drawn this many candidates ahead of their use and
/// their slots prefetched.
const LOOKAHEAD: usize = 16;

/// Hint the cache to fetch the line holding `slot` (no effect on results;
/// the address is not dereferenced, so it needs no bounds check).
#[inline(always)]
fn prefetch(slot: *const Slot) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: SSE is part of the x86_64 baseline and a prefetch never
        // faults, whatever the address.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(slot.cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = slot;
}

/// The DSMC state.
pub struct Dsmc {
    /// velocities, m/s.
    v: Vec<Slot>,
    mass: f64,
    /// centre-of-mass velocity (conserved), m/s.
    centre: [f64; 3],
    /// (N(N−1)/2) π σ² g2 / V: candidates per s per (m/s) of g_max.
    rate_per_speed: f64,
    /// max_k |v_k − V|² (m²/s²), a strict bound.
    max_peculiar_sq: f64,
    /// 2 √max_peculiar_sq (1 + 1e-12), m/s.
    g_max: f64,
    /// simulated time, s.
    pub time: f64,
    pub counters: DsmcCounters,
    rng: Lehmer64,
    /// the next LOOKAHEAD candidate pairs, drawn in order: uniform pairs do
    /// not depend on the state, so drawing them early changes nothing but
    /// the memory latency; `next` is the oldest.
    ahead: [(u32, u32); LOOKAHEAD],
    next: usize,
}

/// 2⁻⁵³: a uniform in [0, 1) is the top 53 bits of a draw times this.
const UNIT_53: f64 = 1.0 / (1u64 << 53) as f64;

/// Uniform integer in [0, n) (n ≥ 1) from the 32 random bits `x`, exactly:
/// Lemire's multiply-shift, (x·n) >> 32, with his rejection of the
/// 2³² mod n values of x that would make some results more likely than
/// others (D. Lemire, "Fast random integer generation in an interval",
/// ACM TOMACS 29 (2019) 3). The rejection test costs a compare; the
/// remainder and a fresh draw happen with probability below n / 2³².
#[inline(always)]
fn index_below(rng: &mut Lehmer64, x: u32, n: u32) -> u32 {
    let mut m = x as u64 * n as u64;
    if (m as u32) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u32) < threshold {
            m = (rng.next_u64() >> 32) * n as u64;
        }
    }
    (m >> 32) as u32
}

/// A uniform pair i ≠ j of `n` ≥ 2 particles (n < 2³²) from one 64-bit
/// draw: i from its high 32 bits, j from its low 32 bits.
#[inline(always)]
fn uniform_pair(rng: &mut Lehmer64, n: u32) -> (u32, u32) {
    let bits = rng.next_u64();
    let i = index_below(rng, (bits >> 32) as u32, n);
    let mut j = index_below(rng, bits as u32, n - 1);
    if j >= i {
        j += 1;
    }
    (i, j)
}

/// |v − V|² of one slot (m²/s²), V = `centre`.
#[inline(always)]
fn peculiar_sq(slot: &Slot, centre: [f64; 3]) -> f64 {
    let v = &slot.0;
    let c = [v[0] - centre[0], v[1] - centre[1], v[2] - centre[2]];
    c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
}

/// The strict majorant 2 max_k |v_k − V| (1 + 1e-12) (m/s) of every
/// relative speed, from max_k |v_k − V|² (m²/s²).
#[inline(always)]
fn majorant(max_peculiar_sq: f64) -> f64 {
    2.0 * max_peculiar_sq.sqrt() * (1.0 + 1e-12)
}

/// The impact point p = e (cos ψ, sin ψ) of a collision and its
/// eccentricity e = |p|: p uniform in the unit disc, by rejection from the
/// square (acceptance π/4), both coordinates from one 64-bit draw (32 bits
/// each, on the grid (k + ½) 2⁻³¹, so p ≠ 0). A point uniform in the disc
/// has P(|p| < e) = e², i.e. dp/de = 2e (molecular chaos in 3-D), and a
/// uniform azimuth ψ independent of e: one draw and one square root give
/// both, with no trigonometry and no normalisation.
#[inline(always)]
fn impact_point(rng: &mut Lehmer64) -> ([f64; 2], f64) {
    const SCALE: f64 = 1.0 / (1u64 << 31) as f64;
    loop {
        let bits = rng.next_u64();
        let x = ((bits >> 32) as u32 as i32 as f64 + 0.5) * SCALE;
        let y = (bits as u32 as i32 as f64 + 0.5) * SCALE;
        let r_sq = x * x + y * y;
        if r_sq < 1.0 {
            return ([x, y], r_sq.sqrt());
        }
    }
}

impl Dsmc {
    /// A sampler for `velocities` (m/s, at least two particles, fewer than
    /// 2³²), seeded.
    pub fn new(velocities: &[DVec3], geometry: DsmcGeometry, seed: u64) -> Self {
        let n = velocities.len();
        assert!(n < u32::MAX as usize, "DSMC particle count below 2^32");
        let mut centre = DVec3::ZERO;
        for v in velocities {
            centre += *v;
        }
        centre /= n.max(1) as f64;
        let pairs = n as f64 * (n as f64 - 1.0) / 2.0;
        let mut dsmc = Dsmc {
            v: velocities
                .iter()
                .map(|v| Slot([v.x, v.y, v.z, 0.0]))
                .collect(),
            mass: geometry.mass,
            centre: centre.to_array(),
            rate_per_speed: pairs
                * std::f64::consts::PI
                * geometry.sigma
                * geometry.sigma
                * geometry.g2
                / geometry.volume,
            max_peculiar_sq: 0.0,
            g_max: 0.0,
            time: 0.0,
            counters: DsmcCounters::default(),
            rng: Lehmer64::seed_from_u64(seed),
            ahead: [(0, 0); LOOKAHEAD],
            next: 0,
        };
        if n >= 2 {
            for k in 0..LOOKAHEAD {
                dsmc.ahead[k] = uniform_pair(&mut dsmc.rng, n as u32);
            }
        }
        dsmc.rescan_bound();
        dsmc
    }

    pub fn len(&self) -> usize {
        self.v.len()
    }

    pub fn is_empty(&self) -> bool {
        self.v.is_empty()
    }

    /// Velocities, m/s.
    pub fn velocities(&self) -> Vec<DVec3> {
        self.v
            .iter()
            .map(|s| DVec3::new(s.0[0], s.0[1], s.0[2]))
            .collect()
    }

    /// Bytes kept per particle (one 32-byte velocity slot).
    pub fn bytes_per_particle(&self) -> f64 {
        std::mem::size_of::<Slot>() as f64
    }

    /// Recompute the majorant from all particles.
    fn rescan_bound(&mut self) {
        let m = self
            .v
            .iter()
            .map(|s| peculiar_sq(s, self.centre))
            .fold(0.0, f64::max);
        self.max_peculiar_sq = m;
        self.g_max = majorant(m);
    }

    /// Run until `collisions_target` collisions in total or simulated time
    /// `time_limit` (s), whichever comes first. Returns at once if no
    /// collision can happen (fewer than two particles or all at rest
    /// relative to each other): then time jumps to `time_limit` if finite.
    pub fn advance<R: DsmcRule>(&mut self, rule: &mut R, collisions_target: u64, time_limit: f64) {
        let n = self.len() as u64;
        if n < 2 || self.g_max <= 0.0 || self.rate_per_speed <= 0.0 {
            if time_limit.is_finite() {
                self.time = self.time.max(time_limit);
            }
            return;
        }
        let n32 = n as u32;
        let quarter_mass = 0.25 * self.mass;
        let centre = self.centre;
        let rate_per_speed = self.rate_per_speed;
        // The hot state lives in locals (registers) during the loop and is
        // written back once at the end.
        let mut rng = self.rng.clone();
        let mut time = self.time;
        let mut candidates = self.counters.candidates;
        let mut collisions = self.counters.collisions;
        let mut energy_dissipated = self.counters.energy_dissipated;
        let mut histogram = self.counters.eccentricity_histogram;
        let mut next = self.next;
        let mut ahead = self.ahead;
        let mut max_sq = self.max_peculiar_sq;
        let mut g_max = self.g_max;
        let mut dt = 1.0 / (rate_per_speed * g_max);
        // g_max 2⁻⁵³: the acceptance threshold U g_max from the 53 bits of
        // U in one multiplication (by a power of two: exact).
        let mut threshold_scale = g_max * UNIT_53;
        let slots = &mut self.v[..];
        // The bound is rescanned after every collision whose count is a
        // multiple of N; this counts down to the next one.
        let mut until_rescan = n - collisions % n;
        while collisions < collisions_target {
            if time + dt > time_limit {
                time = time_limit;
                break;
            }
            time += dt;
            candidates += 1;
            let (i, j) = ahead[next % LOOKAHEAD];
            let fresh = uniform_pair(&mut rng, n32);
            prefetch(slots.as_ptr().wrapping_add(fresh.0 as usize));
            prefetch(slots.as_ptr().wrapping_add(fresh.1 as usize));
            ahead[next % LOOKAHEAD] = fresh;
            next = (next + 1) % LOOKAHEAD;
            let (i, j) = (i as usize, j as usize);
            debug_assert!(i < slots.len() && j < slots.len() && i != j);
            // SAFETY: i ≠ j < n = slots.len() by construction
            // (uniform_pair(n)).
            let (a, b) = unsafe { (slots.get_unchecked(i).0, slots.get_unchecked(j).0) };
            let g = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let g_sq = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
            let threshold = (rng.next_u64() >> 11) as f64 * threshold_scale;
            if threshold * threshold >= g_sq {
                continue;
            }
            let speed = g_sq.sqrt();
            let (impact, e) = impact_point(&mut rng);
            let out = rule.outgoing(e, speed);
            let dv = velocity_change_at_impact(g, speed, impact, e, out);
            let new_a = Slot([a[0] - dv[0], a[1] - dv[1], a[2] - dv[2], 0.0]);
            let new_b = Slot([b[0] + dv[0], b[1] + dv[1], b[2] + dv[2], 0.0]);
            // SAFETY: as for the loads above.
            unsafe {
                *slots.get_unchecked_mut(i) = new_a;
                *slots.get_unchecked_mut(j) = new_b;
            }
            energy_dissipated += quarter_mass * g_sq * (1.0 - out[0] * out[0] - out[1] * out[1]);
            // SAFETY: 0 < e < 1 (impact_point), so 20 e is finite and in
            // range.
            let bin: u32 = unsafe { (e * 20.0).to_int_unchecked() };
            histogram[(bin as usize).min(19)] += 1;
            collisions += 1;
            let (pa, pb) = (peculiar_sq(&new_a, centre), peculiar_sq(&new_b, centre));
            if pa > max_sq || pb > max_sq {
                max_sq = if pa > pb { pa } else { pb };
                g_max = majorant(max_sq);
                threshold_scale = g_max * UNIT_53;
                dt = 1.0 / (rate_per_speed * g_max);
            }
            until_rescan -= 1;
            if until_rescan == 0 {
                until_rescan = n;
                max_sq = slots
                    .iter()
                    .map(|s| peculiar_sq(s, centre))
                    .fold(0.0, f64::max);
                g_max = majorant(max_sq);
                threshold_scale = g_max * UNIT_53;
                dt = 1.0 / (rate_per_speed * g_max);
            }
        }
        self.rng = rng;
        self.time = time;
        self.counters.candidates = candidates;
        self.counters.collisions = collisions;
        self.counters.energy_dissipated = energy_dissipated;
        self.counters.eccentricity_histogram = histogram;
        self.next = next;
        self.ahead = ahead;
        self.max_peculiar_sq = max_sq;
        self.g_max = g_max;
    }
}
