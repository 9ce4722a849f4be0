//! Checks that run LAMMPS (issue 20, item 4). Without `lmp` on PATH each
//! test prints "skipped: LAMMPS (lmp) not found" to stderr and returns,
//! unless EDGAS_REQUIRE_LAMMPS=1 (set by .ci/run), under which a missing
//! LAMMPS fails the test.
//!
//! Binary collisions: the reference is the contact solver (seed Eq. 6 to
//! the F_n = 0 end of Eq. 8, accurate to 1e-10); LAMMPS's velocity Verlet
//! evaluates the damping force with the half-step velocity, so its ε_n^HS
//! is off by O(dt): at τ/2000 by up to 1e-4 for the dashpot (issue 20's
//! measurement), and halving dt halves the error.

mod support;

use std::path::PathBuf;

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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    let rates = |rule: &str, method: &str| -> Vec<f64> {
        let mut runs: Vec<(u64, f64)> = study["runs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["rule"] == rule && r["method"] == method)
            .map(|r| {
                (
                    r["replica"].as_u64().unwrap(),
                    r["cooling_rate"].as_f64().unwrap(),
                )
            })
            .collect();
        runs.sort_by_key(|r| r.0);
        runs.into_iter().map(|r| r.1).collect()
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
