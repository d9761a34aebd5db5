"""Every example runs (the README and docs point to them)."""

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))


# each example is a subprocess of 2-15 s: all of them run in CI, none in the quick loop
SLOW = {p.stem for p in EXAMPLES}


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.stem in SLOW
                                  else p for p in EXAMPLES], ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    r = subprocess.run([sys.executable, str(path), str(tmp_path)], capture_output=True,
                       text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip()


@pytest.mark.slow
def test_readme_and_docs_python_blocks_run(tmp_path, monkeypatch):
    """The Python examples of the README and of every docs page run as printed."""
    import re

    monkeypatch.chdir(tmp_path)
    root = pathlib.Path(__file__).parent.parent
    n = 0
    for page in [root / "README.md", *sorted((root / "docs").glob("*.md"))]:
        for i, code in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(), re.S)):
            exec(compile(code, f"{page.name} block {i}", "exec"), {})
            n += 1
    assert n >= 2
