//! The engine at N = 10⁶, the size of the large-N benchmark
//! (tools/bench-engine-large.sh): the paths only large systems take —
//! every engine array on huge-page-advised memory (`edgas::pages`), a
//! calendar queue of 2¹⁸ buckets whose day width is set and reset from the
//! event rate of 10⁶ particles, a grid of 173³ cells — against the laws an
//! elastic gas must keep and kinetic theory.

use edgas::engine::{ConstantRestitution, Engine, RunPlan, StopAt, StormCriterion, SystemGeometry};
use edgas::observe::{TimeSeries, measure};
use edgas::run::placement::{maxwellian_velocities, random_positions};
use edgas::theory::gas;
use rand::SeedableRng;

/// N = 10⁶ unit spheres (σ = m = 1, T = 1) at φ = 0.1, placed by random
/// sequential addition (pair distances near equilibrium at this density,
/// no lattice to melt) with Maxwellian velocities. After C = 2 (10⁶
/// collisions) to relax the structure, 1.5 × 10⁶ collisions (C = 3) are
/// measured.
///
/// - Conservation: kinetic energy and momentum keep their initial values up
///   to rounding (relative 10⁻¹⁰, as tests/engine_conservation.rs), and no
///   pair overlaps at the end (distance ≥ σ (1 − 10⁻⁹), from the final full
///   sample).
/// - Collision frequency ν = 2 ΔC / (N Δt) against Enskog's
///   ν_E = 4 √π χ n σ² √(T/m) with the Carnahan–Starling
///   χ = (1 − φ/2)/(1 − φ)³ (the reference of tests/engine_equilibrium.rs):
///   exact for equilibrium hard spheres with the exact contact value χ,
///   which CS underestimates by 0.07% at φ = 0.1 (from the virial series,
///   Z = 1 + 4φχ = 1 + 4φ + 10φ² + 18.365φ³ + 28.22φ⁴ + …, against CS's
///   1 + 4φ + 10φ² + 18φ³ + 28φ⁴ + …; allowed 0.1%). Noise: the count of
///   M = 1.5 × 10⁶ collisions fluctuates by 1/√M = 0.082%, doubled for
///   the correlations of successive collisions (as in
///   tests/engine_equilibrium.rs): σ_ν = 0.16%; T is exact (elastic, set by
///   the initial state). Tolerance 5 σ_ν + 0.1% = 0.92%. (Measured:
///   ν/ν_E = 1.0009, the CS offset plus noise.)
#[test]
fn a_million_elastic_spheres_conserve_energy_and_momentum_and_collide_at_the_enskog_rate() {
    let (n, phi) = (1_000_000usize, 0.1);
    let box_edge = (n as f64 * std::f64::consts::PI / 6.0 / phi).cbrt();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(21);
    let positions = random_positions(n, 1.0, box_edge, &mut rng).unwrap();
    let velocities = maxwellian_velocities(n, 1.0, 1.0, &mut rng);
    let geometry = SystemGeometry {
        box_edge,
        diameter: 1.0,
        mass: 1.0,
    };
    let storm = StormCriterion {
        window: 1.0,
        collisions: 10_000,
    };
    let rule = ConstantRestitution::new(1.0, 0.0, n);
    let mut engine = Engine::new(&positions, &velocities, geometry, rule, storm).unwrap();
    if cfg!(target_os = "linux") {
        assert!(
            engine.huge_page_advised(),
            "N = 10⁶ arrays not on mapped storage"
        );
    }
    assert_eq!(engine.cells_per_axis(), 173);
    let initial = measure(&velocities, 1.0);

    let (melt, measured) = (1_000_000u64, 1_500_000u64);
    let plan = |collisions| RunPlan {
        stop: StopAt::Collisions(collisions),
        samples: 2,
    };
    let warm = engine.run(&plan(melt), &mut [], None, &mut |_| {}).unwrap();
    let mut series = TimeSeries::light();
    let report = engine
        .run(&plan(measured), &mut [&mut series], None, &mut |_| {})
        .unwrap();
    assert_eq!(report.counters.collisions, melt + measured);

    let last = series.rows.last().unwrap();
    let drift = (last.kinetic_energy - initial.kinetic_energy).abs() / initial.kinetic_energy;
    assert!(drift <= 1e-10, "energy drift {drift}");
    assert!(
        last.momentum_error <= 1e-10,
        "momentum error {}",
        last.momentum_error
    );
    assert!(
        last.min_separation >= 1.0 - 1e-9,
        "min separation {} at the end",
        last.min_separation
    );
    assert_eq!(report.counters.energy_dissipated, 0.0);

    let duration = report.final_time - warm.final_time;
    let nu = 2.0 * measured as f64 / (n as f64 * duration);
    let temperature = measure(&engine.velocities(), 1.0).temperature;
    let density = n as f64 / box_edge.powi(3);
    let chi = gas::carnahan_starling_g2(phi);
    let enskog = gas::enskog_collision_frequency(chi, density, 1.0, temperature, 1.0);
    let sigma_nu = 2.0 / (measured as f64).sqrt();
    let tolerance = 5.0 * sigma_nu + 1e-3;
    eprintln!(
        "nu/enskog = {} (tolerance {tolerance}); events per collision {}",
        nu / enskog,
        report.counters.events as f64 / report.counters.collisions as f64
    );
    assert!(
        (nu / enskog - 1.0).abs() < tolerance,
        "ν = {nu}, Enskog {enskog}: off by {} (tolerance {tolerance})",
        nu / enskog - 1.0
    );
}
