//! Which collisions go to `/collisions`: a uniform random sample of at most
//! `collisions_sampled` out of all the collisions of a run, whose number is
//! not known in advance (reservoir sampling, Algorithm L: K.-H. Li, ACM
//! Trans. Math. Softw. 20, 481 (1994)).
//!
//! Every collision has the same probability K/N of being kept. Algorithm L
//! draws random numbers only when a collision is kept, about
//! K (1 + ln(N/K)) times for N collisions, so the engine pays one counter
//! comparison per collision and builds a [`CollisionRecord`] only for those
//! [`CollisionSampler::offer`] accepts. The kept records are written at the
//! end of the run, in time order.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::mcap_records::CollisionRecord;

/// A reservoir of at most `capacity` collision records.
pub struct CollisionSampler {
    capacity: usize,
    seen: u64,
    next_kept: u64,
    w: f64,
    rng: Pcg64,
    slot: Option<usize>,
    kept: Vec<CollisionRecord>,
}

impl CollisionSampler {
    /// A sampler keeping at most `capacity` records (0: none), drawing from
    /// a PCG-64 generator seeded with `seed` (derive it from the run's seed;
    /// the same seed and collision sequence keep the same records).
    pub fn new(capacity: usize, seed: u64) -> CollisionSampler {
        let mut rng = Pcg64::seed_from_u64(seed);
        let w = if capacity > 0 {
            (open_unit(&mut rng).ln() / capacity as f64).exp()
        } else {
            0.0
        };
        let mut sampler = CollisionSampler {
            capacity,
            seen: 0,
            next_kept: capacity as u64,
            w,
            rng,
            slot: None,
            kept: Vec::with_capacity(capacity),
        };
        if capacity > 0 {
            sampler.next_kept += sampler.skip();
        }
        sampler
    }

    /// Count one collision; `true` if it is kept, and then the caller must
    /// hand its record to [`CollisionSampler::keep`] before the next offer.
    pub fn offer(&mut self) -> bool {
        let index = self.seen;
        self.seen += 1;
        if (index as usize) < self.capacity && self.kept.len() < self.capacity {
            self.slot = None;
            return true;
        }
        if self.capacity == 0 || index != self.next_kept {
            return false;
        }
        let slot = self.rng.random_range(0..self.capacity);
        self.slot = Some(slot);
        self.w *= (open_unit(&mut self.rng).ln() / self.capacity as f64).exp();
        self.next_kept += 1 + self.skip();
        true
    }

    /// Keep the record of the collision just accepted by `offer`.
    pub fn keep(&mut self, record: CollisionRecord) {
        match self.slot.take() {
            Some(slot) => self.kept[slot] = record,
            None if self.kept.len() < self.capacity => self.kept.push(record),
            None => {} // not accepted by offer: ignore
        }
    }

    /// Collisions counted so far.
    pub fn seen(&self) -> u64 {
        self.seen
    }

    /// The kept records, in time order.
    pub fn into_sorted(mut self) -> Vec<CollisionRecord> {
        self.kept.sort_by(|a, b| a.time.total_cmp(&b.time));
        self.kept
    }

    /// Geometric skip of Algorithm L: floor(ln u / ln(1 − W)).
    fn skip(&mut self) -> u64 {
        let u = open_unit(&mut self.rng);
        let skip = (u.ln() / (1.0 - self.w).ln()).floor();
        if skip.is_finite() && skip >= 0.0 {
            // Saturates far beyond any run's collision count.
            skip.min(u64::MAX as f64 / 2.0) as u64
        } else {
            0
        }
    }
}

/// A uniform number in the open interval (0, 1).
fn open_unit(rng: &mut Pcg64) -> f64 {
    ((rng.random::<u64>() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: u64) -> CollisionRecord {
        CollisionRecord {
            time: i as f64,
            eccentricity: 0.5,
            impact_speed: 1.0,
            rule: "constant".to_string(),
            eps_n_hs: 0.9,
            energy_lost: 0.0,
        }
    }

    fn sample(n: u64, k: usize, seed: u64) -> (Vec<u64>, u64) {
        let mut sampler = CollisionSampler::new(k, seed);
        let mut accepted = 0;
        for i in 0..n {
            if sampler.offer() {
                accepted += 1;
                sampler.keep(record(i));
            }
        }
        let kept = sampler
            .into_sorted()
            .iter()
            .map(|r| r.time as u64)
            .collect();
        (kept, accepted)
    }

    #[test]
    fn fewer_collisions_than_capacity_are_all_kept() {
        assert_eq!(sample(5, 10, 1).0, [0, 1, 2, 3, 4]);
        assert_eq!(sample(0, 10, 1).0, Vec::<u64>::new());
        assert_eq!(sample(100, 0, 1), (vec![], 0));
    }

    #[test]
    fn kept_records_are_distinct_sorted_and_capacity_many() {
        let (kept, _) = sample(100_000, 50, 2);
        assert_eq!(kept.len(), 50);
        assert!(kept.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn every_collision_is_equally_likely_to_be_kept() {
        // N = 1000 collisions, K = 10 kept, T = 20 000 seeds. Each
        // collision is kept in each trial with probability p = K/N, so its
        // count c is Binomial(T, p): mean Tp = 200, variance Tp(1 − p).
        // Then Σ (c − Tp)² / Tp has mean N(1 − p) = 990 and, being close to
        // chi-square, sd ≈ √(2 · 990) ≈ 44.5. Accept mean ± 5 sd.
        let (n, k, trials) = (1000u64, 10usize, 20_000u64);
        let mut counts = vec![0u64; n as usize];
        for seed in 0..trials {
            for i in sample(n, k, 1_000_000 + seed).0 {
                counts[i as usize] += 1;
            }
        }
        let expected = trials as f64 * k as f64 / n as f64;
        let chi2: f64 = counts
            .iter()
            .map(|&c| (c as f64 - expected).powi(2) / expected)
            .sum();
        assert!(
            (990.0 - 5.0 * 44.5..=990.0 + 5.0 * 44.5).contains(&chi2),
            "chi2 = {chi2}"
        );
        // The first and the last tenth are kept equally often: each tenth's
        // total is ≈ Binomial(T·K, 1/10) around 20 000, sd ≈ √(200 000 · 0.09)
        // ≈ 134 (they are nearly independent); allow 5 sd on the difference
        // (sd √2 · 134 ≈ 190).
        let first: u64 = counts[..100].iter().sum();
        let last: u64 = counts[900..].iter().sum();
        assert!(
            (first as f64 - last as f64).abs() < 5.0 * 190.0,
            "{first} vs {last}"
        );
    }

    #[test]
    fn random_numbers_are_drawn_only_when_keeping() {
        // Accepted offers = K + Σ_{i=K+1}^{N} K/i in expectation (item i is
        // kept with probability K/i), ≈ 100 (1 + ln(10^4)) = 1021 for
        // N = 10^6, K = 100; the variance Σ K/i (1 − K/i) ≈ 921, sd ≈ 30.
        // Accept the exact sum ± 5 sd.
        let (n, k) = (1_000_000u64, 100usize);
        let expected: f64 = k as f64 + (k as u64 + 1..=n).map(|i| k as f64 / i as f64).sum::<f64>();
        let (_, accepted) = sample(n, k, 3);
        assert!(
            (accepted as f64 - expected).abs() < 5.0 * 30.4,
            "{accepted} vs {expected}"
        );
    }

    #[test]
    fn same_seed_keeps_the_same_collisions() {
        assert_eq!(sample(10_000, 20, 4), sample(10_000, 20, 4));
        assert_ne!(sample(10_000, 20, 4).0, sample(10_000, 20, 5).0);
    }
}
