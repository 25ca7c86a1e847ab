//! The command line: argument parsing, dispatch, and turning errors into messages and exit
//! codes. Exit codes: 0 ok; 1 I/O or internal failure; 2 bad input (nothing is written);
//! 3 the run itself failed (unstable, non-finite, step underflow), its report still written.

mod args;
mod bench;
mod error;
mod intervals;
mod merge;
mod model_args;
mod model_flags;
mod modes;
mod named_arg;
mod optimize;
mod report;
mod response;
mod sensitivity;
mod simulate;
mod slurm;
mod sweep;

use clap::Parser;

pub use args::{
    BenchArgs, IntervalsArgs, MergeArgs, ModelArgs, ModesArgs, OptimizeArgs, ReportArgs,
    ResponseArgs, RunArgs, SensitivityArgs, SimulateArgs, SlurmArgs,
};
use args::{Cli, Command};
pub use error::CliError;

/// Exit code of a process ended by a closed pipe (128 + SIGPIPE), as a shell reports it.
const BROKEN_PIPE_EXIT: i32 = 141;

/// A reader that closes stdout early (`| head -1`) ends the printing, not the work: every
/// command writes its files before it prints, and the broken pipe then ends the process
/// quietly, as it ends any Unix tool, instead of with a panic.
fn quiet_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let text = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if text.contains("failed printing to stdout") && text.contains("Broken pipe") {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        default(info);
    }));
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    quiet_broken_pipe();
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
    if let Err(e) = gearsweep::command::choose_cpu_path() {
        eprintln!("Error: {e}");
        return 2;
    }
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Keys { json } => {
            let keys = gearsweep::command::keys::keys();
            match json {
                true => println!(
                    "{}",
                    serde_json::to_string_pretty(&keys).expect("serialisable")
                ),
                false => print!("{}", gearsweep::command::keys::table(&keys)),
            }
            Ok(())
        }
        Command::Bench(args) => bench::run(&args),
        Command::Check { study, estimate } => sweep::check(&study, estimate),
        Command::Run(args) => sweep::run(&args),
        Command::Merge(args) => merge::merge(&args),
        Command::Slurm(args) => slurm::run(&args),
        Command::Modes(args) => modes::run(&args),
        Command::Intervals(args) => intervals::run(&args),
        Command::Sensitivity(args) => sensitivity::run(&args),
        Command::Optimize(args) => optimize::run(&args),
        Command::Report(args) => report::run(&args),
        Command::Response(args) => response::run(&args),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("Error: {e}");
            e.exit_code()
        }
    }
}
