//! A variant of a case (overrides by field path, the syntax of `--set`) and the value of a
//! case field by path.

use crate::case::{Case, FieldPath};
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

/// A number as the VALUE of a `PATH=VALUE` override that reads back exactly: a whole
/// number below 10¹⁵ without a fraction (`1000`, so that it also sets an integer field such
/// as `line.spans`), anything else in Rust's shortest round-trip form with an exponent where
/// it is large or small (`1e308`, `2.5e-7`). Plain `{}` writes 1e308 as 309 digits, which
/// TOML reads as an integer out of range instead of the number (so the range check of the
/// field never saw it). Writers of continuous fields only ([`Variant::number`], the
/// optimiser's points and `--out` file) use `{:?}` instead, which keeps a float a TOML float
/// (`5000.0`, as the case files write them).
pub fn set_text(value: f64) -> String {
    if value.fract() == 0.0 && value.abs() < 1e15 {
        format!("{value}")
    } else {
        format!("{value:?}")
    }
}

/// The number at a dotted case path (`pantograph[0].stages[1].mass_kg`, the paths of
/// `--set`): [`FieldPath::get`](crate::case::FieldPath::get) of the path parsed. A malformed
/// path, an unknown one, or a field that is not a real number (a name, a table, an integer
/// count such as `line.spans`) is an input error naming the path.
pub fn value_at(case: &Case, path: &str) -> Result<f64> {
    FieldPath::parse(path)
        .map_err(|m| Error::input(path.trim(), m))?
        .get(case)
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

    #[test]
    fn set_texts_read_back_exactly() {
        for (v, text) in [
            (1000.0, "1000"),
            (0.1, "0.1"),
            (-2.5e-7, "-2.5e-7"),
            (1e308, "1e308"),
            (1e16, "1e16"),
            (123456.789, "123456.789"),
        ] {
            assert_eq!(set_text(v), text);
            let read: toml::Value = toml::from_str(&format!("x = {text}")).unwrap();
            let back = match &read["x"] {
                toml::Value::Integer(i) => *i as f64,
                toml::Value::Float(f) => *f,
                other => panic!("{text} read as {other:?}"),
            };
            assert_eq!(back.to_bits(), v.to_bits(), "{text}");
        }
        // from 1e15 on, a whole number is no longer written as a TOML integer (it would
        // overflow i64 soon after), yet reads back exactly
        let text = set_text(1e15);
        let read: toml::Value = toml::from_str(&format!("x = {text}")).unwrap();
        assert_eq!(
            read["x"].as_float().map(f64::to_bits),
            Some(1e15_f64.to_bits()),
            "{text}"
        );
    }
}
