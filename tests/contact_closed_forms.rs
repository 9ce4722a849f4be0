//! Central collisions against closed forms (docs/collision-solver.md).

mod support;

use edgas::contact::{NormalLaw, Pair, SolverOptions, hertz_constant, solve};
use edgas::material::Material;
use edgas::theory::collision::{
    dashpot_central, dashpot_elastic_time, hertz_elastic_time, viscoelastic_restitution_series,
};
use support::fig4_pair;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn dashpot_central_matches_schwager_poschel_2007_in_all_regimes() {
    // Reference: Schwager & Pöschel, Granular Matter 9, 465 (2007), the F_n = 0
    // end (theory::collision::dashpot_central implements their closed form).
    // k = 1.5e5 N/m (Fig. 4); ω0 = 250.7 1/s. γ = 300: β/ω0 = 0.25 (first
    // under-damped regime, β < ω0/√2); γ = 1000: β/ω0 = 0.83 (second regime,
    // the F_n = 0 end comes before ξ̇ reverses); γ = 3000: over-damped;
    // γ = 2 √(k m_eff): critical. (Strong over-damping, γ = 20000 with
    // ε ≈ 1e-3, reaches only ~1e-7 in τ at the default tolerance: the end
    // F_n = kξ + γξ̇ = 0 is ill-conditioned there; see the README.)
    let pair = fig4_pair();
    let k = 1.5e5;
    let critical = 2.0 * (k * pair.m_eff).sqrt();
    for gamma in [300.0, 1000.0, 3000.0, critical] {
        let law = NormalLaw::linear_dashpot(k, gamma).unwrap();
        let out = solve(&pair, &law, None, 10.0, 0.0, &SolverOptions::default()).unwrap();
        let exact = dashpot_central(pair.m_eff, k, gamma);
        assert!(
            rel(out.contact_time, exact.contact_time) < 1e-9,
            "γ={gamma}: τ {} vs {}",
            out.contact_time,
            exact.contact_time
        );
        assert!(
            rel(out.eps_n, exact.restitution) < 1e-9,
            "γ={gamma}: ε {} vs {}",
            out.eps_n,
            exact.restitution
        );
        // Central: ε_n^HS = ε_n, no rotation.
        assert!(rel(out.eps_n_hs, exact.restitution) < 1e-9);
        assert_eq!(out.rotation, 0.0);
    }
}

#[test]
fn elastic_dashpot_contact_time_is_eq_22() {
    // Reference: Eq. 22, τ = π √(m_eff/k), and ε = 1 exactly.
    let pair = fig4_pair();
    for k in [1e4, 1.5e5, 1e7] {
        let law = NormalLaw::linear_dashpot(k, 0.0).unwrap();
        let out = solve(&pair, &law, None, 10.0, 0.0, &SolverOptions::default()).unwrap();
        assert!(rel(out.contact_time, dashpot_elastic_time(pair.m_eff, k)) < 1e-9);
        assert!((out.eps_n - 1.0).abs() < 1e-9);
        assert!((out.separation - 1.0).abs() < 1e-12);
    }
}

#[test]
fn elastic_hertz_contact_time_has_the_gamma_function_constant() {
    // Reference: τ = C (m_eff/ρ_el)^{2/5} v^{−1/5}, C = 2 (5/4)^{2/5} (2/5) √π
    // Γ(2/5)/Γ(9/10) (Hertz; docs/collision-solver.md quotes C = 3.2180655, checked here to
    // its 8 digits, the Γ form to 1e-9).
    assert!((edgas::theory::collision::hertz_time_constant() - 3.2180655).abs() < 1e-7);
    for name in ["iron", "soft-silicon-rubber"] {
        let mat = Material::preset(name).unwrap();
        let pair = Pair::equal(0.1, mat.density).unwrap();
        let law = NormalLaw::viscoelastic(mat.young, mat.poisson, 0.0).unwrap();
        let rho = hertz_constant(mat.young, mat.poisson, pair.r_eff);
        for v in [0.1, 10.0, 30.0] {
            let out = solve(&pair, &law, None, v, 0.0, &SolverOptions::default()).unwrap();
            let exact = hertz_elastic_time(pair.m_eff, rho, v);
            assert!(
                rel(out.contact_time, exact) < 1e-9,
                "{name} v={v}: {} vs {exact}",
                out.contact_time
            );
            assert!((out.eps_n - 1.0).abs() < 1e-9);
        }
    }
    // Iron at R = 0.1 m, 10 m/s: Hertz's estimate gives τ ~ 4e-4 s.
    let iron = Material::preset("iron").unwrap();
    let pair = Pair::equal(0.1, iron.density).unwrap();
    let law = NormalLaw::viscoelastic(iron.young, iron.poisson, 0.0).unwrap();
    let out = solve(&pair, &law, None, 10.0, 0.0, &SolverOptions::default()).unwrap();
    assert!(out.contact_time > 3e-4 && out.contact_time < 5e-4);
}

#[test]
fn viscoelastic_restitution_follows_the_series_through_vstar4() {
    // Reference: Schwager & Pöschel, PRE 78, 051304 (2008):
    // ε = 1 − C1 v*² + C2 v*⁴ + O(v*⁵); required: |ε − series| ≤ 2 v*⁵
    // for v* ≤ 0.1. A is chosen to give the listed v*.
    let mat = Material::preset("soft-silicon-rubber").unwrap();
    let pair = Pair::equal(0.1, mat.density).unwrap();
    let rho = hertz_constant(mat.young, mat.poisson, pair.r_eff);
    let v: f64 = 10.0;
    for target in [0.01, 0.03, 0.05, 0.08, 0.1] {
        let a = target * target / (1.5 * (rho / pair.m_eff).powf(0.4) * v.powf(0.2));
        let law = NormalLaw::viscoelastic(mat.young, mat.poisson, a).unwrap();
        let out = solve(&pair, &law, None, v, 0.0, &SolverOptions::default()).unwrap();
        let (series, vstar) = viscoelastic_restitution_series(pair.m_eff, rho, a, v);
        assert!((vstar - target).abs() < 1e-12);
        let bound = 2.0 * vstar.powi(5);
        assert!(
            (out.eps_n - series).abs() <= bound,
            "v*={vstar}: ε={} series={series} bound={bound}",
            out.eps_n
        );
        // A damped Hertz collision ends compressed (r′ < l), Eq. 8.
        assert!(out.separation < 1.0);
    }
}
