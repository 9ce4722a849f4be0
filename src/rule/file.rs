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
    let file: TableFile = match parse_canonical(bytes) {
        Some(file) => file,
        None => match serde_json::from_slice(bytes) {
            Ok(file) => file,
            Err(parse) => return Err(explain(bytes, parse)),
        },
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

/// The marker before the data rows in the layout [`to_json`] writes.
const DATA_MARK: &str = "\n  \"data\": [\n";

/// Fast path for a file in exactly the layout [`to_json`] writes: the data
/// rows are parsed with the standard library's float parser (correctly
/// rounded, like serde_json with `float_roundtrip`, hence the same bits but
/// about twice as fast), the header with serde_json. Anything unexpected
/// gives `None`, and the caller parses the whole file with serde_json, which
/// also explains the errors. A raw newline cannot occur inside a JSON
/// string, and the header has no other key `data` at this indentation, so
/// the first `DATA_MARK` is the start of the data.
fn parse_canonical(bytes: &[u8]) -> Option<TableFile> {
    let text = std::str::from_utf8(bytes).ok()?;
    let at = text.find(DATA_MARK)?;
    let body = text[at + DATA_MARK.len()..].strip_suffix("  ]\n}\n")?;
    let mut data = Vec::with_capacity(body.len() / 96 + 1);
    let mut lines = body.split_terminator('\n').peekable();
    while let Some(line) = lines.next() {
        let last = lines.peek().is_none();
        let line = line.strip_prefix("    [")?;
        let line = if last { line } else { line.strip_suffix(',')? };
        // Byte-wise split: the fields are short, a memchr per field costs more.
        let mut fields = line.strip_suffix(']')?.as_bytes().split(|&b| b == b',');
        let mut row = [0.0; 5];
        for slot in &mut row {
            *slot = float_token(fields.next()?)?;
        }
        if fields.next().is_some() {
            return None;
        }
        data.push(row);
    }
    let header = format!("{}\n  \"data\": []\n}}", &text[..at]);
    let mut file: TableFile = serde_json::from_str(&header).ok()?;
    file.data = data;
    Some(file)
}

/// A JSON number with a fraction or an exponent (integer tokens are left
/// to serde_json, which reads `-0` as +0.0), as an f64.
fn float_token(b: &[u8]) -> Option<f64> {
    let mut i = usize::from(b.first() == Some(&b'-'));
    let digits = |i: &mut usize| {
        let start = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i > start
    };
    if b.get(i) == Some(&b'0') {
        i += 1;
    } else if !digits(&mut i) {
        return None;
    }
    let mut float = false;
    if b.get(i) == Some(&b'.') {
        i += 1;
        if !digits(&mut i) {
            return None;
        }
        float = true;
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        if !digits(&mut i) {
            return None;
        }
        float = true;
    }
    if i != b.len() || !float {
        return None;
    }
    std::str::from_utf8(b).ok()?.parse().ok()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_tokens_follow_the_json_grammar() {
        // Reference: the JSON number grammar (RFC 8259 §6); integer tokens
        // are deliberately left to serde_json.
        for (token, value) in [
            ("1.5", Some(1.5)),
            ("-0.0", Some(-0.0)),
            ("2.5e-7", Some(2.5e-7)),
            ("1E+3", Some(1e3)),
            ("0.1", Some(0.1)),
            ("1e300", Some(1e300)),
        ] {
            assert_eq!(float_token(token.as_bytes()), value, "{token}");
        }
        for token in [
            "", "-", "1", "-0", "+1.0", ".5", "1.", "01.0", "1.0e", "NaN", "inf", "1.0 ", "0x1p3",
        ] {
            assert_eq!(float_token(token.as_bytes()), None, "{token:?}");
        }
    }

    #[test]
    fn fast_path_gives_the_bits_of_the_full_parser() {
        // Reference: serde_json (float_roundtrip) on the whole file.
        let pair = crate::contact::Pair::equal(0.1, 1140.0).unwrap();
        let law = crate::contact::NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap();
        let mut options = crate::rule::BuildOptions::new(0.01, 10.0);
        options.resolution = Some((8, 8));
        options.random_checks = 10;
        let table = crate::rule::build(&pair, &law, &options, None).unwrap();
        let text = to_json(&table).unwrap();
        let fast = parse_canonical(text.as_bytes()).expect("canonical layout");
        let full: TableFile = serde_json::from_str(&text).unwrap();
        assert_eq!(fast.data.len(), table.entries());
        for (a, b) in fast.data.iter().zip(&full.data) {
            for k in 0..5 {
                assert_eq!(a[k].to_bits(), b[k].to_bits());
            }
        }
        assert_eq!(fast.provenance, full.provenance);
        assert_eq!(fast.grid, full.grid);
        assert_eq!(fast.checksum, full.checksum);
        // A layout it does not expect goes to the full parser.
        let edited = text.replacen("    [", "    [ ", 1);
        assert!(parse_canonical(edited.as_bytes()).is_none());
        assert!(parse_canonical(&text.as_bytes()[..text.len() - 3]).is_none());
    }
}
