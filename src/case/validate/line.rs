//! The `[line]` section: the spans in either form (regular, or listed as `[[line.span]]`),
//! each span a whole number of elements, every dropper on an interior node of its span at
//! least one element from both supports, positions increasing, one presag per dropper.
//!
//! The regular form's messages name its own fields (`line.span_length_m`,
//! `line.dropper_positions_m[i]`); the listed form's name the span (`line.span[3].length_m`,
//! `line.span[3].dropper_positions_m[i]`).

use super::super::{Case, Span};
use super::{err, fmt_num, range};
use crate::Result;

/// Most spans of a line: a tensioned section has at most about 30; 200 bounds the model.
const MAX_SPANS: usize = 200;
/// Most elements per wire.
const MAX_ELEMENTS: usize = 200_000;

/// Field names of one span: its length, droppers and presag.
struct Fields {
    length: String,
    droppers: String,
    presag: String,
}

/// The spans to check and their field names: each listed span, or the regular span once
/// (every span is the same).
fn spans_and_fields(c: &Case) -> Result<(Vec<Span>, Vec<Fields>)> {
    let l = &c.line;
    Ok(if c.spans_listed() {
        listed_only(c)?;
        if l.span_list.len() > MAX_SPANS {
            return Err(err(
                "line.span",
                format!(
                    "{} spans are listed: at most {MAX_SPANS} (a tensioned section has at most about 30 spans; {MAX_SPANS} bounds the model's size)",
                    l.span_list.len()
                ),
            ));
        }
        let names: Vec<Fields> = (0..l.span_list.len())
            .map(|i| Fields {
                length: format!("line.span[{i}].length_m"),
                droppers: format!("line.span[{i}].dropper_positions_m"),
                presag: format!("line.span[{i}].presag_m"),
            })
            .collect();
        (l.span_list.clone(), names)
    } else {
        if l.spans < 1 || l.spans > MAX_SPANS {
            return Err(err(
                "line.spans",
                format!(
                    "{} is not allowed: must be in 1..={MAX_SPANS} (a tensioned section has at most about 30 spans; {MAX_SPANS} bounds the model's size), or list the spans as [[line.span]]",
                    l.spans
                ),
            ));
        }
        let one = Fields {
            length: "line.span_length_m".into(),
            droppers: "line.dropper_positions_m".into(),
            presag: "line.presag_m".into(),
        };
        // the regular span is checked once: every span is the same
        (c.span_layout()[..1].to_vec(), vec![one])
    })
}

pub(super) fn line(c: &Case) -> Result<()> {
    let l = &c.line;
    let (spans, names) = spans_and_fields(c)?;
    for (s, f) in spans.iter().zip(&names) {
        range(
            &f.length,
            s.length_m,
            5.0,
            150.0,
            "m",
            "overhead-line spans are 20–80 m",
        )?;
    }
    range(
        "line.encumbrance_m",
        l.encumbrance_m,
        0.2,
        5.0,
        "m",
        "the system height of a catenary is 0.3–2 m",
    )?;
    range(
        "line.contact_wire_height_m",
        l.contact_wire_height_m,
        2.0,
        10.0,
        "m",
        "contact wires hang 4–6.5 m above the rail; the value only places the drawing",
    )?;
    let shortest = spans
        .iter()
        .map(|s| s.length_m)
        .fold(f64::INFINITY, f64::min);
    range(
        "line.element_length_m",
        l.element_length_m,
        0.01,
        0.5 * shortest,
        "m",
        "at least 2 elements per span; below 1 cm the mesh resolves nothing the pantograph feels",
    )?;
    let mut total_elements = 0usize;
    for (i, (s, f)) in spans.iter().zip(&names).enumerate() {
        let ratio = s.length_m / l.element_length_m;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) {
            let which = if c.spans_listed() {
                format!("span {} ({})", i + 1, f.length)
            } else {
                "the span".into()
            };
            return Err(err(
                "line.element_length_m",
                format!(
                    "{} m does not fit {which} of {} m: the span must be a whole number (≥ 2) of elements",
                    fmt_num(l.element_length_m),
                    fmt_num(s.length_m)
                ),
            ));
        }
        total_elements += ratio.round() as usize;
    }
    if !c.spans_listed() {
        total_elements *= l.spans;
    }
    if total_elements > MAX_ELEMENTS {
        let on = if c.spans_listed() {
            format!(
                "{} listed spans, {} m in all",
                c.span_count(),
                fmt_num(c.line_length_m())
            )
        } else {
            format!("{} spans of {} m", l.spans, fmt_num(l.span_length_m))
        };
        return Err(err(
            "line.element_length_m",
            format!(
                "{} m gives {total_elements} elements per wire on {on}: at most {MAX_ELEMENTS} are allowed",
                fmt_num(l.element_length_m),
            ),
        ));
    }
    for (s, f) in spans.iter().zip(&names) {
        presag(s, f, l.encumbrance_m)?;
    }
    for (s, f) in spans.iter().zip(&names) {
        droppers_on_nodes(s, f, l.element_length_m)?;
    }
    Ok(())
}

/// The listed form leaves the regular form's fields out.
fn listed_only(c: &Case) -> Result<()> {
    let l = &c.line;
    let given = [
        ("line.spans", l.spans != 0),
        ("line.span_length_m", l.span_length_m != 0.0),
        (
            "line.dropper_positions_m",
            !l.dropper_positions_m.is_empty(),
        ),
        ("line.presag_m", !l.presag_m.is_empty()),
    ];
    match given.iter().find(|(_, set)| *set) {
        Some((field, _)) => Err(err(
            *field,
            "is given together with a [[line.span]] list: give the spans either as line.spans, line.span_length_m, line.dropper_positions_m and line.presag_m (equal spans) or as a list of [[line.span]], not both",
        )),
        None => Ok(()),
    }
}

fn presag(s: &Span, f: &Fields, encumbrance_m: f64) -> Result<()> {
    if s.presag_m.is_empty() {
        return Ok(());
    }
    if s.presag_m.len() != s.dropper_positions_m.len() {
        return Err(err(
            f.presag.clone(),
            format!(
                "has {} values: must have one per dropper ({}) or be empty",
                s.presag_m.len(),
                s.dropper_positions_m.len()
            ),
        ));
    }
    let half = 0.5 * encumbrance_m;
    for (i, &v) in s.presag_m.iter().enumerate() {
        range(
            &format!("{}[{i}]", f.presag),
            v,
            -half,
            half,
            "m",
            "a sag must stay below half the encumbrance, or the droppers would be shorter than the sag",
        )?;
    }
    Ok(())
}

/// Every dropper on an interior node of the mesh, at least one element from both supports
/// (the supports' nodes carry the support springs, not a dropper), positions increasing.
fn droppers_on_nodes(s: &Span, f: &Fields, h: f64) -> Result<()> {
    if s.dropper_positions_m.is_empty() {
        return Err(err(
            f.droppers.clone(),
            "is empty: a catenary needs at least one dropper per span",
        ));
    }
    let per_span = (s.length_m / h).round() as usize;
    let mut prev: Option<(f64, usize)> = None;
    for (i, &d) in s.dropper_positions_m.iter().enumerate() {
        let field = format!("{}[{i}]", f.droppers);
        if !(d.is_finite() && d > 0.0 && d < s.length_m) {
            return Err(err(
                field,
                format!(
                    "{} m is outside its span: must be strictly between 0 and {} m",
                    fmt_num(d),
                    fmt_num(s.length_m)
                ),
            ));
        }
        let k = d / h;
        if (k - k.round()).abs() > 1e-6 * k.max(1.0) {
            return Err(err(
                field,
                format!(
                    "{} m is not on a node of the {} m mesh: choose an element length that divides every dropper position",
                    fmt_num(d),
                    fmt_num(h)
                ),
            ));
        }
        let node = k.round() as usize;
        if node < 1 || node + 1 > per_span {
            return Err(err(
                field,
                format!(
                    "{} m is not allowed: a dropper must sit on an interior node at least one element ({} m) from both supports, in [{}, {}] m",
                    fmt_num(d),
                    fmt_num(h),
                    fmt_num(h),
                    fmt_num(s.length_m - h)
                ),
            ));
        }
        if let Some((p, pn)) = prev
            && node <= pn
        {
            return Err(err(
                field,
                format!(
                    "{} m is not allowed: dropper positions must increase, each on its own node (previous {} m)",
                    fmt_num(d),
                    fmt_num(p)
                ),
            ));
        }
        prev = Some((d, node));
    }
    Ok(())
}
