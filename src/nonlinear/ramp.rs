//! A run-up or run-down in time: the driver's nominal speed ramped linearly over the sweep,
//! at constant torque, with backlash and every contact change located.
//!
//! The state stays the deviation from a nominal rigid rotation, now accelerating at the
//! constant rate alpha = (w_end - w_start) / T_sweep. That change of variables adds the
//! inertial torque -I u alpha to every DOF (u the rigid-body mode); the driver supplies the
//! torque that accelerates the rigid body, (u^T I u) alpha, so the rigid body follows the
//! nominal ramp and the deviations stay small. The mesh phase follows the nominal rotation,
//! phase_i(t) = integral of f_mi(t) dt, so the mesh frequency sweeps with the speed.

use std::ops::ControlFlow;

use serde::Serialize;

use crate::model::{ContactSystem, Gearbox, State, StateMatrix, N_DOF, N_STATE};
use crate::solver::{
    integrate_switched, OdeSystem, Rk45, SampleGrid, SolverStats, StepperOptions, Switched,
};

/// A sweep stops when a mesh deflection departs from its static value by this multiple of
/// it (the linear mesh inside a parametric instability grows without bound).
const DIVERGENCE: f64 = 100.0;

/// Output samples per stage-1 mesh cycle at the higher speed: enough to catch each force
/// peak to a fraction of a percent.
const SAMPLES_PER_MESH_CYCLE: f64 = 40.0;

crate::named_enum! {
/// Which way the speed is swept.
pub enum SweepDirection ("sweep direction") {
    /// From the lowest speed to the highest.
    Up = "up",
    /// From the highest speed to the lowest.
    Down = "down",
}
}

/// The gearbox with its nominal speed ramped.
struct RampSystem<'a> {
    contact: ContactSystem<'a>,
    gearbox: &'a Gearbox,
    /// Speed at t = 0 and its rate, as multiples of the gearbox's own speed (1/s for the rate).
    start_ratio: f64,
    rate_ratio: f64,
    /// The inertial forcing per unit driver acceleration, rad/s^2 per rad/s^2, by DOF.
    inertial: [f64; N_DOF],
    driver_acceleration: f64,
    /// Time held at the start speed before the ramp, s (the start-up transient dies out).
    settle: f64,
}

impl<'a> RampSystem<'a> {
    fn new(gearbox: &'a Gearbox, start_rpm: f64, end_rpm: f64, duration: f64, settle: f64) -> Self {
        let nominal_rpm = gearbox.driver_speed() * 60.0 / std::f64::consts::TAU;
        let start_ratio = start_rpm / nominal_rpm;
        let rate_ratio = (end_rpm - start_rpm) / nominal_rpm / duration;
        let u = gearbox.rigid_body_mode();
        let inertia = gearbox.inertia();
        let rigid_inertia: f64 = (0..N_DOF).map(|i| inertia[i] * u[i] * u[i]).sum();
        // Per DOF: (rigid torque on the driver - I_i u_i) / I_i, times alpha.
        let inertial = std::array::from_fn(|i| {
            let drive = if i == 0 { rigid_inertia } else { 0.0 };
            (drive - inertia[i] * u[i]) / inertia[i]
        });
        let x0 = gearbox.initial_state();
        RampSystem {
            contact: ContactSystem::new(gearbox, 0.0, &x0),
            gearbox,
            start_ratio,
            rate_ratio,
            inertial,
            driver_acceleration: gearbox.driver_speed() * rate_ratio,
            settle,
        }
    }

    /// Time into the ramp (0 while settling), s.
    fn ramp_time(&self, t: f64) -> f64 {
        (t - self.settle).max(0.0)
    }

    /// Nominal speed at t as a multiple of the gearbox's own.
    fn speed_ratio(&self, t: f64) -> f64 {
        self.start_ratio + self.rate_ratio * self.ramp_time(t)
    }

    /// Mesh phase in cycles: integral of f_m(t) = f_m0 n(t) / n0.
    fn phase(&self, mesh: usize, t: f64) -> f64 {
        let f = self.gearbox.meshes()[mesh].frequency_hz;
        let r = self.ramp_time(t);
        f * (self.start_ratio * t + 0.5 * self.rate_ratio * r * r)
    }

    fn stiffness(&self, mesh: usize, t: f64) -> f64 {
        let m = &self.gearbox.meshes()[mesh];
        m.mean_stiffness + m.variation * m.shape.value(self.phase(mesh, t), &m.contact)
    }
}

impl OdeSystem<N_STATE> for RampSystem<'_> {
    fn rhs(&self, t: f64, x: &State) -> State {
        let (q, v) = x.as_slice().split_at(N_DOF);
        let pattern = self.contact.contact();
        let w = [0, 1].map(|i| {
            let m = &self.gearbox.meshes()[i];
            let s = self.gearbox.stretch(i, t, q);
            pattern[i].force(
                self.stiffness(i, t),
                s,
                m.deflection(v),
                m.damping,
                m.backlash,
            )
        });
        let torques = (self.gearbox.driver_torque(), self.gearbox.load_torque());
        let mut d = self.gearbox.derivative_from_forces(x, w, torques);
        if t > self.settle {
            for i in 0..N_DOF {
                d[N_DOF + i] += self.inertial[i] * self.driver_acceleration;
            }
        }
        d
    }

    fn jacobian(&self, t: f64, x: &State) -> StateMatrix {
        self.gearbox.jacobian_in(t, x, self.contact.contact())
    }
}

impl Switched<N_STATE> for RampSystem<'_> {
    fn guard_count(&self) -> usize {
        self.contact.guard_count()
    }
    fn guard(&self, index: usize, t: f64, y: &State) -> f64 {
        self.contact.guard(index, t, y)
    }
    fn switch(&self, index: usize, rising: bool, _t: f64, _y: &mut State) {
        self.contact
            .set_contact(self.contact.after_crossing(index, rising));
    }
}

/// The dynamic-factor envelope in one speed bin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepPoint {
    /// Bin centre, rpm.
    pub speed_rpm: f64,
    /// Largest tooth force in the bin over the static force [mesh 1, 2].
    pub dynamic_factor: [f64; 2],
    /// Share of the bin's samples with the teeth apart [mesh 1, 2].
    pub contact_loss: [f64; 2],
    /// The branch of the speed response the bin's motion is on (its id), when the sweep
    /// ran beside one and the motion matched a stable orbit of it.
    pub branch: Option<usize>,
}

/// One sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedSweep {
    pub direction: SweepDirection,
    /// Sweep duration, s.
    pub duration_s: f64,
    pub points: Vec<SweepPoint>,
    /// Where the envelope of the larger dynamic factor changes most between neighbouring
    /// bins: the jump, rpm.
    pub jump_rpm: f64,
    /// The change there, in dynamic factor.
    pub jump_size: f64,
    pub stats: SolverStats,
    /// Empty when the sweep completed; why it stopped otherwise.
    pub termination: String,
}

/// Sweeps `gearbox` (its torques held) from `from_rpm` to `to_rpm` over `duration` s, after
/// `settle` s at the start speed from the static state (not recorded), and bins the envelope
/// into `bins` speed bins.
pub(crate) fn speed_sweep(
    gearbox: &Gearbox,
    (from_rpm, to_rpm): (f64, f64),
    duration: f64,
    settle: f64,
    bins: usize,
    direction: SweepDirection,
) -> SpeedSweep {
    let sys = RampSystem::new(gearbox, from_rpm, to_rpm, duration, settle);
    let x0 = gearbox.initial_state();
    let opts = StepperOptions::default();
    let mut st = Rk45::new(&sys, 0.0, x0, opts);
    let end = settle + duration;
    let top_mesh_hz =
        gearbox.meshes()[0].frequency_hz * sys.speed_ratio(0.0).max(sys.speed_ratio(end));
    let grid = SampleGrid::covering(settle, end, SAMPLES_PER_MESH_CYCLE * top_mesh_hz);
    let static_force = gearbox.static_loads().mesh_force;
    let bins = bins.max(2);
    let mut peak = vec![[0.0f64; 2]; bins];
    let mut apart = vec![[0u64; 2]; bins];
    let mut count = vec![0u64; bins];
    let static_deflection = gearbox.static_loads().mesh_deflection;
    let out = integrate_switched(&sys, &mut st, end, &grid, u64::MAX, |_, t, x| {
        let q = &x.as_slice()[..N_DOF];
        for (i, m) in gearbox.meshes().iter().enumerate() {
            let departure = (m.deflection(q) - static_deflection[i]).abs();
            // NaN counts as departed.
            let within = departure <= DIVERGENCE * static_deflection[i].abs();
            if !within {
                let rpm = from_rpm + (to_rpm - from_rpm) * (t - settle).max(0.0) / duration;
                return ControlFlow::Break(format!(
                    "mesh {} deflection left {DIVERGENCE}x its static value at {rpm:.1} rpm: the response grows without bound there",
                    i + 1
                ));
            }
        }
        let bin = (((t - settle) / duration) * bins as f64)
            .floor()
            .min(bins as f64 - 1.0) as usize;
        count[bin] += 1;
        let contact = gearbox.contact_at(t, x);
        for i in 0..2 {
            // The tooth force at the ramp's stiffness, on the state's contact piece.
            let (q, v) = x.as_slice().split_at(N_DOF);
            let m = &gearbox.meshes()[i];
            let s = gearbox.stretch(i, t, q);
            let w = contact[i].force(
                sys.stiffness(i, t),
                s,
                m.deflection(v),
                m.damping,
                m.backlash,
            );
            peak[bin][i] = peak[bin][i].max(w / static_force[i]);
            if contact[i] == crate::model::Contact::Apart {
                apart[bin][i] += 1;
            }
        }
        ControlFlow::Continue(())
    });
    let points: Vec<SweepPoint> = (0..bins)
        .filter(|b| count[*b] > 0)
        .map(|b| {
            let t = (b as f64 + 0.5) / bins as f64 * duration;
            let n = count[b].max(1) as f64;
            SweepPoint {
                speed_rpm: from_rpm + (to_rpm - from_rpm) * t / duration,
                dynamic_factor: peak[b],
                contact_loss: [apart[b][0] as f64 / n, apart[b][1] as f64 / n],
                branch: None,
            }
        })
        .collect();
    let (jump_rpm, jump_size) = points
        .windows(2)
        .map(|w| {
            let df = |p: &SweepPoint| p.dynamic_factor[0].max(p.dynamic_factor[1]);
            (
                0.5 * (w[0].speed_rpm + w[1].speed_rpm),
                df(&w[1]) - df(&w[0]),
            )
        })
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or((f64::NAN, 0.0));
    SpeedSweep {
        direction,
        duration_s: duration,
        points,
        jump_rpm,
        jump_size,
        stats: out.stats,
        termination: if out.termination.is_completed() {
            String::new()
        } else {
            out.termination.to_string()
        },
    }
}
