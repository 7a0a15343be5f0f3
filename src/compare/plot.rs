//! The comparison as a figure (plotters; SVG or PNG through [`crate::plot::render`]): above, the two filtered forces against
//! position with the supports (span ends, solid) and droppers (dotted) marked; below, the two
//! Welch spectra on a logarithmic scale with the span- and dropper-passing frequencies.

use super::{Comparison, Line};
use crate::Result;
use crate::plot::{DrawResult, Figure, Format};
use plotters::coord::Shift;
use plotters::prelude::*;

const SIZE: (u32, u32) = (1200, 900);
const MEASURED: RGBColor = RGBColor(200, 60, 30);
const SIMULATED: RGBColor = RGBColor(30, 90, 200);

/// The comparison figure of one [`Comparison`].
pub struct ComparePlot<'a> {
    pub comparison: &'a Comparison,
    pub line: &'a Line,
    /// Heads the figure (the case, speed and file).
    pub title: String,
}

impl Figure for ComparePlot<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        draw(root, self.comparison, self.line, &self.title)
    }
}

/// The figure as the bytes of a file of `format`.
pub fn render(c: &Comparison, line: &Line, title: &str, format: Format) -> Result<Vec<u8>> {
    crate::plot::render(
        &ComparePlot {
            comparison: c,
            line,
            title: title.to_string(),
        },
        format,
    )
}

/// The figure as SVG text.
pub fn svg(c: &Comparison, line: &Line, title: &str) -> Result<String> {
    let bytes = render(c, line, title, Format::Svg)?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Comparison,
    line: &Line,
    title: &str,
) -> DrawResult<DB> {
    let root = root.titled(title, ("sans-serif", 22))?;
    let (top, bottom) = root.split_vertically(SIZE.1 * 55 / 100);
    forces(&top, c, line)?;
    spectra(&bottom, c)
}

/// The upper panel: the two filtered forces against the position, supports and droppers
/// marked.
fn forces<DB: DrawingBackend>(
    top: &DrawingArea<DB, Shift>,
    c: &Comparison,
    line: &Line,
) -> DrawResult<DB> {
    let (x0, x1) = (c.window_m[0], c.window_m[1]);
    let (y0, y1) = range(
        c.measured_filtered_n
            .iter()
            .chain(&c.simulated_filtered_n)
            .copied(),
    );
    let mut chart = ChartBuilder::on(top)
        .margin(12)
        .caption(
            format!(
                "contact force, 0–{} Hz, aligned (offset {:.3} m, r = {:.3})",
                c.cutoff_hz, c.offset_m, c.correlation
            ),
            ("sans-serif", 18),
        )
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("position along the track (m, simulated)")
        .y_desc("contact force (N)")
        .draw()?;
    let inside = |x: &&f64| (x0..=x1).contains(*x);
    for &d in line.droppers_m.iter().filter(inside) {
        chart.draw_series(DashedLineSeries::new(
            [(d, y0), (d, y1)],
            3,
            4,
            BLACK.mix(0.3).stroke_width(1),
        ))?;
    }
    for &s in line.supports_m.iter().filter(inside) {
        chart.draw_series(LineSeries::new([(s, y0), (s, y1)], BLACK.mix(0.7)))?;
    }
    let series = [
        ("measured", &c.measured_filtered_n, MEASURED),
        ("simulated", &c.simulated_filtered_n, SIMULATED),
    ];
    for (name, v, col) in series {
        chart
            .draw_series(LineSeries::new(
                c.x_m.iter().copied().zip(v.iter().copied()),
                col.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The lower panel: both power spectral densities, the span- and dropper-passing
/// frequencies marked.
fn spectra<DB: DrawingBackend>(bottom: &DrawingArea<DB, Shift>, c: &Comparison) -> DrawResult<DB> {
    let sp = &c.spectra;
    let f1 = sp.frequency_hz.last().copied().unwrap_or(1.0).max(1e-6);
    let peak = sp
        .measured_n2_per_hz
        .iter()
        .chain(&sp.simulated_n2_per_hz)
        .copied()
        .fold(0.0, f64::max)
        .max(1e-12);
    let floor = peak * 1e-6;
    let mut chart = ChartBuilder::on(bottom)
        .margin(12)
        .caption("power spectral density (Welch, Hann)", ("sans-serif", 18))
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..f1, (floor..peak * 2.0).log_scale())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("frequency (Hz)")
        .y_desc("PSD (N²/Hz)")
        .draw()?;
    let marks = [
        (sp.span_passing_hz, "span passing"),
        (sp.dropper_passing_hz, "dropper passing"),
    ];
    for (f, label) in marks {
        if f.is_finite() && f <= f1 {
            chart.draw_series(LineSeries::new(
                [(f, floor), (f, peak * 2.0)],
                BLACK.mix(0.6),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{label} {f:.2} Hz"),
                (f, peak),
                ("sans-serif", 14),
            )))?;
        }
    }
    let spectra = [
        ("measured", &sp.measured_n2_per_hz, MEASURED),
        ("simulated", &sp.simulated_n2_per_hz, SIMULATED),
    ];
    for (name, v, col) in spectra {
        chart
            .draw_series(LineSeries::new(
                sp.frequency_hz
                    .iter()
                    .copied()
                    .zip(v.iter().map(|d| d.max(floor))),
                col.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
