//! A variant of a case (overrides by field path, the syntax of `--set`) and the value of a
//! case field by path.

use crate::case::Case;
use crate::{Error, Result};

/// One variant: a label for messages and tables, and its overrides (`PATH=VALUE`, applied
/// in order after the study's common ones).
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    pub label: String,
    pub sets: Vec<String>,
}

impl Variant {
    pub fn new<S: Into<String>>(label: &str, sets: impl IntoIterator<Item = S>) -> Variant {
        Variant {
            label: label.to_string(),
            sets: sets.into_iter().map(Into::into).collect(),
        }
    }

    /// The base case unchanged.
    pub fn base() -> Variant {
        Variant::new("base", Vec::<String>::new())
    }

    /// One field set to a number: `PATH=VALUE` with the value written so that it reads back
    /// exactly (shortest round-trip form).
    pub fn number(path: &str, value: f64) -> Variant {
        Variant::new(&format!("{path} = {value}"), [format!("{path}={value:?}")])
    }
}

/// The number at a dotted case path (`pantograph[0].stages[1].mass_kg`, the paths of
/// `--set`). An unknown path, or a field that is not a real number (a name, a table, an
/// integer count such as `line.spans`), is an input error naming the path.
pub fn value_at(case: &Case, path: &str) -> Result<f64> {
    let root = toml::Value::try_from(case)
        .map_err(|e| Error::input(path, format!("the case cannot be read by path: {e}")))?;
    let mut at = &root;
    let mut walked = String::new();
    for part in path.trim().split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|r| r.parse::<usize>().ok())
                    .ok_or_else(|| {
                        Error::input(
                            path,
                            format!("bad index in `{part}`: expected e.g. stages[1]"),
                        )
                    })?;
                (k, Some(i))
            }
            None => (part, None),
        };
        let here = if walked.is_empty() {
            "the case".to_string()
        } else {
            format!("`{walked}`")
        };
        at = at
            .as_table()
            .and_then(|t| t.get(key))
            .ok_or_else(|| Error::input(path, format!("unknown field: {here} has no `{key}`")))?;
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(key);
        if let Some(i) = index {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_by_path() {
        let (c, _) = Case::load("en50318").unwrap();
        assert_eq!(value_at(&c, "pantograph[0].static_force_n").unwrap(), 120.0);
        assert_eq!(
            value_at(&c, "pantograph[0].stages[1].mass_kg").unwrap(),
            c.pantographs[0].stages[1].mass_kg
        );
        assert_eq!(
            value_at(&c, "contact_wire.tension_n").unwrap(),
            c.contact_wire.tension_n
        );
        for bad in [
            "pantograph[0].nope",
            "pantograph[3].static_force_n",
            "pantograph[0].name",
            "line.spans",
            "line",
        ] {
            let e = value_at(&c, bad).unwrap_err();
            assert_eq!(e.field(), Some(bad), "{bad}: {e}");
        }
    }
}
