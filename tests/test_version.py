"""The package says its version, and the version moves with the FMU interface.

`kaxan --version` is pyproject.toml's [project] version; `--verbose` adds each shipped FMU's FMI
version and GUID and the Modelica library version (all read back here from the files
themselves).  pyproject.toml's [tool.kaxan.fmu-interface] records the interface digest and the
version that introduced it; CHANGELOG.md has a section for every version.
"""
from __future__ import annotations

import re
import subprocess
import sys
import tomllib
import zipfile

import pytest

from conftest import REPO
from kaxan.runner.fmi.interface import describe, interface_digest, shipped_fmus

with open(REPO / "pyproject.toml", "rb") as _f:
    PYPROJECT = tomllib.load(_f)
VERSION = PYPROJECT["project"]["version"]
RECORD = PYPROJECT["tool"]["kaxan"]["fmu-interface"]


def _numbers(version: str) -> tuple[int, ...]:
    return tuple(int(part) for part in version.split("."))


def _kaxan(*argv):
    return subprocess.run([sys.executable, "-m", "kaxan.runner.cli", *argv], capture_output=True,
                          text=True, timeout=120)


def _identity(fmu):
    """(fmiVersion, guid or instantiationToken, version) from modelDescription.xml's root tag."""
    with zipfile.ZipFile(fmu) as zf:
        tag = zf.read("modelDescription.xml").decode().split("<fmiModelDescription", 1)[1].split(">", 1)[0]
    attr = dict(re.findall(r'(\w+)="([^"]*)"', tag))
    return attr["fmiVersion"], attr.get("guid") or attr["instantiationToken"], attr.get("version")


def test_kaxan_version_is_the_package_version():
    proc = _kaxan("--version")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == f"kaxan {VERSION}\n"


def test_verbose_version_names_every_shipped_fmu_and_the_library():
    proc = _kaxan("--version", "--verbose")
    assert proc.returncode == 0, proc.stderr
    library = re.search(r'annotation\(version="([^"]+)"',
                        (REPO / "modelica" / "KaxanROV" / "package.mo").read_text()).group(1)
    fmus = sorted((REPO / "fmus").glob("*.fmu"))
    assert len(fmus) >= 6
    for fmu in fmus:
        fmi, guid, version = _identity(fmu)
        line = next(ln for ln in proc.stdout.splitlines() if ln.strip().startswith(fmu.name + " "))
        assert f"FMI {fmi}" in line and guid in line and f"KaxanROV {version}" in line, line
        assert version == library
    assert f"Modelica library KaxanROV {library} " in proc.stdout
    assert f"FMU interface sha256 {interface_digest(fmus)}" in proc.stdout


def test_the_fmu_interface_is_the_one_recorded_for_this_version():
    """An interface change without a version bump fails here; so does a bump not recorded."""
    digest = interface_digest(shipped_fmus())
    if digest != RECORD["sha256"]:
        if RECORD["version"] == VERSION:
            pytest.fail(f"the FMU interface changed (sha256 {digest}, recorded {RECORD['sha256']} "
                        f"for {VERSION}) but the package version did not: raise [project] version "
                        "in pyproject.toml, record the new sha256 and that version in "
                        "[tool.kaxan.fmu-interface] and say what changed in CHANGELOG.md")
        pytest.fail(f"the FMU interface changed: record sha256 = \"{digest}\" and version = "
                    f"\"{VERSION}\" in pyproject.toml's [tool.kaxan.fmu-interface]")
    assert _numbers(RECORD["version"]) <= _numbers(VERSION)


def test_the_changelog_has_a_section_for_this_version():
    text = (REPO / "CHANGELOG.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## \[([^\]]+)\](?: - (\d{4}-\d{2}-\d{2}))?$", text, re.M)
    assert headings[0] == ("Unreleased", "")                       # Keep a Changelog
    released = [(v, date) for v, date in headings[1:]]
    assert released and all(date for _, date in released), "a released section needs its date"
    assert released[0][0] == VERSION, f"CHANGELOG.md: no section for {VERSION} below Unreleased"
    assert [_numbers(v) for v, _ in released] == sorted((_numbers(v) for v, _ in released), reverse=True)
    assert RECORD["version"] in [v for v, _ in released]


# ------------------------------------------------------------- what the digest stands for
def _variant(tmp_path, name, edit, source=REPO / "fmus" / "MassSpringDamper.fmu"):
    """A copy of ``source`` named ``name`` whose modelDescription.xml is ``edit(text)``."""
    out = tmp_path / name
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                changed = edit(data.decode())
                assert changed != data.decode(), f"{name}: the edit changed nothing"
                data = changed.encode()
            zout.writestr(info, data)
    return out


def _one(text, old, new):
    assert text.count(old) == 1, old
    return text.replace(old, new)


INTERFACE_EDITS = {
    "an output renamed": lambda t: _one(t, 'name="x" ', 'name="position" '),
    "a parameter no longer tunable": lambda t: _one(
        t, 'name="m" valueReference="2" causality="parameter" variability="tunable"',
        'name="m" valueReference="2" causality="parameter" variability="fixed"'),
    "a unit changed": lambda t: _one(t, 'unit="kg" quantity="Mass" />\n    </ScalarVariable>\n    <ScalarVariable name="c"',
                                    'unit="N" quantity="Mass" />\n    </ScalarVariable>\n    <ScalarVariable name="c"'),
    "a parameter became an input": lambda t: _one(
        t, 'name="f" valueReference="5" causality="parameter" variability="tunable" initial="exact"',
        'name="f" valueReference="5" causality="input" variability="continuous"'),
}
SAME_INTERFACE_EDITS = {
    "another GUID": lambda t: re.sub(r'guid="\{[0-9a-f-]+\}"', 'guid="{00000000-0000-0000-0000-000000000000}"', t),
    "another parameter default": lambda t: _one(t, '<Real start="1.0" min="0.000001" unit="kg"',
                                                '<Real start="2.5" min="0.000001" unit="kg"'),
    "an internal variable renamed": lambda t: _one(t, 'name="plant.F" ', 'name="plant.force" '),
    "another description": lambda t: _one(t, 'description="0 = open loop (constant force), 1 = P, ',
                                           'description="open loop 0, P 1, '),
}


@pytest.mark.parametrize("what", INTERFACE_EDITS)
def test_the_digest_moves_with_the_interface(tmp_path, what):
    original = REPO / "fmus" / "MassSpringDamper.fmu"
    edited = _variant(tmp_path, original.name, INTERFACE_EDITS[what])
    assert interface_digest([edited]) != interface_digest([original])


@pytest.mark.parametrize("what", SAME_INTERFACE_EDITS)
def test_the_digest_ignores_what_is_not_interface(tmp_path, what):
    original = REPO / "fmus" / "MassSpringDamper.fmu"
    edited = _variant(tmp_path, original.name, SAME_INTERFACE_EDITS[what])
    assert describe(edited).interface == describe(original).interface
    assert interface_digest([edited]) == interface_digest([original])


def test_a_new_fmu_is_a_new_interface(tmp_path):
    shipped = shipped_fmus()
    extra = _variant(tmp_path, "KaxanAutopilot.fmu", INTERFACE_EDITS["an output renamed"])
    assert interface_digest([*shipped, extra]) != interface_digest(shipped)
    assert interface_digest(list(reversed(shipped))) == interface_digest(shipped)   # order-free
