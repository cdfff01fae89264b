"""Build and run the runtime benchmark: fmugen's generated C against Pinocchio, its C++ library
and its own generated code (CasADi).

Usage: ``python bench/runtime/run.py [model ...] [--runs 3]`` (default: panda ur5). For each model
it generates fmugen's C of two variants (symbolic parameters, and ``--fixed-parameters``), writes
the same model as Pinocchio joints and inertias (``model.txt``), generates Pinocchio's crba,
computeCoriolisMatrix, computeGeneralizedGravity, rnea and aba as C through CasADi
(``casadi_gen.cpp``, with and without CasADi's CSE option; ``pip install casadi``), builds
``bench.cpp`` against the ``pin`` wheel (``libpinocchio_default``, see shared/PINOCCHIO_CPP.md
beside the repository; ``pip install cmeel-eigen`` for Eigen's headers) and links one program per
optimisation level of the generated C (gcc -O2, gcc -O3 -march=native). Everything built goes to
``$FMUGEN_BENCH_CACHE`` (default ``~/.cache/fmugen-bench``), outside the repository; the two
C++ programs are compiled once. Runs each program ``--runs`` times, alternating, and writes the
tables to bench/RESULTS.md. bench/derivatives.py runs the same programs on their other task group
(derivatives and regressors against Pinocchio's library, bench/runtime/derivatives.hpp).
"""
from __future__ import annotations

import argparse
import os
import dataclasses
import statistics
import subprocess
import sys
import sysconfig
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: Built programs and generated code live outside the repository (FMUGEN_BENCH_CACHE).
CACHE = Path(os.environ.get("FMUGEN_BENCH_CACHE", Path.home() / ".cache" / "fmugen-bench"))
sys.path.insert(0, str(HERE.parent))

import models  # noqa: E402
import results  # noqa: E402

import fmugen  # noqa: E402
from fmugen.codegen import c_files  # noqa: E402
from fmugen.derive import joint_tree, parameter_values  # noqa: E402

FUNCTIONS = (("M", "mass_matrix", "crba"), ("S", "coriolis_matrix", "computeCoriolisMatrix"),
             ("g", "gravity", "computeGeneralizedGravity"), ("ID", "inverse_dynamics", "rnea"),
             ("FD", "forward_dynamics", "aba"))


def model_text(model: fmugen.Model) -> str:
    """The model as Pinocchio joints (placement, RZ or PZ; a floating base first, as a free-flyer
    with the base's body) and inertias, in bench.cpp's text format (model_text.hpp)."""
    values = parameter_values(model)
    joints = joint_tree(model, values)
    if any(j.multiplier != 1 or j.joint_offset != 0 or j.coordinate != i for i, j in enumerate(joints)):
        raise SystemExit(f"{model.name}: mimic joints and joint offsets are not exported to Pinocchio")
    armature = [float(sp_value(d.gear_ratio**2 * d.motor_inertia, values)) for d in model.drives]
    armature += [0.0] * (len(joints) - len(armature))
    rows = [(j.parent, 0 if j.kind == "revolute" else 1, j.fixed, j.body, arm) for j, arm in zip(joints, armature)]
    if model.floating_base is not None:  # the free-flyer is Pinocchio's joint 1; the others move up by one
        from fmugen.model import Frame

        base = model.floating_base.body
        base = type(base)(*(sp_value(x, values) for x in (base.mass, base.first_moment, base.inertia)))
        rows = [(-1, 2, Frame.identity(), base, 0.0)] + [(r[0] + 1, *r[1:]) for r in rows]
    lines = [str(len(rows))]
    for parent, kind, fixed, body, arm in rows:
        m = float(body.mass)
        c = [float(x) / m for x in body.first_moment]
        Io = [[float(body.inertia[a, b]) for b in range(3)] for a in range(3)]
        cc = sum(x * x for x in c)
        Ic = [[Io[a][b] - m * ((cc if a == b else 0.0) - c[a] * c[b]) for b in range(3)] for a in range(3)]
        numbers = [*(float(x) for x in fixed.rotation), *(float(x) for x in fixed.translation), m, *c,
                   Ic[0][0], Ic[1][1], Ic[2][2], Ic[0][1], Ic[0][2], Ic[1][2], arm]
        lines.append(f"{parent} {kind} " + " ".join(repr(x) for x in numbers))
    lines.append(" ".join(repr(float(sp_value(g, values))) for g in model.gravity))
    return "\n".join(lines) + "\n"


def sp_value(expr, values):
    import sympy as sp

    return sp.sympify(expr).xreplace(values)


CASADI = (("casadi", 0), ("casadi-cse", 1))


@dataclasses.dataclass(frozen=True)
class Variant:
    """One fmugen build of the model as bench.cpp sees it (variants.h's ``Variant``)."""

    label: str
    name: str
    np: int  # parameters in p[]
    nu: int  # columns of dqdd_du (generalized forces, then external force components)
    nY: int  # columns of the regressor
    nYb: int  # columns of the base regressor
    pin_columns: tuple[int, ...]  # per Pinocchio regressor column, fmugen's Y column
    base_columns: tuple[int, ...]  # the columns of Y the base regressor holds
    friction: tuple[int, ...]  # positions in p of the friction parameters


#: Pinocchio's order of a body's ten dynamic parameters (Inertia::toDynamicParameters).
PIN_KEYS = ("M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")


def variant(label: str, dyn) -> Variant:
    """What bench.cpp needs to know of one derivation besides its functions."""
    from fmugen.derive.base import base_of
    from fmugen.derive.regressor import BODY_KEYS, regressor

    symbols = [prm.symbol for prm in dyn.parameters]
    reg = regressor(dyn)  # a floating base's body first, as Pinocchio's free-flyer (joint 1)
    columns = []
    for b in range(len(reg.links)):
        for key in PIN_KEYS:
            j = 10 * b + BODY_KEYS.index(key)
            if not reg.names[j].startswith(key + "_"):
                raise SystemExit(f"{dyn.name}: regressor column {j} is {reg.names[j]}, expected {key}_*")
            columns.append(j)
    friction = set()
    for d in dyn.model.drives:
        for e in (d.viscous, d.motor_viscous, d.coulomb):
            friction |= sp_free(e)
    return Variant(label, dyn.name, len(symbols), dyn.nv + len(dyn.inputs), reg.Y.shape[1],
                   len(base_of(dyn).independent), tuple(columns), tuple(base_of(dyn).independent),
                   tuple(i for i, s in enumerate(symbols) if s in friction))


def sp_free(expr) -> set:
    import sympy as sp

    return sp.sympify(expr).free_symbols


#: The functions of variants.h's ``Variant`` in its order: their inputs after ``w``, their outputs.
PREPARED_ARGUMENTS = (
    ("mass_matrix", ("q",), ("M",)), ("coriolis_matrix", ("q", "qd"), ("S",)), ("gravity", ("q",), ("g",)),
    ("inverse_dynamics", ("q", "qd", "qdd"), ("tau",)), ("forward_dynamics", ("q", "qd", "u"), ("qdd",)),
    ("friction", ("q", "qd"), ("f",)),
    ("inverse_dynamics_derivatives", ("q", "qd", "qdd"), ("dtau_dq", "dtau_dqd")),
    ("forward_dynamics_derivatives", ("q", "qd", "u"), ("dqdd_dq", "dqdd_dqd", "dqdd_du")),
    ("regressor", ("q", "qd", "qdd"), ("Y",)), ("base_regressor", ("q", "qd", "qdd"), ("Yb",)))


def glue(variants: list[Variant], casadi: list[tuple[str, str]], headers: dict[str, str]) -> str:
    """C source of the tables of generated functions (see variants.h); a function that a
    variant's header (``headers[name]``) does not declare is NULL (a floating base's S, say)."""
    lines = ["/* generated by bench/runtime/run.py */", "#include <stddef.h>", '#include "variants.h"']
    for _, prefix in casadi:
        for f in ("M", "S", "g", "ID", "FD"):
            lines.append(f"int {prefix}_{f}(const double **, double **, long long *, double *, int);")
            lines.append(f"int {prefix}_{f}_work(long long *, long long *, long long *, long long *);")
    lines.append("const CasadiVariant CASADI_VARIANTS[] = {")
    for label, prefix in casadi:
        evals = ", ".join(f"{prefix}_{f}" for f in ("M", "S", "g", "ID", "FD"))
        works = ", ".join(f"{prefix}_{f}_work" for f in ("M", "S", "g", "ID", "FD"))
        lines.append(f'    {{"{label}", {{{evals}}}, {{{works}}}}},')
    lines += ["};", f"const int N_CASADI_VARIANTS = {len(casadi)};"]
    lines += [f'#include "{v.name}_dynamics.h"' for v in variants]
    for v in variants:
        lines.append(f"static const int bench_{v.name}_pin_columns[] = {{{', '.join(map(str, v.pin_columns))}}};")
        lines.append(f"static const int bench_{v.name}_base_columns[] = {{{', '.join(map(str, v.base_columns))}}};")
        lines.append(f"static const int bench_{v.name}_friction[] = {{{', '.join(map(str, v.friction or (-1,)))}}};")
    for v in variants:  # the prepared functions behind variants.h's signatures (tail calls)
        lines.append(f"static void bench_{v.name}_prepare(double *w) {{ {v.name}_prepare(w, ({v.name}_prepared *)w); }}")
        for f, inputs, outputs in PREPARED_ARGUMENTS:
            if f"{v.name}_{f}_prepared(" not in headers[v.name]:
                continue
            args = inputs + outputs
            params = ", ".join([f"const double *{a}" for a in inputs] + [f"double *{a}" for a in outputs])
            lines.append(f"static int call_{v.name}_{f}(const double *w, {params}) "
                         f"{{ return {v.name}_{f}_prepared((const {v.name}_prepared *)w, {', '.join(args)}); }}")
    lines += ["const Variant VARIANTS[] = {"]
    for v in variants:
        fns = ", ".join(f"call_{v.name}_{f}" if f"{v.name}_{f}_prepared(" in headers[v.name] else "NULL"
                        for f, *_ in PREPARED_ARGUMENTS)
        lines.append(f'    {{"{v.label}", {v.np}, (int)(sizeof({v.name}_prepared) / sizeof(double)), '
                     f'{v.name}_default_parameters, bench_{v.name}_prepare, {fns}, {v.nu}, {v.nY}, {v.nYb}, '
                     f'bench_{v.name}_pin_columns, bench_{v.name}_base_columns, bench_{v.name}_friction, {len(v.friction)}}},')
    lines += ["};", f"const int N_VARIANTS = {len(variants)};", ""]
    return "\n".join(lines)


def bench_object(build: Path) -> Path:
    """bench.cpp compiled once (it does not depend on the model; a header-heavy compile)."""
    import hashlib

    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    source = HERE / "bench.cpp"
    flags = ["-std=c++17", "-O2", "-DNDEBUG", "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
             "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
             "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12", f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}",
             f"-I{HERE}"]
    text = "".join((HERE / f).read_text() for f in ("bench.cpp", "derivatives.hpp", "variants.h", "model_text.hpp"))
    # the key: the sources and the flags, not the folder they are read from (worktrees share the cache)
    key = hashlib.sha256((text + " ".join(flags[:-1])).encode())
    obj = CACHE / f"bench-{key.hexdigest()[:12]}.o"
    if not obj.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        print(f"compiling {source.name} against Pinocchio (once; a few minutes on 2 cores) ...", flush=True)
        subprocess.run(["g++", *flags, "-c", str(source), "-o", str(obj)], check=True)
    return obj


def casadi_generator() -> Path:
    """casadi_gen.cpp compiled once against the pin and casadi wheels (header-only, -O1)."""
    import hashlib

    import casadi

    site = Path(sysconfig.get_paths()["purelib"])
    prefix, lib = site / "cmeel.prefix", Path(casadi.__file__).parent
    source = HERE / "casadi_gen.cpp"
    flags = ["-std=c++17", "-O1", "-DNDEBUG", "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
             "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
             f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}", f"-I{lib / 'include'}"]
    text = source.read_text() + (HERE / "model_text.hpp").read_text()
    key = hashlib.sha256((text + " ".join(flags)).encode()).hexdigest()[:12]
    exe = CACHE / f"casadi_gen-{key}"
    if not exe.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        print("compiling casadi_gen.cpp against Pinocchio and CasADi (once; minutes on 2 cores) ...", flush=True)
        subprocess.run(["g++", *flags, str(source), "-o", str(exe), f"-L{lib}", f"-Wl,-rpath,{lib}", "-lcasadi"],
                       check=True)
    return exe


def casadi_operations(text: str) -> list[int]:
    """Arithmetic operators (+ - * /) in each of CasADi's generated functions, in order."""
    import re

    bodies = re.split(r"^static int casadi_f\d+\(", text, flags=re.M)[1:]
    return [sum(len(re.findall(r"[-+*/]", line.split("=", 1)[1])) for line in body.split("\n}")[0].splitlines()
                if re.match(r"\s*a\d+=", line)) for body in bodies]


OPTIMISATIONS = {"O2": ["-O2"], "O3": ["-O3", "-march=native"]}


def build(name: str, folder: Path) -> tuple[dict[str, Path], Path, dict]:
    """Generate and compile the benchmark of one model; returns the program, its model file and op counts."""
    model = models.load(name)
    folder.mkdir(parents=True, exist_ok=True)
    variants, ops, c_sources, headers = [], {}, [], {}
    for label, fixed in (("symbolic", False), ("fixed", True)):
        cname = f"{model.name}_{label}"
        dyn = fmugen.derive(dataclasses.replace(model, name=cname), fixed_parameters=fixed)
        code, files = c_files(dyn)
        for fname, text in files.items():
            (folder / fname).write_text(text)
        variants.append(variant(label, dyn))
        headers[cname] = files[f"{cname}_dynamics.h"]
        ops[label] = code.operations
        c_sources += [f for f in files if f.endswith(".c")]
    (folder / "model.txt").write_text(model_text(model))
    casadi = []
    for label, cse in CASADI:
        prefix = f"{model.name}_{label.replace('-', '_')}"
        subprocess.run([str(casadi_generator()), str(folder / "model.txt"), str(folder / f"{prefix}.c"), prefix,
                        str(cse)], check=True, capture_output=True)
        casadi.append((label, prefix))
        c_sources.append(f"{prefix}.c")
        fn_ops = casadi_operations((folder / f"{prefix}.c").read_text())
        ops[label] = {fn: {"adds": o, "muls": 0} for (_, fn, _), o in zip(FUNCTIONS, fn_ops)}
    (folder / "glue.c").write_text(glue(variants, casadi, headers))
    c_sources.append("glue.c")
    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    exes = {}
    for opt, flags in OPTIMISATIONS.items():
        objects = []
        for source in c_sources:
            obj = folder / source.replace(".c", f".{opt}.o")
            subprocess.run(["gcc", "-std=c99", *flags, "-c", str(folder / source), f"-I{folder}", f"-I{HERE}",
                            "-o", str(obj)], check=True)
            objects.append(str(obj))
        exes[opt] = folder / f"bench-{opt}"
        subprocess.run(["g++", str(bench_object(CACHE)), *objects, f"-L{prefix / 'lib'}",
                        f"-Wl,-rpath,{prefix / 'lib'}", "-lpinocchio_default", "-o", str(exes[opt])], check=True)
    return exes, folder / "model.txt", ops


def run(exes: dict[str, Path], model_file: Path, runs: int, group: str = "dynamics", states: int = 1000,
        rounds: int = 51) -> dict[str, list[dict]]:
    """Run each program ``runs`` times, alternating in a shuffled order; per optimisation level a
    list (one per run) mapping (function, implementation) to (µs, max rel diff, FD error).
    ``group``: bench.cpp's task group, ``dynamics`` (M, S, g, ID, FD) or ``derivatives``; each
    task is timed in ``rounds`` rounds of one pass over ``states`` random states."""
    import random

    out: dict[str, list[dict]] = {opt: [] for opt in exes}
    rng = random.Random(1)
    for _ in range(runs):
        for opt in rng.sample(sorted(exes), len(exes)):
            text = subprocess.run([str(exes[opt]), str(model_file), str(states), str(rounds), group], check=True, capture_output=True,
                                  text=True).stdout
            rows = {}
            for line in text.splitlines():
                parts = line.split()
                if len(parts) == 5 and not line.startswith("#") and parts[0] != "function":
                    rows[parts[0], parts[1]] = tuple(float(x) if x != "-" else None for x in parts[2:])
            out[opt].append(rows)
    return out


FLAGS = {"O2": "gcc -O2", "O3": "gcc -O3 -march=native"}


def table(runs: list[dict], ops: dict) -> str:
    """The table of one model at one optimisation level."""
    med = statistics.median
    rows = []
    for key, fn, pin_fn in FUNCTIONS:
        t = {impl: med(r[key, impl][0] for r in runs) for impl in ("pinocchio", "casadi", "casadi-cse",
                                                                   "symbolic", "fixed") if (key, impl) in runs[0]}
        anchor = min(("casadi", "casadi-cse"), key=t.get)
        row = [key, f"`{pin_fn}`", f"{t['pinocchio']:.3f}", f"{t[anchor]:.3f} ({anchor.replace('casadi', '').strip('-') or 'default'})",
               ops[anchor][fn]["adds"]]
        for variant in ("symbolic", "fixed"):
            if (key, variant) not in runs[0]:  # not generated (a floating base's S)
                row += ["-", "-", "-"]
                continue
            ratio = med(r[key, variant][0] / r[key, anchor][0] for r in runs)
            o = ops[variant][fn]
            ok = "yes" if ratio <= 0.7 else "**no**"
            row += [f"{t[variant]:.3f}", f"{ratio:.2f} ({ok})", o["adds"] + o["muls"]]
        if key == "FD":
            err = {impl: max(r[key, impl][2] for r in runs) for impl in ("pinocchio", anchor, "symbolic", "fixed")}
            row.append(" / ".join(f"{err[i]:.0e}" for i in ("pinocchio", anchor, "symbolic", "fixed")))
        else:
            row.append("")
        rows.append(row)
    header = ["fn", "Pinocchio", "Pinocchio µs", "CasADi-Pinocchio µs (faster of default/cse)", "CasADi ops",
              "fmugen µs", "ratio to CasADi (≤ 0.7?)", "ops", "fixed µs", "fixed ratio", "fixed ops",
              "FD error vs long double: pin / CasADi / fmugen / fixed"]
    return results.table(header, rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=["panda", "ur5", "anymal_b"])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    sections = [
        f"Machine: {results.machine()}. Pinocchio {pin_version()}, CasADi {casadi_version()}. One program per "
        "optimisation level of the generated C (fmugen's and CasADi's; Pinocchio's library is the "
        "prebuilt libpinocchio_default either way); in it every (function, implementation) is timed in each of "
        f"51 rounds in a shuffled order, one pass over 1000 random states per round; {args.runs} runs of each "
        "program, alternating; µs = median over runs of the median over rounds; ratio = fmugen / "
        "CasADi-generated Pinocchio, measured in the same process (median over the runs). Target ≤ 0.7.",
        "What each side computes. Pinocchio (library and CasADi-generated): crba (M, armature included, "
        "symmetrised for the generated one), computeCoriolisMatrix (its C with C q̇ = the Coriolis and centrifugal "
        "terms), computeGeneralizedGravity, rnea and aba (default LOCAL convention), the parameters built in as "
        "numbers, no friction. fmugen: M, the Christoffel S (S q̇ = Pinocchio's C q̇, Ṁ − 2S skew), g, and "
        "inverse and forward dynamics *with* the model's friction (viscous and tanh-smoothed Coulomb, tunable "
        "and so evaluated in the symbolic build, its tanh skipped at run time where the Coulomb level is 0, folded "
        "away where 0 in the fixed build); forward dynamics is the articulated-body algorithm on the tape "
        "(fmugen's default for a tree without mimic joints; no M, no Cholesky). Both fmugen builds regroup the "
        "inertial parameters (fmugen/derive/regroup.py: what a link's YY, MZ and M contribute is carried to its "
        "parent, exactly). `symbolic` takes every parameter at run time: the work that depends on the parameters "
        "alone is done by `<name>_prepare` once per parameter vector, outside the timing, and the timed calls are "
        "the `*_prepared` functions (the FMU calls them the same way); `fixed` has the parameters built in as "
        "numbers, like CasADi's. "
        "CasADi ops are the + − × / operators in its generated C (sign changes included); fmugen's are adds + "
        "muls after sharing. FD error: max over 50 states of |qdd − qdd_ref|∞ / max(1, |qdd_ref|∞), the reference "
        "Pinocchio's aba in long double (80-bit)."]
    for name in args.models:
        exes, model_file, ops = build(name, CACHE / "runtime" / name)
        runs = run(exes, model_file, args.runs)
        for opt in OPTIMISATIONS:
            sections.append(f"### {name} ({models.source(models.load(name))}), {FLAGS[opt]}\n\n" + table(runs[opt], ops))
            print(sections[-1], flush=True)
    results.write_section("runtime", "## Runtime: generated C vs Pinocchio's own generated code (bench/runtime)\n\n"
                          + "\n\n".join(sections))
    return 0


def casadi_version() -> str:
    import casadi

    return casadi.__version__


def pin_version() -> str:
    try:
        import pinocchio

        return pinocchio.__version__
    except ImportError:  # pragma: no cover
        return "?"


if __name__ == "__main__":
    sys.exit(main())
