"""A controller FMU in a process of its own: its crash or hang is a ControllerFault, not the runner's end.

Usage (``ControlledSession(..., isolate=True)`` does this)::

    ctrl = IsolatedController(spec, step_size=0.01, start_values={}, tolerance=None, timeout=0.016)
    outputs = ctrl.exchange(inputs, 0.01)     # inputs at t in, outputs at t back; it then steps
    ctrl.close()

The child is ``python -m kaxan.runner.fmi.isolated FD``: it opens the FMU with an
:class:`~kaxan.runner.fmi.session.FMUSession` and answers on a socket pair
(``multiprocessing.connection``).  A step is one round trip of packed doubles: the child sets the
inputs, reads the outputs, replies, and only then steps, so its step overlaps the vehicle's in the
parent; a failed step is reported with the next reply.  The other calls (reset, FMU states,
``get``) are pickled.  No reply within ``timeout`` seconds, or the child gone (a segfault: the
signal is named), is a :class:`~kaxan.runner.fmi.controller.ControllerFault`; the child is killed.
"""
from __future__ import annotations

import os
import pickle
import signal
import socket
import struct
import subprocess
import sys
from multiprocessing.connection import Connection

from .controller import ControllerFault

STEP, CALL = b"S", b"C"
OK, FAIL = b"O", b"F"
START_TIMEOUT = 60.0      # s for the child to open the FMU (extracting, the binary's probe)


class IsolatedController:
    def __init__(self, spec, step_size, start_values: dict, tolerance, timeout: float):
        self.spec = spec
        self.timeout = timeout
        self.time = 0.0
        parent, child = socket.socketpair()
        self._proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.fmi.isolated", str(child.fileno())],
                                      pass_fds=(child.fileno(),), stdin=subprocess.DEVNULL,
                                      start_new_session=True)        # a Ctrl-C is the runner's to handle
        child.close()
        self._conn = Connection(parent.detach())
        inputs = [name for name, _ in spec.vehicle_inputs + spec.operator_inputs]
        outputs = [name for name, _ in spec.outputs]
        self._n_out = len(outputs)
        self._last_operator = [0.0] * len(spec.operator_inputs)
        self._pack_in = struct.Struct(f"<d{len(inputs)}d").pack
        self._unpack_out = struct.Struct(f"<d{len(outputs)}d").unpack
        self.can_save_state = bool(self._call(("open", str(spec.path), step_size, start_values, tolerance,
                                               inputs, outputs), START_TIMEOUT))

    # -- the wire ---------------------------------------------------------------------
    def _receive(self, timeout: float) -> bytes:
        try:
            if not self._conn.poll(timeout):
                self._kill()
                raise ControllerFault(self.time, f"no answer within {timeout * 1e3:.0f} ms (longer than its "
                                                 "real-time slot): its process was stopped")
            return self._conn.recv_bytes()
        except (EOFError, OSError):
            raise ControllerFault(self.time, self._death()) from None

    def _death(self) -> str:
        try:
            status = self._proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self._kill()
            return "its process stopped answering"
        if status < 0:
            try:
                name = signal.Signals(-status).name
            except ValueError:
                name = f"signal {-status}"
            return f"its process crashed ({name})"
        return f"its process ended (exit status {status})"

    def _kill(self) -> None:
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()

    def _send(self, data: bytes) -> None:
        try:
            self._conn.send_bytes(data)
        except OSError:
            raise ControllerFault(self.time, self._death()) from None

    def _call(self, request: tuple, timeout: float | None = None):
        self._send(CALL + pickle.dumps(request))
        reply = self._receive(self.timeout if timeout is None else timeout)
        if reply[:1] == FAIL:
            raise ControllerFault(self.time, reply[1:].decode("utf-8", "replace"))
        return pickle.loads(reply[1:])

    # -- what ControlledSession calls ---------------------------------------------------
    def exchange(self, inputs: list, operator: list | None, h: float) -> list:
        if operator is not None:
            self._last_operator = [float(v) for v in operator]
        self._send(STEP + self._pack_in(h, *inputs, *self._last_operator))
        reply = self._receive(self.timeout)
        if reply[:1] == FAIL:
            raise ControllerFault(self.time, reply[1:].decode("utf-8", "replace"))
        values = self._unpack_out(reply[1:])
        self.time = values[0]
        return list(values[1:])

    def reset(self, start_values: dict, **experiment) -> None:
        self._call(("reset", start_values, experiment))

    def save_state(self):
        return self._call(("save",))

    def restore_state(self, state) -> None:
        self._call(("restore", state))

    def free_state(self, state) -> None:
        self._call(("free", state))

    def get(self, name: str):
        return self._call(("get", name))

    def close(self) -> None:
        if self._proc.poll() is None:
            try:
                self._conn.send_bytes(CALL + pickle.dumps(("quit",)))
                self._proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
            self._kill()
        self._conn.close()


# -- the child ------------------------------------------------------------------------------
def serve(fd: int) -> int:
    from .session import FMUSession

    conn = Connection(fd)
    session = None
    pending = None                 # a failed step, reported with the next reply
    states: dict[int, object] = {}
    pack_out = unpack_in = None
    booleans: list[int] = []
    while True:
        try:
            message = conn.recv_bytes()
        except (EOFError, OSError):
            return 0
        kind, body = message[:1], message[1:]
        try:
            if pending is not None:
                raise RuntimeError(pending)
            if kind == STEP:
                h, *inputs = unpack_in(body)
                for i in booleans:
                    inputs[i] = bool(inputs[i])
                set_inputs(inputs)
                outputs = read_outputs()
                conn.send_bytes(OK + pack_out(session.time, *outputs))
                try:
                    session.step(h)
                except Exception as exc:          # noqa: BLE001 - told to the parent next time
                    pending = str(exc)
                continue
            request = pickle.loads(body)
            op = request[0]
            if op == "open":
                _, path, step_size, start, tolerance, inputs, outputs = request
                session = FMUSession(path, step_size=step_size, start_values=start, required=None,
                                     tolerance=tolerance, instance_name="controller")
                set_inputs, read_outputs = session.setter(inputs), session.reader(outputs)
                kinds = {v.name: v.type for v in session.model_description.modelVariables}
                booleans = [i for i, n in enumerate(inputs) if kinds[n] == "Boolean"]
                unpack_in = struct.Struct(f"<d{len(inputs)}d").unpack
                pack_out = struct.Struct(f"<d{len(outputs)}d").pack
                result = session.can_save_state
            elif op == "reset":
                session.reset(request[1], **request[2])
                result = None
            elif op == "save":
                key = len(states) + 1 + max(states, default=0)
                states[key] = session.save_state()
                result = key
            elif op == "restore":
                session.restore_state(states[request[1]])
                result = None
            elif op == "free":
                session.free_state(states.pop(request[1]))
                result = None
            elif op == "get":
                result = session.get(request[1])
            elif op == "quit":
                if session is not None:
                    session.close()
                return 0
            else:
                raise ValueError(f"unknown request {op!r}")
            conn.send_bytes(OK + pickle.dumps(result))
        except Exception as exc:                 # noqa: BLE001 - every failure goes to the parent
            pending = None
            conn.send_bytes(FAIL + str(exc).encode("utf-8", "replace"))


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_IGN)        # the runner stops us (quit, or a kill)
    os.environ.setdefault("PYTHONFAULTHANDLER", "0")
    sys.exit(serve(int(sys.argv[1])))
