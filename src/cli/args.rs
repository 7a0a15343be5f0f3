//! The command-line arguments (clap derive). Shared groups: [`CaseArgs`] (which case, and
//! `--set` overrides) and [`RecordArgs`] (where the Rerun recording goes).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "pantocat",
    version,
    about = "Pantograph–catenary dynamic interaction: FE catenary, lumped-mass pantograph, penalty contact; EN 50318 statistics and Rerun replay",
    after_help = OUTPUT_FILES_HELP
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// How output files are written (shown by `--help`).
pub const OUTPUT_FILES_HELP: &str = "\
Output files (--csv, --json, --plot, --save): every path is checked before the run starts (exit 2): \
its directory must exist and be writable, it must not be a directory, device, fifo or socket, \
not the input case file, and not the path of another output. A symbolic link is followed: \
its target is replaced, the link is kept. Files are written to a temporary file in the same \
directory and renamed, so a failed write (disk full) never leaves a partial file.

Exit codes: 0 success, 1 a run or a write failed (or validation is outside the ranges), \
2 bad input, 130 interrupted (Ctrl-C, SIGTERM, SIGHUP: what was computed is still written).";

#[derive(Subcommand)]
pub enum Command {
    /// List the built-in cases.
    Cases,
    /// Print a case resolved, with units and provenance.
    Show(CaseArgs),
    /// Run a case: report table, optional CSV/JSON, and a Rerun recording (default
    /// pantocat.rrd).
    #[command(after_help = OUTPUT_FILES_HELP)]
    Run(RunArgs),
    /// Run en50318 at 250 and 300 km/h and compare every statistic with EN 50318:2002.
    #[command(after_help = OUTPUT_FILES_HELP)]
    Validate(ValidateArgs),
    /// Run a case at several speeds, or for several values of one parameter (an influence
    /// study), in parallel; one row per run.
    #[command(after_help = OUTPUT_FILES_HELP)]
    Sweep(SweepArgs),
    /// Rank design parameters by their influence: each moved by ±step around the case value,
    /// central differences of the statistics at each speed, ranked by |Δσ|.
    #[command(after_help = OUTPUT_FILES_HELP)]
    Influence(InfluenceArgs),
    /// Write a study (sweep or influence, same arguments) as a job directory instead of
    /// running it: DIR/jobs.jsonl, its case, and DIR/slurm.sbatch, a Slurm job array.
    Plan(PlanArgs),
    /// Run one job of a job directory (the array task): DIR/results/I.json, or
    /// I.error.json if it failed; a job whose result exists is skipped.
    Job(JobArgs),
    /// Assemble a job directory's results into the study's table, JSON and CSV, exactly as
    /// the local command gives them; exit 1 if a job has no result.
    #[command(after_help = OUTPUT_FILES_HELP)]
    Collect(CollectArgs),
    /// Compare a measured contact-force record (a line test) with a run of the case: align
    /// them on one position grid, statistics side by side, spectra.
    #[command(after_help = OUTPUT_FILES_HELP)]
    Compare(CompareArgs),
    /// Optimise bounded design parameters (Bayesian optimisation; or particle swarm, random):
    /// minimise a statistic, worst or mean over the speeds, subject to constraints; a seeded,
    /// reproducible search.
    #[command(visible_alias = "optimize", after_help = OUTPUT_FILES_HELP)]
    Optimise(OptimiseArgs),
    /// The contact wire's static elasticity (uplift per newton of upward force) along a span
    /// or a stretch: e(x), e_max, e_min, mean, uniformity, and the values at the supports,
    /// droppers and mid-spans.
    #[command(after_help = OUTPUT_FILES_HELP)]
    Elasticity(ElasticityArgs),
    /// Assess a case against interoperability limits (the built-in set `ac`: EN 50367 / TSI,
    /// recalled; or a limits file) at several speeds: every pantograph, each figure with its
    /// limit and margin, PASS/FAIL, and the speed and figure that bind.
    #[command(after_help = ASSESS_HELP)]
    Assess(AssessArgs),
    /// Serve a saved recording (.rrd) with the web viewer: prints one URL that opens it in a
    /// browser; Ctrl-C stops (needs the `web` feature).
    #[command(after_help = SERVE_HELP)]
    Serve(ServeArgs),
    /// List the contact losses of a saved run (a recording, or `run --json`'s summary), worst
    /// first: time, position, span, nearest dropper, duration, gap, in the window or not.
    Events(EventsArgs),
    /// Write a complete, commented case file to start from (every field with its unit and
    /// where its value comes from), from a built-in case.
    New(NewArgs),
}

#[derive(Args)]
pub struct EventsArgs {
    /// A recording (`pantocat run --save F.rrd`) or a summary (`pantocat run --json F.json`).
    #[arg(value_name = "FILE.rrd|RUN.json")]
    pub file: PathBuf,
    /// Order: duration (longest first), depth (largest head–wire gap first) or time.
    #[arg(long, default_value = "duration", value_parser = ["duration", "time", "depth"])]
    pub sort: String,
    /// Only the losses that start in the analysis window.
    #[arg(long)]
    pub in_window: bool,
}

#[derive(Args)]
pub struct NewArgs {
    /// The case file to write (it must not exist yet).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    /// The built-in case to start from (`pantocat cases` lists them).
    #[arg(long, default_value = "en50318", value_name = "CASE")]
    pub from: String,
}

#[derive(Args)]
pub struct PlanArgs {
    #[command(subcommand)]
    pub study: PlanStudy,
    /// The job directory to write (required; created, or an empty or same-plan one).
    #[arg(long, global = true, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Most array tasks running at once (`#SBATCH --array=0-N%K`); default: Slurm's choice.
    #[arg(long, global = true, value_name = "K")]
    pub max_running: Option<usize>,
}

/// The studies `plan` writes as jobs.
#[derive(Subcommand)]
pub enum PlanStudy {
    /// The runs of `pantocat sweep` with these arguments.
    Sweep(SweepArgs),
    /// The runs of `pantocat influence` with these arguments.
    Influence(InfluenceArgs),
}

#[derive(Args)]
pub struct JobArgs {
    /// The job directory (written by `pantocat plan`).
    pub dir: PathBuf,
    /// Which job: its line in jobs.jsonl, from 0 (Slurm: $SLURM_ARRAY_TASK_ID).
    #[arg(long)]
    pub index: usize,
}

#[derive(Args)]
pub struct CollectArgs {
    /// The job directory (written by `pantocat plan`, run by `pantocat job`).
    pub dir: PathBuf,
    /// Write the study's JSON (as its local command's --json).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the study's CSV (as its local command's --csv).
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// Which case, and the overrides applied to it.
#[derive(Args)]
pub struct CaseArgs {
    /// Built-in case name or a TOML file.
    #[arg(default_value = "en50318")]
    pub case: String,
    /// Override a value: --set integration.dt_s=0.00025 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
}

/// Where the Rerun recording goes, and how it is drawn.
#[derive(Args)]
pub struct RecordArgs {
    /// Write a Rerun recording here (default pantocat.rrd unless --no-save or a live sink);
    /// with --spawn, --connect or --serve, the file is written as well.
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Do not write a recording.
    #[arg(long, conflicts_with = "save")]
    pub no_save: bool,
    /// Open a Rerun viewer (the `rerun` binary on PATH) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy.
    #[arg(long)]
    pub connect: Option<String>,
    /// Serve the web viewer on http://127.0.0.1:9090 (data on gRPC port 9876) and keep
    /// serving after the run until Ctrl-C (feature `web`, in the defaults).
    #[arg(long)]
    pub serve: bool,
    /// With --spawn, --connect or --serve: a viewer that cannot be reached, or stops
    /// reading, is a warning and the run goes on without it (else it is an error, exit 1).
    #[arg(long)]
    pub best_effort: bool,
    /// Wire-geometry snapshots per simulated second.
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
    pub wire_rate: f64,
    /// Vertical scale of the displayed deformation.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub exaggerate: f64,
}

impl RecordArgs {
    /// The `.rrd` file this run writes, if any: `--save` (beside a live sink too), or
    /// pantocat.rrd when no live sink (and no `--no-save`) is given; none in a build without
    /// the `record` feature.
    pub fn save_path(&self) -> Option<PathBuf> {
        if cfg!(not(feature = "record")) || self.no_save {
            None
        } else if self.save.is_some() {
            self.save.clone()
        } else if self.spawn || self.connect.is_some() || self.serve {
            None
        } else {
            Some(PathBuf::from("pantocat.rrd"))
        }
    }
}

#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Train speed (km/h); default: the case's run.speed_kmh.
    #[arg(long, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Write the per-step time series.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the summary as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Figures. A name ending in .svg or .png: the force figure alone (force raw and filtered
    /// against position, window, Fm, Fm ± 3σ, spans, droppers, losses; pan-head and wire
    /// below). A directory (a name without an extension; made if missing, its parent must
    /// exist): force.svg, uplift.svg (the uplift envelope along the line) and droppers.svg
    /// (the dropper-force map, dropper × time, at --wire-rate), each also as .png.
    #[arg(long, value_name = "F.svg|F.png|DIR")]
    pub plot: Option<PathBuf>,
    /// Demo layout for the recording: plays at 0.2× and loops over the analysis window, or
    /// over the second around the worst contact loss in the window if there is one (set when
    /// the run ends; an .rbl opened beside the file is overridden).
    #[arg(long)]
    pub demo: bool,
    #[command(flatten)]
    pub record: RecordArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct ValidateArgs {
    /// Write both summaries as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Speeds in km/h: a list (200,250,300) or a range start:end:step, at most 1000 values
    /// [default: 200:320:20].
    #[arg(long, conflicts_with = "param")]
    pub speeds: Option<String>,
    /// Vary this case value instead of the speed, e.g. pantograph[0].static_force_n.
    #[arg(long, requires = "values")]
    pub param: Option<String>,
    /// Values of --param: a list or a range start:end:step, at most 1000 values.
    #[arg(long, requires = "param")]
    pub values: Option<String>,
    /// Speed for a --param sweep (km/h); default: the case's.
    #[arg(long, allow_negative_numbers = true, requires = "param")]
    pub speed: Option<f64>,
    /// Write the rows as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write every run's summary (as `run --json`) with its value as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a figure of the statistics against the swept value (EN 50318 ranges drawn for
    /// a speed sweep of en50318): SVG, or PNG if the name ends in .png.
    #[arg(long, value_name = "F.svg|F.png")]
    pub plot: Option<PathBuf>,
    /// Runs at the same time (worker threads, each with its own model); default: one per
    /// core.
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct InfluenceArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// A parameter (case path, e.g. pantograph[0].stages[0].stiffness_n_per_m; repeatable);
    /// default: every pantograph[0] stage's stiffness, damping and mass, the static force,
    /// the contact-wire and messenger tensions and the dropper stiffness.
    #[arg(long = "param", value_name = "PATH")]
    pub params: Vec<String>,
    /// Relative step: each parameter is run at (1 ± step) × its case value.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub step: f64,
    /// Speeds in km/h: a list (250,300) or a range start:end:step; default: the case's.
    #[arg(long)]
    pub speeds: Option<String>,
    /// Runs at the same time (worker threads, each with its own model); default: one per
    /// core.
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Write the ranking as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write one row per parameter and speed as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write a tornado chart (one bar per parameter and side, one panel per speed): SVG, or
    /// PNG if the name ends in .png.
    #[arg(long, value_name = "F.svg|F.png")]
    pub plot: Option<PathBuf>,
    /// The statistic of the tornado chart: std_n, mean_n, stat_min_n, max_n, uplift_max_mm
    /// or loss_percent.
    #[arg(long, default_value = "std_n", requires = "plot")]
    pub plot_stat: String,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// The measured record: CSV or whitespace-separated text with a header line (pantocat's
    /// own `run --csv` output is accepted as it is).
    #[arg(long)]
    pub measured: PathBuf,
    /// Speed of the measurement (km/h); default: the case's run.speed_kmh.
    #[arg(long, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Columns: x=COL,force=COL (position-based) or t=COL,force=COL (time-based, x = x0 + v·t
    /// with x0 the simulated pantograph's start) [default: x_m or t_s/time_s, force_n or
    /// contact_force_raw_n].
    #[arg(long)]
    pub columns: Option<String>,
    /// Unit of the position column [default: m]; a time-based record has none.
    #[arg(long, value_parser = ["m", "km"])]
    pub x_unit: Option<String>,
    /// Unit of the force column.
    #[arg(long, default_value = "N", value_parser = ["N", "kN"])]
    pub force_unit: String,
    /// Window of the comparison A:B in simulated positions (m); default: the case's
    /// analysis window.
    #[arg(long, allow_hyphen_values = true)]
    pub window: Option<String>,
    /// Largest offset between the records searched, either way (m): finite, ≥ 0. Offsets
    /// at which the records do not overlap by one span are never searched, so any value
    /// costs at most the two records' lengths in grid steps.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub max_shift: f64,
    /// Write the comparison as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the aligned, filtered pair on the grid as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw both forces and both spectra: SVG, or PNG if the name ends in .png.
    #[arg(long, value_name = "F.svg|F.png")]
    pub plot: Option<PathBuf>,
    /// Write both forces into one Rerun recording on the distance timeline.
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct OptimiseArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// A parameter and its bounds, PATH=LO:HI, e.g.
    /// pantograph[0].stages[0].stiffness_n_per_m=5000:15000 (repeatable, 1 to 10).
    #[arg(
        long = "vary",
        value_name = "PATH=LO:HI",
        required = true,
        allow_hyphen_values = true
    )]
    pub vary: Vec<String>,
    /// Speeds in km/h: a list (250,300) or a range start:end:step; default: the case's.
    #[arg(long)]
    pub speeds: Option<String>,
    /// The statistic to minimise: mean_n, std_n, stat_max_n, stat_min_n, max_n, min_n,
    /// loss_percent, uplift_max_mm (or the name without its unit: std, mean, …).
    #[arg(long, default_value = "std_n")]
    pub objective: String,
    /// How the objective combines the speeds: worst (the largest) or mean.
    #[arg(long, default_value = "worst", value_parser = ["worst", "mean"])]
    pub over: String,
    /// A constraint met at every speed, STATISTIC OP VALUE with OP >=, >, <=, <, e.g.
    /// 'stat_min_n>0' (repeatable); or `assess`: every criterion of the --limits set (each
    /// speed as a line speed). Contact loss in the window is always infeasible.
    #[arg(
        long = "constraint",
        value_name = "STAT OP VALUE",
        allow_hyphen_values = true
    )]
    pub constraints: Vec<String>,
    /// The limit set of `--constraint assess`: a built-in name (ac) or a TOML file.
    #[arg(long, default_value = "ac", value_name = "NAME|FILE")]
    pub limits: String,
    /// The method: bayes (Bayesian optimisation: a Gaussian process and the expected
    /// improvement, from a Latin hypercube with the baseline), pso (particle swarm), random.
    #[arg(long, default_value = "bayes", value_parser = ["bayes", "pso", "random"])]
    pub method: String,
    /// Most evaluations (points, each one run per speed); the swarm runs whole generations.
    #[arg(long, default_value_t = 200)]
    pub budget: usize,
    /// Seed of the method's random numbers: the same seed gives the same result.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Runs at the same time (worker threads); default: one per core.
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Write the best case as a complete case file (the original with the new values).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the result (baseline, best, history) as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a Rerun recording of the history and the baseline and best forces.
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct ElasticityArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Start of the stretch (m along the line), with --to [default: the central span].
    #[arg(
        long,
        requires = "to",
        conflicts_with = "span",
        allow_negative_numbers = true
    )]
    pub from: Option<f64>,
    /// End of the stretch (m along the line), with --from.
    #[arg(
        long,
        requires = "from",
        conflicts_with = "span",
        allow_negative_numbers = true
    )]
    pub to: Option<f64>,
    /// A span, 1 = the first [default: the central span].
    #[arg(long)]
    pub span: Option<usize>,
    /// Distance between the points of the profile (m).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub step: f64,
    /// Write the profile and its summary as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the profile as CSV (x_m, elasticity_mm_per_n).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw the profile: SVG, or PNG if the name ends in .png.
    #[arg(long, value_name = "F.svg|F.png")]
    pub plot: Option<PathBuf>,
    /// The head's force where two contact wires run (an overlap), N > 0 [default: the first
    /// pantograph's static force]; elsewhere e(x) does not depend on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub force: Option<f64>,
}

/// The exit codes of `assess` (shown by `assess --help`).
pub const ASSESS_HELP: &str = "\
Limits: --limits ac (the built-in set, values recalled: the output says so beside each) or a TOML \
file of the same form (assets/limits/ac.toml), each value tagged [S], [S2], [R] or [I] in its \
comment. The steady-arm uplift is assessed where the case gives supports.steady_arm_uplift_space_m.

Output files (--csv, --json, --plot) are checked before the runs and written atomically.

Exit codes: 0 the assessment was made, whether it passes or not (the verdict is the output); \
3 with --strict when the verdict is FAIL; 1 a run or a write failed; 2 bad input (a bad limits \
file names its field); 130 interrupted.";

#[derive(Args)]
pub struct AssessArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Speeds in km/h: a list (250,300) or a range start:end:step [default: the case's].
    #[arg(long)]
    pub speeds: Option<String>,
    /// The limit set: a built-in name (ac) or a TOML file.
    #[arg(long, default_value = "ac", value_name = "NAME|FILE")]
    pub limits: String,
    /// The line's (maximum) speed, one of --speeds: the criteria "at line speed" (σ, contact
    /// loss) are checked there only [default: each speed is assessed as a line speed].
    #[arg(long, allow_negative_numbers = true)]
    pub line_speed: Option<f64>,
    /// Exit with 3 when the verdict is FAIL (for scripts and CI).
    #[arg(long)]
    pub strict: bool,
    /// Write the assessment (limits with their tags, rows, verdict) as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write one row per speed, pantograph and criterion as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw each figure against the speed with its limits and the pass region shaded: SVG, or
    /// PNG if the name ends in .png.
    #[arg(long, value_name = "F.svg|F.png")]
    pub plot: Option<PathBuf>,
    /// Runs at the same time (worker threads); default: one per core.
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What `serve --bind` exposes (shown by `serve --help`).
pub const SERVE_HELP: &str = "\
Two ports listen on --bind: --port serves the web viewer's files (HTTP), --grpc-port the \
recording's data (Rerun gRPC), both without authentication or encryption. The default \
127.0.0.1 reaches only this machine; --bind 0.0.0.0 (or a LAN address) lets anyone who can \
reach those ports watch the whole recording (its case file included), and also send data \
to the gRPC server that the other browsers would then show. No other file is served.

Exit codes: 0 stopped by Ctrl-C or SIGTERM, 1 a port is in use or a server failed, 2 a bad \
file (missing, not an .rrd, truncated) or argument.";

#[derive(Args)]
pub struct ServeArgs {
    /// The recording (.rrd) to serve.
    pub file: PathBuf,
    /// A layout (.rbl) to apply instead of the one embedded in the recording.
    #[arg(long, conflicts_with_all = ["demo", "at_worst"])]
    pub blueprint: Option<PathBuf>,
    /// Show the demo layout (title and caption, the view riding with the pantograph, the
    /// head's gap, the force), looping slowly around the worst contact loss (or over the
    /// analysis window if there is none).
    #[arg(long, conflicts_with = "at_worst")]
    pub demo: bool,
    /// Open the recording's own layout looping around its worst contact loss (the longest in
    /// the analysis window, else of the run): see `pantocat events FILE.rrd`.
    #[arg(long)]
    pub at_worst: bool,
    /// HTTP port of the web viewer.
    #[arg(long, default_value_t = 9090, value_parser = clap::value_parser!(u16).range(1..))]
    pub port: u16,
    /// Port of the gRPC server that sends the data to the browser.
    #[arg(long, default_value_t = 9876, value_parser = clap::value_parser!(u16).range(1..))]
    pub grpc_port: u16,
    /// Address to listen on; anything but loopback exposes the recording to the network.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
}
