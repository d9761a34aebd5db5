"""The main job: run_study, summary.json against the API, the report in headless Chromium,
ridebands paper and bode, bad input."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from ridebands import comfort, study
from ridebands.cli import main
from ridebands.scenario import Scenario


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """A short study (passive, LQR, FF-H∞): the same code path as the default one."""
    sc = Scenario(duration=8.0)
    r = study.run_study(sc, methods=["passive", "lqr", "ffhinf"])
    out = tmp_path_factory.mktemp("study")
    paths = study.write_study(r, out)
    return r, out, paths


def test_summary_json_equals_the_api(small_study):
    r, out, _ = small_study
    s = json.loads((out / "summary.json").read_text())
    assert set(s["controllers"]) == {"passive", "lqr", "ffhinf"}
    assert s["scenario"] == r.scenario.to_dict()
    for name, m in s["controllers"].items():
        assert set(m) == set(study.METRIC_KEYS)
        assert m == pytest.approx(r.metrics[name], rel=1e-12)
    # and the metrics are what the underlying calls give
    y = r.responses["lqr"]
    fs = r.scenario.fs
    assert s["controllers"]["lqr"]["a_w"] == pytest.approx(comfort.a_w(y["z_c_ddot"], fs, "Wk"),
                                                           rel=1e-12)
    assert s["controllers"]["ffhinf"]["band_peak"] == pytest.approx(
        r.designs["ffhinf"].verified["band_peak"], rel=1e-12)
    assert s["controllers"]["passive"]["force_peak_n"] == 0.0
    lines = (out / "table.csv").read_text().splitlines()
    assert lines[0].split(",")[0] == "controller" and len(lines) == 4


def test_report_is_self_contained_with_computed_conclusions(small_study):
    r, out, _ = small_study
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 5 and "src=\"http" not in page
    best = r.best_active()
    assert f"comes from {best}" in page
    assert f"{r.metrics[best]['a_w']:.3f}" in page


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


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
    assert len(sizes) == 5
    assert all(ok and w > 300 and h > 200 for ok, w, h in sizes), sizes
    shot = out / "report_screenshot.png"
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
    assert main(["study", "--out", str(f)]) == 2
    err = capsys.readouterr().err
    assert "controllers.methods" in err and "vehicle.m_c" in err and "--out" in err
    assert "Traceback" not in err


def test_study_interrupt_leaves_no_report(monkeypatch, capsys, tmp_path):
    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(study, "write_study", boom)
    monkeypatch.setattr(study, "run_study", lambda sc, progress=None: progress(
        "study: DFD of the passive car [0.1 s]") or object())
    code = main(["study", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 130 and "completed stages: DFD of the passive car" in err
    assert not (tmp_path / "o" / "report.html").exists()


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



def test_default_study_from_the_command_line(tmp_path):
    """The README's first command: the full default study (five controllers), end to end."""
    out = tmp_path / "ridebands-study"
    r = subprocess.run([sys.executable, "-m", "ridebands", "study", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads((out / "summary.json").read_text())
    assert set(s["controllers"]) == {"passive", "lqr", "hinf", "ffhinf", "scheduled"}
    m = s["controllers"]
    assert m["lqr"]["a_w_exact"] <= 0.6 * m["passive"]["a_w_exact"]  # the #6 comfort figure
    for name in ("lqr", "hinf", "ffhinf", "scheduled"):
        assert m[name]["stroke_peak_f_m"] <= 0.08 and m[name]["tire_load_ratio_peak"] <= 1.0
        assert m[name]["force_peak_n"] <= 2500.0
    assert "study: done in" in r.stderr
    for png in ("bode.png", "rms.png", "spectrograms.png", "metrics.png", "dfd.png"):
        assert (out / png).stat().st_size > 10000
