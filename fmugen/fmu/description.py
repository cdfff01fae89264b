"""The descriptions of the variable table: modelDescription.xml (FMI 2 or 3), buildDescription.xml
and the runtime's config header.

Input: :class:`~fmugen.derive.Dynamics` and its variable table. Output: the text of
``modelDescription.xml`` and ``buildDescription.xml`` for importers and of
``fmugen_model_config.h`` for the C runtime, all from the same rows.
"""
from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from ..derive import Dynamics
from ..model.units import parse_unit
from ..resources import render
from .capabilities import FMI_VERSIONS, capability_attributes, symplectic_possible
from .arrays import Array
from .variables import (INTEGRATORS, LOG_CATEGORIES, QUATERNION, SOLVER_RANGES, Variable, dependencies, integrators,
                        slots)

#: The generated header that gives the runtime its model (see templates/model_config.h.j2).
CONFIG_HEADER = "fmugen_model_config.h"
#: FMI 3 requires an independent variable: ``time``, with the first value reference after the
#: table's (so every variable of the table has the same value reference in FMI 2 and FMI 3).
TIME = "time"
#: The experiment an importer is offered by default (DefaultExperiment) when the model has none.
DEFAULT_EXPERIMENT = (("startTime", "0.0"), ("stopTime", "10.0"), ("stepSize", "0.001"))


def default_experiment(dyn: Dynamics) -> list[tuple[str, str]]:
    """DefaultExperiment's attributes from the model's experiment (tolerance only where given)."""
    e = dyn.model.experiment
    pairs = [("startTime", e.start_time), ("stopTime", e.stop_time), ("tolerance", e.tolerance), ("stepSize", e.step)]
    return [(k, repr(float(v))) for k, v in pairs if v is not None]


def _number(x: float | int) -> str:
    return repr(x) if isinstance(x, int) else repr(float(x))


def time_reference(table: tuple[Variable, ...]) -> int:
    """The value reference of FMI 3's independent variable ``time``."""
    return len(table)


def config_header(dyn: Dynamics, table: tuple[Variable, ...], guid: str, derivatives: bool = True,
                  arrays: tuple[Array, ...] = ()) -> str:
    """The generated ``fmugen_model_config.h``: value references, slots and start values.

    ``derivatives`` says whether the FMU has the generated derivative functions
    (``FMUGEN_DERIVATIVES``); without them the integrators that need them are left out, and
    :func:`left_out` says why in the runtime's messages. ``arrays`` (FMI 3, ``--arrays``): the
    array variables, each a value reference, its elements' first slot and their count
    (``FMUGEN_ARRAYS``; absent without them).
    """

    def settable(v: Variable) -> str:  # the phases in which the FMI tables let v be set
        return " | ".join(["FMUGEN_SET_INIT"] * (v.start is not None)
                          + ["FMUGEN_SET_EVENT"] * (v.causality == "input" or v.variability == "tunable")
                          + ["FMUGEN_SET_CONTINUOUS"] * (v.causality == "input")) or "0"

    integrator = next(v for v in table if v.declared_type == "Integrator")
    reals = [
        dict(name=v.name, role=v.role, start_c=_number(v.start if v.start is not None else 0.0),
             settable=settable(v))
        for v in table if v.type == "Real"
    ]
    return render(
        "model_config.h.j2",
        name=dyn.name,
        guid=guid,
        n=dyn.dof,
        n_params=sum(1 for v in table if v.role == "TUNABLE"),  # the model's, then the stops'
        **_limits(dyn, table),
        n_inputs=dyn.nv + len(dyn.inputs),
        nv=dyn.nv if dyn.floating_base else None,
        quaternion=QUATERNION,
        n_contacts=len(dyn.model.contacts),
        slots=list(slots(table).items()),
        derivatives=derivatives,
        integrators=[i._asdict() for i in integrators(derivatives, symplectic_possible(dyn))],
        left_out=left_out(derivatives, symplectic_possible(dyn)),
        symplectic=derivatives and symplectic_possible(dyn),
        solver_ranges=[(key.upper(), _number(lo), _number(hi)) for key, (lo, hi) in SOLVER_RANGES.items()],
        default_integrator=INTEGRATORS[0].value,
        integrator_settable=settable(integrator),
        integrator_variable=integrator.name,
        time_variable=TIME,
        log_categories=[dict(name=n, kind=k, description=d) for n, k, d in LOG_CATEGORIES],
        variables=table,
        reals=reals,
        arrays=[dict(name=a.name, vr=a.vr, first=a.first, size=len(a.elements), settable=int(a.causality == "input"))
                for a in arrays],
    )


def _limits(dyn: Dynamics, table: tuple[Variable, ...]) -> dict:
    """The config's stops and effort clips (``fmugen_stop``, ``fmugen_clip`` records) with the
    slots of their outputs and parameters; empty for a model without either."""
    slot = {v.name: v.vr for v in table}
    coords = dyn.model.coordinates
    kq, kv = dyn.dof - len(coords), dyn.nv - len(coords)  # the joints' offsets (a floating base's)
    stops, clips = [], []
    for k, c in enumerate(coords):
        i = f"[{kq + k + 1}]"
        if c.stop:
            stops.append(dict(joint=c.name, q=kq + k, v=kv + k, lower=_number(c.limits.lower),
                              upper=_number(c.limits.upper), mode=c.stop,
                              slots=[slot.get(f"stop_{n}{i}", -1) for n in ("torque", "mode", "lower", "upper")]))
        if c.clip_effort:
            clips.append(dict(u=kv + k, effort=_number(c.limits.effort), slot=slot[f"u_applied[{kv + k + 1}]"]))
    outputs = [v.vr for v in table if v.name.startswith(("stop_", "u_applied["))]
    return dict(stops=stops, clips=clips, n_event_indicators=2 * sum(c.stop == "impact" for c in coords),
                limit_slots=(outputs[0], len(outputs)) if outputs else (0, 0),
                stop_parameters=[(n.upper(), slot.get(f"stops.{n}", -1))
                                 for n in ("restitution", "v_min", "stiffness", "damping")])


def event_indicators(table: tuple[Variable, ...]) -> list[Variable]:
    """The event indicators, in their order in fmi2GetEventIndicators / fmi3GetEventIndicators:
    each impact stop's lower, then upper."""
    return [v for v in table if v.name.startswith(("stop_lower[", "stop_upper["))]


def left_out(derivatives: bool, symplectic: bool = True) -> str:
    """What a refused ``solver.integrator`` message adds about the integrators an FMU without
    exact derivatives, or of a model that cannot have the symplectic one, leaves out (empty
    with all of them)."""
    missing = [f"{i.value} ({i.name})" for i in INTEGRATORS if i not in integrators(derivatives, symplectic)]
    if not missing:
        return ""
    if not symplectic:
        return f"; {', '.join(missing)} is not available for a floating base or with contact points"
    return (f"; {', '.join(missing)} needs the exact derivatives this FMU was built without "
            "(rebuild with --derivatives)")


def _units(table: tuple[Variable, ...], extra: tuple[str, ...] = ()) -> list[dict]:
    units = []
    for name in sorted({v.unit for v in table if v.unit} | set(extra)):
        unit = parse_unit(name)
        display = [dict(name="deg", factor=repr(180.0 / math.pi))] if name == "rad" else []
        units.append(dict(name=name, base=sorted(unit.base_unit_attributes().items()), display=display))
    return units


def float64_type(unit: str, display_unit: str | None = None) -> str:
    """The name of FMI 3's ``Float64Type`` for a unit (and the unit it is displayed in)."""
    return unit if display_unit is None else f"{unit} in {display_unit}"


def _float64_types(table: tuple[Variable, ...]) -> list[dict]:
    """FMI 3's ``Float64Type`` definitions: one per (unit, display unit) of the table and ``s``
    for :data:`TIME`.

    FMI 3 variables carry their units through these types (``declaredType``) rather than a
    ``unit`` on ``<Float64>``, as Reference-FMUs do: the schema allows both, but some importers
    (the Rust fmi crate's fmi-sim) read only the declared type.
    """
    pairs = {(v.unit, v.display_unit) for v in table if v.type == "Real" and v.unit} | {("s", None)}
    return [dict(name=float64_type(u, d), unit=u, display_unit=d)
            for u, d in sorted(pairs, key=lambda p: (p[0], p[1] or ""))]


def _attributes(v: Variable, table: tuple[Variable, ...], fmi_version: int) -> list[tuple[str, str]]:
    """The type-specific attributes of one variable, quoted, in the schema's order (FMI 3 names
    a unit through its declared type, :func:`float64_type`)."""
    attributes: list[tuple[str, str]] = []
    by_type = fmi_version == 3 and v.type == "Real" and v.unit is not None
    if v.declared_type:
        attributes.append(("declaredType", quoteattr(v.declared_type)))
    elif by_type:
        attributes.append(("declaredType", quoteattr(float64_type(v.unit, v.display_unit))))
    if v.start is not None:
        attributes.append(("start", quoteattr(_number(v.start))))
    if v.unit and not by_type:
        attributes.append(("unit", quoteattr(v.unit)))
    if v.display_unit and not by_type:
        attributes.append(("displayUnit", quoteattr(v.display_unit)))
    for key, bound in (("min", v.minimum), ("max", v.maximum)):
        if bound is not None:
            attributes.append((key, quoteattr(_number(bound))))
    if v.derivative is not None:
        # FMI 2 names the state by its 1-based index, FMI 3 by its value reference
        state = str(v.derivative) if fmi_version == 2 else str(table[v.derivative - 1].vr)
        attributes.insert(0, ("derivative", quoteattr(state)))
    return attributes


def _array_variable(a: Array) -> dict:
    """The ``<Float64>`` of an FMI 3 array, with its ``<Dimension>``."""
    attributes = []
    if a.unit is not None:
        attributes.append(("declaredType", quoteattr(float64_type(a.unit, a.display_unit))))
    if a.start is not None:
        attributes.append(("start", quoteattr(" ".join(_number(x) for x in a.start))))
    return dict(name=a.name, vr=a.vr, description=quoteattr(a.description), causality=a.causality,
                variability=a.variability, initial=None, type="Float64", attributes=attributes,
                dimensions=[len(a.elements)])


def _structure(table: tuple[Variable, ...], fmi_version: int,
               arrays: tuple[Array, ...] = ()) -> dict[str, list[dict]]:
    """ModelStructure: outputs, derivatives and initial unknowns with their dependencies, by
    1-based index (FMI 2) or by value reference (FMI 3).

    FMI 3's arrays: an output array depends on its elements (states), and whatever depends on an
    element of an input array also on the array (an importer may set either)."""
    deps = dependencies(table)
    ref = (lambda i: i) if fmi_version == 2 else (lambda i: table[i - 1].vr)
    inputs = [a for a in arrays if a.causality == "input"]

    def unknown(i: int, v: Variable, initial: bool) -> dict:
        known = deps.get(v.name)
        if known is not None and not initial:  # at run time parameters are not "knowns"
            known = [k for k in known if table[k - 1].role != "TUNABLE"]
        if known is None:
            return dict(ref=ref(i), dependencies=None)
        refs = [ref(k) for k in known]
        refs += [a.vr for a in inputs if {e.vr for e in a.elements} & set(refs)]
        return dict(ref=ref(i), dependencies=" ".join(map(str, refs)))

    rows = list(enumerate(table, start=1))
    outputs = [dict(ref=a.vr, dependencies=" ".join(str(e.vr) for e in a.elements))
               for a in arrays if a.causality == "output"]
    return dict(
        outputs=[unknown(i, v, False) for i, v in rows if v.causality == "output"] + outputs,
        derivatives=[unknown(i, v, False) for i, v in rows if v.derivative is not None],
        initial_unknowns=[
            unknown(i, v, True) for i, v in rows
            if (v.causality == "output" and v.initial in (None, "approx", "calculated")) or v.derivative is not None
        ] + outputs,
    )


def model_description(dyn: Dynamics, table: tuple[Variable, ...], guid: str, source_files: list[str],
                      fmi_version: int = 2, derivatives: bool = True, arrays: tuple[Array, ...] = ()) -> str:
    """The text of ``modelDescription.xml`` for FMI 2.0 or FMI 3.0.

    FMI 3 gets the same variables with the same names, units, descriptions and value
    references (Reals as ``Float64``), plus the independent variable :data:`TIME`. The
    capability flags come from :data:`~fmugen.fmu.capabilities.CAPABILITIES`; without
    ``derivatives`` the FMU provides no directional (or adjoint) derivatives and its
    Enumeration ``Integrator`` leaves out the integrators that need them. ``arrays`` (FMI 3
    only): array variables after ``time`` (:func:`~fmugen.fmu.arrays.array_table`).
    """
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"unknown FMI version {fmi_version!r} (expected 2 or 3)")
    if arrays and fmi_version != 3:
        raise ValueError("array variables are FMI 3 only")
    fmi3_type = {"Real": "Float64", "Enumeration": "Enumeration"}
    variables = [
        dict(name=v.name, vr=v.vr, description=quoteattr(v.description), causality=v.causality,
             variability=v.variability, initial=v.initial,
             type=v.type if fmi_version == 2 else fmi3_type[v.type],
             attributes=_attributes(v, table, fmi_version))
        for v in table
    ]
    if fmi_version == 3:
        variables.append(dict(name=TIME, vr=time_reference(table), description=quoteattr("simulation time"),
                              causality="independent", variability="continuous", initial=None,
                              type="Float64", attributes=[("declaredType", quoteattr(float64_type("s")))]))
        variables += [_array_variable(a) for a in arrays]
    return render(
        "modelDescription.xml.j2" if fmi_version == 2 else "modelDescription3.xml.j2",
        model_name=quoteattr(dyn.name),
        identifier=dyn.name,
        guid=guid,
        description=quoteattr(dyn.model.description or dyn.name),
        source_files=source_files,
        units=_units(table, ("s",) if fmi_version == 3 else ()),
        float64_types=_float64_types(table) if fmi_version == 3 else [],
        model_exchange=capability_attributes(fmi_version, "ModelExchange", derivatives),
        co_simulation=capability_attributes(fmi_version, "CoSimulation", derivatives),
        integrators=[i._asdict() for i in integrators(derivatives, symplectic_possible(dyn))],
        log_categories=[dict(name=n, description=d) for n, _, d in LOG_CATEGORIES],
        variables=variables,
        experiment=default_experiment(dyn),
        n_event_indicators=len(event_indicators(table)),
        event_indicators=[v.vr for v in event_indicators(table)],
        **_structure(table, fmi_version, arrays),
    )


def build_description(dyn: Dynamics, source_files: list[str]) -> str:
    """The text of FMI 3's ``sources/buildDescription.xml``: one C99 source file set."""
    return render("buildDescription.xml.j2", identifier=dyn.name, source_files=source_files)
