//! An optimization as every frontend runs it: the driver's loop on the current rayon pool,
//! then its answer written whole (tables, optimum.json, charts). The verdict on the answer
//! is [`Optimization::verdict`], which a frontend asks after showing the answer.

use crate::design_loop::{Event, Finished, Optimization};

use super::figures::optimize_charts;
use super::CommandError;

/// Runs a prepared optimization; an answer is written into its folder before it is
/// returned (a round asked by `--ask` is written by the loop itself).
pub fn run_and_write(
    opt: &Optimization,
    on: &mut dyn FnMut(Event),
) -> Result<Finished, CommandError> {
    let finished = opt.run(on)?;
    if let Finished::Answered(answer) = &finished {
        opt.write(answer)?;
        optimize_charts(opt.out(), &opt.spec, &answer.outcome, opt.brute.as_ref())?;
    }
    Ok(finished)
}
