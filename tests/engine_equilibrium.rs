//! The elastic gas in equilibrium against kinetic theory: molecular chaos
//! (eccentricity distribution), the Enskog collision frequency, and the
//! Carnahan–Starling equation of state.

mod support;

use edgas::engine::{RunReport, StopAt};
use edgas::observe::measure;
use edgas::theory::gas;
use support::engine::{UnitGas, run, storm};

struct Measured {
    report: RunReport,
    collisions: u64,
    duration: f64,
    temperature: f64,
    volume: f64,
    virial: f64,
    n: usize,
}

/// N = 4000 unit spheres (σ = m = 1, T = 1) at packing fraction `phi`:
/// melt the lattice with 10 collisions per particle, then measure over
/// `collisions` collisions.
fn equilibrium(phi: f64, seed: u64, collisions: u64) -> Measured {
    let n = 4000;
    let gas = UnitGas::new(n, phi).seed(seed).storm(storm(1.0));
    let box_edge = gas.lattice().0.box_edge;
    let mut engine = gas.elastic();
    let melt = 10 * n as u64 / 2;
    let warm = run(&mut engine, StopAt::Collisions(melt), 2);
    let report = run(&mut engine, StopAt::Collisions(collisions), 2);
    let mut histogram = report.counters.eccentricity_histogram;
    for (h, w) in histogram
        .iter_mut()
        .zip(warm.counters.eccentricity_histogram)
    {
        *h -= w;
    }
    let mut report = report;
    report.counters.eccentricity_histogram = histogram;
    Measured {
        collisions: report.counters.collisions - warm.counters.collisions,
        duration: report.final_time - warm.final_time,
        temperature: measure(&engine.velocities(), 1.0).temperature,
        volume: box_edge.powi(3),
        virial: report.counters.virial - warm.counters.virial,
        report,
        n,
    }
}

/// Molecular chaos at φ = 0.05: precollisional velocities at contact are
/// uncorrelated in equilibrium, so the eccentricity e = |g_t|/|g| of
/// colliding pairs has dp/de = 2e (flux-weighted uniform impact parameter
/// in 3-D). Bin k of 20 on [0, 1) then has probability ((k+1)² − k²)/400.
/// χ² with 19 degrees of freedom: the 1% critical value is 36.19 (tables,
/// e.g. Abramowitz & Stegun 26.8). 2×10⁵ collisions give ≥ 500 counts in
/// the smallest bin, so the χ² approximation holds.
///
/// Collision frequency: Enskog ν = 4√π g2 n σ² √(T/m) with the
/// Carnahan–Starling g2 is exact for equilibrium hard spheres up to the
/// accuracy of g2 (< 0.1% at φ = 0.05). Noise: the count of 2×10⁵
/// collisions fluctuates by ~1/√(2×10⁵) = 0.22% (×2 for correlations,
/// 0.5%), well inside the 2% tolerance.
#[test]
fn eccentricity_follows_2e_and_collision_frequency_follows_enskog() {
    let phi = 0.05;
    let m = equilibrium(phi, 5, 200_000);
    let total: u64 = m.report.counters.eccentricity_histogram.iter().sum();
    assert_eq!(total, m.collisions);
    let chi2: f64 = m
        .report
        .counters
        .eccentricity_histogram
        .iter()
        .enumerate()
        .map(|(k, &observed)| {
            let expected = total as f64 * (2 * k + 1) as f64 / 400.0;
            (observed as f64 - expected).powi(2) / expected
        })
        .sum();
    eprintln!("chi2 = {chi2}");
    assert!(chi2 < 36.19, "χ² = {chi2} with 19 degrees of freedom");

    let nu = 2.0 * m.collisions as f64 / (m.n as f64 * m.duration);
    let density = m.n as f64 / m.volume;
    let enskog = gas::enskog_collision_frequency(
        gas::carnahan_starling_g2(phi),
        density,
        1.0,
        m.temperature,
        1.0,
    );
    eprintln!("nu/enskog = {}", nu / enskog);
    assert!(
        (nu / enskog - 1.0).abs() < 0.02,
        "ν = {nu}, Enskog {enskog}"
    );
}

/// Equation of state: p/(nT) from the kinetic term plus the collisional
/// virial equals the Carnahan–Starling 1 + 4φ g2 (accurate to ~0.1–0.2% at
/// φ ≤ 0.3 against MD, e.g. Kolafa et al. 2004). Noise of the virial sum over
/// 2×10⁵ collisions: each term ∝ |g·n| (coefficient of variation ≈ 0.5),
/// so ~0.5/√(2×10⁵) ≈ 0.1% (×2 for correlations): the 1% tolerance holds.
fn equation_of_state(phi: f64, seed: u64) {
    let m = equilibrium(phi, seed, 200_000);
    let p = edgas::observe::summary::pressure(m.n, m.temperature, m.virial, m.duration, m.volume);
    let z = p * m.volume / (m.n as f64 * m.temperature);
    let cs = gas::carnahan_starling_compressibility(phi);
    eprintln!("phi = {phi}: Z = {z}, CS = {cs}");
    assert!(
        (z / cs - 1.0).abs() < 0.01,
        "p/(nT) = {z}, Carnahan–Starling {cs}"
    );
}

#[test]
fn pressure_follows_carnahan_starling_at_phi_0_1() {
    equation_of_state(0.1, 6);
}

#[test]
fn pressure_follows_carnahan_starling_at_phi_0_3() {
    equation_of_state(0.3, 7);
}
