"""Wheel inputs from a road and a speed history (layer 3; paper §2.1.1–2.1.2), for vehicles
with one, two or four wheels.

* every wheel i runs in track j(i) at a distance d_i behind the front axle
  (:class:`ridebands.vehicles.Wheels`): ``q_i(t) = q_j(s(t) − d_i)`` with ``delay="exact"`` —
  the true spatial delay, valid for any v(t) including a start from rest;
* ``delay="pade"``: the paper's Eq. 14 for every wheel behind the front axle,
  ``q̇_r = −(2v/d)·q_r − q̇_f + (2v/d)·q_f``. With ds = v·dt this is the speed-independent
  spatial filter ``(1 − iπnd)/(1 + iπnd)`` (first-order Padé of e^{−i2πnd}), evaluated at
  s(t) (:meth:`ridebands.road.RoadProfile.pade_delayed`).

Inputs are callables of time (for PTIM's Gauss points) and can be sampled on a grid.
Velocities ``q̇ = v(t)·dq/dx(s(t))`` feed the velocity-input models.

:func:`road_system` offers the filtered-noise road of Eq. 2 with the Padé rear wheels as a
python-control system, linear in its state and time-varying through v(t), that
``control.interconnect`` joins to any vehicle model; :func:`road_subsystem` is its
frozen-speed ``StateSpace``.

Examples
--------
>>> import numpy as np
>>> import ridebands as rb
>>> car = rb.HalfCar()
>>> w = rb.wheel_inputs(rb.RoadProfile.iso8608("C", 100.0), rb.ConstantSpeed(20.0), car)
>>> w.displacement(np.array([0.0, 0.1])).shape
(2, 2)
"""

from __future__ import annotations

import math

import control
import numpy as np

from .checks import (
    check_choice,
    check_int,
    check_memory,
    check_positive,
    check_seed,
    old_name,
    renamed,
)
from .errors import ParameterError, ParameterTypeError
from .motion import SpeedProfile
from .road import FilteredNoiseRoad, ISORoad, RoadProfile, as_road, filter_gain
from .vehicles import VehicleParameters, Wheels

__all__ = ["WheelInputs", "SensorNoise", "RandomInputs", "wheel_inputs", "as_wheels",
           "road_subsystem", "road_system", "RoadSystem"]

_MARGIN = 2.2  # m of road kept behind the last wheel's start (as in 0.1)


def as_wheels(wheels, field: str = "wheels") -> Wheels:
    """A :class:`Wheels` from a Wheels, a vehicle (its geometry) or a wheelbase in m
    (a two-axle, one-track vehicle).

    Parameters
    ----------
    wheels : Wheels, vehicle parameters or float
        What to read the geometry from; a float is a wheelbase in m.
    field : str
        Name used in the error message.

    Examples
    --------
    >>> as_wheels(2.5).x
    (0.0, -2.5)
    """
    if isinstance(wheels, Wheels):
        return wheels
    if isinstance(wheels, VehicleParameters):
        return wheels.wheels
    if isinstance(wheels, bool) or not isinstance(wheels, int | float | np.floating):
        raise ParameterTypeError(field, wheels, "a ridebands Wheels, a vehicle, or a "
                                 "wheelbase in m")
    L = check_positive(field, wheels)
    return Wheels(("f", "r"), (0.0, -L), (0.0, 0.0))


class WheelInputs:
    """The road inputs of every wheel of one vehicle on one road profile (one or several
    realisations).

    Parameters
    ----------
    profile : RoadProfile
        The road, defined at least from ``−wheelbase`` to the final distance, with a track at
        the lateral position of every wheel.
    motion : SpeedProfile
        The speed history.
    wheels : Wheels, vehicle or float
        Wheel geometry (a wheelbase in m for a two-axle, one-track vehicle).
    delay : {"exact", "pade"}
        Model of the wheels behind the front axle.
    noise : SensorNoise, optional
        Measurement noise: a system input named ``n_<sensor>`` is fed from it (see
        :meth:`for_inputs`).

    Examples
    --------
    >>> import ridebands as rb
    >>> car = rb.FullCar()
    >>> p = rb.ISORoad("C").profile(60.0, tracks=car.wheels.tracks, x_start=-5.0)
    >>> w = WheelInputs(p, rb.ConstantSpeed(10.0), car)
    >>> w.velocity([0.0, 0.5]).shape
    (4, 2)
    """

    def __init__(self, profile: RoadProfile, motion: SpeedProfile, wheels,
                 delay: str = "exact", *, noise: SensorNoise | None = None):
        if noise is not None and not isinstance(noise, SensorNoise):
            raise ParameterTypeError("noise", noise, "a ridebands.excitation.SensorNoise")
        self.noise = noise
        if not isinstance(profile, RoadProfile):
            raise ParameterTypeError("profile", profile, "a ridebands.RoadProfile")
        if not isinstance(motion, SpeedProfile):
            raise ParameterTypeError("motion", motion, "a ridebands SpeedProfile")
        self.profile = profile
        self.motion = motion
        self.wheels = as_wheels(wheels)
        self.delay = check_choice("delay", delay, ("exact", "pade"))
        self._track = []
        for y in self.wheels.y:
            hits = [j for j, yt in enumerate(profile.tracks) if abs(yt - y) < 1e-9]
            if not hits:
                if profile.n_tracks == 1 and len(set(self.wheels.y)) == 1:
                    hits = [0]  # one-track vehicle on a one-track profile
                else:
                    raise ParameterError("profile.tracks", list(profile.tracks),
                                         f"a track at y = {y:g} m for every wheel (make the "
                                         f"profile with tracks={self.wheels.tracks})")
            self._track.append(hits[0])
        lags = self.wheels.lags
        if delay == "pade":
            self._sources = [(profile if d == 0 else profile.pade_delayed(d), 0.0) for d in lags]
        else:
            self._sources = [(profile, float(d)) for d in lags]

    @property
    def n_runs(self) -> int:
        """Number of realisations of the profile."""
        return self.profile.n_runs

    @property
    def n_realisations(self) -> int:
        """Old name of :attr:`n_runs` (goes in the next release)."""
        old_name("n_realisations", "n_runs")
        return self.n_runs

    @property
    def wheelbase(self) -> float:
        """The wheelbase of the geometry, m."""
        return self.wheels.wheelbase

    def wheel(self, i: int, t) -> np.ndarray:
        """Height q_i(t) (m) under wheel i.

        Parameters
        ----------
        i : int
            Wheel index (order of ``wheels.names``).
        t : array_like
            Times, s.
        """
        prof, d = self._sources[i]
        return prof.height(self.motion.s(t) - d, self._track[i])

    def wheel_velocity(self, i: int, t) -> np.ndarray:
        """Road velocity q̇_i(t) = v·dq/dx (m/s) under wheel i.

        Parameters
        ----------
        i : int
            Wheel index.
        t : array_like
            Times, s.
        """
        prof, d = self._sources[i]
        return self.motion.v(t) * prof.slope(self.motion.s(t) - d, self._track[i])

    def displacement(self, t) -> np.ndarray:
        """Heights of every wheel: shape (n_wheels, len t), or (K, n_wheels, len t).

        Parameters
        ----------
        t : array_like
            Times, s.
        """
        return np.stack([self.wheel(i, t) for i in range(len(self.wheels.names))], axis=-2)

    def velocity(self, t) -> np.ndarray:
        """Road velocities of every wheel, shaped like :meth:`displacement`.

        Parameters
        ----------
        t : array_like
            Times, s.
        """
        return np.stack([self.wheel_velocity(i, t) for i in range(len(self.wheels.names))],
                        axis=-2)

    __call__ = displacement

    def with_noise(self, noise: SensorNoise | None) -> WheelInputs:
        """The same road with measurement noise attached (None: without).

        Parameters
        ----------
        noise : SensorNoise or None
        """
        out = WheelInputs.__new__(WheelInputs)
        out.__dict__.update(self.__dict__)
        if noise is not None and not isinstance(noise, SensorNoise):
            raise ParameterTypeError("noise", noise, "a ridebands.excitation.SensorNoise")
        if noise is not None and noise.n_runs not in (1, self.n_runs):
            raise ParameterError("noise.n_runs", noise.n_runs,
                                 f"1 or {self.n_runs} (the road's)")
        out.noise = noise
        return out

    def for_inputs(self, names):
        """A callable of t giving the signals ``names`` of a system (its road inputs, and its
        noise inputs ``n_<sensor>`` from :attr:`noise`; any other input, such as an actuator
        force, is zero), shaped (len(names), len t) or (K, ·, ·).

        Parameters
        ----------
        names : list of str
            Input names of the system (``sys.input_labels``).
        """
        names = list(names)
        disp = self.wheels.inputs("displacement")
        vel = self.wheels.inputs("velocity")
        wanted = {}
        for i, (d, v) in enumerate(zip(disp, vel, strict=True)):
            wanted[d] = (self.wheel, i)
            wanted[v] = (self.wheel_velocity, i)
        if not any(n in wanted for n in names):
            raise ParameterError("inputs", names, "a system with road inputs "
                                 + ", ".join(disp) + " (or their _dot velocities)")

        noise = self.noise
        if noise is not None:
            for n in names:
                if n.startswith("n_") and n[2:] in noise.asd:
                    wanted[n] = (noise.signal, n[2:])

        def inputs(t):
            t = np.asarray(t, dtype=float)
            shape = (self.n_runs,) if self.n_runs > 1 else ()
            rows = [np.broadcast_to(wanted[n][0](wanted[n][1], t), shape + t.shape)
                    if n in wanted else np.zeros(shape + t.shape) for n in names]
            return np.stack(rows, axis=-2)

        return inputs

    def sample(self, t, kind: str = "displacement") -> np.ndarray:
        """Samples on a time grid.

        Parameters
        ----------
        t : array_like
            Times, s.
        kind : {"displacement", "velocity"}
        """
        check_choice("kind", kind, ("displacement", "velocity"))
        return self.displacement(t) if kind == "displacement" else self.velocity(t)

    def __repr__(self):
        return (f"WheelInputs({self.profile!r}, {self.motion!r}, wheels={self.wheels.names}, "
                f"delay={self.delay!r})")


class SensorNoise:
    """White measurement noise of given amplitude spectral densities, one seeded realisation
    (or several) on a time grid, linearly interpolated between its samples.

    Each channel is i.i.d. Gaussian samples at rate ``fs`` with variance a²·fs/2, a the
    one-sided amplitude spectral density (units/√Hz), the first sample 0 (the noise starts
    at ``t0``, as :func:`ridebands.stochastic.noise_variance` assumes); linearly
    interpolated, its one-sided
    PSD is a²·sinc⁴(f/fs) — a² within 1 % below fs/8 (the vehicle's band at the rates
    ``simulate`` accepts), and finite in variance as a real sensor's band-limited noise is.

    Parameters
    ----------
    asd : dict
        Sensor name → one-sided amplitude spectral density (units/√Hz, > 0).
    t_end : float
        Last time covered, s (from ``t0``).
    fs : float
        Sampling rate of the noise, Hz.
    seed : int
        Seed (independent of the road's: the study derives it from the scenario's).
    n_runs : int
    t0 : float
        First time, s.

    Examples
    --------
    >>> import numpy as np
    >>> n = SensorNoise({"acc_f": 0.01}, 200.0, 1000.0, seed=1)
    >>> x = n.signal("acc_f", np.arange(0, 200.0, 1e-3))
    >>> bool(abs(np.var(x) / (0.01**2 * 1000.0 / 2) - 1) < 0.02)   # a²·fs/2
    True
    """

    @renamed(n_realisations="n_runs")
    def __init__(self, asd: dict, t_end: float, fs: float, *, seed: int = 0,
                 n_runs: int = 1, t0: float = 0.0):
        if not isinstance(asd, dict) or not asd:
            raise ParameterTypeError("asd", asd, "a dict of sensor name → noise density")
        self.asd = {str(k): check_positive(f"asd.{k}", v) for k, v in asd.items()}
        self.fs = check_positive("fs", fs)
        self.t0 = float(t0)
        t_end = check_positive("t_end", t_end)
        self.seed = check_seed("seed", seed)
        self.n_runs = check_int("n_runs", n_runs, minimum=1)
        n = int(math.ceil((t_end - self.t0) * self.fs)) + 2
        check_memory("SensorNoise", 8.0 * n * len(self.asd) * self.n_runs,
                      "a shorter duration or fewer realisations")
        rng = np.random.default_rng([self.seed, 0x5E75])
        self._samples = {}
        for name in sorted(self.asd):
            z = rng.standard_normal((self.n_runs, n))
            z[:, 0] = 0.0  # the noise starts from zero at t0 (a start at equilibrium is the
            # road's; a constant noise sample there would be taken for a sensor offset)
            self._samples[name] = z * self.asd[name] * math.sqrt(self.fs / 2.0)
        self._t = self.t0 + np.arange(n) / self.fs

    def signal(self, name: str, t) -> np.ndarray:
        """The noise of sensor ``name`` at times ``t``: shaped like t (one realisation) or
        (K, len t).

        Parameters
        ----------
        name : str
        t : array_like
            Times, s, inside the grid.
        """
        if name not in self._samples:
            raise ParameterError("name", name, "one of " + ", ".join(self._samples))
        t = np.asarray(t, dtype=float)
        if t.size and (t.min() < self._t[0] - 1e-12 or t.max() > self._t[-1] + 1e-12):
            raise ParameterError("t", f"{t.min():g} … {t.max():g} s",
                                 f"times within {self._t[0]:g} … {self._t[-1]:g} s")
        z = self._samples[name]
        rows = [np.interp(t.ravel(), self._t, zk).reshape(t.shape) for zk in z]
        return rows[0] if self.n_runs == 1 else np.stack(rows)

    @property
    def n_realisations(self) -> int:
        """Old name of ``n_runs`` (goes in the next release)."""
        old_name("n_realisations", "n_runs")
        return self.n_runs

    def __repr__(self):
        return (f"SensorNoise({self.asd}, fs={self.fs:g}, seed={self.seed}, "
                f"n_runs={self.n_runs})")


def wheel_inputs(profile: RoadProfile, motion: SpeedProfile, wheels,
                 delay: str = "exact") -> WheelInputs:
    """The wheel inputs of a vehicle on a profile; see :class:`WheelInputs`.

    Parameters
    ----------
    profile : RoadProfile
    motion : SpeedProfile
    wheels : Wheels, vehicle or float
    delay : {"exact", "pade"}

    Examples
    --------
    >>> import ridebands as rb
    >>> w = wheel_inputs(rb.RoadProfile.iso8608("C", 50.0), rb.ConstantSpeed(10.0), 2.8)
    >>> w.wheels.names
    ('f', 'r')
    """
    return WheelInputs(profile, motion, wheels, delay)


class RandomInputs:
    """Random ISO 8608 road inputs of a vehicle: realisations made on demand, in chunks.

    Realisation j uses ``numpy.random.default_rng([seed, j])`` (see
    :meth:`ridebands.road.ISORoad.profile`), so an ensemble does not depend on how it is
    chunked.

    Parameters
    ----------
    road : str or ISORoad
        The road (a class letter means ``ISORoad(letter)``).
    motion : SpeedProfile
    wheels : Wheels, vehicle or float
    delay : {"exact", "pade"}
    seed : int

    Examples
    --------
    >>> import ridebands as rb
    >>> r = RandomInputs("C", rb.ConstantSpeed(20.0), rb.HalfCar(), seed=3)
    >>> r.realise(2.0, n_runs=4).n_runs
    4
    """

    def __init__(self, road, motion: SpeedProfile, wheels, *, delay: str = "exact",
                 seed: int = 0):
        self.road = as_road(road)
        if not isinstance(self.road, ISORoad):
            raise ParameterTypeError("road", road, "an ISO 8608 road (a class letter or an "
                                     "ISORoad): profiles of the filtered-noise road are "
                                     "not harmonic sums")
        if not isinstance(motion, SpeedProfile):
            raise ParameterTypeError("motion", motion, "a ridebands SpeedProfile")
        self.motion = motion
        self.wheels = as_wheels(wheels)
        self.delay = check_choice("delay", delay, ("exact", "pade"))
        self.seed = check_seed("seed", seed)

    @renamed(n_realisations="n_runs")
    def profile(self, t_end: float, *, n_runs: int = 1, first: int = 0,
                ahead: float = 0.0) -> RoadProfile:
        """Profiles long enough for every wheel up to ``t_end``.

        Parameters
        ----------
        t_end : float
            Last time, s.
        n_runs : int
        first : int
            Index of the first realisation.
        ahead : float
            Road needed beyond the front wheel at ``t_end`` (a look-ahead sensor), m. Up to
            1 m the profile is the same; beyond, it is longer, and so (its harmonics being
            those of its length) another realisation of the same road.
        """
        ahead = check_positive("ahead", ahead, allow_zero=True)
        x_end = float(self.motion.s(check_positive("t_end", t_end))) + max(1.0, ahead + 0.5)
        return self.road.profile(x_end, seed=self.seed, x_start=-(self.wheels.wheelbase + _MARGIN),
                                 tracks=self.wheels.tracks, n_runs=n_runs,
                                 first=first)

    @renamed(n_realisations="n_runs")
    def realise(self, t_end: float, *, n_runs: int = 1, first: int = 0) -> WheelInputs:
        """Wheel inputs of realisations first … first + K − 1 up to ``t_end`` (s).

        Parameters
        ----------
        t_end : float
        n_runs : int
        first : int
        """
        prof = self.profile(t_end, n_runs=check_int("n_runs", n_runs,
                                                             minimum=1), first=first)
        return WheelInputs(prof, self.motion, self.wheels, self.delay)

    def __repr__(self):
        return (f"RandomInputs({self.road.road_class!r}, {self.motion!r}, "
                f"wheels={self.wheels.names}, delay={self.delay!r}, seed={self.seed})")


# -- the filtered-noise road (Eq. 2) with Padé rear wheels (Eq. 14) as a system -----------------

def _road_matrices(v, road: FilteredNoiseRoad, wheels: Wheels):
    """A(v), B(v) of the road state q (one per wheel) driven by one white noise per track."""
    v = np.asarray(v, dtype=float)
    nw = len(wheels.names)
    tracks = wheels.tracks
    tix = wheels.track_index
    lags = wheels.lags
    alpha = 2 * np.pi * road.n_c * v
    K = filter_gain(v, road.road_class, road.gain)
    F = road.factor(np.zeros(1), tracks)[0]  # (T, T) noise mixing of the tracks
    A = np.zeros(v.shape + (nw, nw))
    B = np.zeros(v.shape + (nw, len(tracks)))
    lead = {}
    for i in range(nw):
        if lags[i] == 0 and tix[i] not in lead:
            lead[tix[i]] = i
    for j in range(len(tracks)):
        if j not in lead:
            raise ParameterError("wheels", f"a track at y = {tracks[j]:g} m without a front "
                                 "wheel", "every wheel behind a front wheel on its track (Eq. "
                                 "14 delays the front wheel's road; equal front and rear "
                                 "tracks)")
    for i in range(nw):
        f = lead[tix[i]]
        if i == f:  # Eq. 2: q̇ = −α·q + K·w
            A[..., i, i] = -alpha
            B[..., i, :] = K[..., None] * F[tix[i]]
        else:  # Eq. 14 with L = d_i: q̇_r = −(2v/d)q_r − q̇_f + (2v/d)q_f
            r = 2 * v / lags[i]
            A[..., i, i] = -r
            A[..., i, f] = alpha + r
            B[..., i, :] = -K[..., None] * F[tix[i]]
    return A, B


def road_subsystem(v: float, road="C", wheels=2.8) -> control.StateSpace:
    """Eq. 2 at every front wheel and Eq. 14 (Padé) behind it, at a frozen speed, as one
    StateSpace.

    States and outputs ``q_<wheel>`` (m); inputs one unit-intensity white noise per track,
    ``w`` (one track) or ``w_1, w_2`` (left, right; mixed by the road's constant
    correlation). For a half car: q̇_f = −α·q_f + K·w, q̇_r = −(2v/L)·q_r − q̇_f + (2v/L)·q_f,
    α = 2π·n_c·v.

    Parameters
    ----------
    v : float
        Speed, m/s (>= 0).
    road : str or FilteredNoiseRoad
        A class letter means ``FilteredNoiseRoad(letter)``.
    wheels : Wheels, vehicle or float
        Geometry (default a 2.8 m wheelbase).

    Examples
    --------
    >>> sub = road_subsystem(20.0, "C", 2.8)
    >>> sub.state_labels, sub.input_labels
    (['q_f', 'q_r'], ['w'])
    """
    v = check_positive("v", v, allow_zero=True)
    road = _filtered(road)
    wheels = as_wheels(wheels)
    A, B = _road_matrices(np.array(v), road, wheels)
    names = wheels.inputs("displacement")
    w_names = _noise_names(wheels)
    return control.ss(A, B, np.eye(len(names)), np.zeros((len(names), len(w_names))),
                      states=names, inputs=w_names, outputs=names, name="road")


def _noise_names(wheels: Wheels) -> list[str]:
    T = len(wheels.tracks)
    return ["w"] if T == 1 else [f"w_{j + 1}" for j in range(T)]


def _filtered(road) -> FilteredNoiseRoad:
    if isinstance(road, str):
        return FilteredNoiseRoad(road)
    if isinstance(road, FilteredNoiseRoad):
        return road
    raise ParameterTypeError("road", road, "a class letter or a FilteredNoiseRoad (the "
                             "road of Eq. 2 has a finite shaping filter; ISO 8608's power "
                             "law does not)")


class RoadSystem(control.NonlinearIOSystem):
    """The road of Eq. 2 + Eq. 14 on a speed history as a python-control I/O system: linear
    in its state, time-varying through v(t). Made by :func:`road_system`.

    ``matrices(t)`` gives A(t), B(t), C(t), D(t) (arrays with a leading time axis), which is
    what ridebands' PTIM path integrates; ``control.input_output_response`` integrates the same
    system through its update and output functions.

    Parameters
    ----------
    motion : SpeedProfile
    road : FilteredNoiseRoad
    wheels : Wheels
    output : {"displacement", "velocity"}

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> road = road_system(rb.ConstantAcceleration(2.0, 5.0), "C", wheels=2.8)
    >>> A, B, C, D = road.matrices(np.array([0.0, 1.0]))
    >>> A.shape, round(float(A[1, 0, 0]), 4)   # −2π·n_c·v at 7 m/s
    ((2, 2, 2), -0.4398)
    """

    def __init__(self, motion: SpeedProfile, road: FilteredNoiseRoad, wheels: Wheels,
                 output: str):
        self.motion, self.road, self.road_wheels = motion, road, wheels
        self.output = check_choice("output", output, ("displacement", "velocity"))
        states = wheels.inputs("displacement")
        outputs = wheels.inputs(output)
        inputs = _noise_names(wheels)

        def update(t, x, u, params):
            A, B, _, _ = self.matrices(np.array(t))
            return A @ np.asarray(x) + B @ np.atleast_1d(u)

        def out(t, x, u, params):
            _, _, C, D = self.matrices(np.array(t))
            return C @ np.asarray(x) + D @ np.atleast_1d(u)

        super().__init__(update, out, inputs=inputs, outputs=outputs, states=states,
                         name="road", dt=0)

    def matrices(self, t):
        """A(t), B(t), C(t), D(t) at times t (s): leading axes like t.

        Parameters
        ----------
        t : array_like
            Times, s.
        """
        v = self.motion.v(t)
        A, B = _road_matrices(v, self.road, self.road_wheels)
        n = A.shape[-1]
        if self.output == "displacement":
            C = np.broadcast_to(np.eye(n), A.shape).copy()
            D = np.zeros(B.shape)
        else:  # q̇ = A q + B w
            C, D = A.copy(), B.copy()
        return A, B, C, D


def road_system(motion: SpeedProfile, road="C", *, wheels=2.8,
                output: str = "displacement") -> RoadSystem:
    """The filtered-noise road (Eq. 2) with Padé rear wheels (Eq. 14) on a speed history, as
    a python-control system (white-noise inputs, outputs the wheel inputs of a vehicle).

    Join it to a vehicle with ``control.interconnect`` (its output names are the vehicle's
    road inputs) and simulate with ``control.input_output_response``, or with
    :func:`ridebands.simulate`, which integrates the same interconnection by PTIM (LTV).

    Parameters
    ----------
    motion : SpeedProfile
    road : str or FilteredNoiseRoad
        A class letter means ``FilteredNoiseRoad(letter)``.
    wheels : Wheels, vehicle or float
        Geometry of the vehicle it drives.
    output : {"displacement", "velocity"}
        Outputs ``q_f, q_r …`` or ``q_f_dot, q_r_dot …``.

    Returns
    -------
    RoadSystem
        A ``control.NonlinearIOSystem``.

    Examples
    --------
    >>> import control
    >>> import ridebands as rb
    >>> car = rb.HalfCar()
    >>> road = road_system(rb.ConstantAcceleration(2.0, 5.0), "C", wheels=car)
    >>> ic = control.interconnect([road, rb.half_car_model(car)], inputs=["w"],
    ...                           outputs=["z_c_ddot"], check_unused=False)
    >>> ic.nstates
    10
    """
    if not isinstance(motion, SpeedProfile):
        raise ParameterTypeError("motion", motion, "a ridebands SpeedProfile")
    return RoadSystem(motion, _filtered(road), as_wheels(wheels), output)

