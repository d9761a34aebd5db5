"""The dynamic frequency domain of the paper's case from its evolutionary PSD.

Run: python examples/dfd_tracking.py
"""

import numpy as np

import ridebands as rb
from ridebands import stochastic, timefreq

m = rb.ConstantAcceleration(2.0)
r = stochastic.pem(rb.half_car_model(), "C", m, np.linspace(0, 14, 141), outputs=["z_c_ddot"])
tfr = timefreq.from_epsd(r.epsd, "z_c_ddot", np.arange(0.05, 25, 0.05))
band = timefreq.track_band(tfr, weighting="Wk")
for t in (1, 4, 8, 12):
    k = int(np.argmin(abs(band.t - t)))
    print(f"t = {t:2d} s, v = {m.v(t):4.1f} m/s: ridge {band.f_peak[k]:.2f} Hz, "
          f"band {band.f_lo[k]:.2f}-{band.f_hi[k]:.2f} Hz")
print("summary:", {k: round(v, 2) for k, v in band.summary().items()})
