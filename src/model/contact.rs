//! Teeth that separate: the mesh as a clearance nonlinearity (Kahraman and Singh, J. Sound
//! Vib. 142, 1990, eq. 2). With the stretch s = delta - e (deflection less transmission error)
//! and backlash b, the tooth force is
//!
//! - drive flank in contact, s > 0: W = k(t) s + c s',
//! - teeth apart, -b < s < 0: W = 0,
//! - back flank in contact, s < -b: W = k(t) (s + b) + c s'.
//!
//! The elastic part is continuous in s; the damper acts only while a flank touches. With
//! b = 0 the mesh is the seed's linear one (both flanks always engaged), and gearsweep takes
//! exactly the linear code path.
//!
//! [`ContactSystem`] holds the contact piece fixed between switches and exposes the four
//! switching surfaces (s = 0 and s = -b per mesh) to the solver's event-locating loop.

use std::borrow::Cow;
use std::cell::Cell;

use serde::Serialize;

use super::flank::{Contact, ContactPattern, IN_CONTACT};
use super::gearbox::{Gearbox, Mesh, State, StateMatrix, N_DOF, N_STATE};
use crate::orbit::PeriodicSystem;
use crate::solver::{OdeSystem, Switched};

impl Gearbox {
    /// True when a mesh has backlash, so that the mesh force is piecewise.
    pub fn has_backlash(&self) -> bool {
        self.has_backlash
    }

    /// The same gearbox with every mesh held in contact (backlash 0): the linear model the
    /// modal, Campbell and resonance-margin analyses use.
    pub(crate) fn linear_mesh(&self) -> Gearbox {
        let mut g = self.clone();
        g.has_backlash = false;
        for m in &mut g.meshes {
            m.backlash = 0.0;
        }
        g
    }

    /// Stretch s = delta - e of mesh `index` at (t, q), m: the tooth compression the force
    /// acts on.
    #[inline(always)]
    pub fn stretch(&self, index: usize, t: f64, q: &[f64]) -> f64 {
        self.meshes[index].deflection(q) - self.transmission_error(index, t, q)
    }

    /// The contact each mesh's stretch gives at (t, x).
    #[inline]
    pub fn contact_at(&self, t: f64, x: &State) -> ContactPattern {
        let q = &x.as_slice()[..N_DOF];
        let [m1, m2] = &self.meshes;
        [
            Contact::of(self.stretch(0, t, q), m1.backlash),
            Contact::of(self.stretch(1, t, q), m2.backlash),
        ]
    }

    /// The state derivative on the contact piece `contact` (equations (5)-(10) with the
    /// piecewise tooth forces), continued past the piece's boundary as its own formula.
    #[inline(always)]
    pub fn derivative_in(&self, t: f64, x: &State, contact: ContactPattern) -> State {
        let (q, v) = x.as_slice().split_at(N_DOF);
        let [m1, m2] = self.meshes();
        // Written out rather than mapped over the meshes: `array::map` does not inline here
        // and cost half the run.
        if self.is_periodic() {
            // The seed's form: time-phased stiffness, constant torques, no errors.
            let w1 = contact[0].force(
                m1.stiffness(t),
                m1.deflection(q),
                m1.deflection(v),
                m1.damping,
                m1.backlash,
            );
            let w2 = contact[1].force(
                m2.stiffness(t),
                m2.deflection(q),
                m2.deflection(v),
                m2.damping,
                m2.backlash,
            );
            self.derivative_from_forces(x, [w1, w2], (self.driver_torque, self.load_torque))
        } else {
            let (s1, s2) = (self.stretch(0, t, q), self.stretch(1, t, q));
            let w1 = contact[0].force(
                self.mesh_stiffness(0, t, q),
                s1,
                m1.deflection(v),
                m1.damping,
                m1.backlash,
            );
            let w2 = contact[1].force(
                self.mesh_stiffness(1, t, q),
                s2,
                m2.deflection(v),
                m2.damping,
                m2.backlash,
            );
            let torques = self.torques(t, x[N_DOF], x[2 * N_DOF - 1]);
            self.hold_prescribed_driver(self.derivative_from_forces(x, [w1, w2], torques))
        }
    }
}

crate::named_enum! {
/// How a mesh's teeth move over the steady state (Kahraman and Singh, J. Sound Vib. 142,
/// 1990, section 4).
pub enum Impact ("impact class") {
    /// The drive flanks never separate.
    NoImpact = "no_impact",
    /// The teeth separate and strike the drive flank again; the back flank is never reached.
    SingleSided = "single_sided",
    /// The teeth also strike the back flank.
    DoubleSided = "double_sided",
}
}

/// The share of a steady state each mesh spends apart and on its back flank.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactShare {
    /// Fraction of the samples with the teeth apart [mesh 1, 2], 0-1.
    pub apart_fraction: [f64; 2],
    /// Fraction of the samples on the back flank [mesh 1, 2], 0-1.
    pub back_fraction: [f64; 2],
    /// The impact class of each mesh.
    pub impact: [Impact; 2],
}

impl ContactShare {
    /// Both meshes always on their drive flanks (the linear mesh).
    pub const IN_CONTACT: ContactShare = ContactShare {
        apart_fraction: [0.0; 2],
        back_fraction: [0.0; 2],
        impact: [Impact::NoImpact; 2],
    };
}

/// Counts of samples by contact, per mesh.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactTally {
    counts: [[u64; 3]; 2],
}

impl ContactTally {
    /// Counts the contact of one sample.
    pub fn add(&mut self, contact: ContactPattern) {
        for (mesh, c) in contact.iter().enumerate() {
            self.counts[mesh][*c as usize] += 1;
        }
    }

    /// The shares of the samples counted.
    pub fn share(&self) -> ContactShare {
        let fraction = |mesh: usize, c: Contact| {
            let total: u64 = self.counts[mesh].iter().sum();
            if total == 0 {
                0.0
            } else {
                self.counts[mesh][c as usize] as f64 / total as f64
            }
        };
        let impact = |mesh: usize| match self.counts[mesh] {
            [_, 0, 0] => Impact::NoImpact,
            [_, _, 0] => Impact::SingleSided,
            _ => Impact::DoubleSided,
        };
        ContactShare {
            apart_fraction: [0, 1].map(|m| fraction(m, Contact::Apart)),
            back_fraction: [0, 1].map(|m| fraction(m, Contact::Back)),
            impact: [0, 1].map(impact),
        }
    }
}

/// Guards per mesh: s = 0 (drive flank) and s + b = 0 (back flank).
const GUARDS_PER_MESH: usize = 2;

/// The gearbox integrated one contact piece at a time: the piece is held between switches
/// and changed at the guard roots the solver locates.
#[derive(Clone)]
pub struct ContactSystem<'a> {
    gearbox: Cow<'a, Gearbox>,
    contact: Cell<ContactPattern>,
}

impl<'a> ContactSystem<'a> {
    /// Starts on the piece the state (t, x) is in.
    pub fn new(gearbox: &'a Gearbox, t: f64, x: &State) -> Self {
        ContactSystem {
            contact: Cell::new(gearbox.contact_at(t, x)),
            gearbox: Cow::Borrowed(gearbox),
        }
    }

    /// Owns its gearbox (one of a family built per parameter value), starting in contact.
    pub fn owned(gearbox: Gearbox) -> ContactSystem<'static> {
        ContactSystem {
            gearbox: Cow::Owned(gearbox),
            contact: Cell::new(IN_CONTACT),
        }
    }

    /// The active piece.
    pub fn contact(&self) -> ContactPattern {
        self.contact.get()
    }

    /// Guard `index` (mesh index / 2; s, then s + b) at (t, q); constant for a mesh
    /// without backlash, which never switches.
    #[inline]
    pub(crate) fn guard_of(&self, index: usize, t: f64, q: &[f64]) -> f64 {
        let mesh = index / GUARDS_PER_MESH;
        let b = self.gearbox.meshes()[mesh].backlash;
        if b == 0.0 {
            return 1.0;
        }
        let s = self.gearbox.stretch(mesh, t, q);
        if index.is_multiple_of(GUARDS_PER_MESH) {
            s
        } else {
            s + b
        }
    }

    /// The piece after guard `index` crossed zero (upward when `rising`).
    pub(crate) fn after_crossing(&self, index: usize, rising: bool) -> ContactPattern {
        let mut c = self.contact.get();
        c[index / GUARDS_PER_MESH] = match (index % GUARDS_PER_MESH, rising) {
            (0, true) => Contact::Drive,
            (0, false) | (_, true) => Contact::Apart,
            (_, false) => Contact::Back,
        };
        c
    }

    /// Makes `contact` the active piece.
    pub(crate) fn set_contact(&self, contact: ContactPattern) {
        self.contact.set(contact);
    }
}

impl OdeSystem<N_STATE> for ContactSystem<'_> {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &State) -> State {
        self.gearbox.derivative_in(t, y, self.contact.get())
    }

    fn jacobian(&self, t: f64, y: &State) -> StateMatrix {
        self.gearbox.jacobian_in(t, y, self.contact.get())
    }
}

impl Switched<N_STATE> for ContactSystem<'_> {
    fn guard_count(&self) -> usize {
        2 * GUARDS_PER_MESH
    }

    #[inline]
    fn guard(&self, index: usize, t: f64, y: &State) -> f64 {
        self.guard_of(index, t, &y.as_slice()[..N_DOF])
    }

    /// The state is continuous across a switch: only the piece changes.
    fn switch(&self, index: usize, rising: bool, _t: f64, _y: &mut State) {
        self.contact.set(self.after_crossing(index, rising));
    }
}

/// With time-phased meshes, constant torques and no gear errors (the seed's form) the field
/// repeats with the meshes' shared period 1 / f_common.
impl PeriodicSystem<N_STATE> for ContactSystem<'_> {
    fn period(&self) -> f64 {
        self.gearbox.mesh_period()
    }

    fn enter(&self, t: f64, y: &State) {
        self.contact.set(self.gearbox.contact_at(t, y));
    }

    /// The stretch is g . q (no transmission error in the periodic form): gradient [g; 0].
    fn guard_gradient(&self, index: usize, _t: f64, _y: &State) -> (State, f64) {
        let mut n = State::zeros();
        let g = self.gearbox.meshes()[index / GUARDS_PER_MESH].deflection_vector();
        n.fixed_rows_mut::<N_DOF>(0).copy_from(&g);
        (n, 0.0)
    }

    /// The rigid body: no angle offset along u and no momentum u^T I v (the torques balance,
    /// so the momentum stays 0).
    fn gauges(&self) -> Vec<State> {
        let mu = self.gearbox.mass_matrix() * self.gearbox.rigid_body_mode();
        let mut angle = State::zeros();
        angle.fixed_rows_mut::<N_DOF>(0).copy_from(&mu);
        let mut momentum = State::zeros();
        momentum.fixed_rows_mut::<N_DOF>(N_DOF).copy_from(&mu);
        vec![angle, momentum]
    }

    /// x less its rigid-body turn: x - (c . x / c . d) d for the turn d = [u; 0] and the angle
    /// gauge c = [M u; 0], so that c . x = 0 after.
    fn canonical(&self, x: &State) -> State {
        let u = self.gearbox.rigid_body_mode();
        let mu = self.gearbox.mass_matrix() * u;
        let q = x.fixed_rows::<N_DOF>(0);
        let offset = mu.dot(&q) / mu.dot(&u);
        let mut y = *x;
        y.fixed_rows_mut::<N_DOF>(0).axpy(-offset, &u, 1.0);
        y
    }

    /// Column by column, J x is the homogeneous linear part of the field on the active piece
    /// (the periodic form's field is affine on each piece): a cheap evaluation per column
    /// instead of a dense 12 x 12 product.
    fn jacobian_product(&self, t: f64, _y: &State, columns: &[f64], out: &mut [f64]) {
        let g = &self.gearbox;
        let contact = self.contact.get();
        let [m1, m2] = g.meshes();
        // The engaged meshes' stiffness (0 while apart: no force, no damping).
        let engaged = |m: &Mesh, c: Contact| {
            if c == Contact::Apart {
                (0.0, 0.0)
            } else {
                (m.stiffness(t), m.damping)
            }
        };
        let ((k1, c1), (k2, c2)) = (engaged(m1, contact[0]), engaged(m2, contact[1]));
        for (c, o) in columns
            .chunks_exact(N_STATE)
            .zip(out.chunks_exact_mut(N_STATE))
        {
            let (q, v) = c.split_at(N_DOF);
            let w1 = k1 * m1.deflection(q) + c1 * m1.deflection(v);
            let w2 = k2 * m2.deflection(q) + c2 * m2.deflection(v);
            let col = State::from_column_slice(c);
            o.copy_from_slice(
                g.derivative_from_forces(&col, [w1, w2], (0.0, 0.0))
                    .as_slice(),
            );
        }
    }

    /// The rigid body: turning every inertia by u (the rigid-body mode) changes no
    /// deflection, so it stays turned, X d = d; spinning them at u turns them by t u more,
    /// X [0; u] = [t u; u]. No guard's normal sees either (S d = d).
    fn known_sensitivities(&self, duration: f64) -> Vec<(State, State)> {
        let u = self.gearbox.rigid_body_mode();
        let mut turn = State::zeros();
        turn.fixed_rows_mut::<N_DOF>(0).copy_from(&u);
        let mut spin = State::zeros();
        spin.fixed_rows_mut::<N_DOF>(N_DOF).copy_from(&u);
        let mut spun = spin;
        spun.fixed_rows_mut::<N_DOF>(0).copy_from(&(u * duration));
        vec![(turn, turn), (spin, spun)]
    }

    /// The rigid-body rotation and spin: a Jordan pair at 1.
    fn neutral_multipliers(&self) -> usize {
        2
    }

    /// Angles on the static deflection's scale, speeds on that times the mesh frequency.
    fn scale(&self) -> State {
        let q = self.gearbox.initial_state();
        let qmax = q.amax();
        let omega = std::f64::consts::TAU * self.gearbox.meshes()[0].frequency_hz;
        State::from_fn(|i, _| {
            let angle = q[i % N_DOF].abs().max(1e-2 * qmax);
            if i < N_DOF {
                angle
            } else {
                angle * omega
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_piece_follows_the_stretch_and_is_linear_without_backlash() {
        let b = 50e-6;
        assert_eq!(Contact::of(1e-6, b), Contact::Drive);
        assert_eq!(Contact::of(-1e-6, b), Contact::Apart);
        assert_eq!(Contact::of(-60e-6, b), Contact::Back);
        assert_eq!(Contact::of(-60e-6, 0.0), Contact::Drive);
    }
}
