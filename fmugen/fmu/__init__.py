"""Stage 4, fmu: a derived model as an FMI 2.0 or 3.0 FMU, model exchange and co-simulation in one.

Input: :class:`~fmugen.derive.Dynamics`. Output: the ``.fmu`` archive. Modules: variables (the
one table of variables), capabilities (the one table of what the FMU supports), description
(modelDescription.xml, the runtime's config), package, build (compilers).
"""
from __future__ import annotations

import importlib

#: Each public name and the module it lives in, imported on first use (PEP 562), so that the
#: command line's parser can read this stage's constants without importing SymPy.
_EXPORTS = {
    "build_fmu": ".package",
    "fmu_contents": ".package",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    """A public name, imported from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value
