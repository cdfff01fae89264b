"""The compiled dynamics as a Python object: numpy in, numpy out, through ctypes.

Input: :class:`~fmugen.derive.Dynamics`, a folder and a precision. Output: a :class:`Library`
whose methods call the generated C functions (in double the same code the FMU uses), each
generated and compiled into that folder when it is first called.

:func:`fmugen.library_build.compile_library` makes one; :mod:`fmugen.library_build` says why
each function is compiled on its own.
"""
from __future__ import annotations

import ctypes
import threading
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
from sympy import Symbol as sp_symbol
from sympy import sympify as sp_sympify

from .codegen import Precision
from .derive import Dynamics
from .errors import FmugenError

_STATUS = {-1: "a NULL pointer was passed", -2: "the inertia matrix is not positive definite",
           -3: "an invalid size or index argument"}
_DTYPES = {"double": (np.float64, ctypes.POINTER(ctypes.c_double)),
           "float": (np.float32, ctypes.POINTER(ctypes.c_float))}


class Library:
    """Generated C dynamics loaded with ctypes.

    Every method takes numpy-compatible vectors (``q`` of length :attr:`nq`, the velocities,
    accelerations and generalized forces of length :attr:`nv`) and an optional ``params``
    mapping of parameter names to values that override the defaults. A floating base has
    Pinocchio's free-flyer coordinates (:mod:`fmugen.derive.free_flyer`: q starts with the base
    position and its unit quaternion stored x y z w, v with its linear and angular velocity in
    the base frame), and its frames are in the world frame.

    Attributes
    ----------
    name
        Model name.
    path
        The shared library holding every function; for a library of :func:`compile_library`,
        the folder of the shared objects (one per function: :attr:`paths`).
    paths
        Each function compiled so far mapped to its shared object.
    nq, nv
        Lengths of q and of qd (equal, :attr:`dof`, for a fixed base; 7 + n and 6 + n for a
        floating base with n joints, whose :attr:`dof` is nq).
    floating_base
        Whether the base floats.
    joint_names
        Names of the generalized coordinates (a floating base: of the joints), in order.
    frame_names
        Names of the kinematic frames (links, then force points), in C frame-index order.
    parameters
        Parameter names mapped to their default values, in ``p[]`` order.
    operations
        Operation counts of each generated function (adds, muls, funcs); for a library of
        :func:`compile_library` every function is generated (not compiled) to count them, the
        first time they are read.
    precision
        The C type the library computes in (``double`` or ``float``); arguments are converted
        to it and results returned as float64 arrays either way.
    """

    def __init__(self, path: Path, dynamics: Dynamics, operations: dict[str, dict[str, int]] | None,
                 precision: Precision = "double", builder: object | None = None) -> None:
        # builder: a fmugen.library_build.Builder that compiles each function on its first call
        # (path is then its folder), or None for one shared object at path with every function
        self.path = Path(path)
        self.name = dynamics.name
        self.dof = dynamics.dof
        self.nq, self.nv = dynamics.nq, dynamics.nv
        self.floating_base = dynamics.floating_base
        self.joint_names = dynamics.joint_names
        self.frame_names = dynamics.frame_names
        self.parameters = {p.name: p.value for p in dynamics.parameters}
        self.n_external = len(dynamics.inputs)
        self._operations = operations
        self.precision = precision
        self._dtype, self._pointer = _DTYPES[precision]
        self._builder = builder
        self._lib = None if builder else ctypes.CDLL(str(self.path))
        self._loaded: dict[str, ctypes.CDLL] = {}
        self.paths: dict[str, Path] = {}
        self._lock = threading.Lock()  # one thread compiles a function; the others wait for it
        self._defaults = np.array(list(self.parameters.values()), dtype=float)
        self._dynamics = dynamics

    @property
    def operations(self) -> dict[str, dict[str, int]]:
        if self._operations is None:
            self._operations = self._builder.operations()
        return self._operations

    def compile(self, functions: Iterable[str]) -> None:
        """Compile these generated functions now (each is compiled on its first call otherwise)."""
        for fn in functions:
            self._function(fn)

    def _function(self, fn: str):
        """The C function ``<name>_<fn>``, compiled first if it is not yet."""
        with self._lock:
            if fn not in self._loaded:
                if self._builder is None:
                    self._loaded[fn] = self._lib
                    self.paths[fn] = self.path
                else:
                    path = self._builder.shared_object(fn)
                    self._loaded[fn] = ctypes.CDLL(str(path))
                    self.paths[fn] = path
            return getattr(self._loaded[fn], f"{self.name}_{fn}")

    def _params(self, params: Mapping[str, float] | None) -> np.ndarray:
        p = self._defaults.copy()
        for key, value in (params or {}).items():
            if key not in self.parameters:
                raise KeyError(f"{self.name} has no parameter {key!r} (it has {', '.join(self.parameters)})")
            p[list(self.parameters).index(key)] = float(value)
        if p.size == 0:
            p = np.zeros(1)
        return p

    def _vec(self, label: str, x: object, size: int | None = None) -> np.ndarray:
        size = self.nv if size is None else size
        a = np.ascontiguousarray(x, dtype=float).reshape(-1)
        if a.shape != (size,):
            raise ValueError(f"{label} must have {size} entries, got shape {np.shape(x)}")
        return a

    def _call(self, fn: str, inputs: list[np.ndarray], out_shapes: list[tuple[int, ...]],
              frame: int | None = None) -> list[np.ndarray]:
        outs = [np.zeros(s if s else (1,), dtype=self._dtype) for s in out_shapes]
        inputs = [np.ascontiguousarray(a, dtype=self._dtype) for a in inputs]
        func = self._function(fn)
        func.restype = ctypes.c_int
        args = [a.ctypes.data_as(self._pointer) for a in inputs]
        if frame is not None:
            args.append(ctypes.c_int(frame))
        status = func(*args, *(a.ctypes.data_as(self._pointer) for a in outs))
        if status != 0:
            raise FmugenError(f"{self.name}_{fn}: {_STATUS.get(status, f'status {status}')}")
        return [o.astype(float) if s else float(o[0]) for o, s in zip(outs, out_shapes)]

    def M(self, q, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Inertia matrix M(q)."""
        n = self.nv
        return self._call("mass_matrix", [self._params(params), self._vec("q", q, self.nq)], [(n, n)])[0]

    def S(self, q, qd, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Christoffel factorization S(q, qd) of the velocity terms."""
        n = self.nv
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd)]
        return self._call("coriolis_matrix", args, [(n, n)])[0]

    def c(self, q, qd, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Coriolis and centrifugal terms c(q, qd) = S qd."""
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd)]
        return self._call("coriolis", args, [(self.nv,)])[0]

    def g(self, q, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Gravity terms g(q)."""
        return self._call("gravity", [self._params(params), self._vec("q", q, self.nq)], [(self.nv,)])[0]

    def friction(self, q, qd, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Friction torques f(q, qd), with M qdd + c + g + f = u."""
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd)]
        return self._call("friction", args, [(self.nv,)])[0]

    def _fext(self, fext) -> list[np.ndarray]:
        if not self.n_external:
            if fext is not None:
                raise ValueError(f"{self.name} declares no external forces")
            return []
        a = np.zeros(self.n_external) if fext is None else np.ascontiguousarray(fext, dtype=float).ravel()
        if a.shape != (self.n_external,):
            raise ValueError(f"fext must have {self.n_external} entries, got shape {np.shape(fext)}")
        return [a]

    def inverse_dynamics(self, q, qd, qdd, params: Mapping[str, float] | None = None, fext=None) -> np.ndarray:
        """Generalized forces u = M qdd + c + g + f - J^T fext."""
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), self._vec("qdd", qdd),
                *self._fext(fext)]
        return self._call("inverse_dynamics", args, [(self.nv,)])[0]

    def external_forces(self, q, fext, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Generalized force J^T fext of the external forces (root-frame components, FMU order)."""
        if not self.n_external:
            raise ValueError(f"{self.name} declares no external forces")
        args = [self._params(params), self._vec("q", q, self.nq), *self._fext(fext)]
        return self._call("external_forces", args, [(self.nv,)])[0]

    def forward_dynamics(self, q, qd, u, params: Mapping[str, float] | None = None, fext=None) -> np.ndarray:
        """Accelerations qdd = M^-1 (u - c - g - f + J^T fext)."""
        u_all = np.concatenate([self._vec("u", u), *self._fext(fext)])
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), u_all]
        return self._call("forward_dynamics", args, [(self.nv,)])[0]

    def inverse_dynamics_derivatives(self, q, qd, qdd, params: Mapping[str, float] | None = None,
                                     fext=None) -> tuple[np.ndarray, np.ndarray]:
        """Exact ``(d tau / d q, d tau / d qd)`` of :meth:`inverse_dynamics` (n x n each, row k,
        column i: ``d tau_k / d x_i``), friction included. A floating base's are nv x nv, in q
        in the tangent space (the base's displacement in the base frame, then the joints), as
        Pinocchio's ``computeRNEADerivatives``."""
        n = self.nv
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), self._vec("qdd", qdd),
                *self._fext(fext)]
        dq, dqd = self._call("inverse_dynamics_derivatives", args, [(n, n), (n, n)])
        return dq, dqd

    def forward_dynamics_derivatives(self, q, qd, u, params: Mapping[str, float] | None = None,
                                     fext=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact ``(d qdd / d q, d qdd / d qd, d qdd / d u)`` of :meth:`forward_dynamics`.

        The first two are n x n; ``d qdd / d u`` is ``M^-1`` (n x n), followed by ``M^-1 J^T``
        (the external force components) when the model declares forces. A floating base's are
        in the tangent space, as Pinocchio's ``computeABADerivatives`` (see
        :meth:`inverse_dynamics_derivatives`).
        """
        n = self.nv
        u_all = np.concatenate([self._vec("u", u), *self._fext(fext)])
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), u_all]
        dq, dqd, du = self._call("forward_dynamics_derivatives", args, [(n, n), (n, n), (n, n + self.n_external)])
        return dq, dqd, du

    def energy_derivatives(self, q, qd, params: Mapping[str, float] | None = None):
        """``(dT/dq, dT/dqd, dU/dq)``: the energy gradients (``dT/dqd = M qd``, ``dU/dq = g``; a floating
        base's in q in the tangent space, nv entries)."""
        n = self.nv
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd)]
        return tuple(self._call("energy_derivatives", args, [(n,), (n,), (n,)]))

    def lagrangian_derivatives(self, q, qd, params: Mapping[str, float] | None = None, fext=None):
        """``(phi, d phi / d q, d phi / d qd, d (M qd) / d q)`` with ``phi = dL/dq + Q + J^T F`` (friction
        and external forces, the inputs u excluded): what the variational integrator's Newton step needs
        (a fixed base's only)."""
        if self.floating_base:
            raise FmugenError(f"{self.name}: lagrangian_derivatives (the symplectic integrator's) are not "
                              "available for a floating base")
        n = self.nv
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), *self._fext(fext)]
        return tuple(self._call("lagrangian_derivatives", args, [(n,), (n, n), (n, n), (n, n)]))

    def _frame(self, name: str) -> int:
        try:
            return self.frame_names.index(name)
        except ValueError:
            raise KeyError(f"{self.name} has no frame {name!r} (it has {', '.join(self.frame_names)})") from None

    def frame_pose(self, q, name: str, params: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Rotation (3 x 3, the frame's axes as columns) and origin of a frame, in the base frame
        (a floating base: in the world frame)."""
        R, x = self._call("frame_pose", [self._params(params), self._vec("q", q, self.nq)], [(3, 3), (3,)],
                          frame=self._frame(name))
        return R, x

    def frame_jacobian(self, q, name: str, params: Mapping[str, float] | None = None) -> np.ndarray:
        """Jacobian of a frame (6 x nv): angular velocity, then the velocity of its origin, in base axes
        (a floating base: world axes)."""
        return self._call("frame_jacobian", [self._params(params), self._vec("q", q, self.nq)], [(6, self.nv)],
                          frame=self._frame(name))[0]

    @property
    def regressor_parameters(self) -> tuple[str, ...]:
        """The standard parameters' names, in the column order of :meth:`regressor` (see
        :mod:`fmugen.derive.regressor`: per link XX XY XZ YY YZ ZZ MX MY MZ M, then Ia Fv Fc)."""
        from .derive.regressor import regressor

        return regressor(self._dynamics).names

    def standard_parameters(self, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The standard parameters ``pi`` at the model's parameter values (``params`` overrides)."""
        from .derive.regressor import regressor

        values = {sp_symbol(k): v for k, v in zip(self.parameters, self._params(params))}
        return np.array([float(sp_sympify(e).xreplace(values)) for e in regressor(self._dynamics).standard])

    def regressor(self, q, qd, qdd, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The regressor ``Y`` (n x P): ``Y @ standard_parameters() == inverse_dynamics(fext=0)``."""
        P = len(self.regressor_parameters)
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), self._vec("qdd", qdd)]
        return self._call("regressor", args, [(self.nv, P)])[0]

    @property
    def base_parameters(self) -> tuple[tuple[str, object], ...]:
        """The base parameters: ``(name, SymPy expression)`` in the standard parameters' symbols and,
        exactly, the tunable kinematic parameters (e.g. ``M_elbow*a2**2``; see :mod:`fmugen.derive.base`)."""
        from .derive.base import base_of

        base = base_of(self._dynamics)
        return tuple(zip(base.names, base.expressions))

    def base_parameter_values(self, params: Mapping[str, float] | None = None) -> np.ndarray:
        """``pi_b`` at the model's parameter values (``params`` overrides)."""
        from .derive.base import base_of

        values = {sp_symbol(k): v for k, v in zip(self.parameters, self._params(params))}
        return base_of(self._dynamics).matrix_at(values) @ self.standard_parameters(params)

    def base_regressor(self, q, qd, qdd, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The base regressor ``Y_b`` (n x r): ``Y_b @ base_parameter_values() == inverse_dynamics``."""
        r = len(self.base_parameters)
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd), self._vec("qdd", qdd)]
        return self._call("base_regressor", args, [(self.nv, r)])[0]

    def integrate(self, q, v, dt: float = 1.0) -> np.ndarray:
        """The configuration reached from ``q`` at the constant velocity ``v`` after ``dt``, as
        ``pinocchio.integrate(model, q, v * dt)`` (on a floating base the SE(3) exponential of the
        base-frame twist; the quaternion normalised)."""
        from .derive.lie_group import integrate

        return integrate(self._vec("q", q, self.nq), self._vec("v", v) * float(dt), self.floating_base)

    def difference(self, q0, q1) -> np.ndarray:
        """The velocity that takes ``q0`` to ``q1`` in unit time, as ``pinocchio.difference``
        (the inverse of :meth:`integrate`)."""
        from .derive.lie_group import difference

        return difference(self._vec("q0", q0, self.nq), self._vec("q1", q1, self.nq), self.floating_base)

    def impact(self, q, qd, joint: int | str, restitution: float, u=None,
               params: Mapping[str, float] | None = None) -> np.ndarray:
        """The velocity right after ``joint`` (an index into qd, or a joint's name) hits its stop
        with the restitution coefficient ``restitution`` (``<name>_impact``, the impulsive law of
        the whole tree: docs/fmu.md, "Joint stops"), at the inputs ``u`` (NU entries, default 0).
        Only for a model with impact stops (``joint_stops=True``)."""
        k = joint if isinstance(joint, int) else self.nv - len(self.joint_names) + list(self.joint_names).index(joint)
        if not 0 <= k < self.nv:
            raise ValueError(f"joint must be an index into qd (0..{self.nv - 1}), got {joint!r}")
        after = np.array(self._vec("qd", qd), dtype=self._dtype)  # (a copy: the C writes into it)
        u = np.zeros(self.nv + self.n_external) if u is None else self._vec("u", u, self.nv + self.n_external)
        inputs = [np.ascontiguousarray(a, dtype=self._dtype) for a in (self._params(params), self._vec("q", q, self.nq), u)]
        work = np.zeros(2 * self.nv, dtype=self._dtype)
        func = self._function("impact")
        func.restype = ctypes.c_int
        real = ctypes.c_double if self.precision == "double" else ctypes.c_float
        status = func(inputs[0].ctypes.data_as(self._pointer), inputs[1].ctypes.data_as(self._pointer),
                      after.ctypes.data_as(self._pointer), inputs[2].ctypes.data_as(self._pointer), ctypes.c_int(k),
                      real(restitution), work.ctypes.data_as(self._pointer))
        if status != 0:
            raise FmugenError(f"{self.name}_impact: {_STATUS.get(status, f'status {status}')}")
        return after.astype(float)

    def _floating(self, what: str) -> None:
        if not self.floating_base:
            raise FmugenError(f"{self.name}: {what} is generated for a floating base only (--floating-base)")

    def configuration_rate(self, q, v, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The derivative of q along the velocity v (NQ entries): the base's position moves by
        ``R(quat) v_b``, its quaternion (x y z w) by ``1/2 quat (x) (omega_b, 0)``, the joints by
        their velocities; a floating base only."""
        self._floating("configuration_rate")
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("v", v)]
        return self._call("configuration_rate", args, [(self.nq,)])[0]

    def center_of_mass(self, q, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The whole robot's centre of mass in the world frame (m), as ``pinocchio.centerOfMass``;
        a floating base only."""
        self._floating("center_of_mass")
        return self._call("center_of_mass", [self._params(params), self._vec("q", q, self.nq)], [(3,)])[0]

    def centroidal_momentum(self, q, v, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The centroidal momentum (6): linear momentum (kg.m/s), then the angular momentum about the
        centre of mass (kg.m2/s), world axes, as ``pinocchio.computeCentroidalMomentum(...).vector``;
        a floating base only."""
        self._floating("centroidal_momentum")
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("v", v)]
        return self._call("centroidal_momentum", args, [(6,)])[0]

    @property
    def contact_names(self) -> tuple[str, ...]:
        """Names of the contact points, in the rows' order of :meth:`contact_forces`."""
        return tuple(c.name for c in self._dynamics.model.contacts)

    def contact_forces(self, q, v, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The ground's force on each contact point, (npoints, 3), N, world frame (a fixed base:
        its root frame); forward dynamics adds them as ``J^T f``."""
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("v", v)]
        return self._call("contact_forces", args, [(len(self.contact_names), 3)])[0]

    def contact_penetration(self, q, params: Mapping[str, float] | None = None) -> np.ndarray:
        """How deep each contact point's sphere is in the ground, m (negative above it)."""
        args = [self._params(params), self._vec("q", q, self.nq)]
        return self._call("contact_penetration", args, [(len(self.contact_names),)])[0]

    def energy(self, q, qd, params: Mapping[str, float] | None = None) -> tuple[float, float]:
        """Kinetic and potential energy (T, U; U includes the contacts' elastic energy)."""
        args = [self._params(params), self._vec("q", q, self.nq), self._vec("qd", qd)]
        T, U = self._call("energy", args, [(), ()])
        return float(T), float(U)
