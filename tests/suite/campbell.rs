//! The Campbell diagram against the model's own frequencies, and its parametric crossings
//! against Floquet analysis; the periodic steady state as a sweep metric against integration.

use crate::common;

use common::seed_with_kv;
use gearsweep::campbell::{campbell, CrossingKind, ExcitationOrders, SpeedRange};
use gearsweep::floquet;
use gearsweep::modal;
use gearsweep::model::{CharacteristicFrequencies, ParamKey, Preset};
use gearsweep::row::{RowStatus, SteadyState};
use gearsweep::study::parse_study;
use gearsweep::variant_run::run_variant;

#[test]
fn crossing_speeds_put_the_harmonic_on_the_mode() {
    let g = seed_with_kv(0.2);
    let f_n = modal::analyse(&g).unwrap().natural_frequencies_hz();
    let d = campbell(
        &g,
        &f_n,
        SpeedRange::new(500.0, 1200.0).unwrap(),
        ExcitationOrders::mesh(5),
    );
    assert!(d.crossings.iter().any(|c| c.kind == CrossingKind::Direct));
    assert!(d
        .crossings
        .windows(2)
        .all(|w| w[0].speed_rpm <= w[1].speed_rpm));
    for c in &d.crossings {
        // Rebuild the gearbox at the crossing speed and read its mesh frequencies afresh.
        let mut p = Preset::Seed.params();
        p.set(ParamKey::SpeedRpm, c.speed_rpm);
        let fm = CharacteristicFrequencies::of(&p.validate().unwrap()).mesh_hz;
        let (i, h): (usize, f64) = {
            let (lhs, _) = c.description.split_once(" = ").unwrap();
            let at = lhs.find("f_m").unwrap();
            let h = if at == 0 {
                1.0
            } else {
                lhs[..at].parse().unwrap()
            };
            (lhs[at + 3..].parse::<usize>().unwrap() - 1, h)
        };
        let target = match c.kind {
            CrossingKind::Direct => f_n[c.modes[0] - 1],
            CrossingKind::Parametric => 2.0 * f_n[c.modes[0] - 1],
            CrossingKind::Combination => f_n[c.modes[0] - 1] + f_n[c.modes[1] - 1],
        };
        assert!(
            (h * fm[i] - target).abs() < 1e-9 * target,
            "{}: {} Hz at {} rpm vs {target}",
            c.description,
            h * fm[i],
            c.speed_rpm
        );
    }
}

#[test]
fn the_primary_parametric_crossing_is_where_floquet_finds_instability() {
    let g = seed_with_kv(0.3);
    let f_n = modal::analyse(&g).unwrap().natural_frequencies_hz();
    let d = campbell(
        &g,
        &f_n,
        SpeedRange::new(700.0, 1200.0).unwrap(),
        ExcitationOrders::mesh(3),
    );
    let c = d
        .crossings
        .iter()
        .find(|c| c.description == "f_m1 = 2f_n1")
        .expect("the crossing is in the range");
    assert!((c.speed_rpm - 1074.2).abs() < 0.5, "{c:?}");
    let at = |rpm: f64| {
        let mut p = Preset::Seed.params();
        p.set(ParamKey::MeshKvRatioBoth, 0.3)
            .set(ParamKey::SpeedRpm, rpm);
        floquet::analyse(&p.validate().unwrap()).unwrap()
    };
    assert!(!at(c.speed_rpm).stable);
    // Away from every parametric crossing (the nominal speed) it is stable.
    assert!(at(820.0).stable);
}

const PERIODIC: &str = r#"
[study]
name = "periodic-vs-integrate"

[[axis]]
key = "shaft2.stiffness"
values = [2.0e4, 4.0e4, 7.0e4]

[[axis]]
keys = ["mesh.kv_ratio", "speed_rpm"]
values = [[0.1, 820.0], [0.3, 1074.0]]

[simulation]
t_end = 6.0
rtol = 1e-8
atol = 1e-11
# Integrated throughout (not propagated): the comparison is with the run shooting replaces.
method = "rk45"

[analysis]
steady_state = "STEADY"
speed_range_rpm = [780.0, 860.0]
"#;

#[test]
fn periodic_sweep_rows_match_integrated_ones() {
    let periodic = parse_study(&PERIODIC.replace("STEADY", "periodic")).unwrap();
    let integrate = parse_study(&PERIODIC.replace("STEADY", "integrate")).unwrap();
    let mut ok = 0;
    for i in 0..periodic.variant_count() {
        let p = run_variant(&periodic, i).row;
        let q = run_variant(&integrate, i).row;
        assert_eq!(p.steady_method, Some(SteadyState::Periodic));
        assert_eq!(q.steady_method, Some(SteadyState::Integrate));
        // Stability from the same monodromy matrix either way.
        assert_eq!(p.stable, q.stable, "variant {i}");
        assert_eq!(
            p.floquet_max_modulus.to_bits(),
            q.floquet_max_modulus.to_bits()
        );
        assert_eq!(p.resonance, q.resonance);
        if p.stable == Some(false) {
            // Shooting refuses the unstable variant; the integration sees it grow.
            assert_eq!(p.status.name(), "unstable", "{}", p.status_reason);
            assert_eq!(q.status.name(), "unstable");
            continue;
        }
        ok += 1;
        assert_eq!((p.status, q.status), (RowStatus::OK, RowStatus::OK));
        for k in 0..2 {
            let rel = (p.dynamic_factor[k] - q.dynamic_factor[k]).abs() / q.dynamic_factor[k];
            assert!(
                rel < 2e-3,
                "variant {i} DF{k}: {} vs {}",
                p.dynamic_factor[k],
                q.dynamic_factor[k]
            );
        }
        let top = q.amplitudes.iter().copied().fold(0.0, f64::max);
        for (k, (a, b)) in p.amplitudes.iter().zip(&q.amplitudes).enumerate() {
            // What the orbit holds exactly none of (not a multiple of 1/T), the integration's
            // noise-floor and leakage test must call absent; what the orbit holds clearly
            // (above 1e-5 of the top), it must call present, at the same amplitude. Between
            // lies the integration's detection limit (rtol 1e-8).
            if *a == 0.0 {
                assert_eq!(q.present[k], Some(false), "variant {i}, amplitude {k}: {b}");
            } else if *a > 1e-5 * top {
                assert_eq!(
                    q.present[k],
                    Some(true),
                    "variant {i}, amplitude {k}: {a} vs {b}"
                );
                assert_eq!(p.present[k], Some(true));
                assert!((a - b).abs() < 1e-4 * top, "variant {i}: {a} vs {b}");
            }
        }
        // The integration's window holds 35.8 periods, not a whole number: its RMS is off by
        // up to ~1 / (2 pi 35.8) of the slowest harmonic's share; the orbit's is exact.
        assert!(
            (p.signal_rms - q.signal_rms).abs() < 5e-3 * q.signal_rms,
            "variant {i}: rms {} vs {}, residual {}",
            p.signal_rms,
            q.signal_rms,
            q.transient_residual
        );
        assert!(
            p.rhs_evals * 10 < q.rhs_evals,
            "{} vs {}",
            p.rhs_evals,
            q.rhs_evals
        );
    }
    assert_eq!(ok, 3, "three stable variants compared");
}

#[test]
fn api684_separations_match_a_hand_computation_from_the_tooth_counts() {
    use gearsweep::campbell::api684;
    use gearsweep::campbell::excitations;
    let p = Preset::Seed.params();
    let g = p.validate().unwrap();
    let m = modal::analyse(&g).unwrap();
    let range = SpeedRange::new(800.0, 840.0).unwrap();
    let orders = api684::orders(3);
    let check = api684::check(&m, &excitations(&g, &orders), orders, range, 0.1);
    // By hand: the excitations per driver rpm are the shaft speeds (1x, 2x) and the mesh
    // frequencies (1-3 x), from the tooth counts alone.
    let z = p.teeth;
    let shaft = [1.0, z[0] / z[1], z[0] / z[1] * z[2] / z[3]].map(|r| r / 60.0);
    let mut per_rpm: Vec<f64> = Vec::new();
    for s in shaft {
        per_rpm.extend([s, 2.0 * s]);
    }
    for (pinion_shaft, teeth) in [(shaft[0], z[0]), (shaft[1], z[2])] {
        per_rpm.extend((1..=3).map(|h| f64::from(h) * pinion_shaft * teeth));
    }
    for (mode, c) in m.modes.iter().zip(&check.modes) {
        let f = mode.natural_frequency_hz;
        let separation = per_rpm
            .iter()
            .map(|k| {
                let (lo, hi) = (k * 800.0, k * 840.0);
                if f < lo {
                    (lo - f) / lo
                } else if f > hi {
                    (f - hi) / hi
                } else {
                    0.0
                }
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (c.separation.margin - separation).abs() < 1e-12,
            "mode {}: {} against {separation}",
            c.mode,
            c.separation.margin
        );
        assert!((c.amplification_factor * 2.0 * mode.damping_ratio - 1.0).abs() < 1e-12);
        let critical = mode.strain_energy.mesh_total() >= 0.1;
        assert_eq!(c.critical, critical);
        assert_eq!(c.pass, !critical || separation >= 0.10, "mode {}", c.mode);
        assert_eq!(c.resonance_rpm.is_some(), !c.pass);
    }
    assert_eq!(check.pass, check.modes.iter().all(|c| c.pass));
    // A range wide enough to cross every mode fails, and says where.
    let wide = SpeedRange::new(300.0, 1300.0).unwrap();
    let check = api684::check(&m, &excitations(&g, &orders), orders, wide, 0.1);
    assert!(!check.pass && check.separation == 0.0);
    let first = check.modes.iter().find(|c| !c.pass).unwrap();
    let rpm = first.resonance_rpm.unwrap();
    assert!((300.0..=1300.0).contains(&rpm), "{rpm}");
}
