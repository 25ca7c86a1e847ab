"""One run of each peer against gearsweep: the same equations give the same spectrum lines.

    python3 benches/peers/check.py --gearsweep target/release/gearsweep [--t-end 3]

Prints the amplitudes at f_m1, f_m2 and 2 f_m2 from gearsweep (method auto and rk45), SciPy
RK45, the numba Dormand-Prince and numbalsoda's DOP853, and exits 1 if any differs from
gearsweep's RK45 by more than 1e-5 relative (exit 3 when numba is not installed, so the
caller can skip). All at rtol 1e-6, atol 1e-9, 20 kHz, the last 8192 samples.
"""

import argparse
import json
import subprocess
import sys
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    import numpy as np
    import numba  # noqa: F401

    import peers
except ImportError as e:
    print(f"{e.name} is not installed: pip install -r benches/peers/requirements.txt", file=sys.stderr)
    sys.exit(3)

FS = 20_000.0
NFFT = 8192
TOLERANCE = 1e-5


def gearsweep_lines(binary, t_end, method):
    cmd = [binary, "simulate", "--preset", "seed", "--t-end", str(t_end), "--method", method, "--json"]
    r = json.loads(subprocess.run(cmd, check=True, capture_output=True).stdout)
    # The windowed transform at the line, as the peers' line_amplitudes computes it (the
    # `amplitude` beside it is the lines' least-squares fit, another quantity).
    by_name = {c["name"]: c["windowed_amplitude"] for c in r["characteristic_frequencies"]}
    return {n: by_name[n] for n in ("f_m1", "f_m2", "2f_m2")}, r


# The torque-history case: the load torque 1 + 5 % sin(2 pi 7 Hz t + 0.3), as a study axis.
LOAD_SINE = (0.05, 7.0, 0.3)


def torque_history_check(gearsweep, label, axis, q, x0, nominal, t_end, dp, dop):
    """The peers under the load torque history of parameters `q` against a one-variant
    gearsweep study with the same history as `axis` (integrated by RK45: the gearbox is then
    not periodic); returns the worst relative difference."""
    study = (
        f"[study]\nname = \"peer-check\"\n{axis}"
        f"[simulation]\nt_end = {t_end}\nmethod = \"rk45\"\n[output]\nspectra = \"none\"\n"
    )
    ref = peers.gearsweep_study_lines(gearsweep, study)
    t_out = peers.window_times(t_end, FS, NFFT)
    rows = {}
    out, _ = dp(q, x0, t_end, t_out, 1e-6, 1e-9)
    rows["numba Dormand-Prince"] = peers.line_amplitudes(nominal + out[:, 11], q, FS)
    if dop is not None:
        address, dop853, _ = dop
        with peers.c_stdout_silenced():
            usol, ok = dop853(address, x0, np.concatenate([[0.0], t_out]), q, 1e-6, 1e-9, 1_000_000_000)
        assert ok, "DOP853 failed"
        rows["numbalsoda DOP853"] = peers.line_amplitudes(nominal + usol[1:, 11], q, FS)
    print(f"with the load torque {label}:")
    print(f"{'gearsweep rk45 (study)':24} " + " ".join(f"{ref[n]:14.9f}" for n in ref))
    worst = 0.0
    for name, lines in rows.items():
        rel = max(abs(lines[n] / ref[n] - 1.0) for n in ref)
        worst = max(worst, rel)
        print(f"{name:24} " + " ".join(f"{lines[n]:14.9f}" for n in ref) + f"   max rel diff {rel:.1e}")
    return worst


def torque_history_checks(gearsweep, p, x0, nominal, t_end, dp, dop):
    """The sinusoid and the CSV table (written to a file all tools read), each checked."""
    import tempfile

    a, f, phi = LOAD_SINE
    sine = f"1 + {a} sin(2 pi {f} Hz t + {phi})"
    worst = torque_history_check(
        gearsweep, sine, peers.load_sine_axis(*LOAD_SINE), peers.with_load_sine(p, *LOAD_SINE),
        x0, nominal, t_end, dp, dop,
    )
    times, factors = peers.gust_table(t_end)
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "gusts.csv")
        peers.write_table_csv(csv, times, factors)
        q = peers.with_load_table(p, *peers.read_table_csv(csv))
        worst = max(worst, torque_history_check(
            gearsweep, f"table of {len(times)} points (csv)", peers.load_table_axis(csv), q,
            x0, nominal, t_end, dp, dop,
        ))
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gearsweep", required=True)
    ap.add_argument("--t-end", type=float, default=3.0)
    ap.add_argument("--scipy", action="store_true", help="also run SciPy (slow: ~1 min per simulated second)")
    a = ap.parse_args()
    p, x0, nominal = peers.seed_parameters(a.gearsweep)
    rows = {}
    rows["gearsweep rk45"], report = gearsweep_lines(a.gearsweep, a.t_end, "rk45")
    rows["gearsweep auto"], _ = gearsweep_lines(a.gearsweep, a.t_end, "auto")
    t_out = peers.window_times(a.t_end, FS, NFFT)
    rhs, dp, _, dop = peers.numba_kernels()
    out, _ = dp(p, x0, a.t_end, t_out, 1e-6, 1e-9)
    rows["numba Dormand-Prince"] = peers.line_amplitudes(nominal + out[:, 11], p, FS)
    if dop is not None:
        address, dop853, _ = dop
        t_eval = np.concatenate([[0.0], t_out])
        usol, ok = dop853(address, x0, t_eval, p, 1e-6, 1e-9, 1_000_000_000)
        assert ok, "DOP853 failed"
        rows["numbalsoda DOP853"] = peers.line_amplitudes(nominal + usol[1:, 11], p, FS)
    if a.scipy:
        y, _ = peers.scipy_rk45(p, x0, a.t_end, t_out, 1e-6, 1e-9)
        rows["SciPy RK45"] = peers.line_amplitudes(nominal + y[:, 11], p, FS)
    # The equations themselves: the static state is an equilibrium of the mean-stiffness
    # model (no angular acceleration anywhere), and its mesh deflections are gearsweep's.
    mean = p.copy()
    mean[peers.P_KV : peers.P_KV + 2] = 0.0
    d = np.empty(peers.N_STATE)
    rhs(0.0, x0, mean, d)
    torque_scale = p[peers.P_TORQUE + 1]
    imbalance = max(abs(d[6 + i] * p[peers.P_INERTIA + i]) for i in range(6)) / torque_scale
    print(f"static state: largest torque imbalance {imbalance:.1e} of the load torque")
    ref = rows["gearsweep rk45"]
    worst = 0.0
    print(f"{'':24} " + " ".join(f"{n:>14}" for n in ref))
    for name, lines in rows.items():
        rel = max(abs(lines[n] / ref[n] - 1.0) for n in ref)
        worst = max(worst, rel)
        print(f"{name:24} " + " ".join(f"{lines[n]:14.9f}" for n in ref) + f"   max rel diff {rel:.1e}")
    static = report["static_loads"]["mesh_deflection"]
    delta = [p[12] * x0[1] - p[13] * x0[2], p[14] * x0[3] - p[15] * x0[4]]
    gap = max(abs(delta[i] / static[i] - 1) for i in range(2))
    print(f"static mesh deflections {delta} vs gearsweep {static}: rel diff {gap:.1e}")
    worst = max(worst, torque_history_checks(a.gearsweep, p, x0, nominal, a.t_end, dp, dop))
    if worst > TOLERANCE or gap > 1e-9 or imbalance > 1e-9:
        print(f"FAIL: a peer differs from gearsweep by more than {TOLERANCE:g}", file=sys.stderr)
        return 1
    print(f"all within {TOLERANCE:g} of gearsweep rk45")
    return 0


if __name__ == "__main__":
    sys.exit(main())
