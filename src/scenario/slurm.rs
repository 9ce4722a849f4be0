//! The `[slurm]` section of a study file (docs/slurm.md): how
//! `edgas study FILE --slurm` asks Slurm for its array tasks. It is read
//! and checked with the study (bad values are bad input before anything
//! is written) and removed from every run's scenario, so that it changes
//! no run's hash. `edgas run` refuses it.

use std::path::PathBuf;

use toml::Value;

use super::document::Document;
use crate::Result;

/// Keys of `[slurm]`. `source` is written by `--slurm` into the frozen
/// copy of a study (the original file, whose folder relative paths are
/// resolved from).
pub const SLURM_KEYS: &[&str] = &[
    "partition",
    "account",
    "qos",
    "time",
    "memory",
    "runs_per_task",
    "max_parallel",
    "extra",
    "source",
];
/// Largest `runs_per_task` and `max_parallel`.
pub const MAX_COUNT: i64 = 1_000_000;
/// Longest `time` a task may ask for: 365 days, in seconds.
pub const MAX_TIME: u64 = 365 * 86_400;
/// Largest `memory`: 64 TB, in MB.
pub const MAX_MEMORY_MB: u64 = 64 * 1024 * 1024;

/// The `[slurm]` section, checked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlurmSection {
    pub partition: Option<String>,
    pub account: Option<String>,
    pub qos: Option<String>,
    /// per task, s (None: estimated).
    pub time: Option<u64>,
    /// per task, MB (None: estimated).
    pub memory: Option<u64>,
    /// runs per array task (default 1).
    pub runs_per_task: usize,
    /// the `%T` throttle (None: no throttle).
    pub max_parallel: Option<usize>,
    /// lines copied into both scripts.
    pub extra: Vec<String>,
    /// the original study file of a frozen copy.
    pub source: Option<PathBuf>,
}

/// Read and check `[slurm]` of `doc` (defaults without the section).
pub fn section(doc: &Document) -> Result<SlurmSection> {
    let mut out = SlurmSection {
        runs_per_task: 1,
        ..SlurmSection::default()
    };
    let Some(value) = doc.get(&["slurm"]) else {
        return Ok(out);
    };
    let Some(table) = value.as_table() else {
        return Err(doc.error(&["slurm"], "expected a section (table)"));
    };
    for key in table.keys() {
        if !SLURM_KEYS.contains(&key.as_str()) {
            return Err(doc.error(
                &["slurm", key],
                format!(
                    "unknown key; allowed: {}",
                    SLURM_KEYS[..SLURM_KEYS.len() - 1].join(", ")
                ),
            ));
        }
    }
    let name = |key: &str| -> Result<Option<String>> {
        let Some(s) = doc.string(&["slurm", key])? else {
            return Ok(None);
        };
        if s.is_empty()
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c))
        {
            return Err(doc.error(
                &["slurm", key],
                format!(
                    "\"{s}\" is not a Slurm name: allowed a non-empty string of letters, digits and _ - . ,"
                ),
            ));
        }
        Ok(Some(s))
    };
    out.partition = name("partition")?;
    out.account = name("account")?;
    out.qos = name("qos")?;
    if let Some(v) = doc.get(&["slurm", "time"]) {
        let seconds = match v {
            Value::Integer(m) if *m >= 1 => Some(*m as u64 * 60),
            Value::String(s) => parse_time(s),
            _ => None,
        };
        match seconds {
            Some(s) if (1..=MAX_TIME).contains(&s) => out.time = Some(s),
            _ => {
                return Err(doc.error(
                    &["slurm", "time"],
                    format!(
                        "{v} is not a time limit: allowed minutes as an integer ≥ 1, or a string \"MM\", \"MM:SS\", \"HH:MM:SS\", \"D-HH\", \"D-HH:MM\", \"D-HH:MM:SS\", up to 365 days"
                    ),
                ));
            }
        }
    }
    if let Some(v) = doc.get(&["slurm", "memory"]) {
        let mb = match v {
            Value::Integer(m) if *m >= 1 => Some(*m as u64),
            Value::String(s) => parse_memory(s),
            _ => None,
        };
        match mb {
            Some(m) if (1..=MAX_MEMORY_MB).contains(&m) => out.memory = Some(m),
            _ => {
                return Err(doc.error(
                    &["slurm", "memory"],
                    format!(
                        "{v} is not a memory size: allowed MB as an integer ≥ 1, or a string with a unit, \"500M\", \"4G\", \"1T\" (whole numbers)"
                    ),
                ));
            }
        }
    }
    if let Some(n) = doc.integer(&["slurm", "runs_per_task"], 1, MAX_COUNT)? {
        out.runs_per_task = n as usize;
    }
    out.max_parallel = doc
        .integer(&["slurm", "max_parallel"], 1, MAX_COUNT)?
        .map(|n| n as usize);
    if let Some(v) = doc.get(&["slurm", "extra"]) {
        let bad = || {
            doc.error(
                &["slurm", "extra"],
                "expected an array of strings, each one line (copied into both scripts)",
            )
        };
        let Some(items) = v.as_array() else {
            return Err(bad());
        };
        for item in items {
            match item.as_str() {
                Some(s) if !s.contains(['\n', '\r']) => out.extra.push(s.to_string()),
                _ => return Err(bad()),
            }
        }
    }
    out.source = doc.string(&["slurm", "source"])?.map(PathBuf::from);
    Ok(out)
}

/// A Slurm time limit in seconds: "MM", "MM:SS", "HH:MM:SS", "D-HH",
/// "D-HH:MM", "D-HH:MM:SS".
pub fn parse_time(s: &str) -> Option<u64> {
    let number = |t: &str| -> Option<u64> {
        (!t.is_empty() && t.chars().all(|c| c.is_ascii_digit()))
            .then(|| t.parse().ok())
            .flatten()
    };
    let (days, rest) = match s.split_once('-') {
        Some((d, rest)) => (Some(number(d)?), rest),
        None => (None, s),
    };
    let parts: Vec<u64> = rest.split(':').map(number).collect::<Option<_>>()?;
    let seconds = match (days, parts.as_slice()) {
        (None, [m]) => m * 60,
        (None, [m, s]) if *s < 60 => m * 60 + s,
        (None, [h, m, s]) | (Some(_), [h, m, s]) if *m < 60 && *s < 60 => h * 3600 + m * 60 + s,
        (Some(_), [h]) => h * 3600,
        (Some(_), [h, m]) if *m < 60 => h * 3600 + m * 60,
        _ => return None,
    };
    seconds.checked_add(days.unwrap_or(0).checked_mul(86_400)?)
}

/// A Slurm time limit as "D-HH:MM:SS".
pub fn format_time(seconds: u64) -> String {
    let (d, r) = (seconds / 86_400, seconds % 86_400);
    format!("{d}-{:02}:{:02}:{:02}", r / 3600, (r % 3600) / 60, r % 60)
}

/// A memory size in MB: "500M", "4G", "1T" or "2048" (MB).
pub fn parse_memory(s: &str) -> Option<u64> {
    let (digits, factor) = match s.chars().last()? {
        'K' | 'k' => (&s[..s.len() - 1], 0),
        'M' | 'm' => (&s[..s.len() - 1], 1),
        'G' | 'g' => (&s[..s.len() - 1], 1024),
        'T' | 't' => (&s[..s.len() - 1], 1024 * 1024),
        _ => (s, 1),
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let n: u64 = digits.parse().ok()?;
    if factor == 0 {
        return Some(n.div_ceil(1024));
    }
    n.checked_mul(factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_times_and_sizes_parse_as_slurm_reads_them() {
        assert_eq!(parse_time("30"), Some(1800));
        assert_eq!(parse_time("30:15"), Some(1815));
        assert_eq!(parse_time("2:00:05"), Some(7205));
        assert_eq!(parse_time("1-2"), Some(93_600));
        assert_eq!(parse_time("1-02:03"), Some(93_780));
        assert_eq!(parse_time("1-02:03:04"), Some(93_784));
        for bad in ["", "1:60", "a", "1-", "-1", "1:2:3:4", "1.5"] {
            assert_eq!(parse_time(bad), None, "{bad}");
        }
        assert_eq!(format_time(93_784), "1-02:03:04");
        assert_eq!(parse_memory("500M"), Some(500));
        assert_eq!(parse_memory("4G"), Some(4096));
        assert_eq!(parse_memory("2048"), Some(2048));
        assert_eq!(parse_memory("1500K"), Some(2));
        for bad in ["", "G", "4.5G", "4X", "-1"] {
            assert_eq!(parse_memory(bad), None, "{bad}");
        }
    }
}
