"""The application window as the runner sees it: started, watched, and started again after a crash.

Usage (``kaxan run`` with a display, :mod:`.run`)::

    window = WindowSupervisor(start=lambda: start_viewer(...), remote=remote, log=print)
    window.open()                                   # False: it did not come up
    window.wait(lambda actions: remote.ready, 20)   # the actions, or None (closed, quit, timeout)
    window.show({"type": "started", ...})           # a screen message, sent again to a new window
    how = window.ended()                            # None while it runs; else how it ended
    window.restart()                                # False: too many restarts, given up

The 3D window is the fragile half of the trainee's station (OpenGL drivers, a pad doing
something odd), so its end is judged: a window the trainee closes (Quit, Esc, the close button,
SIGTERM: it says ``quit`` first) ends the run as always; one that dies (a signal, a non-zero
exit, its control channel lost without a ``quit``) is started again, :data:`MAX_RESTARTS` times
in :data:`RESTART_PERIOD` s at most, and the new one is given the screen the old one showed
(the exercise list, the running attempt, the debrief).  In an attempt the simulator pauses
meanwhile (:meth:`kaxan.runner.live.app.Simulator.window_lost`).
"""
from __future__ import annotations

import collections
import signal
import subprocess
import time

#: restarts allowed within RESTART_PERIOD seconds; one more and the runner gives up
MAX_RESTARTS = 3
RESTART_PERIOD = 60.0     # s
#: how long a dead window's process is given to be reaped, so its exit status can be told
REAP_TIMEOUT = 1.0        # s
#: messages that set what the window shows (sent again, in order, to a restarted window)
SCREEN_MESSAGES = ("catalog", "started", "debrief")


def describe_exit(returncode: int | None) -> str:
    """How a window's process ended, as a line says it."""
    if returncode is None:
        return "its control channel closed while its process still ran"
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        return f"killed by {name}"
    if returncode > 128 and returncode - 128 in signal.valid_signals():
        try:
            return f"exit status {returncode} ({signal.Signals(returncode - 128).name})"
        except ValueError:
            pass
    return f"exit status {returncode}"


class WindowGaveUp(RuntimeError):
    """The window died too often: the run cannot go on with one."""


class WindowSupervisor:
    def __init__(self, start, remote, log=print, instructor=None, clock=time.monotonic,
                 max_restarts: int = MAX_RESTARTS, period: float = RESTART_PERIOD):
        self._start = start              # () -> subprocess.Popen or None
        self.remote = remote
        self.log = log
        self.instructor = instructor
        self.clock = clock
        self.max_restarts = max_restarts
        self.period = period
        self.proc = None
        self.restarts: collections.deque = collections.deque()    # times of the restarts
        self.restart_count = 0
        self.screen: dict[str, dict] = {}                          # kind -> the last such message
        self.gave_up: str | None = None

    # -- the process -----------------------------------------------------------------------
    def open(self) -> bool:
        """Start the window; False if its process cannot be started."""
        self.proc = self._start()
        return self.proc is not None

    @property
    def alive(self) -> bool:
        return not self.remote.closed and (self.proc is None or self.proc.poll() is None)

    def ended(self) -> str | None:
        """None while the window runs and is connected; else how it ended (waits up to
        :data:`REAP_TIMEOUT` for a closed window's process, to tell its exit status)."""
        if self.alive:
            return None
        if self.proc is None:
            return describe_exit(None)
        try:
            code = self.proc.wait(timeout=REAP_TIMEOUT)
        except subprocess.TimeoutExpired:
            code = None
        return describe_exit(code)

    def on_purpose(self) -> bool:
        """The trainee closed the window (it said ``quit``), or it exited cleanly."""
        if self.remote.quit_requested:
            return True
        return self.proc is not None and self.proc.poll() == 0

    def restart(self) -> bool:
        """Stop what is left of the window and start a new one; False (and :attr:`gave_up`) when
        it has been restarted :attr:`max_restarts` times in the last :attr:`period` s."""
        now = self.clock()
        while self.restarts and now - self.restarts[0] > self.period:
            self.restarts.popleft()
        if len(self.restarts) >= self.max_restarts:
            self.gave_up = (f"the window died {len(self.restarts) + 1} times in {self.period:g} s; "
                            "giving up (see its messages above)")
            self.stop()
            return False
        self.restarts.append(now)
        self.restart_count += 1
        self.stop()
        self.remote.expect_window()
        if not self.open():
            self.gave_up = "the window could not be started again"
            return False
        self.log(f"window restarted ({len(self.restarts)} of at most {self.max_restarts} in "
                 f"{self.period:g} s)")
        return True

    def stop(self) -> None:
        proc = self.proc
        if proc is None or proc.poll() is not None:
            return
        proc.terminate()
        try:
            proc.wait(timeout=3)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()

    # -- what it shows ---------------------------------------------------------------------
    def show(self, msg: dict) -> None:
        """Send a screen message (:data:`SCREEN_MESSAGES`) and keep it for a restarted window."""
        kind = msg["type"]
        if kind == "catalog":
            self.screen.clear()
        elif kind == "started":
            self.screen.pop("debrief", None)
        self.screen[kind] = msg
        self.remote.send(msg)

    def greet(self) -> None:
        """A restarted window said hello: give it the screen the old one had."""
        for kind in SCREEN_MESSAGES:
            msg = self.screen.get(kind)
            if msg is not None:
                self.remote.send(dict(msg, resumed=True) if kind == "started" else msg)

    # -- waiting outside an attempt (the picker, the briefing's scene, the debrief) ---------------
    def wait(self, want, timeout: float, keep_alive=None, restart: bool = True):
        """Poll until ``want(actions)`` is true; returns the actions, or None (closed on purpose,
        quit, timeout, given up).  A window that dies meanwhile is restarted and shown the same
        screen, the time-out starting again with it (not with ``restart=False``: the first
        window, which must come up by itself)."""
        t0 = self.clock()
        while self.clock() - t0 < timeout:
            actions = self.remote.poll()
            if "quit" in actions:
                return None
            if "window_opened" in actions:
                self.greet()
            if "window_closed" in actions or not self.alive:
                if self.on_purpose() or not restart:
                    return None
                how = self.ended()
                self.log(f"the window ended: {how}")
                if not self.restart():
                    self.log(self.gave_up)
                    return None
                t0 = self.clock()
                continue
            if want(actions):
                return actions
            if keep_alive is not None:
                keep_alive()
            if self.instructor is not None:
                self.instructor.idle()
            time.sleep(0.02)
        return None
