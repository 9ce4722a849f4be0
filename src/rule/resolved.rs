//! Run-ready collision rules shared by the event engine and DSMC
//! (docs/geometric-rule.md).
//!
//! [`RuleSpec`] is what a scenario's `[rule]` section says; [`resolve`]
//! turns it, with the material, into a [`ResolvedRule`] (tables loaded or
//! built, curves tabulated); [`ResolvedRule::outgoing`] is the pure
//! per-collision map in the collision frame (n0, t0) of docs/architecture.md: the
//! incoming relative velocity is g/v = (−√(1−e²), e).

use std::path::PathBuf;
use std::sync::Arc;

use super::cache::{self, TableCache};
use super::central::CentralRestitution;
use super::table::{Lookup, RuleTable};
use crate::contact::{NormalLaw, Pair, SolverOptions, solve};
use crate::material::ResolvedModel;
use crate::{Error, Result};

/// Where a table-based rule gets its table.
#[derive(Clone, Debug, PartialEq)]
pub enum TableSource {
    /// Build (or reuse from the cache) a table covering the run's speeds,
    /// to this target max error of g*/v.
    Auto { max_error: f64 },
    /// Load this file and check it matches the material and species.
    File(PathBuf),
}

/// `[rule]` as written, validated for ranges but not resolved.
#[derive(Clone, Debug, PartialEq)]
pub enum RuleSpec {
    /// ε constant; `from_central`: ε was given as "central" and is the
    /// central restitution at normal speed 2√(T0/m).
    Constant {
        restitution: f64,
        tc: f64,
        from_central: bool,
    },
    /// ε(v_n) of a central collision at each collision's normal speed.
    Central { tc: f64 },
    /// The exact isolated-collision map from a table (docs/geometric-rule.md).
    Geometric { table: TableSource },
    /// ε_n^HS(e, v) on the normal component only (DSMC only).
    NormalOnly { table: TableSource },
}

impl RuleSpec {
    /// The `[rule] kind` name.
    pub fn kind(&self) -> &'static str {
        match self {
            RuleSpec::Constant { .. } => "constant",
            RuleSpec::Central { .. } => "central",
            RuleSpec::Geometric { .. } => "geometric",
            RuleSpec::NormalOnly { .. } => "normal-only",
        }
    }

    /// Whether the rule needs `[material]`.
    pub fn needs_material(&self) -> bool {
        !matches!(
            self,
            RuleSpec::Constant {
                from_central: false,
                ..
            }
        )
    }
}

/// What a table rule does outside the table: the direct solver.
#[derive(Clone, Debug, PartialEq)]
pub struct Fallback {
    pub pair: Pair,
    pub law: NormalLaw,
    pub options: SolverOptions,
    /// Below VMIN: true = the table's v → 0 limit, false = the solver (the
    /// limit's stored error at VMIN exceeds [`LIMIT_ERROR_ACCEPTED`]).
    pub use_low_speed_limit: bool,
}

/// Largest stored error at VMIN for which the low-speed limit is used below
/// VMIN instead of the solver. The dashpot limit is exact up to grazing
/// terms; the viscoelastic one (ε → 1) is off by 1 − ε(VMIN) ~ v^{1/5}.
pub const LIMIT_ERROR_ACCEPTED: f64 = 1e-6;

/// A collision rule ready to run.
#[derive(Clone, Debug)]
pub enum ResolvedRule {
    Constant {
        restitution: f64,
        tc: f64,
    },
    Central {
        curve: Arc<CentralRestitution>,
        tc: f64,
    },
    Geometric {
        table: Arc<RuleTable>,
        fallback: Fallback,
    },
    NormalOnly {
        table: Arc<RuleTable>,
        fallback: Fallback,
    },
}

/// The outgoing state of one collision in the frame (n0, t0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuleOutcome {
    /// g′/v along (n0, t0).
    pub velocity: [f64; 2],
    /// n* along (n0, t0); (1, 0) for instantaneous rules.
    pub release_normal: [f64; 2],
    /// τ* (s); 0 for instantaneous rules.
    pub release_time: f64,
    /// The table did not cover (e, v): the solver was called.
    pub table_miss: bool,
}

impl RuleOutcome {
    /// The instantaneous rule with normal restitution ε along n0.
    #[inline(always)]
    pub fn instantaneous(eps: f64, e: f64, c: f64) -> RuleOutcome {
        RuleOutcome {
            velocity: [eps * c, e],
            release_normal: [1.0, 0.0],
            release_time: 0.0,
            table_miss: false,
        }
    }
}

impl ResolvedRule {
    /// The `[rule] kind` name.
    pub fn kind(&self) -> &'static str {
        match self {
            ResolvedRule::Constant { .. } => "constant",
            ResolvedRule::Central { .. } => "central",
            ResolvedRule::Geometric { .. } => "geometric",
            ResolvedRule::NormalOnly { .. } => "normal-only",
        }
    }

    /// The rule at eccentricity e ∈ [0, 1) and impact speed v > 0 (m/s),
    /// ignoring the TC model (which needs collision history). Errors only
    /// when a fallback solver call fails (internal).
    pub fn outgoing(&self, e: f64, v: f64) -> Result<RuleOutcome> {
        let c = (1.0 - e * e).sqrt();
        match self {
            ResolvedRule::Constant { restitution, .. } => {
                Ok(RuleOutcome::instantaneous(*restitution, e, c))
            }
            ResolvedRule::Central { curve, .. } => {
                Ok(RuleOutcome::instantaneous(curve.at(v * c)?, e, c))
            }
            ResolvedRule::Geometric { table, fallback } => geometric(table, fallback, e, v),
            ResolvedRule::NormalOnly { table, fallback } => {
                // ε_n^HS √(1−e²) = g*·n0/v (Eq. 1): the normal component of the
                // geometric map, the tangential one left unchanged.
                let g = geometric(table, fallback, e, v)?;
                Ok(RuleOutcome {
                    velocity: [g.velocity[0], e],
                    release_normal: [1.0, 0.0],
                    release_time: 0.0,
                    table_miss: g.table_miss,
                })
            }
        }
    }

    /// The table, for table rules.
    pub fn table(&self) -> Option<&Arc<RuleTable>> {
        match self {
            ResolvedRule::Geometric { table, .. } | ResolvedRule::NormalOnly { table, .. } => {
                Some(table)
            }
            _ => None,
        }
    }
}

/// The geometric map: table, low-speed limit or solver.
#[inline]
pub fn geometric(table: &RuleTable, fallback: &Fallback, e: f64, v: f64) -> Result<RuleOutcome> {
    let hit = |c: super::Collision| RuleOutcome {
        velocity: c.velocity,
        release_normal: c.release_normal,
        release_time: c.release_time,
        table_miss: false,
    };
    match table.lookup(e, v) {
        Lookup::Table(c) => Ok(hit(c)),
        Lookup::LowSpeedLimit(c) if fallback.use_low_speed_limit => Ok(hit(c)),
        Lookup::LowSpeedLimit(_) | Lookup::OutOfRange => solve_outcome(fallback, e, v),
    }
}

/// One direct solver call as a [`RuleOutcome`] (counted as a table miss).
pub fn solve_outcome(fallback: &Fallback, e: f64, v: f64) -> Result<RuleOutcome> {
    let o = solve(&fallback.pair, &fallback.law, None, v, e, &fallback.options).map_err(|err| {
        Error::internal(format!(
            "direct solver call outside the table (e = {e}, v = {v} m/s): {err}"
        ))
    })?;
    let (s, c) = o.release_rotation.sin_cos();
    Ok(RuleOutcome {
        velocity: [o.out_normal, o.out_tangential],
        release_normal: [c, s],
        release_time: o.release_time,
        table_miss: true,
    })
}

/// The plain numbers a rule needs from the scene.
#[derive(Clone)]
pub struct RuleContext<'a> {
    /// the material, when the scenario has `[material]`.
    pub model: Option<&'a ResolvedModel>,
    /// initial temperature T0 (J) and particle mass m (kg).
    pub temperature: f64,
    pub mass: f64,
    pub cache: &'a TableCache,
    /// told of a table build's progress.
    pub progress: Option<super::build::OnProgress<'a>>,
}

/// Resolve `spec` for a scene. Bad input (no material, a table that does
/// not match) is [`Error::Input`].
pub fn resolve(spec: &RuleSpec, ctx: &RuleContext) -> Result<ResolvedRule> {
    let model = || {
        ctx.model.ok_or_else(|| {
            Error::input(format!(
                "[rule] kind = \"{}\" needs a [material] section",
                spec.kind()
            ))
        })
    };
    let speeds = || cache::required_speeds(ctx.temperature, ctx.mass);
    match spec {
        RuleSpec::Constant {
            restitution,
            tc,
            from_central,
        } => {
            let restitution = if *from_central {
                let m = model()?;
                central_restitution_at_rms(&m.pair, &m.law, ctx.temperature, ctx.mass)?
            } else {
                *restitution
            };
            Ok(ResolvedRule::Constant {
                restitution,
                tc: *tc,
            })
        }
        RuleSpec::Central { tc } => {
            let m = model()?;
            let curve =
                CentralRestitution::new(&m.pair, &m.law, speeds()?.1, &SolverOptions::default())?;
            Ok(ResolvedRule::Central {
                curve: Arc::new(curve),
                tc: *tc,
            })
        }
        RuleSpec::Geometric { table } | RuleSpec::NormalOnly { table } => {
            let m = model()?;
            let table = match table {
                TableSource::Auto { max_error } => {
                    ctx.cache
                        .table_for(m, speeds()?, *max_error, ctx.progress)?
                        .0
                }
                TableSource::File(path) => {
                    let t = super::file::load(path)?;
                    t.matches(&m.pair, &m.law).map_err(|e| {
                        Error::input(format!(
                            "[rule] table = \"{}\" does not match this scenario's [material] and [species]: {e}; use table = \"auto\" or a table built for this material",
                            path.display()
                        ))
                    })?;
                    Arc::new(t)
                }
            };
            let fallback = Fallback {
                pair: m.pair,
                law: m.law,
                options: SolverOptions {
                    tolerance: table.provenance.solver_tolerance,
                    max_steps: table.provenance.solver_max_steps,
                },
                use_low_speed_limit: table.provenance.low_speed_limit_error_at_vmin
                    <= LIMIT_ERROR_ACCEPTED,
            };
            Ok(if matches!(spec, RuleSpec::Geometric { .. }) {
                ResolvedRule::Geometric { table, fallback }
            } else {
                ResolvedRule::NormalOnly { table, fallback }
            })
        }
    }
}

/// ε of a central collision at normal speed 2√(T0/m), the rms of g·n over
/// Maxwellian collisions (`restitution = "central"`).
pub fn central_restitution_at_rms(
    pair: &Pair,
    law: &NormalLaw,
    temperature: f64,
    mass: f64,
) -> Result<f64> {
    let v = 2.0 * (temperature / mass).sqrt();
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::input(
            "restitution = \"central\" needs a positive initial temperature",
        ));
    }
    if law.is_elastic() {
        return Ok(1.0);
    }
    solve(pair, law, None, v, 0.0, &SolverOptions::default())
        .map(|o| o.eps_n)
        .map_err(|e| Error::internal(format!("central collision at {v} m/s: {e}")))
}

/// The effective rule for summaries: kind and its resolved values.
pub fn rule_echo(rule: &ResolvedRule) -> serde_json::Value {
    use serde_json::json;
    match rule {
        ResolvedRule::Constant { restitution, tc } => {
            json!({"kind": "constant", "restitution": restitution, "tc": tc})
        }
        ResolvedRule::Central { curve, tc } => json!({
            "kind": "central",
            "tc": tc,
            "speed_independent": matches!(**curve, CentralRestitution::Constant(_)),
        }),
        ResolvedRule::Geometric { table, fallback }
        | ResolvedRule::NormalOnly { table, fallback } => {
            let (lo, hi) = table.speed_range();
            json!({
                "kind": rule.kind(),
                "table_speeds": [lo, hi],
                "table_entries": table.entries(),
                "table_max_error": table.provenance.max_error,
                "below_table": if fallback.use_low_speed_limit { "low-speed limit" } else { "solver" },
            })
        }
    }
}

/// The effective material for summaries (preset values made explicit).
pub fn material_echo(model: &ResolvedModel) -> serde_json::Value {
    use serde_json::json;
    let species = json!({"radius": model.pair.radius1, "density": model.pair.density1});
    match model.law {
        NormalLaw::LinearDashpot { stiffness, damping } => json!({
            "model": "linear-dashpot", "stiffness": stiffness, "damping": damping,
            "species": species,
        }),
        NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        } => json!({
            "model": "viscoelastic", "preset": model.preset, "young": young,
            "poisson": poisson, "dissipation": dissipation, "species": species,
        }),
    }
}
