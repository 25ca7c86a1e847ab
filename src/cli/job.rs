//! The jobs commands run, parsed and validated from their arguments before anything runs or
//! is written.

use gearsweep::model::{parse_assignment, BaseError, BaseSpec, Gearbox, GearboxParams, Preset};
use gearsweep::simulation::{Signal, SimulationOptions, SimulationSettings};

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
        o.method = args.method;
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
            o.signal = s.parse::<Signal>().map_err(CliError::input)?;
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
        o.series = args.series;
        let settings = o.validate().map_err(CliError::input)?;
        let plot_scale = args.plot_scale;
        Ok(SimulateJob {
            preset,
            params,
            gearbox,
            settings,
            plot_scale,
        })
    }
}

impl ModelArgs {
    /// The preset with every `--set` and model flag applied, built and validated by the same
    /// [`BaseSpec`] as a study's `[base]`; a `--set` of a key the chosen models do not use is
    /// refused, since it would change nothing.
    pub fn params(&self) -> Result<(Preset, GearboxParams), CliError> {
        let mut spec = BaseSpec {
            preset: self.preset,
            models: self.models.0.clone(),
            ..BaseSpec::default()
        };
        for text in &self.set {
            spec.sets
                .push(parse_assignment(text).map_err(CliError::input)?);
        }
        let params = spec.build(&[]).map_err(|e| match e {
            BaseError::Unused { key, why, .. } => CliError::Input(format!(
                "--set {key}: it has no effect here: {why}; remove it or choose the model that uses it"
            )),
            BaseError::Conflict { first, second, .. } => CliError::Input(format!(
                "--set {first} and --set {second} both set the same value; give it once"
            )),
            BaseError::Invalid(e) => CliError::input(e),
        })?;
        Ok((self.preset, params))
    }
}
