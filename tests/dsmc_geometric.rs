//! DSMC under the geometric and normal-only rules (tables built by the
//! rule layer, cached under target/dsmc-test-tables): energy conservation
//! of elastic laws and cooling per collision against the quadrature of
//! theory::cooling.

mod support;

use std::path::PathBuf;

use edgas::rule::cache::TableCache;
use edgas::rule::resolved::ResolvedRule;
use edgas::run::{self, dsmc::simulate_dsmc_with_rule};
use edgas::scenario;
use edgas::theory::cooling::{Resolution, cooling_per_collision};
use support::scenario::{Scenario, fig4_material};

/// A scene's materials: [species], [material] and [initial] for a damping
/// (or dissipative constant) and a number of particles.
type Material = fn(f64, usize) -> Scenario;

/// The seed's Fig. 4 spheres and dashpot with damping γ (kg/s), T0 = 60 J.
fn dashpot(damping: f64, particles: usize) -> Scenario {
    Scenario::new(particles, 0.001).material(&fig4_material(damping))
}

/// Soft silicon rubber spheres of R = 0.01 m (ρ = 1140 kg/m³) with the
/// dissipative constant A (s), T0 = 1e-3 J.
fn rubber(dissipation: f64, particles: usize) -> Scenario {
    Scenario::new(particles, 0.001)
        .species("radius = 0.01\ndensity = 1140.0")
        .material(&format!(
            "model = \"viscoelastic\"\npreset = \"soft-silicon-rubber\"\ndissipation = {dissipation:e}"
        ))
        .initial("temperature = 1e-3")
}

fn scene(
    material: Material,
    damping: f64,
    rule: &str,
    particles: usize,
    c: f64,
) -> scenario::Scenario {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("dsmc-geometric");
    std::fs::create_dir_all(&dir).unwrap();
    let text = material(damping, particles)
        .kind("dsmc")
        .rule(&format!("kind = \"{rule}\"\nmax_error = 1e-7"))
        .run(&format!("collisions_per_particle = {c}\nsamples = 2"))
        .text(&dir.join("out"));
    let path = dir.join(format!("{rule}-{damping}-{particles}.toml"));
    std::fs::write(&path, text).unwrap();
    scenario::load(&path, &[]).unwrap()
}

fn resolve(s: &scenario::Scenario) -> ResolvedRule {
    let cache =
        TableCache::at(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/dsmc-test-tables"));
    run::resolve_rule_with_cache(s, &cache, None).unwrap()
}

#[test]
fn elastic_geometric_rule_conserves_energy_over_a_million_collisions() {
    // Reference: an elastic law conserves energy, and the geometric rule
    // rebuilds ε* ≡ 1 by law (docs/rule-table.md), although ε_n^HS ≠ 1. Rounding
    // over 10⁶ collisions: a random walk of ≈ 1e-16·√10⁶ = 1e-13 ≪ 1e-10.
    for (material, damping) in [(dashpot as Material, 0.0), (rubber, 0.0)] {
        let s = scene(material, damping, "geometric", 10_000, 200.0);
        let rule = resolve(&s);
        let out = simulate_dsmc_with_rule(&s, &rule, &mut |_| {}).unwrap();
        let e0 = out.summary.kinetic_energy_initial;
        let e1 = out.summary.kinetic_energy_final;
        assert_eq!(out.summary.collisions, 1_000_000);
        assert!((e1 / e0 - 1.0).abs() < 1e-10, "{e0} → {e1}");
    }
}

/// Cooling per collision measured as −ln(E_K/E_0)/C_K over the first K
/// collisions of a large Maxwellian gas, against the quadrature at T0.
///
/// Noise: each collision removes (m/4)v²L; for the constant rule the CV of
/// v²(1−e²) over collisions is exactly 1 (s ~ Γ(2): ⟨s²⟩/⟨s⟩² = 3/2;
/// u = e² uniform: ⟨(1−u)²⟩/⟨1−u⟩² = 4/3; product 2 → CV 1); the rules
/// here stay below CV ≈ 1.3, so with K = 2·10⁵ collisions the relative σ
/// is ≤ 1.3/√K = 0.29%, and the 1% tolerance is ≥ 3.4σ. Using
/// ln E removes the first-order drift of T over the window (a loss ∝ T
/// gives ln T linear in C); the remaining drift, from v-dependence and the
/// a2 that builds up within C = 0.1, is below 0.1%.
fn check_cooling(material: Material, damping: f64, rule_kind: &str) {
    let n = 4_000_000;
    let s = scene(material, damping, rule_kind, n, 0.1);
    let rule = resolve(&s);
    let out = simulate_dsmc_with_rule(&s, &rule, &mut |_| {}).unwrap();
    let c = out.summary.collisions_per_particle;
    let measured =
        -(out.summary.kinetic_energy_final / out.summary.kinetic_energy_initial).ln() / c;
    let t0 = out.summary.temperature_initial;
    let theory = cooling_per_collision(
        |e, v| rule.outgoing(e, v).unwrap().velocity,
        t0,
        s.mass(),
        Resolution::default(),
    );
    assert!(
        (measured / theory - 1.0).abs() < 0.01,
        "{rule_kind}, damping {damping}: measured {measured}, quadrature {theory}"
    );
}

#[test]
fn geometric_dashpot_cools_at_the_quadrature_rate() {
    check_cooling(dashpot, 1000.0, "geometric");
}

#[test]
fn geometric_viscoelastic_cools_at_the_quadrature_rate() {
    check_cooling(rubber, 1e-4, "geometric");
}

#[test]
fn normal_only_elastic_cools_at_the_quadrature_rate() {
    // The naive rule removes energy although the law is elastic.
    check_cooling(dashpot, 0.0, "normal-only");
}
