//! One DSMC collision of two equal smooth spheres, from plain numbers.
//!
//! Conventions of docs/architecture.md: g = v2 − v1, v = |g|, ĝ = g/v. The
//! eccentricity e and a unit vector u ⟂ ĝ (the azimuth) fix the contact
//! normal and tangent in the collision plane:
//!   n0 = −√(1−e²) ĝ + e u,   t0 = e ĝ + √(1−e²) u,
//! so that g·n0 = −v√(1−e²) (approach) and g = v(−√(1−e²) n0 + e t0),
//! i.e. g·t0 = v e, as at first contact (seed paper Eqs. 13, 17).
//! A rule gives the outgoing relative velocity as the pair (g'·n0/v, g'·t0/v);
//! the centre of mass is untouched.

/// Orthonormal pair (b1, b2) perpendicular to the unit vector `n`
/// (Duff et al., "Building an orthonormal basis, revisited", JCGT 6 (2017)):
/// branch-free, no trigonometry.
#[inline(always)]
pub fn perpendicular_basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let sign = 1.0f64.copysign(n[2]);
    let a = -1.0 / (sign + n[2]);
    let b = n[0] * n[1] * a;
    (
        [1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]],
        [b, sign + n[1] * n[1] * a, -n[1]],
    )
}

/// Change of the velocity of particle 2 (particle 1 gets the opposite) in
/// a collision with relative velocity `g` (m/s, |g| = `speed` > 0), impact
/// point `impact` p = e (cos ψ, sin ψ) in the unit disc (`e` = |p| > 0: the
/// eccentricity and the azimuth around ĝ together) and rule outcome
/// `outgoing` = (g'·n0/v, g'·t0/v). e u = p₁ b1 + p₂ b2 is built from p
/// directly, without normalising p.
/// Returns Δv2 = (g' − g)/2 (m/s); Δv1 = −Δv2 (equal masses).
#[inline(always)]
pub fn velocity_change_at_impact(
    g: [f64; 3],
    speed: f64,
    impact: [f64; 2],
    e: f64,
    outgoing: [f64; 2],
) -> [f64; 3] {
    let inv = 1.0 / speed;
    let hat = [g[0] * inv, g[1] * inv, g[2] * inv];
    let (b1, b2) = perpendicular_basis(hat);
    let [x, y] = impact;
    // w = e u.
    let w = [
        x * b1[0] + y * b2[0],
        x * b1[1] + y * b2[1],
        x * b1[2] + y * b2[2],
    ];
    let c = (1.0 - e * e).max(0.0).sqrt();
    let [a, b] = outgoing;
    // g' = (−a c + b e) g + v (a e + b c) u, and u = w / e.
    let along = -a * c + b * e - 1.0;
    let across = speed * (a * e + b * c) / e;
    [
        0.5 * (along * g[0] + across * w[0]),
        0.5 * (along * g[1] + across * w[1]),
        0.5 * (along * g[2] + across * w[2]),
    ]
}

/// The classic rule's outcome (docs/architecture.md): g' = g − (1 + ε)(g·n0) n0,
/// i.e. (g'·n0/v, g'·t0/v) = (ε√(1−e²), e).
#[inline(always)]
pub fn constant_outgoing(restitution: f64, e: f64) -> [f64; 2] {
    [restitution * (1.0 - e * e).max(0.0).sqrt(), e]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference for the tests: [`velocity_change_at_impact`] in the azimuth
    /// form, e ∈ [0, 1] and the unit direction `(cos ψ, sin ψ)` around ĝ
    /// given apart (the form the sampler used before it drew impact
    /// points). Returns Δv2 (m/s).
    fn velocity_change(
        g: [f64; 3],
        speed: f64,
        e: f64,
        azimuth: (f64, f64),
        outgoing: [f64; 2],
    ) -> [f64; 3] {
        let inv = 1.0 / speed;
        let hat = [g[0] * inv, g[1] * inv, g[2] * inv];
        let (b1, b2) = perpendicular_basis(hat);
        let (cos_psi, sin_psi) = azimuth;
        let u = [
            cos_psi * b1[0] + sin_psi * b2[0],
            cos_psi * b1[1] + sin_psi * b2[1],
            cos_psi * b1[2] + sin_psi * b2[2],
        ];
        let c = (1.0 - e * e).max(0.0).sqrt();
        let [a, b] = outgoing;
        // g' = v (a n0 + b t0) = (−a c + b e) g + v (a e + b c) u.
        let along = -a * c + b * e - 1.0;
        let across = speed * (a * e + b * c);
        [
            0.5 * (along * g[0] + across * u[0]),
            0.5 * (along * g[1] + across * u[1]),
            0.5 * (along * g[2] + across * u[2]),
        ]
    }

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn basis_is_orthonormal() {
        // Orthonormality is checked directly (reference: the definition).
        for n in [
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [0.6, 0.0, 0.8],
            [0.48, -0.6, -0.64],
        ] {
            let (b1, b2) = perpendicular_basis(n);
            for (x, y, want) in [
                (b1, b1, 1.0),
                (b2, b2, 1.0),
                (b1, b2, 0.0),
                (b1, n, 0.0),
                (b2, n, 0.0),
            ] {
                assert!((dot(x, y) - want).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn impact_point_form_equals_the_azimuth_form() {
        // Reference: velocity_change with e = |p| and (cos ψ, sin ψ) = p/|p|
        // (the definition of the impact point), for a rule whose outcome
        // has both components and is not the classic one.
        for (g, p) in [
            ([0.3, 1.1, -2.0], [0.6f64, 0.0]),
            ([0.3, 1.1, -2.0], [-0.3, 0.4]),
            ([-1.5, 0.2, 0.7], [0.01, -0.02]),
            ([0.4, -0.9, 0.0], [0.7, 0.7]),
            ([0.0, 0.0, -3.0], [-0.5, 0.1]),
            ([0.0, 0.0, 2.0], [0.2, -0.9]),
        ] {
            let v = dot(g, g).sqrt();
            let e = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let out = [0.4 * (1.0 - e * e).sqrt(), 0.8 * e];
            let want = velocity_change(g, v, e, (p[0] / e, p[1] / e), out);
            let got = velocity_change_at_impact(g, v, p, e, out);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-14 * v, "{got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn constant_rule_matches_the_vector_formula() {
        // Reference: g' = g − (1 + ε)(g·n0) n0 computed with n0 built by
        // hand from the definitions in the module doc.
        let g = [1.0, -2.0, 0.5];
        let v = dot(g, g).sqrt();
        let (e, eps, psi) = (0.6f64, 0.7, 0.9f64);
        let hat = [g[0] / v, g[1] / v, g[2] / v];
        let (b1, b2) = perpendicular_basis(hat);
        let u: Vec<f64> = (0..3)
            .map(|k| psi.cos() * b1[k] + psi.sin() * b2[k])
            .collect();
        let c = (1.0 - e * e).sqrt();
        let n0: Vec<f64> = (0..3).map(|k| -c * hat[k] + e * u[k]).collect();
        let gn: f64 = (0..3).map(|k| g[k] * n0[k]).sum();
        assert!((gn + v * c).abs() < 1e-14, "g·n0 = −v√(1−e²)");
        let dv2 = velocity_change(g, v, e, (psi.cos(), psi.sin()), constant_outgoing(eps, e));
        for k in 0..3 {
            let g_new = g[k] - (1.0 + eps) * gn * n0[k];
            assert!((2.0 * dv2[k] - (g_new - g[k])).abs() < 1e-14);
        }
    }
}
