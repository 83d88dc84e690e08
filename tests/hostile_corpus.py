"""Hostile inputs for tests/test_hostile.py, made on the fly from the committed FMUs and files.

Each builder writes one file (or folder) into ``folder`` and returns its path.  The
classes follow what the commands read: FMU archives, TOML files, CSV files, JSON, plus
special files (a directory, /dev/zero, a FIFO).
"""
from __future__ import annotations

import re

import io
import os
import re
import stat
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
KAXAN_FMU = REPO / "fmus" / "KaxanROV.fmu"
MSD_FMU = REPO / "fmus" / "MassSpringDamper.fmu"
#: where a zip-slip entry would land if some unzip honoured it (checked absent after each case)
ESCAPE_NAMES = ("kaxan-hostile-escape.txt",)


# ------------------------------------------------------------------------------------ FMUs
def _entries(fmu: Path) -> list[tuple[zipfile.ZipInfo, bytes]]:
    with zipfile.ZipFile(fmu) as zf:
        return [(i, zf.read(i)) for i in zf.infolist()]


def rezip(src: Path, dst: Path, change=None, extra=()) -> Path:
    """Copy the FMU ``src`` to ``dst``; ``change(name, data)`` -> new data, or None to drop
    the entry; ``extra``: more (ZipInfo or name, data) entries appended."""
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
        for info, data in _entries(src):
            new = change(info.filename, data) if change else data
            if new is not None:
                out.writestr(info.filename, new)
        for name, data in extra:
            out.writestr(name, data)
    return dst


def _md(text_change):
    def change(name, data):
        if name == "modelDescription.xml":
            new = text_change(data.decode())
            assert new != data.decode(), "the corpus change did not apply: the FMU changed shape"
            return new.encode()
        return data
    return change


def _binary(change_bytes):
    def change(name, data):
        return change_bytes(data) if name.startswith("binaries/") else data
    return change


def zip_slip(folder: Path, src: Path = KAXAN_FMU) -> Path:
    """An entry that climbs out of any extraction folder ('../' many times)."""
    return rezip(src, folder / "slip.fmu",
                 extra=[("../" * 12 + "tmp/" + ESCAPE_NAMES[0], b"escaped\n")])


def absolute_entry(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "absolute.fmu", extra=[("/tmp/" + ESCAPE_NAMES[0], b"escaped\n")])


def symlink_entry(folder: Path, src: Path = KAXAN_FMU) -> Path:
    link = zipfile.ZipInfo("resources/passwd")
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    return rezip(src, folder / "symlink.fmu", extra=[(link, b"/etc/passwd")])


def truncated_binary(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "truncated-so.fmu", _binary(lambda b: b[: len(b) // 2]))


def garbage_binary(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "garbage-so.fmu", _binary(lambda b: b"\x7fELF" + os.urandom(4096)))


def empty_binary(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "empty-so.fmu", _binary(lambda b: b""))


def no_binary(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "no-so.fmu", lambda n, d: None if n.startswith("binaries/") else d)


CRASHING_FMI2 = r"""
/* A complete-looking FMI 2.0 binary whose fmi2Instantiate dereferences NULL. */
#include <signal.h>
#include <stddef.h>
const char* fmi2GetVersion(void) { return "2.0"; }
const char* fmi2GetTypesPlatform(void) { return "default"; }
void* fmi2Instantiate(const char* n, int k, const char* g, const char* r, const void* c, int v, int l)
{ volatile int* p = NULL; *p = 1; return NULL; }
#define STUB(name) int name(void) { return 0; }
STUB(fmi2FreeInstance) STUB(fmi2SetupExperiment) STUB(fmi2EnterInitializationMode)
STUB(fmi2ExitInitializationMode) STUB(fmi2Terminate) STUB(fmi2Reset) STUB(fmi2GetReal)
STUB(fmi2SetReal) STUB(fmi2DoStep) STUB(fmi2GetInteger) STUB(fmi2SetInteger) STUB(fmi2GetBoolean)
STUB(fmi2SetBoolean) STUB(fmi2GetString) STUB(fmi2SetString) STUB(fmi2SetDebugLogging)
STUB(fmi2GetFMUstate) STUB(fmi2SetFMUstate) STUB(fmi2FreeFMUstate) STUB(fmi2SerializedFMUstateSize)
STUB(fmi2SerializeFMUstate) STUB(fmi2DeSerializeFMUstate) STUB(fmi2GetDirectionalDerivative)
STUB(fmi2SetRealInputDerivatives) STUB(fmi2GetRealOutputDerivatives) STUB(fmi2CancelStep)
STUB(fmi2GetStatus) STUB(fmi2GetRealStatus) STUB(fmi2GetIntegerStatus) STUB(fmi2GetBooleanStatus)
STUB(fmi2GetStringStatus)
"""


def crashing_binary(folder: Path, src: Path = MSD_FMU) -> Path | None:
    """``src`` with a binary that loads fine and crashes (SIGSEGV) in fmi2Instantiate;
    None when there is no C compiler."""
    import shutil
    import subprocess

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    c_file, so = folder / "crash.c", folder / "crash.so"
    c_file.write_text(CRASHING_FMI2)
    subprocess.run([cc, "-shared", "-fPIC", "-O0", "-o", str(so), str(c_file)], check=True)
    data = so.read_bytes()
    c_file.unlink()
    so.unlink()
    return rezip(src, folder / "crashing-so.fmu", _binary(lambda b: data))


def not_a_zip(folder: Path) -> Path:
    p = folder / "text.fmu"
    p.write_text("this is not an FMU\n")
    return p


def empty_file(folder: Path, name: str = "empty.fmu") -> Path:
    p = folder / name
    p.write_bytes(b"")
    return p


def truncated_zip(folder: Path, src: Path = KAXAN_FMU) -> Path:
    p = folder / "cut.fmu"
    data = src.read_bytes()
    p.write_bytes(data[: len(data) * 2 // 3])
    return p


def no_description(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "no-md.fmu", lambda n, d: None if n == "modelDescription.xml" else d)


def malformed_xml(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "bad-xml.fmu", _md(lambda t: t[: len(t) // 2]))


def bad_step_size(folder: Path, value: str = "0", src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / f"step-{value}.fmu",
                 _md(lambda t: t.replace('stepSize="0.01"', f'stepSize="{value}"', 1)))


def inconsistent_index(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "index.fmu",
                 _md(lambda t: re.sub(r'<Unknown index="\d+"', '<Unknown index="99999"', t, count=1)))


def evil_identifier(folder: Path, src: Path = KAXAN_FMU) -> Path:
    return rezip(src, folder / "ident.fmu",
                 _md(lambda t: t.replace('modelIdentifier="KaxanROV"', 'modelIdentifier="../../x"')))


def zip_bomb_directory(folder: Path) -> Path:
    """A zip whose directory declares an absurd total size (entries are small)."""
    p = folder / "bomb.fmu"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("modelDescription.xml", b"<fmiModelDescription/>")
        zf.writestr("resources/zeros.bin", b"\0" * (8 * 1024 * 1024))
    return p


# ------------------------------------------------------------------------------ text files
DEEP_TOML = "a = " + "[" * 5000 + "]" * 5000 + "\n"
BAD_UTF8 = b'name = "caf\xe9"\n'
BINARY = bytes(range(256)) * 8


def write(folder: Path, name: str, content: str | bytes) -> Path:
    p = folder / name
    p.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content)
    return p


def directory(folder: Path, name: str = "a-folder") -> Path:
    p = folder / name
    p.mkdir(exist_ok=True)
    return p


def fifo(folder: Path, name: str = "fifo") -> Path:
    p = folder / name
    if not p.exists():
        os.mkfifo(p)
    return p


def text_file_classes(folder: Path, stem: str) -> dict[str, Path]:
    """The same hostile classes for any text input: binary, bad UTF-8, NUL, deep nesting,
    a directory, /dev/zero, a FIFO, a missing file, a file too large."""
    return {
        "binary": write(folder, f"{stem}-binary.toml", BINARY),
        "bad-utf8": write(folder, f"{stem}-latin1.toml", BAD_UTF8),
        "nul": write(folder, f"{stem}-nul.toml", b'name = "a"\n\0\0\0'),
        "deep": write(folder, f"{stem}-deep.toml", DEEP_TOML),
        "syntax": write(folder, f"{stem}-syntax.toml", "[scenario\nname = 'x'\n"),
        "directory": directory(folder, f"{stem}-dir.toml"),
        "dev-zero": Path("/dev/zero"),
        "fifo": fifo(folder, f"{stem}-fifo.toml"),
        "missing": folder / f"{stem}-missing.toml",
        "huge": write(folder, f"{stem}-huge.toml", "# " + "x" * (5 * 1024 * 1024) + "\n"),
    }


def snapshot(folder: Path) -> dict[str, tuple]:
    """{relative path: (size, sha-ish digest)} of every file below ``folder`` (no special files)."""
    import hashlib

    out = {}
    for root, dirs, files in os.walk(folder):
        for name in files:
            p = Path(root) / name
            rel = str(p.relative_to(folder))
            st = p.lstat()
            if stat.S_ISREG(st.st_mode):
                out[rel] = (st.st_size, hashlib.sha256(p.read_bytes()).hexdigest())
            else:
                out[rel] = ("special",)
        for name in dirs:
            out[str((Path(root) / name).relative_to(folder)) + "/"] = ("dir",)
    return out


# ------------------------------------------------------------------------------------ SSPs
SSD_NAME = "SystemStructure.ssd"


def good_ssp(folder: Path) -> Path:
    """systems/kaxan-tether.xml exported as an SSP archive (kaxan export --ssp)."""
    from kaxan.runner.fmi.ssp import write_ssp
    from kaxan.runner.fmi.system import load_system

    return write_ssp(load_system(REPO / "systems" / "kaxan-tether.xml"), folder / "good.ssp")


def ssp_variant(folder: Path, name: str, src: Path, ssd_change=None, drop: str | None = None,
                extra=()) -> Path:
    """A copy of the SSP ``src``: its SSD text changed by ``ssd_change`` (which must change
    it), the entry ``drop`` left out, ``extra`` entries added."""
    def change(entry, data):
        if entry == drop:
            return None
        if entry == SSD_NAME and ssd_change:
            new = ssd_change(data.decode())
            assert new != data.decode(), "the corpus change did not apply: the SSD changed shape"
            return new.encode()
        return data
    return rezip(src, folder / name, change, extra)


def ssp_classes(folder: Path) -> dict[str, tuple[Path, str]]:
    """Hostile SSPs: {class: (path, what the one line must name)}."""
    good = good_ssp(folder)
    escape = zipfile.ZipInfo("../../" + ESCAPE_NAMES[0])
    return {
        "zip-slip": (ssp_variant(folder, "slip.ssp", good, extra=[(escape, b"x")]), "unsafe archive entry"),
        "fmu-missing": (ssp_variant(folder, "nofmu.ssp", good, drop="resources/Tether.fmu"),
                        "<ssd:Component name='tether'>: source 'resources/Tether.fmu' is not in the archive"),
        "source-outside": (ssp_variant(folder, "outside.ssp", good, lambda t: t.replace(
            'source="resources/Tether.fmu"', 'source="../fmus/Tether.fmu"')), "points outside the SSP"),
        "missing-variable": (ssp_variant(folder, "novar.ssp", good, lambda t: t.replace(
            'endConnector="rov_x"', 'endConnector="rov_q"')), "tether has no connector 'rov_q'"),
        "unit-mismatch": (ssp_variant(folder, "units.ssp", good, lambda t: t.replace(
            'startConnector="attach_x" endElement="tether" endConnector="rov_x"',
            'startConnector="attach_x" endElement="tether" endConnector="rov_vx"').replace(
            'startConnector="attach_vx" endElement="tether" endConnector="rov_vx"',
            'startConnector="attach_vx" endElement="tether" endConnector="rov_x"')),
            "unit mismatch: vehicle.attach_x is in 'm', tether.rov_vx in 'm/s'"),
        "connector-unit": (ssp_variant(folder, "conunit.ssp", good, lambda t: t.replace(
            '<ssd:Connector name="rov_x" kind="input">\n            <ssc:Real unit="m"/>',
            '<ssd:Connector name="rov_x" kind="input">\n            <ssc:Real unit="N"/>')),
            "<ssd:Connector name='rov_x'>: unit 'N', but Tether.fmu's rov_x is in 'm'"),
        "schema": (ssp_variant(folder, "schema.ssp", good, lambda t: t.replace(
            'endConnector="rov_y"', 'endKonnector="rov_y"')), "(the SSP 1.0 schema)"),
        "malformed-ssd": (ssp_variant(folder, "xml.ssp", good, lambda t: t[:200]), "not well-formed XML"),
        "no-ssd": (ssp_variant(folder, "nossd.ssp", good, drop=SSD_NAME), "no SystemStructure.ssd"),
        "not-a-zip": (write(folder, "text.ssp", "not an archive\n"), "not a zip archive"),
        "directory": (directory(folder, "folder.ssp"), "folder.ssp"),
        "missing": (folder / "missing.ssp", "missing.ssp"),
    }
