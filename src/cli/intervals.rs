//! `gearsweep intervals`: the safe intervals of stiffnesses and inertias, one key at a time.

use gearsweep::dataset::{write_with, OutputFolder, OutputKind};
use gearsweep::intervals::{answer, default_range, IntervalAnswer, IntervalSpec, MAX_MAP_POINTS};
use gearsweep::model::ParamKey;

use super::intervals_chart::plot_margin_map;
use super::modes::{speed_range_arg, DEFAULT_RANGE};
use super::{CliError, IntervalsArgs};

pub fn run(args: &IntervalsArgs) -> Result<(), CliError> {
    let (preset, params) = args.model.params()?;
    params.validate().map_err(CliError::input)?;
    let speed_range =
        speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?;
    check_settings(args)?;
    let keys = parse_keys(&args.vary)?;
    let ranges = parse_ranges(&args.range, &keys)?;
    if let Some((i, _)) = ranges
        .iter()
        .enumerate()
        .find(|(i, (k, _))| ranges[..*i].iter().any(|(o, _)| o == k))
    {
        return Err(CliError::Input(format!(
            "--range {} is given twice; give each key one range",
            ranges[i].0.name()
        )));
    }
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Intervals, "--out"))
        .transpose()?;
    let spec = IntervalSpec {
        keys: keys
            .iter()
            .map(|&key| {
                let given = ranges.iter().find(|(k, _)| *k == key).map(|(_, r)| *r);
                (key, given.unwrap_or_else(|| default_range(&params, key)))
            })
            .collect(),
        speed_range,
        margin: args.margin,
        orders: args.orders.orders()?,
        critical_energy: args.critical_energy,
        tolerance: args.tolerance,
        map_points: args.map_points,
    };
    let found = answer(&params, &spec).map_err(CliError::input)?;
    let label = format!("preset {preset}");
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        write_answer(folder, &label, &found)?;
    }
    if args.json {
        println!("{}", answer_json(&label, &found));
    } else {
        print_summary(&label, &found);
    }
    Ok(())
}

/// The answer as JSON text.
fn answer_json(label: &str, found: &IntervalAnswer) -> String {
    serde_json::to_string_pretty(&serde_json::json!({
        "design": label,
        "intervals": found.intervals,
        "map": found.map,
    }))
    .expect("serialisable")
}

/// Writes intervals.json (and margin_map.png for a map) into `folder`, each atomically, in
/// place of its earlier answer.
pub fn write_answer(
    folder: &OutputFolder,
    label: &str,
    found: &IntervalAnswer,
) -> Result<(), CliError> {
    folder.replace_previous()?;
    folder.write("intervals.json", answer_json(label, found).as_bytes())?;
    eprintln!("wrote {}", folder.path("intervals.json").display());
    if let Some(map) = &found.map {
        let png = folder.path("margin_map.png");
        let r = &map.request;
        let title = format!(
            "Critical resonance margin over {} and {}, {label}",
            r.keys[0].name(),
            r.keys[1].name()
        );
        let foot = format!(
            "gearsweep intervals; white: margin at least {:.1} % over {:.0}-{:.0} rpm from {}; shaded: forbidden, by the mode ~ order that forbids it\nmodes with at least {:.0} % of their strain energy in the meshes; {} x {} log grid; black: the boundary, each point bisected to {:.0e} on its grid line; {} modal analyses",
            100.0 * r.margin,
            r.speed_range.min_rpm,
            r.speed_range.max_rpm,
            r.orders.describe(),
            100.0 * r.critical_energy,
            map.x.len(),
            map.y.len(),
            r.tolerance,
            map.evaluations
        );
        write_with(&png, |tmp| {
            plot_margin_map(tmp, map, &title, &foot)
                .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
        })?;
        eprintln!("wrote {}", png.display());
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
    gearsweep::campbell::check_critical_energy(args.critical_energy)
        .map_err(|why| CliError::Input(format!("--critical-energy {why}")))?;
    if !(3..=MAX_MAP_POINTS).contains(&args.map_points) {
        return Err(CliError::Input(format!(
            "--map-points {} must be 3 to {MAX_MAP_POINTS}",
            args.map_points
        )));
    }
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
