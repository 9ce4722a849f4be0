//! Geometric against constant rule: collisions per second of the event loop
//! in the same scene (elastic gas of unit spheres, m = 1, T = 1; elastic
//! dashpot with τ ≈ 1e-2 of a unit time for the geometric rule), at
//! φ = 0.001 (cells ≥ 2.5σ, no contact grid), 0.01 and 0.1 (contact grid).
//!
//! `cargo bench --bench geometric`

#[path = "../tests/support/mod.rs"]
mod support;

use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use edgas::contact::{NormalLaw, Pair};
use edgas::engine::{CollisionRule, ConstantRestitution, Engine, GeometricRule};
use edgas::material::ResolvedModel;
use edgas::rule::cache::{TableCache, required_speeds};
use support::engine::{UnitGas, fallback, loop_time};

/// `n` unit spheres at `phi` under `rule`, melted by 5 collisions per
/// particle under that rule.
fn gas<R: CollisionRule>(n: usize, phi: f64, rule: R) -> Engine<R> {
    UnitGas::new(n, phi).melted(5).engine(rule)
}

fn measure<R: CollisionRule>(c: &mut Criterion, name: &str, mut engine: Engine<R>, n: usize) {
    let mut group = c.benchmark_group("rule_cost");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(6));
    let collisions = 2 * n as u64;
    group.throughput(Throughput::Elements(collisions));
    group.bench_function(name, |b| {
        b.iter_custom(|iterations| loop_time(&mut engine, collisions, iterations))
    });
    group.finish();
}

fn rule_cost(c: &mut Criterion) {
    // Unit spheres: R = 0.5, ρ = 1/(π/6) so m = 1; k = 5e4 gives
    // τ = π √(m_eff/k) ≈ 1e-2.
    let model = ResolvedModel {
        pair: Pair::equal(0.5, 6.0 / std::f64::consts::PI).unwrap(),
        law: NormalLaw::linear_dashpot(5e4, 0.0).unwrap(),
        preset: None,
    };
    let cache = TableCache::at(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-tables"),
    );
    // The run's speed range from required_speeds would start at 2^-10; the
    // table builder cannot resolve grazing impacts that slow for this law
    // (e rounds to 1), so the bench table starts at 1/32 (a fraction ~1e-8
    // of collisions is slower and goes to the solver, counted).
    let speeds = (1.0 / 32.0, required_speeds(1.0, 1.0).unwrap().1);
    let (table, _) = cache.table_for(&model, speeds, 1e-8, None).unwrap();
    let fallback = fallback(model.pair, model.law);
    for (n, phi) in [(10_000usize, 0.001), (10_000, 0.01), (10_000, 0.1)] {
        let constant = gas(n, phi, ConstantRestitution::new(1.0, 0.0, n));
        measure(c, &format!("constant/N={n}/phi={phi}"), constant, n);
        let geometric = gas(
            n,
            phi,
            GeometricRule::new(Arc::clone(&table), fallback.clone()),
        );
        measure(c, &format!("geometric/N={n}/phi={phi}"), geometric, n);
    }
}

criterion_group!(benches, rule_cost);
criterion_main!(benches);
