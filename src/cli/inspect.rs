//! `edgas inspect`: what an MCAP log holds, from its summary and indexes.

use std::fmt::Write as _;
use std::path::PathBuf;

use edgas::observe::mcap_inspect::LogSummary;
use edgas::{Error, Result};

#[derive(clap::Args)]
pub struct InspectArgs {
    /// The MCAP log to inspect (e.g. run.mcap).
    pub log: PathBuf,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn inspect(args: InspectArgs) -> Result<()> {
    let summary = LogSummary::read(&args.log)?;
    let text = if args.json {
        let mut json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Error::internal(format!("encoding the summary as JSON: {e}")))?;
        json.push('\n');
        json
    } else {
        render(&args.log, &summary)
    };
    print!("{text}");
    Ok(())
}

/// The summary as text for a person.
fn render(path: &std::path::Path, s: &LogSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "file         {} ({} bytes, written by {})",
        path.display(),
        s.file_bytes,
        if s.library.is_empty() {
            "?"
        } else {
            &s.library
        }
    );
    let _ = writeln!(
        out,
        "messages     {} in {} topics; {} chunks ({}), {} bytes compressed of {}",
        s.message_count,
        s.topics.len(),
        s.chunks.count,
        if s.chunks.compression.is_empty() {
            "none".to_string()
        } else {
            s.chunks.compression.join(", ")
        },
        s.chunks.compressed_bytes,
        s.chunks.uncompressed_bytes
    );
    match (s.log_time_range, s.simulated_time_range_s) {
        (Some((a, b)), Some((ta, tb))) => {
            let _ = writeln!(
                out,
                "time         log {a} .. {b} ticks = simulated {} .. {} s \
                 ({:e} ticks per simulated second)",
                seconds(ta),
                seconds(tb),
                s.log_time_per_simulated_second.unwrap_or(f64::NAN)
            );
        }
        (Some((a, b)), None) => {
            let _ = writeln!(
                out,
                "time         log {a} .. {b} ticks (no edgas time scale)"
            );
        }
        _ => {
            let _ = writeln!(out, "time         no messages");
        }
    }
    let _ = writeln!(out, "topics");
    for t in &s.topics {
        let schema = if t.schema_name.is_empty() {
            "(no schema)".to_string()
        } else {
            format!("{} [{}]", t.schema_name, t.schema_encoding)
        };
        let _ = writeln!(
            out,
            "  {:<12} {:>10} messages  {} as {}",
            t.topic, t.message_count, schema, t.message_encoding
        );
    }
    let _ = writeln!(out, "metadata");
    for m in &s.metadata {
        let _ = writeln!(out, "  {}", m.name);
        for (key, value) in &m.entries {
            let _ = writeln!(out, "    {key} = {value}");
        }
    }
    let _ = writeln!(out, "attachments");
    for a in &s.attachments {
        let _ = writeln!(out, "  {}  {}  {} bytes", a.name, a.media_type, a.bytes);
    }
    out
}

/// A time in seconds, plain for ordinary magnitudes, in e-notation otherwise.
fn seconds(t: f64) -> String {
    if t == 0.0 || (1e-3..1e6).contains(&t.abs()) {
        format!("{t}")
    } else {
        format!("{t:e}")
    }
}
