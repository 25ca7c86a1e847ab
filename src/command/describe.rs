//! A study described in words, as `check` prints it and the report says it: its base, sampling,
//! axes, settings and optimization, and a timed estimate of its cost.

use std::time::Instant;

use crate::optimize::{OptimizeSpec, SurrogateKind};
use crate::study::{AxisDomain, Sampling, Study};
use crate::variant_run::run_variant;

/// Variants timed by [`estimate`], spread over the study.
const TIMED_VARIANTS: u64 = 3;

/// The study in lines: name and count, description, base, sampling, axes, simulation,
/// analysis, optimization and output.
pub fn describe(study: &Study) -> Vec<String> {
    let mut lines = vec![format!(
        "study '{}': {} variants",
        study.name,
        study.variant_count()
    )];
    if !study.description.is_empty() {
        lines.push(format!("  {}", study.description));
    }
    let models: Vec<String> = study
        .base
        .models
        .choices()
        .iter()
        .map(|c| format!("{} = {}", c.policy(), c.value()))
        .collect();
    lines.push(format!(
        "base: preset {}; {}",
        study.preset,
        models.join(", ")
    ));
    lines.push(format!("sampling: {}", sampling(&study.sampling)));
    for (i, a) in study.axes.iter().enumerate() {
        lines.push(format!("axis {i}: {}: {}", a.name(), domain(&a.domain)));
    }
    let o = study.simulation.options();
    lines.push(format!(
        "simulation: {} s, {} rtol {:e}, {} Hz, nfft {}, signal {}",
        o.t_end, o.method, o.rtol, o.sample_rate_hz, o.nfft, o.signal
    ));
    let a = &study.analysis;
    lines.push(format!(
        "analysis: steady state {}, stability {}, resonance margin {}",
        a.steady_state.name(),
        a.stability.name(),
        a.speed_range
            .map_or("at each variant's speed".to_string(), |r| format!(
                "over {}-{} rpm",
                r.min_rpm, r.max_rpm
            ))
    ));
    if a.response_points > 0 {
        let search = match a.response_search_points {
            0 => "period-doubled branches followed, no attractor search".to_string(),
            k => format!("period-doubled branches followed, attractor search at {k} speeds"),
        };
        lines.push(format!(
            "speed response: {} points over the range, {search}",
            a.response_points
        ));
    }
    if let Some(opt) = &study.optimize {
        lines.push(format!("optimize: {}", optimize(opt)));
    }
    lines.push(format!(
        "output: {} (spectra: {}, {} variants per part)",
        study.output.dir,
        study.output.spectra.name(),
        study.output.chunk_size
    ));
    lines
}

/// The sampling in words ("latin hypercube, 200 samples, seed 7").
pub fn sampling(s: &Sampling) -> String {
    match *s {
        Sampling::Grid => "full grid (every combination of the axes' values)".to_string(),
        Sampling::LatinHypercube { samples, seed } => {
            format!("latin hypercube, {samples} samples, seed {seed}")
        }
        Sampling::Sobol { samples, seed } => format!("sobol, {samples} samples, seed {seed}"),
        Sampling::Random { samples, seed } => {
            format!("random (independent uniform), {samples} samples, seed {seed}")
        }
        Sampling::Saltelli { base_samples, seed } => {
            format!("saltelli, {base_samples} base samples, seed {seed}")
        }
        Sampling::Morris {
            trajectories,
            levels,
            seed,
        } => format!("morris, {trajectories} trajectories on {levels} levels, seed {seed}"),
    }
}

/// A study's cost, timed on a few variants (first, middle, last) and extrapolated to the
/// whole study on `threads` threads. Approximate: variants near a resonance or unstable
/// ones cost more or less.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Wall time of the whole study, s.
    pub total_s: f64,
    /// Mean wall time of one timed variant, s.
    pub per_variant_s: f64,
    pub threads: usize,
    /// The variants timed.
    pub timed: Vec<u64>,
}

/// Times a few variants of `study` (this runs them).
pub fn estimate(study: &Study, threads: usize) -> Estimate {
    let n = study.variant_count();
    let timed: Vec<u64> = (0..TIMED_VARIANTS.min(n))
        .map(|k| k * (n - 1) / (TIMED_VARIANTS - 1).max(1))
        .collect();
    let started = Instant::now();
    for &i in &timed {
        run_variant(study, i);
    }
    let per_variant_s = started.elapsed().as_secs_f64() / timed.len().max(1) as f64;
    Estimate {
        total_s: per_variant_s * n as f64 / threads.max(1) as f64,
        per_variant_s,
        threads,
        timed,
    }
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} on {} threads ({:.3} s per variant, timed on variants {:?}; approximate: variants differ)",
            duration(self.total_s),
            self.threads,
            self.per_variant_s,
            self.timed
        )
    }
}

/// Seconds as s, min, h, days or years.
pub fn duration(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.1} s"),
        s if s < 7200.0 => format!("{:.1} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s if s < 3.0e7 => format!("{:.1} days", s / 86_400.0),
        s => format!("{:.2e} years", s / 3.156e7),
    }
}

/// One line on an axis's values.
pub(crate) fn domain(domain: &AxisDomain) -> String {
    match domain {
        AxisDomain::Points(p) if p.len() <= 6 => format!("{} values {:?}", p.len(), p),
        AxisDomain::Points(p) => {
            format!("{} values from {:?} to {:?}", p.len(), p[0], p[p.len() - 1])
        }
        AxisDomain::Profiles { profiles, .. } => {
            let names: Vec<String> = profiles.iter().map(|p| p.to_string()).collect();
            format!("{} profiles: {}", profiles.len(), names.join(", "))
        }
        AxisDomain::Models(choices) => {
            let names: Vec<&str> = choices.iter().map(|c| c.value()).collect();
            format!("{} models: {}", choices.len(), names.join(", "))
        }
        AxisDomain::Range {
            from,
            to,
            spacing,
            count,
        } => format!(
            "{from} to {to}, {} spacing{}",
            spacing.name(),
            count.map_or(String::new(), |c| format!(", {c} grid points"))
        ),
    }
}

/// One line on an `[optimize]` section.
pub fn optimize(opt: &OptimizeSpec) -> String {
    let vars: Vec<String> = opt
        .variables
        .iter()
        .map(|v| format!("{} [{}, {}]", v.key, v.min, v.max))
        .chain(opt.discrete.iter().map(|d| {
            let levels: Vec<String> = (0..d.levels.len()).map(|i| d.label(i)).collect();
            format!("{} {{{}}}", d.name, levels.join(", "))
        }))
        .collect();
    let search = match opt.surrogate {
        SurrogateKind::Kriging => format!(
            "Kriging EGO, batches of {}, up to {} evaluations, EI tolerance {:e}",
            opt.kriging.batch, opt.kriging.max_evaluations, opt.kriging.ei_tolerance
        ),
        SurrogateKind::Quadratic => format!(
            "quadratic fit ({} convexity) of the {} metric, up to {} rounds",
            opt.convexity.name(),
            opt.transform.name(),
            opt.max_rounds
        ),
    };
    format!(
        "minimise {} over {}; {search}; {} criterion: margin {} from {} over {}-{} rpm; {} constraint(s)",
        opt.metric.column(),
        vars.join(", "),
        opt.resonance.criterion.name(),
        opt.resonance.margin,
        opt.resonance.orders.describe(),
        opt.resonance.range.min_rpm,
        opt.resonance.range.max_rpm,
        opt.constraints.len(),
    )
}
