"""The scenario (layer 7): one TOML format for every command's ``--config`` (docs/cli.md,
"Scenario file"), and the pieces built from it — vehicle model, road, wheel inputs, the
time-domain check every design is verified on.

Every table and key is optional; the defaults are the paper's case (Table 1 half car,
class C road, seed 0, from rest at 2 m/s² for 14 s, 1000 Hz, exact rear delay). Unknown
tables and keys are errors that name them.

Examples
--------
>>> sc = Scenario.from_dict({"road": {"class": "E", "seed": 3}, "vehicle": {"kind": "quarter"}})
>>> sc.road_class, sc.vehicle.kind, sc.time_grid().size
('E', 'quarter', 14001)
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from .checks import (
    check_memory,
    check_positive,
    check_real,
    check_weight,
    config_value,
    renamed,
)
from .config import check_keys, read_toml
from .errors import ConfigError, ParameterError, ParameterTypeError
from .excitation import RandomInputs, SensorNoise, WheelInputs
from .motion import ConstantAcceleration, ConstantSpeed, SpeedProfile, SpeedTable
from .nonlinear import ActuatorLimits, BumpStop, Nonlinearities, SemiActiveDamper, TireContact
from .road import ISO8608, ISORoad, RoadProfile
from .simulation import check_sampling_rate
from .synthesis import DEFAULT_LQR_WEIGHTS, ComfortWeights, Constraints, TimeDomainCheck
from .synthesis import METHODS as DESIGN_METHODS
from .vehicles import HalfCar, VehicleParameters, vehicle_class, vehicle_model
from .vehicles.hardware import Actuator, Payload, Sensors

__all__ = ["Scenario", "motion_from_dict", "CONTROLLER_METHODS", "describe_motion",
           "SemiActiveTable", "NonlinearTable", "SEMIACTIVE_METHODS", "is_method",
           "lqr_weights_checked", "comfort_weights_from_dict"]


def is_method(name) -> bool:
    """Whether ``name`` is a study method: one of :data:`CONTROLLER_METHODS`, of
    :data:`SEMIACTIVE_METHODS`, or ``clipped-<design method>``.

    Parameters
    ----------
    name : str

    Examples
    --------
    >>> is_method("clipped-h2-of"), is_method("clipped-preview"), is_method("skyhook")
    (True, False, True)
    """
    return isinstance(name, str) and (
        name in CONTROLLER_METHODS or name in SEMIACTIVE_METHODS
        or (name.startswith("clipped-") and name[8:] in DESIGN_METHODS
            and name[8:] not in ("scheduled", "passive-opt")))


@dataclass(frozen=True)
class SemiActiveTable:
    """The ``[semiactive]`` table: the semi-active dampers of the study's semi-active methods
    and the gains of their laws.

    Parameters
    ----------
    damper : SemiActiveDamper
        ``c_min``, ``c_max`` (× the passive damping), ``valve_hz`` (default 15 Hz, a CDC
        valve), ``compression_ratio``.
    c_sky : float
        Sky gain of ``skyhook`` (the linear skyhook), × the passive damping (default 3).
    alpha : float
        Crossover of ``mixed-sh-add``, rad/s (default 2π·1.5).
    floor : float, optional
        The lowest coefficient ``skyhook`` asks for, × the passive damping (default: the
        damper's c_min); a floor above c_min keeps the wheel hop damped — on the paper case
        c_sky 1.69 with floor 0.33 is the best skyhook within the limits (docs/nonlinear.md).
    hybrid : dict
        The options of ``hybrid`` (``[semiactive.hybrid]``: ``c_sky``, ``c_ground``,
        ``floor``, ``c_hot``, ``r_on``; :class:`ridebands.semiactive.Hybrid`, whose defaults
        are the paper case's tuning within the limits); the damper's range is the table's.

    Examples
    --------
    >>> SemiActiveTable.from_dict({"c_max": 4.0, "valve_hz": 20.0}).damper.c_max
    4.0
    """

    damper: SemiActiveDamper = field(default_factory=lambda: SemiActiveDamper(valve_hz=15.0))
    c_sky: float = 3.0
    alpha: float = 2 * math.pi * 1.5
    floor: float | None = None
    hybrid: dict = field(default_factory=dict)

    def hybrid_law(self, vehicle):
        """The ``hybrid`` law of this table's options and damper range.

        Parameters
        ----------
        vehicle : QuarterCar, HalfCar or FullCar
        """
        from .semiactive import Hybrid

        return Hybrid(vehicle, c_min=self.damper.c_min, c_max=self.damper.c_max, **self.hybrid)

    @classmethod
    def from_dict(cls, data) -> SemiActiveTable:
        """From the parsed table (unknown keys are errors)."""
        keys = ("c_min", "c_max", "valve_hz", "compression_ratio", "c_sky", "alpha", "floor",
                "hybrid")
        check_keys("semiactive", data, keys)
        d = {k: data[k] for k in ("c_min", "c_max", "valve_hz", "compression_ratio")
             if k in data}
        damper = SemiActiveDamper.from_dict({"valve_hz": 15.0, **d})
        kw = {k: _number(f"semiactive.{k}", data[k]) for k in ("c_sky", "alpha") if k in data}
        if "floor" in data:
            f = _number("semiactive.floor", data["floor"], allow_zero=True)
            if not damper.c_min <= f <= damper.c_max:
                raise ConfigError("semiactive.floor", data["floor"],
                                  f"a number in [c_min, c_max] = [{damper.c_min:g}, "
                                  f"{damper.c_max:g}]")
            kw["floor"] = f
        if "hybrid" in data:
            h = data["hybrid"]
            check_keys("semiactive.hybrid", h, ("c_sky", "c_ground", "floor", "c_hot", "r_on"))
            kw["hybrid"] = {k: _number(f"semiactive.hybrid.{k}", v, allow_zero=True)
                            for k, v in h.items()}
        out = cls(damper, **kw)
        if out.hybrid:
            from .vehicles import QuarterCar

            try:  # the ranges (floor, c_hot within the damper's, r_on < 1) as the law checks
                out.hybrid_law(QuarterCar())
            except ParameterError as e:
                raise ConfigError(f"semiactive.hybrid.{e.field}", e.value, e.allowed) from None
        return out

    def to_dict(self) -> dict:
        """The table, JSON- and TOML-ready."""
        out = {**self.damper.to_dict(), "c_sky": self.c_sky, "alpha": self.alpha}
        if self.floor is not None:
            out["floor"] = self.floor
        if self.hybrid:
            out["hybrid"] = dict(self.hybrid)
        return out


@dataclass(frozen=True)
class NonlinearTable:
    """The ``[nonlinear]`` table: the elements of the study's nonlinear check.

    Parameters
    ----------
    tire_contact : bool
        Unilateral tire contact (default True: the wheels may leave the road).
    bump_stiffness : float
        Bump-stop stiffness, N/m (0: no stops; default 0).
    bump_compression, bump_rebound : float
        Free strokes, m (default 0.08: the stroke limit of the default constraints).
    force_max, rate_max : float or "none"
        Limits of the active designs' actuators, N and N/s (default: the constraints' force
        limit, no rate limit).
    n_runs : int
        Realisations of the check's Monte Carlo (default 20).
    exceedance : float
        The largest share of the Monte Carlo's runs a semi-active law may break a limit in
        (its peak stroke above the stroke limit, its peak tire-load ratio at or above the
        limit, a wheel off the road) and still be within the limits; raised to the passive
        car's share when that is larger (default 0.05).
    check : bool
        Run the study's nonlinear check for every loop (default False: it runs only when the
        study has a semi-active method; a Monte Carlo per loop costs seconds to minutes).

    Examples
    --------
    >>> t = NonlinearTable.from_dict({"bump_stiffness": 2e5})
    >>> t.elements().names()
    ['bump stop', 'tire contact']
    """

    tire_contact: bool = True
    bump_stiffness: float = 0.0
    bump_compression: float = 0.08
    bump_rebound: float = 0.08
    force_max: float | None = None
    rate_max: float = math.inf
    n_runs: int = 20
    check: bool = False
    exceedance: float = 0.05

    @classmethod
    def from_dict(cls, data) -> NonlinearTable:
        """From the parsed table (unknown keys are errors)."""
        keys = [f.name for f in dataclasses.fields(cls)]
        check_keys("nonlinear", data, keys)
        kw = {}
        for k in ("tire_contact", "check"):
            if k in data:
                if not isinstance(data[k], bool):
                    raise ConfigError(f"nonlinear.{k}", data[k], "true or false")
                kw[k] = data[k]
        for k in ("bump_stiffness",):
            if k in data:
                kw[k] = _number(f"nonlinear.{k}", data[k], allow_zero=True)
        for k in ("bump_compression", "bump_rebound"):
            if k in data:
                kw[k] = _number(f"nonlinear.{k}", data[k])
        for k in ("force_max", "rate_max"):
            if k in data:
                kw[k] = math.inf if data[k] == "none" else _number(f"nonlinear.{k}", data[k])
        if "n_runs" in data:
            n = data["n_runs"]
            if isinstance(n, bool) or not isinstance(n, int) or n < 2:
                raise ConfigError("nonlinear.n_runs", n, "an integer >= 2")
            kw["n_runs"] = n
        if "exceedance" in data:
            p = data["exceedance"]
            if isinstance(p, bool) or not isinstance(p, int | float) or not 0 <= p < 1:
                raise ConfigError("nonlinear.exceedance", p, "a probability in [0, 1)")
            kw["exceedance"] = float(p)
        return cls(**kw)

    def elements(self, damper: SemiActiveDamper | None = None, *, force_max=None,
                 active: bool = False) -> Nonlinearities:
        """The elements of the check.

        Parameters
        ----------
        damper : SemiActiveDamper, optional
            The semi-active damper of a semi-active loop.
        force_max : float, optional
            The actuators' force limit when the table gives none (the constraints'), N.
        active : bool
            Whether the loop has force actuators (their limits are added).
        """
        bump = (BumpStop(self.bump_stiffness, self.bump_compression, self.bump_rebound)
                if self.bump_stiffness > 0 else None)
        fmax = self.force_max if self.force_max is not None else force_max
        act = ActuatorLimits(math.inf if fmax is None else fmax, self.rate_max) \
            if active else None
        return Nonlinearities(damper=damper, actuator=act, bump_stop=bump,
                              tire_contact=TireContact() if self.tire_contact else None)

    def to_dict(self) -> dict:
        """The table, JSON- and TOML-ready (``from_dict`` reads it back)."""
        d = dataclasses.asdict(self)
        if d["force_max"] is None:
            del d["force_max"]  # the constraints' force limit
        for k in ("force_max", "rate_max"):
            if k in d and math.isinf(d[k]):
                d[k] = "none"
        return d

CONTROLLER_METHODS = ("passive",) + DESIGN_METHODS + ("preview",)
#: the semi-active study methods; ``clipped-<method>`` names any method of DESIGN_METHODS
SEMIACTIVE_METHODS = ("skyhook", "groundhook", "add", "mixed-sh-add", "hybrid")
#: the default study: passive, the tuned passive baseline, today's LQR, the ideal comfort
#: design (the upper bound of feedback), and the realistic designs
DEFAULT_METHODS = ("passive", "passive-opt", "lqr", "h2", "h2-of", "robust")
#: the longest simulated time (s) and the highest rate (Hz) a scenario may ask for
MAX_DURATION, MAX_RATE = 1e7, 1e8
_TABLES = ("vehicle", "road", "motion", "simulation", "constraints", "controllers",
           "actuator", "sensors", "payload", "semiactive", "nonlinear", "weights", "run")
#: the keys of ``[weights.comfort]`` (the fields of ComfortWeights)
_COMFORT_KEYS = tuple(f.name for f in dataclasses.fields(ComfortWeights))


def _number(key: str, value, *, positive: bool = True, allow_zero: bool = False) -> float:
    # the shared validators of checks.py, as a ConfigError naming the TOML path
    if positive:
        return config_value(check_positive, key, value, allow_zero=allow_zero)
    return config_value(check_real, key, value)


#: the half-car parameters that ``[vehicle] per = "axle"`` halves into the one-side model
#: (masses, inertia, springs, dampers, tires; the lengths a, b stay)
_PER_AXLE = ("m_c", "J_c", "m_tf", "m_tr", "k_tf", "k_tr", "k_f", "k_r", "c_f", "c_r")


def lqr_weights_checked(lqr_weights, table: str = "weights.lqr") -> dict:
    """The LQR weights of a scenario: :data:`ridebands.synthesis.DEFAULT_LQR_WEIGHTS` updated
    by ``lqr_weights`` (each a number > 0; an unknown name or a bad value is a ConfigError naming
    ``table.key``).

    Parameters
    ----------
    lqr_weights : dict
    table : str

    Examples
    --------
    >>> lqr_weights_checked({"pitch": 2.0})["pitch"], lqr_weights_checked({})["force"]
    (2.0, 0.1)
    """
    check_keys(table, lqr_weights, tuple(DEFAULT_LQR_WEIGHTS))
    return {**DEFAULT_LQR_WEIGHTS,
            **{k: config_value(check_weight, f"{table}.{k}", v) for k, v in lqr_weights.items()}}


def comfort_weights_from_dict(data, table: str = "weights.comfort") -> ComfortWeights:
    """The comfort designs' weights from a ``[weights.comfort]`` table (the defaults of
    :class:`ridebands.synthesis.ComfortWeights` for the keys not given).

    Parameters
    ----------
    data : dict
    table : str

    Examples
    --------
    >>> comfort_weights_from_dict({"pitch": 3.0}).pitch
    3.0
    """
    check_keys(table, data, _COMFORT_KEYS)
    return ComfortWeights(**{k: config_value(check_weight, f"{table}.{k}", v)
                             for k, v in data.items()})


def motion_from_dict(data: dict, table: str = "motion") -> SpeedProfile:
    """A speed profile from a ``[motion]`` table.

    Parameters
    ----------
    data : dict
        ``kind`` ("constant_acceleration" with ``a``, ``v0``; "constant_speed" with ``v``;
        "table" with ``t = [...]``, ``v = [...]``).
    table : str
        Name of the table, for messages.

    Examples
    --------
    >>> motion_from_dict({"kind": "constant_speed", "v": 15.0})
    ConstantSpeed(v=15)
    """
    check_keys(table, data, ("kind", "a", "v0", "v", "t"))
    kind = data.get("kind", "constant_acceleration")
    kinds = {"constant_acceleration": ("kind", "a", "v0"), "constant_speed": ("kind", "v"),
             "table": ("kind", "t", "v")}
    if not isinstance(kind, str) or kind not in kinds:
        raise ConfigError(f"{table}.kind", kind, "one of " + ", ".join(kinds))
    check_keys(table, data, kinds[kind])
    try:
        if kind == "constant_acceleration":
            return ConstantAcceleration(_number(f"{table}.a", data.get("a", 2.0), positive=False),
                                        _number(f"{table}.v0", data.get("v0", 0.0),
                                                allow_zero=True))
        if kind == "constant_speed":
            return ConstantSpeed(_number(f"{table}.v", data.get("v", 20.0)))
        if "t" not in data or "v" not in data:
            raise ConfigError(f"{table}.t", None, "both t = [...] and v = [...] for kind 'table'")
        for key in ("t", "v"):
            if not isinstance(data[key], list) or not all(
                    isinstance(x, int | float) and not isinstance(x, bool) for x in data[key]):
                raise ConfigError(f"{table}.{key}", data[key], "a list of numbers")
        return SpeedTable(data["t"], data["v"])
    except ConfigError:
        raise
    except ParameterError as e:
        raise ConfigError(f"{table}.{e.field}", e.value, e.allowed) from None


def describe_motion(motion: SpeedProfile) -> str:
    """The speed history in words ("from rest at 2 m/s²", "at 20 m/s", …).

    Parameters
    ----------
    motion : SpeedProfile

    Examples
    --------
    >>> from ridebands.motion import ConstantAcceleration, ConstantSpeed
    >>> describe_motion(ConstantSpeed(20.0))
    'at a constant 20 m/s'
    """
    if isinstance(motion, ConstantSpeed):
        return f"at a constant {motion.v0:g} m/s"
    if isinstance(motion, ConstantAcceleration):
        start = "from rest" if motion.v0 == 0 else f"from {motion.v0:g} m/s"
        return f"{start} at {motion.acc:g} m/s²"
    return f"on a speed table ({motion!r})"


@dataclass(frozen=True)
class Scenario:
    """One simulation scenario (defaults: the paper's case).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    road_class : str
        ISO 8608 class.
    seed : int
        Road seed.
    coherence : str or float
        Left–right coherence of a two-track road (see :class:`ridebands.ISORoad`).
    motion : SpeedProfile
    duration : float
        Simulated time, s.
    fs : float
        Sampling rate, Hz.
    delay : {"exact", "pade"}
        Rear-wheel model.
    constraints : Constraints
        Hard limits of the active designs.
    controllers : dict
        ``methods`` (list; default :data:`DEFAULT_METHODS`), ``band`` ("auto": the
        tracked DFD band of the passive car on this scenario, everywhere it is used; or
        [f1, f2] Hz) and ``robust_refine`` (bool, default false: ``robust``'s fixed-order
        refinement over the payload vertices, ``design_robust(refine=True)``).
    actuator : Actuator
        The realistic designs' actuators (``[actuator]``: bandwidth, delay).
    sensors : Sensors
        Their sensors and noise densities (``[sensors]``); the noise realisation is seeded
        from the road seed.
    payload : Payload
        The payload range the ``robust`` design holds (``[payload]``: mass).
    semiactive : SemiActiveTable
        The semi-active dampers and gains (``[semiactive]``).
    nonlinear : NonlinearTable
        The elements of the nonlinear check (``[nonlinear]``).
    lqr_weights : dict
        The weights of ``lqr`` and ``preview`` (``[weights.lqr]``: pitch, roll, stroke, load,
        force; the names not given keep :data:`ridebands.synthesis.DEFAULT_LQR_WEIGHTS`).
    comfort_weights : ComfortWeights
        The weights of the comfort designs ``h2``, ``h2-of``, ``hinf-of``, ``ffhinf-of`` and
        ``robust`` (``[weights.comfort]``).
    max_time : float, optional
        ``[run] max_time``: the command line refuses work on this scenario whose up-front
        estimate exceeds this many seconds (``--max-time`` given wins; default: no limit).

    Examples
    --------
    >>> sc = Scenario()
    >>> sc.label()  # doctest: +NORMALIZE_WHITESPACE
    'class C road (seed 0), Table 1 half car, from rest at 2 m/s², 14 s at 1000 Hz,
     exact rear delay'
    """

    vehicle: VehicleParameters = field(default_factory=HalfCar)
    road_class: str = "C"
    seed: int = 0
    coherence: str | float = "isotropic"
    motion: SpeedProfile = field(default_factory=lambda: ConstantAcceleration(2.0, 0.0))
    duration: float = 14.0
    fs: float = 1000.0
    delay: str = "exact"
    constraints: Constraints = field(default_factory=Constraints)
    controllers: dict = field(default_factory=lambda: {"methods": list(DEFAULT_METHODS),
                                                       "band": "auto"})
    actuator: Actuator = field(default_factory=Actuator)
    sensors: Sensors = field(default_factory=Sensors)
    payload: Payload = field(default_factory=Payload)
    semiactive: SemiActiveTable = field(default_factory=SemiActiveTable)
    nonlinear: NonlinearTable = field(default_factory=NonlinearTable)
    lqr_weights: dict = field(default_factory=lambda: dict(DEFAULT_LQR_WEIGHTS))
    comfort_weights: ComfortWeights = field(default_factory=ComfortWeights)
    max_time: float | None = None

    def __post_init__(self):
        if not isinstance(self.vehicle, VehicleParameters):
            raise ConfigError("vehicle", self.vehicle, "a QuarterCar, HalfCar or FullCar")
        if not isinstance(self.road_class, str) or self.road_class.upper() not in ISO8608:
            raise ConfigError("road.class", self.road_class, "an ISO 8608 class A..H")
        object.__setattr__(self, "road_class", self.road_class.upper())
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) \
                or self.seed < 0:
            raise ConfigError("road.seed", self.seed, "an integer >= 0")
        try:
            ISORoad(self.road_class, coherence=self.coherence)
        except (ParameterError, ParameterTypeError) as e:
            raise ConfigError("road.coherence", self.coherence, e.allowed) from None
        if not isinstance(self.motion, SpeedProfile):
            raise ConfigError("motion", self.motion, "a speed history")
        object.__setattr__(self, "duration", _number("simulation.duration", self.duration))
        object.__setattr__(self, "fs", _number("simulation.fs", self.fs))
        for key, value, top in (("simulation.duration", self.duration, MAX_DURATION),
                                ("simulation.fs", self.fs, MAX_RATE)):
            if value > top:  # beyond, the speed history and the grid overflow
                raise ConfigError(key, value, f"at most {top:g}")
        if self.delay not in ("exact", "pade"):
            raise ConfigError("simulation.delay", self.delay, "'exact' or 'pade'")
        if self.duration * self.fs < 2:
            raise ConfigError("simulation.duration", self.duration,
                              f"at least two samples at fs = {self.fs:g} Hz")
        if not isinstance(self.constraints, Constraints):
            raise ConfigError("constraints", self.constraints, "a Constraints")
        if self.motion.s(self.duration) <= 0:
            raise ConfigError("motion", self.motion.to_dict(),
                              "a speed history that moves within the duration")
        object.__setattr__(self, "controllers", _controllers(self.controllers))
        for name, cls in (("actuator", Actuator), ("sensors", Sensors), ("payload", Payload),
                          ("semiactive", SemiActiveTable), ("nonlinear", NonlinearTable)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(name, getattr(self, name), f"a {cls.__name__}")
        try:  # a gyro the vehicle cannot use is refused here, not dropped by the design
            self.sensors.check_fits(self.vehicle)
        except ParameterError as e:
            raise ConfigError(e.field, e.value, e.allowed) from None
        object.__setattr__(self, "lqr_weights", lqr_weights_checked(self.lqr_weights))
        if not isinstance(self.comfort_weights, ComfortWeights):
            raise ConfigError("weights.comfort", self.comfort_weights, "a ComfortWeights")
        if self.max_time is not None:
            object.__setattr__(self, "max_time", config_value(
                check_positive, "run.max_time", self.max_time, allow_inf=True))

    # -- reading ------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        """Build from the parsed TOML of a scenario file (unknown keys are errors).

        Parameters
        ----------
        data : dict
        """
        if not isinstance(data, dict):
            raise ConfigError("config", data, "a TOML document of tables")
        for key in data:
            if key not in _TABLES:
                raise ConfigError(key, data[key], "a scenario table: " + ", ".join(_TABLES))
        kw: dict = {}
        if "vehicle" in data:
            v = data["vehicle"]
            if not isinstance(v, dict):
                raise ConfigError("vehicle", v, "a TOML table")
            v = dict(v)
            kind = v.pop("kind", "half")
            per = v.pop("per", None)
            try:
                cls_ = vehicle_class(kind)
            except ParameterError:
                raise ConfigError("vehicle.kind", kind, "'quarter', 'half' or 'full'") from None
            if per is not None and (kind != "half" or per not in ("side", "axle")):
                raise ConfigError("vehicle.per", per, "'side' or 'axle', and only for the half "
                                  "car (kind = 'half')" if kind == "half" else
                                  "nothing: per is a half-car choice (kind = 'half')")
            if per == "axle":  # both sides of each axle given: the model is one side
                v = {k: (x / 2 if k in _PER_AXLE and isinstance(x, int | float)
                         and not isinstance(x, bool) else x) for k, x in v.items()}
            kw["vehicle"] = cls_.from_dict(v)
        road = data.get("road", {})
        check_keys("road", road, ("class", "seed", "coherence"))
        if "class" in road:
            kw["road_class"] = road["class"]
        if "seed" in road:
            kw["seed"] = road["seed"]
        if "coherence" in road:
            kw["coherence"] = road["coherence"]
        if "motion" in data:
            kw["motion"] = motion_from_dict(data["motion"])
        sim = data.get("simulation", {})
        check_keys("simulation", sim, ("duration", "fs", "delay"))
        kw.update({k: sim[k] for k in sim})
        if "constraints" in data:
            kw["constraints"] = Constraints.from_dict(data["constraints"])
        if "controllers" in data:
            kw["controllers"] = data["controllers"]
        for name, cls_ in (("actuator", Actuator), ("sensors", Sensors), ("payload", Payload)):
            if name in data:
                kw[name] = cls_.from_dict(data[name], source=name)
        for name, cls_ in (("semiactive", SemiActiveTable), ("nonlinear", NonlinearTable)):
            if name in data:
                kw[name] = cls_.from_dict(data[name])
        run = data.get("run", {})
        check_keys("run", run, ("max_time",))
        if "max_time" in run:
            kw["max_time"] = run["max_time"]
        weights = data.get("weights", {})
        check_keys("weights", weights, ("lqr", "comfort"))
        if "lqr" in weights:
            kw["lqr_weights"] = lqr_weights_checked(weights["lqr"])
        if "comfort" in weights:
            kw["comfort_weights"] = comfort_weights_from_dict(weights["comfort"])
        return cls(**kw)

    @classmethod
    def from_toml(cls, path) -> Scenario:
        """Read a scenario file.

        Parameters
        ----------
        path : str or Path
        """
        return cls.from_dict(read_toml(path))

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (validated).

        Parameters
        ----------
        **changes
            Field = value.
        """
        names = {f.name for f in dataclasses.fields(self)}
        for k in changes:
            if k not in names:
                raise ParameterError(k, changes[k], "a Scenario field: " + ", ".join(sorted(names)))
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The scenario in the TOML layout, JSON-ready (``from_dict`` reads it back)."""
        return {
            "vehicle": {"kind": self.vehicle.kind, **self.vehicle.to_dict()},
            "road": {"class": self.road_class, "seed": int(self.seed),
                     "coherence": self.coherence},
            "motion": self.motion.to_dict(),
            "simulation": {"duration": self.duration, "fs": self.fs, "delay": self.delay},
            "constraints": self.constraints.to_dict(),
            "controllers": {"methods": list(self.controllers["methods"]),
                            "band": self.controllers["band"],
                            **({"robust_refine": True} if self.controllers["robust_refine"]
                               else {})},
            "actuator": {k: (v if not (isinstance(v, float) and math.isinf(v)) else "ideal")
                         for k, v in self.actuator.to_dict().items()},
            "sensors": self.sensors.to_dict(),
            "payload": self.payload.to_dict(),
            "semiactive": self.semiactive.to_dict(),
            "nonlinear": self.nonlinear.to_dict(),
            "weights": {"lqr": dict(self.lqr_weights),
                        "comfort": self.comfort_weights.to_dict()},
            **({"run": {"max_time": self.max_time}} if self.max_time is not None else {}),
        }

    def label(self) -> str:
        """The scenario in words, for messages and reports."""
        car = {"half": "half car", "quarter": "quarter car", "full": "full car"}[
            self.vehicle.kind]
        defaults = type(self.vehicle)() == self.vehicle
        car = ("Table 1 " if defaults and self.vehicle.kind == "half" else
               "default " if defaults else "custom ") + car
        return (f"class {self.road_class} road (seed {self.seed}), {car}, "
                f"{describe_motion(self.motion)}, {self.duration:g} s at {self.fs:g} Hz, "
                f"{self.delay} rear delay")

    # -- building the pieces ------------------------------------------------------------------
    @property
    def road(self) -> ISORoad:
        """The ISO 8608 road of the scenario."""
        return ISORoad(self.road_class, coherence=self.coherence)

    def model(self, *, actuators: bool = False, road_input: str = "displacement"):
        """The vehicle's StateSpace.

        Parameters
        ----------
        actuators : bool
        road_input : {"displacement", "velocity"}
        """
        return vehicle_model(self.vehicle, actuators=actuators, road_input=road_input)

    def time_grid(self) -> np.ndarray:
        """Evenly spaced times 0 … duration at fs, s (refused when it would not fit in
        memory)."""
        n = int(round(self.duration * self.fs))
        check_memory("simulation.duration × simulation.fs", 8.0 * 40 * (n + 1),
                     "a shorter duration or a lower rate")
        return np.arange(n + 1) / self.fs

    def random_inputs(self, seed: int | None = None) -> RandomInputs:
        """The scenario's random road inputs (its road, motion, geometry, delay and seed).

        Parameters
        ----------
        seed : int, optional
            Another seed.
        """
        return RandomInputs(self.road, self.motion, self.vehicle, delay=self.delay,
                            seed=self.seed if seed is None else seed)

    @renamed(n_realisations="n_runs")
    def road_profile(self, n_runs: int = 1, seed: int | None = None,
                     first: int = 0) -> RoadProfile:
        """The scenario's road, long enough for every wheel over the whole duration.

        Parameters
        ----------
        n_runs : int
        seed : int, optional
        first : int
        """
        return self.random_inputs(seed).profile(self.duration, n_runs=n_runs,
                                                first=first)

    def wheel_inputs(self, profile: RoadProfile | None = None) -> WheelInputs:
        """The wheel inputs of the scenario (its first realisation, or ``profile``).

        Parameters
        ----------
        profile : RoadProfile, optional
        """
        profile = self.road_profile() if profile is None else profile
        return WheelInputs(profile, self.motion, self.vehicle, self.delay)

    def check(self, profile: RoadProfile | None = None) -> TimeDomainCheck:
        """The time-domain check of a design on this scenario (its road realisation, car,
        motion and delay).

        Parameters
        ----------
        profile : RoadProfile, optional
        """
        t = self.time_grid()
        # the passive car's rate, before a design (the velocity form: a car with tire damping
        # has no displacement form)
        check_sampling_rate(self.model(road_input="velocity"), self.fs)
        return TimeDomainCheck(self.wheel_inputs(profile).with_noise(self.sensor_noise()), t,
                               self.label())

    @renamed(n_realisations="n_runs")
    def sensor_noise(self, n_runs: int = 1) -> SensorNoise:
        """The scenario's measurement noise (every sensor of the vehicle, the scenario's
        densities), seeded from the road seed, over the duration at fs.

        Parameters
        ----------
        n_runs : int
        """
        return SensorNoise(self.sensors.channels(self.vehicle), self.duration, self.fs,
                           seed=self.seed, n_runs=n_runs)

    def design_context(self, *, band_hz=None, check: TimeDomainCheck | None = None):
        """The scenario as the case of every design (:class:`ridebands.synthesis.DesignContext`):
        its vehicle, limits, band, time-domain check, road, actuator, sensors, payload, design
        speed, motion and delay, the run's speed range and the designs' weights — built once,
        the one place every caller (the study, the sweep, ``design_for``, ``bode_figure``)
        takes them from.

        Parameters
        ----------
        band_hz : (float, float), optional
            The design band, Hz (default: the scenario's ``[controllers] band``; "auto" the
            tracked DFD band of its passive car).
        check : TimeDomainCheck, optional
            The time-domain check (default: :meth:`check` on the scenario's realisation).

        Returns
        -------
        DesignContext

        Examples
        --------
        >>> ctx = Scenario(duration=4.0).design_context(band_hz=(4.0, 7.0))
        >>> ctx.speed, ctx.speed_range, ctx.check.label.startswith("class C")
        (8.0, (1.0, 8.0), True)
        """
        if band_hz is None:
            band_hz = self.controllers["band"]
        if isinstance(band_hz, str) and band_hz == "auto":
            band_hz = _tracked_band(self)
        return self._design_context(tuple(band_hz), self.check() if check is None else check)

    def _design_context(self, band_hz, check):
        from .synthesis import DesignContext

        v = np.asarray(self.motion.v(self.time_grid()), dtype=float)
        return DesignContext(self.vehicle, self.constraints, band_hz, check=check,
                             road=self.road, actuator=self.actuator, sensors=self.sensors,
                             payload=self.payload, speed=self.design_speed, motion=self.motion,
                             delay=self.delay, lqr_weights=dict(self.lqr_weights),
                             comfort_weights=self.comfort_weights,
                             robust_refine=self.controllers["robust_refine"],
                             speed_range=(max(float(v.min()), 1.0), max(float(v.max()), 1.0)))

    def design_options(self, method: str) -> dict:
        """The options of :func:`ridebands.synthesis.design` that ``method`` reads from
        :meth:`design_context` (the time-domain check and the band apart): kept for callers of
        ``design(method, car, constraints, check=…, **options)``.

        Parameters
        ----------
        method : str

        Examples
        --------
        >>> sorted(Scenario().design_options("passive-opt"))
        ['delay', 'motion', 'road']
        """
        from .synthesis.context import DEFAULT_BAND
        from .synthesis.methods import REGISTRY

        ctx = self._design_context(DEFAULT_BAND, None)
        entry = REGISTRY[method]
        return {k: (src(ctx) if callable(src) else getattr(ctx, src))
                for k, src in entry.context.items() if k != "check"}

    @property
    def design_speed(self) -> float:
        """The speed the realistic H2 designs are made for: the highest of the run, m/s
        (the limits bind there, and the road dominates the sensor noise least there)."""
        t = np.linspace(0.0, self.duration, 201)
        return float(max(np.max(self.motion.v(t)), 1.0))


def _tracked_band(sc: Scenario) -> tuple[float, float]:
    """The DFD summary band (Hz, rounded to 0.01) of the scenario's passive car: what
    ``band = "auto"`` means everywhere."""
    from .synthesis.plants import performance_outputs
    from .timefreq import dfd_band

    band, _ = dfd_band(sc.model(road_input="velocity"), sc.road, sc.motion, sc.duration,
                       output=performance_outputs(sc.vehicle)[0], delay=sc.delay)
    s = band.summary()
    return round(s["f_lo"], 2), round(s["f_hi"], 2)


def _controllers(c) -> dict:
    check_keys("controllers", c, ("methods", "band", "robust_refine"))
    methods = c.get("methods", list(DEFAULT_METHODS))
    if not isinstance(methods, list | tuple) or not methods:
        raise ConfigError("controllers.methods", methods, "a non-empty list")
    methods = list(methods)
    seen = set()
    for m in methods:
        if not is_method(m):
            raise ConfigError("controllers.methods", m, "one of " + ", ".join(
                CONTROLLER_METHODS + SEMIACTIVE_METHODS) + " or clipped-<design method>")
        if m in seen:
            raise ConfigError("controllers.methods", m, "each method once")
        seen.add(m)
    band = c.get("band", "auto")
    if isinstance(band, np.ndarray) and band.ndim == 1:
        band = band.tolist()
    if not (isinstance(band, str) and band == "auto"):
        ok = (isinstance(band, list | tuple) and len(band) == 2
              and all(isinstance(b, numbers.Real) and not isinstance(b, bool | np.bool_)
                      for b in band)
              and all(math.isfinite(b) for b in band) and 0 < band[0] < band[1] <= 50.0)
        if not ok:
            raise ConfigError("controllers.band", band,
                              "'auto' or [f1, f2] with 0 < f1 < f2 <= 50 Hz")
        band = [float(band[0]), float(band[1])]
    refine = c.get("robust_refine", False)
    if not isinstance(refine, bool):
        raise ConfigError("controllers.robust_refine", refine, "true or false")
    return {"methods": list(methods), "band": band, "robust_refine": refine}
