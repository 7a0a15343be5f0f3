//! Helpers shared by the integration tests (each test file uses a subset of them).

use pantocat::case::Case;
use pantocat::simulation::{self, Model, NoObserver, RunResult};
use std::path::PathBuf;
use std::process::{Command, Output};

/// A built-in case, parsed and validated.
pub fn builtin(name: &str) -> Case {
    Case::load(name)
        .unwrap_or_else(|e| panic!("built-in case {name}: {e}"))
        .0
}

/// A built-in case changed by `edit`, validated again.
pub fn builtin_with(name: &str, edit: impl FnOnce(&mut Case)) -> Case {
    let mut case = builtin(name);
    edit(&mut case);
    case.validate()
        .unwrap_or_else(|e| panic!("{name} after the edit: {e}"));
    case
}

/// Builds the model and runs it to the end; panics if the run stopped early.
pub fn run_case(case: &Case) -> (Model, RunResult) {
    let model = Model::build(case).unwrap_or_else(|e| panic!("{}: {e}", case.name));
    let result = simulation::run(&model, &mut NoObserver);
    assert!(
        result.stopped_early.is_none(),
        "{} at {} km/h stopped early: {:?}",
        case.name,
        case.run.speed_kmh,
        result.stopped_early
    );
    assert_eq!(result.steps_done, result.steps_planned);
    (model, result)
}

/// Indices of the samples with position in [a, b].
pub fn window(x_m: &[f64], a: f64, b: f64) -> Vec<usize> {
    (0..x_m.len())
        .filter(|&i| x_m[i] >= a && x_m[i] <= b)
        .collect()
}

pub fn mean_at(values: &[f64], idx: &[usize]) -> f64 {
    idx.iter().map(|&i| values[i]).sum::<f64>() / idx.len() as f64
}

/// Population standard deviation over the given samples.
pub fn std_at(values: &[f64], idx: &[usize]) -> f64 {
    let m = mean_at(values, idx);
    (idx.iter().map(|&i| (values[i] - m).powi(2)).sum::<f64>() / idx.len() as f64).sqrt()
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The text of the EN 50318 case file as shipped.
/// `--set` of a quarter of en50318's time step (0.5 ms): four times the steps, so that a run
/// is still going when a test signals it after 1–1.5 s (at the case's own step a run takes
/// ≈ 1.1–2 s on the project's machine, too near).
pub const QUARTER_STEP: [&str; 2] = ["--set", "integration.dt_s=0.000125"];

pub fn en50318_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/cases/en50318.toml");
    std::fs::read_to_string(path).expect("assets/cases/en50318.toml")
}

/// A path in the integration tests' scratch directory, unique per process.
pub fn tmp_path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pantocat-tests");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(format!("{}-{name}", std::process::id()))
}

/// Runs the `pantocat` binary with `args`.
pub fn pantocat(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pantocat"))
        .args(args)
        .output()
        .expect("run the pantocat binary")
}

/// Sends `signal` ("INT", "TERM", …) to a running child with `kill`, as a user's terminal or a
/// scheduler would; panics if it cannot be delivered.
pub fn send_signal(child: &std::process::Child, signal: &str) {
    let st = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("run kill");
    assert!(st.success(), "kill -{signal} {} failed", child.id());
}

/// `--set` overrides that make en50318 a short, coarse run for CLI tests of studies and plots:
/// 0.5 m elements, 180 m of line, the last 60 m analysed.
pub const SHORT: [&str; 6] = [
    "--set",
    "line.element_length_m=0.5",
    "--set",
    "run.end_m=180",
    "--set",
    "run.analysis_window_m=[120,180]",
];

/// Asserts a command succeeded, showing its exit code and stderr if not.
pub fn ok(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what}: exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A JSON file, parsed.
pub fn json_of(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("the JSON file")).expect("JSON")
}
