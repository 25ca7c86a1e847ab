//! Whether a design meets an `[optimize]` section's constraints: the box [-1, 1]^d of the
//! scaled variables, the linear budgets and the critical resonance margin. One test for the
//! Kriging search (natural frequencies from the modal model) and for a brute-force dataset
//! read back (natural frequencies from its columns).

use super::OptimizeSpec;

/// Slack of the box and budget tests, relative: designs on a face count as inside.
const SLACK: f64 = 1e-12;

/// The constraints, with the budgets scaled once.
pub struct Constraints<'a> {
    spec: &'a OptimizeSpec,
    linear: Vec<(Vec<f64>, f64)>,
}

impl<'a> Constraints<'a> {
    pub fn of(spec: &'a OptimizeSpec) -> Constraints<'a> {
        Constraints {
            spec,
            linear: spec.scaled_constraints(),
        }
    }

    /// Inside the box and within every budget.
    pub(crate) fn within_budgets(&self, u: &[f64]) -> bool {
        let in_box = u.iter().all(|x| (-1.0 - SLACK..=1.0 + SLACK).contains(x));
        in_box
            && self.linear.iter().all(|(row, b)| {
                let lhs: f64 = row.iter().zip(u).map(|(a, x)| a * x).sum();
                lhs <= b + SLACK * b.abs().max(1.0)
            })
    }

    /// Every held mode of the design at `u` at least the margin from every excitation (NaN
    /// frequencies: not).
    pub(crate) fn clear_of_resonance(&self, u: &[f64], natural_hz: &[f64]) -> bool {
        self.spec.margin_at(u, natural_hz).margin >= self.spec.resonance.margin
    }
}
