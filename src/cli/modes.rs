//! `gearsweep modes`: natural frequencies, the Campbell diagram over a speed range with its
//! crossing speeds, and Floquet stability across the range ([`gearsweep::command::modes`]).

use gearsweep::campbell::SpeedRange;
use gearsweep::command::default_speed_range;
use gearsweep::command::modes::{modes, ModesAnswer, ModesRequest, BACKLASH_NOTE, DEFAULT_RANGE};
use gearsweep::dataset::{OutputFolder, OutputKind};
use gearsweep::model::Preset;

use super::{CliError, ModesArgs};

pub fn run(args: &ModesArgs) -> Result<(), CliError> {
    let (preset, params) = args.model.params()?;
    let request = ModesRequest {
        range: speed_range_arg(args.speed_range.as_deref(), params.speed_rpm, DEFAULT_RANGE)?,
        orders: args.orders.orders()?,
        critical_energy: args.critical_energy,
        stability_points: args.stability_points,
    };
    request.validate()?;
    let out = args
        .out
        .as_deref()
        .map(|d| OutputFolder::claim(d, OutputKind::Modes, "--out"))
        .transpose()?;
    let answer = modes(&params, &request)?;
    if answer.backlash {
        eprintln!("note: {BACKLASH_NOTE}");
    }
    // Files first: a reader that closes stdout early must not lose them.
    if let Some(folder) = &out {
        answer.write(folder, &format!("preset {preset}"))?;
        eprintln!(
            "wrote {} and {}",
            folder.path("modes.json").display(),
            folder.path("campbell.png").display()
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&answer.to_json()).expect("serialisable")
        );
    } else {
        print_summary(&preset, &answer);
    }
    Ok(())
}

/// `--speed-range MIN:MAX`, or `default` (multiples of the nominal speed) when not given.
pub(super) fn speed_range_arg(
    text: Option<&str>,
    nominal_rpm: f64,
    default: [f64; 2],
) -> Result<SpeedRange, CliError> {
    match text {
        Some(text) => parse_range(text),
        None => Ok(default_speed_range(nominal_rpm, default)?),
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

fn print_summary(preset: &Preset, answer: &ModesAnswer) {
    let (modal, d) = (&answer.modal, &answer.diagram);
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
    let modes: Vec<String> = answer
        .critical_modes()
        .iter()
        .map(usize::to_string)
        .collect();
    if modes.is_empty() {
        println!(
            "critical resonance margin: no mode holds {:.0} % of its strain energy in the meshes",
            100.0 * answer.critical_energy
        );
    } else {
        println!(
            "critical resonance margin (modes {} hold at least {:.0} % of their strain energy in the meshes): {:.4} (mode {}, {})",
            modes.join(", "),
            100.0 * answer.critical_energy,
            answer.critical_margin.margin,
            answer.critical_margin.mode,
            answer.critical_margin.order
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
    print_api684(&answer.api684);
    if let Some(w) = answer.stability_summary().filter(|w| w.speeds > 0) {
        println!(
            "Floquet scan ({} speeds): largest max |mu| {:.4} at {:.1} rpm; {} unstable speed(s){}",
            w.speeds,
            w.worst_max_modulus,
            w.worst_rpm,
            w.unstable,
            w.unstable_rpm
                .map_or(String::new(), |[a, b]| format!(", {a:.1}-{b:.1} rpm"))
        );
    }
    if let Some(first) = answer.stability_skipped.first() {
        println!(
            "Floquet scan: {} speed(s) not analysed, the first at {} rpm: {}",
            answer.stability_skipped.len(),
            first.speed_rpm,
            first.why
        );
    }
}

fn print_api684(c: &gearsweep::campbell::api684::TorsionalCheck) {
    println!(
        "API 684 torsional check ({:.0} % separation over {:.0}-{:.0} rpm from {}; modes with at least {:.0} % mesh strain energy count): {}",
        100.0 * c.required_separation,
        c.range.min_rpm,
        c.range.max_rpm,
        c.orders.describe(),
        100.0 * c.critical_energy,
        if c.pass { "PASS" } else { "FAIL" }
    );
    println!(
        "{:>5} {:>10} {:>8} {:>6} {:>8} {:>11}  {:<10} {:<6} forced response at the resonance",
        "mode", "f_n [Hz]", "zeta", "AF", "mesh SE", "separation", "nearest", "verdict"
    );
    for m in &c.modes {
        let verdict = match (m.critical, m.pass) {
            (false, _) => "-",
            (true, true) => "pass",
            (true, false) => "FAIL",
        };
        let forced = match (m.resonance_rpm, m.forced_dynamic_factor) {
            (Some(rpm), Some(df)) => format!("{rpm:.1} rpm: DF {:.3} / {:.3}", df[0], df[1]),
            (Some(rpm), None) => format!("{rpm:.1} rpm (not time-periodic: no forced response)"),
            _ => String::new(),
        };
        println!(
            "{:>5} {:>10.3} {:>8.4} {:>6.1} {:>7.1}% {:>10.1}%  {:<10} {:<6} {forced}",
            m.mode,
            m.natural_frequency_hz,
            m.damping_ratio,
            m.amplification_factor,
            100.0 * m.mesh_energy_share,
            100.0 * m.separation.margin,
            m.separation.order,
            verdict
        );
    }
}
