//! The command line: argument parsing, dispatch, and turning errors into messages and exit
//! codes. Exit codes: 0 ok; 1 I/O or internal failure; 2 bad input (nothing is written);
//! 3 the run itself failed (unstable, non-finite, step underflow), its report still written.

mod bench;
mod charts;
mod dataset;
mod modes;
mod optimize;
mod output;
mod plot;
mod shard;
mod simulate;
mod slurm;
mod sweep;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use thiserror::Error;

use gearsweep::model::{ParamKey, Preset};
use gearsweep::simulation::RunStatus;

#[derive(Parser)]
#[command(
    name = "gearsweep",
    version,
    about = "Torsional dynamics of two-stage spur gearboxes: the seed paper's six-DOF model, its spectra and modes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one gearbox and analyse its spectrum (seed sections 4-5).
    Simulate(Box<SimulateArgs>),
    /// List the canonical parameter keys with their units and the seed preset's values.
    Keys,
    /// Time the seed's 100 s run with each solver and print medians.
    Bench(BenchArgs),
    /// Validate a study file and print its variants and axes.
    Check {
        /// Study file (TOML).
        study: PathBuf,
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
    /// Fit a surrogate to a study's results and find the design that minimises its metric
    /// away from resonance (the study's [optimize] section).
    Optimize(OptimizeArgs),
}

#[derive(Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Driver speed range MIN:MAX, rpm [default: nominal speed -30 % to +30 %].
    #[arg(long, value_name = "MIN:MAX")]
    pub speed_range: Option<String>,
    /// Mesh harmonics drawn and checked.
    #[arg(long, default_value_t = 5)]
    pub harmonics: u32,
    /// Speeds of the Floquet stability scan (0: none).
    #[arg(long, default_value_t = 121, value_name = "N")]
    pub stability_points: usize,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Also write modes.json and campbell.png into DIR.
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

/// The gearbox a command works on: a preset, overrides and the model policies.
#[derive(Args)]
pub struct ModelArgs {
    /// Starting gearbox.
    #[arg(long, default_value = "seed")]
    pub preset: String,
    /// Override a parameter, e.g. --set shaft1.stiffness=9000 (repeatable; see `gearsweep keys`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Mesh stiffness phase: time (seed eq. 3) or rotation (follows the pinion) [default: time].
    #[arg(long, value_name = "PHASE")]
    pub mesh_phase: Option<String>,
    /// Driver: torque (the seed), induction_motor (linear slip, see driver.rated_slip) or
    /// prescribed_speed [default: torque].
    #[arg(long, value_name = "MODEL")]
    pub driver: Option<String>,
    /// Mesh stiffness shape: sinusoid (seed eq. 3), rectangular (single/double contact from
    /// the contact ratio; see gear.pressure_angle_deg, gear.addendum, profile_shift.*) or
    /// contact_length (contact-line length, spur or helical; see mesh*.helix_angle_deg,
    /// mesh*.face_width, mesh.fourier_terms) [default: sinusoid].
    #[arg(long, value_name = "SHAPE")]
    pub mesh_shape: Option<String>,
    /// Mean mesh stiffness: given (mesh1.stiffness, mesh2.stiffness) or iso6336 (ISO 6336-1
    /// method B from the geometry; needs mesh*.face_width) [default: given].
    #[arg(long, value_name = "SOURCE")]
    pub mesh_stiffness: Option<String>,
    /// Load: torque (the seed) or fan (torque ~ speed^n, see load.speed_exponent)
    /// [default: torque].
    #[arg(long, value_name = "MODEL")]
    pub load: Option<String>,
}

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Simulated time, s [default: 100].
    #[arg(long, value_name = "S")]
    pub t_end: Option<f64>,
    /// Time discarded before the steady window, s [default: t_end - nfft/sample_rate].
    #[arg(long, value_name = "S")]
    pub t_settle: Option<f64>,
    /// Integration method: rk45 or bdf [default: rk45].
    #[arg(long, value_name = "METHOD")]
    pub method: Option<String>,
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
    /// Time series written with --out: window (the FFT window) or full (every sample) [default: window].
    #[arg(long, value_name = "POLICY")]
    pub series: Option<String>,
    /// Amplitude axis of the plots: log or linear [default: log].
    #[arg(long, value_name = "SCALE", default_value = "log")]
    pub plot_scale: String,
    /// Print one JSON object on stdout instead of the text summary.
    #[arg(long)]
    pub json: bool,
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
}

/// Why the command failed, with its exit code.
#[derive(Debug, Error)]
pub enum CliError {
    /// Bad input: nothing was run or written.
    #[error("{0}")]
    Input(String),
    /// The run ended early; its report was still printed or written.
    #[error("the run ended with status '{}': {reason}", status.name())]
    RunFailed { status: RunStatus, reason: String },
    /// Writing output failed.
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Internal(String),
}

impl CliError {
    pub fn input(e: impl std::fmt::Display) -> CliError {
        CliError::Input(e.to_string())
    }

    fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::RunFailed { .. } => 3,
            CliError::Io { .. } | CliError::Internal(_) => 1,
        }
    }
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return 0;
            }
            let text = e.render().to_string();
            let text = text.strip_prefix("error: ").unwrap_or(&text);
            eprintln!("Error: {}", text.trim_end());
            return 2;
        }
    };
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Keys => {
            print_keys();
            Ok(())
        }
        Command::Bench(args) => bench::run(&args),
        Command::Check { study } => sweep::check(&study),
        Command::Run(args) => sweep::run(&args),
        Command::Merge(args) => sweep::merge(&args),
        Command::Slurm(args) => slurm::run(&args),
        Command::Modes(args) => modes::run(&args),
        Command::Optimize(args) => optimize::run(&args),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("Error: {e}");
            e.exit_code()
        }
    }
}

fn print_keys() {
    let seed = Preset::Seed.params();
    println!("{:<32} {:>12}  {:<10} meaning", "key", "seed", "unit");
    for key in ParamKey::ALL {
        let value = key
            .get(&seed)
            .map_or_else(|| "-".to_string(), |v| format!("{v}"));
        println!(
            "{:<32} {:>12}  {:<10} {}",
            key.name(),
            value,
            key.unit(),
            key.description()
        );
    }
}
