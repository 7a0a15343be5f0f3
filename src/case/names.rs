//! Field names as an engineer reads them: the unit from a field's suffix, a readable name
//! for a dotted path (tables, charts and plots; the JSON keeps the path).

use super::Case;

/// The unit of a field, read from its name's suffix.
pub fn unit_of(key: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_kg_per_m", "kg/m"),
        ("_n_per_m", "N/m"),
        ("_ns_per_m2", "N s/m²"),
        ("_ns_per_m", "N s/m"),
        ("_nm2", "N m²"),
        ("_m2", "m²"),
        ("_kmh", "km/h"),
        ("_per_s", "1/s"),
        ("_hz", "Hz"),
        ("_kg", "kg"),
        ("_n", "N"),
        ("_s", "s"),
        ("_m", "m"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map(|(_, u)| *u)
        .unwrap_or("")
}

/// A case field's name as an engineer reads it, with its unit: `pantograph[0].stages[0].
/// mass_kg` is "P1 head mass (kg)" (the stage's name from `case`, else "stage 1"),
/// `contact_wire.tension_n` "contact wire tension (N)". For tables, charts and plots; the
/// JSON keeps the path.
pub fn readable_name(case: Option<&Case>, path: &str) -> String {
    let mut words: Vec<String> = Vec::new();
    let mut pantograph: Option<usize> = None;
    let parts: Vec<&str> = path.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (*part, None),
        };
        if k + 1 == parts.len() && index.is_none() {
            let unit = unit_of(name);
            let stem = SUFFIX_WORDS
                .iter()
                .find_map(|s| name.strip_suffix(s))
                .unwrap_or(name);
            words.push(stem.replace('_', " "));
            if !unit.is_empty() {
                words.push(format!("({unit})"));
            }
            break;
        }
        match (name, index) {
            ("pantograph", i) => {
                pantograph = i;
                words.push(format!("P{}", i.unwrap_or(0) + 1));
            }
            ("stages", Some(j)) => words.push(
                pantograph
                    .and_then(|i| case?.pantographs.get(i)?.stages.get(j))
                    .map_or_else(|| format!("stage {}", j + 1), |s| s.name.clone()),
            ),
            ("contact_wire", _) => words.push("contact wire".into()),
            ("messenger_wire", _) => words.push("messenger".into()),
            ("droppers", _) => words.push("dropper".into()),
            ("supports", _) => words.push("support".into()),
            ("line" | "run" | "integration", _) => {}
            (other, i) => words.push(match i {
                Some(i) => format!("{} {}", other.replace('_', " "), i + 1),
                None => other.replace('_', " "),
            }),
        }
    }
    words.join(" ")
}

/// Unit suffixes of field names, longest first (the words before them name the field).
const SUFFIX_WORDS: &[&str] = &[
    "_kg_per_m",
    "_n_per_m",
    "_ns_per_m2",
    "_ns_per_m",
    "_nm2",
    "_m2",
    "_kmh",
    "_per_s",
    "_hz",
    "_kg",
    "_mm",
    "_n",
    "_s",
    "_m",
];
