"""The default study (`ridebands study`: DFD, LQR, EF-H∞, FF-H∞, scheduled bank, one realisation
for every loop, exact statistics, figures, report) timed as a user runs it, per stage.

Run: python benchmarks/bench_study.py
"""

import subprocess
import sys
import tempfile
import time

from _common import machine


def main():
    out = tempfile.mkdtemp()
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "ridebands", "study", "--out", out],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    print(f"machine: {machine()}")
    print("\n".join(line for line in r.stderr.splitlines() if line.startswith("study:")))
    print(f"ridebands study (default, start-up included): {wall:.1f} s (target <= 120 s)")


if __name__ == "__main__":
    main()
