//! The speed response of one gearbox (with or without backlash): its periodic orbit continued
//! in speed with stability and bifurcations, a run-up and a run-down in time with their
//! jumps; response.json and response.png.

use crate::campbell::SpeedRange;
use crate::chart::response::plot_response;
use crate::chart::save;
use crate::dataset::{OutputFolder, Staging};
use crate::model::Gearbox;
use crate::nonlinear::{speed_response, ResponseOptions, SpeedResponse};
pub use crate::nonlinear::{DEFAULT_MAX_PERIOD, MAX_SEARCH_POINTS};
use crate::orbit::ShootingOptions;
use crate::util::shown::Shown;

use super::CommandError;

/// Default range: the nominal speed -30 % to +25 % (the seed is parametrically unstable
/// above about 1040 rpm, where mesh 1 meets twice mode 1).
pub const DEFAULT_RANGE: [f64; 2] = [0.7, 1.25];
/// Default of `points`.
pub const DEFAULT_POINTS: usize = 60;
/// Default duration of each run-up and run-down, s.
pub const DEFAULT_SWEEP_TIME: f64 = 20.0;
/// Bounds of `points` (each point is a few shooting solves).
pub const POINTS: [usize; 2] = crate::nonlinear::RESPONSE_POINTS;
/// Longest run-up or run-down, s (a sweep costs about 1/30 of its duration here).
pub const MAX_SWEEP_TIME: f64 = 3600.0;
/// Samples per period of each orbit's metrics.
const SAMPLES_PER_PERIOD: usize = 256;
/// Mesh harmonics of the Campbell crossings the chart marks.
const HARMONICS: u32 = 2;
/// Default of `search_points` (each search is about a second).
pub const DEFAULT_SEARCH_POINTS: usize = 5;
/// Bounds of `max_period` (the search shoots every period up to it at every start).
pub const MAX_PERIOD: [usize; 2] = [1, 8];

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseRequest {
    /// Driver speed range, rpm, MIN < MAX (default [`DEFAULT_RANGE`] of the nominal speed).
    pub range: SpeedRange,
    /// Points across the range: the continuation steps at most 1/N of it, the sweeps have N
    /// speed bins (default 60).
    pub points: usize,
    /// Duration of each run-up and run-down, s (0: none; default 20).
    pub sweep_time_s: f64,
    /// Longest period of the branches traced, in mesh periods (default
    /// [`DEFAULT_MAX_PERIOD`]).
    pub max_period: usize,
    /// Speeds where the attractor search looks for orbits on no traced branch (default
    /// [`DEFAULT_SEARCH_POINTS`]; 0: none).
    pub search_points: usize,
}

impl ResponseRequest {
    fn options(&self) -> Result<ResponseOptions, CommandError> {
        if !(POINTS[0]..=POINTS[1]).contains(&self.points) {
            return Err(CommandError::option(
                "points",
                format!("{} is outside [{}, {}]", self.points, POINTS[0], POINTS[1]),
            ));
        }
        if !(0.0..=MAX_SWEEP_TIME).contains(&self.sweep_time_s) {
            return Err(CommandError::option(
                "sweep_time",
                format!(
                    "{} s is outside [0, {MAX_SWEEP_TIME}] (0: no run-up and run-down)",
                    Shown(self.sweep_time_s)
                ),
            ));
        }
        if !(MAX_PERIOD[0]..=MAX_PERIOD[1]).contains(&self.max_period) {
            return Err(CommandError::option(
                "max_period",
                format!(
                    "{} is outside [{}, {}]",
                    self.max_period, MAX_PERIOD[0], MAX_PERIOD[1]
                ),
            ));
        }
        if self.search_points > MAX_SEARCH_POINTS {
            return Err(CommandError::option(
                "search_points",
                format!(
                    "{} is above {MAX_SEARCH_POINTS} (each search takes about a second)",
                    self.search_points
                ),
            ));
        }
        if self.range.max_rpm <= self.range.min_rpm {
            return Err(CommandError::option(
                "speed_range",
                "needs MIN < MAX for a response",
            ));
        }
        Ok(ResponseOptions {
            range: self.range,
            points: self.points,
            sweep_time_s: self.sweep_time_s,
            samples_per_period: SAMPLES_PER_PERIOD,
            harmonics: HARMONICS,
            max_period: self.max_period,
            search_points: self.search_points,
            shooting: ShootingOptions::default(),
        })
    }
}

impl ResponseRequest {
    /// Refuses a request outside its bounds, naming the option, without computing (a
    /// frontend claims its output folder in between).
    pub fn validate(&self) -> Result<(), CommandError> {
        self.options().map(|_| ())
    }
}

/// The speed response of `gearbox`.
pub fn response(gearbox: &Gearbox, req: &ResponseRequest) -> Result<SpeedResponse, CommandError> {
    Ok(speed_response(gearbox, &req.options()?)?)
}

/// Writes response.json and response.png into `folder` in place of its earlier outputs;
/// `design` names the gearbox in the chart's title ("preset seed").
pub fn write(folder: &OutputFolder, design: &str, r: &SpeedResponse) -> Result<(), CommandError> {
    folder.replace_whole(|out| write_set(out, design, r))
}

/// The set [`write`] swaps in.
fn write_set(out: &Staging, design: &str, r: &SpeedResponse) -> Result<(), CommandError> {
    let body = serde_json::to_string_pretty(r).expect("serialisable");
    out.write("response.json", body.as_bytes())?;
    let b = r.backlash_m;
    let title = format!(
        "Speed response, {design}, backlash {:.0} / {:.0} um, torque held at its operating value",
        b[0] * 1e6,
        b[1] * 1e6
    );
    let foot = "gearsweep response; orbits by period: blue 1, orange 2, teal 3, brown 4 (solid stable, dashed unstable); dots: folds (purple), period doublings, tori (black); red/green: run-up/down; grey: Campbell crossings";
    save(&out.path("response.png"), |tmp| {
        plot_response(tmp, r, &title, foot)
    })?;
    Ok(())
}
