//! Accuracy of default-resolution tables (target 1e-8) against fresh solver
//! runs, grazing impacts, and the low-speed limits. Each table is built
//! once per test binary.

mod support;

use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};
use edgas::rule::check::check;
use edgas::rule::{BuildOptions, Lookup, RuleTable, build};
use std::sync::OnceLock;

/// The seed's Fig. 4 dashpot (k = 1.5e5 N/m, γ = 1000 kg/s, R = 0.1 m,
/// ρ = 1140 kg/m³) over three decades of speed, 0.01–10 m/s.
fn dashpot() -> &'static (Pair, NormalLaw, RuleTable) {
    static T: OnceLock<(Pair, NormalLaw, RuleTable)> = OnceLock::new();
    T.get_or_init(|| {
        let (pair, law) = support::fig4_dashpot();
        let table = build(&pair, &law, &BuildOptions::new(0.01, 10.0), None).unwrap();
        (pair, law, table)
    })
}

/// Soft silicon rubber (Table I), A = 1e-4 s, R = 0.1 m, 1–20 m/s.
fn rubber() -> &'static (Pair, NormalLaw, RuleTable) {
    static T: OnceLock<(Pair, NormalLaw, RuleTable)> = OnceLock::new();
    T.get_or_init(|| {
        let (pair, law) = support::rubber();
        let table = build(&pair, &law, &BuildOptions::new(1.0, 20.0), None).unwrap();
        (pair, law, table)
    })
}

fn error(pair: &Pair, law: &NormalLaw, table: &RuleTable, e: f64, v: f64) -> f64 {
    // Reference: the contact solver at the table's tolerance.
    let out = solve(pair, law, None, v, e, &SolverOptions::default()).unwrap();
    let Lookup::Table(col) = table.lookup(e, v) else {
        panic!("e={e} v={v} outside")
    };
    ((col.velocity[0] - out.out_normal).powi(2) + (col.velocity[1] - out.out_tangential).powi(2))
        .sqrt()
}

#[test]
fn default_tables_meet_their_stored_error_off_grid() {
    for (pair, law, table) in [dashpot(), rubber()] {
        let stored = table.provenance.max_error;
        assert!(
            stored <= 1e-8,
            "stored max error {stored:e} above the 1e-8 target"
        );
        // Fresh random points (a seed the build did not use).
        let report = check(table, 3000, 12345).unwrap();
        assert!(
            report.max_error <= stored,
            "off-grid {:e} > stored {stored:e} ({:?})",
            report.max_error,
            law
        );
        let _ = pair;
    }
}

#[test]
fn grazing_impacts_stay_within_the_error_figure() {
    for (pair, law, table) in [dashpot(), rubber()] {
        let (vmin, vmax) = table.speed_range();
        for &e in &[0.99, 0.999, 0.9999, 0.99999, 0.999_999] {
            for k in 0..7 {
                let v = vmin * (vmax / vmin).powf((k as f64 + 0.37) / 7.0);
                let err = error(pair, law, table, e, v);
                assert!(err <= table.provenance.max_error, "e={e} v={v}: {err:e}");
            }
        }
    }
}

#[test]
fn lowest_speeds_of_the_range_stay_within_the_error_figure() {
    for (pair, law, table) in [dashpot(), rubber()] {
        let (vmin, _) = table.speed_range();
        for k in 0..40 {
            let e = k as f64 / 40.0;
            let err = error(pair, law, table, e, vmin * (1.0 + 0.013 * k as f64));
            assert!(err <= table.provenance.max_error, "e={e}: {err:e}");
        }
    }
}

#[test]
fn dashpot_low_speed_limit_is_the_central_closed_form() {
    let (pair, law, table) = dashpot();
    let (vmin, _) = table.speed_range();
    // Reference: Schwager & Pöschel (2007), written out here: ω0² = k/m_eff,
    // β = γ/(2 m_eff), ω² = ω0² − β², τ = atan2(2βω, β² − ω²)/ω, ε = exp(−βτ);
    // the free flight from ξ_end = γ ξ̇/k back to l takes γ/k.
    let (k, gamma) = (1.5e5, 1000.0);
    let beta = gamma / (2.0 * pair.m_eff);
    let omega = (k / pair.m_eff - beta * beta).sqrt();
    let tau = (2.0 * beta * omega).atan2(beta * beta - omega * omega) / omega;
    let eps = (-beta * tau).exp();
    for &e in &[0.0, 0.3, 0.8] {
        let c = (1.0f64 - e * e).sqrt();
        let Lookup::LowSpeedLimit(col) = table.lookup(e, 0.1 * vmin) else {
            panic!("limit expected")
        };
        assert!((col.velocity[0] - eps * c).abs() < 1e-12 && (col.velocity[1] - e).abs() < 1e-15);
        assert!((col.release_time / (tau + gamma / k) - 1.0).abs() < 1e-12);
        assert_eq!(col.release_rotation(), 0.0);
    }
    // The limit is approached as v → 0: at v = VMIN/100 its error against the
    // solver is below its stored error at VMIN (which scales ∝ v·√(m/k)/l).
    let stored = table.provenance.low_speed_limit_error_at_vmin;
    for &e in &[0.0, 0.5, 0.9, 0.999] {
        let v = 0.01 * vmin;
        let out = solve(pair, law, None, v, e, &SolverOptions::default()).unwrap();
        let Lookup::LowSpeedLimit(col) = table.lookup(e, v) else {
            panic!()
        };
        let err = ((col.velocity[0] - out.out_normal).powi(2)
            + (col.velocity[1] - out.out_tangential).powi(2))
        .sqrt();
        assert!(
            err < 0.05 * stored,
            "e={e}: limit error {err:e} vs stored {stored:e}"
        );
    }
}

#[test]
fn viscoelastic_low_speed_limit_is_the_elastic_specular_rule() {
    let (pair, _, table) = rubber();
    let (vmin, _) = table.speed_range();
    // Reference: elastic Hertz contact time τ = 3.2180655 (m_eff/ρ_el)^{2/5} w^{−1/5}
    // (docs/collision-solver.md) at the normal speed w = v c; specular g* = (c, e).
    let rho = 2.0 * 1e7 * pair.r_eff.sqrt() / (3.0 * (1.0 - 0.25));
    for &e in &[0.0, 0.6] {
        let c = (1.0f64 - e * e).sqrt();
        let v = 0.5 * vmin;
        let Lookup::LowSpeedLimit(col) = table.lookup(e, v) else {
            panic!("limit expected")
        };
        let tau = 3.218_065_5 * (pair.m_eff / rho).powf(0.4) * (v * c).powf(-0.2);
        assert!((col.release_time / tau - 1.0).abs() < 1e-7);
        assert!((col.velocity[0] - c).abs() < 1e-15 && (col.velocity[1] - e).abs() < 1e-15);
    }
}

#[test]
fn above_the_range_is_a_miss_not_a_clamp() {
    let (_, _, table) = dashpot();
    let (_, vmax) = table.speed_range();
    assert_eq!(table.lookup(0.3, vmax * 1.0001), Lookup::OutOfRange);
    assert_eq!(table.lookup(1.0, 1.0), Lookup::OutOfRange);
    assert_eq!(table.lookup(f64::NAN, 1.0), Lookup::OutOfRange);
    assert!(table.diagnostics(0.3, vmax * 2.0).is_err());
}
