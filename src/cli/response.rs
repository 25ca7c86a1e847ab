//! `gearsweep response`: the speed response of a gearbox (with or without backlash): its
//! periodic orbit continued in speed with stability and bifurcations, and a run-up and a
//! run-down in time with their jumps ([`gearsweep::command::response`]).

use gearsweep::command::response::{response, write, ResponseRequest, DEFAULT_RANGE};
use gearsweep::dataset::{OutputFolder, OutputKind};
use gearsweep::model::Preset;
use gearsweep::nonlinear::SpeedResponse;

use super::modes::speed_range_arg;
use super::{CliError, ResponseArgs};

pub fn run(args: &ResponseArgs) -> Result<(), CliError> {
    let (preset, params) = args.model.params()?;
    let gearbox = params.validate().map_err(CliError::input)?;
    let request = ResponseRequest {
        range: speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?,
        points: args.points,
        sweep_time_s: args.sweep_time,
        max_period: args.max_period,
        search_points: args.search_points,
    };
    request.validate()?;
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Response, "--out"))
        .transpose()?;
    let found = response(&gearbox, &request)?;
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        write(folder, &format!("preset {preset}"), &found)?;
        eprintln!(
            "wrote {} and {}",
            folder.path("response.json").display(),
            folder.path("response.png").display()
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&found).expect("serialisable")
        );
    } else {
        print_summary(&preset, &found);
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
    for b in &r.branches {
        let unstable = b.points.iter().filter(|p| !p.stable).count();
        let from = match b.origin.parent {
            Some(parent) => format!(" of branch {parent}"),
            None => String::new(),
        };
        println!(
            "branch {}: period {} ({}{from} at {:.1} rpm), {} orbits ({} unstable), ended: {}",
            b.id,
            b.period_multiple,
            b.origin.source.name().replace('_', " "),
            b.origin.speed_rpm,
            b.points.len(),
            unstable,
            b.end
        );
        for f in &b.bifurcations {
            println!("  {} at {:.1} rpm", f.kind, f.parameter);
        }
    }
    if !r.search_speeds_rpm.is_empty() {
        let speeds: Vec<String> = r
            .search_speeds_rpm
            .iter()
            .map(|s| format!("{s:.1}"))
            .collect();
        println!("attractor search at {} rpm", speeds.join(", "));
    }
    let peak = match r.branch_at_peak {
        None => "no stable orbit on any branch (the motion there is not periodic)".to_string(),
        Some(id) => format!(
            "largest stable dynamic factor {:.3} at {:.1} rpm on branch {id}",
            r.dynamic_factor_peak, r.speed_at_peak_rpm
        ),
    };
    println!(
        "{peak}; coexistence width {:.1} rpm; the primary branch unstable over {:.1} rpm",
        r.hysteresis_rpm, r.unstable_rpm
    );
    for s in [&r.run_up, &r.run_down].into_iter().flatten() {
        // Fewer than two speed bins (a very short sweep) have no jump to name.
        let jump = if s.jump_rpm.is_finite() {
            format!(
                "largest jump {:+.3} in dynamic factor at {:.1} rpm",
                s.jump_size, s.jump_rpm
            )
        } else {
            "too few speed bins for a jump".to_string()
        };
        println!(
            "run-{} over {} s: {jump}; followed {}{}",
            s.direction,
            s.duration_s,
            followed(s),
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

/// The branches a sweep's bins were on, in order ("branch 0, then 2"; "no branch").
fn followed(s: &gearsweep::nonlinear::SpeedSweep) -> String {
    let mut ids: Vec<usize> = Vec::new();
    for id in s.points.iter().filter_map(|p| p.branch) {
        if ids.last() != Some(&id) {
            ids.push(id);
        }
    }
    if ids.is_empty() {
        return "no branch".to_string();
    }
    let names: Vec<String> = ids.iter().map(|i| format!("branch {i}")).collect();
    names.join(", then ")
}
