//! The table at its own grid nodes returns the solver's values (1e-12),
//! and its rebuilt state conserves what the geometric rule promises (1e-14)
//! at any resolution, including deliberately coarse tables.

mod support;

use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};
use edgas::rule::grid::eccentricity_of_half_angle;
use edgas::rule::{BuildOptions, Lookup, RuleTable, build, eccentricity_of};
use rand::{RngExt, SeedableRng};

/// The seed's Fig. 4 dashpot (k = 1.5e5 N/m, γ = 1000 kg/s, R = 0.1 m, ρ = 1140 kg/m³).
fn dashpot(damping: f64) -> (Pair, NormalLaw) {
    (support::fig4_pair(), support::fig4_law(damping))
}

/// Soft silicon rubber of the seed's Table I, R = 0.1 m, A = `dissipation`.
fn rubber(dissipation: f64) -> (Pair, NormalLaw) {
    (support::rubber_pair(), support::rubber_law(dissipation))
}

fn coarse(
    pair: &Pair,
    law: &NormalLaw,
    vmin: f64,
    vmax: f64,
    order: usize,
    per_binade: usize,
) -> RuleTable {
    let mut options = BuildOptions::new(vmin, vmax);
    options.order = order;
    options.resolution = Some((per_binade, per_binade));
    options.random_checks = 10;
    build(pair, law, &options, None).unwrap()
}

/// Every node (t > 0) of `table` against a fresh solver run at the node's e, v.
fn check_nodes(table: &RuleTable, pair: &Pair, law: &NormalLaw, tolerance: f64) {
    let options = SolverOptions::default();
    let (x, y) = (table.grid.eccentricity, table.grid.speed);
    let mut checked = 0;
    for iy in (0..y.count()).step_by(3) {
        let v = if iy + 1 == y.count() {
            y.top()
        } else {
            y.value(iy, 0.0)
        };
        // τ* is compared in units of the central release time at this speed
        // (near grazing τ* → 0 and the node's e carries a rounding of ~1e-16/c
        // in c, so a relative comparison would measure that rounding).
        let central = solve(pair, law, None, v, 0.0, &options)
            .unwrap()
            .release_time;
        for ix in 1..x.count() {
            let t = if ix + 1 == x.count() {
                1.0
            } else {
                x.value(ix, 0.0) - x.base
            };
            let e = eccentricity_of(t);
            assert!(e < 1.0 && eccentricity_of_half_angle(t) == e);
            // Reference: the contact solver at the same (e, v).
            let out = solve(pair, law, None, v, e, &options).unwrap();
            let Lookup::Table(col) = table.lookup(e, v) else {
                panic!("node e={e} v={v} outside")
            };
            let dn = (col.velocity[0] - out.out_normal).abs();
            let dt = (col.velocity[1] - out.out_tangential).abs();
            let dphi = (col.release_rotation() - out.release_rotation).abs();
            let dtau = (col.release_time - out.release_time).abs() / central;
            assert!(
                dn <= tolerance && dt <= tolerance,
                "g* at node e={e} v={v}: {dn:e} {dt:e}"
            );
            assert!(dphi <= 1e-12, "phi* at node e={e} v={v}: {dphi:e}");
            // 1e-11: near grazing the node's e, rounded to an f64, shifts c by
            // ~1.1e-16/c (c ≥ 1e-3 here), i.e. τ* ∝ c by ~1e-13/c² relative,
            // a few 1e-12 of the central time; elsewhere the match is ~1e-14.
            assert!(dtau <= 1e-11, "tau* at node e={e} v={v}: {dtau:e}");
            checked += 1;
        }
    }
    assert!(checked > 50);
}

#[test]
fn dashpot_nodes_equal_the_solver() {
    let (pair, law) = dashpot(1000.0);
    let table = coarse(&pair, &law, 0.5, 4.0, 6, 8);
    check_nodes(&table, &pair, &law, 1e-12);
}

#[test]
fn viscoelastic_nodes_equal_the_solver() {
    let (pair, law) = rubber(1e-4);
    let table = coarse(&pair, &law, 1.0, 8.0, 4, 8);
    check_nodes(&table, &pair, &law, 1e-12);
}

#[test]
fn elastic_nodes_equal_the_solver_up_to_its_energy_error() {
    // For elastic laws ε* ≡ 1 by law, so at a node the rebuilt g* differs
    // from the solver's only by the solver's own energy error,
    // |ε*_solver − 1| c ≤ tolerance-scale (1e-10 asked, 1e-9 allowed).
    let (pair, law) = dashpot(0.0);
    let table = coarse(&pair, &law, 0.5, 4.0, 6, 8);
    check_nodes(&table, &pair, &law, 1e-9);
}

/// n* unit, pair angular momentum (n* × g* = e, Eq. 7 over l v) and, for
/// elastic laws, |g*| = 1, at random (e, v) inside and below the range.
fn check_conservation(table: &RuleTable, elastic: bool, seed: u64) {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let (vmin, vmax) = table.speed_range();
    let mut n = 0;
    for k in 0..20_000 {
        let e: f64 = match k % 3 {
            0 => rng.random(),
            1 => 1.0 - 10f64.powf(-5.0 * rng.random::<f64>()),
            _ => 1.0 - rng.random::<f64>().powi(2),
        };
        if e >= 1.0 {
            continue;
        }
        let v = vmin * (vmax / vmin).powf(1.2 * rng.random::<f64>() - 0.2);
        let col = match table.lookup(e, v.min(vmax)) {
            Lookup::Table(col) | Lookup::LowSpeedLimit(col) => col,
            Lookup::OutOfRange => panic!("in range"),
        };
        let [nx, ny] = col.release_normal;
        let [gn, gt] = col.velocity;
        // Reference: conservation laws (docs/geometric-rule.md): incoming n0 × g/v = e,
        // |n*| = 1.
        assert!(
            (nx * nx + ny * ny - 1.0).abs() < 1e-14,
            "|n*| at e={e} v={v}"
        );
        assert!(
            (nx * gt - ny * gn - e).abs() < 1e-14,
            "angular momentum at e={e} v={v}"
        );
        if elastic {
            assert!(
                (gn * gn + gt * gt - 1.0).abs() < 1e-14,
                "energy at e={e} v={v}"
            );
        }
        // Never approaching after release: g*·n* ≥ 0.
        assert!(gn * nx + gt * ny >= -1e-14);
        n += 1;
    }
    assert!(n > 19_000);
}

#[test]
fn conservation_holds_by_construction_on_coarse_tables() {
    for (pair, law, elastic) in [
        (dashpot(0.0).0, dashpot(0.0).1, true),
        (dashpot(1000.0).0, dashpot(1000.0).1, false),
        (rubber(0.0).0, rubber(0.0).1, true),
        (rubber(1e-4).0, rubber(1e-4).1, false),
    ] {
        // Deliberately coarse: cubic, 4 intervals per binade (errors ~1e-3).
        let table = coarse(&pair, &law, 0.5, 8.0, 4, 4);
        assert!(
            table.provenance.max_error > 1e-6,
            "the coarse table should be visibly inexact"
        );
        check_conservation(&table, elastic, 7);
    }
}
