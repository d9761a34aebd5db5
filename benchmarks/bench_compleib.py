"""ridebands.synthesis.hinfsyn against control.hinfsyn (slycot SB10AD) on COMPleib and the
python-control/slycot test plants (issue #24), side by side in one run.

For every problem: ridebands' γ (the closed-loop norm it verified) and time, the route it
took; slycot's printed γ, the γ its controller achieves (ridebands' own closed-loop norm of
P ⋆ K: an independent Hamiltonian test) and its time. Each solver runs in a forked process
with a time limit (slycot can hang on rank-deficient data). A ridebands answer is *wrong*
when an independent norm of its closed loop (python-control's ``StateSpace.lft`` and
``norms.hinf_norm``) differs from the γ it printed by more than 1e-6 relative; a slycot
answer is marked where its printed γ is below the achieved one by more than 1 %.

The COMPleib data (Leibfritz 2004) is read from ../shared/data/compleib_small.mat (89
problems; the benchmark may read it, the tests carry their own copy of a few in tests/data).
Problems with n <= NMAX (default 30) are run; REA4 is discrete-time in the library and is
skipped.

Run: OPENBLAS_NUM_THREADS=1 python benchmarks/bench_compleib.py [--nmax 30] [--timeout 60]
     [--slycot-timeout 20] [--only AC1,HE1] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import sys
import time
import warnings

import control
import numpy as np
import scipy.io
from _common import machine

from ridebands.synthesis import hinfsyn, norms

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "..", "..", "shared", "data", "compleib_small.mat")
if not os.path.exists(DATA):
    DATA = "/work/shared/data/compleib_small.mat"


def compleib(nmax):
    d = scipy.io.loadmat(DATA, squeeze_me=True, struct_as_record=False)
    out = {}
    for name in sorted(k for k in d if not k.startswith("__")):
        if name == "REA4":
            continue
        s = d[name]
        A = np.atleast_2d(np.asarray(s.A, dtype=float))
        n = A.shape[0]
        if n > nmax:
            continue
        B1 = np.asarray(s.B1, dtype=float).reshape(n, -1)
        B2 = np.asarray(s.B2, dtype=float).reshape(n, -1)
        C1 = np.asarray(s.C1, dtype=float).reshape(-1, n)
        C2 = np.asarray(s.C2, dtype=float).reshape(-1, n)
        nz, nw, nu, ny = C1.shape[0], B1.shape[1], B2.shape[1], C2.shape[0]
        D11 = np.asarray(s.D11, dtype=float).reshape(nz, nw)
        D12 = np.asarray(s.D12, dtype=float).reshape(nz, nu)
        D21 = np.asarray(s.D21, dtype=float).reshape(ny, nw)
        P = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                       np.block([[D11, D12], [D21, np.zeros((ny, nu))]]))
        out[name] = (P, ny, nu, None)
    return out


def test_plants():
    """python-control's and slycot's own test plants, and the mixsyn reference example."""
    out = {}
    out["pc-robust_test"] = (control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]]), 1, 1,
                             None)
    A = np.array(((-1.0, 0.0, 4.0, 5.0, -3.0, -2.0), (-2.0, 4.0, -7.0, -2.0, 0.0, 3.0),
                  (-6.0, 9.0, -5.0, 0.0, 2.0, -1.0), (-8.0, 4.0, 7.0, -1.0, -3.0, 0.0),
                  (2.0, 5.0, 8.0, -9.0, 1.0, -4.0), (3.0, -5.0, 8.0, 0.0, 2.0, -6.0)))
    B = np.array(((-3.0, -4.0, -2.0, 1.0, 0.0), (2.0, 0.0, 1.0, -5.0, 2.0),
                  (-5.0, -7.0, 0.0, 7.0, -2.0), (4.0, -6.0, 1.0, 1.0, -2.0),
                  (-3.0, 9.0, -8.0, 0.0, 5.0), (1.0, -2.0, 3.0, -6.0, -2.0)))
    C = np.array(((1.0, -1.0, 2.0, -4.0, 0.0, -3.0), (-3.0, 0.0, 5.0, -1.0, 1.0, 1.0),
                  (-7.0, 5.0, 0.0, -8.0, 2.0, -2.0), (9.0, -3.0, 4.0, 0.0, 3.0, 7.0),
                  (0.0, 1.0, -2.0, 1.0, -6.0, -2.0)))
    D = np.array(((1.0, -2.0, -3.0, 0.0, 0.0), (0.0, 4.0, 0.0, 1.0, 0.0),
                  (5.0, -3.0, -4.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0, -3.0),
                  (0.0, 0.0, 1.0, 7.0, 1.0)))
    out["slycot-SB10FD (D22≠0)"] = (control.ss(A, B, C, D), 2, 2, None)
    A = np.array([[-1, 0, 0], [0, -12, -5], [0, 4, 0]], dtype=float)
    B = np.array([[2, 0], [0, 0.5], [0, 0]])
    C = np.array([[-0.5, 0, -0.5], [0, 0, 0], [-0.5, 0, -0.5]])
    D = np.array([[0, 0], [0, 1], [0, 0]], dtype=float)
    out["pc-issue367 (D21=0)"] = (control.ss(A, B, C, D), 1, 1, None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = control.ss(-1.0, 1.0, 1.0, 1.0)
        P = control.augw(g, control.ss(-2.0, 2.0, 1.0, 2.0), control.ss(-3.0, 3.0, 1.0, 3.0))
        out["augw biproper G (D22≠0)"] = (P, 1, 1, None)
        s = control.tf("s")
        G = control.ss(200 / (10 * s + 1) / (0.05 * s + 1) ** 2)
        M, wb, Ae = 1.5, 10.0, 1e-4
        W1 = control.ss((s / M + wb) / (s + wb * Ae))
        P = control.augw(G, W1, control.ss([], [], [], [[1.0]]))
        out["S&P Ex. 2.11 mixsyn"] = (P, 1, 1, 1.37)
    return out


def _ridebands(P, ny, nu, q):
    try:
        t0 = time.perf_counter()
        K, _, gamma, info = hinfsyn(P, ny, nu)
        dt = time.perf_counter() - t0
        Kn = control.ss(K.A, K.B, K.C, K.D)
        ind = norms.hinf_norm(control.ss(P.A, P.B, P.C, P.D).lft(Kn, nu=nu, ny=ny))
        q.put({"gamma": gamma, "time": dt, "route": info.family, "lower": info.lower_bound,
               "independent": ind})
    except Exception as e:  # noqa: BLE001 - reported in the table
        q.put({"error": f"{type(e).__name__}: {' '.join(str(e).split())[:120]}"})


def _slycot(P, ny, nu, q):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            K, _, gprinted, _ = control.hinfsyn(P, ny, nu)
            dt = time.perf_counter() - t0
        Kn = control.ss(K.A, K.B, K.C, K.D)
        ach = norms.hinf_norm(control.ss(P.A, P.B, P.C, P.D).lft(Kn, nu=nu, ny=ny))
        q.put({"printed": float(gprinted), "achieved": ach, "time": dt})
    except Exception as e:  # noqa: BLE001
        q.put({"error": f"{type(e).__name__}: {' '.join(str(e).split())[:120]}"})


def _run(fn, args, timeout):
    q = mp.get_context("fork").Queue()
    p = mp.get_context("fork").Process(target=fn, args=(*args, q))
    p.start()
    p.join(timeout)
    if p.is_alive():
        p.terminate()
        p.join()
        return {"error": f"timeout ({timeout:g} s)"}
    return q.get() if not q.empty() else {"error": f"crashed (exit code {p.exitcode})"}


def _f(x):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.5g}"


def row_line(x) -> str:
    r, s = x["ridebands"], x["slycot"]
    notes = []
    if x["wrong"]:
        notes.append(f"ridebands WRONG (independent {r['independent']:.6g})")
    if "error" in r:
        notes.append("ridebands: " + " ".join(r["error"].split())[:70])
    if "error" in s:
        notes.append("slycot: " + " ".join(s["error"].split())[:70])
    elif s["printed"] < s["achieved"] * (1 - 1e-2):
        notes.append("slycot printed < achieved")
    return (f"| {x['name']} | {x['n']} | {x['sizes']} | {_f(r.get('gamma'))} | "
            f"{r.get('route', '—')} | {_f(r.get('time'))} | {_f(s.get('printed'))} | "
            f"{_f(s.get('achieved'))} | {_f(s.get('time'))} | {_f(x['best'])} | "
            f"{'; '.join(notes)} |")


HEADER = ("| problem | n | nw, nu, nz, ny | ridebands γ | route | time s | slycot printed γ | "
          "slycot achieved γ | time s | best known | note |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|")


def _close(g, best):
    """Within 1 % of the best known γ (or both below 1e-6: an optimum of zero)."""
    return g <= 1.01 * best or (g < 1e-6 and best < 1e-6)


def summary(rows) -> list[str]:
    have = [x for x in rows if math.isfinite(x["best"])]
    within = [x for x in have if _close(x["ridebands"].get("gamma", math.inf), x["best"])]
    s_within = [x for x in have if _close(x["slycot"].get("achieved", math.inf), x["best"])]
    ratios = [x["ridebands"]["time"] / x["slycot"]["time"] for x in rows
              if "time" in x["ridebands"] and "time" in x["slycot"]
              and x["slycot"]["time"] > 0]
    wrong = sum(bool(x["wrong"]) for x in rows)
    s_bad = sum(1 for x in rows if "printed" in x["slycot"]
                and x["slycot"]["printed"] < x["slycot"]["achieved"] * (1 - 1e-2))
    n_r = sum("gamma" in x["ridebands"] for x in rows)
    n_s = sum("achieved" in x["slycot"] and math.isfinite(x["slycot"]["achieved"])
              for x in rows)
    out = [f"problems: {len(rows)}; with a design by either: {len(have)}; ridebands "
           f"designs: {n_r}; slycot designs (stable closed loop): {n_s}",
           f"ridebands within 1 % of the best known γ: {len(within)}/{len(have)} "
           f"({100 * len(within) / max(len(have), 1):.0f} %); slycot: {len(s_within)}/"
           f"{len(have)} ({100 * len(s_within) / max(len(have), 1):.0f} %)"]
    if ratios:
        out.append(f"median time ratio ridebands/slycot where both returned "
                   f"({len(ratios)} problems): {float(np.median(ratios)):.2f}")
    lb = [x for x in rows if "gamma" in x["ridebands"]
          and math.isfinite(float(x["ridebands"].get("lower", math.nan)))]
    tight = [x for x in lb if _close(x["ridebands"]["gamma"],
                                     max(float(x["ridebands"]["lower"]), 0.0))]
    out.append(f"ridebands γ within 1 % of its own lower bound (γ-iteration or elimination "
               f"infimum): {len(tight)}/{len(lb)}")
    out.append(f"ridebands wrong answers: {wrong}; slycot printed γ more than 1 % below what "
               f"its controller achieves: {s_bad}")
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nmax", type=int, default=30)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--slycot-timeout", type=float, default=20.0)
    ap.add_argument("--only", default="")
    ap.add_argument("--json", default="")
    ap.add_argument("--render", default="", help="print the table of a saved --json run")
    a = ap.parse_args()
    if a.render:
        with open(a.render) as fh:
            rows = json.load(fh)
        for x in rows:
            x.setdefault("sizes", "")
        print(HEADER)
        for x in rows:
            print(row_line(x))
        print()
        print("\n".join(summary(rows)))
        return 0
    probs = {**test_plants(), **compleib(a.nmax)}
    if a.only:
        keep = set(a.only.split(","))
        probs = {k: v for k, v in probs.items() if k in keep}
    print(f"# {machine()}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(HEADER)
    rows = []
    for name, (P, ny, nu, published) in sorted(probs.items(), key=lambda kv: kv[1][0].nstates):
        r = _run(_ridebands, (P, ny, nu), a.timeout)
        s = _run(_slycot, (P, ny, nu), a.slycot_timeout)
        rg = r.get("gamma", math.inf)
        sa = s.get("achieved", math.inf)
        cands = [x for x in (rg, sa, published) if x is not None and math.isfinite(x)]
        wrong = "gamma" in r and abs(r["independent"] - rg) > 1e-6 * max(rg, 1e-300)
        x = {"name": name, "n": P.nstates, "ridebands": r, "slycot": s,
             "best": min(cands) if cands else math.nan, "published": published,
             "wrong": bool(wrong), "sizes": f"{P.ninputs - nu}, {nu}, {P.noutputs - ny}, {ny}"}
        rows.append(x)
        print(row_line(x), flush=True)
        if a.json:  # after every problem: a run cut short keeps what it measured
            with open(a.json, "w") as fh:
                json.dump(rows, fh, indent=1, default=str)
    print()
    print("\n".join(summary(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
