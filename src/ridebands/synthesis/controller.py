"""The one controller interface (layer 6): what a study, a sweep and the report ask of a
controller, whatever its structure — a time-invariant :class:`~ridebands.synthesis.Design`,
a speed-scheduled :class:`~ridebands.synthesis.ScheduledDesign`, the preview bank
(:class:`~ridebands.synthesis.preview_bank.PreviewBank`) or a bare LTI loop such as the passive
car (:class:`LTILoop`).

Members of :class:`Controller`:

* ``name`` — the method (``"lqr"``, ``"scheduled"``, ``"preview"``, ``"passive"`` …);
* ``time_invariant`` — True where one LTI closed loop (``closed_loop``) is the controller's
  whole behaviour (its margins, its optimality gap and its PEM statistics then apply);
* ``structure`` — a phrase naming the structure, for the study's reasons and notes;
* ``verification`` — the design's :class:`~ridebands.synthesis.verify.Verification`, None
  where nothing was verified at design time (a preview bank, a bare loop): a study then
  judges its limits on the realisation;
* ``statistics_method`` — ``"pem"`` (exact), ``"montecarlo"`` or None (no ensemble
  statistics: judged on a realisation only);
* ``simulate(inputs, timepts)`` — the closed loop on wheel inputs: signal name → samples;
* ``statistics(scenario, timepts=None, **options)`` — ``(RMSResult, comfort values)`` of the
  loop on the scenario's random road: exact by PEM for an LTI loop (the sensor noise's share
  added), a Monte Carlo (``n_runs``) otherwise.

Examples
--------
>>> import ridebands as rb
>>> from ridebands.synthesis import design
>>> d = design("lqr", rb.QuarterCar(), check=None)
>>> isinstance(d, Controller), d.name, d.time_invariant, d.statistics_method
(True, 'lqr', True, 'pem')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import control
import numpy as np

from .. import comfort, stochastic
from ..checks import check_int
from ..errors import ParameterTypeError

__all__ = ["Controller", "LTILoop", "lti_statistics", "loop_noise", "statistics_times",
           "ensemble_statistics", "signals"]


@runtime_checkable
class Controller(Protocol):
    """What every controller of a study offers (module docstring); ``isinstance(c,
    Controller)`` checks that ``c`` has every member.

    Examples
    --------
    >>> import ridebands as rb
    >>> isinstance(LTILoop("passive", rb.quarter_car_model(road_input="velocity")),
    ...            Controller)
    True
    """

    name: str
    time_invariant: bool
    structure: str
    statistics_method: str | None

    @property
    def verification(self): ...

    def simulate(self, inputs, timepts) -> dict:
        """The closed loop on wheel inputs: signal name → samples.

        Parameters
        ----------
        inputs : WheelInputs
        timepts : array_like
        """

    def statistics(self, scenario, timepts=None, **options):
        """``(RMSResult, comfort values)`` on the scenario's random road.

        Parameters
        ----------
        scenario : Scenario
        timepts : array_like, optional
        **options
            ``n_runs`` of a Monte Carlo.
        """


def statistics_times(scenario) -> np.ndarray:
    """The study's times of the exact statistics: every 0.02 s over the scenario's duration.

    Parameters
    ----------
    scenario : Scenario

    Examples
    --------
    >>> import ridebands as rb
    >>> statistics_times(rb.Scenario(duration=1.0))[:3]
    array([0.  , 0.02, 0.04])
    """
    return np.linspace(0.0, scenario.duration,
                       max(3, int(round(scenario.duration / 0.02)) + 1))


def loop_noise(sys, scenario) -> dict:
    """The measurement-noise inputs of a closed loop → the scenario's amplitude densities.

    Parameters
    ----------
    sys : control.StateSpace
    scenario : Scenario

    Examples
    --------
    >>> import ridebands as rb
    >>> from ridebands.synthesis import design
    >>> d = design("h2-of", rb.QuarterCar())
    >>> loop_noise(d.closed_loop, rb.Scenario(vehicle=rb.QuarterCar()))
    {'n_acc': 0.01, 'n_defl': 0.0005}
    """
    ch = scenario.sensors.channels(scenario.vehicle)
    return {f"n_{s}": a for s, a in ch.items() if f"n_{s}" in sys.input_labels}


def lti_statistics(sys, scenario, timepts=None):
    """RMS(t) of the vehicle's performance outputs and the ISO 2631-1 comfort values of an LTI
    loop on the scenario's random road, exact by PEM (the sensor noise's share added by Van
    Loan).

    Parameters
    ----------
    sys : control.StateSpace
    scenario : Scenario
    timepts : array_like, optional
        Default :func:`statistics_times`.

    Returns
    -------
    (RMSResult, dict)
        The RMS(t) and ``{"a_v", <axis output>: a_w …}``.

    Examples
    --------
    >>> import ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0)
    >>> rms, ex = lti_statistics(sc.model(road_input="velocity"), sc)
    >>> sorted(rms.rms), sorted(ex), rms.method
    (['z_s_ddot'], ['a_v', 'z_s_ddot'], 'pem')
    """
    from .plants import performance_outputs

    check_scenario(scenario)
    car = scenario.vehicle
    t = statistics_times(scenario) if timepts is None else timepts
    cv = stochastic.comfort_value(sys, comfort.seat_axes(car), scenario.road,
                                  scenario.motion, t, delay=scenario.delay,
                                  noise=loop_noise(sys, scenario),
                                  outputs=performance_outputs(car))
    return cv.pop("rms"), cv


def ensemble_statistics(Y: dict, scenario, n_runs: int):
    """RMS(t) with its 99 % χ² band and the weighted RMS per comfort axis of an ensemble.

    Parameters
    ----------
    Y : dict
        Output name → (n_runs, len t) samples on the scenario's time grid (every comfort axis
        and performance output of the vehicle).
    scenario : Scenario
    n_runs : int

    Returns
    -------
    (RMSResult, dict)

    Examples
    --------
    >>> import numpy as np, ridebands as rb
    >>> sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0, fs=100.0)
    >>> Y = {"z_s_ddot": np.random.default_rng(0).standard_normal((8, 101))}
    >>> r, ex = ensemble_statistics(Y, sc, 8)
    >>> r.method, bool(r.lower["z_s_ddot"][5] < r.rms["z_s_ddot"][5] < r.upper["z_s_ddot"][5])
    ('montecarlo', True)
    """
    from .plants import performance_outputs

    t = scenario.time_grid()
    perf = performance_outputs(scenario.vehicle)
    rms = {k: np.sqrt(np.mean(Y[k] ** 2, axis=0)) for k in perf}
    lower, upper = stochastic.chi2_band(rms, n_runs, 0.99)
    r = stochastic.RMSResult(t, scenario.motion.v(t), rms, "montecarlo", scenario.delay,
                             lower=lower, upper=upper, info={"n_runs": n_runs})
    exact, total = {}, 0.0
    for name, wname, kf in comfort.seat_axes(scenario.vehicle):
        a = kf * float(np.sqrt(np.mean(comfort.weight(Y[name], scenario.fs, wname) ** 2)))
        exact[name] = a
        total += a * a
    exact["a_v"] = math.sqrt(total)
    return r, exact


def check_scenario(scenario):
    """``scenario`` if it is a :class:`ridebands.Scenario` (known by what it carries: the
    scenario layer sits above this one), else a ParameterTypeError."""
    if not all(hasattr(scenario, a) for a in ("vehicle", "road", "motion", "duration",
                                               "delay", "random_inputs")):
        raise ParameterTypeError("scenario", scenario, "a ridebands.Scenario")
    return scenario


def check_runs(n_runs) -> int:
    """A Monte Carlo's number of realisations (at least 2)."""
    return check_int("n_runs", n_runs, minimum=2)


def signals(r) -> dict:
    """A ``TimeResponseData``'s outputs by name.

    Parameters
    ----------
    r : control.TimeResponseData

    Examples
    --------
    >>> import numpy as np, ridebands as rb
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> y = signals(rb.simulate(rb.quarter_car_model(), t, np.zeros((1, t.size))))
    >>> sorted(y)
    ['defl', 'tire', 'z_s_ddot']
    """
    lab = list(r.output_labels)
    return {k: r.outputs[lab.index(k)] for k in lab}


@dataclass(frozen=True)
class LTILoop:
    """A bare LTI loop as a :class:`Controller` (the passive car of a study).

    Parameters
    ----------
    name : str
    closed_loop : control.StateSpace
        Inputs: the road velocities (and any sensor noise); outputs: the vehicle's.

    Examples
    --------
    >>> import ridebands as rb
    >>> p = LTILoop("passive", rb.quarter_car_model(road_input="velocity"))
    >>> p.time_invariant, p.verification is None
    (True, True)
    """

    name: str
    closed_loop: control.StateSpace
    time_invariant: ClassVar[bool] = True
    structure: ClassVar[str] = "a linear time-invariant loop"
    statistics_method: ClassVar[str] = "pem"
    verification: ClassVar[None] = None

    def simulate(self, inputs, timepts) -> dict:
        """The loop on wheel inputs (:func:`ridebands.simulate`, its sampling-rate check
        included): signal name → samples.

        Parameters
        ----------
        inputs : WheelInputs
        timepts : array_like
            Evenly spaced times, s.
        """
        from ..simulation import simulate

        return signals(simulate(self.closed_loop, timepts, inputs))

    def statistics(self, scenario, timepts=None):
        """Exact statistics by PEM (:func:`lti_statistics`).

        Parameters
        ----------
        scenario : Scenario
        timepts : array_like, optional
            Default :func:`statistics_times`.
        """
        return lti_statistics(self.closed_loop, scenario, timepts)
