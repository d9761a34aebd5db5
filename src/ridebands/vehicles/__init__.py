"""The vehicle family (layer 2): quarter car, half car (the paper's) and full car, each a
frozen parameter dataclass and a ``*_model()`` returning a named ``control.StateSpace`` in
displacement and velocity forms, with corner actuators. Every model carries its wheel
geometry (``sys.wheels``, a :class:`Wheels`), which the statistics and the inputs read.

Examples
--------
>>> import ridebands as rb
>>> [vehicle_model(c).nstates for c in (rb.QuarterCar(), rb.HalfCar(), rb.FullCar())]
[4, 8, 14]
"""

from __future__ import annotations

import control
import numpy as np

from ..checks import renamed
from ..errors import ParameterError, ParameterTypeError
from ._base import G, RoadInput, VehicleParameters, Wheels, read_toml, wheels_of
from .full import CORNERS, FullCar, full_car_model
from .half import OUTPUTS, STATES, VELOCITY_STATES, HalfCar, half_car_model
from .quarter import QuarterCar, invariant_points, quarter_car_model

__all__ = [
    "G",
    "Wheels",
    "VehicleParameters",
    "QuarterCar",
    "HalfCar",
    "FullCar",
    "CORNERS",
    "quarter_car_model",
    "half_car_model",
    "full_car_model",
    "vehicle_model",
    "vehicle_class",
    "modes_hz",
    "invariant_points",
    "wheels_of",
    "read_toml",
    "STATES",
    "VELOCITY_STATES",
    "OUTPUTS",
]

_KINDS = {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}


def vehicle_class(kind: str) -> type:
    """The parameter class of a vehicle kind: "quarter", "half" or "full".

    Parameters
    ----------
    kind : {"quarter", "half", "full"}

    Examples
    --------
    >>> vehicle_class("full").__name__
    'FullCar'
    """
    from ..checks import check_choice

    return _KINDS[check_choice("vehicle.kind", kind, tuple(_KINDS))]


@renamed(car="vehicle")
def vehicle_model(vehicle: VehicleParameters, *, actuators: bool = False,
                  road_input: RoadInput = "displacement") -> control.StateSpace:
    """The model of any vehicle of the family (dispatches on the type of ``vehicle``).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    actuators : bool
        Add the corner actuator forces.
    road_input : {"displacement", "velocity"}

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> vehicle_model(QuarterCar()).input_labels
    ['q']
    """
    builders = {QuarterCar: quarter_car_model, HalfCar: half_car_model, FullCar: full_car_model}
    for cls, build in builders.items():
        if isinstance(vehicle, cls):
            return build(vehicle, actuators=actuators, road_input=road_input)
    raise ParameterTypeError("vehicle", vehicle, "a QuarterCar, HalfCar or FullCar")


def modes_hz(sys: control.StateSpace) -> np.ndarray:
    """Undamped mode frequencies abs(λ)/2π of a system, Hz, ascending: one per conjugate pair,
    real modes once; a zero (kinematic) mode is left out.

    Parameters
    ----------
    sys : control.StateSpace
        Any state-space system.

    Examples
    --------
    >>> [round(float(f), 2) for f in modes_hz(quarter_car_model())]
    [0.88, 5.67]
    """
    if not isinstance(sys, control.StateSpace):
        raise ParameterTypeError("sys", sys, "a control.StateSpace")
    A = np.asarray(sys.A, dtype=float)
    if not np.all(np.isfinite(A)):
        raise ParameterError("sys", "NaN or inf in A", "a system of finite matrices")
    lam = np.linalg.eigvals(A)
    scale = max(float(np.max(np.abs(lam), initial=0.0)), 1e-300)
    lam = lam[(lam.imag >= 0) & (np.abs(lam) > 1e-9 * scale)]
    return np.sort(np.abs(lam)) / (2 * np.pi)
