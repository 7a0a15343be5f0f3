//! Model build cost against line length: `cargo run --release --example build_bench [CASE]
//! [SPANS...]`.
//!
//! For each number of spans (default 10, 50, 100, 200) of the case (default en50318), builds
//! the model (catenary assembly and static shape finding, pantographs) in a fresh child process,
//! so that each row's peak resident memory (`VmHWM` from /proc/self/status) is its own, and
//! prints spans, catenary DOFs, droppers, build time and peak RSS.

use pantocat::case::Case;
use pantocat::dynamics::simulation::Model;
use std::process::Command;
use std::time::Instant;

mod common;
use common::peak_rss_mb;

/// One build in this process; prints one table row.
fn one(name: &str, spans: usize) -> Result<(), String> {
    let (mut case, _) = Case::load(name).map_err(|e| e.to_string())?;
    case.line.spans = spans;
    case.validate().map_err(|e| e.to_string())?;
    let t = Instant::now();
    let model = Model::build(&case).map_err(|e| e.to_string())?;
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{:>6} {:>9} {:>9} {:>12.3} {:>13.1}",
        spans,
        model.catenary.n_free,
        model.catenary.droppers.len(),
        secs,
        peak_rss_mb()
    );
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--one") {
        let (name, spans) = (&args[1], args[2].parse().unwrap_or(10));
        if let Err(e) = one(name, spans) {
            eprintln!("{spans} spans: {e}");
            std::process::exit(1);
        }
        return;
    }
    let name = args
        .iter()
        .find(|a| a.parse::<usize>().is_err())
        .cloned()
        .unwrap_or_else(|| "en50318".into());
    let mut spans: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    if spans.is_empty() {
        spans = vec![10, 50, 100, 200];
    }
    println!("pantocat build_bench: {name}, model build (catenary statics + pantographs)");
    println!(
        "{:>6} {:>9} {:>9} {:>12} {:>13}",
        "spans", "DOFs", "droppers", "build (s)", "peak RSS (MB)"
    );
    let exe = std::env::current_exe().expect("own executable");
    for n in spans {
        let status = Command::new(&exe)
            .args(["--one", &name, &n.to_string()])
            .status();
        if !matches!(status, Ok(s) if s.success()) {
            eprintln!("{n} spans: the build failed ({status:?})");
        }
    }
}
