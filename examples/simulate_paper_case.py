"""The paper's case in ten lines: half-car on a class C road, from rest at 2 m/s² for 14 s.

Run: python examples/simulate_paper_case.py [OUT_DIR]
"""

import sys

import numpy as np

import ridebands as rb

car = rb.HalfCar()  # Table 1
model = rb.half_car_model(car)  # control.StateSpace, named signals
motion = rb.ConstantAcceleration(a=2.0, v0=0.0)
t = np.arange(0, 14.0 + 1e-9, 1e-3)
road = rb.RoadProfile.iso8608("C", x_end=float(motion.s(t[-1])) + 1, seed=0)
inputs = rb.wheel_inputs(road, motion, car, delay="exact")
response = rb.simulate(model, t, inputs)  # control.TimeResponseData, PTIM-GL3

for name in ("z_c_ddot", "phi_c_ddot"):
    y = response.outputs[list(response.output_labels).index(name)]
    rms = [np.sqrt(np.mean(part**2)) for part in (y, y[:2000], y[-2000:])]
    print(f"{name}: RMS {rms[0]:.3f}, first 2 s {rms[1]:.3f}, last 2 s {rms[2]:.3f}")

if len(sys.argv) > 1:
    from ridebands.files import prepare_out, save_figure
    from ridebands.plotting import plot_body_response

    fig, _ = plot_body_response(response, speed=motion.v(t))
    save_figure(fig, prepare_out(sys.argv[1]) / "paper_case.png")
