"""What an fmugen FMU supports: one table of capability flags for both FMI versions.

Input: the FMI version, the interface (model exchange or co-simulation) and whether the FMU has
exact derivatives. Output: the capability attributes of ``<ModelExchange>`` / ``<CoSimulation>``
in the schema's order (both modelDescription.xml templates render them), and the table as
Markdown for the documentation.

Each row is one fact about c_runtime/ with its attribute in each version; a flag is never
written into a template by hand. Where the versions name a fact with opposite sense
(FMI 2's ``completedIntegratorStepNotNeeded``, FMI 3's ``needsCompletedIntegratorStep``) the row
holds the fact once and each attribute says whether it is the fact or its negation.
"""
from __future__ import annotations

from typing import Literal, NamedTuple

#: The FMI versions an FMU can be written for.
FMI_VERSIONS = (2, 3)
Interface = Literal["ModelExchange", "CoSimulation"]
INTERFACES: tuple[Interface, ...] = ("ModelExchange", "CoSimulation")
#: The value of a row that holds exactly when the FMU was built with exact derivatives.
DERIVATIVES = "derivatives"


class Attribute(NamedTuple):
    """A capability's attribute in one FMI version.

    Attributes
    ----------
    name
        The attribute of ``<ModelExchange>`` / ``<CoSimulation>``.
    negated
        The attribute says the opposite of the row's fact (its value is the negation).
    """

    name: str
    negated: bool = False


class Capability(NamedTuple):
    """One thing the runtime does or does not do.

    Attributes
    ----------
    value
        ``True``, ``False``, a count, or :data:`DERIVATIVES` (true with exact derivatives).
    interfaces
        The interfaces whose element carries it.
    fmi2, fmi3
        Its attribute in FMI 2.0 and in FMI 3.0, ``None`` where that version has none.
    runtime
        What c_runtime/ does, for the documentation.
    """

    value: bool | int | str
    interfaces: tuple[Interface, ...]
    fmi2: Attribute | None
    fmi3: Attribute | None
    runtime: str


_BOTH = INTERFACES
_ME = ("ModelExchange",)
_CS = ("CoSimulation",)

#: The capabilities, one row per fact, written in this order: those of both interfaces, then
#: model exchange's, then co-simulation's (attribute order has no meaning in the schemas).
CAPABILITIES = (
    Capability(False, _BOTH, Attribute("needsExecutionTool"), Attribute("needsExecutionTool"),
               "the binary is self-contained"),
    Capability(False, _BOTH, Attribute("canBeInstantiatedOnlyOncePerProcess"),
               Attribute("canBeInstantiatedOnlyOncePerProcess"),
               "instances share nothing: any number per process"),
    Capability(False, _BOTH, Attribute("canNotUseMemoryManagementFunctions"), None,
               "FMI 2 instances and states live in the importer's allocateMemory / freeMemory "
               "(FMI 3 has no memory callbacks: calloc and free)"),
    Capability(True, _BOTH, Attribute("canGetAndSetFMUstate"), Attribute("canGetAndSetFMUState"),
               "a restored state continues bit-identically, also in another instance"),
    Capability(True, _BOTH, Attribute("canSerializeFMUstate"), Attribute("canSerializeFMUState"),
               "serialized states carry a format tag, the instantiation token, their size and a "
               "checksum; foreign or damaged data is refused"),
    Capability(DERIVATIVES, _BOTH, Attribute("providesDirectionalDerivative"),
               Attribute("providesDirectionalDerivatives"),
               "exact Jacobian products from the generated derivative functions; an FMU built "
               "without them returns an error"),
    Capability(DERIVATIVES, _BOTH, None, Attribute("providesAdjointDerivatives"),
               "exact transposed Jacobian products, likewise"),
    Capability(False, _BOTH, None, Attribute("providesPerElementDependencies"),
               "the dependencies are in ModelStructure; fmi3GetVariableDependencies is an error"),
    Capability(False, _BOTH, None, Attribute("providesEvaluateDiscreteStates"),
               "no clocks; fmi3EvaluateDiscreteStates is an error"),
    Capability(False, _ME, Attribute("completedIntegratorStepNotNeeded", negated=True),
               Attribute("needsCompletedIntegratorStep"),
               "CompletedIntegratorStep may be left out; called, it never asks for an event"),
    Capability(True, _CS, Attribute("canHandleVariableCommunicationStepSize"),
               Attribute("canHandleVariableCommunicationStepSize"),
               "every doStep may have its own step size"),
    Capability(False, _CS, Attribute("canInterpolateInputs"), None,
               "inputs are held constant over a step; fmi2SetRealInputDerivatives is an error"),
    Capability(0, _CS, Attribute("maxOutputDerivativeOrder"), Attribute("maxOutputDerivativeOrder"),
               "no output derivatives: fmi2GetRealOutputDerivatives and fmi3GetOutputDerivatives "
               "are errors"),
    Capability(False, _CS, Attribute("canRunAsynchronuously"), None,
               "fmi2DoStep is synchronous, never fmi2Pending; fmi2CancelStep is an error"),
    Capability(False, _CS, None, Attribute("providesIntermediateUpdate"),
               "the intermediateUpdate callback is never called"),
    Capability(False, _CS, None, Attribute("mightReturnEarlyFromDoStep"),
               "fmi3DoStep never returns early (earlyReturn is always false)"),
    Capability(False, _CS, None, Attribute("canReturnEarlyAfterIntermediateUpdate"),
               "no intermediate update to return after"),
    Capability(True, _CS, None, Attribute("hasEventMode"),
               "instantiated with eventModeUsed, an instance leaves initialization into Event "
               "Mode, and fmi3EnterStepMode / fmi3EnterEventMode switch between Step and Event "
               "Mode (fmi3UpdateDiscreteStates settles the joint stops; their events are located inside "
               "fmi3DoStep); without, Event Mode is refused"),
)


def _text(value: bool | int) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def capability_attributes(fmi_version: int, interface: Interface,
                          derivatives: bool = True) -> list[tuple[str, str]]:
    """The (name, value) capability attributes of ``interface``'s element in an FMI
    ``fmi_version`` (2 or 3) modelDescription.xml, in the schema's order."""
    pairs = []
    for c in CAPABILITIES:
        attribute = c.fmi2 if fmi_version == 2 else c.fmi3
        if attribute is None or interface not in c.interfaces:
            continue
        value = derivatives if c.value == DERIVATIVES else c.value
        if attribute.negated:
            value = not value
        pairs.append((attribute.name, _text(value)))
    return pairs


def markdown() -> str:
    """The table for the documentation: each fact with its attribute and value per version."""

    def cell(c: Capability, attribute: Attribute | None) -> str:
        if attribute is None:
            return "—"
        if c.value == DERIVATIVES:
            value = "false with exact derivatives, else true" if attribute.negated else \
                "true with exact derivatives, else false"
        else:
            value = _text(not c.value if attribute.negated else c.value)
        return f"`{attribute.name}` = {value}"

    lines = ["| FMI 2.0 | FMI 3.0 | in | what the runtime does |", "|---|---|---|---|"]
    for c in CAPABILITIES:
        where = "ME, CS" if c.interfaces == _BOTH else ("ME" if c.interfaces == _ME else "CS")
        lines.append(f"| {cell(c, c.fmi2)} | {cell(c, c.fmi3)} | {where} | {c.runtime} |")
    return "\n".join(lines) + "\n"


def symplectic_possible(dyn) -> bool:
    """Whether a model (:class:`~fmugen.derive.Dynamics`) can have the symplectic integrator at
    all: its Newton step is in q with dq/dt = qd (a floating base's v is not) and its phi has no
    contact forces; with exact derivatives its FMU then offers it."""
    return not dyn.floating_base and not dyn.model.contacts
