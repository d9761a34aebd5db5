"""Wheelbase and look-ahead preview at varying speed for the vehicle family: the H2 cost
against the same-weight LQ without preview, the rear axle's gain, what a noisy look-ahead
sensor leaves, and the speed-aware loop against a constant-τ one on an accelerating car.

Run: python examples/preview.py
"""

import numpy as np

import ridebands as rb
from ridebands import comfort
from ridebands.synthesis.preview import design_preview, design_preview_bank, simulate_preview

# stationary figures at 14 m/s: the full car has a delay line per front track
for car, ell in ((rb.HalfCar(), 0.0), (rb.FullCar(), 0.0), (rb.QuarterCar(), 2.0)):
    d = design_preview(car, speed=14.0, lookahead=ell, dx=0.05)
    rear = [k for k in d.rms if k.startswith("stroke")][-1]
    print(f"{car.kind:7s} look-ahead {ell:g} m: cost {d.cost_ratio:.3f}x the LQ without "
          f"preview, {rear} RMS {d.rms[rear] / d.reference_rms[rear]:.3f}x")

# a look-ahead sensor with an error of r times the road's RMS: between exact and none
for r in (0.0, 0.5, 1.0, 2.0):
    d = design_preview(rb.HalfCar(), speed=10.0, lookahead=2.0, dx=0.05, lookahead_noise=r)
    print(f"look-ahead 2 m, sensor noise ratio {r:g}: cost {d.cost_ratio:.3f}x")

# from rest at 2 m/s²: the exact lag τ(t) against a constant τ at the mean speed
car = rb.HalfCar()
bank = design_preview_bank(car, speeds=[2.0, 8.0, 14.0, 20.0], dx=0.05)
motion = rb.ConstantAcceleration(2.0)
t = np.arange(0.0, 8.0, 1e-3)
road = rb.RoadProfile.iso8608("C", x_end=70.0, seed=1)
for const in (False, True):
    out = simulate_preview(bank, road, motion, t, constant_tau=const)
    print(f"{'constant τ' if const else 'exact τ(t)'}: pitch a_w "
          f"{comfort.a_w(out['phi_c_ddot'], 1000.0, 'We', factor=0.40):.4f} m/s², rear "
          f"tire-load peak {np.abs(out['tire_r']).max() / car.static_tire_loads[1]:.3f}")
