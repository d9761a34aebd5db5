"""A 200-case sweep of short cases (passive car, 2 s, 10 stiffness × 5 damping × 4 road
classes): one process in a loop, the local process pool (2 workers) and a Dask LocalCluster
(2 worker processes), side by side; prints the rates and ratios.

Run: python benchmarks/bench_sweep.py
"""

import tempfile
import time
from pathlib import Path

from _common import machine

from ridebands import sweep

SWEEP = """
[simulation]
duration = 2.0
[grid]
"vehicle.k_f" = [7000.0, 8000.0, 9000.0, 10000.0, 11000.0, 12000.0, 13000.0, 14000.0,
                 15000.0, 16000.0]
"vehicle.c_f" = [700.0, 900.0, 1100.0, 1300.0, 1500.0]
"road.class" = ["A", "B", "C", "D"]
"""


def main():
    tmp = Path(tempfile.mkdtemp())
    f = tmp / "sweep.toml"
    f.write_text(SWEEP)
    base, grid = sweep.load_sweep(f)
    cases = list(sweep.expand(base, grid))
    sweep.run_case(base, cases[0])  # warm the imports of this process
    t0 = time.perf_counter()
    for c in cases:
        sweep.run_case(base, c)
    t_single = time.perf_counter() - t0
    t0 = time.perf_counter()
    sweep.run_sweep(f, tmp / "proc", scheduler="processes", workers=2, progress=False)
    t_proc = time.perf_counter() - t0
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        t0 = time.perf_counter()
        sweep.run_sweep(f, tmp / "dask", scheduler=cluster.scheduler_address, progress=False)
        t_dask = time.perf_counter() - t0
    n = len(cases)
    print(f"machine: {machine()}")
    print(f"{n} cases: single process {t_single:.1f} s ({n / t_single:.2f} cases/s)")
    print(f"processes (2 workers, incl. start-up) {t_proc:.1f} s ({n / t_proc:.2f} cases/s): "
          f"{t_single / t_proc:.2f}x the single-process rate (target >= 1.7x)")
    print(f"Dask LocalCluster (2 workers) {t_dask:.1f} s ({n / t_dask:.2f} cases/s): "
          f"{t_proc / t_dask:.2f} of the processes rate (target >= 0.8)")


if __name__ == "__main__":
    main()
