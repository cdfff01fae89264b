"""The C backend's configuration: the floating-point type the generated code computes in.

Input: the options of :func:`~fmugen.codegen.write_c` (``precision``). Output: a frozen
:class:`CConfig` that the printer and the templates read (type name, literal suffix), so that
neither hard-codes ``double``.

``double`` is the default and the FMU's only precision; ``float`` is for single-precision FPUs
(Cortex-M4F and the like): literals carry an ``f``, libm calls are the ``sinf`` family, and no
expression is promoted to double.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ..errors import FmugenError

Precision = Literal["double", "float"]
PRECISIONS: tuple[Precision, ...] = ("double", "float")
#: How forward dynamics solves for qdd: see :attr:`CConfig.forward_dynamics`.
ForwardDynamics = Literal["auto", "articulated", "cholesky"]
FORWARD_DYNAMICS: tuple[ForwardDynamics, ...] = ("auto", "articulated", "cholesky")


@dataclass(frozen=True)
class CConfig:
    """How the C backend prints numbers.

    Attributes
    ----------
    precision
        ``"double"`` or ``"float"``: the C type of every argument, intermediate and result.
    derivatives
        Whether to generate the derivative functions (``<name>_inverse_dynamics_derivatives``,
        ``_forward_dynamics_derivatives``, ``_energy_derivatives``). They are most of the
        generated code and of its compile time (bench/RESULTS.md, "Derivative functions"); the C
        library and the FMU (directional derivatives, the symplectic integrator) have them.
    regressor
        Whether to generate the identification regressors (``<name>_regressor``,
        ``_base_regressor``); the FMU leaves them out, the C library has them.
    lagrangian_derivatives
        Also emit ``<name>_lagrangian_derivatives`` (second derivatives for the FMU's symplectic
        integrator; off by default: for a 7-axis arm it is large, and embedded targets do not need it).
    configuration_derivatives
        A floating base's derivative functions differentiate in the NQ entries of q (the FMU's
        states: ``d qdd / d q`` is NV x NQ, ``dT_dq`` and ``dU_dq`` have NQ entries) instead of
        the tangent space (NV, as Pinocchio's; the default, the C library's). No change for a
        fixed base.
    split_ops
        A function with more operations (adds + muls) than this is split into parts of about
        ``part_ops`` operations each (:mod:`fmugen.codegen.split`), in source files of their own
        (:data:`fmugen.codegen.c.FILE_OPS` operations each), so that the compiler never sees one
        huge function (its register allocation grows faster than linearly) and compiles them in
        parallel. The arms (7 axes and fewer) keep every dynamics function whole (the Panda's
        largest, S, is well below ``split_ops``), their derivative functions are split; so are long
        chains and humanoids. Splitting costs no run time. With GCC on x86-64 glibc, no AVX in the
        flags and no sanitizer, each part also gets an AVX clone picked at load time (target_clones:
        why, and how to leave them out, in templates/dynamics_parts.c.j2; measurements:
        bench/RESULTS.md, "Splitting large functions").
    part_ops
        The operations of one part of a split function.
    functions
        Emit only the functions of these names (``"forward_dynamics"``, ``"energy"``, ...; the
        FMU emits only what its runtime calls); empty (default): all of them.
    unrolled_max
        Up to this many coordinates ``<name>_forward_dynamics_derivatives`` factors M and solves
        its 3n right-hand sides in unrolled straight-line code (:mod:`fmugen.codegen.solve`: the
        arms and the 12-joint quadrupeds); above, by the loops of fmugen_linalg.h on M's tree
        pattern (``fmugen_tree_factor``, ``fmugen_tree_solve``), whose code does not grow with n:
        unrolled, the solves are O(n^3) lines (bench/RESULTS.md, "Derivatives at scale").
    forward_dynamics
        How ``<name>_forward_dynamics`` solves for qdd: ``"articulated"``, the articulated-body
        recursion on the tape (O(n), no mass matrix; a kinematic tree without mimic joints);
        ``"cholesky"``, M and the right-hand side, then a Cholesky solve; ``"auto"`` (default),
        the articulated-body recursion wherever the model has it.
    """

    precision: Precision = "double"
    derivatives: bool = True
    regressor: bool = True
    lagrangian_derivatives: bool = False
    configuration_derivatives: bool = False
    split_ops: int = 4000
    part_ops: int = 1000
    forward_dynamics: ForwardDynamics = "auto"
    unrolled_max: int = 12
    functions: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.precision not in PRECISIONS:
            raise FmugenError(f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}")
        if self.split_ops < 1 or self.part_ops < 1:
            raise FmugenError(f"split_ops and part_ops must be positive, got {self.split_ops} and {self.part_ops}")
        if self.forward_dynamics not in FORWARD_DYNAMICS:
            raise FmugenError(f"forward_dynamics must be one of {', '.join(FORWARD_DYNAMICS)}, "
                              f"got {self.forward_dynamics!r}")

    @property
    def real(self) -> str:
        """The C type name (``double`` or ``float``)."""
        return self.precision

    @property
    def suffix(self) -> str:
        """The suffix of a floating literal of that type (``""`` or ``"f"``)."""
        return "f" if self.precision == "float" else ""

    def literal(self, value: float) -> str:
        """A number as a C literal of the real type (double: Python's shortest repr, as before)."""
        if self.precision == "double":
            return repr(value)
        return repr(float(value)) + "f"
