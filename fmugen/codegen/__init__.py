"""Stage 3, codegen: the derived model as C99 text, one function per result.

Input: :class:`~fmugen.derive.Dynamics`. Output: :class:`CCode` (``<name>_dynamics.h/.c``);
modules: config (the precision), printer (SymPy to C), functions (each function's tape closure),
c (files, write_c).
"""
from __future__ import annotations

from ..lazy import lazy_names

#: Each public name and the module it lives in, imported on first use (PEP 562), so that the
#: command line's parser can read this stage's constants without importing SymPy.
_EXPORTS = {
    "count_operations": "..derive.tape",
    "SUPPORT_HEADER": ".c",
    "CCode": ".c",
    "c_files": ".c",
    "generate": ".c",
    "write_c": ".c",
    "PRECISIONS": ".config",
    "CConfig": ".config",
    "Precision": ".config",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_names(__name__, _EXPORTS)
