"""Time-varying RMS: PEM against the stationary frequency-response RMS, against covariance
propagation of the paper's model (Padé rear), and against a 2000-run Monte Carlo."""

import json
import math

import numpy as np
import pytest
import scipy.integrate

import ridebands as rb
from ridebands import stochastic as st
from ridebands.cli import main
from ridebands.errors import ParameterError
from ridebands.scenario import Scenario

SYS = rb.half_car_model()
OUT = ["z_c_ddot", "phi_c_ddot"]


@pytest.mark.parametrize("delay", ["exact", "pade"])
def test_pem_at_constant_speed_is_the_stationary_rms(delay):
    """At constant speed PEM (started in the steady harmonic state) is constant in time and
    equals ∫|H|²G dn from python-control's frequency response to <= 1e-3."""
    outs = ["z_c_ddot", "phi_c_ddot", "defl_f", "tire_r"]
    r = st.pem(SYS, "C", rb.ConstantSpeed(20.0), np.linspace(0, 2, 101), outs, delay=delay)
    ref = st.stationary_rms(SYS, "C", 20.0, outs, delay=delay)
    for k in outs:
        np.testing.assert_allclose(r.rms[k], ref[k], rtol=1e-3)


def test_pem_velocity_form_equals_displacement_form():
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 6, 301)
    a = st.pem(SYS, "C", m, t, OUT)
    b = st.pem(rb.half_car_model(road_input="velocity"), "C", m, t, OUT)
    for k in OUT:
        np.testing.assert_allclose(b.rms[k][1:], a.rms[k][1:], rtol=1e-6)


@pytest.mark.parametrize("accel", [1.0, 2.0, 3.0])
def test_pem_pade_equals_covariance_propagation(accel):
    """The paper's model two ways: PEM (Padé rear, Eq. 2 spectrum) and Lyapunov propagation
    of the interconnected road filter + half-car. <= 1e-3 relative wherever v >= 1 m/s and
    <= 1e-3 of the curve's peak everywhere (at v -> 0 both tend to zero)."""
    m = rb.ConstantAcceleration(accel)
    t = np.linspace(0, 14, 701)
    p = st.pem(SYS, "C", m, t, OUT, delay="pade", spectrum="filtered")
    c = st.covariance(None, "C", m, np.linspace(0, 14, 14001), OUT)
    for k in OUT:
        cc = c.rms[k][::20]
        moving = m.v(t) >= 1.0
        assert np.max(np.abs(p.rms[k] - cc)[moving] / cc[moving]) <= 1e-3
        assert np.max(np.abs(p.rms[k] - cc)) <= 1e-3 * cc.max()


def test_covariance_constant_speed_and_paper_gain():
    t = np.linspace(0, 3, 3001)
    c = st.covariance(None, "C", rb.ConstantSpeed(15.0), t, OUT)
    ref = st.stationary_rms(SYS, "C", 15.0, OUT, delay="pade", spectrum="filtered",
                            band=(1e-5, 1e3))
    for k in OUT:
        np.testing.assert_allclose(c.rms[k], ref[k], rtol=1e-3)
    cp = st.covariance(None, "C", rb.ConstantSpeed(15.0), t, OUT, gain="paper")
    for k in OUT:
        np.testing.assert_allclose(cp.rms[k], c.rms[k] / math.sqrt(math.pi), rtol=1e-9)


def test_pem_inside_monte_carlo_band():
    """PEM with the exact delay lies inside the 99 % band of a 2000-run Monte Carlo (same
    ISO band, same speed history) at >= 95 % of the time points."""
    sc = Scenario()
    mc = st.monte_carlo(SYS, sc, 2000, outputs=OUT, progress=False)
    p = st.pem(SYS, "C", sc.motion, mc.t, OUT)
    for k in OUT:
        inside = (p.rms[k] >= mc.lower[k]) & (p.rms[k] <= mc.upper[k])
        assert inside[1:].mean() >= 0.95, k
    # the band itself is honest: about ±4 % wide at 99 % for 2000 runs
    width = (mc.upper["z_c_ddot"][-1] - mc.lower["z_c_ddot"][-1]) / mc.rms["z_c_ddot"][-1]
    assert 0.07 < width < 0.09


def test_time_step_convergence():
    """With a fixed frequency grid the PEM time error falls at order >= 4."""
    m = rb.ConstantAcceleration(2.0)
    ref = st.pem(SYS, "C", m, np.linspace(0, 14, 2801), OUT)
    errs = []
    for steps in (100, 200, 400):
        t = np.linspace(0, 14, steps + 1)
        r = st.pem(SYS, "C", m, t, OUT)
        idx = np.arange(steps + 1) * (2800 // steps)
        errs.append(max(np.max(np.abs(r.rms[k] - ref.rms[k][idx])) for k in OUT))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders >= 4.0), (errs, orders)


def test_frequency_grid_quadrature():
    n, w, kappa = st.frequency_grid(0.011, 11.0, 401, h_max=1 / (8 * 2.8))
    assert n.size == 401 and np.all(np.diff(n) > 0)
    assert n[0] == pytest.approx(0.011) and n[-1] == pytest.approx(11.0)
    assert np.max(np.diff(n)) <= 1 / (8 * 2.8) * (1 + 1e-9)
    assert w @ n**-2.0 == pytest.approx(1 / 0.011 - 1 / 11.0, rel=1e-6)
    # a PEM-like integrand: the ISO line times the wheelbase ripple
    def f(x):
        return x**-2.0 * (1 + np.cos(2 * np.pi * 2.8 * x))

    ref = scipy.integrate.quad(f, 0.011, 11.0, limit=2000, epsabs=0, epsrel=1e-12)[0]
    assert w @ f(n) == pytest.approx(ref, rel=1e-6)


def test_phi3_against_quadrature():
    for z in (1e-6 + 0j, 0.05 - 0.1j, 0.19 + 0.05j, 0.21j, -0.7 + 2j, -3.0 - 40.0j):
        def f(s, part, z=z):
            v = np.exp(z * (1 - s)) * s * s / 2
            return v.real if part == 0 else v.imag
        ref = complex(scipy.integrate.quad(f, 0, 1, args=(0,), epsabs=1e-15, limit=200)[0],
                      scipy.integrate.quad(f, 0, 1, args=(1,), epsabs=1e-15, limit=200)[0])
        assert abs(st._phi3(np.array([z]))[0] - ref) < 1e-13


def test_evolutionary_psd_integrates_to_the_variance():
    m = rb.ConstantAcceleration(2.0)
    r = st.pem(SYS, "C", m, np.linspace(0, 14, 141), OUT)
    e = r.epsd
    np.testing.assert_allclose(e.variance("z_c_ddot"), r.rms["z_c_ddot"] ** 2, rtol=1e-12)
    f = np.linspace(0, 400, 40001)
    S = e.psd("z_c_ddot", f)
    k = 100  # t = 10 s, v = 20 m/s
    assert np.trapezoid(S[:, k], f) == pytest.approx(r.rms["z_c_ddot"][k] ** 2, rel=2e-2)
    # the body-bounce and wheel-hop resonances are where the spectrum peaks
    band = (f > 0.3) & (f < 20)
    assert 0.5 < f[band][np.argmax(S[band, k])] < 10.0


def test_bad_input():
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 5, 51)
    with pytest.raises(ParameterError) as e:
        st.pem(SYS, "C", m, t, OUT, n_freq=41)
    assert e.value.field == "n_freq" and ">=" in e.value.allowed
    with pytest.raises(ParameterError, match="outputs"):
        st.pem(SYS, "C", m, t, ["z_c_dddot"])
    stopped = rb.ConstantAcceleration(-2.0, v0=2.0)  # stands still after 1 s
    with pytest.raises(ParameterError, match="motion"):
        st.pem(SYS, "C", stopped, np.linspace(2, 5, 31), OUT)
    with pytest.raises(ParameterError, match="n_runs"):
        st.monte_carlo(SYS, Scenario(), 1, outputs=OUT)
    with pytest.raises(ParameterError, match="road_class"):
        st.pem(SYS, "Q", m, t, OUT)


def test_rms_cli(capsys, tmp_path):
    code = main(["rms", "--json", "--out", str(tmp_path), "--accel", "2"])
    out, err = capsys.readouterr()
    assert code == 0
    d = json.loads(out)
    assert d["method"] == "pem" and d["delay"] == "exact" and len(d["cases"]) == 1
    c = d["cases"][0]
    assert set(c) == {"accel", "t", "speed", "rms"} and len(c["t"]) <= 200
    assert set(c["rms"]) == set(OUT)
    assert c["speed"][-1] == pytest.approx(28.0) and c["t"][-1] == pytest.approx(14.0)
    for name in ("fig9_rms_time.png", "fig9_rms_speed.png", "rms.csv", "pade_error.csv"):
        assert (tmp_path / name).stat().st_size > 100
    rows = (tmp_path / "pade_error.csv").read_text().splitlines()[1:]
    body = [float(r.split(",")[2]) for r in rows]
    pitch = [float(r.split(",")[3]) for r in rows]
    assert all(e < -0.15 for e in body) and all(e > 0.15 for e in pitch)
    assert main(["rms", "--method", "covariance", "--delay", "exact"]) == 2
    assert main(["rms", "--method", "montecarlo", "--runs", "1"]) == 2
    capsys.readouterr()
