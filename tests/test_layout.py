"""The package's shape and the test tree's: stages import only earlier stages, no import cycle,
small modules; tests laid out like the package, sharing helpers without importing each other.

A golden-artefact-level check of the layout the README describes (fmugen/{model, derive,
codegen, fmu}, pipeline.py chaining them): it reads the source with ``ast``, so it sees an
import added anywhere, also inside a function. The one test module outside the stage folders is
this one: it checks the package and the test tree as a whole.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from conftest import ROOT, TESTS

PACKAGE = ROOT / "fmugen"

#: Rank of each top-level part; a module may import parts of its own rank or lower only.
RANKS = {
    "_version": 0, "errors": 0, "files": 0, "resources": 0, "lazy": 0,
    "model": 1, "derive": 2, "codegen": 3, "fmu": 4, "library": 4, "library_build": 4, "document": 4,
    "pipeline": 5, "simulate": 6, "identification": 6, "run": 6, "sweep": 6, "ssp": 6, "reference": 6, "cli": 7, "commands": 7, "__main__": 8, "__init__": 8,
}

_FILES = {str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")}
_PACKAGES = {".".join(p.parent.relative_to(PACKAGE).parts) for p in PACKAGE.rglob("__init__.py")} - {""}


def _modules() -> dict[str, Path]:
    return {".".join(p.relative_to(PACKAGE).with_suffix("").parts): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, path: Path) -> list[str]:
    """The fmugen modules that the file imports, anywhere in it (inside functions too)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    # the package a relative import starts from: the name's parent, for a package's __init__
    # ("codegen.__init__") as for any other module ("codegen.c")
    package = name.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith("fmugen"):
                target = node.module[len("fmugen."):] if node.module != "fmugen" else ""
            else:
                continue
            for alias in node.names:
                full = target + "." + alias.name if target else alias.name
                # "from . import x" may name a module or an attribute: keep what exists
                module = full if full.replace(".", "/") + ".py" in _FILES or full in _PACKAGES else target
                found.append(module or "__init__")
        elif isinstance(node, ast.Import):
            found += [a.name[len("fmugen."):] for a in node.names if a.name.startswith("fmugen.")]
    return found


def _rank(module: str) -> int:
    return RANKS[module.split(".")[0]]


@pytest.mark.parametrize("name", sorted(_modules()))
def test_no_stage_imports_a_later_one(name):
    path = _modules()[name]
    own = _rank(name)
    upward = [m for m in _imports(name, path) if _rank(m) > own]
    assert not upward, f"fmugen/{path.relative_to(PACKAGE)} imports later stages: {upward}"


def _import_graph() -> dict[str, set[str]]:
    """Module -> the modules it imports (a package by its name, not ``<name>.__init__``), without
    a package's ``__init__`` importing its own submodules or a submodule its package: the package
    exists to gather them, that is no cycle."""
    def key(module: str) -> str:
        return module.removesuffix(".__init__")

    graph = {key(name): {key(m) for m in _imports(name, path)} for name, path in _modules().items()}
    for node, targets in graph.items():
        targets -= {t for t in targets if t == node or t not in graph
                    or t == node.rpartition(".")[0] or node == t.rpartition(".")[0]}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(found)


def test_no_import_cycle():
    """Also through imports inside functions: a cycle there is still two modules that cannot be
    understood (or moved) one without the other."""
    assert _cycles(_import_graph()) == [], "import cycles (each a set of modules that import each other)"


def test_the_cycle_finder_finds_cycles():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a", "e"}, "e": {"d"}, "f": set()}
    assert _cycles(graph) == [["a", "b", "c"], ["d", "e"]]


@pytest.mark.parametrize("name", sorted(_modules()))
def test_module_is_small_and_says_its_input_and_output(name):
    path = _modules()[name]
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= 420, f"{path.name}: {text.count(chr(10))} lines (keep modules near 400)"
    if name in ("__main__",):
        return
    doc = ast.get_docstring(ast.parse(text)) or ""
    assert "Input" in doc and "Output" in doc, f"fmugen/{path.relative_to(PACKAGE)}: docstring lacks Input/Output"


# -- the test tree ------------------------------------------------------------------------------
#: The folders of the test modules: the package's stages and users, in pipeline order.
STAGES = ("model", "derive", "codegen", "fmu", "document", "run", "cli")
#: Test modules outside the stage folders: this one (the package and the tree as a whole).
WHOLE = ("test_layout.py",)


def _is_helper(path: Path) -> bool:
    """The Python modules of the tree that are not tests: the shared helpers, all at the top
    (conftest.py, ``*_helpers.py``), and the bare-metal target's harness (tests/embedded/ holds
    the files it builds; bench/embedded.py uses it too)."""
    top = len(path.parts) == 1 and (path.name == "conftest.py" or path.name.endswith("_helpers.py"))
    return top or path.parts == ("embedded", "harness.py")


def _python_files() -> list[Path]:
    return sorted(p for p in TESTS.rglob("*.py") if "__pycache__" not in p.parts)


def _test_modules() -> list[Path]:
    return [p for p in _python_files() if p.name.startswith("test_")]


def test_every_test_module_is_in_a_stage_folder():
    for stage in STAGES:
        assert (PACKAGE / stage).is_dir() or (PACKAGE / f"{stage}.py").is_file(), f"fmugen has no {stage}"
    astray = [str(p.relative_to(TESTS)) for p in _test_modules()
              if p.parent.parent != TESTS or p.parent.name not in STAGES]
    assert sorted(astray) == sorted(WHOLE), f"test modules outside tests/{{{', '.join(STAGES)}}}/"


def test_helpers_are_in_one_place():
    others = [p.relative_to(TESTS) for p in _python_files() if not p.name.startswith("test_")]
    assert not [str(p) for p in others if not _is_helper(p)], "helpers go into tests/*_helpers.py"
    assert not list(TESTS.rglob("__init__.py")), "no packages in tests/: modules import by name"


def test_test_module_names_are_unique():
    """pytest imports each test module by its file name (rootdir-relative packages need
    __init__.py files), so two stages cannot both have a test_x.py."""
    names = [p.name for p in _test_modules()]
    assert not {n for n in names if names.count(n) > 1}


def _imported_names(path: Path) -> set[str]:
    """The top-level names of every module the file imports, anywhere in it."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_no_test_module_imports_another():
    """Shared functions and constants live in the helpers; a test module is no library."""
    tests = {p.stem for p in _test_modules()}
    offenders = {str(p.relative_to(TESTS)): sorted(_imported_names(p) & tests) for p in _python_files()}
    assert not {k: v for k, v in offenders.items() if v}


#: Third-party modules the package may import only where an extra provides them, with the one
#: line it gives when they are missing (the extra that installs them), by the module they serve.
OPTIONAL_IMPORTS = {"dask": "sweep", "distributed": "sweep", "pandas": "sweep", "pyarrow": "sweep",
                    "pinocchio": "the report's comparison, when installed"}


def test_every_third_party_import_is_a_dependency():
    """A plain ``pip install .`` gives every module the package imports, but for the sweep extra's
    and Pinocchio's (which the code imports where they are used, with a one-line error or a
    fallback): ``fmugen report`` once needed scipy, which only the test extra had."""
    import sys
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    required = {re.split(r"[<>=;\[ ]", d, maxsplit=1)[0].lower().replace("-", "_") for d in project["dependencies"]}
    found: dict[str, str] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
            for name in names:
                found.setdefault(name.split(".")[0], str(path.relative_to(ROOT)))
    third_party = {m: p for m, p in found.items() if m not in sys.stdlib_module_names and m != "fmugen"}
    undeclared = {m: p for m, p in third_party.items() if m not in required and m not in OPTIONAL_IMPORTS}
    assert not undeclared, f"imported but not in pyproject's dependencies: {undeclared}"
