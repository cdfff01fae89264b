"""Parameter sweeps on a Dask cluster: many variants of one FMU, one row of results per case.

Input: an ``.fmu``, a grid of start values (parameters or initial states) and the experiment;
a ``dask.distributed`` client, or local worker processes started here (:mod:`fmugen.run.workers`).
Output: a ``pandas.DataFrame`` with one row per case: the varied values in columns named after
them, the outputs at the stop time in columns ``final.<name>``, optionally the energy balance
(``energy.*``), and ``error`` where a case failed.

The FMU travels to the workers once (its bytes, scattered); each worker thread unpacks it once,
keeps one instance of it and resets that between cases (FMPy's parameter-variation pattern), so
a case costs its simulation, not a load. Every case runs through :func:`fmugen.run.case.run`
exactly as :func:`fmugen.simulate.simulate` runs it: a case of a sweep is bit for bit the same
case run alone.
"""
from __future__ import annotations

import atexit
import itertools
import math
import os
import threading
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from contextlib import suppress
from pathlib import Path

from .errors import FmugenError
from .run.case import OptionError, Settings, base_pose_values, check_names, check_start_values, run, settings
from .run.energy import EnergyBalance, Layout, Probe
from .run.fmi import Interface, Unpacked, check_fmu_path, digest, unpack, unpack_bytes
from .run.output import Progress
from .run.workers import POLL_S, HeldSignals, Workers

#: Columns of the optional energy summary (J).
ENERGY_COLUMNS = ("energy.balance", "energy.work_inputs", "energy.dissipated")
_LOCAL = threading.local()
_OPENED: list[Unpacked] = []
_KEEP = 4  # FMUs a worker thread keeps open


#: The most cases a sweep runs. A sweep holds its cases and their results in memory (the
#: DataFrame it returns) and runs each case in full, so a grid much larger than this would fill the
#: memory long before it finished; it is refused, with its size, before anything is built.
MAX_CASES = 1_000_000


def grid_cases(grid) -> tuple[list[str], list[dict[str, float]]]:
    """The varied names and the cases of a grid: a mapping of names to values (every
    combination, the first name varying slowest), a sequence of mappings (the cases as given),
    or a ``pandas.DataFrame`` (one case per row). At most :data:`MAX_CASES` cases, counted
    before any is made."""
    if hasattr(grid, "to_dict") and hasattr(grid, "columns"):
        _check_count(len(grid))
        grid = grid.to_dict("records")
    if isinstance(grid, Mapping):
        names = [str(n) for n in grid]
        values = [grid[n] if hasattr(grid[n], "__len__") else list(grid[n]) for n in grid]
        if not names or any(len(v) == 0 for v in values):
            raise FmugenError("the grid needs at least one name with at least one value")
        _check_count(math.prod(len(v) for v in values), [len(v) for v in values])
        values = [[float(v) for v in column] for column in values]
        return names, [dict(zip(names, combo)) for combo in itertools.product(*values)]
    if hasattr(grid, "__len__"):
        _check_count(len(grid))
    given = list(itertools.islice(grid, MAX_CASES + 1))
    if len(given) > MAX_CASES:
        raise OptionError("grid", f"more than the {MAX_CASES:,} cases a sweep runs")
    cases = [{str(k): float(v) for k, v in case.items()} for case in given]
    if not cases:
        raise FmugenError("the grid has no cases")
    names = list(dict.fromkeys(n for case in cases for n in case))
    if any(set(case) != set(names) for case in cases):
        raise FmugenError("every case of the grid must set the same names")
    return names, cases


def _check_count(count: int, sizes: list[int] | None = None) -> None:
    """A one-line error (``--vary: ...`` on the command line) for a grid of too many cases."""
    if count > MAX_CASES:
        product = f" ({' x '.join(f'{n:,}' for n in sizes)})" if sizes and len(sizes) > 1 else ""
        raise OptionError("grid", f"{count:,} cases{product}, more than the {MAX_CASES:,} a sweep runs")


def parse_vary(text: str) -> tuple[str, list[float]]:
    """``NAME=START:STOP:COUNT`` (COUNT values, ends included; COUNT a whole number from 1 to
    :data:`MAX_CASES`) or ``NAME=V1,V2,...``; a one-line error naming ``--vary`` otherwise."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    parts = spec.split(":")
    try:
        numbers = [float(v) for v in (parts[:2] if len(parts) == 3 else spec.split(","))]
    except ValueError:
        numbers = []
    if not sep or not name or len(parts) not in (1, 3) or not numbers or not all(map(math.isfinite, numbers)):
        raise FmugenError(f"--vary {text!r}: expected NAME=START:STOP:COUNT or NAME=V1,V2,...")
    if len(parts) == 1:
        return name, numbers
    count = parts[2].strip()
    n = int(count) if count.isdigit() else 0
    if n < 1:
        raise FmugenError(f"--vary {text!r}: COUNT must be a whole number from 1 to {MAX_CASES:,}, got {count!r}")
    if n > MAX_CASES:
        raise FmugenError(f"--vary {text!r}: COUNT {n:,} is more than the {MAX_CASES:,} cases a sweep runs")
    a, b = numbers
    return name, [a + (b - a) * i / (n - 1) if n > 1 else a for i in range(n)]


def _worker_fmu(key: str, data: bytes, name: str, interface: Interface, energy: bool):
    """This thread's (unpacked FMU, instance, probe or None) for ``key``, made on first use."""
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = OrderedDict()
    slot = (key, interface, energy)
    if slot not in cache:
        fmu = unpack_bytes(data, name)
        _OPENED.append(fmu)
        layout = Layout.of(fmu) if energy else None
        probe = Probe(fmu, layout) if layout is not None and "me" in fmu.interfaces else None
        cache[slot] = (fmu, fmu.instance(interface, quiet=True), probe, layout)
        while len(cache) > _KEEP:
            _, (old, instance, old_probe, _) = cache.popitem(last=False)
            instance.freeInstance()
            if old_probe is not None:
                old_probe.free()
            old.close()
    cache.move_to_end(slot)
    return cache[slot]


@atexit.register
def _remove_folders() -> None:
    for fmu in _OPENED:
        fmu.close()


def run_cases(data: bytes, key: str, name: str, s: Settings, base: dict[str, float], outputs: list[str],
              cases: list[tuple[int, dict[str, float]]], energy: bool) -> list[tuple[int, list[float], str]]:
    """Run cases on this worker: (index, final outputs [+ energy columns], error or "") each."""
    fmu, instance, probe, layout = _worker_fmu(key, data, name, s.interface, energy)
    record = [n for n in fmu.variables if n in set(outputs) | set(layout.record() if layout else ())]
    results = []
    for index, case in cases:
        values = base_pose_values(fmu, {**base, **case})
        last: list[tuple] = []
        columns: list[tuple[str, ...]] = []
        balance = EnergyBalance(layout, probe, held_at_end=s.interface == "cs") if layout is not None else None

        def consume(cols: tuple[str, ...], rows: list[tuple]) -> None:
            if not columns:
                columns.append(cols)
                if balance is not None:
                    at = {n: i for i, n in enumerate(cols)}
                    columns.append(([at[n] for n in layout.states], [at[n] for n in layout.inputs], at["E"], at["T"]))
            if balance is not None:
                ix, iw, ie, it = columns[1]
                for r in rows:
                    balance.add(r[0], [r[i] for i in ix], [r[i] for i in iw], r[ie], r[it])
            last[:] = rows[-1:]

        try:
            if probe is not None:
                probe.start(s.start_time, values)
            run(fmu, instance, s, values, record, consume)
            final = dict(zip(columns[0], last[0]))
            row = [float(final[n]) for n in outputs]
            if balance is not None:
                e = balance.result()
                row += [e.balance, e.work_inputs, e.dissipated]
            results.append((index, row, ""))
        except Exception as exc:  # one failed case is a row with its error, not a failed sweep
            width = len(outputs) + (len(ENERGY_COLUMNS) if energy else 0)
            results.append((index, [math.nan] * width, str(exc) or type(exc).__name__))
    return results


def _chunks(items: list, n: int) -> list[list]:
    size = max(1, math.ceil(len(items) / n))
    return [items[i:i + size] for i in range(0, len(items), size)]


def _connect(address: str, timeout: float = 10.0):
    """A client of a running scheduler; a one-line error if it cannot be reached."""
    from dask.distributed import Client

    try:
        return Client(address, timeout=timeout)
    except (OSError, ValueError, TypeError) as exc:  # timeouts are OSErrors; a bad address a ValueError
        raise FmugenError(f"cannot reach the Dask scheduler at {address}: {_first_line(exc)}") from None


def sweep(fmu: str | Path, grid, *, stop_time: float, outputs: Sequence[str] | None = None,
          step: float | None = None, client=None, start_time: float | None = None,
          start_values: Mapping[str, float] | None = None, interface: Interface = "cs", energy: bool = False,
          workers: int | None = None, scheduler: str | None = None, progress: bool = False):
    """Simulate every case of ``grid`` on a Dask cluster; one row per case (see the module).

    Parameters
    ----------
    fmu
        The FMU (FMI 2 or 3; the workers need fmugen and FMPy installed).
    grid
        The cases (see :func:`grid_cases`; at most :data:`MAX_CASES`): names of parameters or
        start values mapped to values.
    stop_time, step, start_time
        The experiment of every case (``step`` and ``start_time`` default to the FMU's).
    outputs
        The variables reported at the stop time (default: the FMU's outputs).
    client, scheduler, workers
        A ``dask.distributed.Client``; or a scheduler address to connect to; or else
        ``workers`` local worker processes (default: one per core, see
        :class:`fmugen.run.workers.Workers`), closed afterwards. Plain scripts need no
        ``if __name__ == "__main__":`` guard.
    start_values
        Start values common to every case (the grid's values take precedence).
    interface, energy
        As for :func:`fmugen.simulate.simulate`; ``energy`` adds the columns ``energy.balance``,
        ``energy.work_inputs`` and ``energy.dissipated``.

    Ctrl-C, SIGTERM and SIGHUP stop the sweep at its next check (a fraction of a second), close
    the workers it started, and then act as they would have (Ctrl-C: ``KeyboardInterrupt``).
    """
    path = check_fmu_path(fmu)
    names, cases = grid_cases(grid)
    try:
        import distributed  # noqa: F401  (the client's and the workers')
    except ImportError:
        raise FmugenError("sweeps run on dask.distributed, which is not installed (pip install 'fmugen[sweep]')") from None
    with HeldSignals() as held:
        s, base, outputs = _check(path, cases[0], start_time, stop_time, step, interface, start_values,
                                  outputs, energy)
        held.check()
        work = (path, s, base, outputs, cases, energy, progress, held)
        if client is not None:
            done = _run(client, *work)
        elif scheduler:
            client = _connect(scheduler)
            try:
                done = _run(client, *work)
            finally:
                client.close()
        else:
            with Workers(workers or os.cpu_count() or 1, held=held) as own:
                done = _run(own.client, *work, own=own)
    return _frame(names, cases, outputs, energy, done)


def _check(path: Path, case: dict[str, float], start_time, stop_time, step, interface, start_values,
           outputs, energy) -> tuple[Settings, dict[str, float], list[str]]:
    """The run's settings, common start values and outputs, checked on the FMU here."""
    local = unpack(path)
    try:
        s = settings(local, start_time, stop_time, step, None, interface)
        base = dict(start_values or {})
        check_start_values(local, base_pose_values(local, base))
        check_start_values(local, base_pose_values(local, case, "grid"), "grid")
        base_pose_values(local, {**base, **case})  # (a grid's pose entry and a start value's state)
        outputs = list(outputs) if outputs is not None else local.names("output")
        check_names(local, outputs, "outputs")
        if energy and Layout.of(local) is None:
            raise FmugenError(f"{path}: the energy balance needs fmugen's E, T and q, qd variables")
    finally:
        local.close()
    return s, base, outputs


def _run(client, path: Path, s: Settings, base, outputs, cases, energy, progress, held: HeldSignals,
         own: Workers | None = None) -> list:
    """The cases' results from the cluster of ``client`` (of ``own`` workers, which are watched
    while waiting); on another's cluster, what is still queued is cancelled if stopped early."""
    data = path.read_bytes()
    # Scattered under a key of its own, not Dask's default made from the bytes: with that, a sweep
    # of the FMU right after another reused the key while the first copy's release was still on
    # its way to the workers, and the release freed the new copy. The scheduler then cancelled
    # the cases ("lost dependencies"), or, when it had booked the copy already, broadcast it
    # from a worker that no longer had it, forever, every worker idle (the sweep test that hung).
    payload = client.scatter(data, broadcast=True, hash=False)
    n_workers = max(1, len(client.nthreads()))
    chunks = _chunks(list(enumerate(cases)), 4 * n_workers)
    futures = [client.submit(run_cases, payload, digest(data), path.name, s, base, outputs, chunk, energy,
                             pure=False) for chunk in chunks]
    finished = False
    try:
        done = _gather(client, futures, len(cases), progress, held, own)
        finished = True
    finally:
        if not finished and own is None:
            with suppress(Exception):
                client.cancel(futures + [payload])
    return done


def _frame(names: list[str], cases: list[dict[str, float]], outputs: list[str], energy: bool, done: list):
    """The results as a DataFrame, one row per case in the grid's order."""
    import pandas as pd

    columns = [f"final.{n}" for n in outputs] + (list(ENERGY_COLUMNS) if energy else [])
    rows = sorted(done)
    frame = pd.DataFrame([[cases[i][n] for n in names] + values for i, values, _ in rows], columns=names + columns)
    if any(error for _, _, error in rows):
        frame["error"] = [error for _, _, error in rows]
    return frame


#: How often a sweep that is waiting checks that its cluster still has workers (s).
_WORKER_CHECK_S = 10.0


def _gather(client, futures: list, total: int, progress: bool, held: HeldSignals, own: Workers | None) -> list:
    """All chunks' results; a progress line counting cases on a terminal. Waits in short rounds
    that look at the held signals and at the worker processes, and now and then at whether the
    cluster still has a worker."""
    from concurrent.futures import CancelledError

    from dask.distributed import wait

    bar = Progress(0, total, "sweeping", "cases") if progress else None
    done: list = []
    pending = list(futures)
    asked = time.monotonic()
    try:
        while pending:
            held.check()
            try:
                finished, rest = wait(pending, timeout=POLL_S, return_when="FIRST_COMPLETED")
            except TimeoutError:  # still running: fine, unless no worker is left
                if own is not None:
                    own.check()
                if time.monotonic() - asked > _WORKER_CHECK_S:
                    asked = time.monotonic()
                    if not client.nthreads():
                        raise FmugenError("the sweep lost all its workers (none is connected to the scheduler)") from None
                continue
            except CancelledError as exc:  # by the scheduler: their workers (and the FMU's copies) gone
                if own is not None:
                    own.check()
                reasons = sorted({str(getattr(e, "reason", "") or "no reason given") for e in getattr(exc, "errors", [exc])})
                raise FmugenError(f"the sweep's cases were cancelled on the cluster ({', '.join(reasons)})") from None
            pending = list(rest)
            for future in finished:
                try:
                    done.extend(future.result())
                except Exception as exc:  # a worker died or could not import fmugen
                    raise FmugenError(f"the sweep failed on a worker: {_first_line(exc)}") from None
            if bar is not None:
                bar(len(done))
    finally:
        if bar is not None:
            bar.done()
    return done


def _first_line(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
