//! pantocat: dynamic interaction of a railway pantograph with the overhead contact line.
//!
//! Data flows one way: case → model → simulation → frames → (recorder, metrics) → report.
//! The computational core (`case` … `metrics`, `report`) knows nothing of Rerun, files or the
//! command line; `record` (feature `record`) and the binary are the edges.

pub mod assess;
pub mod case;
pub mod catenary;
pub mod compare;
pub mod dynamics;
pub mod error;
/// The beam element matrices, kept at their former path (now `catenary::element`).
pub use catenary::element as fem;
pub mod frames;
pub mod linalg;
pub mod metrics;
pub mod pantograph;
pub mod plot;
pub mod quote;
#[cfg(feature = "record")]
pub mod record;
pub mod report;
pub mod scheme;
pub mod study;
pub mod text_table;

pub use dynamics::{newmark as integrator, simulation};
pub use error::{Error, Result};
