"""Preview (#16): wheelbase and look-ahead preview against the same-weight LQ without preview,
at constant speeds and on the paper case (from rest at 2 m/s², exact τ(t)), with the
constant-τ variant and the bank's design time.

Run: python benchmarks/bench_preview.py
"""

import time

import numpy as np

import ridebands as rb
from ridebands import comfort
from ridebands.synthesis import design_lqr
from ridebands.synthesis.preview import design_preview, design_preview_bank, simulate_preview

car = rb.HalfCar()
print("| case | cost / non-preview | rear stroke RMS | rear tire load RMS | pitch RMS "
      "| design (s) |")
print("|---|---|---|---|---|---|")
for v, ell in ((14.0, 0.0), (28.0, 0.0), (10.0, 2.0)):
    t0 = time.perf_counter()
    d = design_preview(car, speed=v, lookahead=ell)
    el = time.perf_counter() - t0
    r = {k: d.rms[k] / d.reference_rms[k] for k in ("stroke_r", "load_r", "phi_c_ddot")}
    print(f"| {v:g} m/s, ℓ = {ell:g} m | {d.cost_ratio:.3f} | {r['stroke_r']:.3f}× | "
          f"{r['load_r']:.3f}× | {r['phi_c_ddot']:.3f}× | {el:.2f} |")

print("\nthe vehicle family (14 m/s wheelbase preview; the quarter car with ℓ = 2 m at 10 m/s):")
for name, other, kw in (("full car (Table 1 axle, 1.5 m tracks)", rb.FullCar(), {"speed": 14.0}),
                        ("full car, look-ahead 1 m", rb.FullCar(),
                         {"speed": 14.0, "lookahead": 1.0}),
                        ("quarter car, look-ahead 2 m", rb.QuarterCar(),
                         {"speed": 10.0, "lookahead": 2.0})):
    t0 = time.perf_counter()
    d = design_preview(other, **kw)
    el = time.perf_counter() - t0
    rear = [k for k in d.rms if k.startswith("stroke")][-1]
    load = [k for k in d.rms if k.startswith("load")][-1]
    print(f"  {name}: cost {d.cost_ratio:.3f}; {rear} {d.rms[rear] / d.reference_rms[rear]:.3f}×,"
          f" {load} {d.rms[load] / d.reference_rms[load]:.3f}×; {el:.2f} s")

print("\nnoise on the look-ahead sensor (10 m/s, ℓ = 2 m; r = error RMS / sample RMS):")
wb = design_preview(car, speed=10.0).cost_ratio
for r in (0.0, 0.25, 0.5, 1.0, 2.0, 4.0):
    d = design_preview(car, speed=10.0, lookahead=2.0, lookahead_noise=r)
    print(f"  r = {r:<5g} cost {d.cost_ratio:.4f}   (wheelbase only {wb:.4f})")

print("\nconvergence in the tap spacing (cost ratio):")
for dx in (0.1, 0.05, 0.025, 0.0125):
    row = [design_preview(car, speed=v, lookahead=ell, dx=dx).cost_ratio
           for v, ell in ((5.0, 0.0), (14.0, 0.0), (10.0, 2.0))]
    print(f"  dx = {dx:<6g} 5 m/s {row[0]:.4f}   14 m/s {row[1]:.4f}   10 m/s + 2 m {row[2]:.4f}")

speeds = [2.0, 6.0, 10.0, 14.0, 18.0, 22.0, 26.0, 30.0]
t0 = time.perf_counter()
bank = design_preview_bank(car, speeds=speeds)
print(f"\n8-speed preview bank: {time.perf_counter() - t0:.2f} s")

# the paper case: from rest at 2 m/s² for 14 s on a class C road, 1 kHz
motion = rb.ConstantAcceleration(a=2.0)
t = np.arange(0.0, 14.0, 1e-3)
road = rb.RoadProfile.iso8608("C", x_end=200.0, seed=0)
lqr = design_lqr(car)
# the non-preview LQR in the same loop: its gain on the states, none on the taps
ref_bank = [type(b)(**{**b.__dict__, "Kp": np.zeros_like(b.Kp),
                       "Kx": np.asarray(lqr.controller.D)}) for b in bank]
cases = {"LQR (no preview)": (ref_bank, False), "preview, exact τ(t)": (bank, False),
         "preview, constant τ at the mean speed": (bank, True)}
c = rb.synthesis.Constraints()
loads = car.static_tire_loads
print("\n| paper case | a_w (m/s²) | pitch a_w (rad/s²) | stroke peak f/r (m) | "
      "tire-load ratio f/r | force peak (N) | time (s) |")
print("|---|---|---|---|---|---|---|")
for label, (b, const) in cases.items():
    t0 = time.perf_counter()
    out = simulate_preview(b, road, motion, t, constant_tau=const)
    el = time.perf_counter() - t0
    aw = comfort.a_w(out["z_c_ddot"], 1000.0, "Wk")
    pw = comfort.a_w(out["phi_c_ddot"], 1000.0, "We")
    sp = [np.abs(out[k]).max() for k in ("defl_f", "defl_r")]
    tl = [np.abs(out[k]).max() / L for k, L in zip(("tire_f", "tire_r"), loads, strict=True)]
    fp = max(np.abs(out["u_f"]).max(), np.abs(out["u_r"]).max())
    ok = max(sp) <= c.stroke and max(tl) <= c.tire_load_ratio and fp <= c.force
    print(f"| {label} | {aw:.4f} | {pw:.4f} | {sp[0]:.4f} / {sp[1]:.4f} | {tl[0]:.3f} / "
          f"{tl[1]:.3f} | {fp:.0f} | {el:.1f} |{'' if ok else ' breaks a limit'}")
