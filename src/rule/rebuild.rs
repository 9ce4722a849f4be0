//! The outgoing state of the geometric rule (docs/geometric-rule.md), rebuilt from the
//! tabulated quantities so that the conservation laws hold by construction.
//!
//! Frame: n0 (the normal at first contact) and t0 (the unit vector of the
//! incoming tangential relative velocity); the incoming relative velocity
//! over v is (−c, e) with c = √(1−e²) (Eq. 13). The tabulated quantities are
//! - `p = sin φ*/e` and `q = (1 − cos φ*)/e²` (even in e, hence smooth in c
//!   near e = 0): the release normal n* ∝ (1 − e² q, e p), normalised;
//! - `ε* = g*·n*/(v c)` ∈ [0, 1]: the outgoing normal speed at separation l
//!   over the incoming one (≡ 1 for elastic laws, by law);
//! - `τ̂ = τ*/τ_s(v)`: the release time over the law's time scale.
//!
//! Pair angular momentum (Eq. 7: l e v at first contact, central forces)
//! fixes the tangential part of g* along t* = n*⊥ to e; ε* fixes its normal
//! part: g*/v = ε* c n* + e t*.

/// The rebuilt outgoing state, in units of v, in the (n0, t0) frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outgoing {
    /// Release normal n* = (cos φ*, sin φ*).
    pub normal: [f64; 2],
    /// Outgoing relative velocity g*/v = (g*·n0, g*·t0)/v.
    pub velocity: [f64; 2],
}

/// Rebuild n* and g*/v from (e, c, p, q, ε*). |n*| = 1 and g*·t* = e hold to
/// rounding, whatever the accuracy of p, q, ε*; |g*|² = ε*² c² + e².
#[inline]
pub fn rebuild(e: f64, c: f64, p: f64, q: f64, eps_star: f64) -> Outgoing {
    let nx = 1.0 - e * e * q;
    let ny = e * p;
    let inv = inverse_norm(nx * nx + ny * ny);
    let (nx, ny) = (nx * inv, ny * inv);
    let normal_speed = eps_star * c;
    // g* = ε* c n* + e t*, t* = (−n_y, n_x).
    Outgoing {
        normal: [nx, ny],
        velocity: [normal_speed * nx - e * ny, normal_speed * ny + e * nx],
    }
}

/// 1/√(1 + δ) for a squared norm 1 + δ. The interpolated n* is a unit vector
/// up to the table's error, so |δ| is tiny: below 1e-8, 1 − δ/2 is exact to
/// rounding (remainder 3δ²/8 < 3.8e-17); below 1e-5 the series
/// 1 − δ/2 + 3δ²/8 − 5δ³/16 is exact to rounding (remainder 35δ⁴/128 <
/// 3e-22 for |δ| < 1e-5) and spares a square root and a division; otherwise
/// the exact formula.
#[inline(always)]
fn inverse_norm(norm_sq: f64) -> f64 {
    let d = norm_sq - 1.0;
    if d.abs() < 1e-8 {
        // 3δ²/8 < 3.8e-17 < half an ulp of 1: the first-order term is exact
        // to rounding (the usual case: δ is the table's error in p, q).
        1.0 - 0.5 * d
    } else if d.abs() < 1e-5 {
        1.0 + d * (-0.5 + d * (0.375 - 0.3125 * d))
    } else {
        1.0 / norm_sq.sqrt()
    }
}

/// The tabulated pair (p, q) of a release rotation φ* at eccentricity e > 0.
pub fn rotation_quantities(e: f64, phi: f64) -> (f64, f64) {
    let half = (0.5 * phi).sin();
    (phi.sin() / e, 2.0 * half * half / (e * e))
}

/// ε* = g*·n*/(v c) from a solver outcome's φ* and g*/v (c > 0).
pub fn normal_restitution_at_release(
    c: f64,
    phi: f64,
    out_normal: f64,
    out_tangential: f64,
) -> f64 {
    let (s, co) = phi.sin_cos();
    (out_normal * co + out_tangential * s) / c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_norm_is_the_exact_formula_to_rounding() {
        // Reference: 1/√(1 + δ) evaluated directly, in each of the three
        // branches (first order, series, exact).
        for &d in &[
            0.0f64, 1e-16, -3e-12, 9.9e-9, -9.9e-9, 1.2e-8, -5e-7, 9.9e-6, 2e-5, -0.3, 1.5,
        ] {
            let exact = 1.0 / (1.0f64 + d).sqrt();
            let got = inverse_norm(1.0 + d);
            // 1 + d itself rounds (≤ 1.1e-16 relative); the series
            // remainders are below 3.8e-17; so 3 ulps of 1.
            assert!(
                (got - exact).abs() <= 3.0 * f64::EPSILON,
                "δ={d:e}: {got} vs {exact}"
            );
        }
    }
}
