//! The command line's arguments. Every choice among named values (preset, model policies,
//! solver, policies of the output) is parsed by [`named`], so its possible values, their
//! help and the default come from the enum's one declaration.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use gearsweep::model::Preset;
use gearsweep::simulation::SeriesPolicy;
use gearsweep::solver::Method;

use super::model_flags::ModelFlags;
use super::named_arg::named;
use gearsweep::chart::spectrum::AmplitudeScale;

#[derive(Parser)]
#[command(
    name = "gearsweep",
    version,
    about = "Torsional dynamics of two-stage spur gearboxes: the seed paper's six-DOF model, its spectra and modes"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate one gearbox and analyse its spectrum (seed sections 4-5).
    Simulate(Box<SimulateArgs>),
    /// List the canonical parameter keys with their units and the seed preset's values.
    Keys {
        /// Print the keys as JSON (name, unit, seed, range, description) instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Time the seed's 100 s run with each solver and print medians.
    Bench(BenchArgs),
    /// Validate a study file and print its variants and axes.
    Check {
        /// Study file (TOML).
        study: PathBuf,
        /// Also time a few variants and estimate the run time on this machine.
        #[arg(long)]
        estimate: bool,
    },
    /// Run every variant of a study into a Parquet dataset.
    Run(RunArgs),
    /// Combine the shard=I folders of a sharded run into one dataset.
    Merge(MergeArgs),
    /// Write (and with --submit submit) a Slurm job array running a study's shards, and a
    /// merge job chained after it.
    Slurm(SlurmArgs),
    /// Natural frequencies, the Campbell diagram and its crossing speeds, and Floquet
    /// stability over a speed range.
    Modes(ModesArgs),
    /// The intervals of a stiffness or inertia, the others held, where every critical mode
    /// keeps the margin from every mesh harmonic over the speed range (exact, by bisection).
    Intervals(IntervalsArgs),
    /// Sobol indices (first order and total, with bootstrap intervals) of a Saltelli study's
    /// metrics, read from its dataset.
    Sensitivity(SensitivityArgs),
    /// Fit a surrogate to a study's results and find the design that minimises its metric
    /// away from resonance (the study's [optimize] section).
    Optimize(OptimizeArgs),
    /// The speed response: the periodic orbit continued in speed through its folds (stable
    /// and unstable branches, bifurcations) and a run-up and a run-down in time with their
    /// jumps; with backlash, the nonlinear frequency response.
    Response(ResponseArgs),
    /// One self-contained HTML page of a dataset and the analyses beside it
    /// (DIR/report/index.html): the study, each metric against each axis, failures, the
    /// base design's modes, intervals, sensitivity and the optimum.
    Report(ReportArgs),
}

#[derive(Args)]
pub struct ReportArgs {
    /// Dataset directory written by `gearsweep run`.
    pub dir: PathBuf,
    /// Columns to plot (repeat; default: dynamic_factor_max, critical_margin, signal_rms).
    #[arg(long = "metric", value_name = "NAME")]
    pub metrics: Vec<String>,
    /// The study file the dataset was run from [default: DIR/study.toml, its copy]; needed
    /// when the study reads input files (torque histories), which are found beside it.
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Open the page with the system's browser (xdg-open or open) when there is one.
    #[arg(long)]
    pub open: bool,
}

#[derive(Args)]
pub struct ResponseArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Driver speed range MIN:MAX, rpm [default: nominal speed -30 % to +30 %].
    #[arg(long, value_name = "MIN:MAX")]
    pub speed_range: Option<String>,
    /// Points across the range: the continuation steps at most 1/N of it, the sweeps have N
    /// speed bins.
    #[arg(long, default_value_t = gearsweep::command::response::DEFAULT_POINTS, value_name = "N")]
    pub points: usize,
    /// Duration of each run-up and run-down, s (0: none). Slower sweeps jump closer to the
    /// folds.
    #[arg(long, default_value_t = gearsweep::command::response::DEFAULT_SWEEP_TIME, value_name = "S", allow_negative_numbers = true)]
    pub sweep_time: f64,
    /// Longest period of the branches traced, in mesh periods: period doublings are followed
    /// up to it, and the attractor search looks for orbits up to it.
    #[arg(long, default_value_t = gearsweep::command::response::DEFAULT_MAX_PERIOD, value_name = "N")]
    pub max_period: usize,
    /// Speeds, evenly spaced in the range, where the attractor search looks for orbits on no
    /// traced branch (isolated branches), each then continued (about a second of one core
    /// each, run beside the primary branch; 0: none).
    #[arg(long, default_value_t = gearsweep::command::response::DEFAULT_SEARCH_POINTS, value_name = "N")]
    pub search_points: usize,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Also write response.json and response.png into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The excitation orders of a resonance margin.
#[derive(Args)]
pub struct OrderArgs {
    /// Mesh harmonics 1..H of both meshes among the excitations.
    #[arg(long, default_value_t = gearsweep::campbell::DEFAULT_MESH_HARMONICS, value_name = "H")]
    pub harmonics: u32,
    /// Shaft orders 1..N of all three shafts among the excitations (0: none).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub shaft_orders: u32,
    /// Sidebands h f_m +- k f_r of every mesh harmonic by the mesh's shafts, k = 1..N (0: none).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub sidebands: u32,
    /// The tooth-repeat frequency of each stage among the excitations.
    #[arg(long)]
    pub tooth_repeat: bool,
}

impl OrderArgs {
    /// The checked orders, or an input error naming the flag.
    pub fn orders(&self) -> Result<gearsweep::campbell::ExcitationOrders, super::CliError> {
        use gearsweep::campbell::{ExcitationOrders, OrdersError};
        ExcitationOrders {
            mesh_harmonics: self.harmonics,
            shaft_orders: self.shaft_orders,
            sidebands: self.sidebands,
            tooth_repeat: self.tooth_repeat,
        }
        .checked()
        .map_err(|e| {
            let flag = match e {
                OrdersError::MeshHarmonics(_) => "--harmonics",
                OrdersError::ShaftOrders(_) => "--shaft-orders",
                OrdersError::Sidebands(_) => "--sidebands",
            };
            super::CliError::Input(format!("{flag}: {e}"))
        })
    }
}

#[derive(Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Driver speed range MIN:MAX, rpm [default: nominal speed -30 % to +30 %].
    #[arg(long, value_name = "MIN:MAX")]
    pub speed_range: Option<String>,
    #[command(flatten)]
    pub orders: OrderArgs,
    /// Share of a mode's strain energy in the meshes (0-1) from which it counts for the
    /// critical resonance margin (0: every mode).
    #[arg(long, default_value_t = gearsweep::study::DEFAULT_CRITICAL_ENERGY, value_name = "SHARE")]
    pub critical_energy: f64,
    /// Speeds of the Floquet stability scan (0: none).
    #[arg(long, default_value_t = gearsweep::command::modes::DEFAULT_STABILITY_POINTS, value_name = "N")]
    pub stability_points: usize,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Also write modes.json and campbell.png into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Args)]
pub struct SensitivityArgs {
    /// Study file (TOML) with [sampling] method = "saltelli", already run with `gearsweep run`.
    pub study: PathBuf,
    /// Dataset directory [default: the study's output.dir].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// A metric column to analyse (repeatable) [default: dynamic_factor_max, critical_margin].
    #[arg(long, value_name = "NAME")]
    pub metric: Vec<String>,
    /// Bootstrap resamples of the confidence intervals.
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub bootstrap: usize,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Where sensitivity.json and sobol_<metric>.png go [default: DATA/sensitivity].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Args)]
pub struct IntervalsArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The keys to find intervals of, comma-separated (shaft and mesh stiffnesses, inertias).
    #[arg(long, value_name = "KEY[,KEY...]", required = true)]
    pub vary: String,
    /// Values searched for a key, KEY=MIN:MAX (repeatable) [default: base / 4 to base x 4].
    #[arg(long, value_name = "KEY=MIN:MAX")]
    pub range: Vec<String>,
    /// Driver speed range MIN:MAX, rpm [default: nominal speed -30 % to +30 %].
    #[arg(long, value_name = "MIN:MAX")]
    pub speed_range: Option<String>,
    /// Required relative margin between a natural frequency and an excitation, 0-1.
    #[arg(long, default_value_t = gearsweep::intervals::DEFAULT_MARGIN, value_name = "M")]
    pub margin: f64,
    #[command(flatten)]
    pub orders: OrderArgs,
    /// Share of a mode's strain energy in the meshes (0-1) from which it counts (0: every mode).
    #[arg(long, default_value_t = gearsweep::study::DEFAULT_CRITICAL_ENERGY, value_name = "SHARE")]
    pub critical_energy: f64,
    /// Relative tolerance of every interval end and map boundary point.
    #[arg(long, default_value_t = gearsweep::intervals::DEFAULT_TOLERANCE, value_name = "TOL")]
    pub tolerance: f64,
    /// Grid points per axis of the margin map (drawn when --vary names two keys).
    #[arg(long, default_value_t = gearsweep::intervals::DEFAULT_MAP_POINTS, value_name = "N")]
    pub map_points: usize,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Also write intervals.json (and margin_map.png for two keys) into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Args)]
pub struct OptimizeArgs {
    /// Study file (TOML) with an [optimize] section, already run with `gearsweep run`.
    pub study: PathBuf,
    /// Dataset directory [default: the study's output.dir].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Where optimum.json, candidates.parquet and parity.png go [default: DATA/optimize].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads for the true-model evaluations [default: all logical CPUs].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// The surrogate, overriding the study's `optimize.surrogate` (default kriging): kriging
    /// (global search) or quadratic (fast local refinement).
    #[arg(long, value_name = "KIND")]
    pub surrogate: Option<String>,
    /// A brute-force dataset over the same variables: report how far the answer is from
    /// its best feasible design.
    #[arg(long, value_name = "DIR")]
    pub compare: Option<PathBuf>,
    /// Kriging, a round at a time: write the next N proposals as a study into --out DIR
    /// (OUT/round-K.toml) and stop; run it with `gearsweep run` or `slurm`, then --tell DIR.
    #[arg(long, value_name = "N")]
    pub ask: Option<usize>,
    /// Kriging: read the results of the round written by --ask into DIR, then write the next
    /// (or, when the loop has ended, the answer into DIR).
    #[arg(long, value_name = "DIR")]
    pub tell: Option<PathBuf>,
    /// Kriging: continue a killed run from OUT/state.json (saved after every round).
    #[arg(long)]
    pub resume: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct RunArgs {
    /// Study file (TOML).
    pub study: PathBuf,
    /// Output directory [default: the study's output.dir].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads [default: all logical CPUs].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Complete an interrupted run: skip the variants already written.
    #[arg(long)]
    pub resume: bool,
    /// Run the I-th of N disjoint slices (0-based) into DIR/shard=I
    /// [default: SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT when set, else
    /// JOB_COMPLETION_INDEX/--shard-count].
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Number of shards N, for a Kubernetes Indexed Job (JOB_COMPLETION_INDEX gives I; set N
    /// to the Job's completions); a check against N otherwise.
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u64>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct SlurmArgs {
    /// Study file (TOML).
    pub study: PathBuf,
    /// Array tasks: the study is cut into this many shards, one per task.
    #[arg(long, value_name = "N")]
    pub tasks: u64,
    /// Slurm partition [default: the cluster's default].
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit of each task, in Slurm's form (MM, HH:MM:SS, D-HH:MM) [default: the
    /// partition's].
    #[arg(long, value_name = "T")]
    pub time: Option<String>,
    /// CPUs of each task; its run uses as many threads.
    #[arg(long, value_name = "C", default_value_t = 1)]
    pub cpus_per_task: u32,
    /// Results directory, on a file system every node sees [default: the study's output.dir].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Submit the array and the merge job with sbatch, and print their job ids.
    #[arg(long)]
    pub submit: bool,
}

#[derive(Args)]
pub struct MergeArgs {
    /// Dataset directory holding shard=I folders.
    pub dir: PathBuf,
}

/// The gearbox a command works on: a preset, overrides and the model policies (one flag per
/// policy, derived from [`Policy`]).
#[derive(Args)]
pub struct ModelArgs {
    /// Starting gearbox.
    #[arg(long, value_parser = named::<Preset>(), default_value_t = Preset::Seed)]
    pub preset: Preset,
    /// Override a parameter, e.g. --set shaft1.stiffness=9000 (repeatable; see `gearsweep keys`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    #[command(flatten)]
    pub models: ModelFlags,
}

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Simulated time, s [default: 100].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub t_end: Option<f64>,
    /// Time discarded before the steady window, s [default: t_end - nfft/sample_rate].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub t_settle: Option<f64>,
    /// Integration method.
    #[arg(long, value_parser = named::<Method>(), default_value_t = Method::Auto)]
    pub method: Method,
    /// Relative tolerance [default: 1e-6].
    #[arg(long, value_name = "R")]
    pub rtol: Option<f64>,
    /// Absolute tolerance on angle (rad) and speed (rad/s) deviations [default: 1e-9].
    #[arg(long, value_name = "A")]
    pub atol: Option<f64>,
    /// Output sample rate, Hz [default: 20000].
    #[arg(long, value_name = "HZ")]
    pub sample_rate: Option<f64>,
    /// FFT length in samples [default: 8192].
    #[arg(long, value_name = "N")]
    pub nfft: Option<usize>,
    /// Signal to analyse: speed.driver|pinion1|gear1|pinion2|gear2|load, mesh1.force, mesh2.force
    /// [default: speed.load].
    #[arg(long, value_name = "NAME")]
    pub signal: Option<String>,
    /// Mesh harmonics reported and labelled [default: 5].
    #[arg(long, value_name = "H")]
    pub harmonics: Option<u32>,
    /// Smallest reported peak relative to the largest [default: 1e-4].
    #[arg(long, value_name = "REL")]
    pub peak_threshold: Option<f64>,
    /// A characteristic frequency is "present" at this multiple of its local noise floor
    /// [default: 10].
    #[arg(long, value_name = "X")]
    pub presence_factor: Option<f64>,
    /// Time series written with --out.
    #[arg(long, value_parser = named::<SeriesPolicy>(), default_value_t = SeriesPolicy::Window)]
    pub series: SeriesPolicy,
    /// Amplitude axis of the plots.
    #[arg(long, value_parser = named::<AmplitudeScale>(), default_value_t = AmplitudeScale::Log)]
    pub plot_scale: AmplitudeScale,
    /// Print one JSON object on stdout instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// With backlash, also find the periodic orbits by shooting from three starts (the
    /// linear orbit, the static state, a separated start): each with its stability and
    /// contact pattern, so coexisting orbits show.
    #[arg(long)]
    pub orbits: bool,
    /// Also write report.json, spectrum.csv, timeseries.csv and two PNG spectra into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Args)]
pub struct BenchArgs {
    /// Timed repetitions per method (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Simulated time per run, s.
    #[arg(long, default_value_t = 100.0)]
    pub t_end: f64,
    /// Backlash of both meshes for the nonlinear timings, m (0: skip them).
    #[arg(long, default_value_t = 50e-6, value_name = "M")]
    pub backlash: f64,
}
