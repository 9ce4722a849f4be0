//! The table's grid: two log-linear axes and the local cubic stencils that
//! interpolate on them.
//!
//! A log-linear axis covers u = value/base ∈ [1, 2^K] with K binades
//! [2^k, 2^{k+1}], each holding M equally spaced intervals (the end nodes
//! are shared by neighbouring binades). The node spacing is proportional to
//! the value — a logarithmic grid — yet a position is found from the bits of
//! the f64 (exponent = binade, mantissa = place in it), with no logarithm.
//! Stencils stay inside one binade, where the map from u to the node index
//! is affine, so the interpolant is as accurate as on a uniform grid.
//!
//! - Eccentricity: t = tan(ψ/2) = c/(1 + e) with ψ = arccos e the angle of
//!   the incoming velocity to the tangent plane and c = √(1−e²) (Eq. 13);
//!   u = (t + b)/b. Quantities even in e are analytic in ψ at e = 0 (ψ = π/2,
//!   t = 1); near grazing (t ≈ c/2 → 0) they depend on c through c/s(v),
//!   s(v) the grazing angle where the centrifugal term takes over the
//!   contact. u is linear in t for t ≲ b = max(s(VMIN)/2, 2^-20) and
//!   logarithmic above (the floor keeps every node an f64 e < 1: see
//!   `build::MIN_CROSSOVER`),
//!   so every scale between b and 1 is resolved alike (a plain θ = asin e
//!   grid would need ~1/s(VMIN) nodes).
//! - Speed: u = v/base, base ≤ VMIN chosen so that base·2^K = VMAX.

/// A log-linear axis: `binades` binades of `per_binade` intervals over
/// u = value/base ∈ [1, 2^binades].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogLinearAxis {
    pub base: f64,
    pub binades: u32,
    pub per_binade: usize,
}

impl LogLinearAxis {
    /// Number of nodes K·M + 1.
    pub fn count(&self) -> usize {
        self.binades as usize * self.per_binade + 1
    }

    /// Largest value covered, base·2^K.
    pub fn top(&self) -> f64 {
        self.base * 2f64.powi(self.binades as i32)
    }

    /// The value at node index `index` + `offset` (offset ∈ [0, 1) for
    /// midpoints), i.e. base·2^k·(1 + (j + offset)/M), index = k M + j.
    pub fn value(&self, index: usize, offset: f64) -> f64 {
        let m = self.per_binade;
        let (mut k, mut j) = (index / m, index % m);
        if k == self.binades as usize {
            k -= 1;
            j = m;
        }
        self.base * 2f64.powi(k as i32) * (1.0 + (j as f64 + offset) / m as f64)
    }

    /// Global start index of the P-node stencil and the local coordinate
    /// a ∈ [0, P−1] of u = value/base ∈ [1, 2^K] (not checked); the
    /// stencil is centred on the cell of u and stays inside its binade.
    #[inline(always)]
    pub fn locate<const P: usize>(&self, u: f64) -> (usize, f64) {
        // Signed integers throughout: i64 ↔ f64 conversions are single
        // instructions on x86-64, usize ↔ f64 ones are not.
        let bits = u.to_bits();
        let mut k = (bits >> 52) as i64 - 1023;
        let mut frac = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000) - 1.0;
        let binades = self.binades as i64;
        if k >= binades {
            // u = 2^K exactly: the last node of the last binade.
            k = binades - 1;
            frac = 1.0;
        }
        let m = self.per_binade as i64;
        let s = frac * m as f64;
        // The cell is ⌊s⌋ capped at m − 1. Clamping s first (NaN → 0)
        // makes the truncation exact and in range, so it needs none of the
        // saturation code of `as` (two compares and moves fewer).
        let clamped = s.max(0.0).min((m - 1) as f64);
        // SAFETY: clamped is finite and in [0, m − 1], m ≤ 2^16: it fits i64.
        let cell = unsafe { clamped.to_int_unchecked::<i64>() };
        let start = (cell - (P as i64 / 2 - 1)).max(0).min(m + 1 - P as i64);
        ((k * m + start) as usize, s - start as f64)
    }
}

/// Lagrange weights through nodes 0 … P−1 at a (P = 4: cubic, 6: quintic).
#[inline(always)]
pub fn weights<const P: usize>(a: f64) -> [f64; P] {
    let mut out = [0.0; P];
    match P {
        4 => out.copy_from_slice(&cubic_weights(a)),
        6 => out.copy_from_slice(&quintic_weights(a)),
        _ => return lagrange_weights::<P>(a),
    }
    out
}

/// The quintic Lagrange weights through nodes 0 … 5 at a ∈ [0, 5], with the
/// denominators (−1)^{5−i} i! (5−i)! as multiplications by constants.
#[inline(always)]
pub fn quintic_weights(a: f64) -> [f64; 6] {
    let d = [a, a - 1.0, a - 2.0, a - 3.0, a - 4.0, a - 5.0];
    let l1 = d[0];
    let l2 = l1 * d[1];
    let l3 = l2 * d[2];
    let l4 = l3 * d[3];
    let r4 = d[5];
    let r3 = r4 * d[4];
    let r2 = r3 * d[3];
    let r1 = r2 * d[2];
    [
        r1 * d[1] * (-1.0 / 120.0),
        l1 * r1 * (1.0 / 24.0),
        l2 * r2 * (-1.0 / 12.0),
        l3 * r3 * (1.0 / 12.0),
        l4 * r4 * (-1.0 / 24.0),
        l4 * d[4] * (1.0 / 120.0),
    ]
}

/// Weights of the Lagrange polynomial through nodes 0, 1, …, P−1 at `u`.
#[inline(always)]
pub fn lagrange_weights<const P: usize>(u: f64) -> [f64; P] {
    // w_i = ∏_{j≠i}(u − j) / ∏_{j≠i}(i − j); the denominators are
    // (−1)^{P−1−i} i! (P−1−i)!.
    let mut left = [1.0; P];
    for i in 1..P {
        left[i] = left[i - 1] * (u - (i - 1) as f64);
    }
    let mut w = [0.0; P];
    let mut right = 1.0;
    let mut fact = [1.0; P];
    for i in 1..P {
        fact[i] = fact[i - 1] * i as f64;
    }
    for i in (0..P).rev() {
        let sign = if (P - 1 - i).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        w[i] = sign * left[i] * right / (fact[i] * fact[P - 1 - i]);
        right *= u - i as f64;
    }
    w
}

/// The cubic Lagrange weights through nodes 0, 1, 2, 3 at a ∈ [0, 3].
/// Exact at the nodes (weights 0/1 when a is integral).
#[inline(always)]
pub fn cubic_weights(a: f64) -> [f64; 4] {
    let (b, c, d) = (a - 1.0, a - 2.0, a - 3.0);
    let ab = a * b;
    let cd = c * d;
    [
        -(b * cd) * (1.0 / 6.0),
        a * cd * 0.5,
        -(ab * d) * 0.5,
        ab * c * (1.0 / 6.0),
    ]
}

/// t = c/(1 + e), the eccentricity variable, from e and c = √(1−e²).
/// Written as c · (1/(1 + e)) so that the division does not wait for the
/// square root of c (both run in parallel; t differs by at most an ulp).
#[inline(always)]
pub fn half_angle(e: f64, c: f64) -> f64 {
    c * (1.0 / (1.0 + e))
}

/// e from t = tan(ψ/2): e = cos ψ = (1 − t²)/(1 + t²).
pub fn eccentricity_of_half_angle(t: f64) -> f64 {
    (1.0 - t) * (1.0 + t) / (1.0 + t * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_reproduce_cubics_exactly() {
        // Reference: Lagrange interpolation of degree 3 is exact for cubic
        // polynomials (uniqueness of the interpolant).
        let f = |t: f64| 2.0 - 3.0 * t + 0.5 * t * t - 0.25 * t * t * t;
        for k in 0..=30 {
            let a = 0.1 * k as f64;
            let w = cubic_weights(a);
            let value: f64 = (0..4).map(|i| w[i] * f(i as f64)).sum();
            assert!((value - f(a)).abs() < 1e-12, "a={a}");
        }
    }

    #[test]
    fn quintic_weights_reproduce_quintics() {
        // Reference: degree-5 interpolation is exact for quintic polynomials.
        let f = |t: f64| 1.0 + t - 0.3 * t.powi(3) + 0.01 * t.powi(5);
        for k in 0..=25 {
            let a = 0.2 * k as f64;
            let w = weights::<6>(a);
            let value: f64 = (0..6).map(|i| w[i] * f(i as f64)).sum();
            assert!((value - f(a)).abs() < 1e-11, "a={a}");
        }
        let w = weights::<4>(1.3);
        assert_eq!(w, cubic_weights(1.3));
        // The written-out quintic weights against the general formula.
        for k in 0..=50 {
            let a = 0.1 * k as f64;
            let (q, g) = (quintic_weights(a), lagrange_weights::<6>(a));
            for i in 0..6 {
                assert!((q[i] - g[i]).abs() < 1e-12, "a={a} i={i}");
            }
        }
    }

    #[test]
    fn locate_inverts_value() {
        // Reference: value(i) is node i, so locate gives it back at an integral
        // local coordinate inside one binade.
        let axis = LogLinearAxis {
            base: 0.3,
            binades: 5,
            per_binade: 8,
        };
        for i in 0..axis.count() {
            let (start, a) = axis.locate::<4>(axis.value(i, 0.0) / axis.base);
            assert!((start as f64 + a - i as f64).abs() < 1e-12, "node {i}");
            assert!((0.0..=3.0).contains(&a));
            let (start, a) = axis.locate::<6>(axis.value(i, 0.0) / axis.base);
            assert!((start as f64 + a - i as f64).abs() < 1e-12, "node {i}");
            assert!((0.0..=5.0).contains(&a));
        }
    }

    #[test]
    fn half_angle_round_trips() {
        // Reference: tan(ψ/2) with cos ψ = e, sin ψ = c (half-angle identity).
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            let e = eccentricity_of_half_angle(t);
            let psi = e.acos();
            assert!((half_angle(e, (1.0 - e * e).sqrt()) - (0.5 * psi).tan()).abs() < 1e-12);
            assert!((half_angle(e, psi.sin()) - t).abs() < 1e-12);
        }
    }
}
