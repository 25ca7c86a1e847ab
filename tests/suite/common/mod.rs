//! Helpers shared by the integration tests: the seed gearbox and exact solutions of the
//! time-invariant (kv = 0) system.
#![allow(dead_code)]

pub mod clearance;
pub mod dataset;

use std::path::PathBuf;
use std::process::{Command, Output};

use nalgebra::DMatrix;

use gearsweep::model::{Gearbox, ParamKey, Preset, State, N_STATE};

/// The seed gearbox with kv/km set.
pub fn seed_with_kv(kv_ratio: f64) -> Gearbox {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::MeshKvRatioBoth, kv_ratio);
    p.validate().expect("seed parameters are valid")
}

/// A start away from equilibrium, so the free response excites every mode.
pub fn disturbed_state(g: &Gearbox) -> State {
    let mut x = g.initial_state();
    x[6 + 1] += 2.0; // pinion 1 speed, rad/s
    x[6 + 5] -= 1.5; // load speed, rad/s
    x[2] += 1e-4; // gear 1 angle, rad
    x
}

/// Exact solution of x' = A x + b (kv = 0) at time t from x0 at 0, through the matrix
/// exponential of the augmented system [[A, b], [0, 0]] (no inverse of the singular A).
pub struct ExactLti {
    augmented: DMatrix<f64>,
}

impl ExactLti {
    pub fn new(g: &Gearbox) -> ExactLti {
        let a = g.state_matrix(0.0);
        let b = g.forcing_vector();
        let mut m = DMatrix::<f64>::zeros(N_STATE + 1, N_STATE + 1);
        for i in 0..N_STATE {
            for j in 0..N_STATE {
                m[(i, j)] = a[(i, j)];
            }
            m[(i, N_STATE)] = b[i];
        }
        ExactLti { augmented: m }
    }

    /// State at time t (relative to the start) from x0.
    pub fn at(&self, x0: &State, t: f64) -> State {
        let e = (&self.augmented * t).exp();
        let mut z = nalgebra::DVector::<f64>::zeros(N_STATE + 1);
        z.rows_mut(0, N_STATE).copy_from(x0);
        z[N_STATE] = 1.0;
        let r = e * z;
        State::from_fn(|i, _| r[i])
    }
}

/// RMS of e ./ scale, the solvers' error norm.
pub fn rms_scaled(e: &State, scale: &State) -> f64 {
    let s: f64 = (0..N_STATE).map(|i| (e[i] / scale[i]).powi(2)).sum();
    (s / N_STATE as f64).sqrt()
}

/// Max-norm difference.
pub fn max_diff(a: &State, b: &State) -> f64 {
    (a - b).amax()
}

/// The binary under test: `GEARSWEEP_BIN` when set (another build, to see a test fail before
/// its fix), else this build's.
pub fn bin() -> String {
    std::env::var("GEARSWEEP_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_gearsweep").into())
}

/// Runs the `gearsweep` binary with `args`.
pub fn gearsweep(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("binary runs")
}

/// Asserts that the gearbox's exact Jacobian at (t, x) matches central differences of its
/// right-hand side (steps suited to angles, rad, and speeds, rad/s), column by column.
pub fn assert_jacobian_matches_differences(g: &Gearbox, t: f64, x: &State, context: &str) {
    use gearsweep::solver::OdeSystem;
    let j = g.jacobian(t, x);
    for col in 0..N_STATE {
        let h = if col < N_STATE / 2 { 1e-9 } else { 1e-5 };
        let (mut up, mut down) = (*x, *x);
        up[col] += h;
        down[col] -= h;
        let fd = (g.rhs(t, &up) - g.rhs(t, &down)) / (2.0 * h);
        let scale = j.column(col).amax().max(1.0);
        for row in 0..N_STATE {
            assert!(
                (fd[row] - j[(row, col)]).abs() < 1e-5 * scale,
                "{context}, t {t}: J[{row},{col}] {} vs {}",
                j[(row, col)],
                fd[row]
            );
        }
    }
}

/// A fresh, empty scratch folder `gearsweep-<what>-<pid>-<name>` in the temporary directory.
pub fn scratch(what: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-{what}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A run's standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
