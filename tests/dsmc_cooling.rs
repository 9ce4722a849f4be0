//! DSMC against kinetic theory: Haff's law per collision with the Sonine
//! correction, the van Noije–Ernst a2, energy conservation of elastic
//! rules, and the cooling per collision predicted by the quadrature.

mod support;

use edgas::dsmc::kernel::constant_outgoing;
use edgas::dsmc::{Dsmc, DsmcGeometry};
use edgas::observe::measure;
use edgas::theory::{cooling, gas};
use glam::DVec3;

const MASS: f64 = 1.0;

/// Maxwellian velocities at T = 1 J (m = 1 kg), zero total momentum.
fn maxwellian(n: usize, seed: u64) -> Vec<DVec3> {
    let mut v = support::normal_velocities(n, seed);
    let mean = v.iter().copied().sum::<DVec3>() / n as f64;
    for x in &mut v {
        *x -= mean;
    }
    v
}

fn geometry() -> DsmcGeometry {
    DsmcGeometry {
        sigma: 1.0,
        mass: MASS,
        volume: 1e6,
        g2: 1.0,
    }
}

/// Sample (C, ln T, a2) every 0.25 collisions per particle up to `c_end`.
fn cooling_curve(n: usize, restitution: f64, c_end: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let mut dsmc = Dsmc::new(&maxwellian(n, seed), geometry(), seed + 1);
    let mut rule = |e: f64, _v: f64| constant_outgoing(restitution, e);
    let mut out = Vec::new();
    let steps = (c_end * 4.0).round() as u64;
    for k in 0..=steps {
        let target = k * n as u64 / 8; // ΔC = 0.25 ⇔ N/8 collisions
        dsmc.advance(&mut rule, target, f64::INFINITY);
        let m = measure(&dsmc.velocities(), MASS);
        out.push((k as f64 * 0.25, m.temperature.ln(), m.a2));
    }
    out
}

/// Least-squares slope of y against x.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

// Noise of the slope (derivation): over C ∈ [8, 20] the gas makes
// K = 12 N/2 = 6·10⁵ collisions. ln T falls by the sum of their relative
// energy losses, each ∝ v²(1 − e²) with a coefficient of variation below
// 1.3 (v² collision-weighted has CV √(⟨s³⟩/⟨s⟩²… ) = √(24/9−1)/…; with the
// e factor the CV is ≈ 1.2), so the fitted decrement carries a relative
// error ≈ 1.3/√K ≈ 1.7·10⁻³: the 1% tolerance is ≈ 6σ.
// a2: the single-sample standard error of the Sonine estimator at a
// Maxwellian is 0.6 √(1.48/N) ≈ 2.3·10⁻³ for N = 10⁵ (delta method with
// ⟨c⁴⟩, ⟨c⁶⟩, ⟨c⁸⟩ = 15, 105, 945 in units ⟨c²⟩ = 3); the 20% tolerance
// (≈ 0.0105 at ε = 0.5) is > 4σ even without averaging.
fn check_haff(restitution: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let curve = cooling_curve(100_000, restitution, 20.0, seed);
    let fit: Vec<(f64, f64)> = curve
        .iter()
        .filter(|p| p.0 >= 8.0)
        .map(|p| (p.0, p.1))
        .collect();
    let measured = slope(&fit);
    // Reference: Haff's law per collision with the first Sonine correction
    // and the van Noije–Ernst a2 (theory::gas, closed forms).
    let expected =
        gas::log_temperature_per_collision(restitution, gas::van_noije_ernst_a2(restitution));
    assert!(
        (measured / expected - 1.0).abs() < 0.01,
        "ε = {restitution}: slope {measured}, Sonine-corrected Haff {expected}"
    );
    curve
}

#[test]
fn haff_slope_per_collision_epsilon_0_9() {
    check_haff(0.9, 11);
}

#[test]
fn haff_slope_and_a2_epsilon_0_5() {
    let curve = check_haff(0.5, 12);
    let window: Vec<f64> = curve
        .iter()
        .filter(|p| (12.0..=20.0).contains(&p.0))
        .map(|p| p.2)
        .collect();
    let a2 = window.iter().sum::<f64>() / window.len() as f64;
    // Reference: van Noije & Ernst, Granular Matter 1, 57 (1998):
    // a2(0.5) = 16·0.5·0.5/(81 − 8.5 + 3.75) ≈ 0.0525.
    let expected = gas::van_noije_ernst_a2(0.5);
    assert!(
        (a2 / expected - 1.0).abs() < 0.2,
        "a2 over C ∈ [12, 20]: {a2}, van Noije–Ernst {expected}"
    );
}

#[test]
fn elastic_constant_rule_conserves_energy_over_a_million_collisions() {
    // Reference: energy conservation of an elastic collision (exact law);
    // rounding in 10⁶ collisions is a random walk of ≈ 10⁻¹⁶ √10⁶ ≈ 10⁻¹³.
    let v = maxwellian(10_000, 3);
    let before = measure(&v, MASS).kinetic_energy;
    let mut dsmc = Dsmc::new(&v, geometry(), 4);
    let mut rule = |e: f64, _v: f64| constant_outgoing(1.0, e);
    dsmc.advance(&mut rule, 1_000_000, f64::INFINITY);
    let after = measure(&dsmc.velocities(), MASS).kinetic_energy;
    assert!((after / before - 1.0).abs() < 1e-10, "{before} → {after}");
    assert_eq!(dsmc.counters.collisions, 1_000_000);
}

#[test]
fn initial_cooling_per_collision_matches_the_quadrature_for_a_speed_dependent_rule() {
    // A rule with ε depending on v and e (normal-only-like): ε_n =
    // exp(−v/v0)·(1 − e²/2), tangential unchanged. Reference: the
    // quadrature of theory::cooling at the initial Maxwellian.
    // The measured loss: energy dissipated by the first N/10
    // collisions over (their number × 3 T0). Noise: the loss per collision
    // has a CV ≈ 1.3, K = 10⁴ collisions → 1.3% relative σ; during these
    // collisions T falls by ≈ 0.1·0.3·… ≤ 2%, which shifts the measured
    // mean by about half of it; tolerance 6% covers 3σ plus that drift.
    let n = 100_000;
    let v0 = 3.0;
    let mut rule = move |e: f64, v: f64| {
        let eps = (-v / v0).exp() * (1.0 - 0.5 * e * e);
        [eps * (1.0 - e * e).sqrt(), e]
    };
    let velocities = maxwellian(n, 5);
    let t0 = measure(&velocities, MASS).temperature;
    let mut dsmc = Dsmc::new(&velocities, geometry(), 6);
    let k = n as u64 / 10;
    dsmc.advance(&mut rule, k, f64::INFINITY);
    let measured = dsmc.counters.energy_dissipated / (k as f64 * 3.0 * t0);
    let theory = cooling::cooling_per_collision(rule, t0, MASS, cooling::Resolution::default());
    assert!(
        (measured / theory - 1.0).abs() < 0.06,
        "measured {measured}, quadrature {theory}"
    );
}

#[test]
fn collision_speeds_are_weighted_by_g_and_the_rate_is_enskogs() {
    // The pair selection must make each pair collide at a rate ∝ |g|, so
    // at a Maxwellian of temperature T the relative speeds g of the
    // collisions have density ∝ g · g² exp(−m g²/(4T)) (Maxwellian g of
    // variance 2T/m per component, weighted by g). Reference, closed form
    // (∫₀^∞ g^k e^{−g²/a} dg = ½ a^{(k+1)/2} Γ((k+1)/2), a = 4T/m):
    //   ⟨g⟩ = √a Γ(5/2) = (3√π/2) √(T/m) ≈ 2.659 √(T/m),
    //   ⟨g²⟩ = 2a = 8 T/m,   ⟨g⁴⟩ = 6a² = 96 (T/m)²
    // (an unweighted selection would give ⟨g⟩ = 4/√π √(T/m) ≈ 2.257).
    // The rule is elastic, so T and the Maxwellian stay (T is measured
    // from the initial velocities and conserved exactly). Noise: CV of g
    // is √(8 − 2.659²)/2.659 = 0.363, of g² √(96 − 64)/8 = 0.707; K = 10⁶
    // nearly independent collisions (two of 10⁵ particles each) →
    // σ = 3.6·10⁻⁴ and 7.1·10⁻⁴ relative. The finite population's shape
    // fluctuates by a2 ~ √(8/(15N)) ≈ 0.002 per snapshot, decorrelating
    // every collision per particle, which moves ⟨g⟩ by well under 10⁻⁴
    // over C = 20. Tolerances 5σ: 1.8·10⁻³ and 3.5·10⁻³.
    let n = 100_000;
    let velocities = maxwellian(n, 7);
    let t = measure(&velocities, MASS).temperature;
    let mut dsmc = Dsmc::new(&velocities, geometry(), 8);
    let (mut sum_g, mut sum_g2, mut count) = (0.0, 0.0, 0u64);
    let mut rule = |e: f64, v: f64| {
        sum_g += v;
        sum_g2 += v * v;
        count += 1;
        constant_outgoing(1.0, e)
    };
    dsmc.advance(&mut rule, 1_000_000, f64::INFINITY);
    assert_eq!(count, 1_000_000);
    let scale = (t / MASS).sqrt();
    let mean_g = sum_g / count as f64 / scale;
    let mean_g2 = sum_g2 / count as f64 / (scale * scale);
    let want_g = 1.5 * std::f64::consts::PI.sqrt();
    assert!(
        (mean_g / want_g - 1.0).abs() < 1.8e-3,
        "<g> = {mean_g} √(T/m), closed form {want_g}"
    );
    assert!(
        (mean_g2 / 8.0 - 1.0).abs() < 3.5e-3,
        "<g²> = {mean_g2} T/m, closed form 8"
    );
    // The time scale: pairs collide at π σ² g2 |g| / V, so K collisions
    // take t = K / [N(N−1)/2 · π σ² g2 ⟨|g|⟩₀ / V] with the unweighted
    // Maxwellian mean ⟨|g|⟩₀ = 4/√π √(T/m) (closed form; g2 = 1 here), i.e.
    // the Enskog frequency per particle ν = 4√π g2 n σ² √(T/m). Noise: K in
    // a given time is a counting process, σ ≈ 1/√K = 10⁻³; tolerance 5σ.
    let g = geometry();
    let rate = (n * (n - 1)) as f64 / 2.0 * std::f64::consts::PI * g.sigma * g.sigma * g.g2
        / g.volume
        * 4.0
        / std::f64::consts::PI.sqrt()
        * scale;
    let measured_rate = count as f64 / dsmc.time;
    assert!(
        (measured_rate / rate - 1.0).abs() < 5e-3,
        "collision rate {measured_rate} /s, closed form {rate} /s"
    );
}
