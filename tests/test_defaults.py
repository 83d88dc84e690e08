"""One source of defaults (issue 22): every default the runner shows or sets is the FMU's or the
system file's.  The reference values are read here from each shipped FMU's modelDescription.xml
and each shipped system file with ElementTree, not through the runner's readers."""
from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import pytest

from conftest import REPO

VEHICLES = sorted(p for p in (REPO / "fmus").glob("KaxanROV*.fmu"))
SYSTEMS = sorted((REPO / "systems").glob("*.xml"))


def _description(fmu):
    with zipfile.ZipFile(fmu) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def _starts(fmu) -> dict:
    """{name: start} of every variable, FMI 2.0 (ScalarVariable/<Type start>) or 3.0 (arrays
    element by element, as FMI 2.0 names them: leg_x[1] ...)."""
    root = _description(fmu)
    out = {}
    if root.get("fmiVersion", "").startswith("2"):
        for v in root.iter("ScalarVariable"):
            typed = next(iter(v), None)
            if typed is not None and typed.get("start") is not None:
                out[v.get("name")] = typed.get("start")
    else:
        for v in root.find("ModelVariables"):
            if v.get("start") is None:
                continue
            items = v.get("start").split()
            if v.find("Dimension") is not None:
                out.update({f"{v.get('name')}[{i}]": x for i, x in enumerate(items, start=1)})
            else:
                out[v.get("name")] = items[0]
    return out


def _value(text: str):
    return text == "true" if text in ("true", "false") else float(text)


@pytest.mark.parametrize("fmu", VEHICLES, ids=lambda p: p.name)
def test_the_runners_site_is_the_fmus_where_a_scenario_says_nothing(fmu):
    from kaxan.runner.fmi.archive import read_model
    from kaxan.runner.formats.scenario import Scenario

    starts = _starts(fmu)
    scenario = Scenario()
    assert scenario.seabed_depth == _value(starts["seabed_depth"])          # before any FMU: the shipped one's
    scenario.validate(read_model(fmu))
    site = scenario.site_values()
    for name, value in site.items():
        assert value == _value(starts[name]), (fmu.name, name, value, starts[name])
    legs = [(_value(starts[f"leg_x[{i}]"]), _value(starts[f"leg_y[{i}]"])) for i in range(1, 5)]
    px, py = _value(starts["platform_x"]), _value(starts["platform_y"])
    scenario.viewer["platform"] = True
    assert scenario.platform_legs == [(px + x, py + y) for x, y in legs]


def test_the_viewer_draws_the_fmus_seabed_and_platform_by_default():
    from kaxan.viewer.scene import SceneConfig

    starts = _starts(REPO / "fmus" / "KaxanROV.fmu")
    config = SceneConfig()
    assert config.seabed_depth == _value(starts["seabed_depth"])
    assert config.platform == _value(starts["platform"])
    assert config.platform_position == (_value(starts["platform_x"]), _value(starts["platform_y"]))


@pytest.mark.parametrize("fmu", VEHICLES, ids=lambda p: p.name)
def test_test_mode_steps_and_lasts_as_the_fmus_default_experiment(fmu):
    from kaxan.runner.formats.scenario import Scenario, default_scenario

    experiment = _description(fmu).find("DefaultExperiment")
    for sc in (Scenario(), default_scenario("test")):
        assert sc.mode == "test"
        assert sc.step == float(experiment.get("stepSize"))
        assert sc.duration == float(experiment.get("stopTime"))


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda p: p.name)
def test_a_system_runs_with_its_files_step_and_start_values(system):
    from kaxan.runner.fmi.system import CoSimulation, load_system

    root = ET.parse(system).getroot()
    ns = {"o": root.tag.split("}")[0][1:]}
    loaded = load_system(system)
    assert loaded.step_size == float(root.find("o:BaseStepSize", ns).text)
    with CoSimulation(loaded, match_initial=False) as sim:
        assert sim.step_size == loaded.step_size
        for el in root.iter(f"{{{ns['o']}}}Simulator"):
            for iv in el.iter(f"{{{ns['o']}}}InitialValue"):
                typed = next(iter(iv))
                expected = _value(typed.get("value").lower()) if typed.tag.endswith("Boolean") else float(typed.get("value"))
                got = sim.get(iv.get("variable")) if el.get("name") == loaded.simulators[0].name else \
                    sim.get(f"{el.get('name')}.{iv.get('variable')}")
                assert got == expected, (system.name, el.get("name"), iv.get("variable"))
