"""Synthesis timings and figures: one FF-H∞ design of the half-car (scalar search included),
EF-H∞ and LQR for comparison, a scheduled bank of 8 speeds; the Wk-weighted RMS of z̈_c over
the paper case (PEM) against passive.

Run: python benchmarks/bench_synthesis.py
"""

import time
import warnings

import numpy as np
from _common import machine

import ridebands as rb
from ridebands import stochastic
from ridebands.synthesis import (
    design_ffhinf,
    design_hinf,
    design_lqr,
    design_scheduled,
    tracked_band,
)

warnings.simplefilter("ignore")


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    car = rb.HalfCar()
    passive = rb.half_car_model(car, road_input="velocity")
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 14, 701)
    aw_p = stochastic.weighted_rms(passive, "z_c_ddot", "Wk", "C", m, t)["overall"]
    dfd = tracked_band()
    print(f"machine: {machine()}")
    print(f"passive a_w (Wk, z̈_c, PEM over the paper case): {aw_p:.4f} m/s²; DFD band {dfd}")
    print("band | design | time s | in-band peak | passive | ratio | vs EF | H∞ | stroke m | "
          "tire ratio | force N | a_w reduction")
    for band in ((4.0, 7.0), (4.0, 8.0), dfd):
        ef, t_ef = timed(lambda band=band: design_hinf(car, report_band=band))
        ff, t_ff = timed(lambda band=band: design_ffhinf(car, band_hz=band))
        for name, d, el in (("hinf", ef, t_ef), ("ffhinf", ff, t_ff)):
            v = d.verified
            aw = stochastic.weighted_rms(d.closed_loop, "z_c_ddot", "Wk", "C", m, t)["overall"]
            print(f"{band[0]:.2f}-{band[1]:.2f} | {name} | {el:.1f} | {v['band_peak']:.3f} | "
                  f"{v['passive_band_peak']:.3f} | {v['band_peak'] / v['passive_band_peak']:.3f}"
                  f" | {1 - v['band_peak'] / ef.verified['band_peak']:+.3f} | {v['hinf']:.3f} | "
                  f"{v['stroke_peak_m']:.4f} | {v['tire_load_ratio_peak']:.3f} | "
                  f"{v['force_peak_n']:.0f} | {1 - aw / aw_p:.3f}")
    lq, t_lq = timed(lambda: design_lqr(car))
    aw = stochastic.weighted_rms(lq.closed_loop, "z_c_ddot", "Wk", "C", m, t)["overall"]
    v = lq.verified
    print(f"lqr: {t_lq:.2f} s, a_w reduction {1 - aw / aw_p:.3f}, stroke {v['stroke_peak_m']:.4f},"
          f" tire {v['tire_load_ratio_peak']:.3f}, force {v['force_peak_n']:.0f} N")
    sch, t_sch = timed(lambda: design_scheduled(car))
    v = sch.verified
    print(f"scheduled bank of {len(sch.extra['speeds'])} speeds ({sch.solver['designs']} distinct"
          f" bands): {t_sch:.1f} s; LTV run: stroke {v['stroke_peak_m']:.4f}, tire "
          f"{v['tire_load_ratio_peak']:.3f}, force {v['force_peak_n']:.0f} N")


if __name__ == "__main__":
    main()
