"""A derived model's C library, generated and compiled one function at a time: ``compile_library``.

Input: :class:`~fmugen.derive.Dynamics`, a folder and a precision. Output: a
:class:`~fmugen.library.Library` that compiles each function when it is first called.

Generating and compiling every function takes far longer than the few most users call (the
derivatives and the regressors are most of the code: bench/RESULTS.md, "Library"), so nothing
is compiled but what is asked for: each function into a shared object of its own, in a
subfolder named by the function and a hash of its generated C. A shared object already there
for the same C is loaded, not compiled again.
"""
from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

from .codegen import CConfig, Precision, c_files, generate
from .codegen.config import ForwardDynamics
from .codegen.c import sources, stop_files
from .derive import Dynamics
from .errors import FmugenError
from .files import write_files
from .fmu.build import compile_shared, find_compiler
from .library import Library


class Builder:
    """Generates and compiles one function of a derived model at a time, into a folder."""

    def __init__(self, dyn: Dynamics, directory: Path, config: CConfig) -> None:
        self.dyn, self.directory, self.config = dyn, directory, config

    def shared_object(self, fn: str) -> Path:
        """The shared object of ``fn``: the folder's for the same C, else compiled now
        (``impact``: ``<name>_stops.c`` on the forward dynamics)."""
        code, files = c_files(self.dyn, replace(self.config, functions=("forward_dynamics",) if fn == "impact" else (fn,)))
        extra = []
        if fn == "impact":
            stops = stop_files(self.dyn, self.config)
            if not stops:
                raise FmugenError(f"{self.dyn.name} has no impact stops (load it with joint_stops=True)")
            files.update(stops)
            extra = [f for f in stops if f.endswith(".c")]
        digest = hashlib.sha256("".join(k + files[k] for k in sorted(files)).encode()).hexdigest()[:12]
        folder = self.directory / f"{fn}-{digest}"
        output = folder / f"lib{self.dyn.name}_{fn}.so"
        if not output.exists():  # (compile_shared moves the library into place when it is whole)
            write_files(files, folder)
            compile_shared([folder / f for f in [*sources(code), *extra]], output, [folder])
        return output

    def operations(self) -> dict[str, dict[str, int]]:
        """The operation counts of every function (generated, not written or compiled)."""
        return generate(self.dyn, self.config).operations


def compile_library(dyn: Dynamics, directory: str | Path, precision: Precision = "double",
                    forward_dynamics: ForwardDynamics = "auto", functions: Iterable[str] = ()) -> Library:
    """A derived model's C library in ``directory`` (created if missing): each function
    generated and compiled on its first call, or now for the names in ``functions``
    (``"mass_matrix"``, ...: the C names after the model's prefix), into a subfolder
    ``<function>-<hash of its C>`` (one already there is reused). ``precision``: ``double`` or
    ``float``; ``forward_dynamics``: :attr:`fmugen.codegen.CConfig.forward_dynamics`."""
    config = CConfig(precision, lagrangian_derivatives=True, forward_dynamics=forward_dynamics)
    find_compiler()  # no compiler is an error now, not at the first call
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    lib = Library(directory, dyn, None, precision, Builder(dyn, directory, config))
    lib.compile(functions)
    return lib
