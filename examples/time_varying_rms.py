"""Exact RMS(t) of the paper's case by pseudo-excitation, checked against a Monte Carlo.

Run: python examples/time_varying_rms.py
"""

import numpy as np

import ridebands as rb
from ridebands import stochastic
from ridebands.scenario import Scenario

sc = Scenario(duration=6.0)
sys = rb.half_car_model(sc.vehicle)
pem = stochastic.pem(sys, "C", sc.motion, np.linspace(0, 6, 301),
                     outputs=["z_c_ddot", "phi_c_ddot"])
mc = stochastic.monte_carlo(sys, "C", sc.motion, sc.time_grid(), n_runs=200,
                            outputs=["z_c_ddot"], seed=sc.seed)
print(f"z_c_ddot RMS at 6 s: PEM {pem.rms['z_c_ddot'][-1]:.4f} m/s², Monte Carlo (200 runs) "
      f"{mc.rms['z_c_ddot'][-1]:.4f} [{mc.lower['z_c_ddot'][-1]:.4f}, "
      f"{mc.upper['z_c_ddot'][-1]:.4f}]")
