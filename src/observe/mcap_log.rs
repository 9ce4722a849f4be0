//! The MCAP trajectory log of a run: 3-D frames Foxglove can play back,
//! statistics and sampled collisions a Python user can read.
//!
//! Topics (see README, "MCAP trajectory logs"):
//! - `/spheres`: `foxglove.SceneUpdate` (protobuf, schema embedded): one
//!   entity `gas` in frame `box`, one sphere per particle (position as f64,
//!   diameter, colour by speed relative to the current rms speed);
//! - `/box`: `foxglove.SceneUpdate`: the periodic box [0, L]^3 as lines, once;
//! - `/stats`: JSON ([`StatsRecord`], schema `edgas.Stats`, `jsonschema`);
//! - `/collisions`: JSON ([`CollisionRecord`], schema `edgas.Collision`).
//!
//! Metadata record `edgas`: program version, scenario hash, seed, rule,
//! material, and the log time scale (`log_time_per_simulated_second`, see
//! [`TimeScale`](super::mcap_time::TimeScale)). Metadata record
//! `edgas.end` at close: whether the run was interrupted and how many
//! records each topic got.
//!
//! The file is written at its final path as the run goes, in zstd-compressed
//! chunks, by a thread of its own (see [`McapLog`]). Every `/spheres` frame
//! ends its chunk and hands the bytes to the operating system, so a killed
//! process leaves a file whose completed chunks a streaming reader still
//! reads: every frame but those still queued (at most [`McapLog::QUEUE`]
//! commands); only the summary at the end is missing.
//!
//! # Use in a run
//!
//! 1. After the scenario is validated and before any work:
//!    [`LogOptions::for_run`] with the planned duration (an estimate when
//!    the run ends on a collision count) and the larger of the frame and
//!    statistics-sample counts; topics from [`TopicSet::parse`];
//!    [`McapLog::create`] (an unwritable path is an input error, exit 2).
//! 2. [`McapLog::write_metadata`], [`McapLog::attach`] (the scenario as
//!    run), [`McapLog::write_box`] at t = 0.
//! 3. At each frame time, with all particles advanced to that time:
//!    [`McapLog::write_frame`]; at each statistics sample:
//!    [`McapLog::write_stats`]; at each collision:
//!    [`super::mcap_sampling::CollisionSampler::offer`], and only when it
//!    says so, build the record and `keep` it.
//! 4. At the end: the sampler's records through
//!    [`McapLog::write_collision`], then [`McapLog::finish`], or
//!    [`McapLog::finish_interrupted`] after SIGINT/SIGTERM.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, channel, sync_channel};
use std::thread::JoinHandle;

use glam::DVec3;

pub use super::mcap_options::{LogOptions, Topic, TopicSet};
use super::mcap_records::{CollisionRecord, StatsRecord};
use super::mcap_scene::box_update;
use super::mcap_worker::{Command, FrameBuffers, FrameCommand, Worker};
use crate::{Error, Result};

/// Name of the run's metadata record.
pub const METADATA_NAME: &str = "edgas";
/// Name of the metadata record written when the log is closed.
pub const END_METADATA_NAME: &str = "edgas.end";
/// Version of the log layout described here, stored as `log_format`.
pub const LOG_FORMAT: &str = "edgas-mcap-1";
/// Metadata key of the time scale.
pub const TIME_SCALE_KEY: &str = "log_time_per_simulated_second";

/// What the `edgas` metadata record says about the run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunMetadata<'a> {
    /// Program version (e.g. `env!("CARGO_PKG_VERSION")`).
    pub program_version: &'a str,
    /// Hash of the scenario as run (after `--set`).
    pub scenario_hash: &'a str,
    /// Base seed of the run.
    pub seed: u64,
    /// Collision rule (e.g. `constant eps=0.9 tc=1e-6`).
    pub rule: &'a str,
    /// Material (preset name or a description).
    pub material: &'a str,
}

/// Records written per topic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogCounts {
    /// `/spheres` frames.
    pub frames: u64,
    /// `/box` messages.
    pub boxes: u64,
    /// `/stats` samples.
    pub stats: u64,
    /// `/collisions` records.
    pub collisions: u64,
}

/// An MCAP log being written. Encoding, compression and writing run on a
/// thread of their own (`edgas-mcap`), fed in order through a bounded
/// queue of [`McapLog::QUEUE`] commands; the calling thread checks its
/// arguments and copies the positions and velocities (48 bytes per particle
/// and frame) into arrays the writing thread hands back once it has encoded
/// them, so a run allocates them at most `QUEUE` + 2 times; the writing
/// thread computes the colour levels. An error of the writing thread is
/// returned by the next call.
///
/// Close it with [`McapLog::finish`] (or [`McapLog::finish_interrupted`]).
/// Dropping it closes the file too (summary written, the thread joined), but
/// without the `edgas.end` record and without reporting errors.
pub struct McapLog {
    sender: Option<SyncSender<Command>>,
    worker: Option<JoinHandle<Result<()>>>,
    /// frame arrays the writing thread is done with, for reuse.
    spent: Receiver<FrameBuffers>,
    path: PathBuf,
    options: LogOptions,
    counts: LogCounts,
    last_time_s: f64,
}

impl McapLog {
    /// Commands the writing thread may lag behind by before a call waits.
    pub const QUEUE: usize = 2;

    /// Create (or replace) the log at `path` and write its header, schemas
    /// and channels. A path that cannot be written (missing folder, no
    /// permission, a directory) is an input error naming it: call this
    /// before the run starts.
    pub fn create(path: &Path, options: &LogOptions) -> Result<McapLog> {
        options.check()?;
        let worker = Worker::create(path, options)?;
        let (sender, receiver) = sync_channel(Self::QUEUE);
        let (spent_sender, spent) = channel();
        let handle = std::thread::Builder::new()
            .name("edgas-mcap".to_string())
            .spawn(move || worker.run(receiver, spent_sender))
            .map_err(|e| Error::internal(format!("starting the MCAP log writer: {e}")))?;
        Ok(McapLog {
            sender: Some(sender),
            worker: Some(handle),
            spent,
            path: path.to_path_buf(),
            options: options.clone(),
            counts: LogCounts::default(),
            last_time_s: 0.0,
        })
    }

    /// The options the log was created with.
    pub fn options(&self) -> &LogOptions {
        &self.options
    }

    /// Whether `topic` is recorded (lets the caller skip building a record).
    pub fn wants(&self, topic: Topic) -> bool {
        self.options.topics.contains(topic)
    }

    /// Records handed to the log so far.
    pub fn counts(&self) -> LogCounts {
        self.counts
    }

    /// Write the `edgas` metadata record (once, before the run).
    pub fn write_metadata(&mut self, run: &RunMetadata) -> Result<()> {
        let mut metadata = BTreeMap::new();
        metadata.insert("log_format".to_string(), LOG_FORMAT.to_string());
        metadata.insert(
            "program_version".to_string(),
            run.program_version.to_string(),
        );
        metadata.insert("scenario_hash".to_string(), run.scenario_hash.to_string());
        metadata.insert("seed".to_string(), run.seed.to_string());
        metadata.insert("rule".to_string(), run.rule.to_string());
        metadata.insert("material".to_string(), run.material.to_string());
        metadata.insert(
            TIME_SCALE_KEY.to_string(),
            self.options.time_scale.to_metadata(),
        );
        self.send(Command::Metadata(METADATA_NAME.to_string(), metadata))
    }

    /// Attach a file: `name` (e.g. `scenario.toml`), its media type (e.g.
    /// `application/toml`) and its bytes. Log and create times are 0 so
    /// that the same run gives the same bytes.
    pub fn attach(&mut self, name: &str, media_type: &str, bytes: &[u8]) -> Result<()> {
        self.send(Command::Attach(
            name.to_string(),
            media_type.to_string(),
            bytes.to_vec(),
        ))
    }

    /// Write the periodic box [0, `edge`]^3 (m) on `/box` at simulated time
    /// `time_s` (s); once per run, at t = 0.
    pub fn write_box(&mut self, time_s: f64, edge: f64) -> Result<()> {
        if !self.wants(Topic::Box) {
            return Ok(());
        }
        if !(edge.is_finite() && edge > 0.0) {
            return Err(Error::internal(format!(
                "MCAP log /box: box edge {edge} m is not a positive number"
            )));
        }
        let log_time = self.options.time_scale.log_time(time_s)?;
        let update = Box::new(box_update(log_time, edge));
        self.send(Command::Scene(Topic::Box, log_time, update))?;
        self.counts.boxes += 1;
        self.note_time(time_s);
        Ok(())
    }

    /// Write one `/spheres` frame at simulated time `time_s` (s): every
    /// particle at its position (m, stored as f64 bit for bit) as a sphere of
    /// the given `radius` (m), coloured by its speed relative to the rms
    /// speed of `velocities` (m/s). The writing thread ends the chunk with
    /// the frame and hands it to the operating system.
    pub fn write_frame(
        &mut self,
        time_s: f64,
        positions: &[DVec3],
        velocities: &[DVec3],
        radius: f64,
    ) -> Result<()> {
        self.send_frame(time_s, positions, velocities, radius, None)
    }

    /// [`McapLog::write_frame`] with every position wrapped into the
    /// periodic box `[0, box_edge)³` (m) by [`crate::engine::event_loop::wrap`]
    /// (what the engine's own positions go through) on the writing thread.
    pub fn write_wrapped_frame(
        &mut self,
        time_s: f64,
        positions: &[DVec3],
        velocities: &[DVec3],
        radius: f64,
        box_edge: f64,
    ) -> Result<()> {
        self.send_frame(time_s, positions, velocities, radius, Some(box_edge))
    }

    /// Check a frame, copy it into arrays the writing thread handed back (or
    /// new ones) and queue it.
    fn send_frame(
        &mut self,
        time_s: f64,
        positions: &[DVec3],
        velocities: &[DVec3],
        radius: f64,
        wrap_edge: Option<f64>,
    ) -> Result<()> {
        if !self.wants(Topic::Spheres) {
            return Ok(());
        }
        if positions.len() != velocities.len() {
            return Err(Error::internal(format!(
                "MCAP log /spheres: {} positions but {} velocities",
                positions.len(),
                velocities.len()
            )));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Error::internal(format!(
                "MCAP log /spheres: radius {radius} m is not a positive number"
            )));
        }
        let log_time = self.options.time_scale.log_time(time_s)?;
        let (mut copied_positions, mut copied_velocities) =
            self.spent.try_recv().unwrap_or_default();
        copied_positions.clear();
        copied_positions.extend_from_slice(positions);
        copied_velocities.clear();
        copied_velocities.extend_from_slice(velocities);
        self.send(Command::Frame(FrameCommand {
            log_time,
            positions: copied_positions,
            velocities: copied_velocities,
            radius,
            wrap_edge,
        }))?;
        self.counts.frames += 1;
        self.note_time(time_s);
        Ok(())
    }

    /// Write one statistics sample on `/stats`.
    pub fn write_stats(&mut self, record: &StatsRecord) -> Result<()> {
        if !self.wants(Topic::Stats) {
            return Ok(());
        }
        let json = record.to_json()?;
        let log_time = self.options.time_scale.log_time(record.time)?;
        self.send(Command::Message(Topic::Stats, log_time, json))?;
        self.counts.stats += 1;
        self.note_time(record.time);
        Ok(())
    }

    /// Write one sampled collision on `/collisions`.
    pub fn write_collision(&mut self, record: &CollisionRecord) -> Result<()> {
        if !self.wants(Topic::Collisions) {
            return Ok(());
        }
        let json = record.to_json()?;
        let log_time = self.options.time_scale.log_time(record.time)?;
        self.send(Command::Message(Topic::Collisions, log_time, json))?;
        self.counts.collisions += 1;
        self.note_time(record.time);
        Ok(())
    }

    /// Wait until everything handed to the log so far is written and given
    /// to the operating system (as after a frame: the current chunk ends).
    pub fn flush(&mut self) -> Result<()> {
        let (done, wait) = sync_channel(1);
        self.send(Command::Flush(done))?;
        if wait.recv().is_err() {
            return Err(self.stopped());
        }
        Ok(())
    }

    /// Close the log of a run that ended normally: the `edgas.end` record
    /// (`interrupted = false`), then the summary and indexes; waits for the
    /// writing thread and returns its first error, if any.
    pub fn finish(self) -> Result<()> {
        self.close(false)
    }

    /// Close the log of a run stopped by a signal: as [`McapLog::finish`]
    /// with `interrupted = true` in `edgas.end`.
    pub fn finish_interrupted(self) -> Result<()> {
        self.close(true)
    }

    fn close(mut self, interrupted: bool) -> Result<()> {
        let mut end = BTreeMap::new();
        end.insert("interrupted".to_string(), interrupted.to_string());
        end.insert("frames".to_string(), self.counts.frames.to_string());
        end.insert("stats".to_string(), self.counts.stats.to_string());
        end.insert("collisions".to_string(), self.counts.collisions.to_string());
        end.insert(
            "last_simulated_time_s".to_string(),
            format!("{:?}", self.last_time_s),
        );
        self.send(Command::Close(end))?;
        self.sender = None;
        self.join()
    }

    fn send(&mut self, command: Command) -> Result<()> {
        let Some(sender) = &self.sender else {
            return Err(Error::internal(format!(
                "MCAP log {}: the writer stopped after an earlier error",
                self.path.display()
            )));
        };
        if sender.send(command).is_err() {
            return Err(self.stopped());
        }
        Ok(())
    }

    /// The error of a writing thread that stopped early.
    fn stopped(&mut self) -> Error {
        self.sender = None;
        match self.join() {
            Err(error) => error,
            Ok(()) => Error::internal(format!(
                "MCAP log {}: the writer stopped early",
                self.path.display()
            )),
        }
    }

    fn join(&mut self) -> Result<()> {
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(Error::internal(format!(
                "MCAP log {}: the writer thread panicked",
                self.path.display()
            ))),
            None => Err(Error::internal(format!(
                "MCAP log {}: the writer already stopped",
                self.path.display()
            ))),
        }
    }

    fn note_time(&mut self, time_s: f64) {
        self.last_time_s = self.last_time_s.max(time_s);
    }
}

impl Drop for McapLog {
    fn drop(&mut self) {
        self.sender = None;
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_options_are_input_errors() {
        let options = LogOptions {
            zstd_level: 0,
            ..LogOptions::new()
        };
        let path = std::env::temp_dir().join("edgas-mcap-unit-bad-options.mcap");
        assert!(matches!(
            McapLog::create(&path, &options),
            Err(Error::Input(_))
        ));
        assert!(!path.exists());
    }
}
