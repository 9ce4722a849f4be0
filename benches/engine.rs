//! Event-engine throughput: collisions per second of the event loop (sampling
//! excluded) for an elastic gas, and engine bytes per particle.
//!
//! `cargo bench --bench engine`; larger systems: `tools/bench-engine-large.sh`.

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use edgas::engine::cells::CellGrid;
use edgas::engine::{ConstantRestitution, Engine};
use support::engine::{UnitGas, loop_time};

/// An equilibrated elastic gas of `n` unit spheres at packing fraction `phi`.
fn gas(n: usize, phi: f64) -> Engine<ConstantRestitution> {
    gas_with_cells(n, phi, edgas::engine::cells::DEFAULT_CELLS_PER_PARTICLE)
}

/// [`gas`] with at most `cells_per_particle` cells per particle, melted by
/// 5 collisions per particle.
fn gas_with_cells(n: usize, phi: f64, cells_per_particle: f64) -> Engine<ConstantRestitution> {
    let gas = UnitGas::new(n, phi);
    let box_edge = gas.lattice().0.box_edge;
    let per_axis = CellGrid::cells_per_axis_with(box_edge, 1.0, n, cells_per_particle).unwrap();
    gas.cells(per_axis).melted(5).elastic()
}

fn throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine_elastic");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(6));
    for (n, phi) in [
        (10_000usize, 0.1),
        (10_000, 0.3),
        (32_000, 0.1),
        (32_000, 0.3),
    ] {
        let mut engine = gas(n, phi);
        eprintln!(
            "N = {n}, φ = {phi}: {:.1} bytes per particle",
            engine.bytes_per_particle()
        );
        let collisions = 2 * n as u64; // C = 4 per iteration
        group.throughput(Throughput::Elements(collisions));
        group.bench_function(format!("N={n}/phi={phi}"), |b| {
            b.iter_custom(|iterations| loop_time(&mut engine, collisions, iterations))
        });
    }
    group.finish();
}

/// The cell-size trade-off at N = 32 000, φ = 0.1: smaller cells mean
/// fewer pair tests per prediction but more cell crossings.
fn cell_size(c: &mut Criterion) {
    let mut group = c.benchmark_group("cell_size");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    let n = 32_000;
    for cells_per_particle in [1.0, 2.0, 4.0, 8.0] {
        let mut engine = gas_with_cells(n, 0.1, cells_per_particle);
        let collisions = n as u64;
        group.throughput(Throughput::Elements(collisions));
        let name = format!(
            "cells_per_particle<={cells_per_particle}/per_axis={}",
            engine.cells_per_axis()
        );
        group.bench_function(name, |b| {
            b.iter_custom(|iterations| loop_time(&mut engine, collisions, iterations))
        });
    }
    group.finish();
}

/// The queues on the same gas: indexed 4-ary heap, the block queue (a heap
/// over blocks of 16 particles, the fall-back) and the calendar queue (the
/// default).
fn queues(c: &mut Criterion) {
    use edgas::engine::calendar::CalendarQueue;
    use edgas::engine::queue::{BlockQueue, EventQueue, Scheduler};
    fn engine<Q: Scheduler>(n: usize, phi: f64) -> Engine<ConstantRestitution, Q> {
        UnitGas::new(n, phi)
            .melted(5)
            .engine_on::<_, Q>(ConstantRestitution::new(1.0, 0.0, n))
    }
    fn bench<Q: Scheduler>(
        group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
        name: &str,
        n: usize,
    ) {
        let mut e = engine::<Q>(n, 0.1);
        let collisions = n as u64;
        group.throughput(Throughput::Elements(collisions));
        group.bench_function(format!("{name}/N={n}"), |b| {
            b.iter_custom(|iterations| loop_time(&mut e, collisions, iterations))
        });
    }
    let mut group = c.benchmark_group("queue");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for n in [32_000, 100_000] {
        bench::<EventQueue>(&mut group, "heap4", n);
        bench::<BlockQueue>(&mut group, "block16", n);
        bench::<CalendarQueue>(&mut group, "calendar", n);
    }
    group.finish();
}

criterion_group!(benches, throughput, cell_size, queues);
criterion_main!(benches);
