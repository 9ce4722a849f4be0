//! The two colliding spheres and the derived constants of their relative motion.

use crate::{Error, Result};
use std::f64::consts::PI;

/// Two spheres: radii (m) and mass densities (kg/m³), with the derived
/// quantities of docs/architecture.md (masses, m_eff, R_eff, l = R1 + R2, moments of
/// inertia of solid spheres I_i = 2 m_i R_i²/5, Eq. 28).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    pub radius1: f64,
    pub radius2: f64,
    pub density1: f64,
    pub density2: f64,
    /// Masses m_i = 4π ρ_i R_i³/3 (kg).
    pub mass1: f64,
    pub mass2: f64,
    /// m_eff = m1 m2/(m1 + m2) (kg), Eq. 4.
    pub m_eff: f64,
    /// R_eff = R1 R2/(R1 + R2) (m), Eq. 25.
    pub r_eff: f64,
    /// l = R1 + R2 (m), the separation at first contact.
    pub l: f64,
    /// Moments of inertia I_i = 2 m_i R_i²/5 (kg m²).
    pub inertia1: f64,
    pub inertia2: f64,
}

/// Check that `value` is finite and strictly positive; the error names `what`.
pub(crate) fn positive(what: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::input(format!(
            "{what} = {value} is out of range (allowed: finite, > 0 {unit})"
        )))
    }
}

/// Check that `value` is finite and ≥ 0; the error names `what`.
pub(crate) fn non_negative(what: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::input(format!(
            "{what} = {value} is out of range (allowed: finite, >= 0 {unit})"
        )))
    }
}

impl Pair {
    /// Two spheres of radii `radius1`, `radius2` (m) and densities
    /// `density1`, `density2` (kg/m³); every value finite and > 0.
    pub fn new(radius1: f64, radius2: f64, density1: f64, density2: f64) -> Result<Pair> {
        positive("radius", radius1, "m")?;
        positive("radius2", radius2, "m")?;
        positive("density", density1, "kg/m^3")?;
        positive("density2", density2, "kg/m^3")?;
        let mass1 = 4.0 / 3.0 * PI * density1 * radius1.powi(3);
        let mass2 = 4.0 / 3.0 * PI * density2 * radius2.powi(3);
        Ok(Pair {
            radius1,
            radius2,
            density1,
            density2,
            mass1,
            mass2,
            m_eff: mass1 * mass2 / (mass1 + mass2),
            r_eff: radius1 * radius2 / (radius1 + radius2),
            l: radius1 + radius2,
            inertia1: 0.4 * mass1 * radius1 * radius1,
            inertia2: 0.4 * mass2 * radius2 * radius2,
        })
    }

    /// Two equal spheres of radius `radius` (m) and density `density` (kg/m³).
    pub fn equal(radius: f64, density: f64) -> Result<Pair> {
        Pair::new(radius, radius, density, density)
    }
}
