//! Helpers shared by the integration tests (each test file uses a subset of them).

use pantocat::case::Case;
use pantocat::dynamics::simulation::{self, Model, NoObserver, RunResult};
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
        result.end.is_completed(),
        "{} at {} km/h stopped early: {:?}",
        case.name,
        case.run.speed_kmh,
        result.end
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

/// Sends `signal` ("INT", "TERM", "KILL", …) to `child` with `kill`, as a user's terminal or
/// a scheduler would. Panics if the child has already ended: it is then reaped here, its pid
/// may belong to another process by now, and no signal is sent. Until then the pid is the
/// child's, even if it ended a moment ago (a zombie keeps it): taking the child by `&mut`
/// means nothing else can reap it in between.
pub fn signal(child: &mut std::process::Child, signal: &str) {
    if let Some(st) = child.try_wait().expect("poll the child") {
        panic!(
            "pid {} ended ({st}) before SIG{signal} could be sent: no signal sent",
            child.id()
        );
    }
    let st = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("run kill");
    assert!(st.success(), "kill -{signal} {} failed", child.id());
}

/// Which of a child's output streams a line came from.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Stream {
    Stdout,
    Stderr,
}

/// A child process whose stdout and stderr are read line by line on threads, so that a test
/// can wait for what the process says before it signals it, instead of sleeping: with
/// `PANTOCAT_ANNOUNCE=1` (set here) pantocat prints `pantocat: started …` on stderr once the
/// work a signal would interrupt has begun ([`Running::wait_started`]).
///
/// Signals go only to a child that has not been reaped ([`Running::signal`]): until it is
/// waited for, its pid stays its own (a zombie keeps it), so a signal can never land on
/// another test's process that was given the same pid.
pub struct Running {
    child: std::process::Child,
    lines: std::sync::mpsc::Receiver<(Stream, String)>,
    out: Option<std::thread::JoinHandle<Vec<u8>>>,
    err: Option<std::thread::JoinHandle<Vec<u8>>>,
}

/// Reads `r` to its end on a thread, sending each line and returning all of it.
fn pump(
    r: impl std::io::Read + Send + 'static,
    which: Stream,
    tx: std::sync::mpsc::Sender<(Stream, String)>,
) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        use std::io::BufRead;
        let mut all = Vec::new();
        let mut r = std::io::BufReader::new(r);
        loop {
            let mut line = Vec::new();
            match r.read_until(b'\n', &mut line) {
                Ok(0) | Err(_) => break,
                Ok(_) => {
                    all.extend_from_slice(&line);
                    let _ = tx.send((which, String::from_utf8_lossy(&line).into_owned()));
                }
            }
        }
        all
    })
}

impl Running {
    /// Starts `cmd` with both output streams piped and `PANTOCAT_ANNOUNCE=1`.
    pub fn spawn(cmd: &mut Command) -> Running {
        use std::process::Stdio;
        let mut child = cmd
            .env("PANTOCAT_ANNOUNCE", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the command");
        let (tx, lines) = std::sync::mpsc::channel();
        let out = pump(child.stdout.take().unwrap(), Stream::Stdout, tx.clone());
        let err = pump(child.stderr.take().unwrap(), Stream::Stderr, tx);
        Running {
            child,
            lines,
            out: Some(out),
            err: Some(err),
        }
    }

    /// Starts the `pantocat` binary with `args` (see [`Running::spawn`]).
    pub fn pantocat<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Running {
        Running::spawn(Command::new(env!("CARGO_BIN_EXE_pantocat")).args(args))
    }

    /// The process id (for messages).
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Waits until a line of `stream` contains `needle`, and returns that line. Panics (after
    /// killing the child) if both streams end first, i.e. the process ended without saying it,
    /// or after `limit`, a hang guard far above the expected time.
    pub fn wait_for(&mut self, stream: Stream, needle: &str, limit: std::time::Duration) -> String {
        let deadline = std::time::Instant::now() + limit;
        let mut seen = String::new();
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.lines.recv_timeout(left) {
                Ok((s, line)) => {
                    if s == stream && line.contains(needle) {
                        return line;
                    }
                    seen.push_str(&line);
                }
                Err(e) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    let why = match e {
                        std::sync::mpsc::RecvTimeoutError::Timeout => "not within the limit",
                        std::sync::mpsc::RecvTimeoutError::Disconnected => "the process ended",
                    };
                    panic!("waited for {needle:?} on {stream:?}: {why}; it said:\n{seen}");
                }
            }
        }
    }

    /// Waits for `pantocat: started …` on stderr: the command's work has begun.
    pub fn wait_started(&mut self) -> String {
        self.wait_for(
            Stream::Stderr,
            "pantocat: started ",
            std::time::Duration::from_secs(300),
        )
    }

    /// Sends `signal` to the child ([`signal`]).
    pub fn signal(&mut self, signal: &str) {
        self::signal(&mut self.child, signal);
    }

    /// Waits for the child to end (killing it and panicking after `limit`, a hang guard far
    /// above the expected time) and returns its whole output.
    pub fn finish(mut self, limit: std::time::Duration) -> Output {
        let deadline = std::time::Instant::now() + limit;
        let status = loop {
            if let Some(st) = self.child.try_wait().expect("poll the child") {
                break st;
            }
            if std::time::Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("pid {} did not end within {limit:?}", self.child.id());
            }
            // polls the exit for the hang guard; orders nothing
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let stdout = self.out.take().unwrap().join().unwrap_or_default();
        let stderr = self.err.take().unwrap().join().unwrap_or_default();
        Output {
            status,
            stdout,
            stderr,
        }
    }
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
