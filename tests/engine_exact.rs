//! Exact dynamics: few-particle systems whose collision times are known in
//! closed form (elementary kinematics, derivations beside each test).

mod support;

use edgas::engine::{ConstantRestitution, Engine, RunPlan, StopAt, SystemGeometry};
use glam::DVec3;
use support::engine::{NO_STORM, run};

fn engine(positions: &[DVec3], velocities: &[DVec3], box_edge: f64) -> Engine<ConstantRestitution> {
    let geometry = SystemGeometry {
        box_edge,
        diameter: 1.0,
        mass: 1.0,
    };
    let rule = ConstantRestitution::new(1.0, 0.0, positions.len());
    let mut e = Engine::new(positions, velocities, geometry, rule, NO_STORM).unwrap();
    e.record_collisions();
    e
}

fn run_collisions(e: &mut Engine<ConstantRestitution>, collisions: u64) {
    let report = run(e, StopAt::Collisions(collisions), 2);
    assert_eq!(report.counters.collisions, collisions);
}

/// Two unit spheres head-on across the periodic boundary of a box L = 5:
/// A at x = 0.5 moving −x, B at x = 4.0 (image −1.0) moving +x, both at
/// speed u = 0.7. Gap to contact 1.5 − 1 = 0.5 closed at 2u: t₀ = 0.5/(2u).
/// Elastic equal spheres swap velocities; they next meet through the other
/// side after the relative distance grows from σ to L − σ at 2u:
/// t_k = t₀ + k (L − 2σ)/(2u).
#[test]
fn two_spheres_meet_across_the_periodic_boundary() {
    let u = 0.7;
    let mut e = engine(
        &[DVec3::new(0.5, 2.5, 2.5), DVec3::new(4.0, 2.5, 2.5)],
        &[DVec3::new(-u, 0.0, 0.0), DVec3::new(u, 0.0, 0.0)],
        5.0,
    );
    run_collisions(&mut e, 1000);
    let log = e.collision_log().unwrap();
    for (k, &(t, _, _)) in log.iter().enumerate() {
        let exact = 0.5 / (2.0 * u) + k as f64 * 3.0 / (2.0 * u);
        assert!(
            ((t - exact) / exact).abs() < 1e-12,
            "collision {k}: t = {t}, exact {exact}"
        );
    }
}

/// The same pair along y, both drifting with a common velocity: the
/// centre-of-mass motion must not change the relative dynamics, so t_k is
/// as above. Only the first 10 collisions are compared: with the drift the
/// lazy updates leave transverse rounding offsets (~1e-16 m), and two
/// spheres in a periodic box are a Sinai billiard, which amplifies such an
/// offset about 60-fold per collision (measured growth of the deviation),
/// so after ~13 collisions rounding, not the engine, sets the error.
#[test]
fn centre_of_mass_drift_does_not_change_collision_times() {
    let u = 0.7;
    let drift = DVec3::new(0.31, 0.0, -0.17);
    let mut e = engine(
        &[DVec3::new(2.5, 0.5, 2.5), DVec3::new(2.5, 4.0, 2.5)],
        &[
            DVec3::new(0.0, -u, 0.0) + drift,
            DVec3::new(0.0, u, 0.0) + drift,
        ],
        5.0,
    );
    run_collisions(&mut e, 10);
    for (k, &(t, _, _)) in e.collision_log().unwrap().iter().enumerate() {
        let exact = 0.5 / (2.0 * u) + k as f64 * 3.0 / (2.0 * u);
        assert!(
            ((t - exact) / exact).abs() < 1e-12,
            "collision {k}: t = {t}, exact {exact}"
        );
    }
}

/// A ring of N = 8 unit spheres on a line along x (periodic, L = 16,
/// spacing d = 2) with alternating velocities +u, −u. Pairs (0,1), (2,3), …
/// meet at t₁ = (d − σ)/(2u); after each exchange the next pairs are
/// 2d − σ apart (centres) and close at 2u, meeting (d − σ)/u later. So
/// collision k happens at t₁ + ⌊k/(N/2)⌋ (d − σ)/u: the mean free time
/// is exactly (d − σ)/u.
#[test]
fn ring_of_spheres_has_the_exact_mean_free_time() {
    let (n, d, u) = (8usize, 2.0, 0.7);
    let positions: Vec<DVec3> = (0..n)
        .map(|k| DVec3::new(0.25 + k as f64 * d, 8.0, 8.0))
        .collect();
    let velocities: Vec<DVec3> = (0..n)
        .map(|k| DVec3::new(if k % 2 == 0 { u } else { -u }, 0.0, 0.0))
        .collect();
    let mut e = engine(&positions, &velocities, 16.0);
    run_collisions(&mut e, 400);
    let log = e.collision_log().unwrap();
    for (k, &(t, i, j)) in log.iter().enumerate() {
        let round = (k / (n / 2)) as f64;
        let exact = (d - 1.0) / (2.0 * u) + round * (d - 1.0) / u;
        assert!(
            ((t - exact) / exact).abs() < 1e-12,
            "collision {k} ({i},{j}): t = {t}, exact {exact}"
        );
        // neighbours on the ring only
        let gap = (i as i64 - j as i64).rem_euclid(n as i64);
        assert!(gap == 1 || gap == n as i64 - 1);
    }
}

/// An overlapping, approaching pair collides at once; an overlapping,
/// receding pair gets no collision (docs/engine.md).
#[test]
fn overlap_tolerance() {
    let mut e = engine(
        &[DVec3::new(2.0, 2.5, 2.5), DVec3::new(2.9, 2.5, 2.5)],
        &[DVec3::new(0.5, 0.0, 0.0), DVec3::new(-0.5, 0.0, 0.0)],
        5.0,
    );
    run_collisions(&mut e, 1);
    assert_eq!(e.collision_log().unwrap()[0].0, 0.0);

    // Receding overlapped pair: the first collision comes only after they
    // separate and meet across the boundary: the relative distance grows
    // from 0.9 to L − σ = 4 at relative speed 1, so t = 3.1.
    let mut e = engine(
        &[DVec3::new(2.0, 2.5, 2.5), DVec3::new(2.9, 2.5, 2.5)],
        &[DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)],
        5.0,
    );
    run_collisions(&mut e, 1);
    let t = e.collision_log().unwrap()[0].0;
    assert!((t - 3.1).abs() < 1e-12, "t = {t}");
}

/// Time-planned runs end exactly at the planned time.
#[test]
fn time_planned_run_ends_at_the_planned_time() {
    let mut e = engine(
        &[DVec3::new(0.5, 2.5, 2.5), DVec3::new(4.0, 2.5, 2.5)],
        &[DVec3::new(-0.7, 0.0, 0.0), DVec3::new(0.7, 0.0, 0.0)],
        5.0,
    );
    let report = run(&mut e, StopAt::Time(10.0), 5);
    assert_eq!(report.final_time, 10.0);
    // collisions at t_k = 0.5/1.4 + k·3/1.4 ≤ 10 → k ≤ 4.47 → 5 collisions.
    assert_eq!(report.counters.collisions, 5);
}

/// Two spheres moving together never collide: a collision-planned run must
/// fail with a message instead of hanging.
#[test]
fn unreachable_collision_target_fails_instead_of_hanging() {
    let v = DVec3::new(0.3, 0.2, 0.1);
    let mut e = engine(
        &[DVec3::new(1.0, 1.0, 1.0), DVec3::new(3.0, 3.0, 3.0)],
        &[v, v],
        5.0,
    );
    let plan = RunPlan {
        stop: StopAt::Collisions(1),
        samples: 2,
    };
    let error = e.run(&plan, &mut [], None, &mut |_| {}).unwrap_err();
    assert_eq!(error.exit_code(), 1);
    assert!(error.to_string().starts_with("no collision in"));
}
