"""What Python takes from the FMU instead of copying it: names, defaults and units read from
modelDescription.xml, one location rule, and the two values of g each matching the FMU."""

import dataclasses

import pytest

from tvfmu.fmu import fmu_path
from tvfmu.units import PAPER_GRAVITY, STANDARD_GRAVITY


def by_name(md):
    return {v.name: v for v in md.modelVariables}


def test_standard_gravity_is_the_display_unit_g(md):
    (g,) = [d for u in md.unitDefinitions for d in u.displayUnits if d.name == "g"]
    assert 1.0 / g.factor == pytest.approx(STANDARD_GRAVITY, rel=1e-12)


def test_the_papers_g_is_the_fmus_default_gravity(md):
    assert float(by_name(md)["gravity"].start) == PAPER_GRAVITY


def test_the_reference_model_starts_from_the_fmus_defaults(md):
    from tvfmu.reference import Params

    v = by_name(md)
    for f in dataclasses.fields(Params):
        start = v[f.name].start
        expected = (start in ("true", True)) if v[f.name].type == "Boolean" else float(start)
        assert getattr(Params(), f.name) == expected, f.name


def test_the_slave_reads_inputs_and_states_from_the_fmu(slave, md):
    from tvfmu.slave import STATES

    v = by_name(md)
    assert slave.inputs == tuple(n for n, x in v.items() if x.causality == "input")
    assert STATES == tuple(n for n, x in v.items() if x.causality == "output" and x.initial == "exact")
    assert slave.start_value("sprocketRadius") == float(v["sprocketRadius"].start)
    assert slave.start_value("sprocketRadius", {"sprocketRadius": 0.25}) == 0.25


def test_one_location_rule(monkeypatch, tmp_path):
    monkeypatch.delenv("TVFMU_FMU_DIR", raising=False)
    assert fmu_path("Drivetrain").parts[-2:] == ("fmu", "Drivetrain.fmu")
    monkeypatch.setenv("TVFMU_FMU_DIR", str(tmp_path))
    assert fmu_path() == tmp_path / "TrackedVehicle.fmu"
    from tvfmu.cosim.systems import fmu_path as cosim_fmu_path
    from tvfmu.slave import fmu_default_path

    assert fmu_default_path() == tmp_path / "TrackedVehicle.fmu"
    assert cosim_fmu_path("DrivetrainTorque") == tmp_path / "DrivetrainTorque.fmu"
