//! `gearsweep bench`: the library's benchmark protocol (`command::bench`), each line printed
//! as it is measured.

use gearsweep::command::bench::{bench, BenchRequest};

use super::{BenchArgs, CliError};

pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let req = BenchRequest {
        repeats: args.repeats,
        t_end: args.t_end,
        backlash_m: args.backlash,
    };
    bench(&req, &mut |line| println!("{line}")).map_err(|e| CliError::library(e.into()))?;
    Ok(())
}
