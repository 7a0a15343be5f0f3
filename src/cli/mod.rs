//! The `pantocat` command line: a thin edge over the library (ripgrep's layout). `args` holds
//! the clap structs, one file per subcommand does its work, and this file dispatches and maps
//! every error to the process exit code in one place ([`pantocat::Error::exit_code`]):
//! 0 success, 1 a run or a write failed, 2 bad input (clap's usage errors are 2 as well),
//! 3 a failed verdict with `assess --strict`, 130 interrupted.

mod args;
mod assess;
mod case_args;
mod collect;
mod compare;
mod elasticity;
mod events;
mod influence;
mod job;
mod new_case;
mod optimise;
#[cfg(feature = "record")]
mod optimise_save;
mod output;
mod plan;
mod progress;
#[cfg(feature = "record")]
mod recording;
mod run;
mod run_plot;
mod serve;
mod show;
mod signals;
mod study_args;
mod sweep;
mod validate;

use clap::Parser;
use pantocat::{Error, Result};
use std::process::ExitCode;

/// Parses the arguments, runs the subcommand, prints the error if any and returns its exit
/// code. A panic anywhere below (a bug) is reported as an internal error with exit code 1,
/// after the default hook has printed where it happened.
pub fn main() -> ExitCode {
    let cli = args::Cli::parse();
    // before any work, so that Ctrl-C or SIGTERM is never left to the default action
    signals::stop_flag();
    // plotters' text layout (feature ab_glyph) knows only registered fonts: every figure of
    // any subcommand uses the embedded one
    pantocat::plot::register_fonts();
    let outcome = std::panic::catch_unwind(|| dispatch(cli)).unwrap_or_else(|p| {
        Err(Error::Run(format!(
            "internal error (a bug, please report it): {}",
            progress::panic_message(p.as_ref())
        )))
    });
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// A number for a message (`1e308`, not 309 digits): [`pantocat::quote::num`].
pub(crate) use pantocat::quote::num;

/// An argument echoed in a message, cut and escaped: [`pantocat::quote::echo`].
pub(crate) use pantocat::quote::echo;

fn dispatch(cli: args::Cli) -> Result<()> {
    use args::Command;
    match cli.command {
        Command::Cases => show::cases(),
        Command::Show(a) => show::show(a),
        Command::Run(a) => run::run(a),
        Command::Validate(a) => validate::validate(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Influence(a) => influence::influence(a),
        Command::Plan(a) => plan::plan(a),
        Command::Job(a) => job::job(a),
        Command::Collect(a) => collect::collect(a),
        Command::Compare(a) => compare::compare(a),
        Command::Optimise(a) => optimise::optimise(a),
        Command::Elasticity(a) => elasticity::elasticity(a),
        Command::Assess(a) => assess::assess(a),
        Command::Serve(a) => serve::serve(a),
        Command::Events(a) => events::events(a),
        Command::New(a) => new_case::new_case(a),
    }
}
