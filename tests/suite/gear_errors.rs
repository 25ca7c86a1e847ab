//! Gear errors: which frequencies they put into the response, how much, and the exact
//! Jacobian they change.

use crate::common;

use common::{assert_jacobian_matches_differences, disturbed_state};
use gearsweep::model::{MeshPhase, ParamKey, Preset, ToothedGear};
use gearsweep::simulation::{simulate, CharacteristicAmplitude, Signal, SimulationOptions};
use gearsweep::study::VariantId;

/// The characteristic amplitudes of the seed with `set` applied, mesh-1 force analysed with
/// a long window (sidebands and f_tr need the resolution).
fn run(set: &[(ParamKey, f64)], t_end: f64, nfft: usize) -> Vec<CharacteristicAmplitude> {
    let mut p = Preset::Seed.params();
    for (k, v) in set {
        p.set(*k, *v);
    }
    let settings = SimulationOptions {
        t_end,
        nfft,
        signal: Signal::MeshForce(1),
        ..Default::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&p.validate().unwrap(), &settings).unwrap();
    assert!(r.status.is_ok(), "{}", r.status_reason);
    r.characteristic
}

fn get<'a>(c: &'a [CharacteristicAmplitude], name: &str) -> &'a CharacteristicAmplitude {
    c.iter().find(|c| c.name == name).unwrap()
}

#[test]
fn eccentricity_puts_its_shaft_frequency_in_linearly() {
    let ecc = ParamKey::Eccentricity(ToothedGear::Gear1);
    let none = run(&[], 6.0, 65_536);
    let one = run(&[(ecc, 2e-6)], 6.0, 65_536);
    let two = run(&[(ecc, 4e-6)], 6.0, 65_536);
    // Gear 1 sits on shaft 2: f_r2 appears, and only with the error.
    assert!(!get(&none, "f_r2").present);
    assert!(get(&one, "f_r2").present && get(&two, "f_r2").present);
    let ratio = get(&two, "f_r2").amplitude / get(&one, "f_r2").amplitude;
    assert!(
        (ratio - 2.0).abs() < 0.01,
        "linear in the eccentricity: ratio {ratio}"
    );
    // Shaft 1's frequency stays absent: the error turns with shaft 2.
    assert!(!get(&two, "f_r1").present);
}

#[test]
fn pitch_errors_give_f_r_f_ap_and_f_tr() {
    let pinion = ParamKey::PitchErrorRms(ToothedGear::Pinion1);
    let gear = ParamKey::PitchErrorRms(ToothedGear::Gear1);
    let none = run(&[], 8.0, 131_072);
    let both = run(&[(pinion, 2e-6), (gear, 2e-6)], 8.0, 131_072);
    for name in ["f_r1", "f_ap1", "f_tr1"] {
        assert!(!get(&none, name).present, "{name} without errors");
        assert!(get(&both, name).present, "{name} with pitch errors");
    }
    // At Winterton's frequencies: f_ap = f_m1 / N_A, f_tr = f_m N_A / (z_p z_g).
    let f_m1 = 437.333_333;
    assert!((get(&both, "f_ap1").freq_hz - f_m1 / 16.0).abs() < 1e-3);
    assert!((get(&both, "f_tr1").freq_hz - f_m1 * 16.0 / (32.0 * 80.0)).abs() < 1e-3);
    // Errors on stage 1 only: stage 2's own f_tr2 stays absent.
    assert!(!get(&both, "f_tr2").present);
}

#[test]
fn errors_keep_the_jacobian_exact() {
    let mut p = Preset::Seed.params();
    p.models.mesh_phase = MeshPhase::Rotation;
    p.set(ParamKey::Eccentricity(ToothedGear::Pinion1), 3e-6)
        .set(ParamKey::EccentricityPhase(ToothedGear::Pinion1), 0.7)
        .set(ParamKey::PitchErrorRms(ToothedGear::Gear1), 2e-6)
        .set(ParamKey::PitchErrorRms(ToothedGear::Pinion2), 1e-6);
    let g = p.validate().unwrap();
    assert!(g.has_errors() && !g.is_periodic());
    let x = disturbed_state(&g);
    // Several times, so that some fall in a tooth-to-tooth transition.
    for t in [0.0123, 0.0161, 0.0207, 0.0311] {
        assert_jacobian_matches_differences(&g, t, &x, "gear errors");
    }
}

#[test]
fn zero_errors_change_nothing() {
    let seed = Preset::Seed.params();
    let mut zero = seed.clone();
    zero.set(ParamKey::EccentricityPhase(ToothedGear::Gear2), 0.0)
        .set(ParamKey::ErrorSeed, 0.0);
    assert_eq!(VariantId::of(&seed), VariantId::of(&zero));
    let g = zero.validate().unwrap();
    assert!(!g.has_errors() && g.is_periodic());
    let mut some = seed.clone();
    some.set(ParamKey::PitchErrorRms(ToothedGear::Gear2), 1e-6);
    assert_ne!(VariantId::of(&seed), VariantId::of(&some));
    // A negative error is refused with its key named.
    some.set(ParamKey::Eccentricity(ToothedGear::Gear2), -1e-6);
    let e = some.validate().unwrap_err().to_string();
    assert!(e.contains("error.gear2.eccentricity"), "{e}");
}

#[test]
fn a_local_tooth_fault_softens_one_tooth_and_puts_sidebands_on_the_mesh() {
    let fault = ParamKey::ToothFault(ToothedGear::Pinion1);
    let mut p = Preset::Seed.params();
    p.set(fault, 0.5);
    let g = p.validate().unwrap();
    assert!(g.has_errors() && !g.is_periodic());
    // Over one pinion turn (at nominal rotation) the stiffness is halved for 1 tooth in 32.
    let turn = std::f64::consts::TAU / g.driver_speed();
    let q = [0.0; 6];
    let n = 320_000;
    let soft = (0..n)
        .filter(|j| {
            let t = (*j as f64 + 0.5) / n as f64 * turn;
            g.mesh_stiffness(0, t, &q) < 0.75 * g.meshes()[0].mean_stiffness
        })
        .count();
    assert!(
        (soft as f64 / n as f64 - 1.0 / 32.0).abs() < 1e-4,
        "{soft} of {n}"
    );
    // Mesh 2 is untouched.
    assert_eq!(g.mesh_stiffness(1, 0.3, &q), g.meshes()[1].stiffness(0.3));
    // The signature Diehl and Tang measured: sidebands f_m1 +- f_r1.
    let none = run(&[], 8.0, 131_072);
    let faulty = run(&[(fault, 0.5)], 8.0, 131_072);
    for name in ["f_m1-f_r1", "f_m1+f_r1"] {
        assert!(!get(&none, name).present, "{name} without the fault");
        assert!(get(&faulty, name).present, "{name} with the fault");
    }
}

#[test]
fn a_runout_sidebands_fitted_amplitude_in_a_short_window_is_the_long_windows_line() {
    // 5 um runout of pinion 1 puts the sidebands f_m1 +- f_r1 into the response. In the
    // default 0.41 s window they lie 5.6 bins from f_m1, whose leakage there is many times
    // theirs: the windowed transform is mostly f_m1. In a 6.6 s window (0.15 Hz bins, 90
    // bins apart) the leakage is negligible and the windowed value is the line's: the short
    // window's fitted amplitude must be that, a second method's answer.
    let ecc = [(ParamKey::Eccentricity(ToothedGear::Pinion1), 5e-6)];
    let short = run(&ecc, 2.0, 8_192);
    let long = run(&ecc, 8.0, 131_072);
    for name in ["f_m1-f_r1", "f_m1+f_r1"] {
        let (s, l) = (get(&short, name), get(&long, name));
        assert!(
            (s.amplitude - l.windowed_amplitude).abs() < 0.03 * l.windowed_amplitude,
            "{name}: fitted {} in the short window, {} in the long one",
            s.amplitude,
            l.windowed_amplitude
        );
        assert!(
            s.windowed_amplitude > 10.0 * s.amplitude,
            "{name}: the short window's leakage {} is the point",
            s.windowed_amplitude
        );
        assert!((l.amplitude - l.windowed_amplitude).abs() < 0.03 * l.amplitude);
    }
}
