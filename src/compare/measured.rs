//! Reading a measured contact-force record: CSV (comma, semicolon or tab) or
//! whitespace-separated text with a header line, position-based (`x` in m or km) or
//! time-based (`t` in s, placed on the track as `x = x0 + v·t`).
//!
//! Every defect of the file is an input error (exit 2) that names the line and the column:
//! a missing column, a cell that is not a number, NaN or infinity, positions that do not
//! increase, a record too short to hold one span, a force that no pantograph presses with
//! (the sign of a wrong `--force-unit`). The file is read through a bounded reader.

use crate::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Largest measured file read (bytes): 256 MiB is ~10 million rows of a few columns, far more
/// than any line test (a 10 km test at 2 kHz and 300 km/h is ~240 000 rows).
pub const MAX_MEASURED_FILE_BYTES: u64 = 256 << 20;

/// Largest absolute contact force accepted (N). A pantograph presses with 50–300 N and
/// peaks stay below ~1 kN even in contact-loss conditions; 5 kN means wrong units (kN read
/// as N would never get here, N read as kN would: ×1000).
pub const MAX_ABS_FORCE_N: f64 = 5000.0;

/// Smallest mean contact force accepted (N): a record whose mean is below 5 N is no
/// contact-force record in N (e.g. kN values read as N).
pub const MIN_MEAN_FORCE_N: f64 = 5.0;

/// Fewest samples a record must have.
pub const MIN_SAMPLES: usize = 16;

/// Unit of the position column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum XUnit {
    #[default]
    M,
    Km,
}

/// Unit of the force column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ForceUnit {
    #[default]
    N,
    KN,
}

/// Which columns hold what. `None` takes the defaults: `x_m` (else, for pantocat's own
/// `run --csv`, the same), `force_n` (else `contact_force_raw_n`), `t_s` (else `time_s`).
/// A record is position-based when its x column exists (or `x` is given), time-based
/// otherwise (or when only `t` is given).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    pub x: Option<String>,
    pub t: Option<String>,
    pub force: Option<String>,
}

impl Columns {
    /// Parses `x=COL,force=COL` or `t=COL,force=COL` (the `--columns` flag).
    pub fn parse(spec: &str) -> Result<Columns> {
        let mut c = Columns::default();
        for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = part.split_once('=').ok_or_else(|| {
                Error::input(
                    "--columns",
                    format!("`{part}` is not KEY=COLUMN (keys: x, t, force)"),
                )
            })?;
            let v = v.trim().to_string();
            if v.is_empty() {
                return Err(Error::input(
                    "--columns",
                    format!("`{part}`: empty column name"),
                ));
            }
            match k.trim() {
                "x" => c.x = Some(v),
                "t" => c.t = Some(v),
                "force" => c.force = Some(v),
                other => {
                    return Err(Error::input(
                        "--columns",
                        format!("unknown key `{other}` (keys: x, t, force)"),
                    ));
                }
            }
        }
        if c.x.is_some() && c.t.is_some() {
            return Err(Error::input(
                "--columns",
                "give x or t, not both: a record is either position- or time-based",
            ));
        }
        Ok(c)
    }
}

/// How to read a record.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    pub columns: Columns,
    pub x_unit: XUnit,
    pub force_unit: ForceUnit,
    /// Train speed (m/s), for a time-based record.
    pub speed_mps: f64,
    /// Position at t = 0 of a time-based record (m).
    pub x0_m: f64,
    /// Shortest length the record must cover (m): one span.
    pub min_length_m: f64,
}

/// A measured record, in SI units and on the track.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// Position of every sample along the track (m), strictly increasing.
    pub x_m: Vec<f64>,
    /// Contact force of every sample (N), as measured (unfiltered).
    pub force_n: Vec<f64>,
    /// Column names used: (position or time, force).
    pub columns: (String, String),
    /// True if the positions came from a time column.
    pub time_based: bool,
}

fn file_err(path: &Path, message: String) -> Error {
    Error::File {
        path: path.to_path_buf(),
        message,
        input: true,
    }
}

/// Reads and checks a measured file (see the module docs).
pub fn read_file(path: &Path, opts: &ReadOptions) -> Result<Measured> {
    let meta = std::fs::metadata(path)
        .map_err(|e| file_err(path, format!("measured file cannot be read: {e}")))?;
    if !meta.is_file() {
        return Err(file_err(
            path,
            "is not a regular file (a directory, device or pipe)".into(),
        ));
    }
    if meta.len() > MAX_MEASURED_FILE_BYTES {
        return Err(file_err(
            path,
            format!(
                "is {} bytes: a measured file may have at most {MAX_MEASURED_FILE_BYTES} bytes (256 MiB)",
                meta.len()
            ),
        ));
    }
    let f =
        std::fs::File::open(path).map_err(|e| file_err(path, format!("cannot be read: {e}")))?;
    let mut bytes = Vec::new();
    f.take(MAX_MEASURED_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| file_err(path, format!("cannot be read: {e}")))?;
    if bytes.len() as u64 > MAX_MEASURED_FILE_BYTES {
        return Err(file_err(path, "grew beyond 256 MiB while read".to_string()));
    }
    let text =
        String::from_utf8(bytes).map_err(|e| file_err(path, format!("is not UTF-8 text: {e}")))?;
    parse(&text, opts).map_err(|e| match e {
        Error::Input { message, .. } => file_err(path, message),
        other => other,
    })
}

/// The index of a column, by the name asked for or the first default found.
fn find(header: &[String], asked: Option<&str>, defaults: &[&str]) -> Option<(usize, String)> {
    let names: Vec<&str> = match asked {
        Some(a) => vec![a],
        None => defaults.to_vec(),
    };
    names.iter().find_map(|n| {
        header
            .iter()
            .position(|h| h == n)
            .map(|i| (i, n.to_string()))
    })
}

/// Parses a record's text (see the module docs).
pub fn parse(text: &str, opts: &ReadOptions) -> Result<Measured> {
    let rows = crate::text_table::rows(text)
        .map_err(|m| Error::input("", m))?
        .ok_or_else(|| Error::input("", "the measured file is empty (no header line)"))?;
    let Some(((header_line, header), data)) = rows.split_first() else {
        return Err(Error::input("", "the measured file is empty"));
    };
    let (pos, force, time_based) = columns_of(*header_line, header, &opts.columns)?;
    let x_scale = match opts.x_unit {
        XUnit::M => 1.0,
        XUnit::Km => 1000.0,
    };
    let f_scale = match opts.force_unit {
        ForceUnit::N => 1.0,
        ForceUnit::KN => 1000.0,
    };
    let mut x_m = Vec::with_capacity(data.len());
    let mut force_n = Vec::with_capacity(data.len());
    let mut lines = Vec::with_capacity(data.len());
    for (line, cells) in data {
        let p = number_at(*line, cells, &pos)?;
        let f = number_at(*line, cells, &force)? * f_scale;
        let x = if time_based {
            opts.x0_m + opts.speed_mps * p
        } else {
            p * x_scale
        };
        if let Some(&prev) = x_m.last()
            && x <= prev
        {
            return Err(Error::input(
                "",
                format!(
                    "line {line}, column {} (`{}`): {p} does not increase (previous row {}): the samples must be in order along the track",
                    pos.0 + 1,
                    pos.1,
                    lines.last().copied().unwrap_or(0)
                ),
            ));
        }
        if f.abs() > MAX_ABS_FORCE_N {
            return Err(Error::input(
                "",
                format!(
                    "line {line}, column {} (`{}`): a contact force of {f} N is absurd (|F| ≤ {MAX_ABS_FORCE_N} N): is --force-unit right?",
                    force.0 + 1,
                    force.1
                ),
            ));
        }
        x_m.push(x);
        force_n.push(f);
        lines.push(*line);
    }
    check_extent(
        &x_m,
        &force_n,
        &lines,
        &force,
        time_based,
        opts.min_length_m,
    )?;
    Ok(Measured {
        x_m,
        force_n,
        columns: (pos.1, force.1),
        time_based,
    })
}

/// A column of the record: its index and name.
type Column = (usize, String);

/// The (position or time, force) columns of the header, by the names asked for or the
/// defaults; whether the record is time-based.
fn columns_of(header_line: u64, header: &[String], c: &Columns) -> Result<(Column, Column, bool)> {
    let missing = |what: &str, names: String| {
        Error::input(
            "",
            format!(
                "line {header_line}: no {what} column {names} in the header (columns: {}); choose one with --columns",
                header.join(", ")
            ),
        )
    };
    let force = find(
        header,
        c.force.as_deref(),
        &["force_n", "contact_force_raw_n"],
    )
    .ok_or_else(|| {
        missing(
            "force",
            c.force
                .as_ref()
                .map(|f| format!("`{f}`"))
                .unwrap_or_else(|| "`force_n` (or `contact_force_raw_n`)".into()),
        )
    })?;
    let xcol = if c.t.is_some() {
        None
    } else {
        find(header, c.x.as_deref(), &["x_m"])
    };
    let (pos, time_based) = match (xcol, c.x.as_ref()) {
        (Some(x), _) => (x, false),
        (None, Some(x)) => return Err(missing("position", format!("`{x}`"))),
        (None, None) => {
            let t = find(header, c.t.as_deref(), &["t_s", "time_s"]).ok_or_else(|| {
                missing(
                    "position or time",
                    c.t.as_ref()
                        .map(|t| format!("`{t}`"))
                        .unwrap_or_else(|| "`x_m` (or `t_s`, `time_s`)".into()),
                )
            })?;
            (t, true)
        }
    };
    Ok((pos, force, time_based))
}

/// The number in column `col` of a data line: finite, or an error naming line and column.
fn number_at(line: u64, cells: &[String], (i, name): &Column) -> Result<f64> {
    let s = cells.get(*i).map(String::as_str).unwrap_or("");
    let v: f64 = s.parse().map_err(|_| {
        Error::input(
            "",
            format!(
                "line {line}, column {} (`{name}`): `{}` is not a number",
                i + 1,
                crate::compare::echo(s)
            ),
        )
    })?;
    if !v.is_finite() {
        return Err(Error::input(
            "",
            format!(
                "line {line}, column {} (`{name}`): {s} is not a finite number",
                i + 1
            ),
        ));
    }
    Ok(v)
}

/// The whole record's checks: enough samples, at least `min_length_m` long, a mean force a
/// pantograph can have (else the units are wrong).
fn check_extent(
    x_m: &[f64],
    force_n: &[f64],
    lines: &[u64],
    force: &Column,
    time_based: bool,
    min_length_m: f64,
) -> Result<()> {
    if x_m.len() < MIN_SAMPLES {
        return Err(Error::input(
            "",
            format!(
                "{} samples: a measured record needs at least {MIN_SAMPLES}",
                x_m.len()
            ),
        ));
    }
    let length = x_m[x_m.len() - 1] - x_m[0];
    if length < min_length_m {
        return Err(Error::input(
            "",
            format!(
                "the record covers {length:.3} m (lines {} to {}): too short to hold one span of {} m{}",
                lines[0],
                lines[lines.len() - 1],
                min_length_m,
                if time_based {
                    ""
                } else {
                    " (is --x-unit right?)"
                }
            ),
        ));
    }
    let mean = force_n.iter().sum::<f64>() / force_n.len() as f64;
    if mean < MIN_MEAN_FORCE_N {
        return Err(Error::input(
            "",
            format!(
                "column {} (`{}`), lines {} to {}: a mean contact force of {mean:.4} N is absurd (a pantograph presses with ≥ {MIN_MEAN_FORCE_N} N on average): is --force-unit right?",
                force.0 + 1,
                force.1,
                lines[0],
                lines[lines.len() - 1]
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> ReadOptions {
        ReadOptions {
            columns: Columns::default(),
            x_unit: XUnit::M,
            force_unit: ForceUnit::N,
            speed_mps: 10.0,
            x0_m: 5.0,
            min_length_m: 1.0,
        }
    }

    fn body(sep: &str) -> String {
        let mut s = format!("x_m{sep}force_n\n");
        for i in 0..20 {
            s.push_str(&format!("{}{sep}{}\n", i as f64 * 0.1, 100.0 + i as f64));
        }
        s
    }

    #[test]
    fn reads_csv_and_whitespace_alike() {
        let a = parse(&body(","), &opts()).unwrap();
        let b = parse(&body("  \t "), &opts()).unwrap();
        let c = parse(&format!("# comment\n{}", body(";")), &opts()).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
        assert_eq!(a.x_m.len(), 20);
        assert_eq!(a.force_n[3], 103.0);
    }

    #[test]
    fn time_based_and_units() {
        let text = body(",").replace("x_m", "t_s");
        let m = parse(&text, &opts()).unwrap();
        assert!(m.time_based);
        assert!((m.x_m[10] - (5.0 + 10.0 * 1.0)).abs() < 1e-12);
        let mut o = opts();
        o.x_unit = XUnit::Km;
        o.force_unit = ForceUnit::KN;
        let text: String = "x_m,force_n\n".to_string()
            + &(0..20)
                .map(|i| format!("{},{}\n", i as f64 * 0.001, 0.1))
                .collect::<String>();
        let m = parse(&text, &o).unwrap();
        assert!((m.x_m[19] - 19.0).abs() < 1e-9 && (m.force_n[0] - 100.0).abs() < 1e-9);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = parse(&body(",").replace("101", "abc"), &opts())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3, column 2 (`force_n`)"), "{e}");
        let e = parse(&body(",").replace("0.5,", "0.05,"), &opts())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 7, column 1 (`x_m`)"), "{e}");
        let e = parse(&body(",").replace("force_n", "f"), &opts())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("force_n"), "{e}");
    }
}
