//! Case files: the TOML description of one line, its pantographs and the run, with the
//! validation that turns bad input into one clear message (field, value, what is allowed).
//!
//! Units are SI throughout, except `run.speed_kmh` and the aerodynamic-uplift law, whose speed
//! is in km/h as railway engineers quote it; both are converted at this boundary.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Built-in cases, usable by name.
pub const BUILTIN: &[(&str, &str)] = &[
    ("en50318", include_str!("../assets/cases/en50318.toml")),
    (
        "zhou-zhang-2011",
        include_str!("../assets/cases/zhou-zhang-2011.toml"),
    ),
    (
        "benchmark-55m",
        include_str!("../assets/cases/benchmark-55m.toml"),
    ),
];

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
}

/// Geometry of the line: equal spans between supports, anchored at both ends.
#[derive(Deserialize, Serialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Line {
    pub spans: usize,
    pub span_length_m: f64,
    /// System height: messenger above contact wire at a support (m).
    pub encumbrance_m: f64,
    /// Contact-wire height at the supports above rail level (m); sets the display only.
    pub contact_wire_height_m: f64,
    /// Finite-element length (m); must divide the span and land on every dropper.
    pub element_length_m: f64,
    /// Dropper positions from the start of each span (m).
    pub dropper_positions_m: Vec<f64>,
    /// Designed contact-wire sag at each dropper, positive downwards (m); empty = none.
    #[serde(default)]
    pub presag_m: Vec<f64>,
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
    #[serde(default)]
    pub analysis_window_m: Option<[f64; 2]>,
    /// Low-pass cut-off for the contact-force statistics (Hz), EN 50317: 20 Hz.
    #[serde(default = "default_cutoff")]
    pub filter_cutoff_hz: f64,
}

fn default_cutoff() -> f64 {
    20.0
}

/// A bad input: which field, what value, what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    pub field: String,
    pub message: String,
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for CaseError {}

fn err(field: impl Into<String>, message: impl Into<String>) -> CaseError {
    CaseError {
        field: field.into(),
        message: message.into(),
    }
}

impl Case {
    /// Parses and validates a case from TOML text.
    pub fn from_toml(text: &str) -> Result<Case, CaseError> {
        let case: Case = toml::from_str(text).map_err(|e| CaseError {
            field: String::new(),
            message: format!("malformed case file: {}", e.to_string().trim_end()),
        })?;
        case.validate()?;
        Ok(case)
    }

    /// A built-in case by name, or a file path.
    pub fn load(name_or_path: &str) -> Result<(Case, String), CaseError> {
        let text = match builtin_text(name_or_path) {
            Some(t) => t.to_string(),
            None => std::fs::read_to_string(name_or_path).map_err(|e| {
                err(
                    "",
                    format!(
                        "`{name_or_path}` is neither a built-in case ({}) nor a readable file: {e}",
                        BUILTIN
                            .iter()
                            .map(|(n, _)| *n)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?,
        };
        Ok((Case::from_toml(&text)?, text))
    }

    pub fn speed_mps(&self) -> f64 {
        self.run.speed_kmh / 3.6
    }

    pub fn line_length_m(&self) -> f64 {
        self.line.spans as f64 * self.line.span_length_m
    }

    /// Elements per span (validated to be an integer).
    pub fn elements_per_span(&self) -> usize {
        (self.line.span_length_m / self.line.element_length_m).round() as usize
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
        let n = self.line.spans;
        let l = self.line.span_length_m;
        if n.is_multiple_of(2) {
            let c = n / 2;
            [(c - 1) as f64 * l, (c + 1) as f64 * l]
        } else {
            let c = n / 2;
            [c as f64 * l, (c + 1) as f64 * l]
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
        let last_support = (self.line.spans.max(2) - 1) as f64 * self.line.span_length_m;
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

    /// Checks every value for physical sense; the first problem found is returned.
    pub fn validate(&self) -> Result<(), CaseError> {
        let positive = |field: &str, v: f64| -> Result<(), CaseError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(field, format!("{v} is not allowed: must be > 0")))
            }
        };
        let non_negative = |field: &str, v: f64| -> Result<(), CaseError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(err(field, format!("{v} is not allowed: must be ≥ 0")))
            }
        };
        let l = &self.line;
        if l.spans < 1 || l.spans > 200 {
            return Err(err(
                "line.spans",
                format!("{} is not allowed: must be in 1..=200", l.spans),
            ));
        }
        positive("line.span_length_m", l.span_length_m)?;
        positive("line.encumbrance_m", l.encumbrance_m)?;
        positive("line.contact_wire_height_m", l.contact_wire_height_m)?;
        positive("line.element_length_m", l.element_length_m)?;
        let ratio = l.span_length_m / l.element_length_m;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) || ratio.round() < 2.0 {
            return Err(err(
                "line.element_length_m",
                format!(
                    "{} does not fit the span of {} m: the span must be a whole number (≥ 2) of elements",
                    l.element_length_m, l.span_length_m
                ),
            ));
        }
        let total_elements = ratio.round() as usize * l.spans;
        if total_elements > 200_000 {
            return Err(err(
                "line.element_length_m",
                format!(
                    "{} gives {total_elements} elements per wire: at most 200000 are allowed",
                    l.element_length_m
                ),
            ));
        }
        if l.dropper_positions_m.is_empty() {
            return Err(err(
                "line.dropper_positions_m",
                "is empty: a catenary needs at least one dropper per span",
            ));
        }
        let mut prev = 0.0;
        for (i, &d) in l.dropper_positions_m.iter().enumerate() {
            let field = format!("line.dropper_positions_m[{i}]");
            if !(d.is_finite() && d > 0.0 && d < l.span_length_m) {
                return Err(err(
                    field,
                    format!(
                        "{d} m is outside its span: must be strictly between 0 and {} m",
                        l.span_length_m
                    ),
                ));
            }
            if d <= prev && i > 0 {
                return Err(err(
                    field,
                    format!("{d} m: dropper positions must increase (previous {prev} m)"),
                ));
            }
            let k = d / l.element_length_m;
            if (k - k.round()).abs() > 1e-6 * k.max(1.0) {
                return Err(err(
                    field,
                    format!(
                        "{d} m is not on a node of the {} m mesh: choose an element length that divides every dropper position",
                        l.element_length_m
                    ),
                ));
            }
            prev = d;
        }
        if !l.presag_m.is_empty() {
            if l.presag_m.len() != l.dropper_positions_m.len() {
                return Err(err(
                    "line.presag_m",
                    format!(
                        "has {} values: must have one per dropper ({}) or be empty",
                        l.presag_m.len(),
                        l.dropper_positions_m.len()
                    ),
                ));
            }
            for (i, &s) in l.presag_m.iter().enumerate() {
                if !(s.is_finite() && s.abs() < 0.5 * l.encumbrance_m) {
                    return Err(err(
                        format!("line.presag_m[{i}]"),
                        format!(
                            "{s} m is not allowed: |sag| must be below half the encumbrance ({} m)",
                            0.5 * l.encumbrance_m
                        ),
                    ));
                }
            }
        }
        for (name, w) in [
            ("contact_wire", &self.contact_wire),
            ("messenger_wire", &self.messenger_wire),
        ] {
            positive(
                &format!("{name}.linear_density_kg_per_m"),
                w.linear_density_kg_per_m,
            )?;
            positive(
                &format!("{name}.bending_stiffness_nm2"),
                w.bending_stiffness_nm2,
            )?;
            positive(&format!("{name}.tension_n"), w.tension_n)?;
            positive(&format!("{name}.cross_section_m2"), w.cross_section_m2)?;
        }
        positive(
            "droppers.stiffness_n_per_m",
            self.droppers.stiffness_n_per_m,
        )?;
        non_negative(
            "droppers.linear_density_kg_per_m",
            self.droppers.linear_density_kg_per_m,
        )?;
        non_negative(
            "droppers.messenger_clamp_mass_kg",
            self.droppers.messenger_clamp_mass_kg,
        )?;
        non_negative(
            "droppers.contact_clamp_mass_kg",
            self.droppers.contact_clamp_mass_kg,
        )?;
        positive(
            "supports.messenger_stiffness_n_per_m",
            self.supports.messenger_stiffness_n_per_m,
        )?;
        non_negative(
            "supports.messenger_mass_kg",
            self.supports.messenger_mass_kg,
        )?;
        positive(
            "supports.steady_arm_stiffness_n_per_m",
            self.supports.steady_arm_stiffness_n_per_m,
        )?;
        non_negative(
            "supports.steady_arm_mass_kg",
            self.supports.steady_arm_mass_kg,
        )?;
        match self.damping {
            Damping::Rayleigh {
                alpha_per_s,
                beta_s,
            } => {
                non_negative("damping.alpha_per_s", alpha_per_s)?;
                non_negative("damping.beta_s", beta_s)?;
            }
            Damping::Distributed {
                coefficient_ns_per_m2,
                beta_s,
            } => {
                non_negative("damping.coefficient_ns_per_m2", coefficient_ns_per_m2)?;
                non_negative("damping.beta_s", beta_s)?;
            }
        }
        if self.pantographs.is_empty() || self.pantographs.len() > crate::frames::MAX_PANTOGRAPHS {
            return Err(err(
                "pantograph",
                format!(
                    "{} pantographs: must be 1..={}",
                    self.pantographs.len(),
                    crate::frames::MAX_PANTOGRAPHS
                ),
            ));
        }
        for (p, pan) in self.pantographs.iter().enumerate() {
            let f = |s: &str| format!("pantograph[{p}].{s}");
            non_negative(&f("offset_m"), pan.offset_m)?;
            positive(&f("static_force_n"), pan.static_force_n)?;
            if pan.stages.is_empty() || pan.stages.len() > crate::frames::MAX_STAGES {
                return Err(err(
                    f("stages"),
                    format!(
                        "{} stages: must be 1..={}",
                        pan.stages.len(),
                        crate::frames::MAX_STAGES
                    ),
                ));
            }
            for (s, st) in pan.stages.iter().enumerate() {
                positive(&f(&format!("stages[{s}].mass_kg")), st.mass_kg)?;
                if s + 1 < pan.stages.len() {
                    positive(
                        &f(&format!("stages[{s}].stiffness_n_per_m")),
                        st.stiffness_n_per_m,
                    )?;
                } else {
                    non_negative(
                        &f(&format!("stages[{s}].stiffness_n_per_m")),
                        st.stiffness_n_per_m,
                    )?;
                }
                non_negative(
                    &f(&format!("stages[{s}].damping_ns_per_m")),
                    st.damping_ns_per_m,
                )?;
            }
            if let Some(a) = &pan.aerodynamic
                && (a.stage < 1 || a.stage > pan.stages.len())
            {
                return Err(err(
                    f("aerodynamic.stage"),
                    format!(
                        "{} is not allowed: must be a stage number 1..={} (1 = head)",
                        a.stage,
                        pan.stages.len()
                    ),
                ));
            }
            let p0 = pan.static_force_n + self.aerodynamic_force_n(pan);
            if p0 <= 0.0 {
                return Err(err(
                    f("aerodynamic"),
                    format!(
                        "static plus aerodynamic uplift is {p0:.1} N at {} km/h: must be > 0",
                        self.run.speed_kmh
                    ),
                ));
            }
        }
        positive("contact.stiffness_n_per_m", self.contact.stiffness_n_per_m)?;
        let it = &self.integration;
        positive("integration.dt_s", it.dt_s)?;
        match it.scheme {
            Scheme::Newmark => {
                if !(it.newmark_gamma >= 0.5 && it.newmark_gamma <= 1.0) {
                    return Err(err(
                        "integration.newmark_gamma",
                        format!("{} is not allowed: must be in [0.5, 1]", it.newmark_gamma),
                    ));
                }
                let min_beta = 0.25 * (0.5 + it.newmark_gamma).powi(2);
                if !(it.newmark_beta >= min_beta - 1e-12 && it.newmark_beta <= 0.5) {
                    return Err(err(
                        "integration.newmark_beta",
                        format!(
                            "{} is not allowed: unconditional stability needs {min_beta:.4} ≤ β ≤ 0.5 for γ = {}",
                            it.newmark_beta, it.newmark_gamma
                        ),
                    ));
                }
            }
            Scheme::Hht => {
                if !(it.hht_alpha >= -1.0 / 3.0 && it.hht_alpha <= 0.0) {
                    return Err(err(
                        "integration.hht_alpha",
                        format!("{} is not allowed: must be in [-1/3, 0]", it.hht_alpha),
                    ));
                }
            }
        }
        let r = &self.run;
        positive("run.speed_kmh", r.speed_kmh)?;
        let c = self.wave_speed_mps();
        if self.speed_mps() >= c {
            return Err(err(
                "run.speed_kmh",
                format!(
                    "{} km/h is not allowed: must be below the contact-wire wave speed √(T/ρ) = {:.1} km/h",
                    r.speed_kmh,
                    c * 3.6
                ),
            ));
        }
        // The contact point must not skip elements, and the contact oscillator (head mass on
        // the contact spring) needs at least 20 steps per period.
        let h = l.element_length_m;
        let step_m = self.speed_mps() * it.dt_s;
        if step_m > h {
            return Err(err(
                "integration.dt_s",
                format!(
                    "{} s is too coarse for the contact: the head moves {step_m:.3} m per step at {} km/h, more than one element ({h} m); use dt ≤ {:.2e} s",
                    it.dt_s,
                    r.speed_kmh,
                    h / self.speed_mps()
                ),
            ));
        }
        for pan in &self.pantographs {
            let m1 = pan.stages[0].mass_kg;
            let period = 2.0 * std::f64::consts::PI * (m1 / self.contact.stiffness_n_per_m).sqrt();
            if it.dt_s > period / 20.0 {
                return Err(err(
                    "integration.dt_s",
                    format!(
                        "{} s is too coarse for the contact: the head on the contact spring oscillates with period {period:.4} s; use dt ≤ {:.2e} s (20 steps a period)",
                        it.dt_s,
                        period / 20.0
                    ),
                ));
            }
        }
        let len = self.line_length_m();
        let [start, end] = self.run_range_m();
        if !(start >= 0.0 && start < len) {
            return Err(err(
                "run.start_m",
                format!("{start} m is not allowed: must be in [0, {len}) m"),
            ));
        }
        if !(end > start + self.max_offset_m() && end <= len) {
            return Err(err(
                "run.end_m",
                format!(
                    "{end} m is not allowed: must be in ({}, {len}] m (after the start plus the pantograph spacing)",
                    start + self.max_offset_m()
                ),
            ));
        }
        let [a, b] = self.analysis_window_m();
        if !(a >= 0.0 && b > a && b <= len) {
            return Err(err(
                "run.analysis_window_m",
                format!("[{a}, {b}] m is not allowed: must satisfy 0 ≤ a < b ≤ {len} m"),
            ));
        }
        positive("run.filter_cutoff_hz", r.filter_cutoff_hz)?;
        let nyquist = 0.5 / it.dt_s;
        if r.filter_cutoff_hz >= 0.5 * nyquist {
            return Err(err(
                "run.filter_cutoff_hz",
                format!(
                    "{} Hz is not allowed: must be below half the Nyquist frequency ({:.0} Hz)",
                    r.filter_cutoff_hz,
                    0.5 * nyquist
                ),
            ));
        }
        Ok(())
    }
}

/// The TOML text of a built-in case.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The unit of a field, read from its name's suffix.
pub fn unit_of(key: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_kg_per_m", "kg/m"),
        ("_n_per_m", "N/m"),
        ("_ns_per_m2", "N s/m²"),
        ("_ns_per_m", "N s/m"),
        ("_nm2", "N m²"),
        ("_m2", "m²"),
        ("_kmh", "km/h"),
        ("_per_s", "1/s"),
        ("_hz", "Hz"),
        ("_kg", "kg"),
        ("_n", "N"),
        ("_s", "s"),
        ("_m", "m"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map(|(_, u)| *u)
        .unwrap_or("")
}

/// Comments beside values in the TOML source, keyed by dotted path (`[[x]]` tables get an
/// index: `pantograph[0].stages[1].mass_kg`). This is how provenance travels from the case
/// file to `pantocat show` and the recording.
pub fn provenance(source: &str) -> std::collections::HashMap<String, String> {
    use std::collections::HashMap;
    let mut out = HashMap::new();
    let mut table = String::new();
    let mut counts: HashMap<String, usize> = HashMap::new();
    for line in source.lines() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[") {
            let name = h.split("]]").next().unwrap_or("").trim().to_string();
            // `[[pantograph.stages]]` is indexed within the current pantograph.
            let parts: Vec<&str> = name.split('.').collect();
            let mut path = String::new();
            for (i, p) in parts.iter().enumerate() {
                if i > 0 {
                    path.push('.');
                }
                path.push_str(p);
                if i + 1 == parts.len() {
                    let key = path.clone();
                    let c = counts.entry(key).or_insert(0);
                    path = format!("{path}[{}]", *c);
                    *c += 1;
                    // reset nested counters
                    let prefix = format!("{}.", name);
                    counts.retain(|k, _| !k.starts_with(&prefix));
                } else {
                    let c = counts.get(&path.clone()).copied().unwrap_or(1);
                    path = format!("{path}[{}]", c.saturating_sub(1));
                }
            }
            table = path;
            continue;
        }
        if let Some(h) = t.strip_prefix('[') {
            table = h.split(']').next().unwrap_or("").trim().to_string();
            continue;
        }
        if t.starts_with('#') || !t.contains('=') {
            continue;
        }
        let key = t.split('=').next().unwrap_or("").trim();
        if let Some(pos) = comment_start(t) {
            let comment = t[pos + 1..].trim().to_string();
            let path = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            out.insert(path, comment);
        }
    }
    out
}

/// Byte index of a `#` that starts a comment (not inside a string).
fn comment_start(line: &str) -> Option<usize> {
    let mut in_str = false;
    for (i, ch) in line.char_indices() {
        match ch {
            '"' => in_str = !in_str,
            '#' if !in_str => return Some(i),
            _ => {}
        }
    }
    None
}

/// The resolved case as text: every value with its unit and its provenance comment.
pub fn describe(case: &Case, source: &str) -> String {
    let prov = provenance(source);
    let value = toml::Value::try_from(case).expect("a case serialises to TOML");
    let mut out = String::new();
    out.push_str(&format!("case {}\n", case.name));
    if !case.description.is_empty() {
        out.push_str(&format!("  {}\n", case.description));
    }
    walk(&value, "", &prov, &mut out);
    let [a, b] = case.analysis_window_m();
    let [s, e] = case.run_range_m();
    out.push_str("derived\n");
    out.push_str(&format!(
        "  line length                 {:>12} m\n",
        fmt_num(case.line_length_m())
    ));
    out.push_str(&format!(
        "  elements per wire           {:>12}\n",
        case.elements_per_span() * case.line.spans
    ));
    out.push_str(&format!(
        "  wave speed √(T/ρ)           {:>12.1} km/h ({:.1} m/s)\n",
        case.wave_speed_mps() * 3.6,
        case.wave_speed_mps()
    ));
    out.push_str(&format!(
        "  speed / wave speed          {:>12.3}\n",
        case.speed_mps() / case.wave_speed_mps()
    ));
    out.push_str(&format!("  run                         {s} m → {e} m\n"));
    out.push_str(&format!("  analysis window             {a} m → {b} m\n"));
    for p in &case.pantographs {
        out.push_str(&format!(
            "  {}: static + aerodynamic uplift {:.2} N\n",
            p.name,
            p.static_force_n + case.aerodynamic_force_n(p)
        ));
    }
    out
}

fn fmt_num(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn walk(
    v: &toml::Value,
    path: &str,
    prov: &std::collections::HashMap<String, String>,
    out: &mut String,
) {
    match v {
        toml::Value::Table(t) => {
            // scalars first, then sub-tables, as a reader expects
            for (k, x) in t.iter().filter(|(_, x)| !is_nested(x)) {
                let p = join(path, k);
                leaf(&p, k, x, prov, out);
            }
            for (k, x) in t.iter().filter(|(_, x)| is_nested(x)) {
                let p = join(path, k);
                match x {
                    toml::Value::Array(a) => {
                        for (i, e) in a.iter().enumerate() {
                            let pi = format!("{p}[{i}]");
                            out.push_str(&format!("[{pi}]\n"));
                            walk(e, &pi, prov, out);
                        }
                    }
                    _ => {
                        out.push_str(&format!("[{p}]\n"));
                        walk(x, &p, prov, out);
                    }
                }
            }
        }
        _ => leaf(path, path, v, prov, out),
    }
}

fn is_nested(v: &toml::Value) -> bool {
    match v {
        toml::Value::Table(_) => true,
        toml::Value::Array(a) => a.first().is_some_and(|e| e.is_table()),
        _ => false,
    }
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}.{b}")
    }
}

fn leaf(
    path: &str,
    key: &str,
    v: &toml::Value,
    prov: &std::collections::HashMap<String, String>,
    out: &mut String,
) {
    let text = match v {
        toml::Value::Float(f) => fmt_num(*f),
        toml::Value::Array(a) => {
            let items: Vec<String> = a
                .iter()
                .map(|e| match e {
                    toml::Value::Float(f) => fmt_num(*f),
                    other => other.to_string(),
                })
                .collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    };
    let unit = unit_of(key);
    let mut line = format!("  {key:<28}{text:>12} {unit}");
    if let Some(c) = prov.get(path) {
        line.push_str(&format!("   # {c}"));
    }
    out.push_str(&line);
    out.push('\n');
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
