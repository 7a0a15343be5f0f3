//! What a case may hold, and the analysis settings it fixes: the limits the validation checks
//! against and the layers above (model, simulation, recorder) size their fixed arrays by.

/// Largest number of pantographs one run can carry (each adds a column to the contact solve).
pub const MAX_PANTOGRAPHS: usize = 4;
/// Largest number of lumped-mass stages in one pantograph.
pub const MAX_STAGES: usize = 6;

/// Order of the Butterworth low-pass applied forward and backward (zero phase) to the contact
/// force, at the case's `run.filter_cutoff_hz` (EN 50317); fixed, not a case field.
pub const FILTER_ORDER: usize = 4;

/// The harmonics `j` of a line of `length` whose wavelengths `length / j` lie in the band:
/// `⌈L/λmax⌉ ..= ⌊L/λmin⌋` (empty when lo > hi).
pub fn band_indices(length_m: f64, wavelength_min_m: f64, wavelength_max_m: f64) -> (u64, u64) {
    let lo = ((length_m / wavelength_max_m) * (1.0 - 1e-12))
        .ceil()
        .max(1.0) as u64;
    let hi = ((length_m / wavelength_min_m) * (1.0 + 1e-12)).floor() as u64;
    (lo, hi)
}
