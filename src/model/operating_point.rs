//! The operating state a run starts from: nominal speeds and the static deflection of the
//! mean-stiffness system, so that the start-up transient is small.

use super::gearbox::{DofVector, Gearbox, State, N_DOF};

/// Static loads at the operating point, from the torque path through the gearbox.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StaticLoads {
    /// Shaft torques [shaft 1, 2, 3], N m.
    pub shaft_torque: [f64; 3],
    /// Mesh forces [mesh 1, 2] along the line of action, N.
    pub mesh_force: [f64; 2],
    /// Mesh deflections [mesh 1, 2] under the mean stiffness, m.
    pub mesh_deflection: [f64; 2],
}

impl Gearbox {
    /// Static deviation q_s solving K_mean q = T - I u a, with u^T I q = 0.
    ///
    /// K_mean is singular along the rigid-body mode u; the term `I u a` removes the part of T
    /// that would accelerate the rigid body (zero when the load balances the driver), and the
    /// constraint fixes the free rotation. Solved as (K + beta I u u^T I) q = T', which is
    /// regular because u spans the null space of K.
    pub fn static_deflection(&self) -> DofVector {
        let k = self.mean_stiffness_matrix();
        let m = self.mass_matrix();
        let u = self.rigid_body_mode();
        let t = self.torque_vector();
        let mu = m * u;
        let accel = u.dot(&t) / u.dot(&mu);
        let balanced = t - mu * accel;
        // Scale the constraint term to K so the augmented matrix is well conditioned.
        let beta = k.trace() / mu.dot(&mu);
        let augmented = k + mu * mu.transpose() * beta;
        augmented
            .lu()
            .solve(&balanced)
            .expect("K + beta I u u^T I is regular for a valid gearbox")
    }

    /// Shaft torques and mesh forces at the operating point, from the static deflection.
    pub fn static_loads(&self) -> StaticLoads {
        let q = self.static_deflection();
        let zero = [0.0; N_DOF];
        let shaft_torque = self.shafts.map(|s| s.torque(q.as_slice(), &zero));
        let mesh_deflection = self.meshes.map(|m| m.deflection(q.as_slice()));
        let mesh_force = [0, 1].map(|i| self.meshes[i].mean_stiffness * mesh_deflection[i]);
        StaticLoads {
            shaft_torque,
            mesh_force,
            mesh_deflection,
        }
    }

    /// Initial state: static deflection, zero speed deviation (every DOF at nominal speed).
    pub fn initial_state(&self) -> State {
        let mut x = State::zeros();
        x.fixed_rows_mut::<N_DOF>(0)
            .copy_from(&self.static_deflection());
        x
    }
}
