//! The `[material]` and `[species]` sections of a scenario file, resolved to
//! a [`Pair`] and a [`NormalLaw`] ([`ResolvedModel`], the plain numbers the
//! rule layer takes). Also read on their own by `edgas table build
//! --scenario`. Keys (SI units): `model` (`linear-dashpot` |
//! `viscoelastic`), `stiffness` k (N/m), `damping` γ (kg/s), `young` Y (Pa),
//! `poisson` ν, `dissipation` A (s), `preset` (a material of the seed's
//! Table I: gives Y, ν and the density); `[species]`: `radius` (m),
//! `density` (kg/m³). Explicit keys override the preset's values.

use crate::contact::{NormalLaw, Pair};
use crate::material::{Material, ResolvedModel};
use crate::{Error, Result};
use std::path::Path;

/// The normal force law named in `[material] model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Eq. 21.
    LinearDashpot,
    /// Eq. 24–25.
    Viscoelastic,
}

/// `[material]`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub model: Option<ModelKind>,
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
    pub young: Option<f64>,
    pub poisson: Option<f64>,
    pub dissipation: Option<f64>,
    pub preset: Option<String>,
}

/// `[species]`: one species of equal spheres.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesSpec {
    pub radius: Option<f64>,
    pub density: Option<f64>,
}

fn missing(key: &str, range: &str, model: &str) -> Error {
    Error::input(format!(
        "missing {key} (required for model = \"{model}\"; allowed: {range})"
    ))
}

impl MaterialSpec {
    /// Resolve with `species`; errors name the section and key and the
    /// allowed range. Explicit keys override the preset's values.
    pub fn resolve(&self, species: &SpeciesSpec) -> Result<ResolvedModel> {
        let model = self.model.ok_or_else(|| {
            Error::input("missing [material] model (allowed: \"linear-dashpot\", \"viscoelastic\")")
        })?;
        let preset = match &self.preset {
            Some(name) => Some(
                Material::preset(name)
                    .map_err(|e| Error::input(format!("[material] preset: {e}")))?,
            ),
            None => None,
        };
        let key = |e: Error| Error::input(format!("[material] {e}"));
        let law = match model {
            ModelKind::LinearDashpot => {
                let name = "linear-dashpot";
                for (set, k) in [
                    (self.young.is_some(), "young"),
                    (self.poisson.is_some(), "poisson"),
                    (self.dissipation.is_some(), "dissipation"),
                    (self.preset.is_some(), "preset"),
                ] {
                    if set {
                        return Err(Error::input(format!(
                            "[material] {k} does not apply to model = \"{name}\""
                        )));
                    }
                }
                let k = self
                    .stiffness
                    .ok_or_else(|| missing("[material] stiffness", "finite, > 0 N/m", name))?;
                NormalLaw::linear_dashpot(k, self.damping.unwrap_or(0.0)).map_err(key)?
            }
            ModelKind::Viscoelastic => {
                let name = "viscoelastic";
                for (set, k) in [
                    (self.stiffness.is_some(), "stiffness"),
                    (self.damping.is_some(), "damping"),
                ] {
                    if set {
                        return Err(Error::input(format!(
                            "[material] {k} does not apply to model = \"{name}\""
                        )));
                    }
                }
                let young = self.young.or(preset.map(|m| m.young)).ok_or_else(|| {
                    missing("[material] young (or preset)", "finite, > 0 Pa", name)
                })?;
                let poisson = self.poisson.or(preset.map(|m| m.poisson)).ok_or_else(|| {
                    missing(
                        "[material] poisson (or preset)",
                        "-1 < poisson <= 0.5",
                        name,
                    )
                })?;
                NormalLaw::viscoelastic(young, poisson, self.dissipation.unwrap_or(0.0))
                    .map_err(key)?
            }
        };
        let radius = species
            .radius
            .ok_or_else(|| Error::input("missing [species] radius (allowed: finite, > 0 m)"))?;
        let density = species
            .density
            .or(preset.map(|m| m.density))
            .ok_or_else(|| {
                Error::input(
                    "missing [species] density (or [material] preset; allowed: finite, > 0 kg/m^3)",
                )
            })?;
        let pair =
            Pair::equal(radius, density).map_err(|e| Error::input(format!("[species] {e}")))?;
        Ok(ResolvedModel {
            pair,
            law,
            preset: self.preset.clone(),
        })
    }
}

/// The two sections of a scenario file; every other section is ignored here.
#[derive(serde::Deserialize)]
struct Sections {
    material: Option<MaterialSpec>,
    species: Option<SpeciesSpec>,
}

/// Read `[material]` and `[species]` from the scenario file `path` and
/// resolve them. Errors name the file (and, for syntax and unknown keys,
/// the line, column and key).
pub fn from_scenario_file(path: &Path) -> Result<ResolvedModel> {
    let name = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("cannot read scenario {name}: {e}")))?;
    let sections: Sections =
        toml::from_str(&text).map_err(|e| Error::input(format!("scenario {name}: {e}")))?;
    let material = sections
        .material
        .ok_or_else(|| Error::input(format!("scenario {name}: missing section [material]")))?;
    let species = sections
        .species
        .ok_or_else(|| Error::input(format!("scenario {name}: missing section [species]")))?;
    material
        .resolve(&species)
        .map_err(|e| Error::input(format!("scenario {name}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ResolvedModel> {
        let sections: Sections = toml::from_str(text).map_err(|e| Error::input(e.to_string()))?;
        sections
            .material
            .unwrap_or_default()
            .resolve(&sections.species.unwrap_or_default())
    }

    #[test]
    fn preset_values_with_explicit_overrides() {
        // Reference: the seed's Table I, iron: Y = 200 GPa, ν = 0.291, ρ = 7870 kg/m³.
        let r = parse("[material]\nmodel = \"viscoelastic\"\npreset = \"iron\"\npoisson = 0.3\n[species]\nradius = 0.05\n")
            .unwrap();
        assert_eq!(
            r.law,
            NormalLaw::Viscoelastic {
                young: 200e9,
                poisson: 0.3,
                dissipation: 0.0
            }
        );
        assert_eq!((r.pair.radius1, r.pair.density1), (0.05, 7870.0));
        assert_eq!(r.preset.as_deref(), Some("iron"));
        let r = parse("[material]\nmodel = \"viscoelastic\"\npreset = \"iron\"\n[species]\nradius = 0.05\ndensity = 1000\n")
            .unwrap();
        assert_eq!(r.pair.density1, 1000.0);
    }

    #[test]
    fn bad_sections_name_the_key() {
        for (text, phrase) in [
            (
                "[material]\nmodel = \"hookean\"\n[species]\nradius = 0.1\n",
                "hookean",
            ),
            (
                "[material]\nmodel = \"linear-dashpot\"\nstiffness = 1e5\nyoung = 1e9\n[species]\nradius = 0.1\ndensity = 1\n",
                "young",
            ),
            (
                "[material]\nmodel = \"linear-dashpot\"\nstiffness = -1\n[species]\nradius = 0.1\ndensity = 1\n",
                "stiffness",
            ),
            (
                "[material]\nmodel = \"linear-dashpot\"\nstiffness = 1e5\n[species]\ndensity = 1\n",
                "[species] radius",
            ),
            (
                "[material]\nmodel = \"viscoelastic\"\nyoung = 1e9\npoisson = 0.3\n[species]\nradius = 0.1\n",
                "density",
            ),
            (
                "[material]\nmodel = \"viscoelastic\"\npreset = \"cheese\"\n[species]\nradius = 0.1\n",
                "cheese",
            ),
            (
                "[material]\nstiffness = 1e5\n[species]\nradius = 0.1\n",
                "model",
            ),
        ] {
            let err = parse(text).expect_err(text).to_string();
            assert!(err.contains(phrase), "{text}: {err}");
        }
    }
}
