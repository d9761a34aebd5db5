"""Speed histories v(t), s(t), a(t) and the exact lag between wheels (layer 2; paper §2.1.2,
docs/reference.md §2).

The rear wheel passes a point of the road L metres after the front one: its input is
``q_r(t) = q(s(t) − L)``. The time lag τ(t) solves ``s(t) − s(t − τ) = L``; it is ``L/v``
(the paper's Eq. 9) only at constant speed. Where the rear wheel stands on road the front
wheel has not crossed in the history (a start from rest, before s(t) ≥ L), the lag is
``inf``.

Examples
--------
>>> from ridebands.motion import ConstantAcceleration
>>> m = ConstantAcceleration(2.0)
>>> float(m.s(14.0)), float(m.v(14.0))
(196.0, 28.0)
>>> round(float(m.rear_lag(5.0, 2.8)), 4)   # longer than L/v = 0.28 s
0.2883
"""

from __future__ import annotations

import math

import numpy as np

from .checks import _has_bool, check_positive, check_real
from .errors import ParameterError, ParameterTypeError

__all__ = ["SpeedProfile", "ConstantAcceleration", "ConstantSpeed", "SpeedTable"]


class SpeedProfile:
    """Base class: a vehicle's speed history, starting at t = 0 at position s = 0.

    Subclasses implement :meth:`v`, :meth:`s`, :meth:`a`, :meth:`time_at` and
    :meth:`to_dict`. All methods take times in s (scalars or arrays, >= 0).

    Examples
    --------
    >>> m = ConstantAcceleration(2.0)
    >>> isinstance(m, SpeedProfile), float(m.lag(10.0, 2.8)) > 2.8 / 20.0
    (True, True)
    """

    def v(self, t) -> np.ndarray:  # pragma: no cover - interface
        """Speed at times ``t`` (s), m/s.

        Parameters
        ----------
        t : array_like
            Times, s.
        """
        raise NotImplementedError

    def s(self, t) -> np.ndarray:  # pragma: no cover - interface
        """Distance travelled at times ``t`` (s), m.

        Parameters
        ----------
        t : array_like
            Times, s.
        """
        raise NotImplementedError

    def a(self, t) -> np.ndarray:  # pragma: no cover - interface
        """Acceleration at times ``t`` (s), m/s².

        Parameters
        ----------
        t : array_like
            Times, s.
        """
        raise NotImplementedError

    def time_at(self, x) -> np.ndarray:  # pragma: no cover - interface
        """First time (s) at which the distance reaches ``x`` (m); ``-inf`` for x < 0 and
        ``inf`` beyond the distance ever reached.

        Parameters
        ----------
        x : array_like
            Distances, m.
        """
        raise NotImplementedError

    def to_dict(self) -> dict:  # pragma: no cover - interface
        """The ``[motion]`` table of a scenario file for this history."""
        raise NotImplementedError

    def lag(self, t, distance: float) -> np.ndarray:
        """Exact time τ(t) (s) the vehicle took to cover the last ``distance`` m:
        ``s(t) − s(t − τ) = distance``; ``inf`` where it had not yet covered it.

        Parameters
        ----------
        t : array_like
            Times, s.
        distance : float
            Distance behind the current position, m (> 0).
        """
        d = check_positive("distance", distance)
        t = _times(t)
        return t - self.time_at(self.s(t) - d)

    def rear_lag(self, t, wheelbase: float) -> np.ndarray:
        """Exact lag τ(t) (s) between front and rear wheel: :meth:`lag` over the wheelbase.

        Parameters
        ----------
        t : array_like
            Times, s.
        wheelbase : float
            L, m.
        """
        return self.lag(t, check_positive("wheelbase", wheelbase))


def _times(t) -> np.ndarray:
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("t", t, "times in s (real numbers)") from None
    if t.size and not np.all(np.isfinite(t)):
        raise ParameterError("t", "NaN or inf", "finite times >= 0 s")
    if t.size and np.min(t) < 0:
        raise ParameterError("t", float(np.min(t)), "finite times >= 0 s")
    return t


class ConstantAcceleration(SpeedProfile):
    """Constant acceleration ``a`` from speed ``v0``: v = v0 + a·t.

    A negative ``a`` brakes to a stop at t = −v0/a, after which the vehicle stands.
    :meth:`time_at` inverts s(t) in closed form (in the form without cancellation,
    t = 2x/(v0 + sqrt(v0² + 2ax))), so the rear lag is the closed form
    τ = (v − sqrt(v² − 2aL))/a of docs/reference.md §2.

    Parameters
    ----------
    a : float
        Acceleration, m/s².
    v0 : float
        Initial speed, m/s (>= 0).

    Examples
    --------
    >>> m = ConstantAcceleration(2.0, v0=10.0)
    >>> float(m.v(1.0)), float(m.time_at(11.0))
    (12.0, 1.0)
    >>> float(ConstantAcceleration(-2.0, v0=10.0).s(100.0))   # stops after 25 m
    25.0
    """

    def __init__(self, a: float, v0: float = 0.0):
        self.acc = check_real("a", a)
        self.v0 = check_positive("v0", v0, allow_zero=True)
        if self.acc == 0 and self.v0 == 0:
            raise ParameterError("a", a, "non-zero when v0 = 0 (the vehicle would never move)")
        self.t_stop = -self.v0 / self.acc if self.acc < 0 else math.inf

    def v(self, t):
        t = np.minimum(_times(t), self.t_stop)
        return self.v0 + self.acc * t

    def s(self, t):
        t = np.minimum(_times(t), self.t_stop)
        return self.v0 * t + 0.5 * self.acc * t * t

    def a(self, t):
        t = _times(t)
        return np.where(t < self.t_stop, self.acc, 0.0)

    def time_at(self, x):
        x = np.asarray(x, dtype=float)
        a, v0 = self.acc, self.v0
        with np.errstate(invalid="ignore", divide="ignore"):
            if a == 0:
                t = x / v0
            else:
                # smallest root of v0·t + a·t²/2 = x without cancellation: the textbook
                # (sqrt(v0² + 2ax) − v0)/a loses every digit when |a·x| ≪ v0²
                disc = v0 * v0 + 2 * a * x
                root = np.sqrt(np.maximum(disc, 0.0))
                t = np.where(v0 + root > 0, 2.0 * x / np.where(v0 + root > 0, v0 + root, 1.0),
                             0.0)
                t = np.where(disc < 0, np.inf, t)  # beyond the stopping distance
        return np.where(x < 0, -np.inf, t)

    def to_dict(self):
        return {"kind": "constant_acceleration", "a": self.acc, "v0": self.v0}

    def __eq__(self, other):
        return type(other) is type(self) and other.to_dict() == self.to_dict()

    def __hash__(self):
        return hash(tuple(sorted(self.to_dict().items())))

    def __repr__(self):
        return f"ConstantAcceleration(a={self.acc:g}, v0={self.v0:g})"


class ConstantSpeed(ConstantAcceleration):
    """Constant speed.

    Parameters
    ----------
    v : float
        Speed, m/s (> 0).

    Examples
    --------
    >>> round(float(ConstantSpeed(20.0).rear_lag(3.0, 2.8)), 12)
    0.14
    """

    def __init__(self, v: float):
        super().__init__(0.0, check_positive("v", v))

    def to_dict(self):
        return {"kind": "constant_speed", "v": self.v0}

    def __repr__(self):
        return f"ConstantSpeed(v={self.v0:g})"


class SpeedTable(SpeedProfile):
    """A measured speed history: speed linearly interpolated between samples.

    Distance is the exact integral of the piecewise-linear speed (a quadratic on each
    interval), so it carries no integration error. Before the first sample the speed is the
    first value; after the last, the last value.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing, starting at 0 or later.
    v : array_like
        Speeds at those times, m/s, >= 0.

    Examples
    --------
    >>> m = SpeedTable([0.0, 10.0], [0.0, 20.0])   # 2 m/s² from rest
    >>> float(m.s(10.0)), float(m.time_at(25.0))
    (100.0, 5.0)
    """

    def __init__(self, t, v):
        for name, value in (("t", t), ("v", v)):
            if _has_bool(value):
                raise ParameterTypeError(name, value, "a list of numbers (not bools)")
        try:
            t = np.asarray(t, dtype=float).ravel()
            v = np.asarray(v, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ParameterError("t, v", "non-numeric", "lists of numbers") from None
        if t.size < 2 or t.size != v.size:
            raise ParameterError("t", f"{t.size} times for {v.size} speeds",
                                 "at least two samples, as many times as speeds")
        if not np.all(np.isfinite(t)):
            raise ParameterError("t", "NaN or inf", "finite times")
        bad = np.flatnonzero(~(np.diff(t) > 0))
        if bad.size:
            i = int(bad[0]) + 1
            raise ParameterError(f"t[{i}]", float(t[i]), "strictly increasing times")
        if t[0] < 0:
            raise ParameterError("t[0]", float(t[0]), "times >= 0 s")
        bad = np.flatnonzero(~(np.isfinite(v) & (v >= 0)))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(f"v[{i}]", float(v[i]), "finite speeds >= 0 m/s")
        if np.all(v == 0):
            raise ParameterError("v", "all zero", "a history in which the vehicle moves")
        if t[0] > 0:  # the vehicle holds its first speed from t = 0
            t = np.concatenate([[0.0], t])
            v = np.concatenate([[v[0]], v])
        self.t_knots, self.v_knots = t, v
        self.slopes = np.diff(v) / np.diff(t)
        self.s_knots = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])

    def _segment(self, t):
        return np.clip(np.searchsorted(self.t_knots, t, side="right") - 1, 0,
                       self.t_knots.size - 2)

    def v(self, t):
        return np.interp(_times(t), self.t_knots, self.v_knots)

    def a(self, t):
        t = _times(t)
        i = self._segment(t)
        inside = (t >= self.t_knots[0]) & (t < self.t_knots[-1])
        return np.where(inside, self.slopes[i], 0.0)

    def s(self, t):
        t = _times(t)
        tc = np.minimum(t, self.t_knots[-1])
        i = self._segment(tc)
        dt = tc - self.t_knots[i]
        s = self.s_knots[i] + self.v_knots[i] * dt + 0.5 * self.slopes[i] * dt * dt
        return s + self.v_knots[-1] * (t - tc)

    def time_at(self, x):
        x = np.asarray(x, dtype=float)
        s_end = self.s_knots[-1]
        i = np.clip(np.searchsorted(self.s_knots, x, side="left") - 1, 0, self.s_knots.size - 2)
        dx = x - self.s_knots[i]
        v0, k = self.v_knots[i], self.slopes[i]
        # solve v0·τ + k·τ²/2 = dx for the smallest τ >= 0 (stable form)
        with np.errstate(invalid="ignore", divide="ignore"):
            root = np.sqrt(np.maximum(v0 * v0 + 2 * k * dx, 0.0))
            tau = np.where(v0 + root > 0, 2 * dx / (v0 + root), 0.0)
            t = self.t_knots[i] + tau
            beyond = self.t_knots[-1] + (x - s_end) / self.v_knots[-1]
        t = np.where(x > s_end, np.where(self.v_knots[-1] > 0, beyond, np.inf), t)
        return np.where(x < 0, -np.inf, t)

    def to_dict(self):
        return {"kind": "table", "t": self.t_knots.tolist(), "v": self.v_knots.tolist()}

    def __eq__(self, other):
        return type(other) is type(self) and other.to_dict() == self.to_dict()

    def __hash__(self):
        return hash((tuple(self.t_knots), tuple(self.v_knots)))

    def __repr__(self):
        return f"SpeedTable({self.t_knots.size} samples, 0–{self.t_knots[-1]:g} s)"
