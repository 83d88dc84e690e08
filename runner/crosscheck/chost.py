"""Run an FMU's binary in the plain-C host (csrc/host/fmu_host.c): the importer with nothing in it.

fmpy and libcosimpy run inside Python, whose process already has libm and much else loaded,
so an FMU binary that forgets a library still works there. The host is compiled here with the
system C compiler (no libm), loads the binary with dlopen(RTLD_NOW) and steps it through the
plain FMI C API; for the win64 binary the same host is cross-compiled with mingw-w64 and run
under wine64 (when both are installed)::

    result = run_host(Path("fmus/KaxanROV.fmu"), steps=100, outputs=["z", "psi"],
                      start_values={"depth_hold": True, "depth_ref": 5.0})
    result.ok, result.outputs["z"], result.logs, result.libm_before_load

``state=True`` adds the host's FMU-state check (save, step, restore, step again; serialize
into a second instance), reported as ``result.state_identical`` / ``serialized_identical``.
"""
from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from ..build import binaries
from ..common.osutil import cache_dir, temporary_folder

HOST_SOURCE = Path(__file__).parent / "csrc" / "host" / "fmu_host.c"
BENCH_SOURCE = Path(__file__).parent / "csrc" / "host" / "fmu_bench.c"


class HostError(RuntimeError):
    """The host cannot be built or run here (compiler or wine missing), or the FMU is unusable."""


@dataclass
class HostResult:
    """What the host printed: outputs by name, log messages, the state checks, failures."""

    returncode: int
    lines: list[str]
    outputs: dict[str, float] = field(default_factory=dict)
    logs: list[tuple[str, str, str, str]] = field(default_factory=list)   # instance, status, category, text
    failed_calls: list[str] = field(default_factory=list)
    libm_before_load: str = "?"
    load_error: str | None = None
    state_identical: bool | None = None
    serialized_identical: bool | None = None

    @property
    def ok(self) -> bool:
        return self.returncode == 0 and not self.failed_calls and self.load_error is None

    def summary(self) -> str:
        if self.load_error:
            return f"could not load the binary: {self.load_error}"
        if self.failed_calls:
            errors = [text for _, status, _, text in self.logs if status in ("Error", "Fatal")]
            return ("failed: " + ", ".join(self.failed_calls)
                    + (f" ({errors[-1]})" if errors else ""))
        return "ok" if self.returncode == 0 else f"exit status {self.returncode}"


def wine_command() -> str | None:
    """wine64 (Debian's package puts it in /usr/lib/wine), or None when it is not installed."""
    for candidate in ("wine64", "wine", "/usr/lib/wine/wine64"):
        found = shutil.which(candidate) or (candidate if os.access(candidate, os.X_OK) else None)
        if found:
            return found
    return None


def wine_environment() -> dict[str, str]:
    """WINEPREFIX and TMPDIR for wine: both in the cache folder (:func:`cache_dir`), not in
    the temporary folder.  The prefix (about 700 MB, 6 s to make) is kept for the next
    command; wine's server folder (``wine-XXXXXX``, made in its $TMPDIR and left behind when
    the server exits) goes beside it, one fixed place, so every command finds the one
    wineserver of the prefix instead of starting a second."""
    return {"WINEPREFIX": str(cache_dir("wine-prefix")), "TMPDIR": str(cache_dir("wine-tmp"))}


@functools.lru_cache(maxsize=None)
def compile_host(platform: str = "linux64", source: Path = HOST_SOURCE) -> Path:
    """Build fmu_host (fmu_host.exe for win64), or another host ``source`` of csrc/host, once
    per process, in a cache folder."""
    target = binaries.PLATFORMS[platform]
    try:
        compiler = binaries.compiler_for(target)
    except binaries.BinaryError as exc:
        raise HostError(str(exc)) from exc
    digest = hashlib.sha256(source.read_bytes() + platform.encode()).hexdigest()[:16]
    folder = cache_dir("fmu-host") / digest       # kept between commands, not in $TMPDIR
    folder.mkdir(parents=True, exist_ok=True)
    exe = folder / (source.stem + (".exe" if platform == "win64" else ""))
    if exe.is_file():
        return exe
    partial = exe.with_suffix(".partial")
    command = [compiler, "-std=c99", "-O1", "-Wall", f"-I{binaries.fmi_headers()}", str(source),
               "-o", str(partial)] + ([] if platform == "win64" else ["-ldl"])
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise HostError(f"compiling the C host failed:\n{result.stdout}{result.stderr}")
    partial.replace(exe)
    return exe


def _parse(returncode: int, text: str, names_by_vr: dict[int, str]) -> HostResult:
    result = HostResult(returncode, text.splitlines())
    for line in result.lines:
        if line.startswith("out "):
            _, vr, value = line.split(maxsplit=2)
            result.outputs[names_by_vr.get(int(vr), vr)] = float(value)
        elif line.startswith("log "):
            match = re.match(r"log (\S*) (\S+) (\S+): (.*)$", line)
            if match:
                result.logs.append(match.groups())
        elif line.startswith("fail "):
            result.failed_calls.append(line.split()[1])
        elif line.startswith("libm-before-load "):
            result.libm_before_load = line.split()[1]
        elif line.startswith("load-failed ") or line.startswith("missing-symbol "):
            result.load_error = line.split(maxsplit=1)[1]
        elif line.startswith("state "):
            result.state_identical = line.split()[1] == "identical"
        elif line.startswith("serialized "):
            result.serialized_identical = line.split()[1] == "identical"
    return result


def run_host(fmu: Path, *, steps: int = 100, step_size: float | None = None,
             start_values: dict | None = None, outputs: list[str] | None = None,
             platform: str = "linux64", state: bool = False, logging: bool = False,
             instance_name: str = "host", tolerance: float | None = None,
             timeout: float = 300.0) -> HostResult:
    """Extract ``fmu``, run its ``platform`` binary in the host and return what it reported.

    ``outputs`` default: every Real output. Start values are set by name before
    initialisation (Reals, Integers and Booleans). win64 runs under wine64 (HostError if absent).
    """
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
        fmi = "2" if root.get("fmiVersion", "").startswith("2") else "3"
        guid = root.get("guid") if fmi == "2" else root.get("instantiationToken")
        identifier = root.find("CoSimulation").get("modelIdentifier")
        target = binaries.PLATFORMS[platform]
        member = f"binaries/{target.folder('2.0' if fmi == '2' else '3.0')}/{identifier}{target.suffix}"
        if member not in zf.namelist():
            raise HostError(f"{fmu.name} has no {member}")
        variables = (list(root.iter("ScalarVariable")) if fmi == "2"
                     else list(root.find("ModelVariables")))
        info = {}
        for v in variables:
            if fmi == "2":
                kind = next((c.tag for c in v if c.tag in ("Real", "Integer", "Boolean", "String", "Enumeration")), "?")
            else:
                kind = {"Float64": "Real"}.get(v.tag, v.tag)
                if v.find("Dimension") is not None:
                    kind = f"{kind} array"      # the host reads and sets scalars only
            info[v.get("name")] = (int(v.get("valueReference")), kind, v.get("causality"))
        experiment = root.find("DefaultExperiment")
        if step_size is None:
            step_size = float(experiment.get("stepSize")) if experiment is not None and experiment.get("stepSize") else 0.01
        with temporary_folder("kaxan-host-") as tmp:
            binary = Path(tmp) / Path(member).name
            binary.write_bytes(zf.read(member))
            args = [str(binary), fmi, guid, repr(step_size), str(steps), "--name", instance_name]
            resources = [i for i in zf.infolist() if i.filename.startswith("resources/")]
            if resources:       # an FMU that reads its resources (a container FMU: its FMUs)
                from ..fmi.archive import check_archive, unpack

                check_archive(fmu)
                unpack(fmu, resources, Path(tmp) / "fmu")
                folder = Path(tmp) / "fmu" / "resources"
                if platform == "win64":
                    where = "Z:" + str(folder).replace("/", "\\") + "\\"
                    location = where if fmi == "3" else "file:///" + where.replace("\\", "/")
                else:
                    location = str(folder) + "/" if fmi == "3" else folder.as_uri()
                args += ["--resources", location]
            for name, value in (start_values or {}).items():
                if name not in info:
                    raise HostError(f"{fmu.name} has no variable {name!r}")
                vr, kind, _ = info[name]
                if kind == "Boolean":
                    args += ["--bool", f"{vr}={int(bool(value))}"]
                elif kind == "Real":
                    args += ["--real", f"{vr}={float(value)!r}"]
                elif kind in ("Integer", "Int32"):
                    if float(value) != int(value):
                        raise HostError(f"{name} is an Integer, got {value!r}")
                    args += ["--int", f"{vr}={int(value)}"]
                else:
                    raise HostError(f"the C host sets only Real, Integer and Boolean start values, not {name} ({kind})")
            if outputs is None:
                outputs = [n for n, (_, kind, causality) in info.items() if causality == "output" and kind == "Real"]
            for name in outputs:
                args += ["--out", str(info[name][0])]
            if tolerance is not None:
                args += ["--tolerance", repr(tolerance)]
            if logging:
                args.append("--log")
            if state:
                args.append("--state")
            exe = compile_host(platform)
            env = dict(os.environ)
            if platform == "win64":
                wine = wine_command()
                if wine is None:
                    raise HostError("wine64 is not installed (Debian package wine64): the win64 binary cannot run here")
                args[0] = "Z:" + str(binary).replace("/", "\\")
                command = [wine, str(exe), *args]
                env.update(WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=", **wine_environment())
            else:
                command = [str(exe), *args]
            try:
                done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=env)
            except subprocess.TimeoutExpired as exc:
                raise HostError(f"the C host did not finish within {timeout:g} s") from exc
            names_by_vr = {vr: name for name, (vr, _, _) in info.items()}
            return _parse(done.returncode, done.stdout, names_by_vr)


@dataclass
class TimingResult:
    """fmu_bench's figures: ns per step of fmi*DoStep alone and of set + step + get (minimum and
    median over the rounds), and the outputs after the last step; with ``paced`` the CPU ns
    of set + step + get per step taken after a sleep of one step (mean, median)."""

    do_step_ns: tuple[float, float]
    io_ns: tuple[float, float]
    outputs: dict[str, float]
    paced_ns: tuple[float, float] | None = None


def time_steps(fmu: Path, *, steps: int = 500, rounds: int = 10, step_size: float = 0.01,
               start_values: dict | None = None, inputs: dict | None = None,
               outputs: list[str] | None = None, tolerance: float | None = None,
               paced: int = 0, timeout: float = 300.0) -> TimingResult:
    """Time the FMU's linux64 binary in the plain C harness csrc/host/fmu_bench.c: ``rounds``
    rounds of ``steps`` fmi*DoStep calls, each followed by a round of the runner's step (set
    ``inputs``, do the step, get ``outputs``); then ``paced`` runner steps, each after a sleep
    of ``step_size``, timed by the thread's CPU clock. ``tolerance`` None: the
    DefaultExperiment's."""
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
        fmi = "2" if root.get("fmiVersion", "").startswith("2") else "3"
        guid = root.get("guid") if fmi == "2" else root.get("instantiationToken")
        identifier = root.find("CoSimulation").get("modelIdentifier")
        member = f"binaries/{'linux64' if fmi == '2' else 'x86_64-linux'}/{identifier}.so"
        if member not in zf.namelist():
            raise HostError(f"{fmu.name} has no {member}")
        variables = list(root.iter("ScalarVariable")) if fmi == "2" else list(root.find("ModelVariables"))
        info = {}
        for v in variables:
            kind = (next((c.tag for c in v if c.tag in ("Real", "Boolean")), "?") if fmi == "2"
                    else {"Float64": "Real"}.get(v.tag, v.tag))
            info[v.get("name")] = (int(v.get("valueReference")), kind)
        experiment = root.find("DefaultExperiment")
        if tolerance is None and experiment is not None and experiment.get("tolerance"):
            tolerance = float(experiment.get("tolerance"))
        with temporary_folder("kaxan-host-") as tmp:
            binary = Path(tmp) / Path(member).name
            binary.write_bytes(zf.read(member))
            args = [str(binary), fmi, guid, repr(step_size), str(steps), str(rounds)]
            for flags, values in ((("--real", "--bool"), start_values), (("--in", "--inb"), inputs)):
                for name, value in (values or {}).items():
                    if name not in info:
                        raise HostError(f"{fmu.name} has no variable {name!r}")
                    vr, kind = info[name]
                    if kind == "Boolean":
                        args += [flags[1], f"{vr}={int(bool(value))}"]
                    elif kind == "Real":
                        args += [flags[0], f"{vr}={float(value)!r}"]
                    else:
                        raise HostError(f"fmu_bench sets only Real and Boolean values, not {name} ({kind})")
            names_by_vr = {}
            for name in outputs or []:
                args += ["--out", str(info[name][0])]
                names_by_vr[info[name][0]] = name
            if tolerance is not None:
                args += ["--tolerance", repr(tolerance)]
            if paced:
                args += ["--paced", str(int(paced))]
            exe = compile_host("linux64", BENCH_SOURCE)
            try:
                done = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=timeout)
            except subprocess.TimeoutExpired as exc:
                raise HostError(f"fmu_bench did not finish within {timeout:g} s") from exc
    figures, values = {}, {}
    for line in done.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] in ("dostep_ns", "io_ns", "paced_ns"):
            figures[parts[0]] = (float(parts[1]), float(parts[2]))
        elif len(parts) == 3 and parts[0] == "out":
            values[names_by_vr.get(int(parts[1]), parts[1])] = float(parts[2])
    if done.returncode != 0 or len(figures) != 2 + bool(paced):
        raise HostError(f"fmu_bench failed (exit {done.returncode}): {(done.stdout + done.stderr).strip()[-500:]}")
    return TimingResult(figures["dostep_ns"], figures["io_ns"], values, figures.get("paced_ns"))
