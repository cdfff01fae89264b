"""Written files (a regression of the fuzzing campaign of issue 13): generated C, FMUs and
libraries get the permissions the umask allows, not mkstemp's 0600, and a failed write leaves
the previous file and no temporary one.
"""
from __future__ import annotations

import os
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import quick_first
from model_helpers import CHAIN

@pytest.fixture(params=quick_first(1, 0o022, 0o077, 0o002), ids=lambda m: f"umask{m:03o}")
def umask(request: pytest.FixtureRequest):
    """The process umask set for one test (pytest runs tests in one thread), then restored."""
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_generated_files_honour_the_umask(tmp_path: Path, umask: int) -> None:
    """mkstemp's 0600 used to survive the rename: an FMU or C file nobody else could read."""
    from fmugen.files import write_atomic, write_files

    model_path = tmp_path / "model.toml"
    model_path.write_text(CHAIN, encoding="utf-8")
    model = fmugen.load_model(model_path)
    for written in fmugen.write_c(model, tmp_path / "c"):
        assert _mode(written) == 0o666 & ~umask, written.name
    fmu = fmugen.build_fmu(model, tmp_path / "arm.fmu")
    assert _mode(fmu) == 0o666 & ~umask
    with zipfile.ZipFile(fmu) as archive:  # the members' own modes are fixed, umask or not
        assert (archive.getinfo("binaries/linux64/arm.so").external_attr >> 16) & 0o777 == 0o755
    lib = fmugen.compile_library(model, tmp_path / "lib")
    lib.M(np.zeros(lib.nq))  # compiled on its first call
    assert _mode(lib.paths["mass_matrix"]) == 0o777 & ~umask  # the compiler's own output: executable
    sources = list((tmp_path / "lib").glob("*/*.[ch]"))
    assert sources and all(_mode(p) == 0o666 & ~umask for p in sources)
    script = write_atomic(tmp_path / "run.sh", lambda fh: fh.write(b"#!/bin/sh\n"), executable=True)
    assert _mode(script) == 0o777 & ~umask
    # replacing a file takes the new mode, and leaves no temporary file behind
    (tmp_path / "c" / "extra.txt").write_text("old")
    os.chmod(tmp_path / "c" / "extra.txt", 0o400)
    write_files({"extra.txt": "new"}, tmp_path / "c")
    assert (tmp_path / "c" / "extra.txt").read_text() == "new"
    assert _mode(tmp_path / "c" / "extra.txt") == 0o666 & ~umask
    assert not [p for p in tmp_path.rglob(".*") if p.is_file()]


def test_a_failed_write_leaves_nothing(tmp_path: Path) -> None:
    from fmugen.files import write_atomic

    target = tmp_path / "out.bin"
    target.write_bytes(b"previous")

    def broken(fh) -> None:
        fh.write(b"partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomic(target, broken)
    assert target.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]
