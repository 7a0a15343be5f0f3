//! The integration tests, in one binary (one link of the whole crate, as ripgrep's
//! `tests/integration`): a module per concern.

#[allow(dead_code)]
mod common;

mod cli;
mod closed_form;
mod dynamics;
#[cfg(feature = "record")]
mod e2e_rerun;
#[cfg(feature = "record")]
mod record_sinks;
mod statics;
mod validation;
