//! Event-engine throughput: collisions per second of the event loop (sampling
//! excluded) for an elastic gas, and engine bytes per particle.
//!
//! `cargo bench --bench engine`; larger systems: `tools/bench-engine-large.sh`.

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use edgas::engine::{ConstantRestitution, Engine, RunPlan, StopAt, StormCriterion};

/// An equilibrated elastic gas of `n` unit spheres at packing fraction `phi`.
fn gas(n: usize, phi: f64) -> Engine<ConstantRestitution> {
    gas_with_cells(n, phi, edgas::engine::cells::DEFAULT_CELLS_PER_PARTICLE)
}

/// [`gas`] with at most `cells_per_particle` cells per particle.
fn gas_with_cells(n: usize, phi: f64, cells_per_particle: f64) -> Engine<ConstantRestitution> {
    let (geometry, positions, velocities) = edgas::scenario::initial::unit_sphere_gas(n, phi, 1);
    let box_edge = geometry.box_edge;
    let storm = StormCriterion {
        window: 1.0,
        collisions: u32::MAX,
    };
    let per_axis =
        edgas::engine::cells::CellGrid::cells_per_axis_with(box_edge, 1.0, n, cells_per_particle)
            .unwrap();
    let rule = ConstantRestitution::new(1.0, 0.0, n);
    let mut engine =
        Engine::with_cells(&positions, &velocities, geometry, rule, storm, per_axis).unwrap();
    // melt the lattice: 5 collisions per particle
    let plan = RunPlan {
        stop: StopAt::Collisions(5 * n as u64 / 2),
        samples: 2,
    };
    engine.run(&plan, &mut [], None, &mut |_| {}).unwrap();
    engine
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
            b.iter_custom(|iterations| {
                let mut seconds = 0.0;
                for _ in 0..iterations {
                    let plan = RunPlan {
                        stop: StopAt::Collisions(collisions),
                        samples: 2,
                    };
                    seconds += engine
                        .run(&plan, &mut [], None, &mut |_| {})
                        .unwrap()
                        .loop_seconds;
                }
                Duration::from_secs_f64(seconds)
            })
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
            b.iter_custom(|iterations| {
                let mut seconds = 0.0;
                for _ in 0..iterations {
                    let plan = RunPlan {
                        stop: StopAt::Collisions(collisions),
                        samples: 2,
                    };
                    seconds += engine
                        .run(&plan, &mut [], None, &mut |_| {})
                        .unwrap()
                        .loop_seconds;
                }
                Duration::from_secs_f64(seconds)
            })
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
        let (geometry, positions, velocities) =
            edgas::scenario::initial::unit_sphere_gas(n, phi, 1);
        let box_edge = geometry.box_edge;
        let storm = StormCriterion {
            window: 1.0,
            collisions: u32::MAX,
        };
        let per_axis = edgas::engine::cells::CellGrid::cells_per_axis(box_edge, 1.0, n).unwrap();
        let rule = ConstantRestitution::new(1.0, 0.0, n);
        let mut e = Engine::<_, Q>::build(&positions, &velocities, geometry, rule, storm, per_axis)
            .unwrap();
        let plan = RunPlan {
            stop: StopAt::Collisions(5 * n as u64 / 2),
            samples: 2,
        };
        e.run(&plan, &mut [], None, &mut |_| {}).unwrap();
        e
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
            b.iter_custom(|iterations| {
                let mut seconds = 0.0;
                for _ in 0..iterations {
                    let plan = RunPlan {
                        stop: StopAt::Collisions(collisions),
                        samples: 2,
                    };
                    seconds += e
                        .run(&plan, &mut [], None, &mut |_| {})
                        .unwrap()
                        .loop_seconds;
                }
                Duration::from_secs_f64(seconds)
            })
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
