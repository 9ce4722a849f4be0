//! `edgas study`: bad [study] input (exit status 2, one message naming
//! the user's file, the line:column and key path of the bad entry, nothing
//! written; the expected message beside each file, line and column
//! counted in the file by hand), the estimator against closed forms and
//! DSMC, honest standard errors, determinism under --jobs, resume and
//! interruption.

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use edgas::dsmc::kernel::constant_outgoing;
use edgas::run::dsmc::simulate_dsmc;
use edgas::{run, scenario};
use serde_json::Value;
use support::without_clock;

fn bad_study(name: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let expected =
        std::fs::read_to_string(root.join(format!("tests/bad_study/{name}.expected"))).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["study", &format!("tests/bad_study/{name}.toml"), "--quiet"])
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
    assert!(!root.join(format!("target/bad-study-out/{name}")).exists());
}

macro_rules! bad_studies {
    ($($name:ident),* $(,)?) => {
        $(#[test] fn $name() { bad_study(stringify!($name)); })*
    };
}

bad_studies!(
    missing_section,
    compare_section,
    unknown_method,
    rules_not_array,
    rule_without_kind,
    normal_only_engine,
    restitution_out_of_range,
    unknown_rule_key,
    rule_kind_not_string,
    unknown_study_key,
    bad_rule_kind,
    unknown_grid_key,
    grid_value_out_of_range,
    empty_grid_array,
    grid_sets_the_seed,
    zero_replicas,
    unknown_fit_key,
    too_few_collisions_after_skip,
    too_few_samples_in_window,
    slurm_unknown_key,
    slurm_bad_time,
    slurm_bad_memory,
    slurm_zero_runs_per_task,
    slurm_zero_max_parallel,
    slurm_bad_partition,
    slurm_extra_not_strings,
    slurm_not_a_table,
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
    // 3% tolerance below is 3σ.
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
    let engine_run = run::simulate(&engine, None, &mut |_| {}).unwrap();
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
    // now starts from random placement; the study's estimator is tested
    // against DSMC at φ = 0.001 below). Noise: K = N C/2 =
    // 10⁵ collisions per run, loss CV ≤ 1.3 (1 for the constant rule,
    // exact) → σ ≤ 0.41% per run, ≤ 0.58% for the ratio; 3% is ≥ 5σ.
    // Conflicts: probability ≈ 2 ν τ* per contact (docs/geometric-rule.md); the soft
    // Fig. 4 dashpot (τ* ≈ 0.02 s) gives 0.58% at φ = 0.001 under the exact
    // test (docs/geometric-rule.md), so the test runs at φ = 10⁻⁴ where 2ντ*
    // is ten times smaller, and checks that conflicts stay rare there
    // (below 0.5%).
    let report = study_dashpot(
        "study_cli_geometric",
        &[
            "scene.particles=100000",
            "scene.packing_fraction=0.0001",
            "run.collisions_per_particle=2.0",
            "run.samples=30",
            "study.replicas=1",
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

/// −ln(E_end/E_0)/C from a study run's timeseries.csv
/// (time,temperature,kinetic_energy,collisions,collisions_per_particle).
fn csv_log_cooling(run: &serde_json::Value) -> f64 {
    let dir = Path::new(run["folder"].as_str().unwrap());
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let (a, b) = (rows.first().unwrap(), rows.last().unwrap());
    -(b[2] / a[2]).ln() / (b[4] - a[4])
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
    use edgas::contact::{SolverOptions, solve};
    use std::f64::consts::PI;
    let (pair, law) = support::fig4_dashpot();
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

/// A scratch folder under the test target dir, emptied (the study makes
/// it).
fn scratch(name: &str) -> PathBuf {
    support::fresh("study_cli", name)
}

/// `edgas study FILE --json` (FILE relative to the crate) with `sets`
/// (each a `--set` value), `extra` arguments and the output in the scratch
/// folder `dir`; the parsed study.json. Panics unless it exits 0.
fn study_json(file: &str, dir: &Path, sets: &[&str], extra: &[&str]) -> Value {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut command = Command::new(env!("CARGO_BIN_EXE_edgas"));
    command.args(["study", file, "--json"]).args(extra);
    for set in sets {
        command.args(["--set", set]);
    }
    let out = command
        .args(["--set", &format!("output.dir=\"{}\"", dir.display())])
        .current_dir(root)
        .output()
        .unwrap();
    support::ok(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// [`study_json`] of scenarios/study-dashpot.toml in a fresh scratch
/// folder `dir_name`.
fn study_dashpot(dir_name: &str, sets: &[&str]) -> Value {
    study_json(
        "scenarios/study-dashpot.toml",
        &scratch(dir_name),
        sets,
        &[],
    )
}

/// The run of `report` with this rule kind and method (replica 0).
fn find_run(report: &Value, rule: &str, method: &str) -> Value {
    report["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["rule"] == rule && r["method"] == method && r["replica"] == 0)
        .cloned()
        .unwrap()
}

/// The configuration of `report` with this rule kind and method.
fn find_configuration(report: &Value, rule: &str, method: &str) -> Value {
    report["configurations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["rule"] == rule && r["method"] == method)
        .cloned()
        .unwrap()
}

/// (mean, se) of a `{"mean", "se", "n"}` entry.
fn mean_se(v: &Value) -> (f64, f64) {
    (v["mean"].as_f64().unwrap(), v["se"].as_f64().unwrap())
}

/// `--set study.…` acts on the study itself: two constant-ε rules, DSMC
/// only, 3 replicas. References: the runs are the overridden rules ×
/// methods × replicas with seeds scene.seed + r, and each configuration's
/// theory is the closed form (1 − ε²)/3 of its own ε (0.9, 0.5), so the
/// rules did come from the override and not from the file.
#[test]
fn set_overrides_the_study_section() {
    let report = study_dashpot(
        "set-study",
        &[
            "scene.particles=2000",
            "study.rules=[{kind = \"constant\", restitution = 0.9}, {kind = \"constant\", restitution = 0.5}]",
            "study.methods=[\"dsmc\"]",
            "study.replicas=3",
            "scene.seed=40",
        ],
    );
    let runs = report["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    for (k, run) in runs.iter().enumerate() {
        assert_eq!(run["configuration"], k / 3);
        assert_eq!(run["replica"], k % 3);
        assert_eq!(run["seed"], 40 + k % 3);
        assert_eq!(run["method"], "dsmc");
    }
    let configurations = report["configurations"].as_array().unwrap();
    for (c, restitution) in configurations.iter().zip([0.9f64, 0.5]) {
        let theory = c["theory"].as_f64().unwrap();
        assert!((theory - (1.0 - restitution * restitution) / 3.0).abs() < 1e-12);
        assert_eq!(c["replicas"], 3);
        assert_eq!(c["cooling_rate"]["n"], 3);
    }
    assert!(configurations[0].get("ratio").is_none());
    assert!(configurations[1]["ratio"]["value"].as_f64().unwrap() > 1.0);
}

/// `edgas study scenarios/study-dashpot.toml --quiet` with `args` that
/// must be refused as bad input: exit status 2, one message line, nothing
/// written; returns the message.
fn refused_study(dir_name: &str, args: &[&str]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch(dir_name);
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["study", "scenarios/study-dashpot.toml", "--quiet"])
        .args(args)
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

/// A bad `--set study.…` value is bad input like a bad file entry: exit
/// status 2, one message naming the argument and the key, nothing written.
#[test]
fn a_bad_study_override_names_the_argument() {
    let message = refused_study("bad-set-study", &["--set", "study.methods=[\"md\"]"]);
    assert!(
        message.starts_with(
            "edgas: --set study.methods=[\"md\"]: study.methods[0]: \"md\" is not a method"
        ),
        "{message}"
    );
}

/// A bad key inside a rule entry given by `--set study.rules=…` is found
/// when the run's scenario is validated; the message names that argument,
/// not the place of the file's own `[study]` rules (which it replaced).
#[test]
fn a_bad_rule_in_a_study_override_names_the_argument() {
    let argument = "study.rules=[{kind = \"constant\", restitution = 2.0}]";
    let message = refused_study("bad-set-study-rule", &["--set", argument]);
    let expected = format!(
        "edgas: study rules[0] (kind \"constant\"), method \"dsmc\": --set {argument}: study.rules[0].restitution: 2 is out of range"
    );
    assert!(message.starts_with(&expected), "{message}");
}

/// A `--set` of a key that the grid varies would be overwritten at every
/// point: refused, naming the grid entry. `--jobs 0` is refused too.
#[test]
fn a_set_of_a_grid_key_and_zero_jobs_are_refused() {
    let message = refused_study(
        "set-grid-key",
        &[
            "--set",
            "study.grid={\"initial.temperature\" = [15.0, 60.0]}",
            "--set",
            "initial.temperature=30.0",
        ],
    );
    assert!(
        message.starts_with("edgas: --set initial.temperature=30.0: initial.temperature is varied by study.grid.\"initial.temperature\""),
        "{message}"
    );
    let message = refused_study("zero-jobs", &["--jobs", "0"]);
    assert!(
        message.starts_with("edgas: --jobs 0: allowed 1 or more"),
        "{message}"
    );
}

/// A study of the Fig. 4 dashpot with DSMC alone and a constant ε (no
/// material: the fit window opens at t = 0), N = 20 000 to C = 1.1, from
/// base seed `seed` with `replicas` replicas; its configuration entry.
fn dsmc_constant_study(dir: &Path, seed: u64, replicas: usize) -> Value {
    let report = study_json(
        "scenarios/study-dashpot.toml",
        dir,
        &[
            "study.rules=[{kind = \"constant\", restitution = 0.8}]",
            "study.methods=[\"dsmc\"]",
            &format!("study.replicas={replicas}"),
            &format!("scene.seed={seed}"),
        ],
        &["--force"],
    );
    report["configurations"][0].clone()
}

#[test]
fn dsmc_cooling_per_collision_matches_the_closed_form_with_honest_errors() {
    // Reference: ζ0 = −d ln T/dC at a Maxwellian is (1 − ε²)/3 = 0.12 for
    // ε = 0.8 (Haff; theory::cooling), which DSMC solves exactly
    // (molecular chaos is its model).
    //
    // Honest errors need independent replicas: K = 12 studies with base
    // seeds 1000 k, 8 replicas each. If each study's s.e. is honest, the
    // spread of the K study means, S² = Σ (m_k − m̄)²/(K − 1), and the
    // pooled replica variance over R, mean(s_k²) (s_k the reported s.e.),
    // estimate the same variance of a study mean: F = S²/mean(s_k²) is
    // distributed as F(K − 1, K(R − 1)) = F(11, 84) for normal per-replica
    // estimates (S² and the s_k² are independent), whose 0.1% and 99.9%
    // quantiles are 0.160 and 3.24 (Simpson integration of the F density).
    // An s.e. too small by √2 would give F ≈ 2 on average... and one too
    // large by √2 F ≈ 0.5: the bounds catch a factor ≈ 2 in variance
    // at this K.
    //
    // Agreement: the grand mean over the K studies against (1 − ε²)/3
    // within 3 of its s.e. S/√K (t with 11 degrees of freedom: 1.2% two-
    // sided at 3; fixed seeds).
    let theory = (1.0f64 - 0.64) / 3.0;
    let dir = scratch("dsmc-honest");
    let (mut means, mut variances) = (Vec::new(), Vec::new());
    for k in 0..12u64 {
        let c = dsmc_constant_study(&dir, 1000 * k, 8);
        assert!((c["theory"].as_f64().unwrap() - theory).abs() < 1e-15);
        let (m, se) = mean_se(&c["zeta0"]);
        assert_eq!(c["zeta0"]["n"], 8);
        means.push(m);
        variances.push(se * se);
    }
    let k = means.len() as f64;
    let grand = means.iter().sum::<f64>() / k;
    let spread = means.iter().map(|m| (m - grand).powi(2)).sum::<f64>() / (k - 1.0);
    let pooled = variances.iter().sum::<f64>() / k;
    let f = spread / pooled;
    assert!(
        (0.160..3.24).contains(&f),
        "F = {f}: spread {spread}, pooled {pooled}"
    );
    let se = (spread / k).sqrt();
    assert!(
        (grand - theory).abs() < 3.0 * se,
        "ζ0 = {grand} ± {se}, theory {theory}"
    );
}

#[test]
fn engine_and_dsmc_agree_at_phi_0_001_under_the_geometric_rule() {
    // Reference: at φ = 0.001 (g2 = 1.0025) the engine and DSMC solve the
    // same kinetic equation, so their γ0 and ζ0 must agree within 3
    // combined standard errors √(se_a² + se_b²) (fixed seeds; the two
    // methods' replicas are independent). The dashpot at T0 = 15 J keeps
    // the engine's conflicts below 0.5% (checked: with more, the engine
    // is no longer the isolated-collision gas DSMC models); the window
    // opens two central contact times after t = 0, past the start-up of
    // the engine's contact population (energy booked at release).
    let report = study_dashpot(
        "study_cli_phi_0_001",
        &[
            "scene.particles=100000",
            "initial.temperature=15.0",
            "study.rules=[{kind = \"geometric\"}]",
            "study.replicas=6",
        ],
    );
    let engine = find_configuration(&report, "geometric", "event-driven");
    let dsmc = find_configuration(&report, "geometric", "dsmc");
    for key in ["cooling_rate", "zeta0"] {
        let (a, sa) = mean_se(&engine[key]);
        let (b, sb) = mean_se(&dsmc[key]);
        let combined = (sa * sa + sb * sb).sqrt();
        assert!(
            (a - b).abs() < 3.0 * combined,
            "{key}: engine {a} ± {sa}, DSMC {b} ± {sb}"
        );
        // and the errors are small enough for the check to mean something
        assert!(combined < 0.02 * b, "{key}: combined se {combined} of {b}");
    }
    let conflicts = engine["conflict_fraction"]["mean"].as_f64().unwrap();
    // the kinetic-theory lower bound for arrivals during the contact, and
    // the premise of the comparison
    assert!(
        conflicts > 0.97 * conflicts_in_flight(0.001, 15.0),
        "{conflicts}"
    );
    assert!(conflicts < 0.005, "conflict fraction {conflicts}");
}

/// Every file under `dir` (relative path → contents), run.json's and
/// summary.json's wall-clock keys removed.
fn run_files(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue; // not made yet
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let name = path.strip_prefix(dir).unwrap().display().to_string();
            if path.file_name().unwrap().to_string_lossy().starts_with('.') {
                continue; // a write in progress (write_atomically's temporary)
            }
            match std::fs::read_to_string(&path) {
                Ok(text) => {
                    out.insert(name, text);
                }
                // renamed away under a study that is still writing
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => panic!("{}: {e}", path.display()),
            }
        }
    }
    out
}

/// The small study of the determinism and resume tests: the dashpot with
/// both rules and methods, 2 replicas, N = 3000.
const SMALL: &[&str] = &["scene.particles=3000", "study.replicas=2"];

#[test]
fn one_and_two_worker_threads_give_the_same_bits() {
    // Reference: each run is single-threaded and seeded from (scene.seed,
    // replica) only, so its time series and summary are the same bits
    // under any number of threads; study.json and study.csv then agree too,
    // apart from wall-clock keys.
    let (a, b) = (scratch("jobs-1"), scratch("jobs-2"));
    let ja = study_json("scenarios/study-dashpot.toml", &a, SMALL, &["--jobs", "1"]);
    let jb = study_json("scenarios/study-dashpot.toml", &b, SMALL, &["--jobs", "2"]);
    assert_eq!(ja["runs"].as_array().unwrap().len(), 8);
    let (fa, fb) = (run_files(&a.join("runs")), run_files(&b.join("runs")));
    assert_eq!(fa.len(), 8 * 4); // scenario.toml, timeseries.csv, summary.json, run.json
    for (name, text) in &fa {
        let other = &fb[name];
        if name.ends_with("timeseries.csv") {
            assert_eq!(text, other, "{name}");
        } else if name.ends_with(".json") {
            assert_eq!(without_clock(text, &a), without_clock(other, &b), "{name}");
        } else {
            assert_eq!(
                text.replace(&a.display().to_string(), "DIR"),
                other.replace(&b.display().to_string(), "DIR"),
                "{name}"
            );
        }
    }
    assert_eq!(
        without_clock(&ja.to_string(), &a),
        without_clock(&jb.to_string(), &b)
    );
    let curves = |d: &Path| std::fs::read_to_string(d.join("curves.csv")).unwrap();
    assert_eq!(curves(&a), curves(&b));
}

/// The run.json of every run under `dir`, by folder (it holds the run's
/// wall-clock seconds: a rerun run has a new one).
fn markers(dir: &Path) -> BTreeMap<String, String> {
    run_files(&dir.join("runs"))
        .into_iter()
        .filter(|(name, _)| name.ends_with("run.json"))
        .collect()
}

#[test]
fn a_rerun_reuses_finished_runs_and_redoes_exactly_what_changed() {
    // A second identical study runs nothing (every run.json unchanged, and
    // the report is the same); changing the second rule (its max_error, a
    // key of that rule only) reruns exactly its 4 runs (2 methods × 2
    // replicas); --force reruns all 8.
    let dir = scratch("resume");
    let file = "scenarios/study-dashpot.toml";
    let first = study_json(file, &dir, SMALL, &[]);
    let before = markers(&dir);
    assert_eq!(before.len(), 8);
    let again = study_json(file, &dir, SMALL, &[]);
    assert_eq!(markers(&dir), before);
    assert_eq!(first, again);
    let mut changed = SMALL.to_vec();
    changed.push("study.rules=[{kind = \"constant\", restitution = \"central\"}, {kind = \"geometric\", max_error = 1e-7}]");
    study_json(file, &dir, &changed, &[]);
    let after = markers(&dir);
    let rerun: Vec<&String> = after
        .iter()
        .filter(|(k, v)| before.get(*k) != Some(v))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(rerun.len(), 4, "{rerun:?}");
    assert!(
        rerun.iter().all(|k| k.contains("-r1-geometric-")),
        "{rerun:?}"
    );
    study_json(file, &dir, &changed, &["--force"]);
    let forced = markers(&dir);
    assert!(forced.iter().all(|(k, v)| after[k] != *v));
}

#[test]
fn an_interrupted_study_keeps_its_finished_runs_and_a_rerun_completes_it() {
    // SIGINT while runs are going: exit status 130, the runs finished by
    // then keep their folders (run.json), none half-written is marked
    // finished, and the same command again runs only the rest, ending with
    // the report an uninterrupted study gives (apart from wall-clock keys).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("interrupted");
    let sets = [
        "scene.particles=20000",
        "study.replicas=6",
        "study.methods=[\"event-driven\"]",
    ];
    let mut command = Command::new(env!("CARGO_BIN_EXE_edgas"));
    command
        .args([
            "study",
            "scenarios/study-dashpot.toml",
            "--quiet",
            "--jobs",
            "1",
        ])
        .current_dir(root);
    for set in sets {
        command.args(["--set", set]);
    }
    command.args(["--set", &format!("output.dir=\"{}\"", dir.display())]);
    let mut child = command.spawn().unwrap();
    let start = std::time::Instant::now();
    while markers(&dir).is_empty() || !dir.join("runs").exists() {
        assert!(start.elapsed().as_secs() < 120, "no run finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SAFETY: kill(2) with a pid we own and a valid signal number.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let kept = markers(&dir);
    assert!(
        !kept.is_empty() && kept.len() < 12,
        "{} of 12 kept",
        kept.len()
    );
    let resumed = study_json("scenarios/study-dashpot.toml", &dir, &sets, &[]);
    let after = markers(&dir);
    assert_eq!(after.len(), 12);
    for (k, v) in &kept {
        assert_eq!(&after[k], v, "{k} was run again");
    }
    let fresh_dir = scratch("uninterrupted");
    let fresh = study_json("scenarios/study-dashpot.toml", &fresh_dir, &sets, &[]);
    assert_eq!(
        without_clock(&resumed.to_string(), &dir),
        without_clock(&fresh.to_string(), &fresh_dir)
    );
}

#[test]
fn compare_is_an_alias_of_study() {
    let (a, b) = (scratch("alias-study"), scratch("alias-compare"));
    let sets = [
        "scene.particles=2000",
        "study.replicas=1",
        "study.methods=[\"dsmc\"]",
    ];
    let ja = study_json("scenarios/study-dashpot.toml", &a, &sets, &[]);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut command = Command::new(env!("CARGO_BIN_EXE_edgas"));
    command.args(["compare", "scenarios/study-dashpot.toml", "--json"]);
    for set in sets {
        command.args(["--set", set]);
    }
    let out = command
        .args(["--set", &format!("output.dir=\"{}\"", b.display())])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(out.status.success());
    let jb: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        without_clock(&ja.to_string(), &a),
        without_clock(&jb.to_string(), &b)
    );
}

#[test]
fn the_outputs_have_their_fixed_names() {
    // docs/studies.md "Fixed names": scripts depend on them.
    let dir = scratch("fixed-names");
    let report = study_json(
        "scenarios/study-dashpot.toml",
        &dir,
        &[
            "scene.particles=2000",
            "study.replicas=2",
            "study.grid={\"initial.temperature\" = [15.0, 60.0]}",
        ],
        &[],
    );
    let run = &report["runs"][0];
    for key in [
        "configuration",
        "replica",
        "seed",
        "rule",
        "method",
        "point",
        "zeta0",
        "cooling_rate",
        "frequency_ratio",
        "wall_seconds",
        "cpu_seconds",
        "collisions",
        "collisions_per_second",
    ] {
        assert!(run.get(key).is_some(), "runs[0] lacks {key}");
    }
    assert_eq!(run["point"]["initial.temperature"], 15.0);
    let engine_geometric = find_run(&report, "geometric", "event-driven");
    assert!(engine_geometric["conflict_fraction"].as_f64().is_some());
    assert_eq!(report["configurations"].as_array().unwrap().len(), 8);
    for c in report["configurations"].as_array().unwrap() {
        for key in [
            "configuration",
            "rule",
            "method",
            "point",
            "replicas",
            "cooling_rate",
            "zeta0",
            "theory",
            "theory_rate",
            "z",
            "z_rate",
            "cpu_seconds_per_replica",
        ] {
            assert!(c.get(key).is_some(), "configuration lacks {key}: {c}");
        }
        for key in ["mean", "se", "n"] {
            assert!(c["cooling_rate"].get(key).is_some());
            assert!(c["zeta0"].get(key).is_some());
        }
        // the ratio is against the first rule, absent for it
        assert_eq!(c.get("ratio").is_some(), c["rule"] == "geometric", "{c}");
        // γ theory = ζ theory × Enskog's frequency at T0
        let t = c["theory"].as_f64().unwrap() * c["enskog_frequency"].as_f64().unwrap();
        assert!((c["theory_rate"].as_f64().unwrap() / t - 1.0).abs() < 1e-12);
    }
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    assert!(csv.starts_with(
        "configuration,replica,seed,rule,method,initial.temperature,cooling_rate,zeta0,"
    ));
    assert_eq!(csv.lines().count(), 1 + 16);
    let curves = std::fs::read_to_string(dir.join("curves.csv")).unwrap();
    assert!(curves.starts_with("configuration,rule,method,point,time,"));
    assert_eq!(curves.lines().count(), 1 + 8 * 101);
    // the plots: against the one numeric grid key, labelled (their ticks
    // are tested in edgas::report)
    let svg = std::fs::read_to_string(dir.join("study.svg")).unwrap();
    for text in [
        "cooling rate γ0 (1/s)",
        "cooling per collision ζ0",
        "initial.temperature: T0 (J)",
        "geometric · dsmc",
    ] {
        assert!(svg.contains(text), "study.svg lacks {text}");
    }
    let svg = std::fs::read_to_string(dir.join("curves.svg")).unwrap();
    for text in ["time t (s)", "T/T0", "T / T(first rule)"] {
        assert!(svg.contains(text), "curves.svg lacks {text}");
    }
    // every run's folder holds a scenario `edgas run` accepts alone
    let folder = Path::new(run["folder"].as_str().unwrap());
    let s = scenario::load(&folder.join("scenario.toml"), &[]).unwrap();
    assert_eq!(s.seed, run["seed"].as_u64().unwrap());
}

/// The shipped validity map (scenarios/validity-map.toml, docs/validity-map.md)
/// parses and plans: `--slurm --dry-run` validates every configuration
/// (fit windows included) and writes the manifest of its runs without
/// running any. DEM's command is only looked up, not run, so any
/// executable stands in for LAMMPS here.
#[test]
fn the_shipped_validity_map_parses_and_plans() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("validity-map-plan");
    let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "study",
            "scenarios/validity-map.toml",
            "--slurm",
            "--dry-run",
            "--quiet",
            "--set",
            "dem.command=\"true\"",
            "--set",
        ])
        .arg(format!("output.dir=\"{}\"", dir.display()))
        .current_dir(root)
        .output()
        .unwrap();
    support::ok(&out);
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("slurm/manifest.json")).unwrap())
            .unwrap();
    let mut runs: BTreeMap<String, usize> = BTreeMap::new();
    for task in manifest["tasks"].as_array().unwrap() {
        for run in task["runs"].as_array().unwrap() {
            *runs
                .entry(run["configuration"].as_str().unwrap().to_string())
                .or_default() += 1;
        }
    }
    // 4 packing fractions × (DEM, engine and DSMC under 2 rules), 24 replicas.
    assert_eq!(runs.len(), 20, "{runs:?}");
    assert!(runs.values().all(|&n| n == 24), "{runs:?}");
    for p in 0..4 {
        for folder in [
            "r0-material-dem",
            "r0-constant-event-driven",
            "r0-constant-dsmc",
            "r1-geometric-event-driven",
            "r1-geometric-dsmc",
        ] {
            assert!(
                runs.contains_key(&format!("p{p}-{folder}")),
                "p{p}-{folder}"
            );
        }
    }
    let text = std::fs::read_to_string(root.join("scenarios/validity-map.toml")).unwrap();
    assert!(text.starts_with('#'), "opens with a comment");
}
