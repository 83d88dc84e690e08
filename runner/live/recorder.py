"""The recorder of the loop: one telemetry row per step (kaxan.runner.formats.telemetry).

Usage (:class:`~kaxan.runner.live.app.Simulator`)::

    rec = Recorder("runs/a.csv", tether_columns=())
    rec.row(t, out, values, status, contact, faults, altitude, events, tether_row)
    rec.close()                                     # the file is complete (flushed as it goes)

Columns, in :data:`~kaxan.runner.formats.telemetry.COLUMNS` order: time, the vehicle's outputs,
the inputs it got, the operator's status (pad, failsafe, camera, wall clock), the contact outputs,
the faults, the altitude, the events; a tether's columns after them.
"""
from __future__ import annotations

import math

from ..fmi.session import OUTPUTS
from ..formats.telemetry import COLUMNS, CONTACT_COLUMNS, TelemetryWriter, format_events
from .plant import INPUT_NAMES

_NAN = math.nan
_N_OUT = len(OUTPUTS)
_N_IN = len(INPUT_NAMES)
_NO_CONTACT = [_NAN] * len(CONTACT_COLUMNS)


class Recorder:
    def __init__(self, path, tether_columns=()):
        assert COLUMNS[1:1 + _N_OUT + _N_IN] == OUTPUTS + INPUT_NAMES
        self.writer = TelemetryWriter(path, columns=COLUMNS + tuple(tether_columns))

    def row(self, t: float, out: list, values: list, status: tuple, contact: bool, faults: list,
            altitude, events: list, tether_row=None) -> None:
        """``status``: (pad connected, failsafe, camera angle, camera height, wall clock);
        ``contact``: the FMU has the contact outputs (after ``altitude`` in ``out``)."""
        row = [t]
        row += out[:_N_OUT]
        row += values[:_N_IN]
        row[-2:] = (int(values[_N_IN - 2]), int(values[_N_IN - 1]))     # booleans as 0/1
        row += status
        row += out[_N_OUT + 1:] if contact else _NO_CONTACT   # CONTACT_COLUMNS: the outputs after altitude
        row += faults[:6]
        row += [int(b) for b in faults[6:]]
        row += (_NAN if altitude is None else altitude, format_events(events))
        if tether_row is not None:
            row += tether_row
        self.writer.write_row(row)

    def close(self) -> None:
        self.writer.close()
