"""Designs an engineer could build: comfort-weighted H2 output feedback from noisy body
accelerometers and deflection sensors through 60 rad/s actuators, made robust to ±20 %
payload, against the ideal state-feedback bound — on a non-default car and road.

Run: python examples/realistic_designs.py [OUT_DIR]
"""

import sys

import control
import numpy as np

import ridebands as rb
from ridebands import stochastic, synthesis

car = rb.HalfCar(a=1.2, b=1.5, m_c=620.0)           # a shorter, heavier car than Table 1
motion = rb.ConstantSpeed(18.0)
t = np.array([0.0, 20.0])                            # stationary after 20 s
act, sens = synthesis.Actuator(60.0), synthesis.Sensors(body_accel=0.02)
# the case every design reads (each takes the fields it uses: h2 the road and speed only)
ctx = synthesis.DesignContext(car, road="D", speed=18.0, actuator=act, sensors=sens,
                              payload=synthesis.Payload(0.2))
ideal, real, robust = (synthesis.design(m, ctx) for m in ("h2", "h2-of", "robust"))
axes = rb.comfort.seat_axes(car)
passive = stochastic.comfort_value(rb.vehicle_model(car, road_input="velocity"), axes, "D",
                                   motion, t)
noise = {f"n_{s}": a for s, a in sens.channels(car).items()}
for d in (ideal, real, robust):
    n = noise if d.method != "h2" else None
    ex = stochastic.comfort_value(d.closed_loop, axes, "D", motion, t, noise=n)
    print(f"{d.method:7s} a_v {ex['a_v']:.3f} m/s² ({ex['a_v'] / passive['a_v']:.2f}× passive), "
          f"controller {d.controller.nstates} states, {d.info.family}")
print("robust:", robust.details.certificate["status"])
if len(sys.argv) > 1:
    from ridebands.files import prepare_out, save_figure

    w = np.geomspace(2 * np.pi * 0.3, 2 * np.pi * 30, 400)
    P = rb.vehicle_model(car, road_input="velocity")
    systems = [P[["z_c_ddot"], ["q_f_dot"]]] + [d.closed_loop[["z_c_ddot"], ["q_f_dot"]]
                                                  for d in (ideal, real, robust)]
    cp = control.bode_plot(systems, omega=w, label=["passive", "h2", "h2-of", "robust"],
                           plot_phase=False, Hz=True,
                           title="|z̈_c / q̇_f|: passive, ideal and realistic designs")
    save_figure(cp.figure, prepare_out(sys.argv[1]) / "realistic_bode.png")
