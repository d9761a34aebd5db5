"""Exact RMS(t) of the paper case (z̈_c and φ̈_c, class C, from rest at 2 m/s², 14 s): PEM
against a 100-run Monte Carlo of the same case, side by side; covariance propagation (this
round's block-wise Van Loan against the 2^N algorithm on the 2n × 2n block matrix, timed in the
same run); and a 1000-run Monte Carlo (runs stepped together against the modal recurrence),
with its peak traced memory; the study's heaviest PEMs against the previous PEM kernel
(_pem_before.py, commit a4ab108).

Run: python benchmarks/bench_stochastic.py
"""

import contextlib
import tracemalloc

import numpy as np
from _common import best_of, machine

import ridebands as rb
from ridebands import ptim
from ridebands import stochastic as st
from ridebands.scenario import Scenario


@contextlib.contextmanager
def _previous_pem():
    """ridebands.stochastic.pem replaced by the kernel before this round (_pem_before.py)."""
    from _pem_before import pem_before

    new = st.pem
    st.pem = pem_before
    try:
        yield
    finally:
        st.pem = new


def van_loan_2n_block(A, BBt, dt):
    """The previous kernel: the 2^N algorithm on the whole block matrix."""
    n = A.shape[-1]
    M = np.zeros(A.shape[:-2] + (2 * n, 2 * n))
    M[..., :n, :n] = -A
    M[..., :n, n:] = BBt
    M[..., n:, n:] = np.swapaxes(A, -1, -2)
    E = ptim.expm_2n(M, dt)
    Phi = np.swapaxes(E[..., n:, n:], -1, -2)
    return Phi, Phi @ E[..., :n, n:]


def main():
    sc = Scenario()
    sys = rb.half_car_model(sc.vehicle)
    out = ["z_c_ddot", "phi_c_ddot"]
    t = np.linspace(0, 14, 701)  # 20 ms: RMS(t) converged to 1e-5 in time (docs/statistics.md)
    grid = sc.time_grid()

    def mc(n):
        return st.monte_carlo(sys, sc.road, sc.motion, grid, n_runs=n, wheels=sc.vehicle,
                              outputs=out)

    def cov():
        return st.covariance(sys, "C", sc.motion, grid, outputs=out)

    t_pem, r = best_of(lambda: st.pem(sys, "C", sc.motion, t, outputs=out), repeat=5)
    t_mc100, m100 = best_of(lambda: mc(100), repeat=3)
    t_cov, c_new = best_of(cov, repeat=5)
    new_kernel = st._van_loan
    st._van_loan = van_loan_2n_block
    try:
        t_cov_old, c_old = best_of(cov, repeat=3)
    finally:
        st._van_loan = new_kernel
    d_cov = max(np.max(np.abs(c_new.rms[k] - c_old.rms[k])) / np.max(c_old.rms[k]) for k in out)
    t_mc1000, m_new = best_of(lambda: mc(1000), repeat=3)
    tracemalloc.start()
    mc(1000)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    batch = ptim.BATCH_RUNS
    ptim.BATCH_RUNS = 10**9  # every chunk by the modal recurrence, as before
    try:
        t_mc1000_old, m_old = best_of(lambda: mc(1000), repeat=1)
    finally:
        ptim.BATCH_RUNS = batch
    d_mc = max(np.max(np.abs(m_new.rms[k] - m_old.rms[k])) / np.max(m_old.rms[k]) for k in out)
    print(f"machine: {machine()}")
    print(f"PEM (401 spatial frequencies, 701 times)  {t_pem:7.3f} s   "
          f"(convergence estimate {r.info['convergence']:.1e})")
    print(f"Monte Carlo, 100 runs (1000 Hz)             {t_mc100:7.3f} s   "
          f"PEM is {t_mc100 / t_pem:.1f}x faster")
    print(f"covariance propagation (Padé, 14001 steps)  {t_cov:7.3f} s   2^N on the block "
          f"matrix {t_cov_old:.3f} s: {t_cov_old / t_cov:.1f}x; RMS equal to {d_cov:.1e} "
          "of its peak")
    print(f"Monte Carlo, 1000 runs                      {t_mc1000:7.3f} s   modal recurrence "
          f"{t_mc1000_old:.3f} s: {t_mc1000_old / t_mc1000:.1f}x; RMS equal to {d_mc:.1e} "
          "of its peak; "
          f"peak traced memory {peak / 1e6:.0f} MB (outputs alone "
          f"{2 * 1000 * grid.size * 8 / 1e6:.0f} MB)")
    # the study's heaviest PEM: the comfort value a_v of the 30-state h2-of closed loop
    from ridebands.study import loop_noise
    from ridebands.synthesis import design_h2_of

    d = design_h2_of(sc.vehicle, sc.constraints, actuator=sc.actuator, sensors=sc.sensors,
                     speed=sc.design_speed)
    axes = [("z_c_ddot", "Wk", 1.0), ("phi_c_ddot", "We", 0.4)]
    noise = loop_noise(d.closed_loop, sc)
    t_cv, cv = best_of(lambda: st.comfort_value(d.closed_loop, axes, sc.road, sc.motion, t,
                                                delay=sc.delay, noise=noise), repeat=3)
    with _previous_pem():
        t_cv_old, cv_old = best_of(lambda: st.comfort_value(
            d.closed_loop, axes, sc.road, sc.motion, t, delay=sc.delay, noise=noise), repeat=3)
    print(f"PEM comfort value a_v of the {d.closed_loop.nstates}-state h2-of loop (701 times) "
          f"{t_cv:.3f} s; previous kernel {t_cv_old:.3f} s: {t_cv_old / t_cv:.1f}x; a_v "
          f"{cv['a_v']:.6f} m/s², equal to {abs(cv['a_v'] / cv_old['a_v'] - 1):.0e} "
          f"(the issue measured 2.43 s: {2.43 / t_cv:.1f}x)")
    # the full car's study statistics of its h2-of loop: RMS(t) of the body accelerations and
    # the comfort values; before, a PEM for each (previous kernel), now one PEM of both
    fc = Scenario(vehicle=rb.FullCar())
    df = design_h2_of(fc.vehicle, fc.constraints, actuator=fc.actuator, sensors=fc.sensors,
                      speed=fc.design_speed)
    fa = rb.comfort.seat_axes(fc.vehicle)
    perf = ["z_c_ddot", "phi_c_ddot", "theta_c_ddot"]
    fn = loop_noise(df.closed_loop, fc)
    t_fs, fs = best_of(lambda: st.comfort_value(df.closed_loop, fa, fc.road, fc.motion, t,
                                                delay=fc.delay, noise=fn, outputs=perf),
                       repeat=3)
    with _previous_pem():
        t_fs_old, fs_old = best_of(lambda: (
            st.pem(df.closed_loop, fc.road, fc.motion, t, outputs=perf, delay=fc.delay,
                   keep_spectrum=False),
            st.comfort_value(df.closed_loop, fa, fc.road, fc.motion, t, delay=fc.delay,
                             noise=fn)), repeat=3)
    d_fs = max(float(np.max(np.abs(np.sqrt(fs["rms"].rms[k]**2 - st.noise_variance(
        df.closed_loop, fn, t, outputs=[k])[k]) - fs_old[0].rms[k])) / np.max(
        fs_old[0].rms[k])) for k in perf)
    print(f"full car, {df.closed_loop.nstates}-state h2-of loop: RMS(t) and a_v "
          f"{t_fs:.3f} s; before (two PEMs, previous kernel) {t_fs_old:.3f} s: "
          f"{t_fs_old / t_fs:.1f}x; RMS equal to {d_fs:.0e}, a_v to "
          f"{abs(fs['a_v'] / fs_old[1]['a_v'] - 1):.0e}")
    half = np.interp(14.0, m100.t, (m100.upper['z_c_ddot'] - m100.lower['z_c_ddot']) / 2
                     / m100.rms['z_c_ddot'])
    print(f"(a 100-run Monte Carlo's 99 % band at 14 s is ±{100 * half:.0f} % of the RMS)")


if __name__ == "__main__":
    main()
