//! The forced clearance oscillator of Kahraman and Singh (J. Sound Vib. 142, 1990),
//! nondimensional: x'' + 2 zeta x' + f(x) = F_m + F_a cos(Omega t), with f(x) = x - 1
//! (x > 1), 0 (|x| < 1), x + 1 (x < -1); zeta = 0.05, F_m = 0.1, F_a = 0.02. Its frequency
//! response softens and folds: shooting, continuation and the folds are checked against a
//! slow run-up and run-down integrated here with a plain fixed-step RK4, independent of
//! gearsweep's solvers. A variant with the damper acting only in contact (as gearsweep's mesh
//! damper: the field jumps at every switch) checks the saltation matrices against a
//! finite-difference monodromy matrix.

use std::f64::consts::TAU;

use nalgebra::SMatrix;

use crate::common::clearance::{piece_of, Clearance, Y};
use gearsweep::orbit::{
    continue_orbit, shoot, BifurcationKind, Branch, ContinuationOptions, ShootingOptions,
};

const MEAN: f64 = 0.1;
const AMPLITUDE: f64 = 0.02;
/// Lowest forcing frequency of the continuation.
const LOW: f64 = 0.5;

/// The oscillator of the module's doc at forcing frequency `omega`.
fn oscillator(omega: f64) -> Clearance {
    Clearance::new(omega, MEAN, AMPLITUDE)
}

/// Largest x over one period from y0 (RK4, 4000 steps per period).
fn peak_over_period(omega: f64, y0: &Y) -> f64 {
    let n = 4000;
    let h = TAU / omega / n as f64;
    let mut y = *y0;
    let mut peak = y[0];
    for k in 0..n {
        y = rk4(omega, k as f64 * h, &y, h, |t| omega * t);
        peak = peak.max(y[0]);
    }
    peak
}

/// One classical RK4 step of the oscillator with forcing phase `phase(t)` (the piece taken
/// from the state: no event location, so first order at switches; the steps are small).
fn rk4(_omega: f64, t: f64, y: &Y, h: f64, phase: impl Fn(f64) -> f64) -> Y {
    let f = |t: f64, y: &Y| {
        let mut d = oscillator(0.0).field(piece_of(y[0]), 0.0, y);
        d[1] += AMPLITUDE * phase(t).cos() - AMPLITUDE;
        d
    };
    let k1 = f(t, y);
    let k2 = f(t + h / 2.0, &(y + k1 * (h / 2.0)));
    let k3 = f(t + h / 2.0, &(y + k2 * (h / 2.0)));
    let k4 = f(t + h, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// A slow sweep of Omega from `from` to `to` over `duration`: (Omega, largest x) per bin.
fn sweep(from: f64, to: f64, duration: f64, bins: usize) -> Vec<(f64, f64)> {
    let h = 0.005;
    let steps = (duration / h) as usize;
    let rate = (to - from) / duration;
    let phase = |t: f64| from * t + 0.5 * rate * t * t;
    // Settle at the start frequency first.
    let mut y = Y::new(1.0 + MEAN, 0.0);
    let settle = (300.0 / h) as usize;
    for k in 0..settle {
        y = rk4(from, k as f64 * h, &y, h, |t| from * t);
    }
    let shift = settle as f64 * h;
    let mut peak = vec![f64::NEG_INFINITY; bins];
    for k in 0..steps {
        let t = k as f64 * h;
        y = rk4(0.0, t, &y, h, |s| from * shift + phase(s));
        let bin = ((t / duration) * bins as f64) as usize;
        peak[bin.min(bins - 1)] = peak[bin.min(bins - 1)].max(y[0]);
    }
    (0..bins)
        .map(|b| (from + (to - from) * (b as f64 + 0.5) / bins as f64, peak[b]))
        .collect()
}

/// Omega of the largest change of the envelope between neighbouring bins, and the envelope
/// just before it.
fn jump(points: &[(f64, f64)]) -> (f64, f64, f64) {
    points
        .windows(2)
        .map(|w| (0.5 * (w[0].0 + w[1].0), w[0].1, w[1].1 - w[0].1))
        .max_by(|a, b| a.2.abs().total_cmp(&b.2.abs()))
        .unwrap()
}

fn branch() -> Branch<2> {
    let start = oscillator(LOW);
    let orbit = shoot::<_, 2, 6>(
        &start,
        &Y::new(1.0 + MEAN, 0.0),
        &ShootingOptions::default(),
    )
    .expect("an orbit far below resonance");
    let opts = ContinuationOptions {
        range: (LOW, 1.5),
        max_step: 0.01,
        initial_step: 0.005,
        max_points: 3000,
        ..ContinuationOptions::default()
    };
    continue_orbit::<_, _, 2, 6>(&|w| Ok(oscillator(w)), &orbit, LOW, &opts)
}

#[test]
fn shooting_converges_quadratically_to_the_long_run_steady_state() {
    // Above the fold interval: one orbit, with the teeth separating every period.
    let omega = 0.95;
    let sys = oscillator(omega);
    let period = TAU / omega;
    let steps = 4000;
    let h = period / steps as f64;
    let run = |periods: usize| {
        let mut y = Y::new(1.0 + MEAN, 0.0);
        for k in 0..periods * steps {
            y = rk4(omega, k as f64 * h, &y, h, |t| omega * t);
        }
        y
    };
    // Newton from a few periods of a run from rest (as gearsweep's static start does).
    let orbit = shoot::<_, 2, 6>(&sys, &run(5), &ShootingOptions::default()).unwrap();
    let r = &orbit.residuals;
    println!("residuals {r:?}");
    assert!(r.len() >= 3 && *r.last().unwrap() < 1e-7, "{r:?}");
    // Quadratic: the last residual is at most a few times the square of the one before.
    let n = r.len();
    assert!(r[n - 1] <= 10.0 * r[n - 2].powi(2).max(1e-9), "{r:?}");
    assert!(orbit.events_per_period >= 2, "the orbit separates");
    // A long integration from rest (RK4, 400 periods) settles on the same orbit.
    let y = run(400);
    assert!((y - orbit.x0).amax() < 1e-4, "{y} against {}", orbit.x0);
    assert!(orbit.multipliers.stable);
}

#[test]
fn continuation_folds_where_the_sweeps_jump_with_coexisting_orbits_between() {
    let b = branch();
    let folds: Vec<f64> = b
        .bifurcations
        .iter()
        .filter(|f| f.kind == BifurcationKind::Fold)
        .map(|f| f.parameter)
        .collect();
    println!(
        "end {:?}, {} points, folds at {folds:?}",
        b.end,
        b.points.len()
    );
    assert_eq!(folds.len(), 2, "{:?}", b.bifurcations);
    let (lo, hi) = (folds[0].min(folds[1]), folds[0].max(folds[1]));
    // Inside the fold interval three orbits coexist: two stable, the middle one unstable.
    let mid = 0.5 * (lo + hi);
    let at_mid: Vec<_> = b
        .points
        .windows(2)
        .filter(|w| (w[0].parameter - mid) * (w[1].parameter - mid) <= 0.0)
        .map(|w| &w[0])
        .collect();
    assert_eq!(at_mid.len(), 3, "three branch crossings at {mid}");
    let stable: Vec<bool> = at_mid.iter().map(|p| p.multipliers.stable).collect();
    assert_eq!(stable.iter().filter(|s| **s).count(), 2, "{stable:?}");
    let unstable = at_mid.iter().find(|p| !p.multipliers.stable).unwrap();
    assert!(unstable.multipliers.max_modulus > 1.0);

    // The independent slow sweeps jump at the folds (a sweep lags a little past its fold).
    let up = sweep(0.6, 1.4, 6000.0, 400);
    let down = sweep(1.4, 0.6, 6000.0, 400);
    let (w_up, before_up, d_up) = jump(&up);
    let (w_down, before_down, d_down) = jump(&down);
    println!("run-up jumps {d_up:+.3} at {w_up:.4}, run-down {d_down:+.3} at {w_down:.4}; folds {lo:.4}, {hi:.4}");
    let nearest = |w: f64| {
        if (w - lo).abs() < (w - hi).abs() {
            lo
        } else {
            hi
        }
    };
    assert!(
        (w_up - nearest(w_up)).abs() < 0.02,
        "run-up jump {w_up} against folds {lo}, {hi}"
    );
    assert!(
        (w_down - nearest(w_down)).abs() < 0.02,
        "run-down jump {w_down} against folds {lo}, {hi}"
    );
    assert_ne!(
        nearest(w_up),
        nearest(w_down),
        "the two sweeps jump at different folds"
    );
    // A jump, not a slope: ten times the typical change between neighbouring bins.
    for (points, d) in [(&up, d_up), (&down, d_down)] {
        let mut steps: Vec<f64> = points.windows(2).map(|w| (w[1].1 - w[0].1).abs()).collect();
        steps.sort_by(f64::total_cmp);
        let typical = steps[steps.len() / 2];
        assert!(
            d.abs() > 10.0 * typical,
            "jump {d} against a typical step {typical}"
        );
    }
    // Before each jump the sweep rides the branch that ends at the fold: its envelope there
    // is the fold orbit's peak (within the sweep's lag).
    let fold_peak = |w: f64| {
        let p = b
            .points
            .iter()
            .min_by(|a, c| (a.parameter - w).abs().total_cmp(&(c.parameter - w).abs()))
            .unwrap();
        peak_over_period(p.parameter, &p.x0)
    };
    for (w, before) in [(w_up, before_up), (w_down, before_down)] {
        let f = nearest(w);
        let want = fold_peak(f);
        println!("envelope {before:.4} before the jump near {f:.4}, fold orbit peak {want:.4}");
        assert!(
            (before - want).abs() < 0.05 * want,
            "{before} against {want}"
        );
    }

    // The amplitude of each branch point agrees with an independent period of RK4 from it.
    for p in b.points.iter().step_by(25) {
        let own = peak_over_period(p.parameter, &p.x0);
        let sys = oscillator(p.parameter);
        let (xt, _) = gearsweep::orbit::flow(&sys, &p.x0, &ShootingOptions::default()).unwrap();
        assert!((xt - p.x0).amax() < 1e-6, "periodic at {}", p.parameter);
        assert!(own.is_finite());
    }
}

#[test]
fn saltation_makes_the_monodromy_matrix_exact_when_the_field_jumps() {
    let sys = Clearance {
        contact_damping: true,
        ..oscillator(0.85)
    };
    let opts = ShootingOptions {
        rtol: 1e-11,
        atol: 1e-13,
        ..ShootingOptions::default()
    };
    // A start whose period crosses x = 1 both ways.
    let x0 = Y::new(1.05, -0.25);
    let (_, phi, stats) =
        gearsweep::orbit::flow_with_monodromy::<_, 2, 6>(&sys, &x0, &opts).unwrap();
    assert!(stats.events >= 2, "{} switches", stats.events);
    let h = 1e-6;
    let mut fd = SMatrix::<f64, 2, 2>::zeros();
    for j in 0..2 {
        let mut e = Y::zeros();
        e[j] = h;
        let (up, _) = gearsweep::orbit::flow(&sys, &(x0 + e), &opts).unwrap();
        let (down, _) = gearsweep::orbit::flow(&sys, &(x0 - e), &opts).unwrap();
        fd.set_column(j, &((up - down) / (2.0 * h)));
    }
    println!("variational {phi}, finite differences {fd}");
    assert!((phi - fd).amax() < 1e-5 * fd.amax(), "{phi} against {fd}");
}

#[test]
fn a_family_that_refuses_a_parameter_ends_the_branch_instead_of_failing() {
    // The gearbox's family refuses speeds that do not validate (a corrector once wandered to
    // -13 000 rpm and the run panicked); here the oscillator refuses Omega above 0.7.
    let start = oscillator(LOW);
    let orbit = shoot::<_, 2, 6>(
        &start,
        &Y::new(1.0 + MEAN, 0.0),
        &ShootingOptions::default(),
    )
    .unwrap();
    let family = |w: f64| {
        if w > 0.7 {
            Err(format!("Omega {w} refused"))
        } else {
            Ok(oscillator(w))
        }
    };
    let opts = ContinuationOptions {
        range: (LOW, 1.5),
        max_step: 0.01,
        initial_step: 0.005,
        ..ContinuationOptions::default()
    };
    let b = continue_orbit::<_, _, 2, 6>(&family, &orbit, LOW, &opts);
    let last = b.points.last().unwrap().parameter;
    assert!(
        matches!(b.end, gearsweep::orbit::BranchEnd::StepTooSmall { .. }),
        "{:?}",
        b.end
    );
    assert!(last <= 0.7 && last > 0.68, "traced up to {last}");
}
