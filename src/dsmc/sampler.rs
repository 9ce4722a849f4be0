//! The DSMC sampler: N equal smooth spheres, velocities only (one aligned
//! slot per particle), homogeneous, molecular chaos (DESIGN.md §1).
//!
//! Pair selection (exact, no-time-counter with a tight majorant): every
//! particle sits in a speed class k = ⌊|v − V|/w⌋ (V the conserved
//! centre-of-mass velocity, w the class width) with bound
//! B_k = (k + 1) w ≥ |v − V|, so that |v_i − v_j| ≤ B_i + B_j by the
//! triangle inequality. A candidate is an ordered pair (i, j): i drawn with
//! probability B_i / Σ B (class ∝ n_k (k + 1), then a uniform member),
//! j uniform over all N particles (i = j is rejected). An unordered pair
//! is proposed with probability (B_i + B_j)/(N Σ B) and accepted with
//! |g|/(B_i + B_j), so every pair collides at a rate ∝ |g|, as with the
//! strict majorant 2 max|v − V| of uniform pairs, but with an acceptance
//! of ⟨|g|⟩/(2⟨B⟩) ≈ 0.6 at a Maxwellian (√2/2 for exact bounds) instead
//! of ≈ 0.2. After a collision both partners move to the class of their
//! new speed (bounds stay exact and tight); a particle faster than the
//! top class, or a gas cooled below 10/14 of the width's reference,
//! rebuilds the classes from all particles.
//!
//! Time: each candidate advances time by 1/Λ with
//! Λ = (π σ² g2 / V) N Σ_i B_i, so that the collision rate per pair is
//! π σ² g2 |g| / V: the Enskog collision frequency per particle
//! ν = 4√π g2 n σ² √(T/m) at a Maxwellian (theory::gas), with n = (N−1)/V
//! partners per particle as in a periodic box of N spheres.
//!
//! Speed: a particle is one 32-byte slot (one cache line); the random
//! words of each candidate are drawn LOOKAHEAD candidates ahead and the
//! slots they point to in the current state are prefetched (the pair is
//! located again at use, so a class change in between costs only a cache
//! miss, never exactness).

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::kernel::velocity_change;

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
    /// times the speed classes were rebuilt.
    pub rebuilds: u64,
}

/// One particle's velocity (m/s) in a 32-byte aligned slot, so that a
/// particle is one cache line, not three (struct of arrays would put vx,
/// vy, vz in three lines). The fourth component is padding.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct Slot([f64; 4]);

/// Number of speed classes.
const CLASSES: usize = 16;
/// Classes left empty above the fastest particle when the classes are
/// rebuilt, so that a particle sped up by a collision rarely forces a
/// rebuild.
const HEADROOM: usize = 2;
/// The classes are rebuilt when the fastest particle has fallen below
/// this class (its speed to below 10/14 of the width's reference).
const LOW_WATER: usize = 10;
/// 0, 1, …, CLASSES − 1.
const CLASS_INDEX: [i32; CLASSES] = {
    let mut index = [0; CLASSES];
    let mut k = 0;
    while k < CLASSES {
        index[k] = k as i32;
        k += 1;
    }
    index
};
/// Candidates whose addresses are computed (and prefetched) ahead of use
/// (a power of two).
const LOOKAHEAD: usize = 8;
/// Relative margin on the class bounds B_k = (k + 1) w (1 + MARGIN), far
/// above the rounding error of |v − V|, |g| and the class index, so that
/// |g| ≤ B_a + B_b holds for every pair despite rounding.
const MARGIN: f64 = 1e-9;

/// Hint the cache to fetch the line holding `slot` (no effect on results).
#[inline(always)]
fn prefetch(slot: &Slot) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: SSE is part of the x86_64 baseline; a prefetch never
        // faults and the pointer comes from a live reference.
        unsafe { _mm_prefetch::<_MM_HINT_T0>((slot as *const Slot).cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = slot;
}

/// Raw random words of one candidate pair: class draw and member draw of
/// the first (speed-weighted) particle, then of the second (uniform) one.
type Draws = [u64; 4];

/// The DSMC state.
pub struct Dsmc {
    /// velocities by speed class: class k holds the particles with
    /// k w ≤ |v − V| < (k + 1) w, in no particular order.
    classes: Vec<Vec<Slot>>,
    /// class width w, m/s (0 when all particles move with V).
    width: f64,
    /// inclusive prefix sums of n_k (k + 1) (class weights in units of w),
    /// [`biased`].
    weight_prefix: [i32; CLASSES],
    /// inclusive prefix sums of n_k, [`biased`].
    count_prefix: [i32; CLASSES],
    particles: usize,
    mass: f64,
    /// centre-of-mass velocity (conserved), m/s.
    centre: [f64; 3],
    /// π σ² g2 / V: collision rate of one pair per unit |g|, 1/m.
    rate_per_pair_speed: f64,
    /// simulated time, s.
    pub time: f64,
    pub counters: DsmcCounters,
    rng: Pcg64Mcg,
    /// the random words of the next LOOKAHEAD candidates, in order;
    /// `next` is the oldest. Words are state-independent, so drawing them
    /// early changes nothing; the addresses are recomputed at use.
    ahead: [Draws; LOOKAHEAD],
    next: usize,
}

#[inline(always)]
fn uniform(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A raw 64-bit word mapped to [0, n) by a 64×64 → 128-bit multiply
/// (Lemire); the bias is below n / 2⁶⁴.
#[inline(always)]
fn below(word: u64, n: u64) -> u64 {
    ((word as u128 * n as u128) >> 64) as u64
}

/// A u32 as an i32 shifted by −2³¹: signed comparison of biased values is
/// unsigned comparison of the originals, and wrapping sums commute with
/// the bias, so prefix sums up to 2³² − 1 use the SIMD signed compares.
#[inline(always)]
fn biased(x: u32) -> i32 {
    (x ^ 0x8000_0000) as i32
}

/// Number of entries of the inclusive prefix sums `prefix` (biased) that
/// are ≤ `r`: the class in which the point r ∈ [0, total) falls.
#[inline(always)]
fn class_of(prefix: &[i32; CLASSES], r: u32) -> usize {
    let r = biased(r);
    prefix.iter().filter(|&&p| p <= r).count()
}

impl Dsmc {
    /// A sampler for `velocities` (m/s, at most 10⁸ particles), seeded.
    pub fn new(velocities: &[DVec3], geometry: DsmcGeometry, seed: u64) -> Self {
        let n = velocities.len();
        assert!(
            n as u64 * CLASSES as u64 <= u32::MAX as u64,
            "DSMC supports at most 2^32 / CLASSES particles"
        );
        let mut centre = DVec3::ZERO;
        for v in velocities {
            centre += *v;
        }
        centre /= n.max(1) as f64;
        let mut dsmc = Dsmc {
            classes: vec![Vec::new(); CLASSES],
            width: 0.0,
            weight_prefix: [0; CLASSES],
            count_prefix: [0; CLASSES],
            particles: n,
            mass: geometry.mass,
            centre: centre.to_array(),
            rate_per_pair_speed: std::f64::consts::PI
                * geometry.sigma
                * geometry.sigma
                * geometry.g2
                / geometry.volume,
            time: 0.0,
            counters: DsmcCounters::default(),
            rng: Pcg64Mcg::seed_from_u64(seed),
            ahead: [[0; 4]; LOOKAHEAD],
            next: 0,
        };
        dsmc.classes[0] = velocities
            .iter()
            .map(|v| Slot([v.x, v.y, v.z, 0.0]))
            .collect();
        dsmc.rebuild();
        for k in 0..LOOKAHEAD {
            dsmc.ahead[k] = dsmc.draw();
        }
        dsmc
    }

    pub fn len(&self) -> usize {
        self.particles
    }

    pub fn is_empty(&self) -> bool {
        self.particles == 0
    }

    /// Velocities, m/s (particles are exchangeable in DSMC: the order is
    /// that of the speed classes, not the initial one).
    pub fn velocities(&self) -> Vec<DVec3> {
        self.classes
            .iter()
            .flatten()
            .map(|s| DVec3::new(s.0[0], s.0[1], s.0[2]))
            .collect()
    }

    /// Bytes kept per particle (one 32-byte velocity slot).
    pub fn bytes_per_particle(&self) -> f64 {
        std::mem::size_of::<Slot>() as f64
    }

    /// Speed |v − V| of a velocity, m/s.
    #[inline(always)]
    fn peculiar_speed(&self, v: &[f64; 4]) -> f64 {
        let c = [
            v[0] - self.centre[0],
            v[1] - self.centre[1],
            v[2] - self.centre[2],
        ];
        (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
    }

    /// Class of a peculiar speed (may be ≥ CLASSES: then a rebuild is due).
    #[inline(always)]
    fn class_index(&self, speed: f64, inv_width: f64) -> usize {
        (speed * inv_width) as usize
    }

    /// Re-sort all particles into classes whose width puts the fastest
    /// particle in class CLASSES − HEADROOM − 1.
    fn rebuild(&mut self) {
        self.counters.rebuilds += 1;
        let mut all: Vec<Slot> = Vec::with_capacity(self.particles);
        for class in &mut self.classes {
            all.append(class);
        }
        let fastest = all
            .iter()
            .map(|s| self.peculiar_speed(&s.0))
            .fold(0.0, f64::max);
        self.width = fastest * (1.0 + MARGIN) / (CLASSES - HEADROOM) as f64;
        let inv_width = if self.width > 0.0 {
            1.0 / self.width
        } else {
            0.0
        };
        for slot in all {
            let k = self.class_index(self.peculiar_speed(&slot.0), inv_width);
            self.classes[k.min(CLASSES - 1)].push(slot);
        }
        let (mut weight, mut count) = (0u32, 0u32);
        for k in 0..CLASSES {
            let n_k = self.classes[k].len() as u32;
            count += n_k;
            weight += n_k * (k as u32 + 1);
            self.count_prefix[k] = biased(count);
            self.weight_prefix[k] = biased(weight);
        }
    }

    /// Whether every particle is below class LOW_WATER, i.e. the gas has
    /// cooled so much that rescaled classes would be markedly tighter.
    #[inline(always)]
    fn classes_too_wide(&self) -> bool {
        self.count_prefix[LOW_WATER - 1] == biased(self.particles as u32)
    }

    /// Total weight Σ_k n_k (k + 1).
    #[inline(always)]
    fn total_weight(&self) -> u32 {
        (self.weight_prefix[CLASSES - 1] as u32) ^ 0x8000_0000
    }

    /// Random words of one candidate.
    #[inline(always)]
    fn draw(&mut self) -> Draws {
        [
            self.rng.next_u64(),
            self.rng.next_u64(),
            self.rng.next_u64(),
            self.rng.next_u64(),
        ]
    }

    /// The candidate pair ((class, member), (class, member)) that `words`
    /// select in the current state: the first particle with probability
    /// ∝ its class bound (k + 1) w, the second uniformly.
    #[inline(always)]
    fn locate(&self, words: &Draws) -> ((usize, usize), (usize, usize)) {
        let a = class_of(
            &self.weight_prefix,
            below(words[0], u64::from(self.total_weight())) as u32,
        );
        let i = below(words[1], self.classes[a].len() as u64) as usize;
        let b = class_of(
            &self.count_prefix,
            below(words[2], self.particles as u64) as u32,
        );
        let j = below(words[3], self.classes[b].len() as u64) as usize;
        ((a, i), (b, j))
    }

    /// Move the particle at `member` of class `from` to class `to`
    /// (swap-remove, push: the particle formerly last in `from` takes the
    /// freed place) and update the prefix sums.
    #[inline(always)]
    fn relocate(&mut self, from: usize, member: usize, to: usize) {
        let slot = self.classes[from].swap_remove(member);
        self.classes[to].push(slot);
        // Prefix sums from a class on include it: take the particle's
        // weight (class + 1) and count out from `from` on, in from `to` on.
        // Written branch-free over the whole array so that it vectorises.
        let (from, to) = (from as i32, to as i32);
        let (wf, wt) = (from + 1, to + 1);
        let prefixes = self
            .weight_prefix
            .iter_mut()
            .zip(self.count_prefix.iter_mut());
        for ((w, c), &k) in prefixes.zip(CLASS_INDEX.iter()) {
            // all bits set where the prefix includes the class, else 0.
            let (mf, mt) = (-i32::from(k >= from), -i32::from(k >= to));
            *w = w.wrapping_add(mt & wt).wrapping_sub(mf & wf);
            *c = c.wrapping_add(mt & 1).wrapping_sub(mf & 1);
        }
    }

    /// Run until `collisions_target` collisions in total or simulated time
    /// `time_limit` (s), whichever comes first. Returns at once if no
    /// collision can happen (fewer than two particles or all at rest
    /// relative to each other): then time jumps to `time_limit` if finite.
    pub fn advance<R: DsmcRule>(&mut self, rule: &mut R, collisions_target: u64, time_limit: f64) {
        let n = self.particles;
        if n < 2 || self.width <= 0.0 || self.rate_per_pair_speed <= 0.0 {
            if time_limit.is_finite() {
                self.time = self.time.max(time_limit);
            }
            return;
        }
        let quarter_mass = 0.25 * self.mass;
        // Candidate rate Λ = (π σ² g2 / V) N Σ_i B_i with B_i = (k_i + 1) w:
        // see the module doc.
        let mut unit = self.width * (1.0 + MARGIN);
        let mut per_weight = 1.0 / (self.rate_per_pair_speed * n as f64 * unit);
        let mut inv_width = 1.0 / self.width;
        while self.counters.collisions < collisions_target {
            let dt = per_weight / f64::from(self.total_weight());
            if self.time + dt > time_limit {
                self.time = time_limit;
                return;
            }
            self.time += dt;
            self.counters.candidates += 1;
            let words = self.ahead[self.next];
            let fresh = self.draw();
            let ((fa, fi), (fb, fj)) = self.locate(&fresh);
            prefetch(&self.classes[fa][fi]);
            prefetch(&self.classes[fb][fj]);
            self.ahead[self.next] = fresh;
            self.next = (self.next + 1) % LOOKAHEAD;
            let ((a, i), (b, j)) = self.locate(&words);
            if a == b && i == j {
                continue; // a particle does not collide with itself
            }
            let (va, vb) = (self.classes[a][i].0, self.classes[b][j].0);
            let g = [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]];
            let g_sq = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
            let bound = (a + b + 2) as f64 * unit;
            let threshold = uniform(&mut self.rng) * bound;
            if threshold * threshold >= g_sq {
                continue;
            }
            let speed = g_sq.sqrt();
            // e = √U: dp/de = 2e (molecular chaos in 3-D).
            let e = uniform(&mut self.rng).sqrt();
            let azimuth = loop {
                let x = 2.0 * uniform(&mut self.rng) - 1.0;
                let y = 2.0 * uniform(&mut self.rng) - 1.0;
                let r_sq = x * x + y * y;
                if r_sq <= 1.0 && r_sq > 1e-200 {
                    let inv = 1.0 / r_sq.sqrt();
                    break (x * inv, y * inv);
                }
            };
            let out = rule.outgoing(e, speed);
            let dv = velocity_change(g, speed, e, azimuth, out);
            let new_a = [va[0] - dv[0], va[1] - dv[1], va[2] - dv[2], 0.0];
            let new_b = [vb[0] + dv[0], vb[1] + dv[1], vb[2] + dv[2], 0.0];
            self.classes[a][i] = Slot(new_a);
            self.classes[b][j] = Slot(new_b);
            self.counters.energy_dissipated +=
                quarter_mass * g_sq * (1.0 - out[0] * out[0] - out[1] * out[1]);
            self.counters.eccentricity_histogram[((e * 20.0) as usize).min(19)] += 1;
            self.counters.collisions += 1;
            let to_a = self.class_index(self.peculiar_speed(&new_a), inv_width);
            let to_b = self.class_index(self.peculiar_speed(&new_b), inv_width);
            if to_a >= CLASSES || to_b >= CLASSES {
                self.rebuild();
                unit = self.width * (1.0 + MARGIN);
                per_weight = 1.0 / (self.rate_per_pair_speed * n as f64 * unit);
                inv_width = 1.0 / self.width;
                continue;
            }
            // Keep every particle in the class of its speed: the bounds
            // stay exact and as tight as the classes allow.
            let mut j = j;
            if to_a != a {
                if a == b && j == self.classes[a].len() - 1 {
                    j = i; // the last member of the class fills i's place
                }
                self.relocate(a, i, to_a);
            }
            if to_b != b {
                self.relocate(b, j, to_b);
            }
            if self.classes_too_wide() {
                self.rebuild();
                unit = self.width * (1.0 + MARGIN);
                per_weight = 1.0 / (self.rate_per_pair_speed * n as f64 * unit);
                inv_width = 1.0 / self.width;
            }
        }
    }
}
