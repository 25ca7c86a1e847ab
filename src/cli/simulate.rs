//! `gearsweep simulate`: one gearbox, from preset and overrides to report, files and plots.

use std::str::FromStr;

use gearsweep::model::{parse_assignment, Gearbox, GearboxParams, MeshPhase, Preset};
use gearsweep::simulation::{
    simulate, SeriesPolicy, Signal, SimulationOptions, SimulationReport, SimulationSettings,
};
use gearsweep::solver::Method;

use super::output::{self, report_json};
use super::plot::AmplitudeScale;
use super::{CliError, ModelArgs, SimulateArgs};

/// Everything `simulate` needs, parsed and validated before anything runs or is written.
pub struct SimulateJob {
    pub preset: Preset,
    pub params: GearboxParams,
    pub gearbox: Gearbox,
    pub settings: SimulationSettings,
    pub plot_scale: AmplitudeScale,
}

impl SimulateJob {
    pub fn from_args(args: &SimulateArgs) -> Result<SimulateJob, CliError> {
        let (preset, params) = args.model.params()?;
        let gearbox = params.validate().map_err(CliError::input)?;
        let mut o = SimulationOptions::default();
        if let Some(v) = args.t_end {
            o.t_end = v;
        }
        o.t_settle = args.t_settle;
        if let Some(m) = &args.method {
            o.method = Method::from_str(m).map_err(CliError::input)?;
        }
        if let Some(v) = args.rtol {
            o.rtol = v;
        }
        if let Some(v) = args.atol {
            o.atol = v;
        }
        if let Some(v) = args.sample_rate {
            o.sample_rate_hz = v;
        }
        if let Some(v) = args.nfft {
            o.nfft = v;
        }
        if let Some(s) = &args.signal {
            o.signal = Signal::from_str(s).map_err(CliError::input)?;
        }
        if let Some(v) = args.harmonics {
            o.harmonics = v;
        }
        if let Some(v) = args.presence_factor {
            o.presence_factor = v;
        }
        if let Some(v) = args.peak_threshold {
            o.peak_threshold = v;
        }
        if let Some(s) = &args.series {
            o.series = match s.as_str() {
                "window" => SeriesPolicy::Window,
                "full" => SeriesPolicy::Full,
                other => {
                    return Err(CliError::Input(format!(
                        "unknown series policy '{other}'; valid: window, full"
                    )))
                }
            };
        }
        let settings = o.validate().map_err(CliError::input)?;
        let plot_scale = AmplitudeScale::from_str(&args.plot_scale)?;
        Ok(SimulateJob {
            preset,
            params,
            gearbox,
            settings,
            plot_scale,
        })
    }
}

pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let job = SimulateJob::from_args(args)?;
    let report = simulate(&job.gearbox, &job.settings)
        .map_err(|e| CliError::Internal(format!("modal analysis failed: {e}")))?;
    let json = report_json(&job, &report);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json).expect("report serialises")
        );
    } else {
        print_summary(&job, &report);
    }
    if let Some(dir) = &args.out {
        output::write_outputs(dir, &job, &report, &json)?;
        if !args.json {
            println!("wrote {}", dir.display());
        }
    }
    if report.status.is_ok() {
        Ok(())
    } else {
        Err(CliError::RunFailed {
            status: report.status.clone(),
            reason: report.status_reason.clone(),
        })
    }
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
        "characteristic frequencies (amplitude in the steady window; present = at least {}x the local noise floor):",
        o.presence_factor
    );
    for c in &r.characteristic {
        println!(
            "  {:<11} {:9.3} Hz   {:.3e} {}   rel {:.2e}   floor x{:<9.3}  {}",
            c.name,
            c.freq_hz,
            c.amplitude,
            o.signal.unit(),
            c.rel_amplitude,
            c.floor_ratio,
            if c.present { "present" } else { "absent" }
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
    }
    for n in &r.notes {
        println!("note: {n}");
    }
}

impl ModelArgs {
    /// The preset with every `--set` and model policy applied (not yet validated); a `--set`
    /// of a key the chosen models do not use is refused, since it would change nothing.
    pub fn params(&self) -> Result<(Preset, GearboxParams), CliError> {
        let preset = Preset::from_str(&self.preset).map_err(CliError::input)?;
        let mut params = preset.params();
        let mut set_keys = Vec::new();
        for text in &self.set {
            let (key, value) = parse_assignment(text).map_err(CliError::input)?;
            params.set(key, value);
            set_keys.push(key);
        }
        match self.mesh_phase.as_deref() {
            None | Some("time") => {}
            Some("rotation") => params.mesh_phase = MeshPhase::Rotation,
            Some(other) => {
                return Err(CliError::Input(format!(
                    "unknown mesh phase '{other}'; valid: time, rotation"
                )))
            }
        }
        if let Some(d) = &self.driver {
            params.driver_model = d.parse().map_err(CliError::Input)?;
        }
        if let Some(m) = &self.mesh_shape {
            params.mesh_shape = m.parse().map_err(CliError::Input)?;
        }
        if let Some(l) = &self.load {
            params.load_model = l.parse().map_err(CliError::Input)?;
        }
        if let Some(m) = &self.mesh_stiffness {
            params.mesh_stiffness = m.parse().map_err(CliError::Input)?;
        }
        for key in set_keys {
            if let Some(why) = key.unused_because(&params) {
                return Err(CliError::Input(format!(
                    "--set {key}: it has no effect here: {why}; remove it or choose the model that uses it"
                )));
            }
        }
        Ok((preset, params))
    }
}
