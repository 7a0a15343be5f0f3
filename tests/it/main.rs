//! The integration tests, in one binary (one link of the whole crate, as ripgrep's
//! `tests/integration`): a module per concern.

#[allow(dead_code)]
mod common;

mod assess;
mod batch;
mod case_format;
mod case_input;
mod cli;
mod cli_files;
mod closed_form;
mod compare;
mod compare_fuzz;
mod constraints;
mod corpus;
mod corpus_signals;
mod corpus_text;
mod dynamics;
#[cfg(feature = "record")]
mod e2e_rerun;
mod elasticity;
mod events;
mod interrupt;
mod irregularity;
mod jobs;
mod layers;
mod line_figures;
mod never_panics;
mod new_case;
mod optimise;
mod overlap;
mod plots;
#[cfg(feature = "record")]
mod record_sinks;
#[cfg(feature = "web")]
mod serve;
mod shape_finding;
mod statics;
mod stitch;
mod stresses;
mod study;
mod synthetic;
mod validation;
