"""One FMI 2.0 co-simulation FMU stepped from Python (fmpy ``FMU2Slave``).

Usage::

    with FMUSession("fmus/KaxanROV.fmu", start_values={"m": 120.0}) as fmu:
        fmu.set_inputs({"V1_cmd": 2.5, "V2_cmd": 2.5, "depth_ref": 5.0})
        fmu.step(0.01)
        z = fmu.get("z")

The FMU is extracted once; names are mapped to value references from its
``modelDescription.xml``; :meth:`FMUSession.reset` re-initialises the same
instance (FMPy's ``efficient_loops.py`` pattern).  Before instantiating,
:func:`check_interface` compares the model description with the interface the
runner needs (:data:`KAXAN_INTERFACE`, the one fixed in SPEC.md), so swapping in
another FMU (``kaxan run --fmu PATH``) fails with a list of every missing or
mistyped variable rather than somewhere inside the loop.
"""
from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

# --------------------------------------------------------------------------------------
# The KaxanROV.fmu interface of SPEC.md: name -> (causality, type)
# --------------------------------------------------------------------------------------
ETA = ("x", "y", "z", "phi", "theta", "psi")
NU = ("u", "v", "w", "p", "q", "r")
NU_DOT = tuple(n + "_dot" for n in NU)
TAU = ("tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N")
FORCES = ("F1", "F2", "F3", "F4")
VOLTAGES = ("V1", "V2", "V3", "V4")
OUTPUTS = ETA + NU + NU_DOT + TAU + FORCES + VOLTAGES

REAL_INPUTS = ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd", "depth_ref", "heading_ref",
               "current_speed", "current_alpha", "current_beta")
BOOLEAN_INPUTS = ("depth_hold", "heading_hold")

PARAMETERS = (
    "m", "Ix", "Iy", "Iz", "xG", "yG", "zG", "xB", "yB", "zB", "rho", "volume",
    "X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot",
    "X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
    "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr",
    "depth_Kp", "depth_Ki", "depth_Kd", "heading_Kp", "heading_Ki", "heading_Kd",
    "x_start", "y_start", "z_start", "phi_start", "theta_start", "psi_start",
    "g", "thruster_T", "pid_Tf", "pid_Ttrack", "pid_umax",
    "r1x", "r1y", "r1z", "r2x", "r2y", "r2z", "r3x", "r3y", "r3z", "r4x", "r4y", "r4z",
)

KAXAN_INTERFACE: dict[str, tuple[str, str]] = {
    **{n: ("input", "Real") for n in REAL_INPUTS},
    **{n: ("input", "Boolean") for n in BOOLEAN_INPUTS},
    **{n: ("output", "Real") for n in OUTPUTS},
    **{n: ("parameter", "Real") for n in PARAMETERS},
}

# Variabilities whose start value may be set before initialisation (FMI 2.0 §2.2.7).
SETTABLE_VARIABILITY = ("fixed", "tunable")


class FMUInterfaceError(ValueError):
    """The FMU does not offer the variables the runner needs."""


class FMUParameterError(ValueError):
    """A start-value override names an unknown, non-settable or out-of-range variable."""


class FMUStepError(RuntimeError):
    """``fmi2DoStep`` returned Discard, Error or Fatal."""

    def __init__(self, time: float, status: int, message: str):
        super().__init__(message)
        self.time = time
        self.status = status


def check_interface(model_description, required: dict[str, tuple[str, str]] = KAXAN_INTERFACE,
                    source: str = "FMU") -> list[str]:
    """Return one line per problem (missing name, wrong causality or type); empty if it fits.

    Causality must match exactly: the loop sets inputs on every step and reads outputs.
    """
    problems = []
    if model_description.coSimulation is None:
        problems.append(f"{source}: no CoSimulation interface (FMI 2.0 co-simulation needed)")
    variables = {v.name: v for v in model_description.modelVariables}
    missing = [n for n in required if n not in variables]
    if missing:
        problems.append(f"{source}: missing {len(missing)} variable(s): {', '.join(missing)}")
    for name, (causality, vtype) in required.items():
        v = variables.get(name)
        if v is None:
            continue
        if v.type != vtype:
            problems.append(f"{source}: {name} is {v.type}, expected {vtype}")
        if v.causality != causality:
            problems.append(f"{source}: {name} has causality {v.causality}, expected {causality}")
    return problems


def check_start_values(model_description, values: dict[str, float],
                       where: str = "start values") -> list[str]:
    """Check overrides against the model description: known, settable, within [min, max]."""
    problems = []
    variables = {v.name: v for v in model_description.modelVariables}
    for name, value in values.items():
        v = variables.get(name)
        if v is None:
            problems.append(f"{where}: {name}: no such variable in {model_description.modelName}")
            continue
        if v.causality != "parameter" or v.variability not in SETTABLE_VARIABILITY:
            problems.append(f"{where}: {name}: not a tunable parameter "
                            f"(causality={v.causality}, variability={v.variability})")
            continue
        if v.type in ("Real", "Integer", "Enumeration"):
            integer = v.type != "Real"
            if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
                want = "an integer" if integer else "a number"
                problems.append(f"{where}: {name}: expected {want}, got {value!r}")
                continue
            if not math.isfinite(value):
                problems.append(f"{where}: {name}: {value} is not finite")
                continue
            lo = float(v.min) if v.min is not None else -math.inf
            hi = float(v.max) if v.max is not None else math.inf
            if not lo <= value <= hi:
                problems.append(f"{where}: {name} = {value} outside [{v.min}, {v.max}]")
        elif v.type == "Boolean" and not isinstance(value, bool):
            problems.append(f"{where}: {name}: expected true/false, got {value!r}")
    return problems


@dataclass
class _Ref:
    vr: int
    type: str


class FMUSession:
    """An extracted, instantiated FMU2Slave with name-based access (see module docstring)."""

    def __init__(self, path: str | Path, step_size: float | None = None,
                 start_values: dict[str, float] | None = None,
                 required: dict[str, tuple[str, str]] | None = KAXAN_INTERFACE,
                 tolerance: float | None = None, instance_name: str = "kaxan"):
        from fmpy import extract, read_model_description

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"FMU not found: {self.path}")
        self.model_description = read_model_description(str(self.path))
        md = self.model_description
        if required:
            problems = check_interface(md, required, source=str(self.path))
            if problems:
                raise FMUInterfaceError(
                    f"{self.path} does not offer the interface the runner needs "
                    f"(SPEC.md):\n  " + "\n  ".join(problems))
        elif md.coSimulation is None:
            raise FMUInterfaceError(f"{self.path}: no CoSimulation interface")
        self.start_values = dict(start_values or {})
        problems = check_start_values(md, self.start_values)
        if problems:
            raise FMUParameterError("\n".join(problems))
        self.step_size = step_size
        if tolerance is None and md.defaultExperiment is not None and md.defaultExperiment.tolerance:
            tolerance = float(md.defaultExperiment.tolerance)   # as fmpy.simulate_fmu does
        self.tolerance = tolerance
        self._refs = {v.name: _Ref(v.valueReference, v.type) for v in md.modelVariables}
        self._unzipdir = extract(str(self.path))
        self._fmu = None
        self.time = 0.0
        self._instance_name = instance_name
        try:
            self._instantiate()
        except Exception:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            raise

    # -- lifecycle -------------------------------------------------------------------
    def _instantiate(self) -> None:
        from fmpy.fmi2 import FMU2Slave

        md = self.model_description
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._unzipdir,
                              modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=self._instance_name)
        self._fmu.instantiate()
        self._initialize()

    def _initialize(self) -> None:
        self._fmu.setupExperiment(tolerance=self.tolerance, startTime=0.0)
        self._apply(self.start_values)
        self._fmu.enterInitializationMode()
        self._fmu.exitInitializationMode()
        self.time = 0.0
        self._grid_t0, self._grid_h, self._grid_k = 0.0, None, 0

    def reset(self, start_values: dict[str, float] | None = None) -> None:
        """fmi2Reset and initialise again (optionally with new start values), t = 0."""
        if start_values is not None:
            problems = check_start_values(self.model_description, start_values)
            if problems:
                raise FMUParameterError("\n".join(problems))
            self.start_values = dict(start_values)
        self._fmu.reset()
        self._initialize()

    def close(self) -> None:
        """Terminate, free the instance and delete the extracted files (idempotent)."""
        if self._fmu is not None:
            try:
                self._fmu.terminate()
            except Exception:  # an instance in Error state may refuse; still free it
                pass
            try:
                self._fmu.freeInstance()
            except Exception:
                pass
            self._fmu = None
        if self._unzipdir:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def __enter__(self) -> "FMUSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- values ----------------------------------------------------------------------
    def refs(self, names) -> list[int]:
        return [self._refs[n].vr for n in names]

    def has(self, name: str) -> bool:
        return name in self._refs

    def _apply(self, values: dict) -> None:
        reals = [(self._refs[n].vr, float(v)) for n, v in values.items()
                 if self._refs[n].type == "Real"]
        bools = [(self._refs[n].vr, bool(v)) for n, v in values.items()
                 if self._refs[n].type == "Boolean"]
        ints = [(self._refs[n].vr, int(v)) for n, v in values.items()
                if self._refs[n].type in ("Integer", "Enumeration")]
        if reals:
            self._fmu.setReal([r for r, _ in reals], [v for _, v in reals])
        if bools:
            self._fmu.setBoolean([r for r, _ in bools], [v for _, v in bools])
        if ints:
            self._fmu.setInteger([r for r, _ in ints], [v for _, v in ints])

    def set_inputs(self, values: dict) -> None:
        """Set inputs by name; a non-finite Real is refused (ValueError) before the FMU sees it."""
        for n, v in values.items():
            if n not in self._refs:
                raise KeyError(f"{self.path.name} has no variable {n!r}")
            if self._refs[n].type == "Real" and not math.isfinite(float(v)):
                raise ValueError(f"refusing non-finite input {n} = {v}")
        self._apply(values)

    def get_reals(self, names) -> list[float]:
        return self._fmu.getReal(self.refs(names))

    def get(self, name: str):
        ref = self._refs[name]
        if ref.type == "Boolean":
            return bool(self._fmu.getBoolean([ref.vr])[0])
        if ref.type in ("Integer", "Enumeration"):
            return self._fmu.getInteger([ref.vr])[0]
        return self._fmu.getReal([ref.vr])[0]

    def reader(self, names):
        """A fast getter of many Reals: ``read = fmu.reader(OUTPUTS); values = read()``."""
        vrs = self.refs(names)
        get_real = self._fmu.getReal
        return lambda: get_real(vrs)

    # -- stepping --------------------------------------------------------------------
    def step(self, h: float | None = None) -> float:
        """Advance one communication step from self.time; return the new time.

        Raises :class:`FMUStepError` if the FMU answers Discard, Error or Fatal.
        """
        from fmpy.fmi1 import FMICallException

        h = self.step_size if h is None else h
        try:
            self._fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        except FMICallException as exc:
            label = {2: "Discard", 3: "Error", 4: "Fatal"}.get(exc.status, str(exc.status))
            raise FMUStepError(self.time, exc.status,
                               f"fmi2DoStep at t = {self.time:.6g} s (h = {h} s) returned "
                               f"{label}") from exc
        # t = t_base + k*h on a constant step (no round-off accumulation over long runs)
        if h != self._grid_h:
            self._grid_t0, self._grid_h, self._grid_k = self.time, h, 0
        self._grid_k += 1
        self.time = self._grid_t0 + self._grid_k * h
        return self.time
