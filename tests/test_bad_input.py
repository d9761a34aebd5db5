"""Bad input, as a new user would type it: every case of these tables must end in one line on
stderr and status 2 (command line) or a ridebands error naming the field (API) — no
traceback, no silent wrong result. Kept as tables so that a new case is one line."""

import math

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands import comfort, road, stochastic, timefreq
from ridebands import plotting as _pl
from ridebands.cli import main
from ridebands.errors import ConfigError, ParameterError, RidebandsError

# -- the command line -----------------------------------------------------------------------

_SCENARIO_FLAGS = [
    ["--road-class", "Z"], ["--road-class", ""], ["--road-class", "CC"], ["--road-class", "1"],
    ["--fs", "0"], ["--fs", "-1"], ["--fs", "50"], ["--fs", "nan"], ["--fs", "inf"],
    ["--fs", "abc"], ["--fs", "1e9"],
    ["--duration", "0"], ["--duration", "-3"], ["--duration", "nan"], ["--duration", "inf"],
    ["--duration", "x"], ["--duration", "1e9"],
    ["--accel", "nan"], ["--accel", "inf"], ["--accel", "abc"], ["--accel", "0"],
    ["--accel", "-2"], ["--accel", "1e9", "--duration", "1"],
    ["--v0", "-1"], ["--v0", "nan"], ["--v0", "x"],
    ["--seed", "-1"], ["--seed", "1.5"], ["--seed", "x"],
    ["--delay", "foo"], ["--vehicle", "bicycle"],
]
_COMMANDS = ["simulate", "dfd", "design", "study", "bode"]


def _configs(tmp):
    """Bad scenario files: (name, contents as bytes or None for a folder)."""
    return {
        "missing": None, "folder": "DIR",
        "non_utf8": b"[road]\nclass = '\xff\xfe'\n",
        "not_toml": b"[road\nclass = C\n",
        "unknown_table": b"[roads]\nclass = 'C'\n",
        "unknown_key": b"[vehicle]\nmass = 3.0\n",
        "string_number": b"[vehicle]\nm_c = '680'\n",
        "negative_mass": b"[vehicle]\nm_c = -680.0\n",
        "bool_number": b"[simulation]\nfs = true\n",
        "kind": b"[vehicle]\nkind = 'bicycle'\n",
        "kind_fields": b"[vehicle]\nkind = 'quarter'\nm_c = 680.0\n",
        "motion_kind": b"[motion]\nkind = 'warp'\n",
        "motion_table_order": b"[motion]\nkind = 'table'\nt = [0, 2, 1]\nv = [1, 2, 3]\n",
        "motion_table_text": b"[motion]\nkind = 'table'\nt = ['a']\nv = [1]\n",
        "motion_key": b"[motion]\nkind = 'constant_speed'\na = 2.0\n",
        "controllers": b"[controllers]\nmethods = ['passive', 'fuzzy']\n",
        "controllers_twice": b"[controllers]\nmethods = ['lqr', 'lqr']\n",
        "band_order": b"[controllers]\nband = [7.0, 4.0]\n",
        "band_high": b"[controllers]\nband = [4.0, 90.0]\n",
        "constraints": b"[constraints]\nstroke = 0.0\n",
        "constraints_key": b"[constraints]\nstrokes = 0.1\n",
        "coherence": b"[road]\ncoherence = 1.5\n",
        "seed": b"[road]\nseed = 1.5\n",
        "delay": b"[simulation]\ndelay = 'soon'\n",
        "top_level": b"class = 'C'\n",
        "actuator_string": b"[actuator]\nbandwidth = '60'\n",
        "actuator_list": b"[actuator]\nbandwidth = [1, 2]\n",
        "actuator_bool": b"[actuator]\nbandwidth = true\n",
        "actuator_huge": b"[actuator]\nbandwidth = 1e9\n",
        "actuator_nan": b"[actuator]\nbandwidth = nan\n",
        "sensor_string": b"[sensors]\nbody_accel = '0.01'\n",
        "sensor_bool": b"[sensors]\ndeflection = false\n",
        "payload_inf": b"[payload]\nmass = inf\n",
        "motion_string": b"[motion]\nkind = 'constant_speed'\nv = '20'\n",
    }


def _write_configs(tmp):
    paths = {}
    for name, data in _configs(tmp).items():
        p = tmp / f"{name}.toml"
        if data == "DIR":
            p.mkdir()
        elif data is not None:
            p.write_bytes(data)
        paths[name] = p
    return paths


CLI_CASES = []
for cmd in _COMMANDS:
    for flags in _SCENARIO_FLAGS:
        if cmd == "simulate" and flags == ["--accel", "1e9", "--duration", "1"]:
            CLI_CASES.append((cmd, flags))
        elif flags != ["--accel", "1e9", "--duration", "1"]:
            CLI_CASES.append((cmd, flags))
    for name in _configs(None):
        CLI_CASES.append((cmd, ["@config", name]))
CLI_CASES += [(cmd, ["--out", ""]) for cmd in ("simulate", "dfd", "design", "study", "bode",
                                               "rms", "validate", "paper")]
CLI_CASES += [(cmd, ["--out", "@file"]) for cmd in ("simulate", "dfd", "design", "study", "bode",
                                                    "rms", "validate", "paper")]
CLI_CASES += [
    ("study", ["--out", "@foreign"]),
    ("validate", ["--elements", "0"]), ("validate", ["--elements", "1"]),
    ("validate", ["--elements", "1.5"]), ("validate", ["--elements", "100000"]),
    ("validate", ["--dt", "0"]), ("validate", ["--dt", "-1"]), ("validate", ["--dt", "1e-9"]),
    ("validate", ["--dt", "5"]), ("validate", ["--duration", "0"]),
    ("validate", ["--modes", "x"]), ("validate", ["--modes", "0"]),
    ("validate", ["--damping", "2"]), ("validate", ["--damping", "-1"]),
    ("validate", ["--damping", "nan"]), ("validate", ["--load-x", "0"]),
    ("validate", ["--load-x", "2"]), ("validate", ["--response-x", "-1"]),
    ("validate", ["--load-hz", "0"]), ("validate", ["--load-hz", "-4"]),
    ("rms", ["--method", "foo"]), ("rms", ["--runs", "1"]), ("rms", ["--runs", "0"]),
    ("rms", ["--method", "montecarlo", "--runs", "100000000"]),
    ("rms", ["--accel", "0"]), ("rms", ["--accel", "-1"]), ("rms", ["--accel", "nan"]),
    ("rms", ["--method", "covariance", "--delay", "exact"]),
    ("rms", ["--method", "montecarlo", "--fs", "1e9"]),
    ("rms", ["--road-class", "Q"]), ("rms", ["--duration", "-1"]),
    ("dfd", ["--source", "foo"]), ("dfd", ["--weighting", "Wq"]), ("dfd", ["--fmin", "30"]),
    ("dfd", ["--fmin", "-1"]), ("dfd", ["--fmax", "600"]), ("dfd", ["--fmax", "0"]),
    ("dfd", ["--fmin", "nan"]), ("dfd", ["--source", "epsd", "--fmax", "40"]),
    ("design", ["--method", "foo"]), ("design", ["--band", "9", "3"]),
    ("design", ["--band", "4"]), ("design", ["--band", "x", "y"]),
    ("design", ["--band", "0", "5"]), ("design", ["--band", "4", "70"]),
    ("design", ["--band", "auto", "auto"]),
    ("bode", ["--controller", "fuzzy"]), ("bode", ["--band", "4"]),
    ("sweep", ["@missing"]), ("sweep", ["@sweep", "--workers", "0"]),
    ("sweep", ["@sweep", "--workers", "-1"]), ("sweep", ["@sweep", "--scheduler", "foo"]),
    ("simulate", ["@config", "table", "--v0", "3"]),
    ("simulate", ["@config", "table", "--accel", "1"]),
    ("nonsense", []), ("simulate", ["--unknown-flag"]),
    # #25: bands, preview, estimates and memory, before anything slow
    ("design", ["--method", "hinf-of", "--band", "4", "inf"]),
    ("design", ["--method", "ffhinf-of", "--band", "nan", "7"]),
    ("bode", ["--band", "4", "inf"]),
    ("design", ["--method", "preview", "--lookahead-noise", "0.5"]),
    ("design", ["--method", "preview", "--lookahead", "1e6"]),
    ("design", ["--method", "preview", "--band", "4", "7"]),
    ("design", ["--method", "lqr", "--lookahead", "2"]),
    ("simulate", ["--fs", "2e6", "--max-time", "10"]),
    ("simulate", ["--vehicle", "full", "--duration", "3e4"]),
    ("simulate", ["--duration", "5e4", "--fs", "2000"]),
    ("rms", ["--method", "montecarlo", "--runs", "5000", "--max-time", "60"]),
    ("design", ["--method", "hinf", "--vehicle", "full", "--max-time", "30"]),
    ("study", ["--vehicle", "full", "--max-time", "60"]),
    ("simulate", ["--max-time", "0"]), ("simulate", ["--max-time", "-5"]),
    ("simulate", ["--max-time", "x"]), ("simulate", ["--max-time", "nan"]),
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad")
    paths = _write_configs(tmp)
    (tmp / "table.toml").write_text("[motion]\nkind = 'table'\nt = [0.0, 5.0, 10.0]\n"
                                    "v = [10.0, 20.0, 15.0]\n")
    paths["table"] = tmp / "table.toml"
    (tmp / "a_file").write_text("x")
    foreign = tmp / "foreign"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("mine")
    (tmp / "sweep.toml").write_text("[simulation]\nduration = 1.0\n[grid]\n"
                                    "'road.class' = ['B', 'C']\n")
    return tmp, paths


def _argv(tmp, paths, cmd, flags):
    argv = [cmd]
    it = iter(flags)
    for f in it:
        if f == "@config":
            argv += ["--config", str(paths[next(it)])]
        elif f == "@file":
            argv.append(str(tmp / "a_file"))
        elif f == "@foreign":
            argv.append(str(tmp / "foreign"))
        elif f == "@missing":
            argv.append(str(tmp / "no_such_sweep.toml"))
        elif f == "@sweep":
            argv.append(str(tmp / "sweep.toml"))
        else:
            argv.append(f)
    if cmd in ("study", "bode", "simulate", "dfd", "design", "rms", "validate", "paper") and \
            "--out" not in argv and cmd in ("study", "bode", "paper"):
        argv += ["--out", str(tmp / f"out_{cmd}")]
    if cmd == "sweep" and "--out" not in argv:
        argv += ["--out", str(tmp / "sweep_out")]
    return argv


def test_the_table_is_large_enough():
    assert len(CLI_CASES) >= 200, len(CLI_CASES)
    assert len(API_CASES) >= 100, len(API_CASES)


@pytest.mark.parametrize("cmd,flags", CLI_CASES,
                         ids=[f"{c}:{' '.join(f)}" for c, f in CLI_CASES])
def test_cli_bad_input_is_one_line_and_status_2(cmd, flags, inputs, capsys):
    tmp, paths = inputs
    argv = _argv(tmp, paths, cmd, flags)
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own refusals (unknown choices, types)
        code = e.code
    out, err = capsys.readouterr()
    assert code == 2, (argv, err[-500:])
    assert "Traceback" not in err and "Traceback" not in out
    lines = [ln for ln in err.strip().splitlines() if "error" in ln.lower()]
    assert len(lines) == 1, err
    assert "np.float64" not in err and "rayleigh" not in err and "Last: None" not in err
    assert "actuator.actuator" not in err and "D22" not in err  # the field, a user's reason
    assert (tmp / "foreign" / "thesis.tex").read_text() == "mine"


def test_config_and_flags_merge_without_dropping_the_config(inputs, capsys, tmp_path):
    """A flag changes only what it names: the config's band is used by design unless --band is
    given; rms reports the config's Padé delay; --v0 on a speed table is refused (above)."""
    import json

    cfg = tmp_path / "c.toml"
    cfg.write_text("[controllers]\nband = [4.0, 7.0]\n[simulation]\ndelay = 'pade'\n"
                   "duration = 4.0\n")
    assert main(["design", "--method", "lqr", "--config", str(cfg), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["band_hz"] == [4.0, 7.0]
    assert main(["design", "--method", "lqr", "--config", str(cfg), "--band", "auto",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["band_hz"] != [4.0, 7.0]
    assert main(["rms", "--config", str(cfg), "--accel", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["delay"] == "pade"
    assert main(["simulate", "--config", str(cfg), "--v0", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["final_speed_mps"] == pytest.approx(5.0 + 2.0 * 4.0)  # the config's a = 2 kept


@pytest.mark.slow
def test_full_disk_on_every_writer_is_one_line(monkeypatch, capsys, tmp_path):
    """ENOSPC (OSError 28) while writing: one line naming the disk, status 2, nothing half
    written."""
    import errno

    from ridebands import files

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.Path, "write_text", full)
    for argv in (["simulate", "--duration", "1", "--out", str(tmp_path / "s")],
                 ["rms", "--accel", "2", "--duration", "2", "--out", str(tmp_path / "r")],
                 ["dfd", "--duration", "3", "--out", str(tmp_path / "d")],
                 ["validate", "--duration", "0.2", "--dt", "1e-3", "--out",
                  str(tmp_path / "v")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "disk space" in err and "Traceback" not in err, err
        assert not list(tmp_path.rglob("*.tmp"))


# -- the API --------------------------------------------------------------------------------

def _raises(fn, kind, field):
    return (fn, kind, field)


_rl = rb.synthesis.realistic
_pv = rb.synthesis.preview
_ROAD = rb.RoadProfile.iso8608("C", x_end=60.0, seed=1, x_start=-5.0)
_BANK = []


def _bank():
    """A preview bank at 10 and 25 m/s (made once, when a case first needs it)."""
    if not _BANK:
        _BANK.extend(_pv.design_preview_bank(rb.HalfCar(), speeds=[10.0, 25.0], dx=0.1))
    return _BANK


_T = np.linspace(0.0, 1.0, 11)
_T2 = np.arange(2001) / 1000
_U2 = np.zeros((1, _T2.size))
_Q = rb.QuarterCar()
_SYSV = rb.quarter_car_model(road_input="velocity")
_d = rb.synthesis.design
_X = np.random.default_rng(0).standard_normal(4000)
_SCHEDULED = []
_PROFILE = rb.RoadProfile.iso8608("C", x_end=60.0, seed=1)
_PASSIVE_V = rb.quarter_car_model(road_input="velocity")


def _axes_of(projection):
    """Two panels, the first of another projection than plain 2-D axes."""
    import matplotlib.pyplot as plt

    fig = plt.figure()
    return [fig.add_subplot(121, projection=projection), fig.add_subplot(122)]



def _scheduled():
    """A scheduled design at 5 and 10 m/s (made once, when a case first needs it)."""
    if not _SCHEDULED:
        _SCHEDULED.append(_d("scheduled", _Q, speeds=(5.0, 10.0)))
    return _SCHEDULED[0]

_TF = np.linspace(0.0, 1.0, 1001)  # fast enough for the half car (>= 85 Hz)
_SYS = rb.half_car_model()
_M = rb.ConstantSpeed(20.0)

API_CASES = [
    # vehicles
    *[(lambda f=f, v=v: rb.HalfCar(**{f: v}), ValueError, f)
      for f in ("m_c", "J_c", "k_f", "a", "b") for v in (-1.0, 0.0, math.nan, math.inf)],
    *[(lambda f=f: rb.HalfCar(**{f: "1"}), TypeError, f) for f in ("m_c", "k_tr", "c_f")],
    (lambda: rb.HalfCar(c_r=-1.0), ValueError, "c_r"),
    (lambda: rb.QuarterCar(m_s=0.0), ValueError, "m_s"),
    (lambda: rb.QuarterCar(c_t=-1.0), ValueError, "c_t"),
    (lambda: rb.FullCar(track_f=0.0), ValueError, "track_f"),
    (lambda: rb.FullCar(k_arb_f=-1.0), ValueError, "k_arb_f"),
    (lambda: rb.FullCar(J_roll=None), TypeError, "J_roll"),
    (lambda: rb.HalfCar().replace(k_z=1.0), ValueError, "k_z"),
    (lambda: rb.half_car_model(rb.QuarterCar()), TypeError, "vehicle"),
    (lambda: rb.half_car_model(road_input="speed"), ValueError, "road_input"),
    (lambda: rb.half_car_model(actuators="yes"), TypeError, "actuators"),
    (lambda: rb.vehicle_model("car"), TypeError, "vehicle"),
    # roads
    (lambda: road.class_value("Z"), ValueError, "road_class"),
    (lambda: road.class_value(3), TypeError, "road_class"),
    (lambda: road.class_value("A", "lower"), ValueError, "level"),
    (lambda: rb.ISORoad("C", band=(1.0, 0.1)), ValueError, "band"),
    (lambda: rb.ISORoad("C", coherence=-0.1), ValueError, "coherence"),
    (lambda: rb.ISORoad("C", waviness=0.0), ValueError, "waviness"),
    (lambda: rb.ISORoad("C").profile(10.0, seed=1.5), ValueError, "seed"),
    (lambda: rb.ISORoad("C").profile(10.0, seed=-1), ValueError, "seed"),
    (lambda: rb.ISORoad("C").profile(10.0, n_runs=0), ValueError, "n_runs"),
    (lambda: rb.ISORoad("C").profile(-10.0), ValueError, "x_end"),
    (lambda: rb.ISORoad("C").profile(10.0, tracks=[0.0, math.nan]), ValueError, "tracks"),
    (lambda: rb.RoadProfile.iso8608("C", 10.0).height([math.nan]), ValueError, "x"),
    (lambda: rb.RoadProfile.iso8608("C", 10.0).height([11.0]), ValueError, "x"),
    (lambda: rb.RoadProfile.iso8608("C", 10.0).height(["a"]), ValueError, "x"),
    (lambda: rb.RoadProfile.iso8608("C", 10.0).realisation(3), ValueError, "j"),
    (lambda: rb.FilteredNoiseRoad("C", n_c=0.0), ValueError, "n_c"),
    (lambda: rb.FilteredNoiseRoad("C", gain="x"), ValueError, "gain"),
    (lambda: road.filter_gain(-1.0), ValueError, "v"),
    (lambda: road.filtered_noise_road(_M, _T, seed=1.5), ValueError, "seed"),
    (lambda: road.filtered_noise_road(_M, _T, n_runs=0), ValueError, "n_runs"),
    (lambda: road.iso8608_psd([0.0]), ValueError, "n"),
    (lambda: road.as_road(3), TypeError, "road"),
    # motion
    (lambda: rb.ConstantAcceleration(math.nan), ValueError, "a"),
    (lambda: rb.ConstantAcceleration("2"), TypeError, "a"),
    (lambda: rb.ConstantAcceleration(0.0, 0.0), ValueError, "a"),
    (lambda: rb.ConstantAcceleration(1.0, -1.0), ValueError, "v0"),
    (lambda: rb.ConstantSpeed(0.0), ValueError, "v"),
    (lambda: rb.SpeedTable([0, 1, 1], [1, 2, 3]), ValueError, "t[2]"),
    (lambda: rb.SpeedTable([0, 1], [1, -1]), ValueError, "v[1]"),
    (lambda: rb.SpeedTable([0], [1]), ValueError, "t"),
    (lambda: _M.v(-1.0), ValueError, "t"),
    (lambda: _M.rear_lag(1.0, 0.0), ValueError, "wheelbase"),
    # inputs and simulation
    (lambda: rb.wheel_inputs("road", _M, 2.8), TypeError, "profile"),
    (lambda: rb.wheel_inputs(rb.RoadProfile.iso8608("C", 30.0), "fast", 2.8), TypeError,
     "motion"),
    (lambda: rb.wheel_inputs(rb.RoadProfile.iso8608("C", 30.0), _M, -2.8), ValueError,
     "wheels"),
    (lambda: rb.wheel_inputs(rb.RoadProfile.iso8608("C", 30.0), _M, 2.8, delay="x"),
     ValueError, "delay"),
    (lambda: rb.wheel_inputs(rb.RoadProfile.iso8608("C", 30.0), _M, rb.FullCar()), ValueError,
     "profile.tracks"),
    (lambda: rb.wheel_inputs(rb.RoadProfile.iso8608("C", 30.0), _M, 2.8).for_inputs(["u_f"]),
     ValueError, "inputs"),
    (lambda: rb.RandomInputs("C", _M, 2.8, seed=1.5), ValueError, "seed"),
    (lambda: rb.RandomInputs(rb.FilteredNoiseRoad("C"), _M, 2.8), TypeError, "road"),
    (lambda: rb.simulate("sys", _T, np.zeros((2, 11))), TypeError, "sys"),
    (lambda: rb.simulate(_SYS, _TF, np.zeros((2, 1001)), initial_state=np.full(8, np.nan)),
     ValueError, "initial_state"),
    (lambda: rb.simulate(_SYS, _TF, np.zeros((2, 1001)), initial_state=np.zeros(3)),
     ValueError, "initial_state"),
    (lambda: rb.simulate(_SYS, _T, np.zeros((2, 11))), ValueError, "fs"),
    (lambda: rb.simulate(_SYS, [0.0, 0.1, 0.3], np.zeros((2, 3))), ValueError, "timepts"),
    (lambda: rb.simulate(_SYS, _T, np.zeros((2, 11)), method="rk4"), ValueError, "method"),
    (lambda: rb.simulate(_SYS, _TF, np.full((2, 1001), np.nan)), ValueError, "inputs"),
    (lambda: rb.simulate_ensemble(_SYS, _TF, rb.RandomInputs("C", _M, 2.8), n_runs=2,
                                  chunk=-1), ValueError, "chunk"),
    (lambda: rb.simulate_ensemble(_SYS, _T, rb.RandomInputs("C", _M, 2.8), n_runs=1.5),
     ValueError, "n_runs"),
    (lambda: rb.simulate_ensemble(_SYS, _T, "C", n_runs=2), TypeError, "inputs"),
    (lambda: rb.road_system(_M, rb.ISORoad("C")), TypeError, "road"),
    (lambda: rb.road_subsystem(-1.0), ValueError, "v"),
    # statistics
    (lambda: stochastic.pem(_SYS, "C", _M, _T, n_freq=41), ValueError, "n_freq"),
    (lambda: stochastic.pem(_SYS, "C", _M, _T, delay="late"), ValueError, "delay"),
    (lambda: stochastic.pem(_SYS, "C", _M, _T, outputs=["nope"]), ValueError, "outputs"),
    (lambda: stochastic.pem(_SYS, "C", "fast", _T), TypeError, "motion"),
    (lambda: stochastic.pem(_SYS, "C", _M, [0.0, 0.0]), ValueError, "timepts"),
    (lambda: stochastic.pem(_SYS, "C", _M, [0.0, math.nan]), ValueError, "timepts"),
    (lambda: stochastic.pem("sys", "C", _M, _T), TypeError, "sys"),
    (lambda: stochastic.stationary_rms(_SYS, "C", 0.0), ValueError, "v"),
    (lambda: stochastic.covariance(_SYS, rb.ISORoad("C"), _M, _T), TypeError, "road"),
    (lambda: stochastic.monte_carlo(_SYS, "C", _M, _T, n_runs=1), ValueError, "n_runs"),
    (lambda: stochastic.monte_carlo(_SYS, "C", _M, _TF, n_runs=5, confidence=1.5),
     ValueError, "confidence"),
    (lambda: stochastic.chi2_band({"y": 1.0}, 10, 0.0), ValueError, "confidence"),
    # comfort and time-frequency
    (lambda: comfort.weighting("Wz"), ValueError, "weighting"),
    (lambda: comfort.weight(np.zeros(100), 0.0), ValueError, "fs"),
    (lambda: comfort.weight(np.full(100, np.nan), 100.0), ValueError, "signal"),
    (lambda: comfort.a_w(np.zeros(1), 100.0), ValueError, "signal"),
    (lambda: comfort.comfort_reaction(-1.0), ValueError, "a_w"),
    (lambda: comfort.seat_axes("bus"), TypeError, "vehicle"),
    (lambda: timefreq.spectrogram(np.zeros(10), 100.0), ValueError, "signal"),
    (lambda: timefreq.spectrogram(np.zeros(1000), 100.0, window=-1.0), ValueError, "window"),
    (lambda: timefreq.cwt(np.zeros(1000), 100.0, [60.0]), ValueError, "f"),
    (lambda: timefreq.track_band(timefreq.spectrogram(np.random.default_rng(0).standard_normal(
        4000), 100.0), fmax=80.0), ValueError, "fmax"),
    (lambda: timefreq.track_band(timefreq.spectrogram(np.random.default_rng(0).standard_normal(
        4000), 100.0), rule="widest"), ValueError, "rule"),
    # synthesis
    (lambda: rb.synthesis.Constraints(stroke=-1.0), ValueError, "stroke"),
    (lambda: rb.synthesis.Constraints(force="big"), TypeError, "force"),
    (lambda: rb.synthesis.OutputLimit("x", bound=0.0), ValueError, "OutputLimit.bound"),
    (lambda: rb.synthesis.OutputLimit("x", kind="rms"), ValueError, "OutputLimit.kind"),
    (lambda: rb.synthesis.design_ffhinf(band_hz=(7.0, 4.0)), ValueError, "band_hz"),
    (lambda: rb.synthesis.design_ffhinf(band_hz=(4.0, 70.0)), ValueError, "band_hz"),
    (lambda: rb.synthesis.design_lqr(lqr_weights={"comfort": 1.0}), ValueError, "lqr_weights"),
    (lambda: rb.synthesis.design_lqr(constraints={"stroke": 0.1}), TypeError, "constraints"),
    (lambda: rb.synthesis.design("fuzzy", rb.HalfCar()), ValueError, "method"),
    (lambda: rb.synthesis.design_scheduled(speeds=(10.0,)), ValueError, "speeds"),
    (lambda: rb.synthesis.hinfsyn("P", 1, 1), TypeError, "P"),
    (lambda: rb.synthesis.hinfsyn(rb.synthesis.suspension_plant(rb.HalfCar()), 0, 2,
                                  state_feedback=True, margin=-1.0), ValueError, "margin"),
    (lambda: rb.synthesis.state_feedback_loop(rb.HalfCar(), np.zeros((2, 3))), ValueError, "K"),
    # scenario
    (lambda: rb.Scenario(road_class="Z"), ValueError, "road.class"),
    (lambda: rb.Scenario(seed=1.5), ValueError, "road.seed"),
    (lambda: rb.Scenario(duration=-1.0), ValueError, "simulation.duration"),
    (lambda: rb.Scenario(delay="x"), ValueError, "simulation.delay"),
    (lambda: rb.Scenario(controllers={"methods": []}), ValueError, "controllers.methods"),
    (lambda: rb.Scenario().replace(colour="red"), ValueError, "colour"),
    (lambda: rb.Scenario.from_dict({"vehicle": {"kind": "full", "m_s": 1.0}}), ValueError,
     "vehicle.m_s"),
    # #25: the v0.2 blocks, one validator per kind (no strings, bools or None for numbers)
    (lambda: _rl.Actuator(bandwidth="60"), TypeError, "actuator.bandwidth"),
    (lambda: _rl.Actuator(bandwidth=np.bool_(True)), TypeError, "actuator.bandwidth"),
    (lambda: _rl.Actuator(bandwidth=True), TypeError, "actuator.bandwidth"),
    (lambda: _rl.Actuator(bandwidth=None), TypeError, "actuator.bandwidth"),
    (lambda: _rl.Actuator(bandwidth=math.nan), ValueError, "actuator.bandwidth"),
    (lambda: _rl.Actuator(bandwidth=1e9), ValueError, "actuator.bandwidth"),
    (lambda: _rl.Actuator(delay="0.01"), TypeError, "actuator.delay"),
    (lambda: _rl.Sensors(body_accel=np.bool_(True)), TypeError, "sensors.body_accel"),
    (lambda: _rl.Sensors(deflection=None), TypeError, "sensors.deflection"),
    (lambda: _rl.Payload(mass="0.2"), TypeError, "payload.mass"),
    (lambda: _rl.Payload(mass=math.inf), ValueError, "payload.mass"),
    (lambda: rb.HalfCar(m_c=np.bool_(True)), TypeError, "m_c"),
    (lambda: _rl.Actuator.from_dict({"bandwidth": "60"}), ValueError, "actuator.bandwidth"),
    (lambda: _rl.Actuator.from_dict({"bandwidth": [1, 2]}), ValueError, "actuator.bandwidth"),
    (lambda: rb.Scenario.from_dict({"actuator": {"bandwidth": "60"}}), ValueError,
     "actuator.bandwidth"),
    (lambda: rb.Scenario.from_dict({"sensors": {"body_accel": True}}), ValueError,
     "sensors.body_accel"),
    (lambda: rb.Scenario.from_dict({"motion": {"kind": "constant_speed", "v": "20"}}),
     ValueError, "motion.v"),
    # found by the property tests (another hypothesis release draws other examples)
    (lambda: rb.Scenario.from_dict({"motion": {"kind": []}}), ValueError, "motion.kind"),
    (lambda: rb.Scenario.from_dict({"simulation": {"fs": np.bool_(True)}}), ValueError,
     "simulation.fs"),
    (lambda: _rl.payload_stability(rb.QuarterCar(), np.zeros((1, 2))), TypeError, "K"),
    (lambda: _rl.payload_stability(rb.QuarterCar(), "K"), TypeError, "K"),
    # simulation options: a bool is a bool ("no" is not False)
    (lambda: rb.simulate(_SYS, _TF, np.zeros((2, 1001)), check_rate="no"), TypeError,
     "check_rate"),
    (lambda: rb.simulate(_SYS, _TF, np.zeros((2, 1001)), return_states=0), TypeError,
     "return_states"),
    # preview: what the docs state, checked
    (lambda: _pv.design_preview(speed=10.0, lookahead_noise=0.5), ValueError,
     "lookahead_noise"),
    (lambda: _pv.design_preview(speed=10.0, lookahead=1e6), ValueError, "lookahead"),
    (lambda: _pv.design_preview(speed=10.0, dx=1e-5), ValueError, "dx"),
    (lambda: _pv.design_preview(speed="10"), TypeError, "speed"),
    (lambda: _pv.design_preview_bank(speeds="fast"), TypeError, "speeds"),
    (lambda: _pv.simulate_preview([], _ROAD, _M, _TF), ValueError, "bank"),
    (lambda: _pv.simulate_preview(["a design"], _ROAD, _M, _TF), TypeError, "bank[0]"),
    (lambda: _pv.simulate_preview(_bank(), _ROAD, "fast", _TF), TypeError, "motion"),
    (lambda: _pv.simulate_preview(_bank(), "road", _M, _TF), TypeError, "profile"),
    (lambda: _pv.simulate_preview(_bank(), _ROAD, _M, [0.0, 1e-3, 3e-3]), ValueError,
     "timepts"),
    (lambda: _pv.simulate_preview(_bank(), _ROAD, rb.ConstantSpeed(25.0),
                                  np.arange(0.0, 2.0, 1e-2)), ValueError, "timepts"),
    (lambda: _pv.simulate_preview(_bank(), _ROAD, rb.ConstantSpeed(40.0), _TF), ValueError,
     "motion"),
    (lambda: _pv.simulate_preview(_bank(), _ROAD, _M, _TF, constant_tau="yes"), TypeError,
     "constant_tau"),
    (lambda: _pv.simulate_preview(_bank(), _ROAD, _M, _TF, seed=-1), ValueError, "seed"),
    # found by tests/test_properties.py
    (lambda: _rl.Sensors.from_dict({"body_accel": 0.0, "deflection": 0.0}), ValueError,
     "sensors ="),
    (lambda: rb.Scenario.from_dict({"simulation": {"duration": 1e300}}), ValueError,
     "simulation.duration"),
    (lambda: rb.Scenario(fs=1e300), ValueError, "simulation.fs"),
    (lambda: _pv.design_preview(rb.QuarterCar(), speed=5.0, lookahead=416.0, dx=416.0),
     ValueError, "dx"),
    (lambda: _pv.design_preview(rb.QuarterCar(), speed=5.0, lookahead=0.4, dx=3e-280),
     ValueError, "dx"),
    # #25, the second probe: simulate's inputs and systems
    (lambda: rb.simulate(_SYSV, _T2, "road"), TypeError, "inputs"),
    (lambda: rb.simulate(_SYSV, _T2, lambda tt: "x"), ValueError, "inputs(t)"),
    (lambda: rb.simulate(control.ss([[math.nan]], [[1]], [[1]], [[0]]), _T2, _U2), ValueError,
     "sys"),
    (lambda: rb.simulate(control.ss([[1e3]], [[1]], [[1]], [[0]]), _T2, _U2,
                         initial_state=[1.0], check_rate=False), ValueError, "timepts"),
    (lambda: rb.simulate(rb.quarter_car_model(), np.arange(5001) / 1000,
                         rb.Scenario(vehicle=_Q, duration=2.0).wheel_inputs()), ValueError,
     "timepts"),
    (lambda: rb.SpeedTable([False, True], [True, True]), TypeError, "t"),
    (lambda: rb.SpeedTable([0.0, 1.0], [np.True_, 2.0]), TypeError, "v"),
    # design options at the boundary: weights, searches, progress, speeds
    (lambda: _d("lqr", _Q, lqr_weights={"force": 1e300}), ValueError, "lqr_weights.force"),
    (lambda: _d("lqr", rb.HalfCar(), lqr_weights={"pitch": 1e150}), ValueError,
     "lqr_weights.pitch"),
    (lambda: _d("lqr", _Q, lqr_weights={"stroke": 1e-300}), ValueError, "lqr_weights.stroke"),
    (lambda: _d("lqr", _Q, lqr_weights={"stroke": "1"}), TypeError, "lqr_weights.stroke"),
    (lambda: _d("lqr", _Q, lqr_weights={"force": 0.0}), ValueError, "lqr_weights.force"),
    (lambda: _d("lqr", _Q, lqr_weights={"force": -1.0}), ValueError, "lqr_weights.force"),
    (lambda: _d("lqr", rb.HalfCar(), lqr_weights={"pitch": np.True_}), TypeError,
     "lqr_weights.pitch"),
    (lambda: _d("lqr", _Q, lqr_weights=[1, 2]), TypeError, "lqr_weights"),
    (lambda: rb.synthesis.ComfortWeights(force=1e300), ValueError, "weights.force"),
    (lambda: rb.Scenario.from_dict({"weights": {"lqr": {"force": 1e300}}}), ValueError,
     "weights.lqr.force"),
    (lambda: rb.Scenario.from_dict({"weights": {"comfort": {"command": 1e-300}}}), ValueError,
     "weights.comfort.command"),
    (lambda: _d("hinf", _Q, search=[1]), TypeError, "search"),
    (lambda: _d("ffhinf", _Q, search={"sigmas": (-1.0,)}), ValueError, "search.sigmas[0]"),
    (lambda: _d("ffhinf", _Q, search={"sigmas": (math.nan,)}), ValueError, "search.sigmas[0]"),
    (lambda: _d("ffhinf", _Q, search={"sigmas": ()}), ValueError, "search.sigmas"),
    (lambda: _d("ffhinf", _Q, search={"deltas": "1"}), TypeError, "search.deltas"),
    (lambda: _d("hinf", _Q, search={"sigmas": None}), TypeError, "search.sigmas"),
    (lambda: _d("hinf", _Q, search={"budget": "8"}), TypeError, "search.budget"),
    (lambda: _d("hinf", _Q, search={"budget": 0}), ValueError, "search.budget"),
    (lambda: _d("ffhinf", _Q, search={"budget": 1.5}), ValueError, "search.budget"),
    (lambda: _d("hinf", _Q, search={"foo": 1}), ValueError, "search"),
    (lambda: _d("scheduled", _Q, speeds=(5.0, 10.0), search={"budget": "x"}), TypeError,
     "search.budget"),
    (lambda: _d("robust", _Q, progress="yes"), TypeError, "progress"),
    (lambda: _d("scheduled", _Q, speeds=(5.0, 10.0), progress=3), TypeError, "progress"),
    (lambda: _d("scheduled", _Q, speeds="fast"), TypeError, "speeds"),
    (lambda: _d("scheduled", _Q, speeds=(5.0, 5.0)), ValueError, "speeds"),
    (lambda: _d("scheduled", _Q, speeds=(5.0, -1.0)), ValueError, "speeds[1]"),
    (lambda: _d("scheduled", _Q, speeds=(1.0, 1e-9)), ValueError, "speeds"),  # hypothesis
    (lambda: _scheduled().gain("fast"), ValueError, "v"),
    (lambda: _scheduled().gain(math.nan), ValueError, "v"),
    (lambda: _scheduled().gain(-5.0), ValueError, "v"),
    (lambda: _scheduled().frozen_loop("x"), TypeError, "v"),
    (lambda: _scheduled().frozen_loop(math.nan), ValueError, "v"),
    # scenario tables given from Python
    (lambda: rb.Scenario.from_dict({"road": {"coherence": True}}), ValueError,
     "road.coherence"),
    (lambda: rb.Scenario.from_dict({"road": {"coherence": [1]}}), ValueError,
     "road.coherence"),
    (lambda: rb.Scenario(coherence=None), ValueError, "road.coherence"),
    (lambda: rb.Scenario(controllers={"band": np.array([4.0, 70.0])}), ValueError,
     "controllers.band"),
    (lambda: rb.Scenario(controllers={"band": [np.bool_(True), 7.0]}), ValueError,
     "controllers.band"),
    # a gyro the vehicle has no motion for is refused, not dropped
    (lambda: rb.Scenario(vehicle=_Q, sensors=_rl.Sensors(pitch_rate=0.01)), ValueError,
     "sensors.pitch_rate"),
    (lambda: rb.Scenario.from_dict({"vehicle": {"kind": "half"},
                                    "sensors": {"roll_rate": 0.01}}), ValueError,
     "sensors.roll_rate"),
    (lambda: _d("h2-of", _Q, sensors=_rl.Sensors(pitch_rate=0.01)), ValueError,
     "sensors.pitch_rate"),
    (lambda: _rl.Sensors().channels("half"), TypeError, "vehicle"),
    (lambda: _rl.Payload().vehicles("half"), TypeError, "vehicle"),
    (lambda: _d("robust", _Q, refine="yes"), TypeError, "refine"),
    # implausible vehicles are refused by the field, not later by the rate they would need
    (lambda: rb.QuarterCar(m_s=1e-300), ValueError, "m_s"),
    (lambda: rb.QuarterCar(k_t=1e300), ValueError, "k_t"),
    (lambda: rb.HalfCar(a=1e6), ValueError, "a ="),
    (lambda: rb.FullCar(J_roll=1e-9), ValueError, "J_roll"),
    (lambda: rb.Scenario.from_dict({"vehicle": {"kind": "quarter", "m_s": 1e-300}}),
     ValueError, "vehicle.m_s"),
    # helpers: the type and range of each argument
    (lambda: _d("lqr", _Q).details.replace(foo=1), TypeError, "foo"),
    (lambda: _d("lqr", _Q).statistics("scenario"), TypeError, "scenario"),
    (lambda: rb.modes_hz(None), TypeError, "sys"),
    (lambda: rb.modes_hz("half"), TypeError, "sys"),
    (lambda: rb.iso8608_psd("x", "C"), TypeError, "n"),
    (lambda: comfort.a_w(_X, 1000.0, factor="1"), TypeError, "factor"),
    (lambda: comfort.a_w(_X, 1000.0, factor=-1.0), ValueError, "factor"),
    (lambda: comfort.a_w(_X, 1000.0, factor=math.nan), ValueError, "factor"),
    (lambda: comfort.metrics(_X, 1000.0, factor=0.0), ValueError, "factor"),
    (lambda: comfort.crest_factor(np.array([])), ValueError, "weighted"),
    (lambda: comfort.crest_factor(np.zeros(10)), ValueError, "weighted"),
    (lambda: stochastic.frequency_grid(10.0, 1.0, 100), ValueError, "n_hi"),
    (lambda: stochastic.frequency_grid(-1.0, 1.0, 100), ValueError, "n_lo"),
    (lambda: stochastic.chi2_band("x", 10, 0.95), TypeError, "rms"),
    (lambda: stochastic.chi2_band({"y": "1"}, 10, 0.95), TypeError, "rms['y']"),
    (lambda: stochastic.chi2_band({"y": [1.0, -1.0]}, 10, 0.95), ValueError, "rms['y']"),
    (lambda: timefreq.cwt(_X, 1000.0, [1.0, 2.0], wavelet="foo"), ValueError, "wavelet"),
    (lambda: timefreq.cwt(_X, 1000.0, [1.0, 2.0], wavelet="mexh"), ValueError, "wavelet"),
    (lambda: timefreq.cwt(_X, 1000.0, []), ValueError, "f ="),
    (lambda: timefreq.cwt(_X, 1000.0, [-1.0, 2.0]), ValueError, "f = -1"),
    (lambda: timefreq.track_band("tfr"), TypeError, "tfr"),
    (lambda: timefreq.spectrogram(_X, 1000.0, window=1.0, hop=5.0), ValueError, "hop"),
    (lambda: timefreq.spectrogram(_X, 1000.0, window=1.0, hop=3.9), ValueError, "hop"),
    # limits that leave the normalised synthesis plant unsolvable, refused by their field
    (lambda: rb.synthesis.Constraints(stroke=1e-300), ValueError, "stroke"),
    (lambda: rb.synthesis.Constraints(force=1e300), ValueError, "force"),
    (lambda: rb.synthesis.Constraints(tire_load_ratio=1e-4), ValueError, "tire_load_ratio"),
    (lambda: rb.Scenario.from_dict({"constraints": {"stroke": 1e-300}}), ValueError,
     "constraints.stroke"),
    # within the range, a design that fails names the extreme weight
    (lambda: _d("lqr", _Q, lqr_weights={"stroke": 1e6}), rb.DesignError, "lqr_weights.stroke"),
    # plotting: the data, the axes (plain 2-D ones) and the ranges
    (lambda: _pl.plot_road(_PROFILE, ax=_axes_of("3d")), ValueError, "ax"),
    (lambda: _pl.plot_road(_PROFILE, ax=_axes_of("polar")), ValueError, "ax"),
    (lambda: _pl.plot_road(_PROFILE, ax="left"), TypeError, "ax"),
    (lambda: _pl.plot_road(_PROFILE, ax=True), TypeError, "ax"),
    (lambda: _pl.plot_road(_PROFILE, x_range="all"), TypeError, "x_range"),
    (lambda: _pl.plot_road(_PROFILE, x_range=(5.0, 1.0)), ValueError, "x_range"),
    (lambda: _pl.plot_road("road"), TypeError, "profile"),
    (lambda: _pl.plot_design_bode({}, _PASSIVE_V, fmin=0), ValueError, "fmin"),
    (lambda: _pl.plot_design_bode({}, _PASSIVE_V, fmin=-1), ValueError, "fmin"),
    (lambda: _pl.plot_design_bode({}, _PASSIVE_V, fmin=40.0), ValueError, "fmax"),
    (lambda: _pl.plot_design_bode([_PASSIVE_V], _PASSIVE_V), TypeError, "designs"),
    (lambda: _pl.plot_design_bode({"lqr": "K"}, _PASSIVE_V), TypeError, "designs['lqr']"),
    (lambda: _pl.plot_design_bode({}, _PASSIVE_V, outputs=["foo"]), ValueError, "outputs"),
    (lambda: _pl.plot_design_bode({}, None), TypeError, "passive"),
    (lambda: _pl.plot_transmissibility({}, _PASSIVE_V, fmin=0), ValueError, "fmin"),
    (lambda: _pl.plot_metrics({}), ValueError, "metrics"),
    (lambda: _pl.plot_metrics({"lqr": {"a_w": 1.0}}), ValueError, "metrics"),
    (lambda: _pl.plot_metrics({"passive": {"a_w": "1"}, "lqr": {"a_w": 1.0}}), TypeError,
     "metrics['passive']['a_w']"),
    (lambda: _pl.plot_poles([1, 2]), TypeError, "poles"),
    (lambda: _pl.plot_poles({"passive": "x"}), TypeError, "poles['passive']"),
    (lambda: _pl.plot_poles({}), ValueError, "poles"),
    (lambda: _pl.plot_nonlinear_events({"lqr": 3}), TypeError, "nonlinear['lqr']"),
    (lambda: _pl.plot_nonlinear_events({"lqr": None}), ValueError, "nonlinear"),
    (lambda: _pl.design_color("lqr", "x"), TypeError, "index"),
    (lambda: _pl.plot_wheel_inputs(np.arange(10), np.zeros((2, 5))), ValueError, "q"),
    (lambda: _pl.plot_band("x"), TypeError, "band"),
    (lambda: _pl.plot_rms("x"), TypeError, "results"),
    (lambda: _pl.plot_rms({}, x="speedx"), ValueError, "results"),
    (lambda: _pl.plot_body_response("resp"), TypeError, "response"),
    (lambda: _pl.plot_body_response(rb.simulate(_SYSV, _T2, _U2), outputs=["z_c_ddot"]),
     ValueError, "outputs"),
    (lambda: _pl.plot_preview({"a": {}}, _Q, fs="x"), TypeError, "fs"),
    (lambda: _pl.plot_preview({"a": {}}, _Q, fs=1000.0), ValueError, "responses['a']"),
    (lambda: _pl.plot_preview({}, _Q, fs=1000.0), ValueError, "responses"),
    (lambda: _pl.plot_road(_PROFILE, x_range=(1e6, 2e6)), ValueError, "x_range"),
    (lambda: _pl.plot_design_bode({}, _PASSIVE_V, phase="no"), TypeError, "phase"),
    (lambda: _pl.plot_metrics({"passive": {"a_w": 1.0}, "lqr": {"a_w": 0.5}}, keys=["foo"]),
     ValueError, "keys"),
    (lambda: comfort.weighting_magnitude("Wk", [-1.0]), ValueError, "f"),
    (lambda: comfort.weighting_magnitude("Wk", ["x"]), ValueError, "f"),
]


@pytest.mark.parametrize("fn,kind,field", API_CASES,
                         ids=[f"{i}:{c[2]}" for i, c in enumerate(API_CASES)])
def test_api_bad_input_is_a_ridebands_error_naming_the_field(fn, kind, field):
    import matplotlib.pyplot as plt

    try:
        with pytest.raises(RidebandsError) as e:
            fn()
    finally:
        plt.close("all")
    assert isinstance(e.value, kind), (type(e.value).__mro__, e.value)
    assert field in str(e.value), e.value
    assert "np.float64" not in str(e.value)
    assert not any(f"{t}.{t}" in str(e.value) for t in ("actuator", "sensors", "payload"))


# -- #25: valid inputs that were refused for the wrong reason, and damaged caches ----------

def test_hinf_of_with_the_documented_ideal_actuator_designs_and_verifies():
    """``[actuator] bandwidth = "ideal"`` (documented) made hinf-of fail with the engine's
    internal advice (D22 ≠ 0). The design is now made on y − D22·u and the measurement loop
    is closed inside the controller: the H∞ norm of the objective rows of the real plant
    closed by K (python-control's LFT and the Hamiltonian norm of norms.py, independent of
    the synthesis) equals the γ the design reports, to 1e-6 relative (the two evaluate the
    same closed loop: a difference is round-off)."""
    from ridebands.synthesis.engine import lft
    from ridebands.synthesis.norms import hinf_norm
    from ridebands.synthesis.plants import performance_outputs

    car = rb.QuarterCar(m_s=300.0)  # not the default car
    act = _rl.Actuator(math.inf)
    d = _rl.design_hinf_of(car, actuator=act)
    P, nmeas, ncon, _ = _rl.hinf_plant(car, rb.synthesis.Constraints(), actuator=act,
                                       sensors=_rl.Sensors(), speed=20.0, road="C")
    assert np.any(np.asarray(P.D)[-nmeas:, -ncon:])  # the case: D22 ≠ 0
    cl = lft(P, d.controller, nmeas, ncon)
    nobj = len(performance_outputs(car))
    g = hinf_norm(cl[:nobj, :])
    assert g == pytest.approx(d.details.gamma_verified, rel=1e-6)
    assert np.max(np.linalg.eigvals(np.asarray(cl.A)).real) < 0


def test_a_cache_entry_of_the_wrong_kind_is_a_miss(tmp_path):
    """A file at an entry's path that unpickles to something else — another program's
    pickle, an old entry without the envelope, an entry of another key, a value of a type
    the caller does not expect — is a miss, as an unreadable one is."""
    import pickle

    from ridebands.cache import DesignCache

    c = DesignCache(tmp_path)
    k = c.key(method="lqr")
    c.put(k, ("design", "ok"))
    assert c.get(k) == ("design", "ok")
    assert c.get(k, expect=dict) is None
    path = c._path(k)
    for foreign in ({"x": 1}, None, ("design", "ok"), ("ridebands-cache-1", "other key",
                                                         "tuple", ("design", "ok")),
                    ("ridebands-cache-1", k, "dict", ("design", "ok"))):
        path.write_bytes(pickle.dumps(foreign))
        assert c.get(k, "design lqr") is None, foreign
    path.write_bytes(b"\x80\x05K")  # a truncated pickle
    assert c.get(k) is None
    assert c.hits == []


def test_the_out_of_memory_hint_names_the_commands_settings(monkeypatch, capsys):
    """A MemoryError that no estimate caught names what makes that command large (the
    preview's look-ahead, not "runs")."""
    from ridebands import analyses

    def boom(*a, **k):
        raise MemoryError

    monkeypatch.setattr(analyses, "preview_for", boom)
    assert main(["design", "--method", "preview", "--duration", "2"]) == 2
    err = capsys.readouterr().err
    assert "--lookahead" in err and "runs" not in err, err


def test_the_estimate_is_printed_before_long_work_and_max_time_refuses_it(capsys):
    """``simulate --fs 2e6`` (28 M samples, inside the memory limit here or not) is announced
    or refused up front, with its size; --max-time refuses work above it."""
    from ridebands.budget import estimate
    from ridebands.scenario import Scenario

    e = estimate("simulate", Scenario(fs=2e6))
    assert e.samples == 28_000_001 and e.seconds > 60
    assert main(["simulate", "--fs", "2e6", "--max-time", "30"]) == 2
    err = capsys.readouterr().err
    assert "28000001 samples" in err or "would need about" in err, err


def test_validate_paper_and_sweep_are_estimated_and_refused_by_max_time(tmp_path, capsys):
    """#25: the beam validation, the paper's figures and a sweep know their cost before they
    start; --max-time refuses them before any output folder is made."""
    from ridebands.budget import estimate
    from ridebands.sweep import sample_cases

    small = estimate("validate", None)
    big = estimate("validate", None, n_elements=60, n_modes=None)
    assert big.seconds > 5 * small.seconds and big.states > small.states
    assert estimate("paper", None).seconds > small.seconds
    out = tmp_path / "v"
    assert main(["validate", "--elements", "60", "--modes", "all", "--max-time", "1",
                 "--out", str(out)]) == 2
    assert "validate would need about" in capsys.readouterr().err and not out.exists()
    assert main(["paper", "--max-time", "0.5", "--out", str(tmp_path / "p")]) == 2
    assert "--max-time" in capsys.readouterr().err and not (tmp_path / "p").exists()
    f = tmp_path / "sweep.toml"
    f.write_text("[simulation]\nduration = 2.0\n[grid]\n'road.class' = ['A', 'B', 'C', 'D']\n"
                 "'vehicle.c_f' = [500.0, 700.0, 900.0]\ncontroller = ['passive', 'hinf']\n")
    cases, n = sample_cases(f)
    assert n == len(cases) == 24
    sample, _ = sample_cases(f, most=6)  # a sample stands for the whole grid
    one = estimate("sweep", None, cases=cases, workers=1).seconds
    assert estimate("sweep", None, cases=cases, workers=2).seconds == pytest.approx(one / 2)
    est = estimate("sweep", None, cases=sample, n_cases=n, workers=1).seconds
    assert 0.5 * one < est < 2.0 * one
    assert main(["sweep", str(f), "--max-time", "5", "--out", str(tmp_path / "s")]) == 2
    assert "sweep would need about" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_a_scenario_max_time_refuses_long_work_and_the_flag_wins(tmp_path, capsys):
    """#25: ``[run] max_time`` in the scenario refuses work expected above it; --max-time on
    the command line replaces it; a bad value is a ConfigError naming run.max_time."""
    from ridebands.errors import ConfigError
    from ridebands.scenario import Scenario

    f = tmp_path / "s.toml"
    f.write_text("[vehicle]\nkind = 'full'\n[run]\nmax_time = 30.0\n")
    assert Scenario.from_toml(f).max_time == 30.0
    assert Scenario.from_toml(f).to_dict()["run"] == {"max_time": 30.0}
    assert main(["design", "--config", str(f), "--method", "hinf", "--out",
                 str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert "at most [run] max_time = 30 s" in err and not (tmp_path / "d").exists()
    # the flag wins over the file's limit
    f.write_text("[vehicle]\nkind = 'quarter'\n[run]\nmax_time = 0.001\n")
    assert main(["simulate", "--config", str(f), "--duration", "2"]) == 2
    assert "at most [run] max_time = 0.001 s" in capsys.readouterr().err
    assert main(["simulate", "--config", str(f), "--duration", "2", "--max-time", "100"]) == 0
    for bad in ("0", "'60'", "-1", "nan"):
        f.write_text(f"[run]\nmax_time = {bad}\n")
        with pytest.raises(ConfigError, match="^run.max_time"):
            Scenario.from_toml(f)
    f.write_text("[run]\nmax_tim = 3\n")
    with pytest.raises(ConfigError, match=r"^run.max_tim .*a known key of \[run\]"):
        Scenario.from_toml(f)


# -- #25, the stranger's probe: export, rms, simulate, validate, sweep grids, estimates -------

def _one_line_error(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    assert code == 2, (argv, err[-800:])
    assert "Traceback" not in err + out
    lines = [ln for ln in err.strip().splitlines() if "error" in ln.lower()]
    assert len(lines) == 1, err
    return lines[0]


_QARGS = ["--vehicle", "quarter", "--duration", "2"]


@pytest.mark.parametrize("argv,flag", [
    (["design", *_QARGS, "--band", "4", "7", "--method", "lqr", "--export", "{tmp}/D.json"],
     "--export = "),  # a folder of that name (0.3: IsADirectoryError after the design)
    (["design", *_QARGS, "--band", "4", "7", "--method", "lqr", "--export",
      "{tmp}/afile/K.json"], "--export = "),  # under a file (NotADirectoryError)
    (["design", *_QARGS, "--band", "4", "7", "--method", "h2-of", "--export", "{tmp}/K.json",
      "--export-fs", "1e-3"], "--export-fs = "),  # 0.3 wrote it: "|pole| 0.999995 < 1"
    (["design", *_QARGS, "--band", "4", "7", "--method", "h2-of", "--export", "{tmp}/K.json",
      "--export-fs", "1e15"], "--export-fs = "),  # poles 1 to rounding: the test is void
    (["rms", *_QARGS, "--accel", "1", "1", "--json"], "--accel = 1"),  # ValueError from zip()
    (["simulate", *_QARGS, "--accel", "-1"], "--accel = -1"),  # "motion = a dict"
    (["simulate", *_QARGS, "--accel", "0"], "--accel = 0"),  # "a = 0"
    (["simulate", *_QARGS, "--v0", "-3"], "--v0 = -3"),  # "v0 = -3"
    (["validate", "--load-hz", "1e9", "--duration", "0.1", "--json"], "load_hz = "),
    (["study", *_QARGS, "--methods", "clipped-passive-opt"], "--methods = 'clipped-passive-opt'"),
    (["bode", "--vehicle", "quarter", "--controller", "lqr", "lqr"], "--controller = 'lqr'"),
], ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_probe_cli_refusals_name_the_flag(argv, flag, tmp_path, capsys):
    (tmp_path / "D.json").mkdir()
    (tmp_path / "afile").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    line = _one_line_error(argv, capsys)
    assert flag in line, line
    assert not (tmp_path / "K.json").exists()


def test_the_printed_memory_estimate_is_the_refused_one(capsys):
    """W12: 0.3 printed "664 kB of memory" and then refused "about 16 TB" (rms), "6.41 GB"
    then "2.56 TB" (validate). The estimate is now the size refused: the ensemble's outputs
    8 B x 2001 samples x 1e9 runs x 1 output (the quarter car's body acceleration) = 16 TB;
    the FE matrices 8 x 8 B x (2 x 1e5 dof)² = 2.56 TB."""
    line = _one_line_error(["rms", *_QARGS, "--method", "montecarlo", "--runs", "1000000000"],
                           capsys)
    assert f"{8.0 * 2001 * 1e9 / 1e12:.3g} TB" in line and "rms would need" in line, line
    line = _one_line_error(["validate", "--elements", "100000"], capsys)
    assert f"{8.0 * 8 * (2e5) ** 2 / 1e12:.3g} TB" in line and "validate would need" in line


@pytest.fixture(scope="module")
def _designs():
    d = rb.synthesis.design
    return d("h2-of", rb.QuarterCar()), d("lqr", rb.QuarterCar())


@pytest.mark.parametrize("kw,kind,field", [
    ({"path": None}, TypeError, "path"), ({"path": 3}, TypeError, "path"),
    ({"path": b"/tmp/x.json"}, TypeError, "path"),
    ({"method": "tustinx", "fs": 1000.0}, ValueError, "method"),
    ({"method": None, "fs": 1000.0}, ValueError, "method"),
    ({"fs": True}, ValueError, "fs"),  # 0.3 took True as 1 Hz
    ({"fs": 5.0}, ValueError, "fs"), ({"fs": 1e-3}, ValueError, "fs"),
    ({"fs": 1e15}, ValueError, "fs"),
])
def test_probe_export_arguments_are_checked(_designs, tmp_path, kw, kind, field):
    kw = {"path": tmp_path / "K.json", **kw}
    with pytest.raises(RidebandsError) as e:
        _designs[0].export(kw.pop("path"), **kw)
    assert isinstance(e.value, kind) and str(e.value).startswith(field), e.value
    assert not (tmp_path / "K.json").exists()


def test_probe_export_rate_bounds_follow_the_loop_poles(_designs, tmp_path):
    """S3: the lowest rate is twice the fastest closed-loop pole's frequency |λ|/2π (the
    design's own closed loop, through python-control); above it the sampled loop is stable.
    A float32 rate is a rate (W6); missing folders are made, as --out does (C1)."""
    import control

    for dsg in _designs:
        f_fast = float(np.max(np.abs(control.poles(dsg.closed_loop)))) / (2 * math.pi)
        with pytest.raises(RidebandsError, match="fs = "):
            dsg.export(tmp_path / "K.json", fs=1.99 * f_fast)
        out = dsg.export(tmp_path / "new" / "dir" / "K.json", fs=np.float32(2.01 * f_fast))
        assert out["discrete"]["closed_loop_max_abs_pole"] < 1
        assert (tmp_path / "new" / "dir" / "K.json").stat().st_size > 0


def test_probe_a_scheduled_design_is_not_exported(tmp_path):
    """S5: 0.3 wrote one static gain of the bank, which the CLI and docs refuse."""
    ds = rb.synthesis.design("scheduled", rb.QuarterCar(), speeds=(5.0, 10.0))
    with pytest.raises(RidebandsError, match="design = 'scheduled'"):
        ds.export(tmp_path / "K.json")
    assert not (tmp_path / "K.json").exists()


@pytest.mark.parametrize("grid,field", [
    ('"controllers.methods" = [["passive"]]', "grid.controllers.methods"),  # S13: no effect
    ('controller = ["preview"]', "grid.controller"),  # S14: every case failed, exit 0
    ('"weights.lqr.zzz" = [1.0]', "weights.lqr"),  # a nested key, checked in its table
])
def test_probe_sweep_grids_refused_up_front(tmp_path, grid, field):
    from ridebands import sweep

    p = tmp_path / "g.toml"
    p.write_text("[simulation]\nduration = 2.0\n[grid]\n" + grid + "\n")
    with pytest.raises(RidebandsError, match=field.replace(".", r"\.")):
        sweep.load_sweep(p)


def test_probe_sweep_nested_and_kind_dependent_grid_keys(tmp_path):
    """W5: "weights.lqr.pitch" was refused as an unknown key of [weights]; "motion.v" was
    checked against the default motion's keys, not the gridded kind's. Both reach the
    case's scenario."""
    from ridebands import sweep

    p = tmp_path / "g.toml"
    p.write_text('[vehicle]\nkind = "half"\n[simulation]\nduration = 2.0\n[grid]\n'
                 '"weights.lqr.pitch" = [0.5, 1.0]\n"motion.kind" = ["constant_speed"]\n'
                 '"motion.v" = [12.0]\n')
    base, grid = sweep.load_sweep(p)
    cases, n = sweep.sample_cases(p)
    assert n == 2 and len(cases) == 2
    assert [float(c.motion.v(0.0)) for c, _ in cases] == [12.0, 12.0]
    d = {}
    sweep._set(d, "weights.lqr.pitch", 0.5)
    assert d == {"weights": {"lqr": {"pitch": 0.5}}}


@pytest.mark.parametrize("value", ["-1", "0", "abc", "nan", "inf"])
def test_probe_a_bad_memory_limit_is_named(value, monkeypatch, capsys):
    """W13: RIDEBANDS_MAX_MEMORY=-1 gave "at most -1 B of memory" (every command refused
    for a size it did not have)."""
    monkeypatch.setenv("RIDEBANDS_MAX_MEMORY", value)
    line = _one_line_error(["simulate", *_QARGS], capsys)
    assert f"RIDEBANDS_MAX_MEMORY = '{value}'" in line, line


def test_numpy_inputs_of_valid_values_are_taken_as_their_python_values():
    """#25: a numpy bool for a bool option, a numpy band and a tuple of methods are accepted
    as what they hold (the same result as with Python values)."""
    t = np.arange(2001) / 1000
    u = np.zeros((1, t.size))
    u[0, 100:] = 0.01
    sys = rb.quarter_car_model(road_input="velocity")
    r = rb.simulate(sys, t, u, return_states=np.False_)
    ref = rb.simulate(sys, t, u, return_states=False)
    assert r.return_x is False and ref.return_x is False
    np.testing.assert_array_equal(r.outputs, ref.outputs)
    a = rb.Scenario(controllers={"methods": ("passive", "lqr"),
                                 "band": [np.int64(4), np.int64(7)]})
    b = rb.Scenario(controllers={"methods": ["passive", "lqr"], "band": np.array([4.0, 7.0])})
    assert a.to_dict()["controllers"] == b.to_dict()["controllers"]
    assert b.to_dict()["controllers"]["band"] == [4.0, 7.0]


def test_scheduled_gain_holds_the_end_gains_outside_the_design_speeds():
    d = _scheduled()
    np.testing.assert_array_equal(d.gain(0.0), d.gain(5.0))
    np.testing.assert_array_equal(d.gain(30.0), d.gain(10.0))
    mid = 0.5 * (d.gain(5.0) + d.gain(10.0))
    np.testing.assert_allclose(d.gain(7.5), mid)


def test_a_spectrogram_keeps_exactly_the_slices_wholly_inside_the_signal():
    """#25: the docstring's rule, checked against the window arithmetic: slice centres at
    multiples of the hop, each window [c - w/2, c + w/2] within [0, T]."""
    x = np.random.default_rng(1).standard_normal(4000)  # 4 s at 1 kHz
    for window, hop in ((1.0, 0.1), (1.0, 0.37), (2.0, 0.25), (1.0, 3.5)):
        t = timefreq.spectrogram(x, 1000.0, window=window, hop=hop).t
        centres = np.arange(0, 40) * hop
        inside = centres[(centres - window / 2 >= -1e-9) & (centres + window / 2 <= 4.0 + 1e-9)]
        np.testing.assert_allclose(t, inside, atol=1e-9)


def test_metrics_of_a_zero_signal_has_no_crest_factor_and_no_warning():
    m = comfort.metrics(np.zeros(2000), 1000.0)
    assert m["a_w"] == 0.0 and math.isnan(m["crest_factor"])


@pytest.mark.parametrize("value", ["-1", "0", "abc", "nan", "inf"])
def test_a_bad_memory_limit_is_named_through_the_api(value, monkeypatch):
    """W13 on the API side: the environment's limit is checked where every size check reads
    it, not only by the CLI."""
    from ridebands.checks import memory_limit

    monkeypatch.setenv("RIDEBANDS_MAX_MEMORY", value)
    with pytest.raises(ParameterError, match="RIDEBANDS_MAX_MEMORY"):
        memory_limit()


def test_clipped_passive_opt_is_no_method_in_a_config_file(tmp_path):
    """W1: a passive car has no controller to clip; the config's method list refuses it up
    front (it failed after the designs, naming an internal measurement)."""
    f = tmp_path / "s.toml"
    f.write_text('[controllers]\nmethods = ["passive", "clipped-passive-opt"]\n')
    with pytest.raises(ConfigError, match="controllers.methods"):
        rb.Scenario.from_toml(f)
