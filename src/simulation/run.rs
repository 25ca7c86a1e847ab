//! One run: integrate from the operating state, record the signal on the output grid, guard
//! against divergence, then analyse the steady window.

use std::ops::ControlFlow;
use std::time::Instant;

use super::exact::{propagate, Propagated};
use super::forces::ForceExtremes;
use super::guard::{DivergenceGuard, StepWatch};
use super::report::{
    CharacteristicAmplitude, RunStatus, SimulationReport, SolverReport, SteadyMetrics, TimeSeries,
};
use super::settings::{SeriesPolicy, SimulationSettings};
use super::signal::SignalProbe;
use crate::modal::{self, ModalAnalysis, ModalError};
use crate::model::{
    CharacteristicFrequencies, ContactSystem, ContactTally, Gearbox, State, StaticLoads, N_STATE,
};
use crate::solver::{
    cpu, integrate_observing_steps, integrate_switched_observing_steps, Bdf, Dop853, Method,
    OnSample, Rk45, SampleGrid, SolveOutcome, Stepper, Termination,
};
use crate::spectrum::{find_peaks, label_peaks, leakage, presence, LabelSet, SpectrumAnalyzer};
use crate::transition::{PeriodMap, TransitionError};

/// Transient residual above which the report warns that the window is not yet steady.
const TRANSIENT_WARNING: f64 = 1e-3;

/// Note stating the kv assumption, attached to every report.
pub const KV_ASSUMPTION: &str = "the seed paper gives no mesh stiffness variation kv; \
    gearsweep assumes kv = 0.2 km unless mesh*.kv_ratio is set";

/// What the observer gathers while the solver runs.
struct Recorder {
    window_start: usize,
    keep_all: bool,
    values: Vec<f64>,
    force_max: [f64; 2],
    force_min: [f64; 2],
    /// Checks the delivered samples where they are the only states a run sees (exact
    /// propagation: its period starts and window). An integrated run checks its steps' end
    /// states instead, and only those, so that its status does not depend on which samples
    /// it keeps (`series`).
    guard: Option<DivergenceGuard>,
    /// Contact of the window's samples.
    contact: ContactTally,
    /// The meshes have backlash (their force never goes negative).
    backlash: bool,
}

impl Recorder {
    fn observe(
        &mut self,
        gearbox: &Gearbox,
        probe: &SignalProbe,
        k: usize,
        t: f64,
        x: &State,
    ) -> ControlFlow<String> {
        if let Some(reason) = self.guard.and_then(|g| g.diverged(gearbox, t, x)) {
            return ControlFlow::Break(reason);
        }
        if k >= self.window_start {
            for i in 0..2 {
                let w = gearbox.tooth_force(i, t, x);
                self.force_max[i] = self.force_max[i].max(w);
                self.force_min[i] = self.force_min[i].min(w);
            }
            self.contact.add(gearbox.contact_at(t, x));
        }
        if self.keep_all || k >= self.window_start {
            self.values.push(probe.value(gearbox, t, x));
        }
        ControlFlow::Continue(())
    }
}

fn run_stepper<St: Stepper<N_STATE>>(
    mut stepper: St,
    t_end: f64,
    grid: &SampleGrid,
    max_steps: u64,
    mut observe: impl OnSample<N_STATE>,
    steps: &mut StepWatch<'_>,
) -> SolveOutcome {
    integrate_observing_steps(&mut stepper, t_end, grid, max_steps, &mut observe, steps)
}

/// Simulates `gearbox` with `settings`: the full pipeline of the seed paper, sections 4-5.
pub fn simulate(
    gearbox: &Gearbox,
    settings: &SimulationSettings,
) -> Result<SimulationReport, ModalError> {
    let mut run = Run::prepare(gearbox, settings)?;
    let started = Instant::now();
    let outcome = run.integrate();
    let wall_s = started.elapsed().as_secs_f64();
    Ok(run.finish(outcome, wall_s))
}

/// One run between its parts: set up ([`Run::prepare`]), integrated (alone by
/// [`Run::integrate`], or in a lane beside others), then analysed ([`Run::finish`]).
pub(super) struct Run<'g> {
    pub gearbox: &'g Gearbox,
    settings: &'g SimulationSettings,
    modal: ModalAnalysis,
    frequencies: CharacteristicFrequencies,
    static_loads: StaticLoads,
    pub grid: SampleGrid,
    window_start: usize,
    probe: SignalProbe,
    recorder: Recorder,
    /// The divergence guard on every step's end state, and the window's peak tooth forces
    /// between its samples from each step's interpolant (or the propagated solution): a peak
    /// between two samples is not missed.
    steps: StepWatch<'g>,
    pub method: Method,
    notes: Vec<String>,
    period_map: Option<PeriodMap>,
}

impl<'g> Run<'g> {
    /// Everything before the integration: modes, frequencies, the grid, the recorder.
    pub fn prepare(
        gearbox: &'g Gearbox,
        settings: &'g SimulationSettings,
    ) -> Result<Run<'g>, ModalError> {
        let o = settings.options();
        let modal = modal::analyse(gearbox)?;
        let static_loads = gearbox.static_loads();
        let grid = SampleGrid::covering(0.0, o.t_end, o.sample_rate_hz);
        let window_start = grid.count - o.nfft;
        let keep_all = o.series == SeriesPolicy::Full;
        // The transient's samples are made only when they are kept: divergence is checked
        // on every step's end state instead.
        let grid = grid.delivering_from(if keep_all { 0 } else { window_start });
        let guard = DivergenceGuard::new(gearbox, &static_loads, o.divergence_factor);
        let mut notes = Vec::new();
        let method = resolve_method(gearbox, o.method, o.series, &mut notes);
        let recorder = Recorder {
            window_start,
            keep_all,
            values: Vec::with_capacity(grid.count - grid.first),
            force_max: [f64::NEG_INFINITY; 2],
            force_min: [f64::INFINITY; 2],
            guard: (method == Method::Transition).then_some(guard),
            contact: ContactTally::default(),
            backlash: gearbox.has_backlash(),
        };
        let window = (grid.time(window_start), grid.time(grid.count - 1));
        Ok(Run {
            gearbox,
            settings,
            modal,
            frequencies: CharacteristicFrequencies::of(gearbox),
            static_loads,
            grid,
            window_start,
            probe: SignalProbe::new(o.signal, gearbox),
            recorder,
            steps: StepWatch::new(
                gearbox,
                guard,
                ForceExtremes::within(gearbox, window.0, window.1),
            ),
            method,
            notes,
            period_map: None,
        })
    }

    /// The observer of the grid's samples and the observer of the steps, as a lane takes them.
    pub(crate) fn observers(&mut self) -> (impl OnSample<N_STATE> + '_, &mut StepWatch<'g>) {
        let Run {
            gearbox,
            probe,
            recorder,
            steps,
            ..
        } = self;
        let gearbox: &Gearbox = gearbox;
        (
            move |k, t, x: &State| recorder.observe(gearbox, probe, k, t, x),
            steps,
        )
    }

    /// The run's integration alone, by its method.
    fn integrate(&mut self) -> SolveOutcome {
        let o = self.settings.options();
        let opts = self.settings.stepper_options();
        let gearbox = self.gearbox;
        let y0 = gearbox.initial_state();
        let (grid, window_start, method) = (self.grid, self.window_start, self.method);
        let (t_end, max_steps) = (o.t_end, o.max_steps);
        let Run {
            probe,
            recorder,
            steps,
            period_map,
            ..
        } = self;
        let observe = |k, t, x: &State| recorder.observe(gearbox, probe, k, t, x);
        match method {
            Method::Transition => match propagate(gearbox, &grid, window_start, opts, observe) {
                Ok(Propagated {
                    outcome,
                    flow,
                    force_max,
                    force_min,
                }) => {
                    *period_map = Some(flow.map);
                    steps.forces.max = force_max;
                    steps.forces.min = force_min;
                    outcome
                }
                // The map's one integration failed: report it as the run's termination.
                Err(TransitionError::Integration(termination)) => SolveOutcome {
                    termination,
                    stats: Default::default(),
                    t_reached: 0.0,
                    samples: 0,
                },
                Err(TransitionError::NotLinearPeriodic) => {
                    unreachable!("resolve_method chose transition for a linear periodic gearbox")
                }
            },
            _ if gearbox.has_backlash() => {
                // Piecewise mesh forces: every contact change located and stepped to.
                let sys = ContactSystem::new(gearbox, 0.0, &y0);
                if method == Method::Bdf {
                    let mut st = Bdf::new(&sys, 0.0, y0, opts);
                    integrate_switched_observing_steps(
                        &sys, &mut st, t_end, &grid, max_steps, observe, steps,
                    )
                } else if method == Method::Dop853 {
                    let mut st = Dop853::new(&sys, 0.0, y0, opts);
                    integrate_switched_observing_steps(
                        &sys, &mut st, t_end, &grid, max_steps, observe, steps,
                    )
                } else {
                    let mut st = Rk45::new(&sys, 0.0, y0, opts);
                    integrate_switched_observing_steps(
                        &sys, &mut st, t_end, &grid, max_steps, observe, steps,
                    )
                }
            }
            Method::Bdf => run_stepper(
                Bdf::new(gearbox, 0.0, y0, opts),
                t_end,
                &grid,
                max_steps,
                observe,
                steps,
            ),
            Method::Dop853 => run_stepper(
                Dop853::new(gearbox, 0.0, y0, opts),
                t_end,
                &grid,
                max_steps,
                observe,
                steps,
            ),
            Method::Rk45 | Method::Auto => run_stepper(
                Rk45::new(gearbox, 0.0, y0, opts),
                t_end,
                &grid,
                max_steps,
                observe,
                steps,
            ),
        }
    }

    /// Everything after the integration: status, solver report, the window's analysis.
    pub fn finish(mut self, outcome: SolveOutcome, wall_s: f64) -> SimulationReport {
        let (gearbox, settings, grid) = (self.gearbox, self.settings, self.grid);
        let o = settings.options();
        let recorder = &mut self.recorder;
        // The samples are points of the same solution: the larger extreme is the solution's.
        for i in 0..2 {
            recorder.force_max[i] = recorder.force_max[i].max(self.steps.forces.max[i]);
            recorder.force_min[i] = recorder.force_min[i].min(self.steps.forces.min[i]);
        }
        let (status, status_reason) = status_of(&outcome.termination);
        let series_t0 = if recorder.keep_all {
            0.0
        } else {
            grid.time(self.window_start)
        };
        let mut notes = std::mem::take(&mut self.notes);
        if gearbox.meshes().iter().any(|m| m.shape.uses_kv()) {
            notes.push(KV_ASSUMPTION.to_string());
        }
        notes.extend(gearbox.mesh_model_notes());
        let solver = SolverReport {
            method: self.method,
            rtol: o.rtol,
            atol: o.atol,
            stats: outcome.stats,
            termination: outcome.termination.clone(),
            wall_s,
            cpu: cpu::in_use(),
        };
        let series = TimeSeries {
            signal: o.signal,
            t0: series_t0,
            sample_rate_hz: o.sample_rate_hz,
            values: std::mem::take(&mut recorder.values),
        };
        let mut report = SimulationReport {
            status,
            status_reason,
            modal: self.modal,
            frequencies: self.frequencies,
            static_loads: self.static_loads,
            characteristic: Vec::new(),
            peaks: Vec::new(),
            spectrum: None,
            metrics: None,
            series,
            solver,
            notes: Vec::new(),
            period_map: self.period_map,
        };
        if report.status.is_ok() {
            let start = grid.time(self.window_start);
            analyse_window(&mut report, settings, &self.recorder, start, &mut notes);
        }
        report.notes = notes;
        report
    }
}

/// The method a run uses: `transition` (asked for, or `auto`) where the gearbox is linear
/// time-periodic and only the window is kept, else RK45 (with a note saying why when
/// `transition` was asked for). DOP853 is not `auto`'s choice: at rtol 1e-6 it needs 20-25 %
/// fewer evaluations and is closer on the strong lines, but its noise floor under faint
/// lines is higher (the 2.7 Hz tooth-repeat line of 2 um pitch errors comes out 5.6x too
/// large, RK45's 1.2x; docs/performance.md).
pub(super) fn resolve_method(
    gearbox: &Gearbox,
    wanted: Method,
    series: SeriesPolicy,
    notes: &mut Vec<String>,
) -> Method {
    if !matches!(wanted, Method::Transition | Method::Auto) {
        return wanted;
    }
    let why = if !gearbox.is_periodic() || gearbox.has_backlash() {
        "the gearbox is not linear time-periodic (gear errors, a motor, a fan, torque histories, \
         rotation-phased meshes or backlash)"
    } else if series == SeriesPolicy::Full {
        "series = full keeps every sample, which exact propagation does not produce"
    } else {
        return Method::Transition;
    };
    if wanted == Method::Auto {
        return Method::Rk45;
    }
    notes.push(format!(
        "method transition does not apply here ({why}): the run was integrated with RK45"
    ));
    Method::Rk45
}

fn status_of(t: &Termination) -> (RunStatus, String) {
    match t {
        Termination::Completed => (RunStatus::Ok, String::new()),
        Termination::Stopped { reason, .. } => (RunStatus::Unstable, reason.clone()),
        Termination::NonFinite { t } => (
            RunStatus::NonFinite,
            format!("the solution became NaN or infinite at t = {t:.6} s at every step size down to the smallest; the response is likely growing without bound"),
        ),
        Termination::StepSizeUnderflow { t, h } => (
            RunStatus::StepSizeUnderflow,
            format!("the step size fell to {h:.3e} s at t = {t:.6} s; the response is likely growing without bound"),
        ),
        Termination::SingularMatrix { t } => (
            RunStatus::SingularMatrix,
            format!("BDF's iteration matrix was singular at t = {t:.6} s; try rk45"),
        ),
        Termination::MaxSteps { t, limit } => (
            RunStatus::MaxSteps,
            format!("stopped after {limit} steps at t = {t:.6} s; raise max_steps or loosen rtol, or for a stiff system (many steps at a tiny size) use method = bdf"),
        ),
        Termination::Interrupted { t } => (
            RunStatus::Interrupted,
            format!("stopped on the user's request at t = {t:.6} s"),
        ),
    }
}

/// Spectrum, characteristic amplitudes, peaks and steady metrics of a completed run.
fn analyse_window(
    report: &mut SimulationReport,
    settings: &SimulationSettings,
    recorder: &Recorder,
    window_start_s: f64,
    notes: &mut Vec<String>,
) {
    let o = settings.options();
    let fs = o.sample_rate_hz;
    // Borrowed out of the report while the report is filled in, then put back.
    let values = std::mem::take(&mut report.series.values);
    let window = &values[values.len() - o.nfft..];
    let mut analyzer = SpectrumAnalyzer::new(o.nfft, o.window);
    let spectrum = analyzer.spectrum(window, fs);
    let max = spectrum.max_amplitude();
    let rel = |a: f64| if max > 0.0 { a / max } else { 0.0 };
    let mut peaks = find_peaks(&spectrum, o.peak_threshold, o.max_peaks);
    let natural = report.modal.damped_frequencies_hz();
    let labels = LabelSet::new(&report.frequencies, &natural, o.harmonics);
    label_peaks(&mut peaks, &labels, spectrum.resolution_hz());
    report.peaks = peaks;
    // Presence is judged against the floor and against what the detected tones leak.
    let tones: Vec<(f64, f64)> = report
        .peaks
        .iter()
        .map(|p| (p.freq_hz, p.amplitude))
        .collect();
    let named = report.frequencies.named(o.harmonics);
    let line_freqs: Vec<f64> = named.iter().map(|f| f.freq_hz).collect();
    let lines = analyzer.line_amplitudes(window, fs, &line_freqs);
    report.characteristic = named
        .into_iter()
        .zip(lines.fitted.into_iter().zip(lines.windowed))
        .map(|(f, (amplitude, windowed_amplitude))| {
            let leak = leakage(o.window, &tones, f.freq_hz, spectrum.resolution_hz());
            // The window's view against the window's floor and leakage: the verdict.
            let p = presence(
                &spectrum,
                f.freq_hz,
                windowed_amplitude,
                o.presence_factor,
                leak,
            );
            CharacteristicAmplitude {
                rel_amplitude: rel(amplitude),
                windowed_amplitude,
                floor: p.floor,
                floor_ratio: p.ratio,
                leakage: p.leakage,
                present: p.present,
                name: f.name,
                kind: f.kind,
                freq_hz: f.freq_hz,
                amplitude,
            }
        })
        .collect();

    let mean = window.iter().sum::<f64>() / window.len() as f64;
    let rms = (window.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / window.len() as f64).sqrt();
    let static_force = report.static_loads.mesh_force;
    let transient_residual = (-report.modal.slowest_decay_rate() * window_start_s).exp();
    if transient_residual > TRANSIENT_WARNING {
        notes.push(format!(
            "the start-up transient has decayed only to {transient_residual:.1e} of its initial size \
             when the window starts at {window_start_s:.3} s; lengthen t_end for a steady spectrum"
        ));
    }
    let highest = report
        .frequencies
        .mesh_hz
        .iter()
        .fold(0.0f64, |m, f| m.max(*f))
        * f64::from(o.harmonics);
    if highest > fs / 2.0 {
        notes.push(format!(
            "mesh harmonic {highest:.1} Hz lies above the Nyquist frequency {:.1} Hz: raise sample_rate_hz",
            fs / 2.0
        ));
    }
    if recorder.force_min.iter().any(|f| *f < 0.0) && !recorder.backlash {
        notes.push(
            "a mesh force became negative: the teeth would separate, which this linear model \
             (no backlash) does not represent"
                .to_string(),
        );
    }
    report.metrics = Some(SteadyMetrics {
        window_start_s,
        window_end_s: window_start_s + (o.nfft - 1) as f64 / fs,
        signal_mean: mean,
        signal_rms: rms,
        mesh_force_max: recorder.force_max,
        mesh_force_min: recorder.force_min,
        dynamic_factor: [0, 1].map(|i| recorder.force_max[i] / static_force[i]),
        contact: recorder.contact.share(),
        transient_residual,
    });
    report.spectrum = Some(spectrum);
    report.series.values = values;
}
