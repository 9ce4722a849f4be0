//! Rule-table benchmarks: error against entries against lookup time for the
//! linear dashpot and the viscoelastic law at three resolutions, build time
//! of the default table, and loading a table of ≥ 10^5 entries.
//! Run: `cargo bench --bench table`. Build times and errors are printed
//! (one build each); lookups and loading are criterion measurements.

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{Criterion, criterion_group};
use edgas::contact::{NormalLaw, Pair};
use edgas::rule::check::random_points;
use edgas::rule::{BuildOptions, RuleTable, build, file};
use std::hint::black_box;
use std::time::Instant;

fn models() -> [(&'static str, Pair, NormalLaw, f64, f64); 2] {
    [
        // The seed's Fig. 4 dashpot over three decades.
        (
            "dashpot",
            support::fig4_pair(),
            support::fig4_law(1000.0),
            0.01,
            10.0,
        ),
        // Soft silicon rubber, A = 1e-4 s, R = 0.1 m, over three decades
        // (at ~90 m/s the overlap of a central impact reaches l).
        (
            "viscoelastic",
            support::rubber_pair(),
            support::rubber_law(1e-4),
            0.05,
            50.0,
        ),
    ]
}

fn timed_build(pair: &Pair, law: &NormalLaw, options: &BuildOptions) -> (RuleTable, f64) {
    let start = Instant::now();
    let table = build(pair, law, options, None).unwrap();
    (table, start.elapsed().as_secs_f64())
}

fn lookups(c: &mut Criterion) {
    let mut group = c.benchmark_group("table_lookup");
    for (name, pair, law, vmin, vmax) in models() {
        for per_binade in [8, 16, 32] {
            let mut options = BuildOptions::new(vmin, vmax);
            options.resolution = Some((per_binade, per_binade));
            options.random_checks = 200;
            let (table, seconds) = timed_build(&pair, &law, &options);
            eprintln!(
                "{name} order 6, {per_binade}:{per_binade}: {} entries, max error {:.3e}, max tau* error {:.3e}, build {seconds:.2} s",
                table.entries(),
                table.provenance.max_error,
                table.provenance.max_time_error
            );
            let points = random_points(&table, 1024, 99);
            group.bench_function(
                format!("{name}_{per_binade}x{per_binade}_1024_lookups"),
                |b| {
                    b.iter(|| {
                        for &(e, v) in &points {
                            black_box(table.lookup(black_box(e), black_box(v)));
                        }
                    })
                },
            );
        }
        // The default table (refined to max error 1e-8).
        let (table, seconds) = timed_build(&pair, &law, &BuildOptions::new(vmin, vmax));
        eprintln!(
            "{name} default (max-error 1e-8): {} entries ({} x {}), max error {:.3e}, build {seconds:.2} s",
            table.entries(),
            table.grid.eccentricity.count(),
            table.grid.speed.count(),
            table.provenance.max_error
        );
        let points = random_points(&table, 1024, 99);
        group.bench_function(format!("{name}_default_1024_lookups"), |b| {
            b.iter(|| {
                for &(e, v) in &points {
                    black_box(table.lookup(black_box(e), black_box(v)));
                }
            })
        });
        // The same lookups on the portable scalar path, for comparison in
        // the same run (`lookup` takes the AVX2 + FMA path where available).
        group.bench_function(format!("{name}_default_1024_lookups_portable"), |b| {
            b.iter(|| {
                for &(e, v) in &points {
                    black_box(table.lookup_portable(black_box(e), black_box(v)));
                }
            })
        });
        // One point repeated: the compute-bound cost without cache misses.
        let (e0, v0) = points[0];
        group.bench_function(format!("{name}_default_1024_lookups_same_point"), |b| {
            b.iter(|| {
                for _ in 0..1024 {
                    black_box(table.lookup(black_box(e0), black_box(v0)));
                }
            })
        });
    }
    group.finish();
}

fn loading(c: &mut Criterion) {
    let (_, pair, law, vmin, vmax) = models().into_iter().next().unwrap();
    let mut options = BuildOptions::new(vmin, vmax);
    options.resolution = Some((32, 24));
    options.random_checks = 10;
    let table = build(&pair, &law, &options, None).unwrap();
    let path = std::env::temp_dir().join(format!("edgas-bench-table-{}.json", std::process::id()));
    file::save(&table, &path).unwrap();
    eprintln!(
        "load: {} entries, {} bytes",
        table.entries(),
        std::fs::metadata(&path).unwrap().len()
    );
    let mut group = c.benchmark_group("table_file");
    group.sample_size(20);
    group.bench_function(format!("load_{}_entries", table.entries()), |b| {
        b.iter(|| black_box(file::load(&path).unwrap()))
    });
    group.finish();
    let _ = std::fs::remove_file(&path);
}

/// Harness for instruction counts and interleaved A/B timings (no criterion):
/// `EDGAS_BENCH_LOOKUP=table.json EDGAS_BENCH_ROUNDS=R [EDGAS_BENCH_PATH=portable|same]
/// target/release/deps/table-* --bench` loads the table, draws 1024 random
/// points (`check::random_points`, seed 99), runs R rounds of 1024 lookups
/// and prints the median ns per lookup over the rounds. Under
/// `valgrind --tool=callgrind`, (Ir at R = 11 − Ir at R = 1)/10 240 is the
/// instruction count per lookup. `EDGAS_BENCH_LOAD=table.json` instead times
/// R loads of the file (median ms).
fn harness() -> bool {
    let rounds: usize = std::env::var("EDGAS_BENCH_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(101);
    if let Ok(path) = std::env::var("EDGAS_BENCH_LOAD") {
        let mut ms: Vec<f64> = (0..rounds)
            .map(|_| {
                let start = Instant::now();
                black_box(file::load(std::path::Path::new(&path)).unwrap());
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!("load_ms {:.2}", ms[ms.len() / 2]);
        return true;
    }
    let Ok(path) = std::env::var("EDGAS_BENCH_LOOKUP") else {
        return false;
    };
    let table = file::load(std::path::Path::new(&path)).unwrap();
    let mut points = random_points(&table, 1024, 99);
    let mode = std::env::var("EDGAS_BENCH_PATH").unwrap_or_default();
    if mode == "same" {
        // One point repeated: the cost without cache misses.
        points = vec![points[0]; points.len()];
    }
    let portable = mode == "portable";
    let mut ns: Vec<f64> = (0..rounds)
        .map(|_| {
            let start = Instant::now();
            for &(e, v) in &points {
                if portable {
                    black_box(table.lookup_portable(black_box(e), black_box(v)));
                } else {
                    black_box(table.lookup(black_box(e), black_box(v)));
                }
            }
            start.elapsed().as_secs_f64() * 1e9 / points.len() as f64
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    println!("lookup_ns {:.1}", ns[ns.len() / 2]);
    true
}

criterion_group!(benches, lookups, loading);

fn main() {
    if harness() {
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
