//! pantocat: dynamic interaction of a railway pantograph with the overhead contact line.
//!
//! A case (the line, the pantographs, the run) is plain data; a [`Model`](dynamics::simulation::Model)
//! is built from it once (the catenary's static shape is found there); a run steps it in time
//! (tensioned beams, slack droppers, penalty contact, Newmark or HHT) and the report computes
//! the EN 50317/50318 statistics of the contact force. [`simulate`] does all three:
//!
//! ```
//! use pantocat::prelude::*;
//!
//! fn main() -> pantocat::Result<()> {
//!     let mut case = Case::builtin("en50318")?; // or Case::from_toml(&text)?
//!     // a short run: the first three spans, a coarser mesh, statistics over the third span
//!     case.line.element_length_m = 0.5;
//!     case.run.end_m = Some(180.0);
//!     case.run.analysis_window_m = Some([120.0, 180.0]);
//!     case.run.speed_kmh = 250.0;
//!     let run = pantocat::simulate(&case, &mut NoObserver)?;
//!     assert_eq!(run.result.end, RunEnd::Completed);
//!     let p = &run.summary.pantographs[0];
//!     let f = &p.contact_force; // filtered 0-20 Hz, over the analysis window
//!     println!("Fm {:.2} N, σ {:.2} N, max uplift {:.2} mm", f.mean_n, f.std_n, p.uplift_max_mm);
//!     // on a level line the wire carries the pantograph's static force on average
//!     assert!((f.mean_n - p.static_contact_force_n).abs() < 0.1 * p.static_contact_force_n);
//!     Ok(())
//! }
//! ```
//!
//! A run can also be stepped by hand; each [`step`](dynamics::simulation::Simulation::step)
//! runs with subnormals flushed to zero, as fast as in [`simulate`]:
//!
//! ```no_run
//! use pantocat::prelude::*;
//!
//! # fn main() -> pantocat::Result<()> {
//! let model = Model::build(&Case::builtin("en50318")?)?;
//! let mut sim = Simulation::new(&model)?;
//! while !sim.is_finished() {
//!     if let StepStatus::Failed(why) = sim.step() {
//!         return Err(pantocat::Error::Run(why));
//!     }
//!     let frame = sim.frame(); // the contact forces, heads and wires at this step
//!     let _ = frame;
//! }
//! let summary = pantocat::report::analyse(&model, &sim.into_result(RunEnd::Completed, 0.0)).summary;
//! # let _ = summary;
//! # Ok(())
//! # }
//! ```
//!
//! Layers, lowest first (a module imports only lower ones; `tests/it/layers.rs` checks it):
//! `quote`, `text_table` | `linalg` (internal) | `error` | `case` | `scheme` | `catenary`,
//! `pantograph` | `dynamics` | `metrics` | `report` | `frames` | `study` | `assess`, `plot` |
//! `compare` | `record`. The core (through `report`, `study` and `assess`) knows nothing of
//! Rerun, files or the command line. Cargo features: `record` (Rerun recordings), `web` (the
//! served web viewer), `plot` (figures), `optimise` (the optimiser), `cli` (the binary); all in
//! the defaults; `--no-default-features` builds the core alone.

pub mod assess;
pub mod case;
pub mod catenary;
pub mod compare;
pub mod dynamics;
pub mod error;
pub mod frames;
pub(crate) mod linalg;
pub mod metrics;
pub mod pantograph;
#[cfg(feature = "plot")]
pub mod plot;
pub mod quote;
#[cfg(feature = "record")]
pub mod record;
pub mod report;
pub mod scheme;
pub mod study;
pub mod text_table;

pub use error::{Error, Result};

/// The README's library example, run as a doctest so that it cannot drift from the library.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The solvers the integrator is built on (banded and twisted LDLᵀ, the sparse Cholesky
/// factor, the diagonal-storage matrices), reachable for the solver benchmark
/// (`examples/bench.rs`) and the closed-form tests (`tests/it/closed_form.rs`). Not part of
/// the library's interface: it may change with any release.
pub mod internals {
    pub use crate::linalg::{BandLdlt, Dia, Factor, Triplets, TwistedLdlt, combine_upper};
}
pub use report::{Simulated, simulate};

/// What a library user needs for a run: the case, the model, the simulation and its
/// observer, how a run ended, the summary, the error type.
pub mod prelude {
    pub use crate::case::Case;
    pub use crate::dynamics::simulation::{
        Model, NoObserver, Observer, RunEnd, RunResult, Simulation, StepStatus,
    };
    pub use crate::report::{Simulated, Summary, simulate};
    pub use crate::{Error, Result};
}
