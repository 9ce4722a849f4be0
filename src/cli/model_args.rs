//! The model flags shared by `collide`, `sweep` (and later `table build`):
//! force law, material, sphere sizes, friction. Turns flags into validated
//! library values; no physics here.

use edgas::contact::{Friction, FrictionCap, NormalLaw, Pair, SolverOptions};
use edgas::material::Material;
use edgas::{Error, Result};

/// Normal force law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelName {
    /// Eq. 21: F_n = k ξ − γ ṙ (flags --stiffness, --damping).
    LinearDashpot,
    /// Eq. 24–25: viscoelastic Hertz (flags --material or --young/--poisson, --dissipation).
    Viscoelastic,
}

/// Which Coulomb cap limits friction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CapName {
    /// |F_t| ≤ μ F_n, spring truncated while sliding.
    Coulomb,
    /// The seed's Eq. 31 as written: μ |m_eff r φ̇² + F_n|.
    Paper,
}

/// Force law, material and pair of spheres (SI units).
#[derive(clap::Args, Clone, Debug)]
pub struct ModelArgs {
    /// Normal force law.
    #[arg(long, value_enum)]
    pub model: Option<ModelName>,
    /// Linear dashpot stiffness k (N/m), > 0.
    #[arg(long, allow_hyphen_values = true)]
    pub stiffness: Option<f64>,
    /// Linear dashpot damping γ (kg/s), >= 0 (default 0: elastic).
    #[arg(long, allow_hyphen_values = true)]
    pub damping: Option<f64>,
    /// Material preset of the seed's Table I (iron, copper, magnesium, nylon,
    /// hard-silicon-rubber, soft-silicon-rubber): gives Young's modulus,
    /// Poisson ratio and density; explicit flags override it.
    #[arg(long)]
    pub material: Option<String>,
    /// Young's modulus Y (Pa), > 0 (viscoelastic).
    #[arg(long, allow_hyphen_values = true)]
    pub young: Option<f64>,
    /// Poisson ratio ν, in (-1, 0.5] (viscoelastic).
    #[arg(long, allow_hyphen_values = true)]
    pub poisson: Option<f64>,
    /// Dissipative constant A (s), >= 0 (viscoelastic; default 0: elastic).
    #[arg(long, allow_hyphen_values = true)]
    pub dissipation: Option<f64>,
    /// Radius of sphere 1 (m), > 0; sphere 2 is equal unless --radius2.
    #[arg(long, allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Radius of sphere 2 (m), > 0 (default: --radius).
    #[arg(long, allow_hyphen_values = true)]
    pub radius2: Option<f64>,
    /// Density of sphere 1 (kg/m^3), > 0 (default: the material's).
    #[arg(long, allow_hyphen_values = true)]
    pub density: Option<f64>,
    /// Density of sphere 2 (kg/m^3), > 0 (default: --density).
    #[arg(long, allow_hyphen_values = true)]
    pub density2: Option<f64>,
    /// Cundall–Strack tangential stiffness k_t (N/m), > 0; with
    /// --friction-coefficient adds friction (Eq. 31–33).
    #[arg(long, allow_hyphen_values = true)]
    pub friction_stiffness: Option<f64>,
    /// Friction coefficient μ, >= 0.
    #[arg(long, allow_hyphen_values = true)]
    pub friction_coefficient: Option<f64>,
    /// Coulomb cap of the friction force.
    #[arg(long, value_enum, default_value = "coulomb")]
    pub friction_cap: CapName,
}

/// Accuracy and work bounds of the solver.
#[derive(clap::Args, Clone, Debug)]
pub struct SolverArgs {
    /// Relative accuracy of every outcome, in [1e-14, 1e-3].
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Stop a collision that has not ended after this many steps, >= 1.
    #[arg(long, default_value_t = 200_000)]
    pub max_steps: u64,
}

/// A validated model: what the solver needs besides speed and eccentricity.
#[derive(Clone, Copy, Debug)]
pub struct Model {
    pub pair: Pair,
    pub law: NormalLaw,
    pub friction: Option<Friction>,
    /// Name of the law for outputs.
    pub model: ModelName,
}

fn missing(flag: &str, range: &str, model: &str) -> Error {
    Error::input(format!(
        "missing {flag} (required for --model {model}; allowed: {range})"
    ))
}

fn not_for(flag: &str, model: &str) -> Error {
    Error::input(format!("{flag} does not apply to --model {model}"))
}

impl SolverArgs {
    /// Validated solver options.
    pub fn build(&self) -> Result<SolverOptions> {
        SolverOptions::new(self.tolerance, self.max_steps)
            .map_err(|e| Error::input(format!("--{e}")))
    }
}

impl ModelArgs {
    /// Check every flag and build the model; errors name the flag and range.
    pub fn build(&self) -> Result<Model> {
        let model = self.model.ok_or_else(|| {
            Error::input("missing --model (allowed: linear-dashpot, viscoelastic)")
        })?;
        let material = match &self.material {
            Some(name) => {
                Some(Material::preset(name).map_err(|e| Error::input(format!("--material: {e}")))?)
            }
            None => None,
        };
        let flag = |e: Error| Error::input(format!("--{e}"));
        let law = match model {
            ModelName::LinearDashpot => {
                let name = "linear-dashpot";
                for (set, flag) in [
                    (self.young.is_some(), "--young"),
                    (self.poisson.is_some(), "--poisson"),
                    (self.dissipation.is_some(), "--dissipation"),
                ] {
                    if set {
                        return Err(not_for(flag, name));
                    }
                }
                let k = self
                    .stiffness
                    .ok_or_else(|| missing("--stiffness", "finite, > 0 N/m", name))?;
                NormalLaw::linear_dashpot(k, self.damping.unwrap_or(0.0)).map_err(flag)?
            }
            ModelName::Viscoelastic => {
                let name = "viscoelastic";
                for (set, flag) in [
                    (self.stiffness.is_some(), "--stiffness"),
                    (self.damping.is_some(), "--damping"),
                ] {
                    if set {
                        return Err(not_for(flag, name));
                    }
                }
                let young = self
                    .young
                    .or(material.map(|m| m.young))
                    .ok_or_else(|| missing("--young (or --material)", "finite, > 0 Pa", name))?;
                let poisson = self
                    .poisson
                    .or(material.map(|m| m.poisson))
                    .ok_or_else(|| {
                        missing("--poisson (or --material)", "-1 < poisson <= 0.5", name)
                    })?;
                NormalLaw::viscoelastic(young, poisson, self.dissipation.unwrap_or(0.0))
                    .map_err(flag)?
            }
        };
        let model_name = match model {
            ModelName::LinearDashpot => "linear-dashpot",
            ModelName::Viscoelastic => "viscoelastic",
        };
        let radius = self
            .radius
            .ok_or_else(|| missing("--radius", "finite, > 0 m", model_name))?;
        let density = self
            .density
            .or(material.map(|m| m.density))
            .ok_or_else(|| {
                missing(
                    "--density (or --material)",
                    "finite, > 0 kg/m^3",
                    model_name,
                )
            })?;
        let pair = Pair::new(
            radius,
            self.radius2.unwrap_or(radius),
            density,
            self.density2.unwrap_or(density),
        )
        .map_err(flag)?;
        let friction = match (self.friction_stiffness, self.friction_coefficient) {
            (None, None) => None,
            (Some(kt), Some(mu)) => {
                let cap = match self.friction_cap {
                    CapName::Coulomb => FrictionCap::Coulomb,
                    CapName::Paper => FrictionCap::Paper,
                };
                Some(Friction::new(kt, mu, cap).map_err(flag)?)
            }
            (Some(_), None) => {
                return Err(Error::input(
                    "missing --friction-coefficient (required with --friction-stiffness; allowed: finite, >= 0)",
                ));
            }
            (None, Some(_)) => {
                return Err(Error::input(
                    "missing --friction-stiffness (required with --friction-coefficient; allowed: finite, > 0 N/m)",
                ));
            }
        };
        Ok(Model {
            pair,
            law,
            friction,
            model,
        })
    }
}
