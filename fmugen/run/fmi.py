"""An FMU opened once, and FMPy instances of it for either FMI version, their messages collected.

Input: an ``.fmu`` path (or its bytes, as a sweep ships it to the workers). Output: an
:class:`Unpacked` FMU (model description, extracted folder, variables by name) that makes
co-simulation and model-exchange instances whose log messages go to a :class:`Log` instead of
stdout, or a one-line :class:`~fmugen.errors.FmugenError` (no such file, a model file instead of
an FMU, not an FMU at all, a damaged archive member, no binary for this platform).
"""
from __future__ import annotations

import hashlib
import re
import shutil
import sys
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from ..errors import FmugenError

Interface = Literal["cs", "me"]
#: FMPy's names of the two interfaces.
FMI_TYPES = {"cs": "CoSimulation", "me": "ModelExchange"}
_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


@dataclass
class Log:
    """The messages an instance logged: errors kept for the error line, warnings on stderr."""

    name: str
    errors: list[str] = field(default_factory=list)
    quiet: bool = False

    def __call__(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = (message or b"").decode("utf-8", "replace").strip().replace("\n", " ")
        if status >= 3:
            self.errors.append(text)
        elif status in (1, 2) and not self.quiet:
            print(f"fmugen: {_STATUS[status].lower()}: {self.name}: {text}", file=sys.stderr)

    def last_error(self) -> str | None:
        """The FMU's last error message, if it logged one."""
        return self.errors[-1] if self.errors else None


@dataclass
class Unpacked:
    """An FMU read and extracted once; ``close`` removes the folder."""

    path: Path
    model_description: object
    folder: str
    variables: dict[str, object]

    @property
    def fmi_version(self) -> int:
        """2 or 3."""
        return int(self.model_description.fmiVersion.split(".")[0])

    @property
    def interfaces(self) -> tuple[Interface, ...]:
        """The interfaces the FMU has (``"cs"``, ``"me"``)."""
        md = self.model_description
        return tuple(k for k, v in (("cs", md.coSimulation), ("me", md.modelExchange)) if v is not None)

    def names(self, causality: str) -> list[str]:
        """Names of the scalar variables of one causality, in value-reference order of the file (an
        FMI 3 array of ``fmugen build --arrays`` holds the values of its scalars: runs use those)."""
        return [v.name for v in self.model_description.modelVariables if v.causality == causality and not v.dimensions]

    def instance(self, interface: Interface, name: str = "fmugen", quiet: bool = False):
        """A new, instantiated FMPy instance (``FMU2Slave``/``FMU2Model``/``FMU3Slave``/
        ``FMU3Model``); its :class:`Log` is its ``fmugen_log`` attribute."""
        md = self.model_description
        if interface not in self.interfaces:
            raise FmugenError(f"{self.path}: the FMU has no {FMI_TYPES[interface]} interface")
        kind = md.coSimulation if interface == "cs" else md.modelExchange
        log = Log(f"{self.path.name}", quiet=quiet)
        kwargs = dict(guid=md.guid, unzipDirectory=self.folder, modelIdentifier=kind.modelIdentifier,
                      instanceName=name)
        if self.fmi_version == 2:
            from fmpy.fmi2 import (FMU2Model, FMU2Slave, defaultCallbacks, fmi2CallbackFunctions,
                                   fmi2CallbackLoggerTYPE)

            # no fmpy.logging.addLoggerProxy: it is process-global (with two instances alive the
            # messages of one would reach the other's log); fmugen's runtime formats its messages
            # itself, escaping a literal % as %%
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(
                lambda env, inst, status, cat, msg: log(status, cat, (msg or b"").replace(b"%%", b"%")))
            callbacks.allocateMemory = defaultCallbacks.allocateMemory
            callbacks.freeMemory = defaultCallbacks.freeMemory
            fmu = self._load((FMU2Slave if interface == "cs" else FMU2Model), kwargs)
            self._instantiate(fmu, log, callbacks=callbacks)
            fmu.fmugen_callbacks = callbacks  # kept alive as long as the instance
        else:
            from fmpy.fmi3 import FMU3Model, FMU3Slave

            fmu = self._load((FMU3Slave if interface == "cs" else FMU3Model), kwargs)
            self._instantiate(fmu, log, logMessage=lambda env, status, cat, msg: log(status, cat, msg))
        fmu.fmugen_log = log
        return fmu

    def _load(self, kind, kwargs: dict):
        """FMPy's object of the FMU's shared library; one line if the library does not load."""
        import os

        cwd = os.getcwd()
        try:
            return kind(**kwargs)
        except Exception as exc:  # FMPy: "Failed to load shared library <path>. <the loader's reason>"
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            reason = text.rpartition(". ")[2] if text.startswith("Failed to load") else text
            reason = reason.replace(str(Path(self.folder)) + "/", "")  # no temporary folder in messages
            raise FmugenError(f"{self.path}: its binary for {_platform(self.fmi_version)} does not load "
                              f"({reason})") from None
        finally:
            os.chdir(cwd)  # FMPy changes into the library's folder and stays there when loading fails

    def _instantiate(self, fmu, log: Log, **callbacks) -> None:
        """``fmu.instantiate``; one line with the FMU's own message if it refuses."""
        try:
            fmu.instantiate(**callbacks)
        except Exception as exc:  # FMPy raises a plain Exception when the instantiate call fails
            fmu.freeLibrary()
            reason = log.last_error() or str(exc).strip() or type(exc).__name__
            raise FmugenError(f"{self.path}: the FMU did not instantiate: {reason}") from None

    def close(self) -> None:
        """Remove the extracted folder."""
        shutil.rmtree(self.folder, ignore_errors=True)


def check_fmu_path(path: str | Path) -> Path:
    """``path`` if it is a file that may be an FMU; else a one-line error saying what it is."""
    path = Path(path)
    if path.suffix.lower() in (".toml", ".urdf"):
        raise FmugenError(f"{path}: this is a model file, not an FMU; build one first with "
                          f"`fmugen build {path} -o {path.stem}.fmu`")
    if path.is_dir():
        raise FmugenError(f"{path}: is a folder, not an .fmu file")
    if not path.is_file():
        raise FmugenError(f"{path}: no such FMU")
    if not zipfile.is_zipfile(path):
        raise FmugenError(f"{path}: not an FMU (an FMU is a zip archive with a modelDescription.xml)")
    return path


def unpack(path: str | Path, name: str | None = None) -> Unpacked:
    """Open an FMU: check it, extract it into a temporary folder and read its model description.

    The one place where an FMU is checked before it runs (:mod:`fmugen.simulate` and
    :mod:`fmugen.sweep`, also on a sweep's workers): no such file, a model file or a folder, not
    a zip archive, a damaged archive member (named), no model description, or no binary for this
    platform (naming those it has) are one-line :class:`~fmugen.errors.FmugenError` s. A failure,
    also an interrupt, removes the folder.

    Parameters
    ----------
    path
        The ``.fmu`` file.
    name
        How messages name the FMU (default ``path``).
    """
    from fmpy import read_model_description

    path = check_fmu_path(path)
    shown = Path(name) if name is not None else path
    folder = Path(tempfile.mkdtemp(prefix="fmugen_fmu_"))
    try:
        _extract(path, folder, shown)
        if not (folder / "modelDescription.xml").is_file():
            raise FmugenError(f"{shown}: not an FMU (the archive has no modelDescription.xml)")
        try:
            md = read_model_description(str(folder), validate=False)
        except Exception as exc:  # FMPy raises plain Exceptions for XML it cannot read
            reason = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise FmugenError(f"{shown}: not a valid FMU ({reason})") from None
        _check_binaries(shown, folder, md)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return Unpacked(shown, md, str(folder), {v.name: v for v in md.modelVariables})


#: What reading a damaged zip member raises: a bad CRC or header, a damaged deflate stream, a
#: truncated member, a compression or encryption the zipfile module cannot read.
_DAMAGED = (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, ValueError)


def _extract(path: Path, folder: Path, shown: Path) -> None:
    """Extract every member of the archive into ``folder``, naming the first damaged one."""
    try:
        archive = zipfile.ZipFile(path)
    except _DAMAGED as exc:
        raise FmugenError(f"{shown}: not an FMU (a damaged zip archive: {_reason(exc)})") from None
    with archive:
        for info in archive.infolist():
            member = info.filename
            if "\\" in member or ":" in member or member.startswith("/"):  # as FMPy's extract refuses them
                raise FmugenError(f"{shown}: {member}: not a relative path with forward slashes")
            try:
                archive.extract(info, folder)
            except _DAMAGED as exc:
                raise FmugenError(f"{shown}: {member}: cannot be read ({_reason(exc)})") from None
            except OSError as exc:
                raise FmugenError(f"{shown}: {member}: cannot extract it into {folder.parent} "
                                  f"({exc.strerror or exc})") from None


def _reason(exc: Exception) -> str:
    """The zipfile module's message without the member it repeats (``Bad CRC-32 for file 'x'``)."""
    text = re.sub(r" for file '.*'$", "", str(exc).strip().splitlines()[0] if str(exc).strip() else "")
    return text or type(exc).__name__


def _platform(fmi_version: int) -> str:
    """This machine's platform as an FMU of ``fmi_version`` names its ``binaries/`` folder."""
    import fmpy

    return fmpy.platform_tuple if fmi_version >= 3 else fmpy.platform


def _check_binaries(shown: Path, folder: Path, md) -> None:
    """Every interface's shared library for this platform is there, as FMPy will load it."""
    from fmpy import sharedLibraryExtension

    here = _platform(int(md.fmiVersion.split(".")[0]))
    binaries = folder / "binaries"
    for kind in (md.coSimulation, md.modelExchange):
        if kind is None or (binaries / here / f"{kind.modelIdentifier}{sharedLibraryExtension}").is_file():
            continue
        if (binaries / here).is_dir():
            raise FmugenError(f"{shown}: has no binaries/{here}/{kind.modelIdentifier}{sharedLibraryExtension}")
        present = sorted(p.name for p in binaries.iterdir() if p.is_dir()) if binaries.is_dir() else []
        has = ", ".join(present) or ("none, only sources" if (folder / "sources").is_dir() else "none")
        raise FmugenError(f"{shown}: has no binary for {here} (it has: {has})")


def unpack_bytes(data: bytes, name: str = "model.fmu") -> Unpacked:
    """:func:`unpack` of an FMU given as bytes (written to a temporary file first), named ``name``."""
    folder = Path(tempfile.mkdtemp(prefix="fmugen_fmu_"))
    try:
        path = folder / Path(name).name
        path.write_bytes(data)
        return unpack(path, name)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def digest(data: bytes) -> str:
    """The SHA-256 of an FMU's bytes: its identity on the workers of a sweep."""
    return hashlib.sha256(data).hexdigest()
