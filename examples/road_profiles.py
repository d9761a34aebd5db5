"""ISO 8608 roads: a spatial profile's PSD against the class line, and the filtered-white-
noise road of Eq. 2 with the correct gain and the paper's printed one.

Run: python examples/road_profiles.py
"""

import numpy as np
import scipy.signal

from ridebands import road
from ridebands.motion import ConstantSpeed

profile = road.RoadProfile.iso8608("C", x_end=1000.0, seed=1, x_start=0.0)
x = np.arange(0, 1000.0, 0.05)
n, G = scipy.signal.welch(profile.height(x), fs=20.0, nperseg=4096)
for n0 in (0.1, 0.5, 2.0):
    k = np.argmin(np.abs(n - n0))
    print(f"n = {n[k]:.3f} cycles/m: Welch {G[k]:.3e} m³, ISO {road.iso8608_psd(n[k], 'C'):.3e} m³")

t = np.linspace(0, 60, 6001)
for gain in ("iso", "paper"):
    q = road.filtered_noise_road(ConstantSpeed(20.0), t, "C", seed=0, n_runs=2000, gain=gain)
    print(f"filtered noise ({gain:5s} gain): std {1e3 * q[:, -1].std():.2f} mm, "
          f"theory {1e3 * np.sqrt(road.road_filter_variance('C', gain)):.2f} mm")
print(road.road_filter(20.0, "C"))
