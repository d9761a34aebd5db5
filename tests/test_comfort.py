"""ISO 2631-1 weightings against the standard's tables; digital form; metrics."""

import math

import numpy as np
import pytest

from ridebands import comfort
from ridebands.errors import ParameterError

# ISO 2631-1:1997, Table 3 (Wk, Wd) and Table 4 (We): weighting factors x 1000 at the
# one-third-octave band centre frequencies 0.5-80 Hz.
F = [0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5,
     40, 50, 63, 80]
TABLE = {
    "Wk": [418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036, 988, 902, 768,
           636, 513, 405, 314, 246, 186, 132],
    "Wd": [853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409, 323, 253, 202, 161, 125,
           100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1],
    "We": [862, 939, 941, 880, 772, 632, 512, 409, 323, 253, 202, 160, 125, 100, 80.1, 62.5,
           50.0, 39.9, 31.6, 24.7, 19.4, 14.8, 10.5],
}


@pytest.mark.parametrize("name", ["Wk", "Wd", "We"])
def test_weighting_matches_iso_table(name):
    got = comfort.weighting_magnitude(name, F)
    np.testing.assert_allclose(got, np.array(TABLE[name]) / 1000, rtol=0.01)


def test_weighting_is_a_control_transfer_function_with_the_right_shape():
    import control

    Wk = comfort.weighting("Wk")
    assert isinstance(Wk, control.TransferFunction)
    f = np.geomspace(0.5, 80, 400)
    m = np.abs(Wk(2j * np.pi * f))
    assert 4.0 < f[np.argmax(m)] < 8.0 and 1.03 < m.max() < 1.07
    assert comfort.weighting_magnitude("Wk", 1.0) == pytest.approx(0.48, abs=0.01)
    # Wf: motion sickness, peak near 0.16 Hz
    fw = np.geomspace(0.02, 2, 400)
    assert 0.1 < fw[np.argmax(comfort.weighting_magnitude("Wf", fw))] < 0.25


@pytest.mark.parametrize("fs", [500.0, 1000.0])
def test_digital_weighting_matches_analog_within_2_percent(fs):
    for name in ("Wk", "Wd", "We"):
        for f in (0.5, 1.0, 3.15, 8.0, 20.0, 50.0, 80.0):
            t = np.arange(int(fs * max(30.0, 25.0 / f))) / fs
            y = comfort.weight(np.sin(2 * np.pi * f * t), fs, name)
            amp = math.sqrt(2 * np.mean(y[y.size // 2:] ** 2))
            assert amp == pytest.approx(comfort.weighting_magnitude(name, f), rel=0.02)


def test_metrics_on_known_signals():
    fs = 1000.0
    t = np.arange(0, 20, 1 / fs)
    y = 0.5 * np.sin(2 * np.pi * 5 * t)  # already weighted
    assert comfort.a_w(y, fs, None) == pytest.approx(0.5 / math.sqrt(2), rel=1e-4)
    assert comfort.vdv(y, fs) == pytest.approx((0.5**4 * 3 / 8 * 20) ** 0.25, rel=1e-3)
    assert comfort.crest_factor(y) == pytest.approx(math.sqrt(2), rel=1e-4)
    # a 1 s burst of 2 m/s² peak in quiet: MTVV = 2/sqrt(2)
    b = np.where((t > 5) & (t < 6), 2 * np.sin(2 * np.pi * 10 * t), 0.0)
    assert comfort.mtvv(b, fs) == pytest.approx(math.sqrt(2), rel=2e-3)
    rr = comfort.running_rms(b, fs)
    assert rr[int(4.9 * fs)] == 0.0 and rr.max() == pytest.approx(math.sqrt(2), rel=2e-3)


def test_comfort_reactions_annex_c():
    assert comfort.comfort_reaction(0.2) == ["not uncomfortable"]
    assert comfort.comfort_reaction(0.55) == ["a little uncomfortable", "fairly uncomfortable"]
    assert comfort.comfort_reaction(3.0) == ["extremely uncomfortable"]
    m = comfort.metrics(0.3 * np.random.default_rng(0).standard_normal(20000), 1000.0)
    assert set(m) == {"a_w", "mtvv", "vdv", "crest_factor", "reaction"}
    assert m["mtvv"] >= m["a_w"]


def test_bad_input():
    with pytest.raises(ParameterError, match="weighting"):
        comfort.weighting("Wz")
    with pytest.raises(ParameterError, match="signal"):
        comfort.weight([0.0, np.nan, 1.0], 1000.0)
    with pytest.raises(ParameterError, match="fs"):
        comfort.weight(np.zeros(10), -1)
