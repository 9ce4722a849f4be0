//! Moments of a set of velocities.

use glam::DVec3;

/// Statistics of N equal-mass velocities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    /// granular temperature T = m⟨c²⟩/3 of the peculiar velocities c, J.
    pub temperature: f64,
    /// total kinetic energy Σ m v²/2, J.
    pub kinetic_energy: f64,
    /// |Σ m v| / (N m v_rms), v_rms = √⟨v²⟩ (0 for a gas at rest).
    pub momentum_error: f64,
    /// Sonine coefficient a2 = (3/5) ⟨c⁴⟩/⟨c²⟩² − 1 (0 for a Maxwellian).
    pub a2: f64,
}

/// Measure the moments of `velocities` (m/s) for particles of `mass` (kg).
pub fn measure(velocities: &[DVec3], mass: f64) -> Moments {
    let n = velocities.len().max(1) as f64;
    let mut sum = DVec3::ZERO;
    let mut sum_sq = 0.0;
    for v in velocities {
        sum += *v;
        sum_sq += v.length_squared();
    }
    let mean = sum / n;
    let (mut c2, mut c4) = (0.0, 0.0);
    for v in velocities {
        let c = (*v - mean).length_squared();
        c2 += c;
        c4 += c * c;
    }
    from_sums(n, mass, sum, sum_sq, [c2, c4])
}

/// The moments of N (`n`) velocities of particles of `mass` (kg) from
/// their sums: Σ v (m/s), Σ |v|² (m²/s²) and, of the peculiar velocities
/// c = v − Σv/N, [Σ |c|², Σ |c|⁴] (m²/s², m⁴/s⁴). Shared by [`measure`]
/// and the engine's running sums (`VelocitySums`), so both report the
/// same formulas.
pub(crate) fn from_sums(n: f64, mass: f64, sum: DVec3, sum_sq: f64, [c2, c4]: [f64; 2]) -> Moments {
    let (c2, c4) = (c2 / n, c4 / n);
    let v_rms = (sum_sq / n).max(0.0).sqrt();
    Moments {
        temperature: mass * c2 / 3.0,
        kinetic_energy: 0.5 * mass * sum_sq,
        momentum_error: if v_rms > 0.0 {
            sum.length() / (n * v_rms)
        } else {
            0.0
        },
        a2: if c2 > 0.0 {
            0.6 * c4 / (c2 * c2) - 1.0
        } else {
            0.0
        },
    }
}
