"""Time-varying RMS: PEM against the stationary frequency-response RMS (any start time, any
geometry), against covariance propagation of the paper's model (Padé rear), against Monte
Carlo, against the REFERENCE cross-check of a quarter car, and the full car."""

import json
import math

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import ridebands as rb
from ridebands import stochastic as st
from ridebands.cli import main
from ridebands.errors import ParameterError, ParameterTypeError

SYS = rb.half_car_model()
OUT = ["z_c_ddot", "phi_c_ddot"]
ODD = rb.HalfCar(a=0.9, b=1.1)  # a non-default geometry: L = 2.0 m


@pytest.mark.parametrize("delay", ["exact", "pade"])
@pytest.mark.parametrize("t0", [0.0, 3.0, 7.7])
def test_pem_at_constant_speed_from_any_start_is_the_stationary_rms(delay, t0):
    """At constant speed PEM started at t0 (in its steady state there, with the phase of
    where the car stands) is constant in time and equals ∫|H|²G dn from the frequency
    response to 1e-6, from any t0 (0.1 gave 3.8× the stationary value at t0 = 3 s)."""
    outs = ["z_c_ddot", "phi_c_ddot", "defl_f", "tire_r"]
    r = st.pem(SYS, "C", rb.ConstantSpeed(20.0), np.linspace(t0, t0 + 2, 101), outputs=outs,
               delay=delay, n_freq=801)
    ref = st.stationary_rms(SYS, "C", 20.0, outputs=outs, delay=delay)
    for k in outs:
        np.testing.assert_allclose(r.rms[k], ref[k], rtol=1e-6)


def test_table1_wheelbase_on_a_22_m_car_was_24_percent_off():
    """The 0.1 default (L = 2.8 m for a bare StateSpace) on a 2.2 m car at 20 m/s: −2.4 % on
    z̈_c, +4.6 % on φ̈_c (the issue's figure) — now the model's own 2.2 m is used."""
    car = rb.HalfCar(a=1.0, b=1.2)
    sys = rb.half_car_model(car)
    ours = st.stationary_rms(sys, "C", 20.0, outputs=OUT)
    bare = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=sys.input_labels,
                      outputs=sys.output_labels)
    old = st.stationary_rms(bare, "C", 20.0, outputs=OUT, wheels=2.8)
    assert old["z_c_ddot"] / ours["z_c_ddot"] - 1 == pytest.approx(-0.024, abs=0.002)
    assert old["phi_c_ddot"] / ours["phi_c_ddot"] - 1 == pytest.approx(0.046, abs=0.003)
    r = st.pem(sys, "C", rb.ConstantSpeed(20.0), np.linspace(0, 1, 11), outputs=OUT)
    for k in OUT:
        np.testing.assert_allclose(r.rms[k], ours[k], rtol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("car", [ODD, rb.QuarterCar(), rb.FullCar(track_f=1.4, track_r=1.4, a=1.1)])
def test_every_statistics_path_takes_the_model_geometry(car):
    """PEM (exact and Padé), the stationary reference and covariance propagation read the
    geometry the model carries: a 2.0 m car is not computed with Table 1's 2.8 m. The
    frequency-domain reference is python-control's frequency response at the same speed."""
    sys = rb.vehicle_model(car)
    outs = list(sys.output_labels[:2])
    t = np.linspace(0.0, 1.0, 11)
    for delay in ("exact", "pade"):
        r = st.pem(sys, "C", rb.ConstantSpeed(20.0), t, outputs=outs, delay=delay, n_freq=801)
        ref = st.stationary_rms(sys, "C", 20.0, outputs=outs, delay=delay)
        for k in outs:
            np.testing.assert_allclose(r.rms[k], ref[k], rtol=1e-5)
    # the reference itself, independently: |H_f + H_r·e^{−iωL/v}|² on a dense grid
    if isinstance(car, rb.HalfCar):
        n = np.geomspace(0.011, 11.0, 200001)
        w = 2 * np.pi * n * 20.0
        H = np.asarray(control.frequency_response(sys[["z_c_ddot"], ["q_f", "q_r"]], w).complex)
        Y = H[0, 0] + H[0, 1] * np.exp(-2j * np.pi * n * car.wheelbase)
        rms = math.sqrt(np.trapezoid(np.abs(Y) ** 2 * 256e-6 * (n / 0.1) ** -2 * n, np.log(n)))
        assert st.stationary_rms(sys, "C", 20.0, outputs=["z_c_ddot"])["z_c_ddot"] == \
            pytest.approx(rms, rel=1e-9)
        wrong = H[0, 0] + H[0, 1] * np.exp(-2j * np.pi * n * 2.8)  # Table 1's wheelbase
        assert abs(math.sqrt(np.trapezoid(np.abs(wrong) ** 2 * 256e-6 * (n / 0.1) ** -2 * n,
                                          np.log(n))) / rms - 1) > 4e-4
    if not isinstance(car, rb.QuarterCar):
        road = rb.FilteredNoiseRoad("C", correlation=0.5)
        c = st.covariance(sys, road, rb.ConstantSpeed(15.0), np.linspace(0, 3, 3001),
                          outputs=outs)
        ref = st.stationary_rms(sys, road, 15.0, outputs=outs, delay="pade")
        for k in outs:
            np.testing.assert_allclose(c.rms[k], ref[k], rtol=1e-3)


def test_a_bare_system_needs_its_geometry():
    bare = control.ss(SYS.A, SYS.B, SYS.C, SYS.D, inputs=SYS.input_labels,
                      outputs=SYS.output_labels)
    t = np.linspace(0, 1, 11)
    for call in (lambda: st.pem(bare, "C", rb.ConstantSpeed(20.0), t),
                 lambda: st.stationary_rms(bare, "C", 20.0),
                 lambda: st.covariance(bare, "C", rb.ConstantSpeed(20.0), t)):
        with pytest.raises(ParameterError, match="geometry"):
            call()
    a = st.pem(bare, "C", rb.ConstantSpeed(20.0), t, wheels=2.8, outputs=["z_c_ddot"])
    b = st.pem(SYS, "C", rb.ConstantSpeed(20.0), t, outputs=["z_c_ddot"])
    np.testing.assert_array_equal(a.rms["z_c_ddot"], b.rms["z_c_ddot"])
    with pytest.raises(ParameterError, match="carries"):
        st.pem(rb.half_car_model(ODD), "C", rb.ConstantSpeed(20.0), t, wheels=rb.HalfCar())


def test_harmonic_integrator_against_solve_ivp():
    """The exact-phase GL3 integrator of one mode under acceleration from 5 m/s against
    scipy's DOP853 on ż = λz + β·v(t)·e^{i2πn·s(t)} (velocity input), from the same start."""
    lam = np.array([-3.0 + 50.0j, -0.5 + 5.0j])
    beta = np.array([[1.0 + 0.5j, -0.3 + 0.0j]])
    n = np.array([0.7])
    m = rb.ConstantAcceleration(2.0, 5.0)
    t = np.linspace(0.0, 3.0, 151)
    z = st.harmonic_modal_response(lam, beta, n, m, t, velocity=True)
    for j in range(2):
        def rhs(tt, y, j=j):
            zz = y[0] + 1j * y[1]
            d = lam[j] * zz + beta[0, j] * m.v(tt) * np.exp(2j * np.pi * n[0] * m.s(tt))
            return [d.real, d.imag]
        sol = scipy.integrate.solve_ivp(rhs, (0, 3.0), [z[j, 0, 0].real, z[j, 0, 0].imag],
                                        t_eval=t, method="DOP853", rtol=1e-12, atol=1e-14)
        ref = sol.y[0] + 1j * sol.y[1]
        assert np.max(np.abs(z[j, :, 0] - ref)) < 1e-8 * np.max(np.abs(ref))
    # uneven steps give the same result as even ones
    tu = np.unique(np.concatenate([t, [0.123, 1.777]]))
    zu = st.harmonic_modal_response(lam, beta, n, m, tu, velocity=True)
    np.testing.assert_allclose(zu[:, np.isin(tu, t), 0], z[:, :, 0], rtol=0, atol=1e-9)


def test_pem_velocity_form_equals_displacement_form():
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 6, 301)
    a = st.pem(SYS, "C", m, t, outputs=OUT)
    b = st.pem(rb.half_car_model(road_input="velocity"), "C", m, t, outputs=OUT)
    for k in OUT:
        np.testing.assert_allclose(b.rms[k][1:], a.rms[k][1:], rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("accel", [1.0, 2.0, 3.0])
def test_pem_pade_equals_covariance_propagation(accel):
    """The paper's model two ways: PEM (Padé rear, Eq. 2 spectrum) and Lyapunov propagation
    of the interconnected road filter + half-car. <= 1e-3 relative wherever v >= 1 m/s and
    <= 1e-3 of the curve's peak everywhere (at v -> 0 both tend to zero)."""
    m = rb.ConstantAcceleration(accel)
    t = np.linspace(0, 14, 701)
    p = st.pem(SYS, rb.FilteredNoiseRoad("C"), m, t, outputs=OUT, delay="pade")
    c = st.covariance(SYS, "C", m, np.linspace(0, 14, 14001), outputs=OUT)
    for k in OUT:
        cc = c.rms[k][::20]
        moving = m.v(t) >= 1.0
        assert np.max(np.abs(p.rms[k] - cc)[moving] / cc[moving]) <= 1e-3
        assert np.max(np.abs(p.rms[k] - cc)) <= 1e-3 * cc.max()


def test_covariance_constant_speed_and_paper_gain():
    t = np.linspace(0, 3, 3001)
    c = st.covariance(SYS, "C", rb.ConstantSpeed(15.0), t, outputs=OUT)
    ref = st.stationary_rms(SYS, rb.FilteredNoiseRoad("C", band=(1e-5, 1e3)), 15.0,
                            outputs=OUT, delay="pade")
    for k in OUT:
        np.testing.assert_allclose(c.rms[k], ref[k], rtol=1e-3)
    cp = st.covariance(SYS, rb.FilteredNoiseRoad("C", gain="paper"), rb.ConstantSpeed(15.0), t,
                       outputs=OUT)
    for k in OUT:
        np.testing.assert_allclose(cp.rms[k], c.rms[k] / math.sqrt(math.pi), rtol=1e-9)


def test_reference_quarter_car_cross_check():
    """docs/reference.md §4: quarter car m_s 320, m_u 45, k_s 22e3, c_s 1500, k_t 190e3; class B,
    n_c = 0.011; 10 → 30 m/s at 2 m/s² from the stationary state at 10 m/s: body-acceleration
    RMS 0.4978, 0.5842, 0.6981, 0.8517 m/s² at t = 0, 2, 5, 10 s (Lyapunov and PEM agreed in
    planning). Covariance and PEM here, to 0.2 %."""
    car = rb.QuarterCar(m_s=320.0, m_u=45.0, k_s=22e3, c_s=1500.0, k_t=190e3)
    sys = rb.quarter_car_model(car)
    road = rb.FilteredNoiseRoad("B", n_c=0.011)
    m = rb.ConstantAcceleration(2.0, 10.0)
    c = st.covariance(sys, road, m, np.linspace(0, 10, 10001), outputs=["z_s_ddot"])
    p = st.pem(sys, road, m, np.linspace(0, 10, 501), outputs=["z_s_ddot"])
    for tk, want in ((0, 0.4978), (2, 0.5842), (5, 0.6981), (10, 0.8517)):
        assert c.rms["z_s_ddot"][tk * 1000] == pytest.approx(want, rel=2e-3)
        assert p.rms["z_s_ddot"][tk * 50] == pytest.approx(want, rel=2e-3)


@pytest.mark.slow
def test_pem_inside_monte_carlo_band():
    """PEM with the exact delay lies inside the 99 % band of a 2000-run Monte Carlo (same
    ISO band, same speed history) at >= 95 % of the time points."""
    m = rb.ConstantAcceleration(2.0)
    t = np.arange(14001) / 1000.0
    mc = st.monte_carlo(SYS, "C", m, t, n_runs=2000, outputs=OUT)
    p = st.pem(SYS, "C", m, mc.t, outputs=OUT)
    for k in OUT:
        inside = (p.rms[k] >= mc.lower[k]) & (p.rms[k] <= mc.upper[k])
        assert inside[1:].mean() >= 0.95, k
    width = (mc.upper["z_c_ddot"][-1] - mc.lower["z_c_ddot"][-1]) / mc.rms["z_c_ddot"][-1]
    assert 0.07 < width < 0.09


@pytest.mark.slow
def test_full_car_pem_inside_monte_carlo_band():
    """The 7-DOF car on a two-track class D road with the isotropic coherence, from rest at
    2 m/s² (the Cholesky factor of the coherence in PEM, the FFT synthesis of the pair in
    Monte Carlo): PEM inside the 99 % band of 600 runs at >= 95 % of the times, for heave,
    pitch, roll and a corner."""
    car = rb.FullCar()
    sys = rb.full_car_model(car)
    outs = ["z_c_ddot", "phi_c_ddot", "theta_c_ddot", "z_fl_ddot"]
    m = rb.ConstantAcceleration(2.0)
    t = np.arange(8001) / 1000.0
    mc = st.monte_carlo(sys, "D", m, t, n_runs=600, outputs=outs, seed=11)
    p = st.pem(sys, "D", m, mc.t[::20], outputs=outs)
    for k in outs:
        inside = (p.rms[k] >= mc.lower[k][::20]) & (p.rms[k] <= mc.upper[k][::20])
        assert inside[1:].mean() >= 0.95, (k, inside.mean())
    # identical tracks would not roll: the roll comes from the coherence below 1
    q = st.pem(sys, rb.ISORoad("D", coherence="identical"), m, mc.t[::200],
               outputs=["theta_c_ddot"])
    assert np.max(q.rms["theta_c_ddot"]) < 1e-9 * np.max(p.rms["theta_c_ddot"])


def test_full_car_pem_on_correlated_tracks_equals_covariance_propagation():
    """The two coherence columns of a two-track road share one set of unit modal responses
    (z = β·h): PEM (Padé rear, Eq. 2 spectrum, left–right correlation 0.5) of a non-default
    full car accelerating from 2 m/s against Lyapunov propagation of the road filters and
    the car. <= 1e-3 relative (the covariance's 1 ms step; 8e-5 measured); the correlation
    changes heave by √1.5 and roll by √0.5, so a column mixed up could not pass."""
    car = rb.FullCar(a=1.1, b=1.5, track_f=1.45, track_r=1.45)
    sys = rb.vehicle_model(car)
    outs = ["z_c_ddot", "phi_c_ddot", "theta_c_ddot"]
    road = rb.FilteredNoiseRoad("D", correlation=0.5)
    m = rb.ConstantAcceleration(1.5, 2.0)
    t = np.linspace(0.0, 6.0, 301)
    p = st.pem(sys, road, m, t, outputs=outs, delay="pade")
    c = st.covariance(sys, road, m, np.linspace(0.0, 6.0, 6001), outputs=outs)
    for k in outs:
        np.testing.assert_allclose(p.rms[k], c.rms[k][::20], rtol=1e-3)


def test_comfort_value_outputs_are_the_pem_of_the_loop():
    """``comfort_value(..., outputs=)`` reads the unweighted RMS(t) off the PEM of the car
    with its weighting filters (more modes, another eigendecomposition): equal to the PEM of
    the car alone to 1e-12, and the noise's share equal to noise_variance's."""
    d = rb.synthesis.design("h2-of", rb.QuarterCar(m_s=320.0, k_s=19000.0))
    loop = d.closed_loop
    axes = [("z_s_ddot", "Wk", 1.0)]
    m = rb.ConstantAcceleration(1.0, 4.0)
    t = np.linspace(0.5, 4.0, 176)
    noise = {"n_acc": 0.02, "n_defl": 0.001}
    outs = ["z_s_ddot", "defl", "tire"]
    cv = st.comfort_value(loop, axes, "D", m, t, noise=noise, outputs=outs)
    ref = st.pem(loop, "D", m, t, outputs=outs)
    var = st.noise_variance(loop, noise, t, outputs=outs)
    for k in outs:
        np.testing.assert_allclose(cv["rms"].rms[k], np.sqrt(ref.rms[k]**2 + var[k]),
                                   rtol=1e-12)
    assert cv["a_v"] == pytest.approx(st.comfort_value(loop, axes, "D", m, t,
                                                       noise=noise)["a_v"], rel=1e-13)


def test_time_step_convergence():
    """With a fixed frequency grid the PEM time error falls at order >= 4."""
    m = rb.ConstantAcceleration(2.0)
    ref = st.pem(SYS, "C", m, np.linspace(0, 14, 2801), outputs=OUT)
    errs = []
    for steps in (100, 200, 400):
        t = np.linspace(0, 14, steps + 1)
        r = st.pem(SYS, "C", m, t, outputs=OUT)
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

    def f(x):
        return x**-2.0 * (1 + np.cos(2 * np.pi * 2.8 * x))

    ref = scipy.integrate.quad(f, 0.011, 11.0, limit=2000, epsabs=0, epsrel=1e-12)[0]
    assert w @ f(n) == pytest.approx(ref, rel=1e-6)


def test_step_integral_against_quadrature():
    """The exact-phase step's integral ∫_0^1 e^{z(1−σ)}(c0 + c1σ + c2σ²)dσ on both sides of
    the series/recurrence switch at abs(z) = 0.2, against scipy's quad; one coefficient at a
    time, so each of φ1, φ2 and 2φ3 is checked."""
    zs = np.array([1e-6 + 0j, 0.05 - 0.1j, 0.19 + 0.05j, 0.21j, -0.7 + 2j, -3.0 - 40.0j])
    for c in np.eye(3):
        def f(s, z, part, c=c):
            v = np.exp(z * (1 - s)) * (c[0] + c[1] * s + c[2] * s * s)
            return v.real if part == 0 else v.imag
        got = st._step_integral(zs.copy(), np.exp(zs), *(np.full(zs.shape, x, complex)
                                                         for x in (c[0], c[1], 2 * c[2])))
        for z, g in zip(zs, got, strict=True):
            ref = complex(*(scipy.integrate.quad(f, 0, 1, args=(z, part), epsabs=1e-15,
                                                 limit=200)[0] for part in (0, 1)))
            assert abs(g - ref) < 1e-13


def test_evolutionary_psd_integrates_to_the_variance():
    m = rb.ConstantAcceleration(2.0)
    r = st.pem(SYS, "C", m, np.linspace(0, 14, 141), outputs=OUT)
    e = r.epsd
    np.testing.assert_allclose(e.variance("z_c_ddot"), r.rms["z_c_ddot"] ** 2, rtol=1e-12)
    f = np.linspace(0, 400, 40001)
    S = e.psd("z_c_ddot", f)
    k = 100  # t = 10 s, v = 20 m/s
    assert np.trapezoid(S[:, k], f) == pytest.approx(r.rms["z_c_ddot"][k] ** 2, rel=2e-2)
    band = (f > 0.3) & (f < 20)
    assert 0.5 < f[band][np.argmax(S[band, k])] < 10.0


def test_stationary_psd_integrates_to_the_stationary_rms():
    f = np.linspace(0.01, 200.0, 200000)
    for car in (rb.HalfCar(), rb.FullCar()):
        sys = rb.vehicle_model(car)
        S = st.stationary_psd(sys, "C", 20.0, f, outputs=["z_c_ddot"])["z_c_ddot"]
        ref = st.stationary_rms(sys, "C", 20.0, outputs=["z_c_ddot"])["z_c_ddot"]
        assert math.sqrt(np.trapezoid(S, f)) == pytest.approx(ref, rel=5e-3)


def test_bad_input():
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 5, 51)
    with pytest.raises(ParameterError) as e:
        st.pem(SYS, "C", m, t, outputs=OUT, n_freq=41)
    assert e.value.field == "n_freq" and ">=" in e.value.allowed
    with pytest.raises(ParameterError, match="outputs"):
        st.pem(SYS, "C", m, t, outputs=["z_c_dddot"])
    stopped = rb.ConstantAcceleration(-2.0, v0=2.0)  # stands still after 1 s
    with pytest.raises(ParameterError, match="motion"):
        st.pem(SYS, "C", stopped, np.linspace(2, 5, 31), outputs=OUT)
    with pytest.raises(ParameterError, match="n_runs"):
        st.monte_carlo(SYS, "C", m, t, n_runs=1, outputs=OUT)
    with pytest.raises(ParameterError, match="road_class"):
        st.pem(SYS, "Q", m, t, outputs=OUT)
    with pytest.raises(ParameterTypeError, match="road"):
        st.covariance(SYS, rb.ISORoad("C"), m, t)
    with pytest.raises(TypeError):
        st.pem(SYS, "C", m, t, OUT)  # options are keyword-only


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


@pytest.mark.slow
def test_pade_table_at_the_speeds_it_names(tmp_path):
    """A long run with a coarse curve grid: the Padé table is computed at the exact time each
    speed is reached, not interpolated between far-apart curve points (0.1 printed −3.2 %
    where −24 % is true). Reference: PEM ending exactly at that time."""
    from ridebands.analyses import rms_cases
    from ridebands.scenario import Scenario

    sc = Scenario(duration=56.0)
    r = rms_cases(sc, [0.5])
    row = {x["speed"]: x for x in r.pade_rows}[25.0]
    t_end = 50.0  # 25 m/s at 0.5 m/s²
    m = rb.ConstantAcceleration(0.5)
    grid = np.linspace(0.0, t_end, 2501)
    e = st.pem(SYS, "C", m, grid, outputs=OUT, keep_spectrum=False)
    p = st.pem(SYS, "C", m, grid, outputs=OUT, delay="pade", keep_spectrum=False)
    want = p.rms["z_c_ddot"][-1] / e.rms["z_c_ddot"][-1] - 1
    assert row["z_c_ddot"] == pytest.approx(want, abs=2e-3)
    assert want < -0.15


@pytest.mark.parametrize("scale, dt", [(1.0, 1e-3), (30.0, 1e-3), (300.0, 1e-3), (30.0, 0.05)])
def test_van_loan_blocks_equal_scipy_block_exponential(scale, dt):
    """The block-wise squarings give scipy's expm([[−A, BBᵀ], [0, Aᵀ]]Δt) to 1e-13 relative,
    from slow to stiff ‖A‖₁Δt (0.005 … 100; both exponentials round at ~1e-14 there)."""
    rng = np.random.default_rng(int(scale))
    A = rng.standard_normal((4, 7, 7)) * scale - np.eye(7) * scale
    B = rng.standard_normal((4, 7, 3))
    BBt = B @ np.swapaxes(B, -1, -2)
    Phi, Qd = st._van_loan(A, BBt, dt)
    for k in range(4):
        M = np.zeros((14, 14))
        M[:7, :7], M[:7, 7:], M[7:, 7:] = -A[k] * dt, BBt[k] * dt, A[k].T * dt
        E = scipy.linalg.expm(M)
        ref_phi = E[7:, 7:].T
        ref_q = ref_phi @ E[:7, 7:]
        assert np.abs(Phi[k] - ref_phi).max() <= 1e-13 * np.abs(ref_phi).max()
        assert np.abs(Qd[k] - ref_q).max() <= 1e-13 * np.abs(ref_q).max()
