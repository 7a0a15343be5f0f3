//! Where a case comes from: the file (read with a size limit) or a built-in text, the `--set`
//! and `--speed` overrides edited into the parsed document with `toml_edit` (comments kept,
//! replaced values marked "set on the command line"), and the provenance comments that
//! `pantocat show` prints beside each value.
//!
//! Order: read → parse to a document → apply the overrides → deserialize → validate, so an
//! override can repair a broken file, and a bad override is reported by its argument.

use super::path::FieldPath;
use super::{BUILTIN, Case, builtin_text, fmt_num, unit_of};
use crate::{Error, Result};
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;
use toml_edit::{DocumentMut, Item, Table, Value};

/// Largest case file read (bytes): real cases are a few kB; a bigger "case" is a mistake
/// (a device, a log), not a description of a line.
pub const MAX_CASE_FILE_BYTES: u64 = 1 << 20;

/// A case as loaded: the validated case, the text it came from, the text after the overrides,
/// the overridden paths and the provenance comments.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub case: Case,
    /// The built-in name or file path given.
    pub name: String,
    /// The file (or built-in) text, unchanged.
    pub original: String,
    /// The text after the overrides: the original with each replaced value edited in place
    /// and marked `# set on the command line`.
    pub resolved: String,
    /// The dotted paths set on the command line (`--set` and `--speed`), in order.
    pub overridden: Vec<String>,
    /// Provenance comment per dotted path (`pantograph[0].stages[1].mass_kg`).
    pub provenance: HashMap<String, String>,
}

impl Loaded {
    /// The resolved case as text, with units and provenance (what `pantocat show` prints).
    pub fn describe(&self) -> String {
        describe_with(&self.case, &self.provenance)
    }
}

/// Loads a built-in case or a file, applies the `--set PATH=VALUE` overrides, then
/// `speed_kmh` (as `run.speed_kmh`), deserializes and validates.
pub fn load(name_or_path: &str, speed_kmh: Option<f64>, sets: &[String]) -> Result<Loaded> {
    let original = read_source(name_or_path)?;
    load_text(name_or_path, original, speed_kmh, sets)
}

/// The text of a case: the built-in case of that name, or else the file (see [`load`]).
pub fn read_source(name_or_path: &str) -> Result<String> {
    match builtin_text(name_or_path) {
        Some(t) => Ok(t.to_string()),
        None => read_case_file(Path::new(name_or_path)),
    }
}

/// As [`load`], from a case's TOML text already read (`name` is what [`Loaded::name`] keeps):
/// the overrides, then deserialization and validation.
pub fn load_text(
    name: &str,
    original: String,
    speed_kmh: Option<f64>,
    sets: &[String],
) -> Result<Loaded> {
    load_text_with(name, original, speed_kmh, sets, None)
}

/// The directory the files named in a case are relative to: the case file's, or the
/// current directory for a built-in case.
pub fn case_dir(name_or_path: &str) -> std::path::PathBuf {
    match builtin_text(name_or_path) {
        Some(_) => ".".into(),
        None => Path::new(name_or_path)
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf(),
    }
}

/// As [`load_text`], with the files the case refers to given by their text (`files`, a job
/// directory's copies) instead of read from the disk relative to [`case_dir`].
pub fn load_text_with(
    name: &str,
    original: String,
    speed_kmh: Option<f64>,
    sets: &[String],
    files: Option<&super::CaseFiles>,
) -> Result<Loaded> {
    let name_or_path = name;
    let base = parse_document(&original)?;
    let mut doc = base.clone();
    let mut overridden = Vec::new();
    let mut parsed_sets = Vec::new();
    for s in sets {
        let (path, value) = parse_set(s)?;
        apply(&mut doc, &path, value.clone()).map_err(|m| set_error(s, m))?;
        overridden.push(path.clone());
        parsed_sets.push((s.clone(), path, value));
    }
    if let Some(v) = speed_kmh {
        apply(&mut doc, "run.speed_kmh", Value::from(v)).map_err(|m| Error::input("--speed", m))?;
        overridden.push("run.speed_kmh".to_string());
    }
    let resolved = doc.to_string();
    let mut case = match parse_case(&resolved) {
        Ok(c) => c,
        Err(e) => return Err(blame_set(&base, &parsed_sets, speed_kmh, e)),
    };
    // files named in the case are relative to the case file (to the current directory for
    // a built-in case)
    super::profile_file::read_into(&mut case, &case_dir(name_or_path), files)?;
    if let Err(e) = case.validate() {
        return Err(annotate(e, &parsed_sets, speed_kmh));
    }
    let provenance = provenance_of(&doc);
    Ok(Loaded {
        case,
        name: name_or_path.to_string(),
        original,
        resolved,
        overridden,
        provenance,
    })
}

/// Reads a case file: a regular file of at most [`MAX_CASE_FILE_BYTES`], UTF-8, read through
/// a bounded reader (the size may change between the check and the read).
fn read_case_file(path: &Path) -> Result<String> {
    let file_err = |message: String| Error::File {
        path: path.to_path_buf(),
        message,
        input: true,
    };
    let names = BUILTIN
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ");
    let meta = std::fs::metadata(path).map_err(|e| {
        file_err(format!(
            "neither a built-in case ({names}) nor a readable file: {e}"
        ))
    })?;
    if !meta.is_file() {
        return Err(file_err(
            "is not a regular file (a directory, device or pipe): a case must be a TOML file"
                .into(),
        ));
    }
    if meta.len() > MAX_CASE_FILE_BYTES {
        return Err(file_err(format!(
            "is {} bytes: a case file may have at most {MAX_CASE_FILE_BYTES} bytes (1 MiB)",
            meta.len()
        )));
    }
    let f = std::fs::File::open(path).map_err(|e| file_err(format!("cannot be read: {e}")))?;
    let mut bytes = Vec::new();
    f.take(MAX_CASE_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| file_err(format!("cannot be read: {e}")))?;
    if bytes.len() as u64 > MAX_CASE_FILE_BYTES {
        return Err(file_err(format!(
            "grew beyond {MAX_CASE_FILE_BYTES} bytes while read: a case file may have at most 1 MiB"
        )));
    }
    String::from_utf8(bytes).map_err(|e| file_err(format!("is not UTF-8 text: {e}")))
}

fn parse_document(text: &str) -> Result<DocumentMut> {
    text.parse::<DocumentMut>()
        .map_err(|e| malformed(e.to_string()))
}

fn malformed(e: String) -> Error {
    Error::input("", format!("malformed case file: {}", e.trim_end()))
}

/// Deserializes a case (no validation).
pub(super) fn parse_case(text: &str) -> Result<Case> {
    toml::from_str::<Case>(text).map_err(|e| malformed(e.to_string()))
}

fn set_error(arg: &str, message: impl std::fmt::Display) -> Error {
    Error::input(
        format!("--set {}", crate::quote::echo(arg)),
        message.to_string(),
    )
}

/// Splits `PATH=VALUE`; VALUE is a TOML value, or else taken as a string.
fn parse_set(arg: &str) -> Result<(String, Value)> {
    let (path, v) = arg
        .split_once('=')
        .ok_or_else(|| set_error(arg, "expected PATH=VALUE, e.g. integration.dt_s=0.00025"))?;
    let path = path.trim();
    FieldPath::parse(path).map_err(|m| set_error(arg, m))?;
    let v = v.trim();
    let mut value = v
        .parse::<Value>()
        .unwrap_or_else(|_| Value::from(v.to_string()));
    value.decor_mut().clear();
    Ok((path.to_string(), value))
}

/// Sets `path` to `value` in the document, in place (the path's own messages on failure).
fn apply(doc: &mut DocumentMut, path: &str, value: Value) -> std::result::Result<(), String> {
    FieldPath::parse(path)?.set(doc, value)
}

/// A deserialization error after the overrides: if one `--set` (or `--speed`) causes it
/// (the document without it deserializes), report it by that argument.
fn blame_set(
    base: &DocumentMut,
    sets: &[(String, String, Value)],
    speed: Option<f64>,
    e: Error,
) -> Error {
    let n = sets.len() + usize::from(speed.is_some());
    for skip in 0..n {
        let mut doc = base.clone();
        for (k, (_, path, v)) in sets.iter().enumerate() {
            if k != skip {
                let _ = apply(&mut doc, path, v.clone());
            }
        }
        if let Some(v) = speed
            && skip != sets.len()
        {
            let _ = apply(&mut doc, "run.speed_kmh", Value::from(v));
        }
        if toml::from_str::<Case>(&doc.to_string()).is_ok() {
            let reason = toml::from_str::<Case>(&{
                let mut d = base.clone();
                for (_, path, v) in sets {
                    let _ = apply(&mut d, path, v.clone());
                }
                d.to_string()
            })
            .err()
            .map(|e| e.message().to_string())
            .unwrap_or_default();
            return if skip < sets.len() {
                set_error(&sets[skip].0, reason)
            } else {
                Error::input("--speed", reason)
            };
        }
    }
    match e {
        Error::Input { field, message } if n > 0 => Error::Input {
            field,
            message: format!("{message}\n(after the command-line overrides)"),
        },
        other => other,
    }
}

/// A validation error on a field set on the command line names that argument too.
fn annotate(e: Error, sets: &[(String, String, Value)], speed: Option<f64>) -> Error {
    let (field, message) = match e {
        Error::Input { field, message } => (field, message),
        other => return other,
    };
    if speed.is_some() && field == "run.speed_kmh" && sets.iter().all(|s| s.1 != field) {
        return Error::Input {
            field: "--speed (run.speed_kmh)".into(),
            message,
        };
    }
    if let Some((arg, _, _)) = sets.iter().rev().find(|(_, p, _)| covers(p, &field)) {
        return Error::Input {
            field,
            message: format!("{message} [from `--set {arg}`]"),
        };
    }
    Error::Input { field, message }
}

/// Whether setting `set` changes the value at `path` (the same, a part, or a whole).
fn covers(set: &str, path: &str) -> bool {
    let inside = |a: &str, b: &str| {
        a == b || (a.starts_with(b) && matches!(a.as_bytes().get(b.len()), Some(b'.') | Some(b'[')))
    };
    inside(path, set) || inside(set, path)
}

/// Comments beside values in the TOML source, keyed by dotted path (`[[x]]` tables get an
/// index: `pantograph[0].stages[1].mass_kg`). This is how provenance travels from the case
/// file to `pantocat show` and the recording. Empty for text that does not parse.
pub fn provenance(source: &str) -> HashMap<String, String> {
    source
        .parse::<DocumentMut>()
        .map(|d| provenance_of(&d))
        .unwrap_or_default()
}

fn provenance_of(doc: &DocumentMut) -> HashMap<String, String> {
    let mut out = HashMap::new();
    walk_doc(doc.as_table(), "", &mut out);
    out
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
}

fn comment(d: &toml_edit::Decor) -> Option<String> {
    let s = d.suffix()?.as_str()?;
    let c = s.trim().strip_prefix('#')?.trim();
    (!c.is_empty()).then(|| c.to_string())
}

fn walk_doc(t: &Table, path: &str, out: &mut HashMap<String, String>) {
    for (k, item) in t.iter() {
        let p = join(path, k);
        match item {
            Item::Value(v) => {
                if let Some(c) = comment(v.decor()) {
                    out.insert(p, c);
                }
            }
            Item::Table(sub) => walk_doc(sub, &p, out),
            Item::ArrayOfTables(a) => {
                for (i, sub) in a.iter().enumerate() {
                    walk_doc(sub, &format!("{p}[{i}]"), out);
                }
            }
            Item::None => {}
        }
    }
}

/// The resolved case as text: every value with its unit and its provenance comment, read
/// from `source` (pass [`Loaded::resolved`], where overridden values say "set on the command
/// line", or use [`Loaded::describe`]).
pub fn describe(case: &Case, source: &str) -> String {
    describe_with(case, &provenance(source))
}

fn describe_with(case: &Case, prov: &HashMap<String, String>) -> String {
    let mut out = String::new();
    out.push_str(&format!("case {}\n", case.name));
    if !case.description.is_empty() {
        out.push_str(&format!("  {}\n", case.description));
    }
    match toml::Value::try_from(case) {
        Ok(value) => walk(&value, "", prov, &mut out),
        Err(e) => out.push_str(&format!("  (cannot list the values: {e})\n")),
    }
    let [a, b] = case.analysis_window_m();
    let [s, e] = case.run_range_m();
    out.push_str("derived\n");
    out.push_str(&format!(
        "  line length                 {:>12} m\n",
        fmt_num(case.line_length_m())
    ));
    out.push_str(&format!(
        "  elements per wire           {:>12}\n",
        case.element_count()
    ));
    out.push_str(&format!(
        "  wave speed √(T/ρ)           {:>12.1} km/h ({:.1} m/s)\n",
        case.wave_speed_mps() * 3.6,
        case.wave_speed_mps()
    ));
    out.push_str(&format!(
        "  speed / wave speed          {:>12.3}\n",
        case.speed_mps() / case.wave_speed_mps()
    ));
    out.push_str(&format!(
        "  time steps                  {:>12}\n",
        case.steps()
    ));
    out.push_str(&format!(
        "  run                         {} m → {} m\n",
        fmt_num(s),
        fmt_num(e)
    ));
    out.push_str(&format!(
        "  analysis window             {} m → {} m\n",
        fmt_num(a),
        fmt_num(b)
    ));
    for p in &case.pantographs {
        out.push_str(&format!(
            "  {}: static + aerodynamic uplift {:.2} N\n",
            p.name,
            p.static_force_n + case.aerodynamic_force_n(p)
        ));
    }
    out
}

fn walk(v: &toml::Value, path: &str, prov: &HashMap<String, String>, out: &mut String) {
    match v {
        toml::Value::Table(t) => {
            // scalars first, then sub-tables, as a reader expects
            for (k, x) in t.iter().filter(|(_, x)| !is_nested(x)) {
                leaf(&join(path, k), k, x, prov, out);
            }
            for (k, x) in t.iter().filter(|(_, x)| is_nested(x)) {
                let p = join(path, k);
                match x {
                    toml::Value::Array(a) => {
                        for (i, e) in a.iter().enumerate() {
                            let pi = format!("{p}[{i}]");
                            header(&pi, prov, out);
                            walk(e, &pi, prov, out);
                        }
                    }
                    _ => {
                        header(&p, prov, out);
                        walk(x, &p, prov, out);
                    }
                }
            }
        }
        _ => leaf(path, path, v, prov, out),
    }
}

/// `[path]`, with the comment of an inline table written at that path.
fn header(path: &str, prov: &HashMap<String, String>, out: &mut String) {
    out.push_str(&format!("[{path}]"));
    if let Some(c) = prov.get(path) {
        out.push_str(&format!("   # {c}"));
    }
    out.push('\n');
}

fn is_nested(v: &toml::Value) -> bool {
    match v {
        toml::Value::Table(_) => true,
        toml::Value::Array(a) => a.first().is_some_and(|e| e.is_table()),
        _ => false,
    }
}

fn leaf(path: &str, key: &str, v: &toml::Value, prov: &HashMap<String, String>, out: &mut String) {
    let text = match v {
        toml::Value::Float(f) => fmt_num(*f),
        toml::Value::Array(a) => {
            let items: Vec<String> = a
                .iter()
                .map(|e| match e {
                    toml::Value::Float(f) => fmt_num(*f),
                    other => other.to_string(),
                })
                .collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    };
    let unit = unit_of(key);
    let mut line = format!("  {key:<28}{text:>12} {unit}");
    if let Some(c) = prov.get(path) {
        line.push_str(&format!("   # {c}"));
    }
    out.push_str(&line);
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::super::path::SET_COMMENT;
    use super::*;

    fn sets(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn set_edits_in_place_and_marks_the_value() {
        let l = load(
            "en50318",
            None,
            &sets(&[
                "pantograph[0].stages[1].mass_kg=16",
                "line.dropper_positions_m[0]=5.25",
            ]),
        )
        .unwrap();
        assert_eq!(l.case.pantographs[0].stages[1].mass_kg, 16.0);
        assert_eq!(l.case.line.dropper_positions_m[0], 5.25);
        assert_eq!(l.provenance["pantograph[0].stages[1].mass_kg"], SET_COMMENT);
        assert_eq!(l.provenance["line.dropper_positions_m"], SET_COMMENT);
        // the other comments are kept
        assert_eq!(l.provenance["pantograph[0].stages[0].mass_kg"], "[S2]");
        assert!(l.resolved.contains("# [S2] frame-base"));
    }

    #[test]
    fn inline_table_fields_can_be_set() {
        let l = load(
            "benchmark-55m",
            None,
            &sets(&["pantograph[0].aerodynamic.a=0.001"]),
        )
        .unwrap();
        assert_eq!(l.case.pantographs[0].aerodynamic.as_ref().unwrap().a, 0.001);
        assert_eq!(l.provenance["pantograph[0].aerodynamic"], SET_COMMENT);
    }

    #[test]
    fn bad_paths_are_reported_by_argument() {
        for (arg, what) in [
            ("line.spans", "expected PATH=VALUE"),
            ("pantograph[3].static_force_n=1", "has 1 entries"),
            ("line.spans.x=1", "is a value"),
            ("line[0]=1", "not an array"),
            ("line.bogus=1", "unknown field"),
            ("line.spans=abc", "invalid type"),
        ] {
            let e = load("en50318", None, &sets(&[arg])).unwrap_err();
            assert_eq!(e.field(), Some(format!("--set {arg}").as_str()), "{e}");
            assert!(e.to_string().contains(what), "{arg}: {e}");
        }
    }
}
