"""The typed per-method results of a design (layer 6): what a method adds to a
:class:`~ridebands.synthesis.Design` beyond the loop and its verification, one small frozen
dataclass per method family (``Design.details``).

* :class:`LQRDetails` — ``lqr``: the weight table, the check against ``control.lqr``;
* :class:`HinfDetails` — ``hinf``, ``ffhinf``, ``hinf-of``, ``ffhinf-of``: the verified γ,
  the LMI family kept and the others' figures;
* :class:`H2Details` — ``h2``, ``h2-of``: the comfort plant's H2 norm and its blocks;
* :class:`RobustDetails` — ``robust``: the payload vertices and the certificate;
* :class:`ScheduledDetails` — ``scheduled``: the bank of gains;
* :class:`PassiveOptDetails` — ``passive-opt``: the tuned parameters.

Every field that a method does not fill is None; ``to_dict()`` is the JSON form (the fields
that are set, under the keys of ``ridebands design --json``). Item access
(``details["h2_norm"]``, ``Design.extra``) is the string-keyed view of earlier versions, kept
for one release with a ``DeprecationWarning``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..errors import ParameterTypeError

__all__ = ["DesignDetails", "LQRDetails", "HinfDetails", "H2Details", "RobustDetails",
           "ScheduledDetails", "PassiveOptDetails"]


def _json(v):
    if hasattr(v, "to_dict"):
        return _json(v.to_dict())
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, dict):
        return {str(k): _json(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


@dataclass(frozen=True)
class DesignDetails:
    """The base of the per-method results: no fields; ``to_dict()`` and the deprecated
    string-keyed access.

    Examples
    --------
    >>> d = LQRDetails(h2_norm=1.5)
    >>> d.h2_norm, d.to_dict()
    (1.5, {'h2_norm': 1.5})
    >>> d.replace(energy=0.02).energy
    0.02
    """

    #: field name → its key in ``to_dict()`` and in the old string-keyed view
    _keys: ClassVar[dict] = {}

    def replace(self, **changes) -> DesignDetails:
        """A copy with some fields changed (``dataclasses.replace``).

        Parameters
        ----------
        **changes
            Field = value (an unknown field is a ParameterTypeError).
        """
        names = [f.name for f in dataclasses.fields(self) if f.init]
        for k, v in changes.items():
            if k not in names:
                raise ParameterTypeError(k, v, f"a field of {type(self).__name__}: "
                                         + ", ".join(names))
        return dataclasses.replace(self, **changes)

    def _items(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is not None:
                yield self._keys.get(f.name, f.name), v

    def to_dict(self) -> dict:
        """The fields that are set, JSON-ready (numpy as lists, the blocks as their
        ``to_dict()``), under the keys of ``ridebands design --json``."""
        return {k: _json(v) for k, v in self._items()}

    def legacy(self) -> dict:
        """The string-keyed dict of earlier versions (``Design.extra``): the blocks as their
        ``to_dict()``, numpy arrays kept."""
        return {k: (v.to_dict() if hasattr(v, "to_dict") else v) for k, v in self._items()}

    # the string-keyed view of earlier versions, for one release
    def _warn(self):
        warnings.warn(f"string-keyed access to a design's details is deprecated: use the "
                      f"fields of {type(self).__name__} (e.g. details.h2_norm)",
                      DeprecationWarning, stacklevel=3)

    def __getitem__(self, key: str) -> Any:
        self._warn()
        return self.legacy()[key]

    def get(self, key: str, default=None) -> Any:
        """Deprecated: ``getattr(details, field, default)``.

        Parameters
        ----------
        key : str
            The old string key.
        default : optional
            What a key that is not set gives.
        """
        self._warn()
        return self.legacy().get(key, default)

    def __contains__(self, key) -> bool:
        self._warn()
        return key in self.legacy()

    def keys(self):
        """Deprecated: the set fields' keys (``to_dict()``)."""
        self._warn()
        return self.legacy().keys()

    def items(self):
        """Deprecated: ``to_dict().items()``, numpy arrays kept."""
        self._warn()
        return self.legacy().items()

    def __iter__(self):
        self._warn()
        return iter(self.legacy())


@dataclass(frozen=True)
class LQRDetails(DesignDetails):
    """``lqr``.

    Attributes
    ----------
    lqr_weights : dict
        The weights of the normalised outputs (``DEFAULT_LQR_WEIGHTS`` updated).
    lqr_relative_difference : float
        ‖K − K_lqr‖/‖K_lqr‖ against ``control.lqr`` (at most 1e-3).
    h2_norm : float
        The weighted plant's H2 norm of the gain.
    energy, energy_tightened : float, int
        The energy of the energy-to-peak bounds the design met, and how many times it was
        tightened after a broken limit in the time domain.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design("lqr", rb.QuarterCar())
    >>> type(d.details).__name__, sorted(d.details.to_dict())[:2]
    ('LQRDetails', ['energy', 'energy_tightened'])
    """

    _keys: ClassVar[dict] = {"lqr_weights": "weights"}
    lqr_weights: dict | None = None
    lqr_relative_difference: float | None = None
    h2_norm: float | None = None
    energy: float | None = None
    energy_tightened: int | None = None


@dataclass(frozen=True)
class HinfDetails(DesignDetails):
    """``hinf``, ``ffhinf``, ``hinf-of``, ``ffhinf-of``.

    Attributes
    ----------
    gamma_verified : float
        The verified γ of the synthesis' objective.
    family : str
        The LMI family of the controller: "classic", "dilated" or "youla".
    controller_order : int
        The order of a dynamic (Youla) state feedback.
    design_speed : float
        Speed of the comfort plant (output feedback), m/s.
    actuator, sensors : Actuator, Sensors
        The hardware of an output-feedback design.
    energy, energy_tightened : float, int
        As :class:`LQRDetails`.
    families : dict
        Family → its verified γ and bound (or its error), for the designs that tried several.

    Examples
    --------
    >>> HinfDetails(gamma_verified=3.49, family="classic").to_dict()
    {'gamma_verified': 3.49, 'family': 'classic'}
    """

    gamma_verified: float | None = None
    family: str | None = None
    controller_order: int | None = None
    design_speed: float | None = None
    actuator: Any = None
    sensors: Any = None
    energy: float | None = None
    energy_tightened: int | None = None
    families: dict | None = None


@dataclass(frozen=True)
class H2Details(DesignDetails):
    """``h2``, ``h2-of``.

    Attributes
    ----------
    design_speed : float
        Speed of the comfort plant, m/s.
    h2_norm : float
        The comfort plant's H2 norm of the controller.
    actuator, sensors : Actuator, Sensors
        The hardware of ``h2-of``.
    comfort_weights : ComfortWeights
        The weights the design was made with (after any tightening).
    weights_tightened : int
        How many times the broken limits' weights were raised.
    tightened_because : list of str
        The violations that raised them.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design("h2", rb.QuarterCar())
    >>> d.details.design_speed, d.details.weights_tightened
    (20.0, 0)
    """

    _keys: ClassVar[dict] = {"comfort_weights": "weights"}
    design_speed: float | None = None
    h2_norm: float | None = None
    actuator: Any = None
    sensors: Any = None
    comfort_weights: Any = None
    weights_tightened: int | None = None
    tightened_because: list | None = None


@dataclass(frozen=True)
class RobustDetails(DesignDetails):
    """``robust``.

    Attributes
    ----------
    design_speed, h2_norm, actuator, sensors : as :class:`H2Details`
    worst_vertex_h2 : float
        The largest H2 norm over the payload vertices.
    designed_for : str
        The candidate kept ("nominal car", a vertex, …).
    candidates : list of str
        What each candidate gave.
    vertices : list of dict
        Per vertex, its sprung mass and verified figures.
    certificate : dict
        How robustness was established.
    payload : Payload
    comfort_weights, weights_tightened, tightened_because : as :class:`H2Details`
    refinement : dict or None
        With ``refine=True``: what the fixed-order refinement over the vertices gave (its
        rounds, the worst-vertex stationary a_v against the LQG's, whether it was kept).

    Examples
    --------
    >>> RobustDetails(designed_for="nominal car", worst_vertex_h2=0.61).to_dict()
    {'worst_vertex_h2': 0.61, 'designed_for': 'nominal car'}
    """

    _keys: ClassVar[dict] = {"comfort_weights": "weights"}
    design_speed: float | None = None
    h2_norm: float | None = None
    worst_vertex_h2: float | None = None
    designed_for: str | None = None
    candidates: list | None = None
    actuator: Any = None
    sensors: Any = None
    vertices: list | None = None
    certificate: dict | None = None
    payload: Any = None
    comfort_weights: Any = None
    weights_tightened: int | None = None
    tightened_because: list | None = None
    refinement: dict | None = None


@dataclass(frozen=True, eq=False)
class ScheduledDetails(DesignDetails):
    """``scheduled``.

    Attributes
    ----------
    speeds : list of float
        The design speeds, m/s (increasing).
    bands : list of (float, float)
        The band of each speed, Hz.
    gains : numpy.ndarray
        (len speeds, nu, nx): the gain of each speed.
    reference_speed : float
        Speed of ``K`` and ``closed_loop`` (the checked case's mean), m/s.

    Examples
    --------
    >>> ScheduledDetails(speeds=[5.0, 20.0], reference_speed=12.0).to_dict()
    {'speeds': [5.0, 20.0], 'reference_speed': 12.0}
    """

    speeds: list | None = None
    bands: list | None = None
    gains: np.ndarray | None = None
    reference_speed: float | None = None


@dataclass(frozen=True)
class PassiveOptDetails(DesignDetails):
    """``passive-opt``.

    Attributes
    ----------
    parameters : dict
        Name → the tuned value.
    factors : dict
        Name → the factor on the starting car.
    a_v, a_v_start : float
        Exact a_v of the tuned and the starting car over the run, m/s².
    evaluations : int
        Exact a_v evaluations of the search.
    springs_tuned : bool

    Examples
    --------
    >>> PassiveOptDetails(factors={"c_f": 1.2}, evaluations=40).to_dict()
    {'factors': {'c_f': 1.2}, 'evaluations': 40}
    """

    parameters: dict | None = None
    factors: dict | None = None
    a_v: float | None = None
    a_v_start: float | None = None
    evaluations: int | None = None
    springs_tuned: bool | None = None
