"""Compile an FMU's C sources into its platform binaries and check what they export and need.

``kaxan build`` calls :func:`build_binaries` for every FMU it writes::

    linux64 / x86_64-linux      cc -std=c99 -O3 -fno-math-errno -fPIC -shared ... -lm
    win64   / x86_64-windows    x86_64-w64-mingw32-gcc -std=c99 -O3 -fno-math-errno -shared -static-libgcc ...

The compiler is called directly rather than through fmpy.build's CMake project: that project
links no libm, so the binary's sin, cos, pow, atan2, ... stay undefined and only importers
whose process happens to have libm loaded (Python: fmpy, libcosimpy) can open the .so; the FMU
Compliance Checker or any plain C host fails with "undefined symbol: sincos". The include path
is fmpy's copy of the FMI headers (fmpy/c-code, both versions). ISO C99 mode keeps GCC from
contracting a*b+c into fused multiply-adds, which rumoca's generated code asks for
(model.h), and no CPU-specific flags are used; -fno-math-errno lets sqrt be the sqrtsd
instruction (it is correctly rounded either way; only errno, which nothing reads, would be set
by libm's call), which GCC otherwise leaves a call in the generated code's long functions. The binaries are stripped, without build id or
PE timestamp, with a fixed image base (ld would hash the temporary output path into it), so a
rebuild of the same sources gives the same bytes (no temporary paths in
symbol tables).

:func:`check_binary` reads the export table (ELF dynamic symbols with ``nm -D``, PE exports
with ``objdump -p``) and the libraries a binary needs: every function of the FMI version's
API must be exported, a Linux binary must need libm, a Windows DLL nothing beyond
KERNEL32.dll and msvcrt.dll (no libgcc or winpthread DLL a user would lack).
"""
from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path


class BinaryError(RuntimeError):
    """A compiler or binary tool is missing, failed, or a binary lacks what an importer needs."""


@dataclass(frozen=True)
class Platform:
    """One binary target: its folder name per FMI version, compiler, file suffix and flags."""

    name: str                       # linux64 / win64 (the FMI 2.0 folder)
    fmi3_folder: str                # x86_64-linux / x86_64-windows (FMI 3.0)
    compiler: str
    suffix: str
    flags: tuple[str, ...]
    libraries: tuple[str, ...]
    package: str                    # Debian package that provides the compiler

    def folder(self, fmi_version: str) -> str:
        return self.name if fmi_version.startswith("2") else self.fmi3_folder


LINUX64 = Platform("linux64", "x86_64-linux", "cc", ".so",
                   ("-std=c99", "-O3", "-fno-math-errno", "-fPIC", "-shared", "-fvisibility=hidden",
                    "-s", "-Wl,--build-id=none", "-Wl,-z,defs"),
                   ("-lm",), "gcc")
WIN64 = Platform("win64", "x86_64-windows", "x86_64-w64-mingw32-gcc", ".dll",
                 ("-std=c99", "-O3", "-fno-math-errno", "-shared", "-static-libgcc", "-s", "-Wl,--no-insert-timestamp",
                  "-Wl,--disable-auto-image-base"),
                 (), "gcc-mingw-w64-x86-64-win32")
PLATFORMS = {p.name: p for p in (LINUX64, WIN64)}
DEFAULT_PLATFORMS = ("linux64", "win64")

# Windows DLLs every Windows has; anything else would have to ship beside the FMU.
WINDOWS_SYSTEM_DLLS = {"kernel32.dll", "msvcrt.dll"}


def fmi_headers() -> Path:
    """fmpy's copy of the FMI 2.0 and 3.0 headers (fmi2Functions.h, fmi3Functions.h, ...)."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise BinaryError(f"FMI headers not found in {path} (fmpy installation incomplete?)")
    return path


def api_functions(fmi_version: str) -> list[str]:
    """Every function name of the FMI C API of that version, from the header's name macros."""
    major = "2" if fmi_version.startswith("2") else "3"
    header = (fmi_headers() / f"fmi{major}Functions.h").read_text()
    return sorted(set(re.findall(rf"#define (fmi{major}\w+)\s+fmi{major}FullName\(", header)))


def compiler_for(platform: Platform) -> str:
    """Path of the platform's compiler, or BinaryError naming the Debian package to install."""
    found = shutil.which(platform.compiler)
    if not found:
        raise BinaryError(f"{platform.compiler} not found: install the Debian package {platform.package} "
                          f"(tools/system-packages.txt) to build the {platform.name} binaries, or pass "
                          f"--platforms {','.join(p for p in DEFAULT_PLATFORMS if p != platform.name)} "
                          "to build without them")
    return found


def source_files(fmu_dir: Path, fmi_version: str) -> list[Path]:
    """The C files the modelDescription (FMI 2.0) or buildDescription (FMI 3.0) lists."""
    import xml.etree.ElementTree as ET

    if fmi_version.startswith("2"):
        root = ET.parse(fmu_dir / "modelDescription.xml").getroot()
        names = [f.get("name") for f in root.iter("File")]
    else:
        root = ET.parse(fmu_dir / "sources" / "buildDescription.xml").getroot()
        names = [f.get("name") for f in root.iter("SourceFile")]
    names = list(dict.fromkeys(names))       # ME and CS list the same files
    if not names:
        raise BinaryError(f"{fmu_dir.name}: no source files listed for FMI {fmi_version}")
    return [fmu_dir / "sources" / n for n in names]


def _definitions(fmu_dir: Path, fmi_version: str) -> list[str]:
    """-D flags: FMI 3.0's buildDescription PreprocessorDefinitions (rumoca's export switch)."""
    if fmi_version.startswith("2"):
        return []
    import xml.etree.ElementTree as ET

    root = ET.parse(fmu_dir / "sources" / "buildDescription.xml").getroot()
    return [f"-D{d.get('name')}" + (f"={d.get('value')}" if d.get("value") is not None else "")
            for d in root.iter("PreprocessorDefinition")]


def compile_binary(fmu_dir: Path, model_identifier: str, fmi_version: str, platform: Platform) -> Path:
    """Compile the FMU's sources into binaries/<folder>/<modelIdentifier><suffix>."""
    compiler = compiler_for(platform)
    target_dir = fmu_dir / "binaries" / platform.folder(fmi_version)
    target_dir.mkdir(parents=True, exist_ok=True)
    target = target_dir / (model_identifier + platform.suffix)
    command = [compiler, *platform.flags, *_definitions(fmu_dir, fmi_version),
               f"-I{fmu_dir / 'sources'}", f"-I{fmi_headers()}",
               *map(str, source_files(fmu_dir, fmi_version)), "-o", str(target), *platform.libraries]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise BinaryError(f"{platform.name} build of {fmu_dir.name} failed:\n"
                          f"{' '.join(command)}\n{(result.stdout + result.stderr)[-4000:]}")
    return target


def _tool(name: str, package: str) -> str:
    found = shutil.which(name)
    if not found:
        raise BinaryError(f"{name} not found: install the Debian package {package}")
    return found


def exported_functions(binary: Path) -> set[str]:
    """Names the binary exports: ELF dynamic symbols, or the PE export table."""
    if binary.suffix == ".dll":
        text = subprocess.run([_tool("x86_64-w64-mingw32-objdump", "binutils-mingw-w64-x86-64"), "-p",
                               str(binary)], capture_output=True, text=True, check=True).stdout
        table = text.split("[Ordinal/Name Pointer] Table", 1)
        return set(re.findall(r"^\s*\[\s*\d+\]\s+(\w+)\s*$", table[1], re.M)) if len(table) == 2 else set()
    text = subprocess.run([_tool("nm", "binutils"), "-D", "--defined-only", str(binary)],
                          capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in text.splitlines() if len(line.split()) >= 3
            and line.split()[1] in ("T", "W")}


def needed_libraries(binary: Path) -> set[str]:
    """Shared libraries the binary needs at load time (ELF NEEDED, PE DLL imports)."""
    if binary.suffix == ".dll":
        text = subprocess.run([_tool("x86_64-w64-mingw32-objdump", "binutils-mingw-w64-x86-64"), "-p",
                               str(binary)], capture_output=True, text=True, check=True).stdout
        return {name.lower() for name in re.findall(r"DLL Name:\s*(\S+)", text)}
    text = subprocess.run([_tool("readelf", "binutils"), "-d", str(binary)],
                          capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", text))


def check_binary(binary: Path, fmi_version: str) -> list[str]:
    """Problems of one binary: missing FMI functions, libm not linked, non-system DLLs."""
    problems = []
    missing = sorted(set(api_functions(fmi_version)) - exported_functions(binary))
    if missing:
        problems.append(f"{binary.name} does not export {len(missing)} FMI {fmi_version} function(s): "
                        + ", ".join(missing))
    needed = needed_libraries(binary)
    if binary.suffix == ".dll":
        extra = sorted(needed - WINDOWS_SYSTEM_DLLS)
        if extra:
            problems.append(f"{binary.name} needs DLLs a Windows machine lacks: {', '.join(extra)}")
    elif not any(name.startswith("libm.so") for name in needed):
        problems.append(f"{binary.name} is not linked against libm (needs: {', '.join(sorted(needed))}): "
                        "a C host that has not loaded libm cannot open it")
    return problems


def build_binaries(fmu_dir: Path, model_identifier: str, fmi_version: str,
                   platforms: tuple[str, ...] = DEFAULT_PLATFORMS) -> list[Path]:
    """Compile and check the binaries for the given platforms; BinaryError on any problem."""
    built = []
    for name in platforms:
        if name not in PLATFORMS:
            raise BinaryError(f"unknown platform {name!r} (known: {', '.join(PLATFORMS)})")
        binary = compile_binary(fmu_dir, model_identifier, fmi_version, PLATFORMS[name])
        problems = check_binary(binary, fmi_version)
        if problems:
            raise BinaryError("; ".join(problems))
        built.append(binary)
    return built
