"""Standard generalized plants for trying and checking the engine (layer 6): each meets the
assumptions of the Riccati references (D11 = 0, D22 = 0, D12ᵀC1 = 0, B1D21ᵀ = 0, full-rank
D12 and D21), so its H2 and H∞ optima are known independently of the LMIs.

* :func:`quarter_car_lag_plant` — the quarter car with a first-order actuator lag and a
  low-pass weight on the body acceleration (6 states), deflection and body-acceleration
  measurements with noise;
* :func:`half_car_measured_plant` — the half car with actuator lags (10 states) and four
  noisy measurements: body accelerations above both axles and both suspension deflections;
* :func:`weighted_half_car_plant` — the same with the ISO 2631-1 Wk weight on z̈_c as
  performance (16 states).

Each returns ``(P, nmeas, ncon)``.

Examples
--------
>>> P, nmeas, ncon = quarter_car_lag_plant()
>>> P.nstates, nmeas, ncon
(6, 2, 1)
"""

from __future__ import annotations

import control
import numpy as np

from ..checks import renamed
from ..vehicles import HalfCar, QuarterCar, vehicle_model
from .weights import augment, comfort_weight

__all__ = ["actuator_lag", "quarter_car_lag_plant", "half_car_measured_plant",
           "weighted_half_car_plant"]


def actuator_lag(names, bandwidth: float = 60.0) -> control.StateSpace:
    """First-order actuators u = ω/(s + ω)·u_cmd, one per name, states in N.

    Parameters
    ----------
    names : list of str
        Force names (outputs); the inputs are ``<name>_cmd``.
    bandwidth : float
        ω, rad/s.

    Examples
    --------
    >>> a = actuator_lag(["u_f", "u_r"], bandwidth=60.0)
    >>> a.nstates, a.poles().real.tolist(), float(a.dcgain()[0, 0])
    (2, [-60.0, -60.0], 1.0)
    """
    n = len(names)
    w = float(bandwidth)
    return control.ss(-w * np.eye(n), w * np.eye(n), np.eye(n), np.zeros((n, n)),
                      inputs=[f"{u}_cmd" for u in names], outputs=list(names),
                      states=[f"{u}_act" for u in names], name="actuators")


def _with_lag(car, bandwidth):
    G = vehicle_model(car, actuators=True, road_input="velocity")
    u = [n for n in G.input_labels if n.startswith("u")]
    w = [n for n in G.input_labels if not n.startswith("u")]
    act = actuator_lag(u, bandwidth)
    sys = control.interconnect([G, act], inputs=w + [f"{x}_cmd" for x in u],
                               outputs=list(G.output_labels), name="vehicle_lag",
                               check_unused=False)
    return sys, w, [f"{x}_cmd" for x in u]


@renamed(car="vehicle")
def quarter_car_lag_plant(vehicle: QuarterCar | None = None, *, bandwidth: float = 60.0):
    """Quarter car + actuator lag + a first-order low-pass (10 Hz) on z̈_s (6 states).

    Parameters
    ----------
    vehicle : QuarterCar, optional
    bandwidth : float
        Actuator bandwidth, rad/s.

    Examples
    --------
    >>> P, nmeas, ncon = quarter_car_lag_plant()
    >>> P.nstates, nmeas, ncon
    (6, 2, 1)
    """
    vehicle = QuarterCar() if vehicle is None else vehicle
    G, w, u = _with_lag(vehicle, bandwidth)
    lp = control.ss(control.tf([2 * np.pi * 10.0], [1.0, 2 * np.pi * 10.0]))
    P = augment(G, disturbances=w, controls=u, performance={"z_s_ddot": lp, "defl": 20.0},
                control_weights={u[0]: 1.0 / 2000.0},
                measurements={"defl": 1e-3, "z_s_ddot": 0.05}, name="quarter_car_lag")
    return P, 2, 1


@renamed(car="vehicle")
def half_car_measured_plant(vehicle: HalfCar | None = None, *, bandwidth: float = 60.0):
    """Half car + actuator lags (10 states), four noisy measurements.

    Parameters
    ----------
    vehicle : HalfCar, optional
    bandwidth : float
        Actuator bandwidth, rad/s.

    Examples
    --------
    >>> P, nmeas, ncon = half_car_measured_plant()
    >>> P.nstates, nmeas, ncon
    (10, 4, 2)
    """
    vehicle = HalfCar() if vehicle is None else vehicle
    G, w, u = _with_lag(vehicle, bandwidth)
    G = _axle_accelerations(G, vehicle)
    P = augment(G, disturbances=w, controls=u,
                performance={"z_c_ddot": 1.0, "phi_c_ddot": 1.0, "defl_f": 10.0,
                             "defl_r": 10.0},
                control_weights={x: 1.0 / 2500.0 for x in u},
                measurements={"z_a_ddot": 0.05, "z_b_ddot": 0.05, "defl_f": 1e-3,
                              "defl_r": 1e-3}, name="half_car_measured")
    return P, 4, 2


@renamed(car="vehicle")
def weighted_half_car_plant(vehicle: HalfCar | None = None, *, bandwidth: float = 60.0):
    """Half car + actuator lags + the ISO 2631-1 Wk weight on z̈_c (16 states).

    Parameters
    ----------
    vehicle : HalfCar, optional
    bandwidth : float
        Actuator bandwidth, rad/s.

    Examples
    --------
    >>> P, nmeas, ncon = weighted_half_car_plant()
    >>> P.nstates, nmeas, ncon
    (16, 4, 2)
    """
    vehicle = HalfCar() if vehicle is None else vehicle
    G, w, u = _with_lag(vehicle, bandwidth)
    G = _axle_accelerations(G, vehicle)
    P = augment(G, disturbances=w, controls=u,
                performance={"z_c_ddot": comfort_weight("Wk", band_limit=False,
                                                        signal="z_c_ddot"),
                             "phi_c_ddot": 0.4,
                             "defl_f": 10.0, "defl_r": 10.0},
                control_weights={x: 1.0 / 2500.0 for x in u},
                measurements={"z_a_ddot": 0.05, "z_b_ddot": 0.05, "defl_f": 1e-3,
                              "defl_r": 1e-3}, name="weighted_half_car")
    return P, 4, 2


def _axle_accelerations(G, car):
    """Add the body accelerations above the axles, z̈_a = z̈_c + a·φ̈_c and z̈_b = z̈_c − b·φ̈_c."""
    out = list(G.output_labels)
    C, D = np.asarray(G.C), np.asarray(G.D)
    iz, ip = out.index("z_c_ddot"), out.index("phi_c_ddot")
    Ca = C[iz] + car.a * C[ip]
    Cb = C[iz] - car.b * C[ip]
    Da = D[iz] + car.a * D[ip]
    Db = D[iz] - car.b * D[ip]
    sys = control.ss(G.A, G.B, np.vstack([C, Ca, Cb]), np.vstack([D, Da, Db]),
                     states=G.state_labels, inputs=G.input_labels,
                     outputs=out + ["z_a_ddot", "z_b_ddot"], name=G.name)
    sys.wheels = car.wheels
    return sys
