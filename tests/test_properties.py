"""Property-based tests (#25): generated scenario tables, validator inputs, block and preview
arguments and command lines end in a ridebands error that names the field, or in a result
that passes its own check — never another exception, never a hang.

Each test has a fixed number of examples, ``derandomize=True`` (the same examples on every
run, so CI is reproducible) and a deadline per example; the file runs in about 20 s.
"""

import math

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import ridebands as rb
from ridebands import checks
from ridebands.errors import RidebandsError

# 20 s an example: a hang is caught, a machine shared with other work is not (the first
# example also pays for lazy imports); the imports are paid here, before any example
_SETTINGS = dict(derandomize=True, deadline=20000, database=None,
                 suppress_health_check=[HealthCheck.too_slow])
rb.Scenario.from_dict({})

# values as a TOML file can hold them (no None), with the troublesome ones well represented
NUMBERS = st.one_of(
    st.sampled_from([0, 1, -1, 2, 0.5, -0.5, 1e-9, 1e9, 1e300, math.nan, math.inf, -math.inf,
                     20.0, 60.0, 0.2, 1000.0, 3.0]),
    st.integers(-10, 10**7),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
)
ANY = st.one_of(NUMBERS, st.booleans(), st.text(max_size=4),
                st.sampled_from(["60", "ideal", "auto", "C", "exact", "nan", "1e3", ""]),
                st.lists(NUMBERS, max_size=3),
                st.dictionaries(st.sampled_from(["a", "v", "x"]), NUMBERS, max_size=2))

KEYS = {
    "vehicle": {"kind": st.sampled_from(["quarter", "half", "full", "bicycle", 3]),
                "m_s": NUMBERS, "k_s": NUMBERS, "m_c": NUMBERS, "k_f": NUMBERS, "a": NUMBERS},
    "road": {"class": st.sampled_from(["A", "C", "H", "c", "Z", "", 3]),
             "seed": st.one_of(st.integers(-3, 2**40), NUMBERS),
             "coherence": st.one_of(st.sampled_from(["isotropic", "none"]), NUMBERS)},
    "motion": {"kind": st.sampled_from(["constant_acceleration", "constant_speed", "table",
                                        "warp"]),
               "a": NUMBERS, "v0": NUMBERS, "v": st.one_of(NUMBERS, st.lists(NUMBERS,
                                                                           max_size=4)),
               "t": st.lists(NUMBERS, max_size=4)},
    "simulation": {"duration": NUMBERS, "fs": NUMBERS,
                   "delay": st.sampled_from(["exact", "pade", "soon", 1])},
    "constraints": {"stroke": NUMBERS, "force": NUMBERS, "tire_load_ratio": NUMBERS,
                    "margin": NUMBERS},
    "controllers": {"methods": st.lists(st.sampled_from(["passive", "lqr", "h2-of", "fuzzy",
                                                         "preview"]), max_size=3),
                    "band": st.one_of(st.just("auto"), st.lists(NUMBERS, max_size=3))},
    "actuator": {"bandwidth": st.one_of(NUMBERS, st.just("ideal")), "delay": NUMBERS},
    "sensors": {"body_accel": NUMBERS, "deflection": NUMBERS, "wheel_accel": NUMBERS,
                "pitch_rate": NUMBERS},
    "payload": {"mass": NUMBERS},
}


@st.composite
def tables(draw):
    """A scenario document: some known tables with some known (and now and then unknown)
    keys, values of the right kind or of any kind."""
    doc = {}
    for table in draw(st.lists(st.sampled_from(sorted(KEYS) + ["roads"]), max_size=4,
                               unique=True)):
        keys = KEYS.get(table, {"class": ANY})
        chosen = draw(st.lists(st.sampled_from(sorted(keys) + ["colour"]), max_size=3,
                               unique=True))
        doc[table] = {k: draw(st.one_of(keys.get(k, ANY), ANY) if draw(st.booleans())
                              else keys.get(k, ANY)) for k in chosen}
    return doc


def _names_a_given_field(err: RidebandsError, doc: dict) -> bool:
    field = str(getattr(err, "field", ""))
    head = field.split(".")[0].split("[")[0]
    return head in doc or head in ("config",) or any(
        head == k for t in doc.values() if isinstance(t, dict) for k in t)


@settings(max_examples=300, **_SETTINGS)
@given(tables())
def test_a_scenario_table_is_refused_by_field_or_round_trips(doc):
    """A ConfigError (or another ridebands error) whose field is a table or key the document
    has; or a Scenario whose TOML form reads back to an equal Scenario, with the time grid
    its duration and rate give (or refused for memory)."""
    try:
        sc = rb.Scenario.from_dict(doc)
    except RidebandsError as e:
        event("refused")
        assert _names_a_given_field(e, doc), (e, doc)
        assert "np.float64" not in str(e) and "actuator.actuator" not in str(e)
        return
    event("a scenario")
    assert rb.Scenario.from_dict(sc.to_dict()) == sc
    assert math.isfinite(sc.duration) and sc.duration > 0 and sc.fs > 0
    if sc.duration * sc.fs < 1e6:
        assert sc.time_grid().size == int(round(sc.duration * sc.fs)) + 1


@settings(max_examples=400, **_SETTINGS)
@given(ANY, st.booleans(), st.booleans())
def test_the_shared_validators_return_what_they_promise_or_name_the_field(value, zero, inf):
    """check_real/positive/int/bool/choice: the cleaned value has the promised kind and range,
    or a ParameterError/ParameterTypeError names the field; strings, bools and NaN are never
    numbers."""
    for name, fn in (("real", lambda: checks.check_real("f", value)),
                     ("positive", lambda: checks.check_positive("f", value, allow_zero=zero,
                                                                allow_inf=inf)),
                     ("int", lambda: checks.check_int("f", value, minimum=0)),
                     ("bool", lambda: checks.check_bool("f", value)),
                     ("choice", lambda: checks.check_choice("f", value, ("a", "v")))):
        try:
            out = fn()
        except RidebandsError as e:
            assert e.field == "f" and str(e).startswith("f"), (name, e)
            continue
        if name in ("real", "positive", "int"):
            assert not isinstance(value, str | bool | np.bool_), (name, value)
            assert not math.isnan(out)
        if name == "real":
            assert math.isfinite(out)
        if name == "positive":
            assert (out >= 0 if zero else out > 0) and (inf or math.isfinite(out))
        if name == "int":
            assert isinstance(out, int) and out >= 0 and out == value
        if name == "bool":
            assert isinstance(out, bool) and isinstance(value, bool | np.bool_)
        if name == "choice":
            assert out in ("a", "v")


_BLOCK_KEYS = {"actuator": ["bandwidth", "delay"],
               "sensors": ["body_accel", "deflection", "wheel_accel", "pitch_rate"],
               "payload": ["mass"]}
_PLAUSIBLE = st.one_of(st.floats(1e-4, 1e3), st.sampled_from([0.0, 0.01, 0.2, 60.0, "ideal"]))


@st.composite
def block_tables(draw):
    table = draw(st.sampled_from(sorted(_BLOCK_KEYS)))
    keys = draw(st.lists(st.sampled_from(_BLOCK_KEYS[table] + ["gain"]), max_size=3,
                         unique=True))
    return table, {k: draw(st.one_of(_PLAUSIBLE, _PLAUSIBLE, ANY)) for k in keys}


@settings(max_examples=200, **_SETTINGS)
@given(block_tables())
def test_a_block_table_is_refused_by_its_path_or_reads_back(block_table):
    """[actuator], [sensors], [payload] through from_dict: a ConfigError naming
    ``table.key`` (never ``table.table``), or a block whose to_dict reads back equal."""
    table, data = block_table
    cls = {"actuator": rb.synthesis.realistic.Actuator, "sensors": rb.synthesis.realistic.Sensors,
           "payload": rb.synthesis.realistic.Payload}[table]
    try:
        block = cls.from_dict(data, source=table)
    except RidebandsError as e:
        assert e.field == table or (e.field.startswith(table + ".")
                                    and e.field.split(".")[1] in data), (e, data)
        assert f"{table}.{table}" not in str(e)
        return
    event("a block")
    back = cls.from_dict({k: ("ideal" if v == math.inf else v)
                          for k, v in block.to_dict().items()}, source=table)
    assert back == block


@settings(max_examples=40, **_SETTINGS)
@given(lookahead=st.one_of(st.sampled_from([0.4, 0.8, 1.2]), st.sampled_from([0.0, 1e6, -1.0,
                                                                              math.nan]),
                           NUMBERS),
       dx=st.one_of(st.sampled_from([0.1, 0.2, 0.4]), st.sampled_from([1e-5, 0.0, 0.07, 2.0]),
                    NUMBERS),
       noise=st.sampled_from([0.0, 0.5, -1.0, math.inf]),
       speed=st.sampled_from([5.0, 20.0, 0.0, -3.0, "10"]))
def test_design_preview_is_refused_by_field_or_beats_the_reference(lookahead, dx, noise,
                                                                   speed):
    """design_preview on the quarter car (look-ahead only: one axle): a ridebands error naming
    one of its arguments — size refused for memory before any allocation — or a design that
    costs no more than the same-weight LQ without preview (its own comparison) with a stable
    closed loop. The bound on the size keeps each example fast."""
    from ridebands.synthesis.preview import design_preview, preview_size

    car = rb.QuarterCar()
    try:
        if isinstance(dx, int | float) and isinstance(lookahead, int | float) and \
                dx > 0 and lookahead >= 0 and math.isfinite(dx) and math.isfinite(lookahead):
            size = preview_size(car, lookahead, dx)
            if size["bytes"] < 1e10 and size["states"] > 60:
                event("skipped: too slow to design here")
                return  # would fit, but too slow for a property test
        d = design_preview(car, speed=speed, lookahead=lookahead, dx=dx, lookahead_noise=noise)
    except RidebandsError as e:
        event("refused")
        assert any(a in str(e) for a in ("lookahead", "dx", "speed", "car")), e
        return
    event("a design")
    assert d.cost <= d.reference_cost * (1 + 1e-9)
    assert np.abs(np.linalg.eigvals(np.asarray(d.closed_loop.A))).max() < 1.0


@settings(max_examples=25, **_SETTINGS)
@given(st.fixed_dictionaries({}, optional={
    "--duration": st.sampled_from(["0.5", "2", "0", "-1", "nan", "1e9", "x", "1e5"]),
    "--fs": st.sampled_from(["200", "1000", "50", "0", "inf", "2e6", "abc"]),
    "--accel": st.sampled_from(["1", "0", "-2", "nan"]),
    "--vehicle": st.sampled_from(["quarter", "full", "bicycle"]),
    "--max-time": st.sampled_from(["5", "0", "x", "0.001"]),
}))
def test_the_simulate_command_ends_with_0_or_one_line_and_2(flags):
    """``ridebands simulate`` with generated flags (and --max-time 5 unless given, so no case
    runs long): status 0, or status 2 with one error line — no traceback, within the
    example's deadline."""
    import contextlib
    import io

    from ridebands.cli import main

    argv = ["simulate"]
    flags = {"--max-time": "5", **flags}
    for k, v in flags.items():
        argv += [k, v]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse's own refusals
            code = e.code
    text = err.getvalue()
    event(f"status {code}")
    assert code in (0, 2), (argv, text)
    assert "Traceback" not in text
    if code == 2:
        assert len([ln for ln in text.splitlines() if "error" in ln.lower()]) == 1, text


# the design options' validators (#25, second probe): weights, searches, speed lists
_WEIGHT_NAMES = ("pitch", "roll", "stroke", "load", "force")


@settings(max_examples=300, **_SETTINGS)
@given(value=st.one_of(ANY, st.none(), st.dictionaries(
    st.sampled_from([*_WEIGHT_NAMES, "comfort"]), st.one_of(NUMBERS, st.booleans(),
                                                              st.text(max_size=2)),
    max_size=3)))
def test_weights_are_a_dict_of_numbers_in_range_or_an_error_naming_the_weight(value):
    try:
        out = checks.check_weights("lqr_weights", value, _WEIGHT_NAMES)
    except RidebandsError as e:
        assert "lqr_weights" in str(e)
        if isinstance(value, dict) and all(k in _WEIGHT_NAMES for k in value):
            assert any(f"lqr_weights.{k}" in str(e) for k in value), e
        return
    lo, hi = checks.WEIGHT_RANGE
    assert set(out) <= set(_WEIGHT_NAMES)
    assert all(isinstance(v, float) and lo <= v <= hi for v in out.values())


@settings(max_examples=300, **_SETTINGS)
@given(value=st.one_of(ANY, st.none(), st.dictionaries(
    st.sampled_from(["sigmas", "deltas", "budget", "foo"]),
    st.one_of(NUMBERS, st.lists(NUMBERS, max_size=3), st.text(max_size=2), st.none()),
    max_size=3)))
def test_a_search_is_checked_key_by_key(value):
    try:
        out = checks.check_search("search", value)
    except RidebandsError as e:
        assert "search" in str(e)
        return
    for k, v in out.items():
        if k == "budget":
            assert isinstance(v, int) and v >= 1
        else:
            assert v and all(math.isfinite(x) and x > 0 for x in v)


@settings(max_examples=200, **_SETTINGS)
@given(value=st.one_of(ANY, st.lists(NUMBERS, max_size=4)))
def test_scheduled_speeds_are_distinct_positive_numbers_or_refused_before_any_design(value):
    from ridebands.synthesis import scheduled

    calls = []
    real = scheduled.map_processes
    scheduled.map_processes = lambda *a, **k: calls.append(a) or (_ for _ in ()).throw(
        _Reached())
    try:
        scheduled.design_scheduled(rb.QuarterCar(), speeds=value)
    except RidebandsError as e:
        assert "speeds" in str(e) and not calls
    except _Reached:  # accepted: at least two distinct speeds > 0
        v = sorted(float(x) for x in value)
        assert len(v) >= 2 and v[0] > 0 and all(b > a for a, b in zip(v, v[1:], strict=False))
    finally:
        scheduled.map_processes = real


class _Reached(Exception):
    """The designs would start: the speeds were accepted."""
