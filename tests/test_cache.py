"""The design cache (#17): a warm study equals a cold one, any change misses, entries are
written atomically and an unreadable one is a miss."""

import json
import multiprocessing
import pickle

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands.cache import DesignCache
from ridebands.errors import ParameterError


def _scenario(**kw):
    return rb.Scenario(vehicle=rb.QuarterCar(), duration=3.0,
                       controllers={"methods": ["passive", "lqr", "h2-of"], "band": [1.0, 3.0]},
                       **kw)


def _comparable(r):
    d = r.to_dict()
    for k in ("timings_s", "from_cache", "notes"):
        d.pop(k)
    return json.loads(json.dumps(d, default=str))


@pytest.mark.slow
def test_warm_study_equals_cold(tmp_path):
    cache = DesignCache(tmp_path)
    cold = rb.run_study(_scenario(), cache=cache)
    assert cold.from_cache == []
    warm_cache = DesignCache(tmp_path)
    warm = rb.run_study(_scenario(), cache=warm_cache)
    assert set(warm.from_cache) == {"design lqr", "design h2-of", "statistics passive",
                                    "statistics lqr", "statistics h2-of", "cost of realism",
                                    "optimality lqr", "optimality h2-of", "margins"}
    assert _comparable(warm) == _comparable(cold)
    assert any("design cache" in n for n in warm.notes)
    # a different seed, or another limit, is another case
    other = rb.run_study(_scenario(seed=4), cache=DesignCache(tmp_path))
    assert other.from_cache == []


def test_disabled_cache_neither_reads_nor_writes(tmp_path):
    c = DesignCache(tmp_path, enabled=False)
    k = c.key(a=1)
    c.put(k, 1)
    assert c.get(k) is None and not any(tmp_path.iterdir())


def test_a_change_of_the_source_or_of_a_library_misses(tmp_path, monkeypatch):
    """The version number stays while a development tree changes: the key also hashes the
    package's sources and the numerical libraries' versions (a design cached by an older
    engine was served to a newer one before)."""
    import hashlib
    import shutil
    from pathlib import Path

    from ridebands import cache

    pkg = Path(rb.__file__).parent
    copy = tmp_path / "pkg"
    shutil.copytree(pkg, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert cache.code_fingerprint(copy) == cache.code_fingerprint(pkg) == cache.code_fingerprint()
    # an independent hash of the same files
    h = hashlib.sha256()
    for f in sorted(copy.rglob("*.py")):
        h.update(f.relative_to(copy).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    assert cache.code_fingerprint(copy) == h.hexdigest()
    engine = copy / "synthesis" / "engine" / "lmis.py"
    assert "EPS = 1e-7" in engine.read_text()
    engine.write_text(engine.read_text().replace("EPS = 1e-7", "EPS = 1e-8"))
    assert cache.code_fingerprint(copy) != cache.code_fingerprint(pkg)
    engine.rename(copy / "synthesis" / "engine" / "lmis2.py")
    assert cache.code_fingerprint(copy) != cache.code_fingerprint(pkg)
    before = DesignCache.key(method="lqr")
    monkeypatch.setattr(cache, "_own_fingerprint", lambda: cache.code_fingerprint(copy))
    assert DesignCache.key(method="lqr") != before
    monkeypatch.undo()
    assert DesignCache.key(method="lqr") == before
    other = {**cache._library_versions(), "clarabel": "0.0.1"}
    monkeypatch.setattr(cache, "_library_versions", lambda: other)
    assert DesignCache.key(method="lqr") != before
    monkeypatch.undo()
    assert set(cache._library_versions()) == {"control", "cvxpy", "clarabel", "numpy", "scipy"}
    assert cache._library_versions()["control"] == control.__version__
    with pytest.raises(ParameterError, match="root"):
        cache.code_fingerprint(tmp_path / "missing")


def test_unreadable_entry_is_a_miss(tmp_path):
    c = DesignCache(tmp_path)
    k = c.key(a=2)
    c.put(k, [1, 2])
    path = c._path(k)
    path.write_bytes(b"not a pickle")
    assert c.get(k) is None


def test_statespace_round_trip_keeps_names_and_geometry():
    sys = rb.half_car_model(rb.HalfCar(a=0.9, b=1.1))
    back = pickle.loads(pickle.dumps(sys))
    assert isinstance(back, control.StateSpace)
    assert back.input_labels == sys.input_labels and back.state_labels == sys.state_labels
    assert np.array_equal(back.A, sys.A) and np.array_equal(back.D, sys.D)
    assert back.wheels.wheelbase == pytest.approx(2.0)


def _writer(args):
    directory, n = args
    c = DesignCache(directory)
    k = c.key(shared=True)
    for _ in range(n):
        c.put(k, {"value": np.arange(5000)})
    return True


@pytest.mark.slow
def test_two_writers_leave_a_whole_entry(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        assert all(pool.map(_writer, [(str(tmp_path), 30)] * 2))
    c = DesignCache(tmp_path)
    got = c.get(c.key(shared=True))
    assert np.array_equal(got["value"], np.arange(5000))
    assert not list(tmp_path.rglob("*.tmp"))


def test_key_depends_on_the_version(monkeypatch):
    k1 = DesignCache.key(x=1)
    monkeypatch.setattr(rb, "__version__", "9.9.9")
    assert DesignCache.key(x=1) != k1


@pytest.mark.slow
def test_cli_no_cache(capsys, tmp_path, monkeypatch):
    from ridebands.cli import main

    monkeypatch.setenv("RIDEBANDS_CACHE", str(tmp_path / "c"))
    args = ["study", "--vehicle", "quarter", "--duration", "2", "--out"]
    assert main(args + [str(tmp_path / "a")]) == 0
    assert main(args + [str(tmp_path / "b")]) == 0
    assert "from the cache" in capsys.readouterr().err
    assert main(args + [str(tmp_path / "d"), "--no-cache"]) == 0
    assert "from the cache" not in capsys.readouterr().err
