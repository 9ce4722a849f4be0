//! The table file: versioned JSON, a readable header (format, version,
//! provenance, grid) followed by one row of tabulated quantities per node,
//! and an FNV-1a checksum of the data bits. Numbers are written in the
//! shortest form that reads back to the same f64 (serde_json with
//! `float_roundtrip`), so save → load is bit-exact. Writes are atomic.

use super::table::{GridSpec, Provenance, QUANTITIES, RuleTable};
use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// The `format` field of every table file.
pub const FORMAT: &str = "edgas-rule-table";
/// The file version this program reads and writes.
pub const VERSION: u64 = 1;

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    format: String,
    version: u64,
    provenance: Provenance,
    grid: GridSpec,
    quantities: Vec<String>,
    checksum: String,
    data: Vec<[f64; 5]>,
}

/// Just the identification, to explain a file that does not parse.
#[derive(serde::Deserialize)]
struct Probe {
    format: Option<String>,
    version: Option<serde_json::Value>,
}

fn checksum(rows: impl Iterator<Item = [f64; 5]>) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for row in rows {
        for v in row {
            for byte in v.to_bits().to_le_bytes() {
                hash ^= byte as u64;
                hash = hash.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    format!("fnv1a64:{hash:016x}")
}

fn rows(table: &RuleTable) -> impl Iterator<Item = [f64; 5]> + '_ {
    table
        .values
        .iter()
        .zip(&table.eps_n)
        .map(|(v, &n)| [v[0], v[1], v[2], v[3], n])
}

/// The file's text.
pub fn to_json(table: &RuleTable) -> Result<String> {
    let mut s = String::with_capacity(64 * table.entries() + 4096);
    s.push_str("{\n");
    s.push_str(&format!(
        "  \"format\": \"{FORMAT}\",\n  \"version\": {VERSION},\n"
    ));
    s.push_str(&format!(
        "  \"provenance\": {},\n",
        indent(&pretty(&table.provenance)?)
    ));
    s.push_str(&format!("  \"grid\": {},\n", indent(&pretty(&table.grid)?)));
    s.push_str(&format!(
        "  \"quantities\": {},\n",
        serde_json::to_string(&QUANTITIES).map_err(|e| Error::internal(format!("JSON: {e}")))?
    ));
    s.push_str(&format!("  \"checksum\": \"{}\",\n", checksum(rows(table))));
    s.push_str("  \"data\": [\n");
    let n = table.entries();
    for (k, row) in rows(table).enumerate() {
        s.push_str("    ");
        s.push_str(
            &serde_json::to_string(&row).map_err(|e| Error::internal(format!("JSON: {e}")))?,
        );
        s.push_str(if k + 1 < n { ",\n" } else { "\n" });
    }
    s.push_str("  ]\n}\n");
    Ok(s)
}

/// Pretty JSON of a header part.
fn pretty<T: serde::Serialize>(value: &T) -> Result<String> {
    serde_json::to_string_pretty(value).map_err(|e| Error::internal(format!("JSON: {e}")))
}

fn indent(text: &str) -> String {
    text.replace('\n', "\n  ")
}

/// Write `table` to `path` atomically (temp file in the same folder, rename).
pub fn save(table: &RuleTable, path: &Path) -> Result<()> {
    let text = to_json(table)?;
    write_atomically(path, text.as_bytes())
}

/// Write `bytes` to `path` through a temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, path));
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::internal(format!("writing {}: {e}", path.display()))
    })
}

/// Read a table file. Every problem (unreadable, corrupt, truncated, wrong
/// format or version, inconsistent grid, checksum mismatch, invalid model)
/// is an [`Error::Input`] naming the file and the problem.
pub fn load(path: &Path) -> Result<RuleTable> {
    let name = path.display();
    let bytes =
        std::fs::read(path).map_err(|e| Error::input(format!("cannot read table {name}: {e}")))?;
    from_slice(&bytes).map_err(|e| Error::input(format!("table {name}: {e}")))
}

/// Parse a table from the bytes of a file (errors without the file name).
pub fn from_slice(bytes: &[u8]) -> Result<RuleTable> {
    let file: TableFile = match serde_json::from_slice(bytes) {
        Ok(file) => file,
        Err(parse) => return Err(explain(bytes, parse)),
    };
    if file.format != FORMAT {
        return Err(Error::input(format!(
            "not an edgas rule table (format is '{}', expected '{FORMAT}')",
            file.format
        )));
    }
    if file.version != VERSION {
        return Err(Error::input(format!(
            "version {} is not supported (this program reads version {VERSION})",
            file.version
        )));
    }
    if file.quantities != QUANTITIES {
        return Err(Error::input(format!(
            "quantities {:?} do not match {QUANTITIES:?}",
            file.quantities
        )));
    }
    let sum = checksum(file.data.iter().copied());
    if sum != file.checksum {
        return Err(Error::input(format!(
            "checksum mismatch (file says {}, data give {sum}): the data were modified or corrupted",
            file.checksum
        )));
    }
    let values = file.data.iter().map(|r| [r[0], r[1], r[2], r[3]]).collect();
    let eps_n = file.data.iter().map(|r| r[4]).collect();
    RuleTable::from_parts(file.provenance, file.grid, values, eps_n)
        .map_err(|e| Error::input(format!("invalid table: {e}")))
}

fn explain(bytes: &[u8], parse: serde_json::Error) -> Error {
    use serde_json::error::Category;
    if let Ok(probe) = serde_json::from_slice::<Probe>(bytes) {
        if probe.format.as_deref() != Some(FORMAT) {
            return Error::input(format!(
                "not an edgas rule table (format is {:?}, expected '{FORMAT}')",
                probe.format
            ));
        }
        if probe.version != Some(serde_json::Value::from(VERSION)) {
            return Error::input(format!(
                "version {} is not supported (this program reads version {VERSION})",
                probe
                    .version
                    .map(|v| v.to_string())
                    .unwrap_or_else(|| "missing".into())
            ));
        }
    }
    match parse.classify() {
        Category::Eof => Error::input(format!("the file is truncated ({parse})")),
        Category::Syntax => Error::input(format!("the file is corrupt: not valid JSON ({parse})")),
        _ => Error::input(format!("the file does not hold a valid table: {parse}")),
    }
}
