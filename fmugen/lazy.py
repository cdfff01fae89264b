"""A package's public names imported on first use (PEP 562).

Input: the package's name and a table of each public name and the module it lives in. Output:
the package's ``__getattr__``, so that importing the package (the command line's parser reads
its constants) does not import the modules behind its names, SymPy among them.
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping


def lazy_names(package: str, exports: Mapping[str, str]) -> Callable[[str], object]:
    """The ``__getattr__`` of ``package``: a name of ``exports`` imported from its module (a
    relative name, as in ``from .module import name``) on first use, then kept in the package."""
    def __getattr__(name: str) -> object:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name], package), name)
        vars(sys.modules[package])[name] = value
        return value

    return __getattr__
