"""Reference results inside an FMU (the layered standard FMI-LS-REF), and the check of an FMU
against them.

Input: a built ``.fmu``. Output: the same FMU with ``extra/org.fmi-standard.fmi-ls-ref/``
(the manifest and a CSV of its outputs over a short run); or the largest deviation of a new
run from that CSV, and an error where it is beyond :data:`TOLERANCE`.
"""
from __future__ import annotations

import csv
import io
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .errors import FmugenError
from .files import write_atomic

#: The layered standard's folder in the FMU, its manifest and the result it lists.
FOLDER = "extra/org.fmi-standard.fmi-ls-ref/"
MANIFEST = FOLDER + "fmi-ls-manifest.xml"
#: The version of the draft the manifest follows (as Reference-FMUs' BouncingBall).
LS_VERSION = "1.0.0-alpha.1"
#: The reference run: the FMU's DefaultExperiment, at most its first second, with at most
#: this many rows after the first.
DURATION, ROWS = 1.0, 100
#: A run agrees with the reference where |run - ref| <= atol + rtol |ref| everywhere: loose enough
#: for another compiler's round-off over a second of chaotic motion is not what it is for (the
#: same binary reproduces its reference exactly), tight enough that another model, another
#: parameter value or another integrator is far outside.
TOLERANCE = {"rtol": 1e-6, "atol": 1e-9}


def _result_name(fmu: Path) -> str:
    """``<modelIdentifier>_out.csv``, as Reference-FMUs name theirs."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    return FOLDER + f"{(md.coSimulation or md.modelExchange).modelIdentifier}_out.csv"


def _run(fmu: Path, start: float, stop: float, interval: float):
    from fmpy import read_model_description, simulate_fmu

    md = read_model_description(str(fmu))
    # the scalar outputs: an array (fmugen build --arrays) holds the values of its scalars
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and not v.dimensions]
    step = float(md.defaultExperiment.stepSize)
    try:
        return simulate_fmu(str(fmu), start_time=start, stop_time=stop, step_size=step, output_interval=interval,
                            output=outputs)
    except Exception as exc:  # FMPy's own errors (an instance refused, a binary that does not load)
        raise FmugenError(f"{fmu}: cannot simulate it for the reference run: {exc}") from None


def _experiment(fmu: Path) -> tuple[float, float, float]:
    from fmpy import read_model_description

    e = read_model_description(str(fmu)).defaultExperiment
    start, step = float(e.startTime or 0.0), float(e.stepSize)
    stop = min(float(e.stopTime), start + DURATION)
    every = max(1, math.ceil((stop - start) / step / ROWS))
    return start, stop, every * step


def add_reference(fmu: str | Path) -> Path:
    """Run an FMU (co-simulation, its DefaultExperiment's first second at most) and store the
    outputs in it as FMI-LS-REF's result, ``extra/org.fmi-standard.fmi-ls-ref/<name>_out.csv``,
    with the manifest listing it; the FMU is rewritten under a temporary name and renamed."""
    fmu = Path(fmu)
    result = _run(fmu, *_experiment(fmu))
    text = io.StringIO()
    writer = csv.writer(text, quoting=csv.QUOTE_NONNUMERIC, lineterminator="\n")
    writer.writerow(result.dtype.names)
    writer.writerows([[float(x) for x in row] for row in result])
    manifest = ('<?xml version="1.0" encoding="UTF-8"?>\n'
                '<fmiReferences xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest" '
                f'fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref" fmi-ls:fmi-ls-version="{LS_VERSION}" '
                'fmi-ls:fmi-ls-description="reference results of the FMU\'s own run">\n'
                f'  <Related type="text/csv" source={quoteattr(Path(_result_name(fmu)).name)} role="result" '
                'description="co-simulation outputs over the first second (at most) of the default experiment"/>\n'
                "</fmiReferences>\n")
    added = {MANIFEST: manifest.encode("utf-8"), _result_name(fmu): text.getvalue().encode("utf-8")}
    with zipfile.ZipFile(fmu) as z:
        members = [(info, z.read(info)) for info in z.infolist() if not info.filename.startswith(FOLDER)]
    date = members[0][0].date_time if members else (1980, 1, 1, 0, 0, 0)

    def write(fh) -> None:
        with zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as archive:
            for info, data in members:
                archive.writestr(info, data)
            for name, data in added.items():
                info = zipfile.ZipInfo(name, date_time=date)
                info.compress_type, info.external_attr = zipfile.ZIP_DEFLATED, 0o644 << 16
                archive.writestr(info, data)

    return write_atomic(fmu, write)


@dataclass(frozen=True)
class Check:
    """What :func:`check` found: the reference's rows, and per variable the largest deviation
    relative to the tolerance (at most 1 passes) and where it is."""

    fmu: Path
    rows: int
    worst: dict[str, tuple[float, float]]  # name -> (deviation / tolerance, time)

    @property
    def passed(self) -> bool:
        return all(ratio <= 1.0 for ratio, _ in self.worst.values())

    def lines(self) -> list[str]:
        """One line per variable."""
        return [f"  {name}: {ratio:.3g} of the tolerance (at t = {t:.6g} s)" for name, (ratio, t) in self.worst.items()]


def check(fmu: str | Path) -> Check:
    """Simulate an FMU again as its reference run was made and compare the outputs with its
    FMI-LS-REF result (:data:`TOLERANCE`)."""
    import numpy as np

    fmu = Path(fmu)
    try:
        with zipfile.ZipFile(fmu) as z:
            if MANIFEST not in z.namelist():
                raise FmugenError(f"{fmu}: has no reference results ({MANIFEST}; fmugen build --reference adds them)")
            names = [n for n in z.namelist() if n.startswith(FOLDER) and n.endswith(".csv")]
            rows = list(csv.reader(io.StringIO(z.read(names[0]).decode("utf-8")), quoting=csv.QUOTE_NONNUMERIC))
    except (OSError, zipfile.BadZipFile, IndexError, ValueError, UnicodeDecodeError) as exc:
        raise FmugenError(f"{fmu}: cannot read its reference results ({exc})") from None
    header, table = [str(h) for h in rows[0]], np.array(rows[1:], dtype=float)
    if header[0] != "time" or len(table) < 2:
        raise FmugenError(f"{fmu}: {names[0]}: expected a time column and at least two rows")
    times = table[:, 0]
    run = _run(fmu, times[0], times[-1], float(times[1] - times[0]))
    if len(run) != len(table) or not np.allclose(run["time"], times, rtol=0, atol=1e-9):
        raise FmugenError(f"{fmu}: the new run has {len(run)} rows where the reference has {len(table)}")
    worst = {}
    for k, name in enumerate(header[1:], start=1):
        if name not in run.dtype.names:
            raise FmugenError(f"{fmu}: {name}: in the reference but not an output of the FMU")
        ref = table[:, k]
        ratio = np.abs(run[name] - ref) / (TOLERANCE["atol"] + TOLERANCE["rtol"] * np.abs(ref))
        at = int(np.argmax(ratio))
        worst[name] = (float(ratio[at]), float(times[at]))
    return Check(fmu, len(table), worst)
