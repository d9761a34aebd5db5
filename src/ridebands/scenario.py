"""The scenario: one TOML format for every command's ``--config`` (DESIGN.md, "Scenario file").

Every table and key is optional; the defaults are the paper's case (Table 1 car, class C
road, seed 0, from rest at 2 m/s² for 14 s, 1000 Hz, exact rear delay). Unknown tables
and keys are errors that name them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ConfigError, ParameterError
from .excitation import WheelInputs
from .motion import ConstantAcceleration, ConstantSpeed, SpeedProfile, SpeedTable
from .road import ISO8608, RoadProfile
from .vehicle import HalfCar, _read_toml

__all__ = ["Scenario", "motion_from_dict", "CONTROLLER_METHODS"]

CONTROLLER_METHODS = ("passive", "lqr", "hinf", "ffhinf", "scheduled")
_TABLES = ("vehicle", "road", "motion", "simulation", "constraints", "controllers")
_CONSTRAINT_DEFAULTS = {"stroke": 0.08, "tire_load_ratio": 1.0, "force": 2500.0}


def _number(key: str, value, *, positive: bool = True, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(key, value, "a number")
    x = float(value)
    if not math.isfinite(x) or (positive and (x < 0 or (x == 0 and not allow_zero))):
        raise ConfigError(key, value, "a finite number " + (">= 0" if allow_zero else "> 0")
                          if positive else "a finite number")
    return x


def _check_keys(table: str, data: dict, allowed) -> None:
    if not isinstance(data, dict):
        raise ConfigError(table, data, "a TOML table")
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{table}.{key}", data[key],
                              "a known key of [" + table + "]: " + ", ".join(allowed))


def motion_from_dict(data: dict, table: str = "motion") -> SpeedProfile:
    """A speed profile from a ``[motion]`` table."""
    kind = data.get("kind", "constant_acceleration")
    kinds = {"constant_acceleration": ("kind", "a", "v0"), "constant_speed": ("kind", "v"),
             "table": ("kind", "t", "v")}
    if kind not in kinds:
        raise ConfigError(f"{table}.kind", kind, "one of " + ", ".join(kinds))
    _check_keys(table, data, kinds[kind])
    try:
        if kind == "constant_acceleration":
            return ConstantAcceleration(_number(f"{table}.a", data.get("a", 2.0), positive=False),
                                        _number(f"{table}.v0", data.get("v0", 0.0),
                                                allow_zero=True))
        if kind == "constant_speed":
            return ConstantSpeed(_number(f"{table}.v", data.get("v", 20.0)))
        if "t" not in data or "v" not in data:
            raise ConfigError(f"{table}.t", None, "both t = [...] and v = [...] for kind 'table'")
        return SpeedTable(data["t"], data["v"])
    except ConfigError:
        raise
    except ParameterError as e:
        raise ConfigError(f"{table}.{e.field}", e.value, e.allowed) from None


@dataclass(frozen=True)
class Scenario:
    """One simulation scenario (defaults: the paper's case).

    Parameters
    ----------
    vehicle : HalfCar
    road_class : str
        ISO 8608 class.
    seed : int
        Road seed.
    motion : SpeedProfile
    duration : float
        Simulated time, s.
    fs : float
        Sampling rate, Hz.
    delay : {"exact", "pade"}
        Rear-wheel model.
    constraints : dict
        Hard limits for active designs: stroke (m), tire_load_ratio (–), force (N).
    controllers : dict
        ``methods`` (list) and ``band`` ("auto" or [f1, f2] Hz).
    """

    vehicle: HalfCar = field(default_factory=HalfCar)
    road_class: str = "C"
    seed: int = 0
    motion: SpeedProfile = field(default_factory=lambda: ConstantAcceleration(2.0, 0.0))
    duration: float = 14.0
    fs: float = 1000.0
    delay: str = "exact"
    constraints: dict = field(default_factory=lambda: dict(_CONSTRAINT_DEFAULTS))
    controllers: dict = field(default_factory=lambda: {"methods": list(CONTROLLER_METHODS),
                                                       "band": "auto"})

    def __post_init__(self):
        if not isinstance(self.road_class, str) or self.road_class.upper() not in ISO8608:
            raise ConfigError("road.class", self.road_class, "an ISO 8608 class A..H")
        object.__setattr__(self, "road_class", self.road_class.upper())
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) \
                or self.seed < 0:
            raise ConfigError("road.seed", self.seed, "an integer >= 0")
        object.__setattr__(self, "duration", _number("simulation.duration", self.duration))
        object.__setattr__(self, "fs", _number("simulation.fs", self.fs))
        if self.delay not in ("exact", "pade"):
            raise ConfigError("simulation.delay", self.delay, "'exact' or 'pade'")
        if self.duration * self.fs < 2:
            raise ConfigError("simulation.duration", self.duration,
                              f"at least two samples at fs = {self.fs} Hz")
        if self.motion.s(self.duration) <= 0:
            raise ConfigError("motion", self.motion.to_dict(),
                              "a speed history that moves within the duration")

    # -- reading ------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        """Build from the parsed TOML of a scenario file (unknown keys are errors)."""
        for key in data:
            if key not in _TABLES:
                raise ConfigError(key, data[key], "a scenario table: " + ", ".join(_TABLES))
        kw: dict = {}
        if "vehicle" in data:
            _check_keys("vehicle", data["vehicle"], [f.name for f in dataclasses.fields(HalfCar)])
            kw["vehicle"] = HalfCar.from_dict(data["vehicle"])
        road = data.get("road", {})
        _check_keys("road", road, ("class", "seed"))
        if "class" in road:
            kw["road_class"] = road["class"]
        if "seed" in road:
            kw["seed"] = road["seed"]
        if "motion" in data:
            _check_keys("motion", data["motion"], ("kind", "a", "v0", "v", "t"))
            kw["motion"] = motion_from_dict(data["motion"])
        sim = data.get("simulation", {})
        _check_keys("simulation", sim, ("duration", "fs", "delay"))
        kw.update({k: sim[k] for k in sim})
        if "constraints" in data:
            c = data["constraints"]
            _check_keys("constraints", c, tuple(_CONSTRAINT_DEFAULTS))
            merged = dict(_CONSTRAINT_DEFAULTS)
            merged.update({k: _number(f"constraints.{k}", v) for k, v in c.items()})
            kw["constraints"] = merged
        if "controllers" in data:
            kw["controllers"] = _controllers(data["controllers"])
        return cls(**kw)

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        """Read a scenario file."""
        return cls.from_dict(_read_toml(path))

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The scenario in the TOML layout, JSON-ready."""
        return {
            "vehicle": self.vehicle.to_dict(),
            "road": {"class": self.road_class, "seed": int(self.seed)},
            "motion": self.motion.to_dict(),
            "simulation": {"duration": self.duration, "fs": self.fs, "delay": self.delay},
            "constraints": dict(self.constraints),
            "controllers": {"methods": list(self.controllers["methods"]),
                            "band": self.controllers["band"]},
        }

    # -- building the pieces ------------------------------------------------------------------
    def time_grid(self) -> np.ndarray:
        """Evenly spaced times 0 … duration at fs, s."""
        n = int(round(self.duration * self.fs))
        return np.arange(n + 1) / self.fs

    def road_profile(self, n_realisations: int = 1, seed: int | None = None,
                     first: int = 0) -> RoadProfile:
        """The scenario's road, long enough for both wheels over the whole duration.

        ``n_realisations`` and ``first`` select realisations first … first + K − 1 of the seed.
        """
        x_end = float(self.motion.s(self.duration)) + 1.0
        return RoadProfile.iso8608(self.road_class, x_end,
                                   seed=self.seed if seed is None else seed,
                                   x_start=-(self.vehicle.wheelbase + 2.2),
                                   n_realisations=n_realisations, first=first)

    def wheel_inputs(self, profile: RoadProfile | None = None) -> WheelInputs:
        """Front and rear inputs of the scenario."""
        profile = self.road_profile() if profile is None else profile
        return WheelInputs(profile, self.motion, self.vehicle.wheelbase, self.delay)


def _controllers(c: dict) -> dict:
    _check_keys("controllers", c, ("methods", "band"))
    methods = c.get("methods", list(CONTROLLER_METHODS))
    if not isinstance(methods, list) or not methods:
        raise ConfigError("controllers.methods", methods, "a non-empty list")
    for m in methods:
        if m not in CONTROLLER_METHODS:
            raise ConfigError("controllers.methods", m, "one of " + ", ".join(CONTROLLER_METHODS))
    band = c.get("band", "auto")
    if band != "auto":
        ok = (isinstance(band, list) and len(band) == 2
              and all(isinstance(b, int | float) and not isinstance(b, bool) for b in band)
              and 0 < band[0] < band[1])
        if not ok:
            raise ConfigError("controllers.band", band, "'auto' or [f1, f2] with 0 < f1 < f2 Hz")
        band = [float(band[0]), float(band[1])]
    return {"methods": list(methods), "band": band}
