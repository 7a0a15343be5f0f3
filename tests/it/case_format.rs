//! `docs/case-format.md` against the program, so that the reference of the case file cannot
//! drift from the validation: every field a built-in case has (as `pantocat show` prints it),
//! every field of the bad-input corpus (`tests/corpus/fields.tsv`) and every field an error
//! message names has a row in the document; and every range the program states when it refuses
//! a value (`must be in [a, b] unit`, `1..=n`, `strictly between`, `within ±x`, `≥ x`, the
//! Newmark stability bounds) is a range written in that field's row, with the same brackets,
//! the same numeric bounds and the same unit. The program is asked, never copied: each field is
//! set to −1e308, 0, 1e9 and 1e308 through `pantocat show --set` and the refusals are read.

use std::collections::{BTreeMap, BTreeSet};

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/case-format.md");
const FIELDS_TSV: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/corpus/fields.tsv");

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}
const CASES: &[&str] = &[
    "en50318",
    "zhou-zhang-2011",
    "benchmark-55m",
    "cn-simple-irregular",
    "system25",
    "system25-unstitched",
];
const PROBES: &[&str] = &["-1e308", "0", "1000000000", "1e308"];

#[derive(Clone, Debug, PartialEq)]
enum Bound {
    Num(f64),
    /// A bound that depends on other fields, written in letters in the document.
    Sym(String),
}

#[derive(Clone, Debug)]
struct Interval {
    lo: Bound,
    hi: Bound,
    lo_closed: bool,
    hi_closed: bool,
}

impl Interval {
    /// The same range: equal brackets, equal bounds where both are numbers (a bound in
    /// letters in the document stands for whatever number the case gives).
    fn agrees_with(&self, stated: &Interval) -> bool {
        let same = |a: &Bound, b: &Bound| match (a, b) {
            (Bound::Num(x), Bound::Num(y)) => {
                x == y || (x - y).abs() <= 1e-9 * x.abs().max(y.abs())
            }
            (Bound::Sym(_), _) | (_, Bound::Sym(_)) => true,
        };
        self.lo_closed == stated.lo_closed
            && self.hi_closed == stated.hi_closed
            && same(&self.lo, &stated.lo)
            && same(&self.hi, &stated.hi)
    }
}

struct Row {
    /// The path as the document writes it (the row's first).
    path: String,
    line: usize,
    unit: String,
    intervals: Vec<Interval>,
}

/// A field path with its list indices dropped: `pantograph[0].stages[1].mass_kg` and
/// `pantograph[i].stages[j].mass_kg` are both `pantograph.stages.mass_kg`.
fn normalise(path: &str) -> String {
    let mut out = String::new();
    let mut depth = 0;
    for ch in path.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => out.push(ch),
            _ => {}
        }
    }
    out
}

/// The text between backticks, in order.
fn backticked(cell: &str) -> Vec<&str> {
    cell.split('`').skip(1).step_by(2).collect()
}

fn number(s: &str) -> Option<f64> {
    let s = s.trim();
    if let Ok(v) = s.parse::<f64>() {
        return Some(v);
    }
    let (a, b) = s.split_once('/')?;
    Some(a.trim().parse::<f64>().ok()? / b.trim().parse::<f64>().ok()?)
}

fn bound(s: &str) -> Bound {
    match number(s) {
        Some(v) => Bound::Num(v),
        None => Bound::Sym(s.trim().to_string()),
    }
}

/// `[a, b]`, `(a, b]`, `[a, b)`, `(a, b)` or `a..=b`, as the document writes a range.
fn doc_interval(token: &str) -> Option<Interval> {
    if let Some((a, b)) = token.split_once("..=") {
        return Some(Interval {
            lo: bound(a),
            hi: bound(b),
            lo_closed: true,
            hi_closed: true,
        });
    }
    let open = token.chars().next()?;
    let close = token.chars().last()?;
    if !matches!(open, '[' | '(') || !matches!(close, ']' | ')') || token.starts_with("[[") {
        return None;
    }
    let (a, b) = token[1..token.len() - 1].split_once(", ")?;
    Some(Interval {
        lo: bound(a),
        hi: bound(b),
        lo_closed: open == '[',
        hi_closed: close == ']',
    })
}

/// Every table row of the document that starts with a field path: each path (normalised)
/// with the row's unit and ranges.
fn doc_rows() -> BTreeMap<String, Row> {
    let mut rows = BTreeMap::new();
    for (n, line) in read(DOC).lines().enumerate() {
        if !line.starts_with("| `") {
            continue;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        assert!(
            cells.len() >= 7,
            "docs/case-format.md:{}: a field row has five columns (field, unit, default, allowed, meaning): {line}",
            n + 1
        );
        let unit = if cells[2] == "—" { "" } else { cells[2] };
        let intervals: Vec<Interval> = backticked(cells[4])
            .into_iter()
            .filter_map(doc_interval)
            .collect();
        for path in backticked(cells[1]) {
            let old = rows.insert(
                normalise(path),
                Row {
                    path: path.to_string(),
                    line: n + 1,
                    unit: unit.to_string(),
                    intervals: intervals.clone(),
                },
            );
            assert!(old.is_none(), "docs/case-format.md: `{path}` has two rows");
        }
    }
    rows
}

/// The field paths `pantocat show CASE` prints (sections and keys, before `derived`).
fn show_keys(case: &str) -> Vec<String> {
    let out = crate::common::pantocat(&["show", case]);
    assert!(out.status.success(), "pantocat show {case} failed");
    let text = String::from_utf8(out.stdout).unwrap();
    let mut section = String::new();
    let mut keys = Vec::new();
    // the first two lines are the case's name and description
    for line in text.lines().skip(2) {
        if line == "derived" {
            break;
        }
        if let Some(header) = line.strip_prefix('[') {
            let header = header.split(" #").next().unwrap().trim_end();
            section = header.strip_suffix(']').unwrap_or(header).to_string();
            continue;
        }
        let Some(key) = line.split_whitespace().next() else {
            continue;
        };
        if key
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        {
            keys.push(if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            });
        }
    }
    assert!(
        keys.len() > 30,
        "pantocat show {case}: too few fields read: {keys:?}"
    );
    keys
}

/// Every table of a case: its path, a case that has it, and a `--set` that gives it an
/// unknown field (`deny_unknown_fields` then lists the struct's fields).
const STRUCTS: &[(&str, &str, &str)] = &[
    ("", "en50318", "zzz_unknown=1"),
    ("line", "en50318", "line.zzz_unknown=1"),
    ("line.span[0]", "en50318", "line.span=[{zzz_unknown = 1}]"),
    ("contact_wire", "en50318", "contact_wire.zzz_unknown=1"),
    ("messenger_wire", "en50318", "messenger_wire.zzz_unknown=1"),
    ("droppers", "en50318", "droppers.zzz_unknown=1"),
    ("supports", "en50318", "supports.zzz_unknown=1"),
    ("damping", "en50318", "damping.zzz_unknown=1"),
    ("damping", "zhou-zhang-2011", "damping.zzz_unknown=1"),
    ("pantograph[0]", "en50318", "pantograph[0].zzz_unknown=1"),
    (
        "pantograph[0].stages[0]",
        "en50318",
        "pantograph[0].stages[0].zzz_unknown=1",
    ),
    (
        "pantograph[0].aerodynamic",
        "zhou-zhang-2011",
        "pantograph[0].aerodynamic.zzz_unknown=1",
    ),
    ("contact", "en50318", "contact.zzz_unknown=1"),
    ("integration", "en50318", "integration.zzz_unknown=1"),
    ("run", "en50318", "run.zzz_unknown=1"),
    (
        "irregularity",
        "cn-simple-irregular",
        "irregularity.zzz_unknown=1",
    ),
];

/// The fields serde expects where `--set` gave an unknown one: "expected one of `a`, `b`",
/// "expected `a` or `b`", "expected `a`".
fn struct_fields(case: &str, set: &str) -> Vec<String> {
    let out = crate::common::pantocat(&["show", case, "--set", set]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let expected = stderr
        .split_once("expected ")
        .map(|(_, r)| r.lines().next().unwrap_or(""))
        .unwrap_or_else(|| panic!("pantocat show {case} --set {set}: no list of fields: {stderr}"));
    let fields: Vec<String> = backticked(expected).into_iter().map(String::from).collect();
    assert!(
        !fields.is_empty(),
        "pantocat show {case} --set {set}: {stderr}"
    );
    fields
}

/// What a refusal states: the field it names, the range and its unit, if the message has
/// one of the forms the validation writes.
fn refusal(stderr: &str) -> Option<(String, Interval, String)> {
    let line = stderr.lines().find(|l| l.starts_with("error: `"))?;
    let rest = &line["error: `".len()..];
    let (field, msg) = rest.split_once('`')?;
    let msg = msg.split(" [from `").next().unwrap();
    // the unit after a range: up to the reason in brackets, if any
    let unit_of = |after: &str| -> String {
        let after = after.split(" (").next().unwrap();
        after.split([',', ';']).next().unwrap().trim().to_string()
    };
    let interval = |lo: &str, hi: &str, lc: bool, hc: bool| Interval {
        lo: bound(lo),
        hi: bound(hi),
        lo_closed: lc,
        hi_closed: hc,
    };
    let found = if let Some((_, r)) = msg
        .split_once("must be in ")
        .or_else(|| msg.split_once("must be a stage number "))
        .or_else(|| msg.split_once("pantographs: must be "))
        .or_else(|| msg.split_once("stages: must be "))
    {
        if let Some((a, tail)) = r.split_once("..=") {
            let b: String = tail.chars().take_while(|c| c.is_ascii_digit()).collect();
            let after = &tail[b.len()..];
            (interval(a, &b, true, true), unit_of(after))
        } else {
            let open = r.chars().next()?;
            let end = r.find([']', ')'])?;
            let close = r[end..].chars().next()?;
            let (a, b) = r[1..end].split_once(", ")?;
            (
                interval(a, b, open == '[', close == ']'),
                unit_of(&r[end + 1..]),
            )
        }
    } else if let Some((_, r)) = msg.split_once("strictly between ") {
        let (a, r) = r.split_once(" and ")?;
        let b = r.split_whitespace().next()?;
        (interval(a, b, false, false), unit_of(&r[b.len()..]))
    } else if let Some((_, r)) = msg.split_once("unconditional stability needs ") {
        let mut parts = r.split(" ≤ ");
        let a = parts.next()?;
        parts.next()?;
        let b = parts.next()?.split_whitespace().next()?;
        (interval(a, b, true, true), String::new())
    } else if let Some((_, r)) = msg.split_once("must be within ±") {
        let x = r.split_whitespace().next()?;
        (
            interval(&format!("-{x}"), x, true, true),
            unit_of(&r[x.len()..]),
        )
    } else if let Some((_, r)) = msg.split_once("must be ≥ ") {
        let x = r.split_whitespace().next()?;
        (interval(x, "inf", true, false), unit_of(&r[x.len()..]))
    } else {
        return None;
    };
    Some((field.to_string(), found.0, found.1))
}

/// The `--set` path of a corpus entry's arguments (the last `--set PATH=VALUE`).
fn set_path(args: &str) -> Option<&str> {
    let last = args.rsplit("--set ").next()?;
    Some(last.split('=').next()?.trim())
}

#[test]
fn doc_matches_the_validation() {
    let rows = doc_rows();
    let mut problems = Vec::new();

    // 1. every field of the built-in cases, as `show` prints them resolved
    let mut case_of: BTreeMap<String, (&str, String)> = BTreeMap::new();
    for case in CASES {
        for key in show_keys(case) {
            let n = normalise(&key);
            if !rows.contains_key(&n) {
                problems.push(format!("`{key}` (pantocat show {case}) has no row"));
            }
            case_of.entry(n).or_insert((case, key));
        }
    }

    // 1b. every field of the case structs, as serde lists them when it refuses an unknown one
    for (table, case, set) in STRUCTS {
        for field in struct_fields(case, set) {
            let path = if table.is_empty() {
                field.clone()
            } else {
                format!("{table}.{field}")
            };
            let n = normalise(&path);
            let is_table = STRUCTS
                .iter()
                .any(|(t, _, _)| !t.is_empty() && normalise(t) == n);
            if !is_table && !rows.contains_key(&n) {
                problems.push(format!("`{path}` (a field of the case structs) has no row"));
            }
        }
    }

    // 2. every field of the corpus; its `show` entries (value 1e308) are probes
    let mut probes: Vec<Vec<String>> = Vec::new();
    let mut corpus_fields = BTreeSet::new();
    for line in read(FIELDS_TSV).lines().filter(|l| !l.starts_with('#')) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (id, args, options) = (cols[0], cols[2], cols.get(5).copied().unwrap_or(""));
        let Some(path) = set_path(args) else { continue };
        corpus_fields.insert(normalise(path));
        if !rows.contains_key(&normalise(path)) {
            problems.push(format!(
                "`{path}` (tests/corpus/fields.tsv, {id}) has no row"
            ));
        }
        if !(id.starts_with("show-") && id.ends_with("-huge")) {
            continue;
        }
        let case = options
            .split_whitespace()
            .find_map(|o| o.strip_prefix("case:"))
            .expect("a corpus entry names its case");
        for v in PROBES {
            let words: Vec<String> = args
                .split_whitespace()
                .map(|w| match w {
                    "case.toml" => case.to_string(),
                    w if w.starts_with(&format!("{path}=")) => format!("{path}={v}"),
                    w => w.to_string(),
                })
                .collect();
            probes.push(words);
        }
    }

    // 3. the fields the document has and a built-in case holds, probed the same way
    for (n, (case, key)) in &case_of {
        if corpus_fields.contains(n) {
            continue;
        }
        for v in PROBES {
            probes.push(vec![
                "show".into(),
                case.to_string(),
                "--set".into(),
                format!("{key}={v}"),
            ]);
        }
    }
    // the document's other fields, on en50318 (the first of each list)
    for n in rows.keys() {
        if corpus_fields.contains(n) || case_of.contains_key(n) {
            continue;
        }
        let path = rows[n]
            .path
            .replace("[i]", "[0]")
            .replace("[j]", "[0]")
            .replace("[k]", "[0]");
        for v in PROBES {
            probes.push(vec![
                "show".into(),
                "en50318".into(),
                "--set".into(),
                format!("{path}={v}"),
            ]);
        }
    }
    // a given profile's height (the random one switched off, since both are refused together)
    for dz in ["1", "-1"] {
        probes.push(
            [
                "show",
                "cn-simple-irregular",
                "--set",
                "irregularity.rms_m=0",
                "--set",
                &format!("irregularity.profile_m=[[10.0, {dz}]]"),
            ]
            .map(String::from)
            .to_vec(),
        );
    }

    // 4. each refusal's range against the row of the field it names
    let mut confirmed: BTreeSet<(String, usize)> = BTreeSet::new();
    let mut refusals = 0;
    for words in &probes {
        let args: Vec<&str> = words.iter().map(String::as_str).collect();
        let out = crate::common::pantocat(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let Some((field, stated, unit)) = refusal(&stderr) else {
            continue;
        };
        refusals += 1;
        let n = normalise(&field);
        let Some(row) = rows.get(&n) else {
            problems.push(format!(
                "`{field}` is named by `pantocat {}` but has no row: {}",
                args.join(" "),
                stderr.trim()
            ));
            continue;
        };
        match row.intervals.iter().position(|i| i.agrees_with(&stated)) {
            Some(k) => {
                confirmed.insert((n.clone(), k));
            }
            None => problems.push(format!(
                "docs/case-format.md:{}: `{field}`: the program states {stated:?}, the row has {:?} (`pantocat {}`: {})",
                row.line,
                row.intervals,
                args.join(" "),
                stderr.trim()
            )),
        }
        if !unit.is_empty() && unit != row.unit {
            problems.push(format!(
                "docs/case-format.md:{}: `{field}`: the program's unit is {unit:?}, the row's {:?}",
                row.line, row.unit
            ));
        }
    }
    assert!(
        refusals > 100,
        "only {refusals} refusals were read: the message forms changed?"
    );

    // 5. every range of a corpus field is one the program states
    for (n, row) in &rows {
        for (k, interval) in row.intervals.iter().enumerate() {
            if corpus_fields.contains(n) && !confirmed.contains(&(n.clone(), k)) {
                problems.push(format!(
                    "docs/case-format.md:{}: `{n}`: the range {interval:?} is stated by no refusal of the probes",
                    row.line
                ));
            }
        }
    }
    let unchecked: Vec<_> = rows
        .iter()
        .filter(|(n, r)| (0..r.intervals.len()).any(|k| !confirmed.contains(&((*n).clone(), k))))
        .map(|(n, _)| n.as_str())
        .collect();
    eprintln!(
        "case_format: {} rows, {} probes, {refusals} refusals read; ranges no probe reaches: {unchecked:?}",
        rows.len(),
        probes.len()
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn refusals_are_read() {
    let (f, i, u) = refusal(
        "error: `run.speed_kmh`: 0 km/h is not allowed: must be in [1, 438.2) km/h (below 1 km/h …) [from `--set run.speed_kmh=0`]",
    )
    .unwrap();
    assert_eq!((f.as_str(), u.as_str()), ("run.speed_kmh", "km/h"));
    assert!(i.lo_closed && !i.hi_closed && i.lo == Bound::Num(1.0) && i.hi == Bound::Num(438.2));
    let (_, i, u) =
        refusal("error: `line.spans`: 0 is not allowed: must be in 1..=200 (a tensioned …)")
            .unwrap();
    assert_eq!(
        (i.lo, i.hi, u.as_str()),
        (Bound::Num(1.0), Bound::Num(200.0), "")
    );
    let (_, i, u) = refusal("error: `x`: 1e308 m is outside its span: must be strictly between 0 and 60 m [from `--set x=1e308`]").unwrap();
    assert!(!i.lo_closed && !i.hi_closed && i.hi == Bound::Num(60.0) && u == "m");
    let t = doc_interval("[-1/3, 0]").unwrap();
    assert_eq!(t.lo, Bound::Num(-1.0 / 3.0));
    assert!(doc_interval("[[x, dz], …]").is_none());
    assert!(doc_interval("\"band\"").is_none());
    assert_eq!(
        normalise("pantograph[i].stages[0].mass_kg"),
        "pantograph.stages.mass_kg"
    );
}
