"""Simulate a built FMU with FMPy: results, a plot and the energy balance, streamed as it runs.

Input: an ``.fmu`` path, the experiment (defaults: the FMU's DefaultExperiment), start values,
optional input signals, the variables to record and where to write them. Output: a
:class:`Summary` (final values, the energy balance or drift) and, as asked, a CSV or Parquet
file of the recorded variables and a PNG plot; a long run never sits in memory.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .run.case import Settings, base_pose_values, check_names, check_start_values, read_inputs, run, settings
from .run.energy import EnergyBalance, EnergyResult, Layout, Probe
from .run.fmi import Interface, Unpacked, unpack
from .run.output import FORMATS, Progress, Thinned, check_target, plot, writer


@dataclass(frozen=True)
class Summary:
    """What one simulation showed."""

    interface: Interface
    start_time: float
    stop_time: float
    step: float
    steps: int
    final: dict[str, float]
    energy: EnergyResult | None = None
    files: tuple[Path, ...] = field(default=())

    def report(self) -> str:
        """A few lines for the terminal."""
        kind = "co-simulation" if self.interface == "cs" else "model-exchange"
        lines = [f"simulated {self.start_time:.12g} to {self.stop_time:.12g} s: {self.steps} {kind} steps of {self.step:g} s"]
        lines += [f"  {k} = {v:.9g}" for k, v in self.final.items()]
        if self.energy is not None:
            lines += self.energy.lines()
        lines += [f"wrote {p}" for p in self.files]
        return "\n".join(lines)


class _Sink:
    """Takes a run's rows: the energy balance, the result file (every ``every``-th row and the
    last), the plot's thinned copy and the final row."""

    def __init__(self, s: Settings, outputs: Sequence[str], layout: Layout | None, balance: EnergyBalance | None,
                 output_file: Path | None, plotting: bool) -> None:
        self.s, self.outputs, self.layout, self.balance = s, list(outputs), layout, balance
        self.output_file, self.writer = output_file, None
        self.thinned = Thinned() if plotting else None
        self.columns: tuple[str, ...] = ()
        self.count = 0
        self.last: tuple | None = None
        self.last_written = False

    def start(self, columns: tuple[str, ...]) -> None:
        self.columns = columns
        index = {n: i for i, n in enumerate(columns)}
        if self.layout is not None:
            self.ix = [index[n] for n in self.layout.states]
            self.iw = [index[n] for n in self.layout.inputs]
            self.ie, self.it = index["E"], index["T"]
        if self.output_file is not None:
            self.writer = writer(self.output_file, columns, [0] + [index[n] for n in self.outputs])

    def __call__(self, columns: tuple[str, ...], rows: list[tuple]) -> None:
        if not self.columns:
            self.start(columns)
        if self.balance is not None:
            ix, iw, ie, it, add = self.ix, self.iw, self.ie, self.it, self.balance.add
            for r in rows:
                add(r[0], [r[i] for i in ix], [r[i] for i in iw], r[ie], r[it])
        if self.writer is not None:
            every, first = self.s.every, self.count
            picked = rows if every == 1 else [r for k, r in enumerate(rows, start=first) if k % every == 0]
            if picked:
                self.writer.write(picked)
            self.last_written = (first + len(rows) - 1) % every == 0
        if self.thinned is not None:
            self.thinned.add(rows)
        self.count += len(rows)
        self.last = rows[-1]

    def finish(self) -> list[Path]:
        files = []
        if self.writer is not None:
            if not self.last_written and self.last is not None:
                self.writer.write([self.last])
            files.append(self.writer.close())
            self.writer = None
        return files

    def abort(self) -> None:
        if self.writer is not None:
            self.writer.abort()


def _record(fmu: Unpacked, outputs: Sequence[str], layout: Layout | None, plotting: bool,
            animating: bool = False) -> list[str]:
    """What the run reads: the outputs, what the balance needs, what the plot and the animation show."""
    wanted = set(outputs) | set(layout.record() if layout is not None else ())
    if plotting:
        wanted |= {n for n in fmu.variables if n.startswith(("q[", "qd[")) or n in ("T", "U", "E")}
    if animating:
        wanted |= {n for n in fmu.variables if n.startswith(("q[", "contact."))}  # (contact forces: arrows)
    return [n for n in fmu.variables if n in wanted]


def simulate(path: str | Path, stop_time: float | None = None, step: float | None = None,
             start_values: Mapping[str, float] | None = None, *, start_time: float | None = None,
             output_interval: float | None = None, input_file: str | Path | None = None,
             outputs: Sequence[str] | None = None, output_file: str | Path | None = None,
             plot_file: str | Path | None = None, interface: Interface = "cs", energy: bool = True,
             progress: bool = False, animate_file: str | Path | None = None) -> Summary:
    """Simulate an FMU with FMPy and summarise the run.

    Parameters
    ----------
    path
        The FMU (FMI 2 or 3).
    stop_time, step, start_time
        The experiment in seconds; ``step`` is the communication step (co-simulation) or the
        sampling interval (model exchange). Defaults: the FMU's DefaultExperiment.
    start_values
        Variable names (``q[1]``, parameters, ``solver.rtol``) mapped to start values; a
        floating base's FMU also takes ``base.position[k]`` and ``base.rpy[k]`` (roll, pitch,
        yaw in rad), converted to q (:func:`fmugen.run.case.base_pose_values`).
    output_interval
        Interval of the rows written to ``output_file``, a multiple of ``step`` (default ``step``).
    input_file
        Input signals over time, a CSV in FMPy's format (``"time","u[1]",...``).
    outputs
        The variables written and reported (default: the FMU's outputs).
    output_file, plot_file
        A ``.csv`` or ``.parquet`` result file and a ``.png`` plot (q, qd, energy), if given.
    interface
        ``"cs"`` (co-simulation, the FMU's integrator) or ``"me"`` (model exchange, FMPy's CVode
        with the FMU's tolerance).
    energy
        Compute the energy balance (needs fmugen's ``E``, ``T`` and states).
    progress
        A progress line on stderr for runs longer than two seconds (if it is a terminal).
    animate_file
        An animation of the robot: ``.html`` (self-contained: three views, play, pause, a time
        slider), ``.gif`` or ``.mp4`` (the front view; an MP4 needs ffmpeg, refused up front
        without it), drawn from the FMU's ``documentation/kinematics.json``
        (:mod:`fmugen.run.animation`); a floating base moves with its q and stands over the
        ground z = 0, and ``contact.<point>.force[1..3]`` outputs are drawn as arrows.

    Raises
    ------
    FmugenError
        One line: a bad argument, a model file instead of an FMU, an unwritable target, or the
        simulation's own error message.
    """
    output_file = check_target(output_file, "output_file", FORMATS) if output_file is not None else None
    plot_file = check_target(plot_file, "plot_file", (".png",)) if plot_file is not None else None
    kinematics = None
    if animate_file is not None:
        from .run.animation import ANIMATION_SUFFIXES, check_writer, read_kinematics

        animate_file = check_target(animate_file, "animate_file", ANIMATION_SUFFIXES)
        check_writer(animate_file)
        kinematics = read_kinematics(path)
    fmu = unpack(path)
    sink = instance = probe = None
    try:
        s = settings(fmu, start_time, stop_time, step, output_interval, interface)
        values = base_pose_values(fmu, start_values or {})
        check_start_values(fmu, values)
        outputs = list(outputs) if outputs is not None else fmu.names("output")
        check_names(fmu, outputs, "outputs")
        inputs = read_inputs(fmu, input_file) if input_file is not None else None
        layout = Layout.of(fmu) if energy else None
        balance = None
        if layout is not None:
            if "me" in fmu.interfaces:
                probe = Probe(fmu, layout)
                probe.start(s.start_time, values)
            balance = EnergyBalance(layout, probe, held_at_end=s.interface == "cs")
        sink = _Sink(s, outputs, layout, balance, output_file, plot_file is not None or kinematics is not None)
        instance = fmu.instance(s.interface)
        bar = Progress(s.start_time, s.stop_time) if progress else None
        try:
            run(fmu, instance, s, values, _record(fmu, outputs, layout, plot_file is not None, kinematics is not None), sink,
                inputs=inputs, progress=bar)
        finally:
            if bar is not None:
                bar.done()
        files = sink.finish()
        if plot_file is not None:
            files.append(plot(plot_file, sink.columns, sink.thinned.all(), f"{fmu.model_description.modelName}"))
        if kinematics is not None:
            from .run.animation import animation_rows

            files.append(animation_rows(animate_file, kinematics, sink.columns, sink.thinned.all()))
        final = dict(zip(sink.columns, sink.last)) if sink.last is not None else {}
        return Summary(s.interface, s.start_time, float(final.get("time", s.stop_time)), s.step, sink.count - 1,
                       {n: float(final[n]) for n in outputs if n in final},
                       balance.result() if balance is not None else None, tuple(files))
    except BaseException:
        if sink is not None:
            sink.abort()
        raise
    finally:
        for obj in (instance, probe):
            if obj is not None:
                _free(obj)
        fmu.close()


def _free(obj) -> None:
    """Free an FMPy instance (any state: FMPy has terminated it after the run) or a probe."""
    if hasattr(obj, "free"):
        obj.free()
    else:
        obj.freeInstance()
