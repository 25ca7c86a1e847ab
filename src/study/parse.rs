//! Parse and validate a study file once, one function per TOML section: every error names
//! its key and line, and says what to do.

use toml::Spanned;

use super::axes::{model_axes, validate_axis, validate_model_axis, validate_profile_axis};
use super::error::StudyError;
use super::raw::{RawAxis, RawBase, RawHeader, RawOutput, RawSampling, RawSimulation, RawStudy};
use super::sections::{analysis, optimize};
pub use super::source::FileReader;
use super::source::{syntax_error, Source};
use crate::model::{BaseError, BaseSpec, GearboxParams, ModelChoice, ParamKey, Policy, Preset};
use crate::row::SteadyState;
use crate::sensitivity::{DEFAULT_LEVELS, MAX_INPUTS};

/// Most grid levels of a Morris design.
const MAX_MORRIS_LEVELS: u64 = 20;
use crate::simulation::{SettingsError, Signal, SimulationOptions};
use crate::solver::Method;
use crate::util::named::{Named, UnknownName};
use crate::util::sampling::SOBOL_MAX_DIMENSIONS;

use super::{AnalysisSettings, Axis, AxisDomain, OutputSettings, Sampling, SpectraPolicy, Study};

/// Default variants per Parquet part.
const DEFAULT_CHUNK_SIZE: u64 = 1000;
/// Most variants per Parquet part (a part's rows are held in memory while it is written).
const MAX_CHUNK_SIZE: u64 = 10_000_000;
/// Largest grid accepted; beyond it a study should sample instead.
const MAX_VARIANTS: u64 = 1 << 40;

/// Parses and validates a study file's text that names no other file.
pub fn parse_study(text: &str) -> Result<Study, StudyError> {
    parse_study_with(text, &|path| {
        Err(format!(
            "cannot read '{path}' here: csv profiles need parse_study_with and a file reader"
        ))
    })
}

/// Parses and validates a study file's text; `read` supplies the contents of the files the
/// study names (the library itself does no I/O).
pub fn parse_study_with(text: &str, read: FileReader) -> Result<Study, StudyError> {
    let src = Source { text };
    let raw: RawStudy = toml::from_str(text).map_err(|e| syntax_error(&src, e))?;
    let (name, description, seed) = header(&src, &raw.study)?;
    let axes = axes(&src, &raw.axis, read)?;
    let (preset, base) = base(&src, raw.base.as_ref(), &axes, &raw.axis)?;
    let sampling = sampling(&src, raw.sampling.as_ref(), seed, &axes, &raw.axis)?;
    let simulation = simulation_options(&src, raw.simulation.as_ref())?
        .validate()
        .map_err(|e| simulation_error(&src, &e))?;
    let harmonics = simulation.options().harmonics;
    let analysis = analysis(&src, raw.analysis.as_ref(), harmonics)?;
    response_applies(&src, &analysis, &base, &axes)?;
    let optimize = optimize(
        &src,
        raw.optimize.as_ref(),
        &axes,
        &base,
        harmonics,
        &analysis,
        seed,
    )?;
    let intervals =
        super::intervals_section::intervals(&src, raw.intervals.as_ref(), &base, &analysis)?;
    let output = output(&src, raw.output.as_ref(), &name, analysis.steady_state)?;
    let base_modes = base
        .validate()
        .ok()
        .and_then(|g| crate::modal::analyse(&g).ok());
    Ok(Study {
        name,
        description,
        seed,
        preset,
        base,
        base_modes,
        axes,
        sampling,
        simulation,
        analysis,
        optimize,
        intervals,
        output,
    })
}

/// `[study]`: the name (it names the output folder), description and master seed.
fn header(src: &Source, raw: &Spanned<RawHeader>) -> Result<(String, String, u64), StudyError> {
    let header = raw.get_ref();
    let name = header.name.get_ref().trim().to_string();
    let allowed = |c: char| c.is_ascii_alphanumeric() || "-_.".contains(c);
    if name.is_empty() || !name.chars().all(allowed) {
        return Err(src.err(Some(header.name.span()), "study.name", "must be non-empty and use only letters, digits, '-', '_' or '.' (it names the output folder)"));
    }
    let description = header.description.clone().unwrap_or_default();
    Ok((name, description, header.seed.unwrap_or(0)))
}

/// `[[axis]]`: each validated, and no key or model policy varied by two axes.
fn axes(src: &Source, raw: &[Spanned<RawAxis>], read: FileReader) -> Result<Vec<Axis>, StudyError> {
    let mut axes: Vec<Axis> = Vec::new();
    for (i, a) in raw.iter().enumerate() {
        let axis = if a.get_ref().torque.is_some() {
            validate_profile_axis(src, i, a, read)?
        } else if a.get_ref().model.is_some() {
            validate_model_axis(src, i, a)?
        } else {
            validate_axis(src, i, a)?
        };
        let clash = |j: usize, what: String| {
            src.err(
                Some(a.span()),
                format!("axis[{i}]"),
                format!("{what} is already varied by axis[{j}]"),
            )
        };
        if let AxisDomain::Models(choices) = &axis.domain {
            if let Some(j) = axes.iter().position(|o| o.name() == axis.name()) {
                let policy = choices[0].policy();
                return Err(
                    clash(j, format!("{policy}")).with_hint("give each model policy one axis")
                );
            }
        }
        for k in &axis.keys {
            if let Some(j) = axes
                .iter()
                .position(|o| o.keys.iter().any(|o| o.overlaps(*k)))
            {
                return Err(clash(j, format!("key {k}"))
                    .with_hint("vary each key on one axis (use `keys` to couple keys)"));
            }
        }
        axes.push(axis);
    }
    Ok(axes)
}

/// Refuses a speed response no variant can have: it needs the periodic form (time-phased
/// meshes, constant torques, torque driver and load, no gear errors), and without a model or
/// torque-profile axis every variant has the base's form.
fn response_applies(
    src: &Source,
    analysis: &AnalysisSettings,
    base: &GearboxParams,
    axes: &[Axis],
) -> Result<(), StudyError> {
    let varies_form = axes.iter().any(|a| {
        matches!(
            a.domain,
            AxisDomain::Models(_) | AxisDomain::Profiles { .. }
        )
    });
    let periodic = base.validate().map_or(true, |g| g.is_periodic());
    if analysis.response_points == 0 || varies_form || periodic {
        return Ok(());
    }
    Err(src.err_at(
        src.key_line("analysis", "response_points"),
        "analysis.response_points",
        "a speed response needs the periodic form (mesh_phase = time, constant torques, torque driver and load, no gear errors), which no variant of this study has: remove response_points or change [base]",
    ))
}

/// `[base]`: the preset, its overrides and models, built by the same [`BaseSpec`] as
/// `simulate`; then no axis may vary a key that no model of the study uses.
fn base(
    src: &Source,
    raw: Option<&RawBase>,
    axes: &[Axis],
    raw_axes: &[Spanned<RawAxis>],
) -> Result<(Preset, crate::model::GearboxParams), StudyError> {
    let mut spec = BaseSpec::default();
    let mut spans = Vec::new();
    if let Some(b) = raw {
        if let Some(p) = &b.preset {
            spec.preset = p
                .get_ref()
                .parse()
                .map_err(|e: UnknownName| src.err(Some(p.span()), "base.preset", e.to_string()))?;
        }
        for (k, v) in &b.set {
            let at = format!("base.set.{}", k.get_ref());
            let key = ParamKey::parse(k.get_ref())
                .map_err(|e| src.err(Some(k.span()), &at, e.to_string()))?;
            spec.sets.push((key, *v.get_ref()));
            spans.push(v.span());
        }
        spec.models = base_models(src, b)?;
    }
    let model_axes = model_axes(axes);
    let located = |e: BaseError| match e {
        BaseError::Unused { index, key, why } => src.err(
            Some(spans[index].clone()),
            format!("base.set.{key}"),
            format!("{key} has no effect here: {why}; remove it or change the model"),
        ),
        BaseError::Conflict {
            index,
            first,
            second,
        } => src.err(
            Some(spans[index].clone()),
            format!("base.set.{second}"),
            format!("{first} and {second} both set the same value; give it once"),
        ),
        BaseError::Invalid(e) => {
            let text = e.to_string();
            let span = spec
                .sets
                .iter()
                .zip(&spans)
                .find(|((k, _), _)| text.contains(&k.name()));
            src.err(span.map(|(_, s)| s.clone()), "base", text)
        }
    };
    let params = spec.assemble(&model_axes).map_err(located)?;
    // The base must make a gearbox once its axes are applied (a key an axis varies need not
    // be in [base.set] too; giving it in both is refused below).
    let mut first = params.clone();
    for axis in axes {
        match axis.grid_len() {
            Some(_) => axis.apply_grid_point(0, &mut first),
            None => axis.apply_sampled_point(0.0, &mut first),
        }
    }
    first
        .validate()
        .map_err(|e| located(BaseError::Invalid(e)))?;
    for (i, (axis, a)) in axes.iter().zip(raw_axes).enumerate() {
        for k in &axis.keys {
            if let Some(((set, _), span)) = spec
                .sets
                .iter()
                .zip(&spans)
                .find(|((s, _), _)| s.overlaps(*k))
            {
                return Err(src.err(
                    Some(span.clone()),
                    format!("base.set.{set}"),
                    format!("{set} is also varied by axis[{i}] ({k}); the axis would override it: remove one of them"),
                ));
            }
            if let Some(why) = crate::model::unused_by_all(*k, params.models, &model_axes) {
                return Err(src.err(
                    Some(a.span()),
                    format!("axis[{i}]"),
                    format!("{k} has no effect here: {why}; remove the axis or change the model in [base] (or vary it on a model axis)"),
                ));
            }
        }
    }
    Ok((spec.preset, params))
}

/// The model policies named in `[base]` (`mesh_shape = "contact_length"`).
fn base_models(src: &Source, b: &RawBase) -> Result<Vec<ModelChoice>, StudyError> {
    let mut out = Vec::new();
    for (name, value) in &b.models {
        let line = src.key_line("base", name);
        let at = format!("base.{name}");
        let policy: Policy = name.parse().map_err(|e: UnknownName| {
            let mut valid = vec!["preset".to_string(), "set".to_string()];
            valid.extend(e.valid);
            let e = UnknownName::new("field of [base]", name, &valid);
            src.err_at(line, &at, e.to_string())
        })?;
        let text = value.as_str().ok_or_else(|| {
            src.err_at(
                line,
                &at,
                format!(
                    "must be a name in quotes, one of {}",
                    policy.value_names().join(", ")
                ),
            )
        })?;
        out.push(
            policy
                .parse_value(text)
                .map_err(|e| src.err_at(line, &at, e.to_string()))?,
        );
    }
    Ok(out)
}

/// `[sampling]`: the method and, for lhs, sobol and random, the sample count and seed.
fn sampling(
    src: &Source,
    raw: Option<&Spanned<RawSampling>>,
    study_seed: u64,
    axes: &[Axis],
    raw_axes: &[Spanned<RawAxis>],
) -> Result<Sampling, StudyError> {
    let sampling = match raw {
        None => Sampling::Grid,
        Some(s) => sampling_method(src, s, study_seed)?,
    };
    match sampling {
        Sampling::Grid => {
            for (i, a) in axes.iter().enumerate() {
                if a.grid_len().is_none() {
                    return Err(src.err(Some(raw_axes[i].span()), format!("axis[{i}]"), "a range on a grid needs `count` (grid points); or sample it with lhs, sobol or random"));
                }
            }
            let total = axes
                .iter()
                .try_fold(1u64, |acc, a| acc.checked_mul(a.grid_len().unwrap_or(1)));
            if total.is_none_or(|t| t > MAX_VARIANTS) {
                let last = raw_axes.last().map(|a| a.span());
                return Err(src.err(last, "axis", "the grid has more than 2^40 variants; sample it with lhs, sobol or random instead"));
            }
        }
        Sampling::LatinHypercube { .. }
        | Sampling::Random { .. }
        | Sampling::Sobol { .. }
        | Sampling::Saltelli { .. }
        | Sampling::Morris { .. }
            if axes
                .iter()
                .any(|a| matches!(a.domain, AxisDomain::Range { count: Some(_), .. })) =>
        {
            let i = axes
                .iter()
                .position(|a| matches!(a.domain, AxisDomain::Range { count: Some(_), .. }))
                .expect("found");
            return Err(src.err(Some(raw_axes[i].span()), format!("axis[{i}].count"), "`count` is only used on a grid; lhs, sobol and random sample the range anywhere: remove it"));
        }
        Sampling::Sobol { samples, .. } => {
            if axes.len() > SOBOL_MAX_DIMENSIONS {
                return Err(src.err(raw.map(|s| s.span()), "sampling.method", format!("sobol supports at most {SOBOL_MAX_DIMENSIONS} axes, the study has {}; use lhs", axes.len())));
            }
            if samples > 1 << 32 {
                return Err(src.err(
                    raw.map(|s| s.span()),
                    "sampling.samples",
                    "sobol supports at most 2^32 samples",
                ));
            }
        }
        Sampling::Saltelli { base_samples, .. } => {
            let d = axes.len();
            if d == 0 || d > MAX_INPUTS {
                return Err(src.err(raw.map(|s| s.span()), "sampling.method", format!("saltelli needs 1 to {MAX_INPUTS} axes (its base is a {}-dimensional Sobol sequence), the study has {d}", 2 * MAX_INPUTS)));
            }
            if !(2..=1 << 32).contains(&base_samples) {
                return Err(src.err(
                    raw.map(|s| s.span()),
                    "sampling.samples",
                    "saltelli needs 2 to 2^32 base samples (N; the study has N (d + 2) variants)",
                ));
            }
        }
        _ => {}
    }
    Ok(sampling)
}

fn sampling_method(
    src: &Source,
    s: &Spanned<RawSampling>,
    study_seed: u64,
) -> Result<Sampling, StudyError> {
    let r = s.get_ref();
    let method = r.method.as_ref().map_or("grid", |m| m.get_ref().as_str());
    let seed = r.seed.unwrap_or(study_seed);
    let samples = |name: &str| {
        r.samples.filter(|n| *n >= 1).ok_or_else(|| {
            src.err(
                Some(s.span()),
                "sampling.samples",
                format!("{name} sampling needs `samples`, a whole number of at least 1"),
            )
        })
    };
    if method != "morris" && r.levels.is_some() {
        return Err(src.err(
            Some(s.span()),
            "sampling.levels",
            format!("`levels` is the Morris grid's; {method} sampling takes none: remove it or choose method = \"morris\""),
        ));
    }
    Ok(match method {
        "grid" => {
            if r.samples.is_some() {
                return Err(src.err(Some(s.span()), "sampling.samples", "a grid has as many variants as its axes make; remove `samples` or choose lhs, sobol or random"));
            }
            Sampling::Grid
        }
        "lhs" => Sampling::LatinHypercube {
            samples: samples("lhs")?,
            seed,
        },
        "sobol" => Sampling::Sobol {
            samples: samples("sobol")?,
            seed,
        },
        "random" => Sampling::Random {
            samples: samples("random")?,
            seed,
        },
        "saltelli" => Sampling::Saltelli {
            base_samples: samples("saltelli")?,
            seed,
        },
        "morris" => {
            let levels = r.levels.unwrap_or(u64::from(DEFAULT_LEVELS));
            if !(2..=MAX_MORRIS_LEVELS).contains(&levels) || !levels.is_multiple_of(2) {
                return Err(src.err(Some(s.span()), "sampling.levels", format!("{levels}: a Morris grid needs an even number of levels from 2 to {MAX_MORRIS_LEVELS} (default 4)")));
            }
            Sampling::Morris {
                trajectories: samples("morris")?,
                levels: levels as u32,
                seed,
            }
        }
        other => {
            let e = UnknownName::new(
                "sampling method",
                other,
                &["grid", "lhs", "sobol", "random", "saltelli", "morris"],
            );
            return Err(src.err(
                r.method.as_ref().map(|m| m.span()),
                "sampling.method",
                e.to_string(),
            ));
        }
    })
}

/// A `[simulation]` setting that cannot be used, at its key and line (the table's line when
/// the value is a default).
fn simulation_error(src: &Source, e: &SettingsError) -> StudyError {
    let name = match e {
        SettingsError::OutOfRange { name, .. } => *name,
        SettingsError::WindowTooShort { .. } => "nfft",
        SettingsError::UnknownSignal { .. } => "signal",
    };
    // A window too short for a default nfft is the fault of t_end or t_settle.
    let line = src
        .key_line("simulation", name)
        .or_else(|| {
            ["t_end", "t_settle"]
                .iter()
                .find_map(|k| src.key_line("simulation", k))
        })
        .or_else(|| src.table_line("simulation"));
    src.err_at(line, format!("simulation.{name}"), e.to_string())
}

/// `[simulation]`: the settings of every run, on top of `gearsweep simulate`'s defaults.
fn simulation_options(
    src: &Source,
    raw: Option<&RawSimulation>,
) -> Result<SimulationOptions, StudyError> {
    let mut o = SimulationOptions::default();
    let Some(r) = raw else { return Ok(o) };
    macro_rules! take {
        ($($field:ident),*) => {
            $(if let Some(v) = r.$field {
                o.$field = v.into();
            })*
        };
    }
    take!(
        t_end,
        rtol,
        atol,
        sample_rate_hz,
        harmonics,
        peak_threshold,
        divergence_factor,
        presence_factor
    );
    o.t_settle = r.t_settle;
    if let Some(n) = r.nfft {
        o.nfft = n as usize;
    }
    if let Some(n) = r.max_peaks {
        o.max_peaks = n as usize;
    }
    if let Some(m) = &r.method {
        o.method = Method::parse_name(m.get_ref())
            .map_err(|e| src.err(Some(m.span()), "simulation.method", e.to_string()))?;
    }
    if let Some(s) = &r.signal {
        o.signal = s
            .get_ref()
            .parse::<Signal>()
            .map_err(|e| src.err(Some(s.span()), "simulation.signal", e.to_string()))?;
    }
    Ok(o)
}

/// `[output]`: the folder, the spectra kept and the part size.
fn output(
    src: &Source,
    raw: Option<&RawOutput>,
    name: &str,
    steady: SteadyState,
) -> Result<OutputSettings, StudyError> {
    let mut out = OutputSettings {
        dir: format!("results/{name}"),
        spectra: SpectraPolicy::None,
        chunk_size: DEFAULT_CHUNK_SIZE,
    };
    let Some(o) = raw else { return Ok(out) };
    if let Some(s) = &o.spectra {
        out.spectra = SpectraPolicy::parse_name(s.get_ref())
            .map_err(|e| src.err(Some(s.span()), "output.spectra", e.to_string()))?;
    }
    out.chunk_size = o.chunk_size.unwrap_or(DEFAULT_CHUNK_SIZE);
    if !(1..=MAX_CHUNK_SIZE).contains(&out.chunk_size) {
        let line = src.key_line("output", "chunk_size");
        return Err(src.err_at(
            line,
            "output.chunk_size",
            format!("must be between 1 and {MAX_CHUNK_SIZE} variants per part"),
        ));
    }
    if let Some(dir) = &o.dir {
        out.dir.clone_from(dir);
    }
    if steady == SteadyState::Periodic && out.spectra != SpectraPolicy::None {
        return Err(src.err(
            None,
            "output.spectra",
            "spectra are not kept with analysis.steady_state = \"periodic\" (its exact harmonics are the amp_ columns); set output.spectra = \"none\" or steady_state = \"integrate\"",
        ));
    }
    Ok(out)
}
