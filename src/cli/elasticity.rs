//! `pantocat elasticity`: the contact wire's static uplift per newton of upward force along a
//! span or a stretch (`catenary::elasticity`), as a table, JSON, CSV and a figure.

use super::args::ElasticityArgs;
use super::case_args::{input_file, load};
use super::output;
use pantocat::catenary::Catenary;
use pantocat::catenary::elasticity::{self, Point, Profile, Stretch};
use pantocat::plot::{self, elasticity::ElasticityPlot};
use pantocat::{Error, Result};
use std::fmt::Write as _;

/// What a point of the table is (`support`, `mid-span, dropper`).
fn kind_of(x: f64, p: &Profile) -> String {
    let near = |pts: &[Point]| pts.iter().any(|q| (q.x_m - x).abs() < 1e-9);
    [
        (&p.summary.at_supports, "support"),
        (&p.summary.at_mid_spans, "mid-span"),
        (&p.at_droppers, "dropper"),
    ]
    .iter()
    .filter(|(pts, _)| near(pts))
    .map(|(_, k)| *k)
    .collect::<Vec<_>>()
    .join(", ")
}

/// The report: the summary, then the value at every support, dropper and mid-span.
fn text(case: &str, p: &Profile) -> String {
    let s = &p.summary;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "elasticity of {case}: static uplift of the contact wire per newton of upward force at x (every dropper taut)"
    );
    let _ = writeln!(
        o,
        "{}, {} points every {} m",
        s.stretch.describe(),
        p.points.len(),
        s.step_m
    );
    let _ = writeln!(
        o,
        "  e_max       {:>8.4} mm/N at {} m",
        s.max_mm_per_n, s.max_at_m
    );
    let _ = writeln!(
        o,
        "  e_min       {:>8.4} mm/N at {} m",
        s.min_mm_per_n, s.min_at_m
    );
    let _ = writeln!(o, "  mean        {:>8.4} mm/N", s.mean_mm_per_n);
    let _ = writeln!(
        o,
        "  uniformity u = (e_max − e_min)/(e_max + e_min) = {:.4} ({:.1} %)",
        s.uniformity,
        100.0 * s.uniformity
    );
    let mut marks: Vec<Point> = s
        .at_supports
        .iter()
        .chain(&s.at_mid_spans)
        .chain(&p.at_droppers)
        .copied()
        .collect();
    marks.sort_by(|a, b| a.x_m.total_cmp(&b.x_m));
    marks.dedup_by(|a, b| (a.x_m - b.x_m).abs() < 1e-9);
    let _ = writeln!(o, "  {:>9}  {:>9}  where", "x m", "e mm/N");
    for m in marks {
        let _ = writeln!(
            o,
            "  {:>9.2}  {:>9.4}  {}",
            m.x_m,
            m.elasticity_mm_per_n,
            kind_of(m.x_m, p)
        );
    }
    o
}

pub fn elasticity(args: ElasticityArgs) -> Result<()> {
    let (case, _) = load(&args.case.case, None, &args.case.set)?;
    let head_force_n = match args.force {
        Some(f) => f,
        None => case.pantographs.first().map_or(1.0, |p| p.static_force_n),
    };
    if !(head_force_n.is_finite() && head_force_n > 0.0) {
        return Err(Error::input(
            "--force",
            format!("{head_force_n} N is not allowed: the head's force must be > 0"),
        ));
    }
    let format = args
        .plot
        .as_deref()
        .map(|p| plot::Format::of_path("--plot", p))
        .transpose()?;
    let input = input_file(&args.case.case);
    let mut planned = output::plan_given(
        &[input.as_deref()],
        &[
            ("--json", args.json.as_deref()),
            ("--csv", args.csv.as_deref()),
            ("--plot", args.plot.as_deref()),
        ],
        |_| Vec::new(),
    )?;
    let cat = Catenary::build(&case)?;
    let stretch = match (args.from, args.to, args.span) {
        (Some(a), Some(b), None) => Stretch::between(&cat, a, b)?,
        (None, None, Some(k)) => Stretch::span(&cat, k, "--span")?,
        (None, None, None) => Stretch::central(&cat),
        // clap makes --from and --to require each other and conflict with --span
        _ => {
            return Err(Error::input(
                "--from/--to/--span",
                "give --from and --to, or --span, or neither (the central span)",
            ));
        }
    };
    let profile = elasticity::profile(&cat, stretch, args.step, "--step", head_force_n)?;
    print!("{}", text(&case.name, &profile));
    if cat.sections() > 1 {
        println!(
            "  where two contact wires run (an overlap): the head's rise per newton under {head_force_n} N, each wire touched or not (--force)"
        );
    }
    // every output is attempted even if one fails; the first failure is reported
    let mut written: Result<()> = Ok(());
    if let Some(t) = planned.take("--json") {
        let doc = serde_json::json!({
            "case": case.name,
            "force_n": 1.0,
            "head_force_n": head_force_n,
            "summary": profile.summary,
            "at_droppers": profile.at_droppers,
            "points": profile.points,
        });
        let json = serde_json::to_string_pretty(&doc)
            .map_err(|e| Error::Run(format!("the profile cannot be written as JSON: {e}")));
        written = written.and(json.and_then(|j| output::write(&t, &j)));
    }
    if let Some(t) = planned.take("--csv") {
        let mut csv = String::from("x_m,elasticity_mm_per_n\n");
        for p in &profile.points {
            let _ = writeln!(csv, "{},{}", p.x_m, p.elasticity_mm_per_n);
        }
        written = written.and(output::write(&t, &csv));
    }
    if let (Some(t), Some(format)) = (planned.take("--plot"), format) {
        let s = &profile.summary;
        let figure = ElasticityPlot {
            title: format!(
                "{}: contact-wire elasticity over {}",
                case.name,
                s.stretch.describe()
            ),
            points: profile
                .points
                .iter()
                .map(|p| (p.x_m, p.elasticity_mm_per_n))
                .collect(),
            supports_m: cat.supports.iter().map(|s| s.x_m).collect(),
            droppers_m: cat.droppers.iter().map(|d| d.x_m).collect(),
            mean_mm_per_n: s.mean_mm_per_n,
            max: (s.max_at_m, s.max_mm_per_n),
            min: (s.min_at_m, s.min_mm_per_n),
            uniformity: s.uniformity,
        };
        written =
            written.and(plot::render(&figure, format).and_then(|b| output::write_bytes(&t, &b)));
    }
    written
}
