//! DSMC collisions per second on one core (BENCHMARKS.md, "DSMC"): N = 10⁵
//! Maxwellian particles, constant ε = 0.9; one iteration = 10⁵ collisions.

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use edgas::dsmc::kernel::constant_outgoing;
use edgas::dsmc::{Dsmc, DsmcGeometry};

fn bench(c: &mut Criterion) {
    let n = 100_000;
    let v = support::normal_velocities(n, 1);
    let geometry = DsmcGeometry {
        sigma: 1.0,
        mass: 1.0,
        volume: 1e9,
        g2: 1.0,
    };
    let mut group = c.benchmark_group("dsmc");
    let batch = 100_000u64;
    group.throughput(Throughput::Elements(batch));
    group.bench_function("constant_0.9_N1e5", |b| {
        let mut dsmc = Dsmc::new(&v, geometry, 2);
        let mut rule = |e: f64, _v: f64| constant_outgoing(0.9, e);
        b.iter(|| {
            let target = dsmc.counters.collisions + batch;
            dsmc.advance(&mut rule, target, f64::INFINITY);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
