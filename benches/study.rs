//! The main study's cost (docs/studies.md; BENCHMARKS.md "Studies"):
//! wall time of `edgas study scenarios/cooling-study.toml` under
//! `--jobs 1` and `--jobs 2` (alternating, median of `EDGAS_BENCH_REPEATS`,
//! default 3), the speed-up, each method's CPU seconds per replica and
//! collisions per second, and the set-up time of one engine run (initial
//! state and engine built, stopped at C = 0) against its whole replica.
//!
//! `cargo bench --bench study` (the binary is built by cargo; the rule
//! table is built once into the table cache on the first run).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use serde_json::Value;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Run the main study into `dir` with `jobs` threads; wall seconds.
fn study(root: &Path, dir: &Path, jobs: usize) -> f64 {
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "study",
            "scenarios/cooling-study.toml",
            "--quiet",
            "--force",
        ])
        .args(["--jobs", &jobs.to_string()])
        .args(["--set", &format!("output.dir=\"{}\"", dir.display())])
        .current_dir(root)
        .output()
        .expect("edgas runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    start.elapsed().as_secs_f64()
}

fn main() {
    // `cargo bench` passes --bench; nothing else is read.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let repeats: usize = std::env::var("EDGAS_BENCH_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let scratch = root.join("target").join("bench-study");
    let (one, two) = (scratch.join("jobs-1"), scratch.join("jobs-2"));
    study(root, &one, 1); // warm-up: builds or loads the table
    let (mut t1, mut t2) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        t1.push(study(root, &one, 1));
        t2.push(study(root, &two, 2));
    }
    let (m1, m2) = (median(t1.clone()), median(t2.clone()));
    println!("main study wall seconds, --jobs 1: {t1:.2?} (median {m1:.2})");
    println!("main study wall seconds, --jobs 2: {t2:.2?} (median {m2:.2})");
    println!("speed-up on 2 threads: {:.2}", m1 / m2);

    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("study.json")).unwrap()).unwrap();
    println!("| configuration | rule | method | point | CPU s per replica | collisions/s |");
    println!("|---|---|---|---|---|---|");
    for c in report["configurations"].as_array().unwrap() {
        println!(
            "| {} | {} | {} | {} | {:.3} | {:.3e} |",
            c["configuration"],
            c["rule"].as_str().unwrap_or(""),
            c["method"].as_str().unwrap_or(""),
            c["point"],
            c["cpu_seconds_per_replica"].as_f64().unwrap_or(f64::NAN),
            c["collisions_per_second"].as_f64().unwrap_or(f64::NAN),
        );
    }

    // Set-up of one engine run: the scenario of replica 0 of each engine
    // configuration, stopped at C = 0 (initial state, engine, first and
    // last sample), against the replica's own wall seconds in the study.
    for run in report["runs"].as_array().unwrap() {
        if run["method"] != "event-driven" || run["replica"] != 0 {
            continue;
        }
        let folder = Path::new(run["folder"].as_str().unwrap());
        let setup: Vec<f64> = (0..5)
            .map(|k| {
                let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
                    .args(["run", &folder.join("scenario.toml").display().to_string()])
                    .args([
                        "--json",
                        "--set",
                        "run.collisions_per_particle=0",
                        "--set",
                        "run.samples=2",
                    ])
                    .args([
                        "--set",
                        &format!(
                            "output.dir=\"{}\"",
                            scratch.join(format!("setup-{k}")).display()
                        ),
                    ])
                    .output()
                    .expect("edgas runs");
                assert!(
                    out.status.success(),
                    "{}",
                    String::from_utf8_lossy(&out.stderr)
                );
                let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
                summary["wall_seconds"].as_f64().unwrap()
            })
            .collect();
        let setup = median(setup);
        let whole = run["wall_seconds"].as_f64().unwrap();
        println!(
            "set-up, configuration {} ({} / {}): {setup:.3} s of a {whole:.3} s replica ({:.1}%)",
            run["configuration"],
            run["rule"].as_str().unwrap_or(""),
            run["point"],
            100.0 * setup / whole
        );
    }
}
