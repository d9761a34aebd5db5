"""ISO 8608 road: table, PSD, FFT profiles against the direct harmonic sum and Welch,
the filtered-white-noise road of Eq. 2 against its analytic PSD and variance."""

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from ridebands import road
from ridebands.errors import ParameterError
from ridebands.motion import ConstantAcceleration, ConstantSpeed
from ridebands.road import RoadProfile, iso8608_psd


def test_iso8608_table():
    # ISO 8608 Table 1 (w = 2, n0 = 0.1): class C geometric mean is the paper's Eq. 1
    assert road.class_value("C") == pytest.approx(2.56e-4)
    classes = list(road.ISO8608)
    assert classes == list("ABCDEFGH")
    for i, c in enumerate(classes):
        lo, mean, hi = road.ISO8608[c]
        assert mean == pytest.approx(16e-6 * 4**i)
        if lo is not None and hi is not None:
            assert mean == pytest.approx(np.sqrt(lo * hi))
    with pytest.raises(ParameterError, match="road_class"):
        road.class_value("Z")
    with pytest.raises(ParameterError, match="level"):
        road.class_value("A", "lower")


def test_psd_law():
    n = np.array([0.01, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(iso8608_psd(n, "C"), 256e-6 * (n / 0.1) ** -2)
    with pytest.raises(ParameterError):
        iso8608_psd([0.0, 1.0])


@pytest.mark.slow
def test_height_matches_direct_harmonic_sum():
    """The FFT grid + spline equals the harmonic sum it represents: <= 1e-6 relative RMS
    for heights and <= 1e-5 for slopes at random positions (stated accuracy)."""
    p = RoadProfile.iso8608("C", 200.0, seed=3)
    x = np.random.default_rng(0).uniform(p.x_start, p.x_end, 6000)
    ref = p.harmonic_sum(x)
    err = np.sqrt(np.mean((p.height(x) - ref) ** 2) / np.mean(ref**2))
    assert err < 1e-6
    ref1 = p.harmonic_sum(x, derivative=1)
    err1 = np.sqrt(np.mean((p.slope(x) - ref1) ** 2) / np.mean(ref1**2))
    assert err1 < 1e-5
    # and on the grid itself it is exact to rounding
    xg, yg = p.grid()
    np.testing.assert_allclose(p.height(xg[::97]), p.harmonic_sum(xg[::97]), atol=1e-13)


def test_spline_error_converges_at_fourth_order():
    """Halving the grid spacing cuts the interpolation error ~16x (cubic spline, O(h^4))."""
    x = np.random.default_rng(1).uniform(0, 50, 3000)
    errs = []
    for ov in (8, 16):
        p = RoadProfile.iso8608("C", 50.0, seed=1, x_start=0.0, oversample=ov)
        ref = p.harmonic_sum(x)
        errs.append(np.sqrt(np.mean((p.height(x) - ref) ** 2)))
    order = np.log2(errs[0] / errs[1])
    assert 3.7 < order < 4.3, order


def test_seed_reproducible_and_batch_consistent():
    a = RoadProfile.iso8608("C", 100.0, seed=7)
    b = RoadProfile.iso8608("C", 100.0, seed=7, n_runs=3)
    x = np.linspace(0, 100, 50)
    np.testing.assert_array_equal(a.height(x), b.height(x)[0])
    assert not np.allclose(b.height(x)[1], b.height(x)[2])
    np.testing.assert_array_equal(b.realisation(2).height(x), b.height(x)[2])


def _octave_check(road_class, seed):
    p = RoadProfile.iso8608(road_class, 2000.0, seed=seed, x_start=0.0)
    dx = 0.05
    x = np.arange(0, 2000.0, dx)
    n, G = scipy.signal.welch(p.height(x), fs=1 / dx, nperseg=4096)  # 204.8 m segments
    ratios = []
    lo = 0.05
    while lo < 5.0 - 1e-9:
        hi = min(2 * lo, 5.0)
        sel = (n >= lo) & (n < hi)
        ratios.append(np.mean(G[sel]) / np.mean(iso8608_psd(n[sel], road_class)))
        lo = hi
    return np.array(ratios)


@pytest.mark.parametrize("road_class", ["A", "C", "H"])
def test_profile_psd_within_15_percent_per_octave(road_class):
    ratios = _octave_check(road_class, seed=0)
    assert ratios.size == 7
    assert np.all(np.abs(ratios - 1) < 0.15), ratios


def test_bad_profile_requests():
    with pytest.raises(ParameterError, match="road_class"):
        RoadProfile.iso8608("Z", 10.0)
    with pytest.raises(ParameterError, match="x_end"):
        RoadProfile.iso8608("C", -10.0)
    p = RoadProfile.iso8608("C", 10.0)
    with pytest.raises(ParameterError, match="x"):
        p.height([11.0])


def test_filter_psd_matches_iso_temporal_psd():
    """One-sided PSD of Eq. 2's output, 2·|H(j2πf)|² (unit-intensity W), equals the ISO
    temporal PSD G_d(n0)·n0²·v/(f² + (n_c v)²) for the ISO gain and 1/π of it for the
    paper's printed gain."""
    v = 17.0
    f = np.geomspace(0.05, 50, 30)
    target = 256e-6 * 0.1**2 * v / (f**2 + (0.01 * v) ** 2)
    for gain, factor in (("iso", 1.0), ("paper", 1 / np.pi)):
        sys = road.road_filter(v, "C", gain=gain)
        H = sys(2j * np.pi * f).ravel()
        np.testing.assert_allclose(2 * np.abs(H) ** 2, factor * target, rtol=1e-12)
    # at n >> n_c the spatial PSD G(f)·v is the ISO line
    sys = road.road_filter(v, "C")
    n = f / v
    S = 2 * np.abs(sys(2j * np.pi * f).ravel()) ** 2 * v
    big = n > 1.0
    np.testing.assert_allclose(S[big], iso8608_psd(n[big], "C"), rtol=1e-3)


def test_filter_variance_lyapunov_and_monte_carlo():
    var = road.road_filter_variance("C")
    assert var == pytest.approx(np.pi * 0.01 * 256e-6 / (2 * 0.01))
    assert np.sqrt(var) == pytest.approx(0.020, abs=0.0006)  # ~20 mm (docs/reference.md §2)
    for v in (5.0, 30.0):
        sys = road.road_filter(v, "C")
        P = control.lyap(sys.A, sys.B @ sys.B.T)
        assert P[0, 0] == pytest.approx(var, rel=1e-12)
    # Monte Carlo of the exact discretisation: 40000 independent chains, variance at 30 s
    t = np.linspace(0, 30, 301)
    q = road.filtered_noise_road(ConstantSpeed(20.0), t, "C", seed=5, n_runs=40000)
    assert np.var(q[:, -1]) == pytest.approx(var, rel=0.03)
    q = road.filtered_noise_road(ConstantSpeed(20.0), t, "C", seed=5, n_runs=40000, gain="paper")
    assert np.var(q[:, -1]) == pytest.approx(var / np.pi, rel=0.03)


def test_filtered_noise_exact_discretisation_under_acceleration():
    """Over a run from rest the lag-1 correlation of the samples is e^{-2π n_c Δs}: check
    the empirical autocovariance of 20000 chains against that law at two instants."""
    m = ConstantAcceleration(2.0)
    t = np.linspace(0, 14, 141)
    q = road.filtered_noise_road(m, t, "C", seed=2, n_runs=20000)
    var = road.road_filter_variance("C")
    for k in (20, 130):
        ds = m.s(t[k + 1]) - m.s(t[k])
        rho = np.mean(q[:, k] * q[:, k + 1]) / var
        assert rho == pytest.approx(np.exp(-2 * np.pi * 0.01 * ds), abs=0.03)


@pytest.mark.slow
def test_pade_profile_solves_eq14():
    """The Padé rear profile is the steady solution of the paper's Eq. 14 integrated in time
    with scipy (independent integrator) over an accelerating run."""
    L = 2.8
    p = RoadProfile.iso8608("C", 80.0, seed=4, x_start=-5.0, n_max=1.5)
    pade = p.pade_delayed(L)
    m = ConstantAcceleration(2.0, v0=3.0)

    def rhs(t, y):
        v = m.v(t)
        s = m.s(t)
        qf, dqf = p.height(s), v * p.slope(s)
        return -(2 * v / L) * y + (2 * v / L) * qf - dqf

    t_eval = np.linspace(0.5, 6.0, 200)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, 6.0), [float(pade.height(0.0))],
                                    t_eval=t_eval, rtol=1e-10, atol=1e-13, method="DOP853")
    ref = sol.y[0]
    got = pade.height(m.s(t_eval))
    assert np.max(np.abs(got - ref)) < 1e-6 * np.max(np.abs(ref)) * 10
    # same PSD: every harmonic keeps its amplitude
    np.testing.assert_allclose(np.abs(pade.coeffs), np.abs(p.coeffs), rtol=1e-14)


# -- two tracks ---------------------------------------------------------------------------

@pytest.mark.parametrize("w", [2.0, 2.5])
def test_isotropic_coherence_against_the_2d_integral(w):
    """Kamash & Robson: for an isotropic surface with the n^(−w) track spectrum the 2-D
    spectrum is ∝ κ^(−(w+1)), so γ(n, B) = ∫S2(√(n²+m²))cos(2πmB)dm / ∫S2(√(n²+m²))dm —
    computed here by quadrature, independently of the Bessel-function closed form."""
    import scipy.integrate

    for n in (0.02, 0.1, 0.4):
        for B in (0.5, 1.5):
            def s2(m, n=n):
                return (n * n + m * m) ** (-(w + 1) / 2)
            num = scipy.integrate.quad(s2, 0, np.inf, weight="cos", wvar=2 * np.pi * B)[0]
            den = scipy.integrate.quad(s2, 0, np.inf)[0]
            assert road.isotropic_coherence(n, B, w) == pytest.approx(num / den, rel=1e-7)


def test_two_track_first_track_is_the_one_track_road():
    one = RoadProfile.iso8608("C", 100.0, seed=9)
    two = road.ISORoad("C").profile(100.0, seed=9, tracks=(0.75, -0.75))
    x = np.linspace(0, 100, 200)
    np.testing.assert_array_equal(two.height(x, track=0), one.height(x))
    assert not np.allclose(two.height(x, track=1), one.height(x))
    same = road.ISORoad("C", coherence="identical").profile(100.0, seed=9, tracks=(0.75, -0.75))
    np.testing.assert_allclose(same.height(x, track=1), same.height(x, track=0), atol=1e-15)


def test_two_track_cross_spectrum_matches_the_coherence_per_octave():
    """Welch cross-spectrum of long two-track profiles (1.5 m apart) against G(n)·γ(n) of the
    isotropic model: within 10 % per octave wherever γ > 0.25 (where a cross-spectrum of this
    many averages is resolved); the estimate's own PSD normalises out the PSD's noise."""
    B = 1.5
    r = road.ISORoad("C")
    dx = 0.05
    x = np.arange(0, 4000.0, dx)
    cross, auto = [], []
    for seed in range(3):
        p = r.profile(4000.0, seed=seed, x_start=0.0, tracks=(B / 2, -B / 2))
        n, Gxy = scipy.signal.csd(p.height(x, 0), p.height(x, 1), fs=1 / dx, nperseg=8192)
        _, Gxx = scipy.signal.welch(p.height(x, 0), fs=1 / dx, nperseg=8192)
        cross.append(Gxy.real)
        auto.append(Gxx)
    Gxy, Gxx = np.mean(cross, axis=0), np.mean(auto, axis=0)
    lo, checked = 0.0125, 0
    while lo < 0.4:
        sel = (n >= lo) & (n < 2 * lo)
        gamma = road.isotropic_coherence(n[sel], B)
        if np.mean(gamma) > 0.25:
            ratio = np.mean(Gxy[sel]) / np.mean(r.psd(n[sel]) * gamma)
            assert ratio == pytest.approx(1.0, abs=0.10), (lo, ratio)
            G = r.psd(n[sel])
            assert np.mean(Gxy[sel]) / np.mean(Gxx[sel]) == pytest.approx(
                np.mean(G * gamma) / np.mean(G), rel=0.10)
            checked += 1
        lo *= 2
    assert checked >= 4


def test_road_objects_and_bad_input():
    assert road.as_road("d") == road.ISORoad("D")
    with pytest.raises(ParameterError, match="coherence"):
        road.ISORoad("C", coherence=1.5)
    with pytest.raises(ParameterError, match="coherence"):
        road.ISORoad("C", coherence="anisotropic")
    from ridebands.errors import ParameterTypeError

    with pytest.raises(ParameterTypeError):
        road.as_road(3)
    with pytest.raises(ParameterError, match="track"):
        RoadProfile.iso8608("C", 10.0).height([1.0], track=1)
    with pytest.raises(ParameterError, match="x"):
        RoadProfile.iso8608("C", 10.0).height([float("nan")])
    f = road.FilteredNoiseRoad("C", gain="paper")
    assert f.variance == pytest.approx(road.road_filter_variance("C") / np.pi)
