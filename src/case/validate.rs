//! Validation of a case: one function per section, then the rules that tie fields together
//! (time step against mesh and contact, run range, step count, analysis window, filter).
//!
//! Every number has a physical range, not only a sign: finite but absurd values (1e308 kg)
//! would pass a sign check and then break the solver. The ranges are generous (real lines
//! pass with a wide margin) and each message says the value, the range and why, and names
//! the field at fault.

use super::{Case, Damping, Scheme, Wire};
use crate::{Error, Result};

mod irregularity;
mod line;
mod run;
mod sections;
mod stitch;
use run::{filter, run_range, speed, step_count, time_step, window};

/// A number for a message: scientific notation when very large or very small (the crate's
/// one number formatter, [`crate::quote::num`]).
pub use crate::quote::num as fmt_num;

fn err(field: impl Into<String>, message: impl Into<String>) -> Error {
    Error::input(field, message)
}

fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        fmt_num(v)
    } else {
        format!("{} {unit}", fmt_num(v))
    }
}

/// `v` in the closed range `[lo, hi]`.
fn range(field: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        return Ok(());
    }
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(err(
        field,
        format!(
            "{} is not allowed: must be in [{}, {}]{unit} ({why})",
            fmt_num(v),
            fmt_num(lo),
            fmt_num(hi)
        ),
    ))
}

/// `v` in `(0, hi]`.
fn positive(field: &str, v: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= hi {
        return Ok(());
    }
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(err(
        field,
        format!(
            "{} is not allowed: must be in (0, {}]{unit} ({why})",
            fmt_num(v),
            fmt_num(hi)
        ),
    ))
}

/// Smallest number of samples in the analysis window: the zero-phase filter of order
/// `FILTER_ORDER` needs more than `3·2·order` samples (its padding) to run at all.
pub const MIN_WINDOW_SAMPLES: usize = 3 * 2 * crate::case::FILTER_ORDER + 1;

/// Checks a case; the first problem found is returned.
pub fn validate(c: &Case) -> Result<()> {
    line::line(c)?;
    sections::sections(c)?;
    wire("contact_wire", &c.contact_wire)?;
    wire("messenger_wire", &c.messenger_wire)?;
    stitch::stitch_wire(c)?;
    droppers(c)?;
    supports(c)?;
    damping(c)?;
    pantographs(c)?;
    range(
        "contact.stiffness_n_per_m",
        c.contact.stiffness_n_per_m,
        1e3,
        1e7,
        "N/m",
        "the penalty stiffness of contact strip and wire is 1e4–2e5 N/m in the literature",
    )?;
    integration(c)?;
    speed(c)?;
    time_step(c)?;
    run_range(c)?;
    step_count(c)?;
    window(c)?;
    filter(c)?;
    irregularity::irregularity(c)
}

pub(super) fn wire(name: &str, w: &Wire) -> Result<()> {
    let f = |s: &str| format!("{name}.{s}");
    range(
        &f("linear_density_kg_per_m"),
        w.linear_density_kg_per_m,
        0.1,
        5.0,
        "kg/m",
        "copper and bronze wires of 10–500 mm² weigh 0.1–4.5 kg/m",
    )?;
    positive(
        &f("bending_stiffness_nm2"),
        w.bending_stiffness_nm2,
        5e3,
        "N m²",
        "real wires have 100–200 N m²; a solid copper rod of 500 mm² has about 2400 N m²",
    )?;
    range(
        &f("tension_n"),
        w.tension_n,
        1e3,
        1e5,
        "N",
        "overhead-line wires are tensioned to 7–40 kN",
    )?;
    range(
        &f("cross_section_m2"),
        w.cross_section_m2,
        1e-5,
        1e-3,
        "m²",
        "contact and messenger wires are 50–200 mm²; 10–1000 mm² are accepted",
    )?;
    let density = w.linear_density_kg_per_m / w.cross_section_m2;
    if !(1e3..=2.5e4).contains(&density) {
        return Err(err(
            f("cross_section_m2"),
            format!(
                "{} m² is not allowed with {} kg/m: the wire's material would have a density of {} kg/m³, outside [1000, 25000] (metals are 2700 (aluminium) to 8900 (copper) kg/m³)",
                fmt_num(w.cross_section_m2),
                fmt_num(w.linear_density_kg_per_m),
                fmt_num(density.round())
            ),
        ));
    }
    if let Some(d) = w.strand_diameter_m {
        // √(4A/π): the diameter of a solid round wire of the same section
        let d_eq = (4.0 * w.cross_section_m2 / std::f64::consts::PI).sqrt();
        let d_max = d_eq / 7f64.sqrt();
        if !(d.is_finite() && d >= 1e-4 && d <= d_max) {
            return Err(err(
                f("strand_diameter_m"),
                format!(
                    "{} m is not allowed: must be in [1e-4, {}] m (a stranded wire has at least 7 strands, so a strand is at most √(4A/π)/√7 of the equivalent diameter {} m; use no strand_diameter_m for a solid wire)",
                    fmt_num(d),
                    fmt_num(d_max),
                    fmt_num(d_eq)
                ),
            ));
        }
    }
    Ok(())
}

fn droppers(c: &Case) -> Result<()> {
    let d = &c.droppers;
    range(
        "droppers.stiffness_n_per_m",
        d.stiffness_n_per_m,
        1e2,
        1e8,
        "N/m",
        "a bronze dropper of 10–25 mm², 0.2–3 m long, has EA/L ≈ 1e5–1e7 N/m",
    )?;
    range(
        "droppers.linear_density_kg_per_m",
        d.linear_density_kg_per_m,
        0.0,
        1.0,
        "kg/m",
        "dropper wires weigh 0.05–0.2 kg/m",
    )?;
    for (f, v) in [
        (
            "droppers.messenger_clamp_mass_kg",
            d.messenger_clamp_mass_kg,
        ),
        ("droppers.contact_clamp_mass_kg", d.contact_clamp_mass_kg),
    ] {
        range(f, v, 0.0, 5.0, "kg", "dropper clamps weigh 0.1–0.5 kg")?;
    }
    Ok(())
}

fn supports(c: &Case) -> Result<()> {
    let s = &c.supports;
    range(
        "supports.messenger_stiffness_n_per_m",
        s.messenger_stiffness_n_per_m,
        1e2,
        1e9,
        "N/m",
        "cantilevers hold the messenger with 1e4–1e7 N/m",
    )?;
    range(
        "supports.messenger_mass_kg",
        s.messenger_mass_kg,
        0.0,
        100.0,
        "kg",
        "the part of a cantilever moving with the messenger is 0–20 kg",
    )?;
    range(
        "supports.steady_arm_stiffness_n_per_m",
        s.steady_arm_stiffness_n_per_m,
        1.0,
        1e8,
        "N/m",
        "steady arms hold the contact wire with 1e2–1e5 N/m",
    )?;
    range(
        "supports.steady_arm_mass_kg",
        s.steady_arm_mass_kg,
        0.0,
        50.0,
        "kg",
        "steady arms weigh 0.5–5 kg at the wire",
    )?;
    match s.steady_arm_uplift_space_m {
        Some(v) => range(
            "supports.steady_arm_uplift_space_m",
            v,
            0.005,
            2.0,
            "m",
            "the free space designed above a steady arm is some 0.1–0.5 m",
        ),
        None => Ok(()),
    }
}

fn damping(c: &Case) -> Result<()> {
    const BETA_WHY: &str = "ζ = β·ω/2: above 0.01 s every mode above 32 Hz would be critically damped, next to the 20 Hz band of the statistics";
    match c.damping {
        Damping::Rayleigh {
            alpha_per_s,
            beta_s,
        } => {
            range(
                "damping.alpha_per_s",
                alpha_per_s,
                0.0,
                100.0,
                "1/s",
                "a mass-proportional damping above ~100/s would overdamp every mode of the line",
            )?;
            range("damping.beta_s", beta_s, 0.0, 0.01, "s", BETA_WHY)
        }
        Damping::Distributed {
            coefficient_ns_per_m2,
            beta_s,
        } => {
            range(
                "damping.coefficient_ns_per_m2",
                coefficient_ns_per_m2,
                0.0,
                100.0,
                "N s/m²",
                "c/ρ acts as a mass-proportional damping; above ~100 N s/m² it would overdamp every mode of the line",
            )?;
            range("damping.beta_s", beta_s, 0.0, 0.01, "s", BETA_WHY)
        }
    }
}

fn pantographs(c: &Case) -> Result<()> {
    use crate::case::{MAX_PANTOGRAPHS, MAX_STAGES};
    if c.pantographs.is_empty() || c.pantographs.len() > MAX_PANTOGRAPHS {
        return Err(err(
            "pantograph",
            format!(
                "{} pantographs: must be 1..={MAX_PANTOGRAPHS}",
                c.pantographs.len()
            ),
        ));
    }
    for (p, pan) in c.pantographs.iter().enumerate() {
        let f = |s: &str| format!("pantograph[{p}].{s}");
        range(
            &f("offset_m"),
            pan.offset_m,
            0.0,
            1000.0,
            "m",
            "the distance behind the leading pantograph; trains are at most about 400 m long",
        )?;
        positive(
            &f("static_force_n"),
            pan.static_force_n,
            1e3,
            "N",
            "pantographs press with 50–150 N static",
        )?;
        if pan.stages.is_empty() || pan.stages.len() > MAX_STAGES {
            return Err(err(
                f("stages"),
                format!("{} stages: must be 1..={MAX_STAGES}", pan.stages.len()),
            ));
        }
        for (s, st) in pan.stages.iter().enumerate() {
            stage(&f(&format!("stages[{s}]")), st, s + 1 == pan.stages.len())?;
        }
        if let Some(a) = &pan.aerodynamic {
            aerodynamic(c, pan, a, &f("aerodynamic"))?;
        }
        let p0 = pan.static_force_n + c.aerodynamic_force_n(pan);
        if p0 <= 0.0 {
            return Err(err(
                f("aerodynamic"),
                format!(
                    "static plus aerodynamic uplift is {p0:.1} N at {} km/h: must be > 0 (the pantograph would leave the wire at rest)",
                    fmt_num(c.run.speed_kmh)
                ),
            ));
        }
    }
    Ok(())
}

/// One stage of a pantograph (`at`: its path, `pantograph[p].stages[s]`); the last one
/// (`last`) may have no ground spring.
fn stage(at: &str, st: &crate::case::Stage, last: bool) -> Result<()> {
    let g = |k: &str| format!("{at}.{k}");
    positive(
        &g("mass_kg"),
        st.mass_kg,
        200.0,
        "kg",
        "a pantograph head weighs 5–10 kg, a frame 5–30 kg",
    )?;
    const K_WHY: &str = "pantograph suspensions are 0.1–2e4 N/m";
    if !last {
        // the stages above the last are held only by their springs
        positive(
            &g("stiffness_n_per_m"),
            st.stiffness_n_per_m,
            1e6,
            "N/m",
            K_WHY,
        )?;
    } else {
        range(
            &g("stiffness_n_per_m"),
            st.stiffness_n_per_m,
            0.0,
            1e6,
            "N/m",
            K_WHY,
        )?;
    }
    range(
        &g("damping_ns_per_m"),
        st.damping_ns_per_m,
        0.0,
        1e4,
        "N s/m",
        "pantograph dampers are 0–200 N s/m",
    )?;
    Ok(())
}

/// A pantograph's aerodynamic uplift (`at`: its path, `pantograph[p].aerodynamic`): on one
/// of its stages, finite coefficients, a finite uplift at the run's speed.
fn aerodynamic(
    c: &Case,
    pan: &crate::case::Pantograph,
    a: &crate::case::Aerodynamic,
    at: &str,
) -> Result<()> {
    if a.stage < 1 || a.stage > pan.stages.len() {
        return Err(err(
            format!("{at}.stage"),
            format!(
                "{} is not allowed: must be a stage number 1..={} (1 = head)",
                a.stage,
                pan.stages.len()
            ),
        ));
    }
    for (k, v) in [("a", a.a), ("b", a.b), ("c", a.c)] {
        if !v.is_finite() {
            return Err(err(
                format!("{at}.{k}"),
                format!("{} is not allowed: must be a finite number", fmt_num(v)),
            ));
        }
    }
    let fa = c.aerodynamic_force_n(pan);
    if !fa.is_finite() || fa.abs() > 1e6 {
        return Err(err(
            at,
            format!(
                "the uplift a·v² + b·v + c is {} N at {} km/h: must be within ±1e6 N (real aerodynamic uplift is below 100 N; up to 1 MN is accepted for runaway studies)",
                fmt_num(fa),
                fmt_num(c.run.speed_kmh)
            ),
        ));
    }
    Ok(())
}

fn integration(c: &Case) -> Result<()> {
    let it = &c.integration;
    range(
        "integration.dt_s",
        it.dt_s,
        1e-7,
        1e-2,
        "s",
        "dynamic catenary studies use 0.1–2 ms",
    )?;
    match it.scheme {
        Scheme::Newmark => {
            range(
                "integration.newmark_gamma",
                it.newmark_gamma,
                0.5,
                1.0,
                "",
                "γ < 0.5 amplifies, γ > 1 is not a Newmark scheme",
            )?;
            let min_beta = 0.25 * (0.5 + it.newmark_gamma).powi(2);
            if !(it.newmark_beta >= min_beta - 1e-12 && it.newmark_beta <= 0.5) {
                return Err(err(
                    "integration.newmark_beta",
                    format!(
                        "{} is not allowed: unconditional stability needs {min_beta:.4} ≤ β ≤ 0.5 for γ = {}",
                        fmt_num(it.newmark_beta),
                        fmt_num(it.newmark_gamma)
                    ),
                ));
            }
        }
        Scheme::Hht => {
            range(
                "integration.hht_alpha",
                it.hht_alpha,
                -1.0 / 3.0,
                0.0,
                "",
                "HHT-α is unconditionally stable and second-order for -1/3 ≤ α ≤ 0",
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_switch_to_scientific_notation() {
        assert_eq!(fmt_num(1e308), "1e308");
        assert_eq!(fmt_num(1e-9), "1e-9");
        assert_eq!(fmt_num(0.0005), "5e-4");
        assert_eq!(fmt_num(0.0028), "0.0028");
        assert_eq!(fmt_num(-1.0), "-1");
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(f64::NAN), "NaN");
    }

    #[test]
    fn range_message_names_value_range_and_reason() {
        let e = range("x.y_m", 1e308, 0.0, 100.0, "m", "why").unwrap_err();
        assert_eq!(
            e.to_string(),
            "`x.y_m`: 1e308 is not allowed: must be in [0, 100] m (why)"
        );
        assert!(range("x", 100.0, 0.0, 100.0, "", "").is_ok());
        assert!(positive("x", 0.0, 1.0, "", "").is_err());
    }
}
