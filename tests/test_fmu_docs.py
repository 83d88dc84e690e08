"""Each FMU's readme (fmus/<name>.md) documents every variable of its interface, and nothing else.

An engineer importing the FMU into another tool reads the readme, not the Modelica source: a new
input, output or parameter that is not in the readme's tables is a documentation bug.
"""
from __future__ import annotations

import math
import re

import pytest
from fmpy import read_model_description

from conftest import FMUS

INTERFACE = ("input", "output", "parameter")


def _readme(fmu):
    """fmus/<name>.md documents <name>.fmu and its FMI 3.0 twin <name>-fmi3.fmu."""
    return fmu.with_name(fmu.stem.removesuffix("-fmi3") + ".md")


def documented_names(markdown: str) -> set[str]:
    """Variable names in the first cell of the readme's table rows: `a`, `a`, `b`, `v[1..4]`
    (array elements) and `x1_k` .. `x4_k` (numbered ranges)."""
    names: set[str] = set()
    for line in markdown.splitlines():
        if not line.startswith("| `"):
            continue
        cell = line.split("|")[1]
        tokens = re.findall(r"`([^`]+)`", cell)
        for token in tokens:
            m = re.fullmatch(r"(\w+)\[(\d+)\.\.(\d+)\]", token)
            if m:                                  # FMI 2 elements, and the FMI 3 array
                names.update(f"{m[1]}[{i}]" for i in range(int(m[2]), int(m[3]) + 1))
                names.add(m[1])
            else:
                names.add(token)
        if ".." in cell and len(tokens) == 2:                    # `thruster1_x` .. `thruster4_x`
            first, last = tokens
            a, b = re.search(r"\d+", first), re.search(r"\d+", last)
            if a and b and first[:a.start()] == last[:b.start()] and first[a.end():] == last[b.end():]:
                names.update(f"{first[:a.start()]}{i}{first[a.end():]}"
                             for i in range(int(a[0]), int(b[0]) + 1))
    return names


@pytest.mark.parametrize("fmu", sorted(FMUS.glob("*.fmu")), ids=lambda p: p.stem)
def test_readme_lists_the_whole_interface(fmu):
    readme = _readme(fmu)
    assert readme.is_file(), f"{fmu.name} has no readme {readme.name} (the README promises one per FMU)"
    md = read_model_description(str(fmu))
    interface = {v.name for v in md.modelVariables
                 if v.causality in INTERFACE and "." not in v.name}   # not the model's internals
    documented = documented_names(readme.read_text(encoding="utf-8"))
    missing = sorted(interface - documented)
    assert not missing, f"{readme.name} does not document {missing}"
    if fmu.stem.endswith("-fmi3"):          # FMI 3 counts an array once; the headings count scalars
        return
    # headings "### Inputs (n)" give the counts
    counts = dict(re.findall(r"### (Inputs|Outputs|Parameters) \((\d+)\)", readme.read_text(encoding="utf-8")))
    for heading, causality in (("Inputs", "input"), ("Outputs", "output"), ("Parameters", "parameter")):
        if heading in counts:
            n = sum(1 for v in md.modelVariables if v.causality == causality and "." not in v.name)
            assert int(counts[heading]) == n, f"{readme.name}: '{heading} ({counts[heading]})' but the FMU has {n}"


def test_documented_names_expands_ranges():
    text = ("| `thruster1_stuck` .. `thruster4_stuck` | Boolean |\n"
            "| `leg_x[1..4]`, `leg_y[1..2]` | m |\n| `m` | kg |\nnot a row `z`\n")
    assert documented_names(text) == ({f"thruster{i}_stuck" for i in range(1, 5)} | {"m"}
                                      | {f"leg_x[{i}]" for i in range(1, 5)} | {"leg_y[1]", "leg_y[2]"}
                                      | {"leg_x", "leg_y"})


def documented_defaults(markdown: str) -> dict[str, str]:
    """name -> the 'default' cell of the Parameters table rows that name one variable."""
    out, column = {}, None
    for line in markdown.splitlines():
        if line.startswith("| name |"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            column = cells.index("default") if "default" in cells else None
            continue
        if column is None or not line.startswith("| `"):
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        names = re.findall(r"`([^`]+)`", cells[0])
        if len(names) == 1 and "[" not in names[0] and len(cells) > column:
            out[names[0]] = cells[column]
    return out


@pytest.mark.parametrize("fmu", sorted(FMUS.glob("*.fmu")), ids=lambda p: p.stem)
def test_readme_defaults_are_the_fmus_start_values(fmu):
    """A default in the readme that is not the FMU's start value is a stale number (the
    record Data.Kaxan changed, the readme did not)."""
    readme = _readme(fmu)
    assert readme.is_file(), f"{fmu.name} has no readme"
    start = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables
             if v.causality == "parameter"}
    stale = []
    for name, cell in documented_defaults(readme.read_text(encoding="utf-8")).items():
        if name not in start or start[name] is None:
            continue
        try:
            if not math.isclose(float(cell), float(start[name]), rel_tol=1e-9, abs_tol=1e-12):
                stale.append(f"{name}: readme {cell}, FMU {start[name]}")
        except ValueError:
            if cell.lower() in ("true", "false") and cell.lower() != str(start[name]).lower():
                stale.append(f"{name}: readme {cell}, FMU {start[name]}")
    assert not stale, f"{readme.name}: " + "; ".join(stale)
