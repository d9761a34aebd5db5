"""Time–frequency analysis and tracking of the dynamic frequency domain (DFD; paper §3, Fig. 10).

* :func:`spectrogram` — one-sided PSD over time by ``scipy.signal.ShortTimeFFT``.
* :func:`cwt` — a complex-Morlet scalogram through PyWavelets (the ``wavelets`` extra).
* :func:`from_epsd` — the evolutionary PSD of :func:`ridebands.stochastic.pem`, free of
  single-realisation noise.
* :func:`track_band` — the DFD: a ridge of the (ISO-weighted) time–frequency power, tracked
  with a penalty on jumps, and the band around it, as a :class:`DynamicBand`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.signal

from .checks import check_choice, check_finite_array, check_int, check_positive
from .comfort import weighting_magnitude
from .errors import ParameterError, ParameterTypeError

__all__ = ["TimeFrequency", "DynamicBand", "spectrogram", "cwt", "from_epsd", "track_band",
           "band_at_speed", "dfd_band"]


@dataclass
class TimeFrequency:
    """A time–frequency power distribution.

    Attributes
    ----------
    t : ndarray (K,)
        Times, s.
    f : ndarray (F,)
        Frequencies, Hz (ascending).
    power : ndarray (F, K)
        One-sided PSD at (f, t), signal units²/Hz.
    source : str
        "realisation" (STFT), "cwt" or "epsd".
    speed : ndarray (K,), optional
        Vehicle speed at each time, m/s.
    info : dict
        How it was computed (window, hop, wavelet, …).

    Examples
    --------
    >>> import numpy as np
    >>> tfr = spectrogram(np.random.default_rng(0).standard_normal(20000), 1000.0)
    >>> tfr.power.shape == (tfr.f.size, tfr.t.size), tfr.source
    (True, 'realisation')
    """

    t: np.ndarray
    f: np.ndarray
    power: np.ndarray
    source: str
    speed: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def weighted(self, name: str | None) -> TimeFrequency:
        """The power weighted by abs(W(j2πf))² of ISO 2631-1 weighting ``name`` (None: as is).

        Parameters
        ----------
        name : {"Wk", "Wd", "We", "Wf"} or None
        """
        if name is None:
            return self
        w2 = weighting_magnitude(name, self.f) ** 2
        return TimeFrequency(self.t, self.f, self.power * w2[:, None], self.source, self.speed,
                             {**self.info, "weighting": name})

    def plot(self, ax=None, band: DynamicBand | None = None, fmax: float | None = None,
             db: bool = True):
        """Heat map of the power over (t, f), optionally with a tracked band drawn on it
        (:func:`ridebands.plotting.plot_time_frequency`).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Draw into these axes (a new figure by default).
        band : DynamicBand, optional
            Drawn over the map.
        fmax : float, optional
            Highest frequency shown, Hz.
        db : bool
            Power in dB.
        """
        from .plotting import plot_time_frequency

        return plot_time_frequency(self, band=band, fmax=fmax, db=db, ax=ax)[1]


@dataclass
class DynamicBand:
    """The dynamic frequency domain: the band where the (weighted) response is strongest, at
    each time.

    Attributes
    ----------
    t, f_peak, f_lo, f_hi : ndarray
        Times (s) and the ridge frequency and band edges (Hz).
    level : ndarray
        Weighted PSD at the ridge.
    power : ndarray
        Weighted power inside the band (∫ PSD df over [f_lo, f_hi]).
    rule : str
        "half-power" or "energy" (see :func:`track_band`).
    weighting : str or None
        The ISO 2631-1 weighting applied before tracking.
    speed : ndarray, optional
        Vehicle speed at each time, m/s.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 20, 1e-3)
    >>> x = np.sin(2 * np.pi * 5.0 * t) + 0.1 * np.random.default_rng(0).standard_normal(t.size)
    >>> b = track_band(spectrogram(x, 1000.0), weighting=None)
    >>> bool(np.all(np.abs(b.f_peak - 5.0) < 0.5))
    True
    """

    t: np.ndarray
    f_peak: np.ndarray
    f_lo: np.ndarray
    f_hi: np.ndarray
    level: np.ndarray
    power: np.ndarray
    rule: str = "half-power"
    weighting: str | None = "Wk"
    speed: np.ndarray | None = None

    def summary(self) -> dict:
        """The band over the manoeuvre: power-weighted medians of f_lo, f_hi and f_peak.

        Moments where the body vibrates most count most; this is the band a controller
        aimed at the DFD should target. Slices without power (NaN) are left out.
        """
        ok = np.isfinite(self.f_peak)
        w = np.maximum(self.power[ok], 0.0)
        return {"f_lo": _weighted_median(self.f_lo[ok], w),
                "f_hi": _weighted_median(self.f_hi[ok], w),
                "f_center": _weighted_median(self.f_peak[ok], w)}

    def to_dict(self, max_points: int = 200) -> dict:
        """JSON-ready: the band at up to ``max_points`` evenly spaced times and its summary.

        Parameters
        ----------
        max_points : int
            Most times kept.
        """
        idx = np.unique(np.linspace(0, self.t.size - 1, min(max_points, self.t.size))
                        .round().astype(int))
        def clean(a):
            return [None if not np.isfinite(x) else float(x) for x in a[idx]]

        return {"t": self.t[idx].tolist(), "f_peak": clean(self.f_peak),
                "f_lo": clean(self.f_lo), "f_hi": clean(self.f_hi), "summary": self.summary()}

    def plot(self, ax=None, speed: bool = True):
        """The peak-frequency trend with the band shaded (and the speed on a second axis;
        :func:`ridebands.plotting.plot_band`).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Draw into these axes (a new figure by default).
        speed : bool
            The speed on a second axis, when known.
        """
        from .plotting import plot_band

        return plot_band(self, speed=speed, ax=ax)[1]


def _weighted_median(x, w) -> float:
    order = np.argsort(x)
    c = np.cumsum(w[order])
    if c[-1] <= 0:
        return float(np.median(x))
    return float(x[order][np.searchsorted(c, 0.5 * c[-1])])


def _check_signal(x, fs):
    x = np.asarray(x, dtype=float)
    fs = check_positive("fs", fs)
    if x.ndim != 1:
        raise ParameterError("signal", f"shape {x.shape}", "a 1-D signal")
    if not np.all(np.isfinite(x)):
        raise ParameterError("signal", "NaN or inf", "finite samples")
    return x, fs


def spectrogram(x, fs: float, *, window: float = 2.0, hop: float = 0.1,
                mfft: int | None = None, t0: float = 0.0, speed=None) -> TimeFrequency:
    """One-sided PSD over time by ``scipy.signal.ShortTimeFFT`` with a Hann window.

    Parameters
    ----------
    fs : float
        Sampling rate, Hz.
    x : array_like
        Signal sampled at ``fs`` Hz.
    window : float
        Window length, s. The trade-off: frequency resolution ≈ 2/window Hz (Hann main lobe
        half-width), time resolution ≈ window/2. The default 2 s separates the body modes
        (0.8–0.9 Hz) from the wheel hop (8.3–8.5 Hz) with room to spare and follows a speed
        change of 2 m/s² over ±1 s; body modes closer than ~1 Hz need a longer window.
    hop : float
        Time between slices, s.
    mfft : int, optional
        FFT length (zero padding interpolates the spectrum; default: next power of two of 8
        windows).
    t0 : float
        Time of the first sample, s.
    speed : callable or array, optional
        Speed at the slice times (a SpeedProfile's ``v`` or samples at the signal's times).

    Only slices whose window lies wholly inside the signal are kept.

    Examples
    --------
    >>> import numpy as np
    >>> tfr = spectrogram(np.random.default_rng(0).standard_normal(20000), 100.0)
    >>> round(float(np.mean(tfr.power[(tfr.f > 1) & (tfr.f < 40)])), 3)   # white: 2/fs per Hz
    0.02
    """
    x, fs = _check_signal(x, fs)
    nwin = int(round(check_positive("window", window) * fs))
    nhop = max(1, int(round(check_positive("hop", hop) * fs)))
    if nwin < 4 or x.size < nwin:
        raise ParameterError("signal", f"{x.size} samples", f"at least one window ({nwin} "
                             f"samples = {window} s at {fs} Hz)")
    mfft = mfft or 2 ** math.ceil(math.log2(8 * nwin))
    stft = scipy.signal.ShortTimeFFT(scipy.signal.windows.hann(nwin, sym=False), nhop, fs,
                                     mfft=mfft, fft_mode="onesided2X", scale_to="psd")
    # slice p's window starts at p·hop − m_num_mid: only those wholly inside are kept
    p = np.arange(stft.p_min, stft.p_max(x.size))
    start = p * nhop - stft.m_num_mid
    keep = (start >= 0) & (start + nwin <= x.size)
    if not keep.any():
        longest = (x.size - nwin + stft.m_num_mid) / fs
        raise ParameterError("hop", hop, f"at most {longest:g} s: no slice's {window:g} s "
                             f"window lies wholly inside the {x.size / fs:g} s signal")
    P = stft.spectrogram(x)[:, keep]  # of slices p_min … p_max - 1
    t = t0 + stft.t(x.size)[keep]
    sp = _speed_at(speed, t, t0, fs, x.size)
    return TimeFrequency(t, stft.f, P, "realisation", sp,
                         {"window_s": window, "hop_s": hop, "mfft": mfft})


def _speed_at(speed, t, t0, fs, n):
    if speed is None:
        return None
    if callable(speed):
        return np.asarray(speed(t), dtype=float)
    sp = np.asarray(speed, dtype=float)
    return np.interp(t, t0 + np.arange(n) / fs, sp)


def cwt(x, fs: float, f, *, wavelet: str = "cmor1.5-1.0", t0: float = 0.0, speed=None,
        decimate: int = 10) -> TimeFrequency:
    """Complex-Morlet scalogram through PyWavelets (``pip install "ridebands[wavelets]"``),
    calibrated to a one-sided PSD (units²/Hz) so that CWT and STFT band powers compare.

    Calibration: at each scale a the squared coefficients are multiplied by
    ``c(a) = 2/(fs·Σ_k |h_a[k]|²)``, with h_a the discrete filter PyWavelets applies at that
    scale (its response to a unit impulse). For white noise of one-sided PSD S0 the expected
    value of c(a)·abs(W)² is then exactly S0 at every scale (tested within 5 % from 1 to 40 Hz);
    for a coloured signal it is the PSD smoothed by the wavelet's band, whose relative width
    is fixed (time resolution ∝ sqrt(B)/f, frequency resolution ∝ f/sqrt(B), B the bandwidth
    parameter, 1.5 here).

    Parameters
    ----------
    x : array_like
        Signal sampled at ``fs`` Hz.
    fs : float
        Sampling rate, Hz.
    f : array_like
        Analysis frequencies, Hz, in (0, fs/2).
    wavelet : str
        PyWavelets complex-Morlet name.
    t0 : float
        Time of the first sample, s.
    speed : callable or array, optional
        Speed at the slice times.
    decimate : int
        Keep every ``decimate``-th time.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal(20000)      # PSD 2/fs = 0.01 per Hz
    >>> P = cwt(x, 200.0, [5.0, 20.0]).power
    >>> [round(float(v), 2) for v in P[:, 50:-50].mean(axis=1)]
    [0.01, 0.01]
    """
    try:
        import pywt
    except ImportError:
        raise ParameterError("cwt", "PyWavelets missing",
                             'the wavelets extra: pip install "ridebands[wavelets]"') from None
    x, fs = _check_signal(x, fs)
    decimate = check_int("decimate", decimate, minimum=1)
    f = np.atleast_1d(check_finite_array("f", f))
    if f.ndim != 1 or f.size == 0:
        raise ParameterError("f", f"shape {f.shape}", "a non-empty list of frequencies, Hz")
    bad = np.flatnonzero((f <= 0) | (f >= fs / 2))
    if bad.size:
        raise ParameterError("f", float(f[bad[0]]), f"frequencies in (0, {fs / 2:g}) Hz "
                             "(below Nyquist)")
    _check_wavelet(pywt, wavelet)
    scales = pywt.central_frequency(wavelet) * fs / f
    coef, _ = pywt.cwt(x, scales, wavelet, sampling_period=1 / fs, method="fft")
    P = np.abs(coef) ** 2 * _cwt_calibration(pywt, scales, wavelet, fs)[:, None]
    P = P[:, ::decimate]
    t = t0 + np.arange(x.size)[::decimate] / fs
    return TimeFrequency(t, f, P, "cwt", _speed_at(speed, t, t0, fs, x.size),
                         {"wavelet": wavelet, "calibration": "white-noise PSD per scale"})


def _check_wavelet(pywt, wavelet) -> None:
    """A complex-Morlet name ``cmorB-C`` (B the bandwidth, C the centre frequency) that
    PyWavelets knows: the calibration and the docs are for that family."""
    import re

    ok = isinstance(wavelet, str) and re.fullmatch(r"cmor\d+(\.\d*)?-\d+(\.\d*)?", wavelet)
    if ok:
        try:
            ok = pywt.ContinuousWavelet(wavelet).complex_cwt
        except ValueError:
            ok = False
    if not ok:
        raise ParameterError("wavelet", wavelet, "a complex-Morlet name 'cmorB-C' (bandwidth B, "
                             "centre frequency C, e.g. 'cmor1.5-1.0')")


def _cwt_calibration(pywt, scales, wavelet, fs):
    """2/(fs·Σ|h_a|²) per scale, from PyWavelets' response to a unit impulse."""
    n = int(2 * np.ceil(12 * np.max(scales))) + 1
    imp = np.zeros(n)
    imp[n // 2] = 1.0
    h, _ = pywt.cwt(imp, scales, wavelet, sampling_period=1 / fs, method="fft")
    return 2.0 / (fs * np.sum(np.abs(h) ** 2, axis=1))


def from_epsd(epsd, name: str, f) -> TimeFrequency:
    """A :class:`TimeFrequency` from the evolutionary PSD of :func:`ridebands.stochastic.pem`.

    Parameters
    ----------
    epsd : ridebands.stochastic.EvolutionarySpectrum
        PEM's evolutionary spectrum.
    name : str
        Output name.
    f : array_like
        Temporal frequencies, Hz.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> r = rb.stochastic.pem(rb.quarter_car_model(), "C", rb.ConstantSpeed(20.0),
    ...                       np.linspace(0, 1, 6), outputs=["z_s_ddot"])
    >>> tfr = from_epsd(r.epsd, "z_s_ddot", np.arange(0.5, 20.0, 0.5))
    >>> tfr.power.shape, tfr.source
    ((39, 6), 'epsd')
    """
    if name not in epsd.density:
        raise ParameterError("output", name, "an output of the evolutionary spectrum: "
                             + ", ".join(epsd.density))
    f = np.asarray(f, dtype=float)
    return TimeFrequency(epsd.t, f, epsd.psd(name, f), "epsd", epsd.speed)


def track_band(tfr: TimeFrequency, *, weighting: str | None = "Wk", fmin: float = 0.5,
               fmax: float = 20.0, rule: str = "half-power", energy: float = 0.5,
               jump_penalty: float = 1.0) -> DynamicBand:
    """Track the dynamic frequency domain of a time–frequency distribution.

    1. Weight the power by abs(W(j2πf))² (ISO 2631-1; ``None`` for none) and keep [fmin, fmax].
    2. Ridge: the path of frequency bins f_k(t) maximising
       ``Σ_t ln P(f_k(t), t) − jump_penalty·Σ_t |f_k(t) − f_k(t−1)|`` (Viterbi). A jump of Δf Hz
       between slices must be paid for by a power gain of e^{jump_penalty·Δf}. With the default
       1/Hz the periodogram noise of one realisation (a factor of a few, bin to bin) cannot
       make the ridge flicker by more than about a hertz, while a lasting change of dominance
       still moves it: a move from the wheel hop (8.4 Hz) to the body modes (0.9 Hz) costs
       e^{7.5}, repaid within a second of slices at 0.1 s hop if the body peak is 3× stronger.
       On evolutionary spectra (no noise) the penalty only breaks ties. The ridge frequency is
       refined by a parabola through the log-power of the three bins around it.
    3. Band around the ridge: ``rule="half-power"`` — where the power stays above half the ridge
       power, edges interpolated; ``rule="energy"`` — grown from the ridge, one bin at a time
       towards the larger neighbour, until it holds the fraction ``energy`` of the power in
       [fmin, fmax].

    Parameters
    ----------
    tfr : TimeFrequency
        The time–frequency distribution (unweighted).
    weighting : {"Wk", "Wd", "We", "Wf"} or None
        ISO 2631-1 weighting applied before tracking.
    fmin, fmax : float
        Frequency range searched, Hz.
    rule : {"half-power", "energy"}
        How the band is grown around the ridge (step 3).
    energy : float
        Fraction of the power held by an ``"energy"`` band.
    jump_penalty : float
        Cost of a ridge jump, 1/Hz (step 2).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 20, 1e-3)
    >>> x = np.sin(2 * np.pi * (1.0 + 0.2 * t) * t)   # a chirp from 1 Hz up to 9 Hz
    >>> b = track_band(spectrogram(x, 1000.0), weighting=None)
    >>> bool(b.f_peak[-1] > b.f_peak[0])
    True
    """
    if not isinstance(tfr, TimeFrequency):
        raise ParameterTypeError("tfr", tfr, "a ridebands.timefreq.TimeFrequency (from "
                                 "spectrogram, cwt or from_epsd)")
    check_choice("rule", rule, ("half-power", "energy"))
    fmin = check_positive("fmin", fmin, allow_zero=True)
    fmax = check_positive("fmax", fmax)
    if fmin >= fmax:
        raise ParameterError("fmin", fmin, f"< fmax = {fmax} Hz")
    if not 0 < energy < 1:
        raise ParameterError("energy", energy, "a fraction in (0, 1)")
    jump_penalty = check_positive("jump_penalty", jump_penalty, allow_zero=True)
    if fmax > tfr.f[-1] * (1 + 1e-9):
        raise ParameterError("fmax", fmax, f"<= {tfr.f[-1]:g} Hz, the highest frequency of "
                             f"the distribution (for a spectrogram, Nyquist = fs/2)")
    w = tfr.weighted(weighting)
    sel = (w.f >= fmin) & (w.f <= fmax)
    if sel.sum() < 3:
        raise ParameterError("fmax", fmax, f"a band holding at least 3 of the frequencies "
                             f"(resolution {np.diff(w.f[:2])[0]:.3g} Hz)")
    f = w.f[sel]
    P = np.maximum(w.power[sel], 0.0)
    floor = max(P.max(), 1e-300) * 1e-12
    L = np.log(P + floor)
    ridge = _viterbi(L, f, jump_penalty)
    K = L.shape[1]
    cols = np.arange(K)
    f_peak = _refine(f, L, ridge)
    level = P[ridge, cols]
    f_lo = np.empty(K)
    f_hi = np.empty(K)
    df = np.gradient(f)
    bandpow = np.empty(K)
    for k in range(K):
        lo, hi = (_half_power(f, P[:, k], ridge[k]) if rule == "half-power"
                  else _energy_band(f, P[:, k], ridge[k], energy))
        f_lo[k], f_hi[k] = lo, hi
        inside = (f >= lo) & (f <= hi)
        bandpow[k] = np.sum(P[inside, k] * df[inside])
    silent = ~(P.max(axis=0) > 0)  # no power at all (e.g. the car at rest): no band
    f_peak[silent] = f_lo[silent] = f_hi[silent] = np.nan
    return DynamicBand(w.t, f_peak, f_lo, f_hi, level, bandpow, rule, weighting, w.speed)


def _viterbi(L, f, penalty):
    F, K = L.shape
    jump = penalty * np.abs(f[:, None] - f[None, :])  # (to, from)
    score = L[:, 0].copy()
    back = np.empty((K, F), dtype=np.int64)
    for k in range(1, K):
        cand = score[None, :] - jump
        back[k] = np.argmax(cand, axis=1)
        score = cand[np.arange(F), back[k]] + L[:, k]
    path = np.empty(K, dtype=np.int64)
    path[-1] = int(np.argmax(score))
    for k in range(K - 1, 0, -1):
        path[k - 1] = back[k, path[k]]
    return path


def _refine(f, L, ridge):
    i = np.clip(ridge, 1, f.size - 2)
    cols = np.arange(L.shape[1])
    y0, y1, y2 = L[i - 1, cols], L[i, cols], L[i + 1, cols]
    denom = y0 - 2 * y1 + y2
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where(denom < 0, 0.5 * (y0 - y2) / denom, 0.0)
    d = np.clip(d, -0.5, 0.5)
    inner = (ridge > 0) & (ridge < f.size - 1)
    return np.where(inner, f[i] + d * (f[i + 1] - f[i - 1]) / 2, f[ridge])


def _half_power(f, p, i):
    half = 0.5 * p[i]
    lo = i
    while lo > 0 and p[lo - 1] >= half:
        lo -= 1
    hi = i
    while hi < f.size - 1 and p[hi + 1] >= half:
        hi += 1
    f_lo = f[lo] if lo == 0 else _cross(f[lo - 1], f[lo], p[lo - 1], p[lo], half)
    f_hi = f[hi] if hi == f.size - 1 else _cross(f[hi], f[hi + 1], p[hi], p[hi + 1], half)
    return f_lo, f_hi


def _cross(fa, fb, pa, pb, level):
    if pb == pa:
        return 0.5 * (fa + fb)
    return fa + (level - pa) * (fb - fa) / (pb - pa)


def _energy_band(f, p, i, energy):
    df = np.gradient(f)
    e = p * df
    goal = energy * e.sum()
    lo = hi = i
    acc = e[i]
    while acc < goal and (lo > 0 or hi < f.size - 1):
        left = e[lo - 1] if lo > 0 else -1.0
        right = e[hi + 1] if hi < f.size - 1 else -1.0
        if right >= left:
            hi += 1
            acc += e[hi]
        else:
            lo -= 1
            acc += e[lo]
    return f[lo], f[hi]


def band_at_speed(sys, road, v: float, *, output: str | None = None, wheels=None,
                  delay: str = "exact", weighting: str | None = "Wk", fmin: float = 0.5,
                  fmax: float = 20.0) -> tuple[float, float]:
    """The DFD band (half-power, ISO-weighted) of a system at constant speed v: its
    stationary PSD (:func:`ridebands.stochastic.stationary_psd`), tracked like any
    time–frequency distribution (one slice).

    Parameters
    ----------
    sys : control.StateSpace
        Typically the passive vehicle.
    road : str, ISORoad or FilteredNoiseRoad
    v : float
        Speed, m/s.
    output : str, optional
        Output tracked (default the first).
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}
    weighting : str or None
    fmin, fmax : float
        Tracked range, Hz.

    Returns
    -------
    (f_lo, f_hi) in Hz

    Examples
    --------
    >>> import ridebands as rb
    >>> lo, hi = band_at_speed(rb.half_car_model(), "C", 14.0)
    >>> round(lo, 2), round(hi, 2)
    (0.66, 1.09)
    """
    from .stochastic import stationary_psd

    out = output or sys.output_labels[0]
    f = np.arange(0.02, max(25.0, fmax) + 1e-9, 0.02)
    S = stationary_psd(sys, road, v, f, outputs=[out], wheels=wheels, delay=delay)[out]
    b = track_band(TimeFrequency(np.array([0.0]), f, S[:, None], "stationary"),
                   weighting=weighting, fmin=fmin, fmax=fmax)
    return float(b.f_lo[0]), float(b.f_hi[0])


def dfd_band(sys, road, motion, duration: float, *, output: str | None = None, wheels=None,
             delay: str = "exact", weighting: str | None = "Wk", step: float = 0.1
             ) -> tuple[DynamicBand, TimeFrequency]:
    """The dynamic frequency domain of a system over a manoeuvre from its evolutionary PSD
    (PEM, no single-realisation noise): the tracked band and the distribution it came from.
    ``band.summary()`` gives the power-weighted band a controller should target (docs/dfd.md).

    Parameters
    ----------
    sys : control.StateSpace
    road : str, ISORoad or FilteredNoiseRoad
    motion : SpeedProfile
    duration : float
        s.
    output : str, optional
        Output tracked (default the first).
    wheels : Wheels, vehicle or float, optional
    delay : {"exact", "pade"}
    weighting : str or None
    step : float
        Time step of the PEM grid, s.

    Returns
    -------
    DynamicBand, TimeFrequency

    Examples
    --------
    >>> import ridebands as rb
    >>> band, tfr = dfd_band(rb.half_car_model(), "C", rb.ConstantAcceleration(2.0), 14.0)
    >>> s = band.summary()
    >>> round(s["f_lo"], 2), round(s["f_hi"], 2)
    (6.55, 9.25)
    """
    from .stochastic import pem

    out = output or sys.output_labels[0]
    duration = check_positive("duration", duration)
    t = np.linspace(0.0, duration, max(3, int(round(duration / check_positive("step", step))))
                    + 1)
    r = pem(sys, road, motion, t, outputs=[out], wheels=wheels, delay=delay)
    tfr = from_epsd(r.epsd, out, np.arange(0.05, 25.0 + 1e-9, 0.05))
    return track_band(tfr, weighting=weighting), tfr
