"""ridebands — ride dynamics and active-suspension control of vehicles whose speed changes.

Built on python-control: models are ``control.StateSpace`` objects with named signals,
responses are ``control.TimeResponseData``, controllers are ``control.StateSpace`` systems.
The heavier subpackages (``synthesis`` with cvxpy, the jobs) load on first use.

Examples
--------
>>> import ridebands as rb
>>> sys = rb.half_car_model(rb.HalfCar())
>>> sys.nstates, rb.synthesis.__name__
(8, 'ridebands.synthesis')
"""

from __future__ import annotations

import importlib

from . import (
    comfort,
    errors,
    excitation,
    motion,
    nonlinear,
    nonlinear_sim,
    ptim,
    road,
    semiactive,
    simulation,
    stochastic,
    timefreq,
    vehicles,
)
from .errors import (
    ConfigError,
    DesignError,
    LimitViolation,
    ParameterError,
    ParameterTypeError,
    ResourceError,
    RidebandsError,
    SimulationError,
)
from .excitation import RandomInputs, WheelInputs, road_subsystem, road_system, wheel_inputs
from .motion import ConstantAcceleration, ConstantSpeed, SpeedProfile, SpeedTable
from .nonlinear import (
    ActuatorLimits,
    BumpStop,
    Nonlinearities,
    SemiActiveDamper,
    TireContact,
)
from .nonlinear_sim import simulate_nonlinear
from .road import FilteredNoiseRoad, ISORoad, RoadProfile, iso8608_psd, road_filter
from .simulation import simulate, simulate_ensemble
from .vehicles import (
    FullCar,
    HalfCar,
    QuarterCar,
    Wheels,
    full_car_model,
    half_car_model,
    modes_hz,
    quarter_car_model,
    vehicle_model,
)

__version__ = "0.2.0"

_LAZY_MODULES = ("synthesis", "nonlinear_stats", "beam", "scenario", "study", "sweep", "paper",
                 "report",
                 "plotting", "cache", "files", "checks")
_LAZY_NAMES = {"Scenario": "scenario", "run_study": "study"}

__all__ = [
    "ActuatorLimits",
    "BumpStop",
    "Nonlinearities",
    "SemiActiveDamper",
    "TireContact",
    "simulate_nonlinear",
    "ConfigError",
    "ConstantAcceleration",
    "ConstantSpeed",
    "DesignError",
    "FilteredNoiseRoad",
    "FullCar",
    "HalfCar",
    "ISORoad",
    "LimitViolation",
    "ParameterError",
    "ParameterTypeError",
    "QuarterCar",
    "RandomInputs",
    "ResourceError",
    "RidebandsError",
    "RoadProfile",
    "Scenario",
    "run_study",
    "SimulationError",
    "SpeedProfile",
    "SpeedTable",
    "WheelInputs",
    "Wheels",
    "full_car_model",
    "half_car_model",
    "iso8608_psd",
    "modes_hz",
    "quarter_car_model",
    "road_filter",
    "road_subsystem",
    "road_system",
    "simulate",
    "simulate_ensemble",
    "vehicle_model",
    "wheel_inputs",
    # modules
    "beam",
    "comfort",
    "errors",
    "excitation",
    "motion",
    "nonlinear",
    "nonlinear_sim",
    "nonlinear_stats",
    "ptim",
    "road",
    "scenario",
    "semiactive",
    "simulation",
    "stochastic",
    "study",
    "sweep",
    "synthesis",
    "timefreq",
    "vehicles",
]


def __getattr__(name: str):
    if name in _LAZY_MODULES:
        return importlib.import_module(f".{name}", __name__)
    if name in _LAZY_NAMES:
        return getattr(importlib.import_module(f".{_LAZY_NAMES[name]}", __name__), name)
    raise AttributeError(f"module 'ridebands' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
