"""What the shipped FMUs are: for `kaxan --version --verbose` and for the rule that ties the
package's version to the FMUs' interface.

Usage::

    from kaxan.runner.fmi.interface import describe, interface_digest, shipped_fmus

    for info in map(describe, shipped_fmus()):
        print(info.line())                   # KaxanROV.fmu  FMI 2.0  guid {...}  KaxanROV 0.1.0
    interface_digest(shipped_fmus())         # sha256 hex of what importers rely on

The *interface* of an FMU is what a program that uses it depends on: its file name, FMI
version and modelIdentifier, and for each variable it exposes (every causality but ``local``
and ``independent``) the name, causality, variability, type and unit.  Parameter values,
equations, GUIDs and internal variables are not part of it: they change with a calibration
or a rewritten equation, and nothing outside the FMU may rely on them.  A change of the
interface (a new FMU, a renamed or retyped variable, another unit) changes what the package
promises, so it goes with a new package version: pyproject.toml's ``[tool.kaxan.fmu-interface]``
records the digest and the version that introduced it, and tests/test_version.py fails when
the digest moves without a version bump.

The GUID (FMI 3.0: instantiationToken) is a hash of the Modelica sources (`kaxan build`), the
model's ``version`` the Modelica library's ``version`` annotation, which `kaxan build` copies
into modelDescription.xml.
"""
from __future__ import annotations

import hashlib
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ..common.paths import FMUS
from .archive import read_model

#: the distribution name of pyproject.toml (importlib.metadata looks the version up by it)
DISTRIBUTION = "kaxan-rov-simulator"
BUILD_TOOL = "kaxan-build"           # the VendorAnnotations / Annotations tool `kaxan build` writes
HIDDEN_CAUSALITIES = ("local", "independent")


def package_version() -> str:
    """The installed package's version (pyproject.toml's [project] version)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:          # imported from a source tree that was never installed
        return "unknown (not installed: pip install -e . or the wheel)"


def shipped_fmus(folder: Path = FMUS) -> list[Path]:
    """Every FMU the package carries, sorted by file name."""
    return sorted(folder.glob("*.fmu"), key=lambda p: p.name)


@dataclass(frozen=True)
class FmuInfo:
    path: Path
    fmi_version: str
    guid: str                 # FMI 2.0 guid, FMI 3.0 instantiationToken
    model_version: str | None
    library: str | None       # the Modelica package it was built from (kaxan build), e.g. KaxanROV
    sources_sha256: str | None
    interface: tuple          # (name, causality, variability, type, unit) of the exposed variables
    model_identifier: str

    def line(self) -> str:
        token = "guid" if self.fmi_version.startswith("2") else "instantiationToken"
        built = (f"{self.library} {self.model_version or '(no version)'}" if self.library
                 else f"version {self.model_version}" if self.model_version else "no model version")
        return (f"{self.path.name:<26} FMI {self.fmi_version}  {token} {self.guid}  {built}  "
                f"{len(self.interface)} interface variables")


def _build_sources(path: Path) -> dict:
    """The ``Sources`` element `kaxan build` records (package, sha256), or {}."""
    import zipfile

    with zipfile.ZipFile(path) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    node = root.find(f"VendorAnnotations/Tool[@name='{BUILD_TOOL}']/Sources")
    if node is None:
        node = root.find(f"Annotations/Annotation[@type='{BUILD_TOOL}']/Sources")
    return dict(node.attrib) if node is not None else {}


def _unit(variable) -> str:
    """A variable's unit, its own or its declared type's ("" for none)."""
    declared = getattr(variable, "declaredType", None)
    return variable.unit or (getattr(declared, "unit", None) if declared is not None else None) or ""


def describe(path: str | Path) -> FmuInfo:
    """The identity and interface of one FMU (read with the checked reader: FMUError)."""
    path = Path(path)
    md = read_model(path)
    interface = tuple(sorted((v.name, v.causality, v.variability, v.type, _unit(v))
                             for v in md.modelVariables if v.causality not in HIDDEN_CAUSALITIES))
    sources = _build_sources(path)
    interface_of = md.coSimulation or md.modelExchange
    return FmuInfo(path=path, fmi_version=str(md.fmiVersion), guid=str(md.guid),
                   model_version=md.version, library=Path(sources["package"]).name
                   if sources.get("package") else None, sources_sha256=sources.get("sha256"),
                   interface=interface, model_identifier=interface_of.modelIdentifier)


def interface_digest(fmus) -> str:
    """sha256 over the interfaces of ``fmus`` (paths or :class:`FmuInfo`), in file-name order."""
    infos = sorted((f if isinstance(f, FmuInfo) else describe(f) for f in fmus),
                   key=lambda i: i.path.name)
    canonical = [[i.path.name, i.fmi_version, i.model_identifier, [list(v) for v in i.interface]]
                 for i in infos]
    return hashlib.sha256(json.dumps(canonical, separators=(",", ":")).encode()).hexdigest()


def version_text(verbose: bool = False) -> str:
    """`kaxan --version` (``verbose``: each shipped FMU, the Modelica library, the interface)."""
    import sys

    from ..common.paths import CHECKOUT, DATA

    lines = [f"kaxan {package_version()}"]
    if not verbose:
        return lines[0]
    where = f"checkout {CHECKOUT}" if CHECKOUT is not None else f"installed, data in {DATA}"
    lines[0] += f" ({DISTRIBUTION}; Python {sys.version.split()[0]}; {where})"
    infos = [describe(p) for p in shipped_fmus()]
    lines.append(f"FMUs ({len(infos)} in {FMUS}):")
    lines += [f"  {i.line()}" for i in infos]
    libraries = sorted({(i.library, i.model_version, i.sources_sha256) for i in infos if i.library})
    for name, version, digest in libraries:
        lines.append(f"Modelica library {name} {version or '(no version annotation)'} "
                     f"(sources sha256 {digest[:16] if digest else '?'}...)")
    lines.append(f"FMU interface sha256 {interface_digest(infos)}")
    return "\n".join(lines)
