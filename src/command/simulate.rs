//! One simulation: the job (gearbox, settings, plot scale) validated before anything runs,
//! its report with the periodic orbits of a gearbox with backlash if asked, the report's JSON
//! (`simulate --json`, report.json), and the files `simulate --out` writes.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{json, Value};

use crate::chart::save;
use crate::chart::spectrum::{plot_spectrum, AmplitudeScale, MarkSet, SpectrumPlot};
use crate::dataset::OutputFolder;
use crate::model::{Gearbox, GearboxParams, Preset};
use crate::nonlinear::{attractors, AttractorOptions, Attractors};
use crate::simulation::{simulate, SimulationOptions, SimulationReport, SimulationSettings};
use crate::spectrum::AmplitudeSpectrum;

use super::CommandError;

/// Everything a simulation needs, validated before anything runs or is written.
#[derive(Debug, Clone)]
pub struct SimulateJob {
    /// The preset the gearbox started from (named in reports and titles).
    pub preset: Preset,
    /// The parameters, every override and model choice applied.
    pub params: GearboxParams,
    pub gearbox: Gearbox,
    pub settings: SimulationSettings,
    /// The amplitude axis of the spectrum plots (default log).
    pub plot_scale: AmplitudeScale,
    /// Whether to search every attractor of a gearbox with backlash (default no).
    pub orbits: bool,
}

/// What a simulation found: the run's report and, if asked, the attractors with backlash.
#[derive(Debug, Clone)]
pub struct SimulateAnswer {
    pub report: SimulationReport,
    pub orbits: Option<Attractors>,
    /// The JSON `simulate --json` prints and report.json holds.
    pub json: Value,
}

/// Refused `orbits` (a gearbox they do not apply to).
const ORBITS_NEED: &str = "needs backlash (mesh.backlash > 0) and the periodic form (mesh_phase = time, constant torques, torque driver and load, no gear errors); the linear orbit is `gearsweep modes`' and `run`'s steady_state = \"periodic\"";

impl SimulateJob {
    /// Validates `params` and `options` into a job.
    pub fn new(
        preset: Preset,
        params: GearboxParams,
        options: SimulationOptions,
        plot_scale: AmplitudeScale,
        orbits: bool,
    ) -> Result<SimulateJob, CommandError> {
        let gearbox = params.validate()?;
        let settings = options.validate()?;
        if orbits && !(gearbox.has_backlash() && gearbox.is_periodic()) {
            return Err(CommandError::option("orbits", ORBITS_NEED));
        }
        Ok(SimulateJob {
            preset,
            params,
            gearbox,
            settings,
            plot_scale,
            orbits,
        })
    }

    /// Runs the job. A run that ends early is an answer too: its status says why.
    pub fn run(&self) -> Result<SimulateAnswer, CommandError> {
        let report = simulate(&self.gearbox, &self.settings)?;
        let orbits = if self.orbits {
            let signal = self.settings.options().signal;
            Some(
                attractors(&self.gearbox, signal, &AttractorOptions::default())
                    .map_err(CommandError::Shooting)?,
            )
        } else {
            None
        };
        let mut json = report_json(self, &report);
        if let Some(found) = &orbits {
            json["periodic_orbits"] =
                serde_json::to_value(&found.periodic).expect("orbits serialise");
            json["not_periodic"] =
                serde_json::to_value(&found.not_periodic).expect("motions serialise");
            json["attractors"] = json!(found.count());
            json["dynamic_factor_worst"] = json!(found.worst_dynamic_factor());
            json["attractor_search"] = serde_json::to_value(found.options).expect("options");
        }
        Ok(SimulateAnswer {
            report,
            orbits,
            json,
        })
    }
}

impl SimulateAnswer {
    /// Writes report.json, timeseries.csv and, for a completed run, spectrum.csv and the
    /// spectrum plots into `folder`.
    pub fn write(&self, folder: &OutputFolder, job: &SimulateJob) -> Result<(), CommandError> {
        write_outputs(folder, job, &self.report, &self.json)
    }
}

/// The one JSON object `simulate --json` prints and `report.json` holds.
fn report_json(job: &SimulateJob, r: &SimulationReport) -> Value {
    // The resolved values: km from ISO 6336 when that is the source.
    let params: serde_json::Map<String, Value> = job
        .gearbox
        .params()
        .columns()
        .into_iter()
        .map(|(k, v)| (k, json!(v)))
        .collect();
    let o = job.settings.options();
    json!({
        "gearsweep_version": env!("CARGO_PKG_VERSION"),
        "preset": job.preset.name(),
        "parameters": params,
        "settings": job.settings,
        "signal": { "name": o.signal.name(), "unit": o.signal.unit() },
        "status": r.status.name(),
        "status_reason": r.status_reason,
        "natural_frequencies_hz": r.modal.natural_frequencies_hz(),
        "damping_ratios": r.modal.damping_ratios(),
        "damped_frequencies_hz": r.modal.damped_frequencies_hz(),
        "mode_shapes": r.modal.modes.iter().map(|m| m.shape).collect::<Vec<_>>(),
        "rigid_body_mode": r.modal.rigid_body_mode,
        "mesh_frequencies_hz": r.frequencies.mesh_hz,
        "frequencies": r.frequencies,
        "characteristic_frequencies": r.characteristic,
        "peaks": r.peaks.iter().map(|p| json!({
            "freq_hz": p.freq_hz,
            "amplitude": p.amplitude,
            "rel_amplitude": p.rel_amplitude,
            "label": p.label,
        })).collect::<Vec<_>>(),
        "metrics": r.metrics,
        "static_loads": r.static_loads,
        "meshes": job.gearbox.meshes().iter().map(|m| json!({
            "shape": m.shape,
            "mean_stiffness_n_per_m": m.mean_stiffness,
            // k = km + variation * s(phase): kv for the sinusoid and the rectangle, km for the
            // contact length (its variation comes from the geometry).
            "variation_n_per_m": m.variation,
            "variation_is": if m.shape.uses_kv() { "kv" } else { "km" },
            "stiffness_min_n_per_m": m.stiffness_extremes().0,
            "stiffness_max_n_per_m": m.stiffness_extremes().1,
            "contact": m.geometry,
            "fourier_terms": m.contact.fourier_terms,
            "mesh_stiffness_source": job.gearbox.models().mesh_stiffness,
            "iso6336": m.iso,
        })).collect::<Vec<_>>(),
        "operating_point": {
            "driver_torque_nm": job.gearbox.driver_torque(),
            "load_torque_nm": job.gearbox.load_torque(),
            "overall_ratio": job.gearbox.overall_ratio(),
            "nominal_speeds_rad_s": job.gearbox.nominal_speeds().as_slice(),
        },
        "solver": r.solver,
        "notes": r.notes,
    })
}

/// Writes report.json, timeseries.csv and, for a completed run, spectrum.csv and the plots.
/// The folder's earlier outputs are replaced whole (a failed run writes no spectrum: an old
/// one must not stay beside its report).
fn write_outputs(
    folder: &OutputFolder,
    job: &SimulateJob,
    r: &SimulationReport,
    json: &Value,
) -> Result<(), CommandError> {
    folder.replace_whole(|out| {
        let pretty = serde_json::to_string_pretty(json).expect("report serialises");
        out.write("report.json", pretty.as_bytes())?;
        out.write("timeseries.csv", timeseries_csv(job, r).as_bytes())?;
        let Some(spectrum) = &r.spectrum else {
            return Ok(());
        };
        out.write("spectrum.csv", spectrum_csv(spectrum).as_bytes())?;
        write_plots(out.dir(), job, r, spectrum)
    })
}

/// `t_s,<signal>_<unit>` rows of the recorded series.
fn timeseries_csv(job: &SimulateJob, r: &SimulationReport) -> String {
    let signal = job.settings.options().signal;
    let unit = signal.unit().replace('/', "_per_");
    let mut csv = format!("t_s,{}_{unit}\n", signal.name());
    for (k, v) in r.series.values.iter().enumerate() {
        let _ = writeln!(csv, "{:.8},{v:.12e}", r.series.time(k));
    }
    csv
}

/// `freq_hz,amplitude,rel_amplitude` rows of the spectrum.
fn spectrum_csv(spectrum: &AmplitudeSpectrum) -> String {
    let rel = spectrum.relative();
    let mut csv = String::from("freq_hz,amplitude,rel_amplitude\n");
    for (k, (a, ra)) in spectrum.amplitude.iter().zip(&rel).enumerate() {
        let _ = writeln!(csv, "{:.6},{a:.9e},{ra:.9e}", spectrum.freq(k));
    }
    csv
}

/// The small print under a plot: the stiffness assumption and the analysis settings.
fn plot_footnote(job: &SimulateJob, r: &SimulationReport, spectrum: &AmplitudeSpectrum) -> String {
    let o = job.settings.options();
    let meshes = job.gearbox.meshes();
    let stiffness_note = if meshes.iter().all(|m| m.shape.uses_kv()) {
        let kv: Vec<String> = job
            .params
            .meshes
            .iter()
            .map(|m| m.kv_ratio.to_string())
            .collect();
        format!("kv/km = {} (assumed; the seed gives none)", kv.join(", "))
    } else {
        let eps: Vec<String> = meshes
            .iter()
            .map(|m| {
                format!(
                    "{:.3}/{:.3}",
                    m.contact.profile_ratio, m.contact.overlap_ratio
                )
            })
            .collect();
        format!(
            "k ~ contact length, eps_alpha/eps_beta = {}",
            eps.join(", ")
        )
    };
    let (w0, w1) = r
        .metrics
        .as_ref()
        .map_or((0.0, 0.0), |m| (m.window_start_s, m.window_end_s));
    format!(
        "{stiffness_note} | {} rtol {:e} | Hann, nfft {}, \
         {:.2} Hz/bin, window {w0:.3}-{w1:.3} s | dots: peaks | solid: present (>= {}x floor), dashed: not",
        o.method,
        o.rtol,
        o.nfft,
        spectrum.resolution_hz(),
        o.presence_factor,
    )
}

/// The two spectrum views, as the seed's figures 4 and 5.
fn write_plots(
    dir: &Path,
    job: &SimulateJob,
    r: &SimulationReport,
    spectrum: &AmplitudeSpectrum,
) -> Result<(), CommandError> {
    let signal = job.settings.options().signal;
    let footnote = plot_footnote(job, r, spectrum);
    let views = [
        (
            "spectrum_0-1500Hz.png",
            1500.0,
            "mesh frequencies and their multiples (cf. seed Fig. 4)",
            MarkSet::Mesh,
        ),
        (
            "spectrum_0-500Hz.png",
            500.0,
            "gear-generated frequencies (cf. seed Fig. 5)",
            MarkSet::All,
        ),
    ];
    for (name, f_max, title, marks) in views {
        let path = dir.join(name);
        let plot = SpectrumPlot {
            spectrum,
            characteristic: &r.characteristic,
            peaks: &r.peaks,
            f_max,
            title: format!("{}: {} spectrum, {title}", job.preset, signal.description()),
            footnote: footnote.clone(),
            marks,
            scale: job.plot_scale,
        };
        save(&path, |tmp| plot_spectrum(tmp, &plot))?;
    }
    Ok(())
}
