"""Times gearsweep and its peers side by side, interleaved, and prints medians and ratios.

    pip install -r benches/peers/requirements.txt
    cargo build --release
    python3 benches/peers/run.py --gearsweep target/release/gearsweep [--rounds 3] [--variants 1000]

Four works, every tool at rtol 1e-6, atol 1e-9, 20 kHz output, the analysed window the last
8192 samples:
  1. the seed, 100 s simulated, one core: integration time (gearsweep's own `solver.wall_s`,
     the peers' call; numba's JIT compile excluded by a warm-up). SciPy runs 2 s and is
     scaled to 100 s (it would take minutes). 1b: the same under the sinusoidal load torque
     of work 3, gearsweep timed as a whole one-variant study process.
  2. a sweep of N seed-sized variants of 2 s (bench-10k's axes: shaft 1 and 3 stiffness
     +-20 %, kv_ratio 0.1-0.2) at 1 and 2 threads: gearsweep `run` (every metric, Parquet
     written) against numba `prange` sweeps returning the three spectrum lines only.
  3. the same sweep under a sinusoidal load torque history, and
  4. under a CSV table of load torque (a gust-like history every 20 ms, written to a file
     that gearsweep's study names and the peers read): every tool integrates.
Rounds interleave the tools, so a noisy machine's slow spells fall on all of them.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

import peers  # noqa: E402

FS = 20_000.0
NFFT = 8192
RTOL, ATOL = 1e-6, 1e-9


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()}, load {load:.2f} at start"


def gearsweep_single(binary, method, t_end=100.0):
    cmd = [binary, "simulate", "--preset", "seed", "--t-end", str(t_end), "--method", method, "--json"]
    started = time.perf_counter()
    r = json.loads(subprocess.run(cmd, check=True, capture_output=True).stdout)
    process = time.perf_counter() - started
    return r["solver"]["wall_s"], process, r["solver"]["rhs_evals"]


def study_text(n):
    return f"""[study]
name = "peers-sweep"
[[axis]]
key = "shaft1.stiffness"
from = 6.56e3
to = 9.84e3
[[axis]]
key = "shaft3.stiffness"
from = 10.08e3
to = 15.12e3
[[axis]]
key = "mesh.kv_ratio"
from = 0.1
to = 0.2
[sampling]
method = "lhs"
samples = {n}
[simulation]
t_end = 2.0
"""


# The torque-history sweep's load torque: 1 + 5 % sin(2 pi 7 Hz t + 0.3) (check.py's case).
LOAD_SINE = (0.05, 7.0, 0.3)


def gearsweep_sweep(binary, n, threads, method, extra=""):
    with tempfile.TemporaryDirectory() as d:
        study = os.path.join(d, "study.toml")
        with open(study, "w") as f:
            f.write(study_text(n).replace("t_end = 2.0", f't_end = 2.0\nmethod = "{method}"') + extra)
        out = os.path.join(d, "out")
        started = time.perf_counter()
        subprocess.run([binary, "run", study, "--out", out, "--threads", str(threads)], check=True, capture_output=True)
        return n / (time.perf_counter() - started)


def peer_variants(p, n, seed=1):
    rng = np.random.default_rng(seed)
    params = np.tile(p, (n, 1))
    params[:, peers.P_SHAFT_K] = rng.uniform(6.56e3, 9.84e3, n)
    params[:, peers.P_SHAFT_K + 2] = rng.uniform(10.08e3, 15.12e3, n)
    kv = rng.uniform(0.1, 0.2, n)
    params[:, peers.P_KV] = kv * params[:, peers.P_KM]
    params[:, peers.P_KV + 1] = kv * params[:, peers.P_KM + 1]
    y0s = np.array([peers.static_state(row) for row in params])
    return params, y0s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gearsweep", required=True)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--variants", type=int, default=1000)
    ap.add_argument("--skip-sweep", action="store_true")
    a = ap.parse_args()
    peers.python_stdout_only()
    import numba

    p, x0, _ = peers.seed_parameters(a.gearsweep)
    _, dp, sweep_dp, dop = peers.numba_kernels()
    if dop is None:
        sys.exit("numbalsoda is not installed: pip install -r benches/peers/requirements.txt")
    address, dop853, sweep_dop = dop
    t_out = peers.window_times(100.0, FS, NFFT)
    t_eval = np.concatenate([[0.0], t_out])
    # Warm-ups: JIT compile outside the timings.
    dp(p, x0, 0.01, peers.window_times(0.01, FS, 16), RTOL, ATOL)
    dop853(address, x0, np.array([0.0, 0.01]), p, RTOL, ATOL, 1_000_000_000)
    print(f"machine: {machine()}")
    names = ("gearsweep auto (transition)", "gearsweep rk45", "gearsweep dop853", "numba Dormand-Prince", "numbalsoda DOP853", "SciPy RK45 (2 s x 50)")
    single = {k: [] for k in names}
    evals = {}
    for r in range(a.rounds):
        w, _, e = gearsweep_single(a.gearsweep, "auto")
        single["gearsweep auto (transition)"].append(w)
        evals["gearsweep auto (transition)"] = e
        started = time.perf_counter()
        _, e = dp(p, x0, 100.0, t_out, RTOL, ATOL)
        single["numba Dormand-Prince"].append(time.perf_counter() - started)
        evals["numba Dormand-Prince"] = e
        w, _, e = gearsweep_single(a.gearsweep, "rk45")
        single["gearsweep rk45"].append(w)
        evals["gearsweep rk45"] = e
        w, _, e = gearsweep_single(a.gearsweep, "dop853")
        single["gearsweep dop853"].append(w)
        evals["gearsweep dop853"] = e
        started = time.perf_counter()
        usol, ok = dop853(address, x0, t_eval, p, RTOL, ATOL, 1_000_000_000)
        single["numbalsoda DOP853"].append(time.perf_counter() - started)
        assert ok
        if r == 0:
            started = time.perf_counter()
            _, e = peers.scipy_rk45(p, x0, 2.0, peers.window_times(2.0, FS, NFFT), RTOL, ATOL)
            single["SciPy RK45 (2 s x 50)"].append(50 * (time.perf_counter() - started))
            evals["SciPy RK45 (2 s x 50)"] = 50 * e
        print(f"round {r + 1}/{a.rounds} of the 100 s run done", file=sys.stderr)
    print("\n1. seed, 100 s simulated, one core (integration; medians of", a.rounds, "interleaved rounds)")
    single_table(single, evals)
    sine_single(a, p, x0, t_out, t_eval, dp, address, dop853)
    if a.skip_sweep:
        return
    params, y0s = peer_variants(p, a.variants)
    t2 = peers.window_times(2.0, FS, NFFT)
    t2_eval = np.concatenate([[0.0], t2])
    freqs = np.array([p[peers.P_FM], p[peers.P_FM + 1], 2 * p[peers.P_FM + 1]])
    sweep_dp(params[:2], y0s[:2], 0.01, peers.window_times(0.01, FS, 16), RTOL, ATOL, FS, freqs)
    sweep_dop(params[:2], y0s[:2], np.concatenate([[0.0], peers.window_times(0.01, FS, 16)]), RTOL, ATOL, FS, freqs)
    rates = {}
    for threads in (1, 2):
        numba.set_num_threads(threads)
        for k in ("gearsweep auto", "gearsweep rk45", "numba Dormand-Prince prange", "numbalsoda DOP853 prange"):
            rates[(k, threads)] = []
        for r in range(a.rounds):
            rates[("gearsweep auto", threads)].append(gearsweep_sweep(a.gearsweep, a.variants, threads, "auto"))
            started = time.perf_counter()
            sweep_dp(params, y0s, 2.0, t2, RTOL, ATOL, FS, freqs)
            rates[("numba Dormand-Prince prange", threads)].append(a.variants / (time.perf_counter() - started))
            rates[("gearsweep rk45", threads)].append(gearsweep_sweep(a.gearsweep, a.variants, threads, "rk45"))
            started = time.perf_counter()
            sweep_dop(params, y0s, t2_eval, RTOL, ATOL, FS, freqs)
            rates[("numbalsoda DOP853 prange", threads)].append(a.variants / (time.perf_counter() - started))
            print(f"round {r + 1}/{a.rounds} of the sweeps at {threads} thread(s) done", file=sys.stderr)
    print(f"\n2. {a.variants} variants of 2 s (variants per second, medians of {a.rounds} interleaved rounds;")
    print("   gearsweep: every metric and the Parquet dataset; peers: three spectrum lines)")
    print(f"{'tool':32} {'1 thread':>10} {'2 threads':>10} {'speedup':>8} {'tool / fastest peer (1, 2)':>28}")
    for k in ("gearsweep auto", "gearsweep rk45", "numba Dormand-Prince prange", "numbalsoda DOP853 prange"):
        r1 = statistics.median(rates[(k, 1)])
        r2 = statistics.median(rates[(k, 2)])
        b1 = max(statistics.median(rates[(q, 1)]) for q in ("numba Dormand-Prince prange", "numbalsoda DOP853 prange"))
        b2 = max(statistics.median(rates[(q, 2)]) for q in ("numba Dormand-Prince prange", "numbalsoda DOP853 prange"))
        print(f"{k:32} {r1:10.1f} {r2:10.1f} {r2 / r1:8.2f} {r1 / b1:13.2f}x {r2 / b2:12.2f}x")
    torque_sweep(a, params, y0s, t2, t2_eval, freqs, sweep_dp, sweep_dop)


def single_table(single, evals):
    """A table of one-run timings: each tool's median and the fastest peer's over it."""
    best_peer = min(statistics.median(v) for k, v in single.items() if not k.startswith("gearsweep"))
    print(f"{'tool':32} {'median s':>10} {'rhs evals':>12} {'fastest peer / tool':>20}")
    for k, v in single.items():
        m = statistics.median(v)
        e = f"{evals[k]:12d}" if k in evals else f"{'n/a':>12}"
        print(f"{k:32} {m:10.4f} {e} {best_peer / m:19.2f}x")


def gearsweep_one_variant(binary, axis, method, t_end=100.0):
    """A one-variant study of `t_end` s with `axis` (a torque history): the process's time,
    which includes the run's modes, spectrum and Parquet row (a few ms)."""
    study = (
        f"[study]\nname = \"peer-single\"\n{axis}"
        f"[simulation]\nt_end = {t_end}\nmethod = \"{method}\"\n[output]\nspectra = \"none\"\n"
    )
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "one.toml")
        with open(path, "w") as f:
            f.write(study)
        started = time.perf_counter()
        subprocess.run([binary, "run", path, "--out", os.path.join(d, "out"), "--quiet"], check=True, capture_output=True)
        return time.perf_counter() - started


def sine_single(a, p, x0, t_out, t_eval, dp, address, dop853):
    """1b. The seed under the sinusoidal load torque, 100 s, one core: not time-periodic, so
    every tool integrates; gearsweep timed as a whole one-variant study process."""
    q = peers.with_load_sine(p, *LOAD_SINE)
    axis = peers.load_sine_axis(*LOAD_SINE)
    names = ("gearsweep rk45 (whole process)", "gearsweep dop853 (whole process)", "numba Dormand-Prince", "numbalsoda DOP853")
    single = {k: [] for k in names}
    for r in range(a.rounds):
        single[names[0]].append(gearsweep_one_variant(a.gearsweep, axis, "rk45"))
        started = time.perf_counter()
        dp(q, x0, 100.0, t_out, RTOL, ATOL)
        single[names[2]].append(time.perf_counter() - started)
        single[names[1]].append(gearsweep_one_variant(a.gearsweep, axis, "dop853"))
        started = time.perf_counter()
        _, ok = dop853(address, x0, t_eval, q, RTOL, ATOL, 1_000_000_000)
        single[names[3]].append(time.perf_counter() - started)
        assert ok
        print(f"round {r + 1}/{a.rounds} of the 100 s sinusoidal torque run done", file=sys.stderr)
    amp, f, phi = LOAD_SINE
    print(f"\n1b. seed under the load torque 1 + {amp} sin(2 pi {f} Hz t + {phi}), 100 s, one core (medians)")
    single_table(single, {})


def torque_sweep(a, params, y0s, t2, t2_eval, freqs, sweep_dp, sweep_dop):
    """3 and 4. The sweep with a load torque history, a sinusoid and a CSV table: not
    time-periodic, so every tool integrates (gearsweep's auto is RK45 here)."""
    amp, f, phi = LOAD_SINE
    history_sweep(
        a, f"3. {a.variants} variants of 2 s with the load torque 1 + {amp} sin(2 pi {f} Hz t + {phi})",
        peers.load_sine_axis(*LOAD_SINE), peers.with_load_sine(params, *LOAD_SINE),
        y0s, t2, t2_eval, freqs, sweep_dp, sweep_dop,
    )
    times, factors = peers.gust_table(2.0)
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "gusts.csv")
        peers.write_table_csv(csv, times, factors)
        q = peers.with_load_table(params, *peers.read_table_csv(csv))
        history_sweep(
            a, f"4. {a.variants} variants of 2 s with the load torque a table of {len(times)} points, a CSV file every tool reads",
            peers.load_table_axis(csv), q, y0s, t2, t2_eval, freqs, sweep_dp, sweep_dop,
        )


def history_sweep(a, title, axis, q, y0s, t2, t2_eval, freqs, sweep_dp, sweep_dop):
    """One torque-history sweep, timed round by round, and its table."""
    import numba

    names = ("gearsweep auto (rk45)", "numba Dormand-Prince prange", "numbalsoda DOP853 prange")
    rates = {(k, t): [] for k in names for t in (1, 2)}
    for threads in (1, 2):
        numba.set_num_threads(threads)
        for r in range(a.rounds):
            rates[(names[0], threads)].append(gearsweep_sweep(a.gearsweep, a.variants, threads, "auto", axis))
            started = time.perf_counter()
            sweep_dp(q, y0s, 2.0, t2, RTOL, ATOL, FS, freqs)
            rates[(names[1], threads)].append(a.variants / (time.perf_counter() - started))
            started = time.perf_counter()
            with peers.c_stdout_silenced():
                sweep_dop(q, y0s, t2_eval, RTOL, ATOL, FS, freqs)
            rates[(names[2], threads)].append(a.variants / (time.perf_counter() - started))
            print(f"round {r + 1}/{a.rounds} of the torque-history sweeps at {threads} thread(s) done", file=sys.stderr)
    print(f"\n{title}")
    print("   (variants per second, medians; gearsweep: every metric and the Parquet dataset; peers: three lines)")
    print(f"{'tool':32} {'1 thread':>10} {'2 threads':>10} {'speedup':>8} {'tool / fastest peer (1, 2)':>28}")
    for k in names:
        r1 = statistics.median(rates[(k, 1)])
        r2 = statistics.median(rates[(k, 2)])
        b1 = max(statistics.median(rates[(n, 1)]) for n in names[1:])
        b2 = max(statistics.median(rates[(n, 2)]) for n in names[1:])
        print(f"{k:32} {r1:10.1f} {r2:10.1f} {r2 / r1:8.2f} {r1 / b1:13.2f}x {r2 / b2:12.2f}x")


if __name__ == "__main__":
    main()
