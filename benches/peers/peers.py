"""The seed gearbox (six DOF, seed eqs. 1-10) written again in Python, and the peers a
performance-minded user would pick instead of gearsweep: SciPy's RK45, a Dormand-Prince 5(4)
written under numba's @njit (SciPy's step control and quartic dense output), and Hairer's
DOP853 (C) called from numba through numbalsoda.

The equations are written here from the seed paper, not taken from gearsweep: the parameters
come from `gearsweep simulate --json` (the seed's Table 1 and the operating point), the
arithmetic is this file's. `check.py` compares one run of each against gearsweep.
"""

import contextlib
import json
import math
import os
import subprocess
import sys

import numpy as np

N_DOF = 6
N_STATE = 12

# Layout of the parameter vector p the right-hand sides read.
P_INERTIA = 0  # 6 inertias, kg m^2: driver, pinion 1, gear 1, pinion 2, gear 2, load
P_SHAFT_K = 6  # 3 shaft stiffnesses, N m/rad
P_SHAFT_C = 9  # 3 shaft dampings, N m s/rad
P_RADII = 12  # Rp1, Rg1, Rp2, Rg2, m
P_KM = 16  # mean mesh stiffnesses, N/m
P_KV = 18  # stiffness variation amplitudes, N/m
P_FM = 20  # mesh frequencies, Hz
P_TORQUE = 22  # driver and load torque, N m
P_LOAD_SINE = 24  # load torque history T_L (1 + a sin(2 pi f t + phi)): a, f (Hz), phi (rad)
# Or a load torque table T_L f(t) (gearsweep's `csv` profile), when its point count is not 0:
# the count, then the times (s) and the factors, MAX_TABLE slots each.
P_TABLE = 27
MAX_TABLE = 256
P_LEN = P_TABLE + 1 + 2 * MAX_TABLE


def seed_parameters(gearsweep, overrides=()):
    """The parameter vector and the initial state of the seed (with `key=value` overrides),
    from gearsweep's report of a short run."""
    cmd = [gearsweep, "simulate", "--preset", "seed", "--t-end", "0.5", "--json"]
    for o in overrides:
        cmd += ["--set", o]
    report = json.loads(subprocess.run(cmd, check=True, capture_output=True).stdout)
    return parameters_from_report(report)


def parameters_from_report(report):
    q = report["parameters"]
    op = report["operating_point"]
    p = np.zeros(P_LEN)
    names = ["driver", "pinion1", "gear1", "pinion2", "gear2", "load"]
    p[P_INERTIA : P_INERTIA + 6] = [q["inertia." + n] for n in names]
    p[P_SHAFT_K : P_SHAFT_K + 3] = [q[f"shaft{i}.stiffness"] for i in (1, 2, 3)]
    p[P_SHAFT_C : P_SHAFT_C + 3] = [q[f"shaft{i}.damping"] for i in (1, 2, 3)]
    m = q["module_mm"] * 1e-3
    teeth = [q["teeth.pinion1"], q["teeth.gear1"], q["teeth.pinion2"], q["teeth.gear2"]]
    p[P_RADII : P_RADII + 4] = [m * z / 2 for z in teeth]
    for i in (0, 1):
        km = q[f"mesh{i + 1}.stiffness"]
        p[P_KM + i] = km
        p[P_KV + i] = q[f"mesh{i + 1}.kv_ratio"] * km
    n1 = q["speed_rpm"]
    n2 = n1 * teeth[0] / teeth[1]
    p[P_FM] = teeth[0] * n1 / 60.0  # seed eq. 4
    p[P_FM + 1] = teeth[2] * n2 / 60.0
    p[P_TORQUE] = op["driver_torque_nm"]
    p[P_TORQUE + 1] = op["load_torque_nm"]
    nominal_load_speed = op["nominal_speeds_rad_s"][5]
    return p, static_state(p), nominal_load_speed


def static_state(p):
    """Static deflection under the torques (least-norm: the rigid rotation is free), zero
    speed deviations."""
    k = stiffness_matrix(p, [p[P_KM], p[P_KM + 1]])
    t = np.zeros(N_DOF)
    t[0], t[5] = p[P_TORQUE], -p[P_TORQUE + 1]
    q = np.linalg.lstsq(k, t, rcond=None)[0]
    return np.concatenate([q, np.zeros(N_DOF)])


def stiffness_matrix(p, km):
    k = np.zeros((N_DOF, N_DOF))
    for i, (a, b) in enumerate([(0, 1), (2, 3), (4, 5)]):
        s = p[P_SHAFT_K + i]
        k[a, a] += s
        k[b, b] += s
        k[a, b] -= s
        k[b, a] -= s
    rp1, rg1, rp2, rg2 = p[P_RADII : P_RADII + 4]
    for g, kk in ((np.array([0, rp1, -rg1, 0, 0, 0]), km[0]), (np.array([0, 0, 0, rp2, -rg2, 0]), km[1])):
        k += kk * np.outer(g, g)
    return k


def rhs_python(t, x, p):
    """Seed eqs. (1)-(10) as SciPy calls them (a new array per call)."""
    d = np.empty(N_STATE)
    _rhs_into(t, x, p, d)
    return d


def window_times(t_end, fs, nfft):
    """The last nfft samples of the 20 kHz grid up to t_end, as gearsweep's window."""
    count = int(math.floor(t_end * fs * (1 + 1e-12))) + 1
    k = np.arange(count - nfft, count)
    return k / fs


def amplitude_at(signal, fs, f):
    """Hann-windowed DTFT at exactly f, weighted mean removed, amplitude-corrected."""
    n = len(signal)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    mean = np.dot(w, signal) / w.sum()
    z = np.exp(-2j * np.pi * f * np.arange(n) / fs)
    return abs(np.dot(z, (signal - mean) * w)) * 2.0 / w.sum()


def line_amplitudes(load_speed, p, fs):
    fm1, fm2 = p[P_FM], p[P_FM + 1]
    return {name: amplitude_at(load_speed, fs, f) for name, f in (("f_m1", fm1), ("f_m2", fm2), ("2f_m2", 2 * fm2))}


# ---------------------------------------------------------------- SciPy


def scipy_rk45(p, x0, t_end, t_eval, rtol, atol):
    from scipy.integrate import solve_ivp

    sol = solve_ivp(rhs_python, (0.0, t_end), x0, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol, args=(p,))
    if sol.status != 0:
        raise RuntimeError(sol.message)
    return sol.y.T, sol.nfev


# ---------------------------------------------------------------- numba

_NUMBA = None


def numba_kernels():
    """Compiles (once) and returns the numba right-hand side, the Dormand-Prince driver and
    the numbalsoda callback; None entries for packages that are missing."""
    global _NUMBA
    if _NUMBA is not None:
        return _NUMBA
    from numba import njit, prange

    rhs = njit(cache=True, fastmath=False)(_rhs_into)
    dp = _make_dormand_prince(njit, rhs)
    sweep_dp = _make_sweep(njit, prange, dp)
    dop = None
    try:
        import numbalsoda  # noqa: F401
        from numba import cfunc, carray
        from numbalsoda import lsoda_sig, dop853

        @cfunc(lsoda_sig)
        def rhs_c(t, u, du, p):
            x = carray(u, (N_STATE,))
            d = carray(du, (N_STATE,))
            q = carray(p, (P_LEN,))
            rhs(t, x, q, d)

        dop = (rhs_c.address, dop853, _make_sweep_dop853(njit, prange, dop853, rhs_c.address))
    except ImportError:
        pass
    _NUMBA = (rhs, dp, sweep_dp, dop)
    return _NUMBA


def _rhs_into(t, x, p, d):
    """Seed eqs. (1)-(10) into d: x = [angles, speed deviations] of driver, P1, G1, P2, G2,
    load; p laid out as P_* above (with an optional sinusoidal load torque history)."""
    k1 = p[16] - p[18] * math.cos(2.0 * math.pi * p[20] * t)  # seed eq. 3
    k2 = p[17] - p[19] * math.cos(2.0 * math.pi * p[21] * t)
    w1 = k1 * (p[12] * x[1] - p[13] * x[2])  # seed eqs. 1-2
    w2 = k2 * (p[14] * x[3] - p[15] * x[4])
    tau1 = p[6] * (x[0] - x[1]) + p[9] * (x[6] - x[7])
    tau2 = p[7] * (x[2] - x[3]) + p[10] * (x[8] - x[9])
    tau3 = p[8] * (x[4] - x[5]) + p[11] * (x[10] - x[11])
    for i in range(6):
        d[i] = x[6 + i]
    d[6] = (p[22] - tau1) / p[0]
    d[7] = (tau1 - w1 * p[12]) / p[1]
    d[8] = (w1 * p[13] - tau2) / p[2]
    d[9] = (tau2 - w2 * p[14]) / p[3]
    d[10] = (w2 * p[15] - tau3) / p[4]
    n = int(p[P_TABLE])
    if n == 0:
        # gearsweep's `sinusoid` torque profile; a = 0 (the seed) leaves T_L exactly constant.
        t_load = p[23] * (1.0 + p[24] * math.sin(2.0 * math.pi * p[25] * t + p[26]))
    else:
        # gearsweep's `csv` profile: linear between the points, held beyond them. i is the
        # number of points at or before t (Rust's partition_point), by bisection.
        times, factors = P_TABLE + 1, P_TABLE + 1 + MAX_TABLE
        lo, hi = 0, n
        while lo < hi:
            mid = (lo + hi) // 2
            if p[times + mid] <= t:
                lo = mid + 1
            else:
                hi = mid
        if lo == 0:
            f = p[factors]
        elif lo == n:
            f = p[factors + n - 1]
        else:
            w = (t - p[times + lo - 1]) / (p[times + lo] - p[times + lo - 1])
            f = p[factors + lo - 1] + w * (p[factors + lo] - p[factors + lo - 1])
        t_load = p[23] * f
    d[11] = (tau3 - t_load) / p[5]


# Dormand-Prince 5(4) (SciPy _ivp/rk.py RK45): tableau, error weights, dense-output matrix.
DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
DP_A = np.array(
    [
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
DP_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
DP_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
DP_P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)


def _make_dormand_prince(njit, rhs):
    C, A, B, E, P = DP_C, DP_A, DP_B, DP_E, DP_P

    @njit(cache=True)
    def norm(e, y, y_new, rtol, atol):
        s = 0.0
        for i in range(N_STATE):
            sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
            s += (e[i] / sc) ** 2
        return math.sqrt(s / N_STATE)

    @njit(cache=True)
    def integrate(p, y0, t_end, t_out, rtol, atol):
        """SciPy's RK45 (step control, first step, quartic dense output) on the seed."""
        n_out = t_out.shape[0]
        out = np.empty((n_out, N_STATE))
        k = np.empty((7, N_STATE))
        y = y0.copy()
        y_new = np.empty(N_STATE)
        ys = np.empty(N_STATE)
        f = np.empty(N_STATE)
        t = 0.0
        rhs(t, y, p, f)
        nfev = 1
        # select_initial_step (Hairer, Norsett, Wanner II.4), as SciPy.
        d0 = 0.0
        d1 = 0.0
        for i in range(N_STATE):
            sc = atol + abs(y[i]) * rtol
            d0 += (y[i] / sc) ** 2
            d1 += (f[i] / sc) ** 2
        d0 = math.sqrt(d0 / N_STATE)
        d1 = math.sqrt(d1 / N_STATE)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        for i in range(N_STATE):
            ys[i] = y[i] + h0 * f[i]
        rhs(t + h0, ys, p, k[1])
        nfev += 1
        d2 = 0.0
        for i in range(N_STATE):
            sc = atol + abs(y[i]) * rtol
            d2 += ((k[1][i] - f[i]) / sc) ** 2
        d2 = math.sqrt(d2 / N_STATE) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
        h_abs = min(100 * h0, h1)
        j = 0
        while j < n_out and t_out[j] <= t:
            out[j] = y
            j += 1
        steps = 0
        while t < t_end:
            rejected = False
            while True:
                t_new = min(t + h_abs, t_end)
                h = t_new - t
                for i in range(N_STATE):
                    k[0][i] = f[i]
                for s in range(1, 6):
                    for i in range(N_STATE):
                        acc = 0.0
                        for m in range(s):
                            acc += A[s, m] * k[m][i]
                        ys[i] = y[i] + h * acc
                    rhs(t + C[s] * h, ys, p, k[s])
                for i in range(N_STATE):
                    acc = 0.0
                    for m in range(6):
                        acc += B[m] * k[m][i]
                    y_new[i] = y[i] + h * acc
                rhs(t + h, y_new, p, k[6])
                nfev += 6
                err = np.empty(N_STATE)
                for i in range(N_STATE):
                    acc = 0.0
                    for m in range(7):
                        acc += E[m] * k[m][i]
                    err[i] = h * acc
                en = norm(err, y, y_new, rtol, atol)
                if en < 1.0:
                    fac = 10.0 if en == 0.0 else min(10.0, 0.9 * en ** -0.2)
                    if rejected:
                        fac = min(1.0, fac)
                    break
                h_abs *= max(0.2, 0.9 * en ** -0.2)
                rejected = True
            # Dense output at the grid points in (t, t_new].
            while j < n_out and t_out[j] <= t_new:
                x = (t_out[j] - t) / h
                for i in range(N_STATE):
                    acc = 0.0
                    for m in range(7):
                        q = 0.0
                        xp = x
                        for r in range(4):
                            q += P[m, r] * xp
                            xp *= x
                        acc += k[m][i] * q
                    out[j, i] = y[i] + h * acc
                j += 1
            t = t_new
            for i in range(N_STATE):
                y[i] = y_new[i]
                f[i] = k[6][i]
            h_abs *= fac
            steps += 1
        return out, nfev

    return integrate


def _make_sweep(njit, prange, integrate):
    @njit(parallel=True, cache=False)
    def sweep(params, y0s, t_end, t_out, rtol, atol, fs, freqs):
        """Runs every variant (rows of params) and returns its load-speed amplitudes at freqs."""
        n = params.shape[0]
        amps = np.empty((n, freqs.shape[0]))
        for v in prange(n):
            out, _ = integrate(params[v], y0s[v], t_end, t_out, rtol, atol)
            amps[v] = _amplitudes(out[:, 11], fs, freqs)
        return amps

    return sweep


def _make_sweep_dop853(njit, prange, dop853, address):
    @njit(parallel=True, cache=False)
    def sweep(params, y0s, t_out, rtol, atol, fs, freqs):
        n = params.shape[0]
        amps = np.empty((n, freqs.shape[0]))
        for v in prange(n):
            out, _ = dop853(address, y0s[v], t_out, params[v], rtol, atol, 1_000_000_000)
            amps[v] = _amplitudes(out[1:, 11], fs, freqs)
        return amps

    return sweep


def _amplitudes_impl(x, fs, freqs):
    n = x.shape[0]
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    mean = np.dot(w, x) / w.sum()
    res = np.empty(freqs.shape[0])
    for j in range(freqs.shape[0]):
        re = 0.0
        im = 0.0
        for i in range(n):
            ang = -2 * np.pi * freqs[j] * i / fs
            v = (x[i] - mean) * w[i]
            re += v * math.cos(ang)
            im += v * math.sin(ang)
        res[j] = math.sqrt(re * re + im * im) * 2.0 / w.sum()
    return res


try:
    from numba import njit as _njit

    _amplitudes = _njit(cache=True)(_amplitudes_impl)
except ImportError:  # SciPy-only use
    _amplitudes = _amplitudes_impl


def with_load_sine(p, amplitude, frequency_hz, phase_rad=0.0):
    """p (or each row of p) with the load torque history 1 + a sin(2 pi f t + phi)."""
    q = np.array(p, dtype=float, copy=True)
    q[..., P_LOAD_SINE] = amplitude
    q[..., P_LOAD_SINE + 1] = frequency_hz
    q[..., P_LOAD_SINE + 2] = phase_rad
    return q


def load_sine_axis(amplitude, frequency_hz, phase_rad=0.0):
    """The same history as a gearsweep study axis."""
    return (
        "[[axis]]\ntorque = \"load\"\n"
        f'profiles = [{{ kind = "sinusoid", amplitude = {amplitude}, frequency_hz = {frequency_hz}, phase_rad = {phase_rad} }}]\n'
    )


@contextlib.contextmanager
def c_stdout_silenced():
    """Hairer's DOP853 (C, in numbalsoda) prints "the problem seems to become stiff" to the
    process's stdout under the CSV history (a warning: it integrates on). Kept out of the
    printed tables. C's own stdout buffer is flushed before the descriptor is restored:
    when stdout is a file it is fully buffered, and the warnings would reach the file at
    exit."""
    import ctypes

    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    libc.fflush(None)
    saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        yield
    finally:
        libc.fflush(None)
        os.dup2(saved, 1)
        os.close(null)
        os.close(saved)


def python_stdout_only():
    """Sends the process's standard output (file descriptor 1) to /dev/null for good, and
    Python's prints to a copy of it: Hairer's DOP853 warnings come from C++ streams whose
    buffers are flushed at exit, past any redirection around the calls."""
    sys.stdout.flush()
    keep = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.close(null)
    sys.stdout = os.fdopen(keep, "w", buffering=1)


def gust_table(t_end):
    """A load torque history as a table, every 20 ms to past `t_end`: gust-like, the sum of
    slow and faster swings (factor about 1 +- 8 %). Deterministic, so every tool reads the
    same points."""
    times = np.arange(0.0, t_end + 0.5, 0.02)
    assert len(times) <= MAX_TABLE
    factors = 1.0 + 0.05 * np.sin(2 * np.pi * 3.1 * times) + 0.03 * np.sin(2 * np.pi * 11.3 * times + 1.0)
    return times, factors


def write_table_csv(path, times, factors):
    """The table as gearsweep's `csv` profile reads it (`time_s,factor` rows), to the digits
    that round-trip."""
    with open(path, "w") as f:
        f.write("time_s,factor\n")
        for t, v in zip(times, factors):
            f.write(f"{float(t)!r},{float(v)!r}\n")


def read_table_csv(path):
    """The (times, factors) of a `time_s,factor` file: what the peers integrate is what the
    file holds, as gearsweep reads it."""
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return rows[:, 0], rows[:, 1]


def with_load_table(p, times, factors):
    """p (or each row of p) with the load torque table; the table must hold at most MAX_TABLE
    points."""
    q = np.array(p, dtype=float, copy=True)
    n = len(times)
    assert n <= MAX_TABLE
    q[..., P_TABLE] = n
    q[..., P_TABLE + 1 : P_TABLE + 1 + n] = times
    q[..., P_TABLE + 1 + MAX_TABLE : P_TABLE + 1 + MAX_TABLE + n] = factors
    return q


def load_table_axis(csv_path):
    """The table as a gearsweep study axis (`csv_path` absolute)."""
    return f'[[axis]]\ntorque = "load"\nprofiles = [{{ kind = "csv", path = "{csv_path}" }}]\n'


def gearsweep_study_lines(gearsweep, study_text, names=("f_m1", "f_m2", "2f_m2")):
    """Runs a one-variant gearsweep study and returns its windowed_amp_ columns (needs
    pyarrow): the windowed transform at each line, what `line_amplitudes` computes for the
    peers. The study's amp_ columns are least-squares fits, another quantity (issue 40)."""
    import glob
    import tempfile

    import pyarrow.parquet as pq

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "one.toml")
        with open(path, "w") as f:
            f.write(study_text)
        out = os.path.join(d, "out")
        subprocess.run([gearsweep, "run", path, "--out", out, "--quiet"], check=True, capture_output=True)
        row = pq.read_table(sorted(glob.glob(os.path.join(out, "variants", "*.parquet")))).to_pylist()[0]
    assert row["status"] == "ok", row["status_reason"]
    return {n: row[f"windowed_amp_{n}"] for n in names}
