"""One FMI 2.0 or 3.0 co-simulation FMU stepped from Python (fmpy ``FMU2Slave`` / ``FMU3Slave``).

Usage::

    with FMUSession("fmus/KaxanROV.fmu", start_values={"m": 120.0}) as fmu:
        fmu.set_inputs({"V1_cmd": 2.5, "V2_cmd": 2.5, "depth_ref": 5.0})   # by name
        fmu.step(0.01)
        z = fmu.get("z")

    # hot loops: value references resolved once, one FMI call per type
    set_u = fmu.setter(("V1_cmd", "depth_ref", "depth_hold"))   # Real, Integer, Boolean
    read_y = fmu.reader(("x", "z", "psi"))                      # -> list of floats
    for k in range(n):
        set_u((2.5, 5.0, True))
        fmu.step()                                              # t_k = t0 + k*h
        y = read_y()

    fmu.reset({"depth_Kp": 80.0})     # fmi2Reset + new start values, same instance

    # FMU state (canGetAndSetFMUstate): a checkpoint to go back to, bit-identically
    state = fmu.save_state()          # FMUState: the FMU's own state + the session's clock
    fmu.step(); fmu.restore_state(state)
    blob = fmu.serialize_state(state) # bytes; fmu2.restore_state(fmu2.deserialize_state(blob))
    fmu.free_state(state)

    # batch runs (kaxan sweep): n steps recorded into a numpy array in one call
    record = fmu.recorder(("z", "V4"))
    Y = numpy.empty((n + 1, 2)); Y[0] = fmu.reader(("z", "V4"), numpy=True)()
    record(Y[1:])                     # t_k = t0 + k*h, outputs after step k in Y[k]

The FMU is opened by :mod:`kaxan.runner.fmi.archive` (entries, model description and
binary checked, the binary probed in a child process) and extracted once; names are mapped to value references from its
``modelDescription.xml``; :meth:`FMUSession.reset` re-initialises the same
instance (FMPy's ``efficient_loops.py`` pattern) and :meth:`FMUSession.reinstantiate`
frees and re-creates it (after an error, when the FMU need not accept a reset).
The session is generic: with ``required=None`` it runs any co-simulation FMU, FMI 2.0 or
3.0 (the FMI 3.0 types Float64, Int32, ... count as Real, Integer, ... in the interface
checks, so ``kaxan run --fmu fmus/KaxanROV-fmi3.fmu`` works like the FMI 2.0 FMU).
With ``required=KAXAN_INTERFACE`` (the default) :func:`require_interface`
first compares the model description with the interface the runner needs
(the variables of fmus/KaxanROV.md), so swapping in another FMU
(``kaxan run --fmu PATH``) fails with a list of every missing or mistyped
variable rather than somewhere inside the loop.
"""
from __future__ import annotations

import ctypes
import math
from functools import partial
import operator
import shutil
from dataclasses import dataclass
from collections import deque
from pathlib import Path

from ..common.errors import InputError, ModelError

# --------------------------------------------------------------------------------------
# The KaxanROV.fmu interface (fmus/KaxanROV.md): name -> (causality, type)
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

# Contact and fault injection (fmus/KaxanROV.md "Contact", "Faults"): used when an FMU has them,
# so an FMU built before them still flies.
CONTACT_OUTPUTS = ("altitude", "seabed_force", "seabed_contact",
                   "structure_clearance", "structure_force", "structure_contact")
FAULT_REAL_INPUTS = (tuple(f"thruster{i}_efficiency" for i in range(1, 5))
                     + ("depth_bias", "heading_bias"))
FAULT_BOOLEAN_INPUTS = (tuple(f"thruster{i}_stuck" for i in range(1, 5))
                        + tuple(f"thruster{i}_reversed" for i in range(1, 5)))
KAXAN_OPTIONAL: dict[str, tuple[str, str]] = {
    **{n: ("output", "Real") for n in CONTACT_OUTPUTS},
    **{n: ("input", "Real") for n in FAULT_REAL_INPUTS},
    **{n: ("input", "Boolean") for n in FAULT_BOOLEAN_INPUTS},
}

# Variabilities whose start value may be set before initialisation (FMI 2.0 §2.2.7).
SETTABLE_VARIABILITY = ("fixed", "tunable")

# FMI 3.0 variable types -> the FMI 2.0 type names the interface and the setters use.
_FMI2_TYPE = {"Float64": "Real", "Float32": "Real", "Int8": "Integer", "UInt8": "Integer",
              "Int16": "Integer", "UInt16": "Integer", "Int32": "Integer", "UInt32": "Integer",
              "Int64": "Integer", "UInt64": "Integer"}


def fmi2_type(vtype: str) -> str:
    """An FMI 3.0 type as its FMI 2.0 name (Float64 -> Real, Int32 -> Integer); others as is."""
    return _FMI2_TYPE.get(vtype, vtype)


def is_fmi3(model_description) -> bool:
    return str(model_description.fmiVersion).startswith("3")


class FMUInterfaceError(InputError, ValueError):
    """The FMU does not offer the variables the runner needs."""


class FMUParameterError(InputError, ValueError):
    """A start-value override names an unknown, non-settable or out-of-range variable."""


class FMUInitError(ModelError, RuntimeError):
    """Instantiation or initialisation failed; ``stage`` names the FMI call
    (instantiate, setupExperiment, set start values, enterInitializationMode,
    exitInitializationMode).  The message reads "<stage> failed: <reason>"."""

    def __init__(self, stage: str, reason: str):
        super().__init__(f"{stage} failed: {reason}")
        self.stage = stage


class FMUStateError(RuntimeError):
    """Saving, restoring or (de)serializing the FMU state failed or is not supported."""


class FMUStepError(ModelError, RuntimeError):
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
        problems.append(f"{source}: no CoSimulation interface (FMI 2.0 or 3.0 co-simulation needed)")
    variables = {v.name: v for v in model_description.modelVariables}
    missing = [n for n in required if n not in variables]
    if missing:
        problems.append(f"{source}: missing {len(missing)} variable(s): {', '.join(missing)}")
    for name, (causality, vtype) in required.items():
        v = variables.get(name)
        if v is None:
            continue
        if fmi2_type(v.type) != vtype:
            problems.append(f"{source}: {name} is {v.type}, expected {vtype}")
        if v.causality != causality:
            problems.append(f"{source}: {name} has causality {v.causality}, expected {causality}")
    return problems


def require_interface(model_description, source: str = "FMU",
                      required: dict[str, tuple[str, str]] = KAXAN_INTERFACE) -> None:
    """Raise :class:`FMUInterfaceError` listing every missing or mistyped variable."""
    problems = check_interface(model_description, required, source=source)
    if problems:
        raise FMUInterfaceError(
            f"{source} does not offer the interface the runner needs (the variables of "
            "fmus/KaxanROV.md):\n  " + "\n  ".join(problems))


def check_start_values(model_description, values: dict[str, float],
                       where: str = "start values", inputs: bool = False) -> list[str]:
    """Check overrides against the model description: known, settable, within [min, max].

    Settable are tunable/fixed parameters and, with ``inputs=True``, inputs (FMI 2.0
    lets an input's start value be set before initialisation, as the sweep does).
    """
    problems = []
    variables = {v.name: v for v in model_description.modelVariables}
    for name, value in values.items():
        v = variables.get(name)
        if v is None:
            problems.append(f"{where}: {name}: no such variable in {model_description.modelName}")
            continue
        is_input = inputs and v.causality == "input"
        if not is_input and (v.causality != "parameter" or v.variability not in SETTABLE_VARIABILITY):
            problems.append(f"{where}: {name}: not a tunable parameter"
                            + (" or input" if inputs else "")
                            + f" (causality={v.causality}, variability={v.variability})")
            continue
        vtype = fmi2_type(v.type)
        if vtype in ("Real", "Integer", "Enumeration"):
            integer = vtype != "Real"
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
        elif vtype == "Boolean" and not isinstance(value, bool):
            problems.append(f"{where}: {name}: expected true/false, got {value!r}")
    return problems



_WARNING = 1   # fmi2Warning / fmi3Warning: above it a call failed (Discard, Error, Fatal)


class _RecordStopped(Exception):
    """A recorder loop stopped at a failing call (function, status, steps taken)."""

    def __init__(self, function: str, status: int, steps: int):
        super().__init__(function, status, steps)
        self.function, self.status, self.steps = function, status, steps


_INTEGER_TYPES = ("Integer", "Enumeration")
_STATUS_LABEL = {2: "Discard", 3: "Error", 4: "Fatal"}


def _kind(vtype: str) -> str:
    """FMI setter family of a variable type: Real, Integer (incl. Enumeration), Boolean, String."""
    vtype = fmi2_type(vtype)
    return "Integer" if vtype in _INTEGER_TYPES else vtype


# The fmpy function behind each setter/getter family, per FMI version. FMI 3.0 calls take the
# number of values after the values (scalars here: the same count).
_SET_FUNCTION = {2: {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Boolean": "fmi2SetBoolean",
                     "String": "fmi2SetString"},
                 3: {"Real": "fmi3SetFloat64", "Integer": "fmi3SetInt32", "Boolean": "fmi3SetBoolean",
                     "String": "fmi3SetString"}}


@dataclass
class FMUState:
    """A saved FMU state (fmi2GetFMUstate / fmi3GetFMUState) with the session's clock."""

    handle: object
    time: float
    grid: tuple


class FMUSession:
    """An extracted, instantiated FMU2Slave with name-based and fast access (see module docstring).

    ``path``             the .fmu file
    ``step_size``        default communication step of :meth:`step`
    ``start_values``     {name: value} set before initialisation: tunable parameters and
                         inputs, each checked against the model description (known,
                         settable, type, [min, max]) -> :class:`FMUParameterError`
    ``required``         interface to require (default :data:`KAXAN_INTERFACE`); ``None``
                         for any co-simulation FMU
    ``tolerance``        fmi2SetupExperiment tolerance; None: the DefaultExperiment's (as
                         fmpy.simulate_fmu does), or with ``default_tolerance=False``
                         none at all (toleranceDefined = false, as libcosim does)
    ``start_time``, ``stop_time``   fmi2SetupExperiment; communication points are
                         ``start_time + k*h``
    ``model_description``   an already read fmpy ModelDescription (not read again)
    ``unzipdir``         extract into this directory (kept on close: the caller owns it)
    ``validate``         False: start values are set as given, unchecked (the sweep
                         records what the FMU makes of e.g. an out-of-range mass)
    ``initialize``       False: instantiate only; the first :meth:`reset` initialises
                         (without fmi2Reset), so a batch of runs, each with its own start
                         values and experiment, starts from a fresh instance

    A failure after fmi2Instantiate raises :class:`FMUInitError` (the instance and the
    extracted files are freed first); a failed step raises :class:`FMUStepError`.
    """

    def __init__(self, path: str | Path, step_size: float | None = None,
                 start_values: dict | None = None,
                 required: dict[str, tuple[str, str]] | None = KAXAN_INTERFACE,
                 tolerance: float | None = None, instance_name: str = "kaxan", *,
                 start_time: float = 0.0, stop_time: float | None = None,
                 model_description=None, unzipdir: str | Path | None = None,
                 default_tolerance: bool = True, validate: bool = True,
                 initialize: bool = True):
        from fmpy.fmi1 import FMICallException

        from .archive import extract, read_model

        self._fmu = None
        self._cfuncs: dict = {}
        self._unzipdir = None
        self._own_unzipdir = unzipdir is None
        self._initialized = False
        self._pristine = False   # instantiated, never initialised (initialize=False)
        self._validate = validate
        self._call_exception = FMICallException
        self.path = Path(path)
        self.log_messages: deque = deque(maxlen=20)   # (status, category, message) from the FMU
        if not self.path.is_file():
            raise FileNotFoundError(f"FMU not found: {self.path}")
        md = self.model_description = (model_description if model_description is not None
                                       else read_model(self.path))
        if required:
            require_interface(md, str(self.path), required)
        elif md.coSimulation is None:
            raise FMUInterfaceError(f"{self.path}: no CoSimulation interface "
                                    "(FMI 2.0 or 3.0 co-simulation needed)")
        self.fmi = 3 if is_fmi3(md) else 2
        self._vars = {v.name: v for v in md.modelVariables}
        self.start_values = self._checked(start_values or {})
        self.step_size = step_size
        if (tolerance is None and default_tolerance and md.defaultExperiment is not None
                and md.defaultExperiment.tolerance):
            tolerance = float(md.defaultExperiment.tolerance)
        self.tolerance = tolerance
        self.start_time = float(start_time)
        self.stop_time = stop_time
        self.time = self.start_time
        self._grid_t0, self._grid_h, self._grid_k = self.start_time, None, 0
        self._instance_name = instance_name
        self._unzipdir = extract(self.path, unzipdir, md)
        try:
            self._instantiate(initialize)
        except Exception:
            self.close()   # free the instance (if any) and the extracted files
            raise

    # -- lifecycle -------------------------------------------------------------------
    def _checked(self, values: dict) -> dict:
        problems = (check_start_values(self.model_description, values, inputs=True)
                    if self._validate else None)
        if problems:
            raise FMUParameterError("\n".join(problems))
        return dict(values)

    def _instantiate(self, initialize: bool = True) -> None:
        md = self.model_description
        try:
            if self.fmi == 3:
                from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

                fmu = FMU3Slave(guid=md.guid, unzipDirectory=self._unzipdir,
                                modelIdentifier=md.coSimulation.modelIdentifier,
                                instanceName=self._instance_name)
                # fmi3DoStep's four output arguments, made once
                self._step_outputs = (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64())
                self._step_refs = tuple(ctypes.byref(x) for x in self._step_outputs)
            else:
                from fmpy.fmi2 import FMU2Slave

                fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._unzipdir,
                                modelIdentifier=md.coSimulation.modelIdentifier,
                                instanceName=self._instance_name)
            fmu.instantiate(**self._instantiate_callbacks())   # raises if NULL (nothing to free)
        except Exception as exc:
            raise FMUInitError("instantiate", self._with_log(str(exc))) from exc
        self._fmu = fmu
        self._cfuncs = {}      # the binary's functions the hot paths call (_cfunc)
        self._pristine = True
        if initialize:
            self._initialize()

    def _instantiate_callbacks(self) -> dict:
        """fmpy instantiate() arguments that route the FMU's log into ``log_messages``."""
        if self.fmi == 2:
            return {"callbacks": self._callbacks()}
        log = self.log_messages

        def log_message(environment, status, category, message):
            try:   # an exception must not cross back into the FMU's C code
                log.append((int(status), (category or b"").decode("utf-8", "replace"),
                            (message or b"").decode("utf-8", "replace").strip()))
            except Exception:
                pass

        self._callback_refs = (log_message,)
        return {"logMessage": log_message}

    def _callbacks(self):
        """fmi2CallbackFunctions whose logger keeps the FMU's messages in ``log_messages``
        (fmpy's default prints them to stdout, where they are lost for the error message)."""
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        log = self.log_messages

        def logger(component, instance, status, category, message):
            try:   # an exception must not cross back into the FMU's C code
                log.append((int(status), (category or b"").decode("utf-8", "replace"),
                            (message or b"").decode("utf-8", "replace").strip()))
            except Exception:
                pass

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(callbacks))   # formats the variadic message in C
        except Exception:
            pass
        self._callback_refs = (callbacks, logger)      # alive as long as the instance
        return callbacks

    def last_error(self) -> str:
        """The FMU's most recent warning/error log messages (empty if it logged none)."""
        worst = [m for st, _, m in self.log_messages if st >= 1 and m]
        return "; ".join(dict.fromkeys(worst[-3:]))

    def _with_log(self, text: str) -> str:
        said = self.last_error()
        return f"{text}; the FMU says: {said}" if said else text

    def _initialize(self) -> None:
        self._initialized = self._pristine = False
        self.log_messages.clear()       # an error message names this run's messages only
        fmu = self._fmu
        stage = "setupExperiment"
        try:
            if self.fmi == 2:
                fmu.setupExperiment(tolerance=self.tolerance, startTime=self.start_time,
                                    stopTime=self.stop_time)
            stage = "set start values"
            if self.start_values:
                self.set_values(self.start_values)
            stage = "enterInitializationMode"
            if self.fmi == 3:   # FMI 3.0: the experiment comes with enterInitializationMode
                fmu.enterInitializationMode(tolerance=self.tolerance, startTime=self.start_time,
                                            stopTime=self.stop_time)
            else:
                fmu.enterInitializationMode()
            stage = "exitInitializationMode"
            fmu.exitInitializationMode()
        except Exception as exc:
            raise FMUInitError(stage, self._with_log(str(exc))) from exc
        self._initialized = True
        self.time = self.start_time
        self._grid_t0, self._grid_h, self._grid_k = self.start_time, None, 0

    def _update_experiment(self, start_values, start_time, stop_time, tolerance) -> None:
        if start_values is not None:
            self.start_values = self._checked(start_values)
        if tolerance is not ...:
            self.tolerance = tolerance
        if start_time is not None:
            self.start_time = float(start_time)
        if stop_time is not ...:
            self.stop_time = stop_time

    def reset(self, start_values: dict | None = None, *, start_time: float | None = None,
              stop_time=..., tolerance=...) -> None:
        """fmi2Reset and initialise again, optionally with new start values / experiment.

        ``start_values`` replaces the previous set (None keeps it); ``start_time``,
        ``stop_time``, ``tolerance`` replace the fmi2SetupExperiment arguments when given
        (None is a value for the last two: not defined).  Time -> start_time.  Setters,
        readers and recorders made earlier stay valid.  An instance never initialised
        (``initialize=False``) is initialised without fmi2Reset.
        """
        self._update_experiment(start_values, start_time, stop_time, tolerance)
        if not self._pristine:
            self._fmu.reset()
        self._initialize()

    def reinstantiate(self, start_values: dict | None = None, *, start_time: float | None = None,
                      stop_time=..., tolerance=...) -> None:
        """Free the instance and create a new one from the extracted files (after a failed
        step: an FMU in the Error state need not accept fmi2Reset); arguments as reset()."""
        self._update_experiment(start_values, start_time, stop_time, tolerance)
        self._free()
        self._instantiate()

    def terminate(self) -> None:
        """fmi2Terminate now, raising if the FMU refuses (close() would only ignore it)."""
        if self._initialized:
            self._initialized = False
            self._fmu.terminate()

    def _free(self) -> None:
        fmu, self._fmu = self._fmu, None
        if fmu is None:
            return
        if self._initialized:
            try:
                fmu.terminate()
            except Exception:  # an instance in Error state may refuse; still free it
                pass
        self._initialized = False
        try:
            fmu.freeInstance()
        except Exception:
            pass

    def close(self) -> None:
        """Terminate, free the instance and delete the extracted files (idempotent)."""
        self._free()
        if self._unzipdir and self._own_unzipdir:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
        self._unzipdir = None

    @property
    def unzipdir(self) -> str | None:
        """Directory the FMU is extracted to (None once closed)."""
        return self._unzipdir

    def __enter__(self) -> "FMUSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- values by name (convenience) ------------------------------------------------
    def _var(self, name: str):
        v = self._vars.get(name)
        if v is None:
            raise KeyError(f"{self.path.name} has no variable {name!r}")
        return v

    def refs(self, names) -> list[int]:
        """Value references of names (KeyError naming the FMU for an unknown one)."""
        return [self._var(n).valueReference for n in names]

    def set_values(self, values: dict) -> None:
        """Set variables by name, one FMI call per type (Real, Integer, Boolean, String)."""
        if values:
            self.setter(tuple(values))(tuple(values.values()))

    def set_inputs(self, values: dict) -> None:
        """Set by name; a non-finite Real is refused (ValueError) before the FMU sees it."""
        for n, v in values.items():
            if self._var(n).type == "Real" and not math.isfinite(float(v)):
                raise ValueError(f"refusing non-finite input {n} = {v}")
        self.set_values(values)

    def get(self, name: str):
        v = self._var(name)
        kind = _kind(v.type)
        fmu = self._fmu
        if self.fmi == 3:
            get = {"Boolean": fmu.getBoolean, "Integer": fmu.getInt32, "String": fmu.getString,
                   "Real": fmu.getFloat64}[kind]
            value = get([v.valueReference])[0]
            return bool(value) if kind == "Boolean" else value
        if kind == "Boolean":
            return bool(fmu.getBoolean([v.valueReference])[0])
        if kind == "Integer":
            return fmu.getInteger([v.valueReference])[0]
        if kind == "String":
            return fmu.getString([v.valueReference])[0]
        return fmu.getReal([v.valueReference])[0]

    # -- fast path: value references resolved once -----------------------------------
    def _cfunc(self, name: str):
        """The binary's function ``name`` as fmpy declared it (argument and result types), for
        the hot paths to call directly: fmpy's Python wrapper per call is skipped, the status is
        checked by the caller (:data:`_FAILED` and above raise fmpy's FMICallException)."""
        cache = self._cfuncs
        func = cache.get(name)
        if func is None:
            func = cache[name] = getattr(self._fmu.dll, name)
        return func

    def _raw(self, name: str):
        """The binary's function ``name`` without ctypes' argument conversion (fmpy's argtypes):
        the caller passes ctypes objects of the C types (the instance as c_void_p, arrays,
        c_size_t), which halves the cost of a call from Python (0.6 instead of 1.1 us for a
        fmi2GetReal of 34 values)."""
        key = ("raw", name)
        func = self._cfuncs.get(key)
        if func is None:
            address = ctypes.cast(self._cfunc(name), ctypes.c_void_p).value
            func = self._cfuncs[key] = ctypes.CFUNCTYPE(ctypes.c_int)(address)
        return func

    def _instance(self) -> ctypes.c_void_p:
        """This instance as the c_void_p the :meth:`_raw` functions take (made again after a
        new instantiation: the table of functions is new then)."""
        instance = self._cfuncs.get("instance")
        if instance is None:
            instance = self._cfuncs["instance"] = ctypes.c_void_p(self._fmu.component)
        return instance

    def setter(self, names, check_finite: bool = False):
        """``set = fmu.setter(names); set(values)`` -- values in ``names`` order.

        References and the ctypes value arrays are built once; each call fills the arrays
        and makes one FMI set call per variable type present (straight into the binary, not
        through fmpy's wrapper).  With ``check_finite`` a non-finite Real raises ValueError
        before anything is set (one check over all Reals).
        """
        if self.fmi == 3:
            from fmpy.fmi3 import fmi3Boolean, fmi3Float64, fmi3Int32, fmi3String

            ctype = {"Real": fmi3Float64, "Integer": fmi3Int32, "Boolean": fmi3Boolean,
                     "String": fmi3String}
        else:
            from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2String

            ctype = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean,
                     "String": fmi2String}
        names = tuple(names)
        groups: dict[str, tuple[list[int], list[int]]] = {}
        for i, n in enumerate(names):
            v = self._var(n)
            pos, vrs = groups.setdefault(_kind(v.type), ([], []))
            pos.append(i)
            vrs.append(v.valueReference)
        convert = {"Real": None, "Integer": int, "Boolean": bool,
                   "String": lambda s: str(s).encode("utf-8")}
        fname = _SET_FUNCTION[self.fmi]
        fmi3 = self.fmi == 3
        parts = []
        for kind, (pos, vrs) in groups.items():
            n = len(vrs)
            if pos == list(range(pos[0], pos[0] + n)):     # contiguous: a slice
                pick = (lambda a, b: lambda values: values[a:b])(pos[0], pos[0] + n)
            else:
                getter = operator.itemgetter(*pos)
                pick = getter if n > 1 else (lambda g: lambda values: (g(values),))(getter)
            parts.append((fname[kind], (ctypes.c_uint * n)(*vrs), n, (ctype[kind] * n)(), pick,
                          convert[kind]))
        real_pick = next((p[4] for p in parts if p[0] == fname["Real"]), None)
        isfinite = math.isfinite
        failed = self._call_exception
        # the raw calls with their arguments bound (functools.partial: no Python frame, no
        # argument conversion), made again when the FMU is instantiated anew
        bound: list = [None, ()]             # the _cfuncs they were made for, (call, array, pick, conv, name)

        def bind() -> None:
            calls = []
            for func, vr_array, n, array, pick, conv in parts:
                count = ctypes.c_size_t(n)
                args = (vr_array, count, array, count) if fmi3 else (vr_array, count, array)
                calls.append((partial(self._raw(func), self._instance(), *args), array, pick, conv, func))
            bound[0], bound[1] = self._cfuncs, tuple(calls)

        def set_values(values) -> None:
            if check_finite and real_pick is not None:
                reals = real_pick(values)
                if not all(map(isfinite, reals)):
                    bad = [f"{n} = {v}" for n, v in zip(names, values)
                           if isinstance(v, float) and not isfinite(v)]
                    raise ValueError(f"refusing non-finite input {', '.join(bad)}")
            if bound[0] is not self._cfuncs:
                bind()
            for call, array, pick, conv, func in bound[1]:
                vals = pick(values)
                if conv is None:
                    array[:] = vals
                else:
                    try:
                        array[:] = vals              # bools and ints go in as they are
                    except TypeError:
                        array[:] = [conv(v) for v in vals]
                status = call()
                if status > _WARNING:
                    raise failed(func, status)

        set_values.names = names
        return set_values

    def reader(self, names, numpy: bool = False):
        """``read = fmu.reader(names); values = read()`` -- Reals, in ``names`` order.

        Returns a list of floats, or with ``numpy=True`` a float64 numpy array that
        *shares* the read buffer (overwritten by the next call; copy it, e.g.
        ``Y[i] = read()``).  References are resolved and the buffer allocated once; each
        call is one fmi2GetReal (fmi3GetFloat64) straight into the binary.
        """
        vr_array, buf, k = self._real_buffer(names, "reader")
        fname = "fmi3GetFloat64" if self.fmi == 3 else "fmi2GetReal"
        count = ctypes.c_size_t(k)
        args = (vr_array, count, buf, count) if self.fmi == 3 else (vr_array, count, buf)
        failed = self._call_exception
        bound = [None, None]        # the _cfuncs it was made for, the raw call with its arguments

        def get() -> None:
            if bound[0] is not self._cfuncs:
                bound[0], bound[1] = self._cfuncs, partial(self._raw(fname), self._instance(), *args)
            status = bound[1]()
            if status > _WARNING:
                raise failed(fname, status)

        if numpy:
            import numpy as np

            view = np.frombuffer(buf, dtype=np.float64)

            def read_array():
                get()
                return view
            return read_array

        def read():
            get()
            return buf[:]
        return read

    def block_reader(self, names, rows: int):
        """``block, read_into = fmu.block_reader(names, rows)`` -- a float64 array of ``rows`` x
        ``len(names)`` and ``read_into(i)``: one fmi2GetReal (fmi3GetFloat64) of ``names``
        straight into row i (the live loop's blocks of steps: their outputs are an array for
        the guard without a conversion, and lists for the rest with one ``tolist``)."""
        import numpy as np

        vr_array, _, k = self._real_buffer(names, "block_reader")
        block = np.zeros((rows, k))
        pointers = [block[i].ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for i in range(rows)]
        fname = "fmi3GetFloat64" if self.fmi == 3 else "fmi2GetReal"
        count = ctypes.c_size_t(k)
        failed = self._call_exception
        bound = [None, None]        # the _cfuncs they were made for, one raw call per row

        def read_into(i: int) -> None:
            if bound[0] is not self._cfuncs:
                raw, instance = self._raw(fname), self._instance()
                bound[0] = self._cfuncs
                bound[1] = [partial(raw, instance, vr_array, count, p, count) if self.fmi == 3 else
                            partial(raw, instance, vr_array, count, p) for p in pointers]
            status = bound[1][i]()
            if status > _WARNING:
                raise failed(fname, status)

        return block, read_into

    def transfer(self, names, target: "FMUSession", target_names):
        """``move = fmu.transfer(outputs, other, inputs); move()`` -- this FMU's Reals ``names``
        into ``target``'s ``target_names`` (a co-simulation master's connections): one get into
        a ctypes buffer and one set from the same buffer, no Python values in between;
        ``move.fetch()`` and ``move.deliver()`` are the two halves."""
        vrs, buf, k = self._real_buffer(names, "transfer")
        target_vrs, _, k2 = target._real_buffer(target_names, "transfer")
        if k != k2:
            raise ValueError(f"transfer: {k} outputs for {k2} inputs")
        get = "fmi3GetFloat64" if self.fmi == 3 else "fmi2GetReal"
        put = "fmi3SetFloat64" if target.fmi == 3 else "fmi2SetReal"
        count = ctypes.c_size_t(k)
        get_args = (vrs, count, buf, count) if self.fmi == 3 else (vrs, count, buf)
        put_args = (target_vrs, count, buf, count) if target.fmi == 3 else (target_vrs, count, buf)

        # the raw calls with their arguments bound (functools.partial: no Python frame), made
        # again when an FMU is instantiated anew (its _cfuncs is a new dict then)
        bound = [None, None, None, None]      # source's _cfuncs, target's _cfuncs, get, set

        def bind() -> None:
            bound[0], bound[1] = self._cfuncs, target._cfuncs
            bound[2] = partial(self._raw(get), self._instance(), *get_args)
            bound[3] = partial(target._raw(put), target._instance(), *put_args)

        def fetch() -> None:
            if bound[0] is not self._cfuncs or bound[1] is not target._cfuncs:
                bind()
            status = bound[2]()
            if status > _WARNING:
                raise self._call_exception(get, status)

        def deliver() -> None:
            if bound[0] is not self._cfuncs or bound[1] is not target._cfuncs:
                bind()
            status = bound[3]()
            if status > _WARNING:
                raise target._call_exception(put, status)

        def move() -> None:
            if bound[0] is not self._cfuncs or bound[1] is not target._cfuncs:
                bind()
            status = bound[2]()
            if status > _WARNING:
                raise self._call_exception(get, status)
            status = bound[3]()
            if status > _WARNING:
                raise target._call_exception(put, status)

        def zero() -> None:
            """The inputs 0.0 (a master without an initial exchange)."""
            ctypes.memset(buf, 0, ctypes.sizeof(buf))
            deliver()

        move.fetch, move.deliver = fetch, deliver     # apart: every fetch before any delivery
        move.zero = zero
        move.ramp = self._ramp(target, fetch, buf, target_vrs, k) if target.can_interpolate_inputs else None
        return move

    def _ramp(self, target: "FMUSession", fetch, buf, target_vrs, k: int):
        """``move.ramp(h)``: the inputs go from where the target holds them now (the end of its
        last step) to this FMU's outputs now over the target's next step of ``h``
        (fmi2SetRealInputDerivatives; the target declares canInterpolateInputs): a Gauss-Seidel
        master that stepped this FMU first hands the target the ramp between the two ends of
        the step instead of a jump at its start. No input is set: the target's own end values
        are the ramp's start, so the inputs are continuous from step to step. ``fetch``: the
        transfer's half that reads this FMU's outputs into ``buf``. A kaxan-built target takes
        the ramp in one call (kaxan_fmi2RampInputs, runner/build/PATCHES.md "input-ramps"), the
        same bits as the three FMI calls and the rates computed here."""
        held = (ctypes.c_double * k)()
        rates = (ctypes.c_double * k)()
        orders = (ctypes.c_int * k)(*([1] * k))
        count = ctypes.c_size_t(k)
        bound = [None, None, None, None]     # target's _cfuncs, inputs read back, derivatives set, the extension

        def bind() -> None:
            bound[0], instance = target._cfuncs, target._instance()
            extension = target._ramp_extension()
            bound[3] = None if extension is None else partial(extension, instance, target_vrs, count, buf)
            bound[1] = partial(target._raw("fmi2GetReal"), instance, target_vrs, count, held)
            bound[2] = partial(target._raw("fmi2SetRealInputDerivatives"), instance, target_vrs, count,
                               orders, rates)

        def ramp(h: float) -> None:
            if bound[0] is not target._cfuncs:
                bind()
            fetch()
            if bound[3] is not None:
                status = bound[3](ctypes.c_double(h))
                if status > _WARNING:
                    raise target._call_exception("kaxan_fmi2RampInputs", status)
                return
            status = bound[1]()
            if status > _WARNING:
                raise target._call_exception("fmi2GetReal", status)
            inverse = 1.0 / h
            for i in range(k):
                rates[i] = (buf[i] - held[i]) * inverse
            status = bound[2]()
            if status > _WARNING:
                raise target._call_exception("fmi2SetRealInputDerivatives", status)

        return ramp

    #: False: ramps through the three FMI calls even where the binary has kaxan_fmi2RampInputs
    #: (the tests compare the two)
    use_ramp_extension = True

    def _ramp_extension(self):
        """The binary's kaxan_fmi2RampInputs (raw, as :meth:`_raw`), or None without it."""
        if not self.use_ramp_extension or self.fmi != 2 or getattr(self._fmu.dll, "kaxan_fmi2RampInputs", None) is None:
            return None
        return self._raw("kaxan_fmi2RampInputs")

    @property
    def can_interpolate_inputs(self) -> bool:
        """An FMI 2.0 co-simulation FMU that declares canInterpolateInputs (first-order input
        ramps over a step: fmi2SetRealInputDerivatives)."""
        return self.fmi == 2 and bool(getattr(self.model_description.coSimulation, "canInterpolateInputs", False))

    def _real_buffer(self, names, caller: str):
        """(value-reference array, read buffer, count) for Real variables ``names``."""
        names = tuple(names)
        for n in names:
            if fmi2_type(self._var(n).type) != "Real":
                raise TypeError(f"{caller}: {n} is {self._var(n).type}, not Real")
        k = len(names)
        return (ctypes.c_uint * k)(*self.refs(names)), (ctypes.c_double * k)(), k

    def _batch_function(self, dense: bool = False):
        """kaxan_fmi2Record / kaxan_fmi3Record of a kaxan-build binary (csrc/fmi*/record.c:
        n steps and their outputs in one call), or with ``dense`` kaxan_fmi*RecordDense
        (csrc/common/dense.c: the same samples from the integrator's continuous extension), with
        its argument types; None if absent."""
        name = f"kaxan_fmi{self.fmi}Record" + ("Dense" if dense else "")
        if name in self._cfuncs:
            return self._cfuncs[name]
        func = getattr(self._fmu.dll, name, None)
        if func is not None:
            size_p = ctypes.POINTER(ctypes.c_size_t)
            counts = [ctypes.c_size_t] * (2 if self.fmi == 3 else 1)    # nvr (, nvalues)
            func.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_ulonglong,
                             ctypes.c_size_t, ctypes.POINTER(ctypes.c_uint), *counts,
                             ctypes.POINTER(ctypes.c_double), size_p, size_p]
            func.restype = ctypes.c_int
        self._cfuncs[name] = func
        return func

    def recorder(self, names, batch: bool = True, dense: bool = False):
        """``record = fmu.recorder(names); t = record(out, h=None)`` -- batch stepping.

        Steps ``len(out)`` times from self.time (as many :meth:`step` calls: the
        communication points ``t0 + k*h``, :class:`FMUStepError` on a failed step, with
        self.time at that step) and writes the Reals ``names`` after step j to
        ``out[j]`` (a float64 array of shape (n, len(names)), e.g. a slice of a larger
        one); returns the new time.  With a kaxan-build FMU (``kaxan_fmi2Record`` exported,
        csrc/fmi*/record.c) the whole batch is one call into the binary: a C loop over its own
        fmi2DoStep and fmi2GetReal; otherwise (or ``batch=False``) the loop is here, the bare
        FMI calls plus a copy through a numpy view of the buffer.  Both give the same bits.

        ``dense=True`` (with ``batch``, a kaxan-build FMU; otherwise ignored) does not stop the
        integrator at every sample: a batch is a few long error-controlled steps and the
        samples come from the Dormand-Prince continuous extension (kaxan_fmi*RecordDense,
        csrc/common/dense.c), several times fewer model evaluations; the trajectory is the
        integrator's at the FMU's tolerance, not the bits of stepping sample by sample.
        """
        import numpy as np

        vr_array, buf, k = self._real_buffer(names, "recorder")
        view = np.frombuffer(buf, dtype=np.float64)
        call_exception = self._call_exception
        fmi3 = self.fmi == 3
        double_p = ctypes.POINTER(ctypes.c_double)
        steps_done, rows_done = ctypes.c_size_t(), ctypes.c_size_t()
        done_refs = (ctypes.byref(steps_done), ctypes.byref(rows_done))
        cfunc = self._cfunc

        progress = [0]      # steps taken by the current record() call (Ctrl-C in the loop)

        def record_batch(func, out, t0, k0, h) -> None:
            target = out if out.flags.c_contiguous else np.empty_like(out, order="C")
            counts = (k, k) if fmi3 else (k,)
            status = func(self._fmu.component, t0, h, k0, len(out), vr_array, *counts,
                          target.ctypes.data_as(double_p), *done_refs)
            if target is not out:
                out[:rows_done.value] = target[:rows_done.value]
            progress[0] = steps_done.value
            if status > _WARNING:
                stepped = steps_done.value == rows_done.value       # else step j was taken
                raise _RecordStopped(f"fmi{self.fmi}DoStep" if stepped else
                                     ("fmi3GetFloat64" if fmi3 else "fmi2GetReal"), status,
                                     steps_done.value)

        def record_loop(out, t0, k0, h) -> None:
            comp = self._fmu.component
            if fmi3:
                do_step, get = cfunc("fmi3DoStep"), cfunc("fmi3GetFloat64")
                step_args, get_args = (True, *self._step_refs), (vr_array, k, buf, k)
            else:
                do_step, get = cfunc("fmi2DoStep"), cfunc("fmi2GetReal")
                step_args, get_args = (1,), (vr_array, k, buf)
            for j in range(len(out)):
                progress[0] = j
                status = do_step(comp, t0 + (k0 + j) * h, h, *step_args)
                if status > _WARNING:
                    raise _RecordStopped(f"fmi{self.fmi}DoStep", status, j)
                status = get(comp, *get_args)
                if status > _WARNING:
                    raise _RecordStopped("fmi3GetFloat64" if fmi3 else "fmi2GetReal", status, j + 1)
                out[j] = view

        def record(out, h: float | None = None) -> float:
            if out.ndim != 2 or out.shape[1] != k:
                raise ValueError(f"recorder: out must have shape (n, {k}), got {out.shape}")
            h = self.step_size if h is None else h
            if h != self._grid_h:
                self._grid_t0, self._grid_h, self._grid_k = self.time, h, 0
            t0, k0 = self._grid_t0, self._grid_k
            func = ((dense and self._batch_function(True)) or self._batch_function()) if batch else None
            progress[0] = 0
            try:
                if func is not None and out.dtype == np.float64 and len(out):
                    record_batch(func, out, t0, k0, h)
                else:
                    record_loop(out, t0, k0, h)
            except _RecordStopped as stop:
                self._grid_k = k0 + stop.steps
                self.time = t0 + self._grid_k * h
                failure = call_exception(stop.function, stop.status)
                if stop.function not in ("fmi2DoStep", "fmi3DoStep"):
                    raise failure from None
                label = _STATUS_LABEL.get(stop.status, str(stop.status))
                raise FMUStepError(self.time, stop.status, self._with_log(
                    f"{stop.function} at t = {self.time:.6g} s (h = {h} s) returned {label}")) from failure
            except BaseException:        # KeyboardInterrupt: at step j, done or not
                self._grid_k = k0 + progress[0]
                self.time = t0 + self._grid_k * h
                raise
            self._grid_k = k0 + len(out)
            self.time = t0 + self._grid_k * h
            return self.time

        record.names = names
        return record

    def exchanger(self, inputs, outputs):
        """``exchange = fmu.exchanger(inputs, outputs); y = exchange(u, h)``: set the Real
        ``inputs`` to ``u``, read the Real ``outputs`` at this communication point, then take one
        step of ``h`` -- a controller FMU's whole share of a closed-loop step in three calls into
        the binary with nothing around them (see :meth:`step` for the clock).  FMUStepError if the
        step fails; fmpy's FMICallException for a failed set or get."""
        in_vr, in_buf, n_in = self._real_buffer(inputs, "exchanger")
        out_vr, out_buf, n_out = self._real_buffer(outputs, "exchanger")
        fmi3 = self.fmi == 3
        set_real = self._cfunc("fmi3SetFloat64" if fmi3 else "fmi2SetReal")
        get_real = self._cfunc("fmi3GetFloat64" if fmi3 else "fmi2GetReal")
        failed = self._call_exception
        step = self.step
        set_name, get_name = ("fmi3SetFloat64", "fmi3GetFloat64") if fmi3 else ("fmi2SetReal", "fmi2GetReal")
        if fmi3:
            def exchange(values, h):
                comp = self._fmu.component
                in_buf[:] = values
                status = set_real(comp, in_vr, n_in, in_buf, n_in)
                if status > _WARNING:
                    raise failed(set_name, status)
                status = get_real(comp, out_vr, n_out, out_buf, n_out)
                if status > _WARNING:
                    raise failed(get_name, status)
                result = out_buf[:]
                step(h)
                return result
            return exchange
        do_step = self._cfunc("fmi2DoStep")

        def exchange2(values, h):
            comp = self._fmu.component
            in_buf[:] = values
            status = set_real(comp, in_vr, n_in, in_buf)
            if status > _WARNING:
                raise failed(set_name, status)
            status = get_real(comp, out_vr, n_out, out_buf)
            if status > _WARNING:
                raise failed(get_name, status)
            result = out_buf[:]
            # self.step(h) without the call around it: fmi2DoStep, the clock on its grid
            if h != self._grid_h:
                step(h)             # a new step size: the full path
                return result
            status = do_step(comp, self.time, h, 1)
            if status > _WARNING:
                raise self._step_error(status, h)
            self._grid_k += 1
            self.time = self._grid_t0 + self._grid_k * h
            return result

        return exchange2

    # -- stepping --------------------------------------------------------------------
    def step(self, h: float | None = None) -> float:
        """Advance one communication step from self.time; return the new time.

        On a constant step the communication points are ``t0 + k*h`` (no round-off
        accumulation over long runs).  Raises :class:`FMUStepError` if the FMU
        answers Discard, Error or Fatal.
        """
        h = self.step_size if h is None else h
        comp = self._fmu.component
        if self.fmi == 3:
            status = self._cfunc("fmi3DoStep")(comp, self.time, h, True, *self._step_refs)
        else:
            status = (self._cfuncs.get("fmi2DoStep") or self._cfunc("fmi2DoStep"))(comp, self.time, h, 1)
        if status > _WARNING:
            raise self._step_error(status, h)
        if h != self._grid_h:
            self._grid_t0, self._grid_h, self._grid_k = self.time, h, 0
        self._grid_k += 1
        self.time = self._grid_t0 + self._grid_k * h
        return self.time

    def _step_error(self, status: int, h: float) -> "FMUStepError":
        """The FMUStepError of a failed doStep at self.time (with the FMU's own last words)."""
        label = _STATUS_LABEL.get(status, str(status))
        error = FMUStepError(self.time, status, self._with_log(
            f"fmi{self.fmi}DoStep at t = {self.time:.6g} s (h = {h} s) returned {label}"))
        error.__cause__ = self._call_exception(f"fmi{self.fmi}DoStep", status)
        return error

    # -- FMU state -------------------------------------------------------------------
    @property
    def can_save_state(self) -> bool:
        """The FMU declares canGetAndSetFMUstate (FMI 3.0: canGetAndSetFMUState)."""
        cs = self.model_description.coSimulation
        return bool(getattr(cs, "canGetAndSetFMUstate", False) or getattr(cs, "canGetAndSetFMUState", False))

    @property
    def can_serialize_state(self) -> bool:
        cs = self.model_description.coSimulation
        return bool(getattr(cs, "canSerializeFMUstate", False) or getattr(cs, "canSerializeFMUState", False))

    def _require_state(self, what: str, serialize: bool = False) -> None:
        if not (self.can_serialize_state if serialize else self.can_save_state):
            flag = "canSerializeFMUstate" if serialize else "canGetAndSetFMUstate"
            raise FMUStateError(f"{self.path.name} cannot {what} its state ({flag} is false)")

    def save_state(self) -> FMUState:
        """The FMU's state now (fmi2GetFMUstate), with the session's time and step grid."""
        self._require_state("save")
        fmu = self._fmu
        try:
            handle = fmu.getFMUState() if self.fmi == 3 else fmu.getFMUstate()
        except self._call_exception as exc:
            raise FMUStateError(f"saving the FMU state failed: {exc}") from exc
        return FMUState(handle, self.time, (self._grid_t0, self._grid_h, self._grid_k))

    def restore_state(self, state: FMUState) -> None:
        """Go back to a saved state (fmi2SetFMUstate): outputs, time and step grid as then."""
        self._require_state("restore")
        fmu = self._fmu
        try:
            fmu.setFMUState(state.handle) if self.fmi == 3 else fmu.setFMUstate(state.handle)
        except self._call_exception as exc:
            raise FMUStateError(f"restoring the FMU state failed: {exc}") from exc
        self.time = state.time
        self._grid_t0, self._grid_h, self._grid_k = state.grid

    def free_state(self, state: FMUState) -> None:
        """Release a saved state (fmi2FreeFMUstate); ignored once the instance is gone."""
        if self._fmu is None or state.handle is None:
            return
        fmu, handle, state.handle = self._fmu, state.handle, None
        fmu.freeFMUState(handle) if self.fmi == 3 else fmu.freeFMUstate(handle)

    def serialize_state(self, state: FMUState) -> bytes:
        """The FMU's bytes for a saved state (fmi2SerializeFMUstate)."""
        self._require_state("serialize", serialize=True)
        fmu = self._fmu
        try:
            data = (fmu.serializeFMUState(state.handle) if self.fmi == 3
                    else fmu.serializeFMUstate(state.handle))
        except self._call_exception as exc:
            raise FMUStateError(f"serializing the FMU state failed: {exc}") from exc
        return bytes(data)

    def deserialize_state(self, data: bytes, time: float) -> FMUState:
        """A saved state from serialized bytes (fmi2DeSerializeFMUstate), e.g. of another
        instance or run; ``time`` is the time it was saved at (the session's clock)."""
        self._require_state("deserialize", serialize=True)
        fmu = self._fmu
        try:
            handle = (fmu.deserializeFMUState(bytes(data)) if self.fmi == 3
                      else fmu.deSerializeFMUstate(bytes(data)))
        except self._call_exception as exc:
            raise FMUStateError(f"the serialized FMU state was refused: {exc}") from exc
        return FMUState(handle, float(time), (float(time), None, 0))
