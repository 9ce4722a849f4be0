//! Force laws: normal (Eq. 21, Eq. 24–25) and tangential (Eq. 31–33).

use super::pair::{non_negative, positive};
use crate::{Error, Result};

/// The normal force F_n between the spheres, positive = repulsive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NormalLaw {
    /// Eq. 21: F_n = k ξ − γ ṙ, with `stiffness` k (N/m) and `damping` γ (kg/s).
    LinearDashpot { stiffness: f64, damping: f64 },
    /// Eq. 24–25: F_n = ρ_el ξ^{3/2} − (3/2) A ρ_el √ξ ṙ with
    /// ρ_el = 2 Y √R_eff /(3(1 − ν²)); `young` Y (Pa), `poisson` ν,
    /// `dissipation` A (s).
    Viscoelastic {
        young: f64,
        poisson: f64,
        dissipation: f64,
    },
}

impl NormalLaw {
    /// A linear dashpot (Eq. 21); k > 0, γ ≥ 0.
    pub fn linear_dashpot(stiffness: f64, damping: f64) -> Result<NormalLaw> {
        positive("stiffness", stiffness, "N/m")?;
        non_negative("damping", damping, "kg/s")?;
        Ok(NormalLaw::LinearDashpot { stiffness, damping })
    }

    /// A viscoelastic Hertz law (Eq. 24–25); Y > 0, ν in (−1, 0.5], A ≥ 0.
    pub fn viscoelastic(young: f64, poisson: f64, dissipation: f64) -> Result<NormalLaw> {
        positive("young", young, "Pa")?;
        if !(poisson.is_finite() && poisson > -1.0 && poisson <= 0.5) {
            return Err(Error::input(format!(
                "poisson = {poisson} is out of range (allowed: -1 < poisson <= 0.5)"
            )));
        }
        non_negative("dissipation", dissipation, "s")?;
        Ok(NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        })
    }

    /// Re-check a law built by hand (the enum fields are public).
    pub fn validate(&self) -> Result<()> {
        match *self {
            NormalLaw::LinearDashpot { stiffness, damping } => {
                NormalLaw::linear_dashpot(stiffness, damping).map(|_| ())
            }
            NormalLaw::Viscoelastic {
                young,
                poisson,
                dissipation,
            } => NormalLaw::viscoelastic(young, poisson, dissipation).map(|_| ()),
        }
    }

    /// True when the law has no dissipation (γ = 0 or A = 0).
    pub fn is_elastic(&self) -> bool {
        match *self {
            NormalLaw::LinearDashpot { damping, .. } => damping == 0.0,
            NormalLaw::Viscoelastic { dissipation, .. } => dissipation == 0.0,
        }
    }
}

/// ρ_el = 2 Y √R_eff / (3 (1 − ν²)) (N/m^{3/2}), Eq. 25.
pub fn hertz_constant(young: f64, poisson: f64, r_eff: f64) -> f64 {
    2.0 * young * r_eff.sqrt() / (3.0 * (1.0 - poisson * poisson))
}

/// Which Coulomb cap limits the Cundall–Strack spring force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionCap {
    /// The usual cap |F_t| ≤ μ F_n; while sliding the spring is truncated to
    /// ζ = ±μ F_n / k_t (docs/collision-solver.md).
    Coulomb,
    /// The seed's Eq. 31 as written: |F_t| = min(k_t |ζ|, μ |m_eff r φ̇² + F_n|)
    /// with ζ the untruncated integral of Eq. 32.
    Paper,
}

/// Cundall–Strack tangential force (Eq. 31–33): `stiffness` k_t (N/m),
/// `coefficient` μ, and the cap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    pub stiffness: f64,
    pub coefficient: f64,
    pub cap: FrictionCap,
}

impl Friction {
    /// k_t > 0 (N/m), μ ≥ 0.
    pub fn new(stiffness: f64, coefficient: f64, cap: FrictionCap) -> Result<Friction> {
        positive("friction-stiffness", stiffness, "N/m")?;
        non_negative("friction-coefficient", coefficient, "")?;
        Ok(Friction {
            stiffness,
            coefficient,
            cap,
        })
    }
}

/// Accuracy and work bounds of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    /// Relative accuracy asked of every outcome (default 1e-10), in [1e-14, 1e-3].
    pub tolerance: f64,
    /// The solve stops with an error after this many steps (default 200 000).
    pub max_steps: u64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            tolerance: 1e-10,
            max_steps: 200_000,
        }
    }
}

impl SolverOptions {
    /// Options with the given tolerance, checked to lie in [1e-14, 1e-3].
    pub fn new(tolerance: f64, max_steps: u64) -> Result<SolverOptions> {
        let options = SolverOptions {
            tolerance,
            max_steps,
        };
        options.validate()?;
        Ok(options)
    }

    /// Check the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.tolerance.is_finite() && (1e-14..=1e-3).contains(&self.tolerance)) {
            return Err(Error::input(format!(
                "tolerance = {} is out of range (allowed: 1e-14 <= tolerance <= 1e-3)",
                self.tolerance
            )));
        }
        if self.max_steps == 0 {
            return Err(Error::input(
                "max-steps = 0 is out of range (allowed: >= 1)",
            ));
        }
        Ok(())
    }
}
