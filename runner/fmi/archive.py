"""The one way an FMU file is opened: the archive, its model description and its binary are
checked before any tool (fmpy, libcosim, a compiler) unpacks or loads it.

Usage::

    from kaxan.runner.fmi.archive import FMUError, check_fmu, extract, read_model

    md = read_model("fmus/KaxanROV.fmu")            # archive + modelDescription, checked
    md = check_fmu("other.fmu")                      # ... and this platform's binary (probed)
    unzipdir = extract("other.fmu")                  # checked entries only, binary probed

Every problem raises :class:`FMUError` (an input error: exit 2) whose message starts with the
file name, e.g. ``bad.fmu: unsafe archive entry '../../etc/x' (a path outside the FMU)``.

What is checked, and why:

* the file: a regular file (not a directory, ``/dev/zero``, a FIFO), a zip archive;
* every entry *before anything is unpacked* (libcosim unpacks with its own unzip, which
  writes ``../`` and absolute entries outside its folder): no absolute path, drive letter,
  ``..`` component, backslash, NUL or control character, symbolic link, encrypted or
  duplicated entry; at most :data:`MAX_ENTRIES` entries and :data:`MAX_UNPACKED_BYTES` in
  all (a zip bomb is refused from its directory, and extraction stops at the limit even
  when the directory lies);
* ``modelDescription.xml``: well-formed XML of at most :data:`MAX_DESCRIPTION_BYTES`, read by
  fmpy, and consistent: every ModelStructure ``index``/``dependencies`` and every
  ``derivative`` refers to an existing variable, unique variable names, start/min/max values
  that parse as their type, min <= max, a DefaultExperiment with finite times and a step
  and tolerance > 0, a modelIdentifier that is a plain file name;
* the binary of this platform (``binaries/linux64/<modelIdentifier>.so``): a complete ELF
  shared object for this machine (every segment and section inside the file: a truncated
  binary would crash the importer with SIGBUS when its missing pages are touched), then
  loaded in a *child process* (``dlopen`` + the FMI version functions), so a binary that
  crashes or hangs on loading is a message here, not the death of the command.  The probe
  runs once per binary content and process.
"""
from __future__ import annotations

import hashlib
import io
import json
import math
import os
import platform
import re
import shutil
import signal
import stat
import subprocess
import sys
import zipfile
from pathlib import Path, PurePosixPath

from ..common.config import regular_file
from ..common.errors import InputError
from ..common.osutil import private_tempdir, temporary_folder

MAX_ENTRIES = 100_000
MAX_UNPACKED_BYTES = 2 * 1024 ** 3          # 2 GiB: far above any real FMU
MAX_DESCRIPTION_BYTES = 64 * 1024 ** 2
PROBE_TIMEOUT = 60.0                        # s for dlopen + the version calls in the child
DESCRIPTION = "modelDescription.xml"

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
_IDENTIFIER = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*")
_MACHINES = {"x86_64": "EM_X86_64", "amd64": "EM_X86_64", "aarch64": "EM_AARCH64",
             "arm64": "EM_AARCH64", "i686": "EM_386", "i386": "EM_386"}
_FUNCTIONS = {
    "2.0": ("fmi2GetVersion", "fmi2GetTypesPlatform", "fmi2Instantiate", "fmi2FreeInstance",
            "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
            "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2SetReal", "fmi2DoStep"),
    "3": ("fmi3GetVersion", "fmi3FreeInstance", "fmi3EnterInitializationMode",
          "fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset"),
}
_probed: dict[str, str | None] = {}         # binary sha256 -> problem (None: it loads)


class FMUError(InputError, ValueError):
    """An FMU file that cannot be used; the message starts with the file name."""


# ---------------------------------------------------------------------------------- archive
def _zip(path, error: type[Exception] = None, kind: str = "FMU") -> zipfile.ZipFile:
    error = error or FMUError
    regular_file(path, error, missing=f"no such {kind} file", what=f"{kind} file")
    try:
        return zipfile.ZipFile(path)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError, OverflowError) as exc:
        raise error(f"{path}: not an {kind}: not a zip archive ({exc})") from None
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None


def _entry_problem(info: zipfile.ZipInfo, kind: str = "FMU") -> str | None:
    name = info.filename
    if not name:
        return "an entry without a name"
    if _CONTROL.search(name):
        return f"unsafe archive entry {name!r} (control character in the name)"
    if name.startswith("/") or re.match(r"^[A-Za-z]:", name):
        return f"unsafe archive entry {name!r} (an absolute path)"
    if "\\" in name:
        return f"unsafe archive entry {name!r} (a backslash; FMI paths use '/')"
    if ".." in name.split("/"):
        return f"unsafe archive entry {name!r} (a path outside the {kind})"
    if stat.S_ISLNK(info.external_attr >> 16):
        return f"unsafe archive entry {name!r} (a symbolic link)"
    if info.flag_bits & 0x1:
        return f"archive entry {name!r} is encrypted"
    return None


def check_archive(path, error: type[Exception] = None, kind: str = "FMU",
                  required: str = DESCRIPTION) -> list[zipfile.ZipInfo]:
    """The entries of the archive at ``path`` (an FMU, or an SSP with ``kind="SSP"`` and its
    own ``error`` and ``required`` top-level entry) after the checks of the module docstring."""
    error = error or FMUError
    with _zip(path, error, kind) as zf:
        infos = zf.infolist()
    if len(infos) > MAX_ENTRIES:
        raise error(f"{path}: {len(infos)} archive entries, more than {MAX_ENTRIES}: not an {kind}")
    seen, total = set(), 0
    for info in infos:
        problem = _entry_problem(info, kind)
        if problem:
            raise error(f"{path}: {problem}")
        key = "/".join(p for p in info.filename.split("/") if p not in ("", "."))
        if key in seen:
            raise error(f"{path}: archive entry {info.filename!r} appears twice")
        seen.add(key)
        total += info.file_size
    if total > MAX_UNPACKED_BYTES:
        raise error(f"{path}: unpacks to {total / 1024 ** 3:.1f} GiB, more than "
                    f"{MAX_UNPACKED_BYTES / 1024 ** 3:.0f} GiB (a zip bomb?)")
    md = next((i for i in infos if i.filename == required), None)
    if md is None:
        raise error(f"{path}: not an {kind}: no {required} at the top of the archive")
    if md.file_size > MAX_DESCRIPTION_BYTES:
        raise error(f"{path}: {required} is {md.file_size / 1024 ** 2:.0f} MiB, more than "
                    f"{MAX_DESCRIPTION_BYTES // 1024 ** 2} MiB")
    return infos


def unpack(path, infos: list[zipfile.ZipInfo], dest: Path, error: type[Exception] = None) -> None:
    """Copy the checked entries ``infos`` of the archive ``path`` into the folder ``dest``, one
    by one and at most their stated size (and :data:`MAX_UNPACKED_BYTES` in all)."""
    error = error or FMUError
    budget = MAX_UNPACKED_BYTES
    with _zip(path, error) as zf:
        for info in infos:
            target = dest.joinpath(*PurePosixPath(info.filename).parts)
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            budget -= _copy_entry(zf, info, path, target, min(info.file_size, budget), error)


def _copy_entry(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path, target: Path, limit: int,
                error: type[Exception] = None) -> int:
    """Stream one entry into the file ``target``, at most ``limit`` bytes; the bytes written."""
    error = error or FMUError
    done = 0
    try:
        with zf.open(info) as src, open(target, "wb") as dst:
            while True:
                chunk = src.read(min(1 << 20, limit + 1 - done))
                if not chunk:
                    break
                done += len(chunk)
                if done > limit:
                    raise error(f"{path}: archive entry {info.filename} is larger than its "
                                   "directory says (or than the unpack limit)")
                dst.write(chunk)
    except error:
        raise
    except OSError as exc:
        if exc.filename is not None or isinstance(exc, PermissionError):   # writing the target
            raise
        raise error(f"{path}: archive entry {info.filename} is damaged ({exc})") from None
    except Exception as exc:  # CRC error, truncated data, zlib.error, unknown compression ...
        raise error(f"{path}: archive entry {info.filename} is damaged ({exc})") from None
    return done


def _read_entry(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path, limit: int,
                error: type[Exception] = None) -> bytes:
    error = error or FMUError
    try:
        with zf.open(info) as f:
            data = f.read(limit + 1)
    except (zipfile.BadZipFile, EOFError, OSError, RuntimeError, NotImplementedError,
            ValueError) as exc:       # CRC error, truncated data, unknown compression ...
        raise error(f"{path}: archive entry {info.filename} is damaged ({exc})") from None
    except Exception as exc:  # zlib.error and the like: a damaged stream
        raise error(f"{path}: archive entry {info.filename} is damaged ({exc})") from None
    if len(data) > limit:
        raise error(f"{path}: archive entry {info.filename} is larger than its directory says")
    return data


# ---------------------------------------------------------------------------- model description
def _first(exc: BaseException) -> str:
    problems = getattr(exc, "problems", None)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        return str(problems[0]).strip().splitlines()[0] + more
    text = str(exc).strip()
    return (text.splitlines()[0] if text else type(exc).__name__)


def _check_indices(root, path) -> None:
    """FMI 2.0 refers to variables by 1-based index: every index must exist."""
    variables = root.find("ModelVariables")
    n = 0 if variables is None else len(variables.findall("ScalarVariable"))

    def bad(text: str, where: str) -> None:
        try:
            i = int(text)
        except (TypeError, ValueError):
            raise FMUError(f"{path}: {DESCRIPTION} is inconsistent: {where} {text!r} is not a "
                           "variable index") from None
        if not 1 <= i <= n:
            raise FMUError(f"{path}: {DESCRIPTION} is inconsistent: {where} {i} refers to no "
                           f"variable (there are {n} ScalarVariables)")

    if variables is not None:
        for k, sv in enumerate(variables.findall("ScalarVariable"), start=1):
            for child in sv:
                if child.get("derivative") is not None:
                    bad(child.get("derivative"), f"variable {k} ({sv.get('name')}) derivative")
    structure = root.find("ModelStructure")
    if structure is not None:
        for unknown in structure.iter("Unknown"):
            bad(unknown.get("index"), f"<ModelStructure> Unknown index")
            for dep in (unknown.get("dependencies") or "").split():
                bad(dep, f"<ModelStructure> dependency of index {unknown.get('index')}:")


def _finite(text, what: str, path, positive: bool = False) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise FMUError(f"{path}: {DESCRIPTION}: {what} = {text!r} is not a number") from None
    if not math.isfinite(value) or (positive and value <= 0):
        raise FMUError(f"{path}: {DESCRIPTION}: {what} = {text!r} must be "
                       + ("a finite number > 0" if positive else "finite"))
    return value


def check_model(md, path) -> None:
    """The consistency checks fmpy does not make (see module docstring); FMUError if one fails."""
    for kind in ("coSimulation", "modelExchange", "scheduledExecution"):
        interface = getattr(md, kind, None)
        if interface is None:
            continue
        ident = interface.modelIdentifier or ""
        if not _IDENTIFIER.fullmatch(ident) or ".." in ident:
            raise FMUError(f"{path}: {DESCRIPTION}: modelIdentifier {ident!r} is not a plain "
                           "file name (it names the binary to load)")
    ex = md.defaultExperiment
    if ex is not None:
        start = _finite(ex.startTime, "DefaultExperiment startTime", path) \
            if ex.startTime is not None else 0.0
        if ex.stopTime is not None:
            stop = _finite(ex.stopTime, "DefaultExperiment stopTime", path)
            if stop <= start:
                raise FMUError(f"{path}: {DESCRIPTION}: DefaultExperiment stopTime {ex.stopTime} "
                               f"is not after startTime {start:g}")
        if ex.stepSize is not None:
            _finite(ex.stepSize, "DefaultExperiment stepSize", path, positive=True)
        if ex.tolerance is not None:
            _finite(ex.tolerance, "DefaultExperiment tolerance", path, positive=True)
    names = set()
    for v in md.modelVariables:
        if v.name in names:
            raise FMUError(f"{path}: {DESCRIPTION} is inconsistent: two variables named {v.name!r}")
        names.add(v.name)
        where = f"variable {v.name}"
        numeric = v.type in ("Real", "Float64", "Float32") or v.type.startswith(("Int", "UInt")) \
            or v.type == "Enumeration"
        if numeric:
            bounds = {}
            for attr in ("start", "min", "max", "nominal"):
                text = getattr(v, attr, None)
                if text is None or (attr == "start" and not isinstance(text, str)):
                    continue
                for item in str(text).split():        # FMI 3 arrays: space-separated
                    try:
                        value = float(item)
                    except ValueError:
                        raise FMUError(f"{path}: {DESCRIPTION}: {where}: {attr} = {item!r} is "
                                       f"not a number") from None
                    if math.isnan(value):
                        raise FMUError(f"{path}: {DESCRIPTION}: {where}: {attr} is NaN")
                    bounds.setdefault(attr, value)
            if "min" in bounds and "max" in bounds and bounds["min"] > bounds["max"]:
                raise FMUError(f"{path}: {DESCRIPTION}: {where}: min {v.min} > max {v.max}")
        elif v.type == "Boolean" and isinstance(v.start, str) and v.start.strip() not in (
                "true", "false", "1", "0"):
            raise FMUError(f"{path}: {DESCRIPTION}: {where}: start = {v.start!r} is not a Boolean")


def read_model(path, validate: bool = True):
    """The checked fmpy ModelDescription of the FMU at ``path`` (see module docstring)."""
    from fmpy import read_model_description
    from lxml import etree

    infos = check_archive(path)
    with _zip(path) as zf:
        info = next(i for i in infos if i.filename == DESCRIPTION)
        data = _read_entry(zf, info, path, MAX_DESCRIPTION_BYTES)
    try:
        root = etree.fromstring(data, etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as exc:
        raise FMUError(f"{path}: {DESCRIPTION} is not well-formed XML: {exc}") from None
    except ValueError as exc:
        raise FMUError(f"{path}: {DESCRIPTION} is not usable XML: {exc}") from None
    if root.tag != "fmiModelDescription":
        raise FMUError(f"{path}: {DESCRIPTION}: the root element is <{root.tag}>, not "
                       "<fmiModelDescription>")
    version = root.get("fmiVersion")
    if version not in ("1.0", "2.0") and not str(version).startswith("3."):
        raise FMUError(f"{path}: {DESCRIPTION}: fmiVersion {version!r} is not an FMI version "
                       "this simulator reads (2.0)")
    if version == "2.0":
        _check_indices(root, path)
    try:
        md = read_model_description(io.BytesIO(_one_entry_zip(data)), validate=validate)
    except Exception as exc:  # fmpy raises plain Exception, ValidationError, lxml's errors ...
        raise FMUError(f"{path}: {DESCRIPTION} is not a valid FMI model description: "
                       f"{_first(exc)}") from None
    check_model(md, path)
    return md


def _one_entry_zip(data: bytes) -> bytes:
    """An in-memory zip of just the (already read) model description, for fmpy's reader:
    fmpy reads no other part of the archive, so nothing of it is read twice."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        zf.writestr(DESCRIPTION, data)
    return buf.getvalue()


# ------------------------------------------------------------------------------------ binary
def binary_name(md) -> str | None:
    """The archive path of this platform's binary, or None (no co-simulation interface)."""
    import fmpy

    interface = md.coSimulation or md.modelExchange
    if interface is None:
        return None
    folder = fmpy.platform_tuple if str(md.fmiVersion).startswith("3") else fmpy.platform
    return f"binaries/{folder}/{interface.modelIdentifier}{fmpy.sharedLibraryExtension}"


def _check_elf(binary: Path, where: str) -> None:
    """A complete ELF shared object for this machine, or FMUError."""
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile

    with open(binary, "rb") as f:
        if f.read(4) != b"\x7fELF":
            raise FMUError(f"{where}: not an ELF shared library (the binary is damaged or for "
                           "another system)")
        size = f.seek(0, os.SEEK_END)
        f.seek(0)
        _check_elf_file(ELFFile, ELFError, f, size, where)


def _check_elf_file(ELFFile, ELFError, f, size: int, where: str) -> None:
    try:
        elf = ELFFile(f)
        if elf["e_type"] != "ET_DYN":
            raise FMUError(f"{where}: not a shared library (ELF type {elf['e_type']})")
        want = _MACHINES.get(platform.machine().lower())
        if want is not None and elf["e_machine"] != want:
            raise FMUError(f"{where}: built for {elf['e_machine']}, this machine needs {want}")
        for seg in elf.iter_segments():
            if seg["p_offset"] + seg["p_filesz"] > size:
                raise FMUError(f"{where}: truncated: a {seg['p_type']} segment ends at byte "
                               f"{seg['p_offset'] + seg['p_filesz']}, the file has {size}")
        if elf["e_shoff"] and elf["e_shoff"] + elf["e_shnum"] * elf["e_shentsize"] > size:
            raise FMUError(f"{where}: truncated: the section table lies beyond the end of the file")
        for sec in elf.iter_sections():
            if sec["sh_type"] != "SHT_NOBITS" and sec["sh_offset"] + sec["sh_size"] > size:
                raise FMUError(f"{where}: truncated: section {sec.name or '?'} lies beyond the "
                               "end of the file")
    except FMUError:
        raise
    except (ELFError, Exception) as exc:   # pyelftools raises assorted errors on garbage
        raise FMUError(f"{where}: not a valid ELF shared library ({_first(exc)})") from None


_PROBE = r"""
import ctypes, json, sys
path, names, version_fn, platform_fn = sys.argv[1], sys.argv[2].split(","), sys.argv[3], sys.argv[4]
out = {}
try:
    lib = ctypes.CDLL(path)
except OSError as exc:
    out["error"] = str(exc)
else:
    out["missing"] = [n for n in names if n and not hasattr(lib, n)]
    for key, fn in (("version", version_fn), ("platform", platform_fn)):
        if fn and hasattr(lib, fn):
            f = getattr(lib, fn)
            f.restype, f.argtypes = ctypes.c_char_p, []
            out[key] = (f() or b"").decode("utf-8", "replace")
    smoke = json.loads(sys.argv[5]) if len(sys.argv) > 5 else None
    if smoke and not out["missing"]:
        # FMI 2.0 co-simulation, default start values: instantiate, initialise, one step, free.
        # Only a crash or a hang matters here; the statuses are for the real session to report.
        c_void, c_int, c_double, c_char = ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_char_p
        LOGGER = ctypes.CFUNCTYPE(None, c_void, c_char, c_int, c_char, c_char)
        ALLOC = ctypes.CFUNCTYPE(c_void, ctypes.c_size_t, ctypes.c_size_t)
        FREE = ctypes.CFUNCTYPE(None, c_void)

        class Callbacks(ctypes.Structure):
            _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                        ("stepFinished", c_void), ("componentEnvironment", c_void)]

        libc = ctypes.CDLL(None)
        callbacks = Callbacks(LOGGER(lambda *args: None), ctypes.cast(libc.calloc, ALLOC),
                              ctypes.cast(libc.free, FREE), None, None)
        def fn(name, *argtypes, restype=c_int):
            f = getattr(lib, name)
            f.argtypes, f.restype = list(argtypes), restype
            return f
        instantiate = fn("fmi2Instantiate", c_char, c_int, c_char, c_char, ctypes.POINTER(Callbacks),
                         c_int, c_int, restype=c_void)
        comp = instantiate(b"probe", 1, smoke["guid"].encode(), smoke["resources"].encode(),
                           ctypes.byref(callbacks), 0, 0)
        out["smoke"] = ["instantiate" if comp else "instantiate returned NULL"]
        if comp:
            calls = [("fmi2SetupExperiment", (c_void, c_int, c_double, c_double, c_int, c_double),
                      (comp, 0, 0.0, 0.0, 0, 0.0)),
                     ("fmi2EnterInitializationMode", (c_void,), (comp,)),
                     ("fmi2ExitInitializationMode", (c_void,), (comp,)),
                     ("fmi2DoStep", (c_void, c_double, c_double, c_int), (comp, 0.0, smoke["step"], 1)),
                     ("fmi2Terminate", (c_void,), (comp,))]
            for name, types, args in calls:
                status = fn(name, *types)(*args)
                out["smoke"].append(f"{name}={status}")
                if status > 1:
                    break
            fn("fmi2FreeInstance", c_void, restype=None)(comp)
sys.stdout.write("\nKAXAN-PROBE " + json.dumps(out) + "\n")
sys.stdout.flush()
# the verdict is out: leave without the exit handlers, which a binary may have registered for its
# own teardown (pythonfmu's finalizePythonInterpreter reads freed memory at exit: PythonFMU #229)
import os
os._exit(0)
"""


def probe_binary(binary: str | Path, fmi_version: str = "2.0", where: str | None = None,
                 model_description=None) -> None:
    """Load ``binary`` in a child process first; FMUError if it crashes, hangs or lacks the FMI
    functions.  With the ``model_description`` of an FMI 2.0 co-simulation FMU, the child also
    instantiates it, initialises it and takes one step (crashes and hangs only are errors).
    Once per binary content (and GUID) per process: the result is remembered."""
    where = where or str(binary)
    try:
        with open(binary, "rb") as f:
            digest = hashlib.file_digest(f, "sha256").hexdigest()
    except OSError as exc:
        raise FMUError(f"{where}: cannot read the binary: {exc.strerror or exc}") from None
    smoke = _smoke(model_description, Path(binary))
    key = digest + (smoke["guid"] if smoke else "")
    if key not in _probed:
        _probed[key] = _probe(str(binary), fmi_version, smoke)
    if _probed[key]:
        raise FMUError(f"{where}: {_probed[key]}")


def _smoke(md, binary: Path) -> dict | None:
    """What the probe needs to take a first step of an FMI 2.0 co-simulation FMU, or None."""
    if md is None or md.fmiVersion != "2.0" or md.coSimulation is None or not md.guid:
        return None
    step = 0.001
    ex = md.defaultExperiment
    if ex is not None and ex.stepSize is not None:
        step = min(float(ex.stepSize), 1.0)
    resources = binary.parent.parent.parent / "resources"      # binaries/<platform>/x.so
    return {"guid": md.guid, "step": step, "resources": resources.resolve().as_uri()}


def _probe(binary: str, fmi_version: str, smoke: dict | None = None) -> str | None:
    fmi3 = str(fmi_version).startswith("3")
    names = _FUNCTIONS["3" if fmi3 else "2.0"] if str(fmi_version) in ("2.0",) or fmi3 else ()
    version_fn = "fmi3GetVersion" if fmi3 else ("fmi2GetVersion" if names else "")
    platform_fn = "" if fmi3 or not names else "fmi2GetTypesPlatform"
    cmd = [sys.executable, "-I", "-c", _PROBE, binary, ",".join(names), version_fn, platform_fn]
    if smoke and names and not fmi3:
        cmd.append(json.dumps(smoke))
    try:
        proc = subprocess.run(cmd, capture_output=True, timeout=PROBE_TIMEOUT, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return f"the binary did not finish loading within {PROBE_TIMEOUT:g} s (probe process)"
    except OSError as exc:
        return f"cannot start the probe process: {exc.strerror or exc}"
    if proc.returncode < 0:
        try:
            name = signal.Signals(-proc.returncode).name
        except ValueError:
            name = f"signal {-proc.returncode}"
        return (f"the binary crashed while loading{' or taking a first step' if smoke else ''} "
                f"({name}, in a probe process); it is damaged or incompatible")
    line = next((ln for ln in reversed(proc.stdout.decode("utf-8", "replace").splitlines())
                 if ln.startswith("KAXAN-PROBE ")), None)
    if proc.returncode != 0 or line is None:
        return f"the binary could not be loaded (probe exit status {proc.returncode})"
    result = json.loads(line[len("KAXAN-PROBE "):])
    if "error" in result:
        return f"the binary cannot be loaded: {result['error']}"
    if result.get("missing"):
        return f"the binary lacks FMI function(s) {', '.join(result['missing'])}"
    if not fmi3 and names and result.get("version") != "2.0":
        return f"the binary's fmi2GetVersion() says {result.get('version')!r}, not '2.0'"
    if not fmi3 and names and result.get("platform") != "default":
        return f"the binary's fmi2GetTypesPlatform() says {result.get('platform')!r}, not 'default'"
    return None


def check_binary(binary: str | Path, fmi_version: str = "2.0", where: str | None = None,
                 probe: bool = True, model_description=None) -> None:
    """:func:`_check_elf` on the file, then (``probe``) :func:`probe_binary`."""
    where = where or str(binary)
    binary = Path(binary)
    if not binary.is_file():
        raise FMUError(f"{where}: missing (no binary for this platform, {platform.system()} "
                       f"{platform.machine()})")
    try:
        if sys.platform.startswith("linux"):
            _check_elf(binary, where)
    except OSError as exc:
        raise FMUError(f"{where}: cannot read the binary: {exc.strerror or exc}") from None
    if probe:
        probe_binary(binary, fmi_version, where, model_description)


# ------------------------------------------------------------------------------ whole FMU
def extract(path, unzipdir: str | Path | None = None, model_description=None, *,
            probe: bool = True) -> str:
    """Unpack the checked FMU into ``unzipdir`` (default: a new temporary folder, removed
    again on failure) and check its binary; return the folder.  Nothing is written outside
    it: entries are checked first and copied one by one, at most their stated size."""
    infos = check_archive(path)
    md = model_description if model_description is not None else read_model(path, validate=False)
    own = unzipdir is None
    try:
        dest = Path(private_tempdir("kaxan-fmu-") if own else unzipdir)
    except OSError as exc:
        raise FMUError(f"{path}: cannot create a folder to unpack it: {exc.strerror or exc}") from None
    try:
        dest.mkdir(parents=True, exist_ok=True)
        unpack(path, infos, dest)
        name = binary_name(md)
        if name is not None:
            check_binary(dest / name, md.fmiVersion, where=f"{path}: {name}", probe=probe,
                         model_description=md)
        return str(dest)
    except OSError as exc:
        if own:
            shutil.rmtree(dest, ignore_errors=True)
        raise FMUError(f"{path}: cannot unpack: {exc.strerror or exc}"
                       + (f" ({exc.filename})" if exc.filename else "")) from None
    except BaseException:
        if own:
            shutil.rmtree(dest, ignore_errors=True)
        raise


def check_fmu(path, validate: bool = True, probe: bool = True):
    """Everything short of instantiating: archive, model description and this platform's
    binary (ELF checked, then loaded in a probe process); returns the ModelDescription."""
    md = read_model(path, validate=validate)
    name = binary_name(md)
    if name is None:
        return md
    with _zip(path) as zf:
        try:
            info = zf.getinfo(name)
        except KeyError:
            raise FMUError(f"{path}: {name}: missing (no binary for this platform; a source-only "
                           "FMU must be compiled first)") from None
        where = f"{path}: {name}"
        with temporary_folder("kaxan-probe-") as tmp:
            so = Path(tmp).joinpath(*PurePosixPath(name).parts)     # as laid out in the FMU
            so.parent.mkdir(parents=True)
            _copy_entry(zf, info, path, so, min(info.file_size, MAX_UNPACKED_BYTES))
            if probe:
                # the binary's resources too: an FMU may load them when instantiated (a
                # pythonfmu FMU its Python code; without them its binary crashes)
                budget = MAX_UNPACKED_BYTES - info.file_size
                for entry in zf.infolist():
                    if entry.filename.startswith("resources/") and not entry.is_dir() and entry.file_size <= budget:
                        target = Path(tmp).joinpath(*PurePosixPath(entry.filename).parts)
                        target.parent.mkdir(parents=True, exist_ok=True)
                        _copy_entry(zf, entry, path, target, entry.file_size)
                        budget -= entry.file_size
            check_binary(so, md.fmiVersion, where=where, probe=probe, model_description=md)
    return md
