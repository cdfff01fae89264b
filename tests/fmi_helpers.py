"""Drive an FMU of either FMI version through FMPy's low-level FMU2Slave / FMU3Slave, with a
logger that records messages and one set of method names for both versions; the standard's
function names; an FMU's C sources, as the package packed them; a model-exchange instance in
continuous-time mode and its Jacobian by directional derivatives and by central differences."""
from __future__ import annotations

import zipfile
from ctypes import c_void_p
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Model, FMU3Slave

#: Functions of model exchange only (FMI 2.0 section 3.2, FMI 3.0 section 3.2): the export
#: checks once left them out. A sample of each; :func:`standard_functions` has them all.
FMI2_ME_FUNCTIONS = frozenset({
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives",
    "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
})
FMI3_ME_FUNCTIONS = frozenset({
    "fmi3InstantiateModelExchange", "fmi3EnterContinuousTimeMode", "fmi3CompletedIntegratorStep",
    "fmi3SetTime", "fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators", "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfContinuousStates", "fmi3GetNumberOfEventIndicators",
})
#: How many functions the standard's header declares: 44 in FMI 2.0, 75 in FMI 3.0.
_STANDARD_COUNT = {2: 44, 3: 75}


def standard_functions(version: int) -> frozenset[str]:
    """Every function an FMU of FMI ``version`` exports (all of them, whatever its capability
    flags), read from the standard's ``fmi<version>Functions.h`` that c_runtime/ ships unmodified
    (so the list does not come from the runtime's own code)."""
    import re

    from fmugen.resources import runtime_dir

    header = (runtime_dir() / f"fmi{version}Functions.h").read_text(encoding="utf-8")
    names = frozenset(re.findall(rf"FMI{version}_Export\s+fmi{version}\w+TYPE\s+(fmi{version}\w+)\s*;", header))
    assert len(names) == _STANDARD_COUNT[version], sorted(names)
    assert (FMI2_ME_FUNCTIONS if version == 2 else FMI3_ME_FUNCTIONS) <= names
    return names


def unpack_sources(fmu: Path | dict[str, bytes], folder: Path) -> list[Path]:
    """Unpack the ``sources/`` of an FMU into ``folder``; its ``.c`` files, sorted. ``fmu`` is the
    path of one, or the members :func:`fmugen.fmu.package.fmu_contents` made (for generated
    code made with a configuration of the test's own).

    The FMU's own sources, not a list of them restated here: every ``.c`` file among them is
    compiled (the package's rule, which its ``SourceFiles`` / buildDescription.xml state). The
    sources of two FMUs of one model may share a folder: the runtime core and the generated
    files are the same, each FMI version's glue has names of its own (the configuration header,
    which differs only in the token, is the later one's).
    """
    if isinstance(fmu, dict):
        members = fmu
    else:
        with zipfile.ZipFile(fmu) as archive:
            members = {name: archive.read(name) for name in archive.namelist()}
    for name, data in members.items():
        if name.startswith("sources/") and not name.endswith("/"):
            (folder / name.removeprefix("sources/")).write_bytes(data)
    return sorted(folder.glob("*.c"))


class Instance:
    """One co-simulation instance with value references by name and the log it produced."""

    def __init__(self, path: Path, name: str = "instance", unzipdir: str | None = None) -> None:
        self.md = read_model_description(str(path))
        self.version = 3 if self.md.fmiVersion.startswith("3") else 2
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzipdir = unzipdir or extract(str(path))
        self.messages: list[tuple[int, str, str]] = []
        self.initialized = False
        common = dict(guid=self.md.guid, unzipDirectory=self.unzipdir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if self.version == 2:
            def logger(env: c_void_p, instance: bytes, status: int, category: bytes, message: bytes) -> None:
                # the runtime formats its messages itself and escapes a literal % as %%
                self.messages.append((status, category.decode(), message.decode().replace("%%", "%")))

            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
            self._callbacks.freeMemory = defaultCallbacks.freeMemory
            # no fmpy.logging.addLoggerProxy here: its proxy is process-global, so with two
            # instances alive the messages of one would reach the other's list
            self.fmu = FMU2Slave(**common)
            self.fmu.instantiate(callbacks=self._callbacks)
        else:
            def log_message(env: c_void_p, status: int, category: bytes, message: bytes) -> None:
                self.messages.append((status, category.decode(), message.decode()))

            self.fmu = FMU3Slave(**common)
            self.fmu.instantiate(logMessage=log_message)

    # -- values --------------------------------------------------------------------------
    def set(self, **values: float) -> None:
        """Set Reals by name (``q_1`` stands for ``q[1]``)."""
        self.set_reals({self.name(k): v for k, v in values.items()})

    def set_reals(self, values: dict[str, float]) -> None:
        """Set Reals by their FMU names."""
        vrs, numbers = [self.vr[n] for n in values], [float(v) for v in values.values()]
        (self.fmu.setReal if self.version == 2 else self.fmu.setFloat64)(vrs, numbers)

    def get(self, *names: str) -> np.ndarray:
        """Get Reals by name."""
        vrs = [self.vr[self.name(n)] for n in names]
        return np.array((self.fmu.getReal if self.version == 2 else self.fmu.getFloat64)(vrs))

    @staticmethod
    def name(key: str) -> str:
        """``q_1`` -> ``q[1]``; other names unchanged."""
        stem, _, index = key.rpartition("_")
        return f"{stem}[{index}]" if stem in ("q", "qd", "u") and index.isdigit() else key

    # -- life cycle ------------------------------------------------------------------------
    def initialize(self, **start: float) -> None:
        if self.version == 2:
            self.fmu.setupExperiment(startTime=0.0)
        if start:
            self.set(**start)
        if self.version == 2:
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        self.initialized = True

    def do_step(self, t: float, h: float) -> None:
        self.fmu.doStep(t, h)

    def set_debug_logging(self, on: bool, categories: list[str]) -> None:
        self.fmu.setDebugLogging(on, categories)

    # -- FMU state -------------------------------------------------------------------------
    def get_state(self):
        return self.fmu.getFMUstate() if self.version == 2 else self.fmu.getFMUState()

    def set_state(self, state) -> None:
        (self.fmu.setFMUstate if self.version == 2 else self.fmu.setFMUState)(state)

    def free_state(self, state) -> None:
        (self.fmu.freeFMUstate if self.version == 2 else self.fmu.freeFMUState)(state)

    def serialize(self, state) -> bytes:
        return bytes(self.fmu.serializeFMUstate(state) if self.version == 2 else self.fmu.serializeFMUState(state))

    def deserialize(self, blob: bytes, state=None):
        if self.version == 2:
            return self.fmu.deSerializeFMUstate(blob, state) if state is not None else self.fmu.deSerializeFMUstate(blob)
        return self.fmu.deserializeFMUState(blob, state)

    def errors(self) -> list[str]:
        return [m for s, _, m in self.messages if s >= 3]

    def free(self) -> None:
        if self.initialized:
            self.fmu.terminate()
        self.fmu.freeInstance()


def unit_of(variable) -> str | None:
    """A model variable's unit as FMPy reads it: its own (FMI 2) or its declared type's (FMI 3,
    where fmugen gives units through a Float64Type)."""
    declared = getattr(variable, "declaredType", None)
    return variable.unit or (declared.unit if declared is not None else None)


class ModelExchange:
    """One model-exchange instance in continuous-time mode, either FMI version."""

    def __init__(self, path, start: dict[str, float]) -> None:
        self.md = read_model_description(str(path))
        self.version = 3 if self.md.fmiVersion.startswith("3") else 2
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.n = sum(1 for v in self.md.modelVariables if v.name.startswith("q["))
        self.messages: list[str] = []
        common = dict(guid=self.md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="me")
        if self.version == 2:
            self.fmu = FMU2Model(**common)
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=0.0)
            self.set(start)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            self.fmu.newDiscreteStates()
        else:
            def log_message(env: c_void_p, status: int, category: bytes, message: bytes) -> None:
                self.messages.append(message.decode())

            self.fmu = FMU3Model(**common)
            self.fmu.instantiate(logMessage=log_message)
            self.set(start)
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
            self.fmu.updateDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def set(self, values: dict[str, float]) -> None:
        vrs, numbers = [self.vr[k] for k in values], [float(v) for v in values.values()]
        (self.fmu.setReal if self.version == 2 else self.fmu.setFloat64)(vrs, numbers)

    def get(self, names: list[str]) -> np.ndarray:
        vrs = [self.vr[k] for k in names]
        return np.array((self.fmu.getReal if self.version == 2 else self.fmu.getFloat64)(vrs))

    def set_x(self, x: np.ndarray) -> None:
        from ctypes import c_double
        self.fmu.setContinuousStates((c_double * len(x))(*x), len(x))

    def directional(self, unknowns: list[str], knowns: list[str], seed) -> np.ndarray:
        u, k = [self.vr[n] for n in unknowns], [self.vr[n] for n in knowns]
        return np.array(self.fmu.getDirectionalDerivative(u, k, list(map(float, seed))))

    def adjoint(self, unknowns: list[str], knowns: list[str], seed) -> np.ndarray:
        u, k = [self.vr[n] for n in unknowns], [self.vr[n] for n in knowns]
        return np.array(self.fmu.getAdjointDerivative(u, k, list(map(float, seed)), nSensitivity=len(k)))

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def derivative_flags(path, interface: str, fmi_version: int) -> bool:
    """The capability flags in modelDescription.xml (FMPy does not read FMI 3's)."""
    import xml.etree.ElementTree as ET
    import zipfile

    with zipfile.ZipFile(path) as z:
        element = ET.fromstring(z.read("modelDescription.xml")).find(interface)
    names = (["providesDirectionalDerivative"] if fmi_version == 2
             else ["providesDirectionalDerivatives", "providesAdjointDerivatives"])
    return all(element.get(n) == "true" for n in names)


def fmu_names(md) -> tuple[list[str], list[str], list[str]]:
    names = [v.name for v in md.modelVariables]
    states = [n for n in names if n.startswith(("q[", "qd["))]
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    unknowns = [n for n in names if n.startswith("der(")] + states + ["T", "U", "E"]
    return states, inputs, unknowns


def directional_jacobian(me: ModelExchange, unknowns, knowns) -> np.ndarray:
    return np.column_stack([me.directional(unknowns, knowns, np.eye(len(knowns))[j]) for j in range(len(knowns))])


def central_differences(me: ModelExchange, states: list[str], inputs: list[str], unknowns: list[str],
                        x0: np.ndarray, u0: dict[str, float], h: float) -> np.ndarray:
    """d unknowns / d (states, inputs) by central differences of the FMU's own values (the
    states set with setContinuousStates, the inputs with setReal); the instance left at (x0, u0)."""
    def values(x, u):
        me.set_x(x)
        me.set(u)
        return me.get(unknowns)

    columns = []
    for j, k in enumerate(states + inputs):
        x, u = x0.copy(), dict(u0)
        if j < len(states):
            x[j] += h
            plus = values(x, u)
            x[j] -= 2 * h
            minus = values(x, u)
        else:
            u[k] += h
            plus = values(x, u)
            u[k] -= 2 * h
            minus = values(x, u)
        columns.append((plus - minus) / (2 * h))
    values(x0, u0)
    return np.column_stack(columns)
