"""A semi-active half car on a rough road: the linear skyhook in a CDC damper (15 Hz valves,
0.2–3 × the passive damping) against the passive car, with tire contact that can let a wheel
leave the road; a small Monte Carlo of both, and the events a linear model cannot show.

    python examples/semiactive.py
"""

import numpy as np

import ridebands as rb
from ridebands.nonlinear_stats import nonlinear_statistics

car = rb.HalfCar()
road = rb.RandomInputs("E", rb.ConstantSpeed(20.0), car, seed=1)
t = np.arange(0, 1.5, 1e-3)
contact = rb.TireContact()
semi = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0, valve_hz=15.0),
                         tire_contact=contact)
law = rb.semiactive.Skyhook(car, mode="linear", c_sky=3.0)

passive = nonlinear_statistics(car, t, road, n_runs=4,
                               elements=rb.Nonlinearities(tire_contact=contact))
sky = nonlinear_statistics(car, t, road, n_runs=4, law=law, elements=semi)
for name, s in (("passive", passive), ("skyhook", sky)):
    p = s.summary()
    print(f"{name:8s} a_v {p['a_v']:.3f} m/s²  lift-off in {p['lift_off_probability']:.0%} of "
          f"the runs, airborne {p['airborne_fraction']:.2%} of the time, damper saturated "
          f"{p['saturation_fraction']:.0%} of the time")
