//! Floquet multipliers and the periodic steady state against independent answers.

use crate::common;

use common::seed_with_kv;
use gearsweep::floquet::{analyse, periodic_steady_state};
use gearsweep::modal;
use gearsweep::model::{Dof, ParamKey, Preset};
use gearsweep::simulation::{simulate, Signal, SimulationOptions};

#[test]
fn without_stiffness_variation_the_multipliers_are_the_modal_decays() {
    // kv = 0: the system is time-invariant, so the multipliers are exp(lambda T) for the
    // damped eigenvalues lambda, and the largest modulus is exp(-zeta w_n T) of the least
    // damped mode, which the modal analysis computes independently.
    let g = seed_with_kv(0.0);
    let f = analyse(&g).unwrap();
    let m = modal::analyse(&g).unwrap();
    let expected = (-m.slowest_decay_rate() * f.period_s).exp();
    assert!(
        (f.max_modulus - expected).abs() < 1e-8,
        "{} vs {expected}",
        f.max_modulus
    );
    assert!(f.stable);
    assert!(
        (f.period_s - 5.0 / 437.333_333_333).abs() < 1e-12,
        "five stage-1 mesh cycles"
    );
    // The rigid-body pair sits at 1.
    let ones = f
        .multipliers
        .iter()
        .filter(|z| ((z[0] - 1.0).powi(2) + z[1].powi(2)).sqrt() < 1e-6)
        .count();
    assert_eq!(ones, 2);
}

#[test]
fn an_unstable_variant_has_a_multiplier_outside_the_unit_circle_and_grows_at_its_rate() {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshKvRatioBoth, 0.3)
        .set(ParamKey::SpeedRpm, 1074.0);
    let g = p.validate().unwrap();
    let f = analyse(&g).unwrap();
    assert!(!f.stable && f.max_modulus > 1.0, "{f:?}");
    // The time integration diverges, as the multiplier says.
    let settings = SimulationOptions {
        t_end: 2.0,
        ..SimulationOptions::default()
    }
    .validate()
    .unwrap();
    assert_eq!(simulate(&g, &settings).unwrap().status.name(), "unstable");
    // And the seed's own operating point is stable.
    let seed = analyse(&seed_with_kv(0.2)).unwrap();
    assert!(seed.stable && seed.max_modulus < 1.0, "{seed:?}");
    eprintln!(
        "seed max |mu| {}, unstable variant {} (growth {:.1}/s)",
        seed.max_modulus, f.max_modulus, f.growth_rate
    );
}

#[test]
fn shooting_matches_the_long_time_integration() {
    let g = seed_with_kv(0.2);
    let pss = periodic_steady_state(&g, 512, Signal::Speed(Dof::Load)).unwrap();
    let settings = SimulationOptions {
        t_end: 10.0,
        rtol: 1e-8,
        atol: 1e-11,
        // Integrated throughout: the comparison is with the run shooting replaces.
        method: gearsweep::solver::Method::Rk45,
        ..SimulationOptions::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&g, &settings).unwrap();
    for c in r
        .characteristic
        .iter()
        .filter(|c| c.present && c.rel_amplitude > 1e-3)
    {
        let a = pss.amplitude_at(c.freq_hz);
        eprintln!(
            "{}: integration {:.6e}, shooting {:.6e}",
            c.name, c.amplitude, a
        );
        assert!(
            (a - c.amplitude).abs() < 1e-4 * c.amplitude,
            "{}: {a} vs {}",
            c.name,
            c.amplitude
        );
    }
    // What is not a multiple of 1/T (f_r, f_ap, f_tr, the sidebands) the orbit holds none
    // of; the integration shows it only as window leakage, and calls it absent.
    let off_grid = |f: f64| (f * pss.period_s - (f * pss.period_s).round()).abs() > 1e-6;
    let mut checked = 0;
    for c in r.characteristic.iter().filter(|c| off_grid(c.freq_hz)) {
        checked += 1;
        assert_eq!(pss.amplitude_at(c.freq_hz), 0.0, "{}", c.name);
        assert!(
            !c.present,
            "{}: {} (floor x{})",
            c.name, c.rel_amplitude, c.floor_ratio
        );
    }
    assert_eq!(
        checked, 23,
        "f_r1..3, f_ap1, f_ap2, f_tr1, f_tr2 and 16 sidebands"
    );
    let m = r.metrics.unwrap();
    // The integration's window is 35.8 periods, not a whole number, so its RMS carries a
    // part-period error of a few 1e-4; the orbit's is over exactly one period.
    assert!(
        (pss.signal_rms - m.signal_rms).abs() < 2e-3 * m.signal_rms,
        "rms {} vs {}",
        pss.signal_rms,
        m.signal_rms
    );
    for (shot, integrated) in pss.mesh_force_min.iter().zip(m.mesh_force_min) {
        let scale = g.static_loads().mesh_force[0];
        assert!(
            (shot - integrated).abs() < 2e-3 * scale,
            "{shot} vs {integrated}"
        );
    }
    let df = m.dynamic_factor;
    for (shot, integrated) in pss.dynamic_factor.iter().zip(df) {
        // The orbit is sampled at 512 points per period, the integration at 20 kHz: peaks agree
        // to the sampling of the crest.
        assert!(
            (shot - integrated).abs() < 2e-3 * integrated,
            "{shot} vs {integrated}"
        );
    }
    // Harmonics only at multiples of 1/T = 87.47 Hz, and cheap: a fraction of the RHS work.
    assert!((pss.harmonic_hz(6) - 524.8).abs() < 1e-9);
    assert!(
        pss.rhs_evals * 20 < r.solver.stats.rhs_evals,
        "{} vs {}",
        pss.rhs_evals,
        r.solver.stats.rhs_evals
    );
}

#[test]
fn non_periodic_systems_are_refused() {
    let mut p = Preset::Seed.params();
    p.models.mesh_phase = gearsweep::model::MeshPhase::Rotation;
    assert!(analyse(&p.validate().unwrap()).is_err());
}
