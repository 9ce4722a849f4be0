//! `edgas compare`: bad [compare] input (exit status 2, one message,
//! nothing written; the expected message beside each file), a small DSMC
//! comparison end to end, and engine against DSMC at φ = 0.001.

use std::path::Path;
use std::process::Command;

use edgas::dsmc::kernel::constant_outgoing;
use edgas::scenario::{self, simulate_dsmc::simulate_dsmc};

fn bad_compare(name: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let expected =
        std::fs::read_to_string(root.join(format!("tests/bad_compare/{name}.expected"))).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "compare",
            &format!("tests/bad_compare/{name}.toml"),
            "--quiet",
        ])
        .current_dir(root)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.starts_with(&format!("edgas: {}", expected.trim_end())),
        "message:  {message}\nexpected: edgas: {expected}"
    );
    assert_eq!(message.lines().count(), 1, "one message: {message}");
    assert!(!root.join(format!("target/bad-compare-out/{name}")).exists());
}

macro_rules! bad_compares {
    ($($name:ident),* $(,)?) => {
        $(#[test] fn $name() { bad_compare(stringify!($name)); })*
    };
}

bad_compares!(
    missing_section,
    unknown_method,
    rules_not_array,
    rule_without_kind,
    normal_only_engine,
    restitution_out_of_range,
);

/// −ln(E_end/E_0)/C over a run: the cooling per collision without the
/// first-order drift of T (a loss ∝ T makes ln T linear in C).
fn log_cooling(rows: &[edgas::observe::Row]) -> f64 {
    let (a, b) = (rows.first().unwrap(), rows.last().unwrap());
    -(b.kinetic_energy / a.kinetic_energy).ln()
        / (b.collisions_per_particle - a.collisions_per_particle)
}

#[test]
fn engine_and_dsmc_cool_alike_at_low_density_under_the_constant_rule() {
    // Reference: the two methods solve the same kinetic equation at
    // φ = 0.001 (g2 = 1.0025, collisions uncorrelated). Noise: K = N C/2 =
    // 2·10⁴ collisions per run, loss CV ≈ 1 (constant rule, exact: see
    // dsmc_geometric.rs) → σ ≈ 0.7% per run, 1.0% for the difference; the
    // 3% tolerance of issue 6 is 3σ.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare_cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dilute.toml");
    std::fs::write(
        &path,
        format!(
            "version = 1\n[scene]\nkind = \"event-driven\"\nparticles = 20000\npacking_fraction = 0.001\nseed = 3\n[species]\nradius = 0.1\ndensity = 1140.0\n[initial]\ntemperature = 60.0\n[rule]\nkind = \"constant\"\nrestitution = 0.7\n[run]\ncollisions_per_particle = 2.0\nsamples = 3\n[output]\ndir = \"{}\"\n",
            dir.join("out").display()
        ),
    )
    .unwrap();
    let engine = scenario::load(&path, &[]).unwrap();
    let engine_run = scenario::simulate(&engine, None, &mut |_| {}).unwrap();
    let dsmc_scene = scenario::load(&path, &["scene.kind=\"dsmc\"".to_string()]).unwrap();
    let mut rule = |e: f64, _v: f64| constant_outgoing(0.7, e);
    let dsmc_run = simulate_dsmc(&dsmc_scene, &mut rule, &mut |_| None, &mut |_| {}).unwrap();
    let (a, b) = (
        log_cooling(&engine_run.series.rows),
        log_cooling(&dsmc_run.series.rows),
    );
    assert!((a / b - 1.0).abs() < 0.03, "engine {a}, DSMC {b}");
}

#[test]
#[ignore = "needs the geometric rule in the engine (branch geo)"]
fn engine_and_dsmc_cool_alike_at_low_density_under_the_geometric_rule() {
    // Same reference and noise budget as the constant-rule test.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "compare",
            "scenarios/compare-dashpot.toml",
            "--json",
            "--set",
            "run.collisions_per_particle=2.0",
        ])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let find = |method: &str| {
        report["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["rule"] == "geometric" && r["method"] == method)
            .and_then(|r| r["cooling_per_collision"].as_f64())
            .unwrap()
    };
    let (a, b) = (find("event-driven"), find("dsmc"));
    assert!((a / b - 1.0).abs() < 0.03, "engine {a}, DSMC {b}");
}
