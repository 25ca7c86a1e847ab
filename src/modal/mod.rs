//! Modal analysis of the mean-stiffness system: undamped natural frequencies and mode shapes
//! from K phi = w^2 I phi, damping ratios from the eigenvalues of the damped state matrix.
//! Every eigen-routine is iteration-capped.

use nalgebra::{Complex, SymmetricEigen};
use serde::Serialize;

use thiserror::Error;

use crate::model::{DofMatrix, DofVector, Gearbox, N_DOF};

mod energy;
mod tracking;

pub use energy::{strain_energy, StrainEnergy, ELEMENTS};
pub use tracking::{mac, track, TrackedMode, MAC_THRESHOLD};

/// Elastic modes of the six-DOF model.
pub const MODE_COUNT: usize = N_DOF - 1;

/// Iteration cap of the symmetric and Schur eigen-solvers.
pub const EIGEN_MAX_ITERATIONS: usize = 10_000;
/// An eigenvalue below this fraction of the largest is the rigid-body mode (zero in exact
/// arithmetic; K is singular along it).
const RIGID_RELATIVE_TOLERANCE: f64 = 1e-9;
/// A state-matrix eigenvalue below this fraction of the largest modulus belongs to the
/// rigid-body Jordan pair, whose rounding splits it by about sqrt(eps).
const RIGID_STATE_TOLERANCE: f64 = 1e-6;

/// One elastic mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency, Hz.
    pub natural_frequency_hz: f64,
    /// Damping ratio of the damped mode of the same rank, dimensionless.
    pub damping_ratio: f64,
    /// Damped natural frequency, Hz (0 for an overdamped mode).
    pub damped_frequency_hz: f64,
    /// Decay rate -Re(lambda) of the damped mode, 1/s (the slower one if overdamped).
    pub decay_rate: f64,
    /// Undamped mode shape in DOF order, scaled to a largest entry of +1.
    pub shape: [f64; N_DOF],
    /// Shares of its strain energy in each shaft and mesh.
    pub strain_energy: StrainEnergy,
}

/// The five elastic modes, ascending, and the rigid-body mode reported apart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalAnalysis {
    pub modes: Vec<Mode>,
    /// Rigid-body mode: the kinematic speed ratios, driver entry 1.
    pub rigid_body_mode: [f64; N_DOF],
}

impl ModalAnalysis {
    pub fn natural_frequencies_hz(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.natural_frequency_hz).collect()
    }

    pub fn damping_ratios(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.damping_ratio).collect()
    }

    pub(crate) fn damped_frequencies_hz(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.damped_frequency_hz).collect()
    }

    /// Slowest decay rate sigma = zeta w_n of any elastic mode, 1/s: the start-up transient
    /// falls as exp(-sigma t).
    pub fn slowest_decay_rate(&self) -> f64 {
        self.modes
            .iter()
            .map(|m| m.decay_rate)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Modal analysis of the gearbox at its mean mesh stiffness.
pub fn analyse(gearbox: &Gearbox) -> Result<ModalAnalysis, ModalError> {
    let k = gearbox.mean_stiffness_matrix();
    let (omega_sq, shapes) = undamped_modes(&k, gearbox.inertia())?;
    let damped = damped_eigenvalues(gearbox)?;
    let modes = omega_sq
        .iter()
        .zip(shapes)
        .zip(damped)
        .map(|((w2, shape), (_, zeta, wd, decay))| Mode {
            natural_frequency_hz: w2.sqrt() / std::f64::consts::TAU,
            damping_ratio: zeta,
            damped_frequency_hz: wd / std::f64::consts::TAU,
            decay_rate: decay,
            strain_energy: strain_energy(gearbox, &shape),
            shape,
        })
        .collect();
    let u = gearbox.rigid_body_mode();
    Ok(ModalAnalysis {
        modes,
        rigid_body_mode: std::array::from_fn(|i| u[i]),
    })
}

/// Elastic eigenvalues w^2 (ascending) and shapes of K phi = w^2 diag(inertia) phi.
pub(crate) fn undamped_modes(
    k: &DofMatrix,
    inertia: &[f64; N_DOF],
) -> Result<(Vec<f64>, Vec<[f64; N_DOF]>), ModalError> {
    let inv_sqrt = DofVector::from(inertia.map(|i| 1.0 / i.sqrt()));
    let scaled = DofMatrix::from_fn(|i, j| k[(i, j)] * inv_sqrt[i] * inv_sqrt[j]);
    let eig = SymmetricEigen::try_new(scaled, f64::EPSILON, EIGEN_MAX_ITERATIONS).ok_or(
        ModalError::NoConvergence {
            what: "symmetric eigen-solver (undamped modes)",
            max_iterations: EIGEN_MAX_ITERATIONS,
        },
    )?;
    let mut order: Vec<usize> = (0..N_DOF).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let largest = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rigid = order
        .iter()
        .filter(|&&i| eig.eigenvalues[i].abs() <= RIGID_RELATIVE_TOLERANCE * largest)
        .count();
    if rigid != 1 {
        return Err(ModalError::RigidBodyModes { found: rigid });
    }
    let mut values = Vec::with_capacity(N_DOF - 1);
    let mut shapes = Vec::with_capacity(N_DOF - 1);
    for &i in &order[1..] {
        values.push(eig.eigenvalues[i]);
        let phi: DofVector = eig.eigenvectors.column(i).component_mul(&inv_sqrt);
        shapes.push(normalise_shape(&phi));
    }
    Ok((values, shapes))
}

/// Scales a shape so its largest-magnitude entry is +1.
fn normalise_shape(phi: &DofVector) -> [f64; N_DOF] {
    let pivot = phi
        .iter()
        .copied()
        .fold(0.0f64, |m, v| if v.abs() > m.abs() { v } else { m });
    std::array::from_fn(|i| phi[i] / pivot)
}

/// (|lambda|, zeta, w_d, decay rate) of each elastic mode, ascending in |lambda|, from the
/// eigenvalues of the mean-stiffness state matrix: lambda = -zeta |lambda| +- i w_d.
fn damped_eigenvalues(gearbox: &Gearbox) -> Result<Vec<(f64, f64, f64, f64)>, ModalError> {
    let a = gearbox.mean_state_matrix();
    let schur = nalgebra::Schur::try_new(a, f64::EPSILON, EIGEN_MAX_ITERATIONS).ok_or(
        ModalError::NoConvergence {
            what: "Schur decomposition (damped modes)",
            max_iterations: EIGEN_MAX_ITERATIONS,
        },
    )?;
    let lambdas: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    let largest = lambdas.iter().fold(0.0f64, |m, l| m.max(l.norm()));
    let elastic: Vec<Complex<f64>> = lambdas
        .into_iter()
        .filter(|l| l.norm() > RIGID_STATE_TOLERANCE * largest)
        .collect();
    let mut modes: Vec<(f64, f64, f64, f64)> = elastic
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| (l.norm(), -l.re / l.norm(), l.im, -l.re))
        .collect();
    // Overdamped modes appear as pairs of real eigenvalues r1 r2 = w_n^2, r1 + r2 = -2 zeta w_n.
    let mut real: Vec<f64> = elastic
        .iter()
        .filter(|l| l.im == 0.0)
        .map(|l| l.re)
        .collect();
    real.sort_by(f64::total_cmp);
    for pair in real.chunks(2) {
        if let [r1, r2] = pair {
            let wn = (r1 * r2).sqrt();
            modes.push((wn, -(r1 + r2) / (2.0 * wn), 0.0, r1.abs().min(r2.abs())));
        }
    }
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    if modes.len() != N_DOF - 1 {
        return Err(ModalError::RigidBodyModes {
            found: 2 * N_DOF - 2 * modes.len(),
        });
    }
    Ok(modes)
}

/// An eigen-analysis that did not converge within its iteration cap.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModalError {
    #[error("{what} did not converge in {max_iterations} iterations; the matrices are likely ill-conditioned (check for extreme parameter ratios)")]
    NoConvergence {
        what: &'static str,
        max_iterations: usize,
    },
    #[error("expected exactly one rigid-body mode, found {found} near-zero eigenvalues; a shaft or mesh stiffness is probably too small relative to the others")]
    RigidBodyModes { found: usize },
}
