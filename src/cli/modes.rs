//! `gearsweep modes`: natural frequencies, the Campbell diagram over a speed range with its
//! crossing speeds, and Floquet stability across the range.

use serde_json::json;

use gearsweep::campbell::{
    campbell, critical_margin, excitations, CampbellDiagram, ResonanceMargin, SpeedRange,
};
use gearsweep::floquet;
use gearsweep::modal::{self, ModalAnalysis};
use gearsweep::model::{GearboxParams, ParamKey, Preset};

use super::charts::{plot_campbell, ModeWeights, StabilityPoint};
use super::{CliError, ModesArgs};
use gearsweep::dataset::{write_with, OutputFolder, OutputKind};

/// Most speeds of a Floquet scan.
const MAX_STABILITY_POINTS: usize = 100_000;

/// Default operating range: the nominal speed +-30 %.
pub(super) const DEFAULT_RANGE: [f64; 2] = [0.7, 1.3];

pub fn run(args: &ModesArgs) -> Result<(), CliError> {
    let (preset, params) = args.model.params()?;
    let gearbox = params.validate().map_err(CliError::input)?;
    let range = speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?;
    let orders = args.orders.orders()?;
    if args.stability_points > MAX_STABILITY_POINTS {
        return Err(CliError::Input(format!(
            "--stability-points must be at most {MAX_STABILITY_POINTS} (each point is a Floquet analysis of a few ms)"
        )));
    }
    gearsweep::campbell::check_critical_energy(args.critical_energy)
        .map_err(|why| CliError::Input(format!("--critical-energy {why}")))?;
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Modes, "--out"))
        .transpose()?;
    let modal = modal::analyse(&gearbox).map_err(|e| CliError::Internal(e.to_string()))?;
    let critical = Critical {
        energy: args.critical_energy,
        margin: critical_margin(
            &modal,
            &excitations(&gearbox, &orders),
            range,
            args.critical_energy,
        ),
    };
    let diagram = campbell(&gearbox, &modal.natural_frequencies_hz(), range, orders);
    let stability = stability_scan(&params, range, args.stability_points)?;
    if gearbox.has_backlash() {
        eprintln!(
            "note: with backlash, the modes, Campbell crossings and Floquet scan are the linear model's (both flanks held in contact); the nonlinear orbits, their stability and the speed response come from `gearsweep response`"
        );
    }

    let body = serde_json::to_string_pretty(&report(&modal, &diagram, &critical, &stability))
        .expect("serialisable");
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        folder.replace_previous()?;
        folder.write("modes.json", body.as_bytes())?;
        let png = folder.path("campbell.png");
        let title = format!(
            "Campbell diagram, preset {preset}: modes against {}",
            orders.describe()
        );
        let low = low_rays(&diagram);
        let foot = format!(
            "gearsweep modes; operating range {:.0}-{:.0} rpm shaded; dots: direct (black) and parametric (purple) crossings; lower panel: Floquet max |mu| (unstable above 1)\nmode line weight: the mode's share of strain energy in the meshes (dashed grey below {:.0} %: not critical, left out of the critical margin){}",
            range.min_rpm,
            range.max_rpm,
            100.0 * args.critical_energy,
            if low.is_empty() { String::new() } else { format!("\nunlabelled near the axis (green: shaft orders, brown: tooth repeat): {low}") }
        );
        let weights = ModeWeights::of(&modal, args.critical_energy);
        write_with(&png, |tmp| {
            plot_campbell(tmp, &diagram, &weights, &stability, &title, &foot)
                .map_err(|e| CliError::Internal(format!("plotting {}: {e}", png.display())))
        })?;
        eprintln!(
            "wrote {} and {}",
            folder.path("modes.json").display(),
            png.display()
        );
    }
    if args.json {
        println!("{body}");
    } else {
        print_summary(&preset, &modal, &diagram, &critical, &stability);
    }
    Ok(())
}

/// The rays too low on the chart to carry a label (shaft orders, tooth repeat), by name.
fn low_rays(d: &CampbellDiagram) -> String {
    let (x_max, f_top) = super::charts::campbell_axes(d);
    d.excitations
        .iter()
        .filter(|e| e.kind != gearsweep::model::FrequencyKind::Sideband)
        .filter(|e| e.hz_per_rpm * x_max < super::charts::LOW_RAY * f_top)
        .map(|e| e.order.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--speed-range MIN:MAX`, or `default` (multiples of the nominal speed) when not given.
pub(super) fn speed_range_arg(
    text: Option<&str>,
    nominal_rpm: f64,
    default: [f64; 2],
) -> Result<SpeedRange, CliError> {
    match text {
        Some(text) => parse_range(text),
        None => SpeedRange::new(default[0] * nominal_rpm, default[1] * nominal_rpm)
            .map_err(CliError::input),
    }
}

fn parse_range(text: &str) -> Result<SpeedRange, CliError> {
    let parts: Vec<&str> = text.split([':', ',']).collect();
    let bad = || {
        CliError::Input(format!(
            "--speed-range '{text}' is not MIN:MAX in rpm (for example 600:1100)"
        ))
    };
    if parts.len() != 2 {
        return Err(bad());
    }
    let lo: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let hi: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    SpeedRange::new(lo, hi).map_err(CliError::input)
}

/// Floquet max |mu| at `points` speeds over the range (none for a non-periodic gearbox).
fn stability_scan(
    params: &GearboxParams,
    range: SpeedRange,
    points: usize,
) -> Result<Vec<StabilityPoint>, CliError> {
    let mut out = Vec::new();
    for k in 0..points {
        let rpm = if points == 1 {
            range.min_rpm
        } else {
            range.min_rpm + (range.max_rpm - range.min_rpm) * k as f64 / (points - 1) as f64
        };
        let mut p = params.clone();
        p.set(ParamKey::SpeedRpm, rpm);
        let g = p.validate().map_err(CliError::input)?;
        if !g.is_periodic() {
            return Ok(Vec::new());
        }
        let f = floquet::analyse(&g)
            .map_err(|e| CliError::Internal(format!("Floquet analysis at {rpm:.1} rpm: {e}")))?;
        out.push(StabilityPoint {
            rpm,
            max_modulus: f.max_modulus,
        });
    }
    Ok(out)
}

/// The critical resonance margin and the mesh strain-energy share it was counted from.
struct Critical {
    energy: f64,
    margin: ResonanceMargin,
}

impl Critical {
    /// 1-based numbers of the modes that count.
    fn modes(&self, modal: &ModalAnalysis) -> Vec<usize> {
        (1..=modal.modes.len())
            .filter(|j| modal.modes[j - 1].strain_energy.mesh_total() >= self.energy)
            .collect()
    }
}

fn report(
    modal: &ModalAnalysis,
    d: &CampbellDiagram,
    c: &Critical,
    s: &[StabilityPoint],
) -> serde_json::Value {
    json!({
        "modes": modal.modes,
        "campbell": d,
        "critical_energy": c.energy,
        "critical_modes": c.modes(modal),
        "critical_margin": c.margin,
        "stability_scan": s.iter().map(|p| json!({"speed_rpm": p.rpm, "floquet_max_modulus": p.max_modulus, "stable": p.max_modulus < 1.0})).collect::<Vec<_>>(),
    })
}

fn print_summary(
    preset: &Preset,
    modal: &ModalAnalysis,
    d: &CampbellDiagram,
    c: &Critical,
    s: &[StabilityPoint],
) {
    println!(
        "gearsweep modes: preset {preset}, speed range {:.1}-{:.1} rpm (nominal {:.1}), excitations: {}",
        d.range.min_rpm,
        d.range.max_rpm,
        d.nominal_rpm,
        d.orders.describe()
    );
    println!(
        "{:>5} {:>12} {:>10} {:>12}   strain energy share: {}",
        "mode",
        "f_n [Hz]",
        "zeta",
        "decay [1/s]",
        gearsweep::modal::ELEMENTS
            .map(|e| format!("{e:>7}"))
            .join(" ")
    );
    for (j, m) in modal.modes.iter().enumerate() {
        let shares = m
            .strain_energy
            .shares()
            .map(|e| format!("{e:>7.3}"))
            .join(" ");
        println!(
            "{:>5} {:>12.3} {:>10.5} {:>12.3}                        {shares}",
            j + 1,
            m.natural_frequency_hz,
            m.damping_ratio,
            m.decay_rate
        );
    }
    println!(
        "mesh frequencies per rpm: f_m1 {:.5} Hz/rpm, f_m2 {:.5} Hz/rpm",
        d.mesh_hz_per_rpm[0], d.mesh_hz_per_rpm[1]
    );
    println!(
        "resonance margin over the range: {:.4} (mode {}, {})",
        d.margin.margin, d.margin.mode, d.margin.order
    );
    let modes: Vec<String> = c.modes(modal).iter().map(usize::to_string).collect();
    if modes.is_empty() {
        println!(
            "critical resonance margin: no mode holds {:.0} % of its strain energy in the meshes",
            100.0 * c.energy
        );
    } else {
        println!(
            "critical resonance margin (modes {} hold at least {:.0} % of their strain energy in the meshes): {:.4} (mode {}, {})",
            modes.join(", "),
            100.0 * c.energy,
            c.margin.margin,
            c.margin.mode,
            c.margin.order
        );
    }
    if d.crossings.is_empty() {
        println!("no crossings in the range");
    } else {
        println!("crossings in the range:");
        println!(
            "{:>12} {:>11}  {:<12} excitation",
            "speed [rpm]", "f [Hz]", "kind"
        );
        for c in &d.crossings {
            let kind = match c.kind {
                gearsweep::campbell::CrossingKind::Direct => "direct",
                gearsweep::campbell::CrossingKind::Parametric => "parametric",
                gearsweep::campbell::CrossingKind::Combination => "combination",
            };
            println!(
                "{:>12.2} {:>11.2}  {:<12} {}",
                c.speed_rpm, c.freq_hz, kind, c.description
            );
        }
    }
    if !s.is_empty() {
        let worst = s
            .iter()
            .max_by(|a, b| a.max_modulus.total_cmp(&b.max_modulus))
            .expect("non-empty");
        let unstable: Vec<&StabilityPoint> = s.iter().filter(|p| p.max_modulus >= 1.0).collect();
        println!(
            "Floquet scan ({} speeds): largest max |mu| {:.4} at {:.1} rpm; {} unstable speed(s){}",
            s.len(),
            worst.max_modulus,
            worst.rpm,
            unstable.len(),
            if unstable.is_empty() {
                String::new()
            } else {
                format!(
                    ", {:.1}-{:.1} rpm",
                    unstable.first().expect("non-empty").rpm,
                    unstable.last().expect("non-empty").rpm
                )
            }
        );
    }
}
