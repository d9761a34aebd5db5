"""The default study (`ridebands study`) timed as a user runs it: cold (empty design cache),
warm (the same study again), and the 0.1 default controller set (LQR, EF-H∞, FF-H∞,
scheduled bank) cold for the ratio (#17).

Run: python benchmarks/bench_study.py [--skip-old]
"""

import os
import subprocess
import sys
import tempfile
import time

from _common import machine


def run(args, cache):
    out = tempfile.mkdtemp()
    env = {**os.environ, "RIDEBANDS_CACHE": cache}
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "ridebands", "study", "--out", out, *args],
                       capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if r.returncode:
        raise SystemExit(r.stderr)
    return wall, [line for line in r.stderr.splitlines() if line.startswith("study:")]


def main():
    print(f"machine: {machine()}")
    cache = tempfile.mkdtemp()
    cold, lines = run([], cache)
    print("\n".join(lines))
    warm, _ = run([], cache)
    print(f"default study, cold: {cold:.1f} s (target <= 25 s); warm: {warm:.1f} s "
          "(target <= 8 s); start-up included")
    if "--skip-old" not in sys.argv:
        cfg = os.path.join(tempfile.mkdtemp(), "old.toml")
        with open(cfg, "w") as f:
            f.write('[controllers]\nmethods = ["passive", "lqr", "hinf", "ffhinf", '
                    '"scheduled"]\n')
        old, lines = run(["--config", cfg, "--no-cache"], tempfile.mkdtemp())
        print("\n".join(lines))
        print(f"0.1 controller set (lqr, hinf, ffhinf, scheduled), cold: {old:.1f} s; "
              f"the default set cold is {old / cold:.1f}× faster")


if __name__ == "__main__":
    main()
