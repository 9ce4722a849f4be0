//! Shared helpers of the MCAP tests: a synthetic gas and a log written from it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use edgas::observe::mcap_log::{LogOptions, McapLog, RunMetadata};
use edgas::observe::mcap_records::{CollisionRecord, StatsRecord};
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// A scratch folder for one test, removed when dropped.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh scratch folder for one test (emptied first if it exists).
///
/// One folder directly under the temp dir per process and test, with no
/// shared parent: a shared parent removed by one test's cleanup could
/// vanish while another test's `create_dir_all` was creating its child
/// (seen once as a NotFound failure when tests ran in parallel).
pub fn scratch(test: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("edgas-mcap-tests-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// One snapshot of a synthetic gas.
pub struct Snapshot {
    pub time: f64,
    pub positions: Vec<DVec3>,
    pub velocities: Vec<DVec3>,
}

/// `frames` snapshots of `n` particles: positions uniform in [0, edge)^3
/// (full 52-bit mantissas, as a real gas has), Maxwellian velocities.
pub fn synthetic_gas(n: usize, frames: usize, edge: f64, seed: u64) -> Vec<Snapshot> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..frames)
        .map(|k| {
            let positions = (0..n)
                .map(|_| {
                    DVec3::new(
                        rng.random::<f64>(),
                        rng.random::<f64>(),
                        rng.random::<f64>(),
                    ) * edge
                })
                .collect();
            let velocities = (0..n)
                .map(|_| {
                    let x: f64 = rng.sample(StandardNormal);
                    let y: f64 = rng.sample(StandardNormal);
                    let z: f64 = rng.sample(StandardNormal);
                    DVec3::new(x, y, z)
                })
                .collect();
            Snapshot {
                time: 0.25 * k as f64,
                positions,
                velocities,
            }
        })
        .collect()
}

/// The statistics sample written beside snapshot `k`: arbitrary but exact
/// numbers (the log must hand them back unchanged).
pub fn stats_at(k: usize, time: f64) -> StatsRecord {
    StatsRecord {
        time,
        temperature: 1.0 / (1.0 + time).powf(2.0),
        kinetic_energy: 0.1 + 1.0 / 3.0 * k as f64,
        collisions: 1000 * k as u64,
        collisions_per_particle: 2.0 * 1000.0 * k as f64 / 300.0,
        tc_collisions: if k.is_multiple_of(2) {
            Some(k as u64)
        } else {
            None
        },
        contact_conflicts: None,
    }
}

pub fn collision_at(time: f64) -> CollisionRecord {
    CollisionRecord {
        time,
        eccentricity: 0.3,
        impact_speed: 1.7,
        rule: "constant".to_string(),
        eps_n_hs: 0.9,
        energy_lost: 1e-9 / 3.0,
    }
}

pub const EDGE: f64 = 2.0;
pub const RADIUS: f64 = 0.01;
pub const SCENARIO: &[u8] = b"version = 1\n# a test scenario\n";

pub fn run_metadata() -> RunMetadata<'static> {
    RunMetadata {
        program_version: "0.1.0",
        scenario_hash: "abc123",
        seed: 42,
        rule: "constant eps=0.9",
        material: "test",
    }
}

/// Write a complete log of `gas`: metadata, scenario attachment, box, then
/// per snapshot a frame, a stats sample and one collision.
pub fn write_log(path: &Path, options: &LogOptions, gas: &[Snapshot]) -> McapLog {
    let mut log = McapLog::create(path, options).unwrap();
    log.write_metadata(&run_metadata()).unwrap();
    log.attach("scenario.toml", "application/toml", SCENARIO)
        .unwrap();
    log.write_box(0.0, EDGE).unwrap();
    for (k, snapshot) in gas.iter().enumerate() {
        log.write_frame(
            snapshot.time,
            &snapshot.positions,
            &snapshot.velocities,
            RADIUS,
        )
        .unwrap();
        log.write_stats(&stats_at(k, snapshot.time)).unwrap();
        log.write_collision(&collision_at(snapshot.time + 0.1))
            .unwrap();
    }
    log
}
