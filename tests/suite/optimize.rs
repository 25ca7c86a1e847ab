//! Surrogates, QPs, resonance bands and the closed loop against answers known independently.

use nalgebra::{DMatrix, DVector};

use gearsweep::campbell::{resonance_free_bands, resonance_margin, Excitation, SpeedRange};
use gearsweep::model::FrequencyKind;
use gearsweep::optimize::qp::{QpError, QuadraticProgram};
use gearsweep::optimize::search::{search, ResonanceFree};
use gearsweep::optimize::surrogate::{fit_quadratic, fit_quality, Convexity, FitError, Quadratic};
use gearsweep::optimize::{optimize, Sample};
use gearsweep::simulation::{simulate, SimulationOptions};
use gearsweep::study::parse_study;
use gearsweep::variant_run::{run_params, run_variant};

/// A scattered, reproducible design of n points in [-1, 1]^d.
fn points(n: usize, d: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            (0..d)
                .map(|j| {
                    let x =
                        gearsweep::util::sampling::latin_hypercube(i as u64, n as u64, j as u64, 9);
                    2.0 * x - 1.0
                })
                .collect()
        })
        .collect()
}

fn known(d: usize, hessian: Vec<Vec<f64>>) -> Quadratic {
    Quadratic {
        c0: 1.25,
        gradient: (0..d).map(|j| 0.3 - 0.2 * j as f64).collect(),
        hessian,
    }
}

#[test]
fn the_fit_recovers_a_known_quadratic() {
    // Convex and diagonally dominant, so both fits must return it.
    let q = known(
        3,
        vec![
            vec![2.0, 0.5, -0.3],
            vec![0.5, 1.5, 0.4],
            vec![-0.3, 0.4, 1.0],
        ],
    );
    let u = points(60, 3);
    let y: Vec<f64> = u.iter().map(|x| q.eval(x)).collect();
    for convexity in [Convexity::Free, Convexity::DiagonalDominance] {
        let f = fit_quadratic(&u, &y, convexity).unwrap();
        assert!((f.c0 - q.c0).abs() < 1e-6, "{convexity:?}: c0 {}", f.c0);
        for j in 0..3 {
            assert!(
                (f.gradient[j] - q.gradient[j]).abs() < 1e-6,
                "{convexity:?}"
            );
            for k in 0..3 {
                assert!(
                    (f.hessian[j][k] - q.hessian[j][k]).abs() < 1e-6,
                    "{convexity:?}: H[{j}][{k}] = {} vs {}",
                    f.hessian[j][k],
                    q.hessian[j][k]
                );
            }
        }
        let quality = fit_quality(&f, &u, &y, convexity, 5, 3).unwrap();
        assert!(
            quality.r_squared > 1.0 - 1e-10 && quality.cv_rmse < 1e-6,
            "{quality:?}"
        );
    }
}

#[test]
fn diagonal_dominance_makes_a_saddle_convex_and_free_keeps_it() {
    let q = known(2, vec![vec![1.0, 0.0], vec![0.0, -1.0]]);
    let u = points(40, 2);
    let y: Vec<f64> = u.iter().map(|x| q.eval(x)).collect();
    let free = fit_quadratic(&u, &y, Convexity::Free).unwrap();
    assert!((free.hessian[1][1] + 1.0).abs() < 1e-6, "{free:?}");
    assert!(free.min_curvature().unwrap() < -0.99);
    let dd = fit_quadratic(&u, &y, Convexity::DiagonalDominance).unwrap();
    for i in 0..2 {
        let off: f64 = (0..2)
            .filter(|&j| j != i)
            .map(|j| dd.hessian[i][j].abs())
            .sum();
        assert!(dd.hessian[i][i] >= off - 1e-8, "{dd:?}");
    }
    assert!(dd.min_curvature().unwrap() >= -1e-8);
    // The constrained fit is worse on this data, as it must be.
    let (r2_free, _) = gearsweep::optimize::surrogate::goodness(&free, &u, &y);
    let (r2_dd, _) = gearsweep::optimize::surrogate::goodness(&dd, &u, &y);
    assert!(r2_free > 1.0 - 1e-10 && r2_dd < 0.99, "{r2_free} {r2_dd}");
}

#[test]
fn too_few_or_degenerate_points_are_refused() {
    let u = points(5, 2);
    let y = vec![1.0; 5];
    assert!(matches!(
        fit_quadratic(&u, &y, Convexity::Free),
        Err(FitError::TooFewPoints { needed: 6, .. })
    ));
    // Many points, all on the line u1 = u0: u0^2, u0 u1 and u1^2 cannot be told apart.
    let line: Vec<Vec<f64>> = (0..30).map(|i| vec![i as f64 / 15.0 - 1.0; 2]).collect();
    let y: Vec<f64> = line.iter().map(|x| x[0]).collect();
    assert!(matches!(
        fit_quadratic(&line, &y, Convexity::Free),
        Err(FitError::Degenerate {
            rank: 3,
            needed: 6,
            ..
        })
    ));
}

#[test]
fn the_qp_finds_a_known_constrained_optimum() {
    // min (x-2)^2 + (y-1)^2 s.t. x + y <= 1, x >= 0.5: the projection of (2, 1) onto the
    // half-plane is (1, 0); then x = 0.5 is inactive.
    let mut qp = QuadraticProgram::new(
        DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 2.0]),
        DVector::from_row_slice(&[-4.0, -2.0]),
    );
    qp.push_le(&[1.0, 1.0], 1.0);
    qp.push_le(&[-1.0, 0.0], -0.5);
    let s = qp.solve().unwrap();
    assert!((s.x[0] - 1.0).abs() < 1e-6 && s.x[1].abs() < 1e-6, "{s:?}");
    // 1/2 x'Px + q'x at (1, 0) = 1 - 4 = -3.
    assert!((s.objective + 3.0).abs() < 1e-6);
    // Tightening x >= 1.5 moves it to (1.5, -0.5).
    qp.push_le(&[-1.0, 0.0], -1.5);
    let s = qp.solve().unwrap();
    assert!(
        (s.x[0] - 1.5).abs() < 1e-6 && (s.x[1] + 0.5).abs() < 1e-6,
        "{s:?}"
    );
    // x >= 1.5 and x <= 1 cannot both hold.
    qp.push_le(&[1.0, 0.0], 1.0);
    assert_eq!(qp.solve().unwrap_err(), QpError::Infeasible);
}

/// Mesh harmonics 1..=h of two meshes with these Hz/rpm slopes.
fn mesh_rays(slopes: [f64; 2], h: u32) -> Vec<Excitation> {
    slopes
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            (1..=h).map(move |k| Excitation {
                order: format!("{k}f_m{}", i + 1),
                kind: FrequencyKind::Mesh,
                hz_per_rpm: f64::from(k) * s,
            })
        })
        .collect()
}

#[test]
fn bands_are_exactly_the_points_with_enough_margin() {
    let rays = mesh_rays([0.5, 0.3], 3);
    let range = SpeedRange::new(800.0, 900.0).unwrap();
    let margin = 0.05;
    let bands = resonance_free_bands(&rays, range, margin, 2000.0);
    // By hand: f_m2 [240, 270], f_m1 [400, 450], 2f_m2 [480, 540], 3f_m2 [720, 810],
    // 2f_m1 [800, 900], 3f_m1 [1200, 1350], each widened by 5 %.
    let expected = [
        [0.0, 228.0],
        [283.5, 380.0],
        [567.0, 684.0],
        [945.0, 1140.0],
        [1417.5, 2000.0],
    ];
    assert_eq!(bands.len(), expected.len(), "{bands:?}");
    for (b, e) in bands.iter().zip(expected) {
        assert!(
            (b[0] - e[0]).abs() < 1e-9 && (b[1] - e[1]).abs() < 1e-9,
            "{b:?} vs {e:?}"
        );
    }
    // And the margin function agrees point by point.
    for k in 1..2000 {
        let f = k as f64;
        let m = resonance_margin(&[f], &rays, range).margin;
        let inside = bands.iter().any(|[lo, hi]| f >= *lo && f <= *hi);
        if (m - margin).abs() > 1e-9 {
            assert_eq!(m > margin, inside, "f = {f}: margin {m}");
        }
    }
}

#[test]
fn the_search_picks_the_better_side_of_a_forbidden_band() {
    // One variable; "frequency" 100 + 50 u; band (90, 120) forbidden; surrogate u^2.
    // Either side: u = -0.2 (f = 90, value 0.04) or u = 0.4 (f = 120, value 0.16).
    let q = Quadratic {
        c0: 0.0,
        gradient: vec![0.0],
        hessian: vec![vec![2.0]],
    };
    let freq = |u: &[f64]| Some(vec![100.0 + 50.0 * u[0]]);
    let bands = [[0.0, 90.0], [120.0, 1000.0]];
    let free = ResonanceFree {
        bands: &bands,
        critical: &[true],
    };
    let out = search(&q, &[-1.0], &[1.0], &[], &free, &[], &freq).unwrap();
    assert_eq!(out.pieces, 2);
    assert_eq!(out.candidates.len(), 2);
    let best = &out.candidates[0];
    assert!((best.u[0] + 0.2).abs() < 1e-6, "{best:?}");
    assert!((out.candidates[1].u[0] - 0.4).abs() < 1e-6);
    // A linear budget u <= -0.5 leaves only the lower side, at its bound.
    let out = search(&q, &[-1.0], &[1.0], &[(vec![1.0], -0.5)], &free, &[], &freq).unwrap();
    assert_eq!(out.candidates.len(), 1);
    assert!((out.candidates[0].u[0] + 0.5).abs() < 1e-6);
    // A mode that is not critical is free: the unconstrained minimum u = 0 (f = 100, inside
    // the forbidden band) is the one candidate.
    let free = ResonanceFree {
        bands: &bands,
        critical: &[false],
    };
    let out = search(&q, &[-1.0], &[1.0], &[], &free, &[], &freq).unwrap();
    assert_eq!(out.pieces, 1);
    assert_eq!(out.candidates[0].band_of_mode, vec![None]);
    assert!(out.candidates[0].u[0].abs() < 1e-6, "{:?}", out.candidates);
}

/// The seed gearbox's shaft and mesh stiffnesses, optimized end to end with a small budget.
const SEED_STUDY: &str = r#"
[study]
name = "seed-optimize"
seed = 5

[[axis]]
key = "shaft1.stiffness"
from = 4.1e3
to = 16.4e3

[[axis]]
key = "shaft2.stiffness"
from = 19.95e3
to = 79.8e3

[[axis]]
key = "shaft3.stiffness"
from = 6.3e3
to = 25.2e3

[[axis]]
key = "mesh.stiffness"
from = 2.31e6
to = 9.24e6

[sampling]
method = "lhs"
samples = 120

[analysis]
steady_state = "periodic"
speed_range_rpm = [780.0, 860.0]

[optimize]
metric = "dynamic_factor_max"
surrogate = "quadratic"
resonance_margin = 0.05
harmonics = 3
tolerance = 0.05
max_rounds = 5
refine_samples = 30
"#;

#[test]
fn the_seed_optimum_clears_the_resonances_and_its_prediction_holds() {
    let study = parse_study(SEED_STUDY).unwrap();
    let spec = study.optimize.clone().unwrap();
    let samples: Vec<Sample> = (0..study.variant_count())
        .map(|i| (study.variant(i).params, run_variant(&study, i).row))
        .filter(|(_, r)| r.status == gearsweep::row::RowStatus::OK && r.stable == Some(true))
        .map(|(p, r)| Sample {
            u: spec.scaled(&p),
            y: spec.metric.of_row(&r),
        })
        .collect();
    assert!(samples.len() > 100);
    let base = study.base.clone();
    let freq = |u: &[f64]| {
        let g = spec.params_at(&base, u).validate().ok()?;
        gearsweep::modal::analyse(&g)
            .ok()
            .map(|m| m.natural_frequencies_hz())
    };
    let mut evaluate = |designs: &[gearsweep::model::GearboxParams]| -> Vec<Option<f64>> {
        designs
            .iter()
            .map(|p| {
                let r = run_params(&study, 0, gearsweep::study::VariantId::of(p), p).row;
                (r.status == gearsweep::row::RowStatus::OK).then(|| spec.metric.of_row(&r))
            })
            .collect()
    };
    let out = optimize(&spec, samples, &freq, &mut evaluate, 1).unwrap();
    assert!(out.converged, "{:#?}", out.rounds);
    let best = out.best.unwrap();

    // Larger resonance margin than the seed's own stiffnesses (which sit on 2f_m2).
    let seed_modes = gearsweep::modal::analyse(&base.validate().unwrap()).unwrap();
    let seed_margin = spec
        .resonance
        .margin_of(&seed_modes.natural_frequencies_hz());
    // Which modes are held to the margin follows analysis.critical_energy: every mode at 0,
    // none at 1 (no mode holds all its strain energy in the meshes).
    let with_energy = |e: &str| {
        let text = SEED_STUDY.replace(
            "[analysis]\n",
            &format!("[analysis]\ncritical_energy = {e}\n"),
        );
        parse_study(&text)
            .unwrap()
            .optimize
            .unwrap()
            .resonance
            .critical_modes
    };
    assert_eq!(with_energy("0.0"), vec![true; 5]);
    assert_eq!(with_energy("1.0"), vec![false; 5]);
    assert!(
        best.margin.margin >= spec.resonance.margin - 1e-9
            && best.margin.margin > seed_margin.margin,
        "{:?} vs seed {:?}",
        best.margin,
        seed_margin
    );

    // The true dynamic factor, from an independent long time integration (not the shooting
    // the loop used), matches the prediction within 10 %.
    let g = spec.params_at(&base, &best.u).validate().unwrap();
    let settings = SimulationOptions {
        t_end: 6.0,
        ..Default::default()
    }
    .validate()
    .unwrap();
    let r = simulate(&g, &settings).unwrap();
    let df = r.metrics.unwrap().dynamic_factor;
    let true_df = df[0].max(df[1]);
    assert!(
        (best.predicted - true_df).abs() < 0.1 * true_df,
        "predicted {} vs integrated {true_df}",
        best.predicted
    );
    // And the design is better than the seed's.
    let seed_df = simulate(&base.validate().unwrap(), &settings)
        .unwrap()
        .metrics
        .unwrap()
        .dynamic_factor;
    assert!(
        true_df < seed_df[0].max(seed_df[1]),
        "{true_df} vs seed {seed_df:?}"
    );
    eprintln!(
        "seed-optimize: {} rounds, {} evaluations; DF predicted {:.4}, integrated {true_df:.4}, seed {:.4}; margin {:.4} vs seed {:.4}",
        out.rounds.len(),
        out.evaluations,
        best.predicted,
        seed_df[0].max(seed_df[1]),
        best.margin.margin,
        seed_margin.margin
    );
}
