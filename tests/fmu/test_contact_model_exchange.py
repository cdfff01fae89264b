"""The contact FMUs as Model Exchange under FMPy's CVode (FMI 2 and 3) against their co-simulation
runs: the ball's first apex after the bounce, the sliding box's stopping distance and its resting
height. CVode at rtol 1e-10 lands within 1e-8 of the co-simulation (measured: apex 6e-9 relative,
distance 2e-12 relative, height 5e-10 m); the tolerances below leave a margin for other machines."""
from __future__ import annotations

import warnings

import pytest

import fmugen
from test_contact_bounce import BALL, DROP, FORCE, independent_apex, measured_apex
from test_contact_friction import CORNERS, REST

RTOL = 1e-10  # CVode's relative tolerance (FMPy's default 1e-4 is far too loose for a stiff contact)

pytestmark = pytest.mark.slow  # builds FMUs and runs CVode


def model_exchange(fmu, stop, starts, output):
    from fmpy import simulate_fmu

    return simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=RTOL, stop_time=stop,
                        output_interval=1e-3, start_values=starts, output=output)


def co_simulation(fmu, stop, starts, output):
    from fmpy import simulate_fmu

    return simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop, output_interval=1e-3, start_values=starts,
                        output=output)


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def version(request):
    return request.param


def build(folder, urdf, version, **options):
    (folder / "model.urdf").write_text(urdf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(folder / "model.urdf", floating_base=True, **options)
        return fmugen.build_fmu(model, folder / "model.fmu", fmi_version=version)


def test_the_bounce_apex_under_cvode_is_the_co_simulations(tmp_path, version):
    fmu = build(tmp_path, BALL, version, contacts="collision-spheres")
    starts = {"q[3]": DROP, "contact.dissipation": 1.0}
    output = ["q[3]", FORCE]
    me, cs = (run(fmu, 1.2, starts, output) for run in (model_exchange, co_simulation))
    assert measured_apex(me) == pytest.approx(measured_apex(cs), rel=1e-7)
    assert measured_apex(me) == pytest.approx(independent_apex(1e5, 1.0), rel=1e-7)


def test_the_sliding_box_under_cvode_stops_where_the_co_simulation_does(tmp_path, version):
    from test_contact_friction import BOX

    fmu = build(tmp_path, BOX, version, contact=CORNERS)
    starts = {"q[3]": REST, "qd[1]": 2.0, "contact.static_friction": 0.5, "contact.dynamic_friction": 0.5}
    output = ["q[1]", "q[3]", "qd[1]"]
    me, cs = (run(fmu, 0.8, starts, output) for run in (model_exchange, co_simulation))
    assert abs(me["qd[1]"][-1]) < 1e-6 and abs(cs["qd[1]"][-1]) < 1e-6  # both stopped
    assert me["q[1]"][-1] == pytest.approx(cs["q[1]"][-1], rel=1e-7)
    assert me["q[3]"][-1] == pytest.approx(cs["q[3]"][-1], abs=1e-8)  # resting on its corners
    assert me["q[3]"][-1] == pytest.approx(REST, abs=1e-8)
