"""One simulation run on an FMPy instance, its samples streamed to consumers as they come.

Input: an :class:`~fmugen.run.fmi.Unpacked` FMU, an instance of it, checked :class:`Settings`,
start values, optional input signals and the variables to record. Output: the rows (time
first), handed in batches to a callback while the run goes, so that a long run never sits in
memory; or a one-line :class:`~fmugen.errors.FmugenError` with the FMU's own error message.

:func:`simulate` and :func:`sweep` both run every case through :func:`run` on an instance
reset first, so a case of a sweep is bit for bit the same case run alone.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import FmugenError, OptionError
from .fmi import FMI_TYPES, Interface, Unpacked

#: Fallbacks where an FMU has no DefaultExperiment: start, stop and communication step (s).
FALLBACK = (0.0, 10.0, 1e-3)
#: FMPy's simulation loop takes two times for the same when ``math.isclose`` says so (its
#: default ``rel_tol``, which FMPy offers no way to change): it ends a run once the time is
#: that close to the stop time, so steps shorter than this share of the times end a run early
#: (near t = 1.7e9 s, times 1.7 s apart are the same). Such runs are refused, not cut short;
#: running them would mean replacing FMPy's loops for both interfaces.
FMPY_TIME_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Settings:
    """A run's time grid: samples every ``step`` (co-simulation: the communication step), files
    get every ``every``-th sample and the last; ``tolerance`` goes to the FMU (and CVode)."""

    start_time: float
    stop_time: float
    step: float
    every: int
    interface: Interface
    tolerance: float | None


def _positive(name: str, value: float) -> float:
    if not math.isfinite(value) or value <= 0:
        raise OptionError(name, f"must be a positive number of seconds, got {value:g}")
    return value


def settings(fmu: Unpacked, start_time: float | None = None, stop_time: float | None = None,
             step: float | None = None, output_interval: float | None = None,
             interface: Interface = "cs") -> Settings:
    """The checked settings of a run; what is not given comes from the FMU's DefaultExperiment."""
    if interface not in FMI_TYPES:
        raise OptionError("interface", f"must be 'cs' or 'me', got {interface!r}")
    if interface not in fmu.interfaces:
        raise OptionError("interface", f"{fmu.path} has no {FMI_TYPES[interface]} interface")
    experiment = fmu.model_description.defaultExperiment
    def default(value, attribute, fallback):
        if value is not None:
            return float(value)
        given = getattr(experiment, attribute, None) if experiment is not None else None
        return float(given) if given is not None else fallback
    start = default(start_time, "startTime", FALLBACK[0])
    stop = default(stop_time, "stopTime", start + FALLBACK[1])
    h = _positive("step", default(step, "stepSize", FALLBACK[2]))
    if not math.isfinite(start):
        raise OptionError("start_time", f"must be a finite number, got {start:g}")
    if not math.isfinite(stop) or stop <= start:
        raise OptionError("stop_time", f"{stop:g} s is not after the start time {start:g} s")
    if h > stop - start:
        raise OptionError("step", f"{h:g} s is longer than the run ({stop - start:g} s)")
    _check_resolved(start, stop, h)
    every = 1
    if output_interval is not None:
        ratio = _positive("output_interval", float(output_interval)) / h
        every = round(ratio)
        if every < 1 or abs(ratio - every) > 1e-9 * ratio:
            raise OptionError("output_interval", f"{output_interval:g} s is not a multiple of the step {h:g} s")
    tolerance = experiment.tolerance if experiment is not None else None
    return Settings(start, stop, h, every, interface, None if tolerance is None else float(tolerance))


def _check_resolved(start: float, stop: float, h: float) -> None:
    """Refuse a step, or a last partial step up to the stop time, that FMPy cannot tell from no
    step at these times (see :data:`FMPY_TIME_TOLERANCE`); a margin of 1 % keeps round-off
    from deciding, and a remainder below a millionth of the step is a whole number of steps."""
    scale = max(abs(start), abs(stop))
    shortest = 1.01 * FMPY_TIME_TOLERANCE * scale
    where = f"for times near {scale:g} s, where FMPy takes times less than {shortest:.3g} s apart for the same"
    if h <= shortest:
        raise OptionError("step", f"{h:g} s is too short {where} and would end the run early: "
                                  f"take a longer step or a start_time nearer 0")
    rest = (stop - start) - math.floor((stop - start) / h) * h
    if 1e-6 * h <= rest <= shortest:
        raise OptionError("stop_time", f"the last step, the {rest:.3g} s left after whole steps of {h:g} s, "
                                       f"is too short {where}: make the run a whole number of steps")


def check_names(fmu: Unpacked, names: Sequence[str], option: str, causalities: tuple[str, ...] | None = None) -> None:
    """Every name is a scalar variable of the FMU (of one of ``causalities``); else one error naming
    them (an FMI 3 array of ``fmugen build --arrays`` by its scalars)."""
    arrays = [n for n in names if n in fmu.variables and fmu.variables[n].dimensions]
    if arrays:
        raise OptionError(option, f"{fmu.path}: {', '.join(arrays)}: an array; name its scalars ({arrays[0]}[1], ...)")
    allowed = [n for n, v in fmu.variables.items() if causalities is None or v.causality in causalities]
    unknown = [n for n in names if n not in allowed]
    if unknown:
        kinds = "" if causalities is None else " " + "/".join(causalities)
        raise OptionError(option, f"{fmu.path} has no{kinds} variable named {', '.join(unknown)}"
                                  f" (known: {', '.join(allowed[:12])}{', ...' if len(allowed) > 12 else ''})")


#: Start values a floating base's FMU takes besides its own variables: the base's pose by the
#: names of its outputs, converted to the states they set (:func:`base_pose_values`).
BASE_POSE_STARTS = ("base.position", "base.rpy")


def base_pose_values(fmu: Unpacked, values: Mapping[str, float], option: str = "start_values") -> dict[str, float]:
    """``values`` with a floating base's pose entries replaced by the states they set:
    ``base.position[k]`` is ``q[k]``; ``base.rpy[1..3]`` (roll, pitch, yaw in rad, URDF's
    R = Rz(yaw) Ry(pitch) Rx(roll)) sets the quaternion ``q[4..7]``, the angles not given taken
    from the FMU's start orientation. Refused in one line: on a fixed base's FMU, an index out of
    range, and a pose entry given together with the state it sets."""
    pose = {n: v for n, v in values.items() if n.split("[")[0] in BASE_POSE_STARTS}
    if not pose:
        return dict(values)
    out = {n: v for n, v in values.items() if n not in pose}
    first = next(iter(pose))
    if "base.rpy[1]" not in fmu.variables:
        raise OptionError(option, f"{first}: {fmu.path} has no floating base (base.position and base.rpy start "
                                  "values are a floating base's)")
    angles: dict[int, float] = {}
    for name, value in pose.items():
        group, _, index = name.partition("[")
        k = int(index[:-1]) if index[:-1].isdigit() and index.endswith("]") else 0
        if not 1 <= k <= 3:
            raise OptionError(option, f"{name}: expected {group}[1], {group}[2] or {group}[3]")
        if group == "base.position":
            if f"q[{k}]" in out:
                raise OptionError(option, f"{name}: the same start value as q[{k}]; give one of them")
            out[f"q[{k}]"] = float(value)
        else:
            angles[k] = float(value)
    if angles:
        from ..model.base_pose import quaternion_rpy, rpy_quaternion

        given = [f"q[{k}]" for k in range(4, 8) if f"q[{k}]" in out]
        if given:
            raise OptionError(option, f"base.rpy and {given[0]} both set the orientation; give one of them")
        start = quaternion_rpy(*(float(fmu.variables[f"q[{k}]"].start) for k in range(4, 8)))
        rpy = [angles.get(k, start[k - 1]) for k in (1, 2, 3)]
        out.update({f"q[{k}]": x for k, x in zip(range(4, 8), rpy_quaternion(*rpy))})
    return out


def check_start_values(fmu: Unpacked, values: Mapping[str, float], option: str = "start_values") -> None:
    """Start values name parameters, inputs or states (whose start is the initial state); else
    an :class:`OptionError` about ``option`` (``start_values``, or ``grid`` for a sweep's)."""
    settable = [n for n, v in fmu.variables.items()
                if v.causality in ("parameter", "input") or (v.initial == "exact" and v.variability == "continuous")]
    unknown = [n for n in values if n not in settable]
    if unknown:
        more = ", ..." if len(settable) > 12 else ""
        raise OptionError(option, f"{fmu.path} has no parameter, input or state named "
                                  f"{', '.join(unknown)} (settable: {', '.join(settable[:12])}{more})")


def read_inputs(fmu: Unpacked, path) -> np.ndarray:
    """A CSV of input signals in FMPy's format: a ``time`` column (not decreasing) and one column
    per input variable (values interpolated linearly, a repeated time makes a step); inputs
    without a column keep their start values."""
    from fmpy.util import read_csv

    try:
        signals = read_csv(str(path))
    except FileNotFoundError:
        raise FmugenError(f"{path}: no such input file") from None
    except Exception as exc:  # read_csv raises ValueError/IndexError on malformed files
        raise FmugenError(f"{path}: not a CSV of input signals ({exc})") from None
    names = signals.dtype.names
    if names[0] != "time" or len(names) < 2:
        raise FmugenError(f"{path}: the first column must be 'time', followed by input variables")
    check_names(fmu, list(names[1:]), "input_file", ("input",))
    t = signals["time"]
    if len(t) < 1 or np.any(np.diff(t) < 0) or not np.all(np.isfinite(t)):
        raise FmugenError(f"{path}: time must be finite and not decreasing")
    missing = [n for n in fmu.names("input") if n not in names]  # held at their start values
    if not missing:
        return signals
    full = np.zeros(len(t), dtype=[(n, np.float64) for n in (*names, *missing)])
    for n in names:
        full[n] = signals[n]
    for n in missing:
        full[n] = float(fmu.variables[n].start or 0.0)
    return full


def run(fmu: Unpacked, instance, run_settings: Settings, start_values: Mapping[str, float],
        record: Sequence[str], consume: Callable[[tuple[str, ...], list[tuple]], None],
        inputs: np.ndarray | None = None, progress: Callable[[float], None] | None = None) -> None:
    """Simulate one case on ``instance`` (reset first) and hand its rows to ``consume``.

    ``consume(columns, rows)`` gets the column names (``time`` first, then ``record`` in the
    FMU's order) and a batch of rows, in time order, after every step; only the variables in
    ``record`` are ever read. An error of ``consume`` (a full disk) stops the run and is raised
    as it is: it is no failure of the simulation.
    """
    from fmpy import simulate_fmu

    s = run_settings
    columns: list[tuple[str, ...]] = []
    reached = [s.start_time]
    consumer_failed: list[Exception] = []

    def step_finished(time: float, recorder) -> bool:
        reached[0] = time
        if not columns:
            columns.append(tuple(c[0] for c in recorder.cols))
        try:
            if recorder.rows:
                consume(columns[0], recorder.rows)
                recorder.rows = []
            if progress is not None:
                progress(time)
        except Exception as exc:  # returning False ends FMPy's loop and terminates the FMU
            consumer_failed.append(exc)
            return False
        return True

    tolerance = s.tolerance
    if s.interface == "me" and tolerance is None:  # CVode: the FMU's own tolerance, not FMPy's 1e-5
        rtol = fmu.variables.get("solver.rtol")
        tolerance = float(start_values.get("solver.rtol", rtol.start if rtol is not None else 1e-6))
    log = instance.fmugen_log
    log.errors.clear()
    instance.reset()
    try:
        result = simulate_fmu(fmu.folder, model_description=fmu.model_description, fmu_instance=instance,
                              fmi_type=FMI_TYPES[s.interface], start_time=s.start_time, stop_time=s.stop_time,
                              output_interval=s.step, relative_tolerance=tolerance, start_values=dict(start_values),
                              input=inputs, output=list(record), step_finished=step_finished, record_events=False)
    except Exception as exc:  # FMPy raises plain Exceptions (FMICallException) for FMI errors
        reason = log.last_error() or (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise FmugenError(f"{fmu.path}: simulation failed after t = {reached[0]:.9g} s: {reason}") from None
    if consumer_failed:
        raise consumer_failed[0]
    if len(result):
        consume(columns[0] if columns else tuple(result.dtype.names), [tuple(r) for r in result])
