"""The generated C on the target: bare-metal Cortex-M4F (float) and Cortex-M7 (double) under QEMU.

For the PUMA 560, the Panda and a quadruped on a floating base the C is cross-compiled with Debian's gcc-arm-none-eabi and
newlib (float: ``-mfpu=fpv4-sp-d16``, double: ``-mfpu=fpv5-d16``, both ``-mfloat-abi=hard``),
linked with tests/embedded/ (vector table, reset handler that enables the FPU, linker script)
and run under qemu-system-arm (``mps2-an386``, ``mps2-an500``); results come back through
semihosting as raw bytes and are compared with the host's double library at the same states.
Skipped only where arm-none-eabi-gcc or qemu-system-arm is missing (failed instead under
``FMUGEN_REQUIRE_TOOLCHAINS``, which .ci/run sets; it installs them).
"""
from __future__ import annotations

import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from conftest import STRICT_FLOAT_C, TESTS, missing, relative, robot_dynamics

sys.path.insert(0, str(TESTS / "embedded"))
import harness  # noqa: E402

#: Two arms and a quadruped on a floating base (q of NQ = 7 + n entries with its quaternion, the
#: rest of NV = 6 + n; besides M, g, ID, FD and the frames also h = c + g).
ROBOTS = ("puma560", "panda", "quadruped_fb")
#: max|target - host| / max|host| per state: float results (the issue's bounds) and double;
#: for "frames", R, x and J of every frame, max|target - host| (their entries are of order 1).
TOLERANCE = {"float": {"M": 1e-5, "g": 1e-5, "h": 1e-5, "ID": 1e-5, "FD": 1e-3, "frames": 1e-5},
             "double": {"M": 1e-12, "g": 1e-12, "h": 1e-12, "ID": 1e-12, "FD": 1e-12, "frames": 1e-12}}
DOUBLE_LIBM = frozenset("sin cos tan sqrt tanh exp log pow atan2 asin acos sinh cosh fabs sincos".split())
#: The soft-float double routines of the ARM run-time ABI that an M4F would need for double code.
SOFT_DOUBLE = ("__aeabi_d", "__aeabi_f2d", "__aeabi_i2d", "__aeabi_ui2d", "__aeabi_l2d")

pytestmark = [pytest.mark.toolchain, pytest.mark.slow]


@pytest.fixture(scope="module", autouse=True)
def _target_tools() -> None:
    reason = harness.missing_tools()
    if reason is not None:
        missing(reason)


def test_the_target_builds_take_the_tests_strict_float_flags():
    assert sorted(harness.STRICT) == sorted(STRICT_FLOAT_C)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every (robot, target): its build, what it printed, its states. Built in parallel."""
    jobs = [(robot, target) for robot in ROBOTS for target in harness.TARGETS]
    dyns = {robot: robot_dynamics(robot) for robot in ROBOTS}

    def one(job):
        robot, target = job
        dyn = dyns[robot]
        states = harness.States.random(dyn, 3, seed=5)
        built = harness.build(dyn, harness.TARGETS[target], tmp_path_factory.mktemp(f"{robot}_{target}"), states)
        return job, (built, harness.run(built, dyn), states)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(one, jobs))


@pytest.mark.parametrize("robot", ROBOTS)
def test_float_build_for_the_m4_has_no_double_arithmetic(robot, runs):
    built = runs[robot, "m4"][0]
    assert built.undefined <= {f + "f" for f in DOUBLE_LIBM}, sorted(built.undefined)
    # not in the generated object, and not pulled in by anything else of the image either
    double = sorted(s for s in built.linked if s.startswith(SOFT_DOUBLE) or s in DOUBLE_LIBM)
    assert not double, f"double routines in the M4 image: {double}"


@pytest.mark.parametrize("robot", ROBOTS)
def test_double_build_for_the_m7_uses_its_double_fpu(robot, runs):
    built = runs[robot, "m7"][0]
    soft = sorted(s for s in built.linked if s.startswith(SOFT_DOUBLE))
    assert not soft, f"soft-float double routines in the M7 image: {soft}"


@pytest.mark.parametrize("target", sorted(harness.TARGETS))
@pytest.mark.parametrize("robot", ROBOTS)
def test_target_agrees_with_the_host_double_build(robot, target, runs, robot_library):
    built, run, states = runs[robot, target]
    lib = robot_library(robot)
    precision = harness.TARGETS[target].precision
    assert set(run.status.values()) == {0}, run.output
    worst = {k: 0.0 for k in TOLERANCE[precision] if k != "h" or lib.floating_base}
    conditions = []
    nf = lib.n_external
    for k in range(len(states.q)):
        q, qd, qdd, u = states.q[k], states.qd[k], states.qdd[k], states.u[k]
        fext = states.fext[k] if nf else None
        host = {"M": lib.M(q).ravel(), "g": lib.g(q), "ID": lib.inverse_dynamics(q, qd, qdd, fext=fext),
                "FD": lib.forward_dynamics(q, qd, u, fext=fext)}
        if lib.floating_base:
            host["h"] = lib.c(q, qd) + lib.g(q)
        conditions.append(np.linalg.cond(lib.M(q)))
        for key, value in host.items():
            worst[key] = max(worst[key], relative(run.values[key, k], value))
        nframes = len(lib.frame_names)
        for f, frame in enumerate(lib.frame_names):
            R, x = lib.frame_pose(q, frame)
            J = lib.frame_jacobian(q, frame)
            got = np.concatenate([run.values[tag, k * nframes + f] for tag in ("R", "x", "J")])
            error = np.abs(got - np.concatenate([R.ravel(), x, J.ravel()]))
            worst["frames"] = max(worst["frames"], float(error.max()))
    limits = TOLERANCE[precision]
    print(f"{robot} on {target} ({precision}): " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items())
          + f"; cond(M) up to {max(conditions):.3g}")
    assert all(worst[k] <= limits[k] for k in worst), (
        f"{robot} on {target} ({precision}): {worst}, cond(M) up to {max(conditions):.3g}")


@pytest.mark.parametrize("target", sorted(harness.TARGETS))
@pytest.mark.parametrize("robot", ROBOTS)
def test_instruction_counts_and_sizes_are_reported(robot, target, runs):
    built, run, _ = runs[robot, target]
    assert abs(run.instructions["ticks_per_instruction"] - 2 ** harness.ICOUNT_SHIFT / 40) < 1e-9  # 25 MHz timer
    for fn in ("M", "g", "ID", "FD"):
        assert 100 < run.instructions[fn] < 1e5, run.instructions
    assert run.instructions["g"] < run.instructions["M"] < run.instructions["FD"]
    for fn, label in (("mass_matrix", "M"), ("gravity", "g"), ("inverse_dynamics", "ID"),
                      ("forward_dynamics", "FD"), ("prepare", "prepare")):
        fn = fn if fn == "prepare" else f"{fn}_prepared"  # what main.c calls (p prepared once)
        assert 0 < built.text[fn] < 64 * 1024 and 0 <= built.stack[fn] < 4096
        assert run.stack[label] < 8192
        if label != "prepare":  # (its frame has slots it never writes, which painting cannot see)
            assert built.stack[fn] <= run.stack[label]  # the call's own frame, and libm's below it
