"""What a model file says about running it: the ``[experiment]`` table and the initial state.

Input: the ``[experiment]`` table of a model file or an actuator overlay, and the ``start`` /
``start_velocity`` values of its joints or coordinates. Output: an
:class:`~fmugen.model.Experiment` and checked start numbers, or a
:class:`~fmugen.errors.ModelError` naming the file, the field and the reason.

The table (every key optional)::

    [experiment]
    start_time = 0.0      # s
    stop_time = 10.0      # s, after start_time
    step = 1e-3           # s: the communication step (DefaultExperiment stepSize)
    tolerance = 1e-10     # relative tolerance: DefaultExperiment and the start of solver.rtol
"""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import ModelError
from .data import Experiment

#: Keys of the ``[experiment]`` table.
EXPERIMENT_KEYS = ("start_time", "stop_time", "step", "tolerance")
#: The relative tolerances a run can ask for: from near double round-off to 1.
TOLERANCE_RANGE = (1e-14, 1.0)
#: Keys that give a coordinate its initial state.
START_KEYS = ("start", "start_velocity")


def finite(source: str | Path, field: str, value: object) -> float:
    """``value`` as a float, if it is a finite number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ModelError(source, field, f"expected a finite number, got {value!r}")
    return float(value)


def read_experiment(source: str | Path, table: object, field: str = "experiment") -> Experiment:
    """The ``[experiment]`` table checked: numbers, ``stop_time > start_time``, ``step`` and
    ``tolerance`` positive (the step no longer than the run, the tolerance in TOLERANCE_RANGE)."""
    if not isinstance(table, dict):
        raise ModelError(source, field, f"expected a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(EXPERIMENT_KEYS))
    if unknown:
        raise ModelError(source, f"{field}.{unknown[0]}", f"unknown key (allowed: {', '.join(EXPERIMENT_KEYS)})")
    values = {key: finite(source, f"{field}.{key}", table[key]) for key in EXPERIMENT_KEYS if key in table}
    experiment = Experiment(**values)
    if experiment.stop_time <= experiment.start_time:
        raise ModelError(source, f"{field}.stop_time",
                         f"must be after start_time ({experiment.stop_time:g} <= {experiment.start_time:g})")
    if experiment.step <= 0:
        raise ModelError(source, f"{field}.step", f"must be positive, got {experiment.step:g}")
    length = experiment.stop_time - experiment.start_time
    if experiment.step > length:
        raise ModelError(source, f"{field}.step", f"{experiment.step:g} s is longer than the run ({length:g} s)")
    lo, hi = TOLERANCE_RANGE
    if experiment.tolerance is not None and not lo <= experiment.tolerance <= hi:
        raise ModelError(source, f"{field}.tolerance", f"must be in [{lo:g}, {hi:g}], got {experiment.tolerance:g}")
    return experiment
