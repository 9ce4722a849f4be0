//! A scenario document: the TOML file plus `--set` overrides, with the
//! location of every key (file:line:column, or the `--set` argument) so that
//! each error names what, where, and the allowed range.

use std::collections::HashMap;
use std::ops::Range;

use toml::Value;

use crate::{Error, Result};

/// The merged key tree of a scenario and where each key came from.
pub struct Document {
    /// the file as named by the user.
    pub file: String,
    text: String,
    table: toml::Table,
    spans: HashMap<Vec<String>, Range<usize>>,
    overrides: HashMap<Vec<String>, String>,
    /// keys placed by the program from elsewhere in the file (a `[study]`
    /// configuration's `[rule]` comes from `study.rules[r]`): messages about a
    /// key under `from` name the place and path under `origin`.
    aliases: Vec<Alias>,
}

/// Keys under `from` that stand for the keys under `origin` in the file.
struct Alias {
    from: Vec<String>,
    origin: Vec<String>,
    /// how `origin` is written in messages, e.g. `study.rules[0]`.
    shown: String,
}

fn record_spans(
    table: &toml::de::DeTable<'_>,
    prefix: &mut Vec<String>,
    spans: &mut HashMap<Vec<String>, Range<usize>>,
) {
    for (key, value) in table.iter() {
        prefix.push(key.get_ref().to_string());
        spans.insert(prefix.clone(), key.span());
        record_value_spans(value.get_ref(), prefix, spans);
        prefix.pop();
    }
}

/// Spans inside a value: the keys of a table, the elements of an array
/// (path component = the index) and the keys of inline tables in it.
fn record_value_spans(
    value: &toml::de::DeValue<'_>,
    prefix: &mut Vec<String>,
    spans: &mut HashMap<Vec<String>, Range<usize>>,
) {
    match value {
        toml::de::DeValue::Table(inner) => record_spans(inner, prefix, spans),
        toml::de::DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                prefix.push(i.to_string());
                spans.insert(prefix.clone(), item.span());
                record_value_spans(item.get_ref(), prefix, spans);
                prefix.pop();
            }
        }
        _ => {}
    }
}

/// The key path of a `--set` argument's key (`rule.restitution` →
/// `["rule", "restitution"]`), each part trimmed.
fn key_path(key: &str) -> Vec<String> {
    key.trim()
        .split('.')
        .map(|s| s.trim().to_string())
        .collect()
}

/// A dotted key path for messages; array indices as `[i]`
/// (`study.rules[0].kind`).
pub fn dotted(path: &[&str]) -> String {
    let mut out = String::new();
    for part in path {
        if !part.is_empty() && part.bytes().all(|b| b.is_ascii_digit()) {
            out.push_str(&format!("[{part}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            if part.contains('.') {
                // a quoted key, as TOML writes it: grid."initial.temperature"
                out.push_str(&format!("\"{part}\""));
            } else {
                out.push_str(part);
            }
        }
    }
    out
}

impl Document {
    /// Parse `text` (the contents of `file`); a syntax error names the line
    /// and column.
    pub fn parse(file: &str, text: String) -> Result<Self> {
        let table: toml::Table = toml::from_str(&text).map_err(|e| {
            let place = e
                .span()
                .map(|s| line_column(&text, s.start))
                .map(|(l, c)| format!("{file}:{l}:{c}"))
                .unwrap_or_else(|| file.to_string());
            Error::input(format!("{place}: invalid TOML: {}", e.message().trim()))
        })?;
        let mut spans = HashMap::new();
        if let Ok(de) = toml::de::DeTable::parse(&text) {
            record_spans(de.get_ref(), &mut Vec::new(), &mut spans);
        }
        Ok(Document {
            file: file.to_string(),
            text,
            table,
            spans,
            overrides: HashMap::new(),
            aliases: Vec::new(),
        })
    }

    /// Remove a top-level key (e.g. `[study]` from a configuration).
    pub fn remove(&mut self, key: &str) -> Option<Value> {
        self.table.remove(key)
    }

    /// Set the key at `path` (its parents must be tables or absent) to
    /// `value`, which the file gives at `origin` (a key path that may
    /// contain array indices) and messages write as `shown`; keys under
    /// `path` are then found under `origin`.
    pub fn place(&mut self, path: &[&str], value: Value, origin: &[&str], shown: &str) {
        let mut table = &mut self.table;
        for part in &path[..path.len() - 1] {
            let entry = table
                .entry(part.to_string())
                .or_insert_with(|| Value::Table(toml::Table::new()));
            if !entry.is_table() {
                *entry = Value::Table(toml::Table::new());
            }
            table = entry.as_table_mut().expect("made a table above");
        }
        table.insert(path[path.len() - 1].to_string(), value);
        self.aliases.push(Alias {
            from: path.iter().map(|s| s.to_string()).collect(),
            origin: origin.iter().map(|s| s.to_string()).collect(),
            shown: shown.to_string(),
        });
    }

    /// The alias whose `from` is the longest prefix of `path`.
    fn alias_of(&self, path: &[String]) -> Option<&Alias> {
        self.aliases
            .iter()
            .filter(|a| path.starts_with(&a.from))
            .max_by_key(|a| a.from.len())
    }

    /// `file:line:column` of the key at `path` in the file, if it is there.
    fn place_in_file(&self, path: &[String]) -> Option<String> {
        self.spans.get(path).map(|span| {
            let (l, c) = line_column(&self.text, span.start);
            format!("{}:{l}:{c}", self.file)
        })
    }

    /// Apply one `--set key.path=value` argument (value in TOML syntax).
    pub fn apply_override(&mut self, argument: &str) -> Result<()> {
        let bad = |why: String| Error::input(format!("--set {argument}: {why}"));
        let (key, value_text) = argument
            .split_once('=')
            .ok_or_else(|| bad("expected key.path=value".into()))?;
        let path = key_path(key);
        if path.iter().any(String::is_empty) {
            return Err(bad(format!(
                "`{}` is not a key path like rule.restitution",
                key.trim()
            )));
        }
        let parsed: toml::Table = toml::from_str(&format!("value = {value_text}")).map_err(|_| {
            bad(format!(
                "`{value_text}` is not a TOML value (numbers as is, strings in quotes: --set 'output.dir=\"out/x\"')"
            ))
        })?;
        let value = parsed.get("value").cloned().expect("parsed above");
        let mut table = &mut self.table;
        for (depth, part) in path[..path.len() - 1].iter().enumerate() {
            let entry = table
                .entry(part.clone())
                .or_insert_with(|| Value::Table(toml::Table::new()));
            table = entry.as_table_mut().ok_or_else(|| {
                bad(format!(
                    "`{}` is a value, not a section",
                    path[..=depth].join(".")
                ))
            })?;
        }
        table.insert(path[path.len() - 1].clone(), value);
        self.overrides.insert(path, argument.to_string());
        Ok(())
    }

    /// Record that the key of a `--set key.path=value` argument was set by
    /// that argument elsewhere (e.g. `study.rules`, applied to the
    /// study before its runs' documents are built), so that messages
    /// about keys placed from it ([`Document::place`]) name the argument
    /// instead of the file. The value is not applied here.
    pub fn note_override(&mut self, argument: &str) {
        if let Some((key, _)) = argument.split_once('=') {
            self.overrides.insert(key_path(key), argument.to_string());
        }
    }

    /// The `--set` argument that set `path` or one of its parents.
    fn override_of(&self, path: &[String]) -> Option<&String> {
        (1..=path.len())
            .rev()
            .find_map(|depth| self.overrides.get(&path[..depth]))
    }

    /// Where a key comes from: the `--set` argument, `file:line:column`, or
    /// just the file when the key is missing.
    pub fn locate(&self, path: &[&str]) -> String {
        let owned: Vec<String> = path.iter().map(|s| s.to_string()).collect();
        if let Some(argument) = self.override_of(&owned) {
            return format!("--set {argument}");
        }
        if let Some(alias) = self.alias_of(&owned) {
            // The key itself if the entry has it, else the entry.
            let mut origin = alias.origin.clone();
            origin.extend_from_slice(&owned[alias.from.len()..]);
            if let Some(argument) = self.override_of(&origin) {
                return format!("--set {argument}");
            }
            return self
                .place_in_file(&origin)
                .or_else(|| self.place_in_file(&alias.origin))
                .unwrap_or_else(|| self.file.clone());
        }
        self.place_in_file(&owned)
            .unwrap_or_else(|| self.file.clone())
    }

    /// A key path as messages write it: as given, or under an alias's
    /// origin (`study.rules[0].restitution` for `rule.restitution`).
    pub fn shown(&self, path: &[&str]) -> String {
        let owned: Vec<String> = path.iter().map(|s| s.to_string()).collect();
        let overridden = (1..=owned.len()).any(|d| self.overrides.contains_key(&owned[..d]));
        match self.alias_of(&owned) {
            Some(alias) if !overridden => {
                let rest: Vec<&str> = owned[alias.from.len()..]
                    .iter()
                    .map(String::as_str)
                    .collect();
                if rest.is_empty() {
                    alias.shown.clone()
                } else {
                    format!("{}.{}", alias.shown, dotted(&rest))
                }
            }
            _ => dotted(path),
        }
    }

    /// An input error about the key at `path`.
    pub fn error(&self, path: &[&str], message: impl std::fmt::Display) -> Error {
        Error::input(format!(
            "{}: {}: {message}",
            self.locate(path),
            self.shown(path)
        ))
    }

    /// The top-level table.
    pub fn root(&self) -> &toml::Table {
        &self.table
    }

    /// The value at `path`, if present.
    pub fn get(&self, path: &[&str]) -> Option<&Value> {
        let mut value: Option<&Value> = None;
        let mut table = &self.table;
        for (k, part) in path.iter().enumerate() {
            let v = table.get(*part)?;
            if k + 1 < path.len() {
                table = v.as_table()?;
            }
            value = Some(v);
        }
        value
    }

    /// A number at `path` (integers accepted), finite and satisfying
    /// `allowed`, described as `range` in the message.
    pub fn number(
        &self,
        path: &[&str],
        allowed: impl Fn(f64) -> bool,
        range: &str,
    ) -> Result<Option<f64>> {
        let Some(value) = self.get(path) else {
            return Ok(None);
        };
        let x = match value {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.error(
                    path,
                    format!("expected a number in {range}, found {}", describe(other)),
                ));
            }
        };
        if !x.is_finite() || !allowed(x) {
            return Err(self.error(path, format!("{x} is out of range: allowed {range}")));
        }
        Ok(Some(x))
    }

    /// An integer at `path` in `[min, max]`.
    pub fn integer(&self, path: &[&str], min: i64, max: i64) -> Result<Option<i64>> {
        let Some(value) = self.get(path) else {
            return Ok(None);
        };
        match value {
            Value::Integer(i) if (min..=max).contains(i) => Ok(Some(*i)),
            Value::Integer(i) => Err(self.error(
                path,
                format!("{i} is out of range: allowed integers in [{min}, {max}]"),
            )),
            other => Err(self.error(
                path,
                format!(
                    "expected an integer in [{min}, {max}], found {}",
                    describe(other)
                ),
            )),
        }
    }

    /// A string at `path`.
    pub fn string(&self, path: &[&str]) -> Result<Option<String>> {
        match self.get(path) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(other) => Err(self.error(
                path,
                format!("expected a string, found {}", describe(other)),
            )),
        }
    }
}

/// A value's type and text for messages.
fn describe(value: &Value) -> String {
    match value {
        Value::String(s) => format!("the string \"{s}\""),
        Value::Table(_) => "a table".into(),
        Value::Array(_) => "an array".into(),
        other => format!("{} {other}", other.type_str()),
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}
