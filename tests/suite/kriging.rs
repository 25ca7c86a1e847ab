//! The Kriging path against problems whose answers are known: a global optimum beside a
//! decoy local one, and the surrogate's own fit and expected improvement.

use gearsweep::campbell::{ExcitationOrders, SpeedRange};
use gearsweep::model::{GearboxParams, ParamKey};
use gearsweep::optimize::kriging::{expected_improvement, Kriging};
use gearsweep::optimize::{
    optimize, Convexity, DesignVariable, KrigingSettings, Metric, OptimizeSpec, ResonanceAvoidance,
    Sample, StopReason, SurrogateKind, Transform,
};
use gearsweep::util::sampling::latin_hypercube;

/// A wide, shallow valley at a = (-0.5, -0.5) (value about 0.45: the decoy) and a narrow,
/// deep one at b = (0.6, 0.6) (about 0.07: the global minimum).
fn decoy(u: &[f64]) -> f64 {
    let d2 = |c: [f64; 2]| (u[0] - c[0]).powi(2) + (u[1] - c[1]).powi(2);
    1.0 - 0.6 * (-d2([-0.5, -0.5]) / 0.3).exp() - 1.0 * (-d2([0.6, 0.6]) / 0.02).exp()
        + 0.1 * (u[0] * u[0] + u[1] * u[1])
}

/// Two free variables on [-1, 1] (their keys only name the columns), no resonance
/// constraint (no excitation), no budget.
fn spec(surrogate: SurrogateKind) -> OptimizeSpec {
    let variable = |i| DesignVariable {
        key: ParamKey::ShaftStiffness(i),
        min: -1.0,
        max: 1.0,
    };
    OptimizeSpec {
        metric: Metric::SignalRms,
        variables: vec![variable(1), variable(2)],
        discrete: Vec::new(),
        base: gearsweep::model::Preset::Seed.params(),
        costs: Vec::new(),
        tolerances: None,
        surrogate,
        kriging: KrigingSettings {
            batch: 3,
            max_evaluations: 60,
            ei_tolerance: 1e-6,
        },
        convexity: Convexity::DiagonalDominance,
        transform: Transform::None,
        folds: 5,
        resonance: ResonanceAvoidance {
            criterion: gearsweep::optimize::ResonanceCriterion::ResonanceMargin,
            range: SpeedRange::at(800.0).unwrap(),
            orders: ExcitationOrders::mesh(1),
            excitations: Vec::new(),
            margin: 0.05,
            critical_energy: 0.1,
            critical_modes: Vec::new(),
        },
        constraints: Vec::new(),
        candidates: 3,
        tolerance: 0.02,
        max_rounds: 6,
        refine_samples: 10,
        shrink: 0.5,
    }
}

/// The true model of the decoy problem (the two keys hold the scaled point itself).
fn run_decoy(designs: &[GearboxParams]) -> Vec<Option<f64>> {
    let at = |p: &GearboxParams, i| ParamKey::ShaftStiffness(i).get(p).unwrap();
    designs
        .iter()
        .map(|p| Some(decoy(&[at(p, 1), at(p, 2)])))
        .collect()
}

/// 20 Latin hypercube points and their values.
fn start() -> Vec<Sample> {
    (0..20)
        .map(|i| {
            let u: Vec<f64> = (0..2)
                .map(|j| 2.0 * latin_hypercube(i, 20, j, 3) - 1.0)
                .collect();
            Sample { y: decoy(&u), u }
        })
        .collect()
}

/// Kriging finds the narrow valley from 11 of the 12 loop seeds 1-12 (seed 6 stops in the
/// wide one: no candidate there ever looked promising to the fitted model, EI's known blind
/// spot for a needle); seed 7 is one of the 11.
#[test]
fn kriging_finds_the_narrow_global_minimum_the_quadratic_path_misses() {
    let freq = |_: &[f64]| Some(Vec::new());
    let mut count = 0;
    let mut evaluate = |pts: &[GearboxParams]| -> Vec<Option<f64>> {
        count += pts.len();
        run_decoy(pts)
    };
    let global = optimize(
        &spec(SurrogateKind::Kriging),
        start(),
        &freq,
        &mut evaluate,
        7,
    )
    .unwrap();
    let best = global.best.unwrap();
    assert!(count <= 60, "{count} evaluations");
    assert!(
        (best.u[0] - 0.6).abs() < 0.05 && (best.u[1] - 0.6).abs() < 0.05,
        "Kriging's best {:?} = {:?}",
        best.u,
        best.true_value
    );
    assert!(best.true_value.unwrap() < 0.1);
    assert!(global.stop.is_some());
    let mut evaluate = run_decoy;
    let local = optimize(
        &spec(SurrogateKind::Quadratic),
        start(),
        &freq,
        &mut evaluate,
        7,
    )
    .unwrap();
    let q = local.best.unwrap();
    assert!(
        q.true_value.unwrap() > 0.3,
        "the quadratic path stays in the wide valley: {:?} = {:?}",
        q.u,
        q.true_value
    );
}

#[test]
fn kriging_interpolates_and_its_expected_improvement_is_the_closed_form() {
    // A smooth function on 12 points: the fit passes through them (to the nugget), with
    // next to no variance there.
    let u: Vec<Vec<f64>> = (0..12)
        .map(|i| vec![-1.0 + 2.0 * i as f64 / 11.0])
        .collect();
    let z: Vec<f64> = u.iter().map(|x| (3.0 * x[0]).sin()).collect();
    let k = Kriging::fit(&u, &z, None).unwrap();
    for ((m, s), zi) in k.predict(&u).into_iter().zip(&z) {
        assert!((m - zi).abs() < 1e-5 && s < 1e-3, "{m} vs {zi}, sd {s}");
    }
    let (m, _) = k.predict(&[vec![0.05]])[0];
    assert!((m - 0.15f64.sin()).abs() < 1e-2, "{m}");
    let q = k.quality(&u, &z, 4);
    assert!(q.q2 > 0.95, "{q:?}");
    // EI: (best - m) Phi(t) + s phi(t); at t = 0 it is s / sqrt(2 pi); with no
    // uncertainty it is the plain improvement.
    let e = expected_improvement(1.0, 1.0, 0.5);
    assert!((e - 0.5 / (2.0 * std::f64::consts::PI).sqrt()).abs() < 1e-12);
    assert_eq!(expected_improvement(1.0, 0.4, 0.0), 0.6);
    assert_eq!(expected_improvement(1.0, 1.4, 0.0), 0.0);
    // t = 1: gain Phi(1) + s phi(1) with Phi(1) = 0.841344746, phi(1) = 0.241970725.
    let e = expected_improvement(2.0, 1.0, 1.0);
    assert!((e - (0.841_344_746 + 0.241_970_725)).abs() < 1e-8, "{e}");
    let _ = StopReason::Budget;
}

#[test]
fn the_kriging_settings_are_validated_naming_their_keys() {
    let study = |extra: &str| {
        format!(
            "[study]\nname = \"k\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 6e3\nto = 10e3\n\
             [sampling]\nmethod = \"lhs\"\nsamples = 10\n[optimize]\n{extra}"
        )
    };
    let spec = gearsweep::study::parse_study(&study("surrogate = \"kriging\"\nbatch = 2\n"))
        .unwrap()
        .optimize
        .unwrap();
    assert_eq!(spec.surrogate, SurrogateKind::Kriging);
    assert_eq!(spec.kriging.batch, 2);
    assert_eq!(
        spec.kriging.max_evaluations,
        KrigingSettings::default().max_evaluations
    );
    for (extra, key) in [
        ("surrogate = \"gp\"\n", "optimize.surrogate"),
        ("batch = 0\n", "optimize.batch"),
        ("ei_tolerance = 2.0\n", "optimize.ei_tolerance"),
    ] {
        let e = gearsweep::study::parse_study(&study(extra)).unwrap_err();
        assert_eq!(e.key, key, "{e}");
    }
    let e = gearsweep::study::parse_study(&study("surrogate = \"gp\"\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("kriging") && e.contains("quadratic"), "{e}");
}

#[test]
fn a_metric_without_a_logarithm_is_refused_not_dropped() {
    let mut s = spec(SurrogateKind::Kriging);
    s.transform = Transform::Log;
    let mut samples = start();
    samples[3].y = -0.5;
    let freq = |_: &[f64]| Some(Vec::new());
    let mut evaluate = run_decoy;
    let e = optimize(&s, samples, &freq, &mut evaluate, 1).unwrap_err();
    assert!(
        e.to_string().contains("-0.5") && e.to_string().contains("transform"),
        "{e}"
    );
}
