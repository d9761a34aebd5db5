"""Speed profiles and the exact rear-wheel lag."""

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from ridebands.errors import ParameterError, ParameterTypeError
from ridebands.motion import ConstantAcceleration, ConstantSpeed, SpeedTable


def test_paper_case_distance_and_speed():
    m = ConstantAcceleration(2.0)
    assert m.s(14.0) == pytest.approx(196.0)
    assert m.v(14.0) == pytest.approx(28.0)
    assert m.a(3.0) == 2.0


def test_lag_closed_form_and_excess_over_L_over_v():
    m = ConstantAcceleration(2.0)
    L = 2.8
    for v, excess in ((5.0, 0.15), (10.0, 0.03), (20.0, 0.007)):
        t = v / 2.0
        tau = float(m.rear_lag(t, L))
        root = scipy.optimize.brentq(lambda tau, t=t: m.s(t) - m.s(t - tau) - L, 1e-9, t)
        assert tau == pytest.approx(root, rel=1e-12)
        assert tau == pytest.approx((v - np.sqrt(v * v - 2 * 2.0 * L)) / 2.0, rel=1e-12)
        assert tau / (L / v) - 1 == pytest.approx(excess, abs=0.25 * excess + 1e-3)
    # before the front wheel has covered L the rear stands on road it never crossed
    assert np.isinf(m.rear_lag(1.0, L))
    assert ConstantSpeed(14.0).rear_lag(3.0, L) == pytest.approx(L / 14.0)


def test_time_at_has_no_cancellation():
    """With |a·x| ≪ v0² the textbook root (sqrt(v0² + 2ax) − v0)/a loses every digit; the
    stable form keeps full precision (reference: the series x/v0 − a·x²/(2v0³) + ...)."""
    m = ConstantAcceleration(1e-9, v0=30.0)
    x = 1e-3
    ref = x / 30.0 - 1e-9 * x**2 / (2 * 30.0**3)
    assert float(m.time_at(x)) == pytest.approx(ref, rel=1e-14)
    naive = (np.sqrt(30.0**2 + 2e-9 * x) - 30.0) / 1e-9
    assert abs(naive / ref - 1) > 1e-6  # what the old form gave
    # and the inverse is exact over the paper case
    p = ConstantAcceleration(2.0, 3.0)
    t = np.linspace(0.0, 14.0, 57)
    np.testing.assert_allclose(p.time_at(p.s(t)), t, rtol=1e-13, atol=1e-13)


def test_braking_stops():
    m = ConstantAcceleration(-2.0, v0=10.0)
    assert m.v(7.0) == 0.0
    assert m.s(7.0) == pytest.approx(25.0)
    assert m.a(7.0) == 0.0


def test_speed_table_distance_is_exact_integral():
    t = np.array([0.0, 1.0, 2.5, 4.0, 6.0])
    v = np.array([0.0, 3.0, 3.0, 8.0, 5.0])
    m = SpeedTable(t, v)
    for tq in (0.3, 1.7, 3.3, 5.9, 7.5):
        ref = scipy.integrate.quad(lambda s: np.interp(s, t, v), 0, tq, points=t[1:-1],
                                   epsabs=1e-13, limit=200)[0]
        assert m.s(tq) == pytest.approx(ref, rel=1e-11, abs=1e-12)
    # lag solves s(t) - s(t - tau) = L
    tq = np.array([3.0, 4.5, 5.5])
    tau = m.rear_lag(tq, 2.8)
    np.testing.assert_allclose(m.s(tq) - m.s(tq - tau), 2.8, rtol=1e-12)


def test_speed_table_reproduces_constant_acceleration():
    ref = ConstantAcceleration(2.0)
    t = np.linspace(0, 14, 8)
    m = SpeedTable(t, ref.v(t))
    tq = np.linspace(0, 14, 97)
    np.testing.assert_allclose(m.s(tq), ref.s(tq), rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(m.rear_lag(tq[40:], 2.8), ref.rear_lag(tq[40:], 2.8), rtol=1e-10)


@pytest.mark.parametrize("t,v,field", [
    ([0, 1, 1], [1, 2, 3], "t[2]"), ([0, 2, 1], [1, 1, 1], "t[2]"),
    ([0, 1], [1, -1], "v[1]"), ([0, 1], [0, 0], "v")])
def test_speed_table_bad_input(t, v, field):
    with pytest.raises(ParameterError) as e:
        SpeedTable(t, v)
    assert e.value.field == field


def test_never_moving_and_negative_speed():
    with pytest.raises(ParameterError, match="a"):
        ConstantAcceleration(0.0, 0.0)
    with pytest.raises(ParameterError, match="v0"):
        ConstantAcceleration(1.0, -1.0)
    with pytest.raises(ParameterError, match="v"):
        ConstantSpeed(0.0)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ParameterError):
            ConstantAcceleration(bad)
    for bad in ("2", None, [1.0]):
        with pytest.raises(ParameterTypeError):
            ConstantAcceleration(bad)
    with pytest.raises(ParameterError, match="t"):
        ConstantAcceleration(1.0).v(float("nan"))
    with pytest.raises(ParameterError, match="t"):
        SpeedTable(["a", "b"], [1, 2])
