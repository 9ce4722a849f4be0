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
