//! [`LANES`] runs at once: [`simulate_lanes`] integrates gearboxes that RK45 runs and
//! [`GearboxLanes`] takes together in SIMD lanes (`solver::lanes`), each bit for bit as
//! [`simulate`] would run it alone; any other group is simulated one by one.

use std::time::Instant;

use super::report::SimulationReport;
use super::run::{resolve_method, simulate, Run};
use super::settings::SimulationSettings;
use crate::modal::ModalError;
use crate::model::{lanes::GearboxLanes, Gearbox};
use crate::solver::lanes::{integrate_lanes, LANES};
use crate::solver::Method;

/// [`simulate`] of each gearbox, their integrations run together where they can be (the
/// same reports; the lanes' wall time is shared out equally among them).
pub fn simulate_lanes(
    gearboxes: [&Gearbox; LANES],
    settings: &SimulationSettings,
) -> [Result<SimulationReport, ModalError>; LANES] {
    // Decided before any run is prepared, so that a group run one by one analyses its modes
    // once.
    let o = settings.options();
    let together = |g: &&Gearbox| {
        let method = resolve_method(g, o.method, o.series, &mut Vec::new());
        method == Method::Rk45 && GearboxLanes::takes(g)
    };
    if !gearboxes.iter().all(together) {
        return gearboxes.map(|g| simulate(g, settings));
    }
    let prepared = gearboxes.map(|g| Run::prepare(g, settings));
    if prepared.iter().any(Result::is_err) {
        // A modal failure (rare) is reported as simulate reports it: every one run alone.
        return gearboxes.map(|g| simulate(g, settings));
    }
    let mut runs = prepared.map(|r| r.expect("every run was prepared"));
    let grid = runs[0].grid;
    let started = Instant::now();
    let outcomes = {
        let (mut observe, mut on_step) = unzip(runs.each_mut().map(|r| r.observers()));
        integrate_lanes(
            &GearboxLanes::new(gearboxes),
            gearboxes,
            gearboxes.map(Gearbox::initial_state),
            settings.stepper_options(),
            o.t_end,
            &grid,
            o.max_steps,
            &mut observe,
            &mut on_step,
        )
    };
    let wall_s = started.elapsed().as_secs_f64() / LANES as f64;
    let mut outcomes = outcomes.into_iter();
    runs.map(|run| Ok(run.finish(outcomes.next().expect("an outcome per lane"), wall_s)))
}

/// An array of pairs as a pair of arrays.
fn unzip<A, B, const L: usize>(pairs: [(A, B); L]) -> ([A; L], [B; L]) {
    let (a, b): (Vec<A>, Vec<B>) = pairs.into_iter().unzip();
    (to_array(a), to_array(b))
}

fn to_array<T, const L: usize>(v: Vec<T>) -> [T; L] {
    match v.try_into() {
        Ok(x) => x,
        Err(_) => unreachable!("L items in, L out"),
    }
}
