"""Speed histories v(t), s(t), a(t) and the exact rear-wheel lag (paper §2.1.2, REFERENCE.md §2).

The rear wheel passes a point of the road L metres after the front one: its input is
``q_r(t) = q(s(t) − L)``. The time lag τ(t) solves ``s(t) − s(t − τ) = L``; it is
``L/v`` (the paper's Eq. 9) only at constant speed. Where the rear wheel stands on road
the front wheel has not crossed in the history (a start from rest, before s(t) ≥ L),
the lag is ``inf``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError, check_positive

__all__ = ["SpeedProfile", "ConstantAcceleration", "ConstantSpeed", "SpeedTable"]


class SpeedProfile:
    """Base class: a vehicle's speed history, starting at t = 0 at position s = 0.

    Subclasses implement :meth:`v`, :meth:`s`, :meth:`a` and :meth:`time_at`.
    """

    def v(self, t) -> np.ndarray:  # pragma: no cover - interface
        """Speed at times ``t`` (s), m/s."""
        raise NotImplementedError

    def s(self, t) -> np.ndarray:  # pragma: no cover - interface
        """Distance travelled at times ``t`` (s), m."""
        raise NotImplementedError

    def a(self, t) -> np.ndarray:  # pragma: no cover - interface
        """Acceleration at times ``t`` (s), m/s²."""
        raise NotImplementedError

    def time_at(self, x) -> np.ndarray:  # pragma: no cover - interface
        """First time (s) at which the distance reaches ``x`` (m); ``-inf`` for x < 0."""
        raise NotImplementedError

    def rear_lag(self, t, wheelbase: float) -> np.ndarray:
        """Exact lag τ(t) (s) between front and rear wheel: ``s(t) − s(t − τ) = L``.

        ``inf`` where the rear wheel stands behind the front wheel's start.
        """
        L = check_positive("wheelbase", wheelbase)
        t = np.asarray(t, dtype=float)
        return t - self.time_at(self.s(t) - L)

    def to_dict(self) -> dict:
        raise NotImplementedError  # pragma: no cover - interface


def _times(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.size and (np.any(~np.isfinite(t)) or np.min(t) < 0):
        raise ParameterError("t", float(np.min(t)), "finite times >= 0 s")
    return t


class ConstantAcceleration(SpeedProfile):
    """Constant acceleration ``a`` from speed ``v0``: v = v0 + a·t.

    A negative ``a`` brakes to a stop at t = −v0/a, after which the vehicle stands.
    :meth:`time_at` inverts s(t) in closed form, so the rear lag is the closed form
    τ = (v − sqrt(v² − 2aL))/a of REFERENCE.md §2.

    Parameters
    ----------
    a : float
        Acceleration, m/s².
    v0 : float
        Initial speed, m/s (>= 0).
    """

    def __init__(self, a: float, v0: float = 0.0):
        a = float(a)
        if not math.isfinite(a):
            raise ParameterError("a", a, "a finite acceleration in m/s²")
        self.acc = a
        self.v0 = check_positive("v0", v0, allow_zero=True)
        if a == 0 and self.v0 == 0:
            raise ParameterError("a", a, "non-zero when v0 = 0 (the vehicle would never move)")
        self.t_stop = -self.v0 / a if a < 0 else math.inf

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
                disc = v0 * v0 + 2 * a * x
                t = (np.sqrt(np.maximum(disc, 0.0)) - v0) / a  # smallest root: 2·x/(v0 + sqrt(·))
                t = np.where(disc < 0, np.inf, t)  # beyond the stopping distance
        return np.where(x < 0, -np.inf, t)

    def to_dict(self):
        return {"kind": "constant_acceleration", "a": self.acc, "v0": self.v0}

    def __repr__(self):
        return f"ConstantAcceleration(a={self.acc}, v0={self.v0})"


class ConstantSpeed(ConstantAcceleration):
    """Constant speed ``v`` (m/s, > 0)."""

    def __init__(self, v: float):
        super().__init__(0.0, check_positive("v", v))

    def to_dict(self):
        return {"kind": "constant_speed", "v": self.v0}

    def __repr__(self):
        return f"ConstantSpeed(v={self.v0})"


class SpeedTable(SpeedProfile):
    """A measured speed history: speed linearly interpolated between samples.

    Distance is the exact integral of the piecewise-linear speed (a quadratic on
    each interval), so it carries no integration error. Before the first sample the
    speed is the first value; after the last, the last value.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing, starting at 0 or later.
    v : array_like
        Speeds at those times, m/s, >= 0.
    """

    def __init__(self, t, v):
        t = np.asarray(t, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        if t.size < 2 or t.size != v.size:
            raise ParameterError("t", f"{t.size} times for {v.size} speeds",
                                 "at least two samples, as many times as speeds")
        if np.any(~np.isfinite(t)) or np.any(np.diff(t) <= 0):
            i = int(np.argmax(~(np.diff(t) > 0))) + 1
            raise ParameterError(f"t[{i}]", float(t[i]), "strictly increasing finite times")
        if t[0] < 0:
            raise ParameterError("t[0]", float(t[0]), "times >= 0 s")
        if np.any(~np.isfinite(v)) or np.any(v < 0):
            i = int(np.argmax(~(v >= 0)))
            raise ParameterError(f"v[{i}]", float(v[i]), "finite speeds >= 0 m/s")
        if np.all(v == 0):
            raise ParameterError("v", "all zero", "a history in which the vehicle moves")
        # prepend t=0 at the first speed when the table starts later
        if t[0] > 0:
            t = np.concatenate([[0.0], t])
            v = np.concatenate([[v[0]], v])
        self.t_knots, self.v_knots = t, v
        self.slopes = np.diff(v) / np.diff(t)
        self.s_knots = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])

    def _segment(self, t):
        i = np.clip(np.searchsorted(self.t_knots, t, side="right") - 1, 0, self.t_knots.size - 2)
        return i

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

    def __repr__(self):
        return f"SpeedTable({self.t_knots.size} samples, 0–{self.t_knots[-1]} s)"
