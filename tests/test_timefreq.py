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


def test_jump_penalty_removes_flicker():
    t, x, fs, fr = _moving_resonance(4)
    S = timefreq.spectrogram(x, fs, window=4.0, hop=0.25)
    free = timefreq.track_band(S, weighting=None, jump_penalty=0.0)
    tied = timefreq.track_band(S, weighting=None)
    assert np.sum(np.abs(np.diff(tied.f_peak)) > 1.0) <= np.sum(np.abs(np.diff(free.f_peak)) > 1.0)


@pytest.fixture(scope="module")
def paper_epsd():
    sys = rb.half_car_model()
    m = rb.ConstantAcceleration(2.0)
    return [stochastic.pem(sys, "C", m, np.linspace(0, 14, n), ["z_c_ddot"]).epsd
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


def test_cwt_finds_a_tone_and_tracks_a_chirp():
    fs = 200.0
    t = np.arange(0, 30, 1 / fs)
    C = timefreq.cwt(np.sin(2 * np.pi * 5 * t), fs, np.linspace(1, 15, 113))
    assert C.f[np.argmax(C.power[:, C.t.size // 2])] == pytest.approx(5.0, abs=0.15)
    chirp = scipy.signal.chirp(t, 2.0, 30.0, 10.0)
    band = timefreq.track_band(timefreq.cwt(chirp, fs, np.linspace(1, 15, 113)), weighting=None)
    mid = (band.t > 3) & (band.t < 27)
    truth = 2.0 + 8.0 * band.t[mid] / 30.0
    assert np.median(np.abs(band.f_peak[mid] - truth)) < 0.2
