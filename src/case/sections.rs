//! Tension sections and overlaps: a line of several tension sections, each with its own
//! contact wire and messenger anchored at its ends, consecutive sections overlapping over a
//! few spans.
//!
//! In an overlap of `n` spans (`n + 1` supports) both sections' wires run side by side
//! (laterally ~0.2 m apart on a real line, which a vertical 2-D model does not need). The
//! outgoing section's contact wire starts the overlap at working height and rises to its
//! anchor at the overlap's last support; the incoming one comes down from its anchor at the
//! first support to working height. The case gives each wire's raise above working height at
//! every support of the overlap; the messenger of each section follows its contact wire (the
//! system height stays the line's encumbrance). Somewhere in the overlap both wires are at
//! working height, and there the pantograph touches both.

use super::Case;
use serde::{Deserialize, Serialize};

/// One tension section of the line, in order from the first anchor.
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TensionSection {
    /// Spans of the section, its overlaps with the sections before and after included.
    pub spans: usize,
}

/// The overlap between tension section `k` and `k + 1` (the k-th `[[line.overlap]]`).
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Overlap {
    /// Spans in which both sections' wires run (3 is usual at high speed).
    pub spans: usize,
    /// Raise of the outgoing section's contact wire above working height at each support of
    /// the overlap, first to last (`spans + 1` values, m): 0 at the first, rising to its
    /// anchor at the last.
    pub outgoing_raise_m: Vec<f64>,
    /// The same for the incoming section's contact wire: from its anchor at the first
    /// support down to 0 at the last.
    pub incoming_raise_m: Vec<f64>,
}

/// Where one tension section lies on the line.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionGeometry {
    /// Its first and last support (anchors), counted from 0 at the line's first anchor.
    pub first_support: usize,
    pub last_support: usize,
    /// Its contact wire's designed raise above working height at each of its supports,
    /// `first_support ..= last_support` (m): 0 outside the overlaps.
    pub raise_m: Vec<f64>,
}

impl SectionGeometry {
    /// Whether the section holds support `s` (its anchors included).
    pub fn holds(&self, s: usize) -> bool {
        (self.first_support..=self.last_support).contains(&s)
    }

    /// The raise at support `s` (m; 0 off the section).
    pub fn raise_at(&self, s: usize) -> f64 {
        s.checked_sub(self.first_support)
            .and_then(|i| self.raise_m.get(i))
            .copied()
            .unwrap_or(0.0)
    }
}

impl Case {
    /// Whether the line has several tension sections (`[[line.tension_section]]`).
    pub fn has_sections(&self) -> bool {
        !self.line.tension_sections.is_empty()
    }

    /// The tension sections of the line in order; a line without `[[line.tension_section]]`
    /// is one section over all its spans. Consecutive sections share the spans of their
    /// overlap. (Robust to an invalid case: validation reports what is wrong.)
    pub fn sections(&self) -> Vec<SectionGeometry> {
        let l = &self.line;
        if l.tension_sections.is_empty() {
            let spans = self.span_count();
            return vec![SectionGeometry {
                first_support: 0,
                last_support: spans,
                raise_m: vec![0.0; spans + 1],
            }];
        }
        let n = l.tension_sections.len();
        let mut out = Vec::with_capacity(n);
        let mut first = 0usize;
        for (i, ts) in l.tension_sections.iter().enumerate() {
            let last = first + ts.spans;
            let mut raise_m = vec![0.0; ts.spans + 1];
            if let Some(o) = i.checked_sub(1).and_then(|k| l.overlaps.get(k)) {
                for (r, v) in raise_m.iter_mut().zip(&o.incoming_raise_m) {
                    *r = *v;
                }
            }
            if let Some(o) = l.overlaps.get(i).filter(|_| i + 1 < n) {
                let from = (ts.spans + 1).saturating_sub(o.outgoing_raise_m.len());
                for (r, v) in raise_m[from..].iter_mut().zip(&o.outgoing_raise_m) {
                    *r = *v;
                }
            }
            out.push(SectionGeometry {
                first_support: first,
                last_support: last,
                raise_m,
            });
            let shared = l.overlaps.get(i).map_or(0, |o| o.spans);
            first = last.saturating_sub(shared);
        }
        out
    }

    /// Spans of the line its tension sections give: their spans less the overlaps' (each
    /// overlap's spans belong to two sections).
    pub fn sections_span_count(&self) -> usize {
        let l = &self.line;
        let total: usize = l.tension_sections.iter().map(|s| s.spans).sum();
        let shared: usize = l.overlaps.iter().map(|o| o.spans).sum();
        total.saturating_sub(shared)
    }

    /// The stretch of line of each overlap, from its first to its last support (m).
    pub fn overlap_ranges_m(&self) -> Vec<[f64; 2]> {
        let x = self.support_positions_m();
        let sections = self.sections();
        sections
            .windows(2)
            .filter_map(|w| Some([*x.get(w[1].first_support)?, *x.get(w[0].last_support)?]))
            .collect()
    }

    /// Whether span `j` (from support j to j + 1) lies in an overlap (two sections' wires).
    pub fn span_in_overlap(&self, j: usize) -> bool {
        self.sections()
            .windows(2)
            .any(|w| j >= w[1].first_support && j < w[0].last_support)
    }

    /// Whether a stitch wire can hang at support `s`: both its spans carry one section's
    /// wires (a stitch wire in an overlap is not modelled).
    pub fn stitchable_support(&self, s: usize) -> bool {
        s > 0 && s < self.span_count() && !self.span_in_overlap(s - 1) && !self.span_in_overlap(s)
    }

    /// The overlap (index) whose stretch holds `x_m`, if any.
    pub fn overlap_at(&self, x_m: f64) -> Option<usize> {
        overlap_index(&self.overlap_ranges_m(), x_m)
    }
}

/// The overlap (index in `ranges_m`, as [`Case::overlap_ranges_m`] gives them) whose stretch
/// holds `x_m`, if any: for callers that keep the ranges (the time loop, at each loss).
pub fn overlap_index(ranges_m: &[[f64; 2]], x_m: f64) -> Option<usize> {
    ranges_m.iter().position(|r| x_m >= r[0] && x_m <= r[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three_sections() -> Case {
        let mut c = Case::builtin("en50318").unwrap();
        c.line.spans = 54;
        c.line.tension_sections = vec![TensionSection { spans: 20 }; 3];
        let o = Overlap {
            spans: 3,
            outgoing_raise_m: vec![0.0, 0.0, 0.1, 0.5],
            incoming_raise_m: vec![0.5, 0.1, 0.0, 0.0],
        };
        c.line.overlaps = vec![o.clone(), o];
        c
    }

    /// Three sections of 20 spans with 3-span overlaps: 54 spans, sections over supports
    /// 0–20, 17–37, 34–54, and each wire raised only in its overlaps.
    #[test]
    fn sections_share_their_overlap_spans() {
        let c = three_sections();
        assert_eq!(c.sections_span_count(), 54);
        let s = c.sections();
        let ends: Vec<_> = s
            .iter()
            .map(|g| (g.first_support, g.last_support))
            .collect();
        assert_eq!(ends, [(0, 20), (17, 37), (34, 54)]);
        assert_eq!(s[0].raise_at(17), 0.0);
        assert_eq!(s[0].raise_at(19), 0.1);
        assert_eq!(s[0].raise_at(20), 0.5);
        assert_eq!(s[1].raise_at(17), 0.5);
        assert_eq!(s[1].raise_at(18), 0.1);
        assert_eq!(s[1].raise_at(25), 0.0);
        assert_eq!(s[1].raise_at(37), 0.5);
        assert_eq!(s[2].raise_at(34), 0.5);
        assert_eq!(s[2].raise_at(54), 0.0);
        assert_eq!(c.overlap_ranges_m(), [[1020.0, 1200.0], [2040.0, 2220.0]]);
        assert_eq!(c.overlap_at(1100.0), Some(0));
        assert_eq!(c.overlap_at(1500.0), None);
    }
}
