//! Stiff laws at low speeds: the grazing scale s(VMIN) = VMIN √(m_eff/k)/l
//! falls far below what an f64 eccentricity resolves near e = 1, and the
//! grid must not place nodes whose e rounds to 1 ("no collision at e = 1").
//! The build must succeed, every node must be a representable e < 1,
//! and fresh solver runs (grazing ones included) must stay within the
//! stored error figure.

mod support;

use edgas::contact::{NormalLaw, SolverOptions, solve};
use edgas::rule::check::check;
use edgas::rule::{BuildOptions, Lookup, build, eccentricity_of};

#[test]
fn stiff_elastic_dashpot_at_low_speeds_builds_and_meets_its_error() {
    // k = 1.5e7 N/m, γ = 0, R = 0.1 m, ρ = 1140 kg/m³, 1e-5 to 1e-2 m/s:
    // s(VMIN) = 1e-5 · √(2.39/1.5e7)/0.2 ≈ 2e-8, so b = s/2 would put the
    // first node at t ≈ 1e-9, where e = 1 − 2t² rounds to 1.
    let pair = support::fig4_pair();
    let law = NormalLaw::linear_dashpot(1.5e7, 0.0).unwrap();
    let table = build(&pair, &law, &BuildOptions::new(1e-5, 1e-2), None).unwrap();
    let stored = table.provenance.max_error;
    // Reference: the default target (docs/rule-table.md).
    assert!(stored <= 1e-8, "stored max error {stored:e}");
    // Every node next to grazing is an f64 e < 1 (the node most at risk of
    // rounding to 1); reference: the node formula t = b/M of the axis.
    let x = table.grid.eccentricity;
    let first = x.value(1, 0.0) - x.base;
    assert!(eccentricity_of(first) < 1.0, "first node t = {first:e}");
    // Reference: fresh solver runs at grazing eccentricities over the range.
    let (vmin, vmax) = table.speed_range();
    for &e in &[0.99, 0.9999, 0.999_999, 0.999_999_99, 1.0 - 1e-12] {
        for k in 0..5 {
            let v = vmin * (vmax / vmin).powf((k as f64 + 0.37) / 5.0);
            let out = solve(&pair, &law, None, v, e, &SolverOptions::default()).unwrap();
            let Lookup::Table(col) = table.lookup(e, v) else {
                panic!("e={e} v={v} outside")
            };
            let err = ((col.velocity[0] - out.out_normal).powi(2)
                + (col.velocity[1] - out.out_tangential).powi(2))
            .sqrt();
            assert!(err <= stored, "e={e} v={v}: {err:e} > {stored:e}");
            // Elastic law: |g*| = v by construction (1e-14, docs/geometric-rule.md).
            let norm = col.velocity[0].hypot(col.velocity[1]);
            assert!((norm - 1.0).abs() < 1e-14, "e={e} v={v}: |g*|/v = {norm}");
        }
    }
    // Fresh random off-grid points (fixed seed) stay within the figure.
    let report = check(&table, 2000, 5).unwrap();
    assert!(
        report.max_error <= stored,
        "check {:e} > stored {stored:e}",
        report.max_error
    );
}
