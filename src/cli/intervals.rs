//! `gearsweep intervals`: the safe intervals of stiffnesses and inertias, one key at a time.

use gearsweep::intervals::{intervals, IntervalRequest, KeyIntervals};
use gearsweep::model::{ParamKey, Preset};

use super::atomic::write_atomic;
use super::modes::{speed_range_arg, DEFAULT_RANGE};
use super::{CliError, IntervalsArgs};

/// The default search range: this factor below and above the base value.
const DEFAULT_SPAN: f64 = 4.0;

pub fn run(args: &IntervalsArgs) -> Result<(), CliError> {
    super::dataset_dir::out_folder(args.out.as_deref())?;
    let (preset, params) = args.model.params()?;
    params.validate().map_err(CliError::input)?;
    let speed_range =
        speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?;
    check_settings(args)?;
    let keys = parse_keys(&args.vary)?;
    let ranges = parse_ranges(&args.range, &keys)?;
    let mut answers = Vec::with_capacity(keys.len());
    for key in keys {
        let base = key
            .targets()
            .first()
            .copied()
            .unwrap_or(key)
            .get(&params)
            .unwrap_or(f64::NAN);
        let range = ranges
            .iter()
            .find(|(k, _)| *k == key)
            .map_or([base / DEFAULT_SPAN, base * DEFAULT_SPAN], |(_, r)| *r);
        let request = IntervalRequest {
            key,
            range,
            speed_range,
            margin: args.margin,
            harmonics: args.harmonics,
            critical_energy: args.critical_energy,
            tolerance: args.tolerance,
        };
        answers.push(intervals(&params, &request).map_err(CliError::input)?);
    }
    let body = serde_json::to_string_pretty(&serde_json::json!({
        "preset": preset.to_string(),
        "intervals": answers,
    }))
    .expect("serialisable");
    if args.json {
        println!("{body}");
    } else {
        print_summary(&preset, &answers);
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|source| CliError::Io {
            context: format!("cannot create {}", dir.display()),
            source,
        })?;
        let path = dir.join("intervals.json");
        write_atomic(&path, body.as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn check_settings(args: &IntervalsArgs) -> Result<(), CliError> {
    if !(args.margin >= 0.0 && args.margin < 1.0) {
        return Err(CliError::Input(format!(
            "--margin {} must be in [0, 1)",
            args.margin
        )));
    }
    if !(1..=100).contains(&args.harmonics) {
        return Err(CliError::Input("--harmonics must be 1 to 100".into()));
    }
    gearsweep::campbell::check_critical_energy(args.critical_energy)
        .map_err(|why| CliError::Input(format!("--critical-energy {why}")))?;
    if !(args.tolerance > 0.0 && args.tolerance < 0.1) {
        return Err(CliError::Input(format!(
            "--tolerance {} must be in (0, 0.1)",
            args.tolerance
        )));
    }
    Ok(())
}

fn parse_keys(text: &str) -> Result<Vec<ParamKey>, CliError> {
    text.split(',')
        .map(|k| ParamKey::parse(k.trim()).map_err(|e| CliError::Input(format!("--vary: {e}"))))
        .collect()
}

/// `--range KEY=MIN:MAX`, each for one of the varied keys.
fn parse_ranges(
    texts: &[String],
    keys: &[ParamKey],
) -> Result<Vec<(ParamKey, [f64; 2])>, CliError> {
    texts
        .iter()
        .map(|text| {
            let bad = || {
                CliError::Input(format!(
                    "--range '{text}' is not KEY=MIN:MAX (for example shaft1.stiffness=2000:30000)"
                ))
            };
            let (key, span) = text.split_once('=').ok_or_else(bad)?;
            let key = ParamKey::parse(key.trim())
                .map_err(|e| CliError::Input(format!("--range: {e}")))?;
            if !keys.contains(&key) {
                return Err(CliError::Input(format!(
                    "--range {}: the key is not among --vary",
                    key.name()
                )));
            }
            let (lo, hi) = span.split_once(':').ok_or_else(bad)?;
            let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
            let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
            Ok((key, [lo, hi]))
        })
        .collect()
}

fn print_summary(preset: &Preset, answers: &[KeyIntervals]) {
    let Some(first) = answers.first() else { return };
    let r = &first.request;
    println!(
        "gearsweep intervals: preset {preset}, speed range {:.1}-{:.1} rpm, margin {:.1} %, mesh harmonics 1-{}, modes with at least {:.0} % of their strain energy in the meshes; interval ends to {:.0e} relative",
        r.speed_range.min_rpm,
        r.speed_range.max_rpm,
        100.0 * r.margin,
        r.harmonics,
        100.0 * r.critical_energy,
        r.tolerance
    );
    for a in answers {
        let key = a.request.key;
        println!(
            "{} [{}]: searched {} to {}, base {} (critical margin {:.4}, mode {}, {})",
            key.name(),
            key.unit(),
            fmt(a.request.range[0]),
            fmt(a.request.range[1]),
            fmt(a.base_value),
            a.base_margin.margin,
            a.base_margin.mode,
            a.base_margin.harmonic
        );
        if a.safe.is_empty() {
            println!("  no safe value in the range");
        }
        for [lo, hi] in &a.safe {
            let here = if (*lo..=*hi).contains(&a.base_value) {
                "   <- base"
            } else {
                ""
            };
            println!("  safe       {:>12} - {:<12}{here}", fmt(*lo), fmt(*hi));
        }
        for f in &a.forbidden {
            println!(
                "  forbidden  {:>12} - {:<12} mode {} by {}",
                fmt(f.from),
                fmt(f.to),
                f.mode,
                f.order
            );
        }
    }
}

/// Six significant digits, trailing zeros dropped (2.05e3, 1.376714e7).
fn fmt(v: f64) -> String {
    let text = format!("{v:.5e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        None => text,
    }
}
