//! Exact propagation of the linear time-periodic model against direct integration.

use crate::common;

use common::seed_with_kv;
use gearsweep::model::{ParamKey, Preset, State};
use gearsweep::simulation::{simulate, SimulationOptions, SimulationReport};
use gearsweep::solver::{integrate, Method, Rk45, SampleGrid, Stepper, StepperOptions};
use gearsweep::transition::{PeriodFlow, PeriodMap};

fn run(gearbox: &gearsweep::model::Gearbox, o: SimulationOptions) -> SimulationReport {
    simulate(gearbox, &o.validate().unwrap()).unwrap()
}

fn options(method: Method, t_end: f64, rtol: f64) -> SimulationOptions {
    SimulationOptions {
        t_end,
        method,
        rtol,
        atol: rtol * 1e-3,
        ..SimulationOptions::default()
    }
}

/// Largest relative difference of the amplitudes at f_m1, f_m2 and 2 f_m2, and of the two
/// dynamic factors.
fn worst_difference(a: &SimulationReport, b: &SimulationReport) -> f64 {
    let amplitude = |r: &SimulationReport, name: &str| {
        r.characteristic
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("{name} is reported"))
            .amplitude
    };
    let lines = ["f_m1", "f_m2", "2f_m2"]
        .iter()
        .map(|n| (amplitude(a, n) / amplitude(b, n) - 1.0).abs());
    let (da, db) = (a.metrics.as_ref().unwrap(), b.metrics.as_ref().unwrap());
    let factors = (0..2).map(|i| (da.dynamic_factor[i] / db.dynamic_factor[i] - 1.0).abs());
    lines.chain(factors).fold(0.0, f64::max)
}

#[test]
fn the_period_map_carries_any_state_as_a_tight_integration_does() {
    // Ten periods from an arbitrary state: ten matrix-vector products against one RK45
    // integration at rtol 1e-11.
    let g = seed_with_kv(0.2);
    let map = PeriodMap::compute(&g, (1e-10, 1e-14)).unwrap();
    let x0 = State::from_fn(|i, _| 1e-4 * (1.0 + i as f64).sin());
    let mut x = x0;
    for _ in 0..10 {
        x = map.advance(&x);
    }
    // The reference: one RK45 solve from x0 to t at rtol 1e-11.
    let rk45_to = |t_end: f64| {
        let opts = StepperOptions {
            rtol: 1e-11,
            atol: 1e-15,
            ..StepperOptions::default()
        };
        let mut st = Rk45::new(&g, 0.0, x0, opts);
        let none = SampleGrid::new(0.0, 1.0, 0);
        let out = integrate(&mut st, t_end, &none, 10_000_000, |_, _, _| {
            std::ops::ControlFlow::Continue(())
        });
        assert!(out.termination.is_completed());
        *st.y()
    };
    let relative = |a: State, b: State| (a - b).amax() / b.amax();
    let error = relative(x, rk45_to(10.0 * map.period_s));
    assert!(error < 1e-8, "relative error {error:.2e} after ten periods");
    // The one-period solution read at interior phases (as a window's samples are) against the
    // solve stopped there, and the same state reached through the map a period later.
    let flow = PeriodFlow::compute(&g, (1e-10, 1e-14)).unwrap();
    assert_eq!(
        flow.map.monodromy, map.monodromy,
        "keeping the paths changes nothing"
    );
    for fraction in [0.0, 0.37, 0.81, 1.0] {
        let phase = fraction * map.period_s;
        let error = relative(flow.state_at(phase, &x0), rk45_to(phase));
        assert!(
            error < 1e-8,
            "relative error {error:.2e} at phase {fraction} T"
        );
    }
    let later = relative(
        flow.state_at(0.37 * map.period_s, &map.advance(&x0)),
        rk45_to(1.37 * map.period_s),
    );
    assert!(later < 1e-8, "relative error {later:.2e} at 1.37 T");
}

#[test]
fn the_seed_by_exact_propagation_matches_rk45_at_a_tight_tolerance() {
    // 10 s of the seed (the transient long gone): propagation at the default rtol 1e-6
    // against RK45 at 1e-10. The window is read from the one period integrated at 1e-8, so
    // it is closer to the reference than a full RK45 run at 1e-6 (an RK45 window from the
    // propagated state was as far off as that run: 3e-6).
    let g = Preset::Seed.params().validate().unwrap();
    let reference = run(&g, options(Method::Rk45, 10.0, 1e-10));
    let exact = run(&g, options(Method::Transition, 10.0, 1e-6));
    let direct = run(&g, options(Method::Rk45, 10.0, 1e-6));
    assert_eq!(exact.solver.method, Method::Transition);
    let (e, d) = (
        worst_difference(&exact, &reference),
        worst_difference(&direct, &reference),
    );
    assert!(e < 1e-7, "exact propagation differs by {e:.2e}");
    assert!(e < d / 10.0, "propagation {e:.2e} vs full RK45 {d:.2e}");
    // It did far less work: one period's columns plus the window.
    assert!(
        exact.solver.stats.rhs_evals * 5 < direct.solver.stats.rhs_evals,
        "{} vs {} evaluations",
        exact.solver.stats.rhs_evals,
        direct.solver.stats.rhs_evals
    );
}

#[test]
fn the_transient_is_propagated_too() {
    // Window at 0.59 s: the slowest mode's transient is still 2 % of its start there, so a
    // map that carried only the periodic orbit would be far off.
    let g = Preset::Seed.params().validate().unwrap();
    let reference = run(&g, options(Method::Rk45, 1.0, 1e-10));
    let exact = run(&g, options(Method::Transition, 1.0, 1e-8));
    let residual = exact.metrics.as_ref().unwrap().transient_residual;
    assert!(residual > 1e-2, "transient residual {residual}");
    let e = worst_difference(&exact, &reference);
    assert!(e < 1e-6, "differs by {e:.2e}");
}

#[test]
fn an_unstable_variant_diverges_under_propagation_as_it_does_integrated() {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshKvRatioBoth, 0.3)
        .set(ParamKey::SpeedRpm, 1074.0);
    let g = p.validate().unwrap();
    let exact = run(&g, options(Method::Transition, 2.0, 1e-6));
    let direct = run(&g, options(Method::Rk45, 2.0, 1e-6));
    assert_eq!(exact.status.name(), "unstable", "{}", exact.status_reason);
    assert_eq!(direct.status.name(), "unstable");
    let at = |r: &SimulationReport| r.solver.termination.clone();
    let time = |r: &SimulationReport| match at(r) {
        gearsweep::solver::Termination::Stopped { t, .. } => t,
        other => panic!("stopped by the divergence check, not {other:?}"),
    };
    // Checked at period starts: caught within a few periods of the sample-by-sample check.
    let period = g.mesh_period();
    let (te, td) = (time(&exact), time(&direct));
    assert!(
        (te - td).abs() < 5.0 * period,
        "caught at {te:.4} s, integrated at {td:.4} s"
    );
}

#[test]
fn propagation_is_refused_with_a_note_where_the_model_is_not_linear_periodic() {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshBacklashBoth, 50e-6);
    let g = p.validate().unwrap();
    let asked = run(&g, options(Method::Transition, 0.5, 1e-6));
    assert_eq!(asked.solver.method, Method::Rk45);
    assert!(
        asked
            .notes
            .iter()
            .any(|n| n.contains("method transition does not apply")),
        "{:?}",
        asked.notes
    );
    // `auto` picks RK45 silently there, and propagation for the seed.
    let auto = run(&g, options(Method::Auto, 0.5, 1e-6));
    assert_eq!(auto.solver.method, Method::Rk45);
    assert!(!auto.notes.iter().any(|n| n.contains("transition")));
    let seed = Preset::Seed.params().validate().unwrap();
    let auto = run(&seed, options(Method::Auto, 0.5, 1e-6));
    assert_eq!(auto.solver.method, Method::Transition);
}

#[test]
fn a_runs_own_map_gives_the_floquet_verdict_when_it_is_tight_enough() {
    use gearsweep::floquet::{analyse, analyse_with};
    let g = seed_with_kv(0.2);
    let own = analyse(&g).unwrap();
    // rtol 1e-6: the run's map is at 1e-8, tighter than the analysis's 1e-7, so it is used.
    let tight = run(&g, options(Method::Auto, 0.5, 1e-6));
    let reused = analyse_with(&g, tight.period_map.as_ref()).unwrap();
    assert_eq!(reused.rhs_evals, 0, "no second integration");
    let d = (reused.max_modulus - own.max_modulus).abs();
    assert!(
        d < 1e-7,
        "max |mu| {} vs {}",
        reused.max_modulus,
        own.max_modulus
    );
    // rtol 1e-4: its map (1e-6) is looser, so the analysis integrates its own.
    let loose = run(&g, options(Method::Auto, 0.5, 1e-4));
    assert!(loose.period_map.is_some());
    let fresh = analyse_with(&g, loose.period_map.as_ref()).unwrap();
    assert_eq!(fresh, own);
    // Other methods keep no map.
    assert!(run(&g, options(Method::Rk45, 0.5, 1e-6))
        .period_map
        .is_none());
}

#[test]
fn a_run_reads_its_peak_tooth_forces_between_the_samples_by_either_method() {
    // Sampled at exactly four times the first mesh frequency, every mesh cycle is seen at the
    // same four phases (the run's motion is periodic), so a peak read from the samples alone
    // misses the one between them. Integrated or propagated, the window's peaks come from the
    // solution between the samples and agree with the periodic orbit's, found by shooting.
    let g = Preset::Seed.params().validate().unwrap();
    let orbit = gearsweep::floquet::periodic_steady_state(
        &g,
        512,
        gearsweep::simulation::Signal::Speed(gearsweep::model::Dof::Load),
    )
    .unwrap();
    let rate = 4.0 * g.meshes()[0].frequency_hz;
    for method in [Method::Rk45, Method::Transition] {
        let o = SimulationOptions {
            sample_rate_hz: rate,
            nfft: 2048,
            ..options(method, 3.0, 1e-8)
        };
        let r = run(&g, o);
        let m = r.metrics.as_ref().expect("metrics");
        assert!(
            m.transient_residual < 1e-3,
            "{method:?}: {}",
            m.transient_residual
        );
        for i in 0..2 {
            let (a, b) = (m.dynamic_factor[i], orbit.dynamic_factor[i]);
            assert!(
                (a - b).abs() < 1e-3 * b,
                "{method:?} mesh {}: run {a}, orbit {b}",
                i + 1
            );
            // The least force too, to the same share of the swing (integrated runs probe a
            // short step at three points, propagation at nine).
            let (a, b) = (m.mesh_force_min[i], orbit.mesh_force_min[i]);
            assert!(
                (a - b).abs() < 1e-3 * orbit.mesh_force_max[i],
                "{method:?} mesh {} least force: run {a}, orbit {b}",
                i + 1
            );
        }
    }
}
