//! §4 of the model: the dynamics. `newmark` integrates the catenary on its fixed factor,
//! `contact` solves the constraint forces (contacts and slack droppers) of a step, `monitor`
//! keeps the extremes and watches for divergence (`stresses` the wire stresses), `loss` detects
//! contact loss as it happens, `simulation` runs the stages step by step and gives its
//! `output` (plain data), and `batch` runs pantograph-only variants in lock-step on one factor.

/// Defines `$name`, which calls `$portable` (or the body given instead) compiled for AVX2
/// where the CPU has it (the same IEEE operations in the same order, so the same bits), as
/// it is elsewhere.
macro_rules! avx2_or_portable {
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $portable:ident) => {
        avx2_or_portable! {
            $(#[$meta])*
            fn $name($($arg: $ty),*) {
                $portable($($arg),*)
            }
        }
    };
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn portable($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) {
                    portable($($arg),*)
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            portable($($arg),*)
        }
    };
}

pub mod batch;
pub mod contact;
pub mod loss;
pub mod monitor;
pub mod newmark;
mod node_columns;
pub mod output;
pub mod simulation;
pub mod stresses;
