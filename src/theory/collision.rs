//! Closed forms and independent references for single collisions.
//!
//! - Exact central collisions: linear dashpot with the F_n = 0 end
//!   (Schwager & Pöschel, Granular Matter 9, 465 (2007)), the Hertz contact
//!   time, and the viscoelastic ε(v) series (Schwager & Pöschel, PRE 78,
//!   051304 (2008)).
//! - The seed paper's small-deformation estimates of φ′ (Eq. 23, Eq. 27 with
//!   the bracket read as [√2 π ρ (1−ν²)], docs/collision-solver.md) and its sign-change
//!   criterion (Eq. 20).
//! - An independent quadrature of the elastic orbit (τ and φ′ as integrals
//!   over r between the turning point and l), the reference for the solver.

use std::f64::consts::PI;

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; relative error ~1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1−x) = π / sin(πx).
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The Hertz contact-time constant C in τ = C (m_eff/ρ_el)^{2/5} v^{−1/5}
/// (elastic central impact): C = 2 (5/4)^{2/5} (2/5) √π Γ(2/5)/Γ(9/10)
/// = 3.2180655… (docs/collision-solver.md; the seed's Eq. 26 rounds it to 3.218).
pub fn hertz_time_constant() -> f64 {
    2.0 * 1.25_f64.powf(0.4) * 0.4 * PI.sqrt() * (ln_gamma(0.4) - ln_gamma(0.9)).exp()
}

/// Exact central collision of the linear dashpot (Eq. 21) ending at F_n = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentralDashpot {
    /// Contact time τ (s).
    pub contact_time: f64,
    /// Coefficient of restitution ε = exp(−β τ).
    pub restitution: f64,
}

/// Schwager & Pöschel (2007): with ω0² = k/m_eff, β = γ/(2 m_eff):
/// under-damped τ = atan2(2βω, β² − ω²)/ω (ω² = ω0² − β²), critical τ = 2/β,
/// over-damped τ = ln[(β+Ω)/(β−Ω)]/Ω (Ω² = β² − ω0²); ε = exp(−βτ).
pub fn dashpot_central(m_eff: f64, stiffness: f64, damping: f64) -> CentralDashpot {
    let omega0_sq = stiffness / m_eff;
    let beta = damping / (2.0 * m_eff);
    let diff = omega0_sq - beta * beta;
    let contact_time = if diff > 0.0 {
        let omega = diff.sqrt();
        (2.0 * beta * omega).atan2(beta * beta - omega * omega) / omega
    } else if diff == 0.0 {
        2.0 / beta
    } else {
        let big = (-diff).sqrt();
        ((beta + big) / (beta - big)).ln() / big
    };
    CentralDashpot {
        contact_time,
        restitution: (-beta * contact_time).exp(),
    }
}

/// Elastic central dashpot contact time τ = π √(m_eff/k) (Eq. 22).
pub fn dashpot_elastic_time(m_eff: f64, stiffness: f64) -> f64 {
    PI * (m_eff / stiffness).sqrt()
}

/// Elastic central Hertz contact time τ = C (m_eff/ρ_el)^{2/5} v^{−1/5}.
pub fn hertz_elastic_time(m_eff: f64, rho_el: f64, speed: f64) -> f64 {
    hertz_time_constant() * (m_eff / rho_el).powf(0.4) * speed.powf(-0.2)
}

/// Viscoelastic restitution series (Schwager & Pöschel 2008) through v*⁴:
/// ε = 1 − C1 v*² + C2 v*⁴, v* = β^{1/2} v^{1/10}, β = (3/2) A (ρ_el/m_eff)^{2/5}.
/// Returns (ε, v*).
pub fn viscoelastic_restitution_series(
    m_eff: f64,
    rho_el: f64,
    dissipation: f64,
    speed: f64,
) -> (f64, f64) {
    const C1: f64 = 1.153_448_9;
    const C2: f64 = 0.798_266_6;
    let beta = 1.5 * dissipation * (rho_el / m_eff).powf(0.4);
    let vstar = beta.sqrt() * speed.powf(0.1);
    let v2 = vstar * vstar;
    (1.0 - C1 * v2 + C2 * v2 * v2, vstar)
}

/// Eq. 23: φ′ ≈ π e (v/l) √(m_eff/k) (linear dashpot, small deformation).
pub fn rotation_estimate_dashpot(e: f64, speed: f64, l: f64, m_eff: f64, stiffness: f64) -> f64 {
    PI * e * speed / l * (m_eff / stiffness).sqrt()
}

/// Eq. 27 (bracket corrected), in the general form φ′ ≈ τ_H(w) e v / l with
/// τ_H the Hertz contact time at normal speed w = v√(1−e²) (Eq. 18, 26); for
/// equal spheres this is 1.609 e (1−e²)^{−1/10} v^{4/5} [√2 π ρ (1−ν²)/Y]^{2/5}.
pub fn rotation_estimate_hertz(e: f64, speed: f64, l: f64, m_eff: f64, rho_el: f64) -> f64 {
    let w = speed * (1.0 - e * e).sqrt();
    hertz_elastic_time(m_eff, rho_el, w) * e * speed / l
}

/// Eq. 20: the eccentricity where the estimated rotation `phi(e)` reaches
/// arctan √(1/e² − 1) = arccos e, i.e. where ε_n^HS of elastic spheres
/// (Eq. 16) changes sign. `phi` must be increasing with φ(0) = 0; bisection
/// to 1e-15 in e. None if there is no sign change in (0, 1).
pub fn zero_crossing(phi: impl Fn(f64) -> f64) -> Option<f64> {
    let f = |e: f64| phi(e) - e.acos();
    let (mut lo, mut hi) = (0.0_f64, 1.0 - 1e-15);
    if f(lo) >= 0.0 || f(hi) <= 0.0 {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Eq. 16: ε_n^HS of elastic smooth spheres, cos φ′ − sin φ′ / √(1/e² − 1),
/// written as cos(φ′ + asin e)/√(1−e²).
pub fn elastic_eps_n_hs(e: f64, rotation: f64) -> f64 {
    (rotation + e.asin()).cos() / (1.0 - e * e).sqrt()
}

/// Elastic potential for the orbit quadrature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElasticLaw {
    /// U = k ξ²/2.
    Linear { stiffness: f64 },
    /// U = (2/5) ρ_el ξ^{5/2} (Hertz).
    Hertz { rho_el: f64 },
}

/// τ and φ′ of an elastic smooth collision by quadrature of the orbit:
/// with ṙ² = v² − (v e l)²/r² − 2U(l−r)/m_eff (energy and L conservation),
/// τ = 2∫ dr/|ṙ| and φ′ = 2∫ (v e l/r²) dr/|ṙ| over [r_min, l]. The
/// turning point is removed by r = r_min + (l − r_min) sin²θ after factoring
/// ṙ² = (r − r_min) Q(r) exactly; the integrand is then smooth in θ and
/// `nodes`-point Gauss–Legendre converges exponentially. Returns (τ, φ′).
pub fn elastic_orbit(
    law: ElasticLaw,
    m_eff: f64,
    l: f64,
    speed: f64,
    e: f64,
    nodes: usize,
) -> (f64, f64) {
    let v = speed;
    let b2 = (v * e * l).powi(2);
    let potential = |xi: f64| match law {
        ElasticLaw::Linear { stiffness } => 0.5 * stiffness * xi * xi,
        ElasticLaw::Hertz { rho_el } => 0.4 * rho_el * xi.powf(2.5),
    };
    let radial2 = |xi: f64| {
        let r = l - xi;
        v * v - b2 / (r * r) - 2.0 * potential(xi) / m_eff
    };
    // Turning point: the root of ṙ² in ξ ∈ (0, l), by bisection to the ulp.
    let (mut lo, mut hi) = (0.0_f64, l);
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if radial2(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let xi_max = 0.5 * (lo + hi);
    let r_min = l - xi_max;
    // Q(r) = ṙ²/(r − r_min), factored without cancellation.
    let q = |xi: f64| {
        let r = l - xi;
        let orbit = b2 * (r + r_min) / (r * r * r_min * r_min);
        let spring = match law {
            ElasticLaw::Linear { stiffness } => 0.5 * stiffness * (xi + xi_max),
            ElasticLaw::Hertz { rho_el } => {
                let (x, y) = (xi.sqrt(), xi_max.sqrt());
                let s = x.powi(4) + x.powi(3) * y + x * x * y * y + x * y.powi(3) + y.powi(4);
                0.4 * rho_el * s / (x + y)
            }
        };
        orbit + 2.0 * spring / m_eff
    };
    let (points, weights) = gauss_legendre(nodes);
    let (mut tau, mut phi) = (0.0, 0.0);
    let half = 0.25 * PI;
    for (x, wgt) in points.iter().zip(&weights) {
        let theta = half * (x + 1.0);
        let c = theta.cos();
        // ξ = l − r = ξ_max (1 − sin²θ) = ξ_max cos²θ.
        let xi = xi_max * c * c;
        let r = l - xi;
        let dt = 2.0 * xi_max.sqrt() * c / q(xi).sqrt();
        tau += wgt * half * dt;
        phi += wgt * half * dt * v * e * l / (r * r);
    }
    (2.0 * tau, 2.0 * phi)
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(n, z);
            let dz = p / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        let (_, dp) = legendre(n, z);
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// P_n(z) and P_n'(z) by the three-term recurrence.
fn legendre(n: usize, z: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, z);
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, n as f64 * (z * p1 - p0) / (z * z - 1.0))
}
