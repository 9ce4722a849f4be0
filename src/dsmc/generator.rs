//! The DSMC sampler's random numbers: Lehmer's multiplicative congruential
//! generator on 128 bits with a 64-bit multiplier, output the high 64 bits
//! of the state (D. H. Lehmer, Ann. Comput. Lab. Harvard 26 (1951) 141).
//! This is "lehmer64" of D. Lemire's testingRNG collection, with its
//! multiplier 0xda942042e4dd58b5 (which that code attributes to the
//! tables of P. L'Ecuyer, Math. Comp. 68 (1999) 249); Lemire reports that
//! it passes TestU01's BigCrush ("The fastest conventional random number
//! generator that can pass Big Crush?", lemire.me, 2019).
//!
//! Why not rand_pcg's Pcg64Mcg (the same 128-bit MCG, with a 128-bit
//! multiplier and the XSL-RR output permutation): a draw here is one
//! 64 × 128-bit multiply (three instructions), against about ten, and the
//! sampler makes ≈ 11 draws per collision (BENCHMARKS.md, "DSMC"). The state is odd, so the period is 2¹²⁶.
//! Deterministic: the state comes from the seed alone (through Pcg64Mcg).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

const MULTIPLIER: u64 = 0xda94_2042_e4dd_58b5;

/// The generator; see the module doc.
#[derive(Clone, Debug)]
pub struct Lehmer64 {
    state: u128,
}

impl Lehmer64 {
    /// A generator whose odd 128-bit state is two draws of
    /// Pcg64Mcg::seed_from_u64(`seed`).
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut seeder = Pcg64Mcg::seed_from_u64(seed);
        let hi = seeder.next_u64() as u128;
        let lo = seeder.next_u64() as u128;
        Lehmer64 {
            state: (hi << 64 | lo) | 1,
        }
    }

    /// 64 uniform random bits.
    #[inline(always)]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_mul(MULTIPLIER as u128);
        (self.state >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_the_recurrence_and_stays_odd() {
        // Reference: the definition x_{k+1} = a x_k mod 2¹²⁸, output
        // ⌊x_{k+1} / 2⁶⁴⌋, computed here by schoolbook 64-bit limbs.
        let mut g = Lehmer64::seed_from_u64(7);
        let (mut hi, mut lo) = ((g.state >> 64) as u64, g.state as u64);
        assert_eq!(lo & 1, 1);
        for _ in 0..1000 {
            let p = lo as u128 * MULTIPLIER as u128;
            lo = p as u64;
            hi = ((p >> 64) as u64).wrapping_add(hi.wrapping_mul(MULTIPLIER));
            assert_eq!(g.next_u64(), hi);
            assert_eq!(lo & 1, 1);
        }
    }

    #[test]
    fn bits_are_balanced() {
        // Reference: each output bit is 1 with probability 1/2; over
        // K = 10⁵ draws a bit's count has σ = √K/2 ≈ 158; tolerance 5σ.
        let mut g = Lehmer64::seed_from_u64(1);
        let mut ones = [0u32; 64];
        for _ in 0..100_000 {
            let x = g.next_u64();
            for (b, n) in ones.iter_mut().enumerate() {
                *n += ((x >> b) & 1) as u32;
            }
        }
        for (b, n) in ones.iter().enumerate() {
            assert!((*n as f64 - 50_000.0).abs() < 5.0 * 158.0, "bit {b}: {n}");
        }
    }
}
