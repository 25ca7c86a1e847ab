//! The forced clearance oscillator of Kahraman and Singh (J. Sound Vib. 142, 1990),
//! nondimensional: x'' + 2 zeta x' + f(x) = F_m + F_a cos(Omega t), with f(x) = x - 1
//! (x > 1), 0 (|x| < 1), x + 1 (x < -1), zeta = 0.05: a periodic system with switches that
//! the backlash tests solve by gearsweep and check by independent integration.

use std::cell::Cell;
use std::f64::consts::TAU;

use nalgebra::{SMatrix, SVector};

use gearsweep::orbit::PeriodicSystem;
use gearsweep::solver::{OdeSystem, Switched};

pub type Y = SVector<f64, 2>;
pub const ZETA: f64 = 0.05;

/// Piece 0 drive contact (x >= 1), 1 apart, 2 back contact (x <= -1).
pub fn piece_of(x: f64) -> usize {
    if x >= 1.0 {
        0
    } else if x > -1.0 {
        1
    } else {
        2
    }
}

#[derive(Clone)]
pub struct Clearance {
    /// Forcing frequency Omega.
    pub omega: f64,
    /// F_m and F_a.
    pub mean: f64,
    pub alternating: f64,
    /// The damper acts only in contact (the field then jumps at a switch).
    pub contact_damping: bool,
    pub piece: Cell<usize>,
}

impl Clearance {
    pub fn new(omega: f64, mean: f64, alternating: f64) -> Clearance {
        Clearance {
            omega,
            mean,
            alternating,
            contact_damping: false,
            piece: Cell::new(0),
        }
    }

    /// The field on `piece` at (t, y).
    pub fn field(&self, piece: usize, t: f64, y: &Y) -> Y {
        let damper = 2.0 * ZETA * y[1];
        let restoring = match piece {
            0 => y[0] - 1.0 + damper,
            1 if self.contact_damping => 0.0,
            1 => damper,
            _ => y[0] + 1.0 + damper,
        };
        Y::new(
            y[1],
            self.mean + self.alternating * (self.omega * t).cos() - restoring,
        )
    }
}

impl OdeSystem<2> for Clearance {
    fn rhs(&self, t: f64, y: &Y) -> Y {
        self.field(self.piece.get(), t, y)
    }
    fn jacobian(&self, _t: f64, _y: &Y) -> SMatrix<f64, 2, 2> {
        match self.piece.get() {
            1 if self.contact_damping => SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0),
            1 => SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, -2.0 * ZETA),
            _ => SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, -2.0 * ZETA),
        }
    }
}

impl Switched<2> for Clearance {
    fn guard_count(&self) -> usize {
        2
    }
    fn guard(&self, index: usize, _t: f64, y: &Y) -> f64 {
        if index == 0 {
            y[0] - 1.0
        } else {
            y[0] + 1.0
        }
    }
    fn switch(&self, index: usize, rising: bool, _t: f64, _y: &mut Y) {
        self.piece.set(match (index, rising) {
            (0, true) => 0,
            (0, false) | (1, true) => 1,
            _ => 2,
        });
    }
}

impl PeriodicSystem<2> for Clearance {
    fn period(&self) -> f64 {
        TAU / self.omega
    }
    fn enter(&self, _t: f64, y: &Y) {
        self.piece.set(piece_of(y[0]));
    }
    fn guard_gradient(&self, _index: usize, _t: f64, _y: &Y) -> (Y, f64) {
        (Y::new(1.0, 0.0), 0.0)
    }
    fn scale(&self) -> Y {
        Y::new(1.0, 1.0)
    }
}
