"""hinfsyn's singular route (the elimination LMIs, issue #24) at n = 10, 20, 40, beside
python-control's hinfsyn (slycot SB10AD) on the regularised plant, in one run.

The plants are ``tests/test_hinfsyn.py``'s seeded random plants (3 disturbances, 2 controls,
4 performance outputs, 2 measurements, a few unstable modes) with noise-free measurements
(D21 = 0): singular, so the Riccati route and slycot refuse them, and ridebands takes the
elimination route. slycot cannot solve the singular problem (it errors or hangs on
rank-deficient D21); it is timed on the regularised plant — a noise 0.01·v on every
measurement, D21 = [0, 0.01·I] — whose optimum is at least the singular one.

Columns: ridebands' time on the singular plant (`hinfsyn(P, 2, 2)`, after a warm-up call),
its verified γ and the elimination infimum (``info.lower_bound``), the time of the SDP alone
(``info.solves``); with ``--clarabel``, the same LMIs solved by Clarabel through cvxpy (the
route before the interior-point method; its γ and time); slycot's time and achieved γ
(ridebands' Hamiltonian norm of P ⋆ K) on the regularised plant; the ratio of the times.
Each slycot and Clarabel run is a forked process with a time limit.

Run: OPENBLAS_NUM_THREADS=1 python benchmarks/bench_elimination.py [--sizes 10,20,40]
     [--clarabel 20] [--timeout 300]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings

import control
import numpy as np
from _common import machine
from bench_compleib import _run

from ridebands.synthesis import hinfsyn, norms
from ridebands.synthesis.engine.elimination import elimination_gamma

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
from test_hinfsyn import singular_random_plant  # noqa: E402


def regularised(P, eps=0.01):
    """P with a noise eps·v on every measurement (two more disturbances, before u)."""
    n = P.nstates
    B = np.hstack([P.B[:, :3], np.zeros((n, 2)), P.B[:, 3:]])
    D = np.hstack([P.D[:, :3], np.vstack([np.zeros((4, 2)), eps * np.eye(2)]), P.D[:, 3:]])
    return control.ss(P.A, B, P.C, D)


def _slycot(P, ny, nu, q):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            K, _, printed, _ = control.hinfsyn(P, ny, nu)
            dt = time.perf_counter() - t0
        ach = norms.hinf_norm(control.ss(P.A, P.B, P.C, P.D).lft(
            control.ss(K.A, K.B, K.C, K.D), nu=nu, ny=ny))
        q.put({"time": dt, "printed": float(printed), "achieved": ach})
    except Exception as e:  # noqa: BLE001 - reported in the table
        q.put({"error": f"{type(e).__name__}: {' '.join(str(e).split())[:80]}"})


def _clarabel(P, k0, q):
    m = (P.A, P.B[:, :3], P.B[:, 3:], P.C[:4], P.D[:4, :3], P.D[:4, 3:], P.C[4:], P.D[4:, :3])
    t0 = time.perf_counter()
    try:
        g = elimination_gamma(*m, k0=k0, solver="clarabel")[0]
        q.put({"time": time.perf_counter() - t0, "gamma": g})
    except Exception as e:  # noqa: BLE001
        q.put({"error": f"{type(e).__name__}: {' '.join(str(e).split())[:80]}"})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="10,20,40")
    ap.add_argument("--clarabel", type=int, default=20,
                    help="also solve the LMIs by Clarabel for n up to this")
    ap.add_argument("--timeout", type=float, default=300.0)
    a = ap.parse_args()
    print(f"# {machine()}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}; "
          f"load average {os.getloadavg()[0]:.1f}")
    print("| n | ridebands s | SDP s | IPM iterations | γ verified | lower bound | Clarabel s "
          "| Clarabel γ_inf | slycot s (regularised) | slycot γ achieved | ridebands/slycot |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    hinfsyn(singular_random_plant(30, 10), 2, 2)  # warm-up (imports, caches)
    for n in (int(s) for s in a.sizes.split(",")):
        P = singular_random_plant(20 + n, n)
        t0 = time.perf_counter()
        K, _, gamma, info = hinfsyn(P, 2, 2)
        dt = time.perf_counter() - t0
        ind = norms.hinf_norm(control.ss(P.A, P.B, P.C, P.D).lft(
            control.ss(K.A, K.B, K.C, K.D), nu=2, ny=2))
        assert info.family == "elimination" and abs(ind - gamma) <= 1e-6 * gamma
        sdp = [s for s in info.solves if s.get("step") == "elimination"]
        cl = (_run(_clarabel, (P, gamma), a.timeout) if n <= a.clarabel
              else {"error": "not run"})
        sl = _run(_slycot, (regularised(P), 2, 2), a.timeout)
        ratio = dt / sl["time"] if "time" in sl else math.nan

        def f(d, k, fmt):
            return format(d[k], fmt) if k in d else d.get("error", "—")

        print(f"| {n} | {dt:.2f} | {sum(s['time_s'] for s in sdp):.2f} | "
              f"{'+'.join(str(s.get('iterations')) for s in sdp)} | {gamma:.6g} | "
              f"{info.lower_bound:.6g} | {f(cl, 'time', '.2f')} | {f(cl, 'gamma', '.6g')} | "
              f"{f(sl, 'time', '.2f')} | {f(sl, 'achieved', '.6g')} | {ratio:.3g} |",
              flush=True)
    print(f"# load average after: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
