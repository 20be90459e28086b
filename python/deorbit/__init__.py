"""deorbit: contact-based de-orbiting of a satellite by a free-floating space robot.

The Rust engine (impedance design, approach planning, multibody simulation with exact contact
events) from Python, with numpy arrays. The CLI's contracts hold here: `design` returns the
fields of ``deorbit design --json``, a run's ``summary`` the fields of ``summary.json`` and its
``trace`` the columns of ``traces.csv`` (``docs/outputs.md`` in the repository).

    >>> import deorbit
    >>> s = deorbit.Scenario.paper_planar()
    >>> s.set("simulation.duration", 102.0)
    >>> r = deorbit.simulate(s)
    >>> r.summary["contact_lost"]
    False
"""

import sys as _sys
from typing import Any as _Any
from typing import Callable as _Callable
from typing import Optional as _Optional

from ._deorbit import (  # noqa: F401  (re-exported)
    Chaser,
    Error,
    ModelError,
    RunResult,
    Scenario,
    ScenarioError,
    Simulation,
    SimulationError,
    Trace,
    __version__,
    design,
    design_robust,
)
from ._deorbit import simulate as _simulate

__all__ = [
    "Chaser",
    "Error",
    "ModelError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SimulationError",
    "Trace",
    "design",
    "design_robust",
    "simulate",
]


def _progress_callback(end_time: float) -> _Callable[[float], None]:
    """A callback showing simulated time: a tqdm bar when tqdm is installed, else one line."""
    try:
        from tqdm import tqdm  # type: ignore[import-not-found]
    except ImportError:
        tqdm = None
    if tqdm is not None:
        bar = tqdm(total=end_time, unit="s", desc="simulating", leave=False)

        def update(t: float) -> None:
            bar.n = min(t, end_time)
            bar.refresh()

        update.close = bar.close  # type: ignore[attr-defined]
        return update

    def line(t: float) -> None:
        _sys.stderr.write(f"\rsimulating: t = {t:.1f} / {end_time:g} s")
        _sys.stderr.flush()

    line.close = lambda: _sys.stderr.write("\n")  # type: ignore[attr-defined]
    return line


def simulate(scenario: "Scenario", trace: bool = True, progress: bool = False) -> "RunResult":
    """Run ``scenario`` to its end (the GIL is released while it runs).

    Returns a result whose ``summary`` is a dict of the ``summary.json`` fields and whose
    ``trace`` gives each ``traces.csv`` column as a numpy array (``trace["contact_error"]``,
    ``trace.columns``, ``trace.to_pandas()`` with pandas installed). ``trace=False`` records no
    trace. ``progress=True`` shows the simulated time (tqdm if installed). Raises
    ``ScenarioError`` for a refused scenario and ``SimulationError`` for a failed run.
    """
    callback: _Optional[_Any] = None
    if progress:
        callback = _progress_callback(float(scenario.get("simulation.duration")))
    try:
        return _simulate(scenario, trace, callback)
    finally:
        if callback is not None:
            callback.close()
