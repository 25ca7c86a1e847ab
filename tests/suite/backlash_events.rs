//! Contact changes located on the dense output: a clearance oscillator with a closed-form
//! solution (switch times, order of convergence across switches for RK45 and BDF), and the
//! gearbox's energy balance across separations.

use std::cell::{Cell, RefCell};
use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{SMatrix, SVector};

use gearsweep::model::{ContactSystem, ParamKey, Preset, State, N_DOF};
use gearsweep::solver::{
    integrate, integrate_switched, integrate_switched_observing_steps, Bdf, DenseOutput, OdeSystem,
    OnStep, Rk45, SampleGrid, Stepper, StepperOptions, Switched,
};

type Y = SVector<f64, 2>;

/// Half-width of the clearance of the free oscillator.
const GAP: f64 = 0.3;

/// x'' = -f(x), f(x) = x (x > 0), 0 (-b < x < 0), x + b (x < -b): undamped, unforced,
/// released from x = 1 at rest. Piece 0 drive, 1 apart, 2 back.
struct Clearance {
    piece: Cell<usize>,
    /// Switch times seen, s.
    switches: RefCell<Vec<f64>>,
    /// When false, the field follows the state (no frozen piece): the unlocated model.
    frozen: bool,
}

impl Clearance {
    fn new(frozen: bool) -> Self {
        Clearance {
            piece: Cell::new(0),
            switches: RefCell::new(Vec::new()),
            frozen,
        }
    }

    fn piece_of(x: f64) -> usize {
        if x >= 0.0 {
            0
        } else if x > -GAP {
            1
        } else {
            2
        }
    }
}

impl OdeSystem<2> for Clearance {
    fn rhs(&self, _t: f64, y: &Y) -> Y {
        let piece = if self.frozen {
            self.piece.get()
        } else {
            Self::piece_of(y[0])
        };
        let force = match piece {
            0 => y[0],
            1 => 0.0,
            _ => y[0] + GAP,
        };
        Y::new(y[1], -force)
    }
    fn jacobian(&self, _t: f64, _y: &Y) -> SMatrix<f64, 2, 2> {
        let k = if self.piece.get() == 1 { 0.0 } else { 1.0 };
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, -k, 0.0)
    }
}

impl Switched<2> for Clearance {
    fn guard_count(&self) -> usize {
        2
    }
    fn guard(&self, index: usize, _t: f64, y: &Y) -> f64 {
        if index == 0 {
            y[0]
        } else {
            y[0] + GAP
        }
    }
    fn switch(&self, index: usize, rising: bool, t: f64, _y: &mut Y) {
        self.piece.set(match (index, rising) {
            (0, true) => 0,
            (0, false) | (1, true) => 1,
            _ => 2,
        });
        self.switches.borrow_mut().push(t);
    }
}

/// Closed form: a quarter wave on the drive flank, free flight at speed 1 across the gap, a
/// half wave on the back flank, the flight back, a quarter wave; period 2 pi + 2 b.
fn exact(t: f64) -> Y {
    let period = 2.0 * PI + 2.0 * GAP;
    let s = t.rem_euclid(period);
    let b = GAP;
    if s < FRAC_PI_2 {
        Y::new(s.cos(), -s.sin())
    } else if s < FRAC_PI_2 + b {
        Y::new(-(s - FRAC_PI_2), -1.0)
    } else if s < 3.0 * FRAC_PI_2 + b {
        let u = s - (FRAC_PI_2 + b);
        Y::new(-b - u.sin(), -u.cos())
    } else if s < 3.0 * FRAC_PI_2 + 2.0 * b {
        let u = s - (3.0 * FRAC_PI_2 + b);
        Y::new(-b + u, 1.0)
    } else {
        let u = s - (3.0 * FRAC_PI_2 + 2.0 * b);
        Y::new(u.sin(), u.cos())
    }
}

/// The exact switch times up to `t_end`.
fn exact_switches(t_end: f64) -> Vec<f64> {
    let b = GAP;
    let within = [
        FRAC_PI_2,
        FRAC_PI_2 + b,
        3.0 * FRAC_PI_2 + b,
        3.0 * FRAC_PI_2 + 2.0 * b,
    ];
    let period = 2.0 * PI + 2.0 * b;
    (0..)
        .flat_map(|n| within.map(|s| s + n as f64 * period))
        .take_while(|t| *t <= t_end)
        .collect()
}

fn one_sample() -> SampleGrid {
    SampleGrid::new(0.0, 1.0, 1)
}

/// RK45 with every step of size h (a tolerance nothing fails), events located.
fn fixed_step_error(h: f64, t_end: f64, locate: bool) -> f64 {
    let sys = Clearance::new(locate);
    let opts = StepperOptions {
        rtol: 1e3,
        atol: 1e3,
        first_step: Some(h),
        max_step: h,
        ..StepperOptions::default()
    };
    let mut st = Rk45::new(&sys, 0.0, Y::new(1.0, 0.0), opts);
    let keep = |_, _, _: &Y| std::ops::ControlFlow::Continue(());
    if locate {
        integrate_switched(&sys, &mut st, t_end, &one_sample(), u64::MAX, keep);
    } else {
        integrate(&mut st, t_end, &one_sample(), u64::MAX, keep);
    }
    (st.y() - exact(t_end)).amax()
}

#[test]
fn switch_times_match_the_closed_form() {
    let sys = Clearance::new(true);
    let opts = StepperOptions {
        rtol: 1e-11,
        atol: 1e-12,
        ..StepperOptions::default()
    };
    let mut st = Rk45::new(&sys, 0.0, Y::new(1.0, 0.0), opts);
    let t_end = 30.0;
    let out = integrate_switched(&sys, &mut st, t_end, &one_sample(), u64::MAX, |_, _, _| {
        std::ops::ControlFlow::Continue(())
    });
    let want = exact_switches(t_end);
    let got = sys.switches.borrow().clone();
    assert_eq!(got.len(), want.len(), "{got:?}");
    assert_eq!(out.stats.events, want.len() as u64);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() < 1e-9, "switch at {g} against exact {w}");
    }
    assert!((st.y() - exact(t_end)).amax() < 1e-8);
}

#[test]
fn rk45_keeps_its_fifth_order_across_switches_and_loses_it_without_location() {
    let t_end = 10.0;
    let hs = [0.1, 0.05, 0.025];
    let order = |locate: bool| {
        let e: Vec<f64> = hs
            .iter()
            .map(|h| fixed_step_error(*h, t_end, locate))
            .collect();
        let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        (e, orders)
    };
    let (e, located) = order(true);
    println!("located: errors {e:?}, orders {located:?}");
    let (e_located, _) = order(true);
    let (e_blind, blind) = order(false);
    println!("stepping over the switches: errors {e_blind:?}, orders {blind:?}");
    assert!(located.iter().all(|p| *p > 4.5), "{located:?}");
    // A step across a kink has a first-order local error: the unlocated runs lose orders of
    // magnitude at every step size (and their observed order is erratic).
    for (l, b) in e_located.iter().zip(&e_blind) {
        assert!(b / l > 100.0, "located {l:e} against unlocated {b:e}");
    }
}

#[test]
fn bdf_error_follows_its_tolerance_across_switches() {
    let t_end = 10.0;
    let rtols = [1e-5, 1e-7, 1e-9];
    let errors: Vec<f64> = rtols
        .iter()
        .map(|&rtol| {
            let sys = Clearance::new(true);
            let opts = StepperOptions {
                rtol,
                atol: rtol * 1e-2,
                ..StepperOptions::default()
            };
            let mut st = Bdf::new(&sys, 0.0, Y::new(1.0, 0.0), opts);
            let out =
                integrate_switched(&sys, &mut st, t_end, &one_sample(), u64::MAX, |_, _, _| {
                    std::ops::ControlFlow::Continue(())
                });
            assert_eq!(out.stats.events, exact_switches(t_end).len() as u64);
            (st.y() - exact(t_end)).amax()
        })
        .collect();
    // Tolerance proportionality: each hundredfold tightening gains at least a factor 10
    // (measured 38 and 23; a switch stepped over would stall the error near 1e-5).
    println!("BDF errors at rtol {rtols:?}: {errors:?}");
    for w in errors.windows(2) {
        assert!(w[0] / w[1] > 10.0, "{errors:?}");
    }
}

/// Energy of the undamped, constant-stiffness seed gearbox with backlash: kinetic, shafts,
/// the engaged flank's 1/2 k s^2 (0 while apart), less the work of the constant torques.
fn energy(g: &gearsweep::model::Gearbox, x: &State) -> f64 {
    let (q, v) = x.as_slice().split_at(N_DOF);
    let kinetic: f64 = (0..N_DOF).map(|i| 0.5 * g.inertia()[i] * v[i] * v[i]).sum();
    let shafts: f64 = g
        .shafts()
        .iter()
        .map(|s| 0.5 * s.stiffness * (q[s.from.index()] - q[s.to.index()]).powi(2))
        .sum();
    let meshes: f64 = (0..2)
        .map(|i| {
            let m = &g.meshes()[i];
            let s = g.stretch(i, 0.0, q);
            let b = m.backlash;
            if s >= 0.0 {
                0.5 * m.mean_stiffness * s * s
            } else if s > -b {
                0.0
            } else {
                0.5 * m.mean_stiffness * (s + b).powi(2)
            }
        })
        .sum();
    let work = g
        .torque_vector()
        .dot(&nalgebra::SVector::<f64, N_DOF>::from_column_slice(q));
    kinetic + shafts + meshes - work
}

#[test]
fn energy_is_conserved_across_contact_changes() {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshKvRatioBoth, 0.0);
    p.set(ParamKey::MeshBacklashBoth, 50e-6);
    for i in 1..=3 {
        p.set(ParamKey::ShaftDamping(i), 0.0);
    }
    let g = p.validate().unwrap();
    // Released with the static deflections reversed: the back flanks loaded, so the gears
    // swing through their gaps onto the drive flanks and back.
    let x0 = -g.initial_state();
    let sys = ContactSystem::new(&g, 0.0, &x0);
    let opts = StepperOptions {
        rtol: 1e-10,
        atol: 1e-13,
        ..StepperOptions::default()
    };
    let mut st = Rk45::new(&sys, 0.0, x0, opts);
    let e0 = energy(&g, &x0);
    // The energy that moves: the reversed static state's height above the static one.
    let scale = e0 - energy(&g, &g.initial_state());
    let mut worst = 0.0f64;
    let grid = SampleGrid::new(0.0, 2000.0, 2001);
    let out = integrate_switched(&sys, &mut st, 1.0, &grid, u64::MAX, |_, _, x| {
        worst = worst.max((energy(&g, x) - e0).abs());
        std::ops::ControlFlow::Continue(())
    });
    println!(
        "{} switches, worst energy error {:.2e} of {scale:.3e} J",
        out.stats.events, worst
    );
    assert!(
        out.stats.events > 20,
        "the teeth separated: {}",
        out.stats.events
    );
    assert!(
        worst < 1e-6 * scale,
        "energy drift {worst:e} J of {scale:e}"
    );
}

/// Stops a run at the first step end that lies on the contact flank (x = 0): a contact change.
struct StopAtContact;

impl OnStep<2> for StopAtContact {
    fn end(&mut self, _t: f64, y: &Y) -> std::ops::ControlFlow<String> {
        if y[0].abs() < 1e-12 {
            return std::ops::ControlFlow::Break("at the flank".into());
        }
        std::ops::ControlFlow::Continue(())
    }

    fn wants(&self, _: f64, _: f64) -> bool {
        false
    }

    fn step<D: DenseOutput<2>>(&mut self, _: f64, _: f64, _: &D) {}
}

#[test]
fn a_run_stopped_at_a_contact_change_ends_there() {
    // The observer stops the run on the state at the first switch (the teeth leave the drive
    // flank at t = pi / 2); the run must end at that time, not at the end of the step that
    // crossed it.
    let sys = Clearance::new(true);
    let opts = StepperOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..StepperOptions::default()
    };
    let mut st = Rk45::new(&sys, 0.0, Y::new(1.0, 0.0), opts);
    let keep = |_: usize, _: f64, _: &Y| std::ops::ControlFlow::Continue(());
    let out = integrate_switched_observing_steps(
        &sys,
        &mut st,
        10.0,
        &one_sample(),
        u64::MAX,
        keep,
        &mut StopAtContact,
    );
    let t = match out.termination {
        gearsweep::solver::Termination::Stopped { t, .. } => t,
        other => panic!("stopped by the observer, not {other:?}"),
    };
    assert!((t - FRAC_PI_2).abs() < 1e-9, "stopped at {t}");
    assert_eq!(out.t_reached, t);
}
