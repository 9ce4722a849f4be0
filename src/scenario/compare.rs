//! `[compare]` (issue 6 item 6): one scenario run once per rule and per
//! method. This module parses the section and makes one validated
//! [`Scenario`] per (rule, method) variant; measuring and reporting live
//! in `crate::compare_report`.
//!
//! `[compare] rules = [{kind = ...}, ...]`: each entry has the keys of
//! `[rule]` and replaces it; `methods = ["dsmc", "event-driven"]` (default
//! both) replaces `scene.kind`. Each variant writes into
//! `<output.dir>/<index>-<rule kind>-<method>/`.

use std::path::Path;

use super::document::Document;
use super::{MethodOrigin, Scenario, load_variant};
use crate::{Error, Result};

/// One run of a comparison.
pub struct Variant {
    /// index of the rule in `[compare] rules`.
    pub rule_index: usize,
    /// `[rule] kind` of the entry.
    pub rule_kind: String,
    pub method: String,
    pub scenario: Scenario,
}

const METHODS: &[&str] = &["dsmc", "event-driven"];

/// Whether a `--set key.path=value` argument sets a key of `[compare]`.
fn sets_compare(argument: &str) -> bool {
    argument
        .split_once('=')
        .is_some_and(|(key, _)| key.split('.').next().map(str::trim) == Some("compare"))
}

fn bad(file: &str, what: impl std::fmt::Display) -> Error {
    Error::input(format!("{file}: compare: {what}"))
}

/// Read `path`, apply `overrides`, and build every variant's scenario
/// (each validated as a scenario file would be). Bad `[compare]` or a
/// variant that is not a valid scenario (e.g. `normal-only` with the
/// event-driven engine) is [`Error::Input`] naming the variant.
pub fn variants(path: &Path, overrides: &[String]) -> Result<Vec<Variant>> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("{file}: cannot read the scenario file: {e}")))?;
    // Parsed for the place (line:column) of every key in messages; the
    // `--set compare.…` arguments act on this section here (the runs'
    // scenarios have no [compare]), every other one on each run.
    let mut doc = Document::parse(&file, text.clone())?;
    let (compare_sets, run_sets): (Vec<String>, Vec<String>) =
        overrides.iter().cloned().partition(|o| sets_compare(o));
    for argument in &compare_sets {
        doc.apply_override(argument)?;
    }
    let overrides = &run_sets[..];
    let root = doc.root();
    let Some(compare) = root.get("compare") else {
        return Err(bad(
            &file,
            "missing section [compare] (rules = [{kind = ...}, ...], methods = [\"dsmc\", \"event-driven\"])",
        ));
    };
    let Some(compare) = compare.as_table() else {
        return Err(doc.error(&["compare"], "expected a section (table)"));
    };
    for key in compare.keys() {
        if key != "rules" && key != "methods" {
            return Err(doc.error(&["compare", key], "unknown key; allowed: rules, methods"));
        }
    }
    let rules = match compare.get("rules") {
        Some(toml::Value::Array(a)) if !a.is_empty() => a.clone(),
        Some(_) => {
            return Err(doc.error(
                &["compare", "rules"],
                "expected a non-empty array of tables with the keys of [rule]",
            ));
        }
        None => {
            return Err(doc.error(
                &["compare", "rules"],
                "missing key (an array of [rule] tables)",
            ));
        }
    };
    let methods: Vec<String> = match compare.get("methods") {
        None => METHODS.iter().map(|m| m.to_string()).collect(),
        Some(toml::Value::Array(a)) if !a.is_empty() => {
            let mut out = Vec::new();
            for (i, m) in a.iter().enumerate() {
                match m.as_str() {
                    Some(name) if METHODS.contains(&name) => out.push(name.to_string()),
                    _ => {
                        return Err(doc.error(
                            &["compare", "methods", &i.to_string()],
                            format!("{m} is not a method; allowed \"dsmc\", \"event-driven\""),
                        ));
                    }
                }
            }
            out
        }
        Some(_) => {
            return Err(doc.error(
                &["compare", "methods"],
                "expected a non-empty array of \"dsmc\" / \"event-driven\"",
            ));
        }
    };
    let mut base_dir = root
        .get("output")
        .and_then(|o| o.get("dir"))
        .and_then(|d| d.as_str())
        .unwrap_or("out/compare")
        .to_string();
    // `--set output.dir=...` names the comparison's folder; each variant
    // still gets its own subfolder.
    let mut passed = Vec::new();
    for o in overrides {
        if let Some(value) = o.trim().strip_prefix("output.dir").map(str::trim_start)
            && let Some(value) = value.strip_prefix('=')
        {
            let parsed: toml::Table = format!("v = {}", value.trim())
                .parse()
                .map_err(|e| Error::input(format!("--set {o}: not a TOML value: {e}")))?;
            base_dir = parsed
                .get("v")
                .and_then(|v| v.as_str())
                .ok_or_else(|| Error::input(format!("--set {o}: output.dir must be a string")))?
                .to_string();
        } else {
            passed.push(o.clone());
        }
    }
    let overrides = &passed[..];
    let listed = compare.contains_key("methods");
    let mut out = Vec::new();
    for (r, rule) in rules.iter().enumerate() {
        let at = r.to_string();
        let Some(rule_table) = rule.as_table() else {
            return Err(doc.error(
                &["compare", "rules", &at],
                "expected a table like {kind = \"constant\", restitution = 0.9}",
            ));
        };
        let kind = match rule_table.get("kind") {
            Some(toml::Value::String(k)) => k.clone(),
            Some(_) => {
                return Err(doc.error(
                    &["compare", "rules", &at, "kind"],
                    "expected a string: \"constant\", \"central\", \"geometric\" or \"normal-only\"",
                ));
            }
            None => {
                return Err(doc.error(
                    &["compare", "rules", &at],
                    "missing key kind (\"constant\", \"central\", \"geometric\" or \"normal-only\")",
                ));
            }
        };
        for (m, method) in methods.iter().enumerate() {
            let origin = if listed {
                MethodOrigin::Listed(m)
            } else {
                MethodOrigin::Default
            };
            let output_dir = format!("{base_dir}/{r}-{kind}-{method}");
            let mut scenario = load_variant(
                path,
                &text,
                (r, rule),
                (method, origin),
                &output_dir,
                (&compare_sets, overrides),
            )
            .map_err(|e| {
                Error::input(format!(
                    "compare rules[{r}] (kind \"{kind}\") with method \"{method}\": {e}"
                ))
            })?;
            scenario.file = file.clone();
            scenario.text = text.clone();
            out.push(Variant {
                rule_index: r,
                rule_kind: kind.clone(),
                method: method.clone(),
                scenario,
            });
        }
    }
    Ok(out)
}
