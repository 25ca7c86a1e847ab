//! Every steady state of a gearbox with backlash (`nonlinear::attractors`), and peak tooth
//! forces read from the dense output rather than from samples.

use std::ops::{AddAssign, ControlFlow};

use crate::common::clearance::{piece_of, Clearance, Y};

use gearsweep::floquet::periodic_steady_state;
use gearsweep::model::{ContactSystem, Dof, Gearbox, ParamKey, Preset, State};
use gearsweep::nonlinear::{attractors, AttractorOptions};
use gearsweep::orbit::{flow, scaled_rms, PeriodicSystem, ShootingOptions};
use gearsweep::simulation::Signal;
use gearsweep::solver::{integrate, Dop853, SampleGrid, StepperOptions};

fn seed_with(backlash: f64, rpm: f64) -> Gearbox {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshBacklashBoth, backlash);
    p.set(ParamKey::SpeedRpm, rpm);
    p.validate().unwrap()
}

const LOAD_SPEED: Signal = Signal::Speed(Dof::Load);

#[test]
fn the_period_three_orbit_of_the_seed_near_975_rpm_is_found_and_is_the_worst() {
    // Between the period-1 branches' fold and 976 rpm the seed with 50 um backlash also
    // settles in an orbit that repeats every third mesh period, with larger tooth forces.
    let g = seed_with(50e-6, 974.0);
    let found = attractors(&g, LOAD_SPEED, &AttractorOptions::default()).unwrap();
    let three = found
        .periodic
        .orbits
        .iter()
        .find(|o| o.period_multiple == 3 && o.multipliers.stable)
        .unwrap_or_else(|| panic!("no stable period-3 orbit: {:#?}", found.periodic.attempts));
    let worst_one = found
        .stable_orbits()
        .filter(|o| o.period_multiple == 1)
        .map(|o| o.steady.dynamic_factor[0].max(o.steady.dynamic_factor[1]))
        .fold(f64::NAN, f64::max);
    let df3 = three.steady.dynamic_factor[0].max(three.steady.dynamic_factor[1]);
    assert!(
        df3 > 1.05 * worst_one,
        "period 3 {df3} against period 1 {worst_one}"
    );
    let every = found
        .stable_orbits()
        .map(|o| o.steady.dynamic_factor)
        .chain(found.not_periodic.iter().map(|m| m.dynamic_factor))
        .flatten()
        .fold(f64::NAN, f64::max);
    assert_eq!(found.worst_dynamic_factor(), every);
    assert!(every >= df3);
    assert!(found.count() >= 2);
    // Independently: from its start the motion returns after three periods, not after one,
    // and stays on it (stable) for thirty.
    let sys = ContactSystem::new(&g, 0.0, &g.initial_state());
    let opts = ShootingOptions::default();
    let x0 = State::from_column_slice(&three.steady.initial_state);
    let mut x = x0;
    let mut after = Vec::new();
    for _ in 0..30 {
        x = flow(&sys, &x, &opts).unwrap().0;
        after.push(scaled_rms(&(x - x0), &sys.scale()));
    }
    assert!(after[0] > 1e-2, "it is not a period-1 orbit: {}", after[0]);
    assert!(after[2] < 1e-5 && after[29] < 1e-4, "{:?}", &after[..3]);
}

#[test]
fn an_orbit_with_no_contact_loss_is_counted_once() {
    // Backlash too small to open: every start settles in the one orbit of the linear mesh.
    let g = seed_with(1e-12, 820.0);
    let found = attractors(&g, LOAD_SPEED, &AttractorOptions::default()).unwrap();
    assert_eq!(found.count(), 1, "{:#?}", found.periodic.orbits);
    assert_eq!(found.stable_orbits().count(), 1);
    assert!(found.not_periodic.is_empty());
}

/// The seed with a first gear of 71 teeth: its mesh stiffnesses share a period of 71 mesh-1
/// cycles, so 512 samples per period are about 7 per mesh cycle.
fn long_period() -> Gearbox {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::parse("teeth.pinion1").unwrap(), 28.0);
    p.set(ParamKey::parse("teeth.gear1").unwrap(), 71.0);
    p.validate().unwrap()
}

#[test]
fn peak_tooth_forces_come_from_the_dense_output_not_the_samples() {
    let g = long_period();
    let cycles = g.mesh_period() * g.meshes()[0].frequency_hz;
    assert!(
        (cycles - 71.0).abs() < 1e-6,
        "{cycles} mesh cycles per period"
    );
    let orbit = periodic_steady_state(&g, 512, LOAD_SPEED).unwrap();
    // The reference: the same orbit integrated at a tight tolerance and sampled 64 times per
    // mesh cycle; its every 8.875th sample is what 512 samples see.
    let x0 = State::from_column_slice(&orbit.initial_state);
    let opts = StepperOptions {
        rtol: 1e-11,
        atol: 1e-14,
        ..StepperOptions::default()
    };
    let mut st = Dop853::new(&g, 0.0, x0, opts);
    let n = 64 * 71;
    let grid = SampleGrid::new(0.0, n as f64 / orbit.period_s, n);
    let mut force = Vec::with_capacity(n);
    integrate(&mut st, orbit.period_s, &grid, u64::MAX, |_, t, x| {
        force.push(g.tooth_force(0, t, x));
        ControlFlow::Continue(())
    });
    let stat = g.static_loads().mesh_force[0];
    let fine = force.iter().copied().fold(f64::NAN, f64::max) / stat;
    let sampled = (0..512)
        .map(|k| force[k * n / 512])
        .fold(f64::NAN, f64::max)
        / stat;
    assert!(
        fine - sampled > 1e-3 * fine,
        "512 samples must miss the peak here (fine {fine}, sampled {sampled})"
    );
    let df = orbit.dynamic_factor[0];
    assert!(
        (df - fine).abs() < 1e-4 * fine && df >= fine * (1.0 - 1e-6),
        "dense {df} against the 64-per-cycle reference {fine}"
    );
}

/// The clearance oscillator (`common::clearance`) with a large alternating force: at
/// Omega = 1.9 it settles in a subharmonic orbit that repeats every second forcing period.
const MEAN: f64 = 0.1;
const ALTERNATING: f64 = 0.3;
const OMEGA: f64 = 1.9;

/// The state after each of `periods` forcing periods from `y0`, by classical RK4 with 20 000
/// fixed steps per period and the piece taken from the state (no event location:
/// independent of gearsweep's solvers, first order at the switches, hence small steps).
fn poincare_points(y0: Y, periods: usize) -> Vec<Y> {
    let sys = Clearance::new(OMEGA, MEAN, ALTERNATING);
    let n = 20_000;
    let h = std::f64::consts::TAU / OMEGA / n as f64;
    let f = |t: f64, y: &Y| sys.field(piece_of(y[0]), t, y);
    let mut y = y0;
    let mut out = Vec::with_capacity(periods);
    for p in 0..periods {
        for k in 0..n {
            let t = (p * n + k) as f64 * h;
            let k1 = f(t, &y);
            let k2 = f(t + h / 2.0, &(y + k1 * (h / 2.0)));
            let k3 = f(t + h / 2.0, &(y + k2 * (h / 2.0)));
            let k4 = f(t + h, &(y + k3 * h));
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        out.push(y);
    }
    out
}

#[test]
fn the_search_finds_a_clearance_oscillators_subharmonic_that_long_integration_shows() {
    use gearsweep::orbit::{settle, shoot_period};
    let start = Y::new(MEAN + 1.0, 0.0);
    // Long integration: the Poincare points alternate between two states.
    let points = poincare_points(start, 300);
    let (a, b) = (points[298], points[299]);
    assert!((a - b).norm() > 0.1, "not period 2: {a} {b}");
    assert!((points[296] - a).norm() < 1e-6, "not settled");
    // The search, from the same start.
    let sys = Clearance::new(OMEGA, MEAN, ALTERNATING);
    let opts = gearsweep::orbit::ShootingOptions::default();
    let settled = settle(&sys, &start, 200, 4, &opts.for_monodromy(), &[]).unwrap();
    assert_eq!(settled.period, Some(2), "{:?}", settled.repeat);
    let (orbit, n) = shoot_period::<_, 2, 6>(&sys, &settled.x, 2, &opts).unwrap();
    assert_eq!(n, 2);
    assert!(orbit.multipliers.stable);
    // Its start is one of the two Poincare points (which one depends on the settling).
    let d = (orbit.x0 - a).norm().min((orbit.x0 - b).norm());
    assert!(
        d < 1e-4,
        "shooting {} against integration {a} / {b}",
        orbit.x0
    );
    // Shot over four periods it is still the period-2 orbit, found as such.
    let (again, n) = shoot_period::<_, 2, 6>(&sys, &orbit.x0, 4, &opts).unwrap();
    assert_eq!(n, 2);
    assert!((again.x0 - orbit.x0).norm() < 1e-6);
    // A start that reaches a known orbit's point stops there, saying which.
    let far = Y::new(-2.0, 1.0);
    let joined = settle(&sys, &far, 200, 4, &opts.for_monodromy(), &[a, b]).unwrap();
    assert!(joined.joined.is_some() && joined.period.is_none());
    assert!(joined.stats.steps < settled.stats.steps);
}

#[test]
fn a_start_turned_by_a_rigid_body_angle_joins_the_orbit_at_once() {
    use gearsweep::orbit::settle;
    // Turning every inertia by one angle changes no deflection: the motion is the orbit's,
    // turned. The search's scattered starts carry such turns; compared as they were, they
    // never came near the orbit's point and ran every settling period, then shot it again.
    let g = seed_with(50e-6, 825.0);
    let found = attractors(&g, LOAD_SPEED, &AttractorOptions::default()).unwrap();
    let orbit = found.stable_orbits().next().expect("a stable orbit");
    let x0 = State::from_column_slice(&orbit.steady.initial_state);
    let sys = ContactSystem::new(&g, 0.0, &x0);
    let scale = sys.scale();
    let mut turned = x0;
    let turn = g.rigid_body_mode() * (10.0 * scale[0] / g.rigid_body_mode()[0]);
    turned.fixed_rows_mut::<6>(0).add_assign(&turn);
    assert!(scaled_rms(&(turned - x0), &scale) > 1.0);
    assert!(scaled_rms(&(sys.canonical(&turned) - x0), &scale) < 1e-9);
    let loose = ShootingOptions::default().for_monodromy();
    let settled = settle(&sys, &turned, 150, 4, &loose, &[x0]).unwrap();
    assert_eq!(settled.joined, Some(0), "{:?}", settled.repeat);
    let one_period = flow(&sys, &x0, &loose).unwrap().1.steps;
    assert!(
        settled.stats.steps <= 2 * one_period,
        "{} steps",
        settled.stats.steps
    );
}
