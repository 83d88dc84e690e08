"""SSP 1.0 archives (the Modelica Association's System Structure and Parameterization): a
system of FMUs as OMSimulator, Ecos, FMPy, libcosim and most commercial tools exchange it.

Usage::

    from kaxan.runner.fmi.system import load_system
    from kaxan.runner.fmi.ssp import write_ssp
    system = load_system("systems/kaxan-tether.xml")      # or an .ssp: the same SystemStructure
    write_ssp(system, "kaxan-tether.ssp")                 # kaxan export SYSTEM --ssp OUT.ssp
    system = load_system("kaxan-tether.ssp")              # read_ssp, through load_system

**What an archive holds** (:func:`write_ssp`): ``SystemStructure.ssd`` and the FMUs under
``resources/``.  The SSD (validated against the SSP 1.0 XML schemas of the standard, which
FMPy ships in ``fmpy/ssp/schema``) has one ``<ssd:Component>`` per simulator with

* connectors: both ends of every connection, every other scalar output (so a tool that records
  connectors records the vehicle's state) and every parameter the system sets, each with its
  type and unit; an input the system leaves unconnected is *not* a connector (a tool that
  drives every input connector, as FMPy's SSP master does, would hold it at 0), so it keeps
  its start value;
* its start values as an inline ``<ssv:ParameterSet name="initialValues">`` (parameters and
  inputs by their FMU names, as libcosim and Ecos apply them);
* the step size hint of the system file (OSP's ``osp:StepSizeHint`` annotation);

the connections, the units (``<ssc:Unit>`` with the SI base units of
:mod:`~kaxan.runner.fmi.units`) and the default experiment: start and stop time, and the
communication step as OSP's ``osp:FixedStepAlgorithm baseStepSize`` annotation (SSP 1.0 has
no step size of its own; libcosim reads this one).

**Reading** (:func:`read_ssp`): the archive is opened by the rules of an FMU archive
(:func:`kaxan.runner.fmi.archive.check_archive`: no entry outside its folder, no link, no
zip bomb), the SSD parsed without entities or network and validated against the schema, then
checked against the FMUs before anything runs; every problem is one
:class:`~kaxan.runner.fmi.system.SystemStructureError` naming the archive and the element:
a component whose FMU is not in the archive, a connector or parameter the FMU does not have
(or with another causality, type or unit), a connection between connectors of different units
or to an undeclared connector, what this master cannot do (nested systems, connections to the
system's own connectors, transformations, parameter mappings).  The archive is unpacked once
per process into a private folder (removed at exit) and the system's FMUs are those copies.
"""
from __future__ import annotations

import atexit
import hashlib
import math
import re
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse

from .system import Connection, Simulator, SystemStructure, SystemStructureError, check_interfaces
from .units import BASE, BaseUnit, base_unit, same_unit

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
#: the prefixes tools expect (Ecos and libcosim look elements up by prefixed name)
NSMAP = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "osp": OSP}
OSP_ANNOTATION = "com.opensimulationplatform"
SSD_NAME = "SystemStructure.ssd"
PARAMETER_SET = "initialValues"
FMU_TYPE = "application/x-fmu-sharedlibrary"
_PREFIXES = {SSD: "ssd", SSC: "ssc", SSV: "ssv", SSM: "ssm", OSP: "osp"}
_KINDS = {"input": "input", "output": "output", "parameter": "parameter",
          "calculatedParameter": "calculatedParameter"}
_unpacked: dict[str, Path] = {}          # archive digest -> its folder (this process)


def _tag(element) -> str:
    """``ssd:Connection`` for ``{SSD}Connection`` (other namespaces as they are)."""
    ns, _, local = element.tag.rpartition("}")
    return f"{_PREFIXES.get(ns[1:], ns[1:])}:{local}" if ns else local


def _clark(text: str) -> str:
    """A schema message's ``{namespace}Name`` as ``ssd:Name``."""
    return re.sub(r"\{([^}]*)\}", lambda m: _PREFIXES.get(m.group(1), m.group(1)) + ":", text)


# ------------------------------------------------------------------------------- the schema
def _schema(name: str):
    """The SSP 1.0 XSD ``name`` (FMPy's copy of the standard's files), parsed once."""
    from importlib import resources

    from lxml import etree

    cached = _SCHEMAS.get(name)
    if cached is None:
        folder = resources.files("fmpy.ssp") / "schema"
        cached = _SCHEMAS[name] = etree.XMLSchema(etree.parse(str(folder / name)))
    return cached


_SCHEMAS: dict = {}


def schema_problems(root) -> list[str]:
    """The SSP 1.0 schema's complaints about the SSD ``root`` and each inline parameter set
    (``<ssd:ParameterValues>`` holds any element in the SSD schema: its ssv:ParameterSet is
    checked against SystemStructureParameterValues.xsd), as ``line N: message``."""
    problems = []
    for element, schema in [(root, "SystemStructureDescription.xsd")] + [
            (s, "SystemStructureParameterValues.xsd") for s in root.iter(f"{{{SSV}}}ParameterSet")]:
        xsd = _schema(schema)
        from lxml import etree

        document = etree.ElementTree(element) if element is root else etree.ElementTree(_copy(element))
        if not xsd.validate(document):
            for entry in xsd.error_log:
                line = element.sourceline if element is not root and element.sourceline else entry.line
                problems.append(f"line {line}: {_clark(entry.message)}")
    return problems


def _copy(element):
    import copy

    return copy.deepcopy(element)


# ------------------------------------------------------------------------------- writing
@dataclass
class _Variable:
    name: str
    causality: str
    type: str           # Real, Integer, Boolean, String, Enumeration
    unit: str | None


def _variables(md) -> dict[str, _Variable]:
    from .session import fmi2_type

    units = {}
    for t in getattr(md, "typeDefinitions", []) or []:
        units[t.name] = getattr(t, "unit", None)
    out = {}
    for v in md.modelVariables:
        if getattr(v, "dimensions", None):
            continue                        # FMI 3.0 arrays: not an SSP 1.0 connector
        kind = fmi2_type(v.type)
        unit = getattr(v, "unit", None) or (units.get(v.declaredType.name) if getattr(v, "declaredType", None) else None)
        out[v.name] = _Variable(v.name, v.causality, kind, unit if kind == "Real" else None)
    return out


def _unit_definitions(md) -> dict[str, BaseUnit]:
    """The FMU's own ``<UnitDefinitions>`` that carry a ``<BaseUnit>``."""
    out = {}
    for u in getattr(md, "unitDefinitions", []) or []:
        b = getattr(u, "baseUnit", None)
        if b is not None:
            out[u.name] = BaseUnit(*(int(getattr(b, k, 0) or 0) for k in BASE),
                                   factor=float(getattr(b, "factor", 1.0) or 1.0),
                                   offset=float(getattr(b, "offset", 0.0) or 0.0))
    return out


def _value_text(kind: str, value, where: str) -> str:
    if kind == "Boolean":
        if not isinstance(value, (bool, int)) or value not in (0, 1):
            raise SystemStructureError(f"{where}: {value!r} is not a Boolean")
        return "true" if value else "false"
    if kind in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, int) and not (isinstance(value, float) and value.is_integer()):
            raise SystemStructureError(f"{where}: {value!r} is not an Integer")
        return str(int(value))
    if kind == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise SystemStructureError(f"{where}: {value!r} is not a finite Real")
        return repr(float(value))
    return str(value)


def ssd_document(system: SystemStructure, sources: dict[str, str], name: str | None = None,
                 stop_time: float | None = None, generation_tool: str | None = None):
    """The SSD of ``system`` as an lxml element tree; ``sources``: simulator -> its FMU's path
    inside the archive (module docstring)."""
    from lxml import etree

    from .archive import read_model

    def el(parent, ns: str, tag: str, **attrs):
        e = etree.SubElement(parent, f"{{{ns}}}{tag}") if parent is not None else etree.Element(f"{{{ns}}}{tag}", nsmap=NSMAP)
        for k, v in attrs.items():
            if v is not None:
                e.set(k, str(v))
        return e

    name = name or system.path.stem
    root = el(None, SSD, "SystemStructureDescription", name=name, version="1.0",
              generationTool=generation_tool)
    sys_el = el(root, SSD, "System", name=name)
    elements = el(sys_el, SSD, "Elements")
    connected = {}
    for c in system.connections:
        connected[c.source] = "output"
        connected[c.target] = "input"
    units: dict[str, BaseUnit] = {}
    for sim in system.simulators:
        md = read_model(sim.source)
        variables = _variables(md)
        own_units = _unit_definitions(md)
        comp = el(elements, SSD, "Component", name=sim.name, source=sources[sim.name], type=FMU_TYPE,
                  implementation="CoSimulation")
        connectors = [v for v in variables.values()
                      if (sim.name, v.name) in connected
                      or (v.causality == "output" and v.type in ("Real", "Integer", "Boolean"))
                      or (v.causality == "parameter" and v.name in sim.initial_values)]
        if connectors:
            block = el(comp, SSD, "Connectors")
            for v in connectors:
                kind = connected.get((sim.name, v.name), _KINDS.get(v.causality, v.causality))
                con = el(block, SSD, "Connector", name=v.name, kind=kind)
                if v.type == "Enumeration":
                    el(con, SSC, "Integer")
                    continue
                el(con, SSC, v.type, unit=v.unit or None)
                if v.unit:
                    unit = own_units.get(v.unit) or base_unit(v.unit)
                    if unit is not None:
                        units.setdefault(v.unit, unit)
        if sim.initial_values:
            bindings = el(comp, SSD, "ParameterBindings")
            values = el(el(bindings, SSD, "ParameterBinding"), SSD, "ParameterValues")
            pset = el(values, SSV, "ParameterSet", version="1.0", name=PARAMETER_SET)
            params = el(pset, SSV, "Parameters")
            for var, value in sim.initial_values.items():
                v = variables.get(var)
                where = f"{system.path}: <Simulator name={sim.name!r}> <InitialValue variable={var!r}>"
                if v is None:
                    raise SystemStructureError(f"{where}: {sim.source.name} has no such variable")
                kind = "Integer" if v.type == "Enumeration" else v.type
                p = el(params, SSV, "Parameter", name=var)
                el(p, SSV, kind, value=_value_text(v.type, value, where),
                   unit=v.unit if kind == "Real" and v.unit else None)
        if sim.step_size is not None:
            ann = el(el(comp, SSD, "Annotations"), SSC, "Annotation", type=OSP_ANNOTATION)
            el(ann, OSP, "StepSizeHint", value=repr(float(sim.step_size)))
    if system.connections:
        conns = el(sys_el, SSD, "Connections")
        for c in system.connections:
            el(conns, SSD, "Connection", startElement=c.source[0], startConnector=c.source[1],
               endElement=c.target[0], endConnector=c.target[1])
    # the undeclared units of the connectors cannot be given a BaseUnit: leave their unit out
    for unit_el in root.iter(f"{{{SSC}}}Real", f"{{{SSV}}}Real"):
        if unit_el.get("unit") and unit_el.get("unit") not in units:
            del unit_el.attrib["unit"]
    if units:
        block = el(root, SSD, "Units")
        for unit_name in sorted(units):
            u = units[unit_name]
            attrs = {k: str(getattr(u, k)) for k in BASE if getattr(u, k)}
            if u.factor != 1.0:
                attrs["factor"] = repr(u.factor)
            if u.offset:
                attrs["offset"] = repr(u.offset)
            el(el(block, SSC, "Unit", name=unit_name), SSC, "BaseUnit", **attrs)
    experiment = el(root, SSD, "DefaultExperiment", startTime=repr(float(system.start_time)),
                    stopTime=repr(float(stop_time)) if stop_time is not None else None)
    ann = el(el(experiment, SSD, "Annotations"), SSC, "Annotation", type=OSP_ANNOTATION)
    el(el(ann, OSP, "Algorithm"), OSP, "FixedStepAlgorithm", baseStepSize=repr(float(system.step_size)))
    return etree.ElementTree(root)


def write_ssp(system: SystemStructure, path: str | Path, name: str | None = None,
              stop_time: float | None = None, inputs: dict | None = None) -> Path:
    """Write ``system`` as the SSP archive ``path`` (atomically; module docstring); its FMUs
    go in ``resources/``. ``stop_time``: of the default experiment (default: the first FMU's
    DefaultExperiment stopTime, if any). ``inputs``: files it must not overwrite."""
    from lxml import etree

    from ..common.outputs import atomic_output
    from .archive import read_model

    path = Path(path)
    if stop_time is None:
        experiment = getattr(read_model(system.simulators[0].source), "defaultExperiment", None)
        stop_time = getattr(experiment, "stopTime", None)
        stop_time = float(stop_time) if stop_time is not None else None
    sources, files = {}, {}                         # simulator -> entry, entry -> file
    for sim in system.simulators:
        entry = next((e for e, f in files.items() if f == sim.source), None)
        if entry is None:
            stem, n = sim.source.stem, 1
            entry = f"resources/{sim.source.name}"
            while entry in files:
                n += 1
                entry = f"resources/{stem}-{n}{sim.source.suffix}"
            files[entry] = sim.source
        sources[sim.name] = entry
    from .interface import package_version

    tree = ssd_document(system, sources, name=name, stop_time=stop_time,
                        generation_tool=f"kaxan {package_version()}")
    problems = schema_problems(tree.getroot())
    if problems:           # what we write must be valid: a bug of ours, not the user's input
        raise RuntimeError(f"the SSD written for {system.path} breaks the SSP 1.0 schema: {problems[0]}")
    data = etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    with atomic_output(path, inputs, shared=True) as tmp:
        with zipfile.ZipFile(tmp, "w") as zf:
            stamp = (1980, 1, 1, 0, 0, 0)       # reproducible bytes
            zf.writestr(zipfile.ZipInfo(SSD_NAME, stamp), data, compress_type=zipfile.ZIP_DEFLATED)
            for entry, source in files.items():
                info = zipfile.ZipInfo(entry, stamp)
                info.compress_type = zipfile.ZIP_STORED     # an FMU is a zip already
                with open(source, "rb") as src, zf.open(info, "w") as dst:
                    shutil.copyfileobj(src, dst, 1 << 20)
    return path


# ------------------------------------------------------------------------------- reading
def is_ssp(path: str | Path) -> bool:
    """True for a path that names an SSP archive (its suffix ``.ssp``)."""
    return Path(path).suffix.lower() == ".ssp"


def _unpack(path: Path) -> tuple[Path, list]:
    """The checked archive unpacked into a private folder (once per content and process)."""
    from ..common.osutil import private_tempdir
    from .archive import check_archive, unpack

    infos = check_archive(path, SystemStructureError, kind="SSP", required=SSD_NAME)
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                digest.update(chunk)
    except OSError as exc:
        raise SystemStructureError(f"{path}: cannot read: {exc.strerror or exc}") from None
    key = digest.hexdigest()
    folder = _unpacked.get(key)
    if folder is None or not folder.is_dir():
        try:
            folder = Path(private_tempdir("kaxan-ssp-"))
        except OSError as exc:
            raise SystemStructureError(f"{path}: cannot create a folder to unpack it: {exc.strerror or exc}") from None
        atexit.register(shutil.rmtree, folder, True)
        try:
            unpack(path, infos, folder, SystemStructureError)
        except OSError as exc:
            shutil.rmtree(folder, ignore_errors=True)
            raise SystemStructureError(f"{path}: cannot unpack: {exc.strerror or exc}") from None
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise
        _unpacked[key] = folder
    return folder, infos


def _parse_xml(data: bytes, where: str):
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise SystemStructureError(f"{where}: not well-formed XML: {exc}") from None


def _entry_path(path: Path, folder: Path, members: set[str], source: str | None, where: str) -> Path:
    """A file the SSD refers to (a component's ``source``, a parameter set's): relative to the
    archive's root and inside it."""
    if not source:
        raise SystemStructureError(f"{where}: no source")
    parsed = urlparse(source)
    if parsed.scheme or parsed.netloc:
        raise SystemStructureError(f"{where}: source {source!r} is not a file of the archive "
                                   "(only relative paths inside the SSP are supported)")
    rel = PurePosixPath(unquote(parsed.path))
    if rel.is_absolute() or ".." in rel.parts:
        raise SystemStructureError(f"{where}: source {source!r} points outside the SSP")
    entry = "/".join(p for p in rel.parts if p not in ("", "."))
    if entry not in members:
        raise SystemStructureError(f"{where}: source {source!r} is not in the archive")
    return folder.joinpath(*rel.parts)


def _children(element, ns: str, tag: str):
    return [c for c in element if c.tag == f"{{{ns}}}{tag}"]


def _child(element, ns: str, tag: str):
    found = _children(element, ns, tag)
    return found[0] if found else None


def _osp_annotation(element, tag: str):
    """The ``osp:<tag>`` inside element's ``com.opensimulationplatform`` annotation (or None)."""
    annotations = _child(element, SSD, "Annotations")
    if annotations is None:
        return None
    for ann in _children(annotations, SSC, "Annotation"):
        if ann.get("type") == OSP_ANNOTATION:
            for found in ann.iter(f"{{{OSP}}}{tag}"):
                return found
    return None


def _typed(element, ns: str, where: str):
    """(type, unit, typed element) of a connector's / parameter's type child."""
    for kind in ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary"):
        typed = _child(element, ns, kind)
        if typed is not None:
            return kind, typed.get("unit"), typed
    return None, None, None


def _parameter_value(kind: str, raw: str, where: str):
    if kind == "Real":
        value = float(raw)
        if not math.isfinite(value):
            raise SystemStructureError(f"{where}: {raw!r} is not a finite number")
        return value
    if kind == "Integer":
        return int(raw)
    if kind == "Boolean":
        return raw.strip() in ("true", "1")
    if kind == "String":
        return raw
    raise SystemStructureError(f"{where}: <ssv:{kind}> values are not supported")


class _Units:
    """The SSD's ``<ssd:Units>``; any other name by :func:`~kaxan.runner.fmi.units.base_unit`."""

    def __init__(self, root, where: str):
        self.defined: dict[str, BaseUnit] = {}
        block = _child(root, SSD, "Units")
        for u in _children(block, SSC, "Unit") if block is not None else []:
            b = _child(u, SSC, "BaseUnit")
            self.defined[u.get("name")] = BaseUnit(
                *(int(b.get(k, 0)) for k in BASE), factor=float(b.get("factor", 1)),
                offset=float(b.get("offset", 0)))

    def of(self, name: str | None):
        if name is None:
            return None
        return self.defined.get(name) or base_unit(name) or name

    def same(self, a: str | None, b: str | None) -> bool:
        if not a or not b:
            return True                  # a side without a unit: nothing to compare
        ua, ub = self.of(a), self.of(b)
        if isinstance(ua, str) or isinstance(ub, str):
            return a == b
        return same_unit(ua, ub)


def read_ssp(path: str | Path) -> SystemStructure:
    """The :class:`~kaxan.runner.fmi.system.SystemStructure` of the SSP archive ``path``,
    checked as the module docstring says (SystemStructureError names the element)."""
    path = Path(path)
    folder, infos = _unpack(path)
    try:
        return _read_unpacked(path, folder, infos)
    except BaseException:       # a bad archive leaves nothing behind
        _discard(folder)
        raise


def _discard(folder: Path) -> None:
    for key, f in list(_unpacked.items()):
        if f == folder:
            del _unpacked[key]
    shutil.rmtree(folder, ignore_errors=True)


def _read_unpacked(path: Path, folder: Path, infos) -> SystemStructure:
    from .archive import MAX_DESCRIPTION_BYTES, _read_entry, _zip, read_model

    members = {"/".join(p for p in i.filename.split("/") if p not in ("", ".")) for i in infos if not i.is_dir()}
    with _zip(path, SystemStructureError, "SSP") as zf:
        data = _read_entry(zf, zf.getinfo(SSD_NAME), path, MAX_DESCRIPTION_BYTES, SystemStructureError)
    where_ssd = f"{path}: {SSD_NAME}"
    root = _parse_xml(data, where_ssd)
    if root.tag != f"{{{SSD}}}SystemStructureDescription":
        raise SystemStructureError(f"{where_ssd}: the root element is <{_tag(root)}>, not "
                                   "<ssd:SystemStructureDescription> (an SSP 1.0 SSD)")
    problems = schema_problems(root)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise SystemStructureError(f"{where_ssd} {problems[0]} (the SSP 1.0 schema){more}")
    units = _Units(root, where_ssd)
    system = _child(root, SSD, "System")
    sys_where = f"{where_ssd}: <ssd:System name={system.get('name')!r}>"
    for unsupported in ("Connectors", "ParameterBindings"):
        if _child(system, SSD, unsupported) is not None:
            raise SystemStructureError(f"{sys_where}: <ssd:{unsupported}> of the system itself is not "
                                       "supported (connect and parameterise its components)")
    elements = _child(system, SSD, "Elements")
    simulators: list[Simulator] = []
    connectors: dict[str, dict[str, tuple]] = {}       # component -> connector -> (kind, type, unit)
    fmu_variables: dict[str, dict[str, _Variable]] = {}
    for element in list(elements) if elements is not None else []:
        if not isinstance(element.tag, str):
            continue                                     # a comment
        name = element.get("name")
        where = f"{where_ssd}: <{_tag(element)} name={name!r}>"
        if element.tag != f"{{{SSD}}}Component":
            raise SystemStructureError(f"{where}: not supported (a flat system of FMU components only)")
        if any(s.name == name for s in simulators):
            raise SystemStructureError(f"{where}: the name is used twice")
        if element.get("type", FMU_TYPE) != FMU_TYPE:
            raise SystemStructureError(f"{where}: type {element.get('type')!r} is not an FMU ({FMU_TYPE})")
        if element.get("implementation", "any") not in ("any", "CoSimulation"):
            raise SystemStructureError(f"{where}: implementation {element.get('implementation')!r}: only "
                                       "co-simulation FMUs are supported")
        fmu = _entry_path(path, folder, members, element.get("source"), where)
        md = read_model(fmu)
        variables = fmu_variables[name] = _variables(md)
        declared = connectors[name] = {}
        block = _child(element, SSD, "Connectors")
        for con in _children(block, SSD, "Connector") if block is not None else []:
            cname, kind = con.get("name"), con.get("kind")
            cwhere = f"{where} <ssd:Connector name={cname!r}>"
            vtype, unit, _ = _typed(con, SSC, cwhere)
            v = variables.get(cname)
            if v is None:
                raise SystemStructureError(f"{cwhere}: {fmu.name} has no variable {cname!r}")
            if kind in ("input", "output", "parameter") and v.causality != kind and not (
                    kind == "parameter" and v.causality in ("parameter", "input")):
                raise SystemStructureError(f"{cwhere}: kind {kind!r}, but {fmu.name}'s {cname} is a {v.causality}")
            if vtype is not None and vtype != v.type and not (vtype == "Integer" and v.type == "Enumeration"):
                raise SystemStructureError(f"{cwhere}: type {vtype}, but {fmu.name}'s {cname} is a {v.type}")
            if unit and v.unit and not units.same(unit, v.unit):
                raise SystemStructureError(f"{cwhere}: unit {unit!r}, but {fmu.name}'s {cname} is in {v.unit!r}")
            declared[cname] = (kind, vtype or v.type, unit or v.unit)
        values = {}
        bindings = _child(element, SSD, "ParameterBindings")
        for binding in _children(bindings, SSD, "ParameterBinding") if bindings is not None else []:
            bwhere = f"{where} <ssd:ParameterBinding>"
            if _child(binding, SSD, "ParameterMapping") is not None:
                raise SystemStructureError(f"{bwhere}: <ssd:ParameterMapping> is not supported")
            if binding.get("type", "application/x-ssp-parameter-set") != "application/x-ssp-parameter-set":
                raise SystemStructureError(f"{bwhere}: type {binding.get('type')!r} is not supported")
            inline = _child(binding, SSD, "ParameterValues")
            if inline is not None:
                sets = _children(inline, SSV, "ParameterSet")
                if len(sets) != 1:
                    raise SystemStructureError(f"{bwhere}: <ssd:ParameterValues> needs one <ssv:ParameterSet>")
                pset = sets[0]
            else:
                ssv_file = _entry_path(path, folder, members, binding.get("source"), bwhere)
                if binding.get("sourceBase", "SSD") != "SSD":
                    raise SystemStructureError(f"{bwhere}: sourceBase {binding.get('sourceBase')!r} is not supported")
                pset = _parse_xml(ssv_file.read_bytes(), f"{path}: {binding.get('source')}")
                if pset.tag != f"{{{SSV}}}ParameterSet":
                    raise SystemStructureError(f"{path}: {binding.get('source')}: the root element is "
                                               f"<{_tag(pset)}>, not <ssv:ParameterSet>")
                bad = schema_problems_of(pset, "SystemStructureParameterValues.xsd")
                if bad:
                    raise SystemStructureError(f"{path}: {binding.get('source')} {bad[0]} (the SSP 1.0 schema)")
            prefix = binding.get("prefix", "")
            params = _child(pset, SSV, "Parameters")
            for p in _children(params, SSV, "Parameter") if params is not None else []:
                pname = p.get("name")
                pwhere = f"{bwhere} <ssv:Parameter name={pname!r}>"
                if not pname.startswith(prefix):
                    raise SystemStructureError(f"{pwhere}: does not start with the binding's prefix {prefix!r}")
                var = pname[len(prefix):]
                kind, unit, typed = _typed(p, SSV, pwhere)
                v = variables.get(var)
                if v is None:
                    raise SystemStructureError(f"{pwhere}: {fmu.name} has no variable {var!r}")
                if v.causality not in ("parameter", "input") and not (v.causality == "local" and kind):
                    raise SystemStructureError(f"{pwhere}: {fmu.name}'s {var} is a {v.causality}, not a "
                                               "parameter or input")
                if kind != v.type and not (kind == "Integer" and v.type == "Enumeration"):
                    raise SystemStructureError(f"{pwhere}: a {kind} value, but {fmu.name}'s {var} is a {v.type}")
                if unit and v.unit and not units.same(unit, v.unit):
                    raise SystemStructureError(f"{pwhere}: unit {unit!r}, but {fmu.name}'s {var} is in {v.unit!r}")
                values[var] = _parameter_value(kind, typed.get("value"), pwhere)
        hint = _osp_annotation(element, "StepSizeHint")
        step = None
        if hint is not None:
            step = _positive(hint.get("value"), f"{where} <osp:StepSizeHint>")
        simulators.append(Simulator(name, fmu, step, values))
    if not simulators:
        raise SystemStructureError(f"{sys_where}: no <ssd:Component> in <ssd:Elements>")
    connections: list[Connection] = []
    block = _child(system, SSD, "Connections")
    for con in _children(block, SSD, "Connection") if block is not None else []:
        ends = [(con.get("startElement"), con.get("startConnector")), (con.get("endElement"), con.get("endConnector"))]
        cwhere = (f"{where_ssd}: <ssd:Connection {ends[0][0]}.{ends[0][1]} -> {ends[1][0]}.{ends[1][1]}>")
        for (element, connector), role in zip(ends, ("output", "input")):
            if element is None:
                raise SystemStructureError(f"{cwhere}: a connection to the system's own connectors is not supported")
            if element not in connectors:
                raise SystemStructureError(f"{cwhere}: there is no component {element!r}")
            if connector not in connectors[element]:
                v = fmu_variables[element].get(connector)
                raise SystemStructureError(
                    f"{cwhere}: {element} has no connector {connector!r}"
                    + ("" if v is not None else f" ({simulators_by(simulators, element).source.name} has no such variable)"))
            kind = connectors[element][connector][0]
            if kind != role:
                raise SystemStructureError(f"{cwhere}: {element}.{connector} is a connector of kind "
                                           f"{kind!r}, a connection goes from an output to an input")
        for transform in ("LinearTransformation", "BooleanMappingTransformation",
                          "IntegerMappingTransformation", "EnumerationMappingTransformation"):
            if _child(con, SSC, transform) is not None:
                raise SystemStructureError(f"{cwhere}: <ssc:{transform}> is not supported")
        (_, t1, u1), (_, t2, u2) = connectors[ends[0][0]][ends[0][1]], connectors[ends[1][0]][ends[1][1]]
        if t1 != t2:
            raise SystemStructureError(f"{cwhere}: connects a {t1} to a {t2}")
        if not units.same(u1, u2):
            raise SystemStructureError(f"{cwhere}: unit mismatch: {ends[0][0]}.{ends[0][1]} is in {u1!r}, "
                                       f"{ends[1][0]}.{ends[1][1]} in {u2!r}")
        connections.append(Connection(tuple(ends[0]), tuple(ends[1])))
    targets = [c.target for c in connections]
    dupes = sorted({f"{s}.{v}" for s, v in targets if targets.count((s, v)) > 1})
    if dupes:
        raise SystemStructureError(f"{where_ssd}: inputs connected twice: {', '.join(dupes)}")
    experiment = _child(root, SSD, "DefaultExperiment")
    start_time, stop_time, step_size = 0.0, None, None
    if experiment is not None:
        start_time = float(experiment.get("startTime", 0.0))
        if experiment.get("stopTime") is not None:
            stop_time = float(experiment.get("stopTime"))
        algorithm = _osp_annotation(experiment, "FixedStepAlgorithm")
        if algorithm is not None:
            step_size = _positive(algorithm.get("baseStepSize"), f"{where_ssd}: <osp:FixedStepAlgorithm baseStepSize>")
    for t, what in ((start_time, "startTime"), (stop_time, "stopTime")):
        if t is not None and not math.isfinite(t):
            raise SystemStructureError(f"{where_ssd}: <ssd:DefaultExperiment {what}> must be finite")
    if stop_time is not None and stop_time <= start_time:
        raise SystemStructureError(f"{where_ssd}: <ssd:DefaultExperiment>: stopTime {stop_time:g} is not after "
                                   f"startTime {start_time:g}")
    from .system import resolve_step

    step_size = resolve_step(path, step_size, simulators)
    check_interfaces(path, simulators, connections)
    return SystemStructure(path, start_time, step_size, simulators, connections, stop_time=stop_time)


def schema_problems_of(element, schema: str) -> list[str]:
    from lxml import etree

    xsd = _schema(schema)
    if xsd.validate(etree.ElementTree(element)):
        return []
    return [f"line {e.line}: {_clark(e.message)}" for e in xsd.error_log]


def simulators_by(simulators: list[Simulator], name: str) -> Simulator:
    return next(s for s in simulators if s.name == name)


def _positive(text, where: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise SystemStructureError(f"{where}: {text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise SystemStructureError(f"{where}: {text!r} must be a positive finite number")
    return value
