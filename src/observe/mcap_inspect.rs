//! What an MCAP log holds, read from its summary section and indexes only
//! (the header, the footer, the summary, and the metadata records the
//! metadata index points to); messages are never scanned, so this costs the
//! same for a 1 kB and a 1 GB log.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use serde::Serialize;

use super::mcap_log::{METADATA_NAME, TIME_SCALE_KEY};
use super::mcap_time::TimeScale;
use crate::{Error, Result};

/// Largest header or metadata record read (bytes); a larger length field
/// means a corrupt file.
const MAX_RECORD: u64 = 64 * 1024 * 1024;

/// The summary of an MCAP log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogSummary {
    /// File size (bytes).
    pub file_bytes: u64,
    /// Header profile.
    pub profile: String,
    /// Header library (the writer).
    pub library: String,
    /// Messages in all channels.
    pub message_count: u64,
    /// Earliest and latest message log time (ticks), if any message.
    pub log_time_range: Option<(u64, u64)>,
    /// Log ticks per simulated second, from the `edgas` metadata (absent in
    /// a log not written by edgas).
    pub log_time_per_simulated_second: Option<f64>,
    /// The time range in simulated seconds, when the scale is known.
    pub simulated_time_range_s: Option<(f64, f64)>,
    /// Chunks, their compression, and their total compressed and
    /// uncompressed sizes (bytes).
    pub chunks: ChunkSummary,
    /// One entry per channel, ordered by topic.
    pub topics: Vec<TopicSummary>,
    /// Metadata records in file order.
    pub metadata: Vec<MetadataSummary>,
    /// Attachments in file order (their bytes are not read).
    pub attachments: Vec<AttachmentSummary>,
}

/// Chunk statistics of a log.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ChunkSummary {
    /// Number of chunks.
    pub count: u64,
    /// Compression names used (e.g. `zstd`).
    pub compression: Vec<String>,
    /// Compressed bytes of all chunks.
    pub compressed_bytes: u64,
    /// Uncompressed bytes of all chunks.
    pub uncompressed_bytes: u64,
}

/// One channel of a log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TopicSummary {
    /// Topic name, e.g. `/spheres`.
    pub topic: String,
    /// Channel id.
    pub channel_id: u16,
    /// Message encoding, e.g. `protobuf`.
    pub message_encoding: String,
    /// Schema name, e.g. `foxglove.SceneUpdate` (empty without schema).
    pub schema_name: String,
    /// Schema encoding, e.g. `protobuf` or `jsonschema`.
    pub schema_encoding: String,
    /// Messages on this channel (from the statistics record).
    pub message_count: u64,
}

/// One metadata record of a log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetadataSummary {
    /// Record name, e.g. `edgas`.
    pub name: String,
    /// Its key-value pairs.
    pub entries: BTreeMap<String, String>,
}

/// One attachment of a log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AttachmentSummary {
    /// Attachment name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size of its data (bytes).
    pub bytes: u64,
    /// Log time (ticks).
    pub log_time: u64,
}

impl LogSummary {
    /// Read the summary of the log at `path`. A missing, unreadable,
    /// truncated or corrupt file is an input error naming the path and what
    /// is wrong with it.
    pub fn read(path: &Path) -> Result<LogSummary> {
        let bad = |what: String| Error::input(format!("{}: {what}", path.display()));
        let mut file =
            File::open(path).map_err(|e| bad(format!("cannot open the MCAP file: {e}")))?;
        let file_metadata = file
            .metadata()
            .map_err(|e| bad(format!("cannot read the MCAP file: {e}")))?;
        if file_metadata.is_dir() {
            return Err(bad("is a directory, not an MCAP file".to_string()));
        }
        let file_bytes = file_metadata.len();
        let header = read_header(&mut file).map_err(bad)?;
        if !ends_with_magic(&mut file, file_bytes) {
            return Err(bad(UNCLOSED.to_string()));
        }
        let summary = read_summary(&mut file, file_bytes)
            .map_err(|e| bad(format!("not a valid MCAP file ({e})")))?
            .ok_or_else(|| {
                bad(
                    "the MCAP file has no summary section: the writer did not close it \
                     (killed run?); its completed chunks are still readable by a streaming \
                     reader"
                        .to_string(),
                )
            })?;
        let stats = summary.stats.clone().unwrap_or_default();

        let mut topics: Vec<TopicSummary> = summary
            .channels
            .values()
            .map(|channel| TopicSummary {
                topic: channel.topic.clone(),
                channel_id: channel.id,
                message_encoding: channel.message_encoding.clone(),
                schema_name: channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                schema_encoding: channel
                    .schema
                    .as_ref()
                    .map(|s| s.encoding.clone())
                    .unwrap_or_default(),
                message_count: stats
                    .channel_message_counts
                    .get(&channel.id)
                    .copied()
                    .unwrap_or(0),
            })
            .collect();
        topics.sort_by(|a, b| (&a.topic, a.channel_id).cmp(&(&b.topic, b.channel_id)));

        let mut metadata = Vec::with_capacity(summary.metadata_indexes.len());
        for index in &summary.metadata_indexes {
            let record = read_record(&mut file, index.offset, index.length, file_bytes)
                .map_err(|e| bad(format!("metadata record {:?}: {e}", index.name)))?;
            match record {
                RecordCopy::Metadata(name, entries) => {
                    metadata.push(MetadataSummary { name, entries })
                }
                RecordCopy::Other => {
                    return Err(bad(format!(
                        "metadata index {:?} points at another kind of record",
                        index.name
                    )));
                }
            }
        }

        let attachments = summary
            .attachment_indexes
            .iter()
            .map(|index| AttachmentSummary {
                name: index.name.clone(),
                media_type: index.media_type.clone(),
                bytes: index.data_size,
                log_time: index.log_time,
            })
            .collect();

        let mut compression: Vec<String> = summary
            .chunk_indexes
            .iter()
            .map(|c| c.compression.clone())
            .collect();
        compression.sort();
        compression.dedup();
        let chunks = ChunkSummary {
            count: summary.chunk_indexes.len() as u64,
            compression,
            compressed_bytes: summary
                .chunk_indexes
                .iter()
                .map(|c| c.compressed_size)
                .sum(),
            uncompressed_bytes: summary
                .chunk_indexes
                .iter()
                .map(|c| c.uncompressed_size)
                .sum(),
        };

        let log_time_range =
            (stats.message_count > 0).then_some((stats.message_start_time, stats.message_end_time));
        let scale = metadata
            .iter()
            .find(|m| m.name == METADATA_NAME)
            .and_then(|m| m.entries.get(TIME_SCALE_KEY))
            .and_then(|text| TimeScale::from_metadata(text));
        let simulated_time_range_s = scale
            .zip(log_time_range)
            .map(|(scale, (start, end))| (scale.seconds(start), scale.seconds(end)));

        Ok(LogSummary {
            file_bytes,
            profile: header.0,
            library: header.1,
            message_count: stats.message_count,
            log_time_range,
            log_time_per_simulated_second: scale.map(|s| s.ticks_per_second()),
            simulated_time_range_s,
            chunks,
            topics,
            metadata,
            attachments,
        })
    }

    /// The metadata record called `name`, if any (the last one of that name).
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .rev()
            .find(|m| m.name == name)
            .map(|m| &m.entries)
    }

    /// The summary of `topic`, if the log has that channel.
    pub fn topic(&self, topic: &str) -> Option<&TopicSummary> {
        self.topics.iter().find(|t| t.topic == topic)
    }
}

const UNCLOSED: &str = "the MCAP file was not closed (no summary or footer at its end: \
    killed run or copy in progress?); its completed chunks can still be read by a streaming \
    reader";

/// Whether the file ends with the MCAP magic, as a closed file does.
fn ends_with_magic(file: &mut File, file_bytes: u64) -> bool {
    let mut end = [0u8; 8];
    file_bytes >= 16
        && file.seek(SeekFrom::Start(file_bytes - 8)).is_ok()
        && file.read_exact(&mut end).is_ok()
        && end == mcap::MAGIC
}

/// Profile and library of the header record that follows the magic.
fn read_header(file: &mut File) -> std::result::Result<(String, String), String> {
    let mut start = [0u8; 8 + 1 + 8];
    file.read_exact(&mut start)
        .map_err(|_| "too short to be an MCAP file".to_string())?;
    if &start[..8] != mcap::MAGIC {
        return Err("not an MCAP file (no MCAP magic at its start)".to_string());
    }
    let length = u64::from_le_bytes(start[9..17].try_into().expect("8 bytes"));
    if start[8] != mcap::records::op::HEADER || length > MAX_RECORD {
        return Err("not a valid MCAP file (no header record after the magic)".to_string());
    }
    let mut body = vec![0u8; length as usize];
    file.read_exact(&mut body)
        .map_err(|_| "not a valid MCAP file (truncated header)".to_string())?;
    match mcap::parse_record(start[8], &body) {
        Ok(Record::Header(header)) => Ok((header.profile, header.library)),
        _ => Err("not a valid MCAP file (unreadable header record)".to_string()),
    }
}

/// The summary section through the footer, or `None` if the file has none
/// (it ends at its data section or before).
fn read_summary(file: &mut File, file_bytes: u64) -> mcap::McapResult<Option<mcap::Summary>> {
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(file_bytes)
            .with_record_length_limit(MAX_RECORD as usize),
    );
    while let Some(event) = reader.next_event() {
        match event? {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n))?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let position = file.seek(to)?;
                reader.notify_seeked(position);
            }
        }
    }
    Ok(reader.finish())
}

enum RecordCopy {
    Metadata(String, BTreeMap<String, String>),
    Other,
}

/// The record of `length` bytes (opcode and length field included) at
/// `offset`.
fn read_record(
    file: &mut File,
    offset: u64,
    length: u64,
    file_bytes: u64,
) -> std::result::Result<RecordCopy, String> {
    if !(9..=MAX_RECORD).contains(&length) || offset.saturating_add(length) > file_bytes {
        return Err("index points outside the file".to_string());
    }
    let mut bytes = vec![0u8; length as usize];
    file.seek(SeekFrom::Start(offset))
        .and_then(|_| file.read_exact(&mut bytes))
        .map_err(|e| format!("cannot read it: {e}"))?;
    let body_length = u64::from_le_bytes(bytes[1..9].try_into().expect("8 bytes"));
    if body_length != length - 9 {
        return Err("index length does not match the record".to_string());
    }
    match mcap::parse_record(bytes[0], &bytes[9..]) {
        Ok(Record::Metadata(m)) => Ok(RecordCopy::Metadata(m.name, m.metadata)),
        Ok(_) => Ok(RecordCopy::Other),
        Err(e) => Err(format!("unreadable record: {e}")),
    }
}
