//! The library's layers point one way: a module may import (`use crate::…`, or a path
//! `crate::…` anywhere in its code) only modules of a lower layer. Read from the sources, so a
//! new upward import, or a new top-level module not placed in a layer, fails here.

use std::collections::{BTreeMap, BTreeSet};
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

/// `src` without its comments.
fn code_of(src: &str) -> String {
    src.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The first segment of every path that starts with `prefix` (`crate::`, `super::`) in `code`,
/// with the groups of `use crate::{a, b::c}` split into their items.
fn paths_after(code: &str, prefix: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = code[at..].find(prefix) {
        let before = code[..at + i].chars().next_back();
        at += i + prefix.len();
        let rest = &code[at..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue; // e.g. `my_crate::`, or the second `super::` of `super::super::`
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

/// The first segment of every `crate::` path in `src` (comments removed).
fn crate_paths(src: &str) -> Vec<String> {
    paths_after(&code_of(src), "crate::")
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

/// Inside one module, the files (submodules) do not import each other in a cycle (test code
/// aside: a test may drive the module from above).
#[test]
fn no_submodules_import_each_other_in_a_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut problems = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&src)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for dir in dirs {
        let top = dir.file_name().unwrap().to_string_lossy().to_string();
        if top == "cli" {
            continue;
        }
        let subs: BTreeSet<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter_map(|p| {
                let name = p.file_name()?.to_string_lossy().to_string();
                if p.is_dir() {
                    Some(name)
                } else {
                    name.strip_suffix(".rs")
                        .filter(|n| *n != "mod")
                        .map(str::to_string)
                }
            })
            .collect();
        let mut files = Vec::new();
        rust_files(&dir, &mut files);
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for f in &files {
            let rel: Vec<String> = f
                .strip_prefix(&dir)
                .unwrap()
                .components()
                .map(|c| c.as_os_str().to_string_lossy().to_string())
                .collect();
            if rel == ["mod.rs"] || rel.last().is_some_and(|n| n == "tests.rs") {
                continue;
            }
            let me = rel[0].trim_end_matches(".rs").to_string();
            let text = std::fs::read_to_string(f).unwrap();
            let text = text.split("#[cfg(test)]").next().unwrap_or("");
            let code = code_of(text);
            let mut found = paths_after(&code, &format!("crate::{top}::"));
            found.extend(paths_after(&code, &"super::".repeat(rel.len())));
            for n in found {
                if n != me && subs.contains(&n) {
                    edges.entry(me.clone()).or_default().insert(n);
                }
            }
        }
        if let Some(cycle) = find_cycle(&edges) {
            problems.push(format!("src/{top}/: {}", cycle.join(" → ")));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// A cycle of the graph, as the nodes along it (first repeated at the end), if there is one.
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        v: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == v) {
            let mut c = path[i..].to_vec();
            c.push(v.to_string());
            return Some(c);
        }
        if done.contains(v) {
            return None;
        }
        path.push(v.to_string());
        for w in edges.get(v).into_iter().flatten() {
            if let Some(c) = visit(w, edges, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(v.to_string());
        None
    }
    let mut done = BTreeSet::new();
    edges
        .keys()
        .find_map(|v| visit(v, edges, &mut Vec::new(), &mut done))
}

/// The cycle finder finds a cycle of three and none in a chain.
#[test]
fn find_cycle_finds_a_cycle_and_no_other() {
    let graph = |e: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in e {
            g.entry(a.to_string()).or_default().insert(b.to_string());
        }
        g
    };
    let c = find_cycle(&graph(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")])).unwrap();
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 4);
    assert_eq!(
        find_cycle(&graph(&[("a", "b"), ("b", "c"), ("a", "c")])),
        None
    );
    assert_eq!(
        paths_after("use super::super::x; use super::{a, b::c};", "super::"),
        ["super", "a", "b"]
    );
}
