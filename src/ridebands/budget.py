"""How big a piece of work is before it starts (layer 7): samples, states, runs, the memory it
needs and the time it is expected to take, from a simple cost model measured on the
development machine (2 shared cores; ``python benchmarks/bench_estimate.py`` measures it
again and prints measured/estimated for each term).

The command line (:mod:`ridebands.cli`) asks for the estimate of every command before it
starts: a memory estimate above the limit (:func:`ridebands.checks.memory_limit`) is refused
first, before anything slow; an expected time above ``--max-time`` is refused; one above
:data:`ANNOUNCE_S` is printed. The model is an order of magnitude, not a promise: it is
within a factor of about 2 on the machine it was measured on (benchmarks/README.md), and a
faster machine finishes sooner.

The terms:

- a simulation: ``SIM_S_PER_SAMPLE``·(1 + n/30) per time sample (n states) plus
  ``ROAD_S_PER_M`` per metre of road and track (the random road's synthesis); memory
  ``SIM_BYTES_PER_SAMPLE + 8·(4m + 2n + p)`` bytes per sample (m inputs, p outputs) plus
  ``ROAD_BYTES_PER_M`` per metre and track;
- exact statistics (PEM): ``PEM_S_PER_SAMPLE`` per sample and acceleration;
- a design: the measured time of the method on that vehicle (:data:`DESIGN_S`) plus its
  time-domain check (a simulation of the loop);
- a preview bank: :func:`ridebands.synthesis.preview.preview_size` per speed;
- a study: its designs, one simulation per loop, the PEM statistics per loop and the cost
  of realism's stages (about one design of each realistic method per stage);
- the beam validation: ``BEAM_S_PER_DOF_STEP``·d^1.5 per time step, d the degrees of freedom
  (the FE model's 2 per element plus the modal coordinates; the exponent measured between
  45 and 240), summed over the loads and steps;
- the paper's figures: the beam validation, one simulation, Fig. 9's PEM over three
  accelerations and Fig. 10's two DFD analyses;
- a sweep: each case's design (its vehicle and method), simulation and statistics, shared
  among the workers.

Examples
--------
>>> from ridebands.scenario import Scenario
>>> e = estimate("simulate", Scenario())
>>> e.samples, e.seconds < 5.0
(14001, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .checks import check_memory, check_positive
from .errors import ResourceError

__all__ = ["Estimate", "estimate", "check_estimate", "ANNOUNCE_S"]

#: an estimate above this many seconds is printed before the work starts
ANNOUNCE_S = 10.0

SIM_S_PER_SAMPLE = 3.0e-6
SIM_BYTES_PER_SAMPLE = 200.0
ROAD_S_PER_M = 1.0e-4
ROAD_BYTES_PER_M = 4000.0
PEM_S_PER_SAMPLE = 1.1e-4
#: a preview bank's Monte Carlo run (the study's statistics of ``preview``): seconds per
#: sample and tap (the taps read from the road profile) and per sample (the step) — measured
#: on the paper case (14001 samples, 112 taps: 0.75 s a run, load 4.5 on 2 shared cores)
PREVIEW_S_PER_TAP_SAMPLE = 3.3e-7
PREVIEW_S_PER_SAMPLE = 2.1e-5
#: a nonlinear Monte Carlo run (``simulate_nonlinear``, order 2) per sample, for a loop of 14
#: states (the half car with its valves; ``python benchmarks/bench_nonlinear.py``: 1000 runs
#: of 14001 samples in 5.3 s on the idle machine)
NONLINEAR_S_PER_RUN_SAMPLE = 3.8e-7
#: the beam validation (ridebands.beam.validate): seconds per time step and (degree of
#: freedom)^1.5 (``python benchmarks/bench_estimate.py``)
BEAM_S_PER_DOF_STEP = 3.0e-7

#: seconds of one design (band given, the time-domain check excluded) by vehicle and method,
#: measured one process at a time (RIDEBANDS_WORKERS=1; two workers make the bank-based ones
#: faster) on the development machine
DESIGN_S = {
    "quarter": {"lqr": 0.3, "h2": 0.3, "hinf": 1.7, "ffhinf": 1.6, "h2-of": 2.9,
                "hinf-of": 6.1, "ffhinf-of": 17.0, "scheduled": 28.0, "robust": 3.0,
                "preview": 0.0},
    "half": {"lqr": 0.3, "h2": 0.4, "hinf": 12.0, "ffhinf": 11.0, "h2-of": 0.7,
             "hinf-of": 420.0, "ffhinf-of": 420.0, "scheduled": 420.0, "robust": 4.0,
             "passive-opt": 2.5, "preview": 0.0},
    "full": {"lqr": 2.3, "h2": 1.0, "hinf": 600.0, "ffhinf": 600.0, "h2-of": 20.0,
             "hinf-of": 300.0, "ffhinf-of": 600.0, "scheduled": 600.0, "robust": 60.0,
             "preview": 0.0},
}

#: seconds of robust's fixed-order refinement over the payload vertices (``refine=True``;
#: ``python benchmarks/bench_robust_fixed_order.py``: 5.5 s on the half car at load 5, the
#: full car 75 s; the quarter car's a fraction of the half car's)
REFINE_S = {"quarter": 2.0, "half": 6.0, "full": 75.0}


@dataclass
class Estimate:
    """The size of a piece of work and what it is expected to cost.

    Attributes
    ----------
    what : str
        The work, in words.
    seconds : float
        Expected wall time, s.
    bytes : float
        Expected peak memory of its largest allocation, bytes.
    samples, states, n_runs : int
        Its size.
    parts : dict
        Term → seconds.

    Examples
    --------
    >>> e = Estimate("simulate", samples=14001, states=8)
    >>> e.add("simulation", 0.2); e.seconds
    0.2
    """

    what: str
    seconds: float = 0.0
    bytes: float = 0.0
    samples: int = 0
    states: int = 0
    n_runs: int = 1
    parts: dict = field(default_factory=dict)

    @property
    def runs(self) -> int:
        """Old name of :attr:`n_runs` (goes in the next release)."""
        from .checks import old_name

        old_name("runs", "n_runs")
        return self.n_runs

    def add(self, name: str, seconds: float) -> None:
        """Add a term.

        Parameters
        ----------
        name : str
        seconds : float
        """
        self.parts[name] = self.parts.get(name, 0.0) + seconds
        self.seconds += seconds

    def describe(self) -> str:
        """One line: the size and the expected time."""
        big = sorted(self.parts.items(), key=lambda kv: -kv[1])[:3]
        detail = ", ".join(f"{k} {_t(v)}" for k, v in big if v >= 0.05 * self.seconds)
        return (f"{self.what}: {self.samples} samples, {self.states} states"
                + (f", {self.n_runs} runs" if self.n_runs > 1 else "")
                + f"; expected about {_t(self.seconds)}" + (f" ({detail})" if detail else "")
                + f", {_bytes(self.bytes)} of memory")


def _t(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"


def _bytes(n: float) -> str:
    from .checks import _size

    return _size(n)


def _sizes(sc):
    m = sc.model()
    samples = int(round(sc.duration * sc.fs)) + 1
    distance = float(sc.motion.s(sc.duration)) + sc.vehicle.wheelbase + 2.0
    tracks = len(set(sc.vehicle.wheels.y))
    return m, samples, distance, tracks


def _simulation(e: Estimate, sc, runs: int = 1, label: str = "simulation",
                extra_states: int = 0) -> None:
    m, samples, distance, tracks = _sizes(sc)
    n = m.nstates + extra_states
    e.samples, e.states = samples, max(e.states, n)
    e.add(label, runs * (samples * SIM_S_PER_SAMPLE * (1 + n / 30.0)
                         + distance * tracks * ROAD_S_PER_M))
    e.bytes = max(e.bytes, samples * (SIM_BYTES_PER_SAMPLE + 8.0 * (4 * m.ninputs + 2 * n
                                                                     + m.noutputs))
                  + distance * tracks * ROAD_BYTES_PER_M)


def _design(e: Estimate, sc, method: str, band) -> None:
    kind = sc.vehicle.kind
    e.add(f"{method} design", DESIGN_S[kind].get(method, 0.0))
    if band == "auto" or band is None:
        _pem(e, sc, 1, "auto band (PEM)")
    _simulation(e, sc, label=f"{method} check", extra_states=sc.model().nstates)


def _pem(e: Estimate, sc, cases: int, label: str) -> None:
    _, samples, _, _ = _sizes(sc)
    e.add(label, cases * samples * PEM_S_PER_SAMPLE)
    e.samples = max(e.samples, samples)


def estimate(command: str, sc, **options) -> Estimate:
    """The estimate of one command on a scenario.

    Parameters
    ----------
    command : {"simulate", "rms", "dfd", "design", "study", "bode", "validate", "paper", \
"sweep"}
    sc : Scenario or None
        The scenario (None for ``validate``; ``paper`` uses the paper's case).
    **options
        ``method``, ``band`` (design), ``accels``, ``n_runs``, ``rms_method`` (rms),
        ``lookahead``, ``n_speeds``, ``dx`` (preview), ``methods`` (bode); ``load_hz``,
        ``dts``, ``duration``, ``n_elements``, ``n_modes`` (validate, as
        :func:`ridebands.beam.validate`); ``cases`` (sweep: a list of (Scenario, method)
        pairs, method "passive" for none), ``n_cases`` (the sweep's number of cases, when
        ``cases`` is a sample of them) and ``workers``.

    Returns
    -------
    Estimate

    Examples
    --------
    >>> from ridebands.scenario import Scenario
    >>> from ridebands.vehicles import FullCar
    >>> e = estimate("design", Scenario(vehicle=FullCar()), method="hinf", band=(4.0, 7.0))
    >>> e.seconds > 60
    True
    """
    from .synthesis.preview import preview_size

    e = Estimate(command)
    if command == "simulate":
        _simulation(e, sc)
    elif command == "dfd":
        _simulation(e, sc)
        _pem(e, sc, 1, "spectrum")
    elif command == "rms":
        accels = list(options.get("accels", [2.0]))
        if options.get("rms_method", "pem") == "montecarlo":
            runs = int(options.get("n_runs", 200))
            _simulation(e, sc, runs=runs * len(accels), label="Monte Carlo runs")
            e.n_runs = runs
            # the ensemble's outputs, every run kept (simulate_ensemble's own check): the
            # performance outputs rms_cases asks for
            from .synthesis.plants import performance_outputs

            e.bytes = max(e.bytes, 8.0 * e.samples * runs
                          * len(performance_outputs(sc.vehicle)[:2]))
        else:
            _pem(e, sc, 2 * len(accels), "PEM")  # exact and Padé rear
    elif command == "design":
        method = options.get("method", "ffhinf")
        if method == "preview":
            size = preview_size(sc.vehicle, options.get("lookahead", 0.0),
                                options.get("dx", 0.025))
            k = int(options.get("n_speeds", 8))
            e.add("preview bank", k * size["seconds"])
            e.states, e.bytes = int(size["states"]), size["bytes"]
            _simulation(e, sc, runs=3, label="three loops")
            e.bytes = max(e.bytes, size["bytes"])
        else:
            _design(e, sc, method, options.get("band"))
    elif command == "bode":
        for method in options.get("methods", ()):
            e.add(f"{method} design", DESIGN_S[sc.vehicle.kind].get(method, 0.0))
        _pem(e, sc, 1, "auto band (PEM)")
        e.states = sc.model().nstates
    elif command == "study":
        methods = [m for m in sc.controllers["methods"] if m != "passive"]
        if sc.controllers["band"] == "auto":
            _pem(e, sc, 1, "auto band (PEM)")
        for m in methods:
            e.add("designs", DESIGN_S[sc.vehicle.kind].get(m, 0.0))
        if "robust" in methods and sc.controllers["robust_refine"]:
            e.add("robust refinement", REFINE_S[sc.vehicle.kind])
        _simulation(e, sc, runs=len(methods) + 1, label="loops",
                    extra_states=sc.model().nstates)
        _pem(e, sc, len(methods) + 1, "statistics (PEM)")
        from .scenario import CONTROLLER_METHODS

        semi = [m for m in methods if m not in CONTROLLER_METHODS]
        if sc.nonlinear.check or semi:  # a Monte Carlo per loop: passive, laws, designs
            loops = 1 + len(semi) + (len(methods) - len(semi) if sc.nonlinear.check else 0)
            m_, samples, _, _ = _sizes(sc)
            e.add("nonlinear check (Monte Carlo)", loops * sc.nonlinear.n_runs * samples
                  * NONLINEAR_S_PER_RUN_SAMPLE * (1 + m_.nstates / 14.0) / 2)
        if "preview" in methods:  # a Monte Carlo of n_runs road realisations
            _, samples, _, tracks = _sizes(sc)
            taps = tracks * round(sc.vehicle.wheelbase / 0.025)
            e.add("preview statistics (Monte Carlo)", int(options.get("n_runs", 100)) * samples
                  * (taps * PREVIEW_S_PER_TAP_SAMPLE + PREVIEW_S_PER_SAMPLE))
        realistic = [m for m in methods if m in ("h2-of", "robust", "hinf-of", "ffhinf-of")]
        if realistic:  # four stages each a comfort H2 design (the robust one is the study's),
            # each judged by its PEM statistics
            e.add("cost of realism", 4 * DESIGN_S[sc.vehicle.kind]["h2-of"]
                  + 5 * e.parts["statistics (PEM)"] / (len(methods) + 1))
    elif command == "validate":
        _beam(e, **options)
    elif command == "paper":
        from .scenario import Scenario

        sc = Scenario()
        _beam(e)
        _simulation(e, sc, label="Figs. 6-8 simulation")
        _pem(e, sc, 6, "Fig. 9 (PEM, three accelerations)")
        _simulation(e, sc, label="Fig. 10 realisation")
        _pem(e, sc, 2, "Fig. 10 (PEM)")
    elif command == "sweep":
        cases = list(options.get("cases", ()))
        n_cases = int(options.get("n_cases", len(cases)))
        workers = max(1, int(options.get("workers") or 1))
        total = Estimate("cases")
        for case, method in cases:
            if method != "passive":
                total.add("design", DESIGN_S[case.vehicle.kind].get(method, 0.0))
            if case.controllers["band"] == "auto":
                _pem(total, case, 1, "auto band")
            _simulation(total, case, label="simulation", extra_states=case.model().nstates
                        if method != "passive" else 0)
            _pem(total, case, 1, "statistics")
        e.samples, e.states, e.bytes, e.n_runs = total.samples, total.states, total.bytes, \
            max(1, n_cases)
        scale = n_cases / max(1, len(cases)) / min(workers, max(1, n_cases))
        for name, seconds in total.parts.items():
            e.add(f"{name} ({n_cases} cases, {workers} worker{'s' * (workers > 1)})",
                  seconds * scale)
    else:
        raise ValueError(f"no estimate for {command!r}")
    return e


def _beam(e: Estimate, *, load_hz=(4.0, 23.9), dts=(1e-3, 5e-4, 1e-4), duration: float = 2.0,
          n_elements: int = 20, n_modes: int | None = 5) -> None:
    # the inputs are checked by the validation itself, after the estimate: here a value it
    # will refuse costs nothing
    ok = lambda x: isinstance(x, int | float) and math.isfinite(x) and x > 0  # noqa: E731
    dts = [float(dt) for dt in dts if ok(dt) and dt <= duration] if ok(duration) else []
    if not dts or not isinstance(n_elements, int) or n_elements < 1:
        return
    modes = 2 * n_elements if n_modes is None else max(0, int(n_modes))
    dof = 2 * n_elements + modes
    steps = sum(duration / dt for dt in dts) * len(list(load_hz))
    e.add("beam validation", steps * dof ** 1.5 * BEAM_S_PER_DOF_STEP)
    e.samples = max(e.samples, int(max(duration / dt for dt in dts)) + 1)
    e.states = max(e.states, 2 * dof)
    # the allocations beam.validate checks: the FE matrices, the response at the finest step
    n_dof = 2 * n_elements
    n_states = 2 * (n_dof if n_modes is None else min(max(1, int(n_modes)), n_dof))
    e.bytes = max(e.bytes, 8.0 * 8 * n_dof ** 2,
                  8.0 * 12 * n_states * (duration / min(dts) + 1))


def check_estimate(e: Estimate, max_time: float | None = None, *,
                   field: str = "--max-time", hint: str = "a smaller case") -> Estimate:
    """Refuse an estimate: its memory above the limit first (a
    :class:`ridebands.errors.ResourceError`), then its time above ``max_time`` seconds.

    Parameters
    ----------
    e : Estimate
    max_time : float, optional
        Seconds (None: no limit).
    field : str
        The option that sets ``max_time``, for the message.
    hint : str
        What would make the work smaller.

    Examples
    --------
    >>> e = Estimate("simulate", seconds=120.0, bytes=1e6)
    >>> check_estimate(e, 300.0) is e
    True
    >>> try:
    ...     check_estimate(e, 60.0)
    ... except ResourceError as err:
    ...     print(err)
    simulate would need about 2 min: at most --max-time = 60 s; a smaller case
    """
    check_memory(e.what, e.bytes, hint)  # RIDEBANDS_MAX_MEMORY itself checked there first
    if max_time is not None:
        limit = check_positive(field, max_time, allow_inf=True)
        if e.seconds > limit:
            raise ResourceError(e.what, _t(e.seconds), f"at most {field} = {limit:g} s; {hint}")
    return e

