"""The paper's cantilever validation (§2.1.3): FE frequencies against Table 2 and the
continuous beam, the baselines against their textbook properties, PTIM against the
closed-form modal solution."""

import json
import math

import numpy as np
import pytest
import scipy.integrate

from ridebands import beam
from ridebands.cli import main
from ridebands.errors import ParameterError, SimulationError


def test_fe_frequencies_within_0p3_percent_of_table2():
    for n in (20, 40):
        f, _ = beam.Cantilever(n_elements=n).modes()
        np.testing.assert_allclose(f[:5], beam.PAPER_FREQUENCIES_HZ, rtol=3e-3)
    # and the continuous beam (1 + cos·cosh = 0) reproduces Table 2's ratios
    fc = beam.continuous_frequencies()
    np.testing.assert_allclose(fc, beam.PAPER_FREQUENCIES_HZ, rtol=3e-4)
    np.testing.assert_allclose(fc / fc[0], [1, 6.2669, 17.5475, 34.3861, 56.8426], rtol=1e-4)


def test_fe_converges_to_the_continuous_beam():
    fc = beam.continuous_frequencies()
    e = [abs(beam.Cantilever(n_elements=n).modes()[0][2] / fc[2] - 1) for n in (10, 20)]
    assert 12 < e[0] / e[1] < 20  # Hermite cubics: eigenvalue error O(h^4)


def test_section_and_material():
    b = beam.Cantilever()
    assert b.thickness == pytest.approx(0.01464, abs=1e-5)
    assert math.sqrt(b.EI / b.rhoA) == pytest.approx(beam.fitted_wave_constant(), rel=1e-12)
    assert beam.fitted_wave_constant() == pytest.approx(21.86, abs=0.01)


def test_static_deflection_matches_beam_theory():
    """Tip load P: deflection at x is P x²(3L − x)/(6EI) — cubic elements are exact here."""
    b = beam.Cantilever(n_elements=4)
    _, _, K = b.matrices()
    u = np.linalg.solve(K, b.shape_vector(1.0))
    for x in (0.3, 0.7, 1.0):
        assert b.shape_vector(x) @ u == pytest.approx(x**2 * (3 - x) / (6 * b.EI), rel=1e-12)


def test_modal_reference_is_the_exact_solution():
    """The closed-form response equals scipy's solve_ivp on the same modal equations."""
    b = beam.Cantilever(rayleigh=beam.rayleigh_for(0.02, 12.23, 695.34))
    M, C, K, Phi = b.modal_model(5)
    p = Phi.T @ b.shape_vector(0.3)
    r = b.shape_vector(0.7) @ Phi
    om = 2 * math.pi * 23.9

    def rhs(t, y):
        return np.concatenate([y[5:], p * math.sin(om * t) - C @ y[5:] - K @ y[:5]])

    t = np.linspace(0, 0.5, 51)
    sol = scipy.integrate.solve_ivp(rhs, (0, 0.5), np.zeros(10), t_eval=t, rtol=1e-11,
                                    atol=1e-16, method="DOP853")
    ref = beam.modal_response(b, 0.3, 0.7, 23.9, t, n_modes=5)
    np.testing.assert_allclose(ref, r @ sol.y[:5], rtol=0, atol=1e-8 * np.abs(ref).max())


@pytest.mark.parametrize("method,pe,ad", [("newmark", 3.2, 0.0), ("wilson", None, 8.4)])
def test_baselines_are_the_real_methods(method, pe, ad):
    """Bathe's charts at Δt/T = 0.1: trapezoidal PE 3.2 %, no decay; Wilson-θ AD 8.4 %."""
    got_pe, got_ad = beam.single_mode_properties(method, 0.1)
    if pe is not None:
        assert got_pe == pytest.approx(pe, abs=0.2)
    assert got_ad == pytest.approx(ad, abs=0.2)
    # the closed form of the trapezoidal rule: ω̄Δt = 2·atan(ωΔt/2)
    if method == "newmark":
        w_dt = 2 * math.pi * 0.1
        assert got_pe == pytest.approx(100 * (w_dt / (2 * math.atan(w_dt / 2)) - 1), abs=1e-6)


def test_baselines_second_order_on_one_mode():
    """On a single forced mode both baselines converge at order 2 (their textbook order)."""
    v = beam.validate(load_hz=[23.9], dts=[1e-3, 5e-4, 2.5e-4], duration=1.0, n_modes=1)
    assert v.orders["newmark"] == pytest.approx(2.0, abs=0.1)
    assert v.orders["wilson"] == pytest.approx(2.0, abs=0.1)


@pytest.fixture(scope="module")
def default_run():
    return beam.validate()


@pytest.mark.slow
def test_paper_figures(default_run):
    v = default_run
    err = {(c["load_hz"], c["dt"]): c["errors"] for c in v.cases}
    e = err[(23.9, 1e-3)]
    assert e["ptim_gl3"] <= 1e-5
    assert e["newmark"] >= 1000 * e["ptim_gl3"] and e["wilson"] >= 1000 * e["ptim_gl3"]
    assert err[(23.9, 1e-4)]["ptim_gl3"] <= 1e-10
    assert v.orders["ptim_gl3"] >= 5
    assert v.orders["ptim_linear"] == pytest.approx(2.0, abs=0.05)
    # the baselines converge, but below their textbook order 2 on this undamped five-mode beam
    # (docs/validation.md explains the saturated phase error of the higher modes)
    assert 0.8 < v.orders["newmark"] < 2.2 and 0.8 < v.orders["wilson"] < 2.2
    for c in v.cases:
        assert c["errors"]["newmark"] > c["errors"]["ptim_gl3"]


def test_product_gl3_survives_stiff_modes():
    """On every FE mode (up to 83 kHz) the paper's GL3 quadrature degrades to order 2,
    the product form keeps its accuracy (docs/validation.md)."""
    v = beam.validate(load_hz=[23.9], dts=[1e-3, 5e-4], duration=0.5, n_modes=None)
    e = v.cases[0]["errors"]
    assert e["ptim_gl3"] > 1e-4
    assert e["ptim_gl3_product"] < 1e-6


@pytest.mark.slow
def test_validate_cli_json_and_files(capsys, tmp_path):
    code = main(["validate", "--dt", "1e-3", "5e-4", "--duration", "0.8", "--json",
                 "--out", str(tmp_path)])
    out, _ = capsys.readouterr()
    assert code == 0
    d = json.loads(out)
    assert set(d) == {"natural_frequencies_hz", "cases", "orders"}
    assert set(d["natural_frequencies_hz"]) == {"fe", "analytic", "paper"}
    assert len(d["natural_frequencies_hz"]["fe"]) == 5
    assert {c["load_hz"] for c in d["cases"]} == {4.0, 23.9} and len(d["cases"]) == 4
    assert set(d["cases"][0]["errors"]) == {"ptim_gl3", "ptim_linear", "newmark", "wilson"}
    assert set(d["orders"]) == {"ptim_gl3", "ptim_linear", "newmark", "wilson"}
    lines = (tmp_path / "errors.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("load_hz,dt,ptim_gl3")
    assert (tmp_path / "beam_response_4hz.png").stat().st_size > 10000
    assert (tmp_path / "beam_response_23.9hz.png").stat().st_size > 10000


@pytest.mark.parametrize("argv,needle", [
    (["--dt", "0"], "dt"), (["--dt", "3"], "dt"), (["--load-x", "1.2"], "load_x"),
    (["--response-x", "0"], "response_x"), (["--elements", "1"], "n_elements"),
    (["--load-hz", "-4"], "load_hz"), (["--modes", "x"], "--modes"),
])
def test_validate_bad_input(capsys, argv, needle):
    code = main(["validate", *argv])
    _, err = capsys.readouterr()
    assert code == 2 and needle in err and "Traceback" not in err


def test_api_errors():
    with pytest.raises(ParameterError, match="n_elements"):
        beam.Cantilever(n_elements=1)
    with pytest.raises(SimulationError, match="dt"):
        beam.validate(dts=[-1e-3])
    with pytest.raises(ParameterError, match="x"):
        beam.Cantilever().shape_vector(1.5)
