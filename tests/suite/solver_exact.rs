//! Both solvers against the exact solution of the time-invariant gearbox (kv = 0), which is
//! linear with constant coefficients and solved exactly by the matrix exponential.

use crate::common;

use std::ops::ControlFlow;

use common::{disturbed_state, seed_with_kv, ExactLti};
use gearsweep::model::State;
use gearsweep::solver::{integrate, Bdf, Dop853, Rk45, SampleGrid, Stepper, StepperOptions};

/// Largest error of a solve against the exact solution on a 2 kHz grid over 50 ms, each
/// component scaled by atol + rtol * (its largest magnitude over the run): a global error in
/// units of the requested tolerance.
fn worst_error<St: Stepper<12>>(
    mut stepper: St,
    exact: &ExactLti,
    x0: &State,
    rtol: f64,
    atol: f64,
) -> f64 {
    let t_end = 0.05;
    let grid = SampleGrid::covering(0.0, t_end, 2000.0);
    let reference: Vec<State> = (0..grid.count)
        .map(|k| exact.at(x0, grid.time(k)))
        .collect();
    let magnitude = reference
        .iter()
        .fold(State::zeros(), |m, r| m.zip_map(r, |a, b| a.max(b.abs())));
    let mut worst: f64 = 0.0;
    let outcome = integrate(&mut stepper, t_end, &grid, 10_000_000, |k, _, y| {
        let scale = magnitude.map(|m| atol + rtol * m);
        worst = worst.max(common::rms_scaled(&(y - reference[k]), &scale));
        ControlFlow::Continue(())
    });
    assert!(
        outcome.termination.is_completed(),
        "{:?}",
        outcome.termination
    );
    assert_eq!(outcome.samples, grid.count);
    worst
}

fn opts(rtol: f64, atol: f64) -> StepperOptions {
    StepperOptions {
        rtol,
        atol,
        ..StepperOptions::default()
    }
}

#[test]
fn the_exact_reference_is_a_semigroup() {
    // exp(A (s + t)) = exp(A t) exp(A s): the reference itself is accurate.
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    let direct = exact.at(&x0, 0.05);
    let chained = exact.at(&exact.at(&x0, 0.0213), 0.05 - 0.0213);
    let scale = direct.amax();
    assert!(
        (direct - chained).amax() < 1e-11 * scale,
        "{:e}",
        (direct - chained).amax()
    );
}

#[test]
fn rk45_matches_the_exact_solution_to_its_tolerance() {
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    for (rtol, atol) in [(1e-6, 1e-9), (1e-9, 1e-12)] {
        let e = worst_error(
            Rk45::new(&g, 0.0, x0, opts(rtol, atol)),
            &exact,
            &x0,
            rtol,
            atol,
        );
        eprintln!("rk45 rtol {rtol:e}: worst scaled global error {e:.3}");
        // Global error is a modest multiple of the local tolerance over these ~2000 steps.
        assert!(e < 20.0, "rtol {rtol}: scaled error {e}");
    }
}

#[test]
fn bdf_matches_the_exact_solution_to_its_tolerance() {
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    for (rtol, atol) in [(1e-6, 1e-9), (1e-8, 1e-11)] {
        let e = worst_error(
            Bdf::new(&g, 0.0, x0, opts(rtol, atol)),
            &exact,
            &x0,
            rtol,
            atol,
        );
        eprintln!("bdf rtol {rtol:e}: worst scaled global error {e:.3}");
        // BDF accumulates more phase error per cycle than RK45 over these ~170 cycles of
        // the highest mode (SciPy's BDF behaves alike), hence the wider bound.
        assert!(e < 250.0, "rtol {rtol}: scaled error {e}");
    }
}

#[test]
fn tightening_the_tolerance_shrinks_the_true_error() {
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    // Measure in absolute terms so the two runs are compared on one scale.
    let abs_err = |rtol: f64, bdf: bool| {
        let o = opts(rtol, rtol * 1e-3);
        let e = if bdf {
            worst_error(Bdf::new(&g, 0.0, x0, o), &exact, &x0, 0.0, 1.0)
        } else {
            worst_error(Rk45::new(&g, 0.0, x0, o), &exact, &x0, 0.0, 1.0)
        };
        e
    };
    for bdf in [false, true] {
        let coarse = abs_err(1e-5, bdf);
        let fine = abs_err(1e-8, bdf);
        // Tolerance proportionality: 1000x tighter must buy at least 100x accuracy.
        eprintln!("bdf={bdf}: max abs error {coarse:.3e} at rtol 1e-5, {fine:.3e} at 1e-8");
        assert!(fine < coarse / 100.0, "bdf={bdf}: {coarse:e} -> {fine:e}");
    }
}

#[test]
fn the_static_operating_state_is_an_exact_equilibrium() {
    // With constant mesh stiffness the start state must not move at all.
    let g = seed_with_kv(0.0);
    let x0 = g.initial_state();
    let mut s = Rk45::new(&g, 0.0, x0, opts(1e-10, 1e-14));
    let grid = SampleGrid::covering(0.0, 0.2, 1000.0);
    let mut worst: f64 = 0.0;
    integrate(&mut s, 0.2, &grid, 1_000_000, |_, _, y| {
        worst = worst.max((y - x0).amax());
        ControlFlow::Continue(())
    });
    assert!(worst < 1e-12, "drift {worst:e}");
}

#[test]
fn dop853_matches_the_exact_solution_to_its_tolerance_and_needs_fewer_steps() {
    // The dense output is what the 2 kHz grid reads, so this checks the seventh-order
    // interpolant as much as the eighth-order steps.
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    for (rtol, atol) in [(1e-6, 1e-9), (1e-9, 1e-12)] {
        let st = Dop853::new(&g, 0.0, x0, opts(rtol, atol));
        let e = worst_error(st, &exact, &x0, rtol, atol);
        eprintln!("dop853 rtol {rtol:e}: worst scaled global error {e:.3}");
        assert!(e < 20.0, "rtol {rtol}: scaled error {e}");
    }
    // Tolerance proportionality, as for RK45.
    let abs_err = |rtol: f64| {
        let st = Dop853::new(&g, 0.0, x0, opts(rtol, rtol * 1e-3));
        worst_error(st, &exact, &x0, 0.0, 1.0)
    };
    let (coarse, fine) = (abs_err(1e-5), abs_err(1e-8));
    assert!(fine < coarse / 100.0, "{coarse:e} -> {fine:e}");
    // At rtol 1e-9 the eighth-order method takes far fewer evaluations than RK45.
    let evals = |dop: bool| {
        let grid = SampleGrid::covering(0.0, 0.05, 2000.0);
        let o = opts(1e-9, 1e-12);
        let keep = |_: usize, _: f64, _: &State| ControlFlow::Continue(());
        if dop {
            integrate(
                &mut Dop853::new(&g, 0.0, x0, o),
                0.05,
                &grid,
                10_000_000,
                keep,
            )
        } else {
            integrate(
                &mut Rk45::new(&g, 0.0, x0, o),
                0.05,
                &grid,
                10_000_000,
                keep,
            )
        }
        .stats
        .rhs_evals
    };
    let (dop, rk) = (evals(true), evals(false));
    eprintln!("rtol 1e-9 over 50 ms: dop853 {dop} evaluations, rk45 {rk}");
    assert!(2 * dop < rk, "dop853 {dop} vs rk45 {rk}");
}

/// Two copies of the gearbox's state interleaved (entry 2 i + s is component i of copy s), the
/// second copy at rest.
struct TwoCopies<'a>(&'a gearsweep::model::Gearbox);

impl gearsweep::solver::OdeSystem<24> for TwoCopies<'_> {
    fn rhs(&self, t: f64, y: &nalgebra::SVector<f64, 24>) -> nalgebra::SVector<f64, 24> {
        let mut out = nalgebra::SVector::<f64, 24>::zeros();
        for s in 0..2 {
            let x = State::from_fn(|i, _| y[2 * i + s]);
            // The copy at rest stays at rest: the gearbox's derivative less its forcing.
            let d = if s == 0 {
                self.0.rhs(t, &x)
            } else {
                self.0.state_matrix(t) * x
            };
            for i in 0..12 {
                out[2 * i + s] = d[i];
            }
        }
        out
    }
    fn jacobian(&self, _t: f64, _y: &nalgebra::SVector<f64, 24>) -> nalgebra::SMatrix<f64, 24, 24> {
        unreachable!("DOP853 is explicit")
    }
}

#[test]
fn the_interleaved_norm_holds_each_solution_to_its_own_tolerance() {
    // Beside a copy at rest, a solution must take exactly the steps it takes alone, to the
    // bit: its own norm decides and the zeros' norm is 0. The RMS over both would be the
    // solo norm over sqrt 2, a longer step and other values.
    use gearsweep::solver::ErrorNorm;
    let g = seed_with_kv(0.2);
    let x0 = disturbed_state(&g);
    let (t_end, o) = (0.02, opts(1e-8, 1e-11));
    let mut solo = Dop853::new(&g, 0.0, x0, o);
    while solo.t() < t_end {
        solo.step(t_end).unwrap();
    }
    let joint0 =
        nalgebra::SVector::<f64, 24>::from_fn(|k, _| if k % 2 == 0 { x0[k / 2] } else { 0.0 });
    let run = |norm: ErrorNorm| {
        let sys = TwoCopies(&g);
        let opts = StepperOptions {
            error_norm: norm,
            ..o
        };
        let mut joint = Dop853::new(&sys, 0.0, joint0, opts);
        while joint.t() < t_end {
            joint.step(t_end).unwrap();
        }
        (*joint.y(), joint.stats())
    };
    let (y, stats) = run(ErrorNorm::Interleaved { solutions: 2 });
    assert_eq!(stats.steps, solo.stats().steps);
    assert_eq!(stats.rejected_steps, solo.stats().rejected_steps);
    for i in 0..12 {
        assert_eq!(y[2 * i].to_bits(), solo.y()[i].to_bits(), "component {i}");
        assert_eq!(y[2 * i + 1], 0.0);
    }
    let (_, rms) = run(ErrorNorm::Rms);
    assert!(
        rms.steps < stats.steps,
        "{} against {}",
        rms.steps,
        stats.steps
    );
}
