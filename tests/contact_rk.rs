//! The Dormand–Prince 5(4) tableau and its dense output, on the harmonic
//! oscillator y″ = −y (exact solution cos t, −sin t): local error of one
//! step O(h⁶), of the dense output O(h⁵), of the embedded estimate O(h⁵).

use edgas::contact::rk::{self, System};

struct Oscillator;

impl System<2> for Oscillator {
    fn rhs(&self, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

fn errors(h: f64) -> (f64, f64, f64) {
    let y0 = [1.0, 0.0];
    let mut k1 = [0.0; 2];
    Oscillator.rhs(&y0, &mut k1);
    let step = rk::step(&Oscillator, &y0, &k1, h);
    let step_err = (step.y1[0] - h.cos())
        .abs()
        .max((step.y1[1] + h.sin()).abs());
    let mut dense_err: f64 = 0.0;
    for theta in [0.25, 0.5, 0.75] {
        let y = step.dense(theta);
        let t = theta * h;
        dense_err = dense_err
            .max((y[0] - t.cos()).abs())
            .max((y[1] + t.sin()).abs());
    }
    // The dense output reproduces both ends exactly.
    assert_eq!(step.dense(0.0), y0);
    assert!((step.dense(1.0)[0] - step.y1[0]).abs() < 1e-15);
    let estimate = step.err[0].abs().max(step.err[1].abs());
    (step_err, dense_err, estimate)
}

#[test]
fn dormand_prince_orders_on_the_oscillator() {
    // Reference: the exact solution; ratios E(h)/E(h/2) → 2^(p+1) for local
    // order p + 1 (tolerances one unit below the ideal exponent, since h is
    // not infinitesimal).
    let (s1, d1, e1) = errors(0.2);
    let (s2, d2, e2) = errors(0.1);
    assert!((s1 / s2).log2() > 5.5, "step: {}", (s1 / s2).log2());
    assert!((d1 / d2).log2() > 4.5, "dense: {}", (d1 / d2).log2());
    assert!((e1 / e2).log2() > 4.5, "estimate: {}", (e1 / e2).log2());
    // The estimate is of the 4th-order solution, larger than the true 5th-order error.
    assert!(e2 > s2);
}

/// The fused error norm of DOP853 (`dual_weighted_max`) against the plain
/// one (`weighted_max`, cross-multiplied, applied to each vector alone):
/// the same maxima to rounding (one multiplication by 1/size against a
/// division: ≤ 2 ulp apart), and the same special cases (size 0 with error
/// 0 skipped, size 0 with an error → ∞, a NaN or ∞ error → ∞).
#[test]
fn fused_error_norm_matches_the_plain_one() {
    // Deterministic pseudo-random values spanning many decades (a fixed LCG).
    let mut state = 12345_u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64;
        (u - 0.5) * 10f64.powf(-12.0 + 14.0 * u)
    };
    for _ in 0..1000 {
        let mut v = [[0.0; 4]; 5];
        for row in v.iter_mut() {
            for x in row.iter_mut() {
                *x = next();
            }
        }
        let scale = v[4].map(f64::abs);
        let (a, b) = rk::dual_weighted_max(&v[0], &v[1], &v[2], &v[3], &scale);
        let pa = rk::weighted_max(&v[0], &v[2], &v[3], &scale);
        let pb = rk::weighted_max(&v[1], &v[2], &v[3], &scale);
        assert!((a - pa).abs() <= 4.0 * f64::EPSILON * pa, "{a} vs {pa}");
        assert!((b - pb).abs() <= 4.0 * f64::EPSILON * pb, "{b} vs {pb}");
    }
    let zero = [0.0; 2];
    let one = [1.0; 2];
    // Size 0 and error 0: skipped.
    assert_eq!(
        rk::dual_weighted_max(&[0.0, 1e-3], &[0.0, 2e-3], &zero, &zero, &[0.0, 1.0]),
        (1e-3, 2e-3)
    );
    // Size 0 with an error: infinite.
    assert_eq!(
        rk::dual_weighted_max(&[1e-3, 0.0], &zero, &zero, &zero, &[0.0, 1.0]).0,
        f64::INFINITY
    );
    // A non-finite error: infinite.
    for bad in [f64::NAN, f64::INFINITY] {
        let (a, b) = rk::dual_weighted_max(&[bad, 0.0], &zero, &one, &one, &one);
        assert!(a == f64::INFINITY && b == f64::INFINITY);
    }
}
