//! Conservation laws of the elastic gas (exact for ε = 1): total energy and
//! momentum stay at their initial values up to rounding, and no pair ever
//! overlaps. 10⁶ collisions at φ = 0.1 and φ = 0.3 (N = 4000), 4 × 10⁵ at
//! N = 40 000, large enough for the engine's arrays to be mapped on
//! huge-page-advised memory (`edgas::pages`), and 10⁶ at N = 10⁶.

mod support;

use edgas::engine::StopAt;
use edgas::observe::{TimeSeries, measure};
use support::engine::{UnitGas, run_observed, storm};

fn conservation(phi: f64, seed: u64) {
    conservation_of(4000, phi, seed, 1_000_000);
}

fn conservation_of(n: usize, phi: f64, seed: u64, collisions: u64) {
    let gas = UnitGas::new(n, phi).seed(seed).storm(storm(1.0));
    let mut engine = gas.elastic();
    let initial = measure(&gas.lattice().2, 1.0);
    let mut series = TimeSeries::default();
    let report = run_observed(
        &mut engine,
        StopAt::Collisions(collisions),
        20,
        &mut [&mut series],
    );
    assert_eq!(report.counters.collisions, collisions);
    let last = series.rows.last().unwrap();
    let drift = (last.kinetic_energy - initial.kinetic_energy).abs() / initial.kinetic_energy;
    assert!(drift <= 1e-10, "energy drift {drift}");
    for row in &series.rows {
        assert!(
            row.momentum_error <= 1e-10,
            "momentum error {} at t = {}",
            row.momentum_error,
            row.time
        );
        assert!(
            row.min_separation >= 1.0 - 1e-9,
            "min separation {} at t = {}",
            row.min_separation,
            row.time
        );
    }
    assert_eq!(report.counters.energy_dissipated, 0.0);
}

#[test]
fn elastic_gas_conserves_energy_and_momentum_at_phi_0_1() {
    conservation(0.1, 11);
}

#[test]
fn elastic_gas_conserves_energy_and_momentum_at_phi_0_3() {
    conservation(0.3, 12);
}

#[test]
fn elastic_gas_on_huge_page_storage_conserves_energy_and_momentum() {
    // 40 000 records of 64 bytes (2.6 MB) and predictions are above the
    // 1 MiB mapping threshold of `pages::PageVec`: the same laws
    // and bounds as above hold on the mapped storage (C = 20).
    let n = 40_000;
    assert!(64 * n >= edgas::pages::PageVec::<u64>::MAP_THRESHOLD);
    conservation_of(n, 0.1, 13, 400_000);
}

#[test]
fn elastic_gas_of_a_million_particles_conserves_energy_and_momentum() {
    // The benchmark's large size (N = 10⁶, 173 cells per axis), which no
    // other test reaches: every array, the calendar queue's nodes and
    // bucket heads included, is on mapped storage, and the same laws and
    // bounds hold over 10⁶ collisions (C = 2).
    let n = 1_000_000;
    assert!(16 * n >= edgas::pages::PageVec::<u64>::MAP_THRESHOLD);
    conservation_of(n, 0.1, 14, 1_000_000);
}
