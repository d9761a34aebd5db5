"""ISO 8608 road roughness: classes, PSD, spatial profiles and the filtered-white-noise road.

Conventions (REFERENCE.md §2):

* ``G_d(n) = G_d(n0)·(n/n0)^(−w)``, one-sided displacement PSD in m³ (m² per cycle/m),
  n0 = 0.1 cycles/m, w = 2. Class values are the geometric means of ISO 8608 Table 1
  (class C: 256e-6 m³, the paper's Eq. 1).
* A spatial profile is a harmonic superposition
  ``q(x) = Σ_i sqrt(2·G_d(n_i)·Δn)·cos(2π·n_i·(x − x_start) + φ_i)``, made on a fine
  uniform grid by one inverse FFT and read at arbitrary x through a periodic cubic
  spline (:class:`RoadProfile`).
* The filtered-white-noise road of Eq. 2 is ``q̇ + 2π·n_c·v(t)·q = K(t)·W(t)`` with
  unit-intensity white noise W. The gain that reproduces ISO 8608 is
  ``K = π·n0·sqrt(2·G_d(n0)·v)`` (``gain="iso"``, default); the paper prints
  ``n0·sqrt(2π·G_d(n0)·v)`` (``gain="paper"``), which gives 1/π of the ISO PSD.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.fft

from .errors import ParameterError, check_choice, check_positive

__all__ = [
    "ISO8608",
    "N0",
    "class_value",
    "iso8608_psd",
    "RoadProfile",
    "filter_gain",
    "road_filter",
    "road_filter_variance",
    "filtered_noise_road",
]

N0 = 0.1  #: reference spatial frequency n0, cycles/m
N_C = 0.01  #: cut-off spatial frequency of the filtered-noise road (Eq. 2), cycles/m

#: ISO 8608 degree of roughness G_d(n0) in m³: (lower bound, geometric mean, upper bound)
ISO8608: dict[str, tuple[float | None, float, float | None]] = {
    "A": (None, 16e-6, 32e-6),
    "B": (32e-6, 64e-6, 128e-6),
    "C": (128e-6, 256e-6, 512e-6),
    "D": (512e-6, 1024e-6, 2048e-6),
    "E": (2048e-6, 4096e-6, 8192e-6),
    "F": (8192e-6, 16384e-6, 32768e-6),
    "G": (32768e-6, 65536e-6, 131072e-6),
    "H": (131072e-6, 262144e-6, None),
}
_LEVELS = {"lower": 0, "mean": 1, "upper": 2}


def class_value(road_class: str, level: str = "mean") -> float:
    """G_d(n0) of an ISO 8608 class in m³.

    Parameters
    ----------
    road_class : str
        "A" … "H" (case-insensitive).
    level : {"mean", "lower", "upper"}
        Which value of the class: the geometric mean (default) or a bound.
    """
    key = road_class.upper() if isinstance(road_class, str) else road_class
    check_choice("road_class", key, tuple(ISO8608))
    check_choice("level", level, tuple(_LEVELS))
    value = ISO8608[key][_LEVELS[level]]
    if value is None:
        raise ParameterError("level", level, f"class {key} has no {level} bound in ISO 8608")
    return value


def iso8608_psd(n, road_class: str = "C", level: str = "mean", w: float = 2.0) -> np.ndarray:
    """One-sided ISO 8608 displacement PSD ``G_d(n)`` in m³.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m (> 0).
    road_class : str
        ISO 8608 class "A" … "H".
    level : {"mean", "lower", "upper"}
        Class value used for G_d(n0).
    w : float
        Waviness exponent (ISO 8608: 2).
    """
    n = np.asarray(n, dtype=float)
    if np.any(~(n > 0)):
        raise ParameterError("n", float(np.min(n)), "spatial frequencies > 0 cycles/m")
    return class_value(road_class, level) * (n / N0) ** (-w)


class RoadProfile:
    """A seeded spatial road profile (one or several realisations) made by harmonic superposition.

    Use :meth:`iso8608` to make one. The profile is periodic with period
    ``x_end − x_start``; heights outside ``[x_start, x_end]`` are an error.

    Accuracy: heights are the exact harmonic sum at grid points spaced
    ``1/(oversample·n_max)`` and the periodic interpolating cubic spline between them
    (B-spline coefficients straight from the spectrum, see :meth:`_bspline`). With the
    default ``oversample=32`` the relative RMS difference from the direct harmonic
    sum (:meth:`harmonic_sum`) is below 1e-6 (tested); slopes, from their own FFT and
    spline, below 1e-5.

    Parameters
    ----------
    n : ndarray, shape (M,)
        Harmonic spatial frequencies, integer multiples of 1/(x_end − x_start), cycles/m.
    coeffs : ndarray, shape (K, M), complex
        Complex amplitudes: ``q_k(x) = Re Σ_i coeffs[k, i]·exp(2πi·n_i·(x − x_start))``, m.
    x_start, x_end : float
        Extent of the profile, m.
    road_class : str, optional
        ISO class it was made for (for labels).
    oversample : int
        Grid points per shortest wavelength.
    """

    def __init__(self, n, coeffs, x_start: float, x_end: float, road_class: str | None = None,
                 oversample: int = 32):
        self.n = np.asarray(n, dtype=float)
        c = np.asarray(coeffs, dtype=complex)
        self.coeffs = c.reshape(1, -1) if c.ndim == 1 else c
        self.x_start, self.x_end = float(x_start), float(x_end)
        self.period = self.x_end - self.x_start
        self.road_class = road_class
        self.oversample = int(oversample)
        self._index = np.rint(self.n * self.period).astype(np.int64)
        if not np.allclose(self._index, self.n * self.period, rtol=0, atol=1e-6):
            raise ParameterError("n", "off-grid", "multiples of 1/(x_end - x_start)")
        n_max = float(self.n.max())
        self.n_grid = int(scipy.fft.next_fast_len(
            max(int(math.ceil(self.period * n_max * self.oversample)), 2 * self._index.max() + 2)))
        self.dx = self.period / self.n_grid
        self._coef: dict[int, np.ndarray] = {}

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def iso8608(cls, road_class: str = "C", x_end: float = 200.0, seed: int = 0,
                x_start: float = -5.0, n_min: float = 0.011, n_max: float = 11.0,
                n_realisations: int = 1, level: str = "mean", oversample: int = 32,
                first: int = 0) -> RoadProfile:
        """Random ISO 8608 profile(s) by harmonic superposition with uniform random phases.

        Parameters
        ----------
        road_class : str
            ISO 8608 class "A" … "H".
        x_end : float
            Last position needed, m.
        seed : int
            Seed; realisation j uses ``numpy.random.default_rng([seed, j])``, so a
            realisation does not depend on how many are made with it.
        x_start : float
            First position needed, m (the rear wheel of a car starting at 0 sits at −L).
        n_min, n_max : float
            Spatial band, cycles/m (ISO 8608 usual band 0.011–11).
        n_realisations : int
            Number of independent profiles held (batched evaluation).
        level : {"mean", "lower", "upper"}
            Class value used.
        oversample : int
            Grid points per shortest wavelength (accuracy, see the class docstring).
        first : int
            Index of the first realisation held (realisations first … first + K − 1), so a
            large ensemble can be made in chunks.
        """
        G0 = class_value(road_class, level)
        x_start = float(x_start)
        x_end = float(x_end)
        if not (math.isfinite(x_start) and math.isfinite(x_end) and x_end > x_start):
            raise ParameterError("x_end", x_end, f"a finite position > x_start = {x_start} m")
        n_min = check_positive("n_min", n_min)
        n_max = check_positive("n_max", n_max)
        if n_max <= n_min:
            raise ParameterError("n_max", n_max, f"> n_min = {n_min} cycles/m")
        if not (isinstance(n_realisations, int | np.integer) and n_realisations >= 1):
            raise ParameterError("n_realisations", n_realisations, "an integer >= 1")
        if not (isinstance(oversample, int | np.integer) and oversample >= 4):
            raise ParameterError("oversample", oversample, "an integer >= 4")
        period = x_end - x_start
        dn = 1.0 / period
        i = np.arange(math.ceil(n_min * period - 1e-9), math.floor(n_max * period + 1e-9) + 1)
        i = i[i >= 1]
        if i.size == 0:
            raise ParameterError("x_end", x_end, "a profile long enough to hold a harmonic "
                                 f"in {n_min}–{n_max} cycles/m")
        n = i * dn
        amp = np.sqrt(2.0 * G0 * (n / N0) ** -2.0 * dn)
        phases = np.stack([np.random.default_rng([int(seed), j]).uniform(0, 2 * np.pi, n.size)
                           for j in range(int(first), int(first) + int(n_realisations))])
        return cls(n, amp * np.exp(1j * phases), x_start, x_end, road_class.upper(), oversample)

    # -- evaluation ---------------------------------------------------------------------------
    @property
    def n_realisations(self) -> int:
        return self.coeffs.shape[0]

    def _bspline(self, derivative: int) -> np.ndarray:
        """Periodic cubic B-spline coefficients (K, N) interpolating the grid samples.

        On a uniform periodic grid the interpolation condition
        ``y_j = (c_{j−1} + 4c_j + c_{j+1})/6`` is a circular convolution, so the
        coefficients follow from the spectrum directly: C_k = Y_k·6/(4 + 2cos(2πk/N)).
        """
        if derivative not in self._coef:
            c = self.coeffs * (2j * np.pi * self.n) ** derivative
            X = np.zeros((c.shape[0], self.n_grid // 2 + 1), dtype=complex)
            k = self._index
            prefilter = 6.0 / (4.0 + 2.0 * np.cos(2 * np.pi * k / self.n_grid))
            X[:, k] = c * (self.n_grid / 2.0) * prefilter
            self._coef[derivative] = scipy.fft.irfft(X, self.n_grid, axis=-1)
        return self._coef[derivative]

    def _check_x(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.size and (np.nanmin(x) < self.x_start - 1e-9 or np.nanmax(x) > self.x_end + 1e-9):
            bad = np.nanmin(x) if np.nanmin(x) < self.x_start else np.nanmax(x)
            raise ParameterError("x", float(bad),
                                 f"positions within the profile [{self.x_start}, {self.x_end}] m")
        return x

    def _evaluate(self, x, derivative: int) -> np.ndarray:
        x = self._check_x(x)
        c = self._bspline(derivative)
        u = (x.ravel() - self.x_start) / self.dx
        i = np.floor(u)
        f = u - i
        i = i.astype(np.int64)
        f2 = f * f
        f3 = f2 * f
        w = ((1 - f) ** 3, 3 * f3 - 6 * f2 + 4, -3 * f3 + 3 * f2 + 3 * f + 1, f3)
        N = self.n_grid
        out = sum(wj * c[:, (i + j - 1) % N] for j, wj in enumerate(w)) / 6.0
        out = out.reshape((self.n_realisations,) + x.shape)
        return out[0] if self.n_realisations == 1 else out

    def height(self, x) -> np.ndarray:
        """Road height q(x), m, at positions ``x`` (m), vectorised.

        Returns an array shaped like ``x`` (one realisation) or ``(K, *x.shape)``.
        """
        return self._evaluate(x, 0)

    def slope(self, x) -> np.ndarray:
        """Road slope dq/dx (m/m) at positions ``x`` (m); a wheel at speed v sees q̇ = v·dq/dx."""
        return self._evaluate(x, 1)

    def harmonic_sum(self, x, derivative: int = 0) -> np.ndarray:
        """The direct harmonic sum at ``x`` (the reference for :meth:`height`); O(len(x)·M)."""
        x = self._check_x(x)
        c = self.coeffs * (2j * np.pi * self.n) ** derivative
        out = np.empty((self.n_realisations, x.size))
        xr = x.ravel() - self.x_start
        for j in range(0, x.size, 4096):
            e = np.exp(2j * np.pi * np.outer(self.n, xr[j:j + 4096]))
            out[:, j:j + 4096] = (c @ e).real
        out = out.reshape((self.n_realisations,) + x.shape)
        return out[0] if self.n_realisations == 1 else out

    def grid(self) -> tuple[np.ndarray, np.ndarray]:
        """The FFT grid positions (m) and exact heights (m) the spline interpolates."""
        X = np.zeros((self.n_realisations, self.n_grid // 2 + 1), dtype=complex)
        X[:, self._index] = self.coeffs * (self.n_grid / 2.0)
        y = scipy.fft.irfft(X, self.n_grid, axis=-1)
        x = self.x_start + self.dx * np.arange(self.n_grid)
        return x, (y[0] if self.n_realisations == 1 else y)

    def pade_delayed(self, wheelbase: float) -> RoadProfile:
        """The paper's Padé rear-wheel road (Eq. 14) as a spatial profile.

        In distance (ds = v·dt) Eq. 14 is the speed-independent filter
        ``(1 − iπnL)/(1 + iπnL)``: the first-order Padé form of the delay e^{−i2πnL}.
        Its periodic steady state is this profile; ``q_r(t) = pade.height(s(t))``.
        """
        L = check_positive("wheelbase", wheelbase)
        p = (1 - 1j * np.pi * self.n * L) / (1 + 1j * np.pi * self.n * L)
        return RoadProfile(self.n, self.coeffs * p, self.x_start, self.x_end, self.road_class,
                           self.oversample)

    def realisation(self, j: int) -> RoadProfile:
        """One realisation of a batch, as its own profile."""
        return RoadProfile(self.n, self.coeffs[j], self.x_start, self.x_end, self.road_class,
                           self.oversample)

    def __repr__(self) -> str:
        return (f"RoadProfile(class={self.road_class!r}, x=[{self.x_start}, {self.x_end}] m, "
                f"harmonics={self.n.size}, realisations={self.n_realisations})")


# -- the filtered-white-noise road of Eq. 2 ------------------------------------------------------

def filter_gain(v, road_class: str = "C", gain: str = "iso") -> np.ndarray:
    """Gain K(v) of Eq. 2 in m/√s for unit-intensity white noise.

    ``gain="iso"``: K = π·n0·sqrt(2·G_d(n0)·v) (reproduces ISO 8608).
    ``gain="paper"``: the paper's printed A(t) = n0·sqrt(2π·G_d(n0)·v), 1/π of the ISO PSD.
    """
    check_choice("gain", gain, ("iso", "paper"))
    v = np.asarray(v, dtype=float)
    if np.any(~(v >= 0)):
        raise ParameterError("v", float(np.min(v)), "speeds >= 0 m/s")
    G0 = class_value(road_class)
    if gain == "iso":
        return np.pi * N0 * np.sqrt(2.0 * G0 * v)
    return N0 * np.sqrt(2.0 * np.pi * G0 * v)


def road_filter_variance(road_class: str = "C", gain: str = "iso", n_c: float = N_C) -> float:
    """Stationary variance of the filtered-noise road (independent of speed), m².

    ``π·n0²·G_d(n0)/(2·n_c)`` for the ISO gain; 1/π of it for the paper's gain.
    """
    n_c = check_positive("n_c", n_c)
    var = np.pi * N0**2 * class_value(road_class) / (2.0 * n_c)
    return var if check_choice("gain", gain, ("iso", "paper")) == "iso" else var / np.pi


def road_filter(v: float, road_class: str = "C", gain: str = "iso",
                n_c: float = N_C) -> control.StateSpace:
    """Eq. 2 at a frozen speed: input white noise ``w``, state and output road height ``q``.

    Parameters
    ----------
    v : float
        Speed, m/s (>= 0).
    road_class : str
        ISO 8608 class.
    gain : {"iso", "paper"}
        Which gain K (see :func:`filter_gain`).
    n_c : float
        Cut-off spatial frequency, cycles/m.
    """
    v = check_positive("v", v, allow_zero=True)
    n_c = check_positive("n_c", n_c)
    K = float(filter_gain(v, road_class, gain))
    return control.ss([[-2 * np.pi * n_c * v]], [[K]], [[1.0]], [[0.0]],
                      inputs=["w"], outputs=["q"], states=["q"], name="road_filter")


def filtered_noise_road(motion, t, road_class: str = "C", seed: int = 0, n_runs: int = 1,
                        gain: str = "iso", n_c: float = N_C) -> np.ndarray:
    """Samples of the filtered-white-noise road (Eq. 2) seen by a wheel on a speed history.

    Exact discretisation: in distance the filter is a stationary Ornstein–Uhlenbeck
    process, so over a step covering Δs = s(t_{k+1}) − s(t_k) metres
    ``q_{k+1} = e^{−2π·n_c·Δs}·q_k + σ_q·sqrt(1 − e^{−4π·n_c·Δs})·ξ_k``. At constant speed
    this is the frozen-speed formula of REFERENCE.md §2; it stays exact when v
    varies inside a step. q(0) is drawn from the stationary law.

    Returns
    -------
    ndarray, shape (len(t),) or (n_runs, len(t))
        Road heights, m.
    """
    t = np.asarray(t, dtype=float)
    if not (isinstance(n_runs, int | np.integer) and n_runs >= 1):
        raise ParameterError("n_runs", n_runs, "an integer >= 1")
    n_c = check_positive("n_c", n_c)
    sigma = math.sqrt(road_filter_variance(road_class, gain, n_c))
    ds = np.diff(motion.s(t))
    phi = np.exp(-2 * np.pi * n_c * ds)
    std = sigma * np.sqrt(-np.expm1(-4 * np.pi * n_c * ds))
    rng = np.random.default_rng(seed)
    xi = rng.standard_normal((n_runs, t.size))
    q = np.empty((n_runs, t.size))
    q[:, 0] = sigma * xi[:, 0]
    # q_{k+1} = phi_k q_k + std_k xi_k: a first-order recursion, run as one lfilter-free loop
    # over steps (vectorised across runs)
    for k in range(t.size - 1):
        q[:, k + 1] = phi[k] * q[:, k] + std[k] * xi[:, k + 1]
    return q[0] if n_runs == 1 else q
