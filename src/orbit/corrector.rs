//! The corrector of the continuation: the scaled unknowns z = (x0, p) of a family of
//! periodic systems, the residual rows [x(T; x0, p) - x0; gauges] and their Jacobian (the
//! monodromy matrix and a parameter difference), the branch's tangent as the Jacobian's null
//! vector, and the chord iteration that corrects a predicted point on the arclength row or
//! with p held (Seydel, "Practical bifurcation and stability analysis", 2010, section 4.4).

use nalgebra::{DMatrix, DVector, SVector};

use super::multipliers::{floquet_multipliers, Multipliers};
use super::shooting::{flow, flow_with_monodromy, least_squares, ShootingOptions};
use super::PeriodicSystem;
use crate::solver::SolverStats;

/// Relative step of the forward difference in p, as a fraction of the parameter range.
const PARAMETER_DIFFERENCE: f64 = 1e-5;

/// The corrector is a chord iteration: it keeps the Jacobian of the last branch point (one
/// monodromy matrix and two parameter flows per point, not per iteration) while each step
/// shrinks the residual at least this much, and linearises afresh where it does not (a
/// contact change between the points makes the old Jacobian a poor one). Newton's
/// quadratic rate is traded for a linear one at a fifth of the cost per iteration (Seydel,
/// 2010, section 4.4; Deuflhard, 2004, section 2.1.4).
const CHORD_CONTRACTION: f64 = 0.25;

/// The scaled unknowns and the systems of the family.
pub(super) struct Problem<'f, F, const N: usize> {
    pub(super) family: &'f F,
    /// Scale of the residual rows (the system's own).
    pub(super) residual_scale: SVector<f64, N>,
    /// Scale of the unknowns x0: the residual's, widened so that the branch's first tangent
    /// weighs p as much as x0 (else a strongly speed-dependent orbit makes every arclength
    /// step a tiny step in p).
    pub(super) scale: SVector<f64, N>,
    pub(super) p_scale: f64,
    pub(super) opts: ShootingOptions,
    pub(super) stats: SolverStats,
}

/// The residual rows' Jacobian and the multipliers at one z.
pub(super) struct Linearised {
    pub(super) jacobian: DMatrix<f64>,
    pub(super) multipliers: Option<Multipliers>,
}

impl<F, S, const N: usize> Problem<'_, F, N>
where
    F: Fn(f64) -> Result<S, String> + Sync,
    S: PeriodicSystem<N>,
{
    pub(super) fn z_of(&self, x: &SVector<f64, N>, p: f64) -> DVector<f64> {
        DVector::from_fn(N + 1, |i, _| {
            if i < N {
                x[i] / self.scale[i]
            } else {
                p / self.p_scale
            }
        })
    }

    pub(super) fn split(&self, z: &DVector<f64>) -> (SVector<f64, N>, f64) {
        (
            SVector::from_fn(|i, _| z[i] * self.scale[i]),
            z[N] * self.p_scale,
        )
    }

    /// The residual rows at z, and x(T): one period's flow.
    fn residual(&mut self, z: &DVector<f64>) -> Result<(DVector<f64>, SVector<f64, N>), String> {
        let (x0, p) = self.split(z);
        let sys = (self.family)(p)?;
        let (xt, s) = flow(&sys, &x0, &self.opts)?;
        self.stats += s;
        let gauges = sys.gauges();
        let mut residual = DVector::<f64>::zeros(N + gauges.len());
        for i in 0..N {
            residual[i] = (xt[i] - x0[i]) / self.residual_scale[i];
        }
        for (g, c) in gauges.iter().enumerate() {
            residual[N + g] = c.dot(&x0) / c.component_mul(&self.scale).norm();
        }
        Ok((residual, xt))
    }

    /// The Jacobian at z, whose flow reached `xt`: the monodromy matrix for the x0 columns,
    /// a forward difference for the parameter's (its error, of order
    /// [`PARAMETER_DIFFERENCE`], only slows the chord a little).
    fn linearise<const M: usize>(
        &mut self,
        z: &DVector<f64>,
        xt: &SVector<f64, N>,
    ) -> Result<Linearised, String> {
        let (x0, p) = self.split(z);
        let sys = (self.family)(p)?;
        let dp = PARAMETER_DIFFERENCE * self.p_scale;
        // The monodromy matrix and the parameter's flow are independent: both at once on
        // the rayon pool (the continuation's points are not: this is its one parallel part).
        let (family, opts) = (self.family, self.opts);
        let (monodromy, moved) = rayon::join(
            || -> Result<_, String> {
                Ok(flow_with_monodromy::<S, N, M>(
                    &family(p)?,
                    &x0,
                    &opts.for_monodromy(),
                )?)
            },
            || -> Result<_, String> { Ok(flow(&family(p + dp)?, &x0, &opts)?) },
        );
        let ((_, phi, s), (up, s1)) = (monodromy?, moved?);
        self.stats += s;
        self.stats += s1;
        let gauges = sys.gauges();
        let rows = N + gauges.len();
        let mut jacobian = DMatrix::<f64>::zeros(rows, N + 1);
        for i in 0..N {
            let r = self.residual_scale[i];
            for j in 0..N {
                let m = phi[(i, j)] - if i == j { 1.0 } else { 0.0 };
                jacobian[(i, j)] = m * self.scale[j] / r;
            }
            jacobian[(i, N)] = (up[i] - xt[i]) / dp * self.p_scale / r;
        }
        for (g, c) in gauges.iter().enumerate() {
            let cs = c.component_mul(&self.scale);
            let norm = cs.norm();
            for j in 0..N {
                jacobian[(N + g, j)] = cs[j] / norm;
            }
        }
        Ok(Linearised {
            jacobian,
            multipliers: floquet_multipliers(&phi, sys.neutral_multipliers()),
        })
    }

    /// The Jacobian at z, its flow integrated first.
    pub(super) fn linearise_at<const M: usize>(
        &mut self,
        z: &DVector<f64>,
    ) -> Result<Linearised, String> {
        let (_, xt) = self.residual(z)?;
        self.linearise::<M>(z, &xt)
    }
}

/// The unit null vector of `j` ((rows) x (N + 1), rank N), oriented along `previous`.
pub(super) fn tangent(j: &DMatrix<f64>, previous: &DVector<f64>) -> DVector<f64> {
    let cols = j.ncols();
    // Pad to square so that the SVD returns the whole right singular basis.
    let rows = j.nrows().max(cols);
    let mut padded = DMatrix::<f64>::zeros(rows, cols);
    padded.view_mut((0, 0), (j.nrows(), cols)).copy_from(j);
    let svd = padded.svd(false, true);
    let v_t = svd.v_t.expect("v_t computed");
    let smallest = svd.singular_values.imin();
    let mut t = v_t.row(smallest).transpose();
    if t.dot(previous) < 0.0 {
        t = -t;
    }
    t
}

fn rms(v: &DVector<f64>) -> f64 {
    (v.norm_squared() / v.len().max(1) as f64).sqrt()
}

/// How a corrector converged.
pub(super) struct Corrected {
    pub(super) z: DVector<f64>,
    /// The linearisation at the converged point (the next corrector's chord).
    pub(super) lin: Linearised,
    pub(super) iterations: usize,
    /// Fresh linearisations the chord needed on the way (0: the held Jacobian served).
    pub(super) relinearised: usize,
}

/// The chord iteration from `predicted` on the residual rows plus the arclength row,
/// starting with the Jacobian `held` (the last point's), relinearised where the residual
/// stops shrinking by [`CHORD_CONTRACTION`]; the converged point is linearised once more for
/// its multipliers and the next tangent.
pub(super) fn correct<F, S, const N: usize, const M: usize>(
    problem: &mut Problem<'_, F, N>,
    predicted: &DVector<f64>,
    tau: &DVector<f64>,
    held: &DMatrix<f64>,
    iterations: usize,
) -> Option<Corrected>
where
    F: Fn(f64) -> Result<S, String> + Sync,
    S: PeriodicSystem<N>,
{
    let mut z = predicted.clone();
    let mut jacobian = held.clone();
    let mut relinearised = 0;
    let mut last_norm = f64::INFINITY;
    for iteration in 0..=iterations {
        let (residual, xt) = problem.residual(&z).ok()?;
        let norm = rms(&residual);
        if norm < problem.opts.tolerance {
            let lin = problem.linearise::<M>(&z, &xt).ok()?;
            return Some(Corrected {
                z,
                lin,
                iterations: iteration,
                relinearised,
            });
        }
        if iteration == iterations || !norm.is_finite() {
            return None;
        }
        if norm > CHORD_CONTRACTION * last_norm {
            jacobian = problem.linearise::<M>(&z, &xt).ok()?.jacobian;
            relinearised += 1;
        }
        last_norm = norm;
        let rows = jacobian.nrows();
        let mut a = DMatrix::<f64>::zeros(rows + 1, N + 1);
        a.view_mut((0, 0), (rows, N + 1)).copy_from(&jacobian);
        a.row_mut(rows).copy_from(&tau.transpose());
        let mut b = DVector::<f64>::zeros(rows + 1);
        b.rows_mut(0, rows).copy_from(&(-&residual));
        b[rows] = -tau.dot(&(&z - predicted));
        let dz = least_squares(a, &b)?;
        if !dz.iter().all(|v| v.is_finite()) {
            return None;
        }
        z += dz;
    }
    None
}

/// The orbit at p = `bound`, between the last point `(z, p)` inside the range and `outside`,
/// the first past it: the chord corrector from their linear interpolation, with p held.
pub(super) fn at_bound<F, S, const N: usize, const M: usize>(
    problem: &mut Problem<'_, F, N>,
    (z, p): (&DVector<f64>, f64),
    outside: &DVector<f64>,
    bound: f64,
    held: &DMatrix<f64>,
    iterations: usize,
) -> Option<Corrected>
where
    F: Fn(f64) -> Result<S, String> + Sync,
    S: PeriodicSystem<N>,
{
    let p_out = outside[N] * problem.p_scale;
    let share = if p_out != p {
        (bound - p) / (p_out - p)
    } else {
        0.0
    };
    let mut start = z + (outside - z) * share;
    start[N] = bound / problem.p_scale;
    // The constraint row picks out p: p stays at the bound.
    let mut hold_p = DVector::<f64>::zeros(N + 1);
    hold_p[N] = 1.0;
    correct::<F, S, N, M>(problem, &start, &hold_p, held, iterations)
}
