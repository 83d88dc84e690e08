"""kaxan build: manifest, reproducibility, recorded source hash, binaries from the FMU's sources."""
from __future__ import annotations

import shutil
import zipfile

import numpy as np
import pytest

from kaxan.runner.build import command as build
from kaxan.runner.build.command import BuildError

SPECS = build.read_manifest()
VARIANTS = [(s, fmi) for s in SPECS for fmi in s.fmi]
VARIANT_IDS = [build.fmu_filename(s.name, fmi) for s, fmi in VARIANTS]


@pytest.mark.parametrize("spec,fmi", VARIANTS, ids=VARIANT_IDS)
def test_committed_fmu_records_current_sources(spec, fmi):
    fmu = build.REPO / "fmus" / build.fmu_filename(spec.name, fmi)
    assert fmu.is_file(), f"{fmu} missing: run `kaxan build`"
    assert build.recorded_hash(fmu) == build.source_hash(spec.package_dir), \
        f"{fmu.name} is stale: modelica/ changed since it was built; run `kaxan build`"


@pytest.mark.slow
@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_rebuild_is_byte_identical(spec, rumoca):
    assert build.check(spec, build.REPO / "fmus", rumoca) == []


def test_every_manifest_entry_ships_fmi2_and_fmi3():
    assert all(spec.fmi == ("2.0", "3.0") for spec in SPECS)


@pytest.mark.parametrize("spec,fmi", VARIANTS, ids=VARIANT_IDS)
def test_fmu_identity_is_normalised(spec, fmi):
    with zipfile.ZipFile(build.REPO / "fmus" / build.fmu_filename(spec.name, fmi)) as zf:
        names = zf.namelist()
        description = zf.read("modelDescription.xml").decode()
        sources = "".join(zf.read(n).decode() for n in names if n.startswith("sources/"))
    assert f'modelIdentifier="{spec.name}"' in description
    assert "Rumoca_" not in description + sources
    assert "<DefaultExperiment" in description
    if fmi == "2.0":
        assert {f"binaries/linux64/{spec.name}.so", f"binaries/win64/{spec.name}.dll"} <= set(names)
        guid = description.split('guid="{')[1].split("}")[0]
    else:
        assert {f"binaries/x86_64-linux/{spec.name}.so", f"binaries/x86_64-windows/{spec.name}.dll"} <= set(names)
        guid = description.split('instantiationToken="')[1].split('"')[0]
    assert guid in sources, "the GUID checked by the instantiate function must be the one in modelDescription.xml"
    for patch in ("instance-environment", "logging", "substep-budget", "api-guard", "fmu-state"):
        assert f'kaxan-build patch "{patch}"' in sources, patch


@pytest.mark.slow
def test_binary_rebuilt_from_fmu_sources_gives_same_trajectory(tmp_path):
    from fmpy import simulate_fmu

    original = build.REPO / "fmus" / "MassSpringDamper.fmu"
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(original) as zf:
        zf.extractall(unpacked)
    shutil.rmtree(unpacked / "binaries")
    build.build_binary(unpacked, ("linux64",))
    rebuilt = tmp_path / "MassSpringDamper.fmu"
    build.write_fmu(unpacked, rebuilt)
    runs = [simulate_fmu(str(f), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.01,
                         start_values={"controllerType": 3}, output=["x", "v", "a", "F"])
            for f in (original, rebuilt)]
    for name in ("x", "v", "a", "F"):
        np.testing.assert_allclose(runs[1][name], runs[0][name], rtol=1e-12, atol=1e-12)


def test_manifest_errors_name_the_key(tmp_path):
    bad = tmp_path / "manifest.toml"
    bad.write_text('[[fmu]]\nname = "X"\nsource = "modelica/KaxanROV/package.mo"\n')
    with pytest.raises(BuildError, match="needs a string 'model'"):
        build.read_manifest(bad)
    bad.write_text('[[fmu]]\nname = "9bad"\nmodel = "A.B"\nsource = "modelica/KaxanROV/package.mo"\n')
    with pytest.raises(BuildError, match="not a C identifier"):
        build.read_manifest(bad)
    bad.write_text('[[fmu]]\nname = "X"\nmodel = "A.B"\nsource = "modelica/KaxanROV/package.mo"\n'
                   'interpolate_inputs = "yes"\n')
    with pytest.raises(BuildError, match=r"\[\[fmu\]\] X: interpolate_inputs must be true or false, not 'yes'"):
        build.read_manifest(bad)


def test_modelica_error_reports_file_and_line(tmp_path, rumoca):
    package = tmp_path / "Broken"
    package.mkdir()
    (package / "package.mo").write_text(
        'within;\npackage Broken "b"\n  model M "m"\n    Real x(start=0, fixed=true) "x";\n'
        '  equation\n    der(x) = undefinedName;\n  end M;\nend Broken;\n')
    spec = build.FmuSpec("Broken", "Broken.M", package / "package.mo")
    with pytest.raises(BuildError) as info:
        build.run_rumoca(rumoca, spec, tmp_path / "out")
    message = str(info.value)                # one line: the diagnostics joined by "; "
    assert "\n" not in message and "package.mo:6:" in message.split("; ", 1)[1], message


def test_missing_compiler_says_how_to_get_it(monkeypatch, tmp_path):
    monkeypatch.setenv("RUMOCA", str(tmp_path / "nothing"))
    monkeypatch.setattr(build, "REPO", tmp_path / "repo")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(BuildError, match="tools/build-rumoca"):
        build.find_rumoca()


def test_source_hash_follows_every_modelica_file(tmp_path):
    package = tmp_path / "P"
    (package / "Sub").mkdir(parents=True)
    (package / "package.mo").write_text("within; package P end P;")
    (package / "Sub" / "M.mo").write_text("model M end M;")
    monkey_repo = build.REPO
    try:
        build.REPO = tmp_path
        before = build.source_hash(package)
        (package / "Sub" / "M.mo").write_text("model M  end M;")
        assert build.source_hash(package) != before
        (package / "notes.txt").write_text("not a source")
        after = build.source_hash(package)
        (package / "notes.txt").write_text("still not a source")
        assert build.source_hash(package) == after
    finally:
        build.REPO = monkey_repo


@pytest.mark.slow
def test_one_edit_of_the_vehicle_data_changes_the_fmu(tmp_path, rumoca, monkeypatch):
    """Data.Kaxan is the one home of the vehicle's numbers: editing a value there (and nothing
    else) changes the exported FMU's start value, and derived defaults (volume = m/rho) follow."""
    import xml.etree.ElementTree as ET

    library = tmp_path / "modelica" / "KaxanROV"
    shutil.copytree(build.REPO / "modelica" / "KaxanROV", library)
    data = library / "Data" / "Kaxan.mo"
    text = data.read_text(encoding="utf-8")
    for old, new in (("Types.Mass m = 108 ", "Types.Mass m = 120 "),
                     ("Types.MomentOfInertia Iy = 13.14 ", "Types.MomentOfInertia Iy = 20.5 ")):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    data.write_text(text, encoding="utf-8")
    monkeypatch.setattr(build, "REPO", tmp_path)
    spec = build.FmuSpec("KaxanROV", "KaxanROV.Export.KaxanROV", library / "package.mo")
    fmu_dir = build.compile_sources(spec, tmp_path / "work", rumoca)
    root = ET.parse(fmu_dir / "modelDescription.xml").getroot()
    start = {sv.get("name"): sv.find("Real").get("start") for sv in root.iter("ScalarVariable")
             if sv.get("causality") == "parameter" and sv.find("Real") is not None}
    assert float(start["m"]) == 120.0
    assert float(start["Iy"]) == 20.5
    assert float(start["volume"]) == pytest.approx(120.0 / 1025.0, rel=1e-12)
    assert float(start["Ix"]) == 6.05                      # the rest unchanged


@pytest.mark.slow
def test_every_example_compiles(tmp_path, rumoca):
    """The library's Examples are its documentation: each one must still translate."""
    import subprocess

    package = build.REPO / "modelica" / "KaxanROV"
    examples = (package / "Examples" / "package.order").read_text().split()
    assert examples
    for name in examples:
        proc = subprocess.run([str(rumoca), "compile", str(package / "package.mo"), "--model",
                               f"KaxanROV.Examples.{name}", "--target", "fmi2", "--output",
                               str(tmp_path / name)], capture_output=True, text=True)
        assert proc.returncode == 0, f"KaxanROV.Examples.{name}:\n{proc.stdout}{proc.stderr}"


def _package(tmp_path, annotation: str):
    """A one-file library whose package.mo carries ``annotation``; its FmuSpec."""
    folder = tmp_path / "Lib"
    folder.mkdir()
    (folder / "package.mo").write_text(f'within;\npackage Lib "a library"\n  {annotation}\nend Lib;\n')
    return build.FmuSpec("Lib", "Lib.Model", folder / "package.mo")


@pytest.mark.parametrize("annotation,version", [
    ('annotation(version="1.2.3", versionDate="2025-01-31");', "1.2.3"),
    ('annotation(Documentation(info="<html>see version=\\"9.9\\" // not a comment</html>"),\n'
     '           uses(Other(version="4.0.0")), version = "0.2.0");', "0.2.0"),
    ('// annotation(version="7.0.0");\n  annotation(preferredView="info", version="0.3.0");', "0.3.0"),
])
def test_library_version_is_the_packages_own_version_annotation(tmp_path, annotation, version):
    """MSL style: the package's top-level version modifier; one inside a string, a comment or
    a nested uses(...) is not it."""
    assert build.library_version(_package(tmp_path, annotation)) == version


def test_a_library_without_a_version_annotation_has_none(tmp_path):
    """(its FMUs then have no modelDescription version; the shipped ones all have: below)"""
    spec = _package(tmp_path, 'annotation(Documentation(info="version=\\"1\\""), uses(X(version="2")));')
    assert build.library_version(spec) is None


@pytest.mark.parametrize("spec,fmi", VARIANTS, ids=VARIANT_IDS)
def test_fmu_version_is_the_modelica_library_version(spec, fmi):
    """modelDescription's version is the version annotation of modelica/KaxanROV/package.mo
    (read here with a plain pattern over the first annotation line)."""
    import re

    text = (spec.package_dir / "package.mo").read_text(encoding="utf-8")
    annotated = re.search(r'^\s*annotation\(version="([^"]+)"', text, re.M).group(1)
    with zipfile.ZipFile(build.REPO / "fmus" / build.fmu_filename(spec.name, fmi)) as zf:
        root = zf.read("modelDescription.xml").decode().split("<fmiModelDescription", 1)[1].split(">", 1)[0]
    assert f'version="{annotated}"' in root


def test_the_library_parses_as_a_source_root_for_a_students_package(rumoca):
    """Every file of modelica/KaxanROV parses when the library is another package's source root
    (what `kaxan build --source` gives rumoca; a bare quote in one documentation string broke
    it while the shipped FMUs, which do not read that file, still built)."""
    student = build.REPO / "examples" / "controllers" / "modelica" / "StudentControllers" / "package.mo"
    spec = build.FmuSpec("SlidingModeDepth", "StudentControllers.SlidingModeDepth", student,
                         libraries=(build.LIBRARY,))
    flat = build.flat_model(rumoca, spec)
    assert any(name.startswith("V") for name in flat["variables"]), sorted(flat["variables"])[:10]
