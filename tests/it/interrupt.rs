//! Signals outside the step loop (issue 24): every long phase of a command checks the stop
//! flag and announces itself (`pantocat: started …` with `PANTOCAT_ANNOUNCE=1`), so a test
//! waits for the phase and then signals. An interrupted command exits 130 and writes what it
//! said it would, or says what it did not write: a comparison, an influence ranking and an
//! optimisation need the whole work and write nothing; the figures of `run --plot` are all
//! written or none. A second signal quits at once and leaves no temporary file.
//!
//! Where the phase after the announcement is short, the signal may land after it: the tests
//! then check what holds either way (exit 130, the outputs all or none), and print which.

use crate::common::{Running, Stream};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(300);

/// A measured record over the whole en50318 line: x_m, force_n every 0.05 m.
fn write_record(path: &Path) {
    let tau = std::f64::consts::TAU;
    let mut s = String::from("x_m,force_n\n");
    for i in 0..=12_000 {
        let x = i as f64 * 0.05;
        let f = 120.0 + 30.0 * (tau * x / 60.0).sin() + 10.0 * (tau * x / 9.0).sin();
        s.push_str(&format!("{x},{f:.4}\n"));
    }
    std::fs::write(path, s).unwrap();
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn in_dir(dir: &Path, args: &[&str]) -> Running {
    Running::spawn(
        Command::new(env!("CARGO_BIN_EXE_pantocat"))
            .args(args)
            .current_dir(dir),
    )
}

/// Runs `args` in `dir`, sends it `sig` once its stderr says `phase` began (`None`: its
/// first long phase, [`Running::wait_started`]), and returns its stderr after checking that
/// it exited 130.
fn signalled(dir: &Path, args: &[&str], phase: Option<&str>, sig: &str) -> String {
    let mut c = in_dir(dir, args);
    match phase {
        Some(p) => c.wait_for(Stream::Stderr, p, LIMIT),
        None => c.wait_started(),
    };
    c.signal(sig);
    let out = c.finish(LIMIT);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(130), "{err}");
    err
}

fn no_temporaries(dir: &Path) {
    for f in listing(dir) {
        assert!(
            !(f.contains(".tmp") || f.contains(".partial") || f.contains("pantocat-probe")),
            "left behind: {f} in {:?}",
            listing(dir)
        );
    }
}

/// `compare` stopped while it runs the case: exit 130, it says nothing is written, and nothing
/// is (a comparison needs the whole run).
#[test]
fn an_interrupted_compare_says_it_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    write_record(&dir.path().join("m.csv"));
    let err = signalled(
        dir.path(),
        &[
            "compare",
            "en50318",
            "-q",
            "--measured",
            "m.csv",
            "--json",
            "c.json",
            "--csv",
            "c.csv",
            "--plot",
            "c.svg",
        ],
        Some("pantocat: started stepping"),
        "TERM",
    );
    assert!(err.contains("nothing is written"), "{err}");
    assert!(!err.contains("results so far are being written"), "{err}");
    assert_eq!(listing(dir.path()), ["m.csv"], "{err}");
}

/// `compare` signalled once it aligns the records: exit 130, and its outputs all or none.
#[test]
fn compare_signalled_while_aligning_writes_all_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    write_record(&dir.path().join("m.csv"));
    let err = signalled(
        dir.path(),
        &[
            "compare",
            "en50318",
            "-q",
            "--measured",
            "m.csv",
            "--json",
            "c.json",
            "--csv",
            "c.csv",
            "--plot",
            "c.png",
        ],
        Some("pantocat: started aligning"),
        "INT",
    );
    let files = listing(dir.path());
    let all = ["c.csv", "c.json", "c.png", "m.csv"];
    println!("compare signalled at the alignment: {files:?}");
    assert!(files == ["m.csv"] || files == all, "{files:?}: {err}");
    no_temporaries(dir.path());
}

/// `run --plot DIR` signalled once it draws the figures: exit 130, the CSV written (the run
/// is complete), the six figures all or none (no directory left half full), no temporary file.
#[test]
fn run_signalled_while_drawing_keeps_its_results_and_all_or_no_figures() {
    let dir = tempfile::tempdir().unwrap();
    let err = signalled(
        dir.path(),
        &[
            "run",
            "en50318",
            "-q",
            "--no-save",
            "--csv",
            "r.csv",
            "--plot",
            "figs",
        ],
        Some("pantocat: started drawing the figures"),
        "INT",
    );
    assert!(dir.path().join("r.csv").is_file(), "{err}");
    let figs = dir.path().join("figs");
    let drawn = if figs.exists() {
        listing(&figs)
    } else {
        Vec::new()
    };
    println!("run signalled while drawing: figures {drawn:?}");
    assert!(drawn.is_empty() || drawn.len() == 6, "{drawn:?}: {err}");
    if drawn.is_empty() {
        assert!(!figs.exists(), "an empty figure directory is left");
        assert!(err.contains("--plot figs is not written"), "{err}");
    }
    no_temporaries(dir.path());
}

/// `influence` stopped mid-study: exit 130, it says the ranking is not written, and nothing is.
#[test]
fn an_interrupted_influence_study_says_it_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let err = signalled(
        dir.path(),
        &[
            "influence",
            "en50318",
            "-q",
            "--param",
            "pantograph[0].static_force_n",
            "--json",
            "i.json",
            "--csv",
            "i.csv",
        ],
        None,
        "TERM",
    );
    assert!(err.contains("writes nothing"), "{err}");
    assert!(err.contains("nothing is written"), "{err}");
    assert!(listing(dir.path()).is_empty(), "{:?}", listing(dir.path()));
}

/// `optimise` stopped mid-search: exit 130, it says nothing is written, and nothing is.
#[test]
fn an_interrupted_optimisation_says_it_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let err = signalled(
        dir.path(),
        &[
            "optimise",
            "en50318",
            "-q",
            "--vary",
            "pantograph[0].static_force_n=100:140",
            "--budget",
            "8",
            "--json",
            "o.json",
        ],
        None,
        "INT",
    );
    assert!(err.contains("writes nothing"), "{err}");
    assert!(listing(dir.path()).is_empty(), "{:?}", listing(dir.path()));
}

/// A second signal quits at once: no `.partial` of the recording, no temporary file of an
/// output, is left; a file that is there is complete.
#[cfg(feature = "record")]
#[test]
fn a_double_signal_leaves_no_partial_recording() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = in_dir(
        dir.path(),
        &["run", "en50318", "-q", "--save", "r.rrd", "--csv", "r.csv"],
    );
    c.wait_started();
    c.signal("INT");
    c.wait_for(Stream::Stderr, "pantocat: stopping", LIMIT);
    c.signal("INT");
    let out = c.finish(LIMIT);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    let files = listing(dir.path());
    println!("after two signals: {files:?}");
    no_temporaries(dir.path());
    if files.contains(&"r.rrd".to_string()) {
        let b = std::fs::read(dir.path().join("r.rrd")).unwrap();
        assert!(b.starts_with(b"RRF"), "an incomplete r.rrd");
    }
}

/// `run --serve --save F.rrd` (issue 24, finding 3): the viewer is served after the run until
/// Ctrl-C, and then the recording the user named is written and complete, with the other
/// outputs. The servers listen on fixed ports (9090, 9876): if another process holds them, the
/// test says so and checks nothing (it cannot serve).
#[cfg(feature = "web")]
#[test]
fn a_served_run_stopped_by_ctrl_c_still_writes_the_saved_recording() {
    for port in [9090u16, 9876] {
        if std::net::TcpListener::bind(("127.0.0.1", port)).is_err() {
            println!("port {port} is in use by another process: not tested");
            return;
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let err = signalled(
        dir.path(),
        &[
            "run",
            "en50318",
            "-q",
            "--set",
            "run.end_m=12.0",
            "--set",
            "run.analysis_window_m=[2.0,12.0]",
            "--serve",
            "--save",
            "cs3.rrd",
            "--csv",
            "cs3.csv",
        ],
        Some("still serving it"),
        "INT",
    );
    assert!(err.contains("recording: "), "{err}");
    no_temporaries(dir.path());
    let b = std::fs::read(dir.path().join("cs3.rrd")).expect("the saved recording");
    assert!(
        b.len() > 16 && b.starts_with(b"RRF"),
        "cs3.rrd is no recording"
    );
    let csv = std::fs::read_to_string(dir.path().join("cs3.csv")).expect("the CSV");
    assert!(
        csv.lines().count() > 100,
        "a short CSV: {} lines",
        csv.lines().count()
    );
}
