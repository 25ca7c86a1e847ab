//! Why a one-period map could not be made.

use crate::solver::Termination;

/// Why the one-period map could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransitionError {
    #[error("exact propagation needs a linear time-periodic gearbox (time-phased meshes, constant torques, no gear errors, no backlash)")]
    NotLinearPeriodic,
    #[error("the one-period integration of the transition matrix failed: {0}")]
    Integration(Termination),
}
