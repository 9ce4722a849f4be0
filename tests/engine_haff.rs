//! Homogeneous cooling (ε = 0.9, φ = 0.05, N = 10⁴) against Haff's law with
//! the Sonine correction (van Noije & Ernst, Granular Matter 1, 57 (1998)).

mod support;

use edgas::engine::{ConstantRestitution, Engine, StopAt};
use edgas::observe::TimeSeries;
use edgas::theory::gas;
use support::engine::{UnitGas, run_observed, storm};

/// Start from an equilibrated elastic gas (the lattice melted by 10
/// collisions per particle, so that the pair correlation and hence the
/// collision rate are the equilibrium ones), then cool with ε = 0.9 to
/// C = 30 (T/T0 ≈ 0.15), sampling every half collision per particle.
///
/// (1) ln(T/T0) against C: slope −(1−ε²)(1+3a2/16)/(3(1−a2/16)) with the
/// van Noije–Ernst a2. Tolerance 2% on ln(T/T0) for samples with
/// C ≥ 5 down to T/T0 = 0.2. Noise: ln(T/T0) is a sum over C·N/2 collision
/// losses ∝ v_n², coefficient of variation ≈ 1, so its relative noise is
/// ≈ 1/√(C N/2) = 0.6% at C = 5 (N = 10⁴) and smaller later; below C ≈ 2 the
/// relative noise of the small number ln(T/T0) would approach the
/// tolerance, hence the C ≥ 5 cut.
///
/// (2) T(t) = T0/(1 + t/τ_H)², τ_H = 2/ζ0, ζ0 = (1−ε²)/3 · ν(T0) ·
/// (1 + 3a2/16), ν the Enskog frequency with the Carnahan–Starling g2:
/// within 3% down to T/T0 = 0.2. Same noise estimate, plus the noise of the
/// elapsed time (a sum of ~C N/2 inter-collision intervals, < 0.5%).
#[test]
fn cooling_follows_haffs_law() {
    let (n, phi, restitution) = (10_000usize, 0.05, 0.9);
    let storm = storm(1.0);
    let (geometry, positions, velocities) = UnitGas::new(n, phi)
        .seed(3)
        .storm(storm)
        .melted(10)
        .melted_state();
    let box_edge = geometry.box_edge;

    let rule = ConstantRestitution::new(restitution, 0.0, n);
    let mut engine = Engine::new(&positions, &velocities, geometry, rule, storm).unwrap();
    let mut series = TimeSeries::default();
    run_observed(
        &mut engine,
        StopAt::Collisions(15 * n as u64),
        61,
        &mut [&mut series],
    );

    let a2 = gas::van_noije_ernst_a2(restitution);
    let slope = gas::log_temperature_per_collision(restitution, a2);
    let t0 = series.rows[0].temperature;
    let nu0 = gas::enskog_collision_frequency(
        gas::carnahan_starling_g2(phi),
        n as f64 / box_edge.powi(3),
        1.0,
        t0,
        1.0,
    );
    let haff_time = 2.0 / gas::cooling_rate(restitution, a2, nu0);
    let mut checked = 0;
    let (mut worst_t, mut worst_c) = (0.0f64, 0.0f64);
    for row in &series.rows {
        let ratio = row.temperature / t0;
        if ratio < 0.2 {
            break;
        }
        let haff = gas::haff_temperature(row.time, t0, haff_time) / t0;
        worst_t = worst_t.max((ratio / haff - 1.0).abs());
        assert!(
            (ratio / haff - 1.0).abs() < 0.03,
            "C = {}: T/T0 = {ratio}, Haff {haff}",
            row.collisions_per_particle
        );
        if row.collisions_per_particle >= 5.0 {
            let predicted = slope * row.collisions_per_particle;
            worst_c = worst_c.max((ratio.ln() / predicted - 1.0).abs());
            assert!(
                (ratio.ln() / predicted - 1.0).abs() < 0.02,
                "C = {}: ln(T/T0) = {}, predicted {predicted}",
                row.collisions_per_particle,
                ratio.ln()
            );
            checked += 1;
        }
    }
    eprintln!("largest deviation: T(t) {worst_t}, ln T(C) {worst_c}");
    // the comparison reached T/T0 = 0.2 (C ≈ 25.5)
    assert!(checked >= 40, "only {checked} samples compared");
    assert!(series.rows.last().unwrap().temperature / t0 < 0.2);
}
