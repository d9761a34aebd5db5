"""The default `ridebands validate` run (2 loads x 3 steps x 4 methods + analytic), and the
cost per method side by side at Δt = 0.1 ms (20 000 steps, five modes).

Run: python benchmarks/bench_validate.py
"""

import math
import time

import numpy as np
from _common import best_of, machine

from ridebands import beam


def main():
    t0 = time.perf_counter()
    v = beam.validate()
    wall = time.perf_counter() - t0
    b = beam.Cantilever()
    M, C, K, Phi = b.modal_model(5)
    bvec = Phi.T @ b.shape_vector(0.3)
    t = np.arange(20001) * 1e-4

    def force(tt):
        return np.sin(2 * math.pi * 23.9 * np.asarray(tt))

    print(f"machine: {machine()}")
    print(f"default validate run: {wall:.2f} s (target <= 10 s)")
    base = None
    for m in beam.METHODS:
        dt_run, _ = best_of(lambda m=m: beam.integrate(m, M, C, K, bvec, force, t), repeat=3)
        base = base or dt_run
        err = [c["errors"][m] for c in v.cases if c["load_hz"] == 23.9 and c["dt"] == 1e-4][0]
        print(f"  {m:12s} {1e3 * dt_run:8.1f} ms for 20 000 steps   error at 23.9 Hz {err:.1e}")
    t_an, _ = best_of(lambda: beam.modal_response(b, 0.3, 0.7, 23.9, t, n_modes=5), repeat=3)
    print(f"  {'analytic':12s} {1e3 * t_an:8.1f} ms")


if __name__ == "__main__":
    main()
