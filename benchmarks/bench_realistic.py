"""Realistic designs (#15) and the engine's Riccati path (#13): the comfort H2 output
feedback by Riccati equations with Lagrange multipliers against the engine's LMIs on the same
plant, the exact payload certificate against an eigenvalue grid, and the cost-of-realism
stages of the paper case, and the engine's classic output-feedback H∞ on the ``hinf-of``
plant in the γ² form with its re-scaling stopped when γ moves by 0.1 % (the defaults),
against the previous symmetric form stopped at 1e-5 — the form and the tolerance passed
explicitly to ``engine.hinf_problem``.

Run: python benchmarks/bench_realistic.py [--lmi-half] [--ffhinf-of]
(the half car's H2 LMI takes minutes, ffhinf-of about 2.5)
"""

import sys
import time

import numpy as np

import ridebands as rb
from ridebands import study
from ridebands.synthesis import engine, h2syn
from ridebands.synthesis import realistic as rl
from ridebands.synthesis.plants import performance_outputs

cars = [("quarter", rb.QuarterCar())] + ([("half", rb.HalfCar())] if "--lmi-half" in sys.argv
                                          else [])
print("| plant | Riccati + multipliers | LMIs | norm (Riccati / LMI) |")
print("|---|---|---|---|")
for name, car in cars:
    P, nmeas, ncon, limits = rl.comfort_plant(car, speed=28.0, sensors=rl.Sensors().scaled(0.1))
    P, _ = rl._shift_d22(P, nmeas, ncon)
    t0 = time.perf_counter()
    _, _, n_r, info_r = h2syn(P, nmeas, ncon, constraints=limits, margin=0.1)
    t_r = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, _, n_l, info_l = h2syn(P, nmeas, ncon, constraints=limits, margin=0.1, riccati=False)
    t_l = time.perf_counter() - t0
    print(f"| {name} car comfort plant ({P.nstates} states) | {t_r:.3f} s | {t_l:.1f} s "
          f"({info_l.status}) | {n_r:.5f} / {n_l:.5f} |")

print("\n| payload certificate (±20 %) | guardian map | 41-point eigenvalue grid | agree |")
print("|---|---|---|---|")
for name, car in (("quarter", rb.QuarterCar()), ("half", rb.HalfCar()), ("full", rb.FullCar())):
    K = rl.design_h2_of(car, speed=28.0).controller
    t0 = time.perf_counter()
    g = rl.payload_stability(car, K, payload=rl.Payload(0.2), margin=0.1)
    t_g = time.perf_counter() - t0
    t0 = time.perf_counter()
    worst = -np.inf
    for r in np.linspace(0.8, 1.2, 41):
        v = car if abs(r - 1) < 1e-12 else rl.Payload(abs(r - 1)).vehicles(car)[int(r > 1)]
        loop = rl.output_feedback_loop(v, K)
        A = np.asarray(rb.synthesis.verify.deflate_kinematic(loop).A)
        worst = max(worst, float(np.linalg.eigvals(A).real.max()))
    t_e = time.perf_counter() - t0
    print(f"| {name} car | {t_g:.3f} s ({g['certified']}) | {t_e:.3f} s (max Re λ {worst:.3f})"
          f" | {g['certified'] == (worst < -0.1)} |")

sc = rb.Scenario()
check = sc.check()
t0 = time.perf_counter()
rows = study.realism_costs(sc, band=(6.55, 9.25), check=check)
el = time.perf_counter() - t0
print(f"\ncost of realism, paper case: {el:.1f} s")
print("| stage | a_v / passive | pitch / passive |")
print("|---|---|---|")
for r in rows:
    print(f"| {r['stage']} | {r.get('a_v_ratio', float('nan')):.3f} | "
          f"{r.get('pitch_ratio', float('nan')):.3f} |")


print("\n| design (the engine on its plant) | γ² form, re-scaling settled at 0.1 % | previous: "
      "symmetric form, 1e-5 | verified γ (now / previous) |")
print("|---|---|---|---|")
cases = [("hinf-of, quarter car", rb.QuarterCar(), None), ("hinf-of, half car", rb.HalfCar(), None)]
if "--ffhinf-of" in sys.argv:  # about 2.5 min
    cases.append(("ffhinf-of, half car, 6.55-9.25 Hz", rb.HalfCar(), (6.55, 9.25)))
for name, car, band in cases:
    # the plant and the call of rl.design_hinf_of (its time-domain check aside)
    cc = rb.synthesis.Constraints()
    P, nmeas, ncon, limits = rl.hinf_plant(car, cc, band_hz=band)
    P, _ = rl._shift_d22(P, nmeas, ncon)
    nobj = len(performance_outputs(car))
    out = {}
    for form, tol in (("gamma2", 1e-3), ("symmetric", 1e-5)):
        t0 = time.perf_counter()
        problem = engine.hinf_problem(P, nmeas, ncon, hinf_form=form, settled=tol,
                                      objective=list(P.output_labels[:nobj]),
                                      constraints=limits, margin=cc.margin)
        _, _, gamma, info = engine.solve_hinf(problem)
        out[form] = (time.perf_counter() - t0, gamma,
                     sum(1 for s in info.solves if s.get("step") == "scaling"))
    (t1, g1, n1), (t0_, g0, n0) = out["gamma2"], out["symmetric"]
    print(f"| {name} | {t1:.1f} s ({n1} solves) | {t0_:.1f} s ({n0} solves) | "
          f"{g1:.5g} / {g0:.5g} ({100 * (g1 / g0 - 1):+.2f} %) |")
