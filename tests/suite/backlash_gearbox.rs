//! The gearbox with backlash: zero backlash is today's linear model, the piecewise field's
//! Jacobian is exact on every piece, nonlinear shooting reproduces a long time integration,
//! and variant ids keep their values.

use crate::common;

use common::assert_jacobian_matches_differences;
use gearsweep::model::{
    Contact, Dof, Gearbox, GearboxParams, ParamKey, Preset, State, IN_CONTACT, N_DOF,
};
use gearsweep::nonlinear::contact_orbits;
use gearsweep::orbit::ShootingOptions;
use gearsweep::row::VariantId;
use gearsweep::simulation::{simulate, Signal, SimulationOptions};

fn seed_with(set: &[(ParamKey, f64)]) -> GearboxParams {
    let mut p = Preset::Seed.params();
    for (k, v) in set {
        p.set(*k, *v);
    }
    p
}

/// A state with both meshes' stretch scaled to `fraction` of the static one (negative:
/// into the gap or onto the back flank), speeds `v` rad/s on the pinions.
fn shifted(g: &Gearbox, fraction: f64, v: f64) -> State {
    let mut x = g.initial_state() * fraction;
    x[N_DOF + 1] += v;
    x[N_DOF + 3] -= 0.5 * v;
    x
}

#[test]
fn zero_backlash_is_the_linear_model_bit_for_bit() {
    let linear = Preset::Seed.params().validate().unwrap();
    let explicit = seed_with(&[(ParamKey::MeshBacklashBoth, 0.0)])
        .validate()
        .unwrap();
    assert!(!explicit.has_backlash());
    let settings = SimulationOptions {
        t_end: 2.0,
        ..SimulationOptions::default()
    }
    .validate()
    .unwrap();
    let a = simulate(&linear, &settings).unwrap();
    let b = simulate(&explicit, &settings).unwrap();
    assert_eq!(a.series.values, b.series.values);
    assert_eq!(
        a.metrics.as_ref().unwrap().dynamic_factor,
        b.metrics.as_ref().unwrap().dynamic_factor
    );
    assert_eq!(b.solver.stats.events, 0);
    // The piecewise field on the drive flanks is the linear field, for the seed's form and
    // for one with gear errors, a rotation-phased mesh and a fan load.
    let general = {
        let mut p = seed_with(&[(
            ParamKey::Eccentricity(gearsweep::model::ToothedGear::Gear1),
            5e-6,
        )]);
        p.models.mesh_phase = gearsweep::model::MeshPhase::Rotation;
        p.models.load = gearsweep::model::LoadModel::Fan;
        p.validate().unwrap()
    };
    for g in [&linear, &general] {
        for (k, fraction) in [0.3, 1.0, 1.7, -0.4].iter().enumerate() {
            let x = shifted(g, *fraction, 0.7 * k as f64);
            let t = 0.0123 * k as f64;
            assert_eq!(g.derivative_in(t, &x, IN_CONTACT), g.derivative(t, &x));
        }
    }
}

#[test]
fn ids_keep_their_values_and_backlash_enters_them() {
    let seed = VariantId::of(&Preset::Seed.params());
    assert_eq!(
        VariantId::of(&seed_with(&[(ParamKey::MeshBacklashBoth, 0.0)])),
        seed
    );
    assert_ne!(
        VariantId::of(&seed_with(&[(ParamKey::MeshBacklash(1), 50e-6)])),
        seed
    );
    assert_ne!(
        VariantId::of(&seed_with(&[(ParamKey::MeshBacklash(1), 50e-6)])),
        VariantId::of(&seed_with(&[(ParamKey::MeshBacklash(2), 50e-6)]))
    );
}

#[test]
fn the_jacobian_is_exact_on_every_contact_piece() {
    let b = 50e-6;
    let mut p = seed_with(&[
        (ParamKey::MeshBacklashBoth, b),
        (ParamKey::MeshDampingRatio(1), 0.05),
        (
            ParamKey::Eccentricity(gearsweep::model::ToothedGear::Pinion1),
            2e-6,
        ),
    ]);
    p.models.mesh_phase = gearsweep::model::MeshPhase::Rotation;
    let g = p.validate().unwrap();
    let s_static = g.static_loads().mesh_deflection[0];
    // Drive flank, mid-gap, back flank for mesh 1.
    for (fraction, want) in [
        (1.0, Contact::Drive),
        (-0.5 * b / s_static, Contact::Apart),
        (-2.0 * b / s_static, Contact::Back),
    ] {
        let x = shifted(&g, fraction, 0.3);
        assert_eq!(g.contact_at(0.001, &x)[0], want, "fraction {fraction}");
        assert_jacobian_matches_differences(&g, 0.001, &x, &format!("{want:?}"));
    }
    // Apart: mesh 1 adds neither force nor stiffness.
    let x = shifted(&g, -0.5 * b / s_static, 0.3);
    assert_eq!(g.tooth_force(0, 0.001, &x), 0.0);
}

#[test]
fn shooting_reproduces_the_long_integration_with_backlash() {
    let g = seed_with(&[(ParamKey::MeshBacklashBoth, 10e-6)])
        .validate()
        .unwrap();
    let found = contact_orbits(
        &g,
        512,
        Signal::Speed(Dof::Load),
        &ShootingOptions::default(),
    )
    .unwrap();
    let orbit = found.preferred().expect("a stable orbit at 10 um");
    let r = &orbit.residuals;
    println!(
        "residuals {r:?}, multipliers {:?}",
        orbit.multipliers.max_modulus
    );
    assert!(*r.last().unwrap() < 1e-7);
    // The last step is quadratic: at most a few times the square of the one before.
    assert!(
        r[r.len() - 1] <= 10.0 * r[r.len() - 2].powi(2).max(1e-9),
        "{r:?}"
    );
    assert!(orbit.contact.apart_fraction[0] > 0.0, "the teeth separate");
    assert!(orbit.events_per_period >= 4);
    let settings = SimulationOptions {
        t_end: 30.0,
        ..SimulationOptions::default()
    }
    .validate()
    .unwrap();
    let run = simulate(&g, &settings).unwrap();
    let m = run.metrics.as_ref().unwrap();
    println!(
        "shooting DF {:?}, integration DF {:?}",
        orbit.steady.dynamic_factor, m.dynamic_factor
    );
    for i in 0..2 {
        let (a, b) = (orbit.steady.dynamic_factor[i], m.dynamic_factor[i]);
        assert!((a - b).abs() < 0.01 * b, "mesh {}: {a} against {b}", i + 1);
        let (a, b) = (orbit.contact.back_fraction[i], m.contact.back_fraction[i]);
        assert!(
            (a - b).abs() < 0.02,
            "back-flank share of mesh {}: {a} against {b}",
            i + 1
        );
    }
    let rms = orbit.steady.signal_rms;
    assert!(
        (rms - m.signal_rms).abs() < 0.01 * m.signal_rms,
        "{rms} against {}",
        m.signal_rms
    );
    // Far below the linear model's 1.86 / 2.10: the clearance changes the answer.
    assert!(m.dynamic_factor[0] > 1.95 && m.dynamic_factor[1] > 2.2);
}

#[test]
fn the_speed_response_without_backlash_is_the_linear_frequency_response() {
    use gearsweep::campbell::SpeedRange;
    use gearsweep::nonlinear::{speed_response, ResponseOptions};
    let g = Preset::Seed.params().validate().unwrap();
    let opts = ResponseOptions {
        range: SpeedRange::new(860.0, 900.0).unwrap(),
        points: 8,
        sweep_time_s: 0.0,
        samples_per_period: 256,
        harmonics: 2,
        max_period: 4,
        search_points: 0,
        shooting: ShootingOptions::default(),
    };
    let r = speed_response(&g, &opts).unwrap();
    // One branch, no bifurcation: the linear orbit is unique and stable here.
    assert_eq!(r.branches.len(), 1);
    let branch = &r.primary().points;
    assert!(
        r.primary().bifurcations.is_empty(),
        "{:?}",
        r.primary().bifurcations
    );
    assert!(branch.len() >= 8);
    // Monotonic in speed: no fold.
    assert!(branch.windows(2).all(|w| w[1].speed_rpm > w[0].speed_rpm));
    // From the range's start to its end exactly (it stopped short, wherever the last step
    // fell, and a peak at the end of the range was read low).
    assert_eq!(branch[0].speed_rpm, 860.0);
    let last = branch.last().unwrap().speed_rpm;
    assert!((last - 900.0).abs() < 1e-9, "{last}");
    // Each point against the linear shooting at its speed (torque held: power scaled).
    for p in branch.iter().step_by(3) {
        let mut params = Preset::Seed.params();
        params.power_w *= p.speed_rpm / params.speed_rpm;
        params.speed_rpm = p.speed_rpm;
        let linear = gearsweep::floquet::periodic_steady_state(
            &params.validate().unwrap(),
            256,
            Signal::Speed(Dof::Load),
        )
        .unwrap();
        for i in 0..2 {
            let (a, b) = (p.dynamic_factor[i], linear.dynamic_factor[i]);
            assert!(
                (a - b).abs() < 1e-4 * b,
                "{} rpm mesh {}: {a} against {b}",
                p.speed_rpm,
                i + 1
            );
        }
        let rms = linear.signal_rms;
        assert!((p.load_speed_rms - rms).abs() < 1e-4 * rms);
    }
}

#[test]
fn the_known_rigid_body_columns_are_the_integrated_ones() {
    // The monodromy matrix with every column integrated against the one carrying 10 and
    // taking the rigid-body rotation and spin as known (X d = d, X [0; u] = [T u; u]): a wrong
    // image, or a complement that is no basis, shows in every column.
    use gearsweep::model::{ContactSystem, N_STATE};
    use gearsweep::orbit::{flow, flow_with_monodromy, PeriodicSystem};
    let g = seed_with(&[(ParamKey::MeshBacklashBoth, 50e-6)])
        .validate()
        .unwrap();
    let sys = ContactSystem::new(&g, 0.0, &g.initial_state());
    let opts = ShootingOptions::default().for_monodromy();
    let mut x = shifted(&g, 0.3, 2.0);
    for _ in 0..5 {
        x = flow(&sys, &x, &opts).unwrap().0;
    }
    let (_, full, s) =
        flow_with_monodromy::<_, N_STATE, { N_STATE * (N_STATE + 1) }>(&sys, &x, &opts).unwrap();
    let (_, carried, _) =
        flow_with_monodromy::<_, N_STATE, { N_STATE * (N_STATE - 1) }>(&sys, &x, &opts).unwrap();
    assert!(s.events >= 4, "the teeth separate ({} switches)", s.events);
    let error = (full - carried).norm() / full.norm();
    assert!(error < 1e-6, "relative difference {error:e}");
    // Column by column in the rigid-body directions, which are small in the matrix's norm.
    for (d, image) in sys.known_sensitivities(sys.period()) {
        for phi in [&full, &carried] {
            let e = (phi * d - image).norm() / image.norm();
            assert!(e < 1e-6, "{e:e} on {d:?}");
        }
    }
}
