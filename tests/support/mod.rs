//! Helpers shared by the integration tests (`mod support;`) and, by
//! `#[path = "../tests/support/mod.rs"]`, the benchmarks: running the
//! binary, a fresh scratch folder, the seed paper's materials, a study
//! report's JSON without its wall-clock keys, the round-tick check of a
//! figure; [`engine`] the event engine's set-ups (a lattice gas with
//! defaults, storm criteria, runs), [`scenario`] scenario files with
//! defaults. Each test file uses only some of them.
#![allow(dead_code)]

pub mod engine;
pub mod scenario;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use edgas::contact::{NormalLaw, Pair};
use glam::DVec3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Run the `edgas` binary with `args` in the crate's folder and wait for it.
pub fn edgas(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

/// Assert that the command succeeded (its standard error in the panic
/// message) and return its standard output.
pub fn ok(output: &Output) -> String {
    assert!(output.status.success(), "{}", stderr(output));
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Its standard error, as text.
pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// An empty folder `group/name` under the tests' temporary directory
/// (removed first if a previous run left it).
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An empty folder `group/name-K` under the tests' temporary directory,
/// K counting the calls of this test binary: unique per call, for tests
/// that run in parallel with the same name.
pub fn unique_scratch(group: &str, name: &str) -> PathBuf {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    scratch(group, &format!("{name}-{k}"))
}

/// A path `group/name` under the tests' temporary directory, removed if a
/// previous run left it, and not made: for commands that make their own
/// output folder.
pub fn fresh(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The seed's Fig. 4 spring constant k (N/m) of the linear dashpot.
pub const FIG4_STIFFNESS: f64 = 1.5e5;

/// The seed's Fig. 4 spheres: equal, R = 0.1 m, ρ = 1140 kg/m³.
pub fn fig4_pair() -> Pair {
    Pair::equal(0.1, 1140.0).unwrap()
}

/// The seed's Fig. 4 linear dashpot, k = 1.5e5 N/m, with damping γ (kg/s).
pub fn fig4_law(damping: f64) -> NormalLaw {
    NormalLaw::linear_dashpot(FIG4_STIFFNESS, damping).unwrap()
}

/// The seed's dissipative linear dashpot (Fig. 4: k = 1.5e5 N/m,
/// γ = 1000 kg/s) for its spheres ([`fig4_pair`]).
pub fn fig4_dashpot() -> (Pair, NormalLaw) {
    (fig4_pair(), fig4_law(1000.0))
}

/// The seed's Fig. 4 stiffness without damping (γ = 0), for its spheres.
pub fn fig4_elastic() -> (Pair, NormalLaw) {
    (fig4_pair(), fig4_law(0.0))
}

/// Soft silicon rubber (the seed's Table I: Y = 10 MPa, ν = 0.5) as a
/// viscoelastic Hertz law with dissipative constant A (s).
pub fn rubber_law(dissipation: f64) -> NormalLaw {
    NormalLaw::viscoelastic(1e7, 0.5, dissipation).unwrap()
}

/// Equal spheres of soft silicon rubber (Table I: ρ = 2000 kg/m³),
/// R = 0.1 m.
pub fn rubber_pair() -> Pair {
    Pair::equal(0.1, 2000.0).unwrap()
}

/// Soft silicon rubber spheres ([`rubber_pair`]) with A = 1e-4 s.
pub fn rubber() -> (Pair, NormalLaw) {
    (rubber_pair(), rubber_law(1e-4))
}

/// `n` velocities with independent standard-normal components (m/s) from a
/// PCG-64 seeded with `seed`: a Maxwellian at T = 1 J for m = 1 kg, not
/// shifted to zero momentum.
pub fn normal_velocities(n: usize, seed: u64) -> Vec<DVec3> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            )
        })
        .collect()
}

/// Assert that both axes of the figure `svg` (named `what` in messages)
/// carry at least three round, distinct, evenly spaced tick labels, read
/// back by [`edgas::report::svg_text`].
pub fn assert_round_ticks(svg: &str, what: &str) {
    use edgas::report::svg_text::{round_axis_problem, tick_labels};
    let (x, y) = tick_labels(svg);
    assert_eq!(round_axis_problem(&x, true), None, "{what}: x axis");
    assert_eq!(round_axis_problem(&y, true), None, "{what}: y axis");
}

/// A study's JSON text (study.json, summary.json, run.json) with the
/// wall-clock keys removed, recursively, and the output `folder` (which
/// names the scratch folder) replaced by `DIR`: what two studies of the
/// same file must agree on bit for bit.
pub fn without_clock(text: &str, folder: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                for key in [
                    "wall_seconds",
                    "cpu_seconds",
                    "collisions_per_second",
                    "cpu_seconds_per_replica",
                ] {
                    map.remove(key);
                }
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value =
        serde_json::from_str(&text.replace(&folder.display().to_string(), "DIR")).unwrap();
    strip(&mut v);
    v
}
