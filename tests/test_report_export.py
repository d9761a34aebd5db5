"""The report's parts (#26) against independent references: the raw RMS it prints, the mode
jumps it warns of, the broken limits with their reasons, the provenance; the loop margins
against the disk-margin formula; the exported controller against the design; the figures'
one colour per design."""

import dataclasses
import json

import control
import numpy as np
import pytest
import scipy.io

import ridebands as rb
from ridebands import plotting, report, study
from ridebands.errors import ConfigError, DesignError, ParameterError
from ridebands.scenario import Scenario
from ridebands.synthesis import Constraints
from ridebands.synthesis.export import export_controller, loop_margins, loop_plant
from ridebands.timefreq import DynamicBand


@pytest.fixture(scope="module")
def quarter_study():
    """A short quarter-car study with an ideal (lqr) and a buildable (h2-of) design."""
    sc = Scenario(vehicle=rb.QuarterCar(), duration=3.0,
                  controllers={"methods": ["passive", "lqr", "h2-of"], "band": [1.0, 3.0]})
    return study.run_study(sc, realism=False)


@pytest.fixture(scope="module")
def designs():
    car = rb.QuarterCar()
    return {"lqr": rb.synthesis.design_lqr(car, check=None),
            "h2-of": rb.synthesis.design_h2_of(car, check=None)}


def test_report_says_what_was_compared_and_marks_the_winner(quarter_study):
    r = quarter_study
    page = report.render_report(r, {}, command="ridebands study --vehicle quarter")
    assert "What was compared" in page and "The model leaves out" in page
    assert "<b>lqr</b>: LQR" in page and "controller: a static gain" in page
    n = r.designs["h2-of"].controller.nstates
    assert n > 0 and f"controller: {n} states" in page
    assert r.recommended() == "h2-of" and "<th>h2-of ★</th>" in page
    assert f"ridebands {rb.__version__}" in page and "ridebands study --vehicle quarter" in page
    assert r.realism == [] and "The cost of realism" not in page  # realism=False


def test_report_prints_the_raw_rms_of_the_realisation(quarter_study):
    """The raw RMS beside the weighted one is the RMS of the shared realisation's samples."""
    r = quarter_study
    page = report.render_report(r, {})
    for k in r.metrics:
        x = r.responses[k]["z_s_ddot"]
        assert f"{float(np.sqrt(np.mean(x**2))):.4g}" in page
        assert f"{r.metrics[k]['a_w']:.4g}" in page
    assert "Weighted and raw RMS of every axis" in page


def test_margins_in_the_study_and_report(quarter_study):
    r = quarter_study
    assert set(r.margins) == {"lqr", "h2-of"}
    assert r.margins["lqr"]["closed_loop_check"] < 1e-8
    page = report.render_report(r, {})
    assert "Loop margins at the plant input" in page
    assert f"{r.margins['h2-of']['disk_margin']:.3f}" in page
    d = r.to_dict()["controllers"]["lqr"]["margins"]
    assert d["disk_margin"] == pytest.approx(r.margins["lqr"]["disk_margin"])
    assert len(d["poles"]) == r.designs["lqr"].closed_loop.nstates


def test_band_changes_are_found():
    t = np.arange(6.0)

    def band(f):
        f = np.asarray(f, float)
        return DynamicBand(t, f, 0.8 * f, 1.2 * f, np.ones(6), np.ones(6))

    assert report._band_changes(band([1.0, 1.1, 1.2, 8.0, 8.1, 8.2])) == [(3.0, 1.2, 8.0)]
    assert report._band_changes(band([6.0, 6.5, 7.0, 8.0, 9.0, 9.5])) == []
    assert report._band_changes(band([np.nan, 1.0, np.nan, 1.1, 5.0, 5.0])) == [(4.0, 1.1, 5.0)]
    # with the car's modes: a factor 2 within one mode's reach is not a change of mode
    modes = [1.2, 8.3]
    assert report._band_changes(band([0.5, 1.2, 1.2, 8.0, 8.0, 8.0]), modes) == [(3.0, 1.2, 8.0)]


def test_a_broken_limit_is_on_the_page_with_its_reason():
    sc = Scenario(vehicle=rb.QuarterCar(), duration=3.0, road_class="E",
                  constraints=Constraints(stroke=0.01),
                  controllers={"methods": ["passive", "lqr"], "band": [1.0, 3.0]})
    r = study.run_study(sc, realism=False)
    assert r.status["lqr"]["status"] == "breaks limits"
    page = report.render_report(r, {})
    assert "<b>lqr</b>: breaks limits — " + r.status["lqr"]["message"][:40] in page
    if "lqr" in r.metrics:  # a stroke cell of a broken stroke limit is marked
        assert "class=bad" in page


def test_loop_plant_closes_the_designs_own_loop(designs):
    """feedback(P, K, +1) of the rebuilt plant has the poles of the design's closed loop."""
    for d in designs.values():
        P = loop_plant(d)
        assert P.input_labels == d.controller.output_labels
        assert P.output_labels == d.controller.input_labels
        a = np.sort_complex(np.linalg.eigvals(control.feedback(P, d.controller, sign=1).A))
        b = np.sort_complex(np.linalg.eigvals(d.closed_loop.A))
        assert a.size == b.size and np.allclose(a, b, rtol=1e-7, atol=1e-7)


def test_disk_margin_against_its_formula(designs):
    """Balanced disk margin α = 1 / max_ω |S − 1/2| of the SISO loop L = −K·P, computed here
    on a fine grid with numpy; the classical margins are at least the disk ones."""
    for d in designs.values():
        m = loop_margins(d)
        P, K = loop_plant(d), d.controller
        w = 2 * np.pi * np.geomspace(0.05, 200, 20000)
        L = np.asarray((-K * P)(1j * w)).ravel()
        alpha = 1 / np.max(np.abs(1 / (1 + L) - 0.5))
        assert m["disk_margin"] == pytest.approx(alpha, rel=0.02)
        lp = next(iter(m["loops"].values()))
        assert lp["disk_margin"] == pytest.approx(m["disk_margin"], rel=1e-9)  # one actuator
        if lp["gain_margin_db"] is not None:
            assert abs(lp["gain_margin_db"]) >= 0.98 * lp["disk_gain_margin_db"]
        if lp["phase_margin_deg"] is not None:
            assert lp["phase_margin_deg"] >= 0.98 * lp["disk_phase_margin_deg"]


def test_no_margins_without_feedback():
    class Bank:
        method = "scheduled"
        controller = None

    with pytest.raises(DesignError, match="no single LTI controller"):
        loop_plant(Bank())


def test_export_json_and_mat_give_the_controller_back(designs, tmp_path):
    d = designs["h2-of"]
    K = d.controller
    out = d.export(tmp_path / "K.json", fs=1000.0)
    j = json.loads((tmp_path / "K.json").read_text())
    assert j["inputs"] == list(K.input_labels) and j["outputs"] == list(K.output_labels)
    assert j["input_units"] == ["m/s²", "m"] and j["output_units"] == ["N"]
    assert j["dt"] == 0.0 and out["discrete"]["dt"] == pytest.approx(1e-3)
    back = control.ss(*(np.array(j[k]) for k in "ABCD"))
    for f in (0.5, 2.0, 10.0):
        s = 2j * np.pi * f
        assert np.allclose(back(s), K(s), rtol=1e-10)
    # the discrete controller matches the continuous one well below the Nyquist rate
    Kd = control.ss(*(np.array(j["discrete"][k]) for k in "ABCD"), 1e-3)
    z = np.exp(2j * np.pi * 1.0 * 1e-3)
    assert np.allclose(Kd(z), K(2j * np.pi * 1.0), rtol=1e-3)
    assert j["discrete"]["closed_loop_max_abs_pole"] < 1
    # the sampled closed loop's slowest pole is the continuous one's exp(λT)
    assert j["discrete"]["closed_loop_max_abs_pole"] == pytest.approx(
        j["discrete"]["continuous_max_abs_pole_sampled"], abs=1e-5)
    export_controller(d, tmp_path / "K.mat")
    m = scipy.io.loadmat(tmp_path / "K.mat")
    assert np.allclose(m["A"], K.A) and np.allclose(m["D"], K.D) and m["dt"].item() == 0.0
    assert [str(x[0]) for x in m["inputs"].ravel()] == list(K.input_labels)


def test_export_refuses_bad_input(designs, tmp_path):
    with pytest.raises(ParameterError, match="path"):
        export_controller(designs["lqr"], tmp_path / "K.txt")
    with pytest.raises(ParameterError, match="fs"):
        export_controller(designs["lqr"], tmp_path / "K.json", fs=-1.0)
    assert not (tmp_path / "K.json").exists()
    # a rate too low for the loop (below twice its fastest closed-loop pole): refused before
    # anything is sampled or written
    with pytest.raises(ParameterError, match="fs = 10 .*twice the fastest"):
        export_controller(designs["h2-of"], tmp_path / "K.json", fs=10.0)
    assert not (tmp_path / "K.json").exists()


def test_one_colour_per_design_in_every_figure(designs):
    import matplotlib.pyplot as plt

    car = rb.QuarterCar()
    loops = {k: d.closed_loop for k, d in designs.items()}
    fig, axes = plotting.plot_design_bode(loops, rb.quarter_car_model(car, road_input="velocity"))
    colours = {ln.get_label(): ln.get_color() for ln in axes[0, 0].get_lines()}
    assert colours["passive"] == "k"
    assert colours["lqr"] == plotting.design_color("lqr") != colours["h2-of"]
    assert axes.shape == (2, 1) and axes[1, 0].get_ylabel() == "phase (°)"
    plt.close(fig)
    m = {"passive": {"a_v": 1.0}, "h2-of": {"a_v": 0.5}, "lqr": {"a_v": 0.6}}
    fig, ax = plotting.plot_metrics(m, keys=["a_v"])
    bars = {p.get_label(): p for p in ax.containers}
    assert {k: b.patches[0].get_facecolor() for k, b in bars.items()} == {
        k: plt.matplotlib.colors.to_rgba(plotting.design_color(k)) for k in ("h2-of", "lqr")}
    plt.close(fig)


def test_vehicle_per_axle_is_halved_into_one_side():
    """`per = "axle"`: whole-car values halved; the modes (ratios of stiffness to mass) are
    those of the one-side car, the static tire loads half the whole car's."""
    side = rb.HalfCar()
    axle = {k: 2 * v for k, v in side.to_dict().items() if k not in ("a", "b")}
    sc = Scenario.from_dict({"vehicle": {"kind": "half", "per": "axle", **axle}})
    assert sc.vehicle.to_dict() == pytest.approx(side.to_dict(), rel=1e-15)
    same = Scenario.from_dict({"vehicle": {"kind": "half", "per": "side", **side.to_dict()}})
    assert same.vehicle == side
    assert np.allclose(rb.modes_hz(rb.half_car_model(sc.vehicle)),
                       rb.modes_hz(rb.half_car_model(side)))
    with pytest.raises(ConfigError, match="vehicle.per"):
        Scenario.from_dict({"vehicle": {"kind": "quarter", "per": "axle"}})
    with pytest.raises(ConfigError, match="vehicle.per"):
        Scenario.from_dict({"vehicle": {"kind": "half", "per": "wheel"}})


def test_own_car_example_is_the_compact_car():
    import pathlib

    sc = Scenario.from_toml(pathlib.Path(__file__).parent.parent / "examples" / "own_car.toml")
    car = sc.vehicle
    assert (2 * car.m_c, 2 * car.J_c, car.a, car.b) == (1100.0, 1500.0, 1.05, 1.55)
    assert sc.road_class == "B" and sc.motion.to_dict() == {"kind": "constant_speed", "v": 30.0}


def _numpy_response(sys, out, inp, f):
    """C(jωI − A)⁻¹B + D of one channel, by numpy's dense solve (independent of
    python-control's evaluation)."""
    i, j = sys.output_labels.index(out), sys.input_labels.index(inp)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return np.array([C[i] @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - A, B[:, j]) + D[i, j]
                     for fk in f])


@pytest.mark.parametrize("car", [rb.QuarterCar(), rb.HalfCar(), rb.FullCar()],
                         ids=["quarter", "half", "full"])
def test_transmissibility_curves_are_the_loops_frequency_responses(car):
    """Every plotted stroke and tire-load curve equals |C(jωI − A)⁻¹B + D| of its loop's
    channel (the road velocity under the same wheel) at frequencies off the plot's grid,
    interpolated on the log grid — and the designs' curves differ from the passive car's."""
    passive = rb.vehicle_model(car, road_input="velocity")
    loops = {"lqr": rb.synthesis.design_lqr(car, check=None).closed_loop}
    fig, axes = plotting.plot_transmissibility(loops, passive, band=(1.0, 3.0))
    try:
        wheels = [o[len("defl"):] for o in passive.output_labels if o.startswith("defl")]
        per, cols = -(-len(wheels) // 2), min(len(wheels), 2)
        assert axes.shape == (2 * per, cols)
        for r, kind in enumerate(("defl", "tire")):
            for j, w in enumerate(wheels):
                ax = axes[r * per + j // cols, j % cols]
                lines = {ln.get_label(): ln for ln in ax.get_lines()}
                assert set(lines) == {"passive", "lqr"}
                assert ax.get_ylabel() == ("gain m/(m/s)" if kind == "defl" else "gain N/(m/s)")
                for label, sys in {"passive": passive, **loops}.items():
                    fx, gy = (np.asarray(v) for v in lines[label].get_data())
                    f = np.array([0.5, 1.3, 4.1, 9.7, 17.0])
                    ref = np.abs(_numpy_response(sys, f"{kind}{w}", f"q{w}_dot", f))
                    got = np.exp(np.interp(np.log(f), np.log(fx), np.log(gy)))
                    np.testing.assert_allclose(got, ref, rtol=2e-3, err_msg=f"{label} {kind}{w}")
                    # on the grid itself, to rounding
                    k = [10, 200, 390]
                    np.testing.assert_allclose(
                        gy[k], np.abs(_numpy_response(sys, f"{kind}{w}", f"q{w}_dot", fx[k])),
                        rtol=1e-9)
                p, a = (np.asarray(lines[k].get_ydata()) for k in ("passive", "lqr"))
                assert np.max(np.abs(np.log(a / p))) > 0.1  # the design changes the curve
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_the_report_shows_the_transmissibilities(quarter_study, tmp_path):
    files = report.write_study(quarter_study, tmp_path / "out")
    assert files["transmissibility"].stat().st_size > 10000
    page = files["report"].read_text()
    assert "Transmissibilities of the suspension strokes and the dynamic tire loads" in page


def test_the_report_names_the_weights_the_scenario_changed(quarter_study):
    r = quarter_study
    assert "Objective weights changed" not in report.render_report(r, {})  # the defaults
    sc = r.scenario.replace(lqr_weights={"stroke": 4.0},
                            comfort_weights=rb.synthesis.ComfortWeights(command=0.05))
    page = report.render_report(dataclasses.replace(r, scenario=sc), {})
    assert "LQR weights (lqr): stroke 4 (default 1)" in page
    assert "comfort weights (h2-of): command 0.05 (default 0.01)" in page


def test_the_figures_of_a_study_drawn_before_come_from_the_cache(quarter_study, tmp_path):
    """#26: a rerun's figures are the PNGs drawn for the same scenario and summary (byte for
    byte what drawing gives); a result that differs in any reported number is drawn anew."""
    from ridebands.cache import DesignCache

    cache = DesignCache(tmp_path / "cache")
    report.write_study(quarter_study, tmp_path / "a", cache=cache)
    assert "figures" not in cache.hits
    report.write_study(quarter_study, tmp_path / "b", cache=cache)
    assert cache.hits == ["figures"]
    drawn = report.write_study(quarter_study, tmp_path / "c")  # no cache: drawn
    for name in ("bode", "rms", "metrics"):
        assert (tmp_path / "b" / f"{name}.png").read_bytes() == drawn[name].read_bytes()
    other = dataclasses.replace(quarter_study, band_hz=(quarter_study.band_hz[0],
                                                        quarter_study.band_hz[1] + 0.5))
    report.write_study(other, tmp_path / "d", cache=cache)
    assert cache.hits == ["figures"]  # a different study: not from the cache
