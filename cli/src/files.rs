//! Reading configuration files, TOML or JSON, so that every refusal names
//! the field's full path whatever the format.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::Failure;

/// The file's text; a file that cannot be read is an I/O failure (exit 2).
pub fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path)
        .map_err(|e| Failure::usage(format!("cannot read {}: {e}", path.display())))
}

fn is_json(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// A parsed file: the typed value and the untyped tree it came from, kept
/// to name the full path of a field that the library refuses later (the
/// library's errors name the channel and the parameter, not the path).
pub struct Parsed<T> {
    pub value: T,
    pub tree: Value,
}

/// Parses `path` as JSON (by its extension) or TOML (anything else) into
/// `T`. A field the type refuses (misspelled, out of range, of the wrong
/// type) is reported with its full dotted path, in both formats: serde_json
/// alone names only a line and column, so both go through
/// `serde_path_to_error`.
pub fn parse<T: DeserializeOwned>(path: &Path) -> Result<Parsed<T>, Failure> {
    let text = read(path)?;
    parse_text(&text, is_json(path))
        .map_err(|e| Failure::refused(format!("{}: {e}", path.display())))
}

/// As [`parse`], on text.
pub fn parse_text<T: DeserializeOwned>(text: &str, json: bool) -> Result<Parsed<T>, String> {
    if json {
        let mut de = serde_json::Deserializer::from_str(text);
        let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let (path, inner) = (e.path().to_string(), e.into_inner());
            // a file cut short has no field to name: its path is only where
            // the parser stopped (serde_path_to_error writes `?` there)
            let path = if inner.is_eof() || path.contains('?') {
                String::new()
            } else {
                path
            };
            describe(
                &path,
                &strip_position(&inner.to_string()),
                Some(inner.line()),
            )
        })?;
        let tree: Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        Ok(Parsed { value, tree })
    } else {
        let de = toml::Deserializer::parse(text).map_err(|e| syntax(text, &e))?;
        let value: T = serde_path_to_error::deserialize(de).map_err(|e| {
            let mut path = e.path().to_string();
            let inner = e.into_inner();
            let line = inner.span().map(|s| line_of(text, s.start));
            // toml refuses an unknown key at its table: the key completes
            // the path, as serde_json's path does
            if let Some(key) = unknown_key(inner.message()) {
                path = if path.is_empty() || path == "." {
                    key.to_string()
                } else {
                    format!("{path}.{key}")
                };
            }
            describe(&path, inner.message(), line)
        })?;
        let table: toml::Table = toml::from_str(text).map_err(|e| syntax(text, &e))?;
        let tree = serde_json::to_value(table).map_err(|e| e.to_string())?;
        Ok(Parsed { value, tree })
    }
}

/// The one unknown key of toml's "unexpected keys in table: KEY,
/// available keys: ..." (several keys stay at the table's path).
fn unknown_key(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("unexpected keys in table: ")?;
    let keys = rest.split(", available keys").next()?;
    (!keys.contains(',')).then_some(keys.trim())
}

fn syntax(text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(s) => format!("line {}: {}", line_of(text, s.start), e.message()),
        None => e.message().to_string(),
    }
}

fn describe(path: &str, message: &str, line: Option<usize>) -> String {
    let at = line.map(|l| format!(" (line {l})")).unwrap_or_default();
    if path.is_empty() || path == "." {
        format!("{message}{at}")
    } else {
        format!("`{path}`{at}: {message}")
    }
}

/// serde_json appends " at line L column C" to its messages; the line is
/// reported beside the path instead.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The full paths in `tree` of the fields named `parameter`, under the
/// subtree `channel` when it is given: how a refusal of the library
/// (`angular channel: omega_o ...`) is located in the user's file
/// (`angular.observer.bandwidth.omega_o`).
pub fn locate(tree: &Value, channel: Option<&str>, parameter: &str) -> Vec<String> {
    let (root, prefix) = match channel {
        Some(c) => match tree.get(c) {
            Some(sub) => (sub, c.to_string()),
            None => return Vec::new(),
        },
        None => (tree, String::new()),
    };
    let mut found = Vec::new();
    walk(root, &prefix, parameter, &mut found);
    found
}

fn walk(v: &Value, at: &str, name: &str, found: &mut Vec<String>) {
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match v {
        Value::Object(map) => {
            for (k, sub) in map {
                // a parameter may itself be dotted (`load.inertia`)
                let path = join(k);
                if path == name || path.ends_with(&format!(".{name}")) {
                    found.push(path.clone());
                }
                walk(sub, &join(k), name, found);
            }
        }
        Value::Array(items) => {
            for (i, sub) in items.iter().enumerate() {
                walk(sub, &format!("{at}[{i}]"), name, found);
            }
        }
        _ => {}
    }
}

/// A library refusal in words, with the full path of the field it names
/// when the file has one such field (a default the file leaves out has
/// none: the library's channel and parameter are then the whole story).
pub fn refusal(file: &Path, tree: &Value, e: &adrc::Error) -> Failure {
    let paths = locate(tree, e.channel, e.parameter);
    let at = match paths.as_slice() {
        [one] => format!("`{one}`: "),
        [] => String::new(),
        many => format!(
            "one of {}: ",
            many.iter()
                .map(|p| format!("`{p}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    Failure::refused(format!("{}: {at}{e}", file.display()))
}
