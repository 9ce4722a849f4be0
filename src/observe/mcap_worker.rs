//! The thread that encodes, compresses and writes an MCAP log, so that the
//! run's thread only copies the positions and velocities into arrays this
//! thread hands back (about 0.1 ms per frame of 10^4 particles instead of
//! about 3 ms; BENCHMARKS.md, "MCAP logs"). This thread computes the colour levels.
//!
//! It takes commands in order from one channel, so the file's bytes do not
//! depend on timing. It stops at the first error and returns it; the handle
//! ([`super::mcap_log::McapLog`]) reports it at its next call.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, SyncSender};

use foxglove::Encode;
use foxglove::messages::SceneUpdate;
use glam::DVec3;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions, Writer};

use super::mcap_options::{LogOptions, Topic};
use super::mcap_records::{
    COLLISION_SCHEMA, COLLISION_SCHEMA_NAME, STATS_SCHEMA, STATS_SCHEMA_NAME,
};
use super::mcap_wire::{encode_spheres_frame, speed_levels_into};
use crate::engine::event_loop::wrap;
use crate::{Error, Result};

/// One thing to write, in file order.
pub(super) enum Command {
    /// A metadata record.
    Metadata(String, BTreeMap<String, String>),
    /// An attachment: name, media type, bytes.
    Attach(String, String, Vec<u8>),
    /// A scene update (the box) on a topic at a log time.
    Scene(Topic, u64, Box<SceneUpdate>),
    /// A `/spheres` frame. Ends
    /// the chunk and hands the bytes to the operating system.
    Frame(FrameCommand),
    /// An encoded message on a topic at a log time.
    Message(Topic, u64, Vec<u8>),
    /// Write out everything so far, then answer.
    Flush(SyncSender<()>),
    /// Write the end record, the summary and the footer, hand the bytes to
    /// the operating system, and stop.
    Close(BTreeMap<String, String>),
}

/// A `/spheres` frame to encode.
pub(super) struct FrameCommand {
    pub log_time: u64,
    /// m; wrapped into `[0, wrap_edge)³` first when `wrap_edge` is given.
    pub positions: Vec<DVec3>,
    /// m/s, for the colour levels.
    pub velocities: Vec<DVec3>,
    /// sphere radius, m.
    pub radius: f64,
    /// periodic box edge, m.
    pub wrap_edge: Option<f64>,
}

/// A frame's position and velocity arrays, handed back to the run's
/// thread once encoded so that it reuses them.
pub(super) type FrameBuffers = (Vec<DVec3>, Vec<DVec3>);

/// The writing side of a log.
pub(super) struct Worker {
    writer: Writer<BufWriter<File>>,
    path: PathBuf,
    channels: [Option<u16>; 4],
    sequences: [u32; 4],
    buffer: Vec<u8>,
    levels: Vec<u8>,
    /// deletes the log this one replaces.
    old_log_removal: Option<std::thread::JoinHandle<()>>,
}

impl Worker {
    /// Create the file and write the header, schemas and channels. An
    /// unwritable path is an input error naming it.
    pub(super) fn create(path: &Path, options: &LogOptions) -> Result<Worker> {
        let old_log_removal = remove_old_log(path);
        let file = File::create(path).map_err(|e| {
            Error::input(format!("cannot write the MCAP log {}: {e}", path.display()))
        })?;
        let internal = |e: mcap::McapError| {
            Error::internal(format!("writing MCAP log {}: {e}", path.display()))
        };
        let write_options = WriteOptions::new()
            .profile("")
            .library(format!("edgas {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(Compression::Zstd))
            .compression_level(options.zstd_level)
            // No zstd worker threads: the file's bytes must not depend on
            // the core count (zstd's multi-threaded framing differs from its
            // single-threaded one). This thread already runs beside the run.
            .compression_threads(0)
            .chunk_size(Some(options.chunk_size));
        let mut writer = write_options
            .create(BufWriter::new(file))
            .map_err(internal)?;
        let mut channels = [None; 4];
        for topic in Topic::ALL {
            if !options.topics.contains(topic) {
                continue;
            }
            let (name, encoding, data, message_encoding) = schema_of(topic);
            let schema = writer
                .add_schema(&name, &encoding, &data)
                .map_err(internal)?;
            let id = writer
                .add_channel(schema, topic.name(), &message_encoding, &BTreeMap::new())
                .map_err(internal)?;
            channels[topic as usize] = Some(id);
        }
        Ok(Worker {
            writer,
            path: path.to_path_buf(),
            channels,
            sequences: [0; 4],
            buffer: Vec::new(),
            levels: Vec::new(),
            old_log_removal,
        })
    }

    /// Apply commands until `Close` or until the handle goes away (then the
    /// file is closed with its summary but without the end record). The
    /// arrays of each frame go back through `spent` once it is encoded.
    pub(super) fn run(
        mut self,
        commands: Receiver<Command>,
        spent: Sender<FrameBuffers>,
    ) -> Result<()> {
        while let Ok(command) = commands.recv() {
            if let Command::Close(end) = command {
                return self.close(Some(end));
            }
            self.apply(command, &spent)?;
        }
        self.close(None)
    }

    fn apply(&mut self, command: Command, spent: &Sender<FrameBuffers>) -> Result<()> {
        match command {
            Command::Metadata(name, metadata) => self.write_metadata(name, metadata),
            Command::Attach(name, media_type, data) => {
                let attachment = Attachment {
                    log_time: 0,
                    create_time: 0,
                    name,
                    media_type,
                    data: data.into(),
                };
                let result = self.writer.attach(&attachment);
                result.map_err(|e| self.internal(e))
            }
            Command::Scene(topic, log_time, update) => {
                let mut buffer = std::mem::take(&mut self.buffer);
                buffer.clear();
                update
                    .encode(&mut buffer)
                    .map_err(|e| Error::internal(format!("encoding {}: {e}", topic.name())))?;
                let result = self.write(topic, log_time, &buffer);
                self.buffer = buffer;
                result
            }
            Command::Frame(FrameCommand {
                log_time,
                mut positions,
                velocities,
                radius,
                wrap_edge,
            }) => {
                if let Some(l) = wrap_edge {
                    for r in positions.iter_mut() {
                        *r = DVec3::new(wrap(r.x, l), wrap(r.y, l), wrap(r.z, l));
                    }
                }
                let mut buffer = std::mem::take(&mut self.buffer);
                speed_levels_into(&velocities, &mut self.levels);
                encode_spheres_frame(&mut buffer, log_time, &positions, &self.levels, radius);
                // The run's thread may have stopped listening: nothing lost.
                let _ = spent.send((positions, velocities));
                let result = self.write(Topic::Spheres, log_time, &buffer);
                self.buffer = buffer;
                result?;
                let flushed = self.writer.flush();
                flushed.map_err(|e| self.internal(e))
            }
            Command::Message(topic, log_time, data) => self.write(topic, log_time, &data),
            Command::Flush(done) => {
                let flushed = self.writer.flush();
                flushed.map_err(|e| self.internal(e))?;
                let _ = done.send(());
                Ok(())
            }
            Command::Close(_) => unreachable!("handled in run"),
        }
    }

    fn write_metadata(&mut self, name: String, metadata: BTreeMap<String, String>) -> Result<()> {
        let record = Metadata { name, metadata };
        let result = self.writer.write_metadata(&record);
        result.map_err(|e| self.internal(e))
    }

    fn write(&mut self, topic: Topic, log_time: u64, data: &[u8]) -> Result<()> {
        let Some(channel_id) = self.channels[topic as usize] else {
            return Ok(());
        };
        let sequence = &mut self.sequences[topic as usize];
        let header = MessageHeader {
            channel_id,
            sequence: *sequence,
            log_time,
            publish_time: log_time,
        };
        *sequence = sequence.wrapping_add(1);
        let result = self.writer.write_to_known_channel(&header, data);
        result.map_err(|e| self.internal(e))
    }

    fn close(mut self, end: Option<BTreeMap<String, String>>) -> Result<()> {
        if let Some(end) = end {
            self.write_metadata(super::mcap_log::END_METADATA_NAME.to_string(), end)?;
        }
        if let Some(removal) = self.old_log_removal.take() {
            let _ = removal.join();
        }
        let finished = self.writer.finish();
        finished.map_err(|e| self.internal(e))?;
        // `into_inner` flushes the buffer: every byte is then with the
        // operating system, which keeps it if this process is killed. No
        // fsync: it would add the disk's write-back of the whole log (about
        // 0.3 s for 88 MB, BENCHMARKS.md) to the run's wall time and only
        // guards against a machine crash, which the run's other outputs are
        // not guarded against either.
        let path = self.path.clone();
        self.writer.into_inner().into_inner().map_err(|e| {
            Error::internal(format!(
                "writing MCAP log {}: {}",
                path.display(),
                e.error()
            ))
        })?;
        Ok(())
    }

    fn internal(&self, error: mcap::McapError) -> Error {
        Error::internal(format!("writing MCAP log {}: {error}", self.path.display()))
    }
}

/// Move a writable regular file at `path` (the log of an earlier run) out
/// of the way instead of letting `File::create` truncate it: on ext4,
/// truncating a large file costs its block release (≈ 60–80 ms for 88 MB)
/// and makes the close of the rewritten file start the write-back of all
/// of it (`auto_da_alloc`, ≈ 100 ms for 88 MB), both on the run's wall
/// time. The old file is renamed to a hidden name beside it and deleted by
/// a thread of its own (joined at close), so the block release overlaps
/// the run. Anything else (missing, a directory, read-only) is left for
/// `File::create` to report.
fn remove_old_log(path: &Path) -> Option<std::thread::JoinHandle<()>> {
    let metadata = std::fs::symlink_metadata(path).ok()?;
    if !metadata.is_file() || metadata.permissions().readonly() {
        return None;
    }
    let name = path.file_name()?.to_string_lossy();
    let aside = path.with_file_name(format!(".{name}.old-{}", std::process::id()));
    if std::fs::rename(path, &aside).is_err() {
        let _ = std::fs::remove_file(path);
        return None;
    }
    let removal = std::thread::Builder::new()
        .name("edgas-mcap-rm".to_string())
        .spawn({
            let aside = aside.clone();
            move || {
                let _ = std::fs::remove_file(aside);
            }
        });
    match removal {
        Ok(handle) => Some(handle),
        Err(_) => {
            let _ = std::fs::remove_file(aside);
            None
        }
    }
}

/// Schema name, schema encoding, schema data and message encoding of a topic.
fn schema_of(topic: Topic) -> (String, String, Vec<u8>, String) {
    match topic {
        Topic::Spheres | Topic::Box => {
            let schema = SceneUpdate::get_schema()
                .expect("foxglove.SceneUpdate carries its protobuf schema");
            (
                schema.name,
                schema.encoding,
                schema.data.into_owned(),
                SceneUpdate::get_message_encoding(),
            )
        }
        Topic::Stats => json_schema(STATS_SCHEMA_NAME, STATS_SCHEMA),
        Topic::Collisions => json_schema(COLLISION_SCHEMA_NAME, COLLISION_SCHEMA),
    }
}

fn json_schema(name: &str, schema: &str) -> (String, String, Vec<u8>, String) {
    (
        name.to_string(),
        "jsonschema".to_string(),
        schema.as_bytes().to_vec(),
        "json".to_string(),
    )
}
