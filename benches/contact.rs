//! Cost of one collision against its error: tolerances 1e-6 … 1e-12, the
//! linear dashpot (seed Fig. 4, γ = 1000 kg/s) and the viscoelastic Hertz
//! law (soft silicon rubber, A = 1e-4 s), R = 0.1 m, v = 10 m/s, e = 0.5 and
//! 0.99; the error is the largest relative deviation of τ, φ′, φ*, τ* and the
//! absolute deviation of ε_n, ε_n^HS from a DOP853 run at 1e-13 (the most
//! accurate variant; its distance from the Dormand–Prince 5(4) run at 1e-13
//! is printed too). Also the mean cost over e in [0, 0.999] (200 values).
//! Both integrators are measured in the same run. The error/work table is
//! printed to stderr before the timings.
//!
//! `EDGAS_BENCH_WORKLOAD=<law>:<integrator>:<tolerance>:<repeats>` (law
//! `dashpot`|`hertz`, integrator `dp54`|`dop853`) instead runs the 200-e
//! grid `repeats` times and exits, for `valgrind --tool=callgrind`
//! instruction counts.
//!
//! `EDGAS_BENCH_ERRORS=<law>:<integrator>:<tol>[,<tol>…]` instead prints, per
//! tolerance, the largest error over the 200-e grid against the DOP853 run
//! at 1e-13 and against the Dormand–Prince 5(4) run at 1e-13 (a second,
//! independent integrator), and the mean steps, rejected steps and rhs
//! evaluations, then exits (no timings).

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use edgas::contact::{Integrator, NormalLaw, Outcome, Pair, SolverOptions, solve_with};
use edgas::material::Material;
use std::hint::black_box;

const TOLERANCES: [f64; 7] = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12];

const INTEGRATORS: [(&str, Integrator); 2] = [
    ("dp54", Integrator::DormandPrince54),
    ("dop853", Integrator::Dop853),
];

fn grid() -> Vec<f64> {
    (0..200).map(|i| 0.999 * i as f64 / 199.0).collect()
}

fn models() -> [(&'static str, Pair, NormalLaw); 2] {
    let rubber = Material::preset("soft-silicon-rubber").unwrap();
    [
        ("dashpot", support::fig4_pair(), support::fig4_law(1000.0)),
        (
            "hertz",
            Pair::equal(0.1, rubber.density).unwrap(),
            NormalLaw::viscoelastic(rubber.young, rubber.poisson, 1e-4).unwrap(),
        ),
    ]
}

fn run(pair: &Pair, law: &NormalLaw, e: f64, tol: f64, integrator: Integrator) -> Outcome {
    solve_with(
        pair,
        law,
        None,
        10.0,
        e,
        &SolverOptions::new(tol, 1_000_000).unwrap(),
        integrator,
    )
    .unwrap()
}

/// The reference of every error: DOP853 at tolerance 1e-13.
fn reference(pair: &Pair, law: &NormalLaw, e: f64) -> Outcome {
    run(pair, law, e, 1e-13, Integrator::Dop853)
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
fn cpu_micros(pair: &Pair, law: &NormalLaw, es: &[f64], tol: f64, integrator: Integrator) -> f64 {
    let options = SolverOptions::new(tol, 1_000_000).unwrap();
    let start = thread_cpu_seconds();
    let mut count = 0u64;
    while thread_cpu_seconds() - start < 1.0 {
        for _ in 0..(2000 / es.len()).max(1) {
            for &e in es {
                black_box(
                    solve_with(pair, law, None, 10.0, black_box(e), &options, integrator).unwrap(),
                );
            }
            count += es.len() as u64;
        }
    }
    (thread_cpu_seconds() - start) / count as f64 * 1e6
}

fn print_table() {
    eprintln!(
        "| law | integrator | e | tolerance | error vs 1e-13 | steps | rhs evaluations | CPU µs |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|");
    for (name, pair, law) in models() {
        for e in [0.5, 0.99] {
            let exact = reference(&pair, &law, e);
            let other = run(&pair, &law, e, 1e-13, Integrator::DormandPrince54);
            eprintln!(
                "| {name} | dp54 vs dop853 | {e} | 1e-13 | {:.1e} | | | |",
                error(&other, &exact)
            );
            for tol in TOLERANCES {
                for (iname, integrator) in INTEGRATORS {
                    let out = run(&pair, &law, e, tol, integrator);
                    eprintln!(
                        "| {name} | {iname} | {e} | {tol:e} | {:.1e} | {} | {} | {:.2} |",
                        error(&out, &exact),
                        out.steps,
                        out.rhs_evaluations,
                        cpu_micros(&pair, &law, &[e], tol, integrator)
                    );
                }
            }
        }
        // Worst error and mean work over e in [0, 0.999].
        let grid = grid();
        let exact: Vec<Outcome> = grid.iter().map(|&e| reference(&pair, &law, e)).collect();
        for tol in [1e-8, 3e-9, 1e-9, 3e-10, 1e-10] {
            for (iname, integrator) in INTEGRATORS {
                let (mut worst, mut evals) = (0.0_f64, 0u64);
                for (&e, x) in grid.iter().zip(&exact) {
                    let out = run(&pair, &law, e, tol, integrator);
                    worst = worst.max(error(&out, x));
                    evals += out.rhs_evaluations;
                }
                eprintln!(
                    "| {name} | {iname} | 0..0.999 (200) | {tol:e} | max {worst:.1e} | | mean {} | mean {:.2} |",
                    evals / 200,
                    cpu_micros(&pair, &law, &grid, tol, integrator)
                );
            }
        }
    }
}

/// The model and integrator named in an environment-variable spec
/// (`dashpot`|`hertz`, `dp54`|`dop853`).
fn named_model(law: &str, integrator: &str) -> (Pair, NormalLaw, Integrator) {
    let (_, pair, law) = models()
        .into_iter()
        .find(|(n, _, _)| *n == law)
        .expect("law: dashpot or hertz");
    let integrator = INTEGRATORS
        .iter()
        .find(|(n, _)| *n == integrator)
        .expect("integrator: dp54 or dop853")
        .1;
    (pair, law, integrator)
}

/// The callgrind workload (see the module docs); false if not asked for.
fn workload() -> bool {
    let Ok(spec) = std::env::var("EDGAS_BENCH_WORKLOAD") else {
        return false;
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let [law, integrator, tol, repeats] = parts[..] else {
        panic!("EDGAS_BENCH_WORKLOAD={spec}: expected law:integrator:tolerance:repeats");
    };
    let (pair, law, integrator) = named_model(law, integrator);
    let options = SolverOptions::new(tol.parse().unwrap(), 1_000_000).unwrap();
    let grid = grid();
    for _ in 0..repeats.parse::<u32>().unwrap() {
        for &e in &grid {
            black_box(
                solve_with(&pair, &law, None, 10.0, black_box(e), &options, integrator).unwrap(),
            );
        }
    }
    true
}

/// The error-only mode (see the module docs); false if not asked for.
fn errors() -> bool {
    let Ok(spec) = std::env::var("EDGAS_BENCH_ERRORS") else {
        return false;
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let [law, integrator, tols] = parts[..] else {
        panic!("EDGAS_BENCH_ERRORS={spec}: expected law:integrator:tol[,tol...]");
    };
    let (pair, law, integrator) = named_model(law, integrator);
    let grid = grid();
    let exact: Vec<Outcome> = grid.iter().map(|&e| reference(&pair, &law, e)).collect();
    let other: Vec<Outcome> = grid
        .iter()
        .map(|&e| run(&pair, &law, e, 1e-13, Integrator::DormandPrince54))
        .collect();
    let distance = exact
        .iter()
        .zip(&other)
        .map(|(a, b)| error(b, a))
        .fold(0.0, f64::max);
    eprintln!("reference distance dop853 vs dp54 at 1e-13: max {distance:.1e}");
    eprintln!(
        "| tolerance | max error vs dop853 1e-13 | vs dp54 1e-13 | steps | rejected | rhs evals |"
    );
    for tol in tols.split(',') {
        let tol: f64 = tol.parse().unwrap();
        let (mut worst, mut worst_other) = (0.0_f64, 0.0_f64);
        let (mut steps, mut rejected, mut evals) = (0u64, 0u64, 0u64);
        for ((&e, x), y) in grid.iter().zip(&exact).zip(&other) {
            let out = run(&pair, &law, e, tol, integrator);
            worst = worst.max(error(&out, x));
            worst_other = worst_other.max(error(&out, y));
            steps += out.steps;
            rejected += out.rejected_steps;
            evals += out.rhs_evaluations;
        }
        let n = grid.len() as f64;
        eprintln!(
            "| {tol:e} | {worst:.2e} | {worst_other:.2e} | {:.1} | {:.2} | {:.1} |",
            steps as f64 / n,
            rejected as f64 / n,
            evals as f64 / n
        );
    }
    true
}

fn bench(c: &mut Criterion) {
    if workload() || errors() {
        return;
    }
    if std::env::var_os("EDGAS_BENCH_NO_TABLE").is_none() {
        print_table();
    }
    for (name, pair, law) in models() {
        let mut group = c.benchmark_group(format!("collision/{name}"));
        group
            .sample_size(20)
            .warm_up_time(std::time::Duration::from_millis(300))
            .measurement_time(std::time::Duration::from_millis(1000));
        for e in [0.5, 0.99] {
            for tol in [1e-8, 1e-9, 1e-10, 1e-12] {
                for (iname, integrator) in INTEGRATORS {
                    let options = SolverOptions::new(tol, 1_000_000).unwrap();
                    group.bench_with_input(
                        BenchmarkId::new(format!("{iname}/e={e}"), format!("{tol:e}")),
                        &tol,
                        |b, _| {
                            b.iter(|| {
                                solve_with(
                                    &pair,
                                    &law,
                                    None,
                                    10.0,
                                    black_box(e),
                                    &options,
                                    integrator,
                                )
                                .unwrap()
                            })
                        },
                    );
                }
            }
        }
        let grid = grid();
        for tol in [1e-9, 1e-10] {
            for (iname, integrator) in INTEGRATORS {
                let options = SolverOptions::new(tol, 1_000_000).unwrap();
                group.bench_function(format!("{iname}/e-grid-200/{tol:e}"), |b| {
                    b.iter(|| {
                        for &e in &grid {
                            black_box(
                                solve_with(
                                    &pair,
                                    &law,
                                    None,
                                    10.0,
                                    black_box(e),
                                    &options,
                                    integrator,
                                )
                                .unwrap(),
                            );
                        }
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
