"""Synthesis timings (issue #17), each against the previous code path in the same run:

* one FF-H∞ half-car design (4–7 Hz, its pattern search of 8 solves): Clarabel without the
  KKT iterative refinement (refined only on a re-solve) against refinement on every solve;
* the 8-speed scheduled bank of the paper case: its bands on worker processes and the same
  solver settings, against one process and refinement on every solve;
* reproducibility of the bounds: the bank's 14 m/s band (0.66–1.09 Hz) and the whole bank's
  bound under Clarabel tolerances 1e-7 / 1e-8 / 1e-9, refinement on / off and two threads.

Run: python benchmarks/bench_synthesis.py [--no-reproducibility]
"""

import os
import sys
import time

from _common import machine

from ridebands.scenario import Scenario
from ridebands.synthesis import design_ffhinf, design_scheduled, lmi

BASE = dict(lmi.CLARABEL_OPTIONS)
FAST = dict(lmi.FAST_OPTIONS)
OLD = ({}, {})  # before this round: refinement on every solve of the search
NEW = ({}, FAST)


def settings(opts):
    """(extra Clarabel settings of every solve, the search's fast settings)."""
    base, fast = opts
    lmi.CLARABEL_OPTIONS.clear()
    lmi.CLARABEL_OPTIONS.update({**BASE, **base})
    lmi.FAST_OPTIONS.clear()
    lmi.FAST_OPTIONS.update(fast)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(reproducibility: bool = True):
    sc = Scenario()
    car, check = sc.vehicle, sc.check()
    print(f"machine: {machine()}")
    design_ffhinf(car, band_hz=(4.0, 7.0), search={"budget": 1})  # imports, compilers
    rows = {}
    for name, opts in (("new", NEW), ("old", OLD)):
        settings(opts)
        rows[name] = timed(lambda: design_ffhinf(car, band_hz=(4.0, 7.0)))
    settings(NEW)
    (dn, tn), (do, to) = rows["new"], rows["old"]
    print(f"one FF-H∞ design (4-7 Hz, 8 solves): {tn:.2f} s against {to:.2f} s with refinement"
          f" on every solve: {to / tn:.2f}x; bound {dn.bound:.5f} / {do.bound:.5f}")

    bank, t_bank = timed(lambda: design_scheduled(car, check=check))
    settings(OLD)
    os.environ["RIDEBANDS_WORKERS"] = "1"
    try:
        bank_old, t_old = timed(lambda: design_scheduled(car, check=check))
    finally:
        del os.environ["RIDEBANDS_WORKERS"]
        settings(NEW)
    print(f"8-speed scheduled bank ({bank.solver['designs']} bands): {t_bank:.1f} s on worker "
          f"processes against {t_old:.1f} s in one process with refinement on every solve: "
          f"{t_old / t_bank:.2f}x; bound {bank.bound:.5f} / {bank_old.bound:.5f}")
    if not reproducibility:
        return
    band, search = (0.66, 1.09), {"sigmas": (1.0,), "deltas": (1.0,), "budget": 5}
    print("setting | 14 m/s band bound | in-band peak | bank bound")
    cases = (("default", ({}, FAST)),
             ("tolerances 1e-7", ({"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
                                  FAST)),
             ("tolerances 1e-9", ({"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9},
                                  FAST)),
             ("refinement on", ({}, {})),
             ("2 Clarabel threads (the bank then runs in one process)", ({"max_threads": 2},
                                                                         FAST)))
    bounds, banks = [], []
    for name, opts in cases:
        settings(opts)
        try:
            d = design_ffhinf(car, band_hz=band, search=search)
            b = design_scheduled(car, check=check)
        finally:
            settings(NEW)
        bounds.append(d.bound)
        banks.append(b.bound)
        print(f"{name} | {d.bound:.5f} | {d.verified['band_peak']:.5f} | {b.bound:.5f}")
    spread = (max(bounds) - min(bounds)) / min(bounds)
    spread_bank = (max(banks) - min(banks)) / min(banks)
    print(f"spread: 14 m/s band {100 * spread:.2f} %, bank {100 * spread_bank:.3f} % "
          f"(target <= 0.5 %)")


if __name__ == "__main__":
    main(reproducibility="--no-reproducibility" not in sys.argv)
