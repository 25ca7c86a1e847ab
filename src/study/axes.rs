//! Validation of the `[[axis]]` tables: key axes (values, ranges, whole-number ranges,
//! coupled keys), torque-profile axes and model axes.

use toml::Spanned;

use super::error::StudyError;
use super::raw::{RawAxis, RawProfile};
use super::source::{FileReader, Source};
use super::{Axis, AxisDomain, Spacing, TorqueSide};
use crate::model::{ModelChoice, ParamKey, Policy, Requirement, TorqueProfile};
use crate::util::named::Named;

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        _ => None,
    }
}

pub(super) fn validate_profile_axis(
    src: &Source,
    i: usize,
    a: &Spanned<RawAxis>,
    read: FileReader,
) -> Result<Axis, StudyError> {
    let at = format!("axis[{i}]");
    let r = a.get_ref();
    let torque = r.torque.as_ref().expect("a torque axis");
    let side = TorqueSide::parse_name(torque.get_ref())
        .map_err(|e| src.err(Some(torque.span()), format!("{at}.torque"), e.to_string()))?;
    if r.key.is_some()
        || r.keys.is_some()
        || r.values.is_some()
        || r.from.is_some()
        || r.range.is_some()
    {
        return Err(src.err(
            Some(a.span()),
            at,
            "a torque axis takes `torque` and `profiles` only",
        ));
    }
    let raw_profiles = r
        .profiles
        .as_ref()
        .filter(|p| !p.is_empty())
        .ok_or_else(|| {
            src.err(
                Some(a.span()),
                format!("{at}.profiles"),
                "a torque axis needs at least one profile",
            )
        })?;
    let profiles = raw_profiles
        .iter()
        .enumerate()
        .map(|(j, p)| profile(src, &format!("{at}.profiles[{j}]"), p, read))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Axis {
        keys: Vec::new(),
        domain: AxisDomain::Profiles { side, profiles },
    })
}

pub(super) fn validate_model_axis(
    src: &Source,
    i: usize,
    a: &Spanned<RawAxis>,
) -> Result<Axis, StudyError> {
    let at = format!("axis[{i}]");
    let r = a.get_ref();
    let model = r.model.as_ref().expect("a model axis");
    let policy = Policy::parse_name(model.get_ref())
        .map_err(|e| src.err(Some(model.span()), format!("{at}.model"), e.to_string()))?;
    if r.key.is_some()
        || r.keys.is_some()
        || r.from.is_some()
        || r.range.is_some()
        || r.torque.is_some()
        || r.profiles.is_some()
    {
        return Err(src.err(
            Some(a.span()),
            at,
            "a model axis takes `model` and `values` (names) only",
        ));
    }
    let values = r
        .values
        .as_ref()
        .filter(|v| !v.get_ref().is_empty())
        .ok_or_else(|| {
            src.err(
                Some(a.span()),
                format!("{at}.values"),
                format!("a model axis needs `values`, a list of {policy} names"),
            )
        })?;
    let mut choices: Vec<ModelChoice> = Vec::new();
    for v in values.get_ref() {
        let name = v.as_str().ok_or_else(|| {
            src.err(
                Some(values.span()),
                format!("{at}.values"),
                format!("{policy} values are names in quotes, not {v}"),
            )
        })?;
        let choice = policy
            .parse_value(name)
            .map_err(|e| src.err(Some(values.span()), format!("{at}.values"), e.to_string()))?;
        if choices.contains(&choice) {
            return Err(src.err(
                Some(values.span()),
                format!("{at}.values"),
                format!("'{name}' is listed twice"),
            ));
        }
        choices.push(choice);
    }
    Ok(Axis {
        keys: Vec::new(),
        domain: AxisDomain::Models(choices),
    })
}

fn profile(
    src: &Source,
    at: &str,
    p: &Spanned<RawProfile>,
    read: FileReader,
) -> Result<TorqueProfile, StudyError> {
    let span = Some(p.span());
    let r = p.get_ref();
    let need = |v: Option<f64>, name: &str| {
        v.filter(|x| x.is_finite()).ok_or_else(|| {
            src.err(
                span.clone(),
                format!("{at}.{name}"),
                format!("a {} profile needs a finite `{name}`", r.kind.get_ref()),
            )
        })
    };
    let positive = |v: f64, name: &str| {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(src.err(
                span.clone(),
                format!("{at}.{name}"),
                "must be greater than zero",
            ))
        }
    };
    let profile = match r.kind.get_ref().as_str() {
        "constant" => TorqueProfile::Constant,
        "step" => TorqueProfile::Step {
            at_s: need(r.at_s, "at_s")?,
            factor: need(r.factor, "factor")?,
        },
        "ramp" => {
            let (start_s, end_s) = (need(r.start_s, "start_s")?, need(r.end_s, "end_s")?);
            if end_s <= start_s {
                return Err(src.err(span, format!("{at}.end_s"), "must be later than start_s"));
            }
            TorqueProfile::Ramp {
                start_s,
                end_s,
                factor: need(r.factor, "factor")?,
            }
        }
        "sinusoid" => TorqueProfile::Sinusoid {
            amplitude: need(r.amplitude, "amplitude")?,
            frequency_hz: positive(need(r.frequency_hz, "frequency_hz")?, "frequency_hz")?,
            phase_rad: r.phase_rad.unwrap_or(0.0),
        },
        "gusts" => TorqueProfile::gusts(
            positive(need(r.intensity, "intensity")?, "intensity")?,
            positive(need(r.cutoff_hz, "cutoff_hz")?, "cutoff_hz")?,
            r.seed.unwrap_or(0),
        ),
        "csv" => {
            let path = r.path.as_ref().ok_or_else(|| {
                src.err(
                    span.clone(),
                    format!("{at}.path"),
                    "a csv profile needs `path`",
                )
            })?;
            let text = read(path).map_err(|e| src.err(span.clone(), format!("{at}.path"), e))?;
            let (times, factors) = parse_table(&text)
                .map_err(|e| src.err(span.clone(), format!("{at}.path"), format!("{path}: {e}")))?;
            TorqueProfile::table(path.clone(), times, factors)
        }
        other => {
            return Err(src.err(
                Some(r.kind.span()),
                format!("{at}.kind"),
                format!(
                    "unknown profile '{other}'; valid: constant, step, ramp, sinusoid, gusts, csv"
                ),
            ))
        }
    };
    Ok(profile)
}

/// `time_s,factor` rows (a header line and blank lines are skipped).
fn parse_table(text: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (mut times, mut factors) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut cells = line.split(',').map(str::trim);
        let (Some(a), Some(b)) = (cells.next(), cells.next()) else {
            return Err(format!("line {}: expected time_s,factor", n + 1));
        };
        match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(t), Ok(f)) if t.is_finite() && f.is_finite() => {
                if times.last().is_some_and(|last| t <= *last) {
                    return Err(format!("line {}: times must increase", n + 1));
                }
                times.push(t);
                factors.push(f);
            }
            _ if times.is_empty() && n == 0 => continue, // header
            _ => {
                return Err(format!(
                    "line {}: '{line}' is not two finite numbers",
                    n + 1
                ))
            }
        }
    }
    if times.len() < 2 {
        return Err("needs at least two rows".into());
    }
    Ok((times, factors))
}

/// One key axis: `key` or `keys`, and exactly one of `values`, `range` or `from`/`to`.
pub(super) fn validate_axis(
    src: &Source,
    i: usize,
    a: &Spanned<RawAxis>,
) -> Result<Axis, StudyError> {
    let at = AxisAt {
        src,
        name: format!("axis[{i}]"),
        span: a.span(),
    };
    let r = a.get_ref();
    let keys = axis_keys(&at, r)?;
    let forms = [
        r.values.is_some(),
        r.from.is_some() || r.to.is_some(),
        r.range.is_some(),
    ];
    if forms.iter().filter(|f| **f).count() != 1 {
        return Err(at.err("", "give exactly one of `values = [...]`, `from`/`to` (with `count` on a grid) or `range = [first, last]`"));
    }
    let domain = match (&r.values, &r.range) {
        (Some(values), _) => value_points(&at, values, keys.len())?,
        (None, Some(range)) => whole_range(&at, range, r.step, keys.len())?,
        (None, None) => continuous_range(&at, r, &keys)?,
    };
    check_physical(&at, &keys, &domain)?;
    Ok(Axis { keys, domain })
}

/// An axis's name and table, for its errors.
struct AxisAt<'a> {
    src: &'a Source<'a>,
    name: String,
    span: std::ops::Range<usize>,
}

impl AxisAt<'_> {
    /// An error at the axis's table; `field` (with its dot) names what in it.
    fn err(&self, field: &str, message: impl Into<String>) -> StudyError {
        self.at(Some(self.span.clone()), field, message)
    }

    fn at(
        &self,
        span: Option<std::ops::Range<usize>>,
        field: &str,
        message: impl Into<String>,
    ) -> StudyError {
        self.src.err(span, format!("{}{field}", self.name), message)
    }
}

/// `key` (one parameter) or `keys` (parameters varied together).
fn axis_keys(at: &AxisAt, r: &RawAxis) -> Result<Vec<ParamKey>, StudyError> {
    let parse_key = |k: &Spanned<String>| {
        ParamKey::parse(k.get_ref()).map_err(|e| at.at(Some(k.span()), ".key", e.to_string()))
    };
    match (&r.key, &r.keys) {
        (Some(k), None) => Ok(vec![parse_key(k)?]),
        (None, Some(ks)) if !ks.is_empty() => ks.iter().map(parse_key).collect(),
        _ => Err(at.err(
            "",
            "give exactly one of `key` (one parameter) or `keys` (parameters varied together)",
        )),
    }
}

/// `values = [...]`: numbers, or lists of one number per key of a coupled axis.
fn value_points(
    at: &AxisAt,
    values: &Spanned<Vec<toml::Value>>,
    n_keys: usize,
) -> Result<AxisDomain, StudyError> {
    let vspan = Some(values.span());
    let list = values.get_ref();
    if list.is_empty() {
        return Err(at.at(vspan, ".values", "needs at least one value"));
    }
    let point = |v: &toml::Value| -> Option<Vec<f64>> {
        if n_keys == 1 {
            number(v).map(|x| vec![x])
        } else {
            v.as_array()
                .filter(|p| p.len() == n_keys)
                .and_then(|p| p.iter().map(number).collect())
        }
    };
    let points: Option<Vec<Vec<f64>>> = list.iter().map(point).collect();
    let points = points.ok_or_else(|| {
        let what = if n_keys == 1 {
            "finite numbers".to_string()
        } else {
            format!("lists of {n_keys} finite numbers, one per key")
        };
        at.at(vspan.clone(), ".values", format!("must be {what}"))
    })?;
    // Equal values make identical variants with one id.
    if let Some(j) = (1..points.len()).find(|j| points[..*j].contains(&points[*j])) {
        return Err(at.at(
            vspan,
            ".values",
            format!("{:?} is listed twice; give each value once", points[j]),
        ));
    }
    Ok(AxisDomain::Points(points))
}

/// `range = [first, last]` with `step`: whole numbers (tooth counts).
fn whole_range(
    at: &AxisAt,
    range: &Spanned<[i64; 2]>,
    step: Option<i64>,
    n_keys: usize,
) -> Result<AxisDomain, StudyError> {
    let [first, last] = *range.get_ref();
    let step = step.unwrap_or(1);
    if step < 1 || last < first {
        return Err(at.at(
            Some(range.span()),
            ".range",
            "needs first <= last and a step of at least 1",
        ));
    }
    Ok(AxisDomain::Points(
        (first..=last)
            .step_by(step as usize)
            .map(|v| vec![v as f64; n_keys])
            .collect(),
    ))
}

/// `from`/`to` with `spacing` and, on a grid, `count`.
fn continuous_range(at: &AxisAt, r: &RawAxis, keys: &[ParamKey]) -> Result<AxisDomain, StudyError> {
    let (Some(from), Some(to)) = (r.from, r.to) else {
        return Err(at.err("", "a range needs both `from` and `to`"));
    };
    let spacing = match &r.spacing {
        None => Spacing::Linear,
        Some(s) => Spacing::parse_name(s.get_ref())
            .map_err(|e| at.at(Some(s.span()), ".spacing", e.to_string()))?,
    };
    if !(from.is_finite() && to.is_finite()) || from >= to {
        return Err(at.err("", "needs finite from < to"));
    }
    if spacing == Spacing::Log && from <= 0.0 {
        return Err(at.err("", "log spacing needs from > 0"));
    }
    if keys
        .iter()
        .any(|k| k.requirement() == Requirement::TeethCount)
    {
        return Err(at.err(
            "",
            "tooth counts are whole numbers: use `range = [first, last]` or `values`",
        ));
    }
    if r.count == Some(0) {
        return Err(at.err(".count", "must be at least 1"));
    }
    Ok(AxisDomain::Range {
        from,
        to,
        spacing,
        count: r.count,
    })
}

/// Every value the axis can take must be physical for every key (a range's ends suffice:
/// every requirement is an interval).
fn check_physical(at: &AxisAt, keys: &[ParamKey], domain: &AxisDomain) -> Result<(), StudyError> {
    for (j, key) in keys.iter().enumerate() {
        let req = key.requirement();
        let bad = match domain {
            AxisDomain::Points(p) => p.iter().map(|pt| pt[j]).find(|v| !req.holds(*v)),
            AxisDomain::Range { from, to, .. } => [*from, *to].into_iter().find(|v| !req.holds(*v)),
            AxisDomain::Profiles { .. } | AxisDomain::Models(_) => None,
        };
        if let Some(v) = bad {
            return Err(at.err(
                &format!(".{key}"),
                format!("value {v} is not physical: it {req}"),
            ));
        }
        let values: Vec<f64> = match domain {
            AxisDomain::Points(p) => p.iter().map(|pt| pt[j]).collect(),
            AxisDomain::Range { from, to, .. } => vec![*from, *to],
            AxisDomain::Profiles { .. } | AxisDomain::Models(_) => Vec::new(),
        };
        if let Some(e) = values.into_iter().find_map(|v| key.check(v).err()) {
            return Err(at.err(&format!(".{key}"), e.to_string()));
        }
    }
    Ok(())
}

/// The choices of every model axis.
pub(super) fn model_axes(axes: &[Axis]) -> Vec<&[ModelChoice]> {
    axes.iter()
        .filter_map(|a| match &a.domain {
            AxisDomain::Models(c) => Some(c.as_slice()),
            _ => None,
        })
        .collect()
}
