//! `gearsweep bench`: times the seed's run (100 s at 20 kHz, rtol 1e-6) with each solver, and
//! the periodic steady state by shooting against the integration that reaches it.

use std::time::Instant;

use gearsweep::model::{ContactSystem, ParamKey, Preset, N_STATE};
use gearsweep::nonlinear::VARIATIONAL;
use gearsweep::orbit::{flow, shoot, ShootingOptions};
use gearsweep::simulation::{
    simulate, simulate_lanes, SimulationOptions, SimulationReport, SimulationSettings,
};
use gearsweep::solver::Method;

use gearsweep::command::bench::{machine, median};

use super::{BenchArgs, CliError};

pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    if args.repeats == 0 || args.repeats > 1000 {
        return Err(CliError::Input(
            "--repeats must be between 1 and 1000".into(),
        ));
    }
    let gearbox = Preset::Seed.params().validate().map_err(CliError::input)?;
    println!(
        "machine: {}; one thread per run; CPU path {} (GEARSWEEP_CPU=baseline for the other)",
        machine(),
        gearsweep::solver::cpu::in_use().name()
    );
    println!(
        "case: seed preset, t_end {} s, 20 kHz output, rtol 1e-6, atol 1e-9, {} repeats",
        args.t_end, args.repeats
    );
    for method in [Method::Transition, Method::Rk45, Method::Bdf] {
        let settings = SimulationOptions {
            t_end: args.t_end,
            method,
            ..SimulationOptions::default()
        }
        .validate()
        .map_err(CliError::input)?;
        let mut total = Vec::new();
        let mut integration = Vec::new();
        let mut last = None;
        for _ in 0..args.repeats {
            let started = Instant::now();
            let report =
                simulate(&gearbox, &settings).map_err(|e| CliError::Internal(e.to_string()))?;
            total.push(started.elapsed().as_secs_f64());
            integration.push(report.solver.wall_s);
            last = Some(report);
        }
        let r = last.expect("at least one repeat");
        let (min, max) = total
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(*t), b.max(*t)));
        println!(
            "{:>10}: median {:.3} s per run (min {:.3}, max {:.3}); integration median {:.3} s; \
             {} steps, {} rejected, {} rhs evals, {} LU; status {}",
            method.name(),
            median(total),
            min,
            max,
            median(integration),
            r.solver.stats.steps,
            r.solver.stats.rejected_steps,
            r.solver.stats.rhs_evals,
            r.solver.stats.lu_decompositions,
            r.status.name()
        );
    }
    lanes_line(args)?;
    // The periodic steady state by shooting (monodromy + one period), against the shortest
    // time integration that reaches the same steady state: the slowest mode's transient
    // decayed to 1e-3 plus one FFT window.
    let mut shooting = Vec::new();
    let mut evals = 0;
    for _ in 0..args.repeats.max(5) {
        let started = Instant::now();
        let pss = gearsweep::floquet::periodic_steady_state(
            &gearbox,
            512,
            gearsweep::simulation::Signal::Speed(gearsweep::model::Dof::Load),
        )
        .map_err(|e| CliError::Internal(e.to_string()))?;
        shooting.push(started.elapsed().as_secs_f64());
        evals = pss.rhs_evals;
    }
    let sigma = gearsweep::modal::analyse(&gearbox)
        .map_err(|e| CliError::Internal(e.to_string()))?
        .slowest_decay_rate();
    let defaults = SimulationOptions::default();
    let window = defaults.nfft as f64 / defaults.sample_rate_hz;
    let t_steady = 1e3f64.ln() / sigma + window;
    let settings = SimulationOptions {
        t_end: t_steady,
        // Integrated throughout: the run shooting replaces.
        method: Method::Rk45,
        ..defaults
    }
    .validate()
    .map_err(CliError::input)?;
    let mut integration = Vec::new();
    let mut int_evals = 0;
    for _ in 0..args.repeats.max(5) {
        let started = Instant::now();
        let r = simulate(&gearbox, &settings).map_err(|e| CliError::Internal(e.to_string()))?;
        integration.push(started.elapsed().as_secs_f64());
        int_evals = r.solver.stats.rhs_evals;
    }
    let (shot, integrated) = (median(shooting), median(integration));
    println!(
        "periodic steady state by shooting (10 one-period solves for the monodromy, 2 rigid-body columns exact, 2 more periods, 512 samples): median {:.2} ms; {evals} rhs evals",
        1e3 * shot
    );
    println!(
        "time integration to the same steady state ({t_steady:.2} s: transient to 1e-3, then one {window:.4} s window): median {:.1} ms; {int_evals} rhs evals; shooting is {:.0}x faster",
        1e3 * integrated,
        integrated / shot
    );
    if args.backlash > 0.0 {
        backlash(args, shot)?;
    }
    Ok(())
}

/// The seed with backlash against the linear seed, runs interleaved: the integration with
/// every contact change located, and one nonlinear periodic orbit by shooting.
fn backlash(args: &BenchArgs, linear_shot: f64) -> Result<(), CliError> {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshBacklashBoth, args.backlash);
    let nonlinear = p.validate().map_err(CliError::input)?;
    let linear = Preset::Seed.params().validate().map_err(CliError::input)?;
    // Both integrated with RK45: the linear seed would otherwise be propagated exactly.
    let settings = rk45_settings(args.t_end)?;
    let (mut lin, mut non, mut events) = (Vec::new(), Vec::new(), 0);
    for _ in 0..args.repeats {
        for (g, out) in [(&linear, &mut lin), (&nonlinear, &mut non)] {
            let started = Instant::now();
            let r = simulate(g, &settings).map_err(|e| CliError::Internal(e.to_string()))?;
            out.push(started.elapsed().as_secs_f64());
            events = events.max(r.solver.stats.events);
        }
    }
    let (l, n) = (median(lin), median(non));
    println!(
        "backlash {:.0} um, rk45, {} s interleaved with the linear seed: median {n:.3} s against {l:.3} s ({:.2}x), {events} contact changes located",
        args.backlash * 1e6,
        args.t_end,
        n / l
    );
    // One orbit: Newton shooting from the static start warmed up as in sweeps.
    let sys = ContactSystem::new(&nonlinear, 0.0, &nonlinear.initial_state());
    let opts = ShootingOptions::default();
    let mut x = nonlinear.initial_state();
    for _ in 0..40 {
        x = flow(&sys, &x, &opts).map_err(CliError::Internal)?.0;
    }
    let mut times = Vec::new();
    let mut iterations = 0;
    for _ in 0..args.repeats.max(5) {
        let started = Instant::now();
        let orbit = shoot::<_, N_STATE, VARIATIONAL>(&sys, &x, &opts)
            .map_err(|e| CliError::Internal(e.to_string()))?;
        times.push(started.elapsed().as_secs_f64());
        iterations = orbit.residuals.len();
    }
    let t = median(times);
    println!(
        "one nonlinear periodic orbit (Newton with the variational equations, {iterations} residual evaluations, from 40 periods of warm-up): median {:.1} ms, {:.1}x the linear shooting",
        1e3 * t,
        t / linear_shot
    );
    Ok(())
}

/// The settings of the bench's RK45 runs.
fn rk45_settings(t_end: f64) -> Result<SimulationSettings, CliError> {
    SimulationOptions {
        t_end,
        method: Method::Rk45,
        ..SimulationOptions::default()
    }
    .validate()
    .map_err(CliError::input)
}

/// Four seed variants (shaft 1 stiffness 7,000 to 9,900 N m/rad) by RK45 in SIMD lanes
/// against the same four run one after another, interleaved: whole runs and their
/// integration (its observers included), per variant.
fn lanes_line(args: &BenchArgs) -> Result<(), CliError> {
    let settings = rk45_settings(args.t_end)?;
    let boxes = [7000.0, 8000.0, 9000.0, 9900.0]
        .iter()
        .map(|&k| {
            let mut p = Preset::Seed.params();
            p.set(ParamKey::ShaftStiffness(1), k);
            p.validate().map_err(CliError::input)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let lanes = [&boxes[0], &boxes[1], &boxes[2], &boxes[3]];
    let failed = |e: gearsweep::modal::ModalError| CliError::Internal(e.to_string());
    // [whole runs, their integration] x [in lanes, one by one].
    let mut times: [[Vec<f64>; 2]; 2] = Default::default();
    // The reports less their wall times, lanes against alone: equal in every repeat. As
    // JSON, so that a NaN (a line the window cannot resolve) equals itself.
    let untimed = |mut r: SimulationReport| {
        r.solver.wall_s = 0.0;
        serde_json::to_value(&r).expect("a report serialises")
    };
    let mut same = true;
    for _ in 0..args.repeats {
        let started = Instant::now();
        let together = simulate_lanes(lanes, &settings)
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(failed)?;
        times[0][0].push(started.elapsed().as_secs_f64() / 4.0);
        times[1][0].push(together.iter().map(|r| r.solver.wall_s / 4.0).sum());
        let started = Instant::now();
        let alone = lanes
            .iter()
            .map(|g| simulate(g, &settings))
            .collect::<Result<Vec<_>, _>>()
            .map_err(failed)?;
        times[0][1].push(started.elapsed().as_secs_f64() / 4.0);
        times[1][1].push(alone.iter().map(|r| r.solver.wall_s / 4.0).sum());
        same &= together
            .into_iter()
            .map(untimed)
            .eq(alone.into_iter().map(untimed));
    }
    let [whole, integration] = times.map(|[l, a]| (median(l), median(a)));
    let ratio = |(l, a): (f64, f64)| a / l;
    println!(
        "{:>10}: four variants in SIMD lanes against one by one, medians per variant: whole runs \
         {:.4} s against {:.4} s ({:.2}x); their integration {:.4} s against {:.4} s ({:.2}x); \
         {}",
        "lanes",
        whole.0,
        whole.1,
        ratio(whole),
        integration.0,
        integration.1,
        ratio(integration),
        match same {
            true => "the same reports",
            false => "THE REPORTS DIFFER (a defect: lanes must give each run's own bits)",
        }
    );
    Ok(())
}
