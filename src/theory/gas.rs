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
}
