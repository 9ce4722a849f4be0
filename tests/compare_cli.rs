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
    // over the first N/10 collisions (chosen when compare started the engine
    // from a lattice, whose first collisions are biased to fast pairs:
    // +4.7% against DSMC over the first N/10 collisions at ε ≈ 0.17; compare
    // now starts from random placement, and the N/10 measure is tested at
    // φ = 0.001 below). Noise: K = N C/2 =
    // 10⁵ collisions per run, loss CV ≤ 1.3 (1 for the constant rule,
    // exact) → σ ≤ 0.41% per run, ≤ 0.58% for the ratio; 3% is ≥ 5σ.
    // Conflicts: probability ≈ 2 ν τ* per contact (DESIGN.md §3); the soft
    // Fig. 4 dashpot (τ* ≈ 0.02 s) gave 2.7% at φ = 0.001 under the composite
    // policy, 1.25% under the member spheres and 0.58% under the exact
    // test (measured), so the
    // test runs at φ = 10⁻⁴ where 2ντ* is ten times smaller, and checks the
    // issue's premise (below 0.5%).
    let report = compare_dashpot(
        "compare_cli_geometric",
        &[
            "scene.particles=100000",
            "scene.packing_fraction=0.0001",
            "run.collisions_per_particle=2.0",
            "run.samples=3",
        ],
    );
    let find = |rule: &str, method: &str| find_run(&report, rule, method);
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
    // Conflicts (DESIGN.md §3, exact policy: a third sphere is a conflict
    // only if it meets a member on its release arc, src/engine/conflict.rs):
    // expected ≈ 2ντ* per contact from third particles arriving during the
    // contact (`conflicts_in_flight`: 1.3 ν ⟨τ*⟩ = 0.33% here), plus
    // conflicts with a member's previous partner, released at distance σ
    // and receding slowly (ε ≈ 0.01 for this dashpot), that the member's
    // new motion runs into. Measured 0.58% (a debug count over these
    // 50 000 contacts: 179 with other spheres, 109 with the previous
    // partner, 102 of them in the first tenth of the contact; most likely
    // follow-ups of a conflict, whose released member touches the third
    // sphere and starts a contact with it at once — not verified). The
    // bounding-sphere policy gave 1.25%, the
    // composite policy 2.7%. The premise "below 0.5%" therefore
    // does not hold for this soft, very inelastic scene at φ = 0.001 and
    // T0 = 60 J; this test checks the kinetic-theory lower bound, and the
    // next one the premise in the same scene at T0 = 15 J.
    let report = compare_dashpot(
        "compare_cli_phi_0_001",
        &[
            "scene.particles=500000",
            "run.collisions_per_particle=0.2",
            "run.samples=2",
        ],
    );
    engine_and_dsmc_agree_at_phi_0_001(&report, 60.0);
}

#[test]
fn engine_and_dsmc_agree_at_phi_0_001_where_conflicts_stay_below_half_a_percent() {
    // Issue 6, as worded: "engine against DSMC at φ = 0.001 (conflict
    // fraction below 0.5%): cooling per collision agrees within 3% under
    // the constant and the geometric rule". The shipped Fig. 4 dashpot at
    // T0 = 60 J has 0.58% conflicts at φ = 0.001 (test above), so this test
    // takes the same scene four times cooler, T0 = 15 J: the conflicts
    // per contact scale as 2ντ*, with ν ∝ √T at fixed φ and τ* of the
    // linear dashpot (Eq. 21) close to its central-collision value, which
    // does not depend on the impact speed (Eq. 22: τ = π√(m_eff/k) for
    // γ = 0), so the in-flight part about halves; the previous-partner part
    // shrinks with the rotation φ*, which grows with the tangential speed
    // (Eq. 17). Measured at 15 J: 0.34%; at 30 J: 0.46%. Reference for the cooling: both methods solve
    // the same kinetic equation at φ = 0.001 (g2 = 1.0025). Noise as in the
    // test above: σ ≤ 0.82% for the ratio of the N/10 measures, 3% ≥ 3.6σ.
    // Conflict threshold: K = 5·10⁴ contacts, σ = √(p/K) ≤ √(0.005/K) =
    // 0.032%, so a true fraction of 0.37% or less passes the 0.5% bound at
    // ≥ 4σ; the lower bound is the kinetic-theory flux at 15 J.
    let t0 = 15.0;
    let report = compare_dashpot(
        "compare_cli_phi_0_001_cool",
        &[
            "scene.particles=500000",
            "run.collisions_per_particle=0.2",
            "run.samples=2",
            &format!("initial.temperature={t0:.1}"),
        ],
    );
    let conflicts = engine_and_dsmc_agree_at_phi_0_001(&report, t0);
    assert!(conflicts < 0.005, "conflict fraction {conflicts}");
}

/// The checks shared by the φ = 0.001 tests on a compare `report` of the
/// Fig. 4 dashpot at initial temperature `t0` (J), N = 5·10⁵, C = 0.2: the
/// engine ran at φ = 0.001; engine and DSMC `cooling_per_collision` agree
/// within 3% for both rules; the geometric engine run's conflict fraction,
/// returned, is at least the kinetic-theory flux (`conflicts_in_flight`).
fn engine_and_dsmc_agree_at_phi_0_001(report: &serde_json::Value, t0: f64) -> f64 {
    let mut conflicts = f64::NAN;
    for rule in ["constant", "geometric"] {
        let engine = find_run(report, rule, "event-driven");
        let dsmc = find_run(report, rule, "dsmc");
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
            conflicts = engine["conflict_fraction"].as_f64().unwrap();
            let low = conflicts_in_flight(0.001, t0);
            // Noise: K = N C/2 = 5·10⁴ contacts, σ = √(p/K) ≤ 0.05%; 4σ.
            // T falls by ≈ 6% over C = 0.2 (cooling 0.29 per collision), so
            // ν by ≤ 3%: the lower bound allows 3% less.
            let noise = 4.0 * (conflicts / 50_000.0).sqrt();
            assert!(
                conflicts > 0.97 * low - noise,
                "conflict fraction {conflicts}, kinetic-theory lower bound {low}"
            );
        }
    }
    conflicts
}

/// Kinetic-theory lower bound on the conflict fraction of the shipped
/// Fig. 4 dashpot scene (R = 0.1 m, ρ = 1140 kg/m³, k = 1.5e5 N/m,
/// γ = 1000 kg/s) at packing fraction `phi` and temperature `t` (J): the
/// conflicts from third particles arriving during the contact. During τ*
/// the pair moves rigidly with its centre of mass V; third particles
/// (density n, Enskog g2 ignored: 0.25% at φ = 0.001) arrive with velocity
/// u − V, isotropic with variance T/m + T/(2m) per component, mean speed
/// √(3/4)·⟨|g|⟩ (⟨|g|⟩ = √(16T/(πm))). The mean flux of an isotropic gas
/// onto a convex body is n⟨|u − V|⟩·S/4 (S its surface, Cauchy). A third
/// particle whose centre enters the union of the two exclusion spheres of
/// radius σ around the members (capsule of radius σ and length σ, S/4 =
/// 1.5πσ²) must have touched a member's bounding sphere no later. Averaged
/// over contacts: |g| with density ∝ v³ exp(−v²/v_s²), v_s² = 4T/m, and
/// dp/de = 2e, by the midpoint rule (60 × 30 points, each a contact-solver
/// call for τ*). (The same estimate for the elastic dashpot, τ* ≈ π/ω =
/// 12.5 ms: 0.39%, matches
/// the measured conflicts after the start of the contact, 192 of 50 000.)
fn conflicts_in_flight(phi: f64, t: f64) -> f64 {
    use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};
    use std::f64::consts::PI;
    let pair = Pair::equal(0.1, 1140.0).unwrap();
    let law = NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap();
    let sigma = 0.2f64;
    let m = pair.mass1;
    let n = 6.0 * phi / (PI * sigma.powi(3));
    let mean_u = (0.75f64).sqrt() * (16.0 * t / (PI * m)).sqrt();
    let vs = (4.0 * t / m).sqrt();
    let (nv, ne) = (60, 30);
    let v_max = 5.0 * vs;
    let (mut weight, mut sum) = (0.0, 0.0);
    for a in 0..nv {
        let v = (a as f64 + 0.5) * v_max / nv as f64;
        let wv = v.powi(3) * (-(v / vs).powi(2)).exp();
        for b in 0..ne {
            let e = (b as f64 + 0.5) / ne as f64;
            let w = wv * 2.0 * e;
            let out = solve(&pair, &law, None, v, e, &SolverOptions::default()).unwrap();
            weight += w;
            sum += w * n * 1.5 * PI * sigma * sigma * mean_u * out.release_time;
        }
    }
    sum / weight
}

/// `edgas compare scenarios/compare-dashpot.toml --json` with `sets` (each
/// a `--set` value) and the output in a scratch folder `dir_name`; the
/// parsed `{"runs": [...], "ratios": {...}}`.
fn compare_dashpot(dir_name: &str, sets: &[&str]) -> serde_json::Value {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir_name);
    let mut command = Command::new(env!("CARGO_BIN_EXE_edgas"));
    command.args(["compare", "scenarios/compare-dashpot.toml", "--json"]);
    for set in sets {
        command.args(["--set", set]);
    }
    let out = command
        .args(["--set", &format!("output.dir=\"{}\"", dir.display())])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The run of `report` with this rule kind and method.
fn find_run(report: &serde_json::Value, rule: &str, method: &str) -> serde_json::Value {
    report["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["rule"] == rule && r["method"] == method)
        .cloned()
        .unwrap()
}

/// `--set compare.…` acts on the comparison itself (before, each run's
/// scenario got the key and refused it): two constant-ε rules, DSMC only.
/// References: the runs are the overridden rules × methods, and each run's
/// theory is the closed form (1 − ε²)/3 of its own ε (0.9, 0.5), so the
/// rules did come from the override and not from the file.
#[test]
fn set_overrides_the_compare_section() {
    let report = compare_dashpot(
        "set-compare",
        &[
            "scene.particles=2000",
            "compare.rules=[{kind = \"constant\", restitution = 0.9}, {kind = \"constant\", restitution = 0.5}]",
            "compare.methods=[\"dsmc\"]",
        ],
    );
    let runs = report["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for (run, restitution) in runs.iter().zip([0.9f64, 0.5]) {
        assert_eq!(
            (run["rule"].as_str(), run["method"].as_str()),
            (Some("constant"), Some("dsmc"))
        );
        let theory = run["theory_cooling_per_collision"].as_f64().unwrap();
        assert!((theory - (1.0 - restitution * restitution) / 3.0).abs() < 1e-12);
    }
}

/// `edgas compare scenarios/compare-dashpot.toml --quiet --set <argument>`
/// that must be refused as bad input: exit status 2, one message line,
/// nothing written; returns the message.
fn refused_compare_override(dir_name: &str, argument: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir_name);
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["compare", "scenarios/compare-dashpot.toml", "--quiet"])
        .args(["--set", argument])
        .args(["--set", &format!("output.dir=\"{}\"", dir.display())])
        .current_dir(root)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(message.lines().count(), 1, "one message: {message}");
    assert!(!dir.exists());
    message
}

/// A bad `--set compare.…` value is bad input like a bad file entry: exit
/// status 2, one message naming the argument and the key, nothing written.
#[test]
fn a_bad_compare_override_names_the_argument() {
    let message = refused_compare_override("bad-set-compare", "compare.methods=[\"md\"]");
    assert!(
        message.starts_with(
            "edgas: --set compare.methods=[\"md\"]: compare.methods[0]: \"md\" is not a method"
        ),
        "{message}"
    );
}

/// A bad key inside a rule entry given by `--set compare.rules=…` is found
/// when the run's scenario is validated; the message names that argument,
/// not the place of the file's own `[compare]` rules (which it replaced).
#[test]
fn a_bad_rule_in_a_compare_override_names_the_argument() {
    let argument = "compare.rules=[{kind = \"constant\", restitution = 2.0}]";
    let message = refused_compare_override("bad-set-compare-rule", argument);
    let expected = format!(
        "edgas: compare rules[0] (kind \"constant\") with method \"dsmc\": --set {argument}: compare.rules[0].restitution: 2 is out of range"
    );
    assert!(message.starts_with(&expected), "{message}");
}
