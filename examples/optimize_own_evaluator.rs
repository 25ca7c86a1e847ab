//! The Kriging optimizer driven by ask and tell with an evaluation of your own: here a short
//! simulation per design, which could as well be a finite-element model or a test rig. The
//! library proposes designs clear of resonance; you report their values.
//!
//! `cargo run --release --example optimize_own_evaluator`

use gearsweep::dataset::StudyFile;
use gearsweep::modal;
use gearsweep::model::GearboxParams;
use gearsweep::optimize::ego::{Ask, KrigingState};
use gearsweep::optimize::Sample;
use gearsweep::simulation::{simulate, SimulationOptions};
use gearsweep::util::sampling::latin_hypercube;

const STUDY: &str = r#"
[study]
name = "own-evaluator"
seed = 7
[[axis]]
key = "shaft2.stiffness"
from = 19.95e3
to = 79.8e3
[[axis]]
key = "mesh.stiffness"
from = 2.31e6
to = 9.24e6
[sampling]
method = "lhs"
samples = 8
[optimize]
metric = "dynamic_factor_max"
surrogate = "kriging"
batch = 3
max_evaluations = 9
resonance_margin = 0.04
harmonics = 3
speed_range_rpm = [790.0, 850.0]
"#;

/// Designs of the start.
const START: u64 = 8;

/// Your evaluation: the larger dynamic factor of a 1 s run (None when it fails).
fn evaluate(design: &GearboxParams) -> Option<f64> {
    let gearbox = design.validate().ok()?;
    let settings = SimulationOptions {
        t_end: 1.0,
        ..Default::default()
    }
    .validate()
    .ok()?;
    let report = simulate(&gearbox, &settings).ok()?;
    let m = report.metrics.as_ref().filter(|_| report.status.is_ok())?;
    let df = m.dynamic_factor[0].max(m.dynamic_factor[1]);
    df.is_finite().then_some(df)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("own.toml");
    std::fs::write(&path, STUDY)?;
    let file = StudyFile::load(&path)?;
    let spec = file
        .study
        .optimize
        .clone()
        .expect("the study has [optimize]");
    // The resonance constraint is the library's: natural frequencies at a scaled point.
    let freq = |u: &[f64]| {
        let g = spec.design(u).validate().ok()?;
        modal::analyse(&g).ok().map(|m| m.natural_frequencies_hz())
    };
    // A start of designs of your own choosing, here a Latin hypercube of the scaled box.
    let d = spec.dimension() as u64;
    let samples: Vec<Sample> = (0..START)
        .map(|i| {
            (0..d)
                .map(|j| 2.0 * latin_hypercube(i, START, j, 1) - 1.0)
                .collect::<Vec<f64>>()
        })
        .filter_map(|u| {
            let y = evaluate(&spec.design(&u))?;
            Some(Sample { u, y })
        })
        .collect();
    println!("start: {} designs evaluated", samples.len());
    let mut state = KrigingState::start(&spec, samples, &freq, file.study.seed)?;
    loop {
        match state.ask(&spec, &freq)? {
            Ask::Evaluate(points) => {
                let designs = KrigingState::designs(&spec, &points);
                let values: Vec<Option<f64>> = designs.iter().map(evaluate).collect();
                println!("asked {} designs, told {values:?}", designs.len());
                state.tell(&spec, &values)?;
            }
            Ask::Stopped(stop) => {
                println!("stopped: {}", stop.describe());
                break;
            }
        }
    }
    let outcome = state.outcome(&spec, &freq);
    let best = outcome.best.expect("a feasible design");
    println!(
        "best {:?}: {} = {:.4}, resonance margin {:.3} ({})",
        best.values,
        spec.metric.column(),
        best.true_value.unwrap_or(f64::NAN),
        best.margin.margin,
        best.margin.order
    );
    Ok(())
}
