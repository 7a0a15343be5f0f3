//! Elasticity: the static uplift of the contact wire per newton of upward force at `x`, the
//! figure a line designer checks before any dynamics (and the one a stitch wire evens out).
//!
//! With the static stiffness `K` of the line (both wires with their tension and bending,
//! supports, steady arms, every dropper taut), a unit force at `x` is the consistent load
//! `N(x)` (the Hermite shape functions of the contact-wire element under `x`), and the uplift
//! there is
//!
//! `e(x) = N(x)ᵀ · K⁻¹ · N(x)` (m/N),
//!
//! one solve per point on one factor of `K` (band LDLᵀ, linear in the line's length). The
//! model is the linear one about the static state: droppers that a large force would slacken
//! stay taut, so `e` is the small-force elasticity (a 1 N force changes a dropper's static
//! force of 70–90 N by less than 1 N).
//!
//! Where two contact wires run side by side (an overlap), the head touches the lower, and the
//! other too once the head's force lifts the lower up to it: with the static force P of the
//! pantograph on a rigid head, each wire's force F_i ≥ 0, ΣF_i = P, and every wire touched at
//! the head's height y,
//!
//! `h_i + Σ_j e_ij·F_j = y` (touched), `h_i + Σ_j e_ij·F_j ≥ y` (not), `e_ij = N_iᵀ·K⁻¹·N_j`,
//!
//! `h_i` the wires' static heights; then `e(x) = (y − h_low)/P`, the head's rise per newton (the
//! secant, as a line test's elasticity is measured). With one wire in reach this is the linear
//! `e(x)` above for any P; with both at working height it is the two wires in parallel,
//! 1/e = 1/e₁₁ + 1/e₂₂ (the sections' wires are not coupled: e₁₂ = 0), and it goes over
//! continuously where the raised wire comes down to the head.
//!
//! The stretch is a span (by default the central one: the middle span of an odd count, the
//! first of the two middle ones of an even count, which lies in the default analysis window)
//! or any interval of the line; the summary gives `e_max`, `e_min`, the mean over the stretch
//! (trapezoidal), the uniformity `u = (e_max − e_min)/(e_max + e_min)` and the values at the
//! supports, droppers and mid-spans in it.

use super::Catenary;
use crate::linalg::{BandLdlt, combine_upper};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Most points of one profile (`--step` against the stretch's length).
pub const MAX_POINTS: usize = 200_000;

/// The factor of the static stiffness and a right-hand side, to evaluate `e(x)`.
pub struct Elasticity<'a> {
    catenary: &'a Catenary,
    factor: BandLdlt,
    rhs: Vec<f64>,
    /// A second right-hand side (the second wire of an overlap).
    rhs2: Vec<f64>,
}

impl<'a> Elasticity<'a> {
    /// Factorises the line's static stiffness `K` (every dropper taut).
    pub fn new(catenary: &'a Catenary) -> Result<Elasticity<'a>> {
        let k = combine_upper(&[(1.0, &catenary.stiffness)]);
        let factor = BandLdlt::new(&k).map_err(|_| {
            Error::Run("the static stiffness of the line is not positive definite".into())
        })?;
        Ok(Elasticity {
            catenary,
            factor,
            rhs: vec![0.0; catenary.n_free],
            rhs2: vec![0.0; catenary.n_free],
        })
    }

    /// `e(x)` in m/N under a head pressing with `head_force_n` (N > 0): [`Elasticity::at`]
    /// where one contact wire runs; where two do (an overlap), the head's rise per newton with
    /// each wire touched or not as the contact problem of the module doc decides.
    pub fn under_head(&mut self, x_m: f64, head_force_n: f64) -> f64 {
        let cat = self.catenary;
        let wires = cat.contact_wires_at(x_m);
        if wires[1] == usize::MAX {
            return self.at(x_m);
        }
        let (da, na) = cat.contact_interpolation_on(wires[0], x_m);
        let (db, nb) = cat.contact_interpolation_on(wires[1], x_m);
        for (rhs, (d, n)) in [(&mut self.rhs, (da, na)), (&mut self.rhs2, (db, nb))] {
            rhs.iter_mut().for_each(|v| *v = 0.0);
            for k in 0..4 {
                rhs[d[k]] += n[k];
            }
            self.factor.solve_in_place(rhs, 1);
        }
        let dot =
            |d: [usize; 4], n: [f64; 4], z: &[f64]| (0..4).map(|k| n[k] * z[d[k]]).sum::<f64>();
        let (e_aa, e_bb) = (dot(da, na, &self.rhs), dot(db, nb, &self.rhs2));
        // symmetric: the mean of the two products
        let e_ab = 0.5 * (dot(db, nb, &self.rhs) + dot(da, na, &self.rhs2));
        let heights = [
            cat.static_contact_wire_on(wires[0], x_m),
            cat.static_contact_wire_on(wires[1], x_m),
        ];
        head_rise_per_n([[e_aa, e_ab], [e_ab, e_bb]], heights, head_force_n)
    }

    /// `e(x)` in m/N: the contact wire's static uplift at `x` under a unit upward force at
    /// `x` (0 at an anchored end, where the wire is held).
    pub fn at(&mut self, x_m: f64) -> f64 {
        let (dofs, n) = self.catenary.contact_interpolation(x_m);
        self.rhs.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..4 {
            self.rhs[dofs[k]] += n[k];
        }
        self.factor.solve_in_place(&mut self.rhs, 1);
        (0..4).map(|k| n[k] * self.rhs[dofs[k]]).sum()
    }
}

/// The head's rise per newton (m/N) above the lower wire's static height, for two wires of
/// compliances `e` (m/N) and static heights `h` (m) under a rigid head pressing with `p` (N):
/// the lower alone if that leaves the other above the head, else both at the head's height.
pub fn head_rise_per_n(e: [[f64; 2]; 2], h: [f64; 2], p: f64) -> f64 {
    let (a, b) = if h[0] <= h[1] { (0, 1) } else { (1, 0) };
    // the lower alone: the head at h_a + e_aa·P; the other's height there h_b + e_ba·P
    let alone = h[a] + e[a][a] * p;
    if h[b] + e[b][a] * p >= alone {
        return e[a][a];
    }
    // both: h_a + e_aa·F_a + e_ab·F_b = h_b + e_ba·F_a + e_bb·F_b, F_a + F_b = P
    let den = e[a][a] + e[b][b] - 2.0 * e[a][b];
    let f_a = ((h[b] - h[a]) + (e[b][b] - e[a][b]) * p) / den;
    let f_a = f_a.clamp(0.0, p);
    let y = h[a] + e[a][a] * f_a + e[a][b] * (p - f_a);
    (y - h[a]) / p
}

/// A stretch of the line: an interval, and the span it is when it is one (1 = the first).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stretch {
    pub from_m: f64,
    pub to_m: f64,
    /// The span number (1 = the first) when the stretch is one whole span.
    pub span: Option<usize>,
}

impl Stretch {
    /// Number of spans of the line.
    fn spans(cat: &Catenary) -> usize {
        cat.supports.len().saturating_sub(1)
    }

    /// The central span: the middle one of an odd count, the first of the two middle ones of
    /// an even count (so it lies in the default analysis window).
    pub fn central(cat: &Catenary) -> Stretch {
        let n = Self::spans(cat).max(1);
        Self::of_span(cat, n.div_ceil(2))
    }

    fn of_span(cat: &Catenary, k: usize) -> Stretch {
        Stretch {
            from_m: cat.supports[k - 1].x_m,
            to_m: cat.supports[k].x_m,
            span: Some(k),
        }
    }

    /// Span `k` (1 = the first); `flag` names the argument in the error.
    pub fn span(cat: &Catenary, k: usize, flag: &str) -> Result<Stretch> {
        let n = Self::spans(cat);
        if k < 1 || k > n {
            return Err(Error::input(
                flag,
                format!("{k} is not a span of this line: it has spans 1 to {n}"),
            ));
        }
        Ok(Self::of_span(cat, k))
    }

    /// The interval `[from, to]` (m along the line), inside the line, from < to; the errors
    /// name `--from` / `--to`.
    pub fn between(cat: &Catenary, from_m: f64, to_m: f64) -> Result<Stretch> {
        let end = cat.node_x_m.last().copied().unwrap_or(0.0);
        for (flag, v) in [("--from", from_m), ("--to", to_m)] {
            if !(v.is_finite() && (-1e-9..=end + 1e-9).contains(&v)) {
                return Err(Error::input(
                    flag,
                    format!(
                        "{v} m is not on the line: must be in [0, {end}] m (the anchors are at 0 and {end} m)"
                    ),
                ));
            }
        }
        if from_m >= to_m {
            return Err(Error::input(
                "--from/--to",
                format!("--from {from_m} m must be below --to {to_m} m"),
            ));
        }
        let span = cat
            .supports
            .windows(2)
            .position(|w| (w[0].x_m - from_m).abs() < 1e-9 && (w[1].x_m - to_m).abs() < 1e-9)
            .map(|i| i + 1);
        Ok(Stretch {
            from_m: from_m.max(0.0),
            to_m: to_m.min(end),
            span,
        })
    }

    /// The stretch in words: `span 5 (240 m → 300 m)` or `240 m → 270 m`.
    pub fn describe(&self) -> String {
        let range = format!("{} m → {} m", self.from_m, self.to_m);
        match self.span {
            Some(k) => format!("span {k} ({range})"),
            None => range,
        }
    }

    fn contains(&self, x: f64) -> bool {
        x >= self.from_m - 1e-9 && x <= self.to_m + 1e-9
    }
}

/// One value of the profile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x_m: f64,
    pub elasticity_mm_per_n: f64,
}

/// The figures of a profile (mm/N).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ElasticitySummary {
    pub stretch: Stretch,
    pub step_m: f64,
    pub max_mm_per_n: f64,
    pub max_at_m: f64,
    pub min_mm_per_n: f64,
    pub min_at_m: f64,
    /// Mean over the stretch (trapezoidal rule over the profile's points).
    pub mean_mm_per_n: f64,
    /// `(e_max − e_min) / (e_max + e_min)`: 0 for a perfectly even line.
    pub uniformity: f64,
    /// At every support inside the stretch (its ends included).
    pub at_supports: Vec<Point>,
    /// At the middle of every span inside the stretch.
    pub at_mid_spans: Vec<Point>,
}

/// A profile along a stretch, with its summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    pub summary: ElasticitySummary,
    /// At every dropper inside the stretch.
    pub at_droppers: Vec<Point>,
    /// Every `step` from the start, and the end.
    pub points: Vec<Point>,
}

/// The points from `from` every `step` to `to` (the end included).
fn sample_points(s: &Stretch, step_m: f64, flag: &str) -> Result<Vec<f64>> {
    let length = s.to_m - s.from_m;
    if !(step_m.is_finite() && step_m > 0.0 && step_m <= length) {
        return Err(Error::input(
            flag,
            format!(
                "{step_m} m is not allowed: must be > 0 and at most the stretch's length, {length} m"
            ),
        ));
    }
    let count = (length / step_m + 1e-9).floor() + 1.0;
    if count > MAX_POINTS as f64 {
        return Err(Error::input(
            flag,
            format!(
                "{step_m} m gives {count} points over {length} m: at most {MAX_POINTS} are allowed"
            ),
        ));
    }
    let mut xs: Vec<f64> = (0..count as usize)
        .map(|i| s.from_m + i as f64 * step_m)
        .collect();
    if s.to_m - xs.last().copied().unwrap_or(s.from_m) > 1e-9 {
        xs.push(s.to_m);
    }
    Ok(xs)
}

/// The elasticity along `stretch` every `step_m` (`flag` names the step's argument in an
/// error), with its summary and the values at the supports, droppers and mid-spans; where
/// two contact wires run, under a head pressing with `head_force_n` (the pantograph's static
/// force: [`Elasticity::under_head`]).
pub fn profile(
    cat: &Catenary,
    stretch: Stretch,
    step_m: f64,
    flag: &str,
    head_force_n: f64,
) -> Result<Profile> {
    if !(head_force_n.is_finite() && head_force_n > 0.0) {
        return Err(Error::input(
            "--force",
            format!("{head_force_n} N is not allowed: the head's force must be > 0"),
        ));
    }
    let xs = sample_points(&stretch, step_m, flag)?;
    let mut e = Elasticity::new(cat)?;
    let mut at = |x: f64| Point {
        x_m: x,
        elasticity_mm_per_n: e.under_head(x, head_force_n) * 1e3,
    };
    let points: Vec<Point> = xs.iter().map(|&x| at(x)).collect();
    let supports: Vec<f64> = cat
        .supports
        .iter()
        .map(|s| s.x_m)
        .filter(|&x| stretch.contains(x))
        .collect();
    let mids: Vec<f64> = cat
        .supports
        .windows(2)
        .map(|w| 0.5 * (w[0].x_m + w[1].x_m))
        .filter(|&x| stretch.contains(x))
        .collect();
    let at_supports = supports.iter().map(|&x| at(x)).collect();
    let at_mid_spans = mids.iter().map(|&x| at(x)).collect();
    let at_droppers = cat
        .droppers
        .iter()
        .map(|d| d.x_m)
        .filter(|&x| stretch.contains(x))
        .map(&mut at)
        .collect();
    // the first of equal values (to round-off: a symmetric span has two of each)
    let (mut max, mut min) = (points[0], points[0]);
    let tie = 1e-9
        * points
            .iter()
            .map(|p| p.elasticity_mm_per_n)
            .fold(0.0, f64::max);
    for p in &points {
        if p.elasticity_mm_per_n > max.elasticity_mm_per_n + tie {
            max = *p;
        }
        if p.elasticity_mm_per_n < min.elasticity_mm_per_n - tie {
            min = *p;
        }
    }
    let integral: f64 = points
        .windows(2)
        .map(|w| {
            0.5 * (w[0].elasticity_mm_per_n + w[1].elasticity_mm_per_n) * (w[1].x_m - w[0].x_m)
        })
        .sum();
    let (emax, emin) = (max.elasticity_mm_per_n, min.elasticity_mm_per_n);
    let summary = ElasticitySummary {
        stretch,
        step_m,
        max_mm_per_n: emax,
        max_at_m: max.x_m,
        min_mm_per_n: emin,
        min_at_m: min.x_m,
        mean_mm_per_n: integral / (stretch.to_m - stretch.from_m),
        uniformity: if emax + emin > 0.0 {
            (emax - emin) / (emax + emin)
        } else {
            0.0
        },
        at_supports,
        at_mid_spans,
    };
    Ok(Profile {
        summary,
        at_droppers,
        points,
    })
}

/// Default step of a profile (m).
pub const DEFAULT_STEP_M: f64 = 0.5;

/// The summary of the central span's profile at the default step: the elasticity figures of
/// a run's report and of `show` (`head_force_n` as [`profile`]).
pub fn central_summary(cat: &Catenary, head_force_n: f64) -> Result<ElasticitySummary> {
    let stretch = Stretch::central(cat);
    let step = DEFAULT_STEP_M.min(stretch.to_m - stretch.from_m);
    Ok(profile(cat, stretch, step, "step", head_force_n)?.summary)
}

impl ElasticitySummary {
    /// One line: `0.25–0.47 mm/N (mean 0.38), u = 30.5 %, over span 5 (240 m → 300 m)`.
    pub fn one_line(&self) -> String {
        let first = |p: &[Point]| {
            p.first()
                .map(|p| format!("{:.3}", p.elasticity_mm_per_n))
                .unwrap_or_else(|| "–".into())
        };
        format!(
            "{:.3}–{:.3} mm/N (mean {:.3}; support {}, mid-span {}), uniformity u = {:.3} ({:.1} %), over {}",
            self.min_mm_per_n,
            self.max_mm_per_n,
            self.mean_mm_per_n,
            first(&self.at_supports),
            first(&self.at_mid_spans),
            self.uniformity,
            100.0 * self.uniformity,
            self.stretch.describe()
        )
    }
}
