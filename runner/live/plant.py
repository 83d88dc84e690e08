"""The plant of the loop: the vehicle (one FMU, a system, with or without a controller FMU).

Usage (:class:`~kaxan.runner.live.app.Simulator`)::

    plant = Plant(session, log=print)
    values = plant.inputs(V, holds, depth_ref, heading_ref, current, faults)   # INPUT_NAMES order
    plant.set(values); plant.step(h)            # one communication step
    out = plant.out                             # OUTPUTS (+ contact outputs), read after the step
    problem = plant.guard.check(out)            # a diverging model: the run stops (exit 1)

``session`` is anything with FMUSession's calls: an FMUSession, a CoSimulation (with a tether:
:mod:`.tether`), or a ControlledSession (a controller FMU drives some thrusters).  The optional
interface of fmus/KaxanROV.md is used when the FMU has it: the contact outputs ("Contact") and the
fault inputs ("Faults"; without them a failed thruster 1 or 2 gets 0 V instead).
"""
from __future__ import annotations

import math

from ..fmi.guard import StateGuard
from ..fmi.session import (BOOLEAN_INPUTS, CONTACT_OUTPUTS, FAULT_BOOLEAN_INPUTS, FAULT_REAL_INPUTS,
                           OUTPUTS, REAL_INPUTS)
from .tether import TetherLink

#: the FMU inputs in the order the loop sets them (= telemetry's INPUT_COLUMNS); an FMU with
#: the fault inputs gets FAULT_INPUTS after them
INPUT_NAMES = REAL_INPUTS + BOOLEAN_INPUTS
FAULT_INPUTS = FAULT_REAL_INPUTS + FAULT_BOOLEAN_INPUTS
_isfinite = math.isfinite


class Plant:
    def __init__(self, session, log=print):
        self.session = session
        md = getattr(session, "model_description", None)
        names = {v.name for v in md.modelVariables} if md is not None else set()
        self.contact_outputs = CONTACT_OUTPUTS if all(n in names for n in CONTACT_OUTPUTS) else ()
        self.fault_inputs = all(n in names for n in FAULT_INPUTS)
        self.output_names = OUTPUTS + self.contact_outputs
        self.input_names = INPUT_NAMES + (FAULT_INPUTS if self.fault_inputs else ())
        # fast path: value references resolved once, outputs as a list in output_names order
        self.set = session.setter(self.input_names)
        self.read = session.reader(self.output_names)
        self.guard = StateGuard(self.output_names)
        self.out: list[float] = self.read()
        self.tether = TetherLink.find(session, log=log)      # None: no umbilical
        self._last_reals = [0.0] * len(REAL_INPUTS)
        self.rejected = 0
        self._rejected_names: set[str] = set()
        self.log = log

    def block_reader(self, rows: int):
        """(block, read_into): the outputs of up to ``rows`` steps into a float64 array, row i
        by ``read_into(i)`` (FMUSession.block_reader; any other session through its reader)."""
        fast = getattr(self.session, "block_reader", None)
        if fast is not None:
            return fast(self.output_names, rows)
        import numpy as np

        block, read = np.zeros((rows, len(self.output_names))), self.read

        def read_into(i: int) -> None:
            block[i] = read()
        return block, read_into

    @property
    def time(self) -> float:
        return self.session.time

    def inputs(self, V, holds, depth_ref: float, heading_ref: float, current, faults, t: float) -> list:
        """The FMU inputs for the next step in :attr:`input_names` order, every Real finite (a
        non-finite one is replaced by its last good value and counted).  ``faults``: the fault
        inputs' values (FAULT_INPUTS order), or a list of dead thrusters for an FMU without them."""
        if not self.fault_inputs and faults:
            V = list(V)
            for k in faults:                 # an FMU without fault inputs: a failed thruster gets 0 V
                V[k - 1] = 0.0
        speed, alpha, beta = current
        reals = [V[0], V[1], V[2], V[3], depth_ref, heading_ref, speed, alpha, beta]
        try:
            ok = all(map(_isfinite, reals))           # the one finiteness check per step
        except TypeError:
            ok = False
        if not ok:
            reals = self._repair(reals, t)
        self._last_reals = reals
        values = reals + [bool(holds[0]), bool(holds[1])]
        return values + faults if self.fault_inputs else values

    @property
    def current(self) -> tuple:
        """The sea current the FMU got last (speed, alpha, beta)."""
        return tuple(self._last_reals[6:9])

    @property
    def last_reals(self) -> list:
        return self._last_reals

    @last_reals.setter
    def last_reals(self, values) -> None:
        self._last_reals = list(values)

    def _repair(self, reals: list, t: float) -> list:
        fixed = []
        for name, v, last in zip(REAL_INPUTS, reals, self._last_reals):
            try:
                good = _isfinite(float(v))
            except (TypeError, ValueError):
                good = False
            if not good:
                self.reject(name, v, t)
                v = last
            fixed.append(v)
        return fixed

    def reject(self, name: str, value, t: float) -> None:
        self.rejected += 1
        if name not in self._rejected_names:
            self._rejected_names.add(name)
            self.log(f"rejected non-finite {name} = {value} at t = {t:.3f} s "
                     "(previous value kept; further rejections counted silently)")

    def step(self, h: float, winch: float) -> list:
        """One communication step with the inputs set last; the outputs after it."""
        if self.tether is not None:
            self.tether.before_step(winch, h, self._last_reals[6:9])   # current_*
        self.session.step(h)
        out = self.out = self.read()
        if self.tether is not None:
            self.tether.after_step()
        return out

    def refresh(self, restored: bool = False) -> list:
        """Read the outputs now (new inputs at t = 0; with ``restored``: after the FMUs went back
        to a checkpoint, the tether's paid-out length is the one saved with them)."""
        self.out = self.read()
        if restored and self.tether is not None:
            self.tether.restored()
        return self.out
