//! Parse and validate a study file once: every error names its key and line, and says what
//! to do.

use std::ops::Range;
use std::str::FromStr;

use thiserror::Error;

use super::axes::{overlaps, validate_axis, validate_model_axis, validate_profile_axis};
use super::model_axis::{model_combinations, ModelChoice};
use super::raw::{RawSimulation, RawStudy};
use super::sampling::SOBOL_MAX_DIMENSIONS;
use super::{Axis, AxisDomain, OutputSettings, Sampling, SpectraPolicy, Study};
use crate::model::{nearest, MeshPhase, ParamKey, Preset};
use crate::simulation::{Signal, SimulationOptions};
use crate::solver::Method;

/// A study file that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{}{key}: {message}", line.map_or(String::new(), |l| format!("line {l}: ")))]
pub struct StudyError {
    /// 1-based line of the offending entry, when known.
    pub line: Option<usize>,
    /// The key or table concerned, e.g. `axis[2].key` or `simulation.nfft`.
    pub key: String,
    pub message: String,
}

/// Default variants per Parquet part.
const DEFAULT_CHUNK_SIZE: u64 = 1000;
/// Largest grid accepted; beyond it a study should sample instead.
const MAX_VARIANTS: u64 = 1 << 40;

pub(super) struct Source<'a> {
    pub(super) text: &'a str,
}

impl Source<'_> {
    fn line(&self, span: Range<usize>) -> usize {
        self.text[..span.start.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    pub(super) fn err(
        &self,
        span: Option<Range<usize>>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> StudyError {
        StudyError {
            line: span.map(|s| self.line(s)),
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Turns a TOML or serde error into a located one, with a suggestion for an unknown field.
fn syntax_error(src: &Source, e: toml::de::Error) -> StudyError {
    let message = e.message().to_string();
    let mut key = "study file".to_string();
    let mut text = message.clone();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or_default().to_string();
        let expected: Vec<String> = rest
            .split("expected ")
            .nth(1)
            .unwrap_or_default()
            .split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect();
        key.clone_from(&field);
        text = match nearest(&field, &expected) {
            Some(s) => format!(
                "unknown field (did you mean '{s}'?); valid here: {}",
                expected.join(", ")
            ),
            None => format!("unknown field; valid here: {}", expected.join(", ")),
        };
    }
    if key == "study file" {
        // Name the key of the offending line, when it has one.
        if let Some(span) = e.span() {
            let line = src.text[..span.start.min(src.text.len())]
                .rsplit('\n')
                .next()
                .unwrap_or_default();
            let rest = &src.text[span.start.min(src.text.len())..];
            let full = format!("{line}{}", rest.split('\n').next().unwrap_or_default());
            if let Some((k, _)) = full.split_once('=') {
                key = k.trim().trim_matches('"').to_string();
            }
        }
    }
    src.err(e.span(), key, text)
}

/// Parses and validates a study file's text.
pub fn parse_study(text: &str) -> Result<Study, StudyError> {
    parse_study_with(text, &|path| {
        Err(format!(
            "cannot read '{path}' here: csv profiles need parse_study_with and a file reader"
        ))
    })
}

/// Reads a file named in a study (a csv torque profile), relative to the study file.
pub type FileReader<'a> = &'a dyn Fn(&str) -> Result<String, String>;

/// Parses and validates a study file's text; `read` supplies the contents of the files the
/// study names (the library itself does no I/O).
pub fn parse_study_with(text: &str, read: FileReader) -> Result<Study, StudyError> {
    let src = Source { text };
    let raw: RawStudy = toml::from_str(text).map_err(|e| syntax_error(&src, e))?;
    let header = raw.study.get_ref();
    let name = header.name.get_ref().trim().to_string();
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(src.err(Some(header.name.span()), "study.name", "must be non-empty and use only letters, digits, '-', '_' or '.' (it names the output folder)"));
    }
    let seed = header.seed.unwrap_or(0);

    // Base gearbox.
    let (preset, mut base) = match &raw.base {
        Some(b) => {
            let preset = match &b.preset {
                Some(p) => Preset::from_str(p.get_ref())
                    .map_err(|e| src.err(Some(p.span()), "base.preset", e.to_string()))?,
                None => Preset::Seed,
            };
            (preset, preset.params())
        }
        None => (Preset::Seed, Preset::Seed.params()),
    };
    let mut set_lines = Vec::new();
    if let Some(b) = &raw.base {
        for (k, v) in &b.set {
            let key = ParamKey::parse(k.get_ref()).map_err(|e| {
                src.err(
                    Some(k.span()),
                    format!("base.set.{}", k.get_ref()),
                    e.to_string(),
                )
            })?;
            base.set(key, *v.get_ref());
            set_lines.push((key, v.span()));
        }
    }
    if let Some(phase) = raw.base.as_ref().and_then(|b| b.mesh_phase.as_ref()) {
        base.mesh_phase = MeshPhase::from_str(phase.get_ref())
            .map_err(|e| src.err(Some(phase.span()), "base.mesh_phase", e))?;
    }
    if let Some(d) = raw.base.as_ref().and_then(|b| b.driver.as_ref()) {
        base.driver_model = crate::model::DriverModel::from_str(d.get_ref())
            .map_err(|e| src.err(Some(d.span()), "base.driver", e))?;
    }
    if let Some(m) = raw.base.as_ref().and_then(|b| b.mesh_shape.as_ref()) {
        base.mesh_shape = crate::model::MeshShape::from_str(m.get_ref())
            .map_err(|e| src.err(Some(m.span()), "base.mesh_shape", e))?;
    }
    if let Some(m) = raw.base.as_ref().and_then(|b| b.mesh_stiffness.as_ref()) {
        base.mesh_stiffness = crate::model::MeshStiffnessSource::from_str(m.get_ref())
            .map_err(|e| src.err(Some(m.span()), "base.mesh_stiffness", e))?;
    }
    if let Some(l) = raw.base.as_ref().and_then(|b| b.load.as_ref()) {
        base.load_model = crate::model::LoadModel::from_str(l.get_ref())
            .map_err(|e| src.err(Some(l.span()), "base.load", e))?;
    }
    base.validate().map_err(|e| {
        let span = set_lines
            .iter()
            .find(|(k, _)| e.to_string().contains(&k.name()))
            .map(|(_, s)| s.clone());
        src.err(span, "base", e.to_string())
    })?;

    // Axes.
    let mut axes: Vec<Axis> = Vec::new();
    for (i, a) in raw.axis.iter().enumerate() {
        let axis = if a.get_ref().torque.is_some() {
            validate_profile_axis(&src, i, a, read)?
        } else if a.get_ref().model.is_some() {
            validate_model_axis(&src, i, a)?
        } else {
            validate_axis(&src, i, a)?
        };
        if let AxisDomain::Models(choices) = &axis.domain {
            if let Some(j) = axes.iter().position(|o| o.name() == axis.name()) {
                return Err(src.err(
                    Some(a.span()),
                    format!("axis[{i}]"),
                    format!(
                        "{} is already varied by axis[{j}]; give each model policy one axis",
                        choices[0].policy()
                    ),
                ));
            }
        }
        for k in &axis.keys {
            if let Some(j) = axes
                .iter()
                .position(|other| other.keys.iter().any(|o| o == k || overlaps(*o, *k)))
            {
                return Err(src.err(Some(a.span()), format!("axis[{i}]"), format!("key {k} is already varied by axis[{j}]; vary each key on one axis (use `keys` to couple keys)")));
            }
        }
        axes.push(axis);
    }
    // A key no model of the study uses would make variants that differ in nothing.
    let model_axes: Vec<&[ModelChoice]> = axes
        .iter()
        .filter_map(|a| match &a.domain {
            AxisDomain::Models(c) => Some(c.as_slice()),
            _ => None,
        })
        .collect();
    let models = model_combinations(&base, &model_axes);
    let unused = |k: ParamKey| {
        models
            .iter()
            .map(|m| k.unused_because(m))
            .collect::<Option<Vec<_>>>()
            .map(|why| why[0])
    };
    for (key, span) in &set_lines {
        if let Some(why) = unused(*key) {
            return Err(src.err(
                Some(span.clone()),
                format!("base.set.{key}"),
                format!("{key} has no effect here: {why}; remove it or change the model"),
            ));
        }
    }
    for (i, (axis, a)) in axes.iter().zip(&raw.axis).enumerate() {
        for k in &axis.keys {
            if let Some(why) = unused(*k) {
                return Err(src.err(
                    Some(a.span()),
                    format!("axis[{i}]"),
                    format!("{k} has no effect here: {why}; remove the axis or change the model in [base] (or vary it on a model axis)"),
                ));
            }
        }
    }

    // Sampling.
    let sampling = match &raw.sampling {
        None => Sampling::Grid,
        Some(s) => {
            let r = s.get_ref();
            let method = r.method.as_ref().map_or("grid", |m| m.get_ref().as_str());
            let sseed = r.seed.unwrap_or(seed);
            let samples = |name: &str| {
                r.samples.filter(|n| *n >= 1).ok_or_else(|| {
                    src.err(
                        Some(s.span()),
                        "sampling.samples",
                        format!("{name} sampling needs `samples`, a whole number of at least 1"),
                    )
                })
            };
            match method {
                "grid" => {
                    if r.samples.is_some() {
                        return Err(src.err(Some(s.span()), "sampling.samples", "a grid has as many variants as its axes make; remove `samples` or choose lhs, sobol or random"));
                    }
                    Sampling::Grid
                }
                "lhs" => Sampling::LatinHypercube {
                    samples: samples("lhs")?,
                    seed: sseed,
                },
                "sobol" => Sampling::Sobol {
                    samples: samples("sobol")?,
                    seed: sseed,
                },
                "random" => Sampling::Random {
                    samples: samples("random")?,
                    seed: sseed,
                },
                other => {
                    let span = r.method.as_ref().map(|m| m.span());
                    return Err(src.err(
                        span,
                        "sampling.method",
                        format!("unknown method '{other}'; valid: grid, lhs, sobol, random"),
                    ));
                }
            }
        }
    };
    match sampling {
        Sampling::Grid => {
            for (i, a) in axes.iter().enumerate() {
                if a.grid_len().is_none() {
                    return Err(src.err(Some(raw.axis[i].span()), format!("axis[{i}]"), "a range on a grid needs `count` (grid points); or sample it with lhs, sobol or random"));
                }
            }
            let total = axes
                .iter()
                .try_fold(1u64, |acc, a| acc.checked_mul(a.grid_len().unwrap_or(1)));
            if total.is_none_or(|t| t > MAX_VARIANTS) {
                return Err(src.err(None, "axis", "the grid has more than 2^40 variants; sample it with lhs, sobol or random instead"));
            }
        }
        Sampling::Sobol { samples, .. } => {
            if axes.len() > SOBOL_MAX_DIMENSIONS {
                return Err(src.err(None, "sampling.method", format!("sobol supports at most {SOBOL_MAX_DIMENSIONS} axes, the study has {}; use lhs", axes.len())));
            }
            if samples > 1 << 32 {
                return Err(src.err(
                    None,
                    "sampling.samples",
                    "sobol supports at most 2^32 samples",
                ));
            }
        }
        _ => {}
    }

    // Simulation settings.
    let simulation = simulation_options(&src, raw.simulation.as_ref())?
        .validate()
        .map_err(|e| src.err(None, "simulation", e.to_string()))?;

    let analysis = super::sections::analysis(&src, raw.analysis.as_ref())?;
    let optimize = super::sections::optimize(
        &src,
        raw.optimize.as_ref(),
        &axes,
        &base,
        simulation.options().harmonics,
        &analysis,
    )?;

    // Output.
    let (dir, spectra, chunk_size) = match &raw.output {
        None => (None, SpectraPolicy::None, DEFAULT_CHUNK_SIZE),
        Some(o) => {
            let spectra = match o.spectra.as_ref().map(|s| (s.get_ref().as_str(), s.span())) {
                None | Some(("none", _)) => SpectraPolicy::None,
                Some(("peaks", _)) => SpectraPolicy::Peaks,
                Some(("full", _)) => SpectraPolicy::Full,
                Some((other, span)) => {
                    return Err(src.err(
                        Some(span),
                        "output.spectra",
                        format!("unknown policy '{other}'; valid: none, peaks, full"),
                    ))
                }
            };
            let chunk = o.chunk_size.unwrap_or(DEFAULT_CHUNK_SIZE);
            if chunk == 0 {
                return Err(src.err(None, "output.chunk_size", "must be at least 1"));
            }
            (o.dir.clone(), spectra, chunk)
        }
    };
    if analysis.steady_state == super::SteadyState::Periodic && spectra != SpectraPolicy::None {
        return Err(src.err(
            None,
            "output.spectra",
            "spectra are not kept with analysis.steady_state = \"periodic\" (its exact harmonics are the amp_ columns); set output.spectra = \"none\" or steady_state = \"integrate\"",
        ));
    }
    Ok(Study {
        output: OutputSettings {
            dir: dir.unwrap_or_else(|| format!("results/{name}")),
            spectra,
            chunk_size,
        },
        name,
        description: header.description.clone().unwrap_or_default(),
        seed,
        preset,
        base,
        axes,
        sampling,
        simulation,
        analysis,
        optimize,
    })
}

fn simulation_options(
    src: &Source,
    raw: Option<&RawSimulation>,
) -> Result<SimulationOptions, StudyError> {
    let mut o = SimulationOptions::default();
    let Some(r) = raw else { return Ok(o) };
    macro_rules! take {
        ($field:ident) => {
            if let Some(v) = r.$field {
                o.$field = v.into();
            }
        };
    }
    take!(t_end);
    take!(rtol);
    take!(atol);
    take!(sample_rate_hz);
    take!(harmonics);
    take!(peak_threshold);
    take!(divergence_factor);
    take!(presence_factor);
    o.t_settle = r.t_settle;
    if let Some(n) = r.nfft {
        o.nfft = n as usize;
    }
    if let Some(n) = r.max_peaks {
        o.max_peaks = n as usize;
    }
    if let Some(m) = &r.method {
        o.method = Method::from_str(m.get_ref())
            .map_err(|e| src.err(Some(m.span()), "simulation.method", e.to_string()))?;
    }
    if let Some(s) = &r.signal {
        o.signal = Signal::from_str(s.get_ref())
            .map_err(|e| src.err(Some(s.span()), "simulation.signal", e.to_string()))?;
    }
    Ok(o)
}
