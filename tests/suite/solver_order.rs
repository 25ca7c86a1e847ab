//! Measured orders of accuracy: Dormand-Prince 5(4) with fixed steps, its embedded error
//! estimate, and each BDF/NDF formula of order 1 to 5 started from an exact history.

use crate::common;

use common::{disturbed_state, seed_with_kv, ExactLti};
use gearsweep::model::{Gearbox, State};
use gearsweep::solver::{rk_step, Bdf, OdeSystem, Rk45, Stepper, StepperOptions};

/// Accepted observed orders for a fifth-order method. Dormand-Prince's fifth-order error
/// constants are small, so at these step sizes the h^6 term still shows and the observed
/// order approaches 5 from above with kv = 0.2 (measured 5.8, 5.6, 5.4 as h halves) and from
/// below with kv = 0 (4.6, 4.9); a wrong coefficient drops it to 4 or below.
const ORDER_FIVE: std::ops::Range<f64> = 4.7..6.0;

/// log2 of successive error ratios when the step halves: the observed order.
fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Fixed-step RK45 from x0 over [0, t_end] in n steps.
fn rk45_fixed(g: &Gearbox, x0: &State, t_end: f64, n: usize) -> State {
    let h = t_end / n as f64;
    let mut y = *x0;
    let mut k = [g.rhs(0.0, &y); 7];
    for i in 0..n {
        k[0] = g.rhs(i as f64 * h, &y);
        let (y_new, _) = rk_step(
            g,
            &Rk45::<Gearbox, 12>::TABLEAU,
            i as f64 * h,
            &y,
            h,
            &mut k,
        );
        y = y_new;
    }
    y
}

#[test]
fn rk45_global_error_is_fifth_order() {
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    let t_end = 0.01;
    let reference = exact.at(&x0, t_end);
    // Finer steps reach the reference's own rounding floor (~1e-11).
    let errors: Vec<f64> = [1000, 2000]
        .iter()
        .map(|&n| (rk45_fixed(&g, &x0, t_end, n) - reference).amax())
        .collect();
    let orders = observed_orders(&errors);
    eprintln!("RK45 fixed-step errors {errors:?}, observed orders {orders:.3?}");
    for p in orders {
        assert!(ORDER_FIVE.contains(&p), "observed order {p}");
    }
}

#[test]
fn rk45_is_fifth_order_with_time_varying_mesh_stiffness() {
    // kv = 0.2: no exact solution, so a 16x finer run is the reference.
    let g = seed_with_kv(0.2);
    let x0 = disturbed_state(&g);
    let t_end = 0.01;
    let reference = rk45_fixed(&g, &x0, t_end, 64_000);
    let errors: Vec<f64> = [1000, 2000, 4000]
        .iter()
        .map(|&n| (rk45_fixed(&g, &x0, t_end, n) - reference).amax())
        .collect();
    let orders = observed_orders(&errors);
    eprintln!("RK45 time-varying errors {errors:?}, observed orders {orders:.3?}");
    for p in orders {
        assert!(ORDER_FIVE.contains(&p), "observed order {p}");
    }
}

#[test]
fn rk45_error_estimate_is_fourth_order_and_bounds_the_true_local_error() {
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    let f0 = g.rhs(0.0, &x0);
    let mut estimates = Vec::new();
    for h in [2e-5, 1e-5, 5e-6] {
        let mut k = [f0; 7];
        let (y_new, estimate) = rk_step(&g, &Rk45::<Gearbox, 12>::TABLEAU, 0.0, &x0, h, &mut k);
        let true_error = (y_new - exact.at(&x0, h)).amax();
        // The estimate measures the 4th-order companion, so it exceeds the 5th-order error.
        assert!(
            estimate.amax() > true_error,
            "h {h}: estimate {:e} <= true {true_error:e}",
            estimate.amax()
        );
        estimates.push(estimate.amax());
    }
    // Local error of a 4th-order formula scales as h^5.
    for p in observed_orders(&estimates) {
        assert!((4.6..5.6).contains(&p), "estimate scales as h^{p}");
    }
}

/// One BDF step of order `order` from an exact history with spacing h; returns the local error.
fn bdf_local_error(g: &Gearbox, exact: &ExactLti, x0: &State, order: usize, h: f64) -> f64 {
    let t0 = 1e-3;
    let history: Vec<State> = (0..=order)
        .map(|j| exact.at(x0, t0 - j as f64 * h))
        .collect();
    // Tolerances so loose that the step is never rejected: only the formula is measured.
    let opts = StepperOptions {
        rtol: 0.5,
        atol: 1e3,
        ..StepperOptions::default()
    };
    let mut s = Bdf::with_history(g, t0, h, &history, opts);
    s.step(t0 + h).expect("step succeeds");
    assert_eq!(s.stats().rejected_steps, 0);
    (s.y() - exact.at(x0, t0 + h)).amax()
}

#[test]
fn each_bdf_formula_has_its_order() {
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    for order in 1..=5 {
        let errors: Vec<f64> = [1.6e-5, 8e-6, 4e-6]
            .iter()
            .map(|&h| bdf_local_error(&g, &exact, &x0, order, h))
            .collect();
        let observed = observed_orders(&errors);
        eprintln!("BDF order {order}: local errors {errors:?}, observed {observed:.3?}");
        // Local error of an order-k formula is O(h^(k+1)).
        let expected = order as f64 + 1.0;
        for p in observed {
            assert!(
                (p - expected).abs() < 0.35,
                "order {order}: local error scales as h^{p}"
            );
        }
    }
}

#[test]
fn dop853_global_error_is_eighth_order() {
    // Fixed steps: a first step and a step limit of h, and tolerances so loose that every
    // attempt is accepted.
    let g = seed_with_kv(0.0);
    let exact = ExactLti::new(&g);
    let x0 = disturbed_state(&g);
    let t_end = 0.01;
    let reference = exact.at(&x0, t_end);
    let fixed = |n: usize| {
        let h = t_end / n as f64;
        let o = StepperOptions {
            rtol: 1e6,
            atol: 1e6,
            first_step: Some(h),
            max_step: h,
            ..StepperOptions::default()
        };
        let mut st = gearsweep::solver::Dop853::new(&g, 0.0, x0, o);
        while st.t() < t_end * (1.0 - 1e-12) {
            st.step(t_end).unwrap();
        }
        assert_eq!(st.stats().rejected_steps, 0);
        (st.y() - reference).amax()
    };
    // Finer than 240 steps reaches the reference's rounding floor (~1e-13).
    let errors: Vec<f64> = [60, 120, 240].iter().map(|&n| fixed(n)).collect();
    let orders = observed_orders(&errors);
    eprintln!("DOP853 fixed-step errors {errors:?}, observed orders {orders:.3?}");
    for p in orders {
        assert!((7.3..8.7).contains(&p), "observed order {p}");
    }
}
