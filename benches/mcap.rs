//! Cost of the MCAP trajectory log: one `/spheres` frame of 10^4 particles,
//! built and encoded in memory, and written to a zstd-compressed log file.
//! Figures in BENCHMARKS.md ("MCAP logs").

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use edgas::observe::mcap_log::{LogOptions, McapLog, Topic, TopicSet};
use edgas::observe::mcap_scene::spheres_update;
use edgas::observe::mcap_wire::encode_spheres_update;
use foxglove::Encode;
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

const N: usize = 10_000;

fn gas() -> (Vec<DVec3>, Vec<DVec3>) {
    let mut rng = Pcg64::seed_from_u64(5);
    let positions = (0..N)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()))
        .collect();
    let velocities = (0..N)
        .map(|_| {
            let (x, y, z): (f64, f64, f64) = (
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
            );
            DVec3::new(x, y, z)
        })
        .collect();
    (positions, velocities)
}

fn frame(c: &mut Criterion) {
    let (positions, velocities) = gas();
    let mut group = c.benchmark_group("mcap_frame_1e4_spheres");
    group.throughput(Throughput::Elements(N as u64));

    group.bench_function("encode_direct", |b| {
        let mut buffer = Vec::new();
        b.iter(|| {
            encode_spheres_update(&mut buffer, 0, black_box(&positions), &velocities, 0.001);
            black_box(buffer.len())
        })
    });

    group.bench_function("build_structs_and_encode_with_prost", |b| {
        let mut buffer = Vec::new();
        b.iter(|| {
            buffer.clear();
            let update = spheres_update(0, black_box(&positions), &velocities, 0.001);
            update.encode(&mut buffer).unwrap();
            black_box(buffer.len())
        })
    });

    let dir = std::env::temp_dir().join(format!("edgas-mcap-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bench.mcap");
    for level in [1, 3] {
        let options = LogOptions {
            topics: TopicSet::none().with(Topic::Spheres),
            zstd_level: level,
            ..LogOptions::new()
        };
        let mut frames_written = 0;
        group.bench_function(format!("write_frame_zstd{level}_to_file"), |b| {
            b.iter_custom(|iters| {
                let mut log = McapLog::create(&path, &options).unwrap();
                let start = Instant::now();
                for k in 0..iters {
                    log.write_frame(k as f64 * 1e-3, &positions, &velocities, 0.001)
                        .unwrap();
                }
                let elapsed = start.elapsed();
                log.finish().unwrap();
                frames_written = iters;
                elapsed
            })
        });
        let bytes = std::fs::metadata(&path).unwrap().len();
        eprintln!(
            "zstd level {level}: last log {bytes} bytes for {frames_written} frames = {:.2} bytes per sphere-frame",
            bytes as f64 / (frames_written as f64 * N as f64)
        );
    }
    group.finish();

    // Cost on the run's thread when the writing thread keeps up (frames
    // 10 ms apart, more than the ~3 ms the writer needs): median of 51 calls.
    let options = LogOptions {
        topics: TopicSet::none().with(Topic::Spheres),
        ..LogOptions::new()
    };
    let mut log = McapLog::create(&path, &options).unwrap();
    let mut calls: Vec<Duration> = (0..51)
        .map(|k| {
            std::thread::sleep(Duration::from_millis(10));
            let start = Instant::now();
            log.write_frame(k as f64 * 1e-3, &positions, &velocities, 0.001)
                .unwrap();
            start.elapsed()
        })
        .collect();
    log.finish().unwrap();
    calls.sort();
    eprintln!(
        "write_frame on the calling thread, writer keeping up: median {:?} (min {:?}, max {:?})",
        calls[25], calls[0], calls[50]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    targets = frame
}
criterion_main!(benches);
