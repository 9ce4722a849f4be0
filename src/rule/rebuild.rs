//! The outgoing state of the geometric rule (DESIGN.md §3), rebuilt from the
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
/// up to the table's error, so |δ| is tiny: then the series
/// 1 − δ/2 + 3δ²/8 − 5δ³/16 is exact to rounding (remainder 35δ⁴/128 <
/// 3e-22 for |δ| < 1e-5) and spares a square root and a division; otherwise
/// the exact formula.
#[inline(always)]
fn inverse_norm(norm_sq: f64) -> f64 {
    let d = norm_sq - 1.0;
    if d.abs() < 1e-5 {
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
