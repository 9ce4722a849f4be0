//! Reading an edgas MCAP log back into plain numbers: the `/spheres`
//! positions, the `/stats` and `/collisions` records. Streams the whole file
//! in order, so it also reads the log of a killed run up to its last
//! complete chunk. For what a log holds without reading its messages, see
//! [`super::mcap_inspect`].

use std::path::Path;

use foxglove::Decode;
use foxglove::messages::SceneUpdate;
use glam::DVec3;

use super::mcap_options::Topic;
use super::mcap_records::{CollisionRecord, StatsRecord};
use super::mcap_scene::GAS_ENTITY;
use crate::{Error, Result};

/// One `/spheres` frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Log time (ticks; see [`super::mcap_time::TimeScale`]).
    pub log_time: u64,
    /// Particle positions (m), exactly as written.
    pub positions: Vec<DVec3>,
    /// Particle diameters (m).
    pub diameters: Vec<f64>,
}

/// The messages of a log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogContents {
    /// `/spheres` frames in file order.
    pub frames: Vec<Frame>,
    /// `/stats` records in file order.
    pub stats: Vec<StatsRecord>,
    /// `/collisions` records in file order.
    pub collisions: Vec<CollisionRecord>,
    /// False when the file ended early (a killed run): everything up to the
    /// last complete chunk is above.
    pub complete: bool,
}

/// Read every message of the log at `path`. A missing or unreadable file,
/// or one that is not MCAP, is an input error; a message that does not
/// decode as its topic's schema is an internal error (the writer's fault).
pub fn read_log(path: &Path) -> Result<LogContents> {
    let bytes = std::fs::read(path)
        .map_err(|e| Error::input(format!("cannot read {}: {e}", path.display())))?;
    let stream = mcap::MessageStream::new(&bytes)
        .map_err(|e| Error::input(format!("{}: not a valid MCAP file ({e})", path.display())))?;
    let mut contents = LogContents {
        complete: true,
        ..LogContents::default()
    };
    let bad = |topic: &str, e: &dyn std::fmt::Display| {
        Error::internal(format!(
            "{}: a {topic} message does not decode: {e}",
            path.display()
        ))
    };
    for message in stream {
        let Ok(message) = message else {
            contents.complete = false;
            break;
        };
        let topic = message.channel.topic.as_str();
        if topic == Topic::Spheres.name() {
            let update = SceneUpdate::decode(&message.data[..]).map_err(|e| bad(topic, &e))?;
            let gas = update
                .entities
                .iter()
                .find(|e| e.id == GAS_ENTITY)
                .ok_or_else(|| bad(topic, &"no entity `gas`"))?;
            let mut positions = Vec::with_capacity(gas.spheres.len());
            let mut diameters = Vec::with_capacity(gas.spheres.len());
            for sphere in &gas.spheres {
                let p = sphere
                    .pose
                    .and_then(|pose| pose.position)
                    .unwrap_or_default();
                positions.push(DVec3::new(p.x, p.y, p.z));
                diameters.push(sphere.size.unwrap_or_default().x);
            }
            contents.frames.push(Frame {
                log_time: message.log_time,
                positions,
                diameters,
            });
        } else if topic == Topic::Stats.name() {
            let record = serde_json::from_slice(&message.data).map_err(|e| bad(topic, &e))?;
            contents.stats.push(record);
        } else if topic == Topic::Collisions.name() {
            let record = serde_json::from_slice(&message.data).map_err(|e| bad(topic, &e))?;
            contents.collisions.push(record);
        }
    }
    Ok(contents)
}
