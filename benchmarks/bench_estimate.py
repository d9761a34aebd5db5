"""The up-front estimate (ridebands.budget) against the measured wall time of the same work,
in one process, on cases other than the defaults too; prints measured/estimated.

The estimate is an order of magnitude (a cost model measured once on the development machine):
a ratio between 0.3 and 3 is what it is for — announce long work and refuse --max-time.

    python benchmarks/bench_estimate.py
"""

import time

from _common import machine

from ridebands.analyses import design_for, rms_cases, simulation_summary
from ridebands.budget import estimate
from ridebands.motion import ConstantSpeed
from ridebands.scenario import Scenario
from ridebands.synthesis.preview import design_preview
from ridebands.vehicles import FullCar, HalfCar, QuarterCar


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main():
    print(machine(), "(shared machine: single runs, not best-of)")
    cases = [
        ("simulate, paper case", "simulate", Scenario(), {},
         lambda sc: simulation_summary(sc)),
        ("simulate, full car 120 s", "simulate", Scenario(vehicle=FullCar(), duration=120.0),
         {}, lambda sc: simulation_summary(sc)),
        ("simulate, quarter car at 20 m/s, 60 s at 5 kHz", "simulate",
         Scenario(vehicle=QuarterCar(), motion=ConstantSpeed(20.0), duration=60.0, fs=5000.0),
         {}, lambda sc: simulation_summary(sc)),
        ("rms by PEM, one acceleration", "rms", Scenario(), {"accels": [2.0]},
         lambda sc: rms_cases(sc, [2.0])),
        ("design lqr, band 4-7 Hz", "design", Scenario(duration=6.0),
         {"method": "lqr", "band": (4.0, 7.0)},
         lambda sc: design_for(sc, "lqr", band=(4.0, 7.0))),
        ("design hinf, quarter car, band 4-7 Hz", "design",
         Scenario(vehicle=QuarterCar(), duration=6.0), {"method": "hinf", "band": (4.0, 7.0)},
         lambda sc: design_for(sc, "hinf", band=(4.0, 7.0))),
        ("design h2-of, half car, auto band", "design", Scenario(duration=6.0),
         {"method": "h2-of", "band": "auto"},
         lambda sc: design_for(sc, "h2-of", band="auto")),
    ]
    print(f"{'case':52s} {'estimate':>9s} {'measured':>9s} {'ratio':>6s}")
    for label, cmd, sc, opts, fn in cases:
        e = estimate(cmd, sc, **opts)
        t = _timed(lambda sc=sc, fn=fn: fn(sc))
        print(f"{label:52s} {e.seconds:8.2f}s {t:8.2f}s {t / e.seconds:6.2f}")
    import tempfile
    from pathlib import Path

    from ridebands import beam
    from ridebands.paper import write_paper
    from ridebands.sweep import run_sweep, sample_cases

    for label, opts in (("validate, defaults", {}),
                        ("validate, 60 elements, every mode", {"n_elements": 60,
                                                               "n_modes": None}),
                        ("validate, 4 s, steps down to 5e-5 s",
                         {"duration": 4.0, "dts": (1e-3, 5e-4, 1e-4, 5e-5)})):
        e = estimate("validate", None, **opts)
        t = _timed(lambda opts=opts: beam.validate(**opts))
        print(f"{label:52s} {e.seconds:8.2f}s {t:8.2f}s {t / e.seconds:6.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        e = estimate("paper", None)
        t = _timed(lambda: write_paper(Path(tmp) / "paper"))
        print(f"{'paper':52s} {e.seconds:8.2f}s {t:8.2f}s {t / e.seconds:6.2f}")
        f = Path(tmp) / "sweep.toml"
        f.write_text('[vehicle]\nkind = "quarter"\n[simulation]\nduration = 4.0\n'
                     '[controllers]\nband = [4.0, 7.0]\n[grid]\n"road.class" = ["B", "C"]\n'
                     'controller = ["passive", "lqr", "h2-of"]\n')
        cases, n = sample_cases(f)
        e = estimate("sweep", None, cases=cases, n_cases=n, workers=2)
        t = _timed(lambda: run_sweep(f, Path(tmp) / "out", workers=2))
        print(f"{'sweep, quarter car, 6 cases, 2 workers':52s} {e.seconds:8.2f}s {t:8.2f}s "
              f"{t / e.seconds:6.2f}")
    for ell in (2.0, 6.0):
        from ridebands.synthesis.preview import preview_size

        s = preview_size(HalfCar(), ell, 0.025)
        t = _timed(lambda ell=ell: design_preview(HalfCar(), speed=14.0, lookahead=ell))
        print(f"{'one preview design, look-ahead ' + format(ell, 'g') + ' m':52s} "
              f"{s['seconds']:8.2f}s {t:8.2f}s {t / s['seconds']:6.2f}")


if __name__ == "__main__":
    main()
