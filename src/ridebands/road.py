"""ISO 8608 road roughness (layer 2): classes, PSD, one- and two-track spatial profiles, the
left–right coherence, and the filtered-white-noise road of Eq. 2.

Conventions (docs/reference.md §2, §11):

* ``G_d(n) = G_d(n0)·(n/n0)^(−w)``, one-sided displacement PSD in m³ (m² per cycle/m),
  n0 = 0.1 cycles/m, w = 2. Class values are the geometric means of ISO 8608 Table 1
  (class C: 256e-6 m³, the paper's Eq. 1).
* A road description is an :class:`ISORoad` (power law on a band, with a left–right
  coherence model) or a :class:`FilteredNoiseRoad` (Eq. 2). Wherever ridebands takes a road,
  a class letter ``"C"`` means ``ISORoad("C")``.
* Two tracks: for an isotropic surface (Kamash & Robson, J. Sound Vib. 57(1), 1978) with
  w = 2ν the coherence between parallel tracks B apart is the Matérn function
  ``γ(n) = 2^{1−ν}/Γ(ν)·x^ν·K_ν(x)``, x = 2π·n·B (for w = 2: γ = x·K₁(x)), real and
  non-negative. The cross-spectral matrix ``G(n)·Γ(n)`` is factored ``Γ = L·Lᵀ`` (Cholesky)
  for synthesis and for pseudo-excitation.
* A spatial profile is a harmonic superposition
  ``q_j(x) = Re Σ_i c_{j,i}·e^{i2πn_i(x − x_start)}`` with ``c = sqrt(2·G·Δn)·L·e^{iφ}``, made on
  a fine uniform grid by one inverse FFT and read at any x through a periodic cubic spline
  (:class:`RoadProfile`).
* The filtered-white-noise road of Eq. 2 is ``q̇ + 2π·n_c·v(t)·q = K(t)·W(t)`` with
  unit-intensity white noise W. The gain that reproduces ISO 8608 is
  ``K = π·n0·sqrt(2·G_d(n0)·v)`` (``gain="iso"``); the paper prints
  ``n0·sqrt(2π·G_d(n0)·v)`` (``gain="paper"``), which gives 1/π of the ISO PSD.

Examples
--------
>>> from ridebands.road import ISORoad
>>> r = ISORoad("C")
>>> float(r.psd(0.1))
0.000256
>>> round(float(r.coherence_at(0.1, 1.5)), 3)   # two tracks 1.5 m apart, 10 m waves
0.626
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.fft
import scipy.sparse
import scipy.special

from .checks import (
    check_choice,
    check_int,
    check_positive,
    check_real,
    check_seed,
    old_name,
    renamed,
)
from .errors import ParameterError, ParameterTypeError

__all__ = [
    "ISO8608",
    "N0",
    "N_C",
    "class_value",
    "iso8608_psd",
    "isotropic_coherence",
    "ISORoad",
    "FilteredNoiseRoad",
    "as_road",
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
_COHERENCES = ("isotropic", "identical", "independent")


def class_value(road_class: str, level: str = "mean") -> float:
    """G_d(n0) of an ISO 8608 class in m³.

    Parameters
    ----------
    road_class : str
        "A" … "H" (case-insensitive).
    level : {"mean", "lower", "upper"}
        Which value of the class: the geometric mean (default) or a bound.

    Examples
    --------
    >>> class_value("C"), class_value("c", "upper")
    (0.000256, 0.000512)
    """
    if not isinstance(road_class, str):
        raise ParameterTypeError("road_class", road_class, "an ISO 8608 class letter A..H")
    key = road_class.upper()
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

    Examples
    --------
    >>> float(iso8608_psd(1.0, "C"))
    2.56e-06
    """
    try:
        n = np.asarray(n, dtype=float)
    except (TypeError, ValueError):
        raise ParameterTypeError("n", n, "spatial frequencies in cycles/m") from None
    if np.any(~(n > 0)):
        raise ParameterError("n", float(np.nanmin(n)) if np.any(np.isfinite(n)) else "NaN",
                             "spatial frequencies > 0 cycles/m")
    return class_value(road_class, level) * (n / N0) ** (-check_positive("w", w))


def isotropic_coherence(n, separation: float, w: float = 2.0) -> np.ndarray:
    """Coherence of two parallel tracks of an isotropic surface with an n^(−w) spectrum
    (Kamash & Robson 1978): ``2^{1−ν}/Γ(ν)·x^ν·K_ν(x)``, ν = w/2, x = 2π·n·separation.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m.
    separation : float
        Distance between the tracks, m (>= 0; 0 gives 1).
    w : float
        Waviness exponent of the spectrum.

    Examples
    --------
    >>> import numpy as np
    >>> [round(float(c), 3) for c in isotropic_coherence(np.array([0.01, 0.1, 1.0]), 1.5)]
    [0.987, 0.626, 0.0]
    """
    B = check_positive("separation", separation, allow_zero=True)
    nu = check_positive("w", w) / 2.0
    x = 2 * np.pi * np.abs(np.asarray(n, dtype=float)) * B
    with np.errstate(invalid="ignore", over="ignore"):
        g = 2.0 ** (1 - nu) / scipy.special.gamma(nu) * x**nu * scipy.special.kv(nu, x)
    return np.where(x < 1e-12, 1.0, np.where(x > 700, 0.0, np.nan_to_num(g)))


def _coherence_kind(coherence):
    if isinstance(coherence, str):
        return check_choice("coherence", coherence, _COHERENCES)
    c = check_real("coherence", coherence, minimum=0.0, maximum=1.0)
    return c


@dataclass(frozen=True)
class ISORoad:
    """An ISO 8608 road: the power law of a class on a spatial band, and how its tracks
    cohere.

    Parameters
    ----------
    road_class : str
        ISO 8608 class "A" … "H".
    level : {"mean", "lower", "upper"}
        Class value used for G_d(n0) (default the geometric mean).
    waviness : float
        Exponent w (ISO 8608: 2).
    band : (float, float)
        Spatial band, cycles/m (ISO 8608's usual 0.011–11).
    coherence : {"isotropic", "identical", "independent"} or float
        Left–right coherence: the isotropic-surface model (default), identical tracks,
        independent tracks, or a constant correlation in [0, 1].

    Examples
    --------
    >>> r = ISORoad("D", coherence="identical")
    >>> r.G0, float(r.coherence_at(1.0, 1.5))
    (0.001024, 1.0)
    >>> r.profile(100.0, seed=1).n_runs
    1
    """

    road_class: str = "C"
    level: str = "mean"
    waviness: float = 2.0
    band: tuple = (0.011, 11.0)
    coherence: str | float = "isotropic"

    def __post_init__(self):
        if not isinstance(self.road_class, str):
            raise ParameterTypeError("road_class", self.road_class,
                                     "an ISO 8608 class letter A..H")
        object.__setattr__(self, "road_class", self.road_class.upper())
        class_value(self.road_class, self.level)
        object.__setattr__(self, "waviness", check_positive("waviness", self.waviness))
        try:
            lo, hi = self.band
        except (TypeError, ValueError):
            raise ParameterError("band", self.band, "(n_lo, n_hi) in cycles/m") from None
        lo, hi = check_positive("band[0]", lo), check_positive("band[1]", hi)
        if hi <= lo:
            raise ParameterError("band", self.band, "(n_lo, n_hi) with 0 < n_lo < n_hi")
        object.__setattr__(self, "band", (lo, hi))
        object.__setattr__(self, "coherence", _coherence_kind(self.coherence))

    @property
    def G0(self) -> float:
        """G_d(n0) in m³."""
        return class_value(self.road_class, self.level)

    def psd(self, n) -> np.ndarray:
        """One track's G_d(n), m³ (the power law; the band limits the profiles and PEM).

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        """
        return iso8608_psd(n, self.road_class, self.level, self.waviness)

    def coherence_at(self, n, separation: float) -> np.ndarray:
        """Coherence of two tracks ``separation`` m apart at spatial frequencies n.

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        separation : float
            Lateral distance of the tracks, m.
        """
        n = np.asarray(n, dtype=float)
        if float(separation) == 0.0 or self.coherence == "identical":
            return np.ones_like(n)
        if self.coherence == "independent":
            return np.zeros_like(n)
        if self.coherence == "isotropic":
            return isotropic_coherence(n, separation, self.waviness)
        return np.full_like(n, float(self.coherence))

    @renamed(n_realisations="n_runs")
    def profile(self, x_end: float, *, seed: int = 0, x_start: float = -5.0,
                tracks=(0.0,), n_runs: int = 1, first: int = 0,
                oversample: int = 32) -> RoadProfile:
        """Random profile(s) of this road by harmonic superposition with uniform phases.

        Parameters
        ----------
        x_end : float
            Last position needed, m.
        seed : int
            Seed; realisation j uses ``numpy.random.default_rng([seed, j])``, so it does not
            depend on how many are made with it, and its first track is the same as a
            one-track road's.
        x_start : float
            First position needed, m (the rear wheel of a car starting at 0 sits at −L).
        tracks : sequence of float
            Lateral positions of the tracks, m (one by default).
        n_runs : int
            Number of independent profiles held (batched evaluation).
        first : int
            Index of the first realisation held (first … first + K − 1), so that a large
            ensemble can be made in chunks.
        oversample : int
            Grid points per shortest wavelength (accuracy, see :class:`RoadProfile`).
        """
        x_start = check_real("x_start", x_start)
        x_end = check_real("x_end", x_end)
        if not x_end > x_start:
            raise ParameterError("x_end", x_end, f"a position > x_start = {x_start:g} m")
        seed = check_seed("seed", seed)
        K = check_int("n_runs", n_runs, minimum=1)
        first = check_int("first", first, minimum=0)
        oversample = check_int("oversample", oversample, minimum=4)
        y = np.atleast_1d(np.asarray(tracks, dtype=float))
        if y.ndim != 1 or not np.all(np.isfinite(y)):
            raise ParameterError("tracks", tracks, "finite lateral positions in m")
        n_lo, n_hi = self.band
        period = x_end - x_start
        dn = 1.0 / period
        i = np.arange(math.ceil(n_lo * period - 1e-9), math.floor(n_hi * period + 1e-9) + 1)
        i = i[i >= 1]
        if i.size == 0:
            raise ParameterError("x_end", x_end, "a profile long enough to hold a harmonic "
                                 f"in {n_lo:g}–{n_hi:g} cycles/m")
        n = i * dn
        amp = np.sqrt(2.0 * self.psd(n) * dn)
        L = self.factor(n, y)  # (M, T, T)
        T = y.size
        coeffs = np.empty((K, T, n.size), dtype=complex)
        for k, j in enumerate(range(first, first + K)):
            rng = np.random.default_rng([seed, j])
            ph = np.stack([rng.uniform(0, 2 * np.pi, n.size) for _ in range(T)])  # (T, M)
            e = np.exp(1j * ph)
            coeffs[k] = amp * np.einsum("mtc,cm->tm", L, e)
        return RoadProfile(n, coeffs, x_start, x_end, self.road_class, oversample, tuple(y))

    def factor(self, n, tracks) -> np.ndarray:
        """Cholesky factor L(n) of the tracks' coherence matrix Γ(n) = L·Lᵀ, (M, T, T).

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        tracks : array_like
            Lateral positions of the tracks, m.
        """
        n = np.asarray(n, dtype=float)
        y = np.atleast_1d(np.asarray(tracks, dtype=float))
        T = y.size
        Gam = np.empty((n.size, T, T))
        for a in range(T):
            for b in range(T):
                Gam[:, a, b] = self.coherence_at(n, abs(y[a] - y[b]))
        if T == 1:
            return np.ones((n.size, 1, 1))
        # a coherence of 1 (or a Matérn value rounding to it) makes Γ singular: factor by
        # the eigen-decomposition, which stays real and exact for semi-definite Γ
        lam, V = np.linalg.eigh(Gam)
        F = V * np.sqrt(np.clip(lam, 0.0, None))[:, None, :]
        if T == 2:  # the lower-triangular form, so the first track is a one-track road
            g = Gam[:, 0, 1]
            F = np.zeros((n.size, 2, 2))
            F[:, 0, 0] = 1.0
            F[:, 1, 0] = g
            F[:, 1, 1] = np.sqrt(np.clip(1.0 - g * g, 0.0, None))
        return F

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"kind": "iso8608", "class": self.road_class, "level": self.level,
                "waviness": self.waviness, "band": list(self.band),
                "coherence": self.coherence}


@dataclass(frozen=True)
class FilteredNoiseRoad:
    """The filtered-white-noise road of Eq. 2 as a spatial spectrum.

    In distance the filter is a stationary Ornstein–Uhlenbeck process with the one-sided
    spectrum ``G(n) = s·G_d(n0)·n0²/(n² + n_c²)`` (s = 1 for ``gain="iso"``, 1/π for the
    paper's printed gain): the ISO line above n_c, flat below.

    Parameters
    ----------
    level : {"mean", "lower", "upper"}
        Which G_d(n0) of the class's ISO 8608 range.
    road_class : str
        ISO 8608 class.
    gain : {"iso", "paper"}
        Which gain K of Eq. 2 (see :func:`filter_gain`).
    n_c : float
        Cut-off spatial frequency, cycles/m.
    band : (float, float)
        Spatial band of the statistics, cycles/m. The default 1e-4–2e4 keeps what a start
        from rest needs (at 0.01 s the wheel hop sits at n ≈ 400 cycles/m).
    correlation : float
        Correlation of two tracks (constant in n; the isotropic coherence has no finite
        shaping filter), default 1: identical tracks, the paper's one-track model.

    Examples
    --------
    >>> r = FilteredNoiseRoad("C")
    >>> round(r.variance, 6)   # π·n0²·G_d(n0)/(2·n_c)
    0.000402
    """

    road_class: str = "C"
    gain: str = "iso"
    n_c: float = N_C
    band: tuple = (1e-4, 2e4)
    correlation: float = 1.0
    level: str = "mean"

    def __post_init__(self):
        if not isinstance(self.road_class, str):
            raise ParameterTypeError("road_class", self.road_class,
                                     "an ISO 8608 class letter A..H")
        object.__setattr__(self, "road_class", self.road_class.upper())
        class_value(self.road_class, self.level)
        check_choice("gain", self.gain, ("iso", "paper"))
        object.__setattr__(self, "n_c", check_positive("n_c", self.n_c))
        lo, hi = self.band
        lo, hi = check_positive("band[0]", lo), check_positive("band[1]", hi)
        if hi <= lo:
            raise ParameterError("band", self.band, "(n_lo, n_hi) with 0 < n_lo < n_hi")
        object.__setattr__(self, "band", (lo, hi))
        object.__setattr__(self, "correlation",
                           check_real("correlation", self.correlation, minimum=0.0,
                                      maximum=1.0))

    @property
    def G0(self) -> float:
        """G_d(n0) of the class, m³."""
        return class_value(self.road_class, self.level)

    @property
    def scale(self) -> float:
        """1 for the ISO gain, 1/π for the paper's."""
        return 1.0 if self.gain == "iso" else 1.0 / math.pi

    @property
    def variance(self) -> float:
        """Stationary variance, m² (independent of speed)."""
        return road_filter_variance(self.road_class, self.gain, self.n_c)

    def psd(self, n) -> np.ndarray:
        """G(n) = s·G_d(n0)·n0²/(n² + n_c²), m³.

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        """
        n = np.asarray(n, dtype=float)
        return self.scale * self.G0 * N0**2 / (n * n + self.n_c**2)

    def coherence_at(self, n, separation: float) -> np.ndarray:
        """The constant correlation (1 at zero separation).

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        separation : float
            Lateral distance of the tracks, m.
        """
        n = np.asarray(n, dtype=float)
        return np.ones_like(n) if float(separation) == 0 else np.full_like(n, self.correlation)

    def factor(self, n, tracks) -> np.ndarray:
        """Factor of the tracks' (constant) correlation matrix, (M, T, T).

        Parameters
        ----------
        n : array_like
            Spatial frequencies, cycles/m.
        tracks : array_like
            Lateral positions of the tracks, m.
        """
        return ISORoad.factor(self, n, tracks)

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"kind": "filtered_noise", "class": self.road_class, "gain": self.gain,
                "n_c": self.n_c, "band": list(self.band), "correlation": self.correlation}


def as_road(road, field: str = "road"):
    """A road description from a class letter (``"C"`` → ``ISORoad("C")``) or a road object.

    Parameters
    ----------
    road : str, ISORoad or FilteredNoiseRoad
        A class letter "A"–"H" or a road object (returned as is).
    field : str
        Name used in the error message.

    Examples
    --------
    >>> as_road("b")
    ISORoad(road_class='B', level='mean', waviness=2.0, band=(0.011, 11.0), coherence='isotropic')
    """
    if isinstance(road, ISORoad | FilteredNoiseRoad):
        return road
    if isinstance(road, str):
        return ISORoad(road)
    raise ParameterTypeError(field, road, "an ISO 8608 class letter, an ISORoad or a "
                             "FilteredNoiseRoad")


class RoadProfile:
    """Seeded spatial road profile(s) — one or several realisations of one or more tracks —
    made by harmonic superposition.

    Use :meth:`ISORoad.profile` (or :meth:`iso8608`) to make one. The profile is periodic
    with period ``x_end − x_start``; heights outside ``[x_start, x_end]`` are an error.

    Accuracy: heights are the exact harmonic sum at grid points spaced
    ``1/(oversample·n_max)`` and the periodic interpolating cubic spline between them
    (B-spline coefficients straight from the spectrum). With the default ``oversample=32`` the
    relative RMS difference from the direct harmonic sum (:meth:`harmonic_sum`) is below
    1e-6 (tested); slopes, from their own FFT and spline, below 1e-5.

    Parameters
    ----------
    n : ndarray, shape (M,)
        Harmonic spatial frequencies, integer multiples of 1/(x_end − x_start), cycles/m.
    coeffs : ndarray, shape (M,), (K, M) or (K, T, M), complex
        Complex amplitudes of K realisations of T tracks:
        ``q_{k,j}(x) = Re Σ_i coeffs[k, j, i]·exp(2πi·n_i·(x − x_start))``, m.
    x_start, x_end : float
        Extent of the profile, m.
    road_class : str, optional
        ISO class it was made for (for labels).
    oversample : int
        Grid points per shortest wavelength.
    tracks : tuple of float
        Lateral positions of the tracks, m.

    Examples
    --------
    >>> p = RoadProfile.iso8608("C", 100.0, seed=2)
    >>> p.height([0.0, 10.0]).shape
    (2,)
    >>> q = ISORoad("C").profile(100.0, tracks=(0.75, -0.75), n_runs=3)
    >>> q.height([0.0, 10.0], track=1).shape
    (3, 2)
    """

    def __init__(self, n, coeffs, x_start: float, x_end: float, road_class: str | None = None,
                 oversample: int = 32, tracks=None):
        self.n = np.asarray(n, dtype=float)
        c = np.asarray(coeffs, dtype=complex)
        if c.ndim == 1:
            c = c[None, None, :]
        elif c.ndim == 2:
            c = c[:, None, :]
        self.coeffs = c
        self.tracks = tuple(tracks) if tracks is not None else tuple(
            float(j) for j in range(c.shape[1]))
        if len(self.tracks) != c.shape[1]:
            raise ParameterError("tracks", self.tracks, f"{c.shape[1]} lateral positions")
        self.x_start, self.x_end = float(x_start), float(x_end)
        self.period = self.x_end - self.x_start
        self.road_class = road_class
        self.oversample = int(oversample)
        self._index = np.rint(self.n * self.period).astype(np.int64)
        if not np.allclose(self._index, self.n * self.period, rtol=0, atol=1e-6):
            raise ParameterError("n", "off-grid", "multiples of 1/(x_end - x_start)")
        n_max = float(self.n.max())
        self.n_grid = int(scipy.fft.next_fast_len(
            max(int(math.ceil(self.period * n_max * self.oversample)), 2 * self._index.max() + 2),
            real=True))
        self.dx = self.period / self.n_grid
        self._coef: dict[int, np.ndarray] = {}

    @classmethod
    @renamed(n_realisations="n_runs")
    def iso8608(cls, road_class: str = "C", x_end: float = 200.0, *, seed: int = 0,
                x_start: float = -5.0, n_min: float = 0.011, n_max: float = 11.0,
                n_runs: int = 1, level: str = "mean", oversample: int = 32,
                first: int = 0) -> RoadProfile:
        """One-track ISO 8608 profile(s): ``ISORoad(road_class, level, band=(n_min, n_max))
        .profile(...)``; see :meth:`ISORoad.profile` for the parameters.

        Parameters
        ----------
        road_class : str
        x_end : float
        seed : int
        x_start : float
        n_min, n_max : float
            Spatial band, cycles/m.
        n_runs : int
        level : {"mean", "lower", "upper"}
        oversample : int
        first : int
        """
        return ISORoad(road_class, level=level, band=(n_min, n_max)).profile(
            x_end, seed=seed, x_start=x_start, n_runs=n_runs, first=first,
            oversample=oversample)

    @property
    def n_runs(self) -> int:
        """Number of realisations K."""
        return self.coeffs.shape[0]

    @property
    def n_realisations(self) -> int:
        """Old name of :attr:`n_runs` (goes in the next release)."""
        old_name("n_realisations", "n_runs")
        return self.n_runs

    @property
    def n_tracks(self) -> int:
        """Number of tracks T."""
        return self.coeffs.shape[1]

    def _bspline(self, derivative: int) -> np.ndarray:
        """Periodic cubic B-spline coefficients (K, T, N) interpolating the grid samples.

        On a uniform periodic grid the interpolation condition
        ``y_j = (c_{j−1} + 4c_j + c_{j+1})/6`` is a circular convolution, so the coefficients
        follow from the spectrum directly: C_k = Y_k·6/(4 + 2cos(2πk/N)).
        """
        if derivative not in self._coef:
            c = self.coeffs * (2j * np.pi * self.n) ** derivative
            X = np.zeros(c.shape[:2] + (self.n_grid // 2 + 1,), dtype=complex)
            k = self._index
            prefilter = 6.0 / (4.0 + 2.0 * np.cos(2 * np.pi * k / self.n_grid))
            X[..., k] = c * (self.n_grid / 2.0) * prefilter
            self._coef[derivative] = scipy.fft.irfft(X, self.n_grid, axis=-1)
        return self._coef[derivative]

    def _check_x(self, x) -> np.ndarray:
        try:
            x = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("x", x, "positions in m") from None
        if x.size and not np.all(np.isfinite(x)):
            raise ParameterError("x", "NaN or inf", "finite positions in m")
        if x.size and (x.min() < self.x_start - 1e-9 or x.max() > self.x_end + 1e-9):
            bad = x.min() if x.min() < self.x_start - 1e-9 else x.max()
            raise ParameterError("x", float(bad), f"positions within the profile "
                                 f"[{self.x_start:g}, {self.x_end:g}] m")
        return x

    def _track(self, track) -> int:
        return check_int("track", track, minimum=0, maximum=self.n_tracks - 1)

    def _evaluate(self, x, derivative: int, track: int) -> np.ndarray:
        x = self._check_x(x)
        c = self._bspline(derivative)[:, self._track(track)]
        u = (x.ravel() - self.x_start) / self.dx
        i = np.floor(u)
        f = u - i
        w = np.empty((u.size, 4))
        w[:, 3] = f * f * f / 6.0
        w[:, 0] = (1.0 - f) ** 3 / 6.0
        w[:, 1] = 2.0 / 3.0 - f * f * (1.0 - f / 2.0)
        w[:, 2] = 1.0 - w[:, 0] - w[:, 1] - w[:, 3]
        # the four basis weights of every position as a sparse (positions × grid) matrix,
        # applied to all realisations at once (row by row: a realisation is bitwise the same
        # in any batch); the grid is periodic
        cols = i.astype(np.int64)[:, None] + np.arange(-1, 3)
        cols[cols < 0] += self.n_grid
        cols[cols >= self.n_grid] -= self.n_grid
        basis = scipy.sparse.csr_matrix((w.ravel(), cols.ravel(), np.arange(0, w.size + 1, 4)),
                                        shape=(u.size, self.n_grid))
        out = (basis @ c.T).T.reshape((self.n_runs,) + x.shape)
        return out[0] if self.n_runs == 1 else out

    def height(self, x, track: int = 0) -> np.ndarray:
        """Road height q(x), m, at positions ``x`` (m) of one track, vectorised.

        Returns an array shaped like ``x`` (one realisation) or ``(K, *x.shape)``.

        Parameters
        ----------
        x : array_like
            Positions along the road, m.
        track : int
            Which track (0 = left; 1 = right for a two-track profile).
        """
        return self._evaluate(x, 0, track)

    def slope(self, x, track: int = 0) -> np.ndarray:
        """Road slope dq/dx (m/m) at ``x`` (m); a wheel at speed v sees q̇ = v·dq/dx.

        Parameters
        ----------
        x : array_like
            Positions along the road, m.
        track : int
            Which track.
        """
        return self._evaluate(x, 1, track)

    def harmonic_sum(self, x, derivative: int = 0, track: int = 0) -> np.ndarray:
        """The direct harmonic sum at ``x`` (the reference for :meth:`height`); O(len(x)·M).

        Parameters
        ----------
        x : array_like
            Positions along the road, m.
        derivative : int
            0 for the height, 1 for the slope.
        track : int
            Which track.
        """
        x = self._check_x(x)
        c = self.coeffs[:, self._track(track)] * (2j * np.pi * self.n) ** derivative
        out = np.empty((self.n_runs, x.size))
        xr = x.ravel() - self.x_start
        for j in range(0, x.size, 4096):
            e = np.exp(2j * np.pi * np.outer(self.n, xr[j:j + 4096]))
            out[:, j:j + 4096] = (c @ e).real
        out = out.reshape((self.n_runs,) + x.shape)
        return out[0] if self.n_runs == 1 else out

    def grid(self, track: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The FFT grid positions (m) and the exact heights (m) the spline interpolates.

        Parameters
        ----------
        track : int
            Which track.
        """
        X = np.zeros((self.n_runs, self.n_grid // 2 + 1), dtype=complex)
        X[:, self._index] = self.coeffs[:, self._track(track)] * (self.n_grid / 2.0)
        y = scipy.fft.irfft(X, self.n_grid, axis=-1)
        x = self.x_start + self.dx * np.arange(self.n_grid)
        return x, (y[0] if self.n_runs == 1 else y)

    def pade_delayed(self, wheelbase: float) -> RoadProfile:
        """The paper's Padé rear-wheel road (Eq. 14) as a spatial profile.

        In distance (ds = v·dt) Eq. 14 is the speed-independent filter
        ``(1 − iπnL)/(1 + iπnL)``: the first-order Padé form of the delay e^{−i2πnL}.
        Its periodic steady state is this profile; ``q_r(t) = pade.height(s(t))``.

        Parameters
        ----------
        wheelbase : float
            L, m.
        """
        L = check_positive("wheelbase", wheelbase)
        p = (1 - 1j * np.pi * self.n * L) / (1 + 1j * np.pi * self.n * L)
        return RoadProfile(self.n, self.coeffs * p, self.x_start, self.x_end, self.road_class,
                           self.oversample, self.tracks)

    def realisation(self, j: int) -> RoadProfile:
        """One realisation of a batch, as its own profile.

        Parameters
        ----------
        j : int
            Index of the realisation in this batch.
        """
        j = check_int("j", j, minimum=0, maximum=self.n_runs - 1)
        return RoadProfile(self.n, self.coeffs[j:j + 1], self.x_start, self.x_end,
                           self.road_class, self.oversample, self.tracks)

    def __repr__(self) -> str:
        return (f"RoadProfile(class={self.road_class!r}, x=[{self.x_start:g}, {self.x_end:g}] m, "
                f"harmonics={self.n.size}, tracks={self.n_tracks}, "
                f"realisations={self.n_runs})")


# -- the filtered-white-noise road of Eq. 2 ------------------------------------------------------

def filter_gain(v, road_class: str = "C", gain: str = "iso") -> np.ndarray:
    """Gain K(v) of Eq. 2 in m/√s for unit-intensity white noise.

    ``gain="iso"``: K = π·n0·sqrt(2·G_d(n0)·v) (reproduces ISO 8608).
    ``gain="paper"``: the paper's printed A(t) = n0·sqrt(2π·G_d(n0)·v), 1/π of the ISO PSD.

    Parameters
    ----------
    v : array_like
        Speed, m/s (>= 0).
    road_class : str
        ISO 8608 class.
    gain : {"iso", "paper"}

    Examples
    --------
    >>> round(float(filter_gain(20.0, "C")), 5)
    0.03179
    """
    check_choice("gain", gain, ("iso", "paper"))
    v = np.asarray(v, dtype=float)
    if np.any(~(v >= 0)):
        raise ParameterError("v", float(np.nanmin(v)) if np.any(np.isfinite(v)) else "NaN",
                             "speeds >= 0 m/s")
    G0 = class_value(road_class)
    if gain == "iso":
        return np.pi * N0 * np.sqrt(2.0 * G0 * v)
    return N0 * np.sqrt(2.0 * np.pi * G0 * v)


def road_filter_variance(road_class: str = "C", gain: str = "iso", n_c: float = N_C) -> float:
    """Stationary variance of the filtered-noise road (independent of speed), m².

    ``π·n0²·G_d(n0)/(2·n_c)`` for the ISO gain; 1/π of it for the paper's gain.

    Parameters
    ----------
    road_class : str
    gain : {"iso", "paper"}
    n_c : float
        Cut-off spatial frequency, cycles/m.

    Examples
    --------
    >>> round(road_filter_variance("C") ** 0.5, 4)   # σ_q ≈ 20 mm
    0.0201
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

    Examples
    --------
    >>> road_filter(20.0).A
    array([[-1.25663706]])
    """
    v = check_positive("v", v, allow_zero=True)
    n_c = check_positive("n_c", n_c)
    K = float(filter_gain(v, road_class, gain))
    return control.ss([[-2 * np.pi * n_c * v]], [[K]], [[1.0]], [[0.0]],
                      inputs=["w"], outputs=["q"], states=["q"], name="road_filter")


def filtered_noise_road(motion, t, road_class: str = "C", *, seed: int = 0, n_runs: int = 1,
                        gain: str = "iso", n_c: float = N_C) -> np.ndarray:
    """Samples of the filtered-white-noise road (Eq. 2) seen by a wheel on a speed history.

    Exact discretisation: in distance the filter is a stationary Ornstein–Uhlenbeck
    process, so over a step covering Δs = s(t_{k+1}) − s(t_k) metres
    ``q_{k+1} = e^{−2π·n_c·Δs}·q_k + σ_q·sqrt(1 − e^{−4π·n_c·Δs})·ξ_k``. At constant speed
    this is the frozen-speed formula of docs/reference.md §2; it stays exact when v varies inside
    a step. q(0) is drawn from the stationary law.

    Parameters
    ----------
    motion : SpeedProfile
    t : array_like
        Increasing times, s.
    road_class : str
    seed : int
    n_runs : int
        Independent realisations.
    gain : {"iso", "paper"}
    n_c : float

    Returns
    -------
    ndarray, shape (len(t),) or (n_runs, len(t))
        Road heights, m.

    Examples
    --------
    >>> from ridebands.motion import ConstantSpeed
    >>> filtered_noise_road(ConstantSpeed(20.0), [0.0, 0.1, 0.2], n_runs=2).shape
    (2, 3)
    """
    import scipy.signal

    t = np.asarray(t, dtype=float)
    n_runs = check_int("n_runs", n_runs, minimum=1)
    seed = check_seed("seed", seed)
    n_c = check_positive("n_c", n_c)
    sigma = math.sqrt(road_filter_variance(road_class, gain, n_c))
    ds = np.diff(motion.s(t))
    phi = np.exp(-2 * np.pi * n_c * ds)
    std = sigma * np.sqrt(-np.expm1(-4 * np.pi * n_c * ds))
    xi = np.random.default_rng(seed).standard_normal((n_runs, t.size))
    q = np.empty((n_runs, t.size))
    q[:, 0] = sigma * xi[:, 0]
    if phi.size and np.ptp(phi) == 0.0 and np.ptp(std) == 0.0:  # constant step: one lfilter
        zi = (phi[0] * q[:, :1])
        q[:, 1:] = scipy.signal.lfilter([1.0], [1.0, -phi[0]], std[0] * xi[:, 1:], axis=-1,
                                        zi=zi)[0]
    else:
        for k in range(t.size - 1):  # q_{k+1} = phi_k q_k + std_k xi_k, vectorised over runs
            q[:, k + 1] = phi[k] * q[:, k] + std[k] * xi[:, k + 1]
    return q[0] if n_runs == 1 else q
