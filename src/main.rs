//! The `pantocat` command line: list and show cases, run one (report, CSV, JSON, Rerun
//! recording), validate against EN 50318, sweep speeds or a parameter. The work is in `cli/`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
