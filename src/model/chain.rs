//! The chain's equations of motion (seed eqs. (1)-(2) and (5)-(10)) over any value type: one
//! state's `f64`s, or the columns of a one-period solve at once ([`crate::transition`]), whose
//! every operation is then one vector loop. Written once, so both give the same arithmetic in
//! the same order.

use std::ops::{Add, Mul, Sub};

use super::{Gearbox, N_DOF, N_STATE};

/// A value the chain's equations take: adds, subtracts, and scales by a parameter.
pub trait ChainValue:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self>
{
}

impl ChainValue for f64 {}

impl Gearbox {
    /// The dynamic mesh forces W_i = k_i (delta_i - e_i) + c_i delta_i' (seed eqs. (1)-(2))
    /// at mesh stiffnesses `k` (N/m) and transmission errors `e` (m), N.
    #[inline(always)]
    pub(crate) fn chain_mesh_forces<T: ChainValue>(
        &self,
        x: &[T; N_STATE],
        k: [f64; 2],
        e: [T; 2],
    ) -> [T; 2] {
        let [m1, m2] = &self.meshes;
        let w1 = (x[1] * m1.radius_pinion - x[2] * m1.radius_gear - e[0]) * k[0]
            + (x[7] * m1.radius_pinion - x[8] * m1.radius_gear) * m1.damping;
        let w2 = (x[3] * m2.radius_pinion - x[4] * m2.radius_gear - e[1]) * k[1]
            + (x[9] * m2.radius_pinion - x[10] * m2.radius_gear) * m2.damping;
        [w1, w2]
    }

    /// Equations (5)-(10) for tooth forces W_1, W_2 (N) and external torques (driver, load)
    /// in N m.
    #[inline(always)]
    pub(crate) fn chain_derivative<T: ChainValue>(
        &self,
        x: &[T; N_STATE],
        [w1, w2]: [T; 2],
        (t_driver, t_load): (T, T),
    ) -> [T; N_STATE] {
        let [s1, s2, s3] = &self.shafts;
        let [m1, m2] = &self.meshes;
        let inv = self.inv_inertia();
        let tau1 = (x[0] - x[1]) * s1.stiffness + (x[6] - x[7]) * s1.damping;
        let tau2 = (x[2] - x[3]) * s2.stiffness + (x[8] - x[9]) * s2.damping;
        let tau3 = (x[4] - x[5]) * s3.stiffness + (x[10] - x[11]) * s3.damping;
        [
            x[N_DOF],
            x[N_DOF + 1],
            x[N_DOF + 2],
            x[N_DOF + 3],
            x[N_DOF + 4],
            x[N_DOF + 5],
            (t_driver - tau1) * inv[0],              // (5)
            (tau1 - w1 * m1.radius_pinion) * inv[1], // (6)
            (w1 * m1.radius_gear - tau2) * inv[2],   // (7)
            (tau2 - w2 * m2.radius_pinion) * inv[3], // (8)
            (w2 * m2.radius_gear - tau3) * inv[4],   // (9)
            (tau3 - t_load) * inv[5],                // (10)
        ]
    }
}
