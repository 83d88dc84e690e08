"""Fast FMU (issue 11): the speed patches of `kaxan build` change no bit of what an importer sees,
evaluate the model once per change instead of once per value read, fail the build when rumoca's
code changes shape, and the shipped binaries use no CPU-specific instructions.

The reference is a build of the same Modelica sources without the speed patches
(kaxan.runner.build.command.build_reference), made here with rumoca (skipped without it); speed
itself is measured by `kaxan bench --only fmu_speed`, not here.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from kaxan.runner.build import command as build, patches
from kaxan.runner.fmi.session import OUTPUTS, FMUSession, fmi2_type
from kaxan.runner.live.app import INPUT_NAMES

REPO = build.REPO
SHIPPED = {"2.0": REPO / "fmus" / "KaxanROV.fmu", "3.0": REPO / "fmus" / "KaxanROV-fmi3.fmu"}
SPEED_PATCHES = ("settle-cache", "derivative-reuse", "last-stage-settle", "batch-record", "dense-record",
                 "refresh-in-place")
# inputs the tests drive, with the range of their random values
INPUT_RANGES = {"V1_cmd": (-5, 5), "V2_cmd": (-5, 5), "V3_cmd": (-5, 5), "V4_cmd": (-5, 5),
                "depth_ref": (0, 40), "heading_ref": (-3, 3), "current_speed": (0, 1),
                "current_alpha": (-0.5, 0.5), "current_beta": (-3, 3), "thruster2_efficiency": (0, 1),
                "depth_bias": (-1, 1), "attach_Fx": (-20, 20), "tau_ext_N": (-5, 5)}
BOOLEANS = ("depth_hold", "heading_hold", "thruster1_stuck", "thruster4_reversed")
# parameters set before initialisation (random) and one tuned during the run
PARAMETER_RANGES = {"m": (100, 120), "zB": (-0.08, -0.02), "depth_Kp": (20, 120),
                    "heading_Kd": (10, 80), "thruster_T": (0.0, 0.2), "seabed_depth": (4, 30),
                    "contact_stiffness": (1e4, 1e5), "z_start": (0, 3)}
#: a sheared, varying sea current (issue 25): the derivatives then depend on time and depth
SEA = {"profile_points": 3, "profile_depth_1": 1.0, "profile_speed_1": 0.4, "profile_beta_1": 1.2,
       "profile_depth_2": 6.0, "profile_speed_2": 0.2, "profile_depth_3": 20.0, "profile_speed_3": 0.05,
       "current_speed_sigma": 0.1, "current_beta_sigma": 0.4, "current_alpha_sigma": 0.05,
       "current_time_constant": 8.0, "current_seed": 5}


@pytest.fixture(scope="module")
def references(rumoca, tmp_path_factory):
    """{fmi: FMU of the same sources without the speed patches (all the others kept)}."""
    out = tmp_path_factory.mktemp("reference")
    return {fmi: build.build_reference("KaxanROV", out / fmi, rumoca, skip_patches=SPEED_PATCHES, fmi=fmi)
            for fmi in ("2.0", "3.0")}


def _real_names(session: FMUSession, causality: str) -> list[str]:
    return [v.name for v in session.model_description.modelVariables
            if v.causality == causality and fmi2_type(v.type) == "Real"
            and not getattr(v, "dimensions", None)]


def _script(seed: int, steps: int) -> list[tuple]:
    """A random sequence of operations: sets (changed or the same values), steps, reads of
    random sets of variables in random order, a tuned parameter, FMU state save/restore."""
    rng = np.random.default_rng(seed)
    ops, current = [], {}
    for k in range(steps):
        choice = rng.random()
        if choice < 0.25:
            names = rng.choice(list(INPUT_RANGES), size=rng.integers(1, 5), replace=False)
            values = {n: float(rng.uniform(*INPUT_RANGES[n])) for n in names}
            current.update(values)
            ops.append(("set", values))
        elif choice < 0.35 and current:
            ops.append(("set", dict(current)))            # the same values again
        elif choice < 0.40:
            ops.append(("set", {str(rng.choice(BOOLEANS)): bool(rng.random() < 0.5)}))
        elif choice < 0.42:
            ops.append(("set", {"depth_Kd": float(rng.uniform(5, 60))}))   # tunable, during the run
        elif choice < 0.44:
            ops.append(("save",))
        elif choice < 0.46:
            ops.append(("restore",))
        ops.append(("step",))
        for _ in range(int(rng.integers(0, 3))):
            ops.append(("get", int(rng.integers(0, 1 << 30))))
    return ops


def _play(fmu, start: dict, ops: list[tuple]) -> list[np.ndarray]:
    """Run the operations on one FMU; every value read, in order."""
    read_log = []
    with FMUSession(fmu, step_size=0.01, required=None, start_values=start) as s:
        names = _real_names(s, "output") + _real_names(s, "input") + ["depth_Kp", "m"]
        derivatives = [v.name for v in s.model_description.modelVariables if v.derivative is not None
                       and not getattr(v, "dimensions", None)]
        names += derivatives[:6]
        saved = None
        for op in ops:
            if op[0] == "set":
                s.set_values(op[1])
            elif op[0] == "step":
                s.step()
            elif op[0] == "save":
                if saved is not None:
                    s.free_state(saved)
                saved = s.save_state()
            elif op[0] == "restore" and saved is not None:
                s.restore_state(saved)
            elif op[0] == "get":
                rng = np.random.default_rng(op[1])
                picked = list(rng.choice(names, size=int(rng.integers(1, len(names))), replace=True))
                read_log.append(np.array(s.reader(picked)()))
                read_log.append(np.array([s.get(n) for n in picked[:3]]))   # one at a time too
        read_log.append(np.array(s.reader(OUTPUTS)()))
        if saved is not None:
            s.free_state(saved)
    return read_log


@pytest.mark.slow
@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
@pytest.mark.parametrize("seed", [1, 2])
def test_speed_patches_change_no_bit_of_what_is_read(references, fmi, seed):
    rng = np.random.default_rng(100 + seed)
    start = {n: float(rng.uniform(*r)) for n, r in PARAMETER_RANGES.items()}
    start.update({n: float(rng.uniform(*r)) for n, r in INPUT_RANGES.items()}, depth_hold=True)
    if seed == 2:       # the sea of issue 25: explicitly time-dependent derivatives
        start.update(SEA)
    ops = _script(seed, 400)
    patched = _play(SHIPPED[fmi], start, ops)
    unpatched = _play(references[fmi], start, ops)
    assert len(patched) == len(unpatched) > 100
    for a, b in zip(patched, unpatched):
        assert a.tobytes() == b.tobytes()            # bit for bit, every value read
    moved = np.ptp(np.array([r[:6] for r in patched if len(r) >= 6][-50:]), axis=0)
    assert moved.max() > 0                           # and the vehicle did move


def _counts(session: FMUSession) -> tuple[int, int]:
    func = session._fmu.dll.kaxan_evaluation_counts
    func.argtypes, func.restype = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_ulonglong)], None
    counts = (ctypes.c_ulonglong * 2)()
    func(session._fmu.component, counts)
    return counts[0], counts[1]


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_one_settle_per_change_not_per_value_reference(fmi):
    from kaxan.runner.formats.scenario import default_scenario

    inputs = default_scenario("test").all_inputs()
    values = [inputs[n] for n in INPUT_NAMES]
    with FMUSession(SHIPPED[fmi], step_size=0.01) as s:
        set_inputs, read = s.setter(INPUT_NAMES), s.reader(OUTPUTS)
        set_inputs(values)
        for _ in range(300):                          # past the first seconds' transient
            set_inputs(values)
            s.step()
            read()
        settles, evaluations = _counts(s)
        for _ in range(100):                          # the runner's step: set 11, step, get 32
            set_inputs(values)
            s.step()
            read()
        after = _counts(s)
        assert after[0] - settles == 100              # one settle per step, none per value read
        assert after[1] - evaluations <= 100 * 6 + 5  # six stages per step, the first reused
        read(); read(); s.get("z")
        assert _counts(s)[0] == after[0]              # nothing changed: reads are free
        set_inputs(values)
        read()
        assert _counts(s)[0] == after[0]              # the same inputs again: still settled
        s.set_inputs({"depth_ref": 7.0})
        read(); read()
        assert _counts(s)[0] == after[0] + 1          # a changed input: one settle for 64 values


def test_restoring_a_state_reads_the_values_of_then(tmp_path):
    """The cache is part of the instance: a restored state must not show the values cached after it."""
    with FMUSession(SHIPPED["2.0"], step_size=0.01, start_values={"depth_hold": True, "depth_ref": 3.0}) as s:
        read = s.reader(OUTPUTS)
        for _ in range(50):
            s.step()
        before = read()
        state = s.save_state()
        s.set_inputs({"V1_cmd": 4.0})
        for _ in range(20):
            s.step()
        assert read() != before
        s.restore_state(state)
        assert read() == before
        blob = s.serialize_state(state)
        s.step()
        copy = s.deserialize_state(blob, state.time)
        s.restore_state(copy)
        assert read() == before
        s.free_state(copy)
        s.free_state(state)


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_the_binarys_batch_loop_gives_the_interpreted_loops_bits(fmi):
    runs = {}
    for batch in (True, False):
        with FMUSession(SHIPPED[fmi], step_size=0.01, start_values={"depth_hold": True, "V1_cmd": 2.0}) as s:
            assert (s._batch_function() is not None) is True
            record = s.recorder(("z", "psi", "V4", "u_dot"), batch=batch)
            Y = np.empty((700, 4))
            record(Y[:256])
            s.set_inputs({"depth_ref": 2.5})         # a change between batches
            record(Y[256:])
            runs[batch] = Y
            assert s.time == pytest.approx(7.0)
    assert runs[True].tobytes() == runs[False].tobytes()


# ---- anchors: rumoca's code changing shape stops the build ---------------------------------
@pytest.fixture(scope="module")
def raw_sources(rumoca, tmp_path_factory):
    """The normalised, unpatched source FMU (FMI 2.0) and the flat model, as the patches get them."""
    spec = {s.name: s for s in build.read_manifest()}["KaxanROV"]
    flat = build.flat_model(rumoca, spec)
    work = tmp_path_factory.mktemp("raw")
    return build.compile_sources(spec, work, rumoca, "2.0", flat, tuple(patches.patch_names())), flat


def _patch_copy(raw, tmp_path, edit) -> None:
    fmu_dir, flat = raw
    copy = tmp_path / "fmu"
    shutil.copytree(fmu_dir, copy)
    model_c = copy / "sources" / "model.c"
    model_c.write_text(edit(model_c.read_text()))
    patches.apply_patches(copy, "2.0", flat)


@pytest.mark.slow
def test_the_patches_apply_to_rumocas_output(raw_sources, tmp_path):
    _patch_copy(raw_sources, tmp_path, lambda text: text)


@pytest.mark.parametrize("patch, anchor, changed", [
    ("settle-cache", "    if (refresh_algebraics(m) != fmi2OK) return fmi2Error;\n    return m->assertions_initialized",
     "    if (refresh_algebraics(m) != fmi2OK) { return fmi2Error; }\n    return m->assertions_initialized"),
    ("derivative-reuse", "            for (size_t i = 0; i < n; ++i) k[0][i] = k[6][i];\n",
     "            for (size_t i = 0; i < n; ++i) { k[0][i] = k[6][i]; }\n"),
    ("last-stage-settle", "            m->time = s >= 4 && last ? end : t + c[s] * h;\n",
     "            m->time = (s >= 4 && last) ? end : t + c[s] * h;\n"),
    ("dense-record", "        if (error <= 1.0) {\n", "        if (error <= 1.0)\n        {\n"),
])
@pytest.mark.slow
def test_a_moved_anchor_fails_the_build_naming_the_patch(raw_sources, tmp_path, patch, anchor, changed):
    with pytest.raises(patches.PatchError, match=rf"patch '{patch}' \(FMI 2.0\).*rumoca's generated code changed shape"):
        _patch_copy(raw_sources, tmp_path, lambda text: text.replace(anchor, changed))


@pytest.mark.slow
def test_an_algebraic_loop_stops_the_settle_cache(rumoca, tmp_path):
    """The implicit eq. 2.18 (a 6x6 coupled block rumoca projects) cannot be cached bit-exactly."""
    from kaxan.runner.bench.fmu import implicit_rigid_body

    spec = {s.name: s for s in build.read_manifest()}["KaxanROV"]
    root = tmp_path / "repo"
    package = root / spec.package_dir.relative_to(REPO)
    shutil.copytree(spec.package_dir, package)
    implicit_rigid_body(package)
    copy = build.FmuSpec(spec.name, spec.model, package / spec.source.name)
    saved, build.REPO = build.REPO, root
    try:
        with pytest.raises(build.BuildError, match=r"patch 'settle-cache'.*algebraic loop"):
            build.compile_sources(copy, tmp_path / "work", rumoca, "2.0")
    finally:
        build.REPO = saved


# ---- no CPU-specific code in the shipped binaries ---------------------------------------------
def test_no_cpu_specific_flags_or_instructions(tmp_path):
    from kaxan.runner.build import binaries

    for platform in binaries.PLATFORMS.values():
        assert not [f for f in platform.flags if f.startswith(("-march", "-mtune", "-mcpu", "-mavx", "-mfma"))]
    objdump = shutil.which("objdump")
    if objdump is None:
        pytest.skip("objdump (binutils) not installed")
    path = tmp_path / "KaxanROV.so"
    with zipfile.ZipFile(SHIPPED["2.0"]) as zf:
        path.write_bytes(zf.read("binaries/linux64/KaxanROV.so"))
    text = subprocess.run([objdump, "-d", str(path)], capture_output=True, text=True, check=True).stdout
    assert "%xmm" in text                                # SSE2, the x86-64 baseline
    assert "%ymm" not in text and "%zmm" not in text     # no AVX / AVX-512
    assert "vfmadd" not in text                          # no fused multiply-add
