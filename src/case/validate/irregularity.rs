//! The `[irregularity]` section: every value in a physical range, and a wavelength band that
//! holds at least one wavelength the line can carry.

use super::super::Case;
use super::{err, fmt_num, range};
use crate::Result;

/// Largest RMS of the height deviation and of the dropper errors (m): a generous bound
/// (assumed): irregularities of lines in service are of the order of millimetres, 5 cm RMS
/// would be a damaged line.
const MAX_RMS_M: f64 = 0.05;
/// Largest deviation of a given profile point (m).
const MAX_PROFILE_DZ_M: f64 = 0.2;
/// Most points of a given profile.
const MAX_PROFILE_POINTS: usize = 100_000;

pub(super) fn irregularity(c: &Case) -> Result<()> {
    let Some(ir) = &c.irregularity else {
        return Ok(());
    };
    let why = "real contact-wire irregularities are a few mm; 5 cm is a damaged line";
    range("irregularity.rms_m", ir.rms_m, 0.0, MAX_RMS_M, "m", why)?;
    range(
        "irregularity.dropper_length_rms_m",
        ir.dropper_length_rms_m,
        0.0,
        MAX_RMS_M,
        "m",
        "dropper lengths are cut to ±a few mm",
    )?;
    let length = c.line_length_m();
    range(
        "irregularity.wavelength_min_m",
        ir.wavelength_min_m,
        0.5,
        length,
        "m",
        "from a dropper spacing's fraction to the line length",
    )?;
    range(
        "irregularity.wavelength_max_m",
        ir.wavelength_max_m,
        ir.wavelength_min_m,
        length,
        "m",
        "at least the shortest wavelength, at most the line length",
    )?;
    if ir.rms_m > 0.0 {
        if !ir.profile_m.is_empty() {
            return Err(err(
                "irregularity.profile_m",
                "give either a random profile (rms_m > 0) or profile_m points, not both",
            ));
        }
        let (lo, hi) = crate::case::band_indices(length, ir.wavelength_min_m, ir.wavelength_max_m);
        if lo > hi {
            return Err(err(
                "irregularity.wavelength_min_m",
                format!(
                    "the band [{}, {}] m holds no wavelength L/j of the {} m line (j = 1, 2, …): widen it",
                    fmt_num(ir.wavelength_min_m),
                    fmt_num(ir.wavelength_max_m),
                    fmt_num(length)
                ),
            ));
        }
    }
    if ir.profile_file.is_some() {
        if ir.rms_m > 0.0 {
            return Err(err(
                "irregularity.profile_file",
                "give either a random profile (rms_m > 0) or a profile_file, not both",
            ));
        }
        if ir.profile_file_points.is_empty() {
            return Err(err(
                "irregularity.profile_file",
                "was not read: a case naming a profile file must be loaded from its file (case::load)",
            ));
        }
    }
    if ir.profile_m.len() > MAX_PROFILE_POINTS {
        return Err(err(
            "irregularity.profile_m",
            format!(
                "{} points: at most {MAX_PROFILE_POINTS}",
                ir.profile_m.len()
            ),
        ));
    }
    let mut prev = f64::NEG_INFINITY;
    for (i, &[x, dz]) in ir.profile_m.iter().enumerate() {
        if !(x.is_finite() && x > prev) {
            return Err(err(
                format!("irregularity.profile_m[{i}]"),
                format!(
                    "x = {} m is not allowed: positions must be finite and increasing",
                    fmt_num(x)
                ),
            ));
        }
        range(
            &format!("irregularity.profile_m[{i}]"),
            dz,
            -MAX_PROFILE_DZ_M,
            MAX_PROFILE_DZ_M,
            "m",
            "a height deviation of more than 20 cm is no irregularity",
        )?;
        prev = x;
    }
    // a given profile is 0 outside its points: one wholly off the line changes nothing
    let (points, field) = if ir.profile_m.is_empty() {
        (&ir.profile_file_points, "irregularity.profile_file")
    } else {
        (&ir.profile_m, "irregularity.profile_m")
    };
    if let (Some(first), Some(last)) = (points.first(), points.last())
        && (last[0] <= 0.0 || first[0] >= length)
    {
        return Err(err(
            field,
            format!(
                "the profile covers x = {} to {} m, which is off the line (0 to {} m): it would change nothing; are its positions along this line, in m?",
                fmt_num(first[0]),
                fmt_num(last[0]),
                fmt_num(length)
            ),
        ));
    }
    Ok(())
}
