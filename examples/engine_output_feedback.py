"""The LMI engine on any generalized plant: output-feedback H∞ and H2 for a quarter car with
an actuator lag and noisy measurements, checked against the Riccati references, with the
closed loop as a python-control system.

Run: python examples/engine_output_feedback.py [OUT_DIR]
"""

import sys

import control
import numpy as np

from ridebands.synthesis import examples, h2syn, hinfsyn
from ridebands.synthesis.riccati import hinf_gamma, lqg

P, nmeas, ncon = examples.quarter_car_lag_plant()
K, CL, gamma, info = hinfsyn(P, nmeas, ncon)
print(f"H∞: verified γ {gamma:.4f}, certificate {info.certificate:.4f}, Riccati optimum "
      f"{hinf_gamma(P, nmeas, ncon):.4f}; solver {info.status}, {info.time_s:.2f} s")
K2, CL2, norm, info2 = h2syn(P, nmeas, ncon)
print(f"H2: verified {norm:.4f}, LQG optimum {lqg(P, nmeas, ncon)[1]:.4f}")
print("controller:", K.nstates, "states, inputs", K.input_labels, "outputs", K.output_labels)
if len(sys.argv) > 1:
    import matplotlib.pyplot as plt

    from ridebands.files import prepare_out, save_figure

    cp = control.bode_plot([CL[[0], [0]], CL2[[0], [0]]], omega=np.geomspace(1, 300, 300),
                           label=["H∞", "H2"])
    save_figure(cp.figure, prepare_out(sys.argv[1]) / "engine_bode.png")
    plt.close("all")
