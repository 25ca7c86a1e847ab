//! `gearsweep simulate`: one gearbox, from preset and overrides to report, files and plots
//! ([`gearsweep::command::simulate`]).

use gearsweep::command::simulate::SimulateJob;
use gearsweep::dataset::{OutputFolder, OutputKind};
use gearsweep::nonlinear::Attractors;
use gearsweep::simulation::{Signal, SimulationOptions, SimulationReport};

use super::{CliError, SimulateArgs};

pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let job = job(args)?;
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Simulation, "--out"))
        .transpose()?;
    let answer = job.run()?;
    let report = &answer.report;
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        answer.write(folder, &job)?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&answer.json).expect("report serialises")
        );
    } else {
        print_summary(&job, report);
        if let Some(found) = &answer.orbits {
            print_orbits(found);
        }
        if let Some(folder) = &out {
            println!("wrote {}", folder.dir().display());
        }
    }
    if report.status.is_ok() {
        Ok(())
    } else {
        Err(CliError::RunFailed {
            status: report.status,
            reason: report.status_reason.clone(),
        })
    }
}

/// The job the flags describe, validated before anything runs or is written.
fn job(args: &SimulateArgs) -> Result<SimulateJob, CliError> {
    let (preset, params) = args.model.params()?;
    let mut o = SimulationOptions::default();
    o.t_end = args.t_end.unwrap_or(o.t_end);
    o.t_settle = args.t_settle;
    o.method = args.method;
    o.rtol = args.rtol.unwrap_or(o.rtol);
    o.atol = args.atol.unwrap_or(o.atol);
    o.sample_rate_hz = args.sample_rate.unwrap_or(o.sample_rate_hz);
    o.nfft = args.nfft.unwrap_or(o.nfft);
    if let Some(s) = &args.signal {
        o.signal = s.parse::<Signal>().map_err(CliError::input)?;
    }
    o.harmonics = args.harmonics.unwrap_or(o.harmonics);
    o.presence_factor = args.presence_factor.unwrap_or(o.presence_factor);
    o.peak_threshold = args.peak_threshold.unwrap_or(o.peak_threshold);
    o.series = args.series;
    Ok(SimulateJob::new(
        preset,
        params,
        o,
        args.plot_scale,
        args.orbits,
    )?)
}

fn print_summary(job: &SimulateJob, r: &SimulationReport) {
    let o = job.settings.options();
    let s = &r.solver;
    println!(
        "gearsweep simulate: preset {}, {} s, {} (rtol {:e}, atol {:e}), signal {} [{}]",
        job.preset,
        o.t_end,
        o.method,
        o.rtol,
        o.atol,
        o.signal,
        o.signal.unit()
    );
    println!(
        "status: {}{}",
        r.status.name(),
        if r.status_reason.is_empty() {
            String::new()
        } else {
            format!(" ({})", r.status_reason)
        }
    );
    println!(
        "solver: {} steps, {} rejected, {} rhs evals, {} LU, {:.3} s wall",
        s.stats.steps,
        s.stats.rejected_steps,
        s.stats.rhs_evals,
        s.stats.lu_decompositions,
        s.wall_s
    );
    println!("natural frequencies (mean mesh stiffness):");
    for (i, m) in r.modal.modes.iter().enumerate() {
        println!(
            "  f_n{} = {:9.2} Hz   zeta = {:.4}   damped {:9.2} Hz",
            i + 1,
            m.natural_frequency_hz,
            m.damping_ratio,
            m.damped_frequency_hz
        );
    }
    println!(
        "characteristic frequencies (line: fitted with the other lines over the steady window; window: the windowed transform there, neighbours' leakage included; present = the window's at least {}x the local noise floor):",
        o.presence_factor
    );
    let fitted = |a: f64| match a.is_nan() {
        true => "unresolved".to_string(),
        false => format!("{a:.3e}"),
    };
    for c in &r.characteristic {
        println!(
            "  {:<11} {:9.3} Hz   line {:>10} {}   window {:.3e}   rel {:>8}   floor x{:<9.3}  {}",
            c.name,
            c.freq_hz,
            fitted(c.amplitude),
            o.signal.unit(),
            c.windowed_amplitude,
            if c.rel_amplitude.is_nan() {
                "-".to_string()
            } else {
                format!("{:.2e}", c.rel_amplitude)
            },
            c.floor_ratio,
            if c.present { "present" } else { "absent" }
        );
    }
    if r.characteristic.iter().any(|c| c.amplitude.is_nan()) {
        let bins = gearsweep::spectrum::resolution_bins(o.window);
        let hz = bins * o.sample_rate_hz / o.nfft as f64;
        println!(
            "  unresolved: within {bins} bins ({hz:.2} Hz) of another line, of 0 Hz or of Nyquist in this window; raise --nfft (with --t-end) to resolve them, or read the window column"
        );
    }
    if !r.peaks.is_empty() {
        println!("largest peaks:");
        for p in r.peaks.iter().take(12) {
            println!(
                "  {:9.2} Hz   {:.3e}   rel {:.2e}   {}",
                p.freq_hz,
                p.amplitude,
                p.rel_amplitude,
                p.label.as_deref().unwrap_or("-")
            );
        }
    }
    if let Some(m) = &r.metrics {
        println!(
            "dynamic factor: mesh 1 {:.4}, mesh 2 {:.4}; signal rms fluctuation {:.3e} {}",
            m.dynamic_factor[0],
            m.dynamic_factor[1],
            m.signal_rms,
            o.signal.unit()
        );
        if job.gearbox.has_backlash() {
            let c = &m.contact;
            println!(
                "contact (share of the window): mesh 1 apart {:.4}, back flank {:.4} ({}); mesh 2 apart {:.4}, back flank {:.4} ({}); {} contact changes located",
                c.apart_fraction[0], c.back_fraction[0], c.impact[0],
                c.apart_fraction[1], c.back_fraction[1], c.impact[1],
                s.stats.events
            );
        }
    }
    for n in &r.notes {
        println!("note: {n}");
    }
}

fn print_orbits(found: &Attractors) {
    let o = &found.options;
    println!(
        "attractors: {} stable ({} periodic orbits found, periods 1-{} of the mesh period, from {} starts); worst dynamic factor {:.4}",
        found.count(),
        found.periodic.orbits.len(),
        o.max_period,
        o.start_count(),
        found.worst_dynamic_factor()
    );
    for o in &found.periodic.orbits {
        let c = &o.contact;
        println!(
            "  period {}T from the {} start: DF {:.4} / {:.4}, max |mu| {:.4} ({}), apart {:.3} / {:.3}, back {:.3} / {:.3}, {} switches per period, Newton residuals {}",
            o.period_multiple,
            o.start,
            o.steady.dynamic_factor[0],
            o.steady.dynamic_factor[1],
            o.multipliers.max_modulus,
            if o.multipliers.stable { "stable" } else { "unstable" },
            c.apart_fraction[0],
            c.apart_fraction[1],
            c.back_fraction[0],
            c.back_fraction[1],
            o.events_per_period,
            o.residuals.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>().join(" ")
        );
    }
    for m in &found.not_periodic {
        println!(
            "  not periodic up to {}T (quasi-periodic or chaotic), from the {} start {}: DF {:.4} / {:.4} over the integration (Poincare points repeat to {:.1e} at best)",
            o.max_period,
            m.start,
            m.start_number,
            m.dynamic_factor[0],
            m.dynamic_factor[1],
            m.repeat_distance
        );
    }
    for a in &found.periodic.attempts {
        println!("  {} start: {} ({})", a.start, a.status, a.note);
    }
}
