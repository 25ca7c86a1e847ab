//! The model against hand-computed values from the seed paper's Table 1, and its assembled
//! matrices against its term-by-term equations (5)-(10).

use crate::common;

use common::{assert_jacobian_matches_differences, disturbed_state, seed_with_kv};
use gearsweep::model::{CharacteristicFrequencies, ParamKey, Preset, N_DOF};

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn characteristic_frequencies_of_the_seed_by_hand() {
    let cf = CharacteristicFrequencies::of(&seed_with_kv(0.2));
    // f_m1 = 32 * 820 / 60; pinion 2 turns at 820 * 32/80 = 328 rpm, so f_m2 = 48 * 328 / 60.
    assert!(close(cf.mesh_hz[0], 437.333_333, 1e-9), "{}", cf.mesh_hz[0]);
    assert!(close(cf.mesh_hz[1], 262.4, 1e-12), "{}", cf.mesh_hz[1]);
    assert_eq!(cf.common_factor, [16, 16]); // gcd(32, 80) = gcd(48, 64) = 16
                                            // Shafts at 820, 328 and 246 rpm.
    for (f, rpm) in cf.rotational_hz.iter().zip([820.0, 328.0, 246.0]) {
        assert!(close(*f, rpm / 60.0, 1e-12), "{f}");
    }
    // f_ap = f_m / N_A; f_tr = f_m N_A / (z_p z_g).
    assert!(close(
        cf.assembly_phase_passage_hz[0],
        437.333_333 / 16.0,
        1e-9
    ));
    assert!(close(cf.assembly_phase_passage_hz[1], 16.4, 1e-12));
    assert!(close(
        cf.tooth_repeat_hz[0],
        437.333_333 * 16.0 / 2560.0,
        1e-9
    ));
    assert!(close(cf.tooth_repeat_hz[1], 262.4 * 16.0 / 3072.0, 1e-12));
    // f_m1 / f_m2 = 80/48 = 5/3: both stiffnesses repeat every 5 stage-1 mesh cycles.
    assert!(close(cf.mesh_common_hz, 437.333_333 / 5.0, 1e-9));
}

#[test]
fn operating_point_by_hand() {
    let g = seed_with_kv(0.2);
    let omega = 820.0 * std::f64::consts::TAU / 60.0;
    assert!(close(g.driver_torque(), 2200.0 / omega, 1e-12)); // 25.62 N m
    assert!(close(g.overall_ratio(), 80.0 * 64.0 / (32.0 * 48.0), 1e-12)); // 3.333
    assert!(close(
        g.load_torque(),
        g.driver_torque() * 10.0 / 3.0,
        1e-12
    ));
    // Pitch radii R = m z / 2 with m = 1.59 mm.
    assert!(close(g.meshes()[0].radius_pinion, 1.59e-3 * 16.0, 1e-12));
    assert!(close(g.meshes()[1].radius_gear, 1.59e-3 * 32.0, 1e-12));
    // Static mesh forces: T_D / R_p1 and then through gear 1 to pinion 2.
    let loads = g.static_loads();
    let w1 = g.driver_torque() / (1.59e-3 * 16.0);
    let w2 = w1 * (1.59e-3 * 40.0) / (1.59e-3 * 24.0);
    assert!(
        close(loads.mesh_force[0], w1, 1e-9),
        "{} vs {w1}",
        loads.mesh_force[0]
    );
    assert!(
        close(loads.mesh_force[1], w2, 1e-9),
        "{} vs {w2}",
        loads.mesh_force[1]
    );
    assert!(close(loads.shaft_torque[2], g.load_torque(), 1e-9));
    // Power balance through the ratio.
    let u = g.rigid_body_mode();
    assert!(close(
        g.driver_torque() * omega,
        g.load_torque() * omega * u[5],
        1e-12
    ));
}

#[test]
fn assembled_matrices_reproduce_the_equations_of_motion() {
    for kv in [0.0, 0.3] {
        let g = seed_with_kv(kv);
        let x = disturbed_state(&g);
        for t in [0.0, 1.234e-3, 0.37] {
            let direct = g.derivative(t, &x);
            let assembled = g.state_matrix(t) * x + g.forcing_vector();
            let scale = direct.amax();
            assert!((direct - assembled).amax() < 1e-12 * scale, "kv {kv} t {t}");
        }
    }
}

#[test]
fn mesh_stiffness_follows_equation_3() {
    let g = seed_with_kv(0.2);
    let m = &g.meshes()[0];
    let period = 1.0 / m.frequency_hz;
    assert!(close(m.stiffness(0.0), 0.8 * 4.62e6, 1e-12)); // km - kv at t = 0
    assert!(close(m.stiffness(period / 2.0), 1.2 * 4.62e6, 1e-12));
    assert!(close(m.stiffness(period / 4.0), 4.62e6, 1e-9));
    assert!(close(m.stiffness(37.0 * period), m.stiffness(0.0), 1e-9));
}

#[test]
fn static_deflection_balances_the_torques() {
    let g = seed_with_kv(0.0);
    let q = g.static_deflection();
    let residual = g.mean_stiffness_matrix() * q - g.torque_vector();
    assert!(residual.amax() < 1e-9 * g.load_torque(), "{residual:?}");
    // No rigid-body component (mass-weighted).
    let mu = g.mass_matrix() * g.rigid_body_mode();
    assert!(mu.dot(&q).abs() < 1e-12);
}

#[test]
fn parameters_round_trip_through_their_keys() {
    let mut p = Preset::Seed.params();
    for (i, key) in ParamKey::columns().enumerate() {
        let v = key.get(&p).unwrap();
        let new = if matches!(key, ParamKey::Teeth(_)) {
            v + 1.0
        } else {
            v * (1.0 + 0.01 * i as f64)
        };
        p.set(key, new);
        assert_eq!(key.get(&p), Some(new), "{key}");
        assert_eq!(ParamKey::parse(&key.name()).unwrap(), key);
    }
    p.set(ParamKey::MeshKvRatioBoth, 0.35);
    assert_eq!(p.meshes[0].kv_ratio, 0.35);
    assert_eq!(p.meshes[1].kv_ratio, 0.35);
    // 23 of the seed model, 13 of the gear errors, 2 of the drive and load models, 2 mesh
    // damping ratios, 2 of the tooth geometry, 4 tooth faults, 4 profile shifts, 2 face
    // widths, 2 helix angles, 1 Fourier series length, 2 backlashes.
    assert_eq!(ParamKey::columns().count(), 57);
    assert_eq!(N_DOF, 6);
}

#[test]
fn non_physical_values_are_rejected_with_the_key() {
    let cases: [(&str, f64); 7] = [
        ("inertia.load", 0.0),
        ("inertia.driver", -1.0),
        ("shaft2.stiffness", -5.0),
        ("shaft1.damping", -0.1),
        ("teeth.gear1", 80.5),
        ("teeth.pinion1", 0.0),
        ("mesh2.kv_ratio", 1.0),
    ];
    for (key, value) in cases {
        let mut p = Preset::Seed.params();
        p.set(ParamKey::parse(key).unwrap(), value);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("not physical"), "{e}");
    }
    let mut p = Preset::Seed.params();
    p.set(ParamKey::parse("shaft1.damping").unwrap(), 0.0);
    assert!(p.validate().is_ok(), "zero damping is physical");
}

#[test]
fn unknown_keys_get_a_suggestion() {
    let e = ParamKey::parse("shaft1.stifness").unwrap_err().to_string();
    assert!(e.contains("did you mean 'shaft1.stiffness'"), "{e}");
    assert!(
        e.contains("mesh.kv_ratio"),
        "the valid keys are listed: {e}"
    );
}

#[test]
fn torque_profiles_follow_their_definitions() {
    use gearsweep::model::TorqueProfile;
    let step = TorqueProfile::Step {
        at_s: 1.0,
        factor: 1.2,
    };
    assert_eq!((step.factor(0.999), step.factor(1.0)), (1.0, 1.2));
    let ramp = TorqueProfile::Ramp {
        start_s: 1.0,
        end_s: 3.0,
        factor: 0.8,
    };
    assert_eq!((ramp.factor(0.0), ramp.factor(4.0)), (1.0, 0.8));
    assert!(close(ramp.factor(2.0), 0.9, 1e-12));
    let sine = TorqueProfile::Sinusoid {
        amplitude: 0.1,
        frequency_hz: 2.0,
        phase_rad: 0.3,
    };
    for t in [0.0, 0.1, 0.77] {
        let expected = 1.0 + 0.1 * (std::f64::consts::TAU * 2.0 * t + 0.3).sin();
        assert!((sine.factor(t) - expected).abs() < 1e-14);
    }
    let table = TorqueProfile::table("t".into(), vec![0.0, 1.0, 3.0], vec![1.0, 2.0, 0.0]);
    assert_eq!(
        (
            table.factor(-1.0),
            table.factor(0.5),
            table.factor(2.0),
            table.factor(9.0)
        ),
        (1.0, 1.5, 1.0, 0.0)
    );
    // Gusts: RMS near the requested intensity, nothing above the cut-off, a new seed a new
    // realisation.
    let g = TorqueProfile::gusts(0.05, 5.0, 42);
    let n = 200_000;
    let rate = 100.0;
    let x: Vec<f64> = (0..n).map(|i| g.factor(i as f64 / rate) - 1.0).collect();
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    assert!((rms - 0.05).abs() < 0.005, "rms {rms}");
    let mut a =
        gearsweep::spectrum::SpectrumAnalyzer::new(n, gearsweep::spectrum::WindowKind::Hann);
    let s = a.spectrum(&x, rate);
    let above: f64 = (0..s.amplitude.len())
        .filter(|k| s.freq(*k) > 5.5)
        .map(|k| s.amplitude[k])
        .fold(0.0, f64::max);
    assert!(above < 1e-4, "content above the cut-off {above:e}");
    assert_ne!(
        g.factor(0.3),
        TorqueProfile::gusts(0.05, 5.0, 43).factor(0.3)
    );
}

#[test]
fn rotation_phased_mesh_has_the_exact_jacobian_and_tooth_periodicity() {
    use gearsweep::model::MeshPhase;
    use gearsweep::solver::OdeSystem;
    let mut p = Preset::Seed.params();
    p.models.mesh_phase = MeshPhase::Rotation;
    let g = p.validate().unwrap();
    let x = disturbed_state(&g);
    let t = 0.0123;
    assert_jacobian_matches_differences(&g, t, &x, "rotation phase");
    // The phase follows the pinion: turning it by one tooth pitch leaves the stiffness alone,
    // half a pitch moves it to the other extreme.
    let m = &g.meshes()[0];
    let q = x.as_slice()[..6].to_vec();
    let mut q1 = q.clone();
    q1[1] += std::f64::consts::TAU / 32.0;
    assert!((m.stiffness_at(t, &q) - m.stiffness_at(t, &q1)).abs() < 1e-6);
    let mut half = q.clone();
    half[1] += std::f64::consts::TAU / 64.0;
    let (k0, k1) = (
        m.stiffness_at(t, &q) - m.mean_stiffness,
        m.stiffness_at(t, &half) - m.mean_stiffness,
    );
    assert!((k0 + k1).abs() < 1e-6 * m.variation, "{k0} vs {k1}");
    // Time phasing: the Jacobian is the seed's state matrix.
    let tg = seed_with_kv(0.2);
    assert_eq!(tg.jacobian(t, &x), tg.state_matrix(t));
}
