"""Integration layer: the runtime refuses to instantiate with a generated config whose table
does not fit its slot layout (c_runtime/fmugen_slots.c, fmugen_check_config), naming the first
value reference that does not fit: a generator bug must not become a wrong simulation."""
from __future__ import annotations

import ctypes as C
import re
import subprocess

import pytest
from fmpy import read_model_description

from conftest import dynamics
from fmi_helpers import unpack_sources
from fmugen.fmu.build import find_compiler
from fmugen.fmu.description import CONFIG_HEADER
from fmugen.fmu.variables import variable_table

MODEL = "double_pendulum"
LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_int, C.c_char_p, C.c_char_p)


def _vr(name: str) -> int:
    return next(v.vr for v in variable_table(dynamics(MODEL)) if v.name == name)


def _first_parameter() -> int:
    return next(v.vr for v in variable_table(dynamics(MODEL)) if v.role == "TUNABLE")


#: (what is wrong, edit of the config text, the value reference the refusal must name)
BROKEN = [
    ("an output with a parameter's role",
     lambda h: h.replace('{"T", FMUGEN_ROLE_OUTPUT,', '{"T", FMUGEN_ROLE_TUNABLE,'), lambda: _vr("T")),
    ("a calculated variable settable",
     lambda h: re.sub(r'(\{"E", FMUGEN_ROLE_OUTPUT, [^,]+, )0\}', r"\1FMUGEN_SET_INIT}", h), lambda: _vr("E")),
    ("the parameters' block one slot late, over T",
     lambda h: re.sub(r"#define FMUGEN_SLOT_P (\d+)", lambda m: f"#define FMUGEN_SLOT_P {int(m[1]) + 1}", h),
     _first_parameter),  # the first parameter is in no block now
    ("a default integrator that is no item",
     lambda h: re.sub(r"#define FMUGEN_DEFAULT_INTEGRATOR \d+", "#define FMUGEN_DEFAULT_INTEGRATOR 99", h),
     lambda: _vr("solver.integrator")),
]


def _instantiate(fmu, folder, edit) -> tuple[int, list[str]]:
    """The sources of the model's FMI 3 FMU (without exact derivatives) with the configuration
    header edited, compiled, instantiated: whether that worked, and the messages."""
    path = fmu(MODEL, 3, False)
    token = read_model_description(str(path)).guid
    sources = unpack_sources(path, folder)
    header = (folder / CONFIG_HEADER).read_text()
    assert edit(header) != header, "the edit must change the config"
    (folder / CONFIG_HEADER).write_text(edit(header))
    binary = folder / f"{MODEL}.so"
    cmd = [*find_compiler(), "-std=c99", "-O0", "-shared", "-fPIC", f"-I{folder}", *map(str, sources),
           "-o", str(binary), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    lib = C.CDLL(str(binary))
    messages: list[str] = []
    logger = LOGGER(lambda env, status, category, message: messages.append(message.decode()))
    f = lib.fmi3InstantiateCoSimulation
    f.restype = C.c_void_p
    f.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, C.c_bool, C.c_bool,
                  C.c_void_p, C.c_size_t, C.c_void_p, LOGGER, C.c_void_p]
    instance = f(b"layout", token.encode(), None, False, False, False, False, None, 0, None, logger, None)
    if instance:
        lib.fmi3FreeInstance.argtypes = [C.c_void_p]
        lib.fmi3FreeInstance(instance)
    return bool(instance), messages


@pytest.mark.slow
@pytest.mark.parametrize("what, edit, vr", BROKEN, ids=[b[0] for b in BROKEN])
def test_an_inconsistent_config_is_refused_at_instantiation(what, edit, vr, fmu, tmp_path):
    created, messages = _instantiate(fmu, tmp_path, edit)
    assert not created, what
    assert any(f"inconsistent with the slot layout at value reference {vr()}" in m for m in messages), messages


@pytest.mark.slow  # (about 2 to 3 s: the quick subset stays under 2 min)
def test_the_generated_config_is_accepted(fmu, tmp_path):
    created, messages = _instantiate(fmu, tmp_path, lambda h: h + "/* unchanged */\n")
    assert created, messages
