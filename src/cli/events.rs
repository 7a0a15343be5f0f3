//! `pantocat events FILE.rrd|RUN.json`: the contact losses of a saved run in one table,
//! worst first: when, where (position, span, nearest dropper), how long, how deep (the
//! largest head–wire gap) and whether in the analysis window. A recording is read through its
//! event log (the exact numbers logged with each loss), a `run --json` summary through its
//! `contact_loss_events`; both give the same rows for the same run.

use super::args::EventsArgs;
use pantocat::report::{EventSummary, Summary};
use pantocat::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// One loss with its pantograph (from 0).
type Row = (usize, EventSummary);

/// What the table's heading says of the run.
struct Run {
    case: String,
    speed_kmh: f64,
    window_m: Option<[f64; 2]>,
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::File {
        path: path.to_path_buf(),
        message: message.into(),
        input: true,
    }
}

/// A `run --json` summary's losses.
fn from_json(path: &Path) -> Result<(Run, Vec<Row>)> {
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(path, format!("cannot read it: {e}")))?;
    let s: Summary = serde_json::from_str(&text).map_err(|e| {
        bad(
            path,
            format!("neither a recording (.rrd) nor the summary `pantocat run --json` writes: {e}"),
        )
    })?;
    let rows = s
        .pantographs
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.contact_loss_events.iter().map(move |e| (i, e.clone())))
        .collect();
    Ok((
        Run {
            case: s.case,
            speed_kmh: s.speed_kmh,
            window_m: Some(s.analysis_window_m),
        },
        rows,
    ))
}

/// A recording's losses (feature `record`).
#[cfg(feature = "record")]
fn from_rrd(path: &Path) -> Result<(Run, Vec<Row>)> {
    let file = pantocat::record::RrdFile::load(path, "")?;
    let info = file.info()?;
    let rows = file.contact_losses()?;
    Ok((
        Run {
            case: info
                .as_ref()
                .map_or_else(|| "recording".into(), |i| i.case.clone()),
            speed_kmh: info.as_ref().map_or(f64::NAN, |i| i.speed_kmh),
            window_m: info.map(|i| i.window_m),
        },
        rows,
    ))
}

#[cfg(not(feature = "record"))]
fn from_rrd(path: &Path) -> Result<(Run, Vec<Row>)> {
    Err(bad(
        path,
        "a recording: this build has no Rerun (rebuild with the default feature `record`), or give the run's --json summary",
    ))
}

/// Sorts worst first: by duration or depth (the largest first), or by time (the first
/// first); ties by time.
pub(crate) fn sort_rows(rows: &mut [Row], by: &str) {
    let time = |a: &Row, b: &Row| a.1.start_s.total_cmp(&b.1.start_s).then(a.0.cmp(&b.0));
    match by {
        "time" => rows.sort_by(time),
        "depth" => rows.sort_by(|a, b| b.1.max_gap_mm.total_cmp(&a.1.max_gap_mm).then(time(a, b))),
        _ => rows.sort_by(|a, b| b.1.duration_s.total_cmp(&a.1.duration_s).then(time(a, b))),
    }
}

/// The table (see the module documentation).
fn table(
    run: &Run,
    rows: &[Row],
    (total, inside): (usize, usize),
    by: &str,
    in_window: bool,
) -> String {
    let mut o = String::new();
    let window = run
        .window_m
        .map(|[a, b]| format!(" (analysis window {a:.0}–{b:.0} m)"))
        .unwrap_or_default();
    let speed = if run.speed_kmh.is_finite() {
        format!(" at {} km/h", run.speed_kmh)
    } else {
        String::new()
    };
    let _ = writeln!(
        o,
        "{}{speed}: {total} contact losses, {inside} in the window{window}{}",
        run.case,
        if in_window {
            "; those in the window:"
        } else {
            ""
        }
    );
    if rows.is_empty() {
        let _ = writeln!(
            o,
            "no contact loss{}",
            if in_window { " in the window" } else { "" }
        );
        return o;
    }
    let order = match by {
        "time" => "in time order",
        "depth" => "deepest first (largest head–wire gap)",
        _ => "longest first",
    };
    let _ = writeln!(o, "{order}");
    let _ = writeln!(
        o,
        "rank  pantograph  start s  position m  span  nearest dropper  duration ms  gap mm  in window"
    );
    for (k, (i, e)) in rows.iter().enumerate() {
        let span = if e.span > 0 {
            e.span.to_string()
        } else {
            "-".into()
        };
        let dropper = if e.dropper > 0 {
            format!("D{} {:+.2} m", e.dropper, e.dropper_offset_m)
        } else {
            "-".into()
        };
        let _ = writeln!(
            o,
            "{:>4}  {:>10}  {:>7.4}  {:>10.2}  {:>4}  {:>15}  {:>11.1}  {:>6.2}  {}",
            k + 1,
            format!("P{}", i + 1),
            e.start_s,
            e.start_m,
            span,
            dropper,
            e.duration_s * 1e3,
            e.max_gap_mm,
            match (e.in_window, e.overlap) {
                (w, Some(k)) => format!("{}, in overlap {k}", if w { "yes" } else { "no" }),
                (true, None) => "yes".into(),
                (false, None) => "no".into(),
            }
        );
    }
    o
}

pub fn events(args: EventsArgs) -> Result<()> {
    let path = args.file.as_path();
    let head = {
        use std::io::Read as _;
        let mut b = [0u8; 4];
        std::fs::File::open(path)
            .and_then(|mut f| f.read(&mut b).map(|n| b[..n].to_vec()))
            .map_err(|e| bad(path, format!("cannot read it: {e}")))?
    };
    let (run, mut rows) = if head.as_slice() == b"RRF2" {
        from_rrd(path)?
    } else {
        from_json(path)?
    };
    let counts = (rows.len(), rows.iter().filter(|r| r.1.in_window).count());
    if args.in_window {
        rows.retain(|r| r.1.in_window);
    }
    sort_rows(&mut rows, &args.sort);
    print!("{}", table(&run, &rows, counts, &args.sort, args.in_window));
    Ok(())
}
