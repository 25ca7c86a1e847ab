//! A trial step whose stages overflow is rejected and retried smaller, as SciPy does; a run
//! fails as non-finite only when no step size down to the floor gives a finite solution.
//! Every stepper, the lanes, and the fan case that DOP853 used to fail at t = 0.

use std::ops::ControlFlow;

use nalgebra::{SMatrix, SVector};

use gearsweep::model::{Dof, LoadModel, ParamKey, Preset};
use gearsweep::simulation::{simulate, RunStatus, Signal, SimulationOptions};
use gearsweep::solver::lanes::{integrate_lanes, LaneSystem, Lanes};
use gearsweep::solver::{
    integrate, Bdf, Dop853, Method, OdeSystem, Rk45, SampleGrid, Stepper, StepperOptions,
    Termination,
};

/// y' = -C y^2 from y(0) = 1: y = 1 / (1 + C t). A first step of 1 s drives the trial
/// stages through -2e6, -4e18, ... past f64's range within one attempt.
const C: f64 = 1e6;
const T_END: f64 = 1.0;

struct Quadratic;

impl OdeSystem<1> for Quadratic {
    fn rhs(&self, _t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::from([-C * y[0] * y[0]])
    }
    fn jacobian(&self, _t: f64, y: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[-2.0 * C * y[0]]])
    }
}

impl LaneSystem<1, 4> for Quadratic {
    fn rhs_lanes(&self, _t: &[f64; 4], y: &Lanes<1, 4>) -> Lanes<1, 4> {
        [std::array::from_fn(|l| -C * y[0][l] * y[0][l])]
    }
}

/// The whole interval as the first step: its trial overflows.
fn huge_first_step() -> StepperOptions {
    StepperOptions {
        first_step: Some(T_END),
        ..StepperOptions::default()
    }
}

fn exact(t: f64) -> f64 {
    1.0 / (1.0 + C * t)
}

/// y(T_END) within ten times the default tolerances' scale there (atol 1e-9 dominates).
fn within_tolerance(y: f64) -> bool {
    let o = StepperOptions::default();
    (y - exact(T_END)).abs() < 10.0 * (o.atol + o.rtol * exact(T_END))
}

/// Runs `stepper` to T_END; asserts it completed, retried at least once, and ends on the
/// exact solution to its tolerance.
fn assert_recovers<St: Stepper<1>>(name: &str, mut stepper: St) {
    let grid = SampleGrid::covering(0.0, T_END, 10.0);
    let mut last = f64::NAN;
    let out = integrate(&mut stepper, T_END, &grid, 10_000_000, |_, _, y| {
        last = y[0];
        ControlFlow::Continue(())
    });
    assert!(
        out.termination.is_completed(),
        "{name}: {:?} after {:?}",
        out.termination,
        out.stats
    );
    assert!(
        out.stats.rejected_steps > 0,
        "{name}: the first trial was taken"
    );
    assert!(
        within_tolerance(last),
        "{name}: y(1) = {last}, exact {}",
        exact(T_END)
    );
}

#[test]
fn rk45_retries_an_overflowing_trial_step_smaller() {
    let y0 = SVector::from([1.0]);
    assert_recovers("rk45", Rk45::new(&Quadratic, 0.0, y0, huge_first_step()));
}

#[test]
fn dop853_retries_an_overflowing_trial_step_smaller() {
    let y0 = SVector::from([1.0]);
    assert_recovers(
        "dop853",
        Dop853::new(&Quadratic, 0.0, y0, huge_first_step()),
    );
}

#[test]
fn bdf_retries_an_overflowing_first_step_smaller() {
    // BDF's Newton already counted an overflowing right-hand side as a failed iteration (and
    // halved the step); an iterate or error norm that overflows now does the same.
    let y0 = SVector::from([1.0]);
    assert_recovers("bdf", Bdf::new(&Quadratic, 0.0, y0, huge_first_step()));
}

#[test]
fn an_overflowing_trial_step_is_retried_smaller_in_every_lane() {
    let grid = SampleGrid::covering(0.0, T_END, 10.0);
    let mut last = [f64::NAN; 4];
    let mut slots = last.iter_mut();
    let mut observe: [_; 4] = std::array::from_fn(|_| {
        let slot = slots.next().expect("four lanes");
        move |_: usize, _: f64, y: &SVector<f64, 1>| {
            *slot = y[0];
            ControlFlow::<String>::Continue(())
        }
    });
    let mut on_step = [(); 4];
    let out = integrate_lanes(
        &Quadratic,
        [&Quadratic; 4],
        [SVector::from([1.0]); 4],
        huge_first_step(),
        T_END,
        &grid,
        10_000_000,
        &mut observe,
        &mut on_step,
    );
    for (l, o) in out.iter().enumerate() {
        assert!(
            o.termination.is_completed(),
            "lane {l}: {:?}",
            o.termination
        );
        assert!(
            o.stats.rejected_steps > 0,
            "lane {l}: the first trial was taken"
        );
        assert!(within_tolerance(last[l]), "lane {l}: y(1) = {}", last[l]);
    }
}

#[test]
fn a_solution_that_overflows_at_every_step_size_is_non_finite() {
    // y' = y^2 from 1 blows up at t = 1: past it no step size gives a finite solution.
    struct BlowUp;
    impl OdeSystem<1> for BlowUp {
        fn rhs(&self, _t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::from([y[0] * y[0]])
        }
        fn jacobian(&self, _t: f64, y: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::from([[2.0 * y[0]]])
        }
    }
    let y0 = SVector::from([1.0]);
    let opts = StepperOptions::default();
    let grid = SampleGrid::covering(0.0, 2.0, 10.0);
    let run = |mut s: Dop853<BlowUp, 1>| {
        integrate(&mut s, 2.0, &grid, 10_000_000, |_, _, _| {
            ControlFlow::Continue(())
        })
    };
    let out = run(Dop853::new(&BlowUp, 0.0, y0, opts));
    match out.termination {
        Termination::NonFinite { t } | Termination::StepSizeUnderflow { t, .. } => {
            assert!(
                (t - 1.0).abs() < 1e-3,
                "stopped at {t}, the blow-up is at 1"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_fan_started_at_its_equilibrium_runs_with_every_method() {
    // The reported case: constant mesh stiffness (kv = 0) and a fan load, started exactly at
    // equilibrium, so DOP853's first step is huge and its trial stages overflow through the
    // quadratic fan torque. It ended `non_finite at t = 0`; rk45 and bdf ran it.
    let mut p = Preset::Seed.params();
    p.models.load = LoadModel::Fan;
    p.set(ParamKey::MeshKvRatio(1), 0.0);
    p.set(ParamKey::MeshKvRatio(2), 0.0);
    let g = p.validate().unwrap();
    let mut means = Vec::new();
    for method in [Method::Dop853, Method::Rk45, Method::Bdf] {
        let settings = SimulationOptions {
            t_end: 0.5,
            method,
            signal: Signal::Speed(Dof::Load),
            ..Default::default()
        }
        .validate()
        .unwrap();
        let r = simulate(&g, &settings).unwrap();
        assert_eq!(r.status, RunStatus::Ok, "{method:?}: {}", r.status_reason);
        means.push(r.metrics.unwrap().signal_mean);
    }
    // An equilibrium stays one: the three methods agree on the load speed.
    for m in &means[1..] {
        assert!((m - means[0]).abs() < 1e-6 * means[0].abs(), "{means:?}");
    }
    if let Some(dop853) = means.first() {
        let nominal = g.nominal_speeds()[5];
        assert!(
            (dop853 - nominal).abs() < 1e-6 * nominal,
            "{dop853} against {nominal}"
        );
    }
}

#[test]
fn the_switched_loop_retries_an_overflowing_trial_step_too() {
    // The same start with 50 um of backlash runs on the switched (contact-event) loop, which
    // takes its steps from the same steppers: it ended non-finite at t = 0 as well.
    let mut p = Preset::Seed.params();
    p.models.load = LoadModel::Fan;
    for mesh in 1..=2 {
        p.set(ParamKey::MeshKvRatio(mesh), 0.0);
        p.set(ParamKey::MeshBacklash(mesh), 5e-5);
    }
    let g = p.validate().unwrap();
    assert!(g.has_backlash());
    let settings = SimulationOptions {
        t_end: 0.5,
        method: Method::Dop853,
        ..Default::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&g, &settings).unwrap();
    assert_eq!(r.status, RunStatus::Ok, "{}", r.status_reason);
    assert!(r.solver.stats.rejected_steps > 0, "{:?}", r.solver.stats);
}
