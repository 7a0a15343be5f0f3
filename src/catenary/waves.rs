//! The line-design figures of wave propagation, computed from the wires' tensions and
//! densities before any simulation, and the line figures of a case (these and the
//! elasticity summary) as `show`, `run`'s report and JSON (`line_figures`), `sweep` and
//! `assess` give them.
//!
//! A transverse wave runs along a tensioned wire at `c = √(T/ρ)`. A pantograph at speed `v`
//! meets the waves it sends ahead compressed and those behind stretched: the Doppler factor
//! `α = (c − v)/(c + v)` falls to 0 as `v → c`. Where a dropper joins the contact wire to
//! the messenger, a wave in the contact wire is partly reflected, by the reflection factor
//! `r = Z_cw / (Z_cw + Z_mw)` with the wave impedance `Z = √(T·ρ)` of each wire; the
//! reflected wave comes back to the pantograph amplified by `γ = r/α` (the amplification
//! factor). These are the factors of the catenary design literature (Kiessling, Puschmann,
//! Schmieder, Schneider, *Contact Lines for Electric Railways*) [R: recalled, not checked
//! here]. The design rule applied to them here is on `v/c` only: the line speed should stay
//! below 70 % of the contact wire's wave speed ([`V_OVER_C_LIMIT`]).

use super::Catenary;
use super::elasticity::{self, ElasticitySummary};
use crate::case::Case;
use serde::{Deserialize, Serialize};

/// Largest `v/c` of the design rule: the line's speed below 70 % of the contact wire's wave
/// propagation speed.
pub const V_OVER_C_LIMIT: f64 = 0.7;

/// Where [`V_OVER_C_LIMIT`] comes from.
pub const V_OVER_C_SOURCE: &str = "EN 50119:2009 5.2.4, as cited by Bane NOR's technical regulations (TRV:00599: the line's operating speed below 70 % of the contact line's wave propagation speed) [S2]";

/// [`V_OVER_C_SOURCE`] in a few words, for the report line.
pub const V_OVER_C_SOURCE_SHORT: &str = "EN 50119:2009 5.2.4 via Bane NOR TRV:00599 [S2]";

/// Wave speed of a tensioned wire √(T/ρ) (m/s).
pub fn wave_speed_mps(tension_n: f64, density_kg_per_m: f64) -> f64 {
    (tension_n / density_kg_per_m).sqrt()
}

/// Wave impedance of a tensioned wire √(T·ρ) (N s/m).
pub fn impedance_ns_per_m(tension_n: f64, density_kg_per_m: f64) -> f64 {
    (tension_n * density_kg_per_m).sqrt()
}

/// The reflection factor at a dropper, `r = Z_cw / (Z_cw + Z_mw)`: the share of a contact-wire
/// wave reflected where it meets the messenger. `z_support_ns_per_m` is the impedance of what
/// the dropper hangs from: the messenger's; where a stitch wire carries the dropper (a
/// stitched catenary, near the support), the stitch wire and the messenger meet the wave
/// side by side and their impedances add (`Z_mw + Z_sw`).
pub fn reflection(z_contact_ns_per_m: f64, z_support_ns_per_m: f64) -> f64 {
    z_contact_ns_per_m / (z_contact_ns_per_m + z_support_ns_per_m)
}

/// The Doppler factor `α = (c − v)/(c + v)`.
pub fn doppler(c_mps: f64, v_mps: f64) -> f64 {
    (c_mps - v_mps) / (c_mps + v_mps)
}

/// The line-design figures of a case at its run speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineFigures {
    /// Contact-wire wave speed c = √(T/ρ) (m/s), and in km/h.
    pub wave_speed_mps: f64,
    pub wave_speed_kmh: f64,
    /// Wave impedances √(T·ρ) of the contact wire and the messenger (N s/m).
    pub impedance_contact_wire_ns_per_m: f64,
    pub impedance_messenger_ns_per_m: f64,
    /// Reflection factor at a dropper, Z_cw / (Z_cw + Z_mw).
    pub reflection: f64,
    /// The pantographs' speed (km/h) and the figures at it.
    pub speed_kmh: f64,
    pub v_over_c: f64,
    /// The design rule's largest v/c ([`V_OVER_C_LIMIT`]) and its source.
    pub v_over_c_limit: f64,
    pub v_over_c_source: String,
    /// Whether v/c is above the rule's limit.
    pub v_over_c_warning: bool,
    /// Doppler factor (c − v)/(c + v).
    pub doppler: f64,
    /// Amplification factor r/α.
    pub amplification: f64,
    /// The elasticity of the central span (None where the static model cannot be factored).
    pub elasticity: Option<ElasticitySummary>,
}

impl LineFigures {
    /// The figures of `case` at its run speed; the elasticity from `catenary` when given.
    pub fn of(case: &Case, catenary: Option<&Catenary>) -> LineFigures {
        let cw = &case.contact_wire;
        let mw = &case.messenger_wire;
        let c = wave_speed_mps(cw.tension_n, cw.linear_density_kg_per_m);
        let z_cw = impedance_ns_per_m(cw.tension_n, cw.linear_density_kg_per_m);
        let z_mw = impedance_ns_per_m(mw.tension_n, mw.linear_density_kg_per_m);
        let r = reflection(z_cw, z_mw);
        let v = case.speed_mps();
        let alpha = doppler(c, v);
        LineFigures {
            wave_speed_mps: c,
            wave_speed_kmh: c * 3.6,
            impedance_contact_wire_ns_per_m: z_cw,
            impedance_messenger_ns_per_m: z_mw,
            reflection: r,
            speed_kmh: case.run.speed_kmh,
            v_over_c: v / c,
            v_over_c_limit: V_OVER_C_LIMIT,
            v_over_c_source: V_OVER_C_SOURCE.to_string(),
            v_over_c_warning: v / c > V_OVER_C_LIMIT,
            doppler: alpha,
            amplification: r / alpha,
            elasticity: catenary.and_then(|cat| {
                let force = case.pantographs.first().map_or(1.0, |p| p.static_force_n);
                elasticity::central_summary(cat, force).ok()
            }),
        }
    }

    /// The figures as report lines (indented by two spaces), with the warning if v/c is
    /// above the design rule's limit.
    pub fn text(&self) -> String {
        let mut o = format!(
            "  wave speed c = √(T/ρ)             {:.1} m/s ({:.1} km/h)\n  v/c at {} km/h                    {:.3} (design rule: at most {}, {})\n  Doppler factor α = (c−v)/(c+v)    {:.3}\n  reflection r = Z_cw/(Z_cw+Z_mw)   {:.3} (Z = √(T·ρ): {:.1} / {:.1} N s/m)\n  amplification γ = r/α             {:.3}\n",
            self.wave_speed_mps,
            self.wave_speed_kmh,
            self.speed_kmh,
            self.v_over_c,
            self.v_over_c_limit,
            V_OVER_C_SOURCE_SHORT,
            self.doppler,
            self.reflection,
            self.impedance_contact_wire_ns_per_m,
            self.impedance_messenger_ns_per_m,
            self.amplification
        );
        match &self.elasticity {
            Some(e) => o.push_str(&format!(
                "  elasticity                        {}\n",
                e.one_line()
            )),
            None => o.push_str("  elasticity                        not available\n"),
        }
        if self.v_over_c_warning {
            o.push_str(&format!(
                "  WARNING: v/c = {:.3} is above {}: the speed is {:.0} % of the contact wire's wave speed\n",
                self.v_over_c,
                self.v_over_c_limit,
                100.0 * self.v_over_c
            ));
        }
        o
    }
}
