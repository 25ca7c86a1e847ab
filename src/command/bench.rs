//! `gearsweep bench`'s protocol, for any frontend: the seed's run (100 s at 20 kHz, rtol 1e-6)
//! timed with each solver; four variants in SIMD lanes against one by one, interleaved; the
//! periodic steady state by shooting against the integration that reaches it; with backlash,
//! the located contact changes and one nonlinear orbit. Every figure is a median of
//! interleaved repeats, reported with the machine.

use std::time::Instant;

use serde::Serialize;

use crate::model::{ContactSystem, Dof, Gearbox, ParamKey, Preset, N_STATE};
use crate::nonlinear::VARIATIONAL;
use crate::orbit::{flow, shoot, ShootingOptions};
use crate::simulation::{
    simulate, simulate_lanes, Signal, SimulationOptions, SimulationReport, SimulationSettings,
};
use crate::solver::Method;

use super::CommandError;

/// Bounds of `repeats`.
pub const REPEATS: [usize; 2] = [1, 1000];
/// Fewest repeats of the short timings (shooting, one orbit), whatever `repeats` is.
const MIN_SHORT_REPEATS: usize = 5;
/// Periods of warm-up before the nonlinear orbit is shot, as a sweep's starts have.
const ORBIT_WARM_UP_PERIODS: usize = 40;
/// Samples per period of the periodic steady state.
const STEADY_SAMPLES: usize = 512;
/// The slowest mode's transient is left to decay to this share before the steady window.
const TRANSIENT_LEFT: f64 = 1e-3;
/// Shaft 1 stiffnesses of the four lane variants, N m/rad.
const LANE_STIFFNESSES: [f64; 4] = [7000.0, 8000.0, 9000.0, 9900.0];

/// What to time.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRequest {
    /// Timed repetitions per method, [`REPEATS`] (default 5; the median is reported).
    pub repeats: usize,
    /// Simulated time per run, s (default 100).
    pub t_end: f64,
    /// Backlash of both meshes for the nonlinear timings, m (default 50e-6; 0: skip them).
    pub backlash_m: f64,
}

impl Default for BenchRequest {
    fn default() -> Self {
        BenchRequest {
            repeats: 5,
            t_end: 100.0,
            backlash_m: 50e-6,
        }
    }
}

impl BenchRequest {
    /// Refuses a request outside its bounds, naming the option.
    pub fn validate(&self) -> Result<(), CommandError> {
        if !(REPEATS[0]..=REPEATS[1]).contains(&self.repeats) {
            return Err(CommandError::option(
                "repeats",
                format!("must be between {} and {}", REPEATS[0], REPEATS[1]),
            ));
        }
        if !(self.backlash_m >= 0.0 && self.backlash_m.is_finite()) {
            return Err(CommandError::option(
                "backlash",
                "must be a finite backlash of 0 m or more (0: skip the nonlinear timings)",
            ));
        }
        rk45_settings(self.t_end).map(|_| ())
    }
}

/// One solver's timing of the seed's run.
#[derive(Debug, Clone, Serialize)]
pub struct MethodTiming {
    pub method: Method,
    /// Whole runs, s: median, min, max.
    pub run_s: [f64; 3],
    /// Median of the integration alone, s.
    pub integration_s: f64,
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    pub lu_decompositions: u64,
    pub status: String,
}

/// Four variants in SIMD lanes against the same four one by one: medians per variant, s.
#[derive(Debug, Clone, Serialize)]
pub struct LanesTiming {
    /// Whole runs [in lanes, one by one].
    pub run_s: [f64; 2],
    /// Their integration [in lanes, one by one].
    pub integration_s: [f64; 2],
    /// The reports (wall times left out) equal lane for lane in every repeat.
    pub same_reports: bool,
}

/// The periodic steady state by shooting against the integration that reaches it.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyTiming {
    pub shooting_s: f64,
    pub shooting_rhs_evals: u64,
    /// The integration's length: the transient to [`TRANSIENT_LEFT`], then one window, s.
    pub integrated_t_s: f64,
    pub window_s: f64,
    pub integration_s: f64,
    pub integration_rhs_evals: u64,
}

/// The seed with backlash: its RK45 run against the linear seed's, and one orbit.
#[derive(Debug, Clone, Serialize)]
pub struct BacklashTiming {
    pub backlash_m: f64,
    pub t_end: f64,
    /// Runs [with backlash, linear], medians, s.
    pub run_s: [f64; 2],
    pub contact_changes: u64,
    pub orbit_s: f64,
    pub orbit_residuals: usize,
    /// The linear shooting's median, s, for the ratio.
    pub linear_shooting_s: f64,
}

/// A timing, told as it is measured.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BenchLine {
    /// The machine and the case.
    Header {
        machine: String,
        cpu_path: String,
        t_end: f64,
        repeats: usize,
    },
    Method(MethodTiming),
    Lanes(LanesTiming),
    Steady(SteadyTiming),
    Backlash(BacklashTiming),
}

/// Times `req`, telling each line to `on_line` as it is measured; every line.
pub fn bench(
    req: &BenchRequest,
    on_line: &mut dyn FnMut(&BenchLine),
) -> Result<Vec<BenchLine>, CommandError> {
    req.validate()?;
    let mut lines = Vec::new();
    let mut tell = |line: BenchLine| {
        on_line(&line);
        lines.push(line);
    };
    let gearbox = Preset::Seed.params().validate()?;
    tell(BenchLine::Header {
        machine: machine(),
        cpu_path: crate::solver::cpu::in_use().name().to_string(),
        t_end: req.t_end,
        repeats: req.repeats,
    });
    for method in [Method::Transition, Method::Rk45, Method::Bdf] {
        tell(BenchLine::Method(method_timing(&gearbox, method, req)?));
    }
    tell(BenchLine::Lanes(lanes_timing(req)?));
    let steady = steady_timing(&gearbox, req)?;
    let linear_shot = steady.shooting_s;
    tell(BenchLine::Steady(steady));
    if req.backlash_m > 0.0 {
        tell(BenchLine::Backlash(backlash_timing(req, linear_shot)?));
    }
    Ok(lines)
}

fn failed(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> CommandError {
    move |e| CommandError::Bench {
        what,
        why: e.to_string(),
    }
}

fn method_timing(
    gearbox: &Gearbox,
    method: Method,
    req: &BenchRequest,
) -> Result<MethodTiming, CommandError> {
    let settings = SimulationOptions {
        t_end: req.t_end,
        method,
        ..SimulationOptions::default()
    }
    .validate()?;
    let (mut total, mut integration, mut last) = (Vec::new(), Vec::new(), None);
    for _ in 0..req.repeats {
        let started = Instant::now();
        let report = simulate(gearbox, &settings).map_err(|e| failed("seed run")(&e))?;
        total.push(started.elapsed().as_secs_f64());
        integration.push(report.solver.wall_s);
        last = Some(report);
    }
    let r = last.expect("at least one repeat");
    let min = total.iter().copied().fold(f64::INFINITY, f64::min);
    let max = total.iter().copied().fold(0.0, f64::max);
    Ok(MethodTiming {
        method,
        run_s: [median(total), min, max],
        integration_s: median(integration),
        steps: r.solver.stats.steps,
        rejected_steps: r.solver.stats.rejected_steps,
        rhs_evals: r.solver.stats.rhs_evals,
        lu_decompositions: r.solver.stats.lu_decompositions,
        status: r.status.name().to_string(),
    })
}

/// The settings of the bench's RK45 runs.
fn rk45_settings(t_end: f64) -> Result<SimulationSettings, CommandError> {
    Ok(SimulationOptions {
        t_end,
        method: Method::Rk45,
        ..SimulationOptions::default()
    }
    .validate()?)
}

/// Four seed variants (shaft 1 stiffness 7,000 to 9,900 N m/rad) by RK45 in SIMD lanes
/// against the same four run one after another, interleaved: whole runs and their
/// integration (its observers included), per variant.
fn lanes_timing(req: &BenchRequest) -> Result<LanesTiming, CommandError> {
    let settings = rk45_settings(req.t_end)?;
    let boxes = LANE_STIFFNESSES
        .iter()
        .map(|&k| {
            let mut p = Preset::Seed.params();
            p.set(ParamKey::ShaftStiffness(1), k);
            p.validate()
        })
        .collect::<Result<Vec<_>, _>>()?;
    let lanes = [&boxes[0], &boxes[1], &boxes[2], &boxes[3]];
    // [whole runs, their integration] x [in lanes, one by one].
    let mut times: [[Vec<f64>; 2]; 2] = Default::default();
    // The reports less their wall times, as JSON so that a NaN (a line the window cannot
    // resolve) equals itself.
    let untimed = |mut r: SimulationReport| {
        r.solver.wall_s = 0.0;
        serde_json::to_value(&r).expect("a report serialises")
    };
    let mut same = true;
    for _ in 0..req.repeats {
        let started = Instant::now();
        let together = simulate_lanes(lanes, &settings)
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| failed("lanes run")(&e))?;
        times[0][0].push(started.elapsed().as_secs_f64() / 4.0);
        times[1][0].push(together.iter().map(|r| r.solver.wall_s / 4.0).sum());
        let started = Instant::now();
        let alone = lanes
            .iter()
            .map(|g| simulate(g, &settings))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| failed("lanes' single runs")(&e))?;
        times[0][1].push(started.elapsed().as_secs_f64() / 4.0);
        times[1][1].push(alone.iter().map(|r| r.solver.wall_s / 4.0).sum());
        same &= together
            .into_iter()
            .map(untimed)
            .eq(alone.into_iter().map(untimed));
    }
    let [run_s, integration_s] = times.map(|[l, a]| [median(l), median(a)]);
    Ok(LanesTiming {
        run_s,
        integration_s,
        same_reports: same,
    })
}

/// The periodic steady state by shooting (monodromy + one period), against the shortest
/// time integration that reaches the same steady state: the slowest mode's transient decayed
/// to [`TRANSIENT_LEFT`] plus one FFT window.
fn steady_timing(gearbox: &Gearbox, req: &BenchRequest) -> Result<SteadyTiming, CommandError> {
    let repeats = req.repeats.max(MIN_SHORT_REPEATS);
    let (mut shooting, mut evals) = (Vec::new(), 0);
    for _ in 0..repeats {
        let started = Instant::now();
        let pss = crate::floquet::periodic_steady_state(
            gearbox,
            STEADY_SAMPLES,
            Signal::Speed(Dof::Load),
        )
        .map_err(|e| failed("shooting")(&e))?;
        shooting.push(started.elapsed().as_secs_f64());
        evals = pss.rhs_evals;
    }
    let sigma = crate::modal::analyse(gearbox)?.slowest_decay_rate();
    let defaults = SimulationOptions::default();
    let window = defaults.nfft as f64 / defaults.sample_rate_hz;
    let t_steady = (1.0 / TRANSIENT_LEFT).ln() / sigma + window;
    let settings = rk45_settings(t_steady)?;
    let (mut integration, mut int_evals) = (Vec::new(), 0);
    for _ in 0..repeats {
        let started = Instant::now();
        let r = simulate(gearbox, &settings).map_err(|e| failed("integration")(&e))?;
        integration.push(started.elapsed().as_secs_f64());
        int_evals = r.solver.stats.rhs_evals;
    }
    Ok(SteadyTiming {
        shooting_s: median(shooting),
        shooting_rhs_evals: evals,
        integrated_t_s: t_steady,
        window_s: window,
        integration_s: median(integration),
        integration_rhs_evals: int_evals,
    })
}

/// The seed with backlash against the linear seed, runs interleaved: the integration with
/// every contact change located, and one nonlinear periodic orbit by shooting.
fn backlash_timing(req: &BenchRequest, linear_shot: f64) -> Result<BacklashTiming, CommandError> {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshBacklashBoth, req.backlash_m);
    let nonlinear = p.validate()?;
    let linear = Preset::Seed.params().validate()?;
    // Both integrated with RK45: the linear seed would otherwise be propagated exactly.
    let settings = rk45_settings(req.t_end)?;
    let (mut lin, mut non, mut events) = (Vec::new(), Vec::new(), 0);
    for _ in 0..req.repeats {
        for (g, out) in [(&linear, &mut lin), (&nonlinear, &mut non)] {
            let started = Instant::now();
            let r = simulate(g, &settings).map_err(|e| failed("backlash run")(&e))?;
            out.push(started.elapsed().as_secs_f64());
            events = events.max(r.solver.stats.events);
        }
    }
    // One orbit: Newton shooting from the static start warmed up as in sweeps.
    let sys = ContactSystem::new(&nonlinear, 0.0, &nonlinear.initial_state());
    let opts = ShootingOptions::default();
    let mut x = nonlinear.initial_state();
    for _ in 0..ORBIT_WARM_UP_PERIODS {
        x = flow(&sys, &x, &opts).map_err(|e| failed("warm-up")(&e))?.0;
    }
    let (mut times, mut residuals) = (Vec::new(), 0);
    for _ in 0..req.repeats.max(MIN_SHORT_REPEATS) {
        let started = Instant::now();
        let orbit = shoot::<_, N_STATE, VARIATIONAL>(&sys, &x, &opts)
            .map_err(|e| failed("orbit")(&e.reason))?;
        times.push(started.elapsed().as_secs_f64());
        residuals = orbit.residuals.len();
    }
    Ok(BacklashTiming {
        backlash_m: req.backlash_m,
        t_end: req.t_end,
        run_s: [median(non), median(lin)],
        contact_changes: events,
        orbit_s: median(times),
        orbit_residuals: residuals,
        linear_shooting_s: linear_shot,
    })
}

impl std::fmt::Display for BenchLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BenchLine::Header { machine, cpu_path, t_end, repeats } => write!(
                f,
                "machine: {machine}; one thread per run; CPU path {cpu_path} (GEARSWEEP_CPU=baseline for the other)\ncase: seed preset, t_end {t_end} s, 20 kHz output, rtol 1e-6, atol 1e-9, {repeats} repeats"
            ),
            BenchLine::Method(m) => write!(
                f,
                "{:>10}: median {:.3} s per run (min {:.3}, max {:.3}); integration median {:.3} s; {} steps, {} rejected, {} rhs evals, {} LU; status {}",
                m.method.name(), m.run_s[0], m.run_s[1], m.run_s[2], m.integration_s,
                m.steps, m.rejected_steps, m.rhs_evals, m.lu_decompositions, m.status
            ),
            BenchLine::Lanes(l) => write!(
                f,
                "{:>10}: four variants in SIMD lanes against one by one, medians per variant: whole runs {:.4} s against {:.4} s ({:.2}x); their integration {:.4} s against {:.4} s ({:.2}x); {}",
                "lanes", l.run_s[0], l.run_s[1], l.run_s[1] / l.run_s[0],
                l.integration_s[0], l.integration_s[1], l.integration_s[1] / l.integration_s[0],
                match l.same_reports {
                    true => "the same reports",
                    false => "THE REPORTS DIFFER (a defect: lanes must give each run's own bits)",
                }
            ),
            BenchLine::Steady(s) => write!(
                f,
                "periodic steady state by shooting (10 one-period solves for the monodromy, 2 rigid-body columns exact, 2 more periods, {STEADY_SAMPLES} samples): median {:.2} ms; {} rhs evals\ntime integration to the same steady state ({:.2} s: transient to {TRANSIENT_LEFT:e}, then one {:.4} s window): median {:.1} ms; {} rhs evals; shooting is {:.0}x faster",
                1e3 * s.shooting_s, s.shooting_rhs_evals, s.integrated_t_s, s.window_s,
                1e3 * s.integration_s, s.integration_rhs_evals, s.integration_s / s.shooting_s
            ),
            BenchLine::Backlash(b) => write!(
                f,
                "backlash {:.0} um, rk45, {} s interleaved with the linear seed: median {:.3} s against {:.3} s ({:.2}x), {} contact changes located\none nonlinear periodic orbit (Newton with the variational equations, {} residual evaluations, from {ORBIT_WARM_UP_PERIODS} periods of warm-up): median {:.1} ms, {:.1}x the linear shooting",
                b.backlash_m * 1e6, b.t_end, b.run_s[0], b.run_s[1], b.run_s[0] / b.run_s[1],
                b.contact_changes, b.orbit_residuals, 1e3 * b.orbit_s, b.orbit_s / b.linear_shooting_s
            ),
        }
    }
}

/// The CPU model (from /proc/cpuinfo on Linux; "unknown CPU" elsewhere) and the logical CPUs.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".to_string());
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cpus} logical CPUs")
}

/// Median of a sample (NaN for none).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_samples() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }
}
