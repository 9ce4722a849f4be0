//! Running power sums of a set of equal-mass velocities, from which the
//! [`Moments`] of [`super::measure`] follow in O(1): the event engine
//! keeps them up to date at every change of a booked velocity, so a
//! statistics sample need not read the particles.
//!
//! # The algebra
//!
//! The sums are taken over w = v − r, the velocities relative to a fixed
//! reference velocity r (m/s; the mean when the sums were last built from
//! scratch, so that |w| is of the thermal speed even in a moving gas):
//!
//! | sum | units |
//! |---|---|
//! | N = number of velocities | 1 |
//! | S₁ = Σ w | m/s |
//! | S₂ = Σ \|w\|² | m²/s² |
//! | S₄ = Σ \|w\|⁴ | m⁴/s⁴ |
//! | S₃ = Σ \|w\|² w | m³/s³ |
//! | M = Σ w ⊗ w (symmetric, 6 components) | m²/s² |
//!
//! With δ = S₁/N (the mean of w, so the mean velocity is u = r + δ) and
//! the peculiar velocities c = v − u = w − δ:
//!
//! - Σ \|c\|² = S₂ − N \|δ\|²;
//! - Σ \|c\|⁴ = Σ (\|w\|² − 2 w·δ + \|δ\|²)²
//!   = S₄ − 4 δ·S₃ + 4 δᵀMδ + 2 \|δ\|² S₂ − 3 N \|δ\|⁴
//!   (the cross term −4 \|δ\|² Σ w·δ = −4 N \|δ\|⁴ joins the N \|δ\|⁴ of
//!   the square);
//! - Σ v = S₁ + N r, Σ \|v\|² = S₂ + 2 r·S₁ + N \|r\|².
//!
//! These are identities: the moments equal [`super::measure`]'s up to
//! rounding. Rounding: every addition or removal rounds each sum by at most
//! one ulp of its magnitude; after K changes since the sums were built the
//! error of a sum is at most ≈ K ε × (its largest magnitude meanwhile), ε
//! = `f64::EPSILON` (a random walk, ≈ √K ε × magnitude, in practice). In a
//! gas that has cooled by decades the sums are far below their earlier
//! magnitudes and the relative error grows accordingly: the engine
//! rebuilds them from scratch ([`VelocitySums::from_velocities`]) at every
//! full sample and at the end of a run.

use glam::DVec3;

use super::moments::Moments;

/// Number of running sums: S₁ (3), S₂, S₄, S₃ (3), M (6).
const TERMS: usize = 14;

/// The power sums of one relative velocity w (m/s), in the order
/// S₁ (x, y, z), S₂, S₄, S₃ (x, y, z), M (xx, yy, zz, xy, xz, yz).
#[inline(always)]
fn terms(w: DVec3) -> [f64; TERMS] {
    let s = w.length_squared();
    [
        w.x,
        w.y,
        w.z,
        s,
        s * s,
        s * w.x,
        s * w.y,
        s * w.z,
        w.x * w.x,
        w.y * w.y,
        w.z * w.z,
        w.x * w.y,
        w.x * w.z,
        w.y * w.z,
    ]
}

/// Running sums of N velocities (see the module's algebra). Cheap to
/// update: [`VelocitySums::replace_pair`] is what a collision costs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocitySums {
    /// number of velocities N.
    count: usize,
    /// reference velocity r, m/s.
    reference: DVec3,
    /// S₁ (m/s), S₂ (m²/s²), S₄ (m⁴/s⁴), S₃ (m³/s³), M (m²/s²), in the
    /// order of [`terms`].
    sums: [f64; TERMS],
}

impl Default for VelocitySums {
    fn default() -> Self {
        Self::empty(DVec3::ZERO)
    }
}

impl VelocitySums {
    /// No velocities yet, sums relative to `reference` (m/s).
    pub fn empty(reference: DVec3) -> Self {
        VelocitySums {
            count: 0,
            reference,
            sums: [0.0; TERMS],
        }
    }

    /// The sums of `velocities` (m/s) from scratch, relative to their mean.
    pub fn from_velocities(velocities: &[DVec3]) -> Self {
        let n = velocities.len().max(1) as f64;
        let mean = velocities.iter().copied().sum::<DVec3>() / n;
        let mut sums = Self::empty(mean);
        for &v in velocities {
            sums.add(v);
        }
        sums
    }

    /// Number of velocities N.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The reference velocity r, m/s.
    pub fn reference(&self) -> DVec3 {
        self.reference
    }

    /// Add velocity `v` (m/s).
    pub fn add(&mut self, v: DVec3) {
        let t = terms(v - self.reference);
        for (s, t) in self.sums.iter_mut().zip(t) {
            *s += t;
        }
        self.count += 1;
    }

    /// Remove velocity `v` (m/s), added before (else the sums describe no
    /// set of velocities).
    pub fn remove(&mut self, v: DVec3) {
        let t = terms(v - self.reference);
        for (s, t) in self.sums.iter_mut().zip(t) {
            *s -= t;
        }
        self.count -= 1;
    }

    /// Two velocities change (a collision, a release): `old` (m/s, both
    /// in the sums) become `new` (m/s). The change of each sum is formed
    /// first and added once (one rounding of the sum per pair event, not
    /// four). Out of line: inlined into the engine's event loop it made
    /// the loop's other code dearer, and so did a batch of pending events
    /// (BENCHMARKS.md, "Tried and not kept").
    #[inline(never)]
    pub fn replace_pair(&mut self, old: [DVec3; 2], new: [DVec3; 2]) {
        let r = self.reference;
        let (a, b) = (terms(new[0] - r), terms(new[1] - r));
        let (c, d) = (terms(old[0] - r), terms(old[1] - r));
        for k in 0..TERMS {
            self.sums[k] += (a[k] + b[k]) - (c[k] + d[k]);
        }
    }

    /// The moments of the velocities for particles of `mass` (kg), as
    /// [`super::measure`] defines them (and with its values for no
    /// velocities: all zero).
    pub fn moments(&self, mass: f64) -> Moments {
        let n = self.count.max(1) as f64;
        let s = &self.sums;
        let s1 = DVec3::new(s[0], s[1], s[2]);
        let (s2, s4) = (s[3], s[4]);
        let s3 = DVec3::new(s[5], s[6], s[7]);
        // δᵀMδ with M symmetric
        let delta = s1 / n;
        let quadratic = s[8] * delta.x * delta.x
            + s[9] * delta.y * delta.y
            + s[10] * delta.z * delta.z
            + 2.0
                * (s[11] * delta.x * delta.y
                    + s[12] * delta.x * delta.z
                    + s[13] * delta.y * delta.z);
        let d2 = delta.length_squared();
        let c2 = s2 - n * d2;
        let c4 = s4 - 4.0 * delta.dot(s3) + 4.0 * quadratic + 2.0 * d2 * s2 - 3.0 * n * d2 * d2;
        let r = self.reference;
        let sum_v = s1 + n * r;
        let sum_sq = s2 + 2.0 * r.dot(s1) + n * r.length_squared();
        super::moments::from_sums(n, mass, sum_v, sum_sq, [c2, c4])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::measure;
    use rand::{RngExt, SeedableRng};
    use rand_distr::{Distribution, StandardNormal};
    use rand_pcg::Pcg64;

    const EPS: f64 = f64::EPSILON;

    /// Maxwellian-like velocities (unit variance per axis) around `mean`,
    /// with every fourth speed scaled by 3 (a2 well away from 0).
    fn velocities(n: usize, mean: DVec3, rng: &mut Pcg64) -> Vec<DVec3> {
        (0..n)
            .map(|k| {
                let g = |rng: &mut Pcg64| -> f64 { StandardNormal.sample(rng) };
                let c = DVec3::new(g(rng), g(rng), g(rng));
                mean + if k % 4 == 0 { 3.0 * c } else { c }
            })
            .collect()
    }

    /// The largest magnitudes of the sums over the states a test looked
    /// at: Σ|w|² and Σ|w|⁴ (w = v − reference).
    #[derive(Default)]
    struct Peak {
        w2: f64,
        w4: f64,
    }

    impl Peak {
        fn track(&mut self, set: &[DVec3], r: DVec3) {
            let w2: f64 = set.iter().map(|v| (*v - r).length_squared()).sum();
            let w4: f64 = set.iter().map(|v| (*v - r).length_squared().powi(2)).sum();
            self.w2 = self.w2.max(w2);
            self.w4 = self.w4.max(w4);
        }
    }

    /// Compare the running moments with `measure` (the reference, two
    /// passes from scratch) of the same set. Tolerance from f64 round-off:
    /// each of the `ops` changes of the sums (every velocity added, removed
    /// or replaced) and each of the N additions of `measure`'s own sums
    /// rounds a sum by at most ε × its magnitude, so a sum is off by at
    /// most (ops + N) ε × its largest magnitude meanwhile (`peak`, over the
    /// states the test looked at; a worst-case bound, the actual errors
    /// grow like √ops); a factor 4 covers the few roundings of the closing
    /// algebra. Each moment's tolerance propagates these errors through
    /// its formula (the magnitudes of its terms, below).
    fn assert_close(
        sums: &VelocitySums,
        set: &[DVec3],
        mass: f64,
        ops: usize,
        peak: &mut Peak,
        label: &str,
    ) {
        let r = sums.reference();
        peak.track(set, r);
        let (w2, w4) = (peak.w2, peak.w4);
        let got = sums.moments(mass);
        let want = measure(set, mass);
        let n = set.len() as f64;
        let v2: f64 = set.iter().map(|v| v.length_squared()).sum();
        let delta = (set.iter().copied().sum::<DVec3>() / n - r).length();
        // Σ|c|² and Σ|c|⁴ of the set
        let c2 = 3.0 * want.temperature / mass * n;
        let c4 = (want.a2 + 1.0) / 0.6 * c2 * c2 / n;
        let bound = 4.0 * (ops as f64 + n) * EPS;
        // S₁'s error, m/s: ≤ bound × Σ|w| ≤ bound × √(N Σ|w|²)
        let s1_err = bound * (n * w2).sqrt();
        // T: Σ|c|² = S₂ − |S₁|²/N
        let t_tol = bound * w2 + 2.0 * delta * s1_err;
        assert!(
            (got.temperature - want.temperature).abs() * 3.0 / mass * n <= t_tol,
            "{label}: T {} vs {} (tolerance {t_tol:e} on Σ|c|² = {c2})",
            got.temperature,
            want.temperature
        );
        // E: Σ|v|² = S₂ + 2 r·S₁ + N|r|²
        let e_tol = bound * (w2 + n * r.length_squared()) + 2.0 * r.length() * s1_err;
        assert!(
            (got.kinetic_energy - want.kinetic_energy).abs() * 2.0 / mass <= e_tol,
            "{label}: E {} vs {} (tolerance {e_tol:e} on Σ|v|² = {v2})",
            got.kinetic_energy,
            want.kinetic_energy
        );
        // Σ|c|⁴ = S₄ − 4 δ·S₃ + 4 δᵀMδ + 2|δ|² S₂ − 3N|δ|⁴: the sums' errors
        // times the magnitudes of their terms (|S₃| ≤ √(Σ|w|² Σ|w|⁴),
        // |M| ≤ Σ|w|²), plus δ's error (S₁'s over N) times ∂Σ|c|⁴/∂δ =
        // −4 Σ|c|² c, |Σ|c|² c| ≤ √(Σ|c|² Σ|c|⁴)
        let s3 = (w2 * w4).sqrt();
        let c4_tol = bound
            * (w4 + 4.0 * delta * s3 + 6.0 * delta * delta * w2 + 3.0 * n * delta.powi(4))
            + 4.0 * s1_err / n * (c2 * c4).sqrt();
        // a2 = 0.6 N Σ|c|⁴ / (Σ|c|²)² − 1
        let a2_tol = if c2 > 0.0 {
            0.6 * n * c4 / (c2 * c2) * (c4_tol / c4 + 2.0 * t_tol / c2)
        } else {
            0.0 // one velocity: no spread, both give 0
        };
        assert!(
            (got.a2 - want.a2).abs() <= a2_tol,
            "{label}: a2 {} vs {} (tolerance {a2_tol:e})",
            got.a2,
            want.a2
        );
        // momentum error |Σv| / √(N Σ|v|²): S₁'s error, N r's rounding and
        // measure's own sum (≤ bound × Σ|v| ≤ bound × √(N Σ|v|²))
        let p_tol = (s1_err + bound * n * r.length()) / (n * v2).sqrt() + bound;
        assert!(
            (got.momentum_error - want.momentum_error).abs() <= p_tol,
            "{label}: momentum error {} vs {} (tolerance {p_tol:e})",
            got.momentum_error,
            want.momentum_error
        );
    }

    #[test]
    fn built_from_scratch_agree_with_measure() {
        let mut rng = Pcg64::seed_from_u64(1);
        for (n, mean) in [
            (1, DVec3::new(0.3, -0.2, 0.1)),
            (2, DVec3::ZERO),
            (10, DVec3::new(5.0, 0.0, 0.0)),
            (1000, DVec3::new(0.01, 0.02, -0.03)),
            (50_000, DVec3::new(-40.0, 10.0, 3.0)),
        ] {
            let set = velocities(n, mean, &mut rng);
            let sums = VelocitySums::from_velocities(&set);
            assert_eq!(sums.len(), n);
            let label = format!("N = {n}");
            assert_close(&sums, &set, 2.5, n, &mut Peak::default(), &label);
        }
        assert_eq!(
            VelocitySums::from_velocities(&[]).moments(1.0),
            measure(&[], 1.0)
        );
    }

    #[test]
    fn additions_removals_and_pair_changes_track_the_set() {
        let mut rng = Pcg64::seed_from_u64(2);
        let mut peak = Peak::default();
        // a reference far from the set's mean: every δ term of the
        // algebra is large here
        let mut sums = VelocitySums::empty(DVec3::new(2.0, -1.0, 0.5));
        let mut set = velocities(4000, DVec3::new(0.5, 0.25, -0.75), &mut rng);
        for &v in &set {
            sums.add(v);
        }
        let mut ops = set.len();
        assert_close(&sums, &set, 1.0, ops, &mut peak, "after adding");
        // remove 1000 at random places, add 500 of another mean
        for _ in 0..1000 {
            let k = rng.random_range(0..set.len());
            sums.remove(set.swap_remove(k));
        }
        for v in velocities(500, DVec3::new(-1.0, 0.0, 2.0), &mut rng) {
            sums.add(v);
            set.push(v);
        }
        ops += 1500;
        assert_eq!(sums.len(), set.len());
        assert_close(
            &sums,
            &set,
            1.0,
            ops,
            &mut peak,
            "after removing and adding",
        );
        // 200 000 pair changes: random pairs, inelastic collisions along
        // random normals (ε = 0.7, momentum conserved), which cool the set
        // by about a decade; the peak magnitudes are tracked every 1000
        for step in 1..=200_000 {
            let i = rng.random_range(0..set.len());
            let j = (i + 1 + rng.random_range(0..set.len() - 1)) % set.len();
            let (vi, vj) = (set[i], set[j]);
            let g = vj - vi;
            let normal = velocities(1, DVec3::ZERO, &mut rng)[0].normalize();
            let dv = normal * (0.5 * 1.7 * -g.dot(normal)).max(0.0);
            set[i] = vi - dv;
            set[j] = vj + dv;
            sums.replace_pair([vi, vj], [set[i], set[j]]);
            ops += 4;
            if step % 1000 == 0 {
                peak.track(&set, sums.reference());
            }
            if step % 40_000 == 0 {
                assert_close(&sums, &set, 1.0, ops, &mut peak, &format!("step {step}"));
            }
        }
        let cooled = measure(&set, 1.0).temperature;
        assert!(cooled < 0.3, "the set cooled from T = 3: T = {cooled}");
    }
}
