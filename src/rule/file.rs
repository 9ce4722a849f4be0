//! The table file: versioned JSON with a readable header (format, version,
//! provenance, grid, quantities, encoding, checksum) and the bulk numbers in
//! one compact field (docs/rule-table.md, format version 2):
//!
//! - `data`: base64 (RFC 4648, standard alphabet, padded) of the
//!   little-endian IEEE-754 bytes of every node's five quantities
//!   ([`QUANTITIES`] order), node by node, eccentricity fastest. The bits are
//!   stored as they are, so save → load is bit-exact by construction.
//! - `checksum`: `fnv1a64w:` + 16 hex digits, FNV-1a 64 over the data's
//!   little-endian u64 words (one xor-multiply per f64 rather than per byte;
//!   a flipped bit anywhere changes it), so an edited or corrupted file is
//!   detected and reported.
//!
//! Version 1 (one JSON array of decimal numbers per node) took ≈ 120 ms to
//! read for 10^5 entries; a version-1 file is refused with a hint to rebuild
//! it (a cached one is rebuilt automatically). Writes are atomic.

use super::table::{GridSpec, Provenance, QUANTITIES, RuleTable};
use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// The `format` field of every table file.
pub const FORMAT: &str = "edgas-rule-table";
/// The file version this program reads and writes.
pub const VERSION: u64 = 2;
/// The `encoding` field: how `data` holds the numbers.
pub const ENCODING: &str = "base64-f64-le";

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile<'a> {
    format: String,
    version: u64,
    provenance: Provenance,
    grid: GridSpec,
    quantities: Vec<String>,
    encoding: String,
    checksum: String,
    #[serde(borrow)]
    data: std::borrow::Cow<'a, str>,
}

/// Just the identification, to explain a file that does not parse.
#[derive(serde::Deserialize)]
struct Probe {
    format: Option<String>,
    version: Option<serde_json::Value>,
}

/// FNV-1a 64 over little-endian u64 words.
fn checksum(words: impl Iterator<Item = u64>) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        hash ^= w;
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("fnv1a64w:{hash:016x}")
}

fn rows(table: &RuleTable) -> impl Iterator<Item = [f64; 5]> + '_ {
    table
        .values
        .iter()
        .zip(&table.eps_n)
        .map(|(v, &n)| [v[0], v[1], v[2], v[3], n])
}

/// The file's text: the pretty-printed header, then the data on one line.
pub fn to_json(table: &RuleTable) -> Result<String> {
    let mut bytes = Vec::with_capacity(40 * table.entries());
    for row in rows(table) {
        for v in row {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    let sum = checksum(
        bytes
            .chunks_exact(8)
            .map(|w| u64::from_le_bytes(w.try_into().expect("8 bytes"))),
    );
    let mut s = String::with_capacity(bytes.len() * 4 / 3 + 8192);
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
    s.push_str(&format!("  \"encoding\": \"{ENCODING}\",\n"));
    s.push_str(&format!("  \"checksum\": \"{sum}\",\n"));
    s.push_str("  \"data\": \"");
    base64_encode(&bytes, &mut s);
    s.push_str("\"\n}\n");
    Ok(s)
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard padded base64 of `bytes`, appended to `out`.
fn base64_encode(bytes: &[u8], out: &mut String) {
    let mut buf = Vec::with_capacity(bytes.len().div_ceil(3) * 4);
    let mut chunks = bytes.chunks_exact(3);
    for c in &mut chunks {
        let n = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        for shift in [18, 12, 6, 0] {
            buf.push(ALPHABET[(n >> shift) as usize & 63]);
        }
    }
    let rest = chunks.remainder();
    if !rest.is_empty() {
        let b1 = rest.get(1).copied().unwrap_or(0);
        let n = (u32::from(rest[0]) << 16) | (u32::from(b1) << 8);
        buf.push(ALPHABET[(n >> 18) as usize & 63]);
        buf.push(ALPHABET[(n >> 12) as usize & 63]);
        buf.push(if rest.len() == 2 {
            ALPHABET[(n >> 6) as usize & 63]
        } else {
            b'='
        });
        buf.push(b'=');
    }
    out.push_str(std::str::from_utf8(&buf).expect("base64 is ASCII"));
}

/// Pairs of base64 characters (first in the low byte) to their 12 bits;
/// `PAIR_INVALID` where either is outside the alphabet.
fn pair_table() -> &'static [u16] {
    static TABLE: std::sync::OnceLock<Vec<u16>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut single = [None; 256];
        for (i, &c) in ALPHABET.iter().enumerate() {
            single[c as usize] = Some(i as u16);
        }
        (0..65536usize)
            .map(|k| match (single[k & 0xff], single[k >> 8]) {
                (Some(a), Some(b)) => (a << 6) | b,
                _ => PAIR_INVALID,
            })
            .collect()
    })
}

const PAIR_INVALID: u16 = 0x8000;

/// The inverse of [`base64_encode`]; `None` for any character outside the
/// alphabet, a length that is not a multiple of 4, or misplaced padding.
fn base64_decode(text: &[u8]) -> Option<Vec<u8>> {
    const INVALID: u8 = 0xff;
    let mut table = [INVALID; 256];
    for (i, &c) in ALPHABET.iter().enumerate() {
        table[c as usize] = i as u8;
    }
    if !text.len().is_multiple_of(4) {
        return None;
    }
    let pad = text
        .iter()
        .rev()
        .take(2)
        .take_while(|&&c| c == b'=')
        .count();
    let body = &text[..text.len() - pad];
    let full = body.len() / 4;
    let mut out = vec![0u8; full * 3];
    let quads = body.chunks_exact(4);
    let pairs = pair_table();
    let mut bad = 0u16;
    for (q, o) in quads.clone().zip(out.chunks_exact_mut(3)) {
        let hi = pairs[usize::from(u16::from_le_bytes([q[0], q[1]]))];
        let lo = pairs[usize::from(u16::from_le_bytes([q[2], q[3]]))];
        bad |= hi | lo;
        let n = (u32::from(hi) << 12) | u32::from(lo);
        o[0] = (n >> 16) as u8;
        o[1] = (n >> 8) as u8;
        o[2] = n as u8;
    }
    if bad & PAIR_INVALID != 0 {
        return None;
    }
    let rest = quads.remainder();
    match (rest.len(), pad) {
        (0, 0) => {}
        (2, 2) | (3, 1) => {
            let mut n = 0u32;
            for (k, &ch) in rest.iter().enumerate() {
                let v = table[ch as usize];
                if v == INVALID {
                    return None;
                }
                n |= u32::from(v) << (18 - 6 * k);
            }
            out.push((n >> 16) as u8);
            if rest.len() == 3 {
                out.push((n >> 8) as u8);
            }
        }
        _ => return None,
    }
    Some(out)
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
        return Err(wrong_version(&file.version.to_string()));
    }
    if file.quantities != QUANTITIES {
        return Err(Error::input(format!(
            "quantities {:?} do not match {QUANTITIES:?}",
            file.quantities
        )));
    }
    if file.encoding != ENCODING {
        return Err(Error::input(format!(
            "encoding '{}' is not supported (expected '{ENCODING}')",
            file.encoding
        )));
    }
    let raw = base64_decode(file.data.as_bytes()).ok_or_else(|| {
        Error::input(
            "the file is corrupt: data is not valid base64 (the data were modified or corrupted)",
        )
    })?;
    let n = file.grid.entries();
    let width = QUANTITIES.len();
    if raw.len() != 8 * width * n {
        return Err(Error::input(format!(
            "the data hold {} bytes, the grid needs {} ({n} entries of {width} f64): the file is truncated or corrupt",
            raw.len(),
            8 * width * n
        )));
    }
    let words: Vec<u64> = raw
        .chunks_exact(8)
        .map(|w| u64::from_le_bytes(w.try_into().expect("8 bytes")))
        .collect();
    let sum = checksum(words.iter().copied());
    if sum != file.checksum {
        return Err(Error::input(format!(
            "checksum mismatch (file says {}, data give {sum}): the data were modified or corrupted",
            file.checksum
        )));
    }
    let mut values = Vec::with_capacity(n);
    let mut eps_n = Vec::with_capacity(n);
    for row in words.chunks_exact(width) {
        values.push([
            f64::from_bits(row[0]),
            f64::from_bits(row[1]),
            f64::from_bits(row[2]),
            f64::from_bits(row[3]),
        ]);
        eps_n.push(f64::from_bits(row[4]));
    }
    RuleTable::from_parts(file.provenance, file.grid, values, eps_n)
        .map_err(|e| Error::input(format!("invalid table: {e}")))
}

/// The error for a file of another version, with the way out.
fn wrong_version(found: &str) -> Error {
    Error::input(format!(
        "version {found} is not supported (this program reads version {VERSION}); \
         rebuild the table with `edgas table build` (tables cached for `table = \"auto\"` are rebuilt automatically)"
    ))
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
            return wrong_version(
                &probe
                    .version
                    .map(|v| v.to_string())
                    .unwrap_or_else(|| "missing".into()),
            );
        }
    }
    match parse.classify() {
        Category::Eof => Error::input(format!("the file is truncated ({parse})")),
        Category::Syntax => Error::input(format!("the file is corrupt: not valid JSON ({parse})")),
        _ => Error::input(format!("the file does not hold a valid table: {parse}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_vectors_and_round_trips() {
        // Reference: the test vectors of RFC 4648 §10.
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut s = String::new();
            base64_encode(plain.as_bytes(), &mut s);
            assert_eq!(s, coded);
            assert_eq!(base64_decode(coded.as_bytes()).unwrap(), plain.as_bytes());
        }
        for bad in ["Zg=", "Z===", "Zm9v!", "Zm=v", "Zh==x", "===="] {
            assert!(base64_decode(bad.as_bytes()).is_none(), "{bad}");
        }
        // Every byte value survives (reference: identity).
        let all: Vec<u8> = (0..=255u8).chain((0..=255u8).rev()).collect();
        let mut s = String::new();
        base64_encode(&all, &mut s);
        assert_eq!(base64_decode(s.as_bytes()).unwrap(), all);
    }
}
