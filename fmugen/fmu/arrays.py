"""FMI 3 array variables (``fmugen build --arrays``): q, qd and u as arrays over their scalars.

Input: the variable table (:func:`~fmugen.fmu.variables.variable_table`). Output: a tuple of
:class:`Array`, with value references after the table's and ``time``'s.
"""
from __future__ import annotations

from dataclasses import dataclass

from .variables import Causality, Variability, Variable

#: The FMI 3 arrays of ``fmugen build --arrays``: each the table's scalars ``name[1..]``.
ARRAYS = ("q", "qd", "u")


@dataclass(frozen=True)
class Array:
    """An FMI 3 array variable (``fmugen build --arrays``) over the table's scalars ``name[k]``.

    FMI 3 gives every variable a value reference of its own, so the array is no alias of its
    elements: it has its own, after :data:`~fmugen.fmu.description.TIME`'s, and shares their slots
    (the runtime reads and writes slot ``first + k`` for its element ``k``, so the array and its
    scalars always hold the same values).

    Attributes
    ----------
    name, vr
        FMI name and value reference.
    elements
        Its scalars, in order: ``elements[k].vr`` is the slot of element ``k``.
    causality, variability, start
        As the elements' (``start``: theirs, row by row, or ``None`` for calculated outputs).
    unit, display_unit
        The elements' common unit, or ``None`` where they differ (revolute and prismatic joints, a
        floating base's position and quaternion).
    description
        One line for the FMU.
    """

    name: str
    vr: int
    elements: tuple[Variable, ...]
    causality: Causality
    variability: Variability
    start: tuple[float, ...] | None
    unit: str | None
    display_unit: str | None
    description: str

    @property
    def first(self) -> int:
        """The slot of element 1 (the elements' slots are consecutive)."""
        return self.elements[0].vr


def array_table(table: tuple[Variable, ...]) -> tuple[Array, ...]:
    """The arrays :data:`ARRAYS` over a variable table, with value references after the table's
    and time's (``len(table) + 1`` on): q and qd calculated outputs (a floating base's q has its
    NQ entries, qd its NV), u an input that writes the slots of ``u[k]``."""
    arrays = []
    for name in ARRAYS:
        elements = tuple(v for v in table if v.name.startswith(name + "["))
        units = {(v.unit, v.display_unit) for v in elements}
        unit, display = units.pop() if len(units) == 1 else (None, None)
        what = {"q": "positions", "qd": "velocities", "u": "generalized forces"}[name]
        inputs = elements[0].causality == "input"
        arrays.append(Array(
            name, len(table) + 1 + len(arrays), elements, elements[0].causality, elements[0].variability,
            tuple(float(v.start) for v in elements) if inputs else None, unit, display,
            f"the {what} {name}[1..{len(elements)}] as one array (the same values as those scalars"
            + ("; a set writes them, the last write wins)" if inputs else ")")))
    return tuple(arrays)
