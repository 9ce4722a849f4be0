//! The JSON records of an MCAP log (`/stats`, `/collisions`) and their JSON
//! schemas (schema encoding `jsonschema`, message encoding `json`).

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Schema name of `/stats` messages.
pub const STATS_SCHEMA_NAME: &str = "edgas.Stats";
/// Schema name of `/collisions` messages.
pub const COLLISION_SCHEMA_NAME: &str = "edgas.Collision";

/// One statistics sample, as on `/stats`. Units SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsRecord {
    /// Simulated time (s).
    pub time: f64,
    /// Granular temperature as the run's statistics define it (the same
    /// number as the CSV time series).
    pub temperature: f64,
    /// Total kinetic energy (J).
    pub kinetic_energy: f64,
    /// Collisions so far.
    pub collisions: u64,
    /// Collisions so far per particle (2 × collisions / N: each collision
    /// involves two particles), as the run's statistics define it.
    pub collisions_per_particle: f64,
    /// Collisions made elastic by the TC model so far (absent when the rule
    /// has no TC model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tc_collisions: Option<u64>,
    /// Contact conflicts so far (geometric rule; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_conflicts: Option<u64>,
}

/// One sampled collision, as on `/collisions`. Units SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionRecord {
    /// Simulated time of the collision (s); under the geometric rule, the
    /// start of the contact.
    pub time: f64,
    /// Impact eccentricity e = d / l ∈ [0, 1] (seed paper, Eq. 13).
    pub eccentricity: f64,
    /// Impact speed v = |g| (m/s).
    pub impact_speed: f64,
    /// Name of the rule applied (e.g. `constant`, `tc-elastic`, `geometric`).
    pub rule: String,
    /// Outgoing hard-sphere coefficient of normal restitution ε_n^HS along
    /// the initial normal (seed paper, Eq. 1, 11).
    pub eps_n_hs: f64,
    /// Kinetic energy lost in the collision (J); under the geometric rule,
    /// that of the rule's outcome, m (|g|² − |g*|²) / 4, which the release
    /// at t + τ* books (a conflict that releases the pair early may book
    /// another value: the record keeps the rule's).
    pub energy_lost: f64,
}

impl StatsRecord {
    /// The record as a JSON message; a non-finite number (which JSON cannot
    /// hold) is an internal error naming the field.
    pub fn to_json(&self) -> Result<Vec<u8>> {
        for (name, value) in [
            ("time", self.time),
            ("temperature", self.temperature),
            ("kinetic_energy", self.kinetic_energy),
            ("collisions_per_particle", self.collisions_per_particle),
        ] {
            check_finite("/stats", name, value)?;
        }
        serde_json::to_vec(self).map_err(|e| Error::internal(format!("encoding /stats: {e}")))
    }
}

impl CollisionRecord {
    /// The record as a JSON message; a non-finite number is an internal error
    /// naming the field.
    pub fn to_json(&self) -> Result<Vec<u8>> {
        for (name, value) in [
            ("time", self.time),
            ("eccentricity", self.eccentricity),
            ("impact_speed", self.impact_speed),
            ("eps_n_hs", self.eps_n_hs),
            ("energy_lost", self.energy_lost),
        ] {
            check_finite("/collisions", name, value)?;
        }
        serde_json::to_vec(self).map_err(|e| Error::internal(format!("encoding /collisions: {e}")))
    }
}

fn check_finite(topic: &str, field: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::internal(format!(
            "MCAP log {topic}: field {field} is {value}, not a finite number"
        )))
    }
}

/// JSON schema of `/stats`.
pub const STATS_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "edgas.Stats",
  "description": "One statistics sample of an edgas run (SI units)",
  "type": "object",
  "properties": {
    "time": {"type": "number", "description": "simulated time (s)"},
    "temperature": {"type": "number", "description": "granular temperature, as in the run's CSV"},
    "kinetic_energy": {"type": "number", "description": "total kinetic energy (J)"},
    "collisions": {"type": "integer", "minimum": 0, "description": "collisions so far"},
    "collisions_per_particle": {"type": "number", "description": "collisions so far per particle"},
    "tc_collisions": {"type": "integer", "minimum": 0, "description": "collisions made elastic by the TC model so far"},
    "contact_conflicts": {"type": "integer", "minimum": 0, "description": "contact conflicts so far (geometric rule)"}
  },
  "required": ["time", "temperature", "kinetic_energy", "collisions", "collisions_per_particle"],
  "additionalProperties": false
}"#;

/// JSON schema of `/collisions`.
pub const COLLISION_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "edgas.Collision",
  "description": "One sampled collision of an edgas run (SI units)",
  "type": "object",
  "properties": {
    "time": {"type": "number", "description": "simulated time of the collision (s); geometric rule: the start of the contact"},
    "eccentricity": {"type": "number", "minimum": 0, "maximum": 1, "description": "impact eccentricity e = d/l"},
    "impact_speed": {"type": "number", "minimum": 0, "description": "impact speed |g| (m/s)"},
    "rule": {"type": "string", "description": "collision rule applied"},
    "eps_n_hs": {"type": "number", "description": "outgoing hard-sphere coefficient of normal restitution along the initial normal"},
    "energy_lost": {"type": "number", "description": "kinetic energy lost (J); geometric rule: m (|g|^2 - |g*|^2)/4 of the table's outcome, booked at an undisturbed release"}
  },
  "required": ["time", "eccentricity", "impact_speed", "rule", "eps_n_hs", "energy_lost"],
  "additionalProperties": false
}"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json_and_list_every_field() {
        // The field lists come from the struct definitions above.
        let stats: serde_json::Value = serde_json::from_str(STATS_SCHEMA).unwrap();
        let properties = stats["properties"].as_object().unwrap();
        for key in [
            "time",
            "temperature",
            "kinetic_energy",
            "collisions",
            "collisions_per_particle",
            "tc_collisions",
            "contact_conflicts",
        ] {
            assert!(properties.contains_key(key), "{key}");
        }
        let collision: serde_json::Value = serde_json::from_str(COLLISION_SCHEMA).unwrap();
        assert_eq!(collision["properties"].as_object().unwrap().len(), 6);
    }

    #[test]
    fn absent_counters_are_left_out() {
        let record = StatsRecord {
            time: 0.5,
            temperature: 1.0,
            kinetic_energy: 2.0,
            collisions: 3,
            collisions_per_particle: 0.75,
            tc_collisions: None,
            contact_conflicts: Some(1),
        };
        let text = String::from_utf8(record.to_json().unwrap()).unwrap();
        assert!(!text.contains("tc_collisions"));
        assert!(text.contains("\"contact_conflicts\":1"));
    }

    #[test]
    fn non_finite_values_are_refused() {
        let record = StatsRecord {
            time: 0.0,
            temperature: f64::NAN,
            kinetic_energy: 0.0,
            collisions: 0,
            collisions_per_particle: 0.0,
            tc_collisions: None,
            contact_conflicts: None,
        };
        let error = record.to_json().unwrap_err();
        assert!(matches!(error, Error::Internal(_)));
        assert!(error.to_string().contains("temperature"));
    }
}
