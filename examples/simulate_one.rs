//! One gearbox simulated with the library: the seed with a stiffer first shaft, its dynamic
//! factors, the strongest spectral lines and the solver's statistics.
//!
//! `cargo run --release --example simulate_one`

use gearsweep::model::{ParamKey, Preset};
use gearsweep::simulation::{simulate, SimulationOptions};

fn main() -> Result<(), gearsweep::Error> {
    let mut params = Preset::Seed.params();
    params.set(ParamKey::ShaftStiffness(1), 9.0e3);
    let gearbox = params.validate()?;
    let settings = SimulationOptions {
        t_end: 2.0,
        ..Default::default()
    }
    .validate()?;
    let report = simulate(&gearbox, &settings)?;
    assert!(report.status.is_ok(), "{}", report.status_reason);
    let metrics = report
        .metrics
        .as_ref()
        .expect("a completed run has its metrics");
    println!(
        "mesh frequencies {:.2} and {:.2} Hz; dynamic factors {:.4} and {:.4}",
        report.frequencies.mesh_hz[0],
        report.frequencies.mesh_hz[1],
        metrics.dynamic_factor[0],
        metrics.dynamic_factor[1]
    );
    for peak in report.peaks.iter().take(3) {
        println!(
            "peak {:8.2} Hz  amplitude {:.3e}  {}",
            peak.freq_hz,
            peak.amplitude,
            peak.label.as_deref().unwrap_or("-")
        );
    }
    println!(
        "{} steps, {} right-hand sides",
        report.solver.stats.steps, report.solver.stats.rhs_evals
    );
    Ok(())
}
