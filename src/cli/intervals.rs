//! `gearsweep intervals`: the safe intervals of stiffnesses and inertias, one key at a time.

use gearsweep::command::intervals::{check, to_json, varied_keys, write};
use gearsweep::command::modes::DEFAULT_RANGE;
use gearsweep::dataset::{OutputFolder, OutputKind};
use gearsweep::intervals::{answer, IntervalAnswer, IntervalSpec};
use gearsweep::model::ParamKey;

use super::modes::speed_range_arg;
use super::{CliError, IntervalsArgs};

pub fn run(args: &IntervalsArgs) -> Result<(), CliError> {
    let (preset, params) = args.model.params()?;
    params.validate().map_err(CliError::input)?;
    let speed_range =
        speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?;
    let keys = parse_keys(&args.vary)?;
    let ranges = parse_ranges(&args.range)?;
    let spec = IntervalSpec {
        keys: varied_keys(&params, &keys, &ranges)?,
        speed_range,
        margin: args.margin,
        orders: args.orders.orders()?,
        critical_energy: args.critical_energy,
        tolerance: args.tolerance,
        map_points: args.map_points,
    };
    check(&spec)?;
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Intervals, "--out"))
        .transpose()?;
    let found = answer(&params, &spec).map_err(CliError::input)?;
    let label = format!("preset {preset}");
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        write(folder, &label, &found)?;
        for name in ["intervals.json", "margin_map.png"]
            .iter()
            .filter(|n| folder.has(n))
        {
            eprintln!("wrote {}", folder.path(name).display());
        }
    }
    if args.json {
        let json = to_json(&label, &found);
        println!(
            "{}",
            serde_json::to_string_pretty(&json).expect("serialisable")
        );
    } else {
        print_summary(&label, &found);
    }
    Ok(())
}

fn parse_keys(text: &str) -> Result<Vec<ParamKey>, CliError> {
    text.split(',')
        .map(|k| ParamKey::parse(k.trim()).map_err(|e| CliError::Input(format!("--vary: {e}"))))
        .collect()
}

/// `--range KEY=MIN:MAX` (each for one of the varied keys: [`varied_keys`] checks).
fn parse_ranges(texts: &[String]) -> Result<Vec<(ParamKey, [f64; 2])>, CliError> {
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
            let (lo, hi) = span.split_once(':').ok_or_else(bad)?;
            let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
            let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
            Ok((key, [lo, hi]))
        })
        .collect()
}

fn print_summary(label: &str, found: &IntervalAnswer) {
    let answers = &found.intervals;
    let Some(first) = answers.first() else { return };
    let r = &first.request;
    println!(
        "gearsweep intervals: {label}, speed range {:.1}-{:.1} rpm, margin {:.1} %, excitations: {}; modes with at least {:.0} % of their strain energy in the meshes; interval ends to {:.0e} relative",
        r.speed_range.min_rpm,
        r.speed_range.max_rpm,
        100.0 * r.margin,
        r.orders.describe(),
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
            a.base_margin.order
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
