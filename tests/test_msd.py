"""Thesis §3.4 benchmark: the exact solution, then fmus/MassSpringDamper.fmu against it (tables 3.1-3.15)."""
from __future__ import annotations

import numpy as np
import pytest

from kaxan.runner.claims import published
from kaxan.runner.thesis import msd
from kaxan.runner.thesis.tables import read_table

ROWS = msd.thesis_rows()


def test_transcription_has_all_fifteen_tables():
    assert sorted({r.table for r in ROWS}, key=lambda t: int(t[2:])) == [f"3.{i}" for i in range(1, 16)]
    assert len(ROWS) == 15 * 11


def test_exact_solution_matches_thesis_closed_form_eq_3_7_to_3_9():
    t = np.linspace(0.0, 3.0, 61)
    closed = msd.open_loop_closed_form(t)
    exact = msd.exact_response("open", t)
    for name in ("x", "v", "a"):
        np.testing.assert_allclose(exact[name], closed[name], rtol=1e-11, atol=1e-11)


def test_exact_solution_reproduces_the_thesis_real_column():
    """Within one unit of the last digit the thesis printed, for all 165 values."""
    raw = {(r["table"], float(r["time"])): r["real"]
           for r in read_table(msd.DATA, text=("table", "real"))}
    for row in ROWS:
        text = raw[(row.table, row.time)]
        unit = 10.0 ** -(len(text.split(".")[1]) if "." in text else 0)
        exact = msd.exact_response(row.controller, np.array([row.time]))[row.quantity][0]
        assert abs(exact - row.real) <= unit, (row, exact)


def test_exact_solution_settles_where_statics_say():
    late = np.array([30.0])
    assert msd.exact_response("open", late)["x"][0] == pytest.approx(50.0 / 20.0, abs=1e-9)
    assert msd.exact_response("P", late)["x"][0] == pytest.approx(350.0 / 370.0, abs=1e-9)
    assert msd.exact_response("PID", late)["x"][0] == pytest.approx(1.0, abs=1e-6)  # integral action


@pytest.fixture(scope="module")
def comparisons():
    return msd.compare()


# The agreement the README publishes (kaxan claims checks the text against the measurement),
# with a margin: an integrator that loses more than MARGIN times it fails here.
MARGIN = 3.0


def test_fmu_keeps_the_published_agreement_with_the_exact_solution(comparisons):
    worst = msd.worst_errors(comparisons)
    targets = {"open": published("msd.open"), **dict.fromkeys(("P", "PI", "PID"), published("msd.closed"))}
    assert set(worst) == set(targets)
    for controller, error in worst.items():
        assert error <= MARGIN * targets[controller], (controller, error, targets[controller])


def test_fmu_is_closer_to_exact_than_the_thesis_csharp_and_simulink(comparisons):
    for c in comparisons:
        if c.row.time == 0:
            continue
        assert abs(c.fmu - c.exact) <= abs(c.row.csharp - c.exact) + 1e-12, c.row
        assert abs(c.fmu - c.exact) <= abs(c.row.simulink - c.exact) + 1e-12, c.row


def test_table_printout_has_every_row(comparisons):
    text = msd.format_tables(comparisons)
    assert text.count("Table 3.") == 15
    assert "|FMU-Real|" in text
