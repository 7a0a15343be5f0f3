//! The library's layers point one way: a module may import (`use crate::…`, or a path
//! `crate::…` anywhere in its code) only modules of a lower layer. Read from the sources, so a
//! new upward import, or a new top-level module not placed in a layer, fails here.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The library's top-level modules, lowest layer first; modules of one layer do not import
/// each other. The input (`case`) knows nothing of the model, the model nothing of the
/// dynamics, the dynamics nothing of the analysis, the analysis nothing of its outputs.
const LAYERS: &[&[&str]] = &[
    &["quote", "text_table"],
    &["linalg"],
    &["error"],
    &["case"],
    &["scheme"],
    &["catenary", "pantograph"],
    &["dynamics"],
    &["metrics"],
    &["report"],
    &["frames"],
    &["study"],
    &["assess", "plot"],
    &["compare"],
    &["record"],
];

/// Names at the crate root that are another module's items or second names of modules.
const ROOT_NAMES: &[(&str, &str)] = &[
    ("Error", "error"),
    ("Result", "error"),
    ("fem", "catenary"),
    ("integrator", "dynamics"),
    ("simulation", "dynamics"),
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// The module a name after `crate::` belongs to.
fn module_of(name: &str) -> &str {
    ROOT_NAMES
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(name, |(_, m)| m)
}

/// The first path segment of every `crate::` path in `src` (comments removed), with the
/// groups of `use crate::{a, b::c}` split into their items.
fn crate_paths(src: &str) -> Vec<String> {
    let code: String = src
        .lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n");
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // e.g. `my_crate::`
        }
        if let Some(group) = rest.strip_prefix('{') {
            let (mut depth, mut item) = (0usize, String::new());
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(ident(&item));
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
            out.push(ident(&item));
        } else {
            out.push(ident(rest));
        }
    }
    out.retain(|n| !n.is_empty() && n != "self");
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("read src/") {
        let p = e.expect("dir entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_module_imports_a_higher_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut problems = Vec::new();
    let mut modules = BTreeSet::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let top = top.trim_end_matches(".rs").to_string();
        // the crate root and the binary (`main.rs`, `cli/`, which import `pantocat::`)
        if top == "lib" || top == "main" || top == "cli" {
            continue;
        }
        modules.insert(top.clone());
        let Some(own) = layer_of(&top) else {
            problems.push(format!("{}: module `{top}` is in no layer", rel.display()));
            continue;
        };
        let text = std::fs::read_to_string(f).unwrap();
        for name in crate_paths(&text) {
            let target = module_of(&name);
            if target == top {
                continue;
            }
            match layer_of(target) {
                None => problems.push(format!(
                    "{}: `crate::{name}` is in no layer (add its module to LAYERS)",
                    rel.display()
                )),
                Some(l) if l >= own => problems.push(format!(
                    "{}: `{top}` imports `crate::{name}` of {} layer",
                    rel.display(),
                    if l == own { "its own" } else { "a higher" }
                )),
                Some(_) => {}
            }
        }
    }
    for m in [
        "case", "catenary", "dynamics", "metrics", "report", "record",
    ] {
        assert!(modules.contains(m), "src/ read: module {m} not found");
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The reader itself: grouped, nested and plain paths, comments and other crates' paths.
#[test]
fn crate_paths_reads_grouped_and_plain_paths() {
    let src = "use crate::case::Case;\n\
               use crate::{Error, frames::{Frame, Snapshot}, self};\n\
               // use crate::record::Recorder;\n\
               let x = crate::report::table(&s); // crate::study\n\
               use other_crate::cli;";
    assert_eq!(crate_paths(src), ["case", "Error", "frames", "report"]);
    assert_eq!(module_of("Result"), "error");
    assert!(layer_of("case") < layer_of("catenary"));
    assert_eq!(layer_of("catenary"), layer_of("pantograph"));
    assert!(layer_of("dynamics") < layer_of("metrics"));
}
