"""Stage 4, fmu: a derived model as an FMI 2.0 or 3.0 FMU, model exchange and co-simulation in one.

Input: :class:`~fmugen.derive.Dynamics`. Output: the ``.fmu`` archive. Modules: variables (the
one table of variables), capabilities (the one table of what the FMU supports), description
(modelDescription.xml, the runtime's config), package, build (compilers).
"""
from __future__ import annotations

from ..lazy import lazy_names

#: Each public name and the module it lives in, imported on first use (PEP 562), so that the
#: command line's parser can read this stage's constants without importing SymPy.
_EXPORTS = {
    "build_fmu": ".package",
    "fmu_contents": ".package",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_names(__name__, _EXPORTS)
