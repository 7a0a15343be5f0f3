//! The `[stitch_wire]` section: the wire's properties as any wire's; its supports interior
//! and listed once; its length a whole number of elements on each side of the support, short
//! enough that it stays inside both its spans (one element clear of the next support or the
//! next stitch wire), and no clamp on a dropper's node (a clamp and a dropper would share one
//! station of the messenger).

use super::super::Case;
use super::{err, fmt_num, range, wire};
use crate::Result;

pub(super) fn stitch_wire(c: &Case) -> Result<()> {
    let Some(st) = &c.stitch_wire else {
        return Ok(());
    };
    wire("stitch_wire", &st.wire())?;
    range(
        "stitch_wire.length_m",
        st.length_m,
        2.0,
        40.0,
        "m",
        "stitch wires are 12–22 m long, centred on the support",
    )?;
    let spans = c.span_count();
    let mut seen = vec![false; spans + 1];
    for (i, &s) in st.supports.iter().enumerate() {
        if !(1..spans).contains(&s) {
            return Err(err(
                format!("stitch_wire.supports[{i}]"),
                format!(
                    "{s} is not allowed: must be in 1..={} (the interior supports, counted from 0 at the first anchor; an anchor has no stitch wire)",
                    spans.saturating_sub(1)
                ),
            ));
        }
        if !c.stitchable_support(s) {
            return Err(err(
                format!("stitch_wire.supports[{i}]"),
                format!(
                    "{s} is not allowed: a span next to that support is in an overlap (two sections' wires), where stitch wires are not modelled"
                ),
            ));
        }
        if std::mem::replace(&mut seen[s], true) {
            return Err(err(
                format!("stitch_wire.supports[{i}]"),
                format!("{s} is listed twice: a support has one stitch wire"),
            ));
        }
    }
    let h = c.line.element_length_m;
    let half = 0.5 * st.length_m;
    let k = half / h;
    if (k - k.round()).abs() > 1e-6 * k.max(1.0) || k.round() < 1.0 {
        return Err(err(
            "stitch_wire.length_m",
            format!(
                "{} m is not allowed: half of it ({} m) must be a whole number (≥ 1) of elements of {} m, so that both clamps sit on mesh nodes",
                fmt_num(st.length_m),
                fmt_num(half),
                fmt_num(h)
            ),
        ));
    }
    let layout = c.span_layout();
    let stitched = c.stitched_supports();
    let is_stitched = |s: usize| stitched.binary_search(&s).is_ok();
    for (j, span) in layout.iter().enumerate() {
        // stitch wires reaching into span j from its two supports, one element clear
        let reach = half * (is_stitched(j) as u8 + is_stitched(j + 1) as u8) as f64;
        if reach > 0.0 && reach > span.length_m - h * (1.0 - 1e-9) {
            return Err(err(
                "stitch_wire.length_m",
                format!(
                    "{} m is too long for span {} ({} m): the stitch wire(s) reach {} m into it, which must leave at least one element ({} m) clear of the next support or stitch wire",
                    fmt_num(st.length_m),
                    j + 1,
                    fmt_num(span.length_m),
                    fmt_num(reach),
                    fmt_num(h)
                ),
            ));
        }
        for (side, support) in [(half, j), (span.length_m - half, j + 1)] {
            if !is_stitched(support) {
                continue;
            }
            let clash = span
                .dropper_positions_m
                .iter()
                .position(|&d| (d - side).abs() < 0.5 * h);
            if let Some(i) = clash {
                return Err(err(
                    "stitch_wire.length_m",
                    format!(
                        "{} m puts the clamp of the stitch wire at support {support} on the dropper at {} m of span {} (dropper_positions_m[{i}]): a clamp and a dropper cannot share a station; change the length or move the dropper",
                        fmt_num(st.length_m),
                        fmt_num(span.dropper_positions_m[i]),
                        j + 1
                    ),
                ));
            }
        }
    }
    Ok(())
}
