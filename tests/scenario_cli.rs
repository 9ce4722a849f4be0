//! `edgas run` end to end: bad input (exit status 2, one message, nothing
//! written), outputs, `--set`, `--json`, determinism, state round trip and
//! the event-storm exit status.

mod support;

use std::path::{Path, PathBuf};

use support::scenario::Scenario;
use support::{edgas, stderr};

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    support::scratch("scenario_cli", name)
}

/// A small valid scenario (1000 particles, 5 collisions per particle).
fn small_scenario(dir: &Path, extra: &str) -> PathBuf {
    Scenario::new(1000, 0.1).seed(4).output(extra).write(dir)
}

/// Bad scenario files live in tests/bad_scenarios/NAME.toml with the
/// expected message (after `edgas: `) in NAME.expected. Each must exit with
/// status 2 before any work and write nothing.
fn bad_scenario(name: &str) {
    let file = format!("tests/bad_scenarios/{name}.toml");
    let expected_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/bad_scenarios/{name}.expected"));
    let expected = std::fs::read_to_string(expected_path).unwrap();
    let output = edgas(&["run", &file]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.starts_with(&format!("edgas: {}", expected.trim_end())),
        "message:  {message}\nexpected: edgas: {expected}"
    );
    assert_eq!(message.lines().count(), 1, "one line: {message}");
    assert!(output.stdout.is_empty());
    let out = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/bad-scenario-out")
        .join(name);
    assert!(!out.exists(), "{} was written", out.display());
}

macro_rules! bad_scenarios {
    ($($name:ident),* $(,)?) => {
        $(#[test] fn $name() { bad_scenario(stringify!($name)); })*
    };
}

bad_scenarios!(
    bad_version,
    dsmc_final_state,
    dsmc_tc,
    both_run_lengths,
    box_too_small,
    central_rule,
    study_section_in_run,
    frames_without_mcap,
    geometric_rule,
    material_friction,
    material_out_of_range,
    material_section,
    max_error_with_file,
    normal_only_engine,
    mcap_output,
    mcap_zero_frames,
    missing_radius,
    missing_state_file,
    negative_tc,
    one_particle_collisions,
    overlapping_state,
    packing_above_close_packing,
    packing_unreachable,
    restitution_above_one,
    restitution_negative,
    restitution_central_no_material,
    restitution_word,
    state_outside_box,
    syntax_error,
    table_mismatch,
    table_missing,
    unknown_key,
    wrong_type,
    zero_particles,
    zero_samples,
);

#[test]
fn missing_scenario_file_is_bad_input() {
    let output = edgas(&["run", "tests/bad_scenarios/does_not_exist.toml"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).starts_with(
        "edgas: tests/bad_scenarios/does_not_exist.toml: cannot read the scenario file:"
    ));
}

#[test]
fn set_out_of_range_names_the_argument() {
    let dir = scratch("set_out_of_range");
    let file = small_scenario(&dir, "");
    let output = edgas(&["run", file.to_str().unwrap(), "--set", "rule.restitution=2"]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        stderr(&output).trim_end(),
        "edgas: --set rule.restitution=2: rule.restitution: 2 is out of range: allowed [0, 1] or \"central\""
    );
    assert!(!dir.join("out").exists());
}

#[test]
fn set_unknown_key_names_the_argument() {
    let dir = scratch("set_unknown_key");
    let file = small_scenario(&dir, "");
    let output = edgas(&["run", file.to_str().unwrap(), "--set", "rule.elasticity=1"]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        stderr(&output).trim_end(),
        "edgas: --set rule.elasticity=1: rule.elasticity: unknown key; allowed: kind, restitution, tc, table, max_error"
    );
}

#[test]
fn set_value_must_be_toml() {
    let dir = scratch("set_not_toml");
    let file = small_scenario(&dir, "");
    let output = edgas(&["run", file.to_str().unwrap(), "--set", "output.dir=out/x"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).starts_with("edgas: --set output.dir=out/x: `out/x` is not a TOML value")
    );
}

#[test]
fn zero_particles_through_set() {
    let dir = scratch("set_zero_particles");
    let file = small_scenario(&dir, "");
    let output = edgas(&["run", file.to_str().unwrap(), "--set", "scene.particles=0"]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        stderr(&output).trim_end(),
        "edgas: --set scene.particles=0: scene.particles: 0 is out of range: allowed integers in [1, 100000000]"
    );
}

#[test]
fn unwritable_output_dir_is_bad_input() {
    let dir = scratch("unwritable_output");
    let file = small_scenario(&dir, "");
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, "a file, not a folder").unwrap();
    let set = format!("output.dir=\"{}\"", blocker.join("sub").display());
    let output = edgas(&["run", file.to_str().unwrap(), "--set", &set]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).starts_with(&format!(
        "edgas: output dir {}: cannot be written",
        blocker.join("sub").display()
    )));
}

#[test]
fn json_prints_the_summary_and_nothing_else() {
    let dir = scratch("json");
    let file = small_scenario(&dir, "");
    let output = edgas(&["run", file.to_str().unwrap(), "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let summary: serde_json::Value =
        serde_json::from_slice(&output.stdout).expect("stdout is JSON only");
    for key in [
        "collisions",
        "events",
        "simulated_time",
        "wall_seconds",
        "collisions_per_second",
        "temperature_initial",
        "temperature_final",
        "kinetic_energy_initial",
        "kinetic_energy_final",
        "energy_dissipated",
        "momentum_error",
        "min_separation",
        "pressure",
        "a2",
        "tc_collisions",
        "eccentricity_histogram",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    // C = 5 with N = 1000 is 2500 collisions (C = 2 × collisions / N).
    assert_eq!(summary["collisions"], 2500);
    let histogram: u64 = summary["eccentricity_histogram"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(histogram, 2500);
    // Energy balance (exact bookkeeping): E0 − E_end = Σ dissipated.
    let e0 = summary["kinetic_energy_initial"].as_f64().unwrap();
    let e1 = summary["kinetic_energy_final"].as_f64().unwrap();
    let lost = summary["energy_dissipated"].as_f64().unwrap();
    assert!(((e0 - e1) / lost - 1.0).abs() < 1e-9);
    // The file on disk is the same summary.
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(on_disk, summary);
    // CSV: header, t = 0 and 10 more samples.
    let csv = std::fs::read_to_string(dir.join("out/timeseries.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "time,temperature,kinetic_energy,collisions,collisions_per_particle"
    );
    assert_eq!(lines.len(), 12);
    assert!(lines[1].starts_with("0,60"));
    assert!(lines[11].ends_with(",2500,5"));
}

fn without_wall_clock(mut summary: serde_json::Value) -> serde_json::Value {
    for key in ["wall_seconds", "collisions_per_second"] {
        summary.as_object_mut().unwrap().remove(key);
    }
    summary
}

#[test]
fn same_seed_gives_identical_outputs() {
    let mut results = Vec::new();
    for run in ["a", "b"] {
        let dir = scratch(&format!("determinism_{run}"));
        let file = small_scenario(&dir, "");
        let output = edgas(&["run", file.to_str().unwrap(), "--quiet"]);
        assert!(output.status.success(), "{}", stderr(&output));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
                .unwrap();
        let csv = std::fs::read_to_string(dir.join("out/timeseries.csv")).unwrap();
        results.push((without_wall_clock(summary), csv));
    }
    assert_eq!(results[0], results[1]);
}

#[test]
fn final_state_round_trip_is_exact() {
    let dir = scratch("round_trip");
    let file = small_scenario(&dir, "");
    let output = edgas(&[
        "run",
        file.to_str().unwrap(),
        "--quiet",
        "--set",
        "output.final_state=\"final.csv\"",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let first = std::fs::read_to_string(dir.join("out/final.csv")).unwrap();
    assert_eq!(first.lines().count(), 1001);

    // Read it back as the initial state and run zero collisions: the state
    // written again must be byte-identical (every f64 digit kept).
    let box_edge = (1000.0 * std::f64::consts::PI * 0.2f64.powi(3) / 6.0 / 0.1).cbrt();
    let again = dir.join("again");
    std::fs::create_dir_all(&again).unwrap();
    std::fs::copy(dir.join("out/final.csv"), again.join("start.csv")).unwrap();
    let text = format!(
        "version = 1\n[scene]\nkind = \"event-driven\"\nbox = {box_edge:?}\n[species]\nradius = 0.1\ndensity = 1140.0\n\
         [initial]\nstate = \"start.csv\"\n[rule]\nkind = \"constant\"\nrestitution = 0.9\n[run]\ncollisions_per_particle = 0.0\n\
         [output]\ndir = \"{}\"\nfinal_state = \"final.csv\"\n",
        again.join("out").display()
    );
    std::fs::write(again.join("scenario.toml"), text).unwrap();
    let output = edgas(&[
        "run",
        again.join("scenario.toml").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let second = std::fs::read_to_string(again.join("out/final.csv")).unwrap();
    assert_eq!(first, second);
}

#[test]
fn event_storm_exits_with_status_3_and_writes_outputs() {
    let dir = scratch("storm");
    let file = small_scenario(&dir, "");
    let output = edgas(&[
        "run",
        file.to_str().unwrap(),
        "--quiet",
        "--set",
        "scene.particles=4000",
        "--set",
        "scene.packing_fraction=0.3",
        "--set",
        "rule.restitution=0.3",
        // Collapse comes at a random moment of each realisation (C = 31 to
        // 86 in five seeds); 1000 leaves no doubt that it comes.
        "--set",
        "run.collisions_per_particle=1000.0",
    ]);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    assert!(stderr(&output).starts_with("edgas: event storm (inelastic collapse): particle"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["stop_reason"], "event_storm");
}

#[test]
fn shipped_scenarios_are_valid() {
    for name in ["hcs-cooling", "hcs-elastic"] {
        let dir = scratch(&format!("shipped_{name}"));
        let set_dir = format!("output.dir=\"{}\"", dir.display());
        let output = edgas(&[
            "run",
            &format!("scenarios/{name}.toml"),
            "--quiet",
            "--set",
            &set_dir,
            "--set",
            "run.collisions_per_particle=0.5",
        ]);
        assert!(output.status.success(), "{name}: {}", stderr(&output));
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml")),
        )
        .unwrap();
        assert!(text.starts_with('#'), "{name} opens with a comment");
    }
}

#[test]
fn random_placement_above_its_limit_is_bad_input() {
    // φ = 0.3 > 0.25, the limit of random sequential addition (initial.rs).
    let dir = scratch("random_placement_limit");
    let file = small_scenario(&dir, "");
    let output = edgas(&[
        "run",
        file.to_str().unwrap(),
        "--set",
        "initial.placement=\"random\"",
        "--set",
        "scene.packing_fraction=0.3",
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).starts_with(
            "edgas: --set initial.placement=\"random\": initial.placement: \"random\" at packing fraction 0.3: allowed up to 0.25"
        ),
        "{}",
        stderr(&output)
    );
    assert_eq!(stderr(&output).lines().count(), 1);
    assert!(!dir.join("out").exists());
}

#[test]
fn unknown_placement_is_bad_input() {
    let dir = scratch("unknown_placement");
    let file = small_scenario(&dir, "");
    let output = edgas(&[
        "run",
        file.to_str().unwrap(),
        "--set",
        "initial.placement=\"grid\"",
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        stderr(&output).trim_end(),
        "edgas: --set initial.placement=\"grid\": initial.placement: unknown placement \"grid\"; allowed: \"lattice\", \"random\""
    );
    assert!(!dir.join("out").exists());
}

#[test]
fn random_placement_runs_without_overlap_and_deterministically() {
    // Reference: the engine's own invariant (min_separation ≥ σ(1 − 1e-9)
    // in the summary is checked against the definition: no overlap) and
    // determinism (same seed → identical outputs).
    let dir = scratch("random_placement_run");
    let file = small_scenario(&dir, "");
    let run = || {
        let output = edgas(&[
            "run",
            file.to_str().unwrap(),
            "--json",
            "--quiet",
            "--set",
            "initial.placement=\"random\"",
            "--set",
            "scene.packing_fraction=0.25",
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
        serde_json::from_slice::<serde_json::Value>(&output.stdout).unwrap()
    };
    let (a, b) = (run(), run());
    assert!(a["min_separation"].as_f64().unwrap() >= 1.0 - 1e-9, "{a}");
    assert_eq!(a["collisions"], b["collisions"]);
    assert_eq!(a["temperature_final"], b["temperature_final"]);
}
