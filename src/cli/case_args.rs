//! Loading a case for the command line: the named case (built-in or file), `--set` overrides
//! and `--speed`, validated.
//!
//! The work is done by the library's `case::load` (toml_edit overrides, validation after them);
//! every subcommand goes through [`load`] (and [`input_file`] for the output checks).

use pantocat::Result;
use pantocat::case::{self, Case};
use std::path::PathBuf;

/// The file a case name refers to, or None for a built-in case (built-in names win, as in
/// `Case::load`). Used to refuse an output that would overwrite the input.
pub fn input_file(name: &str) -> Option<PathBuf> {
    case::builtin_text(name)
        .is_none()
        .then(|| PathBuf::from(name))
}

/// Loads a case, applies `--set` overrides and `--speed`, validates; the text returned is
/// the resolved one (overridden values marked "set on the command line"), so that `show` and
/// the recording never attach a file's provenance to a value the command line replaced.
pub fn load(name: &str, speed: Option<f64>, set: &[String]) -> Result<(Case, String)> {
    let l = case::load(name, speed, set)?;
    Ok((l.case, l.resolved))
}
