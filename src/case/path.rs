//! A field of a case by its dotted path (`pantograph[0].stages[1].mass_kg`): the one syntax
//! of `--set`, the studies' variants, influence's parameters and the optimiser's `--vary`.
//! [`FieldPath::parse`] checks the syntax, [`FieldPath::get`] reads the number at the path
//! in a case, [`FieldPath::set`] edits it in a case document (`toml_edit`, comments kept, the
//! value marked `# set on the command line`).

use super::Case;
use crate::{Error, Result};
use toml_edit::{DocumentMut, Item, Table, TableLike, Value};

/// The comment given to a value replaced by `--set` or `--speed`.
pub const SET_COMMENT: &str = "set on the command line";

/// One step of a path: a key and an optional index (`stages[1]`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Segment {
    pub key: String,
    pub index: Option<usize>,
}

/// A dotted path to a case field, checked: keys of letters, digits, `_` and `-`, each with
/// an optional `[index]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldPath {
    text: String,
    segments: Vec<Segment>,
}

impl FieldPath {
    /// Parses a path (surrounding blanks ignored); the message says what is wrong with it.
    pub fn parse(path: &str) -> std::result::Result<FieldPath, String> {
        let path = path.trim();
        if path.is_empty() {
            return Err(
                "empty path: expected e.g. line.spans or pantograph[0].stages[1].mass_kg".into(),
            );
        }
        let segments = path
            .split('.')
            .map(|part| {
                let (key, index) = match part.split_once('[') {
                    Some((k, rest)) => {
                        let i = rest
                            .strip_suffix(']')
                            .and_then(|r| r.parse::<usize>().ok())
                            .ok_or_else(|| {
                                format!("bad index in `{part}`: expected e.g. stages[1]")
                            })?;
                        (k, Some(i))
                    }
                    None => (part, None),
                };
                let ok = !key.is_empty()
                    && key
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !ok {
                    return Err(format!("`{part}` is not a field name"));
                }
                Ok(Segment {
                    key: key.to_string(),
                    index,
                })
            })
            .collect::<std::result::Result<_, String>>()?;
        Ok(FieldPath {
            text: path.to_string(),
            segments,
        })
    }

    /// Its steps, first to last.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The last key: the field's name, whose suffix gives its unit ([`super::unit_of`]).
    pub fn field(&self) -> &str {
        &self.segments[self.segments.len() - 1].key
    }

    /// The number at the path in `case`. An unknown field, an index out of range, or a field
    /// that is not a real number (a name, a table, an integer count such as `line.spans`) is
    /// an input error naming the path.
    pub fn get(&self, case: &Case) -> Result<f64> {
        let path = self.text.as_str();
        let root = toml::Value::try_from(case)
            .map_err(|e| Error::input(path, format!("the case cannot be read by path: {e}")))?;
        let mut at = &root;
        let mut walked = String::new();
        for Segment { key, index } in &self.segments {
            let here = if walked.is_empty() {
                "the case".to_string()
            } else {
                format!("`{walked}`")
            };
            at = at.as_table().and_then(|t| t.get(key)).ok_or_else(|| {
                Error::input(path, format!("unknown field: {here} has no `{key}`"))
            })?;
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(key);
            if let Some(i) = *index {
                let a = at
                    .as_array()
                    .ok_or_else(|| Error::input(path, format!("`{walked}` is not an array")))?;
                at = a.get(i).ok_or_else(|| {
                    Error::input(
                        path,
                        format!(
                            "`{walked}` has {} entries: there is no `{key}[{i}]`",
                            a.len()
                        ),
                    )
                })?;
                walked.push_str(&format!("[{i}]"));
            }
        }
        match at {
            toml::Value::Float(v) => Ok(*v),
            toml::Value::Integer(_) => Err(Error::input(
                path,
                "is an integer count, not a continuous value: it cannot be moved by a relative step",
            )),
            other => Err(Error::input(
                path,
                format!(
                    "is not a number (it is a {}): pick a numeric field",
                    other.type_str()
                ),
            )),
        }
    }

    /// Sets the field at the path to `value` in a case document, in place: a missing table
    /// or key is added, an entry of an array (of tables) is replaced, and the value is marked
    /// `# set on the command line` ([`SET_COMMENT`]).
    pub fn set(&self, doc: &mut DocumentMut, value: Value) -> std::result::Result<(), String> {
        set_in(doc.as_table_mut(), &self.segments, value, false)
    }
}

impl std::fmt::Display for FieldPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl std::str::FromStr for FieldPath {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<FieldPath, String> {
        FieldPath::parse(s)
    }
}

fn marked(mut v: Value, inline: bool) -> Value {
    if inline {
        v.decor_mut().clear();
    } else {
        *v.decor_mut() = toml_edit::Decor::new(" ", format!(" # {SET_COMMENT}"));
    }
    v
}

fn mark_suffix(item: &mut Item) {
    if let Item::Value(v) = item {
        v.decor_mut().set_suffix(format!(" # {SET_COMMENT}"));
    }
}

fn set_in(
    t: &mut dyn TableLike,
    segs: &[Segment],
    value: Value,
    inline: bool,
) -> std::result::Result<(), String> {
    let seg = &segs[0];
    let rest = &segs[1..];
    let key = seg.key.as_str();
    match (seg.index, rest.is_empty()) {
        (None, true) => {
            match t.get_mut(key) {
                Some(item) => *item = Item::Value(marked(value, inline)),
                None => {
                    t.insert(key, Item::Value(marked(value, inline)));
                }
            }
            Ok(())
        }
        (None, false) => {
            if t.get(key).is_none() {
                t.insert(key, Item::Table(Table::new()));
            }
            let item = t.get_mut(key).expect("inserted above");
            let child_inline = matches!(item, Item::Value(_));
            let sub = item.as_table_like_mut().ok_or_else(|| {
                format!("`{key}` is a value, not a table: cannot set a field in it")
            })?;
            set_in(sub, rest, value, inline || child_inline)?;
            if child_inline && !inline {
                mark_suffix(item);
            }
            Ok(())
        }
        (Some(i), _) => {
            let item = t
                .get_mut(key)
                .ok_or_else(|| format!("no field `{key}` here to index"))?;
            match item {
                Item::ArrayOfTables(a) => {
                    let n = a.len();
                    let tbl = a.get_mut(i).ok_or_else(|| {
                        format!("`{key}` has {n} entries: there is no `{key}[{i}]`")
                    })?;
                    if rest.is_empty() {
                        return Err(format!(
                            "`{key}[{i}]` is a table: set its fields, e.g. `{key}[{i}].name=...`"
                        ));
                    }
                    set_in(tbl, rest, value, inline)
                }
                Item::Value(Value::Array(arr)) => {
                    let n = arr.len();
                    if i >= n {
                        return Err(format!(
                            "`{key}` has {n} elements: there is no `{key}[{i}]`"
                        ));
                    }
                    if rest.is_empty() {
                        arr.replace(i, value);
                    } else {
                        let sub = arr
                            .get_mut(i)
                            .and_then(|v| v.as_inline_table_mut())
                            .ok_or_else(|| format!("`{key}[{i}]` is a value, not a table"))?;
                        set_in(sub, rest, value, true)?;
                    }
                    if !inline {
                        mark_suffix(item);
                    }
                    Ok(())
                }
                _ => Err(format!("`{key}` is not an array: it cannot be indexed")),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path prints as it was given (trimmed) and parses into its steps; the malformed ones
    /// are refused with what is wrong.
    #[test]
    fn parse_and_display() {
        let p = FieldPath::parse(" pantograph[0].stages[1].mass_kg ").unwrap();
        assert_eq!(p.to_string(), "pantograph[0].stages[1].mass_kg");
        let keys: Vec<_> = p
            .segments()
            .iter()
            .map(|s| (s.key.as_str(), s.index))
            .collect();
        assert_eq!(
            keys,
            [
                ("pantograph", Some(0)),
                ("stages", Some(1)),
                ("mass_kg", None)
            ]
        );
        assert_eq!(p.field(), "mass_kg");
        assert!(FieldPath::parse("").unwrap_err().starts_with("empty path"));
        assert!(
            FieldPath::parse("stages[x].mass_kg")
                .unwrap_err()
                .starts_with("bad index in `stages[x]`")
        );
        assert_eq!(
            FieldPath::parse("line..spans").unwrap_err(),
            "`` is not a field name"
        );
    }

    /// `set` then `get` reads back the value set, in a table, an array of tables and an
    /// array, and `get` tells an unknown field and an index out of range apart.
    #[test]
    fn set_then_get() {
        let text = super::super::builtin_text("en50318").unwrap();
        for (path, v) in [
            ("contact_wire.tension_n", 21_500.5),
            ("pantograph[0].stages[1].mass_kg", 9.25),
            ("line.dropper_positions_m[1]", 10.75),
        ] {
            let p = FieldPath::parse(path).unwrap();
            let mut doc = text.parse::<DocumentMut>().unwrap();
            p.set(&mut doc, Value::from(v)).unwrap();
            assert!(doc.to_string().contains(SET_COMMENT));
            let case: Case = toml::from_str(&doc.to_string()).unwrap();
            assert_eq!(p.get(&case).unwrap(), v, "{path}");
        }
        let case: Case = toml::from_str(text).unwrap();
        let m = |p: &str| {
            FieldPath::parse(p)
                .unwrap()
                .get(&case)
                .unwrap_err()
                .to_string()
        };
        assert!(m("line.nope_m").contains("unknown field: `line` has no `nope_m`"));
        assert!(
            m("pantograph[3].static_force_n")
                .contains("has 1 entries: there is no `pantograph[3]`")
        );
        assert!(m("line.spans").contains("is an integer count"));
    }
}
