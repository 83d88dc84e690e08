"""`kaxan build`: compile modelica/ into FMI 2.0 and FMI 3.0 FMUs in fmus/.

For every model in ``fmus/manifest.toml`` and every FMI version it lists::

    rumoca compile <source> --model <model> --target fmi2|fmi3   (source FMU, C only)
    normalise  -> reproducible GUID / instantiationToken, modelIdentifier = name, units,
                  DefaultExperiment, version = the library's version annotation,
                  source hash recorded in VendorAnnotations / Annotations
    patch      -> runner/build/patches.py: logging, init-only parameters, substep budget,
                  settle cache, derivative reuse, last-stage settle, batch record,
                  API guard, FMU state (each checks its anchor in rumoca's output)
    compile    -> binaries/linux64 + win64 (FMI 2.0), x86_64-linux + x86_64-windows (3.0),
                  libm linked, exports checked (runner/build/binaries.py)
    zip        -> fmus/<name>.fmu (FMI 2.0), fmus/<name>-fmi3.fmu (FMI 3.0);
                  sorted entries, fixed timestamps

rumoca mints a random GUID and a ``Rumoca_<guid>`` modelIdentifier on every compile; replacing
both with values derived from the Modelica sources makes two builds of the same sources give
byte-identical modelDescription.xml and sources (checked by ``kaxan build --check``).
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import os
import re
import shutil
import subprocess
import tomllib
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..common.errors import EXIT_MODEL, InputError, KaxanError
from ..common.osutil import temporary_folder
from ..common.paths import GET_CHECKOUT, REPO
from . import binaries, patches

# REPO: the checkout, modelica/ and fmus/ side by side (an installed wheel has the FMUs and the
# manifest under paths.DATA, but no modelica/: main says so); tests point it elsewhere
MANIFEST = REPO / "fmus" / "manifest.toml"
RUMOCA_VERSION = "0.10.2"
TOOL_NAME = "kaxan-build"
# Fixed namespace so the GUID is a pure function of (model name, source hash).
GUID_NAMESPACE = uuid.UUID("6f6b0b59-2f7e-4d0e-9a55-4b4158414e31")
ZIP_DATE = (2020, 1, 1, 0, 0, 0)
FMI2, FMI3 = patches.FMI2, patches.FMI3
FMI_VERSIONS = (FMI2, FMI3)


class BuildError(KaxanError, RuntimeError):
    """A build step failed; the message says which and why (exit 1)."""

    exit_status = EXIT_MODEL


@dataclass(frozen=True)
class FmuSpec:
    """One exported model of the manifest."""

    name: str
    model: str
    source: Path
    fmi: tuple[str, ...] = FMI_VERSIONS
    integrator: str = patches.INTEGRATORS[0]     # "dopri5" (rumoca's) or "rkc" (patch chebyshev-steps)
    #: FMI 2.0 co-simulation interpolates its Real inputs (patch input-ramps: canInterpolateInputs)
    interpolate_inputs: bool = False
    #: libraries the source uses beyond its own package (rumoca --source-root): a student's
    #: controller extends KaxanROV.Control.Interfaces.Controller from modelica/KaxanROV
    libraries: tuple[Path, ...] = ()

    @property
    def package_dir(self) -> Path:
        return self.source.parent


def fmu_filename(name: str, fmi: str) -> str:
    """fmus/<name>.fmu is the FMI 2.0 FMU, fmus/<name>-fmi3.fmu the FMI 3.0 one."""
    return f"{name}.fmu" if fmi == FMI2 else f"{name}-fmi3.fmu"


def read_manifest(path: Path = MANIFEST) -> list[FmuSpec]:
    """Parse fmus/manifest.toml, naming the table and key of any mistake."""
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise BuildError(f"{path}: {exc}") from exc
    specs = []
    for i, table in enumerate(data.get("fmu", [])):
        for key in ("name", "model", "source"):
            if not isinstance(table.get(key), str):
                raise BuildError(f"{path}: [[fmu]] #{i + 1} needs a string '{key}'")
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", table["name"]):
            raise BuildError(f"{path}: [[fmu]] #{i + 1} name {table['name']!r} is not a C identifier")
        source = REPO / table["source"]
        if not source.is_file():
            raise BuildError(f"{path}: [[fmu]] {table['name']}: source {table['source']} does not exist")
        versions = table.get("fmi", list(FMI_VERSIONS))
        if (not isinstance(versions, list) or not versions
                or any(v not in FMI_VERSIONS for v in versions)):
            raise BuildError(f"{path}: [[fmu]] {table['name']}: fmi must be a list of "
                             f"{', '.join(repr(v) for v in FMI_VERSIONS)}")
        integrator = table.get("integrator", patches.INTEGRATORS[0])
        if integrator not in patches.INTEGRATORS:
            raise BuildError(f"{path}: [[fmu]] {table['name']}: integrator must be one of "
                             f"{', '.join(repr(v) for v in patches.INTEGRATORS)}, not {integrator!r}")
        interpolate = table.get("interpolate_inputs", False)
        if not isinstance(interpolate, bool):
            raise BuildError(f"{path}: [[fmu]] {table['name']}: interpolate_inputs must be true or false, "
                             f"not {interpolate!r}")
        specs.append(FmuSpec(table["name"], table["model"], source, tuple(versions), integrator=integrator,
                             interpolate_inputs=interpolate))
    if not specs:
        raise BuildError(f"{path}: no [[fmu]] tables")
    return specs


def find_rumoca() -> Path:
    """$RUMOCA, then ../shared/bin/rumoca beside the checkout, then PATH."""
    candidates = []
    if os.environ.get("RUMOCA"):
        candidates.append(Path(os.environ["RUMOCA"]))
    shared = REPO.parent / "shared" / "bin" / "rumoca"
    if (REPO / "modelica").is_dir():
        candidates.append(shared)
    on_path = shutil.which("rumoca")
    if on_path:
        candidates.append(Path(on_path))
    for candidate in candidates:
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    looked = f"$RUMOCA, {shared}, PATH" if (REPO / "modelica").is_dir() else "$RUMOCA, PATH"
    raise BuildError(
        f"rumoca {RUMOCA_VERSION} CLI not found (looked at {looked}). "
        "The PyPI wheel lacks FMI export: build the CLI with tools/build-rumoca "
        "(about 35 min) and put it on PATH or point $RUMOCA at it.")


def source_files(package_dir: Path) -> list[Path]:
    """The Modelica sources of a package: every .mo and package.order below it."""
    files = [p for p in package_dir.rglob("*") if p.is_file()
             and (p.suffix == ".mo" or p.name == "package.order")]
    return sorted(files, key=lambda p: p.relative_to(package_dir).as_posix())


def source_hash(package_dir: Path, libraries: tuple[Path, ...] = ()) -> str:
    """sha256 over the relative paths and contents of the package's sources (and of the
    libraries it uses: a controller built on KaxanROV changes with it)."""
    digest = hashlib.sha256()
    for folder in (package_dir, *libraries):
        base = REPO if folder.resolve().is_relative_to(REPO.resolve()) else folder.parent
        for path in source_files(folder):
            rel = path.resolve().relative_to(base.resolve()).as_posix()
            digest.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def _roots(spec: FmuSpec) -> list[str]:
    return [arg for library in spec.libraries for arg in ("--source-root", str(library))]


def _strip_ansi(text: str) -> str:
    return re.sub(r"\x1b\[[0-9;]*m", "", text)


def _summarise_rumoca_error(output: str) -> str:
    """First 'file:line:col: message' of a rumoca diagnostic, then its full text."""
    text = _strip_ansi(output)
    where = re.search(r"\[([^\[\]\s]+\.mo):(\d+):(\d+)\]", text)
    what = re.search(r"\[(E[A-Z]*\d+)\]\s*(.*)", text)
    lines = []
    if where:
        path = where.group(1)
        try:
            path = str(Path(path).resolve().relative_to(REPO))
        except ValueError:
            pass
        message = f"{what.group(1)} {what.group(2).strip()}" if what else "error"
        lines.append(f"{path}:{where.group(2)}:{where.group(3)}: {message}")
    lines.append(text.strip())
    return "\n".join(lines)


def run_rumoca(rumoca: Path, spec: FmuSpec, out_dir: Path, fmi: str = FMI2) -> Path:
    """Compile one model to an unpacked source FMU of that FMI version; return its directory."""
    command = [str(rumoca), "compile", str(spec.source), "--model", spec.model, *_roots(spec),
               "--target", "fmi2" if fmi == FMI2 else "fmi3", "--output", str(out_dir)]
    result = subprocess.run(command, capture_output=True, text=True,
                            env={**os.environ, "NO_COLOR": "1"})
    if result.returncode != 0:
        raise BuildError(f"rumoca failed on {spec.model}:\n"
                         + _summarise_rumoca_error(result.stdout + result.stderr))
    unpacked = [p for p in out_dir.iterdir() if p.is_dir()]
    if len(unpacked) != 1 or not (unpacked[0] / "modelDescription.xml").is_file():
        raise BuildError(f"rumoca wrote no unpacked FMU into {out_dir}: {sorted(os.listdir(out_dir))}")
    return unpacked[0]


def flat_model(rumoca: Path, spec: FmuSpec) -> dict:
    """rumoca's flattened model (--emit flat-json): variables with their attributes, equations."""
    import json

    with temporary_folder("kaxan-build-") as tmp:
        out = Path(tmp) / "flat.json"
        command = [str(rumoca), "compile", str(spec.source), "--model", spec.model, *_roots(spec),
                   "--emit", "flat-json", "--output", str(out)]
        result = subprocess.run(command, capture_output=True, text=True,
                                env={**os.environ, "NO_COLOR": "1"})
        if result.returncode != 0:
            raise BuildError(f"rumoca --emit flat-json failed on {spec.model}:\n"
                             + _summarise_rumoca_error(result.stdout + result.stderr))
        return json.loads(out.read_text())


def flat_variables(rumoca: Path, spec: FmuSpec) -> dict[str, dict]:
    """Variable attributes (unit, quantity, ...) from rumoca's flattened model."""
    return flat_model(rumoca, spec)["variables"]


# Modelica experiment(...) key -> FMI 2.0 DefaultExperiment attribute
_EXPERIMENT_KEYS = {"StartTime": "startTime", "StopTime": "stopTime",
                    "Tolerance": "tolerance", "Interval": "stepSize"}


def experiment_annotation(spec: FmuSpec) -> dict[str, str]:
    """The experiment(...) annotation of the exported class as DefaultExperiment attributes."""
    parts = spec.model.split(".")
    path = spec.package_dir.joinpath(*parts[1:]).with_suffix(".mo")
    if not path.is_file():
        raise BuildError(f"{spec.model}: expected its class in {path.relative_to(REPO)} "
                         "(one class per file)")
    match = re.search(r"experiment\s*\(([^)]*)\)", path.read_text())
    if not match:
        raise BuildError(f"{path.relative_to(REPO)}: {spec.model} has no experiment(...) annotation")
    values = dict(re.findall(r"(\w+)\s*=\s*([-+0-9.eE]+)", match.group(1)))
    unknown = set(values) - set(_EXPERIMENT_KEYS)
    if unknown:
        raise BuildError(f"{path.relative_to(REPO)}: unknown experiment keys {sorted(unknown)}")
    return {fmi: repr(float(values[key])) for key, fmi in _EXPERIMENT_KEYS.items() if key in values}


def library_version(spec: FmuSpec) -> str | None:
    """The ``version="..."`` of the library's top-level annotation in its package.mo (MSL
    style: ``annotation(version="0.1.0", versionDate="...", Documentation(...))``), or None;
    it becomes the FMU's modelDescription ``version`` (an optional attribute: a library without
    the annotation gives FMUs without it).  A ``version`` nested deeper (``uses(Lib(version=
    ...))``) or inside a string or comment is not it."""
    path = spec.package_dir / "package.mo"
    shown = path.relative_to(REPO) if path.is_relative_to(REPO) else path
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise BuildError(f"{shown}: {exc.strerror or exc}") from exc
    strings: list[str] = []

    def hold(match) -> str:           # strings first: a URL in the Documentation holds '//'
        strings.append(match.group(1))
        return f'"{len(strings) - 1}"'

    plain = re.sub(r'"((?:[^"\\]|\\.)*)"', hold, text)
    plain = re.sub(r"//[^\n]*|/\*.*?\*/", " ", plain, flags=re.S)
    for match in re.finditer(r"\bannotation\s*\(", plain):
        depth, start, arguments = 1, match.end(), []
        for i in range(match.end(), len(plain)):
            if plain[i] == "(":
                depth += 1
            elif plain[i] == ")":
                depth -= 1
            if depth == 1 and plain[i] == "," or depth == 0:
                arguments.append(plain[start:i])
                start = i + 1
            if depth == 0:
                break
        for argument in arguments:
            found = re.fullmatch(r'\s*version\s*=\s*"(\d+)"\s*', argument)
            if found:
                return strings[int(found.group(1))]
    return None


def _set_version(root: ET.Element, spec: FmuSpec) -> None:
    version = library_version(spec)
    if version is not None:
        root.set("version", version)
    elif "version" in root.attrib:
        del root.attrib["version"]


def normalise(fmu_dir: Path, spec: FmuSpec, digest: str, variables: dict[str, dict],
              experiment: dict[str, str]) -> None:
    """Rewrite rumoca's output in place so it is reproducible and self-describing."""
    md_path = fmu_dir / "modelDescription.xml"
    text = md_path.read_text()
    old_guid = re.search(r'guid="\{([0-9a-f-]+)\}"', text).group(1)
    old_identifier = "Rumoca_" + old_guid.replace("-", "_")
    new_guid = str(uuid.uuid5(GUID_NAMESPACE, f"{spec.name}:{digest}"))
    for path in [md_path, *sorted((fmu_dir / "sources").iterdir())]:
        content = path.read_text()
        content = content.replace(old_identifier, spec.name).replace(old_guid, new_guid)
        path.write_text(content)

    tree = ET.parse(md_path)
    root = tree.getroot()
    _drop_independent_time(root)
    root.set("modelName", spec.model)
    root.set("generationTool", f"Rumoca {RUMOCA_VERSION} + {TOOL_NAME}")
    _set_version(root, spec)
    units = set()
    for sv in root.iter("ScalarVariable"):
        real = sv.find("Real")
        name = sv.get("name")     # an array element (node_x[3]) takes its array's attributes
        info = variables.get(name) or variables.get(name.split("[", 1)[0], {})
        if real is not None and info.get("unit") and real.get("derivative") is None:
            real.set("unit", info["unit"])
            if info.get("quantity"):
                real.set("quantity", info["quantity"])
        if real is not None and real.get("unit"):
            units.add(real.get("unit"))
    _define_units(root, units)

    for old in root.findall("DefaultExperiment") + root.findall("VendorAnnotations"):
        root.remove(old)
    at = _child_index(root, ("ModelExchange", "CoSimulation", "UnitDefinitions",
                             "TypeDefinitions", "LogCategories")) + 1
    root.insert(at, ET.Element("DefaultExperiment", experiment))
    vendor = ET.Element("VendorAnnotations")
    tool = ET.SubElement(vendor, "Tool", name=TOOL_NAME)
    ET.SubElement(tool, "Sources", model=spec.model, package=spec.package_dir.relative_to(REPO).as_posix(),
                  sha256=digest, files=str(len(source_files(spec.package_dir))))
    root.insert(at + 1, vendor)
    patches.write_model_description(root, md_path)


def _define_units(root: ET.Element, units: set[str]) -> None:
    """<UnitDefinitions> holds every unit the variables use, sorted by name (both FMI versions)."""
    unit_defs = root.find("UnitDefinitions")
    if unit_defs is None:
        unit_defs = ET.Element("UnitDefinitions")
        root.insert(_child_index(root, ("ModelExchange", "CoSimulation")) + 1, unit_defs)
    known = {u.get("name") for u in unit_defs.findall("Unit")}
    for name in sorted(units - known):
        ET.SubElement(unit_defs, "Unit", name=name)
    unit_defs[:] = sorted(unit_defs, key=lambda u: u.get("name"))


def normalise_fmi3(fmu_dir: Path, spec: FmuSpec, digest: str, variables: dict[str, dict],
                   experiment: dict[str, str]) -> None:
    """The FMI 3.0 counterpart of :func:`normalise` (the independent time variable stays: FMI
    3.0 requires it; the source hash goes into a top-level Annotation)."""
    md_path = fmu_dir / "modelDescription.xml"
    text = md_path.read_text()
    old_token = re.search(r'instantiationToken="([0-9a-f-]+)"', text).group(1)
    old_identifier = "Rumoca_" + old_token.replace("-", "_")
    new_token = str(uuid.uuid5(GUID_NAMESPACE, f"{spec.name}:fmi3:{digest}"))
    sources = sorted(p for p in (fmu_dir / "sources").iterdir() if p.is_file())
    for path in [md_path, *sources]:
        content = path.read_text()
        content = content.replace(old_identifier, spec.name).replace(old_token, new_token)
        path.write_text(content)

    root = ET.parse(md_path).getroot()
    root.set("modelName", spec.model)
    root.set("generationTool", f"Rumoca {RUMOCA_VERSION} + {TOOL_NAME}")
    _set_version(root, spec)
    units = set()
    for node in root.find("ModelVariables"):
        info = variables.get(node.get("name"), {})
        if node.tag == "Float64" and info.get("unit") and node.get("derivative") is None:
            node.set("unit", info["unit"])
            if info.get("quantity"):
                node.set("quantity", info["quantity"])
        if node.get("unit"):
            units.add(node.get("unit"))
    _define_units(root, units)
    for old in root.findall("DefaultExperiment") + root.findall("Annotations"):
        root.remove(old)
    at = _child_index(root, ("ModelExchange", "CoSimulation", "UnitDefinitions",
                             "TypeDefinitions", "LogCategories")) + 1
    root.insert(at, ET.Element("DefaultExperiment", experiment))
    annotations = ET.SubElement(root, "Annotations")
    annotation = ET.SubElement(annotations, "Annotation", type=TOOL_NAME)
    ET.SubElement(annotation, "Sources", model=spec.model,
                  package=spec.package_dir.relative_to(REPO).as_posix(), sha256=digest,
                  files=str(len(source_files(spec.package_dir))))
    patches.write_model_description(root, md_path)


def _drop_independent_time(root: ET.Element) -> None:
    """Remove the explicit 'independent' time variable and renumber ModelStructure.

    FMI 2.0 (§2.2.7) lets time be implicit. rumoca lists it, and the FMI Library inside
    libcosim wrongly demands a start value for it, printing an error on every load.
    """
    variables = root.find("ModelVariables")
    for position, sv in enumerate(list(variables), start=1):
        if sv.get("causality") == "independent":
            variables.remove(sv)
            break
    else:
        return

    def shift(index: str) -> str:
        return str(int(index) - 1) if int(index) > position else index

    for unknown in root.iter("Unknown"):
        if int(unknown.get("index")) == position:
            raise BuildError("ModelStructure refers to the independent variable")
        unknown.set("index", shift(unknown.get("index")))
        if unknown.get("dependencies"):
            unknown.set("dependencies", " ".join(shift(i) for i in unknown.get("dependencies").split()))
    for real in root.iter("Real"):
        # derivative="N" also counts ScalarVariables from 1
        if real.get("derivative"):
            real.set("derivative", shift(real.get("derivative")))


def _child_index(root: ET.Element, tags: tuple[str, ...]) -> int:
    """Index of the last child whose tag is in tags (-1 if none)."""
    index = -1
    for i, child in enumerate(root):
        if child.tag in tags:
            index = i
    return index


def model_identifier(fmu_dir: Path) -> str:
    """The modelIdentifier of an unpacked FMU (its binaries' base name)."""
    root = ET.parse(fmu_dir / "modelDescription.xml").getroot()
    for interface in ("CoSimulation", "ModelExchange"):
        node = root.find(interface)
        if node is not None:
            return node.get("modelIdentifier")
    raise BuildError(f"{fmu_dir}: modelDescription.xml has no interface")


def build_binary(fmu_dir: Path, platforms: tuple[str, ...] = binaries.DEFAULT_PLATFORMS) -> list[Path]:
    """Compile the FMU's platform binaries from its own sources (runner/build/binaries.py)."""
    fmi = ET.parse(fmu_dir / "modelDescription.xml").getroot().get("fmiVersion")
    try:
        return binaries.build_binaries(fmu_dir, model_identifier(fmu_dir), FMI2 if fmi == FMI2 else FMI3,
                                       platforms)
    except binaries.BinaryError as exc:
        raise BuildError(str(exc)) from exc


def write_fmu(fmu_dir: Path, target: Path) -> None:
    """Zip the FMU folder with sorted entries and fixed timestamps."""
    tmp = target.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(p for p in fmu_dir.rglob("*") if p.is_file()):
            info = zipfile.ZipInfo(path.relative_to(fmu_dir).as_posix(), ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, path.read_bytes())
    tmp.replace(target)


def compile_sources(spec: FmuSpec, work: Path, rumoca: Path | None = None, fmi: str = FMI2,
                    flat: dict | None = None, skip_patches=()) -> Path:
    """rumoca + normalisation + patches (but ``skip_patches``): the reproducible unpacked
    source FMU under work/."""
    rumoca = rumoca or find_rumoca()
    digest = source_hash(spec.package_dir, spec.libraries)
    flat = flat if flat is not None else flat_model(rumoca, spec)
    fmu_dir = run_rumoca(rumoca, spec, work / f"rumoca-fmi{fmi[0]}", fmi)
    (normalise if fmi == FMI2 else normalise_fmi3)(fmu_dir, spec, digest, flat["variables"],
                                                    experiment_annotation(spec))
    try:
        patches.apply_patches(fmu_dir, fmi, flat, skip_patches, integrator=spec.integrator,
                              interpolate_inputs=spec.interpolate_inputs)
    except patches.PatchError as exc:
        raise BuildError(f"{spec.name} (FMI {fmi}): {exc}") from exc
    final = work / f"{spec.name}-fmi{fmi[0]}"
    fmu_dir.rename(final)
    return final


def build(spec: FmuSpec, out_dir: Path, rumoca: Path | None = None, fmi: str = FMI2,
          platforms: tuple[str, ...] = binaries.DEFAULT_PLATFORMS, flat: dict | None = None,
          skip_patches=()) -> Path:
    """Build fmus/<name>.fmu (FMI 2.0) or fmus/<name>-fmi3.fmu (sources + binaries);
    ``skip_patches``: names of runner/build/patches.py patches to leave out (a reference build)."""
    with temporary_folder("kaxan-build-") as tmp:
        fmu_dir = compile_sources(spec, Path(tmp), rumoca, fmi, flat, skip_patches)
        build_binary(fmu_dir, platforms)
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / fmu_filename(spec.name, fmi)
        write_fmu(fmu_dir, target)
        return target


def build_reference(name: str, out_dir: Path, rumoca: Path | None = None, rewrite=None,
                    skip_patches=None, fmi: str = FMI2) -> Path:
    """A linux64 FMU of the manifest entry ``name`` built from the same Modelica sources for
    comparisons (kaxan bench, tests): by default without any post-processing patch (rumoca's
    code as it is); ``rewrite(package_dir)`` may first edit a copy of the sources (e.g. an
    equation in its earlier form)."""
    global REPO
    specs = {s.name: s for s in read_manifest()}
    if name not in specs:
        raise BuildError(f"{name} is not in {MANIFEST.relative_to(REPO)}")
    spec = specs[name]
    skip = tuple(patches.patch_names()) if skip_patches is None else tuple(skip_patches)
    if rewrite is None:
        return build(spec, out_dir, rumoca, fmi, ("linux64",), skip_patches=skip)
    with temporary_folder("kaxan-build-ref-") as tmp:
        root = Path(tmp)
        package = root / spec.package_dir.relative_to(REPO)
        shutil.copytree(spec.package_dir, package)
        rewrite(package)
        copy = dataclasses.replace(spec, source=package / spec.source.name)
        saved, REPO = REPO, root          # source hashes and paths are relative to the repository
        try:
            return build(copy, out_dir, rumoca, fmi, ("linux64",), skip_patches=skip)
        finally:
            REPO = saved


def recorded_hash(fmu: Path) -> str | None:
    """The modelica/ source hash an FMU was built from (None if not recorded)."""
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    node = root.find(f"VendorAnnotations/Tool[@name='{TOOL_NAME}']/Sources")
    if node is None:
        node = root.find(f"Annotations/Annotation[@type='{TOOL_NAME}']/Sources")
    return None if node is None else node.get("sha256")


def check(spec: FmuSpec, fmu_dir: Path, rumoca: Path | None,
          platforms: tuple[str, ...] = binaries.DEFAULT_PLATFORMS) -> list[str]:
    """Problems of the committed FMUs of one manifest entry (every FMI version it lists)."""
    flat = flat_model(rumoca, spec) if rumoca is not None else None
    return [p for fmi in spec.fmi for p in check_one(spec, fmu_dir, rumoca, fmi, platforms, flat)]


def check_one(spec: FmuSpec, fmu_dir: Path, rumoca: Path | None, fmi: str = FMI2,
              platforms: tuple[str, ...] = binaries.DEFAULT_PLATFORMS,
              flat: dict | None = None) -> list[str]:
    """Problems of one committed FMU: missing binaries, stale source hash; with rumoca, any
    byte of modelDescription.xml or sources/ that differs from a fresh build."""
    fmu = fmu_dir / fmu_filename(spec.name, fmi)
    if not fmu.is_file():
        shown = fmu.relative_to(REPO) if fmu.is_relative_to(REPO) else fmu
        return [f"{shown} is missing: run `kaxan build`"]
    problems = []
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
    for name in platforms:
        platform = binaries.PLATFORMS[name]
        binary = f"binaries/{platform.folder(fmi)}/{spec.name}{platform.suffix}"
        if binary not in names:
            problems.append(f"{fmu.name} has no {binary}: run `kaxan build`")
    current = source_hash(spec.package_dir)
    if recorded_hash(fmu) != current:
        problems.append(f"{fmu.name} was built from other sources than the current "
                        f"{spec.package_dir.relative_to(REPO)} (recorded {recorded_hash(fmu)}, "
                        f"now {current}): run `kaxan build`")
    if rumoca is not None:
        with temporary_folder("kaxan-build-") as tmp:
            fresh = compile_sources(spec, Path(tmp), rumoca, fmi, flat)
            with zipfile.ZipFile(fmu) as zf:
                committed = {n: zf.read(n) for n in zf.namelist()
                             if n == "modelDescription.xml" or n.startswith("sources/")}
            rebuilt = {p.relative_to(fresh).as_posix(): p.read_bytes()
                       for p in fresh.rglob("*") if p.is_file()}
            for name in sorted(set(committed) | set(rebuilt)):
                if committed.get(name) != rebuilt.get(name):
                    problems.append(f"{fmu.name}: {name} differs from a fresh rebuild")
    return problems


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("names", nargs="*", help="FMU names from fmus/manifest.toml (default: all)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default fmus/; with --source the current folder)")
    parser.add_argument("--source", type=Path, metavar="PACKAGE.mo",
                        help="build your own model instead of the manifest's: a package.mo (or .mo file) "
                             "whose classes may use the KaxanROV library, e.g. a controller extending "
                             "KaxanROV.Control.Interfaces.Controller (README \"Controllers\")")
    parser.add_argument("--model", metavar="CLASS", help="with --source: the class to export, e.g. MyControllers.Depth")
    parser.add_argument("--name", help="with --source: the FMU's name (default: the class's last name)")
    parser.add_argument("--check", action="store_true",
                        help="build nothing; report FMUs that are stale or differ from a rebuild")
    parser.add_argument("--no-rumoca", action="store_true",
                        help="with --check: only compare source hashes (no compiler needed)")
    parser.add_argument("--fmi", choices=FMI_VERSIONS, action="append",
                        help="build only this FMI version (repeatable; default: the manifest's)")
    parser.add_argument("--no-patches", action="store_true",
                        help="apply none of the post-processing patches (runner/build/PATCHES.md): "
                             "rumoca's code as it is, for comparisons; use with --out")
    parser.add_argument("--skip-patch", action="append", default=[], metavar="NAME",
                        choices=patches.patch_names(),
                        help="leave out this patch (repeatable), e.g. --skip-patch settle-cache")
    parser.add_argument("--platforms", default=",".join(binaries.DEFAULT_PLATFORMS),
                        help="comma-separated binary platforms (default "
                             f"{','.join(binaries.DEFAULT_PLATFORMS)}; win64 needs mingw-w64)")


LIBRARY = REPO / "modelica" / "KaxanROV"


def _build_own(args) -> int:
    """``kaxan build --source FILE --model CLASS``: one FMU of the user's own model, built as the
    shipped ones are (normalised, patched, linux64 and win64 binaries), with the KaxanROV library
    on rumoca's source path."""
    if args.source is None or args.model is None:
        raise InputError("--source and --model go together (the .mo file and the class to export)")
    if args.names or args.check:
        raise InputError("--source builds one model of yours: no manifest names, no --check")
    source = args.source.resolve()
    if not source.is_file() or source.suffix != ".mo":
        raise InputError(f"--source {args.source}: no such Modelica file (.mo)")
    if not re.fullmatch(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*", args.model):
        raise InputError(f"--model {args.model!r}: not a Modelica class name (Package.Model)")
    name = args.name or args.model.rsplit(".", 1)[-1]
    if not re.fullmatch(r"[A-Za-z_]\w*", name):
        raise InputError(f"--name {name!r}: an FMU name is letters, digits and _ (it is its modelIdentifier)")
    spec = FmuSpec(name, args.model, source, tuple(args.fmi or FMI_VERSIONS), libraries=(LIBRARY,))
    out = Path(args.out or ".").resolve()
    platforms = tuple(p for p in args.platforms.split(",") if p)
    unknown = set(platforms) - set(binaries.PLATFORMS)
    if unknown:
        raise InputError(f"--platforms: unknown platform(s) {', '.join(sorted(unknown))} "
                         f"(known: {', '.join(binaries.PLATFORMS)})")
    rumoca = find_rumoca()
    flat = flat_model(rumoca, spec)
    for fmi in spec.fmi:
        print(f"[{name}] rumoca compile {spec.model} (FMI {fmi}) ...", flush=True)
        target = build(spec, out, rumoca, fmi, platforms, flat)
        print(f"[{name}] wrote {target}", flush=True)
    return 0


def missing_sources() -> str | None:
    """None in a checkout; else one line saying what `kaxan build` lacks here and how to get it
    (an installed package carries the built FMUs, not the Modelica sources)."""
    if (REPO / "modelica").is_dir():
        return None
    try:
        rumoca = f"rumoca {RUMOCA_VERSION} is at {find_rumoca()}"
    except BuildError:
        rumoca = f"rumoca {RUMOCA_VERSION} is not found either ($RUMOCA, PATH; the repository's tools/build-rumoca builds it)"
    return (f"needs the Modelica sources (modelica/ beside fmus/, fmus/manifest.toml's sources), and "
            f"this package is installed without them ({REPO} has the built FMUs only); {rumoca}. "
            f"To rebuild the FMUs: {GET_CHECKOUT}, then `make fmus`")


def main(args: argparse.Namespace) -> int:
    """Errors are one line "kaxan build: ..." (common.command): bad input 2, a failed build 1."""
    missing = missing_sources()
    if missing is not None:
        raise InputError(missing)
    if args.source is not None or args.model is not None:
        return _build_own(args)
    if args.out is None:
        args.out = REPO / "fmus"
    specs = read_manifest()
    unknown = set(args.names) - {s.name for s in specs}
    if unknown:        # bad input (exit 2), not a failed build
        raise InputError(f"not in {MANIFEST.relative_to(REPO)}: {', '.join(sorted(unknown))}")
    args.out = Path(args.out).resolve()
    specs = [s for s in specs if not args.names or s.name in args.names]
    platforms = tuple(p for p in args.platforms.split(",") if p)
    unknown = set(platforms) - set(binaries.PLATFORMS)
    if unknown:
        raise InputError(f"--platforms: unknown platform(s) {', '.join(sorted(unknown))} "
                         f"(known: {', '.join(binaries.PLATFORMS)})")
    versions = {s.name: [v for v in s.fmi if not args.fmi or v in args.fmi] for s in specs}
    skip = tuple(patches.patch_names()) if args.no_patches else tuple(args.skip_patch)
    if skip and (args.check or args.out == (REPO / "fmus").resolve()):
        raise InputError("--no-patches / --skip-patch build reference FMUs: give --out "
                         "(fmus/ holds the patched ones) and no --check")
    if args.check:
        rumoca = None if args.no_rumoca else find_rumoca()
        problems, checked = [], 0
        for spec in specs:
            flat = flat_model(rumoca, spec) if rumoca is not None else None
            for fmi in versions[spec.name]:
                checked += 1
                problems += check_one(spec, args.out, rumoca, fmi, platforms, flat)
        for p in problems:
            print(p)
        print(f"{checked} FMU(s) checked, {len(problems)} problem(s)")
        return min(len(problems), 255)   # an exit status wraps at 256
    rumoca = find_rumoca()
    for spec in specs:
        flat = flat_model(rumoca, spec)
        for fmi in versions[spec.name]:
            print(f"[{spec.name}] rumoca compile {spec.model} (FMI {fmi}) ...", flush=True)
            target = build(spec, args.out, rumoca, fmi, platforms, flat, skip)
            print(f"[{spec.name}] wrote {target}", flush=True)
    return 0
