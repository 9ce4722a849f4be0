//! Cost of one collision against its error: tolerances 1e-6 … 1e-12, the
//! linear dashpot (seed Fig. 4, γ = 1000 kg/s) and the viscoelastic Hertz
//! law (soft silicon rubber, A = 1e-4 s), R = 0.1 m, v = 10 m/s, e = 0.5 and
//! 0.99; the error is the largest relative deviation of τ, φ′, φ*, τ* and the
//! absolute deviation of ε_n, ε_n^HS from a run at 1e-13. Also the mean cost
//! over e in [0, 0.999] (200 values). The error/work table is printed to
//! stderr before the timings.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use edgas::contact::{NormalLaw, Outcome, Pair, SolverOptions, solve};
use edgas::material::Material;
use std::hint::black_box;

const TOLERANCES: [f64; 7] = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12];

fn models() -> [(&'static str, Pair, NormalLaw); 2] {
    let rubber = Material::preset("soft-silicon-rubber").unwrap();
    [
        (
            "dashpot",
            Pair::equal(0.1, 1140.0).unwrap(),
            NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap(),
        ),
        (
            "hertz",
            Pair::equal(0.1, rubber.density).unwrap(),
            NormalLaw::viscoelastic(rubber.young, rubber.poisson, 1e-4).unwrap(),
        ),
    ]
}

fn run(pair: &Pair, law: &NormalLaw, e: f64, tol: f64) -> Outcome {
    solve(
        pair,
        law,
        None,
        10.0,
        e,
        &SolverOptions::new(tol, 1_000_000).unwrap(),
    )
    .unwrap()
}

fn error(a: &Outcome, b: &Outcome) -> f64 {
    let rel = |x: f64, y: f64| {
        if y == 0.0 {
            x.abs()
        } else {
            ((x - y) / y).abs()
        }
    };
    [
        rel(a.contact_time, b.contact_time),
        rel(a.rotation, b.rotation),
        rel(a.release_time, b.release_time),
        rel(a.release_rotation, b.release_rotation),
        (a.eps_n - b.eps_n).abs(),
        (a.eps_n_hs - b.eps_n_hs).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// CPU time of this thread (s), from /proc/thread-self/stat (utime + stime,
/// clock ticks of 10 ms): unlike wall time it does not count the time the
/// shared machine gives to other processes.
fn thread_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

/// CPU µs per collision, over at least 1 s of CPU time.
fn cpu_micros(pair: &Pair, law: &NormalLaw, es: &[f64], tol: f64) -> f64 {
    let options = SolverOptions::new(tol, 1_000_000).unwrap();
    let start = thread_cpu_seconds();
    let mut count = 0u64;
    while thread_cpu_seconds() - start < 1.0 {
        for _ in 0..(2000 / es.len()).max(1) {
            for &e in es {
                black_box(solve(pair, law, None, 10.0, black_box(e), &options).unwrap());
            }
            count += es.len() as u64;
        }
    }
    (thread_cpu_seconds() - start) / count as f64 * 1e6
}

fn print_table() {
    eprintln!("| law | e | tolerance | error vs 1e-13 | steps | rhs evaluations | CPU µs |");
    eprintln!("|---|---|---|---|---|---|---|");
    for (name, pair, law) in models() {
        for e in [0.5, 0.99] {
            let exact = run(&pair, &law, e, 1e-13);
            for tol in TOLERANCES {
                let out = run(&pair, &law, e, tol);
                eprintln!(
                    "| {name} | {e} | {tol:e} | {:.1e} | {} | {} | {:.2} |",
                    error(&out, &exact),
                    out.steps,
                    out.rhs_evaluations,
                    cpu_micros(&pair, &law, &[e], tol)
                );
            }
        }
        // Worst error and mean work over e in [0, 0.999] at the default tolerance.
        let grid: Vec<f64> = (0..200).map(|i| 0.999 * i as f64 / 199.0).collect();
        for tol in [1e-9, 1e-10] {
            let (mut worst, mut evals) = (0.0_f64, 0u64);
            for &e in &grid {
                let out = run(&pair, &law, e, tol);
                worst = worst.max(error(&out, &run(&pair, &law, e, 1e-13)));
                evals += out.rhs_evaluations;
            }
            eprintln!(
                "| {name} | 0..0.999 (200) | {tol:e} | max {worst:.1e} | | mean {} | mean {:.2} |",
                evals / 200,
                cpu_micros(&pair, &law, &grid, tol)
            );
        }
    }
}

fn bench(c: &mut Criterion) {
    if std::env::var_os("EDGAS_BENCH_NO_TABLE").is_none() {
        print_table();
    }
    for (name, pair, law) in models() {
        let mut group = c.benchmark_group(format!("collision/{name}"));
        group
            .sample_size(30)
            .measurement_time(std::time::Duration::from_millis(1500));
        for e in [0.5, 0.99] {
            for tol in TOLERANCES {
                let options = SolverOptions::new(tol, 1_000_000).unwrap();
                group.bench_with_input(
                    BenchmarkId::new(format!("e={e}"), format!("{tol:e}")),
                    &tol,
                    |b, _| {
                        b.iter(|| solve(&pair, &law, None, 10.0, black_box(e), &options).unwrap())
                    },
                );
            }
        }
        let grid: Vec<f64> = (0..200).map(|i| 0.999 * i as f64 / 199.0).collect();
        let options = SolverOptions::default();
        group.bench_function("e-grid-200/1e-10", |b| {
            b.iter(|| {
                for &e in &grid {
                    black_box(solve(&pair, &law, None, 10.0, black_box(e), &options).unwrap());
                }
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
