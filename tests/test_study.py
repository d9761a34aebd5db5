"""The main job: run_study, summary.json against the API, honesty on a rough road, the
report in headless Chromium, interrupts (SIGINT and SIGTERM) that leave the output folder
whole, ridebands paper and bode, the vehicle family."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

import ridebands as rb
from ridebands import comfort, report, study
from ridebands.cli import main
from ridebands.scenario import Scenario


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """A short study (passive, LQR, FF-H∞): the same code path as the default one."""
    sc = Scenario(duration=8.0)
    r = study.run_study(sc, methods=["passive", "lqr", "ffhinf"])
    out = tmp_path_factory.mktemp("study") / "out"
    paths = report.write_study(r, out)
    return r, out, paths


def test_results_keep_the_controllers_order(tmp_path):
    """The loops' statistics are computed largest first (on workers, as they finish), but the
    results — which the figures colour by — keep the controllers' order. The RMS figure's
    caption says which loops start above zero (their sensor noise), and it is so."""
    sc = Scenario(vehicle=rb.QuarterCar(m_s=300.0), duration=2.0, road_class="D", seed=4,
                  controllers={"methods": ["passive", "lqr", "h2-of"], "band": [1.0, 3.0]})
    r = study.run_study(sc)
    assert r.designs["h2-of"].closed_loop.nstates > r.designs["lqr"].closed_loop.nstates
    assert list(r.rms) == list(r.metrics) == ["passive", "lqr", "h2-of"]
    z = list(r.rms["passive"].rms)[0]
    early = {k: v.rms[z][1] / v.rms[z].max() for k, v in r.rms.items()}  # one step in
    assert early["h2-of"] > 0.1 and early["lqr"] < 0.01 and early["passive"] < 0.01
    report.write_study(r, tmp_path / "o")
    page = (tmp_path / "o" / "report.html").read_text()
    assert "; h2-of start above zero: the sensor noise reaches the body" in page


@pytest.mark.slow
def test_summary_json_equals_the_api(small_study):
    r, out, _ = small_study
    s = json.loads((out / "summary.json").read_text())
    assert set(s["controllers"]) == {"passive", "lqr", "ffhinf"}
    assert s["scenario"] == r.scenario.to_dict()
    keys = set(study.metric_keys(r.scenario.vehicle))
    for name, m in s["controllers"].items():
        assert keys | {"status", "message"} <= set(m)
        assert {k: m[k] for k in keys} == pytest.approx(r.metrics[name], rel=1e-12)
        assert m["status"] == "ok"
    y = r.responses["lqr"]
    fs = r.scenario.fs
    assert s["controllers"]["lqr"]["a_w"] == pytest.approx(comfort.a_w(y["z_c_ddot"], fs, "Wk"),
                                                           rel=1e-12)
    av = comfort.point_vibration_total([comfort.a_w(y["z_c_ddot"], fs, "Wk"),
                                        comfort.a_w(y["phi_c_ddot"], fs, "We", factor=0.4)])
    assert s["controllers"]["lqr"]["a_v"] == pytest.approx(av, rel=1e-12)
    assert s["controllers"]["ffhinf"]["band_peak"] == pytest.approx(
        r.designs["ffhinf"].verified["band_peak"], rel=1e-12)
    assert s["controllers"]["passive"]["force_peak_n"] == 0.0
    assert s["recommended"] == r.recommended() and s["linear_model_valid"] is True
    lines = (out / "table.csv").read_text().splitlines()
    assert lines[0].split(",")[:2] == ["controller", "status"] and len(lines) == 4


@pytest.mark.slow
def test_report_is_self_contained_with_computed_conclusions(small_study):
    r, out, _ = small_study
    page = (out / "report.html").read_text()
    # bode, transmissibility, rms, spectrograms, metrics, dfd and the pole map (lqr and
    # ffhinf have loops)
    assert page.count("data:image/png;base64,") == 7 and "src=\"http" not in page
    best = r.best_ideal()  # passive, lqr, ffhinf: only ideal designs, so no recommendation
    assert r.recommended() is None and "none is recommended" in page
    assert f"Bound, not buildable: {best}" in page
    assert f"{r.metrics[best]['a_v']:.3f}" in page
    assert not list(out.parent.glob(".out.*"))  # no staging folder left behind


@pytest.mark.slow
def test_a_rough_road_study_reports_its_breaks_honestly():
    """Class E: the passive car lifts a wheel (the linear model does not hold — said in the
    JSON and the report), LQR breaks its stroke and tire-load limits on this road and is
    reported as failing with the value, never recommended."""
    sc = Scenario(road_class="E", duration=14.0)
    r = study.run_study(sc, methods=["passive", "lqr"])
    assert r.linear_model_valid is False
    assert any("lifts a wheel" in n for n in r.notes)
    st = r.status["lqr"]
    assert st["status"] == "breaks limits"
    assert st["broken"]["stroke"][0] > 0.08 and st["broken"]["tire_load_ratio"][0] > 1.0
    assert r.recommended() is None
    d = r.to_dict()
    assert d["recommended"] is None and d["linear_model_valid"] is False
    assert d["controllers"]["lqr"]["status"] == "breaks limits"
    text = " ".join(report.conclusions(r))
    assert "lifts a wheel" in text and "none is recommended" in text
    assert "lqr: breaks limits" in text


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.mark.slow
@pytest.mark.skipif(_chromium() is None and not os.environ.get("CI"),
                    reason="headless Chromium not installed (CI installs Debian's chromium)")
def test_report_opens_in_headless_chromium(small_study, tmp_path):
    """Every image decodes (natural size > 0) in a real browser; a screenshot is saved."""
    chromium = _chromium()
    assert chromium, "CI must provide chromium (.ci/run installs it)"
    _, out, _ = small_study
    page = (out / "report.html").read_text()
    probe = ("<script>window.addEventListener('load', () => { document.title = JSON.stringify("
             "[...document.images].map(i => [i.complete, i.naturalWidth, i.naturalHeight])); "
             "});</script></body>")
    probed = tmp_path / "probe.html"
    probed.write_text(page.replace("</body>", probe))
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000"]
    dom = subprocess.run([chromium, *flags, "--dump-dom", probed.as_uri()], capture_output=True,
                         text=True, timeout=120).stdout
    title = dom.split("<title>")[1].split("</title>")[0]
    sizes = json.loads(title.replace("&quot;", '"'))
    assert len(sizes) == 7  # bode, transmissibility, rms, spectrograms, metrics, dfd, poles
    assert all(ok and w > 300 and h > 200 for ok, w, h in sizes), sizes
    shot = tmp_path / "report_screenshot.png"
    subprocess.run([chromium, *flags, "--window-size=1300,2600", f"--screenshot={shot}",
                    (out / "report.html").as_uri()], capture_output=True, timeout=120)
    assert shot.stat().st_size > 50000


def test_study_cli_bad_input(capsys, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[controllers]\nmethods = ['passive', 'fuzzy']\n")
    assert main(["study", "--config", str(p), "--out", str(tmp_path / "o")]) == 2
    p.write_text("[vehicle]\nm_c = -1.0\n")
    assert main(["study", "--config", str(p), "--out", str(tmp_path / "o")]) == 2
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["study", "--out", str(f), "--duration", "2"]) == 2
    other = tmp_path / "mine"
    other.mkdir()
    (other / "thesis.tex").write_text("do not delete")
    assert main(["study", "--out", str(other), "--duration", "2",
                 "--config", str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert "controllers.methods" in err and "vehicle.m_c" in err and "--out" in err
    assert "Traceback" not in err
    assert (other / "thesis.tex").read_text() == "do not delete"


def test_study_interrupt_leaves_the_folder_as_it_was(monkeypatch, capsys, tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / ".ridebands").write_text("written by ridebands study\n")
    (out / "summary.json").write_text('{"old": true}')

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(study, "run_study", lambda sc, progress=None, cache=None,
                        realism=True: progress(
        "study: DFD of the passive car [0.1 s]") or object())
    monkeypatch.setattr(report, "write_study", boom)
    code = main(["study", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 130 and "completed stages: DFD of the passive car" in err
    assert (out / "summary.json").read_text() == '{"old": true}'
    assert not (out / "report.html").exists()


@pytest.mark.slow
def test_sigterm_is_an_interrupt_and_leaves_no_mixed_folder(tmp_path):
    """SIGTERM during a study exits 130 like Ctrl-C, leaves no temporary file, and the old
    results stay whole (the new set is swapped in only when complete)."""
    out = tmp_path / "o"
    def args(*extra):
        return [sys.executable, "-m", "ridebands", "study", "--out", str(out), "--vehicle",
                "quarter", *extra]

    assert subprocess.run(args("--duration", "3"), capture_output=True,
                          timeout=600).returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # 30 s without the cache: about 25 s of work, so the signal lands mid-run (at 6 s with
    # the cache warm the study was done in 4.2 s, just after the signal)
    proc = subprocess.Popen(args("--duration", "30", "--no-cache"), stderr=subprocess.PIPE,
                            text=True)
    time.sleep(4.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-1500:]
    assert "interrupted" in err
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before
    leftovers = [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")
                 or ".staging-" in p.name or ".old-" in p.name]
    assert leftovers == []


@pytest.mark.slow
def test_paper_command(tmp_path):
    r = subprocess.run([sys.executable, "-m", "ridebands", "paper", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "paper.md").read_text()
    for item in ("Table 1", "Table 2", "Figs. 4–5", "Fig. 6", "Fig. 7", "Fig. 8", "Fig. 9",
                 "Fig. 10"):
        assert f"## {item}" in md
    for png in ("validate/beam_response_4hz.png", "simulate/fig8_body_response.png",
                "rms/fig9_rms_time.png", "dfd_epsd/fig10b_dfd.png"):
        assert (tmp_path / png).stat().st_size > 10000
    assert "196.0 m" in md and "28.0 m/s" in md


def test_bode_command(tmp_path, capsys):
    assert main(["bode", "--controller", "lqr", "--band", "4", "7", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "bode.png").stat().st_size > 10000


@pytest.mark.slow
@pytest.mark.parametrize("car", [rb.QuarterCar(), rb.FullCar()])
def test_study_of_the_other_vehicles(car, tmp_path):
    # the full car's H∞ LMIs take minutes (the engine's tests cover them on random plants):
    # its study runs the Riccati designs
    methods = ["passive", "lqr", "ffhinf"] if isinstance(car, rb.QuarterCar) else \
        ["passive", "lqr", "h2"]
    sc = Scenario(vehicle=car, duration=5.0, controllers={"methods": methods, "band": "auto"})
    r = study.run_study(sc)
    keys = set(study.metric_keys(car))
    assert keys <= set(r.metrics["lqr"])
    if isinstance(car, rb.FullCar):
        assert "roll_w" in keys and r.metrics["passive"]["roll_w"] > 0
    assert r.metrics["lqr"]["a_v"] < r.metrics["passive"]["a_v"]
    report.write_study(r, tmp_path / "o")
    assert (tmp_path / "o" / "report.html").stat().st_size > 50000


@pytest.mark.slow
def test_default_study_from_the_command_line(tmp_path):
    """The README's first command: the full default study, end to end."""
    out = tmp_path / "ridebands-study"
    r = subprocess.run([sys.executable, "-m", "ridebands", "study", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads((out / "summary.json").read_text())
    m = s["controllers"]
    assert {"passive", "lqr"} <= set(m)
    assert m["lqr"]["a_w_exact"] <= 0.6 * m["passive"]["a_w_exact"]
    for name, c in m.items():
        if name != "passive" and c["status"] == "ok":
            assert c["stroke_peak_f_m"] <= 0.08 and c["tire_load_ratio_peak"] <= 1.0
            assert c["force_peak_n"] <= 2500.0
    assert "study: done in" in r.stderr and "Warning" not in r.stderr
    for png in ("bode.png", "rms.png", "spectrograms.png", "metrics.png", "dfd.png"):
        assert (out / png).stat().st_size > 10000
