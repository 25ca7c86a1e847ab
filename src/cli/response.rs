//! `gearsweep response`: the speed response of a gearbox (with or without backlash): its
//! periodic orbit continued in speed with stability and bifurcations, and a run-up and a
//! run-down in time with their jumps.

use gearsweep::model::Preset;
use gearsweep::nonlinear::{speed_response, ResponseError, ResponseOptions, SpeedResponse};
use gearsweep::orbit::ShootingOptions;

use super::modes::speed_range_arg;
use super::response_chart::plot_response;
use super::{CliError, ResponseArgs};
use gearsweep::dataset::{write_with, OutputFolder, OutputKind};

/// Default range: the nominal speed -30 % to +25 % (the seed is parametrically unstable
/// above about 1040 rpm, where mesh 1 meets twice mode 1).
const DEFAULT_RANGE: [f64; 2] = [0.7, 1.25];
/// Bounds of `--points` (each point is a few shooting solves).
const POINTS: [usize; 2] = [4, 2000];
/// Longest `--sweep-time`, s (a sweep costs about 1/30 of its duration here).
const MAX_SWEEP_TIME: f64 = 3600.0;
/// Samples per period of each orbit's metrics.
const SAMPLES_PER_PERIOD: usize = 256;

pub fn run(args: &ResponseArgs) -> Result<(), CliError> {
    let (preset, params) = args.model.params()?;
    let gearbox = params.validate().map_err(CliError::input)?;
    let range = speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?;
    if !(POINTS[0]..=POINTS[1]).contains(&args.points) {
        return Err(CliError::Input(format!(
            "--points {} is outside [{}, {}]",
            args.points, POINTS[0], POINTS[1]
        )));
    }
    if !(0.0..=MAX_SWEEP_TIME).contains(&args.sweep_time) {
        return Err(CliError::Input(format!(
            "--sweep-time {} s is outside [0, {MAX_SWEEP_TIME}] (0: no run-up and run-down)",
            args.sweep_time
        )));
    }
    if range.max_rpm <= range.min_rpm {
        return Err(CliError::Input(
            "--speed-range needs MIN < MAX for a response".into(),
        ));
    }
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Response, "--out"))
        .transpose()?;
    let opts = ResponseOptions {
        range,
        points: args.points,
        sweep_time_s: args.sweep_time,
        samples_per_period: SAMPLES_PER_PERIOD,
        harmonics: 2,
        shooting: ShootingOptions::default(),
    };
    let response = speed_response(&gearbox, &opts).map_err(|e| match e {
        ResponseError::Invalid { .. } | ResponseError::NotPeriodic(_) => {
            CliError::Input(e.to_string())
        }
        // The computation ran and found nothing: the run's own failure, exit 3.
        ResponseError::NoStartOrbit { .. } => CliError::NoAnswer(e.to_string()),
        other => CliError::Internal(other.to_string()),
    })?;
    let body = serde_json::to_string_pretty(&response).expect("serialisable");
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        folder.replace_previous()?;
        folder.write("response.json", body.as_bytes())?;
        let png = folder.path("response.png");
        let b = response.backlash_m;
        let title = format!(
            "Speed response, preset {preset}, backlash {:.0} / {:.0} um, torque held at its operating value",
            b[0] * 1e6,
            b[1] * 1e6
        );
        let foot = "gearsweep response; blue: continued orbit (solid stable, dashed unstable); dots: folds (purple), period doublings and tori (black); red/green: run-up/run-down; grey: Campbell crossings";
        write_with(&png, |tmp| {
            plot_response(tmp, &response, &title, foot)
                .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
        })?;
        eprintln!(
            "wrote {} and {}",
            folder.path("response.json").display(),
            png.display()
        );
    }
    if args.json {
        println!("{body}");
    } else {
        print_summary(&preset, &response);
    }
    Ok(())
}

fn print_summary(preset: &Preset, r: &SpeedResponse) {
    println!(
        "gearsweep response: preset {preset}, {:.1}-{:.1} rpm, backlash {:.1} / {:.1} um",
        r.range.min_rpm,
        r.range.max_rpm,
        r.backlash_m[0] * 1e6,
        r.backlash_m[1] * 1e6
    );
    let unstable = r.branch.iter().filter(|p| !p.stable).count();
    println!(
        "continuation: {} orbits ({} unstable), ended: {}",
        r.branch.len(),
        unstable,
        r.branch_end
    );
    for b in &r.bifurcations {
        println!("  {} at {:.1} rpm", b.kind, b.parameter);
    }
    println!(
        "largest stable dynamic factor {:.3} at {:.1} rpm; coexistence width {:.1} rpm; unstable over {:.1} rpm of the branch",
        r.dynamic_factor_peak, r.speed_at_peak_rpm, r.hysteresis_rpm, r.unstable_rpm
    );
    for s in [&r.run_up, &r.run_down].into_iter().flatten() {
        println!(
            "run-{} over {} s: largest jump {:+.3} in dynamic factor at {:.1} rpm{}",
            s.direction,
            s.duration_s,
            s.jump_size,
            s.jump_rpm,
            if s.termination.is_empty() {
                String::new()
            } else {
                format!(" (stopped: {})", s.termination)
            }
        );
    }
    if let Some(h) = r.sweep_hysteresis_rpm {
        println!("run-up and run-down jumps {h:.1} rpm apart");
    }
}
