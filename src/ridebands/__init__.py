"""ridebands — ride dynamics and active-suspension control of vehicles whose speed changes.

Built on python-control: models are ``control.StateSpace`` objects with named signals,
responses are ``control.TimeResponseData``.
"""

from . import errors, motion, ptim, road
from .errors import ConfigError, DesignError, ParameterError, RidebandsError, SimulationError
from .excitation import WheelInputs, wheel_inputs
from .motion import ConstantAcceleration, ConstantSpeed, SpeedTable
from .road import RoadProfile, iso8608_psd, road_filter
from .simulate import simulate, simulate_ensemble
from .vehicle import HalfCar, half_car_model, modes_hz

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "ConstantAcceleration",
    "ConstantSpeed",
    "DesignError",
    "HalfCar",
    "ParameterError",
    "RidebandsError",
    "RoadProfile",
    "SimulationError",
    "SpeedTable",
    "WheelInputs",
    "errors",
    "half_car_model",
    "iso8608_psd",
    "modes_hz",
    "motion",
    "ptim",
    "road",
    "road_filter",
    "simulate",
    "simulate_ensemble",
    "wheel_inputs",
]
