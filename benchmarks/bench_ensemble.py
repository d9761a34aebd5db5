"""1000 realisations of the paper case, roads included: ridebands.simulate_ensemble
(batched PTIM) vs a loop of control.forced_response over the same inputs (timed on 20 runs
and scaled).

Run: python benchmarks/bench_ensemble.py
"""

import time

import control
import numpy as np
from _common import machine

import ridebands as rb
from ridebands.scenario import Scenario


def main(n_runs: int = 1000):
    sc = Scenario()
    sys = rb.half_car_model(sc.vehicle)
    t0 = time.perf_counter()
    r = rb.simulate_ensemble(sys, sc.time_grid(), sc.random_inputs(), n_runs=n_runs,
                             outputs=["z_c_ddot", "phi_c_ddot"])
    wall = time.perf_counter() - t0
    t = sc.time_grid()
    n_ref = 20
    t0 = time.perf_counter()
    prof = sc.road_profile(n_runs=n_ref)
    u = sc.wheel_inputs(prof).sample(t)
    ys = [control.forced_response(sys[["z_c_ddot", "phi_c_ddot"], :], t, u[j],
                                  X0=rb.simulate.__globals__["_equilibrium"](
                                      np.asarray(sys.A), np.asarray(sys.B), u[j][:, :1].T)[0])
          .outputs for j in range(n_ref)]
    per_run = (time.perf_counter() - t0) / n_ref
    diff = max(np.max(np.abs(ys[j] - r.outputs[:, j])) / np.max(np.abs(ys[j]))
               for j in range(n_ref))
    rms = np.sqrt(np.mean(r.outputs**2, axis=1))
    print(f"machine: {machine()}")
    print(f"ridebands.simulate_ensemble: {n_runs} runs in {wall:.2f} s "
          f"({1e3 * wall / n_runs:.2f} ms/run)")
    print(f"forced_response loop: {1e3 * per_run:.1f} ms/run -> {per_run * n_runs:.1f} s for "
          f"{n_runs}; ratio {per_run * n_runs / wall:.1f}x; max relative difference {diff:.1e}")
    print(f"ensemble RMS over time and runs: z_c_ddot {np.sqrt(np.mean(rms[0]**2)):.4f} m/s², "
          f"phi_c_ddot {np.sqrt(np.mean(rms[1]**2)):.4f} rad/s²")


if __name__ == "__main__":
    main()
