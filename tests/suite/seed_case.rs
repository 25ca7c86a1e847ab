//! The seed gearbox end to end: energy balance of the simulated motion, RK45 against BDF, and
//! what its steady spectrum contains.

use crate::common;

use std::ops::ControlFlow;

use common::{disturbed_state, seed_with_kv};
use gearsweep::model::{Gearbox, ParamKey, Preset, State, N_DOF};
use gearsweep::simulation::{
    simulate, RunStatus, SeriesPolicy, SimulationOptions, SimulationReport,
};
use gearsweep::solver::{integrate, Method, Rk45, SampleGrid, SolverStats, StepperOptions};

/// Stored energy: kinetic (absolute speeds), shaft strain and mesh strain at k(t).
fn energy(g: &Gearbox, t: f64, x: &State) -> f64 {
    let speeds = g.nominal_speeds();
    let q = &x.as_slice()[..N_DOF];
    let kinetic: f64 = (0..N_DOF)
        .map(|i| 0.5 * g.inertia()[i] * (speeds[i] + x[N_DOF + i]).powi(2))
        .sum();
    let shafts: f64 = g
        .shafts()
        .iter()
        .map(|s| 0.5 * s.stiffness * (q[s.from.index()] - q[s.to.index()]).powi(2))
        .sum();
    let meshes: f64 = g
        .meshes()
        .iter()
        .map(|m| 0.5 * m.stiffness(t) * m.deflection(q).powi(2))
        .sum();
    kinetic + shafts + meshes
}

/// dE/dt from the external work and the shaft dampers, and (second) from the stiffness
/// variation, 1/2 (dk/dt) delta^2.
fn power(g: &Gearbox, t: f64, x: &State) -> (f64, f64) {
    let speeds = g.nominal_speeds();
    let v = |i: usize| speeds[i] + x[N_DOF + i];
    let q = &x.as_slice()[..N_DOF];
    let external = g.driver_torque() * v(0) - g.load_torque() * v(5);
    let dissipated: f64 = g
        .shafts()
        .iter()
        .map(|s| s.damping * (v(s.from.index()) - v(s.to.index())).powi(2))
        .sum();
    let parametric: f64 = g
        .meshes()
        .iter()
        .map(|m| {
            let dk = m.variation
                * std::f64::consts::TAU
                * m.frequency_hz
                * (std::f64::consts::TAU * m.frequency_hz * t).sin();
            0.5 * dk * m.deflection(q).powi(2)
        })
        .sum();
    (external - dissipated, parametric)
}

#[test]
fn simulated_motion_conserves_energy() {
    // E(t1) - E(t0) = integral of the power, the independent physics check of model + solver.
    let g = seed_with_kv(0.2);
    let x0 = disturbed_state(&g);
    let rate = 1.0e6;
    let t_end = 0.01;
    let grid = SampleGrid::covering(0.0, t_end, rate);
    let mut e = Vec::new();
    let mut p = Vec::new();
    let mut pk = Vec::new();
    let opts = StepperOptions {
        rtol: 1e-11,
        atol: 1e-14,
        ..StepperOptions::default()
    };
    let mut s = Rk45::new(&g, 0.0, x0, opts);
    integrate(&mut s, t_end, &grid, 10_000_000, |_, t, x| {
        e.push(energy(&g, t, x));
        let (mechanical, parametric) = power(&g, t, x);
        p.push(mechanical + parametric);
        pk.push(parametric);
        ControlFlow::Continue(())
    });
    let n = p.len() - 1;
    assert_eq!(n % 2, 0);
    let h = 1.0 / rate;
    // Simpson's rule.
    let simpson = |f: &[f64]| -> f64 {
        (0..n / 2)
            .map(|i| h / 3.0 * (f[2 * i] + 4.0 * f[2 * i + 1] + f[2 * i + 2]))
            .sum()
    };
    let work = simpson(&p);
    let change = e[n] - e[0];
    let input = g.driver_torque() * g.driver_speed() * t_end;
    eprintln!("energy change {change:.9e} J, integrated power {work:.9e} J, input {input:.3e} J");
    assert!(
        (change - work).abs() < 1e-7 * input,
        "mismatch {:e} J",
        change - work
    );
    // The check has teeth: the stiffness variation's work is far above the tolerance, so a
    // wrong k(t) in the model (or a missing term here) breaks it.
    let parametric = simpson(&pk);
    assert!(
        parametric.abs() > 1e-4 * input,
        "parametric work {parametric:e} J"
    );
}

fn run(method: Method, t_end: f64, rtol: f64) -> SimulationReport {
    let settings = SimulationOptions {
        t_end,
        method,
        rtol,
        atol: rtol * 1e-3,
        ..SimulationOptions::default()
    }
    .validate()
    .unwrap();
    simulate(&seed_with_kv(0.2), &settings).unwrap()
}

fn amplitude(r: &SimulationReport, name: &str) -> f64 {
    r.characteristic
        .iter()
        .find(|c| c.name == name)
        .unwrap()
        .amplitude
}

#[test]
fn rk45_and_bdf_agree_on_the_seed_spectrum() {
    let rk = run(Method::Rk45, 3.0, 1e-8);
    let bdf = run(Method::Bdf, 3.0, 1e-8);
    assert_eq!(rk.status, RunStatus::Ok);
    assert_eq!(bdf.status, RunStatus::Ok);
    for name in ["2f_m2", "f_m2", "f_m1", "3f_m2", "4f_m2"] {
        let (a, b) = (amplitude(&rk, name), amplitude(&bdf, name));
        eprintln!("{name}: rk45 {a:.9e}, bdf {b:.9e}");
        assert!((a - b).abs() < 1e-4 * a.max(b) + 1e-9, "{name}: {a} vs {b}");
    }
    // f_tr2 (1.37 Hz) lies within two bins of 0 Hz in this 0.41 s window: it has no fitted
    // amplitude of its own, and the windowed transform's agrees.
    let tr2 = |r: &SimulationReport| {
        let c = r.characteristic.iter().find(|c| c.name == "f_tr2").unwrap();
        (c.amplitude, c.windowed_amplitude)
    };
    let ((fa, wa), (fb, wb)) = (tr2(&rk), tr2(&bdf));
    assert!(fa.is_nan() && fb.is_nan(), "{fa} {fb}");
    assert!(
        (wa - wb).abs() < 1e-4 * wa.max(wb) + 1e-9,
        "f_tr2 windowed: {wa} vs {wb}"
    );
    assert!(bdf.solver.stats.lu_decompositions > 0 && rk.solver.stats.lu_decompositions == 0);
    let m = (rk.metrics.as_ref().unwrap(), bdf.metrics.as_ref().unwrap());
    assert!((m.0.dynamic_factor[0] - m.1.dynamic_factor[0]).abs() < 1e-4);
}

#[test]
fn the_steady_seed_spectrum_holds_only_multiples_of_the_shared_mesh_period() {
    // Both stiffnesses repeat every 5 stage-1 mesh cycles (87.47 Hz). Once the transient has
    // decayed, a linear periodic system driven by constant torque responds at multiples of
    // that frequency only: f_r and f_ap are absent from this model (see docs/model.md).
    let r = run(Method::Rk45, 10.0, 1e-7);
    let f0 = r.frequencies.mesh_common_hz;
    let df = r.spectrum.as_ref().unwrap().resolution_hz();
    assert!(r.metrics.as_ref().unwrap().transient_residual < 1e-12);
    for p in r.peaks.iter().filter(|p| p.rel_amplitude > 1e-5) {
        let harmonic = (p.freq_hz / f0).round();
        assert!(
            (p.freq_hz - harmonic * f0).abs() < 0.5 * df,
            "peak at {} Hz is no multiple of {f0}",
            p.freq_hz
        );
    }
    let top = r.peaks[0].amplitude;
    for name in ["f_r1", "f_ap1", "f_ap2"] {
        let a = amplitude(&r, name);
        assert!(a < 1e-5 * top, "{name}: {a:e} vs top {top:e}");
    }
    // Largest response at 2 f_m2 = 524.8 Hz, next to the 535 Hz second mode.
    assert_eq!(r.peaks[0].label.as_deref(), Some("2f_m2"));
}

#[test]
fn a_parametrically_unstable_variant_is_reported_not_analysed() {
    // f_m1 = 32 * 1074 / 60 = 572.8 Hz = 2 f_n1: the principal parametric resonance of the
    // first mode. The response grows exponentially (also confirmed with SciPy).
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshKvRatioBoth, 0.3)
        .set(ParamKey::SpeedRpm, 1074.0);
    let g = p.validate().unwrap();
    let settings = SimulationOptions {
        t_end: 2.0,
        ..SimulationOptions::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&g, &settings).unwrap();
    assert_eq!(r.status, RunStatus::Unstable);
    assert!(
        r.status_reason.contains("deflection") || r.status_reason.contains("speed"),
        "{}",
        r.status_reason
    );
    assert!(r.spectrum.is_none() && r.peaks.is_empty() && r.metrics.is_none());
    assert!(!r.solver.termination.is_completed());
    // Stable neighbours: below the damping threshold in kv, and away from 2 f_n1 in speed.
    for (kv, rpm) in [(0.02, 1074.0), (0.3, 1000.0)] {
        let mut p = Preset::Seed.params();
        p.set(ParamKey::MeshKvRatioBoth, kv)
            .set(ParamKey::SpeedRpm, rpm);
        let r = simulate(&p.validate().unwrap(), &settings).unwrap();
        assert_eq!(
            r.status,
            RunStatus::Ok,
            "kv {kv} at {rpm} rpm: {}",
            r.status_reason
        );
    }
}

#[test]
fn a_run_keeping_only_its_window_interpolates_nothing_before_it() {
    // DOP853 builds a step's interpolant (three more stages) only when the step has samples
    // to deliver or reaches into the window. Keeping every sample builds it at every step
    // (20 kHz is denser than the steps but for a few small first ones); keeping the window, only at the window's steps.
    let settings = |series| {
        SimulationOptions {
            t_end: 2.0,
            method: Method::Dop853,
            series,
            ..SimulationOptions::default()
        }
        .validate()
        .unwrap()
    };
    let g = seed_with_kv(0.2);
    let window = simulate(&g, &settings(SeriesPolicy::Window)).unwrap();
    let full = simulate(&g, &settings(SeriesPolicy::Full)).unwrap();
    let (sw, sf) = (window.solver.stats, full.solver.stats);
    assert_eq!((sw.steps, sw.rejected_steps), (sf.steps, sf.rejected_steps));
    // 12 stages an attempt, 2 evaluations to start; the rest is the interpolants'.
    let dense_steps = |s: SolverStats| (s.rhs_evals - 12 * (s.steps + s.rejected_steps) - 2) / 3;
    assert!(
        dense_steps(sf) as f64 > 0.99 * sf.steps as f64,
        "nearly every step holds a sample: {} of {}",
        dense_steps(sf),
        sf.steps
    );
    let share = window.metrics.as_ref().unwrap().window_start_s / 2.0;
    assert!(
        (dense_steps(sw) as f64) < 1.05 * (1.0 - share) * sw.steps as f64,
        "{} of {} steps interpolated, the window is {:.0} % of the run",
        dense_steps(sw),
        sw.steps,
        100.0 * (1.0 - share)
    );
    // The window's samples and everything read from them are the same, bit for bit.
    let n = window.series.values.len();
    assert_eq!(
        window.series.values[..],
        full.series.values[full.series.values.len() - n..]
    );
    assert_eq!(window.metrics, full.metrics);
    // As JSON: a line without a fitted amplitude of its own is NaN (null there) in both.
    assert_eq!(
        serde_json::to_value(&window.characteristic).unwrap(),
        serde_json::to_value(&full.characteristic).unwrap()
    );
}

#[test]
fn a_runs_status_does_not_depend_on_the_samples_it_keeps() {
    // 35.5 rpm: the start-up transient's load speed peaks 0.1 % over the divergence limit
    // (100x the nominal 1.1 rad/s), between DOP853's step ends. Divergence was checked on the
    // delivered samples as well, so keeping every sample found it and keeping the window did
    // not. Checked on the steps' end states alone, both policies see the same states.
    let mut p = Preset::Seed.params();
    p.set(ParamKey::SpeedRpm, 35.5);
    let g = p.validate().unwrap();
    for method in [Method::Dop853, Method::Rk45] {
        let run = |series| {
            let settings = SimulationOptions {
                t_end: 0.3,
                nfft: 1024,
                method,
                series,
                ..SimulationOptions::default()
            }
            .validate()
            .unwrap();
            simulate(&g, &settings).unwrap()
        };
        let (window, full) = (run(SeriesPolicy::Window), run(SeriesPolicy::Full));
        assert_eq!(window.status, full.status, "{method:?}");
        assert_eq!(
            window.solver.termination, full.solver.termination,
            "{method:?}"
        );
    }
}
