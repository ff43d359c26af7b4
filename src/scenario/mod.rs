//! Scenario files: TOML -> `--set` overrides -> raw serde mirror -> validated [`Scenario`].
//!
//! Errors point at the place to fix: a TOML syntax or type error carries toml's own line
//! and column; a range error names the file, the line of the offending key (looked up in
//! the original text) and the dotted field, or says that the value came from `--set`.

pub mod raw;
pub mod spec;
pub mod validate;

pub use raw::RawScenario;
pub use spec::*;

use std::path::{Path, PathBuf};

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type or an unknown key (toml's message carries line and column).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's message.
        message: String,
    },
    /// A value out of range.
    #[error("{}{}: {field}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the key in the file, if it was written there.
        line: Option<usize>,
        /// Dotted field path.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A malformed `--set`.
    #[error("--set {arg}: {message}")]
    Set {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

/// A loaded scenario: the validated values, and the resolved raw form for the manifest.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The scenario as written plus overrides and the defaults that validation chose.
    pub resolved: RawScenario,
}

/// Reads, overrides and validates a scenario file. `sets` are `PATH=VALUE` strings.
pub fn load(path: &Path, sets: &[String]) -> Result<Loaded, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    load_str(&text, path, sets)
}

/// As [`load`], from text; `path` is only used in messages.
pub fn load_str(text: &str, path: &Path, sets: &[String]) -> Result<Loaded, ScenarioError> {
    let parse_err = |message: String| ScenarioError::Parse {
        path: path.to_path_buf(),
        message: message.trim_end().to_string(),
    };
    let mut raw: RawScenario = if sets.is_empty() {
        // From the text itself, so that type errors carry their line and column.
        toml::from_str(text).map_err(|e| parse_err(e.to_string()))?
    } else {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        let mut root = toml::Value::Table(table);
        for arg in sets {
            apply_set(&mut root, arg)?;
        }
        let raw: RawScenario = root.try_into().map_err(|e: toml::de::Error| {
            parse_err(format!(
                "after --set {}: {}",
                sets.join(" --set "),
                e.message()
            ))
        })?;
        raw
    };
    let set_paths: Vec<String> = sets
        .iter()
        .filter_map(|s| s.split_once('=').map(|(p, _)| p.trim().to_string()))
        .collect();
    let scenario = validate::validate(&mut raw).map_err(|e| {
        let from_set = set_paths
            .iter()
            .any(|p| e.field == *p || e.field.starts_with(&format!("{p}.")));
        let line = if from_set {
            None
        } else {
            line_of(text, &e.field)
        };
        ScenarioError::Invalid {
            path: path.to_path_buf(),
            line,
            field: e.field,
            message: if from_set {
                format!("{} (value given by --set)", e.message)
            } else {
                e.message
            },
        }
    })?;
    Ok(Loaded {
        scenario,
        resolved: raw,
    })
}

/// Applies one `PATH=VALUE` override to the TOML tree.
fn apply_set(root: &mut toml::Value, arg: &str) -> Result<(), ScenarioError> {
    let err = |message: String| ScenarioError::Set {
        arg: arg.to_string(),
        message,
    };
    let (path, value) = arg
        .split_once('=')
        .ok_or_else(|| err("expected PATH=VALUE, e.g. accelerometer.bits=8".into()))?;
    let path = path.trim();
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err(format!(
            "\"{path}\" is not a dotted path like arm.segments.0.duration_s"
        )));
    }
    let doc: toml::Table = format!("v = {value}").parse().map_err(|_| {
        err(format!(
            "{value} is not a TOML value (numbers as 8 or 2.5, strings in quotes as \"x\", arrays as [1.0, 2.0])"
        ))
    })?;
    // One value only: a newline and a `[table]` or `key = ...` would otherwise be
    // parsed into this throwaway document and slip other keys past the path.
    if doc.len() != 1 {
        return Err(err(format!(
            "{value:?} is more than one TOML value (a newline followed by a table or key)"
        )));
    }
    let new_value = doc
        .get("v")
        .cloned()
        .ok_or_else(|| err("empty value".into()))?;
    let mut cur: &mut toml::Value = root;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let so_far = parts[..=i].join(".");
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), new_value);
                    return Ok(());
                }
                t.entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| {
                    err(format!(
                        "{so_far}: {part} is not an index into the array at this place"
                    ))
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    err(format!(
                        "{so_far}: index {idx} is past the end (the array has {len} elements)"
                    ))
                })?;
                if last {
                    *slot = new_value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(err(format!(
                    "{}: is a value, not a table or array",
                    parts[..i].join(".")
                )));
            }
        };
    }
    unreachable!("the loop returns at the last path element")
}

/// The 1-based line where a dotted field is written in the TOML text, if it is.
pub fn line_of(text: &str, field: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let doc = DeTable::parse(text).ok()?;
    let parts = field.split('.');
    let mut span = doc.span();
    let mut table: Option<&DeTable> = Some(doc.get_ref());
    let mut array: Option<&toml::de::DeArray> = None;
    for part in parts {
        let value = if let Some(t) = table {
            let (_, v) = t.iter().find(|(k, _)| k.get_ref().as_ref() == part)?;
            v
        } else if let Some(a) = array {
            a.get(part.parse::<usize>().ok()?)?
        } else {
            break;
        };
        span = value.span();
        table = None;
        array = None;
        match value.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
    }
    Some(text[..span.start.min(text.len())].matches('\n').count() + 1)
}
