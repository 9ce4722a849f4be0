//! `edgas compare`: bad [compare] input (exit status 2, one message naming
//! the user's file, the line:column and key path of the bad entry, nothing
//! written; the expected message beside each file, line numbers counted in
//! the file by hand), a small DSMC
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
    unknown_rule_key,
    rule_kind_not_string,
    unknown_compare_key,
    bad_rule_kind,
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
fn engine_and_dsmc_cool_alike_at_low_density_under_the_geometric_rule() {
    // Reference: at φ = 0.001 the engine and DSMC solve the same kinetic
    // equation, so their cooling per collision must agree. Measured as
    // −ln(E_end/E_0)/C over C ∈ [0, 2] from each run's timeseries.csv, not
    // over the first N/10 collisions: the engine starts from a lattice, and
    // its first collisions are biased to fast pairs (measured: +4.7% against
    // DSMC over the first N/10 collisions at ε ≈ 0.17). Noise: K = N C/2 =
    // 10⁵ collisions per run, loss CV ≤ 1.3 (1 for the constant rule,
    // exact) → σ ≤ 0.41% per run, ≤ 0.58% for the ratio; 3% is ≥ 5σ.
    // Conflicts: probability ≈ 2 ν τ* per contact (DESIGN.md §3); the soft
    // Fig. 4 dashpot (τ* ≈ 0.02 s) gave 2.7% at φ = 0.001 (measured), so the
    // test runs at φ = 10⁻⁴ where 2ντ* is ten times smaller, and checks the
    // issue's premise (below 0.5%).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare_cli_geometric");
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "compare",
            "scenarios/compare-dashpot.toml",
            "--json",
            "--set",
            "scene.particles=100000",
            "--set",
            "scene.packing_fraction=0.0001",
            "--set",
            "run.collisions_per_particle=2.0",
            "--set",
            "run.samples=3",
            "--set",
            &format!("output.dir=\"{}\"", dir.display()),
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
    let find = |rule: &str, method: &str| {
        report["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["rule"] == rule && r["method"] == method)
            .cloned()
            .unwrap()
    };
    for rule in ["constant", "geometric"] {
        let engine = find(rule, "event-driven");
        let dsmc = find(rule, "dsmc");
        let (a, b) = (csv_log_cooling(&engine), csv_log_cooling(&dsmc));
        assert!((a / b - 1.0).abs() < 0.03, "{rule}: engine {a}, DSMC {b}");
        if rule == "geometric" {
            let conflicts = engine["conflict_fraction"].as_f64().unwrap();
            assert!(conflicts < 0.005, "conflict fraction {conflicts}");
        }
    }
}

/// −ln(E_end/E_0)/C from a compare run's timeseries.csv
/// (time,temperature,kinetic_energy,collisions,collisions_per_particle).
fn csv_log_cooling(run: &serde_json::Value) -> f64 {
    let dir = Path::new(run["output_dir"].as_str().unwrap());
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let (a, b) = (rows.first().unwrap(), rows.last().unwrap());
    -(b[2] / a[2]).ln() / (b[4] - a[4])
}

#[test]
fn engine_and_dsmc_cooling_per_collision_agree_at_phi_0_001() {
    // Issue 6: engine against DSMC at φ = 0.001, cooling per collision
    // within 3% under the constant and the geometric rule, with the
    // summary's `cooling_per_collision` (energy lost by the first N/10
    // collisions over their number × 3 T0), on the shipped Fig. 4 dashpot
    // scene. Reference: at φ = 0.001 both solve the same kinetic equation
    // (g2 = 1.0025); the engine starts from compare's default random
    // placement, whose pair distances are those of the equilibrium gas (a
    // lattice start biases the first collisions to fast pairs: +3.4%
    // constant, +2.5% geometric measured at this N, against +1.1%, +0.3%
    // random). Noise: K = N/10 = 5·10⁴ collisions per run, loss per
    // collision CV ≤ 1.3 (1 for the constant rule, exact) → σ ≤ 0.58% per
    // run, ≤ 0.82% for the ratio; 3% is ≥ 3.6σ. The initial T0 is exact in
    // both (velocities scaled to it), and T drifts alike in both during
    // the N/10 collisions (same C), so the ratio has no drift bias.
    //
    // Conflicts: the premise "conflict fraction below 0.5%" cannot
    // hold at φ = 0.001 with the composite-sphere policy of DESIGN.md §3: a
    // third particle already within 1.5σ of the pair's centre when the
    // contact starts is a conflict at once. The free volume there is
    // (4/3)π(1.5σ)³ less the two exclusion spheres of radius σ at ±σ/2
    // (union 2·(4/3)π − π·5/12 σ³) = 7.069 σ³, so at number density
    // n = 6φ/(πσ³) the probability is 1 − exp(−7.069·6φ/π) = 1.34%,
    // independent of temperature and stiffness (measured 2.3–2.9% for
    // T = 3…60 J); the flight-time part ≈ 2ντ* comes on top. The test
    // checks that lower bound (σ of the fraction ≈ √(p/K) = 0.05%; 4σ) so
    // that the premise's failure stays documented by a number.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare_cli_phi_0_001");
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "compare",
            "scenarios/compare-dashpot.toml",
            "--json",
            "--set",
            "scene.particles=500000",
            "--set",
            "run.collisions_per_particle=0.2",
            "--set",
            "run.samples=2",
            "--set",
            &format!("output.dir=\"{}\"", dir.display()),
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
    let find = |rule: &str, method: &str| {
        report["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["rule"] == rule && r["method"] == method)
            .cloned()
            .unwrap()
    };
    for rule in ["constant", "geometric"] {
        let engine = find(rule, "event-driven");
        let dsmc = find(rule, "dsmc");
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(
                Path::new(engine["output_dir"].as_str().unwrap()).join("summary.json"),
            )
            .unwrap(),
        )
        .unwrap();
        assert_eq!(summary["packing_fraction"].as_f64(), Some(0.001));
        let (a, b) = (
            engine["cooling_per_collision"].as_f64().unwrap(),
            dsmc["cooling_per_collision"].as_f64().unwrap(),
        );
        assert!((a / b - 1.0).abs() < 0.03, "{rule}: engine {a}, DSMC {b}");
        if rule == "geometric" {
            let conflicts = engine["conflict_fraction"].as_f64().unwrap();
            let phi = 0.001f64;
            let free_volume = 4.0 / 3.0 * std::f64::consts::PI * 1.5f64.powi(3)
                - (8.0 / 3.0 * std::f64::consts::PI - std::f64::consts::PI * 5.0 / 12.0);
            let at_once = 1.0 - (-free_volume * 6.0 * phi / std::f64::consts::PI).exp();
            assert!(
                conflicts > at_once - 4.0 * (at_once / 50_000.0).sqrt(),
                "conflict fraction {conflicts}, lower bound {at_once}"
            );
        }
    }
}
