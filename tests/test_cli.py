"""The ridebands command: JSON interface, files, exit status 2 on bad input."""

import json
import subprocess
import sys

import matplotlib.image
import pytest

from ridebands.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_json_paper_case(capsys):
    code, out, err = run(capsys, "simulate", "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d) == {"distance_m", "final_speed_mps", "duration_s", "fs_hz", "n_samples", "rms",
                      "peak", "modes_hz", "vehicle"}
    assert d["distance_m"] == pytest.approx(196.0) and d["final_speed_mps"] == pytest.approx(28.0)
    assert d["n_samples"] == 14001
    assert d["modes_hz"] == pytest.approx([0.822, 0.911, 8.309, 8.537], abs=0.002)
    assert set(d["rms"]) == {"z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r"}
    assert all(d["peak"][k] >= d["rms"][k] > 0 for k in d["rms"])


def test_simulate_out_writes_csv_and_figures(capsys, tmp_path):
    code, _, _ = run(capsys, "simulate", "--duration", "3", "--out", str(tmp_path))
    assert code == 0
    lines = (tmp_path / "response.csv").read_text().splitlines()
    assert lines[0].split(",")[:4] == ["t", "speed", "q_f", "q_r"] and len(lines) == 3002
    for name in ("fig6_road.png", "fig7_wheel_inputs.png", "fig8_body_response.png"):
        img = matplotlib.image.imread(tmp_path / name)
        assert img.shape[0] > 200 and img.shape[1] > 300
    assert not list(tmp_path.glob(".*.tmp"))  # nothing half-written left behind


@pytest.mark.parametrize("argv,needle", [
    (["--road-class", "Z"], "road.class"),
    (["--fs", "50"], "fs"),
    (["--duration", "0"], "duration"),
    (["--duration", "-3"], "duration"),
    (["--config", "/nonexistent.toml"], "config"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = run(capsys, "simulate", *argv)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if "error" in ln]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err


def test_unknown_config_key_exits_2(capsys, tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[vehicle]\nk_front = 1.0\n")
    code, _, err = run(capsys, "simulate", "--config", str(p))
    assert code == 2 and "vehicle.k_front" in err


def test_out_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = run(capsys, "simulate", "--duration", "1", "--out", str(f))
    assert code == 2 and "--out" in err


@pytest.mark.slow
def test_module_entry_point_help():
    r = subprocess.run([sys.executable, "-m", "ridebands", "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "simulate" in r.stdout
    r = subprocess.run([sys.executable, "-m", "ridebands", "simulate", "--fs", "10"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr


@pytest.mark.parametrize("vehicle,inputs", [("quarter", ["q"]),
                                            ("full", ["q_fl", "q_fr", "q_rl", "q_rr"])])
def test_simulate_other_vehicles(capsys, tmp_path, vehicle, inputs):
    code, out, _ = run(capsys, "simulate", "--vehicle", vehicle, "--duration", "2", "--json",
                       "--out", str(tmp_path))
    assert code == 0 and json.loads(out)["vehicle"] == vehicle
    head = (tmp_path / "response.csv").read_text().splitlines()[0].split(",")
    assert head[2:2 + len(inputs)] == inputs


def test_method_choices_are_the_synthesis_methods():
    """cli.METHODS is written out (so --help does not load the synthesis layer): it must stay
    the library's list."""
    from ridebands import cli
    from ridebands.synthesis import METHODS

    assert cli.METHODS == METHODS


def test_help_loads_nothing_heavy():
    """`ridebands --help` parses before anything heavy loads (issue #26: ≤ 0.3 s): neither
    python-control, matplotlib, cvxpy nor scipy.signal is imported by the help of the command
    or of a subcommand, and `import ridebands` alone stays light while `rb.simulate` works."""
    probe = ("import sys, runpy\n"
             "sys.argv = ['ridebands', *sys.argv[1:]]\n"
             "try:\n    runpy.run_module('ridebands', run_name='__main__')\n"
             "except SystemExit:\n    pass\n"
             "heavy = [m for m in ('control', 'matplotlib', 'cvxpy', 'scipy.signal', 'scipy')\n"
             "         if m in sys.modules]\n"
             "print(','.join(heavy), file=sys.stderr)\n")
    for argv in (["--help"], ["study", "--help"], ["design", "--help"]):
        r = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True,
                           timeout=60)
        assert "usage: ridebands" in r.stdout, r.stderr
        assert r.stderr.strip().splitlines()[-1:] in ([], [""]), r.stderr
    r = subprocess.run([sys.executable, "-c", "import sys, ridebands as rb\n"
                        "assert 'control' not in sys.modules\n"
                        "assert callable(rb.simulate) and 'control' in sys.modules\n"
                        "from ridebands import HalfCar, simulation\n"
                        "print(HalfCar().kind, simulation.__name__)"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.split() == ["half", "ridebands.simulation"], r.stderr


@pytest.mark.parametrize("argv,needle", [
    (["study", "--methods", "lqr", "nonsense"], "--methods"),
    (["design", "--method", "lqr", "--export-fs", "100"], "--export-fs"),
    (["design", "--method", "lqr", "--export", "K.txt"], "--export"),
    (["design", "--method", "preview", "--export", "K.mat"], "--export"),
    (["design", "--method", "passive-opt", "--export", "K.json"], "--export"),
    (["design", "--method", "lqr", "--lookahead", "2"], "--lookahead"),
])
def test_new_flags_refuse_bad_input(capsys, tmp_path, argv, needle):
    """A bad flag is refused before any work: no output folder is made."""
    code, _, err = run(capsys, *argv, "--out", str(tmp_path / "o"))
    assert code == 2 and needle in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_design_export_writes_the_controller(capsys, tmp_path):
    """`design --export K.json --export-fs`: the file holds the design's controller, the one
    `--json` prints (its size and signal names), and a stable sampled loop."""
    path = tmp_path / "K.json"
    code, out, err = run(capsys, "design", "--vehicle", "quarter", "--method", "lqr",
                         "--duration", "2", "--export", str(path), "--export-fs", "500",
                         "--json")
    assert code == 0, err
    k = json.loads(path.read_text())
    d = json.loads(out)
    assert k["inputs"] == d["controller"]["inputs"] == d["states"]
    assert k["D"][0] == pytest.approx(d["K"][0], rel=1e-12) and k["dt"] == 0.0
    assert k["discrete"]["dt"] == pytest.approx(1 / 500) and \
        k["discrete"]["closed_loop_max_abs_pole"] < 1
    assert "wrote the controller" in err


def test_study_methods_and_no_realism(capsys, tmp_path):
    """`--methods` replaces the config's methods (passive kept), `--no-realism` skips the
    cost of realism, the footer names the command."""
    out = tmp_path / "s"
    code, _, err = run(capsys, "study", "--vehicle", "quarter", "--duration", "2",
                       "--methods", "lqr", "h2-of", "--no-realism", "--no-cache",
                       "--out", str(out), "--json")
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert list(s["controllers"]) == ["passive", "lqr", "h2-of"] and s["realism"] == []
    page = (out / "report.html").read_text()
    assert "The cost of realism" not in page and "--methods lqr h2-of --no-realism" in page


def test_a_second_sigterm_while_the_command_stops_is_ignored(capsys):
    """#25 T2: SIGTERM is an interrupt once. A command that catches it and cleans up (the
    study prints what it completed) is not cut short by a second SIGTERM — 0.3 raised a
    second KeyboardInterrupt there, once from the handler's restore (a traceback) — and the
    handler in place before is back afterwards."""
    import os
    import signal
    import time
    import types

    from ridebands import cli

    steps = []

    def command(args):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
            steps.append("not interrupted")
        except KeyboardInterrupt:
            os.kill(os.getpid(), signal.SIGTERM)  # e.g. the supervisor's, after timeout's
            time.sleep(0.05)
            steps.append("cleaned up")
            return 7
        return 0

    before = signal.getsignal(signal.SIGTERM)
    args = types.SimpleNamespace(func=command, command="test")
    assert cli._run(args) == 7
    assert steps == ["cleaned up"]
    assert signal.getsignal(signal.SIGTERM) is before
    assert "interrupted" not in capsys.readouterr().err
