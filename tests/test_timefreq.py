"""Spectrogram, ridge tracking of a known moving resonance, the DFD of the paper's case."""

import json

import numpy as np
import pytest
import scipy.signal

import ridebands as rb
from ridebands import ptim, stochastic, timefreq
from ridebands.cli import main
from ridebands.errors import ParameterError


def _moving_resonance(seed, fs=200.0, T=60.0, zeta=0.03):
    """Noise through an oscillator whose natural frequency moves 2 -> 10 Hz (PTIM-LTV)."""
    t = np.arange(int(T * fs) + 1) / fs
    tm = 0.5 * (t[1:] + t[:-1])
    w = 2 * np.pi * (2 + 8 * tm / T)
    H = np.zeros((tm.size, 2, 2))
    H[:, 0, 1], H[:, 1, 0], H[:, 1, 1] = 1.0, -(w**2), -2 * zeta * w
    B = np.zeros((tm.size, 2, 1))
    B[:, 1, 0] = 1.0
    u = np.random.default_rng(seed).standard_normal((1, 1, t.size)) * np.sqrt(fs)
    return t, ptim.ltv_linear(H, B, t, u)[0][0], fs, (lambda s: 2 + 8 * s / T)


def test_spectrogram_is_a_psd():
    fs = 100.0
    x = np.random.default_rng(0).standard_normal(20000)
    S = timefreq.spectrogram(x, fs, window=2.0, hop=0.5)
    assert np.mean(S.power[5:-5]) == pytest.approx(2 / fs, rel=0.03)  # white, variance 1
    f, P = scipy.signal.welch(x, fs, nperseg=200)
    assert np.trapezoid(S.power.mean(axis=1), S.f) == pytest.approx(np.trapezoid(P, f),
                                                                    rel=0.03)
    assert S.t[0] >= 1.0 - 1e-9 and S.t[-1] <= 200 - 1.0 + 1e-9  # whole windows only


@pytest.mark.slow
def test_ridge_tracks_a_known_moving_resonance():
    """Ten realisations pooled: median error <= 0.2 Hz, 95th percentile <= 0.5 Hz."""
    errs = []
    for seed in range(1, 11):
        t, x, fs, fr = _moving_resonance(seed)
        band = timefreq.track_band(timefreq.spectrogram(x, fs, window=4.0, hop=0.25),
                                   weighting=None, fmin=0.5, fmax=20.0)
        errs.append(np.abs(band.f_peak - fr(band.t)))
        assert np.all(band.f_lo <= band.f_peak) and np.all(band.f_peak <= band.f_hi)
    errs = np.concatenate(errs)
    assert np.median(errs) <= 0.2 and np.percentile(errs, 95) <= 0.5


def _two_resonances(seed, fs=100.0, T=120.0):
    """Noise through two fixed resonators of equal peak level at 3 and 8 Hz: which bin is
    highest in a periodogram slice is a coin toss, so an unpenalised ridge flickers."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(int(T * fs))
    out = 0.0
    for f0 in (3.0, 8.0):
        w0 = 2 * np.pi * f0
        b, a = scipy.signal.bilinear([w0 * w0 * 0.1], [1.0, 0.1 * w0, w0 * w0], fs)
        out = out + scipy.signal.lfilter(b, a, x) / f0
    return out, fs


def test_jump_penalty_removes_flicker():
    """A case where the unpenalised ridge flickers (two equal resonances): the default
    penalty cuts the number of jumps of more than 1 Hz by at least 5×, and the ridge still
    sits on one of the two resonances."""
    x, fs = _two_resonances(4)
    S = timefreq.spectrogram(x, fs, window=2.0, hop=0.25)
    free = timefreq.track_band(S, weighting=None, jump_penalty=0.0)
    tied = timefreq.track_band(S, weighting=None)
    jumps_free = int(np.sum(np.abs(np.diff(free.f_peak)) > 1.0))
    jumps_tied = int(np.sum(np.abs(np.diff(tied.f_peak)) > 1.0))
    assert jumps_free >= 20, jumps_free
    assert jumps_tied * 5 <= jumps_free, (jumps_tied, jumps_free)
    near = np.minimum(np.abs(tied.f_peak - 3.0), np.abs(tied.f_peak - 8.0))
    assert np.median(near) < 0.5


@pytest.fixture(scope="module")
def paper_epsd():
    sys = rb.half_car_model()
    m = rb.ConstantAcceleration(2.0)
    return [stochastic.pem(sys, "C", m, np.linspace(0, 14, n), outputs=["z_c_ddot"]).epsd
            for n in (141, 281)]


def test_dfd_of_the_epsd_is_converged(paper_epsd):
    """Halving the time and frequency steps moves f_lo and f_hi by < 0.1 Hz (median)."""
    coarse = timefreq.track_band(timefreq.from_epsd(paper_epsd[0], "z_c_ddot",
                                                    np.arange(0.1, 25, 0.1)))
    fine = timefreq.track_band(timefreq.from_epsd(paper_epsd[1], "z_c_ddot",
                                                  np.arange(0.05, 25, 0.05)))
    for edge in ("f_lo", "f_hi"):
        a = getattr(coarse, edge)
        b = getattr(fine, edge)[::2]
        ok = np.isfinite(a) & np.isfinite(b)
        assert np.median(np.abs(a[ok] - b[ok])) < 0.1


def test_dfd_of_the_paper_case_near_8_hz_at_the_start(paper_epsd):
    band = timefreq.track_band(timefreq.from_epsd(paper_epsd[0], "z_c_ddot",
                                                  np.arange(0.05, 25, 0.05)))
    early = (band.t > 0.5) & (band.t < 3.0)
    assert 7.0 < np.median(band.f_peak[early]) < 9.0  # the paper: about 8 Hz at the start
    s = band.summary()
    assert s["f_lo"] < s["f_center"] < s["f_hi"]
    # unweighted, the body bounce (0.8-0.9 Hz mode) dominates the acceleration spectrum
    raw = timefreq.track_band(timefreq.from_epsd(paper_epsd[0], "z_c_ddot",
                                                 np.arange(0.05, 25, 0.05)), weighting=None)
    assert 0.7 < raw.summary()["f_center"] < 1.3


def test_energy_rule():
    t, x, fs, fr = _moving_resonance(2)
    S = timefreq.spectrogram(x, fs, window=4.0, hop=0.5)
    b = timefreq.track_band(S, weighting=None, rule="energy", energy=0.5)
    P = S.power
    f = S.f
    k = b.t.size // 2
    sel = (f >= 0.5) & (f <= 20.0)
    inside = sel & (f >= b.f_lo[k]) & (f <= b.f_hi[k])
    frac = P[inside, k].sum() / P[sel, k].sum()
    assert 0.5 <= frac < 0.6


def test_dfd_cli(capsys, tmp_path):
    code = main(["dfd", "--source", "epsd", "--json", "--out", str(tmp_path)])
    out, _ = capsys.readouterr()
    assert code == 0
    d = json.loads(out)
    assert set(d) == {"source", "weighting", "t", "f_peak", "f_lo", "f_hi", "summary"}
    assert d["source"] == "epsd" and d["weighting"] == "Wk" and len(d["t"]) <= 200
    assert set(d["summary"]) == {"f_lo", "f_hi", "f_center"}
    for name in ("fig10a_surface.png", "fig10b_dfd.png", "dfd.csv"):
        assert (tmp_path / name).stat().st_size > 1000
    code = main(["dfd", "--json"])
    assert code == 0 and json.loads(capsys.readouterr()[0])["source"] == "realisation"


def test_bad_input():
    S = timefreq.spectrogram(np.random.default_rng(0).standard_normal(4000), 100.0)
    with pytest.raises(ParameterError, match="fmin"):
        timefreq.track_band(S, fmin=10.0, fmax=5.0)
    with pytest.raises(ParameterError, match="weighting"):
        timefreq.track_band(S, weighting="Wq")
    with pytest.raises(ParameterError, match="signal"):
        timefreq.spectrogram(np.zeros(50), 100.0, window=2.0)
    with pytest.raises(ParameterError, match="signal"):
        timefreq.spectrogram(np.array([0.0, np.nan] * 200), 100.0, window=2.0)
    assert main(["dfd", "--fmin", "30"]) == 2
    with pytest.raises(ParameterError, match="Nyquist"):
        timefreq.track_band(S, fmax=60.0)  # fs/2 = 50 Hz
    assert main(["dfd", "--fmax", "600"]) == 2  # above Nyquist at 1000 Hz


def test_cwt_finds_a_tone_and_tracks_a_chirp():
    fs = 200.0
    t = np.arange(0, 30, 1 / fs)
    C = timefreq.cwt(np.sin(2 * np.pi * 5 * t), fs, np.linspace(1, 15, 113))
    assert C.f[np.argmax(C.power[:, C.t.size // 2])] == pytest.approx(5.0, abs=0.15)
    chirp = scipy.signal.chirp(t, 2.0, 30.0, 10.0)
    band = timefreq.track_band(timefreq.cwt(chirp, fs, np.linspace(1, 15, 113)), weighting=None,
                               fmax=15.0)
    mid = (band.t > 3) & (band.t < 27)
    truth = 2.0 + 8.0 * band.t[mid] / 30.0
    assert np.median(np.abs(band.f_peak[mid] - truth)) < 0.2


@pytest.mark.slow
def test_cwt_is_calibrated_to_a_psd():
    """Unit white noise at 200 Hz (one-sided PSD 2/fs): the calibrated scalogram averaged
    over time is within 5 % of 2/fs in every octave from 1 to 40 Hz and flat across it (0.1
    gave 0.3× with a tilt), so CWT and STFT band powers compare."""
    pytest.importorskip("pywt")
    fs = 200.0
    x = np.random.default_rng(5).standard_normal(int(1200 * fs))
    f = np.geomspace(1.0, 40.0, 64)
    C = timefreq.cwt(x, fs, f, decimate=5)
    edge = int(40 * fs / 5)  # leave the wavelets' reach at both ends
    mean = C.power[:, edge:-edge].mean(axis=1) / (2 / fs)
    lo = 1.0
    while lo < 40.0 - 1e-9:
        sel = (f >= lo) & (f < min(2 * lo, 40.0 + 1e-9))
        assert np.mean(mean[sel]) == pytest.approx(1.0, abs=0.05), (lo, mean[sel])
        lo *= 2
    S = timefreq.spectrogram(x, fs, window=4.0, hop=1.0)
    band = (S.f >= 2.0) & (S.f <= 20.0)
    cw = (f >= 2.0) & (f <= 20.0)
    assert np.mean(S.power[band]) == pytest.approx(np.mean(C.power[cw, edge:-edge]), rel=0.05)
