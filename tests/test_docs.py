"""The user guides read as issue #23 asks: what a page is for, one runnable block, its limits.

Every guide of docs/ opens (under its title, before its first section) with a paragraph on
what it is for, has a ```python block as its first code block, a "## Limits" section, and no
history of how a figure improved (that belongs in benchmarks/README.md). The first python
block of every guide runs as printed, in a fresh namespace in an empty folder, with every
Python warning an error. The reference pages (architecture, reference) need only the opening.
The helpers are checked on synthetic pages, so that a page breaking a rule is seen to fail.
"""

import pathlib
import re
import warnings

import pytest

DOCS = pathlib.Path(__file__).parent.parent / "docs"
GUIDES = ("cli", "control", "dfd", "model", "nonlinear", "road", "simulation", "statistics",
          "study", "sweeps", "validation")
REFERENCES = ("architecture", "reference")

#: phrases that tell the story of a figure rather than the figure (case-insensitive)
HISTORY = ("before:", "first round", "second round", "third round", "fourth round",
           "this round", "previous code", "previous path", "previous form", "v0.1", "v0.2",
           "once moved", "at the start of the round", "before the rounds")
#: retired keyword names (docs/architecture.md, Glossary) passed in a python block
RETIRED = re.compile(r"[(,]\s*(car|weights|report_band|n_realisations|runs|mc_runs)\s*=(?!=)")
FENCE = re.compile(r"^```(\w*)\s*$", re.M)


def python_blocks(text: str) -> list[str]:
    """The page's ```python blocks, in order."""
    return re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)


def page_problems(text: str, *, guide: bool = True) -> list[str]:
    """What is wrong with a page's structure (empty: nothing); ``guide=False`` for a
    reference page, which needs only its title and opening paragraph."""
    problems = []
    lines = text.splitlines()
    if not lines or not lines[0].startswith("# "):
        return ["no '# ' title on the first line"]
    first_section = next((i for i, ln in enumerate(lines) if ln.startswith("## ")), len(lines))
    first_fence = next((i for i, ln in enumerate(lines) if ln.startswith("```")), len(lines))
    # the opening: prose between the title and the first section and the first code block
    opening = []
    for ln in lines[1:min(first_section, first_fence)]:
        if ln.strip() == "" and opening:
            break
        if ln.strip():
            opening.append(ln)
    words = " ".join(opening).split()
    if len(words) < 15 or opening[0].lstrip().startswith(("|", "-", "*", "!", "`", "<")):
        problems.append("no opening paragraph (what the page is for) under the title")
    if guide:
        m = FENCE.search(text)
        if m is None or m.group(1) != "python":
            problems.append("the first code block is not a ```python block")
        elif first_fence > first_section:
            problems.append("the first ```python block is not before the first section")
        if not re.search(r"^## Limits\s*$", text, re.M):
            problems.append("no '## Limits' section")
        for block in python_blocks(text):
            for name in RETIRED.findall(block):
                problems.append(f"retired name {name!r} in a python block")
    low = text.lower()
    for phrase in HISTORY:
        if phrase in low:
            problems.append(f"history phrase {phrase!r}")
    return problems


def run_block(code: str, name: str) -> dict:
    """Run ``code`` in a fresh namespace with every warning an error; its namespace."""
    import matplotlib.pyplot as plt

    namespace = {"__name__": "__docs__"}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            exec(compile(code, name, "exec"), namespace)
    finally:
        plt.close("all")
    return namespace


@pytest.mark.parametrize("name", GUIDES)
def test_guide_structure(name):
    assert page_problems((DOCS / f"{name}.md").read_text()) == []


@pytest.mark.parametrize("name", REFERENCES)
def test_reference_opening(name):
    assert page_problems((DOCS / f"{name}.md").read_text(), guide=False) == []


def test_every_page_is_listed():
    """A new guide must be added here (and so be checked)."""
    pages = {p.stem for p in DOCS.glob("*.md")} - {"index"}
    assert pages == set(GUIDES) | set(REFERENCES)


# each block takes 0.1-3 s once the package is imported (11 blocks: about 10 s)
@pytest.mark.parametrize("name", GUIDES)
def test_first_python_block_runs(name, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    code = python_blocks((DOCS / f"{name}.md").read_text())[0]
    run_block(code, f"docs/{name}.md, first python block")
    assert capsys.readouterr().out.strip()          # it shows the user something


GOOD = """# A page

What this is for: a paragraph in user terms that says what the page helps a user to do,
long enough to be a paragraph.

```python
print(1)
```

## Limits

- None measured.
"""


def test_a_good_synthetic_page_passes():
    assert page_problems(GOOD) == []


@pytest.mark.parametrize("bad, expected", [
    (GOOD.replace("## Limits", "## Caveats"), "no '## Limits' section"),
    (GOOD.replace("- None measured.", "- 25 s (before: 40 s)."), "history phrase 'before:'"),
    (GOOD.replace("- None measured.", "- 3.4× (5.7× in the first round)."),
     "history phrase 'first round'"),
    (GOOD.replace("- None measured.", "- v0.2 gave 0.757×."), "history phrase 'v0.2'"),
    (GOOD.replace("What this is for: a paragraph in user terms that says what the page helps"
                  " a user to do,\nlong enough to be a paragraph.\n", ""),
     "no opening paragraph (what the page is for) under the title"),
    (GOOD.replace("```python\nprint(1)\n```\n",
                  "```toml\n[road]\n```\n\n```python\nprint(1)\n```\n"),
     "the first code block is not a ```python block"),
    (GOOD.replace("```python\nprint(1)\n```\n\n## Limits", "## Use\n\n```python\nprint(1)\n```\n\n"
                  "## Limits"), "the first ```python block is not before the first section"),
    (GOOD.replace("print(1)", "design_lqr(car=rb.HalfCar())"),
     "retired name 'car' in a python block"),
    (GOOD.replace("print(1)", "monte_carlo(sys, 'C', m, t, runs=10)"),
     "retired name 'runs' in a python block"),
])
def test_a_bad_synthetic_page_is_flagged(bad, expected):
    assert expected in page_problems(bad)


def test_new_names_are_not_flagged():
    ok = GOOD.replace("print(1)", "f(vehicle, n_runs=4, lqr_weights={}, report_band_hz=(4, 7))")
    assert page_problems(ok) == []


def test_a_block_that_warns_or_fails_is_flagged(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DeprecationWarning):
        run_block("import warnings\nwarnings.warn('old name', DeprecationWarning)", "warns")
    with pytest.raises(ZeroDivisionError):
        run_block("1 / 0", "fails")
    assert run_block("x = 2 + 2", "fine")["x"] == 4
