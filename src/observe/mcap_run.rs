//! Feeding an [`McapLog`] from a running simulation: the engine's
//! [`Observer`]s for `/spheres` frames and `/stats` samples, and the
//! [`CollisionWatcher`] that samples collisions for `/collisions`.
//!
//! The frame and stats observers share one log through a `RefCell` (the
//! engine calls them one at a time, on one thread). Collision records are
//! kept by a [`CollisionSampler`] during the run and written by
//! [`RunLog::finish`] at the end, in time order.

use std::cell::RefCell;

use super::mcap_log::{McapLog, RunMetadata};
use super::mcap_records::{CollisionRecord, StatsRecord};
use super::mcap_sampling::CollisionSampler;
use crate::Result;
use crate::engine::{CollisionEvent, CollisionWatcher, Observer, Snapshot};

/// Media type of the rule-table provenance attachment.
pub const PROVENANCE_MEDIA_TYPE: &str = "application/json";
/// Name of the rule-table provenance attachment.
pub const PROVENANCE_NAME: &str = "rule_table_provenance.json";

/// The log of one run, shared by its observers.
pub struct RunLog {
    log: RefCell<McapLog>,
    /// sphere radius, m.
    radius: f64,
    /// whether `/stats` carries `tc_collisions` (the rule has a TC model).
    tc_model: bool,
    /// whether `/stats` carries `contact_conflicts` (a delayed rule).
    contact_rule: bool,
}

impl RunLog {
    /// A run's log: `log` already created (see [`McapLog::create`]),
    /// spheres of `radius` (m), `tc_model` when the rule has one.
    pub fn new(log: McapLog, radius: f64, tc_model: bool) -> RunLog {
        RunLog {
            log: RefCell::new(log),
            radius,
            tc_model,
            contact_rule: false,
        }
    }

    /// This log with `contact_conflicts` in every `/stats` record: for a
    /// rule that keeps pairs in contact (the geometric rule).
    pub fn with_contact_conflicts(mut self) -> RunLog {
        self.contact_rule = true;
        self
    }

    /// Write what precedes the run: the `edgas` metadata, the scenario as
    /// run (`scenario.toml`, `application/toml`), the rule table's
    /// provenance (JSON) when the rule uses a table, and the box of edge
    /// `box_edge` (m) at t = 0.
    pub fn write_preamble(
        &self,
        metadata: &RunMetadata,
        scenario_as_run: &str,
        rule_table_provenance: Option<&str>,
        box_edge: f64,
    ) -> Result<()> {
        let mut log = self.log.borrow_mut();
        log.write_metadata(metadata)?;
        log.attach(
            "scenario.toml",
            "application/toml",
            scenario_as_run.as_bytes(),
        )?;
        if let Some(json) = rule_table_provenance {
            log.attach(PROVENANCE_NAME, PROVENANCE_MEDIA_TYPE, json.as_bytes())?;
        }
        log.write_box(0.0, box_edge)
    }

    /// The observer writing `/spheres` frames.
    pub fn frames(&self) -> FrameSink<'_> {
        FrameSink { run: self }
    }

    /// The observer writing `/stats` samples.
    pub fn stats(&self) -> StatsSink<'_> {
        StatsSink { run: self }
    }

    /// Write the sampled collisions (if any), then close the log, marking it
    /// interrupted if asked.
    pub fn finish(self, collisions: Vec<CollisionRecord>, interrupted: bool) -> Result<()> {
        let mut log = self.log.into_inner();
        for record in &collisions {
            log.write_collision(record)?;
        }
        if interrupted {
            log.finish_interrupted()
        } else {
            log.finish()
        }
    }
}

/// Writes a `/spheres` frame at each observation: positions wrapped into
/// `[0, L)³` exactly as [`crate::engine::Engine::positions`] does.
pub struct FrameSink<'a> {
    run: &'a RunLog,
}

impl Observer for FrameSink<'_> {
    fn observe(&mut self, s: &Snapshot) -> Result<()> {
        self.run.log.borrow_mut().write_wrapped_frame(
            s.time,
            s.positions,
            s.velocities,
            self.run.radius,
            s.box_edge,
        )
    }
}

/// Writes a `/stats` record at each observation, with the temperature and
/// kinetic energy the CSV time series has (the snapshot's moments: from
/// scratch at a full sample, from the engine's running sums at a light
/// one). Needs no particle arrays.
pub struct StatsSink<'a> {
    run: &'a RunLog,
}

impl Observer for StatsSink<'_> {
    fn wants_particles(&self) -> bool {
        false
    }

    fn observe(&mut self, s: &Snapshot) -> Result<()> {
        let moments = s.moments;
        let record = StatsRecord {
            time: s.time,
            temperature: moments.temperature,
            kinetic_energy: moments.kinetic_energy,
            collisions: s.counters.collisions,
            collisions_per_particle: super::summary::collisions_per_particle(
                s.counters.collisions,
                s.particles,
            ),
            tc_collisions: self.run.tc_model.then_some(s.counters.tc_collisions),
            contact_conflicts: self.run.contact_rule.then_some(s.counters.conflicts),
        };
        self.run.log.borrow_mut().write_stats(&record)
    }
}

/// Samples collisions for `/collisions` (reservoir sampling, see
/// [`CollisionSampler`]). `rule` names the rule applied; collisions the TC
/// model made elastic are named `tc-elastic`.
pub struct CollisionSampling {
    sampler: CollisionSampler,
    rule: String,
}

impl CollisionSampling {
    /// Keep at most `capacity` collisions, drawing from a generator seeded
    /// with `seed`.
    pub fn new(capacity: usize, seed: u64, rule: &str) -> CollisionSampling {
        CollisionSampling {
            sampler: CollisionSampler::new(capacity, seed),
            rule: rule.to_string(),
        }
    }

    /// The kept records, in time order.
    pub fn into_records(self) -> Vec<CollisionRecord> {
        self.sampler.into_sorted()
    }
}

impl CollisionWatcher for CollisionSampling {
    #[inline]
    fn offer(&mut self) -> bool {
        self.sampler.offer()
    }

    fn record(&mut self, event: &CollisionEvent) {
        self.sampler.keep(CollisionRecord {
            time: event.time,
            eccentricity: event.eccentricity,
            impact_speed: event.impact_speed,
            rule: if event.tc_elastic {
                "tc-elastic".to_string()
            } else {
                self.rule.clone()
            },
            eps_n_hs: event.restitution,
            energy_lost: event.energy_lost,
        });
    }

    fn into_any(self: Box<Self>) -> Box<dyn std::any::Any> {
        self
    }
}

/// FNV-1a 64-bit hash of `bytes` as 16 hex digits: the scenario hash in the
/// metadata (stable across platforms and program versions; not
/// cryptographic).
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{hash:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_published_vectors() {
        // Test vectors of the FNV reference (Fowler, Noll, Vo; IETF draft
        // draft-eastlake-fnv): "" → cbf29ce484222325, "a" → af63dc4c8601ec8c.
        assert_eq!(fnv1a_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a_hex(b"a"), "af63dc4c8601ec8c");
    }
}
