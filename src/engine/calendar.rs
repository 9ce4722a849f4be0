//! A calendar queue (R. Brown, Commun. ACM 31, 1220 (1988); for event-driven
//! MD: G. Paul, J. Comput. Phys. 221, 615 (2007)): one entry per particle,
//! O(1) update and find-minimum on average.
//!
//! Time is cut into days of `width` seconds; day d goes to bucket d mod B
//! (B a power of two ≥ N), an unsorted doubly linked list. The minimum is
//! searched in the current day's bucket only (entries of later years that
//! share the bucket are skipped), and the current day only moves forward,
//! because no event is ever scheduled before the present. The width adapts
//! to the event rate (a cooling gas slows down by decades): every N
//! minimum searches the measured events per day is brought back to about 2.
//!
//! Not the default (see [`super::queue`]): its first width comes from the
//! mean of the pending times, which the heavy tail of crossing times (∝ 1/v)
//! inflates; until the first check (N searches later) a search then scans
//! long bucket lists. Measured: a lattice start at N = 10⁵ ran at a third of
//! the heap's speed. A quantile estimate was tried and fails too: from a
//! lattice start over 30% of the pending events sit at the present (sites on
//! cell faces cross at once). The fix to try next: check the width after a
//! few hundred searches instead of N.

use super::queue::Scheduler;
use super::state::NONE;

/// Calendar queue over particle ids `0..n` with `f64` keys (s).
pub struct CalendarQueue {
    time: Vec<f64>,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// bucket heads; index B is the list of events at +∞.
    heads: Vec<u32>,
    mask: u64,
    width: f64,
    inverse_width: f64,
    /// absolute day number of the search position.
    day: u64,
    /// cached minimum (time, particle), valid when `min_valid`.
    min: (f64, u32),
    min_valid: bool,
    /// searches and days advanced since the last width check.
    searches: u64,
    days_advanced: u64,
}

impl CalendarQueue {
    #[inline(always)]
    fn day_of(&self, t: f64) -> u64 {
        // t ≥ 0; `as` saturates for huge values.
        (t * self.inverse_width) as u64
    }

    #[inline(always)]
    fn bucket_of(&self, t: f64) -> usize {
        if t.is_finite() {
            (self.day_of(t) & self.mask) as usize
        } else {
            self.heads.len() - 1
        }
    }

    #[inline(always)]
    fn link(&mut self, i: usize) {
        let b = self.bucket_of(self.time[i]);
        let first = self.heads[b];
        self.next[i] = first;
        self.prev[i] = NONE;
        if first != NONE {
            self.prev[first as usize] = i as u32;
        }
        self.heads[b] = i as u32;
    }

    #[inline(always)]
    fn unlink(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        if p == NONE {
            let b = self.bucket_of(self.time[i]);
            self.heads[b] = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// Re-link everything with a new day width.
    fn rewidth(&mut self, width: f64) {
        if !(width.is_finite() && width > 0.0) {
            return;
        }
        self.width = width;
        self.inverse_width = 1.0 / width;
        self.heads.iter_mut().for_each(|h| *h = NONE);
        for i in 0..self.time.len() {
            self.link(i);
        }
        let earliest = self.time.iter().copied().fold(f64::INFINITY, f64::min);
        self.day = if earliest.is_finite() {
            self.day_of(earliest)
        } else {
            0
        };
        self.min_valid = false;
        self.searches = 0;
        self.days_advanced = 0;
    }

    /// Width that puts about two of the pending events in a day, from the
    /// spread of the pending finite times after the earliest.
    fn estimated_width(&self) -> Option<f64> {
        let finite = self.time.iter().copied().filter(|t| t.is_finite());
        let (mut count, mut earliest, mut sum) = (0usize, f64::INFINITY, 0.0);
        for t in finite {
            count += 1;
            earliest = earliest.min(t);
            sum += t;
        }
        if count < 2 {
            return None;
        }
        let mean_ahead = sum / count as f64 - earliest;
        (mean_ahead > 0.0).then(|| 2.0 * mean_ahead / count as f64)
    }

    /// Find the minimum by walking forward from the current day.
    fn search(&mut self) -> Option<(f64, u32)> {
        let buckets = self.mask + 1;
        let mut walked = 0u64;
        loop {
            let mut k = self.heads[(self.day & self.mask) as usize];
            let mut best = (f64::INFINITY, NONE);
            while k != NONE {
                let t = self.time[k as usize];
                if t < best.0 && self.day_of(t) <= self.day {
                    best = (t, k);
                }
                k = self.next[k as usize];
            }
            if best.1 != NONE {
                self.days_advanced += walked;
                return Some(best);
            }
            self.day = self.day.wrapping_add(1);
            walked += 1;
            if walked > buckets {
                // A whole year without an event: jump to the earliest one.
                let mut best = (f64::INFINITY, NONE);
                for (i, &t) in self.time.iter().enumerate() {
                    if t < best.0 {
                        best = (t, i as u32);
                    }
                }
                if best.1 == NONE {
                    return None;
                }
                self.day = self.day_of(best.0);
                self.days_advanced += walked;
                return Some(best);
            }
        }
    }
}

impl Scheduler for CalendarQueue {
    fn with_particles(n: usize) -> Self {
        let buckets = n.next_power_of_two().max(16);
        let mut heads = vec![NONE; buckets + 1];
        // all at +∞ in the last list
        let mut next = vec![NONE; n];
        let mut prev = vec![NONE; n];
        for i in 0..n {
            next[i] = if i + 1 < n { (i + 1) as u32 } else { NONE };
            prev[i] = if i > 0 { (i - 1) as u32 } else { NONE };
        }
        if n > 0 {
            heads[buckets] = 0;
        }
        CalendarQueue {
            time: vec![f64::INFINITY; n],
            next,
            prev,
            heads,
            mask: (buckets - 1) as u64,
            width: 1.0,
            inverse_width: 1.0,
            day: 0,
            min: (f64::INFINITY, NONE),
            min_valid: false,
            searches: 0,
            days_advanced: 0,
        }
    }

    fn rebuild(&mut self, times: impl Fn(usize) -> f64) {
        for i in 0..self.time.len() {
            self.time[i] = times(i);
        }
        let width = self.estimated_width().unwrap_or(self.width);
        self.width = f64::NAN; // force the re-link even for an equal width
        self.rewidth(width);
    }

    #[inline]
    fn peek(&mut self) -> Option<(f64, usize)> {
        if !self.min_valid {
            self.searches += 1;
            if self.searches as usize > self.time.len().max(64) {
                // Keep about two events per day as the event rate drifts.
                let per_day = self.searches as f64 / (self.days_advanced.max(1) as f64);
                if !(0.5..=8.0).contains(&per_day) {
                    let width = self.width * (2.0 / per_day).clamp(1e-3, 1e3);
                    self.rewidth(width);
                } else {
                    self.searches = 0;
                    self.days_advanced = 0;
                }
            }
            self.min = self.search().unwrap_or((f64::INFINITY, NONE));
            self.min_valid = true;
        }
        (self.min.1 != NONE).then_some((self.min.0, self.min.1 as usize))
    }

    #[inline]
    fn update(&mut self, particle: usize, time: f64) {
        self.unlink(particle);
        self.time[particle] = time;
        self.link(particle);
        if self.min_valid {
            if self.min.1 == particle as u32 {
                self.min_valid = false;
            } else if time < self.min.0 {
                self.min = (time, particle as u32);
            }
        }
        // Never schedule before the search position (rounding, or an
        // event "now" in an earlier day than the cached one).
        if time.is_finite() && self.day_of(time) < self.day {
            self.day = self.day_of(time);
        }
    }

    fn bytes_per_particle(&self) -> f64 {
        let n = self.time.len().max(1) as f64;
        (8.0 * self.time.len() as f64
            + 4.0 * (self.next.len() + self.prev.len() + self.heads.len()) as f64)
            / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Event-loop usage pattern: pop the minimum, reschedule it and a few
    /// others at later times; the popped sequence must equal the one from
    /// a plain linear search over the same keys (the reference).
    #[test]
    fn pops_in_time_order_under_event_loop_updates() {
        let n = 500;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut keys: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
        keys[7] = f64::INFINITY;
        let mut q = CalendarQueue::with_particles(n);
        q.rebuild(|i| keys[i]);
        let mut now = 0.0;
        for step in 0..20_000 {
            let (t, i) = q.peek().unwrap();
            let reference =
                keys.iter()
                    .enumerate()
                    .fold((f64::INFINITY, usize::MAX), |best, (k, &t)| {
                        if t < best.0 { (t, k) } else { best }
                    });
            assert_eq!(t, reference.0, "step {step}");
            assert!(t >= now);
            now = t;
            // slowing down over time: intervals grow 100-fold over the run
            let scale = 1.0 + step as f64 / 200.0;
            keys[i] = now + scale * rng.random_range(0.0..1.0);
            q.update(i, keys[i]);
            let other = rng.random_range(0..n);
            if other != i && keys[other].is_finite() {
                keys[other] = now + scale * rng.random_range(0.0..2.0);
                q.update(other, keys[other]);
            }
        }
    }
}
