//! The geometric rule in the event engine (issue 6, item 3): an isolated
//! pair against the contact solver, energy conservation for elastic laws,
//! conflicts with third particles.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};
use edgas::engine::{Engine, GeometricRule, RunPlan, StopAt, StormCriterion, SystemGeometry};
use edgas::rule::resolved::Fallback;
use edgas::rule::{BuildOptions, build};
use glam::DVec3;

/// An isolated pair in a box of 40σ: sphere 1 at rest at the centre,
/// sphere 2 coming along +x with impact parameter b = e·l, touching at
/// t_c = gap/v. A tiny table (1–2 m/s) makes every collision at v = 5 m/s a
/// direct solver call, so the engine must reproduce the solver's release
/// (φ*, τ*, g*) exactly: reference = the solver, kinematics by hand:
/// centre of mass c(t) = c(0) + V t; after release at t_c + τ*, the relative
/// vector is l n* + g* (t − t_c − τ*).
fn isolated_pair(law: NormalLaw, e: f64) {
    let (radius, density) = (0.1, 1140.0);
    let pair = Pair::equal(radius, density).unwrap();
    let l = 2.0 * radius;
    let mut options = BuildOptions::new(1.0, 2.0);
    options.resolution = Some((6, 6));
    let table = Arc::new(build(&pair, &law, &options, None).unwrap());
    let fallback = Fallback {
        pair,
        law,
        options: SolverOptions::default(),
        use_low_speed_limit: true,
    };
    let v = 5.0;
    let box_edge = 40.0 * l;
    let centre = DVec3::splat(0.5 * box_edge);
    let b = e * l;
    let gap = 0.3 * l;
    let r2 = centre + DVec3::new(-(l * l - b * b).sqrt() - gap, b, 0.0);
    let positions = [centre, r2];
    let velocities = [DVec3::ZERO, DVec3::new(v, 0.0, 0.0)];
    let mass = pair.mass1;
    let geometry = SystemGeometry {
        box_edge,
        diameter: l,
        mass,
    };
    let storm = StormCriterion {
        window: 1.0,
        collisions: 1_000_000,
    };
    let rule = GeometricRule::new(table, fallback);
    let mut engine = Engine::new(&positions, &velocities, geometry, rule, storm).unwrap();
    let exact = solve(&pair, &law, None, v, e, &SolverOptions::default()).unwrap();
    let t_contact = gap / v;
    let t_end = t_contact + exact.release_time + 0.05;
    let plan = RunPlan {
        stop: StopAt::Time(t_end),
        samples: 2,
    };
    let report = engine.run(&plan, &mut [], None, &mut |_| {}).unwrap();
    assert_eq!(report.counters.contacts, 1);
    assert_eq!(
        report.counters.conflicts, 0,
        "an isolated pair has no conflicts"
    );
    assert_eq!(report.counters.table_misses, 1);
    // Collision frame: n0 from sphere 1 to sphere 2 at contact, t0 along g_t.
    let n0 = DVec3::new(-(l * l - b * b).sqrt(), b, 0.0) / l;
    let g = DVec3::new(v, 0.0, 0.0);
    let gt = g - n0 * g.dot(n0);
    let t0 = if gt.length() > 0.0 {
        gt.normalize()
    } else {
        n0.any_orthonormal_vector()
    };
    let (s, c) = exact.release_rotation.sin_cos();
    let n_star = n0 * c + t0 * s;
    let g_star = (n0 * exact.out_normal + t0 * exact.out_tangential) * v;
    let com = 0.5 * (positions[0] + positions[1]) + 0.5 * g * t_end;
    let rel = l * n_star + g_star * (t_end - t_contact - exact.release_time);
    let expected = [com - 0.5 * rel, com + 0.5 * rel];
    let expected_v = [0.5 * g - 0.5 * g_star, 0.5 * g + 0.5 * g_star];
    let got = engine.positions();
    let got_v = engine.velocities();
    for k in 0..2 {
        let dr = (got[k] - expected[k]).length() / l;
        let dv = (got_v[k] - expected_v[k]).length() / v;
        assert!(
            dr < 1e-9 && dv < 1e-9,
            "e = {e}: particle {k}: dr/l = {dr:e}, dv/v = {dv:e}"
        );
    }
}

#[test]
fn isolated_pair_follows_the_solver_elastic_dashpot() {
    // The seed's Fig. 4 stiffness, elastic (γ = 0).
    for e in [0.0, 0.5, 0.95] {
        isolated_pair(NormalLaw::linear_dashpot(1.5e5, 0.0).unwrap(), e);
    }
}

#[test]
fn isolated_pair_follows_the_solver_dissipative_laws() {
    for e in [0.0, 0.5, 0.95] {
        isolated_pair(NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap(), e);
        // Soft silicon rubber (Table I: Y = 10 MPa, ν = 0.5), A = 1e-4 s.
        isolated_pair(NormalLaw::viscoelastic(1e7, 0.5, 1e-4).unwrap(), e);
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("engine_geometric")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run `edgas run --json` on a dashpot scenario with the geometric rule.
fn run(
    name: &str,
    particles: usize,
    phi: f64,
    damping: f64,
    cpp: f64,
) -> (serde_json::Value, String) {
    let dir = scratch(name);
    let text = format!(
        r#"version = 1
[scene]
kind = "event-driven"
particles = {particles}
packing_fraction = {phi}
seed = 7
[material]
model = "linear-dashpot"
stiffness = 1.5e5
damping = {damping:?}
[species]
radius = 0.1
density = 1140.0
[initial]
temperature = 60.0
[rule]
kind = "geometric"
max_error = 1e-6
[run]
collisions_per_particle = {cpp:?}
samples = 51
[output]
dir = "{}"
"#,
        dir.join("out").display()
    );
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("engine_geometric_cache");
    let output = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["run", file.to_str().unwrap(), "--json"])
        .env("EDGAS_CACHE", &cache)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("out/timeseries.csv")).unwrap();
    (serde_json::from_slice(&output.stdout).unwrap(), csv)
}

#[test]
fn elastic_geometric_gas_conserves_energy_over_a_million_collisions() {
    // Elastic dashpot: ε_n^HS ≠ 1, yet |g*| = |g| by construction
    // (DESIGN.md §3), so the kinetic energy is conserved to rounding:
    // 10⁶ collisions × ~1e-16 per update, summed, stays far below 1e-10.
    let (s, _) = run("elastic", 2000, 0.01, 0.0, 1000.0);
    assert_eq!(s["collisions"], 1_000_000);
    let (e0, e1) = (
        s["kinetic_energy_initial"].as_f64().unwrap(),
        s["kinetic_energy_final"].as_f64().unwrap(),
    );
    assert!(((e1 - e0) / e0).abs() < 1e-10, "{e0} → {e1}");
    assert!(s["energy_dissipated"].as_f64().unwrap().abs() < 1e-10 * e0);
    assert!(s["min_separation"].as_f64().unwrap() >= 1.0 - 1e-9);
}

#[test]
fn dense_soft_gas_has_conflicts_without_overlap_or_energy_creation() {
    let (s, csv) = run("dense", 1000, 0.3, 1000.0, 10.0);
    let conflicts = s["conflicts"].as_u64().unwrap();
    assert!(conflicts > 0, "conflicts occur at φ = 0.3");
    assert_eq!(
        s["conflict_fraction"].as_f64().unwrap(),
        conflicts as f64 / s["contacts"].as_u64().unwrap() as f64
    );
    assert!(s["min_separation"].as_f64().unwrap() >= 1.0 - 1e-9);
    // Energy never created: dissipation ≥ 0 and the sampled kinetic energy
    // never rises (pairs in contact count with their incoming velocities);
    // 1e-12 relative allows for rounding of the sums.
    let e0 = s["kinetic_energy_initial"].as_f64().unwrap();
    assert!(s["energy_dissipated"].as_f64().unwrap() >= 0.0);
    let energies: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|line| line.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    for w in energies.windows(2) {
        assert!(
            w[1] <= w[0] + 1e-12 * e0,
            "energy rose: {} → {}",
            w[0],
            w[1]
        );
    }
    let balance =
        s["kinetic_energy_final"].as_f64().unwrap() + s["energy_dissipated"].as_f64().unwrap();
    assert!(((balance - e0) / e0).abs() < 1e-10);
}

/// The contact grid (cells of edge ≥ σ for free particles, a coarse grid for
/// pairs in contact) against the plain grid of cells of edge ≥ 2.25σ that
/// every particle scans: both are exact event-driven algorithms for the
/// same dynamics, so they must execute the same contacts (pairs) at the
/// same times and count the same conflicts. Reference = the plain grid.
/// Over C = 4 the trajectories differ only by rounding (event times from
/// centres computed through different members, ~1e-16 relative), amplified
/// by a factor ~2 per collision along a chain of ~4 collisions per
/// particle: 1e-9 relative on the times is far above that and far below
/// any wrong event (a missed or extra contact changes the pair sequence).
/// Exact ties are the exception: a new pair with two others already inside
/// its composite sphere has two conflicts at time 0, and the policy
/// resolves the first found, which depends on the scan order. At φ = 0.1
/// that happens within C = 2 (the two grids then release different pairs);
/// at φ = 0.05 with this seed it does not within C = 4.
#[test]
fn contact_grid_executes_the_same_contacts_as_large_cells() {
    use rand::SeedableRng;
    // Unit spheres (R = 0.5, m = 1), dissipative dashpot with τ ≈ 1e-2:
    // at φ = 0.05 and T = 1 about half the contacts have a conflict (a
    // third sphere within 1.5σ of the pair's centre), so the conflict paths
    // are exercised.
    let pair = Pair::equal(0.5, 6.0 / std::f64::consts::PI).unwrap();
    let law = NormalLaw::linear_dashpot(5e4, 20.0).unwrap();
    // A tiny table: every collision goes to the solver (exact, no
    // interpolation), as in `isolated_pair`.
    let mut options = BuildOptions::new(1.0, 2.0);
    options.resolution = Some((6, 6));
    let table = Arc::new(build(&pair, &law, &options, None).unwrap());
    let fallback = Fallback {
        pair,
        law,
        options: SolverOptions::default(),
        use_low_speed_limit: true,
    };
    let (n, phi) = (1000usize, 0.05);
    let box_edge = (n as f64 * std::f64::consts::PI / 6.0 / phi).cbrt();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let (positions, velocities) =
        edgas::scenario::initial::generate(n, 1.0, box_edge, 1.0, 1.0, &mut rng);
    let geometry = SystemGeometry {
        box_edge,
        diameter: 1.0,
        mass: 1.0,
    };
    let storm = StormCriterion {
        window: 1.0,
        collisions: u32::MAX,
    };
    // Melt the lattice first (its symmetric start has exactly tied events,
    // whose order is arbitrary).
    let mut melt = Engine::new(
        &positions,
        &velocities,
        geometry,
        edgas::engine::ConstantRestitution::new(1.0, 0.0, n),
        storm,
    )
    .unwrap();
    let melt_plan = RunPlan {
        stop: StopAt::Collisions(5 * n as u64 / 2),
        samples: 2,
    };
    melt.run(&melt_plan, &mut [], None, &mut |_| {}).unwrap();
    let (positions, velocities) = (melt.positions(), melt.velocities());
    let plan = RunPlan {
        stop: StopAt::Collisions(2 * n as u64),
        samples: 2,
    };
    let mut logs = Vec::new();
    let mut conflicts = Vec::new();
    let fine = Engine::new(
        &positions,
        &velocities,
        geometry,
        GeometricRule::new(Arc::clone(&table), fallback.clone()),
        storm,
    )
    .unwrap();
    // L = 21.9σ: 20 cells of edge ≥ σ (the cap of 8 per particle),
    // rounded down to 18 for the contact grid; 9 cells of edge ≥ 2.25σ.
    assert_eq!(fine.cells_per_axis(), 18);
    let large_cells = (box_edge / 2.25).floor() as usize;
    let coarse = Engine::with_cells(
        &positions,
        &velocities,
        geometry,
        GeometricRule::new(Arc::clone(&table), fallback.clone()),
        storm,
        large_cells,
    )
    .unwrap();
    for mut engine in [fine, coarse] {
        engine.record_collisions();
        let report = engine.run(&plan, &mut [], None, &mut |_| {}).unwrap();
        let mut log: Vec<(u32, u32, f64)> = engine
            .collision_log()
            .unwrap()
            .iter()
            .map(|&(t, i, j)| (i.min(j), i.max(j), t))
            .collect();
        log.sort_by(|a, b| a.partial_cmp(b).unwrap());
        logs.push(log);
        conflicts.push(report.counters.conflicts);
    }
    assert!(conflicts[1] > 0, "the scene has conflicts");
    let first_difference = logs[0]
        .iter()
        .zip(&logs[1])
        .find(|(a, b)| (a.0, a.1) != (b.0, b.1) || (a.2 - b.2).abs() > 1e-9 * b.2.max(1.0));
    assert_eq!(first_difference, None);
    assert_eq!(conflicts[0], conflicts[1]);
    assert_eq!(logs[0].len(), logs[1].len());
    for (a, b) in logs[0].iter().zip(&logs[1]) {
        assert_eq!((a.0, a.1), (b.0, b.1));
        assert!((a.2 - b.2).abs() <= 1e-9 * b.2.max(1.0), "{a:?} vs {b:?}");
    }
}
