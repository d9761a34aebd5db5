"""Road generation + evaluation at every time and Gauss point of the paper case (front and
rear wheel): FFT + spline (RoadProfile) vs the direct harmonic sum with the same harmonics;
and how the wheel inputs of an ensemble (10 runs, 1 kHz) cost with the distance driven, from
rest at 2 m/s² for 14, 28 and 56 s (distance ∝ T²) and at 20 m/s (distance ∝ T).

Run: python benchmarks/bench_road.py
"""

import numpy as np
from _common import best_of, machine

import ridebands as rb
from ridebands import ptim
from ridebands.scenario import Scenario


def scaling():
    car = rb.HalfCar()
    labels = rb.half_car_model(car).input_labels
    for motion in (rb.ConstantAcceleration(2.0), rb.ConstantSpeed(20.0)):
        rows = []
        for T in (14.0, 28.0, 56.0):
            t = np.arange(0.0, T, 1e-3)
            ri = rb.RandomInputs("C", motion, car, seed=1)
            el, _ = best_of(lambda ri=ri, t=t: ri.realise(t[-1], n_runs=10)
                            .for_inputs(labels)(t), repeat=3)
            rows.append((T, float(motion.s(t[-1])), el))
        slope = np.polyfit(np.log([r[1] for r in rows]), np.log([r[2] for r in rows]), 1)[0]
        print(f"{motion!r}: " + "; ".join(f"{T:.0f} s {d:.0f} m {el:.3f} s "
                                           f"({1e6 * el / d / 10:.1f} µs/m/run)"
                                           for T, d, el in rows)
              + f"; cost ∝ distance^{slope:.2f}")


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
    scaling()


if __name__ == "__main__":
    main()
