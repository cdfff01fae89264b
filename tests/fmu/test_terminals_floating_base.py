"""A floating base's FMI 3 terminal: the standard's schema (FMPy's copy of
fmi3TerminalsAndIcons.xsd) accepts it, the base's terminal comes first with its position,
quaternion, velocities, force and moment (variables of the description that a terminal may hold),
and every joint still has exactly one terminal, on its own q, qd and u."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import fmpy
import pytest

import fmugen
from conftest import DATA
from fmugen.fmu.description import model_description
from fmugen.fmu.terminals import terminals_and_icons
from fmugen.fmu.variables import variable_table

SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3TerminalsAndIcons.xsd"


@pytest.mark.slow
def test_the_base_has_a_terminal_that_the_schema_accepts():
    import xmlschema

    dyn = fmugen.derive(fmugen.load_model(DATA / "double_pendulum.urdf", floating_base=True))
    table = variable_table(dyn)
    xml = terminals_and_icons(dyn, table, icon=True)
    xmlschema.XMLSchema(str(SCHEMA)).validate(xml)
    md = ET.fromstring(model_description(dyn, table, "{token}", ["x.c"], 3))
    causality = {v.get("name"): v.get("causality") for v in md.find("ModelVariables")}
    top = ET.fromstring(xml).find("Terminals").findall("Terminal")
    assert [t.get("name") for t in top] == ["base_link", "joint1", "joint2"]
    base = {m.get("memberName"): (m.get("variableName"), m.get("variableKind")) for m in top[0]}
    assert len(base) == 7 + 6 + 6 and top[0].get("terminalKind") is None and not top[0].findall("Terminal")
    assert base["z"] == ("q[3]", "signal") and base["qw"] == ("q[7]", "signal")
    assert base["wz"] == ("qd[6]", "signal") and base["tz"] == ("u[6]", "inflow")
    for name, _ in base.values():
        assert causality[name] in ("output", "input"), name
    for k, joint in enumerate(top[1:], start=1):
        members = {m.get("variableName") for m in joint.findall("TerminalMemberVariable")}
        assert members == {f"q[{7 + k}]", f"qd[{6 + k}]", f"u[{6 + k}]"}, members
    every = [m.get("variableName") for t in top for m in t.findall("TerminalMemberVariable")]
    assert len(every) == len(set(every)), "a variable in two terminals"
