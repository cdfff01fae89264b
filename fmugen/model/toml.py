"""The TOML model reader: declared parameters, a DH chain (bolted down or on a floating base) or a free Lagrangian.

Input: a path to a ``.toml`` model file. Output: a validated :class:`~fmugen.model.Model`, or a
:class:`~fmugen.errors.ModelError` naming the file, the field and the reason.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import sympy as sp

from . import expressions, inertia, stops
from ..errors import ModelError
from .bounds import finite_number, finite_value
from .base_pose import BASE_KEYS, read_base_table, start_state
from .data import (Body, Coordinate, Drive, ExternalForce, FloatingBase, Lagrangian, Link, Model, Parameter,
                   coordinate_symbols)
from .dh import dh_frames
from .dimensions import check_dimensions
from .experiment import START_KEYS, read_experiment
from .names import c_stem, is_identifier, is_reserved
from .toml_contacts import toml_contacts
from .units import parse_unit

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

_MODEL_KEYS = {"name", "description", "gravity", "dh_convention", "reference", "floating_base"}
#: Keys of the ``[base]`` table of a floating base: its body (as a link's) and its start state.
_BASE_BODY_KEYS = {"name", "mass", "com", "inertia", "inertia_about", "inertia_check", "description"}
_PARAMETER_KEYS = {"value", "unit", "description"}
_LINK_KEYS = {
    "name", "joint", "a", "alpha", "d", "theta", "mass", "com", "inertia", "inertia_about",
    "motor", "friction", "description", "inertia_check", *START_KEYS, *stops.LIMIT_KEYS,
}
_MOTOR_KEYS = {"inertia", "gear_ratio"}
_FRICTION_KEYS = {"viscous", "motor_viscous"}
_TENSOR_KEYS = {"xx", "yy", "zz", "xy", "xz", "yz"}
_LAGRANGIAN_KEYS = {"coordinates", "kinetic", "potential", "forces"}
_COORDINATE_KEYS = {"name", "type", "description", *START_KEYS, *stops.LIMIT_KEYS}
#: Parameter names whose C value-reference name would be that of a built-in FMU variable.
_BUILTIN_C_NAME = re.compile(r"^(?:(?:q|qd|qdd|u)_\d+|solver_.*)$")


def _comment_safe(text: str) -> bool:
    """Whether ``text`` can go into a C block comment (descriptions do)."""
    return "*/" not in text


class _Reader:
    """Reads one file; holds its path and the symbols declared so far."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.names: dict[str, sp.Symbol] = {}
        self.defaults: dict[sp.Symbol, float] = {}

    def fail(self, field: str, reason: str) -> ModelError:
        return ModelError(self.path, field, reason)

    def check_keys(self, field: str, table: object, allowed: set[str], required: set[str] = set()) -> dict:
        if not isinstance(table, dict):
            raise self.fail(field, f"expected a table, got {type(table).__name__}")
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise self.fail(
                f"{field}.{unknown[0]}" if field else unknown[0],
                f"unknown key (allowed: {', '.join(sorted(allowed))})",
            )
        for key in sorted(required):
            if key not in table:
                raise self.fail(f"{field}.{key}" if field else key, "missing required key")
        return table

    def expr(self, field: str, value: object, names: dict[str, sp.Symbol] | None = None) -> sp.Expr:
        """An expression, finite and real at the parameter defaults if it uses parameters only."""
        return expressions.parse(self.path, field, value, self.names if names is None else names, self.defaults)

    def number(self, field: str, value: sp.Expr, what: str = "") -> float:
        """Value of an expression in parameters at the parameter defaults."""
        result = finite_value(self.path, field, value, self.defaults, what)
        assert result is not None, f"{field} depends on more than the parameters"
        return result

    def at_defaults(self, value: sp.Expr) -> str:
        """`` with the default parameter values`` if ``value`` depends on parameters, else ``""``."""
        return " with the default parameter values" if value.free_symbols else ""

    def starts(self, field: str, table: dict) -> dict[str, object]:
        """``start``, ``start_velocity`` (at the parameter defaults), ``limits`` and ``stop`` (model/stops.py)."""
        number = lambda k: self.number(f"{field}.{k}", self.expr(f"{field}.{k}", table[k]))  # noqa: E731
        return {**{k: number(k) for k in START_KEYS if k in table}, **stops.joint_limits(number, self.fail, field, table)}

    def vector(self, field: str, value: object) -> sp.Matrix:
        if not isinstance(value, list) or len(value) != 3:
            raise self.fail(field, "expected a list of 3 numbers or expressions")
        return sp.Matrix([self.expr(f"{field}[{i}]", v) for i, v in enumerate(value)])

    # -- sections ---------------------------------------------------------------------------
    def parameters(self, table: object) -> tuple[Parameter, ...]:
        if not isinstance(table, dict):
            raise self.fail("parameters", "expected a table of parameter declarations")
        result = []
        c_names: dict[str, str] = {}
        for name, decl in table.items():
            field = f"parameters.{name}"
            expressions.check_name(self.path, field, name, set())
            if is_reserved(name):
                raise self.fail(field, f"{name!r} is reserved for the generated code's variables")
            stem = c_stem(name)
            if is_reserved(stem) or _BUILTIN_C_NAME.match(stem):
                raise self.fail(
                    field, f"{name!r} is reserved: its C name FMUGEN_VR_{stem} is a built-in FMU variable's"
                )
            if stem.upper() in c_names:
                raise self.fail(
                    field,
                    f"{name!r} clashes with parameter {c_names[stem.upper()]!r} in the generated C "
                    "(names may not differ only in case or in underscores)",
                )
            c_names[stem.upper()] = name
            decl = self.check_keys(field, decl, _PARAMETER_KEYS, {"value", "unit", "description"})
            value = finite_number(self.path, f"{field}.value", decl["value"])
            unit = decl["unit"]
            if not isinstance(unit, str):
                raise self.fail(f"{field}.unit", "expected a unit string such as \"kg.m2\"")
            try:
                parse_unit(unit)
            except ValueError as exc:
                raise self.fail(f"{field}.unit", str(exc)) from None
            description = decl["description"]
            if not isinstance(description, str) or not description.strip():
                raise self.fail(f"{field}.description", "expected a non-empty string")
            if not _comment_safe(description):
                raise self.fail(f"{field}.description", "may not contain '*/' (it goes into C comments)")
            param = Parameter(name, float(value), unit, description.strip())
            result.append(param)
            self.names[name] = param.symbol
            self.defaults[param.symbol] = param.value
        return tuple(result)

    def inertia_of(self, field: str, link: dict, mass: sp.Expr) -> tuple[sp.Matrix, bool]:
        """The inertia about the CoM and whether an ideal rod (one zero moment) is allowed."""
        spec = link.get("inertia")
        about = link.get("inertia_about", "com")
        if about not in ("com", "origin"):
            raise self.fail(f"{field}.inertia_about", f"{about!r} is not 'com' or 'origin'")
        if spec is None:
            raise self.fail(f"{field}.inertia", "missing required key")
        if isinstance(spec, dict) and "shape" in spec:
            shape = spec["shape"]
            if not isinstance(shape, str) or shape not in inertia.SHAPES:
                raise self.fail(
                    f"{field}.inertia.shape",
                    f"unknown shape {shape!r} (known: {', '.join(sorted(inertia.SHAPES))})",
                )
            if "inertia_about" in link:
                raise self.fail(f"{field}.inertia_about", "a primitive is always about its centre")
            dims_keys = set(inertia.SHAPES[shape])
            axis_ok = shape in ("cylinder", "hollow_cylinder", "rod")
            allowed = {"shape"} | dims_keys | ({"axis"} if axis_ok else set())
            self.check_keys(f"{field}.inertia", spec, allowed, dims_keys)
            axis = spec.get("axis", "z")
            if not isinstance(axis, str) or axis not in inertia.AXES:
                raise self.fail(f"{field}.inertia.axis", f"{axis!r} is not x, y or z")
            dims: dict[str, object] = {}
            for key in sorted(dims_keys):
                if key == "size":
                    dims[key] = list(self.vector(f"{field}.inertia.size", spec[key]))
                    values = [self.number(f"{field}.inertia.size", v) for v in dims[key]]
                else:
                    dims[key] = self.expr(f"{field}.inertia.{key}", spec[key])
                    values = [self.number(f"{field}.inertia.{key}", dims[key])]
                if min(values) <= 0 and key != "inner_radius":
                    raise self.fail(f"{field}.inertia.{key}", "dimensions must be positive")
            if shape == "hollow_cylinder":
                a = self.number(field, dims["outer_radius"])
                b = self.number(field, dims["inner_radius"])
                if not 0 <= b < a:
                    raise self.fail(f"{field}.inertia.inner_radius", "must be in [0, outer_radius)")
            return inertia.primitive_inertia(shape, mass, dims, axis), shape == "rod"
        if isinstance(spec, dict):
            self.check_keys(f"{field}.inertia", spec, _TENSOR_KEYS, {"xx", "yy", "zz"})
            e = {k: self.expr(f"{field}.inertia.{k}", spec.get(k, 0)) for k in sorted(_TENSOR_KEYS)}
            tensor = sp.Matrix(
                [[e["xx"], e["xy"], e["xz"]], [e["xy"], e["yy"], e["yz"]], [e["xz"], e["yz"], e["zz"]]]
            )
        elif isinstance(spec, list) and len(spec) == 3 and all(isinstance(r, list) and len(r) == 3 for r in spec):
            tensor = sp.Matrix(
                [[self.expr(f"{field}.inertia[{i}][{j}]", spec[i][j]) for j in range(3)] for i in range(3)]
            )
            if any(sp.expand(tensor[i, j] - tensor[j, i]) != 0 for i in range(3) for j in range(i)):
                raise self.fail(f"{field}.inertia", "inertia is not symmetric")
        else:
            raise self.fail(
                f"{field}.inertia",
                "expected a 3x3 list, a table {xx, yy, zz, xy, xz, yz} or a primitive {shape = ...}",
            )
        if about == "origin":
            # I_o = I_c + m (r'r E - r r'), so I_c = I_o - Steiner term
            com = self.vector(f"{field}.com", link.get("com", [0, 0, 0]))
            tensor = tensor - inertia.steiner(mass, com)
        return tensor, False

    def body(self, field: str, table: dict) -> Body:
        """A body from ``mass``, ``com``, ``inertia`` (and ``inertia_about``, ``inertia_check``) of a
        link's or the floating base's table, checked at the parameter defaults."""
        mass = self.expr(f"{field}.mass", table["mass"])
        mass_value = self.number(f"{field}.mass", mass)
        if mass_value <= 0:
            raise self.fail(
                f"{field}.mass", f"mass must be positive, got {mass_value:g}" + self.at_defaults(mass)
            )
        com = self.vector(f"{field}.com", table.get("com", [0, 0, 0]))
        tensor, allow_rod = self.inertia_of(field, table, mass)
        # xreplace of the tensor's own symbols: subs against every parameter of a long chain
        # was most of the load time (bench/RESULTS.md, "Inertia checks at load time")
        values = {s: self.defaults[s] for s in tensor.free_symbols if s in self.defaults}
        numeric = np.array(tensor.xreplace(values).evalf(), dtype=float)
        check = table.get("inertia_check", "physical")
        if check not in ("physical", "definite"):
            raise self.fail(f"{field}.inertia_check", f"{check!r} is not 'physical' or 'definite'")
        problem = inertia.inertia_problem(
            numeric, allow_singular_axis=allow_rod, triangle=check == "physical"
        )
        if problem:
            raise self.fail(f"{field}.inertia", problem + " with the default parameter values")
        body = Body.from_com(mass, com, tensor)
        for value in [*body.first_moment, *body.inertia]:  # m c and I_c + m (c'c E - c c')
            self.number(f"{field}.com", value, "with this centre of mass, the inertia about the link origin")
        return body

    def link(self, index: int, table: object, convention: str) -> tuple[Link, Drive]:
        field = f"links[{index}]"
        link = self.check_keys(field, table, _LINK_KEYS, {"joint", "mass", "inertia"})
        name = link.get("name", f"joint{index + 1}")
        if not is_identifier(name):
            raise self.fail(f"{field}.name", f"{name!r} is not a valid name")
        joint = link["joint"]
        if joint not in ("revolute", "prismatic"):
            raise self.fail(f"{field}.joint", f"unknown joint type {joint!r} (expected revolute or prismatic)")
        a, alpha, d, theta = (self.expr(f"{field}.{k}", link.get(k, 0)) for k in ("a", "alpha", "d", "theta"))
        body = self.body(field, link)
        motor = self.check_keys(f"{field}.motor", link.get("motor", {}), _MOTOR_KEYS)
        friction = self.check_keys(f"{field}.friction", link.get("friction", {}), _FRICTION_KEYS)
        extras = {
            "motor_inertia": self.expr(f"{field}.motor.inertia", motor.get("inertia", 0)),
            "gear_ratio": self.expr(f"{field}.motor.gear_ratio", motor.get("gear_ratio", 1)),
            "viscous": self.expr(f"{field}.friction.viscous", friction.get("viscous", 0)),
            "motor_viscous": self.expr(f"{field}.friction.motor_viscous", friction.get("motor_viscous", 0)),
        }
        for key, where in (("motor_inertia", "motor.inertia"), ("viscous", "friction.viscous"),
                           ("motor_viscous", "friction.motor_viscous")):
            value = self.number(f"{field}.{where}", extras[key])
            if value < 0:
                raise self.fail(
                    f"{field}.{where}", f"must not be negative, got {value:g}" + self.at_defaults(extras[key])
                )
        n = extras["gear_ratio"]
        for value, what in ((n**2, "the gear ratio squared"), (n**2 * extras["motor_inertia"], "n**2 Im"),
                            (n**2 * extras["motor_viscous"], "n**2 times the motor friction")):
            self.number(f"{field}.motor.gear_ratio", value, what)
        z = sp.Matrix([0, 0, 1])
        origin, offset = dh_frames(convention, joint, a, alpha, d, theta)
        return Link(name, joint, index - 1, origin, z, offset, body, index), Drive(**extras)

    def floating_base(self, table: object) -> FloatingBase:
        """``[base]``: the floating base's body (mass, com, inertia as a link's, in the base frame,
        where the first DH joint sits) and its start state (as an overlay's ``[base]``)."""
        spec = self.check_keys("base", table, _BASE_BODY_KEYS | set(BASE_KEYS), {"mass", "inertia"})
        name = spec.get("name", "base")
        if not isinstance(name, str) or not is_identifier(name):
            raise self.fail("base.name", f"{name!r} is not a valid name")
        body = self.body("base", spec)
        start = read_base_table(self.path, "base", {k: v for k, v in spec.items() if k in BASE_KEYS})
        return FloatingBase(name, body, *start_state(start))

    def forces(self, table: object, link_names: list[str]) -> tuple[ExternalForce, ...]:
        """``[forces.<name>]``: points of links where an external force (and moment) acts."""
        if not isinstance(table, dict):
            raise self.fail("forces", "expected tables [forces.<name>]")
        result = []
        for name, spec in table.items():
            field = f"forces.{name}"
            expressions.check_name(self.path, field, name, set())
            spec = self.check_keys(field, spec, {"link", "point", "moment", "description"}, {"link"})
            if spec["link"] not in link_names:
                raise self.fail(f"{field}.link", f"no link named {spec['link']!r} (links: {', '.join(link_names)})")
            moment = spec.get("moment", False)
            if not isinstance(moment, bool):
                raise self.fail(f"{field}.moment", "expected true or false")
            point = self.vector(f"{field}.point", spec.get("point", [0, 0, 0]))
            result.append(ExternalForce(name, link_names.index(spec["link"]), point, moment))
        return tuple(result)

    def lagrangian(self, table: object) -> tuple[tuple[Coordinate, ...], Lagrangian]:
        lag = self.check_keys("lagrangian", table, _LAGRANGIAN_KEYS, {"coordinates", "kinetic", "potential"})
        coords_decl = lag["coordinates"]
        if not isinstance(coords_decl, list) or not coords_decl:
            raise self.fail("lagrangian.coordinates", "expected a non-empty list of coordinates")
        coords = []
        for i, c in enumerate(coords_decl):
            f = f"lagrangian.coordinates[{i}]"
            c = self.check_keys(f, c, _COORDINATE_KEYS, {"name", "type"})
            if any(n.name == c["name"] for n in coords):
                raise self.fail(f"{f}.name", f"duplicate coordinate name {c['name']!r}")
            taken = set(self.names) | {n.name for n in coords} | {n.name + "_dot" for n in coords}
            name = expressions.check_name(self.path, f"{f}.name", c["name"], taken)
            if is_reserved(name):
                raise self.fail(f"{f}.name", f"{name!r} is reserved for the generated code's variables")
            if not isinstance(c.get("description", ""), str):
                raise self.fail(f"{f}.description", "expected a string")
            if c["type"] not in ("revolute", "prismatic"):
                raise self.fail(f"{f}.type", f"unknown coordinate type {c['type']!r} (expected revolute or prismatic)")
            coords.append(Coordinate(name, c["type"], c.get("description", ""), **self.starts(f, c)))
        q, qd = coordinate_symbols(len(coords))
        names = dict(self.names)
        for c, qi, qdi in zip(coords, q, qd):
            if c.name + "_dot" in names:
                raise self.fail("lagrangian.coordinates", f"{c.name}_dot clashes with a parameter")
            names[c.name] = qi
            names[c.name + "_dot"] = qdi
        kinetic = self.expr("lagrangian.kinetic", lag["kinetic"], names)
        potential = self.expr("lagrangian.potential", lag["potential"], names)
        if potential.free_symbols & set(qd):
            raise self.fail("lagrangian.potential", "the potential energy may not depend on velocities")
        forces_decl = self.check_keys("lagrangian.forces", lag.get("forces", {}), {c.name for c in coords})
        forces = sp.Matrix([
            self.expr(f"lagrangian.forces.{c.name}", forces_decl.get(c.name, 0), names) for c in coords
        ])
        return tuple(coords), Lagrangian(kinetic, potential, forces)


def load_toml(path: Path, what: str = "file") -> dict:
    """The tables of a TOML file, or a :class:`ModelError` saying why it cannot be read.

    ``what`` names the file in the not-found message (e.g. ``"actuator overlay file"``).
    """
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ModelError(path, "", f"{what} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(path, "", f"cannot read the file ({exc})") from None
    except ValueError as exc:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise ModelError(path, "", f"not valid TOML ({exc})") from None


def read_toml_model(path: Path) -> Model:
    """Read and validate a TOML model file (see docs/model-files.md)."""
    reader = _Reader(path)
    data = load_toml(path)
    reader.check_keys("", data, {"model", "parameters", "links", "lagrangian", "forces", "contacts", "experiment", "base"}, {"model"})
    head = reader.check_keys("model", data["model"], _MODEL_KEYS)
    name = head.get("name", path.stem)
    if not is_identifier(name):
        given = "" if "name" in head else " (taken from the file name, as model.name is not given)"
        raise reader.fail("model.name", f"{name!r} is not a C identifier (letters, digits, _){given}")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise reader.fail("model.description", "expected a string")
    if not _comment_safe(description):
        raise reader.fail("model.description", "may not contain '*/' (it goes into C comments)")
    parameters = reader.parameters(data.get("parameters", {}))
    gravity = reader.vector("model.gravity", head.get("gravity", [0, 0, -9.81]))
    if "links" in data and "lagrangian" in data:
        raise reader.fail("lagrangian", "a model has either [[links]] (a DH chain) or [lagrangian], not both")
    if "links" not in data and "lagrangian" not in data:
        raise reader.fail("", "no mechanics: a model needs [[links]] (a DH chain) or [lagrangian]")
    metadata = {"reference": str(head["reference"])} if "reference" in head else {}
    floating = head.get("floating_base", False)
    if not isinstance(floating, bool):
        raise reader.fail("model.floating_base", f"expected true or false, got {floating!r}")
    if floating and "lagrangian" in data:
        raise reader.fail("model.floating_base", "a [lagrangian] model gives T and U in its own coordinates: it has "
                                                 "no base to free (give [[links]] and [base])")
    if floating and "base" not in data:
        raise reader.fail("base", "missing: a floating base needs [base] with its body's mass and inertia")
    if "base" in data and not floating:
        raise reader.fail("base", "a [base] table needs floating_base = true in [model]")
    experiment = read_experiment(path, data.get("experiment", {}))
    if "links" in data:
        if "dh_convention" not in head:
            raise reader.fail(
                "model.dh_convention", "missing required key of a [[links]] model (standard or modified)"
            )
        convention = head["dh_convention"]
        if convention not in ("standard", "modified"):
            raise reader.fail("model.dh_convention", f"unknown DH convention {convention!r} (expected standard or modified)")
        if not isinstance(data["links"], list) or not data["links"]:
            raise reader.fail("links", "expected a non-empty array of tables [[links]]")
        pairs = [reader.link(i, t, convention) for i, t in enumerate(data["links"])]
        links = tuple(l for l, _ in pairs)
        drives = tuple(d for _, d in pairs)
        seen: set[str] = set()
        for i, link in enumerate(links):
            if link.name in seen:
                raise reader.fail(f"links[{i}].name", f"duplicate joint name {link.name!r}")
            seen.add(link.name)
        coords = tuple(Coordinate(l.name, l.joint, **reader.starts(f"links[{i}]", t))
                       for i, (l, t) in enumerate(zip(links, data["links"])))
        forces = reader.forces(data.get("forces", {}), [l.name for l in links])
        base = reader.floating_base(data["base"]) if floating else None
        check_dimensions(path, data, parameters)
        return toml_contacts(path, data, Model(name, description, str(path), parameters, coords, gravity, links=links,
                     drives=drives, forces=forces, metadata=metadata, experiment=experiment, floating_base=base))
    if "gravity" in head or "dh_convention" in head:
        raise reader.fail("model.gravity" if "gravity" in head else "model.dh_convention",
                          "not used by a [lagrangian] model (write gravity into the potential)")
    if "forces" in data:
        raise reader.fail("forces", "external forces need [[links]] (write them into lagrangian.forces)")
    coords, lag = reader.lagrangian(data["lagrangian"])
    check_dimensions(path, data, parameters)
    return toml_contacts(path, data, Model(name, description, str(path), parameters, coords, gravity, lagrangian=lag,
                                           metadata=metadata, experiment=experiment))
