//! `run --plot`: one figure file (a name ending in .svg or .png: the force figure), or a
//! directory of figures (a name without an extension, or an existing directory):
//! [`FIGURES`] each as SVG and PNG.
//!
//! The paths go through the command's output planning (`output::plan`) like every other
//! output: in an existing directory each figure file is checked (no directory, device or
//! input case in its place, no clash with `--csv` and the others); a directory not yet made
//! is checked as a new file would be (its parent exists and is writable, nothing else takes
//! its path) and is made only when the figures are written, after the run: a failed run
//! leaves nothing.

use super::output::{self, Target};
use pantocat::catenary::MAX_WIRES_AT_HEAD;
use pantocat::dynamics::simulation::{Model, RunResult};
use pantocat::frames::WireShare;
use pantocat::plot::droppers::{DropperMap, DropperSamples};
use pantocat::plot::force::ForcePlot;
use pantocat::plot::uplift::UpliftPlot;
use pantocat::plot::{self, Format};
use pantocat::report::Analysis;
use pantocat::{Error, Result};
use std::path::{Path, PathBuf};

/// The figures of a `--plot DIR`, by file stem.
pub const FIGURES: [&str; 3] = ["force", "uplift", "droppers"];
const FORMATS: [(&str, Format); 2] = [("svg", Format::Svg), ("png", Format::Png)];

/// What `--plot` asks for.
pub enum Request {
    File(Format),
    /// An existing directory: the figure files in it.
    Dir(Vec<(PathBuf, Format)>),
    /// A directory to make.
    NewDir,
}

impl Request {
    /// Whether the figures need the dropper forces of every snapshot.
    pub fn needs_droppers(&self) -> bool {
        !matches!(self, Request::File(_))
    }
}

/// Reads `--plot PATH`: a directory, or a file named .svg/.png; anything else is refused.
pub fn request(path: &Path) -> Result<Request> {
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        let files = FIGURES
            .iter()
            .flat_map(|f| {
                FORMATS
                    .iter()
                    .map(move |(e, fmt)| (path.join(format!("{f}.{e}")), *fmt))
            })
            .collect();
        return Ok(Request::Dir(files));
    }
    match path.extension() {
        None => Ok(Request::NewDir),
        Some(_) => Format::of_path("--plot", path).map(Request::File).map_err(|_| {
            Error::input(
                "--plot",
                format!(
                    "{}: a figure's name must end in .svg or .png; a directory of figures is named without an extension",
                    path.display()
                ),
            )
        }),
    }
}

/// The paths `--plot` adds to the output plan.
pub fn planned(path: &Path, req: &Request) -> Vec<PathBuf> {
    match req {
        Request::Dir(files) => files.iter().map(|(p, _)| p.clone()).collect(),
        Request::File(_) | Request::NewDir => vec![path.to_path_buf()],
    }
}

/// The planned targets of `--plot`, taken out of the plan.
pub enum Planned {
    File(Target, Format),
    Dir(Vec<(Target, Format)>),
    NewDir(Target),
}

impl Planned {
    pub fn take(targets: &mut output::Plan, req: Request) -> Option<Planned> {
        match req {
            Request::File(f) => targets.take("--plot").map(|t| Planned::File(t, f)),
            Request::NewDir => targets.take("--plot").map(Planned::NewDir),
            Request::Dir(files) => files
                .into_iter()
                .map(|(_, f)| targets.take("--plot").map(|t| (t, f)))
                .collect::<Option<Vec<_>>>()
                .map(Planned::Dir),
        }
    }
}

/// What the figures are drawn from.
pub struct RunData<'a> {
    pub model: &'a Model,
    pub result: &'a RunResult,
    pub analysis: &'a Analysis,
    pub droppers: Option<DropperSamples>,
    /// Per pantograph, the contact wires' shares of its force at every step (a line of
    /// several tension sections, for the force figure).
    pub shares: Option<Vec<Vec<[WireShare; MAX_WIRES_AT_HEAD]>>>,
}

/// Pantograph 1's first and last time in the analysis window (s).
fn window_time(result: &RunResult, [a, b]: [f64; 2]) -> Option<[f64; 2]> {
    let p = result.pantographs.first()?;
    let inside = |k: &usize| (a..=b).contains(&p.x_m[*k]);
    let first = (0..p.x_m.len()).find(inside)?;
    let last = (0..p.x_m.len()).rev().find(inside)?;
    Some([result.time_s[first], result.time_s[last]])
}

/// The figure `stem` of a run as file bytes.
fn figure(stem: &str, format: Format, d: &RunData) -> Result<Vec<u8>> {
    let s = &d.analysis.summary;
    let title = format!("{} at {} km/h", s.case, s.speed_kmh);
    match stem {
        "force" => plot::render(
            &ForcePlot::of_run(d.model, d.result, d.analysis).with_shares(
                d.model.catenary.sections() > 1,
                d.shares.as_deref().unwrap_or_default(),
            ),
            format,
        ),
        "uplift" => plot::render(
            &UpliftPlot::of_run(d.model, d.result, &title, s.analysis_window_m),
            format,
        ),
        _ => {
            let map = DropperMap {
                title,
                samples: d.droppers.clone().unwrap_or_default(),
                window_s: window_time(d.result, s.analysis_window_m),
            };
            plot::render(&map, format)
        }
    }
}

/// Draws the figures and stages their files in `batch` (the caller puts them in place with
/// the command's other outputs, all or none). A directory to make is made here and recorded
/// in the batch, which removes it again if the outputs fail. The stop flag is checked
/// before each figure.
pub fn stage(planned: &Planned, d: &RunData, batch: &mut output::Batch) -> Result<()> {
    let stop = || super::signals::check("drawing the figures");
    match planned {
        Planned::File(t, f) => {
            stop()?;
            batch.add(t, figure("force", *f, d));
        }
        Planned::Dir(files) => {
            let figures = FIGURES
                .iter()
                .flat_map(|s| FORMATS.iter().map(move |(_, f)| (*s, *f)));
            for ((stem, f), (t, _)) in figures.zip(files) {
                stop()?;
                batch.add(t, figure(stem, f, d));
            }
        }
        Planned::NewDir(dir) => {
            match std::fs::create_dir(&dir.path) {
                Ok(()) => batch.made_dir(&dir.path),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.path.is_dir() => {}
                Err(e) => {
                    batch.fail(Error::File {
                        path: dir.given.clone(),
                        message: format!("--plot: cannot make the directory: {e}"),
                        input: false,
                    });
                    return Ok(());
                }
            }
            for stem in FIGURES {
                for (e, f) in FORMATS {
                    stop()?;
                    let target = output::resolve("--plot", &dir.path.join(format!("{stem}.{e}")));
                    match target {
                        Ok(t) => batch.add(&t, figure(stem, f, d)),
                        Err(e) => batch.fail(e),
                    }
                }
            }
        }
    }
    Ok(())
}
