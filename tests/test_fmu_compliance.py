"""FMUs that load in every FMI tool (issue 12): libm, the plain-C host, win64, log messages,
an explanation for every fmi2Error, parameters that are tunable only where changing them acts,
and patches that refuse rumoca output whose shape changed."""
from __future__ import annotations

import ctypes
import math
import shutil
import zipfile
from pathlib import Path

import pytest

from kaxan.runner.build import binaries, command as build, patches
from kaxan.runner.crosscheck import chost

REPO = build.REPO
SHIPPED = [(REPO / "fmus" / build.fmu_filename(s.name, fmi), fmi)
           for s in build.read_manifest() for fmi in s.fmi]
IDS = [p.name for p, _ in SHIPPED]
KAXAN = REPO / "fmus" / "KaxanROV.fmu"
KAXAN3 = REPO / "fmus" / "KaxanROV-fmi3.fmu"
# holds on, small set-point errors (no saturation), thrust and a current: every tunable
# parameter of the vehicle and of the unsaturated PIDs moves the outputs
LIVELY = dict(depth_hold=True, heading_hold=True, z_start=1.0, depth_ref=1.1, heading_ref=0.05,
              V1_cmd=2.5, V2_cmd=2.5, current_speed=0.5, current_alpha=0.2, current_beta=1.0)


def _binaries(fmu: Path, fmi: str):
    """(platform name, member path) of every binary the FMU should carry."""
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
    identifier = fmu.name.removesuffix(".fmu").removesuffix("-fmi3")
    for name, platform in binaries.PLATFORMS.items():
        member = f"binaries/{platform.folder(fmi)}/{identifier}{platform.suffix}"
        assert member in names, f"{fmu.name} lacks {member}"
        yield name, member


@pytest.mark.parametrize("fmu,fmi", SHIPPED, ids=IDS)
def test_every_binary_exports_the_api_and_links_what_it_needs(fmu, fmi, tmp_path):
    for name, member in _binaries(fmu, fmi):
        if name == "win64" and shutil.which("x86_64-w64-mingw32-objdump") is None:
            pytest.skip("x86_64-w64-mingw32-objdump missing (Debian binutils-mingw-w64-x86-64)")
        with zipfile.ZipFile(fmu) as zf:
            binary = tmp_path / Path(member).name
            binary.write_bytes(zf.read(member))
        assert binaries.check_binary(binary, fmi) == []
        needed = binaries.needed_libraries(binary)
        if name == "linux64":
            assert any(n.startswith("libm.so") for n in needed), needed
        else:
            assert needed <= {"kernel32.dll", "msvcrt.dll"}, needed


@pytest.mark.parametrize("fmu,fmi", SHIPPED, ids=IDS)
def test_c_host_without_libm_loads_and_steps_every_linux_binary(fmu, fmi):
    """The host links no libm and checks /proc/self/maps before dlopen(RTLD_NOW)."""
    host = chost.compile_host("linux64")
    assert not any(n.startswith("libm") for n in binaries.needed_libraries(host))
    result = chost.run_host(fmu, steps=100)
    assert result.libm_before_load == "no"
    assert result.ok, result.summary()
    assert result.outputs and all(math.isfinite(v) for v in result.outputs.values())


def test_c_host_agrees_with_fmpy_bit_for_bit():
    from kaxan.runner.fmi.session import OUTPUTS, FMUSession

    start = dict(LIVELY)
    result = chost.run_host(KAXAN, steps=150, start_values=start, outputs=list(OUTPUTS))
    assert result.ok, result.summary()
    with FMUSession(KAXAN, step_size=0.01, start_values=start) as session:   # tolerance 1e-6 both
        for _ in range(150):
            session.step()
        expected = dict(zip(OUTPUTS, session.reader(OUTPUTS)()))
    assert result.outputs == expected


def test_the_host_check_fails_for_a_binary_without_libm(tmp_path):
    """Negative control: the same sources linked without -lm do not load in the host."""
    unpacked = tmp_path / "msd"
    with zipfile.ZipFile(REPO / "fmus" / "MassSpringDamper.fmu") as zf:
        zf.extractall(unpacked)
    shutil.rmtree(unpacked / "binaries")
    no_libm = binaries.Platform("linux64", "x86_64-linux", "cc", ".so",
                                ("-std=c99", "-O0", "-fPIC", "-shared"), (), "gcc")
    binaries.compile_binary(unpacked, "MassSpringDamper", "2.0", no_libm)
    broken = tmp_path / "MassSpringDamper.fmu"
    build.write_fmu(unpacked, broken)
    result = chost.run_host(broken, steps=10)
    assert not result.ok
    assert "undefined symbol" in (result.load_error or ""), result.lines
    binary = unpacked / "binaries" / "linux64" / "MassSpringDamper.so"
    assert any("not linked against libm" in p for p in binaries.check_binary(binary, "2.0"))


@pytest.mark.slow
@pytest.mark.skipif(chost.wine_command() is None, reason="wine64 is not installed (Debian package wine64)")
@pytest.mark.parametrize("fmu", [KAXAN, KAXAN3], ids=lambda p: p.name)
def test_wine_runs_the_win64_binary_like_the_linux_one(fmu):
    if shutil.which("x86_64-w64-mingw32-gcc") is None:
        pytest.skip("mingw-w64 missing (Debian gcc-mingw-w64-x86-64-win32): no Windows host")
    runs = {p: chost.run_host(fmu, steps=100, start_values=LIVELY, platform=p, state=True)
            for p in ("linux64", "win64")}
    for platform, result in runs.items():
        assert result.ok, f"{platform}: {result.summary()}"
        assert result.state_identical and result.serialized_identical, platform
    for name, value in runs["linux64"].outputs.items():
        assert runs["win64"].outputs[name] == pytest.approx(value, rel=1e-12, abs=1e-14), name


# ---- log messages --------------------------------------------------------------------------
class Fmi2Log:
    """An fmpy FMU2Slave whose logger records (instance name, status, category, message)."""

    def __init__(self, fmu: Path, name: str = "rov-under-test", logging_on: bool = False, guid=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy import calloc, free

        self.messages: list[tuple[str, int, str, str]] = []
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzipped = extract(str(fmu))
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def _log(self, env, name, status, category, message):
        self.messages.append((name.decode(), status, category.decode(), message.decode()))

    def call(self, function, *args) -> tuple[int, list]:
        """(status, messages logged during the call)."""
        from fmpy.fmi1 import FMICallException

        before = len(self.messages)
        try:
            function(*args)
            status = 0
        except FMICallException as exc:
            status = exc.status
        return status, self.messages[before:]

    def initialise(self, tolerance=1e-6):
        self.fmu.setupExperiment(tolerance=tolerance)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzipped, ignore_errors=True)


@pytest.fixture
def fmi2log():
    made = []

    def make(*args, **kwargs):
        made.append(Fmi2Log(*args, **kwargs))
        return made[-1]
    yield make
    for f in made:
        f.close()


def test_every_fmi2_error_logs_one_message_naming_the_call_and_the_reason(fmi2log):
    f = fmi2log(KAXAN)
    fmu, vr = f.fmu, f.vr
    before_init = [
        (fmu.doStep, (0.0, 0.01), "fmi2DoStep is not allowed in state Instantiated"),
        (fmu.getReal, ([vr["z"]],), "fmi2GetReal: no values before fmi2EnterInitializationMode"),
        (fmu.exitInitializationMode, (), "fmi2ExitInitializationMode is not allowed"),
    ]
    for function, args, expected in before_init:
        status, messages = f.call(function, *args)
        assert status == 3 and len(messages) == 1, (expected, messages)
        assert expected in messages[0][3], messages
    f.initialise()
    after_init = [
        (fmu.setReal, ([vr["x_start"]], [1.0]), "x_start (value reference"),
        (fmu.setReal, ([vr["z"]], [1.0]), "z (value reference"),
        (fmu.setReal, ([vr["V1_cmd"]], [math.nan]), "the value for V1_cmd is not a valid Real"),
        (fmu.getReal, ([99999],), "no variable has value reference 99999"),
        (fmu.getReal, ([vr["depth_hold"]],), "(depth_hold) is a Boolean variable, not Real"),
        (fmu.doStep, (1.0, 0.01), "currentCommunicationPoint = 1 s, but the FMU is at t = 0 s"),
        (fmu.doStep, (0.0, -0.01), "communicationStepSize -0.01"),
        (fmu.setupExperiment, (), "fmi2SetupExperiment is not allowed in state Step Complete"),
        (fmu.fmi2CancelStep, (fmu.component,), "fmi2CancelStep is not supported"),
        (fmu.setDebugLogging, (True, ["bogus"]), "unknown log category 'bogus'"),
    ]
    for function, args, expected in after_init:
        status, messages = f.call(function, *args)
        assert status == 3, expected
        assert len(messages) == 1 and expected in messages[0][3], (expected, messages)
        name, level, category, _ = messages[0]
        assert (name, level, category) == ("rov-under-test", 3, "error")
    declared = {c.name for c in f.md.logCategories}
    assert {m[2] for m in f.messages} <= declared == {"error", "projection", "step"}
    assert fmu.getReal([vr["z"]])[0] == 0.0      # the refused calls changed nothing


def test_a_wrong_guid_is_explained_through_the_callers_logger(fmi2log):
    from fmpy.fmi2 import FMU2Slave

    f = fmi2log(KAXAN)          # for its logger and extracted files
    stranger = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=f.unzipped,
                         modelIdentifier="KaxanROV", instanceName="stranger")
    with pytest.raises(Exception, match="Failed to instantiate"):
        stranger.instantiate(callbacks=f.callbacks)
    name, status, category, text = f.messages[-1]
    assert (name, status, category) == ("stranger", 3, "error")
    assert "GUID does not match" in text and f.md.guid in text


def test_logging_on_per_category_is_honoured(fmi2log):
    """Debug messages ("step": a communication step that needed > 100 substeps) appear only
    while loggingOn is set for their category; errors always do."""
    def long_step(f):
        f.fmu.setReal([f.vr["depth_ref"]], [20.0])
        f.fmu.setBoolean([f.vr["depth_hold"]], [True])
        return f.call(f.fmu.doStep, 0.0, 20.0)

    quiet = fmi2log(KAXAN, name="quiet")
    quiet.initialise(tolerance=1e-10)
    status, messages = long_step(quiet)
    assert status == 0 and messages == []
    loud = fmi2log(KAXAN, name="loud", logging_on=True)
    loud.initialise(tolerance=1e-10)
    status, messages = long_step(loud)
    assert status == 0 and [m[2] for m in messages] == ["step"], messages
    assert messages[0][0] == "loud" and "substep attempts" in messages[0][3]
    selective = fmi2log(KAXAN, name="selective")
    assert selective.call(selective.fmu.setDebugLogging, True, ["projection"])[0] == 0
    selective.initialise(tolerance=1e-10)
    assert long_step(selective) == (0, [])
    assert selective.call(selective.fmu.setDebugLogging, True, ["step"])[0] == 0
    status, messages = selective.call(selective.fmu.doStep, 20.0, 20.0)
    assert status == 0 and [m[2] for m in messages] == ["step"]


def test_fmi3_errors_are_explained_too():
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(KAXAN3))
    unzipped = extract(str(KAXAN3))
    messages = []
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="KaxanROV", instanceName="r3")
    fmu.instantiate(logMessage=lambda env, status, category, message: messages.append(
        (status, category.decode(), message.decode())))
    try:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        for call, expected in ((lambda: fmu.setFloat64([vr["x_start"]], [1.0]), "x_start (value reference"),
                               (lambda: fmu.doStep(0.5, 0.01), "currentCommunicationPoint = 0.5 s"),
                               (lambda: fmu.getClock([1]), "fmi3GetClock is not supported")):
            before = len(messages)
            with pytest.raises(FMICallException):
                call()
            assert len(messages) == before + 1 and expected in messages[-1][2], messages[before:]
            assert messages[-1][:2] == (3, "error")
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)


# ---- which parameters are tunable ---------------------------------------------------------
# The outputs and the two PID integrals: with a saturated or disabled PID only its integral
# shows a change of its limit, anti-windup or tracking at once.
INTEGRALS = ("vehicle.depthControl.controller.I", "vehicle.headingControl.controller.I")


def _outputs_after(fmu: Path, start: dict, change: dict | None) -> list[float]:
    from kaxan.runner.fmi.session import OUTPUTS, FMUSession

    with FMUSession(fmu, step_size=0.01, start_values=start) as session:
        for _ in range(100):
            session.step()
        if change:
            session.set_values(change)
        for _ in range(100):
            session.step()
        return session.reader(OUTPUTS + INTEGRALS)()


def _changed(v):
    if v.type == "Boolean":
        return v.start not in ("true", "1", True)
    x = float(v.start)
    lo = float(v.min) if v.min is not None else -math.inf
    hi = float(v.max) if v.max is not None else math.inf
    for candidate in (x * 1.2, x * 0.8, x + 0.05, x - 0.05):
        if candidate != x and lo <= candidate <= hi:
            return candidate
    raise AssertionError(v.name)


def test_start_values_of_the_pose_are_fixed_parameters_and_refused_after_init(fmi2log):
    from fmpy import read_model_description

    pose = {"x_start", "y_start", "z_start", "phi_start", "theta_start", "psi_start"}
    for fmu in (KAXAN, KAXAN3):
        variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
        assert {n for n, v in variables.items() if v.causality == "parameter"
                and v.variability == "fixed"} == pose, fmu.name
    # before initialisation they act: the ROV starts there
    from kaxan.runner.fmi.session import FMUSession

    with FMUSession(KAXAN, step_size=0.01, start_values={"z_start": 3.0, "psi_start": 0.5}) as s:
        assert (s.get("z"), s.get("psi")) == (3.0, 0.5)


@pytest.mark.slow
def test_every_tunable_parameter_acts_when_changed_after_initialisation():
    """Set one parameter of the runner's interface (fmus/KaxanROV.md) after 1 s, step 1 s
    more: the outputs (or the PID integrals) must differ from the run without the change, in
    a condition where that parameter matters."""
    from fmpy import read_model_description

    from kaxan.runner.fmi.session import PARAMETERS

    saturated = dict(LIVELY, heading_ref=2.0, depth_ref=4.0, depth_Ki=5.0)   # both PIDs at the limit
    holds_off = dict(LIVELY, depth_hold=False, heading_hold=False, V3_cmd=4.5, V4_cmd=4.5)
    # where the parameter matters: saturation (limit, anti-windup), holds off (tracking); a
    # thruster's position along its own axis of thrust moves no moment at all
    condition = {"pid_umax": saturated, "pid_antiwindup": saturated, "pid_Ttrack": holds_off}
    along_own_axis = {"r1x", "r2x", "r3y", "r4z"}
    variables = {v.name: v for v in read_model_description(str(KAXAN)).modelVariables}
    names = [n for n in (*PARAMETERS, "pid_antiwindup") if variables[n].variability == "tunable"]
    assert len(names) == len(PARAMETERS) + 1 - 6        # all but the six start values of the pose
    baselines, dead = {}, []
    for name in names:
        if name in along_own_axis:
            continue
        start = condition.get(name, LIVELY)
        if id(start) not in baselines:
            baselines[id(start)] = _outputs_after(KAXAN, start, None)
        if _outputs_after(KAXAN, start, {name: _changed(variables[name])}) == baselines[id(start)]:
            dead.append(name)
    assert dead == []


# ---- patches refuse rumoca output of another shape ----------------------------------------
def test_a_patch_whose_anchor_moved_fails_the_build_naming_it(rumoca, tmp_path):
    spec = next(s for s in build.read_manifest() if s.name == "MassSpringDamper")
    flat = build.flat_model(rumoca, spec)
    fmu_dir = build.run_rumoca(rumoca, spec, tmp_path / "out", "2.0")
    build.normalise(fmu_dir, spec, build.source_hash(spec.package_dir), flat["variables"],
                    build.experiment_annotation(spec))
    model_c = fmu_dir / "sources" / "model.c"
    text = model_c.read_text()
    assert text.count("attempt >= 100000UL") == 1
    model_c.write_text(text.replace("attempt >= 100000UL", "attempt >= 250000UL"))
    with pytest.raises(patches.PatchError) as info:
        patches.apply_patches(fmu_dir, "2.0", flat)
    message = str(info.value)
    assert "substep-budget" in message and "sources/model.c" in message and "changed shape" in message


def test_init_only_parameters_come_from_the_flat_model(rumoca):
    spec = next(s for s in build.read_manifest() if s.name == "KaxanROV")
    found = {n for n in patches.init_only_parameters(build.flat_model(rumoca, spec)) if "." not in n}
    assert found == {"x_start", "y_start", "z_start", "phi_start", "theta_start", "psi_start"}


def test_a_missing_cross_compiler_names_the_debian_package_and_the_way_around(monkeypatch):
    missing = binaries.Platform("win64", "x86_64-windows", "no-such-mingw-gcc", ".dll", (), (),
                                "gcc-mingw-w64-x86-64-win32")
    with pytest.raises(binaries.BinaryError) as info:
        binaries.compiler_for(missing)
    assert "gcc-mingw-w64-x86-64-win32" in str(info.value) and "--platforms linux64" in str(info.value)


def test_kaxan_build_refuses_an_unknown_platform(capsys):
    from kaxan.runner.cli import main

    assert main(["build", "--check", "--no-rumoca", "--platforms", "linux64,amiga"]) == 2   # bad input
    assert "unknown platform(s) amiga" in capsys.readouterr().err
