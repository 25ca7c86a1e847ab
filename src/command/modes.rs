//! Modes of one gearbox: natural frequencies with their strain-energy shares, the Campbell
//! diagram over a speed range with its crossings, the critical resonance margin and a
//! Floquet stability scan; modes.json and campbell.png.

use serde::Serialize;
use serde_json::{json, Value};

use crate::campbell::api684::{self, TorsionalCheck};
use crate::campbell::{
    campbell, critical_margin, excitations, CampbellDiagram, ExcitationOrders, ResonanceMargin,
    SpeedRange,
};
use crate::chart::campbell::{campbell_axes, plot_campbell, ModeWeights, StabilityPoint, LOW_RAY};
use crate::chart::save;
use crate::dataset::{OutputFolder, Staging};
use crate::floquet;
use crate::modal::{self, ModalAnalysis};
use crate::model::{Dof, FrequencyKind, GearboxParams, ParamKey};
use crate::simulation::Signal;

use super::{check_share, CommandError};

/// Most speeds of a Floquet scan (each is a Floquet analysis of a few ms).
pub const MAX_STABILITY_POINTS: usize = 100_000;
/// Default speeds of the Floquet stability scan.
pub const DEFAULT_STABILITY_POINTS: usize = 121;
/// Default operating range: the nominal speed -30 % to +30 %.
pub const DEFAULT_RANGE: [f64; 2] = [0.7, 1.3];

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesRequest {
    /// Driver speed range, rpm (default [`DEFAULT_RANGE`] of the nominal speed).
    pub range: SpeedRange,
    /// The excitations of the Campbell diagram and the margins.
    pub orders: ExcitationOrders,
    /// Share of a mode's strain energy in the meshes (0-1) from which it counts for the
    /// critical margin (default [`crate::study::DEFAULT_CRITICAL_ENERGY`]).
    pub critical_energy: f64,
    /// Speeds of the Floquet stability scan (0: none; default 121).
    pub stability_points: usize,
}

/// The answer.
#[derive(Debug, Clone)]
pub struct ModesAnswer {
    pub modal: ModalAnalysis,
    pub diagram: CampbellDiagram,
    pub critical_energy: f64,
    pub critical_margin: ResonanceMargin,
    /// Floquet max |mu| across the range (empty for a gearbox that is not time-periodic).
    pub stability: Vec<StabilityPoint>,
    /// Scan speeds whose Floquet analysis could not be made, and why (a speed so low that
    /// one period outlasts the integration's step budget): left out of the scan, said so.
    pub stability_skipped: Vec<SkippedSpeed>,
    /// Whether the gearbox has backlash (the modes are then the linear model's).
    pub backlash: bool,
    /// API 684's torsional separation rule, with the forced response of each failing
    /// critical mode at its resonance speed.
    pub api684: TorsionalCheck,
}

/// A scan speed whose Floquet analysis could not be made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedSpeed {
    /// Driver speed, rpm.
    pub speed_rpm: f64,
    /// Why, in words.
    pub why: String,
}

/// Said beside the answer of a gearbox with backlash.
pub const BACKLASH_NOTE: &str = "with backlash, the modes, Campbell crossings and Floquet scan are the linear model's (both flanks held in contact); the nonlinear orbits, their stability and the speed response come from `gearsweep response`";

impl ModesRequest {
    /// Refuses a request outside its bounds, naming the option, before anything is computed.
    pub fn validate(&self) -> Result<(), CommandError> {
        let req = self;
        if req.stability_points > MAX_STABILITY_POINTS {
            return Err(CommandError::option(
                "stability_points",
                format!("must be at most {MAX_STABILITY_POINTS} (each point is a Floquet analysis of a few ms)"),
            ));
        }
        check_share("critical_energy", req.critical_energy)?;
        Ok(())
    }
}

/// Computes the answer for `params`.
pub fn modes(params: &GearboxParams, req: &ModesRequest) -> Result<ModesAnswer, CommandError> {
    req.validate()?;
    let gearbox = params.validate()?;
    let modal = modal::analyse(&gearbox)?;
    let critical_margin = critical_margin(
        &modal,
        &excitations(&gearbox, &req.orders),
        req.range,
        req.critical_energy,
    );
    let diagram = campbell(
        &gearbox,
        &modal.natural_frequencies_hz(),
        req.range,
        req.orders,
    );
    let (stability, stability_skipped) = stability_scan(params, req.range, req.stability_points)?;
    let api684 = api684_check(params, &gearbox, &modal, req)?;
    Ok(ModesAnswer {
        modal,
        diagram,
        critical_energy: req.critical_energy,
        critical_margin,
        stability,
        stability_skipped,
        backlash: gearbox.has_backlash(),
        api684,
    })
}

/// Samples per period of a forced response at a resonance (its peak force comes from the
/// dense output).
const FORCED_SAMPLES: usize = 256;

/// API 684's rule over the request's range and mesh harmonics; for every critical mode that
/// fails, the linear steady state at its resonance speed and its dynamic factors (a gearbox
/// with backlash is taken with its flanks held in contact; one that is not time-periodic
/// gets none).
fn api684_check(
    params: &GearboxParams,
    gearbox: &crate::model::Gearbox,
    modal: &ModalAnalysis,
    req: &ModesRequest,
) -> Result<TorsionalCheck, CommandError> {
    let mut check = api684::check_gearbox(
        gearbox,
        modal,
        req.orders.mesh_harmonics,
        req.range,
        req.critical_energy,
    );
    for m in check.modes.iter_mut() {
        let Some(rpm) = m.resonance_rpm else { continue };
        let mut p = params.clone();
        p.set(ParamKey::SpeedRpm, rpm);
        let g = p.validate()?.linear_mesh();
        if !g.is_periodic() {
            continue;
        }
        let pss = floquet::periodic_steady_state(&g, FORCED_SAMPLES, Signal::Speed(Dof::Load))
            .map_err(|source| CommandError::Floquet { rpm, source })?;
        m.forced_dynamic_factor = Some(pss.dynamic_factor);
    }
    Ok(check)
}

/// Floquet max |mu| at `points` speeds over the range (none for a non-periodic gearbox),
/// and the speeds whose analysis failed with why: one speed's failure loses neither the
/// others nor the modes and API 684's table.
fn stability_scan(
    params: &GearboxParams,
    range: SpeedRange,
    points: usize,
) -> Result<(Vec<StabilityPoint>, Vec<SkippedSpeed>), CommandError> {
    let (mut out, mut skipped) = (Vec::new(), Vec::new());
    for k in 0..points {
        let rpm = if points == 1 {
            range.min_rpm
        } else {
            range.min_rpm + (range.max_rpm - range.min_rpm) * k as f64 / (points - 1) as f64
        };
        let mut p = params.clone();
        p.set(ParamKey::SpeedRpm, rpm);
        let g = p.validate()?;
        if !g.is_periodic() {
            return Ok((Vec::new(), Vec::new()));
        }
        match floquet::analyse(&g) {
            Ok(f) => out.push(StabilityPoint {
                rpm,
                max_modulus: f.max_modulus,
            }),
            Err(e) => skipped.push(SkippedSpeed {
                speed_rpm: rpm,
                why: e.to_string(),
            }),
        }
    }
    Ok((out, skipped))
}

/// The Floquet scan in a few figures: its worst speed and the unstable ones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilitySummary {
    /// Speeds analysed.
    pub speeds: usize,
    /// The largest max |mu| and its speed, rpm (NaN when no speed could be analysed).
    pub worst_max_modulus: f64,
    pub worst_rpm: f64,
    /// Speeds with max |mu| >= 1, and the first and last of them, rpm.
    pub unstable: usize,
    pub unstable_rpm: Option<[f64; 2]>,
    /// Speeds whose analysis could not be made.
    pub skipped: usize,
}

impl ModesAnswer {
    /// The scan's worst speed and unstable speeds (`None` without a scan).
    pub fn stability_summary(&self) -> Option<StabilitySummary> {
        let s = &self.stability;
        if s.is_empty() && self.stability_skipped.is_empty() {
            return None;
        }
        let worst = s
            .iter()
            .max_by(|a, b| a.max_modulus.total_cmp(&b.max_modulus));
        let unstable: Vec<f64> = s
            .iter()
            .filter(|p| p.max_modulus >= 1.0)
            .map(|p| p.rpm)
            .collect();
        Some(StabilitySummary {
            speeds: s.len(),
            worst_max_modulus: worst.map_or(f64::NAN, |w| w.max_modulus),
            worst_rpm: worst.map_or(f64::NAN, |w| w.rpm),
            unstable: unstable.len(),
            unstable_rpm: unstable.first().zip(unstable.last()).map(|(a, b)| [*a, *b]),
            skipped: self.stability_skipped.len(),
        })
    }

    /// 1-based numbers of the modes that count for the critical margin.
    pub fn critical_modes(&self) -> Vec<usize> {
        (1..=self.modal.modes.len())
            .filter(|j| self.modal.modes[j - 1].strain_energy.mesh_total() >= self.critical_energy)
            .collect()
    }

    /// The JSON `modes --json` prints and modes.json holds.
    pub fn to_json(&self) -> Value {
        json!({
            "modes": self.modal.modes,
            "campbell": self.diagram,
            "critical_energy": self.critical_energy,
            "critical_modes": self.critical_modes(),
            "critical_margin": self.critical_margin,
            "api684": self.api684,
            "stability_scan": self.stability.iter().map(|p| json!({
                "speed_rpm": p.rpm,
                "floquet_max_modulus": p.max_modulus,
                "stable": p.max_modulus < 1.0,
            })).collect::<Vec<_>>(),
            "stability_summary": self.stability_summary(),
            "stability_skipped": self.stability_skipped,
        })
    }

    /// Writes modes.json and campbell.png into `folder` in place of its earlier outputs;
    /// `design` names the gearbox in the chart's title ("preset seed").
    pub fn write(&self, folder: &OutputFolder, design: &str) -> Result<(), CommandError> {
        folder.replace_whole(|out| self.write_set(out, design))
    }

    /// The set [`ModesAnswer::write`] swaps in.
    fn write_set(&self, out: &Staging, design: &str) -> Result<(), CommandError> {
        let body = serde_json::to_string_pretty(&self.to_json()).expect("serialisable");
        out.write("modes.json", body.as_bytes())?;
        let d = &self.diagram;
        let title = format!(
            "Campbell diagram, {design}: modes against {}",
            d.orders.describe()
        );
        let low = low_rays(d);
        let foot = format!(
            "gearsweep modes; operating range {:.0}-{:.0} rpm shaded; dots: direct (black) and parametric (purple) crossings; lower panel: Floquet max |mu| (unstable above 1)\nmode line weight: the mode's share of strain energy in the meshes (dashed grey below {:.0} %: not critical, left out of the critical margin){}",
            d.range.min_rpm,
            d.range.max_rpm,
            100.0 * self.critical_energy,
            if low.is_empty() { String::new() } else { format!("\nunlabelled near the axis (green: shaft orders, brown: tooth repeat): {low}") }
        );
        let foot = match self.stability_skipped.first() {
            None => foot,
            Some(first) => format!(
                "{foot}\nFloquet scan: {} speed(s) not analysed, the first at {} rpm (modes.json's stability_skipped says why)",
                self.stability_skipped.len(),
                first.speed_rpm
            ),
        };
        let weights = ModeWeights::of(&self.modal, self.critical_energy);
        save(&out.path("campbell.png"), |tmp| {
            plot_campbell(tmp, d, &weights, &self.stability, &title, &foot)
        })?;
        Ok(())
    }
}

/// The rays too low on the chart to carry a label (shaft orders, tooth repeat), by name.
fn low_rays(d: &CampbellDiagram) -> String {
    let (x_max, f_top) = campbell_axes(d);
    d.excitations
        .iter()
        .filter(|e| e.kind != FrequencyKind::Sideband)
        .filter(|e| e.hz_per_rpm * x_max < LOW_RAY * f_top)
        .map(|e| e.order.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
