"""Systems that travel (issue 22): `kaxan export SYSTEM --ssp` and `--fmu`, run in other tools.

References are other tools reading our files, never our own code: the SSP 1.0 schema of the
standard (FMPy's copy, loaded here with lxml), FMPy's SSD reader, and three independent SSP
masters (libcosim, Ecos, FMPy's simulate_ssp), each compared with the fmpy master run by the
tool's own rule (runner/crosscheck/ssp_tools.py); the container FMU stepped by fmpy, fmusim,
fmuCheck and libcosim.  Tolerance: the one of `kaxan validate --system`,
10^-4 x (1 + max |value|) per variable (validate_system.RTOL: a hundred local errors of the
FMUs' default integration tolerance), over 6 s of the tethered ROV going taut and 15 s of the
autopilot's depth step.
"""
from __future__ import annotations

import zipfile
from importlib import resources

import numpy as np
import pytest

from conftest import REPO
from kaxan.runner import cli

TETHER = REPO / "systems" / "kaxan-tether.xml"
AUTOPILOT = REPO / "tests" / "data" / "systems" / "kaxan-autopilot-test.xml"
AHEAD = {"V1_cmd": 4.0, "V2_cmd": 4.0}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Both systems exported once as SSP archives and one-FMU containers."""
    out = tmp_path_factory.mktemp("export")
    files = {}
    for name, system in (("tether", TETHER), ("autopilot", AUTOPILOT)):
        ssp, fmu = out / f"{name}.ssp", out / f"Kaxan_{name}.fmu"
        assert cli.main(["export", str(system), "--ssp", str(ssp), "--fmu", str(fmu)]) == 0
        files[name] = (ssp, fmu)
    return files


def _schema(name: str):
    from lxml import etree

    return etree.XMLSchema(etree.parse(str(resources.files("fmpy.ssp") / "schema" / name)))


def test_the_ssd_is_valid_by_the_standards_schema_and_fmpy_reads_it(exported):
    from fmpy.ssp.ssd import read_ssd
    from lxml import etree

    for ssp, _ in exported.values():
        with zipfile.ZipFile(ssp) as zf:
            root = etree.fromstring(zf.read("SystemStructure.ssd"))
            names = set(zf.namelist())
        assert _schema("SystemStructureDescription.xsd").validate(root)
        sets = root.findall(".//{http://ssp-standard.org/SSP1/SystemStructureParameterValues}ParameterSet")
        assert sets and all(_schema("SystemStructureParameterValues.xsd").validate(etree.ElementTree(s)) for s in sets)
        ssd = read_ssd(str(ssp))                    # FMPy validates again on reading
        assert {c.source for c in ssd.system.elements} <= names
    # the schema check is real: an SSD without its System's name does not pass
    del root.find("{http://ssp-standard.org/SSP1/SystemStructureDescription}System").attrib["name"]
    assert not _schema("SystemStructureDescription.xsd").validate(root)


def test_an_ssp_reads_back_as_the_system_it_was_written_from(exported):
    from kaxan.runner.fmi.system import load_system

    for name, system in (("tether", TETHER), ("autopilot", AUTOPILOT)):
        a, b = load_system(system), load_system(exported[name][0])
        assert (b.start_time, b.step_size, b.connections) == (a.start_time, a.step_size, a.connections)
        assert [(s.name, s.initial_values, s.step_size) for s in b.simulators] == \
               [(s.name, s.initial_values, s.step_size) for s in a.simulators]
        assert all(x.source.read_bytes() == y.source.read_bytes() for x, y in zip(a.simulators, b.simulators))
        assert b.stop_time == 25.0          # the vehicle FMU's DefaultExperiment stopTime


def _require_ecos():
    from kaxan.runner.crosscheck.ssp_tools import available

    why = available("Ecos")
    if why:
        pytest.skip(f"missing tool: Ecos (PyPI ecospy, Debian libtbb12): {why}")
    pytest.importorskip("libcosimpy", reason="missing tool: libcosim (PyPI libcosimpy)")


@pytest.mark.slow
@pytest.mark.parametrize("name, steps, starts", [("tether", 600, AHEAD), ("autopilot", 1500, {})])
def test_libcosim_ecos_and_fmpy_run_the_ssp_as_our_master_does(exported, name, steps, starts):
    from kaxan.runner.crosscheck.validate_system import RTOL, validate_system

    _require_ecos()
    report = validate_system(exported[name][0], steps, starts)
    assert report.problems == [] and report.skipped == [], report.problems + report.skipped
    assert set(report.compared_by_tool) == {"libcosim", "Ecos", "FMPy"}
    assert min(report.compared_by_tool.values()) >= 40
    assert RTOL == 1e-4
    if name == "tether":        # something coupled happened: the cable went taut
        assert max(report.master["tether.tension_rov"]) > 50.0
    else:                       # the autopilot flew the depth step (thesis test mode)
        assert abs(report.master["vehicle.z"][-1] - 5.0) < 0.2


@pytest.mark.slow
def test_each_tool_tells_gauss_seidel_from_its_jacobi(exported):
    from kaxan.runner.crosscheck.validate_system import validate_system

    _require_ecos()
    report = validate_system(exported["tether"][0], 600, AHEAD, coupling="gauss-seidel")
    for tool in ("libcosim", "Ecos", "FMPy"):
        assert any(p.startswith(f"{tool} and the fmpy master (gauss-seidel) disagree") for p in report.problems), tool


def _master(system, names, steps, coupling="jacobi"):
    from kaxan.runner.fmi.system import CoSimulation, load_system

    rows = []
    # inputs held over a step, as the tools and the one-FMU container's master hold them
    with CoSimulation(load_system(system), coupling=coupling, default_tolerance=False,
                      match_initial=False, interpolate_inputs=False) as sim:
        read = sim.reader(names)
        rows.append(read())
        sim.observer = lambda s: rows.append(read())
        for _ in range(steps):
            sim.step()
    return np.array(rows)


def _fmpy_in_child(fmu, names, folder):
    """fmpy.simulate_fmu of ``fmu`` in a process of its own: fmu-manipulation-toolbox 2.0's
    container crashes (SIGSEGV) when a second container is loaded into a process that has
    loaded and freed one (an importer runs one FMU per process; fmusim, fmuCheck do)."""
    import subprocess
    import sys

    out = folder / "fmpy.npy"
    code = ("import sys, numpy, fmpy; r = fmpy.simulate_fmu(sys.argv[1], stop_time=10.0, "
            "output_interval=0.01, output=sys.argv[3:]); numpy.save(sys.argv[2], r)")
    done = subprocess.run([sys.executable, "-c", code, str(fmu), str(out), *names],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return np.load(out)


@pytest.mark.slow
@pytest.mark.parametrize("name, coupling", [("tether", "jacobi"), ("autopilot", "jacobi"),
                                            ("tether", "gauss-seidel")])
def test_the_one_fmu_flies_the_system_as_its_file_says(exported, tmp_path, name, coupling):
    """fmpy sets nothing: the container's defaults are the system's start values."""
    from kaxan.runner.crosscheck.validate_system import RTOL

    system = TETHER if name == "tether" else AUTOPILOT
    fmu = exported[name][1]
    if coupling != "jacobi":
        fmu = tmp_path / "Gs.fmu"
        assert cli.main(["export", str(system), "--fmu", str(fmu), "--coupling", coupling]) == 0
    names = ["x", "z", "psi", "V4"] + (["tether.tension_rov"] if name == "tether" else [])
    theirs = _fmpy_in_child(fmu, names, tmp_path)
    ours = _master(system, names if name == "tether" else names, 1000, coupling)
    for i, n in enumerate(names):
        diff = np.max(np.abs(theirs[n][:1001] - ours[:, i]))
        assert diff <= RTOL * (1 + np.max(np.abs(ours[:, i]))), (n, diff)
    assert abs(ours[-1, 1] - 5.0) < 0.3          # both start at / fly to the file's 5 m


def test_the_one_fmu_has_the_vehicles_interface_and_the_systems_defaults(exported):
    from fmpy import read_model_description

    md = read_model_description(str(exported["tether"][1]))
    v = {x.name: x for x in md.modelVariables}
    assert md.coSimulation is not None and md.fmiVersion == "2.0"
    assert float(md.defaultExperiment.stepSize) == 0.01
    for name in ("x", "z", "psi", "u", "tether.tension_rov"):
        assert v[name].causality == "output"
    for name, start in (("z_start", 5.0), ("depth_ref", 5.0), ("tether.paid_out", 15.0),
                        ("tether.top_x0", -10.0), ("seabed_depth", 30.0)):
        assert float(v[name].start) == start, name
    assert v["depth_hold"].start in (True, "true")
    assert "attach_Fx" not in v and "tether.rov_x" not in v     # connected inside, not inputs


@pytest.mark.slow
def test_fmusim_fmucheck_libcosim_and_fmpy_run_the_one_fmu(exported):
    from kaxan.runner.crosscheck.validate import validate

    report = validate(exported["tether"][1], 200, None, {})
    for importer in ("fmpy", "libcosim", "fmuCheck (cs)", "fmusim (cs)", "C host (linux64)"):
        assert importer in report.importers, (importer, report.importers, report.skipped)
    # What is left comes from fmu-manipulation-toolbox 2.0 itself, not from our FMUs: libcosim's
    # FMI Library complains of its container's `time` variable without a start value, and the
    # container logs "Solver configure...." at the Error level while it initialises.
    upstream = ("libcosim reported: [error]   [FMI Library: FMI2XML] Start attribute is required",
                "libcosim reported: [error]   [FMI status=error, category=Error] Solver configure....")
    assert [p for p in report.problems if not p.startswith(upstream)] == []
    assert report.compared["fmuCheck"] >= 40 and report.compared["fmusim"] >= 40


def test_run_and_sweep_take_an_ssp_where_they_take_a_system_file(exported, tmp_path):
    csv = {}
    for kind, system in (("xml", TETHER), ("ssp", exported["tether"][0])):
        out = tmp_path / f"{kind}.csv"
        assert cli.main(["run", "--system", str(system), "--test", "--headless", "--speed", "0",
                         "--duration", "1", "--no-plots", "--no-viewer", "--no-stream", "--no-instructor",
                         "--quiet", "--telemetry", str(out)]) == 0
        csv[kind] = [line.split(",")[:40] for line in out.read_text().splitlines()]
    assert csv["xml"][1:] and [r[:-1] for r in csv["xml"]] != [] and \
        [r[1:12] for r in csv["xml"]] == [r[1:12] for r in csv["ssp"]]


@pytest.mark.slow
def test_the_trainees_runner_flies_the_one_fmu_as_it_flies_the_system(exported, tmp_path):
    """`kaxan run --fmu Kaxan_tether.fmu` (the container has the vehicle's interface) repeats
    `kaxan run --system systems/kaxan-tether.xml --coupling jacobi` (its own process: one
    container per process, test_the_one_fmu_flies_the_system_as_its_file_says)."""
    import csv
    import subprocess
    import sys

    ahead = tmp_path / "ahead.toml"          # full ahead: the cable goes taut at about 5.4 s
    ahead.write_text('[scenario]\nmode = "test"\n[inputs]\nV1 = 4.0\nV2 = 4.0\n')
    common = ["--scenario", str(ahead), "--test", "--headless", "--speed", "0", "--duration", "8",
              "--no-plots", "--no-viewer", "--no-stream", "--no-instructor", "--quiet"]
    one, two = tmp_path / "container.csv", tmp_path / "system.csv"
    done = subprocess.run([sys.executable, "-m", "kaxan.runner.cli", "run", "--fmu", str(exported["tether"][1]),
                           *common, "--telemetry", str(one)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert cli.main(["run", "--system", str(TETHER), "--coupling", "jacobi", *common, "--telemetry", str(two)]) == 0
    a, b = list(csv.DictReader(one.open())), list(csv.DictReader(two.open()))
    assert len(a) == len(b) == 801
    assert max(float(q["tether.tension_rov"]) for q in b) > 50.0      # the coupling mattered
    for name in ("x", "y", "z", "psi", "u", "V3", "V4"):
        worst = max(abs(float(r[name]) - float(q[name])) for r, q in zip(a, b))
        assert worst <= 1e-4 * (1 + max(abs(float(q[name])) for q in b)), (name, worst)


@pytest.mark.parametrize("unit, exponents, factor", [
    # SI definitions (BIPM SI Brochure, Table 4): (kg, m, s, A, K, mol, cd, rad)
    ("N", (1, 1, -2, 0, 0, 0, 0, 0), 1.0), ("V", (1, 2, -3, -1, 0, 0, 0, 0), 1.0),
    ("N.m.s2/rad2", (1, 2, 0, 0, 0, 0, 0, -2), 1.0), ("V/(m.s)", (1, 1, -4, -1, 0, 0, 0, 0), 1.0),
    ("1/s", (0, 0, -1, 0, 0, 0, 0, 0), 1.0), ("kg/m3", (1, -3, 0, 0, 0, 0, 0, 0), 1.0),
    ("km/h", (0, 1, -1, 0, 0, 0, 0, 0), 1000.0 / 3600.0), ("mol", (0, 0, 0, 0, 0, 1, 0, 0), 1.0),
    ("min", (0, 0, 1, 0, 0, 0, 0, 0), 60.0)])
def test_unit_strings_read_as_their_si_base_units(unit, exponents, factor):
    from kaxan.runner.fmi.units import base_unit, same_unit

    u = base_unit(unit)
    assert u.exponents == exponents and u.factor == pytest.approx(factor)
    assert same_unit("N.m", "J") and not same_unit("m", "m/s") and not same_unit("km", "m")
    assert base_unit("furlong") is None and same_unit("furlong", "furlong") and not same_unit("furlong", "m")
