//! Every branch of the speed response: the period-doubled branch is the motion where the
//! period-1 orbit is unstable (checked by long integration), it ends at the doublings, the
//! search adds no branch already traced, and the sweeps name the branch they ran on.

use gearsweep::campbell::SpeedRange;
use gearsweep::model::{ContactSystem, Dof, Gearbox, ParamKey, Preset};
use gearsweep::nonlinear::{
    sample_orbit, speed_response, BranchSource, ResponseOptions, SpeedResponse,
};
use gearsweep::orbit::{settle, BifurcationKind, BranchEnd, PeriodicSystem, ShootingOptions};
use gearsweep::simulation::Signal;

/// The seed with 50 um backlash at `rpm`, its torque held at the operating value (as the
/// response holds it).
fn seed_at(rpm: f64) -> Gearbox {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshBacklashBoth, 50e-6);
    p.power_w *= rpm / p.speed_rpm;
    p.speed_rpm = rpm;
    p.validate().unwrap()
}

fn response(range: (f64, f64), search_points: usize, sweep_time_s: f64) -> SpeedResponse {
    let opts = ResponseOptions {
        range: SpeedRange::new(range.0, range.1).unwrap(),
        points: 20,
        sweep_time_s,
        samples_per_period: 256,
        harmonics: 2,
        max_period: 4,
        search_points,
        shooting: ShootingOptions::default(),
    };
    speed_response(&seed_at(820.0), &opts).unwrap()
}

#[test]
fn the_period_doubled_branch_is_where_long_integration_settles_past_the_doubling() {
    let r = response((985.0, 1000.0), 0, 0.0);
    let primary = r.primary();
    let doublings: Vec<f64> = primary
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .map(|b| b.parameter)
        .collect();
    let doubled = r
        .branches
        .iter()
        .filter(|b| b.origin.source == BranchSource::PeriodDoubling)
        .max_by_key(|b| b.points.len())
        .unwrap_or_else(|| panic!("no period-doubled branch; doublings at {doublings:?}"));
    assert_eq!(doubled.period_multiple, 2);
    assert_eq!(doubled.origin.parent, Some(0));
    // It ends where it rejoins the period-1 branch, at a doubling of it, both ways.
    assert!(
        matches!(doubled.end, BranchEnd::Collapsed { .. }),
        "{:?}",
        doubled.end
    );
    let speeds = doubled.points.iter().map(|p| p.speed_rpm);
    let (lo, hi) = speeds.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
        (a.min(s), b.max(s))
    });
    for end in [lo, hi] {
        assert!(
            doublings.iter().any(|d| (d - end).abs() < 0.5),
            "an end at {end} rpm, doublings at {doublings:?}"
        );
    }
    // Where the period-1 orbit is unstable the doubled orbit is stable, and long integration
    // from rest settles in it: its Poincare points repeat every second period, not every
    // one, with the branch's dynamic factor.
    let p = doubled
        .points
        .iter()
        .find(|p| {
            p.stable
                && primary.points.windows(2).any(|w| {
                    let (a, b) = (w[0].speed_rpm, w[1].speed_rpm);
                    a.min(b) <= p.speed_rpm && p.speed_rpm <= a.max(b) && !w[0].stable
                })
        })
        .expect("a stable doubled orbit beside an unstable period-1 one");
    let g = seed_at(p.speed_rpm);
    let sys = ContactSystem::new(&g, 0.0, &g.initial_state());
    let loose = ShootingOptions::default().for_monodromy();
    let settled = settle(&sys, &g.initial_state(), 600, 4, &loose, &[]).unwrap();
    assert_eq!(settled.period, Some(2), "{:?}", settled.repeat);
    let period = 2.0 * sys.period();
    let (steady, _) = sample_orbit(&g, &settled.x, period, 512, Signal::Speed(Dof::Load)).unwrap();
    for mesh in 0..2 {
        let (a, b) = (steady.dynamic_factor[mesh], p.dynamic_factor[mesh]);
        assert!(
            (a - b).abs() < 1e-3 * b,
            "{} rpm mesh {}: integration {a}, branch {b}",
            p.speed_rpm,
            mesh + 1
        );
    }
}

#[test]
fn the_search_adds_no_branch_already_traced_and_the_sweeps_name_theirs() {
    // Between 780 and 860 rpm the period-1 branch folds twice; the orbits the search finds
    // at its three speeds (on the upper and the lower part) all lie on it.
    let r = response((780.0, 860.0), 3, 4.0);
    assert_eq!(r.search_speeds_rpm.len(), 3);
    assert_eq!(
        r.branches.len(),
        1,
        "{:?}",
        r.branches.iter().map(|b| b.origin).collect::<Vec<_>>()
    );
    assert_eq!(r.branch_at_peak, Some(0));
    // Below the folds there is one orbit: both sweeps run on it there.
    for sweep in [&r.run_up, &r.run_down] {
        let bins = &sweep.as_ref().unwrap().points;
        let low: Vec<_> = bins.iter().filter(|p| p.speed_rpm < 795.0).collect();
        assert!(!low.is_empty());
        assert!(
            low.iter().all(|p| p.branch == Some(0)),
            "{:?}",
            low.iter()
                .map(|p| (p.speed_rpm, p.branch))
                .collect::<Vec<_>>()
        );
    }
}

#[test]
fn the_search_finds_the_period_three_isola_whose_mesh_1_forces_exceed_every_period_1_orbit() {
    // With the torque held, the seed at 50 um has a closed branch of period-3 orbits between
    // about 975.7 and 978.4 rpm that no continuation from 954 rpm reaches; the search at
    // 977 rpm (the one bin centre) finds it, and it is traced round once.
    let r = response((954.0, 1000.0), 1, 0.0);
    assert_eq!(r.search_speeds_rpm, vec![977.0]);
    let isola = r
        .branches
        .iter()
        .find(|b| b.period_multiple == 3)
        .unwrap_or_else(|| {
            let found: Vec<_> = r
                .branches
                .iter()
                .map(|b| (b.period_multiple, b.origin))
                .collect();
            panic!("no period-3 branch: {found:?}")
        });
    assert_eq!(isola.origin.source, BranchSource::Isolated);
    assert_eq!(isola.end, BranchEnd::Closed);
    let speeds = isola.points.iter().map(|p| p.speed_rpm);
    let (lo, hi) = speeds.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
        (a.min(s), b.max(s))
    });
    assert!(lo > 975.0 && hi < 979.0, "{lo}-{hi} rpm");
    let stable_mesh1 = |points: &[gearsweep::nonlinear::ResponsePoint]| {
        points
            .iter()
            .filter(|p| p.stable)
            .map(|p| p.dynamic_factor[0])
            .fold(f64::NAN, f64::max)
    };
    let three = stable_mesh1(&isola.points);
    let one = r
        .branches
        .iter()
        .filter(|b| b.period_multiple == 1)
        .map(|b| stable_mesh1(&b.points))
        .fold(f64::NAN, f64::max);
    assert!(
        three > 1.05 * one,
        "mesh 1: period 3 {three}, period 1 {one}"
    );
}

#[test]
fn every_shot_orbit_satisfies_its_gauges_even_from_a_start_already_periodic() {
    // At 977 rpm the linear orbit is already a periodic orbit with backlash (its teeth never
    // part); shooting used to accept it at once with its rigid-body offset, so that one orbit
    // had two states and the response traced it twice.
    let g = seed_at(977.0);
    let found = gearsweep::nonlinear::contact_orbits(
        &g,
        256,
        Signal::Speed(Dof::Load),
        &ShootingOptions::default(),
    )
    .unwrap();
    let sys = ContactSystem::owned(g);
    let scale = sys.scale();
    assert!(!found.orbits.is_empty());
    for o in &found.orbits {
        let x = gearsweep::model::State::from_column_slice(&o.steady.initial_state);
        for c in sys.gauges() {
            let violation = (c.dot(&x) / c.component_mul(&scale).norm()).abs();
            assert!(violation < 1e-7, "{:?}: {violation:e}", o.start);
        }
    }
}

#[test]
fn the_search_near_a_doubling_does_not_trace_the_doubled_branch_again() {
    // The period-2 branch between the doublings near 993 and 995.5 rpm stops a little short
    // of them (where its orbit is within 0.02 of repeating every period); the search at
    // 995.5 rpm, in that stretch, found its orbit and traced it again as an isolated branch.
    let r = response((985.0, 1000.0), 5, 0.0);
    let doubled: Vec<_> = r
        .branches
        .iter()
        .filter(|b| b.period_multiple == 2)
        .map(|b| (b.origin, b.points.len()))
        .collect();
    assert_eq!(doubled.len(), 1, "{doubled:?}");
    assert!(r
        .branches
        .iter()
        .all(|b| b.origin.source != BranchSource::Isolated));
}

/// The primary branch alone over `range` with `points` (no doublings, search or sweeps).
fn primary_alone(range: (f64, f64), points: usize) -> SpeedResponse {
    let opts = ResponseOptions {
        range: SpeedRange::new(range.0, range.1).unwrap(),
        points,
        sweep_time_s: 0.0,
        samples_per_period: 256,
        harmonics: 2,
        max_period: 1,
        search_points: 0,
        shooting: ShootingOptions::default(),
    };
    speed_response(&seed_at(820.0), &opts).unwrap()
}

#[test]
fn a_sharp_resonance_costs_a_third_of_the_points_it_did() {
    // The seed's resonance near 888 rpm: the dynamic factor climbs from 3 to 13.6 within
    // 10 rpm. Arclength steps capped at twice the parameter's step took 418 points here (and
    // 1,000 of the 2,029 over 700-950 rpm); 126 now.
    let coarse = primary_alone((850.0, 900.0), 20);
    let n = coarse.primary().points.len();
    assert!(n < 200, "{n} points on the primary branch");
    let fine = primary_alone((850.0, 900.0), 40);
    let (a, b) = (coarse.dynamic_factor_peak, fine.dynamic_factor_peak);
    assert!((a - b).abs() < 2e-5 * b, "peak {a} against {b}");
}

#[test]
fn the_unstable_width_does_not_depend_on_the_steps() {
    // Two torus windows, about 4.6 and 7.1 rpm wide. Counting only segments between two
    // unstable points lost up to a step at each window's edges.
    let (a, b) = (
        primary_alone((820.0, 855.0), 20).unstable_rpm,
        primary_alone((820.0, 855.0), 40).unstable_rpm,
    );
    assert!(
        b > 10.0 && (a - b).abs() < 0.05 * b,
        "unstable {a} against {b} rpm"
    );
}

#[test]
fn the_response_is_the_same_on_one_thread_and_on_two() {
    // The searches, the sweeps and the doublings' shots run beside the primary branch: their
    // order of completion must not reach the result.
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| response((985.0, 1000.0), 2, 0.5))
    };
    let (one, two) = (on(1), on(2));
    assert!(one.branches.len() >= 2, "{} branches", one.branches.len());
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
}
