//! Kinetic theory of a gas of equal smooth hard spheres (diameter σ, mass m,
//! number density n, packing fraction φ = π n σ³ / 6, granular temperature
//! T = m⟨v²⟩/3 in J). Plain numbers in, SI out.

use std::f64::consts::PI;

/// Packing fraction φ = π n σ³ / 6 of `particles` spheres of diameter
/// `sigma` (m) in a cube of edge `box_edge` (m).
pub fn packing_fraction(particles: usize, sigma: f64, box_edge: f64) -> f64 {
    PI * particles as f64 * sigma.powi(3) / (6.0 * box_edge.powi(3))
}

/// Pair correlation at contact, Carnahan–Starling: g2 = (1 − φ/2)/(1 − φ)³.
pub fn carnahan_starling_g2(phi: f64) -> f64 {
    (1.0 - 0.5 * phi) / (1.0 - phi).powi(3)
}

/// Compressibility factor p/(n T) = 1 + 4 φ g2 (Carnahan–Starling equation
/// of state, through the hard-sphere virial theorem).
pub fn carnahan_starling_compressibility(phi: f64) -> f64 {
    1.0 + 4.0 * phi * carnahan_starling_g2(phi)
}

/// Enskog collision frequency per particle, 1/s:
/// ν = 4 √π g2 n σ² √(T/m), with `g2` the pair correlation at contact.
pub fn enskog_collision_frequency(
    g2: f64,
    number_density: f64,
    sigma: f64,
    temperature: f64,
    mass: f64,
) -> f64 {
    4.0 * PI.sqrt() * g2 * number_density * sigma * sigma * (temperature / mass).sqrt()
}

/// Sonine coefficient a2 of the homogeneous cooling state in the
/// van Noije–Ernst approximation (Granular Matter 1, 57 (1998)):
/// a2 = 16 (1 − ε)(1 − 2ε²) / (81 − 17ε + 30 ε² (1 − ε)).
pub fn van_noije_ernst_a2(restitution: f64) -> f64 {
    let e = restitution;
    16.0 * (1.0 - e) * (1.0 - 2.0 * e * e) / (81.0 - 17.0 * e + 30.0 * e * e * (1.0 - e))
}

/// Haff's law per collision: d ln T / dC (C = collisions per particle)
/// = −(1 − ε²)(1 + 3a2/16) / (3 (1 − a2/16)).
pub fn log_temperature_per_collision(restitution: f64, a2: f64) -> f64 {
    -(1.0 - restitution * restitution) * (1.0 + 3.0 * a2 / 16.0) / (3.0 * (1.0 - a2 / 16.0))
}

/// Sonine-corrected cooling rate ζ0 = (1 − ε²)/3 · ν(T0) · (1 + 3a2/16), 1/s,
/// with ν(T0) the collision frequency per particle at T0.
pub fn cooling_rate(restitution: f64, a2: f64, collision_frequency: f64) -> f64 {
    (1.0 - restitution * restitution) / 3.0 * collision_frequency * (1.0 + 3.0 * a2 / 16.0)
}

/// Haff's law: T(t) = T0 / (1 + t/τ_H)², τ_H = 2/ζ0.
pub fn haff_temperature(t: f64, temperature_initial: f64, haff_time: f64) -> f64 {
    temperature_initial / (1.0 + t / haff_time).powi(2)
}

/// Simulated time (s) at which a cooling gas reaches `collisions_per_particle`
/// collisions per particle by Haff's law per collision (d ln T / dC = −λ,
/// λ from [`log_temperature_per_collision`]) with ν = ν0 √(T/T0):
/// t(C) = 2 (e^{λC/2} − 1) / (λ ν0), and C/ν0 for λ = 0 (elastic).
/// `collision_frequency` = ν0 (1/s) at the start. An estimate of a run's
/// duration: the TC model and clustering make the real run longer.
pub fn haff_time_of_collisions(
    collisions_per_particle: f64,
    restitution: f64,
    a2: f64,
    collision_frequency: f64,
) -> f64 {
    let lambda = -log_temperature_per_collision(restitution, a2);
    if lambda * collisions_per_particle < 1e-12 {
        return collisions_per_particle / collision_frequency;
    }
    2.0 * (0.5 * lambda * collisions_per_particle).exp_m1() / (lambda * collision_frequency)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_values() {
        // g2(0) = 1 and g2(1/2) = (3/4)/(1/8) = 6, by hand.
        assert_eq!(carnahan_starling_g2(0.0), 1.0);
        assert!((carnahan_starling_g2(0.5) - 6.0).abs() < 1e-14);
        // a2 vanishes for elastic spheres and at ε = 1/√2 (factor 1 − 2ε²).
        assert_eq!(van_noije_ernst_a2(1.0), 0.0);
        assert!(van_noije_ernst_a2(0.5f64.sqrt()).abs() < 1e-15);
        // ε = 0: a2 = 16/81.
        assert!((van_noije_ernst_a2(0.0) - 16.0 / 81.0).abs() < 1e-15);
        // φ of one sphere of diameter 1 in a unit cube: π/6.
        assert!((packing_fraction(1, 1.0, 1.0) - PI / 6.0).abs() < 1e-15);
    }

    #[test]
    fn haff_time_inverts_the_collision_count() {
        // Elastic: C = ν0 t exactly.
        assert_eq!(haff_time_of_collisions(10.0, 1.0, 0.0, 2.0), 5.0);
        // Inelastic: integrate dC/dt = ν0 √(T/T0) = ν0 e^{−λC/2} by the
        // midpoint rule in C (dt = e^{λC/2} dC / ν0), independent of the
        // closed form; 10^5 steps give a relative error ~1e-10.
        let (c_end, eps, nu0) = (50.0, 0.9, 3.0);
        let a2 = van_noije_ernst_a2(eps);
        let lambda = -log_temperature_per_collision(eps, a2);
        let steps = 100_000;
        let h = c_end / steps as f64;
        let t: f64 = (0..steps)
            .map(|k| (0.5 * lambda * (k as f64 + 0.5) * h).exp() * h / nu0)
            .sum();
        let estimate = haff_time_of_collisions(c_end, eps, a2, nu0);
        assert!((estimate - t).abs() < 1e-8 * t, "{estimate} vs {t}");
    }
}
