//! Cooling per collision of a granular gas at a Maxwellian, for any
//! collision rule.
//!
//! With C = 2 × collisions / N and E = (3/2) N T, each collision removes
//! ΔE = (m/4) v² L(e, v), L = 1 − |g'|²/v², so
//!   −d ln T / dC = ⟨ΔE⟩ / (3T),
//! the average taken over collisions: relative speeds v Maxwellian (mass
//! m/2) weighted by v, i.e. ∝ v³ exp(−m v²/4T) dv, and eccentricity with
//! dp/de = 2e. In s = m v²/(4T) the speed weight is s e^{−s} ds and
//! ⟨ΔE⟩ = T ⟨s L⟩, so
//!   −d ln T / dC = (1/3) ∫₀^∞ s² e^{−s} ds ∫₀^{π/2} sin 2θ L(sin θ, v(s)) dθ,
//! with θ = asin e (a grazing-resolving variable, cf. docs/rule-table.md; 2e de =
//! sin 2θ dθ). The rule depends smoothly on v ∝ √s, not on s, so
//! Gauss–Laguerre in s converges only algebraically (measured: 5·10⁻⁷
//! between 32 and 64 nodes for a rule analytic in v). The speed variable is
//! therefore y = √s = v √(m/4T): s² e^{−s} ds = 2 y⁵ e^{−y²} dy, integrated
//! by Gauss–Legendre on [0, 12] (the tail beyond is below 1e-55), which
//! converges exponentially for rules analytic in v; θ by Gauss–Legendre.
//! For the constant rule L = (1 − e²)(1 − ε²) and the result is
//! (1 − ε²)/3.

use std::f64::consts::FRAC_PI_2;

use super::gas;

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the three-term
/// recurrence; exact for polynomials of degree ≤ 2n − 1).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 0.0;
        for _ in 0..100 {
            let (mut p1, mut p2) = (1.0, 0.0);
            for j in 0..n {
                let p3 = p2;
                p2 = p1;
                p1 = ((2 * j + 1) as f64 * z * p2 - j as f64 * p3) / (j + 1) as f64;
            }
            derivative = n as f64 * (z * p1 - p2) / (z * z - 1.0);
            let step = p1 / derivative;
            z -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let weight = 2.0 / ((1.0 - z * z) * derivative * derivative);
        w[i] = weight;
        w[n - 1 - i] = weight;
    }
    (x, w)
}

/// Generalised Gauss–Laguerre nodes and weights for the weight s² e^{−s}
/// on [0, ∞) (α = 2; Newton with the starting guesses of Stroud & Secrest
/// as in Numerical Recipes §4.5; exact for polynomials of degree ≤ 2n − 1).
/// Reliable up to n ≈ 100.
pub fn gauss_laguerre_alpha2(n: usize) -> (Vec<f64>, Vec<f64>) {
    let alpha = 2.0;
    let nf = n as f64;
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut z: f64 = 0.0;
    for i in 0..n {
        if i == 0 {
            z = (1.0 + alpha) * (3.0 + 0.92 * alpha) / (1.0 + 2.4 * nf + 1.8 * alpha);
        } else if i == 1 {
            z += (15.0 + 6.25 * alpha) / (1.0 + 0.9 * alpha + 2.5 * nf);
        } else {
            let ai = (i - 1) as f64;
            z += ((1.0 + 2.55 * ai) / (1.9 * ai) + 1.26 * ai * alpha / (1.0 + 3.5 * ai))
                * (z - x[i - 2])
                / (1.0 + 0.3 * alpha);
        }
        let (mut derivative, mut previous) = (0.0, 0.0);
        for _ in 0..200 {
            let (mut p1, mut p2) = (1.0, 0.0);
            for j in 1..=n {
                let p3 = p2;
                p2 = p1;
                let jf = j as f64;
                p1 = ((2.0 * jf - 1.0 + alpha - z) * p2 - (jf - 1.0 + alpha) * p3) / jf;
            }
            derivative = (nf * p1 - (nf + alpha) * p2) / z;
            previous = p2;
            let step = p1 / derivative;
            z -= step;
            if step.abs() <= 1e-15 * z.abs() {
                break;
            }
        }
        x[i] = z;
        // Γ(n + α)/Γ(n) = n (n + 1) for α = 2.
        w[i] = -(nf + 1.0) / (derivative * previous);
    }
    (x, w)
}

/// Quadrature resolution of [`cooling_per_collision`].
#[derive(Clone, Copy, Debug)]
pub struct Resolution {
    /// Gauss–Legendre nodes in y = v √(m/4T) on [0, 12].
    pub speed_nodes: usize,
    /// Gauss–Legendre nodes in θ = asin e.
    pub angle_nodes: usize,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution {
            speed_nodes: 64,
            angle_nodes: 48,
        }
    }
}

/// −d ln T / dC at a Maxwellian of temperature `temperature` (J) for
/// particles of `mass` (kg), for the rule `outgoing(e, v)` =
/// (g'·n0/v, g'·t0/v) (v in m/s). See the module doc for the integral.
pub fn cooling_per_collision<F: FnMut(f64, f64) -> [f64; 2]>(
    mut outgoing: F,
    temperature: f64,
    mass: f64,
    resolution: Resolution,
) -> f64 {
    const Y_MAX: f64 = 12.0;
    let (yn, wy) = gauss_legendre(resolution.speed_nodes);
    let (x, wx) = gauss_legendre(resolution.angle_nodes);
    let mut total = 0.0;
    for (yi, wyi) in yn.iter().zip(&wy) {
        let y = 0.5 * Y_MAX * (yi + 1.0);
        let ws = wyi * 0.5 * Y_MAX * 2.0 * y.powi(5) * (-y * y).exp();
        let v = y * (4.0 * temperature / mass).sqrt();
        let mut inner = 0.0;
        for (xi, wi) in x.iter().zip(&wx) {
            let theta = FRAC_PI_2 * 0.5 * (xi + 1.0);
            let [a, b] = outgoing(theta.sin(), v);
            inner += wi * (2.0 * theta).sin() * (1.0 - a * a - b * b);
        }
        total += ws * inner * FRAC_PI_2 * 0.5;
    }
    total / 3.0
}

/// Constant ε at a Maxwellian: −d ln T/dC = (1 − ε²)/3.
pub fn constant_cooling_per_collision(restitution: f64) -> f64 {
    (1.0 - restitution * restitution) / 3.0
}

/// Constant ε in the homogeneous cooling (scaling) state with the
/// van Noije–Ernst a2: −d ln T/dC = (1 − ε²)(1 + 3a2/16)/(3(1 − a2/16)).
pub fn scaling_state_cooling_per_collision(restitution: f64) -> f64 {
    -gas::log_temperature_per_collision(restitution, gas::van_noije_ernst_a2(restitution))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadrature_moments() {
        // ∫₀^∞ s^{2+k} e^{−s} ds = (k + 2)! (Γ function), exact for
        // k ≤ 2n − 1; ∫₋₁¹ x^{2k} dx = 2/(2k + 1).
        for n in [4, 16, 48, 96] {
            let (s, w) = gauss_laguerre_alpha2(n);
            for (k, want) in [(0, 2.0), (1, 6.0), (2, 24.0), (3, 120.0), (5, 5040.0)] {
                let got: f64 = s.iter().zip(&w).map(|(s, w)| w * s.powi(k)).sum();
                assert!((got / want - 1.0).abs() < 1e-12, "n {n} k {k}: {got}");
            }
            let (x, w) = gauss_legendre(n);
            for k in 0..4 {
                let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(2 * k)).sum();
                assert!(
                    (got - 2.0 / (2 * k + 1) as f64).abs() < 1e-13,
                    "n {n} k {k}"
                );
            }
        }
    }
}
