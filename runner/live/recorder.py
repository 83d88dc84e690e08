"""The recorder of the loop: one telemetry row per step (kaxan.runner.formats.telemetry).

Usage (:class:`~kaxan.runner.live.app.Simulator`)::

    rec = Recorder("runs/a.csv", tether_columns=())
    rec.row(t, out, values, status, contact, faults, altitude, events, tether_row)
    rec.amend(events)                               # more events of the last row (the run ended)
    rec.close()                                     # the file is complete (flushed as it goes)

Columns, in :data:`~kaxan.runner.formats.telemetry.COLUMNS` order: time, the vehicle's outputs,
the inputs it got, the operator's status (pad, failsafe, camera, wall clock), the contact outputs,
the faults, the altitude, the events; a tether's columns after them.

The newest row is held back until the next one comes (or the end): events noted after the last
step of a run -- it ended paused: a pause, the window that died -- join that row instead of a
second row at the same time, so the time column always increases.
"""
from __future__ import annotations

import math

from ..fmi.session import OUTPUTS
from ..formats.telemetry import (COLUMNS, CONTACT_COLUMNS, EVENT_SEPARATOR, FAULT_COLUMNS, TelemetryWriter,
                                 format_events)
from .plant import INPUT_NAMES

_NAN = math.nan
_N_OUT = len(OUTPUTS)
_N_IN = len(INPUT_NAMES)
_NO_CONTACT = [_NAN] * len(CONTACT_COLUMNS)
_N_FAULTS = len(FAULT_COLUMNS)


class Recorder:
    def __init__(self, path, tether_columns=(), append: tuple[int, int] | None = None):
        """``append``: (bytes, rows) of the file to go on after (a resumed attempt)."""
        assert COLUMNS[1:1 + _N_OUT + _N_IN] == OUTPUTS + INPUT_NAMES
        assert COLUMNS[-1] == "event"      # the one text column, after the numbers of row() below
        self.writer = TelemetryWriter(path, columns=COLUMNS + tuple(tether_columns), append=append)
        self._write = self.writer.write_split
        self._held = None            # (numbers, event text, the tether's or sensors' numbers) of the newest row

    def row(self, t: float, out: list, values: list, status: tuple, contact: bool, faults: list,
            altitude, events: list, tether_row=None) -> None:
        """``status``: (pad connected, failsafe, camera angle, camera height, wall clock);
        ``contact``: the FMU has the contact outputs (after ``altitude`` in ``out``); ``faults``
        the fault inputs as numbers (Booleans 0/1: Injects.fault_numbers)."""
        numbers = (t, *out[:_N_OUT], *values[:_N_IN - 2], 1 if values[_N_IN - 2] else 0, 1 if values[_N_IN - 1] else 0,
                   *status,
                   *(out[_N_OUT + 1:] if contact else _NO_CONTACT),    # CONTACT_COLUMNS: after altitude
                   *faults[:_N_FAULTS], _NAN if altitude is None else altitude)
        if self._held is not None:
            self._write(*self._held)
        self._held = (numbers, format_events(events) if events else "", () if tether_row is None else tether_row)

    def amend(self, events: list) -> None:
        """Add ``events`` to the newest row's (they happened after its step)."""
        if self._held is not None and events:
            numbers, text, more = self._held
            self._held = (numbers, EVENT_SEPARATOR.join(filter(None, (text, format_events(events)))), more)

    def flush(self) -> None:
        """Every row but the newest on disk (with the OS); waits for it."""
        self.writer.flush()

    def tick(self) -> None:
        """While no rows come (paused): what is waiting goes to the OS once the flush interval is up."""
        self.writer.tick()

    def close(self) -> None:
        held, self._held = self._held, None
        try:
            if held is not None and not self.writer.failed:
                self._write(*held)
        finally:
            self.writer.close()
