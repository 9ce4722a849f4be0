//! What an MCAP log records and how: its topics, the topic subset, the
//! time scale, chunking and compression.

use super::mcap_time::TimeScale;
use crate::{Error, Result};

/// A topic of the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/spheres`: the particles as `foxglove.SceneUpdate` frames.
    Spheres,
    /// `/box`: the box edges, once.
    Box,
    /// `/stats`: statistics samples.
    Stats,
    /// `/collisions`: sampled collisions.
    Collisions,
}

impl Topic {
    /// Every topic, in the order channels are created.
    pub const ALL: [Topic; 4] = [Topic::Spheres, Topic::Box, Topic::Stats, Topic::Collisions];

    /// The topic's name, e.g. `/spheres`.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Spheres => "/spheres",
            Topic::Box => "/box",
            Topic::Stats => "/stats",
            Topic::Collisions => "/collisions",
        }
    }

    /// The topic of a name (with or without the leading `/`); an unknown
    /// name is an input error listing the allowed ones.
    pub fn parse(name: &str) -> Result<Topic> {
        let bare = name.strip_prefix('/').unwrap_or(name);
        Topic::ALL
            .into_iter()
            .find(|topic| &topic.name()[1..] == bare)
            .ok_or_else(|| {
                Error::input(format!(
                    "unknown MCAP topic {name:?}; allowed: /spheres, /box, /stats, /collisions"
                ))
            })
    }

    pub(super) fn index(self) -> usize {
        self as usize
    }
}

/// Which topics a log records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TopicSet([bool; 4]);

impl TopicSet {
    /// Every topic.
    pub fn all() -> TopicSet {
        TopicSet([true; 4])
    }

    /// No topic.
    pub fn none() -> TopicSet {
        TopicSet([false; 4])
    }

    /// The topics named (see [`Topic::parse`]); duplicates are harmless.
    pub fn parse<S: AsRef<str>>(names: &[S]) -> Result<TopicSet> {
        let mut set = TopicSet::none();
        for name in names {
            set = set.with(Topic::parse(name.as_ref())?);
        }
        Ok(set)
    }

    /// This set plus `topic`.
    pub fn with(mut self, topic: Topic) -> TopicSet {
        self.0[topic.index()] = true;
        self
    }

    /// This set without `topic`.
    pub fn without(mut self, topic: Topic) -> TopicSet {
        self.0[topic.index()] = false;
        self
    }

    /// Whether `topic` is in the set.
    pub fn contains(&self, topic: Topic) -> bool {
        self.0[topic.index()]
    }
}

impl Default for TopicSet {
    fn default() -> Self {
        TopicSet::all()
    }
}

/// How a log is written.
#[derive(Clone, Debug, PartialEq)]
pub struct LogOptions {
    /// Topics recorded; writes to the others are no-ops.
    pub topics: TopicSet,
    /// Simulated time to log time (see [`TimeScale::for_run`]).
    pub time_scale: TimeScale,
    /// Target uncompressed chunk size (bytes); a frame larger than this is
    /// one chunk of its own.
    pub chunk_size: u64,
    /// zstd level (1 … 22). Default 1: on gas frames level 3 gives the same
    /// size at 1.4–1.7 times the cost (BENCHMARKS.md, "Tried and not kept").
    pub zstd_level: u32,
}

impl LogOptions {
    /// Default chunk size: 1 MiB, the mcap crate's default.
    pub const DEFAULT_CHUNK_SIZE: u64 = 1024 * 1024;
    /// Default zstd level.
    pub const DEFAULT_ZSTD_LEVEL: u32 = 1;

    /// All topics, the natural time scale, default chunks and compression.
    pub fn new() -> LogOptions {
        LogOptions {
            topics: TopicSet::all(),
            time_scale: TimeScale::NATURAL,
            chunk_size: Self::DEFAULT_CHUNK_SIZE,
            zstd_level: Self::DEFAULT_ZSTD_LEVEL,
        }
    }

    /// Default options with the time scale for a run of `duration_s`
    /// simulated seconds and `records` evenly spaced records.
    pub fn for_run(duration_s: f64, records: u64) -> Result<LogOptions> {
        Ok(LogOptions {
            time_scale: TimeScale::for_run(duration_s, records)?,
            ..LogOptions::new()
        })
    }

    pub(super) fn check(&self) -> Result<()> {
        if self.chunk_size == 0 {
            return Err(Error::input(
                "MCAP chunk size is 0; it must be at least 1 byte",
            ));
        }
        if !(1..=22).contains(&self.zstd_level) {
            return Err(Error::input(format!(
                "MCAP zstd level is {}; allowed 1 to 22",
                self.zstd_level
            )));
        }
        Ok(())
    }
}

impl Default for LogOptions {
    fn default() -> Self {
        LogOptions::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names_parse_with_or_without_slash() {
        assert_eq!(Topic::parse("/spheres").unwrap(), Topic::Spheres);
        assert_eq!(Topic::parse("stats").unwrap(), Topic::Stats);
        let error = Topic::parse("/velocities").unwrap_err();
        assert!(matches!(error, Error::Input(_)));
        assert!(error.to_string().contains("/collisions"));
    }

    #[test]
    fn topic_sets_hold_what_was_named() {
        let set = TopicSet::parse(&["/spheres", "stats", "/spheres"]).unwrap();
        assert!(set.contains(Topic::Spheres) && set.contains(Topic::Stats));
        assert!(!set.contains(Topic::Box) && !set.contains(Topic::Collisions));
        assert!(!TopicSet::all().without(Topic::Box).contains(Topic::Box));
    }
}
