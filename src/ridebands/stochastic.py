"""Non-stationary statistics of the response (layer 5): pseudo-excitation (PEM), covariance
propagation and Monte Carlo (docs/reference.md §4; paper Fig. 9). One argument order throughout:
``(sys, road, motion, timepts, *, options)``.

* :func:`pem` — for each spatial frequency n and each column c of the tracks' coherence
  factor L(n) (one column for one track), every wheel i of track j(i), d_i behind the front
  axle, is driven by the deterministic pseudo-input
  ``q̃_i = sqrt(G(n))·L_{j(i),c}(n)·r_i(n)·e^{i2πn·s(t)}`` with r_i = e^{−i2πn·d_i} (exact delay)
  or the Padé factor (1 − iπnd_i)/(1 + iπnd_i) (Eq. 14), and
  ``E[y²(t)] = ∫ Σ_c |ỹ_c(n, t)|² dn``. ``|ỹ|²`` read at f = n·v(t) is the evolutionary PSD.
* :func:`covariance` — the filtered-white-noise road (Eq. 2) with Padé rear wheels (Eq. 14)
  as a road subsystem interconnected with the vehicle, and ``P_{k+1} = Φ·P_k·Φᵀ + Q_d`` with
  Φ, Q_d from Van Loan's block exponential per step.
* :func:`monte_carlo` — the ensemble RMS of simulated realisations with χ² confidence bands.

**The start.** Every method starts in the *steady state of the speed at the first time*:
the pseudo-responses in their steady harmonic state at v(t0), with the phase e^{i2πn·s(t0)}
of where the car stands; covariance in the stationary state at v(t0); Monte Carlo from rest
on its road (v(t0) = 0) — so at constant speed every method gives the stationary RMS from any
t0, and a start from rest has no spurious transient. Under acceleration from v(t0) > 0 this
is an *assumption* (the car drove at v(t0) before t0), not the state of one particular speed
history; past the slowest mode's decay (a few seconds) it is forgotten. From rest (v0 = 0)
the start is exact: the car stands on the road.

Integration of the pseudo-excitation (PTIM-GL3, product form, per mode,
:func:`harmonic_modal_response`): with A = VΛV⁻¹ each modal coordinate obeys
ż = λz + β·m(t)·e^{iθ(t)}, θ = 2πn·s(t). Over a step the phase is split into its secant part
ω̄·τ, integrated exactly against e^{λ(Δt−τ)}, and a smooth remainder
g(τ) = m·e^{i(θ − θ_k − ω̄τ)} read at the three Gauss points and integrated exactly through its
quadratic interpolant (φ-functions). The homogeneous part is exact, so the step is limited only
by how fast the speed changes (remainder phase ≤ 2πn·abs(a)·Δt²/8), not by the oscillation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import control
import numpy as np
import scipy.optimize
import scipy.stats

from . import ptim
from .checks import (
    check_choice,
    check_finite_array,
    check_int,
    check_memory,
    check_positive,
    check_real,
)
from .errors import ParameterError, ParameterTypeError, SimulationError
from .excitation import RandomInputs, road_subsystem
from .motion import SpeedProfile
from .response import frequency_response
from .road import FilteredNoiseRoad, as_road
from .vehicles import Wheels, wheels_of

__all__ = [
    "RMSResult",
    "EvolutionarySpectrum",
    "noise_variance",
    "frequency_grid",
    "harmonic_modal_response",
    "pem",
    "stationary_rms",
    "stationary_psd",
    "covariance",
    "monte_carlo",
    "weighted_system",
    "weighted_rms",
    "comfort_value",
    "chi2_band",
]

Delay = Literal["exact", "pade"]


# -- results ------------------------------------------------------------------------------------

@dataclass
class EvolutionarySpectrum:
    """Evolutionary spectrum of the outputs from PEM.

    ``density[name][i, k]`` is Σ_c abs(ỹ_c(n_i, t_k))²: the contribution to E[y²(t_k)] per unit
    spatial frequency (units of y² per cycle/m). :meth:`psd` maps it to temporal frequency.

    Attributes
    ----------
    n, weights : ndarray
        Spatial frequencies (cycles/m) and quadrature weights.
    t, speed : ndarray
        Times (s) and speeds (m/s).
    density : dict
        Output name → (len n, len t) array.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> r = pem(rb.half_car_model(), "C", rb.ConstantSpeed(20.0), np.linspace(0, 1, 11),
    ...         outputs=["z_c_ddot"])
    >>> S = r.epsd.psd("z_c_ddot", np.arange(0.1, 30.0, 0.01))
    >>> bool(abs(np.trapezoid(S[:, -1], dx=0.01) / r.rms["z_c_ddot"][-1] ** 2 - 1) < 0.01)
    True
    """

    n: np.ndarray
    weights: np.ndarray
    t: np.ndarray
    speed: np.ndarray
    density: dict

    def variance(self, name: str) -> np.ndarray:
        """E[y²(t)] = ∫ abs(ỹ)² dn (the quadrature used by :func:`pem`).

        Parameters
        ----------
        name : str
            Output name.
        """
        return self.weights @ self._get(name)

    def _get(self, name):
        if name not in self.density:
            raise ParameterError("output", name, "an output of the spectrum: "
                                 + ", ".join(self.density))
        return self.density[name]

    def psd(self, name: str, f) -> np.ndarray:
        """One-sided evolutionary PSD S_y(f, t) = abs(ỹ(f/v, t))²/v(t) on a frequency grid.

        Parameters
        ----------
        name : str
            Output name.
        f : array_like
            Frequencies, Hz.

        Returns
        -------
        ndarray (len f, len t)
            Zero where v = 0 (all power then sits at f = 0) and where f/v lies outside the
            spatial band.
        """
        f = np.asarray(f, dtype=float)
        dens = self._get(name)
        out = np.zeros((f.size, self.t.size))
        logn = np.log(self.n)
        for k, v in enumerate(self.speed):
            if v > 0:  # interpolate in log n, where the grid is (nearly) uniform
                nk = f / v
                inside = (nk >= self.n[0]) & (nk <= self.n[-1])
                out[inside, k] = np.interp(np.log(nk[inside]), logn, dens[:, k]) / v
        return out


@dataclass
class RMSResult:
    """Time-varying RMS of named outputs.

    Attributes
    ----------
    t, speed : ndarray
        Times (s) and speed (m/s).
    rms : dict
        Output name → RMS(t).
    method : str
        "pem", "covariance" or "montecarlo".
    delay : str
        Rear-wheel model.
    lower, upper : dict
        Confidence band of the RMS (Monte Carlo only).
    epsd : EvolutionarySpectrum, optional
        PEM only.
    info : dict
        Method details (grid, convergence estimate, runs, confidence …).

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> r = pem(rb.quarter_car_model(), "B", rb.ConstantSpeed(20.0), np.linspace(0, 1, 5))
    >>> sorted(r.to_dict()["rms"])
    ['defl', 'tire', 'z_s_ddot']
    """

    t: np.ndarray
    speed: np.ndarray
    rms: dict
    method: str
    delay: str
    lower: dict = field(default_factory=dict)
    upper: dict = field(default_factory=dict)
    epsd: EvolutionarySpectrum | None = None
    info: dict = field(default_factory=dict)

    def to_dict(self, max_points: int = 200) -> dict:
        """JSON-ready: the RMS on at most ``max_points`` evenly chosen time points.

        Parameters
        ----------
        max_points : int
        """
        idx = np.unique(np.linspace(0, self.t.size - 1, min(max_points, self.t.size))
                        .round().astype(int))
        d = {"method": self.method, "delay": self.delay, "t": self.t[idx].tolist(),
             "speed": self.speed[idx].tolist(),
             "rms": {k: v[idx].tolist() for k, v in self.rms.items()}}
        if self.lower:
            d["lower"] = {k: v[idx].tolist() for k, v in self.lower.items()}
            d["upper"] = {k: v[idx].tolist() for k, v in self.upper.items()}
        return d

    def plot(self, outputs=None, x: str = "time", ax=None):
        """RMS against time or speed (one panel per output), with the band if any
        (:func:`ridebands.plotting.plot_rms`).

        Parameters
        ----------
        outputs : list of str, optional
        x : {"time", "speed"}
        ax : sequence of matplotlib Axes, optional

        Returns
        -------
        list of matplotlib Axes
        """
        from .plotting import plot_rms

        check_choice("x", x, ("time", "speed"))
        names = list(self.rms) if outputs is None else list(outputs)
        return list(plot_rms({f"{self.method} ({self.delay})": self}, names, x=x, ax=ax)[1])


# -- the spatial frequency grid -------------------------------------------------------------

def _grid_steps(n_lo: float, n_hi: float, kappa: float, h_max: float) -> float:
    """Number of steps of the grid with spacing min(κ·n, h_max) over [n_lo, n_hi]."""
    n_c = min(h_max / kappa, n_hi)
    return math.log(max(n_c, n_lo) / n_lo) / kappa + max(n_hi - n_c, 0.0) / h_max


def frequency_grid(n_lo: float, n_hi: float, n_freq: int, h_max: float = math.inf):
    """Spatial frequencies (cycles/m) and Simpson weights for ∫ · dn over [n_lo, n_hi].

    Spacing h(n) = min(κ·n, h_max): logarithmic (relative step κ) where the modes need it,
    capped at ``h_max`` where the wheelbase ripple of period 1/L must be resolved. κ is chosen
    so that the grid has ``n_freq`` points (odd; Simpson's rule in the mapped variable
    u = ∫ dn/h).

    Parameters
    ----------
    n_lo, n_hi : float
        Band, cycles/m.
    n_freq : int
        Number of points (made odd).
    h_max : float
        Largest spacing, cycles/m.

    Returns
    -------
    n, weights : ndarray
    kappa : float
        The relative step achieved.

    Examples
    --------
    >>> n, w, kappa = frequency_grid(0.011, 11.0, 401)
    >>> round(float(w.sum()), 6)   # the band's width
    10.989
    """
    n_freq = check_int("n_freq", n_freq, minimum=5)
    n_lo, n_hi = check_positive("n_lo", n_lo), check_positive("n_hi", n_hi)
    if not n_hi > n_lo:
        raise ParameterError("n_hi", n_hi, f"a frequency above n_lo = {n_lo:g} cycles/m")
    h_max = check_positive("h_max", h_max, allow_inf=True)
    n_freq = n_freq | 1  # odd for Simpson
    steps = n_freq - 1
    kappa_max = 2.0
    if _grid_steps(n_lo, n_hi, kappa_max, h_max) > steps:
        need = math.ceil(_grid_steps(n_lo, n_hi, kappa_max, h_max)) + 1
        raise ParameterError("n_freq", n_freq, f">= {need | 1} to keep the spacing <= "
                             f"{h_max:.4g} cycles/m over {n_lo:g}-{n_hi:g} cycles/m")
    kappa = scipy.optimize.brentq(lambda k: _grid_steps(n_lo, n_hi, k, h_max) - steps,
                                  1e-7, kappa_max, xtol=1e-14)
    n_c = min(h_max / kappa, n_hi)
    u_c = math.log(max(n_c, n_lo) / n_lo) / kappa
    u = np.linspace(0.0, _grid_steps(n_lo, n_hi, kappa, h_max), n_freq)
    with np.errstate(invalid="ignore"):  # the linear branch is unused when h_max = inf
        n = np.where(u <= u_c, n_lo * np.exp(kappa * u), n_c + (u - u_c) * h_max)
    h = np.minimum(kappa * n, h_max)  # dn/du
    du = u[1] - u[0]
    simpson = np.ones(n_freq)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    return n, simpson * du / 3.0 * h, kappa


def _required_kappa(A) -> float:
    """Four points per modal half-power bandwidth (2ζ in log frequency)."""
    lam = np.linalg.eigvals(np.asarray(A))
    scale = max(float(np.max(np.abs(lam), initial=0.0)), 1e-300)
    lam = lam[np.abs(lam) > 1e-9 * scale]
    zeta = np.clip(-lam.real / np.abs(lam), 0.01, 1.0)
    return float(np.min(zeta)) / 2.0


# -- φ-functions --------------------------------------------------------------------------------

def _phi3_series(z):
    """φ_3 by its series Σ_{m≤11} z^m/(m + 3)! (Horner) for abs(z) < 0.2: the first term
    left out is below 0.2¹²/15! = 3e-21, 2e-20 of φ_3 ≈ 1/6."""
    acc = np.full(z.shape, 1.0 / math.factorial(14), dtype=complex)
    for m in range(10, -1, -1):
        acc = acc * z + 1.0 / math.factorial(m + 3)
    return acc


def _step_integral(z, ez, c0, c1, c2x2):
    """∫_0^1 e^{z(1−σ)}(c0 + c1σ + c2σ²)dσ = c0φ1 + c1φ2 + 2c2φ3 for complex z and
    coefficients that broadcast against it, ``ez`` = e^z. Overwrites z and ez (the kernel's
    block temporaries: no allocation beyond the result).

    abs(z) >= 0.2: with r = 1/z, φ2 = (φ1 − 1)·r, φ3 = (φ2 − 1/2)·r and e = φ1 − 1 =
    (e^z − 1)·r − 1, the sum is c0 + e·(c0 + r·(c1 + 2c2·r)) − c2·r, eleven in-place
    operations (it loses at most about three digits to cancellation at abs(z) = 0.2, as the
    closed form (e^z − 1 − z − z²/2)/z³ of φ3 would); below, φ3 by its series, φ2 = 1/2 + zφ3
    and φ1 = 1 + zφ2 (no cancellation).
    """
    small = np.abs(z) < 0.2
    zs = z[small] if small.any() else None
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        r = np.reciprocal(z, out=z)
        e = np.subtract(ez, 1.0, out=ez)
        e *= r
        e -= 1.0  # φ1 − 1
        out = np.multiply(c2x2, r)
        out += c1
        out *= r
        out += c0  # c0 + r·(c1 + 2c2·r)
        out *= e
        r *= 0.5 * c2x2
        out -= r
        out += c0
    if zs is not None:
        p3 = _phi3_series(zs)
        p2 = 0.5 + zs * p3
        p1 = 1.0 + zs * p2
        shape = out.shape
        out[small] = (np.broadcast_to(c0, shape)[small] * p1
                      + np.broadcast_to(c1, shape)[small] * p2
                      + np.broadcast_to(c2x2, shape)[small] * p3)
    return out


# -- the pseudo-excitation method ---------------------------------------------------------------

def _check_times(motion, timepts):
    if not isinstance(motion, SpeedProfile):
        raise ParameterTypeError("motion", motion, "a ridebands SpeedProfile")
    t = check_finite_array("timepts", timepts)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or t[0] < 0:
        raise SimulationError("timepts", "grid", "increasing times >= 0 s, at least two")
    if float(motion.s(t[-1]) - motion.s(t[0])) <= 0:
        raise ParameterError("motion", repr(motion), "a speed history that moves within "
                             "the times asked for")
    return t


def _output_rows(sys, outputs):
    labels = list(sys.output_labels)
    names = labels if outputs is None else list(outputs)
    for name in names:
        if name not in labels:
            raise ParameterError("outputs", name, "outputs of the system: " + ", ".join(labels))
    return names, [labels.index(n) for n in names]


def _road_columns(sys, wheels: Wheels):
    """Input columns of the wheels and the kind of road input the system takes."""
    names = list(sys.input_labels)
    for kind in ("displacement", "velocity"):
        want = wheels.inputs(kind)
        if all(w in names for w in want):
            return [names.index(w) for w in want], kind
    raise ParameterError("sys.inputs", names, "a system with the road inputs "
                         + ", ".join(wheels.inputs("displacement")) + " (or their _dot "
                         "velocities)")


def _rear_factor(n, d, delay):
    if d == 0:
        return np.ones_like(n, dtype=complex)
    if delay == "exact":
        return np.exp(-2j * np.pi * n * d)
    return (1 - 1j * np.pi * n * d) / (1 + 1j * np.pi * n * d)


def _directions(B, D, cols, kind, road, wheels, n, delay):
    """Input and feedthrough directions (Cc, N, n) and (Cc, N, p) per coherence column."""
    L = road.factor(n, wheels.tracks)  # (N, T, T)
    amp = np.sqrt(road.psd(n))
    tix = wheels.track_index
    fac = [_rear_factor(n, d, delay) for d in wheels.lags]
    T = L.shape[-1]
    bdir = np.zeros((T, n.size, B.shape[0]), dtype=complex)
    ddir = np.zeros((T, n.size, D.shape[0]), dtype=complex)
    for c in range(T):
        for i, col in enumerate(cols):
            w = amp * L[:, tix[i], c] * fac[i]
            bdir[c] += w[:, None] * B[:, col][None, :]
            ddir[c] += w[:, None] * D[:, col][None, :]
    if kind == "velocity":  # q̇ = i2πn·v·q: the factor i2πn here, v(t) in the modulation
        bdir *= (2j * np.pi * n)[None, :, None]
        ddir *= (2j * np.pi * n)[None, :, None]
    return bdir, ddir


def harmonic_modal_response(lam, beta, n, motion: SpeedProfile, timepts, *,
                            velocity: bool = False) -> np.ndarray:
    """Modal responses to the harmonic inputs β_j·m(t)·e^{i2πn·s(t)} by the exact-phase GL3
    integrator (module docstring), started in their steady state at v(t0).

    Each modal coordinate obeys ż_j = λ_j·z_j + β_{j,n}·m(t)·e^{i2πn·s(t)} with m = v(t) for a
    road-velocity input (``velocity=True``) and m = 1 for a height input. The start is the
    frozen-speed steady state z_j(t0) = m(t0)·β/(i2πn·v(t0) − λ_j)·e^{i2πn·s(t0)} (for λ = 0
    in velocity form its v → 0 limit β/(i2πn)).

    Parameters
    ----------
    lam : ndarray (J,)
        Eigenvalues, 1/s.
    beta : ndarray (N, J) or None
        Modal input of every frequency; None: unit inputs (the response is linear in β, so
        one unit response serves every input direction: z = β·h).
    n : ndarray (N,)
        Spatial frequencies, cycles/m.
    motion : SpeedProfile
    timepts : array_like (K + 1,)
        Increasing times, s (uneven steps allowed).
    velocity : bool
        Road-velocity input (m = v(t)).

    Returns
    -------
    ndarray (J, K + 1, N), complex

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> lam = np.array([-1.0 + 5.0j]); beta = np.array([[1.0 + 0j]]); n = np.array([0.1])
    >>> z = harmonic_modal_response(lam, beta, n, rb.ConstantSpeed(10.0), [0.0, 0.5, 1.0])
    >>> w = 2 * np.pi * 0.1 * 10.0
    >>> steady = 1 / (1j * w - lam[0]) * np.exp(1j * w * 1.0)
    >>> bool(abs(z[0, -1, 0] - steady) < 1e-12)
    True
    """
    lam = np.asarray(lam, dtype=complex)
    n = np.asarray(n, dtype=float)
    beta = None if beta is None else np.asarray(beta, dtype=complex)
    t = np.asarray(timepts, dtype=float)
    z = np.empty((lam.size, t.size, n.size), dtype=complex)
    for k, zb in _modal_blocks(lam, n, motion, t, velocity):
        zb = zb.transpose(1, 0, 2)  # (J, b, N)
        z[:, k:k + zb.shape[1]] = zb if beta is None else zb * beta.T[:, None, :]
    return z


def _modal_blocks(lam, n, motion: SpeedProfile, t, velocity: bool, size: float = 1e5):
    """The unit modal responses h (β = 1) of :func:`harmonic_modal_response` a block of times
    at a time: yields (k, h[k:k + b]) with the block laid out (b, J, N), about ``size``
    elements (cache-sized; the consumer projects each block onto its outputs while it is
    in cache, so the whole (J, K + 1, N) response is never stored)."""
    J, N, K = lam.size, n.size, t.size - 1
    dts = np.diff(t)
    # distance along the step at the Gauss points, and its deviation from the secant
    tg = t[:-1, None] + 0.5 * dts[:, None] * (1.0 + ptim.GL3_NODES)[None, :]  # (K, 3)
    s = motion.s(t)
    sg = motion.s(tg)
    sig = 0.5 * (1.0 + ptim.GL3_NODES)
    ds = s[1:] - s[:-1]
    dev = sg - s[:-1, None] - sig[None, :] * ds[:, None]  # (K, 3)
    mod = motion.v(tg) if velocity else np.ones_like(tg)
    Vand = np.linalg.inv(np.vander(sig, 3, increasing=True))  # samples -> σ^j coefficients
    v0 = float(motion.v(t[0]))
    den = 1j * 2 * np.pi * n[:, None] * v0 - lam[None, :]  # (N, J)
    with np.errstate(divide="ignore", invalid="ignore"):
        start = (v0 if velocity else 1.0) / den
    if velocity:  # λ = 0: the v → 0 limit of v·β/(i2πnv)
        zero = np.abs(lam) <= 1e-9 * max(float(np.max(np.abs(lam), initial=0.0)), 1e-300)
        start[:, zero] = 1.0 / (2j * np.pi * n[:, None])
    prev = start.T * np.exp(2j * np.pi * n * s[0])[None, :]  # (J, N)
    yield 0, prev[None]
    # z_{k+1} = a_j·z_k + p_k, a_j = e^{λ_j·Δt_k}
    a = np.exp(dts[:, None] * lam[None, :])  # (K, J)
    block = max(1, int(size // (N * J)))
    for k0 in range(0, K, block):
        k1 = min(K, k0 + block)
        dt = dts[k0:k1, None]  # (b, 1)
        wdt = ds[k0:k1, None] * (2 * np.pi * n[None, :])  # (b, N) secant frequency × Δt
        zz = (dt * lam[None, :])[:, :, None] - 1j * wdt[:, None, :]  # (b, J, N)
        # e^{zz} = e^{λ·Δt}·e^{−i·w̄·Δt}: the phase factor shared by every mode
        ez = a[k0:k1, :, None] * np.exp(-1j * wdt)[:, None, :]
        g = mod[k0:k1, None, :] * np.exp(2j * np.pi * n[None, :, None] * dev[k0:k1, None, :])
        c0, c1, c2 = (x[:, None, :] for x in np.einsum("ji,bni->jbn", Vand, g))
        zb = _step_integral(zz, ez, c0, c1, 2.0 * c2)  # g(σ) ≈ c0 + c1·σ + c2·σ²
        zb *= (dt * np.exp(2j * np.pi * n[None, :] * s[k0 + 1:k1 + 1, None]))[:, None, :]
        # the recurrence, one step for every mode and frequency at once
        zb[0] += a[k0, :, None] * prev
        for i in range(1, k1 - k0):
            zb[i] += a[k0 + i, :, None] * zb[i - 1]
        prev = zb[-1]
        yield k0 + 1, zb


def _setup(sys, road, wheels, outputs):
    if not isinstance(sys, control.StateSpace) or not sys.isctime():
        raise ParameterTypeError("sys", sys, "a continuous control.StateSpace")
    road = as_road(road)
    wheels = wheels_of(sys, wheels)
    names, rows = _output_rows(sys, outputs)
    cols, kind = _road_columns(sys, wheels)
    return road, wheels, names, rows, cols, kind


def pem(sys: control.StateSpace, road, motion: SpeedProfile, timepts, *, outputs=None,
        wheels=None, delay: Delay = "exact", n_freq: int | None = None,
        keep_spectrum: bool = True) -> RMSResult:
    """Time-varying RMS and evolutionary spectrum by the pseudo-excitation method.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous system with the road inputs of its wheels (``q_f, q_r`` … or their
        ``_dot`` velocities; any other inputs, such as the actuator forces of an open loop,
        are zero).
    road : str, ISORoad or FilteredNoiseRoad
        The road: a class letter means ``ISORoad(letter)`` (ISO 8608 line on 0.011–11
        cycles/m); a :class:`ridebands.FilteredNoiseRoad` gives the spectrum of Eq. 2.
    motion : SpeedProfile
        Speed history (t = 0 at s = 0).
    timepts : array_like
        Increasing output times, s; also the integration steps (a 10 ms step is enough for
        the paper's case to 1e-4, docs/statistics.md). See the module docstring for what a
        start at timepts[0] > 0 means.
    outputs : list of str, optional
        Outputs wanted (all by default).
    wheels : Wheels, vehicle or float, optional
        Geometry, for a system that does not carry it (``sys.wheels``).
    delay : {"exact", "pade"}
        Model of the wheels behind the front axle.
    n_freq : int, optional
        Number of spatial frequencies (odd; see :func:`frequency_grid`). Too few to resolve
        the modes (4 points per half-power bandwidth) or the wheelbase ripple (8 per 1/L) is
        an error. Default: 401, or more where the system's damping needs it.
    keep_spectrum : bool
        Keep abs(ỹ(n, t))² (the evolutionary spectrum) in the result.

    Returns
    -------
    RMSResult
        With ``epsd`` and ``info["convergence"]``: the largest relative change of the RMS when
        every other frequency is dropped (an estimate of the grid error, pessimistic).

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.HalfCar()
    >>> t = np.linspace(0.0, 14.0, 141)
    >>> r = pem(rb.half_car_model(car), "C", rb.ConstantAcceleration(2.0), t,
    ...         outputs=["z_c_ddot"])
    >>> bool(r.rms["z_c_ddot"][-1] > r.rms["z_c_ddot"][10])   # grows with speed
    True
    """
    road, wheels, names, rows, cols, kind = _setup(sys, road, wheels, outputs)
    t = _check_times(motion, timepts)
    check_choice("delay", delay, ("exact", "pade"))
    n_lo, n_hi = road.band
    L = wheels.wheelbase
    h_max = 1.0 / (8.0 * L) if (delay == "exact" and L > 0) else math.inf
    A = np.asarray(sys.A, dtype=float)
    need = _required_kappa(A)
    required = (math.ceil(_grid_steps(n_lo, n_hi, need, h_max)) + 1) | 1
    n_freq = max(401, required) if n_freq is None else check_int("n_freq", n_freq, minimum=5)
    n, w, kappa = frequency_grid(n_lo, n_hi, n_freq, h_max)
    if kappa > need * (1 + 1e-9):
        raise ParameterError("n_freq", n_freq, f">= {required} to resolve the modes (relative "
                             f"step <= {need:.3f}) and the wheelbase ripple over "
                             f"{n_lo:g}-{n_hi:g} cycles/m")
    B = np.asarray(sys.B, dtype=float)
    C = np.asarray(sys.C, dtype=float)[rows]
    D = np.asarray(sys.D, dtype=float)[rows]
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    if np.linalg.norm((V * lam) @ Vinv - A) > 1e-9 * np.linalg.norm(A):
        raise ParameterError("sys.A", "defective", "a diagonalisable system matrix")
    check_memory("pem", 8.0 * len(names) * n.size * t.size * (3 if keep_spectrum else 1),
                 "ask for fewer times or outputs")
    bdir, ddir = _directions(B, D, cols, kind, road, wheels, n, delay)
    CV = C @ V  # (p, J)
    theta = 2 * np.pi * n[None, :] * motion.s(t)[:, None]  # (K+1, N)
    m_grid = motion.v(t) if kind == "velocity" else np.ones_like(t)
    p_out = len(names)
    dens = np.zeros((p_out, n.size, t.size))
    beta = np.einsum("cnx,jx->cnj", bdir, Vinv)  # (T, N, J) modal input of each frequency
    live = [c for c in range(bdir.shape[0]) if np.any(beta[c]) or np.any(ddir[c])]
    if live:
        # the modal response is linear in its input, z_j = β_j·h_j: the unit responses h are
        # integrated once, and every block of them is projected at once onto the outputs of
        # every coherence column (the two tracks of a full car): y = Σ_j CV_pj·β_cj·h_j
        proj = np.concatenate([CV[None] * beta[c][:, None, :] for c in live],
                              axis=1)  # (N, T·p, J)
        feed = np.concatenate([ddir[c] for c in live], axis=1)  # (N, T·p)
        has_feed = bool(np.any(feed != 0))  # direct feedthrough (tire loads, height input)
        for k, h in _modal_blocks(lam, n, motion, t, kind == "velocity"):
            y = np.matmul(proj, h.transpose(2, 1, 0))  # (N, T·p, b): a product a frequency
            b = y.shape[2]
            if has_feed:
                y += feed[:, :, None] * (np.exp(1j * theta[k:k + b]) *
                                         m_grid[k:k + b, None]).T[:, None, :]
            yy = (y.real**2 + y.imag**2).reshape(n.size, len(live), p_out, b).sum(axis=1)
            dens[:, :, k:k + b] += yy.transpose(1, 0, 2)
    var = np.einsum("n,pnk->pk", w, dens)
    w_half = _half_weights(n, kappa, h_max)
    var_half = np.einsum("n,pnk->pk", w_half, dens[:, ::2])
    scale = np.maximum(var.max(axis=1, keepdims=True), 1e-300)
    conv = float(np.max(np.abs(np.sqrt(var_half) - np.sqrt(var)) /
                        np.sqrt(np.maximum(var, 1e-6 * scale))))
    speed = motion.v(t)
    epsd = EvolutionarySpectrum(n, w, t, speed, {nm: dens[i] for i, nm in enumerate(names)}) \
        if keep_spectrum else None
    return RMSResult(t, speed, {nm: np.sqrt(np.maximum(var[i], 0.0)) for i, nm in enumerate(names)},
                     "pem", delay, epsd=epsd,
                     info={"n_freq": int(n.size), "band": [n_lo, n_hi], "road": road.to_dict(),
                           "relative_step": kappa, "convergence": conv,
                           "start": "steady state at the first speed"})


def _half_weights(n, kappa, h_max):
    """Quadrature weights on every other point of the grid (twice the step in the mapped
    variable), for the convergence estimate: Simpson when possible, else trapezoid."""
    sub = n[::2]
    m = sub.size
    h = np.minimum(kappa * sub, h_max)
    u = np.concatenate([[0.0], np.cumsum(np.diff(sub) * 2.0 / (h[1:] + h[:-1]))])
    du = u[-1] / (m - 1)
    c = np.ones(m)
    if (m - 1) % 2 == 0:
        c[1:-1:2], c[2:-1:2] = 4.0, 2.0
        return c * du / 3.0 * h
    c[0] = c[-1] = 0.5
    return c * du * h


def stationary_psd(sys: control.StateSpace, road, v: float, f, *, outputs=None, wheels=None,
                   delay: Delay = "exact") -> dict:
    """One-sided stationary PSD of the outputs at constant speed v (units²/Hz):
    ``S_y(f) = Σ_c |Σ_i H_i(j2πf)·r_i(f/v)·L_{j(i),c}(f/v)|²·G(f/v)/v`` on the road's band
    (zero outside it), from python-control's frequency response.

    Parameters
    ----------
    sys : control.StateSpace
    road : str, ISORoad or FilteredNoiseRoad
    v : float
        Speed, m/s (> 0).
    f : array_like
        Frequencies, Hz (> 0).
    outputs : list of str, optional
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}

    Returns
    -------
    dict
        Output name → PSD (len f).

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> f = np.linspace(0.1, 20.0, 2000)
    >>> S = stationary_psd(rb.quarter_car_model(), "B", 20.0, f, outputs=["z_s_ddot"])
    >>> ref = stationary_rms(rb.quarter_car_model(), "B", 20.0, outputs=["z_s_ddot"])
    >>> bool(abs(np.trapezoid(S["z_s_ddot"], f) ** 0.5 / ref["z_s_ddot"] - 1) < 0.02)
    True
    """
    road, wheels, names, rows, cols, kind = _setup(sys, road, wheels, outputs)
    v = check_positive("v", v)
    f = check_finite_array("f", f)
    if np.any(f <= 0):
        raise ParameterError("f", float(f.min()), "frequencies > 0 Hz")
    n = f / v
    H = np.moveaxis(frequency_response(sys, f), 0, -1)  # (p, m, len f)
    fac = (2j * np.pi * n * v) if kind == "velocity" else 1.0
    Lf = road.factor(n, wheels.tracks)
    tix = wheels.track_index
    rear = [_rear_factor(n, d, delay) for d in wheels.lags]
    inside = (n >= road.band[0]) & (n <= road.band[1])
    out = {}
    for name, r in zip(names, rows, strict=True):
        power = np.zeros(n.size)
        for c in range(Lf.shape[-1]):
            Y = sum(H[r, col] * rear[i] * Lf[:, tix[i], c] for i, col in enumerate(cols)) * fac
            power += np.abs(Y) ** 2
        out[name] = np.where(inside, power * road.psd(n) / v, 0.0)
    return out


def stationary_rms(sys: control.StateSpace, road, v: float, *, outputs=None, wheels=None,
                   delay: Delay = "exact", points: int = 200001) -> dict:
    """Stationary RMS at constant speed from the frequency response (the reference for PEM).

    ``E[y²] = ∫ Σ_c |Σ_i H_i(j2πnv)·r_i(n)·L_{j(i),c}(n)|²·G(n) dn`` with python-control's
    ``frequency_response`` on a very fine logarithmic grid (trapezoid in log n).

    Parameters
    ----------
    sys : control.StateSpace
    road : str, ISORoad or FilteredNoiseRoad
    v : float
        Speed, m/s (> 0).
    outputs : list of str, optional
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}
    points : int
        Frequencies of the grid.

    Returns
    -------
    dict
        Output name → RMS.

    Examples
    --------
    >>> import ridebands as rb
    >>> ref = stationary_rms(rb.quarter_car_model(), "B", 20.0, outputs=["z_s_ddot"])
    >>> round(ref["z_s_ddot"], 3)
    0.506
    """
    road_, wheels_, names, _, _, _ = _setup(sys, road, wheels, outputs)
    v = check_positive("v", v)
    points = check_int("points", points, minimum=101)
    n = np.geomspace(*road_.band, points)
    S = stationary_psd(sys, road_, v, n * v, outputs=names, wheels=wheels_, delay=delay)
    return {k: float(np.sqrt(np.trapezoid(S[k] * n * v, np.log(n)))) for k in names}


# -- covariance propagation of the paper's model ------------------------------------------------

def _van_loan(A, BBt, dt, order: int = 6):
    """Φ = e^{AΔt} and Q_d = ∫₀^Δt e^{Aτ}BBᵀe^{Aᵀτ}dτ for a stack of (A, BBᵀ).

    Van Loan's block exponential expm([[−A, BBᵀ], [0, Aᵀ]]Δt) gives both; here its squarings
    are done on the blocks (n × n, not 2n × 2n). With τ = Δt/2^N and N chosen so that
    ‖A‖₁τ ≤ 1/64, the Taylor series to ``order`` give Φ(τ) − I = Σ (Aτ)^k/k! and
    Q(τ) = Σ L^k(BBᵀτ)/(k+1)!, L(X) = AτX + XAᵀτ, with remainders below (1/64)^7/7! ≈ 5e-17;
    then N doublings Φ(2τ) = Φ(τ)² (incremental storage, as
    :func:`ridebands.ptim.expm_2n`) and Q(2τ) = Q(τ) + Φ(τ)Q(τ)Φ(τ)ᵀ: three n × n products
    each, against the block form's eight (tested against scipy's expm of the block matrix).
    """
    n = A.shape[-1]
    x = float(np.max(np.sum(np.abs(A), axis=-2), initial=0.0)) * dt
    N = max(0, math.ceil(math.log2(x)) + 6) if x > 0 else 0
    At = A * (dt / 2.0**N)
    AtT = np.swapaxes(At, -1, -2)
    Ta, term = At.copy(), At
    Q = term_q = BBt * (dt / 2.0**N)
    for k in range(2, order + 1):
        term = term @ At / k
        Ta = Ta + term
        term_q = (At @ term_q + term_q @ AtT) / k
        Q = Q + term_q
    eye = np.eye(n)
    for _ in range(N):
        Phi = eye + Ta
        Q = Q + Phi @ Q @ np.swapaxes(Phi, -1, -2)
        Ta = 2.0 * Ta + Ta @ Ta
    return eye + Ta, Q


def covariance(sys: control.StateSpace, road, motion: SpeedProfile, timepts, *, outputs=None,
               wheels=None) -> RMSResult:
    """Exact RMS(t) of a vehicle on the filtered-noise road (Eq. 2) with Padé rear wheels
    (Eq. 14), by Lyapunov (covariance) propagation.

    The road subsystem (:func:`ridebands.road_subsystem`) is interconnected with ``sys``
    (displacement inputs ``q_f, q_r`` …) by ``control.interconnect``; per step the speed is
    frozen at the step midpoint and Φ, Q_d come from Van Loan's block exponential — exact for
    that piecewise-constant speed, second order in the speed change within a step. The start:
    at rest, the road states have their stationary law in distance and the vehicle stands on
    them in equilibrium; with v(t0) > 0, the stationary state of the whole system.

    Parameters
    ----------
    sys : control.StateSpace
        Vehicle with road *height* inputs.
    road : str or FilteredNoiseRoad
        A class letter means ``FilteredNoiseRoad(letter)`` (the ISO gain). Two tracks are
        mixed by the road's constant ``correlation``.
    motion : SpeedProfile
    timepts : array_like
        Evenly spaced times, s (also the propagation step).
    outputs : list of str, optional
    wheels : Wheels, vehicle or float, optional
        Geometry, for a system that does not carry it.

    Returns
    -------
    RMSResult

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> r = covariance(rb.half_car_model(), "C", rb.ConstantSpeed(15.0),
    ...                np.linspace(0.0, 1.0, 101), outputs=["z_c_ddot"])
    >>> ref = stationary_rms(rb.half_car_model(), rb.FilteredNoiseRoad("C"), 15.0,
    ...                      outputs=["z_c_ddot"], delay="pade")
    >>> bool(abs(r.rms["z_c_ddot"][-1] / ref["z_c_ddot"] - 1) < 1e-3)
    True
    """
    if isinstance(road, str):
        road = FilteredNoiseRoad(road)
    if not isinstance(road, FilteredNoiseRoad):
        raise ParameterTypeError("road", road, "a class letter or a FilteredNoiseRoad: the "
                                 "ISO 8608 power law has no finite shaping filter (use pem)")
    if not isinstance(sys, control.StateSpace):
        raise ParameterTypeError("sys", sys, "a continuous control.StateSpace")
    wheels = wheels_of(sys, wheels)
    t = _check_times(motion, timepts)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(1.0, t[-1]):
        raise SimulationError("timepts", "uneven", "evenly spaced times")
    q_names = wheels.inputs("displacement")
    if not set(q_names) <= set(sys.input_labels):
        raise ParameterError("sys.inputs", list(sys.input_labels), "displacement inputs "
                             + ", ".join(q_names))
    names, _ = _output_rows(sys, outputs)
    w_names = road_subsystem(1.0, road, wheels).input_labels

    def closed(v):
        return control.interconnect([road_subsystem(v, road, wheels), sys], inputs=w_names,
                                    outputs=names, name="road+vehicle", check_unused=False)

    base = closed(1.0)
    # the road part is linear in (v, sqrt(v)): A(v) = A0 + v·A1, B(v) = sqrt(v)·B1
    A0 = np.asarray(closed(0.0).A)
    A1 = np.asarray(base.A) - A0
    B1 = np.asarray(base.B)
    Cy = np.asarray(base.C)
    vm = motion.v(0.5 * (t[1:] + t[:-1]))
    As = A0[None] + vm[:, None, None] * A1[None]
    BBt = vm[:, None, None] * (B1 @ B1.T)[None]
    Phi, Qd = _van_loan(As, BBt, dt)
    P = _initial_covariance(base, A0, A1, B1, float(motion.v(t[0])), road, wheels, sys)
    Ps = np.empty((t.size,) + P.shape)
    Ps[0] = P
    for k in range(t.size - 1):
        P = Phi[k] @ P @ Phi[k].T + Qd[k]
        P = 0.5 * (P + P.T)
        Ps[k + 1] = P
    var = np.einsum("pi,kij,pj->pk", Cy, Ps, Cy, optimize=True)
    return RMSResult(t, motion.v(t), {nm: np.sqrt(np.maximum(var[i], 0.0))
                                      for i, nm in enumerate(names)},
                     "covariance", "pade", info={"road": road.to_dict(),
                                                 "states": list(base.state_labels)})


def _initial_covariance(base, A0, A1, B1, v0, road, wheels, sys):
    labels = list(base.state_labels)
    road_idx = [i for i, s in enumerate(labels) if s.startswith("road")]
    car_idx = [i for i, s in enumerate(labels) if not s.startswith("road")]
    if v0 > 0:  # stationary state of the whole system at the initial speed
        return control.lyap(A0 + v0 * A1, v0 * B1 @ B1.T)
    # at rest: the road states have their stationary law in distance (the v = 1 system), the
    # vehicle stands on the road in equilibrium
    road1 = road_subsystem(1.0, road, wheels)
    S = control.lyap(np.asarray(road1.A), np.asarray(road1.B) @ np.asarray(road1.B).T)
    Acar, Bcar = np.asarray(sys.A), np.asarray(sys.B)
    cols = [list(sys.input_labels).index(q) for q in wheels.inputs("displacement")]
    Tcar = -np.linalg.solve(Acar, Bcar[:, cols])
    T = np.zeros((len(labels), len(cols)))
    T[road_idx, :] = np.eye(len(cols))
    T[car_idx, :] = Tcar
    return T @ S @ T.T


# -- Monte Carlo --------------------------------------------------------------------------------

def _rms_array(field: str, value) -> np.ndarray:
    a = check_finite_array(field, value)
    if np.any(a < 0):
        raise ParameterError(field, float(a.min()), "RMS values >= 0")
    return a


def chi2_band(rms: dict, n_runs: int, confidence: float) -> tuple[dict, dict]:
    """The χ² confidence band of an ensemble RMS from ``n_runs`` Gaussian samples per time:
    RMS·sqrt(N/χ²_{N, 1−α/2}) … RMS·sqrt(N/χ²_{N, α/2}).

    Parameters
    ----------
    rms : dict
        Output name → RMS(t).
    n_runs : int
    confidence : float
        In (0, 1).

    Returns
    -------
    lower, upper : dict

    Examples
    --------
    >>> lo, hi = chi2_band({"y": 1.0}, 2000, 0.99)
    >>> round(lo["y"], 3), round(hi["y"], 3)
    (0.961, 1.042)
    """
    N = check_int("n_runs", n_runs, minimum=2)
    c = check_real("confidence", confidence)
    if not 0 < c < 1:
        raise ParameterError("confidence", confidence, "a probability in (0, 1)")
    if not isinstance(rms, dict):
        raise ParameterTypeError("rms", rms, "a dict of output name → RMS(t)")
    rms = {k: check_real(f"rms[{k!r}]", v, minimum=0.0) if np.ndim(v) == 0
           and not isinstance(v, np.ndarray) else _rms_array(f"rms[{k!r}]", v)
           for k, v in rms.items()}
    lo_q, hi_q = scipy.stats.chi2.ppf([(1 + c) / 2, (1 - c) / 2], N)
    return ({k: v * math.sqrt(N / lo_q) for k, v in rms.items()},
            {k: v * math.sqrt(N / hi_q) for k, v in rms.items()})


def monte_carlo(sys: control.StateSpace, road, motion: SpeedProfile, timepts, *, n_runs: int,
                seed: int = 0, wheels=None, delay: Delay = "exact", outputs=None,
                confidence: float = 0.99, progress: bool = False,
                method: Literal["linear", "gl3"] = "linear") -> RMSResult:
    """Ensemble RMS(t) of ``n_runs`` ISO 8608 road realisations, with a χ² confidence band.

    Built on :func:`ridebands.simulate_ensemble` (batched PTIM; each run starts at rest on its
    road) and :func:`chi2_band`.

    Parameters
    ----------
    sys : control.StateSpace
    road : str or ISORoad
    motion : SpeedProfile
    timepts : array_like
        Evenly spaced times from 0, s.
    n_runs : int
        Realisations (>= 2).
    seed : int
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}
    outputs : list of str, optional
    confidence : float
        Of the band, in (0, 1).
    progress : bool
        Progress bar on stderr.
    method : {"linear", "gl3"}

    Returns
    -------
    RMSResult

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> r = monte_carlo(rb.half_car_model(), "C", rb.ConstantSpeed(20.0),
    ...                 np.arange(0, 1.0, 1e-3), n_runs=20, outputs=["z_c_ddot"])
    >>> bool(np.all(r.lower["z_c_ddot"] < r.rms["z_c_ddot"]))
    True
    """
    from .simulation import simulate_ensemble

    n_runs = check_int("n_runs", n_runs, minimum=2)
    names, _ = _output_rows(sys, outputs)
    inputs = RandomInputs(as_road(road), motion, wheels_of(sys, wheels), delay=delay, seed=seed)
    r = simulate_ensemble(sys, timepts, inputs, n_runs=n_runs, outputs=names,
                          progress=progress, method=method)
    ms = np.einsum("prt,prt->pt", r.y, r.y) / n_runs  # (p, T), without a squared copy
    t = np.asarray(r.time)
    rms = {nm: np.sqrt(ms[i]) for i, nm in enumerate(names)}
    lower, upper = chi2_band(rms, n_runs, confidence)
    return RMSResult(t, motion.v(t), rms, "montecarlo", delay, lower=lower, upper=upper,
                     info={"n_runs": n_runs, "confidence": confidence, "seed": inputs.seed})


# -- ISO 2631-1 weighted statistics ---------------------------------------------------------------

def weighted_system(sys: control.StateSpace, output: str, weighting: str, *,
                    factor: float = 1.0, name: str | None = None,
                    inputs=None) -> control.StateSpace:
    """``sys`` followed by the ISO 2631-1 weighting on one output: a StateSpace with the road
    inputs of ``sys`` (or ``inputs``; and the geometry it carries) and the single output
    ``"<output>_w"`` (× ``factor``, e.g. 0.40 m/rad for pitch on a seat).

    Parameters
    ----------
    sys : control.StateSpace
    output : str
        Output to weight.
    weighting : {"Wk", "Wd", "We", "Wf"}
    factor : float
        Multiplying factor.
    name : str, optional
        Name of the weighted output (default ``"<output>_w"``).
    inputs : list of str, optional
        Inputs kept (default: the road inputs, names starting with ``q``).

    Examples
    --------
    >>> import ridebands as rb
    >>> weighted_system(rb.half_car_model(), "z_c_ddot", "Wk").output_labels
    ['z_c_ddot_w']
    """
    from .comfort import weighting as iso_weighting

    _output_rows(sys, [output])
    out = name or f"{output}_w"
    W = control.ss(iso_weighting(weighting) * check_real("factor", factor))
    W = control.ss(W.A, W.B, W.C, W.D, inputs=[output], outputs=[out], name=weighting)
    road = [n for n in sys.input_labels if n.startswith("q")] if inputs is None \
        else list(inputs)
    ws = control.interconnect([sys, W], inputs=road, outputs=[out],
                              name=f"{sys.name}_{weighting}", check_unused=False)
    if getattr(sys, "wheels", None) is not None:
        ws.wheels = sys.wheels
    return ws


def weighted_rms(sys: control.StateSpace, output: str, weighting: str, road,
                 motion: SpeedProfile, timepts, *, factor: float = 1.0, wheels=None,
                 delay: Delay = "exact", n_freq: int | None = None,
                 noise: dict | None = None) -> dict:
    """Exact ISO-weighted RMS of one output over a speed history, by PEM on the system with
    the weighting filter in series (no stationarity assumption); with ``noise``, the
    measurement noise's share (independent of the road) added by :func:`noise_variance`.

    Parameters
    ----------
    sys : control.StateSpace
    output : str
    weighting : {"Wk", "Wd", "We", "Wf"}
    road : str, ISORoad or FilteredNoiseRoad
    motion : SpeedProfile
    timepts : array_like
    factor : float
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}
    n_freq : int, optional
    noise : dict, optional
        Noise input of ``sys`` → one-sided amplitude spectral density (units/√Hz), white,
        starting at ``timepts[0]`` (e.g. ``{"n_acc_f": 0.01}``).

    Returns
    -------
    dict
        ``"t"``, ``"rms_t"`` (RMS(t) of the weighted signal) and ``"overall"``: the RMS over
        the whole run, sqrt(mean_t E[a_w²(t)]) — the ensemble a_w of the manoeuvre.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> r = weighted_rms(rb.half_car_model(), "z_c_ddot", "Wk", "C", rb.ConstantSpeed(20.0),
    ...                  np.linspace(0.0, 1.0, 21))
    >>> round(r["overall"], 3)
    0.547
    """
    ws = weighted_system(sys, output, weighting, factor=factor)
    if wheels is not None:
        ws.wheels = wheels_of(sys, wheels)
    r = pem(ws, road, motion, timepts, outputs=[f"{output}_w"], keep_spectrum=False,
            delay=delay, n_freq=n_freq)
    y = r.rms[f"{output}_w"]
    if noise:
        wn = weighted_system(sys, output, weighting, factor=factor, inputs=list(noise))
        var = noise_variance(wn, noise, r.t)[f"{output}_w"]
        y = np.sqrt(y**2 + var)
    return {"t": r.t, "rms_t": y, "overall": float(np.sqrt(np.mean(y**2)))}


def noise_variance(sys: control.StateSpace, noise: dict, timepts, *,
                   outputs=None) -> dict:
    """Variance(t) of the outputs of an LTI system driven from rest at ``timepts[0]`` by
    independent white noises, exactly: P(t) = ∫₀^{t−t₀} e^{As}·B·Q·Bᵀ·e^{Aᵀs} ds with
    Q = diag(a²/2) (a the one-sided amplitude spectral density: a white signal of two-sided
    PSD a²/2 has the autocorrelation (a²/2)·δ(τ)), stepped by Van Loan's exponential of
    [[−A, BQBᵀ], [0, Aᵀ]]·Δt; Var y = C·P·Cᵀ (a direct feedthrough of white noise has
    infinite variance and is refused).

    Parameters
    ----------
    sys : control.StateSpace
    noise : dict
        Input name → one-sided amplitude spectral density (units/√Hz).
    timepts : array_like
        Increasing times, s.
    outputs : list of str, optional
        Default: all.

    Returns
    -------
    dict
        Output name → variance at each time.

    Examples
    --------
    >>> import control, numpy as np
    >>> s = control.ss([[-2.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["n"], outputs=["y"])
    >>> v = noise_variance(s, {"n": 1.0}, [0.0, 50.0])["y"]
    >>> float(v[0]), round(float(v[1]), 6)   # stationary: (a²/2)/(2·2)
    (0.0, 0.125)
    """
    if not isinstance(sys, control.StateSpace):
        raise ParameterTypeError("sys", sys, "a control.StateSpace")
    names = list(sys.input_labels)
    for k in noise:
        if k not in names:
            raise ParameterError("noise", k, "inputs of the system: " + ", ".join(names))
    idx = [names.index(k) for k in noise]
    a = np.array([check_positive(f"noise.{k}", v) for k, v in noise.items()])
    A = np.asarray(sys.A, dtype=float)
    B = np.asarray(sys.B, dtype=float)[:, idx]
    labels, rows = _output_rows(sys, outputs)
    C = np.asarray(sys.C, dtype=float)[rows]
    if np.any(np.asarray(sys.D, dtype=float)[np.ix_(rows, idx)]):
        raise ParameterError("sys.D", "a noise feedthrough", "no direct path from a white "
                             "noise to an output (its variance would be infinite)")
    t = np.asarray(timepts, dtype=float)
    if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0):
        raise ParameterError("timepts", "not increasing", "increasing times")
    n = A.shape[0]
    BQB = B @ np.diag(a * a / 2.0) @ B.T
    P = np.zeros((n, n))
    out = np.zeros((len(rows), t.size))
    cache = {}
    for k in range(1, t.size):
        dt = float(t[k] - t[k - 1])
        key = round(dt, 12)
        if key not in cache:
            Phi, Qd = _van_loan(A, BQB, dt)
            cache[key] = (Phi, 0.5 * (Qd + Qd.T))
        Phi, Qd = cache[key]
        P = Phi @ P @ Phi.T + Qd
        P = 0.5 * (P + P.T)
        out[:, k] = np.einsum("ij,jk,ik->i", C, P, C)
    return {name: np.maximum(out[i], 0.0) for i, name in enumerate(labels)}


def comfort_value(sys: control.StateSpace, axes, road, motion: SpeedProfile, timepts, *,
                  wheels=None, delay: Delay = "exact", noise: dict | None = None,
                  outputs=None) -> dict:
    """ISO 2631-1 point vibration total value a_v = sqrt(Σ k_i²·a_wi²) over a speed history,
    every a_wi exact by PEM.

    Parameters
    ----------
    sys : control.StateSpace
    axes : sequence of (output, weighting, factor)
        E.g. ``[("z_c_ddot", "Wk", 1.0), ("phi_c_ddot", "We", 0.40)]``
        (:func:`ridebands.comfort.seat_axes` gives a vehicle's).
    road : str, ISORoad or FilteredNoiseRoad
    motion : SpeedProfile
    timepts : array_like
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}
    noise : dict, optional
        Measurement-noise inputs of ``sys`` → one-sided ASD (see :func:`weighted_rms`).
    outputs : list of str, optional
        Unweighted outputs of ``sys`` whose exact RMS(t) is wanted as well: computed by the
        same PEM (the system's modes are integrated once for both), returned under
        ``"rms"`` as an :class:`RMSResult` (with the noise's share when ``noise`` is given).

    Returns
    -------
    dict
        ``"a_v"`` and, per axis output, its weighted RMS ``a_w`` (× factor) over the run;
        ``"rms"`` when ``outputs`` are asked for.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> axes = [("z_c_ddot", "Wk", 1.0), ("phi_c_ddot", "We", 0.40)]
    >>> r = comfort_value(rb.half_car_model(), axes, "C", rb.ConstantSpeed(20.0),
    ...                   np.linspace(0.0, 1.0, 21))
    >>> bool(r["a_v"] >= r["z_c_ddot"])
    True
    >>> r = comfort_value(rb.half_car_model(), axes, "C", rb.ConstantSpeed(20.0),
    ...                   np.linspace(0.0, 1.0, 21), outputs=["z_c_ddot"])
    >>> sorted(r["rms"].rms)
    ['z_c_ddot']
    """
    from .comfort import weighting as iso_weighting

    axes = list(axes)
    names = [o for o, _, _ in axes]
    _output_rows(sys, names)
    raw = [] if outputs is None else list(outputs)
    _output_rows(sys, raw)
    # one system with every axis' filter in parallel: one PEM for all axes (the car's modes
    # are integrated once, not once per axis)
    blocks = [sys]
    for output, wname, k in axes:
        W = control.ss(iso_weighting(wname) * check_real("factor", k))
        blocks.append(control.ss(W.A, W.B, W.C, W.D, inputs=[output],
                                 outputs=[f"{output}_w"], name=f"{wname}_{output}"))
    outs = [f"{o}_w" for o in names]
    road_in = [n for n in sys.input_labels if n.startswith("q")]
    ws = control.interconnect(blocks, inputs=road_in, outputs=outs + raw,
                              name=f"{sys.name}_comfort", check_unused=False)
    ws.wheels = wheels_of(sys, wheels)
    r = pem(ws, road, motion, timepts, outputs=outs + raw, keep_spectrum=False, delay=delay)
    out = {}
    total = 0.0
    var_noise = {}
    if noise:
        wn = control.interconnect(blocks, inputs=list(noise), outputs=outs + raw,
                                  name=f"{sys.name}_comfort_noise", check_unused=False)
        var_noise = noise_variance(wn, noise, r.t)
    if raw:
        rms = {k: np.sqrt(r.rms[k]**2 + var_noise[k]) if noise else r.rms[k] for k in raw}
        out["rms"] = RMSResult(r.t, r.speed, rms, "pem", delay,
                               info={**r.info, **({"noise": noise} if noise else {})})
    for o, w in zip(names, outs, strict=True):
        y = r.rms[w]
        if noise:
            y = np.sqrt(y**2 + var_noise[w])
        out[o] = float(np.sqrt(np.mean(y**2)))
        total += out[o] ** 2
    out["a_v"] = math.sqrt(total)
    return out
