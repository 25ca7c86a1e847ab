"""Independent SciPy re-implementation of the seed model, for cross-checking gearsweep.

Not run by CI (it needs numpy and scipy). Usage:
    python3 tests/reference/seed_scipy.py [t_end_s] [absolute|deviation] [rtol] [atol]
It integrates the seed's equations (5)-(10), written here from the paper and not from the Rust
code, with SciPy's RK45, samples the load speed at 20 kHz, and prints the wall time and the
amplitudes at f_m1, f_m2 and 2 f_m2 from the last 8192 samples (Hann window, weighted mean
removed), to compare with `gearsweep simulate --t-end T --json`.
"absolute" integrates absolute angles as the paper did; "deviation" (default) integrates the
deviation from the rigid-body rotation, as gearsweep does.
"""
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0
form = sys.argv[2] if len(sys.argv) > 2 else "deviation"
rtol = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-6
atol = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-9

m = 1.59e-3
z = [32, 80, 48, 64]
R = [m * zz / 2 for zz in z]
I = np.array([7.51e-3, 8.06e-5, 2.97e-3, 4.00e-4, 1.22e-3, 2.73e-5])
ct = [0.0926, 1.41, 0.517]
kt = [8.20e3, 39.9e3, 12.6e3]
km, kv = 4.62e6, 0.2 * 4.62e6
n = 820.0
wD = n * 2 * np.pi / 60
TD = 2200 / wD
TL = TD * (80 * 64) / (32 * 48)
fm1 = z[0] * n / 60
fm2 = z[2] * (n * z[0] / z[1]) / 60
u = np.array([1, 1, R[0] / R[1], R[0] / R[1], R[0] * R[2] / (R[1] * R[3]), R[0] * R[2] / (R[1] * R[3])])


def rhs(t, x):
    th, w = x[:6], x[6:]
    k1 = km - kv * np.cos(2 * np.pi * fm1 * t)
    k2 = km - kv * np.cos(2 * np.pi * fm2 * t)
    W1 = k1 * (R[0] * th[1] - R[1] * th[2])
    W2 = k2 * (R[2] * th[3] - R[3] * th[4])
    s1 = ct[0] * (w[0] - w[1]) + kt[0] * (th[0] - th[1])
    s2 = ct[1] * (w[2] - w[3]) + kt[1] * (th[2] - th[3])
    s3 = ct[2] * (w[4] - w[5]) + kt[2] * (th[4] - th[5])
    a = np.array([TD - s1, s1 - W1 * R[0], W1 * R[1] - s2, s2 - W2 * R[2], W2 * R[3] - s3, s3 - TL]) / I
    return np.concatenate([w, a])


# Static deflection along the torque path (driver angle 0).
q = np.zeros(6)
q[1] = -TD / kt[0]
q[2] = (R[0] * q[1] - (TD / R[0]) / km) / R[1]
q[3] = q[2] - (TD * R[1] / R[0]) / kt[1]
q[4] = (R[2] * q[3] - (TD * R[1] / R[0] / R[2]) / km) / R[3]
q[5] = q[4] - TL / kt[2]
x0 = np.concatenate([q, u * wD if form == "absolute" else np.zeros(6)])
ts = np.arange(int(round(t_end * 20000)) + 1) / 20000.0
started = time.time()
sol = solve_ivp(rhs, (0, t_end), x0, method="RK45", rtol=rtol, atol=atol, t_eval=ts)
wall = time.time() - started
speed = sol.y[11] + (0 if form == "absolute" else u[5] * wD)
x = speed[-8192:]
w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(8192) / 8192)
x = (x - np.sum(w * x) / np.sum(w)) * w
tt = np.arange(8192) / 20000.0
print(f"{form}, t_end {t_end} s, rtol {rtol}, atol {atol}: wall {wall:.2f} s, nfev {sol.nfev}")
for name, f in [("f_m1", fm1), ("f_m2", fm2), ("2f_m2", 2 * fm2)]:
    amp = 2 * abs(np.sum(x * np.exp(-2j * np.pi * f * tt))) / np.sum(w)
    print(f"  {name} {f:.3f} Hz: {amp:.6e} rad/s")
