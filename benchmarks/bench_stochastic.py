"""Exact RMS(t) of the paper case (z̈_c and φ̈_c, class C, from rest at 2 m/s², 14 s): PEM
against a 100-run Monte Carlo of the same case, side by side; covariance propagation; and a
1000-run Monte Carlo.

Run: python benchmarks/bench_stochastic.py
"""

import time

import numpy as np
from _common import best_of, machine

import ridebands as rb
from ridebands import stochastic as st
from ridebands.scenario import Scenario


def main():
    sc = Scenario()
    sys = rb.half_car_model(sc.vehicle)
    out = ["z_c_ddot", "phi_c_ddot"]
    t = np.linspace(0, 14, 701)  # 20 ms: RMS(t) converged to 1e-5 in time (docs/statistics.md)
    t_pem, r = best_of(lambda: st.pem(sys, "C", sc.motion, t, out), repeat=5)
    t_mc100, mc = best_of(lambda: st.monte_carlo(sys, sc, 100, outputs=out, progress=False),
                          repeat=3)
    t_cov, _ = best_of(lambda: st.covariance(None, "C", sc.motion, sc.time_grid(), out),
                       repeat=1)
    t0 = time.perf_counter()
    st.monte_carlo(sys, sc, 1000, outputs=out, progress=False)
    t_mc1000 = time.perf_counter() - t0
    print(f"machine: {machine()}")
    print(f"PEM (401 spatial frequencies, 701 times)  {t_pem:7.3f} s   "
          f"(convergence estimate {r.info['convergence']:.1e})")
    print(f"Monte Carlo, 100 runs (1000 Hz)             {t_mc100:7.3f} s   "
          f"PEM is {t_mc100 / t_pem:.1f}x faster")
    print(f"covariance propagation (Padé, 14001 steps)  {t_cov:7.3f} s")
    print(f"Monte Carlo, 1000 runs                      {t_mc1000:7.3f} s")
    half = np.interp(14.0, mc.t, (mc.upper['z_c_ddot'] - mc.lower['z_c_ddot']) / 2
                     / mc.rms['z_c_ddot'])
    print(f"(a 100-run Monte Carlo's 99 % band at 14 s is ±{100 * half:.0f} % of the RMS)")


if __name__ == "__main__":
    main()
