"""ridebands — ride dynamics and active-suspension control of vehicles whose speed changes.

Built on python-control: models are ``control.StateSpace`` objects with named signals,
responses are ``control.TimeResponseData``, controllers are ``control.StateSpace`` systems.
Every submodule and name loads on first use (``rb.simulate``, ``rb.synthesis``), so
``import ridebands`` and ``ridebands --help`` load nothing heavy.

Examples
--------
>>> import ridebands as rb
>>> sys = rb.half_car_model(rb.HalfCar())
>>> sys.nstates, rb.synthesis.__name__
(8, 'ridebands.synthesis')
"""

from __future__ import annotations

import importlib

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

#: the submodules, loaded on first use (``rb.simulation``): nothing heavy (python-control,
#: matplotlib, scipy.signal) loads with ``import ridebands``, so ``ridebands --help`` is quick
_LAZY_MODULES = ("comfort", "errors", "excitation", "motion", "nonlinear", "nonlinear_sim",
                 "ptim", "road", "semiactive", "simulation", "stochastic", "timefreq",
                 "vehicles", "synthesis", "nonlinear_stats", "beam", "scenario", "study",
                 "sweep", "paper", "report", "plotting", "cache", "files", "checks")
#: the public names and the submodule each comes from, loaded on first use
_LAZY_NAMES = {
    **dict.fromkeys(("RandomInputs", "WheelInputs", "road_subsystem", "road_system",
                     "wheel_inputs"), "excitation"),
    **dict.fromkeys(("ConstantAcceleration", "ConstantSpeed", "SpeedProfile", "SpeedTable"),
                    "motion"),
    **dict.fromkeys(("ActuatorLimits", "BumpStop", "Nonlinearities", "SemiActiveDamper",
                     "TireContact"), "nonlinear"),
    "simulate_nonlinear": "nonlinear_sim",
    **dict.fromkeys(("FilteredNoiseRoad", "ISORoad", "RoadProfile", "iso8608_psd",
                     "road_filter"), "road"),
    **dict.fromkeys(("simulate", "simulate_ensemble"), "simulation"),
    **dict.fromkeys(("FullCar", "HalfCar", "QuarterCar", "Wheels", "full_car_model",
                     "half_car_model", "modes_hz", "quarter_car_model", "vehicle_model"),
                    "vehicles"),
    "Scenario": "scenario",
    "run_study": "study",
}

__version__ = "0.3.0.dev0"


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
        value = getattr(importlib.import_module(f".{_LAZY_NAMES[name]}", __name__), name)
        globals()[name] = value  # once: the next look-up is an ordinary attribute
        return value
    raise AttributeError(f"module 'ridebands' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
