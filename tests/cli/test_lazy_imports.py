"""The command line's parser, and so ``fmugen --help`` and every refusal of a bad flag, imports
no SymPy (fmugen's packages import their public names on first use); the names still resolve to
the functions, also after the submodule of the same name was loaded."""
from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import sys
import fmugen.cli
fmugen.cli._parser()
print(sorted(m for m in ("sympy", "numpy", "fmugen.derive", "fmugen.codegen.c") if m in sys.modules))
import fmugen.derive.tape, fmugen.simulate
print(callable(fmugen.derive), callable(fmugen.simulate), fmugen.load_model.__module__)
"""


def test_the_parser_imports_no_sympy():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[]", out
    assert out[1] == "True True fmugen.model", out
