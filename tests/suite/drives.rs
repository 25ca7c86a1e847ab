//! Speed-dependent drives and loads: the induction motor, the fan and the prescribed speed.

use crate::common;

use common::{assert_jacobian_matches_differences, disturbed_state};
use gearsweep::model::{Dof, DriverModel, LoadModel, MeshPhase, ParamKey, Preset, TorqueProfile};
use gearsweep::simulation::{simulate, Signal, SimulationOptions};

fn motor_and_fan(slip: f64, load_factor: f64) -> gearsweep::model::GearboxParams {
    let mut p = Preset::Seed.params();
    p.models.mesh_phase = MeshPhase::Rotation;
    p.models.driver = DriverModel::InductionMotor;
    p.models.load = LoadModel::Fan;
    p.set(ParamKey::RatedSlip, slip);
    p.loading.load = TorqueProfile::Step {
        at_s: 0.2,
        factor: load_factor,
    };
    p
}

#[test]
fn a_fan_settles_where_motor_and_fan_torques_balance() {
    let (s, f) = (0.02, 1.2);
    let g = motor_and_fan(s, f).validate().unwrap();
    let settings = SimulationOptions {
        t_end: 8.0,
        signal: Signal::Speed(Dof::Driver),
        ..Default::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&g, &settings).unwrap();
    assert!(r.status.is_ok(), "{}", r.status_reason);
    // Balance in driver terms, x = w / w0: (1 - x (1 - s)) / s = f x^2.
    let x = (-(1.0 - s) + ((1.0 - s) * (1.0 - s) + 4.0 * f * s).sqrt()) / (2.0 * f * s);
    let w0 = g.driver_speed();
    let mean = r.metrics.unwrap().signal_mean;
    // The static balance ignores the power the vibration dissipates in the shaft dampers,
    // which the motor also supplies: it sits ~2e-5 lower (as it does without the step).
    assert!(
        (mean / w0 - x).abs() < 5e-5,
        "settled at {} of nominal, balance at {x}",
        mean / w0
    );
    let (drop, expected) = (1.0 - mean / w0, 1.0 - x);
    assert!(
        (drop - expected).abs() < 0.02 * expected,
        "speed drop {drop} vs {expected}"
    );
    // It did move: a constant-torque drive would run away instead.
    assert!(x < 0.997 && (mean / w0) < 0.997);
}

#[test]
fn a_prescribed_speed_driver_does_not_deviate() {
    let mut p = Preset::Seed.params();
    p.models.driver = DriverModel::PrescribedSpeed;
    p.models.load = LoadModel::Fan;
    let g = p.validate().unwrap();
    let settings = SimulationOptions {
        t_end: 2.0,
        signal: Signal::Speed(Dof::Driver),
        ..Default::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&g, &settings).unwrap();
    assert!(r.status.is_ok(), "{}", r.status_reason);
    let m = r.metrics.unwrap();
    assert!((m.signal_mean - g.driver_speed()).abs() < 1e-12 * g.driver_speed());
    assert!(m.signal_rms < 1e-9, "{}", m.signal_rms);
    // The load still vibrates.
    let load = simulate(
        &g,
        &SimulationOptions {
            t_end: 2.0,
            ..Default::default()
        }
        .validate()
        .unwrap(),
    )
    .unwrap();
    assert!(load.metrics.unwrap().signal_rms > 0.0);
}

#[test]
fn motor_and_fan_keep_the_jacobian_exact() {
    for driver in [DriverModel::InductionMotor, DriverModel::PrescribedSpeed] {
        let mut p = motor_and_fan(0.03, 1.1);
        p.models.driver = driver;
        p.set(ParamKey::SpeedExponent, 2.5);
        let g = p.validate().unwrap();
        let x = disturbed_state(&g);
        assert_jacobian_matches_differences(&g, 0.0171, &x, &format!("{driver:?}"));
    }
}

#[test]
fn an_induction_motor_needs_a_slip() {
    let mut p = motor_and_fan(0.0, 1.0);
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("driver.rated_slip"), "{e}");
    p.models.driver = DriverModel::Torque;
    assert!(p.validate().is_ok(), "slip is not used by a torque driver");
}
