"""The vehicle family on one road: quarter, half and full car (7 DOF over two partly
coherent tracks), their modes, and the exact ride comfort a_v (ISO 2631-1) by PEM.

Run: python examples/vehicle_family.py
"""

import numpy as np

import ridebands as rb
from ridebands import comfort, stochastic

motion = rb.ConstantAcceleration(2.0)
t = np.linspace(0.0, 14.0, 141)
for car in (rb.QuarterCar(), rb.HalfCar(), rb.FullCar()):
    sys = rb.vehicle_model(car)
    axes = comfort.seat_axes(car)
    r = stochastic.comfort_value(sys, axes, "C", motion, t)
    modes = ", ".join(f"{f:.2f}" for f in rb.modes_hz(sys))
    print(f"{car.kind:7s}: {sys.nstates:2d} states, modes {modes} Hz; a_v {r['a_v']:.3f} m/s²"
          f" ({', '.join(f'{k} {v:.3f}' for k, v in r.items() if k != 'a_v')})")
road = rb.ISORoad("C")  # isotropic left-right coherence (Kamash & Robson)
print("left-right coherence 1.5 m apart at 0.05, 0.1, 0.3 cycles/m:",
      [round(float(road.coherence_at(n, 1.5)), 3) for n in (0.05, 0.1, 0.3)])
