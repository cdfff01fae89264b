"""Build a model's generated C bare-metal for Cortex-M and run it under QEMU (a test asset).

Input: a derived model, a target (``m4``: Cortex-M4F in float on ``mps2-an386``; ``m7``:
Cortex-M7 in double on ``mps2-an500``), states and a folder. Output: the ELF with the object's
per-function text sizes and stack usage (:class:`Build`), and what the target printed, parsed
(:class:`Run`): each result as a numpy array and each function's instructions per call.

Used by tests/codegen/test_embedded.py and bench/embedded.py. The target side is startup.c (vector
table, reset handler, FPU enable, semihosting), cortex_m.ld and main.c in this folder; this
module writes ``harness_model.h`` (the model's names and the states as exact hex literals).

Instruction counts: QEMU runs with ``-icount shift=ICOUNT_SHIFT``, so its virtual clock advances
2**shift ns per guest instruction, and main.c reads a CMSDK timer clocked from that virtual
clock around REPEAT calls. Two calibration runs of 1000 and 2000 nop instructions give the
ticks per instruction (their difference is exactly 1000 instructions). QEMU counts instructions, not cycles: pipeline stalls, flash wait states, FPU
latencies (a VDIV or VSQRT takes 14 cycles on an M4) and caches are not modelled.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import fmugen
from fmugen.fmu.build import C_FLAGS

HERE = Path(__file__).resolve().parent
GCC = "arm-none-eabi-gcc"
QEMU = "qemu-system-arm"
#: 2**shift ns of virtual time per instruction (the timer then ticks 25.6 times per instruction).
ICOUNT_SHIFT = 10
CALIBRATION = 1000
#: Flags for the generated code on the target: the package's own (C_FLAGS) with what the issue
#: asks of float code, for both; the tests' STRICT_FLOAT_C (tests/conftest.py), which this
#: module cannot import (bench/embedded.py uses it without the test tree), and
#: tests/codegen/test_embedded.py checks that the two are the same.
STRICT = (*C_FLAGS, "-Wdouble-promotion", "-Wfloat-conversion", "-Werror")


@dataclass(frozen=True)
class Target:
    """A Cortex-M core, the precision fmugen's C uses on it and the QEMU machine that runs it."""

    name: str
    precision: str
    machine: str
    cpu: str
    flags: tuple[str, ...]


TARGETS = {
    "m4": Target("m4", "float", "mps2-an386", "cortex-m4",
                 ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")),
    "m7": Target("m7", "double", "mps2-an500", "cortex-m7",
                 ("-mcpu=cortex-m7", "-mthumb", "-mfpu=fpv5-d16", "-mfloat-abi=hard")),
}


def missing_tools() -> str | None:
    """Why the target tests cannot run here (``None`` when they can)."""
    for tool, package in ((GCC, "gcc-arm-none-eabi and libnewlib-arm-none-eabi"), (QEMU, "qemu-system-arm")):
        if shutil.which(tool) is None:
            return f"{tool} is not installed (Debian: apt-get install {package})"
    return None


@dataclass(frozen=True)
class States:
    """States to evaluate at, one row each; every value exactly a float32 (so float and double
    builds and the host all see the same numbers)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray
    fext: np.ndarray

    @staticmethod
    def random(dyn: fmugen.Dynamics, count: int, seed: int) -> "States":
        """Uniform draws; a floating base's q has a random unit quaternion (unit in double to
        float32's round-off: the functions read the quaternion as it is, on either side)."""
        rng = np.random.default_rng(seed)
        nq, nv, nf = dyn.nq, dyn.nv, len(dyn.inputs)

        def draw(scale: float, width: int) -> np.ndarray:
            return rng.uniform(-scale, scale, (count, width)).astype(np.float32).astype(float)

        q = draw(2.5, nq)
        if dyn.floating_base:
            quat = rng.normal(size=(count, 4))
            q[:, 3:7] = (quat / np.linalg.norm(quat, axis=1, keepdims=True)).astype(np.float32)
        return States(q, draw(1.5, nv), draw(4.0, nv), draw(20.0, nv), draw(10.0, nf))


@dataclass
class Build:
    """An ELF for one target, and the sizes of the model's object."""

    elf: Path
    target: Target
    text: dict[str, int] = field(default_factory=dict)   # function -> bytes of .text
    stack: dict[str, int] = field(default_factory=dict)  # function -> bytes (-fstack-usage)
    undefined: set[str] = field(default_factory=set)     # symbols the model's object needs
    linked: set[str] = field(default_factory=set)        # every symbol of the ELF
    code: dict[str, int] = field(default_factory=dict)   # the ELF's code symbols -> bytes


@dataclass
class Run:
    """What the target printed: results per (name, state) with their status, and counts."""

    values: dict[tuple[str, int], np.ndarray]
    status: dict[tuple[str, int], int]
    instructions: dict[str, float]
    output: str
    stack: dict[str, int] = field(default_factory=dict)  # bytes a call used, callees included


def _literal(x: float, precision: str) -> str:
    return float(x).hex() + ("f" if precision == "float" else "")


def _array(name: str, rows: np.ndarray, precision: str) -> str:
    width = max(rows.shape[1], 1)
    body = ",\n".join("    {" + ", ".join([_literal(v, precision) for v in row] or ["0"]) + "}" for row in rows)
    return f"static const real {name}[NCASES][{width}] = {{\n{body}\n}};\n"


def harness_header(dyn: fmugen.Dynamics, states: States, precision: str, repeat: int,
                   frames: int = 0) -> str:
    """``harness_model.h``: the model's names for main.c and the states."""
    name, nf = dyn.name, len(dyn.inputs)
    fext = ", fext" if nf else ""
    lines = [
        f"/* harness_model.h - {name} for main.c (written by harness.py) */",
        f'#include "{name}_dynamics.h"',
        f"typedef {name}_real real;",
        f"#define NQ {name.upper()}_NQ /* entries of q */",
        f"#define NV {name.upper()}_NV /* of qd, qdd, u and the results */" if dyn.floating_base else "#define NV NQ",
        f"#define NP {name.upper()}_NP",
        f"#define NCASES {len(states.q)}",
        f"#define REPEAT {repeat}",
        f"#define NFRAMES {name.upper()}_NFRAMES" if frames else "#define NFRAMES 0",
        f"#define DEFAULT_PARAMETERS {name}_default_parameters",
        "/* the parameters are prepared once; the calls are the *_prepared functions */",
        f"#define PREPARED {name}_prepared",
        f"#define PREPARE {name}_prepare",
        f"#define MASS_MATRIX {name}_mass_matrix_prepared",
        f"#define GRAVITY {name}_gravity_prepared",
        f"#define INVERSE_DYNAMICS(w, q, qd, qdd, fext, tau) {name}_inverse_dynamics_prepared(w, q, qd, qdd{fext}, tau)",
        f"#define FORWARD_DYNAMICS {name}_forward_dynamics_prepared",
    ]
    if dyn.floating_base:  # h = c + g, a floating base's velocity and gravity terms (main.c adds them)
        lines.append(f"#define CORIOLIS {name}_coriolis_prepared")
    if frames:
        lines += [f"#define FRAME_POSE {name}_frame_pose_prepared",
                  f"#define FRAME_JACOBIAN {name}_frame_jacobian_prepared"]
    u = np.hstack([states.u, states.fext])
    for label, rows in (("Q", states.q), ("QD", states.qd), ("QDD", states.qdd), ("U", u), ("FEXT", states.fext)):
        lines.append(_array(label, rows, precision))
    return "\n".join(lines) + "\n"


def _run(cmd: list[str], what: str, timeout: float = 300) -> str:
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    if result.returncode != 0:
        raise RuntimeError(f"{what} failed (exit {result.returncode}): {' '.join(cmd)}\n{result.stdout}{result.stderr}")
    return result.stdout


def build(dyn: fmugen.Dynamics, target: Target, folder: Path, states: States, repeat: int = 5,
          optimize: str = "-O2") -> Build:
    """Generate the model's C in the target's precision, compile it strictly and link the ELF.

    main.c evaluates every kinematic frame too; the counts of ``pose`` and ``jacobian`` are those
    of the last frame (a force point where the model has one, else the last link).
    """
    folder = Path(folder)
    frames = len(dyn.frame_names)
    fmugen.write_c(dyn, folder, precision=target.precision)
    (folder / "harness_model.h").write_text(harness_header(dyn, states, target.precision, repeat, frames))
    flags = [*target.flags, optimize, "-ffunction-sections", "-fdata-sections"]
    model_obj = folder / f"{dyn.name}_dynamics.o"
    _run([GCC, *STRICT, *flags, "-fstack-usage", "-c", str(folder / f"{dyn.name}_dynamics.c"), "-o", str(model_obj)],
         "compiling the generated C")
    objects = [model_obj]
    for source in ("startup.c", "main.c"):
        obj = folder / source.replace(".c", ".o")
        _run([GCC, "-std=c99", "-Wall", "-Wextra", "-Werror", *flags, f"-I{folder}", f"-I{HERE}", "-c",
              str(HERE / source), "-o", str(obj)], f"compiling {source}")
        objects.append(obj)
    elf = folder / f"{dyn.name}_{target.name}.elf"
    _run([GCC, *target.flags, "-nostartfiles", "--specs=nano.specs", "--specs=nosys.specs", "-Wl,--gc-sections",
          "-T", str(HERE / "cortex_m.ld"), *map(str, objects), "-o", str(elf), "-lm"], "linking")
    result = Build(elf, target)
    prefix = f"{dyn.name}_"
    for line in _run(["arm-none-eabi-size", "-A", str(model_obj)], "size").splitlines():
        m = re.match(r"\.text\.(\S+)\s+(\d+)", line)
        if m and m.group(1).startswith(prefix):
            result.text[m.group(1)[len(prefix):]] = int(m.group(2))
    for line in (folder / f"{dyn.name}_dynamics.su").read_text().splitlines():
        fn, size = line.split("\t")[0].rsplit(":", 1)[1], int(line.split("\t")[1])
        result.stack[fn[len(prefix):] if fn.startswith(prefix) else fn] = size
    nm = _run(["arm-none-eabi-nm", "-u", str(model_obj)], "nm")
    result.undefined = {line.split()[-1] for line in nm.splitlines() if line.strip()}
    nm = _run(["arm-none-eabi-nm", str(elf)], "nm")
    result.linked = {line.split()[-1] for line in nm.splitlines() if line.strip()}
    for line in _run(["arm-none-eabi-nm", "-S", str(elf)], "nm").splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "Tt":
            result.code[parts[3]] = int(parts[1], 16)
    return result


def run(built: Build, dyn: fmugen.Dynamics, timeout: float = 120) -> Run:
    """Run the ELF under QEMU and parse what it printed."""
    t = built.target
    # semihosting output on a stdio chardev (without one QEMU writes it to stderr)
    cmd = [QEMU, "-M", t.machine, "-cpu", t.cpu, "-nographic", "-monitor", "none", "-serial", "none",
           "-chardev", "stdio,id=semihost", "-semihosting-config", "enable=on,target=native,chardev=semihost",
           "-icount", f"shift={ICOUNT_SHIFT}", "-kernel", str(built.elf)]
    output = _run(cmd, f"QEMU ({t.machine})", timeout)
    dtype = np.float32 if t.precision == "float" else np.float64
    values, status, ticks, stack = {}, {}, {}, {}
    for line in output.splitlines():
        parts = line.split()
        if parts[:2] == ["count", "stack"]:
            stack[parts[2]] = int(parts[3])
        elif parts[:1] == ["count"]:
            ticks[parts[1]] = int(parts[2])
        elif len(parts) == 4:
            key = (parts[0], int(parts[1]))
            status[key] = int(parts[2])
            values[key] = np.frombuffer(bytes.fromhex(parts[3]), dtype=dtype).astype(float)
    if "nop2" not in ticks:
        raise RuntimeError(f"the target printed no counts:\n{output}")
    per_instruction = (ticks["nop2"] - ticks["nop"]) / CALIBRATION
    repeat = int(re.search(r"#define REPEAT (\d+)", (built.elf.parent / "harness_model.h").read_text()).group(1))
    instructions = {k: (v - ticks["empty"]) / per_instruction / repeat for k, v in ticks.items()
                    if k not in ("nop", "nop2", "empty")}
    instructions["ticks_per_instruction"] = per_instruction
    return Run(values, status, instructions, output, stack)
