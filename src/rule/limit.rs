//! Law-dependent scales and the physical v → 0 limits.
//!
//! - Linear dashpot (Eq. 21): in units of √(m_eff/k) and l the collision
//!   depends on v only through V = v √(m_eff/k)/l (exact scaling). As V → 0 at
//!   fixed e < 1 the overlap is ≪ l, the normal motion is the central 1-D
//!   dashpot at normal speed c v, and the tangential motion is untouched:
//!   φ* → 0, ε* = ε_n → ε_central (Schwager & Pöschel 2007, independent of v),
//!   τ* → τ_central + γ/k (the free flight from ξ_end = γ ξ̇/k back to l).
//! - Viscoelastic Hertz (Eq. 24–25): as v → 0 the dissipation vanishes
//!   (1 − ε ∝ v^{1/5}) and the collision becomes the elastic specular rule:
//!   φ* → 0, ε* = ε_n → 1, τ* → τ_Hertz(c v) = C (m_eff/ρ_el)^{2/5} (c v)^{−1/5}.
//!   The approach is slow when A > 0: the error of this limit at VMIN is
//!   measured at build time and stored in the table.
//!
//! Both limits are not uniform at grazing incidence (c ≲ s(v)), where the
//! true ε* → 1 and φ* → 2c; there the error of g* is of order c ≲ s(v).

use crate::contact::{NormalLaw, Pair, hertz_constant};
use crate::theory::collision::{dashpot_central, hertz_time_constant};

/// Constants of one force law that the lookup needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawScales {
    /// τ_s = π √(m_eff/k) (Eq. 22); grazing scale s(v) = v √(m_eff/k)/l.
    Dashpot {
        time: f64,
        grazing_per_speed: f64,
        eps_central: f64,
        release_central: f64,
    },
    /// τ_s(v) = C (m_eff/ρ_el)^{2/5} v^{−1/5} (elastic Hertz time);
    /// s(v) = (v τ_s(v)/l)^{5/6}.
    Hertz { time_coefficient: f64, l: f64 },
}

impl LawScales {
    /// Scales of `law` for `pair`.
    pub fn new(pair: &Pair, law: &NormalLaw) -> LawScales {
        let m = pair.m_eff;
        match *law {
            NormalLaw::LinearDashpot { stiffness, damping } => {
                let unit = (m / stiffness).sqrt();
                let central = dashpot_central(m, stiffness, damping);
                LawScales::Dashpot {
                    time: std::f64::consts::PI * unit,
                    grazing_per_speed: unit / pair.l,
                    eps_central: central.restitution,
                    release_central: central.contact_time + damping / stiffness,
                }
            }
            NormalLaw::Viscoelastic { young, poisson, .. } => {
                let rho = hertz_constant(young, poisson, pair.r_eff);
                LawScales::Hertz {
                    time_coefficient: hertz_time_constant() * (m / rho).powf(0.4),
                    l: pair.l,
                }
            }
        }
    }

    /// τ_s(v) (s) from ln v.
    #[inline]
    pub fn time_scale(&self, ln_speed: f64) -> f64 {
        match *self {
            LawScales::Dashpot { time, .. } => time,
            LawScales::Hertz {
                time_coefficient, ..
            } => time_coefficient * (-0.2 * ln_speed).exp(),
        }
    }

    /// The grazing angle s(v) (dimensionless) below which the centrifugal
    /// term dominates the contact: c ≈ v τ(c v)/l.
    pub fn grazing_scale(&self, speed: f64) -> f64 {
        match *self {
            LawScales::Dashpot {
                grazing_per_speed, ..
            } => grazing_per_speed * speed,
            LawScales::Hertz { l, .. } => (speed * self.time_scale(speed.ln()) / l).powf(5.0 / 6.0),
        }
    }

    /// The v → 0 limit at eccentricity e (c = √(1−e²)) and speed v:
    /// (ε*, τ* in s, ε_n); φ* = 0.
    pub fn low_speed_limit(&self, c: f64, speed: f64) -> (f64, f64, f64) {
        match *self {
            LawScales::Dashpot {
                eps_central,
                release_central,
                ..
            } => (eps_central, release_central, eps_central),
            LawScales::Hertz {
                time_coefficient, ..
            } => (1.0, time_coefficient * (c * speed).powf(-0.2), 1.0),
        }
    }
}
