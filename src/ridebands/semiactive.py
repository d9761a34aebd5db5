"""Control laws for :func:`ridebands.simulate_nonlinear` (layer 4): the semi-active laws of
docs/reference.md §14 and adapters that make a linear design a law.

Damper laws (``kind = "damper"``: they return the coefficient requested of each corner's
semi-active damper, N·s/m; the damper clips it to [c_min, c_max]):

* :class:`Skyhook` — Karnopp's: two-state c = c_max if ż_s·v > 0 else c_min, or linear
  c = c_sky·ż_s/v;
* :class:`Groundhook` — c = c_max if −ż_u·v > 0 else c_min (or linear, c_gnd·(−ż_u)/v);
* :class:`ADD` — acceleration-driven damper (Savaresi et al. 2005): c = c_max if z̈_s·v > 0;
* :class:`MixedSHADD` — Savaresi & Spelta 2007: skyhook where z̈_s² <= α²·ż_s², ADD elsewhere;
* :class:`Hybrid` — skyhook–groundhook hybrid (Ahmadian & Pare 2000),
  c = (c_sky·ż_s − c_ground·ż_u)/v, with a floor that rises with the tire load;
* :class:`Clipped` — the closest dissipative force to a force law's F_a
  (Tseng & Hedrick 1994): c = −F_a/v clipped, i.e. c_min when F_a·v >= 0.

Force laws (``kind = "force"``: forces in N, positive pushing body and wheel apart):
:class:`StateFeedback` (u = K·x on the car's velocity-form states, e.g. an LQR design) and
:class:`OutputFeedback` (a ``control.StateSpace`` controller on named measurements,
discretised exactly with its inputs held over a step — e.g. an ``h2-of`` design).

:func:`make_law` builds a law by its study name (:data:`LAWS`: ``skyhook``, ``groundhook``,
``add``, ``mixed-sh-add``, ``hybrid``, and ``clipped-<method>`` from a design).

The gains are in multiples of each corner's passive damping (``c_sky = 2``: twice the
passive damper), the thresholds in SI units. Each law checks its options.

Examples
--------
>>> import numpy as np
>>> import ridebands as rb
>>> car = rb.QuarterCar()
>>> nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0))
>>> w = rb.wheel_inputs(rb.RoadProfile.iso8608("D", 20.0), rb.ConstantSpeed(15.0), car)
>>> t = np.arange(0, 1.0 + 1e-9, 1e-3)
>>> r = rb.simulate_nonlinear(car, t, w, law=Skyhook(car), elements=nl,
...                           outputs=["damper", "c"])
>>> bool(r.outputs[1].min() >= 0.2 * car.c_s - 1e-9)
True
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from .checks import check_choice, check_positive, check_real, old_name, renamed
from .errors import ParameterError, ParameterTypeError
from .nonlinear import corner_damping
from .vehicles import VehicleParameters

__all__ = ["Skyhook", "Groundhook", "ADD", "MixedSHADD", "Hybrid", "Clipped", "StateFeedback",
           "OutputFeedback", "LAWS", "make_law", "is_semiactive_method"]

#: the study names of the semi-active laws (``clipped-<method>`` besides)
LAWS = ("skyhook", "groundhook", "add", "mixed-sh-add", "hybrid")

_V_EPS = 1e-9  # m/s: below this relative velocity every law asks for c_min


def _ratio(num, v):
    """num/v where abs(v) > _V_EPS, −1 (below any c_min) elsewhere (a law calls it once a
    step: no error-state context, whose cost was a third of the call; a finite num over
    abs(v) > 1e-9 cannot overflow)."""
    num, v = np.asarray(num, dtype=float), np.asarray(v, dtype=float)
    out = np.full_like(v, -1.0) if num.shape == v.shape else \
        np.full(np.broadcast_shapes(num.shape, v.shape), -1.0)
    return np.divide(num, v, out=out, where=np.abs(v) > _V_EPS)


class _DamperLaw:
    kind = "damper"

    def __init__(self, vehicle: VehicleParameters, c_min: float, c_max: float):
        if not isinstance(vehicle, VehicleParameters):
            raise ParameterTypeError("vehicle", vehicle,
                                     "a ridebands QuarterCar, HalfCar or FullCar")
        c_min = check_positive("c_min", c_min, allow_zero=True)
        c_max = check_positive("c_max", c_max)
        if c_max < c_min:
            raise ParameterError("c_max", c_max, f"a number >= c_min = {c_min:g}")
        self.vehicle = vehicle
        self.c_nom = corner_damping(vehicle)
        self.lo, self.hi = c_min * self.c_nom, c_max * self.c_nom

    @property
    def car(self):
        """Old name of ``vehicle`` (goes in the next release)."""
        old_name("car", "vehicle")
        return self.vehicle

    def _two_state(self, on, v):
        """c_max where ``on`` and the relative velocity is not zero (|v| > 1e-9 m/s: rounding
        at rest does not switch the damper), c_min elsewhere."""
        return np.where(on & (np.abs(v) > _V_EPS), self.hi, self.lo)


class Skyhook(_DamperLaw):
    """Skyhook (Karnopp, Crosby & Harwood 1974).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
        Default: the paper's half car. Needed for the corners' passive damping.
    mode : {"two-state", "linear"}
        Two-state on/off, or the linear approximation c = max(c_min, c_sky·ż_s/v) (a request
        above the damper's c_max is clipped by the damper and counts as saturated).
    c_sky : float
        Sky damping of the linear mode, × the passive damping (default 2).
    c_min, c_max : float
        The two states (× the passive damping; the damper's range by default 0.2 and 3);
        c_min is the linear mode's floor too (above the damper's: more damping of the wheel
        hop, fewer lift-offs).

    Examples
    --------
    >>> import ridebands as rb
    >>> law = Skyhook(rb.QuarterCar(), mode="two-state")
    >>> law.kind
    'damper'
    >>> Skyhook(mode="ideal")
    Traceback (most recent call last):
    ...
    ridebands.errors.ParameterError: mode = 'ideal' is not allowed: one of 'two-state', 'linear'
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle=None, *, mode: str = "two-state", c_sky: float = 2.0,
                 c_min: float = 0.2, c_max: float = 3.0):
        from .vehicles import HalfCar

        check_choice("mode", mode, ("two-state", "linear"))
        super().__init__(HalfCar() if vehicle is None else vehicle, c_min, c_max)
        self.mode = mode
        self.c_sky = check_positive("c_sky", c_sky)

    def __call__(self, t, s):
        if self.mode == "two-state":
            return self._two_state(s.body_vel * s.rel_vel > 0, s.rel_vel)
        return np.maximum(self.c_sky * self.c_nom * _ratio(s.body_vel * s.rel_vel,
                                                           s.rel_vel ** 2), self.lo)


class Groundhook(_DamperLaw):
    """Groundhook: the wheel hooked to the ground (c = c_max if −ż_u·v > 0).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    mode : {"two-state", "linear"}
    c_ground : float
        Ground damping of the linear mode, × the passive damping (default 2).
    c_min, c_max : float

    Examples
    --------
    >>> Groundhook(mode="linear").c_ground
    2.0
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle=None, *, mode: str = "two-state", c_ground: float = 2.0,
                 c_min: float = 0.2, c_max: float = 3.0):
        from .vehicles import HalfCar

        check_choice("mode", mode, ("two-state", "linear"))
        super().__init__(HalfCar() if vehicle is None else vehicle, c_min, c_max)
        self.mode = mode
        self.c_ground = check_positive("c_ground", c_ground)

    def __call__(self, t, s):
        if self.mode == "two-state":
            return self._two_state(-s.wheel_vel * s.rel_vel > 0, s.rel_vel)
        return self.c_ground * self.c_nom * _ratio(-s.wheel_vel * s.rel_vel, s.rel_vel ** 2)


class ADD(_DamperLaw):
    """Acceleration-driven damper (Savaresi, Silani & Bittanti 2005): c = c_max if z̈_s·v > 0.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    c_min, c_max : float

    Examples
    --------
    >>> ADD().kind
    'damper'
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle=None, *, c_min: float = 0.2, c_max: float = 3.0):
        from .vehicles import HalfCar

        super().__init__(HalfCar() if vehicle is None else vehicle, c_min, c_max)

    def __call__(self, t, s):
        return self._two_state(s.body_acc * s.rel_vel > 0, s.rel_vel)


class MixedSHADD(_DamperLaw):
    """Mixed skyhook–ADD (Savaresi & Spelta 2007): skyhook where z̈_s² <= α²·ż_s² (low
    frequencies), ADD elsewhere.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    alpha : float
        Crossover, rad/s (default 2π·1.5: between the body and the wheel modes).
    c_min, c_max : float

    Examples
    --------
    >>> round(MixedSHADD(alpha=10.0).alpha, 1)
    10.0
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle=None, *, alpha: float = 2 * math.pi * 1.5, c_min: float = 0.2,
                 c_max: float = 3.0):
        from .vehicles import HalfCar

        super().__init__(HalfCar() if vehicle is None else vehicle, c_min, c_max)
        self.alpha = check_positive("alpha", alpha)

    def __call__(self, t, s):
        low = s.body_acc ** 2 - self.alpha ** 2 * s.body_vel ** 2 <= 0
        on = np.where(low, s.body_vel * s.rel_vel > 0, s.body_acc * s.rel_vel > 0)
        return self._two_state(on, s.rel_vel)


class Hybrid(_DamperLaw):
    """Hybrid skyhook–groundhook with a tire-load-scheduled floor: the body hooked to the sky
    and the wheel to the ground (Ahmadian & Pare 2000), and more damping of the wheel hop
    where a wheel is close to leaving the road.

    The law asks, per corner, for c = max(f(r), (c_sky·ż_s − c_ground·ż_u)·v / v²) (gains ×
    the passive damping; v = ż_s − ż_u), where r = abs(dynamic tire load) / static load and
    the floor f rises linearly from ``floor`` at r = ``r_on`` to ``c_hot`` at r = 1 (and
    stays there). With ``c_ground = 0`` and ``c_hot = floor`` it is the linear skyhook with
    that floor.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
    c_sky, c_ground : float
        Sky and ground damping, × the passive damping (default 1.83, 0: the paper case's
        tuning within the limits, docs/nonlinear.md).
    floor : float, optional
        The lowest coefficient asked for while the tire load is low, × the passive damping
        (default: c_min).
    c_hot : float, optional
        The floor when the dynamic tire load reaches the static load, in [floor, c_max]
        (default 1.55, brought into that range).
    r_on : float
        Tire-load ratio in [0, 1) where the floor starts to rise (default 0.49).
    c_min, c_max : float

    Examples
    --------
    >>> import ridebands as rb
    >>> law = Hybrid(rb.QuarterCar(), c_ground=0.5)
    >>> law.c_ground, law.kind
    (0.5, 'damper')
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle=None, *, c_sky: float = 1.83, c_ground: float = 0.0,
                 floor: float | None = None, c_hot: float | None = None, r_on: float = 0.49,
                 c_min: float = 0.2, c_max: float = 3.0):
        from .vehicles import HalfCar

        super().__init__(HalfCar() if vehicle is None else vehicle, c_min, c_max)
        self.c_sky = check_positive("c_sky", c_sky, allow_zero=True)
        self.c_ground = check_positive("c_ground", c_ground, allow_zero=True)
        self.floor = c_min if floor is None else check_positive("floor", floor, allow_zero=True)
        if not c_min <= self.floor <= c_max:
            raise ParameterError("floor", floor, f"a number in [c_min, c_max] = [{c_min:g}, "
                                 f"{c_max:g}]")
        self.c_hot = (min(max(1.55, self.floor), c_max) if c_hot is None
                      else check_positive("c_hot", c_hot, allow_zero=True))
        if not self.floor <= self.c_hot <= c_max:
            raise ParameterError("c_hot", c_hot, f"a number in [floor, c_max] = "
                                 f"[{self.floor:g}, {c_max:g}]")
        self.r_on = check_real("r_on", r_on, minimum=0.0)
        if not self.r_on < 1.0:
            raise ParameterError("r_on", r_on, "a tire-load ratio in [0, 1)")
        self.static = np.asarray(self.vehicle.static_tire_loads, dtype=float)

    def __call__(self, t, s):
        w = np.clip((np.abs(s.tire_load) / self.static - self.r_on) / (1.0 - self.r_on),
                    0.0, 1.0)
        fl = self.c_nom * (self.floor + (self.c_hot - self.floor) * w)
        num = (self.c_sky * s.body_vel - self.c_ground * s.wheel_vel) * s.rel_vel
        return np.maximum(self.c_nom * _ratio(num, s.rel_vel ** 2), fl)


class Clipped:
    """The closest dissipative force to a force law: c = −F_a/v where F_a·v < 0, a request
    below c_min elsewhere (the damper then gives c_min and counts it as saturated).

    Parameters
    ----------
    force_law : callable
        A force law (``kind = "force"``): :class:`StateFeedback`, :class:`OutputFeedback`.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> K = np.zeros((1, 4)); K[0, 2] = -2000.0        # u = −2000·ż_s (pure sky damping)
    >>> law = Clipped(StateFeedback(K, rb.quarter_car_model(road_input="velocity")))
    >>> law.kind
    'damper'
    """

    kind = "damper"

    def __init__(self, force_law):
        if getattr(force_law, "kind", None) != "force" or not callable(force_law):
            raise ParameterTypeError("force_law", force_law, "a force law (StateFeedback, "
                                     "OutputFeedback or a callable with kind = 'force')")
        self.inner = force_law

    def reset(self, n_runs, dt):
        """Reset the inner law.

        Parameters
        ----------
        n_runs : int
        dt : float
            Step, s.
        """
        if hasattr(self.inner, "reset"):
            self.inner.reset(n_runs, dt)

    def __call__(self, t, s):
        F = np.asarray(self.inner(t, s), dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging loop is stopped
            return _ratio(-F * s.rel_vel, s.rel_vel ** 2)  # by simulate_nonlinear


class StateFeedback:
    """u = K·x on the car's velocity-form states (a static state-feedback design).

    Parameters
    ----------
    K : array_like (c, n)
        Gains, N per state unit.
    states : control.StateSpace or list of str
        The states K's columns are (a design's ``d.states``, or a system whose states they
        are); they must be the car's velocity-form states.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design_lqr(rb.QuarterCar())
    >>> StateFeedback(d.K, d.states).kind
    'force'
    """

    kind = "force"

    def __init__(self, K, states):
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        self.states = list(states.state_labels if isinstance(states, control.StateSpace)
                           else states)
        if self.K.shape[1] != len(self.states) or not np.all(np.isfinite(self.K)):
            raise ParameterError("K", f"shape {self.K.shape}", f"finite gains with "
                                 f"{len(self.states)} columns (the states)")
        self._cols = None

    def __call__(self, t, s):
        if self._cols is None:
            for nm in self.states:
                if nm not in s.state_labels:
                    raise ParameterError("states", nm, "the car's velocity-form states: "
                                         + ", ".join(s.state_labels))
            self._cols = [s.state_labels.index(nm) for nm in self.states]
        return s.x[:, self._cols] @ self.K.T


class OutputFeedback:
    """A linear controller ``control.StateSpace`` on named measurements, discretised exactly
    for inputs held over a step (zero-order hold at the simulation step).

    Parameters
    ----------
    controller : control.StateSpace
        Continuous; inputs named as :meth:`ridebands.nonlinear_sim.Signals.measure`
        understands (``acc_f_m``, ``defl_f_m``, … or state names), outputs the forces (N).

    Examples
    --------
    >>> import control
    >>> K = control.ss([[-10.0]], [[1.0]], [[-100.0]], [[0.0]], inputs=["acc_m"],
    ...                outputs=["u_cmd"])
    >>> OutputFeedback(K).kind
    'force'
    """

    kind = "force"

    def __init__(self, controller):
        if not isinstance(controller, control.StateSpace) or not controller.isctime():
            raise ParameterTypeError("controller", controller, "a continuous control.StateSpace")
        self.ctrl = controller
        self.A, self.B, self.C, self.D = (np.asarray(m, dtype=float) for m in
                                          (controller.A, controller.B, controller.C,
                                           controller.D))
        self.inputs = list(controller.input_labels)
        self.xc = None

    def reset(self, n_runs, dt):
        """Discretise for the step dt and zero the controller's states of n_runs runs.

        Parameters
        ----------
        n_runs : int
        dt : float
            Step, s.
        """
        n, m = self.A.shape[0], self.B.shape[1]
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = self.A * dt, self.B * dt
        E = scipy.linalg.expm(M)
        self.Ad, self.Bd = E[:n, :n], E[:n, n:]
        self.xc = np.zeros((n_runs, n))

    def __call__(self, t, s):
        if self.xc is None:
            raise ParameterError("law", "OutputFeedback", "reset(n_runs, dt) first "
                                 "(simulate_nonlinear does it)")
        y = np.stack([s.measure(nm) for nm in self.inputs], axis=1)
        with np.errstate(over="ignore", invalid="ignore"):  # see Clipped
            u = self.xc @ self.C.T + y @ self.D.T
            self.xc = self.xc @ self.Ad.T + y @ self.Bd.T
        return u


def is_semiactive_method(name: str) -> bool:
    """Whether ``name`` is a semi-active study method (:data:`LAWS` or ``clipped-<m>``).

    Parameters
    ----------
    name : str

    Examples
    --------
    >>> is_semiactive_method("clipped-h2-of"), is_semiactive_method("h2")
    (True, False)
    """
    return isinstance(name, str) and (name in LAWS or name.startswith("clipped-"))


def force_law(design):
    """The force law of a linear design (state feedback or output feedback).

    Parameters
    ----------
    design : ridebands.synthesis.Design
    """
    ctrl = getattr(design, "controller", None)
    if not isinstance(ctrl, control.StateSpace):
        raise ParameterTypeError("design", design, "a ridebands Design with a linear "
                                 "controller (a scheduled or preview design has none)")
    if ctrl.nstates == 0 and all(nm in _velocity_states(design.vehicle)
                                 for nm in ctrl.input_labels):
        return StateFeedback(np.asarray(ctrl.D, float), list(ctrl.input_labels))
    return OutputFeedback(ctrl)


def _velocity_states(car):
    from .vehicles import vehicle_model

    return list(vehicle_model(car, road_input="velocity").state_labels)


@renamed(car="vehicle")
def make_law(name: str, vehicle, *, c_min: float = 0.2, c_max: float = 3.0, design=None,
             **options):
    """A law by its study name.

    Parameters
    ----------
    name : str
        ``skyhook``, ``groundhook``, ``add``, ``mixed-sh-add``, ``hybrid`` or
        ``clipped-<method>``.
    vehicle : QuarterCar, HalfCar or FullCar
    c_min, c_max : float
        The damper's range, × the passive damping.
    design : ridebands.synthesis.Design, optional
        The linear design of ``clipped-<method>`` (only there).
    **options
        The law's own options (``mode``, ``c_sky``, ``c_ground``, ``alpha``; the
        hybrid's ``c_sky``, ``c_ground``, ``floor``, ``c_hot``, ``r_on``).

    Examples
    --------
    >>> import ridebands as rb
    >>> make_law("mixed-sh-add", rb.HalfCar(), alpha=8.0).alpha
    8.0
    >>> make_law("skyhook", rb.HalfCar(), alpha=8.0)
    Traceback (most recent call last):
    ...
    ridebands.errors.ParameterError: alpha = 8 is not allowed: an option of skyhook: \
mode, c_sky
    """
    table = {"skyhook": (Skyhook, ("mode", "c_sky")),
             "groundhook": (Groundhook, ("mode", "c_ground")),
             "add": (ADD, ()), "mixed-sh-add": (MixedSHADD, ("alpha",)),
             "hybrid": (Hybrid, ("c_sky", "c_ground", "floor", "c_hot", "r_on"))}
    if not is_semiactive_method(name):
        raise ParameterError("name", name, "one of " + ", ".join(LAWS) + " or clipped-<method>")
    if name.startswith("clipped-"):
        if options:
            k = sorted(options)[0]
            raise ParameterError(k, options[k], f"no option for {name} (its gains are the "
                                 "design's)")
        if design is None:
            raise ParameterError("design", None, f"the linear design of {name}")
        return Clipped(force_law(design))
    if design is not None:
        raise ParameterError("design", design, f"None for {name}")
    cls, allowed = table[name]
    for k in options:
        if k not in allowed:
            raise ParameterError(k, options[k], f"an option of {name}: " + ", ".join(allowed)
                                 if allowed else f"no option for {name}")
    return cls(vehicle, c_min=c_min, c_max=c_max, **options)
