//! From a run's time series to the results an engineer reads: EN 50317/50318 contact-force
//! statistics over the analysis window, contact-loss events, uplift at the supports, dropper
//! forces and wire stresses; as a text table, JSON and CSV.

use crate::catenary::waves::LineFigures;
use crate::catenary::{Catenary, WireRole};
use crate::dynamics::output::LinePlace;
use crate::dynamics::simulation::{Extremes, Model, RunResult};
use crate::metrics::{self, ForceStatistics};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

mod simulate;
mod statistic;
pub use simulate::{Simulated, simulate};
pub use statistic::{STATISTICS, Statistic, StatisticInfo};

pub use crate::metrics::FILTER_ORDER;

/// One contact loss: when and where (the position of its pantograph's contact point), how
/// long, how deep, and where on the line it started.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventSummary {
    pub start_s: f64,
    pub end_s: f64,
    pub start_m: f64,
    pub end_m: f64,
    pub duration_s: f64,
    /// Whether the event starts inside the analysis window.
    pub in_window: bool,
    /// Span where it starts (from 1: span j between supports Mj and Mj+1; 0 outside).
    #[serde(default)]
    pub span: usize,
    /// Nearest dropper to its start (D1 first along the line; 0: the line has none) and the
    /// signed distance from it (m).
    #[serde(default)]
    pub dropper: usize,
    #[serde(default)]
    pub dropper_offset_m: f64,
    /// Largest separation between the head and the wire during the loss (mm): the wire's
    /// elevation minus the head's, both from the contact wire's height at the supports.
    #[serde(default)]
    pub max_gap_mm: f64,
    /// The overlap it starts in, numbered from 1 along the line (none on a line of one
    /// tension section, or outside the overlaps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overlap: Option<usize>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PantographSummary {
    pub name: String,
    /// Statistics of the filtered force (0 to `filter_cutoff_hz`) over the window; loss from
    /// the raw force.
    pub contact_force: ForceStatistics,
    /// Statistics of the raw (unfiltered) force over the window.
    pub contact_force_raw: ForceStatistics,
    /// Largest contact-wire uplift at a support inside the window (mm), whichever pantograph
    /// caused it: the line's value (`catenary.uplift_max_mm`), the same for every pantograph
    /// of a run; the EN 50318 figure of a one-pantograph run. This pantograph's own is
    /// `passing_uplift_max_mm`.
    pub uplift_max_mm: f64,
    /// Largest contact-wire uplift at a support inside the window while this pantograph
    /// passes it (the support is the one nearest to its contact point) (mm).
    pub passing_uplift_max_mm: f64,
    /// That uplift at every support inside the window (mm).
    pub passing_uplift_at_supports: Vec<SupportUplift>,
    /// Largest head displacement above its static position inside the window (mm).
    pub head_uplift_max_mm: f64,
    /// Static contact force P₀ = F₀ + F_aero (N).
    pub static_contact_force_n: f64,
    /// Every contact-loss interval of the run (raw force ≤ 0).
    pub contact_loss_events: Vec<EventSummary>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SupportUplift {
    pub x_m: f64,
    /// Largest contact-wire uplift at the support over the run (mm).
    pub uplift_mm: f64,
}

/// One value per span (span 1 first) for each wire. On a line of several tension sections a
/// span's value is the worst of its wires of that kind (an overlap's two contact wires, two
/// messengers).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PerWire {
    pub contact_wire: Vec<f64>,
    pub messenger: Vec<f64>,
    /// The stitch wires (absent on a line without them; null in a span none reaches).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stitch_wire: Vec<Option<f64>>,
}

/// One value per span (span 1 first) for the droppers of each kind, by the wire they hang
/// from (None: the span has none of that kind).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PerHanger {
    pub messenger: Vec<Option<f64>>,
    /// The droppers hung from stitch wires (absent on a line without them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stitch_wire: Vec<Option<f64>>,
}

/// What the report says about the catenary (also the `catenary` object of `--json`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CatenarySummary {
    /// Every support inside the analysis window: its largest contact-wire uplift over the run.
    pub uplift_at_supports: Vec<SupportUplift>,
    /// The largest of them (mm).
    pub uplift_max_mm: f64,
    /// Smallest and largest force in any dropper over the run (N; 0 = slack, never < 0).
    pub dropper_force_min_n: f64,
    pub dropper_force_max_n: f64,
    pub dropper_static_force_min_n: f64,
    pub dropper_static_force_max_n: f64,
    /// Per span, the largest and smallest force over the run of its droppers (N; a dropper
    /// at a support counts in both spans), by the wire they hang from (absent in results
    /// written before they existed).
    #[serde(default)]
    pub dropper_force_max_per_span_n: PerHanger,
    #[serde(default)]
    pub dropper_force_min_per_span_n: PerHanger,
    /// How many droppers went slack at least once.
    pub droppers_slack: usize,
    /// Where they are (m).
    pub slack_droppers_m: Vec<f64>,
    /// Largest stress per span over the run, axial + bending at the extreme fibre, at any
    /// section tracked (docs/stresses.md) (MPa), and where it was (m).
    pub stress_max_mpa: PerWire,
    pub stress_max_at_m: PerWire,
    /// Smallest stress per span over the run (MPa): the other fibre of the same section.
    pub stress_min_mpa: PerWire,
    /// Largest stress range per span (MPa): max − min over the run of the stress of one fibre
    /// at one section, the fatigue quantity; and where it was (m).
    pub stress_range_mpa: PerWire,
    pub stress_range_at_m: PerWire,
    /// Largest stress per span in the static state (MPa).
    pub stress_static_mpa: PerWire,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub case: String,
    pub speed_kmh: f64,
    pub dofs: usize,
    pub elements: usize,
    pub steps: u64,
    pub dt_s: f64,
    pub scheme: String,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    pub analysis_window_m: [f64; 2],
    /// Cut-off of the low-pass filter applied to the contact force (Hz).
    pub filter_cutoff_hz: f64,
    pub stopped_early: Option<String>,
    pub pantographs: Vec<PantographSummary>,
    pub catenary: CatenarySummary,
    /// The line-design figures at the run's speed: wave speed, v/c, Doppler, reflection and
    /// amplification factors, the central span's elasticity (absent in results written before
    /// they existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_figures: Option<LineFigures>,
}

/// Everything computed after a run.
pub struct Analysis {
    pub summary: Summary,
    /// Filtered force per pantograph, one sample per step.
    pub filtered_force_n: Vec<Vec<f64>>,
}

/// Computes the statistics of a run.
pub fn analyse(model: &Model, result: &RunResult) -> Analysis {
    let case = &model.case;
    let dt = case.integration.dt_s;
    let [a, b] = case.analysis_window_m();
    let cat = &model.catenary;
    let support_uplift = window_supports(cat, &result.extremes.support_uplift_max_m, [a, b]);
    let uplift_max_mm = support_uplift
        .iter()
        .map(|s| s.uplift_mm)
        .fold(0.0, f64::max);
    let (pans, filtered_all): (Vec<_>, Vec<_>) = (0..result.pantographs.len())
        .map(|i| pantograph_summary(model, result, i, uplift_max_mm))
        .unzip();
    let catenary = catenary_summary(cat, &result.extremes, support_uplift, uplift_max_mm);
    let scheme = match case.integration.scheme {
        crate::case::Scheme::Newmark => format!(
            "Newmark (beta {}, gamma {})",
            case.integration.newmark_beta, case.integration.newmark_gamma
        ),
        crate::case::Scheme::Hht => format!("HHT (alpha {})", case.integration.hht_alpha),
    };
    Analysis {
        summary: Summary {
            case: case.name.clone(),
            speed_kmh: case.run.speed_kmh,
            dofs: model.dofs(),
            elements: model.element_count(),
            steps: result.steps_done,
            dt_s: dt,
            scheme,
            simulated_time_s: result.simulated_time_s(),
            wall_time_s: result.wall_time_s,
            analysis_window_m: [a, b],
            filter_cutoff_hz: case.run.filter_cutoff_hz,
            stopped_early: result.end.reason().map(str::to_string),
            pantographs: pans,
            catenary,
            line_figures: Some(LineFigures::of(case, Some(cat))),
        },
        filtered_force_n: filtered_all,
    }
}

/// The supports inside the window `[a, b]` with their uplift (`uplift_m`: one per support).
fn window_supports(cat: &Catenary, uplift_m: &[f64], [a, b]: [f64; 2]) -> Vec<SupportUplift> {
    cat.supports
        .iter()
        .zip(uplift_m)
        .filter(|(s, _)| s.x_m >= a - 1e-9 && s.x_m <= b + 1e-9)
        .map(|(s, &u)| SupportUplift {
            x_m: s.x_m,
            uplift_mm: u * 1e3,
        })
        .collect()
}

/// Pantograph `i`'s summary (statistics over the analysis window, losses) and its filtered
/// contact force over the whole run.
fn pantograph_summary(
    model: &Model,
    result: &RunResult,
    i: usize,
    uplift_max_mm: f64,
) -> (PantographSummary, Vec<f64>) {
    let case = &model.case;
    let dt = case.integration.dt_s;
    let [a, b] = case.analysis_window_m();
    let cat = &model.catenary;
    let h = &result.pantographs[i];
    let pan = &model.pantographs[i];
    let filtered = if h.contact_force_n.len() > 3 * 2 * FILTER_ORDER {
        metrics::lowpass_zero_phase(
            &h.contact_force_n,
            1.0 / dt,
            case.run.filter_cutoff_hz,
            FILTER_ORDER,
        )
    } else {
        h.contact_force_n.clone()
    };
    let w = metrics::window_indices(&h.x_m, a, b);
    let stats = metrics::force_statistics(&h.contact_force_n, &filtered, w.clone());
    let raw_stats = metrics::force_statistics(&h.contact_force_n, &h.contact_force_n, w.clone());
    let head_uplift_max_mm = h.head_m[w.clone()]
        .iter()
        .zip(&h.x_m[w.clone()])
        .map(|(y, &x)| y - cat.static_contact_wire_at(x))
        .fold(f64::NEG_INFINITY, f64::max)
        * 1e3;
    let supports: Vec<f64> = cat.supports.iter().map(|s| s.x_m).collect();
    let events = result
        .events
        .iter()
        .filter(|e| e.pantograph == i)
        .map(|e| {
            let place = LinePlace::of(&supports, cat.droppers.iter().map(|d| d.x_m), e.start_m);
            // the steps of the loss: from its first sample with F <= 0 to the one that ends it
            let t = &result.time_s;
            let steps = t.partition_point(|&v| v < e.start_s)..t.partition_point(|&v| v <= e.end_s);
            let max_gap_m = steps
                .filter_map(|k| Some(h.wire_m.get(k)? - h.head_m.get(k)?))
                .fold(0.0, f64::max);
            EventSummary {
                start_s: e.start_s,
                end_s: e.end_s,
                start_m: e.start_m,
                end_m: e.end_m,
                duration_s: e.duration_s(),
                in_window: e.start_m >= a && e.start_m <= b,
                span: place.span,
                dropper: place.dropper,
                dropper_offset_m: place.dropper_offset_m,
                max_gap_mm: max_gap_m * 1e3,
                overlap: e.overlap.map(|k| k + 1),
            }
        })
        .collect();
    let passing_uplift_at_supports: Vec<SupportUplift> = result
        .extremes
        .passing_uplift_max_m
        .get(i)
        .map(|v| window_supports(cat, v, [a, b]))
        .unwrap_or_default();
    let passing_uplift_max_mm = passing_uplift_at_supports
        .iter()
        .map(|s| s.uplift_mm)
        .fold(0.0, f64::max);
    let summary = PantographSummary {
        name: pan.name.clone(),
        contact_force: stats,
        contact_force_raw: raw_stats,
        uplift_max_mm,
        passing_uplift_max_mm,
        passing_uplift_at_supports,
        head_uplift_max_mm: if head_uplift_max_mm.is_finite() {
            head_uplift_max_mm
        } else {
            0.0
        },
        static_contact_force_n: pan.static_contact_force_n,
        contact_loss_events: events,
    };
    (summary, filtered)
}

/// The catenary's part of the summary: support uplift in the window, dropper forces and
/// slack droppers, stresses per span (MPa).
fn catenary_summary(
    cat: &Catenary,
    ex: &Extremes,
    support_uplift: Vec<SupportUplift>,
    uplift_max_mm: f64,
) -> CatenarySummary {
    // a stitch wire's value in a span, if one reaches it (its maximum is finite there)
    let reached = |v: &[f64], scale: f64| -> Vec<Option<f64>> {
        v.iter()
            .zip(&ex.stitch_wire_stress_max_pa)
            .map(|(x, m)| m.is_finite().then_some(x * scale))
            .collect()
    };
    let mpa = |cw: &[f64], mw: &[f64], st: &[f64]| PerWire {
        contact_wire: cw.iter().map(|v| v * 1e-6).collect(),
        messenger: mw.iter().map(|v| v * 1e-6).collect(),
        stitch_wire: reached(st, 1e-6),
    };
    let at = |cw: &[f64], mw: &[f64], st: &[f64]| PerWire {
        contact_wire: cw.to_vec(),
        messenger: mw.to_vec(),
        stitch_wire: reached(st, 1.0),
    };
    let fold_max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let fold_min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let statics: Vec<f64> = cat.droppers.iter().map(|d| d.static_force_n).collect();
    let slack_droppers_m: Vec<f64> = cat
        .droppers
        .iter()
        .zip(&ex.dropper_slack_steps)
        .filter(|(_, s)| **s > 0)
        .map(|(d, _)| d.x_m)
        .collect();
    let (dropper_force_max_per_span_n, dropper_force_min_per_span_n) = droppers_per_span(cat, ex);
    CatenarySummary {
        dropper_force_max_per_span_n,
        dropper_force_min_per_span_n,
        uplift_at_supports: support_uplift,
        uplift_max_mm,
        dropper_force_min_n: fold_min(&ex.dropper_force_min_n),
        dropper_force_max_n: fold_max(&ex.dropper_force_max_n),
        dropper_static_force_min_n: fold_min(&statics),
        dropper_static_force_max_n: fold_max(&statics),
        droppers_slack: slack_droppers_m.len(),
        slack_droppers_m,
        stress_max_mpa: mpa(
            &ex.contact_wire_stress_max_pa,
            &ex.messenger_stress_max_pa,
            &ex.stitch_wire_stress_max_pa,
        ),
        stress_max_at_m: at(
            &ex.contact_wire_stress_max_at_m,
            &ex.messenger_stress_max_at_m,
            &ex.stitch_wire_stress_max_at_m,
        ),
        stress_min_mpa: mpa(
            &ex.contact_wire_stress_min_pa,
            &ex.messenger_stress_min_pa,
            &ex.stitch_wire_stress_min_pa,
        ),
        stress_range_mpa: mpa(
            &ex.contact_wire_stress_range_pa,
            &ex.messenger_stress_range_pa,
            &ex.stitch_wire_stress_range_pa,
        ),
        stress_range_at_m: at(
            &ex.contact_wire_stress_range_at_m,
            &ex.messenger_stress_range_at_m,
            &ex.stitch_wire_stress_range_at_m,
        ),
        stress_static_mpa: mpa(
            &ex.contact_wire_stress_static_pa,
            &ex.messenger_stress_static_pa,
            &ex.stitch_wire_stress_static_pa,
        ),
    }
}

/// Per span, the largest and the smallest dropper force over the run, by the wire the
/// droppers hang from (messenger, stitch wire); a dropper at a support counts in both spans.
fn droppers_per_span(cat: &Catenary, ex: &Extremes) -> (PerHanger, PerHanger) {
    let spans = cat.supports.len().saturating_sub(1).max(1);
    let stitched = cat
        .wires
        .iter()
        .any(|w| matches!(w.role, WireRole::Stitch { .. }));
    let mut max = [vec![None; spans], vec![None; spans]];
    let mut min = max.clone();
    for (j, d) in cat.droppers.iter().enumerate() {
        let (Some(&hi), Some(&lo)) = (ex.dropper_force_max_n.get(j), ex.dropper_force_min_n.get(j))
        else {
            continue;
        };
        let kind = usize::from(matches!(
            cat.wires.get(d.hangs_from).map(|w| w.role),
            Some(WireRole::Stitch { .. })
        ));
        let after = cat.span_of_element(d.node.min(cat.n_nodes().saturating_sub(2)));
        let before = cat.span_of_element(d.node.saturating_sub(1));
        for s in [before, after] {
            let m: &mut Option<f64> = &mut max[kind][s];
            *m = Some(m.map_or(hi, |v: f64| v.max(hi)));
            let n: &mut Option<f64> = &mut min[kind][s];
            *n = Some(n.map_or(lo, |v: f64| v.min(lo)));
        }
    }
    let per = |[messenger, stitch]: [Vec<Option<f64>>; 2]| PerHanger {
        messenger,
        stitch_wire: if stitched { stitch } else { Vec::new() },
    };
    (per(max), per(min))
}

/// The report table printed by `pantocat run`.
pub fn table(s: &Summary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "pantocat: {} at {} km/h  ({} DOFs, {} elements, {} steps of {} ms, {})",
        s.case,
        s.speed_kmh,
        s.dofs,
        s.elements,
        s.steps,
        s.dt_s * 1e3,
        s.scheme
    );
    let _ = writeln!(
        o,
        "simulated {:.3} s in {:.3} s wall ({:.1}x real time); statistics over {} m to {} m",
        s.simulated_time_s,
        s.wall_time_s,
        s.simulated_time_s / s.wall_time_s.max(1e-12),
        s.analysis_window_m[0],
        s.analysis_window_m[1]
    );
    if let Some(r) = &s.stopped_early {
        let _ = writeln!(o, "STOPPED EARLY: {r}");
    }
    for (i, p) in s.pantographs.iter().enumerate() {
        pantograph_rows(&mut o, i, p, s.filter_cutoff_hz);
    }
    catenary_rows(&mut o, &s.catenary);
    if let Some(l) = &s.line_figures {
        let _ = write!(o, "\nline design figures\n{}", l.text());
    }
    o
}

/// A pantograph's part of [`table`]: the force statistics (the rows of [`STATISTICS`] with a
/// report label, then its own uplift and raw-force figures) and its contact-loss events.
fn pantograph_rows(o: &mut String, i: usize, p: &PantographSummary, cutoff_hz: f64) {
    let f = &p.contact_force;
    let _ = writeln!(
        o,
        "\npantograph {}: {} (static force {:.1} N)",
        i + 1,
        p.name,
        p.static_contact_force_n
    );
    let _ = writeln!(
        o,
        "  {:<34}     value",
        format!("contact force, 0-{cutoff_hz} Hz filtered")
    );
    let statistics = STATISTICS.iter().filter_map(|st| {
        st.report_label
            .map(|l| (l, st.statistic.value(f, 0.0), st.unit))
    });
    let others = [
        (
            "max uplift at a support it passes",
            p.passing_uplift_max_mm,
            "mm",
        ),
        ("max pan-head uplift", p.head_uplift_max_mm, "mm"),
        ("raw force: std deviation", p.contact_force_raw.std_n, "N"),
        ("raw force: max", p.contact_force_raw.max_n, "N"),
    ];
    for (name, v, unit) in statistics.chain(others) {
        let _ = writeln!(o, "  {name:<34}{v:>10.2} {unit}");
    }
    let n_in = p.contact_loss_events.iter().filter(|e| e.in_window).count();
    let _ = writeln!(
        o,
        "  contact-loss events: {} in the run, {} in the window",
        p.contact_loss_events.len(),
        n_in
    );
    for e in p.contact_loss_events.iter().take(10) {
        let _ = writeln!(
            o,
            "    t {:.4}-{:.4} s  x {:.2}-{:.2} m  ({:.1} ms){}{}",
            e.start_s,
            e.end_s,
            e.start_m,
            e.end_m,
            e.duration_s * 1e3,
            e.overlap
                .map_or(String::new(), |k| format!("  in overlap {k}")),
            if e.in_window {
                ""
            } else {
                "  (outside window)"
            }
        );
    }
}

/// The catenary's part of [`table`]: uplift at the supports, dropper forces, stresses per span.
fn catenary_rows(o: &mut String, c: &CatenarySummary) {
    let _ = writeln!(o, "\ncatenary");
    for u in &c.uplift_at_supports {
        let _ = writeln!(
            o,
            "  uplift at support x = {:>7.1} m {:>10.2} mm",
            u.x_m, u.uplift_mm
        );
    }
    let _ = writeln!(
        o,
        "  {:<32}{:>10.2} mm",
        "max uplift (any pantograph)", c.uplift_max_mm
    );
    let _ = writeln!(
        o,
        "  dropper force: static {:.1}..{:.1} N, dynamic {:.1}..{:.1} N; {} droppers went slack",
        c.dropper_static_force_min_n,
        c.dropper_static_force_max_n,
        c.dropper_force_min_n,
        c.dropper_force_max_n,
        c.droppers_slack
    );
    let _ = writeln!(
        o,
        "  stress per span (MPa, axial + bending): contact wire / messenger"
    );
    let _ = writeln!(
        o,
        "    span     max (static)                 range (max - min, fatigue)"
    );
    let (mx, st, rg) = (&c.stress_max_mpa, &c.stress_static_mpa, &c.stress_range_mpa);
    for i in 0..mx.contact_wire.len() {
        let _ = writeln!(
            o,
            "    {:>3}: {:>7.2} / {:>7.2}   ({:.2} / {:.2})   {:>7.2} / {:>7.2}",
            i + 1,
            mx.contact_wire[i],
            mx.messenger[i],
            st.contact_wire[i],
            st.messenger[i],
            rg.contact_wire[i],
            rg.messenger[i]
        );
    }
    if mx.stitch_wire.is_empty() {
        return;
    }
    let _ = writeln!(
        o,
        "  stitch wire stress per span (MPa, axial + bending; spans a stitch wire reaches)"
    );
    let _ = writeln!(o, "    span     max (static)   range (max - min, fatigue)");
    for i in 0..mx.stitch_wire.len() {
        if let (Some(m), Some(s), Some(r)) =
            (mx.stitch_wire[i], st.stitch_wire[i], rg.stitch_wire[i])
        {
            let _ = writeln!(o, "    {:>3}: {m:>7.2}   ({s:.2})   {r:>7.2}", i + 1);
        }
    }
}

/// The per-step CSV: pantograph 0 in the named columns, further pantographs after them.
pub fn csv(result: &RunResult, filtered: &[Vec<f64>]) -> String {
    let mut o = String::with_capacity(result.time_s.len() * 120);
    o.push_str("step,time_s,x_m,contact_force_raw_n,contact_force_filtered_n,head_displacement_m,wire_displacement_m");
    for p in 1..result.pantographs.len() {
        let k = p + 1;
        let _ = write!(
            o,
            ",x{k}_m,contact_force{k}_raw_n,contact_force{k}_filtered_n,head{k}_displacement_m,wire{k}_displacement_m"
        );
    }
    o.push('\n');
    for (i, t) in result.time_s.iter().enumerate() {
        let _ = write!(o, "{i},{t}");
        for (p, h) in result.pantographs.iter().enumerate() {
            let _ = write!(
                o,
                ",{},{},{},{},{}",
                h.x_m[i], h.contact_force_n[i], filtered[p][i], h.head_m[i], h.wire_m[i]
            );
        }
        o.push('\n');
    }
    o
}

/// EN 50318:2002 acceptance ranges (reference notes §1), at 250 and 300 km/h.
pub struct Range {
    /// The statistic the range bounds.
    pub statistic: Statistic,
    pub name: &'static str,
    pub unit: &'static str,
    pub at_250: (f64, f64),
    pub at_300: (f64, f64),
}

pub const EN50318_RANGES: [Range; 8] = [
    Range {
        statistic: Statistic::Mean,
        name: "mean contact force Fm",
        unit: "N",
        at_250: (110.0, 120.0),
        at_300: (110.0, 120.0),
    },
    Range {
        statistic: Statistic::Std,
        name: "standard deviation σ",
        unit: "N",
        at_250: (26.0, 31.0),
        at_300: (32.0, 40.0),
    },
    Range {
        statistic: Statistic::StatMax,
        name: "statistical maximum Fm + 3σ",
        unit: "N",
        at_250: (190.0, 210.0),
        at_300: (210.0, 230.0),
    },
    Range {
        statistic: Statistic::StatMin,
        name: "statistical minimum Fm − 3σ",
        unit: "N",
        at_250: (20.0, 40.0),
        at_300: (-5.0, 20.0),
    },
    Range {
        statistic: Statistic::Max,
        name: "actual maximum",
        unit: "N",
        at_250: (175.0, 210.0),
        at_300: (190.0, 225.0),
    },
    Range {
        statistic: Statistic::Min,
        name: "actual minimum",
        unit: "N",
        at_250: (50.0, 75.0),
        at_300: (30.0, 55.0),
    },
    Range {
        statistic: Statistic::Uplift,
        name: "maximum uplift at support",
        unit: "mm",
        at_250: (48.0, 55.0),
        at_300: (55.0, 65.0),
    },
    Range {
        statistic: Statistic::Loss,
        name: "contact loss",
        unit: "%",
        at_250: (0.0, 0.0),
        at_300: (0.0, 0.0),
    },
];

/// The eight EN 50318 quantities of pantograph 0, in the order of `EN50318_RANGES`.
pub fn en50318_values(s: &Summary) -> [f64; 8] {
    let p = &s.pantographs[0];
    EN50318_RANGES
        .each_ref()
        .map(|r| r.statistic.of_pantograph(p))
}

/// One row of the EN 50318 check: (quantity, unit, value, lower limit, upper limit, inside).
pub type CheckRow = (&'static str, &'static str, f64, f64, f64, bool);

/// Checks the values against the range for a speed (250 or 300 km/h).
pub fn en50318_check(s: &Summary) -> Option<Vec<CheckRow>> {
    let at_300 = (s.speed_kmh - 300.0).abs() < 1e-9;
    let at_250 = (s.speed_kmh - 250.0).abs() < 1e-9;
    if !at_300 && !at_250 {
        return None;
    }
    let v = en50318_values(s);
    Some(
        EN50318_RANGES
            .iter()
            .zip(v)
            .map(|(r, x)| {
                let (lo, hi) = if at_300 { r.at_300 } else { r.at_250 };
                (
                    r.name,
                    r.unit,
                    x,
                    lo,
                    hi,
                    x >= lo - 1e-12 && x <= hi + 1e-12,
                )
            })
            .collect(),
    )
}
