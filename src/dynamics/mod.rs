//! §4 of the model: the dynamics. `newmark` integrates the catenary on its fixed factor,
//! `contact` solves the constraint forces (contacts and slack droppers) of a step, `monitor`
//! keeps the extremes and watches for divergence, `simulation` runs the stages step by step, and `batch` runs pantograph-only variants in lock-step on one factor.

pub mod batch;
pub mod contact;
pub mod monitor;
pub mod newmark;
pub mod simulation;
