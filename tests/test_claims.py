"""Every number the docs publish is measured again from the committed FMUs (kaxan claims).

The published text must state the measurement: a value to within one unit of its last printed
digit, a bound ("within 0.7 %") not broken and not more than twice the measurement.  The tables
of sweeps/RESULTS.md are regenerated from the committed FMU and must be the committed ones.
"""
from __future__ import annotations

import hashlib
import re
import subprocess
import sys

import pytest

from conftest import FMUS, REPO
from kaxan.runner import claims
from kaxan.runner.claims import Claim, agrees, check, find_published, render, rewrite, unit
from kaxan.runner.claims.registry import BY_ID, CLAIMS

KAXAN = FMUS / "KaxanROV.fmu"


# -- the rules ---------------------------------------------------------------------------------
def test_a_value_agrees_to_one_unit_of_its_last_digit():
    value = Claim("v", lambda f: 0.0, "a value")
    assert agrees(value, 13.14, "13.1") is None and agrees(value, 13.05, "13.1") is None
    assert "measured 13.3" in agrees(value, 13.3, "13.1")
    assert agrees(value, -28.7512, "−28.75") is None            # the README's minus sign
    assert unit("0.60") == pytest.approx(0.01) and unit("2e-10") == pytest.approx(1e-10)
    assert unit("1.5e-3") == pytest.approx(1e-4) and unit("13") == 1.0


def test_a_bound_holds_and_is_not_more_than_twice_the_measurement():
    bound = Claim("b", lambda f: 0.0, "a bound", kind="bound")
    assert agrees(bound, 0.55, "0.6") is None
    assert "does not hold" in agrees(bound, 0.62521, "0.6")
    assert "more than 2 times" in agrees(bound, 0.2, "0.6")
    assert agrees(bound, 1.6e-10, "2e-10") is None
    assert "does not hold" in agrees(bound, 3.42e-8, "4e-9")


def test_rendering_keeps_the_printed_precision_and_rounds_bounds_up():
    assert render(3.42e-8, "4e-9", "bound") == "4e-8"           # the exponent follows the value
    assert render(9.97e-9, "1e-8", "bound") == "1e-8"
    assert render(0.62521, "0.6", "bound") == "0.7"
    assert render(0.62521, "0.6", "value") == "0.6"
    assert render(-28.7512, "−28.75", "value") == "−28.75"
    assert render(1.03, "+1.0", "value") == "+1.0"


def test_a_marker_reads_the_number_before_it_ranges_included():
    found = [(m["number"], m["id"]) for m in claims.MARKER.finditer(
        "rise 0.03<!--claim:a-->-0.04<!--claim:b--> s, Z_w = -85.7<!--claim:c--> and +1.0<!--claim:d-->")]
    assert found == [("0.03", "a"), ("0.04", "b"), ("-85.7", "c"), ("+1.0", "d")]


# -- the docs and the registry -------------------------------------------------------------------
def test_every_marker_names_a_claim_and_every_claim_is_published():
    assert claims.unknown_markers(CLAIMS) == []
    published = find_published()
    assert sorted(c.id for c in CLAIMS if c.id not in published) == []
    assert {p.path.name for places in published.values() for p in places} >= \
        {"README.md", "RESULTS.md", "KaxanROV.md", "Tether.md"}


def test_write_puts_the_measurement_where_the_text_was_wrong(tmp_path):
    """A doc with a wrong number for a cheap claim: check names the place, --write fixes it and
    keeps the text around it; a second check agrees."""
    doc = tmp_path / "doc.md"
    doc.write_text("Iz is 4.000<!--claim:data.Iz--> kg m^2 (and Iy 13.14<!--claim:data.Iy-->).\n")
    chosen = [BY_ID["data.Iz"], BY_ID["data.Iy"]]
    (bad, good) = check(chosen, KAXAN, files=[doc])
    assert not bad.ok and "doc.md:1: published 4.000" in bad.problems[0] and good.ok
    assert rewrite([bad, good]) == [f"{doc}:1: 4.000 -> 3.391"]
    assert doc.read_text() == "Iz is 3.391<!--claim:data.Iz--> kg m^2 (and Iy 13.14<!--claim:data.Iy-->).\n"
    assert all(v.ok for v in check(chosen, KAXAN, files=[doc]))


def test_one_claim_printed_two_ways_disagrees(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text("Iz 3.391<!--claim:data.Iz-->, again 3.390<!--claim:data.Iz-->, 3.39<!--claim:data.Iz-->\n")
    (v,) = check([BY_ID["data.Iz"]], KAXAN, files=[doc])
    assert not v.ok and "printed differently" in v.problems[-1]


# -- every published claim -----------------------------------------------------------------------
@pytest.mark.parametrize("claim", [pytest.param(c, id=c.id, marks=[pytest.mark.slow] if c.slow else [])
                                   for c in CLAIMS])
def test_the_published_number_is_the_measurement(claim):
    (verdict,) = check([claim], KAXAN)
    assert verdict.ok, f"{claim.id} ({claim.what}): " + "; ".join(verdict.problems) + \
        " -- `kaxan claims --only " + claim.id + " --write` puts the measurement in"


# -- sweeps/RESULTS.md's tables are the committed FMU's --------------------------------------------
_NUMBER = re.compile(r"^-?\d+(\.\d+)?(e[-+]?\d+)?$")


def _cells_agree(published: str, measured: str) -> bool:
    if published == measured:
        return True
    if _NUMBER.match(published) and _NUMBER.match(measured):
        return abs(float(published) - float(measured)) <= unit(published) * (1 + 1e-9)
    return False


@pytest.mark.slow
def test_results_tables_are_the_committed_fmus():
    from kaxan.runner.sweep import results

    text = (REPO / "sweeps" / "RESULTS.md").read_text(encoding="utf-8")
    committed = text.split("\n" + results.MARKER, 1)[1].splitlines()
    section, ok = results.tables(workers=2)
    fresh = section.split(results.MARKER, 1)[1].splitlines()
    assert ok
    digest = hashlib.sha256(KAXAN.read_bytes()).hexdigest()[:16]
    header = next(line for line in committed if line.startswith("Generated by"))
    assert f"sha256 {digest}..." in header, \
        f"sweeps/RESULTS.md was made from another FMU than fmus/KaxanROV.fmu ({digest}): " \
        "python -m kaxan.runner.sweep.results --workers 2"
    assert len(committed) == len(fresh)
    for old, new in zip(committed, fresh):
        if old.startswith("Generated by"):
            continue
        a, b = old.split(), new.split()
        assert len(a) == len(b) and all(_cells_agree(x, y) for x, y in zip(a, b)), (old, new)


def test_the_command_lists_and_refuses_an_unknown_claim():
    kaxan = [sys.executable, "-m", "kaxan.runner.cli", "claims"]
    listed = subprocess.run(kaxan + ["--list"], capture_output=True, text=True, timeout=60)
    assert listed.returncode == 0 and "model.parity" in listed.stdout and "README.md:" in listed.stdout
    bad = subprocess.run(kaxan + ["--only", "no.such"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0
    assert "--only no.such: names no claim" in bad.stderr
    fast = subprocess.run(kaxan + ["--only", "data.Iz", "msd.open"], capture_output=True, text=True, timeout=120)
    assert fast.returncode == 0, fast.stdout + fast.stderr
    assert "2 claim(s) measured, 0 disagree(s)" in fast.stdout
