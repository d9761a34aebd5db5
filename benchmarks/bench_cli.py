"""Start-up of the command line surface (issue #26: `ridebands --help` ≤ 0.3 s).

Each case is a fresh interpreter (the imports are the cost, so one process cannot time both):
``python -m ridebands --help`` and ``study --help`` against what the previous path paid before
parsing — python-control, matplotlib.pyplot, scipy.signal and the synthesis layer (cvxpy) —
timed as ``python -c "import ..."``. Set ``RIDEBANDS_BEFORE_SRC`` to an older tree's ``src`` to
time its ``--help`` as well. Best of 5 wall-clock runs.

Run: ``PYTHONPATH=src python benchmarks/bench_cli.py``
"""

import os
import subprocess
import sys
import time

from _common import machine


def best_wall(argv, env=None, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(argv, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
        assert r.returncode == 0, r.stderr.decode()
    return min(times)


def main():
    py = sys.executable
    print(machine())
    rows = [
        ("python -c pass (interpreter alone)", [py, "-c", "pass"]),
        ("python -m ridebands --help", [py, "-m", "ridebands", "--help"]),
        ("python -m ridebands study --help", [py, "-m", "ridebands", "study", "--help"]),
        ("python -c 'import ridebands'", [py, "-c", "import ridebands"]),
        ("previous path: control + matplotlib.pyplot + scipy.signal + ridebands.synthesis",
         [py, "-c", "import control, matplotlib.pyplot, scipy.signal, ridebands.synthesis"]),
    ]
    for label, argv in rows:
        print(f"{label:82s} {best_wall(argv):6.3f} s")
    before = os.environ.get("RIDEBANDS_BEFORE_SRC")
    if before:
        env = {**os.environ, "PYTHONPATH": before}
        t = best_wall([py, "-m", "ridebands", "--help"], env=env)
        print(f"{'--help of ' + before:82s} {t:6.3f} s")


if __name__ == "__main__":
    main()
