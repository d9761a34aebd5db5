"""Paper case (14 s at 1000 Hz, sampled inputs): ridebands.simulate vs control.forced_response.

Run: python benchmarks/bench_simulate.py
"""

import control
import numpy as np
from _common import best_of, machine

import ridebands as rb
from ridebands.scenario import Scenario


def main():
    sc = Scenario()
    sys = rb.half_car_model(sc.vehicle)
    t = sc.time_grid()
    w = sc.wheel_inputs()
    u = w.sample(t)
    t_fr, ref = best_of(lambda: control.forced_response(sys, t, u))
    t_rb, got = best_of(lambda: rb.simulate(sys, t, u, method="linear", initial_state=None))
    t_gl3, _ = best_of(lambda: rb.simulate(sys, t, w, method="gl3"))
    diff = np.linalg.norm(got.outputs - ref.outputs) / np.linalg.norm(ref.outputs)
    print(f"machine: {machine()}")
    print(f"control.forced_response      {1e3 * t_fr:8.2f} ms")
    print(f"ridebands.simulate (linear)  {1e3 * t_rb:8.2f} ms   speed-up {t_fr / t_rb:5.1f}x"
          f"   relative difference {diff:.1e}")
    print(f"ridebands.simulate (gl3, callable road incl.) {1e3 * t_gl3:8.2f} ms")


if __name__ == "__main__":
    main()
