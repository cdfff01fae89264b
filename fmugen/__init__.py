"""fmugen: Euler-Lagrange dynamics of rigid multibody robots as C code and FMI 2.0 and 3.0 FMUs.

The pipeline, one subpackage per stage, chained only by :mod:`fmugen.pipeline`:
:mod:`fmugen.model` (read a model) -> :mod:`fmugen.derive` (M, S, c, g on a tape) ->
:mod:`fmugen.codegen` (C text) -> :mod:`fmugen.fmu` (variable table, XML, compiled zip);
:mod:`fmugen.library`, :mod:`fmugen.simulate`, :mod:`fmugen.sweep` and
:mod:`fmugen.identification` use the results, :mod:`fmugen.document` shows them (reports, animations), :mod:`fmugen.cli` drives it.

Input: a model file (TOML or URDF). Output: C sources, an FMU, or a loaded library of the
model's dynamics, through the functions re-exported here.
"""
from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING

from ._version import __version__
from .lazy import lazy_names

#: Each public name and the module it lives in. They are imported on first use, so that a
#: command that needs no derivation (``fmugen simulate X.fmu``, ``--help``) does not import SymPy.
_EXPORTS = {
    "Dynamics": ".derive", "check_mass_matrix": ".derive", "derive": ".derive",
    "BuildError": ".errors", "DerivationError": ".errors", "FmugenError": ".errors",
    "FmugenNote": ".errors", "FmugenWarning": ".errors", "ModelError": ".errors",
    "Identification": ".identification", "identify": ".identification",
    "Model": ".model", "load_model": ".model",
    "build_fmu": ".pipeline", "compile_library": ".pipeline", "report": ".pipeline",
    "write_c": ".pipeline",
    "Summary": ".simulate", "simulate": ".simulate",
    "ssp": ".ssp",
    "sweep": ".sweep",
}

__all__ = sorted([*_EXPORTS, "__version__"])

if TYPE_CHECKING:  # what a type checker and an IDE read; at run time the names come from __getattr__
    from .derive import Dynamics, check_mass_matrix, derive
    from .errors import BuildError, DerivationError, FmugenError, FmugenNote, FmugenWarning, ModelError
    from .identification import Identification, identify
    from .model import Model, load_model
    from .pipeline import build_fmu, compile_library, report, write_c
    from .simulate import Summary, simulate
    from .ssp import ssp
    from .sweep import sweep


__getattr__ = lazy_names(__name__, _EXPORTS)


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


class _Package(types.ModuleType):
    """The package's module object. ``fmugen.derive``, ``.simulate``, ``.ssp`` and ``.sweep`` are
    functions named like the submodules they live in; loading such a submodule later (the import
    system sets it as an attribute of its package) must not replace the function."""

    def __setattr__(self, name: str, value: object) -> None:
        if name in _EXPORTS and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
