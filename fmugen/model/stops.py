"""Joint stops and effort saturation: which coordinates' limits act, and how.

Input: a :class:`~fmugen.model.Model` whose coordinates carry their limits and, where a joint
asked for one, its own stop mode (TOML ``stop``, the actuator overlay's ``stop``), plus the
``joint_stops`` and ``clip_effort`` options of :func:`fmugen.load_model`. Output: the model with
each coordinate's resolved :attr:`~fmugen.model.Coordinate.stop` (``"impact"``, ``"penalty"`` or
``None``) and its ``clip_effort`` flag, or a one-line :class:`~fmugen.errors.ModelError`.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable, Literal

from ..errors import ModelError
from .data import Limits, Model

StopMode = Literal["impact", "penalty"]
#: The stop modes: an impact (a velocity jump by the impulsive law, then resting in the stop) or a
#: penalty (a smooth spring-damper torque beyond the limit, no events).
STOP_MODES: tuple[StopMode, ...] = ("impact", "penalty")
#: What a joint's own ``stop`` key may say: a mode, or ``"none"`` (no stop although it has limits).
JOINT_STOP_VALUES = (*STOP_MODES, "none")


#: A model file's keys of a joint's limits (rad or m; effort N.m or N) and of its own stop mode.
LIMIT_KEYS = ("lower", "upper", "effort", "stop")


def joint_limits(number: Callable[[str], float], fail: Callable[[str, str], ModelError], field: str,
                 table: dict) -> dict[str, object]:
    """A TOML joint's ``limits`` and ``stop`` (:data:`LIMIT_KEYS`) where given, as
    :class:`~fmugen.model.Coordinate` keywords; ``number(key)`` reads a value, ``fail(field, reason)``
    makes the reader's error for the joint's ``field``."""
    values: dict[str, object] = {}
    bounds = {k: number(k) for k in ("lower", "upper", "effort") if k in table}
    if bounds.get("effort", 0.0) < 0:
        raise fail(f"{field}.effort", f"must be >= 0, got {bounds['effort']:g}")
    if bounds:
        values["limits"] = Limits(bounds.get("lower"), bounds.get("upper"), bounds.get("effort"))
    if "stop" in table:
        if table["stop"] not in JOINT_STOP_VALUES:
            raise fail(f"{field}.stop", f"expected one of {', '.join(JOINT_STOP_VALUES)}, got {table['stop']!r}")
        values["stop"] = table["stop"]
    return values


def joint_stops_option(value: object) -> StopMode | None:
    """The model-wide mode of ``joint_stops``: ``True`` is ``"impact"``, ``False``/``None`` none."""
    if value is None or value is False:
        return None
    if value is True:
        return "impact"
    if value in STOP_MODES:
        return value  # type: ignore[return-value]
    raise ModelError(Path("joint_stops"), "", f"expected True, False, 'impact' or 'penalty', got {value!r}")


def with_stops(model: Model, joint_stops: object = None, clip_effort: bool = False) -> Model:
    """``model`` with its stops resolved: a joint's own ``stop`` wins, else ``joint_stops``
    gives every joint with a position interval a stop of that mode.

    Raises
    ------
    ModelError
        A joint that asks for a stop has no limits (a continuous joint) or ``lower >= upper``;
        ``joint_stops`` is given but no joint has limits; ``clip_effort`` but no joint has an effort.
    """
    default = joint_stops_option(joint_stops)
    source = Path(str(model.source))
    coords = []
    for c in model.coordinates:
        asked = c.stop
        mode = default if asked is None else (None if asked == "none" else asked)
        limits = c.limits
        lower, upper = (None, None) if limits is None else (limits.lower, limits.upper)
        if mode is not None and lower is None and upper is None:
            if asked is not None:
                raise ModelError(source, f"{c.name}.stop", "a stop needs position limits (lower and upper): "
                                 f"joint {c.name} has none (a continuous joint)")
            mode = None  # a joint without limits under the model-wide option: no stop
        elif mode is not None:
            if lower is None or upper is None:
                raise ModelError(source, f"{c.name}.limit", f"a stop needs both lower and upper, joint {c.name} "
                                 f"has only {'lower' if upper is None else 'upper'}")
            if not lower < upper:
                raise ModelError(source, f"{c.name}.limit", f"lower ({lower:g}) must be below upper ({upper:g}) "
                                 "for a stop")
            if not lower <= c.start <= upper:
                raise ModelError(source, f"{c.name}.start",
                                 f"start {c.start:g} is outside the stop's limits [{lower:g}, {upper:g}] (give the joint "
                                 "a start inside: TOML start, the actuator overlay's start)")
        clip = clip_effort and c.limits is not None and bool(c.limits.effort)
        coords.append(dataclasses.replace(c, stop=mode, clip_effort=clip))
    if default is not None and not any(c.stop for c in coords):
        raise ModelError(source, "joint_stops", "no joint has position limits (lower and upper) to stop at, or each "
                                                 "says stop = \"none\"")
    if clip_effort and not any(c.clip_effort for c in coords):
        raise ModelError(source, "clip_effort", "no joint has an effort limit to clip at")
    return dataclasses.replace(model, coordinates=tuple(coords))
