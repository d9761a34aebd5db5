"""Front and rear wheel inputs from a road profile and a speed history (paper §2.1.1–2.1.2).

* front: ``q_f(t) = q(s(t))``
* rear, ``delay="exact"``: ``q_r(t) = q(s(t) − L)`` — the true spatial delay, valid for any
  v(t) including a start from rest;
* rear, ``delay="pade"``: the paper's Eq. 14, ``q̇_r = −(2v/L)·q_r − q̇_f + (2v/L)·q_f``.
  With ds = v·dt this is the speed-independent spatial filter ``(1 − iπnL)/(1 + iπnL)``
  (first-order Padé of e^{−i2πnL}), evaluated at s(t); see
  :meth:`ridebands.road.RoadProfile.pade_delayed`.

Inputs are callables of time (for PTIM's Gauss points) and can be sampled on a grid.
Velocities ``q̇ = v(t)·dq/dx(s(t))`` feed the synthesis (velocity-input) model.
"""

from __future__ import annotations

import numpy as np

from .errors import check_choice, check_positive
from .motion import SpeedProfile
from .road import RoadProfile

__all__ = ["WheelInputs", "wheel_inputs"]


class WheelInputs:
    """Front and rear wheel inputs of one vehicle on one road (one or several realisations).

    Parameters
    ----------
    profile : RoadProfile
        The road, defined at least from ``−L`` to the final distance.
    motion : SpeedProfile
        The speed history.
    wheelbase : float
        L, m.
    delay : {"exact", "pade"}
        Rear-wheel model.
    """

    def __init__(self, profile: RoadProfile, motion: SpeedProfile, wheelbase: float,
                 delay: str = "exact"):
        if not isinstance(profile, RoadProfile):
            raise TypeError("profile must be a ridebands.road.RoadProfile")
        if not isinstance(motion, SpeedProfile):
            raise TypeError("motion must be a ridebands.motion.SpeedProfile")
        self.profile = profile
        self.motion = motion
        self.wheelbase = check_positive("wheelbase", wheelbase)
        self.delay = check_choice("delay", delay, ("exact", "pade"))
        self._rear_profile = profile.pade_delayed(self.wheelbase) if delay == "pade" else profile
        self._rear_offset = self.wheelbase if delay == "exact" else 0.0

    @property
    def n_realisations(self) -> int:
        return self.profile.n_realisations

    def front(self, t) -> np.ndarray:
        """q_f(t), m."""
        return self.profile.height(self.motion.s(t))

    def rear(self, t) -> np.ndarray:
        """q_r(t), m (exact delay or Padé, as chosen)."""
        return self._rear_profile.height(self.motion.s(t) - self._rear_offset)

    def front_velocity(self, t) -> np.ndarray:
        """q̇_f(t) = v·dq/dx at the front wheel, m/s."""
        return self.motion.v(t) * self.profile.slope(self.motion.s(t))

    def rear_velocity(self, t) -> np.ndarray:
        """q̇_r(t), m/s."""
        return self.motion.v(t) * self._rear_profile.slope(self.motion.s(t) - self._rear_offset)

    def displacement(self, t) -> np.ndarray:
        """``[q_f, q_r]`` at times t: shape (2, len t), or (K, 2, len t) for K realisations."""
        return np.stack([self.front(t), self.rear(t)], axis=-2)

    def velocity(self, t) -> np.ndarray:
        """``[q̇_f, q̇_r]`` at times t, shaped like :meth:`displacement`."""
        return np.stack([self.front_velocity(t), self.rear_velocity(t)], axis=-2)

    __call__ = displacement

    def for_inputs(self, names):
        """A callable of t giving the signals ``names`` (q_f, q_r, q_f_dot, q_r_dot; other
        names, such as actuator forces, are zero), shaped (len(names), len t) or (K, ·, ·)."""
        names = list(names)
        wanted = {"q_f": self.front, "q_r": self.rear,
                  "q_f_dot": self.front_velocity, "q_r_dot": self.rear_velocity}
        if not any(n in wanted for n in names):
            raise ValueError(f"none of the inputs {names} is a road input "
                             "(q_f, q_r, q_f_dot, q_r_dot)")

        def inputs(t):
            t = np.asarray(t, dtype=float)
            shape = (self.n_realisations,) if self.n_realisations > 1 else ()
            rows = [wanted[n](t) if n in wanted else np.zeros(shape + t.shape) for n in names]
            return np.stack(rows, axis=-2)

        return inputs

    def sample(self, t, kind: str = "displacement") -> np.ndarray:
        """Samples on a time grid: ``kind`` is "displacement" or "velocity"."""
        check_choice("kind", kind, ("displacement", "velocity"))
        return self.displacement(t) if kind == "displacement" else self.velocity(t)

    def __repr__(self):
        return (f"WheelInputs({self.profile!r}, {self.motion!r}, L={self.wheelbase}, "
                f"delay={self.delay!r})")


def wheel_inputs(profile: RoadProfile, motion: SpeedProfile, wheelbase: float,
                 delay: str = "exact") -> WheelInputs:
    """Front and rear wheel inputs; see :class:`WheelInputs`."""
    return WheelInputs(profile, motion, wheelbase, delay)
