"""Units that mean something: a field that needs a mass, a length, an inertia (or an angle, an
acceleration, a viscous friction, an energy, a generalized force) refuses parameters whose
declared units say otherwise.

Input: the tables of a TOML model file (already read and checked by :mod:`fmugen.model.toml`)
and its declared parameters. Output: nothing, or a :class:`~fmugen.errors.ModelError` naming the
field, the parameters and both units.

An expression's dimension follows from its parameters' units: products add exponents, powers
scale them, the terms of a sum must agree and function arguments must be dimensionless. Plain
numbers (and ``pi``) take the unit the field needs. Angles count as dimensionless (``rad`` is
dropped), so ``N.m.s/rad`` is a torque per angular velocity. fmugen never converts units, so
a unit with a factor (``g``, ``mm``, ``deg``) is refused where SI is needed. In a Lagrangian a
revolute coordinate is in ``rad`` and its velocity ``<name>_dot`` in ``rad/s``, a prismatic one in
``m`` and ``m/s``; the kinetic and potential energies must come out in ``J``, the force on a
revolute coordinate in ``N.m``, on a prismatic one in ``N``.
"""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import sympy as sp

from ..errors import ModelError
from . import expressions
from .data import Parameter
from .units import BASE_UNITS, parse_unit

#: The SI base units an exponent tuple refers to (rad dropped: angles are dimensionless here).
_BASES = tuple(b for b in BASE_UNITS if b != "rad")
_RAD = BASE_UNITS.index("rad")

Dimension = tuple[tuple[Fraction, ...], float]  # (exponents of _BASES, factor to SI)
_ONE: Dimension = (tuple(Fraction(0) for _ in _BASES), 1.0)


def _of_unit(text: str) -> Dimension:
    unit = parse_unit(text)
    exps = tuple(Fraction(e) for i, e in enumerate(unit.exponents) if i != _RAD)
    return exps, unit.factor


#: What each checked kind of field needs: (name of the quantity, SI unit).
NEEDS = {
    "mass": ("a mass", "kg"),
    "length": ("a length", "m"),
    "inertia": ("an inertia", "kg.m2"),
    "angle": ("an angle", "rad"),
    "acceleration": ("an acceleration", "m/s2"),
    "angular_velocity": ("an angular velocity", "rad/s"),
    "velocity": ("a velocity", "m/s"),
    "rotary_damping": ("a viscous friction", "N.m.s/rad"),
    "linear_damping": ("a viscous friction", "N.s/m"),
    "energy": ("an energy", "J"),
    "torque": ("a torque", "N.m"),
    "force": ("a force", "N"),
}
#: The units of a Lagrangian's coordinate and of its velocity, by the coordinate's type.
COORDINATE_UNITS = {"revolute": ("rad", "rad/s"), "prismatic": ("m", "m/s")}


def unit_text(dim: Dimension) -> str:
    """A dimension as a unit string in SI base units, e.g. ``kg.m2/s2``."""
    exps, factor = dim
    def part(sign: int) -> str:
        items = [f"{b}{'' if abs(e) == 1 else abs(e)}" for b, e in zip(_BASES, exps) if e * sign > 0]
        return ".".join(items)
    num, den = part(1) or "1", part(-1)
    text = num + (f"/{den}" if den else "")
    return text if factor == 1.0 else f"{factor:g} {text}"


class _Mismatch(Exception):
    """Terms of different dimensions, or a dimensioned function argument."""


def dimension(expr: sp.Expr, units: dict[sp.Symbol, Dimension]) -> Dimension | None:
    """The dimension of ``expr`` (``None``: a plain number, which fits any unit)."""
    if expr.is_Symbol:
        return units.get(expr)
    if expr.is_number:
        return None
    if expr.is_Mul:
        found = [d for d in (dimension(a, units) for a in expr.args) if d is not None]
        if not found:
            return None
        exps = tuple(sum(col, Fraction(0)) for col in zip(*(d[0] for d in found)))
        factor = 1.0
        for d in found:
            factor *= d[1]
        return exps, factor
    if expr.is_Pow:
        base, power = dimension(expr.base, units), expr.exp
        if base is None:
            if dimension(power, units) not in (None, _ONE):
                raise _Mismatch(f"the exponent {power} is not dimensionless")
            return None
        if not power.is_Rational:
            raise _Mismatch(f"{expr.base} has a unit and its exponent {power} is not a number")
        p = Fraction(int(power.p), int(power.q))
        return tuple(e * p for e in base[0]), base[1] ** float(p)
    if expr.is_Add:
        found = {d for d in (dimension(a, units) for a in expr.args) if d is not None}
        if len(found) > 1:
            raise _Mismatch("it adds terms in " + " and ".join(sorted(unit_text(d) for d in found)))
        return found.pop() if found else None
    if isinstance(expr, sp.Abs):
        return dimension(expr.args[0], units)
    if isinstance(expr, sp.atan2):
        found = {d for d in (dimension(a, units) for a in expr.args) if d is not None}
        if len(found) > 1:
            raise _Mismatch("atan2 of arguments in " + " and ".join(sorted(unit_text(d) for d in found)))
        return _ONE
    if isinstance(expr, sp.Function):
        for arg in expr.args:
            d = dimension(arg, units)
            if d is not None and d != _ONE:
                raise _Mismatch(f"{expr.func.__name__}() of {arg}, which is in {unit_text(d)}")
        return _ONE
    raise _Mismatch(f"cannot tell the unit of {expr}")  # pragma: no cover - the parser allows no more


def check_field(source: str | Path, field: str, expr: sp.Expr, need: str,
                declared: dict[sp.Symbol, tuple[str, str, str]]) -> None:
    """Refuse ``expr`` in a field that needs the quantity ``need`` (a key of :data:`NEEDS`);
    ``declared`` gives each symbol's name, unit and kind (``parameter``; ``coordinate`` or
    ``velocity`` in a Lagrangian)."""
    quantity, si = NEEDS[need]
    units = {s: _of_unit(unit) for s, (_, unit, _) in declared.items()}
    used = sorted((d for s, d in declared.items() if s in expr.free_symbols), key=lambda d: d[0])
    listed = ", ".join(f"{name} in {unit!r}" for name, unit, _ in used)
    want = _of_unit(si)
    # a derived unit with its base form ('J' (kg.m2/s2)); those with rad read better as written
    needed = f"{si!r}" if "rad" in si or unit_text(want) == si else f"{si!r} ({unit_text(want)})"
    try:
        dim = dimension(expr, units)
    except _Mismatch as exc:
        raise ModelError(source, field, f"{quantity} ({si}) cannot be {expr}: {exc} ({listed})") from None
    if dim is None:
        return
    if dim[0] != want[0]:
        if len(used) == 1 and expr == sp.Symbol(used[0][0]):
            name, unit, kind = used[0]
            verb = "is declared in" if kind == "parameter" else "is in"
            reason = f"{kind} {name} {verb} {unit!r}, but {quantity} needs {needed}"
        else:
            reason = f"{expr} is in {unit_text(dim)!r} ({listed}), but {quantity} needs {needed}"
        raise ModelError(source, field, reason)
    if abs(dim[1] - 1.0) > 1e-12:
        raise ModelError(source, field, f"{expr} is in {unit_text(dim)} ({listed}): fmugen does not "
                                        f"convert units, declare {quantity} in {si!r}")


def _body_fields(f: str, table: dict) -> list[tuple[str, object, str]]:
    """The mass, centre of mass and inertia fields of a link's or the floating base's table."""
    out: list[tuple[str, object, str]] = [(f"{f}.mass", table["mass"], "mass")]
    out += [(f"{f}.com[{j}]", v, "length") for j, v in enumerate(table.get("com", []))]
    spec = table["inertia"]
    if isinstance(spec, dict) and "shape" in spec:
        for key, value in spec.items():
            if key == "size":
                out += [(f"{f}.inertia.size[{j}]", v, "length") for j, v in enumerate(value)]
            elif key not in ("shape", "axis"):
                out.append((f"{f}.inertia.{key}", value, "length"))
    elif isinstance(spec, dict):
        out += [(f"{f}.inertia.{k}", v, "inertia") for k, v in spec.items()]
    else:
        out += [(f"{f}.inertia[{r}][{c}]", v, "inertia") for r, row in enumerate(spec) for c, v in enumerate(row)]
    return out


def _fields(data: dict) -> list[tuple[str, object, str]]:
    """(field, raw value, kind) of every checked field of a model file."""
    out: list[tuple[str, object, str]] = []
    gravity = data.get("model", {}).get("gravity")
    if isinstance(gravity, list):
        out += [(f"model.gravity[{i}]", v, "acceleration") for i, v in enumerate(gravity)]
    for i, link in enumerate(data.get("links", [])):
        f = f"links[{i}]"
        revolute = link.get("joint") == "revolute"
        out += [(f"{f}.{k}", link[k], "length") for k in ("a", "d") if k in link]
        out += [(f"{f}.{k}", link[k], "angle") for k in ("alpha", "theta") if k in link]
        out += _body_fields(f, link)
        if "inertia" in link.get("motor", {}):
            out.append((f"{f}.motor.inertia", link["motor"]["inertia"], "inertia"))
        friction = link.get("friction", {})
        if "viscous" in friction:
            kind = "rotary_damping" if revolute else "linear_damping"
            out.append((f"{f}.friction.viscous", friction["viscous"], kind))
        if "motor_viscous" in friction:
            out.append((f"{f}.friction.motor_viscous", friction["motor_viscous"], "rotary_damping"))
        if "start" in link:
            out.append((f"{f}.start", link["start"], "angle" if revolute else "length"))
        if "start_velocity" in link:
            out.append((f"{f}.start_velocity", link["start_velocity"], "angular_velocity" if revolute else "velocity"))
    if isinstance(data.get("base"), dict):
        out += _body_fields("base", data["base"])
    for table in ("forces", "contacts"):
        for name, spec in data.get(table, {}).items():
            out += [(f"{table}.{name}.point[{j}]", v, "length") for j, v in enumerate(spec.get("point", []))]
    lagrangian = data.get("lagrangian", {})
    for i, c in enumerate(lagrangian.get("coordinates", [])):
        f = f"lagrangian.coordinates[{i}]"
        revolute = c.get("type") == "revolute"
        if "start" in c:
            out.append((f"{f}.start", c["start"], "angle" if revolute else "length"))
        if "start_velocity" in c:
            out.append((f"{f}.start_velocity", c["start_velocity"], "angular_velocity" if revolute else "velocity"))
    out += [(f"lagrangian.{k}", lagrangian[k], "energy") for k in ("kinetic", "potential") if k in lagrangian]
    types = {c["name"]: c["type"] for c in lagrangian.get("coordinates", [])}
    out += [(f"lagrangian.forces.{name}", raw, "torque" if types[name] == "revolute" else "force")
            for name, raw in lagrangian.get("forces", {}).items()]
    return out


def check_dimensions(source: str | Path, data: dict, parameters: tuple[Parameter, ...]) -> None:
    """Check the dimension of every field of a read model file that needs one (see the module)."""
    declared = {p.symbol: (p.name, p.unit, "parameter") for p in parameters}
    for c in data.get("lagrangian", {}).get("coordinates", []):
        for name, unit, kind in zip((c["name"], c["name"] + "_dot"), COORDINATE_UNITS[c["type"]],
                                    ("coordinate", "velocity")):
            declared[sp.Symbol(name)] = (name, unit, kind)
    names = {name: symbol for symbol, (name, _, _) in declared.items()}
    for field, raw, need in _fields(data):
        if isinstance(raw, str):
            check_field(source, field, expressions.parse(source, field, raw, names), need, declared)
