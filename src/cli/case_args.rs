//! Loading a case for the command line: the named case (built-in or file), `--set` overrides
//! and `--speed`, validated.
//!
//! MERGE NOTE: `load` and `set_path` are the bodies of the old `main.rs`, moved unchanged (only
//! the error type is `pantocat::Error`). The case helper's library API replaces both: swap the
//! body of [`load`] for the new call and delete [`set_path`]; every subcommand goes through
//! [`load`] (and [`input_file`] for the output checks), nothing else reads cases.

use pantocat::case::{self, Case};
use pantocat::{Error, Result};
use std::path::PathBuf;

/// The old `Failure` constructor, kept so that the moved bodies read as before: every failure
/// in here is bad input (exit 2); the field is named inside the message.
fn fail(_code: u8, message: impl Into<String>) -> Error {
    Error::input("", message)
}

/// The file a case name refers to, or None for a built-in case (built-in names win, as in
/// `Case::load`). Used to refuse an output that would overwrite the input.
pub fn input_file(name: &str) -> Option<PathBuf> {
    case::builtin_text(name)
        .is_none()
        .then(|| PathBuf::from(name))
}

/// Loads a case, applies `--set` overrides and `--speed`, validates.
pub fn load(name: &str, speed: Option<f64>, set: &[String]) -> Result<(Case, String)> {
    let (_, source) = Case::load(name)?;
    let mut value: toml::Value = toml::from_str(&source).map_err(|e| fail(2, e.to_string()))?;
    for s in set {
        let (path, v) = s.split_once('=').ok_or_else(|| {
            fail(
                2,
                format!("`--set {s}`: expected PATH=VALUE, e.g. integration.dt_s=0.00025"),
            )
        })?;
        let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {v}"))
            .map(|mut t| t.remove("v").expect("v"))
            .unwrap_or_else(|_| toml::Value::String(v.to_string()));
        set_path(&mut value, path.trim(), parsed)
            .map_err(|m| fail(2, format!("`--set {s}`: {m}")))?;
    }
    if let Some(v) = speed {
        set_path(&mut value, "run.speed_kmh", toml::Value::Float(v)).map_err(|m| fail(2, m))?;
    }
    let text = toml::to_string(&value).map_err(|e| fail(2, e.to_string()))?;
    let case = Case::from_toml(&text).map_err(|mut e| {
        if speed.is_some() && e.field == "run.speed_kmh" {
            e.field = "--speed (run.speed_kmh)".into();
        }
        Error::from(e)
    })?;
    Ok((case, source))
}

fn set_path(root: &mut toml::Value, path: &str, v: toml::Value) -> Result<(), String> {
    let mut cur = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (
                k,
                Some(
                    rest.trim_end_matches(']')
                        .parse::<usize>()
                        .map_err(|_| format!("bad index in `{part}`"))?,
                ),
            ),
            None => (*part, None),
        };
        let table = cur
            .as_table_mut()
            .ok_or_else(|| format!("`{path}`: `{key}` is not inside a table"))?;
        if i + 1 == parts.len() && index.is_none() {
            table.insert(key.to_string(), v);
            return Ok(());
        }
        let next = table
            .get_mut(key)
            .ok_or_else(|| format!("`{path}`: no field `{key}`"))?;
        cur = match index {
            Some(k) => next
                .as_array_mut()
                .and_then(|a| a.get_mut(k))
                .ok_or_else(|| format!("`{path}`: no element {k} in `{key}`"))?,
            None => next,
        };
        if i + 1 == parts.len() {
            *cur = v;
            return Ok(());
        }
    }
    Ok(())
}
