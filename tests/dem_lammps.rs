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

/// A fresh folder; unique per call (tests run in parallel).
fn scratch(name: &str) -> PathBuf {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("dem_lammps")
        .join(format!("{name}-{k}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The seed's Fig. 4 dashpot: k = 1.5e5 N/m, γ = 1000 kg/s, R = 0.1 m,
/// ρ = 1140 kg/m³.
fn dashpot() -> (Pair, NormalLaw) {
    (
        Pair::equal(0.1, 1140.0).unwrap(),
        NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap(),
    )
}

/// A soft viscoelastic rubber (Eq. 24–25): Y = 10 MPa, ν = 0.5 (the
/// seed's soft silicon rubber), A = 1e-4 s, R = 0.1 m, ρ = 2000 kg/m³.
fn rubber() -> (Pair, NormalLaw) {
    (
        Pair::equal(0.1, 2000.0).unwrap(),
        NormalLaw::viscoelastic(1e7, 0.5, 1e-4).unwrap(),
    )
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
