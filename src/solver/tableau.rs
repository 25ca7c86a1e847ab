//! Butcher tableaus as data.

/// An explicit Runge-Kutta pair with an embedded error estimate and a polynomial interpolant.
///
/// `S` stages advance the solution; the estimate and the interpolant also use the derivative
/// at the new point (first-same-as-last), so `e` and `p` have `K = S + 1` rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RkTableau<const S: usize, const K: usize, const D: usize> {
    pub name: &'static str,
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the embedded error estimate (its exponent sets the step control).
    pub error_estimator_order: u32,
    /// Nodes c_i.
    pub c: [f64; S],
    /// Runge-Kutta matrix a_ij (strictly lower triangular).
    pub a: [[f64; S]; S],
    /// Weights b_i.
    pub b: [f64; S],
    /// Error weights e_i = b_i - b*_i, including the FSAL stage.
    pub e: [f64; K],
    /// Dense-output coefficients: y(t + x h) = y + h sum_k K_k sum_j p_kj x^(j+1).
    pub p: [[f64; D]; K],
}

/// Dormand and Prince, "A family of embedded Runge-Kutta formulae", J. Comp. Appl. Math. 6
/// (1980); the coefficients, error weights and dense output as in SciPy's `RK45`.
pub const DORMAND_PRINCE_54: RkTableau<6, 7, 4> = RkTableau {
    name: "Dormand-Prince 5(4)",
    order: 5,
    error_estimator_order: 4,
    c: [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0],
    a: [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
    ],
    b: [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    e: [
        -71.0 / 57600.0,
        0.0,
        71.0 / 16695.0,
        -71.0 / 1920.0,
        17253.0 / 339200.0,
        -22.0 / 525.0,
        1.0 / 40.0,
    ],
    p: [
        [
            1.0,
            -8048581381.0 / 2820520608.0,
            8663915743.0 / 2820520608.0,
            -12715105075.0 / 11282082432.0,
        ],
        [0.0, 0.0, 0.0, 0.0],
        [
            0.0,
            131558114200.0 / 32700410799.0,
            -68118460800.0 / 10900136933.0,
            87487479700.0 / 32700410799.0,
        ],
        [
            0.0,
            -1754552775.0 / 470086768.0,
            14199869525.0 / 1410260304.0,
            -10690763975.0 / 1880347072.0,
        ],
        [
            0.0,
            127303824393.0 / 49829197408.0,
            -318862633887.0 / 49829197408.0,
            701980252875.0 / 199316789632.0,
        ],
        [
            0.0,
            -282668133.0 / 205662961.0,
            2019193451.0 / 616988883.0,
            -1453857185.0 / 822651844.0,
        ],
        [
            0.0,
            40617522.0 / 29380423.0,
            -110615467.0 / 29380423.0,
            69997945.0 / 29380423.0,
        ],
    ],
};
