//! The Kriging loop's extensions against problems whose answers are known: a mixed-integer
//! optimum, a robust optimum that differs from the nominal one, a Pareto front in closed
//! form, and ask/tell with its state saved and read back giving the uninterrupted result.

use gearsweep::campbell::{ExcitationOrders, SpeedRange};
use gearsweep::model::{GearboxParams, MeshShape, ModelChoice, ParamKey, Preset};
use gearsweep::optimize::ego::{optimize_kriging, Ask, KrigingState};
use gearsweep::optimize::{
    Convexity, DesignVariable, DiscreteKind, DiscreteVariable, KrigingSettings, Level, LinearCost,
    Metric, OptimizeSpec, ResonanceAvoidance, Sample, Spread, SurrogateKind, Tolerance, Tolerances,
    Transform,
};
use gearsweep::util::sampling::latin_hypercube;

fn key(i: usize) -> ParamKey {
    ParamKey::ShaftStiffness(i)
}

fn value(p: &GearboxParams, i: usize) -> f64 {
    key(i).get(p).unwrap()
}

/// Free variables on the given ranges (their keys only carry the values), no resonance
/// constraint, no budget.
fn spec(ranges: &[(f64, f64)], budget: usize, batch: usize) -> OptimizeSpec {
    OptimizeSpec {
        metric: Metric::SignalRms,
        variables: ranges
            .iter()
            .enumerate()
            .map(|(i, (min, max))| DesignVariable {
                key: key(i + 1),
                min: *min,
                max: *max,
            })
            .collect(),
        discrete: Vec::new(),
        base: Preset::Seed.params(),
        costs: Vec::new(),
        tolerances: None,
        surrogate: SurrogateKind::Kriging,
        kriging: KrigingSettings {
            batch,
            max_evaluations: budget,
            ei_tolerance: 1e-9,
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

/// `n` Latin hypercube points of the spec's box (discrete coordinates snapped), valued by `f`.
fn start(spec: &OptimizeSpec, n: u64, f: &dyn Fn(&GearboxParams) -> f64) -> Vec<Sample> {
    (0..n)
        .map(|i| {
            let mut u: Vec<f64> = (0..spec.dimension())
                .map(|j| 2.0 * latin_hypercube(i, n, j as u64, 11) - 1.0)
                .collect();
            spec.snap(&mut u);
            Sample {
                y: f(&spec.design(&u)),
                u,
            }
        })
        .collect()
}

fn no_modes(_: &[f64]) -> Option<Vec<f64>> {
    Some(Vec::new())
}

/// f = (x - 0.2 n)^2 + 0.3 (n - 3.4)^2 + penalty(shape), x in [-1, 0.7], n in 0..=6 (a
/// listed-values axis), shape categorical with penalties 0.4 / 0 / 0.7. For each n the best
/// x is min(0.2 n, 0.7); n = 3, x = 0.6, rectangular gives 0.048, the global minimum
/// (n = 4: 0.01 + 0.108; the relaxed optimum n = 3.4 is not a level).
fn mixed(p: &GearboxParams) -> f64 {
    let (x, n) = (value(p, 1), value(p, 2));
    let penalty = match p.models.mesh_shape {
        MeshShape::Sinusoid => 0.4,
        MeshShape::Rectangular => 0.0,
        MeshShape::ContactLength => 0.7,
    };
    (x - 0.2 * n).powi(2) + 0.3 * (n - 3.4).powi(2) + penalty
}

#[test]
fn a_mixed_integer_optimum_is_found_on_its_levels() {
    let mut s = spec(&[(-1.0, 0.7)], 60, 3);
    s.discrete = vec![
        DiscreteVariable {
            name: "n".into(),
            keys: vec![key(2)],
            kind: DiscreteKind::Ordinal,
            levels: (0..=6).map(|n| Level::Values(vec![n as f64])).collect(),
        },
        DiscreteVariable {
            name: "mesh_shape".into(),
            keys: Vec::new(),
            kind: DiscreteKind::Categorical,
            levels: [
                MeshShape::Sinusoid,
                MeshShape::Rectangular,
                MeshShape::ContactLength,
            ]
            .map(|m| Level::Model(ModelChoice::MeshShape(m)))
            .to_vec(),
        },
    ];
    let samples = start(&s, 15, &mixed);
    let mut evaluate = |d: &[GearboxParams]| d.iter().map(|p| Some(mixed(p))).collect();
    let out = optimize_kriging(&s, samples, &no_modes, &mut evaluate, 3).unwrap();
    // Every proposal sits on the levels.
    for c in out.candidates() {
        for (j, d) in s.discrete.iter().enumerate() {
            let x = c.u[1 + j];
            assert_eq!(x, d.coordinate(d.level_of(x)), "off a level: {:?}", c.u);
        }
    }
    let best = out.best.unwrap();
    assert_eq!(
        best.levels,
        vec!["3".to_string(), "rectangular".to_string()]
    );
    assert!((best.values[0] - 0.6).abs() < 0.02, "{:?}", best.values);
    assert!((best.true_value.unwrap() - 0.048).abs() < 1e-3, "{best:?}");
}

/// A narrow deep valley at x = 2.5 and a wide shallow one at 1.5.
fn valleys(x: f64) -> f64 {
    let g = |c: f64, w: f64| (-(x - c).powi(2) / (2.0 * w * w)).exp();
    1.0 - 0.5 * g(1.5, 0.25) - 0.8 * g(2.5, 0.03)
}

#[test]
fn under_tolerances_the_wide_valley_beats_the_narrow_one() {
    let f = |p: &GearboxParams| valleys(value(p, 1));
    let nominal = spec(&[(1.0, 3.0)], 40, 2);
    let mut evaluate = |d: &[GearboxParams]| d.iter().map(|p| Some(f(p))).collect();
    let out = optimize_kriging(
        &nominal,
        start(&nominal, 12, &f),
        &no_modes,
        &mut evaluate,
        5,
    )
    .unwrap();
    let x_nominal = out.best.unwrap().values[0];
    assert!(
        (x_nominal - 2.5).abs() < 0.03,
        "nominal optimum {x_nominal}"
    );

    // 4 % normal scatter: 0.1 at 2.5, three times the narrow valley's width.
    let mut robust = spec(&[(1.0, 3.0)], 40, 2);
    robust.tolerances = Some(Tolerances {
        entries: vec![Tolerance {
            key: key(1),
            spread: Spread::Normal { sigma: 0.04 },
        }],
        samples: 64,
        quantile: 0.9,
        max_probability: None,
        confidence: 0.95,
        seed: 9,
    });
    let out =
        optimize_kriging(&robust, start(&robust, 12, &f), &no_modes, &mut evaluate, 5).unwrap();
    let best = out.best.unwrap();
    let x = best.values[0];
    assert!((1.3..1.6).contains(&x), "robust optimum {x}");
    // Hand check: at the wide centre f grows with |x - 1.5| and the narrow valley is far,
    // so the 90 % quantile is f at 1.5 (1 + 0.04 z_0.95): 1 - 0.5 exp(-0.0987^2 / 0.125).
    let hand = valleys(1.5 * (1.0 + 0.04 * 1.644_853_6));
    assert!((hand - 0.5377).abs() < 1e-3, "{hand}");
    let e = best.estimate.unwrap();
    assert!(
        e.value < hand + 0.02,
        "robust p90 {} vs {hand} at the centre",
        e.value
    );
    assert!(e.lower <= e.value && e.value <= e.upper, "{e:?}");
    // At the nominal optimum the quantile is far worse (most scatter leaves the valley).
    let t = robust.tolerances.as_ref().unwrap();
    let narrow: Vec<Option<f64>> = t
        .scenarios(&robust.design(&robust.scaled(&robust.design(&[0.5]))))
        .iter()
        .map(|p| Some(f(p)))
        .collect();
    assert!(t.quantile_of(&narrow).value > 0.9);
}

#[test]
fn the_front_of_a_metric_against_a_linear_cost_is_the_closed_form() {
    // f = (x1 - 2)^2 + x2^2 on [0, 2] x [-1, 1], cost c = x1: the front is f = (2 - c)^2.
    let f = |p: &GearboxParams| (value(p, 1) - 2.0).powi(2) + value(p, 2).powi(2);
    let mut s = spec(&[(0.0, 2.0), (-1.0, 1.0)], 80, 4);
    s.costs = vec![LinearCost {
        name: "x1".into(),
        terms: vec![(key(1), 1.0)],
    }];
    let mut evaluate = |d: &[GearboxParams]| d.iter().map(|p| Some(f(p))).collect();
    let out = optimize_kriging(&s, start(&s, 12, &f), &no_modes, &mut evaluate, 2).unwrap();
    let front = &out.front;
    assert!(front.len() >= 8, "{} points", front.len());
    // Every front point on or above the curve, and close to it.
    for p in front {
        let exact = (2.0 - p.cost).powi(2);
        let distance = (0..=20_000)
            .map(|k| {
                let c = 2.0 * k as f64 / 20_000.0;
                (p.cost - c).hypot(p.metric - (2.0 - c).powi(2))
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            p.metric >= exact - 1e-12 && distance < 0.03,
            "{p:?}: {distance}"
        );
    }
    // The area the front dominates below the reference (2, 4) against the curve's,
    // 8 - 8/3.
    let mut area = 0.0;
    for (k, p) in front.iter().enumerate() {
        let next = front.get(k + 1).map_or(2.0, |q| q.cost);
        area += (next - p.cost) * (4.0 - p.metric);
    }
    let exact_area = 8.0 - 8.0 / 3.0;
    assert!(
        area > 0.97 * exact_area && area <= exact_area,
        "{area} vs {exact_area}"
    );
    let costs: Vec<f64> = front.iter().map(|p| p.cost).collect();
    assert!(costs[0] < 0.3 && *costs.last().unwrap() > 1.9, "{costs:?}");
    let gap = costs.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap < 0.4, "largest gap {gap} in {costs:?}");
    // The knee of (2 - c)^2 normalised over [0, 2] is at c = 1.
    let knee = front.iter().find(|p| p.knee).unwrap();
    assert!((knee.cost - 1.0).abs() < 0.3, "{knee:?}");
    assert_eq!(out.best.unwrap().u, knee.u);
}

#[test]
fn ask_and_tell_through_saved_state_give_the_uninterrupted_result() {
    let f = |p: &GearboxParams| valleys(value(p, 1)) + 0.1 * value(p, 2).powi(2);
    let s = spec(&[(1.0, 3.0), (-1.0, 1.0)], 24, 3);
    let samples = start(&s, 12, &f);
    let mut evaluate = |d: &[GearboxParams]| d.iter().map(|p| Some(f(p))).collect::<Vec<_>>();
    let whole = optimize_kriging(&s, samples.clone(), &no_modes, &mut evaluate, 4).unwrap();

    let mut state = KrigingState::start(&s, samples, &no_modes, 4).unwrap();
    let mut rounds = 0;
    loop {
        // A kill after asking: the state read back asks the same points again.
        let asked = state.ask(&s, &no_modes).unwrap();
        let text = serde_json::to_string(&state).unwrap();
        state = serde_json::from_str(&text).unwrap();
        assert_eq!(state.ask(&s, &no_modes).unwrap(), asked);
        let Ask::Evaluate(points) = asked else { break };
        let values = evaluate(&KrigingState::designs(&s, &points));
        state.tell(&s, &values).unwrap();
        let text = serde_json::to_string(&state).unwrap();
        state = serde_json::from_str(&text).unwrap();
        rounds += 1;
    }
    assert!(rounds >= 3);
    let stepped = state.outcome(&s, &no_modes);
    assert_eq!(stepped.candidates(), whole.candidates());
    assert_eq!(stepped.best, whole.best);
    assert_eq!(stepped.evaluations, whole.evaluations);
    // Telling twice, or the wrong count, is refused.
    assert!(state.tell(&s, &[Some(1.0)]).is_err());
}

/// A record with every value that JSON has no number for reads back exactly (the robust
/// start's NaN mean was written as null, and no saved state could be read again).
#[test]
fn a_saved_round_without_a_fit_reads_back() {
    use gearsweep::optimize::ego::{Proposal, RoundRecord};
    let proposal = Proposal {
        u: vec![0.5, -1.0],
        natural_hz: vec![12.0, f64::NAN],
        mean: f64::NAN,
        cap: Some(f64::INFINITY),
        feasible: false,
        violation: None,
        truth: Some(f64::NEG_INFINITY),
        estimate: None,
    };
    let round = RoundRecord {
        round: 0,
        fit: None,
        theta_estimated: false,
        best_before: f64::NAN,
        max_expected_improvement: f64::NAN,
        feasible_candidates: 0,
        proposals: vec![proposal],
    };
    let text = serde_json::to_string(&round).unwrap();
    assert!(
        !text.contains("null,") || text.contains("\"fit\":null"),
        "{text}"
    );
    let back: RoundRecord = serde_json::from_str(&text).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
    assert!(back.best_before.is_nan() && back.proposals[0].mean.is_nan());
    assert!(back.proposals[0].natural_hz[1].is_nan());
    assert_eq!(back.proposals[0].cap, Some(f64::INFINITY));
    assert_eq!(back.proposals[0].truth, Some(f64::NEG_INFINITY));
}
