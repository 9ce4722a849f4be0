//! Friction (Cundall–Strack, Eq. 31–33) with the contact-point lever arm
//! R_i − ξ/2: conservation of total angular momentum, and the paper's
//! Eq. 30 limit of a rolling dumbbell.

mod support;

use edgas::contact::{Friction, FrictionCap, NormalLaw, Outcome, Pair, SolverOptions, solve};
use edgas::material::Material;

/// Total angular momentum after the contact over the initial m_eff v e l.
/// Orbit: m_eff r′ (g′·e_φ′), with r′ = separation·l and g′ from its (n0, t0)
/// components rotated by φ′; spins: I_i ω_i (ω along ê_L).
fn angular_momentum_ratio(pair: &Pair, out: &Outcome, v: f64, e: f64) -> f64 {
    let (s, c) = out.rotation.sin_cos();
    let g_phi = v * (-out.out_normal * s + out.out_tangential * c);
    let orbit = pair.m_eff * out.separation * pair.l * g_phi;
    let spins = pair.inertia1 * out.spin1 + pair.inertia2 * out.spin2;
    (orbit + spins) / (pair.m_eff * v * e * pair.l)
}

#[test]
fn total_angular_momentum_is_conserved_with_the_contact_point_arm() {
    // Reference: conservation of total angular momentum (the torque on the
    // pair's orbit, r F_t, equals minus the sum of the spin torques
    // (R1 − ξ/2 + R2 − ξ/2) F_t exactly). Cases with sticking and sliding,
    // both caps, both laws, damped, unequal spheres.
    let rubber = Material::preset("soft-silicon-rubber").unwrap();
    let laws = [
        (support::fig4_pair(), support::fig4_law(0.0)),
        (support::fig4_pair(), support::fig4_law(1000.0)),
        (
            Pair::new(0.1, 0.03, 1140.0, 3000.0).unwrap(),
            NormalLaw::linear_dashpot(5e4, 100.0).unwrap(),
        ),
        (
            Pair::equal(0.1, rubber.density).unwrap(),
            NormalLaw::viscoelastic(rubber.young, rubber.poisson, 1e-4).unwrap(),
        ),
        (
            Pair::equal(0.1, rubber.density).unwrap(),
            NormalLaw::viscoelastic(rubber.young, rubber.poisson, 0.0).unwrap(),
        ),
    ];
    let mut switched = 0;
    for (pair, law) in laws {
        for cap in [FrictionCap::Coulomb, FrictionCap::Paper] {
            for mu in [0.05, 0.3, 1e8] {
                let friction = Friction::new(1e5, mu, cap).unwrap();
                for e in [0.2, 0.6, 0.9, 0.99] {
                    let out = solve(
                        &pair,
                        &law,
                        Some(&friction),
                        10.0,
                        e,
                        &SolverOptions::default(),
                    )
                    .unwrap();
                    let ratio = angular_momentum_ratio(&pair, &out, 10.0, e);
                    assert!(
                        (ratio - 1.0).abs() < 1e-10,
                        "{law:?} {cap:?} μ={mu} e={e}: L ratio {ratio}"
                    );
                    // Spins are generated in the sense of the orbit (ê_L).
                    assert!(out.spin1 > 0.0 && out.spin2 > 0.0);
                    switched += (out.friction_switches > 0) as u32;
                }
            }
        }
    }
    assert!(
        switched > 20,
        "too few cases with a stick/slip switch: {switched}"
    );
}

#[test]
fn sticking_friction_slows_the_rotation_as_eq_30_predicts() {
    // Seed Eq. 30: a dumbbell of two equal spheres rolling without sliding
    // has I_fric/I_smooth = 14/10, so φ′_fric ≈ (10/14) φ′_smooth when the
    // contact is short and the spring stiff (here k_t = 100 k, μ = 1e8,
    // small rotation at v = 0.1 m/s). The estimate neglects the spring's
    // loading phase, so agreement to 2% is what it supports.
    let (pair, law) = support::fig4_elastic();
    let friction = Friction::new(1.5e7, 1e8, FrictionCap::Coulomb).unwrap();
    let smooth = solve(&pair, &law, None, 0.1, 0.5, &SolverOptions::default()).unwrap();
    let rough = solve(
        &pair,
        &law,
        Some(&friction),
        0.1,
        0.5,
        &SolverOptions::default(),
    )
    .unwrap();
    let ratio = rough.rotation / smooth.rotation;
    assert!((ratio - 10.0 / 14.0).abs() < 0.02, "φ′ ratio {ratio}");
    // Sticking throughout except the very end, where the Coulomb cap μ F_n
    // vanishes with F_n: exactly one stick → slip switch.
    assert_eq!(rough.friction_switches, 1);
}

#[test]
fn energy_left_in_the_spring_is_reported_and_lost() {
    // With the paper's cap and μ = 1e8 (Fig. 10) the spring is never capped
    // and holds energy when the contact ends; with the Coulomb cap it is
    // emptied by F_n → 0. Energy bookkeeping (elastic normal law):
    // translational + rotational + spring = initial, to the tolerance.
    let (pair, law) = support::fig4_elastic();
    let v = 10.0;
    for (cap, expect_spring) in [(FrictionCap::Paper, true), (FrictionCap::Coulomb, false)] {
        let friction = Friction::new(1e5, if expect_spring { 1e8 } else { 0.3 }, cap).unwrap();
        let out = solve(
            &pair,
            &law,
            Some(&friction),
            v,
            0.7,
            &SolverOptions::default(),
        )
        .unwrap();
        let rot = 0.5 * (pair.inertia1 * out.spin1.powi(2) + pair.inertia2 * out.spin2.powi(2))
            / (0.5 * pair.m_eff * v * v);
        if expect_spring {
            assert!(out.spring_energy_fraction > 1e-4);
            // No sliding, elastic law: nothing else dissipates.
            assert!((out.energy_ratio + rot + out.spring_energy_fraction - 1.0).abs() < 1e-9);
        } else {
            assert!(out.spring_energy_fraction < 1e-20);
            assert!(out.energy_ratio + rot < 1.0);
        }
    }
}
