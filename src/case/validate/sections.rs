//! `[[line.tension_section]]` and `[[line.overlap]]`: the sections cover the line's spans
//! (their spans less the overlaps'), one overlap between each two, no support in three
//! sections; each overlap's raises are one per support, in range, rising monotonically
//! towards each wire's anchor (wires that cross again would be out of order), with the
//! anchors out of the pantograph's reach and a support where both wires are at working height.

use super::super::Case;
use super::{err, fmt_num, range};
use crate::Result;

/// Most tension sections in one line (a line test models 3; 20 is a 25 km line).
const MAX_SECTIONS: usize = 20;
/// Most spans of one overlap (3 at high speed, 5 at most on real lines).
const MAX_OVERLAP_SPANS: usize = 8;
/// Highest raise of a contact wire above working height (m): an anchor is at most about
/// the system height above it.
const MAX_RAISE_M: f64 = 2.0;

pub(super) fn sections(c: &Case) -> Result<()> {
    let l = &c.line;
    if l.tension_sections.is_empty() {
        if !l.overlaps.is_empty() {
            return Err(err(
                "line.overlap",
                "an overlap joins two tension sections: give the sections as [[line.tension_section]] (spans = …), one more than the overlaps",
            ));
        }
        return Ok(());
    }
    let n = l.tension_sections.len();
    if n > MAX_SECTIONS {
        return Err(err(
            "line.tension_section",
            format!("{n} sections is not allowed: a line has 1 to {MAX_SECTIONS}"),
        ));
    }
    if l.overlaps.len() + 1 != n {
        return Err(err(
            "line.overlap",
            format!(
                "{} overlaps for {n} tension sections: two consecutive sections are joined by one overlap, so give {}",
                l.overlaps.len(),
                n - 1
            ),
        ));
    }
    for (k, o) in l.overlaps.iter().enumerate() {
        overlap(k, o)?;
    }
    for (i, ts) in l.tension_sections.iter().enumerate() {
        let before = i.checked_sub(1).map_or(0, |k| l.overlaps[k].spans);
        let after = l
            .overlaps
            .get(i)
            .filter(|_| i + 1 < n)
            .map_or(0, |o| o.spans);
        if ts.spans <= before + after {
            return Err(err(
                format!("line.tension_section[{i}].spans"),
                format!(
                    "{} is not allowed: a section needs more spans than its overlaps ({before} + {after}), so that no support is in three sections",
                    ts.spans
                ),
            ));
        }
    }
    let want = c.sections_span_count();
    if want != c.span_count() {
        let field = if c.spans_listed() {
            "line.span"
        } else {
            "line.spans"
        };
        return Err(err(
            field,
            format!(
                "{} spans, but the tension sections give {want} (their spans, {}, less the overlaps', {}): the sections must cover the line",
                c.span_count(),
                l.tension_sections.iter().map(|s| s.spans).sum::<usize>(),
                l.overlaps.iter().map(|o| o.spans).sum::<usize>()
            ),
        ));
    }
    Ok(())
}

fn overlap(k: usize, o: &crate::case::Overlap) -> Result<()> {
    let at = format!("line.overlap[{k}]");
    if !(1..=MAX_OVERLAP_SPANS).contains(&o.spans) {
        return Err(err(
            format!("{at}.spans"),
            format!(
                "{} is not allowed: must be in 1..={MAX_OVERLAP_SPANS} (overlaps are 2–5 spans long)",
                o.spans
            ),
        ));
    }
    for (name, raise) in [
        ("outgoing_raise_m", &o.outgoing_raise_m),
        ("incoming_raise_m", &o.incoming_raise_m),
    ] {
        if raise.len() != o.spans + 1 {
            return Err(err(
                format!("{at}.{name}"),
                format!(
                    "{} values for an overlap of {} spans: give one per support of the overlap, {}",
                    raise.len(),
                    o.spans,
                    o.spans + 1
                ),
            ));
        }
        for (j, &v) in raise.iter().enumerate() {
            range(
                &format!("{at}.{name}[{j}]"),
                v,
                0.0,
                MAX_RAISE_M,
                "m",
                "a contact wire's height above working height; an anchor is at most about the system height above it",
            )?;
        }
    }
    let (out, inc) = (&o.outgoing_raise_m, &o.incoming_raise_m);
    let last = o.spans;
    if out[0] != 0.0 || inc[last] != 0.0 {
        let (name, j, v) = if out[0] != 0.0 {
            ("outgoing_raise_m", 0, out[0])
        } else {
            ("incoming_raise_m", last, inc[last])
        };
        return Err(err(
            format!("{at}.{name}[{j}]"),
            format!(
                "{} m is not allowed: must be 0 (the wire is in running, at working height, where its section goes on beyond the overlap)",
                fmt_num(v)
            ),
        ));
    }
    if out[last] <= 0.0 || inc[0] <= 0.0 {
        let (name, j) = if out[last] <= 0.0 {
            ("outgoing_raise_m", last)
        } else {
            ("incoming_raise_m", 0)
        };
        return Err(err(
            format!("{at}.{name}[{j}]"),
            "0 m is not allowed: the wire is anchored there, and an anchor must be raised above working height, out of the pantograph's reach",
        ));
    }
    for j in 1..=last {
        let (name, v, prev) = if out[j] < out[j - 1] {
            ("outgoing_raise_m", out[j], out[j - 1])
        } else if inc[j] > inc[j - 1] {
            ("incoming_raise_m", inc[j], inc[j - 1])
        } else {
            continue;
        };
        return Err(err(
            format!("{at}.{name}[{j}]"),
            format!(
                "{} m after {} m is not allowed: the raises must rise monotonically towards the wire's anchor (the outgoing wire's to the last support, the incoming's to the first); a wire that dips again would cross the other twice",
                fmt_num(v),
                fmt_num(prev)
            ),
        ));
    }
    if !(0..=last).any(|j| out[j] == 0.0 && inc[j] == 0.0) {
        let list = |r: &[f64]| r.iter().map(|&v| fmt_num(v)).collect::<Vec<_>>().join(", ");
        return Err(err(
            at,
            format!(
                "outgoing_raise_m = [{}] and incoming_raise_m = [{}] m: the two contact wires never meet at working height; at one support of the overlap at least both raises must be 0, so that the pantograph passes from one wire to the other",
                list(out),
                list(inc)
            ),
        ));
    }
    Ok(())
}
