//! The geometric rule in the event engine (docs/geometric-rule.md): an isolated
//! pair against the contact solver, energy conservation for elastic laws,
//! conflicts with third particles.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};
use edgas::engine::{Engine, GeometricRule, RunPlan, StopAt, SystemGeometry};
use edgas::rule::RuleTable;
use edgas::rule::resolved::Fallback;
use glam::DVec3;
use support::engine::{NO_STORM, UnitGas, coarse_table, fallback};
use support::scenario::{Scenario, fig4_material};
use support::{fig4_law, fig4_pair};

/// A tiny table (6 × 6 nodes, 1–2 m/s) of `law` for `pair` and its solver
/// fallback: every collision faster than 2 m/s is a direct solver call
/// (exact, no interpolation).
fn tiny_table(pair: Pair, law: NormalLaw) -> (Arc<RuleTable>, Fallback) {
    let table = Arc::new(coarse_table(&pair, &law, (1.0, 2.0)));
    (table, fallback(pair, law))
}

/// An isolated pair in a box of 40σ: sphere 1 at rest at the centre,
/// sphere 2 coming along +x with impact parameter b = e·l, touching at
/// t_c = gap/v. A tiny table (1–2 m/s) makes every collision at v = 5 m/s a
/// direct solver call, so the engine must reproduce the solver's release
/// (φ*, τ*, g*) exactly: reference = the solver, kinematics by hand:
/// centre of mass c(t) = c(0) + V t; after release at t_c + τ*, the relative
/// vector is l n* + g* (t − t_c − τ*).
fn isolated_pair(law: NormalLaw, e: f64) {
    let pair = fig4_pair();
    let l = 2.0 * pair.radius1;
    let (table, fallback) = tiny_table(pair, law);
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
    let rule = GeometricRule::new(table, fallback);
    let mut engine = Engine::new(&positions, &velocities, geometry, rule, NO_STORM).unwrap();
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
        isolated_pair(fig4_law(0.0), e);
    }
}

#[test]
fn isolated_pair_follows_the_solver_dissipative_laws() {
    for e in [0.0, 0.5, 0.95] {
        isolated_pair(fig4_law(1000.0), e);
        // Soft silicon rubber (Table I: Y = 10 MPa, ν = 0.5), A = 1e-4 s.
        isolated_pair(support::rubber_law(1e-4), e);
    }
}

fn scratch(name: &str) -> PathBuf {
    support::scratch("engine_geometric", name)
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
    let file = Scenario::new(particles, phi)
        .material(&fig4_material(damping))
        .rule("kind = \"geometric\"\nmax_error = 1e-6")
        .run(&format!("collisions_per_particle = {cpp:?}\nsamples = 51"))
        .write(&dir);
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("engine_geometric_cache");
    let output = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["run", file.to_str().unwrap(), "--json"])
        .env("EDGAS_CACHE", &cache)
        .output()
        .unwrap();
    support::ok(&output);
    let csv = std::fs::read_to_string(dir.join("out/timeseries.csv")).unwrap();
    (serde_json::from_slice(&output.stdout).unwrap(), csv)
}

#[test]
fn elastic_geometric_gas_conserves_energy_over_a_million_collisions() {
    // Elastic dashpot: ε_n^HS ≠ 1, yet |g*| = |g| by construction
    // (docs/geometric-rule.md), so the kinetic energy is conserved to rounding:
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
/// pairs in contact) against the plain grid of cells of edge ≥ 2.5σ
/// (`DELAYED_CELL_EDGE`, the reach of the member spheres) that
/// every particle scans: both are exact event-driven algorithms for the
/// same dynamics, so they must execute the same contacts (pairs) at the
/// same times and count the same conflicts. Reference = the plain grid.
/// Over C = 4 the trajectories differ only by rounding (event times from
/// centres computed through different members, ~1e-16 relative), amplified
/// by a factor ~2 per collision along a chain of ~4 collisions per
/// particle: 1e-9 relative on the times is far above that and far below
/// any wrong event (a missed or extra contact changes the pair sequence).
/// Exact ties are the exception: a new pair with two others already inside
/// its members' bounding spheres has two conflicts at time 0, and the policy
/// resolves the first found, which depends on the scan order. At φ = 0.1
/// that happens within C = 2 (the two grids then release different pairs);
/// at φ = 0.05 with this seed it does not within C = 4.
#[test]
fn contact_grid_executes_the_same_contacts_as_large_cells() {
    grid_against_large_cells(DVec3::ZERO, 2);
}

/// The first member's box scan walks boxes of more than 128 cells
/// (`BOX_GATHER`) in batches: a common drift V of the whole gas stretches
/// every pair's box by |V_k| τ* along each axis k (the members move with
/// the centre of mass, docs/geometric-rule.md). A box spans at least 2σ along each
/// axis (one member's bounding sphere, radius ≥ σ/2, dilated by σ/2).
/// Here V = 600 σ/s along each axis, the centre of mass moves at ≥ 590 σ/s
/// along each (thermal speeds ≈ 1 σ/s) and τ* ≥ the dashpot's contact time
/// π/ω (checked below), so each axis spans > 6 fine cells of edge 1.217σ,
/// i.e. ≥ 7 cells, and every box holds ≥ 343 cells. The physics is
/// Galilean: the same contacts as with large cells (no contact grid).
#[test]
fn contact_grid_with_boxes_of_many_cells_executes_the_same_contacts_as_large_cells() {
    // the gas of `grid_against_large_cells`: m = 1, k = 5e4 N/m, γ = 20 kg/s;
    // contact time of the linear dashpot π / √(k/μ − (γ/2μ)²), μ = m/2
    let (mu, k, gamma): (f64, f64, f64) = (0.5, 5e4, 20.0);
    let contact_time = std::f64::consts::PI / (k / mu - (gamma / (2.0 * mu)).powi(2)).sqrt();
    let width = 21.9 / 18.0;
    assert!(
        (2.0 + 590.0 * contact_time) / width > 6.0,
        "τ = {contact_time}"
    );
    grid_against_large_cells(DVec3::splat(600.0), 1);
}

/// The engine with the contact grid (fine cells) against large cells of
/// edge ≥ 2.5σ: unit spheres, dissipative dashpot, N = 1000, φ = 0.05
/// (melted lattice, then every velocity plus `drift`), the same contacts
/// at the same times (1e-9) over `per_particle` collisions per particle.
fn grid_against_large_cells(drift: DVec3, per_particle: u64) {
    // Unit spheres (R = 0.5, m = 1), dissipative dashpot with τ ≈ 1e-2:
    // at φ = 0.05 and T = 1 contacts have conflicts (asserted below), so
    // the conflict paths are exercised.
    let pair = Pair::equal(0.5, 6.0 / std::f64::consts::PI).unwrap();
    let law = NormalLaw::linear_dashpot(5e4, 20.0).unwrap();
    // A tiny table: every collision goes to the solver (exact, no
    // interpolation), as in `isolated_pair`.
    let (table, fallback) = tiny_table(pair, law);
    let (n, phi) = (1000usize, 0.05);
    let storm = NO_STORM;
    // Melt the lattice first (its symmetric start has exactly tied events,
    // whose order is arbitrary).
    let (geometry, positions, velocities) = UnitGas::new(n, phi)
        .seed(3)
        .storm(storm)
        .melted(5)
        .melted_state();
    let box_edge = geometry.box_edge;
    let velocities: Vec<DVec3> = velocities.iter().map(|&v| v + drift).collect();
    let plan = RunPlan {
        stop: StopAt::Collisions(per_particle * n as u64),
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
    // rounded down to 18 for the contact grid; 8 cells of edge ≥ 2.5σ.
    assert_eq!(fine.cells_per_axis(), 18);
    let large_cells = (box_edge / edgas::engine::event_loop::DELAYED_CELL_EDGE).floor() as usize;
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

/// Records, at every sample, the smallest pair distance over σ and the
/// kinetic energy (pairs in contact count with their incoming velocities).
#[derive(Default)]
struct Watch {
    min_separation: Vec<f64>,
    energy: Vec<f64>,
}

impl edgas::engine::Observer for Watch {
    fn observe(&mut self, s: &edgas::engine::Snapshot) -> edgas::Result<()> {
        self.min_separation.push(s.min_separation);
        self.energy
            .push(0.5 * s.mass * s.velocities.iter().map(|v| v.length_squared()).sum::<f64>());
        Ok(())
    }
}

/// An engine under the geometric rule of `table` for a few spheres of
/// diameter `l` and mass `mass` in a box of edge `box_edge`: the default
/// cells (`None`; a contact grid in boxes that need one) or `Some(n)` cells
/// per axis; no event-storm stop.
fn few_body_engine(
    (positions, velocities): (&[DVec3], &[DVec3]),
    (box_edge, l, mass): (f64, f64, f64),
    (table, fallback): (Arc<RuleTable>, Fallback),
    cells: Option<usize>,
) -> Engine<GeometricRule> {
    let geometry = SystemGeometry {
        box_edge,
        diameter: l,
        mass,
    };
    let rule = GeometricRule::new(table, fallback);
    match cells {
        None => Engine::new(positions, velocities, geometry, rule, NO_STORM).unwrap(),
        Some(n) => Engine::with_cells(positions, velocities, geometry, rule, NO_STORM, n).unwrap(),
    }
}

/// A pair A (index 0), B (index 1) meeting at `t_c` = 0.3 l / v at the box
/// centre c with impact parameter e·l (n0 from A to B in the x–y plane, g
/// along +x, centre of mass at rest), and a third sphere C (index 2) on the
/// z axis through c: at height `h` at `t_c` with velocity −`w` ẑ. Runs until
/// the pair would have separated by 2l after an isolated release, with 2001
/// samples, with the engine's own cells or (`cells` = Some(n)) n cells per
/// axis (39: edge 1.03σ, the contact grid). Returns (φ*, τ*, report, watch,
/// initial and final positions and velocities of C).
#[allow(clippy::type_complexity)]
fn three_bodies(
    law: NormalLaw,
    e: f64,
    h: f64,
    w: f64,
    cells: Option<usize>,
) -> (
    f64,
    f64,
    edgas::engine::RunReport,
    Watch,
    [DVec3; 2],
    [DVec3; 2],
) {
    let pair = fig4_pair();
    let l = 2.0 * pair.radius1;
    let (table, fallback) = tiny_table(pair, law);
    let v = 5.0;
    let exact = solve(&pair, &law, None, v, e, &SolverOptions::default()).unwrap();
    let box_edge = 40.0 * l;
    let c = DVec3::splat(0.5 * box_edge);
    let n0 = DVec3::new(-(1.0 - e * e).sqrt(), e, 0.0);
    let g = DVec3::new(v, 0.0, 0.0);
    let t_c = 0.3 * l / v;
    let positions = [
        c - 0.5 * l * n0 + 0.5 * g * t_c,
        c + 0.5 * l * n0 - 0.5 * g * t_c,
        c + DVec3::new(0.0, 0.0, h + w * t_c),
    ];
    let velocities = [-0.5 * g, 0.5 * g, DVec3::new(0.0, 0.0, -w)];
    let mut engine = few_body_engine(
        (&positions, &velocities),
        (box_edge, l, pair.mass1),
        (table, fallback),
        cells,
    );
    let t_end = t_c + exact.release_time + 2.0 * l / v;
    let plan = RunPlan {
        stop: StopAt::Time(t_end),
        samples: 2001,
    };
    let mut watch = Watch::default();
    let report = engine
        .run(&plan, &mut [&mut watch], None, &mut |_| {})
        .unwrap();
    let (p, u) = (engine.positions(), engine.velocities());
    (
        exact.release_rotation,
        exact.release_time,
        report,
        watch,
        [positions[2], velocities[2]],
        [p[2], u[2]],
    )
}

#[test]
fn third_sphere_near_the_pair_but_off_its_release_arcs_is_no_conflict() {
    // C at rest on the normal of the collision plane through the pair's
    // centre c, at 1.45σ: inside the composite sphere's reach (a free
    // sphere touches the composite of radius σ at 1.5σ from c: under the
    // composite-sphere policy of docs/geometric-rule.md an immediate
    // conflict; here only the fast filter), but it can overlap no release
    // position: members are released at c ± (σ/2) n(f) with n(f) in the
    // collision plane, at distance √(1.45² + 0.5²) σ = 1.53σ > σ from C.
    // The bounding sphere of a member (chord midpoint of its arc, at
    // (σ/2) cos(φ*/2) from c in the plane; radius σ/2 + (σ/2) sin(φ*/2))
    // is touched by C only at centre distance σ + (σ/2) sin(φ*/2) — checked
    // below from the solver's φ* — so the pair is never touched: no
    // conflict, one contact, C untouched. Elastic Fig. 4 dashpot, e = 0.5.
    let law = fig4_law(0.0);
    let l = 0.2;
    let h = 1.45 * l;
    for cells in [None, Some(39)] {
        let (phi, _, report, watch, c0, c1) = three_bodies(law, 0.5, h, 0.0, cells);
        assert!(phi.abs() <= std::f64::consts::FRAC_PI_2, "φ* = {phi}");
        let x = 0.5 * phi.abs();
        let gap = (h * h + (0.5 * l * x.cos()).powi(2)).sqrt() - (l + 0.5 * l * x.sin());
        assert!(gap > 0.01 * l, "C must stay outside both bounding spheres");
        assert!(h < 1.5 * l, "C is inside the old composite reach");
        assert_eq!(report.counters.contacts, 1);
        assert_eq!(report.counters.conflicts, 0, "no conflict: C is never hit");
        assert_eq!(c1, c0, "C (at rest) is untouched");
        assert!(watch.min_separation.iter().all(|&s| s >= 1.0 - 1e-9));
    }
}

#[test]
fn third_sphere_inside_a_bounding_sphere_but_off_the_release_arcs_is_no_conflict() {
    // C at rest on the normal of the collision plane through the pair's
    // centre c, at 0.9σ: inside both members' bounding spheres when the
    // contact starts (checked below from the solver's φ*: centre distance
    // √(0.9² + (cos(φ*/2)/2)²) σ < σ + (σ/2) sin(|φ*|/2)), which the
    // bounding-sphere policy counted as a conflict at once. But every
    // release position c ± (σ/2) n(f), n(f) in the collision plane, is at
    // √(0.9² + 0.5²) σ = 1.03σ from C, so the member on its arc never
    // touches C (conflict.rs, exact test): no conflict, C untouched. The
    // members approach c along x with impact parameter σ/2 (e = 0.5) and
    // are ≥ σ/2 from c in the plane before and after the contact, so C is
    // never touched then either. Elastic Fig. 4 dashpot.
    let law = fig4_law(0.0);
    let l = 0.2;
    let h = 0.9 * l;
    for cells in [None, Some(39)] {
        let (phi, _, report, watch, c0, c1) = three_bodies(law, 0.5, h, 0.0, cells);
        assert!(phi.abs() <= std::f64::consts::FRAC_PI_2, "φ* = {phi}");
        let x = 0.5 * phi.abs();
        let inside = (h * h + (0.5 * l * x.cos()).powi(2)).sqrt() - (l + 0.5 * l * x.sin());
        assert!(
            inside < -0.01 * l,
            "C must start inside the bounding spheres"
        );
        assert!(
            (h * h + 0.25 * l * l).sqrt() > 1.02 * l,
            "C is off the arcs"
        );
        assert_eq!(report.counters.contacts, 1);
        assert_eq!(report.counters.conflicts, 0, "no conflict: C is never hit");
        assert_eq!(c1, c0, "C (at rest) is untouched");
        assert!(watch.min_separation.iter().all(|&s| s >= 1.0 - 1e-9));
    }
}

/// C comes down the z axis onto the pair in contact (`w` = σ/τ*): it
/// reaches 1.5σ from c at t_c + 0.2 τ* and a member's bounding sphere
/// ≈ 0.4σ later, i.e. inside the contact (reference: the geometry of
/// `three_bodies`). Then the pair is released at once and C goes on.
fn third_sphere_hits(law: NormalLaw, cells: Option<usize>) -> (edgas::engine::RunReport, Watch) {
    let l = 0.2;
    let pair = fig4_pair();
    let exact = solve(&pair, &law, None, 5.0, 0.5, &SolverOptions::default()).unwrap();
    let w = l / exact.release_time;
    let h = 1.5 * l + 0.2 * exact.release_time * w;
    let (phi, _, report, watch, _, _) = three_bodies(law, 0.5, h, w, cells);
    assert!(phi.abs() <= std::f64::consts::FRAC_PI_2, "φ* = {phi}");
    assert!(report.counters.conflicts >= 1, "C hits the pair in contact");
    // No overlap is ever created (1e-9: rounding of positions).
    let worst = watch
        .min_separation
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    assert!(worst >= 1.0 - 1e-9, "min separation {worst}");
    (report, watch)
}

#[test]
fn third_sphere_hitting_a_pair_in_contact_is_a_conflict_without_overlap_elastic() {
    // Elastic law: |g*| = |g| and the conflict release keeps |g*|
    // (docs/geometric-rule.md), so the sampled kinetic energy is exactly conserved (1e-12
    // relative: rounding of three velocities) and nothing is dissipated.
    for cells in [None, Some(39)] {
        let law = fig4_law(0.0);
        let (report, watch) = third_sphere_hits(law, cells);
        let e0 = watch.energy[0];
        for &e in &watch.energy {
            assert!(((e - e0) / e0).abs() < 1e-12, "energy {e0} → {e}");
        }
        assert!(report.counters.energy_dissipated.abs() < 1e-12 * e0);
    }
}

#[test]
fn third_sphere_hitting_a_pair_in_contact_is_a_conflict_without_overlap_dissipative() {
    // Dissipative Fig. 4 dashpot (γ = 1000 kg/s): the sampled kinetic energy
    // never rises (energy booked once, at release) and the balance
    // E(t) + dissipated = E(0) holds to rounding (1e-12 relative).
    for cells in [None, Some(39)] {
        let law = fig4_law(1000.0);
        let (report, watch) = third_sphere_hits(law, cells);
        let e0 = watch.energy[0];
        for w in watch.energy.windows(2) {
            assert!(
                w[1] <= w[0] + 1e-12 * e0,
                "energy rose: {} → {}",
                w[0],
                w[1]
            );
        }
        let last = *watch.energy.last().unwrap();
        assert!(report.counters.energy_dissipated > 0.0);
        assert!(((last + report.counters.energy_dissipated - e0) / e0).abs() < 1e-12);
    }
}

/// The isolated pair of [`isolated_pair`] (sphere 0 at rest at the box
/// centre, sphere 1 coming along +x at `v` with impact parameter e·l,
/// touching at t_c = 0.3 l / v) in closed form from the contact solver:
/// (t_c, solver outcome, n0, t0, g, initial positions and velocities).
#[allow(clippy::type_complexity)]
fn pair_frame(
    pair: &Pair,
    law: &NormalLaw,
    e: f64,
    v: f64,
    box_edge: f64,
) -> (
    f64,
    edgas::contact::Outcome,
    DVec3,
    DVec3,
    DVec3,
    [DVec3; 2],
    [DVec3; 2],
) {
    let l = 2.0 * pair.radius1;
    let centre = DVec3::splat(0.5 * box_edge);
    let b = e * l;
    let gap = 0.3 * l;
    let positions = [
        centre,
        centre + DVec3::new(-(l * l - b * b).sqrt() - gap, b, 0.0),
    ];
    let velocities = [DVec3::ZERO, DVec3::new(v, 0.0, 0.0)];
    let exact = solve(pair, law, None, v, e, &SolverOptions::default()).unwrap();
    let n0 = DVec3::new(-(l * l - b * b).sqrt(), b, 0.0) / l;
    let g = DVec3::new(v, 0.0, 0.0);
    let gt = g - n0 * g.dot(n0);
    let t0 = if gt.length() > 0.0 {
        gt.normalize()
    } else {
        n0.any_orthonormal_vector()
    };
    (gap / v, exact, n0, t0, g, positions, velocities)
}

#[test]
fn third_sphere_aimed_at_a_member_just_after_its_release_hits_it_on_time() {
    // Reference, closed form from the contact solver (φ*, τ*, g*) and
    // straight lines: after the release at t_r = t_c + τ*, member 0 moves
    // on p0(t) = C(t) − (l n* + g* (t − t_r))/2 with velocity V − g*/2 (C,
    // V: centre of mass). A third sphere aimed at it along −n* (outward
    // from the pair) with relative speed w touches it, centre distance l,
    // exactly at t_hit = t_r + 1.5 l / w: at the release it is 2.5 l from
    // the member's release point, outside every member's bounding sphere
    // reach (≤ 1.71 l, event_loop::DELAYED_CELL_EDGE) during the contact
    // even with the members' drift off their outgoing lines during τ*
    // (≤ |g| τ*/2 + l/2 |n* − n0|, checked below). So the engine must
    // execute that second contact, at t_hit (1e-9 relative: rounding of
    // the lines), with no conflict; with the contact grid (box of 40 σ:
    // 39 cells per axis) and without (13 cells, edge 3.1 σ ≥ 2.5 σ).
    let pair = fig4_pair();
    let l = 2.0 * pair.radius1;
    let law = fig4_law(1000.0);
    let (table, fallback) = tiny_table(pair, law);
    let (v, w, e) = (5.0, 10.0, 0.5);
    let box_edge = 40.0 * l;
    let (t_c, exact, n0, t0, g, pos, vel) = pair_frame(&pair, &law, e, v, box_edge);
    let (s, c) = exact.release_rotation.sin_cos();
    let n_star = n0 * c + t0 * s;
    let g_star = (n0 * exact.out_normal + t0 * exact.out_tangential) * v;
    let t_r = t_c + exact.release_time;
    let t_hit = t_r + 1.5 * l / w;
    let com = |t: f64| 0.5 * (pos[0] + pos[1]) + 0.5 * g * t;
    let member = |t: f64| com(t) - 0.5 * (l * n_star + g_star * (t - t_r));
    let u_member = 0.5 * g - 0.5 * g_star;
    let u_third = u_member - w * (-n_star);
    let third_at_hit = member(t_hit) + l * (-n_star);
    let third0 = third_at_hit - u_third * t_hit;
    // the drift bound quoted above, from the solver's outcome
    let drift = 0.5 * v * exact.release_time + 0.5 * l * (n_star - n0).length();
    assert!(2.5 * l - drift > 1.71 * l, "drift {drift}");
    let positions = [pos[0], pos[1], third0];
    let velocities = [vel[0], vel[1], u_third];
    for cells in [None, Some(13)] {
        let mut engine = few_body_engine(
            (&positions, &velocities),
            (box_edge, l, pair.mass1),
            (table.clone(), fallback.clone()),
            cells,
        );
        engine.record_collisions();
        let plan = RunPlan {
            stop: StopAt::Time(t_hit + 0.5 * l / w),
            samples: 2,
        };
        let report = engine.run(&plan, &mut [], None, &mut |_| {}).unwrap();
        assert_eq!(report.counters.conflicts, 0, "cells {cells:?}");
        let log = engine.collision_log().unwrap();
        assert_eq!(log.len(), 2, "cells {cells:?}: {log:?}");
        let (t, a, b) = log[1];
        let mut hit = [a, b];
        hit.sort();
        assert_eq!(
            hit,
            [0, 2],
            "cells {cells:?}: the third sphere meets member 0"
        );
        assert!(
            ((t - t_hit) / t_hit).abs() < 1e-9,
            "cells {cells:?}: second contact at {t}, expected {t_hit}"
        );
    }
}

/// Times, positions and velocities at each sample.
#[derive(Default)]
struct Record {
    times: Vec<f64>,
    positions: Vec<Vec<DVec3>>,
    velocities: Vec<Vec<DVec3>>,
}

impl edgas::engine::Observer for Record {
    fn observe(&mut self, s: &edgas::engine::Snapshot) -> edgas::Result<()> {
        self.times.push(s.time);
        self.positions.push(s.positions.to_vec());
        self.velocities.push(s.velocities.to_vec());
        Ok(())
    }
}

#[test]
fn sample_inside_a_contact_shows_the_members_on_their_arcs_with_incoming_energy() {
    // docs/geometric-rule.md: energy is booked at the release, so a sample during the
    // contact sees the members' incoming velocities (kinetic energy = the
    // initial m v²/2), and positions on their release arcs: member 0 at
    // C(t) − (l/2) n(f φ*), member 1 at C(t) + (l/2) n(f φ*), f the elapsed
    // fraction of τ*, n(θ) = n0 cos θ + t0 sin θ. After the release the
    // energy is m v²/2 − m (v² − |g*|²)/4 (Eq. 1's loss for equal masses).
    // Reference: the contact solver's φ*, τ*, g* and straight lines. The
    // samples at t = 0, t_c + τ*/2 (f = 1/2) and 2 t_c + τ* (after the
    // release) of a time-planned run with 3 samples. Dissipative Fig. 4
    // dashpot, e = 0.5, with and without the contact grid.
    let pair = fig4_pair();
    let l = 2.0 * pair.radius1;
    let law = fig4_law(1000.0);
    let (table, fallback) = tiny_table(pair, law);
    let (v, e) = (5.0, 0.5);
    let box_edge = 40.0 * l;
    let (t_c, exact, n0, t0, g, pos, vel) = pair_frame(&pair, &law, e, v, box_edge);
    let t_mid = t_c + 0.5 * exact.release_time;
    let t_end = 2.0 * t_mid;
    let m = pair.mass1;
    let e0 = 0.5 * m * v * v;
    let g_star = (n0 * exact.out_normal + t0 * exact.out_tangential) * v;
    let e_after = e0 - 0.25 * m * (v * v - g_star.length_squared());
    let (s, c) = (0.5 * exact.release_rotation).sin_cos();
    let n_half = n0 * c + t0 * s;
    let com = 0.5 * (pos[0] + pos[1]) + 0.5 * g * t_mid;
    let expected_mid = [com - 0.5 * l * n_half, com + 0.5 * l * n_half];
    for cells in [None, Some(13)] {
        let mut engine = few_body_engine(
            (&pos, &vel),
            (box_edge, l, m),
            (table.clone(), fallback.clone()),
            cells,
        );
        let plan = RunPlan {
            stop: StopAt::Time(t_end),
            samples: 3,
        };
        let mut record = Record::default();
        let report = engine
            .run(&plan, &mut [&mut record], None, &mut |_| {})
            .unwrap();
        assert_eq!(report.counters.contacts, 1);
        assert_eq!(record.times.len(), 3);
        assert!(((record.times[1] - t_mid) / t_mid).abs() < 1e-12);
        let energy = |k: usize| {
            0.5 * m
                * record.velocities[k]
                    .iter()
                    .map(|u| u.length_squared())
                    .sum::<f64>()
        };
        assert!(
            ((energy(1) - e0) / e0).abs() < 1e-12,
            "cells {cells:?}: energy in contact {} against {e0}",
            energy(1)
        );
        assert!(
            ((energy(2) - e_after) / e0).abs() < 1e-9,
            "cells {cells:?}: energy after release {} against {e_after}",
            energy(2)
        );
        for (k, expected) in expected_mid.iter().enumerate() {
            let dr = (record.positions[1][k] - *expected).length() / l;
            assert!(
                dr < 1e-9,
                "cells {cells:?}: member {k} off its arc by {dr:e} σ"
            );
        }
    }
}
