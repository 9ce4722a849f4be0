//! The cooling-per-collision quadrature (theory::cooling) against the
//! closed form of the constant rule and against a Monte-Carlo average.

use edgas::theory::cooling::{Resolution, constant_cooling_per_collision, cooling_per_collision};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

#[test]
fn constant_rule_matches_the_closed_form() {
    // Reference: (1 − ε²)/3, derived in theory::cooling's module doc.
    for eps in [0.0, 0.3, 0.5, 0.9, 1.0] {
        for (t, m) in [(60.0, 4.775), (1e-3, 8.4e-3)] {
            let q = cooling_per_collision(
                |e, _v| [eps * (1.0 - e * e).sqrt(), e],
                t,
                m,
                Resolution::default(),
            );
            assert!(
                (q - constant_cooling_per_collision(eps)).abs() < 1e-12,
                "ε {eps}: {q}"
            );
        }
    }
}

/// A speed- and eccentricity-dependent rule with a known smooth shape.
fn rule(e: f64, v: f64) -> [f64; 2] {
    let eps = (-v / 3.0).exp() * (1.0 - 0.5 * e * e);
    [eps * (1.0 - e * e).sqrt(), e * (1.0 - 0.1 * e)]
}

#[test]
fn quadrature_converges_and_matches_a_monte_carlo_average() {
    let (t, m) = (1.0, 1.0);
    let at = |n| {
        cooling_per_collision(
            rule,
            t,
            m,
            Resolution {
                speed_nodes: n,
                angle_nodes: n,
            },
        )
    };
    // Convergence: successive resolutions agree ever better (self-check of
    // the quadrature, not a reference value).
    let (q16, q32, q64) = (at(16), at(32), at(64));
    eprintln!("quadrature: n = 16 {q16}, 32 {q32}, 64 {q64}");
    assert!(
        (q32 - q64).abs() <= (q16 - q64).abs().max(1e-14),
        "{q16} {q32} {q64}"
    );
    assert!((q32 - q64).abs() < 1e-10, "{q32} vs {q64}");
    // Reference: Monte-Carlo average of (1/3) s L(e, v) with s ~ Γ(2)
    // (s = −ln U1 − ln U2) and e = √U3, M = 4·10⁶ samples. Tolerance:
    // 5 standard errors estimated from the same samples.
    let mut rng = Pcg64::seed_from_u64(9);
    let samples = 4_000_000;
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    for _ in 0..samples {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = 1.0 - rng.random::<f64>();
        let s = -(u1.ln() + u2.ln());
        let e = rng.random::<f64>().sqrt();
        let v = (4.0 * t * s / m).sqrt();
        let [a, b] = rule(e, v);
        let x = s * (1.0 - a * a - b * b) / 3.0;
        sum += x;
        sum_sq += x * x;
    }
    let mean = sum / samples as f64;
    let standard_error = ((sum_sq / samples as f64 - mean * mean) / samples as f64).sqrt();
    assert!(
        (q64 - mean).abs() < 5.0 * standard_error,
        "quadrature {q64}, Monte Carlo {mean} ± {standard_error}"
    );
}
