//! Checks that run LAMMPS. Without `lmp` on PATH each
//! test prints "skipped: LAMMPS (lmp) not found" to stderr and returns,
//! unless EDGAS_REQUIRE_LAMMPS=1 (set by .ci/run), under which a missing
//! LAMMPS fails the test.
//!
//! Binary collisions: the reference is the contact solver (seed Eq. 6 to
//! the F_n = 0 end of Eq. 8, accurate to 1e-10); LAMMPS's velocity Verlet
//! evaluates the damping force with the half-step velocity, so its ε_n^HS
//! is off by O(dt): at τ/2000 by up to 1e-4 for the dashpot (measured,
//! docs/dem.md), and halving dt halves the error.

mod support;

use std::path::{Path, PathBuf};

use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};
use edgas::dem::DemSettings;
use edgas::dem::collision::{CollisionSetup, binary_collision};

/// Whether LAMMPS can run here; prints the skip note when not.
fn lammps() -> bool {
    if edgas::dem::find_executable("lmp").is_some() {
        return true;
    }
    if std::env::var("EDGAS_REQUIRE_LAMMPS").as_deref() == Ok("1") {
        panic!("EDGAS_REQUIRE_LAMMPS=1 but LAMMPS (lmp) is not on PATH");
    }
    eprintln!("skipped: LAMMPS (lmp) not found");
    false
}

/// Whether `mpirun` can run here (with LAMMPS); prints the skip note when
/// not. Under EDGAS_REQUIRE_LAMMPS=1 a missing `mpirun` fails the test:
/// Debian's `lammps` depends on `mpi-default-bin` (`openmpi-bin`), and
/// .ci/run installs that too.
fn mpirun() -> bool {
    if !lammps() {
        return false;
    }
    if edgas::dem::find_executable("mpirun").is_some() {
        return true;
    }
    if std::env::var("EDGAS_REQUIRE_LAMMPS").as_deref() == Ok("1") {
        panic!("EDGAS_REQUIRE_LAMMPS=1 but mpirun is not on PATH (apt-get install openmpi-bin)");
    }
    eprintln!("skipped: mpirun not found");
    false
}

/// Held by the tests that keep both cores busy (the gas study with
/// `--jobs 2`, the two MPI ranks), so that they do not run at the same
/// time: two MPI ranks that busy-wait on a core another job holds slow
/// down many times.
static BOTH_CORES: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn both_cores() -> std::sync::MutexGuard<'static, ()> {
    BOTH_CORES.lock().unwrap_or_else(|e| e.into_inner())
}

/// The DEM command of two MPI ranks (OpenMPI refuses root without the flag).
const TWO_RANKS: &str = "mpirun -np 2 --allow-run-as-root lmp";

/// A fresh folder; unique per call (tests run in parallel).
fn scratch(name: &str) -> PathBuf {
    support::unique_scratch("dem_lammps", name)
}

/// The seed's Fig. 4 dashpot: k = 1.5e5 N/m, γ = 1000 kg/s, R = 0.1 m,
/// ρ = 1140 kg/m³.
fn dashpot() -> (Pair, NormalLaw) {
    (support::fig4_pair(), support::fig4_law(1000.0))
}

/// A soft viscoelastic rubber (Eq. 24–25): Y = 10 MPa, ν = 0.5 (the
/// seed's soft silicon rubber), A = 1e-4 s, R = 0.1 m, ρ = 2000 kg/m³.
fn rubber() -> (Pair, NormalLaw) {
    (support::rubber_pair(), support::rubber_law(1e-4))
}

/// (LAMMPS ε_n^HS, solver ε_n^HS) at impact speed 7 m/s and eccentricity
/// `e`, with timestep τ_c/`steps` (τ_c the central contact time at 7 m/s).
fn compare(name: &str, model: (Pair, NormalLaw), e: f64, steps: f64) -> (f64, f64) {
    let (pair, law) = model;
    let options = SolverOptions::default();
    let speed = 7.0;
    let central = solve(&pair, &law, None, speed, 0.0, &options).unwrap();
    let reference = solve(&pair, &law, None, speed, e, &options).unwrap();
    let setup = CollisionSetup {
        speed,
        eccentricity: e,
        timestep: central.contact_time / steps,
        duration: 3.0 * reference.release_time,
    };
    let dir = scratch(&format!("{name}-e{e}-n{steps}"));
    let dem = binary_collision(&DemSettings::default(), &pair, &law, &setup, &dir).unwrap();
    assert!(dem.spin.abs() < 1e-12, "smooth spheres: spin {}", dem.spin);
    // g′·t0/v: the normal turns during contact (Eq. 3), so this is not e;
    // same O(dt) error as ε_n^HS.
    assert!(
        (dem.out_tangential - reference.out_tangential).abs() < 2e-4 * steps.recip() * 2000.0,
        "g'·t0/v: {} vs {}",
        dem.out_tangential,
        reference.out_tangential
    );
    eprintln!(
        "{name} e = {e} dt = tau/{steps}: LAMMPS {:.8} solver {:.8} diff {:.3e}",
        dem.eps_n_hs,
        reference.eps_n_hs,
        dem.eps_n_hs - reference.eps_n_hs
    );
    (dem.eps_n_hs, reference.eps_n_hs)
}

#[test]
fn dashpot_collisions_match_the_contact_solver_at_tau_over_2000() {
    if !lammps() {
        return;
    }
    for e in [0.0, 0.5, 0.9] {
        let (dem, solver) = compare("dashpot", dashpot(), e, 2000.0);
        assert!((dem - solver).abs() < 2e-4, "e = {e}: {dem} vs {solver}");
    }
    // limit_damping: the F_n = 0 end (0.1705), not the ξ = 0 end (0.1176).
    let (_, solver) = compare("dashpot", dashpot(), 0.0, 2000.0);
    assert!((solver - 0.1705).abs() < 1e-3);
}

#[test]
fn viscoelastic_collisions_match_the_contact_solver_at_tau_over_2000() {
    if !lammps() {
        return;
    }
    for e in [0.0, 0.5] {
        let (dem, solver) = compare("rubber", rubber(), e, 2000.0);
        assert!((dem - solver).abs() < 2e-4, "e = {e}: {dem} vs {solver}");
    }
}

#[test]
fn halving_the_timestep_halves_the_error() {
    if !lammps() {
        return;
    }
    // The dashpot: its damping error dominates (measured ratios 2.00).
    // Not the rubber: its damping (A = 1e-4 s, ε = 0.95) is weak, its
    // error 400 times smaller (1.3e-7 at τ/2000) and not yet in the
    // first-order regime (measured ratio 4.9 at e = 0).
    for (name, model, e) in [
        ("dashpot", dashpot(), 0.0),
        ("dashpot", dashpot(), 0.5),
        ("dashpot", dashpot(), 0.9),
    ] {
        let (coarse, solver) = compare(name, model, e, 1000.0);
        let (fine, _) = compare(name, model, e, 2000.0);
        let ratio = (coarse - solver) / (fine - solver);
        assert!(
            (1.8..2.2).contains(&ratio),
            "{name} e = {e}: error ratio {ratio}"
        );
    }
}

/// The cooling rates γ0 (study.json `runs[].cooling_rate`, 1/s) of the runs
/// that `keep` selects, in replica order (so that two methods pair up).
fn rates_by_replica(
    study: &serde_json::Value,
    keep: impl Fn(&serde_json::Value) -> bool,
) -> Vec<f64> {
    let mut runs: Vec<(u64, f64)> = study["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| keep(r))
        .map(|r| {
            (
                r["replica"].as_u64().unwrap(),
                r["cooling_rate"].as_f64().unwrap(),
            )
        })
        .collect();
    runs.sort_by_key(|r| r.0);
    runs.into_iter().map(|r| r.1).collect()
}

/// Mean and standard error of `xs`.
fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Issue 20, item 4: a small gas study of the seed's dashpot at φ = 0.01
/// (N = 4000, 24 replicas, to C = 1.1; about a minute on 2 cores). DEM's
/// γ0 = −d ln T/dt at t = 0 agrees with the engine's geometric rule
/// within 3 combined s.e., and the classic (constant central ε) rule lies
/// more than 5 s.e. away. Replica r of every configuration starts from the
/// same state, so the comparison is made on the paired differences
/// d_r = γ_DEM,r − γ_rule,r, whose s.e. keeps the correlation.
#[test]
fn dem_gas_cools_like_the_geometric_rule_and_not_the_classic_one() {
    if !lammps() {
        return;
    }
    let _cores = both_cores();
    let dir = scratch("gas-study");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args([
            "study",
            "tests/dem/gas-study.toml",
            "--quiet",
            "--jobs",
            "2",
            "--set",
        ])
        .arg(format!("output.dir=\"{}\"", dir.display()))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    support::ok(&out);
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    let rates = |rule: &str, method: &str| {
        rates_by_replica(&study, |r| r["rule"] == rule && r["method"] == method)
    };
    let dem = rates("material", "dem");
    let geometric = rates("geometric", "event-driven");
    let classic = rates("constant", "event-driven");
    assert_eq!((dem.len(), geometric.len(), classic.len()), (24, 24, 24));
    let (mean, se) = mean_se(&dem);
    eprintln!(
        "DEM γ0 = {mean:.4} ± {se:.4} 1/s ({:.2}%)",
        100.0 * se / mean
    );
    assert!(se / mean <= 0.015, "s.e. {se} of {mean}");
    let paired = |other: &[f64]| {
        let d: Vec<f64> = dem.iter().zip(other).map(|(a, b)| a - b).collect();
        mean_se(&d)
    };
    let (d_geo, se_geo) = paired(&geometric);
    let (d_classic, se_classic) = paired(&classic);
    eprintln!(
        "DEM − geometric = {d_geo:.4} ± {se_geo:.4}; DEM − classic = {d_classic:.4} ± {se_classic:.4}"
    );
    assert!(d_geo.abs() < 3.0 * se_geo, "geometric: {d_geo} ± {se_geo}");
    assert!(
        d_classic.abs() > 5.0 * se_classic,
        "classic: {d_classic} ± {se_classic}"
    );
}

/// `edgas run scenarios/dem-dashpot.toml` (the Fig. 4 dashpot, φ = 0.01,
/// T0 = 60 J) with `sets`, in `dir`: (summary.json, timeseries rows of
/// time, T, collisions).
fn dem_run(dir: &Path, sets: &[&str]) -> (serde_json::Value, Vec<(f64, f64, u64)>) {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_edgas"));
    command
        .args(["run", "scenarios/dem-dashpot.toml", "--quiet", "--set"])
        .arg(format!("output.dir=\"{}\"", dir.display()))
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    for set in sets {
        command.args(["--set", set]);
    }
    let out = command.output().unwrap();
    support::ok(&out);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, temperature, collisions) =
        (column("time"), column("temperature"), column("collisions"));
    let rows = lines
        .map(|l| {
            let w: Vec<&str> = l.split(',').collect();
            (
                w[t].parse().unwrap(),
                w[temperature].parse().unwrap(),
                w[collisions].parse().unwrap(),
            )
        })
        .collect();
    (summary, rows)
}

/// A DEM run to C stops at the end of the first chunk (one sample
/// interval, `sample_every` steps) whose counted onsets reach C·N/2, not
/// at the planned upper bound: the sample before it is short of the
/// target, and the overshoot is at most one chunk's onsets. A chunk holds
/// at most (N/2)·ν_E(T0)·M·dt onsets on average (T falls, and DEM collides
/// less than Enskog's ν_E); the bound adds 4 Poisson s.d. LAMMPS's own
/// output (ke.dat) ends at the same step.
#[test]
fn a_dem_run_to_c_stops_within_one_chunk_of_the_target() {
    if !lammps() {
        return;
    }
    let dir = scratch("stop-at-c");
    let (n, c) = (1000u64, 1.1);
    let (summary, rows) = dem_run(
        &dir,
        &[
            "scene.particles=1000",
            "run.collisions_per_particle=1.1",
            "run.samples=41",
        ],
    );
    let target = c * n as f64 / 2.0;
    let steps = summary["steps"].as_u64().unwrap();
    let limit = summary["steps_limit"].as_u64().unwrap();
    let dt = summary["timestep"].as_f64().unwrap();
    let last = rows.last().unwrap();
    let before = rows[rows.len() - 2];
    let chunk = (rows[1].0 - rows[0].0) / dt;
    assert!(
        (chunk - chunk.round()).abs() < 1e-6 && chunk >= 1.0,
        "chunk {chunk}"
    );
    let chunk = chunk.round();
    assert!(
        (last.0 / dt - steps as f64).abs() < 1e-6,
        "last sample at {} s, {steps} steps",
        last.0
    );
    assert!(steps < limit, "ran to the bound: {steps} of {limit} steps");
    assert!(
        (before.2 as f64) < target && last.2 as f64 >= target,
        "{before:?} {last:?} target {target}"
    );
    // Enskog's ν at T0: 4√π g2 n σ² √(T/m), Carnahan–Starling g2.
    let (phi, sigma, t0) = (0.01f64, 0.2f64, 60.0f64);
    let m = 1140.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
    let number_density = phi / (std::f64::consts::PI * sigma.powi(3) / 6.0);
    let g2 = (1.0 - phi / 2.0) / (1.0 - phi).powi(3);
    let nu =
        4.0 * std::f64::consts::PI.sqrt() * g2 * number_density * sigma * sigma * (t0 / m).sqrt();
    let per_chunk = n as f64 / 2.0 * nu * chunk * dt;
    let bound = per_chunk + 4.0 * per_chunk.sqrt();
    eprintln!(
        "stopped at {} onsets (target {target}), {steps} of {limit} steps; chunk {chunk} steps, ≤ {per_chunk:.1} onsets expected",
        last.2
    );
    assert!(
        last.2 as f64 - target <= bound,
        "overshoot {} > {bound}",
        last.2 as f64 - target
    );
    let ke = std::fs::read_to_string(dir.join("lammps/ke.dat")).unwrap();
    let ke_last: u64 = ke
        .lines()
        .rfind(|l| !l.starts_with('#'))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(ke_last, steps, "LAMMPS's last sample");
}

/// `[dem] command = "mpirun -np 2 --allow-run-as-root lmp"` gives what one
/// rank gives. Two ranks split the box: each computes the forces of its
/// own atoms, with the other rank's as ghost copies (positions and, by
/// `comm_modify vel yes`, velocities), and a pair's force may be summed
/// in another order. So the results agree to rounding, not bit for bit:
/// the binary collision's ε_n^HS within 1e-9 (one pair; a ghost without
/// its velocity would change ε_n^HS by 1e-2), and the small gas's counted
/// collisions at every sample equal and its T within 1e-9 relative (over
/// C = 0.5, chaos amplifies the rounding of 1e-16 to about 1e-15).
#[test]
fn two_mpi_ranks_agree_with_one() {
    if !mpirun() {
        return;
    }
    let _cores = both_cores();
    let (pair, law) = dashpot();
    let options = SolverOptions::default();
    let speed = 7.0;
    let central = solve(&pair, &law, None, speed, 0.0, &options).unwrap();
    let reference = solve(&pair, &law, None, speed, 0.5, &options).unwrap();
    let setup = CollisionSetup {
        speed,
        eccentricity: 0.5,
        timestep: central.contact_time / 2000.0,
        duration: 3.0 * reference.release_time,
    };
    let two = DemSettings {
        command: TWO_RANKS.split_whitespace().map(String::from).collect(),
        ..DemSettings::default()
    };
    let one_rank = binary_collision(
        &DemSettings::default(),
        &pair,
        &law,
        &setup,
        &scratch("mpi-pair-1"),
    )
    .unwrap();
    let two_ranks = binary_collision(&two, &pair, &law, &setup, &scratch("mpi-pair-2")).unwrap();
    eprintln!(
        "binary collision e = 0.5: 1 rank {:.17} 2 ranks {:.17}",
        one_rank.eps_n_hs, two_ranks.eps_n_hs
    );
    assert!((one_rank.eps_n_hs - two_ranks.eps_n_hs).abs() <= 1e-9);
    assert!((one_rank.out_tangential - two_ranks.out_tangential).abs() <= 1e-9);
    assert_eq!(one_rank.steps, two_ranks.steps);

    let sets = [
        "scene.particles=500",
        "run.collisions_per_particle=0.5",
        "run.samples=41",
    ];
    let (s1, rows1) = dem_run(&scratch("mpi-gas-1"), &sets);
    let command = format!("dem.command=\"{TWO_RANKS}\"");
    let mut sets2 = sets.to_vec();
    sets2.push(&command);
    let (s2, rows2) = dem_run(&scratch("mpi-gas-2"), &sets2);
    assert_eq!(s1["steps"], s2["steps"]);
    assert_eq!(rows1.len(), rows2.len());
    let mut worst = 0.0f64;
    for (a, b) in rows1.iter().zip(&rows2) {
        assert_eq!((a.0, a.2), (b.0, b.2), "time and collisions at a sample");
        worst = worst.max((a.1 / b.1 - 1.0).abs());
    }
    eprintln!(
        "gas N = 500 to C = 0.5: {} onsets on both, T within {worst:.1e}; CPU s 1 rank {}, 2 ranks {}",
        rows1.last().unwrap().2,
        s1["cpu_seconds"],
        s2["cpu_seconds"]
    );
    assert!(worst <= 1e-9, "T differs by {worst}");
}

/// A study with DEM reports each other configuration's γ0 over DEM's at
/// the same point (`dem_ratio` in study.json, paired by replica: the
/// ratio of the means), a `γ0 / DEM` column in the table, and a panel of
/// it in study.svg. A tiny gas (N = 300, 3 replicas, C = 0.6): the numbers
/// are not the point.
#[test]
fn a_study_with_dem_reports_each_method_against_dem() {
    if !lammps() {
        return;
    }
    let dir = scratch("dem-ratio");
    let file = dir.join("study.toml");
    std::fs::write(
        &file,
        format!(
            r#"version = 1
[scene]
kind = "event-driven"
particles = 300
packing_fraction = 0.01
seed = 3
[species]
radius = 0.1
density = 1140.0
[material]
model = "linear-dashpot"
stiffness = 1.5e5
damping = 1000.0
[initial]
temperature = 60.0
[rule]
kind = "geometric"
[run]
collisions_per_particle = 0.6
[output]
dir = "{}"
[study]
rules = [{{ kind = "geometric" }}]
methods = ["event-driven", "dem"]
replicas = 3
grid = {{ "scene.packing_fraction" = [0.01, 0.02] }}
"#,
            dir.join("out").display()
        ),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["study", file.to_str().unwrap(), "--jobs", "2"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    support::ok(&out);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("| γ0 / first rule | γ0 / DEM | ν/ν_E |"),
        "{table}"
    );
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/study.json")).unwrap())
            .unwrap();
    let configurations = study["configurations"].as_array().unwrap();
    let rates = |method: &str, point: u64| -> Vec<f64> {
        let index = configurations
            .iter()
            .find(|c| c["method"] == method && c["point_index"] == point)
            .unwrap()["configuration"]
            .clone();
        rates_by_replica(&study, |r| r["configuration"] == index)
    };
    let mut checked = 0;
    for c in configurations {
        let point = c["point_index"].as_u64().unwrap();
        if c["method"] == "dem" {
            assert!(c.get("dem_ratio").is_none(), "DEM against itself: {c}");
            continue;
        }
        let (engine, dem) = (rates("event-driven", point), rates("dem", point));
        assert_eq!((engine.len(), dem.len()), (3, 3));
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        let expected = mean(&engine) / mean(&dem);
        let got = c["dem_ratio"]["value"].as_f64().unwrap();
        assert!(
            (got - expected).abs() <= 1e-12 * expected.abs(),
            "{got} vs {expected}"
        );
        assert!(c["dem_ratio"]["se"].as_f64().unwrap() > 0.0);
        checked += 1;
    }
    assert_eq!(checked, 2);
    let svg = std::fs::read_to_string(dir.join("out/study.svg")).unwrap();
    assert!(svg.contains("γ0 / DEM"), "study.svg has the panel");
}

/// The children of process `pid` (from /proc/*/stat's parent field).
fn children(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(child) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid …: comm may hold spaces, so split after ')'.
        let after = &stat[stat.rfind(')').unwrap_or(0) + 1..];
        if after.split_whitespace().nth(1) == Some(&pid.to_string()) {
            out.push(child);
        }
    }
    out
}

/// edgas killed with SIGKILL in the middle of a DEM run takes LAMMPS with
/// it (the child's parent-death signal), instead of leaving it running or
/// waiting for ever on the control FIFO.
#[test]
fn lammps_ends_when_edgas_is_killed() {
    if !lammps() {
        return;
    }
    let dir = scratch("killed");
    let mut edgas = std::process::Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["run", "scenarios/dem-dashpot.toml", "--quiet", "--set"])
        .arg(format!("output.dir=\"{}\"", dir.display()))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let lmp = loop {
        if let Some(&child) = children(edgas.id()).first() {
            break child;
        }
        assert!(start.elapsed().as_secs() < 60, "LAMMPS never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    std::thread::sleep(std::time::Duration::from_millis(300));
    edgas.kill().unwrap();
    edgas.wait().unwrap();
    let gone = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/stat")).map_or(true, |s| {
            s[s.rfind(')').unwrap() + 1..].trim_start().starts_with('Z')
        })
    };
    let start = std::time::Instant::now();
    while !gone(lmp) {
        assert!(
            start.elapsed().as_secs() < 10,
            "LAMMPS ({lmp}) still runs 10 s after edgas was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}
