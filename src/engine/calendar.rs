//! A calendar queue (R. Brown, Commun. ACM 31, 1220 (1988); for event-driven
//! MD: G. Paul, J. Comput. Phys. 221, 615 (2007)) made robust for a lattice
//! start and for a gas whose event rate drifts by decades: one entry per
//! particle, O(1) amortised update and find-minimum.
//!
//! Time is cut into days of `width` seconds from an origin; day d goes to
//! bucket d mod B (B a power of two ≥ N / 4), an unsorted doubly linked
//! list; keys of later years share the bucket and are skipped.
//! The current day is not searched linearly: when it becomes current its
//! bucket's entries of that day move into a short list ("today", sorted by
//! time, then particle id, latest first, so the minimum is popped from the
//! end), and every later key that falls in today or earlier goes straight
//! into that list (shifted in from the end; by binary search in a long
//! list). So a day that holds many equal times (from a lattice start ~30%
//! of the first events are at exactly t = 0, sites on cell faces) is sorted
//! once and costs O(1) per event taken, not O(m) (a binary heap for today
//! costs more in sifts: BENCHMARKS.md, "Tried and not kept"). A
//! taken day of at most 32 entries (`SHORT_SORT`; the usual ~8) is sorted by
//! insertion, a longer one by the general sort.
//!
//! Order: the queue always yields the smallest (time, particle) pair, i.e.
//! ties go to the lowest particle id, whatever the width (equal times share
//! a day, hence today's list).
//!
//! Width: first from the spacing of the earliest pending events (a sorted
//! sample of the pending times; ties with the earliest are skipped, so a
//! mass at t = 0 does not make it zero, and the heavy tail of crossing
//! times ∝ 1/v does not enter). Then, counted when days are taken (not per
//! event), every [`CHECK_EVENTS`] entries taken the days walked for them
//! give the mean spacing of events, and the width is reset to
//! [`EVENTS_PER_DAY`] spacings if it is off by more than 2× either way (a
//! cooling gas slows by decades; a collapsing one speeds up); a day counts
//! at most 32 entries (`DAY_CAP`), so a mass of equal times does not shrink
//! it. A whole year of empty days (a first width set by rounding-level
//! times after a lattice start, ~10⁻¹⁷ s) widens it at once. Keys at +∞
//! (no partner, parked) sit in no list and cost nothing. Measured against
//! the block queue: BENCHMARKS.md ("Event engine", "Measured choices").

use super::queue::Scheduler;
use crate::pages::PageVec;

/// End of a list, or "no link".
const NONE: u32 = u32::MAX;
/// `prev` marker: the particle is in today's list.
const IN_TODAY: u32 = u32::MAX - 1;
/// `prev` marker: the particle's key is +∞ (in no list, not counted).
const PARKED: u32 = u32::MAX - 2;

/// Events per day the width aims at (entries taken per day walked; fewer
/// means more days walked, more means longer sorts of a taken day). With
/// [`BUCKETS_PER_PARTICLE`] it sets the year (buckets × width ≈ 2 N event
/// spacings). 8 a day in N / 4 buckets ran fastest at N = 32 000; 4 a day
/// take fewer instructions but mispredict more and run slower
/// (BENCHMARKS.md, "Measured choices" and "Tried and not kept").
pub const EVENTS_PER_DAY: f64 = 8.0;

/// After a year of empty days the width is reset so that a year spans this
/// many times the gap that was jumped.
const JUMP_YEARS: f64 = 8.0;

/// Buckets per particle (rounded to a power of two, at least 16 buckets).
pub const BUCKETS_PER_PARTICLE: f64 = 0.25;

/// Entries taken (counted at most 32 a day, `DAY_CAP`) between two width
/// checks.
pub const CHECK_EVENTS: u32 = 256;

/// A day counts for at most this many entries in the width check (4 ×
/// [`EVENTS_PER_DAY`]), so that a mass of equal times, which sits in one
/// day whatever the width, does not shrink the width.
const DAY_CAP: u32 = 32;

/// Largest day number (later days are one day: order within it is by the
/// list, so only speed suffers, and only for absurd key spreads).
const MAX_DAY: f64 = (1u64 << 62) as f64;

/// Today's lists up to this length take a new entry by shifting from the
/// end; longer ones (a mass of equal times) by binary search.
const SHORT_DAY: usize = 16;

/// Days taken with up to this many entries are sorted by insertion, longer
/// ones (a mass of equal times) by the general sort.
const SHORT_SORT: usize = 32;

/// Pending times sampled for the first width.
const WIDTH_SAMPLE: usize = 4096;

/// One particle's entry: its key (s) and its links (in a bucket list:
/// `prev`/`next` neighbours; in today's list: `prev` = [`IN_TODAY`];
/// parked: `prev` = [`PARKED`]).
#[derive(Clone, Copy)]
#[repr(C)]
struct Node {
    time: f64,
    next: u32,
    prev: u32,
}

/// One entry of today's list.
#[derive(Clone, Copy)]
struct Today {
    time: f64,
    particle: u32,
}

impl Today {
    /// Queue order: time, then particle id.
    #[inline(always)]
    fn before(self, other: Today) -> bool {
        self.time < other.time || (self.time == other.time && self.particle < other.particle)
    }
}

/// Calendar queue over particle ids `0..n` with `f64` keys (s); see the
/// module documentation.
pub struct CalendarQueue {
    nodes: PageVec<Node>,
    /// bucket heads (bucket = day & mask).
    heads: PageVec<u32>,
    mask: u64,
    origin: f64,
    width: f64,
    inverse_width: f64,
    /// the current day: every key of this day or earlier is in `today`.
    day: u64,
    /// today's entries, sorted latest first (the minimum is the last).
    today: Vec<Today>,
    /// particles with a finite key.
    pending: usize,
    /// width check: days walked and entries taken (at most [`DAY_CAP`] a
    /// day) since the last check.
    check_days: u64,
    check_taken: u32,
}

/// Day number of time `t` (s) for days of `1 / inverse_width` s from
/// `origin` (earlier times give day 0, huge ones saturate at [`MAX_DAY`]).
#[inline(always)]
fn day_number(t: f64, origin: f64, inverse_width: f64) -> u64 {
    let days = (t - origin) * inverse_width;
    // (two selects, `maxsd`/`minsd`: the first maps NaN to 0; `f64::max`
    // and `min` would add about four instructions each for NaN)
    let days = if days > 0.0 { days } else { 0.0 };
    let days = if days < MAX_DAY { days } else { MAX_DAY };
    // SAFETY: `days` is in [0, 2⁶²] (NaN went to 0 above), so it
    // fits an i64; this skips the saturation checks of `as` (a sixth of
    // the queue's instructions).
    unsafe { days.to_int_unchecked::<i64>() as u64 }
}

impl CalendarQueue {
    /// Day number of time `t` (≥ origin; earlier times give day 0, huge
    /// ones saturate). Monotone in `t`, which is all the ordering needs.
    #[inline(always)]
    fn day_of(&self, t: f64) -> u64 {
        day_number(t, self.origin, self.inverse_width)
    }

    /// The current day width (s).
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Node of particle `i` (< n: ids come from the engine, checked at
    /// [`Scheduler::update`], or from the lists and today's list, which hold
    /// only such ids).
    #[inline(always)]
    fn node(&mut self, i: usize) -> &mut Node {
        debug_assert!(i < self.nodes.len());
        // SAFETY: see above.
        unsafe { self.nodes.get_unchecked_mut(i) }
    }

    /// Head of bucket `b` (a day masked with `mask` = heads.len() − 1).
    #[inline(always)]
    fn head(&mut self, b: usize) -> &mut u32 {
        debug_assert!(b < self.heads.len());
        // SAFETY: b ≤ mask < heads.len().
        unsafe { self.heads.get_unchecked_mut(b) }
    }

    /// Heap entry `k` (< today.len(), checked by the callers' loops).
    #[inline(always)]
    fn entry(&self, k: usize) -> Today {
        debug_assert!(k < self.today.len());
        // SAFETY: see above.
        unsafe { *self.today.get_unchecked(k) }
    }

    #[inline(always)]
    fn link(&mut self, i: usize, day: u64) {
        let b = (day & self.mask) as usize;
        let first = *self.head(b);
        let node = self.node(i);
        node.next = first;
        node.prev = NONE;
        if first != NONE {
            self.node(first as usize).prev = i as u32;
        }
        *self.head(b) = i as u32;
    }

    #[inline(always)]
    fn unlink(&mut self, i: usize) {
        let Node { time, next, prev } = *self.node(i);
        if prev == NONE {
            let b = (self.day_of(time) & self.mask) as usize;
            *self.head(b) = next;
        } else {
            self.node(prev as usize).next = next;
        }
        if next != NONE {
            self.node(next as usize).prev = prev;
        }
    }

    /// Insert particle `i` (key `time`) into today's list, kept sorted
    /// latest first so that the minimum is the last entry.
    #[inline(always)]
    fn insert_today(&mut self, i: usize, time: f64) {
        self.node(i).prev = IN_TODAY;
        let e = Today {
            time,
            particle: i as u32,
        };
        let len = self.today.len();
        if len <= SHORT_DAY {
            // shift the earlier entries up by one, from the end
            self.today.push(e);
            self.settle(len);
        } else {
            let at = self.today.partition_point(|x| e.before(*x));
            self.today.insert(at, e);
        }
    }

    /// Remove particle `i` (key `time`, in today's list) from the list.
    #[inline(always)]
    fn remove_today(&mut self, i: usize, time: f64) {
        let e = Today {
            time,
            particle: i as u32,
        };
        let at = self.today.partition_point(|x| e.before(*x));
        debug_assert_eq!(self.today[at].particle, i as u32);
        self.today.remove(at);
    }

    /// Move today's entry at `from` down to its place among the entries
    /// below it (sorted latest first), shifting the earlier ones up by one.
    #[inline(always)]
    fn settle(&mut self, from: usize) {
        let e = self.entry(from);
        let mut k = from;
        while k > 0 {
            let below = self.entry(k - 1);
            if !below.before(e) {
                break;
            }
            // SAFETY: k ≤ from < today.len().
            unsafe { *self.today.get_unchecked_mut(k) = below };
            k -= 1;
        }
        // SAFETY: as above.
        unsafe { *self.today.get_unchecked_mut(k) = e };
    }

    /// Sort a short today's list latest first by insertion (fewer
    /// instructions than the general sort for a handful of entries).
    #[inline(always)]
    fn insertion_sort_today(&mut self) {
        for from in 1..self.today.len() {
            self.settle(from);
        }
    }

    /// Sort today's list latest first (after entries were appended).
    fn sort_today(&mut self) {
        self.today.sort_unstable_by(|a, b| {
            if b.before(*a) {
                std::cmp::Ordering::Less
            } else if a.before(*b) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
    }

    /// File particle `i` (key `time`, finite) in today's list or its bucket.
    #[inline(always)]
    fn file(&mut self, i: usize, time: f64) {
        let day = self.day_of(time);
        if day <= self.day {
            self.insert_today(i, time);
        } else {
            self.link(i, day);
        }
    }

    /// Re-file every particle with day `width` (s; kept as it is unless
    /// finite and > 0) and the origin at the earliest key: the current day
    /// (day 0) is the one holding it.
    fn rewidth(&mut self, width: f64) {
        if width.is_finite() && width > 0.0 && (1.0 / width).is_finite() {
            self.width = width;
            self.inverse_width = 1.0 / width;
        }
        self.heads.iter_mut().for_each(|h| *h = NONE);
        self.today.clear();
        let earliest = self
            .nodes
            .iter()
            .map(|n| n.time)
            .fold(f64::INFINITY, f64::min);
        if earliest.is_finite() {
            self.origin = earliest;
        }
        self.day = 0;
        for i in 0..self.nodes.len() {
            let time = self.nodes[i].time;
            if !time.is_finite() {
                self.nodes[i].prev = PARKED;
            } else if self.day_of(time) == 0 {
                self.nodes[i].prev = IN_TODAY;
                self.today.push(Today {
                    time,
                    particle: i as u32,
                });
            } else {
                self.link(i, self.day_of(time));
            }
        }
        self.sort_today();
        self.check_days = 0;
        self.check_taken = 0;
    }

    /// First width: [`EVENTS_PER_DAY`] times the mean spacing of the earliest
    /// pending events, from a sorted sample of the finite keys (the first
    /// ~1/32 of the sample after the ties with the earliest key).
    fn first_width(&self) -> Option<f64> {
        let finite = self.pending;
        if finite < 2 {
            return None;
        }
        let stride = finite.div_ceil(WIDTH_SAMPLE).max(1);
        let mut sample: Vec<f64> = self
            .nodes
            .iter()
            .map(|n| n.time)
            .filter(|t| t.is_finite())
            .step_by(stride)
            .collect();
        sample.sort_by(f64::total_cmp);
        let first = sample.iter().position(|&t| t > sample[0])?;
        let last = (first + (sample.len() / 32).max(8)).min(sample.len() - 1);
        let spacing = if last > first {
            // sample spacing × (sampled share of the keys)
            (sample[last] - sample[first]) / (last - first) as f64 * sample.len() as f64
                / finite as f64
        } else {
            (sample[sample.len() - 1] - sample[0]) / finite as f64
        };
        Some(EVENTS_PER_DAY * spacing)
    }

    /// A whole year of days was empty, so the width is far too small (a
    /// dense burst of early events after a lattice start set it): widen it
    /// so that a year spans [`JUMP_YEARS`] times the gap to the earliest key
    /// (at least doubling it) and re-file from that key. The periodic check
    /// narrows it again if the events turn out denser.
    #[cold]
    fn jump_to_earliest(&mut self) {
        let earliest = self
            .nodes
            .iter()
            .filter(|n| n.prev != PARKED)
            .map(|n| n.time)
            .fold(f64::INFINITY, f64::min);
        let gap = earliest - (self.origin + self.day as f64 * self.width);
        let buckets = (self.mask + 1) as f64;
        self.rewidth((2.0 * self.width).max(JUMP_YEARS * gap / buckets));
    }

    /// Move the entries of the current day from its bucket into today's
    /// list, which is empty (the bucket list is taken whole; entries of
    /// later years go back in it).
    #[inline]
    fn take_day(&mut self) {
        let b = (self.day & self.mask) as usize;
        let mut k = std::mem::replace(self.head(b), NONE);
        while k != NONE {
            let node = *self.node(k as usize);
            if self.day_of(node.time) <= self.day {
                self.node(k as usize).prev = IN_TODAY;
                self.today.push(Today {
                    time: node.time,
                    particle: k,
                });
            } else {
                let first = *self.head(b);
                let back = self.node(k as usize);
                back.next = first;
                back.prev = NONE;
                if first != NONE {
                    self.node(first as usize).prev = k;
                }
                *self.head(b) = k;
            }
            k = node.next;
        }
        if self.today.len() > SHORT_SORT {
            self.sort_today();
        } else {
            self.insertion_sort_today();
        }
    }

    /// Today's list is empty: move the current day on to the next day with
    /// an entry and take its entries (after a whole year of empty days,
    /// jump to the day of the earliest key).
    fn advance(&mut self) {
        let buckets = self.mask + 1;
        let mut walked = 0u64;
        while self.today.is_empty() {
            if walked > buckets {
                self.jump_to_earliest();
                return;
            }
            self.day += 1;
            walked += 1;
            self.take_day();
        }
        self.check_days += walked;
        self.check_taken += (self.today.len() as u32).min(DAY_CAP);
        if self.check_taken >= CHECK_EVENTS {
            self.check_width();
        }
    }

    /// Width check, every [`CHECK_EVENTS`] entries taken: the days walked
    /// for them give the mean spacing of events, and the width is reset to
    /// `events_per_day` spacings if it is off by more than 2× either way.
    /// Each day counts at most [`DAY_CAP`] entries, so a mass of equal times
    /// (one day, any width) does not shrink the width.
    #[inline(never)]
    fn check_width(&mut self) {
        let ideal = self.width * EVENTS_PER_DAY * self.check_days as f64 / self.check_taken as f64;
        self.check_days = 0;
        self.check_taken = 0;
        let off = !(0.5 * self.width..=2.0 * self.width).contains(&ideal);
        if off && ideal.is_finite() && ideal > 0.0 {
            self.rewidth(ideal);
        }
    }
}

impl Scheduler for CalendarQueue {
    fn with_particles(n: usize) -> Self {
        let buckets = ((n.next_power_of_two() as f64 * BUCKETS_PER_PARTICLE) as usize)
            .next_power_of_two()
            .max(16);
        CalendarQueue {
            nodes: PageVec::filled(
                n,
                Node {
                    time: f64::INFINITY,
                    next: NONE,
                    prev: PARKED,
                },
            ),
            heads: PageVec::filled(buckets, NONE),
            mask: (buckets - 1) as u64,
            origin: 0.0,
            width: 1.0,
            inverse_width: 1.0,
            day: 0,
            today: Vec::new(),
            pending: 0,
            check_days: 0,
            check_taken: 0,
        }
    }

    fn rebuild(&mut self, times: impl Fn(usize) -> f64) {
        self.pending = 0;
        for i in 0..self.nodes.len() {
            let t = times(i);
            // NaN is treated as +∞ (never taken).
            let t = if t.is_nan() { f64::INFINITY } else { t };
            self.nodes[i].time = t;
            self.pending += t.is_finite() as usize;
        }
        let width = self.first_width().unwrap_or(self.width);
        self.rewidth(width);
    }

    #[inline(always)]
    fn peek(&mut self) -> Option<(f64, usize)> {
        if self.today.is_empty() {
            if self.pending == 0 {
                return (!self.nodes.is_empty()).then_some((f64::INFINITY, 0));
            }
            self.advance();
        }
        let e = self.today[self.today.len() - 1];
        Some((e.time, e.particle as usize))
    }

    #[inline(always)]
    fn update(&mut self, particle: usize, time: f64) {
        let time = if time.is_nan() { f64::INFINITY } else { time };
        assert!(
            particle < self.nodes.len(),
            "particle {particle} out of range"
        );
        let Node {
            time: old, prev, ..
        } = *self.node(particle);
        match prev {
            PARKED => self.pending += 1,
            IN_TODAY => {
                // today holds `particle`, so it is not empty
                let last = self.today.len() - 1;
                if self.entry(last).particle == particle as u32 {
                    // SAFETY: last < len; the entry is plain data.
                    unsafe { self.today.set_len(last) };
                } else {
                    self.remove_today(particle, old);
                }
            }
            _ => self.unlink(particle),
        }
        self.node(particle).time = time;
        if time.is_finite() {
            self.file(particle, time);
        } else {
            self.node(particle).prev = PARKED;
            self.pending -= 1;
        }
    }

    /// The next two entries of today's list and the first entry of the
    /// next day's bucket (the next events are among them, unless an update
    /// brings an earlier one).
    #[inline(always)]
    fn upcoming(&self, mut hint: impl FnMut(usize)) {
        for e in self.today.iter().rev().skip(1).take(2) {
            hint(e.particle as usize);
        }
    }

    fn bytes_per_particle(&self) -> f64 {
        let n = self.nodes.len().max(1) as f64;
        (std::mem::size_of::<Node>() * self.nodes.len()
            + 4 * self.heads.len()
            + std::mem::size_of::<Today>() * self.today.capacity()) as f64
            / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::queue::{BlockQueue, EventQueue};
    use rand::{RngExt, SeedableRng};

    type Rng = rand_pcg::Pcg64;

    /// Reference for every test: the smallest key and the lowest particle
    /// holding it, by a linear search.
    fn linear_minimum(keys: &[f64]) -> (f64, usize) {
        keys.iter().enumerate().fold(
            (f64::INFINITY, 0),
            |b, (k, &t)| if t < b.0 { (t, k) } else { b },
        )
    }

    /// `q`'s minimum against the linear search over `keys`: the same time,
    /// a particle holding it and, if `exact_ties`, the lowest such id.
    fn check<Q: Scheduler>(q: &mut Q, keys: &[f64], exact_ties: bool, step: usize) -> (f64, usize) {
        let (t, i) = q.peek().expect("a non-empty queue");
        let reference = linear_minimum(keys);
        assert_eq!(t, reference.0, "minimum time, step {step}");
        if t.is_finite() {
            assert_eq!(
                keys[i], t,
                "particle {i} does not hold the minimum, step {step}"
            );
        }
        if exact_ties {
            assert_eq!(i, reference.1, "tie order, step {step}");
        }
        (t, i)
    }

    /// The event loop's access pattern: take the minimum and re-key its
    /// particle `gap(step)` later; half of the time re-key another particle
    /// too (a partner), parking it at +∞ one time in 50 (a later re-key
    /// brings it back). Every step is checked against the linear search.
    /// Returns the queue and the times taken.
    fn drive<Q: Scheduler>(
        keys: &mut [f64],
        steps: usize,
        rng: &mut Rng,
        exact_ties: bool,
        gap: impl Fn(usize, &mut Rng) -> f64,
    ) -> (Q, Vec<f64>) {
        let n = keys.len();
        let mut q = Q::with_particles(n);
        q.rebuild(|i| keys[i]);
        let mut taken = Vec::with_capacity(steps);
        for step in 0..steps {
            let (now, i) = check(&mut q, keys, exact_ties, step);
            if !now.is_finite() {
                break;
            }
            if let Some(&last) = taken.last() {
                assert!(now >= last, "time went back at step {step}");
            }
            taken.push(now);
            keys[i] = now + gap(step, rng);
            q.update(i, keys[i]);
            if rng.random_range(0..2) == 0 {
                let j = rng.random_range(0..n);
                keys[j] = if rng.random_range(0..50) == 0 {
                    f64::INFINITY
                } else {
                    now + gap(step, rng)
                };
                q.update(j, keys[j]);
            }
        }
        (q, taken)
    }

    #[test]
    fn matches_a_linear_search_under_event_loop_updates() {
        // Reference: the linear search at every step. Keys on a grid of
        // 1/64 s, so exact ties are frequent; 1003 particles leave a part
        // block in the block queue. The heap and the block queue run the
        // same sequence as a check of the harness (ties in any order).
        let coarse = |x: f64| (x * 64.0).floor() / 64.0;
        let gap = |_: usize, rng: &mut Rng| coarse(rng.random_range(0.0..20.0));
        let start = |rng: &mut Rng| -> Vec<f64> {
            (0..1003)
                .map(|_| coarse(rng.random_range(0.0..10.0)))
                .collect()
        };
        let mut rng = Rng::seed_from_u64(5);
        drive::<CalendarQueue>(&mut start(&mut rng), 30_000, &mut rng, true, gap);
        let mut rng = Rng::seed_from_u64(5);
        drive::<EventQueue>(&mut start(&mut rng), 30_000, &mut rng, false, gap);
        let mut rng = Rng::seed_from_u64(5);
        drive::<BlockQueue>(&mut start(&mut rng), 30_000, &mut rng, false, gap);
    }

    #[test]
    fn long_and_short_days_taken_from_buckets_match_a_linear_search() {
        // Reference: the linear search at every step. 2 000 particles on
        // (0, 1) s plus a clump of 200 at exactly 0.5 s and 200 spread over
        // 10⁻⁹ s after 0.75 s: the first width comes from the uniform keys,
        // so the clumps sit in buckets and each is taken as one day of more
        // than SHORT_SORT entries (the general sort), while the other days
        // hold a few entries (the insertion sort); partners re-keyed into
        // today exercise the shifted insert.
        let n = 2400;
        let mut rng = Rng::seed_from_u64(9);
        let mut keys: Vec<f64> = (0..n)
            .map(|i| match i {
                0..2000 => rng.random_range(0.0..1.0),
                2000..2200 => 0.5,
                _ => 0.75 + 1e-9 * rng.random_range(0.0..1.0),
            })
            .collect();
        let gap = |_: usize, rng: &mut Rng| rng.random_range(0.0..1.0);
        let (_, taken) = drive::<CalendarQueue>(&mut keys, 10_000, &mut rng, true, gap);
        let at_half = taken.iter().filter(|&&t| t == 0.5).count();
        // Each of the 200 comes out at 0.5 s unless a partner re-key moved
        // it first: ~1 400 events come before 0.5 s (1 000 initial keys and
        // re-keys landing early), with ~700 partner re-keys, each hitting
        // the clump with probability 200 / 2 400: ~60 moved, 140 ± 7 left
        // (binomial); 100 is more than 5σ below.
        assert!(at_half > 100, "{at_half} of the clump at 0.5 s");
    }

    #[test]
    fn equal_keys_come_out_in_id_order() {
        // Reference: the order the tie rule defines (lowest id first). 300
        // particles at 2 s, then 200 at 1 s (the higher ids), taken and
        // parked one by one.
        let n = 500;
        let key = |i: usize| if i < 300 { 2.0 } else { 1.0 };
        let mut q = CalendarQueue::with_particles(n);
        q.rebuild(key);
        let expected = (300..500).chain(0..300);
        for i in expected {
            assert_eq!(q.peek(), Some((key(i), i)));
            q.update(i, f64::INFINITY);
        }
        assert_eq!(q.peek(), Some((f64::INFINITY, 0)));
    }

    #[test]
    fn infinite_keys_are_parked_and_come_back() {
        // Reference: keys set by hand. Particles with +∞ never come out
        // while a finite key exists; all at +∞ gives (+∞, 0) like the
        // heap; a re-keyed parked particle is found again.
        let n = 100;
        let mut q = CalendarQueue::with_particles(n);
        assert_eq!(q.peek(), Some((f64::INFINITY, 0)));
        q.rebuild(|i| if i % 2 == 0 { f64::INFINITY } else { i as f64 });
        for i in (1..n).step_by(2) {
            assert_eq!(q.peek(), Some((i as f64, i)));
            q.update(i, f64::INFINITY);
        }
        assert_eq!(q.peek(), Some((f64::INFINITY, 0)));
        q.update(42, 1.0e3);
        q.update(7, 1.0e9);
        assert_eq!(q.peek(), Some((1.0e3, 42)));
        q.update(42, f64::INFINITY);
        assert_eq!(q.peek(), Some((1.0e9, 7)));
        assert!(CalendarQueue::with_particles(0).peek().is_none());
    }

    #[test]
    fn a_mass_of_keys_at_time_zero() {
        // A lattice start: 30% of the keys at exactly t = 0, the rest
        // uniform on (0, 1) s. Reference width: EVENTS_PER_DAY times the
        // spacing of the non-zero keys, 1 / (0.7 N) s (uniform density).
        // The estimate averages ~100 sample gaps (3 334 samples, 1/32 of
        // them), relative noise ~1/√100 = 10%; the ±50% tolerance is 5σ.
        // Then the event-loop pattern against the linear search (the mass
        // comes out by id).
        let n = 10_000;
        let mut rng = Rng::seed_from_u64(6);
        let mut keys: Vec<f64> = (0..n)
            .map(|_| {
                if rng.random_range(0.0..1.0) < 0.3 {
                    0.0
                } else {
                    rng.random_range(f64::MIN_POSITIVE..1.0)
                }
            })
            .collect();
        let zeros = keys.iter().filter(|&&t| t == 0.0).count();
        let mut q = CalendarQueue::with_particles(n);
        q.rebuild(|i| keys[i]);
        let reference = EVENTS_PER_DAY / (n - zeros) as f64;
        let ratio = q.width() / reference;
        assert!(
            (1.0 / 1.5..1.5).contains(&ratio),
            "width {} vs {reference}",
            q.width()
        );
        let gap = |_: usize, rng: &mut Rng| rng.random_range(0.0..2.0);
        let (_, taken) = drive::<CalendarQueue>(&mut keys, 20_000, &mut rng, true, gap);
        // Partners re-keyed away from t = 0 leave the mass early: ~1 500
        // partner re-keys during the ~3 000 events at t = 0, 30% of them
        // hitting the mass, so about 85% of it comes out at t = 0.
        let taken_at_zero = taken.iter().filter(|&&t| t == 0.0).count();
        assert!(taken_at_zero > zeros / 2 && taken_at_zero <= zeros);
    }

    #[test]
    fn a_burst_of_rounding_level_times_before_the_bulk() {
        // The lattice start seen at N = 10⁵: besides the keys at exactly
        // 0, some at rounding-level times (~10⁻¹⁷ s) set a first width ~15
        // decades too small, so whole years of days are empty until the
        // width is widened at each jump. Reference: the linear search at
        // every step; and afterwards the width within a factor 4 of
        // EVENTS_PER_DAY times the spacing of the last 1 000 times taken
        // (measured independently, as in `spans_ten_decades`).
        let n = 4000;
        let mut rng = Rng::seed_from_u64(8);
        let mut keys: Vec<f64> = (0..n)
            .map(|i| match i % 10 {
                0..=2 => 0.0,
                3 => 1e-17 * rng.random_range(1.0..2.0),
                _ => rng.random_range(0.0..1.0),
            })
            .collect();
        let gap = |_: usize, rng: &mut Rng| rng.random_range(0.0..1.0);
        let (q, taken) = drive::<CalendarQueue>(&mut keys, 20_000, &mut rng, true, gap);
        assert_width_follows_spacing(&q, &taken);
    }

    /// The width within a factor 4 of EVENTS_PER_DAY times the spacing of
    /// the last 1 000 event times taken (measured from `taken`, not by the
    /// queue).
    fn assert_width_follows_spacing(q: &CalendarQueue, taken: &[f64]) {
        let last = taken.len() - 1;
        let spacing = (taken[last] - taken[last - 1000]) / 1000.0;
        let ratio = q.width() / (EVENTS_PER_DAY * spacing);
        assert!(
            (0.25..4.0).contains(&ratio),
            "width {} vs spacing {spacing}",
            q.width()
        );
    }

    /// Keys whose gaps change by 10 decades over the run (a cooling gas
    /// slows down, a collapsing one speeds up): order against the linear
    /// search at every step, and the final width against the spacing of
    /// the last 1 000 times taken (reference, measured independently).
    /// The queue resets its width when the days walked for the last 256
    /// entries taken say it is off by 2×; the gap scale moves by
    /// 10^(10·256/40 000) = 1.16× per check window, so the width stays
    /// within ~2.5× of EVENTS_PER_DAY spacings; 4× is allowed.
    fn spans_ten_decades(decades: f64) {
        let (n, steps) = (1000, 40_000);
        let mut rng = Rng::seed_from_u64(7);
        let scale = |step: usize| 10f64.powf(decades * step as f64 / steps as f64);
        let mut keys: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
        let gap = |step: usize, rng: &mut Rng| scale(step) * rng.random_range(0.0..2.0);
        let (q, taken) = drive::<CalendarQueue>(&mut keys, steps, &mut rng, true, gap);
        assert_width_follows_spacing(&q, &taken);
    }

    #[test]
    fn keys_spanning_ten_decades_slowing_down() {
        spans_ten_decades(10.0);
    }

    #[test]
    fn keys_spanning_ten_decades_speeding_up() {
        spans_ten_decades(-10.0);
    }
}
