"""Stage 1, model: read a robot model file into the data every later stage reads.

Input: a ``.toml`` model file or a ``.urdf`` robot, and reader options. Output: a validated
:class:`Model` (parameters, coordinates, a kinematic tree or a free Lagrangian), or a
:class:`~fmugen.errors.ModelError` naming the file, the field and the reason.
"""
from __future__ import annotations

import warnings
from pathlib import Path

from ..errors import FmugenWarning, ModelError
from ..resources import resolve_model
from .data import (
    Body,
    Contact,
    Coordinate,
    Drive,
    Experiment,
    ExternalForce,
    Frame,
    FloatingBase,
    JointType,
    Lagrangian,
    Limits,
    Link,
    Model,
    NamedFrame,
    Parameter,
    acceleration_symbols,
    coordinate_symbols,
)
from .names import RESERVED_NAMES, is_reserved

__all__ = [
    "Body", "Contact", "Coordinate", "Drive", "Experiment", "ExternalForce", "FloatingBase", "Frame", "JointType", "Lagrangian",
    "Limits", "Link", "Model", "NamedFrame", "Parameter", "RESERVED_NAMES", "acceleration_symbols",
    "coordinate_symbols",
    "is_reserved", "load_model", "with_parameter_values",
]


def with_parameter_values(model: Model, overlay: str | Path) -> Model:
    """``model`` with the values of a parameter overlay (a ``[parameters]`` table of name =
    number, what ``fmugen identify`` writes); a name the model has no parameter of is an error."""
    import dataclasses

    from .overrides import read_parameter_values

    values = read_parameter_values(Path(overlay))
    unknown = sorted(set(values) - {p.name for p in model.parameters})
    if unknown:
        raise ModelError(Path(str(model.source)), "parameters", f"the model has no parameters {unknown}")
    params = tuple(dataclasses.replace(p, value=values.get(p.name, p.value)) for p in model.parameters)
    return dataclasses.replace(model, parameters=params)


def load_model(path: str | Path, **options: object) -> Model:
    """Read a robot model file.

    Parameters
    ----------
    path
        A ``.toml`` model file (see docs/model-files.md) or a ``.urdf`` robot, or the
        name of a bundled model (``"double_pendulum"``, see ``fmugen models``).
    **options
        Reader options. The TOML reader takes none; the URDF reader takes ``lock``, ``root``,
        ``tip``, ``friction``, ``gravity``, ``actuators`` and ``strict_inertia`` (see
        :func:`fmugen.model.urdf.read_urdf_model`). Any model also takes ``parameters``: a TOML
        file of ``[parameters]`` name = number that replaces those parameters' default values
        (what ``fmugen identify`` writes), ``joint_stops`` (``True`` or ``"impact"``,
        ``"penalty"``: the position limits become stops, see :mod:`fmugen.model.stops`) and
        ``clip_effort`` (the generalized forces limited to the joints' effort limits).

    Returns
    -------
    Model
        The validated model. What the reader accepted but found odd is in
        :attr:`Model.warnings`, and each line is also issued as a
        :class:`~fmugen.errors.FmugenWarning`.

    Raises
    ------
    ModelError
        If the file is invalid; the message names the file, the field and the reason.
    """
    from .stops import with_stops

    joint_stops, clip_effort = options.pop("joint_stops", None), bool(options.pop("clip_effort", False))
    return with_stops(_read_model(path, **options), joint_stops, clip_effort)


def _read_model(path: str | Path, **options: object) -> Model:
    """:func:`load_model` before its stops are resolved."""
    if options.get("parameters") is not None:
        overlay = Path(options.pop("parameters"))  # type: ignore[arg-type]
        return with_parameter_values(_read_model(path, **options), overlay)
    options.pop("parameters", None)
    path = resolve_model(path)
    suffix = path.suffix.lower()
    if suffix == ".toml":
        from .toml import read_toml_model

        if "floating_base" in options:
            raise ModelError(path, "floating_base", "a TOML model says it in the file: floating_base = true in "
                                                    "[model] and a [base] table with the base's body")
        if options:
            raise ModelError(path, "", f"unknown option(s) for a TOML model: {sorted(options)}")
        return read_toml_model(path)
    if suffix == ".urdf":
        from .urdf import URDF_OPTIONS, read_urdf_model

        unknown = sorted(set(options) - set(URDF_OPTIONS))
        if unknown:
            raise ModelError(
                path, "", f"unknown option(s) for a URDF model: {unknown} (known: {', '.join(URDF_OPTIONS)})"
            )
        model = read_urdf_model(path, **options)  # type: ignore[arg-type]
        for line in model.warnings:
            warnings.warn(line, FmugenWarning, stacklevel=2)
        return model
    if not suffix and not path.exists():
        from ..resources import bundled_models

        raise ModelError(path, "", f"no such file, and no bundled model of that name "
                                   f"(bundled: {', '.join(bundled_models())})")
    raise ModelError(path, "", f"unknown model file type {suffix!r} (expected .toml or .urdf)")
