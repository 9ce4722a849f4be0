//! Materials: the elastic constants of the seed paper's Table I.
//!
//! Values are those of Müller, Krenkel & Pöschel, PRE 85, 041306 (2012),
//! Table I (from MatWeb): Young's modulus in Pa, density in kg/m³, Poisson
//! ratio dimensionless.

use crate::contact::{NormalLaw, Pair};
use crate::{Error, Result};

/// Elastic characteristics of one material (SI units).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Material {
    /// Preset name as used on the command line.
    pub name: &'static str,
    /// Young's modulus Y (Pa).
    pub young: f64,
    /// Mass density ρ (kg/m³).
    pub density: f64,
    /// Poisson ratio ν (dimensionless).
    pub poisson: f64,
}

/// A material model of equal spheres as the solver and the rule table
/// need it: the pair (R, ρ), the normal force law, and the Table I preset
/// its values started from, if any.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedModel {
    pub pair: Pair,
    pub law: NormalLaw,
    /// The preset the values started from, if any.
    pub preset: Option<String>,
}

/// The seed's Table I, in the order of the paper.
pub const PRESETS: [Material; 6] = [
    Material {
        name: "iron",
        young: 200e9,
        density: 7870.0,
        poisson: 0.291,
    },
    Material {
        name: "copper",
        young: 110e9,
        density: 8930.0,
        poisson: 0.343,
    },
    Material {
        name: "magnesium",
        young: 44e9,
        density: 1740.0,
        poisson: 0.35,
    },
    Material {
        name: "nylon",
        young: 1e9,
        density: 1020.0,
        poisson: 0.4,
    },
    Material {
        name: "hard-silicon-rubber",
        young: 0.1e9,
        density: 2000.0,
        poisson: 0.5,
    },
    Material {
        name: "soft-silicon-rubber",
        young: 0.01e9,
        density: 2000.0,
        poisson: 0.5,
    },
];

impl Material {
    /// Look up a preset of Table I by its name (`iron`, `copper`, `magnesium`,
    /// `nylon`, `hard-silicon-rubber`, `soft-silicon-rubber`).
    pub fn preset(name: &str) -> Result<Material> {
        PRESETS
            .iter()
            .copied()
            .find(|m| m.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = PRESETS.iter().map(|m| m.name).collect();
                Error::input(format!(
                    "unknown material '{name}' (allowed: {})",
                    names.join(", ")
                ))
            })
    }
}
