"""The default study (`ridebands study`) timed as a user runs it, and the report's figures,
each beside the previous code path in the same run (#17, #26).

1. The report's figures: ``write_study`` on a finished default study (the summary, the table,
   every PNG and report.html), best of ``--repeat`` calls, in a fresh process for this tree and
   for the previous one (``RIDEBANDS_BEFORE_SRC``, an older tree's ``src``; default: this
   branch's merge base with main, checked out by ``git archive``), the two alternated.
2. The default study through the command line, cold (empty design cache) and warm (the same
   study again), start-up included, for this tree and the previous one alternated (each tree
   has its own cache: the cache keys include the package's source).
3. ``--old-set``: the 0.1 controller set (LQR, EF-H∞, FF-H∞, scheduled bank) cold.

Run: PYTHONPATH=src python benchmarks/bench_study.py [--repeat 3] [--figures-only] [--old-set]
"""

import json
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from _common import machine

ROOT = Path(__file__).resolve().parents[1]

#: run in a fresh interpreter on one tree: a warm default study, then write_study timed
_FIGURES = r"""
import json, os, sys, tempfile, time
import ridebands as rb
from ridebands.cache import DesignCache
from ridebands.report import write_study
from ridebands.study import run_study

import resource

def cpu():
    a, b = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime

r = run_study(rb.Scenario(), cache=DesignCache(os.environ["RIDEBANDS_CACHE"]))
times, cpus, figs = [], [], []
for _ in range(int(sys.argv[1])):
    lines = []
    out = os.path.join(tempfile.mkdtemp(), "s")
    t, c = time.perf_counter(), cpu()
    write_study(r, out, progress=lines.append)
    times.append(time.perf_counter() - t)
    cpus.append(cpu() - c)
    figs += [ln for ln in lines if " figures [" in ln]
pngs = sorted(p for p in os.listdir(out) if p.endswith(".png"))
print(json.dumps({"times": times, "cpu": cpus, "lines": figs, "pngs": pngs}))
"""


def _before_src() -> str:
    src = os.environ.get("RIDEBANDS_BEFORE_SRC")
    if src:
        return src
    base = subprocess.run(["git", "merge-base", "HEAD", "main"], cwd=ROOT, text=True,
                          capture_output=True, check=True).stdout.strip()
    folder = Path(tempfile.mkdtemp(prefix=f"ridebands-{base[:7]}-"))
    tar = folder / "src.tar"
    subprocess.run(["git", "archive", "--format=tar", "-o", str(tar), base, "src"], cwd=ROOT,
                   check=True)
    with tarfile.open(tar) as t:
        t.extractall(folder, filter="data")
    print(f"previous path: {base[:7]} (merge base with main) in {folder}")
    return str(folder / "src")


def _env(src: str, cache: str) -> dict:
    return {**os.environ, "PYTHONPATH": src, "RIDEBANDS_CACHE": cache, "MPLBACKEND": "Agg"}


def figures(src: str, cache: str, repeat: int) -> dict:
    r = subprocess.run([sys.executable, "-c", _FIGURES, str(repeat)], capture_output=True,
                       text=True, env=_env(src, cache))
    if r.returncode:
        raise SystemExit(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def study(src: str, cache: str, *args) -> tuple[float, list]:
    out = tempfile.mkdtemp()
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "ridebands", "study", "--out", out, *args],
                       capture_output=True, text=True, env=_env(src, cache))
    wall = time.perf_counter() - t0
    if r.returncode:
        raise SystemExit(r.stderr)
    lines = [ln.split("\r")[-1] for ln in r.stderr.splitlines()]
    return wall, [ln for ln in lines if re.match(r"study: .*\[\d+\.\d s\]$", ln)]


def _load() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main():
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
    print(f"machine: {machine()}")
    new = str(ROOT / "src")
    old = _before_src()
    caches = {"new": tempfile.mkdtemp(), "old": tempfile.mkdtemp()}
    trees = {"new": new, "old": old}
    print(f"load before: {_load()}")
    # the caches are filled by the first (cold) study of each tree
    cold, warm, lines = {}, {}, {}
    for k in ("old", "new"):
        cold[k], lines[k] = study(trees[k], caches[k])
    fig = {"old": [], "new": []}
    for _ in range(2):  # alternated, so that a change of the machine's load hits both
        for k in ("old", "new"):
            res = figures(trees[k], caches[k], repeat)
            fig[k].append(res)
    print("\nthe report's figures (write_study on a finished default study, best of "
          f"{repeat} calls, two fresh processes per tree):")
    best, cpu = {}, {}
    for k in ("old", "new"):
        best[k] = min(t for res in fig[k] for t in res["times"])
        cpu[k] = min(t for res in fig[k] for t in res["cpu"])
        print(f"  {k}: {best[k]:.2f} s wall, {cpu[k]:.2f} s CPU (workers included) for "
              f"{len(fig[k][0]['pngs'])} PNGs ({', '.join(fig[k][0]['pngs'])}); "
              f"progress line: {fig[k][-1]['lines'][-1]}")
    print(f"  ratio old / new: {best['old'] / best['new']:.1f}x wall, "
          f"{cpu['old'] / cpu['new']:.1f}x CPU; per figure "
          f"{best['old'] / len(fig['old'][0]['pngs']):.2f} s against "
          f"{best['new'] / len(fig['new'][0]['pngs']):.2f} s  (target: the figures <= 2 s)")
    if "--figures-only" not in sys.argv:
        for _ in range(2):
            for k in ("old", "new"):
                w, lines[k] = study(trees[k], caches[k])
                warm[k] = min(warm.get(k, w), w)
        print("\nthe default study through the command line, start-up included:")
        for k in ("old", "new"):
            print(f"  {k}: cold {cold[k]:.1f} s, warm {warm[k]:.1f} s (best of 2); warm "
                  "stages: " + "; ".join(ln.removeprefix("study: ") for ln in lines[k]))
        print(f"  warm ratio old / new: {warm['old'] / warm['new']:.2f}x  "
              "(targets: cold <= 10 s, warm <= 3 s)")
    if "--old-set" in sys.argv:
        cfg = os.path.join(tempfile.mkdtemp(), "old.toml")
        with open(cfg, "w") as f:
            f.write('[controllers]\nmethods = ["passive", "lqr", "hinf", "ffhinf", '
                    '"scheduled"]\n')
        t, _ = study(new, tempfile.mkdtemp(), "--config", cfg, "--no-cache")
        print(f"\n0.1 controller set (lqr, hinf, ffhinf, scheduled), cold: {t:.1f} s")
    print(f"\nload after: {_load()}")


if __name__ == "__main__":
    main()
