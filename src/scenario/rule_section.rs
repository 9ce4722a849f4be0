//! The `[material]` and `[rule]` sections of a scenario (docs/scenarios.md).
//!
//! `[material]` embeds [`MaterialSpec`] (same keys as `edgas table build`);
//! friction is refused until the engine tracks spins. `[rule]`:
//! - `kind = "constant"`: `restitution = <number in [0, 1]> | "central"`
//!   (ε of a central collision at normal speed 2√(T0/m), needs
//!   `[material]`), `tc` (s, TC model);
//! - `kind = "central"`: ε(v_n) of a central collision, `tc`; needs `[material]`;
//! - `kind = "geometric"`: `table = "auto"` (default) or a table file (path
//!   relative to the scenario file), `max_error` (target of an auto table,
//!   default 1e-8, in [1e-12, 1e-2]); needs `[material]`;
//! - `kind = "normal-only"`: as geometric, for DSMC only.

use std::path::Path;

use super::document::Document;
use super::material_section::{MaterialSpec, SpeciesSpec};
use crate::Result;
use crate::material::ResolvedModel;
use crate::rule::resolved::{RuleSpec, TableSource};

/// Keys of `[material]`.
pub const MATERIAL_KEYS: &[&str] = &[
    "model",
    "stiffness",
    "damping",
    "young",
    "poisson",
    "dissipation",
    "preset",
];
/// Keys of `[material]` that ask for friction.
pub const FRICTION_KEYS: &[&str] = &[
    "friction",
    "friction_stiffness",
    "friction_coefficient",
    "friction_cap",
    "mu",
];
/// Keys of `[rule]`.
pub const RULE_KEYS: &[&str] = &["kind", "restitution", "tc", "table", "max_error"];
/// Rule kinds.
pub const RULE_KINDS: &str = "\"constant\", \"central\", \"geometric\", \"normal-only\"";
/// Default target max error of an auto table (docs/rule-table.md).
pub const DEFAULT_TABLE_MAX_ERROR: f64 = 1e-8;

/// `[material]` with the species' radius and density, resolved; None
/// without the section. Friction keys are refused.
pub fn material(
    doc: &Document,
    radius: f64,
    density: Option<f64>,
) -> Result<Option<ResolvedModel>> {
    let Some(value) = doc.get(&["material"]) else {
        return Ok(None);
    };
    let Some(table) = value.as_table() else {
        return Err(doc.error(&["material"], "expected a section (table)"));
    };
    for key in table.keys() {
        if FRICTION_KEYS.contains(&key.as_str()) {
            return Err(doc.error(
                &["material", key],
                "friction is not supported in scenarios: the engine treats smooth spheres only (no spins yet); remove the key",
            ));
        }
        if !MATERIAL_KEYS.contains(&key.as_str()) {
            return Err(doc.error(
                &["material", key],
                format!("unknown key; allowed: {}", MATERIAL_KEYS.join(", ")),
            ));
        }
    }
    let spec: MaterialSpec = value
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| doc.error(&["material"], e.message().trim()))?;
    let species = SpeciesSpec {
        radius: Some(radius),
        density,
    };
    spec.resolve(&species)
        .map(Some)
        .map_err(|e| doc.error(&["material"], e))
}

/// `[rule]` as a [`RuleSpec`]; `base` is the scenario's folder (for
/// `table` paths); `has_material`: whether `[material]` is present.
pub fn rule(doc: &Document, base: &Path, has_material: bool) -> Result<RuleSpec> {
    let kind = doc.string(&["rule", "kind"])?.ok_or_else(|| {
        doc.error(
            &["rule", "kind"],
            format!("missing key (one of {RULE_KINDS})"),
        )
    })?;
    let only = |allowed: &[&str]| -> Result<()> {
        for key in RULE_KEYS {
            if !allowed.contains(key) && doc.get(&["rule", key]).is_some() {
                return Err(doc.error(
                    &["rule", key],
                    format!(
                        "does not apply to kind = \"{kind}\"; allowed here: {}",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    };
    let tc = || -> Result<f64> {
        Ok(doc
            .number(&["rule", "tc"], |x| x >= 0.0, "[0, ∞) s (0 = TC model off)")?
            .unwrap_or(0.0))
    };
    let need_material = |what: &str| -> Result<()> {
        if has_material {
            Ok(())
        } else {
            Err(doc.error(
                &["rule", "kind"],
                format!("{what} needs a [material] section (model = \"linear-dashpot\" or \"viscoelastic\")"),
            ))
        }
    };
    let spec = match kind.as_str() {
        "constant" => {
            only(&["kind", "restitution", "tc"])?;
            let path = ["rule", "restitution"];
            let from_central = matches!(doc.get(&path), Some(toml::Value::String(_)));
            let restitution = if from_central {
                let s = doc.string(&path)?.unwrap_or_default();
                if s != "central" {
                    return Err(doc.error(
                        &path,
                        format!("\"{s}\" is not allowed: a number in [0, 1] or \"central\""),
                    ));
                }
                if !has_material {
                    return Err(doc.error(
                        &path,
                        "\"central\" needs a [material] section (ε of its central collision)",
                    ));
                }
                f64::NAN
            } else {
                let value =
                    doc.number(&path, |x| (0.0..=1.0).contains(&x), "[0, 1] or \"central\"")?;
                value.ok_or_else(|| {
                    doc.error(
                        &path,
                        "missing key (coefficient of restitution in [0, 1], or \"central\")",
                    )
                })?
            };
            RuleSpec::Constant {
                restitution,
                tc: tc()?,
                from_central,
            }
        }
        "central" => {
            only(&["kind", "tc"])?;
            need_material("kind = \"central\"")?;
            RuleSpec::Central { tc: tc()? }
        }
        "geometric" | "normal-only" => {
            only(&["kind", "table", "max_error"])?;
            need_material(&format!("kind = \"{kind}\""))?;
            let name = doc
                .string(&["rule", "table"])?
                .unwrap_or_else(|| "auto".into());
            let max_error = doc.number(
                &["rule", "max_error"],
                |x| (1e-12..=1e-2).contains(&x),
                "[1e-12, 1e-2]",
            )?;
            let table = if name == "auto" {
                TableSource::Auto {
                    max_error: max_error.unwrap_or(DEFAULT_TABLE_MAX_ERROR),
                }
            } else {
                if max_error.is_some() {
                    return Err(doc.error(
                        &["rule", "max_error"],
                        "applies to table = \"auto\" only (a table file carries its own error)",
                    ));
                }
                if name.trim().is_empty() {
                    return Err(doc.error(&["rule", "table"], "must be \"auto\" or a table file"));
                }
                let path = base.join(&name);
                if !path.is_file() {
                    return Err(doc.error(
                        &["rule", "table"],
                        format!("{} is not a file (allowed: \"auto\" or a table file made by `edgas table build`)", path.display()),
                    ));
                }
                TableSource::File(path)
            };
            if kind == "geometric" {
                RuleSpec::Geometric { table }
            } else {
                RuleSpec::NormalOnly { table }
            }
        }
        other => {
            return Err(doc.error(
                &["rule", "kind"],
                format!("unknown rule \"{other}\"; allowed: {RULE_KINDS}"),
            ));
        }
    };
    Ok(spec)
}

/// Why the event engine refuses `normal-only` (docs/geometric-rule.md).
pub const NORMAL_ONLY_IN_ENGINE: &str = "\"normal-only\" is for DSMC only: applied with the positions unchanged, ε_n^HS(e, v) < 0 leaves the pair approaching so it re-collides at once, and for elastic laws it removes energy the real collision keeps; use \"geometric\" in the event engine";
