"""Road generation + evaluation at every time and Gauss point of the paper case (front and
rear wheel): FFT + spline (RoadProfile) vs the direct harmonic sum with the same harmonics.

Run: python benchmarks/bench_road.py
"""

import numpy as np
from _common import best_of, machine

from ridebands import ptim
from ridebands.scenario import Scenario


def main():
    sc = Scenario()
    t = sc.time_grid()
    s = sc.motion.s(np.concatenate([t, ptim.gauss_times(t).ravel()]))
    x = np.concatenate([s, s - sc.vehicle.wheelbase])

    def fast():
        prof = sc.road_profile()
        return prof.height(x)

    t_fast, q = best_of(fast)
    prof = sc.road_profile()
    t_direct, ref = best_of(lambda: prof.harmonic_sum(x), repeat=1)
    err = np.sqrt(np.mean((q - ref) ** 2) / np.mean(ref**2))
    print(f"machine: {machine()}")
    print(f"{x.size} positions, {prof.n.size} harmonics, FFT grid {prof.n_grid}")
    print(f"direct harmonic sum        {t_direct:8.3f} s")
    print(f"RoadProfile (FFT + spline) {t_fast:8.4f} s   speed-up {t_direct / t_fast:7.0f}x"
          f"   relative RMS difference {err:.1e}")


if __name__ == "__main__":
    main()
