//! Elastic smooth collisions against an independent quadrature of the orbit
//! (theory::collision::elastic_orbit: τ and φ′ as integrals over r between
//! the turning point and l) and against conservation laws.

mod support;

use edgas::contact::{NormalLaw, Pair, SolverOptions, hertz_constant, solve};
use edgas::material::Material;
use edgas::theory::collision::{ElasticLaw, elastic_eps_n_hs, elastic_orbit};

const ECCENTRICITIES: [f64; 12] = [
    0.0, 0.1, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.99, 0.999, 0.9999, 0.99999,
];

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        ((a - b) / b).abs()
    }
}

fn check(pair: &Pair, law: &NormalLaw, reference: ElasticLaw, v: f64, label: &str) {
    let options = SolverOptions::new(1e-12, 1_000_000).unwrap();
    for e in ECCENTRICITIES {
        let out = solve(pair, law, None, v, e, &options).unwrap();
        let (tau, phi) = elastic_orbit(reference, pair.m_eff, pair.l, v, e, 96);
        // The quadrature is converged: 64 nodes agree with 96 to < 1e-13.
        let (tau64, phi64) = elastic_orbit(reference, pair.m_eff, pair.l, v, e, 64);
        assert!(
            rel(tau64, tau) < 1e-13 && rel(phi64, phi) < 1e-13,
            "{label} e={e}: quadrature"
        );
        assert!(
            rel(out.contact_time, tau) < 1e-9,
            "{label} e={e}: τ {} vs {tau}",
            out.contact_time
        );
        assert!(
            rel(out.rotation, phi) < 1e-9,
            "{label} e={e}: φ′ {} vs {phi}",
            out.rotation
        );
        // Energy conservation (elastic smooth spheres): ratio 1, ε_n = 1, r′ = l.
        assert!(
            (out.energy_ratio - 1.0).abs() < 1e-11,
            "{label} e={e}: energy {}",
            out.energy_ratio
        );
        assert!(
            (out.eps_n - 1.0).abs() < 1e-9,
            "{label} e={e}: ε_n {}",
            out.eps_n
        );
        assert!((out.separation - 1.0).abs() < 1e-12);
        // Eq. 16 in the form cos(φ′ + asin e)/√(1−e²), with φ′ from the quadrature.
        let hs = elastic_eps_n_hs(e, phi);
        assert!(
            (out.eps_n_hs - hs).abs() < 1e-9 * hs.abs().max(1.0),
            "{label} e={e}: ε_n^HS {} vs {hs}",
            out.eps_n_hs
        );
        // Pair angular momentum: the outgoing tangential velocity at r = l
        // equals the incoming one, g′·e_φ′ = e v (Eq. 14 at r′ = l).
        let (s, c) = out.rotation.sin_cos();
        let g_phi = -out.out_normal * s + out.out_tangential * c;
        assert!((g_phi - e).abs() < 1e-11, "{label} e={e}: L");
        // r′ = l: the release is the end of contact.
        assert_eq!(out.release_rotation, out.rotation);
        assert_eq!(out.release_time, out.contact_time);
    }
}

#[test]
fn elastic_dashpot_matches_orbit_quadrature_at_every_eccentricity() {
    // Seed Fig. 4 parameters with γ = 0: k = 1.5e5 N/m, R = 0.1 m, ρ = 1140, v = 10 m/s.
    let (pair, law) = support::fig4_elastic();
    check(
        &pair,
        &law,
        ElasticLaw::Linear { stiffness: 1.5e5 },
        10.0,
        "dashpot",
    );
    // Soft spring: central overlap v/ω0 = 0.033 m, 16% of l (large deformation).
    let law = NormalLaw::linear_dashpot(2e4, 0.0).unwrap();
    check(
        &pair,
        &law,
        ElasticLaw::Linear { stiffness: 2e4 },
        3.0,
        "soft dashpot",
    );
}

#[test]
fn elastic_hertz_matches_orbit_quadrature_for_iron_and_soft_rubber() {
    for name in ["iron", "soft-silicon-rubber"] {
        let mat = Material::preset(name).unwrap();
        let pair = Pair::equal(0.1, mat.density).unwrap();
        let law = NormalLaw::viscoelastic(mat.young, mat.poisson, 0.0).unwrap();
        let rho_el = hertz_constant(mat.young, mat.poisson, pair.r_eff);
        check(&pair, &law, ElasticLaw::Hertz { rho_el }, 10.0, name);
    }
}

#[test]
fn very_unequal_radii_match_orbit_quadrature() {
    // R1/R2 = 100 and density ratio 10: m_eff ≈ m2, R_eff ≈ R2.
    let pair = Pair::new(0.5, 0.005, 1000.0, 10_000.0).unwrap();
    let law = NormalLaw::linear_dashpot(1e4, 0.0).unwrap();
    check(
        &pair,
        &law,
        ElasticLaw::Linear { stiffness: 1e4 },
        5.0,
        "unequal dashpot",
    );
    let mat = Material::preset("nylon").unwrap();
    let law = NormalLaw::viscoelastic(mat.young, mat.poisson, 0.0).unwrap();
    let rho_el = hertz_constant(mat.young, mat.poisson, pair.r_eff);
    check(
        &pair,
        &law,
        ElasticLaw::Hertz { rho_el },
        5.0,
        "unequal hertz",
    );
}
