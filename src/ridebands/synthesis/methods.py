"""The design methods by name (layer 6): a registry in the spirit of cvxpy's solver table, and
the one dispatcher :func:`design` the command line, the study, the sweeps and the analyses
use.

Each :class:`Method` entry declares its name, the typed per-method function behind it (the
``design_*`` functions stay the per-method API), the options it takes — explicit keyword
names, what ``design(method, context, **options)`` accepts —, which of them it reads from the
:class:`~ridebands.synthesis.context.DesignContext` when they are not given, where the band
goes, what it returns and whether it is ideal (a bound: every state measured without noise,
ideal actuators) or buildable. An option a method does not take is an error naming the
method and the options it takes (python-control's rule: a keyword a function ignores is a
bug), never a no-op.

Examples
--------
>>> REGISTRY["h2-of"].options[:3], REGISTRY["h2-of"].buildable
(('actuator', 'sensors', 'comfort_weights'), True)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from ..checks import check_choice
from ..errors import ParameterError, ParameterTypeError
from ..vehicles import VehicleParameters
from .context import DesignContext
from .designs import Design, design_ffhinf, design_hinf, design_lqr
from .details import (
    H2Details,
    HinfDetails,
    LQRDetails,
    PassiveOptDetails,
    RobustDetails,
    ScheduledDetails,
)
from .passive import design_passive_opt
from .plants import Constraints
from .preview_bank import PreviewBank, design_preview_bank
from .realistic import design_h2, design_h2_of, design_hinf_of, design_robust
from .scheduled import ScheduledDesign, design_scheduled

__all__ = ["Method", "REGISTRY", "METHODS", "IDEAL_METHODS", "design", "register_method",
           "method_options"]


@dataclass(frozen=True)
class Method:
    """One design method of the registry.

    Parameters
    ----------
    name : str
    function : callable
        The typed per-method function, ``function(vehicle, constraints, **keywords)``.
    options : tuple of str
        The keywords :func:`design` takes for this method (each a keyword of ``function``).
    context : mapping
        Keyword of ``function`` → the :class:`DesignContext` field it is read from when not
        given (or a callable of the context).
    band : str or None
        The keyword of ``function`` the context's band goes to (None: the method takes no
        band).
    returns : type
        What ``function`` returns (``Design``, ``ScheduledDesign`` or ``PreviewBank``).
    details : type or None
        The type of the design's typed per-method results (``Design.details``,
        :mod:`ridebands.synthesis.details`); None for the preview bank (a list of designs).
    buildable : bool
        Built as designed (measured outputs, the scenario's actuator) rather than an ideal
        bound.
    fixed : mapping
        Keywords always passed with these values (how one function serves two methods).
    not_taken : tuple of str
        Keywords of ``function`` this method does not take (they do nothing for it).
    summary : str

    Examples
    --------
    >>> m = REGISTRY["lqr"]
    >>> m.options, m.band, m.ideal
    (('lqr_weights', 'check'), 'report_band_hz', True)
    """

    name: str
    function: Callable
    options: tuple
    context: Mapping = field(default_factory=dict)
    band: str | None = None
    returns: type = Design
    details: type | None = None
    buildable: bool = False
    fixed: Mapping = field(default_factory=dict)
    not_taken: tuple = ()
    summary: str = ""

    def __post_init__(self):
        object.__setattr__(self, "options", tuple(self.options))
        object.__setattr__(self, "context", MappingProxyType(dict(self.context)))
        object.__setattr__(self, "fixed", MappingProxyType(dict(self.fixed)))
        missing = set(self.context) - set(self.options)
        if missing:
            raise ParameterError("context", sorted(missing), f"options of {self.name!r} (a "
                                 "keyword read from the context can be given too)")

    @property
    def ideal(self) -> bool:
        """An ideal design (a bound), not a buildable one."""
        return not self.buildable

    def keywords(self, context: DesignContext, band_hz, options: dict) -> dict:
        """The keywords of :attr:`function` for a context, a band and the caller's options
        (an option this method does not take raises :class:`ParameterTypeError`).

        Parameters
        ----------
        context : DesignContext
        band_hz : (float, float) or None
            The band (None: the context's).
        options : dict
        """
        weights = [o for o in self.options if o.endswith("_weights")]
        if "weights" in options and weights:  # the retired name, for one release
            import warnings

            if weights[0] in options:
                raise ParameterTypeError("weights", options["weights"],
                                         f"only one of '{weights[0]}' and its old name "
                                         "'weights'")
            warnings.warn(f"design({self.name!r}): the option 'weights' is now called "
                          f"'{weights[0]}' (the old name goes in the next release)",
                          DeprecationWarning, stacklevel=3)
            options = {(weights[0] if k == "weights" else k): v for k, v in options.items()}
        for k, v in options.items():
            if k not in self.options:
                raise ParameterTypeError(k, v, f"not an option of design method {self.name!r}"
                                         f" (its options: {', '.join(self.options)})")
        kw = {}
        for k, src in self.context.items():
            if k not in options:
                kw[k] = src(context) if callable(src) else getattr(context, src)
        if self.band is not None:
            kw[self.band] = context.band_hz if band_hz is None else band_hz
        elif band_hz is not None:
            raise ParameterTypeError("band_hz", band_hz, f"not an option of design method "
                                     f"{self.name!r}: it takes no band")
        kw.update(self.fixed)
        kw.update(options)
        return kw


def _preview_speeds(context: DesignContext):
    return context.preview_speeds(8)


_DESIGN = ("check",)
_COMFORT = {"comfort_weights": "comfort_weights", "check": "check", "speed": "speed",
            "road": "road"}
_REAL = {"actuator": "actuator", "sensors": "sensors", **_COMFORT}

#: the registry: method name → :class:`Method`, in the order a study lists them
REGISTRY: dict[str, Method] = {}


def register_method(method: Method) -> Method:
    """Add a method to :data:`REGISTRY` (a name already registered is an error).

    Parameters
    ----------
    method : Method

    Examples
    --------
    >>> REGISTRY["lqr"] is not None
    True
    """
    if not isinstance(method, Method):
        raise ParameterTypeError("method", method, "a ridebands.synthesis.methods.Method")
    if method.name in REGISTRY:
        raise ParameterError("method", method.name, "a name not registered yet")
    REGISTRY[method.name] = method
    return method


for _m in (
    Method("passive-opt", design_passive_opt,
           ("road", "motion", "check", "delay", "springs", "bounds", "timepts",
            "max_evaluations"),
           {"road": "road", "motion": "motion", "check": "check", "delay": "delay"},
           band="report_band_hz", buildable=True, details=PassiveOptDetails,
           summary="the passive car's dampers tuned to the lowest exact a_v within the limits"),
    Method("lqr", design_lqr, ("lqr_weights", "check"),
           {"lqr_weights": "lqr_weights", "check": "check"}, band="report_band_hz",
           details=LQRDetails, summary="LQR/H2 state feedback of the weighted outputs"),
    Method("hinf", design_hinf, ("check", "search"), {"check": "check"},
           band="report_band_hz", details=HinfDetails,
           summary="entire-band H∞ state feedback with the limits"),
    Method("ffhinf", design_ffhinf, ("check", "search", "family"), {"check": "check"},
           band="band_hz", details=HinfDetails,
           summary="finite-frequency H∞ state feedback on the band"),
    Method("scheduled", design_scheduled, ("road", "speeds", "check", "search", "progress"),
           {"road": "road", "check": "check"}, returns=ScheduledDesign,
           details=ScheduledDetails,
           summary="FF-H∞ gains scheduled by speed, each on the band tracked there"),
    Method("h2", design_h2, ("comfort_weights", "check", "speed", "road"), _COMFORT,
           band="report_band_hz", details=H2Details,
           summary="comfort H2 state feedback, ideal actuator, no noise"),
    Method("h2-of", design_h2_of,
           ("actuator", "sensors", "comfort_weights", "check", "speed", "road"),
           _REAL, band="report_band_hz", buildable=True, details=H2Details,
           summary="comfort H2 output feedback from the sensors, with the actuator"),
    Method("hinf-of", design_hinf_of,
           ("actuator", "sensors", "comfort_weights", "check", "speed", "road"), _REAL,
           band="report_band_hz", buildable=True, fixed={"band_hz": None},
           details=HinfDetails, summary="output-feedback H∞ on the body accelerations"),
    Method("ffhinf-of", design_hinf_of,
           ("actuator", "sensors", "comfort_weights", "check", "speed", "road"), _REAL,
           band="band_hz", buildable=True, not_taken=("report_band_hz",),
           details=HinfDetails, summary="output-feedback H∞ weighted on the band"),
    Method("robust", design_robust,
           ("payload", "actuator", "sensors", "comfort_weights", "check", "speed", "road",
            "refine", "refine_rotations", "progress"),
           {"payload": "payload", "refine": "robust_refine", **_REAL}, band="report_band_hz",
           buildable=True, details=RobustDetails,
           summary="comfort H2 output feedback robust over the payload"),
    Method("preview", design_preview_bank,
           ("speeds", "lookahead", "dx", "lqr_weights", "road", "lookahead_noise"),
           {"speeds": _preview_speeds, "lqr_weights": "lqr_weights", "road": "road"},
           returns=PreviewBank,
           summary="wheelbase (and look-ahead) preview LQ, a bank over the run's speeds"),
):
    register_method(_m)

#: the methods of :func:`design` that return a :class:`Design`, in the order a study lists
#: them (``preview`` returns a bank: it is in :data:`REGISTRY`, not here)
METHODS = tuple(m for m, e in REGISTRY.items() if issubclass(e.returns, Design))
#: the ideal state-feedback designs (every state measured, ideal actuators, no noise)
IDEAL_METHODS = tuple(m for m in METHODS if REGISTRY[m].ideal)


def method_options(method: str) -> tuple:
    """The options :func:`design` takes for ``method``.

    Parameters
    ----------
    method : str

    Examples
    --------
    >>> method_options("hinf")
    ('check', 'search')
    """
    return REGISTRY[check_choice("method", method, tuple(REGISTRY))].options


def design(method: str, context: DesignContext | VehicleParameters | None = None,
           constraints: Constraints | None = None, *, band_hz=None, **options):
    """Design ``method`` for a context (the one dispatcher of every caller).

    Parameters
    ----------
    method : str
        One of :data:`REGISTRY`: ``passive-opt``; the ideal ``lqr``, ``hinf``, ``ffhinf``,
        ``scheduled``, ``h2``; the buildable ``h2-of``, ``hinf-of``, ``ffhinf-of``,
        ``robust``; and ``preview`` (a bank of preview designs).
    context : DesignContext, or QuarterCar, HalfCar or FullCar
        The case (``Scenario.design_context()``). A vehicle (or None: Table 1's half car)
        builds the default context of that vehicle and ``constraints`` — the call of
        earlier versions, ``design(method, car, constraints, check=…, road=…)``.
    constraints : Constraints, optional
        Only with a vehicle as ``context`` (a context carries its own).
    band_hz : (float, float), optional
        The band the method aims at or reports on, Hz (default: the context's; an error
        for a method without a band).
    **options
        The method's options (:attr:`Method.options`, :func:`method_options`): a context
        field it reads (``check``, ``road``, ``actuator`` …), given here, replaces the
        context's; an option the method does not take raises
        :class:`~ridebands.errors.ParameterTypeError`.

    Returns
    -------
    Design, ScheduledDesign, or list of PreviewDesign (``preview``)

    Examples
    --------
    >>> import ridebands as rb
    >>> design("lqr", rb.QuarterCar()).method
    'lqr'
    >>> design("h2-of", DesignContext(rb.QuarterCar())).controller.input_labels
    ['acc_m', 'defl_m']
    >>> design("lqr", rb.QuarterCar(), road="H")
    Traceback (most recent call last):
    ...
    ridebands.errors.ParameterTypeError: road: a str is not allowed: not an option of design \
method 'lqr' (its options: lqr_weights, check)
    """
    entry = REGISTRY[check_choice("method", method, tuple(REGISTRY))]
    if isinstance(context, DesignContext):
        if constraints is not None:
            raise ParameterTypeError("constraints", constraints, "None with a DesignContext "
                                     "(the context carries its constraints)")
        ctx = context
    elif context is None or isinstance(context, VehicleParameters):
        ctx = DesignContext(context, constraints)
    else:
        raise ParameterTypeError("context", context, "a ridebands.synthesis.DesignContext or "
                                 "a QuarterCar, HalfCar or FullCar")
    kw = entry.keywords(ctx, band_hz, options)
    return entry.function(ctx.vehicle, ctx.constraints, **kw)
