//! `pantocat compare`: a measured contact-force record against a run of the case at the
//! measured speed (the library's `compare` module does the work). The measured file and
//! every output path are checked before the run.

use super::args::CompareArgs;
use super::case_args::{input_file, load};
use super::output::{self, Target};
use super::progress::simulate;
use super::signals;
use pantocat::case::Case;
use pantocat::compare::{self, Columns, ForceUnit, Line, Measured, ReadOptions, XUnit};
use pantocat::dynamics::simulation::Model;
use pantocat::plot;
use pantocat::{Error, Result};
use std::sync::Arc;

/// The comparison as `--json` writes it.
#[derive(serde::Serialize)]
struct Json<'a> {
    case: &'a str,
    speed_kmh: f64,
    measured: MeasuredJson<'a>,
    simulated: SimulatedJson<'a>,
    offset_m: f64,
    correlation: f64,
    rms_difference_n: f64,
    grid_step_m: f64,
    filter_cutoff_hz: f64,
    spectra: &'a compare::Spectra,
}

#[derive(serde::Serialize)]
struct MeasuredJson<'a> {
    file: String,
    samples: usize,
    columns: [&'a str; 2],
    time_based: bool,
    /// Common window in the record's own positions (m).
    window_m: [f64; 2],
    stats: &'a pantocat::metrics::ForceStatistics,
}

#[derive(serde::Serialize)]
struct SimulatedJson<'a> {
    /// Common window in simulated positions (m).
    window_m: [f64; 2],
    stats: &'a pantocat::metrics::ForceStatistics,
}

fn parse_window(s: &str) -> Result<[f64; 2]> {
    let bad = || {
        Error::input(
            "--window",
            format!(
                "`{}` is not A:B (two positions in m, A < B)",
                super::echo(s)
            ),
        )
    };
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(bad());
    }
    Ok([a, b])
}

/// Spans and droppers of the model, for the spectra and the plot.
fn line_of(model: &Model) -> Line {
    let case = &model.case;
    Line {
        supports_m: model.catenary.supports.iter().map(|s| s.x_m).collect(),
        droppers_m: model.catenary.droppers.iter().map(|d| d.x_m).collect(),
        span_length_m: case.mean_span_length_m(),
        dropper_spacing_m: case.mean_dropper_spacing_m(),
    }
}

struct Outputs {
    json: Option<Target>,
    csv: Option<Target>,
    plot: Option<Target>,
    save: Option<Target>,
}

fn plan_outputs(args: &CompareArgs) -> Result<Outputs> {
    let input = input_file(&args.case.case);
    let mut planned = output::plan_given(
        &[input.as_deref(), Some(args.measured.as_path())],
        &[
            ("--json", args.json.as_deref()),
            ("--csv", args.csv.as_deref()),
            ("--plot", args.plot.as_deref()),
            ("--save", args.save.as_deref()),
        ],
        |_| Vec::new(),
    )?;
    Ok(Outputs {
        json: planned.take("--json"),
        csv: planned.take("--csv"),
        plot: planned.take("--plot"),
        save: planned.take("--save"),
    })
}

pub fn compare(args: CompareArgs) -> Result<()> {
    #[cfg(not(feature = "record"))]
    if args.save.is_some() {
        return Err(Error::input(
            "--save",
            "this build has no recording: rebuild with the default feature `record`",
        ));
    }
    if !(args.max_shift.is_finite() && args.max_shift >= 0.0) {
        return Err(Error::input(
            "--max-shift",
            format!(
                "{} is not allowed: must be a finite distance ≥ 0 (m); offsets beyond where the records overlap are not searched, so a large value searches every overlap",
                super::num(args.max_shift)
            ),
        ));
    }
    signals::on_first_signal(
        "stopping: a comparison needs the whole run, so nothing is written (signal again to quit at once)",
    );
    let plot_format = args
        .plot
        .as_deref()
        .map(|p| plot::Format::of_path("--plot", p))
        .transpose()?;
    let (case, _) = load(&args.case.case, args.speed, &args.case.set)?;
    let (opts, window) = read_options(&args, &case)?;
    let measured = compare::measured::read_file(&args.measured, &opts)?;
    let compare_opts = compare::Options {
        speed_mps: case.speed_mps(),
        cutoff_hz: case.run.filter_cutoff_hz,
        window_m: window,
        max_shift_m: args.max_shift,
    };
    // everything that can be checked without the run, before it
    compare::check(&measured, case.mean_span_length_m(), &compare_opts)?;
    let outputs = plan_outputs(&args)?;
    signals::check("building the model")?;
    let model = Arc::new(Model::build(&case)?);
    signals::check("the first step")?;
    let label = format!("{} at {} km/h", case.name, case.run.speed_kmh);
    let result = simulate(model.clone(), None, None, args.quiet, &label)?;
    if let Some(msg) = result.end.reason() {
        return Err(if result.end.is_diverged() {
            Error::Run(format!("{msg}: nothing to compare"))
        } else {
            Error::Interrupted(format!("{msg}: nothing to compare, nothing is written"))
        });
    }
    let line = line_of(&model);
    let pan = &result.pantographs[0];
    signals::announce("aligning");
    let c = compare::compare(
        compare::Simulated {
            x_m: &pan.x_m,
            force_n: &pan.contact_force_n,
        },
        &measured,
        &line,
        &compare_opts,
        &signals::stop_flag(),
    )?;
    println!(
        "{} at {} km/h against {} ({} samples, {})",
        case.name,
        case.run.speed_kmh,
        args.measured.display(),
        measured.x_m.len(),
        if measured.time_based {
            "time-based"
        } else {
            "position-based"
        }
    );
    print!("{}", compare::table(&c));

    signals::announce("writing the outputs");
    write_outputs(&outputs, &args, &case, &measured, &c, &line, plot_format)?;
    // a signal while the outputs were written: they are complete, but the user asked to stop
    signals::check("the end (the outputs are complete)")
}

/// How to read the measured file, and the window compared (`--window`, or the case's
/// analysis window), checked against the run.
fn read_options(args: &CompareArgs, case: &Case) -> Result<(ReadOptions, [f64; 2])> {
    let columns = match &args.columns {
        Some(c) => Columns::parse(c)?,
        None => Columns::default(),
    };
    let window = args.window.as_deref().map(parse_window).transpose()?;
    let window = window.unwrap_or_else(|| case.analysis_window_m());
    let [start, end] = case.run_range_m();
    if window[0] < start || window[1] > end {
        return Err(Error::input(
            "--window",
            format!(
                "[{}, {}] m is not inside the run ({} to {} m)",
                super::num(window[0]),
                super::num(window[1]),
                super::num(start),
                super::num(end)
            ),
        ));
    }
    let opts = ReadOptions {
        columns,
        x_unit: args.x_unit.as_deref().map(|u| match u {
            "km" => XUnit::Km,
            _ => XUnit::M,
        }),
        force_unit: if args.force_unit == "kN" {
            ForceUnit::KN
        } else {
            ForceUnit::N
        },
        speed_mps: case.speed_mps(),
        x0_m: start + case.max_offset_m() - case.pantographs[0].offset_m,
        min_length_m: case.mean_span_length_m(),
    };
    Ok((opts, window))
}

/// Writes the outputs asked for (`--json`, `--csv`, `--plot`, `--save`) together: each is
/// made and staged, then all are put in place, or none if one failed (each failure is
/// reported). The stop flag is checked between them.
fn write_outputs(
    outputs: &Outputs,
    args: &CompareArgs,
    case: &Case,
    measured: &Measured,
    c: &compare::Comparison,
    line: &Line,
    plot_format: Option<plot::Format>,
) -> Result<()> {
    let mut batch = output::Batch::default();
    if let Some(t) = &outputs.json {
        let j = Json {
            case: &case.name,
            speed_kmh: case.run.speed_kmh,
            measured: MeasuredJson {
                file: args.measured.display().to_string(),
                samples: measured.x_m.len(),
                columns: [&measured.columns.0, &measured.columns.1],
                time_based: measured.time_based,
                window_m: [c.window_m[0] + c.offset_m, c.window_m[1] + c.offset_m],
                stats: &c.measured,
            },
            simulated: SimulatedJson {
                window_m: c.window_m,
                stats: &c.simulated,
            },
            offset_m: c.offset_m,
            correlation: c.correlation,
            rms_difference_n: c.rms_difference_n,
            grid_step_m: c.dx_m,
            filter_cutoff_hz: case.run.filter_cutoff_hz,
            spectra: &c.spectra,
        };
        let text = serde_json::to_string_pretty(&j)
            .map_err(|e| Error::Run(format!("the comparison cannot be written as JSON: {e}")));
        batch.add_text(t, text);
    }
    if let Some(t) = &outputs.csv {
        batch.add_text(t, Ok(compare::csv(c)));
    }
    if let (Some(t), Some(format)) = (&outputs.plot, plot_format) {
        signals::check("drawing the figure")?;
        let title = format!(
            "{} at {} km/h vs {}",
            case.name,
            case.run.speed_kmh,
            super::echo(&args.measured.display().to_string())
        );
        batch.add(t, compare::plot::render(c, line, &title, format));
    }
    #[cfg(feature = "record")]
    if let Some(t) = &outputs.save {
        signals::check("making the recording")?;
        batch.add(t, record(c));
    }
    #[cfg(not(feature = "record"))]
    let _ = &outputs.save;
    signals::check("writing the outputs")?;
    batch.commit()
}

/// The comparison as a Rerun recording (both forces, spectra, numbers, its layout).
#[cfg(feature = "record")]
fn record(c: &compare::Comparison) -> Result<Vec<u8>> {
    pantocat::record::compare_recording(c)
}
