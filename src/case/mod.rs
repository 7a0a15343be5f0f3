//! Case files: the TOML description of one line, its pantographs and the run, with the
//! validation that turns bad input into one clear message (field, value, what is allowed).
//!
//! Units are SI throughout, except `run.speed_kmh` and the aerodynamic-uplift law, whose speed
//! is in km/h as railway engineers quote it; both are converted at this boundary.
//!
//! - `mod.rs` (here): the structures and their defaults, and values derived from them;
//! - `limits`: what a case may hold (pantographs, stages) and the analysis settings it fixes;
//! - `validate`: one check per section, then the rules that tie fields together;
//! - `source`: the file text, the `--set` overrides (edited into the document with
//!   `toml_edit`, keeping comments) and the provenance comments shown by `pantocat show`.

use serde::{Deserialize, Deserializer, Serialize};

mod limits;
mod names;
mod path;
mod profile_file;
mod sections;
mod source;
mod template;
mod validate;

pub use limits::{FILTER_ORDER, MAX_PANTOGRAPHS, MAX_STAGES, band_indices};
pub use names::{readable_name, unit_of};
pub use path::{FieldPath, SET_COMMENT, Segment};
pub use sections::{Overlap, SectionGeometry, TensionSection, overlap_index};
pub use source::{
    Loaded, MAX_CASE_FILE_BYTES, case_dir, describe, load, load_text, load_text_with, provenance,
    read_source,
};
pub use template::complete_file;
pub use validate::fmt_num;

/// The old name of a case-input error, kept while the command line still names it: every
/// case error is now a [`crate::Error::Input`] (or [`crate::Error::File`] for a file).
pub type CaseError = crate::Error;

mod builtin;
pub use builtin::BUILTIN;

/// The files a case refers to (its `irregularity.profile_file`), given by their text instead
/// of being read from the disk: the path as the case writes it → the file's text. A job
/// directory carries its cases' files so ([`crate::study::jobs`]).
pub type CaseFiles = std::collections::BTreeMap<String, std::sync::Arc<str>>;

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.81;

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub line: Line,
    pub contact_wire: Wire,
    pub messenger_wire: Wire,
    pub droppers: Droppers,
    pub supports: Supports,
    pub damping: Damping,
    #[serde(rename = "pantograph")]
    pub pantographs: Vec<Pantograph>,
    #[serde(default)]
    pub contact: Contact,
    #[serde(default)]
    pub integration: Integration,
    pub run: Run,
    /// Irregularities of a real line (none: the line as designed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irregularity: Option<Irregularity>,
    /// Stitch wires (Y-lines) at the supports (none: a simple catenary).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stitch_wire: Option<StitchWire>,
}

/// A stitch wire (Y-line) at interior supports: a short wire centred on the support, clamped
/// to the messenger at both ends; the droppers within its length hang from it instead of the
/// messenger, and the steady arm stays at the support. Stitched catenaries (Re250/Re330,
/// Bane NOR System 25) use it to even out the elasticity at the supports.
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StitchWire {
    /// Length (m), centred on the support: its clamps sit at ±length/2 (typically 14–18 m).
    pub length_m: f64,
    pub tension_n: f64,
    pub linear_density_kg_per_m: f64,
    pub bending_stiffness_nm2: f64,
    /// Cross-section (m²), for the stresses.
    pub cross_section_m2: f64,
    /// The supports that have one, counted from 0 at the first anchor (interior supports
    /// 1 ..= spans − 1); empty: every interior support.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<usize>,
    /// A dropper from the stitch wire to the contact wire at the support itself (the steady
    /// arm then carries no static vertical load: the dropper holds the wire's height).
    #[serde(default)]
    pub support_dropper: bool,
}

impl StitchWire {
    /// Its properties as a wire (solid section: its bending stress is not reported).
    pub fn wire(&self) -> Wire {
        Wire {
            linear_density_kg_per_m: self.linear_density_kg_per_m,
            bending_stiffness_nm2: self.bending_stiffness_nm2,
            tension_n: self.tension_n,
            cross_section_m2: self.cross_section_m2,
            strand_diameter_m: None,
        }
    }
}

/// Irregularities of a real line, which line tests contain and a designed line does not:
/// a contact-wire height deviation (a seeded random profile with an RMS over a wavelength
/// band, or given points) and dropper-length errors. The deviation enters as a change of
/// the designed heights at the droppers, which the shape finding meets; the supports keep
/// their designed height (the steady arm sets it).
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Irregularity {
    /// Seed of the random profile and the dropper errors: the same seed gives the same line.
    #[serde(default)]
    pub seed: u64,
    /// RMS of the random contact-wire height deviation (m); 0: none.
    #[serde(default)]
    pub rms_m: f64,
    /// Shortest wavelength of the random deviation (m).
    #[serde(default = "default_wavelength_min")]
    pub wavelength_min_m: f64,
    /// Longest wavelength of the random deviation (m).
    #[serde(default = "default_wavelength_max")]
    pub wavelength_max_m: f64,
    /// A given height deviation instead of the random one: points `[x_m, dz_m]` along the
    /// line (dz upwards), linearly interpolated, 0 outside; e.g. a surveyed profile.
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "point_pairs"
    )]
    pub profile_m: Vec<[f64; 2]>,
    /// A given height deviation read from a CSV file with a header and the columns `x_m`
    /// and `dz_m` (or `x`, `dz`), in m; the path is relative to the case file. Used as
    /// `profile_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_file: Option<String>,
    /// The points read from `profile_file` when the case was loaded.
    #[serde(skip)]
    pub profile_file_points: Vec<[f64; 2]>,
    /// RMS of the dropper-length errors (m): each dropper is off by a seeded normal error
    /// `e` (longer: the contact wire there hangs `e` lower); 0: none.
    #[serde(default)]
    pub dropper_length_rms_m: f64,
}

fn default_wavelength_min() -> f64 {
    2.0
}
fn default_wavelength_max() -> f64 {
    50.0
}

/// Geometry of the line, anchored at both ends. Its spans are given in one of two forms:
/// - regular: `spans` equal spans of `span_length_m`, each with the same `dropper_positions_m`
///   and `presag_m` (the EN 50318 and benchmark cases);
/// - listed: `[[line.span]]`, one entry per span with its own length, droppers and presag
///   (a real tension section); then `spans`, `span_length_m`, `dropper_positions_m` and
///   `presag_m` are left out.
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Line {
    /// Number of equal spans (regular form; 0 = not given).
    #[serde(default, skip_serializing_if = "is_zero_count")]
    pub spans: usize,
    /// Length of every span (regular form; 0 = not given).
    #[serde(default, skip_serializing_if = "is_zero_length")]
    pub span_length_m: f64,
    /// System height: messenger above contact wire at a support (m).
    pub encumbrance_m: f64,
    /// Contact-wire height at the supports above rail level (m); sets the display only.
    pub contact_wire_height_m: f64,
    /// Finite-element length (m); must divide every span and land on every dropper.
    pub element_length_m: f64,
    /// Dropper positions from the start of each span (m), regular form.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dropper_positions_m: Vec<f64>,
    /// Designed contact-wire sag at each dropper, positive downwards (m); empty = none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub presag_m: Vec<f64>,
    /// The spans one by one (listed form), from the first anchor on.
    #[serde(default, rename = "span", skip_serializing_if = "Vec::is_empty")]
    pub span_list: Vec<Span>,
    /// Several tension sections (`[[line.tension_section]]`, in order; none: one section
    /// over the whole line), joined by `[[line.overlap]]`s (one between each two).
    #[serde(
        default,
        rename = "tension_section",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub tension_sections: Vec<TensionSection>,
    #[serde(default, rename = "overlap", skip_serializing_if = "Vec::is_empty")]
    pub overlaps: Vec<Overlap>,
}

/// One span of a line given span by span.
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Span {
    /// Distance between its two supports (m).
    pub length_m: f64,
    /// Dropper positions from the span's first support (m), increasing.
    pub dropper_positions_m: Vec<f64>,
    /// Designed contact-wire sag at each of its droppers, positive downwards (m); empty = none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub presag_m: Vec<f64>,
}

fn is_zero_count(v: &usize) -> bool {
    *v == 0
}
fn is_zero_length(v: &f64) -> bool {
    *v == 0.0
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Wire {
    pub linear_density_kg_per_m: f64,
    pub bending_stiffness_nm2: f64,
    pub tension_n: f64,
    /// Cross-section (m²), for the stresses.
    pub cross_section_m2: f64,
    /// Diameter of one strand of a stranded wire (m), for its bending stress: a stranded
    /// messenger bends as its strands, not as a solid bar. None for a solid (contact) wire.
    #[serde(default)]
    pub strand_diameter_m: Option<f64>,
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Droppers {
    pub stiffness_n_per_m: f64,
    #[serde(default)]
    pub linear_density_kg_per_m: f64,
    #[serde(default)]
    pub messenger_clamp_mass_kg: f64,
    #[serde(default)]
    pub contact_clamp_mass_kg: f64,
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Supports {
    pub messenger_stiffness_n_per_m: f64,
    #[serde(default)]
    pub messenger_mass_kg: f64,
    pub steady_arm_stiffness_n_per_m: f64,
    #[serde(default)]
    pub steady_arm_mass_kg: f64,
    /// The free space designed for the steady arm's uplift (m): the design limit `assess`
    /// checks the largest simulated uplift at a support against (EN 50119 and the TSI ask for
    /// a space of twice the uplift; the factor is the limit set's). None: not assessed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_arm_uplift_space_m: Option<f64>,
}

/// Damping of the catenary. `C = D + β·K`, where `D` is mass-like: `α·M` (Rayleigh) or the
/// paper's distributed viscous damping `c` (N s/m²) on each wire, i.e. `(c/ρ)·M_wire`.
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Damping {
    Rayleigh {
        alpha_per_s: f64,
        beta_s: f64,
    },
    Distributed {
        coefficient_ns_per_m2: f64,
        #[serde(default)]
        beta_s: f64,
    },
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pantograph {
    pub name: String,
    /// Distance behind the leading pantograph (m).
    #[serde(default)]
    pub offset_m: f64,
    /// Static uplift force on the lowest stage (N).
    pub static_force_n: f64,
    #[serde(default)]
    pub aerodynamic: Option<Aerodynamic>,
    /// Stages from the head (first) down to the frame on the roof (last). Stage i's spring and
    /// damper connect it to stage i+1; the last stage's connect it to the car body.
    pub stages: Vec<Stage>,
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub name: String,
    pub mass_kg: f64,
    pub stiffness_n_per_m: f64,
    pub damping_ns_per_m: f64,
}

/// Aerodynamic uplift `a·v² + b·v + c` (N, v in km/h) on one stage (1 = head).
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Aerodynamic {
    pub stage: usize,
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    #[serde(default = "default_contact_stiffness")]
    pub stiffness_n_per_m: f64,
}

fn default_contact_stiffness() -> f64 {
    50_000.0
}

impl Default for Contact {
    fn default() -> Self {
        Contact {
            stiffness_n_per_m: default_contact_stiffness(),
        }
    }
}

#[derive(Deserialize, Serialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Newmark-β with the given β, γ (average acceleration by default).
    Newmark,
    /// Hilber–Hughes–Taylor α (β, γ derived from α).
    Hht,
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Integration {
    #[serde(default = "default_scheme")]
    pub scheme: Scheme,
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    #[serde(default = "default_beta")]
    pub newmark_beta: f64,
    #[serde(default = "default_gamma")]
    pub newmark_gamma: f64,
    #[serde(default = "default_hht_alpha")]
    pub hht_alpha: f64,
    /// Factorisation of the effective matrix (computed once per run).
    #[serde(default)]
    pub linear_solver: LinearSolver,
}

/// How K_eff is factorised: a band LDLᵀ in the catenary's interleaved DOF order (fast, the
/// default), or faer's sparse Cholesky with AMD ordering (general; the reference).
#[derive(Deserialize, Serialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolver {
    #[default]
    Band,
    SparseCholesky,
}

fn default_scheme() -> Scheme {
    Scheme::Newmark
}
fn default_dt() -> f64 {
    0.5e-3
}
fn default_beta() -> f64 {
    0.25
}
fn default_gamma() -> f64 {
    0.5
}
fn default_hht_alpha() -> f64 {
    -0.05
}

impl Default for Integration {
    fn default() -> Self {
        Integration {
            scheme: default_scheme(),
            dt_s: default_dt(),
            newmark_beta: default_beta(),
            newmark_gamma: default_gamma(),
            hht_alpha: default_hht_alpha(),
            linear_solver: LinearSolver::default(),
        }
    }
}

#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Run {
    pub speed_kmh: f64,
    /// Start of the trailing pantograph (m); default: the start of the line.
    #[serde(default)]
    pub start_m: Option<f64>,
    /// End of the leading pantograph (m); default: the last support before the far anchor
    /// (running onto the anchored wire end is not part of any line's operation).
    #[serde(default)]
    pub end_m: Option<f64>,
    /// Statistics window along the track (m); default: the central span(s) (EN 50318: the
    /// 5th and 6th of 10).
    #[serde(default, deserialize_with = "window_pair")]
    pub analysis_window_m: Option<[f64; 2]>,
    /// Low-pass cut-off for the contact-force statistics (Hz), EN 50317: 20 Hz.
    #[serde(default = "default_cutoff")]
    pub filter_cutoff_hz: f64,
    /// Largest number of time steps a run may take. The history kept for the report costs
    /// about 40 bytes per step and pantograph (position, contact force, head, last stage,
    /// wire under the head; 8 bytes each) plus 8 bytes per step for the time, so the default
    /// of 10 000 000 steps is about 0.5 GB for one pantograph. Raise it for longer runs.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
}

fn default_cutoff() -> f64 {
    20.0
}

/// Default [`Run::max_steps`].
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;

fn default_max_steps() -> u64 {
    DEFAULT_MAX_STEPS
}

/// Points `[x, dz]` with exactly two numbers each: serde's fixed-size arrays would silently
/// drop a third item (`[0.0, 0.001, "junk"]`).
fn point_pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    let v: Vec<Vec<f64>> = Vec::deserialize(d)?;
    v.into_iter()
        .enumerate()
        .map(|(i, p)| match p.as_slice() {
            &[x, dz] => Ok([x, dz]),
            other => Err(serde::de::Error::custom(format!(
                "irregularity.profile_m[{i}] has {} items: each point is a pair [x_m, dz_m]",
                other.len()
            ))),
        })
        .collect()
}

/// `[a, b]` with exactly two elements: serde's fixed-size arrays would silently drop a third.
fn window_pair<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    let v: Option<Vec<f64>> = Option::deserialize(d)?;
    match v.as_deref() {
        None => Ok(None),
        Some(&[a, b]) => Ok(Some([a, b])),
        Some(other) => Err(serde::de::Error::custom(format!(
            "run.analysis_window_m has {} elements: it must be a pair [start, end] in m",
            other.len()
        ))),
    }
}

impl Case {
    /// Parses and validates a case from TOML text.
    /// A `profile_file` is read relative to the current directory.
    pub fn from_toml(text: &str) -> crate::Result<Case> {
        let mut case = source::parse_case(text)?;
        profile_file::read_into(&mut case, std::path::Path::new("."), None)?;
        case.validate()?;
        Ok(case)
    }

    /// The files the case refers to: (field, path as written), relative paths relative to
    /// the case file ([`case_dir`]).
    pub fn files(&self) -> Vec<(&'static str, &str)> {
        self.irregularity
            .as_ref()
            .and_then(|ir| ir.profile_file.as_deref())
            .map(|p| ("irregularity.profile_file", p))
            .into_iter()
            .collect()
    }

    /// A built-in case by name (`pantocat cases` lists them, [`BUILTIN`] holds them), parsed
    /// and validated. An unknown name is an input error that lists the built-in names.
    pub fn builtin(name: &str) -> crate::Result<Case> {
        match builtin_text(name) {
            Some(text) => Ok(load_text(name, text.to_string(), None, &[])?.case),
            None => Err(crate::Error::input(
                "case",
                format!(
                    "`{name}` is not a built-in case; the built-in cases are {}",
                    BUILTIN
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }

    /// A built-in case by name, or a file path: the case and the file's text. Overrides and
    /// provenance: see [`load`].
    pub fn load(name_or_path: &str) -> crate::Result<(Case, String)> {
        let l = load(name_or_path, None, &[])?;
        Ok((l.case, l.original))
    }

    pub fn speed_mps(&self) -> f64 {
        self.run.speed_kmh / 3.6
    }

    /// Whether the spans are listed one by one (`[[line.span]]`) rather than regular.
    pub fn spans_listed(&self) -> bool {
        !self.line.span_list.is_empty()
    }

    /// Number of spans, in either form.
    pub fn span_count(&self) -> usize {
        if self.spans_listed() {
            self.line.span_list.len()
        } else {
            self.line.spans
        }
    }

    /// The spans of the line in order, in either form (the regular span repeated).
    pub fn span_layout(&self) -> Vec<Span> {
        if self.spans_listed() {
            return self.line.span_list.clone();
        }
        let l = &self.line;
        let one = Span {
            length_m: l.span_length_m,
            dropper_positions_m: l.dropper_positions_m.clone(),
            presag_m: l.presag_m.clone(),
        };
        vec![one; l.spans]
    }

    /// Position of every support, the anchors included: `spans + 1` values from 0 (m).
    pub fn support_positions_m(&self) -> Vec<f64> {
        if !self.spans_listed() {
            let l = self.line.span_length_m;
            return (0..=self.line.spans).map(|s| s as f64 * l).collect();
        }
        let mut x = 0.0;
        let mut out = Vec::with_capacity(self.line.span_list.len() + 1);
        out.push(0.0);
        for s in &self.line.span_list {
            x += s.length_m;
            out.push(x);
        }
        out
    }

    /// The supports with a stitch wire (indices from 0 at the first anchor, increasing): the
    /// listed ones, or every interior support outside the overlaps.
    pub fn stitched_supports(&self) -> Vec<usize> {
        let Some(st) = &self.stitch_wire else {
            return Vec::new();
        };
        if st.supports.is_empty() {
            (1..self.span_count())
                .filter(|&s| self.stitchable_support(s))
                .collect()
        } else {
            let mut s = st.supports.clone();
            s.sort_unstable();
            s
        }
    }

    pub fn line_length_m(&self) -> f64 {
        if self.spans_listed() {
            self.line.span_list.iter().map(|s| s.length_m).sum()
        } else {
            self.line.spans as f64 * self.line.span_length_m
        }
    }

    /// Mean span length (m): the span length of a regular line.
    pub fn mean_span_length_m(&self) -> f64 {
        if self.spans_listed() {
            self.line_length_m() / self.span_count() as f64
        } else {
            self.line.span_length_m
        }
    }

    /// Mean distance between neighbouring droppers within a span (m), over all spans; the
    /// mean span length where no span has two droppers.
    pub fn mean_dropper_spacing_m(&self) -> f64 {
        let gaps = |d: &[f64]| -> Vec<f64> {
            let mut d = d.to_vec();
            d.sort_by(f64::total_cmp);
            d.windows(2).map(|w| w[1] - w[0]).collect()
        };
        let all: Vec<f64> = if self.spans_listed() {
            self.line
                .span_list
                .iter()
                .flat_map(|s| gaps(&s.dropper_positions_m))
                .collect()
        } else {
            gaps(&self.line.dropper_positions_m)
        };
        if all.is_empty() {
            self.mean_span_length_m()
        } else {
            all.iter().sum::<f64>() / all.len() as f64
        }
    }

    /// Elements in each span (validated to be integers).
    pub fn span_elements(&self) -> Vec<usize> {
        let h = self.line.element_length_m;
        self.span_layout()
            .iter()
            .map(|s| (s.length_m / h).round() as usize)
            .collect()
    }

    /// Elements per wire over the whole line.
    pub fn element_count(&self) -> usize {
        self.span_elements().iter().sum()
    }

    /// Contact-wire wave speed √(T/ρ) (m/s).
    pub fn wave_speed_mps(&self) -> f64 {
        (self.contact_wire.tension_n / self.contact_wire.linear_density_kg_per_m).sqrt()
    }

    /// The analysis window, resolved (m).
    pub fn analysis_window_m(&self) -> [f64; 2] {
        if let Some(w) = self.run.analysis_window_m {
            return w;
        }
        let n = self.span_count();
        let x = self.support_positions_m();
        let c = n / 2;
        if n == 0 {
            [0.0, 0.0]
        } else if n.is_multiple_of(2) {
            [x[c - 1], x[c + 1]]
        } else {
            [x[c], x[c + 1]]
        }
    }

    pub fn max_offset_m(&self) -> f64 {
        self.pantographs
            .iter()
            .map(|p| p.offset_m)
            .fold(0.0, f64::max)
    }

    /// Start of the trailing pantograph and end of the leading one (m).
    pub fn run_range_m(&self) -> [f64; 2] {
        let start = self.run.start_m.unwrap_or(0.0);
        let x = self.support_positions_m();
        // the last support before the far anchor: a single span has none (its far end is
        // the anchor, onto which no train runs), and its default run is empty
        let n = x.len().saturating_sub(1);
        let last_support = x.get(n.saturating_sub(1)).copied().unwrap_or(0.0);
        let end = self.run.end_m.unwrap_or(last_support);
        [start, end]
    }

    /// Aerodynamic uplift of one pantograph at the run speed (N).
    pub fn aerodynamic_force_n(&self, p: &Pantograph) -> f64 {
        match &p.aerodynamic {
            Some(a) => {
                let v = self.run.speed_kmh;
                a.a * v * v + a.b * v + a.c
            }
            None => 0.0,
        }
    }

    /// Number of time steps of the run: the leading pantograph goes from `start + max offset`
    /// to `end` in steps of `v·dt`, `ceil((end − start − max offset) / (v·dt))`, at least 1.
    /// The same count as `simulation::Model::steps`.
    pub fn steps(&self) -> u64 {
        let [start, end] = self.run_range_m();
        let lead0 = start + self.max_offset_m();
        let dx = self.speed_mps() * self.integration.dt_s;
        ((end - lead0) / dx - 1e-9).ceil().max(1.0) as u64
    }

    /// Checks every value for physical sense; the first problem found is returned, naming the
    /// field at fault, its value and what is allowed (and why).
    pub fn validate(&self) -> crate::Result<()> {
        validate::validate(self)
    }
}

/// The TOML text of a built-in case.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_cases_parse_and_validate() {
        for (name, text) in BUILTIN {
            let c = Case::from_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&c.name, name);
        }
    }

    /// `Case::builtin` gives the case of the built-in text (parsed and validated the same
    /// way), and an unknown name is an input error that names it and every built-in case.
    #[test]
    fn builtin_by_name() {
        for (name, text) in BUILTIN {
            let c = Case::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(c, Case::from_toml(text).unwrap(), "{name}");
        }
        let e = Case::builtin("en50319").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let m = e.to_string();
        assert!(m.contains("`en50319`"), "{m}");
        for (name, _) in BUILTIN {
            assert!(m.contains(name), "{m} lists {name}");
        }
    }

    #[test]
    fn readable_names() {
        let c = Case::from_toml(builtin_text("en50318").unwrap()).unwrap();
        assert_eq!(
            readable_name(Some(&c), "pantograph[0].stages[0].mass_kg"),
            "P1 head mass (kg)"
        );
        assert_eq!(
            readable_name(None, "pantograph[0].stages[1].damping_ns_per_m"),
            "P1 stage 2 damping (N s/m)"
        );
        assert_eq!(
            readable_name(Some(&c), "pantograph[0].static_force_n"),
            "P1 static force (N)"
        );
        assert_eq!(
            readable_name(Some(&c), "contact_wire.tension_n"),
            "contact wire tension (N)"
        );
        assert_eq!(
            readable_name(Some(&c), "droppers.stiffness_n_per_m"),
            "dropper stiffness (N/m)"
        );
        assert_eq!(
            readable_name(Some(&c), "line.element_length_m"),
            "element length (m)"
        );
        assert_eq!(readable_name(Some(&c), "integration.dt_s"), "dt (s)");
    }

    #[test]
    fn units_from_suffixes() {
        assert_eq!(unit_of("linear_density_kg_per_m"), "kg/m");
        assert_eq!(unit_of("stiffness_n_per_m"), "N/m");
        assert_eq!(unit_of("tension_n"), "N");
        assert_eq!(unit_of("dt_s"), "s");
        assert_eq!(unit_of("coefficient_ns_per_m2"), "N s/m²");
    }

    #[test]
    fn provenance_reads_comments_of_nested_tables() {
        let src = "[line]\nspans = 3 # three\n[[pantograph]]\nname = \"a\"\n[[pantograph.stages]]\nmass_kg = 1 # head\n[[pantograph.stages]]\nmass_kg = 2 # frame\n";
        let p = provenance(src);
        assert_eq!(p["line.spans"], "three");
        assert_eq!(p["pantograph[0].stages[0].mass_kg"], "head");
        assert_eq!(p["pantograph[0].stages[1].mass_kg"], "frame");
    }
}
