//! Makes a SYNTHETIC "measured" contact-force record for `pantocat compare`, the way the test
//! `tests/it/compare.rs` makes its own: no line test is behind it.
//!
//! ```text
//! cargo run --release --example synthetic_measurement -- OUT.csv
//! ```
//!
//! en50318 at 300 km/h is run at dt = 1 ms (the compare runs the case at its 0.5 ms); its raw
//! contact force is moved 7.3 m along the track (measured(x + 7.3) = simulated(x)), resampled
//! every 0.07 m by linear interpolation and given normal noise of σ = 5 N (seeded), and
//! written as `x_m,force_n` with a comment line saying all this.

use pantocat::case::Case;
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use std::fmt::Write as _;

#[path = "../tests/it/synthetic.rs"]
mod synthetic;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .ok_or("usage: synthetic_measurement OUT.csv")?;
    let (mut case, _) = Case::load("en50318")?;
    case.run.speed_kmh = 300.0;
    case.integration.dt_s = 1e-3;
    let model = Model::build(&case)?;
    let result = simulation::run(&model, &mut NoObserver);
    if let Some(m) = result.end.reason() {
        return Err(m.into());
    }
    let p = &result.pantographs[0];
    let (x, f) = (&p.x_m, &p.contact_force_n);
    let (xm, fm) = synthetic::record(x, f);
    let mut s = String::from(
        "# SYNTHETIC record, not a measurement: pantocat en50318 at 300 km/h (dt 1 ms), moved 7.3 m, every 0.07 m, 5 N noise\nx_m,force_n\n",
    );
    for (xm, fm) in xm.iter().zip(&fm) {
        let _ = writeln!(s, "{xm},{fm}");
    }
    let n = xm.len();
    std::fs::write(&out, s)?;
    eprintln!("{n} samples written to {out}");
    Ok(())
}
